//! Which WGSL variables are in scope at an instruction: the one definition
//! that `print`, `info locals`, breakpoint conditions, watches, render
//! probes and the DAP server's scopes and evaluations all use.
//!
//! The compiler records every named variable ([`VarInfo`]) with the
//! inlined function it belongs to (`function`, an index into
//! `Program::functions`) and the instructions from its declaration to the
//! end of the block that declares it (`scope`). Over that data, WGSL's
//! rules are:
//!
//! - **Declaration to end of block.** A variable is visible at `pc` when
//!   its `scope` contains `pc`: from its declaration (not before) to the
//!   end of its block (not after). Function parameters are declared at
//!   the function's start and end with its body.
//! - **One frame.** A function sees its own parameters and variables,
//!   never its caller's: an inlined callee is a frame of its own, and the
//!   variables in scope are those of one frame (the innermost one when
//!   the warp stops; any frame of the call stack when a front end selects
//!   it). Module-scope `var<private>` variables, which the compiler
//!   records with the entry point (frame 0) and marks
//!   `VarInfo::module_scope`, are visible in every frame (a local of the
//!   same name, declared later, shadows them).
//! - **Shadowing.** A declaration in an inner block shadows an outer one of
//!   the same name while the inner block is in scope. Blocks nest, so of
//!   the visible variables of one name the innermost is the one declared
//!   last: the latest `scope.start`; when no instruction separates the two
//!   declarations (`let x = 1.0; { let x = 2.0; ...`, constants emit no
//!   code), the one whose scope ends first, then the one recorded last
//!   (the compiler records declarations in source order).
//!
//! This module depends on the bytecode only; the debugger's modules above
//! it ask it, and none of them filters variables on its own.

use std::cmp::Reverse;
use std::collections::HashSet;
use wgsim_vm::bytecode::{Frame, Op, Pc, VarInfo};

/// Whether `var` belongs to frame `function` (or to the module) and is in
/// scope at `pc`.
fn visible(var: &VarInfo, pc: Pc, function: u32) -> bool {
    (var.function == function || var.module_scope) && var.scope.contains(&pc)
}

/// How deep a visible variable is declared: of two visible variables of
/// one name, the one with the larger key shadows the other. `index` is
/// the variable's position in `DebugInfo::vars` (declaration order).
fn depth(index: usize, var: &VarInfo) -> (Pc, Reverse<Pc>, usize) {
    (var.scope.start, Reverse(var.scope.end), index)
}

/// The variables of frame `function` in scope at `pc`, without those an
/// inner declaration of the same name shadows. Innermost (latest
/// declared) first; variables declared at the same instruction keep their
/// declaration order.
pub fn in_scope(vars: &[VarInfo], pc: Pc, function: u32) -> Vec<&VarInfo> {
    let mut candidates: Vec<(usize, &VarInfo)> = vars
        .iter()
        .enumerate()
        .filter(|(_, v)| visible(v, pc, function))
        .collect();
    candidates.sort_by_key(|&(i, v)| Reverse(depth(i, v)));
    let mut names = HashSet::new();
    candidates.retain(|(_, v)| names.insert(v.name.as_str()));
    candidates.sort_by_key(|&(i, v)| (Reverse(v.scope.start), i));
    candidates.into_iter().map(|(_, v)| v).collect()
}

/// The variable `name` as frame `function` sees it at `pc`: the one of
/// [`in_scope`] with that name.
pub fn lookup<'v>(vars: &'v [VarInfo], pc: Pc, function: u32, name: &str) -> Option<&'v VarInfo> {
    vars.iter()
        .enumerate()
        .filter(|(_, v)| v.name == name && visible(v, pc, function))
        .max_by_key(|&(i, v)| depth(i, v))
        .map(|(_, v)| v)
}

/// The function a warp executes, from its control stack: the innermost
/// inlined call, or the entry point (0).
pub fn function_of(frames: &[Frame]) -> u32 {
    frames
        .iter()
        .rev()
        .find_map(|f| match f {
            Frame::Call { func, .. } => Some(*func),
            _ => None,
        })
        .unwrap_or(0)
}

/// The function instruction `pc` belongs to, read from the code: inlined
/// calls are `CallBegin { func } ... CallEnd` and nest, so it is the
/// innermost call open before `pc` (0, the entry point, if none). The same
/// as [`function_of`] for a warp stopped at `pc`.
pub fn function_at(code: &[Op], pc: Pc) -> u32 {
    let mut calls = Vec::new();
    for op in code.iter().take(pc as usize) {
        match *op {
            Op::CallBegin { func } => calls.push(func),
            Op::CallEnd => {
                calls.pop();
            }
            _ => {}
        }
    }
    calls.last().copied().unwrap_or(0)
}

#[cfg(test)]
mod tests {
    use super::*;
    use wgsim_vm::bytecode::{Reg, ScalarKind};

    fn var(name: &str, function: u32, scope: std::ops::Range<Pc>, first: u32) -> VarInfo {
        VarInfo {
            name: name.into(),
            type_name: "f32".into(),
            components: vec![ScalarKind::Float],
            first: Reg(first),
            scope,
            function,
            module_scope: false,
        }
    }

    fn names(vars: &[&VarInfo]) -> Vec<(String, u32)> {
        vars.iter().map(|v| (v.name.clone(), v.first.0)).collect()
    }

