//! Property tests of the fixed-function rasterizer (`wgsim_runtime::raster`).
//!
//! Each property runs a fixed number of cases from a fixed seed, so CI runs
//! are reproducible; failures shrink to a minimal mesh or triangle. What is
//! checked:
//!
//! - watertightness: meshes of triangles sharing edges and vertices (jittered
//!   grids, fans with slivers, strips, and perspective grids that go through
//!   the clipper) cover every sample of the framebuffer exactly once, at 1
//!   and 4 samples and every sub-pixel precision;
//! - degenerate triangles (repeated vertex, collinear, zero area) cover
//!   nothing and make no NaN; slivers thinner than half a grid step too;
//! - huge coordinates (1e6 to 1e30) and tiny or negative `w` never panic,
//!   overflow or make NaN, through clipping, setup and interpolation;
//! - clipped vertices lie inside every clip plane (within `2^-18` of the
//!   input's magnitude), at most 9 per polygon; clipping an edge shared by
//!   two triangles (walked in opposite directions) makes the same bits from
//!   both;
//! - interpolated values at covered samples are convex combinations of the
//!   vertex values and barycentric weights sum to 1, within 16 ulp of the
//!   magnitude of the terms summed (bound below); depth stays in `[0, 1]`;
//! - coverage, including its order, is the same for every tile size and
//!   equal to a brute-force test of every sample of the framebuffer, for
//!   triangles, lines and points, with and without a scissor;
//! - a one-pixel point covers exactly one sample of each index; an
//!   axis-aligned line split anywhere covers exactly what the whole covers.

use proptest::prelude::*;
use proptest::test_runner::RngSeed;
use wgsim_runtime::raster::clipping::{
    outcode, plane_distance, ClipOptions, ClipOutcome, ClipVertex, Clipper, VertexOrigin,
};
use wgsim_runtime::raster::coverage::{rasterize, rasterize_reference, QuadCoverage, TileSize};
use wgsim_runtime::raster::interpolation::{eval_point, Interpolation, Interpolator, Sampling};
use wgsim_runtime::raster::line::setup_line;
use wgsim_runtime::raster::point::setup_point;
use wgsim_runtime::raster::setup::{setup_triangle, EdgeFunction};
use wgsim_runtime::raster::viewport::{Viewport, WindowVertex};
use wgsim_runtime::raster::{
    prepare_triangles, PixelBounds, RasterState, Rect, Rejection, SubpixelBits,
};

fn config(cases: u32, seed: u64) -> ProptestConfig {
    ProptestConfig {
        cases,
        rng_seed: RngSeed::Fixed(seed),
        failure_persistence: None,
        max_shrink_iters: 4096,
        ..ProptestConfig::default()
    }
}

fn state(w: u32, h: u32, samples: u32, bits: u32) -> RasterState {
    RasterState::new(w, h, samples, SubpixelBits::new(bits).unwrap()).unwrap()
}

/// Per-sample hit counts over the framebuffer.
struct Hits {
    w: u32,
    h: u32,
    samples: u32,
    counts: Vec<u8>,
}

impl Hits {
    fn new(st: &RasterState) -> Hits {
        let [w, h] = st.framebuffer();
        let samples = st.pattern().count();
        Hits {
            w,
            h,
            samples,
            counts: vec![0; (w * h * samples) as usize],
        }
    }

    fn add(&mut self, q: &QuadCoverage) {
        for i in 0..4 {
            let (x, y) = q.pixel(i);
            for s in 0..self.samples {
                if q.masks[i] & (1 << s) != 0 {
                    assert!(
                        x < self.w && y < self.h,
                        "coverage outside the framebuffer at ({x}, {y})"
                    );
                    let c = &mut self.counts[((y * self.w + x) * self.samples + s) as usize];
                    *c = c.saturating_add(1);
                }
            }
        }
    }

    /// `Err` naming the first sample not hit exactly once.
    fn exactly_once(&self) -> Result<(), TestCaseError> {
        for (i, &c) in self.counts.iter().enumerate() {
            if c != 1 {
                let i = i as u32;
                let (p, s) = (i / self.samples, i % self.samples);
                return Err(TestCaseError::fail(format!(
                    "pixel ({}, {}) sample {s} hit {c} times",
                    p % self.w,
                    p / self.w
                )));
            }
        }
        Ok(())
    }
}

/// Sets up and rasterizes a window-space triangle into `hits`.
fn draw(
    xy: [[f32; 2]; 3],
    st: &RasterState,
    tile: TileSize,
    hits: &mut Hits,
) -> Result<(), Rejection> {
    let t = setup_triangle(xy, st)?;
    rasterize(&t.edges, t.bounds, st.pattern(), tile, |q| hits.add(&q));
    Ok(())
}

