//! Handlers of structured control flow: the SIMT stack algebra described
//! atop `exec/mod.rs` (the exec mask, the [`Frame`]s that save masks,
//! lanes leaving constructs early), and the branch statistics.
//!
//! Every handler that may change the exec mask first counts the active
//! lanes of the instructions issued under the old one ([`Run::flush`]).

use super::lanes::{Flow, Lanes, Run};
use super::report::{Status, TrapKind};
use crate::bytecode::{Frame, Pc, Reg};

/// Where lanes leave to with `break`, `continue`, `return` and `discard`.
#[derive(Clone, Copy, PartialEq, Eq)]
enum Leave {
    Break,
    Continue,
    Return,
    Kill,
}

impl<const W: usize> Lanes<W> {
    /// Remove `lanes` from the exec mask and from the frames they leave.
    fn leave(&mut self, lanes: u64, to: Leave) {
        for frame in self.state.stack.iter_mut().rev() {
            match (frame, to) {
                (Frame::Loop { running, .. }, Leave::Break) => {
                    *running &= !lanes;
                    break;
                }
                (Frame::Switch { .. }, Leave::Break)
                | (Frame::Loop { .. }, Leave::Continue)
                | (Frame::Call { .. }, Leave::Return) => break,
                // (`else_mask` never holds a leaving lane: the lanes active
                // in the then-branch are not in it, and by the time the
                // else-branch runs it has been used.)
                (Frame::If { parent, .. }, _) => *parent &= !lanes,
                (Frame::Loop { parent, running }, _) => {
                    *parent &= !lanes;
                    *running &= !lanes;
                }
                (Frame::Switch { parent }, _) | (Frame::Call { parent, .. }, _) => {
                    *parent &= !lanes;
                }
            }
        }
        if to == Leave::Kill {
            self.state.killed |= lanes & !self.state.helpers;
        }
        let exec = self.state.exec & !lanes;
        self.set_exec(exec);
    }

    #[inline(always)]
    fn branch(&mut self, pc: Pc, arriving: u64, taken: u64) {
        let site = &mut self.state.stats.sites[pc as usize];
        site.executed += 1;
        site.lanes_in += arriving.count_ones() as u64;
        site.lanes_taken += taken.count_ones() as u64;
        if taken != 0 && taken != arriving {
            site.divergent += 1;
            self.state.stats.divergent_branches += 1;
        }
    }

    #[inline(always)]
    fn mask_of(&self, cond: Reg) -> u64 {
        let c = &self.regs[cond.idx()];
        let mut m = 0u64;
        for (l, v) in c.iter().enumerate() {
            m |= ((*v != 0) as u64) << l;
        }
        m
    }

    /// [`crate::bytecode::Op::If`].
    #[inline(always)]
    pub(super) fn if_(&mut self, run: &mut Run<'_>, cond: Reg, else_pc: Pc) -> Flow {
        run.flush(self.active);
        let exec = self.state.exec;
        let c = self.mask_of(cond);
        let taken = exec & c;
        self.branch(run.this, exec, taken);
        self.state.stack.push(Frame::If {
            parent: exec,
            else_mask: exec & !c,
        });
        self.set_exec(taken);
        if taken == 0 {
            run.pc = else_pc;
        }
        None
    }

    /// [`crate::bytecode::Op::Else`].
    #[inline(always)]
    pub(super) fn else_(&mut self, run: &mut Run<'_>, end_pc: Pc) -> Flow {
        run.flush(self.active);
        if let Some(&Frame::If { else_mask, .. }) = self.state.stack.last() {
            self.set_exec(else_mask);
            if else_mask == 0 {
                run.pc = end_pc;
            }
        }
        None
    }

    /// The end of an `if`, a `switch` or an inlined call: restore the mask
    /// of the construct's frame and pop it.
    #[inline(always)]
    fn end_construct(&mut self, run: &mut Run<'_>) -> Flow {
        run.flush(self.active);
        if let Some(
            Frame::If { parent, .. } | Frame::Switch { parent } | Frame::Call { parent, .. },
        ) = self.state.stack.pop()
        {
            self.set_exec(parent);
        }
        None
    }

    /// [`crate::bytecode::Op::EndIf`].
    #[inline(always)]
    pub(super) fn end_if(&mut self, run: &mut Run<'_>) -> Flow {
        self.end_construct(run)
    }

    /// [`crate::bytecode::Op::SwitchEnd`].
    #[inline(always)]
    pub(super) fn switch_end(&mut self, run: &mut Run<'_>) -> Flow {
        self.end_construct(run)
    }

    /// [`crate::bytecode::Op::CallEnd`].
    #[inline(always)]
    pub(super) fn call_end(&mut self, run: &mut Run<'_>) -> Flow {
        self.end_construct(run)
    }

    /// [`crate::bytecode::Op::LoopBegin`].
    #[inline(always)]
    pub(super) fn loop_begin(&mut self, run: &mut Run<'_>, exit_pc: Pc) -> Flow {
        run.flush(self.active);
        let exec = self.state.exec;
        if exec == 0 {
            run.pc = exit_pc;
        } else {
            self.state.stack.push(Frame::Loop {
                parent: exec,
                running: exec,
            });
        }
        None
    }

