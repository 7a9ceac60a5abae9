//! Lane-wide `f32` implementations of WGSL's float built-ins.
//!
//! The interpreter calls these inside loops over every lane of a warp, e.g.
//! `for l in 0..W { d[l] = math::sin(a[l]); }`. Every function here is
//! therefore a scalar `#[inline(always)]` function that is *branch-free* and
//! calls no libm routine: only `+ - * /`, `sqrt` (one instruction), compares
//! turned into selects, `to_bits`/`from_bits` integer tricks and `as`
//! conversions (`pow` and `ldexp` work in `f64` lanes; `floor` & co. use the
//! rounding instruction where the target has one, see [`floor`]). That lets
//! LLVM vectorise the lane loop (packed `mulps`, `divps`, `sqrtps`,
//! `blendvps`/`andps`...; `vmulps ymm` with AVX2), on baseline x86-64 as
//! well as with `-C target-cpu=native`: see `benches/math.rs`. No `mul_add`
//! is used (it would be a libm call without FMA hardware), and LLVM never
//! contracts a separate multiply and add, so results are bit-identical on
//! every target (the tests measure the same errors on SSE2 and AVX2).
//!
//! Accuracy: every bound in the doc comments below is asserted by this
//! file's tests (dense sweeps against `f64` std functions plus strides over
//! the `f32` bit patterns, edge cases and special values; see `mod tests`),
//! with the measured maximum in parentheses and the WGSL requirement
//! (the WGSL specification, "Floating Point Accuracy") alongside. "ULP" is the spacing of
//! `f32` values in the binade of the exact result (`2^-149` below
//! `MIN_POSITIVE`).
//!
//! Special values follow C/IEEE where WGSL is silent: NaN in gives NaN out,
//! overflow gives `±Inf`, underflow gives a (correctly scaled) subnormal or
//! zero, and inputs outside a function's domain give NaN.

use core::f32::consts::{FRAC_2_PI, FRAC_PI_2, FRAC_PI_4, LN_2, LOG2_E, PI};

// ---------------------------------------------------------------------------
// Small branch-free helpers
// ---------------------------------------------------------------------------

/// `if c { a } else { b }` with both sides already evaluated (a select).
#[inline(always)]
fn sel(c: bool, a: f32, b: f32) -> f32 {
    if c {
        a
    } else {
        b
    }
}

#[inline(always)]
fn seli(c: bool, a: i32, b: i32) -> i32 {
    if c {
        a
    } else {
        b
    }
}

#[inline(always)]
fn sel64(c: bool, a: f64, b: f64) -> f64 {
    if c {
        a
    } else {
        b
    }
}

/// `2^23`: every `f32` at or above it is an integer.
const TWO23: f32 = 8_388_608.0;
/// `2^24`.
const TWO24: f32 = 16_777_216.0;
/// `2^25`, used to normalise subnormal inputs.
const TWO25: f32 = 33_554_432.0;
/// `1.5 * 2^23`: `(y + MAGIC) - MAGIC` rounds `y` to the nearest integer
/// (ties to even) for `|y| < 2^22`, and the low mantissa bits of `y + MAGIC`
/// hold that integer: `(y + MAGIC).to_bits() == 0x4b40_0000 + n`.
const MAGIC: f32 = 12_582_912.0;
const MAGIC_BITS: i32 = 0x4b40_0000;

/// Round a non-negative `a < 2^23` to the nearest integer, ties to even
/// (the current IEEE rounding mode, which Rust never changes).
#[inline(always)]
fn rint_pos(a: f32) -> f32 {
    (a + TWO23) - TWO23
}

/// `p * 2^n` for `n` in `[-252, 254]`, with a single rounding (so subnormal
/// results are correctly rounded and overflow gives `Inf`), provided
/// `p * 2^(n >> 1)` is normal.
#[inline(always)]
fn scale2(p: f32, n: i32) -> f32 {
    let n1 = n >> 1;
    let n2 = n - n1;
    let s1 = f32::from_bits(((n1 + 127) as u32) << 23);
    let s2 = f32::from_bits(((n2 + 127) as u32) << 23);
    p * s1 * s2
}

// ---------------------------------------------------------------------------
// Rounding
// ---------------------------------------------------------------------------

/// Whether the target rounds to integral in one instruction (SSE4.1
/// `roundps`, AArch64 `frint*`), so std's `floor` & co. are inline
/// instructions rather than libm calls. Both paths give identical (exact)
/// results; the tests check both.
const HW_ROUND: bool = cfg!(any(
    all(
        any(target_arch = "x86", target_arch = "x86_64"),
        target_feature = "sse4.1"
    ),
    target_arch = "aarch64"
));

#[inline(always)]
fn floor_soft(x: f32) -> f32 {
    let a = x.abs();
    let r = rint_pos(a).copysign(x);
    let f = sel(r > x, r - 1.0, r).copysign(x);
    sel(a < TWO23, f, x)
}

#[inline(always)]
fn ceil_soft(x: f32) -> f32 {
    let a = x.abs();
    let r = rint_pos(a).copysign(x);
    let c = sel(r < x, r + 1.0, r).copysign(x);
    sel(a < TWO23, c, x)
}

#[inline(always)]
fn round_soft(x: f32) -> f32 {
    let a = x.abs();
    sel(a < TWO23, rint_pos(a).copysign(x), x)
}

#[inline(always)]
fn trunc_soft(x: f32) -> f32 {
    let a = x.abs();
    let r = rint_pos(a);
    let t = sel(r > a, r - 1.0, r);
    sel(a < TWO23, t.copysign(x), x)
}

/// `floor(x)`: exact for every `f32` (WGSL: correctly rounded). Keeps the
/// sign of zero (`floor(-0.0) == -0.0`); `|x| >= 2^23`, `±Inf` and NaN are
/// returned unchanged. One `roundps` with SSE4.1 / `frintm` on AArch64,
/// otherwise the `(|x| + 2^23) - 2^23` trick plus a compare-and-select.
#[inline(always)]
pub fn floor(x: f32) -> f32 {
    if HW_ROUND {
        x.floor()
    } else {
        floor_soft(x)
    }
}

/// `ceil(x)`: exact for every `f32` (WGSL: correctly rounded). Keeps the
/// sign of zero (`ceil(-0.5) == -0.0`); `|x| >= 2^23`, `±Inf` and NaN are
/// returned unchanged.
#[inline(always)]
pub fn ceil(x: f32) -> f32 {
    if HW_ROUND {
        x.ceil()
    } else {
        ceil_soft(x)
    }
}

/// `round(x)`, WGSL semantics: to nearest, ties to even (`round(2.5) == 2`,
/// `round(-0.5) == -0.0`). Exact for every `f32`; `|x| >= 2^23`, `±Inf` and
/// NaN are returned unchanged.
#[inline(always)]
pub fn round(x: f32) -> f32 {
    if HW_ROUND {
        x.round_ties_even()
    } else {
        round_soft(x)
    }
}

/// `trunc(x)`: round toward zero. Exact for every `f32`, keeps the sign of
/// zero; `|x| >= 2^23`, `±Inf` and NaN are returned unchanged.
#[inline(always)]
pub fn trunc(x: f32) -> f32 {
    if HW_ROUND {
        x.trunc()
    } else {
        trunc_soft(x)
    }
}

/// `fract(x) = x - floor(x)` exactly as WGSL defines it (inherited: one
/// rounding of the subtraction, so `fract(-1e-10) == 1.0`). `fract(±Inf)`
/// and `fract(NaN)` are NaN.
#[inline(always)]
pub fn fract(x: f32) -> f32 {
    x - floor(x)
}

// ---------------------------------------------------------------------------
// frexp / ldexp
// ---------------------------------------------------------------------------

/// `frexp(x) = (m, e)` with `x == m * 2^e` and `0.5 <= |m| < 1`, exact for
/// every finite non-zero `f32`, subnormals included (WGSL: correctly
/// rounded). `frexp(±0) == (±0, 0)`; `±Inf` and NaN give `(x, 0)`.
#[inline(always)]
pub fn frexp(x: f32) -> (f32, i32) {
    let sub = x.abs() < f32::MIN_POSITIVE;
    let xs = sel(sub, x * TWO25, x);
    let bits = xs.to_bits();
    let e = ((bits >> 23) & 0xff) as i32 - 126 - seli(sub, 25, 0);
    let m = f32::from_bits((bits & 0x807f_ffff) | 0x3f00_0000);
    let special = x == 0.0 || !x.is_finite();
    (sel(special, x, m), seli(special, 0, e))
}

/// `ldexp(x, e) = x * 2^e`, correctly rounded for every `f32` and every `e`
/// (WGSL: correctly rounded): subnormal results round once (ties to even),
/// overflow gives `±Inf`, `±0`/`±Inf`/NaN are preserved. Computed as one
/// exact `f64` product and one rounding to `f32`.
#[inline(always)]
pub fn ldexp(x: f32, e: i32) -> f32 {
    // |e| > 400 already over/underflows for every non-zero finite x.
    let e = e.clamp(-400, 400);
    let s = f64::from_bits(((e + 1023) as u64) << 52);
    (x as f64 * s) as f32
}

// ---------------------------------------------------------------------------
// sqrt / inverse_sqrt
// ---------------------------------------------------------------------------

