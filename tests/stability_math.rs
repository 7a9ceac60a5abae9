//! Hard cases of WGSL's float and integer built-ins that must stay stable.
//!
//! Every shader here runs in every math mode (`exact`, `spec`, `fast`, each
//! with and without flushing denormals) at warp widths 1, 4, 32 and 64; the
//! widths must agree bit for bit, so every result below, implementation-
//! defined ones included, is deterministic. Expected values are computed
//! independently: `f64` references from Rust's `std`, hand-derived
//! constants, or the same `f32` operations in the same order where WGSL
//! defines the result exactly.
//!
//! What is checked, per case:
//! - where WGSL defines the result (correctly rounded built-ins, `select`,
//!   integer division by zero, `i32::MIN / -1`, shift counts modulo 32,
//!   float-to-integer conversion clamping), the exact bits;
//! - inside a built-in's accuracy domain, the mode's bound: WGSL's table in
//!   `spec`, 1 ULP of the `f64` result in `exact`, the documented looser
//!   bounds in `fast`;
//! - outside it, wgsim's guarantee (the C/IEEE special values of
//!   `vm/src/math.rs`): NaN in gives NaN out, a domain error gives NaN, and
//!   an infinite input gives the IEEE limit;
//! - where WGSL leaves the result to the implementation (`min`/`max` with a
//!   NaN, `clamp` with `low > high`, `atan2(0, 0)`, `pow(0, 0)`, NaN to
//!   integer, ...), what wgsim does, as a recorded constant.
//!
//! Property tests use proptest with a fixed seed, so CI runs the same cases
//! every time; `WGSIM_LONG_TESTS=1` multiplies the case counts by 50 and
//! draws a fresh seed (printed by proptest with any failure).

use proptest::prelude::*;
use proptest::test_runner::{Config, RngSeed};
use wgsim_compiler::{compile, CompileOptions, ShaderModule};
use wgsim_runtime::compute::{dispatch, Buffer, ComputeOptions};
use wgsim_vm::bytecode::Program;
use wgsim_vm::precision::{MathMode, Precision};

// ---------------------------------------------------------------------------
// Harness
// ---------------------------------------------------------------------------

/// The warp widths whose results must agree.
const WIDTHS: [usize; 4] = [1, 4, 32, 64];

/// Every math mode.
fn modes() -> Vec<MathMode> {
    let mut out = Vec::new();
    for flush_denormals in [false, true] {
        for precision in [Precision::Exact, Precision::Spec, Precision::Fast] {
            out.push(MathMode {
                precision,
                flush_denormals,
            });
        }
    }
    out
}

/// Whether the long-running mode is on.
fn long() -> bool {
    std::env::var_os("WGSIM_LONG_TESTS").is_some_and(|v| v != "0")
}

/// Proptest settings: `cases` with a fixed seed, or 50 times as many with a
/// random seed in the long mode.
fn config(cases: u32) -> Config {
    Config {
        cases: if long() { cases * 50 } else { cases },
        rng_seed: if long() {
            RngSeed::Random
        } else {
            RngSeed::Fixed(0x5eed_0006)
        },
        failure_persistence: None,
        ..Config::default()
    }
}

fn program(source: &str) -> Program {
    let module = ShaderModule::parse("stability.wgsl", source).unwrap_or_else(|e| panic!("{e}"));
    compile(&module, None, &CompileOptions::default()).unwrap_or_else(|e| panic!("{e}"))
}

/// Dispatch `groups` workgroups of `program` on `buffers` in `mode` at every
/// width of [`WIDTHS`]; the words of every buffer afterwards, asserted equal
/// at every width.
fn run(program: &Program, buffers: &[Buffer], groups: [u32; 3], mode: MathMode) -> Vec<Vec<u32>> {
    let mut first: Option<Vec<Vec<u32>>> = None;
    for warp_size in WIDTHS {
        let mut bufs = buffers.to_vec();
        let options = ComputeOptions {
            warp_size,
            math: mode,
            ..ComputeOptions::default()
        };
        dispatch(program, &mut bufs, groups, &options)
            .unwrap_or_else(|e| panic!("{mode:?} width {warp_size}: {e}"));
        let words: Vec<Vec<u32>> = bufs.iter().map(Buffer::words).collect();
        match &first {
            None => first = Some(words),
            Some(reference) => assert!(
                *reference == words,
                "{mode:?}: width {warp_size} differs from width 1"
            ),
        }
    }
    first.unwrap_or_default()
}

fn f32_buffer(binding: u32, values: &[f32]) -> Buffer {
    Buffer::from_u32(
        0,
        binding,
        &values.iter().map(|x| x.to_bits()).collect::<Vec<_>>(),
    )
}

/// `x` with subnormals flushed to zero of the same sign.
fn flush(x: f32) -> f32 {
    if x.is_subnormal() {
        0.0f32.copysign(x)
    } else {
        x
    }
}

/// The spacing of `f32` values at `|x|` (`2^-149` below the normal range).
fn ulp(x: f64) -> f64 {
    let a = x.abs();
    if a < f32::MIN_POSITIVE as f64 {
        return 2f64.powi(-149);
    }
    2f64.powi(a.log2().floor() as i32 - 23)
}

const EPS: f64 = f32::EPSILON as f64;

// ---------------------------------------------------------------------------
// One-operand float built-ins over their hard inputs
// ---------------------------------------------------------------------------

/// ±0, the smallest and largest subnormals, the smallest normal, values a
/// ULP around 1, the largest finite, ±Inf and NaN, plus ordinary values.
fn hard_inputs() -> Vec<f32> {
    let base = [
        0.0,
        f32::from_bits(1),
        f32::from_bits(0x007f_ffff),
        f32::MIN_POSITIVE,
        1e-30,
        0.5,
        1.0 - f32::EPSILON / 2.0,
        1.0,
        1.0 + f32::EPSILON,
        2.0,
        std::f32::consts::PI,
        10.0,
        88.8,
        100.0,
        1e10,
        f32::MAX,
        f32::INFINITY,
    ];
    let mut out: Vec<f32> = base.iter().flat_map(|&x| [x, -x]).collect();
    out.push(f32::NAN);
    out
}

/// A one-operand built-in: its WGSL name and its `f64` reference.
struct Unary {
    name: &'static str,
    reference: fn(f64) -> f64,
    /// Correctly rounded in WGSL (the reference, rounded to `f32`, is the
    /// only answer; no mode may change it).
    exact: bool,
}

fn unaries() -> Vec<Unary> {
    let u = |name, reference, exact| Unary {
        name,
        reference,
        exact,
    };
    vec![
        u("abs", f64::abs, true),
        u("ceil", f64::ceil, true),
        u("floor", f64::floor, true),
        u("trunc", f64::trunc, true),
        u("round", round_half_even, true),
        u("sqrt", f64::sqrt, true),
        u("saturate", saturate, true),
        u("sign", sign, true),
        u("fract", fract, false),
        u("degrees", |x| x * (180.0 / std::f64::consts::PI), false),
        u("radians", |x| x * (std::f64::consts::PI / 180.0), false),
        u("sin", f64::sin, false),
        u("cos", f64::cos, false),
        u("tan", f64::tan, false),
        u("asin", f64::asin, false),
        u("acos", f64::acos, false),
        u("atan", f64::atan, false),
        u("sinh", f64::sinh, false),
        u("cosh", f64::cosh, false),
        u("tanh", f64::tanh, false),
        u("asinh", f64::asinh, false),
        u("acosh", f64::acosh, false),
        u("atanh", f64::atanh, false),
        u("exp", f64::exp, false),
        u("exp2", f64::exp2, false),
        u("log", f64::ln, false),
        u("log2", f64::log2, false),
        u("inverseSqrt", |x| 1.0 / x.sqrt(), false),
    ]
}

