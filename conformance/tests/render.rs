//! Render conformance: every scene of `shaders/scenes/` and the focused
//! cases of `tests/render/` drawn by wgsim and by wgpu on lavapipe, every
//! readable target compared.
//!
//! [`EXPECTED`] holds, per scene and target, the tolerance (with its
//! reason) and the numbers measured today: the largest channel difference
//! and the fraction of pixels over the tolerance's `max_channel`. The test
//! fails when a target leaves its tolerance, and also when a listed
//! difference shrinks to below a quarter of what is stated (or vanishes),
//! so the table and `KNOWN_DIFFERENCES.md` ("Rendering") stay true. A
//! target not in the table must be bit-identical.
//!
//! The focused cases also require exact equality of the alpha channel
//! (coverage: a triangle fan with shared edges and top-left ties, drawn
//! with additive blending so a pixel covered twice or not at all shows).
//!
//! Scenes are drawn at 256x256 (targets with their own size keep it), to
//! keep the suite short in debug builds.
//!
//! Without lavapipe the tests print `SKIPPED` and pass, unless
//! `WGSIM_REQUIRE_LAVAPIPE=1` makes them fail.

use std::path::{Path, PathBuf};
use wgsim_conformance::compare::{compare_images, ImageComparison, Tolerance};
use wgsim_conformance::lavapipe_or_skip;
use wgsim_conformance::render::render_scene;
use wgsim_runtime::scene::{Scene, SceneOptions, TargetImage};

/// A target's expected comparison: its tolerance and the numbers stated
/// for it in `KNOWN_DIFFERENCES.md`.
struct Expected {
    /// File name of the scene.
    scene: &'static str,
    target: &'static str,
    /// `max_fraction_over` is the stated fraction of pixels over
    /// `max_channel`.
    tolerance: Tolerance,
    /// The largest channel difference stated (format units).
    max_diff: f64,
}

/// A tolerance of `max_channel` per channel (format units) with `fraction`
/// of the pixels over it.
const fn tol(max_channel: f32, fraction: f64, why: &'static str) -> Tolerance {
    Tolerance {
        max_channel,
        max_fraction_over: fraction,
        why,
    }
}

const fn e(
    scene: &'static str,
    target: &'static str,
    max_diff: f64,
    tolerance: Tolerance,
) -> Expected {
    Expected {
        scene,
        target,
        tolerance,
        max_diff,
    }
}

const BLEND: &str = "llvmpipe blends unorm8 targets in 8-bit fixed point (src * factor rounded per step); wgsim blends in f32 and rounds once, as Vulkan allows";
const ROUNDING: &str = "1 LSB where a shaded value lands within rounding of a half step: float operations (transcendentals, FMA contraction by LLVM) differ by a few ULP";
const FILTER: &str = "texture filtering: implicit LOD (llvmpipe computes derivatives and log2 with approximations) and trilinear blending weights in fixed point";

const EXPECTED: &[Expected] = &[
    e("blend.toml", "color", 2.0, tol(2.0, 0.0, BLEND)),
    e("dissolve.toml", "color", 216.0, tol(2.0, 0.08, FILTER)),
    e("envmap.toml", "color", 23.0, tol(2.0, 0.00025, FILTER)),
    e("normal_map.toml", "color", 5.0, tol(2.0, 0.016, FILTER)),
    e("outline.toml", "color", 1.0, tol(1.0, 0.0, ROUNDING)),
    e("pbr.toml", "color", 1.0, tol(1.0, 0.0, ROUNDING)),
    e(
        "post.toml",
        "hdr",
        0.00390625,
        tol(0.00390625, 0.0, ROUNDING),
    ),
    e(
        "post.toml",
        "bloom_h",
        0.0078125,
        tol(0.0078125, 0.0, ROUNDING),
    ),
    e(
        "post.toml",
        "bloom",
        0.01171875,
        tol(0.01171875, 0.0, ROUNDING),
    ),
    e("post.toml", "edges", 4.0, tol(2.0, 0.0016, ROUNDING)),
    e("post.toml", "final", 1.0, tol(1.0, 0.0, ROUNDING)),
    e("rim.toml", "color", 1.0, tol(1.0, 0.0, ROUNDING)),
    e("shading.toml", "color", 1.0, tol(1.0, 0.0, ROUNDING)),
    e("shadow.toml", "color", 1.0, tol(1.0, 0.0, ROUNDING)),
    e(
        "shadow.toml",
        "shadow",
        1.8775463104248047e-6,
        tol(2e-6, 0.0, ROUNDING),
    ),
    e("stencil.toml", "color", 1.0, tol(1.0, 0.0, ROUNDING)),
    e("textured.toml", "color", 62.0, tol(2.0, 0.24, FILTER)),
    e("transparency.toml", "color", 1.0, tol(1.0, 0.0, BLEND)),
];

