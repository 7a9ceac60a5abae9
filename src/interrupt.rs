//! Ctrl-C: the first one asks the running dispatch or render to stop
//! (it ends with an error at the next loop iteration, workgroup, vertex
//! warp or tile, and no output file is written); a second one, for a
//! run that does not stop, exits at once with status 130.

use std::sync::{Arc, OnceLock};
use wgsim_vm::exec::{Stop, StopReason};

static STOP: OnceLock<Arc<Stop>> = OnceLock::new();

/// The process's stop request, set by Ctrl-C (the handler is installed
/// on the first call).
pub(crate) fn stop() -> Arc<Stop> {
    STOP.get_or_init(|| {
        let stop = Arc::new(Stop::new());
        let handler_stop = stop.clone();
        // Without a handler (none can be installed), Ctrl-C ends the
        // process as it would anyway.
        let _ = ctrlc::set_handler(move || {
            if handler_stop.reason() == Some(StopReason::Interrupted) {
                eprintln!("\ninterrupted again: exiting");
                std::process::exit(130);
            }
            eprintln!("\ninterrupted: stopping (Ctrl-C again to exit now)");
            handler_stop.request(StopReason::Interrupted);
        });
        stop
    })
    .clone()
}

/// Whether Ctrl-C was pressed.
pub(crate) fn interrupted() -> bool {
    STOP.get()
        .is_some_and(|s| s.reason() == Some(StopReason::Interrupted))
}
