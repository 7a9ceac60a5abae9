//! Rasterization proper: which samples of which pixels a primitive covers,
//! delivered per 2x2 quad (WebGPU "Rasterization",
//! <https://www.w3.org/TR/webgpu/#rasterization>: the fragments and their
//! coverage masks; Vulkan "Multisampling" for per-sample coverage).
//!
//! A sample is covered iff every edge function of the primitive is positive
//! at the sample's snapped position ([`crate::raster::setup`]; samples in
//! [`crate::raster::multisample`]), over the primitive's bounding box
//! (already clipped to framebuffer ∩ scissor).
//!
//! [`rasterize`] walks the box in square tiles aligned to multiples of their
//! size, like lavapipe's 64/16/4 blocks: a tile entirely outside one edge is
//! skipped, a tile entirely inside every edge is emitted without evaluating
//! edges, and the rest is tested sample by sample. That is speed only: the
//! output, including its order, is the same for every tile size and equal to
//! [`rasterize_reference`]'s brute-force test. Quads come out in row-major
//! order of their top-left pixel (y, then x), only those with at least one
//! covered sample.
//!
//! The output suits the fragment stage directly: a warp of `W` lanes is `W/4`
//! quads, lane `4q + i` being pixel `i` of quad `q` in the order top-left,
//! top-right, bottom-left, bottom-right; pixels with an empty mask become
//! helper lanes (derivatives need the whole quad); a pixel's mask is its
//! per-sample coverage for MSAA and the `sample_mask` builtin.

use super::grid::PixelBounds;
use super::multisample::{SamplePattern, MAX_SAMPLES};
use super::setup::EdgeFunction;

/// Pixel `i` of a quad is at `(x + QUAD_OFFSETS[i].0, y + QUAD_OFFSETS[i].1)`:
/// top-left, top-right, bottom-left, bottom-right (the WGSL quad lane order).
pub const QUAD_OFFSETS: [(u32, u32); 4] = [(0, 0), (1, 0), (0, 1), (1, 1)];

/// The coverage of one 2x2 quad: its top-left pixel (both coordinates even)
/// and, per pixel in [`QUAD_OFFSETS`] order, the mask of covered samples
/// (bit `s` for sample `s`).
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub struct QuadCoverage {
    pub x: u32,
    pub y: u32,
    pub masks: [u16; 4],
}

impl QuadCoverage {
    /// Framebuffer coordinates of pixel `i`.
    pub fn pixel(&self, i: usize) -> (u32, u32) {
        (self.x + QUAD_OFFSETS[i].0, self.y + QUAD_OFFSETS[i].1)
    }

    /// Bit `i` set when pixel `i` has a covered sample: the quad's part of
    /// a fragment warp's initial exec mask.
    pub fn lanes(&self) -> u8 {
        self.masks
            .iter()
            .enumerate()
            .fold(0, |m, (i, &s)| if s != 0 { m | 1 << i } else { m })
    }

    /// Total covered samples.
    pub fn covered_samples(&self) -> u32 {
        self.masks.iter().map(|m| m.count_ones()).sum()
    }
}

/// The side of the square tiles [`rasterize`] classifies before testing
/// samples: a power of two from 2 to 64 pixels (default 16).
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub struct TileSize(u32);

impl TileSize {
    /// `size` pixels a side; `None` unless a power of two in 2..=64.
    pub fn new(size: u32) -> Option<TileSize> {
        (size.is_power_of_two() && (2..=64).contains(&size)).then_some(TileSize(size))
    }

    /// The side in pixels.
    pub fn get(self) -> u32 {
        self.0
    }
}

impl Default for TileSize {
    fn default() -> TileSize {
        TileSize(16)
    }
}

/// How a tile relates to the primitive.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
enum Tile {
    Outside,
    Inside,
    Partial,
}

/// Per-edge, per-sample offsets of the edge value from its value at the
/// pixel's reference point.
struct SampleOffsets {
    count: usize,
    per_edge: Vec<[i64; MAX_SAMPLES]>,
}

impl SampleOffsets {
    fn new(edges: &[EdgeFunction], pattern: &SamplePattern) -> SampleOffsets {
        let offs = pattern.fixed_offsets();
        let per_edge = edges
            .iter()
            .map(|e| {
                let mut o = [0; MAX_SAMPLES];
                for (slot, s) in o.iter_mut().zip(offs) {
                    *slot = e.dcdy * s[1] - e.dcdx * s[0];
                }
                o
            })
            .collect();
        SampleOffsets {
            count: offs.len(),
            per_edge,
        }
    }

