//! Primitive clipping: cuts primitives to the view volume in homogeneous clip
//! space, before perspective division (WebGPU "Primitive Clipping",
//! <https://www.w3.org/TR/webgpu/#primitive-clipping>; Vulkan "Primitive
//! Clipping").
//!
//! The view volume is `-w <= x <= w`, `-w <= y <= w` and, unless depth
//! clipping is off (`unclippedDepth`), `0 <= z <= w`. There is no guard band
//! for triangles: like lavapipe (Mesa's `draw_pipe_clip.c`), every triangle
//! that crosses a plane is clipped, so window coordinates always lie in the
//! viewport. The arithmetic is lavapipe's, step for step, so clipped vertices
//! come out bit-identical:
//!
//! - Outcode bit `i` is set when `dot(position, FRUSTUM_PLANES[i]) < 0`, the
//!   planes in lavapipe's order (right, left, top, bottom, near, far). All
//!   outcodes zero: the triangle passes unchanged ([`ClipOutcome::Unclipped`]).
//!   Their AND non-zero: dropped.
//! - Otherwise Sutherland–Hodgman over the planes set in the OR, lowest bit
//!   first, each pass walking the polygon from vertex 0 (`inlist[n] =
//!   inlist[0]`). Distances are `f32` dot products. An edge crossing the
//!   plane gets a new vertex `base + t * (other - base)`, per component in
//!   `f32`, where `base` is the endpoint with the smaller `|distance|` (the
//!   inside one on a tie) and `t = d_base / (d_base - d_other)`: the same bits
//!   whichever way round the edge is walked, so meshes stay watertight.
//! - The polygon (at most 9 vertices in exact arithmetic; rounding can make
//!   it slightly non-convex, so the hard limits are lavapipe's: 29 listed, 30
//!   new, beyond which the triangle is dropped as lavapipe drops it) is
//!   fanned as `(v0, v[i-1], v[i])`, v0 staying the provoking vertex.
//! - Each output vertex records whether it is an input vertex
//!   ([`VertexOrigin::Original`]: its window position takes the fused path)
//!   or a new one ([`VertexOrigin::Clipped`]: the unfused path), see
//!   [`crate::raster::viewport`].
//!
//! Varyings are interpolated with the position's `t` (perspective ones), with
//! a screen-space `t` (`noperspective`, lavapipe's `t_nopersp`, computed from
//! the first of x, y whose clip coordinates differ; we clamp it to `[0, 1]`
//! and fall back to the clip-space `t` where it is not finite), or not at all
//! (flat ones: every output vertex gets the provoking vertex's values, where
//! lavapipe copies them into polygon vertex 0 only; the same values reach the
//! fragments).
//!
//! Where lavapipe has no defined behaviour we decided:
//!
//! - A primitive with a NaN or infinite position component is dropped
//!   ([`ClipRejection::NonFinite`]).
//! - Positions are first multiplied by a common power of two when their
//!   largest magnitude is `>= 2^100` or `< 2^-60` (bringing it to `[1, 2)`),
//!   so no distance or interpolation overflows: finite inputs never produce
//!   NaN. Scaling by a power of two changes neither the outcodes nor the
//!   perspective division nor any clipping step (bar components over 2^126
//!   times smaller than the largest, which lose bits), so where lavapipe's
//!   own arithmetic stays finite it is invisible. [`Clipper::scale_exponent`]
//!   says which power was applied.
//! - Vertices behind the eye (`w <= 0`) are handled by the planes
//!   themselves: `-w <= x <= w` implies `w >= 0`. What is left with `w == 0`
//!   is the eye point (`x = y = 0`), whose fan triangles project to lines:
//!   it has no window position and [`crate::raster::prepare_triangles`]
//!   drops them.
//!
//! Lines follow lavapipe's guard-band path (`clip_line_guard_xy`): not
//! clipped in x and y (setup culls them by their bounding box), clipped
//! against the near and far planes with `do_clip_line`'s parametric
//! clipping. Points are dropped if outside the near or far plane or
//! behind the eye, otherwise kept whole ([`clip_point`]).
//!
//! **User clip planes** (`@builtin(clip_distances)`, up to
//! [`MAX_CLIP_DISTANCES`]): the last [`ClipOptions::clip_distances`]
//! varyings of each vertex are its clip distances, planes `6 + i` after the
//! view volume's, inside where the distance is `>= 0`. As in lavapipe
//! (`draw_pipe_clip.c`'s `getclipdist`), the distance is the vertex's value
//! itself, a new vertex's is interpolated with the position's `t` like any
//! varying, the outcode bit is set for a negative or non-finite distance,
//! and a non-finite distance met while clipping drops the primitive (so
//! does one in a line's planes); a point is dropped when any of its
//! distances is negative or not finite.

use super::varying::Interpolation;

/// The clip planes as `(a, b, c, d)` with inside meaning
/// `a*x + b*y + c*z + d*w >= 0`, in outcode bit order.
pub const FRUSTUM_PLANES: [[f32; 4]; 6] = [
    [-1.0, 0.0, 0.0, 1.0],
    [1.0, 0.0, 0.0, 1.0],
    [0.0, -1.0, 0.0, 1.0],
    [0.0, 1.0, 0.0, 1.0],
    [0.0, 0.0, 1.0, 0.0],
    [0.0, 0.0, -1.0, 1.0],
];

