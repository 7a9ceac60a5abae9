//! The register allocator (`CompileOptions::share_registers`) changes no
//! result: every compute shader the project ships or tests runs to the same
//! bits (and the same errors) with registers shared and without, at two
//! warp widths; a loop-heavy kernel matches a Rust model; and sharing
//! actually shrinks the register file. (Rendering is covered by the scene
//! goldens, which were recorded before registers were shared.)

use std::path::{Path, PathBuf};
use wgsim_compiler::{compile, CompileOptions, ShaderModule};
use wgsim_runtime::compute::{dispatch, Buffer, ComputeOptions};
use wgsim_vm::bytecode::{Program, Stage};

fn wgsl_files(dir: &Path, out: &mut Vec<PathBuf>) {
    let mut entries: Vec<_> = std::fs::read_dir(dir).unwrap().flatten().collect();
    entries.sort_by_key(|e| e.path());
    for e in entries {
        let path = e.path();
        if path.is_dir() {
            wgsl_files(&path, out);
        } else if path.extension().is_some_and(|x| x == "wgsl") {
            out.push(path);
        }
    }
}

fn options(share_registers: bool) -> CompileOptions {
    CompileOptions {
        share_registers,
        ..CompileOptions::default()
    }
}

/// A storage or uniform buffer for every binding of `program`, filled with
/// small integers and floats.
fn buffers(program: &Program) -> Vec<Buffer> {
    program
        .memories
        .iter()
        .filter_map(|m| {
            let (group, binding) = m.binding?;
            let size = m.min_size as usize + m.runtime_stride.unwrap_or(0) as usize * 300;
            let words: Vec<u32> = (0..size.div_ceil(4).max(1))
                .map(|i| {
                    if i % 2 == 0 {
                        (i as u32 * 37) % 101
                    } else {
                        (i as f32 * 0.125 - 3.0).to_bits()
                    }
                })
                .collect();
            Some(Buffer::from_u32(group, binding, &words))
        })
        .collect()
}

/// Buffers and statistics after a dispatch, or the error's message.
fn run(program: &Program, warp_size: usize) -> Result<(Vec<Buffer>, u64, u64), String> {
    let mut bufs = buffers(program);
    let options = ComputeOptions {
        warp_size,
        // The endless-loop test shader stops soon.
        budget: 200_000,
        ..ComputeOptions::default()
    };
    let report = dispatch(program, &mut bufs, [3, 2, 1], &options).map_err(|e| e.to_string())?;
    Ok((bufs, report.stats.issued, report.stats.active_lanes))
}

#[test]
fn every_compute_shader_runs_the_same_with_shared_registers() {
    let root = Path::new(env!("CARGO_MANIFEST_DIR"));
    let mut files = Vec::new();
    for dir in ["shaders", "tests/wgsl"] {
        wgsl_files(&root.join(dir), &mut files);
    }
    let mut checked = 0;
    for path in &files {
        let source = std::fs::read_to_string(path).unwrap();
        let Ok(module) = ShaderModule::parse(&path.to_string_lossy(), &source) else {
            continue;
        };
        for (entry, stage) in module.entry_points() {
            if stage != Stage::Compute {
                continue;
            }
            let shared = compile(&module, Some(&entry), &options(true));
            let own = compile(&module, Some(&entry), &options(false));
            let (shared, own) = match (shared, own) {
                (Ok(s), Ok(o)) => (s, o),
                (s, o) => {
                    assert_eq!(
                        s.err().map(|e| e.to_string()),
                        o.err().map(|e| e.to_string()),
                        "{}: `{entry}` compiles one way only",
                        path.display()
                    );
                    continue;
                }
            };
            assert_eq!(shared.code.len(), own.code.len());
            assert!(shared.num_regs <= own.num_regs);
            for warp_size in [1, 16] {
                assert_eq!(
                    run(&shared, warp_size),
                    run(&own, warp_size),
                    "{}: `{entry}` at warp size {warp_size}",
                    path.display()
                );
            }
            checked += 1;
        }
    }
    assert!(checked >= 15, "only {checked} compute entry points found");
}

