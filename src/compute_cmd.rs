//! `wgsim compute`: run a compute shader on the virtual GPU and print its
//! storage buffers (as words, or one JSON object), with execution
//! statistics and the hottest source lines on request.

use clap::Args;
use std::collections::HashMap;
use std::fmt::Write as _;
use std::process::ExitCode;
use wgsim_args::shader::{load_checked, ShaderArgs};
use wgsim_args::{parse_buffer, parse_dispatch, LimitArgs};
use wgsim_runtime::check::Checks;
use wgsim_runtime::compute::{dispatch, ComputeOptions, ComputeReport};
use wgsim_runtime::RuntimeError;
use wgsim_vm::bytecode::{MemoryKind, Op, Program};
use wgsim_vm::exec::WIDTHS;
use wgsim_vm::precision::{MathMode, Precision};

#[derive(Args)]
pub(crate) struct ComputeArgs {
    #[command(flatten)]
    pub(crate) shader: ShaderArgs,
    /// Workgroups to dispatch: X[,Y[,Z]] (for a shader; a scene's passes
    /// say their own).
    #[arg(long, value_name = "X[,Y[,Z]]")]
    pub(crate) dispatch: Option<String>,
    /// A storage buffer: G:B:SIZE (zero-filled, SIZE bytes) or G:B=FILE (its bytes).
    #[arg(long = "buffer", value_name = "G:B:SIZE|G:B=FILE")]
    pub(crate) buffers: Vec<String>,
    /// A uniform buffer filled from a file: G:B=FILE.
    #[arg(long = "uniform", value_name = "G:B=FILE")]
    pub(crate) uniforms: Vec<String>,
    /// The dispatch's immediate data (`var<immediate>`, push constants):
    /// the file's bytes, a multiple of 4, at most 128.
    #[arg(long, value_name = "FILE")]
    pub(crate) immediates: Option<std::path::PathBuf>,
    /// Lanes per warp: 1, 2, 4, 8, 16, 32 or 64.
    #[arg(long, default_value_t = 32)]
    pub(crate) warp_size: usize,
    /// Worker threads running workgroups in parallel. With 1 (the default)
    /// runs are bit-reproducible; with more, shaders whose workgroups race
    /// on memory may vary from run to run.
    #[arg(long, default_value_t = 1)]
    pub(crate) threads: usize,
    #[command(flatten)]
    pub(crate) limits: LimitArgs,
    /// Print execution statistics to stderr, with the hottest source lines
    /// (the JSON output always carries the counters).
    #[arg(long)]
    pub(crate) stats: bool,
    /// Print one JSON object with every buffer's words and the statistics.
    #[arg(long)]
    pub(crate) json: bool,
    /// Math precision of float built-ins: exact (f64, rounded once), spec
    /// (WGSL's accuracy table; the default) or fast (cheaper, beyond it).
    #[arg(long, default_value = "spec")]
    pub(crate) precision: String,
    /// Flush subnormal inputs and results of float built-ins to zero.
    #[arg(long)]
    pub(crate) flush_denormals: bool,
    /// Check the run as it goes (on stderr, or in the JSON document; the
    /// results are unchanged; workgroups then run on one thread): `races`
    /// reports every pair of accesses to workgroup or storage memory that
    /// no barrier orders, `bounds` every index past the end that robust
    /// access clamped or dropped. Comma-separated or repeated.
    #[arg(long = "check", value_name = "races,bounds")]
    pub(crate) checks: Vec<String>,
}

