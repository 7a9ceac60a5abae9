//! `--check races` and `--check bounds`. Races: known-correct programs
//! report nothing (and compute the same results as without the checker),
//! known-racy variants report the race on the right variable and lines,
//! and the reports are the same at every warp width and thread count. The
//! shaders are in `tests/wgsl/races/`; the racy variants are made from the
//! correct ones by deleting or replacing one line, as a user forgets a
//! barrier. Bounds: every kind of indexed access past its end is reported
//! at its line with the index and the length, and compiling the checks in
//! changes no result.

use std::process::Command;
use wgsim_compiler::{compile, CompileOptions, ShaderModule};
use wgsim_runtime::check::{BoundsReport, Checks, Invocation, RaceKind, RaceReport};
use wgsim_runtime::compute::{dispatch, Buffer, ComputeOptions};
use wgsim_vm::bytecode::Program;
use wgsim_vm::exec::WIDTHS;

fn source(name: &str) -> String {
    let path = format!("{}/tests/wgsl/races/{name}", env!("CARGO_MANIFEST_DIR"));
    std::fs::read_to_string(&path).unwrap_or_else(|e| panic!("{path}: {e}"))
}

fn program(name: &str, source: &str) -> Program {
    let module = ShaderModule::parse(name, source).unwrap_or_else(|e| panic!("{e}"));
    compile(&module, None, &CompileOptions::default()).unwrap_or_else(|e| panic!("{e}"))
}

/// `source` without the lines containing `marker` (which must exist).
fn without(source: &str, marker: &str) -> String {
    assert!(source.contains(marker), "no `{marker}` line");
    source
        .lines()
        .filter(|l| !l.contains(marker))
        .map(|l| format!("{l}\n"))
        .collect()
}

/// Run with the checker at `warp_size` and `threads`: the report, and the
/// buffers afterwards.
fn check(
    program: &Program,
    buffers: &[Buffer],
    groups: [u32; 3],
    warp_size: usize,
    threads: usize,
    races: bool,
) -> (Option<RaceReport>, Vec<Buffer>) {
    let mut buffers = buffers.to_vec();
    let options = ComputeOptions {
        warp_size,
        threads,
        checks: Checks {
            races,
            bounds: false,
        },
        ..ComputeOptions::default()
    };
    let report = dispatch(program, &mut buffers, groups, &options)
        .unwrap_or_else(|e| panic!("warp {warp_size}: {e}"));
    (report.races, buffers)
}

/// The report at warp width 32, after checking that every other width and
/// two threads give the same report, and that the buffers are those of a
/// run without the checker.
fn report(program: &Program, buffers: &[Buffer], groups: [u32; 3]) -> RaceReport {
    let (reference, plain) = check(program, buffers, groups, 32, 1, false);
    assert!(reference.is_none(), "no report without the check");
    let (first, checked) = check(program, buffers, groups, 32, 1, true);
    let first = first.expect("a report with the check");
    // Racy programs may compute different values at different widths;
    // the checker must not change them at one width.
    assert_eq!(checked, plain, "the checker changed the results");
    for &w in &WIDTHS {
        for threads in [1, 2] {
            let (r, _) = check(program, buffers, groups, w, threads, true);
            assert_eq!(
                r.as_ref(),
                Some(&first),
                "warp {w}, {threads} threads: a different report"
            );
        }
    }
    first
}

fn f32s(values: impl IntoIterator<Item = f32>) -> Vec<u32> {
    values.into_iter().map(f32::to_bits).collect()
}

fn reduce_input() -> Vec<Buffer> {
    // Small integers: every order of summation gives the same f32 sum.
    let input = f32s((0..128).map(|i| (i % 7) as f32));
    vec![Buffer::from_u32(0, 0, &input), Buffer::zeroed(0, 1, 8)]
}

#[test]
fn a_tree_reduction_with_its_barrier_is_race_free_and_sums_right() {
    let p = program("reduce.wgsl", &source("reduce.wgsl"));
    let r = report(&p, &reduce_input(), [2, 1, 1]);
    assert_eq!(r, RaceReport::default(), "{}", r.to_text());
    let (_, out) = check(&p, &reduce_input(), [2, 1, 1], 16, 1, true);
    let sums: Vec<f32> = out[1].words().into_iter().map(f32::from_bits).collect();
    let expect = |wg: u32| (0..64).map(|i| ((wg * 64 + i) % 7) as f32).sum::<f32>();
    assert_eq!(sums, vec![expect(0), expect(1)]);
}