/// `sqrt(x)`: IEEE square root (one `sqrtss`/`sqrtps`), correctly rounded
/// (<= 0.5 ULP; WGSL: inherited from `1.0 / inverseSqrt(x)`).
/// `sqrt(-x) == NaN` for `x > 0`, `sqrt(-0.0) == -0.0`, `sqrt(Inf) == Inf`.
#[inline(always)]
pub fn sqrt(x: f32) -> f32 {
    x.sqrt()
}

/// `inverseSqrt(x) = 1 / sqrt(x)`: <= 1.5 ULP (WGSL requires 2 ULP; measured
/// 1.47). Two correctly rounded operations: 0.5 ULP from the division plus at
/// most `1/m^2 <= 1` ULP from the rounding of `sqrt(x) = m * 2^k`.
/// `inverse_sqrt(+0) == +Inf` (IEEE: `-0 -> -Inf`), `Inf -> +0`,
/// negative -> NaN.
#[inline(always)]
pub fn inverse_sqrt(x: f32) -> f32 {
    1.0 / x.sqrt()
}

// ---------------------------------------------------------------------------
// Trigonometry
// ---------------------------------------------------------------------------

// pi/2 = PIO2_1 + PIO2_2 + PIO2_3 + PIO2_4 (to ~2^-55 relative). The first
// three have 8 significant bits, so k * PIO2_i is exact for |k| <= 2^16.
const PIO2_1: f32 = 1.5703125;
const PIO2_2: f32 = 4.8446655e-4;
const PIO2_3: f32 = -6.4074993e-7;
const PIO2_4: f32 = 9.920936e-10;

const PI_LO: f32 = -8.742278e-8; // pi - PI
const PIO2_LO: f32 = -4.371139e-8; // pi/2 - FRAC_PI_2
const PIO4_LO: f32 = -2.1855694e-8; // pi/4 - FRAC_PI_4

/// Cody-Waite reduction: `x = k*pi/2 + r`, returns `(r, q)` with
/// `q & 3 == k & 3`. `|r| <= pi/4 (+ulp)` and `r` is accurate to ~2^-40
/// absolute for `|x| <= 102943` (`|k| <= 2^16`); beyond that the reduction
/// degrades and `r` is clamped to `[-1, 1]` so results stay in range.
#[inline(always)]
fn trig_reduce(x: f32) -> (f32, u32) {
    let t = x * FRAC_2_PI + MAGIC;
    let q = t.to_bits();
    let k = t - MAGIC;
    let r = x - k * PIO2_1;
    let r = r - k * PIO2_2;
    let r = r - k * PIO2_3;
    let r = r - k * PIO2_4;
    // Only reachable for |x| beyond the accurate range; NaN passes through.
    let r = sel(r > 1.0, 1.0, r);
    let r = sel(r < -1.0, -1.0, r);
    // The negative PIO2_3 term turns r = -0 into +0; keep sin(-0) == -0.
    let r = sel(x == 0.0, x, r);
    (r, q)
}

/// sin(r) for |r| <= pi/4: minimax, relative error 3.8e-9 before rounding.
#[inline(always)]
fn sin_poly(r: f32) -> f32 {
    const S0: f32 = -1.6666655e-1;
    const S1: f32 = 8.33216e-3;
    const S2: f32 = -1.9515282e-4;
    let z = r * r;
    // sin(r) has the sign of r; copysign also keeps sin(-0) == -0.
    (r + r * z * (S0 + z * (S1 + z * S2))).copysign(r)
}

/// cos(r) for |r| <= pi/4: minimax, relative error 1.2e-10 before rounding.
#[inline(always)]
fn cos_poly(r: f32) -> f32 {
    const C0: f32 = 4.1666646e-2;
    const C1: f32 = -1.3887316e-3;
    const C2: f32 = 2.4433157e-5;
    let z = r * r;
    let hz = 0.5 * z;
    let w = 1.0 - hz;
    // (1 - w) - hz recovers the rounding error of 1 - hz.
    w + (((1.0 - w) - hz) + z * z * (C0 + z * (C1 + z * C2)))
}

/// Select sin(k*pi/2 + r) from the two kernels by quadrant `q`.
#[inline(always)]
fn quadrant(q: u32, s: f32, c: f32) -> f32 {
    let v = sel(q & 1 != 0, c, s);
    f32::from_bits(v.to_bits() ^ ((q & 2) << 30))
}

/// `sin(x)`: abs error <= 8e-8 on `[-pi, pi]` (measured 6.6e-8, ~2^-23.9;
/// WGSL requires 2^-11 = 4.9e-4) and <= 1e-7 for `|x| <= 1e5` (measured
/// 8.5e-8); <= 2 ULP wherever `|sin(x)| >= 1/8` on `[-pi, pi]` (measured
/// 1.6) and <= 1 ULP on `[-0.5, 0.5]` (measured 0.59, so tiny and subnormal
/// `x` give `x`). Cody-Waite reduction with a 4-part pi/2 (exact products up
/// to `|x| ~ 1.03e5`); beyond that it degrades (abs error ~0.03 at 1e6, no
/// accuracy past ~6.5e6) but stays in `[-1, 1]` and never NaN for finite `x`.
/// `sin(±0) == ±0`, `sin(±Inf) == NaN`.
#[inline(always)]
pub fn sin(x: f32) -> f32 {
    let (r, q) = trig_reduce(x);
    quadrant(q, sin_poly(r), cos_poly(r))
}

/// `cos(x)`: abs error <= 8e-8 on `[-pi, pi]` (measured 6.5e-8; WGSL
/// requires 2^-11) and <= 1e-7 for `|x| <= 1e5` (measured 8.3e-8); <= 2 ULP
/// wherever `|cos(x)| >= 1/8` on `[-pi, pi]` (measured 1.6). Same reduction
/// and large-`|x|` behaviour as [`sin`]. `cos(±0) == 1`, `cos(±Inf) == NaN`.
#[inline(always)]
pub fn cos(x: f32) -> f32 {
    let (r, q) = trig_reduce(x);
    quadrant(q.wrapping_add(1), sin_poly(r), cos_poly(r))
}

/// `tan(x)`: <= 4 ULP on `[-pi, pi]`, next to the poles included (measured
/// 3.2), and <= 4 ULP for `|x| <= 1e5` wherever `|tan(x)| <= 1e4` (measured
/// 3.7). WGSL inherits `sin(x) / cos(x)` (unbounded near the poles); here it
/// is `sin(r)/cos(r)` or `-cos(r)/sin(r)` of the reduced argument, far
/// tighter. `tan(±0) == ±0`, `tan(±Inf) == NaN`.
#[inline(always)]
pub fn tan(x: f32) -> f32 {
    let (r, q) = trig_reduce(x);
    let s = sin_poly(r);
    let c = cos_poly(r);
    let odd = q & 1 != 0;
    sel(odd, -c, s) / sel(odd, s, c)
}

/// asin(s) = s + s*z*P(z), z = s^2, for 0 <= s <= 0.5: minimax, relative
/// error 4.8e-9 before rounding.
#[inline(always)]
fn asin_poly(s: f32, z: f32) -> f32 {
    const A0: f32 = 1.6666752e-1;
    const A1: f32 = 7.4952975e-2;
    const A2: f32 = 4.5470376e-2;
    const A3: f32 = 2.4179516e-2;
    const A4: f32 = 4.2166308e-2;
    s + s * z * (A0 + z * (A1 + z * (A2 + z * (A3 + z * A4))))
}

/// Shared by asin/acos: for `a = |x|`, returns `(big, p)` where
/// `p = asin(a)` if `!big` (a <= 0.5) and `p = asin(sqrt((1 - a)/2))`
/// otherwise (so asin(a) = pi/2 - 2p). NaN for a > 1.
#[inline(always)]
fn asin_core(a: f32) -> (bool, f32) {
    let big = a > 0.5;
    let z = sel(big, 0.5 * (1.0 - a), a * a);
    let s = sel(big, z.sqrt(), a);
    (big, asin_poly(s, z))
}

/// `asin(x)`: abs error <= 2e-7 on `[-1, 1]` (measured 1.4e-7; WGSL requires
/// 6.81e-5, the CTS 6.77e-5) and <= 3 ULP (measured 2.3). `asin(±0) == ±0`,
/// `asin(±1) == ±pi/2`; NaN outside `[-1, 1]` (so `asin(1 + ulp)` is NaN).
#[inline(always)]
pub fn asin(x: f32) -> f32 {
    let (big, p) = asin_core(x.abs());
    let v = sel(big, FRAC_PI_2 - (2.0 * p - PIO2_LO), p);
    v.copysign(x)
}

/// `acos(x)`: abs error <= 3e-7 on `[-1, 1]` (measured 2.4e-7, about 1 ULP
/// of values near pi; WGSL requires 6.77e-5) and <= 3 ULP (measured 1.1).
/// `acos(1) == 0`, `acos(-1) == pi`; NaN outside `[-1, 1]` (so
/// `acos(1 + ulp)` is NaN).
#[inline(always)]
pub fn acos(x: f32) -> f32 {
    let (big, p) = asin_core(x.abs());
    let neg = x < 0.0;
    // |x| <= 0.5: pi/2 - asin(x)
    let small = FRAC_PI_2 - (p.copysign(x) - PIO2_LO);
    // x > 0.5: 2 asin(sqrt((1-x)/2)); x < -0.5: pi - 2 asin(sqrt((1+x)/2))
    let bigv = sel(neg, PI - (2.0 * p - PI_LO), 2.0 * p);
    sel(big, bigv, small)
}

