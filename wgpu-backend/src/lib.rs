//! wgsim as a wgpu backend: a wgpu program runs on wgsim's virtual GPU by
//! creating its instance with [`instance()`] in place of
//! `wgpu::Instance::new(..)`; nothing else in the program changes.
//!
//! ```no_run
//! let instance = wgsim_wgpu::instance();
//! let adapter = pollster::block_on(instance.request_adapter(&Default::default())).unwrap();
//! assert!(adapter.get_info().name.contains("wgsim"));
//! ```
//!
//! The backend implements wgpu 30's custom-backend interface
//! (`wgpu::custom`): every object the program creates is one of this
//! crate's (`Buffer`, `ComputePipeline`, ...), which keeps what the
//! runtime needs (the buffer's words, the compiled program) and validates
//! its use as WebGPU does, reporting misuse as `wgpu::Error::Validation`
//! through the device's error scopes or its uncaptured-error handler
//! (which, by default, panics with the message, as wgpu's own does).
//!
//! # What runs
//!
//! Buffers (mapping, `write_buffer`, copies, clears); textures (1D, 2D,
//! arrays, cubes, 3D, mip levels, multisampled render targets, also
//! sampled as `texture_multisampled_2d`), views,
//! samplers, `write_texture` and buffer/texture copies; shader modules
//! from WGSL (compiled per pipeline, with its entry point and override
//! constants); bind group and pipeline layouts (explicit, or derived from
//! the shaders for `layout: None`); bind groups of buffers (offsets,
//! sizes, dynamic offsets), texture views and samplers; compute pipelines
//! and passes; render pipelines and passes (vertex and index buffers,
//! direct, indexed and indirect draws, instancing, viewport, scissor,
//! blend constant, stencil reference, load and store ops, depth/stencil,
//! MSAA with resolve targets, several colour targets); render bundles;
//! occlusion queries; error scopes.
//! Work is validated when it is submitted and runs in order on the
//! device's queue thread, so the submitting thread is free until it waits
//! (`poll(Wait)`); map and work-done callbacks run from `poll` or after a
//! submission on the caller's thread, once the work before them is done,
//! never while the backend holds a lock.
//!
//! Refused with a validation error naming the call (the objects they
//! return are invalid): timestamp and pipeline-statistics queries,
//! immediates, acceleration structures, mesh shaders, surfaces (see the
//! README).

mod capture;
mod command;
mod device;
mod error;
mod instance;
mod render;
mod resource;
mod shader;
mod shared;
mod texture;

pub use instance::Context;
/// The wgpu this backend serves (for programs and tests that reach it
/// through this crate).
pub use wgpu;

/// How the virtual GPU runs a program's work.
#[derive(Clone, Debug)]
pub struct Options {
    /// Lanes per warp: 1, 2, 4, 8, 16, 32 or 64.
    pub warp_size: usize,
    /// Worker threads for a dispatch's workgroups (1: bit-reproducible
    /// even for programs whose workgroups race).
    pub threads: usize,
    /// How float built-ins are computed.
    pub math: wgsim_vm::precision::MathMode,
    /// Where each submission is written as a scene directory that
    /// `wgsim render`, `wgsim compute` and `wgsim debug` replay (see the
    /// `capture` module); by default the `WGSIM_CAPTURE` environment
    /// variable's directory, if it is set.
    pub capture: Option<std::path::PathBuf>,
    /// Which submissions are captured; by default
    /// `WGSIM_CAPTURE_SUBMISSIONS`: `N`, `FIRST..LAST` (both included),
    /// `FIRST..`, or `markers` (an unreadable value captures nothing and
    /// says so), else all.
    pub capture_submissions: CaptureSubmissions,
}

/// Which submissions a capture writes.
#[derive(Clone, Debug, Default, PartialEq, Eq)]
pub enum CaptureSubmissions {
    #[default]
    All,
    /// Those numbered so (from 1, per queue).
    Numbered(std::ops::RangeInclusive<u64>),
    /// From the submission holding an encoder's
    /// `insert_debug_marker("wgsim-capture-begin")` to the one holding
    /// `insert_debug_marker("wgsim-capture-end")`, both included (again at
    /// the next begin marker).
    BetweenMarkers,
}

impl Default for Options {
    fn default() -> Options {
        Options {
            warp_size: 32,
            threads: 1,
            math: wgsim_vm::precision::MathMode::default(),
            capture: std::env::var_os("WGSIM_CAPTURE")
                .filter(|d| !d.is_empty())
                .map(std::path::PathBuf::from),
            capture_submissions: match std::env::var("WGSIM_CAPTURE_SUBMISSIONS") {
                Err(_) => CaptureSubmissions::All,
                Ok(s) => capture::parse_submissions(&s).unwrap_or_else(|e| {
                    eprintln!(
                        "wgsim-wgpu: WGSIM_CAPTURE_SUBMISSIONS={s}: {e}; nothing is captured"
                    );
                    // Submissions count from 1: `0..=0` holds none.
                    CaptureSubmissions::Numbered(0..=0)
                }),
            },
        }
    }
}

/// A wgpu instance whose one adapter is wgsim's virtual GPU, with the
/// default [`Options`].
pub fn instance() -> wgpu::Instance {
    instance_with(Options::default())
}

/// [`instance()`] with `options`. A warp size the VM does not run is
/// replaced by the default (32); `threads` of 0 means 1.
pub fn instance_with(mut options: Options) -> wgpu::Instance {
    if !wgsim_vm::exec::WIDTHS.contains(&options.warp_size) {
        options.warp_size = Options::default().warp_size;
    }
    options.threads = options.threads.max(1);
    wgpu::Instance::from_custom(Context::new(options))
}
