//! End-to-end tests of the `wgsim` command line: outputs, and a clear error
//! (never a panic) for every kind of bad input.

use std::path::{Path, PathBuf};
use std::process::{Command, Output};

fn wgsim(args: &[&str]) -> Output {
    Command::new(env!("CARGO_BIN_EXE_wgsim"))
        .args(args)
        .current_dir(env!("CARGO_MANIFEST_DIR"))
        .output()
        .expect("run wgsim")
}

fn stdout(o: &Output) -> String {
    String::from_utf8_lossy(&o.stdout).into_owned()
}

fn stderr(o: &Output) -> String {
    String::from_utf8_lossy(&o.stderr).into_owned()
}

/// A scratch file with `contents`, unique to the test.
fn scratch(name: &str, contents: &str) -> PathBuf {
    let dir = Path::new(env!("CARGO_TARGET_TMPDIR")).join("cli");
    std::fs::create_dir_all(&dir).unwrap();
    let path = dir.join(name);
    std::fs::write(&path, contents).unwrap();
    path
}

const SQUARES: &str = "@group(0) @binding(0) var<storage, read_write> out: array<u32>;\n\
@compute @workgroup_size(4)\n\
fn main(@builtin(global_invocation_id) id: vec3<u32>) {\n\
    out[id.x] = id.x * id.x;\n\
}\n";

#[test]
fn compute_json_prints_every_word() {
    let shader = scratch("squares.wgsl", SQUARES);
    let o = wgsim(&[
        "compute",
        shader.to_str().unwrap(),
        "--dispatch",
        "2",
        "--buffer",
        "0:0:32",
        "--json",
        "--stats",
    ]);
    assert!(o.status.success(), "{}", stderr(&o));
    let v: serde_json::Value = serde_json::from_str(&stdout(&o)).unwrap();
    assert_eq!(v["buffers"][0]["group"], 0);
    assert_eq!(v["buffers"][0]["binding"], 0);
    assert_eq!(
        v["buffers"][0]["u32"],
        serde_json::json!([0, 1, 4, 9, 16, 25, 36, 49])
    );
    assert_eq!(v["stats"]["invocations"], 8);
    assert_eq!(v["stats"]["warp_size"], 32);
}

#[test]
fn compute_json_always_carries_the_counters() {
    let shader = scratch("squares4.wgsl", SQUARES);
    let o = wgsim(&[
        "compute",
        shader.to_str().unwrap(),
        "--dispatch",
        "3",
        "--buffer",
        "0:0:48",
        "--json",
        "--warp-size",
        "4",
    ]);
    assert!(o.status.success(), "{}", stderr(&o));
    let v: serde_json::Value = serde_json::from_str(&stdout(&o)).unwrap();
    assert_eq!(v["stats"]["invocations"], 12);
    assert_eq!(v["stats"]["warp_size"], 4);
    assert_eq!(v["stats"]["warps"], 3);
    assert_eq!(v["stats"]["simd_efficiency"], 1.0);
}

#[test]
fn compute_reads_buffers_from_files_and_prints_text() {
    let shader = scratch(
        "double.wgsl",
        "@group(0) @binding(0) var<storage, read_write> v: array<f32>;\n\
         @compute @workgroup_size(2) fn main(@builtin(global_invocation_id) id: vec3<u32>) { v[id.x] *= 2.0; }\n",
    );
    let data: Vec<u8> = [1.5f32, -3.0]
        .iter()
        .flat_map(|f| f.to_le_bytes())
        .collect();
    let file = scratch("double.bin", "");
    std::fs::write(&file, data).unwrap();
    let binding = format!("0:0={}", file.display());
    let o = wgsim(&[
        "compute",
        shader.to_str().unwrap(),
        "--dispatch",
        "1",
        "--buffer",
        &binding,
        "--warp-size",
        "1",
    ]);
    assert!(o.status.success(), "{}", stderr(&o));
    let out = stdout(&o);
    assert!(
        out.contains("@group(0) @binding(0) v: array<f32> (8 bytes)"),
        "{out}"
    );
    assert!(out.contains(" 3 ") && out.contains("-6"), "{out}");
}

