//! The workspace's structural rules, checked on its own source text:
//!
//! - **no import cycles between the files of a crate**: file `A` depends on
//!   file `B` when `A` names an item defined in `B` (`use crate::x::Item`,
//!   `super::Item`, `crate::x::y::f(...)` in code, with `pub use`
//!   re-exports followed to the file that defines the item). A module's own
//!   ancestors (its folder's `mod.rs`, the crate root) are its interface and
//!   are left out: what `render/mod.rs` declares its children may use, and
//!   it may drive them. Between any other two files the dependency goes one
//!   way only, front to back along the pipeline (ARCHITECTURE.md);
//! - **no source file over [`MAX_CODE_LINES`] lines of code** (blank lines,
//!   comments and `#[cfg(test)]` items left out);
//! - **a thin binary**: the `wgsim` binary's `src/` stays under
//!   [`MAX_BINARY_LINES`] lines in all: argument parsing and dispatch.
//!
//! The scan is textual (no `syn`): it strips comments, strings and test
//! items, then reads `use` trees and `crate::` / `super::` / `self::` paths.
//! A failure names the files and the names that tie them.

use std::collections::{BTreeMap, BTreeSet};
use std::fs;
use std::path::{Path, PathBuf};

const MAX_CODE_LINES: usize = 1500;
const MAX_BINARY_LINES: usize = 2500;

/// One crate: its name (as in messages) and its files by module path.
struct Crate {
    name: String,
    /// Module path (`["render", "merge"]`) -> file.
    modules: BTreeMap<Vec<String>, SourceFile>,
}

struct SourceFile {
    path: PathBuf,
    /// The text without comments, string contents and `#[cfg(test)]` items.
    code: String,
}

fn root() -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR"))
}

/// The workspace's crates: every directory under the root (not `target`,
/// not hidden) holding a `Cargo.toml` and a `src/`.
fn crates() -> Vec<Crate> {
    let mut out = Vec::new();
    let mut dirs = vec![root()];
    while let Some(dir) = dirs.pop() {
        if dir.join("Cargo.toml").is_file() && dir.join("src").is_dir() {
            out.push(load_crate(&dir));
        }
        let Ok(entries) = fs::read_dir(&dir) else {
            continue;
        };
        for entry in entries.flatten() {
            let path = entry.path();
            let name = entry.file_name().to_string_lossy().into_owned();
            let skip = name.starts_with('.')
                || matches!(
                    name.as_str(),
                    "target" | "src" | "tests" | "node_modules" | "fuzz"
                );
            if path.is_dir() && !skip {
                dirs.push(path);
            }
        }
    }
    out.sort_by(|a, b| a.name.cmp(&b.name));
    out
}

fn load_crate(dir: &Path) -> Crate {
    let src = dir.join("src");
    let name = dir
        .strip_prefix(root())
        .unwrap()
        .display()
        .to_string()
        .replace('\\', "/");
    let name = if name.is_empty() {
        "wgsim (src/)".to_string()
    } else {
        name
    };
    let mut modules = BTreeMap::new();
    let mut stack = vec![src.clone()];
    while let Some(d) = stack.pop() {
        for entry in fs::read_dir(&d).unwrap().flatten() {
            let path = entry.path();
            if path.is_dir() {
                stack.push(path);
                continue;
            }
            if path.extension().is_none_or(|e| e != "rs") {
                continue;
            }
            let rel = path.strip_prefix(&src).unwrap();
            let mut parts: Vec<String> = rel
                .iter()
                .map(|p| p.to_string_lossy().into_owned())
                .collect();
            let file = parts.pop().unwrap();
            let stem = file.trim_end_matches(".rs");
            // `src/bin/*.rs` are crate roots of their own binaries.
            if parts.first().is_some_and(|p| p == "bin") {
                continue;
            }
            if !matches!(stem, "mod" | "lib" | "main") || !parts.is_empty() && stem != "mod" {
                parts.push(stem.to_string());
            }
            let text = fs::read_to_string(&path).unwrap();
            modules.insert(
                parts,
                SourceFile {
                    path: path.clone(),
                    code: strip(&text),
                },
            );
        }
    }
    Crate { name, modules }
}

