//! The inter-stage interface of a render pipeline (WebGPU "Inter-stage
//! variables" of #render-pipeline-creation, WGSL "Inter-stage Interfaces"):
//! which vertex outputs feed which fragment inputs, component by
//! component, and how each is interpolated.
//!
//! Decided once per draw, before any stage runs, and read by every stage
//! from vertex processing on: the vertex stage keeps only these components
//! of its outputs, primitive assembly clips and sets up planes for them,
//! fragment processing interpolates them into the shader's input
//! registers. Only the components the fragment shader reads are carried
//! (a debugged draw carries all of them).

use crate::error::RuntimeError;
use crate::raster::varying::{Interpolation, Sampling};
use wgsim_vm::bytecode::{self, IoBinding, IoSlot, Program, Reg};

/// One scalar component of a varying the fragment shader reads.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Varying {
    /// Where the vertex shader writes it.
    pub vertex_reg: Reg,
    /// Where the fragment shader reads it.
    pub fragment_reg: Reg,
    pub interpolation: Interpolation,
    pub sampling: Sampling,
}

/// How the vertex stage's outputs feed the fragment stage's inputs: only
/// the components the fragment shader reads.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct FragmentLayout {
    /// Perspective or linear components, interpolated.
    pub smooth: Vec<Varying>,
    /// Flat components (and every integer one), from the provoking vertex.
    pub flat: Vec<Varying>,
}

impl FragmentLayout {
    /// Match `fragment`'s `@location` inputs with `vertex`'s outputs
    /// (no fragment stage: nothing is carried). Only the components the
    /// fragment shader reads are carried.
    pub fn new(
        vertex: &Program,
        fragment: Option<&Program>,
    ) -> Result<FragmentLayout, RuntimeError> {
        FragmentLayout::with_components(vertex, fragment, false)
    }

    /// [`Self::new`], carrying every component when `every` is set: a
    /// debugged draw interpolates the inputs the shader never reads too, so
    /// that the debugger shows their true values rather than whatever the
    /// registers held.
    pub fn with_components(
        vertex: &Program,
        fragment: Option<&Program>,
        every: bool,
    ) -> Result<FragmentLayout, RuntimeError> {
        let mut layout = FragmentLayout::default();
        let Some(fragment) = fragment else {
            return Ok(layout);
        };
        let used = used_registers(fragment);
        for input in &fragment.inputs {
            let IoBinding::Location(location) = input.binding else {
                continue;
            };
            let Some(out) = slot(&vertex.outputs, input.binding) else {
                return Err(RuntimeError::InterfaceMismatch {
                    file: fragment.debug.file.clone(),
                    entry: fragment.entry.clone(),
                    name: input.name.clone(),
                    location,
                    message: format!(
                        "vertex entry point `{}` has no @location({location}) output",
                        vertex.entry
                    ),
                });
            };
            if out.components < input.components || out.kind != input.kind {
                return Err(RuntimeError::InterfaceMismatch {
                    file: fragment.debug.file.clone(),
                    entry: fragment.entry.clone(),
                    name: input.name.clone(),
                    location,
                    message: format!(
                        "its type does not match output `{}` of vertex entry point `{}`",
                        out.name, vertex.entry
                    ),
                });
            }
            let flat =
                input.interpolation == bytecode::Interpolation::Flat || !input.kind.is_float();
            for c in 0..input.components {
                let fragment_reg = input.first.offset(c);
                let read = used.get(fragment_reg.idx()).copied().unwrap_or(false);
                if !read && !every {
                    continue;
                }
                let varying = Varying {
                    vertex_reg: out.first.offset(c),
                    fragment_reg,
                    interpolation: match input.interpolation {
                        _ if flat => Interpolation::Flat,
                        bytecode::Interpolation::Linear => Interpolation::Linear,
                        _ => Interpolation::Perspective,
                    },
                    // An unread component never makes the draw shade per
                    // sample: the debugged run keeps the real one's warps.
                    sampling: match input.sampling {
                        bytecode::Sampling::Centroid => Sampling::Centroid,
                        bytecode::Sampling::Sample if read => Sampling::Sample,
                        _ => Sampling::Center,
                    },
                };
                if flat {
                    layout.flat.push(varying);
                } else {
                    layout.smooth.push(varying);
                }
            }
        }
        Ok(layout)
    }
}

/// The input or output slot of `program` bound to `binding`.
pub(crate) fn slot(slots: &[IoSlot], binding: IoBinding) -> Option<&IoSlot> {
    slots.iter().find(|s| s.binding == binding)
}

/// Whether any instruction of `program` mentions register `reg`.
pub(crate) fn used_registers(program: &Program) -> Vec<bool> {
    let mut used = vec![false; program.num_regs as usize];
    for op in &program.code {
        for (first, count) in program.op_reg_ranges(op) {
            for r in first.0..first.0 + count {
                if let Some(u) = used.get_mut(r as usize) {
                    *u = true;
                }
            }
        }
    }
    used
}
