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

/// An observer that records what it is shown.
#[derive(Default)]
struct Recorder {
    accesses: Vec<Access>,
    bounds: Vec<OutOfBounds>,
}

impl Observer for Recorder {
    fn access(&mut self, access: Access) {
        self.accesses.push(access);
    }
    fn out_of_bounds(&mut self, o: OutOfBounds) {
        self.bounds.push(o);
    }
}

#[test]
fn an_observer_sees_each_active_lanes_access_and_each_index_past_the_end() {
    let (addr, four, v, len) = (Reg(1), Reg(2), Reg(3), Reg(4));
    let code = vec![
        Op::IMul {
            dst: addr,
            a: Reg(0),
            b: four,
        },
        Op::CheckBounds {
            index: Reg(0),
            len,
            site: 7,
        },
        Op::Load {
            dst: v,
            mem: Mem(0),
            addr,
            offset: 0,
        },
        Op::Store {
            mem: Mem(0),
            addr,
            offset: 4,
            src: v,
        },
        Op::Atomic {
            op: AtomicOp::Add,
            dst: v,
            mem: Mem(0),
            addr,
            offset: 0,
            value: four,
        },
    ];
    let p = program(code, 5, vec![(four, 4), (len, 3)]);
    let words = words_from_bytes(&[0; 16]);
    let mut plain = Warp::new(&p, 8).unwrap();
    // Lanes 0 to 4 active, lane 5 a helper, lanes 6 and 7 off.
    plain.start_with_helpers(0b1_1111, 0b10_0000);
    for l in 0..8 {
        plain.reg_mut(Reg(0))[l] = l as u32;
    }
    let mut observed = Warp::new(&p, 8).unwrap();
    observed.start_with_helpers(0b1_1111, 0b10_0000);
    for l in 0..8 {
        observed.reg_mut(Reg(0))[l] = l as u32;
    }
    let seen_words = words_from_bytes(&[0; 16]);
    let mut rec = Recorder::default();
    plain.run(&p, &[&words], &ExecOptions::default()).unwrap();
    observed
        .run_observed(
            &p,
            &[&seen_words],
            &NoTextures,
            &ExecOptions::default(),
            &mut rec,
        )
        .unwrap();
    // Observing changes nothing.
    let load = |w: &[std::sync::atomic::AtomicU32]| -> Vec<u32> {
        w.iter().map(|x| x.load(Ordering::Relaxed)).collect()
    };
    assert_eq!(load(&words), load(&seen_words));
    assert_eq!(plain.reg(v), observed.reg(v));
    // Five lanes for each of the three memory instructions, in lane order,
    // out-of-bounds addresses included; the helper lane is not shown.
    let kinds: Vec<(AccessKind, u32, u64)> = rec
        .accesses
        .iter()
        .map(|a| (a.kind, a.lane, a.addr))
        .collect();
    let mut want = Vec::new();
    for (kind, offset, pc) in [
        (AccessKind::Read, 0, 2),
        (AccessKind::Write, 4, 3),
        (AccessKind::Atomic, 0, 4),
    ] {
        for lane in 0..5u32 {
            want.push((kind, lane, lane as u64 * 4 + offset));
        }
        assert!(rec
            .accesses
            .iter()
            .filter(|a| a.kind == kind)
            .all(|a| a.pc == pc));
    }
    assert_eq!(kinds, want);
    // Indices 3 and 4 are past the length of 3 (lane 5 is a helper).
    assert_eq!(
        rec.bounds,
        [3, 4].map(|lane| OutOfBounds {
            site: 7,
            lane,
            pc: 1,
            index: lane,
            len: 3,
        })
    );
}
