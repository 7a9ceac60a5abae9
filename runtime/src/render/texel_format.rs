//! The texel formats of render attachments and how a fragment's output
//! becomes their bytes (WebGPU "Texture Formats",
//! <https://www.w3.org/TR/webgpu/#texture-formats>; Vulkan "Fixed-Point
//! Data Conversions" and "sRGB"): [`ColorFormat`] with its per-format
//! [`Codec`] (the encode and decode functions output merging calls per
//! sample), and [`DepthFormat`] with depth quantisation.
//!
//! A colour texel is WebGPU's standard byte layout of its format
//! (little-endian components in the order the format's name gives them,
//! the layout `textureLoad` and buffer copies see).
//!
//! **Conversions** follow Vulkan's "Fixed-Point Data Conversions" and
//! "sRGB" sections and WebGPU's texel conversions:
//!
//! - unorm: NaN to 0, clamp to `[0, 1]`, `floor(c * (2^b - 1) + 0.5)`;
//!   back as `c / (2^b - 1)`;
//! - sRGB: the linear value goes through the sRGB transfer function
//!   (computed in `f64`, well inside Vulkan's tolerance), then unorm; back
//!   through the inverse function (a 256-entry table computed in `f64`);
//! - float16: `half`'s conversion, round to nearest even, overflow to
//!   infinity, NaN stays NaN; float32 components are the bits;
//! - integer formats take the shader's `u32`/`i32` bits cast to the
//!   narrower component (its low bits), as Vulkan converts integer clear
//!   values (a fragment output outside the component's range is undefined
//!   in Vulkan).
//!
//! Components a format lacks read as `0` (green, blue) and `1` (alpha).

use crate::error::RuntimeError;
use std::sync::OnceLock;
use wgpu_types::TextureFormat;

/// The largest texel of a supported colour format, in bytes (`rgba32float`).
pub const MAX_TEXEL_SIZE: usize = 16;

/// A colour format wgsim can render to, with its byte layout.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub enum ColorFormat {
    /// WebGPU `rgba8unorm`.
    Rgba8Unorm,
    /// WebGPU `rgba8unorm-srgb`.
    Rgba8UnormSrgb,
    /// WebGPU `bgra8unorm`.
    Bgra8Unorm,
    /// WebGPU `bgra8unorm-srgb`.
    Bgra8UnormSrgb,
    /// WebGPU `rgba16float`.
    Rgba16Float,
    /// WebGPU `rgba32float`.
    Rgba32Float,
    /// WebGPU `r32float`.
    R32Float,
    /// WebGPU `rg32float`.
    Rg32Float,
    /// WebGPU `r8unorm`.
    R8Unorm,
    /// WebGPU `rg8unorm`.
    Rg8Unorm,
    /// WebGPU `rgba8uint`.
    Rgba8Uint,
    /// WebGPU `rgba8sint`.
    Rgba8Sint,
    /// WebGPU `rgba16uint`.
    Rgba16Uint,
    /// WebGPU `r32uint`.
    R32Uint,
    /// WebGPU `r32sint`.
    R32Sint,
}

/// How a format's components are stored and read.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub enum ComponentType {
    /// Unsigned normalized (`*unorm`).
    Unorm,
    /// Unsigned normalized with the sRGB transfer function on colour
    /// (alpha is plain unorm).
    UnormSrgb,
    /// IEEE binary16 or binary32.
    Float,
    /// Unsigned integer.
    Uint,
    /// Signed integer.
    Sint,
}

/// Every supported colour format, in declaration order (the index of a
/// format in this list is its discriminant).
const ALL_FORMATS: [ColorFormat; 15] = [
    ColorFormat::Rgba8Unorm,
    ColorFormat::Rgba8UnormSrgb,
    ColorFormat::Bgra8Unorm,
    ColorFormat::Bgra8UnormSrgb,
    ColorFormat::Rgba16Float,
    ColorFormat::Rgba32Float,
    ColorFormat::R32Float,
    ColorFormat::Rg32Float,
    ColorFormat::R8Unorm,
    ColorFormat::Rg8Unorm,
    ColorFormat::Rgba8Uint,
    ColorFormat::Rgba8Sint,
    ColorFormat::Rgba16Uint,
    ColorFormat::R32Uint,
    ColorFormat::R32Sint,
];

/// One texel's bytes, as [`encode`] returns them.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct Texel {
    bytes: [u8; MAX_TEXEL_SIZE],
    len: u8,
}

impl Texel {
    /// The texel's bytes (as many as the format's texel size).
    pub fn as_bytes(&self) -> &[u8] {
        &self.bytes[..self.len as usize]
    }
}

/// Shader output bits to one texel's bytes.
pub type EncodeFn = fn([u32; 4], &mut [u8]);

/// One texel's bytes to RGBA values.
pub type DecodeFn = fn(&[u8]) -> [f32; 4];

