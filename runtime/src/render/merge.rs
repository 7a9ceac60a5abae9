//! Output merging (WebGPU "Output Merging",
//! <https://www.w3.org/TR/webgpu/#output-merging>; Vulkan "Fragment
//! Operations" and "The Framebuffer"): the per-sample depth and stencil
//! tests and the colour blend and write.
//!
//! A [`MergeState`] is built once per draw from the pipeline's
//! `ColorTargetState`s and `DepthStencilState`, the pass's blend constant and
//! stencil reference. It validates them (naming what is wrong), decides up
//! front which work a fragment needs (flags the pipeline and `--stats`
//! read), and picks each target's texel codec, so the per-sample calls
//! ([`MergeState::depth_stencil_test`], [`MergeState::write_color`]) neither
//! allocate nor match on formats.
//!
//! The depth and stencil tests and depth bias are [`super::depth_stencil`]'s,
//! the blend equation is [`super::blend`]'s, texel formats and codecs are
//! [`super::attachment`]'s; this module puts them together per target.
//!
//! **Order** (Vulkan "Fragment Operations"): stencil test (reference and
//! stored value both ANDed with the read mask, `reference OP stored`, the
//! face's state), depth test (`z OP stored`, both quantised to the format),
//! then the stencil op for fail, depth-fail or pass under the write mask,
//! and the depth write when enabled and both tests passed. Fragment depth is
//! clamped first to the viewport's depth range (WebGPU; `[0, 1]` unless
//! [`MergeState::with_depth_range`] narrows it; NaN is taken as the range's
//! minimum, a wgsim choice).
//!
//! **Blending** (Vulkan "Blending", in `f32`): for unorm and sRGB targets
//! the source, the destination and the blend constant are clamped to
//! `[0, 1]`; sRGB destinations are decoded to linear, blended, and
//! re-encoded (the constant is used as given). Colour (RGB) and alpha use
//! their own `BlendComponent`. A `Zero` factor contributes exactly 0 and
//! `One` the value unchanged (as llvmpipe folds them), so `REPLACE` writes
//! the source even over a NaN. `Min` and `Max` ignore the factors (Vulkan;
//! WebGPU's validation requires both to be `One`). Float32 targets blend as
//! with WebGPU's `float32-blendable` feature; integer targets cannot blend.
//! llvmpipe blends 8-bit unorm targets in 8-bit fixed point (products
//! rounded as `(a*b + (a*b >> 8) + 0x80) >> 8`), so its results there may
//! differ from this `f32` blend by one code.

use super::attachment::{
    Codec, ColorAttachment, ColorFormat, DepthFormat, DepthStencilAttachment, MAX_TEXEL_SIZE,
};
use super::blend::Blend;
use super::depth_stencil::DepthStencilTests;
use crate::error::RuntimeError;
use wgpu_types::{ColorTargetState, ColorWrites, DepthStencilState};

pub use super::depth_stencil::{compare, stencil_op, DsOutcome, DsStats};

/// WebGPU's `maxColorAttachments` default.
pub const MAX_COLOR_TARGETS: usize = 8;

/// One colour target's merge state.
#[derive(Clone, Copy, Debug)]
struct TargetMerge {
    format: ColorFormat,
    codec: Codec,
    /// Whether the write mask covers every component of the format.
    full_write: bool,
    /// Whether the write mask lets any component of the format through.
    writes: bool,
    /// `0xFF` for each byte of a texel the write mask lets through.
    byte_mask: [u8; MAX_TEXEL_SIZE],
    blend: Option<Blend>,
}

/// Everything the output merger needs for one draw (see the module
/// documentation).
#[derive(Clone, Debug)]
pub struct MergeState {
    targets: Vec<Option<TargetMerge>>,
    depth_stencil: DepthStencilTests,
}

/// A render-state error.
fn error(message: String) -> RuntimeError {
    RuntimeError::Render { message }
}

impl TargetMerge {
    /// Validate and prepare target `index`.
    fn new(
        index: usize,
        state: &ColorTargetState,
        blend_constant: [f64; 4],
    ) -> Result<TargetMerge, RuntimeError> {
        let format = ColorFormat::from_texture_format(state.format)
            .map_err(|e| error(format!("colour target {index}: {e}")))?;
        let mut byte_mask = [0u8; MAX_TEXEL_SIZE];
        let mut full_write = true;
        let bits = [
            ColorWrites::RED,
            ColorWrites::GREEN,
            ColorWrites::BLUE,
            ColorWrites::ALPHA,
        ];
        for (c, bit) in bits.into_iter().enumerate().take(format.channels()) {
            if state.write_mask.contains(bit) {
                let at = format.component_offset(c);
                byte_mask[at..at + format.component_size()].fill(0xFF);
            } else {
                full_write = false;
            }
        }
        let blend = match state.blend {
            None => None,
            Some(blend) => {
                if format.is_integer() {
                    return Err(error(format!(
                        "colour target {index}: {:?} is an integer format and cannot be blended",
                        state.format
                    )));
                }
                Some(Blend::new(&blend, format.is_unorm(), blend_constant))
            }
        };
        Ok(TargetMerge {
            format,
            codec: format.codec(),
            full_write,
            writes: byte_mask.iter().any(|&b| b != 0),
            byte_mask,
            blend,
        })
    }
}

impl MergeState {
    /// Validate a draw's output state (WebGPU's render pipeline rules that
    /// concern it) and prepare it: `targets[i]` for `@location(i)` (`None`
    /// targets are skipped), the depth/stencil state, the pass's blend
    /// constant and stencil reference (its low 8 bits are used).
    pub fn new(
        targets: &[Option<ColorTargetState>],
        depth_stencil: Option<&DepthStencilState>,
        blend_constant: [f64; 4],
        stencil_reference: u32,
    ) -> Result<MergeState, RuntimeError> {
        if targets.len() > MAX_COLOR_TARGETS {
            return Err(error(format!(
                "{} colour targets, beyond WebGPU's limit of {MAX_COLOR_TARGETS}",
                targets.len()
            )));
        }
        let targets = targets
            .iter()
            .enumerate()
            .map(|(i, t)| {
                t.as_ref()
                    .map(|t| TargetMerge::new(i, t, blend_constant))
                    .transpose()
            })
            .collect::<Result<Vec<_>, _>>()?;
        let depth_stencil = match depth_stencil {
            Some(ds) => DepthStencilTests::new(ds, stencil_reference)?,
            None => DepthStencilTests::default(),
        };
        Ok(MergeState {
            targets,
            depth_stencil,
        })
    }

    /// The first colour target whose blending reads the second source
    /// colour (dual-source blending), with the factor that does.
    pub fn second_source_target(&self) -> Option<(usize, String)> {
        self.targets.iter().enumerate().find_map(|(i, t)| {
            let factor = t.as_ref()?.blend.as_ref()?.second_source_factor()?;
            Some((i, factor))
        })
    }

    /// This state with fragment depth clamped to the viewport's depth range
    /// `[min_depth, max_depth]` (WebGPU `setViewport`: both in `[0, 1]`,
    /// `min_depth <= max_depth`) instead of `[0, 1]`.
    pub fn with_depth_range(
        mut self,
        min_depth: f32,
        max_depth: f32,
    ) -> Result<MergeState, RuntimeError> {
        let inside = |d: f32| (0.0..=1.0).contains(&d);
        if !inside(min_depth) || !inside(max_depth) || min_depth > max_depth {
            return Err(error(format!(
                "viewport depth range [{min_depth}, {max_depth}] is not inside [0, 1] in order"
            )));
        }
        self.depth_stencil.depth_range = [min_depth, max_depth];
        Ok(self)
    }

