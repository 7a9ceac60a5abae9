//! Fixed-function rasterization: what WebGPU's render pipeline does between
//! vertex processing and fragment processing, as pure functions over plain
//! data (WebGPU "Rendering Operations",
//! <https://www.w3.org/TR/webgpu/#rendering-operations>).
//!
//! The stages, in pipeline order, each in a module named after the section
//! of the WebGPU (and Vulkan) specification it implements:
//!
//! | stage | module | spec |
//! |---|---|---|
//! | primitive clipping in clip space | [`clipping`] | WebGPU #primitive-clipping, Vulkan "Primitive Clipping" |
//! | perspective division, viewport transform | [`viewport`] | WebGPU #rasterization ("framebuffer coordinates"), Vulkan "Coordinate Transformations" |
//! | triangle setup: snapping, facing, culling, edge functions | [`setup`] | WebGPU #polygon-rasterization, Vulkan "Basic Polygon Rasterization" |
//! | line and point setup | [`line`](mod@line), [`point`] | WebGPU #line-rasterization, #point-rasterization |
//! | coverage per sample, per 2x2 quad | [`coverage`], sample locations in [`multisample`] | WebGPU #rasterization, Vulkan "Multisampling" |
//! | fragment input interpolation | [`interpolation`] | WebGPU #fragment-processing, WGSL `@interpolate`, Vulkan "Interpolation" |
//!
//! WebGPU leaves snapping precision, tie breaking and clipping arithmetic to
//! the implementation. Our conformance target is lavapipe (Mesa's CPU Vulkan
//! driver, as wgpu drives it): coverage identical to lavapipe's. The facts we
//! follow are in `shared/lavapipe-rasterization.md`; each module says which
//! ones it implements and where it had to decide something the note leaves
//! open.
//!
//! One triangle goes through: [`clipping::Clipper::clip_triangle`] (a convex
//! polygon, fanned), [`viewport::ViewportTransform::to_window`] per polygon
//! vertex, [`setup::setup_triangle`] per fan triangle, [`coverage::rasterize`]
//! (quads with per-sample masks) and an [`interpolation::Interpolator`] for
//! the varyings. [`prepare_triangles`] chains the middle three.
//!
//! **Architecture invariant:** nothing here knows about shaders, the VM or
//! render targets. Inputs are clip-space positions with varyings as `f32`
//! slices; outputs are [`coverage::QuadCoverage`]s (the fragment stage builds
//! a warp of `W` lanes from `W/4` quads, lanes in quad order top-left,
//! top-right, bottom-left, bottom-right; a pixel's mask is its coverage per
//! sample and, non-zero, its lane in the warp's initial exec mask) and plane
//! equations.
//!
//! **Overflow invariant:** edge functions are `i64`. Snapped coordinates are
//! limited to `|X|, |Y| <= 2^30` fixed-point units ([`setup::FIXED_LIMIT`])
//! and the framebuffer to `2^(30 - bits) - 1` pixels a side, so every point
//! an edge function is evaluated at lies in a square of side `2^31`, where
//! twice a triangle's area, and so every edge value, is at most `2^62`.
//! Vertices beyond the limit (only primitives that bypassed clipping can
//! have them: clipped window coordinates lie in the viewport) are rejected
//! with [`Rejection::OutsideGuardBand`], never wrapped.

pub mod clipping;
pub mod coverage;
pub mod interpolation;
pub mod line;
pub mod multisample;
pub mod point;
pub mod setup;
pub mod viewport;

use std::fmt;

pub use wgpu_types::{Face, FrontFace};

use clipping::Clipper;
use interpolation::Interpolator;
use multisample::SamplePattern;
use setup::TriangleSetup;
use viewport::{Viewport, WindowVertex};

/// Number of fractional bits of the fixed-point grid that window positions
/// are snapped to before edge functions are set up. Lavapipe uses 8
/// (`FIXED_ORDER`); 4 to 16 are supported.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub struct SubpixelBits(u32);

impl SubpixelBits {
    /// Lavapipe's precision: 8 bits, 256 steps per pixel.
    pub const LAVAPIPE: SubpixelBits = SubpixelBits(8);

    /// `bits` fractional bits; `None` outside 4..=16.
    pub fn new(bits: u32) -> Option<SubpixelBits> {
        (4..=16).contains(&bits).then_some(SubpixelBits(bits))
    }

    /// The number of fractional bits.
    pub fn get(self) -> u32 {
        self.0
    }

