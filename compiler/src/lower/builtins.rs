//! WGSL built-in functions (`naga::MathFunction`, `naga::RelationalFunction`).
//!
//! Functions with a VM instruction map to it (`Math1`, `Math2`, `Bits`,
//! `Pack`, ...). The others are expanded with the formula WGSL's accuracy
//! table says they are "inherited from", evaluated left to right with
//! separate roundings (never fused):
//!
//! | builtin | expansion |
//! |---|---|
//! | `clamp(x, lo, hi)` | `min(max(x, lo), hi)` |
//! | `dot(x, y)` | `((x0*y0 + x1*y1) + x2*y2) + ...` |
//! | `length(x)` | `sqrt(dot(y, y)) / s`, `y = x * s`; scalar: `abs(x)` (exact) |
//! | `distance(x, y)` | `length(x - y)` |
//! | `normalize(x)` | `y / sqrt(dot(y, y))`, `y = x * s` |
//! | `cross(x, y)` | `x[i]*y[j] - x[j]*y[i]` |
//! | `reflect(x, y)` | `x - (2.0 * dot(y, x)) * y` |
//! | `refract(x, y, z)` | `k = 1.0 - z*z*(1.0 - dot(y,x)*dot(y,x))`; `k < 0.0 ? 0.0 : z*x - (z*dot(y,x) + sqrt(k))*y` |
//! | `faceForward(x, y, z)` | `select(-x, x, dot(y, z) < 0.0)` |
//! | `mix(x, y, a)` | `x * (1.0 - a) + y * a` |
//! | `smoothstep(lo, hi, x)` | `t * t * (3.0 - 2.0 * t)`, `t = saturate((x - lo) / (hi - lo))` |
//! | `modf(x)` | `whole = trunc(x)`, `fract = x - whole` |
//! | `sign(i32)` | `max(min(x, 1), -1)` |
//! | `determinant(m)` | cofactor expansion along the first row |
//! | `dot4I8Packed(a, b)` | `dot(unpack4xI8(a), unpack4xI8(b))` (wrapping) |
//!
//! `s` in `length` and `normalize` is the power of two that brings the
//! largest component magnitude into `[1, 4)`: the plain `sqrt(dot(x, x))`
//! overflows to Inf for `|x|` above about `1.8e19` and underflows to 0 (and
//! `normalize` to NaN) below about `1e-19`, although the true results are
//! finite. Power-of-two scaling is exact, so wherever the plain formula does
//! not overflow or underflow both give the same bits.

use super::expr::{lane, MakeOp2};
use super::{FnCtx, Lowerer, Result};
use naga::{Expression as E, Handle, MathFunction as Mf, RelationalFunction as Rf, TypeInner};
use wgsim_vm::bytecode::{Bits1, Math1, Math2, Op, Pack, Reg, ScalarKind};

impl<'a> Lowerer<'a> {
    // ---- small helpers ------------------------------------------------------

    fn fmul(&mut self, a: Reg, b: Reg) -> Result<Reg> {
        self.op2(|dst, a, b| Op::FMul { dst, a, b }, a, b)
    }

    fn fadd(&mut self, a: Reg, b: Reg) -> Result<Reg> {
        self.op2(|dst, a, b| Op::FAdd { dst, a, b }, a, b)
    }

    fn fsub(&mut self, a: Reg, b: Reg) -> Result<Reg> {
        self.op2(|dst, a, b| Op::FSub { dst, a, b }, a, b)
    }

    /// `make` applied to every component.
    fn map1(&mut self, v: &[Reg], make: impl Fn(Reg, Reg) -> Op) -> Result<Vec<Reg>> {
        v.iter().map(|&a| self.op1(&make, a)).collect()
    }

    /// `make` applied component-wise, scalars splatted.
    fn map2(
        &mut self,
        a: &[Reg],
        b: &[Reg],
        make: impl Fn(Reg, Reg, Reg) -> Op,
    ) -> Result<Vec<Reg>> {
        let n = a.len().max(b.len());
        let mut out = Vec::with_capacity(n);
        for i in 0..n {
            let (Some(x), Some(y)) = (lane(a, i), lane(b, i)) else {
                return Err(self.internal("builtin argument sizes differ"));
            };
            out.push(self.op2(&make, x, y)?);
        }
        Ok(out)
    }

    fn math1(&mut self, v: &[Reg], f: Math1) -> Result<Vec<Reg>> {
        self.map1(v, move |dst, a| Op::Math1 { f, dst, a })
    }

