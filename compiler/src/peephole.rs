//! Peephole fusion on finished bytecode.
//!
//! `FMul t, a, b` followed in the same straight-line run by `FAdd d, t, c`
//! (or `FAdd d, c, t`), where `t` has no other use, becomes one
//! `FMulAdd d, a, b, c`: the same two roundings, one dispatch instead of
//! two. Dot products, matrix products and `mix` are made of such pairs, so
//! this removes about a fifth of the instructions of typical shading code.
//!
//! Registers are written once, except `var`s (by `Mov`, `MovMasked`,
//! `StoreIdx`); the fusion moves the multiply down to the add, so it stops
//! when an instruction in between might write `a` or `b`, or at any
//! control-flow instruction.

use wgsim_vm::bytecode::{Op, Pc, Program, Reg};

/// Fuse multiply-add pairs in `program`, keeping jump targets, source
/// locations and variable scopes in step.
pub fn fuse_mul_add(program: &mut Program) {
    let n = program.num_regs as usize;
    // Occurrences of each register among all operands (a fused product must
    // occur exactly twice: its definition and its one use).
    let mut uses = vec![0u32; n];
    for op in &program.code {
        // Exact operands: an image op's register window would also count
        // registers it does not read.
        for (r, count) in program.op_reg_ranges(op) {
            for k in 0..count {
                if let Some(u) = uses.get_mut((r.0 + k) as usize) {
                    *u += 1;
                }
            }
        }
    }
    // Registers the debugger, the stage interface or the constants name.
    let mut pinned = vec![false; n];
    let mut pin = |first: Reg, count: u32| {
        for k in 0..count {
            if let Some(p) = pinned.get_mut((first.0 + k) as usize) {
                *p = true;
            }
        }
    };
    for v in &program.debug.vars {
        pin(v.first, v.components.len() as u32);
    }
    for s in program.inputs.iter().chain(&program.outputs) {
        pin(s.first, s.components);
    }
    for &(r, _) in &program.constants {
        pin(r, 1);
    }

    // Find the pairs first (each add fused at most once), then rewrite.
    let mut removed = vec![false; program.code.len()];
    let mut fused: Vec<Option<Op>> = vec![None; program.code.len()];
    for (i, op) in program.code.iter().enumerate() {
        let Op::FMul { dst: t, a, b } = *op else {
            continue;
        };
        if uses[t.idx()] != 2 || pinned[t.idx()] {
            continue;
        }
        for (j, &later) in program.code.iter().enumerate().skip(i + 1) {
            if let Op::FAdd { dst, a: x, b: y } = later {
                if (x == t) != (y == t) && fused[j].is_none() {
                    let c = if x == t { y } else { x };
                    fused[j] = Some(Op::FMulAdd { dst, a, b, c });
                    removed[i] = true;
                    break;
                }
            }
            if is_control(&later)
                || may_write(&later, a)
                || may_write(&later, b)
                || mentions(program, &later, t)
            {
                break;
            }
        }
    }
    for (op, f) in program.code.iter_mut().zip(fused) {
        if let Some(f) = f {
            *op = f;
        }
    }
    if removed.iter().any(|&r| r) {
        compact(program, &removed);
    }
}

/// Whether `op` changes control flow or the mask (fusion never crosses it).
fn is_control(op: &Op) -> bool {
    matches!(
        op,
        Op::If { .. }
            | Op::Else { .. }
            | Op::EndIf
            | Op::LoopBegin { .. }
            | Op::LoopContinuing { .. }
            | Op::BreakIf { .. }
            | Op::LoopEnd { .. }
            | Op::SwitchBegin
            | Op::Case { .. }
            | Op::SwitchEnd
            | Op::Break { .. }
            | Op::Continue { .. }
            | Op::Return { .. }
            | Op::Kill { .. }
            | Op::CallBegin { .. }
            | Op::CallEnd
            | Op::Barrier { .. }
            | Op::End
    )
}

/// Whether `op` may overwrite register `r` (only `var` writes rewrite a
/// register that already holds a value).
fn may_write(op: &Op, r: Reg) -> bool {
    match *op {
        Op::Mov { dst, .. } | Op::MovMasked { dst, .. } => dst == r,
        Op::StoreIdx {
            base, stride, len, ..
        } => {
            let span = (len.max(1) - 1) * stride + 1;
            r.0 >= base.0 && r.0 < base.0 + span
        }
        _ => false,
    }
}

