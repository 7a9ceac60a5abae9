//! A vector instruction computes exactly what its scalar instructions do in sequence, for every scalar kind, operand pattern and overlap of the ranges (a component may read what an earlier one wrote), at every width and under a partial exec mask (for `MovMasked`).

use super::*;

use crate::bytecode::{VecArgs, VecOp};
use proptest::prelude::*;

const KINDS: [VecOp; 19] = [
    VecOp::Mov,
    VecOp::MovMasked,
    VecOp::FAdd,
    VecOp::FSub,
    VecOp::FMul,
    VecOp::FDiv,
    VecOp::FMin,
    VecOp::FMax,
    VecOp::FMulAdd,
    VecOp::FNeg,
    VecOp::FAbs,
    VecOp::IAdd,
    VecOp::ISub,
    VecOp::IMul,
    VecOp::U2F,
    VecOp::S2F,
    VecOp::F2U,
    VecOp::F2S,
    VecOp::Select,
];
const REGS: u32 = 24;

/// Run `code` (plus `If` on r23 to mask lanes) on registers filled
/// from `init`; every register of every lane afterwards.
fn run(code: &[Op], init: &[u32], width: usize, active: u64) -> Vec<u32> {
    let mut body = vec![Op::If {
        cond: Reg(REGS - 1),
        else_pc: code.len() as Pc + 1,
    }];
    body.extend_from_slice(code);
    body.push(Op::EndIf);
    let p = program(body, REGS, vec![]);
    p.verify().unwrap();
    let mut warp = Warp::new(&p, width).unwrap();
    warp.start(lane_mask(width));
    for r in 0..REGS {
        for l in 0..width {
            let v = init[(r as usize * 64 + l) % init.len()];
            warp.reg_mut(Reg(r))[l] = if r == REGS - 1 {
                (active >> l & 1) as u32
            } else {
                v
            };
        }
    }
    warp.run(&p, &[&[]], &ExecOptions::default()).unwrap();
    (0..REGS).flat_map(|r| warp.reg(Reg(r)).to_vec()).collect()
}

proptest! {
    #[test]
    fn equals_its_scalar_sequence(
        kind in 0..KINDS.len(),
        n in 1u8..=8,
        splat in 0u8..8,
        dst in 0u32..8,
        ops in proptest::array::uniform3(0u32..8),
        init in proptest::collection::vec(prop_oneof![
            any::<u32>(),
            (-100f32..100.0).prop_map(f32::to_bits),
            Just(f32::NAN.to_bits()),
            Just(0u32),
        ], 1..200),
        active in any::<u64>(),
    ) {
        let f = KINDS[kind];
        let splat = splat & ((1 << f.arity()) - 1);
        let [a, b, c] = ops.map(Reg);
        let vector = [Op::vector(f, VecArgs { n, splat, dst: Reg(dst), a, b, c })];
        let reg = |bit: u8, r: Reg, k: u32| if splat >> bit & 1 == 1 { r } else { r.offset(k) };
        let scalars: Vec<Op> = (0..n as u32)
            .map(|k| f.scalar(Reg(dst).offset(k), reg(0, a, k), reg(1, b, k), reg(2, c, k)))
            .collect();
        for width in [1, 4, 32, 64] {
            let want = run(&scalars, &init, width, active);
            let got = run(&vector, &init, width, active);
            // NaN payloads are not specified: every NaN is equal.
            let canon = |v: Vec<u32>| -> Vec<u32> {
                v.into_iter().map(|b| if f32::from_bits(b).is_nan() { 1 } else { b }).collect()
            };
            prop_assert_eq!(canon(want), canon(got), "{:?} width {}", vector[0], width);
        }
    }
}

#[test]
fn scalar_and_of_are_inverses() {
    for f in KINDS {
        let op = f.scalar(Reg(1), Reg(2), Reg(3), Reg(4));
        let (g, dst, ops) = VecOp::of(&op).unwrap();
        assert_eq!((g, dst), (f, Reg(1)));
        assert_eq!(g.scalar(dst, ops[0], ops[1], ops[2]), op);
    }
}

#[test]
fn the_verifier_rejects_bad_vectors() {
    let v = |n, splat, b| {
        let args = VecArgs {
            n,
            splat,
            dst: Reg(0),
            a: Reg(1),
            b: Reg(b),
            c: Reg(0),
        };
        Op::vector(VecOp::FAdd, args)
    };
    let bad = [v(0, 0, 2), v(2, 4, 2), v(4, 0, 13)];
    for op in bad {
        assert!(program(vec![op], 16, vec![]).verify().is_err(), "{op:?}");
    }
}
