//! Dynamic register indexing.

use super::*;

#[test]
fn dynamic_register_indexing_clamps() {
    // r2..r6 = [10, 11, 12, 13]; out = reg[2 + min(r0, 3)]; then store 99 at r0.
    let (out, v) = (Reg(6), Reg(7));
    let code = vec![
        Op::LoadIdx {
            dst: out,
            base: Reg(2),
            index: Reg(0),
            stride: 1,
            len: 4,
        },
        Op::StoreIdx {
            base: Reg(2),
            index: Reg(0),
            stride: 1,
            len: 4,
            src: v,
        },
        Op::LoadIdx {
            dst: Reg(1),
            base: Reg(2),
            index: Reg(0),
            stride: 1,
            len: 4,
        },
        Op::IAdd {
            dst: out,
            a: out,
            b: Reg(1),
        },
    ];
    let consts = vec![
        (Reg(2), 10),
        (Reg(3), 11),
        (Reg(4), 12),
        (Reg(5), 13),
        (v, 99),
    ];
    let p = program(code, 8, consts);
    let (got, _) = run_all(&p, &[0, 2, 3, 7, 1_000_000], out, &mut vec![]);
    assert_eq!(got, [109, 111, 112, 112, 112]);
}
