//! Line setup: a line segment becomes a rectangle with four edge functions
//! (WebGPU "Line Rasterization", <https://www.w3.org/TR/webgpu/#line-rasterization>,
//! lines are one pixel wide; Vulkan "Basic Line Segment Rasterization";
//! lavapipe's `lp_setup_line.c` with `line_rectangular`).
//!
//! Lavapipe's rectangular lines: with `dx = x0 - x1`, `dy = y0 - y1` (window
//! coordinates, `f32`) and `scale = (width / 2) / sqrt(dx² + dy²)`, the
//! snapped half-width offset is `(tx, ty) = snap((-dy * scale, dx *
//! scale))`, and the corners are `P0 - t, P1 - t, P1 + t, P0 + t` around the
//! snapped endpoints `P = snap(position - pixel_offset)`. No end caps. Line
//! setup snaps half away from zero (`util_iround`), not half to even like
//! triangles ([`crate::raster::setup::snap_half_away`]). Edges, biases and
//! coverage are the triangle rules ([`crate::raster::setup::EdgeFunction`]);
//! the corners are in positive (counter-clockwise in NDC) order whichever
//! way the line runs. A zero-length line is dropped. Lines are never culled
//! and their fragments are front-facing.
//!
//! Decided where lavapipe is silent or differs: the bounding box uses the
//! triangle formula (`x0 = min >> bits`, where lavapipe's line code rounds
//! `x0` up: the same pixels with one sample, and with several it keeps
//! samples left of the first pixel centre); with several samples the pixel
//! offset is 0 as for triangles. Lines are not clipped in x and y
//! ([`crate::raster::clipping::Clipper::clip_line`]), so their coordinates
//! can be large: beyond [`crate::raster::setup::FIXED_LIMIT`] they are
//! rejected.

use super::grid::PixelBounds;
use super::setup::{bounds_of, snap_half_away, EdgeFunction, Rejection};
use super::state::RasterState;

/// A line segment ready for rasterization.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct LineSetup {
    /// The rectangle's corners in fixed point, in edge order.
    pub corners: [[i64; 2]; 4],
    /// Edges corner 0→1, 1→2, 2→3, 3→0.
    pub edges: [EdgeFunction; 4],
    /// Pixels that can be covered, clipped to framebuffer ∩ scissor.
    pub bounds: PixelBounds,
}

