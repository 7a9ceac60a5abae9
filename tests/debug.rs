//! End-to-end tests of `wgsim debug`, driven by command files on the
//! shaders in `tests/debug/`. Transcripts are checked by content: each
//! command's reply must contain (or not contain) given text.

use std::io::Write;
use std::path::{Path, PathBuf};
use std::process::{Command, Output, Stdio};

/// The loop shader: 8 invocations; for global id 3, `acc` is 0, 1, 3, 6
/// after the loop's iterations, 12 after the odd-lane `if`, and
/// `s = scale(12, 3) = 12 * 3 + 1 = 37`.
const LOOP: &str = "tests/debug/loop.wgsl";
const NAN: &str = "tests/debug/nan.wgsl";
const SHARED: &str = "tests/debug/shared.wgsl";

fn scratch(name: &str, contents: &str) -> PathBuf {
    let dir = Path::new(env!("CARGO_TARGET_TMPDIR")).join("debug");
    std::fs::create_dir_all(&dir).unwrap();
    let path = dir.join(name);
    std::fs::write(&path, contents).unwrap();
    path
}

fn wgsim(args: &[&str]) -> Output {
    Command::new(env!("CARGO_BIN_EXE_wgsim"))
        .args(args)
        .current_dir(env!("CARGO_MANIFEST_DIR"))
        .output()
        .expect("run wgsim")
}

/// Run `commands` on `shader` with `args` and return the transcript's
/// replies: the banner first, then `(command, reply)` in order.
fn session(name: &str, shader: &str, args: &[&str], commands: &str) -> Vec<(String, String)> {
    let file = scratch(&format!("{name}.txt"), commands);
    let mut all = vec!["debug", shader];
    all.extend_from_slice(args);
    all.extend_from_slice(&["--commands", file.to_str().unwrap()]);
    let out = wgsim(&all);
    let stdout = String::from_utf8_lossy(&out.stdout).into_owned();
    assert!(
        out.status.success(),
        "{stdout}\n{}",
        String::from_utf8_lossy(&out.stderr)
    );
    replies(&stdout)
}

fn replies(stdout: &str) -> Vec<(String, String)> {
    let mut out = vec![(String::new(), String::new())];
    for line in stdout.lines() {
        if let Some(command) = line.strip_prefix("(wgsim) ") {
            out.push((command.to_string(), String::new()));
        } else if let Some(last) = out.last_mut() {
            last.1.push_str(line);
            last.1.push('\n');
        }
    }
    out
}

/// The reply to the `n`-th command (1-based; 0 is the banner), checked to
/// answer `command`.
fn reply<'a>(r: &'a [(String, String)], n: usize, command: &str) -> &'a str {
    assert_eq!(r[n].0, command, "command {n} of {r:#?}");
    &r[n].1
}

fn has(text: &str, parts: &[&str]) {
    for p in parts {
        assert!(text.contains(p), "expected `{p}` in:\n{text}");
    }
}

const LOOP_ARGS: &[&str] = &[
    "--global-id",
    "3",
    "--dispatch",
    "1",
    "--buffer",
    "0:0:32",
    "--warp-size",
    "8",
];

#[test]
fn breakpoint_on_a_line_then_print() {
    let r = session(
        "line",
        LOOP,
        LOOP_ARGS,
        "break 19\ncontinue\nprint acc\nprint i\nprint gid\nprint gid.x\nprint gid.yz\ninfo locals\nlist\n",
    );
    has(&r[0].1, &["global id 3,0,0", "lane 3 of warp 0 (8 lanes)"]);
    has(reply(&r, 1, "break 19"), &["breakpoint 1 at line 19"]);
    has(
        reply(&r, 2, "continue"),
        &["breakpoint 1, line 19", "line 19:", "acc = acc * 2.0;"],
    );
    assert_eq!(reply(&r, 3, "print acc"), "acc = 6.0\n");
    assert_eq!(reply(&r, 4, "print i"), "i = 3u\n");
    assert_eq!(reply(&r, 5, "print gid"), "gid = vec3<u32>(3u, 0u, 0u)\n");
    assert_eq!(reply(&r, 6, "print gid.x"), "gid.x = 3u\n");
    assert_eq!(reply(&r, 7, "print gid.yz"), "gid.yz = vec2<u32>(0u, 0u)\n");
    has(
        reply(&r, 8, "info locals"),
        &["acc: f32 = 6.0", "flag: bool = true", "i: u32 = 3u"],
    );
    has(
        reply(&r, 9, "list"),
        &["=>b  19 |         acc = acc * 2.0;"],
    );
}

#[test]
fn conditional_breakpoint_stops_at_the_right_iteration() {
    let r = session(
        "cond",
        LOOP,
        LOOP_ARGS,
        "break 14 if n == 2\ncontinue\nprint n\nprint acc\ncontinue\ninfo breakpoints\n",
    );
    has(
        reply(&r, 1, "break 14 if n == 2"),
        &["breakpoint 1 at line 14 if n == 2"],
    );
    has(
        reply(&r, 2, "continue"),
        &["breakpoint 1, line 14 (n == 2)"],
    );
    assert_eq!(reply(&r, 3, "print n"), "n = 2u\n");
    // Iterations 0 and 1 added 0 and 1.
    assert_eq!(reply(&r, 4, "print acc"), "acc = 1.0\n");
    has(reply(&r, 5, "continue"), &["the invocation finished"]);
    has(
        reply(&r, 6, "info breakpoints"),
        &["breakpoint 1 at line 14 if n == 2, hit 1 times"],
    );
}

#[test]
fn lanes_shows_inactive_lanes_inside_a_divergent_if() {
    let r = session(
        "lanes",
        LOOP,
        LOOP_ARGS,
        "break 18\ncontinue\nlanes i\nlanes flag\n",
    );
    let lanes = reply(&r, 3, "lanes i");
    has(lanes, &["exec mask 0b10101010"]);
    has(lanes, &["  lane  0 (global id 0,0,0): (inactive) 0u"]);
    has(lanes, &["  lane  1 (global id 1,0,0): 1u"]);
    has(lanes, &["* lane  3 (global id 3,0,0): 3u"]);
    has(lanes, &["  lane  6 (global id 6,0,0): (inactive) 6u"]);
    assert_eq!(lanes.matches("(inactive)").count(), 4);
    // Before line 18 runs, no lane has set `flag` yet.
    assert_eq!(reply(&r, 4, "lanes flag").matches("true").count(), 0);
}

