//! Hard cases of the render pipeline's fixed-function stages that must stay
//! stable: triangles crossing the near plane with `w` near 0 or negative,
//! degenerate and sliver triangles, huge and tiny coordinates, viewport
//! edges, the range of interpolated attributes and depth, and determinism
//! across warp widths and thread counts. (Watertightness of jittered grids
//! and fans, at 1 and 4 samples, is in `tests/pipeline.rs`; strips are
//! here.)
//!
//! Expected coverage comes from an independent model: a sample is covered
//! when the ray through it meets the triangle in front of the eye inside
//! the depth range, which is solved in `f64` from the clip-space positions
//! (clip-space barycentrics `b` with `b · (x - X w) = b · (y - Y w) = 0`,
//! `Σ b = 1`). Samples within 1/64 pixel of a boundary are not judged:
//! snapping positions to 1/256 pixel moves edges, as WebGPU allows.
//!
//! What WebGPU leaves to the implementation follows lavapipe (no guard
//! band: every triangle crossing a plane is clipped; top-left fill rule;
//! 8 sub-pixel bits). What wgsim guarantees beyond that, checked here:
//! finite inputs never produce NaN; interpolated attributes stay within
//! their vertices' range up to a few ULP; perspective barycentrics sum to 1
//! within 1024 ULP times how much `w` varies over the primitive
//! (`SUM_ULPS`); depth stays within the viewport's depth range and is
//! monotonic along rows within a triangle; power-of-two scalings of all
//! four clip coordinates change nothing; images are bit-identical for
//! every warp width and thread count.
//!
//! Property tests use proptest with a fixed seed, so CI runs the same cases
//! every time; `WGSIM_LONG_TESTS=1` multiplies the case counts by 50 and
//! draws a fresh seed (printed by proptest with any failure).

use proptest::prelude::*;
use proptest::test_runner::{Config, RngSeed};
use wgpu_types::{
    BlendComponent, BlendFactor, BlendOperation, BlendState, ColorTargetState, ColorWrites,
    MultisampleState, PrimitiveState, PrimitiveTopology, TextureFormat, VertexAttribute,
    VertexFormat, VertexStepMode,
};
use wgsim_compiler::{compile, CompileOptions, ShaderModule};
use wgsim_runtime::raster::multisample::standard_locations;
use wgsim_runtime::raster::viewport::Viewport;
use wgsim_runtime::render::attachment::ColorAttachment;
use wgsim_runtime::render::bind::BindGroups;
use wgsim_runtime::render::input_assembly::{VertexBufferBinding, VertexBufferLayout};
use wgsim_runtime::render::{
    draw, DrawCall, DrawReport, Framebuffer, IndexBuffer, PassState, RenderOptions, RenderPipeline,
};
use wgsim_vm::bytecode::Program;
use wgsim_vm::texture::NoTextures;

// ---------------------------------------------------------------------------
// Harness
// ---------------------------------------------------------------------------

/// Whether the long-running mode is on.
fn long() -> bool {
    std::env::var_os("WGSIM_LONG_TESTS").is_some_and(|v| v != "0")
}

/// Proptest settings: `cases` with a fixed seed, or 50 times as many with a
/// random seed in the long mode.
fn config(cases: u32) -> Config {
    Config {
        cases: if long() { cases * 50 } else { cases },
        rng_algorithm: proptest::test_runner::RngAlgorithm::ChaCha,
        rng_seed: if long() {
            RngSeed::Random
        } else {
            RngSeed::Fixed(0x5eed_0006)
        },
        failure_persistence: None,
        ..Config::default()
    }
}

/// The shaders of every draw here. The vertex shader passes clip position
/// `@location(0)` through and hands attribute `@location(1)` on twice,
/// perspective-correct and screen-linear. The fragment shader writes 1/255
/// to target 0 (blended additively: it counts hits) and, to target 1,
/// `(a.x + a.y + a.z, a.w, l.w, position.z)`.
const SHADER: &str = "
struct Out {
    @builtin(position) p: vec4<f32>,
    @location(0) a: vec4<f32>,
    @location(1) @interpolate(linear) l: vec4<f32>,
};
@vertex fn vs(@location(0) p: vec4<f32>, @location(1) a: vec4<f32>) -> Out {
    return Out(p, a, a);
}
struct Targets {
    @location(0) count: vec4<f32>,
    @location(1) value: vec4<f32>,
};
@fragment fn fs(in: Out) -> Targets {
    return Targets(vec4(1.0 / 255.0), vec4(in.a.x + in.a.y + in.a.z, in.a.w, in.l.w, in.p.z));
}
";

fn programs() -> (Program, Program) {
    let module = ShaderModule::parse("stability.wgsl", SHADER).unwrap_or_else(|d| panic!("{d}"));
    let o = CompileOptions::default();
    let vs = compile(&module, Some("vs"), &o).unwrap_or_else(|d| panic!("{d}"));
    let fs = compile(&module, Some("fs"), &o).unwrap_or_else(|d| panic!("{d}"));
    (vs, fs)
}

/// A vertex: clip position and attribute.
#[derive(Clone, Copy, Debug)]
struct Vertex {
    p: [f32; 4],
    a: [f32; 4],
}

