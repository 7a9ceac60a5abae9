//! Handlers of the moves that are not a plain lane loop: masked moves
//! (stores to `var`s) and dynamic register indexing.

use super::lanes::Lanes;
use crate::bytecode::Reg;

impl<const W: usize> Lanes<W> {
    /// `dst = src` in the active lanes only.
    #[inline(always)]
    pub(super) fn mov_masked(&mut self, dst: Reg, src: Reg) {
        let (si, di) = (src.idx(), dst.idx());
        debug_assert!(si < self.regs.len() && di < self.regs.len());
        let m = &self.exec_lanes;
        let base = self.regs.as_mut_ptr();
        // SAFETY: as in `bin!`.
        unsafe {
            let (sp, dp) = (base.add(si) as *const u32, base.add(di) as *mut u32);
            for (l, &m) in m.iter().enumerate() {
                let old = *dp.add(l);
                *dp.add(l) = (*sp.add(l) & m) | (old & !m);
            }
        }
    }

    /// [`crate::bytecode::Op::LoadIdx`].
    #[inline(always)]
    pub(super) fn load_idx(&mut self, dst: Reg, base: Reg, index: Reg, stride: u32, len: u32) {
        let iv = self.regs[index.idx()];
        let mut d = [0u32; W];
        for (l, (out, &i)) in d.iter_mut().zip(&iv).enumerate() {
            let i = i.min(len.saturating_sub(1));
            *out = self.regs[base.idx() + (i * stride) as usize][l];
        }
        self.regs[dst.idx()] = d;
    }

    /// [`crate::bytecode::Op::StoreIdx`]: active lanes only.
    #[inline(always)]
    pub(super) fn store_idx(&mut self, base: Reg, index: Reg, stride: u32, len: u32, src: Reg) {
        let (iv, sv) = (self.regs[index.idx()], self.regs[src.idx()]);
        let exec = self.state.exec;
        for l in 0..W {
            if exec >> l & 1 != 0 {
                let i = iv[l].min(len.saturating_sub(1));
                self.regs[base.idx() + (i * stride) as usize][l] = sv[l];
            }
        }
    }
}