/// `text` without comments, with string and char literals emptied, and
/// without `#[cfg(test)]` items (the item after the attribute, up to its
/// closing brace or semicolon). Line breaks are kept.
fn strip(text: &str) -> String {
    let b = text.as_bytes();
    let mut out = String::with_capacity(text.len());
    let mut i = 0;
    while i < b.len() {
        let c = b[i];
        if c == b'/' && b.get(i + 1) == Some(&b'/') {
            while i < b.len() && b[i] != b'\n' {
                i += 1;
            }
        } else if c == b'/' && b.get(i + 1) == Some(&b'*') {
            let mut depth = 0;
            while i < b.len() {
                if b[i] == b'/' && b.get(i + 1) == Some(&b'*') {
                    depth += 1;
                    i += 2;
                } else if b[i] == b'*' && b.get(i + 1) == Some(&b'/') {
                    depth -= 1;
                    i += 2;
                    if depth == 0 {
                        break;
                    }
                } else {
                    if b[i] == b'\n' {
                        out.push('\n');
                    }
                    i += 1;
                }
            }
        } else if c == b'r' && matches!(b.get(i + 1), Some(b'"' | b'#')) && !ident_byte(b, i) {
            // Raw string r"..." / r#"..."#.
            let mut j = i + 1;
            let mut hashes = 0;
            while b.get(j) == Some(&b'#') {
                hashes += 1;
                j += 1;
            }
            if b.get(j) != Some(&b'"') {
                out.push('r');
                i += 1;
                continue;
            }
            j += 1;
            out.push_str("\"\"");
            loop {
                if j >= b.len() {
                    break;
                }
                if b[j] == b'"' && (0..hashes).all(|h| b.get(j + 1 + h) == Some(&b'#')) {
                    j += 1 + hashes;
                    break;
                }
                if b[j] == b'\n' {
                    out.push('\n');
                }
                j += 1;
            }
            i = j;
        } else if c == b'"' {
            out.push_str("\"\"");
            i += 1;
            while i < b.len() && b[i] != b'"' {
                if b[i] == b'\\' {
                    i += 1;
                }
                if i < b.len() && b[i] == b'\n' {
                    out.push('\n');
                }
                i += 1;
            }
            i += 1;
        } else if c == b'\'' {
            // A char literal ('a', '\n', '\u{..}') or a lifetime ('a).
            let close = if b.get(i + 1) == Some(&b'\\') {
                b[i + 2..]
                    .iter()
                    .position(|&x| x == b'\'')
                    .map(|p| i + 2 + p)
            } else if b.get(i + 2) == Some(&b'\'') {
                Some(i + 2)
            } else {
                None
            };
            match close {
                Some(end) => {
                    out.push_str("' '");
                    i = end + 1;
                }
                None => {
                    out.push('\'');
                    i += 1;
                }
            }
        } else {
            out.push(c as char);
            i += 1;
        }
    }
    remove_test_items(&out)
}

fn ident_byte(b: &[u8], i: usize) -> bool {
    i > 0 && (b[i - 1].is_ascii_alphanumeric() || b[i - 1] == b'_')
}

/// Drops every item marked `#[cfg(test)]` (keeping its line breaks).
fn remove_test_items(code: &str) -> String {
    let mut out = String::with_capacity(code.len());
    let mut rest = code;
    while let Some(at) = rest.find("#[cfg(test)]") {
        out.push_str(&rest[..at]);
        let item = &rest[at..];
        let b = item.as_bytes();
        let mut i = "#[cfg(test)]".len();
        let mut depth = 0i32;
        let mut end = b.len();
        while i < b.len() {
            match b[i] {
                b'{' => depth += 1,
                b'}' => {
                    depth -= 1;
                    if depth == 0 {
                        end = i + 1;
                        break;
                    }
                }
                b';' if depth == 0 => {
                    end = i + 1;
                    break;
                }
                _ => {}
            }
            i += 1;
        }
        out.extend(item[..end].chars().filter(|&c| c == '\n'));
        rest = &item[end..];
    }
    out.push_str(rest);
    out
}

