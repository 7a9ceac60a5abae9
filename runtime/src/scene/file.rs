//! The scene file format (TOML), parsed with serde.
//!
//! Every table rejects unknown keys, so a typo is an error at its line
//! rather than a silently ignored setting. Pipeline state uses wgpu-types'
//! enums with WebGPU's spelling (`"triangle-strip"`, `"less-equal"`,
//! `"one-minus-src-alpha"`, `"rgba8unorm-srgb"`). Names that refer to other
//! entries (meshes, targets, shaders, bindings) keep their position in the
//! file ([`Spanned`]) so that a dangling name is reported at its line.
//!
//! A minimal scene:
//!
//! ```toml
//! size = [512, 512]
//!
//! [cameras.main]
//! eye = [0, 1, 3]
//! fov-y = 45
//!
//! [meshes.ball]
//! kind = "sphere"
//!
//! [buffers.object]
//! fields = [{ mat4 = { mvp = { camera = "main" } } }]
//!
//! [targets.color]
//! format = "rgba8unorm"
//!
//! [targets.depth]
//! format = "depth24plus"
//!
//! [[pass]]
//! color = [{ target = "color", clear = [0, 0, 0, 1] }]
//! depth = { target = "depth", clear = 1.0 }
//!
//! [[pass.draw]]
//! shader = "render/lit.wgsl"
//! mesh = "ball"
//! cull = "back"
//! depth-compare = "less"
//! bind = { "0:0" = "object" }
//! ```
//!
//! A compute pass runs one dispatch before, between or after the render
//! passes; what it writes (buffers, storage textures) later passes read:
//!
//! ```toml
//! [textures.canvas]
//! kind = "zeroed"
//! size = [64, 64]
//! format = "rgba8unorm"
//!
//! [[pass]]
//! kind = "compute"
//! shader = "paint.wgsl"
//! entry-point = "main"
//! dispatch = [8, 8, 1]    # or dispatch-indirect = { buffer = "args", offset = 0 }
//! bind = { "0:0" = "canvas" }
//! ```

use super::transform::{Camera, Transform};
use super::uniform::Field;
use serde::Deserialize;
use std::collections::BTreeMap;
pub use toml::Spanned;
use wgpu_types::{
    AddressMode, BlendFactor, BlendOperation, CompareFunction, Face, FilterMode, FrontFace,
    IndexFormat, MipmapFilterMode, PrimitiveTopology, SamplerBorderColor, StencilOperation,
    TextureFormat,
};

/// A whole scene file.
#[derive(Clone, Debug, Deserialize)]
#[serde(rename_all = "kebab-case", deny_unknown_fields)]
pub struct SceneFile {
    /// What the scene shows (printed by `--stats`).
    pub description: Option<String>,
    /// Default size of targets, `[width, height]` (512 x 512 if absent);
    /// `--size` overrides it.
    #[serde(default, deserialize_with = "exact::option")]
    pub size: Option<[u32; 2]>,
    /// Accuracy settings (the command line's flags override them):
    /// fractional bits of the rasterizer's fixed-point grid (4 to 16).
    pub subpixel_bits: Option<u32>,
    /// Samples per pixel of every target (1, 2, 4, 8, 16).
    pub samples: Option<u32>,
    /// `"perspective"` (default) or `"affine"` interpolation of
    /// perspective varyings.
    pub interpolation: Option<InterpolationSetting>,
    /// Math precision of float built-ins: `"exact"`, `"spec"` (default),
    /// `"fast"`.
    pub precision: Option<String>,
    /// Flush subnormal inputs and results of float built-ins to zero.
    pub flush_denormals: Option<bool>,
    /// Filtering of every non-comparison sampler: `"nearest"`,
    /// `"bilinear"`, `"trilinear"` or `{ anisotropic = N }`.
    pub filter: Option<super::settings::FilterSetting>,
    /// The shading technique (`"flat"`, `"gouraud"` or `"phong"`) of the
    /// draws that offer several (`techniques` of a draw); `phong` if absent.
    pub shading: Option<super::settings::ShadingTechnique>,
    #[serde(default)]
    pub cameras: BTreeMap<String, Camera>,
    /// Named model transforms (lists of steps) that buffers refer to.
    #[serde(default)]
    pub transforms: BTreeMap<String, Vec<Transform>>,
    #[serde(default)]
    pub meshes: BTreeMap<String, MeshDesc>,
    #[serde(default)]
    pub textures: BTreeMap<String, TextureDesc>,
    #[serde(default)]
    pub samplers: BTreeMap<String, SamplerDesc>,
    #[serde(default)]
    pub buffers: BTreeMap<String, BufferDesc>,
    /// Render targets by name; the name keeps its place in the file, as it
    /// becomes part of output file names (`SCENE-NAME.png`) and is checked
    /// to be a plain file name.
    #[serde(default)]
    pub targets: BTreeMap<Spanned<String>, TargetDesc>,
    #[serde(default, rename = "pass")]
    pub passes: Vec<PassDesc>,
    /// Targets to write as PNG files (`DIR/NAME.png`); by default the
    /// first colour target of the last pass.
    #[serde(default)]
    pub output: Vec<Spanned<String>>,
    /// Seconds between frames (`--frames`): what a `{ frame = "time" }`
    /// field advances by; 1/60 if absent.
    pub frame_time: Option<f32>,
    /// The device feature `indirect-first-instance` (WebGPU's): indirect
    /// draws may start at an instance other than 0 (without it, such a
    /// draw is skipped).
    pub indirect_first_instance: Option<bool>,
    /// Frames to render when `--frames` does not say (1 if absent).
    pub frames: Option<Spanned<u32>>,
    /// Pairs of buffers, targets or textures whose contents trade places
    /// after every frame (ping-pong): each pair of one kind, size and
    /// format, each name in one pair at most.
    #[serde(default)]
    pub swap: Vec<Spanned<[String; 2]>>,
}

