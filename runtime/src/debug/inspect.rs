//! Structured access to a [`Debugger`]'s state, for front ends that are
//! not a text prompt (the Debug Adapter Protocol server of `wgsim dap`).
//!
//! The text commands stay the one way to *change* the session: every
//! resume and every breakpoint goes through [`Debugger::execute`], so a
//! front end built on this module behaves exactly as `wgsim debug` does.
//! What this module adds is reading the state back as data instead of
//! text: why the warp stopped ([`Stop`]), its lanes ([`LaneInfo`]), the
//! inlined call stack ([`FrameInfo`]), the variables of one frame in any
//! lane ([`ScopeVar`]), and expressions of the debugger's language
//! evaluated in any lane ([`Evaluated`]).

use super::command::BreakKind;
use super::debugger::Debugger;
use super::expr::{self, parse_expr};
use super::path::Path;
use super::syntax::{lex_with_columns, parse_path, Parser};
use super::value::{Ty, Value, ValueError};
use std::fmt;

/// How to resume the warp: one of the debugger's moving commands.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Resume {
    /// `step`: to the next source line, into inlined calls.
    StepIn,
    /// `next`: to the next source line, over inlined calls.
    Next,
    /// `finish`: out of the current inlined call.
    StepOut,
    /// `stepi`: one instruction.
    StepInstruction,
    /// `continue`: to the next breakpoint.
    Continue,
    /// `run`: to the end, ignoring breakpoints.
    Run,
    /// `reverse-step`: back to the start of the previous source line.
    StepBack,
    /// `reverse-continue`: back to the previous breakpoint stop.
    ReverseContinue,
}

impl Resume {
    /// The debugger command that performs it.
    pub fn command(self) -> &'static str {
        match self {
            Resume::StepIn => "step",
            Resume::Next => "next",
            Resume::StepOut => "finish",
            Resume::StepInstruction => "stepi",
            Resume::Continue => "continue",
            Resume::Run => "run",
            Resume::StepBack => "reverse-step",
            Resume::ReverseContinue => "reverse-continue",
        }
    }
}

/// Why the warp is where it is after a resume.
#[derive(Clone, Debug, PartialEq, Eq)]
pub enum StopReason {
    /// Back at the very start of the invocation (nothing issued yet).
    Entry,
    /// A step or a reverse step ended (or a watched variable changed).
    Step,
    /// Line breakpoints stopped it (their ids).
    Breakpoint(Vec<u32>),
    /// A NaN or infinity breakpoint stopped it (their ids).
    Nan(Vec<u32>),
    /// A divergent-branch breakpoint stopped it (their ids).
    Diverge(Vec<u32>),
    /// A data-race breakpoint stopped it (their ids).
    Race(Vec<u32>),
    /// The invocation ran to its end.
    Finished,
    /// A run-time error stopped the workgroup (its message).
    Trapped(String),
    /// The command was stopped early, where it was: its time limit passed
    /// or Ctrl-C (the message saying so).
    Paused(String),
}

/// The outcome of [`Debugger::resume_to_stop`].
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct Stop {
    pub reason: StopReason,
    /// What `wgsim debug` would have printed.
    pub text: String,
}

/// A resume the debugger refused (`finish` in the entry point, stepping
/// back at the start, moving after the end): its one-line message.
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct Refused(pub String);

impl fmt::Display for Refused {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(&self.0)
    }
}

/// One lane of the selected warp.
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct LaneInfo {
    pub lane: usize,
    /// The global invocation id the lane runs.
    pub global_id: [u32; 3],
    /// The lane is in the exec mask now.
    pub active: bool,
    /// The lane runs as a helper (fragment quads only).
    pub helper: bool,
    /// The lane was discarded (demoted to a helper).
    pub discarded: bool,
    /// The lane is the one the session follows.
    pub selected: bool,
    /// `lane 3 (gid 3,0,0)`, with notes for the selected and inactive lanes.
    pub label: String,
}

/// One frame of the inlined call stack.
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct FrameInfo {
    /// The function, as an index into `Program::functions`.
    pub function_id: u32,
    pub function: String,
    /// Where the frame is: the current instruction for the innermost
    /// frame, the call for the others (1-based; 0 when unknown).
    pub line: u32,
    pub column: u32,
}

/// A variable of one frame, in one lane.
#[derive(Clone, Debug, PartialEq)]
pub struct ScopeVar {
    pub name: String,
    /// Its WGSL type, as the compiler recorded it.
    pub type_name: String,
    pub value: Value,
}