    fn math2(&mut self, a: &[Reg], b: &[Reg], f: Math2) -> Result<Vec<Reg>> {
        self.map2(a, b, move |dst, a, b| Op::Math2 { f, dst, a, b })
    }

    /// `dot(a, b)` for floats or (wrapping) integers.
    fn dot(&mut self, a: &[Reg], b: &[Reg], kind: ScalarKind) -> Result<Reg> {
        if a.len() != b.len() || a.is_empty() {
            return Err(self.internal("dot of vectors of different sizes"));
        }
        let (mul, add): (MakeOp2, MakeOp2) = match kind {
            ScalarKind::Float => (
                |dst, a, b| Op::FMul { dst, a, b },
                |dst, a, b| Op::FAdd { dst, a, b },
            ),
            _ => (
                |dst, a, b| Op::IMul { dst, a, b },
                |dst, a, b| Op::IAdd { dst, a, b },
            ),
        };
        // Float vectors already in consecutive registers (or constant, whose
        // consecutive copies cost nothing) take one `FDot`.
        if kind == ScalarKind::Float && (2..=4).contains(&a.len()) {
            if let (Some(x), Some(y)) = (self.consecutive(a), self.consecutive(b)) {
                let (x, y) = (self.contiguous(&x)?, self.contiguous(&y)?);
                let dst = self.alloc(1)?;
                self.emit(Op::FDot {
                    dst,
                    a: x,
                    b: y,
                    n: a.len() as u8,
                });
                return Ok(dst);
            }
        }
        let mut acc = self.op2(mul, a[0], b[0])?;
        for (&x, &y) in a.iter().zip(b).skip(1) {
            let p = self.op2(mul, x, y)?;
            acc = self.op2(add, acc, p)?;
        }
        Ok(acc)
    }

    /// `v * s` and `s`, for the power of two `s` that brings `v`'s largest
    /// component magnitude `m` into `[1, 4)` (`[2^-22, 1)` when `m` is
    /// subnormal), so that `dot(v * s, v * s)` neither overflows nor
    /// underflows. With `b` the biased exponent of `m` (`m`'s bits `>> 23`),
    /// `s = 2^(127 - min(b, 253))`, built from its bits
    /// `(254 - min(b, 253)) << 23`. Scaling by a power of two is exact, so
    /// wherever `dot(v, v)` itself stays normal the scaled formulas give
    /// the same bits as the plain ones.
    fn scaled(&mut self, v: &[Reg]) -> Result<(Vec<Reg>, Reg)> {
        if !(2..=4).contains(&v.len()) {
            return Err(self.internal("length of a vector of 2 to 4 components"));
        }
        let src = self.contiguous(v)?;
        let s = self.alloc(1)?;
        self.emit(Op::LengthScale {
            dst: s,
            src,
            n: v.len() as u8,
        });
        let y = self.map2(v, &[s], |dst, a, b| Op::FMul { dst, a, b })?;
        Ok((y, s))
    }

    /// `sqrt(dot(v, v))` computed as `sqrt(dot(v * s, v * s)) / s`
    /// ([`Self::scaled`]), so vectors as small as the subnormals or as large
    /// as `f32::MAX` get a finite, accurate length; `abs(v)` for a scalar.
    fn length(&mut self, v: &[Reg]) -> Result<Reg> {
        match *v {
            [x] => self.op1(|dst, a| Op::FAbs { dst, a }, x),
            _ if (2..=4).contains(&v.len()) => {
                let src = self.contiguous(v)?;
                let dst = self.alloc(1)?;
                let n = v.len() as u8;
                self.emit(Op::FLength { dst, src, n });
                Ok(dst)
            }
            _ => {
                let (y, s) = self.scaled(v)?;
                let r = self.scaled_length(&y)?;
                self.op2(|dst, a, b| Op::FDiv { dst, a, b }, r, s)
            }
        }
    }

    /// `sqrt(dot(y, y))`.
    fn scaled_length(&mut self, y: &[Reg]) -> Result<Reg> {
        let d = self.dot(y, y, ScalarKind::Float)?;
        self.op1(
            |dst, a| Op::Math1 {
                f: Math1::Sqrt,
                dst,
                a,
            },
            d,
        )
    }

