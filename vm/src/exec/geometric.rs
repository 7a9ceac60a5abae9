//! Handlers of the geometric instructions: [`Op::LengthScale`],
//! [`Op::FDot`], [`Op::FLength`] and [`Op::FNormalize`], each one loop over
//! the lanes that keeps the whole vector in CPU registers.

use super::lanes::Lanes;
#[cfg(doc)]
use crate::bytecode::Op;
use crate::bytecode::Reg;

impl<const W: usize> Lanes<W> {
    /// [`Op::LengthScale`].
    #[inline(always)]
    pub(super) fn length_scale(&mut self, dst: Reg, src: Reg, n: u8) {
        let mut m = [0u32; W];
        for k in 0..n as usize {
            let c = &self.regs[src.idx() + k];
            for l in 0..W {
                m[l] = m[l].max(c[l] & 0x7fff_ffff);
            }
        }
        let mut d = [0u32; W];
        for l in 0..W {
            d[l] = (254 - (m[l] >> 23).min(253)) << 23;
        }
        self.regs[dst.idx()] = d;
    }

    /// [`Op::FDot`].
    #[inline(always)]
    pub(super) fn fdot(&mut self, dst: Reg, a: Reg, b: Reg, n: u8) {
        let (d, a, b) = (dst.idx(), a.idx(), b.idx());
        // SAFETY: the verifier checked `n` and the ranges.
        unsafe {
            match n {
                2 => vector::dot::<W, 2>(self.regs.as_mut_ptr(), d, a, b),
                3 => vector::dot::<W, 3>(self.regs.as_mut_ptr(), d, a, b),
                _ => vector::dot::<W, 4>(self.regs.as_mut_ptr(), d, a, b),
            }
        }
    }

    /// [`Op::FLength`].
    #[inline(always)]
    pub(super) fn flength(&mut self, dst: Reg, src: Reg, n: u8) {
        self.length_or_normalize(false, dst, src, n)
    }

    /// [`Op::FNormalize`].
    #[inline(always)]
    pub(super) fn fnormalize(&mut self, dst: Reg, src: Reg, n: u8) {
        self.length_or_normalize(true, dst, src, n)
    }

    /// [`Op::FNormalize`] (`normalize`) or [`Op::FLength`].
    fn length_or_normalize(&mut self, normalize: bool, dst: Reg, src: Reg, n: u8) {
        let (d, s) = (dst.idx(), src.idx());
        let regs = self.regs.as_mut_ptr();
        macro_rules! go {
            ($n:literal) => {
                // SAFETY: the verifier checked `n` and the ranges.
                unsafe {
                    match (normalize, self.state.math.flush_denormals) {
                        (true, false) => vector::normalize::<W, $n, false>(regs, d, s),
                        (true, true) => vector::normalize::<W, $n, true>(regs, d, s),
                        (false, false) => vector::length::<W, $n, false>(regs, d, s),
                        (false, true) => vector::length::<W, $n, true>(regs, d, s),
                    }
                }
            };
        }
        match n {
            2 => go!(2),
            3 => go!(3),
            _ => go!(4),
        }
    }
}

/// The lane loops of the geometric instructions ([`Op::FDot`],
/// [`Op::FLength`], [`Op::FNormalize`]) for `N`-component vectors: one loop
/// over the lanes whose body keeps every intermediate value in CPU
/// registers, so a `normalize` reads its `N` inputs and writes its `N`
/// results once per lane instead of going through a dozen instructions'
/// worth of register-file traffic.
///
/// Each function takes the register file's base and register indices;
/// register `r + k`, lane `l` is at `base.add(r + k)` element `l`.
/// Callers guarantee that every range is in bounds (the verifier did).
mod vector {
    use crate::precision;

    /// Lane `l` of register `r + k`.
    #[inline(always)]
    unsafe fn at<const W: usize>(base: *mut [u32; W], r: usize, k: usize, l: usize) -> f32 {
        f32::from_bits(*(base.add(r + k) as *const u32).add(l))
    }

    /// `((x0*y0 + x1*y1) + x2*y2) + ...`, rounded step by step.
    #[inline(always)]
    fn dot_n<const N: usize>(x: &[f32; N], y: &[f32; N]) -> f32 {
        let mut acc = x[0] * y[0];
        for k in 1..N {
            acc += x[k] * y[k];
        }
        acc
    }

    /// `y = x * s` for the [`Op::LengthScale`] power of two `s`; returns `(y, s)`.
    #[inline(always)]
    fn scaled<const N: usize>(x: &[f32; N]) -> ([f32; N], f32) {
        let m = x.iter().fold(0u32, |m, c| m.max(c.to_bits() & 0x7fff_ffff));
        let s = f32::from_bits((254 - (m >> 23).min(253)) << 23);
        (x.map(|c| c * s), s)
    }

    /// `sqrt`, flushing around it when `FLUSH` (as `Math1 Sqrt` does).
    #[inline(always)]
    fn sqrt<const FLUSH: bool>(x: f32) -> f32 {
        if FLUSH {
            precision::flush(precision::flush(x).sqrt())
        } else {
            x.sqrt()
        }
    }

    #[inline(always)]
    pub(super) unsafe fn dot<const W: usize, const N: usize>(
        base: *mut [u32; W],
        dst: usize,
        a: usize,
        b: usize,
    ) {
        let dp = base.add(dst) as *mut u32;
        for l in 0..W {
            let x: [f32; N] = core::array::from_fn(|k| at(base, a, k, l));
            let y: [f32; N] = core::array::from_fn(|k| at(base, b, k, l));
            *dp.add(l) = dot_n(&x, &y).to_bits();
        }
    }

    #[inline(always)]
    pub(super) unsafe fn length<const W: usize, const N: usize, const FLUSH: bool>(
        base: *mut [u32; W],
        dst: usize,
        src: usize,
    ) {
        let dp = base.add(dst) as *mut u32;
        for l in 0..W {
            let x: [f32; N] = core::array::from_fn(|k| at(base, src, k, l));
            let (y, s) = scaled(&x);
            // `s` is a power of two from 2^-126 to 2^127, so `1 / s` is
            // exact and multiplying by it rounds as dividing by `s` does.
            *dp.add(l) = (sqrt::<FLUSH>(dot_n(&y, &y)) * (1.0 / s)).to_bits();
        }
    }

    #[inline(always)]
    pub(super) unsafe fn normalize<const W: usize, const N: usize, const FLUSH: bool>(
        base: *mut [u32; W],
        dst: usize,
        src: usize,
    ) {
        for l in 0..W {
            let x: [f32; N] = core::array::from_fn(|k| at(base, src, k, l));
            let (y, _) = scaled(&x);
            let inv = 1.0 / sqrt::<FLUSH>(dot_n(&y, &y));
            for (k, c) in y.iter().enumerate() {
                *(base.add(dst + k) as *mut u32).add(l) = (c * inv).to_bits();
            }
        }
    }
}
