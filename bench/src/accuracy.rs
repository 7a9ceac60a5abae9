//! `wgsim bench accuracy`: what each accuracy knob costs in time and buys
//! in error.
//!
//! One scene is rendered at the highest accuracy wgsim has (exact math, 16
//! sub-pixel bits, 16 samples, perspective-correct interpolation, 16x
//! anisotropic filtering) as the reference. Then each knob is varied alone
//! from the default settings (spec math, 8 bits, 1 sample, perspective,
//! the scene's own filtering): every setting is rendered several times
//! (median time) and its first output compared with the reference as RGBA8:
//! RMSE, largest channel error, PSNR and the fraction of pixels off by more
//! than 1/255. The table is printed and written as CSV and Markdown, with an
//! error-against-time chart (SVG and PNG, drawn with plotters) marking the
//! Pareto front. Where a scene's draws offer several shading techniques
//! (flat, Gouraud, Phong), the technique is one more knob.

use crate::paths::{scenes_dir, workspace_root};
use crate::readme::fill_blocks;
use clap::Args;
use plotters::prelude::*;
use std::fmt::Write as _;
use std::path::{Path, PathBuf};
use std::process::ExitCode;
use std::time::Instant;
use wgsim_runtime::output;
use wgsim_runtime::raster::SubpixelBits;
use wgsim_runtime::render::RenderOptions;
use wgsim_runtime::scene::run::{FilterSetting, ShadingTechnique};
use wgsim_runtime::scene::{Scene, SceneOptions, TargetImage};
use wgsim_vm::precision::Precision;

/// Arguments of `wgsim bench accuracy`.
#[derive(Args)]
pub struct AccuracyBenchArgs {
    /// A scene to measure (repeatable; default: shaders/scenes/textured.toml,
    /// which exercises filtering and interpolation, pbr.toml, whose
    /// lighting exercises the math built-ins, and lit.toml, one sphere lit
    /// flat, Gouraud and Phong).
    #[arg(long)]
    pub scene: Vec<PathBuf>,
    /// Every scene in shaders/scenes, with a summary across them
    /// (accuracy-summary.md).
    #[arg(long, conflicts_with = "scene")]
    pub all: bool,
    /// A quick look (1 run per setting at 96x96): for tests.
    #[arg(long)]
    pub quick: bool,
    /// Render size WxH (default 256x256).
    #[arg(long)]
    pub size: Option<String>,
    /// Runs per setting (median; default 3, at most 1000).
    #[arg(long)]
    pub runs: Option<usize>,
    /// Where to write accuracy-SCENE.csv, .md, .svg and .png.
    #[arg(long, default_value = "bench-accuracy")]
    pub out: PathBuf,
    /// A Markdown file (README.md) whose blocks between
    /// `<!-- accuracy-NAME -->` and `<!-- /accuracy-NAME -->` get the
    /// table of scene NAME (or `summary`) replaced.
    #[arg(long, value_name = "FILE")]
    pub readme: Option<PathBuf>,
}

/// One knob setting: its label and how it changes the default options.
struct Setting {
    knob: &'static str,
    value: String,
    apply: Box<dyn Fn(&mut SceneOptions)>,
}

/// A measured setting.
struct Row {
    knob: &'static str,
    value: String,
    ms: f64,
    rmse: f64,
    max: u8,
    psnr: f64,
    over: f64,
    pareto: bool,
}

