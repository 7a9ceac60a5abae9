//! One debugging session: the protocol state around a [`Debugger`] and
//! the answer to every request (the mapping of DAP's objects onto the
//! warp is in the crate's documentation).

use crate::framing::write_message;
use crate::launch::{
    launch_command_line, launch_debugger, shown, string_arg, strings_arg, LaunchOptions,
};
use serde_json::{json, Map, Value as Json};
use std::collections::HashMap;
use std::io::{self, Write};
use std::path::{Path, PathBuf};
use wgsim_runtime::debug::command;
use wgsim_runtime::debug::inspect::{children, Evaluated, Resume, Stop, StopReason};
use wgsim_runtime::debug::value::{Ty, Value};
use wgsim_runtime::debug::Debugger;

/// A line breakpoint as the client asked for it.
#[derive(Clone, Debug, PartialEq)]
pub(crate) struct Requested {
    /// The client's id for it (ours, given in the `setBreakpoints` response).
    id: i64,
    /// 1-based.
    line: u32,
    condition: Option<String>,
    /// The debugger's breakpoint, once bound.
    bound: Option<u32>,
}

/// What a `variablesReference` stands for.
#[derive(Clone, Debug)]
pub(crate) enum Ref {
    /// The variables of a frame's function, in a lane.
    Locals { lane: usize, function_id: u32 },
    /// The warp's state, seen from a lane.
    Warp { lane: usize },
    /// A structured value and the path that reads it.
    Value { value: Value, path: String },
}

/// One debugging session: the protocol state around a [`Debugger`].
pub(crate) struct Server<W> {
    pub(crate) out: W,
    /// Where input that cannot be answered is also reported (standard
    /// error for `wgsim dap`).
    log: fn(&str),
    /// The last `seq` sent.
    seq: i64,
    lines_start_at1: bool,
    columns_start_at1: bool,
    debugger: Option<Debugger>,
    /// The debugged shader, absolute when it could be resolved.
    source: PathBuf,
    options: LaunchOptions,
    configured: bool,
    started: bool,
    terminated: bool,
    /// Line breakpoints by the source path the client gave.
    requested: HashMap<String, Vec<Requested>>,
    next_breakpoint_id: i64,
    /// Exception filters set, and the debugger's breakpoints for them.
    filters: Vec<String>,
    filter_breakpoints: Vec<u32>,
    /// `(lane, level)` of each frame id handed out since the last stop.
    frames: Vec<(usize, usize)>,
    /// What each `variablesReference` handed out since the last stop means.
    refs: Vec<Ref>,
    /// The last stop, for `exceptionInfo`.
    last_stop: Option<Stop>,
    /// Events to send after the current response.
    events: Vec<Json>,
}

/// The exception breakpoint filters: id, label, description, and the
/// debugger's `break` arguments.
pub(crate) const FILTERS: [(&str, &str, &str, &str); 5] = [
    (
        "nan",
        "NaN or infinity (selected lane)",
        "Stop at the first instruction that makes a NaN or an infinity from finite operands in the selected lane",
        "nan",
    ),
    (
        "nan-any",
        "NaN or infinity (any lane)",
        "Stop at the first instruction that makes a NaN or an infinity from finite operands in any active lane",
        "nan any",
    ),
    (
        "diverge",
        "Divergent branch",
        "Stop at a branch where the warp's active lanes split",
        "diverge",
    ),
    (
        "race",
        "Data race (selected lane)",
        "Stop at an access of the selected lane to workgroup or storage memory that races with an earlier access by another invocation",
        "race",
    ),
    (
        "race-any",
        "Data race (any lane)",
        "Stop at an access of any lane to workgroup or storage memory that races with an earlier access by another invocation",
        "race any",
    ),
];

/// A request's failure: the `message` of a `success: false` response.
pub(crate) type Failure = String;

impl<W: Write> Server<W> {
    pub(crate) fn new(out: W, log: fn(&str)) -> Self {
        Server {
            out,
            log,
            seq: 0,
            lines_start_at1: true,
            columns_start_at1: true,
            debugger: None,
            source: PathBuf::new(),
            options: LaunchOptions::default(),
            configured: false,
            started: false,
            terminated: false,
            requested: HashMap::new(),
            next_breakpoint_id: 1,
            filters: Vec::new(),
            filter_breakpoints: Vec::new(),
            frames: Vec::new(),
            refs: Vec::new(),
            last_stop: None,
            events: Vec::new(),
        }
    }

    fn send(&mut self, mut message: Json) -> io::Result<()> {
        self.seq += 1;
        message["seq"] = json!(self.seq);
        write_message(&mut self.out, &message)
    }

