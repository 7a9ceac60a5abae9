//! Structured control flow, stepping and the instruction budget.

use super::*;

/// `if (r0 & 1) { r2 = 10 } else { r2 = 20 }` then `r2 += r0`.
#[test]
fn if_else_diverges_and_reconverges() {
    let one = Reg(1);
    let (ten, twenty, cond, out) = (Reg(3), Reg(4), Reg(5), Reg(2));
    let code = vec![
        Op::And {
            dst: cond,
            a: Reg(0),
            b: one,
        },
        Op::If { cond, else_pc: 3 },
        Op::MovMasked { dst: out, src: ten },
        Op::Else { end_pc: 5 },
        Op::MovMasked {
            dst: out,
            src: twenty,
        },
        Op::EndIf,
        Op::IAdd {
            dst: out,
            a: out,
            b: Reg(0),
        },
    ];
    let p = program(code, 6, vec![(one, 1), (ten, 10), (twenty, 20)]);
    let inputs: Vec<u32> = (0..100).collect();
    let (got, stats) = run_all(&p, &inputs, out, &mut vec![]);
    let want: Vec<u32> = inputs
        .iter()
        .map(|&i| if i & 1 == 1 { 10 + i } else { 20 + i })
        .collect();
    assert_eq!(got, want);
    assert_eq!(stats.sites[1].executed, 2); // two 64-lane warps
    assert_eq!(stats.sites[1].divergent, 2);
    // Uniform condition: no divergence, the else branch is skipped.
    let inputs = vec![1u32; 64];
    let (got, stats) = run_all(&p, &inputs, out, &mut vec![]);
    assert!(got.iter().all(|&v| v == 11));
    assert_eq!(stats.divergent_branches, 0);
    assert_eq!(stats.issued, 7); // and, if, mov, else (skipped to end_if), end_if, iadd, end
}

/// `var n = 0; loop { if n >= r0 { break; } n += 1; continuing { break if n == 50 } }`
#[test]
fn loop_with_break_and_break_if() {
    let (n, one, fifty, c, c2) = (Reg(2), Reg(1), Reg(3), Reg(4), Reg(5));
    let code = vec![
        Op::LoopBegin { exit_pc: 10 }, // 0
        Op::ULe {
            dst: c,
            a: Reg(0),
            b: n,
        }, // 1
        Op::If {
            cond: c,
            else_pc: 4,
        }, // 2
        Op::Break { skip: 4 },         // 3
        Op::EndIf,                     // 4
        Op::IAdd {
            dst: c2,
            a: n,
            b: one,
        }, // 5
        Op::MovMasked { dst: n, src: c2 }, // 6
        Op::LoopContinuing { end_pc: 9 }, // 7
        Op::IEq {
            dst: c,
            a: n,
            b: fifty,
        }, // 8
        Op::BreakIf { cond: c },       // 9 -> must be before LoopEnd
        Op::LoopEnd { body_pc: 1 },    // 10
    ];
    // Fix up: BreakIf at 9, LoopEnd at 10, exit after it (11).
    let mut code = code;
    code[0] = Op::LoopBegin { exit_pc: 11 };
    code[7] = Op::LoopContinuing { end_pc: 10 };
    let p = program(code, 6, vec![(one, 1), (fifty, 50), (n, 0)]);
    let inputs: Vec<u32> = (0..70).collect();
    let (got, stats) = run_all(&p, &inputs, n, &mut vec![]);
    let want: Vec<u32> = inputs.iter().map(|&i| i.min(50)).collect();
    assert_eq!(got, want);
    assert!(stats.divergent_branches > 0);
    assert!(stats.simd_efficiency() < 1.0);
}

