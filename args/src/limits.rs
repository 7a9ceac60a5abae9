//! `--max-steps` and `--timeout`: the budgets that end an endless loop or
//! an endless run with an error instead of running for as long as the
//! machine lives.

use clap::Args;
use std::sync::Arc;
use std::time::Duration;
use wgsim_runtime::watchdog::Watchdog;
use wgsim_vm::exec::{Stop, DEFAULT_BUDGET};

/// The default `--timeout`, in seconds.
pub const DEFAULT_TIMEOUT: f64 = 600.0;

#[derive(Args, Clone, Debug)]
pub struct LimitArgs {
    /// Instructions one invocation may execute (counted per warp, from its
    /// start to the end of the program); beyond it, the run stops with an
    /// error naming the invocation and the loop. 0: no limit.
    #[arg(long, alias = "budget", value_name = "N", default_value_t = DEFAULT_BUDGET)]
    pub max_steps: u64,
    /// Seconds the whole run may take (a dispatch, or every pass of a
    /// render); beyond it, the run stops with an error and writes nothing.
    /// 0: no limit.
    #[arg(long, value_name = "SECONDS", default_value_t = DEFAULT_TIMEOUT)]
    pub timeout: f64,
}

impl Default for LimitArgs {
    fn default() -> Self {
        LimitArgs {
            max_steps: DEFAULT_BUDGET,
            timeout: DEFAULT_TIMEOUT,
        }
    }
}

/// `wgsim debug`'s (and a DAP `launch`'s) `--max-steps` and `--timeout`:
/// the same budgets, for a session that runs one command at a time.
#[derive(Args, Clone, Debug)]
pub struct DebugLimitArgs {
    /// Instructions each invocation may execute: the followed one, and
    /// every other one run to reproduce its memory (earlier workgroups,
    /// the rest of its workgroup, the frame); beyond it, the invocation
    /// stops with an error naming the loop. 0: no limit. The followed
    /// invocation's instructions are also recorded, for going back: the
    /// debugger keeps at most 33554432.
    #[arg(long, alias = "budget", value_name = "N", default_value_t = DEFAULT_BUDGET)]
    pub max_steps: u64,
    /// Seconds that setting up the session (running what comes before the
    /// invocation) may take, and then each command that runs it (`step`,
    /// `continue`, `reverse-step`, ...): such a command stops where it is,
    /// says so, and the session goes on. 0: no limit.
    #[arg(long, value_name = "SECONDS", default_value_t = DEFAULT_TIMEOUT)]
    pub timeout: f64,
}

impl Default for DebugLimitArgs {
    fn default() -> Self {
        DebugLimitArgs {
            max_steps: DEFAULT_BUDGET,
            timeout: DEFAULT_TIMEOUT,
        }
    }
}

impl DebugLimitArgs {
    /// The time limit (`None`: none), or an error naming `--timeout`.
    pub fn time_limit(&self) -> Result<Option<Duration>, String> {
        time_limit(self.timeout)
    }
}

impl LimitArgs {
    /// The time limit (`None`: none), or an error naming `--timeout`.
    pub fn time_limit(&self) -> Result<Option<Duration>, String> {
        time_limit(self.timeout)
    }

    /// Start the time limit of a run that stops when `stop` is requested;
    /// the run is over when the returned watchdog is dropped.
    pub fn watch(&self, stop: &Arc<Stop>) -> Result<Watchdog, String> {
        Ok(Watchdog::start(stop.clone(), self.time_limit()?))
    }
}

/// `--timeout t` as a time limit (`None`: none), or an error naming it.
fn time_limit(t: f64) -> Result<Option<Duration>, String> {
    // Huge values as `1e300`, not three hundred digits.
    let shown = if t.abs() >= 1e9 {
        format!("{t:e}")
    } else {
        t.to_string()
    };
    if !t.is_finite() || t < 0.0 {
        return Err(format!(
            "--timeout {shown}: expected a number of seconds, 0 or more (0: no limit)"
        ));
    }
    if t == 0.0 {
        return Ok(None);
    }
    Duration::try_from_secs_f64(t)
        .map(Some)
        .map_err(|e| format!("--timeout {shown}: {e}"))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn timeouts_are_checked() {
        let with = |timeout| LimitArgs {
            timeout,
            ..LimitArgs::default()
        };
        assert_eq!(with(0.0).time_limit(), Ok(None));
        assert_eq!(
            with(1.5).time_limit(),
            Ok(Some(Duration::from_millis(1500)))
        );
        for bad in [-1.0, f64::NAN, f64::INFINITY, 1e300] {
            let e = with(bad).time_limit().unwrap_err();
            assert!(e.starts_with("--timeout"), "{e}");
            assert!(e.len() < 120, "{e}");
        }
        assert!(with(1e300)
            .time_limit()
            .unwrap_err()
            .starts_with("--timeout 1e300:"));
    }
}