/// atan(t) for |t| <= tan(pi/8): minimax, relative error 6.7e-10 before
/// rounding.
#[inline(always)]
fn atan_poly(t: f32) -> f32 {
    const T0: f32 = -3.3333316e-1;
    const T1: f32 = 1.9998471e-1;
    const T2: f32 = -1.4243533e-1;
    const T3: f32 = 1.0593814e-1;
    const T4: f32 = -6.078222e-2;
    let z = t * t;
    t + t * z * (T0 + z * (T1 + z * (T2 + z * (T3 + z * T4))))
}

const TAN_PI_8: f32 = 4.1421357e-1;
const TAN_3PI_8: f32 = 2.4142137;

/// `atan(x)`: <= 2.5 ULP over every `f32` (measured 2.07; WGSL requires
/// 4096 ULP). `atan(±0) == ±0`, `atan(±Inf) == ±pi/2`. Three-interval
/// reduction (tan(pi/8), tan(3pi/8)) with a single division.
#[inline(always)]
pub fn atan(x: f32) -> f32 {
    let a = x.abs();
    let hi = a > TAN_3PI_8;
    let mid = a > TAN_PI_8;
    // hi: pi/2 + atan(-1/a); mid: pi/4 + atan((a-1)/(a+1)); else atan(a)
    let num = sel(hi, -1.0, sel(mid, a - 1.0, a));
    let den = sel(hi, a, sel(mid, a + 1.0, 1.0));
    let base_hi = sel(hi, FRAC_PI_2, sel(mid, FRAC_PI_4, 0.0));
    let base_lo = sel(hi, PIO2_LO, sel(mid, PIO4_LO, 0.0));
    let v = base_hi + (atan_poly(num / den) + base_lo);
    v.copysign(x)
}

const PI3O4_HI: f32 = 2.3561945; // 3pi/4 rounded
const PI3O4_LO: f32 = -5.9624403e-9; // 3pi/4 - PI3O4_HI

/// `atan2(y, x)`: <= 2.5 ULP for all finite `x`, `y`, subnormals included
/// (measured 2.08; WGSL requires 4096 ULP for normal `|x|` in
/// `[2^-126, 2^126]`). Special cases as C's `atan2`:
/// `atan2(±0, +0) == ±0`, `atan2(±0, -0) == ±pi`, `atan2(±0, x<0) == ±pi`,
/// `atan2(±y, ±0) == ±pi/2`, `atan2(±Inf, +Inf) == ±pi/4`,
/// `atan2(±Inf, -Inf) == ±3pi/4`, `atan2(±y, +Inf) == ±0`,
/// `atan2(±y, -Inf) == ±pi`, NaN in either -> NaN. One division; the angle
/// is `base ± atan(t)` with `base` a multiple of pi/4 in hi+lo form and
/// `|t| <= tan(pi/8)`.
#[inline(always)]
pub fn atan2(y: f32, x: f32) -> f32 {
    let ax = x.abs();
    let ay = y.abs();
    let swap = ay > ax;
    let xneg = x.is_sign_negative();
    // u <= v; the angle of (v, u) is atan(u/v) in [0, pi/4].
    let u = sel(swap, ax, ay);
    let v = sel(swap, ay, ax);
    let both_inf = u == f32::INFINITY;
    let mid = u > v * TAN_PI_8 || both_inf;
    // Halve near the top of the range so that u + v cannot overflow.
    let h = sel(v > 1.0e38, 0.5, 1.0);
    let num = sel(mid, u * h - v * h, u);
    let den = sel(mid, u * h + v * h, v);
    let t = sel(v == 0.0 || both_inf, 0.0, num / den);
    // angle = B + sgn * (mid * pi/4 + atan(t)), B = 0, pi/2 or pi.
    let plus = swap == xneg;
    let b = seli(swap, 2, seli(xneg, 4, 0));
    let units = b + seli(mid, seli(plus, 1, -1), 0);
    let base_hi = sel(
        units == 0,
        0.0,
        sel(
            units == 1,
            FRAC_PI_4,
            sel(units == 2, FRAC_PI_2, sel(units == 3, PI3O4_HI, PI)),
        ),
    );
    let base_lo = sel(
        units == 0,
        0.0,
        sel(
            units == 1,
            PIO4_LO,
            sel(units == 2, PIO2_LO, sel(units == 3, PI3O4_LO, PI_LO)),
        ),
    );
    let k = atan_poly(t);
    let a = base_hi + (sel(plus, k, -k) + base_lo);
    let a = a.copysign(y);
    sel(x.is_nan() || y.is_nan(), f32::NAN, a)
}

// ---------------------------------------------------------------------------
// Exponentials
// ---------------------------------------------------------------------------

/// ln 2 = LN2_HI + LN2_LO; LN2_HI has 9 significant bits so `k * LN2_HI` is
/// exact for |k| < 2^15.
const LN2_HI: f32 = 0.693_359_4; // exactly 355/512
const LN2_LO: f32 = -2.1219444e-4;

/// `e^x * 2^extra` for `extra` in `{-1, 0}`: Cody-Waite reduction
/// `x = n ln2 + r`, `|r| <= ln2/2`, degree-6 minimax for e^r (relative
/// error 3.1e-9 before rounding), and a two-step exact scaling.
#[inline(always)]
fn exp_scaled(x: f32, extra: i32) -> f32 {
    const E0: f32 = 4.9999994e-1;
    const E1: f32 = 1.6666521e-1;
    const E2: f32 = 4.166839e-2;
    const E3: f32 = 8.36871e-3;
    const E4: f32 = 1.3814613e-3;
    // e^90 / 2 overflows, e^-104 < 2^-150: the clamps keep n in range and
    // give Inf / 0 (NaN passes through both).
    let x = sel(x > 90.0, 90.0, x);
    let x = sel(x < -104.0, -104.0, x);
    let t = x * LOG2_E + MAGIC;
    let n = t.to_bits() as i32 - MAGIC_BITS + extra;
    let k = t - MAGIC;
    let r = (x - k * LN2_HI) - k * LN2_LO;
    let p = 1.0 + (r + r * r * (E0 + r * (E1 + r * (E2 + r * (E3 + r * E4)))));
    scale2(p, n)
}

/// `exp(x)`: <= 1.5 ULP over every `f32` (measured 0.94), subnormal results
/// included (WGSL requires `3 + 2|x|` ULP). `exp(-Inf) == 0`,
/// `exp(+Inf) == +Inf`, overflow (`x > 88.72`) -> `+Inf`, underflow ->
/// correctly scaled subnormal (single rounding), 0 below `x ~ -103.97`.
#[inline(always)]
pub fn exp(x: f32) -> f32 {
    exp_scaled(x, 0)
}

/// `exp2(x)`: <= 1.5 ULP over every `f32` (measured 1.27), subnormal
/// results included (WGSL requires `3 + 2|x|` ULP); exact for integer `x`.
/// `exp2(-Inf) == 0`, `exp2(+Inf) == +Inf`, overflow (`x >= 128`) ->
/// `+Inf`, subnormal results down to `2^-149`, 0 below.
#[inline(always)]
pub fn exp2(x: f32) -> f32 {
    const P0: f32 = 6.9314724e-1;
    const P1: f32 = 2.4022652e-1;
    const P2: f32 = 5.5503104e-2;
    const P3: f32 = 9.617693e-3;
    const P4: f32 = 1.3406643e-3;
    const P5: f32 = 1.5594678e-4;
    let x = sel(x > 129.0, 129.0, x);
    let x = sel(x < -151.0, -151.0, x);
    let t = x + MAGIC;
    let n = t.to_bits() as i32 - MAGIC_BITS;
    let r = x - (t - MAGIC); // exact, |r| <= 0.5
    let p = 1.0 + r * (P0 + r * (P1 + r * (P2 + r * (P3 + r * (P4 + r * P5)))));
    scale2(p, n)
}

// ---------------------------------------------------------------------------
// Logarithms
// ---------------------------------------------------------------------------

/// Split a positive `x` (subnormals included) as `x = (1 + f) * 2^k` with
/// `1 + f` in `[sqrt(1/2), sqrt(2))`. `f` is exact. Garbage for `x <= 0`,
/// `Inf`, NaN (callers fix those up).
#[inline(always)]
fn log_reduce(x: f32) -> (f32, i32) {
    let sub = x < f32::MIN_POSITIVE;
    let xs = sel(sub, x * TWO25, x);
    // Bias the exponent so that mantissas >= sqrt(2) round into the next one.
    let ix = xs.to_bits().wrapping_add(0x3f80_0000 - 0x3f35_04f3);
    let k = (ix >> 23) as i32 - 127 - seli(sub, 25, 0);
    let m = f32::from_bits((ix & 0x007f_ffff) + 0x3f35_04f3);
    (m - 1.0, k)
}

/// For `s = f / (2 + f)`, `z = s*s`: `R(z)` with
/// `log(1+f) = 2s + s*R(z)`; minimax, relative error 8.0e-10.
#[inline(always)]
fn log_r(z: f32) -> f32 {
    const L0: f32 = 6.6666776e-1;
    const L1: f32 = 3.9977574e-1;
    const L2: f32 = 2.9870936e-1;
    z * (L0 + z * (L1 + z * L2))
}