/// The attachments after a draw: hit counts (target 0) and values
/// (target 1).
struct Image {
    counts: ColorAttachment,
    values: ColorAttachment,
    report: DrawReport,
}

impl Image {
    fn count(&self, x: u32, y: u32, s: u32) -> u8 {
        self.counts.texel(x, y, s).unwrap()[0]
    }

    fn value(&self, x: u32, y: u32, s: u32) -> [f32; 4] {
        self.values.decode_texel(x, y, s).unwrap()
    }
}

/// One draw of [`SHADER`].
struct Scene {
    vertices: Vec<Vertex>,
    indices: Option<Vec<u32>>,
    topology: PrimitiveTopology,
    width: u32,
    height: u32,
    samples: u32,
    viewport: Option<Viewport>,
}

impl Scene {
    fn triangles(vertices: Vec<Vertex>) -> Scene {
        Scene {
            vertices,
            indices: None,
            topology: PrimitiveTopology::TriangleList,
            width: 32,
            height: 24,
            samples: 1,
            viewport: None,
        }
    }

    fn draw(&self, options: &RenderOptions) -> Image {
        let (vs, fs) = programs();
        let bytes: Vec<u8> = self
            .vertices
            .iter()
            .flat_map(|v| v.p.into_iter().chain(v.a))
            .flat_map(f32::to_le_bytes)
            .collect();
        let layout = VertexBufferLayout {
            array_stride: 32,
            step_mode: VertexStepMode::Vertex,
            attributes: vec![
                VertexAttribute {
                    format: VertexFormat::Float32x4,
                    offset: 0,
                    shader_location: 0,
                },
                VertexAttribute {
                    format: VertexFormat::Float32x4,
                    offset: 16,
                    shader_location: 1,
                },
            ],
        };
        let add = BlendComponent {
            src_factor: BlendFactor::One,
            dst_factor: BlendFactor::One,
            operation: BlendOperation::Add,
        };
        let pipeline = RenderPipeline {
            vertex: &vs,
            fragment: Some(&fs),
            vertex_buffers: vec![layout],
            primitive: PrimitiveState {
                topology: self.topology,
                ..PrimitiveState::default()
            },
            depth_stencil: None,
            multisample: MultisampleState {
                count: self.samples,
                mask: !0,
                alpha_to_coverage_enabled: false,
            },
            targets: vec![
                Some(ColorTargetState {
                    format: TextureFormat::Rgba8Unorm,
                    blend: Some(BlendState {
                        color: add,
                        alpha: add,
                    }),
                    write_mask: ColorWrites::ALL,
                }),
                Some(ColorTargetState {
                    format: TextureFormat::Rgba32Float,
                    blend: None,
                    write_mask: ColorWrites::ALL,
                }),
            ],
        };
        let index_bytes: Option<Vec<u8>> = self
            .indices
            .as_ref()
            .map(|i| i.iter().flat_map(|i| i.to_le_bytes()).collect());
        let bindings = [VertexBufferBinding {
            data: &bytes,
            offset: 0,
        }];
        let groups = BindGroups::new();
        let count = self.indices.as_ref().map_or(self.vertices.len(), Vec::len) as u32;
        let call = DrawCall {
            vertices: 0..count,
            instances: 0..1,
            index_buffer: index_bytes.as_ref().map(|data| IndexBuffer {
                format: wgpu_types::IndexFormat::Uint32,
                data,
                offset: 0,
                base_vertex: 0,
            }),
            vertex_buffers: &bindings,
            bind_groups: &groups,
            vertex_textures: &NoTextures,
            fragment_textures: &NoTextures,
        };
        let (w, h, s) = (self.width, self.height, self.samples);
        let mut counts = ColorAttachment::new(TextureFormat::Rgba8Unorm, w, h, s).unwrap();
        let mut values = ColorAttachment::new(TextureFormat::Rgba32Float, w, h, s).unwrap();
        let pass = PassState {
            viewport: self.viewport,
            ..PassState::default()
        };
        let mut framebuffer = Framebuffer {
            colors: vec![Some(&mut counts), Some(&mut values)],
            depth_stencil: None,
        };
        let report = draw(&pipeline, &call, &pass, &mut framebuffer, options)
            .unwrap_or_else(|e| panic!("{e}"));
        Image {
            counts,
            values,
            report,
        }
    }

    /// Sample positions within a pixel.
    fn locations(&self) -> Vec<[f32; 2]> {
        if self.samples == 1 {
            vec![[0.5, 0.5]]
        } else {
            standard_locations(self.samples).unwrap().to_vec()
        }
    }

    /// The viewport in use.
    fn viewport(&self) -> Viewport {
        self.viewport
            .unwrap_or_else(|| Viewport::covering(self.width, self.height))
    }
}

fn serial() -> RenderOptions {
    RenderOptions {
        parallel: false,
        ..RenderOptions::default()
    }
}

/// What the independent model says about one sample and one triangle.
#[derive(Clone, Copy, Debug, PartialEq)]
enum Model {
    /// Covered, away from every boundary: clip-space barycentrics and the
    /// depth in `[0, 1]`.
    Inside { b: [f64; 3], depth: f64, w: f64 },
    /// Not covered, away from every boundary.
    Outside,
    /// Too close to a boundary to judge.
    Unsure,
}