#[test]
fn a_tree_reduction_without_its_inner_barrier_races_on_the_partial_sums() {
    let src = without(&source("reduce.wgsl"), "// inner barrier");
    let p = program("reduce_racy.wgsl", &src);
    let r = report(&p, &reduce_input(), [2, 1, 1]);
    let text = r.to_text();
    assert_eq!(r.races.len(), 1, "{text}");
    let race = &r.races[0];
    assert_eq!(race.kind, RaceKind::WriteRead, "{text}");
    assert_eq!(race.variable, "partial");
    assert!(race.workgroup_memory);
    assert!(!race.between_workgroups());
    // `partial[li] += partial[li + stride];`: written by one invocation,
    // read by another in a later round.
    let line = src
        .lines()
        .position(|l| l.contains("partial[li] += partial[li + stride]"))
        .unwrap() as u32
        + 1;
    assert_eq!((race.first.line, race.second.line), (line, line), "{text}");
    assert!(race.first.write && !race.second.write);
    assert_ne!(race.first.invocation, race.second.invocation);
    assert_eq!(race.first.invocation.workgroup_id(), Some([0, 0, 0]));
    assert_eq!(race.second.invocation.workgroup_id(), Some([0, 0, 0]));
    assert!(race.element.starts_with("partial["), "{text}");
    // Rounds of 16, 8, 4, 2 and 1 read what the round before wrote:
    // partial[1..32] each race.
    assert_eq!(race.elements, 31, "{text}");
    assert!(text.contains("workgroupBarrier()"), "{text}");
}

#[test]
fn correct_scans_matrix_products_atomics_and_storage_barriers_report_nothing() {
    let scan = program("scan.wgsl", &source("scan.wgsl"));
    let data: Vec<u32> = (0..64).collect();
    let r = report(&scan, &[Buffer::from_u32(0, 0, &data)], [2, 1, 1]);
    assert_eq!(r, RaceReport::default(), "{}", r.to_text());

    let mm = program("matmul_tiled.wgsl", &source("matmul_tiled.wgsl"));
    let a = f32s((0..256).map(|i| (i % 5) as f32));
    let b = f32s((0..256).map(|i| (i % 3) as f32));
    let bufs = [
        Buffer::from_u32(0, 0, &a),
        Buffer::from_u32(0, 1, &b),
        Buffer::zeroed(0, 2, 1024),
    ];
    let r = report(&mm, &bufs, [4, 4, 1]);
    assert_eq!(r, RaceReport::default(), "{}", r.to_text());
    // And the product is right with the checker on.
    let (_, out) = check(&mm, &bufs, [4, 4, 1], 8, 1, true);
    let c: Vec<f32> = out[2].words().into_iter().map(f32::from_bits).collect();
    for (i, &got) in c.iter().enumerate() {
        let (row, col) = (i / 16, i % 16);
        let want: f32 = (0..16)
            .map(|k| ((row * 16 + k) % 5) as f32 * ((k * 16 + col) % 3) as f32)
            .sum();
        assert_eq!(got, want, "c[{row}][{col}]");
    }

    let hist = program("histogram_atomic.wgsl", &source("histogram_atomic.wgsl"));
    let values: Vec<u32> = (0..256).map(|i| i * 7).collect();
    let bufs = [Buffer::from_u32(0, 0, &values), Buffer::zeroed(0, 1, 64)];
    let r = report(&hist, &bufs, [4, 1, 1]);
    assert_eq!(r, RaceReport::default(), "{}", r.to_text());

    let nb = program("neighbours.wgsl", &source("neighbours.wgsl"));
    let bufs = [Buffer::zeroed(0, 0, 260), Buffer::zeroed(0, 1, 256)];
    let r = report(&nb, &bufs, [1, 1, 1]);
    assert_eq!(r, RaceReport::default(), "{}", r.to_text());
}