/// Special values shared by the logarithms: `log(+Inf) = +Inf`,
/// `log(±0) = -Inf`, `log(x < 0) = log(NaN) = NaN`.
#[inline(always)]
fn log_fixup(x: f32, v: f32) -> f32 {
    let v = sel(x == f32::INFINITY, x, v);
    let v = sel(x == 0.0, f32::NEG_INFINITY, v);
    sel(x >= 0.0, v, f32::NAN)
}

// ln 2 with a 15-bit high part: k * LN2_HI_L is exact for |k| < 2^9.
const LN2_HI_L: f32 = 6.9314575e-1;
const LN2_LO_L: f32 = 1.4286068e-6;

/// `log(x)` (natural): abs error <= 4.5e-8 on `[0.5, 2]` (measured 3.9e-8,
/// ~2^-24.6; WGSL requires 2^-21) and <= 1 ULP for every positive `f32`
/// (measured 0.84), subnormal inputs included (WGSL requires 3 ULP outside
/// `[0.5, 2]`); relative accuracy near 1. `log(±0) == -Inf`,
/// `log(+Inf) == +Inf`, `log(x < 0) == NaN`, `log(1) == 0`.
#[inline(always)]
pub fn log(x: f32) -> f32 {
    let (f, k) = log_reduce(x);
    let k = k as f32;
    let s = f / (2.0 + f);
    let hfsq = 0.5 * f * f;
    let r = log_r(s * s);
    let v = k * LN2_HI_L - ((hfsq - (s * (hfsq + r) + k * LN2_LO_L)) - f);
    log_fixup(x, v)
}

// 1/ln 2 with a 12-bit high part (so hi * IVLN2_HI is exact for a 12-bit hi).
const IVLN2_HI: f32 = 1.4423828;
const IVLN2_LO: f32 = 3.122284e-4;

/// `log2(x)`: abs error <= 6e-8 on `[0.5, 2]` (measured 5.1e-8, ~2^-24.2;
/// WGSL requires 2^-21) and <= 1 ULP for every positive `f32` (measured
/// 0.85), subnormal inputs included (WGSL requires 3 ULP outside
/// `[0.5, 2]`); exact for powers of two. `log2(±0) == -Inf`,
/// `log2(+Inf) == +Inf`, `log2(x < 0) == NaN`.
#[inline(always)]
pub fn log2(x: f32) -> f32 {
    let (f, k) = log_reduce(x);
    let s = f / (2.0 + f);
    let hfsq = 0.5 * f * f;
    let r = log_r(s * s);
    // log(1+f) = hi + lo with hi having 12 significant bits.
    let hi = f32::from_bits((f - hfsq).to_bits() & 0xffff_f000);
    let lo = (f - hi) - hfsq + s * (hfsq + r);
    let v = (lo + hi) * IVLN2_LO + lo * IVLN2_HI + hi * IVLN2_HI + k as f32;
    log_fixup(x, v)
}

/// `log(1 + a)` for `a >= 0` (or NaN), accurate for tiny `a`: `log(u)` of
/// `u = 1 + a` plus the first-order correction for the rounding of `u`.
#[inline(always)]
fn log1p_pos(a: f32) -> f32 {
    let u = 1.0 + a;
    let c = sel(u < TWO24, (a - (u - 1.0)) / u, 0.0);
    log(u) + c
}

// ---------------------------------------------------------------------------
// pow (in f64)
// ---------------------------------------------------------------------------

/// `log2(x)` in `f64` (relative error < 2^-38), same reduction as
/// [`log2`], with the special values of [`log_fixup`].
#[inline(always)]
fn log2_f64(x: f32) -> f64 {
    let (f, k) = log_reduce(x);
    let f = f as f64;
    let s = f / (2.0 + f);
    let z = s * s;
    // log(1+f) = 2 atanh(s) = 2s (1 + z/3 + z^2/5 + ...), |s| <= 0.1716,
    // z <= 0.0295: truncating after z^6/13 leaves a relative error < 2^-39.
    let p = z
        * (1.0 / 3.0
            + z * (1.0 / 5.0
                + z * (1.0 / 7.0 + z * (1.0 / 9.0 + z * (1.0 / 11.0 + z * (1.0 / 13.0))))));
    let ln = 2.0 * s + 2.0 * s * p;
    let v = k as f64 + ln * core::f64::consts::LOG2_E;
    let v = sel64(x == f32::INFINITY, f64::INFINITY, v);
    let v = sel64(x == 0.0, f64::NEG_INFINITY, v);
    sel64(x >= 0.0, v, f64::NAN)
}

/// `2^t` in `f64` rounded once to `f32` (overflow -> Inf, underflow ->
/// correctly rounded subnormal / 0). Relative error < 2^-37 before rounding.
#[inline(always)]
fn exp2_f64_to_f32(t: f64) -> f32 {
    const MAGIC64: f64 = 6_755_399_441_055_744.0; // 1.5 * 2^52
    const L: f64 = core::f64::consts::LN_2;
    const C2: f64 = L * L / 2.0;
    const C3: f64 = C2 * L / 3.0;
    const C4: f64 = C3 * L / 4.0;
    const C5: f64 = C4 * L / 5.0;
    const C6: f64 = C5 * L / 6.0;
    const C7: f64 = C6 * L / 7.0;
    const C8: f64 = C7 * L / 8.0;
    const C9: f64 = C8 * L / 9.0;
    let t = sel64(t > 200.0, 200.0, t);
    let t = sel64(t < -200.0, -200.0, t);
    let tm = t + MAGIC64;
    let r = t - (tm - MAGIC64); // |r| <= 0.5, exact
                                // Taylor series of e^(r ln 2) to degree 9: relative error < 2^-37.
    let p = 1.0
        + r * (L + r
            * (C2 + r * (C3 + r * (C4 + r * (C5 + r * (C6 + r * (C7 + r * (C8 + r * C9))))))));
    // The low 12 bits of tm's mantissa are n mod 4096; n + 1023 in
    // [823, 1223] lands in the exponent field, with sign bit 0.
    let scale = f64::from_bits(tm.to_bits().wrapping_add(1023) << 52);
    (p * scale) as f32
}

/// `pow(x, y)` as WGSL defines it: `exp2(y * log2(x))` evaluated in `f32`
/// (as lavapipe and GPUs do), with the special values of [`pow_exact`].
/// Error: within the bound WGSL inherits from that formula,
/// `3 + 2 |y log2 x|` ULP plus the propagated `log2` error (checked by
/// `pow_within_inherited_bound`).
/// About four times cheaper than [`pow_exact`].
#[inline(always)]
pub fn pow(x: f32, y: f32) -> f32 {
    let r = exp2(y * log2(x));
    sel(y == 0.0 || x == 1.0, 1.0, r)
}

/// `pow(x, y)` to within 1 ULP: WGSL inherits `exp2(y * log2(x))`; here `log2(x)`, the
/// product and `exp2` are done in `f64` and rounded once, so the result is
/// <= 1 ULP for every `x > 0` and every `y` (measured 0.5002: correctly
/// rounded in practice, subnormal results included), far tighter than the
/// inherited bound. Special values (C's `pow` where WGSL is silent, except
/// negative bases): `pow(x, ±0) == 1` for every `x` (NaN too),
/// `pow(1, y) == 1` for every `y` (NaN too), `pow(±0, y > 0) == +0`,
/// `pow(±0, y < 0) == +Inf`, `pow(x < 0, y != 0) == NaN` (WGSL's
/// inheritance; `-Inf` included, even for integer `y`),
/// `pow(+Inf, y > 0) == +Inf`, `pow(+Inf, y < 0) == +0`,
/// `pow(0 < x < 1, +Inf) == +0`, `pow(x > 1, +Inf) == +Inf` (and the
/// reverse for `-Inf`), other NaN inputs -> NaN.
#[inline(always)]
pub fn pow_exact(x: f32, y: f32) -> f32 {
    let t = y as f64 * log2_f64(x);
    let r = exp2_f64_to_f32(t);
    sel(y == 0.0 || x == 1.0, 1.0, r)
}

// ---------------------------------------------------------------------------
// Hyperbolic functions
// ---------------------------------------------------------------------------

/// `sinh(x)`: <= 2 ULP over every `f32` (measured 1.51). WGSL inherits
/// `(exp(x) - exp(-x)) * 0.5`; this is tighter: an odd polynomial for
/// `|x| < 1` (no cancellation near 0) and `h - 1/(4h)`, `h = e^|x| / 2`
/// scaled exactly, so it stays finite up to `|x| ~ 89.4` instead of
/// overflowing at 88.7. `sinh(±0) == ±0`, `sinh(±Inf) == ±Inf`.
#[inline(always)]
pub fn sinh(x: f32) -> f32 {
    const H0: f32 = 1.6666667e-1;
    const H1: f32 = 8.33335e-3;
    const H2: f32 = 1.983616e-4;
    const H3: f32 = 2.8169513e-6;
    let a = x.abs();
    // |x| < 1: odd minimax, relative error 5.2e-11 before rounding.
    let z = a * a;
    let small = a + a * z * (H0 + z * (H1 + z * (H2 + z * H3)));
    // |x| >= 1: h = e^|x| / 2, sinh = h - 1/(4h).
    let h = exp_scaled(a, -1);
    let big = h - 0.25 / h;
    sel(a < 1.0, small, big).copysign(x)
}

/// `cosh(x)`: <= 2 ULP over every `f32` (measured 1.40; WGSL inherits
/// `(exp(x) + exp(-x)) * 0.5`); finite up to `|x| ~ 89.4`. `cosh(0) == 1`,
/// `cosh(±Inf) == +Inf`.
#[inline(always)]
pub fn cosh(x: f32) -> f32 {
    let h = exp_scaled(x.abs(), -1);
    h + 0.25 / h
}

