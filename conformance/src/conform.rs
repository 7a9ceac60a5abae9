//! `wgsim conform`: draw scenes (or a bare shader) with wgsim and with
//! wgpu on lavapipe and compare every readable target, or run a compute
//! shader on both and compare its storage buffers. The `wgsim` binary
//! parses the arguments ([`ConformArgs`], in `wgsim-args`) and calls
//! [`run`] when it is built with its `conform` feature; `--table` runs
//! every family instead, `--shard I/N` a part of them, and `--merge` joins
//! the parts' reports ([`crate::table`]).

// Output that stops quietly when the reader goes away (`wgsim conform ...
// | head`) instead of panicking on a broken pipe.
macro_rules! println {
    ($($t:tt)*) => {{
        use std::io::Write as _;
        let _ = writeln!(std::io::stdout(), $($t)*);
    }};
}

use crate::compare::{compare_images, Tolerance};
use crate::render::{render_frames, unreadable_reason};
use crate::Lavapipe;
use std::path::{Path, PathBuf};
use std::process::ExitCode;
use wgsim_args::conform::ConformArgs;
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
        frames: args.frames.unwrap_or(0),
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
fn compute(args: &ConformArgs, dispatch: &str, lavapipe: &Lavapipe) -> Result<ExitCode, String> {
    use crate::{compare_buffers, BufferKind, ElemKind};
    use wgsim_vm::bytecode::MemoryKind;
    let groups = wgsim_args::parse_dispatch(dispatch)?;
    let mut buffers = Vec::new();
    for b in &args.buffers {
        buffers.push(wgsim_args::parse_buffer(b, "--buffer", true)?);
    }
    for u in &args.uniforms {
        buffers.push(wgsim_args::parse_buffer(u, "--uniform", false)?);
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
    for ((g, b, _, kind, slot), (ours, theirs)) in specs.iter().zip(buffers.iter().zip(&reference))
    {
        if *kind != BufferKind::Storage {
            continue;
        }
        if slot.type_name.contains("f16") {
            // Halves, two to a word: compared scalar by scalar in the
            // buffer's WGSL type (ULPs of f16 for the f16s).
            let tol = crate::buffers::FloatTolerance {
                max_ulp: args.max_ulp,
                max_abs: 0.0,
            };
            let c = crate::buffers::compare_typed(
                &ours.data,
                theirs,
                &slot.vars,
                tol,
                crate::buffers::BufferOrder::InPlace,
            );
            all_pass &= c.is_match();
            if !args.json {
                println!(
                    "{name} @group({g}) @binding({b}) {}: {} of {} scalars differ, max {} ULP, {}",
                    slot.name,
                    c.mismatches,
                    c.scalars,
                    c.max_ulp,
                    if c.is_match() { "PASS" } else { "FAIL" }
                );
                if let Some((path, x, y)) = &c.first {
                    println!("  first: {path}: wgsim {x}, lavapipe {y}");
                }
            }
            rows.push(serde_json::json!({
                "shader": name, "group": g, "binding": b, "name": slot.name,
                "elements": c.scalars, "mismatches": c.mismatches, "max_ulp": c.max_ulp,
                "pass": c.is_match(),
            }));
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
pub fn bare_scene(path: &Path, size: [u32; 2], vertices: u32) -> Result<Scene, String> {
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

pub fn parse_size(text: &str) -> Result<[u32; 2], String> {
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

/// Run `wgsim conform`: compare `args`' scenes, shader or table with
/// lavapipe; exit status 1 when something is beyond its tolerance.
pub fn run(args: ConformArgs) -> Result<ExitCode, String> {
    if !args.tolerance.is_finite() || args.tolerance < 0.0 {
        return Err(format!(
            "--tolerance {}: a finite difference, at least 0",
            args.tolerance
        ));
    }
    if !args.max_abs.is_finite() || args.max_abs < 0.0 {
        return Err(format!(
            "--max-abs {}: a finite difference, at least 0",
            args.max_abs
        ));
    }
    if !(0.0..=1.0).contains(&args.max_fraction) {
        return Err(format!(
            "--max-fraction {}: a fraction between 0 and 1",
            args.max_fraction
        ));
    }
    wgsim_runtime::limits::MAX_VERTEX_INVOCATIONS_PER_DRAW
        .check("--vertices", args.vertices.into())?;
    let tolerance = Tolerance {
        max_channel: args.tolerance,
        max_fraction_over: args.max_fraction,
        why: "given on the command line",
    };
    let given_input = args.input.is_some() || args.dispatch.is_some();
    if !args.merge.is_empty() {
        if args.shard.is_some() || given_input {
            return Err("--merge combines the shards' reports: give it no --shard, input or --dispatch (add --table FILE for the table, --json for the merged report)".into());
        }
        return crate::table::merge(&args.merge, &args.table, args.json);
    }
    if let Some(shard) = args.shard {
        if given_input {
            return Err(format!(
                "--shard {shard} splits the cases of the conformance table (`--table`): give it no input or --dispatch"
            ));
        }
        if !args.table.is_empty() {
            return Err(format!(
                "--shard {shard} runs part of the table's cases and writes no table: leave --table to `--merge`, and give --json to write this shard's report"
            ));
        }
        return crate::table::run(&[], Lavapipe::get()?, shard, args.json);
    }
    let lavapipe = Lavapipe::get()?;
    if !args.table.is_empty() {
        return crate::table::run(
            &args.table,
            lavapipe,
            wgsim_args::conform::Shard::ALL,
            args.json,
        );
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
    let mut buffer_rows = Vec::new();
    for (name, scene) in &scenes {
        let options = SceneOptions {
            frames: args.frames.unwrap_or(0),
            ..SceneOptions::default()
        };
        let ours = scene
            .render(&options)
            .map_err(|e| format!("{name}: wgsim: {e}"))?;
        let reference = render_frames(scene, scene.frames(&options))
            .map_err(|e| format!("{name}: lavapipe: {e}"))?;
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
            let (Some(mine), Some(theirs)) =
                (ours.targets.get(target), reference.targets.get(target))
            else {
                return Err(format!("{name} {target}: missing on one side"));
            };
            let c = compare_images(mine, theirs, &tolerance)
                .map_err(|e| format!("{name} {target}: {e}"))?;
            let pass = c.passes(&tolerance);
            all_pass &= pass;
            if let Some(dir) = &args.diff_dir {
                let file = format!("{name}-{target}-diff.png");
                c.save_diff_png(&wgsim_runtime::output::path_in(dir, &file)?)?;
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
        let file_name = scene
            .path
            .file_name()
            .map(|f| f.to_string_lossy().into_owned())
            .unwrap_or_default();
        let compared = crate::scenes::compare_written_buffers(
            &file_name,
            scene,
            &ours.buffers,
            &reference.buffers,
            crate::buffers::FloatTolerance {
                max_ulp: args.max_ulp,
                max_abs: args.max_abs,
            },
        )
        .map_err(|e| format!("{name}: {e}"))?;
        for (buffer, c) in compared {
            let pass = c.is_match();
            all_pass &= pass;
            if !args.json {
                println!(
                    "{name} buffer {buffer}: {} of {} values differ, max {} ULP, max abs {:e}, {}",
                    c.mismatches,
                    c.scalars,
                    c.max_ulp,
                    c.max_abs,
                    if pass { "PASS" } else { "FAIL" }
                );
                if let Some(e) = crate::scenes::expected_buffer(&file_name, &buffer) {
                    println!("  compared as KNOWN_DIFFERENCES.md lists it: {}", e.why);
                }
                if let Some((at, x, y)) = &c.first {
                    println!("  first: {at}: wgsim {x}, lavapipe {y}");
                }
            }
            buffer_rows.push(serde_json::json!({
                "scene": name,
                "buffer": buffer,
                "values": c.scalars,
                "mismatches": c.mismatches,
                "max_ulp": c.max_ulp,
                "max_abs": num(c.max_abs),
                "first": c.first.as_ref().map(|(at, x, y)| serde_json::json!({"at": at, "wgsim": x, "lavapipe": y})),
                "pass": pass,
            }));
        }
    }
    if args.json {
        let out = serde_json::json!({
            "reference": lavapipe.describe(),
            "tolerance": { "max_channel": args.tolerance, "max_fraction_over": args.max_fraction },
            "targets": rows,
            "buffers": buffer_rows,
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

#[cfg(test)]
mod tests {
    use super::*;
    use std::path::{Path, PathBuf};

    fn shader(name: &str) -> PathBuf {
        Path::new(env!("CARGO_MANIFEST_DIR"))
            .join("../shaders")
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
        if crate::lavapipe_or_skip().is_none() {
            return;
        }
        let args = ConformArgs {
            input: Some(shader("render/triangle.wgsl")),
            tolerance: 0.0,
            max_fraction: 0.0,
            size: Some("64x48".into()),
            vertices: 3,
            frames: None,
            dispatch: None,
            buffers: Vec::new(),
            uniforms: Vec::new(),
            entry: None,
            max_ulp: 0,
            max_abs: 0.0,
            diff_dir: None,
            json: true,
            table: Vec::new(),
            shard: None,
            merge: Vec::new(),
        };
        assert_eq!(run(args).unwrap(), std::process::ExitCode::SUCCESS);
    }

    #[test]
    fn a_compute_shader_compares_its_buffers() {
        if crate::lavapipe_or_skip().is_none() {
            return;
        }
        let args = ConformArgs {
            input: Some(shader("compute/histogram.wgsl")),
            tolerance: 0.0,
            max_fraction: 0.0,
            size: None,
            vertices: 3,
            frames: None,
            dispatch: Some("2".into()),
            buffers: vec!["0:0:4096".into(), "0:1:1024".into()],
            uniforms: Vec::new(),
            entry: None,
            max_ulp: 0,
            max_abs: 0.0,
            diff_dir: None,
            json: true,
            table: Vec::new(),
            shard: None,
            merge: Vec::new(),
        };
        assert_eq!(run(args).unwrap(), std::process::ExitCode::SUCCESS);
    }

    #[test]
    fn shard_and_merge_refuse_what_they_cannot_combine_with() {
        use wgsim_args::conform::Shard;
        let base = || ConformArgs {
            input: None,
            tolerance: 1.0,
            max_fraction: 0.0,
            size: None,
            vertices: 3,
            frames: None,
            dispatch: None,
            buffers: Vec::new(),
            uniforms: Vec::new(),
            entry: None,
            max_ulp: 0,
            max_abs: 0.0,
            diff_dir: None,
            json: true,
            table: Vec::new(),
            shard: None,
            merge: Vec::new(),
        };
        let shard = Some(Shard { index: 2, count: 3 });
        let cases = [
            (
                ConformArgs {
                    shard,
                    table: vec!["t.md".into()],
                    ..base()
                },
                "--shard 2/3 runs part of the table's cases and writes no table",
            ),
            (
                ConformArgs {
                    shard,
                    input: Some(shader("render/triangle.wgsl")),
                    ..base()
                },
                "--shard 2/3 splits the cases of the conformance table",
            ),
            (
                ConformArgs {
                    shard,
                    dispatch: Some("1".into()),
                    ..base()
                },
                "give it no input or --dispatch",
            ),
            (
                ConformArgs {
                    shard,
                    merge: vec!["a.json".into()],
                    ..base()
                },
                "--merge combines the shards' reports",
            ),
            (
                ConformArgs {
                    merge: vec!["/nonexistent/a.json".into()],
                    ..base()
                },
                "--merge /nonexistent/a.json",
            ),
        ];
        for (args, text) in cases {
            let e = run(args).err().unwrap();
            assert!(e.contains(text), "{e}");
        }
    }
}
