//! The texture and sampler bindings a program declares
//! ([`super::Program::textures`], [`super::Program::samplers`]): what the
//! verifier checks image instructions against and what a texture unit
//! serves. The texture unit's module (`texture.rs`) re-exports them next to the texture unit's
//! interface.

use super::operand::ScalarKind;

/// Dimensionality of a texture binding as the shader declares it.
#[derive(Clone, Copy, PartialEq, Eq, Hash, Debug)]
pub enum ImageDim {
    D1,
    D2,
    D3,
    Cube,
}

impl ImageDim {
    /// Coordinate components a sample or load takes (a cube samples with a
    /// direction of three; a cube cannot be loaded).
    pub fn coords(self) -> u32 {
        match self {
            ImageDim::D1 => 1,
            ImageDim::D2 => 2,
            ImageDim::D3 | ImageDim::Cube => 3,
        }
    }
}

/// A storage texture's texel format (WGSL's storage texel formats).
#[derive(Clone, Copy, PartialEq, Eq, Hash, Debug)]
pub enum StorageFormat {
    Rgba8Unorm,
    Rgba8Snorm,
    Rgba8Uint,
    Rgba8Sint,
    Rgba16Uint,
    Rgba16Sint,
    Rgba16Float,
    R32Uint,
    R32Sint,
    R32Float,
    Rg32Uint,
    Rg32Sint,
    Rg32Float,
    Rgba32Uint,
    Rgba32Sint,
    Rgba32Float,
    Bgra8Unorm,
}

/// What kind of texture a binding is (naga's `ImageClass`).
#[derive(Clone, Copy, PartialEq, Eq, Hash, Debug)]
pub enum ImageClass {
    /// `texture_2d<f32>` and friends: texels read as `kind` (Float, Sint or Uint).
    Sampled {
        kind: ScalarKind,
        multisampled: bool,
    },
    /// `texture_depth_*`: one float component, compared by comparison samplers.
    Depth { multisampled: bool },
    /// `texture_storage_*<format, access>`.
    Storage {
        format: StorageFormat,
        read: bool,
        write: bool,
    },
}

/// A texture binding of a program (`Program::textures`).
#[derive(Clone, PartialEq, Debug)]
pub struct TextureSlot {
    /// `@group` and `@binding`.
    pub binding: (u32, u32),
    pub dim: ImageDim,
    pub arrayed: bool,
    pub class: ImageClass,
    /// The WGSL variable name and type, for messages (`albedo: texture_2d<f32>`).
    pub name: String,
    pub type_name: String,
}

/// A sampler binding of a program (`Program::samplers`).
#[derive(Clone, PartialEq, Debug)]
pub struct SamplerSlot {
    pub binding: (u32, u32),
    /// `sampler_comparison`.
    pub comparison: bool,
    pub name: String,
}
