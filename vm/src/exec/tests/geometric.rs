//! `LengthScale`, `FDot`, `FLength` and `FNormalize` (the latter three give the bits of the instruction sequences they stand for, on random and special inputs, at every width and with denormal flushing).

use super::*;

/// The scale of `length`/`normalize`: a power of two bringing the
/// largest magnitude near 1, never overflowing or underflowing.
#[test]
fn length_scale_brings_the_largest_component_near_one() {
    let cases: [([f32; 3], f32); 7] = [
        ([1.0, -0.5, 0.25], 1.0),
        ([3e30, 1.0, -4e35], 2f32.powi(-118)),
        ([0.0, 0.0, 0.0], 2f32.powi(127)),
        ([1e-40, 0.0, -1e-42], 2f32.powi(127)),
        ([f32::MAX, 1.0, 1.0], 2f32.powi(-126)),
        ([1.0, f32::INFINITY, 1.0], 2f32.powi(-126)),
        ([f32::NAN, 1.0, 1.0], 2f32.powi(-126)),
    ];
    let code = vec![Op::LengthScale {
        dst: Reg(5),
        src: Reg(1),
        n: 3,
    }];
    for (v, want) in cases {
        let consts = (0..3)
            .map(|k| (Reg(1 + k), v[k as usize].to_bits()))
            .collect();
        let p = program(code.clone(), 6, consts);
        let got = run_all(&p, &[0], Reg(5), &mut vec![]).0;
        assert_eq!(f32::from_bits(got[0]), want, "{v:?}");
        let m = v.iter().fold(0f32, |m, c| m.max(c.abs()));
        if m.is_normal() && m < 2f32.powi(126) && !v.iter().any(|c| c.is_nan()) {
            assert!((1.0..2.0).contains(&(m * want)), "{v:?}");
        }
    }
}

use proptest::prelude::*;

/// Registers: `x` at 0..4, `y` at 4..8, results from 8.
fn expanded(n: u32) -> Vec<Op> {
    let (x, y) = (Reg(0), Reg(4));
    let mut code = vec![];
    let mut next = 20;
    let mut fresh = || {
        next += 1;
        Reg(next - 1)
    };
    // dot(x, y) into r8: products and sums, in order.
    let mut acc = fresh();
    code.push(Op::FMul {
        dst: acc,
        a: x,
        b: y,
    });
    for k in 1..n {
        let p = fresh();
        code.push(Op::FMul {
            dst: p,
            a: x.offset(k),
            b: y.offset(k),
        });
        let sum = fresh();
        code.push(Op::FAdd {
            dst: sum,
            a: acc,
            b: p,
        });
        acc = sum;
    }
    code.push(Op::Mov {
        dst: Reg(8),
        src: acc,
    });
    // s = LengthScale(x), v = x * s, len = sqrt(dot(v, v)).
    let s = fresh();
    code.push(Op::LengthScale {
        dst: s,
        src: x,
        n: n as u8,
    });
    let v: Vec<Reg> = (0..n).map(|_| fresh()).collect();
    for k in 0..n {
        code.push(Op::FMul {
            dst: v[k as usize],
            a: x.offset(k),
            b: s,
        });
    }
    let mut acc = fresh();
    code.push(Op::FMul {
        dst: acc,
        a: v[0],
        b: v[0],
    });
    for &vk in &v[1..] {
        let p = fresh();
        code.push(Op::FMul {
            dst: p,
            a: vk,
            b: vk,
        });
        let sum = fresh();
        code.push(Op::FAdd {
            dst: sum,
            a: acc,
            b: p,
        });
        acc = sum;
    }
    let len = fresh();
    code.push(Op::Math1 {
        f: Math1::Sqrt,
        dst: len,
        a: acc,
    });
    // length into r9, normalize into r10.. (`ONE` holds 1.0).
    code.push(Op::FDiv {
        dst: Reg(9),
        a: len,
        b: s,
    });
    let inv = fresh();
    code.push(Op::FDiv {
        dst: inv,
        a: ONE,
        b: len,
    });
    for k in 0..n {
        code.push(Op::FMul {
            dst: Reg(10 + k),
            a: v[k as usize],
            b: inv,
        });
    }
    code
}

/// The constant 1.0 of [`expanded`].
const ONE: Reg = Reg(63);

fn fused(n: u32) -> Vec<Op> {
    let n8 = n as u8;
    vec![
        Op::FDot {
            dst: Reg(8),
            a: Reg(0),
            b: Reg(4),
            n: n8,
        },
        Op::FLength {
            dst: Reg(9),
            src: Reg(0),
            n: n8,
        },
        Op::FNormalize {
            dst: Reg(10),
            src: Reg(0),
            n: n8,
        },
    ]
}

fn run(code: Vec<Op>, lanes: &[[u32; 8]], width: usize, flush: bool) -> Vec<[u32; 6]> {
    let p = program(code, 64, vec![(ONE, 1.0f32.to_bits())]);
    let mut out = vec![];
    for chunk in lanes.chunks(width) {
        let mut warp = Warp::new(&p, width).unwrap();
        warp.set_math_mode(MathMode {
            flush_denormals: flush,
            ..MathMode::default()
        });
        warp.start(lane_mask(chunk.len()));
        for (l, v) in chunk.iter().enumerate() {
            for (k, &bits) in v.iter().enumerate() {
                warp.reg_mut(Reg(k as u32))[l] = bits;
            }
        }
        warp.run(&p, &[&[]], &ExecOptions::default()).unwrap();
        for l in 0..chunk.len() {
            out.push(core::array::from_fn(|k| warp.reg(Reg(8 + k as u32))[l]));
        }
    }
    out
}

fn component() -> impl Strategy<Value = u32> {
    prop_oneof![
        any::<u32>(),
        (-1e3f32..1e3).prop_map(f32::to_bits),
        proptest::sample::select(vec![
            0.0f32,
            -0.0,
            1.0,
            -1.0,
            f32::MIN_POSITIVE,
            1e-45,
            -3e-39,
            1e-20,
            1e19,
            3e38,
            f32::MAX,
            f32::INFINITY,
            f32::NEG_INFINITY,
            f32::NAN,
        ])
        .prop_map(f32::to_bits),
    ]
}

proptest! {
    #[test]
    fn match_their_expansion(
        lanes in proptest::collection::vec(proptest::array::uniform8(component()), 1..70),
        n in 2u32..=4,
        flush in any::<bool>(),
    ) {
        for width in [1, 8, 32, 64] {
            let want = run(expanded(n), &lanes, width, flush);
            let got = run(fused(n), &lanes, width, flush);
            // NaN payloads are not specified (LLVM may commute a
            // product's operands): every NaN compares equal.
            let canon = |v: &[u32; 6]| {
                v.map(|b| if f32::from_bits(b).is_nan() { 0x7fc0_0000 } else { b })
            };
            for (l, (w, g)) in want.iter().zip(&got).enumerate() {
                // Results past `n` components are unwritten (zero) in both.
                prop_assert_eq!(canon(w), canon(g), "lane {} of {:?}, n {}, width {}", l, lanes[l], n, width);
            }
        }
    }
}

#[test]
fn the_verifier_rejects_other_sizes() {
    for n in [0u8, 1, 5] {
        let p = program(
            vec![Op::FDot {
                dst: Reg(8),
                a: Reg(0),
                b: Reg(4),
                n,
            }],
            16,
            vec![],
        );
        assert!(p.verify().is_err(), "n = {n}");
    }
}
