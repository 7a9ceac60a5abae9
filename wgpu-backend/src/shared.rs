//! What a device's objects share: its settings, its error sink, the
//! worker thread its queue's work runs on, and the callbacks `poll` runs;
//! and the adapter's description.
//!
//! # The queue's timeline
//!
//! Submissions and queue writes are validated on the calling thread, then
//! run in order on the device's worker thread ([`Shared::enqueue`]), so
//! the caller is free until it waits. Each has an index; a callback
//! (`map_async`, `on_submitted_work_done`) waits for the work queued
//! before it, and runs from `poll` (or after a `submit`) on the caller's
//! thread once that work has finished, never while a lock of the backend
//! is held. `poll(Wait)` blocks until the work is done.

use crate::error::ErrorSink;
use crate::Options;
use std::sync::atomic::{AtomicBool, AtomicU64, Ordering};
use std::sync::{Arc, Condvar, Mutex, Weak};

/// A callback `poll` runs: a `map_async` completing (or refused),
/// `on_submitted_work_done`.
pub(crate) type Pending = Box<dyn FnOnce() + Send>;

/// Work for the worker thread: its errors are reported later, on a
/// caller's thread.
pub(crate) type Job = Box<dyn FnOnce(&Shared) -> Result<(), String> + Send>;

/// The worker thread's queue.
type Jobs = std::sync::mpsc::Sender<Box<dyn FnOnce() + Send>>;

/// What a device's objects share: its settings, its errors and its
/// pending callbacks.
pub(crate) struct Shared {
    pub(crate) options: Options,
    pub(crate) features: wgpu::Features,
    pub(crate) limits: wgpu::Limits,
    pub(crate) errors: ErrorSink,
    /// Callbacks, each with the index of the work it waits for.
    pub(crate) pending: Mutex<Vec<(u64, Pending)>>,
    /// The index of the last work queued (0: none yet) and of the last
    /// finished.
    pub(crate) queued: AtomicU64,
    pub(crate) finished: Mutex<u64>,
    pub(crate) finished_changed: Condvar,
    /// Errors of work that ran, to report on the next `poll` or `submit`.
    pub(crate) late_errors: Mutex<Vec<String>>,
    pub(crate) jobs: Mutex<Option<Jobs>>,
    pub(crate) lost: Mutex<Option<wgpu::custom::BoxDeviceLostCallback>>,
    pub(crate) destroyed: AtomicBool,
}

impl std::fmt::Debug for Shared {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("Device")
            .field("options", &self.options)
            .finish_non_exhaustive()
    }
}

impl Shared {
    /// Queue a callback after the work queued so far.
    pub(crate) fn defer(&self, p: Pending) {
        let after = self.queued.load(Ordering::Acquire);
        self.pending
            .lock()
            .unwrap_or_else(|e| e.into_inner())
            .push((after, p));
    }

    fn finished(&self) -> u64 {
        *self.finished.lock().unwrap_or_else(|e| e.into_inner())
    }

    /// Run `job` on the worker thread after the work queued before it;
    /// its index.
    pub(crate) fn enqueue(self: &Arc<Self>, job: Job) -> u64 {
        let mut jobs = self.jobs.lock().unwrap_or_else(|e| e.into_inner());
        let index = self.queued.fetch_add(1, Ordering::AcqRel) + 1;
        let shared = self.clone();
        let run: Box<dyn FnOnce() + Send> = Box::new(move || {
            let result = std::panic::catch_unwind(std::panic::AssertUnwindSafe(|| job(&shared)));
            let error = match result {
                Ok(Ok(())) => None,
                Ok(Err(e)) => Some(e),
                Err(_) => Some("internal error: the work panicked (a wgsim bug)".to_string()),
            };
            if let Some(e) = error {
                shared
                    .late_errors
                    .lock()
                    .unwrap_or_else(|e| e.into_inner())
                    .push(e);
            }
            *shared.finished.lock().unwrap_or_else(|e| e.into_inner()) = index;
            shared.finished_changed.notify_all();
        });
        let sender = jobs.get_or_insert_with(|| {
            let (tx, rx) = std::sync::mpsc::channel::<Box<dyn FnOnce() + Send>>();
            // Without a thread (spawning failed) the receiver is gone and
            // the work runs on the caller's thread (below).
            let _ = std::thread::Builder::new()
                .name("wgsim-wgpu queue".into())
                .spawn(move || {
                    for job in rx {
                        job();
                    }
                });
            tx
        });
        if let Err(std::sync::mpsc::SendError(run)) = sender.send(run) {
            // The worker is gone: run the work on this thread.
            *jobs = None;
            drop(jobs);
            run();
        }
        index
    }

    /// Block until the work up to `index` has finished.
    pub(crate) fn wait(&self, index: u64) {
        let mut finished = self.finished.lock().unwrap_or_else(|e| e.into_inner());
        while *finished < index {
            finished = self
                .finished_changed
                .wait(finished)
                .unwrap_or_else(|e| e.into_inner());
        }
    }

    /// Report the errors of work that ran, then run the callbacks whose
    /// work has finished, in the order they were queued (and any they
    /// queue in turn).
    pub(crate) fn run_pending(&self) {
        let late = std::mem::take(&mut *self.late_errors.lock().unwrap_or_else(|e| e.into_inner()));
        for e in late {
            self.errors.validation(e);
        }
        loop {
            let finished = self.finished();
            let ready: Vec<Pending> = {
                let mut pending = self.pending.lock().unwrap_or_else(|e| e.into_inner());
                let (ready, waiting): (Vec<_>, Vec<_>) = std::mem::take(&mut *pending)
                    .into_iter()
                    .partition(|(after, _)| *after <= finished);
                *pending = waiting;
                ready.into_iter().map(|(_, p)| p).collect()
            };
            if ready.is_empty() {
                return;
            }
            for p in ready {
                p();
            }
        }
    }
}

/// Every live device, for `Instance::poll_all`.
pub(crate) static DEVICES: Mutex<Vec<Weak<Shared>>> = Mutex::new(Vec::new());

/// Run every live device's ready callbacks; with `wait`, after its
/// queued work has finished.
pub(crate) fn poll_all(wait: bool) {
    let live: Vec<Arc<Shared>> = {
        let mut devices = DEVICES.lock().unwrap_or_else(|e| e.into_inner());
        devices.retain(|d| d.strong_count() > 0);
        devices.iter().filter_map(Weak::upgrade).collect()
    };
    for d in live {
        if wait {
            d.wait(d.queued.load(Ordering::Acquire));
        }
        d.run_pending();
    }
}

/// The adapter (and every device) describes itself so; its subgroups are
/// its warps of `warp_size` lanes (none below 4).
pub(crate) fn info(warp_size: usize) -> wgpu::AdapterInfo {
    let subgroup = if warp_size >= 4 { warp_size as u32 } else { 0 };
    wgpu::AdapterInfo {
        name: "wgsim virtual GPU".into(),
        vendor: 0,
        device: 0,
        device_type: wgpu::DeviceType::Cpu,
        device_pci_bus_id: String::new(),
        driver: "wgsim".into(),
        driver_info: format!("wgsim {}", env!("CARGO_PKG_VERSION")),
        // There is no `Backend::Custom`.
        backend: wgpu::Backend::Noop,
        subgroup_min_size: subgroup,
        subgroup_max_size: subgroup,
        transient_saves_memory: None,
        limit_bucket: None,
    }
}
