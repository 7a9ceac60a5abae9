//! Render attachments (WebGPU "Render Pass Encoding",
//! <https://www.w3.org/TR/webgpu/#render-pass-encoder-creation>) and the
//! texel formats they hold.
//!
//! A [`ColorAttachment`] keeps every sample's texel in WebGPU's standard byte
//! layout of its format (little-endian components in the order the format's
//! name gives them, the layout `textureLoad` and buffer copies see), so a
//! finished attachment is texture level 0 without conversion. A
//! [`DepthStencilAttachment`] keeps its depth as `f32` already quantised to
//! the format and its stencil as `u8`.
//!
//! **Sample layout** (both kinds): pixel-major, row-major from the top row,
//! the samples of one pixel consecutive. Texel index
//! `(y * width + x) * samples + sample`; a colour texel starts at byte
//! `index * texel_size`.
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
use std::path::Path;
use std::sync::OnceLock;
use wgpu_types::{Color, LoadOp, StoreOp, TextureFormat};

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

/// Check an attachment's size and sample count.
fn check_extent(what: &str, width: u32, height: u32, samples: u32) -> Result<(), RuntimeError> {
    if width == 0 || height == 0 {
        return Err(RuntimeError::Render {
            message: format!("{what} of {width}x{height} pixels is empty"),
        });
    }
    // WebGPU allows 1 and 4; 2, 8 and 16 (Vulkan's other standard
    // patterns) are there for accuracy studies.
    if !matches!(samples, 1 | 2 | 4 | 8 | 16) {
        return Err(RuntimeError::Render {
            message: format!(
                "{what} with {samples} samples (1 or 4 as in WebGPU, or 2, 8, 16 for accuracy studies)"
            ),
        });
    }
    let texels = width as u64 * height as u64 * samples as u64;
    if texels > 1 << 28 {
        return Err(RuntimeError::Render {
            message: format!(
                "{what} of {width}x{height} pixels and {samples} samples is too large"
            ),
        });
    }
    Ok(())
}

/// An error for a texel outside an attachment.
fn out_of_bounds(
    x: u32,
    y: u32,
    sample: u32,
    width: u32,
    height: u32,
    samples: u32,
) -> RuntimeError {
    RuntimeError::Render {
        message: format!(
            "texel ({x}, {y}) sample {sample} is outside the {width}x{height} attachment with {samples} samples"
        ),
    }
}

/// Write `image` to `path` through a temporary file in the same directory,
/// renamed over `path` once complete.
fn save_atomically(
    path: &Path,
    image: impl FnOnce(&Path) -> Result<(), image::ImageError>,
) -> Result<(), RuntimeError> {
    let error = |message: String| RuntimeError::Output {
        path: path.display().to_string(),
        message,
    };
    let name = path
        .file_name()
        .ok_or_else(|| error("the path names no file".into()))?;
    let mut tmp_name = std::ffi::OsString::from(".");
    tmp_name.push(name);
    tmp_name.push(format!(".{}.tmp", std::process::id()));
    let tmp = path.with_file_name(tmp_name);
    if let Err(e) = image(&tmp) {
        let _ = std::fs::remove_file(&tmp);
        return Err(error(e.to_string()));
    }
    std::fs::rename(&tmp, path).map_err(|e| {
        let _ = std::fs::remove_file(&tmp);
        error(e.to_string())
    })
}

/// A colour attachment: every sample's texel in the format's byte layout
/// (see the module documentation for the sample layout).
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct ColorAttachment {
    format: ColorFormat,
    width: u32,
    height: u32,
    samples: u32,
    bytes: Vec<u8>,
}

impl ColorAttachment {
    /// A `width` x `height` attachment of `format` with `samples` samples
    /// per pixel (1 or 4), all bytes zero (transparent black, WebGPU's
    /// initial contents).
    pub fn new(
        format: TextureFormat,
        width: u32,
        height: u32,
        samples: u32,
    ) -> Result<ColorAttachment, RuntimeError> {
        let format = ColorFormat::from_texture_format(format)?;
        check_extent("a colour attachment", width, height, samples)?;
        let texels = width as usize * height as usize * samples as usize;
        Ok(ColorAttachment {
            format,
            width,
            height,
            samples,
            bytes: vec![0; texels * format.texel_size()],
        })
    }

