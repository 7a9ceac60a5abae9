//! Subgroup operations (`enable subgroups;`): a subgroup is one warp, so
//! each operation is one VM instruction per component over the warp's
//! active lanes (see the subgroup section of the instruction table).
//!
//! - `subgroupAdd/Mul/Min/Max/And/Or/Xor` and their inclusive/exclusive
//!   scans: one [`Op::SubgroupReduce`] per component, with the operation of
//!   the component's type (`Min` of an `i32` is `SMin`...);
//!   `subgroupAll/Any` are `And`/`Or` reductions of the bool;
//! - `subgroupBallot(p)`: [`Op::Ballot`] (`p` defaults to `true`);
//! - `subgroupBroadcastFirst`: [`Op::BroadcastFirst`]; `subgroupBroadcast`
//!   and `subgroupShuffle` an [`Op::Shuffle`] by index, the `Up`/`Down`/
//!   `Xor` shuffles theirs, `quadBroadcast` the quad shuffle and
//!   `quadSwapX/Y/Diagonal` a shuffle by `xor` 1, 2 and 3 (lanes `4q..4q+4`
//!   being a quad: TL, TR, BL, BR in fragment warps);
//! - `subgroupBarrier()`: nothing, since a warp runs in lockstep (every lane
//!   finishes an instruction, its memory accesses included, before the next).
//!
//! A fragment shader with subgroup operations runs on quads with helper
//! lanes, like one with derivatives (`image::needs_quads`), so that its
//! subgroups are made of quads as on GPUs.

use super::{FnCtx, Lowerer, Result};
use naga::{
    CollectiveOperation, Direction, Expression as E, GatherMode, Handle, SubgroupOperation,
};
use wgsim_vm::bytecode::{Op, Reg, ScalarKind, Scan, Shuffle, SubgroupOp};

impl<'a> Lowerer<'a> {
    /// `subgroupBallot(predicate)`.
    pub(super) fn subgroup_ballot(
        &mut self,
        ctx: &mut FnCtx<'a>,
        result: Handle<E>,
        predicate: Option<Handle<E>>,
    ) -> Result<()> {
        let pred = match predicate {
            Some(p) => self.scalar(ctx, p)?,
            None => self.konst(1)?,
        };
        let dst = self.alloc(4)?;
        self.emit(Op::Ballot { dst, pred });
        self.bind(ctx, result, (0..4).map(|k| dst.offset(k)).collect())
    }

    /// A reduction or scan, component by component.
    pub(super) fn subgroup_collective(
        &mut self,
        ctx: &mut FnCtx<'a>,
        op: SubgroupOperation,
        collective: CollectiveOperation,
        argument: Handle<E>,
        result: Handle<E>,
    ) -> Result<()> {
        let scan = match collective {
            CollectiveOperation::Reduce => Scan::Reduce,
            CollectiveOperation::InclusiveScan => Scan::Inclusive,
            CollectiveOperation::ExclusiveScan => Scan::Exclusive,
        };
        let values = self.value(ctx, argument)?;
        let kinds = self.kinds(ctx, argument)?;
        let mut out = Vec::with_capacity(values.len());
        for (&a, &kind) in values.iter().zip(&kinds) {
            let dst = self.alloc(1)?;
            self.emit(Op::SubgroupReduce {
                op: reduction(op, kind),
                scan,
                dst,
                a,
            });
            // An `f16` sum or product is folded in `f32` and rounded once.
            let float = matches!(op, SubgroupOperation::Add | SubgroupOperation::Mul);
            out.push(if kind == ScalarKind::Half && float {
                self.round_half(dst)?
            } else {
                dst
            });
        }
        self.bind(ctx, result, out)
    }

    /// A broadcast, shuffle or quad operation, component by component.
    pub(super) fn subgroup_gather(
        &mut self,
        ctx: &mut FnCtx<'a>,
        mode: GatherMode,
        argument: Handle<E>,
        result: Handle<E>,
    ) -> Result<()> {
        let how = match mode {
            GatherMode::BroadcastFirst => None,
            GatherMode::Broadcast(i) | GatherMode::Shuffle(i) => {
                Some((Shuffle::Index, self.scalar(ctx, i)?))
            }
            GatherMode::ShuffleUp(i) => Some((Shuffle::Up, self.scalar(ctx, i)?)),
            GatherMode::ShuffleDown(i) => Some((Shuffle::Down, self.scalar(ctx, i)?)),
            GatherMode::ShuffleXor(i) => Some((Shuffle::Xor, self.scalar(ctx, i)?)),
            GatherMode::QuadBroadcast(i) => Some((Shuffle::Quad, self.scalar(ctx, i)?)),
            GatherMode::QuadSwap(direction) => {
                let mask = match direction {
                    Direction::X => 1,
                    Direction::Y => 2,
                    Direction::Diagonal => 3,
                };
                Some((Shuffle::Xor, self.konst(mask)?))
            }
        };
        let values = self.value(ctx, argument)?;
        let mut out = Vec::with_capacity(values.len());
        for a in values {
            let dst: Reg = self.alloc(1)?;
            self.emit(match how {
                None => Op::BroadcastFirst { dst, a },
                Some((mode, i)) => Op::Shuffle { mode, dst, a, i },
            });
            out.push(dst);
        }
        self.bind(ctx, result, out)
    }
}

/// The VM's combining operation for WGSL's `op` on a component of `kind`.
fn reduction(op: SubgroupOperation, kind: ScalarKind) -> SubgroupOp {
    use SubgroupOperation as S;
    let float = kind.is_float();
    let signed = kind == ScalarKind::Sint;
    match op {
        S::All | S::And => SubgroupOp::And,
        S::Any | S::Or => SubgroupOp::Or,
        S::Xor => SubgroupOp::Xor,
        S::Add if float => SubgroupOp::FAdd,
        S::Add => SubgroupOp::IAdd,
        S::Mul if float => SubgroupOp::FMul,
        S::Mul => SubgroupOp::IMul,
        S::Min if float => SubgroupOp::FMin,
        S::Min if signed => SubgroupOp::SMin,
        S::Min => SubgroupOp::UMin,
        S::Max if float => SubgroupOp::FMax,
        S::Max if signed => SubgroupOp::SMax,
        S::Max => SubgroupOp::UMax,
    }
}