/// WGSL `round`: to the nearest integer, ties to even.
fn round_half_even(x: f64) -> f64 {
    x.round_ties_even()
}

/// WGSL `saturate`: `clamp(x, 0, 1)`; wgsim maps NaN to 0.
fn saturate(x: f64) -> f64 {
    if x > 0.0 {
        x.min(1.0)
    } else {
        0.0
    }
}

/// WGSL `sign`: wgsim keeps the sign of zero and maps NaN to 0.
fn sign(x: f64) -> f64 {
    if x > 0.0 {
        1.0
    } else if x < 0.0 {
        -1.0
    } else if x == 0.0 {
        x
    } else {
        0.0
    }
}

/// WGSL `fract`: `x - floor(x)`, evaluated in `f32` (so `fract(-tiny)` is 1).
fn fract(x: f64) -> f64 {
    let x = x as f32;
    (x - x.floor()) as f64
}

/// An allowed error: absolute, or relative to the reference (ULPs are
/// turned into relative bounds by the caller).
#[derive(Clone, Copy, Debug)]
enum Tol {
    Abs(f64),
    Ulp(f64),
    Rel(f64),
}

/// The bound `mode` guarantees for `name` at `x`, or `None` where `x` is
/// outside the built-in's accuracy domain in that mode (then only the
/// special-value guarantee applies). `r` is the `f64` reference.
fn bound(precision: Precision, name: &str, x: f64, r: f64) -> Option<Tol> {
    let normal_out = r.is_finite() && r.abs() < f32::MAX as f64;
    if !x.is_finite() || !normal_out {
        return None;
    }
    let pi = std::f64::consts::PI;
    // WGSL's table (spec mode), which exact and fast also meet where they
    // use spec's implementation.
    let spec = match name {
        "fract" => Some(Tol::Ulp(0.5)),
        "degrees" | "radians" => Some(Tol::Ulp(1.5)),
        "sin" | "cos" if x.abs() <= pi => Some(Tol::Abs(2f64.powi(-11))),
        "tan" if x.abs() <= 1.0 => Some(Tol::Abs(2e-3)),
        "asin" | "acos" if x.abs() <= 1.0 => Some(Tol::Abs(6.81e-5)),
        "atan" => Some(Tol::Ulp(4096.0)),
        "tanh" => Some(Tol::Abs(1e-5)),
        "exp" | "exp2" => Some(Tol::Ulp(3.0 + 2.0 * x.abs())),
        // Inherited from exp: the table's exp bound, plus the two roundings.
        "sinh" | "cosh" => Some(Tol::Ulp(6.0 + 4.0 * x.abs())),
        "log" | "log2" if (0.5..=2.0).contains(&x) => Some(Tol::Abs(2f64.powi(-21))),
        "log" | "log2" if x > 0.0 => Some(Tol::Ulp(3.0)),
        "inverseSqrt" if x > 0.0 => Some(Tol::Ulp(2.0)),
        // Inherited from log(...): at least the log bound of its argument.
        "asinh" | "acosh" | "atanh" if x.abs() < 1e18 => Some(Tol::Abs(1e-5)),
        _ => None,
    };
    let transcendental = !matches!(name, "fract" | "degrees" | "radians");
    match precision {
        Precision::Exact if transcendental && r.is_finite() => Some(Tol::Ulp(1.0)),
        Precision::Fast => match name {
            "sin" | "cos" if x.abs() <= pi => Some(Tol::Abs(5e-3)),
            "exp" | "exp2" if r >= f32::MIN_POSITIVE as f64 => Some(Tol::Rel(3.5e-3)),
            // Results below the normal range come out as 0.
            "exp" | "exp2" => Some(Tol::Abs(f32::MIN_POSITIVE as f64)),
            "log" | "log2" if x > 0.0 => Some(Tol::Abs(8e-3)),
            "inverseSqrt" if x > 0.0 => Some(Tol::Rel(2e-3)),
            "tan" => None,
            _ => spec,
        },
        _ => spec,
    }
}

/// The one-operand WGSL shader: `out[i * n + k]` is built-in `k` of
/// `xs[i]` (as bits), then `i32(xs[i])` and `u32(xs[i])`.
fn unary_shader(names: &[&str]) -> String {
    let mut body = String::new();
    for (k, name) in names.iter().enumerate() {
        body += &format!("    out[o + {k}u] = bitcast<u32>({name}(x));\n");
    }
    let n = names.len();
    body += &format!("    out[o + {n}u] = bitcast<u32>(i32(x));\n");
    body += &format!("    out[o + {}u] = u32(x);\n", n + 1);
    format!(
        "@group(0) @binding(0) var<storage, read> xs: array<f32>;
        @group(0) @binding(1) var<storage, read_write> out: array<u32>;
        @compute @workgroup_size(8)
        fn main(@builtin(global_invocation_id) id: vec3<u32>) {{
            let i = id.x;
            if (i >= arrayLength(&xs)) {{ return; }}
            let x = xs[i];
            let o = i * {stride}u;
        {body}}}",
        stride = n + 2
    )
}

/// Whether `got` meets `tol` against the reference `r`.
fn within(got: f32, r: f64, tol: Tol) -> bool {
    let e = (got as f64 - r).abs();
    match tol {
        Tol::Abs(a) => e <= a,
        Tol::Ulp(n) => e <= n * ulp(r),
        Tol::Rel(q) => e <= q * r.abs(),
    }
}

/// wgsim's guarantee outside the accuracy domains: NaN where the
/// reference is NaN (a NaN input or a domain error), the same infinity
/// where the reference is infinite, and otherwise a number (finite, or an
/// infinity of the reference's sign where the reference is near the top
/// of the range or the formula's intermediate overflows).
fn special_ok(got: f32, r: f64) -> bool {
    if r.is_nan() {
        return got.is_nan();
    }
    if r.is_infinite() {
        return got as f64 == r;
    }
    !got.is_nan() && (got.is_finite() || (got > 0.0) == (r > 0.0))
}

