//! `wgsim bench render`: what each render pipeline effect costs, and how
//! long the shipped scenes take to draw.
//!
//! Two tables come out of one run:
//!
//! - **Effect costs**: the synthetic scenes of `shaders/bench/` draw the
//!   same quad with the same fragment arithmetic; `minimal` runs none of
//!   the optional stages of the pipeline (no depth, no blending, one
//!   sample, no helper lanes, no discard, no texture) and every other
//!   scene turns on one effect (`all`: every one). Each row gives the
//!   median time and its ratio to `minimal`'s median at the same size and
//!   thread count, with the optional stages the draw ran
//!   ([`StagesRun`], as `wgsim render --stats` prints them). The run
//!   fails if `minimal` ran any optional stage, since its ratios would
//!   then not measure single effects.
//! - **Shipped scenes**: the median time of every `shaders/scenes/*.toml`
//!   at each size and thread count.
//!
//! **Method.** Per size, every selected scene is loaded once (meshes,
//! textures, shaders: not timed); per thread count, a rayon pool of that
//! many threads runs the draws ([`RenderOptions::parallel`] when more than
//! one), every scene is rendered once to warm up (and to read which stages
//! ran), then all of them are rendered `runs` times round-robin, so that a
//! drift of the machine (another process, the clock) hits every scene
//! alike and ratios compare renders made side by side. Only
//! [`Scene::render`] is timed: every pass, attachment clears and MSAA
//! resolves included, PNG writing excluded.

use crate::paths::{bench_dir, scenes_dir};
use clap::Args;
use std::fmt::Write as _;
use std::path::{Path, PathBuf};
use std::process::ExitCode;
use std::time::Instant;
use wgsim_runtime::render::{RenderOptions, StagesRun};
use wgsim_runtime::scene::{Scene, SceneOptions, SceneOutput};

/// Arguments of `wgsim bench render`.
#[derive(Args)]
pub struct RenderBenchArgs {
    /// A quick look: 3 runs per scene at 256x256 on one thread (unless
    /// --sizes or --threads say otherwise).
    #[arg(long)]
    pub quick: bool,
    /// Thread counts to measure, comma-separated (default: 1,2; with
    /// --quick: 1).
    #[arg(long, value_name = "N[,N...]")]
    pub threads: Option<String>,
    /// Target sizes to measure, comma-separated (default:
    /// 512x512,1920x1080; with --quick: 256x256).
    #[arg(long, value_name = "WxH[,WxH...]")]
    pub sizes: Option<String>,
    /// Print one JSON object with every measurement instead of the tables.
    #[arg(long)]
    pub json: bool,
    /// Scenes to time: names of synthetic (shaders/bench/) or shipped
    /// (shaders/scenes/) scenes, or paths of scene files (default: all of
    /// both; `minimal` is always timed with a synthetic scene).
    pub scenes: Vec<String>,
}

/// Runs per scene and configuration.
pub const RUNS: usize = 5;
/// Runs per scene and configuration with `--quick`.
pub const QUICK_RUNS: usize = 3;
/// The baseline of the effect table.
pub const BASELINE: &str = "minimal";
/// The synthetic scenes in the order of the effect table.
pub const SYNTHETIC: [&str; 8] = [
    "minimal",
    "depth",
    "blend",
    "msaa4",
    "derivatives",
    "discard",
    "texture",
    "all",
];
/// The largest target side (WebGPU's default `maxTextureDimension2D`).
const MAX_SIDE: u32 = 8192;
/// The most threads `--threads` accepts.
const MAX_THREADS: usize = 256;

/// Which table a scene's measurements go to.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Table {
    /// A synthetic scene: effect costs, with a ratio to [`BASELINE`].
    Effects,
    /// Any other scene: median times.
    Scenes,
}

/// A scene to time.
#[derive(Clone, Debug, PartialEq)]
pub struct Entry {
    /// The file stem (`minimal`, `pbr`).
    pub name: String,
    pub path: PathBuf,
    pub table: Table,
}

/// The medians of one scene at one size and thread count.
#[derive(Clone, Debug)]
pub struct Measurement {
    pub scene: String,
    pub table: Table,
    /// `[width, height]` of the targets without a size of their own.
    pub size: [u32; 2],
    pub threads: usize,
    /// Every timed run, in milliseconds, in the order they ran.
    pub runs_ms: Vec<f64>,
    pub median_ms: f64,
    /// The stages any draw of the scene ran.
    pub stages: StagesRun,
}