/// `loop { if (r0 > 3) { return } continue-ish }` inside a call, then code
/// after the call still runs for every lane.
#[test]
fn return_from_call_reconverges_at_call_end() {
    let (c, out, three, seven, nine) = (Reg(2), Reg(3), Reg(4), Reg(5), Reg(6));
    let code = vec![
        Op::CallBegin { func: 0 }, // 0
        Op::ULt {
            dst: c,
            a: three,
            b: Reg(0),
        }, // 1
        Op::If {
            cond: c,
            else_pc: 5,
        }, // 2
        Op::MovMasked {
            dst: out,
            src: seven,
        }, // 3
        Op::Return { skip: 5 },    // 4
        Op::EndIf,                 // 5
        Op::MovMasked {
            dst: out,
            src: nine,
        }, // 6
        Op::CallEnd,               // 7
        Op::IAdd {
            dst: out,
            a: out,
            b: Reg(0),
        }, // 8
    ];
    let p = program(code, 7, vec![(three, 3), (seven, 7), (nine, 9)]);
    let inputs: Vec<u32> = (0..8).collect();
    let (got, _) = run_all(&p, &inputs, out, &mut vec![]);
    let want: Vec<u32> = inputs
        .iter()
        .map(|&i| if i > 3 { 7 + i } else { 9 + i })
        .collect();
    assert_eq!(got, want);
}

/// `switch r0 { case 1, 2: { out = 5 } case 3: { out = 6; break } default: { out = 7 } }`
/// with `case 1` falling through into `case 2`'s body.
#[test]
fn switch_with_fallthrough_and_default() {
    let (out, c1, c2, c3, cd) = (Reg(1), Reg(2), Reg(3), Reg(4), Reg(5));
    let (k1, k2, k3, five, six, seven, t) =
        (Reg(6), Reg(7), Reg(8), Reg(9), Reg(10), Reg(11), Reg(12));
    let code = vec![
        Op::IEq {
            dst: c1,
            a: Reg(0),
            b: k1,
        }, // 0
        Op::IEq {
            dst: c2,
            a: Reg(0),
            b: k2,
        }, // 1
        Op::IEq {
            dst: c3,
            a: Reg(0),
            b: k3,
        }, // 2
        Op::Or {
            dst: t,
            a: c1,
            b: c2,
        }, // 3
        Op::Or {
            dst: t,
            a: t,
            b: c3,
        }, // 4
        Op::BoolNot { dst: cd, a: t }, // 5
        Op::SwitchBegin,               // 6
        Op::Case {
            cond: c1,
            fallthrough: false,
            next_pc: 8,
        }, // 7 (empty body, falls through)
        Op::Case {
            cond: c2,
            fallthrough: true,
            next_pc: 10,
        }, // 8
        Op::MovMasked {
            dst: out,
            src: five,
        }, // 9
        Op::Case {
            cond: c3,
            fallthrough: false,
            next_pc: 13,
        }, // 10
        Op::MovMasked { dst: out, src: six }, // 11
        Op::Break { skip: 13 },        // 12
        Op::Case {
            cond: cd,
            fallthrough: false,
            next_pc: 15,
        }, // 13
        Op::MovMasked {
            dst: out,
            src: seven,
        }, // 14
        Op::SwitchEnd,                 // 15
    ];
    let consts = vec![
        (k1, 1),
        (k2, 2),
        (k3, 3),
        (five, 5),
        (six, 6),
        (seven, 7),
        (out, 0),
    ];
    let p = program(code, 13, consts);
    let (got, _) = run_all(&p, &[0, 1, 2, 3, 4, 1, 3], out, &mut vec![]);
    assert_eq!(got, [7, 5, 5, 6, 7, 5, 6]);
}

#[test]
fn kill_removes_lanes_for_good() {
    let (c, out, one, two) = (Reg(2), Reg(3), Reg(4), Reg(5));
    let code = vec![
        Op::MovMasked { dst: out, src: one },
        Op::And {
            dst: c,
            a: Reg(0),
            b: one,
        },
        Op::If {
            cond: c,
            else_pc: 4,
        },
        Op::Kill { skip: 4 },
        Op::EndIf,
        Op::MovMasked { dst: out, src: two },
    ];
    let p = program(code, 6, vec![(one, 1), (two, 2)]);
    let mut warp = Warp::new(&p, 8).unwrap();
    warp.start(0xff);
    for l in 0..8 {
        warp.reg_mut(Reg(0))[l] = l as u32;
    }
    warp.run(&p, &[&[]], &ExecOptions::default()).unwrap();
    assert_eq!(warp.discarded(), 0xaa);
    assert_eq!(warp.reg(out), [2, 1, 2, 1, 2, 1, 2, 1]);
}