    /// One pixel in fixed-point units, `2^bits`.
    pub fn one(self) -> i64 {
        1 << self.0
    }

    /// One pixel in fixed-point units as an `f32` (exact).
    pub fn one_f32(self) -> f32 {
        (1u32 << self.0) as f32
    }

    /// The largest framebuffer side, in pixels, that keeps every edge
    /// evaluation inside `i64` (see the module's overflow invariant).
    pub fn max_framebuffer_side(self) -> u32 {
        (1u32 << (30 - self.0)) - 1
    }
}

impl Default for SubpixelBits {
    fn default() -> SubpixelBits {
        SubpixelBits::LAVAPIPE
    }
}

/// A rectangle of pixels `[x, x + width) x [y, y + height)`, as a scissor
/// rectangle is given (`GPURenderPassEncoder.setScissorRect`).
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub struct Rect {
    pub x: u32,
    pub y: u32,
    pub width: u32,
    pub height: u32,
}

/// A non-empty rectangle of pixels with inclusive bounds, `x0..=x1` by
/// `y0..=y1` (lavapipe's `u_rect`).
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub struct PixelBounds {
    pub x0: u32,
    pub y0: u32,
    pub x1: u32,
    pub y1: u32,
}

impl PixelBounds {
    /// The pixels of `rect`, `None` when it is empty.
    pub fn from_rect(rect: Rect) -> Option<PixelBounds> {
        if rect.width == 0 || rect.height == 0 {
            return None;
        }
        Some(PixelBounds {
            x0: rect.x,
            y0: rect.y,
            x1: rect.x.saturating_add(rect.width - 1),
            y1: rect.y.saturating_add(rect.height - 1),
        })
    }

    /// Width in pixels.
    pub fn width(&self) -> u32 {
        self.x1 - self.x0 + 1
    }

    /// Height in pixels.
    pub fn height(&self) -> u32 {
        self.y1 - self.y0 + 1
    }

    /// Whether pixel `(x, y)` lies inside.
    pub fn contains(&self, x: u32, y: u32) -> bool {
        (self.x0..=self.x1).contains(&x) && (self.y0..=self.y1).contains(&y)
    }

    /// The common pixels, `None` when there are none.
    pub fn intersect(&self, other: &PixelBounds) -> Option<PixelBounds> {
        let b = PixelBounds {
            x0: self.x0.max(other.x0),
            y0: self.y0.max(other.y0),
            x1: self.x1.min(other.x1),
            y1: self.y1.min(other.y1),
        };
        (b.x0 <= b.x1 && b.y0 <= b.y1).then_some(b)
    }

    /// The pixels whose fixed-point reference points (`pixel << bits`) can
    /// lie in the fixed-point box `[min, max)`, clipped to `region`, with
    /// lavapipe's formula: `x0 = min_x >> bits`, `x1 = (max_x - 1) >> bits`
    /// (likewise y). Sample offsets lie in `[0, 1)` pixel from the reference
    /// point, so no covered sample is left out.
    pub fn of_fixed_box(
        min: [i64; 2],
        max: [i64; 2],
        bits: SubpixelBits,
        region: &PixelBounds,
    ) -> Option<PixelBounds> {
        let b = bits.get();
        let x0 = min[0] >> b;
        let y0 = min[1] >> b;
        let x1 = (max[0] - 1) >> b;
        let y1 = (max[1] - 1) >> b;
        if x1 < i64::from(region.x0)
            || y1 < i64::from(region.y0)
            || x0 > i64::from(region.x1)
            || y0 > i64::from(region.y1)
            || x1 < x0
            || y1 < y0
        {
            return None;
        }
        // In range of u32 now: clamped to the region on both sides.
        Some(PixelBounds {
            x0: x0.max(i64::from(region.x0)) as u32,
            y0: y0.max(i64::from(region.y0)) as u32,
            x1: x1.min(i64::from(region.x1)) as u32,
            y1: y1.min(i64::from(region.y1)) as u32,
        })
    }
}

/// Why a primitive produced no coverage at setup.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub enum Rejection {
    /// A window coordinate is NaN or infinite.
    NonFinite,
    /// A snapped coordinate exceeds [`setup::FIXED_LIMIT`] (only reachable by
    /// primitives that bypassed clipping).
    OutsideGuardBand,
    /// Zero fixed-point area (a triangle), zero length (a line) or zero size.
    ZeroArea,
    /// Removed by the cull mode.
    Culled,
    /// The bounding box misses the framebuffer-and-scissor region.
    OutsideRegion,
}

