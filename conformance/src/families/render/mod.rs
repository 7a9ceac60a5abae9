//! Render families: fixed-function state and shading, one scene per case
//! (64x64 targets, the shaders of `conformance/families/`), drawn by wgsim
//! and by wgpu on lavapipe, every readable target compared.
//!
//! Tolerances (format units: LSB of the stored byte for unorm8, absolute
//! for float and depth formats), each with its reason:
//!
//! - **Coverage is exact.** Rasterization, topologies, clipping, culling,
//!   viewport, scissor and MSAA cases draw constant colours with additive
//!   blending, so a pixel (or sample) covered twice or missed shows; every
//!   channel must be bit-identical ([`EXACT`]). Vulkan leaves wgsim no
//!   latitude here once the sub-pixel grid (8 bits, like lavapipe) and the
//!   top-left rule are fixed.
//! - **Depth and stencil are exact**: compare functions and stencil
//!   operations are integer or exact float decisions on interpolated depth
//!   that both sides compute from the same plane (the depth32float targets
//!   are compared too).
//! - **Blending: 2 LSB** on unorm8 ([`BLEND`]): llvmpipe blends in 8-bit
//!   fixed point (each product rounded), wgsim in f32 rounded once; Vulkan
//!   allows either. Blending into rgba16float: 2^-9 ([`BLEND_F16`]).
//! - **Interpolated colours: 1 LSB / 2^-20** ([`SHADING`]): a varying is
//!   a few f32 ULP apart (the plane equations are evaluated in a different
//!   order), which moves a value across an 8-bit rounding boundary.
//! - **Texture filtering** ([`FILTER`]): see the sampling family.
//!
//! Files: `case` (cases, families, tolerances), `scene_text` (the
//! scene text the cases are built from), then the families by what they
//! test: `coverage`, `depth_stencil`, `color_output`, `shading`.

mod case;
mod color_output;
mod coverage;
mod depth_stencil;
mod scene_text;
mod shading;

pub use case::*;

use super::{CaseResult, Outcome};
use crate::compare::compare_images;
use crate::render::{render_scene, unreadable_reason};
use color_output::{blending, formats, write_masks};
use coverage::{clipping_and_culling, msaa, rasterization, topology, viewport_and_scissor};
use depth_stencil::{depth, stencil};
use shading::{derivatives, interpolation, sampling};
use std::fmt::Write as _;
use wgsim_runtime::scene::{Scene, SceneOptions};

/// Draw `case` both ways and classify it: exact, within its tolerance,
/// or beyond it (whether [`super::KNOWN`] lists it is for the caller to
/// check).
pub fn run_case(family: &'static str, case: &RenderCase) -> Result<CaseResult, String> {
    let shown = format!("{family}/{}", case.name);
    let options = SceneOptions::default();
    let scene = Scene::from_text(&shown, &case.scene, &case.dir, &options)
        .map_err(|e| format!("{shown}: {e}"))?;
    let ours = scene
        .render(&options)
        .map_err(|e| format!("{shown}: wgsim: {e}"))?;
    let theirs = render_scene(&scene).map_err(|e| format!("{shown}: lavapipe: {e}"))?;
    let mut exact = true;
    let mut beyond = Vec::new();
    let mut detail = String::new();
    for (target, info) in &scene.targets {
        if unreadable_reason(info.format, info.samples).is_some() {
            continue;
        }
        let (Some(mine), Some(reference)) = (ours.targets.get(target), theirs.targets.get(target))
        else {
            return Err(format!("{shown} {target}: missing on one side"));
        };
        let c = compare_images(mine, reference, &case.tolerance)
            .map_err(|e| format!("{shown} {target}: {e}"))?;
        let _ = write!(
            detail,
            "{target}: max diff {} ({} pixels over {}); ",
            c.max(),
            c.pixels_over,
            case.tolerance.max_channel
        );
        exact &= c.max() == 0.0;
        if !c.passes(&case.tolerance) {
            beyond.push(format!(
                "{target}: max diff {}, {} pixels over {}",
                c.max(),
                c.pixels_over,
                case.tolerance.max_channel
            ));
        }
    }
    let outcome = if !beyond.is_empty() {
        Outcome::Beyond(beyond.join("; "))
    } else if exact {
        Outcome::Exact
    } else {
        Outcome::WithinTolerance
    };
    Ok(CaseResult {
        family,
        case: case.name.clone(),
        outcome,
        detail,
    })
}

/// Every render family.
pub fn families() -> Vec<RenderFamily> {
    vec![
        rasterization(),
        topology(),
        clipping_and_culling(),
        viewport_and_scissor(),
        msaa(),
        depth(),
        stencil(),
        blending(),
        write_masks(),
        formats(),
        interpolation(),
        derivatives(),
        sampling(),
        applications(),
    ]
}

/// The realistic scenes of `shaders/conformance/`, with their tolerances.
fn applications() -> RenderFamily {
    let dir = super::compute::applications_dir();
    let file = "forward.toml";
    let scene = std::fs::read_to_string(dir.join(file))
        .unwrap_or_else(|e| format!("# cannot read {file}: {e}\n"));
    let cases = vec![RenderCase {
        name: file.trim_end_matches(".toml").to_string(),
        scene,
        dir: dir.clone(),
        tolerance: APPLICATION,
    }];
    RenderFamily {
        name: "applications-render",
        covers: "forward.toml: a forward renderer (4 point lights in a uniform array, material struct, mip-mapped texture, loops and helper functions), rgba8unorm-srgb",
        tolerance: "2 LSB (shading arithmetic and trilinear filtering)",
        cases,
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn case_names_are_unique_and_scenes_load() {
        let options = SceneOptions::default();
        for family in families() {
            let mut names = std::collections::BTreeSet::new();
            for c in &family.cases {
                assert!(
                    names.insert(c.name.clone()),
                    "{}: duplicate case {}",
                    family.name,
                    c.name
                );
                Scene::from_text(&c.name, &c.scene, &c.dir, &options)
                    .unwrap_or_else(|e| panic!("{}/{}: {e}\n{}", family.name, c.name, c.scene));
            }
        }
    }
}
