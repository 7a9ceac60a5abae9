//! A source-level debugger for one compute invocation and its warp.
//!
//! The user picks an invocation by its global id; [`session::Session`]
//! reproduces the dispatch up to that invocation's workgroup and then
//! drives the warp holding it one instruction at a time, exactly as the
//! real run would (same lanes, same masks, same memory). [`Debugger`] adds
//! what a person needs on top: breakpoints on source lines (optionally
//! conditional), on the first NaN or infinity and on divergent branches;
//! stepping by line (into and over inlined calls, out of them) and by
//! instruction, forward and backward; every WGSL variable in scope printed
//! in WGSL syntax, for the selected lane or every lane of the warp; the
//! inlined call stack; and watched variables' histories.
//!
//! Commands are text ([`command`]); [`Debugger::execute`] runs one and
//! returns what to print, so a front end only reads lines and prints
//! replies, and tests drive it the same way. No command panics: every
//! mistake is one line starting with `error:`.
//!
//! Built on every module below it (see the list in `mod.rs`); the
//! structured reads of `inspect` extend it for the DAP server.

use super::command::{self, BreakKind, Command, InfoTopic};
use super::expr;
use super::graphics;
use super::path::Path;
use super::scope;
use super::session::{self, Invocation, Session, TraceEntry};
use super::value::{TypeTable, Value, ValueError};
use crate::watchdog::Watchdog;
use std::fmt::Write as _;
use std::time::Duration;
use wgsim_vm::bytecode::{Op, Pc, VarInfo};
use wgsim_vm::exec::StopReason;

/// The most instructions one command runs before it gives up (an endless
/// loop with no breakpoint in it).
pub const MAX_STEPS_PER_COMMAND: u64 = 10_000_000;

/// A breakpoint and its number.
#[derive(Clone, Debug, PartialEq)]
pub struct Breakpoint {
    pub id: u32,
    pub kind: BreakKind,
    /// Times it stopped the warp.
    pub hits: u64,
}

/// A watched variable and the values it took.
#[derive(Clone, Debug, PartialEq)]
pub struct Watch {
    pub id: u32,
    pub path: Path,
    /// `(instructions issued, source line, value)` at every change.
    pub history: Vec<(u64, u32, String)>,
}

/// The answer to one command.
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct Reply {
    /// What to print (lines end with `\n`).
    pub text: String,
    /// The user asked to leave.
    pub quit: bool,
    /// The command was stopped early: its time limit passed, or Ctrl-C.
    pub stopped: Option<StopReason>,
}

/// How far a resumed run goes.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
enum Mode {
    /// To the next source line.
    Step,
    /// To the next source line at most this many calls deep.
    Next(usize),
    /// Until fewer calls deep than this.
    Finish(usize),
    /// One instruction.
    StepInstruction,
    /// To a breakpoint or a watched change.
    Continue,
    /// To the end, ignoring breakpoints.
    Run,
}

/// The debugger: a [`Session`], its breakpoints and watches, and the
/// shader source.
pub struct Debugger {
    pub(super) session: Session,
    pub(super) types: TypeTable,
    lines: Vec<String>,
    pub(super) file: String,
    pub(super) breakpoints: Vec<Breakpoint>,
    watches: Vec<Watch>,
    next_id: u32,
    /// How long one command may run (`None`: no limit).
    time_limit: Option<Duration>,
}

const HELP: &str = "\
Commands (short forms in brackets):
  break LINE [if COND]  [b]  stop when the invocation enters LINE (and COND holds)
  break nan [any]            stop at the first instruction making a NaN or an infinity
                             from finite operands, in the selected lane (or any lane)
  break race [any]           stop at an access to workgroup or storage memory that races
                             with an earlier one by another invocation (no barrier between),
                             in the selected lane (or any lane); with --check races, races
                             with earlier workgroups too
  break diverge              stop at a branch where the warp's active lanes split
  delete N              [d]  remove breakpoint or watch N
  step                  [s]  to the next source line, into inlined calls
  next                  [n]  to the next source line, over inlined calls
  finish              [fin]  out of the current inlined call
  stepi                [si]  one instruction
  continue              [c]  to the next breakpoint or watched change
  run                   [r]  to the end, ignoring breakpoints
  reverse-step         [rs]  back to the start of the previous source line
  reverse-continue     [rc]  back to the previous breakpoint stop
  print [VAR]           [p]  a variable (`p v`, `p v.x`, `p a[2].pos`), or all in scope
  lanes VAR                  a variable in every lane of the warp, inactive lanes marked
  bt                         the inlined call stack
  history                    every fragment at the debugged pixel (fragments only)
  list [LINE]           [l]  source around the current (or given) line
  disasm                [x]  bytecode around the current instruction
  watch [VAR]           [w]  record VAR's values (and stop on changes); alone: histories
  info breakpoints|locals|watch
  help, quit            [h, q]
