//! Hostile WGSL ends in a clear error naming the place, never in a
//! crash: expressions too deep for a parser's stack are refused before
//! naga sees them (`compiler/src/nesting.rs`), and naga's own limits come
//! out as diagnostics.

use std::path::{Path, PathBuf};
use std::process::{Command, Output};

fn shader(name: &str, text: &str) -> PathBuf {
    let dir = PathBuf::from(env!("CARGO_TARGET_TMPDIR")).join("hostile_input");
    std::fs::create_dir_all(&dir).unwrap();
    let path = dir.join(name);
    std::fs::write(&path, text).unwrap();
    path
}

fn compute(path: &Path) -> Output {
    Command::new(env!("CARGO_BIN_EXE_wgsim"))
        .args([
            "compute",
            path.to_str().unwrap(),
            "--dispatch",
            "1",
            "--buffer",
            "0:0:16",
        ])
        .output()
        .expect("run wgsim")
}

/// A clean failure: exit status 1 (not a signal, not 101 for a panic),
/// `needle` in the message, and no crash text.
fn assert_clean_error(o: &Output, needle: &str) -> String {
    let err = String::from_utf8_lossy(&o.stderr).into_owned();
    assert_eq!(o.status.code(), Some(1), "{err}");
    for crash in [
        "overflow",
        "panicked",
        "fatal runtime error",
        "RUST_BACKTRACE",
    ] {
        assert!(!err.contains(crash), "{err}");
    }
    assert!(err.contains(needle), "{err}");
    err
}

const HEADER: &str = "@group(0) @binding(0) var<storage, read_write> out: array<f32>;\n";

#[test]
fn an_expression_of_twenty_thousand_terms_is_refused_at_its_line() {
    let terms = vec!["x"; 20_000].join(" + ");
    let text = format!(
        "{HEADER}@compute @workgroup_size(1)\nfn main() {{\n    let x = out[1];\n    out[0] = {terms};\n}}\n"
    );
    let o = compute(&shader("chain.wgsl", &text));
    let err = assert_clean_error(&o, "expression nested too deeply");
    assert!(err.contains("chain.wgsl:5:"), "{err}");
}

#[test]
fn constant_chains_and_deep_brackets_are_refused_too() {
    let terms = vec!["1.0"; 20_000].join("+");
    let text = format!("{HEADER}@compute @workgroup_size(1) fn main() {{ out[0] = {terms}; }}\n");
    assert_clean_error(&compute(&shader("const.wgsl", &text)), "nested too deeply");
    let n = 5000;
    let text = format!(
        "{HEADER}@compute @workgroup_size(1) fn main() {{ out[0] = {}1.0{}; }}\n",
        "(".repeat(n),
        ")".repeat(n)
    );
    assert_clean_error(&compute(&shader("parens.wgsl", &text)), "parens.wgsl");
}

#[test]
fn a_long_but_shallow_shader_still_compiles() {
    // 2000 statements of 100-term sums, and a 4000-entry constant table:
    // long, but no expression is deep.
    let sum = vec!["x"; 100].join(" + ");
    let body: String = (0..2000)
        .map(|i| format!("    let a{i} = {sum};\n"))
        .collect();
    let table = vec!["-1.0"; 4000].join(", ");
    let text = format!(
        "{HEADER}const T = array<f32, 4000>({table});\n@compute @workgroup_size(1)\nfn main() {{\n    let x = out[1];\n{body}    out[0] = a1999 + T[3];\n}}\n"
    );
    let o = compute(&shader("long.wgsl", &text));
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
}
