//! The operands of texture instructions ([`ImageOp`]): kept out of
//! [`super::Op`] (an [`super::Op::Image`] names one by index) so that every
//! instruction stays small.

use super::operand::Reg;

/// How a [`ImageOp::Sample`] chooses its level of detail.
#[derive(Clone, Copy, PartialEq, Eq, Hash, Debug)]
pub enum SampleLod {
    /// `textureSample`, `textureSampleBias`, `textureSampleCompare`: the VM
    /// computes the coordinate gradients from the quad (coarse differences,
    /// as [`Op::Deriv`](crate::bytecode::Op::Deriv)) and the texture unit adds `bias` (f32) to the level.
    Implicit { bias: Option<Reg> },
    /// `textureSampleLevel`, `textureSampleCompareLevel` (level 0) and
    /// `textureSampleBaseClampToEdge` (level 0): an explicit f32 level
    /// (the compiler converts integer levels of depth textures).
    Level(Reg),
    /// `textureSampleGrad`: the shader's gradients, `coords` registers each
    /// from `ddx` and `ddy`.
    Gradient { ddx: Reg, ddy: Reg },
}

/// A texture query ([`ImageOp::Query`]).
#[derive(Clone, Copy, PartialEq, Eq, Hash, Debug)]
pub enum ImageQuery {
    /// `textureDimensions(t)` (`level` `None`: level 0) or
    /// `textureDimensions(t, level)` (a `u32`/`i32` per lane).
    Size { level: Option<Reg> },
    /// `textureNumLevels`.
    NumLevels,
    /// `textureNumLayers`.
    NumLayers,
    /// `textureNumSamples`.
    NumSamples,
}

/// The operands of one [`Op::Image`](crate::bytecode::Op::Image). Register operands with more than one
/// component (`coords`, `value`, results) are consecutive registers.
///
/// Every form runs over the exec mask (active and helper lanes), except
/// `Store`, which skips helper lanes; results of lanes outside the mask
/// are left as they were.
#[derive(Clone, Copy, PartialEq, Eq, Hash, Debug)]
pub enum ImageOp {
    /// `textureSample*`: `dst..dst + results` (4, or 1 for depth textures)
    /// = the texture unit's filtered texel of `textures[texture]` with
    /// `samplers[sampler]` at `coords..coords + ncoords` (f32).
    Sample {
        texture: u32,
        sampler: u32,
        dst: Reg,
        results: u32,
        coords: Reg,
        ncoords: u32,
        /// The layer of an arrayed texture (`i32` or `u32` per `array_index_signed`).
        array_index: Option<Reg>,
        array_index_signed: bool,
        /// The reference of `textureSampleCompare*` (f32).
        depth_ref: Option<Reg>,
        lod: SampleLod,
        /// The constant texel offset (zeros if none).
        offset: [i32; 3],
        /// `textureGather(c, ..)` / `textureGatherCompare`: instead of
        /// filtering, the four texels of level 0 that linear filtering
        /// would read, component `c` of each (the comparison result for a
        /// depth reference), as `(u0, v1), (u1, v1), (u1, v0), (u0, v0)`
        /// into four results (also for depth textures).
        gather: Option<u8>,
    },
    /// `textureLoad`: `dst..dst + results` = the texel at integer
    /// `coords..coords + ncoords`.
    Load {
        texture: u32,
        dst: Reg,
        results: u32,
        coords: Reg,
        ncoords: u32,
        coords_signed: bool,
        array_index: Option<Reg>,
        /// Mip level (sampled and depth textures that are not multisampled).
        level: Option<Reg>,
        /// Sample index (multisampled textures).
        sample: Option<Reg>,
    },
    /// `textureStore`: write `value..value + 4` at `coords` for active lanes
    /// that are not helpers, in lane order.
    Store {
        texture: u32,
        coords: Reg,
        ncoords: u32,
        coords_signed: bool,
        array_index: Option<Reg>,
        value: Reg,
    },
    /// `textureDimensions`, `textureNum*`: `dst..dst + results` (`u32`).
    Query {
        texture: u32,
        dst: Reg,
        results: u32,
        query: ImageQuery,
    },
}

impl ImageOp {
    /// Registers this image op reads and writes, as `(first, count)` ranges.
    pub fn reg_ranges(&self) -> Vec<(Reg, u32)> {
        let mut image = *self;
        image
            .operands_mut()
            .into_iter()
            .map(|(r, count)| (*r, count))
            .collect()
    }

    /// The register operands, each with the number of consecutive
    /// registers it names (see [`Op::operands_mut`](crate::bytecode::Op::operands_mut)).
    pub fn operands_mut(&mut self) -> Vec<(&mut Reg, u32)> {
        fn one(r: &mut Option<Reg>) -> Option<(&mut Reg, u32)> {
            r.as_mut().map(|r| (r, 1))
        }
        match self {
            ImageOp::Sample {
                dst,
                results,
                coords,
                ncoords,
                array_index,
                depth_ref,
                lod,
                ..
            } => {
                let n = *ncoords;
                let mut v = vec![(dst, *results), (coords, n)];
                v.extend(one(array_index));
                v.extend(one(depth_ref));
                match lod {
                    SampleLod::Implicit { bias } => v.extend(one(bias)),
                    SampleLod::Level(r) => v.push((r, 1)),
                    SampleLod::Gradient { ddx, ddy } => {
                        v.push((ddx, n));
                        v.push((ddy, n));
                    }
                }
                v
            }
            ImageOp::Load {
                dst,
                results,
                coords,
                ncoords,
                array_index,
                level,
                sample,
                ..
            } => {
                let mut v = vec![(dst, *results), (coords, *ncoords)];
                v.extend(one(array_index));
                v.extend(one(level));
                v.extend(one(sample));
                v
            }
            ImageOp::Store {
                coords,
                ncoords,
                array_index,
                value,
                ..
            } => {
                let mut v = vec![(coords, *ncoords), (value, 4)];
                v.extend(one(array_index));
                v
            }
            ImageOp::Query {
                dst,
                results,
                query,
                ..
            } => {
                let mut v = vec![(dst, *results)];
                if let ImageQuery::Size { level: Some(l) } = query {
                    v.push((l, 1));
                }
                v
            }
        }
    }

    /// The smallest register window `(first, count)` covering
    /// [`ImageOp::reg_ranges`] (the `regs`/`nregs` of its [`Op::Image`](crate::bytecode::Op::Image)).
    pub fn reg_window(&self) -> (Reg, u32) {
        let ranges: Vec<_> = self
            .reg_ranges()
            .into_iter()
            .filter(|&(_, n)| n > 0)
            .collect();
        let lo = ranges.iter().map(|&(r, _)| r.0).min().unwrap_or(0);
        let hi = ranges
            .iter()
            .map(|&(r, n)| r.0.saturating_add(n))
            .max()
            .unwrap_or(0);
        (Reg(lo), hi.saturating_sub(lo))
    }

    /// The texture this image op uses (an index into [`Program::textures`](crate::bytecode::Program::textures)).
    pub fn texture(&self) -> u32 {
        match *self {
            ImageOp::Sample { texture, .. }
            | ImageOp::Load { texture, .. }
            | ImageOp::Store { texture, .. }
            | ImageOp::Query { texture, .. } => texture,
        }
    }

    /// Whether it samples with an implicit level of detail (needs quads).
    pub fn implicit_lod(&self) -> bool {
        matches!(
            self,
            ImageOp::Sample {
                lod: SampleLod::Implicit { .. },
                ..
            }
        )
    }
}