#[test]
fn break_nan_names_the_instruction_line_and_variable() {
    let args = [
        "--global-id",
        "2",
        "--dispatch",
        "1",
        "--buffer",
        "0:0:16",
        "--warp-size",
        "4",
    ];
    let r = session(
        "nan",
        NAN,
        &args,
        "break nan\ncontinue\nprint y\nprint q\nstepi\nprint q\n",
    );
    has(
        reply(&r, 2, "continue"),
        &[
            "NaN made in lane 2 (global id 2,0,0) by `fdiv",
            "at line 9:9",
            "it flows into `q` (f32)",
        ],
    );
    assert_eq!(reply(&r, 3, "print y"), "y = 0.0\n");
    // The division ran, straight into `q` (a store at the top level of
    // the function needs no masked move), and stays there.
    assert_eq!(reply(&r, 4, "print q"), "q = nan\n");
    assert_eq!(reply(&r, 6, "print q"), "q = nan\n");

    // Lane 3 makes no NaN of its own; with `any`, lane 2's division stops
    // it, then lanes 0 to 2's square roots of negative numbers.
    let args = [
        "--global-id",
        "3",
        "--dispatch",
        "1",
        "--buffer",
        "0:0:16",
        "--warp-size",
        "4",
    ];
    let r = session(
        "nan-any",
        NAN,
        &args,
        "break nan\nbreak nan any\ncontinue\ncontinue\n",
    );
    has(
        reply(&r, 3, "continue"),
        &["NaN made in lane 2", "fdiv", "line 9:9"],
    );
    has(
        reply(&r, 4, "continue"),
        &[
            "NaN made in lane 0 (global id 0,0,0) by `sqrt",
            "line 10:13",
            "into `r`",
        ],
    );
    let r = session("nan-lane", NAN, &args, "break nan\ncontinue\n");
    has(reply(&r, 2, "continue"), &["the invocation finished"]);
}

#[test]
fn next_steps_over_an_inlined_call_and_step_goes_into_it() {
    let r = session(
        "next",
        LOOP,
        LOOP_ARGS,
        "break 21\ncontinue\nnext\nprint s\nbt\n",
    );
    has(
        reply(&r, 3, "next"),
        &["line 22:", "in `main`", "out[i] = s;"],
    );
    assert_eq!(reply(&r, 4, "print s"), "s = 37.0\n");
    assert_eq!(reply(&r, 5, "bt"), "#0 `main` at line 22:5\n");

    let r = session(
        "step",
        LOOP,
        LOOP_ARGS,
        "break 21\ncontinue\nstep\nbt\nprint v\nprint k\nnext\nprint doubled\nfinish\nprint s\nfinish\n",
    );
    has(
        reply(&r, 3, "step"),
        &["line 5:", "in `scale`", "let doubled = v * k;"],
    );
    let bt = reply(&r, 4, "bt");
    has(bt, &["#0 `scale` at line 5:", "#1 `main` at line 21:"]);
    assert_eq!(reply(&r, 5, "print v"), "v = 12.0\n");
    assert_eq!(reply(&r, 6, "print k"), "k = 3.0\n");
    has(reply(&r, 7, "next"), &["line 6:", "in `scale`"]);
    assert_eq!(reply(&r, 8, "print doubled"), "doubled = 36.0\n");
    has(
        reply(&r, 9, "finish"),
        &["run till exit from `scale`", "in `main`"],
    );
    assert_eq!(reply(&r, 10, "print s"), "s = 37.0\n");
    has(
        reply(&r, 11, "finish"),
        &["error: `finish`: already in the entry point `main`"],
    );
}

#[test]
fn reverse_step_returns_to_the_previous_line_with_its_values() {
    let r = session(
        "reverse",
        LOOP,
        LOOP_ARGS,
        "break 19\ncontinue\nstep\nprint acc\nreverse-step\nprint acc\nreverse-continue\nprint n\n",
    );
    assert_eq!(reply(&r, 4, "print acc"), "acc = 12.0\n");
    has(
        reply(&r, 5, "reverse-step"),
        &["line 19:", "acc = acc * 2.0;"],
    );
    assert_eq!(reply(&r, 6, "print acc"), "acc = 6.0\n");
    // No breakpoint stops before line 19's only visit.
    has(
        reply(&r, 7, "reverse-continue"),
        &["no breakpoint stops before this point: back at the start"],
    );
    let r = session(
        "reverse-continue",
        LOOP,
        LOOP_ARGS,
        "break 14\ncontinue\ncontinue\ncontinue\nreverse-continue\nprint n\nreverse-continue\nprint n\n",
    );
    has(reply(&r, 4, "continue"), &["breakpoint 1, line 14"]);
    has(reply(&r, 5, "reverse-continue"), &["breakpoint 1, line 14"]);
    assert_eq!(reply(&r, 6, "print n"), "n = 1u\n");
    assert_eq!(reply(&r, 8, "print n"), "n = 0u\n");
}

#[test]
fn reverse_execution_restores_memory() {
    // Global id 13 is lane 1 of warp 1 of workgroup 1: it reads what lane
    // 2 of warp 0 wrote before the barrier (2 * 10 + 1).
    let args = [
        "--global-id",
        "13",
        "--dispatch",
        "2",
        "--buffer",
        "0:0:64",
        "--warp-size",
        "4",
    ];
    let r = session(
        "shared",
        SHARED,
        &args,
        "break 10\ncontinue\nprint other\nlanes other\nbreak 12\nrun\nreverse-continue\nprint again\nprint other\n",
    );
    has(
        &r[0].1,
        &["workgroup 1,0,0, local index 5", "lane 1 of warp 1"],
    );
    assert_eq!(reply(&r, 3, "print other"), "other = 21u\n");
    has(
        reply(&r, 4, "lanes other"),
        &[
            "lane  0 (global id 12,0,0): 31u",
            "lane  3 (global id 15,0,0): 1u",
        ],
    );
    has(reply(&r, 6, "run"), &["the invocation finished"]);
    // Back to line 12: the buffer's `+=` ran once, not twice.
    has(reply(&r, 7, "reverse-continue"), &["breakpoint 2, line 12"]);
    assert_eq!(reply(&r, 8, "print again"), "again = 21u\n");
    assert_eq!(reply(&r, 9, "print other"), "other = 21u\n");
}