/// A line breakpoint as the debugger bound it.
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct BoundBreakpoint {
    pub id: u32,
    /// The line it stops at: the first line at or after the requested
    /// one that has code (`None` for event breakpoints).
    pub line: Option<u32>,
}

/// The value of an expression of the debugger's language.
#[derive(Clone, Debug, PartialEq)]
pub enum Evaluated {
    /// A variable path (`p.pos.x`, `a[2]`).
    Value(Value),
    /// A condition (`x > 1.0 && i != 3`).
    Bool(bool),
}

impl Debugger {
    /// The shader file being debugged, as given to [`Debugger::new`].
    pub fn source_file(&self) -> &str {
        &self.file
    }

    /// Run one of the moving commands and say where it stopped, or why it
    /// did not move.
    pub fn resume_to_stop(&mut self, how: Resume) -> Result<Stop, Refused> {
        let before = self.breakpoint_hits();
        let steps = self.session.steps();
        let reply = self.execute(how.command());
        let text = reply.text;
        if let Some(message) = text.strip_prefix("error: ") {
            if self.session.steps() == steps {
                return Err(Refused(message.lines().next().unwrap_or("").to_string()));
            }
        }
        let reason = match reply.stopped {
            Some(_) if !self.session.finished() => {
                StopReason::Paused(text.lines().next().unwrap_or("").to_string())
            }
            _ => self.stop_reason_since(&before),
        };
        Ok(Stop { reason, text })
    }

    /// Why the warp is where it is, given the breakpoint hit counts
    /// before the last command: the breakpoints whose counts grew stopped it.
    fn stop_reason_since(&self, before: &[(u32, u64)]) -> StopReason {
        if self.session.finished() {
            return match self.session.trap() {
                Some(e) => StopReason::Trapped(e.to_string()),
                None => StopReason::Finished,
            };
        }
        let grew =
            |id: u32, hits: u64| before.iter().find(|b| b.0 == id).is_none_or(|b| hits > b.1);
        let (mut lines, mut nans, mut diverges) = (Vec::new(), Vec::new(), Vec::new());
        let mut races = Vec::new();
        for bp in self.breakpoints.iter().filter(|b| grew(b.id, b.hits)) {
            match bp.kind {
                BreakKind::Line { .. } => lines.push(bp.id),
                BreakKind::Nan { .. } => nans.push(bp.id),
                BreakKind::Race { .. } => races.push(bp.id),
                BreakKind::Diverge => diverges.push(bp.id),
            }
        }
        if !races.is_empty() {
            StopReason::Race(races)
        } else if !nans.is_empty() {
            StopReason::Nan(nans)
        } else if !diverges.is_empty() {
            StopReason::Diverge(diverges)
        } else if !lines.is_empty() {
            StopReason::Breakpoint(lines)
        } else if self.session.steps() == 0 {
            StopReason::Entry
        } else {
            StopReason::Step
        }
    }

    fn breakpoint_hits(&self) -> Vec<(u32, u64)> {
        self.breakpoints.iter().map(|b| (b.id, b.hits)).collect()
    }

    /// Add a breakpoint from the text after `break` (`12`, `12 if x > 1`,
    /// `nan`, `nan any`, `diverge`); the debugger's message if it refuses.
    pub fn add_breakpoint_text(&mut self, spec: &str) -> Result<BoundBreakpoint, String> {
        let count = self.breakpoints.len();
        let text = self.execute(&format!("break {spec}")).text;
        match self.breakpoints.last() {
            Some(bp) if self.breakpoints.len() > count => Ok(BoundBreakpoint {
                id: bp.id,
                line: match bp.kind {
                    BreakKind::Line { line, .. } => Some(line),
                    _ => None,
                },
            }),
            _ => Err(text
                .trim_end()
                .trim_start_matches("error: ")
                .to_string()
                .replace('\n', " ")),
        }
    }

    /// Remove breakpoint `id` (unknown ids are ignored).
    pub fn remove_breakpoint(&mut self, id: u32) {
        if self.breakpoints.iter().any(|b| b.id == id) {
            self.execute(&format!("delete {id}"));
        }
    }

