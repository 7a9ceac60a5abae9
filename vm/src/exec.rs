//! The interpreter: runs a [`Program`] on one warp.
//!
//! A warp of `W` lanes keeps one `[u32; W]` per register, so every handler
//! is a loop over all lanes that the Rust compiler vectorises; the dispatch
//! loop ([`Lanes::run`]) decodes one instruction per iteration, never one per
//! lane. `W` is a const generic; [`Warp`] picks the monomorphised warp for
//! the width chosen at run time.
//!
//! Masks are `u64` bit sets (bit `l` = lane `l`). Masked writes use a per-lane
//! copy of the exec mask (`0` or `!0` per lane) so that they vectorise too.
//!
//! Helper lanes (see [`crate::bytecode`], "Quads and helper lanes") are a
//! second mask inside the exec mask: they run every instruction, and the
//! few handlers that write memory or textures mask them out. Derivatives
//! and texture instructions are out-of-line handlers, so the ALU loop keeps
//! its shape.
//!
//! The SIMT stack algebra (see [`crate::bytecode`] for the model):
//!
//! ```text
//! if (c) { A } else { B }      If: push {parent: E, else: E & !c}; E &= c
//!                              Else: E = else          EndIf: E = parent; pop
//! loop { A continuing { B      LoopBegin: push {parent: E, running: E}
//!        break if c } }        LoopContinuing: E = running; BreakIf: running &= !(E & c)
//!                              LoopEnd: running != 0 ? (E = running; repeat) : (E = parent; pop)
//! break / continue / return    remove E from every frame up to the target
//! ```

use crate::bytecode::{
    AtomicOp, Bits1, DerivAxis, Frame, ImageOp, ImageQuery, Math1, Math2, Mem, Op, Pack, Pc,
    Program, Reg, SampleLod, VecArgs, VerifyError,
};
use crate::math;
use crate::precision::{self, MathMode};
use crate::texture::{
    LoadRequest, Lod, NoTextures, Query, SampleRequest, StoreRequest, TextureError, TextureUnit,
};
use std::fmt;
use std::sync::atomic::{AtomicU32, Ordering};

/// How a program run ended (for now).
#[derive(Clone, Copy, PartialEq, Eq, Debug)]
pub enum Status {
    /// Reached [`Op::End`].
    Done,
    /// Stopped at a barrier: run again once every warp of the workgroup is there.
    Barrier,
    /// Stopped because the step limit of [`ExecOptions::step_limit`] was reached.
    Paused,
}

/// Run-time limits and switches.
#[derive(Clone, Copy, Debug)]
pub struct ExecOptions {
    /// The most instructions one warp may issue (all runs of it together)
    /// before it traps with [`TrapKind::BudgetExceeded`].
    pub budget: u64,
    /// Pause after issuing this many more instructions (debugger stepping).
    pub step_limit: Option<u64>,
    /// Count issued and active lanes per instruction ([`Stats::profile`]).
    pub profile: bool,
}

impl Default for ExecOptions {
    fn default() -> Self {
        ExecOptions {
            budget: DEFAULT_BUDGET,
            step_limit: None,
            profile: false,
        }
    }
}

/// The default instruction budget per warp: generous (seconds of work), but
/// an endless loop stops.
pub const DEFAULT_BUDGET: u64 = 1 << 32;

/// Why a run stopped with an error.
#[derive(Clone, PartialEq, Debug)]
pub enum TrapKind {
    /// The warp issued more than the budget of instructions.
    BudgetExceeded { budget: u64 },
    /// The program failed [`Program::verify`].
    InvalidProgram(VerifyError),
    /// A memory operand has no memory bound.
    MissingMemory(Mem),
    /// The texture unit refused an image instruction.
    Texture(TextureError),
    /// A program with [`Program::uses_derivatives`] needs warps of 2x2
    /// quads, so at least 4 lanes.
    WarpTooNarrow { width: usize },
}

/// A run-time error, with where it happened.
#[derive(Clone, PartialEq, Debug)]
pub struct Trap {
    pub kind: TrapKind,
    /// The instruction executing when it happened.
    pub pc: Pc,
    /// The first lane active at that moment.
    pub lane: Option<usize>,
}

impl fmt::Display for Trap {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match &self.kind {
            TrapKind::BudgetExceeded { budget } => {
                write!(f, "instruction budget of {budget} exceeded (endless loop?)")
            }
            TrapKind::InvalidProgram(e) => write!(f, "{e}"),
            TrapKind::MissingMemory(m) => write!(f, "memory {m} is not bound"),
            TrapKind::Texture(e) => write!(f, "texture unit error: {}", e.0),
            TrapKind::WarpTooNarrow { width } => write!(
                f,
                "the program uses derivatives, which need 2x2 quads: a warp of at least 4 lanes, not {width}"
            ),
        }
    }
}

impl std::error::Error for Trap {}

/// Branch statistics of one branch site (`If`, `Case` or `BreakIf`).
#[derive(Clone, Copy, Default, PartialEq, Eq, Debug)]
pub struct BranchSite {
    /// How often a warp executed the branch.
    pub executed: u64,
    /// How often the active lanes split (some took it, some did not).
    pub divergent: u64,
    /// Active lanes arriving, summed over executions.
    pub lanes_in: u64,
    /// Lanes taking the branch (condition true), summed over executions.
    pub lanes_taken: u64,
}

/// Execution counters of one or more warps.
#[derive(Clone, Default, PartialEq, Debug)]
pub struct Stats {
    /// Warp runs started.
    pub warps: u64,
    /// The width of the warps counted.
    pub width: u32,
    /// Instructions issued (once per warp per instruction).
    pub issued: u64,
    /// Sum over issued instructions of the active lanes.
    pub active_lanes: u64,
    /// Branch executions that split the warp.
    pub divergent_branches: u64,
    /// Per-site branch counters, indexed by the pc of the branch.
    pub sites: Vec<BranchSite>,
    /// With [`ExecOptions::profile`]: `(issued, active lanes)` per pc.
    pub profile: Vec<(u64, u64)>,
}

impl Stats {
    /// Active lane-instructions over issued lane slots: 1.0 when no lane
    /// ever idles.
    pub fn simd_efficiency(&self) -> f64 {
        if self.issued == 0 {
            return 1.0;
        }
        self.active_lanes as f64 / (self.issued as f64 * self.width.max(1) as f64)
    }

    /// Add `other`'s counts to these.
    pub fn merge(&mut self, other: &Stats) {
        self.warps += other.warps;
        self.width = self.width.max(other.width);
        self.issued += other.issued;
        self.active_lanes += other.active_lanes;
        self.divergent_branches += other.divergent_branches;
        if self.sites.len() < other.sites.len() {
            self.sites.resize(other.sites.len(), BranchSite::default());
        }
        for (s, o) in self.sites.iter_mut().zip(&other.sites) {
            s.executed += o.executed;
            s.divergent += o.divergent;
            s.lanes_in += o.lanes_in;
            s.lanes_taken += o.lanes_taken;
        }
        if self.profile.len() < other.profile.len() {
            self.profile.resize(other.profile.len(), (0, 0));
        }
        for (s, o) in self.profile.iter_mut().zip(&other.profile) {
            s.0 += o.0;
            s.1 += o.1;
        }
    }
}

/// The warp widths the VM supports.
pub const WIDTHS: [usize; 7] = [1, 2, 4, 8, 16, 32, 64];

/// A warp of any supported width, ready to run one program.
pub struct Warp {
    inner: Box<dyn WarpExec>,
}

impl Warp {
    /// A warp of `width` lanes for `program` (which must pass
    /// [`Program::verify`]). Constant registers are loaded once here. A
    /// program with [`Program::uses_derivatives`] needs `width >= 4`
    /// ([`TrapKind::WarpTooNarrow`]).
    pub fn new(program: &Program, width: usize) -> Result<Warp, Trap> {
        program.verify().map_err(|e| Trap {
            pc: e.pc,
            kind: TrapKind::InvalidProgram(e),
            lane: None,
        })?;
        if program.uses_derivatives && width < 4 {
            return Err(Trap {
                pc: 0,
                kind: TrapKind::WarpTooNarrow { width },
                lane: None,
            });
        }
        let inner: Box<dyn WarpExec> = match width {
            1 => Box::new(Lanes::<1>::new(program)),
            2 => Box::new(Lanes::<2>::new(program)),
            4 => Box::new(Lanes::<4>::new(program)),
            8 => Box::new(Lanes::<8>::new(program)),
            16 => Box::new(Lanes::<16>::new(program)),
            32 => Box::new(Lanes::<32>::new(program)),
            64 => Box::new(Lanes::<64>::new(program)),
            _ => {
                return Err(Trap {
                    pc: 0,
                    kind: TrapKind::InvalidProgram(VerifyError {
                        pc: 0,
                        message: format!("unsupported warp width {width} (one of {WIDTHS:?})"),
                    }),
                    lane: None,
                })
            }
        };
        Ok(Warp { inner })
    }

    /// Lanes in this warp.
    pub fn width(&self) -> usize {
        self.inner.width()
    }

    /// Prepare a new run from the first instruction with the lanes in
    /// `active` enabled. Registers other than constants keep stale values
    /// (the compiler never reads a register it did not write).
    pub fn start(&mut self, active: u64) {
        self.inner.start(active, 0)
    }

    /// Like [`Warp::start`], with `helpers` enabled as helper lanes too
    /// (the pixels of a fragment quad that no primitive covers): they
    /// execute like active lanes, so derivatives see their values, but
    /// never write memory or textures. A lane in both masks is active.
    pub fn start_with_helpers(&mut self, active: u64, helpers: u64) {
        self.inner.start(active, helpers & !active)
    }

    /// All lanes of register `reg`, to read inputs and outputs.
    pub fn reg(&self, reg: Reg) -> &[u32] {
        self.inner.reg(reg)
    }

    /// All lanes of register `reg`, to write inputs.
    pub fn reg_mut(&mut self, reg: Reg) -> &mut [u32] {
        self.inner.reg_mut(reg)
    }

    /// Run until the program ends, reaches a barrier or pauses.
    /// `memories[i]` backs `program.memories[i]`. Image instructions trap
    /// (the program has no texture unit): see [`Warp::run_with`].
    pub fn run(
        &mut self,
        program: &Program,
        memories: &[Memory],
        options: &ExecOptions,
    ) -> Result<Status, Trap> {
        self.inner.run(program, memories, &NoTextures, options)
    }

    /// [`Warp::run`] with `textures` serving the program's image
    /// instructions (`Program::textures` and `Program::samplers`).
    pub fn run_with(
        &mut self,
        program: &Program,
        memories: &[Memory],
        textures: &dyn TextureUnit,
        options: &ExecOptions,
    ) -> Result<Status, Trap> {
        self.inner.run(program, memories, textures, options)
    }

    /// The current exec mask.
    pub fn exec_mask(&self) -> u64 {
        self.inner.state().exec
    }

    /// Lanes that executed `discard` (not counting helper lanes).
    pub fn discarded(&self) -> u64 {
        self.inner.state().killed
    }

    /// Helper lanes: those started as helpers and, in programs with
    /// derivatives, the lanes demoted to helpers by `discard`.
    pub fn helpers(&self) -> u64 {
        self.inner.state().helpers
    }

    /// The next instruction to execute.
    pub fn pc(&self) -> Pc {
        self.inner.state().pc
    }

    /// The SIMT stack, innermost frame last.
    pub fn frames(&self) -> &[Frame] {
        &self.inner.state().stack
    }

    /// Counters accumulated by this warp since it was created or taken.
    pub fn stats(&self) -> &Stats {
        &self.inner.state().stats
    }

    /// Take the counters, leaving fresh ones.
    pub fn take_stats(&mut self) -> Stats {
        self.inner.take_stats()
    }

    /// Compute float built-ins in `mode` from now on (the accuracy knob;
    /// [`MathMode::default`] is WGSL's table, see [`crate::precision`]).
    pub fn set_math_mode(&mut self, mode: MathMode) {
        self.inner.set_math_mode(mode)
    }
}

/// Width-independent state of a warp.
struct State {
    pc: Pc,
    exec: u64,
    /// Lanes that executed `discard`.
    killed: u64,
    /// Helper lanes: in `exec`, but masked out of every memory write.
    helpers: u64,
    stack: Vec<Frame>,
    stats: Stats,
    /// How float built-ins are computed (`Spec` unless set).
    math: MathMode,
}

trait WarpExec {
    fn width(&self) -> usize;
    fn start(&mut self, active: u64, helpers: u64);
    fn reg(&self, reg: Reg) -> &[u32];
    fn reg_mut(&mut self, reg: Reg) -> &mut [u32];
    fn run(
        &mut self,
        program: &Program,
        memories: &[Memory],
        textures: &dyn TextureUnit,
        options: &ExecOptions,
    ) -> Result<Status, Trap>;
    fn state(&self) -> &State;
    fn set_math_mode(&mut self, mode: MathMode);
    fn take_stats(&mut self) -> Stats;
}

/// Where lanes leave to with `break`, `continue`, `return` and `discard`.
#[derive(Clone, Copy, PartialEq, Eq)]
enum Leave {
    Break,
    Continue,
    Return,
    Kill,
}

struct Lanes<const W: usize> {
    regs: Vec<[u32; W]>,
    /// `!0` in the lanes of `state.exec`, `0` elsewhere.
    exec_lanes: [u32; W],
    /// `state.exec.count_ones()`.
    active: u32,
    state: State,
    /// The warp's own copy of the program's code, verified when the warp was
    /// created: every register operand is below `regs.len()`, which lets the
    /// lane loops skip bounds checks. Taken out of `self` while `run` runs.
    code: Vec<Op>,
    code_len: usize,
    /// The program's image ops (verified with the code).
    image_ops: Vec<ImageOp>,
    /// `discard` demotes lanes to helpers (programs with derivatives).
    demote: bool,
}

#[inline(always)]
fn f(bits: u32) -> f32 {
    f32::from_bits(bits)
}

#[inline(always)]
fn lane_mask(width: usize) -> u64 {
    if width >= 64 {
        !0
    } else {
        (1u64 << width) - 1
    }
}

