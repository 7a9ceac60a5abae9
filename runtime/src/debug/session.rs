//! The warp being debugged: one workgroup of a compute dispatch, driven one
//! instruction of the selected warp at a time, and its recorded trace.
//!
//! # Reproducing the real run
//!
//! The workgroups before the selected invocation's run first, exactly as
//! `compute::dispatch` runs them on one thread, so memory is what the
//! invocation's workgroup would see. That workgroup's warps are then driven
//! in the order of `compute::run_workgroup`: in every round between
//! barriers, the warps before the selected one run to the barrier, then the
//! selected warp runs (here, one instruction per [`Session::advance`]), then
//! the warps after it. The selected warp therefore sees the same lanes,
//! masks and memory as in the real run.
//!
//! # Going back
//!
//! A run of one thread is deterministic, so the state after `n`
//! instructions is recomputed by restoring the buffers to their contents at
//! the start of the workgroup and replaying `n` instructions
//! ([`Session::rewind`]). This restores registers, masks, the SIMT stack
//! *and* memory (buffers, textures and workgroup memory), at the cost of a
//! replay proportional to the position.

use super::error::DebugError;
use crate::check::{Checkers, RaceChecker, RaceHit};
use crate::compute::{bind, run_workgroup, start_workgroup, Buffer};
use crate::error::{Invocation as At, RuntimeError};
use crate::render::capture::{FragmentRecord, LaneId, OwnedTextures, WarpStart};
use crate::texture::TextureBindings;
use std::sync::atomic::{AtomicU32, Ordering};
use std::sync::Arc;
use wgsim_vm::bytecode::{Frame, Math1 as MathFn, Op, Pc, Program, Reg, SourceLoc, SubgroupOp};
use wgsim_vm::exec::{
    words_from_bytes, ExecOptions, Memory, Status, Stop, StopReason, Warp, DEFAULT_BUDGET,
};
use wgsim_vm::texture::{NoTextures, TextureUnit};

/// One instruction the selected warp issued.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct TraceEntry {
    /// The instruction.
    pub pc: Pc,
    /// The exec mask it ran under.
    pub exec: u64,
    /// It is the first instruction of a source line for the selected lane:
    /// the lane was active and the last instruction it was active for came
    /// from another line.
    pub line_start: bool,
    /// Active lanes in which it produced a NaN or an infinity from finite
    /// operands.
    pub nan_lanes: u64,
    /// It was a branch that split the warp's active lanes.
    pub diverged: bool,
}

/// Which kind of invocation is selected, and which one.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Invocation {
    /// A compute invocation ([`Selection::global_id`] and the rest).
    Compute,
    /// The fragment at `pixel` (its sample `sample`) of draw `draw` of
    /// pass `pass`, rasterized from `primitive`.
    Fragment {
        pixel: [u32; 2],
        sample: u32,
        pass: usize,
        draw: usize,
        primitive: u32,
    },
    /// Vertex `index` of instance `instance` in draw `draw` of pass `pass`.
    Vertex {
        index: u32,
        instance: u32,
        pass: usize,
        draw: usize,
    },
}

/// Where the selected invocation is.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct Selection {
    /// Compute invocations: the ids (zero for graphics invocations).
    pub global_id: [u32; 3],
    pub workgroup_id: [u32; 3],
    pub local_index: u32,
    /// The warp of the workgroup that holds it (0 for a graphics warp),
    /// and its lane.
    pub warp: usize,
    pub lane: usize,
    pub invocation: Invocation,
}

/// A graphics warp: how it started, and for a fragment the history of its
/// pixel.
struct Graphics {
    start: WarpStart,
    history: Vec<FragmentRecord>,
}

/// A stepping session over one compute invocation and its warp.
pub struct Session {
    program: Program,
    groups: [u32; 3],
    selection: Selection,
    words: Vec<Vec<AtomicU32>>,
    /// The buffers' words when the selected workgroup started.
    snapshot: Vec<Vec<u32>>,
    shared: Vec<AtomicU32>,
    backing: Vec<Option<usize>>,
    warps: Vec<Warp>,
    done: Vec<bool>,
    /// In the current round, the warps before the selected one have run.
    before_ran: bool,
    finished: bool,
    trap: Option<String>,
    trace: Vec<TraceEntry>,
    /// The pcs of the `CallBegin`s of the calls the warp is in.
    calls: Vec<Pc>,
    /// The line of the last instruction the selected lane was active for,
    /// in the current inlined call.
    last_line: u32,
    /// `last_line` of each caller of the current inlined call: a return
    /// lands in the middle of the caller's line, not at a new one.
    caller_lines: Vec<u32>,
    options: ExecOptions,
    /// `Some` for a vertex or fragment warp (then `warps` holds it alone).
    graphics: Option<Graphics>,
    /// The textures and samplers bound to the program's slots (`None`: it
    /// has none), which its warps sample and write; and their texels when
    /// the selected workgroup (or graphics warp) started, for replays.
    textures: Option<OwnedTextures>,
    textures_at_start: Option<OwnedTextures>,
    /// Compute sessions: the race checker watching the selected workgroup
    /// (and, with [`Limits::races`], the workgroups before it), as it was
    /// when the workgroup started (for replays) and as it is now.
    races_at_start: Option<RaceChecker>,
    races: Option<RaceChecker>,
    /// The accesses of the selected warp that raced with an earlier one:
    /// per trace entry that made any (by its index), in order.
    race_hits: Vec<(u64, Vec<RaceHit>)>,
}

