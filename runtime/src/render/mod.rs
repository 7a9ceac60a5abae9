//! The render pipeline (WebGPU "Rendering Operations",
//! <https://www.w3.org/TR/webgpu/#rendering-operations>): draws of a
//! [`RenderPipeline`] into a [`Framebuffer`].
//!
//! The stages, each in a module named after its WebGPU section, in
//! pipeline order. A stage imports the output types of the stages before
//! it, never those after it; fragment processing drives output merging
//! per sample, whose modules import no stage (the imports form no cycle):
//!
//! | stage | module |
//! |---|---|
//! | input assembly: index buffers, restart, topologies | [`topology`] |
//! | input assembly: vertex formats | [`vertex_format`] |
//! | input assembly: vertex buffers, vertex fetch (re-exports the two above) | [`input_assembly`] |
//! | the varyings carried from the vertex to the fragment stage | [`interstage`] |
//! | vertex processing (warps of the VM) | [`vertex_processing`] |
//! | primitive assembly, clipping, culling, setup | [`primitive_assembly`] (over [`crate::raster`]) |
//! | rasterization (per tile, over [`crate::raster::coverage`]) | [`fragment_processing::shade_tile`] |
//! | fragment processing (warps of 2x2 quads) | [`fragment_processing`] |
//! | output merging: texel formats and codecs | [`texel_format`] |
//! | output merging: attachments (storage, load/store, resolve) | [`attachment`] |
//! | output merging: depth and stencil tests, depth bias | [`depth_stencil`] |
//! | output merging: blending | [`blend`] |
//! | output merging: per-target state and writes | [`merge`] |
//!
//! Beside them: [`bind`] (bind groups), [`capture`] (a debugger's hooks),
//! [`report`] (what a draw did), [`heatmap`] (heat maps of shading cost).
//! This module drives a draw through the stages ([`draw_with`], one step
//! per stage).
//!
//! **Only the work the draw needs** is assembled, before anything runs: a
//! varying is carried through clipping and interpolated only for the
//! components the fragment shader reads; flat ones are copied from the
//! provoking vertex; helper lanes only with derivatives; depth and stencil
//! work only with an attachment and a test that can fail or a write
//! ([`merge::MergeState`]); early tests when the shader cannot change the
//! outcome; per-sample shading only when the shader asks for it; no
//! fragment stage at all for depth-only pipelines.
//!
//! **Tiles and determinism:** after vertex processing and primitive
//! assembly (in draw order), the framebuffer is cut into horizontal bands
//! of [`TILE_ROWS`] rows; each band rasterizes and shades the primitives
//! that touch it, in draw order, into its own copy of the attachments, on
//! as many threads as the caller's rayon pool has. Every pixel belongs to
//! one band, so the image is bit-identical for every thread count and warp
//! width (storage-buffer writes from fragment shaders of different bands
//! are unordered, as WebGPU allows).
//!
//! **`@builtin(position)` in the fragment stage** (WGSL "Built-in Values",
//! as Vulkan's `FragCoord` and unlike D3D's `SV_Position`): `xy` is the
//! pixel centre (`x + 0.5, y + 0.5`), `z` the interpolated window depth,
//! `w` the interpolated `1 / w_clip`.

pub mod attachment;
pub mod bind;
pub mod blend;
pub mod capture;
pub mod depth_stencil;
pub mod fragment_processing;
pub mod heatmap;
pub mod input_assembly;
pub mod interstage;
pub mod merge;
pub mod primitive_assembly;
pub mod report;
pub mod texel_format;
pub mod topology;
pub mod vertex_format;
pub mod vertex_processing;

use crate::error::RuntimeError;
use crate::raster::varying::Interpolation;
use crate::raster::viewport::Viewport;
use crate::raster::{PixelBounds, RasterState, Rect, SubpixelBits};
use attachment::{ColorAttachment, DepthStencilAttachment};
use bind::{BindGroups, ProgramMemories};
use fragment_processing::{FragmentProgram, Tile, TileInputs};
use input_assembly::{
    index_sequence, Primitive as Assembled, VertexBufferBinding, VertexBufferLayout, VertexInput,
    VertexSequence,
};
use interstage::FragmentLayout;
use merge::MergeState;
use primitive_assembly::Primitive;
use rayon::prelude::*;
use std::collections::HashMap;
use std::time::Instant;
use vertex_processing::Vertices;
use wgpu_types::{
    ColorTargetState, DepthStencilState, IndexFormat, MultisampleState, PrimitiveState,
    PrimitiveTopology,
};
use wgsim_vm::bytecode::{Program, Stage};
use wgsim_vm::exec::{ExecOptions, Memory, DEFAULT_BUDGET, WIDTHS};
use wgsim_vm::texture::{NoTextures, TextureUnit};

