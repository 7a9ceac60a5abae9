//! Fragment input interpolation: the value of each varying, of depth and of
//! `1/w` at a pixel centre, a sample or the centroid (WebGPU "Fragment
//! Processing", <https://www.w3.org/TR/webgpu/#fragment-processing>; WGSL
//! `@interpolate(type, sampling)`; Vulkan "Interpolation").
//!
//! Lavapipe's scheme (`lp_state_setup.c`, `lp_bld_interp.c`, `lp_setup_line.c`):
//!
//! - Plane equations `a(x, y) = a0 + dadx * x + dady * y` from the
//!   **unsnapped** window positions, in "plane coordinates": window position
//!   minus the pixel offset (0.5 with one sample, so pixel `(px, py)`'s
//!   centre is `(px, py)`; 0 with several). For a triangle, with `1/area` in
//!   `f32`: `ooa = 1 / (dx01 * dy20 - dy01 * dx20)`, `dadx = da01 * (dy20 *
//!   ooa) - da20 * (dy01 * ooa)`, `dady = da20 * (dx01 * ooa) - da01 * (dx20
//!   * ooa)`, `a0 = a_v0 - (dadx * (x0 - offset) + dady * (y0 - offset))`,
//!   where `dx01 = x0 - x1`, `da20 = a2 - a0` and so on, in setup order.
//! - Evaluation is `fma(dady, y, fma(dadx, x, a0))` (LLVM's `fmuladd` on an
//!   FMA-capable CPU).
//! - `Perspective` varyings are premultiplied by each vertex's `1/w`; the
//!   interpolated value is divided by the interpolated `1/w` (multiplied by
//!   its reciprocal). `Linear` (noperspective) ones are used as is; `Flat`
//!   ones take the provoking vertex's value (vertex 0: WebGPU's provoking
//!   vertex is the first).
//! - Depth is window z interpolated linearly, then clamped to the viewport's
//!   `[min_depth, max_depth]`.
//! - Lines interpolate along their length (`dadx = (a1 - a2) * dx / len²`);
//!   points use the vertex's values everywhere.
//!
//! Sample positions: `Center` is the pixel centre; `Sample` the location of
//! the sample being shaded; `Centroid` (lavapipe's `calc_centroid_offsets`):
//! the centre if every sample of the pixel is covered, else the first
//! covered sample in sample order (Vulkan allows any covered location). A
//! pixel with no covered sample (a helper lane) uses the centre.
//!
//! Decided where lavapipe is silent: a triangle whose *float* area is zero or
//! whose `1/area` is not finite (possible for a sliver that snapping made
//! non-degenerate) gets constant planes (every varying its vertex-0 value);
//! an interpolated `1/w` that is not positive and finite (only outside the
//! primitive, in helper lanes) is replaced by the least vertex `1/w`; depth
//! that comes out NaN is clamped to `min_depth`; when the vertices' `1/w`
//! are far from 1 (outside `[2^-32, 2^32)`, as near the eye) they are all
//! multiplied by one power of two before premultiplying, which leaves
//! perspective-correct values unchanged and keeps them from overflowing.
//! Finite inputs give finite outputs.

use super::multisample::SamplePattern;
use super::viewport::WindowVertex;

pub use super::varying::{Interpolation, Sampling};

/// Vertex `1/w` magnitudes outside `[2^-32, 2^32)` are rescaled first.
const W_LOW: f32 = f32::from_bits((127 - 32) << 23); // 2^-32
const W_HIGH: f32 = f32::from_bits((127 + 32) << 23); // 2^32

/// `a(x, y) = a0 + dadx * x + dady * y`, in plane coordinates.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct PlaneEquation {
    pub a0: f32,
    pub dadx: f32,
    pub dady: f32,
}

impl PlaneEquation {
    /// The constant `value`.
    pub fn constant(value: f32) -> PlaneEquation {
        PlaneEquation {
            a0: value,
            dadx: 0.0,
            dady: 0.0,
        }
    }

    /// The value at `at` (plane coordinates): `fma(dady, y, fma(dadx, x, a0))`.
    pub fn eval(&self, at: [f32; 2]) -> f32 {
        self.dady.mul_add(at[1], self.dadx.mul_add(at[0], self.a0))
    }
}