/// Outcode bits of the x and y planes.
pub const XY_PLANES: u8 = 0b00_1111;

/// Outcode bits of the near and far planes.
pub const Z_PLANES: u8 = 0b11_0000;

/// The first user clip plane's outcode bit (clip distance `i` is plane
/// `USER_PLANES + i`).
pub const USER_PLANES: usize = 6;

/// The most clip distances a vertex may have (WebGPU's
/// `@builtin(clip_distances)`: an `array<f32, N>` with `N <= 8`).
pub const MAX_CLIP_DISTANCES: usize = 8;

/// Whether a clip distance puts its vertex outside its plane: negative, or
/// not finite (NaN or infinite), as lavapipe's clip test.
fn outside_user_plane(d: f32) -> bool {
    !(d.is_finite() && d >= 0.0)
}

/// Whether a point with these clip distances is dropped.
pub fn clips_point(clip_distances: &[f32]) -> bool {
    clip_distances.iter().any(|&d| outside_user_plane(d))
}

/// The most vertices a clipped polygon may have (lavapipe's
/// `MAX_CLIPPED_VERTICES`).
pub const MAX_POLYGON_VERTICES: usize = 29;

/// The most new vertices one triangle may create (lavapipe's temporary
/// vertex store).
const MAX_NEW_VERTICES: usize = 30;

/// Below this largest magnitude, or at and above the next, positions are
/// rescaled by a power of two first.
const SCALE_LOW: f32 = f32::from_bits((127 - 60) << 23); // 2^-60
const SCALE_HIGH: f32 = f32::from_bits((127 + 100) << 23); // 2^100

/// Signed distance of `position` to clip plane `plane`, as lavapipe's
/// `dot4` computes it (`f32`, left to right).
pub fn plane_distance(position: [f32; 4], plane: usize) -> f32 {
    let p = FRUSTUM_PLANES[plane];
    position[0] * p[0] + position[1] * p[1] + position[2] * p[2] + position[3] * p[3]
}

/// The outcode of `position`: bit `i` set when it is outside plane `i`. The
/// near and far bits are only computed when `depth_clip` is on.
pub fn outcode(position: [f32; 4], depth_clip: bool) -> u8 {
    let planes = if depth_clip { 6 } else { 4 };
    (0..planes).fold(0, |code, i| {
        if plane_distance(position, i) < 0.0 {
            code | 1 << i
        } else {
            code
        }
    })
}

/// Whether a point primitive at `position` is drawn: lavapipe's
/// `clip_point_guard_xy`. Points outside x or y are kept (setup culls them
/// by their bounding box) unless behind the eye; points outside the near or
/// far plane are dropped, as are non-finite ones.
pub fn clip_point(position: [f32; 4], depth_clip: bool) -> bool {
    if position.iter().any(|c| !c.is_finite()) {
        return false;
    }
    let code = outcode(position, depth_clip);
    code == 0 || (code & Z_PLANES == 0 && position[3] > 0.0)
}

/// Where an output vertex came from.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub enum VertexOrigin {
    /// Input vertex `i` (0, 1 or 2), unchanged: its window position is
    /// computed on the fused path.
    Original(u8),
    /// Made by the clipper: its window position is computed unfused.
    Clipped,
}

/// An input vertex: its clip-space position and its varyings (one `f32` per
/// scalar component, the same count for every vertex of a primitive).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct ClipVertex<'a> {
    pub position: [f32; 4],
    pub varyings: &'a [f32],
}

/// How to clip.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct ClipOptions<'a> {
    /// Clip against `0 <= z <= w` (WebGPU: unless `unclippedDepth`).
    pub depth_clip: bool,
    /// The interpolation of each varying component; components past the end
    /// are [`Interpolation::Perspective`].
    pub interpolation: &'a [Interpolation],
    /// How many of each vertex's varyings, at the end, are its clip
    /// distances (at most [`MAX_CLIP_DISTANCES`]).
    pub clip_distances: usize,
}

impl Default for ClipOptions<'_> {
    fn default() -> Self {
        ClipOptions {
            depth_clip: true,
            interpolation: &[],
            clip_distances: 0,
        }
    }
}

/// What clipping did to a primitive.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum ClipOutcome {
    /// Inside the view volume: the output is the input vertices.
    Unclipped,
    /// Cut by at least one plane; some output vertices are new.
    Clipped,
    /// Nothing is left to draw.
    Rejected(ClipRejection),
}

/// Why a primitive was dropped by clipping.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum ClipRejection {
    /// A position component is NaN or infinite, or a clip distance met
    /// while clipping is.
    NonFinite,
    /// Every vertex is outside one plane (trivial reject), or a line or point
    /// is entirely behind the eye.
    Outside,
    /// Clipping left fewer than 3 vertices (2 for a line segment of
    /// positive length).
    ClippedAway,
    /// The polygon exceeded lavapipe's vertex limits (pathological rounding).
    TooManyVertices,
}

