//! Fragment processing (WebGPU #fragment-processing) and the per-sample
//! output merging that follows it, for one tile of the framebuffer.
//!
//! Covered pixels run in warps made of 2x2 quads (lanes `4q..4q+3` are quad
//! `q`'s top-left, top-right, bottom-left, bottom-right pixels; quads of
//! consecutive primitives may share a warp; with `W < 4` a quad spans
//! `4/W` warps, which only shaders without derivatives may do). Inputs are
//! interpolated at the pixel centre or the input's sampling point.
//!
//! Only what the shader and state need runs:
//! - **Helper lanes** (uncovered pixels of a covered quad, executing but
//!   never writing) only when the shader uses derivatives, implicit-LOD
//!   sampling or subgroup operations ([`Program::uses_derivatives`]);
//!   otherwise those lanes are simply inactive.
//! - **Early depth and stencil tests**, before shading, when the shader
//!   neither discards nor writes `frag_depth` (then the result is the same
//!   as testing after shading, and failing fragments are never shaded).
//! - **Per-sample shading** only when the shader reads `sample_index` or
//!   interpolates at `@interpolate(.., sample)`; otherwise each pixel runs
//!   once and its colour goes to every covered sample that passes.
//! - Depth, stencil, blending: as [`MergeState`] decided for the pipeline.

use super::attachment::{ColorAttachment, DepthStencilAttachment};
use super::capture::{
    DrawHooks, FragmentCapture, FragmentRecord, LaneId, SampleTest, WarpRun, WarpStart,
};
use super::interstage::{slot, used_registers};
pub use super::interstage::{FragmentLayout, Varying};
use super::merge::MergeState;
use super::primitive_assembly::Primitive;
use super::report::DrawReport;
pub use super::report::PixelHeat;
use super::vertex_processing::Vertices;
use crate::error::RuntimeError;
use crate::raster::coverage::{rasterize, QuadCoverage, TileSize};
use crate::raster::interpolation::{eval_point, frag_coord};
use crate::raster::varying::Sampling;
use crate::raster::{PixelBounds, RasterState};
use std::time::Instant;
use wgsim_vm::bytecode::{BuiltIn, IoBinding, Op, Program, Reg};
use wgsim_vm::exec::{ExecOptions, Memory, Status, Warp};
use wgsim_vm::texture::TextureUnit;

/// Where a fragment input register's value comes from.
#[derive(Clone, Copy, Debug)]
enum Source {
    /// `@builtin(position)` component 0..4.
    Position(u32),
    FrontFacing,
    SampleIndex,
    SampleMask,
    /// The primitive's index in its instance.
    PrimitiveIndex,
    /// The warp's width.
    SubgroupSize,
    /// The lane (in a quad warp, quad `q`'s pixels are lanes `4q..4q + 4`).
    SubgroupInvocationId,
    Smooth(usize),
    Flat(usize),
}

/// What the fragment program of a draw is, decided once per draw and
/// shared by every tile.
pub struct FragmentProgram<'a> {
    pub program: &'a Program,
    layout: &'a FragmentLayout,
    inputs: Vec<(Reg, Source)>,
    /// Per colour target: the `@location(i)` output registers and count.
    colors: Vec<Option<(Reg, u32)>>,
    /// `@location(0) @blend_src(1)`: the second source colour of
    /// dual-source blending, for colour target 0.
    second_color: Option<(Reg, u32)>,
    frag_depth: Option<Reg>,
    sample_mask: Option<Reg>,
    pub memories: &'a [Memory<'a>],
    pub textures: &'a dyn TextureUnit,
    pub exec: ExecOptions,
    /// Lanes per warp (at least 4 with derivatives).
    pub width: usize,
    /// Quads carry helper lanes.
    pub helpers: bool,
    /// The program may `discard`.
    pub discards: bool,
    /// The shader runs once per covered sample.
    pub per_sample: bool,
    /// How float built-ins are computed.
    pub math: wgsim_vm::precision::MathMode,
}