/// Run `wgsim bench render`.
pub fn run(args: RenderBenchArgs) -> Result<ExitCode, String> {
    let sizes = parse_sizes(args.sizes.as_deref().unwrap_or(if args.quick {
        "256x256"
    } else {
        "512x512,1920x1080"
    }))?;
    let threads =
        parse_threads(
            args.threads
                .as_deref()
                .unwrap_or(if args.quick { "1" } else { "1,2" }),
        )?;
    let runs = if args.quick { QUICK_RUNS } else { RUNS };
    let entries = select(&args.scenes)?;
    let measurements = measure(&entries, &sizes, &threads, runs)?;
    let baseline = baseline_check(&measurements)?;
    let out = if args.json {
        format!(
            "{}\n",
            to_json(&measurements, &sizes, &threads, runs, &baseline)
        )
    } else {
        let mut out = String::new();
        let _ = writeln!(
            out,
            "wgsim bench render: median of {runs} runs per scene, size and thread count{}",
            if cfg!(debug_assertions) {
                " (WARNING: a build without optimisations; time a --release build)"
            } else {
                ""
            }
        );
        out.push_str(&effects_table(&measurements));
        if let Some(line) = &baseline {
            let _ = writeln!(out, "\n{line}");
        }
        out.push_str(&scenes_table(&measurements, &sizes, &threads));
        out
    };
    use std::io::Write as _;
    // A closed pipe (`| head`) is not an error of the benchmark.
    let _ = std::io::stdout().write_all(out.as_bytes());
    Ok(ExitCode::SUCCESS)
}

/// Parse `WxH[,WxH...]`.
pub fn parse_sizes(text: &str) -> Result<Vec<[u32; 2]>, String> {
    let mut sizes = Vec::new();
    for part in text.split(',') {
        let bad = || {
            format!(
                "--sizes {text}: `{part}` is not WxH (like 512x512) with sides from 1 to {MAX_SIDE}"
            )
        };
        let (w, h) = part.trim().split_once(['x', 'X']).ok_or_else(bad)?;
        let side = |s: &str| {
            s.trim()
                .parse::<u32>()
                .ok()
                .filter(|v| (1..=MAX_SIDE).contains(v))
                .ok_or_else(bad)
        };
        let size = [side(w)?, side(h)?];
        if !sizes.contains(&size) {
            sizes.push(size);
        }
    }
    Ok(sizes)
}

/// Parse `N[,N...]` thread counts.
pub fn parse_threads(text: &str) -> Result<Vec<usize>, String> {
    let mut threads = Vec::new();
    for part in text.split(',') {
        let n = part
            .trim()
            .parse::<usize>()
            .ok()
            .filter(|n| (1..=MAX_THREADS).contains(n))
            .ok_or_else(|| {
                format!("--threads {text}: `{part}` is not a thread count from 1 to {MAX_THREADS}")
            })?;
        if !threads.contains(&n) {
            threads.push(n);
        }
    }
    Ok(threads)
}

/// The shipped scenes, by name.
fn shipped() -> Result<Vec<Entry>, String> {
    let dir = scenes_dir();
    let listing =
        std::fs::read_dir(&dir).map_err(|e| format!("cannot list {}: {e}", dir.display()))?;
    let mut entries: Vec<Entry> = listing
        .filter_map(|e| e.ok().map(|e| e.path()))
        .filter(|p| p.extension().is_some_and(|e| e == "toml"))
        .map(|path| Entry {
            name: stem(&path),
            path,
            table: Table::Scenes,
        })
        .collect();
    entries.sort_by(|a, b| a.name.cmp(&b.name));
    Ok(entries)
}

/// The synthetic scene `name`.
fn synthetic(name: &str) -> Entry {
    Entry {
        name: name.to_string(),
        path: bench_dir().join(format!("{name}.toml")),
        table: Table::Effects,
    }
}

fn stem(path: &Path) -> String {
    path.file_stem()
        .map(|s| s.to_string_lossy().into_owned())
        .unwrap_or_default()
}