pub use report::{DrawReport, PixelHeat, StageTimes, StagesRun};

/// Rows per tile band.
pub const TILE_ROWS: u32 = 32;

/// A render pipeline (WebGPU's `GPURenderPipelineDescriptor`).
#[derive(Clone, Debug)]
pub struct RenderPipeline<'a> {
    pub vertex: &'a Program,
    /// `None`: a depth-only pipeline (shadow maps).
    pub fragment: Option<&'a Program>,
    pub vertex_buffers: Vec<VertexBufferLayout>,
    pub primitive: PrimitiveState,
    pub depth_stencil: Option<DepthStencilState>,
    pub multisample: MultisampleState,
    /// One per colour attachment of the pass.
    pub targets: Vec<Option<ColorTargetState>>,
}

/// The index buffer of an indexed draw.
#[derive(Clone, Copy, Debug)]
pub struct IndexBuffer<'a> {
    pub format: IndexFormat,
    pub data: &'a [u8],
    pub offset: u64,
    /// Added to every index.
    pub base_vertex: i32,
}

/// One draw call: `draw(vertices, instances)` or, with an index buffer,
/// `drawIndexed(indices = vertices, instances, base_vertex)`.
#[derive(Clone)]
pub struct DrawCall<'a> {
    pub vertices: std::ops::Range<u32>,
    pub instances: std::ops::Range<u32>,
    pub index_buffer: Option<IndexBuffer<'a>>,
    pub vertex_buffers: &'a [VertexBufferBinding<'a>],
    pub bind_groups: &'a BindGroups,
    /// The texture unit serving the vertex stage's texture bindings.
    pub vertex_textures: &'a dyn TextureUnit,
    /// The texture unit serving the fragment stage's texture bindings.
    pub fragment_textures: &'a dyn TextureUnit,
}

/// Render pass state set between draws (`setViewport`, `setScissorRect`,
/// `setBlendConstant`, `setStencilReference`).
#[derive(Clone, Copy, Debug, Default)]
pub struct PassState {
    /// The whole target when `None`.
    pub viewport: Option<Viewport>,
    pub scissor: Option<Rect>,
    pub blend_constant: [f64; 4],
    pub stencil_reference: u32,
}

/// The attachments a draw renders into (all the same size and sample count).
pub struct Framebuffer<'a> {
    pub colors: Vec<Option<&'a mut ColorAttachment>>,
    pub depth_stencil: Option<&'a mut DepthStencilAttachment>,
}

impl Framebuffer<'_> {
    /// Width, height and samples, checked to agree.
    fn extent(&self) -> Result<(u32, u32, u32), RuntimeError> {
        let mut extents = self
            .colors
            .iter()
            .flatten()
            .map(|a| (a.width(), a.height(), a.samples()))
            .chain(
                self.depth_stencil
                    .iter()
                    .map(|d| (d.width(), d.height(), d.samples())),
            );
        let first = extents.next().ok_or_else(|| RuntimeError::Render {
            message: "a render pass needs at least one attachment".into(),
        })?;
        if let Some(other) = extents.find(|e| *e != first) {
            return Err(RuntimeError::Render {
                message: format!(
                    "attachments differ in size or sample count: {}x{} with {} samples and {}x{} with {}",
                    first.0, first.1, first.2, other.0, other.1, other.2
                ),
            });
        }
        Ok(first)
    }
}

/// Knobs of a draw.
#[derive(Clone, Debug)]
pub struct RenderOptions {
    /// Lanes per warp (1, 2, 4, 8, 16, 32 or 64), for both shader stages
    /// (fragment shaders with derivatives use at least 4).
    pub warp_size: usize,
    /// Instruction budget per invocation (a warp from its start to the
    /// program's end); `0` for no limit.
    pub budget: u64,
    /// Stop early once requested (a timeout, Ctrl-C): checked by the
    /// VM where loops iterate and between vertex warps and tiles.
    pub stop: Option<std::sync::Arc<wgsim_vm::exec::Stop>>,
    /// Counts the tiles of each draw as they are shaded.
    pub progress: Option<std::sync::Arc<crate::progress::Progress>>,
    /// Fractional bits of the rasterizer's fixed-point positions.
    pub subpixel_bits: SubpixelBits,
    /// Shade tiles on the current rayon pool (otherwise on this thread).
    pub parallel: bool,
    /// Keep per-pixel shading counters ([`DrawReport::heat`]).
    pub heat: bool,
    /// Interpolate perspective varyings linearly in screen space (affine
    /// texture mapping), a deliberate approximation for accuracy studies.
    pub affine: bool,
    /// How float built-ins are computed in both shader stages.
    pub math: wgsim_vm::precision::MathMode,
}

