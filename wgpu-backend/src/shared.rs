//! What a device's objects share: its settings, its error sink and the
//! callbacks `poll` runs; and the adapter's description.

use crate::error::ErrorSink;
use crate::Options;
use std::sync::atomic::{AtomicBool, AtomicU64};
use std::sync::{Arc, Mutex, Weak};

/// A callback `poll` runs (never while a lock of the backend is held):
/// a `map_async` completing (or refused), `on_submitted_work_done`.
pub(crate) type Pending = Box<dyn FnOnce() + Send>;

/// What a device's objects share: its settings, its errors and its
/// pending callbacks.
pub(crate) struct Shared {
    pub(crate) options: Options,
    pub(crate) features: wgpu::Features,
    pub(crate) limits: wgpu::Limits,
    pub(crate) errors: ErrorSink,
    pub(crate) pending: Mutex<Vec<Pending>>,
    /// The last submission's index (0: none yet).
    pub(crate) submissions: AtomicU64,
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
    pub(crate) fn defer(&self, p: Pending) {
        self.pending
            .lock()
            .unwrap_or_else(|e| e.into_inner())
            .push(p);
    }

    /// Run the pending callbacks, in the order they were queued (and any
    /// they queue in turn).
    pub(crate) fn run_pending(&self) {
        loop {
            let batch =
                std::mem::take(&mut *self.pending.lock().unwrap_or_else(|e| e.into_inner()));
            if batch.is_empty() {
                return;
            }
            for p in batch {
                p();
            }
        }
    }
}

/// Every live device, for `Instance::poll_all`.
pub(crate) static DEVICES: Mutex<Vec<Weak<Shared>>> = Mutex::new(Vec::new());

pub(crate) fn poll_all() {
    let live: Vec<Arc<Shared>> = {
        let mut devices = DEVICES.lock().unwrap_or_else(|e| e.into_inner());
        devices.retain(|d| d.strong_count() > 0);
        devices.iter().filter_map(Weak::upgrade).collect()
    };
    for d in live {
        d.run_pending();
    }
}

/// The adapter (and every device) describes itself so.
pub(crate) fn info() -> wgpu::AdapterInfo {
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
        subgroup_min_size: 0,
        subgroup_max_size: 0,
        transient_saves_memory: None,
        limit_bucket: None,
    }
}
