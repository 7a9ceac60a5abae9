//! Rasterization (WebGPU #rasterization): the 2x2 quads a primitive covers,
//! from [`crate::raster::coverage::rasterize`] (top-left rule, one sample
//! per pixel at its centre), in row-major quad order. Interpolation of the
//! fragment inputs happens per lane when the fragment warp is filled
//! ([`super::fragment_processing`]), from the primitive's planes.

use super::primitive_assembly::Primitive;
use crate::raster::coverage::{rasterize, QuadCoverage, TileSize};
use crate::raster::RasterState;

/// A covered quad and the index of its primitive.
pub type Quad = (QuadCoverage, u32);

/// Walks primitives into quads.
pub struct Rasterizer<'a> {
    state: &'a RasterState,
    tile: TileSize,
}

impl<'a> Rasterizer<'a> {
    pub fn new(state: &'a RasterState) -> Rasterizer<'a> {
        Rasterizer {
            state,
            tile: TileSize::default(),
        }
    }

    /// Appends the quads `primitive` (number `index`) covers to `out`.
    pub fn quads(&mut self, primitive: &Primitive, index: u32, out: &mut Vec<Quad>) {
        rasterize(
            &primitive.setup.edges,
            primitive.setup.bounds,
            self.state.pattern(),
            self.tile,
            |q| out.push((q, index)),
        );
    }
}
