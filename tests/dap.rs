//! End-to-end tests of `wgsim dap`: the real binary driven with framed
//! Debug Adapter Protocol messages, through a whole session on
//! `tests/dap/scale.wgsl`.
//!
//! The client here frames and parses messages itself (independently of
//! the server's code) and checks every message against the protocol's
//! schema: `seq` increasing from 1, every response naming its request's
//! `seq` and `command`, bodies of the documented shape.

use serde_json::{json, Value as Json};
use std::io::{BufRead, BufReader, Read, Write};
use std::path::Path;
use std::process::{Child, ChildStdin, Command, Stdio};
use std::sync::mpsc::{self, Receiver};
use std::time::Duration;

const SHADER: &str = concat!(env!("CARGO_MANIFEST_DIR"), "/tests/dap/scale.wgsl");

/// How long any one message may take to arrive.
const TIMEOUT: Duration = Duration::from_secs(60);

/// A DAP client talking to a `wgsim dap` process.
struct Client {
    child: Child,
    stdin: ChildStdin,
    messages: Receiver<Json>,
    /// Messages read but not consumed yet.
    pending: Vec<Json>,
    next_seq: i64,
    last_server_seq: i64,
    /// The text of the output events `event` skipped.
    output: String,
}

/// Read framed messages from `r` until it ends (or a frame is malformed).
fn read_frames(r: impl Read, tx: mpsc::Sender<Json>) {
    let mut r = BufReader::new(r);
    loop {
        let mut length = None;
        loop {
            let mut line = String::new();
            if r.read_line(&mut line).unwrap_or(0) == 0 {
                return;
            }
            let line = line.trim_end();
            if line.is_empty() {
                break;
            }
            let (name, value) = line.split_once(':').expect("a header line");
            assert_eq!(name, "Content-Length", "unexpected header {line}");
            length = Some(value.trim().parse::<usize>().expect("a length"));
        }
        let mut body = vec![0; length.expect("Content-Length")];
        r.read_exact(&mut body).expect("a whole body");
        let message: Json = serde_json::from_slice(&body).expect("JSON");
        if tx.send(message).is_err() {
            return;
        }
    }
}

impl Client {
    fn start() -> Client {
        let mut child = Command::new(env!("CARGO_BIN_EXE_wgsim"))
            .arg("dap")
            .current_dir(env!("CARGO_MANIFEST_DIR"))
            .stdin(Stdio::piped())
            .stdout(Stdio::piped())
            .stderr(Stdio::piped())
            .spawn()
            .expect("start wgsim dap");
        let stdin = child.stdin.take().unwrap();
        let stdout = child.stdout.take().unwrap();
        let (tx, rx) = mpsc::channel();
        std::thread::spawn(move || read_frames(stdout, tx));
        Client {
            child,
            stdin,
            messages: rx,
            pending: Vec::new(),
            next_seq: 1,
            last_server_seq: 0,
            output: String::new(),
        }
    }

    fn send_raw(&mut self, bytes: &[u8]) {
        self.stdin.write_all(bytes).unwrap();
        self.stdin.flush().unwrap();
    }

    fn receive(&mut self) -> Json {
        let m = self
            .messages
            .recv_timeout(TIMEOUT)
            .expect("a message from wgsim dap");
        let seq = m["seq"].as_i64().expect("every message has a seq");
        assert_eq!(seq, self.last_server_seq + 1, "seq must count up: {m}");
        self.last_server_seq = seq;
        assert!(m["type"] == "response" || m["type"] == "event", "{m}");
        m
    }