    /// The lanes of the selected warp that hold an invocation.
    pub fn lane_infos(&self) -> Vec<LaneInfo> {
        let warp = self.session.warp();
        let (exec, helpers, discarded) = (warp.exec_mask(), warp.helpers(), warp.discarded());
        let valid = self.session.valid_lanes();
        let selected = self.session.selection().lane;
        let finished = self.session.finished();
        (0..warp.width())
            .filter(|&l| valid >> l & 1 == 1)
            .map(|lane| {
                let global_id = self.session.global_id_of(lane);
                let bit = |m: u64| m >> lane & 1 == 1;
                let active = bit(exec) && !finished;
                let mut label = format!(
                    "lane {lane} (gid {},{},{})",
                    global_id[0], global_id[1], global_id[2]
                );
                if lane == selected {
                    label.push_str(" [selected]");
                }
                if bit(discarded) {
                    label.push_str(" (discarded)");
                } else if bit(helpers) {
                    label.push_str(" (helper)");
                }
                if !active && !finished {
                    label.push_str(" (inactive)");
                }
                LaneInfo {
                    lane,
                    global_id,
                    active,
                    helper: bit(helpers),
                    discarded: bit(discarded),
                    selected: lane == selected,
                    label,
                }
            })
            .collect()
    }

    /// The inlined call stack, innermost frame first. The warp runs in
    /// lockstep, so every lane has this stack.
    pub fn stack_frames(&self) -> Vec<FrameInfo> {
        let functions = &self.session.program().functions;
        let frame = |function_id: u32, pc| {
            let loc = self.session.loc(pc);
            FrameInfo {
                function_id,
                function: functions
                    .get(function_id as usize)
                    .map_or_else(|| "?".to_string(), |f| f.name.clone()),
                line: loc.line,
                column: loc.column,
            }
        };
        let stack = self.session.call_stack();
        let mut frames = vec![frame(self.session.function(), self.session.pc())];
        for (i, &(_, call_pc)) in stack.iter().enumerate().rev() {
            let caller = if i == 0 { 0 } else { stack[i - 1].0 };
            frames.push(frame(caller, call_pc));
        }
        frames
    }

    /// The variables of function `function_id`'s frame in scope now, with
    /// their values in `lane`: the variables `info locals` lists when that
    /// frame is the innermost ([`super::scope::in_scope`]).
    pub fn scope_variables(&self, function_id: u32, lane: usize) -> Vec<ScopeVar> {
        self.scope_of(function_id)
            .into_iter()
            .map(|v| ScopeVar {
                name: v.name.clone(),
                type_name: v.type_name.clone(),
                value: self.value_in_lane(v, lane),
            })
            .collect()
    }

    /// The value of `path` in `lane` (the variable of that name the
    /// innermost frame sees, as `print` finds it).
    pub fn lookup_in_lane(&self, path: &Path, lane: usize) -> Result<Value, ValueError> {
        let var = self.find_var(&path.root)?;
        self.value_in_lane(var, lane).project(&path.steps)
    }

    /// Evaluate `text`, a variable path or a condition of the debugger's
    /// language, in `lane`.
    pub fn evaluate_in_lane(&self, text: &str, lane: usize) -> Result<Evaluated, String> {
        let (tokens, columns) = lex_with_columns(text).map_err(|e| e.0)?;
        if tokens.is_empty() {
            return Err("nothing to evaluate".into());
        }
        let mut p = Parser::new(&tokens, &columns);
        if let Ok(path) = parse_path(&mut p) {
            if p.at_end() {
                return self
                    .lookup_in_lane(&path, lane)
                    .map(Evaluated::Value)
                    .map_err(|e| e.0);
            }
        }
        let mut p = Parser::new(&tokens, &columns);
        let e = parse_expr(&mut p).map_err(|e| e.0)?;
        if !p.at_end() {
            return Err(format!("unexpected text after `{e}` in `{text}`"));
        }
        expr::eval(&e, &|path| self.lookup_in_lane(path, lane)).map(Evaluated::Bool)
    }
}