#[test]
fn unary_builtins_over_hard_inputs_in_every_mode() {
    let all = unaries();
    let names: Vec<&str> = all.iter().map(|u| u.name).collect();
    let p = program(&unary_shader(&names));
    let xs = hard_inputs();
    let stride = names.len() + 2;
    let buffers = [
        f32_buffer(0, &xs),
        Buffer::zeroed(0, 1, 4 * stride * xs.len()),
    ];
    let groups = [xs.len().div_ceil(8) as u32, 1, 1];
    let mut failures = Vec::new();
    for mode in modes() {
        let out = &run(&p, &buffers, groups, mode)[1];
        for (i, &x) in xs.iter().enumerate() {
            for (k, u) in all.iter().enumerate() {
                let got = f32::from_bits(out[i * stride + k]);
                // With flushing, the input and the result may each be
                // flushed (WGSL allows either).
                let candidates: Vec<f32> = if mode.flush_denormals {
                    vec![x, flush(x)]
                } else {
                    vec![x]
                };
                let ok = candidates.iter().any(|&x| {
                    let exact = (u.reference)(x as f64);
                    // A flushed result is the flushed reference.
                    let mut refs = vec![exact];
                    if mode.flush_denormals {
                        refs.push(flush(exact as f32) as f64);
                    }
                    refs.into_iter().any(|r| {
                        if u.exact {
                            let want = r as f32;
                            got.to_bits() == want.to_bits() || (got.is_nan() && want.is_nan())
                        } else {
                            match bound(mode.precision, u.name, x as f64, r) {
                                Some(t) => within(got, r, t),
                                // Fast tan is sin(x) / sin(x + π/2): 0 / 0
                                // where x + π/2 rounds to x (|x| >= 2^24).
                                None if u.name == "tan" => {
                                    !got.is_nan()
                                        || r.is_nan()
                                        || (mode.precision == Precision::Fast
                                            && x.abs() >= 16_777_216.0)
                                }
                                None => special_ok(got, r),
                            }
                        }
                    })
                });
                if !ok {
                    failures.push(format!(
                        "{mode:?} {}({x:e}) = {got:e} (f64 {:e})",
                        u.name,
                        (u.reference)(x as f64)
                    ));
                }
            }
            // Float to integer (WGSL: clamp to the range, then truncate; NaN
            // is indeterminate, wgsim gives 0). Every mode alike.
            let to_i = out[i * stride + names.len()] as i32;
            let to_u = out[i * stride + names.len() + 1];
            let want_i = if x.is_nan() {
                0
            } else {
                (x as f64).clamp(-2147483648.0, 2147483520.0).trunc() as i32
            };
            let want_u = if x.is_nan() {
                0
            } else {
                (x as f64).clamp(0.0, 4294967040.0).trunc() as u32
            };
            if to_i != want_i || to_u != want_u {
                failures.push(format!(
                    "{mode:?} i32({x:e}) = {to_i}, u32 = {to_u} (want {want_i}, {want_u})"
                ));
            }
        }
    }
    assert!(failures.is_empty(), "{}", failures.join("\n"));
}

/// `atan2(y, x)` and `pow(x, y)` bounds in `precision` where both inputs
/// are finite and normal and the result finite and normal; `None` outside.
fn binary_bound(precision: Precision, name: &str, a: f64, b: f64, r: f64) -> Option<Tol> {
    let normal = |v: f64| v.is_finite() && v.abs() >= f32::MIN_POSITIVE as f64;
    // Near the top of the range, overflow to Inf is allowed.
    if !(normal(a) && normal(b) && normal(r)) || r.abs() >= f32::MAX as f64 / 2.0 {
        return None;
    }
    match (precision, name) {
        (Precision::Exact, _) => Some(Tol::Ulp(1.0)),
        // WGSL: 4096 ULP for |x| in [2^-126, 2^126].
        (_, "atan2") if b.abs() <= 2f64.powi(126) => Some(Tol::Ulp(4096.0)),
        // Inherited from exp2(y * log2(x)): exp2's 3 + 2|t| ULP at
        // t = y * log2(x), plus log2's error (3 ULP, or 2^-21 absolute near
        // 1) scaled by |y| and carried into the result by exp2.
        (Precision::Spec, "pow") if a > 0.0 => {
            let t = (b * a.log2()).abs();
            let log_err = (3.0 * EPS * a.log2().abs()).max(2f64.powi(-21)) * b.abs();
            Some(Tol::Rel(
                (3.0 + 2.0 * t + 2.0) * EPS + log_err * std::f64::consts::LN_2,
            ))
        }
        // fast: exp2's 3.5e-3 relative and log2's 8e-3 absolute (times |y|).
        (Precision::Fast, "pow") if a > 0.0 => Some(Tol::Rel(
            3.5e-3 + 8e-3 * b.abs() * std::f64::consts::LN_2 * 1.1,
        )),
        _ => None,
    }
}

#[test]
fn binary_builtins_over_hard_input_pairs_in_every_mode() {
    // Every pair of a smaller hard-input set through atan2, pow, min, max,
    // step, fma and ldexp. atan2 and pow: the mode's bound where defined,
    // otherwise the special-value guarantee (NaN for NaN or a domain error,
    // the IEEE limit for infinities; pow(0, 0) is checked separately).
    // min, max, step: exact (min/max return the non-NaN operand). pow
    // follows WGSL's formula (a negative base gives NaN), except that exact
    // and spec keep C's pow(x, ±0) = 1 and pow(1, y) = 1 for every x, y. fma:
    // inherited from x * y + z with its roundings, at most a ULP from the
    // fused value. ldexp: correctly rounded.
    let base = [
        0.0f32,
        f32::from_bits(1),
        f32::MIN_POSITIVE,
        0.5,
        1.0,
        2.0,
        10.0,
        1e10,
        f32::MAX,
        f32::INFINITY,
    ];
    let mut xs: Vec<f32> = base.iter().flat_map(|&x| [x, -x]).collect();
    xs.push(f32::NAN);
    let cases: Vec<[f32; 3]> = xs
        .iter()
        .flat_map(|&a| xs.iter().map(move |&b| [a, b, 1.0]))
        .collect();
    let body = "out[o] = bitcast<u32>(atan2(a, b));
        out[o + 1u] = bitcast<u32>(pow(a, b));
        out[o + 2u] = bitcast<u32>(min(a, b));
        out[o + 3u] = bitcast<u32>(max(a, b));
        out[o + 4u] = bitcast<u32>(step(a, b));
        out[o + 5u] = bitcast<u32>(fma(a, b, c));
        out[o + 6u] = bitcast<u32>(ldexp(a, clamp(i32(b), -300, 300)));";
    let mut failures = Vec::new();
    for (mode, got) in run_cases(body, 7, &cases) {
        for (case, g) in cases.iter().zip(&got) {
            let [a, b, c] = *case;
            let f = |k: usize| f32::from_bits(g[k]);
            let candidates: Vec<(f32, f32)> = if mode.flush_denormals {
                vec![(a, b), (flush(a), flush(b))]
            } else {
                vec![(a, b)]
            };
            for (k, name) in [(0, "atan2"), (1, "pow")] {
                let zero_pow = name == "pow" && a == 0.0 && b == 0.0;
                let ok = zero_pow
                    || candidates.iter().any(|&(x, y)| {
                        let (x, y) = (x as f64, y as f64);
                        // pow's reference is WGSL's own formula, so a
                        // negative base gives NaN (not C's pow); but exact
                        // and spec keep C's pow(x, ±0) = 1 and pow(1, y) = 1
                        // for every x and y, NaN included.
                        let c_rules = mode.precision != Precision::Fast;
                        let r = if name == "atan2" {
                            x.atan2(y)
                        } else if c_rules && (y == 0.0 || x == 1.0) {
                            1.0
                        } else {
                            (y * x.log2()).exp2()
                        };
                        let mut refs = vec![r];
                        if mode.flush_denormals {
                            refs.push(flush(r as f32) as f64);
                        }
                        refs.into_iter().any(|r| {
                            match binary_bound(mode.precision, name, x, y, r) {
                                Some(t) => within(f(k), r, t),
                                None => special_ok(f(k), r),
                            }
                        })
                    });
                if !ok {
                    failures.push(format!("{mode:?} {name}({a:e}, {b:e}) = {:e}", f(k)));
                }
            }
            // Rust's f32::min/max: IEEE minNum/maxNum, like wgsim.
            let exact = [
                (2, "min", a.min(b)),
                (3, "max", a.max(b)),
                (4, "step", if b >= a { 1.0 } else { 0.0 }),
            ];
            for (k, name, want) in exact {
                let same = f(k).to_bits() == want.to_bits()
                    || (f(k).is_nan() && want.is_nan())
                    // min/max of two zeros: either zero.
                    || (f(k) == 0.0 && want == 0.0);
                if !same {
                    failures.push(format!("{mode:?} {name}({a:e}, {b:e}) = {:e}", f(k)));
                }
            }
            let fused = (a as f64 * b as f64 + c as f64) as f32;
            let unfused = a * b + c;
            let fma_ok = [fused, unfused]
                .iter()
                .any(|w| f(5).to_bits() == w.to_bits() || (f(5).is_nan() && w.is_nan()))
                || (fused.is_finite() && (f(5) as f64 - fused as f64).abs() <= ulp(fused as f64));
            if !fma_ok {
                failures.push(format!("{mode:?} fma({a:e}, {b:e}, 1) = {:e}", f(5)));
            }
            let e = if b.is_nan() {
                0
            } else {
                (b as f64).clamp(-300.0, 300.0).trunc() as i32
            };
            let want = (a as f64 * 2f64.powi(e)) as f32;
            let ldexp_ok = f(6).to_bits() == want.to_bits()
                || (f(6).is_nan() && want.is_nan())
                || (mode.flush_denormals && f(6) == flush(want));
            if !ldexp_ok {
                failures.push(format!(
                    "{mode:?} ldexp({a:e}, {e}) = {:e} (want {want:e})",
                    f(6)
                ));
            }
        }
    }
    assert!(failures.is_empty(), "{}", failures.join("\n"));
}

