//! Compute families, CTS-style: float builtins over dense ranges and edge
//! values with their inputs from constants (which naga evaluates at
//! shader creation, so both sides read naga's values), from a uniform
//! buffer (as `vec4<f32>`) and from a storage buffer (as scalars);
//! integer vector semantics; and realistic kernels
//! (`shaders/conformance/*.wgsl`).
//!
//! Tolerance of a float builtin, per element: the two sides may differ by
//! twice WGSL's bound for one side (each may be off by the bound, in
//! opposite directions), the bound computed at the element's input
//! (`../shared/wgsl-accuracy.md`): absolute and ULP bounds as stated,
//! inherited ones by propagating each sub-operation's bound through the
//! formula (as the CTS composes intervals). Where WGSL gives no bound
//! (inputs outside a stated range, infinite or NaN results) any pair
//! passes. Integer results are bit-exact.

use super::{CaseResult, Outcome};
use crate::{BufferKind, BufferSpec, Lavapipe};
use std::fmt::Write as _;
use wgsim_runtime::compute::{dispatch, ComputeOptions};

/// `2^e`.
fn p2(e: i32) -> f64 {
    2f64.powi(e)
}

/// The f32 ULP at `v` (the gap between the f32 values around it; 2^-149
/// among subnormals, the largest gap beyond the finite range).
pub fn ulp(v: f64) -> f64 {
    let a = v.abs();
    if a < f32::MIN_POSITIVE as f64 {
        return p2(-149);
    }
    if a >= f32::MAX as f64 {
        return p2(104);
    }
    let below = (a as f32).to_bits();
    let r = f32::from_bits(below) as f64;
    let lo = if r > a {
        f32::from_bits(below - 1) as f64
    } else {
        r
    };
    f32::from_bits(f32::to_bits(lo as f32) + 1) as f64 - lo
}

/// A float builtin under test: its WGSL expression in `x`, `y`, `z`
/// (scalars, or `vec4<f32>` where `componentwise`), the exact value in
/// f64, one side's WGSL bound (absolute, at the inputs and the exact
/// value; `INFINITY` where accuracy is undefined) and its inputs.
pub struct FloatBuiltin {
    pub name: &'static str,
    pub expr: &'static str,
    pub componentwise: bool,
    pub exact: fn(f64, f64, f64) -> f64,
    pub bound: fn(f64, f64, f64, f64) -> f64,
    pub inputs: fn() -> Vec<[f32; 3]>,
}

const ANY: f64 = f64::INFINITY;

/// `n` points spread evenly over `[a, b]` (both ends included).
fn range(a: f32, b: f32, n: usize) -> Vec<f32> {
    (0..n)
        .map(|i| a + (b - a) * i as f32 / (n - 1) as f32)
        .collect()
}

/// Single inputs: `values` as x (y = z = 0).
fn xs(values: Vec<f32>) -> Vec<[f32; 3]> {
    values.into_iter().map(|x| [x, 0.0, 0.0]).collect()
}

/// Edge values where WGSL defines most unary results, and where it
/// does not (they must not crash or trap: any value passes there).
fn edges() -> Vec<f32> {
    vec![
        0.0,
        -0.0,
        f32::from_bits(1),
        -f32::from_bits(0x0040_0000),
        f32::MIN_POSITIVE,
        -f32::MIN_POSITIVE,
        f32::MAX,
        f32::MIN,
        f32::INFINITY,
        f32::NEG_INFINITY,
        f32::NAN,
        1.0,
        -1.0,
    ]
}

/// Two-argument inputs: every pair of `a` x `b`.
fn pairs(a: &[f32], b: &[f32]) -> Vec<[f32; 3]> {
    a.iter()
        .flat_map(|&x| b.iter().map(move |&y| [x, y, 0.0]))
        .collect()
}

/// Three-component inputs, deterministic, in `[lo, hi)`.
fn triples(n: usize, lo: f32, hi: f32, seed: u32) -> Vec<[f32; 3]> {
    let mut s = seed;
    let mut next = || {
        s = s.wrapping_mul(1_664_525).wrapping_add(1_013_904_223);
        lo + (hi - lo) * ((s >> 8) as f32 / 16_777_216.0)
    };
    (0..n).map(|_| [next(), next(), next()]).collect()
}

fn with_edges(mut v: Vec<f32>) -> Vec<[f32; 3]> {
    v.extend(edges());
    xs(v)
}

/// The gap between the f16 values around `x` (2^-24 among subnormals).
fn f16_quantum(x: f64) -> f64 {
    let a = x.abs();
    if a < p2(-14) {
        p2(-24)
    } else {
        p2(a.log2().floor() as i32 - 10)
    }
}

/// The log bound: 2^-21 absolute inside [0.5, 2], 3 ULP outside.
fn log_bound(x: f64, exact: f64) -> f64 {
    if !x.is_finite() || x < f32::MIN_POSITIVE as f64 {
        ANY
    } else if (0.5..=2.0).contains(&x) {
        p2(-21)
    } else {
        3.0 * ulp(exact)
    }
}

/// exp's bound, 3 + 2|x| ULP, for finite results.
fn exp_bound(x: f64, exact: f64) -> f64 {
    if x.is_finite() && exact <= f32::MAX as f64 {
        (3.0 + 2.0 * x.abs()) * ulp(exact)
    } else {
        ANY
    }
}