    /// Send a request; its response (checked for `request_seq` and
    /// `command`). Events that arrive before it are kept for `event`.
    fn request(&mut self, command: &str, arguments: Json) -> Json {
        let seq = self.next_seq;
        self.next_seq += 1;
        let body =
            json!({ "seq": seq, "type": "request", "command": command, "arguments": arguments })
                .to_string();
        self.send_raw(format!("Content-Length: {}\r\n\r\n{body}", body.len()).as_bytes());
        loop {
            let m = self.receive();
            if m["type"] == "response" {
                assert_eq!(m["request_seq"], seq, "{m}");
                assert_eq!(m["command"], command, "{m}");
                assert!(m["success"].is_boolean(), "{m}");
                if m["success"] == false {
                    assert!(m["message"].is_string(), "{m}");
                }
                return m;
            }
            self.pending.push(m);
        }
    }

    /// A request that must succeed; its body.
    fn ok(&mut self, command: &str, arguments: Json) -> Json {
        let r = self.request(command, arguments);
        assert_eq!(r["success"], true, "{command}: {r}");
        r["body"].clone()
    }

    /// The next event named `name` (other events before it are dropped,
    /// except that none may be `stopped` or `terminated` unexpectedly).
    fn event(&mut self, name: &str) -> Json {
        loop {
            let m = if self.pending.is_empty() {
                self.receive()
            } else {
                self.pending.remove(0)
            };
            if m["type"] == "event" && m["event"] == name {
                return m["body"].clone();
            }
            if m["event"] == "output" {
                self.output
                    .push_str(m["body"]["output"].as_str().unwrap_or(""));
            }
            assert!(
                m["event"] == "output" || m["event"] == "breakpoint",
                "waiting for `{name}`, got {m}"
            );
        }
    }

    /// Every output event's text so far.
    fn drain_output(&mut self) -> String {
        let mut text = std::mem::take(&mut self.output);
        self.pending.retain(|m| {
            if m["event"] == "output" {
                text.push_str(m["body"]["output"].as_str().unwrap_or(""));
                false
            } else {
                true
            }
        });
        text
    }

    fn finish(mut self) -> (bool, String) {
        drop(self.stdin);
        let mut stderr = String::new();
        if let Some(mut e) = self.child.stderr.take() {
            let _ = e.read_to_string(&mut stderr);
        }
        let status = self.child.wait().unwrap();
        (status.success(), stderr)
    }
}

/// The frames of thread `thread`: `(name, line)`, checking the schema.
fn stack(c: &mut Client, thread: i64) -> Vec<(String, i64, i64)> {
    let body = c.ok("stackTrace", json!({ "threadId": thread }));
    let frames = body["stackFrames"].as_array().unwrap();
    assert_eq!(body["totalFrames"], frames.len());
    frames
        .iter()
        .map(|f| {
            let path = f["source"]["path"].as_str().unwrap();
            assert!(Path::new(path).ends_with("tests/dap/scale.wgsl"), "{f}");
            assert!(f["column"].as_i64().unwrap() >= 1, "{f}");
            (
                f["name"].as_str().unwrap().to_string(),
                f["line"].as_i64().unwrap(),
                f["id"].as_i64().unwrap(),
            )
        })
        .collect()
}

/// The variables behind `reference`, as `name -> variable`.
fn variables(c: &mut Client, reference: &Json) -> Vec<(String, Json)> {
    let body = c.ok("variables", json!({ "variablesReference": reference }));
    body["variables"]
        .as_array()
        .unwrap()
        .iter()
        .map(|v| {
            assert!(
                v["value"].is_string() && v["variablesReference"].is_u64(),
                "{v}"
            );
            (v["name"].as_str().unwrap().to_string(), v.clone())
        })
        .collect()
}

fn get<'a>(vars: &'a [(String, Json)], name: &str) -> &'a Json {
    &vars
        .iter()
        .find(|v| v.0 == name)
        .unwrap_or_else(|| panic!("no variable `{name}` in {vars:?}"))
        .1
}

/// `(Locals, Warp)` references of frame `frame`.
fn scopes(c: &mut Client, frame: i64) -> (Json, Json) {
    let body = c.ok("scopes", json!({ "frameId": frame }));
    let s = body["scopes"].as_array().unwrap();
    assert_eq!(s[0]["name"], "Locals");
    assert_eq!(s[1]["name"], "Warp");
    assert_eq!(s[0]["expensive"], false);
    (
        s[0]["variablesReference"].clone(),
        s[1]["variablesReference"].clone(),
    )
}