/// The scenes to time: all synthetic and shipped ones, or those named,
/// with [`BASELINE`] first whenever a synthetic scene is chosen.
pub fn select(wanted: &[String]) -> Result<Vec<Entry>, String> {
    let shipped = shipped()?;
    let mut entries: Vec<Entry> = Vec::new();
    if wanted.is_empty() {
        entries.extend(SYNTHETIC.iter().map(|n| synthetic(n)));
        entries.extend(shipped);
        return Ok(entries);
    }
    let bench_dir = bench_dir().canonicalize().ok();
    for w in wanted {
        let entry = if w.ends_with(".toml") || w.contains('/') {
            let path = PathBuf::from(w);
            let dir = path
                .canonicalize()
                .map_err(|e| format!("scene {w}: {e}"))?
                .parent()
                .map(Path::to_path_buf);
            let table = if dir.is_some() && dir == bench_dir {
                Table::Effects
            } else {
                Table::Scenes
            };
            Entry {
                name: stem(&path),
                path,
                table,
            }
        } else if SYNTHETIC.contains(&w.as_str()) {
            synthetic(w)
        } else if let Some(e) = shipped.iter().find(|e| e.name == *w) {
            e.clone()
        } else {
            return Err(format!(
                "no scene named `{w}` (synthetic: {}; shipped: {}; or give a .toml path)",
                SYNTHETIC.join(", "),
                shipped
                    .iter()
                    .map(|e| e.name.as_str())
                    .collect::<Vec<_>>()
                    .join(", ")
            ));
        };
        if !entries.contains(&entry) {
            entries.push(entry);
        }
    }
    let has_effects = entries.iter().any(|e| e.table == Table::Effects);
    if has_effects && !entries.iter().any(|e| e.name == BASELINE) {
        entries.insert(0, synthetic(BASELINE));
    }
    Ok(entries)
}

/// Time every entry at every size and thread count (see the module
/// documentation for the method).
pub fn measure(
    entries: &[Entry],
    sizes: &[[u32; 2]],
    threads: &[usize],
    runs: usize,
) -> Result<Vec<Measurement>, String> {
    let mut out = Vec::new();
    // One piece of work per render: a warm-up and `runs` timed ones per
    // scene, size and thread count.
    let progress = std::sync::Arc::new(wgsim_runtime::progress::Progress::new());
    progress.add_work((sizes.len() * threads.len() * entries.len() * (runs + 1)) as u64);
    let _bar = wgsim_args::progress_bar::Bar::follow(&progress, "renders");
    for &size in sizes {
        let load_options = SceneOptions {
            size: Some(size),
            render: RenderOptions::default(),
            ..SceneOptions::default()
        };
        let scenes: Vec<Scene> = entries
            .iter()
            .map(|e| Scene::load(&e.path, &load_options).map_err(|err| err.to_string()))
            .collect::<Result<_, _>>()?;
        for &n in threads {
            let pool = rayon::ThreadPoolBuilder::new()
                .num_threads(n)
                .build()
                .map_err(|e| format!("a pool of {n} threads: {e}"))?;
            let options = SceneOptions {
                size: Some(size),
                render: RenderOptions {
                    parallel: n > 1,
                    ..RenderOptions::default()
                },
                ..SceneOptions::default()
            };
            let render = |scene: &Scene| -> Result<SceneOutput, String> {
                let output = pool
                    .install(|| scene.render(&options))
                    .map_err(|e| format!("{}: {e}", scene.path.display()));
                progress.advance(1);
                output
            };
            let mut stages = Vec::with_capacity(scenes.len());
            for scene in &scenes {
                stages.push(stages_of(&render(scene)?));
            }
            let mut times = vec![Vec::with_capacity(runs); scenes.len()];
            for _ in 0..runs {
                for (scene, t) in scenes.iter().zip(&mut times) {
                    let started = Instant::now();
                    let output = render(scene)?;
                    t.push(started.elapsed().as_secs_f64() * 1e3);
                    drop(output);
                }
            }
            for ((entry, runs_ms), stages) in entries.iter().zip(times).zip(stages) {
                out.push(Measurement {
                    scene: entry.name.clone(),
                    table: entry.table,
                    size,
                    threads: n,
                    median_ms: median(&runs_ms),
                    runs_ms,
                    stages,
                });
            }
        }
    }
    Ok(out)
}