    /// Number of colour target slots (including `None` ones).
    pub fn target_count(&self) -> usize {
        self.targets.len()
    }

    /// The format of colour target `target`, if there is one.
    pub fn target_format(&self, target: usize) -> Option<ColorFormat> {
        self.target(target).map(|t| t.format)
    }

    /// The depth/stencil format, if the pipeline has one.
    pub fn depth_stencil_format(&self) -> Option<DepthFormat> {
        self.depth_stencil.format()
    }

    /// Whether samples go through a depth test (false without an attachment,
    /// and for `Always` with depth writes off).
    pub fn depth_test_enabled(&self) -> bool {
        self.depth_stencil.depth_test_enabled()
    }

    /// Whether passing samples write their depth.
    pub fn depth_write_enabled(&self) -> bool {
        self.depth_stencil.depth_write_enabled()
    }

    /// Whether the stencil test can reject a sample or the stencil ops can
    /// change a value. False without a stencil aspect, when both faces are
    /// `Always`/`Keep`/`Keep`/`Keep`, and when the masks make the state
    /// inert (no write mask and a test that cannot fail).
    pub fn stencil_enabled(&self) -> bool {
        self.depth_stencil.stencil_enabled()
    }

    /// Whether [`Self::depth_stencil_test`] does anything.
    pub fn depth_stencil_enabled(&self) -> bool {
        self.depth_test_enabled() || self.stencil_enabled()
    }

    /// Whether colour target `target` blends.
    pub fn blending(&self, target: usize) -> bool {
        self.target(target).is_some_and(|t| t.blend.is_some())
    }

    /// Whether colour target `target` exists and its write mask lets any of
    /// its format's components through.
    pub fn writes_color(&self, target: usize) -> bool {
        self.target(target).is_some_and(|t| t.writes)
    }

    /// Whether the pipeline's depth bias is non-zero.
    pub fn depth_bias_enabled(&self) -> bool {
        self.depth_stencil.bias_enabled()
    }

    /// The depth bias to add to a polygon's depth (Vulkan "Depth Bias"):
    /// `o = m * slope_scale + r * constant`, clamped by `clamp` when it is
    /// non-zero. `max_slope` is `m`, the largest of `|dz/dx|` and `|dz/dy|`
    /// over the polygon; `max_depth` is the largest `|z|` of its vertices.
    /// `r`, the minimum resolvable difference, is `1 / (2^n - 1)` for an
    /// `n`-bit unorm depth (as Mesa computes it) and `2^(e - 23)` for
    /// `depth32float`, `e` the exponent of `max_depth`. 0 without a depth
    /// aspect.
    pub fn depth_bias(&self, max_slope: f32, max_depth: f32) -> f32 {
        self.depth_stencil.depth_bias(max_slope, max_depth)
    }

    /// Colour target `target`'s state.
    fn target(&self, target: usize) -> Option<&TargetMerge> {
        self.targets.get(target).and_then(Option::as_ref)
    }

    /// An error unless `att` can be colour target `target` (same format).
    pub fn check_color_attachment(
        &self,
        target: usize,
        att: &ColorAttachment,
    ) -> Result<(), RuntimeError> {
        match self.target(target) {
            Some(t) if t.format == att.format() => Ok(()),
            Some(t) => Err(error(format!(
                "colour target {target} is {:?} in the pipeline but the attachment is {:?}",
                t.format.texture_format(),
                att.format().texture_format()
            ))),
            None => Err(error(format!("the pipeline has no colour target {target}"))),
        }
    }

    /// An error unless `att` matches the pipeline's depth/stencil format.
    pub fn check_depth_stencil_attachment(
        &self,
        att: &DepthStencilAttachment,
    ) -> Result<(), RuntimeError> {
        match self.depth_stencil.format() {
            Some(f) if f == att.format() => Ok(()),
            Some(f) => Err(error(format!(
                "the pipeline's depth/stencil format is {:?} but the attachment is {:?}",
                f.texture_format(),
                att.format().texture_format()
            ))),
            None => Err(error(
                "the pipeline has no depth/stencil state but the pass has a depth/stencil \
                 attachment"
                    .into(),
            )),
        }
    }

    /// The depth and stencil tests for the sample at texel `index` of `att`
    /// (see the module documentation for the order), with fragment depth
    /// `z` (clamped to `[0, 1]`) on a front- or back-facing primitive;
    /// updates the stencil and depth values. `att` must have passed
    /// [`Self::check_depth_stencil_attachment`] and `index` be inside it.
    #[inline]
    pub fn depth_stencil_test(
        &self,
        att: &mut DepthStencilAttachment,
        index: usize,
        z: f32,
        front_facing: bool,
    ) -> DsOutcome {
        self.depth_stencil.test(att, index, z, front_facing)
    }

    /// Write one sample's colour to target `target` at texel `index` of `att`:
    /// `src` is the fragment shader's output bits (`f32` for float and
    /// normalized formats, `u32`/`i32` for integer ones). Blends when the
    /// target blends; components outside the write mask keep their value.
    /// A missing target or an empty write mask writes nothing. `att` must
    /// have passed [`Self::check_color_attachment`] and `index` be inside.
    pub fn write_color(
        &self,
        target: usize,
        att: &mut ColorAttachment,
        index: usize,
        src: [u32; 4],
    ) {
        self.write_color_dual(target, att, index, src, [0; 4])
    }

