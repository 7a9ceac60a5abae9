//! Compute dispatch (WebGPU `dispatchWorkgroups`).
//!
//! Each workgroup is split into warps of `W` lanes in `local_invocation_index`
//! order. The warps of one workgroup share its workgroup memory and run one
//! after the other up to the next barrier, so a run is deterministic and
//! the same for every warp width whenever the shader is free of data races
//! and of subgroup operations (a subgroup is a warp: `subgroup_size` is
//! `W`, `subgroup_id` the warp's index in its workgroup).
//! Workgroups run in order of `workgroup_id` (x fastest).

use crate::error::{Invocation, RuntimeError};
use std::sync::atomic::{AtomicU32, Ordering};
use std::time::{Duration, Instant};
use wgsim_vm::bytecode::{BuiltIn, IoBinding, MemoryKind, Program, Stage};
use wgsim_vm::exec::{
    bytes_from_words, words_from_bytes, ExecOptions, Memory, Stats, Status, Warp, DEFAULT_BUDGET,
};
use wgsim_vm::texture::{NoTextures, TextureUnit};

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
        le_words(&self.data)
    }
}

/// `bytes` as little-endian 32-bit words (a trailing partial word is
/// zero-padded).
pub fn le_words(bytes: &[u8]) -> Vec<u32> {
    bytes
        .chunks(4)
        .map(|c| {
            let mut w = [0u8; 4];
            w[..c.len()].copy_from_slice(c);
            u32::from_le_bytes(w)
        })
        .collect()
}

/// Knobs of a dispatch.
#[derive(Clone, Debug)]
pub struct ComputeOptions {
    /// Lanes per warp (1, 2, 4, 8, 16, 32 or 64).
    pub warp_size: usize,
    /// Instruction budget per invocation (a warp from its start to the
    /// program's end); `0` for no limit.
    pub budget: u64,
    /// Stop early once requested (a timeout, Ctrl-C): checked by the VM
    /// where loops iterate and between workgroups.
    pub stop: Option<std::sync::Arc<wgsim_vm::exec::Stop>>,
    /// Counts the workgroups as they finish.
    pub progress: Option<std::sync::Arc<crate::progress::Progress>>,
    /// Count instructions per pc (for `--stats` hot spots).
    pub profile: bool,
    /// Worker threads, each running a contiguous range of workgroups.
    /// With 1 (the default) every run is bit-reproducible; with more, a
    /// shader whose workgroups race on the same memory (non-atomic writes
    /// to one address, or atomics whose returned values depend on order)
    /// may give different results from run to run.
    pub threads: usize,
    /// How float built-ins are computed (`--precision`, `--flush-denormals`).
    pub math: wgsim_vm::precision::MathMode,
    /// The checks made beside running (`--check`). With any, the
    /// workgroups run on one thread, in order, whatever `threads` says:
    /// the checker's reports are the same at every thread count.
    pub checks: crate::check::Checks,
}