#[test]
fn watch_records_a_variables_history() {
    let r = session(
        "watch",
        LOOP,
        LOOP_ARGS,
        "watch acc\ncontinue\ncontinue\nrun\ninfo watch\n",
    );
    has(
        reply(&r, 1, "watch acc"),
        &["watch 1: acc is not readable here"],
    );
    has(reply(&r, 2, "continue"), &["watch 1: acc = 0.0\n"]);
    has(reply(&r, 3, "continue"), &["watch 1: acc = 1.0 (was 0.0)"]);
    let history = reply(&r, 5, "info watch");
    let values: Vec<&str> = history
        .lines()
        .filter_map(|l| l.rsplit_once(": ").map(|(_, v)| v))
        .skip(1)
        .collect();
    assert_eq!(values, ["0.0", "1.0", "3.0", "6.0", "12.0"], "{history}");
    has(history, &["line 19: 12.0"]);
}

#[test]
fn divergence_breakpoint() {
    let r = session(
        "diverge",
        LOOP,
        LOOP_ARGS,
        "break diverge\ncontinue\ncontinue\n",
    );
    has(
        reply(&r, 2, "continue"),
        &[
            "the warp diverges at `if",
            "line 17:5",
            "4 of 8 active lanes take it",
        ],
    );
    has(reply(&r, 3, "continue"), &["the invocation finished"]);
}

#[test]
fn bad_commands_get_one_line_messages() {
    let r = session(
        "bad",
        LOOP,
        LOOP_ARGS,
        "frob\nbreak\nbreak 99\ndelete 4\nprint nope\nprint gid.w\nlanes\nfinish\nlist 400\nreverse-step\nbreak 14 if acc\ncontinue\nrun\nstep\n",
    );
    for (command, text) in &r[1..11] {
        assert!(text.starts_with("error: "), "{command}: {text}");
        assert_eq!(text.lines().count(), 1, "{command}: {text}");
    }
    has(reply(&r, 1, "frob"), &["unknown command `frob`"]);
    has(reply(&r, 3, "break 99"), &["line 99 has no code"]);
    has(reply(&r, 4, "delete 4"), &["no breakpoint or watch 4"]);
    has(reply(&r, 5, "print nope"), &["no variable `nope` in scope"]);
    has(
        reply(&r, 6, "print gid.w"),
        &["no variable `gid` in scope at line 2"],
    );
    has(reply(&r, 10, "reverse-step"), &["already at the start"]);
    has(
        reply(&r, 12, "continue"),
        &["cannot evaluate `acc`: the condition is a number"],
    );
    has(
        reply(&r, 14, "step"),
        &["error: the invocation has finished"],
    );
}

#[test]
fn hostile_commands_get_clean_errors_and_the_session_goes_on() {
    let deep = format!(
        "break 19 if {}acc > 1.0{}",
        "(".repeat(20_000),
        ")".repeat(20_000)
    );
    let nots = format!("break 19 if {}flag", "!".repeat(50_000));
    let minus = format!("break 19 if acc == {}1", "-".repeat(1000));
    let index = format!("print gid{}", "[0]".repeat(10_000));
    let long = format!("print {}", "x".repeat(1 << 20));
    let lines = [
        deep.as_str(),
        nots.as_str(),
        minus.as_str(),
        long.as_str(),
        "print acc\0",
        "break 99999999999999999999",
        "step 18446744073709551616",
        "delete -1",
        "list 4294967295",
        "break 19",
        "continue",
        "print acc",
        index.as_str(),
        "print gid.x",
    ];
    let r = session("hostile", LOOP, LOOP_ARGS, &(lines.join("\n") + "\n"));
    assert_eq!(r.len(), lines.len() + 1);
    for (i, (command, text)) in r[1..10].iter().enumerate() {
        assert!(text.starts_with("error: "), "{i}: {text}");
        assert_eq!(text.lines().count(), 1, "{i}: {text}");
        assert!(text.len() < 300, "{i}: {} bytes", text.len());
        assert!(command.len() <= lines[i].len());
    }
    has(&r[1].1, &["nests deeper than 256 levels", "at column 269"]);
    has(&r[2].1, &["nests deeper than 256 levels", "at column 269"]);
    has(
        &r[3].1,
        &["expected a number after `-`, found `-` at column 21"],
    );
    has(&r[4].1, &["the input is 1048582 bytes long; at most 65536"]);
    has(&r[5].1, &["unexpected `\\u{0}` at column 10"]);
    has(
        &r[6].1,
        &["`99999999999999999999` is too large (at most 4294967295)"],
    );
    has(
        &r[7].1,
        &["unexpected `18446744073709551616` after `step` command"],
    );
    has(&r[8].1, &["(not a negative number)"]);
    has(&r[9].1, &["line 4294967295 is outside"]);
    has(reply(&r, 10, "break 19"), &["breakpoint 1 at line 19"]);
    has(reply(&r, 11, "continue"), &["breakpoint 1, line 19"]);
    assert_eq!(reply(&r, 12, "print acc"), "acc = 6.0\n");
    // Indexing 10,000 levels deep into a vector is one clean error.
    let deep_index = &r[13].1;
    assert!(deep_index.starts_with("error: "), "{deep_index}");
    assert_eq!(deep_index.lines().count(), 1);
    assert!(deep_index.len() < 300, "{} bytes", deep_index.len());
    assert_eq!(reply(&r, 14, "print gid.x"), "gid.x = 3u\n");
}

#[test]
fn a_commands_file_that_is_not_text_is_an_error_naming_it() {
    let file = scratch("binary.txt", "");
    std::fs::write(&file, b"break 19\n\xff\xfe\x00continue\n").unwrap();
    let mut args = vec!["debug", LOOP];
    args.extend_from_slice(LOOP_ARGS);
    args.extend_from_slice(&["--commands", file.to_str().unwrap()]);
    let out = wgsim(&args);
    assert!(!out.status.success());
    let err = String::from_utf8_lossy(&out.stderr);
    has(
        &err,
        &["--commands", "binary.txt", "cannot read it", "UTF-8"],
    );
    assert!(!err.contains("panicked"), "{err}");
}

