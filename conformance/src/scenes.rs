//! The shipped scenes (`shaders/scenes/`) and the focused render cases
//! (`conformance/tests/render/`): per scene and target, the tolerance
//! (with its reason) and the numbers measured today, as stated in
//! `KNOWN_DIFFERENCES.md` ("Rendering"). `tests/render.rs` asserts them;
//! `wgsim conform --table` counts them.

use crate::buffers::{compare_typed, BufferComparison, BufferOrder, FloatTolerance};
use crate::compare::{compare_images, ImageComparison, Tolerance};
use crate::render::{render_frames, unreadable_reason};
use std::path::{Path, PathBuf};
use wgsim_runtime::scene::{Scene, SceneOptions, TargetImage};

/// A target's expected comparison: its tolerance and the numbers stated
/// for it in `KNOWN_DIFFERENCES.md`.
pub struct Expected {
    /// File name of the scene.
    pub scene: &'static str,
    pub target: &'static str,
    /// `max_fraction_over` is the stated fraction of pixels over
    /// `max_channel`.
    pub tolerance: Tolerance,
    /// The largest channel difference stated (format units).
    pub max_diff: f64,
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
const F16_POW: &str = "f16 shading: llvmpipe's `pow(x, 24.0h)` on f16 is up to 3 ULP of f16 from wgsim's (pow computed in f32, rounded once to f16), and normalize/dot up to 2 ULP; the specular highlight amplifies it (`wgsim conform` of a pow sweep shows the 3 ULP)";
const ANISOTROPY: &str = "anisotropic filtering: both sides filter anisotropically (lavapipe too: its image changes with the sampler's anisotropy), with different filters; Vulkan leaves the anisotropic filter to the implementation";
const FILTER: &str = "texture filtering: implicit LOD (llvmpipe computes derivatives and log2 with approximations) and trilinear blending weights in fixed point";

/// Every target whose comparison is not bit-identical, with its
/// tolerance and the measured maximum difference.
pub const EXPECTED: &[Expected] = &[
    e("blend.toml", "color", 2.0, tol(2.0, 0.0, BLEND)),
    e("dual_source.toml", "color", 1.0, tol(1.0, 0.0, BLEND)),
    e(
        "dual_source.toml",
        "hdr",
        0.00048828125,
        tol(0.00049, 0.0, "1 ULP of f16 in a blended value (`src + dst * (1 - src1)`): the same inputs (from the pixel position, exact on both sides), rounded differently in llvmpipe's float blending (not traced further)"),
    ),
    e("deferred.toml", "color", 1.0, tol(1.0, 0.0, ROUNDING)),
    e("f16.toml", "color", 2.0, tol(2.0, 0.0, F16_POW)),
    e("f16.toml", "hdr", 0.037109375, tol(0.0372, 0.0, F16_POW)),
    e(
        "deferred.toml",
        "normal",
        0.00048828125,
        tol(0.00048828125, 0.0, ROUNDING),
    ),
    e("deferred.toml", "occlusion", 1.0, tol(1.0, 0.0, ROUNDING)),
    e(
        "deferred.toml",
        "position",
        4.5627355575561523e-5,
        tol(5e-5, 0.0, ROUNDING),
    ),
    e("dissolve.toml", "color", 216.0, tol(2.0, 0.08, FILTER)),
    e("envmap.toml", "color", 23.0, tol(2.0, 0.00025, FILTER)),
    e("fog.toml", "color", 1.0, tol(1.0, 0.0, ROUNDING)),
    e("lit.toml", "color", 1.0, tol(1.0, 0.0, ROUNDING)),
    e("normal_map.toml", "color", 5.0, tol(2.0, 0.016, FILTER)),
    e("outline.toml", "color", 1.0, tol(1.0, 0.0, ROUNDING)),
    e("pbr.toml", "color", 1.0, tol(1.0, 0.0, ROUNDING)),
    e("parallax.toml", "color", 1.0, tol(1.0, 0.0, ROUNDING)),
    e("particles.toml", "color", 1.0, tol(1.0, 0.0, ROUNDING)),
    e("displacement.toml", "color", 1.0, tol(1.0, 0.0, ROUNDING)),
    e("raymarch.toml", "color", 1.0, tol(1.0, 0.0, ROUNDING)),
    e("triplanar.toml", "color", 1.0, tol(1.0, 0.0, ROUNDING)),
    e("toon.toml", "color", 1.0, tol(1.0, 0.0, ROUNDING)),
    e(
        "toon.toml",
        "geometry",
        0.00048828125,
        tol(0.00048828125, 0.0, ROUNDING),
    ),
    e("toon.toml", "shaded", 1.0, tol(1.0, 0.0, ROUNDING)),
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
    e("textured.toml", "color", 62.0, tol(2.0, 0.24, ANISOTROPY)),
    e("transparency.toml", "color", 1.0, tol(1.0, 0.0, BLEND)),
];

/// A written buffer's expected comparison, where it is not bit-identical
/// in place: how its words are matched up, the ULP its `f32`s may be
/// apart, and why.
pub struct ExpectedBuffer {
    pub scene: &'static str,
    pub buffer: &'static str,
    pub order: BufferOrder,
    /// How far its `f32`s may be apart: also the largest distances
    /// measured today (the test keeps them true).
    pub tolerance: FloatTolerance,
    pub why: &'static str,
}

/// Every written buffer of a scene that is not compared bit-exactly in
/// place (the rest must be).
pub const EXPECTED_BUFFERS: &[ExpectedBuffer] = &[
    ExpectedBuffer {
        scene: "particles.toml",
        buffer: "particles",
        order: BufferOrder::InPlace,
        tolerance: FloatTolerance {
            max_ulp: 0,
            max_abs: 1e-6,
        },
        why: "positions and velocities after up to 160 integration steps from a launch through `inverseSqrt` (2 ULP in WGSL) and LLVM's FMA contraction: at most 7.2e-7 apart (large in ULP only near zero)",
    },
    ExpectedBuffer {
        scene: "particles.toml",
        buffer: "visible",
        order: BufferOrder::Unordered,
        tolerance: FloatTolerance::EXACT,
        why: "an append buffer: each visible particle's index lands at the slot an `atomicAdd` returned, in an order WebGPU leaves open (the image does not depend on it: max blending)",
    },
];

/// The stated expectation for a written buffer of a scene.
pub fn expected_buffer(scene: &str, buffer: &str) -> Option<&'static ExpectedBuffer> {
    EXPECTED_BUFFERS
        .iter()
        .find(|e| e.scene == scene && e.buffer == buffer)
}

