//! A loaded scene's state: its resources (meshes, textures, samplers,
//! buffers, targets) and, per pass, its draws compiled and checked into
//! pipelines with their bindings ([`Scene`]).
//!
//! Built by [`super::load`] from the scene file, read by [`super::run`] to
//! draw it and by the conformance side to draw the same scene on wgpu.
//! Pure data: nothing here loads or draws.

use super::file::SceneFile;
use crate::render::bind::GpuBuffer;
use crate::render::input_assembly::VertexBufferLayout;
use crate::texture::{Sampler, Texture};
use std::collections::BTreeMap;
use std::path::PathBuf;
use std::sync::Arc;
use wgpu_types::{
    ColorTargetState, DepthStencilState, MultisampleState, PrimitiveState, TextureFormat,
};
use wgsim_vm::bytecode::Program;

/// A mesh's buffers (the standard layout of
/// [`super::mesh::Mesh::vertex_layout`]).
pub struct MeshBuffers {
    pub vertices: Vec<u8>,
    /// `u32` indices (empty: draw the vertices in order).
    pub indices: Vec<u8>,
    pub index_count: u32,
    pub vertex_count: u32,
    pub layout: VertexBufferLayout,
}

/// A target's declared format, size and sample count.
#[derive(Clone, Copy, Debug)]
pub struct TargetInfo {
    pub format: TextureFormat,
    pub size: [u32; 2],
    pub samples: u32,
    /// A depth or stencil format.
    pub depth: bool,
}

/// What a binding refers to.
#[derive(Clone, Debug, PartialEq, Eq)]
pub enum Resource {
    /// Bytes `offset..offset + size` of a buffer (checked at load to lie
    /// inside it; a whole buffer is `0..len`).
    Buffer {
        name: String,
        offset: u64,
        size: u64,
    },
    /// A texture, through a view of some of its levels and layers.
    Texture {
        name: String,
        view: crate::texture::TextureView,
    },
    /// A render target sampled as a texture.
    Target(String),
    Sampler(String),
}

/// One draw, compiled and checked.
pub struct DrawPlan {
    /// `shader.wgsl: vs/fs`, for reports.
    pub label: String,
    /// The WGSL file (resolved against the scene's directory) and its source.
    pub shader_path: PathBuf,
    pub shader_source: String,
    pub vertex_entry: String,
    /// `None`: a depth-only draw.
    pub fragment_entry: Option<String>,
    /// The override values the shaders were compiled with.
    pub overrides: BTreeMap<String, f64>,
    pub vertex: Program,
    pub fragment: Option<Program>,
    pub pipeline_state: PipelineState,
    /// The mesh whose vertex and index buffers are drawn.
    pub mesh: Option<String>,
    /// Vertices (or indices, with a mesh that has them) drawn.
    pub vertices: std::ops::Range<u32>,
    pub instances: u32,
    /// `(group, binding) -> resource`.
    pub bindings: BTreeMap<(u32, u32), Resource>,
    /// Counts read from a buffer when the draw runs (then `vertices` and
    /// `instances` are unused).
    pub indirect: Option<IndirectDraw>,
    /// The buffer read per instance: the last of
    /// `pipeline_state.vertex_buffers` (after the mesh's, if any).
    pub instance_buffer: Option<String>,
    pub blend_constant: [f64; 4],
    pub stencil_reference: u32,
    /// The draw's own vertex and index buffers (`vertex-buffers`,
    /// `index-buffer`), one per slot of `pipeline_state.vertex_buffers`:
    /// empty with a mesh.
    pub vertex_buffers: Vec<BufferSlice>,
    pub index_buffer: Option<(BufferSlice, wgpu_types::IndexFormat)>,
    pub first_instance: u32,
    pub base_vertex: i32,
    /// The draw's own viewport and scissor, in place of the pass's.
    pub viewport: Option<crate::raster::viewport::Viewport>,
    pub scissor: Option<crate::raster::Rect>,
    /// The fragment stage's WGSL file and source when it is not
    /// `shader_path`'s.
    pub fragment_shader: Option<(PathBuf, String)>,
    /// The buffer and offset of its occlusion query's `u64`.
    pub occlusion_query: Option<(String, u64)>,
}

