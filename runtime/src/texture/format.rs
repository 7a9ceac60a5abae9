//! Texel formats: WebGPU's byte layout of each supported format
//! (little-endian), decoding a texel to RGBA and encoding one back.
//!
//! Decoding follows Vulkan's "Format Conversion" rules for texel input:
//! components a format lacks read as `(0, 0, 0, 1)`, unorm components are
//! `c / (2^n - 1)`, sRGB colour components are converted to linear with
//! the sRGB EOTF (alpha stays linear) before any filtering.

use super::error::TextureError;
use half::f16;
use wgpu_types::TextureFormat;

/// How a format's texels read in a shader (WebGPU's `GPUTextureSampleType`,
/// with the float formats all treated as filterable).
#[derive(Clone, Copy, PartialEq, Eq, Debug)]
pub enum SampleType {
    /// Float, unorm and sRGB formats: texels read as `f32`.
    Float,
    /// Unsigned integer formats: texels read as `u32`.
    Uint,
    /// Depth formats: one float component, comparable.
    Depth,
}

/// The formats wgsim's texture unit stores and samples.
const SUPPORTED: [TextureFormat; 12] = [
    TextureFormat::Rgba8Unorm,
    TextureFormat::Rgba8UnormSrgb,
    TextureFormat::Bgra8Unorm,
    TextureFormat::Rgba16Float,
    TextureFormat::Rgba32Float,
    TextureFormat::R32Float,
    TextureFormat::Rg32Float,
    TextureFormat::R8Unorm,
    TextureFormat::Rgba8Uint,
    TextureFormat::R32Uint,
    TextureFormat::Depth32Float,
    TextureFormat::Depth16Unorm,
];

/// Whether wgsim's texture unit supports `format`.
pub fn is_supported(format: TextureFormat) -> bool {
    SUPPORTED.contains(&format)
}

/// Checks that `format` is supported, with an error naming it otherwise.
pub(crate) fn check_supported(format: TextureFormat) -> Result<(), TextureError> {
    if is_supported(format) {
        Ok(())
    } else {
        Err(TextureError::new(format!(
            "texture format {format:?} is not supported (supported: {})",
            SUPPORTED.map(|f| format!("{f:?}")).join(", ")
        )))
    }
}

/// Bytes of one texel (WebGPU's texel block copy footprint).
pub(crate) fn texel_size(format: TextureFormat) -> usize {
    match format {
        TextureFormat::R8Unorm => 1,
        TextureFormat::Depth16Unorm => 2,
        TextureFormat::Rg32Float | TextureFormat::Rgba16Float => 8,
        TextureFormat::Rgba32Float => 16,
        _ => 4,
    }
}

/// The sample type of a supported format.
pub(crate) fn sample_type(format: TextureFormat) -> SampleType {
    match format {
        TextureFormat::Rgba8Uint | TextureFormat::R32Uint => SampleType::Uint,
        TextureFormat::Depth32Float | TextureFormat::Depth16Unorm => SampleType::Depth,
        _ => SampleType::Float,
    }
}

/// Whether the format is a depth format with a unorm encoding (its
/// comparison reference is clamped to `[0, 1]`).
pub(crate) fn is_unorm_depth(format: TextureFormat) -> bool {
    format == TextureFormat::Depth16Unorm
}

/// The sRGB EOTF: an encoded sRGB value to linear.
pub fn srgb_to_linear(c: f32) -> f32 {
    if c <= 0.04045 {
        c / 12.92
    } else {
        ((c + 0.055) / 1.055).powf(2.4)
    }
}

/// The inverse sRGB EOTF: a linear value to its sRGB encoding.
pub fn linear_to_srgb(l: f32) -> f32 {
    if l <= 0.003_130_8 {
        l * 12.92
    } else {
        1.055 * l.powf(1.0 / 2.4) - 0.055
    }
}

fn unorm8(b: u8) -> f32 {
    f32::from(b) / 255.0
}

fn f32_at(bytes: &[u8], i: usize) -> f32 {
    f32::from_le_bytes([
        bytes[4 * i],
        bytes[4 * i + 1],
        bytes[4 * i + 2],
        bytes[4 * i + 3],
    ])
}

fn u32_at(bytes: &[u8], i: usize) -> u32 {
    u32::from_le_bytes([
        bytes[4 * i],
        bytes[4 * i + 1],
        bytes[4 * i + 2],
        bytes[4 * i + 3],
    ])
}

fn f16_at(bytes: &[u8], i: usize) -> f32 {
    f16::from_le_bytes([bytes[2 * i], bytes[2 * i + 1]]).to_f32()
}

