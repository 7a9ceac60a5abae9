//! Triangle setup: snapping to the fixed-point grid, facing, culling and the
//! edge functions that decide coverage (WebGPU "Polygon Rasterization",
//! <https://www.w3.org/TR/webgpu/#polygon-rasterization>; Vulkan "Basic
//! Polygon Rasterization"; lavapipe's `lp_setup_tri.c`).
//!
//! Lavapipe's rules, generalised from 8 sub-pixel bits to `bits`:
//!
//! - **Snapping:** `X = round_half_to_even((x - pixel_offset) * 2^bits)`, the
//!   subtraction and multiply in `f32` (`pixel_offset` is 0.5 with one sample,
//!   making integer points pixel centres, and 0 with several; see
//!   [`crate::raster::multisample`]). A vertex moved by half a step (1/512
//!   pixel at 8 bits) or less snaps back.
//! - **Area and facing:** `area = (X0 - X1)(Y2 - Y0) - (X2 - X0)(Y0 - Y1)` in
//!   `i64`. Window y points down, so `area > 0` is a triangle
//!   counter-clockwise in NDC (y up): front-facing under `FrontFace::Ccw`.
//!   Zero area: dropped. Culling uses this sign.
//! - **Ordering:** a negative area swaps vertices 1 and 2 (vertex 0, the
//!   provoking vertex, stays first) so the area is positive;
//!   [`TriangleSetup::order`] records it.
//! - **Edges:** for the edge from vertex `i` to `i + 1`: `dcdx = Y_i -
//!   Y_{i+1}`, `dcdy = X_i - X_{i+1}`, `c = dcdx * X_i - dcdy * Y_i`, plus 1
//!   when `dcdx < 0` (a left edge) or `dcdx == 0 && dcdy > 0` (a top edge).
//!   A point `(X, Y)` is covered iff `c + dcdy * Y - dcdx * X > 0` for every
//!   edge: left and top edges inclusive, right and bottom exclusive, each
//!   point of a shared edge covered exactly once.
//! - **Bounding box:** `x0 = min X >> bits`, `x1 = (max X - 1) >> bits`
//!   (likewise y), clipped to framebuffer ∩ scissor.
//!
//! Decided where lavapipe is silent: a non-finite window coordinate rejects
//! the triangle ([`Rejection::NonFinite`]); a snapped coordinate beyond
//! [`FIXED_LIMIT`] rejects it too ([`Rejection::OutsideGuardBand`]: clipped
//! triangles never get there, and rejecting keeps every edge evaluation
//! inside `i64`, see [`crate::raster`]). Nothing here can overflow or panic
//! for any `f32` input.

use super::grid::{PixelBounds, SubpixelBits};
use super::state::RasterState;
use wgpu_types::{Face, FrontFace};

/// Why a primitive produced no coverage at setup.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub enum Rejection {
    /// A window coordinate is NaN or infinite.
    NonFinite,
    /// A snapped coordinate exceeds [`FIXED_LIMIT`] (only reachable by
    /// primitives that bypassed clipping).
    OutsideGuardBand,
    /// Zero fixed-point area (a triangle), zero length (a line) or zero size.
    ZeroArea,
    /// Removed by the cull mode.
    Culled,
    /// The bounding box misses the framebuffer-and-scissor region.
    OutsideRegion,
}

/// The largest snapped coordinate magnitude accepted, in fixed-point units:
/// `2^30`, so `2^(30 - bits)` pixels from the origin (4,194,304 at 8 bits,
/// 16,384 at 16).
pub const FIXED_LIMIT: i64 = 1 << 30;

/// Snaps `v` (a window coordinate minus the pixel offset) to the grid:
/// `round_half_to_even(v * 2^bits)`. `None` if not finite or beyond
/// [`FIXED_LIMIT`].
pub fn snap_half_even(v: f32, bits: SubpixelBits) -> Option<i64> {
    let r = (v * bits.one_f32()).round_ties_even();
    (r.abs() <= FIXED_LIMIT as f32).then_some(r as i64)
}

