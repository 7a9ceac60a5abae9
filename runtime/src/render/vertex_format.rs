//! Vertex formats: what each `GPUVertexFormat` holds and how an
//! attribute's bytes become the register bits a vertex shader input sees
//! (WebGPU "Vertex Formats", <https://www.w3.org/TR/webgpu/#vertex-formats>;
//! Vulkan "Vertex Input Extraction" and "Fixed-Point Data Conversions").
//!
//! Pure conversions, with no buffers or shaders: [`format_info`] describes
//! a format (components, shader scalar kind, sizes, [`Encoding`]),
//! [`decode`] converts one attribute value. Vertex fetch
//! ([`super::input_assembly::VertexInput::fetch`]) calls them per vertex.

use crate::error::RuntimeError;
use wgpu_types::VertexFormat;
use wgsim_vm::bytecode::ScalarKind;

/// The bits of `1.0f32`, the default `w` of a float attribute.
const ONE_F32: u32 = 0x3f80_0000;

/// How a format's components are stored and converted.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Encoding {
    /// Unsigned integers, zero-extended to `u32`.
    Uint,
    /// Signed integers, sign-extended to `i32`.
    Sint,
    /// Unsigned normalized: `c / (2^n - 1)`.
    Unorm,
    /// Signed normalized: `max(c / (2^(n-1) - 1), -1)`.
    Snorm,
    /// IEEE binary16 or binary32 floats.
    Float,
    /// `unorm10-10-10-2`: one little-endian `u32` with r in bits 0..10, g
    /// in 10..20, b in 20..30 and a in 30..32 (Vulkan's
    /// `A2B10G10R10_UNORM_PACK32`).
    Unorm10_10_10_2,
    /// `unorm8x4-bgra`: bytes b, g, r, a in memory, seen as (r, g, b, a).
    Unorm8x4Bgra,
}

/// What a [`VertexFormat`] holds.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct FormatInfo {
    /// Components the format provides (1 to 4).
    pub components: u32,
    /// The shader type it converts to: `Float` for float, unorm and snorm
    /// formats, `Uint` or `Sint` for integer ones.
    pub kind: ScalarKind,
    /// Bytes of one attribute value.
    pub size: u32,
    /// Bytes of one component (0 for the packed formats).
    pub component_size: u32,
    /// How the components are converted.
    pub encoding: Encoding,
}