impl Default for RenderOptions {
    fn default() -> Self {
        RenderOptions {
            warp_size: 32,
            budget: DEFAULT_BUDGET,
            stop: None,
            progress: None,
            subpixel_bits: SubpixelBits::LAVAPIPE,
            parallel: true,
            heat: false,
            affine: false,
            math: wgsim_vm::precision::MathMode::default(),
        }
    }
}

/// Draw `call` with `pipeline` into `framebuffer`.
pub fn draw(
    pipeline: &RenderPipeline,
    call: &DrawCall,
    pass: &PassState,
    framebuffer: &mut Framebuffer,
    options: &RenderOptions,
) -> Result<DrawReport, RuntimeError> {
    draw_with(
        pipeline,
        call,
        pass,
        framebuffer,
        options,
        &capture::DrawHooks::none(),
    )
}

/// [`draw`] with a debugger's `hooks` (pixel history, captured warps,
/// a fragment warp runner).
///
/// The draw is checked and its fixed-function state decided first (so
/// that every error comes before any work), then each stage runs in
/// pipeline order, one step each: [`assemble_input`],
/// [`process_vertices`], [`assemble_primitives`], and, per tile,
/// rasterization, fragment processing and output merging
/// ([`shade_tiles`]).
pub fn draw_with(
    pipeline: &RenderPipeline,
    call: &DrawCall,
    pass: &PassState,
    framebuffer: &mut Framebuffer,
    options: &RenderOptions,
    hooks: &capture::DrawHooks,
) -> Result<DrawReport, RuntimeError> {
    let started = Instant::now();
    let (vertex, fragment) = (pipeline.vertex, pipeline.fragment);
    let (width, height, samples) = check_draw(pipeline, framebuffer, options)?;
    let viewport = pass.viewport.unwrap_or(Viewport::covering(width, height));
    let merge = merge_state(pipeline, pass, framebuffer, &viewport)?;
    let layout = fragment_layout(pipeline, options, hooks)?;
    let input = VertexInput::new(vertex, &pipeline.vertex_buffers)?;
    let vertex_memory = ProgramMemories::new(vertex, call.bind_groups)?;
    let fragment_memory = match fragment {
        Some(f) => Some(ProgramMemories::new(f, call.bind_groups)?),
        None => None,
    };
    let state = raster_state(pipeline, pass, (width, height, samples), options)?;
    if let Some(checks) = hooks.checks {
        let (v, f) = (
            vertex_memory.identities(),
            fragment_memory.as_ref().map(ProgramMemories::identities),
        );
        crate::check::render::lock(checks)
            .begin_draw(
                call.instances.clone(),
                (vertex, (&v, call.vertex_textures)),
                fragment
                    .zip(f.as_deref())
                    .map(|(p, m)| (p, (m, call.fragment_textures))),
            )
            .map_err(|message| RuntimeError::Render {
                message: format!("--check: {message}"),
            })?;
    }
    let draw = Draw {
        pipeline,
        call,
        options,
        hooks,
        exec: ExecOptions {
            budget: options.budget,
            step_limit: None,
            profile: false,
            stop: options.stop.clone(),
        },
    };
    let mut report = DrawReport::default();

    let t = Instant::now();
    let sequence = assemble_input(&draw, &input)?;
    report.times.primitive += t.elapsed();

    let t = Instant::now();
    let vertex_slices = vertex_memory.slices();
    let vertices = process_vertices(
        &draw,
        &input,
        &vertex_slices,
        &layout,
        &sequence,
        &mut report,
    )?;
    report.times.vertex = t.elapsed();

    let t = Instant::now();
    let primitives = assemble_primitives(
        &draw,
        (&state, viewport, &layout),
        &merge,
        &vertices,
        &sequence,
        &mut report,
    );
    report.times.primitive += t.elapsed();
    if let Some(checks) = hooks.checks {
        crate::check::render::lock(checks)
            .primitives(primitives.len())
            .map_err(|message| RuntimeError::Render {
                message: format!("--check: {message}"),
            })?;
    }

    let fragment_slices: Vec<Memory> = fragment_memory
        .as_ref()
        .map(|m| m.slices())
        .unwrap_or_default();
    let fragment_program = fragment_program(&draw, &layout, &fragment_slices)?;
    report.stages = stages_run(
        pipeline,
        framebuffer,
        &merge,
        fragment_program.as_ref(),
        &report,
    );
    let inputs = TileInputs {
        fragment: fragment_program.as_ref(),
        merge: &merge,
        primitives: &primitives,
        vertices: &vertices,
        state: &state,
        sample_mask: pipeline.multisample.mask as u32,
        alpha_to_coverage: pipeline.multisample.alpha_to_coverage_enabled,
        depth_range: viewport.depth_range(),
        hooks,
    };
    shade_tiles(&inputs, framebuffer, (width, height), options, &mut report)?;
    report.times.total = started.elapsed();
    Ok(report)
}

