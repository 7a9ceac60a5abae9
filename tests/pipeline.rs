//! Focused tests of the render pipeline's stages through `render::draw`,
//! with small shaders written here: clipping, culling, topologies, vertex
//! formats, depth, stencil, blending, write masks, several targets,
//! interpolation, multisampling, derivatives, early tests, textures and
//! render-to-texture (through scenes), which optional stages a draw runs,
//! and a property test that meshes sharing edges cover every pixel
//! exactly once.
//!
//! Expected values are computed here from the WebGPU / Vulkan rules, never
//! by calling the code under test.

use proptest::prelude::*;
use std::path::Path;
use wgpu_types::{
    BlendComponent, BlendFactor, BlendOperation, BlendState, ColorTargetState, ColorWrites,
    CompareFunction, DepthBiasState, DepthStencilState, Face, FrontFace, IndexFormat,
    MultisampleState, PrimitiveState, PrimitiveTopology, StencilFaceState, StencilOperation,
    StencilState, TextureFormat, VertexAttribute, VertexFormat, VertexStepMode,
};
use wgsim_compiler::{compile, CompileOptions, ShaderModule};
use wgsim_runtime::raster::multisample::standard_locations;
use wgsim_runtime::render::attachment::{ColorAttachment, DepthStencilAttachment};
use wgsim_runtime::render::bind::BindGroups;
use wgsim_runtime::render::input_assembly::{VertexBufferBinding, VertexBufferLayout};
use wgsim_runtime::render::{
    draw, DrawCall, DrawReport, Framebuffer, IndexBuffer, PassState, RenderOptions, RenderPipeline,
};
use wgsim_runtime::scene::{Scene, SceneOptions, TargetImage};
use wgsim_vm::bytecode::Program;
use wgsim_vm::texture::NoTextures;

// ---------------------------------------------------------------------------
// Helpers
// ---------------------------------------------------------------------------

/// Compile entry points `vs` and (if the source has one) `fs`.
fn shaders(src: &str) -> (Program, Option<Program>) {
    let module = ShaderModule::parse("test.wgsl", src).unwrap_or_else(|d| panic!("{d}"));
    let o = CompileOptions::default();
    let vs = compile(&module, Some("vs"), &o).unwrap_or_else(|d| panic!("{d}"));
    let fs = src
        .contains("fn fs(")
        .then(|| compile(&module, Some("fs"), &o).unwrap_or_else(|d| panic!("{d}")));
    (vs, fs)
}

/// The vertex shader of most tests: clip position from `@location(0)`.
const VS: &str = "
@vertex fn vs(@location(0) p: vec4<f32>) -> @builtin(position) vec4<f32> { return p; }
";

/// `VS` and a fragment shader writing `color`.
fn solid(color: &str) -> String {
    format!("{VS}\n@fragment fn fs() -> @location(0) vec4<f32> {{ return {color}; }}\n")
}

fn f32_bytes(values: &[f32]) -> Vec<u8> {
    values.iter().flat_map(|v| v.to_le_bytes()).collect()
}

/// A vertex buffer of one attribute at `location`.
fn attribute(location: u32, format: VertexFormat, stride: u64, data: Vec<u8>) -> VertexData {
    VertexData {
        layout: VertexBufferLayout {
            array_stride: stride,
            step_mode: VertexStepMode::Vertex,
            attributes: vec![VertexAttribute {
                format,
                offset: 0,
                shader_location: location,
            }],
        },
        data,
    }
}

/// `float32x4` clip positions at `@location(0)`.
fn positions(p: &[[f32; 4]]) -> VertexData {
    attribute(0, VertexFormat::Float32x4, 16, f32_bytes(&p.concat()))
}

struct VertexData {
    layout: VertexBufferLayout,
    data: Vec<u8>,
}

/// The attachments of a pass.
struct Fb {
    colors: Vec<ColorAttachment>,
    depth: Option<DepthStencilAttachment>,
}

impl Fb {
    fn color(format: TextureFormat, w: u32, h: u32, samples: u32) -> Fb {
        Fb {
            colors: vec![ColorAttachment::new(format, w, h, samples).unwrap()],
            depth: None,
        }
    }

    fn rgba8(w: u32, h: u32) -> Fb {
        Fb::color(TextureFormat::Rgba8Unorm, w, h, 1)
    }

    fn with_depth(mut self, format: TextureFormat, depth: f32, stencil: u32) -> Fb {
        let c = &self.colors[0];
        let mut d =
            DepthStencilAttachment::new(format, c.width(), c.height(), c.samples()).unwrap();
        d.clear(depth, stencil).unwrap();
        self.depth = Some(d);
        self
    }

    fn px(&self, x: u32, y: u32) -> [u8; 4] {
        self.colors[0].texel(x, y, 0).unwrap().try_into().unwrap()
    }

    fn value(&self, t: usize, x: u32, y: u32) -> [f32; 4] {
        self.colors[t].decode_texel(x, y, 0).unwrap()
    }

    fn stencil(&self, x: u32, y: u32) -> u8 {
        let d = self.depth.as_ref().unwrap();
        d.stencil()[d.index(x, y, 0)]
    }

    fn depth_at(&self, x: u32, y: u32) -> f32 {
        let d = self.depth.as_ref().unwrap();
        d.depth()[d.index(x, y, 0)]
    }
}

/// One draw and its pipeline state; `run` draws it into an [`Fb`].
struct Draw {
    vs: Program,
    fs: Option<Program>,
    buffers: Vec<VertexData>,
    primitive: PrimitiveState,
    depth_stencil: Option<DepthStencilState>,
    blend: Option<BlendState>,
    write_mask: ColorWrites,
    mask: u64,
    alpha_to_coverage: bool,
    vertices: std::ops::Range<u32>,
    instances: std::ops::Range<u32>,
    index: Option<(IndexFormat, Vec<u8>, i32)>,
    pass: PassState,
    options: RenderOptions,
}

impl Draw {
    fn new(src: &str, buffers: Vec<VertexData>, vertices: u32) -> Draw {
        let (vs, fs) = shaders(src);
        Draw {
            vs,
            fs,
            buffers,
            primitive: PrimitiveState::default(),
            depth_stencil: None,
            blend: None,
            write_mask: ColorWrites::ALL,
            mask: !0,
            alpha_to_coverage: false,
            vertices: 0..vertices,
            instances: 0..1,
            index: None,
            pass: PassState::default(),
            options: RenderOptions {
                parallel: false,
                ..RenderOptions::default()
            },
        }
    }

    fn topology(mut self, t: PrimitiveTopology) -> Draw {
        self.primitive.topology = t;
        self
    }

    fn depth(mut self, format: TextureFormat, compare: CompareFunction, write: bool) -> Draw {
        self.depth_stencil = Some(DepthStencilState {
            format,
            depth_write_enabled: Some(write),
            depth_compare: Some(compare),
            stencil: StencilState::default(),
            bias: DepthBiasState::default(),
        });
        self
    }

    fn try_run(&self, fb: &mut Fb) -> Result<DrawReport, wgsim_runtime::RuntimeError> {
        let layouts = self.buffers.iter().map(|b| b.layout.clone()).collect();
        let samples = fb
            .colors
            .first()
            .map_or_else(|| fb.depth.as_ref().unwrap().samples(), |c| c.samples());
        let pipeline = RenderPipeline {
            vertex: &self.vs,
            fragment: self.fs.as_ref(),
            vertex_buffers: layouts,
            primitive: self.primitive,
            depth_stencil: self.depth_stencil.clone(),
            multisample: MultisampleState {
                count: samples,
                mask: self.mask,
                alpha_to_coverage_enabled: self.alpha_to_coverage,
            },
            targets: fb
                .colors
                .iter()
                .map(|c| {
                    Some(ColorTargetState {
                        format: c.format().texture_format(),
                        blend: self.blend,
                        write_mask: self.write_mask,
                    })
                })
                .collect(),
        };
        let bindings: Vec<VertexBufferBinding> = self
            .buffers
            .iter()
            .map(|b| VertexBufferBinding {
                data: &b.data,
                offset: 0,
            })
            .collect();
        let groups = BindGroups::new();
        let call = DrawCall {
            vertices: self.vertices.clone(),
            instances: self.instances.clone(),
            index_buffer: self.index.as_ref().map(|(format, data, base)| IndexBuffer {
                format: *format,
                data,
                offset: 0,
                base_vertex: *base,
            }),
            vertex_buffers: &bindings,
            bind_groups: &groups,
            vertex_textures: &NoTextures,
            fragment_textures: &NoTextures,
        };
        let mut framebuffer = Framebuffer {
            colors: fb.colors.iter_mut().map(Some).collect(),
            depth_stencil: fb.depth.as_mut(),
        };
        draw(
            &pipeline,
            &call,
            &self.pass,
            &mut framebuffer,
            &self.options,
        )
    }

    fn run(&self, fb: &mut Fb) -> DrawReport {
        self.try_run(fb).unwrap_or_else(|e| panic!("{e}"))
    }
}

/// A full-target quad at depth `z` as a triangle strip (counter-clockwise
/// in NDC, y up: front-facing by default).
fn quad(z: f32) -> Vec<[f32; 4]> {
    vec![
        [-1.0, -1.0, z, 1.0],
        [1.0, -1.0, z, 1.0],
        [-1.0, 1.0, z, 1.0],
        [1.0, 1.0, z, 1.0],
    ]
}

fn quad_draw(src: &str, z: f32) -> Draw {
    Draw::new(src, vec![positions(&quad(z))], 4).topology(PrimitiveTopology::TriangleStrip)
}

/// Pixels of `fb`'s first target whose red channel is not zero.
fn lit(fb: &Fb) -> usize {
    let c = &fb.colors[0];
    (0..c.height())
        .flat_map(|y| (0..c.width()).map(move |x| (x, y)))
        .filter(|&(x, y)| fb.px(x, y)[0] != 0)
        .count()
}

// ---------------------------------------------------------------------------
// Clipping and culling
// ---------------------------------------------------------------------------

#[test]
fn a_triangle_crossing_the_near_plane_is_cut_and_its_visible_part_drawn() {
    // A full-height band with z = x (NDC): the left half (z < 0) is
    // clipped away by the near plane.
    let band = [
        [-1.0, -1.0, -1.0, 1.0],
        [1.0, -1.0, 1.0, 1.0],
        [-1.0, 1.0, -1.0, 1.0],
        [1.0, 1.0, 1.0, 1.0],
    ];
    let mut fb = Fb::rgba8(16, 4);
    let report = Draw::new(&solid("vec4(1.0)"), vec![positions(&band)], 4)
        .topology(PrimitiveTopology::TriangleStrip)
        .run(&mut fb);
    assert_eq!(report.clipped, 2);
    assert!(report.stages.clipping_planes);
    for y in 0..4 {
        for x in 0..16 {
            // Pixel centre's NDC x is the depth; drawn where z >= 0.
            let z = (x as f32 + 0.5) / 8.0 - 1.0;
            assert_eq!(fb.px(x, y)[0] != 0, z >= 0.0, "({x}, {y})");
        }
    }
}

