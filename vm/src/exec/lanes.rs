//! The warp of `W` lanes the handlers work on ([`Lanes`]), its
//! width-independent state ([`State`]), the state of one run of the
//! dispatch loop ([`Run`]), and the lane-loop macros every handler is
//! written with.

use super::observe::Observer;
use super::report::{BranchSite, Stats, Status, Trap, TrapKind};
use crate::bytecode::{Frame, ImageOp, Op, Pc, Program};
use crate::precision::MathMode;
use crate::texture::TextureUnit;
use std::sync::atomic::AtomicU32;

/// Width-independent state of a warp.
pub(super) struct State {
    pub(super) pc: Pc,
    pub(super) exec: u64,
    /// Lanes that executed `discard`.
    pub(super) killed: u64,
    /// Helper lanes: in `exec`, but masked out of every memory write.
    pub(super) helpers: u64,
    pub(super) stack: Vec<Frame>,
    pub(super) stats: Stats,
    /// Instructions issued since the last start: what the budget of
    /// [`super::ExecOptions::budget`] is counted against.
    pub(super) issued_since_start: u64,
    /// How float built-ins are computed (`Spec` unless set).
    pub(super) math: MathMode,
}

pub(super) struct Lanes<const W: usize> {
    pub(super) regs: Vec<[u32; W]>,
    /// `!0` in the lanes of `state.exec`, `0` elsewhere.
    pub(super) exec_lanes: [u32; W],
    /// `state.exec.count_ones()`.
    pub(super) active: u32,
    pub(super) state: State,
    /// The warp's own copy of the program's code, verified when the warp was
    /// created: every register operand is below `regs.len()`, which lets the
    /// lane loops skip bounds checks. Taken out of `self` while `run` runs.
    pub(super) code: Vec<Op>,
    pub(super) code_len: usize,
    /// The program's image ops (verified with the code).
    pub(super) image_ops: Vec<ImageOp>,
    /// `discard` demotes lanes to helpers (programs with derivatives).
    pub(super) demote: bool,
}

/// One run of the dispatch loop: the pc and the counters, kept here
/// (in registers, once the loop is inlined) and written back when the run
/// stops, plus what the handlers of memory, texture and loop instructions
/// need.
pub(super) struct Run<'a> {
    /// The next instruction.
    pub(super) pc: Pc,
    /// The instruction executing.
    pub(super) this: Pc,
    /// Instructions issued in this run.
    pub(super) issued: u64,
    /// Active lane-instructions are counted per run of instructions under
    /// one exec mask: [`Run::flush`] adds `active * run length` before every
    /// instruction that may change the mask, so the ALU path only counts.
    pub(super) active_lanes: u64,
    pub(super) run_start: u64,
    /// Instructions this warp may still issue before it traps.
    pub(super) budget_left: u64,
    /// The budget, for the trap's message.
    pub(super) budget: u64,
    /// Checked with the budget: set when the run is to stop early.
    pub(super) stop: Option<&'a super::report::Stop>,
    /// `memories[i]` backs `Program::memories[i]`.
    pub(super) memories: &'a [&'a [AtomicU32]],
    pub(super) textures: &'a dyn TextureUnit,
    /// Sees every memory access (the checkers); `None` in plain runs.
    pub(super) observer: Option<&'a mut dyn Observer>,
    /// The observer wants every access ([`Observer::wants_accesses`]).
    pub(super) observe_accesses: bool,
}

impl Run<'_> {
    /// Count the active lanes of the instructions issued since the last
    /// flush (`active` lanes each).
    #[inline(always)]
    pub(super) fn flush(&mut self, active: u32) {
        self.active_lanes += active as u64 * (self.issued - self.run_start);
        self.run_start = self.issued;
    }
}

/// What a control-flow handler tells the dispatch loop: `None` to go on,
/// or how the run stops.
pub(super) type Flow = Option<Result<Status, Trap>>;

