//! Subcommands: `bench`, `compute`, `conform`, `dap`, `debug`, `disasm`, `render`.

use clap::{Args, Parser, Subcommand};
use std::collections::HashMap;
use std::fmt::Write as _;
use std::path::{Path, PathBuf};
use std::process::ExitCode;
use wgsim_compiler::{compile, CompileOptions, ShaderModule};
use wgsim_runtime::compute::{dispatch, Buffer, ComputeOptions, ComputeReport};
use wgsim_runtime::debug::expr::Path as ProbePath;
use wgsim_runtime::debug::probe::{self, Probe};
use wgsim_runtime::raster::SubpixelBits;
use wgsim_runtime::render::attachment::ColorAttachment;
use wgsim_runtime::render::capture::{DrawHooks, WarpRunner};
use wgsim_runtime::render::fragment_processing::PixelHeat;
use wgsim_runtime::render::heatmap::{self, HeatKind};
use wgsim_runtime::render::{self, DrawReport, RenderOptions};
use wgsim_runtime::scene::run::{FilterSetting, SceneHooks, ShadingTechnique};
use wgsim_runtime::scene::{Scene, SceneOptions, TargetImage};
use wgsim_vm::bytecode::{MemoryKind, Op, Program, Stage};
use wgsim_vm::exec::WIDTHS;
use wgsim_vm::precision::{MathMode, Precision};

// Output that stops quietly when the reader goes away (`wgsim ... | head`)
// instead of panicking on a broken pipe.
macro_rules! println {
    ($($t:tt)*) => {{
        use std::io::Write as _;
        let _ = writeln!(std::io::stdout(), $($t)*);
    }};
}

macro_rules! print {
    ($($t:tt)*) => {{
        use std::io::Write as _;
        let _ = write!(std::io::stdout(), $($t)*);
    }};
}

// After the macros, so that `conform` prints through them too.
#[path = "conform.rs"]
mod conform;
#[path = "dap.rs"]
mod dap;
#[path = "debug_cmd.rs"]
mod debug_cmd;

/// wgsim: a WGSL compiler and SIMT virtual GPU on the CPU.
#[derive(Parser)]
#[command(name = "wgsim", version, about)]
struct Cli {
    /// Without a subcommand: render the built-in default scene
    /// (shaders/scenes/shadow.toml) into wgsim-out/ with statistics.
    #[command(subcommand)]
    command: Option<Command>,
}

/// The scene `wgsim` renders when run without a subcommand.
const DEFAULT_SCENE: &str = concat!(env!("CARGO_MANIFEST_DIR"), "/shaders/scenes/shadow.toml");

#[derive(Subcommand)]
enum Command {
    /// Run a compute shader and print its storage buffers.
    Compute(ComputeArgs),
    /// Draw scenes with wgsim and with wgpu on lavapipe, and compare the targets.
    Conform(conform::ConformArgs),
    /// Print the bytecode of an entry point beside its WGSL source.
    Disasm(DisasmArgs),
    /// Draw a shader's @vertex and @fragment entry points into a PNG.
    Render(RenderArgs),
    /// Measure performance (`bench render`: effect costs and shipped scenes;
    /// `bench accuracy`: every accuracy knob's time against its error).
    Bench(crate::bench::BenchArgs),
    /// Step through one compute invocation, fragment (by pixel) or vertex
    /// and its warp in a debugger.
    Debug(debug_cmd::DebugArgs),
    /// Serve the debugger over the Debug Adapter Protocol on stdin/stdout.
    Dap(dap::DapArgs),
}

#[derive(Args)]
struct ShaderArgs {
    /// The WGSL file.
    shader: PathBuf,
    /// The entry point (needed when the shader has several).
    #[arg(long)]
    entry: Option<String>,
    /// Pipeline-overridable constant: NAME=VALUE (repeatable).
    #[arg(long = "override", value_name = "NAME=VALUE")]
    overrides: Vec<String>,
}