/// The parts of a structured value, for expanding it: `(name, path step
/// text, part)` for each vector component, matrix column, array element
/// and struct member; empty for scalars.
pub fn children(value: &Value) -> Vec<(String, String, Value)> {
    let slice = |ty: &Ty, start: usize| Value {
        ty: ty.clone(),
        bits: value.bits[start..start + ty.registers()].to_vec(),
    };
    match &value.ty {
        Ty::Vector(n, k) => (0..*n as usize)
            .map(|i| {
                let name = ["x", "y", "z", "w"][i].to_string();
                (name.clone(), format!(".{name}"), slice(&Ty::Scalar(*k), i))
            })
            .collect(),
        Ty::Matrix { columns, rows } => {
            let column = Ty::Vector(*rows, wgsim_vm::bytecode::ScalarKind::Float);
            (0..*columns as usize)
                .map(|i| {
                    (
                        format!("[{i}]"),
                        format!("[{i}]"),
                        slice(&column, i * *rows as usize),
                    )
                })
                .collect()
        }
        Ty::Array(element, n) => (0..*n as usize)
            .map(|i| {
                (
                    format!("[{i}]"),
                    format!("[{i}]"),
                    slice(element, i * element.registers()),
                )
            })
            .collect(),
        Ty::Struct(_, members) => {
            let mut start = 0;
            members
                .iter()
                .map(|(name, ty)| {
                    let part = slice(ty, start);
                    start += ty.registers();
                    (name.clone(), format!(".{name}"), part)
                })
                .collect()
        }
        Ty::Scalar(_) | Ty::Flat(..) => Vec::new(),
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::compute::Buffer;
    use crate::debug::session::Session;
    use wgsim_compiler::{compile, CompileOptions, ShaderModule};
    use wgsim_vm::bytecode::ScalarKind;

    /// For global id 5 (lane 1 of warp 1 with 4 lanes): the loop adds
    /// 0..5, so after it `acc` is 10; `scale(10, 3)` is 31.
    const SHADER: &str = r#"struct Pair {
    a: f32,
    b: vec2<f32>,
}
@group(0) @binding(0) var<storage, read_write> out: array<f32>;
fn scale(v: f32, k: f32) -> f32 {
    let s = v * k;
    return s + 1.0;
}
@compute @workgroup_size(8)
fn main(@builtin(global_invocation_id) gid: vec3<u32>) {
    var acc = 0.0;
    for (var i = 0u; i < gid.x; i++) {
        acc += f32(i);
    }

    let p = Pair(acc, vec2<f32>(acc * 2.0, f32(gid.x)));
    let r = scale(p.a, 3.0);
    out[gid.x] = r + p.b.x;
}
"#;

    fn debugger() -> Debugger {
        let module = ShaderModule::parse("t.wgsl", SHADER).unwrap();
        let program = compile(&module, None, &CompileOptions::default()).unwrap();
        let buffers = [Buffer::zeroed(0, 0, 32)];
        let session = Session::new(program, &buffers, [1, 1, 1], 4, [5, 0, 0]).unwrap();
        Debugger::new(session, "t.wgsl", SHADER)
    }

    fn f32_of(v: &Value) -> f32 {
        let (kind, bits) = v.as_scalar().unwrap();
        assert_eq!(kind, ScalarKind::Float);
        f32::from_bits(bits)
    }

    fn var<'a>(vars: &'a [ScopeVar], name: &str) -> &'a ScopeVar {
        vars.iter().find(|v| v.name == name).unwrap()
    }

    #[test]
    fn breakpoints_bind_to_lines_with_code() {
        let mut d = debugger();
        let bp = d.add_breakpoint_text("16").unwrap();
        // Line 16 is blank: the breakpoint binds to line 17.
        assert_eq!(bp.line, Some(17));
        assert!(d.add_breakpoint_text("40").unwrap_err().contains("no code"));
        assert!(d.add_breakpoint_text("14 if )").is_err());
        let nan = d.add_breakpoint_text("nan").unwrap();
        assert_eq!(nan.line, None);
        d.remove_breakpoint(bp.id);
        d.remove_breakpoint(999);
        assert_eq!(d.breakpoints.len(), 1);
    }

    #[test]
    fn a_conditional_breakpoint_stops_with_its_reason_and_values() {
        let mut d = debugger();
        let bp = d.add_breakpoint_text("14 if i == 3").unwrap();
        let stop = d.resume_to_stop(Resume::Continue).unwrap();
        assert_eq!(stop.reason, StopReason::Breakpoint(vec![bp.id]));
        let frames = d.stack_frames();
        assert_eq!(frames.len(), 1);
        assert_eq!((frames[0].function.as_str(), frames[0].line), ("main", 14));
        let vars = d.scope_variables(frames[0].function_id, 1);
        // acc = 0 + 1 + 2 before the iteration with i == 3.
        assert_eq!(f32_of(&var(&vars, "acc").value), 3.0);
        assert_eq!(
            var(&vars, "i").value.as_scalar(),
            Some((ScalarKind::Uint, 3))
        );
        let gid = &var(&vars, "gid").value;
        let parts = children(gid);
        assert_eq!(
            parts.iter().map(|p| p.0.as_str()).collect::<Vec<_>>(),
            ["x", "y", "z"]
        );
        assert_eq!(parts[0].2.as_scalar(), Some((ScalarKind::Uint, 5)));
        // Lane 0 runs global id 4: three iterations in, it is inactive
        // only once i reaches 4, so it is still active here with i == 3.
        let lanes = d.lane_infos();
        assert_eq!(lanes.len(), 4);
        assert_eq!(lanes[0].global_id, [4, 0, 0]);
        assert!(lanes.iter().all(|l| l.active));
        assert!(lanes[1].selected && lanes[1].label.contains("[selected]"));
        // Evaluations in another lane read that lane's registers.
        assert_eq!(
            d.evaluate_in_lane("gid.x", 3),
            Ok(Evaluated::Value(Value::scalar(ScalarKind::Uint, 7)))
        );
        assert_eq!(
            d.evaluate_in_lane("acc > 2.5 && i == 3", 1),
            Ok(Evaluated::Bool(true))
        );
        assert!(d.evaluate_in_lane("nope", 1).unwrap_err().contains("nope"));
        assert!(d.evaluate_in_lane("acc >", 1).is_err());
        assert!(d.evaluate_in_lane("", 1).is_err());
    }

    #[test]
    fn stepping_into_out_of_and_back_across_an_inlined_call() {
        let mut d = debugger();
        d.add_breakpoint_text("18").unwrap();
        d.resume_to_stop(Resume::Continue).unwrap();
        assert_eq!(d.stack_frames()[0].line, 18);
        let refused = d.resume_to_stop(Resume::StepOut).unwrap_err();
        assert!(refused.0.contains("entry point"), "{refused}");
        let mut steps = 0;
        while d.stack_frames().len() == 1 {
            assert_eq!(
                d.resume_to_stop(Resume::StepIn).unwrap().reason,
                StopReason::Step
            );
            steps += 1;
            assert!(steps < 10);
        }
        let frames = d.stack_frames();
        assert_eq!(frames[0].function, "scale");
        assert_eq!((frames[1].function.as_str(), frames[1].line), ("main", 18));
        let vars = d.scope_variables(frames[0].function_id, 1);
        assert_eq!(f32_of(&var(&vars, "v").value), 10.0);
        // The caller's frame still shows its own variables.
        let outer = d.scope_variables(frames[1].function_id, 1);
        let p = &var(&outer, "p").value;
        let members = children(p);
        assert_eq!(members[0].0, "a");
        assert_eq!(f32_of(&members[0].2), 10.0);
        assert_eq!(f32_of(&children(&members[1].2)[0].2), 20.0);
        d.resume_to_stop(Resume::StepOut).unwrap();
        assert_eq!(d.stack_frames().len(), 1);
        let back = d.resume_to_stop(Resume::StepBack).unwrap();
        assert_eq!(back.reason, StopReason::Step);
        assert_eq!(d.stack_frames()[0].function, "scale");
        let stop = d.resume_to_stop(Resume::Run).unwrap();
        assert_eq!(stop.reason, StopReason::Finished);
        assert!(d.lane_infos().iter().all(|l| !l.active));
        assert!(d.resume_to_stop(Resume::Next).is_err());
        let back = d.resume_to_stop(Resume::ReverseContinue).unwrap();
        assert_eq!(back.reason, StopReason::Breakpoint(vec![1]));
        while d.resume_to_stop(Resume::StepBack).is_ok() {}
        assert_eq!(d.session().steps(), 0);
    }

    #[test]
    fn a_nan_breakpoint_is_its_own_reason() {
        const NAN: &str = "@group(0) @binding(0) var<storage, read_write> out: array<f32>;
@compute @workgroup_size(2)
fn main(@builtin(local_invocation_index) li: u32) {
    let x = f32(li);
    out[li] = x / (x - 1.0);
}
";
        let module = ShaderModule::parse("n.wgsl", NAN).unwrap();
        let program = compile(&module, None, &CompileOptions::default()).unwrap();
        let session =
            Session::new(program, &[Buffer::zeroed(0, 0, 8)], [1, 1, 1], 2, [1, 0, 0]).unwrap();
        let mut d = Debugger::new(session, "n.wgsl", NAN);
        let bp = d.add_breakpoint_text("nan").unwrap();
        let stop = d.resume_to_stop(Resume::Continue).unwrap();
        assert_eq!(stop.reason, StopReason::Nan(vec![bp.id]), "{}", stop.text);
        assert_eq!(d.source_file(), "n.wgsl");
    }
}
