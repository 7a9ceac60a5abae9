//! Handlers of the arithmetic instructions that are not one
//! [`crate::scalar`] function in a lane loop: the bit functions
//! ([`Op::Bits`], [`Op::ExtractBits`], [`Op::InsertBits`]) and the float
//! built-ins ([`Op::Math1`], [`Op::Math2`]), which depend on the warp's
//! [`MathMode`].

use super::lanes::{bin, bin2, binf, f, un, unf, Lanes};
#[cfg(doc)]
use crate::bytecode::Op;
use crate::bytecode::{Bits1, Math1, Math2, Reg};
use crate::math;
use crate::precision::{self, MathMode};
use crate::scalar;

impl<const W: usize> Lanes<W> {
    /// [`Op::Bits`].
    #[inline(always)]
    pub(super) fn bits(&mut self, func: Bits1, dst: Reg, a: Reg) {
        match func {
            Bits1::CountOneBits => un!(self, dst, a, |x| x.count_ones()),
            Bits1::CountLeadingZeros => un!(self, dst, a, |x| x.leading_zeros()),
            Bits1::CountTrailingZeros => un!(self, dst, a, |x| x.trailing_zeros()),
            Bits1::ReverseBits => un!(self, dst, a, |x| x.reverse_bits()),
            Bits1::FirstLeadingBitU => un!(self, dst, a, |x| scalar::first_leading_bit_u(x)),
            Bits1::FirstLeadingBitS => un!(self, dst, a, |x| scalar::first_leading_bit_s(x)),
            Bits1::FirstTrailingBit => un!(self, dst, a, |x| scalar::first_trailing_bit(x)),
        }
    }

    /// [`Op::ExtractBits`].
    #[inline(always)]
    pub(super) fn extract_bits(&mut self, dst: Reg, e: Reg, offset: Reg, count: Reg, signed: bool) {
        let (ev, ov, cv) = (
            self.regs[e.idx()],
            self.regs[offset.idx()],
            self.regs[count.idx()],
        );
        let mut d = [0u32; W];
        for l in 0..W {
            d[l] = scalar::extract_bits(ev[l], ov[l], cv[l], signed);
        }
        self.regs[dst.idx()] = d;
    }

    /// [`Op::InsertBits`].
    #[inline(always)]
    pub(super) fn insert_bits(&mut self, dst: Reg, e: Reg, newbits: Reg, offset: Reg, count: Reg) {
        let (ev, nv) = (self.regs[e.idx()], self.regs[newbits.idx()]);
        let (ov, cv) = (self.regs[offset.idx()], self.regs[count.idx()]);
        let mut d = [0u32; W];
        for l in 0..W {
            d[l] = scalar::insert_bits(ev[l], nv[l], ov[l], cv[l]);
        }
        self.regs[dst.idx()] = d;
    }

    /// [`Op::Math2`]: in the default mode the WGSL formulas of
    /// [`crate::math`]; `atan2` and `pow` follow the precision of another
    /// [`MathMode`] (and its flushing).
    #[inline(always)]
    pub(super) fn math2(&mut self, func: Math2, dst: Reg, a: Reg, b: Reg) {
        match func {
            Math2::Atan2 | Math2::Pow if self.state.math != MathMode::default() => {
                let mode = self.state.math;
                let fl = |v: f32| {
                    if mode.flush_denormals {
                        precision::flush(v)
                    } else {
                        v
                    }
                };
                binf!(self, dst, a, b, |x, y| fl(precision::math2(
                    mode.precision,
                    func,
                    fl(x),
                    fl(y)
                )))
            }
            Math2::Atan2 => binf!(self, dst, a, b, |y, x| math::atan2(y, x)),
            Math2::Pow => bin2!(self, dst, a, b, |x, y| math::pow(f(x), f(y)).to_bits()),
            Math2::Step => {
                binf!(self, dst, a, b, |edge, x| if x >= edge { 1.0 } else { 0.0 })
            }
            Math2::Ldexp => bin!(self, dst, a, b, |x, e| math::ldexp(f(x), e as i32)
                .to_bits()),
        }
    }