Conditions: variable paths, numbers, true/false, < <= > >= == !=, !, &&, ||.
Going back replays the workgroup from its start, so registers, masks and
memory (buffers and workgroup memory) are all as they were.";

impl Debugger {
    /// A debugger over `session`; `file` and `source` are the shader's.
    pub fn new(session: Session, file: &str, source: &str) -> Debugger {
        Debugger {
            session,
            types: TypeTable::from_source(source),
            lines: source.lines().map(str::to_string).collect(),
            file: file.to_string(),
            breakpoints: Vec::new(),
            watches: Vec::new(),
            next_id: 1,
            time_limit: None,
        }
    }

    /// Let each command that runs the invocation (`step`, `continue`,
    /// `reverse-step`, ...) run for at most `limit`: then it stops where
    /// it is, says so, and the session goes on. The time is measured by a
    /// watchdog that requests the session's stop ([`Session::stop`]),
    /// which Ctrl-C may request too.
    pub fn set_time_limit(&mut self, limit: Option<Duration>) {
        self.time_limit = limit;
    }

    /// The session being debugged.
    pub fn session(&self) -> &Session {
        &self.session
    }

    /// What to print when the session starts: the invocation and where it is.
    pub fn banner(&self) -> String {
        let s = self.session.selection();
        let p = self.session.program();
        let w = self.session.warp().width();
        let lanes = format!("{w} lane{}", if w == 1 { "" } else { "s" });
        match s.invocation {
            Invocation::Compute => {}
            Invocation::Fragment {
                pixel,
                sample,
                pass,
                draw,
                primitive,
            } => {
                let helpers = self.session.helper_lanes().count_ones();
                return format!(
                    "debugging `{}` in {}: the fragment at pixel {},{} (sample {sample}) of pass {pass}, draw {draw}, primitive {primitive} is lane {} of its warp ({lanes}, {helpers} helper{})\n{}",
                    p.entry,
                    self.file,
                    pixel[0],
                    pixel[1],
                    s.lane,
                    if helpers == 1 { "" } else { "s" },
                    self.where_text()
                );
            }
            Invocation::Vertex {
                index,
                instance,
                pass,
                draw,
            } => {
                return format!(
                    "debugging `{}` in {}: vertex {index} of instance {instance} in pass {pass}, draw {draw} is lane {} of its warp ({lanes})\n{}",
                    p.entry,
                    self.file,
                    s.lane,
                    self.where_text()
                );
            }
        }
        let id = |v: [u32; 3]| format!("{},{},{}", v[0], v[1], v[2]);
        format!(
            "debugging `{}` in {}: global id {} (workgroup {}, local index {}) is lane {} of warp {} ({} lane{})\n{}",
            p.entry,
            self.file,
            id(s.global_id),
            id(s.workgroup_id),
            s.local_index,
            s.lane,
            s.warp,
            w,
            if w == 1 { "" } else { "s" },
            self.where_text()
        )
    }

    /// Run one command line and return what to print.
    pub fn execute(&mut self, line: &str) -> Reply {
        let command = match command::parse(line) {
            Ok(Some(c)) => c,
            Ok(None) => return reply(String::new()),
            Err(e) => return reply(format!("error: {e}\n")),
        };
        let text = match command {
            Command::Quit => {
                return Reply {
                    text: String::new(),
                    quit: true,
                    stopped: None,
                }
            }
            Command::Step
            | Command::Next
            | Command::Finish
            | Command::StepInstruction
            | Command::Continue
            | Command::Run
            | Command::ReverseStep
            | Command::ReverseContinue => return self.run_command(line.trim(), command),
            _ => self.run(command),
        };
        reply(text)
    }

    /// Run a command that moves the invocation, under the time limit: a
    /// stop (the limit, Ctrl-C) ends it where it is, and is withdrawn.
    fn run_command(&mut self, line: &str, command: Command) -> Reply {
        let stop = self.session.stop();
        let before = self.session.steps();
        let dog = Watchdog::start(stop.clone(), self.time_limit);
        let text = self.run(command);
        drop(dog);
        let stopped = stop.reason();
        stop.clear();
        let note = match stopped {
            None => String::new(),
            Some(StopReason::Timeout) => format!(
                "stopped: `{line}` ran longer than its time limit of {} s (--timeout), {} instructions from where it started\n",
                self.time_limit.map_or(0.0, |t| t.as_secs_f64()),
                self.session.steps().abs_diff(before)
            ),
            Some(StopReason::Interrupted) => format!(
                "interrupted: `{line}` stopped {} instructions from where it started\n",
                self.session.steps().abs_diff(before)
            ),
        };
        Reply {
            text: note + &text,
            quit: false,
            stopped,
        }
    }

