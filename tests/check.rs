//! `wgsim check`: one line per entry point (ok, unsupported: FEATURE,
//! error: file:line:col: message), a summary, `--json`, and its exit
//! status, over files a user might hand it (good, unsupported, invalid,
//! missing).

use std::process::Command;

fn scratch(files: &[(&str, &str)]) -> std::path::PathBuf {
    let dir = std::path::Path::new(env!("CARGO_TARGET_TMPDIR")).join("check");
    let _ = std::fs::remove_dir_all(&dir);
    std::fs::create_dir_all(&dir).unwrap();
    for (name, text) in files {
        std::fs::write(dir.join(name), text).unwrap();
    }
    dir
}

const OK: &str = "override scale: f32;
@group(0) @binding(0) var<storage, read_write> out: array<f32>;
@compute @workgroup_size(8) fn main(@builtin(global_invocation_id) id: vec3<u32>) {
    out[id.x] = f32(id.x) * scale;
}
@vertex fn vs() -> @builtin(position) vec4<f32> { return vec4<f32>(0.0); }
";

const DOUBLE: &str = "@group(0) @binding(0) var<storage, read_write> o: array<f32>;
@compute @workgroup_size(1) fn fs() {
    let h: f64 = 1.5lf; o[0] = f32(h * h);
}
@fragment fn plain() -> @location(0) vec4<f32> { return vec4<f32>(1.0); }
";

const BAD: &str = "@compute @workgroup_size(1) fn main() { let x: u32 = 1.5; }\n";

fn check(dir: &std::path::Path, files: &[&str], json: bool) -> (i32, String) {
    let mut cmd = Command::new(env!("CARGO_BIN_EXE_wgsim"));
    cmd.current_dir(dir).arg("check").args(files);
    if json {
        cmd.arg("--json");
    }
    let out = cmd.output().unwrap();
    assert!(
        out.stderr.is_empty(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    (
        out.status.code().unwrap(),
        String::from_utf8(out.stdout).unwrap(),
    )
}

#[test]
fn each_entry_point_gets_a_line_and_the_run_a_summary() {
    let dir = scratch(&[("ok.wgsl", OK), ("double.wgsl", DOUBLE), ("bad.wgsl", BAD)]);
    let (code, text) = check(&dir, &["ok.wgsl"], false);
    assert_eq!(code, 0, "{text}");
    assert_eq!(
        text,
        "ok.wgsl: main (compute): ok\nok.wgsl: vs (vertex): ok\n2 entry points in 1 files: 2 ok, 0 unsupported, 0 errors\n",
        "an override without a default still compiles (its value comes with the pipeline)"
    );
    let (code, text) = check(
        &dir,
        &["ok.wgsl", "double.wgsl", "bad.wgsl", "missing.wgsl"],
        false,
    );
    assert_eq!(code, 1, "{text}");
    let lines: Vec<&str> = text.lines().collect();
    assert_eq!(
        lines[2], "double.wgsl: fs (compute): unsupported: f64 (double.wgsl:3:18)",
        "{text}"
    );
    assert_eq!(lines[3], "double.wgsl: plain (fragment): ok");
    assert!(
        lines[4].starts_with("bad.wgsl: error: bad.wgsl:1:"),
        "a naga diagnostic with its place: {text}"
    );
    assert!(
        lines[5].starts_with("missing.wgsl: error: cannot read missing.wgsl"),
        "{text}"
    );
    assert_eq!(
        lines[6],
        "4 entry points in 4 files: 3 ok, 1 unsupported, 2 errors"
    );
    assert!(
        !text.contains("panic") && !text.contains("internal"),
        "{text}"
    );
}

#[test]
fn json_names_every_entry_point_and_the_totals() {
    let dir = scratch(&[("ok.wgsl", OK), ("double.wgsl", DOUBLE)]);
    let (code, text) = check(&dir, &["ok.wgsl", "double.wgsl"], true);
    assert_eq!(code, 1);
    let v: serde_json::Value = serde_json::from_str(&text).unwrap();
    assert_eq!(v["summary"]["entry_points"], 4);
    assert_eq!(v["summary"]["ok"], 3);
    assert_eq!(v["summary"]["unsupported"], 1);
    let fs = &v["files"][1]["entry_points"][0];
    assert_eq!(fs["name"], "fs");
    assert_eq!(fs["stage"], "compute");
    assert_eq!(fs["status"], "unsupported");
    assert!(fs["message"].as_str().unwrap().starts_with("f64"));
}

#[test]
fn every_shipped_shader_checks_ok() {
    let root = env!("CARGO_MANIFEST_DIR");
    let mut files = Vec::new();
    let mut dirs = vec![std::path::PathBuf::from(root).join("shaders")];
    while let Some(d) = dirs.pop() {
        for e in std::fs::read_dir(&d).unwrap() {
            let p = e.unwrap().path();
            if p.is_dir() {
                dirs.push(p);
            } else if p.extension().is_some_and(|x| x == "wgsl") {
                files.push(p.display().to_string());
            }
        }
    }
    assert!(files.len() > 20, "{} shaders", files.len());
    let refs: Vec<&str> = files.iter().map(String::as_str).collect();
    let (code, text) = check(std::path::Path::new(root), &refs, false);
    assert_eq!(
        code,
        0,
        "{}",
        text.lines()
            .filter(|l| !l.ends_with(": ok"))
            .collect::<Vec<_>>()
            .join("\n")
    );
}
