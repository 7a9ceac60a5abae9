//! Errors of the runtime: each names the place (binding, entry point,
//! invocation, source line) it is about.

use std::fmt;
use wgsim_vm::bytecode::{IoBinding, MemoryKind, Program, SourceLoc, Stage};
use wgsim_vm::exec::Trap;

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
    /// The entry point is not of the stage the command runs.
    WrongStage { entry: String, stage: Stage },
    /// A request beyond one of WebGPU's default limits.
    Limit { what: String, value: u64, limit: u64 },
    /// An input the runtime cannot provide for this stage.
    UnsupportedInput {
        entry: String,
        name: String,
        binding: IoBinding,
    },
    /// The VM stopped the program.
    Trap {
        entry: String,
        /// `global_invocation_id` of the invocation (compute), when known.
        invocation: Option<[u32; 3]>,
        file: String,
        loc: SourceLoc,
        trap: Box<Trap>,
    },
}

impl RuntimeError {
    /// Attach the program's names and the source location to a VM trap.
    pub fn from_trap(program: &Program, trap: Trap, invocation: Option<[u32; 3]>) -> Self {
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
    }
}

impl fmt::Display for RuntimeError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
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
            RuntimeError::Limit { what, value, limit } => {
                write!(f, "{what} is {value}, beyond WebGPU's limit of {limit}")
            }
            RuntimeError::WrongStage { entry, stage } => {
                write!(f, "entry point `{entry}` is a {stage:?} shader, not a compute shader")
            }
            RuntimeError::UnsupportedInput { entry, name, binding } => {
                write!(f, "entry point `{entry}`: input `{name}` ({binding:?}) is not available here")
            }
            RuntimeError::Trap { entry, invocation, file, loc, trap } => {
                write!(f, "{file}:{}:{}: entry point `{entry}`", loc.line, loc.column)?;
                if let Some([x, y, z]) = invocation {
                    write!(f, ", invocation global_invocation_id = ({x}, {y}, {z})")?;
                }
                write!(f, ": {trap}")
            }
        }
    }
}

impl std::error::Error for RuntimeError {}