impl<'a> FragmentProgram<'a> {
    /// Decide the fragment stage for `program` drawing into `targets`
    /// colour targets (`writes[i]`: target `i` has a format and a non-empty
    /// write mask, so the shader must output `@location(i)`).
    #[allow(clippy::too_many_arguments)]
    pub fn new(
        program: &'a Program,
        layout: &'a FragmentLayout,
        writes: &[bool],
        memories: &'a [Memory<'a>],
        textures: &'a dyn TextureUnit,
        exec: ExecOptions,
        width: usize,
    ) -> Result<FragmentProgram<'a>, RuntimeError> {
        let used = used_registers(program);
        let is_used = |r: Reg| used.get(r.idx()).copied().unwrap_or(false);
        let mut inputs = Vec::new();
        let mut per_sample = layout.smooth.iter().any(|v| v.sampling == Sampling::Sample);
        for input in &program.inputs {
            match input.binding {
                IoBinding::BuiltIn(BuiltIn::Position) => {
                    for c in 0..input.components.min(4) {
                        inputs.push((input.first.offset(c), Source::Position(c)));
                    }
                }
                IoBinding::BuiltIn(BuiltIn::FrontFacing) => {
                    inputs.push((input.first, Source::FrontFacing))
                }
                IoBinding::BuiltIn(BuiltIn::SampleIndex) => {
                    if is_used(input.first) {
                        per_sample = true;
                    }
                    inputs.push((input.first, Source::SampleIndex))
                }
                IoBinding::BuiltIn(BuiltIn::SampleMask) => {
                    inputs.push((input.first, Source::SampleMask))
                }
                IoBinding::BuiltIn(BuiltIn::SubgroupSize) => {
                    inputs.push((input.first, Source::SubgroupSize))
                }
                IoBinding::BuiltIn(BuiltIn::PrimitiveIndex) => {
                    inputs.push((input.first, Source::PrimitiveIndex))
                }
                IoBinding::BuiltIn(BuiltIn::SubgroupInvocationId) => {
                    inputs.push((input.first, Source::SubgroupInvocationId))
                }
                IoBinding::Location(_) => {}
                _ => {
                    return Err(RuntimeError::UnsupportedInput {
                        entry: program.entry.clone(),
                        name: input.name.clone(),
                        binding: input.binding,
                    })
                }
            }
        }
        inputs.extend(
            layout
                .smooth
                .iter()
                .enumerate()
                .map(|(c, v)| (v.fragment_reg, Source::Smooth(c))),
        );
        inputs.extend(
            layout
                .flat
                .iter()
                .enumerate()
                .map(|(c, v)| (v.fragment_reg, Source::Flat(c))),
        );
        inputs.retain(|&(r, _)| is_used(r));
        let mut colors = Vec::new();
        for (i, &writes) in writes.iter().enumerate() {
            let out = slot(&program.outputs, IoBinding::Location(i as u32));
            match out {
                Some(s) => colors.push(Some((s.first, s.components))),
                None if writes => {
                    return Err(RuntimeError::MissingOutput {
                        file: program.debug.file.clone(),
                        entry: program.entry.clone(),
                        what: format!("a @location({i}) output for colour target {i}"),
                    })
                }
                None => colors.push(None),
            }
        }
        let builtin = |b| slot(&program.outputs, IoBinding::BuiltIn(b)).map(|s| s.first);
        let helpers = program.uses_derivatives;
        let width = if helpers { width.max(4) } else { width };
        Ok(FragmentProgram {
            program,
            layout,
            inputs,
            colors,
            second_color: slot(&program.outputs, IoBinding::SecondBlendSource)
                .map(|s| (s.first, s.components)),
            frag_depth: builtin(BuiltIn::FragDepth),
            sample_mask: builtin(BuiltIn::SampleMask),
            memories,
            textures,
            exec,
            width,
            helpers,
            discards: program.code.iter().any(|op| matches!(op, Op::Kill { .. })),
            per_sample,
            math: wgsim_vm::precision::MathMode::default(),
        })
    }

    /// The same stage computing float built-ins in `math`.
    pub fn with_math(mut self, math: wgsim_vm::precision::MathMode) -> Self {
        self.math = math;
        self
    }

    /// Whether depth and stencil tests may run before shading.
    pub fn early_tests(&self) -> bool {
        !self.discards && self.frag_depth.is_none()
    }
}