// ---------------------------------------------------------------------------
// Results WGSL defines, and implementation-defined ones recorded
// ---------------------------------------------------------------------------

/// Run `body` (statements that read `a`, `b`, `c`: `f32` from `xs[3i..]`,
/// and write `out[o + k]` as bits) over `cases` triples in every mode; per
/// mode, the output words of each case.
fn run_cases(body: &str, outputs: usize, cases: &[[f32; 3]]) -> Vec<(MathMode, Vec<Vec<u32>>)> {
    let source = format!(
        "@group(0) @binding(0) var<storage, read> xs: array<f32>;
        @group(0) @binding(1) var<storage, read_write> out: array<u32>;
        @compute @workgroup_size(8)
        fn main(@builtin(global_invocation_id) id: vec3<u32>) {{
            let i = id.x;
            if (3u * i >= arrayLength(&xs)) {{ return; }}
            let a = xs[3u * i];
            let b = xs[3u * i + 1u];
            let c = xs[3u * i + 2u];
            let o = i * {outputs}u;
            {body}
        }}"
    );
    let p = program(&source);
    let flat: Vec<f32> = cases.iter().flatten().copied().collect();
    let buffers = [
        f32_buffer(0, &flat),
        Buffer::zeroed(0, 1, 4 * outputs * cases.len()),
    ];
    let groups = [cases.len().div_ceil(8) as u32, 1, 1];
    modes()
        .into_iter()
        .map(|mode| {
            let out = &run(&p, &buffers, groups, mode)[1];
            (mode, out.chunks(outputs).map(<[u32]>::to_vec).collect())
        })
        .collect()
}

fn bits(x: f32) -> u32 {
    x.to_bits()
}

const NAN: f32 = f32::NAN;
const INF: f32 = f32::INFINITY;

#[test]
fn min_max_clamp_sign_select_abs() {
    // WGSL: min/max are correctly rounded; with a NaN operand the result is
    // implementation-defined. wgsim returns the other operand (IEEE
    // minNum/maxNum, as Vulkan's NMin/NMax and lavapipe do). clamp is
    // min(max(x, low), high), so with low > high it gives high, and
    // clamp(NaN, 0, 1) gives 0. abs(-0) is +0; sign keeps the sign of zero
    // and maps NaN to 0; select(f, t, c) is t where c.
    let body = "out[o] = bitcast<u32>(min(a, b));
        out[o + 1u] = bitcast<u32>(max(a, b));
        out[o + 2u] = bitcast<u32>(clamp(a, b, c));
        out[o + 3u] = bitcast<u32>(sign(a));
        out[o + 4u] = bitcast<u32>(abs(a));
        out[o + 5u] = bitcast<u32>(select(b, c, a > 0.0));
        out[o + 6u] = bitcast<u32>(step(b, a));";
    let cases = [
        [NAN, 1.0, 2.0],
        [1.0, NAN, 2.0],
        [-0.0, 0.25, 1.0],
        [0.5, 1.0, 0.0],
        [NAN, 0.0, 1.0],
        [INF, -INF, 3.0],
        [-5.0, 2.0, 3.0],
        [f32::from_bits(1), f32::from_bits(2), 1.0],
    ];
    let want: [[u32; 7]; 8] = [
        // min(NaN, 1) = 1, max = 1, clamp(NaN, 1, 2) = min(1, 2) = 1,
        // sign(NaN) = 0, abs(NaN) = NaN, NaN > 0 false → b, step(1, NaN) = 0.
        [
            bits(1.0),
            bits(1.0),
            bits(1.0),
            0,
            0x7fc0_0000,
            bits(1.0),
            0,
        ],
        // min(1, NaN) = 1, max = 1, clamp(1, NaN, 2) = min(1, 2) = 1.
        [
            bits(1.0),
            bits(1.0),
            bits(1.0),
            bits(1.0),
            bits(1.0),
            bits(2.0),
            0,
        ],
        // sign(-0) = -0, abs(-0) = +0.
        [
            bits(-0.0),
            bits(0.25),
            bits(0.25),
            bits(-0.0),
            0,
            bits(0.25),
            0,
        ],
        // clamp(0.5, 1, 0) with low > high: min(max(0.5, 1), 0) = 0.
        [
            bits(0.5),
            bits(1.0),
            bits(0.0),
            bits(1.0),
            bits(0.5),
            bits(0.0),
            0,
        ],
        // clamp(NaN, 0, 1) = 0.
        [
            bits(0.0),
            bits(0.0),
            bits(0.0),
            0,
            0x7fc0_0000,
            bits(0.0),
            0,
        ],
        [
            bits(-INF),
            bits(INF),
            bits(3.0),
            bits(1.0),
            bits(INF),
            bits(3.0),
            bits(1.0),
        ],
        [
            bits(-5.0),
            bits(2.0),
            bits(2.0),
            bits(-1.0),
            bits(5.0),
            bits(2.0),
            0,
        ],
        // Subnormals: min, max, clamp, abs, comparisons and step are exact
        // operations, never flushed; sign is a built-in and is flushed
        // (to sign(0) = 0) with flush_denormals.
        [1, 2, 2, bits(1.0), 1, bits(1.0), 0],
    ];
    for (mode, got) in run_cases(body, 7, &cases) {
        let mut want = want;
        if mode.flush_denormals {
            want[7][3] = 0;
        }
        for (i, (g, w)) in got.iter().zip(&want).enumerate() {
            // NaN payloads are not specified: compare NaN as a class.
            let same = g.iter().zip(w).all(|(&g, &w)| {
                g == w || (f32::from_bits(g).is_nan() && f32::from_bits(w).is_nan())
            });
            assert!(
                same,
                "{mode:?} case {i} {:?}: {g:08x?} vs {w:08x?}",
                cases[i]
            );
        }
    }
}