fn collect(
    edges: &[EdgeFunction],
    bounds: PixelBounds,
    st: &RasterState,
    tile: TileSize,
) -> Vec<QuadCoverage> {
    let mut v = Vec::new();
    rasterize(edges, bounds, st.pattern(), tile, |q| v.push(q));
    v
}

fn reference(edges: &[EdgeFunction], st: &RasterState) -> Vec<QuadCoverage> {
    let mut v = Vec::new();
    if let Some(region) = st.region() {
        rasterize_reference(edges, region, st.pattern(), |q| v.push(q));
    }
    v
}

fn samples_strategy() -> impl Strategy<Value = u32> {
    prop_oneof![3 => Just(1u32), 3 => Just(4u32), 1 => Just(2u32), 1 => Just(8u32), 1 => Just(16u32)]
}

fn bits_strategy() -> impl Strategy<Value = u32> {
    prop_oneof![1 => Just(4u32), 4 => Just(8u32), 1 => Just(12u32), 1 => Just(16u32)]
}

fn tile_strategy() -> impl Strategy<Value = TileSize> {
    (1u32..=6).prop_map(|k| TileSize::new(1 << k).unwrap())
}

/// A jittered grid over NDC [-1.6, 1.6]^2 in clip space, each vertex at its
/// own w (perspective) and z inside [0, w] (`depth`: (w, z / w) pairs,
/// cycled), and its triangles.
fn perspective_grid(
    nx: usize,
    ny: usize,
    jitter: &[(f32, f32)],
    depth: &[(f32, f32)],
    flags: &[u8],
) -> (Vec<[f32; 4]>, Vec<[usize; 3]>) {
    let (ndc, tris) = grid_mesh(16, 16, nx, ny, jitter, flags);
    let clip = ndc
        .iter()
        .enumerate()
        .map(|(i, p)| {
            let (wv, z) = depth[i % depth.len()];
            // grid_mesh spans [-3, 19]; map to [-1.6, 1.6].
            let x = (p[0] - 8.0) / 11.0 * 1.6;
            let y = (p[1] - 8.0) / 11.0 * 1.6;
            [x * wv, y * wv, z * wv, wv]
        })
        .collect();
    (clip, tris)
}

/// A jittered grid of `nx` x `ny` cells over `[-3, w + 3] x [-3, h + 3]`:
/// vertices, then triangles as vertex indices. Interior vertices move by up
/// to 0.2 of a cell, which keeps every cell convex, so the triangles tile the
/// area whatever diagonal each cell takes and whichever winding each triangle
/// has.
fn grid_mesh(
    w: u32,
    h: u32,
    nx: usize,
    ny: usize,
    jitter: &[(f32, f32)],
    flags: &[u8],
) -> (Vec<[f32; 2]>, Vec<[usize; 3]>) {
    let (x0, y0) = (-3.0f32, -3.0f32);
    let cw = (w as f32 + 6.0) / nx as f32;
    let ch = (h as f32 + 6.0) / ny as f32;
    let mut verts = Vec::new();
    for j in 0..=ny {
        for i in 0..=nx {
            let interior = i > 0 && i < nx && j > 0 && j < ny;
            let (jx, jy) = if interior {
                jitter[(j * (nx + 1) + i) % jitter.len()]
            } else {
                (0.0, 0.0)
            };
            verts.push([x0 + (i as f32 + jx) * cw, y0 + (j as f32 + jy) * ch]);
        }
    }
    let mut tris = Vec::new();
    for j in 0..ny {
        for i in 0..nx {
            let f = flags[(j * nx + i) % flags.len()];
            let a = j * (nx + 1) + i;
            let (b, c, d) = (a + 1, a + nx + 2, a + nx + 1);
            let pair = if f & 1 == 0 {
                [[a, b, c], [a, c, d]]
            } else {
                [[a, b, d], [b, c, d]]
            };
            for (k, t) in pair.into_iter().enumerate() {
                tris.push(if f & (2 << k) != 0 {
                    [t[0], t[2], t[1]]
                } else {
                    t
                });
            }
        }
    }
    (verts, tris)
}

