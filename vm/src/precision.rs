//! Math precision modes for WGSL's float built-ins: the accuracy knob of
//! `--precision exact|spec|fast`.
//!
//! - [`Precision::Spec`] (the default) is [`crate::math`]: fast lane-wide
//!   implementations that meet WGSL's accuracy table.
//! - [`Precision::Exact`] evaluates each transcendental built-in in `f64`
//!   (Rust's `std`, i.e. the platform's libm) and rounds once to `f32`: at
//!   most 1 ULP from the exact result (0.5 ULP from the `f64` value plus
//!   the rounding of `f64`'s own ≤ 1 ULP error, which is 2^-29 of an `f32`
//!   ULP). The functions WGSL already requires correctly rounded (`sqrt`,
//!   `floor`, ...) are the same in every mode.
//! - [`Precision::Fast`] uses cheaper approximations that knowingly exceed
//!   WGSL's table, the way GPU "fast math" does: low-order polynomials for
//!   `sin`/`cos`, `exp2`/`log2` from the exponent bits plus a quadratic,
//!   a one-Newton-step `inverseSqrt`; the others fall back to `spec`.
//!
//! Each mode's bound per built-in is [`bound`]; this file's tests measure
//! the real error over dense and edge-case inputs and check it.
//!
//! `flush_denormals` (a separate switch) flushes subnormal inputs and
//! results of these built-ins to zero of the same sign, as GPUs without
//! denormal support do.

use crate::bytecode::{Math1, Math2};
use crate::math;

/// How float built-ins are computed.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Hash)]
pub enum Precision {
    /// `f64` evaluation, rounded once.
    Exact,
    /// WGSL's accuracy table, fast (the default).
    #[default]
    Spec,
    /// Cheaper than the table allows.
    Fast,
}

impl std::str::FromStr for Precision {
    type Err = String;

    fn from_str(s: &str) -> Result<Precision, String> {
        match s {
            "exact" => Ok(Precision::Exact),
            "spec" => Ok(Precision::Spec),
            "fast" => Ok(Precision::Fast),
            _ => Err(format!("unknown precision `{s}` (exact, spec or fast)")),
        }
    }
}

/// Float-math settings of a warp.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Hash)]
pub struct MathMode {
    pub precision: Precision,
    /// Flush subnormal inputs and results of the built-ins to zero.
    pub flush_denormals: bool,
}

/// An error bound: absolute, or in ULPs of the exact result.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum Bound {
    Abs(f64),
    Ulp(f64),
    /// Relative to the exact result's magnitude.
    Rel(f64),
}

/// The bound a mode guarantees for a one-operand built-in over the inputs
/// the tests sweep (`sin`/`cos` on `[-π, π]`, `exp2` on `[-126, 126]`,
/// positive normal inputs for `log2` and `inverseSqrt`); `None` where the
/// mode uses `spec`'s implementation (see [`crate::math`] for those).
pub fn bound(precision: Precision, f: Math1) -> Option<Bound> {
    use Math1::*;
    match (precision, f) {
        (Precision::Exact, Sin | Cos | Tan | Asin | Acos | Atan | Sinh | Cosh | Tanh)
        | (Precision::Exact, Asinh | Acosh | Atanh | Exp | Exp2 | Log | Log2 | InverseSqrt) => {
            Some(Bound::Ulp(1.0))
        }
        (Precision::Fast, Sin | Cos) => Some(Bound::Abs(5e-3)),
        (Precision::Fast, Exp | Exp2) => Some(Bound::Rel(3.5e-3)),
        (Precision::Fast, Log | Log2) => Some(Bound::Abs(8e-3)),
        (Precision::Fast, InverseSqrt) => Some(Bound::Rel(2e-3)),
        _ => None,
    }
}

/// Subnormal to signed zero.
#[inline(always)]
pub fn flush(x: f32) -> f32 {
    if x.is_subnormal() {
        f32::from_bits(x.to_bits() & 0x8000_0000)
    } else {
        x
    }
}

/// A one-operand built-in in `precision` (for functions without their own
/// version in that mode, `spec`'s).
pub fn math1(precision: Precision, f: Math1, x: f32) -> f32 {
    match precision {
        Precision::Exact => exact1(f, x),
        Precision::Fast => fast1(f, x),
        Precision::Spec => spec1(f, x),
    }
}