/// The builtins of the families (those the older sweep in
/// `tests/compute.rs` covers as scalars are here again as vectors and
/// constants).
pub fn float_builtins() -> Vec<FloatBuiltin> {
    use std::f32::consts::PI;
    vec![
        FloatBuiltin {
            name: "sin",
            expr: "sin(x)",
            componentwise: true,
            exact: |x, _, _| x.sin(),
            // 2^-11 absolute on [-pi, pi].
            bound: |x, _, _, _| {
                if x.abs() <= std::f64::consts::PI {
                    p2(-11)
                } else {
                    ANY
                }
            },
            inputs: || with_edges(range(-PI, PI, 96)),
        },
        FloatBuiltin {
            name: "cos",
            expr: "cos(x)",
            componentwise: true,
            exact: |x, _, _| x.cos(),
            bound: |x, _, _, _| {
                if x.abs() <= std::f64::consts::PI {
                    p2(-11)
                } else {
                    ANY
                }
            },
            inputs: || with_edges(range(-PI, PI, 96)),
        },
        FloatBuiltin {
            name: "tan",
            expr: "tan(x)",
            componentwise: true,
            exact: |x, _, _| x.tan(),
            // Inherited from sin(x) / cos(x): (e_s + |tan| e_c) / |cos|
            // with e = 2^-11, plus the division's 2.5 ULP.
            bound: |x, _, _, t| {
                if x.abs() <= std::f64::consts::PI {
                    p2(-11) * (1.0 + t.abs()) / x.cos().abs() + 2.5 * ulp(t)
                } else {
                    ANY
                }
            },
            inputs: || with_edges(range(-1.3, 1.3, 64)),
        },
        FloatBuiltin {
            name: "asin",
            expr: "asin(x)",
            componentwise: true,
            exact: |x, _, _| x.asin(),
            // The worse of 6.81e-5 absolute and the atan2 inheritance
            // (4096 ULP of the result).
            bound: |x, _, _, r| {
                if x.abs() <= 1.0 {
                    6.81e-5f64.max(4096.0 * ulp(r))
                } else {
                    ANY
                }
            },
            inputs: || with_edges(range(-1.0, 1.0, 64)),
        },
        FloatBuiltin {
            name: "acos",
            expr: "acos(x)",
            componentwise: true,
            exact: |x, _, _| x.acos(),
            bound: |x, _, _, r| {
                if x.abs() <= 1.0 {
                    6.77e-5f64.max(4096.0 * ulp(r))
                } else {
                    ANY
                }
            },
            inputs: || with_edges(range(-1.0, 1.0, 64)),
        },
        FloatBuiltin {
            name: "atan",
            expr: "atan(x)",
            componentwise: true,
            exact: |x, _, _| x.atan(),
            bound: |x, _, _, r| if x.is_finite() { 4096.0 * ulp(r) } else { ANY },
            inputs: || with_edges(range(-20.0, 20.0, 64)),
        },
        FloatBuiltin {
            name: "atan2",
            expr: "atan2(x, y)",
            componentwise: true,
            exact: |y, x, _| y.atan2(x),
            // 4096 ULP for |x| in [2^-126, 2^126] and y finite and normal.
            bound: |y, x, _, r| {
                let normal = |v: f64| v.abs() >= p2(-126) && v.abs() <= p2(126);
                if normal(x) && normal(y) {
                    4096.0 * ulp(r)
                } else {
                    ANY
                }
            },
            inputs: || {
                let v = [-3.0, -1.0, -0.25, 0.5, 1.0, 2.0, 7.5, -100.0];
                pairs(&v, &v)
            },
        },
        FloatBuiltin {
            name: "sinh",
            expr: "sinh(x)",
            componentwise: true,
            exact: |x, _, _| x.sinh(),
            // Inherited from (exp(x) - exp(-x)) * 0.5: both exps' bounds,
            // the subtraction and the halving.
            bound: |x, _, _, r| {
                let e = x.abs().exp();
                if e > f32::MAX as f64 {
                    ANY
                } else {
                    0.5 * (3.0 + 2.0 * x.abs()) * (ulp(e) + ulp(1.0 / e)) + ulp(r)
                }
            },
            inputs: || with_edges(range(-10.0, 10.0, 64)),
        },
        FloatBuiltin {
            name: "cosh",
            expr: "cosh(x)",
            componentwise: true,
            exact: |x, _, _| x.cosh(),
            bound: |x, _, _, r| {
                let e = x.abs().exp();
                if e > f32::MAX as f64 {
                    ANY
                } else {
                    0.5 * (3.0 + 2.0 * x.abs()) * (ulp(e) + ulp(1.0 / e)) + ulp(r)
                }
            },
            inputs: || with_edges(range(-10.0, 10.0, 64)),
        },
        FloatBuiltin {
            name: "tanh",
            expr: "tanh(x)",
            componentwise: true,
            exact: |x, _, _| x.tanh(),
            // The worse of 1e-5 absolute and sinh/cosh (smaller on this
            // range).
            bound: |x, _, _, _| if x.is_finite() { 1.0e-5 } else { ANY },
            inputs: || with_edges(range(-10.0, 10.0, 64)),
        },
        FloatBuiltin {
            name: "asinh",
            expr: "asinh(x)",
            componentwise: true,
            exact: |x, _, _| x.asinh(),
            // Inherited from log(x + sqrt(x*x + 1)), x >= 0 (no
            // cancellation): the argument is >= 1 and good to 8 ULP
            // relative, which log turns into 8 * 2^-23 absolute, plus
            // log's own bound.
            bound: |x, _, _, r| {
                if (0.0..=1.0e4).contains(&x) {
                    let t = x + (x * x + 1.0).sqrt();
                    log_bound(t, r) + 8.0 * p2(-23)
                } else {
                    ANY
                }
            },
            inputs: || xs(range(0.0, 10.0, 64)),
        },
        FloatBuiltin {
            name: "acosh",
            expr: "acosh(x)",
            componentwise: true,
            exact: |x, _, _| x.acosh(),
            // Inherited from log(x + sqrt(x*x - 1)), x >= 1.5 (away from
            // the cancellation at 1): the argument good to 16 ULP.
            bound: |x, _, _, r| {
                if (1.5..=1.0e4).contains(&x) {
                    let t = x + (x * x - 1.0).sqrt();
                    log_bound(t, r) + 16.0 * p2(-23)
                } else {
                    ANY
                }
            },
            inputs: || xs(range(1.5, 10.0, 64)),
        },
        FloatBuiltin {
            name: "atanh",
            expr: "atanh(x)",
            componentwise: true,
            exact: |x, _, _| x.atanh(),
            // Inherited from log((1 + x) / (1 - x)) * 0.5: the quotient
            // good to 5 ULP relative on [-0.9, 0.9].
            bound: |x, _, _, r| {
                if x.abs() <= 0.9 {
                    let q = (1.0 + x) / (1.0 - x);
                    0.5 * (log_bound(q, 2.0 * r) + 5.0 * p2(-23)) + ulp(r)
                } else {
                    ANY
                }
            },
            inputs: || xs(range(-0.9, 0.9, 64)),
        },
        FloatBuiltin {
            name: "exp",
            expr: "exp(x)",
            componentwise: true,
            exact: |x, _, _| x.exp(),
            bound: |x, _, _, r| exp_bound(x, r),
            inputs: || with_edges(range(-80.0, 80.0, 64)),
        },
        FloatBuiltin {
            name: "exp2",
            expr: "exp2(x)",
            componentwise: true,
            exact: |x, _, _| x.exp2(),
            bound: |x, _, _, r| exp_bound(x, r),
            inputs: || with_edges(range(-120.0, 120.0, 64)),
        },
        FloatBuiltin {
            name: "log",
            expr: "log(x)",
            componentwise: true,
            exact: |x, _, _| x.ln(),
            bound: |x, _, _, r| log_bound(x, r),
            inputs: || {
                let mut v = range(0.25, 4.0, 48);
                v.extend([1.0e-30, 3.0e-10, 1.0e10, 3.0e37]);
                with_edges(v)
            },
        },
        FloatBuiltin {
            name: "log2",
            expr: "log2(x)",
            componentwise: true,
            exact: |x, _, _| x.log2(),
            bound: |x, _, _, r| log_bound(x, r),
            inputs: || {
                let mut v = range(0.25, 4.0, 48);
                v.extend([1.0e-30, 3.0e-10, 1.0e10, 3.0e37]);
                with_edges(v)
            },
        },
        FloatBuiltin {
            name: "pow",
            expr: "pow(x, y)",
            componentwise: true,
            exact: |x, y, _| x.powf(y),
            // Inherited from exp2(y * log2(x)): log2's error times |y|,
            // the product's rounding, then exp2's bound; an error e in
            // the exponent moves the result by r * ln 2 * e.
            bound: |x, y, _, r| {
                if x <= 0.0 || !r.is_finite() || r > f32::MAX as f64 {
                    return ANY;
                }
                let l = x.log2();
                let p = y * l;
                let e_log = log_bound(x, l);
                let e_p = y.abs() * e_log + ulp(p);
                exp_bound(p, r) + r * std::f64::consts::LN_2 * e_p
            },
            inputs: || {
                pairs(
                    &[0.5, 0.9, 1.0, 1.7, 2.0, 3.3, 8.0],
                    &[-3.0, -1.5, -0.5, 0.0, 0.5, 1.0, 2.0, 2.5, 3.0],
                )
            },
        },
        FloatBuiltin {
            name: "sqrt",
            expr: "sqrt(x)",
            componentwise: true,
            exact: |x, _, _| x.sqrt(),
            // Inherited from 1 / inverseSqrt(x): 2 ULP then 2.5 ULP.
            bound: |x, _, _, r| {
                if x.is_finite() && x >= f32::MIN_POSITIVE as f64 {
                    5.0 * ulp(r)
                } else {
                    ANY
                }
            },
            inputs: || with_edges(range(0.0, 100.0, 64)),
        },
        FloatBuiltin {
            name: "inverseSqrt",
            expr: "inverseSqrt(x)",
            componentwise: true,
            exact: |x, _, _| 1.0 / x.sqrt(),
            bound: |x, _, _, r| {
                if x.is_finite() && x >= f32::MIN_POSITIVE as f64 {
                    2.0 * ulp(r)
                } else {
                    ANY
                }
            },
            inputs: || with_edges(range(0.01, 100.0, 64)),
        },
        FloatBuiltin {
            name: "fract",
            expr: "fract(x)",
            componentwise: true,
            exact: |x, _, _| x - x.floor(),
            // Inherited from x - floor(x): one rounding.
            bound: |x, _, _, r| if x.is_finite() { ulp(r) } else { ANY },
            inputs: || with_edges(range(-10.0, 10.0, 64)),
        },
        FloatBuiltin {
            name: "degrees",
            expr: "degrees(x)",
            componentwise: true,
            exact: |x, _, _| x.to_degrees(),
            // x * 57.29...: the constant's rounding and the product's.
            bound: |x, _, _, r| if x.is_finite() { 1.5 * ulp(r) } else { ANY },
            inputs: || with_edges(range(-7.0, 7.0, 64)),
        },
        FloatBuiltin {
            name: "radians",
            expr: "radians(x)",
            componentwise: true,
            exact: |x, _, _| x.to_radians(),
            bound: |x, _, _, r| if x.is_finite() { 1.5 * ulp(r) } else { ANY },
            inputs: || with_edges(range(-720.0, 720.0, 64)),
        },
        FloatBuiltin {
            name: "min",
            expr: "min(x, y)",
            componentwise: true,
            exact: |x, y, _| x.min(y),
            bound: |x, y, _, _| {
                if x.is_finite() && y.is_finite() {
                    0.0
                } else {
                    ANY
                }
            },
            inputs: || {
                let v = [-2.0, -0.5, -0.0, 0.0, 0.25, 1.0, 3.0e38, -3.0e38];
                pairs(&v, &v)
            },
        },
        FloatBuiltin {
            name: "max",
            expr: "max(x, y)",
            componentwise: true,
            exact: |x, y, _| x.max(y),
            bound: |x, y, _, _| {
                if x.is_finite() && y.is_finite() {
                    0.0
                } else {
                    ANY
                }
            },
            inputs: || {
                let v = [-2.0, -0.5, -0.0, 0.0, 0.25, 1.0, 3.0e38, -3.0e38];
                pairs(&v, &v)
            },
        },
        FloatBuiltin {
            name: "clamp",
            expr: "clamp(x, y, z)",
            componentwise: true,
            exact: |x, lo, hi| x.max(lo).min(hi),
            bound: |_, _, _, _| 0.0,
            // low <= high (otherwise the two allowed results differ).
            inputs: || {
                triples(48, -2.0, 2.0, 1)
                    .into_iter()
                    .map(|[x, a, b]| [x, a.min(b), a.max(b)])
                    .collect()
            },
        },
        FloatBuiltin {
            name: "step",
            expr: "step(x, y)",
            componentwise: true,
            exact: |edge, x, _| if edge <= x { 1.0 } else { 0.0 },
            bound: |_, _, _, _| 0.0,
            inputs: || {
                let v = [-1.0, -0.0, 0.0, 0.5, 0.5000001, 2.0];
                pairs(&v, &v)
            },
        },
        FloatBuiltin {
            name: "fma",
            expr: "fma(x, y, z)",
            componentwise: true,
            exact: |x, y, z| x.mul_add(y, z),
            // Inherited from x * y + z, two roundings allowed.
            bound: |x, y, _, r| ulp(x * y) + ulp(r),
            inputs: || triples(48, -4.0, 4.0, 2),
        },
        FloatBuiltin {
            name: "mix",
            expr: "mix(x, y, z)",
            componentwise: true,
            exact: |x, y, t| x * (1.0 - t) + y * t,
            // Inherited from x * (1 - t) + y * t (or x + (y - x) * t): a
            // few roundings of terms no larger than max(|x|, |y|).
            bound: |x, y, _, r| 4.0 * ulp(x.abs().max(y.abs())) + ulp(r),
            inputs: || {
                triples(48, -3.0, 3.0, 3)
                    .into_iter()
                    .map(|[x, y, t]| [x, y, (t + 3.0) / 6.0])
                    .collect()
            },
        },
        FloatBuiltin {
            name: "smoothstep",
            expr: "smoothstep(y, z, x)",
            componentwise: true,
            exact: |x, e0, e1| {
                let t = ((x - e0) / (e1 - e0)).clamp(0.0, 1.0);
                t * t * (3.0 - 2.0 * t)
            },
            // Inherited: t from a subtraction and a 2.5 ULP division
            // (relative error about 4.5 * 2^-24 of t, times the
            // polynomial's slope <= 1.5), then four roundings of values
            // <= 3: 16 * 2^-24 covers it on [0, 1].
            bound: |_, e0, e1, _| if e1 > e0 { 16.0 * p2(-24) } else { ANY },
            inputs: || {
                triples(48, -1.0, 2.0, 4)
                    .into_iter()
                    .map(|[x, a, b]| [x, a.min(b) - 0.25, a.max(b) + 0.25])
                    .collect()
            },
        },
        FloatBuiltin {
            name: "length",
            expr: "length(vec3<f32>(x, y, z))",
            componentwise: false,
            exact: |x, y, z| (x * x + y * y + z * z).sqrt(),
            // Inherited from sqrt(dot(v, v)): the dot product good to 3
            // roundings of its sum, then sqrt's 5 ULP.
            bound: |_, _, _, r| 7.0 * ulp(r),
            inputs: || triples(48, -5.0, 5.0, 5),
        },
        FloatBuiltin {
            name: "distance",
            expr: "distance(vec3<f32>(x, y, z), vec3<f32>(y, z, x))",
            componentwise: false,
            exact: |x, y, z| ((x - y).powi(2) + (y - z).powi(2) + (z - x).powi(2)).sqrt(),
            // Inherited from length(a - b): the subtractions' roundings
            // and length's bound.
            bound: |x, y, z, r| 7.0 * ulp(r) + ulp(x.abs().max(y.abs()).max(z.abs())),
            inputs: || triples(48, -5.0, 5.0, 6),
        },
        FloatBuiltin {
            name: "dot",
            expr: "dot(vec4<f32>(x, y, z, 1.0), vec4<f32>(z, x, y, -0.5))",
            componentwise: false,
            exact: |x, y, z| z * x + x * y + y * z - 0.5,
            // Inherited from the sum of products in any order: each
            // product and partial sum rounded once.
            bound: |x, y, z, _| 4.0 * ulp((z * x).abs() + (x * y).abs() + (y * z).abs() + 0.5),
            inputs: || triples(48, -5.0, 5.0, 7),
        },
        FloatBuiltin {
            name: "cross",
            expr: "cross(vec3<f32>(x, y, z), vec3<f32>(y, z, x)).y",
            componentwise: false,
            exact: |x, y, z| z * y - x * x,
            // Inherited from a[i] * b[j] - a[j] * b[i].
            bound: |x, y, z, r| ulp((z * y).abs().max(x * x)) * 2.0 + ulp(r),
            inputs: || triples(48, -5.0, 5.0, 8),
        },
        FloatBuiltin {
            name: "normalize",
            expr: "normalize(vec3<f32>(x, y, z)).x",
            componentwise: false,
            exact: |x, y, z| x / (x * x + y * y + z * z).sqrt(),
            // Inherited from v / length(v): length's 7 ULP relative and
            // the division's 2.5 ULP.
            bound: |_, _, _, r| 10.0 * ulp(r) + p2(-24),
            inputs: || triples(48, 0.5, 5.0, 9),
        },
        FloatBuiltin {
            name: "quantizeToF16",
            expr: "quantizeToF16(x)",
            componentwise: true,
            exact: |x, _, _| {
                if x.abs() > 65504.0 {
                    return f64::INFINITY;
                }
                let q = f16_quantum(x);
                (x / q).round_ties_even() * q
            },
            // Correctly rounded to f16: either neighbour (one f16 ULP).
            bound: |x, _, _, _| {
                if x.abs() <= 65504.0 {
                    f16_quantum(x)
                } else {
                    ANY
                }
            },
            inputs: || {
                xs(range(-70000.0, 70000.0, 33)
                    .into_iter()
                    .chain(range(-2.0, 2.0, 31))
                    .collect())
            },
        },
    ]
}

