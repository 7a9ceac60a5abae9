//! What a draw did: the counters, stage times and decisions of
//! [`super::draw`] (`--stats`), and the per-pixel shading cost behind heat
//! maps ([`super::heatmap`]).
//!
//! Every stage adds to one [`DrawReport`]: vertex processing and primitive
//! assembly to the draw's, each tile of fragment processing to its own,
//! summed in tile order when the tiles are done.

use super::depth_stencil::DsOutcome;
use std::time::Duration;
use wgsim_vm::exec::Stats;

/// Wall-clock time of each stage of a draw. Times of the per-tile stages
/// are summed over tiles (CPU time when tiles run in parallel).
#[derive(Clone, Copy, Debug, Default)]
pub struct StageTimes {
    pub vertex: Duration,
    /// Primitive assembly, clipping, culling, setup.
    pub primitive: Duration,
    /// Coverage: quads out of the rasterizer.
    pub rasterization: Duration,
    /// Fragment input setup (interpolation) and fragment shader runs.
    pub fragment: Duration,
    /// Depth, stencil, blending and colour writes.
    pub output: Duration,
    pub total: Duration,
}

/// Which optional stages a draw ran (`--stats`).
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub struct StagesRun {
    pub fragment_shader: bool,
    pub helper_lanes: bool,
    pub early_tests: bool,
    pub depth: bool,
    pub stencil: bool,
    pub blending: bool,
    pub multisample: bool,
    pub per_sample_shading: bool,
    pub clipping_planes: bool,
}

/// What a draw did.
#[derive(Clone, Debug, Default)]
pub struct DrawReport {
    /// Why the draw did nothing (an indirect draw WebGPU's validation
    /// turns into a no-op); `None` for a draw that ran.
    pub skipped: Option<String>,
    pub stages: StagesRun,
    /// Vertex shader invocations.
    pub vertices: u64,
    /// Primitives assembled from the topology.
    pub primitives: u64,
    /// Primitives cut by a clip plane (and drawn in part).
    pub clipped: u64,
    /// Primitives dropped by clipping (entirely outside, or clipped away).
    pub clip_rejected: u64,
    /// Fan triangles removed by the cull mode.
    pub culled: u64,
    /// Primitives without coverage at setup (zero area, outside the target,
    /// non-finite).
    pub degenerate: u64,
    /// Primitives (fan triangles, lines, points) rasterized.
    pub rasterized: u64,
    /// 2x2 quads with coverage (counted per tile).
    pub quads: u64,
    /// Fragment shader invocations (not counting helpers).
    pub fragments: u64,
    /// Pixels shaded at least once: `fragments / pixels_shaded` is the
    /// draw's overdraw.
    pub pixels_shaded: u64,
    /// Helper lanes run for derivatives.
    pub helper_lanes: u64,
    /// Lanes of quads left idle (uncovered pixels, no helpers needed).
    pub idle_quad_lanes: u64,
    /// Fragments that executed `discard`.
    pub discarded: u64,
    /// Samples rejected by the stencil test.
    pub stencil_rejected: u64,
    /// Samples rejected by the depth test.
    pub depth_rejected: u64,
    /// Samples written by the output merger.
    pub samples_written: u64,
    /// VM counters of the vertex stage.
    pub vertex_stats: Stats,
    /// VM counters of the fragment stage.
    pub fragment_stats: Stats,
    pub times: StageTimes,
    /// Per-pixel shading counters, row-major (with [`super::RenderOptions::heat`]).
    pub heat: Option<Vec<PixelHeat>>,
}

impl DrawReport {
    /// Fragment shader invocations per shaded pixel (1.0: no overdraw).
    pub fn overdraw(&self) -> f64 {
        if self.pixels_shaded == 0 {
            0.0
        } else {
            self.fragments as f64 / self.pixels_shaded as f64
        }
    }

    /// Count one sample's depth/stencil outcome.
    pub(crate) fn count_depth_stencil(&mut self, outcome: DsOutcome) {
        match outcome {
            DsOutcome::StencilFailed => self.stencil_rejected += 1,
            DsOutcome::DepthFailed => self.depth_rejected += 1,
            DsOutcome::Passed => {}
        }
    }

    /// Add the counters of one tile.
    pub(crate) fn add_tile(&mut self, t: &DrawReport) {
        self.quads += t.quads;
        self.fragments += t.fragments;
        self.pixels_shaded += t.pixels_shaded;
        self.helper_lanes += t.helper_lanes;
        self.idle_quad_lanes += t.idle_quad_lanes;
        self.discarded += t.discarded;
        self.stencil_rejected += t.stencil_rejected;
        self.depth_rejected += t.depth_rejected;
        self.samples_written += t.samples_written;
        self.fragment_stats.merge(&t.fragment_stats);
        self.times.rasterization += t.times.rasterization;
        self.times.fragment += t.times.fragment;
        self.times.output += t.times.output;
    }
}

/// What fragment shading cost at one pixel (for heat maps).
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct PixelHeat {
    /// Fragment shader invocations (overdraw).
    pub invocations: u32,
    /// Instructions the warps that shaded it issued.
    pub cost: u64,
    /// Sum over invocations of their warp's SIMD efficiency.
    pub simd: f32,
}
