//! Subgroup operations over the lanes of a warp, under divergence.

use super::*;

/// The widths a subgroup can have in wgsim.
const SUBGROUP_WIDTHS: [usize; 5] = [4, 8, 16, 32, 64];

/// Run `p` once on a warp of `width` with `active` lanes, lane `l`'s `r0`
/// set to `values[l % values.len()]`; returns the warp.
fn run_warp(p: &Program, width: usize, active: u64, values: &[u32]) -> Warp {
    let mut warp = Warp::new(p, width).unwrap();
    warp.start(active & lane_mask(width));
    for l in 0..width {
        warp.reg_mut(Reg(0))[l] = values[l % values.len()];
    }
    warp.run(p, &[&[]], &ExecOptions::default()).unwrap();
    warp
}

fn reduce(op: SubgroupOp, scan: Scan, dst: u32) -> Op {
    Op::SubgroupReduce {
        op,
        scan,
        dst: Reg(dst),
        a: Reg(0),
    }
}

/// The lanes of `mask` below `width`.
fn lanes(mask: u64, width: usize) -> impl Iterator<Item = usize> {
    (0..width).filter(move |l| mask >> l & 1 != 0)
}

#[test]
fn reductions_and_scans_see_only_the_active_lanes() {
    let code = vec![
        reduce(SubgroupOp::IAdd, Scan::Reduce, 1),
        reduce(SubgroupOp::IAdd, Scan::Inclusive, 2),
        reduce(SubgroupOp::IAdd, Scan::Exclusive, 3),
        reduce(SubgroupOp::UMin, Scan::Reduce, 4),
        reduce(SubgroupOp::SMax, Scan::Reduce, 5),
        reduce(SubgroupOp::Xor, Scan::Reduce, 6),
        reduce(SubgroupOp::IMul, Scan::Exclusive, 7),
    ];
    let p = program(code, 8, vec![]);
    // Lanes 1, 2, 4, 5, 7 (and every 8th lane on from them) of lane + 1.
    let values: Vec<u32> = (1..=64).collect();
    let pattern = 0b1011_0110u64;
    for width in SUBGROUP_WIDTHS {
        let mask = (0..8).fold(0u64, |m, k| m | pattern << (8 * k)) & lane_mask(width);
        let warp = run_warp(&p, width, mask, &values);
        let active: Vec<usize> = lanes(mask, width).collect();
        let sum: u32 = active.iter().map(|&l| values[l]).sum();
        for &l in &active {
            let before: Vec<u32> = active
                .iter()
                .filter(|&&k| k < l)
                .map(|&k| values[k])
                .collect();
            assert_eq!(warp.reg(Reg(1))[l], sum, "width {width} lane {l}");
            assert_eq!(warp.reg(Reg(2))[l], before.iter().sum::<u32>() + values[l]);
            assert_eq!(warp.reg(Reg(3))[l], before.iter().sum::<u32>());
            assert_eq!(warp.reg(Reg(4))[l], 2, "the smallest active value (lane 1)");
            let max = *active.iter().map(|k| &values[*k]).max().unwrap();
            assert_eq!(warp.reg(Reg(5))[l], max);
            let xor = active.iter().fold(0, |x, &k| x ^ values[k]);
            assert_eq!(warp.reg(Reg(6))[l], xor);
            let product = before.iter().fold(1u32, |p, &v| p.wrapping_mul(v));
            assert_eq!(warp.reg(Reg(7))[l], product, "exclusive product, wrapping");
        }
        // At width 8, the hand-computed values: 2 + 3 + 5 + 6 + 8.
        if width == 8 {
            assert_eq!(warp.reg(Reg(1))[1], 24);
            let inclusive: Vec<u32> = active.iter().map(|&l| warp.reg(Reg(2))[l]).collect();
            assert_eq!(inclusive, [2, 5, 10, 16, 24]);
            let exclusive: Vec<u32> = active.iter().map(|&l| warp.reg(Reg(3))[l]).collect();
            assert_eq!(exclusive, [0, 2, 5, 10, 16]);
        }
    }
}

