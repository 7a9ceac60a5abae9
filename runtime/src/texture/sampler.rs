//! Sampler state: WebGPU's `GPUSamplerDescriptor` and its validation
//! (<https://gpuweb.github.io/gpuweb/#dictdef-gpusamplerdescriptor>).

use super::error::TextureError;
use wgpu_types::{AddressMode, CompareFunction, FilterMode, MipmapFilterMode, SamplerBorderColor};

/// A sampler: how coordinates address a texture and how texels are filtered.
#[derive(Clone, Copy, PartialEq, Debug)]
pub struct Sampler {
    /// Wrapping of texel indices along u (width).
    pub address_mode_u: AddressMode,
    /// Wrapping along v (height).
    pub address_mode_v: AddressMode,
    /// Wrapping along w (depth of 3D textures).
    pub address_mode_w: AddressMode,
    /// The filter when magnifying (`lambda <= 0`).
    pub mag_filter: FilterMode,
    /// The filter when minifying (`lambda > 0`).
    pub min_filter: FilterMode,
    /// How a level of detail between two levels is resolved.
    pub mipmap_filter: MipmapFilterMode,
    /// The smallest level of detail (`lambda`), `>= 0`.
    pub lod_min_clamp: f32,
    /// The largest level of detail, `>= lod_min_clamp`.
    pub lod_max_clamp: f32,
    /// `Some` for a comparison sampler (`sampler_comparison`).
    pub compare: Option<CompareFunction>,
    /// 1 (isotropic) to 16.
    pub max_anisotropy: u16,
    /// The colour of texels outside the texture with
    /// [`AddressMode::ClampToBorder`] (`Zero` reads as transparent black).
    pub border_color: SamplerBorderColor,
}

impl Default for Sampler {
    /// WebGPU's defaults: clamp to edge, nearest filters, lod clamps 0 and 32,
    /// no comparison, anisotropy 1.
    fn default() -> Self {
        Sampler {
            address_mode_u: AddressMode::ClampToEdge,
            address_mode_v: AddressMode::ClampToEdge,
            address_mode_w: AddressMode::ClampToEdge,
            mag_filter: FilterMode::Nearest,
            min_filter: FilterMode::Nearest,
            mipmap_filter: MipmapFilterMode::Nearest,
            lod_min_clamp: 0.0,
            lod_max_clamp: 32.0,
            compare: None,
            max_anisotropy: 1,
            border_color: SamplerBorderColor::TransparentBlack,
        }
    }
}

impl Sampler {
    /// A sampler with every filter linear (trilinear) and `address` on all axes.
    pub fn linear(address: AddressMode) -> Self {
        Sampler {
            address_mode_u: address,
            address_mode_v: address,
            address_mode_w: address,
            mag_filter: FilterMode::Linear,
            min_filter: FilterMode::Linear,
            mipmap_filter: MipmapFilterMode::Linear,
            ..Sampler::default()
        }
    }

    /// WebGPU's `createSampler` validation: `0 <= lodMinClamp <=
    /// lodMaxClamp` (no NaN), `1 <= maxAnisotropy <= 16`, and an anisotropy
    /// above 1 only with linear mag, min and mipmap filters.
    pub fn validate(&self) -> Result<(), TextureError> {
        let (min, max) = (self.lod_min_clamp, self.lod_max_clamp);
        if min.is_nan() || min < 0.0 {
            return Err(TextureError::new(format!(
                "sampler lod_min_clamp {min} must be >= 0"
            )));
        }
        if max.is_nan() || max < min {
            return Err(TextureError::new(format!(
                "sampler lod_max_clamp {max} must be >= lod_min_clamp {min}"
            )));
        }
        if !(1..=16).contains(&self.max_anisotropy) {
            return Err(TextureError::new(format!(
                "sampler max_anisotropy {} is outside 1..=16",
                self.max_anisotropy
            )));
        }
        let all_linear = self.mag_filter == FilterMode::Linear
            && self.min_filter == FilterMode::Linear
            && self.mipmap_filter == MipmapFilterMode::Linear;
        if self.max_anisotropy > 1 && !all_linear {
            return Err(TextureError::new(format!(
                "sampler max_anisotropy {} needs linear mag, min and mipmap filters (have {:?}, {:?}, {:?})",
                self.max_anisotropy, self.mag_filter, self.min_filter, self.mipmap_filter
            )));
        }
        Ok(())
    }

    /// The border colour as RGBA.
    pub(crate) fn border_rgba(&self) -> [f32; 4] {
        match self.border_color {
            SamplerBorderColor::TransparentBlack | SamplerBorderColor::Zero => [0.0, 0.0, 0.0, 0.0],
            SamplerBorderColor::OpaqueBlack => [0.0, 0.0, 0.0, 1.0],
            SamplerBorderColor::OpaqueWhite => [1.0, 1.0, 1.0, 1.0],
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn defaults_and_trilinear_are_valid() {
        assert!(Sampler::default().validate().is_ok());
        let s = Sampler {
            max_anisotropy: 16,
            ..Sampler::linear(AddressMode::Repeat)
        };
        assert!(s.validate().is_ok());
    }

    #[test]
    fn invalid_samplers_are_errors() {
        let bad = |s: Sampler, what: &str| {
            let e = s.validate().unwrap_err();
            assert!(e.0.contains(what), "{e} should mention {what}");
        };
        bad(
            Sampler {
                lod_min_clamp: -1.0,
                ..Sampler::default()
            },
            "lod_min_clamp",
        );
        bad(
            Sampler {
                lod_min_clamp: 3.0,
                lod_max_clamp: 2.0,
                ..Sampler::default()
            },
            "lod_max_clamp",
        );
        bad(
            Sampler {
                lod_max_clamp: f32::NAN,
                ..Sampler::default()
            },
            "lod_max_clamp",
        );
        bad(
            Sampler {
                max_anisotropy: 0,
                ..Sampler::default()
            },
            "1..=16",
        );
        bad(
            Sampler {
                max_anisotropy: 17,
                ..Sampler::linear(AddressMode::Repeat)
            },
            "1..=16",
        );
        bad(
            Sampler {
                max_anisotropy: 4,
                mipmap_filter: MipmapFilterMode::Nearest,
                ..Sampler::linear(AddressMode::Repeat)
            },
            "linear",
        );
    }
}
