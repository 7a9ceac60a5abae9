//! The `launch` request: its arguments become a `wgsim debug` command
//! line (`program`, `globalId`, `dispatch`, `buffers`, ..., and `args` for
//! any other option), parsed by `wgsim debug`'s own clap parser into the
//! session to debug.

use clap::Parser;
use serde_json::{Map, Value as Json};
use wgsim_args::debug::{build_debugger, DebugArgs};
use wgsim_runtime::debug::Debugger;

/// `wgsim debug`'s options, parsed from the command line a `launch`
/// request stands for.
#[derive(Parser)]
#[command(name = "wgsim debug")]
pub(crate) struct LaunchCommand {
    #[command(flatten)]
    debug: DebugArgs,
}

/// The parts of a `launch` request's arguments that are not `wgsim debug`
/// options.
#[derive(Debug, Default, PartialEq)]
pub(crate) struct LaunchOptions {
    pub(crate) stop_on_entry: bool,
    pub(crate) no_debug: bool,
}

/// The `wgsim debug` command line that `launch` arguments stand for
/// (without the program name), and the other options.
///
/// Keys: `program` (the shader), `globalId` and `dispatch` (`[x, y, z]`
/// with 1 to 3 numbers, a number, or a string `X,Y,Z`), `buffers` and
/// `uniforms` (strings as on the command line: `G:B:SIZE`, `G:B=FILE`),
/// `warpSize`, `maxSteps` and `timeout` (as `--max-steps`, `--timeout`:
/// a limit per invocation, and per request that runs it), `entry`,
/// `overrides` (`NAME=VALUE` strings, or an object),
/// `args` (more command-line strings, appended as they are),
/// `stopOnEntry`, `noDebug`; `cwd` is handled by the caller.
pub(crate) fn launch_command_line(
    args: &Map<String, Json>,
) -> Result<(Vec<String>, LaunchOptions), String> {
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
            .ok_or_else(|| format!("`warpSize` must be a number of lanes, not {}", shown(v)))?;
        cli.push("--warp-size".into());
        cli.push(n.to_string());
    }
    if let Some(v) = args.get("maxSteps") {
        let n = v.as_u64().ok_or_else(|| {
            format!(
                "`maxSteps` must be a number of instructions (0: no limit), not {}",
                shown(v)
            )
        })?;
        cli.push("--max-steps".into());
        cli.push(n.to_string());
    }
    if let Some(v) = args.get("timeout") {
        let t = v.as_f64().filter(|t| *t >= 0.0).ok_or_else(|| {
            format!(
                "`timeout` must be a number of seconds, 0 or more (0: no limit), not {}",
                shown(v)
            )
        })?;
        cli.push("--timeout".into());
        cli.push(t.to_string());
    }
    if let Some(v) = args.get("entry") {
        cli.push("--entry".into());
        cli.push(string_arg(v, "entry")?);
    }
    match args.get("overrides") {
        None => {}
        Some(Json::Object(map)) => {
            for (name, value) in map {
                let value = match value {
                    Json::String(s) => s.clone(),
                    Json::Number(_) | Json::Bool(_) => value.to_string(),
                    v => {
                        return Err(format!(
                            "`overrides.{name}` must be a number, a bool or a string, not {}",
                            shown(v)
                        ))
                    }
                };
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
        Some(v) => Err(format!("`{key}` must be true or false, not {}", shown(v))),
    };
    let options = LaunchOptions {
        stop_on_entry: flag("stopOnEntry")?,
        no_debug: flag("noDebug")?,
    };
    Ok((cli, options))
}

/// `v` as JSON text for a message, cut to 80 characters.
pub(crate) fn shown(v: &Json) -> String {
    let text = v.to_string();
    match text.char_indices().nth(80) {
        Some((at, _)) => format!("{}...", &text[..at]),
        None => text,
    }
}

pub(crate) fn string_arg(v: &Json, key: &str) -> Result<String, String> {
    v.as_str()
        .map(str::to_string)
        .ok_or_else(|| format!("`{key}` must be a string, not {}", shown(v)))
}

pub(crate) fn strings_arg(v: &Json, key: &str) -> Result<Vec<String>, String> {
    let error = || format!("`{key}` must be an array of strings, not {}", shown(v));
    v.as_array()
        .ok_or_else(error)?
        .iter()
        .map(|s| s.as_str().map(str::to_string).ok_or_else(error))
        .collect()
}

/// `[x, y, z]` (1 to 3 numbers), a number, or a string, as `X,Y,Z`.
pub(crate) fn xyz_arg(v: &Json, key: &str) -> Result<String, String> {
    let error = || {
        format!(
            "`{key}` must be [x, y, z] (1 to 3 non-negative integers), not {}",
            shown(v)
        )
    };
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
pub(crate) fn launch_debugger(cli: &[String]) -> Result<Debugger, String> {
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
