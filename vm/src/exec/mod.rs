//! The interpreter: runs a [`Program`] on one warp.
//!
//! A warp of `W` lanes keeps one `[u32; W]` per register, so every handler
//! is a loop over all lanes that the Rust compiler vectorises; the dispatch
//! loop (`Lanes::exec`) decodes one instruction per iteration, never one per
//! lane. `W` is a const generic; [`Warp`] picks the monomorphised warp for
//! the width chosen at run time.
//!
//! Masks are `u64` bit sets (bit `l` = lane `l`). Masked writes use a per-lane
//! copy of the exec mask (`0` or `!0` per lane) so that they vectorise too.
//!
//! Helper lanes (see [`crate::bytecode`], "Quads and helper lanes") are a
//! second mask inside the exec mask: they run every instruction, and the
//! few handlers that write memory or textures mask them out. Derivatives
//! and texture instructions are out-of-line handlers, so the ALU loop keeps
//! its shape.
//!
//! The SIMT stack algebra (see [`crate::bytecode`] for the model):
//!
//! ```text
//! if (c) { A } else { B }      If: push {parent: E, else: E & !c}; E &= c
//!                              Else: E = else          EndIf: E = parent; pop
//! loop { A continuing { B      LoopBegin: push {parent: E, running: E}
//!        break if c } }        LoopContinuing: E = running; BreakIf: running &= !(E & c)
//!                              LoopEnd: running != 0 ? (E = running; repeat) : (E = parent; pop)
//! break / continue / return    remove E from every frame up to the target
//! ```
//!
//! # Files
//!
//! This file holds the public [`Warp`] and the dispatch loop; `report.rs`
//! what a run reports; `observe.rs` what a checker sees of a run (every
//! memory access, for [`Warp::run_observed`]); `lanes.rs` the per-width warp (`Lanes`) and
//! the lane-loop macros; `dispatch.rs` the `match` over instructions,
//! generated from the instruction table ([`crate::bytecode::op`]). The
//! handlers that are not a [`crate::scalar`] function in a lane loop are
//! grouped by category: `moves.rs` (masked moves, dynamic register
//! indexing), `arith.rs` (bit functions, float built-ins), `convert.rs`
//! (packing), `geometric.rs` (`dot`, `length`, `normalize`), `quad.rs`
//! (derivatives), `subgroup.rs` (subgroup operations across lanes),
//! `image.rs` (texture instructions), `memory.rs` (memories, loads, stores,
//! atomics, barriers) and `control.rs` (structured control flow). Dependencies go one way: this file uses the handlers, which use
//! `lanes.rs`, which uses `report.rs`; none names an item of a file before
//! it (`observe.rs` sits beside `report.rs`).

mod arith;
mod control;
mod convert;
mod dispatch;
mod geometric;
mod image;
mod lanes;
mod memory;
mod moves;
mod observe;
mod quad;
mod report;
mod subgroup;

#[cfg(test)]
mod tests;

pub use crate::scalar::{extract_bits, f32_to_i32, f32_to_u32, insert_bits};
pub use convert::{pack, unpack};
pub use memory::{bytes_from_words, read_word_bytes, words_from_bytes, write_word_bytes, Memory};
pub use observe::{Access, AccessKind, Observer, OutOfBounds, TexelAccess};
pub use report::{
    BranchSite, ExecOptions, Stats, Status, Stop, StopReason, Trap, TrapKind, DEFAULT_BUDGET,
};

use crate::bytecode::{Frame, Mem, Pc, Program, Reg, VerifyError};
use crate::precision::MathMode;
use crate::texture::{NoTextures, TextureUnit};
use lanes::{lane_mask, Lanes, Run, State};

/// The warp widths the VM supports.
pub const WIDTHS: [usize; 7] = [1, 2, 4, 8, 16, 32, 64];

/// A warp of any supported width, ready to run one program.
pub struct Warp {
    inner: Box<dyn WarpExec>,
}

impl Warp {
    /// A warp of `width` lanes for `program` (which must pass
    /// [`Program::verify`]). Constant registers are loaded once here. A
    /// program with [`Program::uses_derivatives`] or subgroup operations
    /// needs `width >= 4` ([`TrapKind::WarpTooNarrow`]: quads, and WGSL's
    /// smallest subgroup).
    pub fn new(program: &Program, width: usize) -> Result<Warp, Trap> {
        program.verify().map_err(|e| Trap {
            pc: e.pc,
            kind: TrapKind::InvalidProgram(e),
            lane: None,
        })?;
        let subgroups = program.uses_subgroups();
        if (program.uses_derivatives || subgroups) && width < 4 {
            return Err(Trap {
                pc: 0,
                kind: TrapKind::WarpTooNarrow { width, subgroups },
                lane: None,
            });
        }
        let inner: Box<dyn WarpExec> = match width {
            1 => Box::new(Lanes::<1>::new(program)),
            2 => Box::new(Lanes::<2>::new(program)),
            4 => Box::new(Lanes::<4>::new(program)),
            8 => Box::new(Lanes::<8>::new(program)),
            16 => Box::new(Lanes::<16>::new(program)),
            32 => Box::new(Lanes::<32>::new(program)),
            64 => Box::new(Lanes::<64>::new(program)),
            _ => {
                return Err(Trap {
                    pc: 0,
                    kind: TrapKind::InvalidProgram(VerifyError {
                        pc: 0,
                        message: format!("unsupported warp width {width} (one of {WIDTHS:?})"),
                    }),
                    lane: None,
                })
            }
        };
        Ok(Warp { inner })
    }