    /// Carry out `command` (`quit`, which `execute` answers, does nothing).
    fn run(&mut self, command: Command) -> String {
        match command {
            Command::Quit => String::new(),
            Command::Help => format!("{HELP}\n"),
            Command::Break(kind) => self.add_breakpoint(kind),
            Command::Delete(id) => self.delete(id),
            Command::Step => self.resume(Mode::Step),
            Command::Next => self.resume(Mode::Next(self.session.depth())),
            Command::Finish => {
                let depth = self.session.depth();
                if depth == 0 {
                    format!(
                        "error: `finish`: already in the entry point `{}` (use `continue` or `run`)\n",
                        self.session.program().entry
                    )
                } else {
                    self.resume(Mode::Finish(depth))
                }
            }
            Command::StepInstruction => self.resume(Mode::StepInstruction),
            Command::Continue => self.resume(Mode::Continue),
            Command::Run => self.resume(Mode::Run),
            Command::ReverseStep => self.reverse_step(),
            Command::ReverseContinue => self.reverse_continue(),
            Command::Print(None) | Command::Info(InfoTopic::Locals) => self.locals(),
            Command::Print(Some(path)) => match self.lookup(&path) {
                Ok(v) => format!("{path} = {v}\n"),
                Err(e) => format!("error: {e}\n"),
            },
            Command::Lanes(path) => self.lanes(&path),
            Command::Backtrace => self.backtrace(),
            Command::List(line) => self.list(line),
            Command::Disasm => self.disasm(),
            Command::Watch(Some(path)) => self.add_watch(path),
            Command::Watch(None) | Command::Info(InfoTopic::Watch) => self.watch_histories(),
            Command::Info(InfoTopic::Breakpoints) => self.info_breakpoints(),
            Command::History => self.history(),
        }
    }

    // ---- breakpoints -------------------------------------------------------

    fn add_breakpoint(&mut self, kind: BreakKind) -> String {
        let id = self.next_id;
        let (kind, note) = match kind {
            BreakKind::Line { line, condition } => {
                let locs = &self.session.program().debug.locs;
                let Some(code_line) = locs.iter().map(|l| l.line).filter(|&l| l >= line).min()
                else {
                    return format!("error: line {line} has no code, nor does any line after it\n");
                };
                let note = if code_line == line {
                    String::new()
                } else {
                    format!(" (line {line} has no code)")
                };
                (
                    BreakKind::Line {
                        line: code_line,
                        condition,
                    },
                    note,
                )
            }
            other => (other, String::new()),
        };
        self.next_id += 1;
        let bp = Breakpoint { id, kind, hits: 0 };
        let text = format!("{}{note}\n", self.describe(&bp));
        self.breakpoints.push(bp);
        text
    }

    fn describe(&self, bp: &Breakpoint) -> String {
        let lane = self.session.selection().lane;
        match &bp.kind {
            BreakKind::Line { line, condition } => {
                let cond = condition
                    .as_ref()
                    .map_or(String::new(), |c| format!(" if {c}"));
                format!("breakpoint {} at line {line}{cond}", bp.id)
            }
            BreakKind::Nan { any_lane: false } => format!(
                "breakpoint {} on the first NaN or infinity in lane {lane}",
                bp.id
            ),
            BreakKind::Nan { any_lane: true } => format!(
                "breakpoint {} on the first NaN or infinity in any lane",
                bp.id
            ),
            BreakKind::Race { any_lane: false } => {
                format!("breakpoint {} on a data race in lane {lane}", bp.id)
            }
            BreakKind::Race { any_lane: true } => {
                format!("breakpoint {} on a data race in any lane", bp.id)
            }
            BreakKind::Diverge => format!("breakpoint {} on divergent branches", bp.id),
        }
    }

    fn delete(&mut self, id: u32) -> String {
        if let Some(i) = self.breakpoints.iter().position(|b| b.id == id) {
            self.breakpoints.remove(i);
            return format!("deleted breakpoint {id}\n");
        }
        if let Some(i) = self.watches.iter().position(|w| w.id == id) {
            self.watches.remove(i);
            return format!("deleted watch {id}\n");
        }
        format!("error: no breakpoint or watch {id} (see `info breakpoints`)\n")
    }

    fn info_breakpoints(&self) -> String {
        if self.breakpoints.is_empty() && self.watches.is_empty() {
            return "no breakpoints or watches\n".into();
        }
        let mut out = String::new();
        for bp in &self.breakpoints {
            let _ = writeln!(out, "{}, hit {} times", self.describe(bp), bp.hits);
        }
        for w in &self.watches {
            let _ = writeln!(out, "watch {}: {}", w.id, w.path);
        }
        out
    }