#[test]
fn a_global_id_outside_the_dispatch_is_an_error_naming_it() {
    let out = wgsim(&[
        "debug",
        LOOP,
        "--global-id",
        "8,0,0",
        "--dispatch",
        "1",
        "--buffer",
        "0:0:32",
    ]);
    assert!(!out.status.success());
    let err = String::from_utf8_lossy(&out.stderr);
    has(
        &err,
        &["--global-id 8,0,0 is outside the dispatch: 8x1x1 invocations (1x1x1 workgroups of 8x1x1)"],
    );
    let out = wgsim(&["debug", LOOP, "--global-id", "0,x", "--dispatch", "1"]);
    has(
        &String::from_utf8_lossy(&out.stderr),
        &["--global-id 0,x: `x` is not"],
    );
}

#[test]
fn commands_on_standard_input() {
    let mut child = Command::new(env!("CARGO_BIN_EXE_wgsim"))
        .args(["debug", LOOP])
        .args(LOOP_ARGS)
        .current_dir(env!("CARGO_MANIFEST_DIR"))
        .stdin(Stdio::piped())
        .stdout(Stdio::piped())
        .spawn()
        .expect("run wgsim");
    child
        .stdin
        .take()
        .unwrap()
        .write_all(b"break 22\ncontinue\nprint s\nquit\nprint s\n")
        .unwrap();
    let out = child.wait_with_output().unwrap();
    assert!(out.status.success());
    let r = replies(&String::from_utf8_lossy(&out.stdout));
    assert_eq!(reply(&r, 3, "print s"), "s = 37.0\n");
    // Nothing runs after `quit`.
    assert_eq!(r.len(), 5);
}

#[test]
fn values_of_every_kind_print_in_wgsl_syntax() {
    let args = [
        "--global-id",
        "0",
        "--dispatch",
        "1",
        "--buffer",
        "0:0:4",
        "--warp-size",
        "1",
    ];
    let r = session(
        "values",
        "tests/debug/values.wgsl",
        &args,
        "break 18\ncontinue\nprint light\nprint light.position.zx\nprint grid\nprint grid[1].y\nprint m\nprint m[1]\nprint big\nprint inf\nprint light.nope\ndisasm\nhelp\n",
    );
    has(&r[0].1, &["lane 0 of warp 0 (1 lane)"]);
    // `out[0]` is 0, so `inf = 1.0 / 0.0`, stored into `light.intensity`.
    assert_eq!(
        reply(&r, 3, "print light"),
        "light = Light(vec3<f32>(1.0, -0.0, 0.5), inf, true)\n"
    );
    assert_eq!(
        reply(&r, 4, "print light.position.zx"),
        "light.position.zx = vec2<f32>(0.5, 1.0)\n"
    );
    assert_eq!(
        reply(&r, 5, "print grid"),
        "grid = array<vec2<i32>, 2>(vec2<i32>(1i, -2i), vec2<i32>(3i, 4i))\n"
    );
    assert_eq!(reply(&r, 6, "print grid[1].y"), "grid[1].y = 4i\n");
    assert_eq!(
        reply(&r, 7, "print m"),
        "m = mat2x2<f32>(vec2<f32>(1.0, 2.0), vec2<f32>(3.0, 4.0))\n"
    );
    assert_eq!(reply(&r, 8, "print m[1]"), "m[1] = vec2<f32>(3.0, 4.0)\n");
    assert_eq!(reply(&r, 9, "print big"), "big = 4294967295u\n");
    assert_eq!(reply(&r, 10, "print inf"), "inf = inf\n");
    assert_eq!(
        reply(&r, 11, "print light.nope"),
        "error: struct Light has no member `nope`\n"
    );
    let disasm = reply(&r, 12, "disasm");
    assert_eq!(disasm.lines().filter(|l| l.starts_with("=>")).count(), 1);
    has(disasm, &["line   18  s2f"]);
    has(
        reply(&r, 13, "help"),
        &[
            "reverse-step",
            "break nan",
            "memory (buffers and workgroup memory)",
        ],
    );
}

// ---- graphics invocations ----------------------------------------------

/// A bare shader over 8x8 pixels: a triangle over the pixels with
/// `x + y <= 6`; for pixel (x, y) the loop runs x times (`acc = x / 8`),
/// row 0 discards, and x = 2 normalizes `vec3(0)`.
const FRAG: &str = "tests/debug/frag.wgsl";
/// Three full-target triangles with `depth-compare = "less"`: red at
/// depth 0.5, green at 0.3 (in front), blue at 0.7 (behind).
const HISTORY: &str = "tests/debug/history.toml";

/// The 1-based line of `file` that contains `needle`.
fn line_of(file: &str, needle: &str) -> usize {
    let path = Path::new(env!("CARGO_MANIFEST_DIR")).join(file);
    let text = std::fs::read_to_string(path).unwrap();
    text.lines()
        .position(|l| l.contains(needle))
        .unwrap_or_else(|| panic!("`{needle}` not in {file}"))
        + 1
}

/// The floats of the last `vec4<f32>(...)` in `text`.
fn vec4_in(text: &str) -> [f32; 4] {
    let start = text.rfind("vec4<f32>(").expect("a vec4") + "vec4<f32>(".len();
    let end = start + text[start..].find(')').unwrap();
    let v: Vec<f32> = text[start..end]
        .split(',')
        .map(|s| s.trim().parse().unwrap())
        .collect();
    [v[0], v[1], v[2], v[3]]
}

/// `wgsim debug` failing: its stderr.
fn debug_error(args: &[&str]) -> String {
    let mut all = vec!["debug"];
    all.extend_from_slice(args);
    let out = wgsim(&all);
    assert!(!out.status.success(), "{args:?} should fail");
    String::from_utf8_lossy(&out.stderr).into_owned()
}

const FRAG_ARGS: &[&str] = &["--size", "8x8", "--warp-size", "8"];

fn frag_args(pixel: &str) -> Vec<&str> {
    let mut args = FRAG_ARGS.to_vec();
    args.extend_from_slice(&["--pixel", pixel]);
    args
}

