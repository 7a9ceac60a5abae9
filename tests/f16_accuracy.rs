//! `f16` arithmetic against WGSL's accuracy table, over every `f16` input,
//! in every math mode.
//!
//! A shader applies the operators and built-ins below to each of the
//! 65536 `f16` bit patterns; each result is checked against an `f64`
//! reference of the same input with the `f16` column of WGSL's table
//! (correctly rounded operators exactly; `sin`/`cos` within 2^-7 on
//! [-π, π]; `exp`/`exp2` within 1 + 2|x| ULP of f16; `log`/`log2` within
//! 2^-7 on [0.5, 2] and 3 ULP outside; `inverseSqrt` 2 ULP, `atan` 5 ULP;
//! `sqrt` as inherited from `1.0 / inverseSqrt(x)`, 4.5 ULP; `tanh` within
//! 1e-5 or 1 ULP). wgsim computes each in `f32` with the run's precision
//! mode and rounds once, so `exact` and `spec` stay within these bounds,
//! and `fast` within its own documented `f32` bounds
//! (`wgsim_vm::precision::bound`) plus half an `f16` ULP for the final
//! rounding; a NaN in gives a NaN out. With denormals flushed, a subnormal input or result
//! may also be taken as zero (WGSL allows flushing anywhere).

use wgsim_compiler::{compile, CompileOptions, ShaderModule};
use wgsim_runtime::compute::{dispatch, Buffer, ComputeOptions};
use wgsim_vm::bytecode::Math1;
use wgsim_vm::precision::{self, Bound, MathMode, Precision};

const SHADER: &str = "
enable f16;

@group(0) @binding(0) var<storage, read> xs: array<f16>;
@group(0) @binding(1) var<storage, read_write> out: array<f16>;

@compute @workgroup_size(64)
fn main(@builtin(global_invocation_id) id: vec3<u32>) {
    let i = id.x;
    let x = xs[i];
    let o = 14u * i;
    out[o] = x + 1.0h;
    out[o + 1u] = x * 0.7h;
    out[o + 2u] = x / 3.0h;
    out[o + 3u] = sin(x);
    out[o + 4u] = cos(x);
    out[o + 5u] = exp(x);
    out[o + 6u] = exp2(x);
    out[o + 7u] = log(x);
    out[o + 8u] = log2(x);
    out[o + 9u] = sqrt(x);
    out[o + 10u] = inverseSqrt(x);
    out[o + 11u] = atan(x);
    out[o + 12u] = tanh(x);
    out[o + 13u] = x * x;
}
";

/// The results of the 14 operations, per input.
const OPS: usize = 14;

const NAMES: [&str; OPS] = [
    "x + 1",
    "x * 0.7",
    "x / 3",
    "sin",
    "cos",
    "exp",
    "exp2",
    "log",
    "log2",
    "sqrt",
    "inverseSqrt",
    "atan",
    "tanh",
    "x * x",
];

fn h(bits: u16) -> f64 {
    f64::from(half::f16::from_bits(bits).to_f32())
}

/// The distance between `f16`s around `x` (WGSL's ULP(x); the gap below
/// MAX beyond the finite range).
fn ulp(x: f64) -> f64 {
    let a = x.abs().min(65504.0);
    if a < 2f64.powi(-14) {
        return 2f64.powi(-24);
    }
    let e = a.log2().floor() as i32;
    // A power of two: the gap below it is half the gap above; ULP takes the
    // smaller distance between distinct values around x.
    let e = if 2f64.powi(e) == a { e - 1 } else { e };
    2f64.powi(e - 10).max(2f64.powi(-24))
}

/// `x` rounded to the nearest f16 (for the correctly rounded operations).
fn round16(x: f64) -> f64 {
    f64::from(half::f16::from_f64(x).to_f32())
}

/// The built-in of operation `op`, for those whose `fast` version is its own.
fn builtin(op: usize) -> Option<Math1> {
    Some(match op {
        3 => Math1::Sin,
        4 => Math1::Cos,
        5 => Math1::Exp,
        6 => Math1::Exp2,
        7 => Math1::Log,
        8 => Math1::Log2,
        10 => Math1::InverseSqrt,
        _ => return None,
    })
}