#[test]
fn clip_distances_cut_triangles_lines_and_points_at_their_zero() {
    // Two user planes over a full-screen quad: x >= 0 and y <= 0.5 (NDC,
    // linear in clip space since w = 1).
    let src = "enable clip_distances;
struct V { @builtin(position) p: vec4<f32>, @builtin(clip_distances) d: array<f32, 2> }
@vertex fn vs(@location(0) p: vec4<f32>) -> V {
    var d: array<f32, 2>;
    d[0] = p.x;
    d[1] = 0.5 - p.y;
    return V(p, d);
}
@fragment fn fs() -> @location(0) vec4<f32> { return vec4(1.0); }
";
    let mut fb = Fb::rgba8(16, 16);
    let report = quad_draw(src, 0.5).run(&mut fb);
    assert_eq!(report.clipped, 2);
    assert!(report.stages.clipping_planes);
    for y in 0..16 {
        for x in 0..16 {
            let (nx, ny) = ((x as f32 + 0.5) / 8.0 - 1.0, 1.0 - (y as f32 + 0.5) / 8.0);
            let inside = nx >= 0.0 && ny <= 0.5;
            assert_eq!(fb.px(x, y)[0] != 0, inside, "({x}, {y})");
        }
    }
    // Points: dropped where a distance is negative.
    let points: Vec<[f32; 4]> = [-0.5f32, 0.5]
        .iter()
        .flat_map(|&x| [0.0f32, 0.75].map(|y| [x, y, 0.5, 1.0]))
        .collect();
    let mut fb = Fb::rgba8(16, 16);
    let report = Draw::new(src, vec![positions(&points)], 4)
        .topology(PrimitiveTopology::PointList)
        .run(&mut fb);
    assert_eq!(
        report.clip_rejected, 3,
        "only (0.5, 0) is inside both planes"
    );
    assert_eq!(lit(&fb), 1);
    // A horizontal line across x = 0 keeps its right half.
    let line = [[-1.0, 0.0, 0.5, 1.0], [1.0, 0.0, 0.5, 1.0]];
    let mut fb = Fb::rgba8(16, 16);
    let report = Draw::new(src, vec![positions(&line)], 2)
        .topology(PrimitiveTopology::LineList)
        .run(&mut fb);
    assert_eq!(report.clipped, 1);
    let lit = lit_set(&fb);
    assert!(
        !lit.is_empty() && lit.iter().all(|&(x, _)| x >= 8),
        "{lit:?}"
    );
}

#[test]
fn the_far_plane_clips_and_unclipped_depth_does_not() {
    // z from 0 (left) to 2 (right): the right half is beyond the far plane.
    let band = [
        [-1.0, -1.0, 0.0, 1.0],
        [1.0, -1.0, 2.0, 1.0],
        [-1.0, 1.0, 0.0, 1.0],
        [1.0, 1.0, 2.0, 1.0],
    ];
    let mut fb = Fb::rgba8(16, 2);
    let mut d = Draw::new(&solid("vec4(1.0)"), vec![positions(&band)], 4)
        .topology(PrimitiveTopology::TriangleStrip);
    let report = d.run(&mut fb);
    assert_eq!(report.clipped, 2);
    assert_eq!(lit(&fb), 16);
    for x in 0..16 {
        assert_eq!(fb.px(x, 0)[0] != 0, x < 8, "{x}");
    }
    // Without depth clipping the whole band is drawn, and its depth is
    // clamped to the viewport's range.
    d.primitive.unclipped_depth = true;
    let mut fb = Fb::rgba8(16, 2).with_depth(TextureFormat::Depth32Float, 1.0, 0);
    let d = d.depth(TextureFormat::Depth32Float, CompareFunction::Always, true);
    let report = d.run(&mut fb);
    assert_eq!(report.clipped, 0);
    assert_eq!(lit(&fb), 32);
    assert_eq!(fb.depth_at(15, 0), 1.0);
    let z = (0.5f32 / 16.0) * 2.0;
    assert!(
        (fb.depth_at(0, 0) - z).abs() < 1e-6,
        "{}",
        fb.depth_at(0, 0)
    );
}

#[test]
fn culling_front_back_and_none_with_both_windings() {
    // A counter-clockwise triangle (in NDC, y up) and a clockwise one.
    let ccw = [
        [-1.0, -1.0, 0.0, 1.0],
        [0.0, -1.0, 0.0, 1.0],
        [-1.0, 1.0, 0.0, 1.0],
    ];
    let cw = [
        [0.0, -1.0, 0.0, 1.0],
        [0.0, 1.0, 0.0, 1.0],
        [1.0, -1.0, 0.0, 1.0],
    ];
    let both: Vec<[f32; 4]> = ccw.iter().chain(&cw).copied().collect();
    for (front, cull, culled_left, culled_right) in [
        (FrontFace::Ccw, None, false, false),
        (FrontFace::Ccw, Some(Face::Back), false, true),
        (FrontFace::Ccw, Some(Face::Front), true, false),
        (FrontFace::Cw, Some(Face::Back), true, false),
        (FrontFace::Cw, Some(Face::Front), false, true),
    ] {
        let mut d = Draw::new(&solid("vec4(1.0)"), vec![positions(&both)], 6);
        d.primitive.front_face = front;
        d.primitive.cull_mode = cull;
        let mut fb = Fb::rgba8(8, 8);
        let report = d.run(&mut fb);
        let label = format!("{front:?} {cull:?}");
        assert_eq!(
            report.culled,
            culled_left as u64 + culled_right as u64,
            "{label}"
        );
        assert_eq!(fb.px(0, 7)[0] != 0, !culled_left, "{label}");
        assert_eq!(fb.px(7, 7)[0] != 0, !culled_right, "{label}");
    }
}

#[test]
fn viewport_and_scissor_limit_the_drawn_pixels() {
    // The viewport maps the quad onto x in [2, 6), y in [1, 3); the scissor
    // keeps x in [4, 8).
    let mut d = quad_draw(&solid("vec4(1.0)"), 0.0);
    d.pass.viewport = Some(wgsim_runtime::raster::viewport::Viewport {
        x: 2.0,
        y: 1.0,
        width: 4.0,
        height: 2.0,
        min_depth: 0.0,
        max_depth: 1.0,
    });
    let mut fb = Fb::rgba8(8, 4);
    d.run(&mut fb);
    let want: Vec<(u32, u32)> = (1..3).flat_map(|y| (2..6).map(move |x| (x, y))).collect();
    assert_eq!(lit_set(&fb), want);
    d.pass.scissor = Some(wgsim_runtime::raster::Rect {
        x: 4,
        y: 0,
        width: 4,
        height: 4,
    });
    let mut fb = Fb::rgba8(8, 4);
    d.run(&mut fb);
    let want: Vec<(u32, u32)> = (1..3).flat_map(|y| (4..6).map(move |x| (x, y))).collect();
    assert_eq!(lit_set(&fb), want);
}

#[test]
fn front_facing_follows_the_winding_and_front_face() {
    let src = format!(
        "{VS}\n@fragment fn fs(@builtin(front_facing) f: bool) -> @location(0) vec4<f32> {{ return vec4(select(0.5, 1.0, f)); }}"
    );
    let ccw = [
        [-1.0, -1.0, 0.0, 1.0],
        [0.0, -1.0, 0.0, 1.0],
        [-1.0, 1.0, 0.0, 1.0],
    ];
    let cw = [
        [0.0, -1.0, 0.0, 1.0],
        [0.0, 1.0, 0.0, 1.0],
        [1.0, -1.0, 0.0, 1.0],
    ];
    let both: Vec<[f32; 4]> = ccw.iter().chain(&cw).copied().collect();
    for (front, left, right) in [(FrontFace::Ccw, 255, 128), (FrontFace::Cw, 128, 255)] {
        let mut d = Draw::new(&src, vec![positions(&both)], 6);
        d.primitive.front_face = front;
        let mut fb = Fb::rgba8(8, 8);
        d.run(&mut fb);
        assert_eq!((fb.px(0, 7)[0], fb.px(7, 7)[0]), (left, right), "{front:?}");
    }
}

#[test]
fn frag_depth_replaces_the_interpolated_depth_and_disables_early_tests() {
    let src = format!(
        "{VS}
struct Out {{ @location(0) c: vec4<f32>, @builtin(frag_depth) z: f32 }}
@fragment fn fs() -> Out {{ return Out(vec4(1.0), 0.125); }}"
    );
    let mut fb = Fb::rgba8(2, 2).with_depth(TextureFormat::Depth32Float, 1.0, 0);
    let r = quad_draw(&src, 0.9)
        .depth(TextureFormat::Depth32Float, CompareFunction::Less, true)
        .run(&mut fb);
    assert!(r.stages.depth && !r.stages.early_tests);
    assert_eq!(fb.depth_at(1, 1), 0.125);
}

// ---------------------------------------------------------------------------
// Topologies, index buffers, instances
// ---------------------------------------------------------------------------

/// NDC of pixel `(x, y)`'s centre in a `w` x `h` target.
fn ndc(x: f32, y: f32, w: u32, h: u32) -> [f32; 4] {
    [x / w as f32 * 2.0 - 1.0, 1.0 - y / h as f32 * 2.0, 0.0, 1.0]
}

fn lit_set(fb: &Fb) -> Vec<(u32, u32)> {
    let c = &fb.colors[0];
    (0..c.height())
        .flat_map(|y| (0..c.width()).map(move |x| (x, y)))
        .filter(|&(x, y)| fb.px(x, y)[0] != 0)
        .collect()
}

#[test]
fn point_lists_light_one_pixel_per_point() {
    let pts = [ndc(1.5, 2.5, 8, 8), ndc(6.5, 5.5, 8, 8)];
    let mut fb = Fb::rgba8(8, 8);
    let report = Draw::new(&solid("vec4(1.0)"), vec![positions(&pts)], 2)
        .topology(PrimitiveTopology::PointList)
        .run(&mut fb);
    assert_eq!(report.primitives, 2);
    assert_eq!(lit_set(&fb), vec![(1, 2), (6, 5)]);
}

