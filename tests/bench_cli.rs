//! End-to-end test of `wgsim bench render`: the shape of its tables and of
//! its JSON (never the numbers, which depend on the machine).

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

/// The cells of the Markdown table rows (header, separator, rows).
fn table_rows(text: &str) -> Vec<Vec<String>> {
    text.lines()
        .filter(|l| l.starts_with('|'))
        .map(|l| {
            l.trim_matches('|')
                .split('|')
                .map(|c| c.trim().to_string())
                .collect()
        })
        .collect()
}

#[test]
fn quick_bench_of_one_effect_prints_it_beside_the_baseline() {
    let o = wgsim(&["bench", "render", "--quick", "blend"]);
    assert!(o.status.success(), "{}", stderr(&o));
    let text = stdout(&o);
    assert!(text.contains("median of 3 runs"), "{text}");
    assert!(text.contains("effect costs"), "{text}");
    // Only synthetic scenes were asked for: no table of shipped scenes.
    assert!(!text.contains("shipped scenes"), "{text}");
    assert!(
        text.contains("check: `minimal` ran no optional stage"),
        "{text}"
    );
    let rows = table_rows(&text);
    assert_eq!(rows.len(), 4, "header, separator, minimal, blend: {text}");
    assert_eq!(
        rows[0],
        [
            "scene",
            "size",
            "threads",
            "median ms",
            "ratio to minimal",
            "optional stages run"
        ]
    );
    assert!(rows[1]
        .iter()
        .all(|c| c.chars().all(|ch| ch == '-' || ch == ':')));
    for (row, scene, stages) in [
        (&rows[2], "minimal", "none"),
        (&rows[3], "blend", "blending"),
    ] {
        assert_eq!(row.len(), 6, "{row:?}");
        assert_eq!(row[0], scene);
        assert_eq!(row[1], "256x256");
        assert_eq!(row[2], "1");
        let ms: f64 = row[3].parse().expect("median ms is a number");
        assert!(ms > 0.0, "{row:?}");
        let ratio: f64 = row[4].parse().expect("ratio is a number");
        assert!(ratio > 0.0, "{row:?}");
        assert_eq!(row[5], stages);
    }
    assert_eq!(rows[2][4], "1.00");
}

#[test]
fn quick_bench_json_has_every_run_and_the_baseline_check() {
    let o = wgsim(&[
        "bench", "render", "--quick", "--sizes", "64x32", "--json", "depth",
    ]);
    assert!(o.status.success(), "{}", stderr(&o));
    let v: serde_json::Value = serde_json::from_str(&stdout(&o)).expect("one JSON object");
    assert_eq!(v["runs"], 3);
    assert_eq!(v["sizes"], serde_json::json!([[64, 32]]));
    assert_eq!(v["threads"], serde_json::json!([1]));
    let effects = v["effects"].as_array().unwrap();
    assert_eq!(effects.len(), 2);
    assert_eq!(effects[0]["scene"], "minimal");
    assert_eq!(effects[0]["ratio"], 1.0);
    assert_eq!(effects[1]["scene"], "depth");
    assert_eq!(
        effects[1]["optional_stages"],
        serde_json::json!(["early-tests", "depth"])
    );
    for e in effects {
        assert_eq!(e["width"], 64);
        assert_eq!(e["height"], 32);
        assert_eq!(e["runs_ms"].as_array().unwrap().len(), 3);
    }
    assert!(v["baseline_check"]
        .as_str()
        .unwrap()
        .contains("no optional stage"));
    assert_eq!(v["scenes"], serde_json::json!([]));
}

#[test]
fn bad_arguments_are_errors_not_panics() {
    for (args, expected) in [
        (&["bench", "render", "--sizes", "0x4"][..], "--sizes 0x4"),
        (&["bench", "render", "--threads", "0"][..], "--threads 0"),
        (&["bench", "render", "no-such-scene"][..], "`no-such-scene`"),
    ] {
        let o = wgsim(args);
        assert_eq!(o.status.code(), Some(1), "{args:?}");
        let err = stderr(&o);
        assert!(err.starts_with("error: "), "{err}");
        assert!(err.contains(expected), "{args:?}: {err}");
        assert!(!err.contains("panicked"), "{err}");
    }
}

#[test]
fn quick_accuracy_bench_measures_every_knob_against_the_reference() {
    let out = std::path::Path::new(env!("CARGO_TARGET_TMPDIR")).join("bench-accuracy");
    let _ = std::fs::remove_dir_all(&out);
    let o = wgsim(&[
        "bench",
        "accuracy",
        "--quick",
        "--scene",
        "shaders/scenes/textured.toml",
        "--scene",
        "shaders/scenes/lit.toml",
        "--out",
        out.to_str().unwrap(),
    ]);
    assert!(o.status.success(), "{}", stderr(&o));
    let text = stdout(&o);
    let rows = table_rows(&text);
    let knobs: std::collections::BTreeSet<&str> =
        rows.iter().skip(2).map(|r| r[0].as_str()).collect();
    for knob in [
        "shading",
        "precision",
        "subpixel-bits",
        "samples",
        "interpolation",
        "filter",
        "warp-size",
    ] {
        assert!(knobs.contains(knob), "{knob} missing:\n{text}");
    }
    let cell = |knob: &str, value: &str, col: usize| -> f64 {
        let r = rows
            .iter()
            .find(|r| r[0] == knob && r[1] == value)
            .unwrap_or_else(|| panic!("{knob} {value}"));
        r[col].trim_end_matches('%').parse().unwrap()
    };
    // The warp size changes the cost, never the image.
    assert_eq!(cell("warp-size", "4", 3), cell("warp-size", "64", 3));
    // More samples and better filtering come closer to the reference.
    assert!(cell("samples", "16", 3) < cell("samples", "1", 3));
    assert!(cell("filter", "aniso16", 3) < cell("filter", "nearest", 3));
    // Affine texture mapping is the worst of all.
    assert!(cell("interpolation", "affine", 3) > cell("interpolation", "perspective", 3));
    // Phong shading is the reference's technique: closer than flat.
    assert!(cell("shading", "phong", 3) < cell("shading", "flat", 3));
    for scene in ["textured", "lit"] {
        for ext in ["md", "csv", "svg", "png"] {
            assert!(
                out.join(format!("accuracy-{scene}.{ext}")).exists(),
                "{scene}.{ext}"
            );
        }
    }
    let png = image::open(out.join("accuracy-lit.png")).unwrap();
    assert_eq!((png.width(), png.height()), (800, 480));
    let csv = std::fs::read_to_string(out.join("accuracy-textured.csv")).unwrap();
    // The table printed for textured.toml (each starts "Scene `PATH`").
    let textured_rows = text
        .split("Scene `")
        .find(|t| t.starts_with("shaders/scenes/textured.toml"))
        .map(|t| table_rows(t).len())
        .unwrap();
    assert_eq!(csv.lines().count(), textured_rows - 2 + 1);
}