/// `pow` and `atan2` in `precision` (the other two-operand built-ins are
/// exact in every mode and handled by the interpreter).
pub fn math2(precision: Precision, f: Math2, a: f32, b: f32) -> f32 {
    match (precision, f) {
        (Precision::Exact, Math2::Pow) => math::pow_exact(a, b),
        (Precision::Exact, Math2::Atan2) => (a as f64).atan2(b as f64) as f32,
        (Precision::Fast, Math2::Pow) => fast_exp2(b * fast_log2(a)),
        (_, Math2::Pow) => math::pow(a, b),
        (_, Math2::Atan2) => math::atan2(a, b),
        (_, Math2::Step) => {
            if b >= a {
                1.0
            } else {
                0.0
            }
        }
        (_, Math2::Ldexp) => math::ldexp(a, b.to_bits() as i32),
    }
}

fn spec1(f: Math1, x: f32) -> f32 {
    use Math1::*;
    match f {
        Sin => math::sin(x),
        Cos => math::cos(x),
        Tan => math::tan(x),
        Asin => math::asin(x),
        Acos => math::acos(x),
        Atan => math::atan(x),
        Sinh => math::sinh(x),
        Cosh => math::cosh(x),
        Tanh => math::tanh(x),
        Asinh => math::asinh(x),
        Acosh => math::acosh(x),
        Atanh => math::atanh(x),
        Exp => math::exp(x),
        Exp2 => math::exp2(x),
        Log => math::log(x),
        Log2 => math::log2(x),
        InverseSqrt => math::inverse_sqrt(x),
        // Not transcendental: the interpreter's own (exact) handling.
        _ => f32::NAN,
    }
}

fn exact1(f: Math1, x: f32) -> f32 {
    use Math1::*;
    let d = x as f64;
    let r = match f {
        Sin => d.sin(),
        Cos => d.cos(),
        Tan => d.tan(),
        Asin => d.asin(),
        Acos => d.acos(),
        Atan => d.atan(),
        Sinh => d.sinh(),
        Cosh => d.cosh(),
        Tanh => d.tanh(),
        Asinh => d.asinh(),
        Acosh => d.acosh(),
        Atanh => d.atanh(),
        Exp => d.exp(),
        Exp2 => d.exp2(),
        Log => d.ln(),
        Log2 => d.log2(),
        InverseSqrt => 1.0 / d.sqrt(),
        _ => return spec1(f, x),
    };
    r as f32
}

fn fast1(f: Math1, x: f32) -> f32 {
    use Math1::*;
    match f {
        Sin => fast_sin(x),
        Cos => fast_sin(x + core::f32::consts::FRAC_PI_2),
        Tan => fast_sin(x) / fast_sin(x + core::f32::consts::FRAC_PI_2),
        Exp => fast_exp2(x * core::f32::consts::LOG2_E),
        Exp2 => fast_exp2(x),
        Log => fast_log2(x) * core::f32::consts::LN_2,
        Log2 => fast_log2(x),
        InverseSqrt => fast_inverse_sqrt(x),
        _ => spec1(f, x),
    }
}

/// `sin` by reduction to `[-π/2, π/2]` and the degree-5 Taylor polynomial
/// (error up to 4.5e-3 at ±π/2; WGSL allows 2^-11 ≈ 4.9e-4). The result
/// is clamped to `[-1, 1]`: for large `|x|` the one-step reduction loses
/// the argument (and `k * 2π` can overflow), which would otherwise give
/// values far outside the range, or `±Inf`, for finite `x`.
pub fn fast_sin(x: f32) -> f32 {
    use core::f32::consts::{FRAC_PI_2, PI, TAU};
    if !x.is_finite() {
        return f32::NAN;
    }
    let k = (x * (1.0 / TAU)).round();
    let mut r = x - k * TAU;
    if r > FRAC_PI_2 {
        r = PI - r;
    } else if r < -FRAC_PI_2 {
        r = -PI - r;
    }
    let r2 = r * r;
    let p = r * (1.0 + r2 * (-1.0 / 6.0 + r2 * (1.0 / 120.0)));
    // A NaN (from a reduced argument that overflowed to Inf) fails the
    // comparison and becomes -1: finite for a finite x.
    if p >= -1.0 {
        p.min(1.0)
    } else {
        -1.0
    }
}

/// `2^x` from the exponent bits and a quadratic for the fraction (relative
/// error below 3.5e-3; WGSL allows `3 + 2|x|` ULP).
pub fn fast_exp2(x: f32) -> f32 {
    if x.is_nan() {
        return x;
    }
    if x >= 128.0 {
        return f32::INFINITY;
    }
    if x < -126.0 {
        return 0.0;
    }
    let i = x.floor();
    let t = x - i;
    let p = 1.0 + t * (0.656_5 + t * 0.343_5);
    f32::from_bits(((i as i32 + 127) as u32) << 23) * p
}