    /// The covered-sample mask of pixel `(px, py)`.
    fn mask(&self, edges: &[EdgeFunction], bits: u32, px: u32, py: u32, full: u16) -> u16 {
        let x = i64::from(px) << bits;
        let y = i64::from(py) << bits;
        let mut mask = full;
        for (e, offs) in edges.iter().zip(&self.per_edge) {
            let base = e.eval(x, y);
            for (s, o) in offs[..self.count].iter().enumerate() {
                if base + o <= 0 {
                    mask &= !(1 << s);
                }
            }
            if mask == 0 {
                break;
            }
        }
        mask
    }
}

/// Classifies the pixels `x0..=x1` by `y0..=y1` (all inside the bounds):
/// the extremes of each edge over the box spanned by their samples.
fn classify(edges: &[EdgeFunction], pattern: &SamplePattern, [x0, y0, x1, y1]: [u32; 4]) -> Tile {
    let b = pattern.bits().get();
    let [lo, hi] = pattern.offset_range();
    let xmin = (i64::from(x0) << b) + lo[0];
    let xmax = (i64::from(x1) << b) + hi[0];
    let ymin = (i64::from(y0) << b) + lo[1];
    let ymax = (i64::from(y1) << b) + hi[1];
    let mut inside = true;
    for e in edges {
        let (y_hi, y_lo) = if e.dcdy > 0 {
            (ymax, ymin)
        } else {
            (ymin, ymax)
        };
        let (x_hi, x_lo) = if e.dcdx < 0 {
            (xmax, xmin)
        } else {
            (xmin, xmax)
        };
        let max = e.eval(x_hi, y_hi);
        if max <= 0 {
            return Tile::Outside;
        }
        if e.eval(x_lo, y_lo) <= 0 {
            inside = false;
        }
    }
    if inside {
        Tile::Inside
    } else {
        Tile::Partial
    }
}

/// Rasterizes the primitive bounded by `edges` (3 for a triangle, 4 for a
/// line or point) over `bounds`, calling `emit` for each quad with coverage,
/// in row-major quad order. `bounds` must lie in the framebuffer of the
/// [`RasterState`](super::RasterState) the edges were set up with.
pub fn rasterize(
    edges: &[EdgeFunction],
    bounds: PixelBounds,
    pattern: &SamplePattern,
    tile: TileSize,
    mut emit: impl FnMut(QuadCoverage),
) {
    let t = tile.get();
    let bits = pattern.bits().get();
    let full = pattern.full_mask();
    let offsets = SampleOffsets::new(edges, pattern);
    let (tx0, tx1) = (bounds.x0 / t, bounds.x1 / t);
    let (ty0, ty1) = (bounds.y0 / t, bounds.y1 / t);
    // Per tile column of the current tile row: class and pixel x range.
    let mut columns: Vec<(Tile, u32, u32)> = Vec::with_capacity((tx1 - tx0 + 1) as usize);
    for ty in ty0..=ty1 {
        let ry0 = (ty * t).max(bounds.y0);
        let ry1 = (ty * t + t - 1).min(bounds.y1);
        columns.clear();
        for tx in tx0..=tx1 {
            let cx0 = (tx * t).max(bounds.x0);
            let cx1 = (tx * t + t - 1).min(bounds.x1);
            columns.push((classify(edges, pattern, [cx0, ry0, cx1, ry1]), cx0, cx1));
        }
        if columns.iter().all(|c| c.0 == Tile::Outside) {
            continue;
        }
        let mut qy = ry0 & !1;
        while qy <= ry1 {
            for &(class, cx0, cx1) in &columns {
                if class == Tile::Outside {
                    continue;
                }
                let mut qx = cx0 & !1;
                while qx <= cx1 {
                    let mut q = QuadCoverage {
                        x: qx,
                        y: qy,
                        masks: [0; 4],
                    };
                    for (i, m) in q.masks.iter_mut().enumerate() {
                        let (px, py) = (qx + QUAD_OFFSETS[i].0, qy + QUAD_OFFSETS[i].1);
                        if (cx0..=cx1).contains(&px) && (ry0..=ry1).contains(&py) {
                            *m = match class {
                                Tile::Inside => full,
                                _ => offsets.mask(edges, bits, px, py, full),
                            };
                        }
                    }
                    if q.masks != [0; 4] {
                        emit(q);
                    }
                    qx += 2;
                }
            }
            qy += 2;
        }
    }
}