    /// The breakpoints that stop the warp in its state after `entry` ran:
    /// the event breakpoints of `entry`, and the line breakpoints of the
    /// next instruction. Returns their ids and what to say.
    fn hits(&self, entry: Option<&TraceEntry>) -> Vec<(u32, String)> {
        let mut out = Vec::new();
        let lane = self.session.selection().lane;
        for bp in &self.breakpoints {
            match (&bp.kind, entry) {
                (BreakKind::Nan { any_lane }, Some(e)) => {
                    let lanes = if *any_lane {
                        e.nan_lanes
                    } else {
                        e.nan_lanes & 1 << lane
                    };
                    if lanes != 0 {
                        out.push((bp.id, self.nan_text(bp.id, e, lanes)));
                    }
                }
                (BreakKind::Race { any_lane }, Some(e)) => {
                    // `entry` is the last instruction the warp issued.
                    let step = self.session.steps().saturating_sub(1);
                    let hits = self.session.race_hits(step);
                    let hit = hits
                        .iter()
                        .find(|h| h.lane as usize == lane)
                        .or_else(|| hits.first().filter(|_| *any_lane));
                    if let Some(hit) = hit {
                        out.push((bp.id, self.race_text(bp.id, e, hit)));
                    }
                }
                (BreakKind::Diverge, Some(e)) if e.diverged => {
                    out.push((bp.id, self.diverge_text(bp.id, e)));
                }
                (BreakKind::Line { line, condition }, _) => {
                    let pc = self.session.pc();
                    if !self.session.at_line_start() || self.session.loc(pc).line != *line {
                        continue;
                    }
                    match condition {
                        None => out.push((bp.id, format!("breakpoint {}, line {line}", bp.id))),
                        Some(c) => match expr::eval(c, &|p| self.lookup(p)) {
                            Ok(true) => out
                                .push((bp.id, format!("breakpoint {}, line {line} ({c})", bp.id))),
                            Ok(false) => {}
                            Err(e) => out.push((
                                bp.id,
                                format!(
                                    "breakpoint {}, line {line}: cannot evaluate `{c}`: {e}",
                                    bp.id
                                ),
                            )),
                        },
                    }
                }
                _ => {}
            }
        }
        out
    }

    fn nan_text(&self, id: u32, e: &TraceEntry, lanes: u64) -> String {
        let program = self.session.program();
        let lane = self.session.selection().lane;
        let first = if lanes >> lane & 1 == 1 {
            lane
        } else {
            lanes.trailing_zeros() as usize
        };
        let Some(&op) = program.code.get(e.pc as usize) else {
            return format!("breakpoint {id}: NaN or infinity");
        };
        // The first result that is not finite in that lane.
        let results = session::float_results(&op);
        let dst = results
            .iter()
            .map(|(d, _)| *d)
            .find(|d| !f32::from_bits(self.session.reg(*d)[first]).is_finite())
            .or(results.first().map(|(d, _)| *d))
            .unwrap_or_default();
        let bits = self.session.reg(dst)[first];
        let what = if f32::from_bits(bits).is_nan() {
            "NaN"
        } else {
            "an infinity"
        };
        let loc = self.session.loc(e.pc);
        let who = self.session.lane_label(first);
        let into = match self.flows_into(e.pc, dst) {
            Some(v) => format!("; it flows into `{}` ({})", v.name, v.type_name),
            None => String::new(),
        };
        format!(
            "breakpoint {id}: {what} made in lane {first} ({who}) by `{op}` at line {}:{}{into}",
            loc.line, loc.column
        )
    }

    /// The variable that the value written to `dst` at `pc` lands in: one
    /// whose registers hold `dst`, or the target of the first move of `dst`
    /// after `pc`.
    fn flows_into(&self, pc: Pc, dst: wgsim_vm::bytecode::Reg) -> Option<&VarInfo> {
        let program = self.session.program();
        let holding = |reg: wgsim_vm::bytecode::Reg, at: Pc| {
            program.debug.vars.iter().find(|v| {
                (v.scope.start..v.scope.end.max(v.scope.start + 1)).contains(&at)
                    && (v.first.0..v.first.0 + v.components.len() as u32).contains(&reg.0)
            })
        };
        if let Some(v) = holding(dst, pc + 1) {
            return Some(v);
        }
        for (i, op) in program
            .code
            .iter()
            .enumerate()
            .skip(pc as usize + 1)
            .take(256)
        {
            let target = match *op {
                Op::Mov { dst: d, src } | Op::MovMasked { dst: d, src } if src == dst => d,
                Op::StoreIdx { base, src, .. } if src == dst => base,
                _ => continue,
            };
            if let Some(v) = holding(target, i as Pc + 1) {
                return Some(v);
            }
        }
        None
    }

