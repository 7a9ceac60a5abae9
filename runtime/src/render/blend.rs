//! Colour blending (WebGPU "Output Merging" blending,
//! <https://www.w3.org/TR/webgpu/#blend-state>; Vulkan "Blending", in
//! `f32`): the blend factors, operations and the blend equation of one
//! colour target, prepared once per draw ([`Blend::new`]) and applied per
//! sample by [`super::merge::MergeState::write_color`].
//!
//! For unorm and sRGB targets the source, the destination and the blend
//! constant are clamped to `[0, 1]` (the caller decodes sRGB to linear).
//! A `Zero` factor contributes exactly 0 and `One` the value unchanged (as
//! llvmpipe folds them), so `REPLACE` writes the source even over a NaN.
//! `Min` and `Max` ignore the factors. Dual-source factors are rejected.

use crate::error::RuntimeError;
use wgpu_types::{BlendComponent, BlendFactor, BlendOperation, BlendState};

/// A render-state error.
fn error(message: String) -> RuntimeError {
    RuntimeError::Render { message }
}

/// Blending of one colour target, ready for the hot path.
#[derive(Clone, Copy, Debug)]
pub(crate) struct Blend {
    color: BlendComponent,
    alpha: BlendComponent,
    /// Clamp source and destination to `[0, 1]` (unorm and sRGB targets).
    clamp: bool,
    /// The blend constant, clamped for unorm targets.
    constant: [f32; 4],
}

/// `v` clamped to `[0, 1]`, NaN as 0.
fn clamp01(v: f32) -> f32 {
    if v.is_nan() {
        0.0
    } else {
        v.clamp(0.0, 1.0)
    }
}

/// Factor `f` for component `i` (3 is alpha) of source `s`, destination
/// `d`, constant `c` (Vulkan "Blend Factors"; dual-source factors are
/// rejected by [`Blend::new`] and give 0).
fn blend_factor(f: BlendFactor, i: usize, s: &[f32; 4], d: &[f32; 4], c: &[f32; 4]) -> f32 {
    match f {
        BlendFactor::Zero => 0.0,
        BlendFactor::One => 1.0,
        BlendFactor::Src => s[i],
        BlendFactor::OneMinusSrc => 1.0 - s[i],
        BlendFactor::SrcAlpha => s[3],
        BlendFactor::OneMinusSrcAlpha => 1.0 - s[3],
        BlendFactor::Dst => d[i],
        BlendFactor::OneMinusDst => 1.0 - d[i],
        BlendFactor::DstAlpha => d[3],
        BlendFactor::OneMinusDstAlpha => 1.0 - d[3],
        BlendFactor::SrcAlphaSaturated => {
            if i == 3 {
                1.0
            } else {
                s[3].min(1.0 - d[3])
            }
        }
        BlendFactor::Constant => c[i],
        BlendFactor::OneMinusConstant => 1.0 - c[i],
        BlendFactor::Src1
        | BlendFactor::OneMinusSrc1
        | BlendFactor::Src1Alpha
        | BlendFactor::OneMinusSrc1Alpha => 0.0,
    }
}

/// `value * factor` for component `i`, `None` for a `Zero` factor: a zero
/// factor contributes exactly nothing and `One` the value itself (so a NaN
/// or infinite value does not leak through `Zero`; llvmpipe folds these
/// products the same way).
fn blend_term(
    value: f32,
    factor: BlendFactor,
    i: usize,
    s: &[f32; 4],
    d: &[f32; 4],
    c: &[f32; 4],
) -> Option<f32> {
    match factor {
        BlendFactor::Zero => None,
        BlendFactor::One => Some(value),
        f => Some(value * blend_factor(f, i, s, d, c)),
    }
}

/// Component `i` of `component`'s blend equation.
fn blend_component(
    component: &BlendComponent,
    i: usize,
    s: &[f32; 4],
    d: &[f32; 4],
    c: &[f32; 4],
) -> f32 {
    let src = || blend_term(s[i], component.src_factor, i, s, d, c);
    let dst = || blend_term(d[i], component.dst_factor, i, s, d, c);
    // `a - b` with absent terms as zero.
    let difference = |a: Option<f32>, b: Option<f32>| match (a, b) {
        (Some(a), Some(b)) => a - b,
        (Some(a), None) => a,
        (None, Some(b)) => -b,
        (None, None) => 0.0,
    };
    match component.operation {
        BlendOperation::Add => match (src(), dst()) {
            (Some(a), Some(b)) => a + b,
            (a, b) => a.or(b).unwrap_or(0.0),
        },
        BlendOperation::Subtract => difference(src(), dst()),
        BlendOperation::ReverseSubtract => difference(dst(), src()),
        BlendOperation::Min => s[i].min(d[i]),
        BlendOperation::Max => s[i].max(d[i]),
    }
}

impl Blend {
    /// Validate and prepare `state` for colour target `target`: `clamp`
    /// source, destination and constant to `[0, 1]` (unorm and sRGB
    /// targets). A dual-source factor is an error.
    pub(crate) fn new(
        target: usize,
        state: &BlendState,
        clamp: bool,
        blend_constant: [f64; 4],
    ) -> Result<Blend, RuntimeError> {
        check_blend_component(target, "colour", &state.color)?;
        check_blend_component(target, "alpha", &state.alpha)?;
        let constant = blend_constant.map(|c| {
            let c = c as f32;
            if clamp {
                clamp01(c)
            } else {
                c
            }
        });
        Ok(Blend {
            color: state.color,
            alpha: state.alpha,
            clamp,
            constant,
        })
    }

    /// Blend source `s` over destination `d` (both decoded, linear).
    #[inline]
    pub(crate) fn apply(&self, s: [f32; 4], d: [f32; 4]) -> [f32; 4] {
        let (s, d) = if self.clamp {
            (s.map(clamp01), d.map(clamp01))
        } else {
            (s, d)
        };
        let c = &self.constant;
        [
            blend_component(&self.color, 0, &s, &d, c),
            blend_component(&self.color, 1, &s, &d, c),
            blend_component(&self.color, 2, &s, &d, c),
            blend_component(&self.alpha, 3, &s, &d, c),
        ]
    }
}

/// An error when `component` uses a dual-source factor.
fn check_blend_component(
    target: usize,
    which: &str,
    component: &BlendComponent,
) -> Result<(), RuntimeError> {
    for (side, factor) in [
        ("src_factor", component.src_factor),
        ("dst_factor", component.dst_factor),
    ] {
        if factor.ref_second_blend_source() {
            return Err(error(format!(
                "colour target {target}: {which} {side} {factor:?} needs dual-source blending, \
                 which wgsim does not support"
            )));
        }
    }
    Ok(())
}