    /// Queue an event, sent after the response to the current request.
    fn event(&mut self, event: &str, body: Json) {
        self.events
            .push(json!({ "type": "event", "event": event, "body": body }));
    }

    fn output(&mut self, category: &str, text: &str) {
        if !text.is_empty() {
            self.event("output", json!({ "category": category, "output": text }));
        }
    }

    /// Report input that cannot be answered: to the log, and to the client
    /// (an `output` event, category `stderr`), now.
    pub(crate) fn notify(&mut self, text: &str) -> io::Result<()> {
        (self.log)(text);
        self.notify_client(text)
    }

    /// Tell the client only (an `output` event, category `stderr`), now.
    pub(crate) fn notify_client(&mut self, text: &str) -> io::Result<()> {
        self.output("stderr", &format!("wgsim dap: {text}\n"));
        self.flush_events()
    }

    /// Answer one message; `false` once the client has disconnected.
    pub(crate) fn handle(&mut self, body: &[u8]) -> io::Result<bool> {
        let message: Json = match serde_json::from_slice(body) {
            Ok(m) => m,
            Err(e) => {
                // The framing is intact, so the next message can be read.
                let text = format!("a message is not JSON ({e}); ignored");
                self.notify(&text)?;
                return Ok(true);
            }
        };
        let seq = message.get("seq").and_then(Json::as_i64);
        let command = message.get("command").and_then(Json::as_str);
        let kind = message.get("type").and_then(Json::as_str);
        let (Some(seq), Some(command), Some("request")) = (seq, command, kind) else {
            if kind == Some("response") || kind == Some("event") {
                return Ok(true); // answers to reverse requests: none are sent
            }
            let missing = match (message.is_object(), seq, command) {
                (false, ..) => format!("it is {}, not an object", kind_of(&message)),
                (true, None, _) => match message.get("seq") {
                    None => "it has no `seq`".to_string(),
                    Some(v) => format!("its `seq` is {}, not an integer", shown(v)),
                },
                (true, _, None) => match message.get("command") {
                    None => "it has no `command`".to_string(),
                    Some(v) => format!("its `command` is {}, not a string", shown(v)),
                },
                (true, Some(_), Some(_)) => match message.get("type") {
                    None => "it has no `type`".to_string(),
                    Some(v) => format!("its `type` is {}, not \"request\"", shown(v)),
                },
            };
            let text = format!(
                "a message is not a request ({missing}: a request needs `type`: \"request\", an integer `seq` and a string `command`); ignored"
            );
            match (seq, command) {
                (Some(seq), Some(command)) => {
                    let command = command.to_string();
                    self.respond(seq, &command, Err(text))?
                }
                _ => self.notify(&text)?,
            }
            return Ok(true);
        };
        let command = command.to_string();
        let empty = Map::new();
        let arguments = match message.get("arguments") {
            Some(Json::Object(a)) => a,
            None | Some(Json::Null) => &empty,
            Some(a) => {
                let text = format!("`arguments` must be an object, not {}", shown(a));
                self.respond(seq, &command, Err(text))?;
                return Ok(true);
            }
        };
        let result = self.dispatch(&command, arguments);
        self.respond(seq, &command, result)?;
        Ok(command != "disconnect")
    }

    fn respond(
        &mut self,
        request_seq: i64,
        command: &str,
        result: Result<Json, Failure>,
    ) -> io::Result<()> {
        let mut response = json!({
            "type": "response",
            "request_seq": request_seq,
            "command": command,
            "success": result.is_ok(),
        });
        match result {
            Ok(Json::Null) => {}
            Ok(body) => response["body"] = body,
            Err(message) => {
                // A failed request changes nothing: drop what it queued.
                self.events.retain(|e| e["event"] == "output");
                response["message"] = json!(message);
            }
        }
        self.send(response)?;
        self.flush_events()
    }

    fn flush_events(&mut self) -> io::Result<()> {
        for event in std::mem::take(&mut self.events) {
            self.send(event)?;
        }
        Ok(())
    }