    /// A one-operand float built-in under a non-default [`MathMode`]:
    /// transcendental functions in the chosen precision, the others as
    /// usual; with `flush_denormals`, subnormal inputs and float results of
    /// every built-in become zero (`FrexpExp`'s integer result is kept).
    #[inline(never)]
    fn math1_mode(&mut self, func: Math1, dst: Reg, a: Reg) {
        use Math1::*;
        let mode = self.state.math;
        let transcendental = matches!(
            func,
            Sin | Cos
                | Tan
                | Asin
                | Acos
                | Atan
                | Sinh
                | Cosh
                | Tanh
                | Asinh
                | Acosh
                | Atanh
                | Exp
                | Exp2
                | Log
                | Log2
                | InverseSqrt
        );
        if transcendental {
            let flush = mode.flush_denormals;
            unf!(self, dst, a, |x| {
                let x = if flush { precision::flush(x) } else { x };
                let r = precision::math1(mode.precision, func, x);
                if flush {
                    precision::flush(r)
                } else {
                    r
                }
            });
            return;
        }
        // Rounding to f16 (also every f16 result): flushing makes f16
        // subnormals zero of the same sign, as f32 ones.
        if func == QuantizeToF16 && mode.flush_denormals {
            unf!(self, dst, a, |x| {
                let r = half::f16::from_f32(precision::flush(x));
                if r.classify() == std::num::FpCategory::Subnormal {
                    0.0f32.copysign(x)
                } else {
                    r.to_f32()
                }
            });
            return;
        }
        // Exact in every precision: run the usual code, flushing around it.
        let saved = std::mem::take(&mut self.state.math);
        if mode.flush_denormals {
            let input = self.regs[a.idx()];
            self.regs[a.idx()] = input.map(|b| precision::flush(f32::from_bits(b)).to_bits());
            self.math1(func, dst, a);
            if dst != a {
                self.regs[a.idx()] = input;
            }
            // `FrexpExp` writes an `i32`: small exponents must not be
            // mistaken for subnormal floats.
            if func != FrexpExp {
                let r = self.regs[dst.idx()];
                self.regs[dst.idx()] = r.map(|b| precision::flush(f32::from_bits(b)).to_bits());
            }
        } else {
            self.math1(func, dst, a);
        }
        self.state.math = saved;
    }

    #[inline(never)]
    pub(super) fn math1(&mut self, func: Math1, dst: Reg, a: Reg) {
        use Math1::*;
        if self.state.math != MathMode::default() {
            return self.math1_mode(func, dst, a);
        }
        match func {
            Sin => unf!(self, dst, a, |x| math::sin(x)),
            Cos => unf!(self, dst, a, |x| math::cos(x)),
            Tan => unf!(self, dst, a, |x| math::tan(x)),
            Asin => unf!(self, dst, a, |x| math::asin(x)),
            Acos => unf!(self, dst, a, |x| math::acos(x)),
            Atan => unf!(self, dst, a, |x| math::atan(x)),
            Sinh => unf!(self, dst, a, |x| math::sinh(x)),
            Cosh => unf!(self, dst, a, |x| math::cosh(x)),
            Tanh => unf!(self, dst, a, |x| math::tanh(x)),
            Asinh => unf!(self, dst, a, |x| math::asinh(x)),
            Acosh => unf!(self, dst, a, |x| math::acosh(x)),
            Atanh => unf!(self, dst, a, |x| math::atanh(x)),
            Exp => unf!(self, dst, a, |x| math::exp(x)),
            Exp2 => unf!(self, dst, a, |x| math::exp2(x)),
            Log => unf!(self, dst, a, |x| math::log(x)),
            Log2 => unf!(self, dst, a, |x| math::log2(x)),
            Sqrt => unf!(self, dst, a, |x| x.sqrt()),
            InverseSqrt => unf!(self, dst, a, |x| math::inverse_sqrt(x)),
            Floor => unf!(self, dst, a, |x| math::floor(x)),
            Ceil => unf!(self, dst, a, |x| math::ceil(x)),
            Round => unf!(self, dst, a, |x| math::round(x)),
            Trunc => unf!(self, dst, a, |x| math::trunc(x)),
            Fract => unf!(self, dst, a, |x| math::fract(x)),
            Sign => un!(self, dst, a, |x| {
                let v = f(x);
                if v > 0.0 {
                    1.0f32.to_bits()
                } else if v < 0.0 {
                    (-1.0f32).to_bits()
                } else if v == 0.0 {
                    x // keeps the sign of zero
                } else {
                    0
                }
            }),
            Saturate => unf!(self, dst, a, |x| if x > 0.0 { x.min(1.0) } else { 0.0 }),
            Degrees => unf!(self, dst, a, |x| x * 57.295_78),
            Radians => unf!(self, dst, a, |x| x * 0.017_453_292),
            QuantizeToF16 => unf!(self, dst, a, |x| half::f16::from_f32(x).to_f32()),
            FrexpFract => unf!(self, dst, a, |x| math::frexp(x).0),
            FrexpExp => un!(self, dst, a, |x| math::frexp(f(x)).1 as u32),
        }
    }
}