#[derive(Args)]
struct ComputeArgs {
    #[command(flatten)]
    shader: ShaderArgs,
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
    /// Worker threads running workgroups in parallel. With 1 (the default)
    /// runs are bit-reproducible; with more, shaders whose workgroups race
    /// on memory may vary from run to run.
    #[arg(long, default_value_t = 1)]
    threads: usize,
    /// Instruction budget per warp (stops endless loops).
    #[arg(long)]
    budget: Option<u64>,
    /// Print execution statistics to stderr, with the hottest source lines
    /// (the JSON output always carries the counters).
    #[arg(long)]
    stats: bool,
    /// Print one JSON object with every buffer's words and the statistics.
    #[arg(long)]
    json: bool,
    /// Math precision of float built-ins: exact (f64, rounded once), spec
    /// (WGSL's accuracy table; the default) or fast (cheaper, beyond it).
    #[arg(long, default_value = "spec")]
    precision: String,
    /// Flush subnormal inputs and results of float built-ins to zero.
    #[arg(long)]
    flush_denormals: bool,
}

#[derive(Args)]
struct RenderArgs {
    /// A scene file (.toml), or a WGSL file with one @vertex and one
    /// @fragment entry point and no bindings.
    input: PathBuf,
    /// Target size in pixels (default: the scene's, or 256x256 for a shader).
    #[arg(long, value_name = "WxH")]
    size: Option<String>,
    /// Vertices to draw for a bare shader (triangle-list).
    #[arg(long, default_value_t = 3)]
    vertices: u32,
    /// Where to write: a PNG file, or a directory for a scene's targets
    /// (default: the input's name with .png, here).
    #[arg(short, long, value_name = "FILE|DIR")]
    output: Option<PathBuf>,
    /// Lanes per warp: 1, 2, 4, 8, 16, 32 or 64.
    #[arg(long, default_value_t = 32)]
    warp_size: usize,
    /// Threads shading tiles (the image is the same for every count;
    /// default: one per core).
    #[arg(long)]
    threads: Option<usize>,
    /// The vertex entry point of a bare shader (needed when it has several).
    #[arg(long, value_name = "NAME")]
    vertex_entry: Option<String>,
    /// The fragment entry point of a bare shader (needed when it has several).
    #[arg(long, value_name = "NAME")]
    fragment_entry: Option<String>,
    /// Pipeline-overridable constant of a bare shader: NAME=VALUE (repeatable).
    #[arg(long = "override", value_name = "NAME=VALUE")]
    overrides: Vec<String>,
    /// Print, per pass and draw, which stages ran, their time and counts.
    #[arg(long)]
    stats: bool,
    /// Write a heat map of the last pass's first target: fragment shader
    /// invocations per pixel (overdraw), its warps' SIMD efficiency, or
    /// instructions executed (cost).
    #[arg(long, num_args = 2, value_names = ["overdraw|simd|cost", "PATH"])]
    heatmap: Vec<String>,
    #[command(flatten)]
    accuracy: AccuracyArgs,
    /// Visual debugging: write a PNG of the value of EXPR (a variable
    /// path: `n`, `n.z`, `color.rgb`) at source line LINE of the fragment
    /// shader, for every fragment: a scalar as grey, vec2/3/4 as RG/RGB/
    /// RGBA, clamped to [0, 1]; pixels no fragment reached the line with
    /// are transparent black.
    #[arg(long, num_args = 2, value_names = ["EXPR@LINE", "PATH"])]
    probe: Vec<String>,
}

/// The accuracy knobs of a render (`wgsim render`, `wgsim debug`): each
/// given flag overrides the scene's own setting.
#[derive(Args, Clone, Default)]
pub(super) struct AccuracyArgs {
    /// Accuracy knob: fractional bits of the rasterizer's fixed-point grid
    /// (4 to 16; lavapipe uses 8).
    #[arg(long, value_name = "BITS")]
    pub(super) subpixel_bits: Option<u32>,
    /// Accuracy knob: samples per pixel of every target of a scene
    /// (1, 2, 4, 8, 16).
    #[arg(long, value_name = "N")]
    pub(super) samples: Option<u32>,
    /// Accuracy knob: `perspective` (correct) or `affine` (screen-space
    /// linear) interpolation of perspective varyings.
    #[arg(long, value_name = "MODE")]
    pub(super) interpolation: Option<String>,
    /// Accuracy knob: filtering of every sampler of a scene: nearest,
    /// bilinear, trilinear, aniso2 ... aniso16.
    #[arg(long, value_name = "FILTER")]
    pub(super) filter: Option<String>,
    /// Accuracy knob: math precision of float built-ins (exact, spec, fast).
    #[arg(long)]
    pub(super) precision: Option<String>,
    /// Accuracy knob: flush subnormal inputs and results of float built-ins.
    #[arg(long)]
    pub(super) flush_denormals: bool,
    /// Accuracy knob: the shading technique (flat, gouraud, phong) of a
    /// scene's draws that offer several.
    #[arg(long, value_name = "TECHNIQUE")]
    pub(super) shading: Option<String>,
}

