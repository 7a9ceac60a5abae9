//! `wgsim conform`: draw scenes with wgsim and with wgpu on lavapipe and
//! compare every readable target (built with the default `conform`
//! feature; without it the subcommand says how to enable it).

use clap::Args;
use std::path::PathBuf;
use std::process::ExitCode;

/// Arguments of `wgsim conform`.
#[derive(Args)]
pub struct ConformArgs {
    /// A scene (.toml), a bare render shader (.wgsl: one @vertex and one
    /// @fragment entry point, no bindings), or a directory (every *.toml in
    /// it, sorted). Not needed with `--table`.
    input: Option<PathBuf>,
    /// Largest per-channel difference not counted: LSB for unorm formats,
    /// absolute for float and depth formats.
    #[arg(long, default_value_t = 1.0)]
    tolerance: f32,
    /// Fraction of pixels that may be over the tolerance (0 to 1).
    #[arg(long, default_value_t = 0.0)]
    max_fraction: f64,
    /// Target size WxH (a bare shader: default 256x256; a scene: its targets
    /// without their own size).
    #[arg(long, value_name = "WxH")]
    size: Option<String>,
    /// Vertices a bare shader draws (triangle-list).
    #[arg(long, default_value_t = 3)]
    vertices: u32,
    /// A compute shader: workgroups to dispatch, X[,Y[,Z]] (compares its
    /// storage buffers instead of images).
    #[arg(long, value_name = "X[,Y[,Z]]")]
    dispatch: Option<String>,
    /// A compute shader's storage buffer: G:B:SIZE (zero-filled) or G:B=FILE.
    #[arg(long = "buffer", value_name = "G:B:SIZE|G:B=FILE")]
    buffers: Vec<String>,
    /// A compute shader's uniform buffer: G:B=FILE.
    #[arg(long = "uniform", value_name = "G:B=FILE")]
    uniforms: Vec<String>,
    /// A compute shader's entry point (needed when it has several).
    #[arg(long)]
    entry: Option<String>,
    /// ULP two `f32` buffer elements may be apart (integers are exact).
    #[arg(long, default_value_t = 0)]
    max_ulp: u64,
    /// Write a diff image per target here (SCENE-TARGET-diff.png).
    #[arg(long, value_name = "DIR")]
    diff_dir: Option<PathBuf>,
    /// Print one JSON object with every number instead of lines.
    #[arg(long)]
    json: bool,
    /// Run every conformance family (render and compute) and write the
    /// Markdown conformance table to FILE (e.g. docs/conformance.md);
    /// repeatable. A file that holds the markers `<!-- conformance-table -->`
    /// and `<!-- /conformance-table -->` (README.md) gets only the text
    /// between them replaced.
    #[arg(long, value_name = "FILE")]
    table: Vec<PathBuf>,
}

/// Run `wgsim conform`.
#[cfg(not(feature = "conform"))]
pub fn conform_cmd(_args: ConformArgs) -> Result<ExitCode, String> {
    Err(
        "this wgsim was built without the `conform` feature (it needs wgpu and a Vulkan \
         driver such as lavapipe): rebuild with `cargo build --features conform`"
            .into(),
    )
}

/// Run `wgsim conform`.
#[cfg(feature = "conform")]
pub fn conform_cmd(args: ConformArgs) -> Result<ExitCode, String> {
    enabled::run(args)
}

#[cfg(feature = "conform")]
mod enabled {
    use super::ConformArgs;
    use std::path::{Path, PathBuf};
    use std::process::ExitCode;
    use wgsim_conformance::compare::{compare_images, Tolerance};
    use wgsim_conformance::render::{render_scene, unreadable_reason};
    use wgsim_conformance::Lavapipe;
    use wgsim_runtime::scene::{Scene, SceneOptions};
    use wgsim_vm::bytecode::Stage;