#[test]
fn line_lists_and_strips() {
    // A horizontal line along row 3 from x = 1 to x = 6 (pixel centres at
    // y = 3.5), and a vertical one along column 6.
    let (w, h) = (8, 8);
    let a = ndc(0.5, 3.5, w, h);
    let b = ndc(6.5, 3.5, w, h);
    let c = ndc(6.5, 7.5, w, h);
    let mut list = Fb::rgba8(w, h);
    let report = Draw::new(&solid("vec4(1.0)"), vec![positions(&[a, b, b, c])], 4)
        .topology(PrimitiveTopology::LineList)
        .run(&mut list);
    assert_eq!(report.primitives, 2);
    let mut strip = Fb::rgba8(w, h);
    let report = Draw::new(&solid("vec4(1.0)"), vec![positions(&[a, b, c])], 3)
        .topology(PrimitiveTopology::LineStrip)
        .run(&mut strip);
    assert_eq!(report.primitives, 2);
    assert_eq!(lit_set(&list), lit_set(&strip));
    let set = lit_set(&strip);
    // Every pixel of row 3 from 0 to 5 and of column 6 from 3 to 6 (the
    // diamond-exit rule leaves out each segment's last pixel).
    for x in 0..6 {
        assert!(set.contains(&(x, 3)), "({x}, 3) in {set:?}");
    }
    for y in 4..7 {
        assert!(set.contains(&(6, y)), "(6, {y}) in {set:?}");
    }
    assert!(!set.contains(&(6, 7)), "{set:?}");
    assert!(set.iter().all(|&(x, y)| y == 3 || x == 6), "{set:?}");
}

/// Four columns of a 4x1 target, one quad per column, as strips.
fn column_vertices() -> Vec<[f32; 4]> {
    (0..=4)
        .flat_map(|i| {
            let x = i as f32 / 2.0 - 1.0;
            [[x, -1.0, 0.0, 1.0], [x, 1.0, 0.0, 1.0]]
        })
        .collect()
}

#[test]
fn triangle_strips_restart_at_the_strip_index_with_u16_and_u32() {
    // Columns 0 and 2 (vertices 0..4 and 4..8), with a restart between;
    // column 1 would be drawn without it.
    for format in [IndexFormat::Uint16, IndexFormat::Uint32] {
        let indices: [u32; 9] = [0, 1, 2, 3, u32::MAX, 4, 5, 6, 7];
        let data: Vec<u8> = match format {
            IndexFormat::Uint16 => indices
                .iter()
                .flat_map(|&i| (i as u16).to_le_bytes())
                .collect(),
            IndexFormat::Uint32 => indices.iter().flat_map(|i| i.to_le_bytes()).collect(),
        };
        let mut d = Draw::new(&solid("vec4(1.0)"), vec![positions(&column_vertices())], 9)
            .topology(PrimitiveTopology::TriangleStrip);
        d.primitive.strip_index_format = Some(format);
        d.index = Some((format, data, 0));
        let mut fb = Fb::rgba8(4, 1);
        let report = d.run(&mut fb);
        assert_eq!(report.primitives, 4, "{format:?}");
        assert_eq!(lit_set(&fb), vec![(0, 0), (2, 0)], "{format:?}");
    }
}

#[test]
fn line_strips_restart_too() {
    // Two strips: row 1 and row 3 of an 8x4 target; without the restart a
    // diagonal would join them.
    let (w, h) = (8, 4);
    let pts = [
        ndc(0.5, 1.5, w, h),
        ndc(7.5, 1.5, w, h),
        ndc(0.5, 3.5, w, h),
        ndc(7.5, 3.5, w, h),
    ];
    let data: Vec<u8> = [0u32, 1, u32::MAX, 2, 3]
        .iter()
        .flat_map(|i| i.to_le_bytes())
        .collect();
    let mut d = Draw::new(&solid("vec4(1.0)"), vec![positions(&pts)], 5)
        .topology(PrimitiveTopology::LineStrip);
    d.primitive.strip_index_format = Some(IndexFormat::Uint32);
    d.index = Some((IndexFormat::Uint32, data, 0));
    let mut fb = Fb::rgba8(w, h);
    let report = d.run(&mut fb);
    assert_eq!(report.primitives, 2);
    let set = lit_set(&fb);
    assert!(set.iter().all(|&(_, y)| y == 1 || y == 3), "{set:?}");
    assert!(set.contains(&(0, 1)) && set.contains(&(6, 3)), "{set:?}");
}

#[test]
fn base_vertex_offsets_every_index() {
    // Indices of column 0, shifted to column 3 by base vertex 6.
    let data: Vec<u8> = [0u16, 1, 2, 2, 1, 3]
        .iter()
        .flat_map(|i| i.to_le_bytes())
        .collect();
    let mut d = Draw::new(&solid("vec4(1.0)"), vec![positions(&column_vertices())], 6);
    d.index = Some((IndexFormat::Uint16, data, 6));
    let mut fb = Fb::rgba8(4, 1);
    d.run(&mut fb);
    assert_eq!(lit_set(&fb), vec![(3, 0)]);
}

#[test]
fn strip_triangles_keep_one_winding() {
    // Both triangles of the quad strip face front (odd triangles swap two
    // vertices), so culling removes both or neither.
    for (cull, culled, lit_pixels) in [(Face::Back, 0, 16), (Face::Front, 2, 0)] {
        let mut d = quad_draw(&solid("vec4(1.0)"), 0.0);
        d.primitive.cull_mode = Some(cull);
        let mut fb = Fb::rgba8(4, 4);
        let report = d.run(&mut fb);
        assert_eq!(report.culled, culled, "{cull:?}");
        assert_eq!(lit(&fb), lit_pixels, "{cull:?}");
    }
}

#[test]
fn vertex_and_instance_indices_include_the_base_vertex() {
    // Each vertex carries vertex_index + 100 * instance_index to the
    // fragment shader (flat, from the provoking vertex).
    let src = "
struct Out { @builtin(position) p: vec4<f32>, @location(0) @interpolate(flat) id: u32 }
@vertex fn vs(@location(0) p: vec4<f32>, @builtin(vertex_index) v: u32,
              @builtin(instance_index) i: u32) -> Out {
    return Out(p, v + 100u * i);
}
@fragment fn fs(in: Out) -> @location(0) vec4<f32> { return vec4(f32(in.id) / 255.0); }
";
    let data: Vec<u8> = [0u16, 1, 2, 2, 1, 3]
        .iter()
        .flat_map(|i| i.to_le_bytes())
        .collect();
    let mut d = Draw::new(src, vec![positions(&column_vertices())], 6);
    d.index = Some((IndexFormat::Uint16, data, 2));
    d.instances = 1..2;
    let mut fb = Fb::rgba8(4, 1);
    d.run(&mut fb);
    // Base vertex 2 draws column 1; the provoking vertices are indices
    // 0 + 2 (the first triangle) and 2 + 2 (the second).
    let v = fb.px(1, 0)[0];
    assert!(v == 102 || v == 104, "{v}");
    assert_eq!(lit_set(&fb), vec![(1, 0)]);
}

#[test]
fn instances_read_instance_step_buffers() {
    // One column quad, moved per instance by an instance-rate offset and
    // coloured by a per-instance value.
    let src = "
struct Out { @builtin(position) p: vec4<f32>, @location(0) @interpolate(flat) c: u32 }
@vertex fn vs(@location(0) p: vec4<f32>, @location(1) dx: f32, @location(2) c: u32) -> Out {
    return Out(p + vec4(dx, 0.0, 0.0, 0.0), c);
}
@fragment fn fs(in: Out) -> @location(0) vec4<f32> { return vec4(f32(in.c) / 255.0); }
";
    let col = column_vertices()[..4].to_vec();
    let mut offsets = attribute(1, VertexFormat::Float32, 4, f32_bytes(&[0.0, 1.0, 1.5]));
    offsets.layout.step_mode = VertexStepMode::Instance;
    let mut colors = attribute(
        2,
        VertexFormat::Uint32,
        4,
        [10u32, 20, 30]
            .iter()
            .flat_map(|v| v.to_le_bytes())
            .collect(),
    );
    colors.layout.step_mode = VertexStepMode::Instance;
    let mut d = Draw::new(src, vec![positions(&col), offsets, colors], 4)
        .topology(PrimitiveTopology::TriangleStrip);
    d.instances = 0..3;
    let mut fb = Fb::rgba8(4, 1);
    let report = d.run(&mut fb);
    assert_eq!(report.vertices, 12);
    let row: Vec<u8> = (0..4).map(|x| fb.px(x, 0)[0]).collect();
    assert_eq!(row, vec![10, 0, 20, 30]);
}

// ---------------------------------------------------------------------------
// Vertex formats
// ---------------------------------------------------------------------------

#[test]
fn vertex_formats_reach_the_fragment_shader() {
    let src = "
struct Out {
    @builtin(position) p: vec4<f32>,
    @location(0) c: vec4<f32>,
    @location(1) h: vec2<f32>,
    @location(2) @interpolate(flat) n: u32,
}
@vertex fn vs(@location(0) p: vec4<f32>, @location(1) c: vec4<f32>, @location(2) h: vec2<f32>,
              @location(3) n: u32) -> Out {
    return Out(p, c, h, n);
}
@fragment fn fs(in: Out) -> @location(0) vec4<f32> {
    return vec4(in.c.r, in.h.x, in.h.y, f32(in.n));
}
";
    let n = 4;
    let color = attribute(
        1,
        VertexFormat::Unorm8x4,
        4,
        [51u8, 102, 153, 204].repeat(n),
    );
    // float16 1.5 (0x3e00) and -0.25 (0xb400).
    let half = attribute(
        2,
        VertexFormat::Float16x2,
        4,
        [0x3e00u16, 0xb400]
            .iter()
            .flat_map(|v| v.to_le_bytes())
            .collect::<Vec<u8>>()
            .repeat(n),
    );
    let ints = attribute(
        3,
        VertexFormat::Uint32,
        4,
        [123_456_789u32; 4]
            .iter()
            .flat_map(|v| v.to_le_bytes())
            .collect(),
    );
    let d = Draw::new(src, vec![positions(&quad(0.0)), color, half, ints], 4)
        .topology(PrimitiveTopology::TriangleStrip);
    let mut fb = Fb::color(TextureFormat::Rgba32Float, 2, 2, 1);
    d.run(&mut fb);
    let v = fb.value(0, 1, 1);
    assert!((v[0] - 0.2).abs() < 1e-6, "{v:?}");
    assert_eq!([v[1], v[2]], [1.5, -0.25]);
    assert_eq!(v[3], 123_456_789u32 as f32);
}

// ---------------------------------------------------------------------------
// Depth
// ---------------------------------------------------------------------------

/// Draw a red quad at depth 0.5, then a green one at `z` with `compare`;
/// which colour wins.
fn depth_winner(format: TextureFormat, compare: CompareFunction, z: f32, write: bool) -> (u8, f32) {
    let mut fb = Fb::rgba8(4, 4).with_depth(format, 1.0, 0);
    quad_draw(&solid("vec4(1.0, 0.0, 0.0, 1.0)"), 0.5)
        .depth(format, CompareFunction::Always, true)
        .run(&mut fb);
    quad_draw(&solid("vec4(0.0, 1.0, 0.0, 1.0)"), z)
        .depth(format, compare, write)
        .run(&mut fb);
    (fb.px(2, 2)[1], fb.depth_at(2, 2))
}

