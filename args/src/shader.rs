//! A shader given on the command line: the WGSL file parsed, its
//! pipeline-overridable constants set (`--override NAME=VALUE`), and the
//! entry points compiled (named, or the only one of their stage).

use clap::Args;
use std::path::{Path, PathBuf};
use wgsim_compiler::{compile, CompileOptions, ShaderModule};
use wgsim_vm::bytecode::{Program, Stage};

/// A shader file with its entry point and overrides (`wgsim compute`,
/// `wgsim disasm`).
#[derive(Args)]
pub struct ShaderArgs {
    /// The WGSL file.
    pub shader: PathBuf,
    /// The entry point (needed when the shader has several).
    #[arg(long)]
    pub entry: Option<String>,
    /// Pipeline-overridable constant: NAME=VALUE (repeatable).
    #[arg(long = "override", value_name = "NAME=VALUE")]
    pub overrides: Vec<String>,
}

/// The module and the compiled entry point `args` name.
pub fn load(args: &ShaderArgs) -> Result<(ShaderModule, Program), String> {
    load_checked(args, false)
}

/// [`load`], with bounds checks compiled in when `check_bounds` (`--check bounds`).
pub fn load_checked(
    args: &ShaderArgs,
    check_bounds: bool,
) -> Result<(ShaderModule, Program), String> {
    let module = parse_module(&args.shader)?;
    let mut options = compile_options(&args.overrides)?;
    options.check_bounds = check_bounds;
    let program = compile(&module, args.entry.as_deref(), &options).map_err(|d| d.to_string())?;
    Ok((module, program))
}

/// The WGSL file at `path`, parsed.
pub fn parse_module(path: &Path) -> Result<ShaderModule, String> {
    let source = std::fs::read_to_string(path)
        .map_err(|e| format!("cannot read shader {}: {e}", path.display()))?;
    ShaderModule::parse(&path.display().to_string(), &source).map_err(|d| d.to_string())
}

/// Compile options with the `--override NAME=VALUE` constants set.
pub fn compile_options(overrides: &[String]) -> Result<CompileOptions, String> {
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

/// An override's value: a number, or `true` (1) and `false` (0).
fn parse_number(s: &str) -> Option<f64> {
    match s {
        "true" => Some(1.0),
        "false" => Some(0.0),
        _ => s.parse().ok(),
    }
}

/// The most vertices `render` draws: this slice keeps every vertex's outputs
/// in memory for the whole draw.
pub const MAX_VERTICES: u32 = 1 << 24;

/// A bare shader's vertex and fragment programs, as `wgsim render` and
/// `wgsim debug` draw it: `vertices` checked, the entry points picked
/// (named ones, or the only one of each stage), the overrides applied,
/// bounds checks compiled in when asked.
pub fn bare_programs(
    input: &Path,
    vertices: u32,
    (vertex_entry, fragment_entry): (Option<&str>, Option<&str>),
    overrides: &[String],
    check_bounds: bool,
) -> Result<(ShaderModule, Program, Program), String> {
    if vertices > MAX_VERTICES {
        return Err(format!(
            "--vertices {vertices}: at most {MAX_VERTICES} vertices in one draw"
        ));
    }
    let module = parse_module(input)?;
    let vs_name = pick_entry(&module, Stage::Vertex, vertex_entry, "--vertex-entry")?;
    let fs_name = pick_entry(&module, Stage::Fragment, fragment_entry, "--fragment-entry")?;
    let options = CompileOptions {
        check_bounds,
        ..compile_options(overrides)?
    };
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