/// The union of the stages every draw of a rendered scene ran.
pub fn stages_of(output: &SceneOutput) -> StagesRun {
    let mut all = StagesRun::default();
    for (_, r) in output.passes.iter().flat_map(|p| &p.draws) {
        let s = r.stages;
        all.fragment_shader |= s.fragment_shader;
        all.helper_lanes |= s.helper_lanes;
        all.early_tests |= s.early_tests;
        all.depth |= s.depth;
        all.stencil |= s.stencil;
        all.blending |= s.blending;
        all.multisample |= s.multisample;
        all.per_sample_shading |= s.per_sample_shading;
        all.clipping_planes |= s.clipping_planes;
    }
    all
}

/// The optional stages that ran, by name (the fragment shader itself is
/// not optional here: it is the work every scene measures).
pub fn optional_stages(s: &StagesRun) -> Vec<&'static str> {
    [
        (s.clipping_planes, "clipping"),
        (s.helper_lanes, "helper-lanes"),
        (s.early_tests, "early-tests"),
        (s.depth, "depth"),
        (s.stencil, "stencil"),
        (s.blending, "blending"),
        (s.multisample, "multisample"),
        (s.per_sample_shading, "per-sample"),
    ]
    .into_iter()
    .filter_map(|(on, name)| on.then_some(name))
    .collect()
}

/// The median of `values` (the mean of the two middle ones for an even
/// count; 0 for none).
pub fn median(values: &[f64]) -> f64 {
    let mut v = values.to_vec();
    v.sort_by(f64::total_cmp);
    match v.len() {
        0 => 0.0,
        n if n % 2 == 1 => v[n / 2],
        n => (v[n / 2 - 1] + v[n / 2]) / 2.0,
    }
}

/// `m`'s median divided by the baseline's at the same size and threads.
pub fn ratio(m: &Measurement, all: &[Measurement]) -> Option<f64> {
    let base = all.iter().find(|b| {
        b.table == Table::Effects
            && b.scene == BASELINE
            && b.size == m.size
            && b.threads == m.threads
    })?;
    (base.median_ms > 0.0).then(|| m.median_ms / base.median_ms)
}

/// The line saying that [`BASELINE`] ran no optional stage (`None` when
/// it was not timed), or the error saying which ones it ran.
pub fn baseline_check(all: &[Measurement]) -> Result<Option<String>, String> {
    let mut timed = false;
    for m in all
        .iter()
        .filter(|m| m.table == Table::Effects && m.scene == BASELINE)
    {
        timed = true;
        let ran = optional_stages(&m.stages);
        if !ran.is_empty() || !m.stages.fragment_shader {
            return Err(format!(
                "the baseline `{BASELINE}` ran optional stages ({}{}) at {}x{}: its ratios would not measure single effects",
                ran.join(", "),
                if m.stages.fragment_shader { "" } else { "and no fragment shader" },
                m.size[0],
                m.size[1]
            ));
        }
    }
    Ok(timed.then(|| {
        format!(
            "check: `{BASELINE}` ran no optional stage (only vertex processing, rasterization, the fragment shader and colour writes)"
        )
    }))
}

/// A Markdown table with right-aligned numeric columns (`numeric[i]`).
fn markdown(header: &[String], rows: &[Vec<String>], numeric: &[bool]) -> String {
    let widths: Vec<usize> = (0..header.len())
        .map(|c| {
            rows.iter()
                .map(|r| r[c].len())
                .chain([header[c].len(), 3])
                .max()
                .unwrap_or(3)
        })
        .collect();
    let line = |cells: &[String]| {
        let mut s = String::from("|");
        for (c, cell) in cells.iter().enumerate() {
            if numeric[c] {
                let _ = write!(s, " {cell:>w$} |", w = widths[c]);
            } else {
                let _ = write!(s, " {cell:<w$} |", w = widths[c]);
            }
        }
        s.push('\n');
        s
    };
    let mut out = line(header);
    out.push('|');
    for (c, w) in widths.iter().enumerate() {
        if numeric[c] {
            let _ = write!(out, "{}:|", "-".repeat(w + 1));
        } else {
            let _ = write!(out, "{}|", "-".repeat(w + 2));
        }
    }
    out.push('\n');
    for r in rows {
        out.push_str(&line(r));
    }
    out
}