/// Where a case's inputs come from.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Source {
    /// WGSL literals in the expression: naga evaluates them when it
    /// creates the module (on both sides).
    Const,
    /// A uniform buffer of `vec4<f32>`s (vectors of four inputs; scalars
    /// for non-componentwise builtins).
    UniformVec4,
    /// A storage buffer, read as scalars.
    StorageScalar,
    /// A storage buffer of `vec4<f32>`s.
    StorageVec4,
}

impl Source {
    /// The source's part of a case name.
    pub fn label(self) -> &'static str {
        match self {
            Source::Const => "const",
            Source::UniformVec4 => "uniform-vec4",
            Source::StorageScalar => "storage-scalar",
            Source::StorageVec4 => "storage-vec4",
        }
    }
}

/// `expr` with each one-letter variable `(name, text)` replaced where it
/// stands alone (not inside an identifier, not a member after `.`).
fn substitute(expr: &str, vars: &[(char, String)]) -> String {
    let chars: Vec<char> = expr.chars().collect();
    let ident = |c: char| c.is_ascii_alphanumeric() || c == '_';
    let mut out = String::new();
    for (i, &c) in chars.iter().enumerate() {
        let before = i.checked_sub(1).map(|j| chars[j]);
        let after = chars.get(i + 1).copied();
        let alone = !before.is_some_and(|b| ident(b) || b == '.') && !after.is_some_and(ident);
        match vars.iter().find(|v| v.0 == c) {
            Some((_, text)) if alone => out.push_str(text),
            _ => out.push(c),
        }
    }
    out
}