    /// Lanes in this warp.
    pub fn width(&self) -> usize {
        self.inner.width()
    }

    /// The bytes a warp of `width` lanes for `program` holds (its registers,
    /// its own copy of the code and image ops, branch counters), so that
    /// callers creating many can check the total before allocating.
    pub fn footprint(program: &Program, width: usize) -> u64 {
        let per_pc = std::mem::size_of::<crate::bytecode::Op>() + std::mem::size_of::<BranchSite>();
        let regs = program.num_regs as u64 * width as u64 * 4;
        let code = program.code.len() as u64 * per_pc as u64;
        let images =
            program.image_ops.len() as u64 * std::mem::size_of::<crate::bytecode::ImageOp>() as u64;
        regs + code + images
    }

    /// Prepare a new run from the first instruction with the lanes in
    /// `active` enabled. Registers other than constants keep stale values
    /// (the compiler never reads a register it did not write).
    pub fn start(&mut self, active: u64) {
        self.inner.start(active, 0)
    }

    /// Like [`Warp::start`], with `helpers` enabled as helper lanes too
    /// (the pixels of a fragment quad that no primitive covers): they
    /// execute like active lanes, so derivatives see their values, but
    /// never write memory or textures. A lane in both masks is active.
    pub fn start_with_helpers(&mut self, active: u64, helpers: u64) {
        self.inner.start(active, helpers & !active)
    }

    /// All lanes of register `reg`, to read inputs and outputs.
    pub fn reg(&self, reg: Reg) -> &[u32] {
        self.inner.reg(reg)
    }

    /// All lanes of register `reg`, to write inputs.
    pub fn reg_mut(&mut self, reg: Reg) -> &mut [u32] {
        self.inner.reg_mut(reg)
    }

    /// Run until the program ends, reaches a barrier or pauses.
    /// `memories[i]` backs `program.memories[i]`. Image instructions trap
    /// (the program has no texture unit): see [`Warp::run_with`].
    pub fn run(
        &mut self,
        program: &Program,
        memories: &[Memory],
        options: &ExecOptions,
    ) -> Result<Status, Trap> {
        self.inner
            .run(program, memories, &NoTextures, options, None)
    }

    /// [`Warp::run`] with `textures` serving the program's image
    /// instructions (`Program::textures` and `Program::samplers`).
    pub fn run_with(
        &mut self,
        program: &Program,
        memories: &[Memory],
        textures: &dyn TextureUnit,
        options: &ExecOptions,
    ) -> Result<Status, Trap> {
        self.inner.run(program, memories, textures, options, None)
    }

    /// [`Warp::run_with`], showing every memory access to `observer` (the
    /// race checker); the results are the same.
    pub fn run_observed(
        &mut self,
        program: &Program,
        memories: &[Memory],
        textures: &dyn TextureUnit,
        options: &ExecOptions,
        observer: &mut dyn Observer,
    ) -> Result<Status, Trap> {
        self.inner
            .run(program, memories, textures, options, Some(observer))
    }

    /// The current exec mask.
    pub fn exec_mask(&self) -> u64 {
        self.inner.state().exec
    }

    /// Lanes that executed `discard` (not counting helper lanes).
    pub fn discarded(&self) -> u64 {
        self.inner.state().killed
    }

    /// Helper lanes: those started as helpers and, in programs with
    /// derivatives, the lanes demoted to helpers by `discard`.
    pub fn helpers(&self) -> u64 {
        self.inner.state().helpers
    }

    /// The next instruction to execute.
    pub fn pc(&self) -> Pc {
        self.inner.state().pc
    }

    /// The SIMT stack, innermost frame last.
    pub fn frames(&self) -> &[Frame] {
        &self.inner.state().stack
    }

    /// Counters accumulated by this warp since it was created or taken.
    pub fn stats(&self) -> &Stats {
        &self.inner.state().stats
    }

    /// Take the counters, leaving fresh ones.
    pub fn take_stats(&mut self) -> Stats {
        self.inner.take_stats()
    }

    /// Compute float built-ins in `mode` from now on (the accuracy knob;
    /// [`MathMode::default`] is WGSL's table, see [`crate::precision`]).
    pub fn set_math_mode(&mut self, mode: MathMode) {
        self.inner.set_math_mode(mode)
    }
}

