//! The checkers a run can make beside executing (`--check`): data races
//! ([`races`]) and out-of-bounds indices ([`bounds`]). They watch the run
//! through the VM's [`Observer`]; a run without checks creates none and
//! pays nothing for them (one untaken branch per memory instruction; the
//! bounds checks are not even compiled in).

pub mod bounds;
pub mod invocation;
pub mod races;
pub mod render;

pub use bounds::{BoundsChecker, BoundsReport, BoundsViolation};
pub use invocation::{Invocation, Numbering, RenderNumbering};
pub use races::{Race, RaceAccess, RaceChecker, RaceHit, RaceKind, RaceReport, RoundEnd};
pub use render::PassChecks;

use wgsim_vm::bytecode::Program;
use wgsim_vm::exec::{Access, Observer, OutOfBounds, TexelAccess};
use wgsim_vm::texture::TextureUnit;

/// Which checks a run makes.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub struct Checks {
    /// Data races on workgroup and storage memory ([`races`]).
    pub races: bool,
    /// Indices past the end that robust access clamped or discarded
    /// ([`bounds`]); the program must be compiled with
    /// [`CompileOptions::check_bounds`](wgsim_compiler::CompileOptions::check_bounds).
    pub bounds: bool,
}

impl Checks {
    /// Parse `--check`'s list: `races`, `bounds` (comma-separated, repeatable).
    pub fn parse(list: &[String]) -> Result<Checks, String> {
        let mut checks = Checks::default();
        for item in list.iter().flat_map(|l| l.split(',')) {
            match item.trim() {
                "races" => checks.races = true,
                "bounds" => checks.bounds = true,
                "" => {}
                other => {
                    return Err(format!(
                        "--check {other}: unknown check (one of: races, bounds)"
                    ))
                }
            }
        }
        Ok(checks)
    }

    /// Whether any check is on.
    pub fn any(&self) -> bool {
        self.races || self.bounds
    }
}

/// The checkers of one dispatch, as one [`Observer`]: told where each
/// warp's lanes start, and how each round of a workgroup ends.
pub struct Checkers {
    pub races: Option<RaceChecker>,
    pub bounds: Option<BoundsChecker>,
}

impl Checkers {
    /// The checkers `checks` asks for, for a dispatch of `groups`
    /// workgroups of `program` whose memories hold `words[i]` words.
    pub fn new(
        checks: Checks,
        program: &Program,
        groups: [u32; 3],
        words: impl FnOnce() -> Vec<usize>,
    ) -> Option<Checkers> {
        checks.any().then(|| Checkers {
            races: checks
                .races
                .then(|| RaceChecker::new(program, groups, words())),
            bounds: checks.bounds.then(|| BoundsChecker::new(program, groups)),
        })
    }

    pub fn start_workgroup(&mut self, linear: u64) {
        if let Some(r) = &mut self.races {
            r.start_workgroup(linear);
        }
        if let Some(b) = &mut self.bounds {
            b.start_workgroup(linear);
        }
    }

    pub fn start_warp(&mut self, base: u32) {
        if let Some(r) = &mut self.races {
            r.start_warp(base);
        }
        if let Some(b) = &mut self.bounds {
            b.start_warp(base);
        }
    }

    pub fn end_round(&mut self, end: RoundEnd) {
        if let Some(r) = &mut self.races {
            r.end_round(end);
        }
    }

    /// The reports.
    pub fn finish(self) -> (Option<RaceReport>, Option<BoundsReport>) {
        (
            self.races.map(RaceChecker::finish),
            self.bounds.map(BoundsChecker::finish),
        )
    }
}

impl Observer for Checkers {
    fn access(&mut self, access: Access) {
        if let Some(r) = &mut self.races {
            r.access(access);
        }
    }

    fn wants_accesses(&self) -> bool {
        self.races.is_some()
    }

    fn out_of_bounds(&mut self, o: OutOfBounds) {
        if let Some(b) = &mut self.bounds {
            b.out_of_bounds(o);
        }
    }

    fn texels(&mut self, access: &TexelAccess, textures: &dyn TextureUnit) {
        if let Some(r) = &mut self.races {
            r.texels(access, textures);
        }
        if let Some(b) = &mut self.bounds {
            b.texels(access, textures);
        }
    }
}