/// The knobs to vary on a scene; `shading` only where a draw offers
/// several techniques.
fn settings(shading: bool) -> Vec<Setting> {
    let mut out: Vec<Setting> = Vec::new();
    if shading {
        for t in ShadingTechnique::ALL {
            out.push(Setting {
                knob: "shading",
                value: t.name().into(),
                apply: Box::new(move |o| o.shading = Some(t)),
            });
        }
    }
    for p in [Precision::Exact, Precision::Spec, Precision::Fast] {
        out.push(Setting {
            knob: "precision",
            value: format!("{p:?}").to_lowercase(),
            apply: Box::new(move |o| o.precision = Some(p)),
        });
    }
    for bits in [4, 8, 12, 16] {
        out.push(Setting {
            knob: "subpixel-bits",
            value: bits.to_string(),
            apply: Box::new(move |o| o.subpixel_bits = SubpixelBits::new(bits)),
        });
    }
    for n in [1, 2, 4, 8, 16] {
        out.push(Setting {
            knob: "samples",
            value: n.to_string(),
            apply: Box::new(move |o| o.samples = Some(n)),
        });
    }
    for (name, affine) in [("perspective", false), ("affine", true)] {
        out.push(Setting {
            knob: "interpolation",
            value: name.into(),
            apply: Box::new(move |o| o.affine = Some(affine)),
        });
    }
    for f in [
        FilterSetting::Nearest,
        FilterSetting::Bilinear,
        FilterSetting::Trilinear,
        FilterSetting::Anisotropic(4),
        FilterSetting::Anisotropic(16),
    ] {
        let value = match f {
            FilterSetting::Anisotropic(n) => format!("aniso{n}"),
            other => format!("{other:?}").to_lowercase(),
        };
        out.push(Setting {
            knob: "filter",
            value,
            apply: Box::new(move |o| o.filter = Some(f)),
        });
    }
    for w in [4usize, 32, 64] {
        out.push(Setting {
            knob: "warp-size",
            value: w.to_string(),
            apply: Box::new(move |o| o.render.warp_size = w),
        });
    }
    out
}

/// The reference settings: the highest accuracy of every knob (Phong
/// shading is the scene default, and the most accurate technique).
fn reference(o: &mut SceneOptions) {
    o.precision = Some(Precision::Exact);
    o.subpixel_bits = SubpixelBits::new(16);
    o.samples = Some(16);
    o.affine = Some(false);
    o.filter = Some(FilterSetting::Anisotropic(16));
}

/// The first output of `scene` under `options` as RGBA8, and the median time.
fn render(path: &Path, options: &SceneOptions, runs: usize) -> Result<(Vec<u8>, f64), String> {
    let scene = Scene::load(path, options).map_err(|e| e.to_string())?;
    let mut times = Vec::with_capacity(runs);
    let mut last = None;
    for _ in 0..runs.max(1) {
        let t = Instant::now();
        let out = scene.render(options).map_err(|e| e.to_string())?;
        times.push(t.elapsed().as_secs_f64() * 1e3);
        last = Some(out);
    }
    let out = last.expect("at least one run");
    let name = out.outputs.first().ok_or("the scene writes no target")?;
    let pixels = match &out.targets[name] {
        TargetImage::Color(c) => c.to_rgba8(),
        TargetImage::Depth(d) => d.to_grey8().iter().flat_map(|&g| [g, g, g, 255]).collect(),
    };
    times.sort_by(f64::total_cmp);
    Ok((pixels, times[times.len() / 2]))
}

/// RMSE (in 8-bit steps), largest channel error, PSNR (dB; infinite when
/// equal) and the fraction of pixels off by more than one step.
fn errors(a: &[u8], reference: &[u8]) -> (f64, u8, f64, f64) {
    let mut sum = 0.0f64;
    let mut max = 0u8;
    let mut over = 0usize;
    for (p, q) in a.chunks(4).zip(reference.chunks(4)) {
        let mut worst = 0u8;
        for c in 0..4 {
            let d = p[c].abs_diff(q[c]);
            worst = worst.max(d);
            sum += (d as f64) * (d as f64);
        }
        max = max.max(worst);
        if worst > 1 {
            over += 1;
        }
    }
    let mse = sum / a.len() as f64;
    let psnr = if mse == 0.0 {
        f64::INFINITY
    } else {
        10.0 * (255.0f64 * 255.0 / mse).log10()
    };
    (mse.sqrt(), max, psnr, over as f64 / (a.len() / 4) as f64)
}

/// Mark the rows no other row beats in both time and RMSE.
fn mark_pareto(rows: &mut [Row]) {
    let points: Vec<(f64, f64)> = rows.iter().map(|r| (r.ms, r.rmse)).collect();
    for (i, row) in rows.iter_mut().enumerate() {
        let (t, e) = points[i];
        row.pareto = !points
            .iter()
            .enumerate()
            .any(|(j, &(t2, e2))| j != i && t2 <= t && e2 <= e && (t2 < t || e2 < e));
    }
}

