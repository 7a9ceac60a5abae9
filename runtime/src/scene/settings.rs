//! The accuracy knobs of a scene that both its file and the command line
//! set: texture filtering, the shading technique, and the run's
//! [`SceneOptions`] (command-line overrides of the file's settings).
//!
//! Upstream of the file format ([`super::file`] names the filter and the
//! shading technique in its schema) and of loading and running, which
//! resolve them: a knob's cost is the cost of a different, real pipeline.

use crate::render::RenderOptions;
use crate::texture::Sampler;
use wgpu_types::{FilterMode, MipmapFilterMode};

/// Settings of a scene run that the command line can override.
#[derive(Clone, Debug, Default)]
pub struct SceneOptions {
    /// Target size for targets without their own (`--size`).
    pub size: Option<[u32; 2]>,
    pub render: RenderOptions,
    /// Samples per pixel of every render target (`--samples`), overriding
    /// the scene.
    pub samples: Option<u32>,
    /// Filtering of every non-comparison sampler (`--filter`), overriding
    /// the scene.
    pub filter: Option<FilterSetting>,
    /// Sub-pixel bits (`--subpixel-bits`), overriding the scene's (which
    /// overrides `render.subpixel_bits`).
    pub subpixel_bits: Option<crate::raster::SubpixelBits>,
    /// Affine interpolation (`--interpolation`), overriding the scene.
    pub affine: Option<bool>,
    /// Math precision (`--precision`), overriding the scene.
    pub precision: Option<wgsim_vm::precision::Precision>,
    /// Flushing denormals (`--flush-denormals`), overriding the scene.
    pub flush_denormals: Option<bool>,
    /// The shading technique (`--shading`) of draws that offer several,
    /// overriding the scene.
    pub shading: Option<ShadingTechnique>,
    /// The checks every pass makes (`--check`): its shaders are compiled
    /// with bounds checks when asked, and each pass reports its races and
    /// out-of-bounds indices ([`PassReport`](super::run::PassReport)).
    pub checks: crate::check::Checks,
    /// Frames to render (`--frames`; 0: the scene's `frames`, or one): the
    /// passes run once per frame, with per-frame buffer fields and `swap`
    /// pairs.
    pub frames: u32,
}

/// How a lit surface is shaded: the per-pixel cost of lighting against
/// its smoothness. A draw names the entry points of each technique it
/// offers (`techniques` in the scene file); the scene's `shading` (or
/// `--shading`) picks one for every such draw.
#[derive(Clone, Copy, Debug, PartialEq, Eq, PartialOrd, Ord, Hash, serde::Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum ShadingTechnique {
    /// One colour per triangle (lighting from the face normal).
    Flat,
    /// Lighting per vertex, colours interpolated.
    Gouraud,
    /// Normals interpolated, lighting per fragment.
    Phong,
}

impl ShadingTechnique {
    /// Every technique, cheapest first.
    pub const ALL: [ShadingTechnique; 3] = [
        ShadingTechnique::Flat,
        ShadingTechnique::Gouraud,
        ShadingTechnique::Phong,
    ];

    /// The name used in scene files and on the command line.
    pub fn name(self) -> &'static str {
        match self {
            ShadingTechnique::Flat => "flat",
            ShadingTechnique::Gouraud => "gouraud",
            ShadingTechnique::Phong => "phong",
        }
    }
}

impl std::fmt::Display for ShadingTechnique {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str(self.name())
    }
}

impl std::str::FromStr for ShadingTechnique {
    type Err = String;

    fn from_str(s: &str) -> Result<ShadingTechnique, String> {
        ShadingTechnique::ALL
            .into_iter()
            .find(|t| t.name() == s)
            .ok_or_else(|| format!("unknown shading technique `{s}` (flat, gouraud, phong)"))
    }
}

/// A texture filtering setting for accuracy studies.
#[derive(Clone, Copy, Debug, PartialEq, Eq, serde::Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum FilterSetting {
    Nearest,
    Bilinear,
    Trilinear,
    /// Trilinear with up to this many anisotropic probes (2 to 16).
    Anisotropic(u16),
}

impl std::str::FromStr for FilterSetting {
    type Err = String;

    fn from_str(s: &str) -> Result<FilterSetting, String> {
        match s {
            "nearest" => Ok(FilterSetting::Nearest),
            "bilinear" => Ok(FilterSetting::Bilinear),
            "trilinear" => Ok(FilterSetting::Trilinear),
            _ => s
                .strip_prefix("aniso")
                .and_then(|n| n.parse::<u16>().ok())
                .filter(|n| (2..=16).contains(n))
                .map(FilterSetting::Anisotropic)
                .ok_or_else(|| {
                    format!(
                        "unknown filter `{s}` (nearest, bilinear, trilinear, aniso2 to aniso16)"
                    )
                }),
        }
    }
}

impl FilterSetting {
    /// `sampler` with this filtering (comparison samplers keep theirs).
    pub fn apply(self, sampler: &mut Sampler) {
        if sampler.compare.is_some() {
            return;
        }
        let (filter, mip, aniso) = match self {
            FilterSetting::Nearest => (FilterMode::Nearest, MipmapFilterMode::Nearest, 1),
            FilterSetting::Bilinear => (FilterMode::Linear, MipmapFilterMode::Nearest, 1),
            FilterSetting::Trilinear => (FilterMode::Linear, MipmapFilterMode::Linear, 1),
            FilterSetting::Anisotropic(n) => (FilterMode::Linear, MipmapFilterMode::Linear, n),
        };
        sampler.mag_filter = filter;
        sampler.min_filter = filter;
        sampler.mipmap_filter = mip;
        sampler.max_anisotropy = aniso;
    }
}