#[test]
fn a_fragment_with_helper_lanes_and_a_nan() {
    let r = session(
        "frag_nan",
        FRAG,
        &frag_args("2,4"),
        "break nan\ncontinue\nlanes d\nprint v.pos.x\nprint v.pos.y\n",
    );
    // Quads (2,4) and (0,6) are covered in one pixel each: 6 helpers.
    has(
        &r[0].1,
        &[
            "debugging `fs` in tests/debug/frag.wgsl: the fragment at pixel 2,4 (sample 0)",
            "is lane 0 of its warp (8 lanes, 6 helpers)",
        ],
    );
    let dir = line_of(FRAG, "let dir = normalize");
    has(
        reply(&r, 2, "continue"),
        &["NaN made in lane 0 (pixel 2,4)", &format!("at line {dir}:")],
    );
    let lanes = reply(&r, 3, "lanes d");
    has(
        lanes,
        &[
            "* lane  0 (pixel 2,4): 1.0",
            "  lane  1 (pixel 3,4): (helper) 1.0",
            "  lane  3 (pixel 3,5): (helper) 1.0",
            "  lane  4 (pixel 0,6): 1.0",
        ],
    );
    assert_eq!(lanes.matches("(helper)").count(), 6, "{lanes}");
    // @builtin(position) is the pixel centre.
    assert_eq!(reply(&r, 4, "print v.pos.x"), "v.pos.x = 2.5\n");
    assert_eq!(reply(&r, 5, "print v.pos.y"), "v.pos.y = 4.5\n");
}

#[test]
fn a_fragment_loop_where_lanes_leave_at_different_iterations_then_discards() {
    let body = line_of(FRAG, "acc += 0.125");
    let after = line_of(FRAG, "let dir = normalize");
    let test = line_of(FRAG, "if (p.y < 1.0)");
    let commands =
        format!("break {body} if i == 1\ncontinue\nprint i\nprint acc\nlanes i\ndelete 1\nbreak {after}\ncontinue\nlanes acc\nreverse-step\nprint acc\n");
    // Pixel (3,1) shares its warp with quads (0,0) and (2,0).
    let r = session("frag_loop", FRAG, &frag_args("3,1"), &commands);
    has(
        reply(&r, 2, "continue"),
        &[&format!("breakpoint 1, line {body} (i == 1)")],
    );
    assert_eq!(reply(&r, 3, "print i"), "i = 1u\n");
    assert_eq!(reply(&r, 4, "print acc"), "acc = 0.125\n");
    // Lanes of x = 0 and x = 1 have left the loop; x = 2 and 3 are in it.
    has(
        reply(&r, 5, "lanes i"),
        &[
            "  lane  0 (pixel 0,0): (inactive)",
            "  lane  1 (pixel 1,0): (inactive)",
            "  lane  3 (pixel 1,1): (inactive)",
            "  lane  6 (pixel 2,1): 1u",
            "* lane  7 (pixel 3,1): 1u",
        ],
    );
    // Row 0 discarded; the others keep their x / 8.
    has(
        reply(&r, 9, "lanes acc"),
        &[
            "  lane  0 (pixel 0,0): (discarded) 0.0",
            "  lane  5 (pixel 3,0): (discarded) 0.375",
            "  lane  2 (pixel 0,1): 0.0",
            "* lane  7 (pixel 3,1): 0.375",
        ],
    );
    // Lane 7 skipped the `discard`: the previous line it ran is the test.
    has(
        reply(&r, 10, "reverse-step"),
        &[&format!("line {test}:"), "if (p.y < 1.0)"],
    );
    assert_eq!(reply(&r, 11, "print acc"), "acc = 0.375\n");
}

#[test]
fn the_debugged_fragment_returns_the_colour_the_render_wrote() {
    let ret = line_of(FRAG, "return c;");
    let r = session(
        "frag_colour",
        FRAG,
        &frag_args("1,3"),
        &format!("break {ret}\ncontinue\nprint c\n"),
    );
    let printed = vec4_in(reply(&r, 3, "print c"));
    // Independently: acc = x / 8, dpdx(x) / 2, (y + 0.5) / 8, 1 + 0.
    let (x, y) = (1.0f32, 3.0f32);
    let expected = [x * 0.125, 0.5, (y + 0.5) / 8.0, 1.0];
    assert_eq!(printed, expected);
    let png = scratch("frag_colour.png", "");
    let out = wgsim(&["render", FRAG, "--size", "8x8", "-o", png.to_str().unwrap()]);
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    let image = image::open(&png).unwrap().to_rgba8();
    let unorm = |v: f32| (v.clamp(0.0, 1.0) * 255.0 + 0.5).floor() as u8;
    assert_eq!(image.get_pixel(1, 3).0, printed.map(unorm));
}

#[test]
fn a_vertex_prints_its_inputs_and_outputs() {
    let ret = line_of(FRAG, "return out;");
    let mut args = FRAG_ARGS.to_vec();
    args.extend_from_slice(&["--vertex", "1"]);
    let r = session(
        "vertex",
        FRAG,
        &args,
        &format!("print i\nbreak {ret}\ncontinue\nprint c\nprint out\nlanes i\n"),
    );
    has(
        &r[0].1,
        &[
            "debugging `vs`",
            "vertex 1 of instance 0 in pass 0, draw 0 is lane 1 of its warp (8 lanes)",
        ],
    );
    assert_eq!(reply(&r, 1, "print i"), "i = 1u\n");
    assert_eq!(reply(&r, 4, "print c"), "c = vec2<f32>(0.9, 1.0)\n");
    // uv = c / 2 + 1/2.
    assert_eq!(
        reply(&r, 5, "print out"),
        "out = V(vec4<f32>(0.9, 1.0, 0.5, 1.0), vec2<f32>(0.95, 1.0))\n"
    );
    has(
        reply(&r, 6, "lanes i"),
        &[
            "  lane  0 (vertex 0 instance 0): 0u",
            "  lanes 3..7 hold no invocation",
        ],
    );
}

