//! `wgsim render`: draw a scene (`.toml`) or a bare shader's @vertex and
//! @fragment entry points into PNGs, with per-draw statistics, heat maps
//! and visual probes of a variable at a source line on request.

use clap::Args;
use image::ExtendedColorType;
use std::fmt::Write as _;
use std::path::{Path, PathBuf};
use std::process::ExitCode;
use wgsim_args::shader::bare_programs;
use wgsim_args::{parse_size, AccuracyArgs, LimitArgs};
use wgsim_runtime::check::{BoundsReport, Checks, PassChecks, RaceReport};
use wgsim_runtime::debug::expr::Path as ProbePath;
use wgsim_runtime::debug::probe::{self, Probe};
use wgsim_runtime::output;
use wgsim_runtime::render::attachment::ColorAttachment;
use wgsim_runtime::render::capture::{DrawHooks, WarpRunner};
use wgsim_runtime::render::fragment_processing::PixelHeat;
use wgsim_runtime::render::heatmap::{self, HeatKind};
use wgsim_runtime::render::{self, DrawReport, RenderOptions};
use wgsim_runtime::scene::run::SceneHooks;
use wgsim_runtime::scene::{Scene, TargetImage};
use wgsim_vm::exec::WIDTHS;

#[derive(Args)]
#[command(
    after_help = "Scene files: every key, with an example each, is in docs/scenes.md; \
                  the shipped scenes are in shaders/scenes/."
)]
pub(crate) struct RenderArgs {
    /// A scene file (.toml), or a WGSL file with one @vertex and one
    /// @fragment entry point and no bindings.
    pub(crate) input: PathBuf,
    /// Target size in pixels (default: the scene's, or 256x256 for a shader).
    #[arg(long, value_name = "WxH")]
    pub(crate) size: Option<String>,
    /// Vertices to draw for a bare shader (triangle-list).
    #[arg(long, default_value_t = 3)]
    pub(crate) vertices: u32,
    /// Where to write: a PNG file, or a directory for a scene's targets
    /// (default: the input's name with .png, here).
    #[arg(short, long, value_name = "FILE|DIR")]
    pub(crate) output: Option<PathBuf>,
    /// Lanes per warp: 1, 2, 4, 8, 16, 32 or 64.
    #[arg(long, default_value_t = 32)]
    pub(crate) warp_size: usize,
    /// Threads shading tiles (the image is the same for every count;
    /// default: one per core).
    #[arg(long)]
    pub(crate) threads: Option<usize>,
    /// The vertex entry point of a bare shader (needed when it has several).
    #[arg(long, value_name = "NAME")]
    pub(crate) vertex_entry: Option<String>,
    /// The fragment entry point of a bare shader (needed when it has several).
    #[arg(long, value_name = "NAME")]
    pub(crate) fragment_entry: Option<String>,
    /// Pipeline-overridable constant of a bare shader: NAME=VALUE (repeatable).
    #[arg(long = "override", value_name = "NAME=VALUE")]
    pub(crate) overrides: Vec<String>,
    /// Print, per pass and draw, which stages ran, their time and counts.
    #[arg(long)]
    pub(crate) stats: bool,
    /// Write a heat map of the last pass's first target: fragment shader
    /// invocations per pixel (overdraw), its warps' SIMD efficiency, or
    /// instructions executed (cost).
    #[arg(long, num_args = 2, value_names = ["overdraw|simd|cost", "PATH"])]
    pub(crate) heatmap: Vec<String>,
    #[command(flatten)]
    pub(crate) accuracy: AccuracyArgs,
    #[command(flatten)]
    pub(crate) limits: LimitArgs,
    /// Visual debugging: write a PNG of the value of EXPR (a variable
    /// path: `n`, `n.z`, `color.rgb`) at source line LINE of the fragment
    /// shader, for every fragment: a scalar as grey, vec2/3/4 as RG/RGB/
    /// RGBA, clamped to [0, 1]; pixels no fragment reached the line with
    /// are transparent black.
    #[arg(long, num_args = 2, value_names = ["EXPR@LINE", "PATH"])]
    pub(crate) probe: Vec<String>,
    /// Check each pass as it renders (the images are unchanged): `races`
    /// reports storage-buffer accesses of different vertex or fragment
    /// invocations that nothing orders, `bounds` every index past the end
    /// that robust access clamped or discarded (comma-separated, on
    /// stderr). Tiles are then shaded on one thread.
    #[arg(long = "check", value_name = "races,bounds")]
    pub(crate) checks: Vec<String>,
    /// Render a scene's passes N times: per-frame buffer fields
    /// (`{ frame = "index" }`, `{ frame = "time" }`) advance and the
    /// scene's `swap` pairs trade places between frames; the last frame
    /// is written.
    /// (default: the scene's `frames`, or 1)
    #[arg(long, value_name = "N")]
    pub(crate) frames: Option<u32>,
    /// With --frames: write every frame, as SCENE-TARGET-fK.png.
    #[arg(long)]
    pub(crate) every: bool,
}

