//! Derivatives over 2x2 quads and helper lanes.

use super::*;

// ---- quads, helper lanes and textures ----------------------------------

pub(super) fn fl(x: f32) -> u32 {
    x.to_bits()
}

/// `program(..)` as a fragment program with derivatives.
pub(super) fn quad_program(code: Vec<Op>, num_regs: u32, constants: Vec<(Reg, u32)>) -> Program {
    let mut p = program(code, num_regs, constants);
    p.stage = Stage::Fragment;
    p.uses_derivatives = true;
    p
}

#[test]
fn derivatives_per_quad_fine_and_coarse() {
    let v = Reg(0);
    let code = vec![
        Op::Deriv {
            axis: DerivAxis::X,
            fine: true,
            dst: Reg(1),
            a: v,
        },
        Op::Deriv {
            axis: DerivAxis::X,
            fine: false,
            dst: Reg(2),
            a: v,
        },
        Op::Deriv {
            axis: DerivAxis::Y,
            fine: true,
            dst: Reg(3),
            a: v,
        },
        Op::Deriv {
            axis: DerivAxis::Y,
            fine: false,
            dst: Reg(4),
            a: v,
        },
    ];
    let p = quad_program(code, 5, vec![]);
    // Quad 0 (TL, TR, BL, BR) = 1, 3, 7, 12; quad 1 = 0, -2, 5, 5.5.
    let values = [1.0, 3.0, 7.0, 12.0, 0.0, -2.0, 5.0, 5.5];
    for width in [8, 16, 64] {
        let mut warp = Warp::new(&p, width).unwrap();
        // Quad 0: only TL covered, the rest helpers; quad 1: TL and TR
        // covered, the bottom row helpers; other quads idle.
        warp.start_with_helpers(0b0011_0001, 0b1100_1110);
        for (l, &x) in values.iter().enumerate() {
            warp.reg_mut(v)[l] = fl(x);
        }
        warp.run(&p, &[&[]], &ExecOptions::default()).unwrap();
        let got = |r: Reg| -> Vec<f32> {
            warp.reg(r)[..8]
                .iter()
                .map(|&b| f32::from_bits(b))
                .collect()
        };
        assert_eq!(got(Reg(1)), [2.0, 2.0, 5.0, 5.0, -2.0, -2.0, 0.5, 0.5]);
        assert_eq!(got(Reg(2)), [2.0, 2.0, 2.0, 2.0, -2.0, -2.0, -2.0, -2.0]);
        assert_eq!(got(Reg(3)), [6.0, 9.0, 6.0, 9.0, 5.0, 7.5, 5.0, 7.5]);
        assert_eq!(got(Reg(4)), [6.0, 6.0, 6.0, 6.0, 5.0, 5.0, 5.0, 5.0]);
        assert_eq!(warp.helpers(), 0b1100_1110);
    }
}

#[test]
fn derivative_programs_need_four_lanes() {
    let p = quad_program(vec![], 1, vec![]);
    for width in [1, 2] {
        let Err(trap) = Warp::new(&p, width) else {
            panic!("width {width} accepted")
        };
        assert_eq!(
            trap.kind,
            TrapKind::WarpTooNarrow {
                width,
                subgroups: false
            }
        );
        assert!(trap.to_string().contains("at least 4 lanes"), "{trap}");
    }
    assert!(Warp::new(&p, 4).is_ok());
    // A derivative in a program that does not declare them is invalid.
    let mut q = quad_program(
        vec![Op::Deriv {
            axis: DerivAxis::X,
            fine: false,
            dst: Reg(0),
            a: Reg(0),
        }],
        1,
        vec![],
    );
    q.uses_derivatives = false;
    assert!(q.verify().is_err());
}