/// Where the ray through window position `(sx, sy)` of `viewport` meets
/// the plane of triangle `p` (clip space), in `f64`: the clip-space
/// barycentrics `b`, and the hit point's clip `w` and depth `z / w`; `None`
/// when the triangle is seen edge-on.
fn ray(p: [[f32; 4]; 3], viewport: &Viewport, sx: f64, sy: f64) -> Option<([f64; 3], f64, f64)> {
    let v = viewport;
    let x = (sx - v.x as f64) / v.width as f64 * 2.0 - 1.0;
    let y = 1.0 - (sy - v.y as f64) / v.height as f64 * 2.0;
    let q: Vec<[f64; 4]> = p.iter().map(|c| c.map(|v| v as f64)).collect();
    // Rows: x - X w, y - Y w, 1; solve M b = (0, 0, 1) by Cramer's rule.
    let a = [0, 1, 2].map(|i| q[i][0] - x * q[i][3]);
    let b = [0, 1, 2].map(|i| q[i][1] - y * q[i][3]);
    let ones = [1.0; 3];
    let det3 = |a: [f64; 3], b: [f64; 3], c: [f64; 3]| {
        a[0] * (b[1] * c[2] - b[2] * c[1]) - a[1] * (b[0] * c[2] - b[2] * c[0])
            + a[2] * (b[0] * c[1] - b[1] * c[0])
    };
    let d = det3(a, b, ones);
    let scale = a.iter().chain(&b).fold(0.0f64, |m, v| m.max(v.abs()));
    if d.abs() <= 1e-12 * scale * scale || d == 0.0 {
        return None;
    }
    // b_i: the determinant with column i replaced by (0, 0, 1).
    let bary = [0, 1, 2].map(|i| {
        let mut m = [a, b, ones];
        for (row, e) in m.iter_mut().zip([0.0, 0.0, 1.0]) {
            row[i] = e;
        }
        det3(m[0], m[1], m[2]) / d
    });
    let w: f64 = (0..3).map(|i| bary[i] * q[i][3]).sum();
    let z: f64 = (0..3).map(|i| bary[i] * q[i][2]).sum();
    Some((bary, w, z / w))
}

/// The smallest and largest clip `w` of triangle `p` clipped to the view
/// volume (Sutherland–Hodgman in `f64`), or `None` if nothing is left.
fn visible_w_range(p: [[f32; 4]; 3]) -> Option<(f64, f64)> {
    let planes: [[f64; 4]; 6] = [
        [-1.0, 0.0, 0.0, 1.0],
        [1.0, 0.0, 0.0, 1.0],
        [0.0, -1.0, 0.0, 1.0],
        [0.0, 1.0, 0.0, 1.0],
        [0.0, 0.0, 1.0, 0.0],
        [0.0, 0.0, -1.0, 1.0],
    ];
    let mut poly: Vec<[f64; 4]> = p.iter().map(|v| v.map(f64::from)).collect();
    for plane in planes {
        let dist = |v: &[f64; 4]| (0..4).map(|k| v[k] * plane[k]).sum::<f64>();
        let mut out = Vec::new();
        for i in 0..poly.len() {
            let (a, b) = (poly[i], poly[(i + 1) % poly.len()]);
            let (da, db) = (dist(&a), dist(&b));
            if da >= 0.0 {
                out.push(a);
            }
            if (da >= 0.0) != (db >= 0.0) {
                let t = da / (da - db);
                out.push([0, 1, 2, 3].map(|k| a[k] + t * (b[k] - a[k])));
            }
        }
        poly = out;
        if poly.len() < 3 {
            return None;
        }
    }
    let min = poly.iter().map(|v| v[3]).fold(f64::INFINITY, f64::min);
    let max = poly.iter().map(|v| v[3]).fold(0.0, f64::max);
    Some((min, max))
}

/// Whether the ray through `(sx, sy)` meets the triangle in front of the
/// eye, inside the depth range and the viewport (exactly, in `f64`).
fn covers(p: [[f32; 4]; 3], viewport: &Viewport, sx: f64, sy: f64) -> bool {
    let v = viewport;
    let in_viewport = sx > v.x as f64
        && sx < (v.x + v.width) as f64
        && sy > v.y as f64
        && sy < (v.y + v.height) as f64;
    in_viewport
        && ray(p, viewport, sx, sy).is_some_and(|(b, w, depth)| {
            b.iter().all(|&b| b >= 0.0) && w > 0.0 && (0.0..=1.0).contains(&depth)
        })
}

/// The model's verdict on the sample at `(sx, sy)`: judged only when the
/// sample and 8 points around it, `r` pixels away, agree (snapping moves
/// edges by up to 1/512 pixel).
fn model(p: [[f32; 4]; 3], viewport: &Viewport, sx: f64, sy: f64, r: f64) -> Model {
    let around = [-r, 0.0, r];
    let hits = around
        .iter()
        .flat_map(|&dx| around.iter().map(move |&dy| (dx, dy)))
        .filter(|&(dx, dy)| covers(p, viewport, sx + dx, sy + dy))
        .count();
    match (hits, ray(p, viewport, sx, sy)) {
        (9, Some((b, w, depth))) => Model::Inside { b, depth, w },
        (0, _) => Model::Outside,
        _ => Model::Unsure,
    }
}