#[test]
fn a_workgroup_barrier_does_not_order_storage_memory() {
    let src = source("neighbours.wgsl").replace("storageBarrier();", "workgroupBarrier();");
    let p = program("neighbours_racy.wgsl", &src);
    let bufs = [Buffer::zeroed(0, 0, 260), Buffer::zeroed(0, 1, 256)];
    let r = report(&p, &bufs, [1, 1, 1]);
    let text = r.to_text();
    assert_eq!(r.races.len(), 1, "{text}");
    let race = &r.races[0];
    assert_eq!(race.kind, RaceKind::WriteRead);
    assert_eq!(race.variable, "data");
    assert!(!race.workgroup_memory);
    assert!(race.element.starts_with("data.values["), "{text}");
    assert_eq!((race.first.line, race.second.line), (13, 16), "{text}");
    assert_eq!(race.elements, 64, "every neighbour read races");
    assert!(race.remedy().contains("storageBarrier()"), "{text}");
    // The atomic counter beside the values never races.
    assert!(!text.contains("data.count"), "{text}");
}

#[test]
fn a_tiled_matrix_product_that_reuses_its_tiles_too_early_races() {
    let src = without(&source("matmul_tiled.wgsl"), "// reuse barrier");
    let p = program("matmul_racy.wgsl", &src);
    let bufs = [
        Buffer::zeroed(0, 0, 1024),
        Buffer::zeroed(0, 1, 1024),
        Buffer::zeroed(0, 2, 1024),
    ];
    let r = report(&p, &bufs, [4, 4, 1]);
    let text = r.to_text();
    let vars: Vec<&str> = r.races.iter().map(|r| r.variable.as_str()).collect();
    assert_eq!(vars, ["ta", "tb"], "{text}");
    // The next tile's stores (lines 17 and 18) against the previous
    // tile's reads (line 21).
    assert_eq!((r.races[0].first.line, r.races[0].second.line), (17, 21));
    assert_eq!((r.races[1].first.line, r.races[1].second.line), (18, 21));
    assert!(r.races.iter().all(|r| r.kind == RaceKind::WriteRead));
}

#[test]
fn storage_races_between_workgroups_are_told_apart_from_races_within_one() {
    let p = program("last_writer.wgsl", &source("last_writer.wgsl"));
    let r = report(&p, &[Buffer::zeroed(0, 0, 36)], [2, 1, 1]);
    let text = r.to_text();
    let summary: Vec<(RaceKind, bool, u32, u32)> = r
        .races
        .iter()
        .map(|r| (r.kind, r.between_workgroups(), r.first.line, r.second.line))
        .collect();
    assert_eq!(
        summary,
        [
            (RaceKind::WriteWrite, false, 11, 11),
            (RaceKind::WriteRead, false, 11, 13),
            (RaceKind::WriteWrite, true, 11, 11),
            (RaceKind::WriteRead, true, 11, 13),
        ],
        "{text}"
    );
    assert!(r.races.iter().all(|r| r.element == "result.last"), "{text}");
    let between = &r.races[2];
    assert_eq!(between.first.invocation.workgroup_id(), Some([0, 0, 0]));
    assert_eq!(between.second.invocation.workgroup_id(), Some([1, 0, 0]));
    assert!(between.remedy().contains("no barrier orders"), "{text}");
}

#[test]
fn a_shader_racing_everywhere_gets_capped_reports() {
    // Twelve racing stores to one variable, from twelve lines.
    let mut src = String::from(
        "@group(0) @binding(0) var<storage, read_write> big: array<u32>;\n\
         @compute @workgroup_size(64)\n\
         fn main(@builtin(global_invocation_id) gid: vec3<u32>) {\n",
    );
    for k in 0..12 {
        src.push_str(&format!("    big[{k}u] = gid.x;\n"));
    }
    src.push_str("}\n");
    let p = program("many.wgsl", &src);
    let r = report(&p, &[Buffer::zeroed(0, 0, 64)], [2, 1, 1]);
    let within = r.races.iter().filter(|r| !r.between_workgroups()).count();
    assert_eq!(
        r.races.len(),
        wgsim_runtime::check::races::MAX_REPORTS_PER_VARIABLE
    );
    assert_eq!(within, 8, "the first races found are kept");
    let omitted: u64 = r.omitted.iter().map(|(_, n)| n).sum();
    assert_eq!(r.omitted[0].0, "big");
    assert_eq!(omitted, 24 - 8, "12 lines, within and between workgroups");
    assert!(r
        .to_text()
        .contains("16 more pairs of racing lines on `big`"));

    // Every invocation writing every word of a buffer: one report per
    // kind, all elements counted.
    let p = program("everywhere.wgsl", &source("everywhere.wgsl"));
    let r = report(&p, &[Buffer::zeroed(0, 0, 4096)], [2, 1, 1]);
    assert_eq!(r.races.len(), 2, "{}", r.to_text());
    assert!(r.races.iter().all(|r| r.elements == 1024));
}