/// Describe `format`. The `Float64*` formats (a native-only wgpu extension,
/// not in WebGPU) are an error.
pub fn format_info(format: VertexFormat) -> Result<FormatInfo, RuntimeError> {
    use Encoding as E;
    use ScalarKind::{Float, Sint, Uint};
    use VertexFormat as F;
    let (components, component_size, encoding) = match format {
        F::Uint8 => (1, 1, E::Uint),
        F::Uint8x2 => (2, 1, E::Uint),
        F::Uint8x4 => (4, 1, E::Uint),
        F::Sint8 => (1, 1, E::Sint),
        F::Sint8x2 => (2, 1, E::Sint),
        F::Sint8x4 => (4, 1, E::Sint),
        F::Unorm8 => (1, 1, E::Unorm),
        F::Unorm8x2 => (2, 1, E::Unorm),
        F::Unorm8x4 => (4, 1, E::Unorm),
        F::Snorm8 => (1, 1, E::Snorm),
        F::Snorm8x2 => (2, 1, E::Snorm),
        F::Snorm8x4 => (4, 1, E::Snorm),
        F::Uint16 => (1, 2, E::Uint),
        F::Uint16x2 => (2, 2, E::Uint),
        F::Uint16x4 => (4, 2, E::Uint),
        F::Sint16 => (1, 2, E::Sint),
        F::Sint16x2 => (2, 2, E::Sint),
        F::Sint16x4 => (4, 2, E::Sint),
        F::Unorm16 => (1, 2, E::Unorm),
        F::Unorm16x2 => (2, 2, E::Unorm),
        F::Unorm16x4 => (4, 2, E::Unorm),
        F::Snorm16 => (1, 2, E::Snorm),
        F::Snorm16x2 => (2, 2, E::Snorm),
        F::Snorm16x4 => (4, 2, E::Snorm),
        F::Float16 => (1, 2, E::Float),
        F::Float16x2 => (2, 2, E::Float),
        F::Float16x4 => (4, 2, E::Float),
        F::Float32 => (1, 4, E::Float),
        F::Float32x2 => (2, 4, E::Float),
        F::Float32x3 => (3, 4, E::Float),
        F::Float32x4 => (4, 4, E::Float),
        F::Uint32 => (1, 4, E::Uint),
        F::Uint32x2 => (2, 4, E::Uint),
        F::Uint32x3 => (3, 4, E::Uint),
        F::Uint32x4 => (4, 4, E::Uint),
        F::Sint32 => (1, 4, E::Sint),
        F::Sint32x2 => (2, 4, E::Sint),
        F::Sint32x3 => (3, 4, E::Sint),
        F::Sint32x4 => (4, 4, E::Sint),
        F::Unorm10_10_10_2 => (4, 0, E::Unorm10_10_10_2),
        F::Unorm8x4Bgra => (4, 1, E::Unorm8x4Bgra),
        F::Float64 | F::Float64x2 | F::Float64x3 | F::Float64x4 => {
            return Err(RuntimeError::Render {
                message: format!(
                    "vertex format {format:?} is not a WebGPU vertex format \
                     (64-bit vertex attributes are not supported)"
                ),
            })
        }
    };
    let kind = match encoding {
        E::Uint => Uint,
        E::Sint => Sint,
        _ => Float,
    };
    let size = if component_size == 0 {
        4
    } else {
        components * component_size
    };
    Ok(FormatInfo {
        components,
        kind,
        size,
        component_size,
        encoding,
    })
}

/// The register bits the shader sees for one attribute of `format` stored
/// in `bytes` (the attribute's first [`FormatInfo::size`] bytes; more are
/// ignored): `f32` bits for float kinds, `u32`/`i32` bits for integer
/// kinds. Components the format lacks are `(0, 0, 0, 1)` in the format's
/// kind (Vulkan "Vertex Input Extraction"). A 64-bit format, or fewer
/// bytes than the format needs, is an error.
pub fn decode(format: VertexFormat, bytes: &[u8]) -> Result<[u32; 4], RuntimeError> {
    let info = format_info(format)?;
    let bytes = bytes
        .get(..info.size as usize)
        .ok_or_else(|| RuntimeError::Render {
            message: format!(
                "vertex format {format:?} needs {} bytes, got {}",
                info.size,
                bytes.len()
            ),
        })?;
    Ok(decode_info(&info, bytes))
}

/// [`decode`] with `bytes.len() >= info.size` already checked.
#[inline]
pub(crate) fn decode_info(info: &FormatInfo, bytes: &[u8]) -> [u32; 4] {
    let one = if info.kind == ScalarKind::Float {
        ONE_F32
    } else {
        1
    };
    let mut out = [0, 0, 0, one];
    match info.encoding {
        Encoding::Unorm10_10_10_2 => {
            let word = u32::from_le_bytes([bytes[0], bytes[1], bytes[2], bytes[3]]);
            for (c, (shift, bits)) in [(0, 10), (10, 10), (20, 10), (30, 2)].iter().enumerate() {
                out[c] = unorm((word >> shift) & ((1 << bits) - 1), *bits);
            }
        }
        Encoding::Unorm8x4Bgra => {
            for (c, byte) in [2, 1, 0, 3].iter().enumerate() {
                out[c] = unorm(bytes[*byte] as u32, 8);
            }
        }
        encoding => {
            let n = info.component_size as usize;
            for (c, slot) in out.iter_mut().take(info.components as usize).enumerate() {
                let raw = little_endian(&bytes[c * n..(c + 1) * n]);
                let bits = 8 * n as u32;
                *slot = match encoding {
                    Encoding::Uint => raw,
                    Encoding::Sint => sign_extend(raw, bits) as u32,
                    Encoding::Unorm => unorm(raw, bits),
                    Encoding::Snorm => snorm(raw, bits),
                    _ if n == 2 => half::f16::from_bits(raw as u16).to_f32().to_bits(),
                    _ => raw,
                };
            }
        }
    }
    out
}