    fn race_text(&self, id: u32, e: &TraceEntry, hit: &crate::check::RaceHit) -> String {
        let loc = self.session.loc(e.pc);
        let who = self.session.lane_label(hit.lane as usize);
        let o = &hit.other;
        let same_group = o.invocation.workgroup_id() == Some(self.session.selection().workgroup_id);
        let other = match o.invocation {
            crate::check::Invocation::Compute {
                local_invocation_id: [lx, ly, lz],
                ..
            } if same_group => format!("local ({lx}, {ly}, {lz})"),
            other => other.to_string(),
        };
        let order = if !same_group {
            "nothing orders storage accesses of different workgroups".to_string()
        } else if hit.workgroup_memory {
            "no workgroupBarrier() between them".to_string()
        } else {
            "no storageBarrier() between them".to_string()
        };
        format!(
            "breakpoint {id}: data race ({}): {who} {} `{}` at line {}:{}, which {other} {} at line {}:{} ({order})",
            hit.kind,
            if hit.write { "writes" } else { "reads" },
            hit.element,
            loc.line,
            loc.column,
            if o.write { "wrote" } else { "read" },
            o.line,
            o.column,
        )
    }

    fn diverge_text(&self, id: u32, e: &TraceEntry) -> String {
        let Some(&op) = self.session.program().code.get(e.pc as usize) else {
            return format!("breakpoint {id}: the warp diverges");
        };
        let loc = self.session.loc(e.pc);
        let taken = match op {
            Op::If { cond, .. } | Op::BreakIf { cond } => {
                let c = self.session.reg(cond);
                let taken = (0..c.len())
                    .filter(|&l| e.exec >> l & 1 == 1 && c[l] != 0)
                    .count();
                format!(": {taken} of {} active lanes take it", e.exec.count_ones())
            }
            _ => String::new(),
        };
        format!(
            "breakpoint {id}: the warp diverges at `{op}` at line {}:{}{taken}",
            loc.line, loc.column
        )
    }

    // ---- running -----------------------------------------------------------

    fn resume(&mut self, mode: Mode) -> String {
        if self.session.finished() {
            return "error: the invocation has finished (go back with `reverse-step` or `reverse-continue`)\n".into();
        }
        let mut out = String::new();
        // A breakpoint on the very first line stops before anything runs.
        if mode == Mode::Continue && self.session.steps() == 0 {
            if let Some(text) = self.stop_for(None) {
                return text + &self.where_text();
            }
        }
        for _ in 0..MAX_STEPS_PER_COMMAND {
            let Some(entry) = self.session.advance() else {
                break;
            };
            let changes = self.record_watches();
            if self.session.finished() {
                return out + &self.finished_text();
            }
            if self.session.stop_requested().is_some() {
                return out + &self.where_text();
            }
            if mode != Mode::Run {
                if let Some(text) = self.stop_for(Some(&entry)) {
                    return text + &self.where_text();
                }
            }
            if mode == Mode::Continue && !changes.is_empty() {
                for c in changes {
                    let _ = writeln!(out, "{c}");
                }
                return out + &self.where_text();
            }
            let at_line = self.session.at_line_start();
            let stop = match mode {
                Mode::Step => at_line,
                Mode::Next(depth) => at_line && self.session.depth() <= depth,
                Mode::Finish(depth) => {
                    if self.session.depth() < depth {
                        let funcs = &self.session.program().functions;
                        let name = self.function_name_at_depth(depth, funcs);
                        let _ = writeln!(out, "run till exit from `{name}`");
                        true
                    } else {
                        false
                    }
                }
                Mode::StepInstruction => true,
                Mode::Continue | Mode::Run => false,
            };
            if stop {
                return out + &self.where_text();
            }
        }
        if self.session.finished() {
            return out + &self.finished_text();
        }
        out + &format!(
            "stopped after {MAX_STEPS_PER_COMMAND} instructions without reaching a stop (endless loop?)\n{}",
            self.where_text()
        )
    }

    fn function_name_at_depth(
        &self,
        _depth: usize,
        funcs: &[wgsim_vm::bytecode::FunctionInfo],
    ) -> String {
        // The function just left: the callee of the last executed CallEnd's frame.
        let trace = self.session.trace();
        let mut level = 0i64;
        for e in trace.iter().rev().skip(1) {
            match self.session.program().code.get(e.pc as usize) {
                Some(Op::CallEnd) => level += 1,
                Some(&Op::CallBegin { func }) => {
                    if level == 0 {
                        return funcs
                            .get(func as usize)
                            .map_or("?".into(), |f| f.name.clone());
                    }
                    level -= 1;
                }
                _ => {}
            }
        }
        "?".into()
    }

    /// If a breakpoint stops the warp now, count it and say so.
    fn stop_for(&mut self, entry: Option<&TraceEntry>) -> Option<String> {
        let hits = self.hits(entry);
        if hits.is_empty() {
            return None;
        }
        let mut text = String::new();
        for (id, line) in hits {
            if let Some(bp) = self.breakpoints.iter_mut().find(|b| b.id == id) {
                bp.hits += 1;
            }
            let _ = writeln!(text, "{line}");
        }
        Some(text)
    }