/// `tanh(x)`: abs error <= 1e-7 (measured 7.7e-8; WGSL requires 1e-5) and
/// <= 2 ULP (measured 1.29) over every `f32`. `tanh(±0) == ±0`,
/// `tanh(±Inf) == ±1`, and `|x| > ~9` gives exactly `±1` without overflow.
#[inline(always)]
pub fn tanh(x: f32) -> f32 {
    const T0: f32 = -3.333328e-1;
    const T1: f32 = 1.3331442e-1;
    const T2: f32 = -5.3739715e-2;
    const T3: f32 = 2.0639088e-2;
    const T4: f32 = -5.7049873e-3;
    let a = x.abs();
    // |x| < 0.625: odd minimax, relative error 4.4e-9 before rounding.
    let z = a * a;
    let small = a + a * z * (T0 + z * (T1 + z * (T2 + z * (T3 + z * T4))));
    // otherwise 1 - 2 / (e^2|x| + 1); e^2|x| = Inf gives exactly 1.
    let big = 1.0 - 2.0 / (exp_scaled(a + a, 0) + 1.0);
    sel(a < 0.625, small, big).copysign(x)
}

/// `asinh(x)`: <= 2 ULP over every `f32` (measured 1.75). WGSL inherits
/// `log(x + sqrt(x*x + 1))`; this is tighter: `log1p(|x| + x^2/(1 +
/// sqrt(1 + x^2)))` is accurate near 0, and `log(|x|) + ln 2` above 2^12 so
/// `x*x` never overflows. `asinh(±0) == ±0`, `asinh(±Inf) == ±Inf`.
#[inline(always)]
pub fn asinh(x: f32) -> f32 {
    let a = x.abs();
    let z = a * a;
    let small = log1p_pos(a + z / (1.0 + (1.0 + z).sqrt()));
    let big = log(a) + LN_2;
    sel(a > 4096.0, big, small).copysign(x)
}

/// `acosh(x)`: <= 2.5 ULP on `[1, Inf)` (measured 2.13). WGSL inherits
/// `log(x + sqrt(x*x - 1))`; here `log1p(t + sqrt(t*t + 2t))`, `t = x - 1`
/// (exact), so it is accurate near 1, and `log(x) + ln 2` above 2^12.
/// `acosh(1) == 0`, `acosh(+Inf) == +Inf`, NaN for `x < 1`.
#[inline(always)]
pub fn acosh(x: f32) -> f32 {
    let t = x - 1.0;
    let small = log1p_pos(t + (t * t + (t + t)).sqrt());
    let big = log(x) + LN_2;
    // Below 1 (also far below, where `t*t + 2t` is positive again) and
    // for NaN: NaN.
    sel(x > 4096.0, big, sel(x >= 1.0, small, f32::NAN))
}

/// `atanh(x)`: <= 2 ULP on `(-1, 1)` (measured 1.83). WGSL inherits
/// `log((1 + x) / (1 - x)) * 0.5`; here `0.5 * log1p(2|x| / (1 - |x|))`,
/// accurate near 0. `atanh(±0) == ±0`, `atanh(±1) == ±Inf`, NaN for
/// `|x| > 1`.
#[inline(always)]
pub fn atanh(x: f32) -> f32 {
    let a = x.abs();
    let t = a + a;
    // 2a/(1-a), written as 2a + 2a*a/(1-a) below 0.5 (fdlibm) so that the
    // rounded quotient is only a small correction.
    let small = a < 0.5;
    let q = sel(small, t * a, t) / (1.0 - a);
    let v = 0.5 * log1p_pos(sel(small, t + q, q));
    v.copysign(x)
}

#[cfg(test)]
mod tests {
    use super::*;

    // ---- error measurement ------------------------------------------------

    /// `2^e` as f64.
    fn p2(e: i32) -> f64 {
        f64::from_bits(((e + 1023) as u64) << 52)
    }

    /// The f32 ULP in the binade of the exact value `w` (`2^-149` below
    /// `MIN_POSITIVE`, `2^104` at and above `2^127`).
    fn ulp_of(w: f64) -> f64 {
        let a = w.abs();
        if a < f32::MIN_POSITIVE as f64 {
            return p2(-149);
        }
        let e = (((a.to_bits() >> 52) as i32) - 1023).min(127);
        p2(e - 23)
    }

    /// Error of `got` in ULPs of the exact result `want`. NaN must meet NaN
    /// and Inf must meet Inf (or a finite `want` beyond `f32::MAX`).
    fn ulp_err(got: f32, want: f64) -> f64 {
        if want.is_nan() || got.is_nan() {
            return if want.is_nan() && got.is_nan() {
                0.0
            } else {
                f64::INFINITY
            };
        }
        if got.is_infinite() {
            let ok =
                got as f64 == want || (want.abs() > f32::MAX as f64 && (got > 0.0) == (want > 0.0));
            return if ok { 0.0 } else { f64::INFINITY };
        }
        if want.is_infinite() {
            return f64::INFINITY;
        }
        (got as f64 - want).abs() / ulp_of(want)
    }

    /// Absolute error, with the same NaN/Inf matching as [`ulp_err`].
    fn abs_err(got: f32, want: f64) -> f64 {
        if want.is_nan() || got.is_nan() || got.is_infinite() || want.is_infinite() {
            return ulp_err(got, want);
        }
        (got as f64 - want).abs()
    }

    /// Worst case seen so far.
    struct Worst {
        name: &'static str,
        err: f64,
        x: f32,
        y: f32,
        got: f32,
        want: f64,
        n: usize,
    }

    impl Worst {
        fn new(name: &'static str) -> Self {
            Worst {
                name,
                err: 0.0,
                x: 0.0,
                y: 0.0,
                got: 0.0,
                want: 0.0,
                n: 0,
            }
        }
        fn add(&mut self, err: f64, x: f32, y: f32, got: f32, want: f64) {
            self.n += 1;
            if err.is_nan() || err > self.err {
                *self = Worst {
                    name: self.name,
                    err,
                    x,
                    y,
                    got,
                    want,
                    n: self.n,
                };
            }
        }
        /// Print the worst case and assert it is within `bound`.
        fn check(&self, bound: f64) {
            eprintln!(
                "{:<34} max err {:.4e} (bound {:.3e}) at {:e}, {:e}: got {:e} want {:e} [{} pts]",
                self.name, self.err, bound, self.x, self.y, self.got, self.want, self.n
            );
            assert!(
                self.err <= bound,
                "{}: error {:e} > {:e} at x={:e} (bits {:#x}) y={:e}: got {:e} want {:e}",
                self.name,
                self.err,
                bound,
                self.x,
                self.x.to_bits(),
                self.y,
                self.got,
                self.want
            );
        }
    }

    // ---- input generators -------------------------------------------------

    /// `n` evenly spaced points of `[a, b]` (rounded to f32).
    fn lin(a: f64, b: f64, n: usize) -> impl Iterator<Item = f32> + Clone {
        (0..n).map(move |i| (a + (b - a) * i as f64 / (n - 1) as f64) as f32)
    }

    /// About `n` f32 values of `[lo, hi]` (both >= 0) spaced evenly in bit
    /// pattern, i.e. roughly evenly per binade, plus both ends.
    fn bits(lo: f32, hi: f32, n: usize) -> impl Iterator<Item = f32> + Clone {
        let (a, b) = (lo.to_bits(), hi.to_bits());
        let step = ((b - a) as usize / n).max(1);
        (a..=b).step_by(step).chain([b]).map(f32::from_bits)
    }

    /// About `n` values spread over every finite f32 of both signs.
    fn all_finite(n: usize) -> impl Iterator<Item = f32> + Clone {
        bits(0.0, f32::MAX, n / 2).flat_map(|x| [x, -x])
    }

    /// Edge-case inputs shared by every function.
    fn edges() -> Vec<f32> {
        let mut v = vec![
            0.0,
            f32::from_bits(1),           // smallest subnormal
            f32::from_bits(0x007f_ffff), // largest subnormal
            f32::MIN_POSITIVE,
            f32::EPSILON,
            0.5,
            1.0,
            1.0 - f32::EPSILON / 2.0,
            1.0 + f32::EPSILON,
            2.0,
            PI,
            FRAC_PI_2,
            10.0,
            88.0,
            100.0,
            1.0e10,
            f32::MAX,
            f32::INFINITY,
        ];
        v.extend(v.clone().iter().map(|x| -x));
        v
    }

    fn ulp_sweep(
        w: &mut Worst,
        xs: impl IntoIterator<Item = f32>,
        f: impl Fn(f32) -> f32,
        r: impl Fn(f64) -> f64,
    ) {
        for x in xs {
            let (got, want) = (f(x), r(x as f64));
            w.add(ulp_err(got, want), x, 0.0, got, want);
        }
    }

    fn abs_sweep(
        w: &mut Worst,
        xs: impl IntoIterator<Item = f32>,
        f: impl Fn(f32) -> f32,
        r: impl Fn(f64) -> f64,
    ) {
        for x in xs {
            let (got, want) = (f(x), r(x as f64));
            w.add(abs_err(got, want), x, 0.0, got, want);
        }
    }

    const N: usize = 400_000;

    fn same(a: f32, b: f32) -> bool {
        a.to_bits() == b.to_bits() || (a.is_nan() && b.is_nan())
    }

