//! Budgets end runaway work with an error naming the invocation, the loop
//! and the limit: the instruction budget counts per invocation (not per
//! warp over a whole dispatch), a stop request (a timeout, Ctrl-C) ends a
//! run between workgroups or inside a loop, and the command line's
//! `--max-steps` and `--timeout` set them.

use std::process::Command;
use std::sync::Arc;
use wgsim_compiler::{compile, CompileOptions, ShaderModule};
use wgsim_runtime::compute::{dispatch, Buffer, ComputeOptions};
use wgsim_runtime::render::attachment::ColorAttachment;
use wgsim_runtime::render::{draw_bare, RenderOptions};
use wgsim_runtime::RuntimeError;
use wgsim_vm::bytecode::Program;
use wgsim_vm::exec::{Stop, StopReason};

fn program(source: &str, entry: Option<&str>) -> Program {
    let module = ShaderModule::parse("budget.wgsl", source).unwrap();
    compile(&module, entry, &CompileOptions::default()).unwrap()
}

/// Each invocation loops `n` times (n from the buffer's first word).
const COUNTED: &str = "@group(0) @binding(0) var<storage, read_write> out: array<u32>;
@compute @workgroup_size(4)
fn main(@builtin(global_invocation_id) id: vec3<u32>) {
    var i = 0u;
    loop {
        if (i >= out[0]) { break; }
        i += 1u;
    }
    out[id.x + 1u] = i;
}
";

fn counted(n: u32, groups: u32, budget: u64, stop: Option<Arc<Stop>>) -> Result<(), RuntimeError> {
    let p = program(COUNTED, None);
    let mut words = vec![0u32; 1 + 4 * groups as usize];
    words[0] = n;
    let mut buffers = vec![Buffer::from_u32(0, 0, &words)];
    let options = ComputeOptions {
        budget,
        stop,
        warp_size: 4,
        ..ComputeOptions::default()
    };
    dispatch(&p, &mut buffers, [groups, 1, 1], &options).map(|_| ())
}

#[test]
fn the_budget_counts_per_invocation_not_per_dispatch() {
    // One invocation needs a few hundred instructions for 50 iterations;
    // 200 workgroups together need far more than the budget of 2000.
    counted(50, 200, 2000, None).unwrap();
    // 5000 iterations do not fit in it.
    let e = counted(5000, 2, 2000, None).unwrap_err().to_string();
    assert!(e.contains("ran more than 2000 instructions"), "{e}");
    assert!(e.contains("global_invocation_id = (0, 0, 0)"), "{e}");
    assert!(e.contains("the loop at line 5"), "{e}");
    // 0: no limit.
    counted(5000, 1, 0, None).unwrap();
}

#[test]
fn a_requested_stop_ends_the_dispatch_with_how_far_it_got() {
    let stop = Arc::new(Stop::new());
    stop.request(StopReason::Timeout);
    let e = counted(0, 10, 0, Some(stop.clone())).unwrap_err();
    assert!(
        matches!(
            e,
            RuntimeError::Stopped {
                reason: StopReason::Timeout,
                ..
            }
        ),
        "{e}"
    );
    assert!(e.to_string().contains("0 of 10 workgroups"), "{e}");
    // A later request keeps the first reason.
    stop.request(StopReason::Interrupted);
    assert_eq!(stop.reason(), Some(StopReason::Timeout));
}

#[test]
fn a_stop_ends_an_endless_loop_inside_the_warp() {
    let stop = Arc::new(Stop::new());
    let watcher = stop.clone();
    let t = std::thread::spawn(move || {
        std::thread::sleep(std::time::Duration::from_millis(50));
        watcher.request(StopReason::Interrupted);
    });
    // An endless loop with no instruction budget: only the stop ends it.
    let e = counted(u32::MAX, 1, 0, Some(stop)).unwrap_err().to_string();
    t.join().unwrap();
    assert!(e.contains("stopped: interrupted"), "{e}");
    assert!(e.contains("budget.wgsl:5:"), "{e}");
}

const RENDER: &str = "
@vertex fn vs(@builtin(vertex_index) i: u32) -> @builtin(position) vec4<f32> {
    let x = f32(i & 1u) * 4.0 - 1.0;
    let y = f32(i >> 1u) * 4.0 - 1.0;
    var k = 0u;
    loop { if (i == 7u) { break; } if (i == 1u && k == 9u) { break; } k += 1u; if (i != 1u) { break; } }
    return vec4<f32>(x, y, 0.0, 1.0);
}
@fragment fn fs(@builtin(position) p: vec4<f32>) -> @location(0) vec4<f32> {
    var k = 0.0;
    loop { if (p.x > 1000.0) { break; } k += 1.0; if (p.x < 2.0 && p.y < 1.0) { continue; } break; }
    return vec4<f32>(k, 0.0, 0.0, 1.0);
}
";

