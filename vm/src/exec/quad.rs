//! Quad operations of fragment warps: [`Op::Deriv`], and the quad
//! differences implicit-LOD sampling takes its gradients from
//! ([`quad_deriv`]).

use super::lanes::{f, Lanes};
#[cfg(doc)]
use crate::bytecode::Op;
use crate::bytecode::{DerivAxis, Reg};

impl<const W: usize> Lanes<W> {
    /// [`Op::Deriv`]: per 2x2 quad (lanes `4q..4q + 4` = TL, TR, BL, BR),
    /// differences along `axis`, one per row/column (`fine`) or one per
    /// quad (coarse, from the top-left pixel). Every lane is written.
    #[inline(never)]
    pub(super) fn deriv(&mut self, axis: DerivAxis, fine: bool, dst: Reg, a: Reg) {
        let d = quad_deriv::<W>(&self.regs[a.idx()], axis, fine);
        self.regs[dst.idx()] = d;
    }
}

/// Screen-space differences of `v` over the 2x2 quads of a warp (see
/// [`Op::Deriv`] for the formulas). Lanes past the last whole quad are 0.
pub(super) fn quad_deriv<const W: usize>(v: &[u32; W], axis: DerivAxis, fine: bool) -> [u32; W] {
    let mut d = [0u32; W];
    let sub = |a: u32, b: u32| (f(a) - f(b)).to_bits();
    for q in 0..W / 4 {
        let [tl, tr, bl, br] = [v[4 * q], v[4 * q + 1], v[4 * q + 2], v[4 * q + 3]];
        let out: [u32; 4] = match (axis, fine) {
            (DerivAxis::X, true) => {
                let (top, bottom) = (sub(tr, tl), sub(br, bl));
                [top, top, bottom, bottom]
            }
            (DerivAxis::Y, true) => {
                let (left, right) = (sub(bl, tl), sub(br, tr));
                [left, right, left, right]
            }
            (DerivAxis::X, false) => [sub(tr, tl); 4],
            (DerivAxis::Y, false) => [sub(bl, tl); 4],
        };
        d[4 * q..4 * q + 4].copy_from_slice(&out);
    }
    d
}