    // ---- rounding ---------------------------------------------------------

    #[test]
    fn rounding_is_exact() {
        let xs = all_finite(2_000_000)
            .chain(bits(0.0, TWO24 * 2.0, 1_000_000).flat_map(|x| [x, -x]))
            .chain((-4000..=4000).map(|i| i as f32 * 0.25))
            .chain((-64..=64).flat_map(|i| {
                let t = f32::from_bits(TWO23.to_bits().wrapping_add_signed(i));
                [t, -t, t - 0.5, 0.5 - t]
            }))
            .chain(edges())
            .chain([
                f32::NAN,
                -f32::NAN,
                -0.0,
                -0.5,
                0.5,
                -1.5,
                1.5,
                -2.5,
                2.5,
                0.49999997,
            ]);
        for x in xs {
            let d = x as f64;
            let fl = d.floor() as f32;
            let ce = d.ceil() as f32;
            let tr = d.trunc() as f32;
            let ro = d.round_ties_even() as f32;
            // the exported functions (hardware rounding where the target
            // has it) and the portable bit-trick versions
            assert!(
                same(floor(x), fl) && same(floor_soft(x), fl),
                "floor({x:e})"
            );
            assert!(same(ceil(x), ce) && same(ceil_soft(x), ce), "ceil({x:e})");
            assert!(
                same(trunc(x), tr) && same(trunc_soft(x), tr),
                "trunc({x:e})"
            );
            assert!(
                same(round(x), ro) && same(round_soft(x), ro),
                "round({x:e})"
            );
            assert!(same(fract(x), x - fl), "fract({x:e})");
        }
        assert_eq!(round(2.5), 2.0);
        assert_eq!(round(3.5), 4.0);
        assert!(round(-0.5).is_sign_negative() && round(-0.5) == 0.0);
        assert!(ceil(-0.5).is_sign_negative() && ceil(-0.5) == 0.0);
        assert_eq!(fract(-1.0e-10), 1.0);
        assert!(fract(f32::INFINITY).is_nan());
    }

    // ---- frexp / ldexp ----------------------------------------------------

    /// Reference ldexp: exact doubling/halving in f64, one rounding to f32.
    fn ldexp_ref(x: f32, e: i32) -> f32 {
        let mut v = x as f64;
        for _ in 0..e.unsigned_abs().min(400) {
            v *= if e > 0 { 2.0 } else { 0.5 };
        }
        v as f32
    }

    #[test]
    fn frexp_ldexp_exact() {
        for x in all_finite(1_000_000).chain(edges()) {
            let (m, e) = frexp(x);
            if x == 0.0 || x.is_infinite() {
                assert!(same(m, x) && e == 0, "frexp({x:e}) = ({m:e}, {e})");
                continue;
            }
            assert!((0.5..1.0).contains(&m.abs()), "frexp({x:e}) = ({m:e}, {e})");
            assert_eq!(m.is_sign_negative(), x.is_sign_negative());
            assert_eq!(m as f64 * p2(e), x as f64, "frexp({x:e}) = ({m:e}, {e})");
            assert!(same(ldexp(m, e), x), "ldexp(frexp({x:e}))");
        }
        let (m, e) = frexp(f32::NAN);
        assert!(m.is_nan() && e == 0);
        assert_eq!(frexp(f32::from_bits(1)), (0.5, -148));
        assert_eq!(frexp(1.0), (0.5, 1));
        let mut seed = 0x1234_5678_u32;
        for x in all_finite(20_000).chain(edges()).chain([f32::NAN]) {
            for _ in 0..8 {
                seed ^= seed << 13;
                seed ^= seed >> 17;
                seed ^= seed << 5;
                let e = (seed % 661) as i32 - 330;
                assert!(same(ldexp(x, e), ldexp_ref(x, e)), "ldexp({x:e}, {e})");
            }
        }
        let tiny = f32::from_bits(1);
        assert_eq!(ldexp(1.0, -149), tiny);
        assert_eq!(ldexp(1.0, -150), 0.0); // tie to even
        assert_eq!(ldexp(1.5, -150), tiny);
        assert_eq!(ldexp(3.0, -150), 2.0 * tiny); // 1.5 ulp -> 2 ulp (even)
        assert_eq!(ldexp(tiny, 149), 1.0);
        assert_eq!(ldexp(tiny, 276), f32::from_bits(0x7f00_0000));
        assert_eq!(ldexp(1.0, 127), f32::from_bits(0x7f00_0000));
        assert_eq!(ldexp(1.0, 128), f32::INFINITY);
        assert_eq!(ldexp(-f32::MAX, 1), f32::NEG_INFINITY);
        assert_eq!(ldexp(f32::MAX, -277), tiny); // 2^-149 * (2 - 2^-23) rounds to 2^-148?
        assert_eq!(ldexp(1.0, i32::MAX), f32::INFINITY);
        assert_eq!(ldexp(f32::MAX, i32::MIN), 0.0);
        assert!(ldexp(-0.0, 5).is_sign_negative());
    }

    // ---- sqrt / inverse_sqrt ----------------------------------------------

    #[test]
    fn sqrt_inverse_sqrt() {
        let mut w = Worst::new("sqrt (ULP)");
        ulp_sweep(&mut w, bits(0.0, f32::INFINITY, N), sqrt, f64::sqrt);
        w.check(0.5 + 1e-9);
        let mut w = Worst::new("inverse_sqrt (ULP)");
        let xs = bits(f32::from_bits(1), f32::MAX, N).chain(lin(0.25, 4.0, N));
        ulp_sweep(&mut w, xs, inverse_sqrt, |x| 1.0 / x.sqrt());
        w.check(1.5);
        assert_eq!(inverse_sqrt(0.0), f32::INFINITY);
        assert_eq!(inverse_sqrt(f32::INFINITY), 0.0);
        assert!(inverse_sqrt(-1.0).is_nan() && sqrt(-1.0).is_nan());
        assert!(inverse_sqrt(f32::NAN).is_nan());
        assert_eq!(inverse_sqrt(4.0), 0.5);
    }

    // ---- trig -------------------------------------------------------------

    #[test]
    fn sin_cos() {
        let pi = core::f64::consts::PI;
        let mut ws = Worst::new("sin [-pi,pi] (abs)");
        let mut wc = Worst::new("cos [-pi,pi] (abs)");
        abs_sweep(&mut ws, lin(-pi, pi, N), sin, f64::sin);
        abs_sweep(&mut wc, lin(-pi, pi, N), cos, f64::cos);
        // values next to multiples of pi/2 (and everything in [-pi, pi]
        // spaced per binade, down to subnormals)
        let near = (-4..=4).flat_map(|k| {
            let c = (k as f64 * pi / 2.0) as f32;
            (-40..=40).map(move |d| f32::from_bits(c.to_bits().wrapping_add_signed(d)))
        });
        let small = bits(0.0, PI, N / 4).flat_map(|x| [x, -x]);
        abs_sweep(&mut ws, near.clone().chain(small.clone()), sin, f64::sin);
        abs_sweep(&mut wc, near.chain(small), cos, f64::cos);
        ws.check(8.0e-8);
        wc.check(8.0e-8);

        let mut ws = Worst::new("sin |x|<=1e5 (abs)");
        let mut wc = Worst::new("cos |x|<=1e5 (abs)");
        abs_sweep(&mut ws, lin(-1e5, 1e5, N), sin, f64::sin);
        abs_sweep(&mut wc, lin(-1e5, 1e5, N), cos, f64::cos);
        let near = (-65536..=65536).step_by(3).flat_map(|k| {
            let c = (k as f64 * pi / 2.0) as f32;
            (-2..=2).map(move |d| f32::from_bits(c.to_bits().wrapping_add_signed(d)))
        });
        abs_sweep(&mut ws, near.clone(), sin, f64::sin);
        abs_sweep(&mut wc, near, cos, f64::cos);
        ws.check(1.0e-7);
        wc.check(1.0e-7);

        // ULP away from the zeros of sin on [-pi, pi]
        let mut w = Worst::new("sin [-pi,pi] |sin|>=2^-3 (ULP)");
        let xs = lin(-pi, pi, N).filter(|&x| (x as f64).sin().abs() >= 0.125);
        ulp_sweep(&mut w, xs, sin, f64::sin);
        w.check(2.0);
        let mut w = Worst::new("sin |x|<=0.5 (ULP)");
        ulp_sweep(
            &mut w,
            bits(0.0, 0.5, N / 4).flat_map(|x| [x, -x]),
            sin,
            f64::sin,
        );
        w.check(1.0);
        let mut w = Worst::new("cos [-pi,pi] |cos|>=2^-3 (ULP)");
        let xs = lin(-pi, pi, N).filter(|&x| (x as f64).cos().abs() >= 0.125);
        ulp_sweep(&mut w, xs, cos, f64::cos);
        w.check(2.0);

        // special values; everything finite stays in [-1, 1]
        assert!(same(sin(-0.0), -0.0) && same(sin(0.0), 0.0));
        assert_eq!(cos(0.0), 1.0);
        assert_eq!(cos(-0.0), 1.0);
        for x in [f32::INFINITY, f32::NEG_INFINITY, f32::NAN] {
            assert!(sin(x).is_nan() && cos(x).is_nan() && tan(x).is_nan(), "{x}");
        }
        for x in all_finite(400_000).chain(edges()) {
            let (s, c) = (sin(x), cos(x));
            if x.is_finite() {
                assert!(
                    s.abs() <= 1.0 && c.abs() <= 1.0,
                    "sin/cos({x:e}) = {s:e}, {c:e}"
                );
                assert!(!tan(x).is_nan(), "tan({x:e})");
            }
        }
    }