/// A format's conversions as plain functions, chosen once so that a hot
/// loop calls them without matching on the format.
#[derive(Clone, Copy, Debug)]
pub struct Codec {
    /// Shader output bits to texel bytes (`out` is exactly one texel).
    pub encode: EncodeFn,
    /// Texel bytes to RGBA values (sRGB decoded to linear).
    pub decode: DecodeFn,
    /// Bytes per texel.
    pub texel_size: usize,
}

/// [`ColorFormat::encode_into`] for the format at index `F` of
/// [`ALL_FORMATS`] (the match folds away).
fn encode_as<const F: usize>(bits: [u32; 4], out: &mut [u8]) {
    ALL_FORMATS[F].encode_into(bits, out)
}

/// [`ColorFormat::decode`] for the format at index `F` of [`ALL_FORMATS`].
fn decode_as<const F: usize>(bytes: &[u8]) -> [f32; 4] {
    ALL_FORMATS[F].decode(bytes)
}

/// The codecs of [`ALL_FORMATS`], in order.
const CODECS: [(EncodeFn, DecodeFn); 15] = [
    (encode_as::<0>, decode_as::<0>),
    (encode_as::<1>, decode_as::<1>),
    (encode_as::<2>, decode_as::<2>),
    (encode_as::<3>, decode_as::<3>),
    (encode_as::<4>, decode_as::<4>),
    (encode_as::<5>, decode_as::<5>),
    (encode_as::<6>, decode_as::<6>),
    (encode_as::<7>, decode_as::<7>),
    (encode_as::<8>, decode_as::<8>),
    (encode_as::<9>, decode_as::<9>),
    (encode_as::<10>, decode_as::<10>),
    (encode_as::<11>, decode_as::<11>),
    (encode_as::<12>, decode_as::<12>),
    (encode_as::<13>, decode_as::<13>),
    (encode_as::<14>, decode_as::<14>),
];

/// `c` as an 8-bit unorm: NaN to 0, clamped, `floor(c * 255 + 0.5)`.
pub fn unorm8(c: f32) -> u8 {
    let c = if c.is_nan() { 0.0 } else { c.clamp(0.0, 1.0) };
    (c * 255.0 + 0.5).floor() as u8
}

/// The sRGB transfer function (Vulkan "sRGB EOTF" inverse): linear `c` in
/// `[0, 1]` to its non-linear encoding, in `f64`.
pub fn linear_to_srgb(c: f64) -> f64 {
    if c <= 0.0031308 {
        12.92 * c
    } else {
        1.055 * c.powf(1.0 / 2.4) - 0.055
    }
}

/// The sRGB EOTF: non-linear `c` in `[0, 1]` to linear, in `f64`.
pub fn srgb_to_linear(c: f64) -> f64 {
    if c <= 0.04045 {
        c / 12.92
    } else {
        ((c + 0.055) / 1.055).powf(2.4)
    }
}

/// Linear `c` as an 8-bit sRGB value: NaN to 0, clamped, transfer
/// function, then unorm rounding.
pub fn srgb8(c: f32) -> u8 {
    let c = if c.is_nan() { 0.0 } else { c.clamp(0.0, 1.0) };
    (linear_to_srgb(c as f64) * 255.0 + 0.5).floor() as u8
}

/// The linear value of each 8-bit sRGB code.
fn srgb_table() -> &'static [f32; 256] {
    static TABLE: OnceLock<[f32; 256]> = OnceLock::new();
    TABLE.get_or_init(|| std::array::from_fn(|i| srgb_to_linear(i as f64 / 255.0) as f32))
}

/// An 8-bit sRGB code decoded to linear.
fn srgb8_decode(b: u8) -> f32 {
    srgb_table()[b as usize]
}

/// An 8-bit unorm code as a float.
fn unorm8_decode(b: u8) -> f32 {
    b as f32 / 255.0
}

/// `bits` (an `f32`) as IEEE binary16 bits.
fn half_bits(bits: u32) -> u16 {
    half::f16::from_f32(f32::from_bits(bits)).to_bits()
}

/// Little-endian `u16` at component `i`.
fn le16(bytes: &[u8], i: usize) -> u16 {
    u16::from_le_bytes([bytes[2 * i], bytes[2 * i + 1]])
}

/// Little-endian `u32` at component `i`.
fn le32(bytes: &[u8], i: usize) -> u32 {
    u32::from_le_bytes([
        bytes[4 * i],
        bytes[4 * i + 1],
        bytes[4 * i + 2],
        bytes[4 * i + 3],
    ])
}