impl AccuracyArgs {
    /// `options` with the sub-pixel bits, interpolation and math the flags
    /// give (`--samples` checked too: it applies to the targets).
    pub(super) fn apply(&self, options: &mut RenderOptions) -> Result<(), String> {
        if let Some(b) = self.subpixel_bits {
            options.subpixel_bits =
                SubpixelBits::new(b).ok_or_else(|| format!("--subpixel-bits {b}: from 4 to 16"))?;
        }
        options.affine = match self.interpolation.as_deref() {
            None | Some("perspective") => false,
            Some("affine") => true,
            Some(other) => {
                return Err(format!(
                    "--interpolation {other}: `perspective` or `affine`"
                ))
            }
        };
        let precision = match &self.precision {
            Some(p) => p
                .parse::<Precision>()
                .map_err(|e| format!("--precision {p}: {e}"))?,
            None => Precision::default(),
        };
        options.math = MathMode {
            precision,
            flush_denormals: self.flush_denormals,
        };
        if let Some(n) = self.samples {
            if !matches!(n, 1 | 2 | 4 | 8 | 16) {
                return Err(format!("--samples {n}: one of 1, 2, 4, 8, 16"));
            }
        }
        Ok(())
    }

    /// The scene options of a render with `render` options (from
    /// [`Self::apply`]): only the flags given override the scene.
    pub(super) fn scene_options(
        &self,
        size: Option<[u32; 2]>,
        render: RenderOptions,
    ) -> Result<SceneOptions, String> {
        let filter = match &self.filter {
            Some(f) => Some(
                f.parse::<FilterSetting>()
                    .map_err(|e| format!("--filter {f}: {e}"))?,
            ),
            None => None,
        };
        let shading = match &self.shading {
            Some(t) => Some(
                t.parse::<ShadingTechnique>()
                    .map_err(|e| format!("--shading {t}: {e}"))?,
            ),
            None => None,
        };
        Ok(SceneOptions {
            size,
            render,
            samples: self.samples,
            filter,
            shading,
            subpixel_bits: self.subpixel_bits.map(|_| render.subpixel_bits),
            affine: self.interpolation.as_ref().map(|_| render.affine),
            precision: self.precision.as_ref().map(|_| render.math.precision),
            flush_denormals: self.flush_denormals.then_some(true),
        })
    }

    /// An error naming the first flag that only applies to scenes.
    pub(super) fn check_bare(&self) -> Result<(), String> {
        if self.filter.is_some() {
            return Err("--filter applies to scenes (a bare shader has no samplers)".into());
        }
        if self.shading.is_some() {
            return Err(
                "--shading applies to scenes whose draws offer techniques (a bare shader has one)"
                    .into(),
            );
        }
        Ok(())
    }
}

#[derive(Args)]
struct DisasmArgs {
    #[command(flatten)]
    shader: ShaderArgs,
}

pub fn run() -> Result<ExitCode, String> {
    let cli = Cli::parse();
    let Some(command) = cli.command else {
        println!("wgsim: rendering the default scene {DEFAULT_SCENE}");
        return render_cmd(RenderArgs {
            input: PathBuf::from(DEFAULT_SCENE),
            size: None,
            vertices: 3,
            output: Some(PathBuf::from("wgsim-out")),
            warp_size: 32,
            threads: None,
            vertex_entry: None,
            fragment_entry: None,
            overrides: Vec::new(),
            stats: true,
            heatmap: Vec::new(),
            accuracy: AccuracyArgs::default(),
            probe: Vec::new(),
        });
    };
    match command {
        Command::Compute(args) => compute_cmd(args),
        Command::Disasm(args) => {
            let (module, program) = load(&args.shader)?;
            print!(
                "{}",
                wgsim_vm::disasm::disassemble(&program, Some(module.source()))
            );
            Ok(ExitCode::SUCCESS)
        }
        Command::Render(args) => render_cmd(args),
        Command::Bench(args) => crate::bench::run(args),
        Command::Conform(args) => conform::conform_cmd(args),
        Command::Debug(args) => debug_cmd::run(args),
        Command::Dap(args) => dap::run(args),
    }
}