    /// `fn main(p) { let x = 1.0; { let x = 2.0; let y = x; A } B }` where
    /// both `x` are constants (declared at the same instruction, 2), the
    /// inner block is instructions 2..6 and the body 2..9.
    fn nested() -> Vec<VarInfo> {
        vec![
            var("p", 0, 0..10, 1),
            var("x", 0, 2..9, 2),
            var("x", 0, 2..6, 3),
            var("y", 0, 4..6, 4),
        ]
    }

    #[test]
    fn an_inner_declaration_shadows_an_outer_one_in_its_block() {
        let vars = nested();
        // Inside the inner block: one `x`, the inner one.
        assert_eq!(
            names(&in_scope(&vars, 5, 0)),
            [("y".into(), 4), ("x".into(), 3), ("p".into(), 1)]
        );
        assert_eq!(lookup(&vars, 5, 0, "x").map(|v| v.first.0), Some(3));
        // Before `y` is declared, it is not visible.
        assert_eq!(
            names(&in_scope(&vars, 3, 0)),
            [("x".into(), 3), ("p".into(), 1)]
        );
        assert_eq!(lookup(&vars, 3, 0, "y"), None);
        // After the inner block: the outer `x` again, and no `y`.
        assert_eq!(
            names(&in_scope(&vars, 7, 0)),
            [("x".into(), 2), ("p".into(), 1)]
        );
        assert_eq!(lookup(&vars, 7, 0, "x").map(|v| v.first.0), Some(2));
        // Before any declaration: the parameter alone.
        assert_eq!(names(&in_scope(&vars, 1, 0)), [("p".into(), 1)]);
        assert_eq!(lookup(&vars, 1, 0, "x"), None);
    }

    #[test]
    fn identical_scopes_go_to_the_later_declaration() {
        // `{ let x = 1.0; { let x = 2.0; A } }` with no code after the
        // inner block: the compiler records the same range for both.
        let vars = vec![var("x", 0, 2..6, 2), var("x", 0, 2..6, 3)];
        assert_eq!(names(&in_scope(&vars, 4, 0)), [("x".into(), 3)]);
        assert_eq!(lookup(&vars, 4, 0, "x").map(|v| v.first.0), Some(3));
    }

    #[test]
    fn a_later_start_wins_over_an_earlier_one() {
        // `let x = f(); { let x = g(); A }`: code separates them.
        let vars = vec![var("x", 0, 1..9, 2), var("x", 0, 4..6, 3)];
        assert_eq!(lookup(&vars, 5, 0, "x").map(|v| v.first.0), Some(3));
        assert_eq!(lookup(&vars, 3, 0, "x").map(|v| v.first.0), Some(2));
        assert_eq!(lookup(&vars, 6, 0, "x").map(|v| v.first.0), Some(2));
    }

    #[test]
    fn module_scope_variables_are_visible_in_every_frame() {
        // `var<private> g;` (recorded with the entry point), main calls
        // f at 3..8, which declares its own `g` at 6.
        let mut g = var("g", 0, 1..12, 1);
        g.module_scope = true;
        let vars = vec![g, var("v", 1, 4..8, 2), var("g", 1, 6..8, 3)];
        assert_eq!(lookup(&vars, 5, 1, "g").map(|v| v.first.0), Some(1));
        assert_eq!(
            names(&in_scope(&vars, 5, 1)),
            [("v".into(), 2), ("g".into(), 1)]
        );
        // The callee's own `g` shadows the module's in its frame only.
        assert_eq!(lookup(&vars, 7, 1, "g").map(|v| v.first.0), Some(3));
        assert_eq!(lookup(&vars, 7, 0, "g").map(|v| v.first.0), Some(1));
    }

    #[test]
    fn an_inlined_callee_is_a_frame_of_its_own() {
        // main(acc) calls scale(v) at 3..8; `acc` is in scope throughout.
        let vars = vec![
            var("acc", 0, 1..12, 1),
            var("v", 1, 4..7, 2),
            var("acc", 1, 5..7, 3),
        ];
        assert_eq!(names(&in_scope(&vars, 4, 1)), [("v".into(), 2)]);
        // The callee does not see its caller's `acc`...
        assert_eq!(lookup(&vars, 4, 1, "acc"), None);
        // ... until it declares its own, which does not hide the caller's
        // in the caller's frame.
        assert_eq!(lookup(&vars, 6, 1, "acc").map(|v| v.first.0), Some(3));
        assert_eq!(lookup(&vars, 6, 0, "acc").map(|v| v.first.0), Some(1));
        assert_eq!(names(&in_scope(&vars, 6, 0)), [("acc".into(), 1)]);
    }

    #[test]
    fn the_function_of_an_instruction() {
        use Op::*;
        let op = Mov {
            dst: Reg(0),
            src: Reg(1),
        };
        let code = [
            op,
            CallBegin { func: 1 },
            op,
            CallBegin { func: 2 },
            op,
            CallEnd,
            op,
            CallEnd,
            op,
        ];
        let at: Vec<u32> = (0..code.len() as Pc)
            .map(|pc| function_at(&code, pc))
            .collect();
        // A `CallBegin` belongs to the caller, its `CallEnd` to the callee.
        assert_eq!(at, [0, 0, 1, 1, 2, 2, 1, 1, 0]);
        assert_eq!(function_of(&[]), 0);
        let frames = [
            Frame::Call { parent: 1, func: 1 },
            Frame::If {
                parent: 1,
                else_mask: 0,
            },
        ];
        assert_eq!(function_of(&frames), 1);
    }
}
