//! Point setup: a point becomes an axis-aligned square with four edge
//! functions (WebGPU "Point Rasterization",
//! <https://www.w3.org/TR/webgpu/#point-rasterization>: points are one pixel
//! in size; Vulkan "Basic Point Rasterization"; lavapipe's
//! `lp_setup_point.c`, non-legacy points).
//!
//! Lavapipe's squares: side `S = max(2^bits, snap(size))` fixed-point
//! units, top-left corner `snap(position - pixel_offset) - S / 2` (integer
//! division), both snapped half away from zero. A sample is covered iff it
//! lies in `[x0, x0 + S) x [y0, y0 + S)`: left and top inclusive. The size
//! is clamped to lavapipe's maximum of 255 pixels. Points are not clipped,
//! only culled by their bounding box (and dropped by
//! [`crate::raster::clipping::clip_point`] outside the depth range or behind
//! the eye); every varying takes the vertex's value
//! ([`crate::raster::interpolation::Interpolator::point`]). Points are never
//! culled and their fragments are front-facing.
//!
//! The square is expressed as four [`EdgeFunction`]s through its corners
//! (same inequalities as lavapipe's hand-made planes), so the coverage
//! walker is the one triangles use.

use super::grid::PixelBounds;
use super::setup::{bounds_of, snap_half_away, EdgeFunction, Rejection, FIXED_LIMIT};
use super::state::RasterState;

/// Lavapipe's `LP_MAX_POINT_WIDTH`.
pub const MAX_POINT_SIZE: f32 = 255.0;

/// A point ready for rasterization.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct PointSetup {
    /// Top-left corner of the square, fixed point.
    pub origin: [i64; 2],
    /// Side of the square, fixed-point units.
    pub side: i64,
    /// Left, bottom, right and top edges.
    pub edges: [EdgeFunction; 4],
    /// Pixels that can be covered, clipped to framebuffer ∩ scissor.
    pub bounds: PixelBounds,
}

/// Sets up a point at window position `xy` of `size` pixels (WebGPU: 1).
pub fn setup_point(xy: [f32; 2], size: f32, state: &RasterState) -> Result<PointSetup, Rejection> {
    if xy.iter().chain(&[size]).any(|v| !v.is_finite()) {
        return Err(Rejection::NonFinite);
    }
    let bits = state.bits();
    let off = state.pattern().pixel_offset();
    let size = size.min(MAX_POINT_SIZE);
    let snapped = snap_half_away(size, bits).ok_or(Rejection::OutsideGuardBand)?;
    let side = snapped.max(bits.one());
    let snap = |v: f32| snap_half_away(v - off, bits).ok_or(Rejection::OutsideGuardBand);
    let origin = [snap(xy[0])? - side / 2, snap(xy[1])? - side / 2];
    let (x0, y0, x1, y1) = (origin[0], origin[1], origin[0] + side, origin[1] + side);
    if [x0, y0, x1, y1].iter().any(|c| c.abs() > FIXED_LIMIT) {
        return Err(Rejection::OutsideGuardBand);
    }
    // Counter-clockwise in NDC: down the left side, along the bottom, up the
    // right side, back along the top.
    let corners = [[x0, y0], [x0, y1], [x1, y1], [x1, y0]];
    let bounds = bounds_of(&corners, state)?;
    let edges = [0, 1, 2, 3].map(|i| EdgeFunction::new(corners[i], corners[(i + 1) % 4]));
    Ok(PointSetup {
        origin,
        side,
        edges,
        bounds,
    })
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::raster::coverage::{rasterize, TileSize};
    use crate::raster::SubpixelBits;

    fn samples(p: &PointSetup, st: &RasterState) -> Vec<(u32, u32, u16)> {
        let mut out = Vec::new();
        rasterize(&p.edges, p.bounds, st.pattern(), TileSize::default(), |q| {
            for i in 0..4 {
                if q.masks[i] != 0 {
                    let (x, y) = q.pixel(i);
                    out.push((x, y, q.masks[i]));
                }
            }
        });
        out.sort_by_key(|&(x, y, _)| (y, x));
        out
    }

    #[test]
    fn a_one_pixel_point_covers_the_pixel_whose_centre_is_in_its_square() {
        let st = RasterState::new(8, 8, 1, SubpixelBits::LAVAPIPE).unwrap();
        let p = setup_point([3.5, 2.5], 1.0, &st).unwrap();
        assert_eq!((p.origin, p.side), ([640, 384], 256));
        assert_eq!(samples(&p, &st), vec![(3, 2, 1)]);
        // On a pixel corner, (4, 3): the square spans [3.5, 4.5) x [2.5, 3.5)
        // and holds the centre of (3, 2) on its inclusive left and top edges.
        let p = setup_point([4.0, 3.0], 1.0, &st).unwrap();
        assert_eq!(samples(&p, &st), vec![(3, 2, 1)]);
        // Tiny points still cover one pixel; a 2.0 point four.
        assert_eq!(
            samples(&setup_point([3.5, 2.5], 0.1, &st).unwrap(), &st).len(),
            1
        );
        assert_eq!(
            samples(&setup_point([4.0, 3.0], 2.0, &st).unwrap(), &st).len(),
            4
        );
    }

    #[test]
    fn points_cover_exactly_the_samples_in_their_square() {
        let st = RasterState::new(8, 8, 4, SubpixelBits::LAVAPIPE).unwrap();
        let p = setup_point([4.0, 4.0], 1.0, &st).unwrap();
        // The square [3.5, 4.5)^2 in pixels.
        let got = samples(&p, &st);
        let mut want = Vec::new();
        for y in 0..8u32 {
            for x in 0..8u32 {
                let mut m = 0u16;
                for (s, l) in st.pattern().locations().iter().enumerate() {
                    let (sx, sy) = (x as f32 + l[0], y as f32 + l[1]);
                    if (3.5..4.5).contains(&sx) && (3.5..4.5).contains(&sy) {
                        m |= 1 << s;
                    }
                }
                if m != 0 {
                    want.push((x, y, m));
                }
            }
        }
        assert_eq!(got, want);
    }

    #[test]
    fn off_screen_huge_and_nan_points() {
        let st = RasterState::new(8, 8, 1, SubpixelBits::LAVAPIPE).unwrap();
        assert_eq!(
            setup_point([-3.0, 2.0], 1.0, &st),
            Err(Rejection::OutsideRegion)
        );
        assert_eq!(
            setup_point([1e30, 2.0], 1.0, &st),
            Err(Rejection::OutsideGuardBand)
        );
        assert_eq!(
            setup_point([f32::NAN, 2.0], 1.0, &st),
            Err(Rejection::NonFinite)
        );
        assert_eq!(setup_point([2.0, 2.0], 1e30, &st).unwrap().side, 255 * 256);
    }
}
