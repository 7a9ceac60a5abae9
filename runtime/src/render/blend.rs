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
//! `Min` and `Max` ignore the factors. The dual-source factors (`Src1`,
//! `Src1Alpha` and their `OneMinus`) read the fragment's second colour,
//! `@location(0) @blend_src(1)`, clamped like the first.

use wgpu_types::{BlendComponent, BlendFactor, BlendOperation, BlendState};

/// Blending of one colour target, ready for the hot path.
#[derive(Clone, Copy, Debug)]
pub(crate) struct Blend {
    color: BlendComponent,
    alpha: BlendComponent,
    /// Clamp source and destination to `[0, 1]` (unorm and sRGB targets).
    clamp: bool,
    /// The blend constant, clamped for unorm targets.
    constant: [f32; 4],
    /// A factor reads the second source colour (dual-source blending).
    reads_second: bool,
}

/// `v` clamped to `[0, 1]`, NaN as 0.
fn clamp01(v: f32) -> f32 {
    if v.is_nan() {
        0.0
    } else {
        v.clamp(0.0, 1.0)
    }
}

/// The colours a blend factor may read: the source (`s`), the second
/// source of dual-source blending (`s1`), the destination (`d`) and the
/// blend constant (`c`).
struct Colors<'a> {
    s: &'a [f32; 4],
    s1: &'a [f32; 4],
    d: &'a [f32; 4],
    c: &'a [f32; 4],
}

/// Factor `f` for component `i` (3 is alpha) (Vulkan "Blend Factors").
fn blend_factor(f: BlendFactor, i: usize, k: &Colors) -> f32 {
    let Colors { s, s1, d, c } = *k;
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
        BlendFactor::Src1 => s1[i],
        BlendFactor::OneMinusSrc1 => 1.0 - s1[i],
        BlendFactor::Src1Alpha => s1[3],
        BlendFactor::OneMinusSrc1Alpha => 1.0 - s1[3],
    }
}

/// `value * factor` for component `i`, `None` for a `Zero` factor: a zero
/// factor contributes exactly nothing and `One` the value itself (so a NaN
/// or infinite value does not leak through `Zero`; llvmpipe folds these
/// products the same way).
fn blend_term(value: f32, factor: BlendFactor, i: usize, k: &Colors) -> Option<f32> {
    match factor {
        BlendFactor::Zero => None,
        BlendFactor::One => Some(value),
        f => Some(value * blend_factor(f, i, k)),
    }
}

/// Component `i` of `component`'s blend equation.
fn blend_component(component: &BlendComponent, i: usize, k: &Colors) -> f32 {
    let (s, d) = (k.s, k.d);
    let src = || blend_term(s[i], component.src_factor, i, k);
    let dst = || blend_term(d[i], component.dst_factor, i, k);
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
    /// Prepare `state` for a colour target: `clamp` source, destination
    /// and constant to `[0, 1]` (unorm and sRGB targets).
    pub(crate) fn new(state: &BlendState, clamp: bool, blend_constant: [f64; 4]) -> Blend {
        let constant = blend_constant.map(|c| {
            let c = c as f32;
            if clamp {
                clamp01(c)
            } else {
                c
            }
        });
        let reads_second = [state.color, state.alpha].iter().any(|c| {
            c.src_factor.ref_second_blend_source() || c.dst_factor.ref_second_blend_source()
        });
        Blend {
            color: state.color,
            alpha: state.alpha,
            clamp,
            constant,
            reads_second,
        }
    }

    /// The first factor that reads the second source colour, if any (as
    /// `"colour src_factor Src1"`).
    pub(crate) fn second_source_factor(&self) -> Option<String> {
        if !self.reads_second {
            return None;
        }
        [("colour", &self.color), ("alpha", &self.alpha)]
            .into_iter()
            .flat_map(|(which, c)| {
                [("src_factor", c.src_factor), ("dst_factor", c.dst_factor)]
                    .map(|(side, f)| (which, side, f))
            })
            .find(|(_, _, f)| f.ref_second_blend_source())
            .map(|(which, side, f)| format!("{which} {side} {f:?}"))
    }

    /// Blend source `s` (and the second source `s1`) over destination `d`
    /// (all decoded, linear).
    #[inline]
    pub(crate) fn apply(&self, s: [f32; 4], s1: [f32; 4], d: [f32; 4]) -> [f32; 4] {
        let (s, d) = if self.clamp {
            (s.map(clamp01), d.map(clamp01))
        } else {
            (s, d)
        };
        // Only dual-source factors read `s1`: clamp it only for them.
        let s1 = if self.clamp && self.reads_second {
            s1.map(clamp01)
        } else {
            s1
        };
        let k = Colors {
            s: &s,
            s1: &s1,
            d: &d,
            c: &self.constant,
        };
        [
            blend_component(&self.color, 0, &k),
            blend_component(&self.color, 1, &k),
            blend_component(&self.color, 2, &k),
            blend_component(&self.alpha, 3, &k),
        ]
    }
}
