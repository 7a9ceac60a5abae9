//! `wgsim conform`'s arguments: what to draw or dispatch with wgsim and
//! with wgpu on lavapipe, and how far apart the results may be. The
//! comparison itself is the conformance crate's (`wgsim_conformance::conform`,
//! built with the binary's `conform` feature); the arguments live here so
//! that `wgsim conform --help` is the same with or without it.

use clap::Args;
use std::path::PathBuf;

/// Arguments of `wgsim conform`.
#[derive(Args)]
pub struct ConformArgs {
    /// A scene (.toml), a bare render shader (.wgsl: one @vertex and one
    /// @fragment entry point, no bindings), or a directory (every *.toml in
    /// it, sorted). Not needed with `--table`.
    pub input: Option<PathBuf>,
    /// Largest per-channel difference not counted: LSB for unorm formats,
    /// absolute for float and depth formats.
    #[arg(long, default_value_t = 1.0)]
    pub tolerance: f32,
    /// Fraction of pixels that may be over the tolerance (0 to 1).
    #[arg(long, default_value_t = 0.0)]
    pub max_fraction: f64,
    /// Target size WxH (a bare shader: default 256x256; a scene: its targets
    /// without their own size).
    #[arg(long, value_name = "WxH")]
    pub size: Option<String>,
    /// Vertices a bare shader draws (triangle-list).
    #[arg(long, default_value_t = 3)]
    pub vertices: u32,
    /// A compute shader: workgroups to dispatch, X[,Y[,Z]] (compares its
    /// storage buffers instead of images).
    #[arg(long, value_name = "X[,Y[,Z]]")]
    pub dispatch: Option<String>,
    /// A compute shader's storage buffer: G:B:SIZE (zero-filled) or G:B=FILE.
    #[arg(long = "buffer", value_name = "G:B:SIZE|G:B=FILE")]
    pub buffers: Vec<String>,
    /// A compute shader's uniform buffer: G:B=FILE.
    #[arg(long = "uniform", value_name = "G:B=FILE")]
    pub uniforms: Vec<String>,
    /// A compute shader's entry point (needed when it has several).
    #[arg(long)]
    pub entry: Option<String>,
    /// ULP two `f32` buffer elements may be apart (integers are exact).
    #[arg(long, default_value_t = 0)]
    pub max_ulp: u64,
    /// Write a diff image per target here (SCENE-TARGET-diff.png).
    #[arg(long, value_name = "DIR")]
    pub diff_dir: Option<PathBuf>,
    /// Print one JSON object with every number instead of lines.
    #[arg(long)]
    pub json: bool,
    /// Run every conformance family (render and compute) and write the
    /// Markdown conformance table to FILE (e.g. docs/conformance.md);
    /// repeatable. A file that holds the markers `<!-- conformance-table -->`
    /// and `<!-- /conformance-table -->` (README.md) gets only the text
    /// between them replaced.
    #[arg(long, value_name = "FILE")]
    pub table: Vec<PathBuf>,
}