#[inline(always)]
pub(super) fn f(bits: u32) -> f32 {
    f32::from_bits(bits)
}

#[inline(always)]
pub(super) fn lane_mask(width: usize) -> u64 {
    if width >= 64 {
        !0
    } else {
        (1u64 << width) - 1
    }
}

impl<const W: usize> Lanes<W> {
    pub(super) fn new(program: &Program) -> Self {
        let mut regs = vec![[0u32; W]; program.num_regs as usize];
        for &(r, bits) in &program.constants {
            regs[r.idx()] = [bits; W];
        }
        let stats = Stats {
            width: W as u32,
            sites: vec![BranchSite::default(); program.code.len()],
            ..Stats::default()
        };
        Lanes {
            regs,
            exec_lanes: [0; W],
            active: 0,
            state: State {
                pc: 0,
                exec: 0,
                killed: 0,
                helpers: 0,
                stack: Vec::new(),
                stats,
                issued_since_start: 0,
                math: MathMode::default(),
            },
            code: program.code.clone(),
            code_len: program.code.len(),
            image_ops: program.image_ops.clone(),
            demote: program.uses_derivatives,
        }
    }

    #[inline(always)]
    pub(super) fn set_exec(&mut self, mask: u64) {
        // `EndIf` and `CallEnd` mostly restore the mask that was already
        // there (no lane left): nothing to recompute.
        if mask == self.state.exec {
            return;
        }
        self.state.exec = mask;
        self.active = mask.count_ones();
        for (l, m) in self.exec_lanes.iter_mut().enumerate() {
            *m = 0u32.wrapping_sub(((mask >> l) & 1) as u32);
        }
    }

    pub(super) fn trap(&self, kind: TrapKind, pc: Pc) -> Trap {
        let exec = self.state.exec;
        let lane = (exec != 0).then(|| exec.trailing_zeros() as usize);
        Trap { kind, pc, lane }
    }
}

/// `d = op(a, b)` over all lanes, on raw bits.
///
/// Operands are accessed in place through raw pointers: copying them into
/// locals first made LLVM call `memcpy` for every operand. Each lane is read
/// before it is written, so `dst` may equal an operand, but the loop then
/// runs as scalar code (LLVM vectorises it behind a test that the pointers
/// do not overlap), so the compiler avoids such instructions. (Loading
/// eight lanes of each operand before storing eight of the result instead
/// made Blinn-Phong 25% slower.)
macro_rules! bin {
    ($s:ident, $dst:expr, $a:expr, $b:expr, |$x:ident, $y:ident| $e:expr) => {{
        let (a, b, d) = ($a.idx(), $b.idx(), $dst.idx());
        let n = $s.regs.len();
        debug_assert!(a < n && b < n && d < n, "register out of range");
        let base = $s.regs.as_mut_ptr();
        // SAFETY: the three registers are in bounds (the warp runs its own
        // copy of the code, verified against `regs.len()` when it was
        // created), and the loop reads lane `l` of the operands before
        // writing lane `l`.
        unsafe {
            let (ap, bp) = (base.add(a) as *const u32, base.add(b) as *const u32);
            let dp = base.add(d) as *mut u32;
            for l in 0..W {
                let ($x, $y) = (*ap.add(l), *bp.add(l));
                *dp.add(l) = $e;
            }
        }
    }};
}

/// `d = op(a, b, c)` over all lanes, on raw bits (see [`bin!`]).
macro_rules! tern {
    ($s:ident, $dst:expr, $a:expr, $b:expr, $c:expr, |$x:ident, $y:ident, $z:ident| $e:expr) => {{
        let (a, b, c, d) = ($a.idx(), $b.idx(), $c.idx(), $dst.idx());
        let n = $s.regs.len();
        debug_assert!(a < n && b < n && c < n && d < n, "register out of range");
        let base = $s.regs.as_mut_ptr();
        // SAFETY: as in `bin!`.
        unsafe {
            let (ap, bp) = (base.add(a) as *const u32, base.add(b) as *const u32);
            let (cp, dp) = (base.add(c) as *const u32, base.add(d) as *mut u32);
            for l in 0..W {
                let ($x, $y, $z) = (*ap.add(l), *bp.add(l), *cp.add(l));
                *dp.add(l) = $e;
            }
        }
    }};
}