/// The fixed-function state setup and coverage need: what
/// `GPUPrimitiveState` (front face, cull mode), `GPUMultisampleState`
/// (sample count), the render target size and the scissor rectangle say,
/// plus the sub-pixel precision.
#[derive(Clone, Debug, PartialEq)]
pub struct RasterState {
    /// Which winding is front-facing (WebGPU `frontFace`, default `Ccw`).
    pub front_face: FrontFace,
    /// Which faces are culled (WebGPU `cullMode`, default none).
    pub cull_mode: Option<Face>,
    pattern: SamplePattern,
    framebuffer: [u32; 2],
    region: Option<PixelBounds>,
}

/// An unsupported [`RasterState`].
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum RasterStateError {
    /// Not one of the standard sample counts 1, 2, 4, 8, 16.
    SampleCount(u32),
    /// A framebuffer side is zero or larger than
    /// [`SubpixelBits::max_framebuffer_side`].
    FramebufferSize { width: u32, height: u32, max: u32 },
}

impl fmt::Display for RasterStateError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            RasterStateError::SampleCount(n) => {
                write!(f, "unsupported sample count {n} (expected 1, 2, 4, 8 or 16)")
            }
            RasterStateError::FramebufferSize { width, height, max } => write!(
                f,
                "framebuffer {width}x{height} is empty or exceeds {max} pixels a side at this sub-pixel precision"
            ),
        }
    }
}

impl std::error::Error for RasterStateError {}

impl RasterState {
    /// State for a `width` x `height` target with `sample_count` samples per
    /// pixel at the standard locations, snapping to `bits` fractional bits;
    /// front face `Ccw`, no culling, the scissor covering the target.
    pub fn new(
        width: u32,
        height: u32,
        sample_count: u32,
        bits: SubpixelBits,
    ) -> Result<RasterState, RasterStateError> {
        let max = bits.max_framebuffer_side();
        if width == 0 || height == 0 || width > max || height > max {
            return Err(RasterStateError::FramebufferSize { width, height, max });
        }
        let pattern = SamplePattern::standard(sample_count, bits)
            .ok_or(RasterStateError::SampleCount(sample_count))?;
        Ok(RasterState {
            front_face: FrontFace::Ccw,
            cull_mode: None,
            pattern,
            framebuffer: [width, height],
            region: PixelBounds::from_rect(Rect {
                x: 0,
                y: 0,
                width,
                height,
            }),
        })
    }

    /// The same state with the scissor rectangle `scissor`: coverage is
    /// limited to framebuffer ∩ scissor.
    pub fn with_scissor(mut self, scissor: Rect) -> RasterState {
        let fb = PixelBounds::from_rect(Rect {
            x: 0,
            y: 0,
            width: self.framebuffer[0],
            height: self.framebuffer[1],
        });
        self.region = match (fb, PixelBounds::from_rect(scissor)) {
            (Some(fb), Some(s)) => fb.intersect(&s),
            _ => None,
        };
        self
    }

    /// The same state with another front face.
    pub fn with_front_face(mut self, front_face: FrontFace) -> RasterState {
        self.front_face = front_face;
        self
    }

    /// The same state with another cull mode.
    pub fn with_cull_mode(mut self, cull_mode: Option<Face>) -> RasterState {
        self.cull_mode = cull_mode;
        self
    }

    /// Sample locations, their snapped offsets and the snapping origin.
    pub fn pattern(&self) -> &SamplePattern {
        &self.pattern
    }

    /// The sub-pixel precision.
    pub fn bits(&self) -> SubpixelBits {
        self.pattern.bits()
    }

    /// Framebuffer width and height.
    pub fn framebuffer(&self) -> [u32; 2] {
        self.framebuffer
    }

    /// Framebuffer ∩ scissor, `None` when empty (nothing is drawn).
    pub fn region(&self) -> Option<PixelBounds> {
        self.region
    }
}

/// One fan triangle of a clipped polygon, ready for coverage and
/// interpolation.
#[derive(Clone, Debug, PartialEq)]
pub struct PreparedTriangle {
    /// Indices into the [`Clipper`]'s polygon, in setup order (vertex 0, the
    /// provoking vertex, first; the other two swapped when that makes the
    /// fixed-point area positive). Varyings for [`Interpolator::plane`] are
    /// taken in this order.
    pub vertices: [usize; 3],
    /// Window positions in setup order.
    pub window: [WindowVertex; 3],
    /// Edge functions, bounds and facing.
    pub setup: TriangleSetup,
    /// Plane equations for depth, `1/w` and varyings.
    pub interpolator: Interpolator,
}

