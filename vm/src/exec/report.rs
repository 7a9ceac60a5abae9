//! What a run reports: how it ended ([`Status`], [`Trap`]), the options it
//! ran under ([`ExecOptions`]) and its counters ([`Stats`]). Plain data,
//! shared by the warp, the handlers and the runtime.

use crate::bytecode::{Mem, Pc, VerifyError};
use crate::texture::TextureError;
use std::fmt;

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
    /// The program failed [`Program::verify`](crate::bytecode::Program::verify).
    InvalidProgram(VerifyError),
    /// A memory operand has no memory bound.
    MissingMemory(Mem),
    /// The texture unit refused an image instruction.
    Texture(TextureError),
    /// A program with [`Program::uses_derivatives`](crate::bytecode::Program::uses_derivatives) needs warps of 2x2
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