/// Clips primitives, one at a time, and holds the last result: a polygon
/// (or line segment) of vertices with positions, varyings and origins.
/// Reusing one `Clipper` reuses its storage.
#[derive(Clone, Debug, Default)]
pub struct Clipper {
    num_varyings: usize,
    scale_exponent: i32,
    positions: Vec<[f32; 4]>,
    varyings: Vec<f32>,
    origins: Vec<VertexOrigin>,
    polygon: Vec<usize>,
    scratch: Vec<usize>,
}

impl Clipper {
    /// An empty clipper.
    pub fn new() -> Clipper {
        Clipper::default()
    }

    /// Clips a triangle. Afterwards [`len`](Self::len) vertices describe the
    /// polygon (none if rejected) and [`fan`](Self::fan) its triangles.
    pub fn clip_triangle(
        &mut self,
        triangle: [ClipVertex<'_>; 3],
        options: &ClipOptions<'_>,
    ) -> ClipOutcome {
        if let Some(rejected) = self.start(&triangle, options) {
            return rejected;
        }
        let codes = [0, 1, 2].map(|i| self.code(i, options));
        let or = codes[0] | codes[1] | codes[2];
        let and = codes[0] & codes[1] & codes[2];
        if and != 0 {
            return ClipOutcome::Rejected(ClipRejection::Outside);
        }
        self.polygon.extend_from_slice(&[0, 1, 2]);
        if or == 0 {
            self.copy_flat(options);
            return ClipOutcome::Unclipped;
        }
        match self.sutherland_hodgman(or, options) {
            Ok(()) if self.polygon.len() >= 3 => {
                self.copy_flat(options);
                ClipOutcome::Clipped
            }
            Ok(()) => {
                self.polygon.clear();
                ClipOutcome::Rejected(ClipRejection::ClippedAway)
            }
            Err(r) => {
                self.polygon.clear();
                ClipOutcome::Rejected(r)
            }
        }
    }

    /// Clips a line segment (lavapipe's guard-band path: near and far planes
    /// only). Afterwards [`len`](Self::len) is 2, or 0 if rejected.
    pub fn clip_line(
        &mut self,
        line: [ClipVertex<'_>; 2],
        options: &ClipOptions<'_>,
    ) -> ClipOutcome {
        if let Some(rejected) = self.start(&line, options) {
            return rejected;
        }
        let (c0, c1) = (self.code(0, options), self.code(1, options));
        let or = c0 | c1;
        // The planes lines are clipped against: near, far and the user's.
        let clipped = or & !u16::from(XY_PLANES);
        if clipped == 0 {
            // Inside, or outside in x/y only: drawn whole unless entirely
            // behind the eye.
            if or != 0 && self.positions[0][3] <= 0.0 && self.positions[1][3] <= 0.0 {
                return ClipOutcome::Rejected(ClipRejection::Outside);
            }
            self.polygon.extend_from_slice(&[0, 1]);
            self.copy_flat(options);
            return ClipOutcome::Unclipped;
        }
        if c0 & c1 != 0 {
            return ClipOutcome::Rejected(ClipRejection::Outside);
        }
        let (mut t0, mut t1) = (0.0f32, 0.0f32);
        let mut mask = clipped;
        while mask != 0 {
            let plane = mask.trailing_zeros() as usize;
            mask &= mask - 1;
            let dp0 = self.distance(0, plane, options);
            let dp1 = self.distance(1, plane, options);
            if !dp0.is_finite() || !dp1.is_finite() {
                return ClipOutcome::Rejected(ClipRejection::NonFinite);
            }
            if dp1 < 0.0 {
                t1 = t1.max(dp1 / (dp1 - dp0));
            }
            if dp0 < 0.0 {
                t0 = t0.max(dp0 / (dp0 - dp1));
            }
            if t0 + t1 >= 1.0 {
                return ClipOutcome::Rejected(ClipRejection::ClippedAway);
            }
        }
        // As lavapipe: a vertex with any outcode bit is recomputed (and so
        // takes the unfused window path), even when its t is 0.
        let a = if c0 != 0 {
            self.interpolate(t0, 0, 1, options)
        } else {
            0
        };
        let b = if c1 != 0 {
            self.interpolate(t1, 1, 0, options)
        } else {
            1
        };
        self.polygon.extend_from_slice(&[a, b]);
        self.copy_flat(options);
        ClipOutcome::Clipped
    }

    /// Number of vertices of the result.
    pub fn len(&self) -> usize {
        self.polygon.len()
    }

    /// Whether the result is empty (the primitive was rejected).
    pub fn is_empty(&self) -> bool {
        self.polygon.is_empty()
    }

    /// Clip-space position of result vertex `i`: the input position times
    /// `2^scale_exponent()` for original vertices.
    pub fn position(&self, i: usize) -> [f32; 4] {
        self.positions[self.polygon[i]]
    }

    /// Varyings of result vertex `i`.
    pub fn varyings(&self, i: usize) -> &[f32] {
        let v = self.polygon[i] * self.num_varyings;
        &self.varyings[v..v + self.num_varyings]
    }

    /// Where result vertex `i` came from.
    pub fn origin(&self, i: usize) -> VertexOrigin {
        self.origins[self.polygon[i]]
    }

    /// The power of two the positions were multiplied by (0 for magnitudes
    /// in `[2^-60, 2^100)`).
    pub fn scale_exponent(&self) -> i32 {
        self.scale_exponent
    }

    /// The polygon's triangles as indices of result vertices, fanned from
    /// vertex 0: `(0, i - 1, i)` for `i` in `2..len`.
    pub fn fan(&self) -> impl Iterator<Item = [usize; 3]> + '_ {
        (2..self.len().max(2)).map(|i| [0, i - 1, i])
    }

    /// Store vertex `vert`'s outcode: the view volume's planes
    /// ([`outcode`]), then bit `USER_PLANES + i` where clip distance `i`
    /// is negative or not finite.
    fn code(&self, vert: usize, options: &ClipOptions<'_>) -> u16 {
        let frustum = u16::from(outcode(self.positions[vert], options.depth_clip));
        self.clip_distances(vert, options)
            .iter()
            .enumerate()
            .filter(|(_, &d)| outside_user_plane(d))
            .fold(frustum, |code, (i, _)| code | 1 << (USER_PLANES + i))
    }

    /// Store vertex `vert`'s clip distances: its last varyings.
    fn clip_distances(&self, vert: usize, options: &ClipOptions<'_>) -> &[f32] {
        let nv = self.num_varyings;
        &self.varyings[vert * nv + nv - options.clip_distances..(vert + 1) * nv]
    }

    /// Store vertex `vert`'s signed distance to `plane`: a view-volume
    /// plane's [`plane_distance`], or a user plane's clip distance.
    fn distance(&self, vert: usize, plane: usize, options: &ClipOptions<'_>) -> f32 {
        if plane < USER_PLANES {
            plane_distance(self.positions[vert], plane)
        } else {
            self.clip_distances(vert, options)[plane - USER_PLANES]
        }
    }

    /// Resets the store and copies the inputs in, scaled; `Some` if they are
    /// not finite.
    fn start(
        &mut self,
        input: &[ClipVertex<'_>],
        options: &ClipOptions<'_>,
    ) -> Option<ClipOutcome> {
        let nv = input[0].varyings.len();
        assert!(
            input.iter().all(|v| v.varyings.len() == nv),
            "every vertex of a primitive must have the same number of varyings"
        );
        assert!(
            options.clip_distances <= nv.min(MAX_CLIP_DISTANCES),
            "the clip distances are among the varyings, at most 8 of them"
        );
        self.num_varyings = nv;
        self.positions.clear();
        self.varyings.clear();
        self.origins.clear();
        self.polygon.clear();
        self.scale_exponent = 0;
        if input
            .iter()
            .any(|v| v.position.iter().any(|c| !c.is_finite()))
        {
            return Some(ClipOutcome::Rejected(ClipRejection::NonFinite));
        }
        let max = input
            .iter()
            .flat_map(|v| v.position)
            .fold(0.0f32, |m, c| m.max(c.abs()));
        if max != 0.0 && !(SCALE_LOW..SCALE_HIGH).contains(&max) {
            self.scale_exponent = -exponent(max);
        }
        for (i, v) in input.iter().enumerate() {
            let p = v.position.map(|c| scale_by_pow2(c, self.scale_exponent));
            self.positions.push(p);
            self.varyings.extend_from_slice(v.varyings);
            self.origins.push(VertexOrigin::Original(i as u8));
        }
        None
    }

    /// Sutherland–Hodgman over the planes in `mask`, lowest bit first, on
    /// `self.polygon`. A non-finite distance (a user plane's) drops the
    /// primitive, as lavapipe's `do_clip_tri` does.
    fn sutherland_hodgman(
        &mut self,
        mut mask: u16,
        options: &ClipOptions<'_>,
    ) -> Result<(), ClipRejection> {
        let mut new_vertices = 0;
        while mask != 0 && self.polygon.len() >= 3 {
            let plane = mask.trailing_zeros() as usize;
            mask &= mask - 1;
            let n = self.polygon.len();
            if n >= MAX_POLYGON_VERTICES {
                return Err(ClipRejection::TooManyVertices);
            }
            let mut out = std::mem::take(&mut self.scratch);
            out.clear();
            let mut prev = self.polygon[0];
            let mut dp_prev = self.distance(prev, plane, options);
            if !dp_prev.is_finite() {
                return Err(ClipRejection::NonFinite);
            }
            for i in 1..=n {
                let vert = self.polygon[i % n];
                let dp = self.distance(vert, plane, options);
                if !dp.is_finite() {
                    return Err(ClipRejection::NonFinite);
                }
                let crosses = if dp_prev >= 0.0 {
                    if out.len() >= MAX_POLYGON_VERTICES {
                        return Err(ClipRejection::TooManyVertices);
                    }
                    out.push(prev);
                    dp < 0.0
                } else {
                    dp >= 0.0
                };
                if crosses {
                    new_vertices += 1;
                    if new_vertices > MAX_NEW_VERTICES || out.len() >= MAX_POLYGON_VERTICES {
                        return Err(ClipRejection::TooManyVertices);
                    }
                    // dp != dp_prev: their signs differ.
                    let denom = dp - dp_prev;
                    let new = if dp < 0.0 {
                        // Going out.
                        if -dp < dp_prev {
                            self.interpolate(dp / denom, vert, prev, options)
                        } else {
                            self.interpolate(-dp_prev / denom, prev, vert, options)
                        }
                    } else if -dp_prev < dp {
                        // Coming in.
                        self.interpolate(-dp_prev / denom, prev, vert, options)
                    } else {
                        self.interpolate(dp / denom, vert, prev, options)
                    };
                    out.push(new);
                }
                prev = vert;
                dp_prev = dp;
            }
            self.scratch = std::mem::replace(&mut self.polygon, out);
        }
        Ok(())
    }

    /// Adds the vertex `base + t * (other - base)` (store indices) and
    /// returns its store index.
    fn interpolate(
        &mut self,
        t: f32,
        base: usize,
        other: usize,
        options: &ClipOptions<'_>,
    ) -> usize {
        let b = self.positions[base];
        let o = self.positions[other];
        let p = [0, 1, 2, 3].map(|k| b[k] + t * (o[k] - b[k]));
        let t_linear = screen_space_t(b, o, p, t);
        let nv = self.num_varyings;
        for j in 0..nv {
            let vb = self.varyings[base * nv + j];
            let vo = self.varyings[other * nv + j];
            let v = match options
                .interpolation
                .get(j)
                .copied()
                .unwrap_or(Interpolation::Perspective)
            {
                Interpolation::Perspective => vb + t * (vo - vb),
                Interpolation::Linear => vb + t_linear * (vo - vb),
                // Overwritten with the provoking vertex's value by copy_flat.
                Interpolation::Flat => vb,
            };
            self.varyings.push(v);
        }
        self.positions.push(p);
        self.origins.push(VertexOrigin::Clipped);
        self.positions.len() - 1
    }

    /// Gives every result vertex the flat varyings of input vertex 0, the
    /// provoking vertex.
    fn copy_flat(&mut self, options: &ClipOptions<'_>) {
        let nv = self.num_varyings;
        for (j, interp) in options.interpolation.iter().enumerate().take(nv) {
            if *interp == Interpolation::Flat {
                let v = self.varyings[j];
                for &i in &self.polygon {
                    self.varyings[i * nv + j] = v;
                }
            }
        }
    }
}

/// Lavapipe's `t_nopersp`: the fraction of the way from `base` to `other` in
/// screen space at which `new` lies, from the first of x, y whose clip
/// coordinates differ; clamped to `[0, 1]`, `t` where not finite.
fn screen_space_t(base: [f32; 4], other: [f32; 4], new: [f32; 4], t: f32) -> f32 {
    for k in 0..2 {
        if other[k] != base[k] {
            let in_c = other[k] / other[3];
            let out_c = base[k] / base[3];
            let dst_c = new[k] / new[3];
            let tn = (dst_c - out_c) / (in_c - out_c);
            return if tn.is_finite() {
                tn.clamp(0.0, 1.0)
            } else {
                t
            };
        }
    }
    t
}

/// `floor(log2(m))` for finite `m > 0`.
fn exponent(m: f32) -> i32 {
    if m < f32::MIN_POSITIVE {
        exponent(m * 18_446_744_073_709_551_616.0) - 64 // 2^64
    } else {
        ((m.to_bits() >> 23) & 0xff) as i32 - 127
    }
}

/// `v * 2^k`, exact unless the result leaves the normal range.
fn scale_by_pow2(v: f32, k: i32) -> f32 {
    let mut v = v;
    let mut k = k;
    while k != 0 {
        let step = k.clamp(-100, 100);
        v *= f32::from_bits(((step + 127) as u32) << 23);
        k -= step;
    }
    v
}

#[cfg(test)]
mod tests {
    use super::*;

    fn v(p: [f32; 4]) -> ClipVertex<'static> {
        ClipVertex {
            position: p,
            varyings: &[],
        }
    }

    fn inside(p: [f32; 4], tol: f32) -> bool {
        (0..6).all(|i| plane_distance(p, i) >= -tol)
    }

    /// A triangle inside the view volume with one varying `u` and one
    /// clip distance per vertex.
    fn user_clipped(c: &mut Clipper, distances: [f32; 3]) -> ClipOutcome {
        let data = [
            [0.0, distances[0]],
            [1.0, distances[1]],
            [2.0, distances[2]],
        ];
        let p = [
            [-0.5, -0.5, 0.5, 1.0],
            [0.5, -0.5, 0.5, 1.0],
            [0.0, 0.5, 0.5, 1.0],
        ];
        let tri = [0, 1, 2].map(|i| ClipVertex {
            position: p[i],
            varyings: &data[i],
        });
        let options = ClipOptions {
            clip_distances: 1,
            ..ClipOptions::default()
        };
        c.clip_triangle(tri, &options)
    }

    #[test]
    fn clip_distances_cut_triangles_like_a_plane() {
        let mut c = Clipper::new();
        // Vertex 1 outside (-3): the edges from vertices 0 and 2 are cut a
        // quarter of the way to it; a quadrilateral is left.
        assert_eq!(user_clipped(&mut c, [1.0, -3.0, 1.0]), ClipOutcome::Clipped);
        assert_eq!(c.len(), 4);
        let positions: Vec<[f32; 4]> = (0..4).map(|i| c.position(i)).collect();
        assert!(
            positions.contains(&[-0.25, -0.5, 0.5, 1.0]),
            "{positions:?}"
        );
        assert!(
            positions.contains(&[0.125, 0.25, 0.5, 1.0]),
            "{positions:?}"
        );
        for i in 0..4 {
            let [u, d] = c.varyings(i) else { panic!() };
            assert!(*d >= 0.0, "vertex {i}: distance {d}");
            assert!(
                *u == 0.0 || *u == 2.0 || *u == 0.25 || *u == 1.75,
                "vertex {i}: u {u}"
            );
        }
        // Everything inside, on the plane included: unchanged.
        assert_eq!(
            user_clipped(&mut c, [0.0, 2.0, 0.5]),
            ClipOutcome::Unclipped
        );
        // Everything outside: trivially rejected.
        assert_eq!(
            user_clipped(&mut c, [-1.0, -2.0, -0.5]),
            ClipOutcome::Rejected(ClipRejection::Outside)
        );
        assert!(c.is_empty());
    }

    #[test]
    fn a_non_finite_clip_distance_drops_the_primitive() {
        let mut c = Clipper::new();
        for bad in [f32::NAN, f32::INFINITY, f32::NEG_INFINITY] {
            assert_eq!(
                user_clipped(&mut c, [1.0, bad, 1.0]),
                ClipOutcome::Rejected(ClipRejection::NonFinite),
                "{bad}"
            );
            assert!(c.is_empty());
        }
        assert_eq!(
            user_clipped(&mut c, [f32::NAN; 3]),
            ClipOutcome::Rejected(ClipRejection::Outside)
        );
        let data = [[1.0f32], [f32::NAN]];
        let line = [0, 1].map(|i| ClipVertex {
            position: [i as f32 - 0.5, 0.0, 0.5, 1.0],
            varyings: &data[i],
        });
        let options = ClipOptions {
            clip_distances: 1,
            ..ClipOptions::default()
        };
        assert_eq!(
            c.clip_line(line, &options),
            ClipOutcome::Rejected(ClipRejection::NonFinite)
        );
        assert!(clips_point(&[0.5, f32::NAN]));
        assert!(clips_point(&[-0.0001]));
        assert!(!clips_point(&[0.0, 3.0]));
        assert!(!clips_point(&[]));
    }

    #[test]
    fn clip_distances_cut_lines_where_they_cross_zero() {
        let mut c = Clipper::new();
        let data = [[5.0f32, 1.0], [7.0, -3.0]];
        let line = [0, 1].map(|i| ClipVertex {
            position: [i as f32 * 2.0 - 1.0, 0.0, 0.5, 1.0],
            varyings: &data[i],
        });
        let options = ClipOptions {
            clip_distances: 1,
            ..ClipOptions::default()
        };
        assert_eq!(c.clip_line(line, &options), ClipOutcome::Clipped);
        // t = 1 / (1 + 3) from vertex 0.
        assert_eq!(c.position(0), [-1.0, 0.0, 0.5, 1.0]);
        assert_eq!(c.position(1), [-0.5, 0.0, 0.5, 1.0]);
        assert_eq!(c.varyings(1)[0], 5.5);
        let data = [[0.0f32, -1.0], [0.0, -3.0]];
        let line = [0, 1].map(|i| ClipVertex {
            position: [i as f32 * 2.0 - 1.0, 0.0, 0.5, 1.0],
            varyings: &data[i],
        });
        assert_eq!(
            c.clip_line(line, &options),
            ClipOutcome::Rejected(ClipRejection::Outside)
        );
    }

    #[test]
    fn outcode_bits_follow_lavapipes_plane_order() {
        assert_eq!(outcode([2.0, 0.0, 0.5, 1.0], true), 0b000001);
        assert_eq!(outcode([-2.0, 0.0, 0.5, 1.0], true), 0b000010);
        assert_eq!(outcode([0.0, 2.0, 0.5, 1.0], true), 0b000100);
        assert_eq!(outcode([0.0, -2.0, 0.5, 1.0], true), 0b001000);
        assert_eq!(outcode([0.0, 0.0, -0.5, 1.0], true), 0b010000);
        assert_eq!(outcode([0.0, 0.0, 1.5, 1.0], true), 0b100000);
        assert_eq!(outcode([0.0, 0.0, 1.5, 1.0], false), 0);
        // On a plane counts as inside.
        assert_eq!(outcode([1.0, -1.0, 0.0, 1.0], true), 0);
    }

    #[test]
    fn inside_triangles_pass_unchanged_and_outside_ones_are_dropped() {
        let mut c = Clipper::new();
        let tri = [
            v([0.0, 0.0, 0.5, 1.0]),
            v([0.5, 0.0, 0.5, 1.0]),
            v([0.0, 0.5, 0.5, 1.0]),
        ];
        assert_eq!(
            c.clip_triangle(tri, &ClipOptions::default()),
            ClipOutcome::Unclipped
        );
        assert_eq!(c.len(), 3);
        assert_eq!(c.origin(2), VertexOrigin::Original(2));
        assert_eq!(c.fan().collect::<Vec<_>>(), vec![[0, 1, 2]]);
        let right = [
            v([2.0, 0.0, 0.5, 1.0]),
            v([3.0, 0.0, 0.5, 1.0]),
            v([2.0, 0.5, 0.5, 1.0]),
        ];
        assert_eq!(
            c.clip_triangle(right, &ClipOptions::default()),
            ClipOutcome::Rejected(ClipRejection::Outside)
        );
        assert!(c.is_empty());
        assert_eq!(c.fan().count(), 0);
    }

    #[test]
    fn a_crossing_edge_is_cut_from_its_nearer_endpoint() {
        // x = w crosses v0-v1 at its midpoint (a tie: the inside vertex is
        // the base) and v1-v2 likewise.
        let mut c = Clipper::new();
        let tri = [
            v([0.0, 0.0, 0.5, 1.0]),
            v([2.0, 0.0, 0.5, 1.0]),
            v([0.0, 1.0, 0.5, 1.0]),
        ];
        assert_eq!(
            c.clip_triangle(tri, &ClipOptions::default()),
            ClipOutcome::Clipped
        );
        let got: Vec<_> = (0..c.len()).map(|i| (c.position(i), c.origin(i))).collect();
        assert_eq!(
            got,
            vec![
                ([0.0, 0.0, 0.5, 1.0], VertexOrigin::Original(0)),
                ([1.0, 0.0, 0.5, 1.0], VertexOrigin::Clipped),
                ([1.0, 0.5, 0.5, 1.0], VertexOrigin::Clipped),
                ([0.0, 1.0, 0.5, 1.0], VertexOrigin::Original(2)),
            ]
        );
        assert_eq!(c.fan().collect::<Vec<_>>(), vec![[0, 1, 2], [0, 2, 3]]);

        // Unequal distances: the outside endpoint is nearer, so it is the
        // base; walking the edge either way gives the same bits.
        let a = [0.3f32, 0.1, 0.5, 1.0];
        let b = [1.7f32, 0.2, 0.5, 1.1];
        let third = [0.0f32, 0.9, 0.5, 1.0];
        c.clip_triangle([v(a), v(b), v(third)], &ClipOptions::default());
        let forward = c.position(1);
        c.clip_triangle([v(b), v(a), v(third)], &ClipOptions::default());
        let backward = (0..c.len())
            .map(|i| c.position(i))
            .find(|p| p[1] < 0.2 && p[0] > 0.9)
            .unwrap();
        assert_eq!(forward.map(f32::to_bits), backward.map(f32::to_bits));
        let db = plane_distance(b, 0);
        let da = plane_distance(a, 0);
        assert!(-db < da);
        let t = db / (db - da);
        assert_eq!(forward, [0, 1, 2, 3].map(|k| b[k] + t * (a[k] - b[k])));
    }

    #[test]
    fn near_plane_with_w_near_zero_and_negative_leaves_only_the_inside() {
        let mut c = Clipper::new();
        let tris = [
            [
                [0.2, 0.1, 0.5, 1.0],
                [0.3, -0.2, -1e-3, -1e-7],
                [-0.5, 0.4, 0.9, 1.0],
            ],
            [
                [0.2, 0.1, 0.5, 1.0],
                [1e-8, 1e-8, -1e-8, 1e-9],
                [-0.5, 0.4, 0.9, 1.0],
            ],
            [
                [0.0, 0.0, 0.5, 1.0],
                [4.0, 3.0, -2.0, -2.0],
                [-3.0, 1.0, -1.0, -0.5],
            ],
            [
                [0.9, 0.9, 0.1, 1.0],
                [-5.0, 2.0, 1.0, -1e-30],
                [3.0, -4.0, 0.0, 0.0],
            ],
        ];
        for tri in tris {
            let outcome = c.clip_triangle(tri.map(v), &ClipOptions::default());
            assert!(
                matches!(outcome, ClipOutcome::Clipped),
                "{tri:?}: {outcome:?}"
            );
            assert!(c.len() >= 3 && c.len() <= 9);
            // Rounding error is relative to the largest input magnitude.
            let tol = 4e-7 * tri.iter().flatten().fold(0.0f32, |m, x| m.max(x.abs()));
            for i in 0..c.len() {
                let p = c.position(i);
                assert!(p.iter().all(|x| x.is_finite()));
                assert!(p[3] >= -tol, "{tri:?} vertex {p:?} behind the eye");
                assert!(inside(p, tol), "{tri:?}: {p:?} outside");
            }
        }
    }

    #[test]
    fn a_triangle_larger_than_the_frustum_keeps_only_new_vertices() {
        let mut c = Clipper::new();
        // Encloses the view volume's x-y square; z crosses the far plane.
        let tri = [
            v([-3.0, -3.0, -1.0, 1.0]),
            v([3.0, -3.0, 0.5, 1.0]),
            v([0.0, 4.0, 2.0, 1.0]),
        ];
        assert_eq!(
            c.clip_triangle(tri, &ClipOptions::default()),
            ClipOutcome::Clipped
        );
        assert!(c.len() <= 9);
        for i in 0..c.len() {
            assert!(inside(c.position(i), 1e-6));
            assert_eq!(c.origin(i), VertexOrigin::Clipped);
        }
    }

    #[test]
    fn varyings_follow_their_interpolation() {
        let mut c = Clipper::new();
        let kinds = [
            Interpolation::Perspective,
            Interpolation::Linear,
            Interpolation::Flat,
        ];
        let (a0, a1, a2) = ([0.0, 0.0, 7.0], [1.0, 1.0, 8.0], [5.0, 5.0, 9.0]);
        // The far vertex has w = 3: in screen space the x = w crossing lies
        // elsewhere along the edge than in clip space.
        let tri = [
            ClipVertex {
                position: [0.0, 0.0, 0.5, 1.0],
                varyings: &a0,
            },
            ClipVertex {
                position: [6.0, 0.0, 1.5, 3.0],
                varyings: &a1,
            },
            ClipVertex {
                position: [0.0, 0.5, 0.5, 1.0],
                varyings: &a2,
            },
        ];
        let opts = ClipOptions {
            depth_clip: true,
            interpolation: &kinds,
            ..ClipOptions::default()
        };
        assert_eq!(c.clip_triangle(tri, &opts), ClipOutcome::Clipped);
        let cut = c.varyings(1);
        // Clip space: d0 = 1, d1 = -3, t = 0.25 from v0.
        assert_eq!(c.position(1), [1.5, 0.0, 0.75, 1.5]);
        assert_eq!(cut[0], 0.25);
        // Screen space: x/w goes 0 -> 2, the cut is at 1: halfway.
        assert_eq!(cut[1], 0.5);
        // Flat: the provoking vertex's value everywhere.
        for i in 0..c.len() {
            assert_eq!(c.varyings(i)[2], 7.0);
        }
    }

    #[test]
    fn non_finite_and_huge_positions() {
        let mut c = Clipper::new();
        let nan = [
            v([f32::NAN, 0.0, 0.5, 1.0]),
            v([0.0, 0.0, 0.5, 1.0]),
            v([0.0, 1.0, 0.5, 1.0]),
        ];
        assert_eq!(
            c.clip_triangle(nan, &ClipOptions::default()),
            ClipOutcome::Rejected(ClipRejection::NonFinite)
        );
        let huge = [
            v([f32::MAX, -f32::MAX, 0.5, 1.0]),
            v([-f32::MAX, 0.0, f32::MAX, f32::MAX]),
            v([0.0, f32::MAX, 0.5, 1.0]),
        ];
        let outcome = c.clip_triangle(huge, &ClipOptions::default());
        assert_ne!(outcome, ClipOutcome::Rejected(ClipRejection::NonFinite));
        assert!(c.scale_exponent() < 0);
        for i in 0..c.len() {
            assert!(c.position(i).iter().all(|x| x.is_finite()));
        }
        assert_eq!(exponent(1.0), 0);
        assert_eq!(exponent(3.0), 1);
        assert_eq!(exponent(f32::MAX), 127);
        assert_eq!(exponent(f32::from_bits(1)), -149);
        assert_eq!(scale_by_pow2(f32::from_bits(1), 149), 1.0);
        assert_eq!(scale_by_pow2(f32::MAX, -127), f32::MAX / 2f32.powi(127));
    }

    #[test]
    fn lines_clip_only_in_depth_and_points_only_drop() {
        let mut c = Clipper::new();
        let opts = ClipOptions::default();
        // Outside in x only: unclipped.
        let l = [v([-3.0, 0.0, 0.5, 1.0]), v([3.0, 0.0, 0.5, 1.0])];
        assert_eq!(c.clip_line(l, &opts), ClipOutcome::Unclipped);
        assert_eq!(
            (c.origin(0), c.origin(1)),
            (VertexOrigin::Original(0), VertexOrigin::Original(1))
        );
        // Crossing the near plane: v1 is cut at z = 0.
        let l = [v([0.0, 0.0, 0.5, 1.0]), v([0.0, 0.0, -0.5, 1.0])];
        assert_eq!(c.clip_line(l, &opts), ClipOutcome::Clipped);
        assert_eq!(c.position(1), [0.0, 0.0, 0.0, 1.0]);
        assert_eq!(c.origin(1), VertexOrigin::Clipped);
        // Outside in x and crossing near: both recomputed.
        let l = [v([-3.0, 0.0, 0.5, 1.0]), v([3.0, 0.0, -0.5, 1.0])];
        assert_eq!(c.clip_line(l, &opts), ClipOutcome::Clipped);
        assert_eq!(c.origin(0), VertexOrigin::Clipped);
        assert_eq!(c.position(0), [-3.0, 0.0, 0.5, 1.0]);
        // Behind the eye.
        let l = [v([-3.0, 0.0, 0.5, -1.0]), v([3.0, 0.0, 0.5, -1.0])];
        assert_eq!(
            c.clip_line(
                l,
                &ClipOptions {
                    depth_clip: false,
                    ..ClipOptions::default()
                }
            ),
            ClipOutcome::Rejected(ClipRejection::Outside)
        );
        assert!(clip_point([5.0, 0.0, 0.5, 1.0], true));
        assert!(!clip_point([0.0, 0.0, -0.5, 1.0], true));
        assert!(clip_point([0.0, 0.0, -0.5, 1.0], false));
        assert!(!clip_point([0.0, 5.0, 0.5, -1.0], false));
        assert!(!clip_point([0.0, f32::INFINITY, 0.5, 1.0], false));
    }
}