#[test]
fn the_shipped_compute_shaders_are_race_free() {
    let root = env!("CARGO_MANIFEST_DIR");
    let load = |name: &str| {
        let path = format!("{root}/shaders/compute/{name}.wgsl");
        program(name, &std::fs::read_to_string(path).unwrap())
    };
    let cases: [(&str, Vec<Buffer>, [u32; 3]); 5] = [
        (
            "blinn_phong",
            vec![Buffer::zeroed(0, 0, 64 * 64 * 16)],
            [8, 8, 1],
        ),
        (
            "histogram",
            vec![
                Buffer::from_u32(
                    0,
                    0,
                    &(0..16384u32)
                        .map(|i| i.wrapping_mul(2654435761))
                        .collect::<Vec<_>>(),
                ),
                Buffer::zeroed(0, 1, 1024),
            ],
            [8, 1, 1],
        ),
        (
            "mandelbrot",
            vec![Buffer::zeroed(0, 0, 64 * 64 * 4)],
            [8, 8, 1],
        ),
        (
            "prefix_sum",
            vec![
                Buffer::from_u32(0, 0, &(0..4096u32).collect::<Vec<_>>()),
                Buffer::zeroed(0, 1, 16384),
                Buffer::zeroed(0, 2, 64),
            ],
            [16, 1, 1],
        ),
        (
            "saxpy",
            vec![
                Buffer::from_u32(0, 0, &f32s((0..1024).map(|i| i as f32))),
                Buffer::zeroed(0, 1, 4096),
                Buffer::from_u32(0, 2, &f32s([2.0])),
            ],
            [4, 1, 1],
        ),
    ];
    for (name, buffers, groups) in cases {
        let p = load(name);
        let (r, _) = check(&p, &buffers, groups, 32, 1, true);
        let r = r.unwrap();
        assert_eq!(r, RaceReport::default(), "{name}: {}", r.to_text());
    }
}

fn wgsim(args: &[&str]) -> std::process::Output {
    Command::new(env!("CARGO_BIN_EXE_wgsim"))
        .args(args)
        .current_dir(env!("CARGO_MANIFEST_DIR"))
        .output()
        .expect("run wgsim")
}

#[test]
fn the_command_line_reports_races_on_stderr_and_in_json() {
    let shader = "tests/wgsl/races/last_writer.wgsl";
    let o = wgsim(&[
        "compute",
        shader,
        "--dispatch",
        "2",
        "--buffer",
        "0:0:36",
        "--check",
        "races",
    ]);
    assert!(o.status.success());
    let err = String::from_utf8_lossy(&o.stderr);
    assert!(
        err.contains("race: write-write on `result.last` (var<storage> result)"),
        "{err}"
    );
    assert!(err.contains("write at tests/wgsl/races/last_writer.wgsl:11:5 by workgroup (0, 0, 0) local (0, 0, 0)"), "{err}");
    // The buffer is printed as without the check.
    let plain = wgsim(&["compute", shader, "--dispatch", "2", "--buffer", "0:0:36"]);
    assert_eq!(o.stdout, plain.stdout);

    let o = wgsim(&[
        "compute",
        shader,
        "--dispatch",
        "2",
        "--buffer",
        "0:0:36",
        "--check",
        "races",
        "--json",
    ]);
    assert!(o.status.success());
    let v: serde_json::Value = serde_json::from_slice(&o.stdout).unwrap();
    let races = v["races"]["races"].as_array().unwrap();
    assert_eq!(races.len(), 4);
    assert_eq!(races[0]["kind"], "write-write");
    assert_eq!(races[0]["element"], "result.last");
    assert_eq!(races[0]["first"]["line"], 11);
    assert_eq!(races[1]["second"]["access"], "read");
    assert!(v["buffers"][0]["u32"].is_array());

    let correct = "tests/wgsl/races/reduce.wgsl";
    let o = wgsim(&[
        "compute",
        correct,
        "--dispatch",
        "1",
        "--buffer",
        "0:0:256",
        "--buffer",
        "0:1:4",
        "--check",
        "races",
    ]);
    assert!(o.status.success());
    assert!(String::from_utf8_lossy(&o.stderr).contains("race check: no data races"));

    let o = wgsim(&[
        "compute",
        correct,
        "--dispatch",
        "1",
        "--buffer",
        "0:0:256",
        "--buffer",
        "0:1:4",
        "--check",
        "speed",
    ]);
    assert!(!o.status.success());
    let err = String::from_utf8_lossy(&o.stderr);
    assert!(err.contains("--check speed: unknown check"), "{err}");
}