#[test]
fn pixel_history_of_overlapping_draws_with_a_depth_test() {
    let out = wgsim(&["debug", HISTORY, "--pixel", "3,3", "--history"]);
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    let text = String::from_utf8_lossy(&out.stdout);
    let lines: Vec<&str> = text.lines().collect();
    assert_eq!(lines[0], "3 fragments at pixel 3,3:", "{text}");
    has(
        lines[1],
        &[
            "#0 pass 0 draw 0",
            "depth 0.5 passed (early)",
            "colour vec4<f32>(1.0, 0.0, 0.0, 1.0), 1 sample written",
        ],
    );
    has(
        lines[2],
        &[
            "#1 pass 0 draw 1",
            "depth 0.3 passed (early)",
            "colour vec4<f32>(0.0, 1.0, 0.0, 1.0)",
        ],
    );
    has(
        lines[3],
        &[
            "#2 pass 0 draw 2",
            "depth 0.7 failed the depth test (early), not shaded",
        ],
    );
    // The default fragment is the last that passed: the green one.
    let ret = line_of("tests/debug/flat.wgsl", "return c;");
    let r = session(
        "history",
        HISTORY,
        &["--pixel", "3,3"],
        &format!("break {ret}\ncontinue\nprint c\nhistory\n"),
    );
    has(
        &r[0].1,
        &["the fragment at pixel 3,3 (sample 0) of pass 0, draw 1"],
    );
    assert_eq!(
        reply(&r, 3, "print c"),
        "c = vec4<f32>(0.0, 1.0, 0.0, 1.0)\n"
    );
    has(
        reply(&r, 4, "history"),
        &["3 fragments at pixel 3,3:", "#2 pass 0 draw 2"],
    );
    // Asking for the red one.
    let r = session(
        "history_red",
        HISTORY,
        &["--pixel", "3,3", "--pass", "0", "--draw", "0"],
        &format!("break {ret}\ncontinue\nprint c\n"),
    );
    assert_eq!(
        reply(&r, 3, "print c"),
        "c = vec4<f32>(1.0, 0.0, 0.0, 1.0)\n"
    );
}

#[test]
fn choosing_a_graphics_invocation_that_does_not_exist_is_a_clear_error() {
    let cases: &[(&[&str], &str)] = &[
        (
            &[HISTORY, "--pixel", "3,9"],
            "error: pixel 3,9 is outside the render target (`color` 8x8)",
        ),
        (
            &[HISTORY, "--pixel", "3,3", "--pass", "0", "--draw", "3"],
            "error: --draw 3: pass 0 (`main`) has 3 draws (0 to 2)",
        ),
        (
            &[HISTORY, "--pixel", "3,3", "--pass", "1"],
            "error: --pass 1: the frame has 1 pass (0 to 0)",
        ),
        (
            &[HISTORY, "--pixel", "3,3", "--pass", "0", "--draw", "2"],
            "error: no fragment at pixel 3,3 (sample 0) in draw 2 of pass 0 ran the fragment shader: all were rejected by early depth or stencil tests (see --history)",
        ),
        (
            &[FRAG, "--size", "8x8", "--pixel", "7,7"],
            "error: no fragment covers pixel 7,7 (sample 0): nothing was drawn there",
        ),
        (
            &[FRAG, "--size", "8x8", "--vertex", "5"],
            "error: draw 0 of pass 0 does not shade vertex 5 of instance 0",
        ),
        (
            &[FRAG, "--size", "8x8", "--samples", "4", "--pixel", "3,3", "--sample", "4"],
            "error: --sample 4: the target has 4 samples per pixel",
        ),
        (
            &[FRAG, "--pixel", "1,1", "--vertex", "1"],
            "error: --global-id, --pixel and --vertex pick one invocation each",
        ),
    ];
    for (args, message) in cases {
        let err = debug_error(args);
        assert!(err.contains(message), "{args:?}: {err}");
        assert_eq!(err.trim().lines().count(), 1, "{err}");
    }
}

#[test]
fn a_probe_image_holds_the_value_at_a_line_for_every_fragment() {
    let line = line_of(FRAG, "if (p.y < 1.0)");
    let png = scratch("probe.png", "");
    let target = scratch("probe-target.png", "");
    let spec = format!("acc@{line}");
    let out = wgsim(&[
        "render",
        FRAG,
        "--size",
        "8x8",
        "-o",
        target.to_str().unwrap(),
        "--probe",
        &spec,
        png.to_str().unwrap(),
    ]);
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    let image = image::open(&png).unwrap().to_rgba8();
    // acc = x / 8 as grey, for every covered pixel (x + y <= 6), even on
    // row 0, which discards after the line.
    for (x, y) in [(3u32, 2u32), (0, 0), (5, 0), (2, 4), (6, 0)] {
        let g = ((x as f32 * 0.125) * 255.0 + 0.5).floor() as u8;
        assert_eq!(image.get_pixel(x, y).0, [g, g, g, 255], "pixel {x},{y}");
    }
    // Uncovered pixels: transparent black.
    for (x, y) in [(7u32, 7u32), (4, 3), (0, 7)] {
        assert_eq!(image.get_pixel(x, y).0, [0, 0, 0, 0], "pixel {x},{y}");
    }
    // A vec4 is RGBA: `c` before the return.
    let ret = line_of(FRAG, "return c;");
    let spec = format!("c@{ret}");
    let out = wgsim(&[
        "render",
        FRAG,
        "--size",
        "8x8",
        "-o",
        target.to_str().unwrap(),
        "--probe",
        &spec,
        png.to_str().unwrap(),
    ]);
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    let image = image::open(&png).unwrap().to_rgba8();
    // (1/8, 1/2, 3.5/8, 1) at pixel (1, 3).
    assert_eq!(image.get_pixel(1, 3).0, [32, 128, 112, 255]);
    // Row 0 discarded before reaching the return.
    assert_eq!(image.get_pixel(1, 0).0, [0, 0, 0, 0]);
}

#[test]
fn probe_errors_name_the_problem() {
    let png = scratch("probe-err.png", "");
    let cases = [
        (
            "zz@30",
            "error: --probe: no variable `zz` in scope at line 30 of `fs`",
        ),
        (
            "acc@6",
            "error: --probe: line 6 of tests/debug/frag.wgsl has no code in `fs`",
        ),
        ("acc", "error: --probe acc: expected EXPR@LINE"),
        ("acc.q@30", "error: --probe acc.q: f32 has no member `q`"),
    ];
    for (spec, message) in cases {
        let out = wgsim(&[
            "render",
            FRAG,
            "--size",
            "8x8",
            "-o",
            png.to_str().unwrap(),
            "--probe",
            spec,
            png.to_str().unwrap(),
        ]);
        assert!(!out.status.success(), "{spec}");
        let err = String::from_utf8_lossy(&out.stderr);
        assert!(err.contains(message), "{spec}: {err}");
        assert_eq!(err.trim().lines().count(), 1, "{err}");
    }
}

#[test]
fn a_sample_of_a_multisampled_fragment() {
    let args = [
        "--size",
        "8x8",
        "--samples",
        "4",
        "--pixel",
        "3,3",
        "--sample",
        "3",
    ];
    let r = session("msaa", FRAG, &args, "print v.pos.x\n");
    has(
        &r[0].1,
        &["the fragment at pixel 3,3 (sample 3) of pass 0, draw 0"],
    );
    // Shaded once per pixel: the position is the pixel centre.
    assert_eq!(reply(&r, 1, "print v.pos.x"), "v.pos.x = 3.5\n");
}