/// The primitive-dependent part of plane setup.
#[derive(Clone, Copy, Debug, PartialEq)]
enum Shape {
    /// Lavapipe's `init_args`: vertex 0 minus the offset and the edge
    /// deltas times `1/area`.
    Triangle {
        x0c: f32,
        y0c: f32,
        dy20_ooa: f32,
        dy01_ooa: f32,
        dx20_ooa: f32,
        dx01_ooa: f32,
    },
    /// Lavapipe's `lp_line_info`: vertex 0 minus the offset, the deltas
    /// `v0 - v1` and `1/len²`.
    Line {
        x0c: f32,
        y0c: f32,
        dx: f32,
        dy: f32,
        ooa: f32,
    },
    /// Constant planes.
    Constant,
}

/// Plane setup for one primitive: makes [`PlaneEquation`]s from per-vertex
/// values and evaluates them.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Interpolator {
    shape: Shape,
    vertices: usize,
    /// Vertex 1/w times `1 / w_unscale`, a power of two.
    inv_w: [f32; 3],
    w_unscale: f32,
    min_inv_w: f32,
    depth: PlaneEquation,
    w_plane: PlaneEquation,
    depth_range: [f32; 2],
}

impl Interpolator {
    /// Plane setup for a triangle, vertices in setup order (as
    /// [`crate::raster::setup::TriangleSetup::order`] gives them), with the
    /// pattern's pixel offset and the viewport's depth range.
    pub fn triangle(
        v: [WindowVertex; 3],
        pixel_offset: f32,
        depth_range: [f32; 2],
    ) -> Interpolator {
        let dx01 = v[0].x - v[1].x;
        let dy01 = v[0].y - v[1].y;
        let dx20 = v[2].x - v[0].x;
        let dy20 = v[2].y - v[0].y;
        let ooa = 1.0 / (dx01 * dy20 - dy01 * dx20);
        let shape = if ooa.is_finite() {
            Shape::Triangle {
                x0c: v[0].x - pixel_offset,
                y0c: v[0].y - pixel_offset,
                dy20_ooa: dy20 * ooa,
                dy01_ooa: dy01 * ooa,
                dx20_ooa: dx20 * ooa,
                dx01_ooa: dx01 * ooa,
            }
        } else {
            Shape::Constant
        };
        Interpolator::with_shape(shape, &v, depth_range)
    }

    /// Plane setup for a line segment from `v[0]` to `v[1]`.
    pub fn line(v: [WindowVertex; 2], pixel_offset: f32, depth_range: [f32; 2]) -> Interpolator {
        let dx = v[0].x - v[1].x;
        let dy = v[0].y - v[1].y;
        let ooa = 1.0 / (dx * dx + dy * dy);
        let shape = if ooa.is_finite() {
            Shape::Line {
                x0c: v[0].x - pixel_offset,
                y0c: v[0].y - pixel_offset,
                dx,
                dy,
                ooa,
            }
        } else {
            Shape::Constant
        };
        Interpolator::with_shape(shape, &v, depth_range)
    }

    /// Plane setup for a point: every value constant.
    pub fn point(v: WindowVertex, depth_range: [f32; 2]) -> Interpolator {
        Interpolator::with_shape(Shape::Constant, &[v], depth_range)
    }

    fn with_shape(shape: Shape, v: &[WindowVertex], depth_range: [f32; 2]) -> Interpolator {
        // Perspective division is unchanged when every 1/w is multiplied by
        // the same power of two; do so when they are far from 1, so that
        // premultiplied values cannot overflow.
        let max = v.iter().map(|x| x.inv_w.abs()).fold(0.0f32, f32::max);
        let w_exponent = if max.is_finite() && max > 0.0 && !(W_LOW..W_HIGH).contains(&max) {
            let unbiased = ((max.to_bits() >> 23) as i32 - 127).max(-126);
            (-unbiased).clamp(-126, 127)
        } else {
            0
        };
        let w_scale = f32::from_bits(((w_exponent + 127) as u32) << 23);
        let mut inv_w = [v[0].inv_w * w_scale; 3];
        for (slot, vert) in inv_w.iter_mut().zip(v) {
            *slot = vert.inv_w * w_scale;
        }
        let mut it = Interpolator {
            shape,
            vertices: v.len(),
            inv_w,
            w_unscale: 1.0 / w_scale,
            min_inv_w: inv_w[..v.len()]
                .iter()
                .cloned()
                .fold(f32::INFINITY, f32::min),
            depth: PlaneEquation::constant(0.0),
            w_plane: PlaneEquation::constant(0.0),
            depth_range,
        };
        let mut z = [v[0].z; 3];
        for (slot, vert) in z.iter_mut().zip(v) {
            *slot = vert.z;
        }
        it.depth = it.linear_plane(z);
        it.w_plane = it.linear_plane(inv_w);
        it
    }