    fn dispatch(&mut self, command: &str, args: &Map<String, Json>) -> Result<Json, Failure> {
        match command {
            "initialize" => self.initialize(args),
            "launch" => self.launch(args),
            "attach" => Err("wgsim dap starts its own session: use `launch`".into()),
            "setBreakpoints" => self.set_breakpoints(args),
            "setExceptionBreakpoints" => self.set_exception_breakpoints(args),
            "configurationDone" => self.configuration_done(),
            "threads" => self.threads(),
            "stackTrace" => self.stack_trace(args),
            "scopes" => self.scopes(args),
            "variables" => self.variables(args),
            "next" => self.resume(args, Resume::Next),
            "stepIn" => self.resume(args, Resume::StepIn),
            "stepOut" => self.resume(args, Resume::StepOut),
            "stepBack" => self.resume(args, Resume::StepBack),
            "continue" => self.resume(args, Resume::Continue),
            "reverseContinue" => self.resume(args, Resume::ReverseContinue),
            "pause" => Ok(Json::Null), // every request runs to a stop before the next
            "evaluate" => self.evaluate(args),
            "exceptionInfo" => self.exception_info(),
            "terminate" => {
                if !self.terminated {
                    self.terminated = true;
                    self.event("terminated", json!({}));
                }
                Ok(Json::Null)
            }
            "disconnect" => Ok(Json::Null),
            other => {
                let name: String = other.chars().take(80).collect();
                let cut = if name.len() < other.len() { "..." } else { "" };
                Err(format!(
                    "wgsim dap does not support the `{name}{cut}` request"
                ))
            }
        }
    }

    // ---- configuration ----------------------------------------------------

    fn initialize(&mut self, args: &Map<String, Json>) -> Result<Json, Failure> {
        let lines = opt_bool(args, "linesStartAt1")?.unwrap_or(true);
        let columns = opt_bool(args, "columnsStartAt1")?.unwrap_or(true);
        self.lines_start_at1 = lines;
        self.columns_start_at1 = columns;
        self.event("initialized", json!({}));
        let filters: Vec<Json> = FILTERS
            .iter()
            .map(|(filter, label, description, _)| {
                json!({ "filter": filter, "label": label, "description": description, "default": false })
            })
            .collect();
        Ok(json!({
            "supportsConfigurationDoneRequest": true,
            "supportsConditionalBreakpoints": true,
            "supportsStepBack": true,
            "supportsEvaluateForHovers": true,
            "supportsTerminateRequest": true,
            "supportsExceptionInfoRequest": true,
            "supportsSteppingGranularity": true,
            "supportsHitConditionalBreakpoints": false,
            "supportsFunctionBreakpoints": false,
            "supportsSetVariable": false,
            "supportsRestartRequest": false,
            "exceptionBreakpointFilters": filters,
        }))
    }

    fn launch(&mut self, args: &Map<String, Json>) -> Result<Json, Failure> {
        if self.debugger.is_some() {
            return Err("a session is running already (one launch per `wgsim dap`)".into());
        }
        if let Some(cwd) = args.get("cwd") {
            let cwd = string_arg(cwd, "cwd")?;
            std::env::set_current_dir(&cwd).map_err(|e| format!("`cwd` {cwd}: {e}"))?;
        }
        let (cli, options) = launch_command_line(args)?;
        let debugger = launch_debugger(&cli)?;
        let file = PathBuf::from(debugger.source_file());
        self.source = std::fs::canonicalize(&file).unwrap_or(file);
        self.output("console", &debugger.banner());
        self.debugger = Some(debugger);
        self.options = options;
        // Breakpoints set before the launch bind now.
        let paths: Vec<String> = self.requested.keys().cloned().collect();
        for path in paths {
            for bp in self.bind_source(&path) {
                self.event(
                    "breakpoint",
                    json!({ "reason": "changed", "breakpoint": bp }),
                );
            }
        }
        self.apply_filters()?;
        if self.configured {
            self.start();
        }
        Ok(Json::Null)
    }

    fn configuration_done(&mut self) -> Result<Json, Failure> {
        self.configured = true;
        if self.debugger.is_some() && !self.started {
            self.start();
        }
        Ok(Json::Null)
    }

    /// Set the invocation going once launched and configured.
    fn start(&mut self) {
        self.started = true;
        if self.options.no_debug {
            self.run_to_stop(Resume::Run);
        } else if self.options.stop_on_entry {
            self.report_stop(Stop {
                reason: StopReason::Entry,
                text: String::new(),
            });
        } else {
            self.run_to_stop(Resume::Continue);
        }
    }

    fn source_json(&self) -> Json {
        let name = self
            .source
            .file_name()
            .map_or_else(String::new, |n| n.to_string_lossy().into_owned());
        json!({ "name": name, "path": self.source.display().to_string() })
    }

    /// `path` names the debugged shader.
    fn is_debugged_source(&self, path: &str) -> bool {
        let given = Path::new(path);
        std::fs::canonicalize(given).map_or(given == self.source, |p| p == self.source)
    }

    fn client_line(&self, line: u32) -> i64 {
        line as i64 - i64::from(!self.lines_start_at1)
    }

    fn client_column(&self, column: u32) -> i64 {
        column as i64 - i64::from(!self.columns_start_at1)
    }