/// Check one drawn triangle `p` (attributes: the unit barycentric vector
/// of each vertex, and `value`) against [`model`] at every sample: the hit
/// count, and at covered samples the attribute sums, ranges and depth.
fn check_triangle(
    scene: &Scene,
    image: &Image,
    p: [[f32; 4]; 3],
    value: [f32; 3],
    radius: f64,
) -> Result<(), TestCaseError> {
    let vp = scene.viewport();
    let (lo, hi) = (
        value.iter().copied().fold(f32::INFINITY, f32::min),
        value.iter().copied().fold(f32::NEG_INFINITY, f32::max),
    );
    // Interpolation rounds relative to the largest 1/w over the visible
    // polygon: errors scale with max w / min w over it.
    let w_ratio = visible_w_range(p).map_or(f64::INFINITY, |(lo, hi)| (hi / lo).max(1.0));
    for y in 0..scene.height {
        for x in 0..scene.width {
            for (s, [ox, oy]) in scene.locations().into_iter().enumerate() {
                let s = s as u32;
                let count = image.count(x, y, s);
                prop_assert!(
                    count <= 1,
                    "sample {} of ({}, {}) hit {} times",
                    s,
                    x,
                    y,
                    count
                );
                let (sx, sy) = ((x as f32 + ox) as f64, (y as f32 + oy) as f64);
                let m = model(p, &vp, sx, sy, radius);
                match m {
                    Model::Inside { .. } => {
                        prop_assert_eq!(
                            count,
                            1,
                            "sample {} of ({}, {}) not covered: {:?}",
                            s,
                            x,
                            y,
                            m
                        )
                    }
                    Model::Outside => {
                        prop_assert_eq!(count, 0, "sample {} of ({}, {}) covered: {:?}", s, x, y, m)
                    }
                    Model::Unsure => {}
                }
                // With several samples the shader runs at the pixel centre,
                // which may lie outside the triangle (extrapolation): only
                // the coverage is judged.
                if count == 0 || scene.samples > 1 {
                    continue;
                }
                let [sum, persp, linear, depth] = image.value(x, y, s);
                prop_assert!(
                    sum.is_finite() && persp.is_finite() && linear.is_finite() && depth.is_finite(),
                    "NaN or Inf at ({}, {}): {:?}",
                    x,
                    y,
                    image.value(x, y, s)
                );
                // Convex combinations stay within the vertices' range, up
                // to the interpolation's rounding (SUM_ULPS, relative to
                // the largest value; the perspective one scaled like the
                // sum, by how much w varies, where the model knows w).
                let big = lo.abs().max(hi.abs()) as f64 * SUM_ULPS * f64::from(f32::EPSILON);
                for (v, ratio) in [(persp, w_ratio), (linear, 1.0)] {
                    let slack = (big * ratio) as f32;
                    prop_assert!(
                        v >= lo - slack && v <= hi + slack || slack.is_nan(),
                        "{} outside [{}, {}] at ({}, {})",
                        v,
                        lo,
                        hi,
                        x,
                        y
                    );
                }
                // Depth stays within the depth range.
                prop_assert!(
                    (0.0..=1.0).contains(&depth),
                    "depth {} at ({}, {})",
                    depth,
                    x,
                    y
                );
                if let Model::Inside { b, depth: want, .. } = m {
                    // Perspective barycentrics sum to 1 within the bound of
                    // SUM_ULPS.
                    let tol = SUM_ULPS * f64::from(f32::EPSILON) * w_ratio;
                    prop_assert!(
                        ((sum - 1.0) as f64).abs() <= tol,
                        "sum {} at ({}, {})",
                        sum,
                        x,
                        y
                    );
                    let tol = 1e-4;
                    prop_assert!(
                        (depth as f64 - want).abs() <= tol,
                        "depth {} vs {}",
                        depth,
                        want
                    );
                    let want_a: f64 = (0..3).map(|i| b[i] * value[i] as f64).sum();
                    let range = (hi - lo) as f64 + 1e-6;
                    prop_assert!(
                        (persp as f64 - want_a).abs() <= 1e-3 * range,
                        "perspective value {} vs {} at ({}, {})",
                        persp,
                        want_a,
                        x,
                        y
                    );
                }
            }
        }
    }
    Ok(())
}

/// How far the perspective-correct barycentrics of a fragment may sum from
/// 1, in ULPs of 1 times `max w / min w` over the clipped polygon. Each is
/// `plane(b_i / w) / plane(1 / w)` with planes in window space, whose
/// rounding is relative to their largest value over the primitive, i.e. to
/// `1 / min w`: where `w` varies by orders of magnitude across a clipped
/// triangle (one passing near the eye), so does the error. Plane setup
/// (gradients from `1 / area`) adds its own rounding on thin triangles:
/// the bound is empirical, about 8 times the largest error seen in the
/// long-running mode (about 140 ULP).
const SUM_ULPS: f64 = 1024.0;

/// How far around a sample the model looks before judging it, in pixels.
const RADIUS: f64 = 1.0 / 64.0;

