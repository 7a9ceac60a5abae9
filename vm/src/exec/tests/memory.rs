//! Memories: robust access and atomics in lane order.

use super::*;

#[test]
fn memory_is_robust_and_atomics_run_in_lane_order() {
    let (addr, four, v, old) = (Reg(1), Reg(2), Reg(3), Reg(4));
    let code = vec![
        Op::IMul {
            dst: addr,
            a: Reg(0),
            b: four,
        },
        // Each lane stores its index at word r0; out-of-range lanes skip.
        Op::Store {
            mem: Mem(0),
            addr,
            offset: 0,
            src: Reg(0),
        },
        Op::Load {
            dst: v,
            mem: Mem(0),
            addr,
            offset: 0,
        },
        // Every lane adds 1 to word 0 and sees the count before it.
        Op::Atomic {
            op: AtomicOp::Add,
            dst: old,
            mem: Mem(0),
            addr: Reg(5),
            offset: 0,
            value: Reg(6),
        },
        Op::IAdd {
            dst: v,
            a: v,
            b: old,
        },
    ];
    let p = program(code, 7, vec![(four, 4), (Reg(5), 0), (Reg(6), 1)]);
    let mut mem = vec![0u8; 16];
    let inputs: Vec<u32> = (0..6).collect();
    let (got, _) = run_all(&p, &inputs, v, &mut mem);
    // Lanes 4 and 5 are out of bounds: their store is skipped and load reads 0.
    assert_eq!(got, [0, 1 + 1, 2 + 2, 3 + 3, 4, 5]);
    let words: Vec<u32> = mem
        .chunks(4)
        .map(|c| u32::from_le_bytes(c.try_into().unwrap()))
        .collect();
    assert_eq!(words, [6, 1, 2, 3]);
}