/// A horizontal band of the framebuffer and its local copy of the
/// attachments (local rows `0..height` are framebuffer rows `y0..`).
pub struct Tile {
    pub bounds: PixelBounds,
    pub colors: Vec<Option<ColorAttachment>>,
    pub depth: Option<DepthStencilAttachment>,
    /// Per-pixel shading counters, when asked.
    pub heat: Option<Vec<PixelHeat>>,
    /// One bit per pixel: shaded at least once (for the overdraw ratio).
    pub shaded: Vec<u64>,
}

/// Everything one tile's fragment work reads.
pub struct TileInputs<'a> {
    pub fragment: Option<&'a FragmentProgram<'a>>,
    pub merge: &'a MergeState,
    pub primitives: &'a [Primitive],
    pub vertices: &'a Vertices,
    pub state: &'a RasterState,
    /// `GPUMultisampleState.mask`.
    pub sample_mask: u32,
    pub alpha_to_coverage: bool,
    /// The viewport's depth range, to clamp `frag_depth`.
    pub depth_range: [f32; 2],
    /// A debugger's hooks ([`DrawHooks::none`] normally).
    pub hooks: &'a DrawHooks<'a>,
}

/// A covered quad and the index of its primitive.
type Quad = (QuadCoverage, u32);

/// Rasterize and shade the primitives `list` (indices into
/// `inputs.primitives`, in draw order) over `tile`.
pub fn shade_tile(
    inputs: &TileInputs,
    list: &[u32],
    tile: &mut Tile,
    report: &mut DrawReport,
) -> Result<(), RuntimeError> {
    let mut shader = match inputs.fragment {
        Some(f) => Some(TileShader::new(f)?),
        None => None,
    };
    let per_warp = shader.as_ref().map_or(16, |s| (s.program.width / 4).max(1));
    let mut pending: Vec<Quad> = Vec::new();
    let tile_size = TileSize::default();
    let pattern = inputs.state.pattern();
    for &p in list {
        let prim = &inputs.primitives[p as usize];
        let Some(bounds) = prim.bounds.intersect(&tile.bounds) else {
            continue;
        };
        let t = Instant::now();
        let start = pending.len();
        rasterize(&prim.edges, bounds, pattern, tile_size, |q| {
            pending.push((q, p))
        });
        report.quads += (pending.len() - start) as u64;
        report.times.rasterization += t.elapsed();
        if pending.len() >= per_warp * 4 {
            let full = pending.len() / per_warp * per_warp;
            shade_quads(inputs, shader.as_mut(), &pending[..full], tile, report)?;
            pending.drain(..full);
        }
    }
    shade_quads(inputs, shader.as_mut(), &pending, tile, report)?;
    if let Some(s) = shader {
        report.fragment_stats.merge(&s.warp_stats());
    }
    Ok(())
}

/// A tile's fragment warp and its input staging.
struct TileShader<'a> {
    program: &'a FragmentProgram<'a>,
    warp: Warp,
    columns: Vec<[u32; 64]>,
}

impl<'a> TileShader<'a> {
    fn new(program: &'a FragmentProgram<'a>) -> Result<TileShader<'a>, RuntimeError> {
        let mut warp = Warp::new(program.program, program.width)
            .map_err(|e| RuntimeError::from_trap(program.program, e, None))?;
        warp.set_math_mode(program.math);
        Ok(TileShader {
            program,
            warp,
            columns: vec![[0; 64]; program.inputs.len()],
        })
    }

    fn warp_stats(mut self) -> wgsim_vm::exec::Stats {
        self.warp.take_stats()
    }
}

/// The texel index, in a tile's attachments, of framebuffer pixel `(x, y)`,
/// sample `s`.
fn local_index(bounds: PixelBounds, samples: u32, x: u32, y: u32, s: u32) -> usize {
    let (lx, ly) = (x - bounds.x0, y - bounds.y0);
    ((ly as usize * bounds.width() as usize + lx as usize) * samples as usize) + s as usize
}