    fn set_breakpoints(&mut self, args: &Map<String, Json>) -> Result<Json, Failure> {
        let source = match args.get("source") {
            Some(Json::Object(source)) => source,
            None | Some(Json::Null) => return Err("`source` is missing".into()),
            Some(v) => return Err(format!("`source` must be an object, not {}", shown(v))),
        };
        let path = match (opt_str(source, "path")?, opt_str(source, "name")?) {
            (Some(path), _) | (None, Some(path)) => path.to_string(),
            (None, None) => return Err("`source` has no `path`".into()),
        };
        let one_based = self.lines_start_at1;
        let line_of = |v: &Json, what: &str| {
            let first = if one_based { 1 } else { 0 };
            v.as_u64()
                .filter(|&l| l >= first)
                .and_then(|l| u32::try_from((l - first).checked_add(1)?).ok())
                .ok_or_else(|| {
                    format!(
                        "`{what}` must be a line number ({first} to {}), not {}",
                        u32::MAX as u64 - 1 + first,
                        shown(v)
                    )
                })
        };
        let mut wanted = Vec::new();
        if let Some(list) = args.get("breakpoints").filter(|v| !v.is_null()) {
            let list = list
                .as_array()
                .ok_or_else(|| format!("`breakpoints` must be an array, not {}", shown(list)))?;
            for (i, bp) in list.iter().enumerate() {
                let bp = bp.as_object().ok_or_else(|| {
                    format!("`breakpoints[{i}]` must be an object, not {}", shown(bp))
                })?;
                let line = match bp.get("line") {
                    Some(v) => line_of(v, &format!("breakpoints[{i}].line"))?,
                    None => return Err(format!("`breakpoints[{i}].line` is missing")),
                };
                let condition = opt_str(bp, "condition")
                    .map_err(|e| format!("breakpoints[{i}]: {e}"))?
                    .map(str::trim)
                    .filter(|c| !c.is_empty())
                    .map(str::to_string);
                wanted.push((line, condition));
            }
        } else if let Some(lines) = args.get("lines").filter(|v| !v.is_null()) {
            let lines = lines
                .as_array()
                .ok_or_else(|| format!("`lines` must be an array, not {}", shown(lines)))?;
            for (i, l) in lines.iter().enumerate() {
                wanted.push((line_of(l, &format!("lines[{i}]"))?, None));
            }
        }
        // Replace the source's breakpoints.
        if let Some(old) = self.requested.remove(&path) {
            if let Some(d) = &mut self.debugger {
                for id in old.iter().filter_map(|r| r.bound) {
                    d.remove_breakpoint(id);
                }
            }
        }
        let list = wanted
            .into_iter()
            .map(|(line, condition)| {
                let id = self.next_breakpoint_id;
                self.next_breakpoint_id += 1;
                Requested {
                    id,
                    line,
                    condition,
                    bound: None,
                }
            })
            .collect();
        self.requested.insert(path.clone(), list);
        let breakpoints = self.bind_source(&path);
        Ok(json!({ "breakpoints": breakpoints }))
    }

    /// Bind the requested breakpoints of `path` (if launched) and describe
    /// them as DAP `Breakpoint`s.
    fn bind_source(&mut self, path: &str) -> Vec<Json> {
        let mut list = self.requested.remove(path).unwrap_or_default();
        let ours = self.debugger.is_some() && self.is_debugged_source(path);
        let source = self.source_json();
        let mut out = Vec::new();
        for r in &mut list {
            let mut bp = json!({ "id": r.id, "verified": false, "line": self.client_line(r.line) });
            let Some(debugger) = self.debugger.as_mut() else {
                bp["message"] = json!("pending: the shader is not launched yet");
                out.push(bp);
                continue;
            };
            if !ours {
                bp["message"] = json!(format!(
                    "not the shader being debugged ({})",
                    self.source.display()
                ));
                out.push(bp);
                continue;
            }
            if let Some(id) = r.bound.take() {
                debugger.remove_breakpoint(id);
            }
            let spec = match &r.condition {
                Some(c) => format!("{} if {c}", r.line),
                None => r.line.to_string(),
            };
            match debugger.add_breakpoint_text(&spec) {
                Ok(bound) => {
                    r.bound = Some(bound.id);
                    bp["verified"] = json!(true);
                    bp["line"] = json!(self.client_line(bound.line.unwrap_or(r.line)));
                    bp["source"] = source.clone();
                }
                Err(message) => bp["message"] = json!(message),
            }
            out.push(bp);
        }
        self.requested.insert(path.to_string(), list);
        out
    }