/// Up to four little-endian bytes as a `u32`.
#[inline]
pub(crate) fn little_endian(bytes: &[u8]) -> u32 {
    bytes
        .iter()
        .rev()
        .fold(0, |acc, &b| (acc << 8) | u32::from(b))
}

/// The low `bits` bits of `raw` as a two's complement integer.
fn sign_extend(raw: u32, bits: u32) -> i32 {
    let shift = 32 - bits;
    ((raw << shift) as i32) >> shift
}

/// Unsigned normalized conversion (Vulkan "Conversion from Normalized
/// Fixed-Point to Floating-Point"): `c / (2^bits - 1)`, as `f32` bits.
/// Both operands are exact in `f32` (`bits <= 16`), so the one division
/// rounds the exact quotient.
fn unorm(c: u32, bits: u32) -> u32 {
    (c as f32 / ((1u32 << bits) - 1) as f32).to_bits()
}

/// Signed normalized conversion: `max(c / (2^(bits-1) - 1), -1)`, as
/// `f32` bits (the most negative value and the one above it both give -1).
fn snorm(raw: u32, bits: u32) -> u32 {
    let c = sign_extend(raw, bits) as f32;
    (c / ((1u32 << (bits - 1)) - 1) as f32).max(-1.0).to_bits()
}

#[cfg(test)]
mod tests {
    use super::*;
    use proptest::prelude::*;

    fn f(x: f32) -> u32 {
        x.to_bits()
    }

    const ONE: u32 = 0x3f80_0000;

    fn dec(format: VertexFormat, bytes: &[u8]) -> [u32; 4] {
        decode(format, bytes).unwrap()
    }

    fn message(e: RuntimeError) -> String {
        match e {
            RuntimeError::Render { message } => message,
            other => panic!("expected a render error, got {other:?}"),
        }
    }

    #[test]
    fn eight_bit_integer_formats() {
        use VertexFormat as F;
        assert_eq!(dec(F::Uint8, &[200]), [200, 0, 0, 1]);
        assert_eq!(dec(F::Uint8x2, &[1, 2]), [1, 2, 0, 1]);
        assert_eq!(dec(F::Uint8x4, &[1, 2, 3, 255]), [1, 2, 3, 255]);
        assert_eq!(dec(F::Sint8, &[0x80]), [-128i32 as u32, 0, 0, 1]);
        assert_eq!(dec(F::Sint8x2, &[0xff, 0x7f]), [-1i32 as u32, 127, 0, 1]);
        assert_eq!(
            dec(F::Sint8x4, &[0x80, 0xff, 0, 1]),
            [-128i32 as u32, -1i32 as u32, 0, 1]
        );
    }

    #[test]
    fn eight_bit_normalized_formats() {
        use VertexFormat as F;
        assert_eq!(dec(F::Unorm8, &[255]), [ONE, 0, 0, ONE]);
        assert_eq!(dec(F::Unorm8, &[0]), [0, 0, 0, ONE]);
        // 51 / 255 = 0.2 and 102 / 255 = 0.4 exactly.
        assert_eq!(dec(F::Unorm8x2, &[51, 255]), [f(0.2), ONE, 0, ONE]);
        assert_eq!(
            dec(F::Unorm8x4, &[255, 0, 51, 102]),
            [ONE, 0, f(0.2), f(0.4)]
        );
        // -128 and -127 both clamp to -1; 127 is 1.
        assert_eq!(dec(F::Snorm8, &[0x80]), [f(-1.0), 0, 0, ONE]);
        assert_eq!(dec(F::Snorm8x2, &[0x81, 0x7f]), [f(-1.0), ONE, 0, ONE]);
        assert_eq!(
            dec(F::Snorm8x4, &[0, 0xc1, 0x80, 0x7f]),
            // 0xc1 = -63: -63 / 127.
            [0, f(-63.0 / 127.0), f(-1.0), ONE]
        );
    }