/// Runs the viewport transform, triangle setup and interpolation setup on
/// every fan triangle of `clipper`'s polygon, in fan order, pushing the ones
/// that produce coverage to `out` and returning, for the others, why not.
/// A fan triangle with a vertex that has no window position (at the eye,
/// `w <= 0`: it projects to a line) is reported as
/// [`Rejection::ZeroArea`].
pub fn prepare_triangles(
    clipper: &Clipper,
    viewport: &Viewport,
    state: &RasterState,
    out: &mut Vec<PreparedTriangle>,
) -> Vec<Rejection> {
    let transform = viewport.transform();
    let window: Vec<Option<WindowVertex>> = (0..clipper.len())
        .map(|i| transform.to_window(clipper.position(i), clipper.origin(i)))
        .collect();
    let mut rejected = Vec::new();
    for tri in clipper.fan() {
        let (Some(a), Some(b), Some(c)) = (window[tri[0]], window[tri[1]], window[tri[2]]) else {
            rejected.push(Rejection::ZeroArea);
            continue;
        };
        let w = [a, b, c];
        match setup::setup_triangle([[a.x, a.y], [b.x, b.y], [c.x, c.y]], state) {
            Ok(setup) => {
                let o = setup.order;
                let window = [w[o[0]], w[o[1]], w[o[2]]];
                let interpolator = Interpolator::triangle(
                    window,
                    state.pattern().pixel_offset(),
                    viewport.depth_range(),
                );
                out.push(PreparedTriangle {
                    vertices: [tri[o[0]], tri[o[1]], tri[o[2]]],
                    window,
                    setup,
                    interpolator,
                });
            }
            Err(r) => rejected.push(r),
        }
    }
    rejected
}

#[cfg(test)]
mod tests {
    use super::clipping::{ClipOptions, ClipOutcome, ClipVertex, VertexOrigin};
    use super::coverage::{rasterize, TileSize};
    use super::interpolation::{eval_point, Interpolation, Sampling};
    use super::*;

    type Pixel = ((u32, u32), f32, f32);

    /// Runs one clip-space triangle through the pipeline; returns the
    /// prepared fan triangles and the covered pixels with their value of
    /// varying 0 (perspective) and depth.
    fn run(
        pos: [[f32; 4]; 3],
        vary: [f32; 3],
        st: &RasterState,
    ) -> (Vec<PreparedTriangle>, Vec<Pixel>) {
        let v = [[vary[0]], [vary[1]], [vary[2]]];
        let tri = [0, 1, 2].map(|i| ClipVertex {
            position: pos[i],
            varyings: &v[i],
        });
        let mut clipper = Clipper::new();
        clipper.clip_triangle(tri, &ClipOptions::default());
        let [w, h] = st.framebuffer();
        let mut prepared = Vec::new();
        prepare_triangles(&clipper, &Viewport::covering(w, h), st, &mut prepared);
        let mut out = Vec::new();
        for p in &prepared {
            let values = p.vertices.map(|i| clipper.varyings(i)[0]);
            let plane = p.interpolator.plane(&values, Interpolation::Perspective);
            rasterize(
                &p.setup.edges,
                p.setup.bounds,
                st.pattern(),
                TileSize::default(),
                |q| {
                    for i in 0..4 {
                        if q.masks[i] != 0 {
                            let (x, y) = q.pixel(i);
                            let at =
                                eval_point(st.pattern(), x, y, Sampling::Center, 0, q.masks[i]);
                            let value =
                                p.interpolator.value(&plane, Interpolation::Perspective, at);
                            out.push(((x, y), value, p.interpolator.depth(at)));
                        }
                    }
                },
            );
        }
        out.sort_by_key(|&((x, y), _, _)| (y, x));
        (prepared, out)
    }

