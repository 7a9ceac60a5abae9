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

#[test]
fn f16_loads_and_stores_touch_their_half_only() {
    let (addr, two, v, sum, one) = (Reg(1), Reg(2), Reg(3), Reg(4), Reg(5));
    let code = vec![
        Op::IMul {
            dst: addr,
            a: Reg(0),
            b: two,
        },
        Op::LoadF16 {
            dst: v,
            mem: Mem(0),
            addr,
            offset: 0,
        },
        Op::FAdd {
            dst: sum,
            a: v,
            b: one,
        },
        // Lane l writes half l + 10 (bytes 20 + 2l): neighbouring lanes
        // share words, and each keeps the other's half.
        Op::StoreF16 {
            mem: Mem(0),
            addr,
            offset: 20,
            src: sum,
        },
    ];
    let p = program(code, 6, vec![(two, 2), (one, 1.0f32.to_bits())]);
    // Halves 0..7: 0.5, -2, 65504, 2^-24 (the smallest subnormal), inf,
    // NaN, 1, -0; then 0xabcd in every half after them (40 bytes).
    let halves: [u16; 8] = [
        0x3800, 0xc000, 0x7bff, 0x0001, 0x7c00, 0x7e00, 0x3c00, 0x8000,
    ];
    let mut mem: Vec<u8> = halves.iter().flat_map(|h| h.to_le_bytes()).collect();
    mem.extend(std::iter::repeat_n([0xcd, 0xab], 12).flatten());
    let inputs: Vec<u32> = (0..9).collect();
    let (got, _) = run_all(&p, &inputs, v, &mut mem);
    let f = |x: f32| x.to_bits();
    let widened = [
        f(0.5),
        f(-2.0),
        f(65504.0),
        f(5.9604645e-8),
        f(f32::INFINITY),
        0x7fc0_0000,
        f(1.0),
        f(-0.0),
        f(half::f16::from_bits(0xabcd).to_f32()),
    ];
    assert_eq!(got, widened);
    let stored: Vec<u16> = mem[20..38]
        .chunks(2)
        .map(|c| u16::from_le_bytes([c[0], c[1]]))
        .collect();
    // x + 1 rounded to f16 (the instruction rounds to nearest even):
    // 65504 + 1 is 65505, nearest 65504; 2^-24 + 1 is 1; -0x1.f34p-5 + 1.
    let last = half::f16::from_f32(half::f16::from_bits(0xabcd).to_f32() + 1.0).to_bits();
    assert_eq!(
        stored,
        [0x3e00, 0xbc00, 0x7bff, 0x3c00, 0x7c00, 0x7e00, 0x4000, 0x3c00, last]
    );
    // The halves the program does not write are untouched.
    let before: Vec<u8> = halves.iter().flat_map(|h| h.to_le_bytes()).collect();
    assert_eq!(mem[..16], before[..]);
    assert_eq!(mem[16..20], [0xcd, 0xab, 0xcd, 0xab]);
    assert_eq!(mem[38..], [0xcd, 0xab]);
}

#[test]
fn f16_accesses_out_of_bounds_or_misaligned_read_zero_and_write_nothing() {
    let (v, one) = (Reg(1), Reg(2));
    let code = vec![
        Op::LoadF16 {
            dst: v,
            mem: Mem(0),
            addr: Reg(0),
            offset: 0,
        },
        Op::StoreF16 {
            mem: Mem(0),
            addr: Reg(0),
            offset: 0,
            src: one,
        },
    ];
    let p = program(code, 3, vec![(one, 1.0f32.to_bits())]);
    // Byte addresses: 2 (in bounds), 3 (misaligned), 4 and 1000 (past the
    // end of the 4 bytes).
    let mut mem = vec![0x00, 0x40, 0x00, 0x42];
    let (got, _) = run_all(&p, &[2, 3, 4, 1000], v, &mut mem);
    assert_eq!(got, [3.0f32.to_bits(), 0, 0, 0]);
    assert_eq!(mem, [0x00, 0x40, 0x00, 0x3c]);
}

#[test]
fn an_f16_copy_through_registers_keeps_nan_payloads() {
    let (v, two) = (Reg(1), Reg(2));
    let code = vec![
        Op::IMul {
            dst: Reg(3),
            a: Reg(0),
            b: two,
        },
        Op::LoadF16 {
            dst: v,
            mem: Mem(0),
            addr: Reg(3),
            offset: 0,
        },
        Op::StoreF16 {
            mem: Mem(0),
            addr: Reg(3),
            offset: 4,
            src: v,
        },
    ];
    let p = program(code, 4, vec![(two, 2)]);
    // A signalling NaN with a payload and a negative quiet one.
    let mut mem = vec![0x01, 0x7d, 0x37, 0xfe, 0, 0, 0, 0];
    run_all(&p, &[0, 1], v, &mut mem);
    assert_eq!(mem, [0x01, 0x7d, 0x37, 0xfe, 0x01, 0x7d, 0x37, 0xfe]);
}
