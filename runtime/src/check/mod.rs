//! The checkers a run can make beside executing (`--check`): data races
//! ([`races`]). Each watches the run through the VM's
//! [`Observer`](wgsim_vm::exec::Observer); a run without checks creates
//! none and pays nothing for them.

pub mod races;

pub use races::{Race, RaceAccess, RaceChecker, RaceKind, RaceReport};

/// Which checks a run makes.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub struct Checks {
    /// Data races on workgroup and storage memory ([`races`]).
    pub races: bool,
}

impl Checks {
    /// Parse `--check`'s list: `races` (comma-separated, repeatable).
    pub fn parse(list: &[String]) -> Result<Checks, String> {
        let mut checks = Checks::default();
        for item in list.iter().flat_map(|l| l.split(',')) {
            match item.trim() {
                "races" => checks.races = true,
                "" => {}
                other => return Err(format!("--check {other}: unknown check (one of: races)")),
            }
        }
        Ok(checks)
    }

    /// Whether any check is on.
    pub fn any(&self) -> bool {
        self.races
    }
}