/// What every step of a draw reads: its arguments and the VM's options.
struct Draw<'a> {
    pipeline: &'a RenderPipeline<'a>,
    call: &'a DrawCall<'a>,
    options: &'a RenderOptions,
    hooks: &'a capture::DrawHooks<'a>,
    exec: ExecOptions,
}

/// The draw's vertex sequence after input assembly: the distinct vertex
/// indices (each shaded once per instance) and the primitives, made of
/// positions in the sequence.
struct AssembledInput {
    /// Distinct vertex indices in first-use order.
    distinct: Vec<u32>,
    /// Each sequence position's slot in `distinct` (`u32::MAX`: a restart).
    slot_of: Vec<u32>,
    primitives: Vec<Assembled>,
}

/// The stages and state must fit together and the framebuffer: the
/// framebuffer's width, height and samples.
fn check_draw(
    pipeline: &RenderPipeline,
    framebuffer: &Framebuffer,
    options: &RenderOptions,
) -> Result<(u32, u32, u32), RuntimeError> {
    check_stage(pipeline.vertex, Stage::Vertex)?;
    if let Some(f) = pipeline.fragment {
        check_stage(f, Stage::Fragment)?;
    }
    if !WIDTHS.contains(&options.warp_size) {
        return Err(RuntimeError::Render {
            message: format!(
                "unsupported warp size {} (one of {WIDTHS:?})",
                options.warp_size
            ),
        });
    }
    let (width, height, samples) = framebuffer.extent()?;
    if framebuffer.colors.len() != pipeline.targets.len() {
        return Err(RuntimeError::Render {
            message: format!(
                "the pipeline has {} colour targets but the pass {} colour attachments",
                pipeline.targets.len(),
                framebuffer.colors.len()
            ),
        });
    }
    if samples != pipeline.multisample.count {
        return Err(RuntimeError::Render {
            message: format!(
                "the pipeline's multisample count is {} but the attachments have {samples} samples",
                pipeline.multisample.count
            ),
        });
    }
    check_formats(pipeline, framebuffer)?;
    Ok((width, height, samples))
}

/// Output merging's state for the pipeline and pass, checked against the
/// attachments.
fn merge_state(
    pipeline: &RenderPipeline,
    pass: &PassState,
    framebuffer: &Framebuffer,
    viewport: &Viewport,
) -> Result<MergeState, RuntimeError> {
    let merge = MergeState::new(
        &pipeline.targets,
        pipeline.depth_stencil.as_ref(),
        pass.blend_constant,
        pass.stencil_reference,
    )?
    .with_depth_range(viewport.min_depth, viewport.max_depth)?;
    // Dual-source blending (WebGPU's `dual-source-blending`): one colour
    // target, and a fragment shader with both `@blend_src` outputs.
    if let Some((t, factor)) = merge.second_source_target() {
        if pipeline.targets.len() > 1 {
            return Err(RuntimeError::Render {
                message: format!(
                    "colour target {t}: {factor} blends with a second source colour, which WebGPU \
                 allows only with one colour target, not {}",
                    pipeline.targets.len()
                ),
            });
        }
        let second = pipeline.fragment.is_some_and(|f| {
            f.outputs
                .iter()
                .any(|o| o.binding == wgsim_vm::bytecode::IoBinding::SecondBlendSource)
        });
        if !second {
            return Err(RuntimeError::Render {
                message: format!(
                    "colour target {t}: {factor} blends with a second source colour, but the \
                 fragment shader has no `@location(0) @blend_src(1)` output"
                ),
            });
        }
    }
    check_output_types(pipeline.fragment, &pipeline.targets)?;
    for (t, att) in framebuffer.colors.iter().enumerate() {
        if let Some(att) = att {
            merge.check_color_attachment(t, att)?;
        }
    }
    if let Some(att) = &framebuffer.depth_stencil {
        if pipeline.depth_stencil.is_some() {
            merge.check_depth_stencil_attachment(att)?;
        }
    }
    Ok(merge)
}