#[test]
fn smoothstep_atan2_pow_at_their_edges() {
    // smoothstep(e, e, x): t = saturate((x - e) / 0), so x < e gives 0,
    // x > e gives 1, and x == e gives saturate(NaN) = 0 (WGSL only says
    // the result is inherited from its formula).
    // atan2: IEEE signed zeros, atan2(±0, +0) = ±0, atan2(±0, -0) = ±π;
    // WGSL bounds it only for normal inputs. pow(±0, ±0): see below.
    let body = "out[o] = bitcast<u32>(smoothstep(b, b, a));
        out[o + 1u] = bitcast<u32>(atan2(a, b));
        out[o + 2u] = bitcast<u32>(pow(a, b));
        out[o + 3u] = bitcast<u32>(mix(b, c, a));";
    let cases = [
        [0.0, 0.0, 5.0],
        [-0.0, 0.0, 5.0],
        [0.0, -0.0, 5.0],
        [-0.0, -0.0, 5.0],
        [1.0, 0.5, 7.0],
        [0.25, 0.5, 7.0],
        [0.0, 3.0, 5.0],
    ];
    let pi = std::f32::consts::PI;
    let results = run_cases(body, 4, &cases);
    for (mode, got) in &results {
        let f = |i: usize, k: usize| f32::from_bits(got[i][k]);
        // smoothstep with equal edges.
        assert_eq!(f(0, 0), 0.0, "{mode:?}");
        assert_eq!(f(4, 0), 1.0, "{mode:?}");
        assert_eq!(f(5, 0), 0.0, "{mode:?}");
        // atan2 with zeros.
        assert_eq!(f(0, 1).to_bits(), bits(0.0), "{mode:?}");
        assert_eq!(f(1, 1).to_bits(), bits(-0.0), "{mode:?}");
        assert!((f(2, 1) - pi).abs() <= 2e-6, "{mode:?} {}", f(2, 1));
        assert!((f(3, 1) + pi).abs() <= 2e-6, "{mode:?} {}", f(3, 1));
        // mix(x, y, t) at t = 0 and t = 1 is exactly x and y:
        // x * 1 + y * 0 and x * 0 + y * 1.
        assert_eq!(f(6, 3), 3.0, "{mode:?}");
        assert_eq!(f(6, 0), 0.0, "{mode:?}");
        assert_eq!(f(4, 3), 7.0, "{mode:?}");
        // pow(0.25, 0.5) = 0.5 within the inherited bound.
        assert!((f(5, 2) - 0.5).abs() <= 1e-6 || mode.precision == Precision::Fast);
        assert!((f(5, 2) - 0.5).abs() <= 5e-3, "{mode:?}");
    }
    // pow(0, 0) and pow(-0, 0): outside WGSL's domain. exact and spec
    // give 1 (C's pow), fast gives NaN (WGSL's own formula,
    // exp2(0 * log2(0)) = exp2(NaN)).
    for (mode, got) in &results {
        for (case, g) in got.iter().take(4).enumerate() {
            let p = f32::from_bits(g[2]);
            if mode.precision == Precision::Fast {
                assert!(p.is_nan(), "{mode:?} case {case}: pow(0, 0) = {p}");
            } else {
                assert_eq!(p, 1.0, "{mode:?} case {case}");
            }
        }
    }
}

#[test]
fn frexp_and_modf_at_their_edges() {
    // frexp(x) = (m, e), x = m * 2^e, 0.5 <= |m| < 1 (WGSL: correctly
    // rounded for zero and normal x); wgsim also normalises subnormals and
    // maps ±Inf and NaN to themselves with exponent 0. modf(x) = (x -
    // trunc(x), trunc(x)): modf(±Inf) has a NaN fraction (Inf - Inf; WGSL
    // leaves infinities indeterminate). With flush_denormals, frexp and
    // trunc see a subnormal input as zero.
    let body = "let f = frexp(a);
        let m = modf(a);
        out[o] = bitcast<u32>(f.fract);
        out[o + 1u] = bitcast<u32>(f.exp);
        out[o + 2u] = bitcast<u32>(m.fract);
        out[o + 3u] = bitcast<u32>(m.whole);";
    let xs = [
        0.0,
        -0.0,
        f32::from_bits(1),
        f32::MIN_POSITIVE,
        1.0,
        -1.5,
        3.75,
        f32::MAX,
        INF,
        -INF,
        NAN,
    ];
    // (mantissa, exponent) by hand.
    let frexp: [(f32, i32); 11] = [
        (0.0, 0),
        (-0.0, 0),
        (0.5, -148),
        (0.5, -125),
        (0.5, 1),
        (-0.75, 1),
        (0.9375, 2),
        (1.0 - f32::EPSILON / 2.0, 128),
        (INF, 0),
        (-INF, 0),
        (NAN, 0),
    ];
    let cases: Vec<[f32; 3]> = xs.iter().map(|&x| [x, 0.0, 0.0]).collect();
    let same = |a: f32, b: f32| a.to_bits() == b.to_bits() || (a.is_nan() && b.is_nan());
    for (mode, got) in run_cases(body, 4, &cases) {
        for (i, (&x, g)) in xs.iter().zip(&got).enumerate() {
            let (m, e) = frexp[i];
            let flushed = mode.flush_denormals && x.is_subnormal();
            let (m, e) = if flushed { (0.0, 0) } else { (m, e) };
            assert!(same(f32::from_bits(g[0]), m), "{mode:?} frexp({x:e}).fract");
            assert_eq!(g[1] as i32, e, "{mode:?} frexp({x:e}).exp");
            let whole = if flushed { 0.0 } else { x.trunc() };
            assert!(
                same(f32::from_bits(g[3]), whole),
                "{mode:?} modf({x:e}).whole"
            );
            assert!(
                same(f32::from_bits(g[2]), x - whole),
                "{mode:?} modf({x:e}).fract"
            );
        }
    }
}