    fn set_exception_breakpoints(&mut self, args: &Map<String, Json>) -> Result<Json, Failure> {
        let filters = match args.get("filters") {
            Some(v) => strings_arg(v, "filters")?,
            None => Vec::new(),
        };
        if let Some(bad) = filters
            .iter()
            .find(|f| !FILTERS.iter().any(|(id, ..)| id == f))
        {
            return Err(format!(
                "unknown exception filter `{bad}` (known: nan, nan-any, diverge)"
            ));
        }
        self.filters = filters;
        self.apply_filters()?;
        let verified = self.debugger.is_some();
        let breakpoints: Vec<Json> = self
            .filters
            .iter()
            .map(|_| json!({ "verified": verified }))
            .collect();
        Ok(json!({ "breakpoints": breakpoints }))
    }

    /// Make the debugger's event breakpoints those of the filters set.
    fn apply_filters(&mut self) -> Result<(), Failure> {
        let Some(debugger) = self.debugger.as_mut() else {
            return Ok(());
        };
        for id in self.filter_breakpoints.drain(..) {
            debugger.remove_breakpoint(id);
        }
        for filter in &self.filters {
            let spec = FILTERS
                .iter()
                .find(|(id, ..)| id == filter)
                .map_or("nan", |f| f.3);
            let bound = debugger.add_breakpoint_text(spec)?;
            self.filter_breakpoints.push(bound.id);
        }
        Ok(())
    }

    // ---- running ------------------------------------------------------------

    fn debugger(&self) -> Result<&Debugger, Failure> {
        self.debugger
            .as_ref()
            .ok_or_else(|| "no shader is launched yet (send `launch` first)".into())
    }

    fn resume(&mut self, args: &Map<String, Json>, how: Resume) -> Result<Json, Failure> {
        self.debugger()?;
        if !self.started {
            return Err("the session starts at `configurationDone`".into());
        }
        if let Some(id) = args.get("threadId") {
            self.lane_of_thread(Some(id))?;
        }
        let by_instruction = match opt_str(args, "granularity")? {
            None | Some("statement") | Some("line") => false,
            Some("instruction") => true,
            Some(other) => {
                return Err(format!(
                    "`granularity` must be \"statement\", \"line\" or \"instruction\", not {}",
                    shown(&json!(other))
                ))
            }
        };
        let how = match how {
            Resume::Next | Resume::StepIn if by_instruction => Resume::StepInstruction,
            other => other,
        };
        self.terminated = false;
        let debugger = self.debugger.as_mut().ok_or("no shader is launched")?;
        let stop = debugger.resume_to_stop(how).map_err(|r| r.0)?;
        self.report_stop(stop);
        Ok(match how {
            Resume::Continue => json!({ "allThreadsContinued": true }),
            _ => Json::Null,
        })
    }

    /// Resume and report, for starts (which have no request to fail).
    fn run_to_stop(&mut self, how: Resume) {
        let Some(debugger) = self.debugger.as_mut() else {
            return;
        };
        match debugger.resume_to_stop(how) {
            Ok(stop) => self.report_stop(stop),
            Err(refused) => self.output("stderr", &format!("{refused}\n")),
        }
    }

    /// Queue the events that tell the client where the warp stopped.
    fn report_stop(&mut self, stop: Stop) {
        self.frames.clear();
        self.refs.clear();
        let Some(debugger) = &self.debugger else {
            return;
        };
        let thread = debugger.session().selection().lane as i64 + 1;
        let first_line = stop.text.lines().next().unwrap_or("").to_string();
        let stopped = |reason: &str, description: &str| {
            json!({
                "reason": reason,
                "description": description,
                "threadId": thread,
                "allThreadsStopped": true,
            })
        };
        match &stop.reason {
            StopReason::Finished | StopReason::Trapped(_) => {
                let (category, code) = match stop.reason {
                    StopReason::Finished => ("console", 0),
                    _ => ("stderr", 1),
                };
                self.output(category, &stop.text);
                self.event("exited", json!({ "exitCode": code }));
                self.event("terminated", json!({}));
                self.terminated = true;
            }
            StopReason::Entry => self.event("stopped", stopped("entry", "entry")),
            StopReason::Paused(why) => {
                self.output("console", &stop.text);
                self.event("stopped", stopped("pause", why));
            }
            StopReason::Step => {
                if stop.text.starts_with("watch ") {
                    self.output("console", &stop.text);
                }
                self.event("stopped", stopped("step", "step"));
            }
            StopReason::Breakpoint(ids) => {
                let hit: Vec<i64> = ids.iter().filter_map(|&id| self.client_id(id)).collect();
                let mut body = stopped("breakpoint", &first_line);
                body["hitBreakpointIds"] = json!(hit);
                self.output("console", &stop.text);
                self.event("stopped", body);
            }
            StopReason::Nan(_) | StopReason::Diverge(_) | StopReason::Race(_) => {
                let what = match stop.reason {
                    StopReason::Nan(_) => "NaN or infinity",
                    StopReason::Race(_) => "data race",
                    _ => "divergent branch",
                };
                let mut body = stopped("exception", what);
                body["text"] = json!(first_line);
                self.output("console", &stop.text);
                self.event("stopped", body);
            }
        }
        self.last_stop = Some(stop);
    }

