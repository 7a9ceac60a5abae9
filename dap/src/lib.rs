//! `wgsim dap`: the debugger as a Debug Adapter Protocol server.
//!
//! A DAP client (VS Code, or any editor with a DAP client) starts
//! `wgsim dap` and talks to it over standard input and output: messages
//! are JSON bodies behind a `Content-Length: N` header and a blank line
//! ([base protocol]). Standard output carries protocol messages only;
//! everything meant for a person goes out as `output` events.
//!
//! Bad input never ends the session: a malformed frame (see `framing` for
//! the limits: 16 MiB a body, 4 KiB a header line) is reported with an
//! `output` event and a line on standard error and skipped; a body that is
//! not JSON, not an object or not a request is reported the same way (or
//! answered with a failed response when it has a `seq` and a `command`);
//! an unknown request, or arguments of the wrong type, get a response with
//! `success: false` and a `message` naming the argument. Only a failed
//! read or write, or the input ending inside a message, end the server.
//!
//! The session is the one `wgsim debug` runs, built by the same parser
//! ([`wgsim_args::debug::build_debugger`]) from the `launch` request's arguments.
//! The protocol's objects map onto the warp like this:
//!
//! | DAP | wgsim |
//! |---|---|
//! | thread | a lane of the selected warp holding an invocation (id = lane + 1) |
//! | stack frame | an inlined call (innermost first), the same in every lane |
//! | scope `Locals` | the frame's WGSL variables in scope, in that lane |
//! | scope `Warp` | exec mask, lanes, selection, pc and instructions issued |
//! | `next`, `stepIn`, `stepOut`, `stepBack`, `continue`, `reverseContinue` | `next`, `step`, `finish`, `reverse-step`, `continue`, `reverse-continue` |
//! | exception filters `nan`, `nan-any`, `race`, `race-any`, `diverge` | `break nan`, `break nan any`, `break race`, `break race any`, `break diverge` |
//! | `evaluate` | a variable path or condition; `-exec CMD` runs any debugger command |
//!
//! The warp moves in lockstep, so a step requested on any thread moves
//! the whole warp, following the selected lane's source lines, and every
//! stop stops all threads.
//!
//! [base protocol]: https://microsoft.github.io/debug-adapter-protocol/overview#base-protocol
//!
//! Files: [`framing`] (headers and bodies; public, for clients and tests
//! that speak the base protocol), `launch` (the `launch` request as a
//! `wgsim debug` command line) and `server` (the session and its
//! requests); [`serve_stream`] joins them.

pub mod framing;
mod launch;
mod server;

use clap::Args;
use framing::FrameReader;
use server::Server;
use std::io::{self, BufRead, Write};
use std::process::ExitCode;

/// Arguments of `wgsim dap` (none: everything comes in the `launch` request).
#[derive(Args)]
pub struct DapArgs {}

/// Serve one debugging session on standard input and output.
pub fn run(_args: DapArgs) -> Result<ExitCode, String> {
    let log = |e: &str| eprintln!("wgsim dap: {e}");
    let (_, result) = serve_stream(io::stdin().lock(), io::stdout().lock(), log);
    result?;
    Ok(ExitCode::SUCCESS)
}

/// Serve one debugging session reading requests from `input` and writing
/// responses and events to `output`, as `wgsim dap` does on standard input
/// and output, until the client disconnects or the input ends; `output`
/// is handed back with the outcome. Input that cannot be answered (a
/// malformed frame, a body that is no request) is reported with an
/// `output` event and to `log`, and skipped; errors are the fatal framing
/// errors (a failed read, the input ending inside a message) and failed
/// writes.
pub fn serve_stream<R: BufRead, W: Write>(
    input: R,
    output: W,
    log: fn(&str),
) -> (W, Result<(), String>) {
    let mut reader = FrameReader::new(input);
    let mut server = Server::new(output, log);
    let result = serve(&mut reader, &mut server);
    (server.out, result)
}

