//! Primitive assembly (WebGPU #primitive-assembly) and what follows it up
//! to rasterization, through [`crate::raster`]: clipping in clip space,
//! perspective division and the viewport transform, setup with culling
//! (front face and cull mode from the [`RasterState`]), and the plane
//! equations of the varyings the fragment shader reads.
//!
//! Which vertices make a primitive (topologies, strips, restart) is
//! [`super::input_assembly`]'s job; this module gets each primitive as the
//! shaded vertices it uses, provoking vertex first.

use super::interstage::FragmentLayout;
use super::report::DrawReport;
use super::vertex_processing::Vertices;
use crate::raster::clipping::{
    clip_point, clips_point, ClipOptions, ClipOutcome, ClipVertex, Clipper,
};
use crate::raster::interpolation::{Interpolator, PlaneEquation};
use crate::raster::line::setup_line;
use crate::raster::point::setup_point;
use crate::raster::setup::EdgeFunction;
use crate::raster::varying::Interpolation;
use crate::raster::viewport::{Viewport, ViewportTransform};
use crate::raster::{prepare_triangles, PixelBounds, PreparedTriangle, RasterState, Rejection};

/// A primitive ready for rasterization and fragment input setup.
#[derive(Clone, Debug, PartialEq)]
pub struct Primitive {
    /// Edge functions: 3 for a triangle, 4 for a line's or point's rectangle.
    pub edges: Vec<EdgeFunction>,
    /// Pixels that can be covered.
    pub bounds: PixelBounds,
    /// Facing (lines and points are front-facing).
    pub front_facing: bool,
    /// Depth and `1/w` planes.
    pub interpolator: Interpolator,
    /// One plane per [`FragmentLayout::smooth`] component.
    pub planes: Vec<PlaneEquation>,
    /// The provoking vertex (the primitive's first), for flat varyings.
    pub provoking: usize,
    /// Added to every sample's depth (the pipeline's depth bias; triangles only).
    pub depth_bias: f32,
    /// The largest `|z|` of the primitive's window-space vertices (after
    /// clipping): Vulkan's depth bias for float formats scales its
    /// constant by this depth's exponent.
    pub max_vertex_depth: f32,
    /// `@builtin(primitive_index)`: the primitive's place in its instance's
    /// sequence, from 0 (a restart does not reset it; the pieces clipping
    /// makes keep it).
    pub primitive_index: u32,
}

/// Assembles, clips and sets up primitives, reusing its storage.
pub struct Assembler<'a> {
    state: &'a RasterState,
    viewport: Viewport,
    transform: ViewportTransform,
    depth_clip: bool,
    interpolation: Vec<Interpolation>,
    clipper: Clipper,
    prepared: Vec<PreparedTriangle>,
    /// A primitive's vertices' varyings followed by their clip distances,
    /// as the clipper takes them (only for shaders that write clip
    /// distances).
    joined: Vec<f32>,
}

/// The clipper's input for shaded vertices `v`: each one's position and
/// smooth varyings, with its clip distances after them (copied into
/// `joined`) when the shader writes any.
fn clip_vertices<'v, const N: usize>(
    vertices: &'v Vertices,
    v: [usize; N],
    joined: &'v mut Vec<f32>,
) -> [ClipVertex<'v>; N] {
    if vertices.clip_stride == 0 {
        return v.map(|i| ClipVertex {
            position: vertices.positions[i],
            varyings: vertices.smooth(i),
        });
    }
    joined.clear();
    for &i in &v {
        joined.extend_from_slice(vertices.smooth(i));
        joined.extend_from_slice(vertices.clip(i));
    }
    let stride = vertices.smooth_stride + vertices.clip_stride;
    let joined: &'v [f32] = joined;
    std::array::from_fn(|k| ClipVertex {
        position: vertices.positions[v[k]],
        varyings: &joined[k * stride..(k + 1) * stride],
    })
}

