//! How far a long run has got: counters that dispatches and draws advance
//! as they finish pieces of work (workgroups, vertex warps, tiles), for a
//! front end to show (the command line's progress bar). Two relaxed
//! atomics; the run never waits for whoever reads them.

use std::sync::atomic::{AtomicU64, Ordering};

/// Work done out of work known so far. Work is added as it becomes known
/// (a scene's draws one after another), so `total` can grow while a run
/// goes on.
#[derive(Debug, Default)]
pub struct Progress {
    done: AtomicU64,
    total: AtomicU64,
}

impl Progress {
    /// No work known yet.
    pub fn new() -> Progress {
        Progress::default()
    }

    /// `n` more pieces of work to do.
    pub fn add_work(&self, n: u64) {
        self.total.fetch_add(n, Ordering::Relaxed);
    }

    /// `n` pieces of work done.
    pub fn advance(&self, n: u64) {
        self.done.fetch_add(n, Ordering::Relaxed);
    }

    /// `(done, total)` as last seen.
    pub fn get(&self) -> (u64, u64) {
        let total = self.total.load(Ordering::Relaxed);
        (self.done.load(Ordering::Relaxed).min(total), total)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn work_is_counted() {
        let p = Progress::new();
        assert_eq!(p.get(), (0, 0));
        p.add_work(10);
        p.advance(3);
        p.add_work(5);
        assert_eq!(p.get(), (3, 15));
        p.advance(100);
        assert_eq!(p.get(), (15, 15));
    }
}