/// Run `wgsim compute`.
pub(crate) fn compute_cmd(args: ComputeArgs) -> Result<ExitCode, String> {
    if !WIDTHS.contains(&args.warp_size) {
        return Err(format!(
            "--warp-size {}: must be one of {WIDTHS:?}",
            args.warp_size
        ));
    }
    if args.threads == 0 || args.threads > 256 {
        return Err(format!(
            "--threads {}: must be between 1 and 256",
            args.threads
        ));
    }
    if args.shader.shader.extension().is_some_and(|e| e == "toml") {
        return scene_buffers(&args);
    }
    let Some(dispatch_arg) = &args.dispatch else {
        // A usage error, as clap reports a missing argument (exit 2).
        eprintln!(
            "error: the following required argument was not provided: --dispatch <X[,Y[,Z]]> (the workgroups to run a shader with; a scene's passes give their own)"
        );
        return Ok(ExitCode::from(2));
    };
    let groups = parse_dispatch(dispatch_arg)?;
    let mut buffers = Vec::new();
    for b in &args.buffers {
        buffers.push(parse_buffer(b, "--buffer", true)?);
    }
    let mut uniform_at = Vec::new();
    for u in &args.uniforms {
        let buffer = parse_buffer(u, "--uniform", false)?;
        uniform_at.push((buffer.group, buffer.binding));
        buffers.push(buffer);
    }
    let mut seen = HashMap::new();
    for b in &buffers {
        if seen.insert((b.group, b.binding), ()).is_some() {
            return Err(format!(
                "@group({}) @binding({}) is bound twice",
                b.group, b.binding
            ));
        }
    }
    if let Some(path) = &args.immediates {
        let data =
            std::fs::read(path).map_err(|e| format!("--immediates {}: {e}", path.display()))?;
        let (group, binding) = wgsim_vm::bytecode::IMMEDIATE_DATA;
        buffers.push(wgsim_runtime::compute::Buffer {
            group,
            binding,
            data,
        });
    }
    let checks = Checks::parse(&args.checks)?;
    let (module, program) = load_checked(&args.shader, checks.bounds)?;
    // `--uniform` for uniform bindings, `--buffer` for storage ones.
    for slot in &program.memories {
        let Some((g, b)) = slot.binding else { continue };
        let given_as_uniform = uniform_at.contains(&(g, b));
        let bound = buffers.iter().any(|x| (x.group, x.binding) == (g, b));
        let (is_uniform, var) = (slot.kind == MemoryKind::Uniform, &slot.name);
        if bound && given_as_uniform != is_uniform {
            let (given, want) = if is_uniform {
                ("--buffer", "--uniform")
            } else {
                ("--uniform", "--buffer")
            };
            return Err(format!(
                "{given} {g}:{b}...: @group({g}) @binding({b}) `{var}` is a var<{}> binding: give it with {want}",
                if is_uniform { "uniform" } else { "storage" }
            ));
        }
    }
    let stop = crate::interrupt::stop();
    let progress = std::sync::Arc::new(wgsim_runtime::progress::Progress::new());
    let options = ComputeOptions {
        warp_size: args.warp_size,
        budget: args.limits.max_steps,
        stop: Some(stop.clone()),
        progress: Some(progress.clone()),
        profile: args.stats,
        threads: args.threads,
        math: MathMode {
            precision: args
                .precision
                .parse::<Precision>()
                .map_err(|e| format!("--precision {}: {e}", args.precision))?,
            flush_denormals: args.flush_denormals,
        },
        checks,
    };
    let watchdog = args.limits.watch(&stop)?;
    let bar = wgsim_args::progress_bar::Bar::follow(&progress, "workgroups");
    let report = dispatch(&program, &mut buffers, groups, &options).map_err(|e| {
        // Errors about one binding name the argument that gave it.
        let at = match &e {
            RuntimeError::BadBindingSize { group, binding, .. }
            | RuntimeError::BufferTooSmall { group, binding, .. } => Some((*group, *binding)),
            _ => None,
        };
        let arg = at.and_then(|(g, b)| {
            let buffers = args.buffers.iter().map(|a| ("--buffer", a));
            let mut flags = buffers.chain(args.uniforms.iter().map(|a| ("--uniform", a)));
            let names = |a: &str| {
                let rest = a.trim_start().strip_prefix(&format!("{g}:{b}"));
                rest.is_some_and(|r| r.starts_with([':', '=']))
            };
            flags.find(|(_, a)| names(a))
        });
        let immediates = at == Some(wgsim_vm::bytecode::IMMEDIATE_DATA);
        match (arg, &args.immediates) {
            (Some((flag, a)), _) => format!("{flag} {a}: {e}"),
            (None, Some(path)) if immediates => format!("--immediates {}: {e}", path.display()),
            (None, _) => e.to_string(),
        }
    })?;
    drop((bar, watchdog));

    // Print the buffers in the order the shader declares them.
    let mut shown = Vec::new();
    for slot in &program.memories {
        if let (MemoryKind::Storage { .. } | MemoryKind::Uniform, Some((g, b))) =
            (slot.kind, slot.binding)
        {
            if let Some(buf) = buffers.iter().find(|x| x.group == g && x.binding == b) {
                shown.push((slot, buf));
            }
        }
    }
    if args.json {
        let bufs: Vec<serde_json::Value> = shown
            .iter()
            .map(|(slot, buf)| {
                serde_json::json!({
                    "group": buf.group,
                    "binding": buf.binding,
                    "name": slot.name,
                    "type": slot.type_name,
                    "u32": buf.words(),
                })
            })
            .collect();
        // Counters are always gathered; `--stats` adds the per-line profile
        // to the text output only.
        let mut out =
            serde_json::json!({ "buffers": bufs, "stats": stats_json(&program, &report) });
        if let Some(races) = &report.races {
            out["races"] = races.to_json();
        }
        if let Some(bounds) = &report.bounds {
            out["out_of_bounds"] = bounds.to_json();
        }
        println!("{out}");
    } else {
        for (slot, buf) in &shown {
            if !matches!(slot.kind, MemoryKind::Storage { read_only: false }) {
                continue;
            }
            println!(
                "@group({}) @binding({}) {}: {} ({} bytes)",
                buf.group,
                buf.binding,
                slot.name,
                slot.type_name,
                buf.data.len()
            );
            print!("{}", format_words(&buf.words(), &slot.type_name));
        }
        if args.stats {
            eprint!("{}", stats_text(&program, module.source(), &report));
        }
        if let Some(races) = &report.races {
            match races.races.len() {
                0 => eprintln!("race check: no data races"),
                _ => eprint!("{}", races.to_text()),
            }
        }
        if let Some(bounds) = &report.bounds {
            match bounds.violations.len() {
                0 => eprintln!("bounds check: no index out of bounds"),
                _ => eprint!("{}", bounds.to_text()),
            }
        }
    }
    Ok(ExitCode::SUCCESS)
}