/// The most instructions of the selected warp a session records (24
/// bytes each): it runs no further, whatever the budget.
pub const MAX_RECORDED_STEPS: usize = 1 << 25;

/// What bounds the warps a session runs: each invocation's instruction
/// budget (as [`ExecOptions::budget`]; 0: none) and the stop request that
/// ends a run early (a time limit, Ctrl-C).
#[derive(Clone, Debug)]
pub struct Limits {
    pub budget: u64,
    pub stop: Option<Arc<Stop>>,
    /// Watch the workgroups before the selected one for data races too
    /// (`--check races`), so that `break race` also stops on storage
    /// accesses that race with another workgroup's. Races within the
    /// selected workgroup are always watched.
    pub races: bool,
}

impl Default for Limits {
    fn default() -> Self {
        Limits {
            budget: DEFAULT_BUDGET,
            stop: None,
            races: false,
        }
    }
}

impl Limits {
    fn exec_options(&self) -> ExecOptions {
        ExecOptions {
            budget: self.budget,
            step_limit: None,
            profile: false,
            stop: self.stop.clone(),
        }
    }
}

/// Which lanes `width` covers.
fn lanes_mask(lanes: usize) -> u64 {
    if lanes >= 64 {
        !0
    } else {
        (1u64 << lanes) - 1
    }
}

impl Session {
    /// Prepare the dispatch of `program` over `groups` with `buffers` and
    /// warps of `warp_size` lanes, run the workgroups before the one of
    /// `global_id`, and stop before the first instruction of its warp.
    pub fn new(
        program: Program,
        buffers: &[Buffer],
        groups: [u32; 3],
        warp_size: usize,
        global_id: [u32; 3],
    ) -> Result<Session, DebugError> {
        Session::with_limits(
            program,
            buffers,
            groups,
            warp_size,
            global_id,
            Limits::default(),
        )
    }

    /// [`Session::new`] with `limits` for every warp it runs (the
    /// workgroups before the selected one included).
    pub fn with_limits(
        program: Program,
        buffers: &[Buffer],
        groups: [u32; 3],
        warp_size: usize,
        global_id: [u32; 3],
        limits: Limits,
    ) -> Result<Session, DebugError> {
        Session::with_textures(program, buffers, None, groups, warp_size, global_id, limits)
    }