/// Bytes `offset..offset + size` of buffer `name` (checked at load to lie
/// inside it).
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct BufferSlice {
    pub name: String,
    pub offset: u64,
    pub size: u64,
}

/// One copy of a copy pass, checked at load: every range and region lies
/// inside its resource.
#[derive(Clone, Debug, PartialEq, Eq)]
pub enum CopyPlan {
    Buffers {
        from: BufferSlice,
        to_buffer: String,
        to_offset: u64,
    },
    /// Zeros into a buffer range.
    Clear(BufferSlice),
    /// Zeros into a region of a texture or target.
    ClearImage(ImageRegion),
    /// Texel rows between a buffer (`bytes_per_row` apart, `rows_per_image`
    /// rows per layer) and a region of a texture or target.
    BufferToImage {
        buffer: String,
        layout: TexelLayout,
        image: ImageRegion,
    },
    ImageToBuffer {
        image: ImageRegion,
        buffer: String,
        layout: TexelLayout,
    },
    Images {
        from: ImageRegion,
        to: ImageRegion,
    },
}

/// A buffer's side of a copy with a texture.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct TexelLayout {
    pub offset: u64,
    pub bytes_per_row: u64,
    pub rows_per_image: u64,
}

/// A region of a texture's mip level (or of a target, whose only level
/// it is).
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct ImageRegion {
    pub image: Image,
    pub mip: u32,
    /// The first texel; `z` is the array layer or depth slice.
    pub origin: [u32; 3],
    pub extent: [u32; 3],
}

/// A texture or a target of the scene.
#[derive(Clone, Debug, PartialEq, Eq)]
pub enum Image {
    Texture(String),
    Target(String),
}

impl Scene {
    /// How many frames a render with `options` renders: theirs, else the
    /// scene's, else one.
    pub fn frames(&self, options: &super::settings::SceneOptions) -> u32 {
        match options.frames {
            0 => self.desc.frames.as_ref().map_or(1, |f| *f.get_ref()),
            n => n,
        }
    }

    /// Buffer `name`'s contents at frame `frame`, when its fields change
    /// from frame to frame (`None`: they do not).
    pub fn frame_bytes(&self, name: &str, frame: u32) -> Option<Vec<u8>> {
        let b = self.desc.buffers.get(name)?;
        if !b.fields.iter().any(super::uniform::Field::per_frame) {
            return None;
        }
        let ctx = super::uniform::Context {
            cameras: &self.desc.cameras,
            transforms: &self.desc.transforms,
            aspect: self.aspect,
            frame,
            frame_time: self.frame_time,
        };
        // Packed at load for frame 0: frame values cannot fail.
        let mut bytes = super::uniform::pack(&b.fields, &ctx).ok()?;
        if let Some(size) = &b.size {
            bytes.resize(*size.get_ref() as usize, 0);
        }
        Some(bytes)
    }
}

/// A compute pass, compiled and checked.
pub struct ComputePlan {
    /// `shader.wgsl: main`, for reports.
    pub label: String,
    pub shader_path: PathBuf,
    pub shader_source: String,
    pub entry_point: String,
    /// The override values the shader was compiled with.
    pub overrides: BTreeMap<String, f64>,
    pub program: Program,
    pub dispatch: DispatchSize,
    /// `(group, binding) -> resource`.
    pub bindings: BTreeMap<(u32, u32), Resource>,
}

/// Where an indirect draw's arguments are.
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct IndirectDraw {
    pub buffer: String,
    pub offset: u64,
    /// `drawIndexedIndirect` (five words) rather than `drawIndirect` (four).
    pub indexed: bool,
}

/// A compute pass's workgroup counts.
#[derive(Clone, Debug, PartialEq, Eq)]
pub enum DispatchSize {
    Direct([u32; 3]),
    /// Three `u32`s at byte `offset` of buffer `buffer`, read when the
    /// pass runs.
    Indirect {
        buffer: String,
        offset: u64,
    },
}

