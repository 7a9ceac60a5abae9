//! `wgsim debug`'s arguments, and the debugging session they select.
//!
//! Three ways to pick the invocation to follow:
//! - `--global-id X[,Y[,Z]]` with `--dispatch` and the resource arguments
//!   of `wgsim compute`: a compute invocation;
//! - `--pixel X,Y` (with `--sample S`, `--pass P`, `--draw D`): a fragment
//!   of a scene (`.toml`) or a bare shader (`.wgsl`), rendered with the
//!   arguments of `wgsim render`; `--history` prints every fragment that
//!   touched the pixel instead;
//! - `--vertex N[,INSTANCE]` (with `--pass P --draw D`, default 0 and 0):
//!   a vertex.
//!
//! [`build_debugger`] turns the arguments into a [`Debugger`]: `wgsim
//! debug` then reads commands from a prompt or a file, and `wgsim dap`
//! (whose `launch` request carries the same options) serves it over the
//! Debug Adapter Protocol.

use crate::accuracy::AccuracyArgs;
use crate::limits::DebugLimitArgs;
use crate::resources::{parse_buffer, parse_dispatch, parse_size};
use crate::shader::{bare_programs, load, ShaderArgs};
use clap::Args;
use std::collections::HashSet;
use std::io::Write;
use std::path::PathBuf;
use std::sync::Arc;
use wgsim_runtime::debug::graphics::{
    format_history, pixel_history, BareShader, FragmentQuery, Frame,
};
use wgsim_runtime::debug::session::{Limits, Session};
use wgsim_runtime::debug::Debugger;
use wgsim_runtime::render::RenderOptions;
use wgsim_runtime::scene::Scene;
use wgsim_runtime::watchdog::Watchdog;
use wgsim_vm::exec::{Stop, WIDTHS};

