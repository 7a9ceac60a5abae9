//! The texture unit: how shader programs reach textures and samplers.
//!
//! Like a GPU's texture unit, sampling is fixed-function and lives outside
//! the shader core: the VM gathers each image instruction's operands for a
//! whole warp into a request, and a [`TextureUnit`] (implemented by the
//! runtime, over its texture memory) fills in the results. The VM computes
//! the screen-space gradients of implicit-LOD sampling itself, from the 2x2
//! quads of the fragment warp, so a texture unit only ever sees an explicit
//! level, a bias plus gradients, or gradients.
//!
//! Every slice in a request has one entry per lane of the warp (`W`
//! entries). Values are register bits: a float operand is `f32::to_bits`,
//! an integer operand is the `i32` or `u32` bits. Lanes outside `mask` must
//! be ignored and their results left untouched.

pub use crate::bytecode::{ImageClass, ImageDim, SamplerSlot, StorageFormat, TextureSlot};

/// How a sample request chooses its mip level.
#[derive(Clone, Copy, Debug)]
pub enum Lod<'a> {
    /// `textureSampleLevel(.., level)` (and level 0 for
    /// `textureSampleCompareLevel`): an explicit level of detail, f32 bits.
    Level(&'a [u32]),
    /// `textureSample` and `textureSampleBias`, and `textureSampleGrad`:
    /// gradients of each coordinate along window x (`ddx[c]`) and y
    /// (`ddy[c]`), f32 bits, plus a bias added to the computed level
    /// (`None` for no bias). For implicit LOD the VM computes the
    /// gradients from the quad.
    Gradient {
        ddx: [&'a [u32]; 3],
        ddy: [&'a [u32]; 3],
        bias: Option<&'a [u32]>,
    },
}

/// One `textureSample*` over a warp.
#[derive(Clone, Copy, Debug)]
pub struct SampleRequest<'a> {
    /// Index into `Program::textures`.
    pub texture: u32,
    /// Index into `Program::samplers`.
    pub sampler: u32,
    /// Lanes to compute (active and helper lanes).
    pub mask: u64,
    /// Coordinates, f32 bits; `coords[c]` for `c >= dim.coords()` is unused
    /// (an empty slice).
    pub coords: [&'a [u32]; 3],
    /// The array layer for arrayed textures (i32 or u32 bits, as declared
    /// by `array_index_signed`), before clamping.
    pub array_index: Option<&'a [u32]>,
    pub array_index_signed: bool,
    /// The reference of `textureSampleCompare*`, f32 bits.
    pub depth_ref: Option<&'a [u32]>,
    pub lod: Lod<'a>,
    /// The constant texel offset (`offset` argument), zeros if none.
    pub offset: [i32; 3],
    /// `textureGather*`: component `c` of the four texels of the linear
    /// footprint at level 0 (see [`crate::bytecode::ImageOp::Sample`]);
    /// `lod` is then level 0 and the sampler's filters do not matter.
    pub gather: Option<u8>,
}

/// One `textureLoad` over a warp.
#[derive(Clone, Copy, Debug)]
pub struct LoadRequest<'a> {
    pub texture: u32,
    pub mask: u64,
    /// Integer texel coordinates (i32 or u32 bits, per `coords_signed`).
    pub coords: [&'a [u32]; 3],
    pub coords_signed: bool,
    pub array_index: Option<&'a [u32]>,
    /// The mip level (`None` for storage textures), i32/u32 bits like `coords`.
    pub level: Option<&'a [u32]>,
    /// The sample index of multisampled textures.
    pub sample: Option<&'a [u32]>,
}

/// One `textureStore` over a warp (lanes in lane order).
#[derive(Clone, Copy, Debug)]
pub struct StoreRequest<'a> {
    pub texture: u32,
    pub mask: u64,
    pub coords: [&'a [u32]; 3],
    pub coords_signed: bool,
    pub array_index: Option<&'a [u32]>,
    /// The texel to write: four components in the format's scalar kind.
    pub value: [&'a [u32]; 4],
}

/// `textureDimensions`, `textureNumLevels`, `textureNumLayers`, `textureNumSamples`.
#[derive(Clone, Copy, PartialEq, Eq, Debug)]
pub enum Query {
    /// Width, height, depth of `level` (components past the texture's
    /// dimensionality are 1).
    Size {
        level: u32,
    },
    NumLevels,
    NumLayers,
    NumSamples,
}

/// Error from a texture unit: the instruction traps with this message
/// (a binding the runtime cannot serve, never an out-of-range coordinate,
/// which WGSL defines).
#[derive(Clone, PartialEq, Eq, Debug)]
pub struct TextureError(pub String);

/// Fixed-function texturing, implemented by the runtime.
///
/// Results for out-of-range loads and stores follow WGSL's robust rules:
/// a load outside the texture returns any texel of it (wgsim returns the
/// clamped texel) and a store outside it is dropped.
pub trait TextureUnit: Sync {
    /// `out[c][l]`: component `c` (RGBA; depth textures return the depth or
    /// the comparison result in component 0) for lane `l` in `mask`, f32
    /// bits for float textures, i32/u32 bits for integer ones.
    fn sample(&self, req: &SampleRequest, out: [&mut [u32]; 4]) -> Result<(), TextureError>;
    /// `out[c][l]` like [`TextureUnit::sample`], in the texture's scalar kind.
    fn load(&self, req: &LoadRequest, out: [&mut [u32]; 4]) -> Result<(), TextureError>;
    fn store(&self, req: &StoreRequest) -> Result<(), TextureError>;
    /// A query's value (uniform across the warp).
    fn query(&self, texture: u32, query: Query) -> Result<[u32; 3], TextureError>;
    /// What `texture` is bound to, the same number for every binding of
    /// the same texels (the race checker's name for them); `None`: unknown.
    fn identity(&self, _texture: u32) -> Option<usize> {
        None
    }
}

/// The texture unit of programs that use no textures: every call is an error.
pub struct NoTextures;

impl TextureUnit for NoTextures {
    fn sample(&self, _: &SampleRequest, _: [&mut [u32]; 4]) -> Result<(), TextureError> {
        Err(TextureError("no textures are bound".into()))
    }
    fn load(&self, _: &LoadRequest, _: [&mut [u32]; 4]) -> Result<(), TextureError> {
        Err(TextureError("no textures are bound".into()))
    }
    fn store(&self, _: &StoreRequest) -> Result<(), TextureError> {
        Err(TextureError("no textures are bound".into()))
    }
    fn query(&self, _: u32, _: Query) -> Result<[u32; 3], TextureError> {
        Err(TextureError("no textures are bound".into()))
    }
}