    /// [`crate::bytecode::Op::LoopContinuing`].
    #[inline(always)]
    pub(super) fn loop_continuing(&mut self, run: &mut Run<'_>, end_pc: Pc) -> Flow {
        run.flush(self.active);
        if let Some(&Frame::Loop { running, .. }) = self.state.stack.last() {
            self.set_exec(running);
            if running == 0 {
                run.pc = end_pc;
            }
        }
        None
    }

    /// [`crate::bytecode::Op::BreakIf`].
    #[inline(always)]
    pub(super) fn break_if(&mut self, run: &mut Run<'_>, cond: Reg) -> Flow {
        run.flush(self.active);
        let exec = self.state.exec;
        let leaving = exec & self.mask_of(cond);
        self.branch(run.this, exec, leaving);
        if let Some(Frame::Loop { running, .. }) = self.state.stack.last_mut() {
            *running &= !leaving;
        }
        self.set_exec(exec & !leaving);
        None
    }

    /// [`crate::bytecode::Op::LoopEnd`]: also where the instruction budget
    /// is checked.
    #[inline(always)]
    pub(super) fn loop_end(&mut self, run: &mut Run<'_>, body_pc: Pc) -> Flow {
        run.flush(self.active);
        if run.issued > run.budget_left {
            let budget = run.budget;
            run.pc = run.this;
            return Some(Err(self.trap(TrapKind::BudgetExceeded { budget }, run.this)));
        }
        if let Some(Err(kind)) = run.stop.map(|s| s.check()) {
            run.pc = run.this;
            return Some(Err(self.trap(kind, run.this)));
        }
        if let Some(&Frame::Loop { parent, running }) = self.state.stack.last() {
            if running != 0 {
                self.set_exec(running);
                run.pc = body_pc;
            } else {
                self.state.stack.pop();
                self.set_exec(parent);
            }
        }
        None
    }

    /// [`crate::bytecode::Op::SwitchBegin`].
    #[inline(always)]
    pub(super) fn switch_begin(&mut self, run: &mut Run<'_>) -> Flow {
        run.flush(self.active);
        let parent = self.state.exec;
        self.state.stack.push(Frame::Switch { parent });
        None
    }

    /// [`crate::bytecode::Op::Case`].
    #[inline(always)]
    pub(super) fn case(
        &mut self,
        run: &mut Run<'_>,
        cond: Reg,
        fallthrough: bool,
        next_pc: Pc,
    ) -> Flow {
        run.flush(self.active);
        if let Some(&Frame::Switch { parent }) = self.state.stack.last() {
            let taken = parent & self.mask_of(cond);
            self.branch(run.this, parent, taken);
            let carried = if fallthrough { self.state.exec } else { 0 };
            let exec = taken | carried;
            self.set_exec(exec);
            if exec == 0 {
                run.pc = next_pc;
            }
        }
        None
    }

    /// `break`, `continue`, `return` and (outside derivative programs)
    /// `discard`: the active lanes leave to `to`; if none is left, jump to
    /// `skip`.
    #[inline(always)]
    fn exit(&mut self, run: &mut Run<'_>, to: Leave, skip: Pc) -> Flow {
        run.flush(self.active);
        self.leave(self.state.exec, to);
        if self.state.exec == 0 {
            run.pc = skip;
        }
        None
    }

    /// [`crate::bytecode::Op::Break`].
    #[inline(always)]
    pub(super) fn break_(&mut self, run: &mut Run<'_>, skip: Pc) -> Flow {
        self.exit(run, Leave::Break, skip)
    }

    /// [`crate::bytecode::Op::Continue`].
    #[inline(always)]
    pub(super) fn continue_(&mut self, run: &mut Run<'_>, skip: Pc) -> Flow {
        self.exit(run, Leave::Continue, skip)
    }

    /// [`crate::bytecode::Op::Return`].
    #[inline(always)]
    pub(super) fn return_(&mut self, run: &mut Run<'_>, skip: Pc) -> Flow {
        self.exit(run, Leave::Return, skip)
    }

    /// [`crate::bytecode::Op::Kill`]: in programs with derivatives the
    /// active lanes are demoted to helpers (they keep executing, never
    /// write), otherwise they leave.
    #[inline(always)]
    pub(super) fn kill(&mut self, run: &mut Run<'_>, skip: Pc) -> Flow {
        if self.demote {
            let exec = self.state.exec;
            self.state.killed |= exec & !self.state.helpers;
            self.state.helpers |= exec;
            return None;
        }
        self.exit(run, Leave::Kill, skip)
    }

    /// [`crate::bytecode::Op::CallBegin`].
    #[inline(always)]
    pub(super) fn call_begin(&mut self, _run: &mut Run<'_>, func: u32) -> Flow {
        let parent = self.state.exec;
        self.state.stack.push(Frame::Call { parent, func });
        None
    }

    /// [`crate::bytecode::Op::End`].
    #[inline(always)]
    pub(super) fn end(&mut self, run: &mut Run<'_>) -> Flow {
        run.pc = run.this;
        Some(Ok(Status::Done))
    }
}