/// The paths named by one `use` tree (`a::{b, c::{d, e}}` gives `a::b`,
/// `a::c::d`, `a::c::e`); `self` inside braces names the prefix itself.
fn expand_use(tree: &str) -> Vec<Vec<String>> {
    fn go(prefix: &[String], s: &str, out: &mut Vec<Vec<String>>) {
        let s = s.trim();
        if s.is_empty() {
            return;
        }
        if let Some(open) = s.find('{') {
            let head = &s[..open];
            let close = s.rfind('}').unwrap_or(s.len());
            let mut p = prefix.to_vec();
            p.extend(split_path(head));
            let inner = &s[open + 1..close];
            let mut depth = 0;
            let mut start = 0;
            for (i, c) in inner.char_indices() {
                match c {
                    '{' => depth += 1,
                    '}' => depth -= 1,
                    ',' if depth == 0 => {
                        go(&p, &inner[start..i], out);
                        start = i + 1;
                    }
                    _ => {}
                }
            }
            go(&p, &inner[start..], out);
        } else {
            let s = s.split(" as ").next().unwrap_or(s);
            let mut p = prefix.to_vec();
            let parts = split_path(s);
            if parts == ["self"] {
                out.push(p);
                return;
            }
            p.extend(parts);
            out.push(p);
        }
    }
    let mut out = Vec::new();
    go(&[], tree, &mut out);
    out
}

fn split_path(s: &str) -> Vec<String> {
    s.split("::")
        .map(|p| p.trim().to_string())
        .filter(|p| !p.is_empty())
        .collect()
}

/// Every `use` statement of `code`: (is it a `pub` re-export, its paths).
fn uses(code: &str) -> Vec<(bool, Vec<Vec<String>>)> {
    let mut out = Vec::new();
    let b = code.as_bytes();
    let mut i = 0;
    while let Some(at) = code[i..].find("use ") {
        let start = i + at;
        i = start + 4;
        if start > 0 && (b[start - 1].is_ascii_alphanumeric() || b[start - 1] == b'_') {
            continue;
        }
        let Some(end) = code[i..].find(';') else {
            break;
        };
        let tree = &code[i..i + end];
        // The word before `use` (after the previous item): `pub`,
        // `pub(crate)`, `pub(super)`.
        let item_start = code[..start]
            .rfind([';', '{', '}', '\n'])
            .map_or(0, |p| p + 1);
        let public = code[item_start..start]
            .split_whitespace()
            .last()
            .is_some_and(|w| w.starts_with("pub"));
        out.push((public, expand_use(tree)));
        i += end;
    }
    out
}

/// Paths written in code: `crate::a::b`, `super::x`, `self::x` sequences.
fn inline_paths(code: &str) -> Vec<Vec<String>> {
    let mut out = Vec::new();
    let b = code.as_bytes();
    for kw in ["crate::", "super::", "self::"] {
        let mut i = 0;
        while let Some(at) = code[i..].find(kw) {
            let start = i + at;
            i = start + kw.len();
            if start > 0
                && (b[start - 1].is_ascii_alphanumeric()
                    || b[start - 1] == b'_'
                    || b[start - 1] == b':')
            {
                continue;
            }
            let mut j = start;
            while j < b.len() && (b[j].is_ascii_alphanumeric() || b[j] == b'_' || b[j] == b':') {
                j += 1;
            }
            out.push(split_path(&code[start..j]));
        }
    }
    out
}

impl Crate {
    /// `path` (relative to the file of module `here`) as an absolute module
    /// path, or `None` for paths outside the crate.
    fn absolute(&self, here: &[String], path: &[String]) -> Option<Vec<String>> {
        let mut p = path.iter().peekable();
        let mut base: Vec<String> = match p.peek().map(|s| s.as_str()) {
            Some("crate") => {
                p.next();
                Vec::new()
            }
            Some("self") => {
                p.next();
                here.to_vec()
            }
            Some("super") => {
                let mut b = here.to_vec();
                while p.peek().is_some_and(|s| *s == "super") {
                    p.next();
                    b.pop()?;
                }
                b
            }
            // A path starting at a child module of the current file
            // (`use child::Item;` in `mod.rs`) or an extern crate.
            Some(first)
                if self
                    .modules
                    .contains_key(&[here, &[first.to_string()]].concat()) =>
            {
                here.to_vec()
            }
            _ => return None,
        };
        base.extend(p.cloned());
        Some(base)
    }

