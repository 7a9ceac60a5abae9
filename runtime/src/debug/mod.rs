//! A source-level debugger for one invocation (compute, vertex or
//! fragment) and its warp: `wgsim debug`, `wgsim dap` and render probes.
//!
//! The modules depend on each other in one direction only, bottom to top
//! (a module names items of the modules before it, never after):
//!
//! 1. [`path`]: variable paths (`p.pos.x`, `a[2]`), plain data.
//! 2. [`error`]: [`DebugError`], the one error of setting a session up.
//! 3. [`syntax`]: the lexer, the token cursor and the path parser.
//! 4. [`value`]: WGSL types and values of one lane, printed in WGSL syntax.
//! 5. [`expr`]: breakpoint conditions, parsed and evaluated on values.
//! 6. [`command`]: the command language.
//! 7. [`scope`]: which variables are in scope at an instruction, with
//!    WGSL's shadowing (the one rule `print`, `info locals`, conditions,
//!    watches, probes and DAP use).
//! 8. [`session`]: the warp, its schedule and its trace.
//! 9. [`graphics`]: sessions on one fragment or vertex of a draw, pixel
//!    histories.
//! 10. [`probe`]: a variable at a line, for every fragment of a render.
//! 11. [`debugger`]: [`Debugger`], the text commands over a session.
//! 12. [`inspect`]: the debugger's state as data, for the DAP server.

pub mod command;
pub mod debugger;
pub mod error;
pub mod expr;
pub mod graphics;
pub mod inspect;
pub mod path;
pub mod probe;
pub mod scope;
pub mod session;
pub mod syntax;
pub mod value;

pub use debugger::{Breakpoint, Debugger, Reply, Watch, MAX_STEPS_PER_COMMAND};
pub use error::DebugError;
