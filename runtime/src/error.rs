//! Errors of the runtime: each names the place (binding, entry point,
//! invocation, source line) it is about.

use std::fmt;
use wgsim_vm::bytecode::{IoBinding, MemoryKind, Program, SourceLoc, Stage};
use wgsim_vm::exec::{StopReason, Trap, TrapKind};

/// The invocation an error happened in.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Invocation {
    /// A compute invocation, by `global_invocation_id`.
    Compute([u32; 3]),
    /// A vertex shader invocation: `vertex_index` of `instance_index`.
    Vertex { index: u32, instance: u32 },
    /// A fragment shader invocation at framebuffer pixel `(x, y)`.
    Fragment { x: u32, y: u32 },
}

impl fmt::Display for Invocation {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match *self {
            Invocation::Compute([x, y, z]) => {
                write!(f, "invocation global_invocation_id = ({x}, {y}, {z})")
            }
            Invocation::Vertex { index, instance } => {
                write!(f, "vertex {index} of instance {instance}")
            }
            Invocation::Fragment { x, y } => write!(f, "the fragment at pixel ({x}, {y})"),
        }
    }
}

/// An error while running a program.
#[derive(Clone, Debug, PartialEq)]
pub enum RuntimeError {
    /// The shader declares a binding nobody provided.
    MissingBinding {
        group: u32,
        binding: u32,
        name: String,
        type_name: String,
        kind: MemoryKind,
    },
    /// A provided buffer is smaller than the shader's type.
    BufferTooSmall {
        group: u32,
        binding: u32,
        name: String,
        type_name: String,
        size: usize,
        min_size: usize,
    },
    /// A binding of 0 bytes, or a storage binding that is not whole
    /// 4-byte words (WebGPU's binding size rules).
    BadBindingSize {
        group: u32,
        binding: u32,
        name: String,
        size: usize,
    },
    /// The entry point is not of the stage the command runs.
    WrongStage { entry: String, stage: Stage },
    /// A request beyond one of the limits of [`crate::limits`].
    Limit {
        what: String,
        value: u64,
        limit: crate::limits::Limit,
    },
    /// An input the runtime cannot provide for this stage.
    UnsupportedInput {
        entry: String,
        name: String,
        binding: IoBinding,
    },
    /// The render pipeline got a program of another stage.
    ExpectedStage {
        entry: String,
        stage: Stage,
        expected: Stage,
    },
    /// A bare shader (drawn without a scene) uses a resource binding.
    UnboundResource {
        file: String,
        entry: String,
        group: u32,
        binding: u32,
        name: String,
        type_name: String,
    },
    /// A render-pipeline shader lacks an output the pipeline needs.
    MissingOutput {
        file: String,
        entry: String,
        /// What is missing, as "a @builtin(position) `vec4<f32>` output".
        what: String,
    },
    /// A fragment input that the vertex stage does not provide.
    InterfaceMismatch {
        file: String,
        entry: String,
        name: String,
        location: u32,
        message: String,
    },
    /// Unsupported render state (target size, warp size).
    Render { message: String },
    /// A scene file is wrong at `line:column` (0 when the place is the
    /// whole file).
    Scene {
        file: String,
        line: usize,
        column: usize,
        message: String,
    },
    /// An output file could not be written (see [`crate::output`]).
    Output { path: String, message: String },
    /// The run was asked to stop (a timeout, Ctrl-C) between two pieces
    /// of work; `done` says how far it got ("12 of 4096 workgroups").
    Stopped { reason: StopReason, done: String },
    /// The VM stopped the program.
    Trap {
        entry: String,
        /// The invocation (the first lane active in the warp), when known.
        invocation: Option<Invocation>,
        file: String,
        loc: SourceLoc,
        trap: Box<Trap>,
    },
}

impl RuntimeError {
    /// Attach the program's names and the source location to a VM trap.
    pub fn from_trap(program: &Program, trap: Trap, invocation: Option<Invocation>) -> Self {
        let loc = program
            .debug
            .locs
            .get(trap.pc as usize)
            .copied()
            .unwrap_or_default();
        RuntimeError::Trap {
            entry: program.entry.clone(),
            invocation,
            file: program.debug.file.clone(),
            loc,
            trap: Box::new(trap),
        }
    }
}

fn space(kind: MemoryKind) -> &'static str {
    match kind {
        MemoryKind::Uniform => "uniform",
        MemoryKind::Storage { read_only: true } => "storage, read",
        MemoryKind::Storage { read_only: false } => "storage, read_write",
        MemoryKind::Workgroup => "workgroup",
        MemoryKind::Immediate => "immediate",
    }
}