    /// The file (module path) defining what `path` (absolute) names,
    /// following `pub use` re-exports.
    fn resolve(&self, path: &[String], depth: u32) -> Option<Vec<String>> {
        let module = (0..=path.len())
            .rev()
            .map(|n| path[..n].to_vec())
            .find(|m| self.modules.contains_key(m))?;
        let name = path.get(module.len());
        if let (Some(name), true) = (name, depth < 8) {
            let file = &self.modules[&module];
            for (public, paths) in uses(&file.code) {
                if !public {
                    continue;
                }
                for p in paths {
                    if p.last() == Some(name) || p.last().is_some_and(|l| l == "*") {
                        if let Some(abs) = self.absolute(&module, &p) {
                            let mut target = abs.clone();
                            if p.last().is_some_and(|l| l == "*") {
                                target.pop();
                                target.push(name.clone());
                            }
                            target.extend(path[module.len() + 1..].iter().cloned());
                            if target.starts_with(&module) && target.len() > module.len() {
                                if let Some(r) = self.resolve(&target, depth + 1) {
                                    if r != module {
                                        return Some(r);
                                    }
                                }
                            }
                            if !target.starts_with(&module) {
                                return self.resolve(&target, depth + 1);
                            }
                        }
                    }
                }
            }
        }
        Some(module)
    }

    /// File -> file dependencies, each with the names that tie them.
    fn edges(&self) -> BTreeMap<(Vec<String>, Vec<String>), BTreeSet<String>> {
        let mut edges: BTreeMap<(Vec<String>, Vec<String>), BTreeSet<String>> = BTreeMap::new();
        for (here, file) in &self.modules {
            let mut paths: Vec<Vec<String>> =
                uses(&file.code).into_iter().flat_map(|(_, p)| p).collect();
            paths.extend(inline_paths(&file.code));
            for path in paths {
                let Some(abs) = self.absolute(here, &path) else {
                    continue;
                };
                let Some(target) = self.resolve(&abs, 0) else {
                    continue;
                };
                let related = here.starts_with(&target) || target.starts_with(here);
                if !related {
                    let name = abs.last().cloned().unwrap_or_default();
                    edges
                        .entry((here.clone(), target))
                        .or_default()
                        .insert(name);
                }
            }
        }
        edges
    }

    fn display(&self, module: &[String]) -> String {
        let path = &self.modules[module].path;
        path.strip_prefix(root())
            .unwrap_or(path)
            .display()
            .to_string()
    }
}

/// The strongly connected components of more than one file (Tarjan).
fn cycles(
    nodes: &[Vec<String>],
    edges: &BTreeMap<(Vec<String>, Vec<String>), BTreeSet<String>>,
) -> Vec<Vec<usize>> {
    let index_of: BTreeMap<&Vec<String>, usize> =
        nodes.iter().enumerate().map(|(i, n)| (n, i)).collect();
    let mut adj = vec![Vec::new(); nodes.len()];
    for (from, to) in edges.keys() {
        adj[index_of[from]].push(index_of[to]);
    }
    struct T<'a> {
        adj: &'a [Vec<usize>],
        index: Vec<Option<usize>>,
        low: Vec<usize>,
        on: Vec<bool>,
        stack: Vec<usize>,
        next: usize,
        out: Vec<Vec<usize>>,
    }
    fn visit(t: &mut T, v: usize) {
        t.index[v] = Some(t.next);
        t.low[v] = t.next;
        t.next += 1;
        t.stack.push(v);
        t.on[v] = true;
        for k in 0..t.adj[v].len() {
            let w = t.adj[v][k];
            match t.index[w] {
                None => {
                    visit(t, w);
                    t.low[v] = t.low[v].min(t.low[w]);
                }
                Some(iw) if t.on[w] => t.low[v] = t.low[v].min(iw),
                _ => {}
            }
        }
        if Some(t.low[v]) == t.index[v] {
            let mut comp = Vec::new();
            while let Some(w) = t.stack.pop() {
                t.on[w] = false;
                comp.push(w);
                if w == v {
                    break;
                }
            }
            if comp.len() > 1 {
                comp.sort();
                t.out.push(comp);
            }
        }
    }
    let mut t = T {
        adj: &adj,
        index: vec![None; nodes.len()],
        low: vec![0; nodes.len()],
        on: vec![false; nodes.len()],
        stack: Vec::new(),
        next: 0,
        out: Vec::new(),
    };
    for v in 0..nodes.len() {
        if t.index[v].is_none() {
            visit(&mut t, v);
        }
    }
    t.out
}