#[test]
fn refract_at_total_internal_reflection_is_exactly_zero() {
    // k = 1 - eta² (1 - dot(n, i)²) < 0: WGSL says the result is exactly 0.
    // i at 60° from n, eta = 1.5: k = 1 - 2.25 * 0.75 < 0.
    let body = "let incident = vec3<f32>(sin(a), -cos(a), 0.0);
        let r = refract(incident, vec3<f32>(0.0, 1.0, 0.0), b);
        out[o] = bitcast<u32>(r.x);
        out[o + 1u] = bitcast<u32>(r.y);
        out[o + 2u] = bitcast<u32>(r.z);";
    let cases = [
        [std::f32::consts::FRAC_PI_3, 1.5, 0.0],
        [0.1, 1.5, 0.0],
        [1.5, 1.0 / 1.33, 0.0],
    ];
    for (mode, got) in run_cases(body, 3, &cases) {
        assert_eq!(got[0], [0, 0, 0], "{mode:?}");
        // Not reflected: a refracted direction of length 1 (within the
        // modes' sin/cos error).
        for g in &got[1..] {
            let v: Vec<f32> = g.iter().map(|&b| f32::from_bits(b)).collect();
            let len = (v[0] * v[0] + v[1] * v[1] + v[2] * v[2]).sqrt();
            assert!((len - 1.0).abs() < 2e-2, "{mode:?} {v:?}");
        }
    }
}

#[test]
fn integer_division_remainder_and_shifts() {
    // WGSL: x / 0 = x, x % 0 = 0, i32::MIN / -1 = i32::MIN,
    // i32::MIN % -1 = 0, shift counts modulo 32; wrapping arithmetic.
    let source = "
        @group(0) @binding(0) var<storage, read> xs: array<i32>;
        @group(0) @binding(1) var<storage, read_write> out: array<i32>;
        @compute @workgroup_size(4)
        fn main(@builtin(global_invocation_id) id: vec3<u32>) {
            let i = id.x;
            if (2u * i >= arrayLength(&xs)) { return; }
            let a = xs[2u * i];
            let b = xs[2u * i + 1u];
            let o = i * 9u;
            out[o] = a / b;
            out[o + 1u] = a % b;
            out[o + 2u] = bitcast<i32>(bitcast<u32>(a) / bitcast<u32>(b));
            out[o + 3u] = bitcast<i32>(bitcast<u32>(a) % bitcast<u32>(b));
            out[o + 4u] = a << bitcast<u32>(b);
            out[o + 5u] = a >> bitcast<u32>(b);
            out[o + 6u] = bitcast<i32>(bitcast<u32>(a) >> bitcast<u32>(b));
            out[o + 7u] = a * b;
            out[o + 8u] = -a;
        }";
    let p = program(source);
    let pairs: [(i32, i32); 8] = [
        (7, 0),
        (-7, 0),
        (i32::MIN, -1),
        (i32::MIN, 0),
        (-7, 32),
        (-7, 33),
        (1, 63),
        (i32::MAX, 2),
    ];
    // Independent model of WGSL's rules.
    let model = |a: i32, b: i32| -> [i32; 9] {
        let s = (b as u32) % 32;
        [
            if b == 0 { a } else { a.wrapping_div(b) },
            if b == 0 { 0 } else { a.wrapping_rem(b) },
            if b == 0 {
                a
            } else {
                ((a as u32) / (b as u32)) as i32
            },
            if b == 0 {
                0
            } else {
                ((a as u32) % (b as u32)) as i32
            },
            ((a as u32) << s) as i32,
            a >> s,
            ((a as u32) >> s) as i32,
            a.wrapping_mul(b),
            a.wrapping_neg(),
        ]
    };
    let words: Vec<u32> = pairs
        .iter()
        .flat_map(|&(a, b)| [a as u32, b as u32])
        .collect();
    let buffers = [
        Buffer::from_u32(0, 0, &words),
        Buffer::zeroed(0, 1, 4 * 9 * pairs.len()),
    ];
    let out = &run(&p, &buffers, [2, 1, 1], MathMode::default())[1];
    for (i, &(a, b)) in pairs.iter().enumerate() {
        let got: Vec<i32> = out[i * 9..i * 9 + 9].iter().map(|&w| w as i32).collect();
        assert_eq!(got, model(a, b), "a = {a}, b = {b}");
    }
    // The hand-derived headline values.
    assert_eq!(out[2 * 9] as i32, i32::MIN, "i32::MIN / -1");
    assert_eq!(out[2 * 9 + 1], 0, "i32::MIN % -1");
    assert_eq!(out[4 * 9 + 4] as i32, -7, "-7 << 32 == -7 << 0");
    assert_eq!(out[5 * 9 + 5] as i32, -4, "-7 >> 33 == -7 >> 1");
}

// ---------------------------------------------------------------------------
// Vectors: tiny and huge lengths, cancellation
// ---------------------------------------------------------------------------

/// `normalize(v)` and `length(v)` of `vec3(a, b, c)` in every mode.
fn normalize_length(cases: &[[f32; 3]]) -> Vec<(MathMode, Vec<Vec<u32>>)> {
    run_cases(
        "let v = vec3<f32>(a, b, c);
        let n = normalize(v);
        out[o] = bitcast<u32>(n.x);
        out[o + 1u] = bitcast<u32>(n.y);
        out[o + 2u] = bitcast<u32>(n.z);
        out[o + 3u] = bitcast<u32>(length(v));
        out[o + 4u] = bitcast<u32>(length(vec2<f32>(a, b)));",
        5,
        cases,
    )
}

#[test]
fn length_and_normalize_of_tiny_and_huge_vectors() {
    // (1, 2, 2) * s has length 3 * s: no spurious Inf for s up to 1e30 or
    // NaN for s down to the subnormals, in every mode (wgsim scales by a
    // power of two before the dot product).
    let scales = [1e-45f64, 1e-40, 1e-30, 1e-20, 1.0, 1e20, 1e30, 1e38];
    let cases: Vec<[f32; 3]> = scales
        .iter()
        .map(|&s| [s as f32, (2.0 * s) as f32, (2.0 * s) as f32])
        .collect();
    for (mode, got) in normalize_length(&cases) {
        for (case, g) in cases.iter().zip(&got) {
            let v: Vec<f64> = case.iter().map(|&x| x as f64).collect();
            let len = (v[0] * v[0] + v[1] * v[1] + v[2] * v[2]).sqrt();
            let len2 = (v[0] * v[0] + v[1] * v[1]).sqrt();
            let f = |k: usize| f32::from_bits(g[k]) as f64;
            // length: the plain formula's bound, 2 ULP (dot: 2 roundings of
            // relative EPS/2 halved by the sqrt, sqrt: 0.5 ULP), plus one
            // subnormal ULP where the result is subnormal.
            let tol = |l: f64| 2.0 * ulp(l) + if l < 1e-38 { 2f64.powi(-149) } else { 0.0 };
            assert!(
                (f(3) - len).abs() <= tol(len),
                "{mode:?} {case:?}: {}",
                f(3)
            );
            assert!(
                (f(4) - len2).abs() <= tol(len2),
                "{mode:?} {case:?}: {}",
                f(4)
            );
            for (k, &c) in v.iter().enumerate() {
                let want = c / len;
                assert!(
                    (f(k) - want).abs() <= 4.0 * EPS,
                    "{mode:?} {case:?}: {}",
                    f(k)
                );
            }
        }
    }
}