    /// `normalize(v)` as `(v * s) * (1 / sqrt(dot(v * s, v * s)))`
    /// ([`Self::scaled`]; one division, see [`Op::FNormalize`]);
    /// `v * (1 / abs(v))` for a scalar.
    fn normalize(&mut self, v: &[Reg]) -> Result<Vec<Reg>> {
        let (y, len) = match *v {
            [x] => (v.to_vec(), self.op1(|dst, a| Op::FAbs { dst, a }, x)?),
            _ if (2..=4).contains(&v.len()) => {
                let src = self.contiguous(v)?;
                let dst = self.alloc_value(v.len() as u32)?;
                let n = v.len() as u8;
                self.emit(Op::FNormalize {
                    dst: dst[0],
                    src,
                    n,
                });
                return Ok(dst);
            }
            _ => {
                let (y, _) = self.scaled(v)?;
                let len = self.scaled_length(&y)?;
                (y, len)
            }
        };
        let one = self.konst_f32(1.0)?;
        let inv = self.op2(|dst, a, b| Op::FDiv { dst, a, b }, one, len)?;
        self.map2(&y, &[inv], |dst, a, b| Op::FMul { dst, a, b })
    }

    /// The determinant of the submatrix of `m` (`n` rows, column-major) on
    /// `rows` x `cols`, by cofactor expansion along its first row.
    fn det(&mut self, m: &[Reg], n: usize, rows: &[usize], cols: &[usize]) -> Result<Reg> {
        let at = |r: usize, c: usize| m.get(c * n + r).copied();
        let bad = || "determinant of a malformed matrix";
        match (rows, cols) {
            ([r], [c]) => at(*r, *c).ok_or_else(|| self.internal(bad())),
            ([r0, r1], [c0, c1]) => {
                let (Some(a), Some(b), Some(c), Some(d)) =
                    (at(*r0, *c0), at(*r0, *c1), at(*r1, *c0), at(*r1, *c1))
                else {
                    return Err(self.internal(bad()));
                };
                let ad = self.fmul(a, d)?;
                let bc = self.fmul(b, c)?;
                self.fsub(ad, bc)
            }
            ([r0, sub_rows @ ..], _) => {
                let mut acc = None;
                for (j, &c) in cols.iter().enumerate() {
                    let sub_cols: Vec<usize> = cols.iter().copied().filter(|&x| x != c).collect();
                    let minor = self.det(m, n, sub_rows, &sub_cols)?;
                    let e = at(*r0, c).ok_or_else(|| self.internal(bad()))?;
                    let term = self.fmul(e, minor)?;
                    acc = Some(match acc {
                        None => term,
                        Some(s) if j % 2 == 1 => self.fsub(s, term)?,
                        Some(s) => self.fadd(s, term)?,
                    });
                }
                acc.ok_or_else(|| self.internal(bad()))
            }
            _ => Err(self.internal(bad())),
        }
    }

    // ---- the builtins -------------------------------------------------------

    pub(super) fn relational(
        &mut self,
        ctx: &mut FnCtx<'a>,
        fun: Rf,
        argument: Handle<E>,
    ) -> Result<Vec<Reg>> {
        let v = self.value(ctx, argument)?;
        match fun {
            Rf::All | Rf::Any => {
                let make: fn(Reg, Reg, Reg) -> Op = if fun == Rf::All {
                    |dst, a, b| Op::And { dst, a, b }
                } else {
                    |dst, a, b| Op::Or { dst, a, b }
                };
                let mut acc = *v
                    .first()
                    .ok_or_else(|| self.internal("all/any of nothing"))?;
                for &x in &v[1..] {
                    acc = self.op2(make, acc, x)?;
                }
                Ok(vec![acc])
            }
            Rf::IsNan => self.map1(&v, |dst, a| Op::FNe { dst, a, b: a }),
            Rf::IsInf => {
                let inf = self.konst_f32(f32::INFINITY)?;
                let abs = self.map1(&v, |dst, a| Op::FAbs { dst, a })?;
                self.map2(&abs, &[inf], |dst, a, b| Op::FEq { dst, a, b })
            }
        }
    }