#[test]
fn one_active_lane_reduces_to_its_own_value_and_scans_to_the_identity() {
    let code = vec![
        reduce(SubgroupOp::FAdd, Scan::Reduce, 1),
        reduce(SubgroupOp::FMin, Scan::Exclusive, 2),
        reduce(SubgroupOp::SMin, Scan::Exclusive, 3),
        reduce(SubgroupOp::And, Scan::Exclusive, 4),
        reduce(SubgroupOp::FMul, Scan::Inclusive, 5),
    ];
    let p = program(code, 6, vec![]);
    for width in SUBGROUP_WIDTHS {
        let lane = width - 1;
        let warp = run_warp(&p, width, 1 << lane, &[(-2.5f32).to_bits()]);
        assert_eq!(f32::from_bits(warp.reg(Reg(1))[lane]), -2.5);
        assert_eq!(f32::from_bits(warp.reg(Reg(2))[lane]), f32::INFINITY);
        assert_eq!(warp.reg(Reg(3))[lane], i32::MAX as u32);
        assert_eq!(warp.reg(Reg(4))[lane], u32::MAX);
        assert_eq!(f32::from_bits(warp.reg(Reg(5))[lane]), -2.5);
    }
}

#[test]
fn float_reductions_fold_in_lane_order_and_keep_nan_rules() {
    let code = vec![
        reduce(SubgroupOp::FAdd, Scan::Reduce, 1),
        reduce(SubgroupOp::FMin, Scan::Reduce, 2),
        reduce(SubgroupOp::FMax, Scan::Inclusive, 3),
    ];
    let p = program(code, 4, vec![]);
    // In lane order: 1e8 + 1 + 1 + -1e8 = 0 (each +1 is lost to rounding),
    // where another order would give 2.
    let values = [1e8f32, 1.0, 1.0, -1e8].map(f32::to_bits);
    let warp = run_warp(&p, 4, 0b1111, &values);
    assert_eq!(f32::from_bits(warp.reg(Reg(1))[0]), 0.0);
    // A NaN spreads through the sum; min and max pass over it.
    let values = [3.0f32, f32::NAN, -1.0, 2.0].map(f32::to_bits);
    for width in SUBGROUP_WIDTHS {
        let warp = run_warp(&p, width, 0b1111, &values);
        assert!(f32::from_bits(warp.reg(Reg(1))[2]).is_nan());
        assert_eq!(f32::from_bits(warp.reg(Reg(2))[2]), -1.0);
        let scan: Vec<f32> = (0..4)
            .map(|l| f32::from_bits(warp.reg(Reg(3))[l]))
            .collect();
        assert_eq!(scan, [3.0, 3.0, 3.0, 3.0]);
    }
    // With only the NaN lane active, the minimum is the fold's start, +inf
    // (`fmin(NaN, +inf)` is +inf).
    let warp = run_warp(&p, 4, 0b0010, &values);
    assert_eq!(f32::from_bits(warp.reg(Reg(2))[1]), f32::INFINITY);
}

/// `if (r0 & 1) { r2 = subgroupAdd(r0); r3 = subgroupBallot(true) }`, then
/// `r4 = subgroupAdd(r0)` after the branches merge.
#[test]
fn inside_a_branch_only_its_lanes_take_part_and_all_do_after_it() {
    let (one, cond) = (Reg(1), Reg(5));
    let code = vec![
        Op::And {
            dst: cond,
            a: Reg(0),
            b: one,
        },
        Op::If { cond, else_pc: 4 },
        reduce(SubgroupOp::IAdd, Scan::Reduce, 2),
        Op::Ballot {
            dst: Reg(6),
            pred: one,
        },
        Op::EndIf,
        reduce(SubgroupOp::IAdd, Scan::Reduce, 4),
    ];
    let p = program(code, 10, vec![(one, 1)]);
    for width in SUBGROUP_WIDTHS {
        let values: Vec<u32> = (0..width as u32).collect();
        let warp = run_warp(&p, width, !0, &values);
        let odd: u32 = values.iter().filter(|&&v| v & 1 == 1).sum();
        let all: u32 = values.iter().sum();
        let odd_lanes = 0xaaaa_aaaa_aaaa_aaaau64 & lane_mask(width);
        for l in (1..width).step_by(2) {
            assert_eq!(warp.reg(Reg(2))[l], odd, "width {width}");
            assert_eq!(warp.reg(Reg(6))[l], odd_lanes as u32);
            assert_eq!(warp.reg(Reg(7))[l], (odd_lanes >> 32) as u32);
            assert_eq!([warp.reg(Reg(8))[l], warp.reg(Reg(9))[l]], [0, 0]);
        }
        for l in 0..width {
            assert_eq!(warp.reg(Reg(4))[l], all, "reconverged");
        }
    }
}

