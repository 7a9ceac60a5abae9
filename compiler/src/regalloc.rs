//! Register allocation: values whose lifetimes do not overlap share a
//! register.
//!
//! The lowering gives every value a register of its own (a `vec3` three),
//! so the register file grows with the length of the shader, not with what
//! is live at once: the Blinn-Phong kernel had 184 registers, 47 KB per
//! warp of 64 lanes, more than the L1 data cache of the CPUs it runs on,
//! and every instruction's operands then came from the L2. This pass,
//! run last, renumbers the registers so that the file holds only what is
//! live at the same time.
//!
//! # Blocks
//!
//! Instructions name runs of consecutive registers (a vector operand, a
//! `dot` product's inputs, a variable's components, a stage input). Every
//! register named together with another is kept in one *block*: the
//! maximal run of registers chained by such ranges, moved as a unit so
//! that every range stays consecutive.
//!
//! # Live intervals
//!
//! A block lives from its first to its last mention in program order
//! (pcs), widened by:
//!
//! - constants (preloaded when a warp is created, read by every run):
//!   the whole program, and never shared (except by an identical constant);
//!   constants nothing reads any more are dropped;
//! - stage inputs (written before the program starts): from pc 0; stage
//!   outputs (read after it ends): to the end;
//! - variables the debugger shows: their whole scope;
//! - registers whose first mention is not an instruction overwriting them
//!   in every lane (a masked move, an atomic result, a read): the whole
//!   program, as they may hold what an earlier run left;
//! - loops: a block mentioned inside a loop lives across the whole loop
//!   unless it is *iteration-local*: every mention inside the loop, the
//!   first one overwriting the register in every lane, and every other
//!   mention inside the innermost structured region (then-branch,
//!   else-branch, loop body, continuing block, case, inlined call) of that
//!   first one. Lanes only leave a region before its end, never join it,
//!   so a lane reading the register in an iteration wrote it earlier in
//!   that iteration: nothing flows around the back edge.
//!
//! Outside loops every instruction runs at most once per run, in pc order,
//! and the lowering never reads a register in a lane before writing it in
//! that lane (except constants and inputs), so blocks with disjoint
//! intervals can share registers. Blocks are placed first-fit in order of
//! their start (optimal for single registers: interval graph colouring).
//!
//! Results are bit for bit those of the unallocated program (the tests run
//! every shipped shader both ways); [`crate::CompileOptions::share_registers`]
//! switches the pass off.

use crate::peephole::full_write;
use std::collections::HashMap;
use wgsim_vm::bytecode::{Op, Program, Reg};

/// Renumber `program`'s registers so that values whose live intervals do
/// not overlap share registers (see the module documentation). Leaves a
/// program whose control flow it cannot parse unchanged.
pub fn share_registers(program: &mut Program) {
    let Some(region) = regions(&program.code) else {
        return;
    };
    let (mut blocks, block_of) = blocks(program);
    live_intervals(program, &region, &mut blocks, &block_of);
    widen_over_loops(&program.code, &mut blocks);
    let (placed, num_regs) = place(&blocks);
    rewrite(program, &blocks, &block_of, &placed);
    program.num_regs = num_regs;
}

/// The blocks of `program`'s registers (runs chained by the ranges its
/// instructions, variables and stage slots name), and each register's block.
fn blocks(program: &Program) -> (Vec<Block>, Vec<usize>) {
    let nregs = program.num_regs as usize;
    // `link[r]` joins register r and r + 1.
    let mut link = vec![false; nregs];
    let mut join = |first: Reg, count: u32| {
        for k in 1..count {
            if let Some(l) = link.get_mut((first.0 + k - 1) as usize) {
                *l = true;
            }
        }
    };
    for op in &program.code {
        for (first, count) in program.op_reg_ranges(op) {
            join(first, count);
        }
    }
    for v in &program.debug.vars {
        join(v.first, v.components.len() as u32);
    }
    for s in program.inputs.iter().chain(&program.outputs) {
        join(s.first, s.components);
    }
    let mut block_of = vec![0usize; nregs];
    let mut blocks: Vec<Block> = Vec::new();
    for r in 0..nregs {
        if r == 0 || !link[r - 1] {
            blocks.push(Block {
                first: r as u32,
                size: 0,
                lo: usize::MAX,
                hi: 0,
                local: true,
                constant: None,
            });
        }
        let b = blocks.len() - 1;
        blocks[b].size += 1;
        block_of[r] = b;
    }
    (blocks, block_of)
}