/// How perspective varyings are interpolated.
#[derive(Clone, Copy, Debug, Deserialize, PartialEq, Eq)]
#[serde(rename_all = "kebab-case")]
pub enum InterpolationSetting {
    Perspective,
    Affine,
}

/// A mesh: generated, read from an OBJ file, or written inline. Meshes
/// feed the standard vertex layout: `@location(0)` position, `(1)` normal,
/// `(2)` uv, `(3)` tangent (`vec4`, `w` the bitangent sign).
#[derive(Clone, Debug, Deserialize, PartialEq)]
#[serde(tag = "kind", rename_all = "kebab-case", deny_unknown_fields)]
pub enum MeshDesc {
    Cube {
        #[serde(default = "one")]
        size: f32,
    },
    Sphere {
        #[serde(default = "one")]
        radius: f32,
        #[serde(default = "segments")]
        segments: u32,
        #[serde(default = "rings")]
        rings: u32,
    },
    Plane {
        #[serde(default = "one")]
        size: f32,
        #[serde(default = "one_u32")]
        subdivisions: u32,
    },
    Torus {
        #[serde(default = "one")]
        major: f32,
        #[serde(default = "quarter")]
        minor: f32,
        #[serde(default = "segments")]
        segments: u32,
        #[serde(default = "rings")]
        sides: u32,
    },
    /// The XY square from -1 to 1 facing +z, uv (0, 0) at the top left.
    Quad {},
    /// A Wavefront OBJ file, relative to the scene file.
    Obj { file: String },
    /// Vertices written out; `normals`, `uvs` are optional (zeros), and
    /// without `indices` the vertices are drawn in order.
    Inline {
        positions: Vec<[f32; 3]>,
        normals: Option<Vec<[f32; 3]>>,
        uvs: Option<Vec<[f32; 2]>>,
        indices: Option<Vec<u32>>,
    },
}

fn one() -> f32 {
    1.0
}
fn one_u32() -> u32 {
    1
}
fn one_instance() -> Spanned<u32> {
    Spanned::new(0..0, 1)
}
fn quarter() -> f32 {
    0.25
}
fn segments() -> u32 {
    32
}
fn rings() -> u32 {
    16
}
fn yes() -> bool {
    true
}

/// A texture: generated or read from a PNG file.
#[derive(Clone, Debug, Deserialize, PartialEq)]
#[serde(tag = "kind", rename_all = "kebab-case", deny_unknown_fields)]
pub enum TextureDesc {
    /// A checkerboard of `cells` x `cells` squares in two colours (linear
    /// RGBA in `[0, 1]`).
    Checker {
        #[serde(deserialize_with = "exact::array")]
        size: [u32; 2],
        #[serde(default = "cells")]
        cells: u32,
        #[serde(default = "checker_colors")]
        colors: [[f32; 4]; 2],
        #[serde(default)]
        mips: bool,
    },
    /// Deterministic fractal value noise.
    Noise {
        #[serde(deserialize_with = "exact::array")]
        size: [u32; 2],
        #[serde(default)]
        seed: u32,
        #[serde(default = "octaves")]
        octaves: u32,
        #[serde(default)]
        mips: bool,
    },
    /// A PNG file relative to the scene file.
    File {
        file: String,
        /// Whether the file's colours are sRGB-encoded (rgba8unorm-srgb).
        #[serde(default = "yes")]
        srgb: bool,
        #[serde(default)]
        mips: bool,
    },
    /// A 2D array texture whose layers are other (2D, single-layer,
    /// same size and format) textures of the scene, in order.
    Array {
        layers: Vec<String>,
        #[serde(default)]
        mips: bool,
    },
    /// A 3D texture whose depth slices are other textures of the scene.
    Volume {
        slices: Vec<String>,
        #[serde(default)]
        mips: bool,
    },
    /// A generated sky cube map (gradient with a sun), for environment mapping.
    Sky {
        size: u32,
        #[serde(default)]
        mips: bool,
    },
    /// A texture of `format` whose texels are the raw bytes of a file
    /// (every mip level in order, each as rows of texels, then layers or
    /// depth slices): `size` is `[width, height]` or `[width, height,
    /// layers or depth]`.
    Raw {
        file: String,
        format: TextureFormat,
        size: Vec<u32>,
        #[serde(default = "dimension_2d")]
        dimension: wgpu_types::TextureDimension,
        #[serde(default = "one_u32", rename = "mip-levels")]
        mip_levels: u32,
    },
    /// A texture of `format` with every texel zero (for a pass to write
    /// as a storage texture): `[width, height]`, `layers` array layers.
    Zeroed {
        #[serde(deserialize_with = "exact::array")]
        size: [u32; 2],
        format: TextureFormat,
        #[serde(default = "one_u32")]
        layers: u32,
    },
}