#[test]
fn every_depth_compare_function() {
    use CompareFunction::*;
    for (compare, lo, eq, hi) in [
        (Never, false, false, false),
        (Less, true, false, false),
        (Equal, false, true, false),
        (LessEqual, true, true, false),
        (Greater, false, false, true),
        (NotEqual, true, false, true),
        (GreaterEqual, false, true, true),
        (Always, true, true, true),
    ] {
        for (z, want) in [(0.25, lo), (0.5, eq), (0.75, hi)] {
            let (green, depth) = depth_winner(TextureFormat::Depth32Float, compare, z, true);
            assert_eq!(green == 255, want, "{compare:?} at {z}");
            assert_eq!(depth, if want { z } else { 0.5 }, "{compare:?} at {z}");
        }
    }
}

#[test]
fn depth_bias_moves_the_stored_depth() {
    // Vulkan "Depth Bias" for depth32float: r = 2^(e - 23) with e the
    // exponent of the polygon's largest depth (0.5: e = -1), so a constant
    // bias of 1000 adds 1000 * 2^-24; a flat quad has no slope term.
    for (constant, clamp, want) in [
        (0, 0.0, 0.5f32),
        (1000, 0.0, 0.5 + 1000.0 / 16_777_216.0),
        (1000, 1e-5, 0.5 + 1e-5),
        (-1000, 0.0, 0.5 - 1000.0 / 16_777_216.0),
    ] {
        let mut d = quad_draw(&solid("vec4(1.0)"), 0.5).depth(
            TextureFormat::Depth32Float,
            CompareFunction::Always,
            true,
        );
        if let Some(ds) = d.depth_stencil.as_mut() {
            ds.bias = DepthBiasState {
                constant,
                slope_scale: 0.0,
                clamp,
            };
        }
        let mut fb = Fb::rgba8(2, 2).with_depth(TextureFormat::Depth32Float, 1.0, 0);
        d.run(&mut fb);
        assert_eq!(
            fb.depth_at(0, 0),
            want,
            "constant {constant}, clamp {clamp}"
        );
    }
}

#[test]
fn the_viewport_depth_range_maps_depth() {
    // z = 0.5 with depth range [0.25, 0.75] lands at 0.5; z = 0 at 0.25.
    for (z, want) in [(0.5f32, 0.5f32), (0.0, 0.25), (1.0, 0.75)] {
        let mut d = quad_draw(&solid("vec4(1.0)"), z).depth(
            TextureFormat::Depth32Float,
            CompareFunction::Always,
            true,
        );
        d.pass.viewport = Some(wgsim_runtime::raster::viewport::Viewport {
            min_depth: 0.25,
            max_depth: 0.75,
            ..wgsim_runtime::raster::viewport::Viewport::covering(2, 2)
        });
        let mut fb = Fb::rgba8(2, 2).with_depth(TextureFormat::Depth32Float, 1.0, 0);
        d.run(&mut fb);
        assert_eq!(fb.depth_at(0, 0), want, "z = {z}");
    }
}

#[test]
fn depth_write_off_keeps_the_depth() {
    let (green, depth) = depth_winner(
        TextureFormat::Depth32Float,
        CompareFunction::Less,
        0.25,
        false,
    );
    assert_eq!((green, depth), (255, 0.5));
}

#[test]
fn depth16unorm_quantises_depth() {
    // 0.5 and 0.5 + 1/4 of a depth16 step round to the same depth16 code,
    // so `equal` passes in depth16unorm but not in depth32float.
    let z = 0.5 + 1.0 / 65535.0 / 4.0;
    assert_eq!(
        depth_winner(TextureFormat::Depth16Unorm, CompareFunction::Equal, z, true).0,
        255
    );
    assert_eq!(
        depth_winner(TextureFormat::Depth32Float, CompareFunction::Equal, z, true).0,
        0
    );
    let (_, stored) = depth_winner(
        TextureFormat::Depth16Unorm,
        CompareFunction::Always,
        0.3,
        true,
    );
    let code = (0.3f64 * 65535.0).round();
    assert!((stored as f64 - code / 65535.0).abs() < 1e-7, "{stored}");
}

// ---------------------------------------------------------------------------
// Stencil
// ---------------------------------------------------------------------------

fn stencil_face(compare: CompareFunction, pass: StencilOperation) -> StencilFaceState {
    StencilFaceState {
        compare,
        fail_op: StencilOperation::Keep,
        depth_fail_op: StencilOperation::Keep,
        pass_op: pass,
    }
}

fn stencil_draw(
    src: &str,
    front: StencilFaceState,
    back: StencilFaceState,
    masks: (u32, u32),
) -> Draw {
    let mut d = quad_draw(src, 0.5);
    d.depth_stencil = Some(DepthStencilState {
        format: TextureFormat::Depth24PlusStencil8,
        depth_write_enabled: Some(false),
        depth_compare: Some(CompareFunction::Always),
        stencil: StencilState {
            front,
            back,
            read_mask: masks.0,
            write_mask: masks.1,
        },
        bias: DepthBiasState::default(),
    });
    d
}

#[test]
fn stencil_operations_with_masks() {
    use StencilOperation::*;
    let src = solid("vec4(1.0)");
    let always = |op| stencil_face(CompareFunction::Always, op);
    // (initial, op, reference, write mask, expected)
    for (initial, op, reference, write_mask, want) in [
        (0x00u32, Replace, 0x5a, 0xff, 0x5a),
        (0x00, Replace, 0x5a, 0x0f, 0x0a),
        (0xfe, IncrementClamp, 0, 0xff, 0xff),
        (0xff, IncrementClamp, 0, 0xff, 0xff),
        (0xff, IncrementWrap, 0, 0xff, 0x00),
        (0x00, DecrementClamp, 0, 0xff, 0x00),
        (0x00, DecrementWrap, 0, 0xff, 0xff),
        (0x0f, Invert, 0, 0xff, 0xf0),
        (0x0f, Invert, 0, 0x3c, 0x33),
        (0x77, Zero, 0, 0xff, 0x00),
        (0x77, Keep, 0, 0xff, 0x77),
    ] {
        let mut d = stencil_draw(&src, always(op), always(op), (0xff, write_mask));
        d.pass.stencil_reference = reference;
        let mut fb = Fb::rgba8(2, 2).with_depth(TextureFormat::Depth24PlusStencil8, 1.0, initial);
        d.run(&mut fb);
        assert_eq!(
            fb.stencil(1, 1) as u32,
            want,
            "{op:?} from {initial:#x} ref {reference:#x} mask {write_mask:#x}"
        );
    }
    // The read mask applies to both sides of the test: (3 & 1) == (1 & 1).
    let mut d = stencil_draw(
        &src,
        stencil_face(CompareFunction::Equal, Keep),
        stencil_face(CompareFunction::Equal, Keep),
        (0x01, 0xff),
    );
    d.pass.stencil_reference = 1;
    let mut fb = Fb::rgba8(2, 2).with_depth(TextureFormat::Depth24PlusStencil8, 1.0, 3);
    let report = d.run(&mut fb);
    assert_eq!(fb.px(0, 0)[0], 255);
    assert_eq!(report.stencil_rejected, 0);
    d.depth_stencil.as_mut().unwrap().stencil.read_mask = 0x02;
    let mut fb = Fb::rgba8(2, 2).with_depth(TextureFormat::Depth24PlusStencil8, 1.0, 3);
    let report = d.run(&mut fb);
    assert_eq!(fb.px(0, 0)[0], 0);
    assert_eq!(report.stencil_rejected, 4);
}

#[test]
fn stencil_depth_fail_and_fail_ops() {
    use StencilOperation::*;
    // A quad at 0.5 behind depth 0.25: depth fails, so `depth_fail` applies.
    let face = StencilFaceState {
        compare: CompareFunction::Always,
        fail_op: Zero,
        depth_fail_op: IncrementClamp,
        pass_op: Invert,
    };
    let mut d = stencil_draw(&solid("vec4(1.0)"), face, face, (0xff, 0xff));
    d.depth_stencil.as_mut().unwrap().depth_compare = Some(CompareFunction::Less);
    let mut fb = Fb::rgba8(2, 2).with_depth(TextureFormat::Depth24PlusStencil8, 0.25, 4);
    let report = d.run(&mut fb);
    assert_eq!(fb.stencil(0, 0), 5);
    assert_eq!(report.depth_rejected, 4);
    assert_eq!(fb.px(0, 0)[0], 0);
    // A failing stencil test applies `fail` and skips the depth test.
    let face = StencilFaceState {
        compare: CompareFunction::Never,
        ..face
    };
    let mut d = stencil_draw(&solid("vec4(1.0)"), face, face, (0xff, 0xff));
    d.depth_stencil.as_mut().unwrap().depth_compare = Some(CompareFunction::Less);
    let mut fb = Fb::rgba8(2, 2).with_depth(TextureFormat::Depth24PlusStencil8, 0.25, 4);
    let report = d.run(&mut fb);
    assert_eq!(fb.stencil(0, 0), 0);
    assert_eq!((report.stencil_rejected, report.depth_rejected), (4, 0));
}

#[test]
fn stencil_state_is_chosen_by_facing() {
    use StencilOperation::*;
    // Left half counter-clockwise (front), right half clockwise (back).
    let tris = [
        [-1.0, -1.0, 0.0, 1.0],
        [0.0, -1.0, 0.0, 1.0],
        [-1.0, 3.0, 0.0, 1.0],
        [0.0, -1.0, 0.0, 1.0],
        [0.0, 3.0, 0.0, 1.0],
        [1.0, -1.0, 0.0, 1.0],
    ];
    let mut d = stencil_draw(
        &solid("vec4(1.0)"),
        stencil_face(CompareFunction::Always, Replace),
        stencil_face(CompareFunction::Always, Invert),
        (0xff, 0xff),
    );
    d.buffers = vec![positions(&tris)];
    d.primitive.topology = PrimitiveTopology::TriangleList;
    d.vertices = 0..6;
    d.pass.stencil_reference = 7;
    let mut fb = Fb::rgba8(4, 2).with_depth(TextureFormat::Depth24PlusStencil8, 1.0, 0x0f);
    d.run(&mut fb);
    assert_eq!(fb.stencil(0, 1), 7);
    assert_eq!(fb.stencil(3, 1), 0xf0);
}

// ---------------------------------------------------------------------------
// Blending, write masks, several targets
// ---------------------------------------------------------------------------