/// The brute-force reference for [`rasterize`]: every sample of every pixel
/// of `region` (typically the whole framebuffer ∩ scissor, not just the
/// primitive's bounds) tested against every edge; same output order.
pub fn rasterize_reference(
    edges: &[EdgeFunction],
    region: PixelBounds,
    pattern: &SamplePattern,
    mut emit: impl FnMut(QuadCoverage),
) {
    let n = pattern.count() as usize;
    let mut qy = region.y0 & !1;
    while qy <= region.y1 {
        let mut qx = region.x0 & !1;
        while qx <= region.x1 {
            let mut q = QuadCoverage {
                x: qx,
                y: qy,
                masks: [0; 4],
            };
            for (i, m) in q.masks.iter_mut().enumerate() {
                let (px, py) = (qx + QUAD_OFFSETS[i].0, qy + QUAD_OFFSETS[i].1);
                if !region.contains(px, py) {
                    continue;
                }
                for s in 0..n {
                    let [x, y] = pattern.sample_point(px, py, s);
                    if edges.iter().all(|e| e.covers(x, y)) {
                        *m |= 1 << s;
                    }
                }
            }
            if q.masks != [0; 4] {
                emit(q);
            }
            qx += 2;
        }
        qy += 2;
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::raster::setup::setup_triangle;
    use crate::raster::{RasterState, SubpixelBits};

    fn collect(f: impl FnOnce(&mut dyn FnMut(QuadCoverage))) -> Vec<QuadCoverage> {
        let mut v = Vec::new();
        f(&mut |q| v.push(q));
        v
    }

    #[test]
    fn a_quad_reports_its_pixels_lanes_and_samples() {
        let q = QuadCoverage {
            x: 4,
            y: 6,
            masks: [0b1111, 0, 0b0101, 0],
        };
        assert_eq!(q.pixel(3), (5, 7));
        assert_eq!(q.lanes(), 0b0101);
        assert_eq!(q.covered_samples(), 6);
        assert!(TileSize::new(3).is_none() && TileSize::new(128).is_none());
        assert_eq!(TileSize::new(8).unwrap().get(), 8);
    }

    #[test]
    fn tiles_change_nothing_but_speed() {
        for samples in [1, 2, 4, 8, 16] {
            let st = RasterState::new(37, 29, samples, SubpixelBits::LAVAPIPE).unwrap();
            let region = st.region().unwrap();
            for xy in [
                [[1.3, 0.7], [35.9, 3.1], [12.2, 28.4]],
                [[20.0, -5.0], [-3.0, 40.0], [50.0, 33.3]],
                [[5.5, 5.5], [6.5, 5.5], [5.5, 6.5]],
            ] {
                let t = setup_triangle(xy, &st).unwrap();
                let reference = collect(|e| rasterize_reference(&t.edges, region, st.pattern(), e));
                assert!(!reference.is_empty());
                for size in [2, 4, 8, 16, 32, 64] {
                    let tile = TileSize::new(size).unwrap();
                    let got = collect(|e| rasterize(&t.edges, t.bounds, st.pattern(), tile, e));
                    assert_eq!(got, reference, "{samples} samples, tile {size}, {xy:?}");
                }
            }
        }
    }

    #[test]
    fn four_samples_are_tested_at_their_own_positions() {
        // The edge x = 2.5 (left edge of a rectangle of two triangles)
        // through pixel 2: its samples at x offsets 0.375 and 0.125 lie left
        // of it, 0.875 and 0.625 right.
        let st = RasterState::new(8, 8, 4, SubpixelBits::LAVAPIPE).unwrap();
        let mut masks = [0u16; 64];
        for xy in [
            [[2.5, 0.0], [2.5, 8.0], [8.0, 0.0]],
            [[8.0, 0.0], [2.5, 8.0], [8.0, 8.0]],
        ] {
            let t = setup_triangle(xy, &st).unwrap();
            rasterize(&t.edges, t.bounds, st.pattern(), TileSize::default(), |q| {
                for i in 0..4 {
                    let (x, y) = q.pixel(i);
                    assert_eq!(masks[(y * 8 + x) as usize] & q.masks[i], 0);
                    masks[(y * 8 + x) as usize] |= q.masks[i];
                }
            });
        }
        for y in 0..8 {
            assert_eq!(masks[y * 8 + 1], 0);
            assert_eq!(masks[y * 8 + 2], 0b1010);
            assert_eq!(masks[y * 8 + 3], 0b1111);
        }
    }
}