    /// The client's id of the debugger's breakpoint `id`.
    fn client_id(&self, id: u32) -> Option<i64> {
        self.requested
            .values()
            .flatten()
            .find(|r| r.bound == Some(id))
            .map(|r| r.id)
    }

    // ---- inspection ---------------------------------------------------------

    fn threads(&self) -> Result<Json, Failure> {
        let Some(debugger) = &self.debugger else {
            return Ok(json!({ "threads": [] }));
        };
        let threads: Vec<Json> = debugger
            .lane_infos()
            .iter()
            .map(|l| json!({ "id": l.lane as i64 + 1, "name": l.label }))
            .collect();
        Ok(json!({ "threads": threads }))
    }

    /// The lane of thread id `id`.
    fn lane_of_thread(&self, id: Option<&Json>) -> Result<usize, Failure> {
        let debugger = self.debugger()?;
        let id = id.ok_or("`threadId` is missing")?;
        let t = id
            .as_u64()
            .ok_or_else(|| format!("`threadId` must be a thread id, not {}", shown(id)))?;
        let lanes = debugger.lane_infos();
        lanes
            .iter()
            .find(|l| l.lane as u64 + 1 == t)
            .map(|l| l.lane)
            .ok_or_else(|| {
                format!(
                    "`threadId`: no thread {t}: the threads are the warp's lanes, 1 to {}",
                    lanes.len()
                )
            })
    }

    fn stack_trace(&mut self, args: &Map<String, Json>) -> Result<Json, Failure> {
        let lane = self.lane_of_thread(args.get("threadId"))?;
        let debugger = self.debugger()?;
        let frames = debugger.stack_frames();
        let finished = debugger.session().finished();
        let total = frames.len();
        let start = to_usize(opt_index(args, "startFrame")?.unwrap_or(0));
        let levels = match opt_index(args, "levels")? {
            Some(0) | None => total,
            Some(n) => to_usize(n),
        };
        let source = self.source_json();
        let mut out = Vec::new();
        for (level, f) in frames.iter().enumerate().skip(start).take(levels) {
            self.frames.push((lane, level));
            let mut frame = json!({
                "id": self.frames.len(),
                "name": f.function,
                "line": self.client_line(f.line.max(1)),
                "column": self.client_column(f.column.max(1)),
            });
            if !finished && f.line != 0 {
                frame["source"] = source.clone();
            }
            out.push(frame);
        }
        Ok(json!({ "stackFrames": out, "totalFrames": total }))
    }

    fn frame(&self, args: &Map<String, Json>) -> Result<(usize, usize), Failure> {
        let id = args.get("frameId").ok_or("`frameId` is missing")?;
        let i = id
            .as_u64()
            .ok_or_else(|| format!("`frameId` must be a frame id, not {}", shown(id)))?;
        self.frames
            .get(to_usize(i).wrapping_sub(1))
            .copied()
            .ok_or_else(|| format!("`frameId`: no frame {i} (frame ids last until the next step)"))
    }

    fn new_ref(&mut self, r: Ref) -> usize {
        self.refs.push(r);
        self.refs.len()
    }

    fn scopes(&mut self, args: &Map<String, Json>) -> Result<Json, Failure> {
        let (lane, level) = self.frame(args)?;
        let debugger = self.debugger()?;
        let function_id = debugger
            .stack_frames()
            .get(level)
            .map_or(0, |f| f.function_id);
        let locals = self.new_ref(Ref::Locals { lane, function_id });
        let warp = self.new_ref(Ref::Warp { lane });
        Ok(json!({ "scopes": [
            { "name": "Locals", "presentationHint": "locals", "variablesReference": locals, "expensive": false },
            { "name": "Warp", "presentationHint": "registers", "variablesReference": warp, "expensive": false },
        ]}))
    }

    /// A DAP `Variable` for `value`, expandable when it has parts.
    fn variable(&mut self, name: &str, type_name: &str, value: Value, path: String) -> Json {
        let parts = children(&value).len();
        let indexed = matches!(value.ty, Ty::Array(..) | Ty::Matrix { .. });
        let text = value.to_string();
        let reference = if parts > 0 {
            self.new_ref(Ref::Value {
                value,
                path: path.clone(),
            })
        } else {
            0
        };
        let mut v = json!({
            "name": name,
            "value": text,
            "type": type_name,
            "variablesReference": reference,
            "evaluateName": path,
        });
        if parts > 0 {
            let key = if indexed {
                "indexedVariables"
            } else {
                "namedVariables"
            };
            v[key] = json!(parts);
        }
        v
    }