trait WarpExec {
    fn width(&self) -> usize;
    fn start(&mut self, active: u64, helpers: u64);
    fn reg(&self, reg: Reg) -> &[u32];
    fn reg_mut(&mut self, reg: Reg) -> &mut [u32];
    fn run(
        &mut self,
        program: &Program,
        memories: &[Memory],
        textures: &dyn TextureUnit,
        options: &ExecOptions,
        observer: Option<&mut dyn Observer>,
    ) -> Result<Status, Trap>;
    fn state(&self) -> &State;
    fn set_math_mode(&mut self, mode: MathMode);
    fn take_stats(&mut self) -> Stats;
}

impl<const W: usize> WarpExec for Lanes<W> {
    fn width(&self) -> usize {
        W
    }

    fn start(&mut self, active: u64, helpers: u64) {
        self.state.pc = 0;
        self.state.killed = 0;
        self.state.helpers = helpers & lane_mask(W);
        self.state.stack.clear();
        self.state.issued_since_start = 0;
        self.set_exec((active | helpers) & lane_mask(W));
        self.state.stats.warps += 1;
    }

    fn reg(&self, reg: Reg) -> &[u32] {
        &self.regs[reg.idx()]
    }

    fn reg_mut(&mut self, reg: Reg) -> &mut [u32] {
        &mut self.regs[reg.idx()]
    }

    fn state(&self) -> &State {
        &self.state
    }

    fn set_math_mode(&mut self, mode: MathMode) {
        self.state.math = mode;
    }

    fn take_stats(&mut self) -> Stats {
        let fresh = Stats {
            width: W as u32,
            sites: vec![BranchSite::default(); self.code_len],
            ..Stats::default()
        };
        std::mem::replace(&mut self.state.stats, fresh)
    }

    fn run(
        &mut self,
        program: &Program,
        memories: &[Memory],
        textures: &dyn TextureUnit,
        options: &ExecOptions,
        observer: Option<&mut dyn Observer>,
    ) -> Result<Status, Trap> {
        // The plain loop has no per-instruction test for stepping or
        // profiling at all; the debugger and `--stats` take the other one.
        if options.profile || options.step_limit.is_some() {
            self.exec::<true>(program, memories, textures, options, observer)
        } else {
            self.exec::<false>(program, memories, textures, options, observer)
        }
    }
}

impl<const W: usize> Lanes<W> {
    /// The interpreter loop; `INSTRUMENTED` adds step limits and profiling.
    fn exec<const INSTRUMENTED: bool>(
        &mut self,
        program: &Program,
        memories: &[Memory],
        textures: &dyn TextureUnit,
        options: &ExecOptions,
        observer: Option<&mut dyn Observer>,
    ) -> Result<Status, Trap> {
        if memories.len() < program.memories.len() {
            let missing = Mem(memories.len() as u16);
            return Err(self.trap(TrapKind::MissingMemory(missing), self.state.pc));
        }
        if program.code.len() != self.code_len
            || program.num_regs as usize != self.regs.len()
            || program.image_ops.len() != self.image_ops.len()
        {
            let message = "run with a different program than the warp was created for".into();
            let e = VerifyError { pc: 0, message };
            return Err(self.trap(TrapKind::InvalidProgram(e), self.state.pc));
        }
        if options.profile && self.state.stats.profile.len() < program.code.len() {
            self.state.stats.profile.resize(program.code.len(), (0, 0));
        }
        // The verified copy; `program.code` is not trusted for unchecked access.
        let code_vec = std::mem::take(&mut self.code);
        let code = &code_vec[..];
        // The pc and the counters live in `run` during the loop and are
        // written back once.
        let mut run = Run {
            pc: self.state.pc,
            this: self.state.pc,
            issued: 0,
            active_lanes: 0,
            run_start: 0,
            budget_left: match options.budget {
                0 => u64::MAX,
                b => b.saturating_sub(self.state.issued_since_start),
            },
            budget: options.budget,
            stop: options.stop.as_deref(),
            memories,
            textures,
            observe_accesses: observer.as_ref().is_some_and(|o| o.wants_accesses()),
            // Shortened to the run's lifetime (a reborrow).
            observer: observer.map(|o| o as &mut dyn Observer),
        };
        let step_limit = options.step_limit.unwrap_or(u64::MAX);
        let status = loop {
            let Some(op) = code.get(run.pc as usize) else {
                break Ok(Status::Done);
            };
            if INSTRUMENTED {
                if run.issued == step_limit {
                    break Ok(Status::Paused);
                }
                if options.profile {
                    let p = &mut self.state.stats.profile[run.pc as usize];
                    p.0 += 1;
                    p.1 += self.active as u64;
                }
            }
            run.issued += 1;
            run.this = run.pc;
            run.pc += 1;
            if let Some(status) = self.dispatch(*op, &mut run) {
                break status;
            }
        };
        run.flush(self.active);
        self.code = code_vec;
        self.state.pc = run.pc;
        self.state.stats.issued += run.issued;
        self.state.issued_since_start += run.issued;
        self.state.stats.active_lanes += run.active_lanes;
        status
    }
}