fn dimension_2d() -> wgpu_types::TextureDimension {
    wgpu_types::TextureDimension::D2
}

fn cells() -> u32 {
    8
}
fn octaves() -> u32 {
    4
}
fn checker_colors() -> [[f32; 4]; 2] {
    [[0.9, 0.9, 0.9, 1.0], [0.1, 0.1, 0.1, 1.0]]
}

/// One address mode for all axes, or one per axis `[u, v, w]`.
#[derive(Clone, Copy, Debug, Deserialize, PartialEq)]
#[serde(untagged)]
pub enum Address {
    All(AddressMode),
    Axes([AddressMode; 3]),
}

/// A sampler (WebGPU's `GPUSamplerDescriptor`).
#[derive(Clone, Debug, Deserialize, PartialEq)]
#[serde(rename_all = "kebab-case", deny_unknown_fields)]
pub struct SamplerDesc {
    /// Magnification and minification filter (overridden by the two below).
    pub filter: Option<FilterMode>,
    pub mag_filter: Option<FilterMode>,
    pub min_filter: Option<FilterMode>,
    pub mipmap_filter: Option<MipmapFilterMode>,
    pub address: Option<Address>,
    #[serde(default = "one_u16")]
    pub anisotropy: u16,
    pub compare: Option<CompareFunction>,
    pub border: Option<SamplerBorderColor>,
    pub lod_min: Option<f32>,
    pub lod_max: Option<f32>,
}

fn one_u16() -> u16 {
    1
}

/// A buffer's contents: struct members in order (see
/// [`super::uniform`]), padded with zeros to `size` bytes if given; or
/// `size` bytes generated by `fill`; or the bytes of a `file`.
#[derive(Clone, Debug, Deserialize, PartialEq)]
#[serde(rename_all = "kebab-case", deny_unknown_fields)]
pub struct BufferDesc {
    #[serde(default)]
    pub fields: Vec<Field>,
    pub size: Option<Spanned<u64>>,
    pub fill: Option<Spanned<FillDesc>>,
    /// A file of raw bytes, relative to the scene file (zero-padded to
    /// `size` if given).
    pub file: Option<Spanned<String>>,
}

/// Generated buffer contents, word by word (`size` bytes, a multiple of 4).
#[derive(Clone, Debug, Deserialize, PartialEq)]
#[serde(tag = "kind", rename_all = "kebab-case", deny_unknown_fields)]
pub enum FillDesc {
    /// Every word the same `u32`.
    ConstantU32 { value: u32 },
    /// Every word the same `f32`.
    ConstantF32 { value: f32 },
    /// Word `i` is `start + i * step` (wrapping).
    SequenceU32 {
        #[serde(default)]
        start: u32,
        #[serde(default = "one_u32")]
        step: u32,
    },
    /// Word `i` uniform in `[min, max)`, from a hash of `seed` and `i`:
    /// the same on every run (particle seeds, noise).
    RandomF32 {
        #[serde(default)]
        seed: u32,
        #[serde(default)]
        min: f32,
        #[serde(default = "one")]
        max: f32,
    },
    /// Word `i` a hash of `seed` and `i`.
    RandomU32 {
        #[serde(default)]
        seed: u32,
    },
}

impl FillDesc {
    /// Its first `words` words.
    pub fn words(&self, words: usize) -> Vec<u32> {
        // PCG's output function over (seed, index): uniform, the same on
        // every machine.
        let hash = |seed: u32, i: u32| {
            let state = (i ^ seed.wrapping_mul(0x9e37_79b9))
                .wrapping_mul(747_796_405)
                .wrapping_add(2_891_336_453);
            let word = ((state >> ((state >> 28) + 4)) ^ state).wrapping_mul(277_803_737);
            (word >> 22) ^ word
        };
        (0..words as u32)
            .map(|i| match *self {
                FillDesc::ConstantU32 { value } => value,
                FillDesc::ConstantF32 { value } => value.to_bits(),
                FillDesc::SequenceU32 { start, step } => start.wrapping_add(i.wrapping_mul(step)),
                FillDesc::RandomU32 { seed } => hash(seed, i),
                FillDesc::RandomF32 { seed, min, max } => {
                    let u = (hash(seed, i) >> 8) as f32 / 16_777_216.0;
                    (min + (max - min) * u).to_bits()
                }
            })
            .collect()
    }
}

