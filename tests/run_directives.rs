//! File tests: every `tests/wgsl/*.wgsl` compute shader carries `//!` run
//! directives (see `wgsim_runtime::filetest` for the syntax); each is
//! compiled, run at every warp width and on three threads, and checked. All
//! runs must give bit-identical buffers (width 1 is the scalar reference),
//! and the buffers must match the `expect` lines. A file with
//! `subgroup-size N` runs at width N only (on one and three threads).

use std::path::Path;
use wgsim_compiler::{compile, CompileOptions, ShaderModule};
use wgsim_runtime::compute::{dispatch, Buffer, ComputeOptions};
use wgsim_runtime::filetest;
use wgsim_vm::exec::WIDTHS;

fn run_file(path: &Path) {
    let source = std::fs::read_to_string(path).unwrap();
    let at = path.display().to_string();
    let spec = filetest::parse(&at, &source).unwrap_or_else(|e| panic!("{e}"));
    let mut options = CompileOptions::default();
    options.overrides.extend(spec.overrides.iter().cloned());
    let result = ShaderModule::parse(&at, &source)
        .map_err(|d| d.to_string())
        .and_then(|m| compile(&m, spec.entry.as_deref(), &options).map_err(|d| d.to_string()));
    let program = match (result, &spec.error) {
        (Err(message), Some(want)) => {
            assert!(
                message.contains(want.as_str()),
                "{at}: error `{message}` lacks `{want}`"
            );
            return;
        }
        (Err(message), None) => panic!("{at}: {message}"),
        (Ok(p), _) => p,
    };
    let mut reference: Option<Vec<Buffer>> = None;
    // Every width on one thread, then width 32 on three threads (the file
    // tests are free of races between workgroups, so all must agree).
    let configs: Vec<(usize, usize)> = match spec.subgroup_size {
        Some(n) => vec![(n, 1), (n, 3)],
        None => WIDTHS.iter().map(|&w| (w, 1)).chain([(32, 3)]).collect(),
    };
    for (w, threads) in configs {
        let mut buffers = spec.buffers.clone();
        let mut options = ComputeOptions {
            warp_size: w,
            threads,
            ..ComputeOptions::default()
        };
        if let Some(b) = spec.budget {
            options.budget = b;
        }
        let run = dispatch(&program, &mut buffers, spec.dispatch, &options);
        match (run, &spec.error) {
            (Err(e), Some(want)) => {
                let message = e.to_string();
                assert!(
                    message.contains(want.as_str()),
                    "{at} (warp {w}): error `{message}` lacks `{want}`"
                );
                continue;
            }
            (Err(e), None) => panic!("{at} (warp {w}): {e}"),
            (Ok(_), Some(want)) => panic!("{at} (warp {w}): expected an error with `{want}`"),
            (Ok(_), None) => {}
        }
        match &reference {
            None => reference = Some(buffers.clone()),
            Some(r) => {
                for (a, b) in r.iter().zip(&buffers) {
                    assert_eq!(
                        a.words(),
                        b.words(),
                        "{at}: warp {w} ({threads} threads) differs from the first run at @group({}) @binding({})",
                        a.group,
                        a.binding
                    );
                }
            }
        }
        for e in &spec.expects {
            let buf = buffers
                .iter()
                .find(|x| x.group == e.group && x.binding == e.binding)
                .unwrap_or_else(|| panic!("{}: no buffer {}:{}", e.at, e.group, e.binding));
            if let Err(message) = e.check(&buf.words()) {
                panic!("{message} (warp {w}, {threads} threads)");
            }
        }
    }
}

#[test]
fn wgsl_file_tests() {
    let dir = Path::new(env!("CARGO_MANIFEST_DIR")).join("tests/wgsl");
    let mut files: Vec<_> = std::fs::read_dir(&dir)
        .unwrap()
        .map(|e| e.unwrap().path())
        .filter(|p| p.extension().is_some_and(|e| e == "wgsl"))
        .collect();
    files.sort();
    assert!(!files.is_empty(), "no tests in {}", dir.display());
    let mut failures = Vec::new();
    for f in &files {
        if let Err(e) = std::panic::catch_unwind(|| run_file(f)) {
            let msg = e
                .downcast_ref::<String>()
                .cloned()
                .or_else(|| e.downcast_ref::<&str>().map(|s| s.to_string()));
            failures.push(msg.unwrap_or_default());
        }
    }
    assert!(
        failures.is_empty(),
        "{} of {} files failed:\n{}",
        failures.len(),
        files.len(),
        failures.join("\n")
    );
}