const LOOPS: &str = r#"
@group(0) @binding(0) var<storage, read_write> out: array<u32, 64>;
// Its length is computed once, before the loop, and used only inside it.
@group(0) @binding(1) var<storage, read_write> trace: array<u32>;

@compute @workgroup_size(16)
fn main(@builtin(global_invocation_id) gid: vec3<u32>) {
    // (gid.y and gid.z are 0, but live to the end.)
    let i = gid.x + gid.y * gid.z;
    var acc = 0u;
    var carry = f32(i);
    for (var k = 0u; k < 6u + i % 3u; k++) {
        let t = carry * 1.5 + f32(k);
        if (t > 20.0) {
            carry = t * 0.25;
            continue;
        }
        let u = t + 1.0;
        switch (k % 3u) {
            case 0u: { acc += u32(u); }
            case 1u: { acc ^= u32(t) << 1u; }
            default: { acc += 7u; }
        }
        var inner = 0u;
        loop {
            let w = inner * 3u + k;
            inner += 1u;
            acc += w;
            continuing {
                break if inner >= k % 4u + 1u;
            }
        }
        carry = u - f32(acc % 7u);
        trace[i * 8u + k] = acc;
    }
    out[i] = acc + u32(carry) + gid.y + gid.z;
}
"#;

/// `LOOPS` for invocation `i`, in Rust: `out[i]` and `trace[i * 8 + k]`.
fn loops_model(i: u32, trace: &mut [u32]) -> u32 {
    let mut acc = 0u32;
    let mut carry = i as f32;
    let mut k = 0u32;
    while k < 6 + i % 3 {
        let t = carry * 1.5 + k as f32;
        if t > 20.0 {
            carry = t * 0.25;
            k += 1;
            continue;
        }
        let u = t + 1.0;
        match k % 3 {
            0 => acc = acc.wrapping_add(u as u32),
            1 => acc ^= (t as u32) << 1,
            _ => acc = acc.wrapping_add(7),
        }
        let mut inner = 0u32;
        loop {
            let w = inner * 3 + k;
            inner += 1;
            acc = acc.wrapping_add(w);
            if inner > k % 4 {
                break;
            }
        }
        carry = u - (acc % 7) as f32;
        trace[(i * 8 + k) as usize] = acc;
        k += 1;
    }
    acc.wrapping_add(carry as u32)
}

#[test]
fn loop_carried_values_survive_shared_registers() {
    let module = ShaderModule::parse("loops.wgsl", LOOPS).unwrap_or_else(|e| panic!("{e}"));
    let program = compile(&module, None, &options(true)).unwrap_or_else(|e| panic!("{e}"));
    let own = compile(&module, None, &options(false)).unwrap();
    assert!(program.num_regs < own.num_regs);
    let mut trace = vec![0u32; 64 * 8];
    let expected: Vec<u32> = (0..64).map(|i| loops_model(i, &mut trace)).collect();
    for warp_size in [1, 4, 16, 32] {
        let mut bufs = vec![
            Buffer::zeroed(0, 0, 64 * 4),
            Buffer::zeroed(0, 1, 64 * 8 * 4),
        ];
        let options = ComputeOptions {
            warp_size,
            ..ComputeOptions::default()
        };
        dispatch(&program, &mut bufs, [4, 1, 1], &options).unwrap();
        assert_eq!(bufs[0].words(), expected, "warp size {warp_size}");
        assert_eq!(bufs[1].words(), trace, "warp size {warp_size}");
    }
}

#[test]
fn sharing_shrinks_the_register_file() {
    let path = concat!(
        env!("CARGO_MANIFEST_DIR"),
        "/shaders/compute/blinn_phong.wgsl"
    );
    let source = std::fs::read_to_string(path).unwrap();
    let module = ShaderModule::parse(path, &source).unwrap();
    let shared = compile(&module, None, &options(true)).unwrap();
    let own = compile(&module, None, &options(false)).unwrap();
    // 184 registers without sharing, 85 with (when this was written).
    assert!(
        shared.num_regs * 10 < own.num_regs * 6,
        "{} registers shared, {} without",
        shared.num_regs,
        own.num_regs
    );
}