fn load(args: &ShaderArgs) -> Result<(ShaderModule, Program), String> {
    let module = parse_module(&args.shader)?;
    let options = compile_options(&args.overrides)?;
    let program = compile(&module, args.entry.as_deref(), &options).map_err(|d| d.to_string())?;
    Ok((module, program))
}

fn parse_module(path: &std::path::Path) -> Result<ShaderModule, String> {
    let source = std::fs::read_to_string(path)
        .map_err(|e| format!("cannot read shader {}: {e}", path.display()))?;
    ShaderModule::parse(&path.display().to_string(), &source).map_err(|d| d.to_string())
}

fn compile_options(overrides: &[String]) -> Result<CompileOptions, String> {
    let mut options = CompileOptions::default();
    for o in overrides {
        let (name, value) = o
            .split_once('=')
            .ok_or_else(|| format!("--override {o}: expected NAME=VALUE"))?;
        let v = parse_number(value)
            .ok_or_else(|| format!("--override {o}: `{value}` is not a number or bool"))?;
        options.overrides.insert(name.to_string(), v);
    }
    Ok(options)
}

fn parse_number(s: &str) -> Option<f64> {
    match s {
        "true" => Some(1.0),
        "false" => Some(0.0),
        _ => s.parse().ok(),
    }
}

/// `G:B` of a binding argument.
fn parse_binding(arg: &str, flag: &str, text: &str) -> Result<(u32, u32), String> {
    let (g, b) = text
        .split_once(':')
        .ok_or_else(|| format!("{flag} {arg}: expected G:B (group and binding)"))?;
    let num = |s: &str, what: &str| {
        s.trim()
            .parse::<u32>()
            .map_err(|_| format!("{flag} {arg}: {what} `{s}` is not a non-negative integer"))
    };
    Ok((num(g, "group")?, num(b, "binding")?))
}

fn parse_buffer(arg: &str, flag: &str, allow_size: bool) -> Result<Buffer, String> {
    if let Some((binding, file)) = arg.split_once('=') {
        let (g, b) = parse_binding(arg, flag, binding)?;
        let data =
            std::fs::read(file).map_err(|e| format!("{flag} {arg}: cannot read {file}: {e}"))?;
        return Ok(Buffer {
            group: g,
            binding: b,
            data,
        });
    }
    if !allow_size {
        return Err(format!("{flag} {arg}: expected G:B=FILE"));
    }
    let mut parts = arg.rsplitn(2, ':');
    let size = parts.next().unwrap_or_default();
    let binding = parts
        .next()
        .ok_or_else(|| format!("{flag} {arg}: expected G:B:SIZE or G:B=FILE"))?;
    let (g, b) = parse_binding(arg, flag, binding)?;
    let size: usize = size
        .parse()
        .map_err(|_| format!("{flag} {arg}: size `{size}` is not a byte count"))?;
    if size > 1 << 32 {
        return Err(format!(
            "{flag} {arg}: {size} bytes is more than the 4 GiB wgsim allows"
        ));
    }
    Ok(Buffer::zeroed(g, b, size))
}

fn parse_dispatch(text: &str) -> Result<[u32; 3], String> {
    let parts: Vec<&str> = text.split(',').collect();
    if parts.is_empty() || parts.len() > 3 {
        return Err(format!("--dispatch {text}: expected X[,Y[,Z]]"));
    }
    let mut out = [1u32; 3];
    for (i, p) in parts.iter().enumerate() {
        out[i] = p
            .trim()
            .parse()
            .map_err(|_| format!("--dispatch {text}: `{p}` is not a workgroup count"))?;
    }
    Ok(out)
}

fn compute_cmd(args: ComputeArgs) -> Result<ExitCode, String> {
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
    let groups = parse_dispatch(&args.dispatch)?;
    let mut buffers = Vec::new();
    for b in &args.buffers {
        buffers.push(parse_buffer(b, "--buffer", true)?);
    }
    for u in &args.uniforms {
        buffers.push(parse_buffer(u, "--uniform", false)?);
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
    let (module, program) = load(&args.shader)?;
    let options = ComputeOptions {
        warp_size: args.warp_size,
        budget: args.budget.unwrap_or(ComputeOptions::default().budget),
        profile: args.stats,
        threads: args.threads,
        math: MathMode {
            precision: args
                .precision
                .parse::<Precision>()
                .map_err(|e| format!("--precision {}: {e}", args.precision))?,
            flush_denormals: args.flush_denormals,
        },
    };
    let report = dispatch(&program, &mut buffers, groups, &options).map_err(|e| e.to_string())?;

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
        let out = serde_json::json!({ "buffers": bufs, "stats": stats_json(&program, &report) });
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
    }
    Ok(ExitCode::SUCCESS)
}