/// Each block's live interval from its mentions, widened for stage slots,
/// debugger scopes, constants and registers read before they are fully
/// written; whether it is iteration-local; and its constant, if it is a
/// lone one.
fn live_intervals(
    program: &Program,
    region: &[(usize, usize)],
    blocks: &mut [Block],
    block_of: &[usize],
) {
    let nregs = program.num_regs as usize;
    let len = program.code.len();
    // Mentions of each register, and whether the first one overwrites it
    // in every lane without reading it.
    let mut first = vec![usize::MAX; nregs];
    let mut last = vec![0usize; nregs];
    let mut clean = vec![false; nregs];
    for (pc, op) in program.code.iter().enumerate() {
        let ranges = program.op_reg_ranges(op);
        let written = full_write(op);
        for (k, &(base, count)) in ranges.iter().enumerate() {
            for r in base.0..base.0 + count {
                let r = r as usize;
                if r >= nregs {
                    continue;
                }
                if first[r] == usize::MAX {
                    first[r] = pc;
                    let is_written = k == 0 && written;
                    let is_read = ranges
                        .iter()
                        .skip(usize::from(written))
                        .any(|&(b, c)| (b.0..b.0 + c).contains(&(r as u32)));
                    clean[r] = is_written && !is_read;
                }
                last[r] = pc;
            }
        }
    }
    for b in blocks.iter_mut() {
        for r in b.first as usize..(b.first + b.size) as usize {
            if first[r] == usize::MAX {
                continue;
            }
            b.lo = b.lo.min(first[r]);
            b.hi = b.hi.max(last[r]);
            let (start, end) = region[first[r]];
            b.local &= clean[r] && start <= first[r] && last[r] < end;
        }
    }
    let mut widen = |r: Reg, lo: usize, hi: usize| {
        if let Some(&b) = block_of.get(r.idx()) {
            blocks[b].lo = blocks[b].lo.min(lo);
            blocks[b].hi = blocks[b].hi.max(hi);
        }
    };
    for s in &program.inputs {
        widen(s.first, 0, 0);
    }
    for s in &program.outputs {
        widen(s.first, len, len);
    }
    for v in &program.debug.vars {
        widen(v.first, v.scope.start as usize, v.scope.end as usize);
    }
    let mut input = vec![false; nregs];
    for s in &program.inputs {
        for k in 0..s.components {
            if let Some(i) = input.get_mut((s.first.0 + k) as usize) {
                *i = true;
            }
        }
    }
    let mut constant_bits = vec![None; nregs];
    for &(r, bits) in &program.constants {
        if let Some(c) = constant_bits.get_mut(r.idx()) {
            *c = Some(bits);
        }
    }
    for b in blocks.iter_mut() {
        let regs = b.first as usize..(b.first + b.size) as usize;
        let preloaded = regs.clone().any(|r| constant_bits[r].is_some());
        let stale = regs
            .clone()
            .any(|r| first[r] != usize::MAX && !clean[r] && !input[r]);
        // (A block nothing mentions stays unplaced: an unused constant goes.)
        if (preloaded || stale) && b.lo <= b.hi {
            b.lo = 0;
            b.hi = len;
            b.local = false;
        }
        // A lone constant (which nothing writes) may share with its equals.
        if b.size == 1 {
            b.constant = constant_bits[b.first as usize];
        }
    }
}

/// Widen the blocks that are not iteration-local to every loop they meet,
/// until nothing changes (a widened block may now meet an outer loop).
fn widen_over_loops(code: &[Op], blocks: &mut [Block]) {
    let loops = loops(code);
    let mut changed = true;
    while changed {
        changed = false;
        for &(begin, end) in &loops {
            for b in blocks.iter_mut() {
                if b.lo > b.hi || b.hi < begin || b.lo > end {
                    continue;
                }
                let inside = begin < b.lo && b.hi < end;
                if !(inside && b.local) && (b.lo > begin || b.hi < end) {
                    b.lo = b.lo.min(begin);
                    b.hi = b.hi.max(end);
                    changed = true;
                }
            }
        }
    }
}