/// Why `got` is not an allowed result of operation `op` on `x` in `mode`,
/// if it is not.
fn check(op: usize, x: f64, got: f64, mode: MathMode) -> Option<String> {
    let flush = mode.flush_denormals;
    let pi = std::f64::consts::PI;
    let exact: f64 = match op {
        0 => x + 1.0,
        1 => x * h(half::f16::from_f32(0.7).to_bits()),
        2 => x / 3.0,
        3 => x.sin(),
        4 => x.cos(),
        5 => x.exp(),
        6 => x.exp2(),
        7 => x.ln(),
        8 => x.log2(),
        9 => x.sqrt(),
        10 => 1.0 / x.sqrt(),
        11 => x.atan(),
        12 => x.tanh(),
        _ => x * x,
    };
    if x.is_nan() {
        return (!got.is_nan()).then(|| "NaN in, not NaN out".into());
    }
    if exact.is_nan() || exact.is_infinite() || exact.abs() > 65504.0 {
        // A domain error or an overflow: accuracy is undefined there.
        return None;
    }
    if flush && exact.abs() < 2f64.powi(-14) && got == 0.0 {
        return None;
    }
    let (bound, what) = match op {
        0 | 1 | 13 => {
            let cr = round16(exact);
            return (got != cr && !(flush && cr.abs() < 2f64.powi(-14) && got == 0.0))
                .then(|| format!("{got} is not the correctly rounded {cr}"));
        }
        2 => (2.5 * ulp(exact), "2.5 ULP"),
        3 | 4 if x.abs() <= pi => (2f64.powi(-7), "2^-7"),
        3 | 4 => return None,
        5 | 6 => ((1.0 + 2.0 * x.abs()) * ulp(exact), "1 + 2|x| ULP"),
        7 | 8 if x <= 0.0 => return None,
        7 | 8 if (0.5..=2.0).contains(&x) => (2f64.powi(-7), "2^-7"),
        7 | 8 => (3.0 * ulp(exact), "3 ULP"),
        9 => (4.5 * ulp(exact), "4.5 ULP"),
        10 if x <= 0.0 => return None,
        10 => (2.0 * ulp(exact), "2 ULP"),
        11 => (5.0 * ulp(exact), "5 ULP"),
        _ => (ulp(exact).max(1e-5), "1e-5 or 1 ULP"),
    };
    // `fast`: its own f32 bound, then the rounding to f16.
    let fast = match builtin(op).and_then(|f| precision::bound(mode.precision, f)) {
        Some(b) if mode.precision == Precision::Fast => match b {
            Bound::Abs(e) => e + 0.5 * ulp(exact),
            Bound::Ulp(n) => n * f64::from(f32::EPSILON) * exact.abs() + 0.5 * ulp(exact),
            Bound::Rel(r) => r * exact.abs() + 0.5 * ulp(exact),
        },
        _ => 0.0,
    };
    ((got - exact).abs() > bound.max(fast)).then(|| {
        format!(
            "{got} is {:e} from {exact} (bound {what})",
            (got - exact).abs()
        )
    })
}

#[test]
fn f16_results_are_within_wgsls_f16_bounds_in_every_math_mode() {
    let module = ShaderModule::parse("f16_accuracy.wgsl", SHADER).unwrap();
    let program = compile(&module, None, &CompileOptions::default()).unwrap();
    let inputs: Vec<u8> = (0..=u16::MAX).flat_map(u16::to_le_bytes).collect();
    for flush_denormals in [false, true] {
        for precision in [Precision::Exact, Precision::Spec, Precision::Fast] {
            let mut buffers = vec![
                Buffer {
                    group: 0,
                    binding: 0,
                    data: inputs.clone(),
                },
                Buffer::zeroed(0, 1, 65536 * OPS * 2),
            ];
            let options = ComputeOptions {
                math: MathMode {
                    precision,
                    flush_denormals,
                },
                ..ComputeOptions::default()
            };
            dispatch(&program, &mut buffers, [1024, 1, 1], &options).unwrap();
            let out = &buffers[1].data;
            let mut failures = Vec::new();
            for bits in 0..=u16::MAX {
                let x = h(bits);
                for (op, name) in NAMES.iter().enumerate() {
                    let k = 2 * (OPS * bits as usize + op);
                    let got = h(u16::from_le_bytes([out[k], out[k + 1]]));
                    // With flushing, a subnormal input may be taken as zero.
                    let mode = MathMode {
                        precision,
                        flush_denormals,
                    };
                    let fails = |x: f64| check(op, x, got, mode);
                    let why = match fails(x) {
                        Some(_) if flush_denormals && x != 0.0 && x.abs() < 2f64.powi(-14) => {
                            fails(0.0f64.copysign(x)).and(fails(x))
                        }
                        other => other,
                    };
                    if let Some(why) = why {
                        failures.push(format!("{name}({x:e}): {why}"));
                    }
                }
            }
            assert!(
                failures.is_empty(),
                "{precision:?}, flush {flush_denormals}: {} results out of bounds, first: {:#?}",
                failures.len(),
                &failures[..failures.len().min(10)]
            );
        }
    }
}
