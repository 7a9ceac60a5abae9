//! The progress bar of long runs (`wgsim compute`, `wgsim render`, `wgsim
//! conform --table`): drawn
//! with indicatif on standard error, only when it is a terminal, and only
//! once a run has taken longer than [`SHOW_AFTER`] (short runs print
//! nothing extra). The run advances a [`Progress`]; a thread here reads it
//! a few times a second, so the run itself never waits for the terminal.

use indicatif::{ProgressBar, ProgressStyle};
use std::io::IsTerminal;
use std::sync::atomic::{AtomicBool, Ordering};
use std::sync::Arc;
use std::thread::JoinHandle;
use std::time::{Duration, Instant};
use wgsim_runtime::progress::Progress;

/// Runs shorter than this show no bar.
const SHOW_AFTER: Duration = Duration::from_millis(500);

/// A bar following a [`Progress`] until dropped.
pub struct Bar {
    finished: Arc<AtomicBool>,
    thread: Option<JoinHandle<()>>,
}

impl Bar {
    /// Follow `progress`, counting `unit` (workgroups, tiles); nothing is
    /// drawn when standard error is not a terminal.
    pub fn follow(progress: &Arc<Progress>, unit: &'static str) -> Bar {
        let finished = Arc::new(AtomicBool::new(false));
        if !std::io::stderr().is_terminal() {
            return Bar {
                finished,
                thread: None,
            };
        }
        let (progress, done) = (progress.clone(), finished.clone());
        let thread = std::thread::Builder::new()
            .name("wgsim-progress".into())
            .spawn(move || draw(&progress, &done, unit))
            .ok();
        Bar { finished, thread }
    }
}

impl Drop for Bar {
    fn drop(&mut self) {
        self.finished.store(true, Ordering::Relaxed);
        if let Some(t) = self.thread.take() {
            let _ = t.join();
        }
    }
}

fn draw(progress: &Progress, finished: &AtomicBool, unit: &'static str) {
    let started = Instant::now();
    let mut bar: Option<ProgressBar> = None;
    while !finished.load(Ordering::Relaxed) {
        std::thread::sleep(Duration::from_millis(100));
        let (done, total) = progress.get();
        if bar.is_none() && started.elapsed() >= SHOW_AFTER && total > 0 {
            let b = ProgressBar::new(total);
            let style = ProgressStyle::with_template(&format!(
                "{{elapsed_precise}} [{{bar:40}}] {{pos}}/{{len}} {unit} (about {{eta}} left)"
            ))
            .unwrap_or_else(|_| ProgressStyle::default_bar())
            .progress_chars("=> ");
            b.set_style(style);
            bar = Some(b);
        }
        if let Some(b) = &bar {
            b.set_length(total);
            b.set_position(done);
        }
    }
    if let Some(b) = bar {
        b.finish_and_clear();
    }
}