    pub(super) fn math(
        &mut self,
        ctx: &mut FnCtx<'a>,
        fun: Mf,
        arg: Handle<E>,
        rest: [Option<Handle<E>>; 3],
    ) -> Result<Vec<Reg>> {
        use ScalarKind::{Float, Sint};
        let arg_ty = self.type_of(ctx, arg);
        let kind = self.kind_of(ctx, arg)?;
        let x = self.value(ctx, arg)?;
        let mut more = Vec::new();
        for a in rest.into_iter().flatten() {
            more.push(self.value(ctx, a)?);
        }
        let mut more = more.into_iter();
        let (a1, a2, a3) = (more.next(), more.next(), more.next());
        Ok(match fun {
            Mf::Abs => match kind {
                Float => self.map1(&x, |dst, a| Op::FAbs { dst, a })?,
                Sint => self.map1(&x, |dst, a| Op::SAbs { dst, a })?,
                _ => x,
            },
            Mf::Min | Mf::Max | Mf::Clamp => {
                let (min, max): (MakeOp2, MakeOp2) = match kind {
                    Float => (
                        |dst, a, b| Op::FMin { dst, a, b },
                        |dst, a, b| Op::FMax { dst, a, b },
                    ),
                    Sint => (
                        |dst, a, b| Op::SMin { dst, a, b },
                        |dst, a, b| Op::SMax { dst, a, b },
                    ),
                    _ => (
                        |dst, a, b| Op::UMin { dst, a, b },
                        |dst, a, b| Op::UMax { dst, a, b },
                    ),
                };
                match fun {
                    Mf::Min => self.map2(&x, &self.need(a1, fun)?, min)?,
                    Mf::Max => self.map2(&x, &self.need(a1, fun)?, max)?,
                    _ => {
                        let lo = self.map2(&x, &self.need(a1, fun)?, max)?;
                        self.map2(&lo, &self.need(a2, fun)?, min)?
                    }
                }
            }
            Mf::Saturate => self.math1(&x, Math1::Saturate)?,
            Mf::Cos => self.math1(&x, Math1::Cos)?,
            Mf::Cosh => self.math1(&x, Math1::Cosh)?,
            Mf::Sin => self.math1(&x, Math1::Sin)?,
            Mf::Sinh => self.math1(&x, Math1::Sinh)?,
            Mf::Tan => self.math1(&x, Math1::Tan)?,
            Mf::Tanh => self.math1(&x, Math1::Tanh)?,
            Mf::Acos => self.math1(&x, Math1::Acos)?,
            Mf::Asin => self.math1(&x, Math1::Asin)?,
            Mf::Atan => self.math1(&x, Math1::Atan)?,
            Mf::Asinh => self.math1(&x, Math1::Asinh)?,
            Mf::Acosh => self.math1(&x, Math1::Acosh)?,
            Mf::Atanh => self.math1(&x, Math1::Atanh)?,
            Mf::Radians => self.math1(&x, Math1::Radians)?,
            Mf::Degrees => self.math1(&x, Math1::Degrees)?,
            Mf::Ceil => self.math1(&x, Math1::Ceil)?,
            Mf::Floor => self.math1(&x, Math1::Floor)?,
            Mf::Round => self.math1(&x, Math1::Round)?,
            Mf::Fract => self.math1(&x, Math1::Fract)?,
            Mf::Trunc => self.math1(&x, Math1::Trunc)?,
            Mf::Exp => self.math1(&x, Math1::Exp)?,
            Mf::Exp2 => self.math1(&x, Math1::Exp2)?,
            Mf::Log => self.math1(&x, Math1::Log)?,
            Mf::Log2 => self.math1(&x, Math1::Log2)?,
            Mf::Sqrt => self.math1(&x, Math1::Sqrt)?,
            Mf::InverseSqrt => self.math1(&x, Math1::InverseSqrt)?,
            Mf::QuantizeToF16 => self.math1(&x, Math1::QuantizeToF16)?,
            Mf::Atan2 => self.math2(&x, &self.need(a1, fun)?, Math2::Atan2)?,
            Mf::Pow => self.math2(&x, &self.need(a1, fun)?, Math2::Pow)?,
            Mf::Step => self.math2(&x, &self.need(a1, fun)?, Math2::Step)?,
            Mf::Ldexp => self.math2(&x, &self.need(a1, fun)?, Math2::Ldexp)?,
            Mf::Sign => match kind {
                Float => self.math1(&x, Math1::Sign)?,
                _ => {
                    let (one, minus_one) = (self.konst(1)?, self.konst(-1i32 as u32)?);
                    let lo = self.map2(&x, &[one], |dst, a, b| Op::SMin { dst, a, b })?;
                    self.map2(&lo, &[minus_one], |dst, a, b| Op::SMax { dst, a, b })?
                }
            },
            // The result structs: `fract` then `whole` (or `exp`).
            Mf::Modf => {
                let out = self.alloc_value(2 * x.len() as u32)?;
                let (fract, whole) = out.split_at(x.len());
                for ((&f, &w), &e) in fract.iter().zip(whole).zip(&x) {
                    self.emit(Op::Math1 {
                        f: Math1::Trunc,
                        dst: w,
                        a: e,
                    });
                    self.emit(Op::FSub { dst: f, a: e, b: w });
                }
                out
            }
            Mf::Frexp => {
                let out = self.alloc_value(2 * x.len() as u32)?;
                let (fract, exp) = out.split_at(x.len());
                for ((&f, &p), &e) in fract.iter().zip(exp).zip(&x) {
                    self.emit(Op::Math1 {
                        f: Math1::FrexpFract,
                        dst: f,
                        a: e,
                    });
                    self.emit(Op::Math1 {
                        f: Math1::FrexpExp,
                        dst: p,
                        a: e,
                    });
                }
                out
            }
            Mf::Dot => vec![self.dot(&x, &self.need(a1, fun)?, kind)?],
            Mf::Dot4I8Packed | Mf::Dot4U8Packed => {
                let f = if fun == Mf::Dot4I8Packed {
                    Pack::I4x8
                } else {
                    Pack::U4x8
                };
                let (a, b) = (self.alloc(4)?, self.alloc(4)?);
                let (&xa, &xb) = (
                    x.first().ok_or_else(|| self.internal("dot4 argument"))?,
                    self.need(a1, fun)?
                        .first()
                        .ok_or_else(|| self.internal("dot4 argument"))?,
                );
                self.emit(Op::Unpack { f, dst: a, src: xa });
                self.emit(Op::Unpack { f, dst: b, src: xb });
                let av: Vec<Reg> = (0..4).map(|i| a.offset(i)).collect();
                let bv: Vec<Reg> = (0..4).map(|i| b.offset(i)).collect();
                vec![self.dot(&av, &bv, Sint)?]
            }
            Mf::Cross => {
                let y = self.need(a1, fun)?;
                let (&[x0, x1, x2], &[y0, y1, y2]) = (&x[..], &y[..]) else {
                    return Err(self.internal("cross of non-vec3"));
                };
                let out = self.alloc_value(3)?;
                let terms = [(x1, y2, x2, y1), (x2, y0, x0, y2), (x0, y1, x1, y0)];
                for (&dst, (a, b, c, d)) in out.iter().zip(terms) {
                    let p = self.fmul(a, b)?;
                    let q = self.fmul(c, d)?;
                    let r = self.fsub(p, q)?;
                    self.place(r, dst);
                }
                out
            }
            Mf::Length => vec![self.length(&x)?],
            Mf::Distance => {
                let d = self.map2(&x, &self.need(a1, fun)?, |dst, a, b| Op::FSub { dst, a, b })?;
                vec![self.length(&d)?]
            }
            Mf::Normalize => self.normalize(&x)?,
            Mf::FaceForward => {
                let d = self.dot(&self.need(a1, fun)?, &self.need(a2, fun)?, Float)?;
                let zero = self.konst_f32(0.0)?;
                let negative = self.op2(|dst, a, b| Op::FLt { dst, a, b }, d, zero)?;
                let minus = self.map1(&x, |dst, a| Op::FNeg { dst, a })?;
                let out = self.alloc_value(x.len() as u32)?;
                for ((&dst, &t), &f) in out.iter().zip(&x).zip(&minus) {
                    self.emit(Op::Select {
                        dst,
                        cond: negative,
                        t,
                        f,
                    });
                }
                out
            }
            Mf::Reflect => {
                let y = self.need(a1, fun)?;
                let d = self.dot(&y, &x, Float)?;
                let two = self.konst_f32(2.0)?;
                let t = self.fmul(two, d)?;
                let ty = self.map2(&[t], &y, |dst, a, b| Op::FMul { dst, a, b })?;
                self.map2(&x, &ty, |dst, a, b| Op::FSub { dst, a, b })?
            }
            Mf::Refract => {
                let (y, z) = (self.need(a1, fun)?, self.need(a2, fun)?);
                let &[eta] = &z[..] else {
                    return Err(self.internal("refract ratio is not a scalar"));
                };
                let d = self.dot(&y, &x, Float)?;
                let one = self.konst_f32(1.0)?;
                let dd = self.fmul(d, d)?;
                let omd = self.fsub(one, dd)?;
                let ee = self.fmul(eta, eta)?;
                let t = self.fmul(ee, omd)?;
                let k = self.fsub(one, t)?;
                let sk = self.op1(
                    |dst, a| Op::Math1 {
                        f: Math1::Sqrt,
                        dst,
                        a,
                    },
                    k,
                )?;
                let ed = self.fmul(eta, d)?;
                let s = self.fadd(ed, sk)?;
                let zero = self.konst_f32(0.0)?;
                let negative = self.op2(|dst, a, b| Op::FLt { dst, a, b }, k, zero)?;
                let a = self.map2(&[eta], &x, |dst, a, b| Op::FMul { dst, a, b })?;
                let b = self.map2(&[s], &y, |dst, a, b| Op::FMul { dst, a, b })?;
                let r = self.map2(&a, &b, |dst, a, b| Op::FSub { dst, a, b })?;
                let out = self.alloc_value(x.len() as u32)?;
                for (&dst, &f) in out.iter().zip(&r) {
                    self.emit(Op::Select {
                        dst,
                        cond: negative,
                        t: zero,
                        f,
                    });
                }
                out
            }
            Mf::Fma => {
                let (y, z) = (self.need(a1, fun)?, self.need(a2, fun)?);
                let n = x.len().max(y.len()).max(z.len());
                let mut out = Vec::with_capacity(n);
                for i in 0..n {
                    let (Some(a), Some(b), Some(c)) = (lane(&x, i), lane(&y, i), lane(&z, i))
                    else {
                        return Err(self.internal("fma argument sizes"));
                    };
                    let dst = self.alloc(1)?;
                    self.emit(Op::Fma { dst, a, b, c });
                    out.push(dst);
                }
                out
            }
            Mf::Mix => {
                let (y, a) = (self.need(a1, fun)?, self.need(a2, fun)?);
                let one = self.konst_f32(1.0)?;
                let oma = self.map2(&[one], &a, |dst, a, b| Op::FSub { dst, a, b })?;
                let p = self.map2(&x, &oma, |dst, a, b| Op::FMul { dst, a, b })?;
                let q = self.map2(&y, &a, |dst, a, b| Op::FMul { dst, a, b })?;
                self.map2(&p, &q, |dst, a, b| Op::FAdd { dst, a, b })?
            }
            Mf::SmoothStep => {
                // smoothstep(low = x, high = a1, x = a2)
                let (high, v) = (self.need(a1, fun)?, self.need(a2, fun)?);
                let num = self.map2(&v, &x, |dst, a, b| Op::FSub { dst, a, b })?;
                let den = self.map2(&high, &x, |dst, a, b| Op::FSub { dst, a, b })?;
                let q = self.map2(&num, &den, |dst, a, b| Op::FDiv { dst, a, b })?;
                let t = self.math1(&q, Math1::Saturate)?;
                let (two, three) = (self.konst_f32(2.0)?, self.konst_f32(3.0)?);
                let tt = self.map2(&t, &t, |dst, a, b| Op::FMul { dst, a, b })?;
                let two_t = self.map2(&[two], &t, |dst, a, b| Op::FMul { dst, a, b })?;
                let r = self.map2(&[three], &two_t, |dst, a, b| Op::FSub { dst, a, b })?;
                self.map2(&tt, &r, |dst, a, b| Op::FMul { dst, a, b })?
            }
            Mf::Transpose => {
                let TypeInner::Matrix { columns, rows, .. } = *arg_ty else {
                    return Err(self.internal("transpose of a non-matrix"));
                };
                let (c, r) = (columns as usize, rows as usize);
                if x.len() != c * r {
                    return Err(self.internal("transpose of a malformed matrix"));
                }
                let mut out = Vec::with_capacity(c * r);
                for j in 0..r {
                    for i in 0..c {
                        out.push(x[i * r + j]);
                    }
                }
                out
            }
            Mf::Determinant => {
                let TypeInner::Matrix { columns, .. } = *arg_ty else {
                    return Err(self.internal("determinant of a non-matrix"));
                };
                let n = columns as usize;
                let all: Vec<usize> = (0..n).collect();
                vec![self.det(&x, n, &all, &all)?]
            }
            Mf::CountTrailingZeros => self.bits(&x, Bits1::CountTrailingZeros)?,
            Mf::CountLeadingZeros => self.bits(&x, Bits1::CountLeadingZeros)?,
            Mf::CountOneBits => self.bits(&x, Bits1::CountOneBits)?,
            Mf::ReverseBits => self.bits(&x, Bits1::ReverseBits)?,
            Mf::FirstTrailingBit => self.bits(&x, Bits1::FirstTrailingBit)?,
            Mf::FirstLeadingBit => self.bits(
                &x,
                if kind == Sint {
                    Bits1::FirstLeadingBitS
                } else {
                    Bits1::FirstLeadingBitU
                },
            )?,
            Mf::ExtractBits => {
                let (offset, count) = (self.need(a1, fun)?, self.need(a2, fun)?);
                let (&[o], &[c]) = (&offset[..], &count[..]) else {
                    return Err(self.internal("extractBits offset and count are scalars"));
                };
                let signed = kind == Sint;
                self.map1(&x, |dst, e| Op::ExtractBits {
                    dst,
                    e,
                    offset: o,
                    count: c,
                    signed,
                })?
            }
            Mf::InsertBits => {
                let (newbits, offset, count) = (
                    self.need(a1, fun)?,
                    self.need(a2, fun)?,
                    self.need(a3, fun)?,
                );
                let (&[o], &[c]) = (&offset[..], &count[..]) else {
                    return Err(self.internal("insertBits offset and count are scalars"));
                };
                self.map2(&x, &newbits, |dst, e, n| Op::InsertBits {
                    dst,
                    e,
                    newbits: n,
                    offset: o,
                    count: c,
                })?
            }
            Mf::Pack4x8snorm => self.pack(&x, Pack::Snorm4x8)?,
            Mf::Pack4x8unorm => self.pack(&x, Pack::Unorm4x8)?,
            Mf::Pack2x16snorm => self.pack(&x, Pack::Snorm2x16)?,
            Mf::Pack2x16unorm => self.pack(&x, Pack::Unorm2x16)?,
            Mf::Pack2x16float => self.pack(&x, Pack::Float2x16)?,
            Mf::Pack4xI8 => self.pack(&x, Pack::I4x8)?,
            Mf::Pack4xU8 => self.pack(&x, Pack::U4x8)?,
            Mf::Pack4xI8Clamp => self.pack(&x, Pack::I4x8Clamp)?,
            Mf::Pack4xU8Clamp => self.pack(&x, Pack::U4x8Clamp)?,
            Mf::Unpack4x8snorm => self.unpack(&x, Pack::Snorm4x8)?,
            Mf::Unpack4x8unorm => self.unpack(&x, Pack::Unorm4x8)?,
            Mf::Unpack2x16snorm => self.unpack(&x, Pack::Snorm2x16)?,
            Mf::Unpack2x16unorm => self.unpack(&x, Pack::Unorm2x16)?,
            Mf::Unpack2x16float => self.unpack(&x, Pack::Float2x16)?,
            Mf::Unpack4xI8 => self.unpack(&x, Pack::I4x8)?,
            Mf::Unpack4xU8 => self.unpack(&x, Pack::U4x8)?,
            Mf::Outer | Mf::Inverse => {
                return Err(self.unsupported(format!("{fun:?} (not a WGSL builtin)")))
            }
        })
    }