/// Decodes one texel (`bytes` holds at least [`texel_size`] bytes) to
/// linear RGBA floats. Integer formats decode to their values as floats
/// (only mip generation and tests use that).
pub(crate) fn decode_float(format: TextureFormat, bytes: &[u8]) -> [f32; 4] {
    match format {
        TextureFormat::Rgba8Unorm => [0, 1, 2, 3].map(|i| unorm8(bytes[i])),
        TextureFormat::Rgba8UnormSrgb => [
            srgb_to_linear(unorm8(bytes[0])),
            srgb_to_linear(unorm8(bytes[1])),
            srgb_to_linear(unorm8(bytes[2])),
            unorm8(bytes[3]),
        ],
        TextureFormat::Bgra8Unorm => [2, 1, 0, 3].map(|i| unorm8(bytes[i])),
        TextureFormat::Rgba16Float => [0, 1, 2, 3].map(|i| f16_at(bytes, i)),
        TextureFormat::Rgba32Float => [0, 1, 2, 3].map(|i| f32_at(bytes, i)),
        TextureFormat::R32Float | TextureFormat::Depth32Float => [f32_at(bytes, 0), 0.0, 0.0, 1.0],
        TextureFormat::Rg32Float => [f32_at(bytes, 0), f32_at(bytes, 1), 0.0, 1.0],
        TextureFormat::R8Unorm => [unorm8(bytes[0]), 0.0, 0.0, 1.0],
        TextureFormat::Depth16Unorm => {
            let d = u16::from_le_bytes([bytes[0], bytes[1]]);
            [f32::from(d) / 65535.0, 0.0, 0.0, 1.0]
        }
        TextureFormat::Rgba8Uint => [0, 1, 2, 3].map(|i| f32::from(bytes[i])),
        TextureFormat::R32Uint => [u32_at(bytes, 0) as f32, 0.0, 0.0, 1.0],
        _ => [0.0, 0.0, 0.0, 1.0],
    }
}

/// Decodes one texel to register bits in the format's scalar kind: `f32`
/// bits for float and depth formats, `u32` values for integer formats
/// (missing components `(0, 0, 0, 1)`).
pub(crate) fn decode_bits(format: TextureFormat, bytes: &[u8]) -> [u32; 4] {
    match format {
        TextureFormat::Rgba8Uint => [0, 1, 2, 3].map(|i| u32::from(bytes[i])),
        TextureFormat::R32Uint => [u32_at(bytes, 0), 0, 0, 1],
        _ => decode_float(format, bytes).map(f32::to_bits),
    }
}

/// Rounds a float in `[0, 1]` (clamped; NaN reads as 0) to an n-bit unorm.
fn to_unorm(v: f32, max: f32) -> u32 {
    let v = if v.is_nan() { 0.0 } else { v.clamp(0.0, 1.0) };
    (v * max).round() as u32
}

/// Encodes linear RGBA floats into one texel of `format` (`out` holds at
/// least [`texel_size`] bytes): unorm values are clamped and rounded to
/// nearest, sRGB colour components encoded, floats converted to the
/// format's width (to nearest even). Integer formats saturate the rounded
/// values.
pub(crate) fn encode_float(format: TextureFormat, v: [f32; 4], out: &mut [u8]) {
    match format {
        TextureFormat::Rgba8Unorm => {
            for i in 0..4 {
                out[i] = to_unorm(v[i], 255.0) as u8;
            }
        }
        TextureFormat::Rgba8UnormSrgb => {
            for i in 0..3 {
                out[i] = to_unorm(linear_to_srgb(v[i].max(0.0)), 255.0) as u8;
            }
            out[3] = to_unorm(v[3], 255.0) as u8;
        }
        TextureFormat::Bgra8Unorm => {
            for (i, c) in [2, 1, 0, 3].into_iter().enumerate() {
                out[i] = to_unorm(v[c], 255.0) as u8;
            }
        }
        TextureFormat::Rgba16Float => {
            for i in 0..4 {
                out[2 * i..2 * i + 2].copy_from_slice(&f16::from_f32(v[i]).to_le_bytes());
            }
        }
        TextureFormat::Rgba32Float => {
            for i in 0..4 {
                out[4 * i..4 * i + 4].copy_from_slice(&v[i].to_le_bytes());
            }
        }
        TextureFormat::R32Float | TextureFormat::Depth32Float => {
            out[..4].copy_from_slice(&v[0].to_le_bytes())
        }
        TextureFormat::Rg32Float => {
            out[..4].copy_from_slice(&v[0].to_le_bytes());
            out[4..8].copy_from_slice(&v[1].to_le_bytes());
        }
        TextureFormat::R8Unorm => out[0] = to_unorm(v[0], 255.0) as u8,
        TextureFormat::Depth16Unorm => {
            out[..2].copy_from_slice(&(to_unorm(v[0], 65535.0) as u16).to_le_bytes())
        }
        TextureFormat::Rgba8Uint => {
            for i in 0..4 {
                out[i] = v[i].round().clamp(0.0, 255.0) as u8;
            }
        }
        TextureFormat::R32Uint => out[..4].copy_from_slice(&(v[0].round() as u32).to_le_bytes()),
        _ => {}
    }
}