/// A WGSL f32 literal (`-0.0` keeps its sign; finite values only).
fn literal(x: f32) -> String {
    let s = format!("{x:?}");
    let s = if s.contains(['.', 'e']) {
        s
    } else {
        format!("{s}.0")
    };
    format!("f32({s})")
}

/// A compute case: a kernel, its buffers (the output at `out`), the
/// dispatch, and per output element the allowed difference (absolute;
/// `0` exact, `INFINITY` anything) and its description.
pub struct ComputeCase {
    /// Unique within its family.
    pub name: String,
    /// The kernel (WGSL, entry point `main`).
    pub source: String,
    /// Every buffer with its initial contents.
    pub buffers: Vec<BufferSpec>,
    /// The index in `buffers` of the buffer compared.
    pub out: usize,
    /// Workgroups dispatched.
    pub dispatch: [u32; 3],
    /// Per f32 output element: allowed |wgsim - lavapipe|. Empty: the
    /// output is integers, compared bit-exactly.
    pub allowed: Vec<f64>,
    /// Per f32 output element, the exact (f64) result where each side
    /// must also lie within half of `allowed` (WGSL's bound) of it; NaN
    /// where only the two sides are compared.
    pub exact: Vec<f64>,
    /// What the output elements are (one per element for float cases;
    /// for integer cases, one per equal share of the elements).
    pub labels: Vec<String>,
}

