//! Bad input never panics: randomly mutated versions of every shipped
//! shader go through parsing, compiling and (when they still compile) a
//! small dispatch with a tight budget. Each step may fail, but only with an
//! error value.

use proptest::prelude::*;
use std::path::Path;
use wgsim_compiler::{compile, CompileOptions, ShaderModule};
use wgsim_runtime::compute::{dispatch, Buffer, ComputeOptions};
use wgsim_vm::bytecode::{MemoryKind, Stage};

fn shipped_shaders() -> Vec<String> {
    let mut out = Vec::new();
    let root = Path::new(env!("CARGO_MANIFEST_DIR"));
    for dir in ["shaders/compute", "tests/wgsl", "compiler/tests/wgsl"] {
        let Ok(entries) = std::fs::read_dir(root.join(dir)) else {
            continue;
        };
        let mut files: Vec<_> = entries.flatten().map(|e| e.path()).collect();
        files.sort();
        for f in files {
            if f.extension().is_some_and(|e| e == "wgsl") {
                out.push(std::fs::read_to_string(f).unwrap());
            }
        }
    }
    assert!(out.len() >= 10, "expected the shipped shaders");
    out
}

#[derive(Clone, Debug)]
enum Mutation {
    Delete { at: usize, len: usize },
    Insert { at: usize, text: &'static str },
    Duplicate { at: usize, len: usize },
}

fn mutation() -> impl Strategy<Value = Mutation> {
    let snippets = vec![
        "{",
        "}",
        "(",
        ")",
        ";",
        ",",
        ".",
        "-",
        "*",
        "/",
        "<",
        ">>",
        "=",
        "&",
        "!",
        "0",
        "1u",
        "-2147483648",
        "4294967295u",
        "1e39",
        "0x",
        "[",
        "]",
        "var",
        "let",
        "loop",
        "break",
        "return",
        "array<u32>",
        "vec3<f32>(",
        "ptr<function, u32>",
        "@builtin(position)",
        "workgroupBarrier();",
        "discard;",
        "fn f() {}",
        "f32",
        "i32(",
        "select(",
        " ",
    ];
    prop_oneof![
        (any::<usize>(), 1usize..20).prop_map(|(at, len)| Mutation::Delete { at, len }),
        (any::<usize>(), prop::sample::select(snippets))
            .prop_map(|(at, text)| Mutation::Insert { at, text }),
        (any::<usize>(), 1usize..40).prop_map(|(at, len)| Mutation::Duplicate { at, len }),
    ]
}

fn apply(source: &str, mutations: &[Mutation]) -> String {
    let mut s: Vec<char> = source.chars().collect();
    for m in mutations {
        let n = s.len().max(1);
        match *m {
            Mutation::Delete { at, len } => {
                let at = at % n;
                let end = (at + len).min(s.len());
                s.drain(at.min(s.len())..end);
            }
            Mutation::Insert { at, text } => {
                let at = at % n;
                let at = at.min(s.len());
                s.splice(at..at, text.chars());
            }
            Mutation::Duplicate { at, len } => {
                let at = (at % n).min(s.len());
                let end = (at + len).min(s.len());
                let piece: Vec<char> = s[at..end].to_vec();
                s.splice(at..at, piece);
            }
        }
    }
    s.into_iter().collect()
}

/// Parse, compile every entry point, and run compute ones; every failure
/// must be an error value.
fn exercise(source: &str) {
    let Ok(module) = ShaderModule::parse("mutated.wgsl", source) else {
        return;
    };
    for (entry, stage) in module.entry_points() {
        let Ok(program) = compile(&module, Some(&entry), &CompileOptions::default()) else {
            continue;
        };
        if stage != Stage::Compute {
            continue;
        }
        let mut buffers: Vec<Buffer> = program
            .memories
            .iter()
            .filter(|m| m.kind != MemoryKind::Workgroup)
            .filter_map(|m| {
                let (g, b) = m.binding?;
                Some(Buffer::zeroed(
                    g,
                    b,
                    (m.min_size as usize + 64).min(1 << 20),
                ))
            })
            .collect();
        let options = ComputeOptions {
            budget: 20_000,
            ..ComputeOptions::default()
        };
        let _ = dispatch(&program, &mut buffers, [2, 1, 1], &options);
    }
}

proptest! {
    #![proptest_config(ProptestConfig { cases: 300, ..ProptestConfig::default() })]

    #[test]
    fn mutated_shaders_never_panic(
        pick in any::<prop::sample::Index>(),
        mutations in prop::collection::vec(mutation(), 1..4),
    ) {
        let shaders = shipped_shaders();
        let source = apply(&shaders[pick.index(shaders.len())], &mutations);
        let result = std::panic::catch_unwind(|| exercise(&source));
        prop_assert!(result.is_ok(), "panicked on:\n{source}");
    }
}