/// Sets up the segment from `xy[0]` to `xy[1]` (window coordinates) of
/// `width` pixels (WebGPU: 1).
pub fn setup_line(
    xy: [[f32; 2]; 2],
    width: f32,
    state: &RasterState,
) -> Result<LineSetup, Rejection> {
    if xy.iter().flatten().chain(&[width]).any(|v| !v.is_finite()) {
        return Err(Rejection::NonFinite);
    }
    let bits = state.bits();
    let off = state.pattern().pixel_offset();
    let dx = xy[0][0] - xy[1][0];
    let dy = xy[0][1] - xy[1][1];
    let len2 = dx * dx + dy * dy;
    if len2 == 0.0 {
        return Err(Rejection::ZeroArea);
    }
    if !len2.is_finite() {
        return Err(Rejection::OutsideGuardBand);
    }
    let scale = (width * 0.5) / len2.sqrt();
    let snap = |v: f32| snap_half_away(v, bits).ok_or(Rejection::OutsideGuardBand);
    let tx = snap(-dy * scale)?;
    let ty = snap(dx * scale)?;
    let p0 = [snap(xy[0][0] - off)?, snap(xy[0][1] - off)?];
    let p1 = [snap(xy[1][0] - off)?, snap(xy[1][1] - off)?];
    let corners = [
        [p0[0] - tx, p0[1] - ty],
        [p1[0] - tx, p1[1] - ty],
        [p1[0] + tx, p1[1] + ty],
        [p0[0] + tx, p0[1] + ty],
    ];
    if corners
        .iter()
        .flatten()
        .any(|c| c.abs() > super::setup::FIXED_LIMIT)
    {
        return Err(Rejection::OutsideGuardBand);
    }
    let bounds = bounds_of(&corners, state)?;
    let edges = [0, 1, 2, 3].map(|i| EdgeFunction::new(corners[i], corners[(i + 1) % 4]));
    Ok(LineSetup {
        corners,
        edges,
        bounds,
    })
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::raster::coverage::{rasterize, rasterize_reference, TileSize};
    use crate::raster::setup::signed_area;
    use crate::raster::SubpixelBits;

    fn pixels(l: &LineSetup, st: &RasterState) -> Vec<(u32, u32)> {
        let mut out = Vec::new();
        rasterize(&l.edges, l.bounds, st.pattern(), TileSize::default(), |q| {
            for i in 0..4 {
                if q.masks[i] != 0 {
                    out.push(q.pixel(i));
                }
            }
        });
        out.sort_by_key(|&(x, y)| (y, x));
        out
    }

    #[test]
    fn a_horizontal_line_covers_one_row_without_end_caps() {
        let st = RasterState::new(16, 8, 1, SubpixelBits::LAVAPIPE).unwrap();
        // From the centre of (2, 3) to the centre of (9, 3): the rectangle
        // spans x 2.5..9.5 and y 3.0..4.0, so it holds the centres of row 3,
        // columns 2 to 8 (x = 9.5 is its exclusive right end).
        let l = setup_line([[2.5, 3.5], [9.5, 3.5]], 1.0, &st).unwrap();
        assert_eq!(pixels(&l, &st), (2..9).map(|x| (x, 3)).collect::<Vec<_>>());
        // Reversed: same pixels.
        let r = setup_line([[9.5, 3.5], [2.5, 3.5]], 1.0, &st).unwrap();
        assert_eq!(pixels(&r, &st), pixels(&l, &st));
    }

    #[test]
    fn corners_are_positively_ordered_in_every_direction() {
        let st = RasterState::new(64, 64, 1, SubpixelBits::LAVAPIPE).unwrap();
        for (a, b) in [
            ([10.0, 10.0], [50.0, 20.0]),
            ([50.0, 20.0], [10.0, 10.0]),
            ([30.0, 5.0], [31.0, 60.0]),
            ([31.0, 60.0], [30.0, 5.0]),
            ([5.3, 40.1], [60.7, 3.9]),
        ] {
            let l = setup_line([a, b], 1.0, &st).unwrap();
            let c = l.corners;
            assert!(signed_area([c[0], c[1], c[2]]) > 0);
            assert!(signed_area([c[0], c[2], c[3]]) > 0);
            let mut reference = Vec::new();
            rasterize_reference(&l.edges, st.region().unwrap(), st.pattern(), |q| {
                reference.push(q)
            });
            let mut got = Vec::new();
            rasterize(
                &l.edges,
                l.bounds,
                st.pattern(),
                TileSize::new(4).unwrap(),
                |q| got.push(q),
            );
            assert_eq!(got, reference);
            // A one-pixel-wide rectangle: about one pixel per unit of length.
            let covered: u32 = got.iter().map(|q| q.covered_samples()).sum();
            let len = ((a[0] - b[0]).powi(2) + (a[1] - b[1]).powi(2)).sqrt();
            assert!(
                (covered as f32 - len).abs() <= len * 0.2 + 3.0,
                "{covered} for {len}"
            );
        }
    }

    #[test]
    fn degenerate_and_huge_lines() {
        let st = RasterState::new(16, 16, 1, SubpixelBits::LAVAPIPE).unwrap();
        assert_eq!(
            setup_line([[3.0, 3.0], [3.0, 3.0]], 1.0, &st),
            Err(Rejection::ZeroArea)
        );
        assert_eq!(
            setup_line([[f32::NAN, 3.0], [3.0, 3.0]], 1.0, &st),
            Err(Rejection::NonFinite)
        );
        assert_eq!(
            setup_line([[-1e30, 3.0], [1e30, 3.0]], 1.0, &st),
            Err(Rejection::OutsideGuardBand)
        );
        assert_eq!(
            setup_line([[-3e38, 3.0], [3e38, 3.0]], 1.0, &st),
            Err(Rejection::OutsideGuardBand)
        );
        assert!(setup_line([[-1e5, 3.5], [1e5, 3.5]], 1.0, &st).is_ok());
        assert_eq!(
            setup_line([[-9.0, 3.5], [-2.0, 3.5]], 1.0, &st),
            Err(Rejection::OutsideRegion)
        );
    }
}