    /// [`MergeState::write_color`] with the fragment's second source
    /// colour `src1` for dual-source blend factors.
    pub fn write_color_dual(
        &self,
        target: usize,
        att: &mut ColorAttachment,
        index: usize,
        src: [u32; 4],
        src1: [u32; 4],
    ) {
        let Some(t) = self.target(target).filter(|t| t.writes) else {
            return;
        };
        let size = t.codec.texel_size;
        let dst = &mut att.bytes_mut()[index * size..(index + 1) * size];
        let src = match &t.blend {
            None => src,
            Some(blend) => blend
                .apply(
                    src.map(f32::from_bits),
                    src1.map(f32::from_bits),
                    (t.codec.decode)(dst),
                )
                .map(f32::to_bits),
        };
        if t.full_write {
            (t.codec.encode)(src, dst);
        } else {
            let mut texel = [0u8; MAX_TEXEL_SIZE];
            (t.codec.encode)(src, &mut texel[..size]);
            for ((d, n), m) in dst.iter_mut().zip(&texel).zip(&t.byte_mask) {
                *d = (*d & !m) | (n & m);
            }
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use proptest::prelude::*;
    use wgpu_types::{
        BlendComponent, BlendFactor, BlendOperation, BlendState, CompareFunction, DepthBiasState,
        StencilFaceState, StencilOperation, StencilState, TextureFormat,
    };

    const ALL_COMPARES: [CompareFunction; 8] = [
        CompareFunction::Never,
        CompareFunction::Less,
        CompareFunction::Equal,
        CompareFunction::LessEqual,
        CompareFunction::Greater,
        CompareFunction::NotEqual,
        CompareFunction::GreaterEqual,
        CompareFunction::Always,
    ];

    fn depth_state(
        format: TextureFormat,
        compare: CompareFunction,
        write: bool,
        stencil: StencilState,
    ) -> DepthStencilState {
        DepthStencilState {
            format,
            depth_write_enabled: Some(write),
            depth_compare: Some(compare),
            stencil,
            bias: DepthBiasState::default(),
        }
    }

    fn stencil_state(face: StencilFaceState, read_mask: u32, write_mask: u32) -> StencilState {
        StencilState {
            front: face,
            back: face,
            read_mask,
            write_mask,
        }
    }

    fn face(
        compare: CompareFunction,
        fail_op: StencilOperation,
        depth_fail_op: StencilOperation,
        pass_op: StencilOperation,
    ) -> StencilFaceState {
        StencilFaceState {
            compare,
            fail_op,
            depth_fail_op,
            pass_op,
        }
    }

    fn target(
        format: TextureFormat,
        blend: Option<BlendState>,
        mask: ColorWrites,
    ) -> ColorTargetState {
        ColorTargetState {
            format,
            blend,
            write_mask: mask,
        }
    }

    #[test]
    fn every_depth_compare_function_against_the_stored_depth() {
        // (function, passes for z < stored, z == stored, z > stored)
        let expected = [
            (CompareFunction::Never, [false, false, false]),
            (CompareFunction::Less, [true, false, false]),
            (CompareFunction::Equal, [false, true, false]),
            (CompareFunction::LessEqual, [true, true, false]),
            (CompareFunction::Greater, [false, false, true]),
            (CompareFunction::NotEqual, [true, false, true]),
            (CompareFunction::GreaterEqual, [false, true, true]),
            (CompareFunction::Always, [true, true, true]),
        ];
        for (function, passes) in expected {
            let ds = depth_state(
                TextureFormat::Depth32Float,
                function,
                true,
                StencilState::default(),
            );
            let state = MergeState::new(&[], Some(&ds), [0.0; 4], 0).unwrap();
            for (z, pass) in [0.25, 0.5, 0.75].into_iter().zip(passes) {
                let mut att =
                    DepthStencilAttachment::new(TextureFormat::Depth32Float, 1, 1, 1).unwrap();
                att.clear(0.5, 0).unwrap();
                let outcome = state.depth_stencil_test(&mut att, 0, z, true);
                let want = if pass {
                    DsOutcome::Passed
                } else {
                    DsOutcome::DepthFailed
                };
                assert_eq!(outcome, want, "{function:?} z = {z}");
                // written only when passed
                assert_eq!(
                    att.depth()[0],
                    if pass { z } else { 0.5 },
                    "{function:?} z = {z}"
                );
            }
        }
    }

    #[test]
    fn depth_is_quantised_before_the_test_and_the_write() {
        let ds = depth_state(
            TextureFormat::Depth16Unorm,
            CompareFunction::Equal,
            true,
            StencilState::default(),
        );
        let state = MergeState::new(&[], Some(&ds), [0.0; 4], 0).unwrap();
        let mut att = DepthStencilAttachment::new(TextureFormat::Depth16Unorm, 1, 1, 1).unwrap();
        att.clear(0.5, 0).unwrap();
        // 0.500001 * 65535 = 32767.57 -> 32768, the same code as 0.5
        assert_eq!(
            state.depth_stencil_test(&mut att, 0, 0.500001, true),
            DsOutcome::Passed
        );
        // 0.50001 * 65535 = 32768.16 -> 32768 too; 0.5001 -> 32774
        assert_eq!(
            state.depth_stencil_test(&mut att, 0, 0.50001, true),
            DsOutcome::Passed
        );
        assert_eq!(
            state.depth_stencil_test(&mut att, 0, 0.5001, true),
            DsOutcome::DepthFailed
        );
        assert_eq!(att.depth()[0], (32768.0f64 / 65535.0) as f32);

        let ds = depth_state(
            TextureFormat::Depth16Unorm,
            CompareFunction::Always,
            true,
            StencilState::default(),
        );
        let state = MergeState::new(&[], Some(&ds), [0.0; 4], 0).unwrap();
        state.depth_stencil_test(&mut att, 0, 0.25, true);
        // 0.25 * 65535 = 16383.75 -> 16384
        assert_eq!(att.depth()[0], (16384.0f64 / 65535.0) as f32);
    }

    #[test]
    fn fragment_depth_is_clamped_to_zero_one() {
        let ds = depth_state(
            TextureFormat::Depth32Float,
            CompareFunction::Always,
            true,
            StencilState::default(),
        );
        let state = MergeState::new(&[], Some(&ds), [0.0; 4], 0).unwrap();
        let mut att = DepthStencilAttachment::new(TextureFormat::Depth32Float, 2, 1, 1).unwrap();
        state.depth_stencil_test(&mut att, 0, 1.5, true);
        state.depth_stencil_test(&mut att, 1, -0.5, true);
        assert_eq!(att.depth(), [1.0, 0.0]);
        state.depth_stencil_test(&mut att, 0, f32::NAN, true);
        assert_eq!(att.depth(), [0.0, 0.0]);
    }

    #[test]
    fn fragment_depth_is_clamped_to_the_viewport_depth_range() {
        let ds = depth_state(
            TextureFormat::Depth32Float,
            CompareFunction::Always,
            true,
            StencilState::default(),
        );
        let state = MergeState::new(&[], Some(&ds), [0.0; 4], 0)
            .unwrap()
            .with_depth_range(0.25, 0.75)
            .unwrap();
        let mut att = DepthStencilAttachment::new(TextureFormat::Depth32Float, 3, 1, 1).unwrap();
        state.depth_stencil_test(&mut att, 0, 0.9, true);
        state.depth_stencil_test(&mut att, 1, 0.1, true);
        state.depth_stencil_test(&mut att, 2, 0.5, true);
        assert_eq!(att.depth(), [0.75, 0.25, 0.5]);
        let base = MergeState::new(&[], Some(&ds), [0.0; 4], 0).unwrap();
        assert!(base.clone().with_depth_range(0.5, 0.25).is_err());
        assert!(base.clone().with_depth_range(-0.5, 0.25).is_err());
        assert!(base.with_depth_range(0.0, f32::NAN).is_err());
    }

    #[test]
    fn every_stencil_operation() {
        use StencilOperation as S;
        // stored 0xA5, reference 0x3C, full write mask
        let cases = [
            (S::Keep, 0xA5, 0xA5),
            (S::Zero, 0xA5, 0x00),
            (S::Replace, 0xA5, 0x3C),
            (S::Invert, 0xA5, 0x5A),
            (S::IncrementClamp, 0xA5, 0xA6),
            (S::IncrementClamp, 0xFF, 0xFF),
            (S::DecrementClamp, 0xA5, 0xA4),
            (S::DecrementClamp, 0x00, 0x00),
            (S::IncrementWrap, 0xFF, 0x00),
            (S::IncrementWrap, 0x10, 0x11),
            (S::DecrementWrap, 0x00, 0xFF),
            (S::DecrementWrap, 0x10, 0x0F),
        ];
        for (op, stored, want) in cases {
            assert_eq!(stencil_op(op, stored, 0x3C), want, "{op:?} {stored:#x}");
            // through the whole test, as the pass op
            let st = stencil_state(
                face(CompareFunction::Always, S::Keep, S::Keep, op),
                0xFF,
                0xFF,
            );
            let ds = depth_state(TextureFormat::Stencil8, CompareFunction::Always, false, st);
            let ds = DepthStencilState {
                depth_write_enabled: None,
                depth_compare: None,
                ..ds
            };
            let state = MergeState::new(&[], Some(&ds), [0.0; 4], 0x13C).unwrap();
            let mut att = DepthStencilAttachment::new(TextureFormat::Stencil8, 1, 1, 1).unwrap();
            att.clear(0.0, stored as u32).unwrap();
            assert_eq!(
                state.depth_stencil_test(&mut att, 0, 0.0, true),
                DsOutcome::Passed
            );
            assert_eq!(att.stencil()[0], want, "{op:?} {stored:#x}");
        }
    }

    #[test]
    fn stencil_write_mask_keeps_the_masked_bits() {
        use StencilOperation as S;
        let st = stencil_state(
            face(CompareFunction::Always, S::Keep, S::Keep, S::Replace),
            0xFF,
            0x0F,
        );
        let ds = depth_state(
            TextureFormat::Depth24PlusStencil8,
            CompareFunction::Always,
            false,
            st,
        );
        let state = MergeState::new(&[], Some(&ds), [0.0; 4], 0x3C).unwrap();
        let mut att =
            DepthStencilAttachment::new(TextureFormat::Depth24PlusStencil8, 1, 1, 1).unwrap();
        att.clear(0.0, 0xA5).unwrap();
        state.depth_stencil_test(&mut att, 0, 0.0, true);
        // (0xA5 & 0xF0) | (0x3C & 0x0F)
        assert_eq!(att.stencil()[0], 0xAC);
    }

    #[test]
    fn stencil_compare_is_reference_op_stored_under_the_read_mask() {
        use StencilOperation as S;
        // (function, passes for reference 1 against stored 2, 1, 0)
        let expected = [
            (CompareFunction::Never, [false, false, false]),
            (CompareFunction::Less, [true, false, false]),
            (CompareFunction::Equal, [false, true, false]),
            (CompareFunction::LessEqual, [true, true, false]),
            (CompareFunction::Greater, [false, false, true]),
            (CompareFunction::NotEqual, [true, false, true]),
            (CompareFunction::GreaterEqual, [false, true, true]),
            (CompareFunction::Always, [true, true, true]),
        ];
        assert_eq!(expected.map(|e| e.0), ALL_COMPARES);
        for (function, passes) in expected {
            let st = stencil_state(face(function, S::Zero, S::Keep, S::Keep), 0xFF, 0xFF);
            let ds = depth_state(
                TextureFormat::Depth32FloatStencil8,
                CompareFunction::Always,
                false,
                st,
            );
            let state = MergeState::new(&[], Some(&ds), [0.0; 4], 1).unwrap();
            for (stored, pass) in [2u32, 1, 0].into_iter().zip(passes) {
                let mut att =
                    DepthStencilAttachment::new(TextureFormat::Depth32FloatStencil8, 1, 1, 1)
                        .unwrap();
                att.clear(0.0, stored).unwrap();
                let outcome = state.depth_stencil_test(&mut att, 0, 0.0, true);
                let want = if pass {
                    DsOutcome::Passed
                } else {
                    DsOutcome::StencilFailed
                };
                assert_eq!(outcome, want, "{function:?} stored {stored}");
                // the fail op zeroes
                assert_eq!(att.stencil()[0] as u32, if pass { stored } else { 0 });
            }
        }
        // the read mask: 0x13 and 0x23 agree in their low nibble
        let st = stencil_state(
            face(CompareFunction::Equal, S::Keep, S::Keep, S::Keep),
            0x0F,
            0,
        );
        let ds = depth_state(TextureFormat::Stencil8, CompareFunction::Always, false, st);
        let state = MergeState::new(&[], Some(&ds), [0.0; 4], 0x13).unwrap();
        let mut att = DepthStencilAttachment::new(TextureFormat::Stencil8, 1, 1, 1).unwrap();
        att.clear(0.0, 0x23).unwrap();
        assert_eq!(
            state.depth_stencil_test(&mut att, 0, 0.0, true),
            DsOutcome::Passed
        );
        let st = stencil_state(
            face(CompareFunction::Equal, S::Keep, S::Keep, S::Keep),
            0xFF,
            0,
        );
        let ds = depth_state(TextureFormat::Stencil8, CompareFunction::Always, false, st);
        let state = MergeState::new(&[], Some(&ds), [0.0; 4], 0x13).unwrap();
        assert_eq!(
            state.depth_stencil_test(&mut att, 0, 0.0, true),
            DsOutcome::StencilFailed
        );
    }

    #[test]
    fn fail_depth_fail_and_pass_ops_in_vulkan_order() {
        use StencilOperation as S;
        // stencil: pass when reference (5) > stored; fail -> Zero,
        // depth fail -> IncrementClamp, pass -> Replace. Depth Less, writes.
        let front = face(
            CompareFunction::Greater,
            S::Zero,
            S::IncrementClamp,
            S::Replace,
        );
        let st = StencilState {
            front,
            back: face(
                CompareFunction::Always,
                S::Keep,
                S::Invert,
                S::DecrementWrap,
            ),
            read_mask: 0xFF,
            write_mask: 0xFF,
        };
        let ds = depth_state(
            TextureFormat::Depth24PlusStencil8,
            CompareFunction::Less,
            true,
            st,
        );
        let state = MergeState::new(&[], Some(&ds), [0.0; 4], 5).unwrap();
        assert!(
            state.depth_test_enabled() && state.stencil_enabled() && state.depth_write_enabled()
        );
        let mut att =
            DepthStencilAttachment::new(TextureFormat::Depth24PlusStencil8, 4, 1, 1).unwrap();
        att.clear(0.5, 3).unwrap();
        att.stencil_mut()[0] = 9; // stencil fails at texel 0
        let half = att.depth()[0];
        let mut stats = DsStats::default();

        let o = state.depth_stencil_test(&mut att, 0, 0.0, true);
        assert_eq!(
            (o, att.stencil()[0], att.depth()[0]),
            (DsOutcome::StencilFailed, 0, half)
        );
        stats.record(o);
        // depth fails (0.75 >= 0.5): depth-fail op, no depth write
        let o = state.depth_stencil_test(&mut att, 1, 0.75, true);
        assert_eq!(
            (o, att.stencil()[1], att.depth()[1]),
            (DsOutcome::DepthFailed, 4, half)
        );
        stats.record(o);
        // both pass: pass op, depth written (quantised to 24 bits:
        // round(0.25 * 16777215) = 4194304)
        let o = state.depth_stencil_test(&mut att, 2, 0.25, true);
        let quarter = (4194304.0f64 / 16777215.0) as f32;
        assert_eq!(
            (o, att.stencil()[2], att.depth()[2]),
            (DsOutcome::Passed, 5, quarter)
        );
        stats.record(o);
        // back face: its own state
        let o = state.depth_stencil_test(&mut att, 3, 0.75, false);
        assert_eq!((o, att.stencil()[3]), (DsOutcome::DepthFailed, !3u8));
        stats.record(o);
        let o = state.depth_stencil_test(&mut att, 3, 0.25, false);
        assert_eq!((o, att.stencil()[3]), (DsOutcome::Passed, !3u8 - 1));
        stats.record(o);
        assert_eq!(
            stats,
            DsStats {
                stencil_rejected: 1,
                depth_rejected: 2,
                passed: 2
            }
        );
    }

    #[test]
    fn flags_are_decided_up_front() {
        use StencilOperation as S;
        let none = MergeState::new(&[], None, [0.0; 4], 0).unwrap();
        assert!(
            !none.depth_test_enabled() && !none.stencil_enabled() && !none.depth_stencil_enabled()
        );

        let ds = depth_state(
            TextureFormat::Depth32Float,
            CompareFunction::Always,
            false,
            StencilState::default(),
        );
        let s = MergeState::new(&[], Some(&ds), [0.0; 4], 0).unwrap();
        assert!(!s.depth_test_enabled() && !s.stencil_enabled());
        let ds = depth_state(
            TextureFormat::Depth32Float,
            CompareFunction::Always,
            true,
            StencilState::default(),
        );
        assert!(MergeState::new(&[], Some(&ds), [0.0; 4], 0)
            .unwrap()
            .depth_test_enabled());

        let inert = face(CompareFunction::Always, S::Keep, S::Keep, S::Keep);
        let ds = depth_state(
            TextureFormat::Stencil8,
            CompareFunction::Always,
            false,
            stencil_state(inert, 0xFF, 0xFF),
        );
        assert!(!MergeState::new(&[], Some(&ds), [0.0; 4], 0)
            .unwrap()
            .stencil_enabled());
        // zero masks: writes cannot happen and Equal compares 0 == 0
        let f = face(CompareFunction::Equal, S::Replace, S::Replace, S::Replace);
        let ds = depth_state(
            TextureFormat::Stencil8,
            CompareFunction::Always,
            false,
            stencil_state(f, 0, 0),
        );
        assert!(!MergeState::new(&[], Some(&ds), [0.0; 4], 0)
            .unwrap()
            .stencil_enabled());
        // ...but Less with a zero read mask rejects everything (0 < 0)
        let f = face(CompareFunction::Less, S::Keep, S::Keep, S::Keep);
        let ds = depth_state(
            TextureFormat::Stencil8,
            CompareFunction::Always,
            false,
            stencil_state(f, 0, 0),
        );
        let s = MergeState::new(&[], Some(&ds), [0.0; 4], 0).unwrap();
        assert!(s.stencil_enabled());
        let mut att = DepthStencilAttachment::new(TextureFormat::Stencil8, 1, 1, 1).unwrap();
        assert_eq!(
            s.depth_stencil_test(&mut att, 0, 0.0, true),
            DsOutcome::StencilFailed
        );

        let targets = [
            Some(target(TextureFormat::Rgba8Unorm, None, ColorWrites::ALL)),
            None,
            Some(target(
                TextureFormat::Rgba8Unorm,
                Some(BlendState::ALPHA_BLENDING),
                ColorWrites::empty(),
            )),
            // r8unorm has no green: a green-only mask writes nothing
            Some(target(TextureFormat::R8Unorm, None, ColorWrites::GREEN)),
            Some(target(
                TextureFormat::Rgba16Float,
                Some(BlendState::REPLACE),
                ColorWrites::RED,
            )),
        ];
        let s = MergeState::new(&targets, None, [0.0; 4], 0).unwrap();
        assert_eq!(s.target_count(), 5);
        assert_eq!(
            (0..6)
                .map(|t| (s.writes_color(t), s.blending(t)))
                .collect::<Vec<_>>(),
            [
                (true, false),
                (false, false),
                (false, true),
                (false, false),
                (true, true),
                (false, false)
            ]
        );
        assert_eq!(s.target_format(4), Some(ColorFormat::Rgba16Float));
        assert_eq!(s.target_format(1), None);
    }

    #[test]
    fn invalid_state_is_an_error_naming_it() {
        let e = MergeState::new(&vec![None; 9], None, [0.0; 4], 0).unwrap_err();
        assert!(e.to_string().contains("9 colour targets"), "{e}");
        let dual = BlendState {
            color: BlendComponent {
                src_factor: BlendFactor::One,
                dst_factor: BlendFactor::OneMinusSrc1Alpha,
                operation: BlendOperation::Add,
            },
            alpha: BlendComponent::REPLACE,
        };
        // Dual-source factors are state the draw checks against its shader
        // and targets (`render::merge_state`); here they are found.
        let s = MergeState::new(
            &[
                None,
                Some(target(
                    TextureFormat::Rgba8Unorm,
                    Some(dual),
                    ColorWrites::ALL,
                )),
            ],
            None,
            [0.0; 4],
            0,
        )
        .unwrap();
        assert_eq!(
            s.second_source_target(),
            Some((1, "colour dst_factor OneMinusSrc1Alpha".to_string()))
        );
        let e = MergeState::new(
            &[Some(target(
                TextureFormat::Rgba8Uint,
                Some(BlendState::REPLACE),
                ColorWrites::ALL,
            ))],
            None,
            [0.0; 4],
            0,
        )
        .unwrap_err();
        assert!(e.to_string().contains("Rgba8Uint"), "{e}");
        let e = MergeState::new(
            &[Some(target(
                TextureFormat::Rgb10a2Unorm,
                None,
                ColorWrites::ALL,
            ))],
            None,
            [0.0; 4],
            0,
        )
        .unwrap_err();
        assert!(e.to_string().contains("Rgb10a2Unorm"), "{e}");

        let ds = depth_state(
            TextureFormat::Stencil8,
            CompareFunction::Less,
            false,
            StencilState::default(),
        );
        let e = MergeState::new(&[], Some(&ds), [0.0; 4], 0).unwrap_err();
        assert!(e.to_string().contains("no depth aspect"), "{e}");
        let ds = DepthStencilState {
            depth_compare: None,
            ..depth_state(
                TextureFormat::Depth16Unorm,
                CompareFunction::Less,
                true,
                StencilState::default(),
            )
        };
        let e = MergeState::new(&[], Some(&ds), [0.0; 4], 0).unwrap_err();
        assert!(e.to_string().contains("depth_compare"), "{e}");
        let f = face(
            CompareFunction::Less,
            StencilOperation::Keep,
            StencilOperation::Keep,
            StencilOperation::Keep,
        );
        let ds = depth_state(
            TextureFormat::Depth32Float,
            CompareFunction::Less,
            true,
            stencil_state(f, 0xFF, 0xFF),
        );
        let e = MergeState::new(&[], Some(&ds), [0.0; 4], 0).unwrap_err();
        assert!(e.to_string().contains("no stencil aspect"), "{e}");
        let ds = depth_state(
            TextureFormat::Rgba8Unorm,
            CompareFunction::Less,
            true,
            StencilState::default(),
        );
        let e = MergeState::new(&[], Some(&ds), [0.0; 4], 0).unwrap_err();
        assert!(e.to_string().contains("Rgba8Unorm"), "{e}");
    }

    #[test]
    fn attachments_are_checked_against_the_state() {
        let s = MergeState::new(
            &[Some(target(
                TextureFormat::Rgba8Unorm,
                None,
                ColorWrites::ALL,
            ))],
            None,
            [0.0; 4],
            0,
        )
        .unwrap();
        let ok = ColorAttachment::new(TextureFormat::Rgba8Unorm, 1, 1, 1).unwrap();
        let bad = ColorAttachment::new(TextureFormat::Bgra8Unorm, 1, 1, 1).unwrap();
        assert!(s.check_color_attachment(0, &ok).is_ok());
        assert!(s
            .check_color_attachment(0, &bad)
            .unwrap_err()
            .to_string()
            .contains("Bgra8Unorm"));
        assert!(s.check_color_attachment(1, &ok).is_err());
        let d = DepthStencilAttachment::new(TextureFormat::Depth16Unorm, 1, 1, 1).unwrap();
        assert!(s.check_depth_stencil_attachment(&d).is_err());
        let ds = depth_state(
            TextureFormat::Depth32Float,
            CompareFunction::Less,
            true,
            StencilState::default(),
        );
        let s = MergeState::new(&[], Some(&ds), [0.0; 4], 0).unwrap();
        assert!(s
            .check_depth_stencil_attachment(&d)
            .unwrap_err()
            .to_string()
            .contains("Depth16Unorm"));
    }

    /// Blend `src` onto an `rgba32float` texel holding `dst` with `blend`.
    fn blend_float(
        blend: BlendState,
        src: [f32; 4],
        dst: [f32; 4],
        constant: [f64; 4],
    ) -> [f32; 4] {
        let s = MergeState::new(
            &[Some(target(
                TextureFormat::Rgba32Float,
                Some(blend),
                ColorWrites::ALL,
            ))],
            None,
            constant,
            0,
        )
        .unwrap();
        let mut att = ColorAttachment::new(TextureFormat::Rgba32Float, 1, 1, 1).unwrap();
        att.bytes_mut()
            .copy_from_slice(&dst.map(f32::to_le_bytes).concat());
        s.write_color(0, &mut att, 0, src.map(f32::to_bits));
        att.decode_texel(0, 0, 0).unwrap()
    }

    fn both(component: BlendComponent) -> BlendState {
        BlendState {
            color: component,
            alpha: component,
        }
    }

    const S: [f32; 4] = [0.5, 0.25, 1.0, 0.75];
    const D: [f32; 4] = [0.25, 0.5, 0.0, 0.5];
    const C: [f64; 4] = [0.125, 0.5, 0.75, 0.25];

    #[test]
    fn every_blend_factor() {
        use BlendFactor as F;
        // src * factor (dst factor Zero), by hand from S, D and C above
        let cases = [
            (F::Zero, [0.0, 0.0, 0.0, 0.0]),
            (F::One, [0.5, 0.25, 1.0, 0.75]),
            (F::Src, [0.25, 0.0625, 1.0, 0.5625]),
            (F::OneMinusSrc, [0.25, 0.1875, 0.0, 0.1875]),
            (F::SrcAlpha, [0.375, 0.1875, 0.75, 0.5625]),
            (F::OneMinusSrcAlpha, [0.125, 0.0625, 0.25, 0.1875]),
            (F::Dst, [0.125, 0.125, 0.0, 0.375]),
            (F::OneMinusDst, [0.375, 0.125, 1.0, 0.375]),
            (F::DstAlpha, [0.25, 0.125, 0.5, 0.375]),
            (F::OneMinusDstAlpha, [0.25, 0.125, 0.5, 0.375]),
            // min(0.75, 1 - 0.5) = 0.5 for colour, 1 for alpha
            (F::SrcAlphaSaturated, [0.25, 0.125, 0.5, 0.75]),
            (F::Constant, [0.0625, 0.125, 0.75, 0.1875]),
            (F::OneMinusConstant, [0.4375, 0.125, 0.25, 0.5625]),
        ];
        for (factor, want) in cases {
            let blend = both(BlendComponent {
                src_factor: factor,
                dst_factor: F::Zero,
                operation: BlendOperation::Add,
            });
            assert_eq!(blend_float(blend, S, D, C), want, "{factor:?}");
        }
        // as destination factors
        let over = BlendState::PREMULTIPLIED_ALPHA_BLENDING;
        // s + d * (1 - 0.75)
        assert_eq!(blend_float(over, S, D, C), [0.5625, 0.375, 1.0, 0.875]);
        let dst_dst = both(BlendComponent {
            src_factor: F::Zero,
            dst_factor: F::Dst,
            operation: BlendOperation::Add,
        });
        assert_eq!(blend_float(dst_dst, S, D, C), [0.0625, 0.25, 0.0, 0.25]);
        let dst_const = both(BlendComponent {
            src_factor: F::Zero,
            dst_factor: F::OneMinusConstant,
            operation: BlendOperation::Add,
        });
        assert_eq!(blend_float(dst_const, S, D, C), [0.21875, 0.25, 0.0, 0.375]);
    }

    #[test]
    fn dual_source_factors_read_the_second_colour() {
        use BlendFactor as F;
        let s1 = [0.5f32, 0.75, 0.25, 0.5];
        let dual = |blend: BlendState, dst: [f32; 4]| {
            let s = MergeState::new(
                &[Some(target(
                    TextureFormat::Rgba8Unorm,
                    Some(blend),
                    ColorWrites::ALL,
                ))],
                None,
                [0.0; 4],
                0,
            )
            .unwrap();
            let mut att = ColorAttachment::new(TextureFormat::Rgba8Unorm, 1, 1, 1).unwrap();
            att.bytes_mut()
                .copy_from_slice(&dst.map(|c| (c * 255.0) as u8));
            s.write_color_dual(0, &mut att, 0, S.map(f32::to_bits), s1.map(f32::to_bits));
            att.texel(0, 0, 0).unwrap().to_vec()
        };
        // src * src1 (Src1 as the source factor), dst zero:
        // [0.25, 0.1875, 0.25, 0.375] in unorm8.
        let src1 = both(BlendComponent {
            src_factor: F::Src1,
            dst_factor: F::Zero,
            operation: BlendOperation::Add,
        });
        assert_eq!(dual(src1, [1.0; 4]), [64, 48, 64, 96]);
        // The classic use: src + dst * (1 - src1), per channel.
        let mask = both(BlendComponent {
            src_factor: F::One,
            dst_factor: F::OneMinusSrc1,
            operation: BlendOperation::Add,
        });
        // [0.5 + 0.5, 0.25 + 0.25, 1.0 + 0.75, 0.75 + 0.5] clamped.
        assert_eq!(dual(mask, [1.0; 4]), [255, 128, 255, 255]);
        // Alpha of the second colour: src * 0.5 + dst * (1 - 0.5).
        let alpha = both(BlendComponent {
            src_factor: F::Src1Alpha,
            dst_factor: F::OneMinusSrc1Alpha,
            operation: BlendOperation::Add,
        });
        // [0.25 + 0, 0.125 + 0, 0.5 + 0, 0.375 + 0]
        assert_eq!(dual(alpha, [0.0; 4]), [64, 32, 128, 96]);
    }

    #[test]
    fn every_blend_operation() {
        use BlendOperation as O;
        let cases = [
            (O::Add, [0.75, 0.75, 1.0, 1.25]),
            (O::Subtract, [0.25, -0.25, 1.0, 0.25]),
            (O::ReverseSubtract, [-0.25, 0.25, -1.0, -0.25]),
            (O::Min, [0.25, 0.25, 0.0, 0.5]),
            (O::Max, [0.5, 0.5, 1.0, 0.75]),
        ];
        for (operation, want) in cases {
            let blend = both(BlendComponent {
                src_factor: BlendFactor::One,
                dst_factor: BlendFactor::One,
                operation,
            });
            assert_eq!(blend_float(blend, S, D, C), want, "{operation:?}");
        }
        // min and max ignore the factors
        for (operation, want) in [
            (O::Min, [0.25, 0.25, 0.0, 0.5]),
            (O::Max, [0.5, 0.5, 1.0, 0.75]),
        ] {
            let blend = both(BlendComponent {
                src_factor: BlendFactor::Zero,
                dst_factor: BlendFactor::Constant,
                operation,
            });
            assert_eq!(blend_float(blend, S, D, C), want, "{operation:?}");
        }
        // colour and alpha separately: colour subtracts, alpha takes the max
        let split = BlendState {
            color: BlendComponent {
                src_factor: BlendFactor::One,
                dst_factor: BlendFactor::One,
                operation: O::Subtract,
            },
            alpha: BlendComponent {
                src_factor: BlendFactor::One,
                dst_factor: BlendFactor::One,
                operation: O::Max,
            },
        };
        assert_eq!(blend_float(split, S, D, C), [0.25, -0.25, 1.0, 0.75]);
    }

    /// Blend `src` onto a one-texel `format` attachment holding `dst` bytes.
    fn blend_bytes(
        format: TextureFormat,
        blend: Option<BlendState>,
        mask: ColorWrites,
        src: [f32; 4],
        dst: &[u8],
        constant: [f64; 4],
    ) -> Vec<u8> {
        let s = MergeState::new(&[Some(target(format, blend, mask))], None, constant, 0).unwrap();
        let mut att = ColorAttachment::new(format, 1, 1, 1).unwrap();
        att.bytes_mut().copy_from_slice(dst);
        s.check_color_attachment(0, &att).unwrap();
        s.write_color(0, &mut att, 0, src.map(f32::to_bits));
        att.bytes().to_vec()
    }

    #[test]
    fn zero_factors_do_not_propagate_nan_or_infinity() {
        let nan = [f32::NAN, f32::INFINITY, f32::NEG_INFINITY, f32::NAN];
        assert_eq!(blend_float(BlendState::REPLACE, S, nan, C), S);
        let dst_only = both(BlendComponent {
            src_factor: BlendFactor::Zero,
            dst_factor: BlendFactor::One,
            operation: BlendOperation::ReverseSubtract,
        });
        assert_eq!(blend_float(dst_only, nan, D, C), D);
        let neg = both(BlendComponent {
            src_factor: BlendFactor::Zero,
            dst_factor: BlendFactor::One,
            operation: BlendOperation::Subtract,
        });
        assert_eq!(blend_float(neg, nan, D, C), D.map(|d| -d));
        let nothing = both(BlendComponent {
            src_factor: BlendFactor::Zero,
            dst_factor: BlendFactor::Zero,
            operation: BlendOperation::Add,
        });
        assert_eq!(blend_float(nothing, nan, nan, C), [0.0; 4]);
    }

    #[test]
    fn unorm_targets_clamp_source_destination_and_constant() {
        let sub = both(BlendComponent {
            src_factor: BlendFactor::One,
            dst_factor: BlendFactor::One,
            operation: BlendOperation::Subtract,
        });
        // clamp(2) - 128/255 = 0.498 -> 127 (unclamped it would be 255);
        // clamp(-1) - 0 = 0
        let out = blend_bytes(
            TextureFormat::Rgba8Unorm,
            Some(sub),
            ColorWrites::ALL,
            [2.0, -1.0, 0.5, 1.0],
            &[128, 0, 0, 0],
            C,
        );
        assert_eq!(out, [127, 0, 128, 255]);
        let constant = both(BlendComponent {
            src_factor: BlendFactor::Constant,
            dst_factor: BlendFactor::Zero,
            operation: BlendOperation::Add,
        });
        // 0.5 * clamp(2.0) = 0.5 -> 128, 0.5 * clamp(-1) = 0
        let out = blend_bytes(
            TextureFormat::Rgba8Unorm,
            Some(constant),
            ColorWrites::ALL,
            [0.5; 4],
            &[0; 4],
            [2.0, -1.0, 1.0, 0.5],
        );
        assert_eq!(out, [128, 0, 128, 64]);
        // a float target keeps the constant as given: 0.5 * 2 = 1, 0.5 * -1
        let f = blend_float(constant, [0.5; 4], [0.0; 4], [2.0, -1.0, 1.0, 0.5]);
        assert_eq!(f, [1.0, -0.5, 0.5, 0.25]);
    }

    #[test]
    fn srgb_targets_blend_in_linear_space() {
        // dst code 188 is linear 0.502886; 0.5 * 0.5 + 0.502886 * 0.5 =
        // 0.501443 -> code 188; alpha 0.5 + 1 * 0.5 = 1
        let out = blend_bytes(
            TextureFormat::Rgba8UnormSrgb,
            Some(BlendState::ALPHA_BLENDING),
            ColorWrites::ALL,
            [0.5, 0.5, 0.5, 0.5],
            &[188, 188, 188, 255],
            [0.0; 4],
        );
        assert_eq!(out, [188, 188, 188, 255]);
        // dst code 64 is linear 0.051269; 0.25 + 0.051269 * 0.5 = 0.275635
        // -> code 143 (blending the codes would give 96)
        let out = blend_bytes(
            TextureFormat::Bgra8UnormSrgb,
            Some(BlendState::PREMULTIPLIED_ALPHA_BLENDING),
            ColorWrites::ALL,
            [0.25, 0.25, 0.25, 0.5],
            &[64, 64, 64, 0],
            [0.0; 4],
        );
        assert_eq!(out, [143, 143, 143, 128]);
    }

    #[test]
    fn write_mask_keeps_masked_components() {
        let out = blend_bytes(
            TextureFormat::Rgba8Unorm,
            None,
            ColorWrites::RED | ColorWrites::ALPHA,
            [1.0; 4],
            &[1, 2, 3, 4],
            C,
        );
        assert_eq!(out, [255, 2, 3, 255]);
        // bgra: red is byte 2
        let out = blend_bytes(
            TextureFormat::Bgra8Unorm,
            None,
            ColorWrites::RED,
            [1.0; 4],
            &[1, 2, 3, 4],
            C,
        );
        assert_eq!(out, [1, 2, 255, 4]);
        let out = blend_bytes(
            TextureFormat::Rgba16Float,
            None,
            ColorWrites::GREEN,
            [1.0; 4],
            &[9; 8],
            C,
        );
        assert_eq!(out, [9, 9, 0x00, 0x3C, 9, 9, 9, 9]);
        let out = blend_bytes(
            TextureFormat::Rgba8Unorm,
            None,
            ColorWrites::empty(),
            [1.0; 4],
            &[1, 2, 3, 4],
            C,
        );
        assert_eq!(out, [1, 2, 3, 4]);
        // with blending: additive on blue only
        let out = blend_bytes(
            TextureFormat::Rgba8Unorm,
            Some(BlendState::ADDITIVE),
            ColorWrites::BLUE,
            [0.5; 4],
            &[1, 2, 3, 4],
            C,
        );
        // 3/255 + 0.5 -> (3 + 127.5) = 130.5 + 0.5 -> 131
        assert_eq!(out, [1, 2, 131, 4]);
    }

    #[test]
    fn writes_without_blending_encode_the_source() {
        let out = blend_bytes(
            TextureFormat::Rgba8UnormSrgb,
            None,
            ColorWrites::ALL,
            [0.5, 0.2, f32::NAN, 2.0],
            &[0; 4],
            C,
        );
        assert_eq!(out, [188, 124, 0, 255]);
        let s = MergeState::new(
            &[Some(target(TextureFormat::R32Uint, None, ColorWrites::ALL))],
            None,
            C,
            0,
        )
        .unwrap();
        let mut att = ColorAttachment::new(TextureFormat::R32Uint, 2, 1, 1).unwrap();
        s.write_color(0, &mut att, 1, [0xDEAD_BEEF, 0, 0, 0]);
        assert_eq!(att.bytes(), [0, 0, 0, 0, 0xEF, 0xBE, 0xAD, 0xDE]);
        // a missing target writes nothing
        s.write_color(3, &mut att, 0, [7, 0, 0, 0]);
        assert_eq!(att.bytes()[..4], [0, 0, 0, 0]);
    }

    #[test]
    fn depth_bias_follows_vulkan() {
        let mut ds = depth_state(
            TextureFormat::Depth16Unorm,
            CompareFunction::Less,
            true,
            StencilState::default(),
        );
        ds.bias = DepthBiasState {
            constant: 2,
            slope_scale: 0.5,
            clamp: 0.0,
        };
        let s = MergeState::new(&[], Some(&ds), [0.0; 4], 0).unwrap();
        assert!(s.depth_bias_enabled());
        // 0.25 * 0.5 + 2 / 65535
        assert_eq!(s.depth_bias(0.25, 0.9), 0.125 + 2.0 / 65535.0);
        ds.bias.clamp = 0.1;
        let s = MergeState::new(&[], Some(&ds), [0.0; 4], 0).unwrap();
        assert_eq!(s.depth_bias(0.25, 0.9), 0.1);
        ds.bias = DepthBiasState {
            constant: -4,
            slope_scale: 0.0,
            clamp: -1e-6,
        };
        ds.format = TextureFormat::Depth32Float;
        let s = MergeState::new(&[], Some(&ds), [0.0; 4], 0).unwrap();
        // max depth 0.75 has exponent -1: r = 2^-24, -4 * 2^-24 = -2.38e-7,
        // above the clamp -1e-6
        assert_eq!(s.depth_bias(0.0, 0.75), -4.0 * f32::powi(2.0, -24));
        ds.bias.constant = -100;
        let s = MergeState::new(&[], Some(&ds), [0.0; 4], 0).unwrap();
        assert_eq!(s.depth_bias(0.0, 0.75), -1e-6);
        ds.bias = DepthBiasState::default();
        let s = MergeState::new(&[], Some(&ds), [0.0; 4], 0).unwrap();
        assert!(!s.depth_bias_enabled());
        assert_eq!(s.depth_bias(1.0, 1.0), 0.0);
    }

    const ALL_OPS: [StencilOperation; 8] = [
        StencilOperation::Keep,
        StencilOperation::Zero,
        StencilOperation::Replace,
        StencilOperation::Invert,
        StencilOperation::IncrementClamp,
        StencilOperation::DecrementClamp,
        StencilOperation::IncrementWrap,
        StencilOperation::DecrementWrap,
    ];

    const FLOAT_FORMATS: [TextureFormat; 9] = [
        TextureFormat::Rgba8Unorm,
        TextureFormat::Rgba8UnormSrgb,
        TextureFormat::Bgra8Unorm,
        TextureFormat::Bgra8UnormSrgb,
        TextureFormat::Rgba16Float,
        TextureFormat::Rgba32Float,
        TextureFormat::R32Float,
        TextureFormat::Rg32Float,
        TextureFormat::Rg8Unorm,
    ];

    proptest! {
        #[test]
        fn stencil_bits_outside_the_write_mask_never_change(
            stored: u8, reference: u8, read_mask: u8, write_mask: u8,
            compare in 0usize..8, fail in 0usize..8, depth_fail in 0usize..8, pass in 0usize..8,
            z in 0.0f32..=1.0, front: bool,
        ) {
            let f = face(ALL_COMPARES[compare], ALL_OPS[fail], ALL_OPS[depth_fail], ALL_OPS[pass]);
            let st = stencil_state(f, read_mask as u32, write_mask as u32);
            let ds = depth_state(TextureFormat::Depth24PlusStencil8, CompareFunction::Less, false, st);
            let state = MergeState::new(&[], Some(&ds), [0.0; 4], reference as u32).unwrap();
            let mut att = DepthStencilAttachment::new(TextureFormat::Depth24PlusStencil8, 1, 1, 1).unwrap();
            att.clear(0.5, stored as u32).unwrap();
            let outcome = state.depth_stencil_test(&mut att, 0, z, front);
            let new = att.stencil()[0];
            prop_assert_eq!(new & !write_mask, stored & !write_mask);
            // the outcome picks the op, applied once
            let op = match outcome {
                DsOutcome::StencilFailed => ALL_OPS[fail],
                DsOutcome::DepthFailed => ALL_OPS[depth_fail],
                DsOutcome::Passed => ALL_OPS[pass],
            };
            let want = stencil_op(op, stored, reference);
            prop_assert_eq!(new & write_mask, want & write_mask);
            prop_assert_eq!(att.depth()[0], att.format().quantise(0.5));
        }

        #[test]
        fn replace_blending_writes_what_no_blending_writes(
            v in proptest::array::uniform4(0.0f32..=1.0), old in proptest::array::uniform16(any::<u8>()),
            mask in 0u32..16,
        ) {
            let mask = ColorWrites::from_bits_truncate(mask);
            for format in FLOAT_FORMATS {
                let size = ColorFormat::from_texture_format(format).unwrap().texel_size();
                let plain = blend_bytes(format, None, mask, v, &old[..size], C);
                let replaced = blend_bytes(format, Some(BlendState::REPLACE), mask, v, &old[..size], C);
                prop_assert_eq!(&plain, &replaced, "{:?}", format);
            }
        }

        #[test]
        fn less_equal_with_writes_keeps_the_nearest_depth(zs in proptest::collection::vec(-0.5f32..1.5, 1..20)) {
            let ds = depth_state(TextureFormat::Depth16Unorm, CompareFunction::LessEqual, true, StencilState::default());
            let state = MergeState::new(&[], Some(&ds), [0.0; 4], 0).unwrap();
            let mut att = DepthStencilAttachment::new(TextureFormat::Depth16Unorm, 1, 1, 1).unwrap();
            att.clear(1.0, 0).unwrap();
            for &z in &zs {
                state.depth_stencil_test(&mut att, 0, z, true);
            }
            let nearest = zs.iter().map(|z| z.clamp(0.0, 1.0)).fold(1.0f32, f32::min);
            prop_assert_eq!(att.depth()[0], ((nearest as f64 * 65535.0 + 0.5).floor() / 65535.0) as f32);
        }
    }
}