    /// An attachment over existing texel `bytes` (for a `Load` of a
    /// texture's level 0), in the sample layout of the module
    /// documentation; an error when the length does not match.
    pub fn from_bytes(
        format: TextureFormat,
        width: u32,
        height: u32,
        samples: u32,
        bytes: Vec<u8>,
    ) -> Result<ColorAttachment, RuntimeError> {
        let mut att = ColorAttachment::new(format, width, height, samples)?;
        if bytes.len() != att.bytes.len() {
            return Err(RuntimeError::Render {
                message: format!(
                    "a {width}x{height} {format:?} attachment with {samples} samples needs {} \
                     bytes, got {}",
                    att.bytes.len(),
                    bytes.len()
                ),
            });
        }
        att.bytes = bytes;
        Ok(att)
    }

    /// The format.
    pub fn format(&self) -> ColorFormat {
        self.format
    }

    /// Width in pixels.
    pub fn width(&self) -> u32 {
        self.width
    }

    /// Height in pixels.
    pub fn height(&self) -> u32 {
        self.height
    }

    /// Samples per pixel.
    pub fn samples(&self) -> u32 {
        self.samples
    }

    /// Every texel, in the sample layout of the module documentation.
    pub fn bytes(&self) -> &[u8] {
        &self.bytes
    }

    /// Every texel, writable (the output merger's view).
    pub fn bytes_mut(&mut self) -> &mut [u8] {
        &mut self.bytes
    }

    /// The bytes, giving up the attachment (texture level 0).
    pub fn into_bytes(self) -> Vec<u8> {
        self.bytes
    }

    /// The texel index of `(x, y)`, `sample` (inside the attachment).
    pub fn index(&self, x: u32, y: u32, sample: u32) -> usize {
        (y as usize * self.width as usize + x as usize) * self.samples as usize + sample as usize
    }

    /// Fill every sample with `color` (converted as [`ColorFormat::clear_bits`]
    /// and encoded).
    pub fn clear(&mut self, color: [f64; 4]) {
        let texel = encode(self.format, self.format.clear_bits(color));
        for chunk in self.bytes.chunks_exact_mut(self.format.texel_size()) {
            chunk.copy_from_slice(texel.as_bytes());
        }
    }

    /// Apply a render pass's load op: clear to the colour, or keep the
    /// contents (`Load`; `DontCare` keeps them too).
    pub fn load(&mut self, op: LoadOp<Color>) {
        if let LoadOp::Clear(c) = op {
            self.clear([c.r, c.g, c.b, c.a]);
        }
    }

    /// Apply a render pass's store op: `Discard` leaves the attachment
    /// zeroed (what WebGPU reads from a discarded texture).
    pub fn store(&mut self, op: StoreOp) {
        if op == StoreOp::Discard {
            self.bytes.fill(0);
        }
    }

    /// The bytes of texel `(x, y)`, `sample`.
    pub fn texel(&self, x: u32, y: u32, sample: u32) -> Result<&[u8], RuntimeError> {
        if x >= self.width || y >= self.height || sample >= self.samples {
            return Err(out_of_bounds(
                x,
                y,
                sample,
                self.width,
                self.height,
                self.samples,
            ));
        }
        let size = self.format.texel_size();
        let start = self.index(x, y, sample) * size;
        Ok(&self.bytes[start..start + size])
    }

    /// Texel `(x, y)`, `sample`, decoded to RGBA (sRGB as linear).
    pub fn decode_texel(&self, x: u32, y: u32, sample: u32) -> Result<[f32; 4], RuntimeError> {
        Ok(self.format.decode(self.texel(x, y, sample)?))
    }