#[test]
fn ballot_counts_only_active_lanes_with_the_predicate() {
    let p = program(
        vec![Op::Ballot {
            dst: Reg(1),
            pred: Reg(0),
        }],
        5,
        vec![],
    );
    // Predicate true in lanes 0, 3, 6, ...; lanes 0..8 and 40.. active.
    let values: Vec<u32> = (0..64).map(|l| (l % 3 == 0) as u32).collect();
    let active = 0xffff_ff00_0000_00ffu64;
    let warp = run_warp(&p, 64, active, &values);
    let want = (0..64u64)
        .filter(|l| l % 3 == 0 && active >> l & 1 != 0)
        .fold(0u64, |m, l| m | 1 << l);
    assert_eq!(warp.reg(Reg(1))[0], want as u32);
    assert_eq!(warp.reg(Reg(2))[0], (want >> 32) as u32);
    assert_eq!(
        warp.reg(Reg(2))[63],
        (want >> 32) as u32,
        "the same in every lane"
    );
}

#[test]
fn shuffles_read_active_lanes_and_give_zero_elsewhere() {
    let shuffle = |mode, dst| Op::Shuffle {
        mode,
        dst: Reg(dst),
        a: Reg(0),
        i: Reg(1),
    };
    let code = vec![
        shuffle(Shuffle::Index, 2),
        shuffle(Shuffle::Up, 3),
        shuffle(Shuffle::Down, 4),
        shuffle(Shuffle::Xor, 5),
        shuffle(Shuffle::Quad, 6),
        Op::BroadcastFirst {
            dst: Reg(7),
            a: Reg(0),
        },
    ];
    for i in [0u32, 1, 2, 3, 5, 63, 64, u32::MAX] {
        let p = program(code.clone(), 8, vec![(Reg(1), i)]);
        for width in SUBGROUP_WIDTHS {
            // Lane 2 inactive; values 100 + lane.
            let active = lane_mask(width) & !0b100;
            let values: Vec<u32> = (100..164).collect();
            let warp = run_warp(&p, width, active, &values);
            let read = |s: Option<usize>| match s {
                Some(s) if s < width && active >> s & 1 != 0 => values[s],
                _ => 0,
            };
            let i = i as usize;
            for l in lanes(active, width) {
                let at = |r: u32| warp.reg(Reg(r))[l];
                let case = format!("width {width} lane {l} i {i}");
                assert_eq!(at(2), read(Some(i)), "index {case}");
                assert_eq!(at(3), read(l.checked_sub(i)), "up {case}");
                assert_eq!(at(4), read(l.checked_add(i)), "down {case}");
                assert_eq!(at(5), read(Some(l ^ i)), "xor {case}");
                assert_eq!(at(6), read((i < 4).then_some(l / 4 * 4 + i)), "quad {case}");
                assert_eq!(at(7), 100, "broadcast first: lane 0");
            }
        }
    }
    // Concretely, at width 8 with lane 2 inactive: xor 1 swaps pairs, and
    // lane 3 reads nothing from lane 2.
    let p = program(code, 8, vec![(Reg(1), 1)]);
    let warp = run_warp(&p, 8, 0b1111_1011, &(100..108).collect::<Vec<_>>());
    let xor: Vec<u32> = [0, 1, 3, 4, 5]
        .iter()
        .map(|&l| warp.reg(Reg(5))[l])
        .collect();
    assert_eq!(xor, [101, 100, 0, 105, 104]);
}

#[test]
fn broadcast_first_takes_the_lowest_active_lane() {
    let p = program(
        vec![Op::BroadcastFirst {
            dst: Reg(1),
            a: Reg(0),
        }],
        2,
        vec![],
    );
    let values: Vec<u32> = (0..64).map(|l| l * 10).collect();
    for width in SUBGROUP_WIDTHS {
        let first = width / 2 + 1;
        let warp = run_warp(&p, width, !0 << first, &values);
        for l in first..width {
            assert_eq!(warp.reg(Reg(1))[l], values[first]);
        }
    }
}

#[test]
fn subgroups_need_a_warp_of_at_least_four_lanes() {
    let p = program(vec![reduce(SubgroupOp::IAdd, Scan::Reduce, 1)], 2, vec![]);
    assert!(p.uses_subgroups());
    for width in [1, 2] {
        let Err(trap) = Warp::new(&p, width) else {
            panic!("a warp of {width} ran subgroup operations");
        };
        assert_eq!(
            trap.kind,
            TrapKind::WarpTooNarrow {
                width,
                subgroups: true
            }
        );
        assert!(trap.to_string().contains("subgroup"), "{trap}");
    }
    assert!(!program(vec![], 1, vec![]).uses_subgroups());
}