    /// [`Session::with_limits`] for a program that binds textures or
    /// samplers: `textures` in its slot order (as
    /// [`OwnedTextures::bindings`] binds them). The session's warps sample
    /// and write these (storage textures), and going back restores their
    /// texels too.
    pub fn with_textures(
        program: Program,
        buffers: &[Buffer],
        textures: Option<OwnedTextures>,
        groups: [u32; 3],
        warp_size: usize,
        global_id: [u32; 3],
        limits: Limits,
    ) -> Result<Session, DebugError> {
        if let Some(t) = &textures {
            t.bindings(&program).map_err(|e| DebugError(e.0))?;
        } else if !(program.textures.is_empty() && program.samplers.is_empty()) {
            return Err(DebugError(format!(
                "`{}` binds textures or samplers: the session needs them",
                program.entry
            )));
        }
        if !wgsim_vm::exec::WIDTHS.contains(&warp_size) {
            return Err(DebugError(format!(
                "warp size {warp_size}: must be one of {:?}",
                wgsim_vm::exec::WIDTHS
            )));
        }
        let binding = bind(&program, buffers, groups)?;
        let size = program.workgroup_size;
        let total = [0, 1, 2].map(|i| groups[i] as u64 * size[i] as u64);
        if (0..3).any(|i| global_id[i] as u64 >= total[i]) {
            return Err(DebugError(format!(
                "--global-id {},{},{} is outside the dispatch: {}x{}x{} invocations ({}x{}x{} workgroups of {}x{}x{})",
                global_id[0], global_id[1], global_id[2],
                total[0], total[1], total[2],
                groups[0], groups[1], groups[2],
                size[0], size[1], size[2],
            )));
        }
        let workgroup_id = [0, 1, 2].map(|i| global_id[i] / size[i]);
        let local = [0, 1, 2].map(|i| global_id[i] % size[i]);
        let local_index = local[0] + size[0] * (local[1] + size[1] * local[2]);
        let invocations = (size[0] * size[1] * size[2]) as usize;
        let selection = Selection {
            global_id,
            workgroup_id,
            local_index,
            warp: local_index as usize / warp_size,
            lane: local_index as usize % warp_size,
            invocation: Invocation::Compute,
        };
        let warps: Vec<Warp> = (0..invocations.div_ceil(warp_size))
            .map(|_| Warp::new(&program, warp_size))
            .collect::<Result<_, _>>()
            .map_err(|e| RuntimeError::from_trap(&program, e, None))?;
        let words: Vec<Vec<AtomicU32>> =
            buffers.iter().map(|b| words_from_bytes(&b.data)).collect();
        let shared = (0..binding.shared_words)
            .map(|_| AtomicU32::new(0))
            .collect();
        let mut session = Session {
            done: vec![false; warps.len()],
            program,
            groups,
            selection,
            words,
            snapshot: Vec::new(),
            shared,
            backing: binding.backing,
            warps,
            before_ran: false,
            finished: false,
            trap: None,
            trace: Vec::new(),
            calls: Vec::new(),
            last_line: 0,
            caller_lines: Vec::new(),
            options: limits.exec_options(),
            graphics: None,
            textures,
            textures_at_start: None,
            races_at_start: None,
            races: None,
            race_hits: Vec::new(),
        };
        let sizes = session
            .backing
            .iter()
            .map(|b| b.map_or(session.shared.len(), |i| session.words[i].len()))
            .collect();
        let checker = RaceChecker::new(&session.program, groups, sizes);
        let mut checkers = Checkers {
            races: Some(checker),
            bounds: None,
        };
        session.run_earlier_workgroups(limits.races.then_some(&mut checkers))?;
        let mut checker = checkers.races.take();
        if let Some(c) = &mut checker {
            let [gx, gy, _] = groups;
            let [wx, wy, wz] = session.selection.workgroup_id;
            c.start_workgroup(wx as u64 + gx as u64 * (wy as u64 + gy as u64 * wz as u64));
        }
        session.races_at_start = checker;
        session.snapshot = session
            .words
            .iter()
            .map(|w| w.iter().map(|x| x.load(Ordering::Relaxed)).collect())
            .collect();
        session.textures_at_start = session.textures.as_ref().map(OwnedTextures::duplicate);
        session.rewind(0);
        Ok(session)
    }

    /// A session over one graphics warp that starts as `start` (captured
    /// from a draw), sampling `textures`; `history`: the fragments of the
    /// selected pixel, for a fragment.
    pub(crate) fn graphics(
        program: Program,
        start: WarpStart,
        textures: Option<OwnedTextures>,
        invocation: Invocation,
        history: Vec<FragmentRecord>,
        limits: Limits,
    ) -> Result<Session, DebugError> {
        let probe = start
            .restore(&program)
            .map_err(|e| RuntimeError::from_trap(&program, e, None))?;
        let memories = program.memories.len();
        let words = start
            .memories
            .iter()
            .map(|m| m.iter().map(|&w| AtomicU32::new(w)).collect())
            .collect();
        let selection = Selection {
            global_id: [0; 3],
            workgroup_id: [0; 3],
            local_index: 0,
            warp: 0,
            lane: start.lane,
            invocation,
        };
        let mut session = Session {
            program,
            groups: [1, 1, 1],
            selection,
            words,
            snapshot: start.memories.clone(),
            shared: Vec::new(),
            backing: (0..memories).map(Some).collect(),
            warps: vec![probe],
            done: vec![false],
            before_ran: false,
            finished: false,
            trap: None,
            trace: Vec::new(),
            calls: Vec::new(),
            last_line: 0,
            caller_lines: Vec::new(),
            options: limits.exec_options(),
            graphics: Some(Graphics { start, history }),
            textures_at_start: textures.as_ref().map(OwnedTextures::duplicate),
            textures,
            races_at_start: None,
            races: None,
            race_hits: Vec::new(),
        };
        session.rewind(0);
        Ok(session)
    }