/// First-fit placement in order of start: each live block's first
/// register, and the size of the register file.
fn place(blocks: &[Block]) -> (Vec<Option<u32>>, u32) {
    let mut order: Vec<usize> = (0..blocks.len())
        .filter(|&b| blocks[b].lo <= blocks[b].hi)
        .collect();
    order.sort_by_key(|&b| (blocks[b].lo, std::cmp::Reverse(blocks[b].size)));
    // Per register: the end of the interval last placed there.
    let mut busy: Vec<Option<usize>> = Vec::new();
    let mut placed = vec![None; blocks.len()];
    let mut shared_constant: HashMap<u32, u32> = HashMap::new();
    for &b in &order {
        let Block {
            size,
            lo,
            hi,
            constant,
            ..
        } = blocks[b];
        if let Some(&p) = constant.and_then(|bits| shared_constant.get(&bits)) {
            placed[b] = Some(p);
            continue;
        }
        let size = size as usize;
        let free = |busy: &[Option<usize>], p: usize| {
            (p..p + size).all(|q| busy.get(q).copied().flatten().is_none_or(|h| h < lo))
        };
        let p = (0..)
            .find(|&p| free(&busy, p))
            .expect("an unbounded search");
        if busy.len() < p + size {
            busy.resize(p + size, None);
        }
        for q in &mut busy[p..p + size] {
            *q = Some(hi);
        }
        placed[b] = Some(p as u32);
        if let Some(bits) = constant {
            shared_constant.insert(bits, p as u32);
        }
    }
    (placed, busy.len() as u32)
}

/// Rewrite every register `program` names to its placed block's register;
/// constants nothing mentions any more are dropped.
fn rewrite(program: &mut Program, blocks: &[Block], block_of: &[usize], placed: &[Option<u32>]) {
    let place = |r: Reg| -> Option<Reg> {
        let b = *block_of.get(r.idx())?;
        placed[b].map(|p| Reg(p + r.0 - blocks[b].first))
    };
    let map = |r: Reg| place(r).unwrap_or(r);
    for image in &mut program.image_ops {
        for (r, _) in image.operands_mut() {
            *r = map(*r);
        }
    }
    for op in &mut program.code {
        if let Op::Image { index, regs, nregs } = op {
            if let Some(image) = program.image_ops.get(*index as usize) {
                (*regs, *nregs) = image.reg_window();
            }
            continue;
        }
        for (r, _) in op.operands_mut() {
            *r = map(*r);
        }
    }
    let mut constants: Vec<(Reg, u32)> = program
        .constants
        .iter()
        .filter_map(|&(r, bits)| Some((place(r)?, bits)))
        .collect();
    constants.sort_by_key(|&(r, _)| r.0);
    constants.dedup();
    program.constants = constants;
    for s in program.inputs.iter_mut().chain(&mut program.outputs) {
        s.first = map(s.first);
    }
    for v in &mut program.debug.vars {
        v.first = map(v.first);
    }
}

/// A run of registers moved as one.
#[derive(Clone, Copy)]
struct Block {
    first: u32,
    size: u32,
    /// The live interval, pcs `lo..=hi` (empty while `lo > hi`).
    lo: usize,
    hi: usize,
    /// Every register iteration-local if the block sits inside a loop.
    local: bool,
    /// The bits of a lone constant register, shared by equal constants.
    constant: Option<u32>,
}