/// A render target (a texture that passes render into and later passes
/// may sample).
#[derive(Clone, Debug, Deserialize, PartialEq)]
#[serde(rename_all = "kebab-case", deny_unknown_fields)]
pub struct TargetDesc {
    pub format: TextureFormat,
    /// `[width, height]`; the scene's size by default.
    #[serde(default, deserialize_with = "exact::option")]
    pub size: Option<[u32; 2]>,
    #[serde(default = "one_u32")]
    pub samples: u32,
    /// Its contents before the first pass, the raw bytes of a file
    /// (relative to the scene file): colour texels row by row, each
    /// pixel's samples in turn; for a depth or stencil format every
    /// sample's depth as an `f32` and then every sample's stencil byte.
    /// Zeros without it.
    pub file: Option<Spanned<String>>,
}

/// A pass: a render pass (its attachments and draws), or with `kind =
/// "compute"` a compute pass (one dispatch of a compute entry point).
#[derive(Clone, Debug, Deserialize)]
#[serde(rename_all = "kebab-case", deny_unknown_fields)]
pub struct PassDesc {
    pub name: Option<String>,
    /// `"render"` (the default) or `"compute"`.
    pub kind: Option<Spanned<PassKind>>,
    #[serde(default)]
    pub color: Vec<ColorDesc>,
    pub depth: Option<DepthDesc>,
    pub viewport: Option<Spanned<ViewportDesc>>,
    /// `[x, y, width, height]` in pixels.
    pub scissor: Option<Spanned<[u32; 4]>>,
    #[serde(default, rename = "draw")]
    pub draws: Vec<DrawDesc>,
    /// A compute pass's WGSL file (relative to the scene).
    pub shader: Option<Spanned<String>>,
    /// Its `@compute` entry point (needed when the shader has several).
    pub entry_point: Option<Spanned<String>>,
    /// Its pipeline-overridable constants.
    #[serde(default)]
    pub overrides: BTreeMap<String, f64>,
    /// Its resources by `"group:binding"`: buffers, textures (storage
    /// textures are written in place), targets and samplers.
    #[serde(default)]
    pub bind: BTreeMap<String, Spanned<BindDesc>>,
    /// A copy pass's copies, in order (`kind = "copy"`).
    #[serde(default, rename = "copy")]
    pub copies: Vec<Spanned<CopyDesc>>,
    /// Its workgroup counts `[x, y, z]` (`dispatchWorkgroups`).
    pub dispatch: Option<Spanned<[u32; 3]>>,
    /// A compute pass's immediate data (`var<immediate>`), as a draw's.
    pub immediates: Option<Spanned<BufferRangeDesc>>,
    /// Or the counts read, when the pass runs, from three `u32`s of a
    /// buffer (`dispatchWorkgroupsIndirect`), which earlier passes may
    /// have written.
    pub dispatch_indirect: Option<Spanned<IndirectDesc>>,
}

/// What a pass does.
#[derive(Clone, Copy, Debug, Default, Deserialize, PartialEq, Eq)]
#[serde(rename_all = "kebab-case")]
pub enum PassKind {
    #[default]
    Render,
    Compute,
    /// Copies between buffers, textures and targets and clears of buffer
    /// ranges (WebGPU's `copyBufferToBuffer`, `copyBufferToTexture`,
    /// `copyTextureToBuffer`, `copyTextureToTexture`, `clearBuffer`), in
    /// order: `[[pass.copy]]` tables.
    Copy,
}

/// What a `bind` entry binds: a resource by name (a whole buffer, a whole
/// texture viewed as the shader declares it, a target or a sampler), a
/// range of a buffer, or a view of part of a texture.
#[derive(Clone, Debug, Deserialize, PartialEq)]
#[serde(untagged)]
pub enum BindDesc {
    Name(String),
    /// `{ buffer = "b", offset = 256, size = 64 }` (the rest of the buffer
    /// without `size`).
    Buffer(BufferRangeDesc),
    /// `{ texture = "t", base-mip = 1, mips = 1, base-layer = 0, layers =
    /// 6, dimension = "cube" }`.
    Texture(TextureViewDesc),
}

impl BindDesc {
    /// The resource's name.
    pub fn name(&self) -> &str {
        match self {
            BindDesc::Name(n) => n,
            BindDesc::Buffer(b) => &b.buffer,
            BindDesc::Texture(t) => &t.texture,
        }
    }
}

/// A range of a buffer.
#[derive(Clone, Debug, Deserialize, PartialEq, Eq)]
#[serde(rename_all = "kebab-case", deny_unknown_fields)]
pub struct BufferRangeDesc {
    pub buffer: String,
    #[serde(default)]
    pub offset: u64,
    pub size: Option<u64>,
}