fn markdown(rows: &[Row], scene: &Path, reference_ms: f64) -> String {
    let mut s = String::new();
    let _ = writeln!(
        s,
        "Scene `{}`; reference (exact math, 16 sub-pixel bits, 16 samples, perspective, aniso16): {reference_ms:.1} ms. One knob varied at a time from the defaults.\n",
        scene
            .strip_prefix(workspace_root())
            .unwrap_or(scene)
            .display()
    );
    let _ = writeln!(
        s,
        "| knob | setting | median ms | RMSE | max error | PSNR dB | pixels > 1/255 | Pareto |"
    );
    let _ = writeln!(s, "|---|---|--:|--:|--:|--:|--:|:-:|");
    for r in rows {
        let _ = writeln!(
            s,
            "| {} | {} | {:.1} | {:.4} | {} | {} | {:.2}% | {} |",
            r.knob,
            r.value,
            r.ms,
            r.rmse,
            r.max,
            if r.psnr.is_finite() {
                format!("{:.1}", r.psnr)
            } else {
                "inf".into()
            },
            100.0 * r.over,
            if r.pareto { "*" } else { "" }
        );
    }
    s
}

fn csv(rows: &[Row]) -> String {
    let mut s =
        String::from("knob,setting,median_ms,rmse,max_error,psnr_db,fraction_over,pareto\n");
    for r in rows {
        let _ = writeln!(
            s,
            "{},{},{:.3},{:.5},{},{:.3},{:.6},{}",
            r.knob, r.value, r.ms, r.rmse, r.max, r.psnr, r.over, r.pareto
        );
    }
    s
}

/// The chart's size in pixels.
const CHART_SIZE: (u32, u32) = (800, 480);

/// Text in charts uses DejaVu Sans, embedded, so that PNG charts look the
/// same on every machine (and need no system fonts).
fn register_fonts() -> Result<(), String> {
    static REGISTERED: std::sync::OnceLock<Result<(), String>> = std::sync::OnceLock::new();
    REGISTERED
        .get_or_init(|| {
            plotters::style::register_font("sans-serif", FontStyle::Normal, dejavu::sans::regular())
                .map_err(|_| "the embedded chart font is invalid".to_string())
        })
        .clone()
}

/// An error-against-time scatter plot (RMSE on a log scale, errors below
/// 1e-3 drawn at 1e-3), the Pareto front joined; points that coincide
/// share one label.
fn draw_chart<DB: DrawingBackend>(
    root: DrawingArea<DB, plotters::coord::Shift>,
    rows: &[Row],
    title: &str,
) -> Result<(), DrawingAreaErrorKind<DB::ErrorType>> {
    let floor = 1e-3;
    let tmax = rows.iter().map(|r| r.ms).fold(1e-9, f64::max) * 1.15;
    let emax = rows.iter().map(|r| r.rmse).fold(floor, f64::max) * 3.0;
    root.fill(&WHITE)?;
    let mut chart = ChartBuilder::on(&root)
        .caption(title, ("sans-serif", 16))
        .margin(14)
        .x_label_area_size(40)
        .y_label_area_size(64)
        .build_cartesian_2d(0f64..tmax, (floor..emax).log_scale())?;
    chart
        .configure_mesh()
        .x_desc("median time (ms)")
        .y_desc("RMSE against the reference (8-bit steps)")
        .label_style(("sans-serif", 12))
        .axis_desc_style(("sans-serif", 13))
        .light_line_style(RGBColor(235, 235, 235))
        .draw()?;
    let front_colour = RGBColor(208, 64, 16);
    let other_colour = RGBColor(48, 96, 192);
    let mut front: Vec<&Row> = rows.iter().filter(|r| r.pareto).collect();
    front.sort_by(|a, b| a.ms.total_cmp(&b.ms));
    chart
        .draw_series(LineSeries::new(
            front.iter().map(|r| (r.ms, r.rmse.max(floor))),
            front_colour.stroke_width(2),
        ))?
        .label("Pareto front")
        .legend(move |(x, y)| PathElement::new(vec![(x, y), (x + 18, y)], front_colour));
    chart.draw_series(rows.iter().map(|r| {
        let colour = if r.pareto { front_colour } else { other_colour };
        Circle::new((r.ms, r.rmse.max(floor)), 4, colour.filled())
    }))?;
    // Label each point unless one already labelled lies close by.
    let mut labelled: Vec<(i32, i32)> = Vec::new();
    for r in rows {
        let at = (r.ms, r.rmse.max(floor));
        let (px, py) = chart.backend_coord(&at);
        if labelled
            .iter()
            .any(|&(qx, qy)| (qx - px).abs() < 70 && (qy - py).abs() < 12)
        {
            continue;
        }
        labelled.push((px, py));
        chart.draw_series(std::iter::once(
            EmptyElement::at(at)
                + Text::new(
                    format!("{} {}", r.knob, r.value),
                    (6, -14),
                    ("sans-serif", 11),
                ),
        ))?;
    }
    chart
        .configure_series_labels()
        .position(SeriesLabelPosition::UpperRight)
        .label_font(("sans-serif", 12))
        .background_style(WHITE.mix(0.8))
        .border_style(BLACK)
        .draw()?;
    root.present()?;
    Ok(())
}