proptest! {
    #![proptest_config(config(512, 0x5eed_0001))]

    #[test]
    fn jittered_grids_cover_every_sample_exactly_once(
        w in 4u32..72, h in 4u32..72, nx in 1usize..8, ny in 1usize..8,
        jitter in prop::collection::vec((-0.2f32..0.2, -0.2f32..0.2), 1..81),
        flags in prop::collection::vec(any::<u8>(), 1..64),
        samples in samples_strategy(), bits in bits_strategy(), tile in tile_strategy(),
    ) {
        let st = state(w, h, samples, bits);
        let (verts, tris) = grid_mesh(w, h, nx, ny, &jitter, &flags);
        let mut hits = Hits::new(&st);
        for t in tris {
            let r = draw([verts[t[0]], verts[t[1]], verts[t[2]]], &st, tile, &mut hits);
            prop_assert!(matches!(r, Ok(()) | Err(Rejection::OutsideRegion)), "{r:?}");
        }
        hits.exactly_once()?;
    }

    #[test]
    fn fans_with_slivers_cover_every_sample_exactly_once(
        w in 4u32..40, h in 4u32..40,
        centre in (0.0f32..1.0, 0.0f32..1.0),
        spokes in prop::collection::vec((0.0f32..0.5, 3.0f32..6.0, 0u8..4), 5..16),
        samples in samples_strategy(), bits in bits_strategy(), tile in tile_strategy(),
    ) {
        // Spokes at angles 2π(i + u)/n with u < 0.5 (gaps under 1.5 slots),
        // radius 3 to 6 framebuffer diagonals: the fan's polygon contains
        // the framebuffer. A third of the spokes get a twin 1e-4 rad away,
        // making slivers; the flags also reverse windings.
        let st = state(w, h, samples, bits);
        let c = [centre.0 * w as f32, centre.1 * h as f32];
        let diag = ((w * w + h * h) as f32).sqrt();
        let n = spokes.len() as f32;
        let mut ring = Vec::new();
        for (i, &(u, r, f)) in spokes.iter().enumerate() {
            let a = std::f32::consts::TAU * (i as f32 + u) / n;
            let p = |a: f32| [c[0] + r * diag * a.cos(), c[1] + r * diag * a.sin()];
            ring.push((p(a), f & 1 != 0));
            if f & 2 != 0 {
                ring.push((p(a + 1e-4), f & 1 == 0));
            }
        }
        let mut hits = Hits::new(&st);
        for i in 0..ring.len() {
            let (p, flip) = ring[i];
            let q = ring[(i + 1) % ring.len()].0;
            let tri = if flip { [c, q, p] } else { [c, p, q] };
            let r = draw(tri, &st, tile, &mut hits);
            prop_assert!(matches!(r, Ok(()) | Err(Rejection::OutsideRegion) | Err(Rejection::ZeroArea)), "{r:?}");
        }
        hits.exactly_once()?;
    }

    #[test]
    fn strips_cover_every_sample_exactly_once(
        w in 4u32..40, h in 4u32..40,
        steps in prop::collection::vec((0.2f32..6.0, 0.2f32..6.0), 1..24),
        samples in samples_strategy(), bits in bits_strategy(), tile in tile_strategy(),
    ) {
        // Vertices alternately on a line above and one below the
        // framebuffer, each side x-increasing by its own steps, zig-zagged
        // into a strip (odd triangles reversed, as strips are).
        let st = state(w, h, samples, bits);
        let (top, bottom) = (-2.0f32, h as f32 + 2.0);
        let (mut xt, mut xb) = (-4.0f32, -4.0f32);
        let mut strip = vec![[xt, top], [xb, bottom]];
        for &(dt, db) in &steps {
            xt += dt;
            xb += db;
            strip.push([xt, top]);
            strip.push([xb, bottom]);
        }
        strip.push([xt.max(w as f32 + 4.0) + 1.0, top]);
        strip.push([xb.max(w as f32 + 4.0) + 1.0, bottom]);
        let mut hits = Hits::new(&st);
        for k in 0..strip.len() - 2 {
            let tri = if k % 2 == 0 {
                [strip[k], strip[k + 1], strip[k + 2]]
            } else {
                [strip[k + 1], strip[k], strip[k + 2]]
            };
            let r = draw(tri, &st, tile, &mut hits);
            prop_assert!(matches!(r, Ok(()) | Err(Rejection::OutsideRegion) | Err(Rejection::ZeroArea)), "{r:?}");
        }
        hits.exactly_once()?;
    }

    #[test]
    fn clipped_perspective_grids_cover_every_sample_exactly_once(
        w in 4u32..32, h in 4u32..32, nx in 1usize..7, ny in 1usize..7,
        jitter in prop::collection::vec((-0.2f32..0.2, -0.2f32..0.2), 1..64),
        depth in prop::collection::vec((0.25f32..4.0, 0.01f32..0.99), 1..64),
        flags in prop::collection::vec(any::<u8>(), 1..49),
        samples in prop_oneof![Just(1u32), Just(4u32)], tile in tile_strategy(),
    ) {
        // A jittered grid over NDC [-1.6, 1.6]^2, each vertex at its own
        // w (perspective) and z inside [0, w]: clipping cuts it to the view
        // volume, whose image is exactly the framebuffer.
        let st = state(w, h, samples, 8);
        let viewport = Viewport::covering(w, h);
        let (clip, tris) = perspective_grid(nx, ny, &jitter, &depth, &flags);
        let mut clipper = Clipper::new();
        let mut prepared = Vec::new();
        let mut hits = Hits::new(&st);
        for t in tris {
            let tri = t.map(|i| ClipVertex { position: clip[i], varyings: &[] });
            clipper.clip_triangle(tri, &ClipOptions::default());
            prepared.clear();
            prepare_triangles(&clipper, &viewport, &st, &mut prepared);
            for p in &prepared {
                rasterize(&p.setup.edges, p.setup.bounds, st.pattern(), tile, |q| hits.add(&q));
            }
        }
        hits.exactly_once()?;
    }

    #[test]
    fn a_clip_distance_and_its_negation_split_a_mesh_without_gaps_or_overlaps(
        w in 4u32..32, h in 4u32..32, nx in 1usize..7, ny in 1usize..7,
        jitter in prop::collection::vec((-0.2f32..0.2, -0.2f32..0.2), 1..64),
        depth in prop::collection::vec((0.25f32..4.0, 0.01f32..0.99), 1..64),
        flags in prop::collection::vec(any::<u8>(), 1..49),
        plane in (-1.0f32..1.0, -1.0f32..1.0, -0.5f32..0.5),
        samples in prop_oneof![Just(1u32), Just(4u32)], tile in tile_strategy(),
    ) {
        // The perspective grid above, drawn twice: once cut by the user
        // plane a*x + b*y + c*w >= 0 (a clip distance per vertex) and once
        // by its negation. The cut edges are the same bits from both sides
        // (the same base vertex and t), so the two halves cover every
        // sample of the view volume's image exactly once together.
        let st = state(w, h, samples, 8);
        let viewport = Viewport::covering(w, h);
        let (clip, tris) = perspective_grid(nx, ny, &jitter, &depth, &flags);
        let (a, b, c) = plane;
        let distance: Vec<f32> = clip.iter().map(|p| a * p[0] + b * p[1] + c * p[3]).collect();
        let mut clipper = Clipper::new();
        let mut prepared = Vec::new();
        let mut hits = Hits::new(&st);
        let options = ClipOptions { clip_distances: 1, ..ClipOptions::default() };
        for sign in [1.0f32, -1.0] {
            for t in &tris {
                let d = t.map(|i| [sign * distance[i]]);
                let tri = [0, 1, 2].map(|k| ClipVertex { position: clip[t[k]], varyings: &d[k] });
                clipper.clip_triangle(tri, &options);
                prepared.clear();
                prepare_triangles(&clipper, &viewport, &st, &mut prepared);
                for p in &prepared {
                    rasterize(&p.setup.edges, p.setup.bounds, st.pattern(), tile, |q| hits.add(&q));
                }
            }
        }
        hits.exactly_once()?;
    }
}