/// Run `wgsim render`.
pub(crate) fn render_cmd(args: RenderArgs) -> Result<ExitCode, String> {
    if !WIDTHS.contains(&args.warp_size) {
        return Err(format!(
            "--warp-size {}: must be one of {WIDTHS:?}",
            args.warp_size
        ));
    }
    let checks = Checks::parse(&args.checks)?;
    if args.frames == Some(0) {
        return Err("--frames 0: at least one frame".into());
    }
    if checks.any() && !args.probe.is_empty() {
        return Err("--check and --probe: one at a time (a probe runs the fragment warps its own way, unchecked)".into());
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
    let stop = crate::interrupt::stop();
    let mut render_options = RenderOptions {
        warp_size: args.warp_size,
        parallel: threads > 1,
        heat: heatmap.is_some(),
        budget: args.limits.max_steps,
        stop: Some(stop.clone()),
        progress: Some(std::sync::Arc::new(wgsim_runtime::progress::Progress::new())),
        ..RenderOptions::default()
    };
    // Checked before anything runs; started where rendering starts.
    args.limits.time_limit()?;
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
        pool.install(|| render_scene(&args, render_options, heatmap, checks))
    } else {
        pool.install(|| render_bare(&args, render_options, heatmap, checks))
    }
}

/// The stop request `render_cmd` put in the options.
fn stop_of(options: &RenderOptions) -> std::sync::Arc<wgsim_vm::exec::Stop> {
    options.stop.clone().unwrap_or_default()
}

/// A progress bar over the tiles `options` count.
fn bar_of(options: &RenderOptions) -> Option<wgsim_args::progress_bar::Bar> {
    let progress = options.progress.as_ref()?;
    Some(wgsim_args::progress_bar::Bar::follow(progress, "tiles"))
}

/// The input's file name without its extension.
fn stem(path: &Path) -> String {
    path.file_stem()
        .map(|s| s.to_string_lossy().into_owned())
        .unwrap_or_else(|| "out".into())
}

fn write_heatmap(
    outputs: &mut Outputs,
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
    outputs
        .batch
        .write_png(&path, w, h, ExtendedColorType::Rgba8, &pixels)?;
    outputs.note(&path, format_args!("{kind:?} heat map, maximum {max:.3}"));
    Ok(())
}