const SRC: [f64; 4] = [0.8, 0.4, 0.2, 0.6];
const DST: [u8; 4] = [51, 153, 204, 102];
const CONSTANT: [f64; 4] = [0.25, 0.5, 0.75, 0.125];

/// WebGPU's blend factor `f` for component `i`.
fn factor(f: BlendFactor, i: usize, s: [f64; 4], d: [f64; 4], c: [f64; 4]) -> f64 {
    use BlendFactor::*;
    match f {
        Zero => 0.0,
        One => 1.0,
        Src => s[i],
        OneMinusSrc => 1.0 - s[i],
        SrcAlpha => s[3],
        OneMinusSrcAlpha => 1.0 - s[3],
        Dst => d[i],
        OneMinusDst => 1.0 - d[i],
        DstAlpha => d[3],
        OneMinusDstAlpha => 1.0 - d[3],
        SrcAlphaSaturated => {
            if i == 3 {
                1.0
            } else {
                s[3].min(1.0 - d[3])
            }
        }
        Constant => c[i],
        OneMinusConstant => 1.0 - c[i],
        other => unreachable!("{other:?}"),
    }
}

fn blend_expected(src_f: BlendFactor, dst_f: BlendFactor, op: BlendOperation) -> [f64; 4] {
    let d = DST.map(|v| v as f64 / 255.0);
    std::array::from_fn(|i| {
        let (s, dv) = (SRC[i], d[i]);
        let fs = factor(src_f, i, SRC, d, CONSTANT);
        let fd = factor(dst_f, i, SRC, d, CONSTANT);
        let v = match op {
            BlendOperation::Add => s * fs + dv * fd,
            BlendOperation::Subtract => s * fs - dv * fd,
            BlendOperation::ReverseSubtract => dv * fd - s * fs,
            BlendOperation::Min => s.min(dv),
            BlendOperation::Max => s.max(dv),
        };
        v.clamp(0.0, 1.0)
    })
}

#[test]
fn every_blend_factor_and_operation() {
    use BlendFactor::*;
    let factors = [
        Zero,
        One,
        Src,
        OneMinusSrc,
        SrcAlpha,
        OneMinusSrcAlpha,
        Dst,
        OneMinusDst,
        DstAlpha,
        OneMinusDstAlpha,
        SrcAlphaSaturated,
        Constant,
        OneMinusConstant,
    ];
    let ops = [
        BlendOperation::Add,
        BlendOperation::Subtract,
        BlendOperation::ReverseSubtract,
        BlendOperation::Min,
        BlendOperation::Max,
    ];
    let src = solid(&format!(
        "vec4({}, {}, {}, {})",
        SRC[0], SRC[1], SRC[2], SRC[3]
    ));
    let mut d = quad_draw(&src, 0.0);
    d.pass.blend_constant = CONSTANT;
    let mut cases = Vec::new();
    for &f in &factors {
        cases.push((f, One, BlendOperation::Add));
        cases.push((One, f, BlendOperation::Add));
    }
    for &op in &ops {
        cases.push((SrcAlpha, OneMinusSrcAlpha, op));
    }
    for (sf, df, op) in cases {
        let component = BlendComponent {
            src_factor: sf,
            dst_factor: df,
            operation: op,
        };
        d.blend = Some(BlendState {
            color: component,
            alpha: component,
        });
        let mut fb = Fb::rgba8(2, 2);
        fb.colors[0].clear(DST.map(|v| v as f64 / 255.0));
        let report = d.run(&mut fb);
        assert!(report.stages.blending);
        let want = blend_expected(sf, df, op);
        let got = fb.px(1, 1);
        for c in 0..4 {
            let w = want[c] * 255.0;
            assert!(
                (got[c] as f64 - w).abs() <= 0.5 + 1e-3,
                "{sf:?} {df:?} {op:?} channel {c}: got {got:?}, want {want:?}"
            );
        }
    }
}

#[test]
fn srgb_targets_blend_in_linear_space() {
    // dst linear 0.2, src 0.8 with alpha 0.5: linear 0.5, stored sRGB-encoded.
    let mut d = quad_draw(&solid("vec4(0.8, 0.8, 0.8, 0.5)"), 0.0);
    d.blend = Some(BlendState::ALPHA_BLENDING);
    let mut fb = Fb::color(TextureFormat::Rgba8UnormSrgb, 2, 2, 1);
    fb.colors[0].clear([0.2, 0.2, 0.2, 1.0]);
    d.run(&mut fb);
    // The stored dst is the sRGB byte of 0.2 (124), decoded again.
    let dst = srgb_to_linear(124.0 / 255.0);
    let linear = 0.8 * 0.5 + dst * 0.5;
    let want = (linear_to_srgb(linear) * 255.0).round() as u8;
    let got = fb.px(0, 0)[0];
    assert!(got.abs_diff(want) <= 1, "{got} vs {want}");
    assert!((186..=190).contains(&got), "{got}");
}

/// The sRGB transfer functions (IEC 61966-2-1).
fn srgb_to_linear(c: f64) -> f64 {
    if c <= 0.04045 {
        c / 12.92
    } else {
        ((c + 0.055) / 1.055).powf(2.4)
    }
}

fn linear_to_srgb(c: f64) -> f64 {
    if c <= 0.0031308 {
        c * 12.92
    } else {
        1.055 * c.powf(1.0 / 2.4) - 0.055
    }
}

#[test]
fn integer_targets_store_the_shader_s_integers() {
    let src = format!(
        "{VS}\n@fragment fn fs() -> @location(0) vec4<u32> {{ return vec4(7u, 200u, 300u, 65535u); }}"
    );
    let mut fb = Fb::color(TextureFormat::Rgba16Uint, 2, 2, 1);
    quad_draw(&src, 0.0).run(&mut fb);
    assert_eq!(fb.value(0, 1, 1), [7.0, 200.0, 300.0, 65535.0]);
}

#[test]
fn write_masks_keep_unwritten_channels() {
    let mut d = quad_draw(&solid("vec4(1.0)"), 0.0);
    for (mask, want) in [
        (ColorWrites::RED, [255, 20, 30, 40]),
        (ColorWrites::GREEN | ColorWrites::ALPHA, [10, 255, 30, 255]),
        (ColorWrites::empty(), [10, 20, 30, 40]),
    ] {
        d.write_mask = mask;
        let mut fb = Fb::rgba8(2, 2);
        fb.colors[0].clear([10.0, 20.0, 30.0, 40.0].map(|v| v / 255.0));
        d.run(&mut fb);
        assert_eq!(fb.px(0, 0), want, "{mask:?}");
    }
}

#[test]
fn several_colour_targets_of_different_formats() {
    let src = format!(
        "{VS}
struct Out {{ @location(0) a: vec4<f32>, @location(1) b: vec4<f32>, @location(2) c: vec4<f32> }}
@fragment fn fs() -> Out {{
    return Out(vec4(1.0, 0.5, 0.0, 1.0), vec4(3.25, 9.0, 9.0, 9.0), vec4(-2.5, 0.125, 65504.0, 1.0));
}}
"
    );
    let mut fb = Fb::rgba8(2, 2);
    fb.colors
        .push(ColorAttachment::new(TextureFormat::R32Float, 2, 2, 1).unwrap());
    fb.colors
        .push(ColorAttachment::new(TextureFormat::Rgba16Float, 2, 2, 1).unwrap());
    quad_draw(&src, 0.0).run(&mut fb);
    assert_eq!(fb.px(0, 0), [255, 128, 0, 255]);
    assert_eq!(fb.value(1, 1, 1)[0], 3.25);
    assert_eq!(fb.value(2, 1, 0), [-2.5, 0.125, 65504.0, 1.0]);
}

// ---------------------------------------------------------------------------
// Interpolation
// ---------------------------------------------------------------------------

#[test]
fn perspective_linear_and_flat_interpolation_at_pixel_centres() {
    // A band whose left edge has w = 1 and right edge w = 2, with u = 0 on
    // the left and 1 on the right; `flat` is taken from each triangle's
    // first (provoking) vertex.
    let src = "
struct Out {
    @builtin(position) p: vec4<f32>,
    @location(0) u: f32,
    @location(1) @interpolate(linear) l: f32,
    @location(2) @interpolate(flat) f: f32,
}
@vertex fn vs(@location(0) p: vec4<f32>, @location(1) a: vec2<f32>) -> Out {
    return Out(p, a.x, a.x, a.y);
}
@fragment fn fs(in: Out) -> @location(0) vec4<f32> { return vec4(in.u, in.l, in.f, 0.0); }
";
    let (w0, w1) = (1.0f32, 2.0f32);
    let pos = [
        [-w0, -w0, 0.0, w0],
        [w1, -w1, 0.0, w1],
        [-w0, w0, 0.0, w0],
        [-w0, w0, 0.0, w0],
        [w1, -w1, 0.0, w1],
        [w1, w1, 0.0, w1],
    ];
    let attrs = f32_bytes(&[0.0, 3.0, 1.0, 5.0, 0.0, 5.0, 0.0, 7.0, 1.0, 7.0, 1.0, 7.0]);
    let d = Draw::new(
        src,
        vec![
            positions(&pos),
            attribute(1, VertexFormat::Float32x2, 8, attrs),
        ],
        6,
    );
    let (w, h) = (16, 4);
    let mut fb = Fb::color(TextureFormat::Rgba32Float, w, h, 1);
    d.run(&mut fb);
    for y in 0..h {
        for x in 0..w {
            let a = (x as f64 + 0.5) / w as f64;
            let persp = (a / w1 as f64) / ((1.0 - a) / w0 as f64 + a / w1 as f64);
            let v = fb.value(0, x, y);
            assert!(
                (v[0] as f64 - persp).abs() < 1e-5,
                "({x}, {y}) {v:?} {persp}"
            );
            assert!((v[1] as f64 - a).abs() < 1e-5, "({x}, {y}) {v:?} {a}");
            // Pixel centres below the diagonal from the top left to the
            // bottom right belong to the first triangle.
            let first = (x as f64 + 0.5) / (w as f64) < (y as f64 + 0.5) / h as f64;
            assert_eq!(v[2], if first { 3.0 } else { 7.0 }, "({x}, {y})");
        }
    }
}

