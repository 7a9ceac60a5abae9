//! Integer, float and bit arithmetic, conversions and the float built-ins in every math mode.

use super::*;

#[test]
fn math_modes_change_only_what_they_say() {
    use crate::precision::{self, Precision};
    let sin = program(
        vec![Op::Math1 {
            f: Math1::Sin,
            dst: Reg(1),
            a: Reg(0),
        }],
        2,
        vec![],
    );
    let xs = [0.1f32, 1.0, 1.5, -2.5, 3.0];
    let mode = |precision, flush_denormals| MathMode {
        precision,
        flush_denormals,
    };
    let spec = run_mode(&sin, &xs, MathMode::default());
    let fast = run_mode(&sin, &xs, mode(Precision::Fast, false));
    let exact = run_mode(&sin, &xs, mode(Precision::Exact, false));
    for (i, &x) in xs.iter().enumerate() {
        assert_eq!(spec[i], math::sin(x));
        assert_eq!(fast[i], precision::fast_sin(x));
        assert_eq!(exact[i], (x as f64).sin() as f32);
    }
    assert_ne!(spec, fast);
    // Flushing: a subnormal input of floor, and sin of a subnormal.
    let tiny = f32::from_bits(5);
    let floor = program(
        vec![Op::Math1 {
            f: Math1::Floor,
            dst: Reg(1),
            a: Reg(0),
        }],
        2,
        vec![],
    );
    let out = run_mode(&floor, &[-tiny, 2.5], mode(Precision::Spec, true));
    assert_eq!((out[0].to_bits(), out[1]), (0x8000_0000, 2.0));
    assert_eq!(run_mode(&floor, &[-tiny], MathMode::default())[0], -1.0);
    assert_eq!(run_mode(&sin, &[tiny], mode(Precision::Spec, true))[0], 0.0);
    assert_eq!(run_mode(&sin, &[tiny], MathMode::default())[0], tiny);
    // pow under the fast mode.
    let pow = program(
        vec![Op::Math2 {
            f: Math2::Pow,
            dst: Reg(1),
            a: Reg(0),
            b: Reg(2),
        }],
        3,
        vec![(Reg(2), 3.0f32.to_bits())],
    );
    // frexp's exponent is an integer: flushing leaves it alone (bits 1
    // would otherwise read as a subnormal float).
    let exp = program(
        vec![Op::Math1 {
            f: Math1::FrexpExp,
            dst: Reg(1),
            a: Reg(0),
        }],
        2,
        vec![],
    );
    let out = run_mode(&exp, &[1.0, 3.75, 0.25, tiny], mode(Precision::Spec, true));
    let got: Vec<i32> = out.iter().map(|x| x.to_bits() as i32).collect();
    assert_eq!(got, [1, 2, -1, 0]);
    let fast = run_mode(&pow, &[3.0], mode(Precision::Fast, false))[0];
    assert!((fast - 27.0).abs() < 0.5 && fast != 27.0, "{fast}");
    assert_eq!(
        run_mode(&pow, &[3.0], mode(Precision::Exact, false))[0],
        27.0
    );
}