/// Snaps as lavapipe's line and point setup do, `util_iround(2^bits * v)`:
/// half away from zero, by adding ±0.5 in `f32` and truncating. `None` if
/// not finite or beyond [`FIXED_LIMIT`].
pub fn snap_half_away(v: f32, bits: SubpixelBits) -> Option<i64> {
    let f = bits.one_f32() * v;
    let r = if f >= 0.0 {
        (f + 0.5).trunc()
    } else {
        (f - 0.5).trunc()
    };
    (r.abs() <= FIXED_LIMIT as f32).then_some(r as i64)
}

/// One edge's half-plane: a point `(X, Y)` in fixed-point units is inside
/// iff `c + dcdy * Y - dcdx * X > 0`. The top-left bias is folded into `c`.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub struct EdgeFunction {
    pub c: i64,
    pub dcdx: i64,
    pub dcdy: i64,
}

impl EdgeFunction {
    /// The edge from `from` to `to` of a polygon with positive area, with
    /// lavapipe's top-left bias.
    ///
    /// A zero-length edge (`from == to`) is neither top nor left and
    /// covers no point: a polygon with one covers nothing.
    pub fn new(from: [i64; 2], to: [i64; 2]) -> EdgeFunction {
        let dcdx = from[1] - to[1];
        let dcdy = from[0] - to[0];
        let mut edge = EdgeFunction {
            c: dcdx * from[0] - dcdy * from[1],
            dcdx,
            dcdy,
        };
        if edge.is_top_left() {
            edge.c += 1;
        }
        edge
    }

    /// The edge value at `(x, y)` (fixed-point units).
    pub fn eval(&self, x: i64, y: i64) -> i64 {
        self.c + self.dcdy * y - self.dcdx * x
    }

    /// Whether `(x, y)` is on the inside.
    pub fn covers(&self, x: i64, y: i64) -> bool {
        self.eval(x, y) > 0
    }

    /// Whether the edge is a left or a top one under lavapipe's rule
    /// (`dcdx < 0`, or horizontal with `dcdy > 0`): the edges whose own
    /// points count as inside, so [`EdgeFunction::new`] adds the bias.
    pub fn is_top_left(&self) -> bool {
        self.dcdx < 0 || (self.dcdx == 0 && self.dcdy > 0)
    }
}

/// A triangle ready for rasterization.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct TriangleSetup {
    /// The input vertex at each position: `[0, 1, 2]`, or `[0, 2, 1]` when
    /// the input winding had negative area.
    pub order: [usize; 3],
    /// The `front_facing` builtin's value.
    pub front_facing: bool,
    /// Snapped positions, in `order`.
    pub positions: [[i64; 2]; 3],
    /// Twice the fixed-point area, positive.
    pub area: i64,
    /// Edges 0→1, 1→2, 2→0 (in `order`).
    pub edges: [EdgeFunction; 3],
    /// Pixels that can be covered, clipped to framebuffer ∩ scissor.
    pub bounds: PixelBounds,
}

/// Twice the signed fixed-point area, lavapipe's
/// `dx01 * dy20 - dx20 * dy01`: positive is counter-clockwise in NDC.
pub fn signed_area(p: [[i64; 2]; 3]) -> i64 {
    (p[0][0] - p[1][0]) * (p[2][1] - p[0][1]) - (p[2][0] - p[0][0]) * (p[0][1] - p[1][1])
}

/// Whether a triangle of signed area `area` (never 0: zero-area triangles
/// are rejected before facing is asked) is front-facing.
pub fn is_front_facing(area: i64, front_face: FrontFace) -> bool {
    (area > 0) == (front_face == FrontFace::Ccw)
}

/// Whether `cull_mode` removes a triangle of this facing.
pub fn is_culled(front_facing: bool, cull_mode: Option<Face>) -> bool {
    matches!(
        (cull_mode, front_facing),
        (Some(Face::Front), true) | (Some(Face::Back), false)
    )
}