/// For each pc, the innermost structured region `start..end` it lies in:
/// the whole program, a then- or else-branch, a loop body or continuing
/// block, a switch case or an inlined call (the instruction that opens or
/// closes a region belongs to the enclosing one). `None` if the code is
/// not properly nested.
fn regions(code: &[Op]) -> Option<Vec<(usize, usize)>> {
    let len = code.len();
    let mut spans: Vec<(usize, usize)> = vec![(0, len + 1)];
    let mut open: Vec<usize> = vec![0];
    let mut region_of = vec![0usize; len];
    let close = |open: &mut Vec<usize>, spans: &mut Vec<(usize, usize)>, pc: usize| {
        let r = open.pop()?;
        spans[r].1 = pc;
        (!open.is_empty()).then_some(())
    };
    let mut switch_open: Vec<bool> = Vec::new();
    for (pc, op) in code.iter().enumerate() {
        let mut enter = false;
        match op {
            Op::If { .. } | Op::LoopBegin { .. } | Op::CallBegin { .. } => enter = true,
            Op::Else { .. } | Op::LoopContinuing { .. } => {
                close(&mut open, &mut spans, pc)?;
                enter = true;
            }
            Op::EndIf | Op::LoopEnd { .. } | Op::CallEnd => close(&mut open, &mut spans, pc)?,
            Op::SwitchBegin => {
                enter = true;
                switch_open.push(false);
            }
            Op::Case { .. } => {
                let in_case = switch_open.last_mut()?;
                if *in_case {
                    close(&mut open, &mut spans, pc)?;
                }
                *in_case = true;
                enter = true;
            }
            Op::SwitchEnd => {
                if switch_open.pop()? {
                    close(&mut open, &mut spans, pc)?;
                }
                close(&mut open, &mut spans, pc)?;
            }
            _ => {}
        }
        region_of[pc] = *open.last()?;
        if enter {
            spans.push((pc + 1, len + 1));
            open.push(spans.len() - 1);
        }
    }
    (open.len() == 1).then(|| region_of.iter().map(|&r| spans[r]).collect())
}

/// The pcs `(LoopBegin, LoopEnd)` of every loop.
fn loops(code: &[Op]) -> Vec<(usize, usize)> {
    let mut stack = Vec::new();
    let mut loops = Vec::new();
    for (pc, op) in code.iter().enumerate() {
        match op {
            Op::LoopBegin { .. } => stack.push(pc),
            Op::LoopEnd { .. } => {
                if let Some(begin) = stack.pop() {
                    loops.push((begin, pc));
                }
            }
            _ => {}
        }
    }
    loops
}

#[cfg(test)]
mod tests {
    use super::{regions, share_registers};
    use crate::{compile, CompileOptions, ShaderModule};
    use wgsim_vm::bytecode::{Op, Program, Reg, VarInfo};

    /// `code` (then `End`) as a compute program with `constants`.
    fn bare(code: Vec<Op>, constants: &[(u32, u32)]) -> Program {
        let module =
            ShaderModule::parse("t.wgsl", "@compute @workgroup_size(1) fn main() {}").unwrap();
        let mut program = compile(&module, None, &CompileOptions::default()).unwrap();
        program.code = code;
        program.code.push(Op::End);
        program.num_regs = 32;
        program.constants = constants.iter().map(|&(r, b)| (Reg(r), b)).collect();
        program.debug.locs = vec![Default::default(); program.code.len()];
        program.debug.vars.clear();
        program.verify().unwrap();
        program
    }

    fn fadd(dst: u32, a: u32, b: u32) -> Op {
        Op::FAdd {
            dst: Reg(dst),
            a: Reg(a),
            b: Reg(b),
        }
    }

    #[test]
    fn straight_line_temporaries_share_and_constants_merge() {
        // r10 = c + c; r11 = r10 + c; r12 = r11 + r11 (r10 dead by then).
        let mut p = bare(
            vec![
                fadd(10, 0, 1),
                fadd(11, 10, 0),
                fadd(12, 11, 11),
                fadd(13, 12, 1),
            ],
            &[(0, 7), (1, 7)],
        );
        share_registers(&mut p);
        // One constant register for both 7s, then the temporaries reuse
        // one another's registers: r10 dies where r12 is born... strictly
        // after, so at most two temporaries are live.
        assert_eq!(p.constants, vec![(Reg(0), 7)]);
        assert_eq!(p.num_regs, 3, "{:?}", p.code);
    }

    #[test]
    fn a_value_used_in_a_loop_lives_through_the_whole_loop() {
        // r10 is written before the loop and last read inside it; r11 and
        // r12 are loop-local. Without widening, r12 (born after r10's last
        // read) would take r10's register and clobber it for the next
        // iteration.
        let code = vec![
            fadd(10, 0, 0),                // 0
            Op::LoopBegin { exit_pc: 6 },  // 1
            fadd(11, 10, 0),               // 2: last read of r10
            fadd(12, 11, 0),               // 3
            Op::BreakIf { cond: Reg(12) }, // 4
            Op::LoopEnd { body_pc: 2 },    // 5
        ];
        let mut p = bare(code, &[(0, 1.0f32.to_bits())]);
        share_registers(&mut p);
        let dst = |pc: usize| p.code[pc].reg_ranges()[0].0;
        assert_ne!(dst(0), dst(2));
        assert_ne!(dst(0), dst(3), "{:?}", p.code);
    }