#[test]
fn integer_ops_follow_wgsl() {
    // r0 = a (per lane), r1 = b (constant per program), r2 = result.
    type Case = (fn(Reg, Reg, Reg) -> Op, fn(u32, u32) -> u32);
    let cases: Vec<Case> = vec![
        (
            |d, a, b| Op::IAdd { dst: d, a, b },
            |x, y| x.wrapping_add(y),
        ),
        (
            |d, a, b| Op::ISub { dst: d, a, b },
            |x, y| x.wrapping_sub(y),
        ),
        (
            |d, a, b| Op::IMul { dst: d, a, b },
            |x, y| x.wrapping_mul(y),
        ),
        (
            |d, a, b| Op::SDiv { dst: d, a, b },
            |x, y| {
                let (x, y) = (x as i32, y as i32);
                if y == 0 || (x == i32::MIN && y == -1) {
                    x as u32
                } else {
                    (x / y) as u32
                }
            },
        ),
        (
            |d, a, b| Op::SRem { dst: d, a, b },
            |x, y| {
                let (x, y) = (x as i32, y as i32);
                if y == 0 || (x == i32::MIN && y == -1) {
                    0
                } else {
                    (x % y) as u32
                }
            },
        ),
        (
            |d, a, b| Op::UDiv { dst: d, a, b },
            |x, y| x.checked_div(y).unwrap_or(x),
        ),
        (
            |d, a, b| Op::URem { dst: d, a, b },
            |x, y| if y == 0 { 0 } else { x % y },
        ),
        (|d, a, b| Op::Shl { dst: d, a, b }, |x, y| x << (y % 32)),
        (|d, a, b| Op::ShrU { dst: d, a, b }, |x, y| x >> (y % 32)),
        (
            |d, a, b| Op::ShrS { dst: d, a, b },
            |x, y| ((x as i32) >> (y % 32)) as u32,
        ),
        (
            |d, a, b| Op::SMin { dst: d, a, b },
            |x, y| (x as i32).min(y as i32) as u32,
        ),
        (|d, a, b| Op::UMax { dst: d, a, b }, |x, y| x.max(y)),
        (
            |d, a, b| Op::SLt { dst: d, a, b },
            |x, y| ((x as i32) < (y as i32)) as u32,
        ),
        (|d, a, b| Op::ULe { dst: d, a, b }, |x, y| (x <= y) as u32),
    ];
    for (make, reference) in cases {
        for &b in &EDGE {
            let p = program(vec![make(Reg(2), Reg(0), Reg(1))], 3, vec![(Reg(1), b)]);
            let (got, _) = run_all(&p, &EDGE, Reg(2), &mut vec![]);
            let want: Vec<u32> = EDGE.iter().map(|&a| reference(a, b)).collect();
            assert_eq!(
                got,
                want,
                "{:?} with b = {b:#x}",
                make(Reg(2), Reg(0), Reg(1))
            );
        }
    }
}

#[test]
fn float_to_int_conversion_clamps() {
    let inputs: Vec<u32> = [
        1e20f32,
        -1e20,
        -1.0,
        3.9,
        -3.9,
        f32::NAN,
        f32::INFINITY,
        2147483520.0,
    ]
    .iter()
    .map(|x| x.to_bits())
    .collect();
    let p = program(
        vec![Op::F2S {
            dst: Reg(1),
            a: Reg(0),
        }],
        2,
        vec![],
    );
    let (got, _) = run_all(&p, &inputs, Reg(1), &mut vec![]);
    let got: Vec<i32> = got.iter().map(|&x| x as i32).collect();
    assert_eq!(
        got,
        [2147483520, i32::MIN, -1, 3, -3, 0, 2147483520, 2147483520]
    );
    let p = program(
        vec![Op::F2U {
            dst: Reg(1),
            a: Reg(0),
        }],
        2,
        vec![],
    );
    let (got, _) = run_all(&p, &inputs, Reg(1), &mut vec![]);
    assert_eq!(got, [4294967040, 0, 0, 3, 0, 0, 4294967040, 2147483520]);
}