    #[test]
    fn tan_accuracy() {
        let pi = core::f64::consts::PI;
        let mut w = Worst::new("tan [-pi,pi] (ULP)");
        let near = (-2..=2).flat_map(|k| {
            let c = (k as f64 * pi / 2.0) as f32;
            (-100..=100).map(move |d| f32::from_bits(c.to_bits().wrapping_add_signed(d)))
        });
        let xs = lin(-pi, pi, N)
            .chain(near)
            .chain(bits(0.0, PI, N / 4).flat_map(|x| [x, -x]));
        ulp_sweep(&mut w, xs, tan, f64::tan);
        w.check(4.0);
        let mut w = Worst::new("tan |x|<=1e5, |tan|<=1e4 (ULP)");
        let xs = lin(-1e5, 1e5, N).filter(|&x| (x as f64).tan().abs() <= 1e4);
        ulp_sweep(&mut w, xs, tan, f64::tan);
        w.check(4.0);
        assert!(same(tan(-0.0), -0.0));
    }

    #[test]
    fn asin_acos() {
        let mut wa = Worst::new("asin [-1,1] (abs)");
        let mut wc = Worst::new("acos [-1,1] (abs)");
        let xs = || {
            lin(-1.0, 1.0, N)
                .chain(bits(0.0, 1.0, N / 2).flat_map(|x| [x, -x]))
                .chain(bits(0.49, 0.51, 10_000).flat_map(|x| [x, -x]))
        };
        abs_sweep(&mut wa, xs(), asin, f64::asin);
        abs_sweep(&mut wc, xs(), acos, f64::acos);
        wa.check(2.0e-7);
        wc.check(3.0e-7);
        let mut wa = Worst::new("asin [-1,1] (ULP)");
        let mut wc = Worst::new("acos [-1,1] (ULP)");
        ulp_sweep(&mut wa, xs(), asin, f64::asin);
        ulp_sweep(&mut wc, xs(), acos, f64::acos);
        wa.check(3.0);
        wc.check(3.0);
        assert!(same(asin(-0.0), -0.0));
        assert_eq!(acos(1.0), 0.0);
        assert_eq!(acos(-1.0), PI);
        assert_eq!(asin(1.0), FRAC_PI_2);
        assert_eq!(asin(-1.0), -FRAC_PI_2);
        let above = 1.0 + f32::EPSILON;
        for x in [
            above,
            -above,
            2.0,
            -2.0,
            f32::INFINITY,
            f32::NEG_INFINITY,
            f32::NAN,
            f32::MAX,
        ] {
            assert!(asin(x).is_nan() && acos(x).is_nan(), "asin/acos({x:e})");
        }
    }

    #[test]
    fn atan_atan2() {
        let mut w = Worst::new("atan all f32 (ULP)");
        let xs = all_finite(N).chain(lin(-4.0, 4.0, N)).chain(edges());
        ulp_sweep(&mut w, xs, atan, f64::atan);
        w.check(2.5);
        assert!(same(atan(-0.0), -0.0));
        assert_eq!(atan(f32::INFINITY), FRAC_PI_2);
        assert_eq!(atan(f32::NEG_INFINITY), -FRAC_PI_2);
        assert!(atan(f32::NAN).is_nan());

        let mut w = Worst::new("atan2 (ULP)");
        let mut seed = 0x9e37_79b9_u32;
        let mut rnd = move || {
            seed ^= seed << 13;
            seed ^= seed >> 17;
            seed ^= seed << 5;
            seed
        };
        for i in 0..N {
            // random angle and radius, and random bit patterns
            let (y, x) = if i % 2 == 0 {
                let th = (rnd() as f64 / u32::MAX as f64 - 0.5) * 2.0 * core::f64::consts::PI;
                let r = p2((rnd() % 240) as i32 - 120);
                ((r * th.sin()) as f32, (r * th.cos()) as f32)
            } else {
                (f32::from_bits(rnd()), f32::from_bits(rnd()))
            };
            if !x.is_finite() || !y.is_finite() {
                continue;
            }
            let (got, want) = (atan2(y, x), (y as f64).atan2(x as f64));
            w.add(ulp_err(got, want), y, x, got, want);
        }
        w.check(2.5);
        // C's special cases (f64::atan2 is C's atan2)
        let sp = [
            0.0,
            -0.0,
            1.0,
            -1.0,
            f32::INFINITY,
            f32::NEG_INFINITY,
            f32::NAN,
            1e-40,
            -3e38,
        ];
        for &y in &sp {
            for &x in &sp {
                let want = (y as f64).atan2(x as f64) as f32;
                assert!(
                    same(atan2(y, x), want),
                    "atan2({y:e}, {x:e}) = {:e}",
                    atan2(y, x)
                );
            }
        }
        assert_eq!(atan2(3.0e38, 2.0e38), (1.5f64).atan() as f32);
    }

    // ---- exponentials / logarithms -----------------------------------------

    #[test]
    fn exp_exp2() {
        let mut w = Worst::new("exp (ULP)");
        let xs = lin(-105.0, 90.0, N).chain(all_finite(N)).chain(edges());
        ulp_sweep(&mut w, xs, exp, f64::exp);
        w.check(1.5);
        let mut w = Worst::new("exp2 (ULP)");
        let xs = lin(-152.0, 130.0, N).chain(all_finite(N)).chain(edges());
        ulp_sweep(&mut w, xs, exp2, f64::exp2);
        w.check(1.5);
        for i in -149..=127 {
            assert_eq!(exp2(i as f32) as f64, p2(i), "exp2({i})");
        }
        assert_eq!(exp(0.0), 1.0);
        assert_eq!(exp(f32::NEG_INFINITY), 0.0);
        assert_eq!(exp(f32::INFINITY), f32::INFINITY);
        assert_eq!(exp(88.73), f32::INFINITY);
        assert_eq!(exp(-104.0), 0.0);
        assert!(exp(-100.0) > 0.0 && exp(-100.0) < f32::MIN_POSITIVE);
        assert_eq!(exp2(128.0), f32::INFINITY);
        assert_eq!(exp2(-150.0), 0.0);
        assert_eq!(exp2(f32::NEG_INFINITY), 0.0);
        assert!(exp(f32::NAN).is_nan() && exp2(f32::NAN).is_nan());
    }

    #[test]
    fn log_log2() {
        for (name, f, r) in [
            ("log", log as fn(f32) -> f32, f64::ln as fn(f64) -> f64),
            ("log2", log2, f64::log2),
        ] {
            let mut wa = Worst::new(if name == "log" {
                "log [0.5,2] (abs)"
            } else {
                "log2 [0.5,2] (abs)"
            });
            let mut wu = Worst::new(if name == "log" {
                "log all x>0 (ULP)"
            } else {
                "log2 all x>0 (ULP)"
            });
            let inner = || {
                lin(0.5, 2.0, N)
                    .chain(bits(0.99, 1.01, N / 4))
                    .chain(bits(0.5, 2.0, N / 2))
            };
            abs_sweep(&mut wa, inner(), f, r);
            ulp_sweep(&mut wu, inner(), f, r);
            ulp_sweep(
                &mut wu,
                bits(0.0, f32::INFINITY, N).chain(lin(1e-3, 100.0, N)),
                f,
                r,
            );
            wa.check(if name == "log" { 4.5e-8 } else { 6.0e-8 });
            wu.check(1.0);
            assert_eq!(f(0.0), f32::NEG_INFINITY, "{name}(0)");
            assert_eq!(f(-0.0), f32::NEG_INFINITY, "{name}(-0)");
            assert_eq!(f(f32::INFINITY), f32::INFINITY, "{name}(inf)");
            assert_eq!(f(1.0), 0.0, "{name}(1)");
            for x in [
                -1.0,
                -f32::from_bits(1),
                f32::NEG_INFINITY,
                f32::NAN,
                -f32::MAX,
            ] {
                assert!(f(x).is_nan(), "{name}({x:e})");
            }
        }
        for i in -149..=127 {
            assert_eq!(log2(p2(i) as f32), i as f32, "log2(2^{i})");
        }
    }