    /// Run the workgroups before the selected one, as a dispatch does.
    fn run_earlier_workgroups(
        &mut self,
        mut checkers: Option<&mut Checkers>,
    ) -> Result<(), DebugError> {
        let [gx, gy, _] = self.groups;
        let [wx, wy, wz] = self.selection.workgroup_id;
        let target = wx as u64 + gx as u64 * (wy as u64 + gy as u64 * wz as u64);
        let size = self.program.workgroup_size;
        for linear in 0..target {
            let g = linear as u32;
            let wg = [g % gx, (g / gx) % gy, g / (gx * gy)];
            for word in &self.shared {
                word.store(0, Ordering::Relaxed);
            }
            start_workgroup(&self.program, &mut self.warps, wg, self.groups);
            let memories = memories(&self.backing, &self.words, &self.shared);
            if let Some(c) = checkers.as_deref_mut() {
                c.start_workgroup(linear);
            }
            let unit = texture_unit(&self.program, &self.textures).map_err(DebugError)?;
            run_workgroup(
                &self.program,
                &mut self.warps,
                (&memories, unit.get()),
                &self.options,
                checkers.as_deref_mut(),
            )
            .map_err(|(k, e)| {
                let local = (k * self.warps[0].width() + e.lane.unwrap_or(0)) as u32;
                let id = [
                    wg[0] * size[0] + local % size[0],
                    wg[1] * size[1] + (local / size[0]) % size[1],
                    wg[2] * size[2] + local / (size[0] * size[1]),
                ];
                DebugError::from(RuntimeError::from_trap(
                    &self.program,
                    e,
                    Some(At::Compute(id)),
                ))
            })?;
        }
        Ok(())
    }

    /// Go back (or forward) to the state after the selected warp issued
    /// `steps` instructions: memory as at the start of the workgroup, then
    /// a replay. Stops early if the warp finishes first, or when a stop is
    /// requested ([`Session::stop_requested`]).
    pub fn rewind(&mut self, steps: u64) {
        for (w, s) in self.words.iter().zip(&self.snapshot) {
            for (x, &v) in w.iter().zip(s) {
                x.store(v, Ordering::Relaxed);
            }
        }
        for word in &self.shared {
            word.store(0, Ordering::Relaxed);
        }
        if let (Some(t), Some(start)) = (&self.textures, &self.textures_at_start) {
            t.restore(start);
        }
        if let Some(g) = &self.graphics {
            // The captured warp, as it started.
            if let Ok(warp) = g.start.restore(&self.program) {
                self.warps = vec![warp];
            }
        } else {
            // Fresh warps, so that even registers the program has not
            // written yet (whose values it never reads) are the same on
            // every replay.
            let width = self.warps.first().map_or(1, Warp::width);
            let fresh: Result<Vec<Warp>, _> = (0..self.warps.len())
                .map(|_| Warp::new(&self.program, width))
                .collect();
            if let Ok(fresh) = fresh {
                self.warps = fresh;
            }
            start_workgroup(
                &self.program,
                &mut self.warps,
                self.selection.workgroup_id,
                self.groups,
            );
        }
        self.done.iter_mut().for_each(|d| *d = false);
        self.races = self.races_at_start.clone();
        self.race_hits.clear();
        self.before_ran = false;
        self.finished = false;
        self.trap = None;
        self.trace.clear();
        self.calls.clear();
        self.last_line = 0;
        self.caller_lines.clear();
        while self.steps() < steps && !self.finished && self.stop_requested().is_none() {
            self.advance();
        }
    }

    /// The stop request its warps watch (made now if it had none).
    pub fn stop(&mut self) -> Arc<Stop> {
        self.options
            .stop
            .get_or_insert_with(|| Arc::new(Stop::new()))
            .clone()
    }

    /// Whether the stop request of the session's [`Limits`] was made (a
    /// time limit passed, Ctrl-C), and why.
    pub fn stop_requested(&self) -> Option<StopReason> {
        self.options.stop.as_ref().and_then(|s| s.reason())
    }