/// Each `Math1`/`Math2` function is wired to the right implementation:
/// checked against `f64` references on a few in-domain inputs.
#[test]
fn math_functions_are_wired_to_their_formulas() {
    let xs = [0.3f32, 0.7, -0.4, 0.95, -0.05];
    type R = fn(f64) -> f64;
    let cases: [(Math1, R); 27] = [
        (Math1::Sin, f64::sin),
        (Math1::Cos, f64::cos),
        (Math1::Tan, f64::tan),
        (Math1::Asin, f64::asin),
        (Math1::Acos, f64::acos),
        (Math1::Atan, f64::atan),
        (Math1::Sinh, f64::sinh),
        (Math1::Cosh, f64::cosh),
        (Math1::Tanh, f64::tanh),
        (Math1::Asinh, f64::asinh),
        (Math1::Acosh, |x| (x + 1.5).acosh()),
        (Math1::Atanh, f64::atanh),
        (Math1::Exp, f64::exp),
        (Math1::Exp2, f64::exp2),
        (Math1::Log, |x| x.abs().ln()),
        (Math1::Log2, |x| x.abs().log2()),
        (Math1::Sqrt, |x| x.abs().sqrt()),
        (Math1::InverseSqrt, |x| 1.0 / x.abs().sqrt()),
        (Math1::Floor, f64::floor),
        (Math1::Ceil, f64::ceil),
        (Math1::Round, f64::round_ties_even),
        (Math1::Trunc, f64::trunc),
        (Math1::Fract, |x| x - x.floor()),
        (Math1::Sign, f64::signum),
        (Math1::Saturate, |x| x.clamp(0.0, 1.0)),
        (Math1::Degrees, f64::to_degrees),
        (Math1::Radians, f64::to_radians),
    ];
    for (func, reference) in cases {
        // Shift or fold inputs into the function's domain where needed.
        let input = |x: f32| match func {
            Math1::Acosh => x + 1.5,
            Math1::Log | Math1::Log2 | Math1::Sqrt | Math1::InverseSqrt => x.abs(),
            _ => x,
        };
        let inputs: Vec<u32> = xs.iter().map(|&x| input(x).to_bits()).collect();
        let p = program(
            vec![Op::Math1 {
                f: func,
                dst: Reg(1),
                a: Reg(0),
            }],
            2,
            vec![],
        );
        let (got, _) = run_all(&p, &inputs, Reg(1), &mut vec![]);
        for (&x, g) in xs.iter().zip(got) {
            let want = reference(x as f64);
            let g = f32::from_bits(g) as f64;
            assert!(
                (g - want).abs() <= 1e-5 * want.abs().max(1.0),
                "{func:?}({x}) = {g}, want {want}"
            );
        }
    }
    let p = program(
        vec![Op::Math2 {
            f: Math2::Atan2,
            dst: Reg(2),
            a: Reg(0),
            b: Reg(1),
        }],
        3,
        vec![(Reg(1), 2.0f32.to_bits())],
    );
    let (got, _) = run_all(&p, &[1.0f32.to_bits()], Reg(2), &mut vec![]);
    assert!((f32::from_bits(got[0]) as f64 - 0.5f64.atan()).abs() < 1e-6);
    let p = program(
        vec![Op::Math2 {
            f: Math2::Step,
            dst: Reg(2),
            a: Reg(1),
            b: Reg(0),
        }],
        3,
        vec![(Reg(1), 0.5f32.to_bits())],
    );
    let (got, _) = run_all(
        &p,
        &[0.4f32.to_bits(), 0.5f32.to_bits()],
        Reg(2),
        &mut vec![],
    );
    assert_eq!(got, [0.0f32.to_bits(), 1.0f32.to_bits()]);
    let p = program(
        vec![Op::Math2 {
            f: Math2::Ldexp,
            dst: Reg(2),
            a: Reg(0),
            b: Reg(1),
        }],
        3,
        vec![(Reg(1), -3i32 as u32)],
    );
    let (got, _) = run_all(&p, &[12.0f32.to_bits()], Reg(2), &mut vec![]);
    assert_eq!(f32::from_bits(got[0]), 1.5);
    let p = program(
        vec![Op::Math2 {
            f: Math2::Pow,
            dst: Reg(2),
            a: Reg(0),
            b: Reg(1),
        }],
        3,
        vec![(Reg(1), 3.0f32.to_bits())],
    );
    let (got, _) = run_all(&p, &[2.0f32.to_bits()], Reg(2), &mut vec![]);
    assert!((f32::from_bits(got[0]) - 8.0).abs() < 1e-5);
    for (func, x, want) in [
        (Math1::FrexpFract, 12.0f32, 0.75f32.to_bits()),
        (Math1::FrexpExp, 12.0, 4),
        (Math1::QuantizeToF16, 1.0 + 1e-4, 1.0f32.to_bits()),
    ] {
        let p = program(
            vec![Op::Math1 {
                f: func,
                dst: Reg(1),
                a: Reg(0),
            }],
            2,
            vec![],
        );
        assert_eq!(
            run_all(&p, &[x.to_bits()], Reg(1), &mut vec![]).0,
            [want],
            "{func:?}"
        );
    }
}

/// `FMulAdd` rounds twice, exactly like `FMul` then `FAdd` (unlike `Fma`).
#[test]
fn fmul_add_rounds_twice() {
    let a = 1.0f32 + f32::EPSILON; // (1 + 2^-23)^2 = 1 + 2^-22 + 2^-46
    let c = -(1.0f32 + 2.0 * f32::EPSILON);
    let consts = vec![(Reg(1), a.to_bits()), (Reg(2), c.to_bits())];
    let fused = program(
        vec![Op::FMulAdd {
            dst: Reg(3),
            a: Reg(0),
            b: Reg(1),
            c: Reg(2),
        }],
        4,
        consts.clone(),
    );
    let pair = program(
        vec![
            Op::FMul {
                dst: Reg(4),
                a: Reg(0),
                b: Reg(1),
            },
            Op::FAdd {
                dst: Reg(3),
                a: Reg(4),
                b: Reg(2),
            },
        ],
        5,
        consts.clone(),
    );
    let fma = program(
        vec![Op::Fma {
            dst: Reg(3),
            a: Reg(0),
            b: Reg(1),
            c: Reg(2),
        }],
        4,
        consts,
    );
    let x = [a.to_bits()];
    let got = run_all(&fused, &x, Reg(3), &mut vec![]).0;
    assert_eq!(got, run_all(&pair, &x, Reg(3), &mut vec![]).0);
    assert_eq!(f32::from_bits(got[0]), 0.0);
    assert_eq!(
        f32::from_bits(run_all(&fma, &x, Reg(3), &mut vec![]).0[0]),
        2f32.powi(-46)
    );
}