    #[test]
    fn pow_exact_accuracy() {
        let mut w = Worst::new("pow (ULP)");
        let ys: Vec<f32> = lin(-40.0, 40.0, 401)
            .chain([0.5, -0.5, 1.0, 2.0, 3.0, 1e-3])
            .collect();
        for x in bits(f32::from_bits(1), f32::MAX, 1000).chain(lin(0.0, 4.0, 1001)) {
            for &y in &ys {
                let (got, want) = (pow_exact(x, y), (x as f64).powf(y as f64));
                w.add(ulp_err(got, want), x, y, got, want);
            }
        }
        // large y on bases near 1
        for x in bits(0.9, 1.1, 2000) {
            for y in lin(-2000.0, 2000.0, 101) {
                let (got, want) = (pow_exact(x, y), (x as f64).powf(y as f64));
                w.add(ulp_err(got, want), x, y, got, want);
            }
        }
        // random bases and exponents (most results over/underflow)
        let mut seed = 0x2545_f491_u32;
        for _ in 0..200_000 {
            seed ^= seed << 13;
            seed ^= seed >> 17;
            seed ^= seed << 5;
            let x = f32::from_bits(seed & 0x7fff_ffff);
            let y = ((seed.wrapping_mul(0x9e37_79b9) >> 8) as f32 / 65536.0 - 128.0) * 0.5;
            if !x.is_finite() {
                continue;
            }
            let (got, want) = (pow_exact(x, y), (x as f64).powf(y as f64));
            w.add(ulp_err(got, want), x, y, got, want);
        }
        w.check(1.0);
        let inf = f32::INFINITY;
        let nan = f32::NAN;
        for x in [0.0, -0.0, 2.0, -2.0, inf, -inf, nan] {
            assert_eq!(pow_exact(x, 0.0), 1.0);
            assert_eq!(pow_exact(x, -0.0), 1.0);
        }
        for y in [0.0, 2.0, -2.0, inf, -inf, nan] {
            assert_eq!(pow_exact(1.0, y), 1.0);
        }
        assert!(same(pow_exact(0.0, 3.0), 0.0) && same(pow_exact(-0.0, 2.5), 0.0));
        assert_eq!(pow_exact(0.0, -1.0), inf);
        assert_eq!(pow_exact(-0.0, -1.0), inf);
        assert!(
            pow_exact(-2.0, 2.0).is_nan()
                && pow_exact(-2.0, 0.5).is_nan()
                && pow_exact(-inf, 1.0).is_nan()
        );
        assert_eq!(pow_exact(inf, 0.5), inf);
        assert_eq!(pow_exact(inf, -0.5), 0.0);
        assert_eq!(pow_exact(0.5, inf), 0.0);
        assert_eq!(pow_exact(2.0, inf), inf);
        assert_eq!(pow_exact(0.5, -inf), inf);
        assert_eq!(pow_exact(2.0, -inf), 0.0);
        assert!(pow_exact(nan, 1.0).is_nan() && pow_exact(2.0, nan).is_nan());
        assert_eq!(pow_exact(2.0, 128.0), inf);
        assert_eq!(pow_exact(2.0, -149.0), f32::from_bits(1));
        assert_eq!(pow_exact(2.0, -151.0), 0.0);
        assert_eq!(pow_exact(3.0, 4.0), 81.0);
    }

    // ---- hyperbolic -------------------------------------------------------

    /// The f32 `pow` against WGSL's inherited bound: `exp2`'s `3 + 2|t|` ULP
    /// at `t = y * log2(x)`, plus `log2`'s error carried through `exp2`.
    #[test]
    fn pow_within_inherited_bound() {
        let mut worst_ratio = 0.0f64;
        let ys: Vec<f32> = lin(-40.0, 40.0, 201)
            .chain([0.5, 2.0, 5.0, 48.0, 128.0])
            .collect();
        for x in bits(1e-20, 1e20, 2000).chain(lin(0.0, 4.0, 401)) {
            for &y in &ys {
                let want = (x as f64).powf(y as f64);
                if !(want > 1e-30 && want < 1e30) || x == 0.0 {
                    continue; // near over/underflow ULPs are not comparable
                }
                let t = (y as f64 * (x as f64).log2()).abs();
                let log2_err = (6e-8f64).max((x as f64).log2().abs() * 2f64.powi(-23));
                let bound = 3.0
                    + 2.0 * t
                    + std::f64::consts::LN_2 * y.abs() as f64 * log2_err * 2f64.powi(24);
                let err = ulp_err(pow(x, y), want);
                assert!(
                    err <= bound,
                    "pow({x}, {y}) = {} vs {want}: {err} ULP > {bound}",
                    pow(x, y)
                );
                worst_ratio = worst_ratio.max(err / bound);
            }
        }
        assert!(worst_ratio <= 1.0);
        assert_eq!(pow(3.0, 0.0), 1.0);
        assert_eq!(pow(1.0, f32::NAN), 1.0);
        assert_eq!(pow(0.0, 2.0), 0.0);
        assert_eq!(pow(0.0, -2.0), f32::INFINITY);
        assert!(pow(-2.0, 2.0).is_nan());
        assert_eq!(pow(2.0, 10.0), 1024.0);
    }

    #[test]
    fn hyperbolic() {
        let xs = || all_finite(N).chain(lin(-10.0, 10.0, N)).chain(edges());
        let mut w = Worst::new("sinh (ULP)");
        ulp_sweep(&mut w, xs().chain(lin(-90.0, 90.0, N / 4)), sinh, f64::sinh);
        w.check(2.0);
        let mut w = Worst::new("cosh (ULP)");
        ulp_sweep(&mut w, xs().chain(lin(-90.0, 90.0, N / 4)), cosh, f64::cosh);
        w.check(2.0);
        let mut w = Worst::new("tanh (ULP)");
        ulp_sweep(&mut w, xs(), tanh, f64::tanh);
        w.check(2.0);
        let mut w = Worst::new("tanh (abs)");
        abs_sweep(&mut w, xs(), tanh, f64::tanh);
        w.check(1.0e-7);
        let mut w = Worst::new("asinh (ULP)");
        ulp_sweep(
            &mut w,
            xs().chain(lin(4000.0, 4200.0, 10_000)),
            asinh,
            f64::asinh,
        );
        w.check(2.0);
        let mut w = Worst::new("acosh (ULP)");
        let xs1 = bits(1.0, f32::INFINITY, N)
            .chain(lin(1.0, 10.0, N))
            .chain(bits(1.0, 1.001, 10_000))
            .chain(lin(4000.0, 4200.0, 10_000));
        ulp_sweep(&mut w, xs1, acosh, f64::acosh);
        w.check(2.5);
        let mut w = Worst::new("atanh (ULP)");
        let xs1 = lin(-1.0, 1.0, N).chain(bits(0.0, 1.0, N).flat_map(|x| [x, -x]));
        ulp_sweep(&mut w, xs1, atanh, f64::atanh);
        w.check(2.0);

        assert!(same(sinh(-0.0), -0.0) && same(tanh(-0.0), -0.0) && same(asinh(-0.0), -0.0));
        assert!(same(atanh(-0.0), -0.0));
        assert_eq!(cosh(0.0), 1.0);
        assert_eq!(sinh(f32::NEG_INFINITY), f32::NEG_INFINITY);
        assert_eq!(cosh(f32::NEG_INFINITY), f32::INFINITY);
        assert_eq!(tanh(f32::INFINITY), 1.0);
        assert_eq!(tanh(-1.0e30), -1.0);
        assert_eq!(asinh(f32::NEG_INFINITY), f32::NEG_INFINITY);
        assert_eq!(acosh(1.0), 0.0);
        assert_eq!(acosh(f32::INFINITY), f32::INFINITY);
        assert_eq!(atanh(1.0), f32::INFINITY);
        assert_eq!(atanh(-1.0), f32::NEG_INFINITY);
        assert!(sinh(89.0).is_finite() && cosh(-89.0).is_finite());
        // Far below 1 too, where t*t + 2t (t = x - 1) is positive again.
        for x in [
            0.5,
            0.0,
            -1.0,
            -2.0,
            -1e10,
            -f32::MAX,
            f32::NEG_INFINITY,
            f32::NAN,
        ] {
            assert!(acosh(x).is_nan(), "acosh({x:e})");
        }
        for x in [1.0 + f32::EPSILON, 2.0, -2.0, f32::INFINITY, f32::NAN] {
            assert!(atanh(x).is_nan(), "atanh({x:e})");
        }
    }

    // ---- NaN propagation --------------------------------------------------

    #[test]
    fn nan_in_nan_out() {
        type Unary = fn(f32) -> f32;
        let fns: [(&str, Unary); 25] = [
            ("sin", sin),
            ("cos", cos),
            ("tan", tan),
            ("asin", asin),
            ("acos", acos),
            ("atan", atan),
            ("sinh", sinh),
            ("cosh", cosh),
            ("tanh", tanh),
            ("asinh", asinh),
            ("acosh", acosh),
            ("atanh", atanh),
            ("exp", exp),
            ("exp2", exp2),
            ("log", log),
            ("log2", log2),
            ("sqrt", sqrt),
            ("inverse_sqrt", inverse_sqrt),
            ("floor", floor),
            ("ceil", ceil),
            ("round", round),
            ("trunc", trunc),
            ("fract", fract),
            ("frexp", |x| frexp(x).0),
            ("ldexp", |x| ldexp(x, 3)),
        ];
        let nans = [
            f32::NAN,
            -f32::NAN,
            f32::from_bits(0x7f80_0001),
            f32::from_bits(0xffc0_1234),
        ];
        for (name, f) in fns {
            for n in nans {
                assert!(f(n).is_nan(), "{name}(NaN)");
            }
        }
        for n in nans {
            assert!(atan2(n, 1.0).is_nan() && atan2(1.0, n).is_nan());
            assert!(pow(n, 2.0).is_nan() && pow(2.0, n).is_nan());
        }
    }

    /// The lane loop the interpreter runs, over a whole warp.
    #[test]
    fn lane_loop_matches_scalar() {
        let a: [f32; 32] = core::array::from_fn(|i| (i as f32 - 16.0) * 0.37);
        let mut d = [0.0f32; 32];
        for l in 0..32 {
            d[l] = sin(a[l]) + exp(a[l]) * log2(a[l].abs() + 1.0);
        }
        for l in 0..32 {
            assert_eq!(d[l], sin(a[l]) + exp(a[l]) * log2(a[l].abs() + 1.0));
        }
    }
}