#[test]
fn no_import_cycles_between_the_files_of_a_crate() {
    let mut report = String::new();
    for krate in crates() {
        let nodes: Vec<Vec<String>> = krate.modules.keys().cloned().collect();
        let edges = krate.edges();
        for comp in cycles(&nodes, &edges) {
            report += &format!("cycle in {}:\n", krate.name);
            for &a in &comp {
                for &b in &comp {
                    if let Some(names) = edges.get(&(nodes[a].clone(), nodes[b].clone())) {
                        let names: Vec<&str> = names.iter().map(|s| s.as_str()).collect();
                        report += &format!(
                            "  {} -> {}: {}\n",
                            krate.display(&nodes[a]),
                            krate.display(&nodes[b]),
                            names.join(", ")
                        );
                    }
                }
            }
        }
    }
    assert!(
        report.is_empty(),
        "import cycles (ARCHITECTURE.md gives each crate's order):\n{report}"
    );
}

/// Lines that are neither blank nor only punctuation left by stripping.
fn code_lines(code: &str) -> usize {
    code.lines().filter(|l| !l.trim().is_empty()).count()
}

#[test]
fn no_source_file_over_the_line_limit() {
    let mut over = Vec::new();
    for krate in crates() {
        for (module, file) in &krate.modules {
            let n = code_lines(&file.code);
            if n > MAX_CODE_LINES {
                over.push(format!("{}: {n} lines of code", krate.display(module)));
            }
        }
    }
    assert!(
        over.is_empty(),
        "source files over {MAX_CODE_LINES} lines of code (split them by responsibility):\n{}",
        over.join("\n")
    );
}

#[test]
fn the_binary_is_argument_parsing_and_dispatch() {
    let src = root().join("src");
    let mut total = 0;
    let mut files = vec![src];
    while let Some(p) = files.pop() {
        if p.is_dir() {
            files.extend(fs::read_dir(&p).unwrap().flatten().map(|e| e.path()));
        } else if p.extension().is_some_and(|e| e == "rs") {
            total += fs::read_to_string(&p).unwrap().lines().count();
        }
    }
    assert!(
        total <= MAX_BINARY_LINES,
        "src/ has {total} lines; the binary holds argument parsing and dispatch only \
         (at most {MAX_BINARY_LINES}): move the rest into a library crate"
    );
}

/// The crates a crate's `Cargo.toml` depends on (normal dependencies,
/// including target-specific ones; not dev- or build-dependencies).
fn dependencies(manifest: &str) -> BTreeSet<String> {
    let mut out = BTreeSet::new();
    let mut in_deps = false;
    for line in manifest.lines() {
        let line = line.trim();
        if line.starts_with('[') {
            let table = line.trim_matches(|c| c == '[' || c == ']');
            in_deps = table == "dependencies"
                || (table.ends_with(".dependencies") && table != "workspace.dependencies");
            // `[dependencies.name]` tables.
            if let Some(name) = table.strip_prefix("dependencies.") {
                out.insert(name.to_string());
                in_deps = false;
            }
            continue;
        }
        if in_deps {
            if let Some((name, _)) = line.split_once('=') {
                let name = name.trim().split('.').next().unwrap_or("").trim();
                if !name.is_empty() && !name.starts_with('#') {
                    out.insert(name.to_string());
                }
            }
        }
    }
    out
}

