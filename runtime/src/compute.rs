//! Compute dispatch (WebGPU `dispatchWorkgroups`).
//!
//! Each workgroup is split into warps of `W` lanes in `local_invocation_index`
//! order. The warps of one workgroup share its workgroup memory and run one
//! after the other up to the next barrier, so a run is deterministic and
//! the same for every warp width whenever the shader is free of data races.
//! Workgroups run in order of `workgroup_id` (x fastest).

use crate::error::RuntimeError;
use std::time::{Duration, Instant};
use wgsim_vm::bytecode::{BuiltIn, IoBinding, MemoryKind, Program, Stage};
use wgsim_vm::exec::{ExecOptions, Stats, Status, Warp, DEFAULT_BUDGET};

/// A buffer bound at `@group(group) @binding(binding)`.
#[derive(Clone, Debug, PartialEq)]
pub struct Buffer {
    pub group: u32,
    pub binding: u32,
    pub data: Vec<u8>,
}

impl Buffer {
    /// A zero-filled buffer of `size` bytes.
    pub fn zeroed(group: u32, binding: u32, size: usize) -> Buffer {
        Buffer {
            group,
            binding,
            data: vec![0; size],
        }
    }

    /// A buffer holding `words` (little-endian).
    pub fn from_u32(group: u32, binding: u32, words: &[u32]) -> Buffer {
        let data = words.iter().flat_map(|w| w.to_le_bytes()).collect();
        Buffer {
            group,
            binding,
            data,
        }
    }

    /// The contents as little-endian 32-bit words (a trailing partial word is
    /// zero-padded).
    pub fn words(&self) -> Vec<u32> {
        self.data
            .chunks(4)
            .map(|c| {
                let mut w = [0u8; 4];
                w[..c.len()].copy_from_slice(c);
                u32::from_le_bytes(w)
            })
            .collect()
    }
}

/// Knobs of a dispatch.
#[derive(Clone, Copy, Debug)]
pub struct ComputeOptions {
    /// Lanes per warp (1, 2, 4, 8, 16, 32 or 64).
    pub warp_size: usize,
    /// Instruction budget per warp.
    pub budget: u64,
    /// Count instructions per pc (for `--stats` hot spots).
    pub profile: bool,
}

impl Default for ComputeOptions {
    fn default() -> Self {
        ComputeOptions {
            warp_size: 32,
            budget: DEFAULT_BUDGET,
            profile: false,
        }
    }
}

/// What a dispatch did.
#[derive(Clone, Debug, Default)]
pub struct ComputeReport {
    pub stats: Stats,
    pub invocations: u64,
    pub workgroups: u64,
    pub elapsed: Duration,
}