/// Words eight to a line, as floats when the type is made of `f32`s,
/// as signed integers for `i32`s, else as unsigned integers.
fn format_words(words: &[u32], type_name: &str) -> String {
    let floats = type_name.contains("f32");
    let signed = !floats && type_name.contains("i32");
    let mut out = String::new();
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

/// The largest target side `render` accepts (WebGPU's default
/// `maxTextureDimension2D`).
const MAX_SIDE: u32 = 8192;

/// The most vertices `render` draws: this slice keeps every vertex's outputs
/// in memory for the whole draw.
const MAX_VERTICES: u32 = 1 << 24;

fn parse_size(text: &str) -> Result<(u32, u32), String> {
    let bad = || {
        format!("--size {text}: expected WxH (like 256x256), each side from 1 to {MAX_SIDE} pixels")
    };
    let (w, h) = text.split_once(['x', 'X']).ok_or_else(bad)?;
    let side = |s: &str| {
        s.trim()
            .parse::<u32>()
            .ok()
            .filter(|v| (1..=MAX_SIDE).contains(v))
            .ok_or_else(bad)
    };
    Ok((side(w)?, side(h)?))
}

/// A bare shader's vertex and fragment programs, as `wgsim render` and
/// `wgsim debug` draw it: `vertices` checked, the entry points picked
/// (named ones, or the only one of each stage), the overrides applied.
pub(super) fn bare_programs(
    input: &Path,
    vertices: u32,
    vertex_entry: Option<&str>,
    fragment_entry: Option<&str>,
    overrides: &[String],
) -> Result<(ShaderModule, Program, Program), String> {
    if vertices > MAX_VERTICES {
        return Err(format!(
            "--vertices {vertices}: at most {MAX_VERTICES} vertices in one draw"
        ));
    }
    let module = parse_module(input)?;
    let vs_name = pick_entry(&module, Stage::Vertex, vertex_entry, "--vertex-entry")?;
    let fs_name = pick_entry(&module, Stage::Fragment, fragment_entry, "--fragment-entry")?;
    let options = compile_options(overrides)?;
    let vs = compile(&module, Some(&vs_name), &options).map_err(|d| d.to_string())?;
    let fs = compile(&module, Some(&fs_name), &options).map_err(|d| d.to_string())?;
    Ok((module, vs, fs))
}

/// The one entry point of `stage` (or the one named `wanted`).
fn pick_entry(
    module: &ShaderModule,
    stage: Stage,
    wanted: Option<&str>,
    flag: &str,
) -> Result<String, String> {
    let attr = if stage == Stage::Vertex {
        "@vertex"
    } else {
        "@fragment"
    };
    let all: Vec<String> = module
        .entry_points()
        .into_iter()
        .filter(|(_, s)| *s == stage)
        .map(|(n, _)| n)
        .collect();
    if let Some(name) = wanted {
        return if all.iter().any(|n| n == name) {
            Ok(name.to_string())
        } else {
            Err(format!(
                "{}: {flag} {name}: no {attr} entry point of that name (found: {})",
                module.file(),
                if all.is_empty() {
                    "none".to_string()
                } else {
                    all.join(", ")
                }
            ))
        };
    }
    match all.len() {
        1 => Ok(all[0].clone()),
        0 => Err(format!(
            "{}: no {attr} entry point to render with",
            module.file()
        )),
        _ => Err(format!(
            "{}: several {attr} entry points ({}); pick one with {flag}",
            module.file(),
            all.join(", ")
        )),
    }
}

fn render_cmd(args: RenderArgs) -> Result<ExitCode, String> {
    if !WIDTHS.contains(&args.warp_size) {
        return Err(format!(
            "--warp-size {}: must be one of {WIDTHS:?}",
            args.warp_size
        ));
    }
    let threads = match args.threads {
        Some(0) => return Err("--threads 0: at least one thread".into()),
        Some(n) => n,
        None => std::thread::available_parallelism().map_or(1, |n| n.get()),
    };
    let heatmap = match args.heatmap.as_slice() {
        [] => None,
        [kind, path] => Some((
            kind.parse::<HeatKind>()
                .map_err(|e| format!("--heatmap {kind}: {e}"))?,
            PathBuf::from(path),
        )),
        _ => return Err("--heatmap takes a kind and a path".into()),
    };
    let mut render_options = RenderOptions {
        warp_size: args.warp_size,
        parallel: threads > 1,
        heat: heatmap.is_some(),
        ..RenderOptions::default()
    };
    args.accuracy.apply(&mut render_options)?;
    let pool = rayon::ThreadPoolBuilder::new()
        .num_threads(threads)
        .build()
        .map_err(|e| format!("--threads {threads}: {e}"))?;
    let is_scene = args
        .input
        .extension()
        .is_some_and(|e| e.eq_ignore_ascii_case("toml"));
    if is_scene {
        pool.install(|| render_scene(&args, render_options, heatmap))
    } else {
        pool.install(|| render_bare(&args, render_options, heatmap))
    }
}

/// The input's file name without its extension.
fn stem(path: &Path) -> String {
    path.file_stem()
        .map(|s| s.to_string_lossy().into_owned())
        .unwrap_or_else(|| "out".into())
}

fn write_heatmap(
    heat: Option<(u32, u32, Vec<PixelHeat>)>,
    heatmap: Option<(HeatKind, PathBuf)>,
) -> Result<(), String> {
    let Some((kind, path)) = heatmap else {
        return Ok(());
    };
    let Some((w, h, heat)) = heat else {
        return Err("--heatmap: no pass with a fragment shader and a colour target".into());
    };
    let (pixels, max) = heatmap::render(&heat, kind);
    let image = image::RgbaImage::from_raw(w, h, pixels).ok_or("heat map size mismatch")?;
    image
        .save_with_format(&path, image::ImageFormat::Png)
        .map_err(|e| format!("cannot write {}: {e}", path.display()))?;
    println!(
        "wrote {} ({kind:?} heat map, maximum {max:.3})",
        path.display()
    );
    Ok(())
}

fn render_bare(
    args: &RenderArgs,
    render_options: RenderOptions,
    heatmap: Option<(HeatKind, PathBuf)>,
) -> Result<ExitCode, String> {
    let (width, height) = parse_size(args.size.as_deref().unwrap_or("256x256"))?;
    args.accuracy.check_bare()?;
    let samples = args.accuracy.samples.unwrap_or(1);
    if !matches!(samples, 1 | 2 | 4 | 8 | 16) {
        return Err(format!("--samples {samples}: one of 1, 2, 4, 8, 16"));
    }
    let (module, vs, fs) = bare_programs(
        &args.input,
        args.vertices,
        args.vertex_entry.as_deref(),
        args.fragment_entry.as_deref(),
        &args.overrides,
    )?;
    let output = args
        .output
        .clone()
        .unwrap_or_else(|| PathBuf::from(format!("{}.png", stem(&args.input))));
    let mut target = ColorAttachment::new(wgpu_types::TextureFormat::Rgba8Unorm, width, height, 1)
        .map_err(|e| e.to_string())?;
    let probe = match probe_spec(args)? {
        Some((path, line, out)) => {
            let sources = [(module.file().to_string(), module.source())];
            let probe = Probe::new(path, line, &sources, [width, height]);
            probe.check(&fs).map_err(|e| e.to_string())?;
            Some((probe, out))
        }
        None => None,
    };
    let hooks = match &probe {
        Some((p, _)) => DrawHooks::with_fragment_runner(p),
        None => DrawHooks::none(),
    };
    let mut report = render::draw_bare_with(
        &vs,
        &fs,
        args.vertices,
        &mut target,
        &render_options,
        &hooks,
    )
    .map_err(|e| e.to_string())?;
    if let Some((probe, out)) = &probe {
        write_probe(probe, out)?;
    }
    target.save_png(&output).map_err(|e| e.to_string())?;
    println!(
        "wrote {} ({width}x{height}, {} vertices)",
        output.display(),
        args.vertices
    );
    write_heatmap(report.heat.take().map(|h| (width, height, h)), heatmap)?;
    if args.stats {
        let _ = vs;
        print!(
            "{}",
            draw_stats_text(&format!("{}/{}", vs.entry, fs.entry), &report)
        );
    }
    Ok(ExitCode::SUCCESS)
}

fn render_scene(
    args: &RenderArgs,
    render: RenderOptions,
    heatmap: Option<(HeatKind, PathBuf)>,
) -> Result<ExitCode, String> {
    for (flag, given) in [
        ("--vertex-entry", args.vertex_entry.is_some()),
        ("--fragment-entry", args.fragment_entry.is_some()),
        ("--override", !args.overrides.is_empty()),
    ] {
        if given {
            return Err(format!(
                "{flag} applies to a bare shader; a scene names its entry points and overrides per draw"
            ));
        }
    }
    let size = match &args.size {
        Some(s) => {
            let (w, h) = parse_size(s)?;
            Some([w, h])
        }
        None => None,
    };
    let options = args.accuracy.scene_options(size, render)?;
    let started = std::time::Instant::now();
    let scene = Scene::load(&args.input, &options).map_err(|e| e.to_string())?;
    let loaded = started.elapsed();
    let probe = match probe_spec(args)? {
        Some((path, line, file)) => Some((scene_probe(&scene, path, line)?, file)),
        None => None,
    };
    let hooks = SceneHooks {
        fragment_runner: probe.as_ref().map(|(p, _)| p as &dyn WarpRunner),
        ..SceneHooks::default()
    };
    let (mut out, _) = scene
        .render_with(&options, &hooks)
        .map_err(|e| e.to_string())?;
    if let Some((probe, file)) = &probe {
        write_probe(probe, file)?;
    }
    let rendered = started.elapsed() - loaded;
    // Where each output goes: one output to a FILE.png, otherwise into a
    // directory (the current one by default) as SCENE-TARGET.png.
    let name = stem(&args.input);
    let single_file = out.outputs.len() == 1
        && args
            .output
            .as_ref()
            .is_none_or(|o| o.extension().is_some_and(|e| e.eq_ignore_ascii_case("png")));
    if let Some(dir) = args.output.as_ref().filter(|_| !single_file) {
        std::fs::create_dir_all(dir)
            .map_err(|e| format!("cannot create {}: {e}", dir.display()))?;
    }
    for target in &out.outputs {
        let path = if single_file {
            args.output
                .clone()
                .unwrap_or_else(|| PathBuf::from(format!("{name}.png")))
        } else {
            args.output
                .clone()
                .unwrap_or_default()
                .join(format!("{name}-{target}.png"))
        };
        let image = &out.targets[target];
        image.save_png(&path).map_err(|e| e.to_string())?;
        let (w, h, format) = match image {
            TargetImage::Color(c) => (c.width(), c.height(), c.format().texture_format()),
            TargetImage::Depth(d) => (d.width(), d.height(), d.format().texture_format()),
        };
        println!(
            "wrote {} (target `{target}`, {w}x{h} {format:?})",
            path.display()
        );
    }
    write_heatmap(out.heat.take(), heatmap)?;
    if args.stats {
        println!(
            "scene {}: loaded (meshes, textures, shaders) in {:.1} ms, rendered in {:.1} ms with {} thread(s), warp size {}",
            args.input.display(),
            loaded.as_secs_f64() * 1e3,
            rendered.as_secs_f64() * 1e3,
            rayon::current_num_threads(),
            render.warp_size
        );
        if let Some(d) = &scene.description {
            println!("  {d}");
        }
        for pass in &out.passes {
            println!("pass `{}`", pass.name);
            for (label, report) in &pass.draws {
                print!("{}", draw_stats_text(label, report));
            }
        }
    }
    Ok(ExitCode::SUCCESS)
}

/// `--probe EXPR@LINE PATH`, parsed.
fn probe_spec(args: &RenderArgs) -> Result<Option<(ProbePath, u32, PathBuf)>, String> {
    match args.probe.as_slice() {
        [] => Ok(None),
        [spec, path] => {
            let (expr, line) = probe::parse_spec(spec).map_err(|e| e.to_string())?;
            Ok(Some((expr, line, PathBuf::from(path))))
        }
        _ => Err("--probe takes EXPR@LINE and a PATH".into()),
    }
}

/// A probe over `scene`: the size of its first output, every fragment
/// shader's source; at least one draw's fragment shader must have the
/// line and the variable.
fn scene_probe(scene: &Scene, path: ProbePath, line: u32) -> Result<Probe, String> {
    let plans = || scene.passes.iter().flatten();
    let sources: Vec<(String, &str)> = plans()
        .filter(|p| p.fragment.is_some())
        .map(|p| {
            (
                p.shader_path.display().to_string(),
                p.shader_source.as_str(),
            )
        })
        .collect();
    let size = scene
        .outputs
        .first()
        .and_then(|o| scene.targets.get(o))
        .map_or([0, 0], |t| t.size);
    let probe = Probe::new(path, line, &sources, size);
    let mut first_error = None;
    for program in plans().filter_map(|p| p.fragment.as_ref()) {
        match probe.check(program) {
            Ok(()) => return Ok(probe),
            Err(e) => {
                first_error.get_or_insert(e);
            }
        }
    }
    Err(
        first_error.map_or("--probe: the scene has no fragment shader".into(), |e| {
            e.to_string()
        }),
    )
}

/// Write a probe's image as PNG.
fn write_probe(probe: &Probe, path: &Path) -> Result<(), String> {
    let [w, h] = probe.size();
    let image =
        image::RgbaImage::from_raw(w, h, probe.rgba8()).ok_or("probe image size mismatch")?;
    image
        .save_with_format(path, image::ImageFormat::Png)
        .map_err(|e| format!("cannot write {}: {e}", path.display()))?;
    println!("wrote {} (probe, {w}x{h})", path.display());
    Ok(())
}

/// What one draw ran and cost, for `--stats`.
fn draw_stats_text(label: &str, r: &DrawReport) -> String {
    let ms = |d: std::time::Duration| d.as_secs_f64() * 1e3;
    let t = &r.times;
    let st = &r.stages;
    let mut out = String::new();
    let mut ran = vec!["vertex"];
    let mut skipped = Vec::new();
    for (on, name) in [
        (st.clipping_planes, "clipping"),
        (st.fragment_shader, "fragment shader"),
        (st.helper_lanes, "helper lanes (derivatives)"),
        (st.early_tests, "early depth/stencil"),
        (st.depth, "depth test"),
        (st.stencil, "stencil test"),
        (st.blending, "blending"),
        (st.multisample, "multisampling"),
        (st.per_sample_shading, "per-sample shading"),
    ] {
        if on {
            ran.push(name)
        } else {
            skipped.push(name)
        }
    }
    let _ = writeln!(out, "  draw {label}");
    let _ = writeln!(
        out,
        "    stages run: {}; skipped: {}",
        ran.join(", "),
        skipped.join(", ")
    );
    let _ = writeln!(
        out,
        "    vertex processing    {:>9.3} ms  {} vertices shaded in {} warps, SIMD efficiency {:.1}%",
        ms(t.vertex),
        r.vertices,
        r.vertex_stats.warps,
        100.0 * r.vertex_stats.simd_efficiency()
    );
    let _ = writeln!(
        out,
        "    primitive assembly   {:>9.3} ms  {} primitives: {} clipped, {} dropped by clipping, {} culled, {} degenerate; {} rasterized",
        ms(t.primitive),
        r.primitives,
        r.clipped,
        r.clip_rejected,
        r.culled,
        r.degenerate,
        r.rasterized
    );
    let _ = writeln!(
        out,
        "    rasterization        {:>9.3} ms  {} quads",
        ms(t.rasterization),
        r.quads
    );
    let _ = writeln!(
        out,
        "    fragment processing  {:>9.3} ms  {} fragments shaded on {} pixels (overdraw {:.2}) in {} warps, {} helper lanes, {} idle quad lanes, {} discarded, SIMD efficiency {:.1}%",
        ms(t.fragment),
        r.fragments,
        r.pixels_shaded,
        r.overdraw(),
        r.fragment_stats.warps,
        r.helper_lanes,
        r.idle_quad_lanes,
        r.discarded,
        100.0 * r.fragment_stats.simd_efficiency()
    );
    let _ = writeln!(
        out,
        "    output merging       {:>9.3} ms  {} samples written, {} depth and {} stencil rejects",
        ms(t.output),
        r.samples_written,
        r.depth_rejected,
        r.stencil_rejected
    );
    let _ = writeln!(
        out,
        "    total                {:>9.3} ms (per-tile stages summed over threads)",
        ms(t.total)
    );
    out
}