#[test]
fn render_budgets_name_the_vertex_or_the_pixel() {
    let vs = program(RENDER, Some("vs"));
    let fs = program(RENDER, Some("fs"));
    let mut target = ColorAttachment::new(wgpu_types::TextureFormat::Rgba8Unorm, 8, 8, 1).unwrap();
    let options = RenderOptions {
        budget: 5000,
        parallel: false,
        ..RenderOptions::default()
    };
    // Vertex 1 loops 9 times: within the budget; the fragments at x < 2
    // of the first row loop forever.
    let e = draw_bare(&vs, &fs, 3, &mut target, &options)
        .unwrap_err()
        .to_string();
    assert!(e.contains("entry point `fs`"), "{e}");
    assert!(
        e.contains("the fragment at pixel (0, 0)") || e.contains("the fragment at pixel (1, 0)"),
        "{e}"
    );
    assert!(e.contains("ran more than 5000 instructions"), "{e}");
}

#[test]
fn a_vertex_shader_loop_names_the_vertex() {
    let src = RENDER.replace("if (i == 1u && k == 9u) { break; }", "");
    let vs = program(&src, Some("vs"));
    let fs = program(&src, Some("fs"));
    let mut target = ColorAttachment::new(wgpu_types::TextureFormat::Rgba8Unorm, 8, 8, 1).unwrap();
    let options = RenderOptions {
        budget: 5000,
        ..RenderOptions::default()
    };
    let e = draw_bare(&vs, &fs, 3, &mut target, &options)
        .unwrap_err()
        .to_string();
    assert!(
        e.contains("entry point `vs`, vertex 1 of instance 0"),
        "{e}"
    );
}

fn wgsim(args: &[&str]) -> std::process::Output {
    Command::new(env!("CARGO_BIN_EXE_wgsim"))
        .args(args)
        .output()
        .expect("run wgsim")
}

fn scratch(name: &str, text: &str) -> String {
    let dir = std::path::Path::new(env!("CARGO_TARGET_TMPDIR")).join("budgets");
    std::fs::create_dir_all(&dir).unwrap();
    let path = dir.join(name);
    std::fs::write(&path, text).unwrap();
    path.to_str().unwrap().to_string()
}

const SPIN: &str = "@group(0) @binding(0) var<storage, read_write> out: array<u32>;
@compute @workgroup_size(1)
fn spin() {
    var i = 0u;
    loop { i += 1u; out[0] = i; }
}
";

#[test]
fn max_steps_and_timeout_end_endless_loops_on_the_command_line() {
    let s = scratch("spin.wgsl", SPIN);
    let base = ["compute", &s, "--dispatch", "1", "--buffer", "0:0:4"];
    let run = |extra: &[&str]| {
        let o = wgsim(&[&base[..], extra].concat());
        (
            o.status.code(),
            String::from_utf8_lossy(&o.stderr).into_owned(),
        )
    };
    let (code, err) = run(&["--max-steps", "1000"]);
    assert_eq!(code, Some(1), "{err}");
    assert!(err.contains("spin.wgsl:5:5"), "{err}");
    assert!(err.contains("ran more than 1000 instructions"), "{err}");
    // `--budget` is the older spelling.
    let (code, err) = run(&["--budget", "1000"]);
    assert_eq!(code, Some(1), "{err}");
    assert!(err.contains("ran more than 1000 instructions"), "{err}");
    // No instruction limit: the time limit ends it.
    let (code, err) = run(&["--max-steps", "0", "--timeout", "0.2"]);
    assert_eq!(code, Some(1), "{err}");
    assert!(
        err.contains("took longer than its time limit (--timeout)"),
        "{err}"
    );
    for bad in ["-1", "nan", "inf", "x"] {
        let (code, err) = run(&[&format!("--timeout={bad}")]);
        assert!(matches!(code, Some(1 | 2)), "{bad}: {err}");
        assert!(err.contains("--timeout"), "{bad}: {err}");
    }
}

#[test]
fn a_huge_dispatch_ends_at_its_timeout() {
    let s = scratch(
        "many.wgsl",
        "@group(0) @binding(0) var<storage, read_write> out: array<u32>;
@compute @workgroup_size(1) fn main() { out[0] += 1u; }
",
    );
    let o = wgsim(&[
        "compute",
        &s,
        "--dispatch",
        "65535,65535,65535",
        "--buffer",
        "0:0:4",
        "--timeout",
        "0.3",
    ]);
    let err = String::from_utf8_lossy(&o.stderr);
    assert_eq!(o.status.code(), Some(1), "{err}");
    assert!(err.contains("workgroups"), "{err}");
    assert!(err.contains("--timeout"), "{err}");
}