/// Run `program` (a compute entry point) over `groups` workgroups.
/// `buffers` must hold every buffer the program binds; they are read and
/// written in place.
pub fn dispatch(
    program: &Program,
    buffers: &mut [Buffer],
    groups: [u32; 3],
    options: &ComputeOptions,
) -> Result<ComputeReport, RuntimeError> {
    let started = Instant::now();
    if program.stage != Stage::Compute {
        return Err(RuntimeError::WrongStage {
            entry: program.entry.clone(),
            stage: program.stage,
        });
    }
    // Which buffer backs each memory slot (None: workgroup memory).
    let mut backing: Vec<Option<usize>> = Vec::with_capacity(program.memories.len());
    let mut workgroup_size = 0usize;
    for slot in &program.memories {
        match (slot.kind, slot.binding) {
            (MemoryKind::Workgroup, _) | (_, None) => {
                workgroup_size = workgroup_size.max(slot.min_size as usize);
                backing.push(None);
            }
            (_, Some((g, b))) => {
                let found = buffers
                    .iter()
                    .position(|buf| buf.group == g && buf.binding == b);
                let Some(i) = found else {
                    return Err(RuntimeError::MissingBinding {
                        group: g,
                        binding: b,
                        name: slot.name.clone(),
                        type_name: slot.type_name.clone(),
                        kind: slot.kind,
                    });
                };
                if buffers[i].data.len() < slot.min_size as usize {
                    return Err(RuntimeError::BufferTooSmall {
                        group: g,
                        binding: b,
                        name: slot.name.clone(),
                        type_name: slot.type_name.clone(),
                        size: buffers[i].data.len(),
                        min_size: slot.min_size as usize,
                    });
                }
                backing.push(Some(i));
            }
        }
    }

    let w = options.warp_size;
    let [sx, sy, sz] = program.workgroup_size;
    let wg_invocations = (sx * sy * sz) as usize;
    let warps_per_group = wg_invocations.div_ceil(w);
    let trap = |e: wgsim_vm::exec::Trap| RuntimeError::from_trap(program, e, None);
    let mut warps: Vec<Warp> = (0..warps_per_group)
        .map(|_| Warp::new(program, w))
        .collect::<Result<_, _>>()
        .map_err(trap)?;
    let mut shared = vec![0u8; workgroup_size];
    let exec_options = ExecOptions {
        budget: options.budget,
        step_limit: None,
        profile: options.profile,
    };

    let mut report = ComputeReport::default();
    let [gx, gy, gz] = groups;
    for wz in 0..gz {
        for wy in 0..gy {
            for wx in 0..gx {
                shared.fill(0);
                let wg = [wx, wy, wz];
                for (k, warp) in warps.iter_mut().enumerate() {
                    let first = k * w;
                    let lanes = w.min(wg_invocations - first);
                    warp.start(if lanes >= 64 { !0 } else { (1u64 << lanes) - 1 });
                    for input in &program.inputs {
                        for lane in 0..w {
                            let index = (first + lane.min(lanes - 1)) as u32;
                            let local = [index % sx, (index / sx) % sy, index / (sx * sy)];
                            let value: [u32; 3] = match input.binding {
                                IoBinding::BuiltIn(BuiltIn::LocalInvocationId) => local,
                                IoBinding::BuiltIn(BuiltIn::LocalInvocationIndex) => [index, 0, 0],
                                IoBinding::BuiltIn(BuiltIn::GlobalInvocationId) => {
                                    [wx * sx + local[0], wy * sy + local[1], wz * sz + local[2]]
                                }
                                IoBinding::BuiltIn(BuiltIn::WorkgroupId) => wg,
                                IoBinding::BuiltIn(BuiltIn::NumWorkgroups) => groups,
                                _ => {
                                    return Err(RuntimeError::UnsupportedInput {
                                        entry: program.entry.clone(),
                                        name: input.name.clone(),
                                        binding: input.binding,
                                    })
                                }
                            };
                            for c in 0..input.components.min(3) {
                                warp.reg_mut(input.first.offset(c))[lane] = value[c as usize];
                            }
                        }
                    }
                }
                run_workgroup(
                    program,
                    &mut warps,
                    buffers,
                    &backing,
                    &mut shared,
                    &exec_options,
                )
                .map_err(|(k, e)| {
                    let local_index = k * w + e.lane.unwrap_or(0);
                    let local = local_index as u32;
                    let id = [
                        wx * sx + local % sx,
                        wy * sy + (local / sx) % sy,
                        wz * sz + local / (sx * sy),
                    ];
                    RuntimeError::from_trap(program, e, Some(id))
                })?;
                report.workgroups += 1;
                report.invocations += wg_invocations as u64;
            }
        }
    }
    for warp in &mut warps {
        report.stats.merge(&warp.take_stats());
    }
    report.elapsed = started.elapsed();
    Ok(report)
}

/// Run every warp of one workgroup to the end, synchronising at barriers.
/// On a trap, returns the index of the warp that trapped.
fn run_workgroup(
    program: &Program,
    warps: &mut [Warp],
    buffers: &mut [Buffer],
    backing: &[Option<usize>],
    shared: &mut [u8],
    options: &ExecOptions,
) -> Result<(), (usize, wgsim_vm::exec::Trap)> {
    let mut done = vec![false; warps.len()];
    // Borrow each backing buffer once, in slot order.
    let mut by_buffer: Vec<Option<&mut [u8]>> = buffers
        .iter_mut()
        .map(|b| Some(b.data.as_mut_slice()))
        .collect();
    let mut shared_slot = Some(shared);
    let mut memories: Vec<&mut [u8]> = Vec::with_capacity(backing.len());
    for b in backing {
        let m = match b {
            Some(i) => by_buffer[*i].take(),
            None => shared_slot.take(),
        };
        memories.push(m.unwrap_or_default());
    }
    loop {
        let mut all_done = true;
        for (k, warp) in warps.iter_mut().enumerate() {
            if done[k] {
                continue;
            }
            match warp
                .run(program, &mut memories, options)
                .map_err(|e| (k, e))?
            {
                Status::Done => done[k] = true,
                Status::Barrier | Status::Paused => all_done = false,
            }
        }
        if all_done {
            return Ok(());
        }
    }
}
