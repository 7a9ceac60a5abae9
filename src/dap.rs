//! `wgsim dap`: the debugger as a Debug Adapter Protocol server.
//!
//! A DAP client (VS Code, or any editor with a DAP client) starts
//! `wgsim dap` and talks to it over standard input and output: messages
//! are JSON bodies behind a `Content-Length: N` header and a blank line
//! ([base protocol]). Standard output carries protocol messages only;
//! everything meant for a person goes out as `output` events, and a
//! framing error (after which the stream cannot be followed) ends the
//! server with a message on standard error.
//!
//! The session is the one `wgsim debug` runs, built by the same parser
//! (`debug_cmd::build_debugger`) from the `launch` request's arguments.
//! The protocol's objects map onto the warp like this:
//!
//! | DAP | wgsim |
//! |---|---|
//! | thread | a lane of the selected warp holding an invocation (id = lane + 1) |
//! | stack frame | an inlined call (innermost first), the same in every lane |
//! | scope `Locals` | the frame's WGSL variables in scope, in that lane |
//! | scope `Warp` | exec mask, lanes, selection, pc and instructions issued |
//! | `next`, `stepIn`, `stepOut`, `stepBack`, `continue`, `reverseContinue` | `next`, `step`, `finish`, `reverse-step`, `continue`, `reverse-continue` |
//! | exception filters `nan`, `nan-any`, `diverge` | `break nan`, `break nan any`, `break diverge` |
//! | `evaluate` | a variable path or condition; `-exec CMD` runs any debugger command |
//!
//! The warp moves in lockstep, so a step requested on any thread moves
//! the whole warp, following the selected lane's source lines, and every
//! stop stops all threads.
//!
//! [base protocol]: https://microsoft.github.io/debug-adapter-protocol/overview#base-protocol

use super::debug_cmd::{build_debugger, DebugArgs};
use clap::{Args, Parser};
use serde_json::{json, Map, Value as Json};
use std::collections::HashMap;
use std::fmt;
use std::io::{self, BufRead, Read, Write};
use std::path::{Path, PathBuf};
use std::process::ExitCode;
use wgsim_runtime::debug::command;
use wgsim_runtime::debug::inspect::{children, Evaluated, Resume, Stop, StopReason};
use wgsim_runtime::debug::value::{Ty, Value};
use wgsim_runtime::debug::Debugger;

/// Arguments of `wgsim dap` (none: everything comes in the `launch` request).
#[derive(Args)]
pub(super) struct DapArgs {}

/// Serve one debugging session on standard input and output.
pub(super) fn run(_args: DapArgs) -> Result<ExitCode, String> {
    let mut reader = FrameReader::new(io::stdin().lock());
    let mut server = Server::new(io::stdout().lock());
    serve(&mut reader, &mut server)?;
    Ok(ExitCode::SUCCESS)
}

/// Read requests and answer them until the client disconnects or closes
/// the stream. Errors are framing errors and failed writes.
fn serve<R: BufRead, W: Write>(
    reader: &mut FrameReader<R>,
    server: &mut Server<W>,
) -> Result<(), String> {
    loop {
        let body = match reader.read_message() {
            Ok(Some(body)) => body,
            Ok(None) => return Ok(()),
            Err(e) => return Err(format!("wgsim dap: {e}")),
        };
        match server.handle(&body) {
            Ok(true) => {}
            Ok(false) => return Ok(()),
            Err(e) => return Err(format!("wgsim dap: writing a message: {e}")),
        }
    }
}

// ---- framing ---------------------------------------------------------------

/// The largest message body accepted (a shader's launch is a few hundred
/// bytes; this only stops a corrupt header from allocating gigabytes).
const MAX_BODY: usize = 64 << 20;

/// The longest header line accepted.
const MAX_HEADER_LINE: u64 = 4096;

/// Why the message stream cannot be followed any further.
#[derive(Debug, PartialEq, Eq)]
pub(super) enum FrameError {
    /// Reading failed.
    Io(String),
    /// A header line that is not `Name: value`, or too long.
    BadHeader(String),
    /// `Content-Length` is not a number, or too large.
    BadLength(String),
    /// The headers ended without a `Content-Length`.
    NoLength,
    /// The stream ended inside a message.
    Truncated,
}