const OUT_OF_BOUNDS: &str = "\
@group(0) @binding(0) var<storage, read_write> data: array<u32>;
var<workgroup> tile: array<u32, 8>;

@compute @workgroup_size(8)
fn main(@builtin(local_invocation_index) li: u32) {
    var local: array<f32, 4>;
    local[li % 5u] = 1.0;
    tile[min(li + 1u, 8u)] = li;
    workgroupBarrier();
    let v = vec3<u32>(1u, 2u, 3u);
    data[li * 2u] = tile[li] + v[li % 4u] + u32(local[0]);
}
";

/// `(text, line, index, len, count, first local id, clamped)`.
type Violation<'a> = (&'a str, u32, i64, u32, u64, [u32; 3], bool);

fn compile_checked(name: &str, source: &str, check_bounds: bool) -> Program {
    let module = ShaderModule::parse(name, source).unwrap_or_else(|e| panic!("{e}"));
    let options = CompileOptions {
        check_bounds,
        ..CompileOptions::default()
    };
    compile(&module, None, &options).unwrap_or_else(|e| panic!("{e}"))
}

fn bounds_report(
    program: &Program,
    buffers: &mut [Buffer],
    groups: [u32; 3],
    w: usize,
) -> BoundsReport {
    let options = ComputeOptions {
        warp_size: w,
        checks: Checks {
            races: false,
            bounds: true,
        },
        ..ComputeOptions::default()
    };
    let report = dispatch(program, buffers, groups, &options).unwrap();
    report.bounds.expect("a bounds report")
}

#[test]
fn every_kind_of_index_past_the_end_is_reported_with_its_index_and_length() {
    let checked = compile_checked("oob.wgsl", OUT_OF_BOUNDS, true);
    let plain = compile_checked("oob.wgsl", OUT_OF_BOUNDS, false);
    assert!(
        !plain
            .code
            .iter()
            .any(|op| matches!(op, wgsim_vm::bytecode::Op::CheckBounds { .. })),
        "no check is compiled in unless asked"
    );
    assert!(plain.debug.bounds.is_empty());
    let mut reference = vec![Buffer::zeroed(0, 0, 40)];
    dispatch(
        &plain,
        &mut reference,
        [2, 1, 1],
        &ComputeOptions::default(),
    )
    .unwrap();
    let mut first: Option<BoundsReport> = None;
    for &w in &WIDTHS {
        let mut buffers = vec![Buffer::zeroed(0, 0, 40)];
        let r = bounds_report(&checked, &mut buffers, [2, 1, 1], w);
        assert_eq!(
            buffers, reference,
            "warp {w}: the checks changed the results"
        );
        match &first {
            None => first = Some(r),
            Some(f) => assert_eq!(&r, f, "warp {w}: a different report"),
        }
    }
    let r = first.unwrap();
    let text = r.to_text();
    let got: Vec<Violation> = r
        .violations
        .iter()
        .map(|v| {
            (
                v.text.as_str(),
                v.line,
                v.index,
                v.len,
                v.count,
                match v.invocation {
                    Invocation::Compute {
                        local_invocation_id,
                        ..
                    } => local_invocation_id,
                    other => panic!("{other}"),
                },
                v.clamped,
            )
        })
        .collect();
    assert_eq!(
        got,
        [
            // A function-local array (registers): li = 4 in both workgroups.
            ("local[li % 5u]", 7, 4, 4, 2, [4, 0, 0], true),
            // A workgroup array: li = 7.
            ("tile[min(li + 1u, 8u)]", 8, 8, 8, 2, [7, 0, 0], true),
            // A runtime-sized storage array of 10 words: li = 5, 6, 7.
            ("data[li * 2u]", 11, 10, 10, 6, [5, 0, 0], false),
            // A vector value: li % 4 = 3.
            ("v[li % 4u]", 11, 3, 3, 4, [3, 0, 0], true),
        ],
        "{text}"
    );
    assert_eq!(r.violations[2].max_index, 14);
    assert!(text.contains("out of bounds: `data[li * 2u]` at oob.wgsl:11:5: index 10 with length 10 by workgroup (0, 0, 0) local (5, 0, 0); 6 invocations in all (largest index 14), each read as zero, or the write dropped"), "{text}");
}