    fn finished_text(&self) -> String {
        let steps = self.session.steps();
        match self.session.trap() {
            Some(e) => {
                let what = match self.session.selection().invocation {
                    Invocation::Compute => "the workgroup",
                    _ => "the warp",
                };
                format!(
                    "error: {e}\n{what} stopped after {steps} instructions of the selected warp\n"
                )
            }
            None => format!("the invocation finished ({steps} instructions issued by its warp)\n"),
        }
    }

    /// Record every watch's value after a step; the changes, as text.
    fn record_watches(&mut self) -> Vec<String> {
        let steps = self.session.steps();
        let line = self
            .session
            .trace()
            .last()
            .map_or(0, |e| self.session.loc(e.pc).line);
        let values: Vec<Option<String>> = self
            .watches
            .iter()
            .map(|w| self.lookup(&w.path).ok().map(|v| v.to_string()))
            .collect();
        let mut changes = Vec::new();
        for (w, value) in self.watches.iter_mut().zip(values) {
            let Some(value) = value else { continue };
            let last = w.history.last().map(|h| h.2.clone());
            if last.as_deref() != Some(value.as_str()) {
                changes.push(match &last {
                    Some(old) => format!("watch {}: {} = {value} (was {old})", w.id, w.path),
                    None => format!("watch {}: {} = {value}", w.id, w.path),
                });
                w.history.push((steps, line, value));
            }
        }
        changes
    }

    /// Replay from the start to `steps`, recording watch histories afresh.
    fn replay_to(&mut self, steps: u64) {
        self.session.rewind(0);
        for w in &mut self.watches {
            w.history.clear();
        }
        while self.session.steps() < steps
            && !self.session.finished()
            && self.session.stop_requested().is_none()
        {
            self.session.advance();
            self.record_watches();
        }
    }

    fn reverse_step(&mut self) -> String {
        let steps = self.session.steps();
        if steps == 0 {
            return "error: already at the start of the invocation\n".into();
        }
        let target = self.session.trace()[..steps as usize]
            .iter()
            .rposition(|e| e.line_start)
            .unwrap_or(0) as u64;
        self.go_back(target);
        self.where_text()
    }

    fn reverse_continue(&mut self) -> String {
        let current = self.session.steps();
        if current == 0 {
            return "error: already at the start of the invocation\n".into();
        }
        // Replay from the start, noting where a breakpoint would stop.
        self.session.rewind(0);
        let mut last = None;
        if !self.hits(None).is_empty() {
            last = Some(0);
        }
        while self.session.steps() + 1 < current && self.session.stop_requested().is_none() {
            let Some(entry) = self.session.advance() else {
                break;
            };
            if !self.hits(Some(&entry)).is_empty() {
                last = Some(self.session.steps());
            }
        }
        match last {
            Some(target) => {
                self.go_back(target);
                let hits = self.stop_for(self.session.trace().last().copied().as_ref());
                hits.unwrap_or_default() + &self.where_text()
            }
            None => {
                self.go_back(0);
                format!(
                    "no breakpoint stops before this point: back at the start\n{}",
                    self.where_text()
                )
            }
        }
    }

    fn go_back(&mut self, target: u64) {
        self.session.rewind(target);
        for w in &mut self.watches {
            w.history.retain(|h| h.0 <= target);
        }
    }

    // ---- inspection --------------------------------------------------------

    /// The variables of frame `function` (an index into
    /// `Program::functions`) in scope now, innermost first, without the
    /// shadowed ones: [`scope::in_scope`] at the current instruction.
    pub(super) fn scope_of(&self, function: u32) -> Vec<&VarInfo> {
        scope::in_scope(
            &self.session.program().debug.vars,
            self.session.pc(),
            function,
        )
    }

    /// The variable `name` as the innermost frame sees it now.
    pub(super) fn find_var(&self, name: &str) -> Result<&VarInfo, ValueError> {
        scope::lookup(
            &self.session.program().debug.vars,
            self.session.pc(),
            self.session.function(),
            name,
        )
        .ok_or_else(|| {
            let line = self.session.loc(self.session.pc()).line;
            ValueError(format!("no variable `{name}` in scope at line {line}"))
        })
    }

    /// The value of `var` in `lane` (zeros past the warp's lanes).
    pub(super) fn value_in_lane(&self, var: &VarInfo, lane: usize) -> Value {
        let ty = self.types.var_type(&var.type_name, &var.components);
        let bits = (0..var.components.len() as u32)
            .map(|i| self.session.reg(var.first.offset(i)).get(lane).copied())
            .map(Option::unwrap_or_default)
            .collect();
        Value { ty, bits }
    }

    /// The value of `path` in the selected lane.
    pub fn lookup(&self, path: &Path) -> Result<Value, ValueError> {
        let var = self.find_var(&path.root)?;
        self.value_in_lane(var, self.session.selection().lane)
            .project(&path.steps)
    }

