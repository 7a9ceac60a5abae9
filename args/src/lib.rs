//! The command-line arguments that several front ends share, and what they
//! parse into.
//!
//! `wgsim compute`, `render`, `disasm`, `debug` and `conform` take the same
//! shader, resource and accuracy arguments; the DAP server (`wgsim dap`)
//! accepts every `wgsim debug` option in a `launch` request and parses it
//! with the same clap parser. So the clap definitions and the functions
//! that turn them into programs, buffers, render options and debugging
//! sessions live here, where the `wgsim` binary, the `wgsim-dap` crate and
//! the conformance crate can all use them; the help text clap prints comes
//! from the doc comments of these structs and is part of the interface.
//!
//! Modules, front to back: [`shader`] (a WGSL file compiled, entry points
//! picked, overrides applied), [`resources`] (buffers, dispatch sizes,
//! target sizes), [`accuracy`] (the accuracy knobs of a render) and
//! [`debug`] (`wgsim debug`'s arguments and the session they select, built
//! from the other three); [`conform`] holds `wgsim conform`'s arguments,
//! which the conformance crate runs, and [`fuzz`] `wgsim fuzz`'s. Errors are the messages shown to the user, as
//! `String`s naming the flag at fault.

// The doc comments of the arguments are clap's help text (`X[,Y[,Z]]`),
// not rustdoc links.
#![allow(rustdoc::broken_intra_doc_links)]

pub mod accuracy;
pub mod conform;
pub mod debug;
pub mod fuzz;
pub mod limits;
pub mod progress_bar;
pub mod resources;
pub mod shader;

pub use accuracy::AccuracyArgs;
pub use debug::{build_debugger, DebugArgs};
pub use limits::{DebugLimitArgs, LimitArgs};
pub use resources::{parse_buffer, parse_dispatch, parse_size};
pub use shader::{bare_programs, compile_options, load, parse_module, ShaderArgs};