/// Depth/stencil test every sample of `mask` at its interpolated depth
/// (or `depth` for all of them); the samples that pass.
fn test_samples(
    inputs: &TileInputs,
    tile: &mut Tile,
    prim: &Primitive,
    pixel: (u32, u32),
    mask: u16,
    depth: Option<f32>,
    report: &mut DrawReport,
) -> u16 {
    test_each(inputs, tile, prim, pixel, mask, depth, |_, outcome| {
        report.count_depth_stencil(outcome)
    })
}

/// [`test_samples`], handing each sample's test to `on_test` (which
/// counts it, and for pixel history records it).
fn test_each(
    inputs: &TileInputs,
    tile: &mut Tile,
    prim: &Primitive,
    (x, y): (u32, u32),
    mask: u16,
    depth: Option<f32>,
    mut on_test: impl FnMut(SampleTest, super::merge::DsOutcome),
) -> u16 {
    let Some(att) = tile.depth.as_mut() else {
        return mask;
    };
    let pattern = inputs.state.pattern();
    let samples = pattern.count();
    let bounds = tile.bounds;
    let mut passed = 0u16;
    let mut bits = mask;
    while bits != 0 {
        let s = bits.trailing_zeros();
        bits &= bits - 1;
        let z = depth.unwrap_or_else(|| {
            let at = eval_point(pattern, x, y, Sampling::Sample, s as usize, mask);
            prim.interpolator.depth(at) + prim.depth_bias
        });
        let index = local_index(bounds, samples, x, y, s);
        let outcome = inputs
            .merge
            .depth_stencil_test(att, index, z, prim.front_facing);
        on_test(
            SampleTest {
                sample: s,
                depth: z,
                outcome,
            },
            outcome,
        );
        if outcome == super::merge::DsOutcome::Passed {
            passed |= 1 << s;
        }
    }
    passed
}

/// [`test_samples`] for the fragment whose history is recorded: its
/// tests are added to `record`.
fn test_recorded(
    inputs: &TileInputs,
    tile: &mut Tile,
    prim: &Primitive,
    pixel: (u32, u32),
    (mask, depth): (u16, Option<f32>),
    report: &mut DrawReport,
    record: &mut FragmentRecord,
) -> u16 {
    test_each(inputs, tile, prim, pixel, mask, depth, |test, outcome| {
        report.count_depth_stencil(outcome);
        record.tests.push(test);
    })
}

/// Write the colours of one fragment to the samples of `mask`.
fn write_samples(
    inputs: &TileInputs,
    tile: &mut Tile,
    (x, y): (u32, u32),
    mask: u16,
    (colors, second): (&[Option<[u32; 4]>], [u32; 4]),
    report: &mut DrawReport,
) {
    let samples = inputs.state.pattern().count();
    let mut bits = mask;
    while bits != 0 {
        let s = bits.trailing_zeros();
        bits &= bits - 1;
        let index = local_index(tile.bounds, samples, x, y, s);
        for (t, color) in colors.iter().enumerate() {
            if let (Some(src), Some(Some(att))) = (color, tile.colors.get_mut(t)) {
                inputs.merge.write_color_dual(t, att, index, *src, second);
            }
        }
        report.samples_written += 1;
    }
}