/// A triangle with attributes `(e_i, value_i)`.
fn triangle(p: [[f32; 4]; 3], value: [f32; 3]) -> Vec<Vertex> {
    (0..3)
        .map(|i| {
            let mut a = [0.0; 4];
            a[i] = 1.0;
            a[3] = value[i];
            Vertex { p: p[i], a }
        })
        .collect()
}

// ---------------------------------------------------------------------------
// The near plane, w near zero and negative
// ---------------------------------------------------------------------------

/// A clip-space vertex: `w` from a mix of ordinary, tiny and negative
/// values, `x` and `y` up to 3 |w| (beyond the view volume), `z` from
/// -0.5 |w| to 1.5 |w| (both depth planes).
fn clip_vertex() -> impl Strategy<Value = [f32; 4]> {
    let w = prop_oneof![
        0.2f32..3.0,
        -2.0f32..-0.01,
        prop::sample::select(vec![1e-7f32, -1e-7, 1e-30, 1e-3, -1e-3, 0.0]),
    ];
    (w, -3.0f32..3.0, -3.0f32..3.0, -0.5f32..1.5).prop_map(|(w, x, y, z)| {
        let m = w.abs().max(1e-3);
        [x * m, y * m, z * m, w]
    })
}

fn values() -> impl Strategy<Value = [f32; 3]> {
    prop::array::uniform3(-100.0f32..100.0)
}

proptest! {
    #![proptest_config(config(40))]

    /// A triangle anywhere in clip space, crossing any planes, with
    /// vertices behind the eye or at `w` near zero: its coverage is the
    /// model's, nothing is hit twice (the clipped polygon's fan does not
    /// overlap), no attribute is NaN, and attributes and depth stay in
    /// range.
    #[test]
    fn clipped_triangles_match_the_ray_model(
        p in prop::array::uniform3(clip_vertex()),
        value in values(),
    ) {
        let scene = Scene::triangles(triangle(p, value));
        let image = scene.draw(&serial());
        check_triangle(&scene, &image, p, value, RADIUS)?;
    }

    /// The same with 4x MSAA, at every sample.
    #[test]
    fn clipped_triangles_match_the_ray_model_with_4x_msaa(
        p in prop::array::uniform3(clip_vertex()),
        value in values(),
    ) {
        let mut scene = Scene::triangles(triangle(p, value));
        scene.samples = 4;
        let image = scene.draw(&serial());
        check_triangle(&scene, &image, p, value, RADIUS)?;
    }

    /// Multiplying all four clip coordinates of every vertex by a power of
    /// two (2^-120 to 2^120) is the same homogeneous point: the image is
    /// bit-identical.
    #[test]
    fn power_of_two_scaled_positions_draw_the_same_bits(
        p in prop::array::uniform3(clip_vertex()),
        value in values(),
        k in prop::sample::select(vec![-120i32, -100, -64, -20, 20, 64, 100, 120]),
    ) {
        let s = 2f32.powi(k.clamp(-126, 127));
        let scaled = p.map(|v| v.map(|c| c * s));
        // Products that underflow lose bits; keep cases where they do not.
        prop_assume!(scaled
            .iter()
            .flatten()
            .zip(p.iter().flatten())
            .all(|(c, o)| (*c == 0.0) == (*o == 0.0) && (*c == 0.0 || c.is_normal())));
        let a = Scene::triangles(triangle(p, value)).draw(&serial());
        let b = Scene::triangles(triangle(scaled, value)).draw(&serial());
        prop_assert!(a.counts.bytes() == b.counts.bytes(), "coverage differs for 2^{}", k);
        prop_assert!(a.values.bytes() == b.values.bytes(), "values differ for 2^{}", k);
    }
}

#[test]
fn a_vertex_exactly_at_the_eye_and_one_behind_it() {
    // (0, 0, 0, 0) is the eye point; (0.5, 0.5, -1, -1) is behind the eye.
    // Neither has a window position; the visible remainder is clipped
    // against the near plane and drawn without NaN.
    let cases = [
        [
            [0.0, 0.0, 0.0, 0.0],
            [1.0, -1.0, 0.5, 1.0],
            [-1.0, 1.0, 0.5, 1.0],
        ],
        [
            [0.5, 0.5, -1.0, -1.0],
            [1.0, -1.0, 0.5, 1.0],
            [-1.0, -1.0, 0.5, 1.0],
        ],
        [
            [0.0, 0.0, -1e-30, -1e-30],
            [2.0, -1.0, 0.5, 1.0],
            [-1.0, 2.0, 0.5, 1.0],
        ],
    ];
    for p in cases {
        let value = [1.0, 2.0, 3.0];
        let scene = Scene::triangles(triangle(p, value));
        let image = scene.draw(&serial());
        check_triangle(&scene, &image, p, value, RADIUS).unwrap_or_else(|e| panic!("{p:?}: {e}"));
    }
}

// ---------------------------------------------------------------------------
// Degenerate, sliver and huge triangles
// ---------------------------------------------------------------------------

