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

use super::{CaseResult, Outcome};
use crate::compare::{compare_images, Tolerance};
use crate::render::{render_scene, unreadable_reason};
use std::fmt::Write as _;
use std::path::PathBuf;
use wgsim_runtime::scene::{Scene, SceneOptions};

/// Everything bit-identical.
pub const EXACT: Tolerance = Tolerance::EXACT;

/// Blending precision (see the module documentation).
pub const BLEND: Tolerance = Tolerance {
    max_channel: 2.0,
    max_fraction_over: 0.0,
    why: "llvmpipe blends unorm8 targets in 8-bit fixed point, wgsim in f32 rounded once (Vulkan allows either)",
};

/// Blending into rgba16float: 2^-9 (measured: up to 2^-9 on results in
/// [0.5, 1), 4 f16 ULP there, for `dst * dst` and `dst * dst-alpha` over
/// an interpolated background; the `f16-constant-*` cases narrow it).
pub const BLEND_F16: Tolerance = Tolerance {
    max_channel: 0.001_953_125,
    max_fraction_over: 0.0,
    why: "with constant dyadic colours blending into f16 is bit-identical, with constant decimal ones up to 2 f16 ULP apart (llvmpipe rounds between the blend's steps, wgsim once); over an interpolated background already 1 ULP apart, products of destination values reach 2^-9",
};

/// Interpolated values stored in unorm8.
pub const SHADING: Tolerance = Tolerance {
    max_channel: 1.0,
    max_fraction_over: 0.0,
    why: "interpolated varyings a few f32 ULP apart (plane equations evaluated in another order) cross an 8-bit rounding boundary",
};

/// Interpolated values stored in a float format.
pub const SHADING_F32: Tolerance = Tolerance {
    max_channel: 1.0 / 1_048_576.0,
    max_fraction_over: 0.0,
    why: "interpolated varyings in [0, 1] a few f32 ULP apart (plane equations evaluated in another order): 2^-20",
};

/// Interpolated values stored in rgba16float.
pub const SHADING_F16: Tolerance = Tolerance {
    max_channel: 0.000_976_562_5,
    max_fraction_over: 0.0,
    why: "interpolated varyings a few f32 ULP apart, rounded to f16: one f16 ULP in [0.5, 1)",
};

/// Derivatives of varyings: differences of neighbours, so the varyings'
/// ULP differences are amplified by the scale of 16 in the shader.
pub const DERIVATIVE: Tolerance = Tolerance {
    max_channel: 1.0 / 4096.0,
    max_fraction_over: 0.0,
    why: "dpdx/dpdy of an interpolated varying: the difference of two values each a few ULP apart (WGSL gives derivatives no accuracy bound), scaled by 16",
};

/// Texture filtering of unorm8 textures into unorm8 targets.
pub const FILTER: Tolerance = Tolerance {
    max_channel: 2.0,
    max_fraction_over: 0.0,
    why: "filter weights: llvmpipe quantises bilinear and trilinear weights to 8 bits, wgsim uses f32 weights; 2 LSB on 8-bit texels",
};

/// The realistic scenes: shading arithmetic (`pow`, `normalize`, ...)
/// a few ULP apart, sRGB encoding, and trilinear filtering of a texture.
pub const APPLICATION: Tolerance = Tolerance {
    max_channel: 2.0,
    max_fraction_over: 0.0,
    why: "transcendentals a few ULP apart and FMA contraction move values across rounding boundaries of the sRGB encoding; trilinear weights in fixed point",
};

/// One case of a render family.
#[derive(Clone, Debug)]
pub struct RenderCase {
    /// Unique within its family.
    pub name: String,
    /// The scene, in the scene format, its shaders relative to
    /// [`families_dir`].
    pub scene: String,
    /// The directory the scene's relative paths start from.
    pub dir: PathBuf,
    /// The tolerance of every compared target.
    pub tolerance: Tolerance,
}

/// A render family: a name, what it covers, a summary of its tolerance
/// and its cases.
#[derive(Clone, Debug)]
pub struct RenderFamily {
    /// The family's name (the table's first column).
    pub name: &'static str,
    /// What its cases cover, one line.
    pub covers: &'static str,
    /// Its tolerance in short (the reasons are on the constants).
    pub tolerance: &'static str,
    pub cases: Vec<RenderCase>,
}