impl fmt::Display for FrameError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            FrameError::Io(e) => write!(f, "reading a message: {e}"),
            FrameError::BadHeader(h) => write!(f, "bad header line `{h}` (expected `Name: value`)"),
            FrameError::BadLength(v) => write!(
                f,
                "bad Content-Length `{v}` (expected a byte count up to {MAX_BODY})"
            ),
            FrameError::NoLength => f.write_str("a message has no Content-Length header"),
            FrameError::Truncated => f.write_str("the input ended inside a message"),
        }
    }
}

/// Reads base-protocol messages: headers (`Content-Length` required,
/// others ignored), a blank line, then exactly `Content-Length` bytes.
pub(super) struct FrameReader<R> {
    inner: R,
}

impl<R: BufRead> FrameReader<R> {
    pub(super) fn new(inner: R) -> Self {
        FrameReader { inner }
    }

    /// The next message's body; `None` when the stream ends between
    /// messages.
    pub(super) fn read_message(&mut self) -> Result<Option<Vec<u8>>, FrameError> {
        let mut length = None;
        let mut first = true;
        loop {
            let mut line = Vec::new();
            let n = (&mut self.inner)
                .take(MAX_HEADER_LINE)
                .read_until(b'\n', &mut line)
                .map_err(|e| FrameError::Io(e.to_string()))?;
            if n == 0 {
                return if first {
                    Ok(None)
                } else {
                    Err(FrameError::Truncated)
                };
            }
            first = false;
            if line.last() != Some(&b'\n') {
                let text = String::from_utf8_lossy(&line).into_owned();
                return Err(if n as u64 == MAX_HEADER_LINE {
                    FrameError::BadHeader(text)
                } else {
                    FrameError::Truncated
                });
            }
            let text = String::from_utf8_lossy(&line);
            let text = text.trim_end_matches(['\r', '\n']);
            if text.is_empty() {
                break;
            }
            let (name, value) = text
                .split_once(':')
                .ok_or_else(|| FrameError::BadHeader(text.to_string()))?;
            if name.trim().eq_ignore_ascii_case("content-length") {
                let value = value.trim();
                let n: usize = value
                    .parse()
                    .ok()
                    .filter(|&n| n <= MAX_BODY)
                    .ok_or_else(|| FrameError::BadLength(value.to_string()))?;
                length = Some(n);
            }
        }
        let length = length.ok_or(FrameError::NoLength)?;
        let mut body = vec![0; length];
        self.inner
            .read_exact(&mut body)
            .map_err(|e| match e.kind() {
                io::ErrorKind::UnexpectedEof => FrameError::Truncated,
                _ => FrameError::Io(e.to_string()),
            })?;
        Ok(Some(body))
    }
}

/// Write `message` with its `Content-Length` header, and flush.
pub(super) fn write_message(out: &mut impl Write, message: &Json) -> io::Result<()> {
    let body = message.to_string();
    write!(out, "Content-Length: {}\r\n\r\n{body}", body.len())?;
    out.flush()
}

// ---- launch arguments --------------------------------------------------------

/// `wgsim debug`'s options, parsed from the command line a `launch`
/// request stands for.
#[derive(Parser)]
#[command(name = "wgsim debug")]
struct LaunchCommand {
    #[command(flatten)]
    debug: DebugArgs,
}

/// The parts of a `launch` request's arguments that are not `wgsim debug`
/// options.
#[derive(Debug, Default, PartialEq)]
struct LaunchOptions {
    stop_on_entry: bool,
    no_debug: bool,
}