fn assert_stopped(body: &Json, reason: &str) {
    assert_eq!(body["reason"], reason, "{body}");
    // Global id 5 with 4-lane warps: local index 5 is lane 1 of warp 1.
    assert_eq!(body["threadId"], 2, "{body}");
    assert_eq!(body["allThreadsStopped"], true, "{body}");
}

/// What the shader computes, independently: for global id `g` the loop
/// adds 0 + 1 + ... + (g - 1).
fn acc_before_iteration(i: u32) -> f32 {
    (0..i).map(|n| n as f32).sum()
}

#[test]
fn a_whole_session_on_a_compute_shader() {
    let mut c = Client::start();
    let caps = c.ok(
        "initialize",
        json!({ "clientID": "test", "adapterID": "wgsim", "linesStartAt1": true, "columnsStartAt1": true }),
    );
    for key in [
        "supportsConfigurationDoneRequest",
        "supportsConditionalBreakpoints",
        "supportsStepBack",
        "supportsEvaluateForHovers",
    ] {
        assert_eq!(caps[key], true, "{key}");
    }
    let filters = caps["exceptionBreakpointFilters"].as_array().unwrap();
    assert!(filters.iter().any(|f| f["filter"] == "nan"));
    c.event("initialized");

    c.ok(
        "launch",
        json!({
            "program": SHADER,
            "globalId": [5, 0, 0],
            "dispatch": [1],
            "buffers": ["0:0:32"],
            "warpSize": 4,
        }),
    );
    let body = c.ok(
        "setBreakpoints",
        json!({
            "source": { "path": SHADER },
            "breakpoints": [
                { "line": 18, "condition": "i == 4" },
                { "line": 21 },
                { "line": 40 },
            ],
        }),
    );
    let bps = body["breakpoints"].as_array().unwrap();
    assert_eq!(bps.len(), 3);
    assert_eq!(
        (&bps[0]["verified"], &bps[0]["line"]),
        (&json!(true), &json!(18))
    );
    assert_eq!(
        (&bps[1]["verified"], &bps[1]["line"]),
        (&json!(true), &json!(21))
    );
    assert_eq!(bps[2]["verified"], false);
    assert!(bps[2]["message"].as_str().unwrap().contains("no code"));
    let (conditional, on_call) = (bps[0]["id"].clone(), bps[1]["id"].clone());
    assert_ne!(conditional, on_call);
    c.ok("setExceptionBreakpoints", json!({ "filters": [] }));
    c.ok("configurationDone", json!({}));

    // The conditional breakpoint: the iteration with i == 4.
    let stop = c.event("stopped");
    assert_stopped(&stop, "breakpoint");
    assert_eq!(stop["hitBreakpointIds"], json!([conditional]));
    assert!(c.drain_output().contains("debugging `main`"));

    // Threads: the 4 lanes of warp 1, global ids 4 to 7; only lanes whose
    // global id exceeds 4 are still in the loop.
    let threads = c.ok("threads", json!({}));
    let threads = threads["threads"].as_array().unwrap();
    assert_eq!(threads.len(), 4);
    for (lane, t) in threads.iter().enumerate() {
        assert_eq!(t["id"], lane + 1);
        let name = t["name"].as_str().unwrap();
        let gid = 4 + lane;
        assert!(
            name.starts_with(&format!("lane {lane} (gid {gid},0,0)")),
            "{name}"
        );
        assert_eq!(name.contains("inactive"), gid <= 4, "{name}");
    }

    let frames = stack(&mut c, 2);
    assert_eq!(frames.len(), 1);
    assert_eq!((frames[0].0.as_str(), frames[0].1), ("main", 18));
    let (locals, warp) = scopes(&mut c, frames[0].2);
    let vars = variables(&mut c, &locals);
    assert_eq!(
        get(&vars, "acc")["value"],
        format!("{:?}", acc_before_iteration(4))
    );
    assert_eq!(get(&vars, "acc")["type"], "f32");
    assert_eq!(get(&vars, "i")["value"], "4u");
    let gid = get(&vars, "gid").clone();
    assert_eq!(gid["value"], "vec3<u32>(5u, 0u, 0u)");
    let parts = variables(&mut c, &gid["variablesReference"]);
    assert_eq!(get(&parts, "x")["value"], "5u");
    assert_eq!(get(&parts, "x")["evaluateName"], "gid.x");
    let warp = variables(&mut c, &warp);
    assert_eq!(
        get(&warp, "exec mask (lane 0 rightmost)")["value"],
        "0b1110"
    );
    // Lane 3 (thread 4) runs global id 7: same iteration, its own gid.
    let other = stack(&mut c, 4);
    let (other_locals, _) = scopes(&mut c, other[0].2);
    let other_vars = variables(&mut c, &other_locals);
    assert_eq!(get(&other_vars, "gid")["value"], "vec3<u32>(7u, 0u, 0u)");

    // Evaluate: paths, conditions, raw commands.
    let e = c.ok(
        "evaluate",
        json!({ "expression": "gid.x", "frameId": frames[0].2, "context": "hover" }),
    );
    assert_eq!(e["result"], "5u");
    let e = c.ok(
        "evaluate",
        json!({ "expression": "i == 4 && acc > 5.5", "context": "watch" }),
    );
    assert_eq!(e["result"], "true");
    let e = c.ok(
        "evaluate",
        json!({ "expression": "-exec bt", "context": "repl" }),
    );
    assert!(
        e["result"]
            .as_str()
            .unwrap()
            .contains("#0 `main` at line 18"),
        "{e}"
    );
    // In the Debug Console a command needs no `-exec`.
    let e = c.ok(
        "evaluate",
        json!({ "expression": "lanes i", "context": "repl" }),
    );
    assert!(e["result"].as_str().unwrap().contains("(inactive)"), "{e}");
    let bad = c.request("evaluate", json!({ "expression": "nope" }));
    assert_eq!(bad["success"], false);
    assert!(bad["message"].as_str().unwrap().contains("nope"));

    c.ok("next", json!({ "threadId": 2 }));
    assert_stopped(&c.event("stopped"), "step");
    // A moving command in the console stops like a request.
    let e = c.ok(
        "evaluate",
        json!({ "expression": "-exec stepi", "context": "repl" }),
    );
    assert!(e["result"].as_str().unwrap().contains("instruction"), "{e}");
    assert_stopped(&c.event("stopped"), "step");

    // To the call, then into it.
    c.ok("continue", json!({ "threadId": 2 }));
    let stop = c.event("stopped");
    assert_stopped(&stop, "breakpoint");
    assert_eq!(stop["hitBreakpointIds"], json!([on_call]));
    assert_eq!(stack(&mut c, 2)[0].1, 21);

    c.ok("stepIn", json!({ "threadId": 2 }));
    assert_stopped(&c.event("stopped"), "step");
    let frames = stack(&mut c, 2);
    assert_eq!(frames.len(), 2);
    assert_eq!((frames[0].0.as_str(), frames[0].1), ("scale", 10));
    assert_eq!((frames[1].0.as_str(), frames[1].1), ("main", 21));
    let (inner, _) = scopes(&mut c, frames[0].2);
    let vars = variables(&mut c, &inner);
    let acc = acc_before_iteration(5);
    assert_eq!(get(&vars, "v")["value"], format!("{acc:?}"));
    assert_eq!(get(&vars, "k")["value"], "3.0");
    // The caller's frame: `p` expands into its members.
    let (outer, _) = scopes(&mut c, frames[1].2);
    let vars = variables(&mut c, &outer);
    let p = get(&vars, "p").clone();
    assert_eq!(p["type"], "Pair");
    let members = variables(&mut c, &p["variablesReference"]);
    assert_eq!(get(&members, "a")["value"], format!("{acc:?}"));
    let b = get(&members, "b").clone();
    assert_eq!(b["evaluateName"], "p.b");
    let b = variables(&mut c, &b["variablesReference"]);
    assert_eq!(get(&b, "x")["value"], format!("{:?}", acc * 2.0));
    assert_eq!(get(&b, "y")["value"], "5.0");

    c.ok("stepOut", json!({ "threadId": 2 }));
    assert_stopped(&c.event("stopped"), "step");
    // The call's result is `r` itself, so the next instruction is line 22's.
    let frames = stack(&mut c, 2);
    assert_eq!(frames.len(), 1);
    assert_eq!((frames[0].0.as_str(), frames[0].1), ("main", 22));
    let refused = c.request("stepOut", json!({ "threadId": 2 }));
    assert_eq!(refused["success"], false);

    // Back into the callee's last line.
    c.ok("stepBack", json!({ "threadId": 2 }));
    assert_stopped(&c.event("stopped"), "step");
    let frames = stack(&mut c, 2);
    assert_eq!((frames[0].0.as_str(), frames[0].1), ("scale", 11));

    // Back to the previous breakpoint stops: the call, then the loop.
    c.ok("reverseContinue", json!({ "threadId": 2 }));
    assert_stopped(&c.event("stopped"), "breakpoint");
    assert_eq!(stack(&mut c, 2)[0].1, 21);
    c.ok("reverseContinue", json!({ "threadId": 2 }));
    let stop = c.event("stopped");
    assert_stopped(&stop, "breakpoint");
    assert_eq!(stop["hitBreakpointIds"], json!([conditional]));
    let e = c.ok("evaluate", json!({ "expression": "i" }));
    assert_eq!(e["result"], "4u");

    // Keep only the conditional breakpoint: it does not hold again, so
    // the invocation runs to its end.
    let body = c.ok(
        "setBreakpoints",
        json!({ "source": { "path": SHADER }, "breakpoints": [{ "line": 18, "condition": "i == 4" }] }),
    );
    assert_eq!(body["breakpoints"][0]["verified"], true);
    let body = c.ok("continue", json!({ "threadId": 2 }));
    assert_eq!(body["allThreadsContinued"], true);
    assert_eq!(c.event("exited")["exitCode"], 0);
    c.event("terminated");
    c.ok("disconnect", json!({}));
    let (success, stderr) = c.finish();
    assert!(success, "{stderr}");
}

