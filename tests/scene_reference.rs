//! `docs/scenes.md` documents every key a scene file accepts: each field
//! of the scene format's structs (`runtime/src/scene/file.rs`, and the
//! camera and its transform steps) and each `kind` of mesh, texture and
//! buffer fill appears in it, spelled as in a scene file (kebab-case), so
//! a key added to the format without documentation fails here.

fn kebab(snake: &str) -> String {
    snake.replace('_', "-")
}

/// The serde field names of the structs and the variant names of the
/// tagged enums in `source`.
fn keys(source: &str) -> Vec<String> {
    let mut out = Vec::new();
    let mut in_item = false;
    let mut tagged_enum = false;
    let mut depth = 0i32;
    // A `rename = "..."` on the line before a field names it.
    let mut renamed: Option<String> = None;
    for line in source.lines() {
        let t = line.trim();
        if let Some(i) = t.find(" rename = \"").or_else(|| t.find("(rename = \"")) {
            let rest = &t[i + " rename = \"".len()..];
            renamed = rest.split('"').next().map(str::to_string);
            continue;
        }
        if t.starts_with("#[serde(tag = \"kind\"") {
            tagged_enum = true;
        }
        if t.starts_with("pub struct ") || t.starts_with("pub enum ") {
            in_item = t.ends_with('{');
            depth = 0;
            if !t.starts_with("pub enum ") {
                tagged_enum = false;
            }
        }
        if !in_item {
            continue;
        }
        depth += t.matches('{').count() as i32 - t.matches('}').count() as i32;
        if depth <= 0 && t.starts_with('}') {
            in_item = false;
            tagged_enum = false;
            continue;
        }
        if let Some(rest) = t.strip_prefix("pub ") {
            if let Some((name, _)) = rest.split_once(':') {
                if name.chars().all(|c| c.is_ascii_lowercase() || c == '_') {
                    out.push(renamed.take().unwrap_or_else(|| kebab(name)));
                }
            }
        } else if tagged_enum && depth >= 1 {
            // `Variant {` or `Variant(...)` at the enum's top level.
            let name: String = t
                .chars()
                .take_while(|c| c.is_ascii_alphanumeric())
                .collect();
            if !name.is_empty() && name.chars().next().unwrap().is_ascii_uppercase() {
                let mut k = String::new();
                for (i, c) in name.chars().enumerate() {
                    if c.is_ascii_uppercase() && i > 0 {
                        let prev = name.as_bytes()[i - 1] as char;
                        if !prev.is_ascii_digit() {
                            k.push('-');
                        }
                    }
                    k.push(c.to_ascii_lowercase());
                }
                out.push(k.replace("u-32", "u32").replace("f-32", "f32"));
            }
        }
    }
    out.sort();
    out.dedup();
    out
}

#[test]
fn every_scene_key_is_documented() {
    let root = env!("CARGO_MANIFEST_DIR");
    let read = |p: &str| std::fs::read_to_string(format!("{root}/{p}")).unwrap();
    let docs = read("docs/scenes.md");
    let mut missing = Vec::new();
    for file in [
        "runtime/src/scene/file.rs",
        "runtime/src/scene/transform.rs",
    ] {
        let found = keys(&read(file));
        assert!(
            found.len() > 20 || file.ends_with("transform.rs"),
            "{file}: {found:?}"
        );
        for key in found {
            if !docs.contains(&format!("`{key}`"))
                && !docs.contains(&format!("`{key} "))
                && !docs.contains(&format!("\"{key}\""))
                && !docs.contains(&format!("{key} ="))
                && !docs.contains(&format!("[{key}."))
                && !docs.contains(&format!("[[{key}"))
                && !docs.contains(&format!("[{key}]"))
            {
                missing.push(format!("{file}: `{key}`"));
            }
        }
    }
    assert!(
        missing.is_empty(),
        "not in docs/scenes.md:\n{}",
        missing.join("\n")
    );
}

#[test]
fn the_key_finder_sees_fields_and_kinds() {
    let source = r#"
#[serde(rename_all = "kebab-case", deny_unknown_fields)]
pub struct DrawDesc {
    pub shader: Spanned<String>,
    pub depth_compare: Option<CompareFunction>,
}
#[serde(tag = "kind", rename_all = "kebab-case", deny_unknown_fields)]
pub enum FillDesc {
    ConstantU32 { value: u32 },
    SequenceU32 {
        start: u32,
    },
}
"#;
    assert_eq!(
        keys(source),
        ["constant-u32", "depth-compare", "sequence-u32", "shader"]
    );
}