    fn bits(&mut self, v: &[Reg], f: Bits1) -> Result<Vec<Reg>> {
        self.map1(v, move |dst, a| Op::Bits { f, dst, a })
    }

    fn pack(&mut self, v: &[Reg], f: Pack) -> Result<Vec<Reg>> {
        if v.len() != f.components() as usize {
            return Err(self.internal("packed vector size"));
        }
        let src = self.contiguous(v)?;
        let dst = self.alloc(1)?;
        self.emit(Op::Pack { f, dst, src });
        Ok(vec![dst])
    }

    fn unpack(&mut self, v: &[Reg], f: Pack) -> Result<Vec<Reg>> {
        let &[src] = v else {
            return Err(self.internal("unpack of a non-scalar"));
        };
        let n = f.components();
        let dst = self.alloc(n)?;
        self.emit(Op::Unpack { f, dst, src });
        Ok((0..n).map(|i| dst.offset(i)).collect())
    }

    /// A builtin's optional argument that must be there.
    fn need(&self, arg: Option<Vec<Reg>>, fun: Mf) -> Result<Vec<Reg>> {
        arg.ok_or_else(|| self.internal(format!("{fun:?} is missing an argument")))
    }
}

#[cfg(test)]
mod tests {
    use crate::{compile, CompileOptions, ShaderModule};
    use std::sync::atomic::Ordering;
    use wgsim_vm::exec::{words_from_bytes, ExecOptions, Warp};