    /// The single-sample attachment holding each pixel's samples averaged
    /// (decoded values, sRGB in linear space, re-encoded). Integer formats
    /// cannot be resolved (WebGPU).
    pub fn resolve(&self) -> Result<ColorAttachment, RuntimeError> {
        if self.samples == 1 {
            return Ok(self.clone());
        }
        if self.format.is_integer() {
            return Err(RuntimeError::Render {
                message: format!(
                    "a multisampled {:?} attachment cannot be resolved (integer format)",
                    self.format.texture_format()
                ),
            });
        }
        let size = self.format.texel_size();
        let n = self.samples as usize;
        let mut out = Vec::with_capacity(self.bytes.len() / n);
        let mut texel = [0u8; MAX_TEXEL_SIZE];
        for pixel in self.bytes.chunks_exact(size * n) {
            let mut sum = [0f32; 4];
            for sample in pixel.chunks_exact(size) {
                let v = self.format.decode(sample);
                for c in 0..4 {
                    sum[c] += v[c];
                }
            }
            let mean = sum.map(|s| (s / n as f32).to_bits());
            self.format.encode_into(mean, &mut texel);
            out.extend_from_slice(&texel[..size]);
        }
        Ok(ColorAttachment {
            format: self.format,
            width: self.width,
            height: self.height,
            samples: 1,
            bytes: out,
        })
    }

    /// RGBA8 pixels for an image file, row-major from the top: 8-bit unorm
    /// components as they are (sRGB formats keep their encoded bytes, BGRA
    /// swizzled to RGBA), float formats clamped to `[0, 1]` then unorm8,
    /// integer formats saturated to 255; one-component formats as grey,
    /// two-component ones with blue 0; alpha 255 where the format has none.
    /// A multisampled attachment is resolved first (integer formats show
    /// sample 0).
    pub fn to_rgba8(&self) -> Vec<u8> {
        let resolved;
        let (att, step) = if self.samples == 1 {
            (self, 1)
        } else {
            match self.resolve() {
                Ok(r) => {
                    resolved = r;
                    (&resolved, 1)
                }
                Err(_) => (self, self.samples as usize),
            }
        };
        let size = att.format.texel_size();
        let channels = att.format.channels();
        let mut out = Vec::with_capacity(att.width as usize * att.height as usize * 4);
        for texel in att.bytes.chunks_exact(size).step_by(step) {
            let rgba: [u8; 4] = match att.format.component_type() {
                ComponentType::Unorm | ComponentType::UnormSrgb => {
                    let mut v = [0, 0, 0, 255];
                    for (c, out) in v.iter_mut().enumerate().take(channels) {
                        *out = texel[att.format.component_offset(c)];
                    }
                    v
                }
                ComponentType::Float => att.format.decode(texel).map(unorm8),
                ComponentType::Uint => att.format.decode(texel).map(|v| v.min(255.0) as u8),
                ComponentType::Sint => att.format.decode(texel).map(|v| v.clamp(0.0, 255.0) as u8),
            };
            let rgba = match channels {
                1 => [rgba[0], rgba[0], rgba[0], 255],
                2 => [rgba[0], rgba[1], 0, 255],
                _ => rgba,
            };
            out.extend_from_slice(&rgba);
        }
        out
    }

    /// Write [`Self::to_rgba8`] as a PNG file at `path` (through a temporary
    /// file in the same directory, so an existing file is never left
    /// half-written).
    pub fn save_png(&self, path: &Path) -> Result<(), RuntimeError> {
        let image = image::RgbaImage::from_raw(self.width, self.height, self.to_rgba8())
            .ok_or_else(|| RuntimeError::Output {
                path: path.display().to_string(),
                message: "pixel buffer does not match the size".into(),
            })?;
        save_atomically(path, |tmp| {
            image.save_with_format(tmp, image::ImageFormat::Png)
        })
    }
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

/// A depth/stencil attachment: per sample, the depth quantised to the
/// format and the 8-bit stencil value (same sample layout as colour).
/// An aspect the format lacks has an empty vector.
#[derive(Clone, Debug, PartialEq)]
pub struct DepthStencilAttachment {
    format: DepthFormat,
    width: u32,
    height: u32,
    samples: u32,
    depth: Vec<f32>,
    stencil: Vec<u8>,
}

impl DepthStencilAttachment {
    /// A `width` x `height` attachment of `format`, `samples` samples per
    /// pixel, depth and stencil zero.
    pub fn new(
        format: TextureFormat,
        width: u32,
        height: u32,
        samples: u32,
    ) -> Result<DepthStencilAttachment, RuntimeError> {
        let format = DepthFormat::from_texture_format(format)?;
        check_extent("a depth/stencil attachment", width, height, samples)?;
        let texels = width as usize * height as usize * samples as usize;
        Ok(DepthStencilAttachment {
            format,
            width,
            height,
            samples,
            depth: vec![0.0; if format.has_depth() { texels } else { 0 }],
            stencil: vec![0; if format.has_stencil() { texels } else { 0 }],
        })
    }

