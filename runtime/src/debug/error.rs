//! The error of setting up a debugging session (a shader that does not
//! compile, an invocation outside the dispatch, a draw that never reaches
//! the pixel): one message, for the front end to print.
//!
//! At the bottom of the debugger's modules with `path`: the session, the
//! graphics capture, probes and the debugger all return it.

use crate::error::RuntimeError;
use std::fmt;

/// An error setting up a debugging session.
#[derive(Clone, Debug, PartialEq)]
pub struct DebugError(pub String);

impl fmt::Display for DebugError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(&self.0)
    }
}

impl std::error::Error for DebugError {}

impl From<RuntimeError> for DebugError {
    fn from(e: RuntimeError) -> Self {
        DebugError(e.to_string())
    }
}