    /// Run `body` (WGSL statements reading `v: vec3<f32>` and writing
    /// `out: array<f32, 4>`) on one lane with `v = input`.
    fn run(input: [f32; 3], body: &str) -> [f32; 4] {
        let source = format!(
            "@group(0) @binding(0) var<storage, read> input: vec3<f32>;
            @group(0) @binding(1) var<storage, read_write> out: array<f32, 4>;
            @compute @workgroup_size(1)
            fn main() {{ let v = input; {body} }}"
        );
        let module = ShaderModule::parse("t.wgsl", &source).unwrap_or_else(|e| panic!("{e}"));
        let program =
            compile(&module, None, &CompileOptions::default()).unwrap_or_else(|e| panic!("{e}"));
        let bytes: Vec<u8> = input.iter().flat_map(|x| x.to_le_bytes()).collect();
        let memories = [words_from_bytes(&bytes), words_from_bytes(&[0; 16])];
        let views: Vec<&[_]> = memories.iter().map(|m| &m[..]).collect();
        let mut warp = Warp::new(&program, 1).unwrap();
        warp.start(1);
        warp.run(&program, &views, &ExecOptions::default()).unwrap();
        let mut out = [0.0; 4];
        for (o, w) in out.iter_mut().zip(memories[1].iter()) {
            *o = f32::from_bits(w.load(Ordering::Relaxed));
        }
        out
    }

