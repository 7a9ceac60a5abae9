//! What a render case is: its scene text, the directory its paths start
//! from and its tolerance; what a family is; and the tolerances the
//! families use, each with its reason (see the parent module).

use crate::compare::Tolerance;
use std::path::PathBuf;

/// Everything bit-identical.
pub const EXACT: Tolerance = Tolerance::EXACT;

/// Blending precision (see the module documentation).
pub const BLEND: Tolerance = Tolerance {
    max_channel: 2.0,
    max_fraction_over: 0.0,
    why: "llvmpipe blends unorm8 targets in 8-bit fixed point, wgsim in f32 rounded once (Vulkan allows either)",
};

/// Blending into rgba16float: 2^-9 (measured: up to 2^-9 on results in
/// [0.5, 1), 4 f16 ULP there, for `dst * dst` and `dst * dst-alpha` over
/// an interpolated background; the `f16-constant-*` cases narrow it).
pub const BLEND_F16: Tolerance = Tolerance {
    max_channel: 0.001_953_125,
    max_fraction_over: 0.0,
    why: "with constant dyadic colours blending into f16 is bit-identical, with constant decimal ones up to 2 f16 ULP apart (llvmpipe rounds between the blend's steps, wgsim once); over an interpolated background already 1 ULP apart, products of destination values reach 2^-9",
};

/// Interpolated values stored in unorm8.
pub const SHADING: Tolerance = Tolerance {
    max_channel: 1.0,
    max_fraction_over: 0.0,
    why: "interpolated varyings a few f32 ULP apart (plane equations evaluated in another order) cross an 8-bit rounding boundary",
};

/// Interpolated values stored in a float format.
pub const SHADING_F32: Tolerance = Tolerance {
    max_channel: 1.0 / 1_048_576.0,
    max_fraction_over: 0.0,
    why: "interpolated varyings in [0, 1] a few f32 ULP apart (plane equations evaluated in another order): 2^-20",
};

/// Interpolated values stored in rgba16float.
pub const SHADING_F16: Tolerance = Tolerance {
    max_channel: 0.000_976_562_5,
    max_fraction_over: 0.0,
    why: "interpolated varyings a few f32 ULP apart, rounded to f16: one f16 ULP in [0.5, 1)",
};

/// Derivatives of varyings: differences of neighbours, so the varyings'
/// ULP differences are amplified by the scale of 16 in the shader.
pub const DERIVATIVE: Tolerance = Tolerance {
    max_channel: 1.0 / 4096.0,
    max_fraction_over: 0.0,
    why: "dpdx/dpdy of an interpolated varying: the difference of two values each a few ULP apart (WGSL gives derivatives no accuracy bound), scaled by 16",
};

/// Texture filtering of unorm8 textures into unorm8 targets.
pub const FILTER: Tolerance = Tolerance {
    max_channel: 2.0,
    max_fraction_over: 0.0,
    why: "filter weights: llvmpipe quantises bilinear and trilinear weights to 8 bits, wgsim uses f32 weights; 2 LSB on 8-bit texels",
};

/// The realistic scenes: shading arithmetic (`pow`, `normalize`, ...)
/// a few ULP apart, sRGB encoding, and trilinear filtering of a texture.
pub const APPLICATION: Tolerance = Tolerance {
    max_channel: 2.0,
    max_fraction_over: 0.0,
    why: "transcendentals a few ULP apart and FMA contraction move values across rounding boundaries of the sRGB encoding; trilinear weights in fixed point",
};

/// One case of a render family.
#[derive(Clone, Debug)]
pub struct RenderCase {
    /// Unique within its family.
    pub name: String,
    /// The scene, in the scene format, its shaders relative to
    /// [`families_dir`].
    pub scene: String,
    /// The directory the scene's relative paths start from.
    pub dir: PathBuf,
    /// The tolerance of every compared target.
    pub tolerance: Tolerance,
}

/// A render family: a name, what it covers, a summary of its tolerance
/// and its cases.
#[derive(Clone, Debug)]
pub struct RenderFamily {
    /// The family's name (the table's first column).
    pub name: &'static str,
    /// What its cases cover, one line.
    pub covers: &'static str,
    /// Its tolerance in short (the reasons are on the constants).
    pub tolerance: &'static str,
    pub cases: Vec<RenderCase>,
}

/// The directory of the families' shaders.
pub fn families_dir() -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("families")
}
