//! `wgsim debug`: the interactive front end of the runtime's debugger.
//!
//! The arguments, and the session they select (a compute invocation by
//! `--global-id`, a fragment by `--pixel`, a vertex by `--vertex`), are
//! `wgsim_args::debug`'s, shared with `wgsim dap`. This file only runs the
//! session: commands come from a prompt with line editing and history
//! (rustyline), or, with `--commands FILE` or when standard input is not a
//! terminal, from lines of text, each echoed after the prompt so the output
//! reads as a transcript.

use std::io::{BufRead, IsTerminal, Read, Write};
use std::process::ExitCode;
use wgsim_args::debug::{build_debugger_with, DebugArgs};
use wgsim_runtime::debug::Debugger;
use wgsim_vm::exec::StopReason;

/// The prompt, also printed before every command of a transcript.
const PROMPT: &str = "(wgsim) ";

/// Set up the session and run its commands.
pub(super) fn run(args: DebugArgs) -> Result<ExitCode, String> {
    // Ctrl-C stops the command running (and, in a transcript, the rest).
    let Some(mut debugger) = build_debugger_with(&args, crate::interrupt::stop())? else {
        return Ok(ExitCode::SUCCESS);
    };
    let mut out = std::io::stdout();
    let _ = write!(out, "{}", debugger.banner());
    if let Some(path) = &args.commands {
        let text = std::fs::read_to_string(path)
            .map_err(|e| format!("--commands {}: cannot read it: {e}", path.display()))?;
        transcript(&mut debugger, text.lines().map(|l| Ok(l.to_string())))
    } else if !std::io::stdin().is_terminal() {
        let lines = BoundedLines::new(std::io::stdin().lock());
        transcript(&mut debugger, lines)
    } else {
        interactive(&mut debugger)
    }
}

/// The longest command line read from standard input (the debugger's
/// parser refuses commands this long anyway).
const MAX_LINE: usize = 64 * 1024;

/// Lines of a reader, each at most [`MAX_LINE`] bytes held: a longer line
/// or one that is not UTF-8 is an error naming its number (the rest of
/// the line is skipped) and reading goes on. Ends at end of input or at a
/// read error.
struct BoundedLines<R> {
    reader: R,
    number: usize,
}

impl<R: BufRead> BoundedLines<R> {
    fn new(reader: R) -> Self {
        BoundedLines { reader, number: 0 }
    }
}

impl<R: BufRead> Iterator for BoundedLines<R> {
    type Item = Result<String, String>;

    fn next(&mut self) -> Option<Self::Item> {
        let mut line = Vec::new();
        let read = (&mut self.reader)
            .take(MAX_LINE as u64 + 1)
            .read_until(b'\n', &mut line)
            .ok()?;
        if read == 0 {
            return None;
        }
        self.number += 1;
        let n = self.number;
        if line.len() > MAX_LINE && line.last() != Some(&b'\n') {
            // Skip to the end of the line without holding it.
            loop {
                let buf = self.reader.fill_buf().ok()?;
                if buf.is_empty() {
                    break;
                }
                match buf.iter().position(|&b| b == b'\n') {
                    Some(i) => {
                        self.reader.consume(i + 1);
                        break;
                    }
                    None => {
                        let len = buf.len();
                        self.reader.consume(len);
                    }
                }
            }
            return Some(Err(format!(
                "standard input line {n} is longer than {MAX_LINE} bytes: skipped"
            )));
        }
        Some(String::from_utf8(line).map_err(|e| {
            format!(
                "standard input line {n} is not UTF-8 text (invalid byte at column {}): skipped",
                e.utf8_error().valid_up_to() + 1
            )
        }))
    }
}

/// Run `lines` as commands, echoing each after the prompt; an unreadable
/// line is reported and skipped. Ctrl-C ends the command running and the
/// transcript, with status 130.
fn transcript(
    debugger: &mut Debugger,
    lines: impl Iterator<Item = Result<String, String>>,
) -> Result<ExitCode, String> {
    let mut out = std::io::stdout();
    for line in lines {
        let line = match line {
            Ok(line) => line,
            Err(e) => {
                if writeln!(out, "error: {e}").is_err() {
                    break;
                }
                continue;
            }
        };
        let command = line.trim();
        if command.is_empty() || command.starts_with('#') {
            continue;
        }
        let reply = debugger.execute(command);
        if write!(out, "{PROMPT}{command}\n{}", reply.text).is_err() || reply.quit {
            break;
        }
        if reply.stopped == Some(StopReason::Interrupted) {
            return Ok(ExitCode::from(130));
        }
    }
    Ok(ExitCode::SUCCESS)
}

/// The prompt: line editing and history with rustyline.
/// Ctrl-C during a command ends the command and comes back to the prompt.
fn interactive(debugger: &mut Debugger) -> Result<ExitCode, String> {
    use rustyline::error::ReadlineError;
    let mut editor = rustyline::DefaultEditor::new()
        .map_err(|e| format!("cannot start the line editor: {e}"))?;
    let mut out = std::io::stdout();
    loop {
        match editor.readline(PROMPT) {
            Ok(line) => {
                let command = line.trim();
                if command.is_empty() {
                    continue;
                }
                let _ = editor.add_history_entry(command);
                let reply = debugger.execute(command);
                let _ = write!(out, "{}", reply.text);
                let _ = out.flush();
                if reply.quit {
                    return Ok(ExitCode::SUCCESS);
                }
            }
            Err(ReadlineError::Interrupted) => continue,
            Err(ReadlineError::Eof) => return Ok(ExitCode::SUCCESS),
            Err(e) => return Err(format!("reading a command: {e}")),
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn long_and_non_utf8_lines_are_errors_and_reading_goes_on() {
        let mut input = b"print x\n".to_vec();
        input.extend(vec![b'a'; MAX_LINE * 3]);
        input.extend(b"\nbad \xff byte\nstep".iter());
        let lines: Vec<_> = BoundedLines::new(&input[..]).collect();
        assert_eq!(lines.len(), 4, "{lines:?}");
        assert_eq!(lines[0], Ok("print x\n".to_string()));
        assert!(lines[1]
            .as_ref()
            .unwrap_err()
            .contains("line 2 is longer than"));
        assert!(lines[2]
            .as_ref()
            .unwrap_err()
            .contains("line 3 is not UTF-8 text (invalid byte at column 5)"));
        assert_eq!(lines[3], Ok("step".to_string()));
        // A line of exactly the limit is kept.
        let mut exact = vec![b'b'; MAX_LINE - 1];
        exact.push(b'\n');
        let lines: Vec<_> = BoundedLines::new(&exact[..]).collect();
        assert_eq!(lines.len(), 1);
        assert!(lines[0].is_ok());
    }
}