#[test]
fn a_failed_launch_and_bad_requests_get_error_responses() {
    let mut c = Client::start();
    c.ok("initialize", json!({}));
    c.event("initialized");
    let r = c.request(
        "launch",
        json!({ "program": "tests/dap/missing.wgsl", "globalId": [0], "dispatch": [1] }),
    );
    assert_eq!(r["success"], false);
    assert!(
        r["message"].as_str().unwrap().contains("missing.wgsl"),
        "{r}"
    );
    let r = c.request("launch", json!({ "args": ["--warp-size", "3"] }));
    assert_eq!(r["success"], false);
    let r = c.request("variables", json!({ "variablesReference": 99 }));
    assert_eq!(r["success"], false);
    let r = c.request("nonsense", json!({}));
    assert_eq!(r["success"], false);
    // A body that is not JSON is reported and skipped.
    c.send_raw(b"Content-Length: 3\r\n\r\n{{{");
    let e = c.event("output");
    assert_eq!(e["category"], "stderr");
    // The `args` array goes through the `wgsim debug` parser, and
    // `stopOnEntry` stops before the first instruction.
    c.ok(
        "launch",
        json!({
            "program": SHADER,
            "args": ["--global-id", "2", "--dispatch", "1", "--buffer", "0:0:32", "--warp-size", "8"],
            "stopOnEntry": true,
        }),
    );
    c.ok("configurationDone", json!({}));
    let stop = c.event("stopped");
    assert_eq!(stop["reason"], "entry");
    assert_eq!(stop["threadId"], 3);
    let back = c.request("stepBack", json!({ "threadId": 3 }));
    assert_eq!(back["success"], false);
    let r = c.request("stackTrace", json!({ "threadId": 9 }));
    assert_eq!(r["success"], false);
    assert!(r["message"].as_str().unwrap().contains("1 to 8"), "{r}");
    c.ok("disconnect", json!({}));
    let (success, stderr) = c.finish();
    assert!(success, "{stderr}");
}