/// Run wgsim with `args`, send it SIGINT after 0.7 s (its handler is
/// installed before the run starts), and wait for it.
#[cfg(unix)]
fn interrupted(args: &[&str]) -> std::process::Output {
    let child = Command::new(env!("CARGO_BIN_EXE_wgsim"))
        .args(args)
        .stderr(std::process::Stdio::piped())
        .stdout(std::process::Stdio::piped())
        .spawn()
        .unwrap();
    std::thread::sleep(std::time::Duration::from_millis(700));
    // SAFETY: sending a signal to our own child process.
    unsafe { libc::kill(child.id() as libc::pid_t, libc::SIGINT) };
    child.wait_with_output().unwrap()
}

#[cfg(unix)]
#[test]
fn ctrl_c_stops_a_run_cleanly_and_writes_nothing() {
    let s = scratch("spin_int.wgsl", SPIN);
    let o = interrupted(&[
        "compute",
        &s,
        "--dispatch",
        "1",
        "--buffer",
        "0:0:4",
        "--max-steps",
        "0",
        "--timeout",
        "0",
    ]);
    let err = String::from_utf8_lossy(&o.stderr);
    assert_eq!(o.status.code(), Some(130), "{err}");
    assert!(err.contains("stopped: interrupted"), "{err}");
    assert!(
        o.stdout.is_empty(),
        "{}",
        String::from_utf8_lossy(&o.stdout)
    );
}

/// `wgsim debug` with the commands `commands` (one per line) on `SPIN`.
fn debug_spin(name: &str, commands: &str, extra: &[&str]) -> std::process::Output {
    let args = debug_spin_args(name, commands, extra);
    wgsim(&args.iter().map(String::as_str).collect::<Vec<_>>())
}

/// The arguments of [`debug_spin`].
fn debug_spin_args(name: &str, commands: &str, extra: &[&str]) -> Vec<String> {
    let s = scratch(&format!("{name}.wgsl"), SPIN);
    let c = scratch(&format!("{name}.txt"), commands);
    let base = [
        "debug",
        &s,
        "--global-id",
        "0",
        "--dispatch",
        "1",
        "--buffer",
        "0:0:4",
        "--commands",
        &c,
    ];
    [&base[..], extra]
        .concat()
        .into_iter()
        .map(String::from)
        .collect()
}

#[test]
fn the_debugger_ends_a_command_at_its_timeout_and_goes_on() {
    let o = debug_spin(
        "debug_timeout",
        "continue\nprint i\nstep\n",
        &["--timeout", "0.3"],
    );
    let out = String::from_utf8_lossy(&o.stdout);
    assert_eq!(o.status.code(), Some(0), "{out}");
    assert!(
        out.contains("stopped: `continue` ran longer than its time limit of 0.3 s (--timeout)"),
        "{out}"
    );
    // The session goes on from where the command stopped: `i` has counted.
    let printed = out
        .lines()
        .find_map(|l| l.strip_prefix("i = "))
        .unwrap_or_else(|| panic!("no value of i: {out}"));
    assert!(
        printed.trim_end_matches('u').parse::<u64>().unwrap() > 0,
        "{out}"
    );
    assert!(out.contains("(wgsim) step\n"), "{out}");
}

#[test]
fn the_debugger_counts_max_steps_over_the_whole_invocation() {
    let o = debug_spin(
        "debug_budget",
        "continue\ncontinue\nprint i\n",
        &["--max-steps", "1000"],
    );
    let out = String::from_utf8_lossy(&o.stdout);
    assert_eq!(o.status.code(), Some(0), "{out}");
    assert!(out.contains("ran more than 1000 instructions"), "{out}");
    assert!(out.contains("the loop at line 5"), "{out}");
    // Once stopped, it stays stopped: the second `continue` says so.
    assert!(out.contains("the invocation has finished"), "{out}");
}

#[test]
fn the_debugger_refuses_bad_limits_by_name() {
    for (flag, bad) in [
        ("--timeout", "-1"),
        ("--timeout", "nan"),
        ("--max-steps", "x"),
    ] {
        let o = debug_spin("debug_bad", "step\n", &[&format!("{flag}={bad}")]);
        let err = String::from_utf8_lossy(&o.stderr);
        assert!(
            matches!(o.status.code(), Some(1 | 2)),
            "{flag} {bad}: {err}"
        );
        assert!(err.contains(flag), "{flag} {bad}: {err}");
    }
}

#[cfg(unix)]
#[test]
fn ctrl_c_ends_a_debugger_command_and_the_transcript() {
    let args = debug_spin_args(
        "debug_int",
        "continue\nprint i\n",
        &["--max-steps", "0", "--timeout", "0"],
    );
    let o = interrupted(&args.iter().map(String::as_str).collect::<Vec<_>>());
    let out = String::from_utf8_lossy(&o.stdout);
    assert_eq!(o.status.code(), Some(130), "{out}");
    assert!(out.contains("interrupted: `continue` stopped"), "{out}");
    // The transcript ends there.
    assert!(!out.contains("print i"), "{out}");
}