/// A view of a texture (WebGPU's `GPUTextureViewDescriptor`): its mip
/// levels and array layers, and how the shader sees them.
#[derive(Clone, Debug, Deserialize, PartialEq, Eq)]
#[serde(rename_all = "kebab-case", deny_unknown_fields)]
pub struct TextureViewDesc {
    pub texture: String,
    #[serde(default)]
    pub base_mip: u32,
    /// Mip levels from `base-mip` (the rest without it).
    pub mips: Option<u32>,
    #[serde(default)]
    pub base_layer: u32,
    /// Array layers from `base-layer` (the rest without it).
    pub layers: Option<u32>,
    /// `"2d"`, `"2d-array"`, `"cube"`, `"cube-array"`, `"3d"`, `"1d"`
    /// (what the shader declares without it).
    pub dimension: Option<wgpu_types::TextureViewDimension>,
}

/// One copy of a copy pass. Buffer ranges are `{ buffer, offset }`;
/// texture regions `{ texture = "t", mip, origin = [x, y, z] }` (a layer
/// or depth slice in `z`) or `{ target = "color" }`; a buffer's side of a
/// copy with a texture adds `bytes-per-row` and `rows-per-image` (WebGPU's
/// `GPUTexelCopyBufferLayout`).
#[derive(Clone, Debug, Deserialize, PartialEq)]
#[serde(rename_all = "kebab-case", deny_unknown_fields)]
pub struct CopyDesc {
    /// What is read (absent: the copy zeros `to`, a buffer range or a
    /// texture or target region).
    pub from: Option<CopyPlace>,
    pub to: CopyPlace,
    /// Bytes between buffers and for `clear`; `[width, height,
    /// depth-or-layers]` texels with a texture.
    pub size: CopySize,
}

/// The size of a copy: bytes, or a texel extent.
#[derive(Clone, Copy, Debug, Deserialize, PartialEq, Eq)]
#[serde(untagged)]
pub enum CopySize {
    Bytes(u64),
    Extent([u32; 3]),
}

/// One side of a copy.
#[derive(Clone, Debug, Deserialize, PartialEq, Eq)]
#[serde(rename_all = "kebab-case", deny_unknown_fields)]
pub struct CopyPlace {
    pub buffer: Option<String>,
    pub texture: Option<String>,
    pub target: Option<String>,
    /// A buffer's byte offset.
    #[serde(default)]
    pub offset: u64,
    pub bytes_per_row: Option<u32>,
    pub rows_per_image: Option<u32>,
    /// A texture's mip level.
    #[serde(default)]
    pub mip: u32,
    /// A texture's or target's first texel (`z`: layer or depth slice).
    #[serde(default)]
    pub origin: [u32; 3],
}

/// Where an indirect command's arguments are: a buffer of the scene and a
/// byte offset (a multiple of 4).
#[derive(Clone, Debug, Deserialize, PartialEq, Eq)]
#[serde(rename_all = "kebab-case", deny_unknown_fields)]
pub struct IndirectDesc {
    pub buffer: String,
    #[serde(default)]
    pub offset: u64,
}

/// A colour attachment: cleared (`clear = [r, g, b, a]`) or loaded.
#[derive(Clone, Debug, Deserialize)]
#[serde(rename_all = "kebab-case", deny_unknown_fields)]
pub struct ColorDesc {
    pub target: Spanned<String>,
    pub clear: Option<[f64; 4]>,
    /// A single-sample target the multisampled one resolves into.
    pub resolve: Option<Spanned<String>>,
    /// `"discard"`: the target's contents are undefined after the pass
    /// (zeros, as wgsim and lavapipe leave them); `"store"` if absent.
    pub store: Option<wgpu_types::StoreOp>,
}

/// The depth-stencil attachment: cleared or loaded.
#[derive(Clone, Debug, Deserialize)]
#[serde(rename_all = "kebab-case", deny_unknown_fields)]
pub struct DepthDesc {
    pub target: Spanned<String>,
    pub clear: Option<f32>,
    pub stencil_clear: Option<u32>,
    /// `"discard"` (depth and stencil are zero after the pass) or
    /// `"store"` (the default).
    pub store: Option<wgpu_types::StoreOp>,
    pub stencil_store: Option<wgpu_types::StoreOp>,
}

/// The viewport (WebGPU's `setViewport`).
#[derive(Clone, Copy, Debug, Deserialize, PartialEq)]
#[serde(rename_all = "kebab-case", deny_unknown_fields)]
pub struct ViewportDesc {
    pub x: f32,
    pub y: f32,
    pub width: f32,
    pub height: f32,
    #[serde(default)]
    pub min_depth: f32,
    #[serde(default = "one")]
    pub max_depth: f32,
}