impl ColorFormat {
    /// The wgsim format of `format`, or an error naming it.
    pub fn from_texture_format(format: TextureFormat) -> Result<ColorFormat, RuntimeError> {
        use TextureFormat as T;
        Ok(match format {
            T::Rgba8Unorm => ColorFormat::Rgba8Unorm,
            T::Rgba8UnormSrgb => ColorFormat::Rgba8UnormSrgb,
            T::Bgra8Unorm => ColorFormat::Bgra8Unorm,
            T::Bgra8UnormSrgb => ColorFormat::Bgra8UnormSrgb,
            T::Rgba16Float => ColorFormat::Rgba16Float,
            T::Rgba32Float => ColorFormat::Rgba32Float,
            T::R32Float => ColorFormat::R32Float,
            T::Rg32Float => ColorFormat::Rg32Float,
            T::R8Unorm => ColorFormat::R8Unorm,
            T::Rg8Unorm => ColorFormat::Rg8Unorm,
            T::Rgba8Uint => ColorFormat::Rgba8Uint,
            T::Rgba8Sint => ColorFormat::Rgba8Sint,
            T::Rgba16Uint => ColorFormat::Rgba16Uint,
            T::R32Uint => ColorFormat::R32Uint,
            T::R32Sint => ColorFormat::R32Sint,
            other => {
                return Err(RuntimeError::Render {
                    message: format!(
                        "colour attachment format {other:?} is not supported (supported: {})",
                        ALL_FORMATS
                            .map(|f| format!("{:?}", f.texture_format()))
                            .join(", ")
                    ),
                })
            }
        })
    }

    /// The wgpu-types name of this format.
    pub fn texture_format(self) -> TextureFormat {
        use TextureFormat as T;
        match self {
            ColorFormat::Rgba8Unorm => T::Rgba8Unorm,
            ColorFormat::Rgba8UnormSrgb => T::Rgba8UnormSrgb,
            ColorFormat::Bgra8Unorm => T::Bgra8Unorm,
            ColorFormat::Bgra8UnormSrgb => T::Bgra8UnormSrgb,
            ColorFormat::Rgba16Float => T::Rgba16Float,
            ColorFormat::Rgba32Float => T::Rgba32Float,
            ColorFormat::R32Float => T::R32Float,
            ColorFormat::Rg32Float => T::Rg32Float,
            ColorFormat::R8Unorm => T::R8Unorm,
            ColorFormat::Rg8Unorm => T::Rg8Unorm,
            ColorFormat::Rgba8Uint => T::Rgba8Uint,
            ColorFormat::Rgba8Sint => T::Rgba8Sint,
            ColorFormat::Rgba16Uint => T::Rgba16Uint,
            ColorFormat::R32Uint => T::R32Uint,
            ColorFormat::R32Sint => T::R32Sint,
        }
    }

    /// Number of components (1, 2 or 4).
    pub fn channels(self) -> usize {
        match self {
            ColorFormat::R32Float
            | ColorFormat::R8Unorm
            | ColorFormat::R32Uint
            | ColorFormat::R32Sint => 1,
            ColorFormat::Rg32Float | ColorFormat::Rg8Unorm => 2,
            _ => 4,
        }
    }

    /// Bytes per component.
    pub fn component_size(self) -> usize {
        match self {
            ColorFormat::Rgba16Float | ColorFormat::Rgba16Uint => 2,
            ColorFormat::Rgba32Float
            | ColorFormat::R32Float
            | ColorFormat::Rg32Float
            | ColorFormat::R32Uint
            | ColorFormat::R32Sint => 4,
            _ => 1,
        }
    }

    /// Bytes per texel.
    pub fn texel_size(self) -> usize {
        self.channels() * self.component_size()
    }

    /// How the components are stored.
    pub fn component_type(self) -> ComponentType {
        match self {
            ColorFormat::Rgba8Unorm
            | ColorFormat::Bgra8Unorm
            | ColorFormat::R8Unorm
            | ColorFormat::Rg8Unorm => ComponentType::Unorm,
            ColorFormat::Rgba8UnormSrgb | ColorFormat::Bgra8UnormSrgb => ComponentType::UnormSrgb,
            ColorFormat::Rgba16Float
            | ColorFormat::Rgba32Float
            | ColorFormat::R32Float
            | ColorFormat::Rg32Float => ComponentType::Float,
            ColorFormat::Rgba8Uint | ColorFormat::Rgba16Uint | ColorFormat::R32Uint => {
                ComponentType::Uint
            }
            ColorFormat::Rgba8Sint | ColorFormat::R32Sint => ComponentType::Sint,
        }
    }

    /// Whether the format holds integers (cannot be blended or resolved).
    pub fn is_integer(self) -> bool {
        matches!(
            self.component_type(),
            ComponentType::Uint | ComponentType::Sint
        )
    }

    /// Whether values are normalized to `[0, 1]` (blend inputs are clamped).
    pub fn is_unorm(self) -> bool {
        matches!(
            self.component_type(),
            ComponentType::Unorm | ComponentType::UnormSrgb
        )
    }

