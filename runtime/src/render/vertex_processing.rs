//! Vertex processing (WebGPU #vertex-processing): every distinct vertex of
//! a draw runs once per instance, in warps of `W` lanes, with its
//! `@location` inputs fetched from the vertex buffers
//! ([`super::input_assembly::VertexInput`]), `@builtin(vertex_index)` and
//! `@builtin(instance_index)`. An indexed draw shades each index once per
//! instance however often the index buffer repeats it (a post-transform
//! vertex cache as large as the draw), so `vertices shaded` in `--stats`
//! shows the reuse. What comes out per shaded vertex: the clip-space
//! position and the varying components the fragment shader reads
//! ([`FragmentLayout`]).

use super::capture::{LaneId, WarpStart};
use super::input_assembly::{VertexBufferBinding, VertexInput};
use super::interstage::{slot, FragmentLayout};
use super::report::DrawReport;
use crate::error::RuntimeError;
use wgsim_vm::bytecode::{BuiltIn, IoBinding, Program};
use wgsim_vm::exec::{ExecOptions, Memory, Status, Warp};
use wgsim_vm::texture::TextureUnit;

/// The vertex stage's outputs, shaded vertex by shaded vertex.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct Vertices {
    /// Clip-space `@builtin(position)`.
    pub positions: Vec<[f32; 4]>,
    /// Interpolated varying components, [`FragmentLayout::smooth`] of them
    /// per vertex.
    pub smooth: Vec<f32>,
    /// Flat varying components (raw bits), [`FragmentLayout::flat`] of them
    /// per vertex.
    pub flat: Vec<u32>,
    /// `@builtin(clip_distances)`, `clip_stride` of them per vertex (none
    /// when the shader writes none).
    pub clip: Vec<f32>,
    /// Components per vertex in `smooth`, `flat` and `clip`.
    pub smooth_stride: usize,
    pub flat_stride: usize,
    pub clip_stride: usize,
}

impl Vertices {
    /// Vertex `i`'s interpolated varyings.
    pub fn smooth(&self, i: usize) -> &[f32] {
        &self.smooth[i * self.smooth_stride..(i + 1) * self.smooth_stride]
    }

    /// Vertex `i`'s flat varyings.
    pub fn flat(&self, i: usize) -> &[u32] {
        &self.flat[i * self.flat_stride..(i + 1) * self.flat_stride]
    }

    /// Vertex `i`'s clip distances.
    pub fn clip(&self, i: usize) -> &[f32] {
        &self.clip[i * self.clip_stride..(i + 1) * self.clip_stride]
    }
}

/// What the vertex stage of one draw runs with.
pub struct VertexStage<'a> {
    pub program: &'a Program,
    pub input: &'a VertexInput,
    pub buffers: &'a [VertexBufferBinding<'a>],
    pub memories: &'a [Memory<'a>],
    pub textures: &'a dyn TextureUnit,
    pub exec: ExecOptions,
    pub width: usize,
    pub math: wgsim_vm::precision::MathMode,
    /// A debugger's request: keep the starting state of the warp that
    /// shades `(vertex index, instance)`.
    pub capture: Option<((u32, u32), &'a super::capture::DrawHooks<'a>)>,
    /// The pass's checkers, watching every warp.
    pub checks: Option<&'a std::sync::Mutex<crate::check::PassChecks>>,
}

/// Check that the vertex program's inputs and outputs are ones the
/// pipeline provides and needs.
pub fn check_interface(program: &Program) -> Result<(), RuntimeError> {
    for input in &program.inputs {
        let ok = matches!(
            input.binding,
            IoBinding::Location(_)
                | IoBinding::BuiltIn(BuiltIn::VertexIndex | BuiltIn::InstanceIndex)
        );
        if !ok {
            return Err(RuntimeError::UnsupportedInput {
                entry: program.entry.clone(),
                name: input.name.clone(),
                binding: input.binding,
            });
        }
    }
    if let Some(s) = slot(&program.outputs, IoBinding::BuiltIn(BuiltIn::ClipDistances)) {
        if s.components as usize > crate::raster::clipping::MAX_CLIP_DISTANCES {
            return Err(RuntimeError::MissingOutput {
                file: program.debug.file.clone(),
                entry: program.entry.clone(),
                what: "@builtin(clip_distances) of at most 8 elements".into(),
            });
        }
    }
    slot(&program.outputs, IoBinding::BuiltIn(BuiltIn::Position))
        .filter(|s| s.components == 4)
        .ok_or_else(|| RuntimeError::MissingOutput {
            file: program.debug.file.clone(),
            entry: program.entry.clone(),
            what: "a @builtin(position) vec4<f32> output".into(),
        })?;
    Ok(())
}