/// The effect table: one row per synthetic scene, size and thread count.
pub fn effects_table(all: &[Measurement]) -> String {
    let rows: Vec<Vec<String>> = all
        .iter()
        .filter(|m| m.table == Table::Effects)
        .map(|m| {
            let stages = optional_stages(&m.stages);
            vec![
                m.scene.clone(),
                format!("{}x{}", m.size[0], m.size[1]),
                m.threads.to_string(),
                format!("{:.2}", m.median_ms),
                ratio(m, all).map_or("-".into(), |r| format!("{r:.2}")),
                if stages.is_empty() {
                    "none".into()
                } else {
                    stages.join(", ")
                },
            ]
        })
        .collect();
    if rows.is_empty() {
        return String::new();
    }
    let header = [
        "scene",
        "size",
        "threads",
        "median ms",
        "ratio to minimal",
        "optional stages run",
    ]
    .map(String::from);
    format!(
        "\neffect costs (shaders/bench/):\n\n{}",
        markdown(&header, &rows, &[false, false, true, true, true, false])
    )
}

/// The shipped-scene table: one row per scene, one column per size and
/// thread count.
pub fn scenes_table(all: &[Measurement], sizes: &[[u32; 2]], threads: &[usize]) -> String {
    let mut names: Vec<&str> = Vec::new();
    for m in all.iter().filter(|m| m.table == Table::Scenes) {
        if !names.contains(&m.scene.as_str()) {
            names.push(&m.scene);
        }
    }
    if names.is_empty() {
        return String::new();
    }
    let configs: Vec<([u32; 2], usize)> = sizes
        .iter()
        .flat_map(|&s| threads.iter().map(move |&t| (s, t)))
        .collect();
    let mut header = vec!["scene".to_string()];
    header.extend(configs.iter().map(|(s, t)| {
        format!(
            "{}x{}, {t} thread{}",
            s[0],
            s[1],
            if *t == 1 { "" } else { "s" }
        )
    }));
    let rows: Vec<Vec<String>> = names
        .iter()
        .map(|name| {
            let mut row = vec![name.to_string()];
            for &(s, t) in &configs {
                let m = all.iter().find(|m| {
                    m.table == Table::Scenes && m.scene == *name && m.size == s && m.threads == t
                });
                row.push(m.map_or("-".into(), |m| format!("{:.2}", m.median_ms)));
            }
            row
        })
        .collect();
    let mut numeric = vec![true; header.len()];
    numeric[0] = false;
    format!(
        "\nshipped scenes (shaders/scenes/), median ms:\n\n{}",
        markdown(&header, &rows, &numeric)
    )
}

/// Everything as one JSON object.
pub fn to_json(
    all: &[Measurement],
    sizes: &[[u32; 2]],
    threads: &[usize],
    runs: usize,
    baseline: &Option<String>,
) -> serde_json::Value {
    let row = |m: &Measurement| {
        let mut v = serde_json::json!({
            "scene": m.scene,
            "width": m.size[0],
            "height": m.size[1],
            "threads": m.threads,
            "median_ms": m.median_ms,
            "runs_ms": m.runs_ms,
            "optional_stages": optional_stages(&m.stages),
        });
        if m.table == Table::Effects {
            v["ratio"] = ratio(m, all).into();
        }
        v
    };
    let pick = |t: Table| -> Vec<serde_json::Value> {
        all.iter().filter(|m| m.table == t).map(row).collect()
    };
    serde_json::json!({
        "runs": runs,
        "optimized": !cfg!(debug_assertions),
        "sizes": sizes,
        "threads": threads,
        "effects": pick(Table::Effects),
        "baseline_check": baseline,
        "scenes": pick(Table::Scenes),
    })
}

#[cfg(test)]
mod tests {
    use super::*;
    use proptest::prelude::*;

    fn m(scene: &str, table: Table, size: [u32; 2], threads: usize, ms: f64) -> Measurement {
        Measurement {
            scene: scene.into(),
            table,
            size,
            threads,
            runs_ms: vec![ms],
            median_ms: ms,
            stages: StagesRun {
                fragment_shader: true,
                ..StagesRun::default()
            },
        }
    }