#[test]
fn pixel_history_spans_passes_and_depth_only_draws() {
    // A depth-only pass writes 0.25; the colour pass at 0.5 then fails.
    let out = wgsim(&[
        "debug",
        "tests/debug/shadow.toml",
        "--pixel",
        "2,5",
        "--history",
    ]);
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    let text = String::from_utf8_lossy(&out.stdout);
    let lines: Vec<&str> = text.lines().collect();
    assert_eq!(lines.len(), 3, "{text}");
    has(
        lines[1],
        &["#0 pass 0 draw 0", "depth 0.25 passed, not shaded"],
    );
    has(
        lines[2],
        &[
            "#1 pass 1 draw 0",
            "depth 0.5 failed the depth test (early), not shaded",
        ],
    );
}

#[test]
fn a_probe_of_a_scene_shows_the_last_fragment_that_reached_the_line() {
    let ret = line_of("tests/debug/flat.wgsl", "return c;");
    let png = scratch("probe-scene.png", "");
    let dir = Path::new(env!("CARGO_TARGET_TMPDIR")).join("debug/probe-scene-out");
    std::fs::create_dir_all(&dir).unwrap();
    let spec = format!("c.rgb@{ret}");
    let out = wgsim(&[
        "render",
        HISTORY,
        "-o",
        dir.to_str().unwrap(),
        "--probe",
        &spec,
        png.to_str().unwrap(),
    ]);
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    let image = image::open(&png).unwrap().to_rgba8();
    // Red, then green in front; blue behind never ran (early depth test).
    for (x, y) in [(0u32, 0u32), (3, 3), (7, 7)] {
        assert_eq!(image.get_pixel(x, y).0, [0, 255, 0, 255], "pixel {x},{y}");
    }
}

#[test]
fn a_fragment_that_discards_runs_on_as_a_helper() {
    // Row 0 discards: no fragment there passes, so the one shaded is
    // debugged.
    let after = line_of(FRAG, "let dir = normalize");
    let r = session(
        "discarding",
        FRAG,
        &frag_args("1,0"),
        &format!("break {after}\ncontinue\nhistory\n"),
    );
    has(
        reply(&r, 2, "continue"),
        &["has discarded: it runs on as a helper"],
    );
    has(
        reply(&r, 3, "history"),
        &[
            "1 fragment at pixel 1,0:",
            "no depth/stencil test, discarded",
        ],
    );
}

/// `tests/wgsl/races/reduce.wgsl` with its inner barrier deleted.
fn racy_reduction() -> PathBuf {
    let root = env!("CARGO_MANIFEST_DIR");
    let source = std::fs::read_to_string(format!("{root}/tests/wgsl/races/reduce.wgsl")).unwrap();
    let racy: String = source
        .lines()
        .filter(|l| !l.contains("// inner barrier"))
        .map(|l| format!("{l}\n"))
        .collect();
    scratch("reduce_racy.wgsl", &racy)
}

const REDUCE_ARGS: &[&str] = &[
    "--global-id",
    "0",
    "--dispatch",
    "2",
    "--buffer",
    "0:0:512",
    "--buffer",
    "0:1:8",
    "--warp-size",
    "8",
];

#[test]
fn break_race_stops_at_the_access_that_races_and_names_the_other() {
    let shader = racy_reduction();
    let r = session(
        "race",
        shader.to_str().unwrap(),
        REDUCE_ARGS,
        "break race\ncontinue\nprint li\nprint stride\ncontinue\nreverse-continue\ninfo breakpoints\n",
    );
    has(
        reply(&r, 1, "break race"),
        &["breakpoint 1 on a data race in lane 0"],
    );
    // Round 2 (stride 16... 4 with eight lanes per warp): lane 0 reads
    // partial[4], which invocation 4 wrote in the round before, with no
    // barrier between.
    has(
        reply(&r, 2, "continue"),
        &[
            "breakpoint 1: data race (write-read): global id 0,0,0 reads `partial[4]` at line 15:28",
            "which local (4, 0, 0) wrote at line 15:13 (no workgroupBarrier() between them)",
            "partial[li] += partial[li + stride];",
        ],
    );
    assert_eq!(reply(&r, 3, "print li"), "li = 0u\n");
    assert_eq!(reply(&r, 4, "print stride"), "stride = 4u\n");
    has(
        reply(&r, 5, "continue"),
        &["reads `partial[2]`", "local (2, 0, 0) wrote"],
    );
    // Going back replays the checker too: the first race again.
    has(reply(&r, 6, "reverse-continue"), &["reads `partial[4]`"]);
    has(
        reply(&r, 7, "info breakpoints"),
        &["on a data race in lane 0, hit 3 times"],
    );

    // With the barrier, nothing races: the invocation runs to its end.
    let root = env!("CARGO_MANIFEST_DIR");
    let correct = format!("{root}/tests/wgsl/races/reduce.wgsl");
    let r = session(
        "no-race",
        &correct,
        REDUCE_ARGS,
        "break race any\ncontinue\n",
    );
    has(reply(&r, 2, "continue"), &["the invocation finished"]);
}

#[test]
fn break_race_sees_other_workgroups_with_check_races() {
    let shader = format!(
        "{}/tests/wgsl/races/last_writer.wgsl",
        env!("CARGO_MANIFEST_DIR")
    );
    // Invocation 8 is local 0 of workgroup 1: nobody in its workgroup
    // wrote `result.last` before its write at line 11 (it is lane 0), but
    // workgroup 0 did. Without `--check races` the first race it sees is
    // its read at line 13 of what its neighbours wrote.
    let args = [
        "--global-id",
        "8",
        "--dispatch",
        "2",
        "--buffer",
        "0:0:36",
        "--warp-size",
        "4",
    ];
    let r = session("race-wg", &shader, &args, "break race\ncontinue\n");
    has(
        reply(&r, 2, "continue"),
        &["global id 8,0,0 reads `result.last` at line 13:35, which local (1, 0, 0) wrote"],
    );
    let mut checked = args.to_vec();
    checked.extend_from_slice(&["--check", "races"]);
    let r = session(
        "race-wg-checked",
        &shader,
        &checked,
        "break race\ncontinue\n",
    );
    has(
        reply(&r, 2, "continue"),
        &[
            "data race (write-write): global id 8,0,0 writes `result.last` at line 11:5",
            "which workgroup (0, 0, 0) local (0, 0, 0) wrote at line 11:5",
            "nothing orders storage accesses of different workgroups",
        ],
    );
    let o = wgsim(&[
        "debug",
        &shader,
        "--global-id",
        "8",
        "--dispatch",
        "2",
        "--buffer",
        "0:0:36",
        "--check",
        "bounds",
    ]);
    assert!(!o.status.success());
    has(
        &String::from_utf8_lossy(&o.stderr),
        &["--check bounds: `wgsim debug` checks races only"],
    );
}