#[test]
fn centroid_and_sample_interpolation_with_4x_msaa() {
    // u = window x over a rectangle covering x in [0, 2.5): pixel 2 is half
    // covered (samples 0 and 2, at x offsets 0.375 and 0.125).
    let varyings = "
struct Out {
    @builtin(position) p: vec4<f32>,
    @location(0) u: f32,
    @location(1) @interpolate(perspective, centroid) c: f32,
    @location(2) @interpolate(perspective, sample) s: f32,
}
@vertex fn vs(@location(0) p: vec4<f32>) -> Out {
    let u = (p.x + 1.0) * 2.0;
    return Out(p, u, u, u);
}";
    let right = 2.5 / 2.0 - 1.0;
    let rect = [
        [-1.0, -1.0, 0.0, 1.0],
        [right, -1.0, 0.0, 1.0],
        [-1.0, 1.0, 0.0, 1.0],
        [right, 1.0, 0.0, 1.0],
    ];
    let locations = standard_locations(4).unwrap();
    let covered = |s: u32| 2.0 + locations[s as usize][0] < 2.5;
    // Centre and centroid: one invocation for the pixel.
    let src = format!(
        "{varyings}\n@fragment fn fs(in: Out) -> @location(0) vec4<f32> {{ return vec4(in.u, in.c, 0.0, 0.0); }}"
    );
    let d = Draw::new(&src, vec![positions(&rect)], 4).topology(PrimitiveTopology::TriangleStrip);
    let mut fb = Fb::color(TextureFormat::Rgba32Float, 4, 1, 4);
    let report = d.run(&mut fb);
    assert!(!report.stages.per_sample_shading);
    for s in 0..4 {
        let v = fb.colors[0].decode_texel(2, 0, s).unwrap();
        if covered(s) {
            // The centre even though it is not covered; the centroid inside
            // the covered half.
            assert_eq!(v[0], 2.5, "sample {s} {v:?}");
            assert!(v[1] >= 2.0 && v[1] < 2.5, "sample {s} {v:?}");
        } else {
            assert_eq!(v, [0.0; 4], "sample {s}");
        }
    }
    // Sample interpolation: one invocation a covered sample, at its location.
    let src = format!(
        "{varyings}\n@fragment fn fs(in: Out) -> @location(0) vec4<f32> {{ return vec4(in.s); }}"
    );
    let d = Draw::new(&src, vec![positions(&rect)], 4).topology(PrimitiveTopology::TriangleStrip);
    let mut fb = Fb::color(TextureFormat::Rgba32Float, 4, 1, 4);
    let report = d.run(&mut fb);
    assert!(report.stages.per_sample_shading);
    for s in 0..4 {
        let v = fb.colors[0].decode_texel(2, 0, s).unwrap()[0];
        let want = if covered(s) {
            2.0 + locations[s as usize][0]
        } else {
            0.0
        };
        assert!((v - want).abs() < 1e-5, "sample {s}: {v}, want {want}");
    }
}

// ---------------------------------------------------------------------------
// Multisampling
// ---------------------------------------------------------------------------

/// A white rectangle over x in [0, 2.5) of a 4x1 4x target, resolved.
fn half_covered(fs_body: &str, mask: u64, a2c: bool) -> (u8, DrawReport) {
    let src = format!("{VS}\n{fs_body}\n");
    let right = 2.5 / 2.0 - 1.0;
    let rect = [
        [-1.0, -1.0, 0.0, 1.0],
        [right, -1.0, 0.0, 1.0],
        [-1.0, 1.0, 0.0, 1.0],
        [right, 1.0, 0.0, 1.0],
    ];
    let mut d =
        Draw::new(&src, vec![positions(&rect)], 4).topology(PrimitiveTopology::TriangleStrip);
    d.mask = mask;
    d.alpha_to_coverage = a2c;
    let mut fb = Fb::color(TextureFormat::Rgba8Unorm, 4, 1, 4);
    let report = d.run(&mut fb);
    let resolved = fb.colors[0].resolve().unwrap();
    (resolved.texel(2, 0, 0).unwrap()[0], report)
}

#[test]
fn msaa_resolves_partial_coverage_sample_masks_and_alpha_to_coverage() {
    let white = "@fragment fn fs() -> @location(0) vec4<f32> { return vec4(1.0); }";
    let (v, report) = half_covered(white, !0, false);
    assert!((127..=128).contains(&v), "{v}");
    assert!(report.stages.multisample && !report.stages.per_sample_shading);
    // The pipeline mask removes sample 0 (one of the two covered ones).
    let (v, _) = half_covered(white, !1, false);
    assert!((63..=64).contains(&v), "{v}");
    // The shader's mask keeps sample 2 only.
    let masked = "
struct Out { @location(0) c: vec4<f32>, @builtin(sample_mask) m: u32 }
@fragment fn fs() -> Out { return Out(vec4(1.0), 4u); }";
    let (v, _) = half_covered(masked, !0, false);
    assert!((63..=64).contains(&v), "{v}");
    // Alpha to coverage with alpha 0.5 on a fully covered pixel keeps two
    // of four samples.
    let half = "@fragment fn fs() -> @location(0) vec4<f32> { return vec4(1.0, 1.0, 1.0, 0.5); }";
    let src = format!("{VS}\n{half}\n");
    let mut d = quad_draw(&src, 0.0);
    d.alpha_to_coverage = true;
    let mut fb = Fb::color(TextureFormat::Rgba8Unorm, 2, 2, 4);
    d.run(&mut fb);
    let r = fb.colors[0].resolve().unwrap();
    let v = r.texel(0, 0, 0).unwrap()[0];
    assert!((127..=128).contains(&v), "{v}");
}

// ---------------------------------------------------------------------------
// Derivatives, helpers, early tests
// ---------------------------------------------------------------------------

#[test]
fn derivatives_of_positions_varyings_and_non_linear_values() {
    let src = "
struct Out { @builtin(position) p: vec4<f32>, @location(0) v: f32 }
@vertex fn vs(@location(0) p: vec4<f32>) -> Out { return Out(p, 3.0 * p.y); }
@fragment fn fs(in: Out) -> @location(0) vec4<f32> {
    let f = in.p.x * in.p.y;
    return vec4(dpdx(in.p.x), dpdy(in.v), dpdxFine(f), dpdxCoarse(f));
}
";
    let (w, h) = (8, 8);
    let mut fb = Fb::color(TextureFormat::Rgba32Float, w, h, 1);
    let report = quad_draw(src, 0.0).run(&mut fb);
    assert!(report.stages.helper_lanes);
    for y in 0..h {
        for x in 0..w {
            let v = fb.value(0, x, y);
            assert_eq!(v[0], 1.0, "({x}, {y})");
            assert!((v[1] - (-6.0 / h as f32)).abs() < 1e-5, "({x}, {y}) {v:?}");
            // d(x * y)/dx = y: the pixel's own row for fine, one row of the
            // quad for both rows for coarse.
            assert_eq!(v[2], y as f32 + 0.5, "({x}, {y})");
            let quad_rows = [(y & !1) as f32 + 0.5, (y | 1) as f32 + 0.5];
            assert!(quad_rows.contains(&v[3]), "({x}, {y}) {v:?}");
            let other = fb.value(0, x, y ^ 1);
            assert_eq!(v[3], other[3], "({x}, {y}) coarse differs within the quad");
        }
    }
}

#[test]
fn helper_lanes_only_when_the_shader_uses_derivatives() {
    let tri = [
        [-1.0, -1.0, 0.0, 1.0],
        [1.0, -1.0, 0.0, 1.0],
        [-1.0, 1.0, 0.0, 1.0],
    ];
    let with = format!(
        "{VS}\n@fragment fn fs(@builtin(position) p: vec4<f32>) -> @location(0) vec4<f32> {{ return vec4(fwidth(p.x)); }}"
    );
    let mut fb = Fb::rgba8(9, 9);
    let report = Draw::new(&with, vec![positions(&tri)], 3).run(&mut fb);
    assert!(report.helper_lanes > 0 && report.stages.helper_lanes);
    let mut fb = Fb::rgba8(9, 9);
    let report = Draw::new(&solid("vec4(1.0)"), vec![positions(&tri)], 3).run(&mut fb);
    assert_eq!(report.helper_lanes, 0);
    assert!(!report.stages.helper_lanes);
    assert!(report.idle_quad_lanes > 0);
}

#[test]
fn early_depth_skips_occluded_fragments_unless_the_shader_discards() {
    let occluded = |src: &str| {
        let mut fb = Fb::rgba8(4, 4).with_depth(TextureFormat::Depth32Float, 1.0, 0);
        quad_draw(&solid("vec4(1.0)"), 0.2)
            .depth(TextureFormat::Depth32Float, CompareFunction::Less, true)
            .run(&mut fb);
        quad_draw(src, 0.5)
            .depth(TextureFormat::Depth32Float, CompareFunction::Less, true)
            .run(&mut fb)
    };
    let report = occluded(&solid("vec4(0.0)"));
    assert!(report.stages.early_tests);
    assert_eq!(report.fragments, 0);
    assert_eq!(report.depth_rejected, 16);
    let discarding = format!(
        "{VS}\n@fragment fn fs(@builtin(position) p: vec4<f32>) -> @location(0) vec4<f32> {{
    if p.x < 0.0 {{ discard; }}
    return vec4(0.0);
}}"
    );
    let report = occluded(&discarding);
    assert!(!report.stages.early_tests);
    assert_eq!(report.fragments, 16);
    assert_eq!(report.discarded, 0);
    assert_eq!(report.depth_rejected, 16);
}

// ---------------------------------------------------------------------------
// Only the stages the draw needs
// ---------------------------------------------------------------------------