fn serve<R: BufRead, W: Write>(
    reader: &mut FrameReader<R>,
    server: &mut Server<W>,
) -> Result<(), String> {
    let write_error = |e: io::Error| format!("wgsim dap: writing a message: {e}");
    loop {
        let body = match reader.read_message() {
            Ok(Some(body)) => body,
            Ok(None) => return Ok(()),
            Err(e) if e.is_fatal() => {
                // The client may still read: say why the server ends.
                let _ = server.notify_client(&format!("{e}; the server ends"));
                return Err(format!("wgsim dap: {e}"));
            }
            Err(e) => {
                server.notify(&e.to_string()).map_err(write_error)?;
                continue;
            }
        };
        match server.handle(&body) {
            Ok(true) => {}
            Ok(false) => return Ok(()),
            Err(e) => return Err(write_error(e)),
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::framing::{self, write_message, FrameError};
    use crate::launch::{launch_command_line, LaunchOptions};
    use serde_json::{json, Value as Json};
    use std::io::{Cursor, Read};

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

    /// The messages of `bytes` up to the first error, and the error.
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
        let truncated = |expected, got| FrameError::Truncated { expected, got };
        let cases: Vec<(&[u8], FrameError)> = vec![
            (
                b"Content-Length: x\r\n\r\n{}",
                FrameError::BadLength("x".into()),
            ),
            (
                b"Content-Length: -3\r\n\r\n{}",
                FrameError::BadLength("-3".into()),
            ),
            (
                b"Content-Length: +3\r\n\r\n{}",
                FrameError::BadLength("+3".into()),
            ),
            (
                b"Content-Length:\r\n\r\n{}",
                FrameError::BadLength("".into()),
            ),
            (
                b"Content-Length: 99999999999999999999999\r\n\r\n",
                FrameError::BadLength("99999999999999999999999".into()),
            ),
            (
                b"Content-Length: 2\r\ncontent-length: 2\r\n\r\n{}",
                FrameError::DuplicateLength("2".into(), "2".into()),
            ),
            (b"Content-Type: json\r\n\r\n{}", FrameError::NoLength),
            (b"[1, 2]\r\n\r\n", FrameError::BadHeader("[1, 2]".into())),
            (
                b"{\"a\": 1}\r\n\r\n",
                FrameError::BadHeader("{\"a\": 1}".into()),
            ),
            (b"Content-Length: 10\r\n\r\n{}", truncated(Some(10), 2)),
            (b"Content-Length: 2\r\n", truncated(None, 0)),
            (b"Content-Len", truncated(None, 0)),
        ];
        for (bytes, expected) in cases {
            assert_eq!(
                read_all(bytes).1,
                Some(expected),
                "{}",
                String::from_utf8_lossy(bytes)
            );
        }
        let long = vec![b'a'; 10_000];
        assert!(matches!(
            read_all(&long).1,
            Some(FrameError::LongHeaderLine(_))
        ));
        let endless = b"X-Padding: 1\r\n".repeat(40);
        assert_eq!(read_all(&endless).1, Some(FrameError::LongHeader));
        assert_eq!(read_all(b""), (vec![], None));
        // Blank lines between messages are not messages.
        assert_eq!(read_all(b"\r\n\r\n\n"), (vec![], None));
    }

    #[test]
    fn reading_goes_on_after_a_malformed_frame() {
        let ok = frame(r#"{"seq":1}"#);
        let garbage: [&[u8]; 9] = [
            b"hello\r\n\r\n",
            b"Content-Length: x\r\n\r\n{\"seq\":9}",
            b"Content-Length: 2\r\nContent-Length: 3\r\n\r\n{}",
            b"Content-Type: json\r\n\r\n",
            b"\x00\xff\xfe binary \x01\r\n",
            &[b'z'; 5000],
            b"X: 1\r\nX: 1\r\nX: 1\r\nX: 1\r\nX: 1\r\nX: 1\r\nX: 1\r\nX: 1\r\nX: 1\r\nX: 1\r\nX: 1\r\nX: 1\r\nX: 1\r\nX: 1\r\nX: 1\r\nX: 1\r\nX: 1\r\nX: 1\r\nX: 1\r\nX: 1\r\nX: 1\r\nX: 1\r\nX: 1\r\nX: 1\r\nX: 1\r\nX: 1\r\nX: 1\r\nX: 1\r\nX: 1\r\nX: 1\r\nX: 1\r\nX: 1\r\nX: 1\r\n",
            // A length too short for its body: the rest runs into the
            // next header.
            b"Content-Length: 4\r\n\r\n{\"seq\":2}",
            b"CONTENT-LENGTH: 3\r\n\r\n[1]",
        ];
        for g in garbage {
            let mut bytes = g.to_vec();
            bytes.extend(&ok);
            let mut r = FrameReader::new(Cursor::new(bytes));
            let mut errors = 0;
            let mut bodies = Vec::new();
            loop {
                match r.read_message() {
                    Ok(Some(b)) => bodies.push(String::from_utf8_lossy(&b).into_owned()),
                    Ok(None) => break,
                    Err(e) => {
                        assert!(!e.is_fatal(), "{e}");
                        errors += 1;
                        assert!(errors < 5, "{e}");
                    }
                }
            }
            assert_eq!(
                bodies.last().map(String::as_str),
                Some(r#"{"seq":1}"#),
                "after {}",
                String::from_utf8_lossy(g)
            );
        }
    }

    #[test]
    fn a_body_over_the_limit_is_skipped_without_being_held() {
        let size = framing::MAX_BODY + 1;
        let mut bytes = format!("Content-Length: {size}\r\n\r\n").into_bytes();
        bytes.resize(bytes.len() + size as usize, b' ');
        bytes.extend(frame("{}"));
        let mut r = FrameReader::new(Cursor::new(bytes));
        let e = r.read_message().unwrap_err();
        assert_eq!(e, FrameError::TooLarge(size));
        assert!(e.to_string().contains("over the limit of 16777216 bytes"));
        assert_eq!(r.read_message().unwrap().unwrap(), b"{}");
        assert_eq!(r.read_message().unwrap(), None);
        // A huge length whose body never comes ends the stream: nothing of
        // that size is allocated (the test would fail to allocate it).
        let (_, e) = read_all(b"Content-Length: 18446744073709551615\r\n\r\n{}");
        assert_eq!(
            e,
            Some(FrameError::Truncated {
                expected: Some(u64::MAX),
                got: 2
            })
        );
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
        let (out, result) = serve_stream(Cursor::new(input), Vec::new(), |_| {});
        let (messages, error) = read_all(&out);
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
    fn arguments_of_the_wrong_type_name_the_argument() {
        let shader = concat!(env!("CARGO_MANIFEST_DIR"), "/../tests/dap/scale.wgsl");
        let bad: Vec<(&str, Json, &str)> = vec![
            (
                "initialize",
                json!({ "linesStartAt1": "no" }),
                "`linesStartAt1` must be true or false, not \"no\"",
            ),
            (
                "setBreakpoints",
                json!({ "source": "a.wgsl" }),
                "`source` must be an object",
            ),
            (
                "setBreakpoints",
                json!({ "source": { "path": 5 } }),
                "`path` must be a string",
            ),
            (
                "setBreakpoints",
                json!({ "source": { "path": shader }, "breakpoints": 5 }),
                "`breakpoints` must be an array, not 5",
            ),
            (
                "setBreakpoints",
                json!({ "source": { "path": shader }, "breakpoints": [7] }),
                "`breakpoints[0]` must be an object",
            ),
            (
                "setBreakpoints",
                json!({ "source": { "path": shader }, "breakpoints": [{ "line": "x" }] }),
                "`breakpoints[0].line` must be a line number (1 to 4294967295), not \"x\"",
            ),
            (
                "setBreakpoints",
                json!({ "source": { "path": shader }, "breakpoints": [{ "line": 2 }, { "line": -4 }] }),
                "`breakpoints[1].line` must be a line number",
            ),
            (
                "setBreakpoints",
                json!({ "source": { "path": shader }, "breakpoints": [{ "line": 0 }] }),
                "`breakpoints[0].line` must be a line number (1 to",
            ),
            (
                "setBreakpoints",
                json!({ "source": { "path": shader }, "breakpoints": [{ "line": 4294967295u64 + 1 }] }),
                "`breakpoints[0].line`",
            ),
            (
                "setBreakpoints",
                json!({ "source": { "path": shader }, "breakpoints": [{ "line": 1e300 }] }),
                "`breakpoints[0].line`",
            ),
            (
                "setBreakpoints",
                json!({ "source": { "path": shader }, "breakpoints": [{ "line": u64::MAX }] }),
                "`breakpoints[0].line` must be a line number (1 to 4294967295), not 18446744073709551615",
            ),
            (
                "setBreakpoints",
                json!({ "source": { "path": shader }, "breakpoints": [{}] }),
                "`breakpoints[0].line` is missing",
            ),
            (
                "setBreakpoints",
                json!({ "source": { "path": shader }, "breakpoints": [{ "line": 3, "condition": 1 }] }),
                "breakpoints[0]: `condition` must be a string",
            ),
            (
                "setBreakpoints",
                json!({ "source": { "path": shader }, "lines": [1, "2"] }),
                "`lines[1]` must be a line number",
            ),
            (
                "setExceptionBreakpoints",
                json!({ "filters": "nan" }),
                "`filters` must be an array of strings",
            ),
            (
                "stackTrace",
                json!({ "threadId": 1, "startFrame": -1 }),
                "`startFrame` must be a non-negative integer, not -1",
            ),
            (
                "stackTrace",
                json!({ "threadId": 1, "levels": "all" }),
                "`levels` must be a non-negative integer",
            ),
            (
                "stackTrace",
                json!({ "threadId": "one" }),
                "`threadId` must be a thread id, not \"one\"",
            ),
            ("stackTrace", json!({}), "`threadId` is missing"),
            (
                "stackTrace",
                json!({ "threadId": 18446744073709551615u64 }),
                "`threadId`: no thread 18446744073709551615",
            ),
            (
                "scopes",
                json!({ "frameId": [] }),
                "`frameId` must be a frame id, not []",
            ),
            ("scopes", json!({}), "`frameId` is missing"),
            (
                "variables",
                json!({ "variablesReference": 1.5 }),
                "`variablesReference` must be a reference number, not 1.5",
            ),
            (
                "variables",
                json!({ "variablesReference": 1, "count": -2 }),
                "`count` must be a non-negative integer",
            ),
            (
                "evaluate",
                json!({ "expression": 42 }),
                "`expression` must be a string, not 42",
            ),
            (
                "evaluate",
                json!({ "expression": "x", "context": {} }),
                "`context` must be a string",
            ),
            (
                "next",
                json!({ "threadId": 1, "granularity": 3 }),
                "`granularity` must be a string",
            ),
            (
                "next",
                json!({ "threadId": 1, "granularity": "word" }),
                "`granularity` must be \"statement\"",
            ),
        ];
        let mut list = vec![
            json!({ "seq": 1, "type": "request", "command": "initialize" }),
            json!({ "seq": 2, "type": "request", "command": "launch", "arguments": {
                "program": shader, "globalId": [5], "dispatch": [1],
                "buffers": ["0:0:32"], "warpSize": 4, "stopOnEntry": true } }),
            json!({ "seq": 3, "type": "request", "command": "configurationDone" }),
        ];
        for (i, (command, arguments, _)) in bad.iter().enumerate() {
            list.push(json!({ "seq": i + 4, "type": "request", "command": command, "arguments": arguments }));
        }
        let last = bad.len() as i64 + 4;
        list.push(json!({ "seq": last, "type": "request", "command": "stackTrace", "arguments": { "threadId": 2 } }));
        let (out, result) = serve_bytes(requests(&list));
        assert_eq!(result, Ok(()));
        let response = |seq: i64| {
            out.iter()
                .find(|m| m["type"] == "response" && m["request_seq"] == seq)
                .unwrap_or_else(|| panic!("no response to {seq}"))
        };
        assert_eq!(response(2)["success"], true, "{}", response(2));
        for (i, (command, _, text)) in bad.iter().enumerate() {
            let r = response(i as i64 + 4);
            assert_eq!(r["success"], false, "{command}: {r}");
            let message = r["message"].as_str().unwrap();
            assert!(message.contains(text), "{command}: {message}");
        }
        // The session is unchanged and still answers.
        let trace = response(last);
        assert_eq!(trace["success"], true, "{trace}");
        assert_eq!(trace["body"]["totalFrames"], 1);
    }

    #[test]
    fn messages_that_are_not_requests_are_reported() {
        let mut input = frame("[1, 2, 3]");
        input.extend(frame("42"));
        input.extend(frame("\"text\""));
        input.extend(frame("{}"));
        input.extend(frame(
            r#"{"seq": "1", "type": "request", "command": "threads"}"#,
        ));
        input.extend(frame(r#"{"seq": 1, "type": "request", "command": 5}"#));
        input.extend(frame(&format!("[{}]", "[".repeat(200) + &"]".repeat(200))));
        input.extend(frame(&format!(
            "{{\"seq\": 2, \"command\": \"{}\"}}",
            "x".repeat(100_000)
        )));
        input.extend(requests(&[
            json!({ "seq": 3, "type": "request", "command": "initialize" }),
        ]));
        let (out, result) = serve_bytes(input);
        assert_eq!(result, Ok(()));
        let outputs: Vec<&str> = out
            .iter()
            .filter(|m| m["event"] == "output")
            .map(|m| m["body"]["output"].as_str().unwrap())
            .collect();
        for (i, text) in [
            "it is an array, not an object",
            "it is a number, not an object",
            "it is a string, not an object",
            "it has no `seq`",
            "its `seq` is \"1\", not an integer",
            "its `command` is 5, not a string",
            "not JSON (recursion limit exceeded",
        ]
        .iter()
        .enumerate()
        {
            assert!(outputs[i].contains(text), "{i}: {}", outputs[i]);
        }
        // A request with a `seq` and a `command` gets a response, its
        // command cut short in the message.
        let failed = out.iter().find(|m| m["request_seq"] == 2).unwrap();
        assert_eq!(failed["success"], false);
        assert!(failed["message"].as_str().unwrap().len() < 1000);
        let init = out.iter().find(|m| m["request_seq"] == 3).unwrap();
        assert_eq!(init["success"], true);
    }

    #[test]
    fn a_malformed_frame_is_reported_and_the_server_goes_on() {
        let mut input =
            requests(&[json!({ "seq": 1, "type": "request", "command": "initialize" })]);
        input.extend(b"Content-Length: lots\r\n\r\n{\"seq\": 7}");
        input.extend(requests(&[
            json!({ "seq": 2, "type": "request", "command": "threads" }),
        ]));
        input.extend(b"Content-Length: 10\r\n\r\n{}");
        let (out, result) = serve_bytes(input);
        assert_eq!(out[0]["command"], "initialize");
        assert_eq!(out[1]["event"], "initialized");
        assert_eq!(out[2]["event"], "output");
        let text = out[2]["body"]["output"].as_str().unwrap();
        assert!(text.contains("bad Content-Length `lots`"), "{text}");
        assert_eq!(out[3]["command"], "threads");
        assert_eq!(out[3]["success"], true);
        // The input ends inside the last message: said, then the end.
        let text = out[4]["body"]["output"].as_str().unwrap();
        assert!(text.contains("2 of its 10 bytes"), "{text}");
        assert!(result.unwrap_err().contains("ended inside a message"));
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

        /// Reading on after every error that is not fatal ends (each
        /// error consumes input), and a valid message after any bytes
        /// that hold no `Content-Length` and end in a newline is read.
        #[test]
        fn reading_on_after_errors_ends_and_finds_the_next_message(
            bytes in proptest::collection::vec(proptest::prelude::any::<u8>(), 0..300),
            pieces in proptest::collection::vec(
                proptest::sample::select(vec![
                    "Content-Length: 3\r\n", "content-length:x\r\n", "\r\n", "X: y\r\n",
                    "{}", ":", "Content-Length: 99999999999\r\n\r\n", "\n",
                ]),
                0..12,
            ),
        ) {
            let mut data = bytes;
            for p in &pieces {
                data.extend(p.as_bytes());
            }
            let mut r = FrameReader::new(Cursor::new(data.clone()));
            let mut steps = 0;
            loop {
                steps += 1;
                proptest::prop_assert!(steps <= data.len() + 2, "no progress");
                match r.read_message() {
                    Ok(Some(_)) => {}
                    Ok(None) => break,
                    Err(e) if e.is_fatal() => break,
                    Err(_) => {}
                }
            }
            let clean = !data.windows(15).any(|w| w.eq_ignore_ascii_case(b"content-length:"));
            if clean {
                data.extend(b"\n");
                data.extend(frame(r#"{"seq":1}"#));
                let mut r = FrameReader::new(Cursor::new(data));
                let mut last = None;
                for _ in 0..1000 {
                    match r.read_message() {
                        Ok(Some(b)) => last = Some(b),
                        Ok(None) => break,
                        Err(e) => proptest::prop_assert!(!e.is_fatal(), "{}", e),
                    }
                }
                proptest::prop_assert_eq!(last, Some(br#"{"seq":1}"#.to_vec()));
            }
        }

        /// Any sequence of requests on a launched session gets one
        /// response per request, in order, with `seq` counting up.
        #[test]
        fn every_request_gets_one_response(
            picks in proptest::collection::vec((0usize..COMMANDS.len(), 0usize..ARGUMENTS.len()), 1..14),
        ) {
            let shader = concat!(env!("CARGO_MANIFEST_DIR"), "/../tests/dap/scale.wgsl");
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
        r#"{"source": {"path": "../tests/dap/scale.wgsl"}, "breakpoints": [{"line": 18, "condition": "i == 2"}, {"line": 0}]}"#,
        r#"{"filters": ["nan", "diverge"]}"#,
        r#"{"threadId": 2, "granularity": "instruction", "levels": 1, "startFrame": 9}"#,
    ];

    #[test]
    fn breakpoints_set_before_launch_bind_at_launch_with_zero_based_lines() {
        let shader = concat!(env!("CARGO_MANIFEST_DIR"), "/../tests/dap/scale.wgsl");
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
            json!({ "seq": 7, "type": "request", "command": "setBreakpoints",
                    "arguments": { "source": { "path": shader }, "breakpoints": [{ "line": u64::MAX }] } }),
            json!({ "seq": 8, "type": "request", "command": "setBreakpoints",
                    "arguments": { "source": { "path": shader }, "lines": [4294967295u64] } }),
            json!({ "seq": 9, "type": "request", "command": "setBreakpoints",
                    "arguments": { "source": { "path": shader }, "lines": [4294967294u64] } }),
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
        // 0-based lines go from 0 to 4294967294.
        for seq in [7, 8] {
            let message = response(seq)["message"].as_str().unwrap();
            assert!(
                message.contains("must be a line number (0 to 4294967294)"),
                "{message}"
            );
        }
        let last = &response(9)["body"]["breakpoints"][0];
        assert_eq!(last["verified"], false);
        assert!(
            last["message"]
                .as_str()
                .unwrap()
                .contains("line 4294967295 has no code"),
            "{last}"
        );
        let frame = &response(6)["body"]["stackFrames"][0];
        assert_eq!(frame["line"], 15);
        assert!(frame["column"].as_i64().unwrap() >= 0);
    }

    #[test]
    fn a_request_that_runs_past_its_timeout_stops_with_reason_pause() {
        let dir = std::env::temp_dir().join(format!("wgsim-dap-{}", std::process::id()));
        std::fs::create_dir_all(&dir).unwrap();
        let shader = dir.join("spin.wgsl");
        std::fs::write(
            &shader,
            "@group(0) @binding(0) var<storage, read_write> out: array<u32>;\n\
             @compute @workgroup_size(1)\n\
             fn main() {\n    var i = 0u;\n    loop { i += 1u; out[0] = i; }\n}\n",
        )
        .unwrap();
        let list = [
            json!({ "seq": 1, "type": "request", "command": "initialize" }),
            json!({ "seq": 2, "type": "request", "command": "launch", "arguments": {
                "program": shader, "globalId": 0, "dispatch": 1, "buffers": ["0:0:4"],
                "maxSteps": 0, "timeout": 0.2 } }),
            json!({ "seq": 3, "type": "request", "command": "configurationDone" }),
            json!({ "seq": 4, "type": "request", "command": "stackTrace", "arguments": { "threadId": 1 } }),
            json!({ "seq": 5, "type": "request", "command": "next",
                "arguments": { "threadId": 1, "granularity": "instruction" } }),
        ];
        let (out, result) = serve_bytes(requests(&list));
        std::fs::remove_dir_all(&dir).unwrap();
        assert_eq!(result, Ok(()));
        let stops: Vec<&Json> = out
            .iter()
            .filter(|m| m["type"] == "event" && m["event"] == "stopped")
            .collect();
        // The run to the first breakpoint (there is none) stops at its
        // time limit; the session goes on and a step stops as a step.
        assert_eq!(stops.len(), 2, "{out:?}");
        assert_eq!(stops[0]["body"]["reason"], "pause", "{}", stops[0]);
        let why = stops[0]["body"]["description"].as_str().unwrap();
        assert!(why.contains("time limit of 0.2 s"), "{why}");
        assert_eq!(stops[1]["body"]["reason"], "step", "{}", stops[1]);
        let trace = out
            .iter()
            .find(|m| m["type"] == "response" && m["request_seq"] == 4)
            .unwrap();
        assert_eq!(trace["success"], true, "{trace}");
        assert!(!out.iter().any(|m| m["event"] == "terminated"), "{out:?}");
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
            "maxSteps": 1000,
            "timeout": 2.5,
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
                "--max-steps",
                "1000",
                "--timeout",
                "2.5",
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
            (json!({ "maxSteps": -1 }), "`maxSteps` must be a number"),
            (json!({ "timeout": "1" }), "`timeout` must be a number"),
            (json!({ "timeout": -2 }), "`timeout` must be a number"),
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