    /// `info locals` (and `print` alone): the variables of the current
    /// frame in scope, innermost first.
    fn locals(&self) -> String {
        let mut out = String::new();
        let functions = &self.session.program().functions;
        for v in self.scope_of(self.session.function()) {
            let value = self.value_in_lane(v, self.session.selection().lane);
            let place = if v.module_scope {
                "module scope".to_string()
            } else {
                let func = functions
                    .get(v.function as usize)
                    .map_or("?", |f| f.name.as_str());
                format!("in `{func}`")
            };
            let _ = writeln!(out, "{}: {} = {value}  ({place})", v.name, v.type_name);
        }
        if out.is_empty() {
            let line = self.session.loc(self.session.pc()).line;
            out = format!("no variables in scope at line {line}\n");
        }
        out
    }

    fn lanes(&self, path: &Path) -> String {
        let var = match self.find_var(&path.root) {
            Ok(v) => v,
            Err(e) => return format!("error: {e}\n"),
        };
        let warp = self.session.warp();
        let exec = warp.exec_mask();
        let valid = self.session.valid_lanes();
        let (helpers, discarded) = (self.session.helper_lanes(), self.session.discarded_lanes());
        let sel = self.session.selection();
        let width = warp.width();
        let mut out = format!(
            "{path} in the {} lanes of warp {} (exec mask {:#0w$b}, lane 0 rightmost):\n",
            width,
            sel.warp,
            exec,
            w = width + 2
        );
        for lane in 0..width {
            if valid >> lane & 1 == 0 {
                let _ = writeln!(out, "  lanes {lane}..{} hold no invocation", width - 1);
                break;
            }
            let value = match self.value_in_lane(var, lane).project(&path.steps) {
                Ok(v) => v.to_string(),
                Err(e) => return format!("error: {e}\n"),
            };
            let who = self.session.lane_label(lane);
            let mark = if lane == sel.lane { '*' } else { ' ' };
            let bit = 1u64 << lane;
            let state = if discarded & bit != 0 {
                format!("(discarded) {value}")
            } else if helpers & bit != 0 {
                format!("(helper) {value}")
            } else if exec & bit != 0 {
                value
            } else {
                format!("(inactive) {value}")
            };
            let _ = writeln!(out, "{mark} lane {lane:>2} ({who}): {state}");
        }
        out
    }

    fn history(&self) -> String {
        match self.session.selection().invocation {
            Invocation::Fragment { pixel, .. } => {
                graphics::format_history(pixel, self.session.history())
            }
            _ => "error: `history` is for fragments (debug one with --pixel)\n".into(),
        }
    }

    fn backtrace(&self) -> String {
        let functions = &self.session.program().functions;
        let name = |f: u32| functions.get(f as usize).map_or("?", |f| f.name.as_str());
        let stack = self.session.call_stack();
        let loc = self.session.loc(self.session.pc());
        let mut out = format!(
            "#0 `{}` at line {}:{}\n",
            name(self.session.function()),
            loc.line,
            loc.column
        );
        for (i, (_, call_pc)) in stack.iter().enumerate().rev() {
            let caller = if i == 0 { 0 } else { stack[i - 1].0 };
            let l = self.session.loc(*call_pc);
            let _ = writeln!(
                out,
                "#{} `{}` at line {}:{}",
                stack.len() - i,
                name(caller),
                l.line,
                l.column
            );
        }
        out
    }

    fn source_line(&self, line: u32) -> &str {
        self.lines
            .get((line as usize).wrapping_sub(1))
            .map_or("", String::as_str)
    }

    fn list(&self, around: Option<u32>) -> String {
        let current = self.session.loc(self.session.pc()).line;
        let center = around.unwrap_or(current);
        if center == 0 || center as usize > self.lines.len() {
            return format!(
                "error: line {center} is outside {} ({} lines)\n",
                self.file,
                self.lines.len()
            );
        }
        let first = center.saturating_sub(5).max(1);
        let last = (center + 5).min(self.lines.len() as u32);
        let mut out = String::new();
        for l in first..=last {
            let mark = if l == current { "=>" } else { "  " };
            let bp = if self
                .breakpoints
                .iter()
                .any(|b| matches!(b.kind, BreakKind::Line { line, .. } if line == l))
            {
                'b'
            } else {
                ' '
            };
            let _ = writeln!(out, "{mark}{bp}{l:>4} | {}", self.source_line(l));
        }
        out
    }

    fn disasm(&self) -> String {
        let program = self.session.program();
        let pc = self.session.pc() as usize;
        let first = pc.saturating_sub(5);
        let last = (pc + 6).min(program.code.len());
        let mut out = String::new();
        for (i, op) in program.code.iter().enumerate().take(last).skip(first) {
            let mark = if i == pc { "=>" } else { "  " };
            let line = self.session.loc(i as Pc).line;
            let _ = writeln!(out, "{mark} {i:>5}  line {line:>4}  {op}");
        }
        out
    }

