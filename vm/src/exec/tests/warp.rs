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
    // Taking them starts the count afresh.
    assert_eq!(warp.take_stats().warps, 0);
}