/// The `wgsim debug` command line that `launch` arguments stand for
/// (without the program name), and the other options.
///
/// Keys: `program` (the shader), `globalId` and `dispatch` (`[x, y, z]`
/// with 1 to 3 numbers, a number, or a string `X,Y,Z`), `buffers` and
/// `uniforms` (strings as on the command line: `G:B:SIZE`, `G:B=FILE`),
/// `warpSize`, `entry`, `overrides` (`NAME=VALUE` strings, or an object),
/// `args` (more command-line strings, appended as they are),
/// `stopOnEntry`, `noDebug`; `cwd` is handled by the caller.
fn launch_command_line(args: &Map<String, Json>) -> Result<(Vec<String>, LaunchOptions), String> {
    let mut cli = Vec::new();
    if let Some(program) = args.get("program") {
        cli.push(string_arg(program, "program")?);
    }
    for (key, flag) in [("globalId", "--global-id"), ("dispatch", "--dispatch")] {
        if let Some(v) = args.get(key) {
            cli.push(flag.to_string());
            cli.push(xyz_arg(v, key)?);
        }
    }
    for (key, flag) in [("buffers", "--buffer"), ("uniforms", "--uniform")] {
        if let Some(v) = args.get(key) {
            for s in strings_arg(v, key)? {
                cli.push(flag.to_string());
                cli.push(s);
            }
        }
    }
    if let Some(v) = args.get("warpSize") {
        let n = v
            .as_u64()
            .ok_or_else(|| format!("`warpSize` must be a number of lanes, not {v}"))?;
        cli.push("--warp-size".into());
        cli.push(n.to_string());
    }
    if let Some(v) = args.get("entry") {
        cli.push("--entry".into());
        cli.push(string_arg(v, "entry")?);
    }
    match args.get("overrides") {
        None => {}
        Some(Json::Object(map)) => {
            for (name, value) in map {
                cli.push("--override".into());
                cli.push(format!("{name}={value}"));
            }
        }
        Some(v) => {
            for s in strings_arg(v, "overrides")? {
                cli.push("--override".into());
                cli.push(s);
            }
        }
    }
    if let Some(v) = args.get("args") {
        cli.extend(strings_arg(v, "args")?);
    }
    let flag = |key: &str| match args.get(key) {
        None | Some(Json::Null) => Ok(false),
        Some(Json::Bool(b)) => Ok(*b),
        Some(v) => Err(format!("`{key}` must be true or false, not {v}")),
    };
    let options = LaunchOptions {
        stop_on_entry: flag("stopOnEntry")?,
        no_debug: flag("noDebug")?,
    };
    Ok((cli, options))
}

fn string_arg(v: &Json, key: &str) -> Result<String, String> {
    v.as_str()
        .map(str::to_string)
        .ok_or_else(|| format!("`{key}` must be a string, not {v}"))
}

fn strings_arg(v: &Json, key: &str) -> Result<Vec<String>, String> {
    let error = || format!("`{key}` must be an array of strings, not {v}");
    v.as_array()
        .ok_or_else(error)?
        .iter()
        .map(|s| s.as_str().map(str::to_string).ok_or_else(error))
        .collect()
}

/// `[x, y, z]` (1 to 3 numbers), a number, or a string, as `X,Y,Z`.
fn xyz_arg(v: &Json, key: &str) -> Result<String, String> {
    let error = || format!("`{key}` must be [x, y, z] (1 to 3 non-negative integers), not {v}");
    match v {
        Json::String(s) => Ok(s.clone()),
        Json::Number(n) => n.as_u64().map(|n| n.to_string()).ok_or_else(error),
        Json::Array(items) if (1..=3).contains(&items.len()) => {
            let parts: Option<Vec<String>> = items
                .iter()
                .map(|i| i.as_u64().map(|n| n.to_string()))
                .collect();
            parts.map(|p| p.join(",")).ok_or_else(error)
        }
        _ => Err(error()),
    }
}

/// Build the debugger `cli` describes, through `wgsim debug`'s parser.
fn launch_debugger(cli: &[String]) -> Result<Debugger, String> {
    let argv = std::iter::once("wgsim debug".to_string()).chain(cli.iter().cloned());
    let parsed = LaunchCommand::try_parse_from(argv).map_err(|e| {
        let text = e.render().to_string();
        text.trim().trim_start_matches("error: ").to_string()
    })?;
    if parsed.debug.history {
        // It would print the history on standard output, the protocol's.
        return Err("--history lists a pixel's fragments and starts no session: use `wgsim debug --history`, or leave it out to debug".into());
    }
    build_debugger(&parsed.debug)?.ok_or_else(|| "no session to debug".into())
}

// ---- the server ----------------------------------------------------------------