#[test]
fn degenerate_triangles_draw_nothing_and_never_nan() {
    // Zero area in window space: a point, collinear vertices (also ones
    // that are collinear only after the perspective division, and ones at
    // 1e30), repeated vertices, all of w = 0, a NaN and an infinite
    // coordinate. WebGPU: no fragments; wgsim drops them at clipping
    // (non-finite, or all outside) or at setup (zero area), or rasterizes a
    // sliver that snapping left a tiny area but that covers no sample.
    let nan = f32::NAN;
    let inf = f32::INFINITY;
    let cases: Vec<[[f32; 4]; 3]> = vec![
        [[0.1, 0.1, 0.5, 1.0]; 3],
        [
            [-0.5, -0.5, 0.5, 1.0],
            [0.5, 0.5, 0.5, 1.0],
            [0.9, 0.9, 0.5, 1.0],
        ],
        [
            [-1.0, 0.0, 0.5, 1.0],
            [1.0, 0.0, 0.5, 1.0],
            [-1.0, 0.0, 0.5, 1.0],
        ],
        [
            [0.0, 0.0, 0.5, 1.0],
            [1.0, 1.0, 1.0, 2.0],
            [-1.0, -1.0, 0.25, 0.5],
        ],
        [
            [-1e30, -1e30, 0.5, 1.0],
            [1e30, 1e30, 0.5, 1.0],
            [0.0, 0.0, 0.5, 1.0],
        ],
        [
            [-1e30, 3e29, 0.5, 1.0],
            [1e30, -3e29, 0.5, 1.0],
            [0.5, -0.15, 0.5, 1.0],
        ],
        [
            [0.0, 0.0, 0.0, 0.0],
            [1.0, 0.0, 0.0, 0.0],
            [0.0, 1.0, 0.0, 0.0],
        ],
        [
            [nan, 0.0, 0.5, 1.0],
            [1.0, -1.0, 0.5, 1.0],
            [-1.0, 1.0, 0.5, 1.0],
        ],
        [
            [inf, 0.0, 0.5, 1.0],
            [1.0, -1.0, 0.5, 1.0],
            [-1.0, 1.0, 0.5, 1.0],
        ],
        [
            [0.0, 0.0, 0.5, nan],
            [1.0, -1.0, 0.5, 1.0],
            [-1.0, 1.0, 0.5, 1.0],
        ],
    ];
    for p in cases {
        let scene = Scene::triangles(triangle(p, [1.0, 2.0, 3.0]));
        let image = scene.draw(&serial());
        assert_eq!(image.report.fragments, 0, "{p:?}");
        assert!(image.counts.bytes().iter().all(|&b| b == 0), "{p:?}");
        assert!(image.values.bytes().iter().all(|&b| b == 0), "{p:?}");
    }
}

/// Positions up to this magnitude (with `w = 1` and a screen of 32x24
/// pixels) are clipped accurately enough for exact coverage.
const EXACT_REACH: f32 = 1e6;

#[test]
fn huge_triangles_sharing_an_edge_cover_every_sample_once() {
    // A quad of half-size S in clip space split along y = 0.37 x through
    // the middle of the screen. Up to S = 1e6 every sample is hit exactly
    // once, on the side of the diagonal where it lies. Beyond that the
    // clipper's f32 arithmetic (lavapipe's, reproduced step for step: a new
    // vertex is `base + t * (other - base)`, off by about S * 2^-24 clip
    // units) misplaces the clipped edges by up to about 2e-6 * S pixels
    // here, so samples near them may be missed (from S = 1e7 whole regions
    // are); what still holds for S up to f32::MAX: no sample is hit
    // twice and no value is NaN (the shared edge itself moves, but both
    // triangles clip it with the same bits).
    for samples in [1, 4] {
        for s in [1e3f32, 1e5, 1e6, 1e7, 1e10, 1e20, 1e30, 3e38] {
            let t = 0.37;
            let (a, b, c, d) = (
                [-s, -s * t, 0.5, 1.0],
                [s, -s, 0.5, 1.0],
                [s, s * t, 0.5, 1.0],
                [-s, s, 0.5, 1.0],
            );
            let mut vertices = triangle([a, b, c], [0.0; 3]);
            vertices.extend(triangle([d, a, c], [1.0; 3]));
            let scene = Scene {
                samples,
                ..Scene::triangles(vertices)
            };
            let image = scene.draw(&serial());
            for y in 0..scene.height {
                for x in 0..scene.width {
                    for (k, [ox, oy]) in scene.locations().into_iter().enumerate() {
                        let k = k as u32;
                        let count = image.count(x, y, k);
                        assert!(count <= 1, "S = {s}: sample {k} of ({x}, {y}) hit {count}");
                        if s <= EXACT_REACH {
                            assert_eq!(count, 1, "S = {s}: sample {k} of ({x}, {y})");
                        }
                        if count == 0 {
                            continue;
                        }
                        let nx = (x as f32 + ox) / 16.0 - 1.0;
                        let ny = 1.0 - (y as f32 + oy) / 12.0;
                        let above = ny - t * nx;
                        let side = image.value(x, y, k)[1];
                        assert!(side.is_finite(), "S = {s}: {side}");
                        if s <= EXACT_REACH && above.abs() > 0.02 {
                            assert_eq!(
                                side > 0.5,
                                above > 0.0,
                                "S = {s}: sample {k} of ({x}, {y})"
                            );
                        }
                    }
                }
            }
        }
    }
}

