//! End-to-end tests of `wgsim conform --shard I/N` and `--merge`: bad
//! shards are refused by the command line, and on lavapipe three shards
//! merged give the table, the lines and the report of one unsharded run.

#![cfg(feature = "conform")]

use serde_json::Value as Json;
use std::path::{Path, PathBuf};
use std::process::{Command, Output};

fn wgsim(args: &[&str]) -> Output {
    Command::new(env!("CARGO_BIN_EXE_wgsim"))
        .args(args)
        .current_dir(env!("CARGO_MANIFEST_DIR"))
        .output()
        .expect("run wgsim")
}

fn scratch() -> PathBuf {
    let dir = Path::new(env!("CARGO_TARGET_TMPDIR")).join("conform-shards");
    std::fs::create_dir_all(&dir).unwrap();
    dir
}

#[test]
fn bad_shards_are_refused_naming_the_flag() {
    for (shard, text) in [
        ("0/3", "I must be between 1 and N (3)"),
        ("4/3", "I must be between 1 and N (3)"),
        ("1/0", "N must be at least 1"),
        ("x/3", "I `x` is not a whole number"),
        ("3", "expected I/N"),
        ("-1/3", "I `-1` is not a whole number"),
    ] {
        let out = wgsim(&["conform", "--shard", shard]);
        assert!(!out.status.success(), "{shard}");
        let err = String::from_utf8_lossy(&out.stderr);
        assert!(
            err.contains("--shard") && err.contains(text),
            "{shard}: {err}"
        );
    }
    let out = wgsim(&["conform", "--shard", "1/2", "--table", "t.md"]);
    assert!(!out.status.success());
    let err = String::from_utf8_lossy(&out.stderr);
    assert!(err.contains("writes no table"), "{err}");
}

#[test]
fn merge_refuses_a_missing_shard_and_reports_that_are_not_reports() {
    let dir = scratch();
    let bad = dir.join("not-a-report.json");
    std::fs::write(&bad, "{\"cases\": []}").unwrap();
    let out = wgsim(&["conform", "--merge", bad.to_str().unwrap()]);
    assert!(!out.status.success());
    let err = String::from_utf8_lossy(&out.stderr);
    assert!(
        err.contains("not-a-report.json")
            && err.contains("not a `wgsim conform --shard I/N --json` report"),
        "{err}"
    );
    // A well-formed report of shard 2 of 3 alone: 1/3 and 3/3 are missing.
    let lone = dir.join("lone.json");
    std::fs::write(
        &lone,
        r#"{"wgsim_conform_report": 1, "reference": "x", "shard": {"index": 2, "count": 3}, "total_cases": 0, "cases": []}"#,
    )
    .unwrap();
    let out = wgsim(&["conform", "--merge", lone.to_str().unwrap()]);
    assert!(!out.status.success());
    let err = String::from_utf8_lossy(&out.stderr);
    assert!(err.contains("shards 1/3, 3/3 are missing"), "{err}");
}

/// The report's cases and what a run printed (its "wrote" and "shard"
/// lines left out: they hold times and parts).
fn cases_and_lines(out: &Output) -> (Json, Vec<String>) {
    assert!(
        out.status.code().is_some_and(|c| c <= 1),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    let report: Json = serde_json::from_slice(&out.stdout).expect("one JSON report");
    let lines = String::from_utf8_lossy(&out.stderr)
        .lines()
        .filter(|l| !l.starts_with("wrote ") && !l.starts_with("shard "))
        .map(str::to_string)
        .collect();
    (report["cases"].clone(), lines)
}

#[test]
fn three_merged_shards_give_the_unsharded_table() {
    if wgsim_conformance::lavapipe_or_skip().is_none() {
        return;
    }
    let dir = scratch();
    let whole_table = dir.join("whole.md");
    let whole = wgsim(&[
        "conform",
        "--table",
        whole_table.to_str().unwrap(),
        "--json",
    ]);
    let (whole_cases, whole_lines) = cases_and_lines(&whole);
    let total = whole_cases.as_array().unwrap().len();
    let mut reports = Vec::new();
    let mut run = 0;
    for i in 1..=3 {
        let out = wgsim(&["conform", "--shard", &format!("{i}/3"), "--json"]);
        let report: Json = serde_json::from_slice(&out.stdout).expect("a shard's report");
        assert_eq!(report["shard"]["index"], i);
        assert_eq!(report["total_cases"], total);
        for c in report["cases"].as_array().unwrap() {
            assert_eq!(c["index"].as_u64().unwrap() % 3 + 1, i as u64, "{c}");
        }
        run += report["cases"].as_array().unwrap().len();
        let file = dir.join(format!("shard-{i}.json"));
        std::fs::write(&file, &out.stdout).unwrap();
        reports.push(file);
    }
    assert_eq!(run, total);
    let merged_table = dir.join("merged.md");
    let mut args = vec!["conform", "--merge"];
    args.extend(reports.iter().map(|p| p.to_str().unwrap()));
    args.extend(["--table", merged_table.to_str().unwrap(), "--json"]);
    let merged = wgsim(&args);
    assert_eq!(merged.status.code(), whole.status.code());
    let (merged_cases, merged_lines) = cases_and_lines(&merged);
    assert_eq!(merged_cases, whole_cases);
    assert_eq!(merged_lines, whole_lines);
    assert_eq!(
        std::fs::read_to_string(&merged_table).unwrap(),
        std::fs::read_to_string(&whole_table).unwrap()
    );
    // Two shards of three are not the whole table.
    let out = wgsim(&[
        "conform",
        "--merge",
        reports[0].to_str().unwrap(),
        reports[2].to_str().unwrap(),
    ]);
    assert!(!out.status.success());
    let err = String::from_utf8_lossy(&out.stderr);
    assert!(err.contains("shard 2/3 is missing"), "{err}");
}