    /// Byte offset of RGBA component `c` (`c < channels()`) in a texel.
    pub fn component_offset(self, c: usize) -> usize {
        let position = match (self, c) {
            (ColorFormat::Bgra8Unorm | ColorFormat::Bgra8UnormSrgb, 0) => 2,
            (ColorFormat::Bgra8Unorm | ColorFormat::Bgra8UnormSrgb, 2) => 0,
            _ => c,
        };
        position * self.component_size()
    }

    /// This format's conversions as plain functions.
    pub fn codec(self) -> Codec {
        let (encode, decode) = CODECS[self as usize];
        Codec {
            encode,
            decode,
            texel_size: self.texel_size(),
        }
    }

    /// Encode shader output `bits` (`f32` bits for float and normalized
    /// formats, `u32`/`i32` for integer ones) into `out`, one texel.
    pub fn encode_into(self, bits: [u32; 4], out: &mut [u8]) {
        let f = bits.map(f32::from_bits);
        match self {
            ColorFormat::Rgba8Unorm => {
                for c in 0..4 {
                    out[c] = unorm8(f[c]);
                }
            }
            ColorFormat::Rgba8UnormSrgb => {
                for c in 0..3 {
                    out[c] = srgb8(f[c]);
                }
                out[3] = unorm8(f[3]);
            }
            ColorFormat::Bgra8Unorm => {
                out[0] = unorm8(f[2]);
                out[1] = unorm8(f[1]);
                out[2] = unorm8(f[0]);
                out[3] = unorm8(f[3]);
            }
            ColorFormat::Bgra8UnormSrgb => {
                out[0] = srgb8(f[2]);
                out[1] = srgb8(f[1]);
                out[2] = srgb8(f[0]);
                out[3] = unorm8(f[3]);
            }
            ColorFormat::Rgba16Float => {
                for c in 0..4 {
                    out[2 * c..2 * c + 2].copy_from_slice(&half_bits(bits[c]).to_le_bytes());
                }
            }
            ColorFormat::Rgba32Float | ColorFormat::R32Float | ColorFormat::Rg32Float => {
                for c in 0..self.channels() {
                    out[4 * c..4 * c + 4].copy_from_slice(&bits[c].to_le_bytes());
                }
            }
            ColorFormat::R8Unorm => out[0] = unorm8(f[0]),
            ColorFormat::Rg8Unorm => {
                out[0] = unorm8(f[0]);
                out[1] = unorm8(f[1]);
            }
            ColorFormat::Rgba8Uint | ColorFormat::Rgba8Sint => {
                for c in 0..4 {
                    out[c] = bits[c] as u8;
                }
            }
            ColorFormat::Rgba16Uint => {
                for c in 0..4 {
                    out[2 * c..2 * c + 2].copy_from_slice(&(bits[c] as u16).to_le_bytes());
                }
            }
            ColorFormat::R32Uint | ColorFormat::R32Sint => {
                out[..4].copy_from_slice(&bits[0].to_le_bytes())
            }
        }
    }

    /// Decode one texel to RGBA: normalized and float formats as values
    /// (sRGB decoded to linear), integer formats as the integers' values.
    pub fn decode(self, bytes: &[u8]) -> [f32; 4] {
        match self {
            ColorFormat::Rgba8Unorm => [0, 1, 2, 3].map(|c| unorm8_decode(bytes[c])),
            ColorFormat::Rgba8UnormSrgb => [
                srgb8_decode(bytes[0]),
                srgb8_decode(bytes[1]),
                srgb8_decode(bytes[2]),
                unorm8_decode(bytes[3]),
            ],
            ColorFormat::Bgra8Unorm => [2, 1, 0, 3].map(|c| unorm8_decode(bytes[c])),
            ColorFormat::Bgra8UnormSrgb => [
                srgb8_decode(bytes[2]),
                srgb8_decode(bytes[1]),
                srgb8_decode(bytes[0]),
                unorm8_decode(bytes[3]),
            ],
            ColorFormat::Rgba16Float => {
                [0, 1, 2, 3].map(|c| half::f16::from_bits(le16(bytes, c)).to_f32())
            }
            ColorFormat::Rgba32Float => [0, 1, 2, 3].map(|c| f32::from_bits(le32(bytes, c))),
            ColorFormat::R32Float => [f32::from_bits(le32(bytes, 0)), 0.0, 0.0, 1.0],
            ColorFormat::Rg32Float => [
                f32::from_bits(le32(bytes, 0)),
                f32::from_bits(le32(bytes, 1)),
                0.0,
                1.0,
            ],
            ColorFormat::R8Unorm => [unorm8_decode(bytes[0]), 0.0, 0.0, 1.0],
            ColorFormat::Rg8Unorm => [unorm8_decode(bytes[0]), unorm8_decode(bytes[1]), 0.0, 1.0],
            ColorFormat::Rgba8Uint => [0, 1, 2, 3].map(|c| bytes[c] as f32),
            ColorFormat::Rgba8Sint => [0, 1, 2, 3].map(|c| bytes[c] as i8 as f32),
            ColorFormat::Rgba16Uint => [0, 1, 2, 3].map(|c| le16(bytes, c) as f32),
            ColorFormat::R32Uint => [le32(bytes, 0) as f32, 0.0, 0.0, 1.0],
            ColorFormat::R32Sint => [le32(bytes, 0) as i32 as f32, 0.0, 0.0, 1.0],
        }
    }