/// A triangle strip between two horizontal lines `y0 < y1` (window
/// coordinates), through `top` and `bottom` x positions (sorted, equal
/// first and last): its union is the rectangle.
#[derive(Clone, Debug)]
struct Strip {
    y: [f32; 2],
    top: Vec<f32>,
    bottom: Vec<f32>,
}

fn strip_strategy() -> impl Strategy<Value = Strip> {
    (
        2usize..8,
        0.0f32..6.0,
        26.0f32..32.0,
        0.0f32..8.0,
        14.0f32..24.0,
    )
        .prop_flat_map(|(n, x0, x1, y0, y1)| {
            // Interior points: some repeated or within 1/1000 px of a
            // neighbour, so the strip has zero-area and sliver triangles.
            let inner = prop::collection::vec(
                prop_oneof![
                    3 => (x0..x1).boxed(),
                    1 => Just(x0).boxed(),
                    1 => Just(x0 + 1e-3).boxed(),
                ],
                n - 2..=n - 2,
            );
            (inner.clone(), inner).prop_map(move |(mut t, mut b)| {
                for v in [&mut t, &mut b] {
                    v.sort_by(|p, q| p.partial_cmp(q).unwrap());
                    v.insert(0, x0);
                    v.push(x1);
                }
                Strip {
                    y: [y0, y1],
                    top: t,
                    bottom: b,
                }
            })
        })
}

impl Strip {
    /// Check that every sample inside the rectangle is hit once and every
    /// sample outside never.
    fn check(&self, samples: u32) -> Result<(), TestCaseError> {
        let (w, h) = (32.0f32, 24.0f32);
        let clip = |x: f32, y: f32| [x / w * 2.0 - 1.0, 1.0 - y / h * 2.0, 0.5, 1.0];
        let mut vertices = Vec::new();
        for (&t, &b) in self.top.iter().zip(&self.bottom) {
            for (x, y) in [(t, self.y[0]), (b, self.y[1])] {
                vertices.push(Vertex {
                    p: clip(x, y),
                    a: [0.0, 0.0, 0.0, x],
                });
            }
        }
        let scene = Scene {
            topology: PrimitiveTopology::TriangleStrip,
            samples,
            ..Scene::triangles(vertices)
        };
        let image = scene.draw(&serial());
        let (x0, x1) = (self.top[0], *self.top.last().unwrap());
        let [y0, y1] = self.y;
        let margin = 1.0 / 128.0;
        for y in 0..scene.height {
            for x in 0..scene.width {
                for (s, [ox, oy]) in scene.locations().into_iter().enumerate() {
                    let (px, py) = (x as f32 + ox, y as f32 + oy);
                    let count = image.count(x, y, s as u32);
                    let inside = px > x0 + margin
                        && px < x1 - margin
                        && py > y0 + margin
                        && py < y1 - margin;
                    let outside = px < x0 - margin
                        || px > x1 + margin
                        || py < y0 - margin
                        || py > y1 + margin;
                    if inside {
                        prop_assert_eq!(count, 1, "sample {} of ({}, {})", s, x, y);
                    } else if outside {
                        prop_assert_eq!(count, 0, "sample {} of ({}, {})", s, x, y);
                    } else {
                        prop_assert!(count <= 1, "sample {} of ({}, {}) hit {}", s, x, y, count);
                    }
                    if count == 1 {
                        // a.w = window x of the vertices, interpolated at
                        // the pixel centre (also with 4 samples: no
                        // centroid), so within half a pixel of the rectangle.
                        let v = image.value(x, y, s as u32)[1];
                        let slack = if samples == 1 {
                            margin + 1e-3
                        } else {
                            0.5 + 1e-3
                        };
                        prop_assert!(v.is_finite() && v >= x0 - slack && v <= x1 + slack, "{}", v);
                    }
                }
            }
        }
        Ok(())
    }
}

proptest! {
    #![proptest_config(config(32))]

    /// Strips with repeated and near-repeated vertices (zero-area and
    /// sliver triangles) cover every sample exactly once.
    #[test]
    fn strips_with_slivers_cover_every_pixel_once(strip in strip_strategy()) {
        strip.check(1)?;
    }

    #[test]
    fn strips_with_slivers_cover_every_sample_once_with_4x_msaa(strip in strip_strategy()) {
        strip.check(4)?;
    }
}

// ---------------------------------------------------------------------------
// Viewport edges
// ---------------------------------------------------------------------------