/// A step limit pauses the warp; running again resumes where it stopped
/// and gives the same result and counts as one uninterrupted run.
#[test]
fn stepping_pauses_and_resumes() {
    let (one, out) = (Reg(1), Reg(2));
    let code = vec![
        Op::IAdd {
            dst: out,
            a: Reg(0),
            b: one,
        },
        Op::IAdd {
            dst: out,
            a: out,
            b: one,
        },
        Op::IAdd {
            dst: out,
            a: out,
            b: one,
        },
    ];
    let p = program(code, 3, vec![(one, 1)]);
    let mut warp = Warp::new(&p, 4).unwrap();
    warp.start(0b1111);
    for l in 0..4 {
        warp.reg_mut(Reg(0))[l] = l as u32 * 10;
    }
    let step = ExecOptions {
        step_limit: Some(1),
        profile: true,
        ..ExecOptions::default()
    };
    let mut pcs = vec![];
    loop {
        match warp.run(&p, &[&[]], &step).unwrap() {
            Status::Paused => pcs.push(warp.pc()),
            Status::Done => break,
            Status::Barrier => unreachable!(),
        }
    }
    assert_eq!(pcs, [1, 2, 3]);
    assert_eq!(warp.reg(out), [3, 13, 23, 33]);
    assert_eq!(warp.stats().issued, 4); // three adds and End
    assert_eq!(warp.stats().active_lanes, 16);
    assert_eq!(warp.stats().profile[..4], [(1, 4); 4]);
}

#[test]
fn endless_loop_hits_the_budget() {
    let p = program(
        vec![Op::LoopBegin { exit_pc: 2 }, Op::LoopEnd { body_pc: 1 }],
        1,
        vec![],
    );
    let mut warp = Warp::new(&p, 4).unwrap();
    warp.start(0b0110);
    let options = ExecOptions {
        budget: 10_000,
        ..ExecOptions::default()
    };
    let err = warp.run(&p, &[&[]], &options).unwrap_err();
    assert_eq!(err.kind, TrapKind::BudgetExceeded { budget: 10_000 });
    assert_eq!(err.pc, 1);
    assert_eq!(err.lane, Some(1));
}

#[test]
fn the_budget_counts_across_paused_runs_and_restarts_with_the_warp() {
    // The debugger runs a warp one instruction at a time: the budget is
    // the warp's since its start, not each run's.
    let p = program(
        vec![Op::LoopBegin { exit_pc: 2 }, Op::LoopEnd { body_pc: 1 }],
        1,
        vec![],
    );
    let mut warp = Warp::new(&p, 2).unwrap();
    let step = ExecOptions {
        budget: 100,
        step_limit: Some(1),
        ..ExecOptions::default()
    };
    for _ in 0..2 {
        warp.start(0b11);
        let mut runs = 0;
        let err = loop {
            runs += 1;
            match warp.run(&p, &[&[]], &step) {
                Ok(Status::Paused) if runs < 1000 => {}
                Ok(s) => panic!("{s:?} after {runs} runs"),
                Err(e) => break e,
            }
        };
        assert_eq!(err.kind, TrapKind::BudgetExceeded { budget: 100 });
        // About 100 instructions, in runs of one; a new start counts afresh.
        assert!((100..=102).contains(&runs), "{runs}");
    }
}