/// WebGPU's "validating GPUFragmentState": each colour output's scalar
/// type suits its target's format (a float format takes `f32` or `f16`, a
/// `uint` one `u32`, a `sint` one `i32`).
pub fn check_output_types(
    fragment: Option<&Program>,
    targets: &[Option<ColorTargetState>],
) -> Result<(), RuntimeError> {
    use wgsim_vm::bytecode::{IoBinding, ScalarKind};
    let Some(fragment) = fragment else {
        return Ok(());
    };
    for o in &fragment.outputs {
        let IoBinding::Location(l) = o.binding else {
            continue;
        };
        let Some(Some(target)) = targets.get(l as usize) else {
            continue;
        };
        let (ok, wanted) = match target.format.sample_type(None, None) {
            Some(wgpu_types::TextureSampleType::Uint) => (o.kind == ScalarKind::Uint, "u32"),
            Some(wgpu_types::TextureSampleType::Sint) => (o.kind == ScalarKind::Sint, "i32"),
            _ => (o.kind.is_float(), "f32 or f16"),
        };
        if !ok {
            let name = if o.name.is_empty() {
                String::new()
            } else {
                format!(" `{}`", o.name)
            };
            return Err(RuntimeError::Render {
                message: format!(
                    "colour target {l} ({:?}) takes {wanted} values, but the fragment shader's \
                     @location({l}) output{name} is {}",
                    target.format,
                    o.kind.wgsl_name()
                ),
            });
        }
    }
    Ok(())
}

/// The varyings the draw carries from the vertex to the fragment stage.
fn fragment_layout(
    pipeline: &RenderPipeline,
    options: &RenderOptions,
    hooks: &capture::DrawHooks,
) -> Result<FragmentLayout, RuntimeError> {
    // A debugged fragment sees every input interpolated, read or not.
    let debugged = hooks.pixel.is_some() || hooks.fragment_runner.is_some();
    let mut layout = FragmentLayout::with_components(pipeline.vertex, pipeline.fragment, debugged)?;
    if options.affine {
        for v in &mut layout.smooth {
            if v.interpolation == Interpolation::Perspective {
                v.interpolation = Interpolation::Linear;
            }
        }
    }
    Ok(layout)
}

/// The rasterizer's state: the target, the facing and culling, the scissor.
fn raster_state(
    pipeline: &RenderPipeline,
    pass: &PassState,
    (width, height, samples): (u32, u32, u32),
    options: &RenderOptions,
) -> Result<RasterState, RuntimeError> {
    let mut state = RasterState::new(width, height, samples, options.subpixel_bits)
        .map_err(|e| RuntimeError::Render {
            message: format!("render target: {e}"),
        })?
        .with_front_face(pipeline.primitive.front_face)
        .with_cull_mode(pipeline.primitive.cull_mode);
    if let Some(s) = pass.scissor {
        state = state.with_scissor(s);
    }
    Ok(state)
}

/// Input assembly: the vertex sequence, its distinct vertices and its
/// primitives.
fn assemble_input(draw: &Draw, input: &VertexInput) -> Result<AssembledInput, RuntimeError> {
    let (pipeline, call) = (draw.pipeline, draw.call);
    let topology = pipeline.primitive.topology;
    let strip = matches!(
        topology,
        PrimitiveTopology::LineStrip | PrimitiveTopology::TriangleStrip
    );
    let sequence = match call.index_buffer {
        Some(ib) => {
            if let Some(f) = pipeline.primitive.strip_index_format {
                if f != ib.format {
                    return Err(RuntimeError::Render {
                        message: format!(
                            "the pipeline's strip index format is {f:?} but the index buffer is {:?}",
                            ib.format
                        ),
                    });
                }
            }
            input.validate_draw(call.vertex_buffers, 0..0, call.instances.clone())?;
            VertexSequence::Indexed(index_sequence(
                ib.format,
                ib.data,
                ib.offset,
                call.vertices.clone(),
                ib.base_vertex,
                strip,
            )?)
        }
        None => {
            input.validate_draw(
                call.vertex_buffers,
                call.vertices.clone(),
                call.instances.clone(),
            )?;
            VertexSequence::Sequential(call.vertices.clone())
        }
    };
    // Distinct vertex indices in first-use order, and each sequence
    // position's slot among them.
    let mut distinct: Vec<u32> = Vec::new();
    let mut slot_of: Vec<u32> = Vec::with_capacity(sequence.len());
    match &sequence {
        VertexSequence::Sequential(r) => {
            distinct.extend(r.clone());
            slot_of.extend(0..r.len() as u32);
        }
        VertexSequence::Indexed(seq) => {
            let mut seen: HashMap<u32, u32> = HashMap::new();
            for index in seq {
                slot_of.push(match index {
                    Some(i) => *seen.entry(*i).or_insert_with(|| {
                        distinct.push(*i);
                        distinct.len() as u32 - 1
                    }),
                    None => u32::MAX,
                });
            }
        }
    }
    let primitives = sequence.primitives(topology);
    Ok(AssembledInput {
        distinct,
        slot_of,
        primitives,
    })
}