/// The entry points of one shading technique of a draw.
#[derive(Clone, Debug, Deserialize)]
#[serde(rename_all = "kebab-case", deny_unknown_fields)]
pub struct TechniqueDesc {
    pub vertex_entry: Option<String>,
    pub fragment_entry: Option<String>,
}

/// One draw: a pipeline and what it draws.
#[derive(Clone, Debug, Deserialize)]
#[serde(rename_all = "kebab-case", deny_unknown_fields)]
pub struct DrawDesc {
    /// The WGSL file, relative to the scene file.
    pub shader: Spanned<String>,
    pub vertex_entry: Option<String>,
    pub fragment_entry: Option<String>,
    /// The same object lit by several techniques: for each, the entry
    /// points that implement it (they replace `vertex-entry` and
    /// `fragment-entry` when the scene's `shading` selects it).
    #[serde(default)]
    pub techniques: BTreeMap<super::settings::ShadingTechnique, TechniqueDesc>,
    /// Pipeline-overridable constants, by name or id.
    #[serde(default)]
    pub overrides: BTreeMap<String, f64>,
    /// The mesh whose vertex (and index) buffer is drawn.
    pub mesh: Option<Spanned<String>>,
    /// Vertex count without a mesh (or to draw fewer of its vertices).
    pub vertices: Option<Spanned<u32>>,
    #[serde(default = "one_instance")]
    pub instances: Spanned<u32>,
    #[serde(default = "triangle_list")]
    pub topology: PrimitiveTopology,
    pub strip_index_format: Option<IndexFormat>,
    #[serde(default)]
    pub front_face: FrontFace,
    pub cull: Option<Face>,
    /// The depth test (with a depth attachment); `always` if absent.
    pub depth_compare: Option<CompareFunction>,
    #[serde(default = "yes")]
    pub depth_write: bool,
    pub stencil: Option<StencilDesc>,
    /// Depth bias (WebGPU's `depthBias`, `depthBiasSlopeScale`,
    /// `depthBiasClamp`), typically for shadow-map passes.
    pub depth_bias: Option<DepthBiasDesc>,
    /// Blending of every colour target.
    pub blend: Option<BlendDesc>,
    #[serde(default)]
    pub blend_constant: [f64; 4],
    /// Channels written, as in `"rgba"`, `"rgb"`, `""`.
    pub write_mask: Option<String>,
    /// Per colour attachment, its own blending and write mask (in place
    /// of `blend` and `write-mask`; one entry per attachment).
    #[serde(default)]
    pub color_targets: Vec<Spanned<ColorTargetDesc>>,
    #[serde(default)]
    pub alpha_to_coverage: bool,
    /// Resources by `"group:binding"`: a buffer, texture, target or
    /// sampler name, or a buffer range or texture view ([`BindDesc`]).
    #[serde(default)]
    pub bind: BTreeMap<String, Spanned<BindDesc>>,
    /// The fragment stage's WGSL file, when it is not `shader`.
    pub fragment_shader: Option<Spanned<String>>,
    /// Vertex buffers by slot (WebGPU's `setVertexBuffer` with the
    /// pipeline's `GPUVertexBufferLayout`s), in place of a mesh and an
    /// instance buffer.
    #[serde(default)]
    pub vertex_buffers: Vec<Spanned<VertexBufferDesc>>,
    /// An index buffer (`setIndexBuffer`), in place of a mesh's indices:
    /// then `indices`, `first-index` and `base-vertex` say what is drawn.
    pub index_buffer: Option<Spanned<IndexBufferDesc>>,
    pub indices: Option<Spanned<u32>>,
    #[serde(default)]
    pub first_index: u32,
    #[serde(default)]
    pub base_vertex: i32,
    /// The first vertex (without an index buffer) and instance drawn.
    #[serde(default)]
    pub first_vertex: u32,
    #[serde(default)]
    pub first_instance: u32,
    /// This draw's viewport and scissor rectangle, in place of the pass's
    /// (`setViewport` and `setScissorRect` between draws).
    pub viewport: Option<Spanned<ViewportDesc>>,
    pub scissor: Option<Spanned<[u32; 4]>>,
    /// The multisample mask (every sample if absent).
    pub sample_mask: Option<u32>,
    /// The draw's immediate data (`var<immediate>`, WebGPU
    /// `setImmediates`): the bytes of a range of a buffer, read when the
    /// draw runs.
    pub immediates: Option<Spanned<BufferRangeDesc>>,
    /// An occlusion query: the samples of this draw that pass the depth
    /// and stencil tests, added to the `u64` at `offset` of `buffer`
    /// (zeroed when the pass begins, as `beginOcclusionQuery` does).
    pub occlusion_query: Option<Spanned<QueryDesc>>,
    /// The draw's counts read, when it runs, from a buffer that earlier
    /// passes may have written (`drawIndirect`: vertex count, instance
    /// count, first vertex, first instance, four `u32`s).
    pub draw_indirect: Option<Spanned<IndirectDesc>>,
    /// The same for the mesh's indices (`drawIndexedIndirect`: index
    /// count, instance count, first index, base vertex, first instance).
    pub draw_indexed_indirect: Option<Spanned<IndirectDesc>>,
    /// Per-instance vertex attributes from a buffer of the scene.
    pub instance_buffer: Option<Spanned<InstanceBufferDesc>>,
}