#[test]
fn stats_show_divergence_per_branch() {
    let o = wgsim(&[
        "compute",
        "shaders/compute/mandelbrot.wgsl",
        "--dispatch",
        "4,4",
        "--buffer",
        "0:0:262144",
        "--stats",
    ]);
    assert!(o.status.success(), "{}", stderr(&o));
    let err = stderr(&o);
    assert!(err.contains("SIMD efficiency"), "{err}");
    assert!(err.contains("break if"), "{err}");
    assert!(err.contains("divergent"), "{err}");
}

#[test]
fn missing_binding_names_group_binding_and_type() {
    let shader = scratch("squares2.wgsl", SQUARES);
    let o = wgsim(&["compute", shader.to_str().unwrap(), "--dispatch", "1"]);
    assert_eq!(o.status.code(), Some(1));
    let err = stderr(&o);
    assert!(err.contains("@group(0) @binding(0)"), "{err}");
    assert!(err.contains("out: array<u32>"), "{err}");
    assert!(!err.contains("panicked"), "{err}");
}

#[test]
fn wgsl_errors_show_file_line_and_excerpt() {
    let shader = scratch(
        "broken.wgsl",
        "@compute @workgroup_size(1)\nfn main() {\n    let x: u32 = 1.5;\n}\n",
    );
    let o = wgsim(&["compute", shader.to_str().unwrap(), "--dispatch", "1"]);
    assert_eq!(o.status.code(), Some(1));
    let err = stderr(&o);
    assert!(err.contains("broken.wgsl:3:"), "{err}");
    assert!(err.contains("let x: u32 = 1.5;"), "{err}");
}

#[test]
fn bad_arguments_get_one_line_errors() {
    let shader = scratch("squares3.wgsl", SQUARES);
    let s = shader.to_str().unwrap();
    let cases: [(&[&str], &str); 7] = [
        (&["compute", s, "--dispatch", "x"], "--dispatch x"),
        (
            &["compute", s, "--dispatch", "1", "--buffer", "0:0"],
            "--buffer 0:0",
        ),
        (
            &["compute", s, "--dispatch", "1", "--buffer", "0:0:abc"],
            "size `abc`",
        ),
        (
            &[
                "compute",
                s,
                "--dispatch",
                "1",
                "--buffer",
                "0:0=/nonexistent/file",
            ],
            "cannot read",
        ),
        (
            &["compute", s, "--dispatch", "1", "--warp-size", "3"],
            "--warp-size 3",
        ),
        (
            &["compute", "/nonexistent.wgsl", "--dispatch", "1"],
            "cannot read shader",
        ),
        (
            &["compute", s, "--dispatch", "70000", "--buffer", "0:0:4"],
            "maxComputeWorkgroupsPerDimension of 65535",
        ),
    ];
    for (args, want) in cases {
        let o = wgsim(args);
        assert_eq!(o.status.code(), Some(1), "{args:?}");
        let err = stderr(&o);
        assert!(err.contains(want), "{args:?}: {err}");
        assert!(!err.contains("panicked"), "{args:?}: {err}");
    }
}

#[test]
fn endless_loop_error_names_the_line() {
    let shader = scratch(
        "spin.wgsl",
        "@group(0) @binding(0) var<storage, read_write> out: array<u32>;\n\
         @compute @workgroup_size(1)\n\
         fn spin() {\n\
         \x20   var i = 0u;\n\
         \x20   loop { i += 1u; }\n\
         }\n",
    );
    let o = wgsim(&[
        "compute",
        shader.to_str().unwrap(),
        "--dispatch",
        "1",
        "--buffer",
        "0:0:4",
        "--budget",
        "10000",
    ]);
    assert_eq!(o.status.code(), Some(1));
    let err = stderr(&o);
    assert!(err.contains("spin.wgsl:5:"), "{err}");
    assert!(err.contains("entry point `spin`"), "{err}");
    assert!(err.contains("global_invocation_id = (0, 0, 0)"), "{err}");
}

#[test]
fn disasm_prints_source_lines_beside_instructions() {
    let o = wgsim(&["disasm", "shaders/compute/mandelbrot.wgsl"]);
    assert!(o.status.success(), "{}", stderr(&o));
    let out = stdout(&o);
    assert!(
        out.contains("break if n >= MAX_ITER || dot(z, z) > 4.0;"),
        "{out}"
    );
    assert!(out.contains("break_if r"), "{out}");
    assert!(out.contains("end_loop"), "{out}");
}