impl<const W: usize> Lanes<W> {
    fn new(program: &Program) -> Self {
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
                math: MathMode::default(),
            },
            code: program.code.clone(),
            code_len: program.code.len(),
            image_ops: program.image_ops.clone(),
            demote: program.uses_derivatives,
        }
    }

    #[inline(always)]
    fn set_exec(&mut self, mask: u64) {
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

    /// Remove `lanes` from the exec mask and from the frames they leave.
    fn leave(&mut self, lanes: u64, to: Leave) {
        for frame in self.state.stack.iter_mut().rev() {
            match (frame, to) {
                (Frame::Loop { running, .. }, Leave::Break) => {
                    *running &= !lanes;
                    break;
                }
                (Frame::Switch { .. }, Leave::Break)
                | (Frame::Loop { .. }, Leave::Continue)
                | (Frame::Call { .. }, Leave::Return) => break,
                // (`else_mask` never holds a leaving lane: the lanes active
                // in the then-branch are not in it, and by the time the
                // else-branch runs it has been used.)
                (Frame::If { parent, .. }, _) => *parent &= !lanes,
                (Frame::Loop { parent, running }, _) => {
                    *parent &= !lanes;
                    *running &= !lanes;
                }
                (Frame::Switch { parent }, _) | (Frame::Call { parent, .. }, _) => {
                    *parent &= !lanes;
                }
            }
        }
        if to == Leave::Kill {
            self.state.killed |= lanes & !self.state.helpers;
        }
        let exec = self.state.exec & !lanes;
        self.set_exec(exec);
    }

    #[inline(always)]
    fn branch(&mut self, pc: Pc, arriving: u64, taken: u64) {
        let site = &mut self.state.stats.sites[pc as usize];
        site.executed += 1;
        site.lanes_in += arriving.count_ones() as u64;
        site.lanes_taken += taken.count_ones() as u64;
        if taken != 0 && taken != arriving {
            site.divergent += 1;
            self.state.stats.divergent_branches += 1;
        }
    }

    #[inline(always)]
    fn mask_of(&self, cond: Reg) -> u64 {
        let c = &self.regs[cond.idx()];
        let mut m = 0u64;
        for (l, v) in c.iter().enumerate() {
            m |= ((*v != 0) as u64) << l;
        }
        m
    }

    fn trap(&self, kind: TrapKind, pc: Pc) -> Trap {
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

/// The components of the vector instruction with operands `$v`
/// ([`VecArgs`]) in order: `$body` computes component `k` into `$d` from
/// `$a`, `$b`, `$c`.
macro_rules! each {
    ($s:ident, $v:expr, |$d:ident, $a:ident, $b:ident, $c:ident| $body:expr) => {{
        let v: VecArgs = $v;
        for k in 0..v.n as u32 {
            let ($d, [$a, $b, $c]) = v.component(k);
            $body;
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

/// The lane loops of the geometric instructions ([`Op::FDot`],
/// [`Op::FLength`], [`Op::FNormalize`]) for `N`-component vectors: one loop
/// over the lanes whose body keeps every intermediate value in CPU
/// registers, so a `normalize` reads its `N` inputs and writes its `N`
/// results once per lane instead of going through a dozen instructions'
/// worth of register-file traffic.
///
/// Each function takes the register file's base and register indices;
/// register `r + k`, lane `l` is at `base.add(r + k)` element `l`.
/// Callers guarantee that every range is in bounds (the verifier did).
mod vector {
    use crate::precision;

    /// Lane `l` of register `r + k`.
    #[inline(always)]
    unsafe fn at<const W: usize>(base: *mut [u32; W], r: usize, k: usize, l: usize) -> f32 {
        f32::from_bits(*(base.add(r + k) as *const u32).add(l))
    }

    /// `((x0*y0 + x1*y1) + x2*y2) + ...`, rounded step by step.
    #[inline(always)]
    fn dot_n<const N: usize>(x: &[f32; N], y: &[f32; N]) -> f32 {
        let mut acc = x[0] * y[0];
        for k in 1..N {
            acc += x[k] * y[k];
        }
        acc
    }

    /// `y = x * s` for the [`Op::LengthScale`] power of two `s`; returns `(y, s)`.
    #[inline(always)]
    fn scaled<const N: usize>(x: &[f32; N]) -> ([f32; N], f32) {
        let m = x.iter().fold(0u32, |m, c| m.max(c.to_bits() & 0x7fff_ffff));
        let s = f32::from_bits((254 - (m >> 23).min(253)) << 23);
        (x.map(|c| c * s), s)
    }

    /// `sqrt`, flushing around it when `FLUSH` (as `Math1 Sqrt` does).
    #[inline(always)]
    fn sqrt<const FLUSH: bool>(x: f32) -> f32 {
        if FLUSH {
            precision::flush(precision::flush(x).sqrt())
        } else {
            x.sqrt()
        }
    }

    #[inline(always)]
    pub(super) unsafe fn dot<const W: usize, const N: usize>(
        base: *mut [u32; W],
        dst: usize,
        a: usize,
        b: usize,
    ) {
        let dp = base.add(dst) as *mut u32;
        for l in 0..W {
            let x: [f32; N] = core::array::from_fn(|k| at(base, a, k, l));
            let y: [f32; N] = core::array::from_fn(|k| at(base, b, k, l));
            *dp.add(l) = dot_n(&x, &y).to_bits();
        }
    }

    #[inline(always)]
    pub(super) unsafe fn length<const W: usize, const N: usize, const FLUSH: bool>(
        base: *mut [u32; W],
        dst: usize,
        src: usize,
    ) {
        let dp = base.add(dst) as *mut u32;
        for l in 0..W {
            let x: [f32; N] = core::array::from_fn(|k| at(base, src, k, l));
            let (y, s) = scaled(&x);
            // `s` is a power of two from 2^-126 to 2^127, so `1 / s` is
            // exact and multiplying by it rounds as dividing by `s` does.
            *dp.add(l) = (sqrt::<FLUSH>(dot_n(&y, &y)) * (1.0 / s)).to_bits();
        }
    }

    #[inline(always)]
    pub(super) unsafe fn normalize<const W: usize, const N: usize, const FLUSH: bool>(
        base: *mut [u32; W],
        dst: usize,
        src: usize,
    ) {
        for l in 0..W {
            let x: [f32; N] = core::array::from_fn(|k| at(base, src, k, l));
            let (y, _) = scaled(&x);
            let inv = 1.0 / sqrt::<FLUSH>(dot_n(&y, &y));
            for (k, c) in y.iter().enumerate() {
                *(base.add(dst + k) as *mut u32).add(l) = (c * inv).to_bits();
            }
        }
    }
}

/// One memory as the VM sees it: 32-bit words, little-endian byte
/// addresses (`word = addr / 4`). Words are atomics so that workgroups may
/// run on several threads over the same buffers without undefined
/// behaviour; plain loads and stores are `Relaxed` (ordinary moves on
/// x86-64 and AArch64).
pub type Memory<'a> = &'a [AtomicU32];

/// Bytes as words for a [`Memory`] (a trailing partial word is zero-padded).
pub fn words_from_bytes(bytes: &[u8]) -> Vec<AtomicU32> {
    let chunks = bytes.chunks_exact(4);
    let tail = chunks.remainder();
    let mut words = Vec::with_capacity(bytes.len().div_ceil(4));
    words.extend(chunks.map(|c| AtomicU32::new(u32::from_le_bytes([c[0], c[1], c[2], c[3]]))));
    if !tail.is_empty() {
        let mut w = [0u8; 4];
        w[..tail.len()].copy_from_slice(tail);
        words.push(AtomicU32::new(u32::from_le_bytes(w)));
    }
    words
}

/// Copy words back into `bytes` (as many as fit).
pub fn bytes_from_words(words: &[AtomicU32], bytes: &mut [u8]) {
    let full = bytes.len() / 4;
    let mut chunks = bytes.chunks_exact_mut(4);
    for (c, w) in (&mut chunks).zip(words) {
        c.copy_from_slice(&w.load(Ordering::Relaxed).to_le_bytes());
    }
    let tail = chunks.into_remainder();
    if let Some(w) = words.get(full) {
        let n = tail.len();
        tail.copy_from_slice(&w.load(Ordering::Relaxed).to_le_bytes()[..n]);
    }
}

/// The word at byte address `addr`, if it is aligned and inside `mem`.
#[inline(always)]
fn word(mem: &[AtomicU32], addr: u64) -> Option<&AtomicU32> {
    if !addr.is_multiple_of(4) {
        return None;
    }
    mem.get(usize::try_from(addr / 4).ok()?)
}

impl<const W: usize> WarpExec for Lanes<W> {
    fn width(&self) -> usize {
        W
    }

    fn start(&mut self, active: u64, helpers: u64) {
        self.state.pc = 0;
        self.state.killed = 0;
        self.state.helpers = helpers & lane_mask(W);
        self.state.stack.clear();
        self.set_exec((active | helpers) & lane_mask(W));
        self.state.stats.warps += 1;
    }

    fn reg(&self, reg: Reg) -> &[u32] {
        &self.regs[reg.idx()]
    }

    fn reg_mut(&mut self, reg: Reg) -> &mut [u32] {
        &mut self.regs[reg.idx()]
    }

    fn state(&self) -> &State {
        &self.state
    }

    fn set_math_mode(&mut self, mode: MathMode) {
        self.state.math = mode;
    }

    fn take_stats(&mut self) -> Stats {
        let fresh = Stats {
            width: W as u32,
            sites: vec![BranchSite::default(); self.code_len],
            ..Stats::default()
        };
        std::mem::replace(&mut self.state.stats, fresh)
    }

    fn run(
        &mut self,
        program: &Program,
        memories: &[Memory],
        textures: &dyn TextureUnit,
        options: &ExecOptions,
    ) -> Result<Status, Trap> {
        // The plain loop has no per-instruction test for stepping or
        // profiling at all; the debugger and `--stats` take the other one.
        if options.profile || options.step_limit.is_some() {
            self.exec::<true>(program, memories, textures, options)
        } else {
            self.exec::<false>(program, memories, textures, options)
        }
    }
}

impl<const W: usize> Lanes<W> {
    /// The interpreter loop; `INSTRUMENTED` adds step limits and profiling.
    fn exec<const INSTRUMENTED: bool>(
        &mut self,
        program: &Program,
        memories: &[Memory],
        textures: &dyn TextureUnit,
        options: &ExecOptions,
    ) -> Result<Status, Trap> {
        if memories.len() < program.memories.len() {
            let missing = Mem(memories.len() as u16);
            return Err(self.trap(TrapKind::MissingMemory(missing), self.state.pc));
        }
        if program.code.len() != self.code_len
            || program.num_regs as usize != self.regs.len()
            || program.image_ops.len() != self.image_ops.len()
        {
            let message = "run with a different program than the warp was created for".into();
            let e = VerifyError { pc: 0, message };
            return Err(self.trap(TrapKind::InvalidProgram(e), self.state.pc));
        }
        if options.profile && self.state.stats.profile.len() < program.code.len() {
            self.state.stats.profile.resize(program.code.len(), (0, 0));
        }
        // The verified copy; `program.code` is not trusted for unchecked access.
        let code_vec = std::mem::take(&mut self.code);
        let code = &code_vec[..];
        let mut pc = self.state.pc;
        // Counters live in locals during the loop and are written back once.
        let mut issued = 0u64;
        // Active lane-instructions are counted per run of instructions under
        // one exec mask: `flush!` adds `active * run length` before every
        // instruction that may change the mask, so the ALU path only counts.
        let mut active_lanes = 0u64;
        let mut run_start = 0u64;
        macro_rules! flush {
            () => {
                active_lanes += self.active as u64 * (issued - run_start);
                run_start = issued;
            };
        }
        let step_limit = options.step_limit.unwrap_or(u64::MAX);
        let budget_left = options.budget.saturating_sub(self.state.stats.issued);
        let status = loop {
            let Some(op) = code.get(pc as usize) else {
                break Ok(Status::Done);
            };
            if INSTRUMENTED {
                if issued == step_limit {
                    break Ok(Status::Paused);
                }
                if options.profile {
                    let p = &mut self.state.stats.profile[pc as usize];
                    p.0 += 1;
                    p.1 += self.active as u64;
                }
            }
            issued += 1;
            let this = pc;
            pc += 1;
            match *op {
                Op::Mov { dst, src } => un!(self, dst, src, |x| x),
                Op::MovMasked { dst, src } => self.mov_masked(dst, src),
                Op::Select { dst, cond, t, f: e } => {
                    tern!(self, dst, cond, t, e, |c, x, y| if c != 0 { x } else { y })
                }
                Op::LoadIdx {
                    dst,
                    base,
                    index,
                    stride,
                    len,
                } => {
                    let iv = self.regs[index.idx()];
                    let mut d = [0u32; W];
                    for (l, (out, &i)) in d.iter_mut().zip(&iv).enumerate() {
                        let i = i.min(len.saturating_sub(1));
                        *out = self.regs[base.idx() + (i * stride) as usize][l];
                    }
                    self.regs[dst.idx()] = d;
                }
                Op::StoreIdx {
                    base,
                    index,
                    stride,
                    len,
                    src,
                } => {
                    let (iv, sv) = (self.regs[index.idx()], self.regs[src.idx()]);
                    let exec = self.state.exec;
                    for l in 0..W {
                        if exec >> l & 1 != 0 {
                            let i = iv[l].min(len.saturating_sub(1));
                            self.regs[base.idx() + (i * stride) as usize][l] = sv[l];
                        }
                    }
                }

                Op::IAdd { dst, a, b } => bin!(self, dst, a, b, |x, y| x.wrapping_add(y)),
                Op::ISub { dst, a, b } => bin!(self, dst, a, b, |x, y| x.wrapping_sub(y)),
                Op::IMul { dst, a, b } => bin!(self, dst, a, b, |x, y| x.wrapping_mul(y)),
                Op::SDiv { dst, a, b } => bin!(self, dst, a, b, |x, y| {
                    let (x, y) = (x as i32, y as i32);
                    if y == 0 {
                        x as u32
                    } else {
                        x.wrapping_div(y) as u32
                    }
                }),
                Op::UDiv { dst, a, b } => {
                    bin!(self, dst, a, b, |x, y| x.checked_div(y).unwrap_or(x))
                }
                Op::SRem { dst, a, b } => bin!(self, dst, a, b, |x, y| {
                    let (x, y) = (x as i32, y as i32);
                    if y == 0 {
                        0
                    } else {
                        x.wrapping_rem(y) as u32
                    }
                }),
                Op::URem { dst, a, b } => {
                    bin!(self, dst, a, b, |x, y| if y == 0 { 0 } else { x % y })
                }
                Op::INeg { dst, a } => un!(self, dst, a, |x| x.wrapping_neg()),
                Op::SAbs { dst, a } => un!(self, dst, a, |x| (x as i32).wrapping_abs() as u32),
                Op::SMin { dst, a, b } => {
                    bin!(self, dst, a, b, |x, y| (x as i32).min(y as i32) as u32)
                }
                Op::SMax { dst, a, b } => {
                    bin!(self, dst, a, b, |x, y| (x as i32).max(y as i32) as u32)
                }
                Op::UMin { dst, a, b } => bin!(self, dst, a, b, |x, y| x.min(y)),
                Op::UMax { dst, a, b } => bin!(self, dst, a, b, |x, y| x.max(y)),

                Op::And { dst, a, b } => bin!(self, dst, a, b, |x, y| x & y),
                Op::Or { dst, a, b } => bin!(self, dst, a, b, |x, y| x | y),
                Op::Xor { dst, a, b } => bin!(self, dst, a, b, |x, y| x ^ y),
                Op::Not { dst, a } => un!(self, dst, a, |x| !x),
                Op::BoolNot { dst, a } => un!(self, dst, a, |x| x ^ 1),
                Op::Shl { dst, a, b } => bin!(self, dst, a, b, |x, y| x << (y & 31)),
                Op::ShrU { dst, a, b } => bin!(self, dst, a, b, |x, y| x >> (y & 31)),
                Op::ShrS { dst, a, b } => {
                    bin!(self, dst, a, b, |x, y| ((x as i32) >> (y & 31)) as u32)
                }
                Op::Bits { f: func, dst, a } => match func {
                    Bits1::CountOneBits => un!(self, dst, a, |x| x.count_ones()),
                    Bits1::CountLeadingZeros => un!(self, dst, a, |x| x.leading_zeros()),
                    Bits1::CountTrailingZeros => un!(self, dst, a, |x| x.trailing_zeros()),
                    Bits1::ReverseBits => un!(self, dst, a, |x| x.reverse_bits()),
                    Bits1::FirstLeadingBitU => un!(self, dst, a, |x| {
                        if x == 0 {
                            !0
                        } else {
                            31 - x.leading_zeros()
                        }
                    }),
                    Bits1::FirstLeadingBitS => un!(self, dst, a, |x| {
                        // Bits equal to the sign bit are skipped.
                        let y = if (x as i32) < 0 { !x } else { x };
                        if y == 0 {
                            !0
                        } else {
                            31 - y.leading_zeros()
                        }
                    }),
                    Bits1::FirstTrailingBit => un!(self, dst, a, |x| {
                        if x == 0 {
                            !0
                        } else {
                            x.trailing_zeros()
                        }
                    }),
                },
                Op::ExtractBits {
                    dst,
                    e,
                    offset,
                    count,
                    signed,
                } => {
                    let (ev, ov, cv) = (
                        self.regs[e.idx()],
                        self.regs[offset.idx()],
                        self.regs[count.idx()],
                    );
                    let mut d = [0u32; W];
                    for l in 0..W {
                        d[l] = extract_bits(ev[l], ov[l], cv[l], signed);
                    }
                    self.regs[dst.idx()] = d;
                }
                Op::InsertBits {
                    dst,
                    e,
                    newbits,
                    offset,
                    count,
                } => {
                    let (ev, nv) = (self.regs[e.idx()], self.regs[newbits.idx()]);
                    let (ov, cv) = (self.regs[offset.idx()], self.regs[count.idx()]);
                    let mut d = [0u32; W];
                    for l in 0..W {
                        d[l] = insert_bits(ev[l], nv[l], ov[l], cv[l]);
                    }
                    self.regs[dst.idx()] = d;
                }

                Op::IEq { dst, a, b } => bin!(self, dst, a, b, |x, y| (x == y) as u32),
                Op::INe { dst, a, b } => bin!(self, dst, a, b, |x, y| (x != y) as u32),
                Op::SLt { dst, a, b } => {
                    bin!(self, dst, a, b, |x, y| ((x as i32) < (y as i32)) as u32)
                }
                Op::SLe { dst, a, b } => {
                    bin!(self, dst, a, b, |x, y| ((x as i32) <= (y as i32)) as u32)
                }
                Op::ULt { dst, a, b } => bin!(self, dst, a, b, |x, y| (x < y) as u32),
                Op::ULe { dst, a, b } => bin!(self, dst, a, b, |x, y| (x <= y) as u32),

                Op::FAdd { dst, a, b } => binf!(self, dst, a, b, |x, y| x + y),
                Op::FSub { dst, a, b } => binf!(self, dst, a, b, |x, y| x - y),
                Op::FMul { dst, a, b } => binf!(self, dst, a, b, |x, y| x * y),
                Op::FDiv { dst, a, b } => binf!(self, dst, a, b, |x, y| x / y),
                Op::FRem { dst, a, b } => {
                    binf!(self, dst, a, b, |x, y| x - y * math::trunc(x / y))
                }
                Op::Fma { dst, a, b, c } => {
                    tern!(self, dst, a, b, c, |x, y, z| f(x)
                        .mul_add(f(y), f(z))
                        .to_bits())
                }
                Op::FMulAdd { dst, a, b, c } => {
                    tern!(self, dst, a, b, c, |x, y, z| (f(x) * f(y) + f(z)).to_bits())
                }
                Op::FNeg { dst, a } => un!(self, dst, a, |x| x ^ 0x8000_0000),
                Op::FAbs { dst, a } => un!(self, dst, a, |x| x & 0x7fff_ffff),
                Op::FMin { dst, a, b } => binf!(self, dst, a, b, |x, y| x.min(y)),
                Op::FMax { dst, a, b } => binf!(self, dst, a, b, |x, y| x.max(y)),
                Op::Math1 { f: func, dst, a } => self.math1(func, dst, a),
                Op::Math2 { f: func, dst, a, b } => match func {
                    Math2::Atan2 | Math2::Pow if self.state.math != MathMode::default() => {
                        let mode = self.state.math;
                        let fl = |v: f32| {
                            if mode.flush_denormals {
                                precision::flush(v)
                            } else {
                                v
                            }
                        };
                        binf!(self, dst, a, b, |x, y| fl(precision::math2(
                            mode.precision,
                            func,
                            fl(x),
                            fl(y)
                        )))
                    }
                    Math2::Atan2 => binf!(self, dst, a, b, |y, x| math::atan2(y, x)),
                    Math2::Pow => bin2!(self, dst, a, b, |x, y| math::pow(f(x), f(y)).to_bits()),
                    Math2::Step => {
                        binf!(self, dst, a, b, |edge, x| if x >= edge { 1.0 } else { 0.0 })
                    }
                    Math2::Ldexp => bin!(self, dst, a, b, |x, e| math::ldexp(f(x), e as i32)
                        .to_bits()),
                },

                Op::FEq { dst, a, b } => bin!(self, dst, a, b, |x, y| (f(x) == f(y)) as u32),
                Op::FNe { dst, a, b } => bin!(self, dst, a, b, |x, y| (f(x) != f(y)) as u32),
                Op::FLt { dst, a, b } => bin!(self, dst, a, b, |x, y| (f(x) < f(y)) as u32),
                Op::FLe { dst, a, b } => bin!(self, dst, a, b, |x, y| (f(x) <= f(y)) as u32),

                Op::F2S { dst, a } => un!(self, dst, a, |x| f32_to_i32(f(x)) as u32),
                Op::F2U { dst, a } => un!(self, dst, a, |x| f32_to_u32(f(x))),
                Op::S2F { dst, a } => un!(self, dst, a, |x| (x as i32 as f32).to_bits()),
                Op::U2F { dst, a } => un!(self, dst, a, |x| (x as f32).to_bits()),
                Op::Pack {
                    f: func @ (Pack::Unorm4x8 | Pack::Snorm4x8),
                    dst,
                    src,
                } => {
                    // The common colour packing, vectorised across lanes.
                    let (lo, scale) = match func {
                        Pack::Snorm4x8 => (-1.0, 127.0),
                        _ => (0.0, 255.0),
                    };
                    let mut d = [0u32; W];
                    for k in 0..4 {
                        let c = &self.regs[src.idx() + k];
                        for l in 0..W {
                            d[l] |= (quantize(f(c[l]), lo, scale) as u32 & 0xff) << (8 * k);
                        }
                    }
                    self.regs[dst.idx()] = d;
                }
                Op::Pack { f: func, dst, src } => {
                    let n = func.components() as usize;
                    let mut d = [0u32; W];
                    for (l, out) in d.iter_mut().enumerate() {
                        let mut v = [0u32; 4];
                        for (k, c) in v.iter_mut().enumerate().take(n) {
                            *c = self.regs[src.idx() + k][l];
                        }
                        *out = pack(func, v);
                    }
                    self.regs[dst.idx()] = d;
                }
                Op::LengthScale { dst, src, n } => {
                    let mut m = [0u32; W];
                    for k in 0..n as usize {
                        let c = &self.regs[src.idx() + k];
                        for l in 0..W {
                            m[l] = m[l].max(c[l] & 0x7fff_ffff);
                        }
                    }
                    let mut d = [0u32; W];
                    for l in 0..W {
                        d[l] = (254 - (m[l] >> 23).min(253)) << 23;
                    }
                    self.regs[dst.idx()] = d;
                }
                // Vector forms: the scalar arms' lane formulas per component.
                Op::VMov(v) => each!(self, v, |d, a, _b, _c| un!(self, d, a, |x| x)),
                Op::VMovMasked(v) => each!(self, v, |d, a, _b, _c| self.mov_masked(d, a)),
                Op::VFAdd(v) => each!(self, v, |d, a, b, _c| binf!(self, d, a, b, |x, y| x + y)),
                Op::VFSub(v) => each!(self, v, |d, a, b, _c| binf!(self, d, a, b, |x, y| x - y)),
                Op::VFMul(v) => each!(self, v, |d, a, b, _c| binf!(self, d, a, b, |x, y| x * y)),
                Op::VFDiv(v) => each!(self, v, |d, a, b, _c| binf!(self, d, a, b, |x, y| x / y)),
                Op::VFMin(v) => each!(self, v, |d, a, b, _c| binf!(self, d, a, b, |x, y| x.min(y))),
                Op::VFMax(v) => each!(self, v, |d, a, b, _c| binf!(self, d, a, b, |x, y| x.max(y))),
                Op::VFMulAdd(v) => {
                    each!(self, v, |d, a, b, c| tern!(self, d, a, b, c, |x, y, z| {
                        (f(x) * f(y) + f(z)).to_bits()
                    }))
                }
                Op::VFNeg(v) => each!(self, v, |d, a, _b, _c| un!(self, d, a, |x| x ^ 0x8000_0000)),
                Op::VFAbs(v) => each!(self, v, |d, a, _b, _c| un!(self, d, a, |x| x & 0x7fff_ffff)),
                Op::VIAdd(v) => each!(self, v, |d, a, b, _c| bin!(self, d, a, b, |x, y| x
                    .wrapping_add(y))),
                Op::VISub(v) => each!(self, v, |d, a, b, _c| bin!(self, d, a, b, |x, y| x
                    .wrapping_sub(y))),
                Op::VIMul(v) => each!(self, v, |d, a, b, _c| bin!(self, d, a, b, |x, y| x
                    .wrapping_mul(y))),
                Op::VU2F(v) => each!(self, v, |d, a, _b, _c| un!(self, d, a, |x| (x as f32)
                    .to_bits())),
                Op::VS2F(v) => {
                    each!(self, v, |d, a, _b, _c| un!(self, d, a, |x| (x as i32
                        as f32)
                        .to_bits()))
                }
                Op::VF2U(v) => each!(self, v, |d, a, _b, _c| un!(self, d, a, |x| f32_to_u32(f(
                    x
                )))),
                Op::VF2S(v) => {
                    each!(self, v, |d, a, _b, _c| un!(
                        self,
                        d,
                        a,
                        |x| f32_to_i32(f(x)) as u32
                    ))
                }
                Op::VSelect(v) => {
                    each!(self, v, |d, a, b, c| tern!(self, d, a, b, c, |c, x, y| {
                        if c != 0 {
                            x
                        } else {
                            y
                        }
                    }))
                }
                Op::FDot { dst, a, b, n } => {
                    let (d, a, b) = (dst.idx(), a.idx(), b.idx());
                    // SAFETY: the verifier checked `n` and the ranges.
                    unsafe {
                        match n {
                            2 => vector::dot::<W, 2>(self.regs.as_mut_ptr(), d, a, b),
                            3 => vector::dot::<W, 3>(self.regs.as_mut_ptr(), d, a, b),
                            _ => vector::dot::<W, 4>(self.regs.as_mut_ptr(), d, a, b),
                        }
                    }
                }
                Op::FLength { dst, src, n } => self.length_or_normalize(false, dst, src, n),
                Op::FNormalize { dst, src, n } => self.length_or_normalize(true, dst, src, n),
                Op::Unpack { f: func, dst, src } => {
                    let n = func.components() as usize;
                    let s = self.regs[src.idx()];
                    for (l, &bits) in s.iter().enumerate() {
                        let v = unpack(func, bits);
                        for (k, &c) in v.iter().enumerate().take(n) {
                            self.regs[dst.idx() + k][l] = c;
                        }
                    }
                }

                Op::Load {
                    dst,
                    mem,
                    addr,
                    offset,
                } => {
                    let m = memories[mem.0 as usize];
                    let av = self.regs[addr.idx()];
                    let mut d = [0u32; W];
                    for l in 0..W {
                        let w = word(m, av[l] as u64 + offset as u64);
                        d[l] = w.map_or(0, |w| w.load(Ordering::Relaxed));
                    }
                    self.regs[dst.idx()] = d;
                }
                Op::Store {
                    mem,
                    addr,
                    offset,
                    src,
                } => {
                    let m = memories[mem.0 as usize];
                    let (av, sv) = (self.regs[addr.idx()], self.regs[src.idx()]);
                    let exec = self.state.exec & !self.state.helpers;
                    for l in 0..W {
                        if exec >> l & 1 != 0 {
                            if let Some(w) = word(m, av[l] as u64 + offset as u64) {
                                w.store(sv[l], Ordering::Relaxed);
                            }
                        }
                    }
                }
                Op::ArrayLength {
                    dst,
                    mem,
                    offset,
                    stride,
                } => {
                    let size = memories[mem.0 as usize].len() as u64 * 4;
                    let n = size.saturating_sub(offset as u64) / stride.max(1) as u64;
                    self.regs[dst.idx()] = [n.min(u32::MAX as u64) as u32; W];
                }
                Op::Atomic {
                    op: aop,
                    dst,
                    mem,
                    addr,
                    offset,
                    value,
                } => {
                    let m = memories[mem.0 as usize];
                    let (av, vv) = (self.regs[addr.idx()], self.regs[value.idx()]);
                    let (exec, helpers) = (self.state.exec, self.state.helpers);
                    let mut d = self.regs[dst.idx()];
                    for l in 0..W {
                        if exec >> l & 1 == 0 {
                            continue;
                        }
                        // Helper lanes never write; their result is 0.
                        if helpers >> l & 1 != 0 {
                            d[l] = 0;
                            continue;
                        }
                        d[l] = match word(m, av[l] as u64 + offset as u64) {
                            Some(w) => atomic(aop, w, vv[l]),
                            None => 0,
                        };
                    }
                    if aop != AtomicOp::Store {
                        self.regs[dst.idx()] = d;
                    }
                }
                Op::AtomicCmpXchg {
                    dst,
                    mem,
                    addr,
                    offset,
                    cmp,
                    value,
                } => {
                    let m = memories[mem.0 as usize];
                    let (av, cv, vv) = (
                        self.regs[addr.idx()],
                        self.regs[cmp.idx()],
                        self.regs[value.idx()],
                    );
                    let (exec, helpers) = (self.state.exec, self.state.helpers);
                    for l in 0..W {
                        if exec >> l & 1 == 0 {
                            continue;
                        }
                        let helper = helpers >> l & 1 != 0;
                        let (old, ok) = match word(m, av[l] as u64 + offset as u64) {
                            Some(_) if helper => (0, false),
                            Some(w) => {
                                match w.compare_exchange(
                                    cv[l],
                                    vv[l],
                                    Ordering::SeqCst,
                                    Ordering::SeqCst,
                                ) {
                                    Ok(old) => (old, true),
                                    Err(old) => (old, false),
                                }
                            }
                            None => (0, false),
                        };
                        self.regs[dst.idx()][l] = old;
                        self.regs[dst.idx() + 1][l] = ok as u32;
                    }
                }
                Op::Barrier { .. } => {
                    break Ok(Status::Barrier);
                }
                Op::Deriv { axis, fine, dst, a } => self.deriv(axis, fine, dst, a),
                Op::Image { index, .. } => {
                    if let Err(e) = self.image(index, textures) {
                        pc = this;
                        break Err(self.trap(TrapKind::Texture(e), this));
                    }
                }

                Op::If { cond, else_pc } => {
                    flush!();
                    let exec = self.state.exec;
                    let c = self.mask_of(cond);
                    let taken = exec & c;
                    self.branch(this, exec, taken);
                    self.state.stack.push(Frame::If {
                        parent: exec,
                        else_mask: exec & !c,
                    });
                    self.set_exec(taken);
                    if taken == 0 {
                        pc = else_pc;
                    }
                }
                Op::Else { end_pc } => {
                    flush!();
                    if let Some(&Frame::If { else_mask, .. }) = self.state.stack.last() {
                        self.set_exec(else_mask);
                        if else_mask == 0 {
                            pc = end_pc;
                        }
                    }
                }
                Op::EndIf | Op::SwitchEnd | Op::CallEnd => {
                    flush!();
                    if let Some(
                        Frame::If { parent, .. }
                        | Frame::Switch { parent }
                        | Frame::Call { parent, .. },
                    ) = self.state.stack.pop()
                    {
                        self.set_exec(parent);
                    }
                }
                Op::LoopBegin { exit_pc } => {
                    flush!();
                    let exec = self.state.exec;
                    if exec == 0 {
                        pc = exit_pc;
                    } else {
                        self.state.stack.push(Frame::Loop {
                            parent: exec,
                            running: exec,
                        });
                    }
                }
                Op::LoopContinuing { end_pc } => {
                    flush!();
                    if let Some(&Frame::Loop { running, .. }) = self.state.stack.last() {
                        self.set_exec(running);
                        if running == 0 {
                            pc = end_pc;
                        }
                    }
                }
                Op::BreakIf { cond } => {
                    flush!();
                    let exec = self.state.exec;
                    let leaving = exec & self.mask_of(cond);
                    self.branch(this, exec, leaving);
                    if let Some(Frame::Loop { running, .. }) = self.state.stack.last_mut() {
                        *running &= !leaving;
                    }
                    self.set_exec(exec & !leaving);
                }
                Op::LoopEnd { body_pc } => {
                    flush!();
                    if issued > budget_left {
                        let budget = options.budget;
                        pc = this;
                        break Err(self.trap(TrapKind::BudgetExceeded { budget }, this));
                    }
                    if let Some(&Frame::Loop { parent, running }) = self.state.stack.last() {
                        if running != 0 {
                            self.set_exec(running);
                            pc = body_pc;
                        } else {
                            self.state.stack.pop();
                            self.set_exec(parent);
                        }
                    }
                }
                Op::SwitchBegin => {
                    flush!();
                    let parent = self.state.exec;
                    self.state.stack.push(Frame::Switch { parent });
                }
                Op::Case {
                    cond,
                    fallthrough,
                    next_pc,
                } => {
                    flush!();
                    if let Some(&Frame::Switch { parent }) = self.state.stack.last() {
                        let taken = parent & self.mask_of(cond);
                        self.branch(this, parent, taken);
                        let carried = if fallthrough { self.state.exec } else { 0 };
                        let exec = taken | carried;
                        self.set_exec(exec);
                        if exec == 0 {
                            pc = next_pc;
                        }
                    }
                }
                Op::Kill { .. } if self.demote => {
                    // Demote to helpers: keep executing, never write.
                    let exec = self.state.exec;
                    self.state.killed |= exec & !self.state.helpers;
                    self.state.helpers |= exec;
                }
                Op::Break { skip }
                | Op::Continue { skip }
                | Op::Return { skip }
                | Op::Kill { skip } => {
                    flush!();
                    let to = match *op {
                        Op::Break { .. } => Leave::Break,
                        Op::Continue { .. } => Leave::Continue,
                        Op::Return { .. } => Leave::Return,
                        _ => Leave::Kill,
                    };
                    self.leave(self.state.exec, to);
                    if self.state.exec == 0 {
                        pc = skip;
                    }
                }
                Op::CallBegin { func } => {
                    let parent = self.state.exec;
                    self.state.stack.push(Frame::Call { parent, func });
                }
                Op::End => {
                    pc = this;
                    break Ok(Status::Done);
                }
            }
        };
        active_lanes += self.active as u64 * (issued - run_start);
        self.code = code_vec;
        self.state.pc = pc;
        self.state.stats.issued += issued;
        self.state.stats.active_lanes += active_lanes;
        status
    }

    /// `dst = src` in the active lanes only.
    #[inline(always)]
    fn mov_masked(&mut self, dst: Reg, src: Reg) {
        let (si, di) = (src.idx(), dst.idx());
        debug_assert!(si < self.regs.len() && di < self.regs.len());
        let m = &self.exec_lanes;
        let base = self.regs.as_mut_ptr();
        // SAFETY: as in `bin!`.
        unsafe {
            let (sp, dp) = (base.add(si) as *const u32, base.add(di) as *mut u32);
            for (l, &m) in m.iter().enumerate() {
                let old = *dp.add(l);
                *dp.add(l) = (*sp.add(l) & m) | (old & !m);
            }
        }
    }

    /// [`Op::FNormalize`] (`normalize`) or [`Op::FLength`].
    fn length_or_normalize(&mut self, normalize: bool, dst: Reg, src: Reg, n: u8) {
        let (d, s) = (dst.idx(), src.idx());
        let regs = self.regs.as_mut_ptr();
        macro_rules! go {
            ($n:literal) => {
                // SAFETY: the verifier checked `n` and the ranges.
                unsafe {
                    match (normalize, self.state.math.flush_denormals) {
                        (true, false) => vector::normalize::<W, $n, false>(regs, d, s),
                        (true, true) => vector::normalize::<W, $n, true>(regs, d, s),
                        (false, false) => vector::length::<W, $n, false>(regs, d, s),
                        (false, true) => vector::length::<W, $n, true>(regs, d, s),
                    }
                }
            };
        }
        match n {
            2 => go!(2),
            3 => go!(3),
            _ => go!(4),
        }
    }

    /// A one-operand float built-in under a non-default [`MathMode`]:
    /// transcendental functions in the chosen precision, the others as
    /// usual; with `flush_denormals`, subnormal inputs and float results of
    /// every built-in become zero (`FrexpExp`'s integer result is kept).
    #[inline(never)]
    fn math1_mode(&mut self, func: Math1, dst: Reg, a: Reg) {
        use Math1::*;
        let mode = self.state.math;
        let transcendental = matches!(
            func,
            Sin | Cos
                | Tan
                | Asin
                | Acos
                | Atan
                | Sinh
                | Cosh
                | Tanh
                | Asinh
                | Acosh
                | Atanh
                | Exp
                | Exp2
                | Log
                | Log2
                | InverseSqrt
        );
        if transcendental {
            let flush = mode.flush_denormals;
            unf!(self, dst, a, |x| {
                let x = if flush { precision::flush(x) } else { x };
                let r = precision::math1(mode.precision, func, x);
                if flush {
                    precision::flush(r)
                } else {
                    r
                }
            });
            return;
        }
        // Exact in every precision: run the usual code, flushing around it.
        let saved = std::mem::take(&mut self.state.math);
        if mode.flush_denormals {
            let input = self.regs[a.idx()];
            self.regs[a.idx()] = input.map(|b| precision::flush(f32::from_bits(b)).to_bits());
            self.math1(func, dst, a);
            if dst != a {
                self.regs[a.idx()] = input;
            }
            // `FrexpExp` writes an `i32`: small exponents must not be
            // mistaken for subnormal floats.
            if func != FrexpExp {
                let r = self.regs[dst.idx()];
                self.regs[dst.idx()] = r.map(|b| precision::flush(f32::from_bits(b)).to_bits());
            }
        } else {
            self.math1(func, dst, a);
        }
        self.state.math = saved;
    }

    #[inline(never)]
    fn math1(&mut self, func: Math1, dst: Reg, a: Reg) {
        use Math1::*;
        if self.state.math != MathMode::default() {
            return self.math1_mode(func, dst, a);
        }
        match func {
            Sin => unf!(self, dst, a, |x| math::sin(x)),
            Cos => unf!(self, dst, a, |x| math::cos(x)),
            Tan => unf!(self, dst, a, |x| math::tan(x)),
            Asin => unf!(self, dst, a, |x| math::asin(x)),
            Acos => unf!(self, dst, a, |x| math::acos(x)),
            Atan => unf!(self, dst, a, |x| math::atan(x)),
            Sinh => unf!(self, dst, a, |x| math::sinh(x)),
            Cosh => unf!(self, dst, a, |x| math::cosh(x)),
            Tanh => unf!(self, dst, a, |x| math::tanh(x)),
            Asinh => unf!(self, dst, a, |x| math::asinh(x)),
            Acosh => unf!(self, dst, a, |x| math::acosh(x)),
            Atanh => unf!(self, dst, a, |x| math::atanh(x)),
            Exp => unf!(self, dst, a, |x| math::exp(x)),
            Exp2 => unf!(self, dst, a, |x| math::exp2(x)),
            Log => unf!(self, dst, a, |x| math::log(x)),
            Log2 => unf!(self, dst, a, |x| math::log2(x)),
            Sqrt => unf!(self, dst, a, |x| x.sqrt()),
            InverseSqrt => unf!(self, dst, a, |x| math::inverse_sqrt(x)),
            Floor => unf!(self, dst, a, |x| math::floor(x)),
            Ceil => unf!(self, dst, a, |x| math::ceil(x)),
            Round => unf!(self, dst, a, |x| math::round(x)),
            Trunc => unf!(self, dst, a, |x| math::trunc(x)),
            Fract => unf!(self, dst, a, |x| math::fract(x)),
            Sign => un!(self, dst, a, |x| {
                let v = f(x);
                if v > 0.0 {
                    1.0f32.to_bits()
                } else if v < 0.0 {
                    (-1.0f32).to_bits()
                } else if v == 0.0 {
                    x // keeps the sign of zero
                } else {
                    0
                }
            }),
            Saturate => unf!(self, dst, a, |x| if x > 0.0 { x.min(1.0) } else { 0.0 }),
            Degrees => unf!(self, dst, a, |x| x * 57.295_78),
            Radians => unf!(self, dst, a, |x| x * 0.017_453_292),
            QuantizeToF16 => unf!(self, dst, a, |x| half::f16::from_f32(x).to_f32()),
            FrexpFract => unf!(self, dst, a, |x| math::frexp(x).0),
            FrexpExp => un!(self, dst, a, |x| math::frexp(f(x)).1 as u32),
        }
    }
}

impl<const W: usize> Lanes<W> {
    /// [`Op::Deriv`]: per 2x2 quad (lanes `4q..4q + 4` = TL, TR, BL, BR),
    /// differences along `axis`, one per row/column (`fine`) or one per
    /// quad (coarse, from the top-left pixel). Every lane is written.
    #[inline(never)]
    fn deriv(&mut self, axis: DerivAxis, fine: bool, dst: Reg, a: Reg) {
        let d = quad_deriv::<W>(&self.regs[a.idx()], axis, fine);
        self.regs[dst.idx()] = d;
    }

    /// [`Op::Image`]: gather the operands of `image_ops[index]` for the
    /// whole warp into a request, hand it to the texture unit and write the
    /// results of the lanes of the exec mask.
    #[inline(never)]
    fn image(&mut self, index: u32, textures: &dyn TextureUnit) -> Result<(), TextureError> {
        let Some(&image) = self.image_ops.get(index as usize) else {
            return Err(TextureError(format!("image op {index} not declared")));
        };
        let mask = self.state.exec;
        if mask == 0 {
            return Ok(());
        }
        match image {
            ImageOp::Sample {
                texture,
                sampler,
                dst,
                results,
                coords,
                ncoords,
                array_index,
                array_index_signed,
                depth_ref,
                lod,
                offset,
            } => {
                let regs = &self.regs;
                let n = ncoords as usize;
                let comp = |first: Reg| first_slices(&regs[first.idx()..], n);
                // Implicit LOD: coarse quad differences of the coordinates.
                let mut grads = [[0u32; W]; 6];
                if let SampleLod::Implicit { .. } = lod {
                    for k in 0..n {
                        let v = &regs[coords.idx() + k];
                        grads[k] = quad_deriv::<W>(v, DerivAxis::X, false);
                        grads[3 + k] = quad_deriv::<W>(v, DerivAxis::Y, false);
                    }
                }
                let (gx, gy) = grads.split_at(3);
                let lod = match lod {
                    SampleLod::Implicit { bias } => Lod::Gradient {
                        ddx: first_slices(gx, n),
                        ddy: first_slices(gy, n),
                        bias: bias.map(|b| &regs[b.idx()][..]),
                    },
                    SampleLod::Level(r) => Lod::Level(&regs[r.idx()][..]),
                    SampleLod::Gradient { ddx, ddy } => Lod::Gradient {
                        ddx: comp(ddx),
                        ddy: comp(ddy),
                        bias: None,
                    },
                };
                let req = SampleRequest {
                    texture,
                    sampler,
                    mask,
                    coords: comp(coords),
                    array_index: array_index.map(|r| &regs[r.idx()][..]),
                    array_index_signed,
                    depth_ref: depth_ref.map(|r| &regs[r.idx()][..]),
                    lod,
                    offset,
                };
                let mut out = self.results(dst, results);
                {
                    let [a, b, c, d] = &mut out;
                    textures.sample(&req, [&mut a[..], &mut b[..], &mut c[..], &mut d[..]])?;
                }
                self.write_results(dst, results, &out, mask);
            }
            ImageOp::Load {
                texture,
                dst,
                results,
                coords,
                ncoords,
                coords_signed,
                array_index,
                level,
                sample,
            } => {
                let regs = &self.regs;
                let c = first_slices(&regs[coords.idx()..], ncoords as usize);
                let req = LoadRequest {
                    texture,
                    mask,
                    coords: c,
                    coords_signed,
                    array_index: array_index.map(|r| &regs[r.idx()][..]),
                    level: level.map(|r| &regs[r.idx()][..]),
                    sample: sample.map(|r| &regs[r.idx()][..]),
                };
                let mut out = self.results(dst, results);
                {
                    let [a, b, c, d] = &mut out;
                    textures.load(&req, [&mut a[..], &mut b[..], &mut c[..], &mut d[..]])?;
                }
                self.write_results(dst, results, &out, mask);
            }
            ImageOp::Store {
                texture,
                coords,
                ncoords,
                coords_signed,
                array_index,
                value,
            } => {
                // Helper lanes never write.
                let mask = mask & !self.state.helpers;
                if mask == 0 {
                    return Ok(());
                }
                let regs = &self.regs;
                let c = first_slices(&regs[coords.idx()..], ncoords as usize);
                let v = |k: usize| &regs[value.idx() + k][..];
                let req = StoreRequest {
                    texture,
                    mask,
                    coords: c,
                    coords_signed,
                    array_index: array_index.map(|r| &regs[r.idx()][..]),
                    value: [v(0), v(1), v(2), v(3)],
                };
                textures.store(&req)?;
            }
            ImageOp::Query {
                texture,
                dst,
                results,
                query,
            } => {
                let n = (results as usize).min(3);
                match query {
                    ImageQuery::Size { level: Some(level) } => {
                        // The level may differ per lane: one query per
                        // distinct level.
                        let levels = self.regs[level.idx()];
                        let mut seen: Vec<(u32, [u32; 3])> = Vec::new();
                        for l in (0..W).filter(|&l| mask >> l & 1 != 0) {
                            let lv = levels[l];
                            let size = match seen.iter().find(|(k, _)| *k == lv) {
                                Some(&(_, size)) => size,
                                None => {
                                    let size =
                                        textures.query(texture, Query::Size { level: lv })?;
                                    seen.push((lv, size));
                                    size
                                }
                            };
                            for (k, &v) in size.iter().enumerate().take(n) {
                                self.regs[dst.idx() + k][l] = v;
                            }
                        }
                    }
                    _ => {
                        let q = match query {
                            ImageQuery::Size { .. } => Query::Size { level: 0 },
                            ImageQuery::NumLevels => Query::NumLevels,
                            ImageQuery::NumLayers => Query::NumLayers,
                            ImageQuery::NumSamples => Query::NumSamples,
                        };
                        let value = textures.query(texture, q)?;
                        for (k, &v) in value.iter().enumerate().take(n) {
                            self.regs[dst.idx() + k] = [v; W];
                        }
                    }
                }
            }
        }
        Ok(())
    }

    /// The current values of up to four result registers from `dst`
    /// (the texture unit leaves lanes outside the mask untouched).
    fn results(&self, dst: Reg, results: u32) -> [[u32; W]; 4] {
        let mut out = [[0u32; W]; 4];
        for (k, o) in out.iter_mut().enumerate().take(results as usize) {
            *o = self.regs[dst.idx() + k];
        }
        out
    }

    /// Write `results` registers from `dst`, lanes of `mask` only.
    fn write_results(&mut self, dst: Reg, results: u32, out: &[[u32; W]; 4], mask: u64) {
        for (k, o) in out.iter().enumerate().take(results as usize) {
            let d = &mut self.regs[dst.idx() + k];
            for l in (0..W).filter(|&l| mask >> l & 1 != 0) {
                d[l] = o[l];
            }
        }
    }
}

/// The first `n` (at most 3) of `regs` as lane slices, the rest empty.
fn first_slices<const W: usize>(regs: &[[u32; W]], n: usize) -> [&[u32]; 3] {
    let mut c: [&[u32]; 3] = [&[]; 3];
    for (slot, r) in c.iter_mut().zip(regs).take(n) {
        *slot = &r[..];
    }
    c
}

/// Screen-space differences of `v` over the 2x2 quads of a warp (see
/// [`Op::Deriv`] for the formulas). Lanes past the last whole quad are 0.
fn quad_deriv<const W: usize>(v: &[u32; W], axis: DerivAxis, fine: bool) -> [u32; W] {
    let mut d = [0u32; W];
    let sub = |a: u32, b: u32| (f(a) - f(b)).to_bits();
    for q in 0..W / 4 {
        let [tl, tr, bl, br] = [v[4 * q], v[4 * q + 1], v[4 * q + 2], v[4 * q + 3]];
        let out: [u32; 4] = match (axis, fine) {
            (DerivAxis::X, true) => {
                let (top, bottom) = (sub(tr, tl), sub(br, bl));
                [top, top, bottom, bottom]
            }
            (DerivAxis::Y, true) => {
                let (left, right) = (sub(bl, tl), sub(br, tr));
                [left, right, left, right]
            }
            (DerivAxis::X, false) => [sub(tr, tl); 4],
            (DerivAxis::Y, false) => [sub(bl, tl); 4],
        };
        d[4 * q..4 * q + 4].copy_from_slice(&out);
    }
    d
}

/// WGSL `f32 -> i32`: clamp to the f32-representable range of i32, truncate.
#[inline(always)]
pub fn f32_to_i32(x: f32) -> i32 {
    if x.is_nan() {
        0
    } else {
        x.clamp(-2147483648.0, 2147483520.0) as i32
    }
}

/// WGSL `f32 -> u32`: clamp to the f32-representable range of u32, truncate.
#[inline(always)]
pub fn f32_to_u32(x: f32) -> u32 {
    if x.is_nan() {
        0
    } else {
        x.clamp(0.0, 4294967040.0) as u32
    }
}

/// WGSL `extractBits` with its clamping of `offset` and `count`.
pub fn extract_bits(e: u32, offset: u32, count: u32, signed: bool) -> u32 {
    let o = offset.min(32);
    let c = count.min(32 - o);
    if c == 0 {
        return 0;
    }
    let shifted = (e as u64) >> o;
    let field = (shifted as u32) & (((1u64 << c) - 1) as u32);
    if signed && c < 32 && (field >> (c - 1)) & 1 != 0 {
        field | !(((1u64 << c) - 1) as u32)
    } else {
        field
    }
}

/// WGSL `insertBits` with its clamping of `offset` and `count`.
pub fn insert_bits(e: u32, newbits: u32, offset: u32, count: u32) -> u32 {
    let o = offset.min(32);
    let c = count.min(32 - o);
    if c == 0 {
        return e;
    }
    let mask = ((((1u64 << c) - 1) << o) & 0xffff_ffff) as u32;
    (e & !mask) | (((newbits as u64) << o) as u32 & mask)
}

/// Apply `op` to the word and return its old value.
fn atomic(op: AtomicOp, w: &AtomicU32, v: u32) -> u32 {
    use Ordering::SeqCst;
    match op {
        AtomicOp::Load => w.load(SeqCst),
        AtomicOp::Store => {
            w.store(v, SeqCst);
            0
        }
        AtomicOp::Exchange => w.swap(v, SeqCst),
        AtomicOp::Add => w.fetch_add(v, SeqCst),
        AtomicOp::Sub => w.fetch_sub(v, SeqCst),
        AtomicOp::And => w.fetch_and(v, SeqCst),
        AtomicOp::Or => w.fetch_or(v, SeqCst),
        AtomicOp::Xor => w.fetch_xor(v, SeqCst),
        AtomicOp::SMin => w
            .fetch_update(SeqCst, SeqCst, |o| Some((o as i32).min(v as i32) as u32))
            .unwrap_or_default(),
        AtomicOp::UMin => w.fetch_min(v, SeqCst),
        AtomicOp::SMax => w
            .fetch_update(SeqCst, SeqCst, |o| Some((o as i32).max(v as i32) as u32))
            .unwrap_or_default(),
        AtomicOp::UMax => w.fetch_max(v, SeqCst),
    }
}

/// WGSL's `floor(0.5 + scale * clamp(x, lo, 1))`, as the packing builtins
/// define their rounding.
#[inline(always)]
fn quantize(x: f32, lo: f32, scale: f32) -> i32 {
    // max/min rather than clamp: NaN becomes `lo` first, then 0 below.
    let c = if x.is_nan() { 0.0 } else { x.max(lo).min(1.0) };
    let v = math::floor(0.5 + scale * c);
    // SAFETY: `v` is finite and within [-32767, 65535] (`c` is in [-1, 1]
    // and `scale` at most 65535), so the conversion is exact and in range;
    // the plain `as` cast's saturation checks kept the lane loop scalar.
    unsafe { v.to_int_unchecked::<i32>() }
}

/// The packing builtins over `func.components()` values of `v`.
#[inline]
pub fn pack(func: Pack, v: [u32; 4]) -> u32 {
    let fl = |i: usize| f32::from_bits(v[i]);
    let mut out = 0u32;
    match func {
        Pack::Snorm4x8 | Pack::Unorm4x8 => {
            let (lo, scale) = if func == Pack::Snorm4x8 {
                (-1.0, 127.0)
            } else {
                (0.0, 255.0)
            };
            for i in 0..4 {
                out |= (quantize(fl(i), lo, scale) as u32 & 0xff) << (8 * i);
            }
        }
        Pack::Snorm2x16 | Pack::Unorm2x16 => {
            let (lo, scale) = if func == Pack::Snorm2x16 {
                (-1.0, 32767.0)
            } else {
                (0.0, 65535.0)
            };
            for i in 0..2 {
                out |= (quantize(fl(i), lo, scale) as u32 & 0xffff) << (16 * i);
            }
        }
        Pack::Float2x16 => {
            for i in 0..2 {
                out |= (half::f16::from_f32(fl(i)).to_bits() as u32) << (16 * i);
            }
        }
        Pack::I4x8 | Pack::U4x8 | Pack::I4x8Clamp | Pack::U4x8Clamp => {
            for (i, &x) in v.iter().enumerate() {
                let byte = match func {
                    Pack::I4x8Clamp => (x as i32).clamp(-128, 127) as u32,
                    Pack::U4x8Clamp => x.min(255),
                    _ => x,
                };
                out |= (byte & 0xff) << (8 * i);
            }
        }
    }
    out
}

/// The unpacking builtins: the inverse of [`pack`].
pub fn unpack(func: Pack, bits: u32) -> [u32; 4] {
    let byte = |i: usize| (bits >> (8 * i)) & 0xff;
    let half16 = |i: usize| (bits >> (16 * i)) & 0xffff;
    let mut out = [0u32; 4];
    for (i, o) in out.iter_mut().enumerate().take(func.components() as usize) {
        *o = match func {
            Pack::Snorm4x8 => ((byte(i) as u8 as i8 as f32) / 127.0).max(-1.0).to_bits(),
            Pack::Unorm4x8 => (byte(i) as f32 / 255.0).to_bits(),
            Pack::Snorm2x16 => ((half16(i) as u16 as i16 as f32) / 32767.0)
                .max(-1.0)
                .to_bits(),
            Pack::Unorm2x16 => (half16(i) as f32 / 65535.0).to_bits(),
            Pack::Float2x16 => half::f16::from_bits(half16(i) as u16).to_f32().to_bits(),
            Pack::I4x8 | Pack::I4x8Clamp => byte(i) as u8 as i8 as i32 as u32,
            Pack::U4x8 | Pack::U4x8Clamp => byte(i),
        };
    }
    out
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::bytecode::{DebugInfo, FunctionInfo, MemoryKind, MemorySlot, SourceLoc, Stage};

    /// A compute program over `code` (an `End` is appended) with `num_regs`
    /// registers and the given constants.
    fn program(mut code: Vec<Op>, num_regs: u32, constants: Vec<(Reg, u32)>) -> Program {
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
            },
        }
    }

    /// Run `p` on every width with lane `l`'s register `r0` set to `inputs[l]`
    /// (lanes past the inputs are inactive); returns register `out` per lane,
    /// checking that every width agrees with the one-lane reference.
    /// `f(x)` for each input under `mode`, on one warp of 8.
    fn run_mode(p: &Program, inputs: &[f32], mode: MathMode) -> Vec<f32> {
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

    #[test]
    fn math_modes_change_only_what_they_say() {
        use crate::precision::{self, Precision};
        let sin = program(
            vec![Op::Math1 {
                f: Math1::Sin,
                dst: Reg(1),
                a: Reg(0),
            }],
            2,
            vec![],
        );
        let xs = [0.1f32, 1.0, 1.5, -2.5, 3.0];
        let mode = |precision, flush_denormals| MathMode {
            precision,
            flush_denormals,
        };
        let spec = run_mode(&sin, &xs, MathMode::default());
        let fast = run_mode(&sin, &xs, mode(Precision::Fast, false));
        let exact = run_mode(&sin, &xs, mode(Precision::Exact, false));
        for (i, &x) in xs.iter().enumerate() {
            assert_eq!(spec[i], math::sin(x));
            assert_eq!(fast[i], precision::fast_sin(x));
            assert_eq!(exact[i], (x as f64).sin() as f32);
        }
        assert_ne!(spec, fast);
        // Flushing: a subnormal input of floor, and sin of a subnormal.
        let tiny = f32::from_bits(5);
        let floor = program(
            vec![Op::Math1 {
                f: Math1::Floor,
                dst: Reg(1),
                a: Reg(0),
            }],
            2,
            vec![],
        );
        let out = run_mode(&floor, &[-tiny, 2.5], mode(Precision::Spec, true));
        assert_eq!((out[0].to_bits(), out[1]), (0x8000_0000, 2.0));
        assert_eq!(run_mode(&floor, &[-tiny], MathMode::default())[0], -1.0);
        assert_eq!(run_mode(&sin, &[tiny], mode(Precision::Spec, true))[0], 0.0);
        assert_eq!(run_mode(&sin, &[tiny], MathMode::default())[0], tiny);
        // pow under the fast mode.
        let pow = program(
            vec![Op::Math2 {
                f: Math2::Pow,
                dst: Reg(1),
                a: Reg(0),
                b: Reg(2),
            }],
            3,
            vec![(Reg(2), 3.0f32.to_bits())],
        );
        // frexp's exponent is an integer: flushing leaves it alone (bits 1
        // would otherwise read as a subnormal float).
        let exp = program(
            vec![Op::Math1 {
                f: Math1::FrexpExp,
                dst: Reg(1),
                a: Reg(0),
            }],
            2,
            vec![],
        );
        let out = run_mode(&exp, &[1.0, 3.75, 0.25, tiny], mode(Precision::Spec, true));
        let got: Vec<i32> = out.iter().map(|x| x.to_bits() as i32).collect();
        assert_eq!(got, [1, 2, -1, 0]);
        let fast = run_mode(&pow, &[3.0], mode(Precision::Fast, false))[0];
        assert!((fast - 27.0).abs() < 0.5 && fast != 27.0, "{fast}");
        assert_eq!(
            run_mode(&pow, &[3.0], mode(Precision::Exact, false))[0],
            27.0
        );
    }

    fn run_all(p: &Program, inputs: &[u32], out: Reg, mem: &mut Vec<u8>) -> (Vec<u32>, Stats) {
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

    const EDGE: [u32; 10] = [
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

    #[test]
    fn integer_ops_follow_wgsl() {
        // r0 = a (per lane), r1 = b (constant per program), r2 = result.
        type Case = (fn(Reg, Reg, Reg) -> Op, fn(u32, u32) -> u32);
        let cases: Vec<Case> = vec![
            (
                |d, a, b| Op::IAdd { dst: d, a, b },
                |x, y| x.wrapping_add(y),
            ),
            (
                |d, a, b| Op::ISub { dst: d, a, b },
                |x, y| x.wrapping_sub(y),
            ),
            (
                |d, a, b| Op::IMul { dst: d, a, b },
                |x, y| x.wrapping_mul(y),
            ),
            (
                |d, a, b| Op::SDiv { dst: d, a, b },
                |x, y| {
                    let (x, y) = (x as i32, y as i32);
                    if y == 0 || (x == i32::MIN && y == -1) {
                        x as u32
                    } else {
                        (x / y) as u32
                    }
                },
            ),
            (
                |d, a, b| Op::SRem { dst: d, a, b },
                |x, y| {
                    let (x, y) = (x as i32, y as i32);
                    if y == 0 || (x == i32::MIN && y == -1) {
                        0
                    } else {
                        (x % y) as u32
                    }
                },
            ),
            (
                |d, a, b| Op::UDiv { dst: d, a, b },
                |x, y| x.checked_div(y).unwrap_or(x),
            ),
            (
                |d, a, b| Op::URem { dst: d, a, b },
                |x, y| if y == 0 { 0 } else { x % y },
            ),
            (|d, a, b| Op::Shl { dst: d, a, b }, |x, y| x << (y % 32)),
            (|d, a, b| Op::ShrU { dst: d, a, b }, |x, y| x >> (y % 32)),
            (
                |d, a, b| Op::ShrS { dst: d, a, b },
                |x, y| ((x as i32) >> (y % 32)) as u32,
            ),
            (
                |d, a, b| Op::SMin { dst: d, a, b },
                |x, y| (x as i32).min(y as i32) as u32,
            ),
            (|d, a, b| Op::UMax { dst: d, a, b }, |x, y| x.max(y)),
            (
                |d, a, b| Op::SLt { dst: d, a, b },
                |x, y| ((x as i32) < (y as i32)) as u32,
            ),
            (|d, a, b| Op::ULe { dst: d, a, b }, |x, y| (x <= y) as u32),
        ];
        for (make, reference) in cases {
            for &b in &EDGE {
                let p = program(vec![make(Reg(2), Reg(0), Reg(1))], 3, vec![(Reg(1), b)]);
                let (got, _) = run_all(&p, &EDGE, Reg(2), &mut vec![]);
                let want: Vec<u32> = EDGE.iter().map(|&a| reference(a, b)).collect();
                assert_eq!(
                    got,
                    want,
                    "{:?} with b = {b:#x}",
                    make(Reg(2), Reg(0), Reg(1))
                );
            }
        }
    }

    #[test]
    fn float_to_int_conversion_clamps() {
        let inputs: Vec<u32> = [
            1e20f32,
            -1e20,
            -1.0,
            3.9,
            -3.9,
            f32::NAN,
            f32::INFINITY,
            2147483520.0,
        ]
        .iter()
        .map(|x| x.to_bits())
        .collect();
        let p = program(
            vec![Op::F2S {
                dst: Reg(1),
                a: Reg(0),
            }],
            2,
            vec![],
        );
        let (got, _) = run_all(&p, &inputs, Reg(1), &mut vec![]);
        let got: Vec<i32> = got.iter().map(|&x| x as i32).collect();
        assert_eq!(
            got,
            [2147483520, i32::MIN, -1, 3, -3, 0, 2147483520, 2147483520]
        );
        let p = program(
            vec![Op::F2U {
                dst: Reg(1),
                a: Reg(0),
            }],
            2,
            vec![],
        );
        let (got, _) = run_all(&p, &inputs, Reg(1), &mut vec![]);
        assert_eq!(got, [4294967040, 0, 0, 3, 0, 0, 4294967040, 2147483520]);
    }

    /// Each `Math1`/`Math2` function is wired to the right implementation:
    /// checked against `f64` references on a few in-domain inputs.
    #[test]
    fn math_functions_are_wired_to_their_formulas() {
        let xs = [0.3f32, 0.7, -0.4, 0.95, -0.05];
        type R = fn(f64) -> f64;
        let cases: [(Math1, R); 27] = [
            (Math1::Sin, f64::sin),
            (Math1::Cos, f64::cos),
            (Math1::Tan, f64::tan),
            (Math1::Asin, f64::asin),
            (Math1::Acos, f64::acos),
            (Math1::Atan, f64::atan),
            (Math1::Sinh, f64::sinh),
            (Math1::Cosh, f64::cosh),
            (Math1::Tanh, f64::tanh),
            (Math1::Asinh, f64::asinh),
            (Math1::Acosh, |x| (x + 1.5).acosh()),
            (Math1::Atanh, f64::atanh),
            (Math1::Exp, f64::exp),
            (Math1::Exp2, f64::exp2),
            (Math1::Log, |x| x.abs().ln()),
            (Math1::Log2, |x| x.abs().log2()),
            (Math1::Sqrt, |x| x.abs().sqrt()),
            (Math1::InverseSqrt, |x| 1.0 / x.abs().sqrt()),
            (Math1::Floor, f64::floor),
            (Math1::Ceil, f64::ceil),
            (Math1::Round, f64::round_ties_even),
            (Math1::Trunc, f64::trunc),
            (Math1::Fract, |x| x - x.floor()),
            (Math1::Sign, f64::signum),
            (Math1::Saturate, |x| x.clamp(0.0, 1.0)),
            (Math1::Degrees, f64::to_degrees),
            (Math1::Radians, f64::to_radians),
        ];
        for (func, reference) in cases {
            // Shift or fold inputs into the function's domain where needed.
            let input = |x: f32| match func {
                Math1::Acosh => x + 1.5,
                Math1::Log | Math1::Log2 | Math1::Sqrt | Math1::InverseSqrt => x.abs(),
                _ => x,
            };
            let inputs: Vec<u32> = xs.iter().map(|&x| input(x).to_bits()).collect();
            let p = program(
                vec![Op::Math1 {
                    f: func,
                    dst: Reg(1),
                    a: Reg(0),
                }],
                2,
                vec![],
            );
            let (got, _) = run_all(&p, &inputs, Reg(1), &mut vec![]);
            for (&x, g) in xs.iter().zip(got) {
                let want = reference(x as f64);
                let g = f32::from_bits(g) as f64;
                assert!(
                    (g - want).abs() <= 1e-5 * want.abs().max(1.0),
                    "{func:?}({x}) = {g}, want {want}"
                );
            }
        }
        let p = program(
            vec![Op::Math2 {
                f: Math2::Atan2,
                dst: Reg(2),
                a: Reg(0),
                b: Reg(1),
            }],
            3,
            vec![(Reg(1), 2.0f32.to_bits())],
        );
        let (got, _) = run_all(&p, &[1.0f32.to_bits()], Reg(2), &mut vec![]);
        assert!((f32::from_bits(got[0]) as f64 - 0.5f64.atan()).abs() < 1e-6);
        let p = program(
            vec![Op::Math2 {
                f: Math2::Step,
                dst: Reg(2),
                a: Reg(1),
                b: Reg(0),
            }],
            3,
            vec![(Reg(1), 0.5f32.to_bits())],
        );
        let (got, _) = run_all(
            &p,
            &[0.4f32.to_bits(), 0.5f32.to_bits()],
            Reg(2),
            &mut vec![],
        );
        assert_eq!(got, [0.0f32.to_bits(), 1.0f32.to_bits()]);
        let p = program(
            vec![Op::Math2 {
                f: Math2::Ldexp,
                dst: Reg(2),
                a: Reg(0),
                b: Reg(1),
            }],
            3,
            vec![(Reg(1), -3i32 as u32)],
        );
        let (got, _) = run_all(&p, &[12.0f32.to_bits()], Reg(2), &mut vec![]);
        assert_eq!(f32::from_bits(got[0]), 1.5);
        let p = program(
            vec![Op::Math2 {
                f: Math2::Pow,
                dst: Reg(2),
                a: Reg(0),
                b: Reg(1),
            }],
            3,
            vec![(Reg(1), 3.0f32.to_bits())],
        );
        let (got, _) = run_all(&p, &[2.0f32.to_bits()], Reg(2), &mut vec![]);
        assert!((f32::from_bits(got[0]) - 8.0).abs() < 1e-5);
        for (func, x, want) in [
            (Math1::FrexpFract, 12.0f32, 0.75f32.to_bits()),
            (Math1::FrexpExp, 12.0, 4),
            (Math1::QuantizeToF16, 1.0 + 1e-4, 1.0f32.to_bits()),
        ] {
            let p = program(
                vec![Op::Math1 {
                    f: func,
                    dst: Reg(1),
                    a: Reg(0),
                }],
                2,
                vec![],
            );
            assert_eq!(
                run_all(&p, &[x.to_bits()], Reg(1), &mut vec![]).0,
                [want],
                "{func:?}"
            );
        }
    }

    /// `FMulAdd` rounds twice, exactly like `FMul` then `FAdd` (unlike `Fma`).
    #[test]
    fn fmul_add_rounds_twice() {
        let a = 1.0f32 + f32::EPSILON; // (1 + 2^-23)^2 = 1 + 2^-22 + 2^-46
        let c = -(1.0f32 + 2.0 * f32::EPSILON);
        let consts = vec![(Reg(1), a.to_bits()), (Reg(2), c.to_bits())];
        let fused = program(
            vec![Op::FMulAdd {
                dst: Reg(3),
                a: Reg(0),
                b: Reg(1),
                c: Reg(2),
            }],
            4,
            consts.clone(),
        );
        let pair = program(
            vec![
                Op::FMul {
                    dst: Reg(4),
                    a: Reg(0),
                    b: Reg(1),
                },
                Op::FAdd {
                    dst: Reg(3),
                    a: Reg(4),
                    b: Reg(2),
                },
            ],
            5,
            consts.clone(),
        );
        let fma = program(
            vec![Op::Fma {
                dst: Reg(3),
                a: Reg(0),
                b: Reg(1),
                c: Reg(2),
            }],
            4,
            consts,
        );
        let x = [a.to_bits()];
        let got = run_all(&fused, &x, Reg(3), &mut vec![]).0;
        assert_eq!(got, run_all(&pair, &x, Reg(3), &mut vec![]).0);
        assert_eq!(f32::from_bits(got[0]), 0.0);
        assert_eq!(
            f32::from_bits(run_all(&fma, &x, Reg(3), &mut vec![]).0[0]),
            2f32.powi(-46)
        );
    }

    #[test]
    fn float_arithmetic_is_ieee() {
        let a = [1.5f32, -0.0, f32::INFINITY, 1e-45, 3.0];
        let b = [2.25f32, 0.0, f32::INFINITY, 2.0, 0.0];
        for (op, reference) in [
            (
                Op::FAdd {
                    dst: Reg(2),
                    a: Reg(0),
                    b: Reg(1),
                },
                (|x: f32, y: f32| x + y) as fn(f32, f32) -> f32,
            ),
            (
                Op::FSub {
                    dst: Reg(2),
                    a: Reg(0),
                    b: Reg(1),
                },
                |x, y| x - y,
            ),
            (
                Op::FMul {
                    dst: Reg(2),
                    a: Reg(0),
                    b: Reg(1),
                },
                |x, y| x * y,
            ),
            (
                Op::FDiv {
                    dst: Reg(2),
                    a: Reg(0),
                    b: Reg(1),
                },
                |x, y| x / y,
            ),
            (
                Op::FRem {
                    dst: Reg(2),
                    a: Reg(0),
                    b: Reg(1),
                },
                |x, y| x - y * (x / y).trunc(),
            ),
            (
                Op::FMin {
                    dst: Reg(2),
                    a: Reg(0),
                    b: Reg(1),
                },
                f32::min,
            ),
            (
                Op::FMax {
                    dst: Reg(2),
                    a: Reg(0),
                    b: Reg(1),
                },
                f32::max,
            ),
        ] {
            for (&x, &y) in a.iter().zip(&b) {
                let p = program(vec![op], 3, vec![(Reg(1), y.to_bits())]);
                let got = run_all(&p, &[x.to_bits()], Reg(2), &mut vec![]).0[0];
                let want = reference(x, y);
                assert!(
                    got == want.to_bits() || (want.is_nan() && f32::from_bits(got).is_nan()),
                    "{op:?} {x} {y}"
                );
            }
        }
        let p = program(
            vec![
                Op::FNe {
                    dst: Reg(2),
                    a: Reg(0),
                    b: Reg(1),
                },
                Op::FLt {
                    dst: Reg(3),
                    a: Reg(0),
                    b: Reg(1),
                },
            ],
            4,
            vec![(Reg(1), f32::NAN.to_bits())],
        );
        let mut warp = Warp::new(&p, 1).unwrap();
        warp.start(1);
        warp.reg_mut(Reg(0))[0] = 1.0f32.to_bits();
        warp.run(&p, &[&[]], &ExecOptions::default()).unwrap();
        assert_eq!(
            (warp.reg(Reg(2))[0], warp.reg(Reg(3))[0]),
            (1, 0),
            "NaN: != is true, < is false"
        );
    }

    #[test]
    fn bit_functions() {
        assert_eq!(extract_bits(0xf0, 4, 4, false), 0xf);
        assert_eq!(extract_bits(0xf0, 4, 4, true), 0xffff_ffff);
        assert_eq!(extract_bits(0x8000_0000, 0, 32, true), 0x8000_0000);
        assert_eq!(extract_bits(0xabcd, 40, 4, false), 0);
        assert_eq!(extract_bits(0xabcd, 30, 10, false), 0);
        assert_eq!(insert_bits(0xffff_ffff, 0, 8, 8), 0xffff_00ff);
        assert_eq!(insert_bits(0, 0xffff_ffff, 0, 32), 0xffff_ffff);
        assert_eq!(insert_bits(0x1234, 0xf, 32, 4), 0x1234);
        let fl = |x: u32| {
            let p = program(
                vec![Op::Bits {
                    f: Bits1::FirstLeadingBitS,
                    dst: Reg(1),
                    a: Reg(0),
                }],
                2,
                vec![],
            );
            run_all(&p, &[x], Reg(1), &mut vec![]).0[0]
        };
        assert_eq!(fl(0), !0);
        assert_eq!(fl(!0), !0);
        assert_eq!(fl(1), 0);
        assert_eq!(fl(0x8000_0000), 30);
        assert_eq!(fl(0x7fff_ffff), 30);
    }

    #[test]
    fn packing_round_trips() {
        let v = [0.5f32, -1.0, 1.0, 0.25].map(f32::to_bits);
        let packed = pack(Pack::Snorm4x8, v);
        assert_eq!(packed & 0xff, 64); // floor(0.5 + 127 * 0.5) = 64
        assert_eq!((packed >> 8) & 0xff, 0x81); // -127
        let back = unpack(Pack::Snorm4x8, packed).map(f32::from_bits);
        assert_eq!(back[1], -1.0);
        assert_eq!(back[2], 1.0);
        let u = pack(Pack::Unorm4x8, [1.0f32, 0.0, 2.0, -1.0].map(f32::to_bits));
        assert_eq!(u, 0x00ff_00ff); // 2.0 clamps to 1.0, -1.0 to 0.0
        let h = pack(Pack::Float2x16, [1.0f32, -2.0, 0.0, 0.0].map(f32::to_bits));
        assert_eq!(h, 0xc000_3c00);
        assert_eq!(unpack(Pack::Float2x16, h)[1], (-2.0f32).to_bits());
        assert_eq!(
            pack(Pack::I4x8Clamp, [300, -300i32 as u32, 5, -5i32 as u32]),
            0xfb05_807f
        );
        assert_eq!(unpack(Pack::I4x8, 0xfb05_807f)[3], -5i32 as u32);
    }

    /// The vectorised colour packing agrees with the reference `pack`.
    #[test]
    fn pack_op_matches_reference() {
        let values = [
            0.0f32,
            1.0,
            -1.0,
            0.5,
            0.499,
            0.25,
            2.0,
            f32::NAN,
            -0.7,
            0.998,
        ];
        for func in [
            Pack::Unorm4x8,
            Pack::Snorm4x8,
            Pack::Unorm2x16,
            Pack::Float2x16,
        ] {
            let code = vec![Op::Pack {
                f: func,
                dst: Reg(5),
                src: Reg(1),
            }];
            for (i, &x) in values.iter().enumerate() {
                let v = [
                    x,
                    values[(i + 1) % 10],
                    values[(i + 3) % 10],
                    values[(i + 7) % 10],
                ];
                let consts = (0..4)
                    .map(|k| (Reg(1 + k), v[k as usize].to_bits()))
                    .collect();
                let p = program(code.clone(), 6, consts);
                let got = run_all(&p, &[0, 0, 0], Reg(5), &mut vec![]).0;
                assert_eq!(got, [pack(func, v.map(f32::to_bits)); 3], "{func:?} {v:?}");
            }
        }
    }

    /// The scale of `length`/`normalize`: a power of two bringing the
    /// largest magnitude near 1, never overflowing or underflowing.
    #[test]
    fn length_scale_brings_the_largest_component_near_one() {
        let cases: [([f32; 3], f32); 7] = [
            ([1.0, -0.5, 0.25], 1.0),
            ([3e30, 1.0, -4e35], 2f32.powi(-118)),
            ([0.0, 0.0, 0.0], 2f32.powi(127)),
            ([1e-40, 0.0, -1e-42], 2f32.powi(127)),
            ([f32::MAX, 1.0, 1.0], 2f32.powi(-126)),
            ([1.0, f32::INFINITY, 1.0], 2f32.powi(-126)),
            ([f32::NAN, 1.0, 1.0], 2f32.powi(-126)),
        ];
        let code = vec![Op::LengthScale {
            dst: Reg(5),
            src: Reg(1),
            n: 3,
        }];
        for (v, want) in cases {
            let consts = (0..3)
                .map(|k| (Reg(1 + k), v[k as usize].to_bits()))
                .collect();
            let p = program(code.clone(), 6, consts);
            let got = run_all(&p, &[0], Reg(5), &mut vec![]).0;
            assert_eq!(f32::from_bits(got[0]), want, "{v:?}");
            let m = v.iter().fold(0f32, |m, c| m.max(c.abs()));
            if m.is_normal() && m < 2f32.powi(126) && !v.iter().any(|c| c.is_nan()) {
                assert!((1.0..2.0).contains(&(m * want)), "{v:?}");
            }
        }
    }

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
    fn memory_is_robust_and_atomics_run_in_lane_order() {
        let (addr, four, v, old) = (Reg(1), Reg(2), Reg(3), Reg(4));
        let code = vec![
            Op::IMul {
                dst: addr,
                a: Reg(0),
                b: four,
            },
            // Each lane stores its index at word r0; out-of-range lanes skip.
            Op::Store {
                mem: Mem(0),
                addr,
                offset: 0,
                src: Reg(0),
            },
            Op::Load {
                dst: v,
                mem: Mem(0),
                addr,
                offset: 0,
            },
            // Every lane adds 1 to word 0 and sees the count before it.
            Op::Atomic {
                op: AtomicOp::Add,
                dst: old,
                mem: Mem(0),
                addr: Reg(5),
                offset: 0,
                value: Reg(6),
            },
            Op::IAdd {
                dst: v,
                a: v,
                b: old,
            },
        ];
        let p = program(code, 7, vec![(four, 4), (Reg(5), 0), (Reg(6), 1)]);
        let mut mem = vec![0u8; 16];
        let inputs: Vec<u32> = (0..6).collect();
        let (got, _) = run_all(&p, &inputs, v, &mut mem);
        // Lanes 4 and 5 are out of bounds: their store is skipped and load reads 0.
        assert_eq!(got, [0, 1 + 1, 2 + 2, 3 + 3, 4, 5]);
        let words: Vec<u32> = mem
            .chunks(4)
            .map(|c| u32::from_le_bytes(c.try_into().unwrap()))
            .collect();
        assert_eq!(words, [6, 1, 2, 3]);
    }

    #[test]
    fn dynamic_register_indexing_clamps() {
        // r2..r6 = [10, 11, 12, 13]; out = reg[2 + min(r0, 3)]; then store 99 at r0.
        let (out, v) = (Reg(6), Reg(7));
        let code = vec![
            Op::LoadIdx {
                dst: out,
                base: Reg(2),
                index: Reg(0),
                stride: 1,
                len: 4,
            },
            Op::StoreIdx {
                base: Reg(2),
                index: Reg(0),
                stride: 1,
                len: 4,
                src: v,
            },
            Op::LoadIdx {
                dst: Reg(1),
                base: Reg(2),
                index: Reg(0),
                stride: 1,
                len: 4,
            },
            Op::IAdd {
                dst: out,
                a: out,
                b: Reg(1),
            },
        ];
        let consts = vec![
            (Reg(2), 10),
            (Reg(3), 11),
            (Reg(4), 12),
            (Reg(5), 13),
            (v, 99),
        ];
        let p = program(code, 8, consts);
        let (got, _) = run_all(&p, &[0, 2, 3, 7, 1_000_000], out, &mut vec![]);
        assert_eq!(got, [109, 111, 112, 112, 112]);
    }

    // ---- quads, helper lanes and textures ----------------------------------

    use crate::bytecode::DerivAxis;
    use crate::texture::{ImageClass, ImageDim, SamplerSlot, TextureSlot};
    use std::sync::Mutex;

    fn fl(x: f32) -> u32 {
        x.to_bits()
    }

    /// `program(..)` as a fragment program with derivatives.
    fn quad_program(code: Vec<Op>, num_regs: u32, constants: Vec<(Reg, u32)>) -> Program {
        let mut p = program(code, num_regs, constants);
        p.stage = Stage::Fragment;
        p.uses_derivatives = true;
        p
    }

    #[test]
    fn derivatives_per_quad_fine_and_coarse() {
        let v = Reg(0);
        let code = vec![
            Op::Deriv {
                axis: DerivAxis::X,
                fine: true,
                dst: Reg(1),
                a: v,
            },
            Op::Deriv {
                axis: DerivAxis::X,
                fine: false,
                dst: Reg(2),
                a: v,
            },
            Op::Deriv {
                axis: DerivAxis::Y,
                fine: true,
                dst: Reg(3),
                a: v,
            },
            Op::Deriv {
                axis: DerivAxis::Y,
                fine: false,
                dst: Reg(4),
                a: v,
            },
        ];
        let p = quad_program(code, 5, vec![]);
        // Quad 0 (TL, TR, BL, BR) = 1, 3, 7, 12; quad 1 = 0, -2, 5, 5.5.
        let values = [1.0, 3.0, 7.0, 12.0, 0.0, -2.0, 5.0, 5.5];
        for width in [8, 16, 64] {
            let mut warp = Warp::new(&p, width).unwrap();
            // Quad 0: only TL covered, the rest helpers; quad 1: TL and TR
            // covered, the bottom row helpers; other quads idle.
            warp.start_with_helpers(0b0011_0001, 0b1100_1110);
            for (l, &x) in values.iter().enumerate() {
                warp.reg_mut(v)[l] = fl(x);
            }
            warp.run(&p, &[&[]], &ExecOptions::default()).unwrap();
            let got = |r: Reg| -> Vec<f32> {
                warp.reg(r)[..8]
                    .iter()
                    .map(|&b| f32::from_bits(b))
                    .collect()
            };
            assert_eq!(got(Reg(1)), [2.0, 2.0, 5.0, 5.0, -2.0, -2.0, 0.5, 0.5]);
            assert_eq!(got(Reg(2)), [2.0, 2.0, 2.0, 2.0, -2.0, -2.0, -2.0, -2.0]);
            assert_eq!(got(Reg(3)), [6.0, 9.0, 6.0, 9.0, 5.0, 7.5, 5.0, 7.5]);
            assert_eq!(got(Reg(4)), [6.0, 6.0, 6.0, 6.0, 5.0, 5.0, 5.0, 5.0]);
            assert_eq!(warp.helpers(), 0b1100_1110);
        }
    }

    #[test]
    fn derivative_programs_need_four_lanes() {
        let p = quad_program(vec![], 1, vec![]);
        for width in [1, 2] {
            let Err(trap) = Warp::new(&p, width) else {
                panic!("width {width} accepted")
            };
            assert_eq!(trap.kind, TrapKind::WarpTooNarrow { width });
            assert!(trap.to_string().contains("at least 4 lanes"), "{trap}");
        }
        assert!(Warp::new(&p, 4).is_ok());
        // A derivative in a program that does not declare them is invalid.
        let mut q = quad_program(
            vec![Op::Deriv {
                axis: DerivAxis::X,
                fine: false,
                dst: Reg(0),
                a: Reg(0),
            }],
            1,
            vec![],
        );
        q.uses_derivatives = false;
        assert!(q.verify().is_err());
    }

    #[test]
    fn helper_lanes_never_write_memory() {
        let (addr, four, one, old, swapped) = (Reg(1), Reg(2), Reg(3), Reg(4), Reg(5));
        let code = vec![
            Op::IMul {
                dst: addr,
                a: Reg(0),
                b: four,
            },
            Op::Store {
                mem: Mem(0),
                addr,
                offset: 0,
                src: Reg(6),
            },
            Op::Atomic {
                op: AtomicOp::Add,
                dst: old,
                mem: Mem(0),
                addr,
                offset: 16,
                value: one,
            },
            Op::AtomicCmpXchg {
                dst: swapped,
                mem: Mem(0),
                addr,
                offset: 32,
                cmp: Reg(0),
                value: one,
            },
        ];
        let p = program(code, 7, vec![(four, 4), (one, 1)]);
        let words = words_from_bytes(&[0u8; 48]);
        words[4].store(7, Ordering::Relaxed);
        words[5].store(7, Ordering::Relaxed);
        // Each lane's cmpxchg compares against its own lane index: matches.
        words[8].store(0, Ordering::Relaxed);
        words[9].store(1, Ordering::Relaxed);
        let mut warp = Warp::new(&p, 4).unwrap();
        warp.start_with_helpers(0b0101, 0b1010);
        for l in 0..4 {
            warp.reg_mut(Reg(0))[l] = l as u32;
            warp.reg_mut(Reg(6))[l] = 10 + l as u32;
        }
        warp.run(&p, &[&words], &ExecOptions::default()).unwrap();
        let w: Vec<u32> = words.iter().map(|w| w.load(Ordering::Relaxed)).collect();
        // Lanes 0 and 2 (active) stored 10 and 12; helpers 1 and 3 did not.
        assert_eq!(&w[..4], [10, 0, 12, 0]);
        // Atomics: active lane 0 added 1 to word 4; helper lane 1 left word 5.
        assert_eq!(&w[4..6], [8, 7]);
        assert_eq!(warp.reg(old)[..2], [7, 0]);
        // cmpxchg: lane 0 swapped (0 == 0); helper lane 1 did not.
        assert_eq!(&w[8..10], [1, 1]);
        assert_eq!(warp.reg(swapped)[..2], [0, 0]);
        assert_eq!(warp.reg(swapped.offset(1))[..2], [1, 0]);
        assert_eq!(warp.exec_mask(), 0b1111);
        assert_eq!(warp.discarded(), 0);
    }

    /// `if (lane is odd) { discard } out[lane] = dpdxFine(v)`.
    fn discard_then_derivative(uses_derivatives: bool) -> Program {
        let (odd, one, four, d, addr) = (Reg(2), Reg(3), Reg(4), Reg(5), Reg(6));
        let lane = Reg(1);
        let mut code = vec![
            Op::And {
                dst: odd,
                a: lane,
                b: one,
            },
            Op::If {
                cond: odd,
                else_pc: 3,
            },
            Op::Kill { skip: 3 },
            Op::EndIf,
            Op::IMul {
                dst: addr,
                a: lane,
                b: four,
            },
        ];
        if uses_derivatives {
            code.push(Op::Deriv {
                axis: DerivAxis::X,
                fine: true,
                dst: d,
                a: Reg(0),
            });
        } else {
            code.push(Op::Mov {
                dst: d,
                src: Reg(0),
            });
        }
        code.push(Op::Store {
            mem: Mem(0),
            addr,
            offset: 0,
            src: d,
        });
        let mut p = quad_program(code, 7, vec![(one, 1), (four, 4)]);
        p.uses_derivatives = uses_derivatives;
        p
    }

    #[test]
    fn discard_demotes_to_helper_in_derivative_programs() {
        let p = discard_then_derivative(true);
        let words = words_from_bytes(&[0u8; 32]);
        let mut warp = Warp::new(&p, 8).unwrap();
        warp.start(0xff);
        for l in 0..8 {
            warp.reg_mut(Reg(0))[l] = fl((l * l) as f32);
            warp.reg_mut(Reg(1))[l] = l as u32;
        }
        warp.run(&p, &[&words], &ExecOptions::default()).unwrap();
        let w: Vec<f32> = words
            .iter()
            .map(|w| f32::from_bits(w.load(Ordering::Relaxed)))
            .collect();
        // v = l*l: quad 0 = 0, 1, 4, 9 -> top row 1, bottom row 5; quad 1 =
        // 16, 25, 36, 49 -> 9 and 13. The odd lanes were discarded: they kept
        // executing (their values feed the differences) but did not store.
        assert_eq!(w, [1.0, 0.0, 5.0, 0.0, 9.0, 0.0, 13.0, 0.0]);
        assert_eq!(warp.discarded(), 0xaa);
        assert_eq!(warp.helpers(), 0xaa);
        assert_eq!(warp.exec_mask(), 0xff);

        // Without derivatives, discard removes the lanes from exec.
        let p = discard_then_derivative(false);
        let words = words_from_bytes(&[0u8; 32]);
        let mut warp = Warp::new(&p, 8).unwrap();
        warp.start(0xff);
        for l in 0..8 {
            warp.reg_mut(Reg(0))[l] = 100 + l as u32;
            warp.reg_mut(Reg(1))[l] = l as u32;
        }
        warp.run(&p, &[&words], &ExecOptions::default()).unwrap();
        let w: Vec<u32> = words.iter().map(|w| w.load(Ordering::Relaxed)).collect();
        assert_eq!(w, [100, 0, 102, 0, 104, 0, 106, 0]);
        assert_eq!(warp.discarded(), 0xaa);
        assert_eq!(warp.helpers(), 0);
        assert_eq!(warp.exec_mask(), 0x55);
    }

    /// One texture-unit call, copied out of its request.
    #[derive(Clone, Debug, Default, PartialEq)]
    struct Seen {
        call: &'static str,
        texture: u32,
        sampler: u32,
        mask: u64,
        coords: Vec<Vec<u32>>,
        signed: bool,
        array_index: Option<Vec<u32>>,
        depth_ref: Option<Vec<u32>>,
        level: Option<Vec<u32>>,
        ddx: Vec<Vec<u32>>,
        ddy: Vec<Vec<u32>>,
        bias: Option<Vec<u32>>,
        offset: [i32; 3],
        sample: Option<Vec<u32>>,
        value: Vec<Vec<u32>>,
        query: Option<Query>,
    }

    /// A texture unit that records its requests and answers
    /// `out[c][l] = 1000 * (c + 1) + l`, queries with `[level + 8, 4, 2]`.
    #[derive(Default)]
    struct Recorder {
        seen: Mutex<Vec<Seen>>,
        fail: bool,
    }

    fn owned(s: &[&[u32]]) -> Vec<Vec<u32>> {
        s.iter()
            .filter(|c| !c.is_empty())
            .map(|c| c.to_vec())
            .collect()
    }

    fn fill(mask: u64, out: [&mut [u32]; 4]) {
        for (c, o) in out.into_iter().enumerate() {
            for (l, v) in o.iter_mut().enumerate() {
                if mask >> l & 1 != 0 {
                    *v = 1000 * (c as u32 + 1) + l as u32;
                }
            }
        }
    }

    impl TextureUnit for Recorder {
        fn sample(&self, req: &SampleRequest, out: [&mut [u32]; 4]) -> Result<(), TextureError> {
            if self.fail {
                return Err(TextureError("texture 0 is not bound".into()));
            }
            let mut seen = Seen {
                call: "sample",
                texture: req.texture,
                sampler: req.sampler,
                mask: req.mask,
                coords: owned(&req.coords),
                signed: req.array_index_signed,
                array_index: req.array_index.map(<[u32]>::to_vec),
                depth_ref: req.depth_ref.map(<[u32]>::to_vec),
                offset: req.offset,
                ..Seen::default()
            };
            match req.lod {
                Lod::Level(l) => seen.level = Some(l.to_vec()),
                Lod::Gradient { ddx, ddy, bias } => {
                    seen.ddx = owned(&ddx);
                    seen.ddy = owned(&ddy);
                    seen.bias = bias.map(<[u32]>::to_vec);
                }
            }
            self.seen.lock().unwrap().push(seen);
            fill(req.mask, out);
            Ok(())
        }
        fn load(&self, req: &LoadRequest, out: [&mut [u32]; 4]) -> Result<(), TextureError> {
            self.seen.lock().unwrap().push(Seen {
                call: "load",
                texture: req.texture,
                mask: req.mask,
                coords: owned(&req.coords),
                signed: req.coords_signed,
                array_index: req.array_index.map(<[u32]>::to_vec),
                level: req.level.map(<[u32]>::to_vec),
                sample: req.sample.map(<[u32]>::to_vec),
                ..Seen::default()
            });
            fill(req.mask, out);
            Ok(())
        }
        fn store(&self, req: &StoreRequest) -> Result<(), TextureError> {
            self.seen.lock().unwrap().push(Seen {
                call: "store",
                texture: req.texture,
                mask: req.mask,
                coords: owned(&req.coords),
                signed: req.coords_signed,
                array_index: req.array_index.map(<[u32]>::to_vec),
                value: owned(&req.value),
                ..Seen::default()
            });
            Ok(())
        }
        fn query(&self, texture: u32, query: Query) -> Result<[u32; 3], TextureError> {
            self.seen.lock().unwrap().push(Seen {
                call: "query",
                texture,
                query: Some(query),
                ..Seen::default()
            });
            Ok(match query {
                Query::Size { level } => [level + 8, 4, 2],
                _ => [5, 0, 0],
            })
        }
    }

    fn slot(dim: ImageDim, arrayed: bool, class: ImageClass) -> TextureSlot {
        TextureSlot {
            binding: (0, 1),
            dim,
            arrayed,
            class,
            name: "t".into(),
            type_name: "texture".into(),
        }
    }

    const SAMPLED: ImageClass = ImageClass::Sampled {
        kind: crate::bytecode::ScalarKind::Float,
        multisampled: false,
    };

    /// A fragment program running `images` (one `Op::Image` each) over
    /// `num_regs` registers with texture `slot` and one sampler.
    fn image_program(images: Vec<ImageOp>, num_regs: u32, slot: TextureSlot) -> Program {
        let code = images
            .iter()
            .enumerate()
            .map(|(i, image)| {
                let (regs, nregs) = image.reg_window();
                Op::Image {
                    index: i as u32,
                    regs,
                    nregs,
                }
            })
            .collect();
        let mut p = quad_program(code, num_regs, vec![]);
        p.uses_derivatives = images.iter().any(ImageOp::implicit_lod);
        p.image_ops = images;
        p.textures = vec![slot];
        p.samplers = vec![SamplerSlot {
            binding: (0, 2),
            comparison: false,
            name: "s".into(),
        }];
        p
    }

    fn lanes(v: &[f32]) -> Vec<u32> {
        v.iter().map(|&x| fl(x)).collect()
    }

    #[test]
    fn implicit_lod_sampling_passes_quad_gradients_and_bias() {
        // u = 0.5 + 0.25 x, v = 0.25 + 0.125 y in quad 0 (helpers on its
        // right column) and 2u, 2v in quad 1: exact in f32.
        let (u, v, bias, dst) = (Reg(0), Reg(1), Reg(2), Reg(3));
        let sample = ImageOp::Sample {
            texture: 0,
            sampler: 0,
            dst,
            results: 4,
            coords: u,
            ncoords: 2,
            array_index: Some(Reg(7)),
            array_index_signed: true,
            depth_ref: None,
            lod: SampleLod::Implicit { bias: Some(bias) },
            offset: [1, -2, 0],
        };
        let p = image_program(vec![sample], 8, slot(ImageDim::D2, true, SAMPLED));
        let unit = Recorder::default();
        let mut warp = Warp::new(&p, 8).unwrap();
        warp.start_with_helpers(0b0101_0101, 0b1010_1010);
        let us = [0.5, 0.75, 0.5, 0.75, 1.0, 1.5, 1.0, 1.5];
        let vs = [0.25, 0.25, 0.375, 0.375, 0.5, 0.5, 0.75, 0.75];
        for l in 0..8 {
            warp.reg_mut(u)[l] = fl(us[l]);
            warp.reg_mut(v)[l] = fl(vs[l]);
            warp.reg_mut(bias)[l] = fl(-1.0);
            warp.reg_mut(Reg(7))[l] = (l as i32 - 2) as u32;
        }
        let status = warp
            .run_with(&p, &[&[]], &unit, &ExecOptions::default())
            .unwrap();
        assert_eq!(status, Status::Done);
        let seen = unit.seen.lock().unwrap().clone();
        let [s] = &seen[..] else { panic!("{seen:?}") };
        assert_eq!(s.call, "sample");
        assert_eq!(s.mask, 0xff, "active and helper lanes are sampled");
        assert_eq!(s.coords, [lanes(&us), lanes(&vs)]);
        assert_eq!(
            s.ddx,
            [
                lanes(&[0.25, 0.25, 0.25, 0.25, 0.5, 0.5, 0.5, 0.5]),
                lanes(&[0.0; 8])
            ]
        );
        assert_eq!(
            s.ddy,
            [
                lanes(&[0.0; 8]),
                lanes(&[0.125, 0.125, 0.125, 0.125, 0.25, 0.25, 0.25, 0.25])
            ]
        );
        assert_eq!(s.bias, Some(lanes(&[-1.0; 8])));
        assert_eq!(s.offset, [1, -2, 0]);
        assert!(s.signed);
        assert_eq!(
            s.array_index,
            Some((0..8).map(|l| (l - 2) as u32).collect())
        );
        for c in 0..4 {
            let want: Vec<u32> = (0..8).map(|l| 1000 * (c + 1) + l).collect();
            assert_eq!(warp.reg(dst.offset(c)), want);
        }
    }

    #[test]
    fn explicit_level_grad_and_compare_sampling() {
        let depth = ImageClass::Depth {
            multisampled: false,
        };
        let (x, y, z, lvl, dref, dst) = (Reg(0), Reg(1), Reg(2), Reg(3), Reg(4), Reg(5));
        let (gx, gy) = (Reg(6), Reg(9));
        let images = vec![
            ImageOp::Sample {
                texture: 0,
                sampler: 0,
                dst,
                results: 1,
                coords: x,
                ncoords: 3,
                array_index: None,
                array_index_signed: false,
                depth_ref: Some(dref),
                lod: SampleLod::Level(lvl),
                offset: [0; 3],
            },
            ImageOp::Sample {
                texture: 0,
                sampler: 0,
                dst: Reg(12),
                results: 1,
                coords: x,
                ncoords: 3,
                array_index: None,
                array_index_signed: false,
                depth_ref: None,
                lod: SampleLod::Gradient { ddx: gx, ddy: gy },
                offset: [0; 3],
            },
        ];
        let p = image_program(images, 13, slot(ImageDim::Cube, false, depth));
        assert!(!p.uses_derivatives);
        let unit = Recorder::default();
        let mut warp = Warp::new(&p, 4).unwrap();
        warp.start(0b0110);
        for l in 0..4 {
            for (k, r) in [x, y, z].into_iter().enumerate() {
                warp.reg_mut(r)[l] = fl((10 * k + l) as f32);
            }
            warp.reg_mut(lvl)[l] = fl(2.5);
            warp.reg_mut(dref)[l] = fl(0.5);
            for k in 0..3 {
                warp.reg_mut(gx.offset(k))[l] = fl(k as f32);
                warp.reg_mut(gy.offset(k))[l] = fl(-(k as f32));
            }
            warp.reg_mut(dst)[l] = 77;
            warp.reg_mut(Reg(12))[l] = 77;
        }
        warp.run_with(&p, &[&[]], &unit, &ExecOptions::default())
            .unwrap();
        let seen = unit.seen.lock().unwrap().clone();
        let [a, b] = &seen[..] else {
            panic!("{seen:?}")
        };
        assert_eq!(a.mask, 0b0110);
        assert_eq!(a.coords.len(), 3);
        assert_eq!(a.coords[2], lanes(&[20.0, 21.0, 22.0, 23.0]));
        assert_eq!(a.level, Some(lanes(&[2.5; 4])));
        assert_eq!(a.depth_ref, Some(lanes(&[0.5; 4])));
        assert!(a.ddx.is_empty() && a.bias.is_none());
        assert_eq!(
            b.ddx,
            [lanes(&[0.0; 4]), lanes(&[1.0; 4]), lanes(&[2.0; 4])]
        );
        assert_eq!(
            b.ddy,
            [lanes(&[-0.0; 4]), lanes(&[-1.0; 4]), lanes(&[-2.0; 4])]
        );
        assert!(b.level.is_none() && b.depth_ref.is_none());
        // One result register each; lanes outside the mask are untouched.
        assert_eq!(warp.reg(dst), [77, 1001, 1002, 77]);
        assert_eq!(warp.reg(Reg(12)), [77, 1001, 1002, 77]);
    }

    #[test]
    fn load_store_and_query_requests() {
        let storage = ImageClass::Storage {
            format: crate::texture::StorageFormat::Rgba32Uint,
            read: true,
            write: true,
        };
        let (cx, cy, layer, dst, value, size, levels) =
            (Reg(0), Reg(1), Reg(2), Reg(3), Reg(7), Reg(11), Reg(14));
        let lvl = Reg(15);
        let images = vec![
            ImageOp::Load {
                texture: 0,
                dst,
                results: 4,
                coords: cx,
                ncoords: 2,
                coords_signed: true,
                array_index: Some(layer),
                level: None,
                sample: None,
            },
            ImageOp::Store {
                texture: 0,
                coords: cx,
                ncoords: 2,
                coords_signed: true,
                array_index: Some(layer),
                value,
            },
            ImageOp::Query {
                texture: 0,
                dst: size,
                results: 2,
                query: ImageQuery::Size { level: Some(lvl) },
            },
            ImageOp::Query {
                texture: 0,
                dst: levels,
                results: 1,
                query: ImageQuery::NumLevels,
            },
        ];
        let p = image_program(images, 16, slot(ImageDim::D2, true, storage));
        let unit = Recorder::default();
        let mut warp = Warp::new(&p, 4).unwrap();
        warp.start_with_helpers(0b0011, 0b0100);
        for l in 0..4u32 {
            warp.reg_mut(cx)[l as usize] = l;
            warp.reg_mut(cy)[l as usize] = 10 + l;
            warp.reg_mut(layer)[l as usize] = 3;
            for k in 0..4 {
                warp.reg_mut(value.offset(k))[l as usize] = 100 * k + l;
            }
            // Levels 0, 1, 0 for lanes 0..3 (lane 3 is idle).
            warp.reg_mut(lvl)[l as usize] = l % 2;
        }
        warp.run_with(&p, &[&[]], &unit, &ExecOptions::default())
            .unwrap();
        let seen = unit.seen.lock().unwrap().clone();
        let [load, store, q0, q1, q2] = &seen[..] else {
            panic!("{seen:?}")
        };
        assert_eq!((load.call, load.mask), ("load", 0b0111));
        assert_eq!(load.coords, [vec![0, 1, 2, 3], vec![10, 11, 12, 13]]);
        assert!(load.signed);
        assert_eq!(load.array_index, Some(vec![3; 4]));
        assert!(load.level.is_none() && load.sample.is_none());
        assert_eq!(warp.reg(dst.offset(2))[..3], [3000, 3001, 3002]);
        // The helper lane (2) does not store.
        assert_eq!((store.call, store.mask), ("store", 0b0011));
        assert_eq!(store.value[3], [300, 301, 302, 303]);
        // One size query per distinct level; then the level count.
        assert_eq!(q0.query, Some(Query::Size { level: 0 }));
        assert_eq!(q1.query, Some(Query::Size { level: 1 }));
        assert_eq!(q2.query, Some(Query::NumLevels));
        assert_eq!(warp.reg(size)[..3], [8, 9, 8]);
        assert_eq!(warp.reg(size.offset(1))[..3], [4, 4, 4]);
        assert_eq!(warp.reg(levels), [5; 4]);
    }

    #[test]
    fn texture_errors_trap_at_their_instruction() {
        let sample = ImageOp::Sample {
            texture: 0,
            sampler: 0,
            dst: Reg(2),
            results: 4,
            coords: Reg(0),
            ncoords: 2,
            array_index: None,
            array_index_signed: false,
            depth_ref: None,
            lod: SampleLod::Level(Reg(0)),
            offset: [0; 3],
        };
        let mut p = image_program(vec![sample], 6, slot(ImageDim::D2, false, SAMPLED));
        p.code.insert(
            0,
            Op::Mov {
                dst: Reg(1),
                src: Reg(0),
            },
        );
        p.debug.locs.push(SourceLoc::default());
        let unit = Recorder {
            fail: true,
            ..Recorder::default()
        };
        let mut warp = Warp::new(&p, 4).unwrap();
        warp.start(0xf);
        let trap = warp
            .run_with(&p, &[&[]], &unit, &ExecOptions::default())
            .unwrap_err();
        assert_eq!(trap.pc, 1);
        assert_eq!(
            trap.kind,
            TrapKind::Texture(TextureError("texture 0 is not bound".into()))
        );
        // `run` has no texture unit at all.
        let mut warp = Warp::new(&p, 4).unwrap();
        warp.start(0xf);
        let trap = warp.run(&p, &[&[]], &ExecOptions::default()).unwrap_err();
        assert!(matches!(trap.kind, TrapKind::Texture(_)), "{trap}");
        // Verification checks image ops against the texture slots.
        let mut bad = p.clone();
        bad.textures.clear();
        assert!(bad.verify().is_err());
        let mut bad = p.clone();
        bad.image_ops.clear();
        assert!(bad.verify().is_err());
        let mut bad = p;
        bad.code[1] = Op::Image {
            index: 0,
            regs: Reg(2),
            nregs: 1,
        };
        assert!(bad.verify().is_err(), "operands outside the window");
    }

    proptest::proptest! {
        /// On an affine function of the pixel position (`a + b x + c y` with
        /// small integers, so every difference is exact) every variant of
        /// `dpdx` gives `b` and of `dpdy` gives `c` in every lane, whatever
        /// the active and helper masks.
        #[test]
        fn derivatives_of_affine_quads_are_their_slopes(
            coef in proptest::collection::vec((-1000i32..1000, -1000i32..1000, -1000i32..1000), 2),
            active in 0u64..256,
            helpers in 0u64..256,
        ) {
            let code = [(DerivAxis::X, true), (DerivAxis::X, false), (DerivAxis::Y, true), (DerivAxis::Y, false)]
                .iter()
                .enumerate()
                .map(|(i, &(axis, fine))| Op::Deriv { axis, fine, dst: Reg(1 + i as u32), a: Reg(0) })
                .collect();
            let p = quad_program(code, 5, vec![]);
            let mut warp = Warp::new(&p, 8).unwrap();
            warp.start_with_helpers(active, helpers);
            for l in 0..8 {
                let (a, b, c) = coef[l / 4];
                let (x, y) = ((l % 2) as i32, ((l / 2) % 2) as i32);
                warp.reg_mut(Reg(0))[l] = fl((a + b * x + c * y) as f32);
            }
            warp.run(&p, &[&[]], &ExecOptions::default()).unwrap();
            for l in 0..8 {
                let (_, b, c) = coef[l / 4];
                for k in 0..2 {
                    proptest::prop_assert_eq!(warp.reg(Reg(1 + k))[l], fl(b as f32));
                    proptest::prop_assert_eq!(warp.reg(Reg(3 + k))[l], fl(c as f32));
                }
            }
        }

        /// Only lanes that are active and not helpers store.
        #[test]
        fn only_non_helper_lanes_store(active in 0u64..256, helpers in 0u64..256) {
            let (addr, four) = (Reg(1), Reg(2));
            let code = vec![
                Op::IMul { dst: addr, a: Reg(0), b: four },
                Op::Store { mem: Mem(0), addr, offset: 0, src: four },
            ];
            let p = program(code, 3, vec![(four, 4)]);
            let words = words_from_bytes(&[0u8; 32]);
            let mut warp = Warp::new(&p, 8).unwrap();
            warp.start_with_helpers(active, helpers);
            for l in 0..8 {
                warp.reg_mut(Reg(0))[l] = l as u32;
            }
            warp.run(&p, &[&words], &ExecOptions::default()).unwrap();
            for (l, w) in words.iter().enumerate() {
                let stores = active >> l & 1 != 0;
                proptest::prop_assert_eq!(w.load(Ordering::Relaxed), if stores { 4 } else { 0 });
            }
            proptest::prop_assert_eq!(warp.helpers(), helpers & !active);
        }
    }

    /// `FDot`, `FLength` and `FNormalize` give the bits of the instruction
    /// sequences they stand for (the compiler's older lowering), on random
    /// and special inputs, at every width and with denormal flushing.
    mod geometric {
        use super::*;
        use proptest::prelude::*;

        /// Registers: `x` at 0..4, `y` at 4..8, results from 8.
        fn expanded(n: u32) -> Vec<Op> {
            let (x, y) = (Reg(0), Reg(4));
            let mut code = vec![];
            let mut next = 20;
            let mut fresh = || {
                next += 1;
                Reg(next - 1)
            };
            // dot(x, y) into r8: products and sums, in order.
            let mut acc = fresh();
            code.push(Op::FMul {
                dst: acc,
                a: x,
                b: y,
            });
            for k in 1..n {
                let p = fresh();
                code.push(Op::FMul {
                    dst: p,
                    a: x.offset(k),
                    b: y.offset(k),
                });
                let sum = fresh();
                code.push(Op::FAdd {
                    dst: sum,
                    a: acc,
                    b: p,
                });
                acc = sum;
            }
            code.push(Op::Mov {
                dst: Reg(8),
                src: acc,
            });
            // s = LengthScale(x), v = x * s, len = sqrt(dot(v, v)).
            let s = fresh();
            code.push(Op::LengthScale {
                dst: s,
                src: x,
                n: n as u8,
            });
            let v: Vec<Reg> = (0..n).map(|_| fresh()).collect();
            for k in 0..n {
                code.push(Op::FMul {
                    dst: v[k as usize],
                    a: x.offset(k),
                    b: s,
                });
            }
            let mut acc = fresh();
            code.push(Op::FMul {
                dst: acc,
                a: v[0],
                b: v[0],
            });
            for &vk in &v[1..] {
                let p = fresh();
                code.push(Op::FMul {
                    dst: p,
                    a: vk,
                    b: vk,
                });
                let sum = fresh();
                code.push(Op::FAdd {
                    dst: sum,
                    a: acc,
                    b: p,
                });
                acc = sum;
            }
            let len = fresh();
            code.push(Op::Math1 {
                f: Math1::Sqrt,
                dst: len,
                a: acc,
            });
            // length into r9, normalize into r10.. (`ONE` holds 1.0).
            code.push(Op::FDiv {
                dst: Reg(9),
                a: len,
                b: s,
            });
            let inv = fresh();
            code.push(Op::FDiv {
                dst: inv,
                a: ONE,
                b: len,
            });
            for k in 0..n {
                code.push(Op::FMul {
                    dst: Reg(10 + k),
                    a: v[k as usize],
                    b: inv,
                });
            }
            code
        }

        /// The constant 1.0 of [`expanded`].
        const ONE: Reg = Reg(63);

        fn fused(n: u32) -> Vec<Op> {
            let n8 = n as u8;
            vec![
                Op::FDot {
                    dst: Reg(8),
                    a: Reg(0),
                    b: Reg(4),
                    n: n8,
                },
                Op::FLength {
                    dst: Reg(9),
                    src: Reg(0),
                    n: n8,
                },
                Op::FNormalize {
                    dst: Reg(10),
                    src: Reg(0),
                    n: n8,
                },
            ]
        }

        fn run(code: Vec<Op>, lanes: &[[u32; 8]], width: usize, flush: bool) -> Vec<[u32; 6]> {
            let p = program(code, 64, vec![(ONE, 1.0f32.to_bits())]);
            let mut out = vec![];
            for chunk in lanes.chunks(width) {
                let mut warp = Warp::new(&p, width).unwrap();
                warp.set_math_mode(MathMode {
                    flush_denormals: flush,
                    ..MathMode::default()
                });
                warp.start(lane_mask(chunk.len()));
                for (l, v) in chunk.iter().enumerate() {
                    for (k, &bits) in v.iter().enumerate() {
                        warp.reg_mut(Reg(k as u32))[l] = bits;
                    }
                }
                warp.run(&p, &[&[]], &ExecOptions::default()).unwrap();
                for l in 0..chunk.len() {
                    out.push(core::array::from_fn(|k| warp.reg(Reg(8 + k as u32))[l]));
                }
            }
            out
        }

        fn component() -> impl Strategy<Value = u32> {
            prop_oneof![
                any::<u32>(),
                (-1e3f32..1e3).prop_map(f32::to_bits),
                proptest::sample::select(vec![
                    0.0f32,
                    -0.0,
                    1.0,
                    -1.0,
                    f32::MIN_POSITIVE,
                    1e-45,
                    -3e-39,
                    1e-20,
                    1e19,
                    3e38,
                    f32::MAX,
                    f32::INFINITY,
                    f32::NEG_INFINITY,
                    f32::NAN,
                ])
                .prop_map(f32::to_bits),
            ]
        }

        proptest! {
            #[test]
            fn match_their_expansion(
                lanes in proptest::collection::vec(proptest::array::uniform8(component()), 1..70),
                n in 2u32..=4,
                flush in any::<bool>(),
            ) {
                for width in [1, 8, 32, 64] {
                    let want = run(expanded(n), &lanes, width, flush);
                    let got = run(fused(n), &lanes, width, flush);
                    // NaN payloads are not specified (LLVM may commute a
                    // product's operands): every NaN compares equal.
                    let canon = |v: &[u32; 6]| {
                        v.map(|b| if f32::from_bits(b).is_nan() { 0x7fc0_0000 } else { b })
                    };
                    for (l, (w, g)) in want.iter().zip(&got).enumerate() {
                        // Results past `n` components are unwritten (zero) in both.
                        prop_assert_eq!(canon(w), canon(g), "lane {} of {:?}, n {}, width {}", l, lanes[l], n, width);
                    }
                }
            }
        }

        #[test]
        fn the_verifier_rejects_other_sizes() {
            for n in [0u8, 1, 5] {
                let p = program(
                    vec![Op::FDot {
                        dst: Reg(8),
                        a: Reg(0),
                        b: Reg(4),
                        n,
                    }],
                    16,
                    vec![],
                );
                assert!(p.verify().is_err(), "n = {n}");
            }
        }
    }

    /// A vector instruction computes exactly what its scalar instructions do in
    /// sequence, for every scalar kind, operand pattern and overlap of the
    /// ranges (a component may read what an earlier one wrote), at every
    /// width and under a partial exec mask (for `MovMasked`).
    mod vector_form {
        use super::*;
        use crate::bytecode::{VecArgs, VecOp};
        use proptest::prelude::*;

        const KINDS: [VecOp; 19] = [
            VecOp::Mov,
            VecOp::MovMasked,
            VecOp::FAdd,
            VecOp::FSub,
            VecOp::FMul,
            VecOp::FDiv,
            VecOp::FMin,
            VecOp::FMax,
            VecOp::FMulAdd,
            VecOp::FNeg,
            VecOp::FAbs,
            VecOp::IAdd,
            VecOp::ISub,
            VecOp::IMul,
            VecOp::U2F,
            VecOp::S2F,
            VecOp::F2U,
            VecOp::F2S,
            VecOp::Select,
        ];
        const REGS: u32 = 24;

        /// Run `code` (plus `If` on r23 to mask lanes) on registers filled
        /// from `init`; every register of every lane afterwards.
        fn run(code: &[Op], init: &[u32], width: usize, active: u64) -> Vec<u32> {
            let mut body = vec![Op::If {
                cond: Reg(REGS - 1),
                else_pc: code.len() as Pc + 1,
            }];
            body.extend_from_slice(code);
            body.push(Op::EndIf);
            let p = program(body, REGS, vec![]);
            p.verify().unwrap();
            let mut warp = Warp::new(&p, width).unwrap();
            warp.start(lane_mask(width));
            for r in 0..REGS {
                for l in 0..width {
                    let v = init[(r as usize * 64 + l) % init.len()];
                    warp.reg_mut(Reg(r))[l] = if r == REGS - 1 {
                        (active >> l & 1) as u32
                    } else {
                        v
                    };
                }
            }
            warp.run(&p, &[&[]], &ExecOptions::default()).unwrap();
            (0..REGS).flat_map(|r| warp.reg(Reg(r)).to_vec()).collect()
        }

        proptest! {
            #[test]
            fn equals_its_scalar_sequence(
                kind in 0..KINDS.len(),
                n in 1u8..=8,
                splat in 0u8..8,
                dst in 0u32..8,
                ops in proptest::array::uniform3(0u32..8),
                init in proptest::collection::vec(prop_oneof![
                    any::<u32>(),
                    (-100f32..100.0).prop_map(f32::to_bits),
                    Just(f32::NAN.to_bits()),
                    Just(0u32),
                ], 1..200),
                active in any::<u64>(),
            ) {
                let f = KINDS[kind];
                let splat = splat & ((1 << f.arity()) - 1);
                let [a, b, c] = ops.map(Reg);
                let vector = [Op::vector(f, VecArgs { n, splat, dst: Reg(dst), a, b, c })];
                let reg = |bit: u8, r: Reg, k: u32| if splat >> bit & 1 == 1 { r } else { r.offset(k) };
                let scalars: Vec<Op> = (0..n as u32)
                    .map(|k| f.scalar(Reg(dst).offset(k), reg(0, a, k), reg(1, b, k), reg(2, c, k)))
                    .collect();
                for width in [1, 4, 32, 64] {
                    let want = run(&scalars, &init, width, active);
                    let got = run(&vector, &init, width, active);
                    // NaN payloads are not specified: every NaN is equal.
                    let canon = |v: Vec<u32>| -> Vec<u32> {
                        v.into_iter().map(|b| if f32::from_bits(b).is_nan() { 1 } else { b }).collect()
                    };
                    prop_assert_eq!(canon(want), canon(got), "{:?} width {}", vector[0], width);
                }
            }
        }

        #[test]
        fn scalar_and_of_are_inverses() {
            for f in KINDS {
                let op = f.scalar(Reg(1), Reg(2), Reg(3), Reg(4));
                let (g, dst, ops) = VecOp::of(&op).unwrap();
                assert_eq!((g, dst), (f, Reg(1)));
                assert_eq!(g.scalar(dst, ops[0], ops[1], ops[2]), op);
            }
        }

        #[test]
        fn the_verifier_rejects_bad_vectors() {
            let v = |n, splat, b| {
                let args = VecArgs {
                    n,
                    splat,
                    dst: Reg(0),
                    a: Reg(1),
                    b: Reg(b),
                    c: Reg(0),
                };
                Op::vector(VecOp::FAdd, args)
            };
            let bad = [v(0, 0, 2), v(2, 4, 2), v(4, 0, 13)];
            for op in bad {
                assert!(program(vec![op], 16, vec![]).verify().is_err(), "{op:?}");
            }
        }
    }
}