/// `fn f() { loop { if r0 > 3 { out = 7; return/discard; } n += 1;
/// continuing { break if n == 4 } } out = 9; }` then `out += n`: the lanes
/// that leave inside the loop never run again, in the loop or after it,
/// and the others loop on.
fn leave_from_a_loop(leave: Op) -> Program {
    let (one, three, four, seven, nine) = (Reg(1), Reg(2), Reg(3), Reg(4), Reg(5));
    let (n, c, n1, out) = (Reg(6), Reg(7), Reg(8), Reg(9));
    let code = vec![
        Op::CallBegin { func: 0 },     // 0
        Op::LoopBegin { exit_pc: 13 }, // 1
        Op::ULt {
            dst: c,
            a: three,
            b: Reg(0),
        }, // 2
        Op::If {
            cond: c,
            else_pc: 6,
        }, // 3
        Op::MovMasked {
            dst: out,
            src: seven,
        }, // 4
        leave,                         // 5 (skip to 6)
        Op::EndIf,                     // 6
        Op::IAdd {
            dst: n1,
            a: n,
            b: one,
        }, // 7
        Op::MovMasked { dst: n, src: n1 }, // 8
        Op::LoopContinuing { end_pc: 12 }, // 9
        Op::IEq {
            dst: c,
            a: n,
            b: four,
        }, // 10
        Op::BreakIf { cond: c },       // 11
        Op::LoopEnd { body_pc: 2 },    // 12
        Op::MovMasked {
            dst: out,
            src: nine,
        }, // 13
        Op::CallEnd,                   // 14
        Op::IAdd {
            dst: out,
            a: out,
            b: n,
        }, // 15
    ];
    program(
        code,
        10,
        vec![
            (one, 1),
            (three, 3),
            (four, 4),
            (seven, 7),
            (nine, 9),
            (n, 0),
            (out, 0),
        ],
    )
}

#[test]
fn lanes_returning_inside_a_loop_leave_the_loop_and_the_code_after_it() {
    let p = leave_from_a_loop(Op::Return { skip: 6 });
    let inputs: Vec<u32> = (0..70).collect();
    let (got, stats) = run_all(&p, &inputs, Reg(9), &mut vec![]);
    // Returned lanes: out = 7, n = 0; the others loop 4 times: 9 + 4.
    let want: Vec<u32> = inputs.iter().map(|&i| if i > 3 { 7 } else { 13 }).collect();
    assert_eq!(got, want);
    // The stats count the lanes arriving at the `if` and taking it, at any
    // width: 66 lanes once (they return), 4 lanes 4 times.
    let site = &stats.sites[3];
    assert_eq!((site.lanes_in, site.lanes_taken), (66 + 4 * 4, 66));
}

#[test]
fn lanes_discarded_inside_a_loop_leave_everything_after() {
    // A program without derivatives: `discard` ends the lanes at once.
    let p = leave_from_a_loop(Op::Kill { skip: 6 });
    let inputs: Vec<u32> = (0..70).collect();
    let (got, _) = run_all(&p, &inputs, Reg(9), &mut vec![]);
    // Discarded lanes keep out = 7 and skip the `out += n` after the call.
    let want: Vec<u32> = inputs.iter().map(|&i| if i > 3 { 7 } else { 13 }).collect();
    assert_eq!(got, want);
}

/// `loop { n += 1; continuing { break if n == r0 } }`, with `n` in r2.
fn counted_loop() -> Program {
    let (one, n, n1, c) = (Reg(1), Reg(2), Reg(3), Reg(4));
    let code = vec![
        Op::LoopBegin { exit_pc: 7 }, // 0
        Op::IAdd {
            dst: n1,
            a: n,
            b: one,
        }, // 1
        Op::MovMasked { dst: n, src: n1 }, // 2
        Op::LoopContinuing { end_pc: 6 }, // 3
        Op::IEq {
            dst: c,
            a: n,
            b: Reg(0),
        }, // 4
        Op::BreakIf { cond: c },      // 5
        Op::LoopEnd { body_pc: 1 },   // 6
    ];
    program(code, 5, vec![(one, 1), (n, 0)])
}

