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
//! | the fixed-point grid, pixel rectangles (shared by every stage) | [`grid`] | WebGPU #rasterization |
//! | sample locations (shared by setup, coverage, interpolation) | [`multisample`] | Vulkan "Multisampling" |
//! | the draw's fixed-function state: facing, culling, samples, scissor | [`state`] | `GPUPrimitiveState`, `GPUMultisampleState` |
//! | interpolation qualifiers of varyings (read by every stage below) | [`varying`] | WGSL `@interpolate` |
//! | primitive clipping in clip space | [`clipping`] | WebGPU #primitive-clipping, Vulkan "Primitive Clipping" |
//! | perspective division, viewport transform | [`viewport`] | WebGPU #rasterization ("framebuffer coordinates"), Vulkan "Coordinate Transformations" |
//! | triangle setup: snapping, facing, culling, edge functions | [`setup`] | WebGPU #polygon-rasterization, Vulkan "Basic Polygon Rasterization" |
//! | line and point setup | [`line`](mod@line), [`point`] | WebGPU #line-rasterization, #point-rasterization |
//! | coverage per sample, per 2x2 quad | [`coverage`] | WebGPU #rasterization, Vulkan "Multisampling" |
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
pub mod grid;
pub mod interpolation;
pub mod line;
pub mod multisample;
pub mod point;
pub mod setup;
pub mod state;
pub mod varying;
pub mod viewport;

pub use grid::{PixelBounds, Rect, SubpixelBits};
pub use setup::Rejection;
pub use state::{RasterState, RasterStateError};
pub use wgpu_types::{Face, FrontFace};

use clipping::Clipper;
use interpolation::Interpolator;
use setup::TriangleSetup;
use viewport::{Viewport, WindowVertex};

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