/// The case of `b` with inputs from `source`, or `None` where the
/// source does not apply (vectors of a non-componentwise builtin,
/// constants whose evaluation is not finite).
pub fn builtin_case(b: &FloatBuiltin, source: Source) -> Option<ComputeCase> {
    let mut inputs = (b.inputs)();
    let vec = matches!(source, Source::UniformVec4 | Source::StorageVec4);
    if vec && !b.componentwise {
        return None;
    }
    if source == Source::Const {
        // A constant expression with an infinite or NaN input or result
        // is a shader-creation error in WGSL.
        inputs.retain(|&[x, y, z]| {
            let r = (b.exact)(x as f64, y as f64, z as f64);
            [x, y, z].iter().all(|v| v.is_finite()) && r.is_finite() && r.abs() < f32::MAX as f64
        });
    }
    while vec && !inputs.len().is_multiple_of(4) {
        inputs.push(inputs[0]);
    }
    let n = inputs.len();
    let mut allowed = Vec::with_capacity(n);
    let mut exacts = Vec::with_capacity(n);
    let mut labels = Vec::with_capacity(n);
    for &[x, y, z] in &inputs {
        let (x, y, z) = (x as f64, y as f64, z as f64);
        let exact = (b.exact)(x, y, z);
        // Overflowing results are undefined at run time.
        let bound = if exact.is_finite() && exact.abs() <= f32::MAX as f64 {
            (b.bound)(x, y, z, exact)
        } else {
            ANY
        };
        // Subnormal results may be flushed to zero on either side.
        let flush = if exact.abs() < f32::MIN_POSITIVE as f64 {
            f32::MIN_POSITIVE as f64
        } else {
            0.0
        };
        allowed.push(2.0 * (bound + flush));
        exacts.push(exact);
        labels.push(format!("{}({x:e}, {y:e}, {z:e}) exact {exact:e}", b.name));
    }
    let header = "@group(0) @binding(1) var<storage, read_write> out: array<f32>;\n";
    let (source_text, buffers) = match source {
        Source::Const => {
            let mut s = format!("{header}\n@compute @workgroup_size(1)\nfn main() {{\n");
            for (i, &[x, y, z]) in inputs.iter().enumerate() {
                let e = substitute(
                    b.expr,
                    &[('x', literal(x)), ('y', literal(y)), ('z', literal(z))],
                );
                let _ = writeln!(s, "    out[{i}] = {e};");
            }
            s.push_str("}\n");
            (s, Vec::new())
        }
        Source::StorageScalar => {
            let s = format!(
                "struct In {{ x: f32, y: f32, z: f32 }}\n\
                 @group(0) @binding(0) var<storage, read> xs: array<In>;\n{header}\n\
                 @compute @workgroup_size(64)\nfn main(@builtin(global_invocation_id) id: vec3<u32>) {{\n    \
                 let i = id.x;\n    if i >= arrayLength(&xs) {{ return; }}\n    \
                 let x = xs[i].x;\n    let y = xs[i].y;\n    let z = xs[i].z;\n    \
                 out[i] = {};\n}}\n",
                b.expr
            );
            let data: Vec<u8> = inputs
                .iter()
                .flat_map(|v| v.iter().flat_map(|c| c.to_le_bytes()))
                .collect();
            (s, vec![(0, 0, data, BufferKind::ReadOnly)])
        }
        Source::UniformVec4 | Source::StorageVec4 => {
            let m = n / 4;
            let decl = if source == Source::UniformVec4 {
                format!("struct In {{ x: array<vec4<f32>, {m}>, y: array<vec4<f32>, {m}>, z: array<vec4<f32>, {m}> }}\n@group(0) @binding(0) var<uniform> xs: In;\n")
            } else {
                format!("struct In {{ x: array<vec4<f32>, {m}>, y: array<vec4<f32>, {m}>, z: array<vec4<f32>, {m}> }}\n@group(0) @binding(0) var<storage, read> xs: In;\n")
            };
            let s = format!(
                "{decl}@group(0) @binding(1) var<storage, read_write> out: array<vec4<f32>>;\n\n\
                 @compute @workgroup_size(16)\nfn main(@builtin(global_invocation_id) id: vec3<u32>) {{\n    \
                 let i = id.x;\n    if i >= {m}u {{ return; }}\n    \
                 let x = xs.x[i];\n    let y = xs.y[i];\n    let z = xs.z[i];\n    \
                 out[i] = {};\n}}\n",
                b.expr
            );
            let mut data = Vec::new();
            for c in 0..3 {
                for v in &inputs {
                    data.extend(v[c].to_le_bytes());
                }
            }
            let kind = if source == Source::UniformVec4 {
                BufferKind::Uniform
            } else {
                BufferKind::ReadOnly
            };
            (s, vec![(0, 0, data, kind)])
        }
    };
    let mut buffers = buffers;
    buffers.push((0, 1, vec![0; n * 4], BufferKind::Storage));
    let groups = match source {
        Source::Const => 1,
        Source::StorageScalar => n.div_ceil(64) as u32,
        _ => (n / 4).div_ceil(16) as u32,
    };
    Some(ComputeCase {
        name: format!("{}-{}", b.name, source.label()),
        source: source_text,
        out: buffers.len() - 1,
        buffers,
        dispatch: [groups, 1, 1],
        allowed,
        exact: exacts,
        labels,
    })
}

/// Integer vector semantics: wrapping arithmetic, division and remainder
/// by zero and of `MIN / -1`, shifts by counts past the width, bit
/// operations, and conversions from f32 (clamping, truncation), on
/// `vec4<i32>` / `vec4<u32>` read from a uniform buffer and from
/// constants.
pub fn integer_cases() -> Vec<ComputeCase> {
    let a: [i32; 16] = [
        0,
        1,
        -1,
        7,
        -7,
        i32::MAX,
        i32::MIN,
        i32::MIN + 1,
        0x5555_5555,
        -0x2aaa_aaab,
        65535,
        -65536,
        31,
        32,
        33,
        100,
    ];
    let b: [i32; 16] = [0, -1, 0, 3, -3, -1, -1, 2, 31, 33, 0, 16, -32, 64, 1, -100];
    let f: [f32; 16] = [
        0.0,
        -0.0,
        1.5,
        -1.5,
        2.5e9,
        -2.5e9,
        5.0e9,
        1.0e20,
        -1.0e20,
        0.999,
        -0.999,
        16777217.0,
        2147483520.0,
        4294967040.0,
        -2147483648.0,
        123.75,
    ];
    let ops = [
        "a + b",
        "a - b",
        "a * b",
        "a / b",
        "a % b",
        "a & b",
        "a | b",
        "a ^ b",
        "~a",
        "-a",
        "a << vec4<u32>(b)",
        "a >> vec4<u32>(b)",
        "bitcast<vec4<i32>>(vec4<u32>(a) >> vec4<u32>(b))",
        "bitcast<vec4<i32>>(vec4<u32>(a) / max(vec4<u32>(b), vec4<u32>(0u)))",
        "bitcast<vec4<i32>>(vec4<u32>(a) % vec4<u32>(b))",
        "countOneBits(a)",
        "reverseBits(a)",
        "firstLeadingBit(a)",
        "firstTrailingBit(a)",
        "countLeadingZeros(a)",
        "extractBits(a, 3u, 9u)",
        "insertBits(a, b, 5u, 11u)",
        "abs(a)",
        "min(a, b)",
        "max(a, b)",
        "clamp(a, min(b, vec4<i32>(0)), max(b, vec4<i32>(0)))",
        "vec4<i32>(f)",
        "bitcast<vec4<i32>>(vec4<u32>(f))",
        "vec4<i32>(vec4<f32>(a))",
        "bitcast<vec4<i32>>(vec4<f32>(vec4<u32>(a)))",
        "dot(a, b) + vec4<i32>(0)",
    ];
    let words = |v: &[i32]| -> Vec<u8> { v.iter().flat_map(|x| x.to_le_bytes()).collect() };
    let mut cases = Vec::new();
    // Uniform: a, b, f as arrays of four vec4s.
    {
        let mut s = String::from(
            "struct In { a: array<vec4<i32>, 4>, b: array<vec4<i32>, 4>, f: array<vec4<f32>, 4> }\n\
             @group(0) @binding(0) var<uniform> u: In;\n\
             @group(0) @binding(1) var<storage, read_write> out: array<vec4<i32>>;\n\n\
             @compute @workgroup_size(4)\nfn main(@builtin(local_invocation_index) i: u32) {\n    \
             let a = u.a[i];\n    let b = u.b[i];\n    let f = u.f[i];\n",
        );
        for (k, op) in ops.iter().enumerate() {
            let _ = writeln!(s, "    out[{k}u * 4u + i] = {op};");
        }
        s.push_str("}\n");
        let mut data = words(&a);
        data.extend(words(&b));
        data.extend(f.iter().flat_map(|x| x.to_le_bytes()));
        cases.push(ComputeCase {
            name: "integer-vec4-uniform".into(),
            source: s,
            buffers: vec![
                (0, 0, data, BufferKind::Uniform),
                (0, 1, vec![0; ops.len() * 64], BufferKind::Storage),
            ],
            out: 1,
            dispatch: [1, 1, 1],
            allowed: Vec::new(),
            exact: Vec::new(),
            labels: ops.iter().map(|o| o.to_string()).collect(),
        });
    }
    // Constants: the same operators on literal vectors, where a
    // constant expression is valid (no division by zero, no overflow,
    // no out-of-range conversion: those are shader-creation errors).
    {
        let mut s = String::from(
            "@group(0) @binding(1) var<storage, read_write> out: array<vec4<i32>>;\n\n\
             @compute @workgroup_size(1)\nfn main() {\n",
        );
        let vec = |v: &[i32]| {
            let parts: Vec<String> = v.iter().map(|x| format!("i32({x})")).collect();
            format!("vec4<i32>({})", parts.join(", "))
        };
        let ca = vec(&[7, -7, 12345, -100000]);
        let cb = vec(&[3, -3, 31, 7]);
        let const_ops = [
            "a + b",
            "a - b",
            "a * b",
            "a / b",
            "a % b",
            "a & b",
            "a | b",
            "a ^ b",
            "~a",
            "-a",
            "countOneBits(a)",
            "reverseBits(a)",
            "firstLeadingBit(a)",
            "firstTrailingBit(a)",
            "countLeadingZeros(a)",
            "extractBits(a, 3u, 9u)",
            "insertBits(a, b, 5u, 11u)",
            "abs(a)",
            "min(a, b)",
            "max(a, b)",
            "a << vec4<u32>(2u, 3u, 4u, 5u)",
            "a >> vec4<u32>(1u, 2u, 3u, 4u)",
            "vec4<i32>(vec4<f32>(1.5, -1.5, 1e9, -2.5e9))",
            "vec4<i32>(vec4<u32>(4000000000u, 1u, 2u, 3u))",
        ];
        for (k, op) in const_ops.iter().enumerate() {
            let e = substitute(op, &[('a', ca.clone()), ('b', cb.clone())]);
            let _ = writeln!(s, "    out[{k}] = {e};");
        }
        s.push_str("}\n");
        cases.push(ComputeCase {
            name: "integer-vec4-const".into(),
            source: s,
            buffers: vec![(0, 1, vec![0; const_ops.len() * 16], BufferKind::Storage)],
            out: 0,
            dispatch: [1, 1, 1],
            allowed: Vec::new(),
            exact: Vec::new(),
            labels: const_ops.iter().map(|o| o.to_string()).collect(),
        });
    }
    cases.push(atomics_case());
    cases
}