impl Default for ComputeOptions {
    fn default() -> Self {
        ComputeOptions {
            warp_size: 32,
            budget: DEFAULT_BUDGET,
            stop: None,
            progress: None,
            profile: false,
            threads: 1,
            math: wgsim_vm::precision::MathMode::default(),
            checks: crate::check::Checks::default(),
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
    /// What `--check races` found (`None` when it was off).
    pub races: Option<crate::check::RaceReport>,
    /// What `--check bounds` found (`None` when it was off).
    pub bounds: Option<crate::check::BoundsReport>,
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
    let binding = bind(program, buffers, groups)?;
    // The VM addresses memories as words: the buffers' own bytes where
    // they are whole aligned words, copies (written back at the end) where not.
    let views: Vec<Words> = buffers
        .iter_mut()
        .map(|b| Words::new(&mut b.data))
        .collect();
    let words: Vec<Memory> = views.iter().map(Words::words).collect();
    let report = dispatch_bound(program, &binding, &words, &NoTextures, groups, options);
    // Buffers are written back even after an error: what ran is kept.
    drop(words);
    for view in views {
        view.finish();
    }
    report
}

/// [`dispatch`] over memories already bound ([`bind_with`]): the buffers'
/// words are `words[i]` for `binding.backing`'s indices, its textures
/// served by `textures`.
pub fn dispatch_bound(
    program: &Program,
    binding: &Binding,
    words: &[Memory],
    textures: &dyn TextureUnit,
    groups: [u32; 3],
    options: &ComputeOptions,
) -> Result<ComputeReport, RuntimeError> {
    let started = Instant::now();
    let Binding {
        backing,
        shared_words,
    } = binding;
    let shared_words = *shared_words;
    let [sx, sy, sz] = program.workgroup_size;
    let warps = (sx * sy * sz).div_ceil(options.warp_size.max(1) as u32) as u64;
    RuntimeError::check_limit(
        crate::limits::MAX_WARP_BYTES,
        || {
            format!(
                "the state of {} worker threads with {warps} warps of {} lanes each",
                options.threads.max(1),
                options.warp_size
            )
        },
        crate::limits::product(&[
            options.threads.max(1) as u64,
            warps,
            Warp::footprint(program, options.warp_size),
        ]),
    )?;
    let [gx, gy, gz] = groups;
    let total = gx as u64 * gy as u64 * gz as u64;
    if let Some(p) = &options.progress {
        p.add_work(total);
    }
    if options.checks.races {
        RuntimeError::check_limit(
            crate::limits::MAX_CHECKED_WORKGROUPS,
            || "the dispatch's workgroups, with --check races".into(),
            total,
        )?;
    }
    let threads = if options.checks.any() {
        1
    } else {
        (options.threads.max(1) as u64).min(total.max(1))
    };
    let job = Job {
        program,
        groups,
        backing,
        words,
        textures,
        shared_words,
        options,
    };
    // Contiguous ranges of workgroups, one per thread.
    let ranges: Vec<std::ops::Range<u64>> = (0..threads)
        .map(|t| total * t / threads..total * (t + 1) / threads)
        .collect();
    let mut checkers = crate::check::Checkers::new(options.checks, program, groups, || {
        backing
            .iter()
            .map(|b| b.map_or(shared_words, |i| words[i].len()))
            .collect()
    });
    if let Some(races) = checkers.as_mut().and_then(|c| c.races.as_mut()) {
        races.add_textures(program, textures);
    }
    let results: Vec<Result<Stats, (u64, RuntimeError)>> = if threads == 1 {
        vec![job.run(ranges[0].clone(), checkers.as_mut())]
    } else {
        std::thread::scope(|scope| {
            let handles: Vec<_> = ranges
                .iter()
                .map(|r| scope.spawn(|| job.run(r.clone(), None)))
                .collect();
            handles
                .into_iter()
                .map(|h| h.join().expect("compute worker panicked"))
                .collect()
        })
    };
    let mut report = ComputeReport::default();
    let mut first_error: Option<(u64, RuntimeError)> = None;
    for r in results {
        match r {
            Ok(stats) => report.stats.merge(&stats),
            Err((at, e)) => {
                if first_error.as_ref().is_none_or(|(a, _)| at < *a) {
                    first_error = Some((at, e));
                }
            }
        }
    }
    if let Some((_, e)) = first_error {
        return Err(e);
    }
    if let Some(checkers) = checkers {
        (report.races, report.bounds) = checkers.finish();
    }
    report.workgroups = total;
    report.invocations = total * (sx * sy * sz) as u64;
    report.elapsed = started.elapsed();
    Ok(report)
}

/// A buffer's bytes as the 32-bit words a [`Memory`] is made of.
enum Words<'a> {
    /// The bytes themselves: whole, 4-byte aligned words on a
    /// little-endian host (what the allocator gives a buffer in practice),
    /// so a dispatch neither copies nor allocates them.
    InPlace(&'a [AtomicU32]),
    /// A copy, written back to the bytes by [`Words::finish`].
    Copied(Vec<AtomicU32>, &'a mut [u8]),
}

impl<'a> Words<'a> {
    fn new(bytes: &'a mut [u8]) -> Words<'a> {
        if cfg!(target_endian = "little") && bytes.len().is_multiple_of(4) {
            // SAFETY: every bit pattern is a valid `u32`.
            let (head, words, tail) = unsafe { bytes.align_to_mut::<u32>() };
            if head.is_empty() && tail.is_empty() {
                // SAFETY: `AtomicU32` has the size, alignment (4, which
                // `align_to_mut` gave `words`) and bit validity of `u32`,
                // and the unique borrow of the bytes is held for `'a`, so
                // nothing else reads or writes them meanwhile.
                let atomics = unsafe { &*(words as *mut [u32] as *const [AtomicU32]) };
                return Words::InPlace(atomics);
            }
        }
        Words::Copied(words_from_bytes(bytes), bytes)
    }

    fn words(&self) -> &[AtomicU32] {
        match self {
            Words::InPlace(words) => words,
            Words::Copied(words, _) => words,
        }
    }

    /// Copy the words back into the bytes (in place: nothing to do).
    fn finish(self) {
        if let Words::Copied(words, bytes) = self {
            bytes_from_words(&words, bytes);
        }
    }
}

/// How a compute program's memory slots are backed in one dispatch.
pub struct Binding {
    /// The buffer (an index into the dispatch's buffers) backing each
    /// memory slot; `None` for workgroup memory.
    pub(crate) backing: Vec<Option<usize>>,
    /// The size of the workgroup memory in 32-bit words.
    pub(crate) shared_words: usize,
}

/// Check `program` and `groups` against WebGPU's limits and find the
/// buffer bound to each of its memory slots.
pub(crate) fn bind(
    program: &Program,
    buffers: &[Buffer],
    groups: [u32; 3],
) -> Result<Binding, RuntimeError> {
    bind_with(program, groups, |g, b| {
        let i = buffers
            .iter()
            .position(|buf| buf.group == g && buf.binding == b)?;
        Some((i, buffers[i].data.len()))
    })
}

/// [`bind`] with the buffers found by `find(group, binding)`: an index
/// (into the words the dispatch is given) and a size in bytes.
pub fn bind_with(
    program: &Program,
    groups: [u32; 3],
    find: impl Fn(u32, u32) -> Option<(usize, usize)>,
) -> Result<Binding, RuntimeError> {
    if program.stage != Stage::Compute {
        return Err(RuntimeError::WrongStage {
            entry: program.entry.clone(),
            stage: program.stage,
        });
    }
    use crate::limits::*;
    let limit = |what: String, value: u64, limit| RuntimeError::check_limit(limit, || what, value);
    for (axis, &n) in ["x", "y", "z"].iter().zip(&groups) {
        limit(
            format!("the dispatch's workgroup count in {axis}"),
            n as u64,
            MAX_COMPUTE_WORKGROUPS_PER_DIMENSION,
        )?;
    }
    let [sx, sy, sz] = program.workgroup_size;
    let entry = &program.entry;
    let size = format!("`{entry}`'s @workgroup_size");
    limit(format!("{size} x"), sx as u64, MAX_COMPUTE_WORKGROUP_SIZE_X)?;
    limit(format!("{size} y"), sy as u64, MAX_COMPUTE_WORKGROUP_SIZE_Y)?;
    limit(format!("{size} z"), sz as u64, MAX_COMPUTE_WORKGROUP_SIZE_Z)?;
    let invocations = sx as u64 * sy as u64 * sz as u64;
    limit(
        format!("`{entry}`'s invocations per workgroup"),
        invocations,
        MAX_COMPUTE_INVOCATIONS_PER_WORKGROUP,
    )?;
    // Which buffer backs each memory slot (None: workgroup memory).
    let mut backing: Vec<Option<usize>> = Vec::with_capacity(program.memories.len());
    let mut workgroup_size = 0usize;
    for slot in &program.memories {
        match (slot.kind, slot.binding) {
            (MemoryKind::Workgroup, _) | (_, None) => {
                workgroup_size = workgroup_size.max(slot.min_size as usize);
                backing.push(None);
            }
            (MemoryKind::Immediate, Some((g, b))) => {
                let (i, size) = find(g, b).ok_or_else(|| RuntimeError::MissingBinding {
                    group: g,
                    binding: b,
                    name: slot.name.clone(),
                    type_name: slot.type_name.clone(),
                    kind: slot.kind,
                })?;
                check_immediates(slot, size)?;
                backing.push(Some(i));
            }
            (kind, Some((g, b))) => {
                let var = || format!("@group({g}) @binding({b}) `{}`", slot.name);
                // The limits count groups and bindings: indices are below them.
                limit(
                    format!("{}'s group count", var()),
                    g as u64 + 1,
                    MAX_BIND_GROUPS,
                )?;
                limit(
                    format!("{}'s binding count", var()),
                    b as u64 + 1,
                    MAX_BINDINGS_PER_BIND_GROUP,
                )?;
                let Some((i, size)) = find(g, b) else {
                    return Err(RuntimeError::MissingBinding {
                        group: g,
                        binding: b,
                        name: slot.name.clone(),
                        type_name: slot.type_name.clone(),
                        kind: slot.kind,
                    });
                };
                if size < slot.min_size as usize {
                    return Err(RuntimeError::BufferTooSmall {
                        group: g,
                        binding: b,
                        name: slot.name.clone(),
                        type_name: slot.type_name.clone(),
                        size,
                        min_size: slot.min_size as usize,
                    });
                }
                if size == 0 || (kind != MemoryKind::Uniform && !size.is_multiple_of(4)) {
                    return Err(RuntimeError::BadBindingSize {
                        group: g,
                        binding: b,
                        name: slot.name.clone(),
                        size,
                    });
                }
                let binding_limit = if kind == MemoryKind::Uniform {
                    MAX_UNIFORM_BUFFER_BINDING_SIZE
                } else {
                    MAX_STORAGE_BUFFER_BINDING_SIZE
                };
                limit(
                    format!("the size of the buffer bound to {}", var()),
                    size as u64,
                    binding_limit,
                )?;
                backing.push(Some(i));
            }
        }
    }

    limit(
        format!("`{entry}`'s workgroup memory (bytes)"),
        workgroup_size as u64,
        MAX_COMPUTE_WORKGROUP_STORAGE_SIZE,
    )?;
    // Inputs this runtime cannot provide are an error before anything runs.
    for input in &program.inputs {
        if !matches!(
            input.binding,
            IoBinding::BuiltIn(
                BuiltIn::LocalInvocationId
                    | BuiltIn::LocalInvocationIndex
                    | BuiltIn::GlobalInvocationId
                    | BuiltIn::WorkgroupId
                    | BuiltIn::NumWorkgroups
                    | BuiltIn::SubgroupSize
                    | BuiltIn::SubgroupInvocationId
                    | BuiltIn::SubgroupId
                    | BuiltIn::NumSubgroups
            )
        ) {
            return Err(RuntimeError::UnsupportedInput {
                entry: program.entry.clone(),
                name: input.name.clone(),
                binding: input.binding,
            });
        }
    }
    Ok(Binding {
        backing,
        shared_words: workgroup_size.div_ceil(4),
    })
}

/// The immediate data (`size` bytes) set for `slot`, a `var<immediate>`:
/// at least its type's size, a multiple of 4 bytes (WebGPU
/// `setImmediates`), within [`crate::limits::MAX_IMMEDIATE_SIZE`].
pub(crate) fn check_immediates(
    slot: &wgsim_vm::bytecode::MemorySlot,
    size: usize,
) -> Result<(), RuntimeError> {
    RuntimeError::check_limit(
        crate::limits::MAX_IMMEDIATE_SIZE,
        || "the immediate data's size (bytes)".into(),
        size as u64,
    )?;
    if !size.is_multiple_of(4) {
        return Err(RuntimeError::Render {
            message: format!(
                "the immediate data is {size} bytes: WebGPU sets immediates in multiples of 4 bytes"
            ),
        });
    }
    if size < slot.min_size as usize {
        return Err(RuntimeError::BufferTooSmall {
            group: wgsim_vm::bytecode::IMMEDIATE_DATA.0,
            binding: wgsim_vm::bytecode::IMMEDIATE_DATA.1,
            name: slot.name.clone(),
            type_name: slot.type_name.clone(),
            size,
            min_size: slot.min_size as usize,
        });
    }
    Ok(())
}

/// What every worker thread of one dispatch shares.
struct Job<'a> {
    program: &'a Program,
    groups: [u32; 3],
    backing: &'a [Option<usize>],
    words: &'a [Memory<'a>],
    textures: &'a dyn TextureUnit,
    shared_words: usize,
    options: &'a ComputeOptions,
}

impl Job<'_> {
    /// Run the workgroups with linear indices in `range` (x fastest). On an
    /// error, returns the index of the workgroup it happened in.
    fn run(
        &self,
        range: std::ops::Range<u64>,
        mut checks: Option<&mut crate::check::Checkers>,
    ) -> Result<Stats, (u64, RuntimeError)> {
        let program = self.program;
        let w = self.options.warp_size;
        let [sx, sy, sz] = program.workgroup_size;
        let wg_invocations = (sx * sy * sz) as usize;
        let mut warps: Vec<Warp> = (0..wg_invocations.div_ceil(w))
            .map(|_| {
                Warp::new(program, w).map(|mut warp| {
                    warp.set_math_mode(self.options.math);
                    warp
                })
            })
            .collect::<Result<_, _>>()
            .map_err(|e| (range.start, RuntimeError::from_trap(program, e, None)))?;
        let shared: Vec<AtomicU32> = (0..self.shared_words).map(|_| AtomicU32::new(0)).collect();
        let memories: Vec<Memory> = self
            .backing
            .iter()
            .map(|b| match b {
                Some(i) => self.words[*i],
                None => &shared[..],
            })
            .collect();
        let exec_options = ExecOptions {
            budget: self.options.budget,
            step_limit: None,
            profile: self.options.profile,
            stop: self.options.stop.clone(),
        };
        let [gx, gy, _] = self.groups;
        let ids = LocalIds::new(program, w);
        let total = self.groups.iter().map(|&n| n as u64).product::<u64>();
        for linear in range {
            RuntimeError::check_stop(self.options.stop.as_deref(), || {
                format!("{linear} of {total} workgroups")
            })
            .map_err(|e| (linear, e))?;
            let g = linear as u32;
            let wg = [g % gx, (g / gx) % gy, g / (gx * gy)];
            for word in &shared {
                word.store(0, Ordering::Relaxed);
            }
            ids.start(program, &mut warps, wg, self.groups);
            if let Some(checks) = checks.as_deref_mut() {
                checks.start_workgroup(linear);
            }
            let ran = run_workgroup(
                program,
                &mut warps,
                (&memories, self.textures),
                &exec_options,
                checks.as_deref_mut(),
            );
            ran.map_err(|(k, e)| {
                let local = (k * w + e.lane.unwrap_or(0)) as u32;
                let id = [
                    wg[0] * sx + local % sx,
                    wg[1] * sy + (local / sx) % sy,
                    wg[2] * sz + local / (sx * sy),
                ];
                let invocation = Some(Invocation::Compute(id));
                (linear, RuntimeError::from_trap(program, e, invocation))
            })?;
            if let Some(p) = &self.options.progress {
                p.advance(1);
            }
        }
        let mut stats = Stats::default();
        for warp in &mut warps {
            stats.merge(&warp.take_stats());
        }
        Ok(stats)
    }
}

/// The local ids of the lanes of a workgroup's warps: lanes in
/// `local_invocation_index` order, `W` to a warp. They are the same in every
/// workgroup, so a dispatch computes them once.
pub(crate) struct LocalIds {
    /// Per warp: its active lanes and the columns `local_invocation_id.x`,
    /// `.y`, `.z` and `local_invocation_index`, one value per lane. Lanes
    /// past the workgroup's end repeat the last invocation's values (they
    /// stay inactive).
    warps: Vec<(u64, [Vec<u32>; 4])>,
}

impl LocalIds {
    pub(crate) fn new(program: &Program, width: usize) -> LocalIds {
        let [sx, sy, sz] = program.workgroup_size;
        let invocations = (sx * sy * sz) as usize;
        let warps = (0..invocations.div_ceil(width))
            .map(|k| {
                let first = k * width;
                let lanes = width.min(invocations - first);
                let mask = if lanes >= 64 { !0 } else { (1u64 << lanes) - 1 };
                let mut columns: [Vec<u32>; 4] = Default::default();
                for lane in 0..width {
                    let index = (first + lane.min(lanes - 1)) as u32;
                    let local = [index % sx, (index / sx) % sy, index / (sx * sy)];
                    for (c, v) in local.into_iter().chain([index]).enumerate() {
                        columns[c].push(v);
                    }
                }
                (mask, columns)
            })
            .collect();
        LocalIds { warps }
    }