impl fmt::Display for RuntimeError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            RuntimeError::MissingBinding { name, type_name, kind: MemoryKind::Immediate, .. } => write!(
                f,
                "the shader needs var<immediate> {name}: {type_name}, but no immediate data is set \
                 (give it with --immediates FILE, or `immediates` in the scene's draw or pass)"
            ),
            RuntimeError::BufferTooSmall { group, name, type_name, size, min_size, .. }
                if *group == wgsim_vm::bytecode::IMMEDIATE_DATA.0 =>
            {
                write!(
                    f,
                    "the immediate data is {size} bytes, but var<immediate> {name}: {type_name} \
                     needs at least {min_size}"
                )
            }
            RuntimeError::MissingBinding { group, binding, name, type_name, kind } => {
                let flag = if *kind == MemoryKind::Uniform { "--uniform" } else { "--buffer" };
                write!(
                    f,
                    "the shader needs @group({group}) @binding({binding}) var<{}> {name}: {type_name}, \
                     but nothing is bound there (give it with {flag} {group}:{binding}...)",
                    space(*kind)
                )
            }
            RuntimeError::BufferTooSmall { group, binding, name, type_name, size, min_size } => write!(
                f,
                "the buffer at @group({group}) @binding({binding}) ({name}: {type_name}) is {size} bytes, \
                 but its type needs at least {min_size}"
            ),
            RuntimeError::BadBindingSize { group, binding, name, size } => write!(
                f,
                "the buffer at @group({group}) @binding({binding}) ({name}) is {size} bytes: \
                 a binding must be at least 4 bytes, and a storage binding a multiple of 4"
            ),
            RuntimeError::Limit { what, value, limit } => {
                write!(f, "{what} is {value}, beyond {limit}")
            }
            RuntimeError::WrongStage { entry, stage } => {
                write!(f, "entry point `{entry}` is a {stage:?} shader, not a compute shader")
            }
            RuntimeError::ExpectedStage { entry, stage, expected } => {
                write!(f, "entry point `{entry}` is a {stage:?} shader, not a {expected:?} shader")
            }
            RuntimeError::UnboundResource { file, entry, group, binding, name, type_name } => write!(
                f,
                "{file}: entry point `{entry}` uses @group({group}) @binding({binding}) {name}: {type_name}, \
                 but a bare shader draws without bindings: describe them in a scene file"
            ),
            RuntimeError::MissingOutput { file, entry, what } => {
                write!(f, "{file}: entry point `{entry}` needs {what}")
            }
            RuntimeError::InterfaceMismatch { file, entry, name, location, message } => write!(
                f,
                "{file}: entry point `{entry}`: input `{name}` at @location({location}): {message}"
            ),
            RuntimeError::Render { message } => write!(f, "{message}"),
            RuntimeError::Scene { file, line: 0, message, .. } => write!(f, "{file}: {message}"),
            RuntimeError::Scene { file, line, column, message } => {
                write!(f, "{file}:{line}:{column}: {message}")
            }
            RuntimeError::Output { path, message } => write!(f, "cannot write {path}: {message}"),
            RuntimeError::UnsupportedInput { entry, name, binding } => {
                write!(f, "entry point `{entry}`: input `{name}` ({binding:?}) is not available here")
            }
            RuntimeError::Stopped { reason, done } => write!(f, "{}, after {done}", stopped(*reason)),
            RuntimeError::Trap { entry, invocation, file, loc, trap } => {
                write!(f, "{file}:{}:{}: entry point `{entry}`", loc.line, loc.column)?;
                if let Some(invocation) = invocation {
                    write!(f, ", {invocation}")?;
                }
                match trap.kind {
                    TrapKind::BudgetExceeded { budget } => write!(
                        f,
                        ": ran more than {budget} instructions and was still looping in the loop \
                         at line {} (an endless loop? --max-steps sets the limit, 0 for none)",
                        loc.line
                    ),
                    TrapKind::Stopped(reason) => write!(f, ": {}", stopped(reason)),
                    _ => write!(f, ": {trap}"),
                }
            }
        }
    }
}

/// How a stop of `reason` reads.
fn stopped(reason: StopReason) -> &'static str {
    match reason {
        StopReason::Timeout => "stopped: the run took longer than its time limit (--timeout)",
        StopReason::Interrupted => "stopped: interrupted",
    }
}

impl RuntimeError {
    /// `Err(Limit)` when `value` is beyond `limit`.
    pub fn check_limit(
        limit: crate::limits::Limit,
        what: impl FnOnce() -> String,
        value: u64,
    ) -> Result<(), RuntimeError> {
        if value > limit.max {
            Err(RuntimeError::Limit {
                what: what(),
                value,
                limit,
            })
        } else {
            Ok(())
        }
    }

    /// `Err(Stopped)` if `stop` was requested, with how far the run got.
    pub fn check_stop(
        stop: Option<&wgsim_vm::exec::Stop>,
        done: impl FnOnce() -> String,
    ) -> Result<(), RuntimeError> {
        match stop.and_then(|s| s.reason()) {
            None => Ok(()),
            Some(reason) => Err(RuntimeError::Stopped {
                reason,
                done: done(),
            }),
        }
    }
}

impl std::error::Error for RuntimeError {}

impl From<crate::output::OutputError> for RuntimeError {
    fn from(e: crate::output::OutputError) -> RuntimeError {
        RuntimeError::Output {
            path: e.path.display().to_string(),
            message: e.reason,
        }
    }
}