fn scenes_dir() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("../shaders/scenes")
}

fn cases_dir() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("tests/render")
}

fn tomls(dir: &Path) -> Vec<PathBuf> {
    let mut v: Vec<PathBuf> = std::fs::read_dir(dir)
        .unwrap()
        .map(|e| e.unwrap().path())
        .filter(|p| p.extension().is_some_and(|e| e == "toml"))
        .collect();
    v.sort();
    v
}

/// Draw a scene both ways; per compared target, its wgsim image and the
/// comparison under its tolerance (the table's, or exact).
fn run_scene(path: &Path, size: Option<[u32; 2]>) -> Vec<(String, TargetImage, ImageComparison)> {
    let options = SceneOptions {
        size,
        ..SceneOptions::default()
    };
    let scene = Scene::load(path, &options).unwrap_or_else(|e| panic!("{}: {e}", path.display()));
    let ours = scene
        .render(&options)
        .unwrap_or_else(|e| panic!("{}: {e}", path.display()));
    let reference = render_scene(&scene).unwrap_or_else(|e| panic!("{}: {e}", path.display()));
    let name = path.file_name().unwrap().to_string_lossy().into_owned();
    let mut out = Vec::new();
    let mut targets = ours.targets;
    for (target, image) in &reference {
        let tolerance = expected(&name, target).map_or(Tolerance::EXACT, |e| e.tolerance);
        let mine = targets.remove(target).unwrap();
        let c = compare_images(&mine, image, &tolerance)
            .unwrap_or_else(|e| panic!("{name} {target}: {e}"));
        out.push((target.clone(), mine, c));
    }
    out
}

fn expected(scene: &str, target: &str) -> Option<&'static Expected> {
    EXPECTED
        .iter()
        .find(|e| e.scene == scene && e.target == target)
}

/// Check every compared target against the table; the failures, one line
/// each.
fn check(name: &str, results: &[(String, TargetImage, ImageComparison)]) -> Vec<String> {
    let mut failures = Vec::new();
    for (target, _, c) in results {
        let line = format!(
            "{name} {target}: max diff {:?} (max {}), {} pixels over ({:.6}), PSNR {:.2} dB",
            c.max_diff,
            c.max(),
            c.pixels_over,
            c.fraction_over,
            c.psnr
        );
        println!("{line}");
        let (tolerance, stated_max) = match expected(name, target) {
            Some(e) => (e.tolerance, e.max_diff),
            None => (Tolerance::EXACT, 0.0),
        };
        let stated_fraction = tolerance.max_fraction_over;
        if !c.passes(&tolerance) {
            failures.push(format!("{line}: beyond tolerance ({})", tolerance.why));
        }
        let in_band = |measured: f64, stated: f64| {
            if stated == 0.0 {
                measured == 0.0
            } else {
                measured >= stated / 4.0 && measured <= stated
            }
        };
        if !in_band(c.max(), stated_max) {
            failures.push(format!(
                "{line}: the stated max diff is {stated_max} (update the table and KNOWN_DIFFERENCES.md)"
            ));
        }
        if stated_fraction > 0.0 && c.fraction_over < stated_fraction / 4.0 {
            failures.push(format!(
                "{line}: the stated fraction over is {stated_fraction}, far more than measured \
                 (update the table and KNOWN_DIFFERENCES.md)"
            ));
        }
    }
    failures
}

#[test]
fn every_scene_matches_lavapipe() {
    if lavapipe_or_skip().is_none() {
        return;
    }
    let mut failures = Vec::new();
    for path in tomls(&scenes_dir()) {
        let name = path.file_name().unwrap().to_string_lossy().into_owned();
        let results = run_scene(&path, Some([256, 256]));
        failures.extend(check(&name, &results));
    }
    assert!(failures.is_empty(), "\n{}", failures.join("\n"));
}

#[test]
fn focused_cases_match_lavapipe() {
    if lavapipe_or_skip().is_none() {
        return;
    }
    let mut failures = Vec::new();
    for path in tomls(&cases_dir()) {
        let name = path.file_name().unwrap().to_string_lossy().into_owned();
        let results = run_scene(&path, None);
        // Coverage: the alpha channel of every focused case is exact.
        for (target, _, c) in &results {
            if c.channels == 4 && c.max_diff[3] != 0.0 {
                failures.push(format!("{name} {target}: alpha (coverage) differs"));
            }
        }
        failures.extend(check(&name, &results));
    }
    assert!(failures.is_empty(), "\n{}", failures.join("\n"));
}