    /// Issue one instruction of the selected warp (running the other warps
    /// of the workgroup when the schedule reaches them) and record it.
    /// Returns the new trace entry, or `None` if the warp had finished.
    pub fn advance(&mut self) -> Option<TraceEntry> {
        if self.finished {
            return None;
        }
        if self.trace.len() >= MAX_RECORDED_STEPS {
            self.stop_with(format!(
                "the debugger has recorded {MAX_RECORDED_STEPS} instructions of this invocation \
                 (the most it keeps, for going back) and stops it here"
            ));
            return None;
        }
        let sel = self.selection.warp;
        if !self.before_ran {
            self.before_ran = true;
            if let Err(e) = self.run_siblings(0..sel) {
                self.stop_with(e);
                return None;
            }
        }
        let warp = &self.warps[sel];
        let pc = warp.pc();
        let exec = warp.exec_mask();
        let op = self.program.code.get(pc as usize).copied();
        let lane_active = exec >> self.selection.lane & 1 == 1;
        let line = self.line_of(pc);
        let line_start = lane_active && line != 0 && line != self.last_line;
        if lane_active && line != 0 {
            self.last_line = line;
        }
        // Each float result with its inputs' values before the step.
        let watched: Vec<(Reg, Vec<Vec<u32>>)> = op
            .map(|op| float_results(&op))
            .unwrap_or_default()
            .into_iter()
            .map(|(dst, inputs)| (dst, inputs.iter().map(|r| warp.reg(*r).to_vec()).collect()))
            .collect();
        let divergent_before = warp.stats().divergent_branches;
        let memories = memories(&self.backing, &self.words, &self.shared);
        // One instruction always completes: a stop request is seen between
        // steps (`stop_requested`) and pauses there. Were the warp to watch
        // it too, a request landing during this step would trap the warp
        // and end the invocation instead.
        let step = ExecOptions {
            step_limit: Some(1),
            stop: None,
            ..self.options.clone()
        };
        let unit = match texture_unit(&self.program, &self.textures) {
            Ok(unit) => unit,
            Err(e) => {
                self.stop_with(e);
                return None;
            }
        };
        let status = match &mut self.races {
            Some(races) => {
                races.start_warp((sel * self.warps[sel].width()) as u32);
                races.watch(true);
                let status = self.warps[sel].run_observed(
                    &self.program,
                    &memories,
                    unit.get(),
                    &step,
                    races,
                );
                races.watch(false);
                let hits = races.take_hits();
                if !hits.is_empty() {
                    self.race_hits.push((self.trace.len() as u64, hits));
                }
                status
            }
            None => self.warps[sel].run_with(&self.program, &memories, unit.get(), &step),
        };
        drop(unit);
        let warp = &self.warps[sel];
        let diverged = warp.stats().divergent_branches > divergent_before;
        let mut nan_lanes = 0;
        for (dst, inputs) in &watched {
            let out = warp.reg(*dst);
            for (l, &bits) in out.iter().enumerate() {
                let finite_in = inputs.iter().all(|r| f32::from_bits(r[l]).is_finite());
                if exec >> l & 1 == 1 && finite_in && !f32::from_bits(bits).is_finite() {
                    nan_lanes |= 1 << l;
                }
            }
        }
        match op {
            Some(Op::CallBegin { .. }) => {
                self.calls.push(pc);
                self.caller_lines.push(self.last_line);
                self.last_line = 0;
            }
            Some(Op::CallEnd) => {
                self.calls.pop();
                self.last_line = self.caller_lines.pop().unwrap_or(0);
            }
            _ => {}
        }
        let entry = TraceEntry {
            pc,
            exec,
            line_start,
            nan_lanes,
            diverged,
        };
        self.trace.push(entry);
        match status {
            Ok(Status::Paused) => {}
            Ok(Status::Barrier) => {
                self.before_ran = false;
                if let Err(e) = self.run_siblings(sel + 1..self.warps.len()) {
                    self.stop_with(e);
                }
                self.end_round();
            }
            Ok(Status::Done) => {
                self.finished = true;
                self.done[sel] = true;
                // The rest of the workgroup finishes as in the real run.
                let rest: Vec<usize> = (sel + 1..self.warps.len()).collect();
                let rest = self.run_list(&rest).map(|_| self.end_round());
                if let Err(e) = rest.and_then(|_| self.run_others_to_end()) {
                    self.stop_with(e);
                }
            }
            Err(trap) => {
                let id = (self.graphics.is_none()).then_some(At::Compute(self.selection.global_id));
                let e = RuntimeError::from_trap(&self.program, trap, id);
                self.stop_with(e.to_string());
            }
        }
        Some(entry)
    }

    fn stop_with(&mut self, message: String) {
        self.finished = true;
        self.trap = Some(message);
    }

    /// Run each unfinished warp in `range` once (to its next barrier or end).
    fn run_siblings(&mut self, range: std::ops::Range<usize>) -> Result<(), String> {
        let list: Vec<usize> = range.collect();
        self.run_list(&list)
    }

    fn run_list(&mut self, list: &[usize]) -> Result<(), String> {
        let memories = memories(&self.backing, &self.words, &self.shared);
        let unit = texture_unit(&self.program, &self.textures)?;
        for &k in list {
            if self.done[k] {
                continue;
            }
            let status = match &mut self.races {
                Some(races) => {
                    races.start_warp((k * self.warps[k].width()) as u32);
                    self.warps[k].run_observed(
                        &self.program,
                        &memories,
                        unit.get(),
                        &self.options,
                        races,
                    )
                }
                None => self.warps[k].run_with(&self.program, &memories, unit.get(), &self.options),
            };
            match status {
                Ok(Status::Done) => self.done[k] = true,
                Ok(_) => {}
                Err(trap) => {
                    let w = self.warps[k].width();
                    let local = (k * w + trap.lane.unwrap_or(0)) as u32;
                    let [sx, sy, sz] = self.program.workgroup_size;
                    let wg = self.selection.workgroup_id;
                    let id = [
                        wg[0] * sx + local % sx,
                        wg[1] * sy + (local / sx) % sy,
                        wg[2] * sz + local / (sx * sy),
                    ];
                    let id = Some(At::Compute(id));
                    return Err(RuntimeError::from_trap(&self.program, trap, id).to_string());
                }
            }
        }
        Ok(())
    }

