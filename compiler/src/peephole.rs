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

use wgsim_vm::bytecode::{Category, Op, Pc, Program, Reg, VecArgs, VecOp};

/// Fuse multiply-add pairs in `program`, keeping jump targets, source
/// locations and variable scopes in step.
pub fn fuse_mul_add(program: &mut Program) {
    // A fused product must occur exactly twice: its definition and its one use.
    let uses = use_counts(program);
    let pinned = pinned_registers(program);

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

/// Remove instructions whose results nothing reads: pure instructions
/// that overwrite their results ([`full_write`]), none of which any other
/// instruction mentions, the debugger names or the stage interface reads
/// (the zero initialisation of a short-circuit temporary, the `!a` of an
/// `a || b` that became `a | b`). Repeats until nothing more goes, as a
/// removed instruction may have been the only reader of another's result.
pub fn remove_dead_code(program: &mut Program) {
    let pinned = pinned_registers(program);
    loop {
        let uses = use_counts(program);
        let dead: Vec<bool> = program
            .code
            .iter()
            .map(|op| {
                let ranges = program.op_reg_ranges(op);
                let Some(&(dst, n)) = ranges.first().filter(|_| full_write(op)) else {
                    return false;
                };
                (dst.0..dst.0 + n).all(|r| {
                    let r = r as usize;
                    let here = ranges
                        .iter()
                        .filter(|&&(b, c)| (b.0 as usize..(b.0 + c) as usize).contains(&r))
                        .count() as u32;
                    !pinned.get(r).copied().unwrap_or(true) && uses.get(r) == Some(&here)
                })
            })
            .collect();
        if !dead.iter().any(|&d| d) {
            return;
        }
        compact(program, &dead);
    }
}

/// Whether `op` is pure and overwrites its first operand range in every
/// lane (whatever the exec mask): arithmetic, moves, conversions, not a
/// masked move, a memory or texture result, or an atomic's old value.
pub(crate) fn full_write(op: &Op) -> bool {
    match op {
        Op::VMovMasked(_) => false,
        _ if op.as_vector().is_some() => true,
        Op::FNormalize { .. } | Op::Unpack { .. } => true,
        _ => op.clone().single_dst_mut().is_some(),
    }
}

/// Coalesce copies: `Mov d, s`, where `s` is a temporary written by one
/// earlier instruction of the same straight-line run and read only by the
/// copy, becomes that instruction writing `d` directly (the copy goes).
/// These copies are the consecutive registers a `let`, a call argument or
/// a vector operand needs when its components were computed apart, and
/// stores to a `var` at a function's top level.
///
/// The instruction writes every lane, as the copy did; nothing between the
/// two mentions `d`, so no read or write of `d` changes what it sees; and
/// `s` is never read again. Temporaries the debugger or the stage
/// interface name are left alone.
pub fn coalesce_copies(program: &mut Program) {
    let uses = use_counts(program);
    let pinned = pinned_registers(program);
    let mut removed = vec![false; program.code.len()];
    for j in 0..program.code.len() {
        let Op::Mov { dst: d, src: s } = program.code[j] else {
            continue;
        };
        if d == s || uses.get(s.idx()) != Some(&2) || pinned[s.idx()] {
            continue;
        }
        // The writer of `s`: the nearest earlier instruction of the run that
        // mentions it (it must be an instruction with `s` as its only result
        // and not read `d`); nothing in between may mention `d`.
        let mut writer = None;
        for i in (0..j).rev() {
            let op = program.code[i];
            if removed[i] {
                continue;
            }
            if is_control(&op) {
                break;
            }
            if mentions(program, &op, s) {
                let mut probe = op;
                let only_s = probe.single_dst_mut().is_some_and(|r| *r == s);
                let reads = program
                    .op_reg_ranges(&op)
                    .iter()
                    .skip(1)
                    .any(|&(first, count)| (first.0..first.0 + count).contains(&s.0));
                // (Nor may it read `d`: a lane loop whose result is an
                // operand vectorises badly, see the VM's `bin!`.)
                if only_s && !reads && !mentions(program, &op, d) {
                    writer = Some(i);
                }
                break;
            }
            if mentions(program, &op, d) {
                break;
            }
        }
        if let Some(i) = writer {
            if let Some(r) = program.code[i].single_dst_mut() {
                *r = d;
            }
            removed[j] = true;
        }
    }
    if removed.iter().any(|&r| r) {
        compact(program, &removed);
    }
}

/// Occurrences of each register among all operands of `program`'s code
/// (exact operands: an image op's register window would also count
/// registers it does not read).
fn use_counts(program: &Program) -> Vec<u32> {
    let mut uses = vec![0u32; program.num_regs as usize];
    for op in &program.code {
        for (r, count) in program.op_reg_ranges(op) {
            for k in 0..count {
                if let Some(u) = uses.get_mut((r.0 + k) as usize) {
                    *u += 1;
                }
            }
        }
    }
    uses
}

/// Registers the debugger, the stage interface or the constants name.
fn pinned_registers(program: &Program) -> Vec<bool> {
    let mut pinned = vec![false; program.num_regs as usize];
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
    pinned
}

/// The longest vector a run may form (a `mat4x4` has 16 components).
const MAX_VECTOR: usize = 16;
/// The shortest run worth a vector instruction: a two-component one
/// measured slower than its two scalar instructions (the Mandelbrot
/// kernel's `vec2` loop ran 10% slower with them).
const MIN_VECTOR: usize = 3;

/// Merge runs of the same scalar instruction over consecutive registers
/// into one vector instruction ([`VecArgs`]): the `vec3` arithmetic the
/// scalarised lowering spells as three instructions becomes one dispatch.
///
/// A run is a sequence of adjacent instructions with the same [`VecOp`]
/// on the same source line, none of them a jump target, whose
/// destinations are consecutive registers and each of whose operands is
/// either consecutive too or the same register throughout (a splat). The
/// vector instruction executes the scalar ones in their order, so reads
/// and writes inside a run keep their meaning whatever registers overlap.
pub fn vectorize(program: &mut Program) {
    let len = program.code.len();
    let mut target = vec![false; len + 1];
    for op in &program.code {
        if let Some(t) = op.targets() {
            target[(t as usize).min(len)] = true;
        }
    }
    let line = |pc: usize| program.debug.locs.get(pc).map(|l| l.line);
    let mut removed = vec![false; len];
    let mut i = 0;
    while i < len {
        let Some((f, dst, ops)) = VecOp::of(&program.code[i]) else {
            i += 1;
            continue;
        };
        let arity = f.arity();
        // The operand pattern is fixed by the second instruction.
        let mut splat = None;
        let mut n = 1;
        while i + n < len && n < MAX_VECTOR && !target[i + n] && line(i + n) == line(i) {
            let Some((g, d, o)) = VecOp::of(&program.code[i + n]) else {
                break;
            };
            let k = n as u32;
            if g != f || d.0 != dst.0 + k {
                break;
            }
            let pattern: Option<u8> = (0..arity).try_fold(0u8, |bits, j| {
                if o[j].0 == ops[j].0 + k {
                    Some(bits)
                } else if o[j] == ops[j] {
                    Some(bits | 1 << j)
                } else {
                    None
                }
            });
            match (pattern, splat) {
                (Some(p), None) => splat = Some(p),
                (Some(p), Some(q)) if p == q => {}
                _ => break,
            }
            n += 1;
        }
        if n >= MIN_VECTOR {
            let [a, b, c] = ops;
            let args = VecArgs {
                n: n as u8,
                splat: splat.unwrap_or(0),
                dst,
                a,
                b,
                c,
            };
            program.code[i] = Op::vector(f, args);
            removed[i + 1..i + n].iter_mut().for_each(|r| *r = true);
        }
        i += n;
    }
    if removed.iter().any(|&r| r) {
        compact(program, &removed);
    }
}

/// Whether `op` changes control flow or the mask, or waits at a barrier
/// (fusion never crosses it).
fn is_control(op: &Op) -> bool {
    matches!(op.category(), Category::Control | Category::Sync)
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
        if let Some(t) = op.target_mut() {
            *t = map(*t);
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
    use super::{coalesce_copies, vectorize};
    use crate::{compile, CompileOptions, ShaderModule};
    use wgsim_vm::bytecode::{Op, Pc, Reg, VecArgs, VecOp};

    fn code(source: &str) -> Vec<Op> {
        let module = ShaderModule::parse("t.wgsl", source).unwrap();
        compile(&module, None, &CompileOptions::default())
            .unwrap()
            .code
    }

    #[test]
    fn short_circuits_leave_no_dead_code() {
        // naga's `a || b` is `if !a { t = b } else { t = true }`: it becomes
        // `a | b`, and neither the `!a` nor `t`'s zero initialisation stays.
        let code = code(
            "@group(0) @binding(0) var<storage, read_write> o: array<u32>;
             @compute @workgroup_size(1) fn main(@builtin(global_invocation_id) id: vec3<u32>) {
                 if (id.x >= 4u || id.y >= 4u) { return; }
                 o[id.x] = 1u;
             }",
        );
        assert!(
            code.iter().any(|op| matches!(op, Op::Or { .. })),
            "{code:?}"
        );
        assert!(
            !code.iter().any(|op| matches!(
                op,
                Op::BoolNot { .. } | Op::MovMasked { .. } | Op::Mov { .. } | Op::Select { .. }
            )),
            "{code:?}"
        );
    }

    #[test]
    fn dot_products_fuse() {
        // A swizzled operand is not in consecutive registers, so this dot
        // is lowered as products and sums (consecutive ones take `FDot`).
        let ops = code(
            "@group(0) @binding(0) var<storage, read_write> o: array<f32>;
             @compute @workgroup_size(1) fn main() {
                 let a = vec3<f32>(o[0], o[1], o[2]);
                 o[3] = dot(a, a.zxy);
             }",
        );
        assert!(
            !ops.iter().any(|op| matches!(op, Op::FDot { .. })),
            "{ops:?}"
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

    #[test]
    fn vector_arithmetic_becomes_one_instruction() {
        let ops = code(
            "@group(0) @binding(0) var<storage, read_write> o: array<vec4<f32>>;
             @compute @workgroup_size(1) fn main() {
                 let a = o[0];
                 let b = o[1];
                 o[2] = a * 2.0 + b;
                 o[3] = a.zyxw - b;
             }",
        );
        // `a * 2.0 + b`: one multiply-add over four components, 2.0 splat.
        assert!(
            ops.iter().any(|op| op
                .as_vector()
                .is_some_and(|(f, v)| f == VecOp::FMulAdd && v.n == 4 && v.splat == 0b010)),
            "{ops:?}"
        );
        // The swizzle is not consecutive: four scalar subtractions.
        let subs = ops
            .iter()
            .filter(|op| matches!(op, Op::FSub { .. }))
            .count();
        assert_eq!(subs, 4, "{ops:?}");
    }

    #[test]
    fn runs_stay_on_one_source_line() {
        let ops = code(
            "@group(0) @binding(0) var<storage, read_write> o: array<vec3<f32>>;
             @compute @workgroup_size(1) fn main() {
                 let a = o[0];
                 let b = o[1];
                 let x = a.x * b.x;
                 let y = a.y * b.y;
                 let z = a.z * b.z;
                 o[2] = vec3<f32>(x, y, z);
                 o[3] = vec3<f32>(a.x * b.x, a.y * b.y, a.z * b.z);
                 o[4] = vec3<f32>(a.xy * b.xy, 1.0);
             }",
        );
        // Three lines stay three products; one line of three becomes one
        // vector instruction; two components are not worth one.
        let scalar = ops
            .iter()
            .filter(|op| matches!(op, Op::FMul { .. }))
            .count();
        let vector = ops
            .iter()
            .filter(|op| {
                op.as_vector()
                    .is_some_and(|(f, v)| f == VecOp::FMul && v.n == 3 && v.splat == 0)
            })
            .count();
        assert_eq!((scalar, vector), (5, 1), "{ops:?}");
    }

    #[test]
    fn runs_stop_at_jump_targets() {
        // Seven adds over consecutive registers, the fourth a jump target.
        let add = |k: u32| Op::FAdd {
            dst: Reg(10 + k),
            a: Reg(k),
            b: Reg(8),
        };
        let mut program = wgsim_vm::bytecode::Program {
            code: vec![
                add(0),
                add(1),
                add(2),
                add(3),
                add(4),
                add(5),
                add(6),
                Op::If {
                    cond: Reg(9),
                    else_pc: 3,
                },
                Op::EndIf,
                Op::End,
            ],
            num_regs: 20,
            ..code_program()
        };
        program.debug.locs = vec![Default::default(); program.code.len()];
        vectorize(&mut program);
        let v = |a: u32, n: u8| {
            let args = VecArgs {
                n,
                splat: 0b10,
                dst: Reg(10 + a),
                a: Reg(a),
                b: Reg(8),
                c: Reg(0),
            };
            Op::vector(VecOp::FAdd, args)
        };
        // 0..3 | 3..7: the target starts a new run.
        assert_eq!(&program.code[..2], &[v(0, 3), v(3, 4)]);
        assert_eq!(
            program.code[2],
            Op::If {
                cond: Reg(9),
                else_pc: 1
            }
        );
    }

    fn code_program() -> wgsim_vm::bytecode::Program {
        let module =
            ShaderModule::parse("t.wgsl", "@compute @workgroup_size(1) fn main() {}").unwrap();
        compile(&module, None, &CompileOptions::default()).unwrap()
    }

    /// `program` with every vector instruction written out as its scalar
    /// instructions (jump targets, locations and scopes remapped).
    fn expand(program: &wgsim_vm::bytecode::Program) -> wgsim_vm::bytecode::Program {
        let mut new_pc = Vec::with_capacity(program.code.len() + 1);
        let mut code = vec![];
        let mut locs = vec![];
        for (op, loc) in program.code.iter().zip(&program.debug.locs) {
            new_pc.push(code.len() as Pc);
            match op.as_vector() {
                Some((f, v)) => {
                    for k in 0..v.n as u32 {
                        let (d, [a, b, c]) = v.component(k);
                        code.push(f.scalar(d, a, b, c));
                        locs.push(*loc);
                    }
                }
                None => {
                    code.push(*op);
                    locs.push(*loc);
                }
            }
        }
        new_pc.push(code.len() as Pc);
        let map = |pc: Pc| new_pc[pc as usize];
        for op in &mut code {
            if let Some(t) = op.target_mut() {
                *t = map(*t);
            }
        }
        let mut out = program.clone();
        out.code = code;
        out.debug.locs = locs;
        for v in &mut out.debug.vars {
            v.scope = map(v.scope.start)..map(v.scope.end);
        }
        out
    }

    /// Over every shipped shader: the vector instructions written out are
    /// scalar code that verifies, and vectorising it again gives back the
    /// compiled program exactly (the pass is lossless and deterministic).
    #[test]
    fn vectorising_the_shipped_shaders_round_trips() {
        let root = concat!(env!("CARGO_MANIFEST_DIR"), "/../shaders");
        let mut files = vec![];
        let mut dirs = vec![std::path::PathBuf::from(root)];
        while let Some(dir) = dirs.pop() {
            for entry in std::fs::read_dir(dir).unwrap() {
                let path = entry.unwrap().path();
                if path.is_dir() {
                    dirs.push(path);
                } else if path.extension().is_some_and(|e| e == "wgsl") {
                    files.push(path);
                }
            }
        }
        let mut vectors = 0;
        for path in files {
            let source = std::fs::read_to_string(&path).unwrap();
            let module = ShaderModule::parse(&path.to_string_lossy(), &source).unwrap();
            for (entry, _) in module.entry_points() {
                let Ok(p) = compile(&module, Some(&entry), &CompileOptions::default()) else {
                    continue; // needs overrides
                };
                let scalar = expand(&p);
                scalar.verify().unwrap();
                assert!(!scalar.code.iter().any(|op| op.as_vector().is_some()));
                vectors += (p.code.len() < scalar.code.len()) as usize;
                let mut again = scalar.clone();
                vectorize(&mut again);
                assert_eq!(again.code, p.code, "{}: {entry}", path.display());
                assert_eq!(again.debug, p.debug, "{}: {entry}", path.display());
            }
        }
        assert!(
            vectors > 10,
            "only {vectors} programs have vector instructions"
        );
    }

    /// `code` (ended with `End`) as a program with no debug variables.
    fn bare(code: Vec<Op>) -> wgsim_vm::bytecode::Program {
        let mut program = wgsim_vm::bytecode::Program {
            code,
            num_regs: 32,
            ..code_program()
        };
        program.code.push(Op::End);
        program.debug.locs = vec![Default::default(); program.code.len()];
        program.debug.vars.clear();
        program
    }

    #[test]
    fn copies_of_single_use_temporaries_coalesce() {
        let mul = |dst: u32| Op::FMul {
            dst: Reg(dst),
            a: Reg(1),
            b: Reg(2),
        };
        let mov = |dst: u32, src: u32| Op::Mov {
            dst: Reg(dst),
            src: Reg(src),
        };
        let add = |dst: u32, a: u32| Op::FAdd {
            dst: Reg(dst),
            a: Reg(a),
            b: Reg(2),
        };
        // r10 = r1 * r2; r20 = r10  ->  r20 = r1 * r2
        let mut p = bare(vec![mul(10), mov(20, 10)]);
        coalesce_copies(&mut p);
        assert_eq!(p.code, vec![mul(20), Op::End]);
        // r10 read twice: the copy stays.
        let mut p = bare(vec![mul(10), mov(20, 10), add(21, 10)]);
        coalesce_copies(&mut p);
        assert_eq!(p.code.len(), 4);
        // r20 read in between: writing it earlier would change that read.
        let mut p = bare(vec![mul(10), add(21, 20), mov(20, 10)]);
        coalesce_copies(&mut p);
        assert_eq!(p.code.len(), 4);
        // A branch in between: the copy stays.
        let mut p = bare(vec![
            mul(10),
            Op::If {
                cond: Reg(3),
                else_pc: 2,
            },
            Op::EndIf,
            mov(20, 10),
        ]);
        coalesce_copies(&mut p);
        assert_eq!(p.code.len(), 5);
        // A temporary the debugger shows is left alone.
        let mut p = bare(vec![mul(10), mov(20, 10)]);
        p.debug.vars.push(wgsim_vm::bytecode::VarInfo {
            name: "t".into(),
            type_name: "f32".into(),
            components: vec![wgsim_vm::bytecode::ScalarKind::Float],
            first: Reg(10),
            function: 0,
            scope: 0..3,
            module_scope: false,
        });
        coalesce_copies(&mut p);
        assert_eq!(p.code.len(), 3);
    }

    #[test]
    fn vectors_built_from_separate_components_need_no_copies() {
        let ops = code(
            "@group(0) @binding(0) var<storage, read_write> o: array<vec4<f32>>;
             @compute @workgroup_size(1) fn main() {
                 let a = o[0];
                 o[1] = vec4<f32>(normalize(vec3<f32>(a.x * 2.0, a.y * 3.0, 1.0)), 1.0);
             }",
        );
        assert!(
            !ops.iter().any(|op| matches!(op, Op::Mov { .. })),
            "{ops:?}"
        );
    }
}