    /// Vertices of the primitive (3, 2 or 1).
    pub fn vertex_count(&self) -> usize {
        self.vertices
    }

    /// The plane of a varying whose per-vertex values are `values` (in setup
    /// order; only the first [`vertex_count`](Self::vertex_count) are read).
    pub fn plane(&self, values: &[f32], interpolation: Interpolation) -> PlaneEquation {
        let mut a = [values[0]; 3];
        for (slot, v) in a.iter_mut().zip(values).take(self.vertices) {
            *slot = *v;
        }
        match interpolation {
            Interpolation::Flat => PlaneEquation::constant(a[0]),
            Interpolation::Linear => self.linear_plane(a),
            Interpolation::Perspective => self.linear_plane([
                a[0] * self.inv_w[0],
                a[1] * self.inv_w[1],
                a[2] * self.inv_w[2],
            ]),
        }
    }

    /// A varying's value at `at` (plane coordinates, see [`eval_point`]).
    pub fn value(&self, plane: &PlaneEquation, interpolation: Interpolation, at: [f32; 2]) -> f32 {
        match interpolation {
            Interpolation::Flat => plane.a0,
            Interpolation::Linear => plane.eval(at),
            Interpolation::Perspective => plane.eval(at) * (1.0 / self.scaled_inv_w_at(at)),
        }
    }

    /// The interpolated `1/w` at `at` (positive).
    pub fn inv_w_at(&self, at: [f32; 2]) -> f32 {
        self.scaled_inv_w_at(at) * self.w_unscale
    }

    /// The interpolated `1/w` in the internal scale: positive and finite.
    fn scaled_inv_w_at(&self, at: [f32; 2]) -> f32 {
        let w = self.w_plane.eval(at);
        if w > 0.0 && (1.0 / w).is_finite() {
            w
        } else {
            self.min_inv_w
        }
    }

    /// Depth at `at`, clamped to the depth range.
    pub fn depth(&self, at: [f32; 2]) -> f32 {
        let [a, b] = self.depth_range;
        self.depth.eval(at).max(a.min(b)).min(a.max(b))
    }

    /// The depth plane (window z, unclamped).
    pub fn depth_plane(&self) -> PlaneEquation {
        self.depth
    }

    /// The barycentric weights of the vertices at `at` (in screen space for
    /// `Linear`, perspective-correct for `Perspective`): the values at `at`
    /// of the varyings that are 1 at one vertex and 0 at the others. Unused
    /// vertices of lines and points get 0.
    pub fn weights(&self, at: [f32; 2], interpolation: Interpolation) -> [f32; 3] {
        let mut w = [0.0; 3];
        for (i, slot) in w.iter_mut().enumerate().take(self.vertices) {
            let mut unit = [0.0; 3];
            unit[i] = 1.0;
            *slot = self.value(&self.plane(&unit, interpolation), interpolation, at);
        }
        w
    }

    fn linear_plane(&self, a: [f32; 3]) -> PlaneEquation {
        match self.shape {
            Shape::Triangle {
                x0c,
                y0c,
                dy20_ooa,
                dy01_ooa,
                dx20_ooa,
                dx01_ooa,
            } => {
                let da01 = a[0] - a[1];
                let da20 = a[2] - a[0];
                let dadx = da01 * dy20_ooa - da20 * dy01_ooa;
                let dady = da20 * dx01_ooa - da01 * dx20_ooa;
                PlaneEquation {
                    a0: a[0] - (dadx * x0c + dady * y0c),
                    dadx,
                    dady,
                }
            }
            Shape::Line {
                x0c,
                y0c,
                dx,
                dy,
                ooa,
            } => {
                let da = a[0] - a[1];
                let dadx = da * dx * ooa;
                let dady = da * dy * ooa;
                PlaneEquation {
                    a0: a[0] - (dadx * x0c + dady * y0c),
                    dadx,
                    dady,
                }
            }
            Shape::Constant => PlaneEquation::constant(a[0]),
        }
    }
}