    #[test]
    fn a_value_read_before_it_is_written_in_a_loop_is_carried() {
        // r10 is first *read* in the loop body (it carries a value from
        // the previous iteration): it must live across the loop, so r11
        // may not take its register.
        let code = vec![
            fadd(10, 0, 0),               // 0
            Op::LoopBegin { exit_pc: 6 }, // 1
            fadd(11, 10, 0),              // 2
            Op::Mov {
                dst: Reg(10),
                src: Reg(11),
            }, // 3
            Op::BreakIf { cond: Reg(11) }, // 4
            Op::LoopEnd { body_pc: 2 },   // 5
        ];
        let mut p = bare(code, &[(0, 1.0f32.to_bits())]);
        share_registers(&mut p);
        let dst = |pc: usize| p.code[pc].reg_ranges()[0].0;
        assert_eq!(dst(0), dst(3));
        assert_ne!(dst(0), dst(2), "{:?}", p.code);
    }

    #[test]
    fn debugger_variables_keep_their_registers_through_their_scope() {
        // r10 is a variable in scope until the end, read only at pc 1.
        let mut p = bare(
            vec![fadd(10, 0, 0), fadd(11, 10, 0), fadd(12, 11, 0)],
            &[(0, 0)],
        );
        p.debug.vars.push(VarInfo {
            name: "x".into(),
            type_name: "f32".into(),
            components: vec![wgsim_vm::bytecode::ScalarKind::Float],
            first: Reg(10),
            scope: 0..4,
            function: 0,
            module_scope: false,
        });
        share_registers(&mut p);
        let dst = |pc: usize| p.code[pc].reg_ranges()[0].0;
        assert_ne!(dst(0), dst(2));
        assert_eq!(p.debug.vars[0].first, dst(0));
    }

    #[test]
    fn vector_operands_stay_consecutive() {
        let module = ShaderModule::parse(
            "t.wgsl",
            "@group(0) @binding(0) var<storage, read_write> o: array<vec4<f32>>;
             @compute @workgroup_size(1) fn main() {
                 let a = o[0] * 2.0 + o[1];
                 let b = normalize(a.xyz) * dot(a, o[2]);
                 o[3] = vec4<f32>(b, a.w);
             }",
        )
        .unwrap();
        let p = compile(&module, None, &CompileOptions::default()).unwrap();
        // `verify` checks every range is in the file; the round trip through
        // the VM is in the workspace's tests. Here: fewer registers.
        let own = compile(
            &module,
            None,
            &CompileOptions {
                share_registers: false,
                ..CompileOptions::default()
            },
        )
        .unwrap();
        assert!(p.num_regs < own.num_regs);
        p.verify().unwrap();
    }

    #[test]
    fn regions_follow_the_structure() {
        let code = vec![
            Op::If {
                cond: Reg(0),
                else_pc: 2,
            }, // 0
            fadd(1, 0, 0),                    // 1: then
            Op::Else { end_pc: 4 },           // 2
            fadd(2, 0, 0),                    // 3: else
            Op::EndIf,                        // 4
            Op::LoopBegin { exit_pc: 9 },     // 5
            fadd(3, 0, 0),                    // 6: body
            Op::LoopContinuing { end_pc: 8 }, // 7
            Op::LoopEnd { body_pc: 6 },       // 8
            Op::End,                          // 9
        ];
        let r = regions(&code).unwrap();
        assert_eq!(r[0], (0, 11));
        assert_eq!(r[1], (1, 2));
        assert_eq!(r[3], (3, 4));
        assert_eq!(r[4], (0, 11));
        assert_eq!(r[6], (6, 7));
        assert_eq!(r[9], (0, 11));
        assert!(regions(&[Op::EndIf]).is_none());
    }
}