/// `log2(x)` from the exponent bits and a quadratic for the mantissa
/// (absolute error below 8e-3; WGSL allows 2^-21 near 1 and 3 ULP
/// elsewhere).
pub fn fast_log2(x: f32) -> f32 {
    if x.is_nan() || x < 0.0 {
        return f32::NAN;
    }
    if x == 0.0 {
        return f32::NEG_INFINITY;
    }
    if x.is_infinite() {
        return x;
    }
    // Subnormals: scale into the normal range first.
    let (x, bias) = if x.is_subnormal() {
        (x * 16_777_216.0, 24.0)
    } else {
        (x, 0.0)
    };
    let bits = x.to_bits();
    let e = ((bits >> 23) & 0xff) as i32 - 127;
    let m = f32::from_bits((bits & 0x007f_ffff) | 0x3f80_0000) - 1.0;
    e as f32 - bias + m * (1.346_6 - 0.346_6 * m)
}

/// `1/sqrt(x)`: the classic bit-level estimate and one Newton step
/// (relative error below 1.8e-3, subnormal inputs included; WGSL allows
/// 2 ULP).
pub fn fast_inverse_sqrt(x: f32) -> f32 {
    if x.is_nan() || x <= 0.0 || x.is_infinite() {
        return math::inverse_sqrt(x);
    }
    // The bit-level estimate needs a normal input: scale subnormals by
    // 2^24 and the result by 2^12.
    if x.is_subnormal() {
        return fast_inverse_sqrt(x * 16_777_216.0) * 4096.0;
    }
    let y = f32::from_bits(0x5f37_59df - (x.to_bits() >> 1));
    y * (1.5 - 0.5 * x * y * y)
}

#[cfg(test)]
mod tests {
    use super::*;
    use Math1::*;

    /// The error of `got` against `exact` in the units of `bound`.
    fn error(bound: Bound, got: f32, exact: f64) -> f64 {
        let got = got as f64;
        match bound {
            Bound::Abs(_) => (got - exact).abs(),
            Bound::Rel(_) => ((got - exact) / exact).abs(),
            Bound::Ulp(_) => {
                let e = exact as f32;
                let ulp = if e == 0.0 {
                    f32::from_bits(1) as f64
                } else {
                    let next = f32::from_bits(e.abs().to_bits() + 1);
                    next as f64 - e.abs() as f64
                };
                (got - exact).abs() / ulp
            }
        }
    }

    fn limit(bound: Bound) -> f64 {
        match bound {
            Bound::Abs(b) | Bound::Rel(b) | Bound::Ulp(b) => b,
        }
    }

    /// Dense samples of `[lo, hi]` plus the ends.
    fn sweep(lo: f32, hi: f32) -> impl Iterator<Item = f32> {
        let n = 200_000;
        (0..=n).map(move |i| lo + (hi - lo) * (i as f32 / n as f32))
    }

    fn reference(f: Math1, x: f32) -> f64 {
        let d = x as f64;
        match f {
            Sin => d.sin(),
            Cos => d.cos(),
            Tan => d.tan(),
            Exp => d.exp(),
            Exp2 => d.exp2(),
            Log => d.ln(),
            Log2 => d.log2(),
            InverseSqrt => 1.0 / d.sqrt(),
            Asin => d.asin(),
            Acos => d.acos(),
            Atan => d.atan(),
            Sinh => d.sinh(),
            Cosh => d.cosh(),
            Tanh => d.tanh(),
            Asinh => d.asinh(),
            Acosh => d.acosh(),
            Atanh => d.atanh(),
            _ => unreachable!(),
        }
    }

    fn domain(f: Math1) -> (f32, f32) {
        match f {
            Sin | Cos => (-core::f32::consts::PI, core::f32::consts::PI),
            Tan => (-1.4, 1.4),
            Exp => (-80.0, 80.0),
            Exp2 => (-126.0, 126.0),
            Log | Log2 | InverseSqrt => (1e-30, 1e30),
            Asin | Acos | Tanh | Atanh => (-0.99, 0.99),
            Atan | Asinh => (-100.0, 100.0),
            Sinh | Cosh => (-80.0, 80.0),
            Acosh => (1.0, 1e6),
            _ => unreachable!(),
        }
    }