    /// After the selected warp ended: the other warps' remaining rounds.
    fn run_others_to_end(&mut self) -> Result<(), String> {
        let all: Vec<usize> = (0..self.warps.len()).collect();
        while self.done.iter().any(|d| !d) {
            self.run_list(&all)?;
            self.end_round();
        }
        Ok(())
    }

    /// Every warp of the workgroup has run its part of a round: for the
    /// race checker, the barrier they all wait at is released, or the
    /// workgroup is over.
    fn end_round(&mut self) {
        let Some(races) = &mut self.races else { return };
        let unfinished = self
            .warps
            .iter()
            .zip(&self.done)
            .filter(|(_, done)| !**done)
            .map(|(w, _)| w);
        races.end_round(crate::check::races::round_end(&self.program, unfinished));
    }

    /// The accesses that trace entry `step` made which raced with an
    /// earlier access (by another invocation of the workgroup, or with
    /// [`Limits::races`] another workgroup), one per lane.
    pub fn race_hits(&self, step: u64) -> &[RaceHit] {
        match self.race_hits.binary_search_by_key(&step, |(s, _)| *s) {
            Ok(i) => &self.race_hits[i].1,
            Err(_) => &[],
        }
    }

    /// Instructions the selected warp has issued.
    pub fn steps(&self) -> u64 {
        self.trace.len() as u64
    }

    /// Every instruction the selected warp issued, in order.
    pub fn trace(&self) -> &[TraceEntry] {
        &self.trace
    }

    /// The selected warp ran to its end (or trapped).
    pub fn finished(&self) -> bool {
        self.finished
    }

    /// The run-time error that stopped the workgroup, if any.
    pub fn trap(&self) -> Option<&str> {
        self.trap.as_deref()
    }

    /// The program being debugged.
    pub fn program(&self) -> &Program {
        &self.program
    }

    /// The selected invocation.
    pub fn selection(&self) -> &Selection {
        &self.selection
    }

    /// The selected warp.
    pub fn warp(&self) -> &Warp {
        &self.warps[self.selection.warp]
    }

    /// The next instruction of the selected warp.
    pub fn pc(&self) -> Pc {
        self.warp().pc()
    }

    /// Where instruction `pc` came from (line 0: unknown).
    pub fn loc(&self, pc: Pc) -> SourceLoc {
        self.program
            .debug
            .locs
            .get(pc as usize)
            .copied()
            .unwrap_or_default()
    }

    /// The source line that instruction `pc` starts for stepping: 0 for
    /// none, and for the `CallEnd` of an inlined call (it belongs to the
    /// caller's line, which the call interrupted).
    fn line_of(&self, pc: Pc) -> u32 {
        match self.program.code.get(pc as usize) {
            Some(Op::CallEnd) | None => 0,
            Some(_) => self.loc(pc).line,
        }
    }

    /// The selected lane is active now.
    pub fn lane_active(&self) -> bool {
        self.warp().exec_mask() >> self.selection.lane & 1 == 1
    }

    /// The next instruction starts a source line for the selected lane
    /// (see [`TraceEntry::line_start`]).
    pub fn at_line_start(&self) -> bool {
        let line = self.line_of(self.pc());
        !self.finished && self.lane_active() && line != 0 && line != self.last_line
    }

    /// The lanes of the selected warp that hold an invocation.
    pub fn valid_lanes(&self) -> u64 {
        if let Some(g) = &self.graphics {
            return g
                .start
                .lanes
                .iter()
                .enumerate()
                .filter(|(_, id)| **id != LaneId::Empty)
                .fold(0, |m, (l, _)| m | 1 << l);
        }
        let [sx, sy, sz] = self.program.workgroup_size;
        let w = self.warp().width();
        let first = self.selection.warp * w;
        lanes_mask(((sx * sy * sz) as usize - first).min(w))
    }

    /// The global invocation id of `lane` of the selected warp.
    pub fn global_id_of(&self, lane: usize) -> [u32; 3] {
        let [sx, sy, sz] = self.program.workgroup_size;
        let local = (self.selection.warp * self.warp().width() + lane) as u32;
        let wg = self.selection.workgroup_id;
        [
            wg[0] * sx + local % sx,
            wg[1] * sy + (local / sx) % sy,
            wg[2] * sz + local / (sx * sy),
        ]
    }

    /// What lane `lane` holds, in words: `global id 1,2,0`, `pixel 3,4`,
    /// `vertex 5 instance 0`.
    pub fn lane_label(&self, lane: usize) -> String {
        match self.graphics.as_ref().map(|g| g.start.lanes.get(lane)) {
            None => {
                let g = self.global_id_of(lane);
                format!("global id {},{},{}", g[0], g[1], g[2])
            }
            Some(Some(LaneId::Pixel { x, y })) => format!("pixel {x},{y}"),
            Some(Some(LaneId::Vertex { index, instance })) => {
                format!("vertex {index} instance {instance}")
            }
            Some(_) => "no invocation".into(),
        }
    }

