//! The texture unit: textures, samplers and fixed-function texel filtering.
//!
//! A [`Texture`] holds texel data for every mip level and array layer in
//! WebGPU's byte layout of its format, in atomic words so that storage
//! writes from several threads are sound. A [`Sampler`] is WebGPU's
//! `GPUSamplerDescriptor`. [`TextureBindings`] binds textures and samplers
//! to a program's texture and sampler slots and implements the VM's
//! [`wgsim_vm::texture::TextureUnit`].
//!
//! Sampling follows the Vulkan specification's chapter "Image Operations"
//! (<https://registry.khronos.org/vulkan/specs/latest/html/vkspec.html#textures>):
//!
//! - `format`: texel formats, decoding to RGBA (`(0, 0, 0, 1)` for missing
//!   components, sRGB decoded to linear) and encoding back.
//! - `memory`: the texture resource and its layout.
//! - `sampler`: sampler state and WebGPU's validation of it.
//! - `filter`: "Texel Coordinate Systems", "Scale Factor Operation, LOD
//!   Operation and Image Level(s) Selection", the wrapping operation,
//!   "Texel Filtering", "Texel Anisotropic Filtering", "Cube Map Face
//!   Selection and Transformations" and "Depth Compare Operation".
//! - `generate`: mip generation, PNG loading and procedural textures.
//! - `bindings`: views, binding validation against the shader's slots,
//!   and the [`wgsim_vm::texture::TextureUnit`] implementation.

#![deny(missing_docs)]

mod bindings;
pub(crate) use bindings::lane_int;
mod error;
mod filter;
mod format;
mod generate;
mod memory;
mod sampler;

pub use bindings::{BoundTexture, TextureBindings, TextureView};
pub use error::TextureError;
pub use filter::{select_cube_face, CubeFace};
pub use format::{is_supported, linear_to_srgb, srgb_to_linear, SampleType};
pub use memory::{Texture, TextureDescriptor};
pub use sampler::Sampler;
