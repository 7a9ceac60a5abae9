//! Tests of the interpreter: programs run on warps of every width, one
//! file per category of instructions (as the handlers in `exec/`), plus the
//! folding property test.

mod arith;
mod control;
mod convert;
mod fold;
mod geometric;
mod image;
mod memory;
mod moves;
mod quad;
mod subgroup;
mod vector_form;
mod warp;

use super::*;
use crate::bytecode::*;
use crate::math;
use crate::texture::*;
use std::sync::atomic::Ordering;
use std::sync::Mutex;

/// A compute program over `code` (an `End` is appended) with `num_regs`
/// registers and the given constants.
pub(super) fn program(mut code: Vec<Op>, num_regs: u32, constants: Vec<(Reg, u32)>) -> Program {
    code.push(Op::End);
    let n = code.len();
    Program {
        entry: "test".into(),
        stage: Stage::Compute,
        workgroup_size: [1, 1, 1],
        code,
        num_regs,
        constants,
        inputs: vec![],
        outputs: vec![],
        memories: vec![MemorySlot {
            kind: MemoryKind::Storage { read_only: false },
            binding: Some((0, 0)),
            min_size: 0,
            runtime_stride: Some(4),
            name: "buf".into(),
            type_name: "array<u32>".into(),
            vars: vec![],
        }],
        textures: vec![],
        samplers: vec![],
        image_ops: vec![],
        uses_derivatives: false,
        functions: vec![FunctionInfo {
            name: "test".into(),
        }],
        debug: DebugInfo {
            file: "test.wgsl".into(),
            locs: vec![SourceLoc::default(); n],
            vars: vec![],
            bounds: vec![],
        },
    }
}

/// Run `p` on every width with lane `l`'s register `r0` set to `inputs[l]`
/// (lanes past the inputs are inactive); returns register `out` per lane,
/// checking that every width agrees with the one-lane reference.
/// `f(x)` for each input under `mode`, on one warp of 8.
pub(super) fn run_mode(p: &Program, inputs: &[f32], mode: MathMode) -> Vec<f32> {
    let mut warp = Warp::new(p, 8).unwrap();
    warp.set_math_mode(mode);
    warp.start((1 << inputs.len()) - 1);
    for (l, x) in inputs.iter().enumerate() {
        warp.reg_mut(Reg(0))[l] = x.to_bits();
    }
    let words = words_from_bytes(&[]);
    warp.run(p, &[&words], &ExecOptions::default()).unwrap();
    (0..inputs.len())
        .map(|l| f32::from_bits(warp.reg(Reg(1))[l]))
        .collect()
}

pub(super) fn run_all(
    p: &Program,
    inputs: &[u32],
    out: Reg,
    mem: &mut Vec<u8>,
) -> (Vec<u32>, Stats) {
    let mut reference: Option<(Vec<u32>, Vec<u8>)> = None;
    let mut last_stats = Stats::default();
    for &w in WIDTHS.iter().rev() {
        let words = words_from_bytes(mem);
        let mut results = vec![0; inputs.len()];
        let mut stats = Stats::default();
        for chunk in 0..inputs.len().div_ceil(w) {
            let mut warp = Warp::new(p, w).unwrap();
            let lanes = w.min(inputs.len() - chunk * w);
            warp.start(if lanes == 64 { !0 } else { (1 << lanes) - 1 });
            for l in 0..lanes {
                warp.reg_mut(Reg(0))[l] = inputs[chunk * w + l];
            }
            let status = warp.run(p, &[&words], &ExecOptions::default()).unwrap();
            assert_eq!(status, Status::Done);
            for l in 0..lanes {
                results[chunk * w + l] = warp.reg(out)[l];
            }
            stats.merge(warp.stats());
        }
        if w == 64 {
            last_stats = stats;
        }
        let mut m = mem.clone();
        bytes_from_words(&words, &mut m);
        match &reference {
            None => reference = Some((results, m)),
            Some((r, rm)) => {
                assert_eq!(&results, r, "width {w} differs");
                assert_eq!(&m, rm, "memory at width {w} differs");
            }
        }
    }
    let (r, m) = reference.unwrap();
    *mem = m;
    (r, last_stats)
}

pub(super) const EDGE: [u32; 10] = [
    0,
    1,
    2,
    3,
    0xffff_ffff,
    0x8000_0000,
    0x7fff_ffff,
    31,
    32,
    0xdead_beef,
];
