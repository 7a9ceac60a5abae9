//! The render pipeline (WebGPU "Rendering Operations",
//! <https://www.w3.org/TR/webgpu/#rendering-operations>): one draw of a
//! vertex and a fragment [`Program`] into one colour target.
//!
//! This first slice draws `vertex_count` vertices with no vertex buffers,
//! topology triangle-list, into an `rgba8unorm` [`Target`], no blending, no
//! depth, one sample per pixel, no bind groups. The stages, each in a module
//! named after its WebGPU section:
//!
//! | stage | module |
//! |---|---|
//! | vertex processing (warps of the VM) | [`vertex_processing`] |
//! | primitive assembly, clipping, culling, setup | [`primitive_assembly`] (over [`crate::raster`]) |
//! | rasterization and interpolation | [`rasterization`] (over [`crate::raster::coverage`]) |
//! | fragment processing (warps of 2x2 quads) | [`fragment_processing`] |
//! | output merging (`rgba8unorm`, PNG) | [`output_merging`] |
//!
//! **Only the work the shaders need:** a varying is carried through
//! clipping and interpolated only for the components the fragment shader
//! reads (an instruction mentions the input's register); flat ones are
//! copied from the provoking vertex, never interpolated.
//!
//! **Determinism:** everything runs on one thread, lanes are independent,
//! and the output merger writes fragments in primitive order and, within a
//! primitive, in the rasterizer's quad order. The image is bit-identical for
//! every warp width.
//!
//! **Fragment warps:** a warp of `W >= 4` lanes holds `W/4` quads (lanes
//! `4q..4q+3` are quad `q`'s top-left, top-right, bottom-left, bottom-right
//! pixels, quads of consecutive primitives may share a warp); with `W < 4` a
//! quad spans `4/W` warps. Uncovered pixels of a quad are inactive lanes
//! (no helper invocations yet: the compiler has no derivatives).
//!
//! **`@builtin(position)` in the fragment stage** (WGSL "Built-in Values",
//! as Vulkan's `FragCoord` and unlike D3D's `SV_Position`): `xy` is the
//! pixel centre (`x + 0.5, y + 0.5`), `z` the interpolated window depth,
//! `w` the interpolated `1 / w_clip`.

pub mod attachment;
pub mod fragment_processing;
pub mod merge;
pub mod output_merging;
pub mod primitive_assembly;
pub mod rasterization;
pub mod vertex_processing;

use std::time::{Duration, Instant};

use crate::error::RuntimeError;
use crate::raster::{RasterState, SubpixelBits};
use wgsim_vm::bytecode::{BuiltIn, IoBinding, MemoryKind, Program, Stage};
use wgsim_vm::exec::{ExecOptions, Memory, Stats, DEFAULT_BUDGET, WIDTHS};

pub use output_merging::Target;

/// Knobs of a draw.
#[derive(Clone, Copy, Debug)]
pub struct RenderOptions {
    /// Lanes per warp (1, 2, 4, 8, 16, 32 or 64), for both shader stages.
    pub warp_size: usize,
    /// Instruction budget per warp run.
    pub budget: u64,
}

impl Default for RenderOptions {
    fn default() -> Self {
        RenderOptions {
            warp_size: 32,
            budget: DEFAULT_BUDGET,
        }
    }
}

/// Wall-clock time of each stage of a draw.
#[derive(Clone, Copy, Debug, Default)]
pub struct StageTimes {
    pub vertex: Duration,
    /// Primitive assembly, clipping, culling, triangle and plane setup.
    pub primitive: Duration,
    /// Coverage: quads out of the rasterizer.
    pub rasterization: Duration,
    /// Fragment input setup (interpolation) and fragment shader runs.
    pub fragment: Duration,
    pub output: Duration,
    pub total: Duration,
}

/// What a draw did.
#[derive(Clone, Debug, Default)]
pub struct DrawReport {
    /// Vertex shader invocations.
    pub vertices: u64,
    /// Triangles assembled (a trailing incomplete one is dropped).
    pub triangles: u64,
    /// Triangles cut by a clip plane (and drawn in part).
    pub clipped: u64,
    /// Triangles dropped by clipping (entirely outside, or clipped away).
    pub clip_rejected: u64,
    /// Fan triangles removed by the cull mode.
    pub culled: u64,
    /// Fan triangles without coverage at setup (zero area, outside the
    /// target, non-finite).
    pub degenerate: u64,
    /// Fan triangles rasterized.
    pub rasterized: u64,
    /// 2x2 quads with coverage.
    pub quads: u64,
    /// Fragment shader invocations (covered pixels).
    pub fragments: u64,
    /// Lanes of quads left idle (uncovered pixels of a covered quad).
    pub idle_quad_lanes: u64,
    /// Fragments that executed `discard`.
    pub discarded: u64,
    /// Pixels written by the output merger.
    pub written: u64,
    /// VM counters of the vertex stage.
    pub vertex_stats: Stats,
    /// VM counters of the fragment stage.
    pub fragment_stats: Stats,
    pub times: StageTimes,
}