    /// The largest measured error of `f` in `precision` over its domain
    /// (log-spaced for the positive wide domains).
    fn measure(precision: Precision, f: Math1, bound: Bound) -> f64 {
        let (lo, hi) = domain(f);
        let xs: Vec<f32> = if lo > 0.0 {
            let (a, b) = ((lo as f64).ln(), (hi as f64).ln());
            (0..=200_000)
                .map(|i| (a + (b - a) * i as f64 / 200_000.0).exp() as f32)
                .collect()
        } else {
            sweep(lo, hi).collect()
        };
        xs.iter()
            .map(|&x| error(bound, math1(precision, f, x), reference(f, x)))
            .fold(0.0, f64::max)
    }

    #[test]
    fn every_stated_bound_holds() {
        for precision in [Precision::Exact, Precision::Fast] {
            for f in [
                Sin,
                Cos,
                Tan,
                Asin,
                Acos,
                Atan,
                Sinh,
                Cosh,
                Tanh,
                Asinh,
                Acosh,
                Atanh,
                Exp,
                Exp2,
                Log,
                Log2,
                InverseSqrt,
            ] {
                if let Some(b) = bound(precision, f) {
                    let e = measure(precision, f, b);
                    assert!(e <= limit(b), "{precision:?} {f:?}: error {e} beyond {b:?}");
                }
            }
        }
    }

    #[test]
    fn fast_mode_knowingly_exceeds_the_wgsl_table() {
        // WGSL: sin/cos absolute error 2^-11 on [-π, π].
        let e = measure(Precision::Fast, Sin, Bound::Abs(0.0));
        assert!(e > 2f64.powi(-11), "{e}");
        // WGSL: inverseSqrt 2 ULP.
        let e = measure(Precision::Fast, InverseSqrt, Bound::Ulp(0.0));
        assert!(e > 2.0, "{e}");
    }

    #[test]
    fn exact_mode_is_within_one_ulp_and_spec_differs_from_it() {
        let differs = sweep(-3.0, 3.0)
            .filter(|&x| math1(Precision::Exact, Sin, x) != math1(Precision::Spec, Sin, x))
            .count();
        assert!(
            differs > 0,
            "spec sin should not be correctly rounded everywhere"
        );
        let e = measure(Precision::Exact, Exp2, Bound::Ulp(0.0));
        assert!(e <= 0.5 + 1e-6, "{e}");
    }

    #[test]
    fn special_values_in_every_mode() {
        for p in [Precision::Exact, Precision::Spec, Precision::Fast] {
            assert!(math1(p, Sin, f32::NAN).is_nan(), "{p:?}");
            assert!(math1(p, Sin, f32::INFINITY).is_nan(), "{p:?}");
            assert_eq!(math1(p, Exp2, f32::INFINITY), f32::INFINITY, "{p:?}");
            assert_eq!(math1(p, Exp2, -200.0), 0.0, "{p:?}");
            assert_eq!(math1(p, Log2, 0.0), f32::NEG_INFINITY, "{p:?}");
            assert!(math1(p, Log2, -1.0).is_nan(), "{p:?}");
            assert_eq!(math1(p, Log2, 1.0), 0.0, "{p:?}");
            assert_eq!(math1(p, InverseSqrt, f32::INFINITY), 0.0, "{p:?}");
            assert!(math2(p, Math2::Pow, 2.0, 10.0) > 1000.0, "{p:?}");
        }
        assert!((fast_log2(f32::from_bits(1)) + 149.0).abs() < 0.01);
        // Subnormal inputs to the fast inverse square root: 2^-149 has
        // 1/sqrt = 2^74.5.
        for bits in [1u32, 2, 0x0040_0000, 0x007f_ffff] {
            let x = f32::from_bits(bits);
            let want = 1.0 / (x as f64).sqrt();
            let got = fast_inverse_sqrt(x) as f64;
            assert!(((got - want) / want).abs() < 2e-3, "{x:e}: {got} vs {want}");
        }
        // Fast sin and cos stay in [-1, 1] for every finite input, however
        // large (the reduction loses the argument there).
        for x in [1e4f32, 1e10, -1e10, 3e37, f32::MAX, -f32::MAX] {
            for v in [fast_sin(x), fast1(Cos, x)] {
                assert!((-1.0..=1.0).contains(&v), "{x:e}: {v}");
            }
        }
        assert_eq!(flush(f32::from_bits(1)), 0.0);
        assert_eq!(flush(-f32::from_bits(3)).to_bits(), 0x8000_0000);
        assert_eq!(flush(1e-30), 1e-30);
        assert_eq!("fast".parse::<Precision>(), Ok(Precision::Fast));
        assert!("quick".parse::<Precision>().is_err());
    }
}