    fn variables(&mut self, args: &Map<String, Json>) -> Result<Json, Failure> {
        let id = args
            .get("variablesReference")
            .ok_or("`variablesReference` is missing")?;
        let i = id.as_u64().ok_or_else(|| {
            format!(
                "`variablesReference` must be a reference number, not {}",
                shown(id)
            )
        })?;
        let start = to_usize(opt_index(args, "start")?.unwrap_or(0));
        let count = opt_index(args, "count")?;
        opt_str(args, "filter")?;
        let r = self
            .refs
            .get(to_usize(i).wrapping_sub(1))
            .cloned()
            .ok_or_else(|| {
                format!(
                    "`variablesReference`: no variables reference {i} (they last until the next step)"
                )
            })?;
        let mut out = Vec::new();
        match r {
            Ref::Locals { lane, function_id } => {
                let vars = self.debugger()?.scope_variables(function_id, lane);
                for v in vars {
                    let json = self.variable(&v.name, &v.type_name, v.value, v.name.clone());
                    out.push(json);
                }
            }
            Ref::Warp { lane } => out = self.warp_variables(lane)?,
            Ref::Value { value, path } => {
                for (name, step, part) in children(&value) {
                    let type_name = part.ty.to_string();
                    let json = self.variable(&name, &type_name, part, format!("{path}{step}"));
                    out.push(json);
                }
            }
        }
        let count = match count {
            Some(0) | None => out.len(),
            Some(n) => to_usize(n),
        };
        let out: Vec<Json> = out.into_iter().skip(start).take(count).collect();
        Ok(json!({ "variables": out }))
    }

    fn warp_variables(&self, lane: usize) -> Result<Vec<Json>, Failure> {
        let debugger = self.debugger()?;
        let session = debugger.session();
        let warp = session.warp();
        let width = warp.width();
        let sel = session.selection();
        let mask = |m: u64| format!("{m:#0w$b}", w = width + 2);
        let lanes = debugger.lane_infos();
        let this = lanes.iter().find(|l| l.lane == lane);
        let id = |v: [u32; 3]| format!("{},{},{}", v[0], v[1], v[2]);
        let rows = [
            ("exec mask", mask(warp.exec_mask()), "lane 0 rightmost"),
            (
                "active lanes",
                warp.exec_mask().count_ones().to_string(),
                "",
            ),
            (
                "valid lanes",
                mask(session.valid_lanes()),
                "lanes holding an invocation",
            ),
            ("this lane", lane.to_string(), ""),
            (
                "this lane active",
                this.is_some_and(|l| l.active).to_string(),
                "",
            ),
            (
                "this lane global id",
                this.map_or_else(String::new, |l| id(l.global_id)),
                "",
            ),
            (
                "selected lane",
                sel.lane.to_string(),
                "the lane stepping follows",
            ),
            ("warp", sel.warp.to_string(), "index in the workgroup"),
            ("warp size", width.to_string(), ""),
            ("workgroup id", id(sel.workgroup_id), ""),
            ("pc", session.pc().to_string(), "next instruction"),
            ("instructions issued", session.steps().to_string(), ""),
            ("call depth", session.depth().to_string(), "inlined calls"),
        ];
        Ok(rows
            .iter()
            .map(|(name, value, note)| {
                let name = match note.is_empty() {
                    true => name.to_string(),
                    false => format!("{name} ({note})"),
                };
                json!({ "name": name, "value": value, "variablesReference": 0 })
            })
            .collect())
    }

    fn evaluate(&mut self, args: &Map<String, Json>) -> Result<Json, Failure> {
        let expression = opt_str(args, "expression")?
            .ok_or("`expression` is missing")?
            .trim()
            .to_string();
        let context = opt_str(args, "context")?;
        if let Some(command) = expression.strip_prefix("-exec") {
            return self.raw_command(command.trim());
        }
        let lane = match args.get("frameId") {
            Some(_) => self.frame(args)?.0,
            None => self.debugger()?.session().selection().lane,
        };
        let evaluated = match self.debugger()?.evaluate_in_lane(&expression, lane) {
            Ok(e) => e,
            // In the Debug Console, a debugger command works without `-exec`.
            Err(_)
                if context == Some("repl")
                    && matches!(command::parse(&expression), Ok(Some(_))) =>
            {
                return self.raw_command(&expression);
            }
            Err(e) => return Err(e),
        };
        match evaluated {
            Evaluated::Bool(b) => {
                Ok(json!({ "result": b.to_string(), "type": "bool", "variablesReference": 0 }))
            }
            Evaluated::Value(value) => {
                let type_name = value.ty.to_string();
                let v = self.variable(&expression, &type_name, value, expression.clone());
                Ok(json!({
                    "result": v["value"],
                    "type": v["type"],
                    "variablesReference": v["variablesReference"],
                }))
            }
        }
    }

