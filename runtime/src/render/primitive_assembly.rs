//! Primitive assembly (WebGPU #primitive-assembly) for topology
//! triangle-list: triangle `k` is vertices `3k, 3k + 1, 3k + 2`, a trailing
//! incomplete triangle is dropped. Then, through [`crate::raster`]:
//! clipping in clip space, perspective division and viewport transform,
//! triangle setup with culling (front face and cull mode from the
//! [`RasterState`]), and the plane equations of the varyings the fragment
//! shader reads.

use super::fragment_processing::FragmentLayout;
use super::vertex_processing::Vertices;
use super::DrawReport;
use crate::raster::clipping::{ClipOptions, ClipOutcome, ClipVertex, Clipper};
use crate::raster::interpolation::{Interpolation, Interpolator, PlaneEquation};
use crate::raster::setup::TriangleSetup;
use crate::raster::viewport::Viewport;
use crate::raster::{prepare_triangles, PreparedTriangle, RasterState, Rejection};

/// A triangle ready for rasterization and fragment input setup.
#[derive(Clone, Debug, PartialEq)]
pub struct Primitive {
    /// Edge functions, bounds, facing.
    pub setup: TriangleSetup,
    /// Depth and `1/w` planes.
    pub interpolator: Interpolator,
    /// One plane per [`FragmentLayout::smooth`] component.
    pub planes: Vec<PlaneEquation>,
    /// The provoking vertex (the triangle's first), for flat varyings.
    pub provoking: usize,
}

/// Assembles, clips and sets up triangles, reusing its storage.
pub struct Assembler<'a> {
    state: &'a RasterState,
    viewport: Viewport,
    interpolation: Vec<Interpolation>,
    clipper: Clipper,
    prepared: Vec<PreparedTriangle>,
}

impl<'a> Assembler<'a> {
    pub fn new(state: &'a RasterState, layout: &FragmentLayout) -> Assembler<'a> {
        let [w, h] = state.framebuffer();
        Assembler {
            state,
            viewport: Viewport::covering(w, h),
            interpolation: layout.smooth.iter().map(|v| v.interpolation).collect(),
            clipper: Clipper::new(),
            prepared: Vec::new(),
        }
    }

    /// The triangle made of vertices `first..first + 3`: pushes its fan
    /// triangles that have coverage to `out`, counting in `report`.
    pub fn triangle(
        &mut self,
        vertices: &Vertices,
        first: usize,
        out: &mut Vec<Primitive>,
        report: &mut DrawReport,
    ) {
        let tri = [0, 1, 2].map(|i| ClipVertex {
            position: vertices.positions[first + i],
            varyings: vertices.smooth(first + i),
        });
        let options = ClipOptions {
            depth_clip: true,
            interpolation: &self.interpolation,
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
                setup: p.setup,
                interpolator: p.interpolator,
                planes,
                provoking: first,
            });
        }
    }
}