    fn add_watch(&mut self, path: Path) -> String {
        let id = self.next_id;
        self.next_id += 1;
        self.watches.push(Watch {
            id,
            path: path.clone(),
            history: Vec::new(),
        });
        // The history from the start of the invocation up to here.
        let steps = self.session.steps();
        self.replay_to(steps);
        let now = match self.lookup(&path) {
            Ok(v) => format!("{path} = {v}"),
            Err(e) => format!("{path} is not readable here ({e})"),
        };
        format!("watch {id}: {now}\n")
    }

    fn watch_histories(&self) -> String {
        if self.watches.is_empty() {
            return "no watches (add one with `watch VAR`)\n".into();
        }
        let mut out = String::new();
        for w in &self.watches {
            let _ = writeln!(out, "watch {}: {}", w.id, w.path);
            if w.history.is_empty() {
                let _ = writeln!(out, "  (no value yet)");
            }
            for (step, line, value) in &w.history {
                let _ = writeln!(out, "  after instruction {step}, line {line}: {value}");
            }
        }
        out
    }

    /// Where the selected invocation is: line, column, function and the
    /// source line.
    fn where_text(&self) -> String {
        if self.session.finished() {
            return self.finished_text();
        }
        let pc = self.session.pc();
        let loc = self.session.loc(pc);
        let functions = &self.session.program().functions;
        let func = functions
            .get(self.session.function() as usize)
            .map_or("?", |f| f.name.as_str());
        let lane = self.session.selection().lane;
        let inactive = if self.session.discarded_lanes() >> lane & 1 == 1 {
            format!(" (lane {lane} has discarded: it runs on as a helper)")
        } else if self.session.lane_active() {
            String::new()
        } else {
            format!(" (lane {} is inactive here)", self.session.selection().lane)
        };
        format!(
            "line {}:{} in `{func}`, instruction {pc}{inactive}\n{:>4} | {}\n",
            loc.line,
            loc.column,
            loc.line,
            self.source_line(loc.line)
        )
    }
}

fn reply(text: String) -> Reply {
    Reply {
        text,
        quit: false,
        stopped: None,
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::compute::Buffer;
    use proptest::prelude::*;
    use wgsim_compiler::{compile, CompileOptions, ShaderModule};

    const SHADER: &str = r#"@group(0) @binding(0) var<storage, read_write> out: array<f32>;
fn half(v: f32) -> f32 {
    let h = v * 0.5;
    return h;
}
@compute @workgroup_size(4)
fn main(@builtin(local_invocation_index) li: u32) {
    var x = f32(li);
    if (li > 1u) {
        x = half(x) / (x - 2.0);
    }
    out[li] = x;
}
"#;

    fn debugger() -> Debugger {
        let module = ShaderModule::parse("t.wgsl", SHADER).unwrap();
        let program = compile(&module, None, &CompileOptions::default()).unwrap();
        let buffers = [Buffer::zeroed(0, 0, 16)];
        let session = Session::new(program, &buffers, [1, 1, 1], 4, [2, 0, 0]).unwrap();
        Debugger::new(session, "t.wgsl", SHADER)
    }

    #[test]
    fn a_nan_from_a_division_in_an_inlined_branch() {
        let mut d = debugger();
        assert_eq!(
            d.execute("break nan").text,
            "breakpoint 1 on the first NaN or infinity in lane 2\n"
        );
        let stop = d.execute("continue").text;
        // Lane 2 computes half(2.0) / (2.0 - 2.0) = 1.0 / 0.0.
        assert!(
            stop.contains("an infinity made in lane 2 (global id 2,0,0) by `fdiv"),
            "{stop}"
        );
        assert!(stop.contains("at line 10:"), "{stop}");
        assert!(stop.contains("flows into `x` (f32)"), "{stop}");
        assert!(d.execute("quit").quit);
    }

    proptest! {
        #![proptest_config(ProptestConfig::with_cases(48))]
        /// Any sequence of (possibly malformed) commands gets replies, and
        /// every error is one line.
        #[test]
        fn no_command_panics(lines in proptest::collection::vec(
            "(break|b|step|next|finish|stepi|continue|run|reverse-step|reverse-continue|print|lanes|bt|list|disasm|watch|info|delete|help|x|q)( (nan|any|diverge|[0-9]{1,2}|x|h|li|v|locals|breakpoints|watch|if|x > 1|x.y|x\\[3\\]|<|&&|\\)|\\$))*",
            1..12,
        )) {
            let mut d = debugger();
            for line in &lines {
                let reply = d.execute(line);
                if let Some(first) = reply.text.lines().next() {
                    if first.starts_with("error:") && !first.contains("finished") {
                        prop_assert_eq!(reply.text.lines().count(), 1, "{}: {}", line, reply.text);
                    }
                }
            }
        }
    }
}