/// `x`, `y` and `xs` from three finite floats of any magnitude up to `1e18`
/// (so products stay finite).
fn moderate() -> impl Strategy<Value = f32> {
    (any::<bool>(), -60i32..60, 1.0f32..2.0).prop_map(|(neg, e, m)| {
        let v = m * 2f32.powi(e);
        if neg {
            -v
        } else {
            v
        }
    })
}

proptest! {
    #![proptest_config(config(24))]

    /// `cross(x, y)` components are `x[i]*y[j] - x[j]*y[i]` with three
    /// roundings, so against the exact value from the same `f32` inputs the
    /// error is at most `EPS/2 * (|x[i]*y[j]| + |x[j]*y[i]|)` (the products)
    /// plus half an ULP of the result, even for nearly parallel vectors
    /// whose components cancel catastrophically.
    #[test]
    fn cross_error_is_bounded_by_its_products(
        x in prop::array::uniform3(moderate()),
        t in prop::array::uniform3(-1e-3f32..1e-3),
    ) {
        // y nearly parallel to x.
        let y = [x[0] * (1.0 + t[0]), x[1] * (1.0 + t[1]), x[2] * (1.0 + t[2])];
        let body = "let r = cross(vec3<f32>(xs[0], xs[1], xs[2]), vec3<f32>(a, b, c));
            out[o] = bitcast<u32>(r.x);
            out[o + 1u] = bitcast<u32>(r.y);
            out[o + 2u] = bitcast<u32>(r.z);";
        // Case 0 is x (so xs[0..3] = x), case 1 is y.
        let results = run_cases(body, 3, &[x, y]);
        let (xd, yd) = (x.map(|v| v as f64), y.map(|v| v as f64));
        for (mode, got) in &results {
            for (c, (i, j)) in [(1, 2), (2, 0), (0, 1)].into_iter().enumerate() {
                let (p, q) = (xd[i] * yd[j], xd[j] * yd[i]);
                let exact = p - q;
                let tol = EPS / 2.0 * (p.abs() + q.abs()) * (1.0 + EPS) + ulp(exact) / 2.0;
                let g = f32::from_bits(got[1][c]) as f64;
                prop_assert!((g - exact).abs() <= tol, "{:?} {} vs {}", mode, g, exact);
            }
        }
    }

    /// `distance(x, y)` of nearby points: the differences are exact
    /// (Sterbenz), so the result is within 2 ULP of the `f64` distance of
    /// the same `f32` inputs however close the points are.
    #[test]
    fn distance_of_nearby_points_has_no_cancellation_error(
        x in prop::array::uniform3(moderate()),
        d in prop::array::uniform3(-1000i32..1000),
    ) {
        // y = x moved by a few ULP per component.
        // (Adding to the bits moves the magnitude; |x| >= 2^-60 keeps the
        // sign.)
        let y = [0, 1, 2].map(|k| f32::from_bits((x[k].to_bits() as i64 + d[k] as i64) as u32));
        let body = "out[o] = bitcast<u32>(distance(vec3<f32>(xs[0], xs[1], xs[2]), vec3<f32>(a, b, c)));";
        let results = run_cases(body, 1, &[x, y]);
        let diff: Vec<f64> = (0..3).map(|k| x[k] as f64 - y[k] as f64).collect();
        let exact = diff.iter().map(|v| v * v).sum::<f64>().sqrt();
        for (mode, got) in &results {
            let g = f32::from_bits(got[1][0]) as f64;
            prop_assert!((g - exact).abs() <= 2.0 * ulp(exact), "{:?} {} vs {}", mode, g, exact);
        }
    }

    /// `mix(x, y, 0) == x` and `mix(x, y, 1) == y` exactly for finite
    /// inputs (`x * 1 + y * 0`, `x * 0 + y * 1`).
    #[test]
    fn mix_is_exact_at_its_ends(x in moderate(), y in moderate()) {
        let body = "out[o] = bitcast<u32>(mix(a, b, 0.0 * c));
            out[o + 1u] = bitcast<u32>(mix(a, b, c));";
        let results = run_cases(body, 2, &[[x, y, 1.0]]);
        for (mode, got) in &results {
            prop_assert_eq!(got[0][0], x.to_bits(), "{:?}", mode);
            prop_assert_eq!(got[0][1], y.to_bits(), "{:?}", mode);
        }
    }
}

// ---------------------------------------------------------------------------
// Accumulation
// ---------------------------------------------------------------------------

#[test]
fn long_sum_of_small_values() {
    // 100000 additions of 1e-4 in f32: the same bits as Rust's f32 sum in
    // the same order (additions are correctly rounded in every mode), and
    // within the classic bound n * EPS/2 * sum ≈ 0.06 of the exact 10 (the
    // real error is about 6.3e-3, a property of f32 summation, not of wgsim).
    let source = "
        @group(0) @binding(0) var<storage, read> step: array<f32, 1>;
        @group(0) @binding(1) var<storage, read_write> out: array<f32, 1>;
        @compute @workgroup_size(1)
        fn main() {
            var s = 0.0;
            for (var i = 0u; i < 100000u; i++) { s += step[0]; }
            out[0] = s;
        }";
    let p = program(source);
    let mut model = 0.0f32;
    for _ in 0..100_000 {
        model += 1e-4f32;
    }
    let buffers = [f32_buffer(0, &[1e-4]), Buffer::zeroed(0, 1, 4)];
    for mode in modes() {
        // Width 1 only: one invocation, and the loop is long.
        let mut bufs = buffers.to_vec();
        let options = ComputeOptions {
            warp_size: 1,
            math: mode,
            ..ComputeOptions::default()
        };
        dispatch(&p, &mut bufs, [1, 1, 1], &options).unwrap();
        let got = f32::from_bits(bufs[1].words()[0]);
        assert_eq!(got.to_bits(), model.to_bits(), "{mode:?}");
        let bound = 100_000.0 * EPS / 2.0 * 10.0;
        assert!((got as f64 - 10.0).abs() <= bound, "{mode:?}: {got}");
    }
}

/// The Mandelbrot escape of `c` in `f64`: the iteration count (up to
/// `limit`) and the smooth count `n + 1 - log2(log2(|z|))` at escape.
fn mandelbrot_f64(cx: f64, cy: f64, limit: u32) -> (u32, f64) {
    let (mut x, mut y, mut n) = (0.0f64, 0.0f64, 0u32);
    while n < limit && x * x + y * y <= 256.0 {
        (x, y) = (x * x - y * y + cx, 2.0 * x * y + cy);
        n += 1;
    }
    let smooth = n as f64 + 1.0 - (0.5 * (x * x + y * y).log2()).log2();
    (n, smooth)
}