/// The directory of the shipped scenes.
pub fn scenes_dir() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("../shaders/scenes")
}

/// The directory of the focused render cases.
pub fn cases_dir() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("tests/render")
}

/// The `*.toml` files of `dir`, sorted.
pub fn tomls(dir: &Path) -> Result<Vec<PathBuf>, String> {
    let mut v: Vec<PathBuf> = std::fs::read_dir(dir)
        .map_err(|e| format!("cannot read {}: {e}", dir.display()))?
        .filter_map(|e| e.ok().map(|e| e.path()))
        .filter(|p| p.extension().is_some_and(|e| e == "toml"))
        .collect();
    v.sort();
    Ok(v)
}

/// The stated expectation for a target of a scene (by file name).
pub fn expected(scene: &str, target: &str) -> Option<&'static Expected> {
    EXPECTED
        .iter()
        .find(|e| e.scene == scene && e.target == target)
}

/// A scene drawn both ways: per compared target, its wgsim image and the
/// comparison under its tolerance (the table's, or exact); per buffer its
/// shaders write, the comparison of its values.
pub struct SceneResults {
    pub targets: Vec<(String, TargetImage, ImageComparison)>,
    pub buffers: Vec<(String, BufferComparison)>,
}

/// Compare the buffers `scene`'s shaders write (`ours` after wgsim's run,
/// `theirs` read back from lavapipe), each as its expectation says (`name`:
/// the scene's file name; `tolerance`: that of buffers not listed).
pub fn compare_written_buffers(
    name: &str,
    scene: &Scene,
    ours: &std::collections::BTreeMap<String, Vec<u8>>,
    theirs: &std::collections::BTreeMap<String, Vec<u8>>,
    tolerance: FloatTolerance,
) -> Result<Vec<(String, BufferComparison)>, String> {
    let mut out = Vec::new();
    for (buffer, slot) in scene.written_buffers() {
        let (Some(mine), Some(reference)) = (ours.get(buffer), theirs.get(buffer)) else {
            return Err(format!("{name} buffer `{buffer}`: missing on one side"));
        };
        let (order, tolerance) = expected_buffer(name, buffer)
            .map_or((BufferOrder::InPlace, tolerance), |e| {
                (e.order, e.tolerance)
            });
        let c = compare_typed(mine, reference, &slot.vars, tolerance, order);
        out.push((buffer.to_string(), c));
    }
    for buffer in scene.copied_buffers() {
        let (Some(mine), Some(reference)) = (ours.get(buffer), theirs.get(buffer)) else {
            return Err(format!("{name} buffer `{buffer}`: missing on one side"));
        };
        out.push((
            buffer.to_string(),
            crate::buffers::compare_words(mine, reference),
        ));
    }
    Ok(out)
}