#[test]
fn helper_lanes_never_write_memory() {
    let (addr, four, one, old, swapped) = (Reg(1), Reg(2), Reg(3), Reg(4), Reg(5));
    let code = vec![
        Op::IMul {
            dst: addr,
            a: Reg(0),
            b: four,
        },
        Op::Store {
            mem: Mem(0),
            addr,
            offset: 0,
            src: Reg(6),
        },
        Op::Atomic {
            op: AtomicOp::Add,
            dst: old,
            mem: Mem(0),
            addr,
            offset: 16,
            value: one,
        },
        Op::AtomicCmpXchg {
            dst: swapped,
            mem: Mem(0),
            addr,
            offset: 32,
            cmp: Reg(0),
            value: one,
        },
    ];
    let p = program(code, 7, vec![(four, 4), (one, 1)]);
    let words = words_from_bytes(&[0u8; 48]);
    words[4].store(7, Ordering::Relaxed);
    words[5].store(7, Ordering::Relaxed);
    // Each lane's cmpxchg compares against its own lane index: matches.
    words[8].store(0, Ordering::Relaxed);
    words[9].store(1, Ordering::Relaxed);
    let mut warp = Warp::new(&p, 4).unwrap();
    warp.start_with_helpers(0b0101, 0b1010);
    for l in 0..4 {
        warp.reg_mut(Reg(0))[l] = l as u32;
        warp.reg_mut(Reg(6))[l] = 10 + l as u32;
    }
    warp.run(&p, &[&words], &ExecOptions::default()).unwrap();
    let w: Vec<u32> = words.iter().map(|w| w.load(Ordering::Relaxed)).collect();
    // Lanes 0 and 2 (active) stored 10 and 12; helpers 1 and 3 did not.
    assert_eq!(&w[..4], [10, 0, 12, 0]);
    // Atomics: active lane 0 added 1 to word 4; helper lane 1 left word 5.
    assert_eq!(&w[4..6], [8, 7]);
    assert_eq!(warp.reg(old)[..2], [7, 0]);
    // cmpxchg: lane 0 swapped (0 == 0); helper lane 1 did not.
    assert_eq!(&w[8..10], [1, 1]);
    assert_eq!(warp.reg(swapped)[..2], [0, 0]);
    assert_eq!(warp.reg(swapped.offset(1))[..2], [1, 0]);
    assert_eq!(warp.exec_mask(), 0b1111);
    assert_eq!(warp.discarded(), 0);
}

/// `if (lane is odd) { discard } out[lane] = dpdxFine(v)`.
fn discard_then_derivative(uses_derivatives: bool) -> Program {
    let (odd, one, four, d, addr) = (Reg(2), Reg(3), Reg(4), Reg(5), Reg(6));
    let lane = Reg(1);
    let mut code = vec![
        Op::And {
            dst: odd,
            a: lane,
            b: one,
        },
        Op::If {
            cond: odd,
            else_pc: 3,
        },
        Op::Kill { skip: 3 },
        Op::EndIf,
        Op::IMul {
            dst: addr,
            a: lane,
            b: four,
        },
    ];
    if uses_derivatives {
        code.push(Op::Deriv {
            axis: DerivAxis::X,
            fine: true,
            dst: d,
            a: Reg(0),
        });
    } else {
        code.push(Op::Mov {
            dst: d,
            src: Reg(0),
        });
    }
    code.push(Op::Store {
        mem: Mem(0),
        addr,
        offset: 0,
        src: d,
    });
    let mut p = quad_program(code, 7, vec![(one, 1), (four, 4)]);
    p.uses_derivatives = uses_derivatives;
    p
}