/// The owned parts of a [`crate::render::RenderPipeline`].
pub struct PipelineState {
    pub vertex_buffers: Vec<VertexBufferLayout>,
    pub primitive: PrimitiveState,
    pub depth_stencil: Option<DepthStencilState>,
    pub multisample: MultisampleState,
    pub targets: Vec<Option<ColorTargetState>>,
}

/// A loaded scene, ready to draw.
///
/// Everything is resolved and public (read it, do not change it): a second
/// renderer (the conformance side) can draw the same scene from these
/// fields alone.
pub struct Scene {
    /// The scene file, as given.
    pub path: PathBuf,
    pub description: Option<String>,
    /// The parsed file (pass attachments, clear values, viewport, scissor).
    pub desc: SceneFile,
    pub meshes: BTreeMap<String, MeshBuffers>,
    pub textures: BTreeMap<String, Texture>,
    pub samplers: BTreeMap<String, Sampler>,
    pub buffers: BTreeMap<String, Arc<GpuBuffer>>,
    pub targets: BTreeMap<String, TargetInfo>,
    /// The targets with initial contents (`file`), in the layout of
    /// [`super::file::TargetDesc::file`].
    pub target_contents: BTreeMap<String, Vec<u8>>,
    /// Per pass of `desc.passes`, its draws (none for a compute pass).
    pub passes: Vec<Vec<DrawPlan>>,
    /// The compute passes, by index in `desc.passes`.
    pub computes: BTreeMap<usize, ComputePlan>,
    /// The copy passes' copies, by index in `desc.passes`.
    pub copies: BTreeMap<usize, Vec<CopyPlan>>,
    /// Width over height of the scene's size (for cameras), and the
    /// seconds between frames.
    pub aspect: f32,
    pub frame_time: f32,
    /// Names trading contents after every frame.
    pub swaps: Vec<[String; 2]>,
    /// The targets the scene writes, in order.
    pub outputs: Vec<String>,
}

impl Scene {
    /// The buffers copy passes write that no shader writes (their bytes
    /// are compared as words, not through a WGSL type).
    pub fn copied_buffers(&self) -> std::collections::BTreeSet<&str> {
        let written = self.written_buffers();
        self.copies
            .values()
            .flatten()
            .filter_map(|c| match c {
                CopyPlan::Buffers { to_buffer, .. } => Some(to_buffer.as_str()),
                CopyPlan::Clear(s) => Some(s.name.as_str()),
                CopyPlan::ImageToBuffer { buffer, .. } => Some(buffer.as_str()),
                _ => None,
            })
            .filter(|b| !written.contains_key(b))
            .collect()
    }

    /// The buffers some shader of the scene writes (bound as `read_write`
    /// storage), each with the memory slot of the first pass that writes
    /// it: its WGSL variable and type.
    pub fn written_buffers(&self) -> BTreeMap<&str, &wgsim_vm::bytecode::MemorySlot> {
        use wgsim_vm::bytecode::MemoryKind;
        let mut out = BTreeMap::new();
        for (p, draws) in self.passes.iter().enumerate() {
            let programs = draws
                .iter()
                .flat_map(|d| {
                    std::iter::once((&d.vertex, &d.bindings))
                        .chain(d.fragment.as_ref().map(|f| (f, &d.bindings)))
                })
                .chain(self.computes.get(&p).map(|c| (&c.program, &c.bindings)));
            for (program, bindings) in programs {
                for slot in &program.memories {
                    if slot.kind != (MemoryKind::Storage { read_only: false }) {
                        continue;
                    }
                    // Typed from its first byte: whole-buffer bindings.
                    if let Some(Resource::Buffer {
                        name, offset: 0, ..
                    }) = slot.binding.and_then(|b| bindings.get(&b))
                    {
                        out.entry(name.as_str()).or_insert(slot);
                    }
                }
            }
        }
        out
    }
}