/// Shade `quads` (and run their depth-only work without a fragment stage).
fn shade_quads(
    inputs: &TileInputs,
    shader: Option<&mut TileShader>,
    quads: &[Quad],
    tile: &mut Tile,
    report: &mut DrawReport,
) -> Result<(), RuntimeError> {
    let full = inputs.state.pattern().full_mask() & inputs.sample_mask as u16;
    let Some(shader) = shader else {
        // No fragment stage: depth and stencil only.
        let t = Instant::now();
        for (q, p) in quads {
            let prim = &inputs.primitives[*p as usize];
            for i in 0..4 {
                let mask = q.masks[i] & full;
                if mask == 0 {
                    continue;
                }
                let (x, y) = q.pixel(i);
                if inputs.hooks.pixel == Some([x, y]) {
                    let mut record = FragmentRecord {
                        pass: 0,
                        draw: 0,
                        primitive: *p,
                        sample: None,
                        covered: mask,
                        early_tests: false,
                        tests: Vec::new(),
                        shaded: false,
                        discarded: false,
                        color: None,
                        written: 0,
                    };
                    let passed = test_recorded(
                        inputs,
                        tile,
                        prim,
                        (x, y),
                        (mask, None),
                        report,
                        &mut record,
                    );
                    record.written = passed;
                    report.samples_written += u64::from(passed.count_ones());
                    inputs
                        .hooks
                        .push_fragment(FragmentCapture { record, warp: None });
                } else {
                    let passed = test_samples(inputs, tile, prim, (x, y), mask, None, report);
                    report.samples_written += u64::from(passed.count_ones());
                }
            }
        }
        report.times.output += t.elapsed();
        return Ok(());
    };
    let program = shader.program;
    let samples = inputs.state.pattern().count();
    if program.per_sample && samples > 1 {
        for s in 0..samples {
            let bit = 1u16 << s;
            let one: Vec<Quad> = quads
                .iter()
                .filter(|(q, _)| q.masks.iter().any(|m| m & bit & full != 0))
                .map(|&(q, p)| {
                    let mut q = q;
                    q.masks = q.masks.map(|m| m & bit);
                    (q, p)
                })
                .collect();
            shade_batch(inputs, shader, &one, Some(s as usize), tile, report)?;
        }
        Ok(())
    } else {
        shade_batch(inputs, shader, quads, None, tile, report)
    }
}