    #[test]
    fn sixteen_bit_integer_and_normalized_formats() {
        use VertexFormat as F;
        assert_eq!(dec(F::Uint16, &[0x34, 0x12]), [0x1234, 0, 0, 1]);
        assert_eq!(dec(F::Uint16x2, &[0xff, 0xff, 1, 0]), [0xffff, 1, 0, 1]);
        assert_eq!(
            dec(F::Uint16x4, &[1, 0, 2, 0, 3, 0, 4, 1]),
            [1, 2, 3, 0x0104]
        );
        assert_eq!(dec(F::Sint16, &[0, 0x80]), [-32768i32 as u32, 0, 0, 1]);
        assert_eq!(
            dec(F::Sint16x2, &[0xff, 0xff, 0xff, 0x7f]),
            [-1i32 as u32, 32767, 0, 1]
        );
        assert_eq!(
            dec(F::Sint16x4, &[0xfe, 0xff, 0, 0, 5, 0, 0, 0x80]),
            [-2i32 as u32, 0, 5, -32768i32 as u32]
        );
        // 0x3333 / 0xffff = 0.2 exactly.
        assert_eq!(dec(F::Unorm16, &[0xff, 0xff]), [ONE, 0, 0, ONE]);
        assert_eq!(dec(F::Unorm16x2, &[0x33, 0x33, 0, 0]), [f(0.2), 0, 0, ONE]);
        assert_eq!(
            dec(F::Unorm16x4, &[0, 0, 0xff, 0xff, 0x33, 0x33, 1, 0]),
            [0, ONE, f(0.2), f(1.0 / 65535.0)]
        );
        assert_eq!(dec(F::Snorm16, &[0, 0x80]), [f(-1.0), 0, 0, ONE]);
        assert_eq!(
            dec(F::Snorm16x2, &[1, 0x80, 0xff, 0x7f]),
            [f(-1.0), ONE, 0, ONE]
        );
        assert_eq!(
            dec(F::Snorm16x4, &[0xff, 0xff, 1, 0, 0, 0, 0, 0x40]),
            [f(-1.0 / 32767.0), f(1.0 / 32767.0), 0, f(16384.0 / 32767.0)]
        );
    }

    #[test]
    fn half_float_formats() {
        use VertexFormat as F;
        // 0x3c00 = 1, 0xc000 = -2, 0x3555 = 0.333251953125.
        assert_eq!(dec(F::Float16, &[0x00, 0x3c]), [ONE, 0, 0, ONE]);
        assert_eq!(
            dec(F::Float16x2, &[0x00, 0xc0, 0x55, 0x35]),
            [f(-2.0), f(0.333_251_95), 0, ONE]
        );
        // +inf, -inf, the smallest denormal 2^-24, -0.
        let v = dec(
            F::Float16x4,
            &[0x00, 0x7c, 0x00, 0xfc, 0x01, 0x00, 0x00, 0x80],
        );
        assert_eq!(
            v,
            [
                f(f32::INFINITY),
                f(f32::NEG_INFINITY),
                0x3380_0000,
                0x8000_0000
            ]
        );
        // The largest denormal, (1023 / 1024) * 2^-14.
        let v = dec(F::Float16, &[0xff, 0x03]);
        assert_eq!(f32::from_bits(v[0]), 1023.0 / 1024.0 / 16384.0);
        let nan = dec(F::Float16, &[0x00, 0x7e]);
        assert!(f32::from_bits(nan[0]).is_nan());
    }

