//! Debugger command lines -> `Debugger::execute`, one line at a time.
//!
//! Each input runs on fresh sessions (so runs are independent and
//! deterministic) of the three compute shaders of `tests/debug/`, set up as
//! `tests/debug.rs` sets them up: `loop.wgsl` (a loop, a divergent `if`
//! and an inlined call; global id 3, warps of 8), `shared.wgsl`
//! (workgroup memory and a barrier; global id 13 of two workgroups, warps
//! of 4) and `nan.wgsl` (a NaN in lane 2; global id 2, warps of 4). Every
//! command may be refused with an error; none may panic or hang.

#![no_main]

use libfuzzer_sys::fuzz_target;
use std::sync::OnceLock;
use wgsim_compiler::{compile, CompileOptions, ShaderModule};
use wgsim_runtime::compute::Buffer;
use wgsim_runtime::debug::session::Session;
use wgsim_runtime::debug::Debugger;
use wgsim_vm::bytecode::Program;

/// The most command lines of one input that are run.
const MAX_LINES: usize = 64;

/// One debugging set-up: a shader, its dispatch and the invocation followed.
struct Setup {
    file: &'static str,
    source: &'static str,
    buffer_bytes: usize,
    groups: [u32; 3],
    warp_size: usize,
    global_id: [u32; 3],
}

const SETUPS: [Setup; 3] = [
    Setup {
        file: "loop.wgsl",
        source: include_str!("../../tests/debug/loop.wgsl"),
        buffer_bytes: 32,
        groups: [1, 1, 1],
        warp_size: 8,
        global_id: [3, 0, 0],
    },
    Setup {
        file: "shared.wgsl",
        source: include_str!("../../tests/debug/shared.wgsl"),
        buffer_bytes: 64,
        groups: [2, 1, 1],
        warp_size: 4,
        global_id: [13, 0, 0],
    },
    Setup {
        file: "nan.wgsl",
        source: include_str!("../../tests/debug/nan.wgsl"),
        buffer_bytes: 16,
        groups: [1, 1, 1],
        warp_size: 4,
        global_id: [2, 0, 0],
    },
];

/// The shaders of [`SETUPS`], compiled once.
fn programs() -> &'static [Program] {
    static PROGRAMS: OnceLock<Vec<Program>> = OnceLock::new();
    PROGRAMS.get_or_init(|| {
        SETUPS
            .iter()
            .map(|s| {
                let module = ShaderModule::parse(s.file, s.source).expect("a test shader parses");
                compile(&module, None, &CompileOptions::default()).expect("a test shader compiles")
            })
            .collect()
    })
}

/// A fresh debugger over `setup`, stopped before its first instruction.
fn debugger(setup: &Setup, program: &Program) -> Debugger {
    let buffers = [Buffer::zeroed(0, 0, setup.buffer_bytes)];
    let session = Session::new(
        program.clone(),
        &buffers,
        setup.groups,
        setup.warp_size,
        setup.global_id,
    )
    .expect("a test session starts");
    Debugger::new(session, setup.file, setup.source)
}

fuzz_target!(|data: &[u8]| {
    let lines: Vec<String> = data
        .split(|&b| b == b'\n')
        .take(MAX_LINES)
        .map(|l| String::from_utf8_lossy(l).into_owned())
        .collect();
    for (setup, program) in SETUPS.iter().zip(programs()) {
        let mut debugger = debugger(setup, program);
        let _ = debugger.banner();
        for line in &lines {
            if debugger.execute(line).quit {
                break;
            }
        }
    }
});