#[test]
fn discard_demotes_to_helper_in_derivative_programs() {
    let p = discard_then_derivative(true);
    let words = words_from_bytes(&[0u8; 32]);
    let mut warp = Warp::new(&p, 8).unwrap();
    warp.start(0xff);
    for l in 0..8 {
        warp.reg_mut(Reg(0))[l] = fl((l * l) as f32);
        warp.reg_mut(Reg(1))[l] = l as u32;
    }
    warp.run(&p, &[&words], &ExecOptions::default()).unwrap();
    let w: Vec<f32> = words
        .iter()
        .map(|w| f32::from_bits(w.load(Ordering::Relaxed)))
        .collect();
    // v = l*l: quad 0 = 0, 1, 4, 9 -> top row 1, bottom row 5; quad 1 =
    // 16, 25, 36, 49 -> 9 and 13. The odd lanes were discarded: they kept
    // executing (their values feed the differences) but did not store.
    assert_eq!(w, [1.0, 0.0, 5.0, 0.0, 9.0, 0.0, 13.0, 0.0]);
    assert_eq!(warp.discarded(), 0xaa);
    assert_eq!(warp.helpers(), 0xaa);
    assert_eq!(warp.exec_mask(), 0xff);

    // Without derivatives, discard removes the lanes from exec.
    let p = discard_then_derivative(false);
    let words = words_from_bytes(&[0u8; 32]);
    let mut warp = Warp::new(&p, 8).unwrap();
    warp.start(0xff);
    for l in 0..8 {
        warp.reg_mut(Reg(0))[l] = 100 + l as u32;
        warp.reg_mut(Reg(1))[l] = l as u32;
    }
    warp.run(&p, &[&words], &ExecOptions::default()).unwrap();
    let w: Vec<u32> = words.iter().map(|w| w.load(Ordering::Relaxed)).collect();
    assert_eq!(w, [100, 0, 102, 0, 104, 0, 106, 0]);
    assert_eq!(warp.discarded(), 0xaa);
    assert_eq!(warp.helpers(), 0);
    assert_eq!(warp.exec_mask(), 0x55);
}

proptest::proptest! {
    /// On an affine function of the pixel position (`a + b x + c y` with
    /// small integers, so every difference is exact) every variant of
    /// `dpdx` gives `b` and of `dpdy` gives `c` in every lane, whatever
    /// the active and helper masks.
    #[test]
    fn derivatives_of_affine_quads_are_their_slopes(
        coef in proptest::collection::vec((-1000i32..1000, -1000i32..1000, -1000i32..1000), 2),
        active in 0u64..256,
        helpers in 0u64..256,
    ) {
        let code = [(DerivAxis::X, true), (DerivAxis::X, false), (DerivAxis::Y, true), (DerivAxis::Y, false)]
            .iter()
            .enumerate()
            .map(|(i, &(axis, fine))| Op::Deriv { axis, fine, dst: Reg(1 + i as u32), a: Reg(0) })
            .collect();
        let p = quad_program(code, 5, vec![]);
        let mut warp = Warp::new(&p, 8).unwrap();
        warp.start_with_helpers(active, helpers);
        for l in 0..8 {
            let (a, b, c) = coef[l / 4];
            let (x, y) = ((l % 2) as i32, ((l / 2) % 2) as i32);
            warp.reg_mut(Reg(0))[l] = fl((a + b * x + c * y) as f32);
        }
        warp.run(&p, &[&[]], &ExecOptions::default()).unwrap();
        for l in 0..8 {
            let (_, b, c) = coef[l / 4];
            for k in 0..2 {
                proptest::prop_assert_eq!(warp.reg(Reg(1 + k))[l], fl(b as f32));
                proptest::prop_assert_eq!(warp.reg(Reg(3 + k))[l], fl(c as f32));
            }
        }
    }

    /// Only lanes that are active and not helpers store.
    #[test]
    fn only_non_helper_lanes_store(active in 0u64..256, helpers in 0u64..256) {
        let (addr, four) = (Reg(1), Reg(2));
        let code = vec![
            Op::IMul { dst: addr, a: Reg(0), b: four },
            Op::Store { mem: Mem(0), addr, offset: 0, src: four },
        ];
        let p = program(code, 3, vec![(four, 4)]);
        let words = words_from_bytes(&[0u8; 32]);
        let mut warp = Warp::new(&p, 8).unwrap();
        warp.start_with_helpers(active, helpers);
        for l in 0..8 {
            warp.reg_mut(Reg(0))[l] = l as u32;
        }
        warp.run(&p, &[&words], &ExecOptions::default()).unwrap();
        for (l, w) in words.iter().enumerate() {
            let stores = active >> l & 1 != 0;
            proptest::prop_assert_eq!(w.load(Ordering::Relaxed), if stores { 4 } else { 0 });
        }
        proptest::prop_assert_eq!(warp.helpers(), helpers & !active);
    }
}