/// Atomics and barriers: 4 workgroups of 64 invocations apply every
/// atomic read-modify-write to shared storage counters and to workgroup
/// counters (published after a barrier), so that the final values do not
/// depend on the order in which invocations run: add, sub, max, min, and,
/// or, xor, a compare-exchange loop (each invocation retries until its
/// increment lands) and exchange of a value every invocation agrees on.
fn atomics_case() -> ComputeCase {
    let source = "\
struct Counters {
    add: atomic<u32>,
    sub: atomic<i32>,
    max_u: atomic<u32>,
    min_i: atomic<i32>,
    and_bits: atomic<u32>,
    or_bits: atomic<u32>,
    xor_bits: atomic<u32>,
    cas: atomic<u32>,
    exchanged: atomic<u32>,
    // Per workgroup: its sum and maximum, published after a barrier.
    groups: array<u32, 8>,
}

@group(0) @binding(0) var<storage, read_write> counters: Counters;

var<workgroup> local_sum: atomic<u32>;
var<workgroup> local_max: atomic<i32>;

@compute @workgroup_size(64)
fn main(@builtin(global_invocation_id) gid: vec3<u32>,
        @builtin(local_invocation_index) li: u32,
        @builtin(workgroup_id) wg: vec3<u32>) {
    let i = gid.x;
    let h = i * 2654435761u;
    atomicAdd(&counters.add, h >> 20u);
    atomicSub(&counters.sub, i32(i) * 3 - 100);
    atomicMax(&counters.max_u, h);
    atomicMin(&counters.min_i, i32(h));
    atomicAnd(&counters.and_bits, ~(1u << (i % 32u)) | (h & 0xff000000u));
    atomicOr(&counters.or_bits, 1u << (i % 29u));
    atomicXor(&counters.xor_bits, h);
    loop {
        let old = atomicLoad(&counters.cas);
        let r = atomicCompareExchangeWeak(&counters.cas, old, old + i + 1u);
        if r.exchanged {
            break;
        }
    }
    atomicExchange(&counters.exchanged, 0xabcdu);
    atomicAdd(&local_sum, li * li);
    atomicMax(&local_max, i32(h % 1000u) - 500);
    workgroupBarrier();
    if li == 0u {
        counters.groups[wg.x * 2u] = atomicLoad(&local_sum);
        counters.groups[wg.x * 2u + 1u] = bitcast<u32>(atomicLoad(&local_max));
    }
}
";
    let mut init = Vec::new();
    for word in [0u32, 0, 0, 0x7fff_ffff, 0xffff_ffff, 0, 0x1234_5678, 7, 0] {
        init.extend(word.to_le_bytes());
    }
    init.extend([0; 8 * 4]);
    ComputeCase {
        name: "atomics-and-barriers".into(),
        source: source.to_string(),
        buffers: vec![(0, 0, init, BufferKind::Storage)],
        out: 0,
        dispatch: [4, 1, 1],
        allowed: Vec::new(),
        exact: Vec::new(),
        labels: vec!["add, sub, max, min, and, or, xor, compare-exchange, exchange".into()],
    }
}

