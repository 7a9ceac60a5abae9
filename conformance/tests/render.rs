//! Render conformance: every scene of `shaders/scenes/` and the focused
//! cases of `tests/render/` drawn by wgsim and by wgpu on lavapipe, every
//! readable target compared.
//!
//! `wgsim_conformance::scenes::EXPECTED` holds, per scene and target, the tolerance (with its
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
//! The buffers the scenes' shaders write are compared value by value in
//! their WGSL types: bit-exact in place, unless
//! `wgsim_conformance::scenes::EXPECTED_BUFFERS` lists the buffer (an
//! append buffer compared as a multiset, a ULP budget), whose stated
//! distance must stay true as well.
//!
//! Scenes are drawn at 256x256 (targets with their own size keep it), to
//! keep the suite short in debug builds.
//!
//! Without lavapipe the tests print `SKIPPED` and pass, unless
//! `WGSIM_REQUIRE_LAVAPIPE=1` makes them fail.

use std::path::Path;
use wgsim_conformance::buffers::FloatTolerance;
use wgsim_conformance::compare::Tolerance;
use wgsim_conformance::lavapipe_or_skip;
use wgsim_conformance::scenes::{
    cases_dir, expected, expected_buffer, scenes_dir, SceneResults, EXPECTED_BUFFERS,
};

/// Draw a scene both ways (see [`wgsim_conformance::scenes::run_scene`]).
fn run_scene(path: &Path, size: Option<[u32; 2]>) -> SceneResults {
    wgsim_conformance::scenes::run_scene(path, size).unwrap_or_else(|e| panic!("{e}"))
}

fn tomls(dir: &Path) -> Vec<std::path::PathBuf> {
    wgsim_conformance::scenes::tomls(dir).unwrap()
}

/// Check every compared target against the table; the failures, one line
/// each.
fn check(name: &str, results: &SceneResults) -> Vec<String> {
    let mut failures = Vec::new();
    for (buffer, c) in &results.buffers {
        let line = format!(
            "{name} buffer {buffer}: {} of {} values differ, max {} ULP, first {:?}",
            c.mismatches, c.scalars, c.max_ulp, c.first
        );
        println!("{line}");
        if !c.is_match() {
            failures.push(format!("{line}: beyond its tolerance"));
        }
        let stated = expected_buffer(name, buffer).map_or(FloatTolerance::EXACT, |e| e.tolerance);
        // The stated bounds are also what is measured: a bound far above
        // the measurement (or a stated exact buffer that is not) is untrue.
        let in_band = match (stated.max_ulp, stated.max_abs) {
            (0, 0.0) => c.max_ulp == 0,
            (ulp, abs) => {
                (ulp == 0 || c.max_ulp >= ulp.div_ceil(4)) && (abs == 0.0 || c.max_abs >= abs / 4.0)
            }
        };
        if !in_band {
            failures.push(format!(
                "{line}, max abs {:e}: the stated bounds are {stated:?} (update EXPECTED_BUFFERS and KNOWN_DIFFERENCES.md)",
                c.max_abs
            ));
        }
    }
    for (target, _, c) in &results.targets {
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
        for (target, _, c) in &results.targets {
            if c.channels == 4 && c.max_diff[3] != 0.0 {
                failures.push(format!("{name} {target}: alpha (coverage) differs"));
            }
        }
        failures.extend(check(&name, &results));
    }
    assert!(failures.is_empty(), "\n{}", failures.join("\n"));
}

#[test]
fn every_listed_buffer_is_a_written_buffer_of_its_scene() {
    for e in EXPECTED_BUFFERS {
        let path = scenes_dir().join(e.scene);
        let scene = wgsim_runtime::scene::Scene::load(&path, &Default::default())
            .unwrap_or_else(|err| panic!("{}: {err}", e.scene));
        assert!(
            scene.written_buffers().contains_key(e.buffer),
            "{} buffer {}: listed, but no shader writes it",
            e.scene,
            e.buffer
        );
    }
}