    /// The format.
    pub fn format(&self) -> DepthFormat {
        self.format
    }

    /// Width in pixels.
    pub fn width(&self) -> u32 {
        self.width
    }

    /// Height in pixels.
    pub fn height(&self) -> u32 {
        self.height
    }

    /// Samples per pixel.
    pub fn samples(&self) -> u32 {
        self.samples
    }

    /// The texel index of `(x, y)`, `sample` (inside the attachment).
    pub fn index(&self, x: u32, y: u32, sample: u32) -> usize {
        (y as usize * self.width as usize + x as usize) * self.samples as usize + sample as usize
    }

    /// Each sample's stored depth (empty without a depth aspect).
    pub fn depth(&self) -> &[f32] {
        &self.depth
    }

    /// Each sample's stored depth, writable (values must stay quantised).
    pub fn depth_mut(&mut self) -> &mut [f32] {
        &mut self.depth
    }

    /// Each sample's stencil value (empty without a stencil aspect).
    pub fn stencil(&self) -> &[u8] {
        &self.stencil
    }

    /// Each sample's stencil value, writable.
    pub fn stencil_mut(&mut self) -> &mut [u8] {
        &mut self.stencil
    }

    /// Depth and stencil, writable together (the output merger's view).
    pub fn planes_mut(&mut self) -> (&mut [f32], &mut [u8]) {
        (&mut self.depth, &mut self.stencil)
    }

    /// Fill every sample with `depth` (quantised; WebGPU requires it in
    /// `[0, 1]`) and the low 8 bits of `stencil`.
    pub fn clear(&mut self, depth: f32, stencil: u32) -> Result<(), RuntimeError> {
        if !(0.0..=1.0).contains(&depth) {
            return Err(RuntimeError::Render {
                message: format!("depth clear value {depth} is outside [0, 1]"),
            });
        }
        self.depth.fill(self.format.quantise(depth));
        self.stencil.fill(stencil as u8);
        Ok(())
    }

    /// Apply a render pass's load ops for the depth and the stencil aspect
    /// (`None`: the aspect is read-only or absent, and kept).
    pub fn load(
        &mut self,
        depth: Option<LoadOp<f32>>,
        stencil: Option<LoadOp<u32>>,
    ) -> Result<(), RuntimeError> {
        if let Some(LoadOp::Clear(d)) = depth {
            if !(0.0..=1.0).contains(&d) {
                return Err(RuntimeError::Render {
                    message: format!("depth clear value {d} is outside [0, 1]"),
                });
            }
            self.depth.fill(self.format.quantise(d));
        }
        if let Some(LoadOp::Clear(s)) = stencil {
            self.stencil.fill(s as u8);
        }
        Ok(())
    }

    /// Apply a render pass's store ops: a discarded aspect is zeroed.
    pub fn store(&mut self, depth: Option<StoreOp>, stencil: Option<StoreOp>) {
        if depth == Some(StoreOp::Discard) {
            self.depth.fill(0.0);
        }
        if stencil == Some(StoreOp::Discard) {
            self.stencil.fill(0);
        }
    }

    /// The stored depth of `(x, y)`, `sample` (0 without a depth aspect).
    pub fn depth_at(&self, x: u32, y: u32, sample: u32) -> Result<f32, RuntimeError> {
        self.check(x, y, sample)?;
        Ok(self
            .depth
            .get(self.index(x, y, sample))
            .copied()
            .unwrap_or(0.0))
    }

    /// The stencil value of `(x, y)`, `sample` (0 without a stencil aspect).
    pub fn stencil_at(&self, x: u32, y: u32, sample: u32) -> Result<u8, RuntimeError> {
        self.check(x, y, sample)?;
        Ok(self
            .stencil
            .get(self.index(x, y, sample))
            .copied()
            .unwrap_or(0))
    }

    /// An error when `(x, y)`, `sample` is outside.
    fn check(&self, x: u32, y: u32, sample: u32) -> Result<(), RuntimeError> {
        if x >= self.width || y >= self.height || sample >= self.samples {
            return Err(out_of_bounds(
                x,
                y,
                sample,
                self.width,
                self.height,
                self.samples,
            ));
        }
        Ok(())
    }