/// The chart as SVG text.
fn svg(rows: &[Row], title: &str) -> Result<String, String> {
    register_fonts()?;
    let mut text = String::new();
    {
        let root = SVGBackend::with_string(&mut text, CHART_SIZE).into_drawing_area();
        draw_chart(root, rows, title).map_err(|e| format!("cannot draw the chart: {e}"))?;
    }
    Ok(text)
}

/// The chart as a PNG file's bytes.
fn png(rows: &[Row], title: &str) -> Result<Vec<u8>, String> {
    register_fonts()?;
    let (w, h) = CHART_SIZE;
    let mut rgb = vec![0u8; (w * h * 3) as usize];
    {
        let root = BitMapBackend::with_buffer(&mut rgb, CHART_SIZE).into_drawing_area();
        draw_chart(root, rows, title).map_err(|e| format!("cannot draw the chart: {e}"))?;
    }
    let image = image::RgbImage::from_raw(w, h, rgb).ok_or("chart buffer of the wrong size")?;
    let mut bytes = Vec::new();
    image
        .write_to(
            &mut std::io::Cursor::new(&mut bytes),
            image::ImageFormat::Png,
        )
        .map_err(|e| format!("cannot encode the chart: {e}"))?;
    Ok(bytes)
}

/// Run `wgsim bench accuracy`.
pub fn run(args: AccuracyBenchArgs) -> Result<ExitCode, String> {
    let dir = scenes_dir();
    let scenes = if args.all {
        let mut all: Vec<PathBuf> = std::fs::read_dir(&dir)
            .map_err(|e| format!("cannot read {}: {e}", dir.display()))?
            .filter_map(|e| e.ok().map(|e| e.path()))
            .filter(|p| p.extension().is_some_and(|e| e == "toml"))
            .collect();
        all.sort();
        all
    } else if args.scene.is_empty() {
        vec![
            dir.join("textured.toml"),
            dir.join("pbr.toml"),
            dir.join("lit.toml"),
        ]
    } else {
        args.scene.clone()
    };
    let size = match &args.size {
        Some(s) => {
            let (w, h) = s
                .split_once(['x', 'X'])
                .and_then(|(w, h)| Some((w.parse::<u32>().ok()?, h.parse::<u32>().ok()?)))
                .filter(|&(w, h)| (1..=4096).contains(&w) && (1..=4096).contains(&h))
                .ok_or_else(|| format!("--size {s}: expected WxH"))?;
            [w, h]
        }
        None if args.quick => [96, 96],
        None => [256, 256],
    };
    let runs = args.runs.unwrap_or(if args.quick { 1 } else { 3 });
    if runs == 0 || runs > MAX_RUNS {
        return Err(format!("--runs {runs}: between 1 and {MAX_RUNS}"));
    }
    // Read before measuring, so that a bad README fails first.
    let readme_text = match &args.readme {
        Some(readme) => Some(
            std::fs::read_to_string(readme)
                .map_err(|e| format!("--readme {}: cannot read it: {e}", readme.display()))?,
        ),
        None => None,
    };
    let mut summary = Vec::new();
    // Tables by name, for --readme.
    let mut tables: Vec<(String, String)> = Vec::new();
    // Every file, written together once every scene is measured: a
    // failure leaves no directory and no file behind.
    let mut files: Vec<(String, Vec<u8>)> = Vec::new();
    for scene in &scenes {
        let rows_and_ref = measure(scene, size, runs)?;
        let (rows, reference_ms) = rows_and_ref;
        let md = markdown(&rows, scene, reference_ms);
        print!("{md}");
        let stem = scene
            .file_stem()
            .map(|s| s.to_string_lossy().into_owned())
            .unwrap_or_else(|| "scene".into());
        let title = format!("{stem}: error against time, one knob at a time");
        files.extend([
            (format!("accuracy-{stem}.md"), md.clone().into_bytes()),
            (format!("accuracy-{stem}.csv"), csv(&rows).into_bytes()),
            (
                format!("accuracy-{stem}.svg"),
                svg(&rows, &title)?.into_bytes(),
            ),
            (format!("accuracy-{stem}.png"), png(&rows, &title)?),
        ]);
        tables.push((stem.clone(), md));
        summary.push((stem, rows));
    }
    if scenes.len() > 1 {
        let md = summary_markdown(&summary, size);
        print!("{md}");
        files.push(("accuracy-summary.md".into(), md.clone().into_bytes()));
        tables.push(("summary".into(), md));
    }
    std::fs::create_dir_all(&args.out)
        .map_err(|e| format!("cannot create {}: {e}", args.out.display()))?;
    let mut batch = output::Batch::new();
    for (name, bytes) in &files {
        batch.write_file(&output::path_in(&args.out, name)?, bytes)?;
    }
    let mut readme_note = None;
    if let (Some(readme), Some(text)) = (&args.readme, readme_text) {
        let (text, replaced) = fill_blocks(&text, &tables);
        batch.write_file(readme, text.as_bytes())?;
        readme_note = Some(format!(
            "updated {} ({})",
            readme.display(),
            if replaced.is_empty() {
                "no accuracy blocks found".to_string()
            } else {
                replaced.join(", ")
            }
        ));
    }
    batch.commit()?;
    for (name, _) in &files {
        println!("wrote {}", args.out.join(name).display());
    }
    if let Some(note) = readme_note {
        println!("{note}");
    }
    Ok(ExitCode::SUCCESS)
}