#[test]
fn the_shipped_and_correct_shaders_index_in_bounds() {
    for name in [
        "reduce.wgsl",
        "scan.wgsl",
        "matmul_tiled.wgsl",
        "neighbours.wgsl",
    ] {
        let p = compile_checked(name, &source(name), true);
        let (mut buffers, groups) = match name {
            "reduce.wgsl" => (reduce_input(), [2, 1, 1]),
            "scan.wgsl" => (vec![Buffer::zeroed(0, 0, 256)], [2, 1, 1]),
            "matmul_tiled.wgsl" => (
                vec![
                    Buffer::zeroed(0, 0, 1024),
                    Buffer::zeroed(0, 1, 1024),
                    Buffer::zeroed(0, 2, 1024),
                ],
                [4, 4, 1],
            ),
            _ => (
                vec![Buffer::zeroed(0, 0, 260), Buffer::zeroed(0, 1, 256)],
                [1, 1, 1],
            ),
        };
        let r = bounds_report(&p, &mut buffers, groups, 32);
        assert_eq!(r, BoundsReport::default(), "{name}: {}", r.to_text());
    }
}

#[test]
fn the_command_line_checks_bounds_and_races_together() {
    let dir = std::path::Path::new(env!("CARGO_TARGET_TMPDIR")).join("checks");
    std::fs::create_dir_all(&dir).unwrap();
    let shader = dir.join("oob.wgsl");
    std::fs::write(&shader, OUT_OF_BOUNDS).unwrap();
    let shader = shader.to_str().unwrap();
    let o = wgsim(&[
        "compute",
        shader,
        "--dispatch",
        "2",
        "--buffer",
        "0:0:40",
        "--check",
        "bounds,races",
        "--json",
    ]);
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let v: serde_json::Value = serde_json::from_slice(&o.stdout).unwrap();
    let oob = v["out_of_bounds"].as_array().unwrap();
    assert_eq!(oob.len(), 4);
    assert_eq!(oob[2]["access"], "data[li * 2u]");
    assert_eq!(oob[2]["effect"], "zero or dropped");
    assert_eq!(oob[0]["effect"], "clamped");
    // The clamped store makes invocations 6 and 7 both write tile[7], and
    // every workgroup writes data[0..10]: races the race checker sees.
    let races = v["races"]["races"].as_array().unwrap();
    assert!(races.iter().any(|r| r["element"] == "tile[7]"), "{races:?}");
    let plain = wgsim(&[
        "compute",
        shader,
        "--dispatch",
        "2",
        "--buffer",
        "0:0:40",
        "--json",
    ]);
    let p: serde_json::Value = serde_json::from_slice(&plain.stdout).unwrap();
    assert_eq!(p["buffers"], v["buffers"], "the checks change no result");
    assert!(p.get("out_of_bounds").is_none() && p.get("races").is_none());
}

#[test]
fn a_dispatch_too_big_to_check_is_refused_before_it_runs() {
    let p = program("reduce.wgsl", &source("reduce.wgsl"));
    let mut buffers = reduce_input();
    let options = ComputeOptions {
        checks: Checks {
            races: true,
            bounds: false,
        },
        ..ComputeOptions::default()
    };
    let e = dispatch(&p, &mut buffers, [65535, 65535, 2], &options).unwrap_err();
    let text = e.to_string();
    assert!(
        text.contains("workgroups of a dispatch checked for races"),
        "{text}"
    );
    assert_eq!(buffers, reduce_input(), "nothing ran");
}

// Render passes: every vertex and fragment invocation of a pass is
// unordered with every other, across draws.

/// Render the scene `tests/wgsl/races/NAME.toml` with `checks` at
/// `warp_size` and `threads`: the pass's reports and the target's bytes.
fn render_checked(
    name: &str,
    checks: Checks,
    warp_size: usize,
    threads: usize,
) -> (Option<RaceReport>, Option<BoundsReport>, Vec<u8>) {
    use wgsim_runtime::scene::run::{SceneOptions, TargetImage};
    let path = format!(
        "{}/tests/wgsl/races/{name}.toml",
        env!("CARGO_MANIFEST_DIR")
    );
    let mut options = SceneOptions {
        checks,
        ..SceneOptions::default()
    };
    options.render.warp_size = warp_size;
    options.render.parallel = threads > 1;
    let scene = wgsim_runtime::scene::Scene::load(std::path::Path::new(&path), &options)
        .unwrap_or_else(|e| panic!("{name}: {e}"));
    let pool = rayon::ThreadPoolBuilder::new()
        .num_threads(threads)
        .build()
        .unwrap();
    let mut out = pool
        .install(|| scene.render(&options))
        .unwrap_or_else(|e| panic!("{name}: {e}"));
    let pass = out.passes.remove(0);
    let image = match &out.targets["color"] {
        TargetImage::Color(c) => c.to_rgba8(),
        TargetImage::Depth(_) => unreachable!(),
    };
    (pass.races, pass.bounds, image)
}