impl<'a> Assembler<'a> {
    /// `depth_clip`: clip against `0 <= z <= w` (WebGPU's default; off with
    /// `unclippedDepth`).
    pub fn new(
        state: &'a RasterState,
        viewport: Viewport,
        depth_clip: bool,
        layout: &FragmentLayout,
    ) -> Assembler<'a> {
        Assembler {
            state,
            transform: viewport.transform(),
            viewport,
            depth_clip,
            interpolation: layout.smooth.iter().map(|v| v.interpolation).collect(),
            clipper: Clipper::new(),
            prepared: Vec::new(),
            joined: Vec::new(),
        }
    }

    /// The triangle of shaded vertices `v` (provoking first): pushes its
    /// fan triangles that have coverage to `out`, counting in `report`.
    pub fn triangle(
        &mut self,
        vertices: &Vertices,
        v: [usize; 3],
        index: u32,
        out: &mut Vec<Primitive>,
        report: &mut DrawReport,
    ) {
        report.primitives += 1;
        let tri = clip_vertices(vertices, v, &mut self.joined);
        let options = ClipOptions {
            depth_clip: self.depth_clip,
            interpolation: &self.interpolation,
            clip_distances: vertices.clip_stride,
        };
        match self.clipper.clip_triangle(tri, &options) {
            ClipOutcome::Unclipped => {}
            ClipOutcome::Clipped => report.clipped += 1,
            ClipOutcome::Rejected(_) => {
                report.clip_rejected += 1;
                return;
            }
        }
        self.prepared.clear();
        let rejected = prepare_triangles(
            &self.clipper,
            &self.viewport,
            self.state,
            &mut self.prepared,
        );
        for r in rejected {
            match r {
                Rejection::Culled => report.culled += 1,
                _ => report.degenerate += 1,
            }
        }
        for p in self.prepared.drain(..) {
            let planes = self
                .interpolation
                .iter()
                .enumerate()
                .map(|(c, &kind)| {
                    let values = p.vertices.map(|i| self.clipper.varyings(i)[c]);
                    p.interpolator.plane(&values, kind)
                })
                .collect();
            report.rasterized += 1;
            out.push(Primitive {
                edges: p.setup.edges.to_vec(),
                bounds: p.setup.bounds,
                front_facing: p.setup.front_facing,
                interpolator: p.interpolator,
                planes,
                provoking: v[0],
                depth_bias: 0.0,
                max_vertex_depth: p.window.iter().map(|w| w.z.abs()).fold(0.0, f32::max),
                primitive_index: index,
            });
        }
    }

    /// The line from shaded vertex `v[0]` to `v[1]` (one pixel wide).
    pub fn line(
        &mut self,
        vertices: &Vertices,
        v: [usize; 2],
        index: u32,
        out: &mut Vec<Primitive>,
        report: &mut DrawReport,
    ) {
        report.primitives += 1;
        let line = clip_vertices(vertices, v, &mut self.joined);
        let options = ClipOptions {
            depth_clip: self.depth_clip,
            interpolation: &self.interpolation,
            clip_distances: vertices.clip_stride,
        };
        let outcome = self.clipper.clip_line(line, &options);
        match outcome {
            ClipOutcome::Unclipped => {}
            ClipOutcome::Clipped => report.clipped += 1,
            ClipOutcome::Rejected(_) => {
                report.clip_rejected += 1;
                return;
            }
        }
        let ends = [0, 1].map(|i| {
            self.transform
                .to_window(self.clipper.position(i), self.clipper.origin(i))
        });
        let [Some(a), Some(b)] = ends else {
            report.degenerate += 1;
            return;
        };
        let setup = match setup_line([[a.x, a.y], [b.x, b.y]], 1.0, self.state) {
            Ok(s) => s,
            Err(_) => {
                report.degenerate += 1;
                return;
            }
        };
        let interpolator = Interpolator::line(
            [a, b],
            self.state.pattern().pixel_offset(),
            self.viewport.depth_range(),
        );
        let planes = self
            .interpolation
            .iter()
            .enumerate()
            .map(|(c, &kind)| {
                let values = [self.clipper.varyings(0)[c], self.clipper.varyings(1)[c]];
                interpolator.plane(&values, kind)
            })
            .collect();
        report.rasterized += 1;
        out.push(Primitive {
            edges: setup.edges.to_vec(),
            bounds: setup.bounds,
            front_facing: true,
            interpolator,
            planes,
            provoking: v[0],
            depth_bias: 0.0,
            max_vertex_depth: 0.0,
            primitive_index: index,
        });
    }

    /// The point at shaded vertex `v` (one pixel square, WebGPU's only size).
    pub fn point(
        &mut self,
        vertices: &Vertices,
        v: usize,
        index: u32,
        out: &mut Vec<Primitive>,
        report: &mut DrawReport,
    ) {
        report.primitives += 1;
        let position = vertices.positions[v];
        if !clip_point(position, self.depth_clip) || clips_point(vertices.clip(v)) {
            report.clip_rejected += 1;
            return;
        }
        let origin = crate::raster::clipping::VertexOrigin::Original(0);
        let Some(w) = self.transform.to_window(position, origin) else {
            report.degenerate += 1;
            return;
        };
        let setup = match setup_point([w.x, w.y], 1.0, self.state) {
            Ok(s) => s,
            Err(_) => {
                report.degenerate += 1;
                return;
            }
        };
        let interpolator = Interpolator::point(w, self.viewport.depth_range());
        let planes = self
            .interpolation
            .iter()
            .enumerate()
            .map(|(c, &kind)| interpolator.plane(&[vertices.smooth(v)[c]], kind))
            .collect();
        report.rasterized += 1;
        out.push(Primitive {
            edges: setup.edges.to_vec(),
            bounds: setup.bounds,
            front_facing: true,
            interpolator,
            planes,
            provoking: v,
            depth_bias: 0.0,
            max_vertex_depth: 0.0,
            primitive_index: index,
        });
    }
}