/// The directory of the families' shaders.
pub fn families_dir() -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("families")
}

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
        let (Some(mine), Some(reference)) = (ours.targets.get(target), theirs.get(target)) else {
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

// ---------------------------------------------------------------------------
// Scene text.

/// The side of every family's targets, in pixels.
const SIZE: f32 = 64.0;

/// A vertex: pixel position (x right, y down, from the target's top left;
/// fractional), depth, colour, alpha (`uv.x`) and clip w (`uv.y`).
#[derive(Clone, Copy, Debug)]
struct V {
    x: f32,
    y: f32,
    z: f32,
    color: [f32; 3],
    alpha: f32,
    w: f32,
}

/// A vertex at pixel position `(x, y)`, depth 0, grey 0.25, alpha 1, w 1.
fn v(x: f32, y: f32) -> V {
    V {
        x,
        y,
        z: 0.0,
        color: [0.25; 3],
        alpha: 1.0,
        w: 1.0,
    }
}

impl V {
    fn z(self, z: f32) -> V {
        V { z, ..self }
    }
    fn color(self, color: [f32; 3]) -> V {
        V { color, ..self }
    }
    fn alpha(self, alpha: f32) -> V {
        V { alpha, ..self }
    }
    fn w(self, w: f32) -> V {
        V { w, ..self }
    }
}

/// A colour whose channels are whole multiples of 1/255 (51, 76, 102),
/// so that an interpolated constant a few ULP off cannot cross an 8-bit
/// rounding boundary: coverage cases compare exactly.
const CODED: [f32; 3] = [51.0 / 255.0, 76.0 / 255.0, 102.0 / 255.0];

/// A TOML float (Rust's shortest round-trip form, which TOML reads back).
fn num(x: f32) -> String {
    let s = format!("{x:?}");
    if s.contains(['.', 'e', 'n', 'i']) {
        s
    } else {
        format!("{s}.0")
    }
}

/// `[meshes.NAME]` with vertices in pixel coordinates (converted to NDC)
/// and optional indices.
fn mesh(name: &str, vs: &[V], indices: Option<&[u32]>) -> String {
    let list = |f: &dyn Fn(&V) -> String| vs.iter().map(f).collect::<Vec<_>>().join(", ");
    let positions = list(&|v| {
        format!(
            "[{}, {}, {}]",
            num(v.x / (SIZE / 2.0) - 1.0),
            num(1.0 - v.y / (SIZE / 2.0)),
            num(v.z)
        )
    });
    let normals = list(&|v| {
        format!(
            "[{}, {}, {}]",
            num(v.color[0]),
            num(v.color[1]),
            num(v.color[2])
        )
    });
    let uvs = list(&|v| format!("[{}, {}]", num(v.alpha), num(v.w)));
    let mut s = format!(
        "[meshes.{name}]\nkind = \"inline\"\npositions = [{positions}]\nnormals = [{normals}]\nuvs = [{uvs}]\n"
    );
    if let Some(ix) = indices {
        let ix: Vec<String> = ix.iter().map(u32::to_string).collect();
        let _ = writeln!(s, "indices = [{}]", ix.join(", "));
    }
    s.push('\n');
    s
}

/// The two triangles covering the whole target (at depth `z`), colour
/// `color`.
fn fullscreen(name: &str, z: f32, color: [f32; 3]) -> String {
    let c = |x, y| v(x, y).z(z).color(color);
    mesh(
        name,
        &[
            c(0.0, 0.0),
            c(64.0, 0.0),
            c(0.0, 64.0),
            c(64.0, 0.0),
            c(64.0, 64.0),
            c(0.0, 64.0),
        ],
        None,
    )
}

/// A scene of 64x64 targets: `targets` (`NAME = FORMAT` or a full
/// table body), meshes and the rest of the text.
fn scene(description: &str, targets: &[(&str, &str)], body: &str) -> String {
    let mut s = format!("description = \"{description}\"\nsize = [64, 64]\n");
    let readable: Vec<String> = targets.iter().map(|t| format!("\"{}\"", t.0)).collect();
    let _ = writeln!(s, "output = [{}]\n", readable.join(", "));
    for (name, spec) in targets {
        if spec.contains('=') {
            let _ = writeln!(s, "[targets.{name}]\n{spec}\n");
        } else {
            let _ = writeln!(s, "[targets.{name}]\nformat = \"{spec}\"\n");
        }
    }
    s + body
}

/// A one-pass scene: `meshes` drawn by `draws` (each a `[[pass.draw]]`
/// body) into a cleared rgba8unorm target `color`.
fn one_pass(description: &str, meshes: &str, pass_extra: &str, draws: &[String]) -> String {
    let mut body = meshes.to_string();
    let _ = writeln!(
        body,
        "[[pass]]\ncolor = [{{ target = \"color\", clear = [0, 0, 0, 0] }}]\n{pass_extra}"
    );
    for d in draws {
        let _ = writeln!(body, "[[pass.draw]]\n{d}");
    }
    scene(description, &[("color", "rgba8unorm")], &body)
}

/// A basic.wgsl draw of `mesh` with additive blending (coverage shows as
/// accumulated colour) and `extra` keys.
fn additive(mesh: &str, extra: &str) -> String {
    format!("shader = \"basic.wgsl\"\nmesh = \"{mesh}\"\nblend = \"additive\"\n{extra}")
}

fn case(name: impl Into<String>, scene: String, tolerance: Tolerance) -> RenderCase {
    RenderCase {
        name: name.into(),
        scene,
        dir: families_dir(),
        tolerance,
    }
}

/// A deterministic pseudo-random sequence in [0, 1) (an LCG; no
/// dependency).
struct Lcg(u32);

impl Lcg {
    fn next(&mut self) -> f32 {
        self.0 = self.0.wrapping_mul(1_664_525).wrapping_add(1_013_904_223);
        (self.0 >> 8) as f32 / 16_777_216.0
    }
}

/// A fan of `n` triangles around `(cx, cy)` with radius `r` (pixels),
/// indexed: shared edges and a shared vertex.
fn fan(cx: f32, cy: f32, r: f32, n: u32) -> (Vec<V>, Vec<u32>) {
    let mut vs = vec![v(cx, cy)];
    for i in 0..n {
        let t = i as f32 / n as f32 * std::f32::consts::TAU;
        vs.push(v(cx + r * t.cos(), cy + r * t.sin()));
    }
    let mut ix = Vec::new();
    for i in 0..n {
        ix.extend([0, 1 + i, 1 + (i + 1) % n]);
    }
    (vs, ix)
}

/// A grid of `n` x `n` squares of `cell` pixels from `(x0, y0)`, each
/// split along a diagonal (alternating), as an indexed mesh.
fn split_squares(x0: f32, y0: f32, cell: f32, n: u32) -> (Vec<V>, Vec<u32>) {
    let mut vs = Vec::new();
    for j in 0..=n {
        for i in 0..=n {
            vs.push(v(x0 + i as f32 * cell, y0 + j as f32 * cell));
        }
    }
    let at = |i: u32, j: u32| j * (n + 1) + i;
    let mut ix = Vec::new();
    for j in 0..n {
        for i in 0..n {
            let (a, b, c, d) = (at(i, j), at(i + 1, j), at(i, j + 1), at(i + 1, j + 1));
            if (i + j) % 2 == 0 {
                ix.extend([a, b, d, a, d, c]);
            } else {
                ix.extend([a, b, c, b, d, c]);
            }
        }
    }
    (vs, ix)
}

// ---------------------------------------------------------------------------
// Families.

/// Coverage of triangles: shared edges and vertices, top-left ties,
/// vertices on pixel centres and at sub-pixel offsets, tiny and huge
/// triangles.
fn rasterization() -> RenderFamily {
    let mut cases = Vec::new();
    let draw = |name: &str, vs: &[V], ix: Option<&[u32]>| {
        one_pass(name, &mesh("m", vs, ix), "", &[additive("m", "")])
    };
    let (vs, ix) = fan(32.3, 31.7, 28.0, 12);
    cases.push(case("fan-12", draw("fan", &vs, Some(&ix)), EXACT));
    let (vs, ix) = fan(32.5, 32.5, 24.0, 7);
    cases.push(case(
        "fan-7-centre-on-pixel-centre",
        draw("fan", &vs, Some(&ix)),
        EXACT,
    ));
    // Vertices on pixel centres: edges through centres, ties everywhere.
    let (vs, ix) = split_squares(4.5, 4.5, 7.0, 8);
    cases.push(case(
        "squares-vertices-on-pixel-centres",
        draw("sq", &vs, Some(&ix)),
        EXACT,
    ));
    // Vertices on pixel corners: edges between centres.
    let (vs, ix) = split_squares(4.0, 4.0, 7.0, 8);
    cases.push(case(
        "squares-vertices-on-pixel-corners",
        draw("sq", &vs, Some(&ix)),
        EXACT,
    ));
    // Horizontal and vertical edges exactly through pixel centres (the
    // top-left rule decides every pixel on them).
    let (vs, ix) = split_squares(0.5, 0.5, 9.0, 7);
    cases.push(case(
        "squares-axis-edges-through-centres",
        draw("sq", &vs, Some(&ix)),
        EXACT,
    ));
    // Sub-pixel offsets: the same fan moved by k/256 pixel (k = 1/2 is
    // below the 8-bit grid and must snap like lavapipe).
    for (label, k) in [
        ("0", 0.0),
        ("half-grid-step", 0.5),
        ("1", 1.0),
        ("3", 3.0),
        ("128", 128.0),
        ("255", 255.0),
    ] {
        let d = k / 256.0;
        let (vs, ix) = fan(32.5 + d, 32.5 + d * 0.75, 20.0, 9);
        cases.push(case(
            format!("fan-offset-{label}-of-256"),
            draw("fan", &vs, Some(&ix)),
            EXACT,
        ));
    }
    // Tiny triangles: 300 of them, under a pixel each.
    let mut rng = Lcg(7);
    let mut vs = Vec::new();
    for _ in 0..300 {
        let (x, y) = (rng.next() * 62.0 + 1.0, rng.next() * 62.0 + 1.0);
        let s = 0.2 + rng.next() * 0.8;
        vs.extend([
            v(x, y),
            v(x + s * rng.next(), y + s),
            v(x + s, y + s * rng.next()),
        ]);
    }
    cases.push(case("tiny-sub-pixel", draw("tiny", &vs, None), EXACT));
    // Slivers: long thin triangles.
    let mut vs = Vec::new();
    for i in 0..16 {
        let y = 2.0 + i as f32 * 3.9;
        vs.extend([
            v(1.0, y),
            v(63.0, y + 0.3 + i as f32 * 0.07),
            v(1.2, y + 0.9),
        ]);
    }
    cases.push(case("slivers", draw("sliver", &vs, None), EXACT));
    // Huge triangles: vertices far outside the viewport, beyond any
    // guard band; clipping must keep the visible part exact.
    // Up to 1e30: wgsim clips in f32 step for step as lavapipe does, so
    // even where f32 loses the visible part's precision both lose it alike.
    for (label, r) in [
        ("10x", 10.0),
        ("1000x", 1000.0),
        ("1e5x", 1.0e5),
        ("1e7x", 1.0e7),
        ("1e10x", 1.0e10),
        ("1e20x", 1.0e20),
        ("1e30x", 1.0e30),
    ] {
        let s = SIZE * r;
        let vs = [v(-s, 40.0), v(s, -s * 0.7), v(31.3, s)];
        cases.push(case(
            format!("huge-{label}"),
            draw("huge", &vs, None),
            EXACT,
        ));
    }
    // A huge triangle with small w (vertices scaled up after division).
    let vs = [
        v(-300.0, 10.0).w(0.05),
        v(400.0, 20.0).w(0.02),
        v(30.0, 500.0).w(0.5),
    ];
    cases.push(case("huge-small-w", draw("huge", &vs, None), EXACT));
    RenderFamily {
        name: "rasterization",
        covers: "shared edges/vertices, top-left ties, vertices on centres and corners, sub-pixel offsets, tiny, sliver and huge triangles",
        tolerance: "exact",
        cases,
    }
}

/// Every topology, with and without index buffers, strips with restart.
fn topology() -> RenderFamily {
    let mut cases = Vec::new();
    let mut rng = Lcg(11);
    let pts: Vec<V> = (0..24)
        .map(|i| {
            let t = i as f32 / 24.0 * std::f32::consts::TAU;
            let r = 12.0 + rng.next() * 18.0;
            v(32.0 + r * t.cos(), 32.0 + r * t.sin()).color(CODED)
        })
        .collect();
    let reversed: Vec<u32> = (0..pts.len() as u32).rev().collect();
    for topology in [
        "point-list",
        "line-list",
        "line-strip",
        "triangle-list",
        "triangle-strip",
    ] {
        for indexed in [false, true] {
            let ix = indexed.then_some(reversed.as_slice());
            let s = one_pass(
                topology,
                &mesh("m", &pts, ix),
                "",
                &[additive("m", &format!("topology = \"{topology}\""))],
            );
            let name = format!("{topology}{}", if indexed { "-indexed" } else { "" });
            cases.push(case(name, s, EXACT));
        }
    }
    // Pixel-exact points and axis-aligned lines on pixel centres.
    let centres: Vec<V> = (0..32)
        .map(|i| v(1.5 + i as f32 * 2.0, 1.5 + (i * 7 % 31) as f32 * 2.0))
        .collect();
    cases.push(case(
        "point-list-on-pixel-centres",
        one_pass(
            "points",
            &mesh("m", &centres, None),
            "",
            &[additive("m", "topology = \"point-list\"")],
        ),
        EXACT,
    ));
    // Strips with primitive restart are not expressible yet: an inline
    // mesh rejects the restart index (it is past the positions), and its
    // index buffer is always uint32.
    RenderFamily {
        name: "topology",
        covers: "point-list, line-list, line-strip, triangle-list, triangle-strip; non-indexed and indexed; points on pixel centres",
        tolerance: "exact",
        cases,
    }
}

/// Clipping at the near and far planes, and culling.
fn clipping_and_culling() -> RenderFamily {
    let mut cases = Vec::new();
    let targets = [("color", "rgba8unorm"), ("depth", "depth32float")];
    let body = |meshes: String, draws: &[String]| {
        let mut s = meshes;
        s.push_str(
            "[[pass]]\ncolor = [{ target = \"color\", clear = [0, 0, 0, 0] }]\n\
             depth = { target = \"depth\", clear = 1.0 }\n\n",
        );
        for d in draws {
            let _ = writeln!(s, "[[pass.draw]]\n{d}depth-compare = \"always\"\n");
        }
        s
    };
    // Depth crosses z = 0 (near) and z = 1 (far) inside the triangle,
    // with w = 1 and with perspective w.
    for (label, ws) in [("w1", [1.0, 1.0, 1.0]), ("perspective", [0.5, 2.0, 1.3])] {
        let vs = [
            v(4.0, 6.0).z(-0.6).w(ws[0]).color([0.6, 0.2, 0.1]),
            v(60.0, 20.0).z(0.5).w(ws[1]).color([0.1, 0.6, 0.2]),
            v(20.0, 60.0).z(1.7).w(ws[2]).color([0.2, 0.1, 0.6]),
        ];
        cases.push(case(
            format!("near-and-far-{label}"),
            scene(
                "clipping",
                &targets,
                &body(mesh("m", &vs, None), &[additive("m", "")]),
            ),
            SHADING,
        ));
    }
    // Behind the eye: negative w on one vertex.
    let vs = [
        v(10.0, 10.0).z(0.3).w(1.0),
        v(50.0, 12.0).z(0.4).w(-0.5),
        v(30.0, 55.0).z(0.5).w(2.0),
    ];
    cases.push(case(
        "negative-w",
        scene(
            "clipping",
            &targets,
            &body(mesh("m", &vs, None), &[additive("m", "")]),
        ),
        SHADING,
    ));
    // Culling: a counter-clockwise and a clockwise triangle (in
    // framebuffer coordinates, y down, a CCW triangle on screen is CW
    // in NDC) under every cull mode and front face.
    let tris = [
        v(4.0, 4.0),
        v(4.0, 40.0),
        v(30.0, 20.0),
        v(34.0, 24.0),
        v(60.0, 60.0),
        v(60.0, 24.0),
    ];
    for cull in ["none", "front", "back"] {
        for front in ["ccw", "cw"] {
            // No `cull` key: nothing is culled.
            let extra = if cull == "none" {
                format!("front-face = \"{front}\"\n")
            } else {
                format!("front-face = \"{front}\"\ncull = \"{cull}\"\n")
            };
            cases.push(case(
                format!("cull-{cull}-front-{front}"),
                one_pass(
                    "cull",
                    &mesh("m", &tris, None),
                    "",
                    &[additive("m", &extra)],
                ),
                EXACT,
            ));
        }
    }
    RenderFamily {
        name: "clipping-culling",
        covers: "near and far planes (w = 1 and perspective), negative w, cull none/front/back x front face ccw/cw",
        tolerance: "culling exact; clipped triangles 1 LSB (colour and depth interpolated at new vertices)",
        cases,
    }
}

/// Viewports (offset, sub-rectangle, fractional, depth range) and scissor.
fn viewport_and_scissor() -> RenderFamily {
    let mut cases = Vec::new();
    let vs = [
        v(2.0, 3.0).z(0.1).color([0.6, 0.3, 0.1]),
        v(62.0, 10.0).z(0.5).color([0.1, 0.6, 0.3]),
        v(14.0, 61.0).z(0.9).color([0.3, 0.1, 0.6]),
    ];
    let targets = [("color", "rgba8unorm"), ("depth", "depth32float")];
    let with = |pass_extra: &str| {
        let mut s = mesh("m", &vs, None);
        let _ = writeln!(
            s,
            "[[pass]]\ncolor = [{{ target = \"color\", clear = [0, 0, 0, 0] }}]\n\
             depth = {{ target = \"depth\", clear = 1.0 }}\n{pass_extra}\n\
             [[pass.draw]]\nshader = \"basic.wgsl\"\nmesh = \"m\"\ndepth-compare = \"always\"\n"
        );
        scene("viewport", &targets, &s)
    };
    for (name, extra, tol) in [
        ("full", String::new(), SHADING),
        (
            "offset",
            "viewport = { x = 8, y = 4, width = 48, height = 40 }".to_string(),
            SHADING,
        ),
        (
            "sub-rect-non-square",
            "viewport = { x = 20, y = 30, width = 30, height = 12 }".to_string(),
            SHADING,
        ),
        (
            "fractional",
            "viewport = { x = 3.5, y = 2.25, width = 50.75, height = 41.5 }".to_string(),
            SHADING,
        ),
        (
            "larger-than-target",
            "viewport = { x = -16, y = -8, width = 96, height = 80 }".to_string(),
            SHADING,
        ),
        (
            "depth-range",
            "viewport = { x = 0, y = 0, width = 64, height = 64, min-depth = 0.25, max-depth = 0.75 }"
                .to_string(),
            SHADING,
        ),
        // (min-depth > max-depth is a WebGPU validation error; wgsim
        // rejects it too.)
        ("scissor", "scissor = [5, 9, 40, 30]".to_string(), SHADING),
        (
            "scissor-and-viewport",
            "scissor = [10, 0, 20, 64]\nviewport = { x = 8, y = 4, width = 48, height = 40 }"
                .to_string(),
            SHADING,
        ),
    ] {
        cases.push(case(format!("viewport-{name}"), with(&extra), tol));
    }
    RenderFamily {
        name: "viewport-scissor",
        covers: "viewport offset, sub-rectangle, fractional, larger than the target, depth range, scissor, scissor with viewport",
        tolerance: "coverage exact; colour 1 LSB (interpolated)",
        cases,
    }
}

/// 4x MSAA coverage, resolved.
fn msaa() -> RenderFamily {
    let mut cases = Vec::new();
    let ms = |meshes: String, draws: &[String]| {
        let mut s = meshes;
        s.push_str(
            "[[pass]]\ncolor = [{ target = \"ms\", clear = [0, 0, 0, 0], resolve = \"color\" }]\n\n",
        );
        for d in draws {
            let _ = writeln!(s, "[[pass.draw]]\n{d}");
        }
        scene(
            "msaa",
            &[
                ("ms", "format = \"rgba8unorm\"\nsamples = 4"),
                ("color", "rgba8unorm"),
            ],
            &s,
        )
    };
    let (vs, ix) = fan(32.3, 31.7, 28.0, 12);
    cases.push(case(
        "fan-12",
        ms(mesh("m", &vs, Some(&ix)), &[additive("m", "")]),
        EXACT,
    ));
    let (vs, ix) = split_squares(4.5, 4.5, 7.0, 8);
    cases.push(case(
        "squares-on-pixel-centres",
        ms(mesh("m", &vs, Some(&ix)), &[additive("m", "")]),
        EXACT,
    ));
    let (vs, ix) = split_squares(4.375, 4.125, 7.0, 8);
    cases.push(case(
        "squares-on-sample-positions",
        ms(mesh("m", &vs, Some(&ix)), &[additive("m", "")]),
        EXACT,
    ));
    let mut rng = Lcg(3);
    let mut vs = Vec::new();
    for _ in 0..200 {
        let (x, y) = (rng.next() * 62.0 + 1.0, rng.next() * 62.0 + 1.0);
        vs.extend([
            v(x, y),
            v(x + 0.7, y + rng.next()),
            v(x + rng.next(), y + 0.8),
        ]);
    }
    cases.push(case(
        "tiny",
        ms(mesh("m", &vs, None), &[additive("m", "")]),
        EXACT,
    ));
    let vs = [
        v(-640.0, 40.0),
        v(6400.0, -4480.0),
        v(31.3, 6400.0),
        v(3.0, 3.0),
        v(61.0, 17.0),
        v(9.0, 59.0),
    ];
    cases.push(case(
        "huge-and-slanted",
        ms(mesh("m", &vs, None), &[additive("m", "")]),
        EXACT,
    ));
    RenderFamily {
        name: "msaa",
        covers: "4 samples: shared edges, edges through pixel centres and through sample positions, tiny and huge triangles, resolved",
        tolerance: "exact",
        cases,
    }
}

const COMPARES: [&str; 8] = [
    "never",
    "less",
    "equal",
    "less-equal",
    "greater",
    "not-equal",
    "greater-equal",
    "always",
];

/// Every depth compare function, with and without depth writes.
fn depth() -> RenderFamily {
    let mut cases = Vec::new();
    // A flat triangle at 0.5 first, then a sloped one (0.1 to 0.9, so it
    // cuts through) and a flat one exactly at 0.5 (equal depths).
    let first = [
        v(2.0, 2.0).z(0.5).color([0.5, 0.0, 0.0]),
        v(62.0, 2.0).z(0.5).color([0.5, 0.0, 0.0]),
        v(2.0, 62.0).z(0.5).color([0.5, 0.0, 0.0]),
    ];
    let second = [
        v(6.0, 10.0).z(0.1).color([0.0, 0.5, 0.0]),
        v(60.0, 30.0).z(0.9).color([0.0, 0.5, 0.0]),
        v(16.0, 60.0).z(0.6).color([0.0, 0.5, 0.0]),
        v(30.0, 4.0).z(0.5).color([0.0, 0.0, 0.5]),
        v(60.0, 4.0).z(0.5).color([0.0, 0.0, 0.5]),
        v(45.0, 40.0).z(0.5).color([0.0, 0.0, 0.5]),
    ];
    let targets = [("color", "rgba8unorm"), ("depth", "depth32float")];
    for compare in COMPARES {
        for write in [true, false] {
            let mut s = mesh("a", &first, None) + &mesh("b", &second, None);
            let _ = writeln!(
                s,
                "[[pass]]\ncolor = [{{ target = \"color\", clear = [0, 0, 0, 0] }}]\n\
                 depth = {{ target = \"depth\", clear = 0.7 }}\n\n\
                 [[pass.draw]]\nshader = \"basic.wgsl\"\nmesh = \"a\"\ndepth-compare = \"always\"\n\n\
                 [[pass.draw]]\nshader = \"basic.wgsl\"\nmesh = \"b\"\nblend = \"additive\"\n\
                 depth-compare = \"{compare}\"\ndepth-write = {write}\n"
            );
            let name = format!("{compare}{}", if write { "" } else { "-no-write" });
            cases.push(case(name, scene("depth", &targets, &s), EXACT));
        }
    }
    // Depth bias: a constant and a slope-scaled bias on a sloped
    // triangle, tested against an equal-depth one.
    for (label, bias) in [
        ("constant", "{ constant = 1000 }"),
        ("slope", "{ slope-scale = 2.0 }"),
        (
            "clamped",
            "{ constant = 100000, slope-scale = 1.0, clamp = 0.01 }",
        ),
    ] {
        let mut s = mesh("a", &second[..3], None);
        let _ = writeln!(
            s,
            "[[pass]]\ncolor = [{{ target = \"color\", clear = [0, 0, 0, 0] }}]\n\
             depth = {{ target = \"depth\", clear = 1.0 }}\n\n\
             [[pass.draw]]\nshader = \"basic.wgsl\"\nmesh = \"a\"\ndepth-compare = \"always\"\n\
             depth-bias = {bias}\n"
        );
        cases.push(case(
            format!("bias-{label}"),
            scene("depth bias", &targets, &s),
            Tolerance {
                max_channel: 1e-6,
                max_fraction_over: 0.0,
                why: "depth bias: Vulkan's r (minimum resolvable difference) for a float depth buffer is 2^(e-23) of the primitive's largest exponent; the slope is measured from the snapped vertices; a few ULP of depth",
            },
        ));
    }
    RenderFamily {
        name: "depth",
        covers: "all 8 compare functions (with and without depth writes, equal depths), depth bias (constant, slope, clamp); depth32float compared",
        tolerance: "exact (bias: 1e-6)",
        cases,
    }
}

const STENCIL_OPS: [&str; 8] = [
    "keep",
    "zero",
    "replace",
    "invert",
    "increment-clamp",
    "decrement-clamp",
    "increment-wrap",
    "decrement-wrap",
];

/// Values the stencil visualisation distinguishes: `(value, colour)`.
const STENCIL_VALUES: [u32; 14] = [0, 1, 2, 3, 4, 5, 6, 7, 0x0c, 0x13, 0xf3, 0xfc, 0xfe, 0xff];

/// Stencil: every operation on pass, fail and depth-fail, front and back
/// faces, read and write masks, reference values.
fn stencil() -> RenderFamily {
    let mut cases = Vec::new();
    let tri_ccw = [v(4.0, 4.0), v(4.0, 50.0), v(44.0, 20.0)];
    let tri_cw = [v(20.0, 30.0), v(60.0, 60.0), v(60.0, 14.0)];
    let mut shapes = mesh("ccw", &tri_ccw, None);
    shapes += &mesh("cw", &tri_cw, None);
    shapes += &fullscreen("full", 0.5, [1.0, 1.0, 1.0]);
    // A stencil scene: clear stencil to `clear`, run `draws` (colour
    // writes off), then one full-screen draw per value in
    // STENCIL_VALUES with `equal` and that reference, writing a colour
    // that encodes the value.
    let stencil_scene = |clear: u32, depth_clear: f32, draws: &[String]| {
        let mut s = shapes.clone();
        let _ = writeln!(
            s,
            "[[pass]]\ncolor = [{{ target = \"color\", clear = [0, 0, 0, 0] }}]\n\
             depth = {{ target = \"ds\", clear = {}, stencil-clear = {clear} }}\n",
            num(depth_clear)
        );
        for d in draws {
            let _ = writeln!(
                s,
                "[[pass.draw]]\nshader = \"basic.wgsl\"\nwrite-mask = \"\"\n{d}"
            );
        }
        for (i, value) in STENCIL_VALUES.iter().enumerate() {
            let k = (i + 1) as f64 / 16.0;
            let _ = writeln!(
                s,
                "[[pass.draw]]\nshader = \"basic.wgsl\"\nmesh = \"full\"\n\
                 overrides = {{ red = {k}, green = {}, blue = 0.5 }}\n\
                 stencil = {{ front = {{ compare = \"equal\" }}, reference = {value} }}\n",
                1.0 - k
            );
        }
        scene(
            "stencil",
            &[("color", "rgba8unorm"), ("ds", "depth24plus-stencil8")],
            &s,
        )
    };
    let both = "mesh = \"ccw\"\n";
    for op in STENCIL_OPS {
        for clear in [3u32, 0, 255] {
            if clear != 3 && !op.contains("crement") {
                continue;
            }
            // Each op applied by two overlapping draws (so increments
            // accumulate where they overlap).
            let d = format!(
                "{both}stencil = {{ front = {{ compare = \"always\", pass = \"{op}\" }}, reference = 5 }}\n"
            );
            let d2 = format!(
                "mesh = \"cw\"\nstencil = {{ front = {{ compare = \"always\", pass = \"{op}\" }}, back = {{ compare = \"always\", pass = \"{op}\" }}, reference = 5 }}\n"
            );
            cases.push(case(
                format!("pass-{op}-from-{clear}"),
                stencil_scene(clear, 1.0, &[d, d2]),
                EXACT,
            ));
        }
        let d = format!(
            "{both}stencil = {{ front = {{ compare = \"never\", fail = \"{op}\", pass = \"zero\" }}, reference = 5 }}\n"
        );
        cases.push(case(
            format!("fail-{op}"),
            stencil_scene(3, 1.0, &[d]),
            EXACT,
        ));
        // The depth test fails (depth cleared to 0, `less`).
        let d = format!(
            "{both}depth-compare = \"less\"\nstencil = {{ front = {{ compare = \"always\", depth-fail = \"{op}\", pass = \"zero\" }}, reference = 5 }}\n"
        );
        cases.push(case(
            format!("depth-fail-{op}"),
            stencil_scene(3, 0.0, &[d]),
            EXACT,
        ));
    }
    // Front and back faces with different operations.
    for (front_face, label) in [("ccw", "front-ccw"), ("cw", "front-cw")] {
        let st = "stencil = { front = { compare = \"always\", pass = \"increment-clamp\" }, back = { compare = \"always\", pass = \"invert\" }, reference = 5 }";
        let d1 = format!("mesh = \"ccw\"\nfront-face = \"{front_face}\"\n{st}\n");
        let d2 = format!("mesh = \"cw\"\nfront-face = \"{front_face}\"\n{st}\n");
        cases.push(case(
            format!("faces-{label}"),
            stencil_scene(3, 1.0, &[d1, d2]),
            EXACT,
        ));
    }
    // Masks and references.
    for (label, st) in [
        (
            "write-mask-0f-invert",
            "{ front = { compare = \"always\", pass = \"invert\" }, write-mask = 15 }",
        ),
        (
            "write-mask-f0-replace",
            "{ front = { compare = \"always\", pass = \"replace\" }, reference = 255, write-mask = 240 }",
        ),
        (
            "read-mask-equal",
            "{ front = { compare = \"equal\", pass = \"increment-clamp\" }, reference = 19, read-mask = 15 }",
        ),
        (
            "read-mask-not-equal",
            "{ front = { compare = \"equal\", pass = \"increment-clamp\" }, reference = 19, read-mask = 31 }",
        ),
        (
            "reference-less",
            "{ front = { compare = \"less\", pass = \"replace\" }, reference = 2 }",
        ),
        (
            "reference-greater",
            "{ front = { compare = \"greater\", pass = \"replace\", fail = \"zero\" }, reference = 2 }",
        ),
        (
            "reference-greater-equal",
            "{ front = { compare = \"greater-equal\", pass = \"decrement-clamp\" }, reference = 3 }",
        ),
        (
            "reference-not-equal",
            "{ front = { compare = \"not-equal\", pass = \"replace\", fail = \"increment-wrap\" }, reference = 6 }",
        ),
    ] {
        let d = format!("{both}stencil = {st}\n");
        cases.push(case(label, stencil_scene(3, 1.0, &[d]), EXACT));
    }
    RenderFamily {
        name: "stencil",
        covers: "all 8 operations on pass (from 3, 0, 255), fail and depth-fail; front/back faces; read and write masks; reference with each kind of compare",
        tolerance: "exact (colour targets; the stencil aspect through its effect)",
        cases,
    }
}

const FACTORS: [&str; 13] = [
    "zero",
    "one",
    "src",
    "one-minus-src",
    "src-alpha",
    "one-minus-src-alpha",
    "dst",
    "one-minus-dst",
    "dst-alpha",
    "one-minus-dst-alpha",
    "src-alpha-saturated",
    "constant",
    "one-minus-constant",
];

/// Every blend factor (as source and as destination) and operation,
/// into rgba8unorm and rgba16float.
fn blending() -> RenderFamily {
    let mut cases = Vec::new();
    let background = [
        v(0.0, 0.0).color([0.9, 0.1, 0.2]).alpha(0.2),
        v(64.0, 0.0).color([0.1, 0.8, 0.3]).alpha(0.9),
        v(0.0, 64.0).color([0.2, 0.3, 0.7]).alpha(0.5),
        v(64.0, 0.0).color([0.1, 0.8, 0.3]).alpha(0.9),
        v(64.0, 64.0).color([0.6, 0.6, 0.1]).alpha(0.0),
        v(0.0, 64.0).color([0.2, 0.3, 0.7]).alpha(0.5),
    ];
    let top = [
        v(4.0, 6.0).color([1.0, 0.5, 0.0]).alpha(0.8),
        v(60.0, 12.0).color([0.0, 0.7, 0.9]).alpha(0.3),
        v(20.0, 60.0).color([0.6, 0.2, 1.0]).alpha(0.55),
    ];
    let meshes = mesh("bg", &background, None) + &mesh("top", &top, None);
    let blended = |format: &str, blend: String| {
        let mut s = meshes.clone();
        let _ = writeln!(
            s,
            "[[pass]]\ncolor = [{{ target = \"color\", clear = [0, 0, 0, 0] }}]\n\n\
             [[pass.draw]]\nshader = \"basic.wgsl\"\nmesh = \"bg\"\n\n\
             [[pass.draw]]\nshader = \"basic.wgsl\"\nmesh = \"top\"\nblend = {blend}\n\
             blend-constant = [0.3, 0.55, 0.7, 0.4]\n"
        );
        scene("blend", &[("color", format)], &s)
    };
    for (format, tol) in [("rgba8unorm", BLEND), ("rgba16float", BLEND_F16)] {
        let short = if format == "rgba8unorm" {
            "unorm8"
        } else {
            "f16"
        };
        for f in FACTORS {
            for (role, b) in [
                (
                    "src",
                    format!("{{ color = {{ src = \"{f}\", dst = \"one-minus-src-alpha\" }}, alpha = {{ src = \"{f}\", dst = \"one-minus-src-alpha\" }} }}"),
                ),
                (
                    "dst",
                    format!("{{ color = {{ src = \"src-alpha\", dst = \"{f}\" }}, alpha = {{ src = \"one\", dst = \"{f}\" }} }}"),
                ),
            ] {
                cases.push(case(
                    format!("{short}-{role}-{f}"),
                    blended(format, b),
                    tol,
                ));
            }
        }
        for op in ["add", "subtract", "reverse-subtract", "min", "max"] {
            let (src, dst) = if op == "min" || op == "max" {
                ("one", "one")
            } else {
                ("src-alpha", "one-minus-dst-alpha")
            };
            let b = format!(
                "{{ color = {{ src = \"{src}\", dst = \"{dst}\", operation = \"{op}\" }}, alpha = {{ src = \"{src}\", dst = \"{dst}\", operation = \"{op}\" }} }}"
            );
            cases.push(case(format!("{short}-op-{op}"), blended(format, b), tol));
        }
    }
    // Narrowing the rgba16float differences: constant colours (no
    // interpolation differences), dyadic (every product exact in f16) and
    // decimal (products rounded).
    for (label, bg, bg_alpha, top, top_alpha) in [
        (
            "dyadic",
            [0.5, 0.25, 0.75],
            0.625,
            [0.875, 0.375, 0.125],
            0.3125,
        ),
        ("decimal", [0.7, 0.3, 0.9], 0.45, [0.35, 0.85, 0.6], 0.65),
    ] {
        let flat_bg = mesh(
            "bg",
            &[
                v(0.0, 0.0).color(bg).alpha(bg_alpha),
                v(64.0, 0.0).color(bg).alpha(bg_alpha),
                v(0.0, 64.0).color(bg).alpha(bg_alpha),
                v(64.0, 0.0).color(bg).alpha(bg_alpha),
                v(64.0, 64.0).color(bg).alpha(bg_alpha),
                v(0.0, 64.0).color(bg).alpha(bg_alpha),
            ],
            None,
        );
        let flat_top = mesh(
            "top",
            &[
                v(4.0, 6.0).color(top).alpha(top_alpha),
                v(60.0, 12.0).color(top).alpha(top_alpha),
                v(20.0, 60.0).color(top).alpha(top_alpha),
            ],
            None,
        );
        for f in ["dst", "dst-alpha", "src", "constant"] {
            let mut sc = flat_bg.clone() + &flat_top;
            let _ = writeln!(
                sc,
                "[[pass]]\ncolor = [{{ target = \"color\", clear = [0, 0, 0, 0] }}]\n\n\
                 [[pass.draw]]\nshader = \"basic.wgsl\"\nmesh = \"bg\"\n\n\
                 [[pass.draw]]\nshader = \"basic.wgsl\"\nmesh = \"top\"\n\
                 blend = {{ color = {{ src = \"src-alpha\", dst = \"{f}\" }}, alpha = {{ src = \"one\", dst = \"{f}\" }} }}\n\
                 blend-constant = [0.3, 0.55, 0.7, 0.4]\n"
            );
            cases.push(case(
                format!("f16-constant-{label}-dst-{f}"),
                scene("blend", &[("color", "rgba16float")], &sc),
                BLEND_F16,
            ));
        }
    }
    // sRGB targets: blending happens on linear values.
    for preset in ["alpha", "premultiplied", "additive"] {
        cases.push(case(
            format!("srgb-{preset}"),
            blended("rgba8unorm-srgb", format!("\"{preset}\"")),
            BLEND,
        ));
    }
    RenderFamily {
        name: "blending",
        covers: "all 13 factors as source and destination, all 5 operations, into rgba8unorm and rgba16float; presets into rgba8unorm-srgb",
        tolerance: "unorm8: 2 LSB (llvmpipe blends in 8-bit fixed point); rgba16float: 2^-9",
        cases,
    }
}

/// Colour write masks.
fn write_masks() -> RenderFamily {
    let mut cases = Vec::new();
    let bg = fullscreen("bg", 0.0, [0.2, 0.4, 0.6]);
    // Channels on whole multiples of 1/255 (see CODED).
    let c = [200.0 / 255.0, 150.0 / 255.0, 100.0 / 255.0];
    let a = 50.0 / 255.0;
    let top = mesh(
        "top",
        &[
            v(4.0, 4.0).color(c).alpha(a),
            v(60.0, 10.0).color(c).alpha(a),
            v(10.0, 60.0).color(c).alpha(a),
        ],
        None,
    );
    for mask in ["", "r", "g", "b", "a", "rg", "ba", "rgb", "rgba"] {
        let s = one_pass(
            "write mask",
            &(bg.clone() + &top),
            "",
            &[
                "shader = \"basic.wgsl\"\nmesh = \"bg\"\noverrides = { alpha = 0.8 }\n".into(),
                format!("shader = \"basic.wgsl\"\nmesh = \"top\"\nwrite-mask = \"{mask}\"\n"),
            ],
        );
        let label = if mask.is_empty() { "none" } else { mask };
        cases.push(case(format!("mask-{label}"), s, EXACT));
    }
    RenderFamily {
        name: "write-masks",
        covers: "colour write masks: none, each channel, pairs, rgb, all",
        tolerance: "exact",
        cases,
    }
}

/// Every colour format the scene format supports.
fn formats() -> RenderFamily {
    let mut cases = Vec::new();
    let tri = mesh(
        "m",
        &[
            v(2.0, 2.0).color([1.0, 0.0, 0.25]).alpha(1.0),
            v(62.0, 8.0).color([0.0, 1.0, 0.5]).alpha(0.0),
            v(8.0, 62.0).color([0.5, 0.25, 1.0]).alpha(0.5),
        ],
        None,
    );
    let float_formats: [(&str, Tolerance); 10] = [
        ("rgba8unorm", SHADING),
        ("rgba8unorm-srgb", SHADING),
        ("bgra8unorm", SHADING),
        ("bgra8unorm-srgb", SHADING),
        ("r8unorm", SHADING),
        ("rg8unorm", SHADING),
        ("rgba16float", SHADING_F16),
        ("rgba32float", SHADING_F32),
        ("r32float", SHADING_F32),
        ("rg32float", SHADING_F32),
    ];
    let draw = |shader: &str, entry: &str| {
        format!("shader = \"{shader}\"\nmesh = \"m\"\nfragment-entry = \"{entry}\"\n")
    };
    for (format, tol) in float_formats {
        let mut s = tri.clone();
        let _ = writeln!(
            s,
            "[[pass]]\ncolor = [{{ target = \"color\", clear = [0.1, 0.2, 0.3, 0.4] }}]\n\n[[pass.draw]]\n{}",
            draw("basic.wgsl", "fs")
        );
        cases.push(case(format, scene("format", &[("color", format)], &s), tol));
    }
    for (format, entry) in [
        ("rgba8uint", "fs_uint"),
        ("rgba16uint", "fs_uint"),
        ("r32uint", "fs_uint"),
        ("rgba8sint", "fs_sint"),
        ("r32sint", "fs_sint"),
    ] {
        let mut s = tri.clone();
        let _ = writeln!(
            s,
            "[[pass]]\ncolor = [{{ target = \"color\", clear = [1, 2, 3, 4] }}]\n\n[[pass.draw]]\n{}",
            draw("basic_int.wgsl", entry)
        );
        cases.push(case(
            format,
            scene("format", &[("color", format)], &s),
            EXACT,
        ));
    }
    RenderFamily {
        name: "formats",
        covers: "every colour target format of the scene format: unorm8 (rgba, bgra, r, rg), sRGB (rgba, bgra), f16, f32 (rgba, r, rg), uint and sint",
        tolerance: "integers exact; unorm 1 LSB, f16 1 ULP, f32 2^-20 (interpolated colour)",
        cases,
    }
}

/// Interpolation: perspective, linear and flat; centre, centroid, sample.
fn interpolation() -> RenderFamily {
    let mut cases = Vec::new();
    let vs = [
        v(3.0, 5.0).color([0.9, 0.1, 0.3]).alpha(0.2).w(0.6),
        v(61.0, 20.0).color([0.1, 0.8, 0.6]).alpha(0.9).w(2.5),
        v(15.0, 60.0).color([0.4, 0.3, 0.95]).alpha(0.5).w(1.0),
        v(61.0, 20.0).color([0.3, 0.5, 0.1]).alpha(0.7).w(1.5),
        v(62.0, 62.0).color([0.7, 0.2, 0.8]).alpha(0.1).w(0.8),
        v(15.0, 60.0).color([0.2, 0.9, 0.4]).alpha(0.4).w(1.2),
    ];
    let m = mesh("m", &vs, None);
    for mode in [
        "perspective",
        "linear",
        "flat",
        "perspective_centroid",
        "perspective_sample",
        "linear_centroid",
        "linear_sample",
    ] {
        let draw = format!("[[pass.draw]]\nshader = \"interp.wgsl\"\nmesh = \"m\"\nfragment-entry = \"fs_{mode}\"\n");
        let single = format!(
            "{m}[[pass]]\ncolor = [{{ target = \"color\", clear = [0, 0, 0, 0] }}]\n\n{draw}"
        );
        let label = mode.replace('_', "-");
        cases.push(case(
            format!("{label}-1x"),
            scene("interpolation", &[("color", "rgba32float")], &single),
            SHADING_F32,
        ));
        let multi = format!(
            "{m}[[pass]]\ncolor = [{{ target = \"ms\", clear = [0, 0, 0, 0], resolve = \"color\" }}]\n\n{draw}"
        );
        cases.push(case(
            format!("{label}-4x"),
            scene(
                "interpolation",
                &[
                    ("ms", "format = \"rgba16float\"\nsamples = 4"),
                    ("color", "rgba16float"),
                ],
                &multi,
            ),
            SHADING_F16,
        ));
    }
    // The same triangles with one w for every vertex: perspective and
    // linear interpolation then agree, so where 1/w is evaluated cannot
    // matter (narrows the perspective centroid/sample difference).
    let flat_w: Vec<V> = vs.iter().map(|v| v.w(1.7)).collect();
    let m = mesh("m", &flat_w, None);
    for mode in ["perspective_centroid", "perspective_sample"] {
        let draw = format!("[[pass.draw]]\nshader = \"interp.wgsl\"\nmesh = \"m\"\nfragment-entry = \"fs_{mode}\"\n");
        let multi = format!(
            "{m}[[pass]]\ncolor = [{{ target = \"ms\", clear = [0, 0, 0, 0], resolve = \"color\" }}]\n\n{draw}"
        );
        cases.push(case(
            format!("{}-4x-constant-w", mode.replace('_', "-")),
            scene(
                "interpolation",
                &[
                    ("ms", "format = \"rgba16float\"\nsamples = 4"),
                    ("color", "rgba16float"),
                ],
                &multi,
            ),
            SHADING_F16,
        ));
    }
    RenderFamily {
        name: "interpolation",
        covers: "perspective, linear, flat x centre, centroid, sample; 1 sample (rgba32float) and 4 samples resolved (rgba16float); perspective w from 0.6 to 2.5",
        tolerance: "f32 2^-20; resolved f16 1 ULP",
        cases,
    }
}

/// Derivatives: fine, coarse and default, of an exactly computed field
/// (bit-exact) and of a varying.
fn derivatives() -> RenderFamily {
    let mut cases = Vec::new();
    let vs = [
        v(1.0, 1.0).color([0.9, 0.1, 0.3]).w(0.6),
        v(63.0, 3.0).color([0.1, 0.8, 0.6]).w(2.5),
        v(2.0, 63.0).color([0.4, 0.3, 0.95]).w(1.0),
        v(63.0, 3.0).color([0.3, 0.5, 0.1]).w(2.5),
        v(62.0, 62.0).color([0.7, 0.2, 0.8]).w(0.8),
        v(2.0, 63.0).color([0.4, 0.3, 0.95]).w(1.0),
    ];
    // A triangle whose edges cut through quads (partially covered quads
    // run helper lanes), and the full square.
    let partial = [
        v(5.3, 3.7).w(1.0),
        v(58.1, 20.2).w(1.0),
        v(21.6, 59.9).w(1.0),
    ];
    for (shape, m) in [
        ("square", mesh("m", &vs, None)),
        ("partial-quads", mesh("m", &partial, None)),
    ] {
        for (entry, tol) in [
            ("fs_deriv_fine", EXACT),
            ("fs_deriv_coarse", EXACT),
            ("fs_deriv_default", EXACT),
            ("fs_deriv_varying", DERIVATIVE),
        ] {
            let s = format!(
                "{m}[[pass]]\ncolor = [{{ target = \"color\", clear = [0, 0, 0, 0] }}]\n\n\
                 [[pass.draw]]\nshader = \"interp.wgsl\"\nmesh = \"m\"\nfragment-entry = \"{entry}\"\n"
            );
            let label = entry.trim_start_matches("fs_deriv_");
            cases.push(case(
                format!("{label}-{shape}"),
                scene("derivatives", &[("color", "rgba32float")], &s),
                tol,
            ));
        }
    }
    RenderFamily {
        name: "derivatives",
        covers: "dpdx, dpdy, fwidth: fine, coarse, default, of an exact function of position and (fine) of a perspective varying; full and partially covered quads",
        tolerance: "exact for the exact field; 2^-12 for varyings (WGSL: no bound)",
        cases,
    }
}

/// Texture sampling: filters, address modes, mip selection, comparison,
/// cube maps.
fn sampling() -> RenderFamily {
    let mut cases = Vec::new();
    // A quad whose uv (from the normal) runs 0..1 across the target; w
    // from the uv.y so a perspective variant minifies unevenly.
    let quad = |w: [f32; 4]| {
        let c = |x: f32, y: f32, w: f32| v(x, y).color([x / 64.0, y / 64.0, 0.0]).w(w);
        mesh(
            "quad",
            &[
                c(0.0, 0.0, w[0]),
                c(64.0, 0.0, w[1]),
                c(0.0, 64.0, w[2]),
                c(64.0, 0.0, w[1]),
                c(64.0, 64.0, w[3]),
                c(0.0, 64.0, w[2]),
            ],
            None,
        )
    };
    let textures = "[textures.checker]\nkind = \"checker\"\nsize = [16, 16]\ncells = 4\n\
                    colors = [[0.9, 0.7, 0.2, 1.0], [0.1, 0.2, 0.5, 0.6]]\nmips = true\n\n\
                    [textures.noise]\nkind = \"noise\"\nsize = [64, 64]\nseed = 5\nmips = true\n\n";
    let sampled = |texture: &str, sampler: &str, entry: &str, overrides: &str, w: [f32; 4]| {
        let s = format!(
            "{textures}[samplers.s]\n{sampler}\n\n{}[[pass]]\ncolor = [{{ target = \"color\", clear = [0, 0, 0, 0] }}]\n\n\
             [[pass.draw]]\nshader = \"sample.wgsl\"\nmesh = \"quad\"\nfragment-entry = \"{entry}\"\n\
             overrides = {{ {overrides} }}\nbind = {{ \"0:0\" = \"{texture}\", \"0:1\" = \"s\" }}\n",
            quad(w)
        );
        scene("sampling", &[("color", "rgba8unorm")], &s)
    };
    let flat = [1.0; 4];
    let persp = [1.0, 1.0, 4.0, 4.0];
    // Filters at magnification (the 16x16 checker over 64 pixels) and
    // minification (the 64x64 noise repeated 4 times: LOD 2).
    for (label, filter) in [
        ("nearest", "filter = \"nearest\""),
        ("linear", "filter = \"linear\""),
        (
            "linear-mip-nearest",
            "filter = \"linear\"\nmipmap-filter = \"nearest\"",
        ),
        (
            "linear-mip-linear",
            "filter = \"linear\"\nmipmap-filter = \"linear\"",
        ),
        (
            "nearest-mip-linear",
            "filter = \"nearest\"\nmipmap-filter = \"linear\"",
        ),
    ] {
        let sampler = format!("{filter}\naddress = \"repeat\"");
        cases.push(case(
            format!("magnify-{label}"),
            sampled("checker", &sampler, "fs_sample", "uv_scale = 1.0", flat),
            FILTER,
        ));
        cases.push(case(
            format!("minify-{label}"),
            // Offset so that sample points do not land on texel centres
            // (where every filter weight is 0 or 1).
            sampled(
                "noise",
                &sampler,
                "fs_sample",
                "uv_scale = 4.0, uv_offset = 0.0137",
                flat,
            ),
            FILTER,
        ));
        cases.push(case(
            format!("minify-perspective-{label}"),
            sampled("noise", &sampler, "fs_sample", "uv_scale = 2.0", persp),
            FILTER,
        ));
    }
    // Address modes: uv from -1.5 to 2.5.
    for address in ["repeat", "mirror-repeat", "clamp-to-edge"] {
        for filter in ["nearest", "linear"] {
            let sampler = format!("filter = \"{filter}\"\naddress = \"{address}\"");
            cases.push(case(
                format!("address-{address}-{filter}"),
                sampled(
                    "checker",
                    &sampler,
                    "fs_level",
                    "uv_scale = 4.0, uv_offset = -1.4873",
                    flat,
                ),
                FILTER,
            ));
        }
    }
    // wgpu-types spells border colours in Rust case (`TransparentBlack`).
    for border in ["TransparentBlack", "OpaqueBlack", "OpaqueWhite"] {
        let sampler =
            format!("filter = \"linear\"\naddress = \"clamp-to-border\"\nborder = \"{border}\"");
        cases.push(case(
            format!("address-clamp-to-border-{border}"),
            sampled(
                "checker",
                &sampler,
                "fs_level",
                "uv_scale = 2.0, uv_offset = -0.5",
                flat,
            ),
            FILTER,
        ));
    }
    // Mip selection: explicit levels, bias, gradients, LOD clamps.
    let trilinear = "filter = \"linear\"\nmipmap-filter = \"linear\"\naddress = \"repeat\"";
    for level in ["0.0", "0.5", "1.0", "1.25", "2.75", "9.0"] {
        cases.push(case(
            format!("level-{level}"),
            sampled(
                "noise",
                trilinear,
                "fs_level",
                &format!("uv_scale = 1.0, level = {level}"),
                flat,
            ),
            FILTER,
        ));
    }
    for bias in ["-1.0", "0.5", "1.5", "3.0"] {
        cases.push(case(
            format!("bias-{bias}"),
            sampled(
                "noise",
                trilinear,
                "fs_bias",
                &format!("uv_scale = 2.0, bias = {bias}"),
                flat,
            ),
            FILTER,
        ));
    }
    for (label, gx, gy) in [
        ("isotropic-lod-1", 2.0 / 64.0, 2.0 / 64.0),
        ("lod-2.5", 5.66 / 64.0, 1.0 / 64.0),
        ("magnify", 0.25 / 64.0, 0.25 / 64.0),
    ] {
        cases.push(case(
            format!("grad-{label}"),
            sampled(
                "noise",
                trilinear,
                "fs_grad",
                &format!("uv_scale = 1.0, grad_x = {gx}, grad_y = {gy}"),
                flat,
            ),
            FILTER,
        ));
    }
    cases.push(case(
        "lod-clamp-1-to-1.5",
        sampled(
            "noise",
            &format!("{trilinear}\nlod-min = 1.0\nlod-max = 1.5"),
            "fs_sample",
            "uv_scale = 8.0",
            persp,
        ),
        FILTER,
    ));
    // Anisotropy (the explanation of textured.toml): a footprint 8 times
    // longer in v than in u, with and without anisotropic filtering.
    let grazing = [1.0, 1.0, 8.0, 8.0];
    for aniso in [1, 16] {
        cases.push(case(
            format!("anisotropy-{aniso}-grazing"),
            sampled(
                "noise",
                &format!("{trilinear}\nanisotropy = {aniso}"),
                "fs_sample",
                "uv_scale = 3.0, uv_offset = 0.0137",
                grazing,
            ),
            FILTER,
        ));
    }
    // Comparison sampling of a depth map drawn by a first pass.
    for compare in COMPARES {
        for filter in ["nearest", "linear"] {
            let slope = [
                v(0.0, 0.0).z(0.2),
                v(64.0, 0.0).z(0.8),
                v(0.0, 64.0).z(0.5),
                v(64.0, 0.0).z(0.8),
                v(64.0, 64.0).z(0.3),
                v(0.0, 64.0).z(0.5),
            ];
            let mut s = mesh("slope", &slope, None) + &quad(flat);
            let _ = writeln!(
                s,
                "[samplers.cmp]\nfilter = \"{filter}\"\ncompare = \"{compare}\"\n\n\
                 [[pass]]\ndepth = {{ target = \"shadow\", clear = 1.0 }}\n\n\
                 [[pass.draw]]\nshader = \"basic.wgsl\"\nmesh = \"slope\"\ndepth-compare = \"less\"\n\n\
                 [[pass]]\ncolor = [{{ target = \"color\", clear = [0, 0, 0, 0] }}]\n\n\
                 [[pass.draw]]\nshader = \"compare.wgsl\"\nmesh = \"quad\"\n\
                 overrides = {{ ref_scale = 0.5, ref_offset = 0.3 }}\n\
                 bind = {{ \"0:0\" = \"shadow\", \"0:1\" = \"cmp\" }}\n"
            );
            cases.push(case(
                format!("compare-{compare}-{filter}"),
                scene(
                    "comparison sampling",
                    &[("color", "rgba8unorm"), ("shadow", "depth32float")],
                    &s,
                ),
                FILTER,
            ));
        }
    }
    // Cube maps: each face's neighbourhood, crossing edges and corners.
    for (face, tie) in (0..6u32).map(|f| (f, false)).chain([(4, true), (2, true)]) {
        for (label, sampler, lvl) in [
            ("nearest", "filter = \"nearest\"", "-1.0"),
            (
                "linear",
                "filter = \"linear\"\nmipmap-filter = \"linear\"",
                "-1.0",
            ),
            (
                "level-1.5",
                "filter = \"linear\"\nmipmap-filter = \"linear\"",
                "1.5",
            ),
            // Narrowing level-1.5: each of its two levels alone, bilinear.
            ("level-1", "filter = \"linear\"", "1.0"),
            ("level-2", "filter = \"linear\"", "2.0"),
        ] {
            let full = fullscreen("full", 0.0, [0.0; 3]);
            let s = format!(
                "[textures.sky]\nkind = \"sky\"\nsize = 16\nmips = true\n\n[samplers.s]\n{sampler}\n\n{full}\
                 [[pass]]\ncolor = [{{ target = \"color\", clear = [0, 0, 0, 0] }}]\n\n\
                 [[pass.draw]]\nshader = \"cube.wgsl\"\nmesh = \"full\"\n\
                 overrides = {{ face = {face}, level = {lvl}, tie_offset = {} }}\n\
                 bind = {{ \"0:0\" = \"sky\", \"0:1\" = \"s\" }}\n",
                if tie { 0.0 } else { 1.0 / 512.0 }
            );
            let kind = if tie { "corner-ties" } else { "face" };
            cases.push(case(
                format!("cube-{kind}-{face}-{label}"),
                scene("cube", &[("color", "rgba8unorm")], &s),
                FILTER,
            ));
        }
    }
    RenderFamily {
        name: "sampling",
        covers: "filters (nearest, linear, mip nearest/linear) at magnification and minification, perspective minification; address modes (repeat, mirror, clamp, border x3); explicit level, bias, grad, LOD clamps; anisotropy 1 and 16 at a grazing footprint; comparison samplers (8 compares x 2 filters); cube maps (6 faces, seams, levels)",
        tolerance: "2 LSB (8-bit filter weights in llvmpipe)",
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

    #[test]
    fn pixel_coordinates_become_ndc() {
        let m = mesh("m", &[v(0.0, 0.0), v(64.0, 64.0), v(32.0, 16.0)], None);
        assert!(
            m.contains("[-1.0, 1.0, 0.0], [1.0, -1.0, 0.0], [0.0, 0.5, 0.0]"),
            "{m}"
        );
        assert_eq!(num(2.0), "2.0");
        assert_eq!(num(1e-7), "1e-7");
    }

    #[test]
    fn fans_share_the_centre_and_close() {
        let (vs, ix) = fan(10.0, 10.0, 5.0, 4);
        assert_eq!(vs.len(), 5);
        assert_eq!(ix, vec![0, 1, 2, 0, 2, 3, 0, 3, 4, 0, 4, 1]);
        let (vs, ix) = split_squares(0.0, 0.0, 1.0, 2);
        assert_eq!(vs.len(), 9);
        assert_eq!(ix.len(), 24);
    }
}