    /// Lanes started as helpers (fragment quads' uncovered pixels).
    pub fn helper_lanes(&self) -> u64 {
        self.graphics.as_ref().map_or(0, |g| g.start.helpers)
    }

    /// Lanes that executed `discard` so far.
    pub fn discarded_lanes(&self) -> u64 {
        self.warp().discarded()
    }

    /// For a fragment: every fragment of its pixel, in order (pixel
    /// history); empty otherwise.
    pub fn history(&self) -> &[FragmentRecord] {
        self.graphics.as_ref().map_or(&[], |g| &g.history)
    }

    /// The inlined calls the selected warp is in, outermost first: the
    /// function id and the pc of the call.
    pub fn call_stack(&self) -> Vec<(u32, Pc)> {
        let funcs = self.warp().frames().iter().filter_map(|f| match f {
            Frame::Call { func, .. } => Some(*func),
            _ => None,
        });
        funcs.zip(self.calls.iter().copied()).collect()
    }

    /// The function (an index into `Program::functions`) executing now.
    pub fn function(&self) -> u32 {
        self.call_stack().last().map_or(0, |c| c.0)
    }

    /// How many inlined calls deep the warp is.
    pub fn depth(&self) -> usize {
        self.call_stack().len()
    }

    /// The dispatch's buffers now, as 32-bit words (in the order given to
    /// [`Session::new`]).
    pub fn buffer_words(&self) -> Vec<Vec<u32>> {
        self.words
            .iter()
            .map(|w| w.iter().map(|x| x.load(Ordering::Relaxed)).collect())
            .collect()
    }

    /// Register `reg` in every lane.
    pub fn reg(&self, reg: Reg) -> &[u32] {
        self.warp().reg(reg)
    }
}

/// The memories of `program.memories`, in order.
fn memories<'a>(
    backing: &[Option<usize>],
    words: &'a [Vec<AtomicU32>],
    shared: &'a [AtomicU32],
) -> Vec<Memory<'a>> {
    backing
        .iter()
        .map(|b| match b {
            Some(i) => &words[*i][..],
            None => shared,
        })
        .collect()
}

/// For an instruction that computes floats from floats: each float it
/// writes with the float inputs it is computed from (what `break nan`
/// watches); empty for other instructions.
pub fn float_results(op: &Op) -> Vec<(Reg, Vec<Reg>)> {
    use Op::*;
    if let Some((f, v)) = op.as_vector() {
        return (0..v.n as u32)
            .flat_map(|k| {
                let (d, [a, b, c]) = v.component(k);
                float_results(&f.scalar(d, a, b, c))
            })
            .collect();
    }
    let range = |r: Reg, n: u8| (0..n as u32).map(move |k| r.offset(k));
    match *op {
        FAdd { dst, a, b }
        | FSub { dst, a, b }
        | FMul { dst, a, b }
        | FDiv { dst, a, b }
        | FRem { dst, a, b } => vec![(dst, vec![a, b])],
        Fma { dst, a, b, c } | FMulAdd { dst, a, b, c } => vec![(dst, vec![a, b, c])],
        Math1 { f, dst, a } if f != MathFn::FrexpExp => vec![(dst, vec![a])],
        Math2 { f, dst, a, b } => match f {
            wgsim_vm::bytecode::Math2::Ldexp => vec![(dst, vec![a])],
            _ => vec![(dst, vec![a, b])],
        },
        FDot { dst, a, b, n } => vec![(dst, range(a, n).chain(range(b, n)).collect())],
        FLength { dst, src, n } => vec![(dst, range(src, n).collect())],
        FNormalize { dst, src, n } => {
            let inputs: Vec<Reg> = range(src, n).collect();
            range(dst, n).map(|d| (d, inputs.clone())).collect()
        }
        // A subgroup sum or product is NaN in this invocation from here
        // when its own value was not (another lane's value, or inf - inf).
        SubgroupReduce {
            op: SubgroupOp::FAdd | SubgroupOp::FMul,
            dst,
            a,
            ..
        } => vec![(dst, vec![a])],
        _ => vec![],
    }
}

/// The texture unit a session's warps run with: its textures bound to the
/// program's slots, or none.
enum Unit<'t> {
    None,
    Bound(TextureBindings<'t>),
}

impl Unit<'_> {
    fn get(&self) -> &dyn TextureUnit {
        match self {
            Unit::None => &NoTextures,
            Unit::Bound(b) => b,
        }
    }
}