/// Snaps window positions with `pixel_offset` subtracted, half to even.
pub fn snap_positions<const N: usize>(
    xy: [[f32; 2]; N],
    pixel_offset: f32,
    bits: SubpixelBits,
) -> Result<[[i64; 2]; N], Rejection> {
    if xy.iter().flatten().any(|v| !v.is_finite()) {
        return Err(Rejection::NonFinite);
    }
    let mut p = [[0; 2]; N];
    for (out, v) in p.iter_mut().zip(xy) {
        for k in 0..2 {
            out[k] =
                snap_half_even(v[k] - pixel_offset, bits).ok_or(Rejection::OutsideGuardBand)?;
        }
    }
    Ok(p)
}

/// The bounding box of snapped points, clipped to the state's region.
pub fn bounds_of(points: &[[i64; 2]], state: &RasterState) -> Result<PixelBounds, Rejection> {
    let region = state.region().ok_or(Rejection::OutsideRegion)?;
    let mut min = [i64::MAX; 2];
    let mut max = [i64::MIN; 2];
    for p in points {
        for k in 0..2 {
            min[k] = min[k].min(p[k]);
            max[k] = max[k].max(p[k]);
        }
    }
    PixelBounds::of_fixed_box(min, max, state.bits(), &region).ok_or(Rejection::OutsideRegion)
}

