//! `wgsim debug`: the interactive front end of the runtime's debugger.
//!
//! The same resource arguments as `wgsim compute`, plus the invocation to
//! follow. Commands come from a prompt with line editing and history
//! (rustyline), or, with `--commands FILE` or when standard input is not a
//! terminal, from lines of text, each echoed after the prompt so the output
//! reads as a transcript.

use super::{load, parse_buffer, parse_dispatch, ShaderArgs};
use clap::Args;
use std::collections::HashSet;
use std::io::{BufRead, IsTerminal, Write};
use std::path::PathBuf;
use std::process::ExitCode;
use wgsim_runtime::debug::session::Session;
use wgsim_runtime::debug::Debugger;
use wgsim_vm::exec::WIDTHS;

/// The prompt, also printed before every command of a transcript.
const PROMPT: &str = "(wgsim) ";

/// Arguments of `wgsim debug`.
#[derive(Args)]
pub(super) struct DebugArgs {
    #[command(flatten)]
    shader: ShaderArgs,
    /// The invocation to follow: its global_invocation_id X[,Y[,Z]].
    #[arg(long, value_name = "X[,Y[,Z]]")]
    global_id: String,
    /// Workgroups to dispatch: X[,Y[,Z]].
    #[arg(long, value_name = "X[,Y[,Z]]")]
    dispatch: String,
    /// A storage buffer: G:B:SIZE (zero-filled, SIZE bytes) or G:B=FILE (its bytes).
    #[arg(long = "buffer", value_name = "G:B:SIZE|G:B=FILE")]
    buffers: Vec<String>,
    /// A uniform buffer filled from a file: G:B=FILE.
    #[arg(long = "uniform", value_name = "G:B=FILE")]
    uniforms: Vec<String>,
    /// Lanes per warp: 1, 2, 4, 8, 16, 32 or 64.
    #[arg(long, default_value_t = 32)]
    warp_size: usize,
    /// Run the commands in FILE (one per line; `#` starts a comment line)
    /// and print a transcript instead of prompting.
    #[arg(long, value_name = "FILE")]
    commands: Option<PathBuf>,
}

/// `X[,Y[,Z]]` as a global invocation id (missing components are 0).
fn parse_global_id(text: &str) -> Result<[u32; 3], String> {
    let parts: Vec<&str> = text.split(',').collect();
    if parts.len() > 3 {
        return Err(format!("--global-id {text}: expected X[,Y[,Z]]"));
    }
    let mut id = [0u32; 3];
    for (i, p) in parts.iter().enumerate() {
        id[i] = p
            .trim()
            .parse()
            .map_err(|_| format!("--global-id {text}: `{p}` is not a non-negative integer"))?;
    }
    Ok(id)
}

/// Set up the session and run its commands.
pub(super) fn run(args: DebugArgs) -> Result<ExitCode, String> {
    let mut debugger = build_debugger(&args)?;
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

/// The debugger `args` describe: the shader compiled, its resources bound,
/// the invocation selected (`wgsim dap` builds its sessions with this too).
pub(super) fn build_debugger(args: &DebugArgs) -> Result<Debugger, String> {
    if !WIDTHS.contains(&args.warp_size) {
        return Err(format!(
            "--warp-size {}: must be one of {WIDTHS:?}",
            args.warp_size
        ));
    }
    let global_id = parse_global_id(&args.global_id)?;
    let groups = parse_dispatch(&args.dispatch)?;
    let mut buffers = Vec::new();
    for b in &args.buffers {
        buffers.push(parse_buffer(b, "--buffer", true)?);
    }
    for u in &args.uniforms {
        buffers.push(parse_buffer(u, "--uniform", false)?);
    }
    let mut seen = HashSet::new();
    for b in &buffers {
        if !seen.insert((b.group, b.binding)) {
            return Err(format!(
                "@group({}) @binding({}) is bound twice",
                b.group, b.binding
            ));
        }
    }
    let (module, program) = load(&args.shader)?;
    let session = Session::new(program, &buffers, groups, args.warp_size, global_id)
        .map_err(|e| e.to_string())?;
    Ok(Debugger::new(session, module.file(), module.source()))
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

#[cfg(test)]
mod tests {
    use super::parse_global_id;

    #[test]
    fn global_ids() {
        assert_eq!(parse_global_id("5"), Ok([5, 0, 0]));
        assert_eq!(parse_global_id("1, 2,3"), Ok([1, 2, 3]));
        assert_eq!(
            parse_global_id("1,x"),
            Err("--global-id 1,x: `x` is not a non-negative integer".into())
        );
        assert_eq!(
            parse_global_id("1,2,3,4"),
            Err("--global-id 1,2,3,4: expected X[,Y[,Z]]".into())
        );
    }
}