/// Vertex processing: each distinct vertex once per instance.
fn process_vertices(
    draw: &Draw,
    input: &VertexInput,
    memories: &[Memory],
    layout: &FragmentLayout,
    sequence: &AssembledInput,
    report: &mut DrawReport,
) -> Result<Vertices, RuntimeError> {
    let stage = vertex_processing::VertexStage {
        math: draw.options.math,
        program: draw.pipeline.vertex,
        input,
        buffers: draw.call.vertex_buffers,
        memories,
        textures: draw.call.vertex_textures,
        exec: draw.exec.clone(),
        width: draw.options.warp_size,
        capture: draw.hooks.vertex.map(|v| (v, draw.hooks)),
        checks: draw.hooks.checks,
    };
    vertex_processing::shade(
        &stage,
        layout,
        &sequence.distinct,
        draw.call.instances.clone(),
        report,
    )
}

/// Primitive assembly, clipping, culling and setup, in draw order, then
/// each polygon's depth bias.
fn assemble_primitives(
    draw: &Draw,
    (state, viewport, layout): (&RasterState, Viewport, &FragmentLayout),
    merge: &MergeState,
    vertices: &Vertices,
    sequence: &AssembledInput,
    report: &mut DrawReport,
) -> Vec<Primitive> {
    let depth_clip = !draw.pipeline.primitive.unclipped_depth;
    let mut assembler = primitive_assembly::Assembler::new(state, viewport, depth_clip, layout);
    let mut primitives = Vec::new();
    let per_instance = sequence.distinct.len();
    for k in 0..draw.call.instances.len() {
        let slot = |pos: u32| k * per_instance + sequence.slot_of[pos as usize] as usize;
        // `primitive_index` counts the primitives of each instance.
        for (a, index) in sequence.primitives.iter().zip(0..=u32::MAX) {
            let out = &mut primitives;
            match *a {
                Assembled::Triangle(v) => {
                    assembler.triangle(vertices, v.map(slot), index, out, report)
                }
                Assembled::Line(v) => assembler.line(vertices, v.map(slot), index, out, report),
                Assembled::Point(v) => assembler.point(vertices, slot(v), index, out, report),
            }
        }
    }
    if merge.depth_bias_enabled() {
        // Vulkan "Depth Bias": per polygon, from the depth plane's largest
        // slope and (for float formats) the largest depth of its vertices.
        for p in primitives.iter_mut().filter(|p| p.edges.len() == 3) {
            let plane = p.interpolator.depth_plane();
            let slope = plane.dadx.abs().max(plane.dady.abs());
            let max_depth = p.max_vertex_depth;
            p.depth_bias = merge.depth_bias(slope, max_depth);
        }
    }
    primitives
}

/// The fragment stage of the draw, decided once for every tile (`None`:
/// a depth-only pipeline).
fn fragment_program<'a>(
    draw: &Draw<'a>,
    layout: &'a FragmentLayout,
    memories: &'a [Memory<'a>],
) -> Result<Option<FragmentProgram<'a>>, RuntimeError> {
    let Some(f) = draw.pipeline.fragment else {
        return Ok(None);
    };
    let writes: Vec<bool> = draw
        .pipeline
        .targets
        .iter()
        .map(|t| t.as_ref().is_some_and(|t| !t.write_mask.is_empty()))
        .collect();
    Ok(Some(
        FragmentProgram::new(
            f,
            layout,
            &writes,
            memories,
            draw.call.fragment_textures,
            draw.exec.clone(),
            draw.options.warp_size,
        )?
        .with_math(draw.options.math),
    ))
}

/// Which optional stages the draw runs (`--stats`).
fn stages_run(
    pipeline: &RenderPipeline,
    framebuffer: &Framebuffer,
    merge: &MergeState,
    fragment: Option<&FragmentProgram>,
    report: &DrawReport,
) -> StagesRun {
    let has_depth = framebuffer.depth_stencil.is_some();
    let samples = pipeline.multisample.count;
    StagesRun {
        fragment_shader: fragment.is_some(),
        helper_lanes: fragment.is_some_and(|f| f.helpers),
        early_tests: has_depth
            && merge.depth_stencil_enabled()
            && fragment.is_none_or(|f| f.early_tests()),
        depth: has_depth && merge.depth_test_enabled(),
        stencil: has_depth && merge.stencil_enabled(),
        blending: (0..pipeline.targets.len()).any(|t| merge.blending(t)),
        multisample: samples > 1,
        per_sample_shading: samples > 1 && fragment.is_some_and(|f| f.per_sample),
        clipping_planes: report.clipped > 0,
    }
}