    fn normalize_and_length(v: [f32; 3]) -> [f32; 4] {
        run(
            v,
            "let n = normalize(v); out[0] = n.x; out[1] = n.y; out[2] = n.z; out[3] = length(v);",
        )
    }

    #[test]
    fn length_and_normalize_of_huge_and_tiny_vectors_stay_finite() {
        // (3, 4, 12) * 2^k has length 13 * 2^k and direction (3, 4, 12) / 13
        // for every k: the plain formula overflows to Inf for 2^100 and
        // underflows to 0 (normalize: NaN) for 2^-100 and the subnormals.
        let direction = [3.0 / 13.0, 4.0 / 13.0, 12.0 / 13.0];
        for k in [-149, -140, -100, -64, 0, 64, 100, 122] {
            let s = 2f64.powi(k);
            let v = [3.0 * s, 4.0 * s, 12.0 * s].map(|x| x as f32);
            let got = normalize_and_length(v);
            // Subnormal components carry few significant bits: at 2^-149
            // only 3, 4 and 12 times the smallest subnormal, exactly.
            for (g, d) in got.iter().zip(direction) {
                assert!(((*g as f64) - d).abs() < 1e-6, "k = {k}: {got:?}");
            }
            let want = 13.0 * s;
            assert!(
                ((got[3] as f64) - want).abs() <= want * 1.2e-7,
                "k = {k}: length {} vs {want}",
                got[3]
            );
        }
        // Components near f32::MAX: the length overflows only when the true
        // value does.
        let m = f32::MAX;
        assert_eq!(normalize_and_length([m, 0.0, 0.0]), [1.0, 0.0, 0.0, m]);
        assert_eq!(normalize_and_length([m, m, 0.0])[3], f32::INFINITY);
        let h = f32::MAX / 2.0;
        let got = normalize_and_length([h, h, 0.0]);
        let want = h as f64 * 2f64.sqrt();
        assert!((got[3] as f64 - want).abs() <= want * 1.2e-7, "{got:?}");
        assert!((got[0] as f64 - 0.5f64.sqrt()).abs() <= 1.2e-7, "{got:?}");
    }