proptest! {
    #![proptest_config(config(512, 0x5eed_0002))]

    #[test]
    fn degenerate_triangles_cover_nothing_and_make_no_nan(
        a in (-8i64..40, -8i64..40), d in (-12i64..12, -12i64..12),
        m in -4i64..5, n in -4i64..5,
        samples in samples_strategy(), bits in bits_strategy(),
    ) {
        // Exactly collinear once snapped: points a + k*d on the 1/16-pixel
        // grid, which every precision represents exactly.
        let st = state(32, 32, samples, bits);
        let off = st.pattern().pixel_offset();
        let p = |k: i64| [
            (a.0 * 16 + k * d.0) as f32 / 16.0 + off,
            (a.1 * 16 + k * d.1) as f32 / 16.0 + off,
        ];
        for xy in [[p(0), p(m), p(n)], [p(0), p(0), p(1)], [p(n), p(n), p(n)]] {
            prop_assert_eq!(setup_triangle(xy, &st).err(), Some(Rejection::ZeroArea));
            let v = xy.map(|q| WindowVertex { x: q[0], y: q[1], z: 0.5, inv_w: 1.0 });
            let it = Interpolator::triangle(v, off, [0.0, 1.0]);
            for interp in [Interpolation::Perspective, Interpolation::Linear, Interpolation::Flat] {
                let plane = it.plane(&[1.0, -2.0, 3.0], interp);
                let value = it.value(&plane, interp, [5.0, 7.0]);
                prop_assert!(value.is_finite());
            }
            prop_assert_eq!(it.depth([3.0, 4.0]), 0.5);
        }
        // Through the whole pipeline: a repeated clip-space vertex (inside
        // the view volume: clipping a degenerate triangle makes vertices that
        // rounding moves off its line).
        let q = [p(0)[0] / 16.0 - 1.0, 1.0 - p(0)[1] / 16.0, 0.5, 1.0];
        let r = [p(1)[0] / 16.0 - 1.0, 1.0 - p(1)[1] / 16.0, 0.5, 1.0];
        if outcode(q, true) == 0 && outcode(r, true) == 0 {
            let mut clipper = Clipper::new();
            let tri = [q, q, r].map(|position| ClipVertex { position, varyings: &[] });
            prop_assert_eq!(clipper.clip_triangle(tri, &ClipOptions::default()), ClipOutcome::Unclipped);
            let mut prepared = Vec::new();
            let rejected = prepare_triangles(&clipper, &Viewport::covering(32, 32), &st, &mut prepared);
            prop_assert!(prepared.is_empty());
            prop_assert_eq!(rejected, vec![Rejection::ZeroArea]);
        }
    }

    #[test]
    fn slivers_off_a_line_by_less_than_half_a_step_draw_nothing(
        col in 1u32..30, y0 in 0.0f32..10.0, len in 2.0f32..20.0, t in 0.1f32..0.9,
        delta in 0.01f32..0.99, side in any::<bool>(), bits in bits_strategy(),
    ) {
        // A vertical edge through pixel centres x = col + 0.5 and a third
        // vertex off it by delta half-steps (less than half a grid step).
        let st = state(32, 32, 1, bits);
        let half = 0.5 / SubpixelBits::new(bits).unwrap().one_f32();
        let x = col as f32 + 0.5;
        let dx = if side { delta * half } else { -delta * half };
        let tri = [[x, y0], [x, y0 + len], [x + dx, y0 + t * len]];
        prop_assert_eq!(setup_triangle(tri, &st).err(), Some(Rejection::ZeroArea));
        // One full step to the right: at most the column on the left edge.
        let step = 2.0 * half;
        let tri = [[x, y0], [x, y0 + len], [x + step, y0 + t * len]];
        if let Ok(s) = setup_triangle(tri, &st) {
            for q in collect(&s.edges, s.bounds, &st, TileSize::default()) {
                for i in 0..4 {
                    if q.masks[i] != 0 {
                        prop_assert_eq!(q.pixel(i).0, col);
                    }
                }
            }
        }
        // One full step to the left: x is now a right edge, nothing drawn.
        let tri = [[x, y0], [x, y0 + len], [x - step, y0 + t * len]];
        if let Ok(s) = setup_triangle(tri, &st) {
            prop_assert!(collect(&s.edges, s.bounds, &st, TileSize::default()).is_empty());
        }
    }

    #[test]
    fn huge_coordinates_and_tiny_w_never_panic_or_make_nan(
        verts in prop::array::uniform3((
            prop::array::uniform3((any::<bool>(), 0.0f32..1.0, 6i32..31)),
            prop_oneof![Just(1e-30f32), Just(1e-12), Just(1e-6), Just(0.0), Just(-1e-6), Just(1.0), Just(-3.0)],
        )),
        depth_clip in any::<bool>(), samples in prop_oneof![Just(1u32), Just(4u32)],
        bits in bits_strategy(),
    ) {
        let st = state(24, 24, samples, bits);
        let viewport = Viewport::covering(24, 24);
        let big = |(neg, m, e): (bool, f32, i32)| {
            let v = (1.0 + 9.0 * m) * 10f32.powi(e);
            if neg { -v } else { v }
        };
        let pos: [[f32; 4]; 3] = verts.map(|(xyz, w)| {
            let [x, y, z] = xyz.map(big);
            [x, y, z, w]
        });
        let vary = [[1.0f32, -1.0], [2.0, 5.0], [3.0, 0.5]];
        let kinds = [Interpolation::Perspective, Interpolation::Linear];
        let tri = [0, 1, 2].map(|i| ClipVertex { position: pos[i], varyings: &vary[i] });
        let mut clipper = Clipper::new();
        clipper.clip_triangle(tri, &ClipOptions { depth_clip, interpolation: &kinds, clip_distances: 0 });
        for i in 0..clipper.len() {
            prop_assert!(clipper.position(i).iter().all(|c| c.is_finite()));
            prop_assert!(clipper.varyings(i).iter().all(|c| c.is_finite()));
        }
        let mut prepared = Vec::new();
        prepare_triangles(&clipper, &viewport, &st, &mut prepared);
        for p in &prepared {
            let planes: Vec<_> = (0..2)
                .map(|k| {
                    let v = p.vertices.map(|i| clipper.varyings(i)[k]);
                    p.interpolator.plane(&v, kinds[k])
                })
                .collect();
            rasterize(&p.setup.edges, p.setup.bounds, st.pattern(), TileSize::default(), |q| {
                for i in 0..4 {
                    let (x, y) = q.pixel(i);
                    let at = eval_point(st.pattern(), x, y, Sampling::Centroid, 0, q.masks[i]);
                    let d = p.interpolator.depth(at);
                    assert!((0.0..=1.0).contains(&d), "depth {d}");
                    for (plane, kind) in planes.iter().zip(kinds) {
                        let v = p.interpolator.value(plane, kind, at);
                        assert!(v.is_finite(), "{kind:?} value {v} at {at:?}");
                    }
                }
            });
        }
        // Straight to setup, unclipped: accepted within the guard band or
        // rejected, never wrapped.
        let xy = pos.map(|p| [p[0], p[1]]);
        match setup_triangle(xy, &st) {
            Ok(s) => {
                prop_assert!(s.bounds.x1 < 24 && s.bounds.y1 < 24);
                let _ = collect(&s.edges, s.bounds, &st, TileSize::default());
            }
            Err(r) => prop_assert!(r != Rejection::Culled),
        }
        let _ = setup_line([xy[0], xy[1]], 1.0, &st);
        let _ = setup_point(xy[2], 1.0, &st);
    }

    #[test]
    fn clipped_vertices_lie_inside_every_plane(
        pos in prop::array::uniform3(prop::array::uniform4(-10.0f32..10.0)),
        scale in prop_oneof![Just(1.0f32), Just(1e-25), Just(1e25), Just(1e-3)],
        depth_clip in any::<bool>(),
    ) {
        let pos = pos.map(|p| p.map(|c| c * scale));
        let vary = [[0.0f32], [1.0], [2.0]];
        let tri = [0, 1, 2].map(|i| ClipVertex { position: pos[i], varyings: &vary[i] });
        let mut c = Clipper::new();
        let outcome = c.clip_triangle(tri, &ClipOptions { depth_clip, interpolation: &[], clip_distances: 0 });
        let m = pos.iter().flatten().fold(0.0f32, |m, x| m.max(x.abs()));
        let s = 2f32.powi(c.scale_exponent());
        let tol = m * s * 2f32.powi(-18);
        let planes = if depth_clip { 6 } else { 4 };
        prop_assert!(c.len() <= 9, "{} vertices", c.len());
        for i in 0..c.len() {
            let p = c.position(i);
            for k in 0..planes {
                prop_assert!(plane_distance(p, k) >= -tol, "{outcome:?}: vertex {p:?} outside plane {k} by {}", plane_distance(p, k));
            }
            // Varyings are convex combinations.
            let v = c.varyings(i)[0];
            prop_assert!((-1e-5..=2.0 + 1e-5).contains(&v));
            if let VertexOrigin::Original(k) = c.origin(i) {
                prop_assert_eq!(p, pos[k as usize].map(|x| x * s));
            }
        }
        if outcome == ClipOutcome::Unclipped {
            prop_assert_eq!(c.len(), 3);
        }
    }
}