#[test]
fn precision_modes_change_float_builtins_and_bad_ones_are_errors() {
    let shader = scratch(
        "sines.wgsl",
        "@group(0) @binding(0) var<storage, read_write> out: array<f32>;\n\
         @compute @workgroup_size(64)\n\
         fn main(@builtin(global_invocation_id) id: vec3<u32>) {\n\
             out[id.x] = sin(f32(id.x) * 0.05) + exp2(f32(id.x) * 0.1);\n\
         }\n",
    );
    let run = |extra: &[&str]| {
        let mut args = vec![
            "compute",
            shader.to_str().unwrap(),
            "--dispatch",
            "1",
            "--buffer",
            "0:0:256",
            "--json",
        ];
        args.extend_from_slice(extra);
        let o = wgsim(&args);
        assert!(o.status.success(), "{}", stderr(&o));
        let v: serde_json::Value = serde_json::from_str(&stdout(&o)).unwrap();
        v["buffers"][0]["u32"].clone()
    };
    let spec = run(&[]);
    assert_eq!(spec, run(&["--precision", "spec"]));
    let fast = run(&["--precision", "fast"]);
    let exact = run(&["--precision", "exact"]);
    assert_ne!(spec, fast);
    assert_ne!(fast, exact);
    // Every mode is close to the true value; fast the least.
    let words = |v: &serde_json::Value| -> Vec<f32> {
        v.as_array()
            .unwrap()
            .iter()
            .map(|w| f32::from_bits(w.as_u64().unwrap() as u32))
            .collect()
    };
    for (i, (f, e)) in words(&fast).iter().zip(words(&exact)).enumerate() {
        assert!((f - e).abs() <= 0.01 * e.abs().max(1.0), "{i}: {f} vs {e}");
    }
    let o = wgsim(&[
        "compute",
        shader.to_str().unwrap(),
        "--dispatch",
        "1",
        "--buffer",
        "0:0:256",
        "--precision",
        "sloppy",
    ]);
    assert!(!o.status.success());
    assert!(stderr(&o).contains("--precision sloppy"), "{}", stderr(&o));
}

/// Flags of a bare shader given with a scene file are refused by `render`
/// and `debug` alike, naming the flag, before anything is loaded.
#[test]
fn bare_shader_flags_are_refused_with_a_scene() {
    for (command, flag, value) in [
        (
            ["render", "-o", "/dev/null"].as_slice(),
            "--override",
            "x=1",
        ),
        (&["render", "-o", "/dev/null"], "--vertex-entry", "vs"),
        (
            &["debug", "--pixel", "1,1", "--commands", "/dev/null"],
            "--entry",
            "fs",
        ),
        (
            &["debug", "--pixel", "1,1", "--commands", "/dev/null"],
            "--fragment-entry",
            "fs",
        ),
    ] {
        let mut args = vec![command[0], "shaders/scenes/lit.toml"];
        args.extend(&command[1..]);
        args.extend([flag, value]);
        let o = wgsim(&args);
        assert!(!o.status.success(), "{args:?}");
        assert!(
            stderr(&o).contains(&format!("{flag} applies to a bare shader")),
            "{args:?}: {}",
            stderr(&o)
        );
    }
}

#[test]
fn compute_prints_an_f16_buffer_as_halves() {
    let shader = scratch(
        "halves.wgsl",
        "enable f16;
@group(0) @binding(0) var<storage, read_write> out: array<f16>;
@compute @workgroup_size(4)
fn main(@builtin(local_invocation_index) i: u32) {
    out[i] = f16(i) * 0.5h - 0.25h;
}
",
    );
    let o = wgsim(&[
        "compute",
        shader.to_str().unwrap(),
        "--dispatch",
        "1",
        "--buffer",
        "0:0:8",
    ]);
    assert!(o.status.success(), "{}", stderr(&o));
    let text = stdout(&o);
    assert!(text.contains("out: array<f16> (8 bytes)"), "{text}");
    let row = text
        .lines()
        .find(|l| l.trim_start().starts_with("[    0]"))
        .unwrap();
    let values: Vec<&str> = row.split_whitespace().skip(2).collect();
    assert_eq!(values, ["-0.25", "0.25", "0.75", "1.25"], "{text}");
}