fn texture_unit<'t>(
    program: &Program,
    textures: &'t Option<OwnedTextures>,
) -> Result<Unit<'t>, String> {
    match textures {
        None => Ok(Unit::None),
        Some(t) => t.bindings(program).map(Unit::Bound).map_err(|e| e.0),
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::compute::{dispatch, ComputeOptions};
    use proptest::prelude::*;
    use wgsim_compiler::{compile, CompileOptions, ShaderModule};

    /// Two warps of 4 lanes per workgroup trade values through workgroup
    /// memory across a barrier, with a divergent loop and a buffer `+=`.
    const SHADER: &str = r#"
@group(0) @binding(0) var<storage, read_write> out: array<u32>;
var<workgroup> tile: array<u32, 8>;
@compute @workgroup_size(8)
fn main(@builtin(local_invocation_index) li: u32, @builtin(workgroup_id) wg: vec3<u32>) {
    var x = li * 3u + wg.x;
    for (var i = 0u; i < li % 3u; i++) { x = x * 7u + i; }
    tile[li] = x;
    workgroupBarrier();
    out[wg.x * 8u + li] += tile[7u - li] + 1u;
}
"#;

    fn program() -> Program {
        let module = ShaderModule::parse("t.wgsl", SHADER).unwrap();
        compile(&module, None, &CompileOptions::default()).unwrap()
    }

    fn buffers() -> Vec<Buffer> {
        vec![Buffer::from_u32(
            0,
            0,
            &(0..24).map(|i| i * 100).collect::<Vec<_>>(),
        )]
    }

    fn session(global_id: u32) -> Session {
        Session::new(program(), &buffers(), [3, 1, 1], 4, [global_id, 0, 0]).unwrap()
    }

    #[test]
    fn selects_the_lane_of_the_global_id() {
        let s = session(13);
        let sel = *s.selection();
        assert_eq!(sel.workgroup_id, [1, 0, 0]);
        assert_eq!(sel.local_index, 5);
        assert_eq!((sel.warp, sel.lane), (1, 1));
        assert_eq!(s.global_id_of(3), [15, 0, 0]);
        assert_eq!(s.valid_lanes(), 0b1111);
        let e = Session::new(program(), &buffers(), [3, 1, 1], 4, [24, 0, 0]).err();
        assert_eq!(
            e.map(|e| e.0),
            Some("--global-id 24,0,0 is outside the dispatch: 24x1x1 invocations (3x1x1 workgroups of 8x1x1)".into())
        );
    }

    #[test]
    fn finishing_gives_the_buffers_of_the_real_run() {
        // The last workgroup: when it ends, the whole dispatch has run.
        for (gid, warp_size) in [(16, 4), (23, 4), (20, 8), (17, 1)] {
            let mut s =
                Session::new(program(), &buffers(), [3, 1, 1], warp_size, [gid, 0, 0]).unwrap();
            while s.advance().is_some() {}
            assert!(s.finished() && s.trap().is_none());
            let mut real = buffers();
            let options = ComputeOptions {
                warp_size,
                ..ComputeOptions::default()
            };
            dispatch(&program(), &mut real, [3, 1, 1], &options).unwrap();
            assert_eq!(s.buffer_words(), vec![real[0].words()], "gid {gid}");
        }
    }

    proptest! {
        #![proptest_config(ProptestConfig::with_cases(24))]
        /// Going back to step `n` gives the registers, masks, stack and
        /// memory that going forward to `n` gave.
        #[test]
        fn rewinding_reproduces_every_state(gid in 8u32..16, fraction in 0.0f64..1.0) {
            let mut s = session(gid);
            while s.advance().is_some() {}
            let total = s.steps();
            let n = (total as f64 * fraction) as u64;
            let mut forward = session(gid);
            while forward.steps() < n {
                forward.advance();
            }
            s.rewind(n);
            prop_assert_eq!(s.steps(), n);
            prop_assert_eq!(s.trace(), forward.trace());
            prop_assert_eq!(s.pc(), forward.pc());
            prop_assert_eq!(s.warp().exec_mask(), forward.warp().exec_mask());
            prop_assert_eq!(s.warp().frames(), forward.warp().frames());
            prop_assert_eq!(s.buffer_words(), forward.buffer_words());
            for r in 0..s.program().num_regs {
                prop_assert_eq!(s.reg(Reg(r)), forward.reg(Reg(r)));
            }
        }
    }

    #[test]
    fn a_trace_entry_is_24_bytes() {
        // What `MAX_RECORDED_STEPS` and `--max-steps`' help count on.
        assert_eq!(std::mem::size_of::<TraceEntry>(), 24);
    }

    #[test]
    fn the_trace_marks_line_starts_of_the_selected_lane() {
        let mut s = session(9);
        while s.advance().is_some() {}
        let trace = s.trace();
        // Every line start is an instruction the lane was active for, with
        // a source line.
        let lane = s.selection().lane;
        for e in trace.iter().filter(|e| e.line_start) {
            assert_eq!(e.exec >> lane & 1, 1);
            assert_ne!(s.loc(e.pc).line, 0);
        }
    }
}