/// Sets up a triangle from its window positions (x, y in pixels, y down),
/// in primitive order.
pub fn setup_triangle(xy: [[f32; 2]; 3], state: &RasterState) -> Result<TriangleSetup, Rejection> {
    let p = snap_positions(xy, state.pattern().pixel_offset(), state.bits())?;
    let area = signed_area(p);
    if area == 0 {
        return Err(Rejection::ZeroArea);
    }
    let front_facing = is_front_facing(area, state.front_face);
    if is_culled(front_facing, state.cull_mode) {
        return Err(Rejection::Culled);
    }
    // `area` is not 0 here, so `> 0` and `>= 0` are the same test.
    let (order, positions, area) = if area > 0 {
        ([0, 1, 2], p, area)
    } else {
        ([0, 2, 1], [p[0], p[2], p[1]], -area)
    };
    let bounds = bounds_of(&positions, state)?;
    let edges = [
        EdgeFunction::new(positions[0], positions[1]),
        EdgeFunction::new(positions[1], positions[2]),
        EdgeFunction::new(positions[2], positions[0]),
    ];
    Ok(TriangleSetup {
        order,
        front_facing,
        positions,
        area,
        edges,
        bounds,
    })
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::raster::coverage::{rasterize, TileSize};

    fn state(w: u32, h: u32) -> RasterState {
        RasterState::new(w, h, 1, SubpixelBits::LAVAPIPE).unwrap()
    }

    /// Covered pixels of a triangle, as (x, y).
    fn pixels(xy: [[f32; 2]; 3], st: &RasterState) -> Vec<(u32, u32)> {
        let mut out = Vec::new();
        if let Ok(t) = setup_triangle(xy, st) {
            rasterize(&t.edges, t.bounds, st.pattern(), TileSize::default(), |q| {
                for (i, m) in q.masks.iter().enumerate() {
                    if *m != 0 {
                        out.push(q.pixel(i));
                    }
                }
            });
        }
        out.sort_by_key(|&(x, y)| (y, x));
        out
    }

    #[test]
    fn snapping_rounds_half_to_even_and_small_moves_snap_back() {
        let b = SubpixelBits::LAVAPIPE;
        assert_eq!(snap_half_even(1.0, b), Some(256));
        assert_eq!(snap_half_even(1.5 / 256.0, b), Some(2));
        assert_eq!(snap_half_even(2.5 / 256.0, b), Some(2));
        assert_eq!(snap_half_even(-2.5 / 256.0, b), Some(-2));
        assert_eq!(snap_half_away(2.5 / 256.0, b), Some(3));
        assert_eq!(snap_half_away(-2.5 / 256.0, b), Some(-3));
        assert_eq!(snap_half_even(f32::NAN, b), None);
        assert_eq!(snap_half_even(1e30, b), None);
        assert_eq!(snap_half_even(4_194_304.0, b), Some(FIXED_LIMIT));
        assert_eq!(snap_half_even(4_194_305.0, b), None);

        // A vertex moved by +1/512 px (a tie) snaps back to an even step;
        // 3/1024 px moves it one step.
        let st = state(8, 8);
        let base = [[1.5, 1.5], [6.5, 2.5], [3.5, 6.5]];
        let tie = [[1.5 + 1.0 / 512.0, 1.5], [6.5, 2.5], [3.5, 6.5]];
        let moved = [[1.5 + 3.0 / 1024.0, 1.5], [6.5, 2.5], [3.5, 6.5]];
        let p = |xy| setup_triangle(xy, &st).unwrap().positions;
        assert_eq!(p(tie), p(base));
        assert_eq!(p(moved)[0][0], p(base)[0][0] + 1);
        assert_eq!(pixels(tie, &st), pixels(base, &st));
        // For other sub-pixel precisions the tie is half their step.
        for bits in [4, 12, 16] {
            let b = SubpixelBits::new(bits).unwrap();
            let st = RasterState::new(8, 8, 1, b).unwrap();
            let half = 0.5 / b.one_f32();
            let even = [[2.5 + half * 2.0 * 4.0, 1.5], [6.5, 2.5], [3.5, 6.5]];
            let tie = [[even[0][0] + half, 1.5], [6.5, 2.5], [3.5, 6.5]];
            assert_eq!(
                setup_triangle(tie, &st).unwrap().positions,
                setup_triangle(even, &st).unwrap().positions
            );
        }
    }

    #[test]
    fn shared_vertical_edge_goes_to_the_right_hand_triangle() {
        // x = 4.5 runs through the centres of column 4.
        let st = state(8, 8);
        let left = pixels([[4.5, 0.0], [0.0, 4.0], [4.5, 8.0]], &st);
        let right = pixels([[4.5, 0.0], [4.5, 8.0], [8.0, 4.0]], &st);
        assert!(right.iter().filter(|p| p.0 == 4).count() == 8);
        assert!(left.iter().all(|p| p.0 < 4));
        assert!(left.iter().all(|p| !right.contains(p)));
        // Vertex order does not matter.
        assert_eq!(pixels([[4.5, 8.0], [4.5, 0.0], [8.0, 4.0]], &st), right);
    }

    #[test]
    fn shared_horizontal_edge_goes_to_the_lower_triangle() {
        // y = 4.5 runs through the centres of row 4.
        let st = state(8, 8);
        let upper = pixels([[0.0, 4.5], [8.0, 4.5], [4.0, 0.0]], &st);
        let lower = pixels([[0.0, 4.5], [4.0, 8.0], [8.0, 4.5]], &st);
        assert_eq!(lower.iter().filter(|p| p.1 == 4).count(), 8);
        assert!(upper.iter().all(|p| p.1 < 4));
        // Together they cover the target's row 4 once and nothing twice.
        assert!(upper.iter().all(|p| !lower.contains(p)));
    }

    #[test]
    fn zero_area_collinear_and_repeated_vertices_draw_nothing() {
        let st = state(8, 8);
        for xy in [
            [[1.0, 1.0], [1.0, 1.0], [6.0, 6.0]],
            [[1.0, 1.0], [3.5, 3.5], [6.0, 6.0]],
            [[0.5, 2.5], [7.5, 2.5], [3.0, 2.5]],
            [[2.0, 2.0], [2.0, 2.0], [2.0, 2.0]],
        ] {
            assert_eq!(setup_triangle(xy, &st), Err(Rejection::ZeroArea), "{xy:?}");
        }
        // Not collinear in float, collinear once snapped.
        let xy = [[1.0, 1.0], [6.0, 6.0 + 1.0 / 1024.0], [3.5, 3.5]];
        assert_eq!(setup_triangle(xy, &st), Err(Rejection::ZeroArea));
    }

    #[test]
    fn slivers_off_a_line_by_less_than_a_step_draw_nothing_by_one_step_their_left_edge() {
        let st = state(8, 8);
        let sliver = |d: f32| [[4.5, 0.5], [4.5, 7.5], [4.5 + d, 4.0]];
        assert_eq!(
            setup_triangle(sliver(1.0 / 1024.0), &st),
            Err(Rejection::ZeroArea)
        );
        assert!(pixels(sliver(1.0 / 1024.0), &st).is_empty());
        // One step right of the line: only centres on the inclusive left
        // edge x = 4.5 are inside, rows 1..=6 (row 0's centre is the top
        // vertex, on the exclusive upper-right edge; row 7's the bottom one).
        let got = pixels(sliver(1.0 / 256.0), &st);
        assert_eq!(got, (1..=6).map(|y| (4, y)).collect::<Vec<_>>());
        // Mirrored to the left of the line: now x = 4.5 is a right edge.
        assert!(pixels([[4.5, 0.5], [4.5, 7.5], [4.5 - 1.0 / 256.0, 4.0]], &st).is_empty());
    }

    #[test]
    fn facing_and_culling_with_both_front_faces() {
        // Counter-clockwise in NDC (y up) is clockwise on the y-down screen.
        let ndc_ccw = [[2.0, 6.0], [6.0, 6.0], [4.0, 2.0]];
        let ndc_cw = [[2.0, 6.0], [4.0, 2.0], [6.0, 6.0]];
        let st = state(8, 8);
        let t = setup_triangle(ndc_ccw, &st).unwrap();
        assert!(t.front_facing);
        assert_eq!(t.order, [0, 1, 2]);
        let t = setup_triangle(ndc_cw, &st).unwrap();
        assert!(!t.front_facing);
        assert_eq!(t.order, [0, 2, 1]);
        assert!(t.area > 0);

        let cw_front = st.clone().with_front_face(FrontFace::Cw);
        assert!(!setup_triangle(ndc_ccw, &cw_front).unwrap().front_facing);
        assert!(setup_triangle(ndc_cw, &cw_front).unwrap().front_facing);

        for (front_face, cull, drawn_ccw, drawn_cw) in [
            (FrontFace::Ccw, Some(Face::Back), true, false),
            (FrontFace::Ccw, Some(Face::Front), false, true),
            (FrontFace::Cw, Some(Face::Back), false, true),
            (FrontFace::Cw, Some(Face::Front), true, false),
            (FrontFace::Cw, None, true, true),
        ] {
            let s = st.clone().with_front_face(front_face).with_cull_mode(cull);
            let drawn = |xy| match setup_triangle(xy, &s) {
                Ok(_) => true,
                Err(Rejection::Culled) => false,
                Err(e) => panic!("{e:?}"),
            };
            assert_eq!(
                (drawn(ndc_ccw), drawn(ndc_cw)),
                (drawn_ccw, drawn_cw),
                "{front_face:?} {cull:?}"
            );
        }
        // Both windings cover the same pixels.
        assert_eq!(
            pixels(ndc_ccw, &st),
            pixels([ndc_ccw[0], ndc_ccw[2], ndc_ccw[1]], &st)
        );
    }

    #[test]
    fn bounding_box_follows_lavapipe_and_is_clipped_to_the_scissor() {
        let st = state(16, 16);
        // Centres 2.5 .. 9.5 in x: fixed 512 .. 2304 -> x0 = 2, x1 = 8.
        let t = setup_triangle([[2.5, 1.5], [9.5, 1.5], [2.5, 7.5]], &st).unwrap();
        assert_eq!(
            t.bounds,
            PixelBounds {
                x0: 2,
                y0: 1,
                x1: 8,
                y1: 6
            }
        );
        let sc = st.clone().with_scissor(crate::raster::Rect {
            x: 4,
            y: 0,
            width: 2,
            height: 3,
        });
        let t = setup_triangle([[2.5, 1.5], [9.5, 1.5], [2.5, 7.5]], &sc).unwrap();
        assert_eq!(
            t.bounds,
            PixelBounds {
                x0: 4,
                y0: 1,
                x1: 5,
                y1: 2
            }
        );
        assert_eq!(
            pixels([[2.5, 1.5], [9.5, 1.5], [2.5, 7.5]], &sc),
            vec![(4, 1), (5, 1), (4, 2), (5, 2)]
        );
        assert_eq!(
            setup_triangle([[-9.0, 1.0], [-2.0, 1.0], [-5.0, 7.0]], &st),
            Err(Rejection::OutsideRegion)
        );
    }

    #[test]
    fn huge_and_non_finite_coordinates_are_rejected_without_overflow() {
        let st = state(16, 16);
        for big in [1e6f32, 4.2e6, 1e9, 1e18, 1e30, f32::MAX] {
            let r = setup_triangle([[-big, -big], [big, -big], [0.0, big]], &st);
            if big < 4.1e6 {
                let t = r.unwrap();
                assert_eq!(
                    t.bounds,
                    PixelBounds {
                        x0: 0,
                        y0: 0,
                        x1: 15,
                        y1: 15
                    }
                );
            } else {
                assert_eq!(r, Err(Rejection::OutsideGuardBand), "{big}");
            }
        }
        assert_eq!(
            setup_triangle([[f32::NAN, 0.0], [1.0, 0.0], [0.0, 1.0]], &st),
            Err(Rejection::NonFinite)
        );
        assert_eq!(
            setup_triangle([[f32::INFINITY, 0.0], [1.0, 0.0], [0.0, 1.0]], &st),
            Err(Rejection::NonFinite)
        );
        // The extremes of the accepted range: every edge value fits.
        let l = 4_194_304.0f32 - 0.5;
        let t = setup_triangle([[-l, -l], [l, -l], [-l, l]], &st).unwrap();
        for e in t.edges {
            for (x, y) in [(0, 0), (15 << 8, 15 << 8), (-FIXED_LIMIT, FIXED_LIMIT)] {
                assert!(e.eval(x, y).abs() <= 1 << 62);
            }
        }
    }

    #[test]
    fn edge_bias_is_lavapipes_top_left_rule() {
        // A left edge (going down on the left side) and a top edge (going
        // right along the top, y down... here: dcdx == 0, dcdy > 0).
        let left = EdgeFunction::new([0, 0], [0, 256]);
        assert!(left.is_top_left() && left.dcdx < 0);
        assert!(left.covers(0, 128));
        let right = EdgeFunction::new([0, 256], [0, 0]);
        assert!(!right.is_top_left() && !right.covers(0, 128));
        let top = EdgeFunction::new([256, 0], [0, 0]);
        assert!(top.is_top_left() && top.dcdx == 0 && top.dcdy > 0);
        assert!(top.covers(128, 0));
        let bottom = EdgeFunction::new([0, 0], [256, 0]);
        assert!(!bottom.is_top_left() && !bottom.covers(128, 0));
    }

    #[test]
    fn a_zero_length_edge_is_not_top_left_and_covers_nothing() {
        for p in [[0, 0], [256, -512], [-FIXED_LIMIT, FIXED_LIMIT]] {
            let e = EdgeFunction::new(p, p);
            assert!(!e.is_top_left(), "{p:?}");
            for (x, y) in [(0, 0), (p[0], p[1]), (p[0] + 1, p[1] - 1), (-7, 9)] {
                assert!(!e.covers(x, y), "{p:?} at {x},{y}");
            }
        }
    }
}