/// Run a case on both sides and classify it.
pub fn run_case(
    lavapipe: &Lavapipe,
    family: &'static str,
    case: &ComputeCase,
) -> Result<CaseResult, String> {
    let module = wgsim_compiler::ShaderModule::parse(&case.name, &case.source)
        .map_err(|d| format!("{}: {d}\n{}", case.name, case.source))?;
    let program =
        wgsim_compiler::compile(&module, None, &wgsim_compiler::CompileOptions::default())
            .map_err(|d| format!("{}: {d}", case.name))?;
    let mut ours = crate::wgsim_buffers(&case.buffers);
    dispatch(
        &program,
        &mut ours,
        case.dispatch,
        &ComputeOptions::default(),
    )
    .map_err(|e| format!("{}: wgsim: {e}", case.name))?;
    let theirs = lavapipe
        .run_compute(&case.source, &program.entry, &case.buffers, case.dispatch)
        .map_err(|e| format!("{}: lavapipe: {e}", case.name))?;
    let (a, b) = (&ours[case.out].data, &theirs[case.out]);
    let word = |d: &[u8], i: usize| u32::from_le_bytes(d[i * 4..i * 4 + 4].try_into().unwrap());
    let n = a.len().min(b.len()) / 4;
    let (mut differing, mut beyond) = (0usize, Vec::new());
    let mut max_ulp = 0u64;
    for i in 0..n {
        let (x, y) = (word(a, i), word(b, i));
        // Each side against WGSL's bound around the exact value (so
        // constants, which both sides read from naga, are judged too).
        if let (Some(&exact), Some(&allowed)) = (case.exact.get(i), case.allowed.get(i)) {
            if exact.is_finite() && allowed.is_finite() {
                for (side, bits) in [("wgsim", x), ("lavapipe", y)] {
                    let got = f32::from_bits(bits) as f64;
                    // NaN (got from an allowed-finite input) is out too.
                    let within = (got - exact).abs() <= allowed / 2.0;
                    if !within {
                        beyond.push(format!(
                            "element {i} ({}): {side} {got:e} is out of WGSL's bound {:e}",
                            case.labels[i],
                            allowed / 2.0
                        ));
                    }
                }
            }
        }
        if x == y {
            continue;
        }
        if case.allowed.is_empty() {
            differing += 1;
            if beyond.len() < 4 {
                let per = n / case.labels.len().max(1);
                let label = &case.labels[(i / per.max(1)).min(case.labels.len() - 1)];
                beyond.push(format!(
                    "element {i} (`{label}`): wgsim {}, lavapipe {}",
                    x as i32, y as i32
                ));
            } else {
                beyond.push(String::new());
            }
            continue;
        }
        let (fx, fy) = (f32::from_bits(x), f32::from_bits(y));
        if fx.is_nan() && fy.is_nan() || fx == fy {
            continue;
        }
        differing += 1;
        let d = crate::ulp_distance(fx, fy);
        if d != u64::MAX {
            max_ulp = max_ulp.max(d);
        }
        // Output element i is input i (scalars, and vec4 component i % 4
        // of vector i / 4, which holds inputs 4(i / 4) .. 4(i / 4) + 3).
        let k = i.min(case.allowed.len() - 1);
        // No bound (undefined accuracy): any pair, NaN included.
        let ok = case.allowed[k].is_infinite() || (fx as f64 - fy as f64).abs() <= case.allowed[k];
        if !ok {
            beyond.push(format!(
                "element {i} ({}): wgsim {fx:e}, lavapipe {fy:e}, allowed {:e}",
                case.labels[k], case.allowed[k]
            ));
        }
    }
    if a.len() != b.len() {
        beyond.push(format!("{} bytes vs {}", a.len(), b.len()));
    }
    let detail = format!("{n} elements, {differing} differ, max {max_ulp} ULP apart");
    let outcome = if !beyond.is_empty() {
        let shown: Vec<&String> = beyond.iter().filter(|s| !s.is_empty()).take(4).collect();
        Outcome::Beyond(format!(
            "{} elements beyond tolerance: {}",
            beyond.len(),
            shown
                .iter()
                .map(|s| s.as_str())
                .collect::<Vec<_>>()
                .join("; ")
        ))
    } else if differing == 0 {
        Outcome::Exact
    } else {
        Outcome::WithinTolerance
    };
    Ok(CaseResult {
        family,
        case: case.name.clone(),
        outcome,
        detail,
    })
}

/// A compute family: a name, what it covers, its tolerance and cases.
pub struct ComputeFamily {
    /// The family's name (the table's first column).
    pub name: &'static str,
    /// What its cases cover, one line.
    pub covers: &'static str,
    /// Its tolerance in short (justified in the module documentation).
    pub tolerance: &'static str,
    pub cases: Vec<ComputeCase>,
}

/// Every compute family.
pub fn families() -> Vec<ComputeFamily> {
    let builtins = float_builtins();
    let mut float = Vec::new();
    for b in &builtins {
        for source in [
            Source::Const,
            Source::UniformVec4,
            Source::StorageScalar,
            Source::StorageVec4,
        ] {
            float.extend(builtin_case(b, source));
        }
    }
    vec![
        ComputeFamily {
            name: "float-builtins",
            covers: "36 float builtins over dense ranges and edge values (±0, subnormals, ±MAX, ±Inf, NaN where WGSL defines the result), inputs from constants (naga-evaluated), uniform vec4s, storage scalars and storage vec4s",
            tolerance: "per element, twice WGSL's bound at that input (ULP, absolute, or inherited through the formula); none where WGSL has none",
            cases: float,
        },
        ComputeFamily {
            name: "integers-atomics",
            covers: "vec4<i32>/<u32> wrapping arithmetic, division and remainder by 0 and MIN / -1, shifts past the width, bit builtins, f32 conversions (clamping), from a uniform buffer and from constants; every atomic operation (storage and workgroup) with a barrier",
            tolerance: "exact",
            cases: integer_cases(),
        },
        ComputeFamily {
            name: "applications",
            covers: "realistic kernels of shaders/conformance/: a particle update over a struct-of-arrays storage buffer, tiled light culling with workgroup memory, atomics and barriers",
            tolerance: "integers exact; floats 4 ULP (a few f32 operations whose contraction into FMA LLVM may choose)",
            cases: application_cases(),
        },
    ]
}

/// The directory of the realistic shaders.
pub fn applications_dir() -> std::path::PathBuf {
    std::path::PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("../shaders/conformance")
}

/// The realistic kernels, with their inputs.
pub fn application_cases() -> Vec<ComputeCase> {
    let read = |name: &str| {
        std::fs::read_to_string(applications_dir().join(name))
            .unwrap_or_else(|e| format!("// cannot read {name}: {e}\n"))
    };
    let mut cases = Vec::new();
    // Particles: 1024 of them, struct-of-arrays (positions, velocities,
    // ages as separate arrays in one buffer), 4 steps in the kernel.
    let n = 1024usize;
    let mut s = 12345u32;
    let mut next = || {
        s = s.wrapping_mul(1_664_525).wrapping_add(1_013_904_223);
        (s >> 8) as f32 / 16_777_216.0
    };
    let mut soa = Vec::new();
    let mut pos = Vec::new();
    let mut vel = Vec::new();
    let mut age = Vec::new();
    for _ in 0..n {
        pos.push([next() * 2.0 - 1.0, next() * 2.0, next() * 2.0 - 1.0, 0.0]);
        vel.push([next() - 0.5, next() * 2.0, next() - 0.5, 0.0]);
        age.push(next() * 3.0);
    }
    for p in &pos {
        soa.extend(p.iter().flat_map(|c: &f32| c.to_le_bytes()));
    }
    for v in &vel {
        soa.extend(v.iter().flat_map(|c: &f32| c.to_le_bytes()));
    }
    for a in &age {
        soa.extend(a.to_le_bytes());
    }
    let params: Vec<u8> = [0.016f32, -9.81, 0.2, 2.5, 0.0, 0.0, 0.0, 0.0]
        .iter()
        .flat_map(|c| c.to_le_bytes())
        .collect();
    let out_len = soa.len();
    cases.push(ComputeCase {
        name: "particles".into(),
        source: read("particles.wgsl"),
        buffers: vec![
            (0, 0, params, BufferKind::Uniform),
            (0, 1, soa, BufferKind::Storage),
        ],
        out: 1,
        dispatch: [(n / 64) as u32, 1, 1],
        allowed: {
            // 4 ULP of the larger of the value and 1 (positions and
            // velocities are O(1); ages exact multiples of dt).
            vec![4.0 * ulp(8.0); out_len / 4]
        },
        exact: vec![f64::NAN; out_len / 4],
        labels: (0..out_len / 4).map(|i| format!("word {i}")).collect(),
    });
    // Light culling: 64 lights over a 64x64 screen in 8x8 tiles; each
    // tile's count and list (integers).
    let lights = 64usize;
    let mut data = Vec::new();
    for _ in 0..lights {
        let (x, y, r) = (next() * 64.0, next() * 64.0, 2.0 + next() * 10.0);
        data.extend([x, y, r, 0.0].iter().flat_map(|c| c.to_le_bytes()));
    }
    let tiles = 64usize;
    let per_tile = 1 + lights;
    cases.push(ComputeCase {
        name: "light-culling".into(),
        source: read("light_culling.wgsl"),
        buffers: vec![
            (0, 0, data, BufferKind::ReadOnly),
            (0, 1, vec![0; tiles * per_tile * 4], BufferKind::Storage),
        ],
        out: 1,
        dispatch: [8, 8, 1],
        allowed: Vec::new(),
        exact: Vec::new(),
        labels: vec!["tile count and sorted light list".into()],
    });
    cases
}