/// The pass's reports with both checks, after checking that every warp
/// width and two threads give the same reports, and that the image is
/// the one rendered without checks.
fn render_reports(name: &str) -> (RaceReport, BoundsReport) {
    let both = Checks {
        races: true,
        bounds: true,
    };
    let (none, _, plain) = render_checked(name, Checks::default(), 32, 1);
    assert!(none.is_none());
    let (races, bounds, image) = render_checked(name, both, 32, 1);
    assert_eq!(image, plain, "{name}: the checks changed the image");
    for &w in &WIDTHS {
        for threads in [1, 2] {
            let (r, b, _) = render_checked(name, both, w, threads);
            assert_eq!(
                (&r, &b),
                (&races, &bounds),
                "{name}: warp {w}, {threads} threads"
            );
        }
    }
    (races.unwrap(), bounds.unwrap())
}

#[test]
fn draws_shading_every_pixel_once_do_not_race() {
    let (races, bounds) = render_reports("render_apart");
    assert_eq!(races, RaceReport::default(), "{}", races.to_text());
    assert_eq!(bounds, BoundsReport::default(), "{}", bounds.to_text());
}

#[test]
fn overlapping_draws_writing_one_pixel_race() {
    let (races, _) = render_reports("render_overlap");
    let text = races.to_text();
    assert_eq!(races.races.len(), 1, "{text}");
    let race = &races.races[0];
    assert_eq!(race.kind, RaceKind::WriteWrite, "{text}");
    assert_eq!(race.variable, "owner");
    // Columns 4..8 of 16 rows; the lowest pixel of each draw.
    assert_eq!(race.element, "owner[4]", "{text}");
    assert_eq!(race.elements, 64, "{text}");
    let fragment = |draw| Invocation::Fragment {
        draw,
        primitive: 0,
        position: [4, 0],
        sample: None,
    };
    assert_eq!(race.first.invocation, fragment(0), "{text}");
    assert_eq!(race.second.invocation, fragment(1), "{text}");
    assert_eq!((race.first.line, race.second.line), (37, 37), "{text}");
    assert!(race.first.file.ends_with("render_owner.wgsl"), "{text}");
    assert!(race.remedy().contains("not even draw order"), "{text}");
    // The atomic counter beside it does not race.
    assert!(!text.contains("shaded"), "{text}");
}

#[test]
fn vertices_reading_what_fragments_of_the_pass_write_race() {
    let (races, _) = render_reports("render_reading");
    let text = races.to_text();
    assert_eq!(races.races.len(), 1, "{text}");
    let race = &races.races[0];
    assert_eq!(race.kind, RaceKind::WriteRead, "{text}");
    // Read through another binding of the same buffer.
    assert_eq!(race.element, "owner[0]", "{text}");
    assert_eq!(
        race.first.invocation,
        Invocation::Fragment {
            draw: 0,
            primitive: 0,
            position: [0, 0],
            sample: None
        },
        "{text}"
    );
    assert_eq!(
        race.second.invocation,
        Invocation::Vertex {
            draw: 1,
            vertex_index: 0,
            instance_index: 0
        },
        "{text}"
    );
    assert_eq!((race.first.line, race.second.line), (37, 30), "{text}");
}

#[test]
fn fragments_indexing_past_a_table_are_reported() {
    let (races, bounds) = render_reports("render_table");
    assert_eq!(races, RaceReport::default());
    let text = bounds.to_text();
    assert_eq!(bounds.violations.len(), 1, "{text}");
    let v = &bounds.violations[0];
    assert_eq!(v.text, "table[u32(p.x)]");
    assert_eq!((v.index, v.len, v.max_index), (4, 4, 15), "{text}");
    // Columns 4..16 of 16 rows.
    assert_eq!(v.count, 192, "{text}");
    assert!(v.clamped);
    assert_eq!(
        v.invocation,
        Invocation::Fragment {
            draw: 0,
            primitive: 0,
            position: [4, 0],
            sample: None
        },
        "{text}"
    );
}