/// Heavy or front-end crates stay where ARCHITECTURE.md puts them: naga
/// only in the compiler (the VM knows nothing of WGSL), wgpu only in the
/// conformance crate and the wgpu backend (the core crates never build
/// it), plotters only in the benchmarks.
#[test]
fn heavy_dependencies_stay_out_of_the_core_crates() {
    let allowed: &[(&str, &[&str])] = &[
        ("naga", &["compiler"]),
        ("wgpu", &["conformance", "wgpu-backend"]),
        ("plotters", &["bench"]),
    ];
    let mut wrong = Vec::new();
    let mut dirs = vec![root()];
    while let Some(dir) = dirs.pop() {
        let manifest = dir.join("Cargo.toml");
        if let Ok(text) = fs::read_to_string(&manifest) {
            let name = dir.strip_prefix(root()).unwrap().display().to_string();
            let deps = dependencies(&text);
            for (dep, crates) in allowed {
                if deps.contains(*dep) && !crates.contains(&name.as_str()) {
                    wrong.push(format!(
                        "{} depends on {dep} (only {crates:?} may)",
                        manifest.display()
                    ));
                }
            }
            if name.is_empty() {
                assert!(
                    deps.contains("wgsim-vm"),
                    "the scan reads the root manifest: {deps:?}"
                );
            }
        }
        for entry in fs::read_dir(&dir).into_iter().flatten().flatten() {
            let n = entry.file_name().to_string_lossy().into_owned();
            if entry.path().is_dir()
                && !n.starts_with('.')
                && !matches!(n.as_str(), "target" | "node_modules")
            {
                dirs.push(entry.path());
            }
        }
    }
    assert!(wrong.is_empty(), "{}", wrong.join("\n"));
}

/// The scanner itself: a cycle through a re-export is found, test items and
/// comments are ignored, ancestors are the modules' interface.
#[test]
fn the_scan_sees_through_use_trees_and_re_exports() {
    assert_eq!(
        expand_use("crate::a::{b, c::{d, e as f}, self}"),
        vec![
            split_path("crate::a::b"),
            split_path("crate::a::c::d"),
            split_path("crate::a::c::e"),
            split_path("crate::a"),
        ]
    );
    let code = strip("// use crate::x::Y;\nfn f() { \"crate::z\"; }\n#[cfg(test)]\nmod tests { use crate::w::V; }\nuse super::q::R;\n");
    assert_eq!(uses(&code), vec![(false, vec![split_path("super::q::R")])]);
    assert!(inline_paths(&code).iter().all(|p| p[0] == "super"));

    let module = |text: &str| SourceFile {
        path: PathBuf::from("x.rs"),
        code: strip(text),
    };
    let m = |s: &str| split_path(s);
    let krate = Crate {
        name: "t".into(),
        modules: BTreeMap::from([
            (vec![], module("mod a;")),
            (m("a"), module("mod b; mod c; pub use b::Thing;")),
            (
                m("a::b"),
                module("pub struct Thing; fn f() { super::c::g() }"),
            ),
            (m("a::c"), module("use crate::a::Thing; pub fn g() {}")),
        ]),
    };
    let nodes: Vec<Vec<String>> = krate.modules.keys().cloned().collect();
    let edges = krate.edges();
    assert!(edges.contains_key(&(m("a::c"), m("a::b"))), "{edges:?}");
    assert!(edges.contains_key(&(m("a::b"), m("a::c"))), "{edges:?}");
    assert_eq!(cycles(&nodes, &edges).len(), 1);

    let manifest = "[package]\nname = \"x\"\n[dependencies]\nnaga = { workspace = true }\nglam.workspace = true\n[dev-dependencies]\nwgpu = \"30\"\n[dependencies.plotters]\nversion = \"0.3\"\n";
    assert_eq!(
        dependencies(manifest),
        BTreeSet::from([
            "glam".to_string(),
            "naga".to_string(),
            "plotters".to_string()
        ])
    );
}
