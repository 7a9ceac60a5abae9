//! What a run reports: how it ended ([`Status`], [`Trap`]), the options it
//! ran under ([`ExecOptions`]) and its counters ([`Stats`]). Plain data,
//! shared by the warp, the handlers and the runtime.

use crate::bytecode::{Mem, Pc, VerifyError};
use crate::texture::TextureError;
use std::fmt;
use std::sync::atomic::{AtomicU8, Ordering};
use std::sync::Arc;

/// How a program run ended (for now).
#[derive(Clone, Copy, PartialEq, Eq, Debug)]
pub enum Status {
    /// Reached [`Op::End`](crate::bytecode::Op::End).
    Done,
    /// Stopped at a barrier: run again once every warp of the workgroup is there.
    Barrier,
    /// Stopped because the step limit of [`ExecOptions::step_limit`] was reached.
    Paused,
}

/// Run-time limits and switches.
#[derive(Clone, Debug)]
pub struct ExecOptions {
    /// The most instructions a warp may issue from one start
    /// ([`crate::exec::Warp::start`]) to the end of the program, all its
    /// runs (between barriers, pauses) together, before it traps with
    /// [`TrapKind::BudgetExceeded`]; `0` for no limit. Every lane of the
    /// warp executes each instruction issued at most once, so this bounds
    /// the instructions of each invocation. Checked where loops iterate
    /// (code without loops is bounded by its length).
    pub budget: u64,
    /// Pause after issuing this many more instructions (debugger stepping).
    pub step_limit: Option<u64>,
    /// Count issued and active lanes per instruction ([`Stats::profile`]).
    pub profile: bool,
    /// Checked where loops iterate, with the budget: once requested, the
    /// run traps with [`TrapKind::Stopped`]. Whoever runs many warps
    /// checks it between them too.
    pub stop: Option<Arc<Stop>>,
}

impl Default for ExecOptions {
    fn default() -> Self {
        ExecOptions {
            budget: DEFAULT_BUDGET,
            step_limit: None,
            profile: false,
            stop: None,
        }
    }
}

/// The default instruction budget per invocation: generous (a second or
/// more of one warp's work), but an endless loop stops.
pub const DEFAULT_BUDGET: u64 = 100_000_000;

/// Why a run was asked to stop early.
#[derive(Clone, Copy, PartialEq, Eq, Debug)]
pub enum StopReason {
    /// It ran longer than its time limit (`--timeout`).
    Timeout,
    /// The user interrupted it (Ctrl-C).
    Interrupted,
}

/// A request to stop a run early, shared by every thread of the run and
/// by whoever may end it (a timer, a signal handler): one atomic byte,
/// set once; later requests keep the first reason.
#[derive(Debug, Default)]
pub struct Stop(AtomicU8);

impl Stop {
    /// No stop requested yet.
    pub const fn new() -> Stop {
        Stop(AtomicU8::new(0))
    }

    /// Ask every run watching this to stop.
    pub fn request(&self, reason: StopReason) {
        let code = match reason {
            StopReason::Timeout => 1,
            StopReason::Interrupted => 2,
        };
        let _ = self
            .0
            .compare_exchange(0, code, Ordering::Relaxed, Ordering::Relaxed);
    }

    /// Withdraw the request (a debugger does, once the command it ended
    /// has returned), so that the next run goes on.
    pub fn clear(&self) {
        self.0.store(0, Ordering::Relaxed);
    }

    /// Whether a stop was requested, and why.
    #[inline]
    pub fn reason(&self) -> Option<StopReason> {
        match self.0.load(Ordering::Relaxed) {
            0 => None,
            1 => Some(StopReason::Timeout),
            _ => Some(StopReason::Interrupted),
        }
    }

    /// Turn a requested stop into the trap that reports it.
    pub fn check(&self) -> Result<(), TrapKind> {
        match self.reason() {
            None => Ok(()),
            Some(reason) => Err(TrapKind::Stopped(reason)),
        }
    }
}

/// Why a run stopped with an error.
#[derive(Clone, PartialEq, Debug)]
pub enum TrapKind {
    /// The warp issued more than the budget of instructions.
    BudgetExceeded { budget: u64 },
    /// The run was asked to stop ([`ExecOptions::stop`]).
    Stopped(StopReason),
    /// The program failed [`Program::verify`](crate::bytecode::Program::verify).
    InvalidProgram(VerifyError),
    /// A memory operand has no memory bound.
    MissingMemory(Mem),
    /// The texture unit refused an image instruction.
    Texture(TextureError),
    /// A program with [`Program::uses_derivatives`](crate::bytecode::Program::uses_derivatives) needs warps of 2x2
    /// quads, so at least 4 lanes; one with subgroup operations
    /// (`subgroups`) too, WGSL's subgroups being at least 4 invocations.
    WarpTooNarrow { width: usize, subgroups: bool },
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
            TrapKind::BudgetExceeded { budget } => write!(
                f,
                "ran more than {budget} instructions and was still looping (an endless loop?)"
            ),
            TrapKind::Stopped(StopReason::Timeout) => write!(f, "stopped: out of time"),
            TrapKind::Stopped(StopReason::Interrupted) => write!(f, "stopped: interrupted"),
            TrapKind::InvalidProgram(e) => write!(f, "{e}"),
            TrapKind::MissingMemory(m) => write!(f, "memory {m} is not bound"),
            TrapKind::Texture(e) => write!(f, "texture unit error: {}", e.0),
            TrapKind::WarpTooNarrow {
                width,
                subgroups: false,
            } => write!(
                f,
                "the program uses derivatives, which need 2x2 quads: a warp of at least 4 lanes, not {width}"
            ),
            TrapKind::WarpTooNarrow {
                width,
                subgroups: true,
            } => write!(
                f,
                "the program uses subgroup operations, and a subgroup (one warp) has at least 4 invocations in WGSL: use a warp of at least 4 lanes, not {width}"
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