    /// The scenes an input stands for: `(shown name, scene)`.
    fn load_inputs(args: &ConformArgs) -> Result<Vec<(String, Scene)>, String> {
        let size = match &args.size {
            Some(s) => Some(parse_size(s)?),
            None => None,
        };
        let options = SceneOptions {
            size,
            ..SceneOptions::default()
        };
        let path = args
            .input
            .as_ref()
            .ok_or("give a scene, shader or directory")?;
        if path.is_dir() {
            let mut files: Vec<PathBuf> = std::fs::read_dir(path)
                .map_err(|e| format!("cannot read {}: {e}", path.display()))?
                .filter_map(|e| e.ok().map(|e| e.path()))
                .filter(|p| {
                    p.extension()
                        .is_some_and(|e| e.eq_ignore_ascii_case("toml"))
                })
                .collect();
            files.sort();
            if files.is_empty() {
                return Err(format!("{}: no *.toml scene in it", path.display()));
            }
            return files
                .into_iter()
                .map(|f| {
                    let scene = Scene::load(&f, &options).map_err(|e| e.to_string())?;
                    Ok((stem(&f), scene))
                })
                .collect();
        }
        match path.extension().and_then(|e| e.to_str()) {
            Some(e) if e.eq_ignore_ascii_case("toml") => {
                let scene = Scene::load(path, &options).map_err(|e| e.to_string())?;
                Ok(vec![(stem(path), scene)])
            }
            Some(e) if e.eq_ignore_ascii_case("wgsl") => {
                let scene = bare_scene(path, size.unwrap_or([256, 256]), args.vertices)?;
                Ok(vec![(stem(path), scene)])
            }
            _ => Err(format!(
                "{}: expected a scene (.toml), a shader (.wgsl) or a directory",
                path.display()
            )),
        }
    }

    /// `wgsim conform SHADER.wgsl --dispatch ..`: run the compute shader
    /// on both sides and compare every read-write storage buffer, elements
    /// typed by the declaration (`f32` within `--max-ulp`, else exact).
    fn compute(
        args: &ConformArgs,
        dispatch: &str,
        lavapipe: &Lavapipe,
    ) -> Result<ExitCode, String> {
        use wgsim_conformance::{compare_buffers, BufferKind, ElemKind};
        use wgsim_vm::bytecode::MemoryKind;
        let groups = super::super::parse_dispatch(dispatch)?;
        let mut buffers = Vec::new();
        for b in &args.buffers {
            buffers.push(super::super::parse_buffer(b, "--buffer", true)?);
        }
        for u in &args.uniforms {
            buffers.push(super::super::parse_buffer(u, "--uniform", false)?);
        }
        let path = args.input.as_ref().ok_or("give the compute shader")?;
        let source = std::fs::read_to_string(path)
            .map_err(|e| format!("cannot read {}: {e}", path.display()))?;
        let module = wgsim_compiler::ShaderModule::parse(&path.display().to_string(), &source)
            .map_err(|d| d.to_string())?;
        let program = wgsim_compiler::compile(
            &module,
            args.entry.as_deref(),
            &wgsim_compiler::CompileOptions::default(),
        )
        .map_err(|d| d.to_string())?;
        let mut specs = Vec::new();
        for b in &buffers {
            let slot = program
                .memories
                .iter()
                .find(|m| m.binding == Some((b.group, b.binding)))
                .ok_or_else(|| {
                    format!(
                        "@group({}) @binding({}): the shader declares nothing there",
                        b.group, b.binding
                    )
                })?;
            let kind = match slot.kind {
                MemoryKind::Storage { read_only: false } => BufferKind::Storage,
                MemoryKind::Storage { read_only: true } => BufferKind::ReadOnly,
                _ => BufferKind::Uniform,
            };
            specs.push((b.group, b.binding, b.data.clone(), kind, slot));
        }
        wgsim_runtime::compute::dispatch(
            &program,
            &mut buffers,
            groups,
            &wgsim_runtime::compute::ComputeOptions::default(),
        )
        .map_err(|e| e.to_string())?;
        let plain: Vec<_> = specs
            .iter()
            .map(|(g, b, d, k, _)| (*g, *b, d.clone(), *k))
            .collect();
        let reference = lavapipe.run_compute(&source, &program.entry, &plain, groups)?;
        let name = stem(path);
        let mut all_pass = true;
        let mut rows = Vec::new();
        for ((g, b, _, kind, slot), (ours, theirs)) in
            specs.iter().zip(buffers.iter().zip(&reference))
        {
            if *kind != BufferKind::Storage {
                continue;
            }
            let elem = if slot.type_name.contains("f32") {
                ElemKind::F32 {
                    max_ulp: args.max_ulp,
                }
            } else if slot.type_name.contains("i32") {
                ElemKind::I32
            } else {
                ElemKind::U32
            };
            let c = compare_buffers(&ours.data, theirs, elem);
            all_pass &= c.is_match();
            if !args.json {
                println!(
                    "{name} @group({g}) @binding({b}) {}: {} of {} elements differ, max {} ULP, {}",
                    slot.name,
                    c.mismatches,
                    c.elements,
                    c.max_ulp,
                    if c.is_match() { "PASS" } else { "FAIL" }
                );
                if let Some((i, x, y)) = &c.first_mismatch {
                    println!("  first: element {i}: wgsim {x}, lavapipe {y}");
                }
            }
            rows.push(serde_json::json!({
                "shader": name, "group": g, "binding": b, "name": slot.name,
                "elements": c.elements, "mismatches": c.mismatches, "max_ulp": c.max_ulp,
                "pass": c.is_match(),
            }));
        }
        if args.json {
            let out = serde_json::json!({
                "reference": lavapipe.describe(),
                "buffers": rows,
                "pass": all_pass,
            });
            println!("{out}");
        }
        Ok(if all_pass {
            ExitCode::SUCCESS
        } else {
            ExitCode::from(1)
        })
    }