/// A line breakpoint as the client asked for it.
#[derive(Clone, Debug, PartialEq)]
struct Requested {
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
enum Ref {
    /// The variables of a frame's function, in a lane.
    Locals { lane: usize, function_id: u32 },
    /// The warp's state, seen from a lane.
    Warp { lane: usize },
    /// A structured value and the path that reads it.
    Value { value: Value, path: String },
}

/// One debugging session: the protocol state around a [`Debugger`].
struct Server<W> {
    out: W,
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
const FILTERS: [(&str, &str, &str, &str); 3] = [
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
];

/// A request's failure: the `message` of a `success: false` response.
type Failure = String;

impl<W: Write> Server<W> {
    fn new(out: W) -> Self {
        Server {
            out,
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

    /// Answer one message; `false` once the client has disconnected.
    fn handle(&mut self, body: &[u8]) -> io::Result<bool> {
        let message: Json = match serde_json::from_slice(body) {
            Ok(m) => m,
            Err(e) => {
                // The framing is intact, so the next message can be read.
                self.output(
                    "stderr",
                    &format!("wgsim dap: a message is not JSON ({e}); ignored\n"),
                );
                self.flush_events()?;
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
            let text = "wgsim dap: a message is not a request (it needs `type`: \"request\", an integer `seq` and a string `command`); ignored\n";
            match (seq, command) {
                (Some(seq), Some(command)) => {
                    let command = command.to_string();
                    self.respond(seq, &command, Err(text.trim_end().to_string()))?
                }
                _ => {
                    self.output("stderr", text);
                    self.flush_events()?;
                }
            }
            return Ok(true);
        };
        let command = command.to_string();
        let empty = Map::new();
        let arguments = match message.get("arguments") {
            Some(Json::Object(a)) => a,
            None | Some(Json::Null) => &empty,
            Some(_) => {
                self.respond(seq, &command, Err("`arguments` must be an object".into()))?;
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
            "initialize" => Ok(self.initialize(args)),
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
            other => Err(format!("wgsim dap does not support the `{other}` request")),
        }
    }

    // ---- configuration ----------------------------------------------------

    fn initialize(&mut self, args: &Map<String, Json>) -> Json {
        let flag = |key: &str| args.get(key).and_then(Json::as_bool).unwrap_or(true);
        self.lines_start_at1 = flag("linesStartAt1");
        self.columns_start_at1 = flag("columnsStartAt1");
        self.event("initialized", json!({}));
        let filters: Vec<Json> = FILTERS
            .iter()
            .map(|(filter, label, description, _)| {
                json!({ "filter": filter, "label": label, "description": description, "default": false })
            })
            .collect();
        json!({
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
        })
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
        let source = args
            .get("source")
            .and_then(Json::as_object)
            .ok_or("`source` is missing")?;
        let path = source
            .get("path")
            .and_then(Json::as_str)
            .or_else(|| source.get("name").and_then(Json::as_str))
            .ok_or("`source` has no `path`")?
            .to_string();
        let offset = u32::from(!self.lines_start_at1);
        let mut wanted = Vec::new();
        let line_of = |v: &Json| {
            v.as_u64()
                .and_then(|l| u32::try_from(l).ok())
                .map(|l| l + offset)
                .ok_or_else(|| format!("a breakpoint line must be a positive integer, not {v}"))
        };
        if let Some(list) = args.get("breakpoints") {
            for bp in list.as_array().ok_or("`breakpoints` must be an array")? {
                let line = line_of(bp.get("line").unwrap_or(&Json::Null))?;
                let condition = bp
                    .get("condition")
                    .and_then(Json::as_str)
                    .map(str::trim)
                    .filter(|c| !c.is_empty())
                    .map(str::to_string);
                wanted.push((line, condition));
            }
        } else if let Some(lines) = args.get("lines") {
            for l in lines.as_array().ok_or("`lines` must be an array")? {
                wanted.push((line_of(l)?, None));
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
            self.lane_of_thread(id)?;
        }
        let by_instruction = args.get("granularity").and_then(Json::as_str) == Some("instruction");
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
            StopReason::Nan(_) | StopReason::Diverge(_) => {
                let what = match stop.reason {
                    StopReason::Nan(_) => "NaN or infinity",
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
    fn lane_of_thread(&self, id: &Json) -> Result<usize, Failure> {
        let debugger = self.debugger()?;
        let lanes = debugger.lane_infos();
        id.as_u64()
            .and_then(|t| lanes.iter().find(|l| l.lane as u64 + 1 == t))
            .map(|l| l.lane)
            .ok_or_else(|| {
                format!(
                    "no thread {id}: the threads are the warp's lanes, 1 to {}",
                    lanes.len()
                )
            })
    }

    fn stack_trace(&mut self, args: &Map<String, Json>) -> Result<Json, Failure> {
        let lane = self.lane_of_thread(args.get("threadId").unwrap_or(&Json::Null))?;
        let debugger = self.debugger()?;
        let frames = debugger.stack_frames();
        let finished = debugger.session().finished();
        let total = frames.len();
        let start = args.get("startFrame").and_then(Json::as_u64).unwrap_or(0) as usize;
        let levels = match args.get("levels").and_then(Json::as_u64) {
            Some(0) | None => total,
            Some(n) => n as usize,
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
        let id = args.get("frameId").unwrap_or(&Json::Null);
        id.as_u64()
            .and_then(|i| self.frames.get((i as usize).wrapping_sub(1)))
            .copied()
            .ok_or_else(|| format!("no frame {id} (frame ids last until the next step)"))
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
        let id = args.get("variablesReference").unwrap_or(&Json::Null);
        let r = id
            .as_u64()
            .and_then(|i| self.refs.get((i as usize).wrapping_sub(1)))
            .cloned()
            .ok_or_else(|| {
                format!("no variables reference {id} (they last until the next step)")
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
        let start = args.get("start").and_then(Json::as_u64).unwrap_or(0) as usize;
        let count = match args.get("count").and_then(Json::as_u64) {
            Some(0) | None => out.len(),
            Some(n) => n as usize,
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
        let expression = args
            .get("expression")
            .and_then(Json::as_str)
            .ok_or("`expression` is missing")?
            .trim()
            .to_string();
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
                if args.get("context").and_then(Json::as_str) == Some("repl")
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
            _ => return Err("the last stop was not at an exception".into()),
        };
        Ok(json!({
            "exceptionId": id,
            "description": stop.text.lines().next().unwrap_or(description),
            "breakMode": "always",
        }))
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use std::io::Cursor;

    fn frame(body: &str) -> Vec<u8> {
        format!("Content-Length: {}\r\n\r\n{body}", body.len()).into_bytes()
    }

    /// A reader that hands out at most `chunk` bytes per read.
    struct Dribble {
        data: Vec<u8>,
        pos: usize,
        chunk: usize,
    }

    impl Read for Dribble {
        fn read(&mut self, buf: &mut [u8]) -> io::Result<usize> {
            let n = self.chunk.min(buf.len()).min(self.data.len() - self.pos);
            buf[..n].copy_from_slice(&self.data[self.pos..self.pos + n]);
            self.pos += n;
            Ok(n)
        }
    }

    fn read_all(bytes: &[u8]) -> (Vec<String>, Option<FrameError>) {
        let mut r = FrameReader::new(Cursor::new(bytes.to_vec()));
        let mut out = Vec::new();
        loop {
            match r.read_message() {
                Ok(Some(b)) => out.push(String::from_utf8_lossy(&b).into_owned()),
                Ok(None) => return (out, None),
                Err(e) => return (out, Some(e)),
            }
        }
    }

    #[test]
    fn several_messages_in_one_buffer_and_extra_headers() {
        let mut bytes = frame(r#"{"a":1}"#);
        bytes.extend(b"Content-Type: application/vscode-jsonrpc; charset=utf-8\r\ncontent-length:  2\r\n\r\n{}");
        bytes.extend(frame("é"));
        let (messages, error) = read_all(&bytes);
        assert_eq!(messages, [r#"{"a":1}"#, "{}", "é"]);
        assert_eq!(error, None);
    }

    #[test]
    fn partial_reads_assemble_whole_messages() {
        let mut data = frame(r#"{"command":"threads"}"#);
        data.extend(frame("[1, 2, 3]"));
        for chunk in [1, 2, 3, 7] {
            let inner = io::BufReader::with_capacity(
                chunk,
                Dribble {
                    data: data.clone(),
                    pos: 0,
                    chunk,
                },
            );
            let mut r = FrameReader::new(inner);
            assert_eq!(
                r.read_message().unwrap().unwrap(),
                br#"{"command":"threads"}"#
            );
            assert_eq!(r.read_message().unwrap().unwrap(), b"[1, 2, 3]");
            assert_eq!(r.read_message().unwrap(), None);
        }
    }

    #[test]
    fn bad_frames_are_errors() {
        let cases: [(&[u8], FrameError); 6] = [
            (
                b"Content-Length: x\r\n\r\n{}",
                FrameError::BadLength("x".into()),
            ),
            (
                b"Content-Length: -3\r\n\r\n{}",
                FrameError::BadLength("-3".into()),
            ),
            (
                b"Content-Length: 99999999999\r\n\r\n",
                FrameError::BadLength("99999999999".into()),
            ),
            (b"Content-Type: json\r\n\r\n{}", FrameError::NoLength),
            (b"[1, 2]\r\n\r\n", FrameError::BadHeader("[1, 2]".into())),
            (b"Content-Length: 10\r\n\r\n{}", FrameError::Truncated),
        ];
        for (bytes, expected) in cases {
            assert_eq!(read_all(bytes).1, Some(expected));
        }
        assert_eq!(
            read_all(b"Content-Length: 2\r\n").1,
            Some(FrameError::Truncated)
        );
        let long = vec![b'a'; 10_000];
        assert!(matches!(read_all(&long).1, Some(FrameError::BadHeader(_))));
        assert_eq!(read_all(b""), (vec![], None));
    }

    #[test]
    fn written_messages_read_back() {
        let mut out = Vec::new();
        let m = json!({ "x": "é\r\n" });
        write_message(&mut out, &m).unwrap();
        write_message(&mut out, &json!([])).unwrap();
        let (messages, error) = read_all(&out);
        assert_eq!(error, None);
        assert_eq!(serde_json::from_str::<Json>(&messages[0]).unwrap(), m);
        assert_eq!(messages[1], "[]");
    }

    /// Run the server on `input` (raw framed bytes); its messages.
    fn serve_bytes(input: Vec<u8>) -> (Vec<Json>, Result<(), String>) {
        let mut reader = FrameReader::new(Cursor::new(input));
        let mut server = Server::new(Vec::new());
        let result = serve(&mut reader, &mut server);
        let (messages, error) = read_all(&server.out);
        assert_eq!(error, None);
        let messages = messages
            .iter()
            .map(|m| serde_json::from_str(m).unwrap())
            .collect();
        (messages, result)
    }

    fn requests(list: &[Json]) -> Vec<u8> {
        list.iter().flat_map(|m| frame(&m.to_string())).collect()
    }

    #[test]
    fn bad_requests_get_failed_responses_and_the_server_goes_on() {
        let mut input = frame("{not json");
        input.extend(requests(&[
            json!({ "seq": 1, "type": "request", "command": "frobnicate" }),
            json!({ "seq": 2, "type": "request", "command": "stackTrace", "arguments": { "threadId": 1 } }),
            json!({ "seq": 3, "type": "request", "command": "launch", "arguments": { "globalId": "x" } }),
            json!({ "seq": 4, "type": "request", "command": "launch", "arguments": { "program": 3 } }),
            json!({ "seq": 5, "type": "request", "command": "next", "arguments": 7 }),
            json!({ "seq": 6, "type": "request" }),
            json!({ "seq": 7, "command": "threads" }),
            json!({ "seq": 8, "type": "request", "command": "threads" }),
            json!({ "seq": 9, "type": "request", "command": "disconnect" }),
            json!({ "seq": 10, "type": "request", "command": "threads" }),
        ]));
        let (out, result) = serve_bytes(input);
        assert_eq!(result, Ok(()));
        // Sequence numbers count up from 1.
        for (i, m) in out.iter().enumerate() {
            assert_eq!(m["seq"], json!(i + 1));
        }
        assert_eq!(out[0]["event"], "output");
        assert!(out[0]["body"]["output"]
            .as_str()
            .unwrap()
            .contains("not JSON"));
        let responses: Vec<&Json> = out.iter().filter(|m| m["type"] == "response").collect();
        let failed = |seq: i64, text: &str| {
            let r = responses.iter().find(|r| r["request_seq"] == seq).unwrap();
            assert_eq!(r["success"], false, "{r}");
            let message = r["message"].as_str().unwrap();
            assert!(message.contains(text), "{message}");
        };
        failed(1, "does not support the `frobnicate` request");
        failed(2, "no shader is launched");
        failed(3, "required"); // clap: the shader path is missing
        failed(4, "`program` must be a string");
        failed(5, "`arguments` must be an object");
        failed(7, "not a request");
        let threads = responses.iter().find(|r| r["request_seq"] == 8).unwrap();
        assert_eq!(threads["success"], true);
        assert_eq!(threads["body"]["threads"], json!([]));
        // Nothing after `disconnect` is answered; seq 6 had no command.
        assert_eq!(responses.last().unwrap()["command"], "disconnect");
        assert_eq!(responses.len(), 8);
    }

    #[test]
    fn a_framing_error_ends_the_server_cleanly() {
        let mut input =
            requests(&[json!({ "seq": 1, "type": "request", "command": "initialize" })]);
        input.extend(b"Content-Length: lots\r\n\r\n");
        let (out, result) = serve_bytes(input);
        assert_eq!(out[0]["command"], "initialize");
        assert_eq!(out[1]["event"], "initialized");
        assert!(result.unwrap_err().contains("bad Content-Length `lots`"));
    }

    proptest::proptest! {
        #![proptest_config(proptest::prelude::ProptestConfig::with_cases(64))]
        /// Bodies written one after another read back whole, however the
        /// bytes are split between reads.
        #[test]
        fn framing_round_trips_through_any_chunking(
            bodies in proptest::collection::vec(".{0,40}", 0..6),
            chunk in 1usize..17,
        ) {
            let mut data = Vec::new();
            for b in &bodies {
                write_message(&mut data, &json!(b)).unwrap();
            }
            let inner = io::BufReader::with_capacity(chunk, Dribble { data, pos: 0, chunk });
            let mut r = FrameReader::new(inner);
            for b in &bodies {
                let got = r.read_message().unwrap().unwrap();
                proptest::prop_assert_eq!(serde_json::from_slice::<Json>(&got).unwrap(), json!(b));
            }
            proptest::prop_assert_eq!(r.read_message().unwrap(), None);
        }

        /// Arbitrary bytes end in messages, a clean end or an error, never
        /// a panic.
        #[test]
        fn any_bytes_are_read_without_panicking(
            bytes in proptest::collection::vec(proptest::prelude::any::<u8>(), 0..200),
            header in proptest::prelude::any::<bool>(),
        ) {
            let mut data = if header { b"Content-Length: 5\r\n".to_vec() } else { Vec::new() };
            data.extend(bytes);
            let _ = read_all(&data);
        }

        /// Any sequence of requests on a launched session gets one
        /// response per request, in order, with `seq` counting up.
        #[test]
        fn every_request_gets_one_response(
            picks in proptest::collection::vec((0usize..COMMANDS.len(), 0usize..ARGUMENTS.len()), 1..14),
        ) {
            let shader = concat!(env!("CARGO_MANIFEST_DIR"), "/tests/dap/scale.wgsl");
            let mut list = vec![
                json!({ "seq": 1, "type": "request", "command": "initialize" }),
                json!({ "seq": 2, "type": "request", "command": "launch", "arguments": {
                    "program": shader, "globalId": [5], "dispatch": [1],
                    "buffers": ["0:0:32"], "warpSize": 4, "stopOnEntry": true } }),
                json!({ "seq": 3, "type": "request", "command": "configurationDone" }),
            ];
            for (i, &(c, a)) in picks.iter().enumerate() {
                let arguments: Json = serde_json::from_str(ARGUMENTS[a]).unwrap();
                list.push(json!({ "seq": i + 4, "type": "request", "command": COMMANDS[c], "arguments": arguments }));
            }
            let (out, result) = serve_bytes(requests(&list));
            proptest::prop_assert_eq!(result, Ok(()));
            let responses: Vec<&Json> = out.iter().filter(|m| m["type"] == "response").collect();
            let answered = list.iter().position(|m| m["command"] == "disconnect").map_or(list.len(), |i| i + 1);
            proptest::prop_assert_eq!(responses.len(), answered);
            proptest::prop_assert_eq!(&responses[1]["success"], &json!(true), "{}", responses[1]);
            for (r, m) in responses.iter().zip(&list) {
                proptest::prop_assert_eq!(&r["request_seq"], &m["seq"]);
                proptest::prop_assert_eq!(&r["command"], &m["command"]);
                proptest::prop_assert!(r["success"].is_boolean());
            }
            for (i, m) in out.iter().enumerate() {
                proptest::prop_assert_eq!(&m["seq"], &json!(i + 1));
            }
        }
    }

    const COMMANDS: [&str; 17] = [
        "threads",
        "stackTrace",
        "scopes",
        "variables",
        "next",
        "stepIn",
        "stepOut",
        "stepBack",
        "continue",
        "reverseContinue",
        "evaluate",
        "setBreakpoints",
        "setExceptionBreakpoints",
        "exceptionInfo",
        "pause",
        "terminate",
        "disconnect",
    ];

    const ARGUMENTS: [&str; 12] = [
        "{}",
        r#"{"threadId": 2}"#,
        r#"{"threadId": 0, "frameId": 1, "variablesReference": 1}"#,
        r#"{"frameId": 1}"#,
        r#"{"variablesReference": 2}"#,
        r#"{"variablesReference": 1, "start": 1, "count": 1}"#,
        r#"{"expression": "acc", "frameId": 1}"#,
        r#"{"expression": "-exec step"}"#,
        r#"{"expression": "i == 2 ||"}"#,
        r#"{"source": {"path": "tests/dap/scale.wgsl"}, "breakpoints": [{"line": 18, "condition": "i == 2"}, {"line": 0}]}"#,
        r#"{"filters": ["nan", "diverge"]}"#,
        r#"{"threadId": 2, "granularity": "instruction", "levels": 1, "startFrame": 9}"#,
    ];

    #[test]
    fn breakpoints_set_before_launch_bind_at_launch_with_zero_based_lines() {
        let shader = concat!(env!("CARGO_MANIFEST_DIR"), "/tests/dap/scale.wgsl");
        let (out, result) = serve_bytes(requests(&[
            json!({ "seq": 1, "type": "request", "command": "initialize",
                    "arguments": { "linesStartAt1": false, "columnsStartAt1": false } }),
            // 0-based line 15 is line 16, `var acc = 0.0;`.
            json!({ "seq": 2, "type": "request", "command": "setBreakpoints",
                    "arguments": { "source": { "path": shader }, "breakpoints": [{ "line": 15 }] } }),
            json!({ "seq": 3, "type": "request", "command": "setBreakpoints",
                    "arguments": { "source": { "path": "/elsewhere/other.wgsl" }, "lines": [3] } }),
            json!({ "seq": 4, "type": "request", "command": "launch", "arguments": {
                "program": shader, "globalId": [5], "dispatch": [1],
                "buffers": ["0:0:32"], "warpSize": 4 } }),
            json!({ "seq": 5, "type": "request", "command": "configurationDone" }),
            json!({ "seq": 6, "type": "request", "command": "stackTrace", "arguments": { "threadId": 2 } }),
        ]));
        assert_eq!(result, Ok(()));
        let response = |seq: i64| {
            out.iter()
                .find(|m| m["type"] == "response" && m["request_seq"] == seq)
                .unwrap()
        };
        let pending = &response(2)["body"]["breakpoints"][0];
        assert_eq!(pending["verified"], false);
        assert_eq!(pending["line"], 15);
        assert!(pending["message"].as_str().unwrap().contains("pending"));
        let changed: Vec<&Json> = out.iter().filter(|m| m["event"] == "breakpoint").collect();
        assert_eq!(changed.len(), 2, "{changed:?}");
        let bound = changed
            .iter()
            .map(|e| &e["body"]["breakpoint"])
            .find(|b| b["id"] == pending["id"])
            .unwrap();
        assert_eq!(
            (&bound["verified"], &bound["line"]),
            (&json!(true), &json!(15))
        );
        let other = changed
            .iter()
            .map(|e| &e["body"]["breakpoint"])
            .find(|b| b["id"] != pending["id"])
            .unwrap();
        assert_eq!(other["verified"], false);
        assert!(other["message"]
            .as_str()
            .unwrap()
            .contains("not the shader"));
        let stopped = out.iter().find(|m| m["event"] == "stopped").unwrap();
        assert_eq!(stopped["body"]["reason"], "breakpoint");
        assert_eq!(stopped["body"]["hitBreakpointIds"], json!([pending["id"]]));
        let frame = &response(6)["body"]["stackFrames"][0];
        assert_eq!(frame["line"], 15);
        assert!(frame["column"].as_i64().unwrap() >= 0);
    }

    #[test]
    fn launch_arguments_become_a_command_line() {
        let args = json!({
            "program": "a.wgsl",
            "globalId": [5, 1],
            "dispatch": 4,
            "buffers": ["0:0:64", "0:1=x.bin"],
            "uniforms": ["1:0=u.bin"],
            "warpSize": 8,
            "overrides": { "K": 2 },
            "args": ["--entry", "main"],
            "stopOnEntry": true,
        });
        let (cli, options) = launch_command_line(args.as_object().unwrap()).unwrap();
        assert_eq!(
            cli,
            [
                "a.wgsl",
                "--global-id",
                "5,1",
                "--dispatch",
                "4",
                "--buffer",
                "0:0:64",
                "--buffer",
                "0:1=x.bin",
                "--uniform",
                "1:0=u.bin",
                "--warp-size",
                "8",
                "--override",
                "K=2",
                "--entry",
                "main"
            ]
        );
        assert_eq!(
            options,
            LaunchOptions {
                stop_on_entry: true,
                no_debug: false
            }
        );
        for (bad, text) in [
            (
                json!({ "globalId": [1, 2, 3, 4] }),
                "`globalId` must be [x, y, z]",
            ),
            (json!({ "dispatch": [-1] }), "`dispatch` must be [x, y, z]"),
            (json!({ "buffers": "0:0:4" }), "`buffers` must be an array"),
            (json!({ "warpSize": "8" }), "`warpSize` must be a number"),
            (
                json!({ "stopOnEntry": 1 }),
                "`stopOnEntry` must be true or false",
            ),
        ] {
            let e = launch_command_line(bad.as_object().unwrap()).unwrap_err();
            assert!(e.contains(text), "{e}");
        }
    }
}
