//! The conformance families (`wgsim_conformance::families`): every case
//! run by wgsim and by wgpu on lavapipe. A case must be bit-identical or
//! within its family's tolerance, unless `families::KNOWN` lists it (and
//! `KNOWN_DIFFERENCES.md`, "Conformance families"); a listed case must
//! still be beyond its tolerance, so the list stays true.
//!
//! Without lavapipe the tests print `SKIPPED` and pass, unless
//! `WGSIM_REQUIRE_LAVAPIPE=1` makes them fail.

use wgsim_conformance::families::{compute, known, render, CaseResult, Outcome, KNOWN};
use wgsim_conformance::lavapipe_or_skip;

/// The failures among `results`, one line each (also printing every
/// result).
fn failures(results: &[CaseResult]) -> Vec<String> {
    let mut out = Vec::new();
    for r in results {
        println!("{}/{}: {:?} {}", r.family, r.case, r.outcome, r.detail);
        match (&r.outcome, known(r.family, &r.case)) {
            (Outcome::Beyond(why), None) => {
                out.push(format!("{}/{}: beyond tolerance: {why}", r.family, r.case))
            }
            (Outcome::Exact | Outcome::WithinTolerance, Some(k)) => out.push(format!(
                "{}/{}: listed in KNOWN ({}) but now {:?}: remove it from KNOWN and KNOWN_DIFFERENCES.md",
                r.family, r.case, k.why, r.outcome
            )),
            _ => {}
        }
    }
    out
}

fn run_render(names: &[&str]) {
    if lavapipe_or_skip().is_none() {
        return;
    }
    let mut results = Vec::new();
    let mut errors = Vec::new();
    for family in render::families() {
        if !names.contains(&family.name) {
            continue;
        }
        for case in &family.cases {
            match render::run_case(family.name, case) {
                Ok(r) => results.push(r),
                Err(e) => errors.push(e),
            }
        }
    }
    let mut f = failures(&results);
    f.extend(errors);
    assert!(f.is_empty(), "\n{}", f.join("\n"));
}

#[test]
fn rasterization_families_match_lavapipe() {
    run_render(&[
        "rasterization",
        "topology",
        "clipping-culling",
        "viewport-scissor",
        "msaa",
    ]);
}

#[test]
fn output_merger_families_match_lavapipe() {
    run_render(&["depth", "stencil", "blending", "write-masks", "formats"]);
}

#[test]
fn shading_families_match_lavapipe() {
    run_render(&["interpolation", "derivatives", "applications-render"]);
}

#[test]
fn sampling_family_matches_lavapipe() {
    run_render(&["sampling"]);
}

#[test]
fn compute_families_match_lavapipe() {
    let Some(l) = lavapipe_or_skip() else {
        return;
    };
    let mut results = Vec::new();
    let mut errors = Vec::new();
    for family in compute::families() {
        for case in &family.cases {
            match compute::run_case(l, family.name, case) {
                Ok(r) => results.push(r),
                Err(e) => errors.push(e),
            }
        }
    }
    let mut f = failures(&results);
    f.extend(errors);
    assert!(f.is_empty(), "\n{}", f.join("\n"));
}

#[test]
fn known_differences_name_real_cases() {
    let render = render::families();
    let compute = compute::families();
    for k in KNOWN {
        let found = render
            .iter()
            .filter(|f| f.name == k.family)
            .flat_map(|f| f.cases.iter().map(|c| c.name.as_str()))
            .chain(
                compute
                    .iter()
                    .filter(|f| f.name == k.family)
                    .flat_map(|f| f.cases.iter().map(|c| c.name.as_str())),
            )
            .any(|c| k.covers(k.family, c));
        assert!(found, "KNOWN names no case: {}/{}", k.family, k.case);
    }
}