proptest! {
    #![proptest_config(config(1024, 0x5eed_0004))]

    #[test]
    fn clipping_a_shared_edge_makes_the_same_bits_from_both_sides(
        a in prop::array::uniform4(-3.0f32..3.0), c in prop::array::uniform4(-3.0f32..3.0),
        b in prop::array::uniform4(-3.0f32..3.0), d in prop::array::uniform4(-3.0f32..3.0),
    ) {
        // Triangles ABC and ACD share the edge AC, walked in opposite
        // directions. Every new vertex strictly inside AC from one must be,
        // bit for bit, a vertex of the other: lavapipe's choice of the
        // nearer endpoint as the base is what keeps clipped meshes
        // watertight.
        let v = |p: [f32; 4]| ClipVertex { position: p, varyings: &[] };
        let vertices = |tri: [[f32; 4]; 3]| {
            let mut c = Clipper::new();
            c.clip_triangle(tri.map(v), &ClipOptions::default());
            (0..c.len()).filter(|&i| c.origin(i) == VertexOrigin::Clipped).map(|i| c.position(i)).collect::<Vec<_>>()
        };
        let first = vertices([a, b, c]);
        let second = vertices([a, c, d]);
        let on_ac = |p: &[f32; 4]| {
            let e: Vec<f64> = (0..4).map(|k| f64::from(c[k]) - f64::from(a[k])).collect();
            let r: Vec<f64> = (0..4).map(|k| f64::from(p[k]) - f64::from(a[k])).collect();
            let ee: f64 = e.iter().map(|x| x * x).sum();
            if ee < 1e-6 {
                return false;
            }
            let s = e.iter().zip(&r).map(|(x, y)| x * y).sum::<f64>() / ee;
            let off: f64 = (0..4).map(|k| (r[k] - s * e[k]).powi(2)).sum::<f64>().sqrt();
            s > 1e-3 && s < 1.0 - 1e-3 && off < 1e-5 * ee.sqrt().max(1.0)
        };
        for (from, other) in [(&first, &second), (&second, &first)] {
            for p in from.iter().filter(|p| on_ac(p)) {
                prop_assert!(
                    other.iter().any(|q| q.map(f32::to_bits) == p.map(f32::to_bits)),
                    "{p:?} on AC from one side only: {from:?} vs {other:?}"
                );
            }
        }
    }
}