#[test]
fn float_arithmetic_is_ieee() {
    let a = [1.5f32, -0.0, f32::INFINITY, 1e-45, 3.0];
    let b = [2.25f32, 0.0, f32::INFINITY, 2.0, 0.0];
    for (op, reference) in [
        (
            Op::FAdd {
                dst: Reg(2),
                a: Reg(0),
                b: Reg(1),
            },
            (|x: f32, y: f32| x + y) as fn(f32, f32) -> f32,
        ),
        (
            Op::FSub {
                dst: Reg(2),
                a: Reg(0),
                b: Reg(1),
            },
            |x, y| x - y,
        ),
        (
            Op::FMul {
                dst: Reg(2),
                a: Reg(0),
                b: Reg(1),
            },
            |x, y| x * y,
        ),
        (
            Op::FDiv {
                dst: Reg(2),
                a: Reg(0),
                b: Reg(1),
            },
            |x, y| x / y,
        ),
        (
            Op::FRem {
                dst: Reg(2),
                a: Reg(0),
                b: Reg(1),
            },
            |x, y| x - y * (x / y).trunc(),
        ),
        (
            Op::FMin {
                dst: Reg(2),
                a: Reg(0),
                b: Reg(1),
            },
            f32::min,
        ),
        (
            Op::FMax {
                dst: Reg(2),
                a: Reg(0),
                b: Reg(1),
            },
            f32::max,
        ),
    ] {
        for (&x, &y) in a.iter().zip(&b) {
            let p = program(vec![op], 3, vec![(Reg(1), y.to_bits())]);
            let got = run_all(&p, &[x.to_bits()], Reg(2), &mut vec![]).0[0];
            let want = reference(x, y);
            assert!(
                got == want.to_bits() || (want.is_nan() && f32::from_bits(got).is_nan()),
                "{op:?} {x} {y}"
            );
        }
    }
    let p = program(
        vec![
            Op::FNe {
                dst: Reg(2),
                a: Reg(0),
                b: Reg(1),
            },
            Op::FLt {
                dst: Reg(3),
                a: Reg(0),
                b: Reg(1),
            },
        ],
        4,
        vec![(Reg(1), f32::NAN.to_bits())],
    );
    let mut warp = Warp::new(&p, 1).unwrap();
    warp.start(1);
    warp.reg_mut(Reg(0))[0] = 1.0f32.to_bits();
    warp.run(&p, &[&[]], &ExecOptions::default()).unwrap();
    assert_eq!(
        (warp.reg(Reg(2))[0], warp.reg(Reg(3))[0]),
        (1, 0),
        "NaN: != is true, < is false"
    );
}

#[test]
fn bit_functions() {
    assert_eq!(extract_bits(0xf0, 4, 4, false), 0xf);
    assert_eq!(extract_bits(0xf0, 4, 4, true), 0xffff_ffff);
    assert_eq!(extract_bits(0x8000_0000, 0, 32, true), 0x8000_0000);
    assert_eq!(extract_bits(0xabcd, 40, 4, false), 0);
    assert_eq!(extract_bits(0xabcd, 30, 10, false), 0);
    assert_eq!(insert_bits(0xffff_ffff, 0, 8, 8), 0xffff_00ff);
    assert_eq!(insert_bits(0, 0xffff_ffff, 0, 32), 0xffff_ffff);
    assert_eq!(insert_bits(0x1234, 0xf, 32, 4), 0x1234);
    let fl = |x: u32| {
        let p = program(
            vec![Op::Bits {
                f: Bits1::FirstLeadingBitS,
                dst: Reg(1),
                a: Reg(0),
            }],
            2,
            vec![],
        );
        run_all(&p, &[x], Reg(1), &mut vec![]).0[0]
    };
    assert_eq!(fl(0), !0);
    assert_eq!(fl(!0), !0);
    assert_eq!(fl(1), 0);
    assert_eq!(fl(0x8000_0000), 30);
    assert_eq!(fl(0x7fff_ffff), 30);
}