    /// A one-pass scene drawing a bare shader's `vertices` into an
    /// rgba8unorm target of `size`, starting transparent black (as `wgsim
    /// render SHADER.wgsl` does).
    pub(super) fn bare_scene(path: &Path, size: [u32; 2], vertices: u32) -> Result<Scene, String> {
        let source = std::fs::read_to_string(path)
            .map_err(|e| format!("cannot read {}: {e}", path.display()))?;
        let module = wgsim_compiler::ShaderModule::parse(&path.display().to_string(), &source)
            .map_err(|d| d.to_string())?;
        let stages: Vec<Stage> = module.entry_points().into_iter().map(|(_, s)| s).collect();
        if !stages.contains(&Stage::Vertex) && stages.contains(&Stage::Compute) {
            return Err(format!(
                "{}: a compute shader: give --dispatch (and --buffer) to compare its buffers",
                path.display()
            ));
        }
        let file = path
            .file_name()
            .and_then(|f| f.to_str())
            .ok_or_else(|| format!("{}: not a file name", path.display()))?;
        let quoted: String = file
            .chars()
            .flat_map(|c| match c {
                '"' | '\\' => vec!['\\', c],
                c => vec![c],
            })
            .collect();
        let text = format!(
            "size = [{}, {}]\n\n[targets.color]\nformat = \"rgba8unorm\"\n\n[[pass]]\n\
             color = [{{ target = \"color\", clear = [0, 0, 0, 0] }}]\n\n[[pass.draw]]\n\
             shader = \"{quoted}\"\nvertices = {vertices}\n",
            size[0], size[1]
        );
        let dir = path.parent().unwrap_or(Path::new("."));
        let dir = if dir.as_os_str().is_empty() {
            Path::new(".")
        } else {
            dir
        };
        Scene::from_text(
            &path.display().to_string(),
            &text,
            dir,
            &SceneOptions::default(),
        )
        .map_err(|e| e.to_string())
    }

    pub(super) fn parse_size(text: &str) -> Result<[u32; 2], String> {
        let bad = || format!("--size {text}: expected WxH (like 256x256)");
        let (w, h) = text.split_once(['x', 'X']).ok_or_else(bad)?;
        let side = |s: &str| {
            s.trim()
                .parse::<u32>()
                .ok()
                .filter(|&v| v > 0)
                .ok_or_else(bad)
        };
        Ok([side(w)?, side(h)?])
    }

    fn stem(path: &Path) -> String {
        path.file_stem()
            .map(|s| s.to_string_lossy().into_owned())
            .unwrap_or_else(|| "scene".into())
    }

    /// A number for JSON: infinities as `null`.
    fn num(v: f64) -> serde_json::Value {
        serde_json::Number::from_f64(v).map_or(serde_json::Value::Null, Into::into)
    }