/// The error bound of a plane evaluated at `at`: 16 ulp of the magnitudes
/// summed, `|a0| + |dadx x| + |dady y|`, plus 16 ulp of `mag * (1 + D^2 /
/// |2A|)`, where `mag` bounds the vertex values and D^2 / |2A| (longest edge
/// squared over twice the area) is how much the gradients' relative error
/// grows over the distance from vertex 0 (at most D).
fn plane_tolerance(
    plane: &wgsim_runtime::raster::interpolation::PlaneEquation,
    at: [f32; 2],
    mag: f32,
    shape: f32,
) -> f32 {
    let terms = plane.a0.abs() + (plane.dadx * at[0]).abs() + (plane.dady * at[1]).abs();
    16.0 * f32::EPSILON * (terms + mag * (1.0 + shape))
}

proptest! {
    #![proptest_config(config(512, 0x5eed_0003))]

    #[test]
    fn interpolation_is_a_convex_combination_and_weights_sum_to_one(
        grid in prop::array::uniform3((0i32..(40 * 16), 0i32..(40 * 16))),
        values in prop::array::uniform3(-100.0f32..100.0),
        inv_w in prop::array::uniform3(0.1f32..10.0),
        z in prop::array::uniform3(0.0f32..1.0),
        samples in prop_oneof![Just(1u32), Just(4u32)],
        sampling in prop_oneof![Just(Sampling::Center), Just(Sampling::Centroid), Just(Sampling::Sample)],
    ) {
        // Vertices exactly on the 1/16-pixel grid (exact at every precision):
        // the snapped triangle is the float triangle, so every covered
        // sample is inside it.
        let st = state(40, 40, samples, 8);
        let off = st.pattern().pixel_offset();
        let xy = grid.map(|(x, y)| [x as f32 / 16.0 + off, y as f32 / 16.0 + off]);
        let Ok(s) = setup_triangle(xy, &st) else { return Ok(()) };
        let o = s.order;
        let window = [0, 1, 2].map(|k| {
            let i = o[k];
            WindowVertex { x: xy[i][0], y: xy[i][1], z: z[i], inv_w: inv_w[i] }
        });
        let vals = o.map(|i| values[i]);
        let it = Interpolator::triangle(window, off, [0.0, 1.0]);
        let (lo, hi) = (vals.iter().cloned().fold(f32::MAX, f32::min), vals.iter().cloned().fold(f32::MIN, f32::max));
        let d2 = (0..3)
            .map(|k| {
                let (a, b) = (xy[k], xy[(k + 1) % 3]);
                (a[0] - b[0]).powi(2) + (a[1] - b[1]).powi(2)
            })
            .fold(0.0f32, f32::max);
        let area2 = (s.area as f32) / (256.0 * 256.0);
        let shape = d2 / area2;
        let mag = lo.abs().max(hi.abs());
        let qs = o.map(|i| inv_w[i]);
        let (qlo, qhi) = (qs.iter().cloned().fold(f32::MAX, f32::min), qs.iter().cloned().fold(f32::MIN, f32::max));
        let linear = it.plane(&vals, Interpolation::Linear);
        let persp = it.plane(&vals, Interpolation::Perspective);
        let flat = it.plane(&vals, Interpolation::Flat);
        let w_plane = it.plane(&qs, Interpolation::Linear);
        let full = st.pattern().full_mask();
        let mut failure = None;
        let mut checked = 0;
        rasterize(&s.edges, s.bounds, st.pattern(), TileSize::default(), |q| {
            for i in 0..4 {
                let mask = q.masks[i];
                // The centre of a partly covered pixel may lie outside.
                if mask == 0 || failure.is_some() || (sampling == Sampling::Center && mask != full) {
                    continue;
                }
                checked += 1;
                let (x, y) = q.pixel(i);
                let sample = mask.trailing_zeros() as usize;
                let at = eval_point(st.pattern(), x, y, sampling, sample, mask);
                let tl = plane_tolerance(&linear, at, mag, shape);
                let v = it.value(&linear, Interpolation::Linear, at);
                if !(v >= lo - tl && v <= hi + tl) {
                    failure = Some(format!("linear {v} outside [{lo}, {hi}] ± {tl} at {at:?}"));
                }
                // Perspective: numerator over denominator, each within its
                // plane's bound; the denominator is at least the least 1/w.
                let tn = plane_tolerance(&persp, at, mag * qhi, shape);
                let td = plane_tolerance(&w_plane, at, qhi, shape);
                let tp = (tn + mag * td) / qlo + 4.0 * f32::EPSILON * mag;
                let v = it.value(&persp, Interpolation::Perspective, at);
                if !(v >= lo - tp && v <= hi + tp) {
                    failure = Some(format!("perspective {v} outside [{lo}, {hi}] ± {tp} at {at:?}"));
                }
                if it.value(&flat, Interpolation::Flat, at) != vals[0] {
                    failure = Some("flat is not the provoking vertex's value".into());
                }
                let b = it.weights(at, Interpolation::Linear);
                let tb: f32 = (0..3)
                    .map(|k| {
                        let mut unit = [0.0; 3];
                        unit[k] = 1.0;
                        plane_tolerance(&it.plane(&unit, Interpolation::Linear), at, 1.0, shape)
                    })
                    .sum();
                if (b[0] + b[1] + b[2] - 1.0).abs() > tb || b.iter().any(|w| *w < -tb) {
                    failure = Some(format!("weights {b:?} (tolerance {tb}) at {at:?}"));
                }
                let d = it.depth(at);
                if !(0.0..=1.0).contains(&d) {
                    failure = Some(format!("depth {d}"));
                }
                let dz = it.depth_plane().eval(at);
                let zlo = z.iter().cloned().fold(f32::MAX, f32::min);
                let zhi = z.iter().cloned().fold(f32::MIN, f32::max);
                let tz = plane_tolerance(&it.depth_plane(), at, 1.0, shape);
                if !(dz >= zlo - tz && dz <= zhi + tz) {
                    failure = Some(format!("depth plane {dz} outside [{zlo}, {zhi}] ± {tz}"));
                }
            }
        });
        let _ = checked;
        if let Some(f) = failure {
            return Err(TestCaseError::fail(f));
        }
    }

    #[test]
    fn tiles_and_walking_order_do_not_change_coverage(
        xy in prop::array::uniform3((-60.0f32..100.0, -60.0f32..100.0)),
        scissor in prop::option::of((0u32..40, 0u32..40, 0u32..40, 0u32..40)),
        samples in samples_strategy(), bits in bits_strategy(), tile in tile_strategy(),
    ) {
        let mut st = state(37, 41, samples, bits);
        if let Some((x, y, w, h)) = scissor {
            st = st.with_scissor(Rect { x, y, width: w, height: h });
        }
        let xy = xy.map(|(x, y)| [x, y]);
        let want = match setup_triangle(xy, &st) {
            Ok(s) => {
                let got = collect(&s.edges, s.bounds, &st, tile);
                let want = reference(&s.edges, &st);
                prop_assert_eq!(&got, &want);
                want
            }
            Err(_) => Vec::new(),
        };
        // Whatever setup rejected covers nothing in the brute-force test.
        if want.is_empty() {
            if let Ok(s) = setup_triangle(xy, &st.clone().with_scissor(Rect { x: 0, y: 0, width: 37, height: 41 })) {
                if let Some(r) = st.region() {
                    let mut any = false;
                    rasterize_reference(&s.edges, r, st.pattern(), |_| any = true);
                    prop_assert!(!any);
                }
            }
        }
        // Lines and points through the same walker.
        if let Ok(l) = setup_line([xy[0], xy[1]], 1.0, &st) {
            prop_assert_eq!(collect(&l.edges, l.bounds, &st, tile), reference(&l.edges, &st));
        }
        if let Ok(p) = setup_point(xy[2], 1.0 + (xy[0][0].abs() % 4.0), &st) {
            prop_assert_eq!(collect(&p.edges, p.bounds, &st, tile), reference(&p.edges, &st));
        }
    }

    #[test]
    fn one_pixel_points_cover_one_sample_of_each_index(
        x in 2.0f32..30.0, y in 2.0f32..30.0,
        samples in samples_strategy(), bits in bits_strategy(),
    ) {
        let st = state(32, 32, samples, bits);
        let p = setup_point([x, y], 1.0, &st).unwrap();
        let quads = collect(&p.edges, p.bounds, &st, TileSize::default());
        let mut per_sample = vec![0; samples as usize];
        for q in &quads {
            for m in q.masks {
                for (s, n) in per_sample.iter_mut().enumerate() {
                    *n += (m >> s) & 1;
                }
            }
        }
        prop_assert!(per_sample.iter().all(|&n| n == 1), "{per_sample:?}");
    }

    #[test]
    fn axis_aligned_lines_split_anywhere_cover_what_the_whole_line_covers(
        start in 0i32..(30 * 16), len in 1i32..(25 * 16), cut in 0.05f32..0.95,
        across in 0i32..(30 * 16), vertical in any::<bool>(),
        samples in prop_oneof![Just(1u32), Just(4u32)],
    ) {
        let st = state(32, 32, samples, 8);
        let a = start as f32 / 16.0;
        let b = (start + len) as f32 / 16.0;
        let m = ((a + cut * (b - a)) * 16.0).round() / 16.0;
        let c = across as f32 / 16.0;
        let pt = |t: f32| if vertical { [c, t] } else { [t, c] };
        let mut whole = Hits::new(&st);
        let mut split = Hits::new(&st);
        if let Ok(l) = setup_line([pt(a), pt(b)], 1.0, &st) {
            rasterize(&l.edges, l.bounds, st.pattern(), TileSize::default(), |q| whole.add(&q));
        }
        for (p, q) in [(a, m), (m, b)] {
            if let Ok(l) = setup_line([pt(p), pt(q)], 1.0, &st) {
                rasterize(&l.edges, l.bounds, st.pattern(), TileSize::default(), |q| split.add(&q));
            }
        }
        prop_assert!(split.counts.iter().all(|&c| c <= 1), "a sample covered twice at the joint");
        prop_assert_eq!(&split.counts, &whole.counts);
    }
}