/// Arguments of `wgsim debug`.
#[derive(Args)]
pub struct DebugArgs {
    /// A compute shader (.wgsl, with --global-id), or a scene (.toml) or a
    /// bare shader (.wgsl) to render (with --pixel or --vertex).
    pub input: PathBuf,
    /// The compute entry point (needed when the shader has several).
    #[arg(long)]
    pub entry: Option<String>,
    /// Pipeline-overridable constant: NAME=VALUE (repeatable).
    #[arg(long = "override", value_name = "NAME=VALUE")]
    pub overrides: Vec<String>,
    /// The compute invocation to follow: its global_invocation_id X[,Y[,Z]].
    #[arg(long, value_name = "X[,Y[,Z]]")]
    pub global_id: Option<String>,
    /// Workgroups to dispatch: X[,Y[,Z]].
    #[arg(long, value_name = "X[,Y[,Z]]")]
    pub dispatch: Option<String>,
    /// A storage buffer: G:B:SIZE (zero-filled, SIZE bytes) or G:B=FILE (its bytes).
    #[arg(long = "buffer", value_name = "G:B:SIZE|G:B=FILE")]
    pub buffers: Vec<String>,
    /// A uniform buffer filled from a file: G:B=FILE.
    #[arg(long = "uniform", value_name = "G:B=FILE")]
    pub uniforms: Vec<String>,
    /// The fragment to follow: pixel X,Y (by default the last fragment
    /// that passed the depth and stencil tests there).
    #[arg(long, value_name = "X,Y")]
    pub pixel: Option<String>,
    /// With --pixel: the sample of a multisampled target.
    #[arg(long, default_value_t = 0)]
    pub sample: u32,
    /// Only fragments (or the vertex) of this pass: its index (0-based)
    /// or its name; with --global-id in a scene, the compute pass.
    #[arg(long, value_name = "INDEX|NAME")]
    pub pass: Option<String>,
    /// Only fragments (or the vertex) of this draw of the pass (0-based).
    #[arg(long)]
    pub draw: Option<usize>,
    /// A multi-frame scene: debug frame K (0-based; frames 0 to K run, as
    /// `wgsim render --frames K+1`). Default: the scene's last frame.
    #[arg(long, value_name = "K")]
    pub frame: Option<u32>,
    /// The vertex to follow: its vertex_index and instance_index.
    #[arg(long, value_name = "N[,INSTANCE]")]
    pub vertex: Option<String>,
    /// With --pixel: print every fragment that touched the pixel, in
    /// order (pass, draw, primitive, depth/stencil outcome, discard,
    /// colour), and exit.
    #[arg(long)]
    pub history: bool,
    /// Lanes per warp: 1, 2, 4, 8, 16, 32 or 64.
    #[arg(long, default_value_t = 32)]
    pub warp_size: usize,
    /// Target size in pixels (default: the scene's, or 256x256 for a shader).
    #[arg(long, value_name = "WxH")]
    pub size: Option<String>,
    /// Vertices to draw for a bare shader (triangle-list).
    #[arg(long, default_value_t = 3)]
    pub vertices: u32,
    /// The vertex entry point of a bare shader.
    #[arg(long, value_name = "NAME")]
    pub vertex_entry: Option<String>,
    /// The fragment entry point of a bare shader.
    #[arg(long, value_name = "NAME")]
    pub fragment_entry: Option<String>,
    #[command(flatten)]
    pub accuracy: AccuracyArgs,
    #[command(flatten)]
    pub limits: DebugLimitArgs,
    /// `races`: watch the workgroups before the followed one for data
    /// races too, so that `break race` also stops on storage accesses that
    /// race with another workgroup's (races within the followed workgroup
    /// are always watched).
    #[arg(long = "check", value_name = "races")]
    pub checks: Vec<String>,
    /// Run the commands in FILE (one per line; `#` starts a comment line)
    /// and print a transcript instead of prompting.
    #[arg(long, value_name = "FILE")]
    pub commands: Option<PathBuf>,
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

/// `A,B` (or `A` alone, with `B` defaulting to `default`) for `flag`.
fn parse_pair(flag: &str, text: &str, default: Option<u32>) -> Result<[u32; 2], String> {
    let parts: Vec<&str> = text.split(',').collect();
    let number = |p: &str| {
        p.trim()
            .parse::<u32>()
            .map_err(|_| format!("{flag} {text}: `{p}` is not a non-negative integer"))
    };
    match (parts.as_slice(), default) {
        ([a, b], _) => Ok([number(a)?, number(b)?]),
        ([a], Some(d)) => Ok([number(a)?, d]),
        _ => Err(format!(
            "{flag} {text}: expected {}",
            if default.is_some() {
                "N[,INSTANCE]"
            } else {
                "X,Y"
            }
        )),
    }
}

/// The debugger `args` describe: the shader compiled, its resources bound,
/// the invocation selected (`wgsim dap` builds its sessions with this
/// too); `None` when the arguments ask for no session (`--history` prints
/// the pixel's history and is done).
pub fn build_debugger(args: &DebugArgs) -> Result<Option<Debugger>, String> {
    build_debugger_with(args, Arc::new(Stop::new()))
}

/// [`build_debugger`] with the stop request its runs watch (Ctrl-C may
/// request it; the `--timeout` watchdogs do): setting up the session runs
/// under `--timeout`, and so does each command afterwards.
pub fn build_debugger_with(args: &DebugArgs, stop: Arc<Stop>) -> Result<Option<Debugger>, String> {
    let time_limit = args.limits.time_limit()?;
    let limits = Limits {
        budget: args.limits.max_steps,
        stop: Some(stop.clone()),
        races: check_races(&args.checks)?,
    };
    let setup = Watchdog::start(stop.clone(), time_limit);
    let debugger = build(args, &limits);
    drop(setup);
    // A stop that ended the setup stays requested, for the caller to see.
    let mut debugger = debugger?;
    stop.clear();
    if let Some(d) = &mut debugger {
        d.set_time_limit(time_limit);
    }
    Ok(debugger)
}

/// Whether `--check` asks for races (the only check the debugger makes).
fn check_races(checks: &[String]) -> Result<bool, String> {
    let checks = wgsim_runtime::check::Checks::parse(checks)?;
    if checks.bounds {
        return Err("--check bounds: `wgsim debug` checks races only; use `wgsim compute --check bounds` to find the accesses out of bounds".into());
    }
    Ok(checks.races)
}

fn build(args: &DebugArgs, limits: &Limits) -> Result<Option<Debugger>, String> {
    if !WIDTHS.contains(&args.warp_size) {
        return Err(format!(
            "--warp-size {}: must be one of {WIDTHS:?}",
            args.warp_size
        ));
    }
    let modes = [
        args.global_id.is_some(),
        args.pixel.is_some(),
        args.vertex.is_some(),
    ];
    match modes.iter().filter(|m| **m).count() {
        1 => {}
        0 => return Err("say which invocation to follow: --global-id (compute), --pixel X,Y (a fragment) or --vertex N[,INSTANCE]".into()),
        _ => return Err("--global-id, --pixel and --vertex pick one invocation each: give one of them".into()),
    }
    if args.history && args.pixel.is_none() {
        return Err("--history lists the fragments of a pixel: give --pixel X,Y".into());
    }
    let (session, file, source) = if let Some(id) = &args.global_id {
        compute_session(args, id, limits)?
    } else {
        graphics_session(args, limits)?
    };
    Ok(session.map(|session| Debugger::new(session, &file, &source)))
}

/// A session, the shader's file name and its source (no session: the
/// command printed what it was asked and is done).
type Setup = (Option<Session>, String, String);

/// A compute invocation, as `wgsim compute` would dispatch it (or, for a
/// scene, as its compute pass `--pass` runs it).
fn compute_session(args: &DebugArgs, id: &str, limits: &Limits) -> Result<Setup, String> {
    let global_id = parse_global_id(id)?;
    if args
        .input
        .extension()
        .is_some_and(|e| e.eq_ignore_ascii_case("toml"))
    {
        return scene_compute_session(args, global_id, limits);
    }
    let dispatch = args
        .dispatch
        .as_deref()
        .ok_or("--global-id needs --dispatch X[,Y[,Z]] (the workgroups to run)")?;
    let groups = parse_dispatch(dispatch)?;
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
    let shader = ShaderArgs {
        shader: args.input.clone(),
        entry: args.entry.clone(),
        overrides: args.overrides.clone(),
    };
    let (module, program) = load(&shader)?;
    let session = Session::with_limits(
        program,
        &buffers,
        groups,
        args.warp_size,
        global_id,
        limits.clone(),
    )
    .map_err(|e| e.to_string())?;
    Ok((
        Some(session),
        module.file().to_string(),
        module.source().to_string(),
    ))
}

/// `--pass`: an index, or the name of a pass of `scene` (a bare shader's
/// only pass is 0).
fn pass_index(args: &DebugArgs, scene: Option<&Scene>) -> Result<Option<usize>, String> {
    let Some(text) = &args.pass else {
        return Ok(None);
    };
    if let Ok(i) = text.trim().parse::<usize>() {
        return Ok(Some(i));
    }
    let Some(scene) = scene else {
        return Err(format!(
            "--pass {text}: a bare shader draws one pass, 0; names belong to scenes' passes"
        ));
    };
    let names: Vec<&str> = scene
        .desc
        .passes
        .iter()
        .filter_map(|p| p.name.as_deref())
        .collect();
    scene
        .desc
        .passes
        .iter()
        .position(|p| p.name.as_deref() == Some(text.as_str()))
        .map(Some)
        .ok_or_else(|| {
            format!(
                "--pass {text}: no pass of that name (named passes: {})",
                if names.is_empty() {
                    "none".to_string()
                } else {
                    names.join(", ")
                }
            )
        })
}

/// The frames a scene session renders: up to `--frame K` (0: the
/// scene's own count).
fn frame_count(args: &DebugArgs) -> Result<u32, String> {
    match args.frame {
        None => Ok(0),
        Some(k) => k
            .checked_add(1)
            .ok_or_else(|| format!("--frame {k}: too many frames")),
    }
}

/// An invocation of a scene's compute pass `--pass P`, starting from the
/// buffers the passes before it left.
fn scene_compute_session(
    args: &DebugArgs,
    global_id: [u32; 3],
    limits: &Limits,
) -> Result<Setup, String> {
    let scene_says = [
        ("--dispatch", args.dispatch.is_some()),
        ("--buffer", !args.buffers.is_empty()),
        ("--uniform", !args.uniforms.is_empty()),
    ];
    if let Some((flag, _)) = scene_says.iter().find(|f| f.1) {
        return Err(format!(
            "{flag}: a scene's compute pass takes its dispatch and buffers from the scene"
        ));
    }
    let render = render_options(args, limits)?;
    let mut options = args.accuracy.scene_file_options(
        &[
            ("--vertex-entry", args.vertex_entry.is_some()),
            ("--fragment-entry", args.fragment_entry.is_some()),
            ("--override", !args.overrides.is_empty()),
            ("--entry", args.entry.is_some()),
        ],
        args.size.as_deref(),
        render,
    )?;
    options.frames = frame_count(args)?;
    let scene = Scene::load(&args.input, &options).map_err(|e| e.to_string())?;
    let computes: Vec<String> = scene.computes.keys().map(|p| p.to_string()).collect();
    let Some(p) = pass_index(args, Some(&scene))? else {
        return Err(format!(
            "--global-id in a scene follows an invocation of a compute pass: give --pass P (compute passes: {})",
            if computes.is_empty() { "none".to_string() } else { computes.join(", ") }
        ));
    };
    let Some(plan) = scene.computes.get(&p) else {
        return Err(format!(
            "--pass {p}: not a compute pass of the scene (compute passes: {})",
            if computes.is_empty() {
                "none".to_string()
            } else {
                computes.join(", ")
            }
        ));
    };
    let hooks = wgsim_runtime::scene::run::SceneHooks {
        until_pass: Some(p),
        ..Default::default()
    };
    let (before, _) = scene
        .render_with(&options, &hooks)
        .map_err(|e| e.to_string())?;
    let mut buffers = Vec::new();
    for slot in &plan.program.memories {
        let Some((group, binding)) = slot.binding else {
            continue;
        };
        if let Some(wgsim_runtime::scene::run::Resource::Buffer { name, offset, size }) =
            plan.bindings.get(&(group, binding))
        {
            // The bound range (two ranges of one buffer become two copies).
            let bytes = &before.buffers[name];
            let start = (*offset as usize).min(bytes.len());
            let end = (start + *size as usize).min(bytes.len());
            buffers.push(wgsim_runtime::compute::Buffer {
                group,
                binding,
                data: bytes[start..end].to_vec(),
            });
        }
    }
    let groups = match &plan.dispatch {
        wgsim_runtime::scene::run::DispatchSize::Direct(g) => *g,
        wgsim_runtime::scene::run::DispatchSize::Indirect { buffer, offset } => {
            let bytes = &before.buffers[buffer];
            let word = |k: usize| {
                let at = *offset as usize + 4 * k;
                u32::from_le_bytes([bytes[at], bytes[at + 1], bytes[at + 2], bytes[at + 3]])
            };
            [word(0), word(1), word(2)]
        }
    };
    let session = Session::with_textures(
        plan.program.clone(),
        &buffers,
        before.compute_textures,
        groups,
        args.warp_size,
        global_id,
        limits.clone(),
    )
    .map_err(|e| format!("--pass {p} ({}): {e}", plan.label))?;
    Ok((
        Some(session),
        plan.shader_path.display().to_string(),
        plan.shader_source.clone(),
    ))
}

/// The render options `wgsim render` would use for these arguments (on
/// one thread, which gives the same image).
fn render_options(args: &DebugArgs, limits: &Limits) -> Result<RenderOptions, String> {
    let mut options = RenderOptions {
        warp_size: args.warp_size,
        parallel: false,
        budget: limits.budget,
        stop: limits.stop.clone(),
        ..RenderOptions::default()
    };
    args.accuracy.apply(&mut options)?;
    Ok(options)
}

/// A fragment or a vertex of a scene or a bare shader; or, with
/// `--history`, the pixel's history printed.
fn graphics_session(args: &DebugArgs, limits: &Limits) -> Result<Setup, String> {
    let render = render_options(args, limits)?;
    let is_scene = args
        .input
        .extension()
        .is_some_and(|e| e.eq_ignore_ascii_case("toml"));
    if is_scene {
        let mut options = args.accuracy.scene_file_options(
            &[
                ("--vertex-entry", args.vertex_entry.is_some()),
                ("--fragment-entry", args.fragment_entry.is_some()),
                ("--override", !args.overrides.is_empty()),
                ("--entry", args.entry.is_some()),
            ],
            args.size.as_deref(),
            render,
        )?;
        options.frames = frame_count(args)?;
        let scene = Scene::load(&args.input, &options).map_err(|e| e.to_string())?;
        let frame = Frame::Scene {
            scene: &scene,
            options: &options,
        };
        pick(args, &frame, None)
    } else {
        args.accuracy.check_bare()?;
        if let Some(k) = args.frame {
            return Err(format!(
                "--frame {k}: frames belong to scenes (a bare shader draws one)"
            ));
        }
        let (w, h) = parse_size(args.size.as_deref().unwrap_or("256x256"))?;
        let (module, vs, fs) = bare_programs(
            &args.input,
            args.vertices,
            (args.vertex_entry.as_deref(), args.fragment_entry.as_deref()),
            &args.overrides,
            false,
        )?;
        let frame = Frame::Bare(BareShader {
            vertex: &vs,
            fragment: &fs,
            vertices: args.vertices,
            size: [w, h],
            samples: args.accuracy.samples.unwrap_or(1),
            options: render,
        });
        pick(
            args,
            &frame,
            Some((module.file().to_string(), module.source().to_string())),
        )
    }
}

/// The session `--pixel` or `--vertex` asks for in `frame`; `bare`: the
/// bare shader's file and source.
fn pick(args: &DebugArgs, frame: &Frame, bare: Option<(String, String)>) -> Result<Setup, String> {
    let scene = match frame {
        Frame::Scene { scene, .. } => Some(*scene),
        _ => None,
    };
    let pass_arg = pass_index(args, scene)?;
    let session = if let Some(pixel) = &args.pixel {
        let pixel = parse_pair("--pixel", pixel, None)?;
        if args.history {
            let records = pixel_history(frame, pixel).map_err(|e| e.to_string())?;
            // A closed pipe (`| head`) ends the output quietly.
            let _ = write!(std::io::stdout(), "{}", format_history(pixel, &records));
            return Ok((None, String::new(), String::new()));
        }
        let query = FragmentQuery {
            pixel,
            sample: args.sample,
            pass: pass_arg,
            draw: args.draw,
        };
        Session::fragment(frame, query).map_err(|e| e.to_string())?
    } else {
        let text = args.vertex.as_deref().unwrap_or_default();
        let [index, instance] = parse_pair("--vertex", text, Some(0))?;
        let (pass, draw) = (pass_arg.unwrap_or(0), args.draw.unwrap_or(0));
        Session::vertex(frame, pass, draw, index, instance).map_err(|e| e.to_string())?
    };
    let (pass, draw) = match session.selection().invocation {
        wgsim_runtime::debug::session::Invocation::Fragment { pass, draw, .. }
        | wgsim_runtime::debug::session::Invocation::Vertex { pass, draw, .. } => (pass, draw),
        wgsim_runtime::debug::session::Invocation::Compute => (0, 0),
    };
    let (file, source) = match bare {
        Some(b) => b,
        None => frame
            .shader(pass, draw)
            .map(|(f, s)| (f, s.to_string()))
            .unwrap_or_default(),
    };
    Ok((Some(session), file, source))
}

#[cfg(test)]
mod tests {
    use super::{parse_global_id, parse_pair};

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

    #[test]
    fn pixels_and_vertices() {
        assert_eq!(parse_pair("--pixel", "3, 4", None), Ok([3, 4]));
        assert_eq!(
            parse_pair("--pixel", "3", None),
            Err("--pixel 3: expected X,Y".into())
        );
        assert_eq!(parse_pair("--vertex", "5", Some(0)), Ok([5, 0]));
        assert_eq!(parse_pair("--vertex", "5,2", Some(0)), Ok([5, 2]));
        assert_eq!(
            parse_pair("--vertex", "5,-1", Some(0)),
            Err("--vertex 5,-1: `-1` is not a non-negative integer".into())
        );
    }
}