/// Draw `vertex_count` vertices (triangle-list, no vertex buffers) with
/// `vertex` and `fragment` into `target` (whose contents are kept: clear it
/// first for a fresh image). `@location(0)` of the fragment shader goes to
/// the target.
pub fn draw(
    vertex: &Program,
    fragment: &Program,
    vertex_count: u32,
    target: &mut Target,
    options: &RenderOptions,
) -> Result<DrawReport, RuntimeError> {
    let started = Instant::now();
    for (program, stage) in [(vertex, Stage::Vertex), (fragment, Stage::Fragment)] {
        if program.stage != stage {
            return Err(RuntimeError::ExpectedStage {
                entry: program.entry.clone(),
                stage: program.stage,
                expected: stage,
            });
        }
    }
    if !WIDTHS.contains(&options.warp_size) {
        return Err(RuntimeError::Render {
            message: format!(
                "unsupported warp size {} (one of {WIDTHS:?})",
                options.warp_size
            ),
        });
    }
    let vertex_memory = memories(vertex)?;
    let fragment_memory = memories(fragment)?;
    let layout = fragment_processing::FragmentLayout::new(vertex, fragment)?;
    let state = RasterState::new(target.width(), target.height(), 1, SubpixelBits::LAVAPIPE)
        .map_err(|e| RuntimeError::Render {
            message: format!("render target: {e}"),
        })?;
    let exec = ExecOptions {
        budget: options.budget,
        step_limit: None,
        profile: false,
    };
    let mut report = DrawReport::default();

    let t = Instant::now();
    let vertex_memories: Vec<Memory> = vertex_memory.iter().map(|m| &m[..]).collect();
    let vertices = vertex_processing::shade(
        vertex,
        &layout,
        vertex_count,
        options.warp_size,
        &vertex_memories,
        &exec,
        &mut report,
    )?;
    report.times.vertex = t.elapsed();

    let fragment_memories: Vec<Memory> = fragment_memory.iter().map(|m| &m[..]).collect();
    let mut shader = fragment_processing::FragmentShader::new(
        fragment,
        &layout,
        options.warp_size,
        &fragment_memories,
        exec,
    )?;
    let mut assembler = primitive_assembly::Assembler::new(&state, &layout);
    let mut rasterizer = rasterization::Rasterizer::new(&state);
    for k in 0..vertex_count as usize / 3 {
        report.triangles += 1;
        let t = Instant::now();
        let first = shader.primitives.len();
        assembler.triangle(&vertices, 3 * k, &mut shader.primitives, &mut report);
        report.times.primitive += t.elapsed();
        for p in first..shader.primitives.len() {
            let t = Instant::now();
            let start = shader.pending.len();
            rasterizer.quads(&shader.primitives[p], p as u32, &mut shader.pending);
            report.quads += (shader.pending.len() - start) as u64;
            report.times.rasterization += t.elapsed();
            shader.shade_full_warps(&vertices, &state, target, &mut report)?;
        }
    }
    shader.finish(&vertices, &state, target, &mut report)?;
    report.fragment_stats = shader.take_stats();
    report.times.total = started.elapsed();
    Ok(report)
}

/// Zeroed backing for a program's memories; bound resources are an error
/// (no bind groups in this slice).
fn memories(program: &Program) -> Result<Vec<Vec<std::sync::atomic::AtomicU32>>, RuntimeError> {
    let mut out = Vec::new();
    for slot in &program.memories {
        if let (MemoryKind::Uniform | MemoryKind::Storage { .. }, Some((group, binding))) =
            (slot.kind, slot.binding)
        {
            return Err(RuntimeError::UnboundResource {
                file: program.debug.file.clone(),
                entry: program.entry.clone(),
                group,
                binding,
                name: slot.name.clone(),
                type_name: slot.type_name.clone(),
            });
        }
        out.push(
            (0..(slot.min_size as usize).div_ceil(4))
                .map(|_| std::sync::atomic::AtomicU32::new(0))
                .collect(),
        );
    }
    Ok(out)
}

/// The input or output slot of `program` bound to `binding`.
pub(crate) fn slot(
    slots: &[wgsim_vm::bytecode::IoSlot],
    binding: IoBinding,
) -> Option<&wgsim_vm::bytecode::IoSlot> {
    slots.iter().find(|s| s.binding == binding)
}

/// Whether any instruction of `program` mentions register `reg`.
pub(crate) fn used_registers(program: &Program) -> Vec<bool> {
    let mut used = vec![false; program.num_regs as usize];
    for op in &program.code {
        for (first, count) in op.reg_ranges() {
            for r in first.0..first.0 + count {
                if let Some(u) = used.get_mut(r as usize) {
                    *u = true;
                }
            }
        }
    }
    used
}

/// The inputs a vertex program may have here.
pub(crate) fn vertex_input_supported(binding: IoBinding) -> bool {
    matches!(
        binding,
        IoBinding::BuiltIn(BuiltIn::VertexIndex | BuiltIn::InstanceIndex)
    )
}