/// `d = op(a)` over all lanes, on raw bits (see [`bin!`]).
macro_rules! un {
    ($s:ident, $dst:expr, $a:expr, |$x:ident| $e:expr) => {{
        let (a, d) = ($a.idx(), $dst.idx());
        let n = $s.regs.len();
        debug_assert!(a < n && d < n, "register out of range");
        let base = $s.regs.as_mut_ptr();
        // SAFETY: as in `bin!`.
        unsafe {
            let ap = base.add(a) as *const u32;
            let dp = base.add(d) as *mut u32;
            for l in 0..W {
                let $x = *ap.add(l);
                *dp.add(l) = $e;
            }
        }
    }};
}

/// `bin!` for long dependency chains (polynomials): each iteration computes
/// lanes `l` and `l + W/2`, two independent chains the CPU can overlap.
macro_rules! bin2 {
    ($s:ident, $dst:expr, $a:expr, $b:expr, |$x:ident, $y:ident| $e:expr) => {{
        if W < 2 {
            bin!($s, $dst, $a, $b, |$x, $y| $e)
        } else {
            let (a, b, d) = ($a.idx(), $b.idx(), $dst.idx());
            let n = $s.regs.len();
            debug_assert!(a < n && b < n && d < n, "register out of range");
            let base = $s.regs.as_mut_ptr();
            // SAFETY: as in `bin!`.
            unsafe {
                let (ap, bp) = (base.add(a) as *const u32, base.add(b) as *const u32);
                let dp = base.add(d) as *mut u32;
                let h = W / 2;
                for l in 0..h {
                    let r0 = {
                        let ($x, $y) = (*ap.add(l), *bp.add(l));
                        $e
                    };
                    let r1 = {
                        let ($x, $y) = (*ap.add(l + h), *bp.add(l + h));
                        $e
                    };
                    *dp.add(l) = r0;
                    *dp.add(l + h) = r1;
                }
            }
        }
    }};
}

/// Float binary op.
macro_rules! binf {
    ($s:ident, $dst:expr, $a:expr, $b:expr, |$x:ident, $y:ident| $e:expr) => {
        bin!($s, $dst, $a, $b, |p, q| {
            let ($x, $y) = (f(p), f(q));
            let r: f32 = $e;
            r.to_bits()
        })
    };
}

/// Float unary op.
macro_rules! unf {
    ($s:ident, $dst:expr, $a:expr, |$x:ident| $e:expr) => {
        un!($s, $dst, $a, |p| {
            let $x = f(p);
            let r: f32 = $e;
            r.to_bits()
        })
    };
}

/// The lane loop of a `lanes` or `fold` instruction of the table:
/// `dst = f(operands...)` over all lanes with the [`crate::scalar`]
/// function `f`.
macro_rules! scalar_lanes {
    ($s:ident, $f:ident; $dst:ident, $a:ident) => {
        un!($s, $dst, $a, |x| crate::scalar::$f(x))
    };
    ($s:ident, $f:ident; $dst:ident, $a:ident, $b:ident) => {
        bin!($s, $dst, $a, $b, |x, y| crate::scalar::$f(x, y))
    };
    ($s:ident, $f:ident; $dst:ident, $a:ident, $b:ident, $c:ident) => {
        tern!($s, $dst, $a, $b, $c, |x, y, z| crate::scalar::$f(x, y, z))
    };
}

pub(super) use {bin, bin2, binf, scalar_lanes, tern, un, unf};