    /// The depth aspect for sampling as a depth texture: one little-endian
    /// `f32` per sample, in the sample layout (empty without depth).
    pub fn depth_bytes(&self) -> Vec<u8> {
        self.depth.iter().flat_map(|d| d.to_le_bytes()).collect()
    }

    /// One grey byte per pixel (sample 0), row-major from the top: depth 0
    /// black, 1 white (unorm8 of the depth); `stencil8` shows the stencil
    /// value.
    pub fn to_grey8(&self) -> Vec<u8> {
        let step = self.samples as usize;
        if self.format.has_depth() {
            self.depth
                .iter()
                .step_by(step)
                .map(|&d| unorm8(d))
                .collect()
        } else {
            self.stencil.iter().step_by(step).copied().collect()
        }
    }

    /// Write [`Self::to_grey8`] as a greyscale PNG at `path` (through a
    /// temporary file in the same directory).
    pub fn save_png(&self, path: &Path) -> Result<(), RuntimeError> {
        let image = image::GrayImage::from_raw(self.width, self.height, self.to_grey8())
            .ok_or_else(|| RuntimeError::Output {
                path: path.display().to_string(),
                message: "pixel buffer does not match the size".into(),
            })?;
        save_atomically(path, |tmp| {
            image.save_with_format(tmp, image::ImageFormat::Png)
        })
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
    fn clear_values_convert_per_format() {
        assert_eq!(
            ColorFormat::Rgba8Uint.clear_bits([3.7, -1.0, 300.0, f64::NAN]),
            [3, 0, 255, 0]
        );
        assert_eq!(
            ColorFormat::Rgba8Sint.clear_bits([-3.7, -200.0, 200.0, 1.0]),
            [(-3i32) as u32, (-128i32) as u32, 127, 1]
        );
        assert_eq!(
            ColorFormat::Rgba16Uint.clear_bits([70000.0, 0.0, 0.0, 0.0])[0],
            65535
        );
        let mut a = ColorAttachment::new(TextureFormat::Rgba8UnormSrgb, 2, 1, 4).unwrap();
        a.clear([0.5, 0.2, 1.0, 0.5]);
        assert_eq!(a.bytes(), [188, 124, 255, 128].repeat(8));
        a.load(LoadOp::Clear(Color {
            r: 0.0,
            g: 0.0,
            b: 0.0,
            a: 1.0,
        }));
        assert_eq!(a.texel(1, 0, 3).unwrap(), [0, 0, 0, 255]);
        a.load(LoadOp::Load);
        assert_eq!(a.texel(0, 0, 0).unwrap(), [0, 0, 0, 255]);
        a.store(StoreOp::Discard);
        assert!(a.bytes().iter().all(|&b| b == 0));
    }

    #[test]
    fn attachments_check_their_arguments() {
        let e = ColorAttachment::new(TextureFormat::Rgb10a2Unorm, 1, 1, 1).unwrap_err();
        assert!(e.to_string().contains("Rgb10a2Unorm"), "{e}");
        let e = ColorAttachment::new(TextureFormat::Rgba8Unorm, 0, 1, 1).unwrap_err();
        assert!(e.to_string().contains("0x1"), "{e}");
        let e = ColorAttachment::new(TextureFormat::Rgba8Unorm, 1, 1, 3).unwrap_err();
        assert!(e.to_string().contains("3 samples"), "{e}");
        assert!(ColorAttachment::new(TextureFormat::Rgba8Unorm, 1, 1, 16).is_ok());
        let e = DepthStencilAttachment::new(TextureFormat::R8Unorm, 1, 1, 1).unwrap_err();
        assert!(e.to_string().contains("R8Unorm"), "{e}");
        let a = ColorAttachment::new(TextureFormat::Rgba8Unorm, 2, 2, 1).unwrap();
        assert!(a.texel(2, 0, 0).is_err());
        assert!(a.texel(0, 0, 1).is_err());
        assert!(decode(ColorFormat::Rgba32Float, &[0; 8]).is_err());
    }

    #[test]
    fn from_bytes_checks_the_length() {
        let a = ColorAttachment::from_bytes(TextureFormat::Rg8Unorm, 2, 1, 1, vec![1, 2, 3, 4])
            .unwrap();
        assert_eq!(a.texel(1, 0, 0).unwrap(), [3, 4]);
        let e =
            ColorAttachment::from_bytes(TextureFormat::Rg8Unorm, 2, 1, 4, vec![0; 4]).unwrap_err();
        assert!(e.to_string().contains("needs 16 bytes, got 4"), "{e}");
    }

    #[test]
    fn samples_are_consecutive_within_a_pixel() {
        let mut a = ColorAttachment::new(TextureFormat::R8Unorm, 3, 2, 4).unwrap();
        assert_eq!(a.index(0, 0, 3), 3);
        assert_eq!(a.index(1, 0, 0), 4);
        assert_eq!(a.index(0, 1, 2), 14);
        a.bytes_mut()[14] = 9;
        assert_eq!(a.texel(0, 1, 2).unwrap(), [9]);
    }

    #[test]
    fn resolve_averages_decoded_samples() {
        let mut a = ColorAttachment::new(TextureFormat::Rgba8Unorm, 1, 1, 4).unwrap();
        a.bytes_mut()
            .copy_from_slice(&[255, 0, 0, 255, 255, 0, 0, 255, 0, 0, 0, 255, 0, 0, 1, 0]);
        let r = a.resolve().unwrap();
        // red (255 + 255) / 4 / 255 = 0.5 -> 128; alpha 0.75 * 255 = 191.25 -> 191;
        // blue 1 / 4 / 255 * 255 = 0.25 -> 0
        assert_eq!((r.samples(), r.bytes()), (1, &[128u8, 0, 0, 191][..]));

        // sRGB averages in linear space: half white half black is linear
        // 0.5, code 188 (not 128).
        let mut s = ColorAttachment::new(TextureFormat::Bgra8UnormSrgb, 1, 1, 4).unwrap();
        s.bytes_mut().copy_from_slice(&[
            255, 255, 255, 255, 255, 255, 255, 255, 0, 0, 0, 255, 0, 0, 0, 255,
        ]);
        assert_eq!(s.resolve().unwrap().bytes(), [188, 188, 188, 255]);

        let mut f = ColorAttachment::new(TextureFormat::R32Float, 1, 1, 4).unwrap();
        f.bytes_mut()
            .copy_from_slice(&[1.0f32, 2.0, 3.0, 6.0].map(f32::to_le_bytes).concat());
        assert_eq!(f.resolve().unwrap().bytes(), 3.0f32.to_le_bytes());

        let i = ColorAttachment::new(TextureFormat::Rgba8Uint, 1, 1, 4).unwrap();
        let e = i.resolve().unwrap_err();
        assert!(e.to_string().contains("Rgba8Uint"), "{e}");
        assert!(ColorAttachment::new(TextureFormat::Rgba8Uint, 1, 1, 1)
            .unwrap()
            .resolve()
            .is_ok());
    }

    #[test]
    fn to_rgba8_per_format() {
        let mut a = ColorAttachment::new(TextureFormat::Bgra8UnormSrgb, 1, 1, 1).unwrap();
        a.bytes_mut().copy_from_slice(&[1, 2, 3, 4]);
        assert_eq!(a.to_rgba8(), [3, 2, 1, 4]);
        let mut r = ColorAttachment::new(TextureFormat::R8Unorm, 2, 1, 1).unwrap();
        r.bytes_mut().copy_from_slice(&[7, 9]);
        assert_eq!(r.to_rgba8(), [7, 7, 7, 255, 9, 9, 9, 255]);
        let mut rg = ColorAttachment::new(TextureFormat::Rg8Unorm, 1, 1, 1).unwrap();
        rg.bytes_mut().copy_from_slice(&[7, 9]);
        assert_eq!(rg.to_rgba8(), [7, 9, 0, 255]);
        let mut f = ColorAttachment::new(TextureFormat::Rgba32Float, 1, 1, 1).unwrap();
        f.bytes_mut()
            .copy_from_slice(&[0.5f32, 2.0, -1.0, f32::NAN].map(f32::to_le_bytes).concat());
        assert_eq!(f.to_rgba8(), [128, 255, 0, 0]);
        let mut g = ColorAttachment::new(TextureFormat::R32Float, 1, 1, 1).unwrap();
        g.bytes_mut().copy_from_slice(&0.2f32.to_le_bytes());
        assert_eq!(g.to_rgba8(), [51, 51, 51, 255]);
        let mut u = ColorAttachment::new(TextureFormat::R32Uint, 1, 1, 4).unwrap();
        u.bytes_mut()[..4].copy_from_slice(&1000u32.to_le_bytes());
        assert_eq!(u.to_rgba8(), [255, 255, 255, 255]);
        let mut m = ColorAttachment::new(TextureFormat::Rgba8Unorm, 1, 1, 4).unwrap();
        m.bytes_mut()[..4].copy_from_slice(&[255, 255, 255, 255]);
        assert_eq!(m.to_rgba8(), [64, 64, 64, 64]);
    }

    #[test]
    fn png_round_trip_and_errors_name_the_path() {
        let dir = std::env::temp_dir().join(format!("wgsim-attachment-{}", std::process::id()));
        std::fs::create_dir_all(&dir).unwrap();
        let path = dir.join("colour.png");
        let mut a = ColorAttachment::new(TextureFormat::Rgba8Unorm, 2, 1, 1).unwrap();
        a.bytes_mut().copy_from_slice(&[1, 2, 3, 4, 5, 6, 7, 8]);
        a.save_png(&path).unwrap();
        let back = image::open(&path).unwrap().to_rgba8();
        assert_eq!(back.as_raw(), a.bytes());
        // overwriting leaves no temporary file behind
        a.save_png(&path).unwrap();
        let names: Vec<_> = std::fs::read_dir(&dir)
            .unwrap()
            .map(|e| e.unwrap().file_name())
            .collect();
        assert_eq!(names, ["colour.png"]);

        let mut d = DepthStencilAttachment::new(TextureFormat::Depth32Float, 2, 1, 1).unwrap();
        d.depth_mut().copy_from_slice(&[0.0, 1.0]);
        let dpath = dir.join("depth.png");
        d.save_png(&dpath).unwrap();
        assert_eq!(image::open(&dpath).unwrap().to_luma8().as_raw(), &[0, 255]);

        let bad = dir.join("missing-dir").join("x.png");
        let e = a.save_png(&bad).unwrap_err();
        assert!(e.to_string().contains("missing-dir"), "{e}");
        std::fs::remove_dir_all(&dir).unwrap();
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

    #[test]
    fn depth_stencil_clear_load_store_and_bytes() {
        let mut d =
            DepthStencilAttachment::new(TextureFormat::Depth24PlusStencil8, 2, 1, 4).unwrap();
        d.clear(0.5, 0x1_03).unwrap();
        assert!(d
            .depth()
            .iter()
            .all(|&z| z == (8388608.0f64 / 16777215.0) as f32));
        assert_eq!(d.stencil(), [3; 8]);
        assert!(d.clear(1.5, 0).is_err());
        assert!(d.clear(f32::NAN, 0).is_err());
        d.load(Some(LoadOp::Clear(1.0)), Some(LoadOp::Load))
            .unwrap();
        assert_eq!(d.depth_at(1, 0, 3).unwrap(), 1.0);
        assert_eq!(d.stencil_at(1, 0, 3).unwrap(), 3);
        assert!(d.depth_at(2, 0, 0).is_err());
        d.store(Some(StoreOp::Store), Some(StoreOp::Discard));
        assert_eq!(d.stencil(), [0; 8]);
        assert_eq!(d.depth_bytes()[..4], [0x00, 0x00, 0x80, 0x3F]);
        assert_eq!(d.depth_bytes().len(), 32);
        assert_eq!(d.to_grey8(), [255, 255]);

        let s = DepthStencilAttachment::new(TextureFormat::Stencil8, 1, 1, 1).unwrap();
        assert!(s.depth().is_empty() && s.depth_bytes().is_empty());
        assert_eq!(s.stencil().len(), 1);
        let z = DepthStencilAttachment::new(TextureFormat::Depth16Unorm, 1, 1, 1).unwrap();
        assert!(z.stencil().is_empty());
        assert_eq!(z.stencil_at(0, 0, 0).unwrap(), 0);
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