    #[test]
    fn thirty_two_bit_formats() {
        use VertexFormat as F;
        let words = |w: &[u32]| w.iter().flat_map(|x| x.to_le_bytes()).collect::<Vec<u8>>();
        assert_eq!(dec(F::Float32, &words(&[f(1.5)])), [f(1.5), 0, 0, ONE]);
        assert_eq!(
            dec(F::Float32x2, &words(&[f(-0.0), f(2.0)])),
            [0x8000_0000, f(2.0), 0, ONE]
        );
        assert_eq!(dec(F::Float32x3, &words(&[1, 2, 3])), [1, 2, 3, ONE]);
        assert_eq!(dec(F::Float32x4, &words(&[1, 2, 3, 4])), [1, 2, 3, 4]);
        assert_eq!(dec(F::Uint32, &words(&[u32::MAX])), [u32::MAX, 0, 0, 1]);
        assert_eq!(dec(F::Uint32x2, &words(&[7, 8])), [7, 8, 0, 1]);
        assert_eq!(dec(F::Uint32x3, &words(&[7, 8, 9])), [7, 8, 9, 1]);
        assert_eq!(dec(F::Uint32x4, &words(&[7, 8, 9, 10])), [7, 8, 9, 10]);
        let m5 = -5i32 as u32;
        assert_eq!(dec(F::Sint32, &words(&[m5])), [m5, 0, 0, 1]);
        assert_eq!(dec(F::Sint32x2, &words(&[m5, 6])), [m5, 6, 0, 1]);
        assert_eq!(dec(F::Sint32x3, &words(&[m5, 6, 7])), [m5, 6, 7, 1]);
        assert_eq!(dec(F::Sint32x4, &words(&[m5, 6, 7, 8])), [m5, 6, 7, 8]);
    }

    #[test]
    fn packed_formats() {
        use VertexFormat as F;
        // r = 1023, g = 0, b = 511, a = 3; then r = 0, g = 1, b = 0, a = 1.
        let word: u32 = 1023 | (511 << 20) | (3 << 30);
        let v = dec(F::Unorm10_10_10_2, &word.to_le_bytes());
        assert_eq!(v, [ONE, 0, f((511.0f64 / 1023.0) as f32), ONE]);
        let word: u32 = (1 << 10) | (1 << 30);
        let v = dec(F::Unorm10_10_10_2, &word.to_le_bytes());
        assert_eq!(
            v,
            [0, f((1.0f64 / 1023.0) as f32), 0, f((1.0f64 / 3.0) as f32)]
        );
        // Memory order b, g, r, a.
        assert_eq!(
            dec(F::Unorm8x4Bgra, &[0, 51, 255, 102]),
            [ONE, f(0.2), 0, f(0.4)]
        );
    }

    /// binary16 by its definition (sign, 5-bit exponent biased by 15,
    /// 10-bit fraction), in f64.
    fn half_by_definition(bits: u16) -> f64 {
        let sign = if bits & 0x8000 != 0 { -1.0 } else { 1.0 };
        let exp = i32::from((bits >> 10) & 0x1f);
        let frac = f64::from(bits & 0x3ff);
        sign * match exp {
            0 => frac * 2f64.powi(-24),
            31 if frac == 0.0 => f64::INFINITY,
            31 => f64::NAN,
            _ => (1024.0 + frac) * 2f64.powi(exp - 25),
        }
    }