#[test]
fn only_the_stages_the_draw_calls_for_run() {
    // No depth attachment, no blending, no derivatives.
    let mut fb = Fb::rgba8(4, 4);
    let r = quad_draw(&solid("vec4(1.0)"), 0.0).run(&mut fb);
    assert_eq!(
        r.stages,
        wgsim_runtime::render::StagesRun {
            fragment_shader: true,
            ..Default::default()
        }
    );
    // A depth attachment with a test that can fail.
    let mut fb = Fb::rgba8(4, 4).with_depth(TextureFormat::Depth32Float, 1.0, 0);
    let r = quad_draw(&solid("vec4(1.0)"), 0.0)
        .depth(TextureFormat::Depth32Float, CompareFunction::Less, true)
        .run(&mut fb);
    assert!(r.stages.depth && !r.stages.stencil && !r.stages.blending);
    assert!(r.stages.early_tests);
    // An `always` test without writes does nothing: no depth work.
    let mut fb = Fb::rgba8(4, 4).with_depth(TextureFormat::Depth24PlusStencil8, 1.0, 0);
    let r = quad_draw(&solid("vec4(1.0)"), 0.0)
        .depth(
            TextureFormat::Depth24PlusStencil8,
            CompareFunction::Always,
            false,
        )
        .run(&mut fb);
    assert!(!r.stages.depth && !r.stages.stencil && !r.stages.early_tests);
    assert_eq!(fb.depth_at(0, 0), 1.0);
    // A stencil state that can change values runs the stencil stage.
    let replace = stencil_face(CompareFunction::Always, StencilOperation::Replace);
    let r = stencil_draw(&solid("vec4(1.0)"), replace, replace, (0xff, 0xff)).run(&mut fb);
    assert!(r.stages.stencil && !r.stages.depth);
    // A depth-only pipeline has no fragment stage.
    let mut d = quad_draw(VS, 0.3).depth(TextureFormat::Depth32Float, CompareFunction::Less, true);
    d.fs = None;
    let mut fb = Fb {
        colors: Vec::new(),
        depth: Some({
            let mut a = DepthStencilAttachment::new(TextureFormat::Depth32Float, 4, 4, 1).unwrap();
            a.clear(1.0, 0).unwrap();
            a
        }),
    };
    let r = d.run(&mut fb);
    assert!(!r.stages.fragment_shader && r.stages.depth);
    assert_eq!(r.fragments, 0);
    assert!((fb.depth_at(1, 1) - 0.3).abs() < 1e-7);
    // Per-sample shading only when the shader reads sample_index.
    let by_sample = format!(
        "{VS}\n@fragment fn fs(@builtin(sample_index) i: u32) -> @location(0) vec4<f32> {{ return vec4(f32(i) / 3.0); }}"
    );
    let mut fb = Fb::color(TextureFormat::Rgba8Unorm, 2, 2, 4);
    let r = quad_draw(&by_sample, 0.0).run(&mut fb);
    assert!(r.stages.multisample && r.stages.per_sample_shading);
    assert_eq!(r.fragments, 16);
    for s in 0..4 {
        assert_eq!(fb.colors[0].texel(1, 1, s).unwrap()[0], (s * 85) as u8);
    }
    // Without it, one invocation a pixel and triangle: the two pixels on
    // the quad's diagonal are shaded once by each triangle.
    let mut fb = Fb::color(TextureFormat::Rgba8Unorm, 2, 2, 4);
    let r = quad_draw(&solid("vec4(1.0)"), 0.0).run(&mut fb);
    assert!(r.stages.multisample && !r.stages.per_sample_shading);
    assert_eq!(r.fragments, 6);
}

// ---------------------------------------------------------------------------
// Textures and render to texture, through scenes
// ---------------------------------------------------------------------------

/// Render a scene whose draws use `shader` (the file `shader.wgsl`); the
/// RGBA8 bytes of target `out`.
fn scene_target(test: &str, scene: &str, shader: &str, out: &str) -> (u32, Vec<u8>) {
    let dir = Path::new(env!("CARGO_TARGET_TMPDIR"))
        .join("pipeline")
        .join(test);
    std::fs::create_dir_all(&dir).unwrap();
    std::fs::write(dir.join("shader.wgsl"), shader).unwrap();
    let options = SceneOptions {
        render: RenderOptions {
            parallel: false,
            ..RenderOptions::default()
        },
        ..SceneOptions::default()
    };
    let s = Scene::from_text("scene.toml", scene, &dir, &options).unwrap_or_else(|e| panic!("{e}"));
    let rendered = s.render(&options).unwrap_or_else(|e| panic!("{e}"));
    match &rendered.targets[out] {
        TargetImage::Color(c) => (c.width(), c.to_rgba8()),
        TargetImage::Depth(_) => panic!("{out} is a depth target"),
    }
}