#[test]
fn the_render_command_reports_each_pass_on_stderr() {
    let scene = "tests/wgsl/races/render_overlap.toml";
    let dir = std::env::temp_dir().join(format!("wgsim-render-check-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let (checked, plain) = (dir.join("checked.png"), dir.join("plain.png"));
    let o = wgsim(&[
        "render",
        scene,
        "-o",
        checked.to_str().unwrap(),
        "--check",
        "races,bounds",
    ]);
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let err = String::from_utf8_lossy(&o.stderr);
    assert!(err.contains("pass `marks`: race check:\nrace: write-write on `owner[4]` (var<storage> owner) (and 63 more elements of `owner`)\n  write at tests/wgsl/races/render_owner.wgsl:37:5 by fragment (4, 0) of draw 0 (rasterized primitive 0)\n  write at tests/wgsl/races/render_owner.wgsl:37:5 by fragment (4, 0) of draw 1 (rasterized primitive 0)\n"), "{err}");
    assert!(
        err.contains("pass `marks`: bounds check: no index out of bounds"),
        "{err}"
    );
    let o = wgsim(&["render", scene, "-o", plain.to_str().unwrap()]);
    assert!(o.status.success());
    assert!(!String::from_utf8_lossy(&o.stderr).contains("race"));
    assert_eq!(
        std::fs::read(&checked).unwrap(),
        std::fs::read(&plain).unwrap()
    );
    let o = wgsim(&["render", scene, "--check", "deadlocks"]);
    assert!(!o.status.success());
    assert_eq!(
        String::from_utf8_lossy(&o.stderr).trim(),
        "error: --check deadlocks: unknown check (one of: races, bounds)"
    );
    std::fs::remove_dir_all(&dir).unwrap();
}

#[test]
fn draws_painting_one_storage_texel_race_and_apart_they_do_not() {
    let (races, bounds) = render_reports("render_canvas_apart");
    assert_eq!(races, RaceReport::default(), "{}", races.to_text());
    assert_eq!(bounds, BoundsReport::default(), "{}", bounds.to_text());
    let (races, _) = render_reports("render_canvas_overlap");
    let text = races.to_text();
    assert_eq!(races.races.len(), 1, "{text}");
    let race = &races.races[0];
    assert!(race.texture, "{text}");
    assert_eq!(race.kind, RaceKind::WriteWrite, "{text}");
    assert_eq!(race.element, "canvas(4, 0)", "{text}");
    assert_eq!(race.elements, 64, "{text}");
    assert_eq!(
        race.second.invocation,
        Invocation::Fragment {
            draw: 1,
            primitive: 0,
            position: [4, 0],
            sample: None
        },
        "{text}"
    );
    assert!(text.contains("(storage texture canvas)"), "{text}");
}

#[test]
fn texel_coordinates_out_of_range_are_reported_per_operand() {
    let (races, bounds) = render_reports("render_shifted");
    // Each fragment stores its own (shifted) texel.
    assert_eq!(races, RaceReport::default(), "{}", races.to_text());
    let text = bounds.to_text();
    let got: Vec<_> = bounds
        .violations
        .iter()
        .map(|v| {
            (
                v.text.as_str(),
                v.operand,
                v.clamped,
                v.index,
                v.len,
                v.count,
                v.invocation,
            )
        })
        .collect();
    let fragment = |x, y, primitive| Invocation::Fragment {
        draw: 0,
        primitive,
        position: [x, y],
        sample: None,
    };
    assert_eq!(
        got,
        [
            // The last column stores one texel right of the texture: dropped.
            (
                "textureStore(canvas, q + vec2<i32>(1, 0), vec4f(1.0))",
                Some("x coordinate"),
                false,
                16,
                16,
                16,
                // (15, 0) is in the quad's second triangle.
                fragment(15, 0, 1)
            ),
            // The first row loads one texel above it: clamped.
            (
                "textureLoad(picture, q - vec2<i32>(0, 1), 0)",
                Some("y coordinate"),
                true,
                -1,
                16,
                16,
                fragment(0, 0, 0)
            ),
        ],
        "{text}"
    );
    assert!(
        text.contains("/tests/wgsl/races/render_canvas.wgsl:36:5: index 16 with length 16 by fragment (15, 0) of draw 0"),
        "{text}"
    );
}