#[test]
fn the_budget_allows_exactly_its_count() {
    let p = counted_loop();
    let run = |budget: u64| {
        let mut warp = Warp::new(&p, 1).unwrap();
        warp.start(1);
        warp.reg_mut(Reg(0))[0] = 3;
        let options = ExecOptions {
            budget,
            ..ExecOptions::default()
        };
        let status = warp.run(&p, &[&[]], &options);
        (status, warp.stats().issued)
    };
    let (status, issued) = run(0);
    assert_eq!(status, Ok(Status::Done));
    // The budget is checked at each `LoopEnd`; the last one is the
    // instruction before the final `End`.
    let at_last_loop_end = issued - 1;
    assert_eq!(run(at_last_loop_end).0, Ok(Status::Done));
    let e = run(at_last_loop_end - 1).0.unwrap_err();
    assert_eq!(
        e.kind,
        TrapKind::BudgetExceeded {
            budget: at_last_loop_end - 1
        }
    );
}

#[test]
fn lanes_leaving_by_break_if_are_not_active_at_the_loop_end() {
    // Lane l loops l + 1 times: at the k-th `LoopEnd` the lanes with
    // l >= k are still running (those that left by `break if` are not).
    let p = counted_loop();
    let mut warp = Warp::new(&p, 4).unwrap();
    warp.start(0b1111);
    for l in 0..4 {
        warp.reg_mut(Reg(0))[l] = l as u32 + 1;
    }
    let options = ExecOptions {
        profile: true,
        ..ExecOptions::default()
    };
    assert_eq!(warp.run(&p, &[&[]], &options), Ok(Status::Done));
    let profile = &warp.stats().profile;
    // 4 executions of LoopEnd with 3 + 2 + 1 + 0 lanes still looping.
    assert_eq!(profile[6], (4, 3 + 2 + 1));
    // The body ran with 4, 3, 2 and 1 lanes.
    assert_eq!(profile[1], (4, 4 + 3 + 2 + 1));
    assert_eq!(warp.reg(Reg(2)), &[1, 2, 3, 4]);
}

#[test]
fn a_falling_through_case_keeps_the_lanes_it_carries_and_takes() {
    // `exec = (parent & cond) | (fallthrough ? exec : 0)`: a lane carried
    // in from the previous case and matching this one stays active.
    let (c1, c2, out, one) = (Reg(1), Reg(2), Reg(3), Reg(4));
    let code = vec![
        Op::SwitchBegin, // 0
        Op::Case {
            cond: c1,
            fallthrough: false,
            next_pc: 2,
        }, // 1
        Op::Case {
            cond: c2,
            fallthrough: true,
            next_pc: 4,
        }, // 2
        Op::IAdd {
            dst: out,
            a: out,
            b: one,
        }, // 3
        Op::SwitchEnd,   // 4
    ];
    let p = program(code, 5, vec![(c1, 1), (c2, 1), (one, 1), (out, 0)]);
    let mut warp = Warp::new(&p, 2).unwrap();
    warp.start(0b11);
    assert_eq!(
        warp.run(&p, &[&[]], &ExecOptions::default()),
        Ok(Status::Done)
    );
    assert_eq!(warp.reg(out), &[1, 1]);
}

#[test]
fn when_every_lane_leaves_the_code_up_to_the_skip_is_not_issued() {
    // `return` with every lane active jumps over the rest of the body.
    let (out, one) = (Reg(1), Reg(2));
    let add = Op::IAdd {
        dst: out,
        a: out,
        b: one,
    };
    let code = vec![
        Op::CallBegin { func: 0 }, // 0
        Op::Return { skip: 4 },    // 1
        add,                       // 2
        add,                       // 3
        Op::CallEnd,               // 4
        add,                       // 5
    ];
    let p = program(code, 3, vec![(one, 1), (out, 0)]);
    let mut warp = Warp::new(&p, 4).unwrap();
    warp.start(0b1111);
    assert_eq!(
        warp.run(&p, &[&[]], &ExecOptions::default()),
        Ok(Status::Done)
    );
    assert_eq!(warp.reg(out), &[1; 4]);
    // CallBegin, Return, CallEnd, the add after the call, End.
    assert_eq!(warp.stats().issued, 5);
    // A finished warp stays at its `End`.
    assert_eq!(warp.pc() as usize, p.code.len() - 1);
}