/// Rasterization, fragment processing and output merging, per band of
/// [`TILE_ROWS`] rows: each band gets the primitives that touch it (in
/// draw order) and a copy of its rows of the attachments, is shaded (in
/// parallel with `options.parallel`), and is copied back.
fn shade_tiles(
    inputs: &TileInputs,
    framebuffer: &mut Framebuffer,
    (width, height): (u32, u32),
    options: &RenderOptions,
    report: &mut DrawReport,
) -> Result<(), RuntimeError> {
    let bands = height.div_ceil(TILE_ROWS);
    let mut lists: Vec<Vec<u32>> = vec![Vec::new(); bands as usize];
    for (i, p) in inputs.primitives.iter().enumerate() {
        for b in p.bounds.y0 / TILE_ROWS..=p.bounds.y1 / TILE_ROWS {
            lists[b as usize].push(i as u32);
        }
    }
    let mut tiles: Vec<(Tile, Vec<u32>)> = Vec::new();
    for (b, list) in lists.into_iter().enumerate() {
        if list.is_empty() {
            continue;
        }
        let bounds = PixelBounds {
            x0: 0,
            y0: b as u32 * TILE_ROWS,
            x1: width - 1,
            y1: ((b as u32 + 1) * TILE_ROWS).min(height) - 1,
        };
        tiles.push((extract_tile(framebuffer, bounds, options.heat)?, list));
    }
    if let Some(p) = &options.progress {
        p.add_work(tiles.len() as u64);
    }
    let run = |(tile, list): &mut (Tile, Vec<u32>)| {
        let mut r = DrawReport::default();
        let result = fragment_processing::shade_tile(inputs, list, tile, &mut r).map(|()| r);
        if let Some(p) = &options.progress {
            p.advance(1);
        }
        result
    };
    // Checked tiles are shaded in order, on this thread (the checkers'
    // reports do not depend on the order, but one lock taken by every
    // warp would make threads wait anyway).
    let parallel = options.parallel && inputs.hooks.checks.is_none();
    let results: Vec<Result<DrawReport, RuntimeError>> = if parallel {
        tiles.par_iter_mut().map(run).collect()
    } else {
        tiles.iter_mut().map(run).collect()
    };
    for r in results {
        report.add_tile(&r?);
    }
    let mut heat = options
        .heat
        .then(|| vec![PixelHeat::default(); (width * height) as usize]);
    for (tile, _) in tiles {
        insert_tile(framebuffer, &tile, heat.as_deref_mut());
    }
    report.heat = heat;
    Ok(())
}

fn check_stage(program: &Program, expected: Stage) -> Result<(), RuntimeError> {
    if program.stage != expected {
        return Err(RuntimeError::ExpectedStage {
            entry: program.entry.clone(),
            stage: program.stage,
            expected,
        });
    }
    Ok(())
}

/// The pipeline's target and depth formats must be the attachments'.
fn check_formats(pipeline: &RenderPipeline, fb: &Framebuffer) -> Result<(), RuntimeError> {
    for (i, (target, att)) in pipeline.targets.iter().zip(&fb.colors).enumerate() {
        match (target, att) {
            (Some(t), Some(a)) if a.format().texture_format() != t.format => {
                return Err(RuntimeError::Render {
                    message: format!(
                        "colour target {i} is {:?} in the pipeline but the attachment is {:?}",
                        t.format,
                        a.format().texture_format()
                    ),
                })
            }
            (Some(_), None) => {
                return Err(RuntimeError::Render {
                    message: format!("colour target {i} has no attachment"),
                })
            }
            _ => {}
        }
    }
    match (&pipeline.depth_stencil, &fb.depth_stencil) {
        (Some(ds), Some(a)) if a.format().texture_format() != ds.format => {
            Err(RuntimeError::Render {
                message: format!(
                    "the pipeline's depth-stencil format is {:?} but the attachment is {:?}",
                    ds.format,
                    a.format().texture_format()
                ),
            })
        }
        (Some(ds), None) => Err(RuntimeError::Render {
            message: format!(
                "the pipeline has depth-stencil state ({:?}) but the pass no depth-stencil attachment",
                ds.format
            ),
        }),
        _ => Ok(()),
    }
}

/// A copy of the framebuffer's rows `bounds.y0..=bounds.y1`.
fn extract_tile(fb: &Framebuffer, bounds: PixelBounds, heat: bool) -> Result<Tile, RuntimeError> {
    let rows = bounds.height();
    let mut colors = Vec::with_capacity(fb.colors.len());
    for att in &fb.colors {
        colors.push(match att {
            Some(a) => {
                let mut local = ColorAttachment::new(
                    a.format().texture_format(),
                    a.width(),
                    rows,
                    a.samples(),
                )?;
                let row = a.width() as usize * a.samples() as usize * a.format().texel_size();
                let start = bounds.y0 as usize * row;
                local
                    .bytes_mut()
                    .copy_from_slice(&a.bytes()[start..start + rows as usize * row]);
                Some(local)
            }
            None => None,
        });
    }
    let depth = match &fb.depth_stencil {
        Some(d) => {
            let mut local = DepthStencilAttachment::new(
                d.format().texture_format(),
                d.width(),
                rows,
                d.samples(),
            )?;
            let row = d.width() as usize * d.samples() as usize;
            let start = bounds.y0 as usize * row;
            let (depth, stencil) = local.planes_mut();
            if !depth.is_empty() {
                depth.copy_from_slice(&d.depth()[start..start + rows as usize * row]);
            }
            if !stencil.is_empty() {
                stencil.copy_from_slice(&d.stencil()[start..start + rows as usize * row]);
            }
            Some(local)
        }
        None => None,
    };
    Ok(Tile {
        bounds,
        colors,
        depth,
        heat: heat.then(|| vec![PixelHeat::default(); (bounds.width() * rows) as usize]),
        shaded: vec![0; ((bounds.width() * rows) as usize).div_ceil(64)],
    })
}