    #[test]
    fn medians_of_odd_and_even_counts() {
        assert_eq!(median(&[3.0, 1.0, 2.0]), 2.0);
        assert_eq!(median(&[4.0, 1.0, 3.0, 2.0]), 2.5);
        assert_eq!(median(&[7.0]), 7.0);
        assert_eq!(median(&[]), 0.0);
        // One outlier does not move it.
        assert_eq!(median(&[10.0, 11.0, 1000.0, 12.0, 9.0]), 11.0);
    }

    proptest! {
        #[test]
        fn the_median_splits_the_values_in_halves(v in prop::collection::vec(0.0f64..1e6, 1..20)) {
            let med = median(&v);
            let below = v.iter().filter(|&&x| x <= med).count();
            let above = v.iter().filter(|&&x| x >= med).count();
            prop_assert!(2 * below >= v.len());
            prop_assert!(2 * above >= v.len());
            let (lo, hi) = v.iter().fold((f64::MAX, f64::MIN), |(l, h), &x| (l.min(x), h.max(x)));
            prop_assert!(lo <= med && med <= hi);
        }
    }

    #[test]
    fn sizes_and_threads_parse_and_bad_ones_are_named() {
        assert_eq!(
            parse_sizes("512x512, 1920X1080,512x512").unwrap(),
            vec![[512, 512], [1920, 1080]]
        );
        for bad in ["0x5", "abc", "", "512x", "9000x10", "5x-1"] {
            let e = parse_sizes(bad).unwrap_err();
            assert!(e.contains("--sizes") && e.contains("WxH"), "{bad}: {e}");
        }
        assert_eq!(parse_threads("1,2,1").unwrap(), vec![1, 2]);
        for bad in ["0", "x", "1,", "1000"] {
            let e = parse_threads(bad).unwrap_err();
            assert!(e.contains("--threads"), "{bad}: {e}");
        }
    }

    #[test]
    fn scenes_are_chosen_by_name_with_the_baseline_first() {
        let all = select(&[]).unwrap();
        let names: Vec<&str> = all.iter().map(|e| e.name.as_str()).collect();
        assert_eq!(&names[..8], &SYNTHETIC);
        assert!(
            names.contains(&"pbr") && names.contains(&"cube"),
            "{names:?}"
        );
        assert!(all[8..].iter().all(|e| e.table == Table::Scenes));

        let some = select(&["blend".into(), "cube".into()]).unwrap();
        let names: Vec<(&str, Table)> = some.iter().map(|e| (e.name.as_str(), e.table)).collect();
        assert_eq!(
            names,
            [
                ("minimal", Table::Effects),
                ("blend", Table::Effects),
                ("cube", Table::Scenes)
            ]
        );
        // A path into shaders/bench/ is a synthetic scene.
        let path = bench_dir().join("depth.toml").display().to_string();
        let by_path = select(&[path]).unwrap();
        assert_eq!(by_path[1].table, Table::Effects);
        assert_eq!(by_path[0].name, "minimal");
        // Only shipped scenes: no baseline added.
        assert_eq!(select(&["pbr".into()]).unwrap().len(), 1);

        let e = select(&["nope".into()]).unwrap_err();
        assert!(
            e.contains("`nope`") && e.contains("minimal") && e.contains("pbr"),
            "{e}"
        );
        assert!(select(&["missing/file.toml".into()]).is_err());
    }

    /// Each synthetic scene runs exactly the optional stages of its effect.
    #[test]
    fn every_synthetic_scene_turns_on_exactly_its_effect() {
        let expected: [(&str, &[&str]); 8] = [
            ("minimal", &[]),
            ("depth", &["early-tests", "depth"]),
            ("blend", &["blending"]),
            ("msaa4", &["multisample"]),
            ("derivatives", &["helper-lanes"]),
            ("discard", &[]),
            ("texture", &[]),
            // Discard moves the depth test after shading.
            ("all", &["helper-lanes", "depth", "blending", "multisample"]),
        ];
        let options = SceneOptions {
            size: Some([100, 50]),
            render: RenderOptions {
                parallel: false,
                ..RenderOptions::default()
            },
            ..SceneOptions::default()
        };
        for (name, stages) in expected {
            let scene = Scene::load(&synthetic(name).path, &options).unwrap();
            let out = scene.render(&options).unwrap();
            let ran = stages_of(&out);
            assert!(ran.fragment_shader, "{name}");
            assert_eq!(optional_stages(&ran), stages, "{name}");
            let draws: Vec<_> = out.passes.iter().flat_map(|p| &p.draws).collect();
            assert_eq!(draws.len(), 1, "{name}: one draw");
            let r = &draws[0].1;
            // The quad covers 96% of each side: the pixel centres inside
            // [2, 98] x [1, 49], 96 x 48 of 100 x 50 pixels.
            let covered = 96 * 48;
            let samples = if name.starts_with("msaa") || name == "all" {
                4
            } else {
                1
            };
            if samples == 1 {
                assert_eq!(r.fragments, covered, "{name}");
            } else {
                // Today a 4-sample draw also shades one row of edge pixels
                // none of whose samples is covered (they write nothing).
                assert!(r.fragments >= covered, "{name}: {}", r.fragments);
            }
            let discards = matches!(name, "discard" | "all");
            assert_eq!(r.discarded > 0, discards, "{name}: {}", r.discarded);
            if !discards {
                assert_eq!(r.samples_written, covered * samples, "{name}");
            }
        }
    }