#[test]
fn mandelbrot_escape_counts_against_f64() {
    // A 32 x 32 grid over [-2, 1] x [-1.5, 1.5], 200 iterations, bailout
    // |z|² > 256 so the smooth count is well defined. The f32 iteration
    // follows the f64 one until rounding differences grow chaotically near
    // the set's boundary: there the counts may differ, elsewhere they are
    // equal. Stated bound: at most 2% of the points (measured: 2 of 1024,
    // in every mode: the iteration uses only correctly rounded operations)
    // differ in count, and where counts agree the smooth count (which uses
    // log2, so the precision mode matters) is within the mode's bound.
    let source = "
        @group(0) @binding(0) var<storage, read_write> out: array<f32>;
        @compute @workgroup_size(8, 8)
        fn main(@builtin(global_invocation_id) id: vec3<u32>) {
            let c = vec2<f32>(f32(id.x) / 32.0 * 3.0 - 2.0, f32(id.y) / 32.0 * 3.0 - 1.5);
            var z = vec2<f32>(0.0);
            var n = 0u;
            while (n < 200u && dot(z, z) <= 256.0) {
                z = vec2<f32>(z.x * z.x - z.y * z.y + c.x, 2.0 * z.x * z.y + c.y);
                n++;
            }
            let i = id.y * 32u + id.x;
            out[2u * i] = f32(n);
            out[2u * i + 1u] = f32(n) + 1.0 - log2(0.5 * log2(dot(z, z)));
        }";
    let p = program(source);
    let buffers = [Buffer::zeroed(0, 0, 4 * 2 * 32 * 32)];
    for mode in modes() {
        let out = &run(&p, &buffers, [4, 4, 1], mode)[0];
        let (mut differ, mut worst) = (0, 0.0f64);
        for y in 0..32u32 {
            for x in 0..32u32 {
                let cx = (x as f32 / 32.0 * 3.0 - 2.0) as f64;
                let cy = (y as f32 / 32.0 * 3.0 - 1.5) as f64;
                let (n, smooth) = mandelbrot_f64(cx, cy, 200);
                let i = (y * 32 + x) as usize;
                let got_n = f32::from_bits(out[2 * i]) as u32;
                if got_n != n {
                    differ += 1;
                } else if n < 200 {
                    let got = f32::from_bits(out[2 * i + 1]) as f64;
                    worst = worst.max((got - smooth).abs());
                }
            }
        }
        assert!(differ * 100 <= 2 * 1024, "{mode:?}: {differ} counts differ");
        // The smooth count inherits the iterate's own rounding (f32 against
        // f64, amplified near the boundary: measured 9.1e-3 in every mode
        // but fast) plus log2's error: spec's 3 ULP is negligible; fast's
        // 8e-3 absolute on each of the two logs (the inner one divided by
        // about 4 by the outer) adds up to 1e-2 (measured 1.3e-2 in all).
        let allowed = if mode.precision == Precision::Fast {
            3e-2
        } else {
            2e-2
        };
        assert!(worst <= allowed, "{mode:?}: smooth count off by {worst}");
    }
}

#[test]
fn repeated_renormalisation_keeps_unit_length() {
    // n = normalize(n + 1e-3 * p(i)) 2000 times, p from sin/cos. The
    // length stays within 4 EPS of 1 in every mode (each normalize is a
    // few correctly rounded operations), and the direction stays within
    // 2000 * (4 EPS + 1e-3 * the mode's sin error) of the f64 iteration
    // (a worst case with no cancellation; measured 6e-8 in exact and spec,
    // 2e-5 in fast).
    let source = "
        @group(0) @binding(0) var<storage, read_write> out: array<f32, 4>;
        @compute @workgroup_size(1)
        fn main() {
            var n = vec3<f32>(0.0, 0.0, 1.0);
            for (var i = 0u; i < 2000u; i++) {
                let t = f32(i);
                let p = vec3<f32>(sin(t * 0.1), cos(t * 0.37), sin(t * 1.3 + 0.5));
                n = normalize(n + 1e-3 * p);
            }
            out[0] = n.x;
            out[1] = n.y;
            out[2] = n.z;
            out[3] = length(n);
        }";
    let p = program(source);
    let mut reference = [0.0f64, 0.0, 1.0];
    for i in 0..2000 {
        let t = i as f32 as f64;
        let q = [
            (t * 0.1f32 as f64).sin(),
            (t * 0.37f32 as f64).cos(),
            (t * 1.3f32 as f64 + 0.5).sin(),
        ];
        let m = [0, 1, 2].map(|k| reference[k] + 1e-3f32 as f64 * q[k]);
        let l = (m[0] * m[0] + m[1] * m[1] + m[2] * m[2]).sqrt();
        reference = m.map(|v| v / l);
    }
    for mode in modes() {
        let mut bufs = [Buffer::zeroed(0, 0, 16)];
        let options = ComputeOptions {
            warp_size: 1,
            math: mode,
            ..ComputeOptions::default()
        };
        dispatch(&p, &mut bufs, [1, 1, 1], &options).unwrap();
        let out: Vec<f64> = bufs[0]
            .words()
            .iter()
            .map(|&w| f32::from_bits(w) as f64)
            .collect();
        assert!(
            (out[3] - 1.0).abs() <= 4.0 * EPS,
            "{mode:?}: length {}",
            out[3]
        );
        // sin/cos of arguments up to 2600 rad: WGSL bounds them only on
        // [-π, π]; wgsim's spec and exact reduce the argument accurately,
        // fast to within its 5e-3.
        let sin_err = match mode.precision {
            Precision::Fast => 5e-3,
            _ => 2f64.powi(-11),
        };
        let allowed = 2000.0 * (4.0 * EPS + 1e-3 * sin_err);
        let drift = (0..3)
            .map(|k| (out[k] - reference[k]).abs())
            .fold(0.0, f64::max);
        assert!(drift <= allowed, "{mode:?}: drift {drift} > {allowed}");
    }
}

// ---------------------------------------------------------------------------
// Conversions
// ---------------------------------------------------------------------------

#[test]
fn float_to_integer_conversion_clamps() {
    // WGSL: clamp to the target's range, then truncate toward zero; the
    // range ends are the largest f32 values inside it (2147483520 for i32,
    // 4294967040 for u32); NaN is indeterminate, wgsim gives 0.
    let body = "out[o] = bitcast<u32>(i32(a));
        out[o + 1u] = u32(a);
        out[o + 2u] = bitcast<u32>(f32(bitcast<i32>(bitcast<u32>(b))));";
    let cases = [
        [1e20, 0.0, 0.0],
        [-1e20, 0.0, 0.0],
        [2147483648.0, 0.0, 0.0],
        [-2147483904.0, 0.0, 0.0],
        [-1.0, 0.0, 0.0],
        [-0.9, 0.0, 0.0],
        [4294967296.0, 0.0, 0.0],
        [NAN, 0.0, 0.0],
        [INF, 0.0, 0.0],
        [-INF, 0.0, 0.0],
        [2.9, f32::from_bits(i32::MAX as u32), 0.0],
    ];
    let want: [(i32, u32); 11] = [
        (2147483520, 4294967040),
        (i32::MIN, 0),
        (2147483520, 2147483648),
        (i32::MIN, 0),
        (-1, 0),
        (0, 0),
        (2147483520, 4294967040),
        (0, 0),
        (2147483520, 4294967040),
        (i32::MIN, 0),
        (2, 2),
    ];
    for (mode, got) in run_cases(body, 3, &cases) {
        for (i, (g, w)) in got.iter().zip(&want).enumerate() {
            assert_eq!((g[0] as i32, g[1]), *w, "{mode:?} case {:?}", cases[i]);
        }
        // f32(i32::MAX) rounds to 2^31.
        assert_eq!(f32::from_bits(got[10][2]), 2147483648.0, "{mode:?}");
    }
}