fn render_bare(
    args: &RenderArgs,
    render_options: RenderOptions,
    heatmap: Option<(HeatKind, PathBuf)>,
    checks: Checks,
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
        (args.vertex_entry.as_deref(), args.fragment_entry.as_deref()),
        &args.overrides,
        checks.bounds,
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
    let pass_checks = PassChecks::new(checks).map(std::sync::Mutex::new);
    let hooks = match &probe {
        Some((p, _)) => DrawHooks::with_fragment_runner(p),
        None => DrawHooks::none(),
    }
    .checked(pass_checks.as_ref());
    let watchdog = args.limits.watch(&stop_of(&render_options))?;
    let bar = bar_of(&render_options);
    let mut report = render::draw_bare_with(
        &vs,
        &fs,
        args.vertices,
        &mut target,
        &render_options,
        &hooks,
    )
    .map_err(|e| e.to_string())?;
    drop((bar, watchdog));
    let mut outputs = Outputs::default();
    if let Some((probe, out)) = &probe {
        write_probe(&mut outputs, probe, out)?;
    }
    target
        .stage_png(&mut outputs.batch, &output)
        .map_err(|e| e.to_string())?;
    outputs.note(
        &output,
        format_args!("{width}x{height}, {} vertices", args.vertices),
    );
    write_heatmap(
        &mut outputs,
        report.heat.take().map(|h| (width, height, h)),
        heatmap,
    )?;
    outputs.commit()?;
    if let Some(c) = pass_checks {
        let (races, bounds) = c.into_inner().unwrap_or_else(|e| e.into_inner()).finish();
        eprint!("{}", check_text(None, races.as_ref(), bounds.as_ref()));
    }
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
    checks: Checks,
) -> Result<ExitCode, String> {
    let mut options = args.accuracy.scene_file_options(
        &[
            ("--vertex-entry", args.vertex_entry.is_some()),
            ("--fragment-entry", args.fragment_entry.is_some()),
            ("--override", !args.overrides.is_empty()),
        ],
        args.size.as_deref(),
        render,
    )?;
    options.checks = checks;
    options.frames = args.frames.unwrap_or(0);
    let started = std::time::Instant::now();
    let watchdog = args.limits.watch(&stop_of(&options.render))?;
    let bar = bar_of(&options.render);
    let scene = Scene::load(&args.input, &options).map_err(|e| e.to_string())?;
    let loaded = started.elapsed();
    let probe = match probe_spec(args)? {
        Some((path, line, file)) => Some((scene_probe(&scene, path, line)?, file)),
        None => None,
    };
    let name = stem(&args.input);
    let frame_count = scene.frames(&options);
    if args.every && frame_count < 2 {
        return Err("--every writes each of several frames: give --frames N with N > 1".into());
    }
    if args.every
        && args.output.as_ref().is_some_and(|o| {
            o.extension().is_some_and(|e| e.eq_ignore_ascii_case("png")) || output::is_device(o)
        })
    {
        return Err("--every writes a file per frame: -o names a directory".into());
    }
    if let Some(dir) = args.output.as_ref().filter(|_| args.every) {
        std::fs::create_dir_all(dir)
            .map_err(|e| format!("cannot create {}: {e}", dir.display()))?;
    }
    // With --every: each frame's outputs, staged as they are rendered.
    let frames = std::cell::RefCell::new(Outputs::default());
    let digits = (frame_count - 1).to_string().len();
    let stage_frame = |frame: u32, images: &std::collections::BTreeMap<String, TargetImage>| {
        let mut staged = frames.borrow_mut();
        for target in &scene.outputs {
            let dir = args.output.clone().unwrap_or_default();
            let file = format!("{name}-{target}-f{frame:0digits$}.png");
            let path = output::path_in(&dir, &file).map_err(|e| {
                wgsim_runtime::error::RuntimeError::Render {
                    message: e.to_string(),
                }
            })?;
            images[target].stage_png(&mut staged.batch, &path)?;
            staged.note(&path, format_args!("target `{target}`, frame {frame}"));
        }
        Ok(())
    };
    let hooks = SceneHooks {
        fragment_runner: probe.as_ref().map(|(p, _)| p as &dyn WarpRunner),
        on_frame: args.every.then_some(&stage_frame as _),
        ..SceneHooks::default()
    };
    let (mut out, _) = scene
        .render_with(&options, &hooks)
        .map_err(|e| e.to_string())?;
    drop((bar, watchdog));
    let mut outputs = Outputs::default();
    if args.every {
        outputs = frames.into_inner();
    }
    if let Some((probe, file)) = &probe {
        write_probe(&mut outputs, probe, file)?;
    }
    let rendered = started.elapsed() - loaded;
    if out.outputs.is_empty() {
        eprintln!(
            "the scene draws no target (its passes compute and copy): `wgsim compute {}` prints its buffers",
            args.input.display()
        );
    }
    // Where each output goes: one output to a FILE.png, otherwise into a
    // directory (the current one by default) as SCENE-TARGET.png.
    // A device (`-o /dev/null`, `-o /dev/stdout`) takes one output too.
    let single_file = out.outputs.len() == 1
        && args.output.as_ref().is_none_or(|o| {
            o.extension().is_some_and(|e| e.eq_ignore_ascii_case("png")) || output::is_device(o)
        });
    if let Some(dir) = args.output.as_ref().filter(|_| !single_file) {
        std::fs::create_dir_all(dir)
            .map_err(|e| format!("cannot create {}: {e}", dir.display()))?;
    }
    // With --every, the last frame's outputs were staged with the others.
    let last = if args.every {
        &[][..]
    } else {
        &out.outputs[..]
    };
    for target in last {
        let path = if single_file {
            args.output
                .clone()
                .unwrap_or_else(|| PathBuf::from(format!("{name}.png")))
        } else {
            // Scene loading already checked the target's name.
            let dir = args.output.clone().unwrap_or_default();
            output::path_in(&dir, &format!("{name}-{target}.png"))?
        };
        let image = &out.targets[target];
        image
            .stage_png(&mut outputs.batch, &path)
            .map_err(|e| e.to_string())?;
        let (w, h, format) = match image {
            TargetImage::Color(c) => (c.width(), c.height(), c.format().texture_format()),
            TargetImage::Depth(d) => (d.width(), d.height(), d.format().texture_format()),
        };
        outputs.note(&path, format_args!("target `{target}`, {w}x{h} {format:?}"));
    }
    write_heatmap(&mut outputs, out.heat.take(), heatmap)?;
    outputs.commit()?;
    for pass in &out.passes {
        let (races, bounds) = (pass.races.as_ref(), pass.bounds.as_ref());
        eprint!("{}", check_text(Some(&pass.name), races, bounds));
    }
    if args.stats {
        println!(
            "scene {}: loaded (meshes, textures, shaders) in {:.1} ms, rendered in {:.1} ms with {} thread(s), warp size {}",
            args.input.display(),
            loaded.as_secs_f64() * 1e3,
            rendered.as_secs_f64() * 1e3,
            rayon::current_num_threads(),
            options.render.warp_size
        );
        if let Some(d) = &scene.description {
            println!("  {d}");
        }
        for pass in &out.passes {
            match &pass.dispatch {
                Some((label, groups, report)) => {
                    println!("pass `{}` (compute)", pass.name);
                    match groups {
                        Some([x, y, z]) => println!(
                            "  dispatch {label}: {x}x{y}x{z} workgroups, {} invocations, {} instructions issued, in {:.3} ms",
                            report.invocations,
                            report.stats.issued,
                            report.elapsed.as_secs_f64() * 1e3
                        ),
                        None => println!(
                            "  dispatch {label}: skipped (indirect workgroup counts beyond WebGPU's maxComputeWorkgroupsPerDimension)"
                        ),
                    }
                }
                None => println!("pass `{}`", pass.name),
            }
            for (label, report) in &pass.draws {
                print!("{}", draw_stats_text(label, report));
            }
        }
    }
    Ok(ExitCode::SUCCESS)
}