/// A one-pass scene of `w` x `h` drawing a full-target triangle with
/// `bind` into `color` (rgba8unorm).
fn sampling_scene(resources: &str, bind: &str, w: u32, h: u32) -> String {
    format!(
        "size = [{w}, {h}]
{resources}
[targets.color]
format = \"rgba8unorm\"

[[pass]]
color = [{{ target = \"color\", clear = [0, 0, 0, 0] }}]

[[pass.draw]]
shader = \"shader.wgsl\"
bind = {{ {bind} }}
"
    )
}

/// A full-target triangle (3 vertices, no buffers) and `fs`.
fn screen_shader(decls: &str, fs_body: &str) -> String {
    format!(
        "{decls}
@vertex fn vs(@builtin(vertex_index) i: u32) -> @builtin(position) vec4<f32> {{
    let p = vec2(f32(i & 1u) * 4.0 - 1.0, f32(i >> 1u) * 4.0 - 1.0);
    return vec4(p, 0.0, 1.0);
}}
@fragment fn fs(@builtin(position) pos: vec4<f32>) -> @location(0) vec4<f32> {{
{fs_body}
}}
"
    )
}

/// Red texels where `(x + y)` is even, blue where odd (4x4, one texel a cell).
const CHECKER: &str = "[textures.tex]
kind = \"checker\"
size = [4, 4]
cells = 4
colors = [[1, 0, 0, 1], [0, 0, 1, 1]]
";

#[test]
fn nearest_and_linear_sampling_and_address_modes() {
    // Pixel x of a 6x1 target samples at u[x], v = 0.125 (row 0).
    let decls = "@group(0) @binding(0) var tex: texture_2d<f32>;
@group(0) @binding(1) var near: sampler;
@group(0) @binding(2) var lin: sampler;
@group(0) @binding(3) var clamp: sampler;
@group(0) @binding(4) var mirror: sampler;";
    let body = "    let u = array(0.3, 0.3, 1.3, 1.3, 1.3, -0.2)[u32(pos.x)];
    let uv = vec2(u, 0.125);
    switch u32(pos.x) {
        case 0u, 2u: { return textureSample(tex, near, uv); }
        case 1u: { return textureSample(tex, lin, uv); }
        case 3u: { return textureSample(tex, clamp, uv); }
        default: { return textureSample(tex, mirror, uv); }
    }";
    let resources = format!(
        "{CHECKER}
[samplers.near]
filter = \"nearest\"
address = \"repeat\"
[samplers.lin]
filter = \"linear\"
[samplers.clamp]
filter = \"nearest\"
address = \"clamp-to-edge\"
[samplers.mirror]
filter = \"nearest\"
address = \"mirror-repeat\"
"
    );
    let bind = "\"0:0\" = \"tex\", \"0:1\" = \"near\", \"0:2\" = \"lin\", \"0:3\" = \"clamp\", \"0:4\" = \"mirror\"";
    let (_, px) = scene_target(
        "sampling",
        &sampling_scene(&resources, bind, 6, 1),
        &screen_shader(decls, body),
        "color",
    );
    let rgba = |x: usize| &px[x * 4..x * 4 + 4];
    // Texel of u with repeat: floor(fract(u) * 4); row 0: even red, odd blue.
    let red = [255, 0, 0, 255];
    let blue = [0, 0, 255, 255];
    assert_eq!(rgba(0), blue, "nearest 0.3 -> texel 1");
    // Linear at u = 0.3: between texels 0 and 1 with weight 0.3 * 4 - 0.5 =
    // 0.7 on texel 1 (blue).
    let l = rgba(1);
    assert!((l[0] as f64 - 0.3 * 255.0).abs() <= 1.0, "{l:?}");
    assert!((l[2] as f64 - 0.7 * 255.0).abs() <= 1.0, "{l:?}");
    assert_eq!(rgba(2), blue, "repeat 1.3 -> texel 1");
    assert_eq!(rgba(3), blue, "clamp 1.3 -> texel 3");
    // Mirror-repeat: 1.3 mirrors to 0.7 (texel 2, red); -0.2 to 0.2 (texel 0).
    assert_eq!(rgba(4), red, "mirror 1.3 -> texel 2");
    assert_eq!(rgba(5), red, "mirror -0.2 -> texel 0");
}

#[test]
fn texture_load_reads_exact_texels() {
    let decls = "@group(0) @binding(0) var tex: texture_2d<f32>;";
    let body = "    return textureLoad(tex, vec2<i32>(pos.xy), 0);";
    let (_, px) = scene_target(
        "load",
        &sampling_scene(CHECKER, "\"0:0\" = \"tex\"", 4, 4),
        &screen_shader(decls, body),
        "color",
    );
    for y in 0..4 {
        for x in 0..4 {
            let want = if (x + y) % 2 == 0 {
                [255, 0, 0, 255]
            } else {
                [0, 0, 255, 255]
            };
            let i = (y * 4 + x) * 4;
            assert_eq!(px[i..i + 4], want, "({x}, {y})");
        }
    }
}

#[test]
fn mip_levels_are_selected_from_derivatives() {
    // A 16x16 checker of one-texel cells: level 0 alternates red and blue,
    // every further level is their average. Over a 16-pixel target, uv
    // spanning the texture once selects level 0; spanning it 4 times,
    // level 2 (4 texels a pixel).
    let resources = "[textures.tex]
kind = \"checker\"
size = [16, 16]
cells = 16
colors = [[1, 0, 0, 1], [0, 0, 1, 1]]
mips = true
[samplers.s]
filter = \"nearest\"
mipmap-filter = \"nearest\"
";
    let decls = "@group(0) @binding(0) var tex: texture_2d<f32>;
@group(0) @binding(1) var s: sampler;
override scale: f32 = 1.0;";
    let body = "    return textureSample(tex, s, pos.xy / 16.0 * scale);";
    let bind = "\"0:0\" = \"tex\", \"0:1\" = \"s\"";
    let scene = sampling_scene(resources, bind, 16, 16);
    let (_, level0) = scene_target("mip0", &scene, &screen_shader(decls, body), "color");
    for i in 0..16 * 16 {
        let p = &level0[i * 4..i * 4 + 4];
        assert!(p == [255, 0, 0, 255] || p == [0, 0, 255, 255], "{i}: {p:?}");
    }
    let scene4 = scene.replace("bind = ", "overrides = { scale = 4.0 }\nbind = ");
    let (_, level2) = scene_target("mip2", &scene4, &screen_shader(decls, body), "color");
    for i in 0..16 * 16 {
        let p = &level2[i * 4..i * 4 + 4];
        assert!(
            (127..=128).contains(&p[0]) && (127..=128).contains(&p[2]),
            "{i}: {p:?}"
        );
    }
}

#[test]
fn render_to_texture_and_a_depth_texture_with_a_comparison_sampler() {
    // Pass 1: a colour and a depth of 0.5; pass 2 reads the colour back and
    // compares the depth with 0.4 and 0.6 (`less`: reference < stored).
    let shader = "
@group(0) @binding(0) var col: texture_2d<f32>;
@group(0) @binding(1) var dep: texture_depth_2d;
@group(0) @binding(2) var cmp: sampler_comparison;
@vertex fn vs(@builtin(vertex_index) i: u32) -> @builtin(position) vec4<f32> {
    let p = vec2(f32(i & 1u) * 4.0 - 1.0, f32(i >> 1u) * 4.0 - 1.0);
    return vec4(p, 0.5, 1.0);
}
@fragment fn first() -> @location(0) vec4<f32> { return vec4(0.25, 0.5, 0.75, 1.0); }
@fragment fn second(@builtin(position) pos: vec4<f32>) -> @location(0) vec4<f32> {
    let c = textureLoad(col, vec2<i32>(pos.xy), 0);
    let uv = pos.xy / 4.0;
    return vec4(c.g, textureSampleCompare(dep, cmp, uv, 0.4), textureSampleCompare(dep, cmp, uv, 0.6), c.b);
}
";
    let scene = "size = [4, 4]
[samplers.cmp]
compare = \"less\"
[targets.a]
format = \"rgba8unorm\"
[targets.depth]
format = \"depth32float\"
[targets.b]
format = \"rgba8unorm\"

[[pass]]
color = [{ target = \"a\", clear = [0, 0, 0, 0] }]
depth = { target = \"depth\", clear = 1.0 }
[[pass.draw]]
shader = \"shader.wgsl\"
fragment-entry = \"first\"
depth-compare = \"always\"
bind = {}

[[pass]]
color = [{ target = \"b\", clear = [0, 0, 0, 0] }]
[[pass.draw]]
shader = \"shader.wgsl\"
fragment-entry = \"second\"
bind = { \"0:0\" = \"a\", \"0:1\" = \"depth\", \"0:2\" = \"cmp\" }
";
    let (_, a) = scene_target("rtt", scene, shader, "a");
    assert_eq!(a[..4], [64, 128, 191, 255]);
    let (_, b) = scene_target("rtt", scene, shader, "b");
    assert_eq!(b[..4], [128, 255, 0, 191]);
}

// ---------------------------------------------------------------------------
// Watertightness
// ---------------------------------------------------------------------------

/// A jittered grid mesh over a rectangle: its outer boundary is the
/// rectangle, so the union of its triangles is exactly the rectangle.
#[derive(Debug, Clone)]
struct Grid {
    /// Window coordinates of the column and row lines (sorted).
    xs: Vec<f32>,
    ys: Vec<f32>,
    /// Interior jitter per grid point, in units of the neighbouring gaps.
    jitter: Vec<(f32, f32)>,
    /// Per cell: which diagonal splits it.
    diagonals: Vec<bool>,
}

fn grid_strategy() -> impl Strategy<Value = Grid> {
    let lines = |n: std::ops::Range<usize>, max: f32| {
        proptest::collection::vec(0.0f32..max, n).prop_map(|mut v| {
            v.sort_by(|a, b| a.partial_cmp(b).unwrap());
            v.dedup();
            v
        })
    };
    (lines(3..7, 24.0), lines(3..7, 16.0))
        .prop_flat_map(|(mut xs, mut ys)| {
            // Slivers: sometimes squeeze a line next to its neighbour.
            if xs.len() > 2 {
                xs[1] = xs[0] + (xs[1] - xs[0]) * 0.01;
            }
            if ys.len() > 3 {
                ys[2] = ys[1] + (ys[2] - ys[1]) * 0.02;
            }
            let points = xs.len() * ys.len();
            let cells = (xs.len() - 1) * (ys.len() - 1);
            (
                Just(xs),
                Just(ys),
                proptest::collection::vec((-0.2f32..0.2, -0.2f32..0.2), points),
                proptest::collection::vec(any::<bool>(), cells),
            )
                .prop_map(|(xs, ys, jitter, diagonals)| Grid {
                    xs,
                    ys,
                    jitter,
                    diagonals,
                })
        })
        .prop_filter("at least 2 lines each way", |g| {
            g.xs.len() >= 2 && g.ys.len() >= 2
        })
}

impl Grid {
    /// Window position of grid point `(i, j)`; interior points move by up
    /// to 0.2 of the smaller neighbouring gap, keeping every cell convex.
    fn point(&self, i: usize, j: usize) -> [f32; 2] {
        let (nx, ny) = (self.xs.len(), self.ys.len());
        let gap = |v: &[f32], k: usize| (v[k] - v[k - 1]).min(v[k + 1] - v[k]);
        let mut p = [self.xs[i], self.ys[j]];
        let (jx, jy) = self.jitter[j * nx + i];
        if i > 0 && i + 1 < nx && j > 0 && j + 1 < ny {
            p[0] += jx * gap(&self.xs, i);
            p[1] += jy * gap(&self.ys, j);
        }
        p
    }

    /// Vertices (window coordinates) and triangle indices.
    fn mesh(&self) -> (Vec<[f32; 2]>, Vec<u32>) {
        let (nx, ny) = (self.xs.len(), self.ys.len());
        let mut vertices = Vec::new();
        for j in 0..ny {
            for i in 0..nx {
                vertices.push(self.point(i, j));
            }
        }
        let mut indices = Vec::new();
        for j in 0..ny - 1 {
            for i in 0..nx - 1 {
                let v = |di: usize, dj: usize| ((j + dj) * nx + i + di) as u32;
                let (a, b, c, d) = (v(0, 0), v(1, 0), v(0, 1), v(1, 1));
                if self.diagonals[j * (nx - 1) + i] {
                    indices.extend([a, b, d, a, d, c]);
                } else {
                    indices.extend([a, b, c, b, d, c]);
                }
            }
        }
        (vertices, indices)
    }
}

/// Draw the triangles `indices` of `window` (points in window
/// coordinates of a 24x16 target) additively, 1/255 a fragment, and check
/// that every sample inside `rect` (`[x0, y0, x1, y1]`, the union of the
/// triangles) is hit once and every one outside never.
fn check_watertight(
    rect: [f32; 4],
    window: &[[f32; 2]],
    indices: &[u32],
    samples: u32,
) -> Result<(), TestCaseError> {
    let (w, h) = (24, 16);
    let vertices: Vec<[f32; 4]> = window
        .iter()
        .map(|[x, y]| [x / w as f32 * 2.0 - 1.0, 1.0 - y / h as f32 * 2.0, 0.0, 1.0])
        .collect();
    let src = solid("vec4(1.0 / 255.0)");
    let mut d = Draw::new(&src, vec![positions(&vertices)], indices.len() as u32);
    d.index = Some((
        IndexFormat::Uint32,
        indices.iter().flat_map(|i| i.to_le_bytes()).collect(),
        0,
    ));
    let one = BlendComponent {
        src_factor: BlendFactor::One,
        dst_factor: BlendFactor::One,
        operation: BlendOperation::Add,
    };
    d.blend = Some(BlendState {
        color: one,
        alpha: one,
    });
    let mut fb = Fb::color(TextureFormat::Rgba8Unorm, w, h, samples);
    d.run(&mut fb);
    let [x0, y0, x1, y1] = rect;
    let locations: Vec<[f32; 2]> = if samples == 1 {
        vec![[0.5, 0.5]]
    } else {
        standard_locations(samples).unwrap().to_vec()
    };
    // Positions snap to 1/256 pixel: leave out samples that close to an edge.
    let margin = 1.0 / 128.0;
    for y in 0..h {
        for x in 0..w {
            for (s, [sx, sy]) in locations.iter().enumerate() {
                let (px, py) = (x as f32 + sx, y as f32 + sy);
                let count = fb.colors[0].texel(x, y, s as u32).unwrap()[0];
                let inside =
                    px > x0 + margin && px < x1 - margin && py > y0 + margin && py < y1 - margin;
                let outside =
                    px < x0 - margin || px > x1 + margin || py < y0 - margin || py > y1 + margin;
                if inside {
                    prop_assert_eq!(count, 1, "sample {} of ({}, {}) inside", s, x, y);
                } else if outside {
                    prop_assert_eq!(count, 0, "sample {} of ({}, {}) outside", s, x, y);
                } else {
                    prop_assert!(
                        count <= 1,
                        "sample {} of ({}, {}) hit {} times",
                        s,
                        x,
                        y,
                        count
                    );
                }
            }
        }
    }
    Ok(())
}

impl Grid {
    fn check(&self, samples: u32) -> Result<(), TestCaseError> {
        let rect = [
            self.xs[0],
            self.ys[0],
            *self.xs.last().unwrap(),
            *self.ys.last().unwrap(),
        ];
        let (window, indices) = self.mesh();
        check_watertight(rect, &window, &indices, samples)
    }
}

/// A fan around an interior point of a rectangle, through the corners and
/// extra points on each side: its union is the rectangle.
#[derive(Debug, Clone)]
struct Fan {
    rect: [f32; 4],
    /// Extra points per side (fractions along the side).
    sides: [Vec<f32>; 4],
    /// The centre, as fractions of the rectangle.
    centre: [f32; 2],
}

fn fan_strategy() -> impl Strategy<Value = Fan> {
    let side = || proptest::collection::vec(0.01f32..0.99, 0..4);
    (
        (0.0f32..6.0, 0.0f32..4.0, 18.0f32..24.0, 12.0f32..16.0),
        [side(), side(), side(), side()],
        (0.05f32..0.95, 0.05f32..0.95),
    )
        .prop_map(|((x0, y0, x1, y1), mut sides, (cx, cy))| {
            for s in &mut sides {
                s.sort_by(|a, b| a.partial_cmp(b).unwrap());
                s.dedup();
            }
            Fan {
                rect: [x0, y0, x1, y1],
                sides,
                centre: [cx, cy],
            }
        })
}

impl Fan {
    fn check(&self, samples: u32) -> Result<(), TestCaseError> {
        let [x0, y0, x1, y1] = self.rect;
        let lerp = |a: f32, b: f32, t: f32| a + (b - a) * t;
        // Clockwise in window coordinates from the top-left corner.
        let corners = [[x0, y0], [x1, y0], [x1, y1], [x0, y1]];
        let mut window = vec![[lerp(x0, x1, self.centre[0]), lerp(y0, y1, self.centre[1])]];
        for (k, side) in self.sides.iter().enumerate() {
            let (a, b) = (corners[k], corners[(k + 1) % 4]);
            window.push(a);
            for &t in side {
                window.push([lerp(a[0], b[0], t), lerp(a[1], b[1], t)]);
            }
        }
        let rim = window.len() as u32 - 1;
        let indices: Vec<u32> = (0..rim)
            .flat_map(|i| [0, 1 + i, 1 + (i + 1) % rim])
            .collect();
        check_watertight(self.rect, &window, &indices, samples)
    }
}

proptest! {
    #![proptest_config(ProptestConfig {
        cases: 48,
        rng_algorithm: proptest::test_runner::RngAlgorithm::ChaCha,
        rng_seed: proptest::test_runner::RngSeed::Fixed(0x5eed_2026),
        failure_persistence: None,
        ..ProptestConfig::default()
    })]

    #[test]
    fn grid_meshes_cover_every_pixel_once(grid in grid_strategy()) {
        grid.check(1)?;
    }

    #[test]
    fn grid_meshes_cover_every_sample_once_with_4x_msaa(grid in grid_strategy()) {
        grid.check(4)?;
    }

    #[test]
    fn fans_cover_every_pixel_once(fan in fan_strategy()) {
        fan.check(1)?;
    }

    #[test]
    fn fans_cover_every_sample_once_with_4x_msaa(fan in fan_strategy()) {
        fan.check(4)?;
    }
}