    /// Write `text` to `file`, or between the markers of the conformance
    /// table when `file` already holds them.
    pub(super) fn write_table(file: &Path, text: &str) -> Result<(), String> {
        const START: &str = "<!-- conformance-table -->";
        const END: &str = "<!-- /conformance-table -->";
        let old = std::fs::read_to_string(file).unwrap_or_default();
        let new = match (old.find(START), old.find(END)) {
            (Some(a), Some(b)) if a < b => {
                // Only the table's rows go into a document that embeds it.
                let rows: Vec<&str> = text.lines().filter(|l| l.starts_with('|')).collect();
                format!("{}{START}\n{}\n{}", &old[..a], rows.join("\n"), &old[b..])
            }
            _ => {
                if let Some(dir) = file.parent().filter(|d| !d.as_os_str().is_empty()) {
                    std::fs::create_dir_all(dir)
                        .map_err(|e| format!("cannot create {}: {e}", dir.display()))?;
                }
                text.to_string()
            }
        };
        std::fs::write(file, new).map_err(|e| format!("cannot write {}: {e}", file.display()))
    }

    /// `wgsim conform --table FILE`: run every family, print each case
    /// beyond its tolerance, write the table (Markdown) to `file`; exit
    /// status 1 when a case is beyond its tolerance and not a listed
    /// known difference.
    fn table(files: &[PathBuf], lavapipe: &Lavapipe) -> Result<ExitCode, String> {
        use wgsim_conformance::families::{self, compute, render, summarize, Outcome, TableRow};
        let start = std::time::Instant::now();
        let mut rows = Vec::new();
        let report = |name: &str, results: &[families::CaseResult]| {
            for r in results {
                if let Outcome::Beyond(why) = &r.outcome {
                    let listed = families::known(r.family, &r.case)
                        .map_or("NOT LISTED".to_string(), |k| format!("known: {}", k.why));
                    println!("{name}/{}: beyond tolerance ({listed}): {why}", r.case);
                }
            }
            let s = summarize(results);
            println!(
                "{name}: {} cases, {} exact, {} within tolerance, {} known, {} failing",
                s.cases, s.exact, s.within, s.known, s.failing
            );
            s
        };
        for family in render::families() {
            let results = family
                .cases
                .iter()
                .map(|c| render::run_case(family.name, c))
                .collect::<Result<Vec<_>, _>>()?;
            rows.push(TableRow {
                family: family.name.to_string(),
                covers: family.covers.to_string(),
                tolerance: family.tolerance.to_string(),
                summary: report(family.name, &results),
            });
        }
        for family in compute::families() {
            let results = family
                .cases
                .iter()
                .map(|c| compute::run_case(lavapipe, family.name, c))
                .collect::<Result<Vec<_>, _>>()?;
            rows.push(TableRow {
                family: family.name.to_string(),
                covers: family.covers.to_string(),
                tolerance: family.tolerance.to_string(),
                summary: report(family.name, &results),
            });
        }
        // The shipped scenes (at 256x256, as tests/render.rs draws them)
        // and the focused render cases, under their stated tolerances.
        use wgsim_conformance::scenes::{self, SceneClass};
        for (family, covers, dir, size) in [
            (
                "scenes",
                "every scene of shaders/scenes/ (256x256), every readable target",
                scenes::scenes_dir(),
                Some([256, 256]),
            ),
            (
                "focused-render",
                "the focused cases of conformance/tests/render/ (fan, depth, blend, MSAA)",
                scenes::cases_dir(),
                None,
            ),
        ] {
            let mut summary = families::Summary::default();
            for path in scenes::tomls(&dir)? {
                let name = path
                    .file_name()
                    .map(|f| f.to_string_lossy().into_owned())
                    .unwrap_or_default();
                let results = scenes::run_scene(&path, size)?;
                summary.cases += 1;
                match scenes::classify(&name, &results) {
                    SceneClass::Exact => summary.exact += 1,
                    SceneClass::Within => summary.within += 1,
                    SceneClass::Known => summary.known += 1,
                    SceneClass::Failing => {
                        println!("{family}/{name}: beyond its stated tolerance");
                        summary.failing += 1
                    }
                }
            }
            println!(
                "{family}: {} cases, {} exact, {} within tolerance, {} known, {} failing",
                summary.cases, summary.exact, summary.within, summary.known, summary.failing
            );
            rows.push(TableRow {
                family: family.to_string(),
                covers: covers.to_string(),
                tolerance: "per target, stated in KNOWN_DIFFERENCES.md (\"Rendering\")".to_string(),
                summary,
            });
        }
        let mut text = families::table(&rows, &lavapipe.describe());
        text.push_str(
            "\nA scene counts as exact when every readable target is bit-identical, \
             within when every target stays within its per-channel limit, known when some \
             pixels are over it as stated (texture filtering, see \
             `conformance/KNOWN_DIFFERENCES.md`). Not in the table: the compute file tests, \
             kernels, integer edge values and the scalar builtin sweep of \
             `conformance/tests/compute.rs` (their numbers are in \
             `conformance/KNOWN_DIFFERENCES.md`).\n",
        );
        for file in files {
            write_table(file, &text)?;
            println!(
                "wrote {} ({} families) in {:.1} s",
                file.display(),
                rows.len(),
                start.elapsed().as_secs_f64()
            );
        }
        let failing: usize = rows.iter().map(|r| r.summary.failing).sum();
        Ok(if failing == 0 {
            ExitCode::SUCCESS
        } else {
            ExitCode::from(1)
        })
    }