/// Draw a scene both ways (at `size`, or the scene's own) and compare its
/// targets and written buffers.
pub fn run_scene(path: &Path, size: Option<[u32; 2]>) -> Result<SceneResults, String> {
    let shown = path.display();
    let options = SceneOptions {
        size,
        ..SceneOptions::default()
    };
    let scene = Scene::load(path, &options).map_err(|e| format!("{shown}: {e}"))?;
    let ours = scene
        .render(&options)
        .map_err(|e| format!("{shown}: {e}"))?;
    let reference =
        render_frames(&scene, scene.frames(&options)).map_err(|e| format!("{shown}: {e}"))?;
    let name = path
        .file_name()
        .map(|f| f.to_string_lossy().into_owned())
        .unwrap_or_default();
    let mut out = Vec::new();
    let mut targets = ours.targets;
    for (target, image) in &reference.targets {
        if let Some(info) = scene.targets.get(target) {
            if unreadable_reason(info.format, info.samples).is_some() {
                continue;
            }
        }
        let tolerance = expected(&name, target).map_or(Tolerance::EXACT, |e| e.tolerance);
        let mine = targets
            .remove(target)
            .ok_or_else(|| format!("{name} {target}: missing on wgsim's side"))?;
        let c = compare_images(&mine, image, &tolerance)
            .map_err(|e| format!("{name} {target}: {e}"))?;
        out.push((target.clone(), mine, c));
    }
    let buffers = compare_written_buffers(
        &name,
        &scene,
        &ours.buffers,
        &reference.buffers,
        FloatTolerance::EXACT,
    )?;
    Ok(SceneResults {
        targets: out,
        buffers,
    })
}

/// How a scene counts in the conformance table.
#[derive(Clone, Copy, Debug, PartialEq, Eq, PartialOrd, Ord)]
pub enum SceneClass {
    /// Every compared target bit-identical.
    Exact,
    /// Every target within its per-channel limit.
    Within,
    /// Some pixels over the per-channel limit, within the stated fraction
    /// (a known difference of `KNOWN_DIFFERENCES.md`).
    Known,
    /// Some target beyond its tolerance.
    Failing,
}

/// Classify a scene's comparisons (`name`: its file name).
pub fn classify(name: &str, results: &SceneResults) -> SceneClass {
    let mut class = SceneClass::Exact;
    for (_, c) in &results.buffers {
        let this = if !c.is_match() {
            SceneClass::Failing
        } else if c.max_ulp > 0 {
            SceneClass::Within
        } else {
            SceneClass::Exact
        };
        class = class.max(this);
    }
    for (target, _, c) in &results.targets {
        let tolerance = expected(name, target).map_or(Tolerance::EXACT, |e| e.tolerance);
        let this = if !c.passes(&tolerance) {
            SceneClass::Failing
        } else if c.pixels_over > 0 {
            SceneClass::Known
        } else if c.max() > 0.0 {
            SceneClass::Within
        } else {
            SceneClass::Exact
        };
        class = class.max(this);
    }
    class
}