    #[test]
    fn length_and_normalize_keep_the_plain_bits_in_the_normal_range() {
        // Where sqrt(dot(v, v)) neither overflows nor underflows, scaling
        // by a power of two changes nothing.
        let mut seed = 0x1234_5678u32;
        let mut next = || {
            seed ^= seed << 13;
            seed ^= seed >> 17;
            seed ^= seed << 5;
            (seed as f32 / u32::MAX as f32 - 0.5) * 2f32.powi((seed % 40) as i32 - 20)
        };
        for _ in 0..50 {
            let v = [next(), next(), next()];
            let len = (v[0] * v[0] + v[1] * v[1] + v[2] * v[2]).sqrt();
            let inv = 1.0 / len;
            let want = [v[0] * inv, v[1] * inv, v[2] * inv, len];
            let got = normalize_and_length(v);
            assert_eq!(got.map(f32::to_bits), want.map(f32::to_bits), "{v:?}");
        }
    }

    #[test]
    fn special_vectors() {
        // Zero: length 0, normalize 0 * (1 / 0) = NaN (WGSL leaves it undefined).
        let got = normalize_and_length([0.0, 0.0, 0.0]);
        assert!(got[..3].iter().all(|x| x.is_nan()));
        assert_eq!(got[3], 0.0);
        // An infinite component: length Inf.
        assert_eq!(
            normalize_and_length([f32::INFINITY, 1.0, 0.0])[3],
            f32::INFINITY
        );
        // A NaN component: NaN.
        assert!(normalize_and_length([f32::NAN, 1.0, 0.0])[3].is_nan());
        // distance of two huge, nearby points: exact difference first.
        let d = run(
            [1e30, 0.0, 0.0],
            "out[0] = distance(v, vec3<f32>(-1e30, 0.0, 0.0));",
        );
        assert_eq!(d[0], 2e30);
    }
}
