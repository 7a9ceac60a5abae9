//! `wgsim bench`: the benchmark harnesses of the `wgsim` binary, as a
//! library it dispatches to.
//!
//! - [`render`] (`wgsim bench render`): what each render pipeline effect
//!   costs (the synthetic scenes of `shaders/bench/`, as ratios to
//!   `minimal`) and how long the shipped scenes take to draw.
//! - [`accuracy`] (`wgsim bench accuracy`): what each accuracy knob costs in
//!   time and buys in error, with error-against-time charts drawn with
//!   plotters (only this crate depends on plotters); `--readme` fills the
//!   marked blocks of a Markdown file ([`readme`]).
//!
//! The clap definitions of the commands live here too, so `wgsim`'s help
//! text for them comes from these doc comments. The harnesses read the
//! scenes of the workspace's `shaders/` directory (`paths`).

pub mod accuracy;
mod paths;
pub mod readme;
pub mod render;

use clap::{Args, Subcommand};
use render::RenderBenchArgs;
use std::process::ExitCode;

/// `wgsim bench`: performance measurements.
#[derive(Args)]
pub struct BenchArgs {
    #[command(subcommand)]
    pub command: BenchCommand,
}

/// What to measure.
#[derive(Subcommand)]
pub enum BenchCommand {
    /// Time the render pipeline: the cost of each effect (synthetic scenes
    /// of shaders/bench/, as ratios to `minimal`) and the shipped scenes of
    /// shaders/scenes/ (medians of several runs).
    Render(RenderBenchArgs),
    /// What each accuracy knob costs in time and buys in error, against a
    /// reference at the highest accuracy: a table (also CSV and Markdown)
    /// and an error-against-time chart with the Pareto front.
    Accuracy(accuracy::AccuracyBenchArgs),
}

/// Run `wgsim bench ...`.
pub fn run(args: BenchArgs) -> Result<ExitCode, String> {
    match args.command {
        BenchCommand::Render(args) => render::run(args),
        BenchCommand::Accuracy(args) => accuracy::run(args),
    }
}