    /// The shader-output bits that store clear value `color` (WebGPU's
    /// `GPUColor`, `f64`): `f32` bits for float and normalized formats;
    /// for integer formats each value truncated toward zero and saturated
    /// to the component's range (NaN as 0).
    pub fn clear_bits(self, color: [f64; 4]) -> [u32; 4] {
        match self.component_type() {
            ComponentType::Unorm | ComponentType::UnormSrgb | ComponentType::Float => {
                color.map(|c| (c as f32).to_bits())
            }
            ComponentType::Uint => {
                let max = match self.component_size() {
                    1 => u8::MAX as f64,
                    2 => u16::MAX as f64,
                    _ => u32::MAX as f64,
                };
                color.map(|c| c.clamp(0.0, max) as u32)
            }
            ComponentType::Sint => {
                let (min, max) = match self.component_size() {
                    1 => (i8::MIN as f64, i8::MAX as f64),
                    _ => (i32::MIN as f64, i32::MAX as f64),
                };
                color.map(|c| c.clamp(min, max) as i32 as u32)
            }
        }
    }
}

/// Encode shader output `bits` as one texel of `format`.
pub fn encode(format: ColorFormat, bits: [u32; 4]) -> Texel {
    let mut texel = Texel {
        bytes: [0; MAX_TEXEL_SIZE],
        len: format.texel_size() as u8,
    };
    format.encode_into(bits, &mut texel.bytes);
    texel
}

/// Decode one texel of `format` (at least a texel of bytes) to RGBA.
pub fn decode(format: ColorFormat, bytes: &[u8]) -> Result<[f32; 4], RuntimeError> {
    if bytes.len() < format.texel_size() {
        return Err(RuntimeError::Render {
            message: format!(
                "a {:?} texel is {} bytes, got {}",
                format.texture_format(),
                format.texel_size(),
                bytes.len()
            ),
        });
    }
    Ok(format.decode(bytes))
}

/// A depth and/or stencil format.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub enum DepthFormat {
    /// WebGPU `depth16unorm`.
    Depth16Unorm,
    /// WebGPU `depth24plus`.
    Depth24Plus,
    /// WebGPU `depth24plus-stencil8`.
    Depth24PlusStencil8,
    /// WebGPU `depth32float`.
    Depth32Float,
    /// WebGPU `depth32float-stencil8`.
    Depth32FloatStencil8,
    /// WebGPU `stencil8`.
    Stencil8,
}

impl DepthFormat {
    /// The wgsim format of `format`, or an error naming it.
    pub fn from_texture_format(format: TextureFormat) -> Result<DepthFormat, RuntimeError> {
        use TextureFormat as T;
        Ok(match format {
            T::Depth16Unorm => DepthFormat::Depth16Unorm,
            T::Depth24Plus => DepthFormat::Depth24Plus,
            T::Depth24PlusStencil8 => DepthFormat::Depth24PlusStencil8,
            T::Depth32Float => DepthFormat::Depth32Float,
            T::Depth32FloatStencil8 => DepthFormat::Depth32FloatStencil8,
            T::Stencil8 => DepthFormat::Stencil8,
            other => {
                return Err(RuntimeError::Render {
                    message: format!(
                        "depth/stencil attachment format {other:?} is not supported (supported: \
                         Depth16Unorm, Depth24Plus, Depth24PlusStencil8, Depth32Float, \
                         Depth32FloatStencil8, Stencil8)"
                    ),
                })
            }
        })
    }

    /// The wgpu-types name of this format.
    pub fn texture_format(self) -> TextureFormat {
        match self {
            DepthFormat::Depth16Unorm => TextureFormat::Depth16Unorm,
            DepthFormat::Depth24Plus => TextureFormat::Depth24Plus,
            DepthFormat::Depth24PlusStencil8 => TextureFormat::Depth24PlusStencil8,
            DepthFormat::Depth32Float => TextureFormat::Depth32Float,
            DepthFormat::Depth32FloatStencil8 => TextureFormat::Depth32FloatStencil8,
            DepthFormat::Stencil8 => TextureFormat::Stencil8,
        }
    }

    /// Whether the format has a depth aspect.
    pub fn has_depth(self) -> bool {
        self != DepthFormat::Stencil8
    }

    /// Whether the format has a stencil aspect.
    pub fn has_stencil(self) -> bool {
        matches!(
            self,
            DepthFormat::Depth24PlusStencil8
                | DepthFormat::Depth32FloatStencil8
                | DepthFormat::Stencil8
        )
    }

