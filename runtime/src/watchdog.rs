//! A run's time limit: a thread that requests [`Stop`] with
//! [`StopReason::Timeout`] once the limit has passed, unless the run ends
//! first (dropping the [`Watchdog`] wakes the thread and lets it go).

use std::sync::mpsc::{self, RecvTimeoutError};
use std::sync::Arc;
use std::thread::JoinHandle;
use std::time::Duration;
use wgsim_vm::exec::{Stop, StopReason};

/// Requests `stop` after a time limit; see the module documentation.
pub struct Watchdog {
    /// Dropped to tell the thread the run is over.
    done: Option<mpsc::Sender<()>>,
    thread: Option<JoinHandle<()>>,
}

impl Watchdog {
    /// Request `stop` once `limit` has passed (never with `None`).
    pub fn start(stop: Arc<Stop>, limit: Option<Duration>) -> Watchdog {
        let Some(limit) = limit else {
            return Watchdog {
                done: None,
                thread: None,
            };
        };
        let (done, wait) = mpsc::channel::<()>();
        let thread = std::thread::Builder::new()
            .name("wgsim-watchdog".into())
            .spawn(move || {
                if let Err(RecvTimeoutError::Timeout) = wait.recv_timeout(limit) {
                    stop.request(StopReason::Timeout);
                }
            })
            .ok();
        Watchdog {
            done: Some(done),
            thread,
        }
    }
}

impl Drop for Watchdog {
    fn drop(&mut self) {
        drop(self.done.take());
        if let Some(t) = self.thread.take() {
            let _ = t.join();
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use std::time::Instant;

    #[test]
    fn the_limit_requests_a_stop() {
        let stop = Arc::new(Stop::new());
        let _dog = Watchdog::start(stop.clone(), Some(Duration::from_millis(20)));
        let started = Instant::now();
        while stop.reason().is_none() && started.elapsed() < Duration::from_secs(10) {
            std::thread::sleep(Duration::from_millis(5));
        }
        assert_eq!(stop.reason(), Some(StopReason::Timeout));
    }

    #[test]
    fn a_run_that_ends_in_time_is_not_stopped_and_does_not_wait() {
        let stop = Arc::new(Stop::new());
        let started = Instant::now();
        drop(Watchdog::start(
            stop.clone(),
            Some(Duration::from_secs(3600)),
        ));
        assert!(started.elapsed() < Duration::from_secs(60));
        assert_eq!(stop.reason(), None);
        drop(Watchdog::start(stop.clone(), None));
        assert_eq!(stop.reason(), None);
    }
}