/// The most `--runs`.
const MAX_RUNS: usize = 1000;

/// Every knob of every scene in one table: per knob, its least and most
/// accurate settings with their time relative to the default settings and
/// their RMSE against the scene's reference.
fn summary_markdown(scenes: &[(String, Vec<Row>)], size: [u32; 2]) -> String {
    let knobs: Vec<&str> = {
        let mut k: Vec<&str> = Vec::new();
        for (_, rows) in scenes {
            for r in rows {
                if !k.contains(&r.knob) {
                    k.push(r.knob);
                }
            }
        }
        k
    };
    let mut s = String::new();
    let _ = writeln!(
        s,
        "Every shipped scene at {}x{}, one thread: the default settings' median time and RMSE against the highest-accuracy reference, then per knob its least and most accurate settings (by RMSE), each with its time relative to the defaults (x) and its RMSE; a knob whose settings all give the same image shows only their range of times.\n",
        size[0], size[1]
    );
    let _ = write!(s, "| scene | default ms | default RMSE |");
    for k in &knobs {
        let _ = write!(s, " {k} |");
    }
    let _ = write!(s, "\n|---|--:|--:|");
    for _ in &knobs {
        let _ = write!(s, "---|");
    }
    s.push('\n');
    for (stem, rows) in scenes {
        // The default settings: spec precision is the default of every knob.
        let Some(base) = rows
            .iter()
            .find(|r| r.knob == "precision" && r.value == "spec")
        else {
            continue;
        };
        let _ = write!(s, "| {stem} | {:.1} | {:.3} |", base.ms, base.rmse);
        for k in &knobs {
            let of: Vec<&Row> = rows.iter().filter(|r| r.knob == *k).collect();
            if of.is_empty() {
                let _ = write!(s, " - |");
                continue;
            }
            let (lo, hi) = of.iter().fold((f64::INFINITY, 0.0f64), |(lo, hi), r| {
                (lo.min(r.ms / base.ms), hi.max(r.ms / base.ms))
            });
            // From the least accurate setting to the most accurate.
            let worst = of
                .iter()
                .copied()
                .fold(of[0], |w, r| if r.rmse > w.rmse { r } else { w });
            let best = of
                .iter()
                .copied()
                .fold(of[0], |b, r| if r.rmse < b.rmse { r } else { b });
            if worst.rmse == best.rmse {
                let _ = write!(s, " no effect (x{lo:.2}..x{hi:.2}) |");
                continue;
            }
            let _ = write!(
                s,
                " {} x{:.2} {:.3} → {} x{:.2} {:.3} |",
                worst.value,
                worst.ms / base.ms,
                worst.rmse,
                best.value,
                best.ms / base.ms,
                best.rmse
            );
        }
        s.push('\n');
    }
    s
}