/// `wgsim compute SCENE.toml`: run every pass of a scene (a capture of a
/// wgpu program, or one of compute passes) and print every buffer after
/// the last, typed as the first shader that writes it declares it.
fn scene_buffers(args: &ComputeArgs) -> Result<ExitCode, String> {
    for (flag, given) in [
        ("--dispatch", args.dispatch.is_some()),
        ("--buffer", !args.buffers.is_empty()),
        ("--uniform", !args.uniforms.is_empty()),
        ("--immediates", args.immediates.is_some()),
        ("--entry", args.shader.entry.is_some()),
        ("--override", !args.shader.overrides.is_empty()),
    ] {
        if given {
            eprintln!(
                "error: {flag}: a scene's passes give their own dispatches, buffers, entry points and overrides"
            );
            return Ok(ExitCode::from(2));
        }
    }
    let mut options = wgsim_runtime::scene::SceneOptions::default();
    options.render.warp_size = args.warp_size;
    options.render.parallel = args.threads > 1;
    options.precision = Some(
        args.precision
            .parse::<Precision>()
            .map_err(|e| format!("--precision {}: {e}", args.precision))?,
    );
    options.flush_denormals = args.flush_denormals.then_some(true);
    options.checks = Checks::parse(&args.checks)?;
    let scene = wgsim_runtime::scene::Scene::load(&args.shader.shader, &options)
        .map_err(|e| e.to_string())?;
    let out = scene.render(&options).map_err(|e| e.to_string())?;
    let written = scene.written_buffers();
    let words = |bytes: &[u8]| -> Vec<u32> {
        bytes
            .chunks(4)
            .map(|c| {
                let mut w = [0; 4];
                w[..c.len()].copy_from_slice(c);
                u32::from_le_bytes(w)
            })
            .collect()
    };
    if args.json {
        let bufs: Vec<serde_json::Value> = out
            .buffers
            .iter()
            .map(|(name, bytes)| {
                serde_json::json!({
                    "name": name,
                    "type": written.get(name.as_str()).map(|s| s.type_name.clone()),
                    "bytes": bytes.len(),
                    "u32": words(bytes),
                })
            })
            .collect();
        println!("{}", serde_json::json!({ "buffers": bufs }));
    } else {
        for (name, bytes) in &out.buffers {
            let ty = written.get(name.as_str()).map(|s| s.type_name.as_str());
            println!(
                "buffer `{name}`{} ({} bytes)",
                ty.map(|t| format!(": {t}")).unwrap_or_default(),
                bytes.len()
            );
            print!("{}", format_words(&words(bytes), ty.unwrap_or("u32")));
        }
    }
    Ok(ExitCode::SUCCESS)
}

/// Words eight to a line, as floats when the type is made of `f32`s,
/// as signed integers for `i32`s, else as unsigned integers; a type made
/// of `f16`s only as halves, sixteen to a line.
fn format_words(words: &[u32], type_name: &str) -> String {
    let floats = type_name.contains("f32");
    let signed = !floats && type_name.contains("i32");
    let mut out = String::new();
    if type_name.contains("f16") && !floats && !signed && !type_name.contains("u32") {
        for (row, chunk) in words.chunks(8).enumerate() {
            let _ = write!(out, "  [{:>5}]", row * 16);
            for &w in chunk {
                for h in [w as u16, (w >> 16) as u16] {
                    let x = half::f16::from_bits(h).to_f32();
                    let _ = write!(out, " {:>9}", format!("{x}"));
                }
            }
            out.push('\n');
        }
        return out;
    }
    for (row, chunk) in words.chunks(8).enumerate() {
        let _ = write!(out, "  [{:>5}]", row * 8);
        for &w in chunk {
            if floats {
                let _ = write!(out, " {:>12}", format!("{}", f32::from_bits(w)));
            } else if signed {
                let _ = write!(out, " {:>11}", w as i32);
            } else {
                let _ = write!(out, " {w:>10}");
            }
        }
        out.push('\n');
    }
    out
}