    #[test]
    fn every_sixteen_bit_value() {
        use VertexFormat as F;
        for c in 0..=u16::MAX {
            let b = c.to_le_bytes();
            // The exact quotients are never within 2^-41 of an f32 rounding
            // boundary, so rounding through f64 gives the correctly rounded
            // f32.
            let unorm = (f64::from(c) / 65535.0) as f32;
            assert_eq!(dec(F::Unorm16, &b)[0], f(unorm), "unorm16 {c}");
            let signed = c as i16;
            let snorm = (f64::from(signed) / 32767.0).max(-1.0) as f32;
            assert_eq!(dec(F::Snorm16, &b)[0], f(snorm), "snorm16 {c}");
            assert_eq!(dec(F::Sint16, &b)[0], i32::from(signed) as u32);
            assert_eq!(dec(F::Uint16, &b)[0], u32::from(c));
            let half = f32::from_bits(dec(F::Float16, &b)[0]);
            let expected = half_by_definition(c);
            if expected.is_nan() {
                assert!(half.is_nan(), "float16 {c:#x}");
            } else {
                // Every binary16 value is exact in f32.
                assert_eq!(f64::from(half), expected, "float16 {c:#x}");
                assert_eq!(half.is_sign_negative(), c & 0x8000 != 0);
            }
        }
        for c in 0..=u8::MAX {
            let unorm = (f64::from(c) / 255.0) as f32;
            assert_eq!(dec(F::Unorm8, &[c])[0], f(unorm), "unorm8 {c}");
            let snorm = (f64::from(c as i8) / 127.0).max(-1.0) as f32;
            assert_eq!(dec(F::Snorm8, &[c])[0], f(snorm), "snorm8 {c}");
        }
    }

    #[test]
    fn format_sizes_match_wgpu() {
        use VertexFormat as F;
        let all = [
            F::Uint8,
            F::Uint8x2,
            F::Uint8x4,
            F::Sint8,
            F::Sint8x2,
            F::Sint8x4,
            F::Unorm8,
            F::Unorm8x2,
            F::Unorm8x4,
            F::Snorm8,
            F::Snorm8x2,
            F::Snorm8x4,
            F::Uint16,
            F::Uint16x2,
            F::Uint16x4,
            F::Sint16,
            F::Sint16x2,
            F::Sint16x4,
            F::Unorm16,
            F::Unorm16x2,
            F::Unorm16x4,
            F::Snorm16,
            F::Snorm16x2,
            F::Snorm16x4,
            F::Float16,
            F::Float16x2,
            F::Float16x4,
            F::Float32,
            F::Float32x2,
            F::Float32x3,
            F::Float32x4,
            F::Uint32,
            F::Uint32x2,
            F::Uint32x3,
            F::Uint32x4,
            F::Sint32,
            F::Sint32x2,
            F::Sint32x3,
            F::Sint32x4,
            F::Unorm10_10_10_2,
            F::Unorm8x4Bgra,
        ];
        for format in all {
            let info = format_info(format).unwrap();
            assert_eq!(u64::from(info.size), format.size(), "{format:?}");
            let name = format!("{format:?}");
            let expected_kind = if name.starts_with("Uint") {
                ScalarKind::Uint
            } else if name.starts_with("Sint") {
                ScalarKind::Sint
            } else {
                ScalarKind::Float
            };
            assert_eq!(info.kind, expected_kind, "{format:?}");
            let components = match name.rsplit_once('x') {
                _ if name.contains("10_10_10_2") || name.contains("Bgra") => 4,
                Some((_, n)) => n.parse().unwrap(),
                None => 1,
            };
            assert_eq!(info.components, components, "{format:?}");
        }
        for format in [F::Float64, F::Float64x2, F::Float64x3, F::Float64x4] {
            assert!(message(format_info(format).unwrap_err()).contains("Float64"));
            assert!(decode(format, &[0; 32]).is_err());
        }
        assert!(message(decode(F::Float32x2, &[0; 7]).unwrap_err()).contains("needs 8 bytes"));
    }

    proptest! {
        #[test]
        fn unorm10_10_10_2_fields(word in any::<u32>()) {
            let v = dec(VertexFormat::Unorm10_10_10_2, &word.to_le_bytes());
            let field = |shift: u32, max: u32| ((f64::from((word >> shift) & max)) / f64::from(max)) as f32;
            prop_assert_eq!(v, [field(0, 1023), field(10, 1023), field(20, 1023), field(30, 3)].map(f));
        }
    }
}