/// Shade `quads` in warps; `sample`: the sample being shaded with
/// per-sample shading.
fn shade_batch(
    inputs: &TileInputs,
    shader: &mut TileShader,
    quads: &[Quad],
    sample: Option<usize>,
    tile: &mut Tile,
    report: &mut DrawReport,
) -> Result<(), RuntimeError> {
    let program = shader.program;
    let w = program.width;
    let slots = quads.len() * 4;
    let pattern = inputs.state.pattern();
    let full = pattern.full_mask() & inputs.sample_mask as u16;
    let early =
        program.early_tests() && tile.depth.is_some() && inputs.merge.depth_stencil_enabled();
    let mut covered = [0u16; 64];
    for chunk in (0..slots).step_by(w) {
        RuntimeError::check_stop(program.exec.stop.as_deref(), || {
            format!("{} fragments shaded", report.fragments)
        })?;
        let lanes_here = (slots - chunk).min(w);
        let t = Instant::now();
        // The lane of the pixel whose history is recorded, if in this warp.
        let target = inputs
            .hooks
            .pixel
            .and_then(|px| target_lane(quads, chunk, lanes_here, px, full));
        let mut record = target.map(|lane| {
            let (q, p) = &quads[(chunk + lane) / 4];
            FragmentRecord {
                pass: 0,
                draw: 0,
                primitive: *p,
                sample: sample.map(|s| s as u32),
                covered: q.masks[(chunk + lane) % 4] & full,
                early_tests: early,
                tests: Vec::new(),
                shaded: false,
                discarded: false,
                color: None,
                written: 0,
            }
        });
        // Coverage (after early tests) per lane.
        let mut active = 0u64;
        for (lane, slot_covered) in covered.iter_mut().enumerate().take(lanes_here) {
            let s = chunk + lane;
            let (q, p) = &quads[s / 4];
            let mut mask = q.masks[s % 4] & full;
            if early && mask != 0 {
                let prim = &inputs.primitives[*p as usize];
                mask = match (target == Some(lane), record.as_mut()) {
                    (true, Some(r)) => {
                        test_recorded(inputs, tile, prim, q.pixel(s % 4), (mask, None), report, r)
                    }
                    _ => test_samples(inputs, tile, prim, q.pixel(s % 4), mask, None, report),
                };
            }
            *slot_covered = mask;
            if mask != 0 {
                active |= 1 << lane;
            }
        }
        // Helpers: the other lanes of quads with an active lane.
        let mut helpers = 0u64;
        if program.helpers {
            for quad in 0..lanes_here.div_ceil(4) {
                let bits = 0xfu64 << (4 * quad);
                if active & bits != 0 {
                    helpers |= bits & !active;
                }
            }
            helpers &= if lanes_here >= 64 {
                !0
            } else {
                (1u64 << lanes_here) - 1
            };
        }
        report.idle_quad_lanes += lanes_here as u64 - u64::from((active | helpers).count_ones());
        report.helper_lanes += u64::from(helpers.count_ones());
        if active == 0 {
            if let Some(record) = record {
                inputs
                    .hooks
                    .push_fragment(FragmentCapture { record, warp: None });
            }
            report.times.fragment += t.elapsed();
            continue;
        }
        for lane in 0..w {
            let s = chunk + lane;
            if s >= slots || (active | helpers) & (1 << lane) == 0 {
                continue;
            }
            let (q, p) = &quads[s / 4];
            let prim = &inputs.primitives[*p as usize];
            let (px, py) = q.pixel(s % 4);
            let mask = covered[lane];
            let index = sample.unwrap_or(0);
            let centre = match sample {
                Some(s) => eval_point(pattern, px, py, Sampling::Sample, s, mask),
                None => eval_point(pattern, px, py, Sampling::Center, 0, mask),
            };
            for (col, &(_, source)) in shader.columns.iter_mut().zip(&program.inputs) {
                col[lane] = match source {
                    Source::Position(c) => match c {
                        0 | 1 => frag_coord(pattern, px, py, sample)[c as usize].to_bits(),
                        2 => prim.interpolator.depth(centre).to_bits(),
                        _ => prim.interpolator.inv_w_at(centre).to_bits(),
                    },
                    Source::FrontFacing => prim.front_facing as u32,
                    Source::SampleIndex => index as u32,
                    Source::SampleMask => u32::from(mask),
                    Source::PrimitiveIndex => prim.primitive_index,
                    Source::SubgroupSize => w as u32,
                    Source::SubgroupInvocationId => lane as u32,
                    Source::Smooth(c) => {
                        let v = &program.layout.smooth[c];
                        let at = match (v.sampling, sample) {
                            (_, Some(_)) | (Sampling::Center, None) => centre,
                            (s, None) => eval_point(pattern, px, py, s, 0, mask),
                        };
                        prim.interpolator
                            .value(&prim.planes[c], v.interpolation, at)
                            .to_bits()
                    }
                    Source::Flat(c) => inputs.vertices.flat(prim.provoking)[c],
                };
            }
        }
        let warp = &mut shader.warp;
        if program.helpers {
            warp.start_with_helpers(active, helpers);
        } else {
            warp.start(active);
        }
        for (col, &(reg, _)) in shader.columns.iter().zip(&program.inputs) {
            warp.reg_mut(reg).copy_from_slice(&col[..w]);
        }
        let p = program.program;
        let mut start = None;
        if let (Some(lane), Some(r)) = (target, record.as_mut()) {
            r.shaded = active >> lane & 1 == 1;
            if r.shaded && inputs.hooks.capture_fragments {
                let ids = lane_pixels(quads, chunk, w)
                    .map(|px| px.map_or(LaneId::Empty, |[x, y]| LaneId::Pixel { x, y }))
                    .collect();
                start = Some(WarpStart::capture(
                    warp,
                    p,
                    program.memories,
                    lane,
                    ids,
                    program.math,
                ));
            }
        }
        let before = (warp.stats().issued, warp.stats().active_lanes);
        match inputs.hooks.fragment_runner {
            Some(runner) => {
                let shading = active & !helpers;
                let pixels: Vec<Option<[u32; 2]>> = lane_pixels(quads, chunk, w)
                    .enumerate()
                    .map(|(lane, px)| px.filter(|_| shading >> lane & 1 == 1))
                    .collect();
                let run = WarpRun {
                    program: p,
                    memories: program.memories,
                    textures: program.textures,
                    exec: &program.exec,
                    pixels: &pixels,
                };
                runner
                    .run(warp, &run)
                    .map_err(|e| fragment_trap(p, e, quads, chunk, w))?;
            }
            None => match inputs.hooks.checks {
                Some(checks) => {
                    let mut checks = crate::check::render::lock(checks);
                    let lanes = (0..w).map(|lane| {
                        let s = chunk + lane;
                        (s < slots && active >> lane & 1 == 1).then(|| {
                            let (q, p) = &quads[s / 4];
                            let (x, y) = q.pixel(s % 4);
                            (*p, [x, y])
                        })
                    });
                    let observer = checks.fragment_warp(lanes, sample.map(|s| s as u32));
                    while warp
                        .run_observed(
                            p,
                            program.memories,
                            program.textures,
                            &program.exec,
                            observer,
                        )
                        .map_err(|e| fragment_trap(p, e, quads, chunk, w))?
                        != Status::Done
                    {}
                }
                None => {
                    while warp
                        .run_with(p, program.memories, program.textures, &program.exec)
                        .map_err(|e| fragment_trap(p, e, quads, chunk, w))?
                        != Status::Done
                    {}
                }
            },
        }
        report.times.fragment += t.elapsed();
        let issued = warp.stats().issued - before.0;
        let simd =
            (warp.stats().active_lanes - before.1) as f32 / (issued.max(1) * w as u64) as f32;

        let t = Instant::now();
        let killed = warp.discarded() & active;
        let live = active & !killed;
        report.fragments += u64::from(active.count_ones());
        report.discarded += u64::from(killed.count_ones());
        let mut colors = [None; super::merge::MAX_COLOR_TARGETS];
        let colors = &mut colors[..program.colors.len()];
        for (lane, &lane_covered) in covered.iter().enumerate().take(lanes_here) {
            if active & (1 << lane) == 0 {
                continue;
            }
            let s = chunk + lane;
            let (q, p) = &quads[s / 4];
            let pixel = q.pixel(s % 4);
            let (lx, ly) = (pixel.0 - tile.bounds.x0, pixel.1 - tile.bounds.y0);
            let bit = ly as usize * tile.bounds.width() as usize + lx as usize;
            if tile.shaded[bit / 64] & (1 << (bit % 64)) == 0 {
                tile.shaded[bit / 64] |= 1 << (bit % 64);
                report.pixels_shaded += 1;
            }
            if let Some(heat) = tile.heat.as_mut() {
                let h = &mut heat[ly as usize * tile.bounds.width() as usize + lx as usize];
                h.invocations += 1;
                h.cost += issued;
                h.simd += simd;
            }
            if live & (1 << lane) == 0 {
                continue;
            }
            let mut mask = lane_covered;
            if let Some(r) = program.sample_mask {
                mask &= warp.reg(r)[lane] as u16;
            }
            let read = |(reg, n): (Reg, u32)| {
                let mut c = [0, 0, 0, 1f32.to_bits()];
                for (k, v) in c.iter_mut().enumerate().take(n as usize) {
                    *v = warp.reg(reg.offset(k as u32))[lane];
                }
                c
            };
            for (t, out) in program.colors.iter().enumerate() {
                colors[t] = out.map(read);
            }
            let second = program.second_color.map(read).unwrap_or_default();
            if inputs.alpha_to_coverage {
                if let Some(Some(c)) = colors.first() {
                    mask &= alpha_coverage(f32::from_bits(c[3]), pattern.count());
                }
            }
            let recorded = if target == Some(lane) {
                record.as_mut()
            } else {
                None
            };
            if !early {
                let depth = program.frag_depth.map(|r| {
                    let z = f32::from_bits(warp.reg(r)[lane]);
                    let [lo, hi] = inputs.depth_range;
                    z.max(lo.min(hi)).min(hi.max(lo))
                });
                let prim = &inputs.primitives[*p as usize];
                mask = match recorded {
                    Some(r) => test_recorded(inputs, tile, prim, pixel, (mask, depth), report, r),
                    None => test_samples(inputs, tile, prim, pixel, mask, depth, report),
                };
            }
            if let (true, Some(r)) = (target == Some(lane), record.as_mut()) {
                r.color = colors.first().copied().flatten();
                r.written = mask;
            }
            write_samples(inputs, tile, pixel, mask, (colors, second), report);
        }
        if let (Some(lane), Some(mut record)) = (target, record) {
            record.discarded = killed >> lane & 1 == 1;
            inputs.hooks.push_fragment(FragmentCapture {
                record,
                warp: start,
            });
        }
        report.times.output += t.elapsed();
    }
    Ok(())
}