fn stats_text(program: &Program, source: &str, r: &ComputeReport) -> String {
    let s = &r.stats;
    let mut out = String::new();
    let secs = r.elapsed.as_secs_f64();
    let _ = writeln!(
        out,
        "stats: entry point `{}`, warp size {}",
        program.entry, s.width
    );
    let _ = writeln!(
        out,
        "  {} invocations in {} workgroups, {} warps, {:.3} ms ({:.2} M invocations/s)",
        r.invocations,
        r.workgroups,
        s.warps,
        secs * 1e3,
        r.invocations as f64 / secs.max(1e-9) / 1e6
    );
    let _ = writeln!(
        out,
        "  {} instructions issued, {} active lane-instructions, SIMD efficiency {:.1}%",
        s.issued,
        s.active_lanes,
        100.0 * s.simd_efficiency()
    );
    let branches: u64 = s.sites.iter().map(|b| b.executed).sum();
    let _ = writeln!(
        out,
        "  {branches} branches executed, {} divergent",
        s.divergent_branches
    );
    let lines: Vec<&str> = source.lines().collect();
    // Hot lines: instructions issued per source line, with the lanes active.
    let mut per_line: std::collections::BTreeMap<u32, (u64, u64)> = Default::default();
    for (pc, &(issued, active)) in s.profile.iter().enumerate() {
        let line = program.debug.locs.get(pc).map_or(0, |l| l.line);
        let e = per_line.entry(line).or_default();
        e.0 += issued;
        e.1 += active;
    }
    let mut hot: Vec<_> = per_line.into_iter().filter(|(_, (i, _))| *i > 0).collect();
    hot.sort_by(|a, b| b.1 .0.cmp(&a.1 .0).then(a.0.cmp(&b.0)));
    if !hot.is_empty() {
        let _ = writeln!(
            out,
            "  hottest lines (instructions issued, SIMD efficiency):"
        );
    }
    for (line, (issued, active)) in hot.iter().take(8) {
        let text = lines
            .get((*line as usize).wrapping_sub(1))
            .map(|t| t.trim())
            .unwrap_or("");
        let _ = writeln!(
            out,
            "    line {line:>4} {:>5.1}% of issued, {:>5.1}% efficient   {text}",
            100.0 * *issued as f64 / s.issued.max(1) as f64,
            100.0 * *active as f64 / (*issued as f64 * s.width.max(1) as f64),
        );
    }
    if s.sites.iter().any(|b| b.executed > 0) {
        let _ = writeln!(out, "  branch sites:");
    }
    for (pc, site) in s.sites.iter().enumerate() {
        if site.executed == 0 {
            continue;
        }
        let loc = program.debug.locs.get(pc).copied().unwrap_or_default();
        let kind = match program.code[pc] {
            Op::If { .. } => "if",
            Op::Case { .. } => "case",
            Op::BreakIf { .. } => "break if",
            _ => "branch",
        };
        let text = lines
            .get((loc.line as usize).wrapping_sub(1))
            .map(|t| t.trim())
            .unwrap_or("");
        let _ = writeln!(
            out,
            "    line {:>4} {kind:<8} executed {:>9}, divergent {:>9} ({:>5.1}%), lanes taken {:>5.1}%   {text}",
            loc.line,
            site.executed,
            site.divergent,
            100.0 * site.divergent as f64 / site.executed as f64,
            100.0 * site.lanes_taken as f64 / site.lanes_in.max(1) as f64,
        );
    }
    out
}

fn stats_json(program: &Program, r: &ComputeReport) -> serde_json::Value {
    let s = &r.stats;
    let sites: Vec<serde_json::Value> = s
        .sites
        .iter()
        .enumerate()
        .filter(|(_, b)| b.executed > 0)
        .map(|(pc, b)| {
            let loc = program.debug.locs.get(pc).copied().unwrap_or_default();
            serde_json::json!({
                "pc": pc, "line": loc.line, "executed": b.executed, "divergent": b.divergent,
                "lanes_in": b.lanes_in, "lanes_taken": b.lanes_taken,
            })
        })
        .collect();
    serde_json::json!({
        "warp_size": s.width,
        "invocations": r.invocations,
        "workgroups": r.workgroups,
        "warps": s.warps,
        "issued": s.issued,
        "active_lane_instructions": s.active_lanes,
        "simd_efficiency": s.simd_efficiency(),
        "divergent_branches": s.divergent_branches,
        "branch_sites": sites,
        "elapsed_ms": r.elapsed.as_secs_f64() * 1e3,
    })
}