    pub fn run(args: ConformArgs) -> Result<ExitCode, String> {
        if args.tolerance.is_nan()
            || args.tolerance < 0.0
            || !(0.0..=1.0).contains(&args.max_fraction)
        {
            return Err("--tolerance must be at least 0 and --max-fraction between 0 and 1".into());
        }
        let tolerance = Tolerance {
            max_channel: args.tolerance,
            max_fraction_over: args.max_fraction,
            why: "given on the command line",
        };
        let lavapipe = Lavapipe::get()?;
        if !args.table.is_empty() {
            return table(&args.table, lavapipe);
        }
        if let Some(d) = &args.dispatch {
            return compute(&args, d, lavapipe);
        }
        if let Some(dir) = &args.diff_dir {
            std::fs::create_dir_all(dir)
                .map_err(|e| format!("cannot create {}: {e}", dir.display()))?;
        }
        let scenes = load_inputs(&args)?;
        let mut all_pass = true;
        let mut rows = Vec::new();
        for (name, scene) in &scenes {
            let ours = scene
                .render(&SceneOptions::default())
                .map_err(|e| format!("{name}: wgsim: {e}"))?;
            let reference = render_scene(scene).map_err(|e| format!("{name}: lavapipe: {e}"))?;
            for (target, info) in &scene.targets {
                if let Some(why) = unreadable_reason(info.format, info.samples) {
                    if !args.json {
                        println!("{name} {target}: not compared ({why})");
                    }
                    rows.push(serde_json::json!({
                        "scene": name, "target": target, "compared": false, "reason": why,
                    }));
                    continue;
                }
                let (Some(mine), Some(theirs)) = (ours.targets.get(target), reference.get(target))
                else {
                    return Err(format!("{name} {target}: missing on one side"));
                };
                let c = compare_images(mine, theirs, &tolerance)
                    .map_err(|e| format!("{name} {target}: {e}"))?;
                let pass = c.passes(&tolerance);
                all_pass &= pass;
                if let Some(dir) = &args.diff_dir {
                    c.save_diff_png(&dir.join(format!("{name}-{target}-diff.png")))?;
                }
                if !args.json {
                    println!(
                        "{name} {target}: max diff {}, {} pixels over tolerance ({:.6}), PSNR {:.2} dB, {}",
                        c.max(),
                        c.pixels_over,
                        c.fraction_over,
                        c.psnr,
                        if pass { "PASS" } else { "FAIL" }
                    );
                }
                rows.push(serde_json::json!({
                    "scene": name,
                    "target": target,
                    "compared": true,
                    "format": format!("{:?}", info.format),
                    "width": c.width,
                    "height": c.height,
                    "max_diff": c.max_diff.iter().map(|&d| num(d)).collect::<Vec<_>>(),
                    "pixels_over": c.pixels_over,
                    "fraction_over": c.fraction_over,
                    "psnr": num(c.psnr),
                    "pass": pass,
                }));
            }
        }
        if args.json {
            let out = serde_json::json!({
                "reference": lavapipe.describe(),
                "tolerance": { "max_channel": args.tolerance, "max_fraction_over": args.max_fraction },
                "targets": rows,
                "pass": all_pass,
            });
            println!("{out}");
        }
        Ok(if all_pass {
            ExitCode::SUCCESS
        } else {
            ExitCode::from(1)
        })
    }
}

