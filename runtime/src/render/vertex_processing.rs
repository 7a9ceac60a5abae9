//! Vertex processing (WebGPU #vertex-processing): vertices `0..N` run in
//! warps of `W` lanes, lane `l` of warp `k` being vertex `k * W + l`, with
//! `@builtin(vertex_index)` set and `@builtin(instance_index)` 0 (one
//! instance, no vertex buffers). What comes out per vertex: the clip-space
//! position and the varying components the fragment shader reads
//! ([`FragmentLayout`]).

use super::fragment_processing::FragmentLayout;
use super::{slot, vertex_input_supported, DrawReport};
use crate::error::RuntimeError;
use wgsim_vm::bytecode::{BuiltIn, IoBinding, Program};
use wgsim_vm::exec::{ExecOptions, Memory, Status, Warp};

/// The vertex stage's outputs, vertex by vertex.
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
    /// Components per vertex in `smooth` and `flat`.
    pub smooth_stride: usize,
    pub flat_stride: usize,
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
}

/// Run `program` for vertices `0..count`.
pub fn shade(
    program: &Program,
    layout: &FragmentLayout,
    count: u32,
    width: usize,
    memories: &[Memory],
    exec: &ExecOptions,
    report: &mut DrawReport,
) -> Result<Vertices, RuntimeError> {
    for input in &program.inputs {
        if !vertex_input_supported(input.binding) {
            return Err(RuntimeError::UnsupportedInput {
                entry: program.entry.clone(),
                name: input.name.clone(),
                binding: input.binding,
            });
        }
    }
    let position = slot(&program.outputs, IoBinding::BuiltIn(BuiltIn::Position))
        .filter(|s| s.components == 4)
        .ok_or_else(|| RuntimeError::MissingOutput {
            file: program.debug.file.clone(),
            entry: program.entry.clone(),
            what: "a @builtin(position) vec4<f32> output".into(),
        })?
        .first;
    let n = count as usize;
    let mut out = Vertices {
        positions: Vec::with_capacity(n),
        smooth: Vec::with_capacity(n * layout.smooth.len()),
        flat: Vec::with_capacity(n * layout.flat.len()),
        smooth_stride: layout.smooth.len(),
        flat_stride: layout.flat.len(),
    };
    if n == 0 {
        return Ok(out);
    }
    let mut warp =
        Warp::new(program, width).map_err(|e| RuntimeError::from_trap(program, e, None))?;
    for base in (0..n).step_by(width) {
        let lanes = width.min(n - base);
        warp.start(if lanes >= 64 { !0 } else { (1u64 << lanes) - 1 });
        for input in &program.inputs {
            let reg = warp.reg_mut(input.first);
            for (lane, r) in reg.iter_mut().enumerate() {
                // Lanes past the end repeat the last vertex (inactive).
                *r = match input.binding {
                    IoBinding::BuiltIn(BuiltIn::VertexIndex) => (base + lane.min(lanes - 1)) as u32,
                    _ => 0, // InstanceIndex: one instance
                };
            }
        }
        while warp
            .run(program, memories, exec)
            .map_err(|e| RuntimeError::from_trap(program, e, None))?
            != Status::Done
        {}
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
        }
    }
    report.vertices += n as u64;
    report.vertex_stats.merge(&warp.take_stats());
    Ok(out)
}
