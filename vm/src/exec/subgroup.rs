//! Subgroup operations: the warp is the subgroup, and these handlers read
//! other lanes of their operand ([`Op::SubgroupReduce`], [`Op::Ballot`],
//! [`Op::Shuffle`], [`Op::BroadcastFirst`]). Only lanes of the exec mask
//! take part. They are rare and loop over lanes with branches, so they are
//! kept out of line, away from the ALU loop.

use super::lanes::Lanes;
#[cfg(doc)]
use crate::bytecode::Op;
use crate::bytecode::{Reg, Scan, Shuffle, SubgroupOp};
use crate::scalar;

/// `op(x, acc)`, with the interpreter's own arithmetic.
fn combine(op: SubgroupOp, x: u32, acc: u32) -> u32 {
    match op {
        SubgroupOp::IAdd => scalar::iadd(x, acc),
        SubgroupOp::FAdd => scalar::fadd(x, acc),
        SubgroupOp::IMul => scalar::imul(x, acc),
        SubgroupOp::FMul => scalar::fmul(x, acc),
        SubgroupOp::SMin => scalar::smin(x, acc),
        SubgroupOp::UMin => scalar::umin(x, acc),
        SubgroupOp::FMin => scalar::fmin(x, acc),
        SubgroupOp::SMax => scalar::smax(x, acc),
        SubgroupOp::UMax => scalar::umax(x, acc),
        SubgroupOp::FMax => scalar::fmax(x, acc),
        SubgroupOp::And => scalar::and(x, acc),
        SubgroupOp::Or => scalar::or(x, acc),
        SubgroupOp::Xor => scalar::xor(x, acc),
    }
}

impl<const W: usize> Lanes<W> {
    fn lane_active(&self, lane: usize) -> bool {
        lane < W && self.state.exec >> lane & 1 != 0
    }

    /// [`Op::SubgroupReduce`]: one fold in lane order over the active lanes.
    #[inline(never)]
    pub(super) fn subgroup_reduce(&mut self, op: SubgroupOp, scan: Scan, dst: Reg, a: Reg) {
        let v = self.regs[a.idx()];
        let mut acc = op.identity();
        let mut d = [0u32; W];
        for (l, out) in d.iter_mut().enumerate() {
            let before = acc;
            if self.lane_active(l) {
                acc = combine(op, v[l], acc);
            }
            *out = match scan {
                Scan::Exclusive => before,
                Scan::Inclusive | Scan::Reduce => acc,
            };
        }
        if scan == Scan::Reduce {
            d = [acc; W];
        }
        self.regs[dst.idx()] = d;
    }

    /// [`Op::Ballot`].
    #[inline(never)]
    pub(super) fn ballot(&mut self, dst: Reg, pred: Reg) {
        let p = self.regs[pred.idx()];
        let mut bits = 0u64;
        for (l, &p) in p.iter().enumerate() {
            if p != 0 && self.lane_active(l) {
                bits |= 1 << l;
            }
        }
        let words = [bits as u32, (bits >> 32) as u32, 0, 0];
        for (k, word) in words.into_iter().enumerate() {
            self.regs[dst.idx() + k] = [word; W];
        }
    }

    /// [`Op::Shuffle`].
    #[inline(never)]
    pub(super) fn shuffle(&mut self, mode: Shuffle, dst: Reg, a: Reg, i: Reg) {
        let (v, idx) = (self.regs[a.idx()], self.regs[i.idx()]);
        let mut d = [0u32; W];
        for (l, out) in d.iter_mut().enumerate() {
            let i = idx[l] as usize;
            let source = match mode {
                Shuffle::Index => Some(i),
                Shuffle::Up => l.checked_sub(i),
                Shuffle::Down => l.checked_add(i),
                Shuffle::Xor => Some(l ^ i),
                Shuffle::Quad => (i < 4).then_some((l & !3) | i),
            };
            *out = match source {
                Some(s) if self.lane_active(s) => v[s],
                _ => 0,
            };
        }
        self.regs[dst.idx()] = d;
    }

    /// [`Op::BroadcastFirst`].
    #[inline(never)]
    pub(super) fn broadcast_first(&mut self, dst: Reg, a: Reg) {
        let exec = self.state.exec;
        let value = if exec == 0 {
            0
        } else {
            self.regs[a.idx()][exec.trailing_zeros() as usize]
        };
        self.regs[dst.idx()] = [value; W];
    }
}