#[test]
fn an_invocation_of_a_scenes_compute_pass_starts_from_what_earlier_passes_wrote() {
    // The fountain's `simulate` pass reads the particles `launch` wrote.
    let scene = "shaders/scenes/particles.toml";
    let r = session(
        "scene-compute",
        scene,
        &["--pass", "1", "--global-id", "5"],
        "break 81\ncontinue\nprint p\nquit\n",
    );
    has(&r[0].1, &["debugging `simulate`", "global id 5,0,0"]);
    has(reply(&r, 2, "continue"), &["breakpoint 1, line 81"]);
    // Launched from the nozzle (y = FLOOR + 0.02) with its own velocity.
    has(
        reply(&r, 3, "print p"),
        &["p = Particle(vec2<f32>(0.0, -0.78000003), vec2<f32>("],
    );
    let err = |args: &[&str]| {
        let mut all = vec!["debug", scene];
        all.extend_from_slice(args);
        String::from_utf8_lossy(&wgsim(&all).stderr)
            .trim()
            .to_string()
    };
    assert_eq!(
        err(&["--global-id", "5"]),
        "error: --global-id in a scene follows an invocation of a compute pass: give --pass P (compute passes: 0, 1)"
    );
    assert_eq!(
        err(&["--pass", "2", "--global-id", "5"]),
        "error: --pass 2: not a compute pass of the scene (compute passes: 0, 1)"
    );
    // A pass by its name.
    let named = wgsim(&[
        "debug",
        scene,
        "--pass",
        "simulate",
        "--global-id",
        "5",
        "--commands",
        "/dev/null",
    ]);
    assert!(
        named.status.success(),
        "{}",
        String::from_utf8_lossy(&named.stderr)
    );
    assert!(String::from_utf8_lossy(&named.stdout).contains("debugging `simulate`"));
    assert_eq!(
        err(&["--pass", "simulat", "--global-id", "5"]),
        "error: --pass simulat: no pass of that name (named passes: launch, simulate, draw)"
    );
    assert_eq!(
        err(&["--pass", "1", "--global-id", "5", "--dispatch", "4"]),
        "error: --dispatch: a scene's compute pass takes its dispatch and buffers from the scene"
    );
    assert_eq!(
        err(&["--pass", "1", "--global-id", "99999"]),
        "error: --pass 1 (particles.wgsl: simulate): --global-id 99999,0,0 is outside the dispatch: 16384x1x1 invocations (256x1x1 workgroups of 64x1x1)"
    );
}

#[test]
fn a_fragment_of_any_frame_of_a_multi_frame_scene_can_be_debugged() {
    // Each frame adds 1/255 to what the frame before left at the pixel.
    let scene = "conformance/tests/render/pingpong.toml";
    let was = |frame: Option<&str>| {
        let mut args = vec!["--pixel", "0,0"];
        if let Some(k) = frame {
            args.extend_from_slice(&["--frame", k]);
        }
        let r = session(
            &format!("frame-{frame:?}"),
            scene,
            &args,
            "next\nprint was\nquit\n",
        );
        reply(&r, 2, "print was").trim().to_string()
    };
    assert_eq!(was(Some("0")), "was = vec4<f32>(0.0, 0.0, 0.0, 0.0)");
    assert_eq!(
        was(Some("1")),
        "was = vec4<f32>(0.003921569, 0.003921569, 0.003921569, 1.0)"
    );
    // By default, the scene's last frame (it renders three).
    assert_eq!(
        was(None),
        "was = vec4<f32>(0.007843138, 0.007843138, 0.007843138, 1.0)"
    );
    let out = wgsim(&[
        "debug",
        "shaders/render/triangle.wgsl",
        "--pixel",
        "1,1",
        "--frame",
        "2",
    ]);
    assert_eq!(
        String::from_utf8_lossy(&out.stderr).trim(),
        "error: --frame 2: frames belong to scenes (a bare shader draws one)"
    );
}

#[test]
fn an_invocation_of_a_compute_pass_samples_and_writes_textures_and_going_back_restores_them() {
    // `first` leaves (0 + 1 + 1) * 2 = 4 at the red texel (0, 0); `second`
    // reads it, adds 2 and doubles. Going back must put the storage
    // texture back as `second` found it (else `before` would read 12).
    let r = session(
        "scene-compute-textures",
        "tests/debug/accumulate.toml",
        &["--pass", "second", "--global-id", "0,0"],
        "break 15\ncontinue\nprint texel\nprint filtered\nprint before\nnext\nnext\nprint after\n\
         reverse-step\nreverse-step\nprint before\nnext\nnext\nprint after\ncontinue\n",
    );
    has(&r[0].1, &["debugging `add`", "global id 0,0,0"]);
    has(reply(&r, 3, "print texel"), &["texel = 1.0"]);
    has(reply(&r, 4, "print filtered"), &["filtered = 1.0"]);
    has(reply(&r, 5, "print before"), &["before = 4.0"]);
    has(reply(&r, 8, "print after"), &["after = 6.0"]);
    has(reply(&r, 11, "print before"), &["before = 4.0"]);
    has(reply(&r, 14, "print after"), &["after = 6.0"]);
    has(reply(&r, 15, "continue"), &["the invocation finished"]);
    // A black texel of the first pass: nothing to add.
    let r = session(
        "scene-compute-textures-first",
        "tests/debug/accumulate.toml",
        &["--pass", "first", "--global-id", "1,0"],
        "break 17\ncontinue\nprint texel\nprint before\nprint after\n",
    );
    has(reply(&r, 3, "print texel"), &["texel = 0.0"]);
    has(reply(&r, 4, "print before"), &["before = 0.0"]);
    has(reply(&r, 5, "print after"), &["after = 0.0"]);
}
