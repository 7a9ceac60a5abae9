//! `wgsim debug`: the interactive front end of the runtime's debugger.
//!
//! The arguments, and the session they select (a compute invocation by
//! `--global-id`, a fragment by `--pixel`, a vertex by `--vertex`), are
//! `wgsim_args::debug`'s, shared with `wgsim dap`. This file only runs the
//! session: commands come from a prompt with line editing and history
//! (rustyline), or, with `--commands FILE` or when standard input is not a
//! terminal, from lines of text, each echoed after the prompt so the output
//! reads as a transcript.

use std::io::{BufRead, IsTerminal, Write};
use std::process::ExitCode;
use wgsim_args::debug::{build_debugger, DebugArgs};
use wgsim_runtime::debug::Debugger;

/// The prompt, also printed before every command of a transcript.
const PROMPT: &str = "(wgsim) ";

/// Set up the session and run its commands.
pub(super) fn run(args: DebugArgs) -> Result<ExitCode, String> {
    let Some(mut debugger) = build_debugger(&args)? else {
        return Ok(ExitCode::SUCCESS);
    };
    let mut out = std::io::stdout();
    let _ = write!(out, "{}", debugger.banner());
    if let Some(path) = &args.commands {
        let text = std::fs::read_to_string(path)
            .map_err(|e| format!("--commands {}: cannot read it: {e}", path.display()))?;
        transcript(&mut debugger, text.lines().map(str::to_string));
    } else if !std::io::stdin().is_terminal() {
        let lines = std::io::stdin().lock().lines().map_while(Result::ok);
        transcript(&mut debugger, lines);
    } else {
        interactive(&mut debugger)?;
    }
    Ok(ExitCode::SUCCESS)
}

/// Run `lines` as commands, echoing each after the prompt.
fn transcript(debugger: &mut Debugger, lines: impl Iterator<Item = String>) {
    let mut out = std::io::stdout();
    for line in lines {
        let command = line.trim();
        if command.is_empty() || command.starts_with('#') {
            continue;
        }
        let reply = debugger.execute(command);
        if write!(out, "{PROMPT}{command}\n{}", reply.text).is_err() || reply.quit {
            return;
        }
    }
}

/// The prompt: line editing and history with rustyline.
fn interactive(debugger: &mut Debugger) -> Result<(), String> {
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
                    return Ok(());
                }
            }
            Err(ReadlineError::Interrupted) => continue,
            Err(ReadlineError::Eof) => return Ok(()),
            Err(e) => return Err(format!("reading a command: {e}")),
        }
    }
}