    #[test]
    fn ratios_compare_with_the_baseline_at_the_same_size_and_threads() {
        let all = vec![
            m("minimal", Table::Effects, [8, 8], 1, 2.0),
            m("minimal", Table::Effects, [8, 8], 2, 1.0),
            m("blend", Table::Effects, [8, 8], 1, 3.0),
            m("blend", Table::Effects, [8, 8], 2, 3.0),
            m("blend", Table::Effects, [4, 4], 1, 3.0),
        ];
        assert_eq!(ratio(&all[2], &all), Some(1.5));
        assert_eq!(ratio(&all[3], &all), Some(3.0));
        assert_eq!(ratio(&all[4], &all), None);
    }

    #[test]
    fn the_baseline_check_fails_when_minimal_runs_an_optional_stage() {
        let mut all = vec![m("minimal", Table::Effects, [8, 8], 1, 2.0)];
        assert!(baseline_check(&all)
            .unwrap()
            .unwrap()
            .contains("no optional stage"));
        all[0].stages.blending = true;
        let e = baseline_check(&all).unwrap_err();
        assert!(e.contains("blending"), "{e}");
        assert_eq!(
            baseline_check(&[m("pbr", Table::Scenes, [8, 8], 1, 2.0)]).unwrap(),
            None
        );
    }

    #[test]
    fn tables_have_a_row_per_measurement_and_a_column_per_configuration() {
        let mut all = vec![
            m("minimal", Table::Effects, [8, 8], 1, 2.0),
            m("depth", Table::Effects, [8, 8], 1, 2.5),
        ];
        all[1].stages.depth = true;
        for (s, t, ms) in [([8, 8], 1, 4.0), ([8, 8], 2, 2.0), ([16, 8], 1, 8.0)] {
            all.push(m("pbr", Table::Scenes, s, t, ms));
        }
        let e = effects_table(&all);
        let lines: Vec<&str> = e.lines().filter(|l| l.starts_with('|')).collect();
        assert_eq!(lines.len(), 4, "{e}");
        assert!(lines[0].contains("ratio to minimal"));
        assert!(lines[1].contains("---:"));
        assert_eq!(
            lines[3].split('|').map(str::trim).collect::<Vec<_>>(),
            ["", "depth", "8x8", "1", "2.50", "1.25", "depth", ""]
        );
        assert!(
            lines[2].ends_with("| none                |"),
            "{}",
            lines[2]
        );
        let s = scenes_table(&all, &[[8, 8], [16, 8]], &[1, 2]);
        let lines: Vec<&str> = s.lines().filter(|l| l.starts_with('|')).collect();
        assert_eq!(lines.len(), 3, "{s}");
        assert!(lines[0].contains("8x8, 1 thread |") && lines[0].contains("16x8, 2 threads"));
        assert_eq!(
            lines[2].split('|').map(str::trim).collect::<Vec<_>>(),
            ["", "pbr", "4.00", "2.00", "8.00", "-", ""]
        );
        let j = to_json(&all, &[[8, 8]], &[1], 3, &None);
        assert_eq!(j["effects"][1]["ratio"], 1.25);
        assert_eq!(j["effects"][1]["optional_stages"][0], "depth");
        assert_eq!(j["scenes"].as_array().unwrap().len(), 3);
        assert!(j["scenes"][0].get("ratio").is_none());
    }
}
