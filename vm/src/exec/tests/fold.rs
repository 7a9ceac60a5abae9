//! Constant folding ([`Op::fold_scalar`], what the compiler folds with)
//! gives the bits the interpreter computes, for every instruction the table
//! marks `fold`, on random and special operand bits (NaNs, infinities,
//! subnormals, signed zeros, `i32::MIN`...), in the default math mode.

use crate::bytecode::op::foldable;
use crate::bytecode::{DebugInfo, FunctionInfo, Op, Program, Reg, SourceLoc, Stage};
use crate::exec::{ExecOptions, Warp};
use proptest::prelude::*;

const LANES: usize = 8;

fn program(op: Op) -> Program {
    let code = vec![op, Op::End];
    Program {
        entry: "fold".into(),
        stage: Stage::Compute,
        workgroup_size: [1, 1, 1],
        num_regs: 4,
        constants: vec![],
        inputs: vec![],
        outputs: vec![],
        memories: vec![],
        textures: vec![],
        samplers: vec![],
        image_ops: vec![],
        uses_derivatives: false,
        functions: vec![FunctionInfo {
            name: "fold".into(),
        }],
        debug: DebugInfo {
            file: "fold.wgsl".into(),
            locs: vec![SourceLoc::default(); code.len()],
            vars: vec![],
            bounds: vec![],
        },
        code,
    }
}

/// Register bits: any `u32`, or one of the values where float and integer
/// arithmetic have their special cases.
fn bits() -> impl Strategy<Value = u32> {
    let special = prop::sample::select(vec![
        0,
        1,
        2,
        0x8000_0000,
        0x8000_0001,
        0x7fff_ffff,
        u32::MAX,
        0x007f_ffff,
        0x807f_ffff,
        0x0080_0000,
        0x3f80_0000,
        0xbf80_0000,
        0x4f00_0000,
        0xcf00_0000,
        0x4f80_0000,
        0x7f7f_ffff,
        0x7f80_0000,
        0xff80_0000,
        0x7fc0_0000,
        0xffc0_0000,
        0x7f80_0001,
        0x7fc1_2345,
    ]);
    prop_oneof![any::<u32>(), special]
}

proptest! {
    #[test]
    fn folding_equals_execution(lanes in prop::collection::vec((bits(), bits(), bits()), LANES)) {
        let ops = foldable(Reg(3), [Reg(0), Reg(1), Reg(2)]);
        prop_assert!(ops.len() >= 30, "only {} foldable instructions", ops.len());
        for op in ops {
            let p = program(op);
            let mut warp = Warp::new(&p, LANES).unwrap();
            warp.start((1 << LANES) - 1);
            for (l, &(a, b, c)) in lanes.iter().enumerate() {
                warp.reg_mut(Reg(0))[l] = a;
                warp.reg_mut(Reg(1))[l] = b;
                warp.reg_mut(Reg(2))[l] = c;
            }
            warp.run(&p, &[], &ExecOptions::default()).unwrap();
            for (l, &(a, b, c)) in lanes.iter().enumerate() {
                let value = |r: Reg| [a, b, c].get(r.idx()).copied();
                let folded = op.fold_scalar(value);
                prop_assert_eq!(
                    folded,
                    Some(warp.reg(Reg(3))[l]),
                    "{} on {:#010x}, {:#010x}, {:#010x}",
                    op,
                    a,
                    b,
                    c
                );
            }
        }
    }
}

#[test]
fn only_the_table_s_fold_instructions_fold() {
    // Constant operands everywhere: anything outside the table's `fold`
    // set is left to the VM.
    let value = |_: Reg| Some(2u32);
    let (d, a, b) = (Reg(0), Reg(1), Reg(2));
    for op in [
        Op::SDiv { dst: d, a, b },
        Op::UDiv { dst: d, a, b },
        Op::SRem { dst: d, a, b },
        Op::URem { dst: d, a, b },
        Op::Shl { dst: d, a, b },
        Op::FRem { dst: d, a, b },
        Op::F2S { dst: d, a },
        Op::F2U { dst: d, a },
        Op::SAbs { dst: d, a },
        Op::Mov { dst: d, src: a },
        Op::Fma { dst: d, a, b, c: b },
        Op::FMulAdd { dst: d, a, b, c: b },
        Op::Math1 {
            f: crate::bytecode::Math1::Sqrt,
            dst: d,
            a,
        },
    ] {
        assert_eq!(op.fold_scalar(value), None, "{op}");
    }
    assert_eq!(foldable(d, [a, b, b]).len(), 33);
}