#[cfg(all(test, feature = "conform"))]
mod tests {
    #[test]
    fn the_table_replaces_only_what_lies_between_its_markers() {
        let dir = std::env::temp_dir().join(format!("wgsim-table-{}", std::process::id()));
        std::fs::create_dir_all(&dir).unwrap();
        let table = "# Title\n\nText.\n\n| a | b |\n|---|---|\n| 1 | 2 |\n\nMore.\n";
        let readme = dir.join("README.md");
        std::fs::write(
            &readme,
            "intro\n<!-- conformance-table -->\n| old |\n<!-- /conformance-table -->\nrest\n",
        )
        .unwrap();
        super::enabled::write_table(&readme, table).unwrap();
        assert_eq!(
            std::fs::read_to_string(&readme).unwrap(),
            "intro\n<!-- conformance-table -->\n| a | b |\n|---|---|\n| 1 | 2 |\n<!-- /conformance-table -->\nrest\n"
        );
        let whole = dir.join("docs/table.md");
        super::enabled::write_table(&whole, table).unwrap();
        assert_eq!(std::fs::read_to_string(&whole).unwrap(), table);
        let _ = std::fs::remove_dir_all(&dir);
    }

    use super::enabled::*;
    use super::ConformArgs;
    use std::path::{Path, PathBuf};

    fn shader(name: &str) -> PathBuf {
        Path::new(env!("CARGO_MANIFEST_DIR"))
            .join("shaders")
            .join(name)
    }

    #[test]
    fn a_bare_shader_becomes_a_one_pass_scene() {
        let scene = bare_scene(&shader("render/triangle.wgsl"), [40, 30], 6).unwrap();
        assert_eq!(scene.passes.len(), 1);
        assert_eq!(scene.passes[0].len(), 1);
        assert_eq!(scene.passes[0][0].vertices, 0..6);
        assert_eq!(scene.targets["color"].size, [40, 30]);
        assert_eq!(scene.desc.passes[0].color[0].clear, Some([0.0; 4]));
    }

    #[test]
    fn compute_shaders_and_bad_sizes_are_errors() {
        let dir = std::fs::read_dir(shader("compute")).unwrap();
        let wgsl = dir
            .filter_map(|e| e.ok().map(|e| e.path()))
            .find(|p| p.extension().is_some_and(|e| e == "wgsl"))
            .unwrap();
        let e = bare_scene(&wgsl, [8, 8], 3).err().unwrap();
        assert!(e.contains("--dispatch"), "{e}");
        assert!(parse_size("0x4").is_err());
        assert!(parse_size("12").is_err());
        assert_eq!(parse_size("12x7").unwrap(), [12, 7]);
    }

    #[test]
    fn the_triangle_conforms() {
        if wgsim_conformance::lavapipe_or_skip().is_none() {
            return;
        }
        let args = ConformArgs {
            input: Some(shader("render/triangle.wgsl")),
            tolerance: 0.0,
            max_fraction: 0.0,
            size: Some("64x48".into()),
            vertices: 3,
            dispatch: None,
            buffers: Vec::new(),
            uniforms: Vec::new(),
            entry: None,
            max_ulp: 0,
            diff_dir: None,
            json: true,
            table: Vec::new(),
        };
        assert_eq!(run(args).unwrap(), std::process::ExitCode::SUCCESS);
    }

    #[test]
    fn a_compute_shader_compares_its_buffers() {
        if wgsim_conformance::lavapipe_or_skip().is_none() {
            return;
        }
        let args = ConformArgs {
            input: Some(shader("compute/histogram.wgsl")),
            tolerance: 0.0,
            max_fraction: 0.0,
            size: None,
            vertices: 3,
            dispatch: Some("2".into()),
            buffers: vec!["0:0:4096".into(), "0:1:1024".into()],
            uniforms: Vec::new(),
            entry: None,
            max_ulp: 0,
            diff_dir: None,
            json: true,
            table: Vec::new(),
        };
        assert_eq!(run(args).unwrap(), std::process::ExitCode::SUCCESS);
    }
}