/// The lane (of the `lanes` lanes of the warp starting at slot `chunk`)
/// of the covered fragment at `pixel`, if any.
fn target_lane(
    quads: &[Quad],
    chunk: usize,
    lanes: usize,
    pixel: [u32; 2],
    full: u16,
) -> Option<usize> {
    (0..lanes).find(|&lane| {
        let s = chunk + lane;
        let (q, _) = &quads[s / 4];
        let (x, y) = q.pixel(s % 4);
        [x, y] == pixel && q.masks[s % 4] & full != 0
    })
}

/// The pixel of each of the `w` lanes of the warp starting at slot
/// `chunk` (`None` past the last quad).
fn lane_pixels(
    quads: &[Quad],
    chunk: usize,
    w: usize,
) -> impl Iterator<Item = Option<[u32; 2]>> + '_ {
    (chunk..chunk + w).map(|s| {
        quads.get(s / 4).map(|(q, _)| {
            let (x, y) = q.pixel(s % 4);
            [x, y]
        })
    })
}

/// A trap of the fragment warp starting at slot `chunk`, naming the pixel
/// of the lane it happened in.
fn fragment_trap(
    program: &Program,
    trap: wgsim_vm::exec::Trap,
    quads: &[Quad],
    chunk: usize,
    w: usize,
) -> RuntimeError {
    let pixel = trap
        .lane
        .and_then(|lane| lane_pixels(quads, chunk, w).nth(lane).flatten());
    let invocation = pixel.map(|[x, y]| crate::error::Invocation::Fragment { x, y });
    RuntimeError::from_trap(program, trap, invocation)
}