    /// Start every warp of workgroup `wg` (of a dispatch of `groups`) with
    /// its builtin inputs loaded; lanes past the workgroup's end stay
    /// inactive.
    pub(crate) fn start(
        &self,
        program: &Program,
        warps: &mut [Warp],
        wg: [u32; 3],
        groups: [u32; 3],
    ) {
        let size = program.workgroup_size;
        let subgroups = self.warps.len() as u32;
        for (k, (warp, (mask, local))) in warps.iter_mut().zip(&self.warps).enumerate() {
            warp.start(*mask);
            let width = warp.width() as u32;
            for input in &program.inputs {
                for c in 0..input.components.min(3) as usize {
                    let reg = warp.reg_mut(input.first.offset(c as u32));
                    match input.binding {
                        IoBinding::BuiltIn(BuiltIn::LocalInvocationId) => {
                            reg.copy_from_slice(&local[c]);
                        }
                        IoBinding::BuiltIn(BuiltIn::LocalInvocationIndex) => {
                            reg.copy_from_slice(&local[3]);
                        }
                        IoBinding::BuiltIn(BuiltIn::GlobalInvocationId) => {
                            let base = wg[c] * size[c];
                            for (r, l) in reg.iter_mut().zip(&local[c]) {
                                *r = base + l;
                            }
                        }
                        IoBinding::BuiltIn(BuiltIn::WorkgroupId) => reg.fill(wg[c]),
                        // A subgroup is a warp of consecutive local indices.
                        IoBinding::BuiltIn(BuiltIn::SubgroupSize) => reg.fill(width),
                        IoBinding::BuiltIn(BuiltIn::SubgroupInvocationId) => {
                            for (lane, r) in reg.iter_mut().enumerate() {
                                *r = lane as u32;
                            }
                        }
                        IoBinding::BuiltIn(BuiltIn::SubgroupId) => reg.fill(k as u32),
                        IoBinding::BuiltIn(BuiltIn::NumSubgroups) => reg.fill(subgroups),
                        _ => reg.fill(groups[c]), // NumWorkgroups (checked in `dispatch`)
                    }
                }
            }
        }
    }
}

/// Start every warp of workgroup `wg` (of a dispatch of `groups`); see
/// [`LocalIds::start`] (which a dispatch calls with ids computed once).
pub(crate) fn start_workgroup(
    program: &Program,
    warps: &mut [Warp],
    wg: [u32; 3],
    groups: [u32; 3],
) {
    let width = warps.first().map_or(1, Warp::width);
    LocalIds::new(program, width).start(program, warps, wg, groups);
}

/// Run every warp of one workgroup to the end, synchronising at barriers,
/// with the race checker watching if there is one. On a trap, returns the
/// index of the warp that trapped.
pub(crate) fn run_workgroup(
    program: &Program,
    warps: &mut [Warp],
    (memories, textures): (&[Memory], &dyn TextureUnit),
    options: &ExecOptions,
    mut checks: Option<&mut crate::check::Checkers>,
) -> Result<(), (usize, wgsim_vm::exec::Trap)> {
    // Finished warps, a bit each: `bind` allows at most 256 invocations per
    // workgroup (WebGPU's limit), so at most 256 warps (of one lane each).
    let mut done = [0u64; 4];
    debug_assert!(warps.len() <= 64 * done.len());
    loop {
        let mut all_done = true;
        for (k, warp) in warps.iter_mut().enumerate() {
            let (word, bit) = (k / 64, 1u64 << (k % 64));
            if done[word] & bit != 0 {
                continue;
            }
            let status = match checks.as_deref_mut() {
                None => warp.run_with(program, memories, textures, options),
                Some(checks) => {
                    checks.start_warp((k * warp.width()) as u32);
                    warp.run_observed(program, memories, textures, options, checks)
                }
            };
            match status.map_err(|e| (k, e))? {
                Status::Done => done[word] |= bit,
                Status::Barrier | Status::Paused => all_done = false,
            }
        }
        if let Some(checks) = checks.as_deref_mut() {
            let unfinished = warps
                .iter()
                .enumerate()
                .filter(|(k, _)| done[k / 64] & (1u64 << (k % 64)) == 0)
                .map(|(_, w)| w);
            checks.end_round(crate::check::races::round_end(program, unfinished));
        }
        if all_done {
            return Ok(());
        }
    }
}