/// What a pass's checks found, as `--check` prints it (nothing for a
/// check not made); `pass` names the pass of a scene.
fn check_text(
    pass: Option<&str>,
    races: Option<&RaceReport>,
    bounds: Option<&BoundsReport>,
) -> String {
    let mut out = String::new();
    let prefix = pass.map_or_else(String::new, |p| format!("pass `{p}`: "));
    if let Some(r) = races {
        match r.races.len() {
            0 => writeln!(out, "{prefix}race check: no data races").unwrap(),
            _ => {
                if pass.is_some() {
                    writeln!(out, "{prefix}race check:").unwrap();
                }
                out.push_str(&r.to_text());
            }
        }
    }
    if let Some(b) = bounds {
        match b.violations.len() {
            0 => writeln!(out, "{prefix}bounds check: no index out of bounds").unwrap(),
            _ => {
                if pass.is_some() {
                    writeln!(out, "{prefix}bounds check:").unwrap();
                }
                out.push_str(&b.to_text());
            }
        }
    }
    out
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

/// Stage a probe's image as PNG.
fn write_probe(outputs: &mut Outputs, probe: &Probe, path: &Path) -> Result<(), String> {
    let [w, h] = probe.size();
    outputs
        .batch
        .write_png(path, w, h, ExtendedColorType::Rgba8, &probe.rgba8())?;
    outputs.note(path, format_args!("probe, {w}x{h}"));
    Ok(())
}

/// What one draw ran and cost, for `--stats`.
fn draw_stats_text(label: &str, r: &DrawReport) -> String {
    if let Some(why) = &r.skipped {
        return format!("  draw {label}: skipped: {why}\n");
    }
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

/// The files of one render, written together at the end or not at all
/// (see `wgsim_runtime::output::Batch`): a failure leaves every earlier
/// output as it was.
#[derive(Default)]
struct Outputs {
    batch: output::Batch,
    /// What each output is, for the "wrote" lines printed once written.
    notes: Vec<(PathBuf, String)>,
}

impl Outputs {
    fn note(&mut self, path: &Path, detail: std::fmt::Arguments) {
        self.notes.push((path.to_path_buf(), detail.to_string()));
    }

    /// Write every output, then say so: on stdout, except for a device
    /// (`-o /dev/stdout`), whose bytes must not be followed by the message.
    fn commit(self) -> Result<(), String> {
        if crate::interrupt::interrupted() {
            return Err("interrupted: no output written".into());
        }
        self.batch.commit()?;
        for (path, detail) in self.notes {
            if output::is_device(&path) {
                eprintln!("wrote {} ({detail})", path.display());
            } else {
                println!("wrote {} ({detail})", path.display());
            }
        }
        Ok(())
    }
}
