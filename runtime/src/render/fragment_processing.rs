//! Fragment processing (WebGPU #fragment-processing): covered pixels run in
//! warps made of 2x2 quads (see [`super`] for the lane layout), with their
//! inputs interpolated at the pixel centre (or the input's sampling point).
//! Fragments that `discard` write nothing; the others hand `@location(0)`
//! to the output merger in order.

use super::output_merging::Target;
use super::primitive_assembly::Primitive;
use super::rasterization::Quad;
use super::vertex_processing::Vertices;
use super::{slot, used_registers, DrawReport};
use crate::error::RuntimeError;
use crate::raster::interpolation::{eval_point, frag_coord, Interpolation, Sampling};
use crate::raster::RasterState;
use std::time::Instant;
use wgsim_vm::bytecode::{self, BuiltIn, IoBinding, Program, Reg, ScalarKind};
use wgsim_vm::exec::{ExecOptions, Memory, Stats, Status, Warp};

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
    /// Match `fragment`'s `@location` inputs with `vertex`'s outputs.
    pub fn new(vertex: &Program, fragment: &Program) -> Result<FragmentLayout, RuntimeError> {
        let used = used_registers(fragment);
        let mut layout = FragmentLayout::default();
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
            let flat = input.interpolation == bytecode::Interpolation::Flat
                || input.kind != ScalarKind::Float;
            for c in 0..input.components {
                let fragment_reg = input.first.offset(c);
                if !used.get(fragment_reg.idx()).copied().unwrap_or(false) {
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
                    sampling: match input.sampling {
                        bytecode::Sampling::Centroid => Sampling::Centroid,
                        bytecode::Sampling::Sample => Sampling::Sample,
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

/// Where a fragment input register's value comes from.
#[derive(Clone, Copy, Debug)]
enum Source {
    /// `@builtin(position)` component 0..4.
    Position(u32),
    FrontFacing,
    SampleIndex,
    SampleMask,
    Smooth(usize),
    Flat(usize),
}

/// The fragment stage of one draw: its warp, the primitives and the quads
/// waiting for a warp.
pub struct FragmentShader<'a> {
    program: &'a Program,
    layout: &'a FragmentLayout,
    warp: Warp,
    width: usize,
    memories: &'a [Memory<'a>],
    exec: ExecOptions,
    inputs: Vec<(Reg, Source)>,
    color: Reg,
    columns: Vec<[u32; 64]>,
    /// Primitives of the draw so far, indexed by [`Quad`]s.
    pub primitives: Vec<Primitive>,
    /// Quads not shaded yet.
    pub pending: Vec<Quad>,
}

impl<'a> FragmentShader<'a> {
    pub fn new(
        program: &'a Program,
        layout: &'a FragmentLayout,
        width: usize,
        memories: &'a [Memory<'a>],
        exec: ExecOptions,
    ) -> Result<FragmentShader<'a>, RuntimeError> {
        let used = used_registers(program);
        let is_used = |r: Reg| used.get(r.idx()).copied().unwrap_or(false);
        let mut inputs = Vec::new();
        for input in &program.inputs {
            match input.binding {
                IoBinding::BuiltIn(BuiltIn::Position) => {
                    for c in 0..input.components.min(4) {
                        inputs.push((input.first.offset(c), Source::Position(c)));
                    }
                }
                IoBinding::BuiltIn(BuiltIn::FrontFacing) => {
                    inputs.push((input.first, Source::FrontFacing))
                }
                IoBinding::BuiltIn(BuiltIn::SampleIndex) => {
                    inputs.push((input.first, Source::SampleIndex))
                }
                IoBinding::BuiltIn(BuiltIn::SampleMask) => {
                    inputs.push((input.first, Source::SampleMask))
                }
                IoBinding::Location(_) => {}
                _ => {
                    return Err(RuntimeError::UnsupportedInput {
                        entry: program.entry.clone(),
                        name: input.name.clone(),
                        binding: input.binding,
                    })
                }
            }
        }
        inputs.extend(
            layout
                .smooth
                .iter()
                .enumerate()
                .map(|(c, v)| (v.fragment_reg, Source::Smooth(c))),
        );
        inputs.extend(
            layout
                .flat
                .iter()
                .enumerate()
                .map(|(c, v)| (v.fragment_reg, Source::Flat(c))),
        );
        inputs.retain(|&(r, _)| is_used(r));
        let color = slot(&program.outputs, IoBinding::Location(0))
            .filter(|s| s.components == 4 && s.kind == ScalarKind::Float)
            .ok_or_else(|| RuntimeError::MissingOutput {
                file: program.debug.file.clone(),
                entry: program.entry.clone(),
                what: "a @location(0) vec4<f32> output for the rgba8unorm target".into(),
            })?
            .first;
        let warp =
            Warp::new(program, width).map_err(|e| RuntimeError::from_trap(program, e, None))?;
        Ok(FragmentShader {
            program,
            layout,
            warp,
            width,
            memories,
            exec,
            columns: vec![[0; 64]; inputs.len()],
            inputs,
            color,
            primitives: Vec::new(),
            pending: Vec::new(),
        })
    }

    /// Quads per warp (at least one; with `W < 4` a quad takes several).
    fn quads_per_warp(&self) -> usize {
        (self.width / 4).max(1)
    }

    /// Shade the pending quads that fill whole warps.
    pub fn shade_full_warps(
        &mut self,
        vertices: &Vertices,
        state: &RasterState,
        target: &mut Target,
        report: &mut DrawReport,
    ) -> Result<(), RuntimeError> {
        let per = self.quads_per_warp();
        let full = self.pending.len() / per * per;
        if full == 0 {
            return Ok(());
        }
        let quads = std::mem::take(&mut self.pending);
        let result = self.shade(&quads[..full], vertices, state, target, report);
        self.pending = quads;
        self.pending.drain(..full);
        result
    }

    /// Shade every pending quad.
    pub fn finish(
        &mut self,
        vertices: &Vertices,
        state: &RasterState,
        target: &mut Target,
        report: &mut DrawReport,
    ) -> Result<(), RuntimeError> {
        let quads = std::mem::take(&mut self.pending);
        self.shade(&quads, vertices, state, target, report)
    }

    /// The VM counters of every warp run so far.
    pub fn take_stats(&mut self) -> Stats {
        self.warp.take_stats()
    }

    fn shade(
        &mut self,
        quads: &[Quad],
        vertices: &Vertices,
        state: &RasterState,
        target: &mut Target,
        report: &mut DrawReport,
    ) -> Result<(), RuntimeError> {
        let w = self.width;
        let slots = quads.len() * 4;
        let pattern = state.pattern();
        for chunk in (0..slots).step_by(w) {
            let t = Instant::now();
            let mut mask = 0u64;
            for lane in 0..w {
                let s = chunk + lane;
                if s >= slots {
                    // Past the end: repeat lane 0 (inactive).
                    for col in self.columns.iter_mut() {
                        col[lane] = col[0];
                    }
                    continue;
                }
                let (q, prim) = quads[s / 4];
                let i = s % 4;
                let covered = q.masks[i];
                if covered != 0 {
                    mask |= 1 << lane;
                }
                let p = &self.primitives[prim as usize];
                let (px, py) = q.pixel(i);
                let centre = eval_point(pattern, px, py, Sampling::Center, 0, covered);
                for (col, &(_, source)) in self.columns.iter_mut().zip(&self.inputs) {
                    col[lane] = match source {
                        Source::Position(c) => match c {
                            0 | 1 => frag_coord(pattern, px, py, None)[c as usize].to_bits(),
                            2 => p.interpolator.depth(centre).to_bits(),
                            _ => p.interpolator.inv_w_at(centre).to_bits(),
                        },
                        Source::FrontFacing => p.setup.front_facing as u32,
                        Source::SampleIndex => 0,
                        Source::SampleMask => u32::from(covered),
                        Source::Smooth(c) => {
                            let v = &self.layout.smooth[c];
                            let at = match v.sampling {
                                Sampling::Center => centre,
                                s => eval_point(pattern, px, py, s, 0, covered),
                            };
                            p.interpolator
                                .value(&p.planes[c], v.interpolation, at)
                                .to_bits()
                        }
                        Source::Flat(c) => vertices.flat(p.provoking)[c],
                    };
                }
            }
            let lanes_here = (slots - chunk).min(w);
            report.idle_quad_lanes += lanes_here as u64 - u64::from(mask.count_ones());
            if mask == 0 {
                report.times.fragment += t.elapsed();
                continue;
            }
            self.warp.start(mask);
            for (col, &(reg, _)) in self.columns.iter().zip(&self.inputs) {
                self.warp.reg_mut(reg).copy_from_slice(&col[..w]);
            }
            let program = self.program;
            while self
                .warp
                .run(program, self.memories, &self.exec)
                .map_err(|e| RuntimeError::from_trap(program, e, None))?
                != Status::Done
            {}
            report.times.fragment += t.elapsed();

            let t = Instant::now();
            let killed = self.warp.discarded() & mask;
            let live = mask & !killed;
            report.fragments += u64::from(mask.count_ones());
            report.discarded += u64::from(killed.count_ones());
            report.written += u64::from(live.count_ones());
            let regs = [0, 1, 2, 3].map(|c| self.warp.reg(self.color.offset(c)));
            for lane in 0..lanes_here {
                if live & (1 << lane) == 0 {
                    continue;
                }
                let s = chunk + lane;
                let (x, y) = quads[s / 4].0.pixel(s % 4);
                target.write(x, y, regs.map(|r| f32::from_bits(r[lane])));
            }
            report.times.output += t.elapsed();
        }
        Ok(())
    }
}