/// Copy a finished tile back.
fn insert_tile(fb: &mut Framebuffer, tile: &Tile, heat: Option<&mut [PixelHeat]>) {
    let rows = tile.bounds.height() as usize;
    for (att, local) in fb.colors.iter_mut().zip(&tile.colors) {
        if let (Some(a), Some(l)) = (att, local) {
            let row = a.width() as usize * a.samples() as usize * a.format().texel_size();
            let start = tile.bounds.y0 as usize * row;
            a.bytes_mut()[start..start + rows * row].copy_from_slice(l.bytes());
        }
    }
    if let (Some(d), Some(l)) = (fb.depth_stencil.as_mut(), tile.depth.as_ref()) {
        let row = d.width() as usize * d.samples() as usize;
        let start = tile.bounds.y0 as usize * row;
        let (depth, stencil) = d.planes_mut();
        if !depth.is_empty() {
            depth[start..start + rows * row].copy_from_slice(l.depth());
        }
        if !stencil.is_empty() {
            stencil[start..start + rows * row].copy_from_slice(l.stencil());
        }
    }
    if let (Some(all), Some(local)) = (heat, tile.heat.as_ref()) {
        let row = tile.bounds.width() as usize;
        let start = tile.bounds.y0 as usize * row;
        all[start..start + rows * row].copy_from_slice(local);
    }
}

/// Draw `vertex_count` vertices of a bare shader (no vertex buffers, no
/// bindings) as a triangle list into `target` with default state: the
/// quickest way to look at a shader (`wgsim render SHADER.wgsl`).
pub fn draw_bare(
    vertex: &Program,
    fragment: &Program,
    vertex_count: u32,
    target: &mut ColorAttachment,
    options: &RenderOptions,
) -> Result<DrawReport, RuntimeError> {
    draw_bare_with(
        vertex,
        fragment,
        vertex_count,
        target,
        options,
        &capture::DrawHooks::none(),
    )
}

/// [`draw_bare`] with a debugger's `hooks`.
pub fn draw_bare_with(
    vertex: &Program,
    fragment: &Program,
    vertex_count: u32,
    target: &mut ColorAttachment,
    options: &RenderOptions,
    hooks: &capture::DrawHooks,
) -> Result<DrawReport, RuntimeError> {
    for program in [vertex, fragment] {
        let bound = program
            .memories
            .iter()
            .filter_map(|m| m.binding.map(|b| (b, m.name.clone(), m.type_name.clone())))
            .chain(
                program
                    .textures
                    .iter()
                    .map(|t| (t.binding, t.name.clone(), t.type_name.clone())),
            )
            .chain(
                program
                    .samplers
                    .iter()
                    .map(|s| (s.binding, s.name.clone(), "sampler".to_string())),
            )
            .next();
        if let Some(((group, binding), name, type_name)) = bound {
            return Err(RuntimeError::UnboundResource {
                file: program.debug.file.clone(),
                entry: program.entry.clone(),
                group,
                binding,
                name,
                type_name,
            });
        }
    }
    let pipeline = RenderPipeline {
        vertex,
        fragment: Some(fragment),
        vertex_buffers: Vec::new(),
        primitive: PrimitiveState::default(),
        depth_stencil: None,
        multisample: MultisampleState {
            count: target.samples(),
            ..MultisampleState::default()
        },
        targets: vec![Some(ColorTargetState {
            format: target.format().texture_format(),
            blend: None,
            write_mask: wgpu_types::ColorWrites::ALL,
        })],
    };
    let groups = BindGroups::new();
    let call = DrawCall {
        vertices: 0..vertex_count,
        instances: 0..1,
        index_buffer: None,
        vertex_buffers: &[],
        bind_groups: &groups,
        vertex_textures: &NoTextures,
        fragment_textures: &NoTextures,
    };
    let mut fb = Framebuffer {
        colors: vec![Some(target)],
        depth_stencil: None,
    };
    draw_with(
        &pipeline,
        &call,
        &PassState::default(),
        &mut fb,
        options,
        hooks,
    )
}
