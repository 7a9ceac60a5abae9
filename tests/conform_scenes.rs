//! End-to-end tests of `wgsim conform SCENE` on scenes that compute: the
//! buffers their shaders write are compared value by value, in their WGSL
//! types, beside the targets.

#![cfg(feature = "conform")]

use serde_json::Value as Json;
use std::process::{Command, Output};

fn wgsim(args: &[&str]) -> Output {
    Command::new(env!("CARGO_BIN_EXE_wgsim"))
        .args(args)
        .current_dir(env!("CARGO_MANIFEST_DIR"))
        .output()
        .expect("run wgsim")
}

fn report(args: &[&str]) -> (bool, Json) {
    let mut all = vec!["conform"];
    all.extend_from_slice(args);
    all.push("--json");
    let out = wgsim(&all);
    let text = String::from_utf8_lossy(&out.stdout);
    let json = serde_json::from_str(&text)
        .unwrap_or_else(|e| panic!("{e}: {text}\n{}", String::from_utf8_lossy(&out.stderr)));
    (out.status.success(), json)
}

fn buffer<'a>(json: &'a Json, name: &str) -> &'a Json {
    json["buffers"]
        .as_array()
        .unwrap()
        .iter()
        .find(|b| b["buffer"] == name)
        .unwrap_or_else(|| panic!("no buffer `{name}` in {json}"))
}

#[test]
fn a_scenes_written_buffers_are_compared_value_by_value() {
    if wgsim_conformance::lavapipe_or_skip().is_none() {
        return;
    }
    // The ping-pong case: `log` is written by a compute pass in each of
    // three frames, `next` swapped with it.
    let (ok, json) = report(&["conformance/tests/render/pingpong.toml"]);
    assert!(ok, "{json}");
    for name in ["log", "next"] {
        let b = buffer(&json, name);
        assert_eq!(b["pass"], true, "{b}");
        assert_eq!(b["mismatches"], 0, "{b}");
        assert!(b["values"].as_u64().unwrap() > 0, "{b}");
    }
    // Buffers no shader writes are not listed.
    let (_, json) = report(&["shaders/scenes/triangle.toml"]);
    assert_eq!(json["buffers"].as_array().unwrap().len(), 0, "{json}");
}

#[test]
fn the_fountains_buffers_conform_as_known_differences_lists_them() {
    if wgsim_conformance::lavapipe_or_skip().is_none() {
        return;
    }
    let (ok, json) = report(&["shaders/scenes/particles.toml", "--size", "64x64"]);
    assert!(ok, "{json}");
    // The indirect draw's counts are exact.
    let args = buffer(&json, "args");
    assert_eq!(
        (&args["max_ulp"], &args["pass"]),
        (&Json::from(0), &Json::from(true))
    );
    // The simulated particles are a little apart (within the listed
    // absolute bound, whatever --max-ulp says), the gathered indices the
    // same multiset.
    let particles = buffer(&json, "particles");
    assert_eq!(particles["pass"], true, "{particles}");
    let abs = particles["max_abs"].as_f64().unwrap();
    assert!(abs > 0.0 && abs <= 1e-6, "{particles}");
    assert_eq!(buffer(&json, "visible")["pass"], true);
    // The line a user reads names the reason.
    let out = wgsim(&[
        "conform",
        "shaders/scenes/particles.toml",
        "--size",
        "64x64",
    ]);
    let text = String::from_utf8_lossy(&out.stdout);
    assert!(
        text.contains("particles buffer visible: 0 of 16384 values differ")
            && text.contains("compared as KNOWN_DIFFERENCES.md lists it: an append buffer"),
        "{text}"
    );
}

#[test]
fn bad_buffer_bounds_are_refused() {
    for bad in ["-1", "nan", "inf"] {
        let flag = format!("--max-abs={bad}");
        let out = wgsim(&["conform", "shaders/scenes/particles.toml", &flag]);
        assert!(!out.status.success(), "{bad}");
        let err = String::from_utf8_lossy(&out.stderr);
        assert!(err.contains("--max-abs"), "{bad}: {err}");
    }
}
