//! WGSL source -> parse and validate -> compile every entry point -> run
//! each compute entry point on zero-filled buffers.
//!
//! Every step may fail with an error; none may panic, abort or hang. Runs
//! are kept small: one or two workgroups, an instruction budget of 20 000
//! per invocation, and buffers of at most 64 KiB each.

#![no_main]

use libfuzzer_sys::fuzz_target;
use wgsim_compiler::{compile, CompileOptions, ShaderModule};
use wgsim_runtime::compute::{dispatch, Buffer, ComputeOptions};
use wgsim_vm::bytecode::{MemoryKind, Program, Stage};

/// The largest buffer bound for a run; a binding needing more is not run.
const MAX_BUFFER_BYTES: u64 = 64 << 10;

/// Elements given to a runtime-sized array at the end of a binding.
const RUNTIME_ELEMENTS: u64 = 4;

/// At most this many entry points of one module are compiled.
const MAX_ENTRY_POINTS: usize = 4;

/// Zero-filled buffers for every uniform and storage binding of `program`,
/// or `None` when one would be over [`MAX_BUFFER_BYTES`].
fn zero_buffers(program: &Program) -> Option<Vec<Buffer>> {
    let mut buffers: Vec<Buffer> = Vec::new();
    for slot in &program.memories {
        let (MemoryKind::Uniform | MemoryKind::Storage { .. }, Some((group, binding))) =
            (slot.kind, slot.binding)
        else {
            continue;
        };
        let extra = slot
            .runtime_stride
            .map_or(0, |s| s as u64 * RUNTIME_ELEMENTS);
        let size = (slot.min_size as u64 + extra).max(4).next_multiple_of(4);
        if size > MAX_BUFFER_BYTES {
            return None;
        }
        match buffers
            .iter_mut()
            .find(|b| (b.group, b.binding) == (group, binding))
        {
            Some(b) if b.data.len() as u64 >= size => {}
            Some(b) => b.data.resize(size as usize, 0),
            None => buffers.push(Buffer::zeroed(group, binding, size as usize)),
        }
    }
    Some(buffers)
}

fuzz_target!(|data: &[u8]| {
    let Ok(source) = std::str::from_utf8(data) else {
        return;
    };
    let Ok(module) = ShaderModule::parse("fuzz.wgsl", source) else {
        return;
    };
    let options = CompileOptions::default();
    let entries = module.entry_points();
    if entries.len() != 1 {
        // No entry point, or several and none chosen: an error, not a panic.
        let _ = compile(&module, None, &options);
    }
    // The input's length picks the run's shape, so the fuzzer can vary it.
    let groups = [1 + (data.len() as u32 & 1), 1, 1];
    let warp_size = if data.len() & 2 == 0 { 4 } else { 8 };
    let run = ComputeOptions {
        budget: 20_000,
        warp_size,
        ..ComputeOptions::default()
    };
    for (name, stage) in entries.iter().take(MAX_ENTRY_POINTS) {
        let Ok(program) = compile(&module, Some(name), &options) else {
            continue;
        };
        if *stage != Stage::Compute {
            continue;
        }
        let Some(mut buffers) = zero_buffers(&program) else {
            continue;
        };
        let _ = dispatch(&program, &mut buffers, groups, &run);
    }
});
