//! Where a device's errors go: the innermost error scope of the calling
//! thread whose filter matches, else the uncaptured-error handler (by
//! default a panic with the message, as wgpu's own default handler).

use std::collections::HashMap;
use std::sync::{Arc, Mutex};
use std::thread::ThreadId;

/// An object of a call that failed validation.
pub(crate) trait Invalid {
    fn invalid() -> Self;
}

/// How a message names an object: `the KIND` without a label, else
/// ``KIND `LABEL` ``.
pub(crate) fn named(kind: &str, label: &str) -> String {
    if label.is_empty() {
        format!("the {kind}")
    } else {
        format!("{kind} `{label}`")
    }
}

/// A validation error's message, as the error's source.
#[derive(Debug)]
pub(crate) struct Message(pub String);

impl std::fmt::Display for Message {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str(&self.0)
    }
}

impl std::error::Error for Message {}

struct Scope {
    filter: wgpu::ErrorFilter,
    error: Option<wgpu::Error>,
}

#[derive(Default)]
struct State {
    /// Error scopes are per thread, as in wgpu.
    scopes: HashMap<ThreadId, Vec<Scope>>,
    handler: Option<Arc<dyn wgpu::UncapturedErrorHandler>>,
}

/// A device's error scopes and uncaptured-error handler.
#[derive(Default)]
pub(crate) struct ErrorSink {
    state: Mutex<State>,
}

impl std::fmt::Debug for ErrorSink {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str("ErrorSink")
    }
}

/// `Err(message)` of a call, for [`ErrorSink::validation`].
pub(crate) type Checked<T> = Result<T, String>;

impl ErrorSink {
    fn lock(&self) -> std::sync::MutexGuard<'_, State> {
        self.state.lock().unwrap_or_else(|e| e.into_inner())
    }

    pub(crate) fn set_handler(&self, handler: Arc<dyn wgpu::UncapturedErrorHandler>) {
        self.lock().handler = Some(handler);
    }

    pub(crate) fn push(&self, filter: wgpu::ErrorFilter) -> u32 {
        let mut state = self.lock();
        let scopes = state.scopes.entry(std::thread::current().id()).or_default();
        scopes.push(Scope {
            filter,
            error: None,
        });
        u32::try_from(scopes.len() - 1).unwrap_or(u32::MAX)
    }

    /// Pop scope `index` of this thread: its first error. Popping out of
    /// order or with no scope is a programming error wgpu panics on; here
    /// it is reported as a validation error (and gives `None`).
    pub(crate) fn pop(&self, index: u32) -> Option<wgpu::Error> {
        let popped = {
            let mut state = self.lock();
            let scopes = state.scopes.entry(std::thread::current().id()).or_default();
            if scopes.len().checked_sub(1) == Some(index as usize) {
                Ok(scopes.pop().and_then(|s| s.error))
            } else if scopes.is_empty() {
                Err("pop_error_scope: this thread has no error scope to pop (error scopes are per thread)".to_string())
            } else {
                Err(format!(
                    "pop_error_scope: scope {index} popped while scope {} is the innermost (pop in reverse order)",
                    scopes.len() - 1
                ))
            }
        };
        match popped {
            Ok(error) => error,
            Err(message) => {
                self.validation(message);
                None
            }
        }
    }

    /// Report a validation error with `message`.
    pub(crate) fn validation(&self, message: String) {
        self.report(wgpu::Error::Validation {
            description: message.clone(),
            source: Box::new(Message(message)),
        });
    }

    /// Report `result`'s error, if any, and give its value.
    pub(crate) fn check<T>(&self, result: Checked<T>) -> Option<T> {
        match result {
            Ok(v) => Some(v),
            Err(message) => {
                self.validation(message);
                None
            }
        }
    }

    fn report(&self, error: wgpu::Error) {
        let handler = {
            let mut state = self.lock();
            let scopes = state.scopes.entry(std::thread::current().id()).or_default();
            let wanted = match error {
                wgpu::Error::Validation { .. } => wgpu::ErrorFilter::Validation,
                wgpu::Error::OutOfMemory { .. } => wgpu::ErrorFilter::OutOfMemory,
                wgpu::Error::Internal { .. } => wgpu::ErrorFilter::Internal,
            };
            if let Some(scope) = scopes.iter_mut().rev().find(|s| s.filter == wanted) {
                scope.error.get_or_insert(error);
                return;
            }
            state.handler.clone()
        };
        // No lock is held while the handler runs: it may call the device.
        match handler {
            Some(h) => h(error),
            // wgpu's default: a panic, unless one is unwinding (a panic in
            // a pass's `Drop` while unwinding would abort).
            None if std::thread::panicking() => eprintln!("wgsim-wgpu: {error}"),
            None => panic!("wgsim-wgpu: uncaptured error: {error}"),
        }
    }
}
