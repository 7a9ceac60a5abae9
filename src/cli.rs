//! The `wgsim` command line: the subcommands (`bench`, `check`, `compute`,
//! `conform`, `dap`, `debug`, `disasm`, `fuzz`, `render`) and their dispatch. The
//! help text is these doc comments' and those of the argument structs
//! (here, in `compute_cmd`/`render_cmd`, and in `wgsim-args`,
//! `wgsim-bench` and `wgsim-dap`).

use crate::compute_cmd::{compute_cmd, ComputeArgs};
use crate::debug_cmd;
use crate::render_cmd::{render_cmd, RenderArgs};
use clap::{Args, Parser, Subcommand};
use std::path::PathBuf;
use std::process::ExitCode;
use wgsim_args::shader::{load, ShaderArgs};
use wgsim_args::AccuracyArgs;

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
    Conform(wgsim_args::conform::ConformArgs),
    /// Print the bytecode of an entry point beside its WGSL source.
    Disasm(DisasmArgs),
    /// Say for every entry point of WGSL files whether wgsim runs it (ok,
    /// unsupported: FEATURE, or error: DIAGNOSTIC).
    Check(crate::check_cmd::CheckArgs),
    /// Draw a shader's @vertex and @fragment entry points into a PNG.
    Render(RenderArgs),
    /// Measure performance (`bench render`: effect costs and shipped scenes;
    /// `bench accuracy`: every accuracy knob's time against its error).
    Bench(wgsim_bench::BenchArgs),
    /// Step through one compute invocation, fragment (by pixel) or vertex
    /// and its warp in a debugger.
    Debug(wgsim_args::DebugArgs),
    /// Serve the debugger over the Debug Adapter Protocol on stdin/stdout.
    Dap(wgsim_dap::DapArgs),
    /// Fuzz wgsim (`fuzz diff`: generated compute programs run by wgsim and
    /// by wgpu on lavapipe, differences reduced and written out).
    Fuzz(wgsim_args::fuzz::FuzzArgs),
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
            limits: wgsim_args::LimitArgs::default(),
            probe: Vec::new(),
            checks: Vec::new(),
            frames: None,
            every: false,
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
        Command::Check(args) => crate::check_cmd::check_cmd(args),
        Command::Bench(args) => wgsim_bench::run(args),
        Command::Conform(args) => conform_cmd(args),
        Command::Debug(args) => debug_cmd::run(args),
        Command::Dap(args) => wgsim_dap::run(args),
        Command::Fuzz(args) => fuzz_cmd(args),
    }
}

/// Run `wgsim conform`.
#[cfg(feature = "conform")]
fn conform_cmd(args: wgsim_args::conform::ConformArgs) -> Result<ExitCode, String> {
    wgsim_conformance::conform::run(args)
}

/// Run `wgsim conform` in a build without the `conform` feature.
#[cfg(not(feature = "conform"))]
fn conform_cmd(_args: wgsim_args::conform::ConformArgs) -> Result<ExitCode, String> {
    Err(
        "this wgsim was built without the `conform` feature (it needs wgpu and a Vulkan \
         driver such as lavapipe): rebuild with `cargo build --features conform`"
            .into(),
    )
}

/// Run `wgsim fuzz`.
#[cfg(feature = "conform")]
fn fuzz_cmd(args: wgsim_args::fuzz::FuzzArgs) -> Result<ExitCode, String> {
    wgsim_conformance::fuzz::run(args)
}

/// Run `wgsim fuzz` in a build without the `conform` feature.
#[cfg(not(feature = "conform"))]
fn fuzz_cmd(_args: wgsim_args::fuzz::FuzzArgs) -> Result<ExitCode, String> {
    Err(
        "this wgsim was built without the `conform` feature (`wgsim fuzz diff` compares \
         with wgpu on a Vulkan driver such as lavapipe): rebuild with `cargo build --features conform`"
            .into(),
    )
}