    /// `-exec COMMAND`: any debugger command, its text as the result; a
    /// command that moved the warp reports a stop like a step does.
    fn raw_command(&mut self, command: &str) -> Result<Json, Failure> {
        let debugger = self.debugger.as_mut().ok_or("no shader is launched yet")?;
        // A moving command stops like the matching request, reason included.
        let moving = match command::parse(command) {
            Ok(Some(c)) => match c {
                command::Command::Step => Some(Resume::StepIn),
                command::Command::Next => Some(Resume::Next),
                command::Command::Finish => Some(Resume::StepOut),
                command::Command::StepInstruction => Some(Resume::StepInstruction),
                command::Command::Continue => Some(Resume::Continue),
                command::Command::Run => Some(Resume::Run),
                command::Command::ReverseStep => Some(Resume::StepBack),
                command::Command::ReverseContinue => Some(Resume::ReverseContinue),
                _ => None,
            },
            _ => None,
        };
        if let (Some(how), true) = (moving, self.started) {
            let stop = debugger.resume_to_stop(how).map_err(|r| r.0)?;
            let text = stop.text.trim_end().to_string();
            self.report_stop(stop);
            return Ok(json!({ "result": text, "variablesReference": 0 }));
        }
        let before = (debugger.session().steps(), debugger.session().finished());
        let reply = debugger.execute(command);
        if reply.quit {
            return Err("end the session from the client (disconnect) instead of `quit`".into());
        }
        let session = debugger.session();
        let after = (session.steps(), session.finished());
        let trap = session.trap().map(str::to_string);
        if after != before && self.started {
            let reason = match (after.1, trap) {
                (false, _) if after.0 == 0 => StopReason::Entry,
                (false, _) => StopReason::Step,
                (true, None) => StopReason::Finished,
                (true, Some(e)) => StopReason::Trapped(e),
            };
            self.report_stop(Stop {
                reason,
                text: String::new(),
            });
        }
        Ok(json!({ "result": reply.text.trim_end(), "variablesReference": 0 }))
    }

    fn exception_info(&self) -> Result<Json, Failure> {
        let stop = self
            .last_stop
            .as_ref()
            .ok_or("the warp has not stopped yet")?;
        let (id, description) = match stop.reason {
            StopReason::Nan(_) => ("nan", "NaN or infinity"),
            StopReason::Diverge(_) => ("diverge", "divergent branch"),
            StopReason::Race(_) => ("race", "data race"),
            _ => return Err("the last stop was not at an exception".into()),
        };
        Ok(json!({
            "exceptionId": id,
            "description": stop.text.lines().next().unwrap_or(description),
            "breakMode": "always",
        }))
    }
}

/// What kind of JSON value `v` is, for a message.
fn kind_of(v: &Json) -> &'static str {
    match v {
        Json::Null => "null",
        Json::Bool(_) => "a bool",
        Json::Number(_) => "a number",
        Json::String(_) => "a string",
        Json::Array(_) => "an array",
        Json::Object(_) => "an object",
    }
}

/// An optional argument that must be a non-negative integer (`null` is
/// absent).
fn opt_index(args: &Map<String, Json>, key: &str) -> Result<Option<u64>, Failure> {
    match args.get(key) {
        None | Some(Json::Null) => Ok(None),
        Some(v) => v
            .as_u64()
            .map(Some)
            .ok_or_else(|| format!("`{key}` must be a non-negative integer, not {}", shown(v))),
    }
}

/// An optional argument that must be true or false.
fn opt_bool(args: &Map<String, Json>, key: &str) -> Result<Option<bool>, Failure> {
    match args.get(key) {
        None | Some(Json::Null) => Ok(None),
        Some(Json::Bool(b)) => Ok(Some(*b)),
        Some(v) => Err(format!("`{key}` must be true or false, not {}", shown(v))),
    }
}

/// An optional argument that must be a string.
fn opt_str<'a>(args: &'a Map<String, Json>, key: &str) -> Result<Option<&'a str>, Failure> {
    match args.get(key) {
        None | Some(Json::Null) => Ok(None),
        Some(Json::String(s)) => Ok(Some(s)),
        Some(v) => Err(format!("`{key}` must be a string, not {}", shown(v))),
    }
}

/// A count or index from the client, saturating (a huge one skips or
/// takes everything).
fn to_usize(n: u64) -> usize {
    usize::try_from(n).unwrap_or(usize::MAX)
}