/// Whether a draw of the scene at `path` offers shading techniques.
fn offers_techniques(path: &Path) -> Result<bool, String> {
    let text = std::fs::read_to_string(path)
        .map_err(|e| format!("cannot read {}: {e}", path.display()))?;
    let desc = wgsim_runtime::scene::file::parse(&text)
        .map_err(|e| format!("{}: {}", path.display(), e.message()))?;
    Ok(desc
        .passes
        .iter()
        .any(|p| p.draws.iter().any(|d| !d.techniques.is_empty())))
}

/// Every setting of every knob on `scene`, and the reference's time.
fn measure(scene: &Path, size: [u32; 2], runs: usize) -> Result<(Vec<Row>, f64), String> {
    let base = SceneOptions {
        size: Some(size),
        render: RenderOptions {
            parallel: false,
            ..RenderOptions::default()
        },
        ..SceneOptions::default()
    };
    let mut ref_options = base.clone();
    reference(&mut ref_options);
    let (reference_pixels, reference_ms) = render(scene, &ref_options, runs)?;
    let mut rows = Vec::new();
    for s in settings(offers_techniques(scene)?) {
        let mut o = base.clone();
        (s.apply)(&mut o);
        let (pixels, ms) = render(scene, &o, runs)?;
        let (rmse, max, psnr, over) = errors(&pixels, &reference_pixels);
        rows.push(Row {
            knob: s.knob,
            value: s.value,
            ms,
            rmse,
            max,
            psnr,
            over,
            pareto: false,
        });
    }
    mark_pareto(&mut rows);
    Ok((rows, reference_ms))
}

#[cfg(test)]
mod tests {
    use super::*;

    fn row(ms: f64, rmse: f64) -> Row {
        Row {
            knob: "k",
            value: String::new(),
            ms,
            rmse,
            max: 0,
            psnr: 0.0,
            over: 0.0,
            pareto: false,
        }
    }

    #[test]
    fn errors_of_known_images() {
        let a = [10, 20, 30, 255, 0, 0, 0, 255];
        assert_eq!(errors(&a, &a), (0.0, 0, f64::INFINITY, 0.0));
        let b = [12, 20, 30, 255, 0, 0, 0, 255];
        let (rmse, max, psnr, over) = errors(&b, &a);
        // One channel of eight off by 2: MSE 4/8.
        assert!((rmse - 0.5f64.sqrt()).abs() < 1e-12);
        assert_eq!((max, over), (2, 0.5));
        assert!((psnr - 10.0 * (255.0f64 * 255.0 / 0.5).log10()).abs() < 1e-9);
    }

    #[test]
    fn the_pareto_front_keeps_the_undominated() {
        let mut rows = vec![row(1.0, 5.0), row(2.0, 1.0), row(3.0, 2.0), row(1.0, 5.0)];
        mark_pareto(&mut rows);
        let front: Vec<bool> = rows.iter().map(|r| r.pareto).collect();
        assert_eq!(front, [true, true, false, true]);
        let s = svg(&rows, "title").unwrap();
        assert!(s.starts_with("<svg") && s.contains("<polyline") && s.contains("Pareto front"));
        let p = png(&rows, "title").unwrap();
        let image = image::load_from_memory(&p).unwrap().to_rgb8();
        assert_eq!(image.dimensions(), CHART_SIZE);
        // The front's colour is drawn somewhere, and text (dark pixels) too.
        assert!(image.pixels().any(|p| p.0 == [208, 64, 16]));
        assert!(image.pixels().any(|p| p.0.iter().all(|&c| c < 60)));
        assert_eq!(csv(&rows).lines().count(), 5);
    }

    #[test]
    fn the_summary_names_each_knobs_least_and_most_accurate_settings() {
        let r = |knob: &'static str, value: &str, ms: f64, rmse: f64| Row {
            knob,
            value: value.into(),
            ..row(ms, rmse)
        };
        let rows = vec![
            r("precision", "exact", 12.0, 1.0),
            r("precision", "spec", 10.0, 1.0),
            r("samples", "1", 10.0, 4.0),
            r("samples", "4", 25.0, 0.5),
        ];
        let md = summary_markdown(&[("s".into(), rows)], [8, 8]);
        let line = md.lines().find(|l| l.starts_with("| s |")).unwrap();
        assert!(line.contains("| 10.0 | 1.000 |"), "{line}");
        assert!(line.contains("no effect (x1.00..x1.20)"), "{line}");
        assert!(line.contains("1 x1.00 4.000 → 4 x2.50 0.500"), "{line}");
    }
}