/// Alpha-to-coverage: the first `round(alpha * samples)` samples (WebGPU
/// leaves the pattern to the implementation; this one is what a single
/// sample gets: covered when `alpha >= 0.5`).
fn alpha_coverage(alpha: f32, samples: u32) -> u16 {
    let a = if alpha.is_nan() {
        0.0
    } else {
        alpha.clamp(0.0, 1.0)
    };
    let n = (a * samples as f32 + 0.5).floor() as u32;
    if n >= 16 {
        0xffff
    } else {
        ((1u32 << n) - 1) as u16
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A debugged draw carries the components the shader never reads,
    /// without making the draw shade per sample.
    #[test]
    fn every_component_is_carried_for_the_debugger_only() {
        let source = "
            struct V {
                @builtin(position) p: vec4<f32>,
                @location(0) a: vec4<f32>,
                @location(1) @interpolate(perspective, sample) b: vec2<f32>,
            }
            @vertex fn vs() -> V { return V(vec4(0.0), vec4(1.0), vec2(2.0)); }
            @fragment fn fs(v: V) -> @location(0) vec4<f32> { return vec4(v.a.x); }
        ";
        let module = wgsim_compiler::ShaderModule::parse("t.wgsl", source).unwrap();
        let options = wgsim_compiler::CompileOptions::default();
        let vs = wgsim_compiler::compile(&module, Some("vs"), &options).unwrap();
        let fs = wgsim_compiler::compile(&module, Some("fs"), &options).unwrap();
        let real = FragmentLayout::new(&vs, Some(&fs)).unwrap();
        assert_eq!(real.smooth.len(), 1, "only a.x is read");
        let debugged = FragmentLayout::with_components(&vs, Some(&fs), true).unwrap();
        assert_eq!(debugged.smooth.len(), 6);
        assert!(debugged
            .smooth
            .iter()
            .all(|v| v.sampling == Sampling::Center));
    }

    #[test]
    fn alpha_to_coverage_rounds_to_samples() {
        assert_eq!(alpha_coverage(0.0, 4), 0);
        assert_eq!(alpha_coverage(0.5, 4), 0b11);
        assert_eq!(alpha_coverage(1.0, 4), 0b1111);
        assert_eq!(alpha_coverage(0.49, 1), 0);
        assert_eq!(alpha_coverage(0.5, 1), 1);
        assert_eq!(alpha_coverage(f32::NAN, 4), 0);
        assert_eq!(alpha_coverage(1.0, 16), 0xffff);
    }
}