/// A buffer read per instance (a vertex buffer with step mode
/// `instance`): its elements' stride and attributes.
#[derive(Clone, Debug, Deserialize, PartialEq)]
#[serde(rename_all = "kebab-case", deny_unknown_fields)]
pub struct InstanceBufferDesc {
    pub buffer: String,
    pub stride: u64,
    pub attributes: Vec<AttributeDesc>,
}

/// One colour target's blending (none without `blend`) and write mask.
#[derive(Clone, Debug, Deserialize, PartialEq)]
#[serde(rename_all = "kebab-case", deny_unknown_fields)]
pub struct ColorTargetDesc {
    pub blend: Option<BlendDesc>,
    pub write_mask: Option<String>,
}

/// Where an occlusion query's `u64` is: a buffer of the scene and a
/// byte offset (a multiple of 8).
#[derive(Clone, Debug, Deserialize, PartialEq, Eq)]
#[serde(rename_all = "kebab-case", deny_unknown_fields)]
pub struct QueryDesc {
    pub buffer: String,
    #[serde(default)]
    pub offset: u64,
}

/// A vertex buffer bound to a slot, with its layout.
#[derive(Clone, Debug, Deserialize, PartialEq)]
#[serde(rename_all = "kebab-case", deny_unknown_fields)]
pub struct VertexBufferDesc {
    pub buffer: String,
    #[serde(default)]
    pub offset: u64,
    /// Bytes bound from `offset` (the rest of the buffer without it).
    pub size: Option<u64>,
    pub stride: u64,
    /// `"vertex"` (the default) or `"instance"`.
    #[serde(default)]
    pub step_mode: wgpu_types::VertexStepMode,
    pub attributes: Vec<AttributeDesc>,
}

/// An index buffer: a buffer of the scene, its format, a byte range.
#[derive(Clone, Debug, Deserialize, PartialEq, Eq)]
#[serde(rename_all = "kebab-case", deny_unknown_fields)]
pub struct IndexBufferDesc {
    pub buffer: String,
    pub format: IndexFormat,
    #[serde(default)]
    pub offset: u64,
    pub size: Option<u64>,
}

/// One vertex attribute: `@location`, format and byte offset.
#[derive(Clone, Copy, Debug, Deserialize, PartialEq)]
#[serde(rename_all = "kebab-case", deny_unknown_fields)]
pub struct AttributeDesc {
    pub location: u32,
    pub format: wgpu_types::VertexFormat,
    #[serde(default)]
    pub offset: u64,
}

/// WebGPU's depth bias state.
#[derive(Clone, Copy, Debug, Deserialize, PartialEq)]
#[serde(rename_all = "kebab-case", deny_unknown_fields)]
pub struct DepthBiasDesc {
    #[serde(default)]
    pub constant: i32,
    #[serde(default)]
    pub slope_scale: f32,
    #[serde(default)]
    pub clamp: f32,
}

fn triangle_list() -> PrimitiveTopology {
    PrimitiveTopology::TriangleList
}

/// Stencil state of a draw: one face state for both faces unless `back`
/// is given.
#[derive(Clone, Debug, Deserialize, PartialEq)]
#[serde(rename_all = "kebab-case", deny_unknown_fields)]
pub struct StencilDesc {
    pub front: StencilFaceDesc,
    pub back: Option<StencilFaceDesc>,
    #[serde(default = "full_mask")]
    pub read_mask: u32,
    #[serde(default = "full_mask")]
    pub write_mask: u32,
    #[serde(default)]
    pub reference: u32,
}

fn full_mask() -> u32 {
    0xff
}

/// WebGPU's `GPUStencilFaceState`.
#[derive(Clone, Copy, Debug, Deserialize, PartialEq)]
#[serde(rename_all = "kebab-case", deny_unknown_fields)]
pub struct StencilFaceDesc {
    #[serde(default = "always")]
    pub compare: CompareFunction,
    #[serde(default)]
    pub fail: StencilOperation,
    #[serde(default)]
    pub depth_fail: StencilOperation,
    #[serde(default)]
    pub pass: StencilOperation,
}

fn always() -> CompareFunction {
    CompareFunction::Always
}

/// Blending: a preset name or both components spelled out.
#[derive(Clone, Copy, Debug, Deserialize, PartialEq)]
#[serde(untagged)]
pub enum BlendDesc {
    /// `"alpha"` (straight alpha over), `"premultiplied"`, `"additive"`.
    Preset(BlendPreset),
    Custom {
        color: BlendComponentDesc,
        alpha: BlendComponentDesc,
    },
}