/// Framed `body`.
fn frame(body: &str) -> Vec<u8> {
    format!("Content-Length: {}\r\n\r\n{body}", body.len()).into_bytes()
}

#[test]
fn after_any_malformed_input_a_valid_request_is_still_answered() {
    let huge = 16 * 1024 * 1024 + 1;
    let mut too_large = format!("Content-Length: {huge}\r\n\r\n").into_bytes();
    too_large.resize(too_large.len() + huge, b'x');
    let cases: Vec<(&str, Vec<u8>, &str)> = vec![
        ("not JSON", frame("{\"seq\": 1,"), "is not JSON"),
        (
            "not an object",
            frame("[1, 2]"),
            "it is an array, not an object",
        ),
        (
            "no seq",
            frame(r#"{"type": "request", "command": "threads"}"#),
            "it has no `seq`",
        ),
        (
            "no command",
            frame(r#"{"seq": 1, "type": "request"}"#),
            "it has no `command`",
        ),
        (
            "a number for a seq",
            frame(r#"{"seq": 1e400, "type": "request", "command": "threads"}"#),
            "is not JSON",
        ),
        (
            "no header",
            b"hello there\r\n\r\n".to_vec(),
            "bad header line `hello there`",
        ),
        (
            "a word for a length",
            b"Content-Length: many\r\n\r\n{}".to_vec(),
            "bad Content-Length `many`",
        ),
        (
            "a negative length",
            b"Content-Length: -2\r\n\r\n{}".to_vec(),
            "bad Content-Length `-2`",
        ),
        (
            "no length",
            b"Content-Type: application/json\r\n\r\n".to_vec(),
            "no Content-Length header",
        ),
        (
            "two lengths",
            b"Content-Length: 2\r\nContent-Length: 4\r\n\r\n{}".to_vec(),
            "two Content-Length headers (`2` and `4`)",
        ),
        (
            "a long header line",
            vec![b'h'; 100_000],
            "longer than 4096 bytes",
        ),
        (
            "a header without end",
            b"X-Header: value\r\n".repeat(1000),
            "more than 32 lines",
        ),
        (
            "a body over 16 MiB",
            too_large,
            "over the limit of 16777216 bytes",
        ),
        (
            "binary",
            b"\x00\x01\xff\xfe\r\n\x00\r\n\r\n".to_vec(),
            "bad header line",
        ),
    ];
    for (what, garbage, text) in cases {
        let mut c = Client::start();
        c.send_raw(&garbage);
        let caps = c.ok("initialize", json!({}));
        assert_eq!(caps["supportsConfigurationDoneRequest"], true, "{what}");
        c.event("initialized");
        let output = c.drain_output();
        assert!(output.contains(text), "{what}: {output}");
        // And the session goes on.
        let threads = c.ok("threads", json!({}));
        assert_eq!(threads["threads"], json!([]), "{what}");
        c.ok("disconnect", json!({}));
        let (success, stderr) = c.finish();
        assert!(success, "{what}: {stderr}");
        assert!(stderr.contains(text), "{what}: {stderr}");
    }
}

#[test]
fn bad_requests_are_answered_and_the_server_goes_on() {
    let mut c = Client::start();
    for (command, arguments, text) in [
        (
            "frobnicate",
            json!({}),
            "does not support the `frobnicate` request",
        ),
        (
            "initialize",
            json!({ "linesStartAt1": "yes" }),
            "`linesStartAt1` must be true or false",
        ),
        (
            "launch",
            json!({ "program": SHADER, "globalId": "x" }),
            "--global-id",
        ),
        (
            "launch",
            json!({ "program": SHADER, "warpSize": -8 }),
            "`warpSize` must be a number",
        ),
        (
            "launch",
            json!({ "program": SHADER, "dispatch": [1e20] }),
            "`dispatch` must be [x, y, z]",
        ),
        (
            "launch",
            json!({ "program": SHADER, "overrides": { "K": [1] } }),
            "`overrides.K` must be",
        ),
        (
            "setBreakpoints",
            json!({ "source": { "path": SHADER }, "breakpoints": 5 }),
            "`breakpoints` must be an array",
        ),
        (
            "setBreakpoints",
            json!({ "source": { "path": SHADER }, "breakpoints": [{ "line": "x" }] }),
            "`breakpoints[0].line` must be a line number",
        ),
        (
            "setBreakpoints",
            json!({ "source": { "path": SHADER }, "breakpoints": [{ "line": 99999999999u64 }] }),
            "`breakpoints[0].line`",
        ),
        ("setBreakpoints", json!({}), "`source` is missing"),
        (
            "evaluate",
            json!({ "expression": ["x"] }),
            "`expression` must be a string",
        ),
    ] {
        let r = c.request(command, arguments);
        assert_eq!(r["success"], false, "{command}: {r}");
        let message = r["message"].as_str().unwrap();
        assert!(message.contains(text), "{command}: {message}");
    }
    // `arguments` that are not an object.
    c.send_raw(&frame(&format!(
        r#"{{"seq": {}, "type": "request", "command": "threads", "arguments": 5}}"#,
        c.next_seq
    )));
    c.next_seq += 1;
    let r = c.receive();
    assert_eq!(r["success"], false, "{r}");
    assert!(r["message"]
        .as_str()
        .unwrap()
        .contains("`arguments` must be an object, not 5"));
    let caps = c.ok("initialize", json!({}));
    assert_eq!(caps["supportsStepBack"], true);
    c.event("initialized");
    c.ok(
        "launch",
        json!({ "program": SHADER, "globalId": [5], "dispatch": [1], "buffers": ["0:0:32"], "warpSize": 4, "stopOnEntry": true }),
    );
    c.ok("configurationDone", json!({}));
    assert_stopped(&c.event("stopped"), "entry");
    let deep = format!("{}acc{}", "(".repeat(5000), ")".repeat(5000));
    let r = c.request("evaluate", json!({ "expression": deep }));
    assert_eq!(r["success"], false, "{r}");
    assert!(
        r["message"].as_str().unwrap().contains("deeper than 256"),
        "{r}"
    );
    assert_eq!(stack(&mut c, 2).len(), 1);
    c.ok("disconnect", json!({}));
    let (success, stderr) = c.finish();
    assert!(success, "{stderr}");
}

#[test]
fn input_ending_inside_a_message_ends_the_server_with_a_message() {
    let mut c = Client::start();
    c.ok("initialize", json!({}));
    c.send_raw(b"Content-Length: 100\r\n\r\n{\"seq\": 2");
    let (success, stderr) = c.finish();
    assert!(!success);
    assert!(
        stderr.contains("the input ended inside a message (9 of its 100 bytes came)"),
        "{stderr}"
    );
}

#[test]
fn nan_filters_stop_with_reason_exception() {
    let nan = concat!(env!("CARGO_MANIFEST_DIR"), "/tests/dap/nan.wgsl");
    let mut c = Client::start();
    c.ok("initialize", json!({}));
    c.event("initialized");
    c.ok(
        "launch",
        json!({ "program": nan, "globalId": 0, "dispatch": "1", "buffers": ["0:0:16"], "warpSize": 4 }),
    );
    let bad = c.request(
        "setExceptionBreakpoints",
        json!({ "filters": ["overflow"] }),
    );
    assert_eq!(bad["success"], false);
    let body = c.ok("setExceptionBreakpoints", json!({ "filters": ["nan-any"] }));
    assert_eq!(body["breakpoints"], json!([{ "verified": true }]));
    c.ok("configurationDone", json!({}));
    // Lane 2 computes (2 - 2) / (2 - 2) at line 9, into `q`; the stop is
    // after that instruction, at the next one (line 10).
    let stop = c.event("stopped");
    assert_eq!(stop["reason"], "exception");
    assert_eq!(stop["threadId"], 1);
    let frames = c.ok("stackTrace", json!({ "threadId": 3 }));
    assert_eq!(frames["stackFrames"][0]["line"], 10);
    let info = c.ok("exceptionInfo", json!({ "threadId": 1 }));
    assert_eq!(info["exceptionId"], "nan");
    assert!(
        info["description"]
            .as_str()
            .unwrap()
            .contains("NaN made in lane 2"),
        "{info}"
    );
    // The selected lane's own NaN: sqrt(0 - 3) at line 10.
    c.ok("setExceptionBreakpoints", json!({ "filters": ["nan"] }));
    c.ok("continue", json!({ "threadId": 1 }));
    assert_eq!(c.event("stopped")["reason"], "exception");
    // It stops after the instruction that made it (the frame shows the
    // next one); the description names the instruction's line.
    let info = c.ok("exceptionInfo", json!({ "threadId": 1 }));
    let description = info["description"].as_str().unwrap();
    assert!(description.contains("NaN made in lane 0"), "{info}");
    assert!(description.contains("at line 10:"), "{info}");
    c.ok("continue", json!({ "threadId": 1 }));
    assert_eq!(c.event("exited")["exitCode"], 0);
    c.event("terminated");
    c.ok("disconnect", json!({}));
    assert!(c.finish().0);
}

#[test]
fn the_race_filter_stops_at_a_racing_access_as_an_exception() {
    let root = env!("CARGO_MANIFEST_DIR");
    let source = std::fs::read_to_string(format!("{root}/tests/wgsl/races/reduce.wgsl")).unwrap();
    let racy: String = source
        .lines()
        .filter(|l| !l.contains("// inner barrier"))
        .map(|l| format!("{l}\n"))
        .collect();
    let dir = std::path::Path::new(env!("CARGO_TARGET_TMPDIR")).join("dap");
    std::fs::create_dir_all(&dir).unwrap();
    let shader = dir.join("reduce_racy.wgsl");
    std::fs::write(&shader, racy).unwrap();
    let mut c = Client::start();
    let caps = c.ok("initialize", json!({}));
    let filters = caps["exceptionBreakpointFilters"].as_array().unwrap();
    assert!(filters.iter().any(|f| f["filter"] == "race"), "{caps}");
    assert!(filters.iter().any(|f| f["filter"] == "race-any"), "{caps}");
    c.event("initialized");
    c.ok(
        "launch",
        json!({ "program": shader, "globalId": 0, "dispatch": 2,
                "buffers": ["0:0:512", "0:1:8"], "warpSize": 8 }),
    );
    c.ok("setExceptionBreakpoints", json!({ "filters": ["race"] }));
    c.ok("configurationDone", json!({}));
    let stop = c.event("stopped");
    assert_eq!(stop["reason"], "exception", "{stop}");
    let info = c.ok("exceptionInfo", json!({ "threadId": 1 }));
    assert_eq!(info["exceptionId"], "race");
    let description = info["description"].as_str().unwrap();
    assert!(
        description.contains("reads `partial[4]` at line 15:28, which local (4, 0, 0) wrote"),
        "{info}"
    );
    c.ok("disconnect", json!({}));
    assert!(c.finish().0);
}
