//! The warp itself: its width, how a start sets the lanes, and the run
//! counters `--stats` reports.

use super::*;

#[test]
fn a_warp_has_the_width_it_was_made_with() {
    let p = program(vec![], 1, vec![]);
    for w in WIDTHS {
        assert_eq!(Warp::new(&p, w).unwrap().width(), w);
    }
    assert!(Warp::new(&p, 3).is_err());
}

#[test]
fn a_start_enables_active_and_helper_lanes_within_the_width() {
    let p = program(vec![], 1, vec![]);
    let mut warp = Warp::new(&p, 8).unwrap();
    warp.start_with_helpers(0b0000_0101, 0b1111_0010);
    assert_eq!(warp.exec_mask(), 0b1111_0111);
    assert_eq!(warp.helpers(), 0b1111_0010);
    // A lane in both masks is active, not a helper; lanes past the width
    // are dropped.
    warp.start_with_helpers(0b1_0000_0011, 0b1_0000_0110);
    assert_eq!(warp.exec_mask(), 0b0000_0111);
    assert_eq!(warp.helpers(), 0b0000_0100);
    warp.start(!0);
    assert_eq!((warp.exec_mask(), warp.helpers()), (0xff, 0));
}

#[test]
fn stats_count_every_start_and_instruction() {
    // Two instructions and the End.
    let p = program(
        vec![
            Op::Mov {
                dst: Reg(1),
                src: Reg(0),
            },
            Op::Mov {
                dst: Reg(2),
                src: Reg(1),
            },
        ],
        3,
        vec![],
    );
    let words = words_from_bytes(&[]);
    let mut warp = Warp::new(&p, 4).unwrap();
    for active in [0b1111, 0b0011, 0b0001] {
        warp.start(active);
        assert_eq!(
            warp.run(&p, &[&words], &ExecOptions::default()).unwrap(),
            Status::Done
        );
    }
    let stats = warp.take_stats();
    assert_eq!(stats.warps, 3);
    assert_eq!(stats.width, 4);
    assert_eq!(stats.issued, 9);
    assert_eq!(stats.active_lanes, 3 * (4 + 2 + 1));
    // Taking them starts the count afresh, for the same width and code.
    let fresh = warp.take_stats();
    assert_eq!((fresh.warps, fresh.issued, fresh.width), (0, 0, 4));
    assert_eq!(fresh.sites.len(), p.code.len());
    // Without profiling nothing is counted per instruction.
    assert!(stats.profile.is_empty() && fresh.profile.is_empty());
}

/// Three moves and the End, for the stepping and profiling tests.
fn three_moves() -> Program {
    let mov = |d, s| Op::Mov {
        dst: Reg(d),
        src: Reg(s),
    };
    program(vec![mov(1, 0), mov(2, 1), mov(0, 2)], 3, vec![])
}

#[test]
fn a_step_limit_pauses_after_that_many_instructions_alone_or_profiled() {
    let p = three_moves();
    let words = words_from_bytes(&[]);
    for profile in [false, true] {
        let mut warp = Warp::new(&p, 2).unwrap();
        warp.start(0b11);
        let step = ExecOptions {
            step_limit: Some(1),
            profile,
            ..ExecOptions::default()
        };
        for pc in 1..=3 {
            assert_eq!(warp.run(&p, &[&words], &step).unwrap(), Status::Paused);
            assert_eq!(warp.pc(), pc);
        }
        assert_eq!(warp.run(&p, &[&words], &step).unwrap(), Status::Done);
        assert_eq!(warp.stats().issued, 4);
    }
}

#[test]
fn profiling_alone_counts_each_instruction_and_its_lanes() {
    let p = three_moves();
    let words = words_from_bytes(&[]);
    let mut warp = Warp::new(&p, 4).unwrap();
    let profile = ExecOptions {
        profile: true,
        ..ExecOptions::default()
    };
    for active in [0b1111, 0b0001] {
        warp.start(active);
        assert_eq!(warp.run(&p, &[&words], &profile).unwrap(), Status::Done);
    }
    assert_eq!(warp.stats().profile, vec![(2, 5); 4]);
}

#[test]
fn a_run_without_its_memories_or_with_another_program_traps() {
    let p = three_moves();
    let mut warp = Warp::new(&p, 2).unwrap();
    warp.start(0b11);
    // The program declares one memory.
    let e = warp.run(&p, &[], &ExecOptions::default()).unwrap_err();
    assert!(matches!(e.kind, TrapKind::MissingMemory(Mem(0))), "{e:?}");
    let words = words_from_bytes(&[]);
    // More memories than declared are fine.
    assert_eq!(
        warp.run(&p, &[&words, &words], &ExecOptions::default())
            .unwrap(),
        Status::Done
    );
    // Another program: longer code, more registers or more image ops.
    let mut longer = three_moves();
    longer.code.insert(
        0,
        Op::Mov {
            dst: Reg(1),
            src: Reg(0),
        },
    );
    let mut wider = three_moves();
    wider.num_regs += 1;
    let mut images = three_moves();
    images.image_ops.push(ImageOp::Query {
        texture: 0,
        dst: Reg(0),
        results: 1,
        query: ImageQuery::NumLevels,
    });
    for other in [longer, wider, images] {
        warp.start(0b11);
        let e = warp
            .run(&other, &[&words], &ExecOptions::default())
            .unwrap_err();
        assert!(matches!(e.kind, TrapKind::InvalidProgram(_)), "{e:?}");
    }
}