    #[test]
    fn ndc_counter_clockwise_is_front_facing_and_ndc_up_is_row_zero() {
        let st = RasterState::new(8, 8, 1, SubpixelBits::LAVAPIPE).unwrap();
        // Counter-clockwise with y up, at the top of NDC.
        let ccw = [
            [-1.0, 0.5, 0.5, 1.0],
            [1.0, 0.5, 0.5, 1.0],
            [0.0, 1.0, 0.5, 1.0],
        ];
        let (prepared, pixels) = run(ccw, [0.0; 3], &st);
        assert_eq!(prepared.len(), 1);
        assert!(prepared[0].setup.front_facing);
        assert!(
            !pixels.is_empty() && pixels.iter().all(|p| p.0 .1 < 2),
            "{pixels:?}"
        );
        let cw = [ccw[0], ccw[2], ccw[1]];
        assert!(!run(cw, [0.0; 3], &st).0[0].setup.front_facing);
        let st_cw = st.clone().with_front_face(FrontFace::Cw);
        assert!(run(cw, [0.0; 3], &st_cw).0[0].setup.front_facing);
        let culled = st.clone().with_cull_mode(Some(Face::Back));
        assert!(run(cw, [0.0; 3], &culled).0.is_empty());
        assert_eq!(run(ccw, [0.0; 3], &culled).1, pixels);
    }

    #[test]
    fn a_triangle_through_the_near_plane_draws_only_its_visible_part() {
        // Vertex 2 is behind the eye; the visible part is cut at z = 0,
        // a quarter of the way from vertices 0 and 1 towards vertex 2.
        let st = RasterState::new(16, 16, 1, SubpixelBits::LAVAPIPE).unwrap();
        let pos = [
            [-1.0, -1.0, 0.5, 1.0],
            [1.0, -1.0, 0.5, 1.0],
            [0.0, 1.0, -1.5, -0.5],
        ];
        let (prepared, pixels) = run(pos, [1.0, 2.0, 30.0], &st);
        assert!(!prepared.is_empty() && !pixels.is_empty());
        for &(_, value, depth) in &pixels {
            // Convex combinations of 1, 2 and the cut values 8.25, 9.
            assert!((1.0..=9.0 + 1e-4).contains(&value), "{value}");
            assert!((0.0..=0.5 + 1e-6).contains(&depth), "{depth}");
        }
        let v = [[0.0f32], [0.0], [0.0]];
        let mut c = Clipper::new();
        let tri = [0, 1, 2].map(|i| ClipVertex {
            position: pos[i],
            varyings: &v[i],
        });
        assert_eq!(
            c.clip_triangle(tri, &ClipOptions::default()),
            ClipOutcome::Clipped
        );
        // In exact arithmetic: v0, v1 and the two corners at z = 0; v0 and
        // v1 lie on side planes, where lavapipe's clipper also emits
        // duplicates of them (zero-area fan triangles, dropped at setup).
        assert!(c.len() >= 4 && c.len() <= 9);
        assert_eq!(c.origin(0), VertexOrigin::Original(0));
        for corner in [[0.625, -0.5, 0.0, 0.625], [-0.625, -0.5, 0.0, 0.625]] {
            let found = (0..c.len()).any(|i| {
                c.origin(i) == VertexOrigin::Clipped
                    && (0..4).all(|k| (c.position(i)[k] - corner[k]).abs() < 1e-6)
            });
            assert!(found, "{corner:?}");
        }
    }

    #[test]
    fn state_validation() {
        assert!(SubpixelBits::new(3).is_none() && SubpixelBits::new(17).is_none());
        assert_eq!(SubpixelBits::default().max_framebuffer_side(), 4_194_303);
        let b16 = SubpixelBits::new(16).unwrap();
        assert_eq!(b16.max_framebuffer_side(), 16_383);
        assert!(RasterState::new(16_384, 1, 1, b16).is_err());
        assert!(RasterState::new(0, 1, 1, b16).is_err());
        assert_eq!(
            RasterState::new(4, 4, 3, b16),
            Err(RasterStateError::SampleCount(3))
        );
        let st = RasterState::new(8, 8, 1, b16).unwrap();
        assert_eq!(
            st.region(),
            Some(PixelBounds {
                x0: 0,
                y0: 0,
                x1: 7,
                y1: 7
            })
        );
        let sc = st.clone().with_scissor(Rect {
            x: 6,
            y: 2,
            width: 10,
            height: 1,
        });
        assert_eq!(
            sc.region(),
            Some(PixelBounds {
                x0: 6,
                y0: 2,
                x1: 7,
                y1: 2
            })
        );
        assert_eq!(
            st.with_scissor(Rect {
                x: 9,
                y: 0,
                width: 2,
                height: 2
            })
            .region(),
            None
        );
    }
}