#[cfg(test)]
mod tests {
    use super::*;
    use wgsim_runtime::compute::Buffer;

    #[test]
    fn ulp_is_the_gap_between_neighbours() {
        assert_eq!(ulp(1.0), p2(-23));
        assert_eq!(ulp(1.5), p2(-23));
        assert_eq!(ulp(0.75), p2(-24));
        assert_eq!(ulp(-2.0), p2(-22));
        assert_eq!(ulp(1.0e-40), p2(-149));
        assert_eq!(ulp(3.0e38), p2(104));
    }

    #[test]
    fn bounds_follow_the_accuracy_table() {
        let find = |name: &str| {
            float_builtins()
                .into_iter()
                .find(|b| b.name == name)
                .unwrap()
        };
        let sin = find("sin");
        assert_eq!((sin.bound)(1.0, 0.0, 0.0, 1f64.sin()), p2(-11));
        assert_eq!((sin.bound)(4.0, 0.0, 0.0, 4f64.sin()), ANY);
        let exp = find("exp");
        assert_eq!((exp.bound)(2.0, 0.0, 0.0, 2f64.exp()), 7.0 * p2(-21));
        let log = find("log");
        assert_eq!((log.bound)(1.5, 0.0, 0.0, 0.4), p2(-21));
        assert_eq!((log.bound)(8.0, 0.0, 0.0, 8f64.ln()), 3.0 * p2(-22));
        assert_eq!((log.bound)(-1.0, 0.0, 0.0, 0.0), ANY);
        let acos = find("acos");
        // The worse (larger) of 6.77e-5 and 4096 ULP of the result.
        assert_eq!((acos.bound)(0.0, 0.0, 0.0, 1.25), 4096.0 * p2(-23));
        assert_eq!((acos.bound)(1.0, 0.0, 0.0, 0.0), 6.77e-5);
        let q = find("quantizeToF16");
        assert_eq!((q.bound)(1.0, 0.0, 0.0, 1.0), p2(-10));
        assert_eq!((q.exact)(1.0 + p2(-11), 0.0, 0.0), 1.0, "ties to even");
        assert_eq!((q.exact)(1.0 + 3.0 * p2(-11), 0.0, 0.0), 1.0 + p2(-9));
        assert_eq!((q.exact)(1.0e-6, 0.0, 0.0), 17.0 * p2(-24));
    }

    #[test]
    fn every_builtin_has_finite_bounds_somewhere_and_cases_per_source() {
        for b in float_builtins() {
            let c = builtin_case(&b, Source::StorageScalar).unwrap();
            assert!(
                c.allowed.iter().any(|a| a.is_finite()),
                "{}: no input with a defined bound",
                b.name
            );
            let k = builtin_case(&b, Source::Const).unwrap();
            assert!(
                !k.source.contains("inf") && !k.source.contains("NaN"),
                "{}",
                b.name
            );
            assert!(k.allowed.len() <= c.allowed.len());
            if b.componentwise {
                let v = builtin_case(&b, Source::UniformVec4).unwrap();
                assert_eq!(v.allowed.len() % 4, 0);
            } else {
                assert!(builtin_case(&b, Source::UniformVec4).is_none());
            }
        }
    }

    #[test]
    fn the_atomics_case_computes_order_independent_values() {
        // wgsim's side only; the expected values computed here.
        let case = atomics_case();
        let module = wgsim_compiler::ShaderModule::parse("a", &case.source).unwrap();
        let program =
            wgsim_compiler::compile(&module, None, &wgsim_compiler::CompileOptions::default())
                .unwrap();
        let mut buffers = vec![Buffer {
            group: 0,
            binding: 0,
            data: case.buffers[0].2.clone(),
        }];
        dispatch(
            &program,
            &mut buffers,
            case.dispatch,
            &ComputeOptions::default(),
        )
        .unwrap();
        let w = buffers[0].words();
        let h = |i: u32| i.wrapping_mul(2_654_435_761);
        let add = (0..256u32).fold(0u32, |a, i| a.wrapping_add(h(i) >> 20));
        assert_eq!(w[0], add);
        let sub = (0..256i32).fold(0i32, |a, i| a.wrapping_sub(i * 3 - 100));
        assert_eq!(w[1] as i32, sub);
        assert_eq!(w[2], (0..256).map(h).max().unwrap());
        assert_eq!(w[3] as i32, (0..256).map(|i| h(i) as i32).min().unwrap());
        assert_eq!(w[5], (1u32 << 29) - 1);
        assert_eq!(w[6], (0..256).map(h).fold(0x1234_5678, |a, x| a ^ x));
        assert_eq!(w[7], 7 + 256 * 257 / 2);
        assert_eq!(w[8], 0xabcd);
        // Workgroup sums of li * li over 64 invocations.
        let local: u32 = (0..64u32).map(|l| l * l).sum();
        assert_eq!([w[9], w[11], w[13], w[15]], [local; 4]);
    }

    #[test]
    fn substitution_replaces_variables_only() {
        let vars = [('x', "1".to_string()), ('y', "2".to_string())];
        assert_eq!(substitute("max(x, y)", &vars), "max(1, 2)");
        assert_eq!(
            substitute("cross(x, y).y + exp(x)", &vars),
            "cross(1, 2).y + exp(1)"
        );
    }

    #[test]
    fn literals_keep_their_value_and_sign() {
        assert_eq!(literal(1.0), "f32(1.0)");
        assert_eq!(literal(-0.0), "f32(-0.0)");
        assert_eq!(literal(1.0e-40), "f32(1e-40)");
        let back: f32 = "1e-40".parse().unwrap();
        assert_eq!(back, 1.0e-40);
    }
}