#[test]
fn triangles_far_beyond_a_viewport_cover_exactly_the_viewport() {
    // A sub-pixel-offset viewport inside the target. There is no guard
    // band (lavapipe clips every crossing triangle), so a triangle
    // reaching up to 1e6 times past the view volume covers exactly the
    // samples inside the viewport and nothing outside it; further out,
    // clipping's rounding moves the clipped edges (no sample is hit twice).
    let viewport = Viewport {
        x: 5.5,
        y: 3.25,
        width: 20.0,
        height: 10.5,
        min_depth: 0.25,
        max_depth: 0.75,
    };
    for reach in [3.0f32, 1e4, 1e6, 1e7, 1e30] {
        let p = [
            [-reach, -reach, 0.5, 1.0],
            [3.0 * reach, -reach, 0.5, 1.0],
            [-reach, 3.0 * reach, 0.5, 1.0],
        ];
        let scene = Scene {
            viewport: Some(viewport),
            ..Scene::triangles(triangle(p, [1.0, 2.0, 3.0]))
        };
        let image = scene.draw(&serial());
        let margin = 1.0 / 128.0;
        for y in 0..scene.height {
            for x in 0..scene.width {
                let (px, py) = (x as f32 + 0.5, y as f32 + 0.5);
                let inside = px > viewport.x + margin
                    && px < viewport.x + viewport.width - margin
                    && py > viewport.y + margin
                    && py < viewport.y + viewport.height - margin;
                let outside = px < viewport.x - margin
                    || px > viewport.x + viewport.width + margin
                    || py < viewport.y - margin
                    || py > viewport.y + viewport.height + margin;
                let count = image.count(x, y, 0);
                assert!(count <= 1, "reach {reach}: ({x}, {y}) hit {count}");
                if reach > EXACT_REACH {
                    // See huge_triangles_sharing_an_edge_cover_every_sample_once:
                    // clipped edges move by up to about 2e-6 * reach pixels.
                    continue;
                }
                if inside {
                    assert_eq!(count, 1, "reach {reach}: ({x}, {y})");
                    // Depth maps to the viewport's range: 0.25 + 0.5 * 0.5.
                    let depth = image.value(x, y, 0)[3];
                    assert!((depth - 0.5).abs() <= 1e-6, "reach {reach}: depth {depth}");
                } else if outside {
                    assert_eq!(count, 0, "reach {reach}: ({x}, {y})");
                }
            }
        }
    }
}

// ---------------------------------------------------------------------------
// Depth monotonicity and determinism
// ---------------------------------------------------------------------------

proptest! {
    #![proptest_config(config(32))]

    /// Within one unclipped triangle, depth is an affine function of the
    /// window position evaluated with monotonic float operations: along
    /// every row it never moves against its gradient.
    #[test]
    fn depth_is_monotonic_along_rows(
        xy in prop::array::uniform3((-0.95f32..0.95, -0.95f32..0.95)),
        z in prop::array::uniform3(0.0f32..1.0),
    ) {
        let p = [0, 1, 2].map(|i| [xy[i].0, xy[i].1, z[i], 1.0]);
        let scene = Scene::triangles(triangle(p, z));
        let image = scene.draw(&serial());
        // The sign of dz/dx of the plane through the three vertices.
        let (a, b, c) = (p[0], p[1], p[2]);
        let n = (b[1] - a[1]) as f64 * (c[2] - a[2]) as f64 - (b[2] - a[2]) as f64 * (c[1] - a[1]) as f64;
        let d = (b[0] - a[0]) as f64 * (c[1] - a[1]) as f64 - (b[1] - a[1]) as f64 * (c[0] - a[0]) as f64;
        prop_assume!(d.abs() > 1e-3);
        let slope = -n / d;
        for y in 0..scene.height {
            let row: Vec<f32> = (0..scene.width)
                .filter(|&x| image.count(x, y, 0) == 1)
                .map(|x| image.value(x, y, 0)[3])
                .collect();
            for pair in row.windows(2) {
                let step = (pair[1] - pair[0]) as f64;
                prop_assert!(step * slope >= 0.0 || step == 0.0, "row {}: {:?} slope {}", y, row, slope);
                prop_assert!((0.0..=1.0).contains(&pair[0]));
            }
        }
    }
}

#[test]
fn images_are_identical_for_every_warp_width_and_thread_count() {
    // A clipped, jittered mesh with MSAA: the attachments' bytes are the
    // same for warp widths 1, 4, 32, 64, and for tiles on 1 and 2 threads.
    let mut vertices = Vec::new();
    for k in 0..12 {
        let t = k as f32;
        let p = [
            [-1.3 + 0.21 * t, -1.1 + 0.07 * t, 0.3, 1.0],
            [
                0.9 - 0.13 * t,
                -0.2 + 0.11 * t,
                -0.2 + 0.1 * t,
                0.4 + 0.1 * t,
            ],
            [-0.4 + 0.05 * t, 1.4 - 0.17 * t, 0.7, 1.0 - 0.3 * t],
        ];
        vertices.extend(triangle(p, [t, -t, 2.0 * t]));
    }
    let scene = Scene {
        samples: 4,
        ..Scene::triangles(vertices)
    };
    let mut reference: Option<(Vec<u8>, Vec<u8>)> = None;
    for threads in [1, 2] {
        let pool = rayon::ThreadPoolBuilder::new()
            .num_threads(threads)
            .build()
            .unwrap();
        for warp_size in [1, 4, 32, 64] {
            let options = RenderOptions {
                warp_size,
                parallel: true,
                ..RenderOptions::default()
            };
            let image = pool.install(|| scene.draw(&options));
            let got = (image.counts.bytes().to_vec(), image.values.bytes().to_vec());
            assert!(image.report.fragments > 0);
            match &reference {
                None => reference = Some(got),
                Some(r) => assert!(
                    *r == got,
                    "{threads} threads, warp width {warp_size} differ"
                ),
            }
        }
    }
}
