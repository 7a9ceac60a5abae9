//! Golden disassembly: every `tests/wgsl/<name>.wgsl` is compiled (each of
//! its entry points) and the text of `wgsim_vm::disasm::disassemble` is
//! compared with `tests/snapshots/disasm__<name>.snap`.
//!
//! After a deliberate change of the lowering, rewrite the snapshots with
//! `INSTA_UPDATE=always cargo test -p wgsim-compiler --test disasm` (or
//! `cargo insta review`) and read the diff.

use wgsim_compiler::{compile, CompileOptions, ShaderModule};

fn disassemble_file(name: &str) -> String {
    let path = format!("{}/tests/wgsl/{name}.wgsl", env!("CARGO_MANIFEST_DIR"));
    let source = std::fs::read_to_string(&path).unwrap_or_else(|e| panic!("{path}: {e}"));
    let file = format!("{name}.wgsl");
    let module = ShaderModule::parse(&file, &source).unwrap_or_else(|e| panic!("{e}"));
    let mut out = String::new();
    for (entry, _) in module.entry_points() {
        let program = compile(&module, Some(&entry), &CompileOptions::default())
            .unwrap_or_else(|e| panic!("{e}"));
        program.verify().expect("compiled programs verify");
        out.push_str(&wgsim_vm::disasm::disassemble(&program, Some(&source)));
    }
    out
}

macro_rules! golden {
    ($($name:ident),* $(,)?) => {$(
        #[test]
        fn $name() {
            insta::assert_snapshot!(stringify!($name), disassemble_file(stringify!($name)));
        }
    )*};
}

golden!(
    f16,
    clip_distances,
    subgroups,
    texture_gather,
    arithmetic,
    vectors_matrices,
    structs_arrays,
    if_else,
    loops,
    switch,
    functions,
    memory_atomics,
    fragment_io,
    derivatives,
    texture_sampling,
    texture_load_store,
);