#[derive(Clone, Copy, Debug, Deserialize, PartialEq, Eq)]
#[serde(rename_all = "kebab-case")]
pub enum BlendPreset {
    Alpha,
    Premultiplied,
    Additive,
}

/// WebGPU's `GPUBlendComponent`.
#[derive(Clone, Copy, Debug, Deserialize, PartialEq)]
#[serde(rename_all = "kebab-case", deny_unknown_fields)]
pub struct BlendComponentDesc {
    pub src: BlendFactor,
    pub dst: BlendFactor,
    #[serde(default)]
    pub operation: BlendOperation,
}

/// `line:column` (1-based) of byte `offset` in `text`.
pub fn line_col(text: &str, offset: usize) -> (usize, usize) {
    let before = &text[..offset.min(text.len())];
    let line = before.matches('\n').count() + 1;
    let col = before.chars().rev().take_while(|&c| c != '\n').count() + 1;
    (line, col)
}

/// Parse a scene file; the error carries toml's message (with line,
/// column and an excerpt).
pub fn parse(text: &str) -> Result<SceneFile, toml::de::Error> {
    toml::from_str(text)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_module_example_parses() {
        let doc = include_str!("file.rs");
        let start = doc.find("//! ```toml\n").unwrap() + 12;
        let end = start + doc[start..].find("//! ```").unwrap();
        let text: String = doc[start..end]
            .lines()
            .map(|l| l.trim_start_matches("//!").trim_start_matches(' '))
            .collect::<Vec<_>>()
            .join("\n");
        let scene = parse(&text).unwrap();
        assert_eq!(scene.passes.len(), 1);
        let draw = &scene.passes[0].draws[0];
        assert_eq!(draw.cull, Some(Face::Back));
        assert_eq!(draw.depth_compare, Some(CompareFunction::Less));
        assert_eq!(draw.topology, PrimitiveTopology::TriangleList);
        assert_eq!(scene.targets["depth"].format, TextureFormat::Depth24Plus);
        assert_eq!(
            scene.meshes["ball"],
            MeshDesc::Sphere {
                radius: 1.0,
                segments: 32,
                rings: 16
            }
        );
        assert_eq!(&text[draw.shader.span()], "\"render/lit.wgsl\"");
    }

    #[test]
    fn unknown_keys_and_wrong_types_name_the_line() {
        let err = parse("[meshes.a]\nkind = \"cube\"\nsise = 2\n").unwrap_err();
        assert!(err.to_string().contains("line 1"), "{err}");
        assert!(err.to_string().contains("sise"), "{err}");
        let err = parse("[[pass]]\n[[pass.draw]]\nshader = \"a.wgsl\"\ncull = \"sideways\"\n")
            .unwrap_err();
        assert!(err.to_string().contains("line 4"), "{err}");
        let err = parse("size = \"big\"\n").unwrap_err();
        assert!(err.to_string().contains("line 1"), "{err}");
    }

    #[test]
    fn blend_presets_and_components() {
        #[derive(Deserialize)]
        struct T {
            b: BlendDesc,
        }
        let t: T = toml::from_str("b = \"alpha\"").unwrap();
        assert_eq!(t.b, BlendDesc::Preset(BlendPreset::Alpha));
        let t: T = toml::from_str(
            "b = { color = { src = \"src-alpha\", dst = \"one-minus-src-alpha\" }, \
             alpha = { src = \"one\", dst = \"zero\", operation = \"max\" } }",
        )
        .unwrap();
        let BlendDesc::Custom { color, alpha } = t.b else {
            panic!()
        };
        assert_eq!(color.src, BlendFactor::SrcAlpha);
        assert_eq!(color.operation, BlendOperation::Add);
        assert_eq!(alpha.operation, BlendOperation::Max);
    }

    #[test]
    fn line_col_counts_from_one() {
        assert_eq!(line_col("ab\ncd", 0), (1, 1));
        assert_eq!(line_col("ab\ncd", 4), (2, 2));
    }
}

/// Fixed-size arrays that refuse a TOML array of another length (serde's
/// own reads the first `N` elements and ignores the rest, so
/// `size = [8, 8, 8]` would pass as `[8, 8]`).
mod exact {
    use serde::de::{Deserialize, Deserializer, Error};

    /// `[T; N]` from an array of exactly `N` elements.
    pub fn array<'de, D, T, const N: usize>(d: D) -> Result<[T; N], D::Error>
    where
        D: Deserializer<'de>,
        T: Deserialize<'de>,
    {
        let items = Vec::<T>::deserialize(d)?;
        let len = items.len();
        items.try_into().map_err(|_| {
            D::Error::invalid_length(len, &format!("an array of {N} elements").as_str())
        })
    }

    /// An optional `[T; N]` (with `#[serde(default)]`).
    pub fn option<'de, D, T, const N: usize>(d: D) -> Result<Option<[T; N]>, D::Error>
    where
        D: Deserializer<'de>,
        T: Deserialize<'de>,
    {
        array(d).map(Some)
    }
}