/// Where to evaluate planes for pixel `(px, py)`, in plane coordinates (the
/// window position minus the pattern's pixel offset). `sample` is the sample
/// being shaded (for `Sampling::Sample`), `mask` the pixel's coverage (for
/// `Sampling::Centroid`).
pub fn eval_point(
    pattern: &SamplePattern,
    px: u32,
    py: u32,
    sampling: Sampling,
    sample: usize,
    mask: u16,
) -> [f32; 2] {
    let (x, y) = (px as f32, py as f32);
    let at_sample = |s: usize| {
        let l = pattern.location(s);
        let o = pattern.pixel_offset();
        [x + l[0] - o, y + l[1] - o]
    };
    let centre = if pattern.count() == 1 {
        [x, y]
    } else {
        [x + 0.5, y + 0.5]
    };
    match sampling {
        Sampling::Center => centre,
        Sampling::Sample => at_sample(sample),
        Sampling::Centroid => {
            if mask == 0 || mask & pattern.full_mask() == pattern.full_mask() {
                centre
            } else {
                at_sample(mask.trailing_zeros() as usize)
            }
        }
    }
}

/// The `position` builtin's x and y for pixel `(px, py)`: its centre, or
/// with per-sample shading (`sample` is `Some`) that sample's location.
pub fn frag_coord(pattern: &SamplePattern, px: u32, py: u32, sample: Option<usize>) -> [f32; 2] {
    let l = sample.map_or([0.5, 0.5], |s| pattern.location(s));
    [px as f32 + l[0], py as f32 + l[1]]
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::raster::SubpixelBits;

    fn wv(x: f32, y: f32, z: f32, inv_w: f32) -> WindowVertex {
        WindowVertex { x, y, z, inv_w }
    }

    #[test]
    fn linear_planes_match_hand_computed_values() {
        // Centres (0,0)..: a = x + 2y in plane coordinates.
        let it = Interpolator::triangle(
            [
                wv(0.5, 0.5, 0.0, 1.0),
                wv(4.5, 0.5, 0.5, 1.0),
                wv(0.5, 4.5, 1.0, 1.0),
            ],
            0.5,
            [0.0, 1.0],
        );
        let p = it.plane(&[0.0, 4.0, 8.0], Interpolation::Linear);
        assert_eq!(
            p,
            PlaneEquation {
                a0: 0.0,
                dadx: 1.0,
                dady: 2.0
            }
        );
        assert_eq!(it.value(&p, Interpolation::Linear, [1.0, 1.0]), 3.0);
        assert_eq!(it.depth([2.0, 0.0]), 0.25);
        assert_eq!(it.depth([0.0, 3.0]), 0.75);
        // Clamped outside the triangle.
        assert_eq!(it.depth([0.0, 9.0]), 1.0);
        assert_eq!(it.depth([-9.0, 0.0]), 0.0);
        let w = it.weights([1.0, 1.0], Interpolation::Linear);
        assert_eq!(w, [0.5, 0.25, 0.25]);
        // Flat: the provoking vertex.
        let f = it.plane(&[7.0, 8.0, 9.0], Interpolation::Flat);
        assert_eq!(it.value(&f, Interpolation::Flat, [3.0, 0.0]), 7.0);
    }

    #[test]
    fn perspective_varyings_divide_by_interpolated_inverse_w() {
        // Vertex 1 is twice as far (w = 2): halfway along the 0-1 edge on
        // screen is a third of the way in clip space.
        let it = Interpolator::triangle(
            [
                wv(0.0, 0.0, 0.0, 1.0),
                wv(4.0, 0.0, 0.0, 0.5),
                wv(0.0, 4.0, 0.0, 1.0),
            ],
            0.0,
            [0.0, 1.0],
        );
        let p = it.plane(&[0.0, 3.0, 0.0], Interpolation::Perspective);
        let v = it.value(&p, Interpolation::Perspective, [2.0, 0.0]);
        assert!((v - 1.0).abs() < 1e-6, "{v}");
        let l = it.plane(&[0.0, 3.0, 0.0], Interpolation::Linear);
        assert_eq!(it.value(&l, Interpolation::Linear, [2.0, 0.0]), 1.5);
        assert!((it.inv_w_at([2.0, 0.0]) - 0.75).abs() < 1e-7);
        let w = it.weights([2.0, 0.0], Interpolation::Perspective);
        assert!(
            (w[0] - 2.0 / 3.0).abs() < 1e-6 && (w[1] - 1.0 / 3.0).abs() < 1e-6 && w[2].abs() < 1e-6
        );
    }

    #[test]
    fn degenerate_float_area_gives_constant_planes() {
        let it = Interpolator::triangle(
            [
                wv(1.0, 1.0, 0.5, 1.0),
                wv(2.0, 2.0, 0.5, 1.0),
                wv(3.0, 3.0, 0.5, 1.0),
            ],
            0.5,
            [0.0, 1.0],
        );
        let p = it.plane(&[1.0, 2.0, 3.0], Interpolation::Perspective);
        assert_eq!(it.value(&p, Interpolation::Perspective, [100.0, -5.0]), 1.0);
        assert_eq!(it.depth([3.0, 3.0]), 0.5);
    }

    #[test]
    fn lines_interpolate_along_their_length_and_points_not_at_all() {
        let it = Interpolator::line(
            [wv(0.5, 0.5, 0.0, 1.0), wv(8.5, 0.5, 1.0, 1.0)],
            0.5,
            [0.0, 1.0],
        );
        let p = it.plane(&[0.0, 8.0], Interpolation::Linear);
        assert_eq!(it.value(&p, Interpolation::Linear, [3.0, 0.0]), 3.0);
        assert_eq!(it.value(&p, Interpolation::Linear, [3.0, 7.0]), 3.0);
        assert_eq!(it.depth([4.0, 0.0]), 0.5);
        assert_eq!(
            it.weights([2.0, 0.0], Interpolation::Linear),
            [0.75, 0.25, 0.0]
        );
        let pt = Interpolator::point(wv(3.0, 3.0, 0.25, 0.5), [0.0, 1.0]);
        let p = pt.plane(&[6.0], Interpolation::Perspective);
        assert_eq!(pt.value(&p, Interpolation::Perspective, [1.0, 2.0]), 6.0);
        assert_eq!(pt.depth([9.0, 9.0]), 0.25);
    }

    #[test]
    fn centroid_is_the_centre_when_fully_covered_else_the_first_covered_sample() {
        let p4 = SamplePattern::standard(4, SubpixelBits::LAVAPIPE).unwrap();
        assert_eq!(
            eval_point(&p4, 3, 5, Sampling::Center, 0, 0b0001),
            [3.5, 5.5]
        );
        assert_eq!(
            eval_point(&p4, 3, 5, Sampling::Centroid, 0, 0b1111),
            [3.5, 5.5]
        );
        assert_eq!(
            eval_point(&p4, 3, 5, Sampling::Centroid, 0, 0b1010),
            [3.875, 5.375]
        );
        assert_eq!(
            eval_point(&p4, 3, 5, Sampling::Centroid, 0, 0b1000),
            [3.625, 5.875]
        );
        assert_eq!(eval_point(&p4, 3, 5, Sampling::Centroid, 0, 0), [3.5, 5.5]);
        assert_eq!(
            eval_point(&p4, 3, 5, Sampling::Sample, 2, 0b1111),
            [3.125, 5.625]
        );
        assert_eq!(frag_coord(&p4, 3, 5, Some(2)), [3.125, 5.625]);
        assert_eq!(frag_coord(&p4, 3, 5, None), [3.5, 5.5]);
        let p1 = SamplePattern::standard(1, SubpixelBits::LAVAPIPE).unwrap();
        for s in [Sampling::Center, Sampling::Centroid, Sampling::Sample] {
            assert_eq!(eval_point(&p1, 3, 5, s, 0, 1), [3.0, 5.0]);
        }
        assert_eq!(frag_coord(&p1, 3, 5, None), [3.5, 5.5]);
    }
}