fn mentions(program: &Program, op: &Op, r: Reg) -> bool {
    program
        .op_reg_ranges(op)
        .iter()
        .any(|&(first, count)| r.0 >= first.0 && r.0 < first.0 + count)
}

/// Drop the instructions marked in `removed`, remapping every pc.
fn compact(program: &mut Program, removed: &[bool]) {
    let len = program.code.len();
    // new_pc[old] = the new index of the first kept instruction at or after `old`.
    let mut new_pc = vec![0 as Pc; len + 1];
    let mut next = 0 as Pc;
    for old in 0..len {
        new_pc[old] = next;
        if !removed[old] {
            next += 1;
        }
    }
    new_pc[len] = next;
    let map = |pc: Pc| new_pc[(pc as usize).min(len)];
    let mut code = Vec::with_capacity(next as usize);
    let mut locs = Vec::with_capacity(next as usize);
    for (old, op) in program.code.iter().enumerate() {
        if removed[old] {
            continue;
        }
        let mut op = *op;
        match &mut op {
            Op::If { else_pc: t, .. }
            | Op::Else { end_pc: t }
            | Op::LoopBegin { exit_pc: t }
            | Op::LoopContinuing { end_pc: t }
            | Op::LoopEnd { body_pc: t }
            | Op::Case { next_pc: t, .. }
            | Op::Break { skip: t }
            | Op::Continue { skip: t }
            | Op::Return { skip: t }
            | Op::Kill { skip: t } => *t = map(*t),
            _ => {}
        }
        code.push(op);
        locs.push(program.debug.locs[old]);
    }
    for v in &mut program.debug.vars {
        v.scope = map(v.scope.start)..map(v.scope.end);
    }
    program.code = code;
    program.debug.locs = locs;
}

#[cfg(test)]
mod tests {
    use crate::{compile, CompileOptions, ShaderModule};
    use wgsim_vm::bytecode::Op;

    fn code(source: &str) -> Vec<Op> {
        let module = ShaderModule::parse("t.wgsl", source).unwrap();
        compile(&module, None, &CompileOptions::default())
            .unwrap()
            .code
    }

    #[test]
    fn dot_products_fuse() {
        let ops = code(
            "@group(0) @binding(0) var<storage, read_write> o: array<f32>;
             @compute @workgroup_size(1) fn main() {
                 let a = vec3<f32>(o[0], o[1], o[2]);
                 o[3] = dot(a, a);
             }",
        );
        let fused = ops
            .iter()
            .filter(|op| matches!(op, Op::FMulAdd { .. }))
            .count();
        let adds = ops
            .iter()
            .filter(|op| matches!(op, Op::FAdd { .. }))
            .count();
        assert_eq!((fused, adds), (2, 0), "{ops:?}");
    }

    #[test]
    fn products_fuse_past_texture_instructions() {
        // `k * k` is computed before the sample, whose register window
        // spans it without reading it: the pair still fuses.
        let ops = code(
            "@group(0) @binding(0) var t: texture_2d<f32>;
             @group(0) @binding(1) var s: sampler;
             @fragment fn main(@location(0) uv: vec2<f32>, @location(1) k: f32)
                 -> @location(0) vec4<f32> {
                 return vec4<f32>(k * k + textureSampleLevel(t, s, uv, 0.0).x);
             }",
        );
        let image = ops.iter().position(|op| matches!(op, Op::Image { .. }));
        let fused = ops.iter().position(|op| matches!(op, Op::FMulAdd { .. }));
        assert!(image.is_some() && fused > image, "{ops:?}");
        assert!(
            !ops.iter().any(|op| matches!(op, Op::FMul { .. })),
            "{ops:?}"
        );
    }

    #[test]
    fn products_used_twice_or_across_branches_stay() {
        let ops = code(
            "@group(0) @binding(0) var<storage, read_write> o: array<f32>;
             @compute @workgroup_size(1) fn main() {
                 let p = o[0] * o[1];
                 o[2] = p + o[3];
                 o[4] = p + 1.0;
                 let q = o[5] * o[6];
                 if (o[7] > 0.0) { o[8] = q + 2.0; }
             }",
        );
        assert!(
            !ops.iter().any(|op| matches!(op, Op::FMulAdd { .. })),
            "{ops:?}"
        );
    }
}