/// Shade `indices` (vertex indices, each once) for every instance of
/// `instances`: shaded vertex `k * indices.len() + i` is index `i` of
/// instance `instances.start + k`.
pub fn shade(
    stage: &VertexStage,
    layout: &FragmentLayout,
    indices: &[u32],
    instances: std::ops::Range<u32>,
    report: &mut DrawReport,
) -> Result<Vertices, RuntimeError> {
    let program = stage.program;
    check_interface(program)?;
    let position = slot(&program.outputs, IoBinding::BuiltIn(BuiltIn::Position))
        .expect("checked")
        .first;
    let n = crate::limits::product(&[indices.len() as u64, instances.len() as u64]);
    RuntimeError::check_limit(
        crate::limits::MAX_VERTEX_INVOCATIONS_PER_DRAW,
        || {
            format!(
                "a draw of {} vertices and {} instances",
                indices.len(),
                instances.len()
            )
        },
        n,
    )?;
    let n = n as usize;
    let clip = slot(&program.outputs, IoBinding::BuiltIn(BuiltIn::ClipDistances));
    let clip_stride = clip.map_or(0, |s| s.components as usize);
    let mut out = Vertices {
        positions: Vec::with_capacity(n),
        smooth: Vec::with_capacity(n * layout.smooth.len()),
        flat: Vec::with_capacity(n * layout.flat.len()),
        clip: Vec::with_capacity(n * clip_stride),
        smooth_stride: layout.smooth.len(),
        flat_stride: layout.flat.len(),
        clip_stride,
    };
    if n == 0 {
        return Ok(out);
    }
    let width = stage.width;
    let mut warp =
        Warp::new(program, width).map_err(|e| RuntimeError::from_trap(program, e, None))?;
    warp.set_math_mode(stage.math);
    let builtin = |b| slot(&program.inputs, IoBinding::BuiltIn(b)).map(|s| s.first);
    let (vertex_index, instance_index) = (
        builtin(BuiltIn::VertexIndex),
        builtin(BuiltIn::InstanceIndex),
    );
    let mut done = 0;
    for instance in instances {
        for chunk in indices.chunks(width) {
            RuntimeError::check_stop(stage.exec.stop.as_deref(), || {
                format!("{done} of {n} vertex invocations")
            })?;
            done += chunk.len();
            let lanes = chunk.len();
            warp.start(if lanes >= 64 { !0 } else { (1u64 << lanes) - 1 });
            for (lane, &index) in chunk.iter().enumerate() {
                if let Some(r) = vertex_index {
                    warp.reg_mut(r)[lane] = index;
                }
                if let Some(r) = instance_index {
                    warp.reg_mut(r)[lane] = instance;
                }
                stage
                    .input
                    .fetch(stage.buffers, index, instance, &mut |reg, bits| {
                        warp.reg_mut(reg)[lane] = bits
                    })?;
            }
            if let Some(((index, inst), hooks)) = stage.capture {
                let lane = chunk.iter().position(|&i| i == index);
                if let (true, Some(lane)) = (inst == instance, lane) {
                    let ids = chunk
                        .iter()
                        .map(|&index| LaneId::Vertex { index, instance })
                        .chain(std::iter::repeat(LaneId::Empty))
                        .take(width)
                        .collect();
                    hooks.set_vertex(WarpStart::capture(
                        &warp,
                        program,
                        stage.memories,
                        lane,
                        ids,
                        stage.math,
                    ));
                }
            }
            let trap = |e: wgsim_vm::exec::Trap| {
                let invocation = e
                    .lane
                    .and_then(|lane| chunk.get(lane))
                    .map(|&index| crate::error::Invocation::Vertex { index, instance });
                RuntimeError::from_trap(program, e, invocation)
            };
            match stage.checks {
                Some(checks) => {
                    let mut checks = crate::check::render::lock(checks);
                    let observer = checks.vertex_warp(chunk, instance);
                    while warp
                        .run_observed(
                            program,
                            stage.memories,
                            stage.textures,
                            &stage.exec,
                            observer,
                        )
                        .map_err(trap)?
                        != Status::Done
                    {}
                }
                None => {
                    while warp
                        .run_with(program, stage.memories, stage.textures, &stage.exec)
                        .map_err(trap)?
                        != Status::Done
                    {}
                }
            }
            for lane in 0..lanes {
                let p = [0, 1, 2, 3].map(|c| f32::from_bits(warp.reg(position.offset(c))[lane]));
                out.positions.push(p);
                for v in &layout.smooth {
                    out.smooth
                        .push(f32::from_bits(warp.reg(v.vertex_reg)[lane]));
                }
                for v in &layout.flat {
                    out.flat.push(warp.reg(v.vertex_reg)[lane]);
                }
                if let Some(s) = clip {
                    for c in 0..s.components {
                        out.clip
                            .push(f32::from_bits(warp.reg(s.first.offset(c))[lane]));
                    }
                }
            }
        }
    }
    report.vertices += n as u64;
    report.vertex_stats.merge(&warp.take_stats());
    Ok(out)
}