/// Encodes register bits in the format's scalar kind (what `textureStore`
/// writes) into one texel: integer formats take the `u32` values
/// (saturated to the component's width), float formats the `f32` bits.
pub(crate) fn encode_bits(format: TextureFormat, v: [u32; 4], out: &mut [u8]) {
    match format {
        TextureFormat::Rgba8Uint => {
            for i in 0..4 {
                out[i] = v[i].min(255) as u8;
            }
        }
        TextureFormat::R32Uint => out[..4].copy_from_slice(&v[0].to_le_bytes()),
        _ => encode_float(format, v.map(f32::from_bits), out),
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn missing_components_read_as_0001() {
        let r32 = 0.25f32.to_le_bytes();
        assert_eq!(
            decode_float(TextureFormat::R32Float, &r32),
            [0.25, 0.0, 0.0, 1.0]
        );
        let rg: Vec<u8> = [0.5f32, -2.0]
            .iter()
            .flat_map(|f| f.to_le_bytes())
            .collect();
        assert_eq!(
            decode_float(TextureFormat::Rg32Float, &rg),
            [0.5, -2.0, 0.0, 1.0]
        );
        assert_eq!(
            decode_float(TextureFormat::R8Unorm, &[51]),
            [0.2, 0.0, 0.0, 1.0]
        );
        assert_eq!(
            decode_bits(TextureFormat::R32Uint, &7u32.to_le_bytes()),
            [7, 0, 0, 1]
        );
    }

    #[test]
    fn bgra_swizzles_and_unorm_scales() {
        let t = decode_float(TextureFormat::Bgra8Unorm, &[255, 0, 51, 102]);
        assert_eq!(t, [0.2, 0.0, 1.0, 0.4]);
        let mut out = [0u8; 4];
        encode_float(TextureFormat::Bgra8Unorm, t, &mut out);
        assert_eq!(out, [255, 0, 51, 102]);
    }

    #[test]
    fn srgb_decodes_to_linear() {
        // sRGB 188/255 = 0.737..., linear ((0.737+0.055)/1.055)^2.4 = 0.5029.
        let t = decode_float(TextureFormat::Rgba8UnormSrgb, &[188, 0, 255, 128]);
        let c = 188.0f64 / 255.0;
        let expected = ((c + 0.055) / 1.055).powf(2.4);
        assert!((f64::from(t[0]) - expected).abs() < 1e-6);
        assert_eq!(t[1], 0.0);
        assert_eq!(t[2], 1.0);
        // Alpha is linear.
        assert_eq!(t[3], 128.0 / 255.0);
        // Low values take the linear segment: 10/255/12.92.
        let low = decode_float(TextureFormat::Rgba8UnormSrgb, &[10, 0, 0, 0])[0];
        assert!((low - 10.0 / 255.0 / 12.92).abs() < 1e-8);
        // Encoding back gives the same bytes.
        let mut out = [0u8; 4];
        encode_float(TextureFormat::Rgba8UnormSrgb, t, &mut out);
        assert_eq!(out, [188, 0, 255, 128]);
    }

    #[test]
    fn half_and_depth16_round_trip() {
        let mut out = [0u8; 8];
        encode_float(
            TextureFormat::Rgba16Float,
            [1.5, -0.25, 65504.0, 0.0],
            &mut out,
        );
        assert_eq!(&out[0..2], &0x3E00u16.to_le_bytes());
        assert_eq!(
            decode_float(TextureFormat::Rgba16Float, &out),
            [1.5, -0.25, 65504.0, 0.0]
        );
        let mut d = [0u8; 2];
        encode_float(TextureFormat::Depth16Unorm, [0.5, 0.0, 0.0, 0.0], &mut d);
        // round(0.5 * 65535) = 32768.
        assert_eq!(u16::from_le_bytes(d), 32768);
    }

    #[test]
    fn unsupported_formats_are_named() {
        let e = check_supported(TextureFormat::Rgba8Snorm).unwrap_err();
        assert!(e.0.contains("Rgba8Snorm"), "{e}");
        assert!(check_supported(TextureFormat::Depth16Unorm).is_ok());
    }

    #[test]
    fn integer_stores_saturate() {
        let mut out = [0u8; 4];
        encode_bits(TextureFormat::Rgba8Uint, [1, 300, 255, 0], &mut out);
        assert_eq!(out, [1, 255, 255, 0]);
    }
}