    /// Bits of a fixed-point depth aspect (`None` for float depth and for
    /// `stencil8`). `depth24plus` is stored as 24-bit unorm here; WebGPU
    /// lets an implementation choose (lavapipe may use another layout,
    /// such as 32-bit float).
    pub fn unorm_bits(self) -> Option<u32> {
        match self {
            DepthFormat::Depth16Unorm => Some(16),
            DepthFormat::Depth24Plus | DepthFormat::Depth24PlusStencil8 => Some(24),
            _ => None,
        }
    }

    /// `z` (in `[0, 1]`) as the format stores it: fixed-point formats
    /// `round(z * (2^b - 1)) / (2^b - 1)` (computed in `f64`), float
    /// formats unchanged. NaN is stored as 0.
    pub fn quantise(self, z: f32) -> f32 {
        let z = if z.is_nan() { 0.0 } else { z };
        match self.unorm_bits() {
            Some(bits) => {
                let max = ((1u32 << bits) - 1) as f64;
                let z = (z as f64).clamp(0.0, 1.0);
                ((z * max + 0.5).floor() / max) as f32
            }
            None => z,
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use proptest::prelude::*;

    /// `f32` values as shader output bits.
    fn bits(v: [f32; 4]) -> [u32; 4] {
        v.map(f32::to_bits)
    }

    fn enc(format: ColorFormat, v: [f32; 4]) -> Vec<u8> {
        encode(format, bits(v)).as_bytes().to_vec()
    }

    #[test]
    fn unorm8_rounds_to_nearest_clamps_and_maps_nan_to_zero() {
        assert_eq!(unorm8(0.0), 0);
        assert_eq!(unorm8(1.0), 255);
        // 0.5 * 255 + 0.5 = 128.0
        assert_eq!(unorm8(0.5), 128);
        // 0.2 * 255 + 0.5 = 51.5 -> 51
        assert_eq!(unorm8(0.2), 51);
        assert_eq!(unorm8(1.5 / 255.0), 2);
        assert_eq!(unorm8(0.5 / 255.0 - 1e-6), 0);
        assert_eq!(unorm8(-3.0), 0);
        assert_eq!(unorm8(7.0), 255);
        assert_eq!(unorm8(f32::NAN), 0);
        assert_eq!(unorm8(f32::INFINITY), 255);
        assert_eq!(unorm8(f32::NEG_INFINITY), 0);
    }

    #[test]
    fn srgb8_matches_hand_computed_codes() {
        // 1.055 * 0.5^(1/2.4) - 0.055 = 0.735357; * 255 = 187.516 -> 188
        assert_eq!(srgb8(0.5), 188);
        // 0.2 -> 0.484529 * 255 = 123.555 -> 124
        assert_eq!(srgb8(0.2), 124);
        // linear segment: 12.92 * 0.001 * 255 = 3.2946 -> 3
        assert_eq!(srgb8(0.001), 3);
        // the knee: 12.92 * 0.0031308 = 0.04045; * 255 = 10.31 -> 10
        assert_eq!(srgb8(0.0031308), 10);
        assert_eq!(srgb8(0.25), 137);
        assert_eq!(srgb8(0.75), 225);
        assert_eq!(srgb8(1.0), 255);
        assert_eq!(srgb8(0.0), 0);
        assert_eq!(srgb8(f32::NAN), 0);
        assert_eq!(srgb8(2.0), 255);
        assert_eq!(srgb8(-1.0), 0);
    }

    #[test]
    fn srgb_decodes_to_linear() {
        // ((188/255 + 0.055) / 1.055)^2.4 = 0.502886
        let cases = [
            (188u8, 0.502_886_458_f64),
            (128, 0.215_860_5),
            (10, 0.003_035_27),
            (64, 0.051_269_46),
        ];
        for (code, linear) in cases {
            let v = decode(ColorFormat::Rgba8UnormSrgb, &[code, code, code, code]).unwrap();
            assert!((v[0] as f64 - linear).abs() < 1e-6, "{code}: {}", v[0]);
            // alpha is plain unorm
            assert_eq!(v[3], code as f32 / 255.0);
        }
        assert_eq!(
            decode(ColorFormat::Rgba8UnormSrgb, &[255; 4]).unwrap(),
            [1.0; 4]
        );
        assert_eq!(
            decode(ColorFormat::Rgba8UnormSrgb, &[0; 4]).unwrap(),
            [0.0; 4]
        );
    }

    #[test]
    fn rgba8unorm_and_srgb_bytes() {
        assert_eq!(
            enc(ColorFormat::Rgba8Unorm, [0.5, 1.0, 0.0, 0.2]),
            [128, 255, 0, 51]
        );
        assert_eq!(
            enc(ColorFormat::Rgba8Unorm, [f32::NAN, -1.0, 2.0, 1.0 / 255.0]),
            [0, 0, 255, 1]
        );
        // colour through the transfer function, alpha linear
        assert_eq!(
            enc(ColorFormat::Rgba8UnormSrgb, [0.5, 0.2, 1.0, 0.5]),
            [188, 124, 255, 128]
        );
    }

    #[test]
    fn bgra_formats_swizzle() {
        assert_eq!(
            enc(ColorFormat::Bgra8Unorm, [1.0, 0.5, 0.0, 0.2]),
            [0, 128, 255, 51]
        );
        assert_eq!(
            enc(ColorFormat::Bgra8UnormSrgb, [0.5, 0.0, 0.2, 1.0]),
            [124, 0, 188, 255]
        );
        assert_eq!(
            decode(ColorFormat::Bgra8Unorm, &[0, 51, 255, 128]).unwrap(),
            [1.0, 0.2, 0.0, 128.0 / 255.0]
        );
        assert_eq!(ColorFormat::Bgra8Unorm.component_offset(0), 2);
        assert_eq!(ColorFormat::Bgra8Unorm.component_offset(2), 0);
        assert_eq!(ColorFormat::Rgba16Float.component_offset(3), 6);
    }

    #[test]
    fn rgba16float_rounds_to_nearest_even_and_overflows_to_infinity() {
        let one_plus_half_ulp = 1.0 + f32::powi(2.0, -11); // tie -> even (1.0)
        let one_plus_three_half_ulps = 1.0 + 3.0 * f32::powi(2.0, -11); // tie -> 1 + 2^-9
        let b = enc(
            ColorFormat::Rgba16Float,
            [1.0, one_plus_half_ulp, one_plus_three_half_ulps, -2.0],
        );
        assert_eq!(b, [0x00, 0x3C, 0x00, 0x3C, 0x02, 0x3C, 0x00, 0xC0]);
        // 65504 is the largest half; 65520 is the tie with 65536 -> infinity
        let b = enc(ColorFormat::Rgba16Float, [65504.0, 65520.0, -1e6, 65519.0]);
        assert_eq!(b, [0xFF, 0x7B, 0x00, 0x7C, 0x00, 0xFC, 0xFF, 0x7B]);
        // subnormals: 2^-24 is the smallest, 2^-25 is a tie with 0 -> 0
        let b = enc(
            ColorFormat::Rgba16Float,
            [
                f32::powi(2.0, -24),
                f32::powi(2.0, -25),
                1.5 * f32::powi(2.0, -25),
                0.0,
            ],
        );
        assert_eq!(b, [0x01, 0x00, 0x00, 0x00, 0x01, 0x00, 0x00, 0x00]);
        let b = enc(ColorFormat::Rgba16Float, [f32::NAN, 0.5, 0.0, 0.0]);
        let nan = u16::from_le_bytes([b[0], b[1]]);
        assert_eq!(nan & 0x7C00, 0x7C00);
        assert_ne!(nan & 0x03FF, 0);
        assert_eq!([b[2], b[3]], [0x00, 0x38]);
        let v = decode(
            ColorFormat::Rgba16Float,
            &[0x00, 0x3C, 0x00, 0xB8, 0x00, 0x7C, 0x01, 0x00],
        )
        .unwrap();
        assert_eq!(v, [1.0, -0.5, f32::INFINITY, f32::powi(2.0, -24)]);
    }

    #[test]
    fn float32_formats_store_the_bits() {
        let b = enc(ColorFormat::R32Float, [1.0, 9.0, 9.0, 9.0]);
        assert_eq!(b, [0x00, 0x00, 0x80, 0x3F]);
        let b = enc(ColorFormat::Rg32Float, [-2.0, 0.5, 9.0, 9.0]);
        assert_eq!(b, [0, 0, 0, 0xC0, 0, 0, 0, 0x3F]);
        let b = encode(
            ColorFormat::Rgba32Float,
            [0x7FC0_0001, 1, 0x8000_0000, 0x3F80_0000],
        );
        assert_eq!(
            b.as_bytes(),
            [0x01, 0x00, 0xC0, 0x7F, 1, 0, 0, 0, 0, 0, 0, 0x80, 0, 0, 0x80, 0x3F]
        );
        assert_eq!(
            decode(ColorFormat::R32Float, &b.as_bytes()[12..]).unwrap(),
            [1.0, 0.0, 0.0, 1.0]
        );
        assert_eq!(
            decode(ColorFormat::Rg32Float, &[0, 0, 0, 0xC0, 0, 0, 0, 0x3F]).unwrap(),
            [-2.0, 0.5, 0.0, 1.0]
        );
    }

    #[test]
    fn small_unorm_formats_fill_missing_components() {
        assert_eq!(enc(ColorFormat::R8Unorm, [0.5, 1.0, 1.0, 1.0]), [128]);
        assert_eq!(
            enc(ColorFormat::Rg8Unorm, [0.2, f32::NAN, 1.0, 1.0]),
            [51, 0]
        );
        assert_eq!(
            decode(ColorFormat::R8Unorm, &[51]).unwrap(),
            [0.2, 0.0, 0.0, 1.0]
        );
        assert_eq!(
            decode(ColorFormat::Rg8Unorm, &[255, 0]).unwrap(),
            [1.0, 0.0, 0.0, 1.0]
        );
    }

    #[test]
    fn integer_formats_keep_the_low_bits() {
        assert_eq!(
            encode(ColorFormat::Rgba8Uint, [1, 255, 300, 0xFFFF_FFFF]).as_bytes(),
            [1, 255, 44, 255]
        );
        assert_eq!(
            encode(
                ColorFormat::Rgba8Sint,
                [(-1i32) as u32, 127, (-128i32) as u32, 2]
            )
            .as_bytes(),
            [0xFF, 0x7F, 0x80, 2]
        );
        assert_eq!(
            encode(ColorFormat::Rgba16Uint, [70000, 1, 0xFFFF, 0]).as_bytes(),
            [0x70, 0x11, 1, 0, 0xFF, 0xFF, 0, 0]
        );
        assert_eq!(
            encode(ColorFormat::R32Uint, [0xDEAD_BEEF, 1, 2, 3]).as_bytes(),
            [0xEF, 0xBE, 0xAD, 0xDE]
        );
        assert_eq!(
            decode(ColorFormat::Rgba8Sint, &[0xFF, 0x7F, 0x80, 2]).unwrap(),
            [-1.0, 127.0, -128.0, 2.0]
        );
        assert_eq!(
            decode(ColorFormat::R32Sint, &[0xFE, 0xFF, 0xFF, 0xFF]).unwrap(),
            [-2.0, 0.0, 0.0, 1.0]
        );
        assert_eq!(
            decode(
                ColorFormat::Rgba16Uint,
                &[0x70, 0x11, 1, 0, 0xFF, 0xFF, 0, 0]
            )
            .unwrap(),
            [4464.0, 1.0, 65535.0, 0.0]
        );
    }

    #[test]
    fn depth_is_quantised_to_the_format() {
        // round(0.5 * 65535) = round(32767.5) = 32768
        assert_eq!(
            DepthFormat::Depth16Unorm.quantise(0.5),
            (32768.0f64 / 65535.0) as f32
        );
        assert_eq!(DepthFormat::Depth16Unorm.quantise(1.0), 1.0);
        assert_eq!(DepthFormat::Depth16Unorm.quantise(0.0), 0.0);
        // round(0.5 * 16777215) = 8388608
        assert_eq!(
            DepthFormat::Depth24Plus.quantise(0.5),
            (8388608.0f64 / 16777215.0) as f32
        );
        assert_eq!(
            DepthFormat::Depth24PlusStencil8.quantise(0.1),
            (1677722.0f64 / 16777215.0) as f32
        );
        assert_eq!(DepthFormat::Depth32Float.quantise(0.1), 0.1);
        assert_eq!(DepthFormat::Depth32Float.quantise(f32::NAN), 0.0);
        assert_eq!(DepthFormat::Depth16Unorm.quantise(f32::NAN), 0.0);
    }

    proptest! {
        #[test]
        fn unorm8_round_trips(code: u8) {
            prop_assert_eq!(unorm8(unorm8_decode(code)), code);
        }

        #[test]
        fn srgb8_round_trips(code: u8) {
            prop_assert_eq!(srgb8(srgb8_decode(code)), code);
        }

        #[test]
        fn quantised_depth_is_within_half_a_step(z in 0.0f32..=1.0) {
            let q = DepthFormat::Depth16Unorm.quantise(z);
            prop_assert!(((q - z).abs() as f64) <= 0.5 / 65535.0 + 1e-7);
            prop_assert!((q as f64 * 65535.0 - (q as f64 * 65535.0).round()).abs() < 0.01);
        }

        #[test]
        fn every_format_decodes_what_it_encodes_within_a_step(
            v in proptest::array::uniform4(0.0f32..=1.0)
        ) {
            for format in ALL_FORMATS.into_iter().filter(|f| !f.is_integer()) {
                let texel = encode(format, bits(v));
                let back = format.decode(texel.as_bytes());
                // unorm8 step 1/255; half ulp near 1 is 2^-11; sRGB near 1
                // steps about 0.0089 linear per code.
                let tolerance = match format.component_type() {
                    ComponentType::UnormSrgb => 0.0046,
                    ComponentType::Unorm => 0.5 / 255.0 + 1e-6,
                    _ => 0.00049,
                };
                for c in 0..format.channels() {
                    prop_assert!((back[c] - v[c]).abs() <= tolerance, "{:?} {} {} {}", format, c, v[c], back[c]);
                }
                let codec = format.codec();
                let mut out = [0u8; MAX_TEXEL_SIZE];
                (codec.encode)(bits(v), &mut out);
                prop_assert_eq!(&out[..codec.texel_size], texel.as_bytes());
                prop_assert_eq!((codec.decode)(&out), back);
            }
        }
    }
}
