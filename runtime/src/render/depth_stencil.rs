//! The depth and stencil tests (WebGPU "Output Merging",
//! <https://www.w3.org/TR/webgpu/#output-merging>, depth-stencil state;
//! Vulkan "Fragment Operations": "Stencil Test", "Depth Test", "Depth
//! Bias"): validated and prepared once per draw ([`DepthStencilTests`]),
//! run per sample.
//!
//! **Order** (Vulkan): stencil test (reference and stored value both ANDed
//! with the read mask, `reference OP stored`, the face's state), depth test
//! (`z OP stored`, both quantised to the format), then the stencil op for
//! fail, depth-fail or pass under the write mask, and the depth write when
//! enabled and both tests passed. Fragment depth is clamped first to the
//! viewport's depth range (`[0, 1]` unless narrowed; NaN is taken as the
//! range's minimum, a wgsim choice).

use super::attachment::DepthStencilAttachment;
use super::texel_format::DepthFormat;
use crate::error::RuntimeError;
use wgpu_types::{
    CompareFunction, DepthBiasState, DepthStencilState, StencilFaceState, StencilOperation,
};

/// The result of the depth and stencil tests for one sample.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum DsOutcome {
    /// The stencil test failed: the sample is discarded.
    StencilFailed,
    /// The stencil test passed and the depth test failed: discarded.
    DepthFailed,
    /// Both passed: the sample's colour is written.
    Passed,
}

/// Counts of [`DsOutcome`]s, for statistics.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub struct DsStats {
    /// Samples rejected by the stencil test.
    pub stencil_rejected: u64,
    /// Samples rejected by the depth test.
    pub depth_rejected: u64,
    /// Samples that passed both tests.
    pub passed: u64,
}

impl DsStats {
    /// Count one outcome.
    pub fn record(&mut self, outcome: DsOutcome) {
        match outcome {
            DsOutcome::StencilFailed => self.stencil_rejected += 1,
            DsOutcome::DepthFailed => self.depth_rejected += 1,
            DsOutcome::Passed => self.passed += 1,
        }
    }
}

/// A render-state error.
fn error(message: String) -> RuntimeError {
    RuntimeError::Render { message }
}

/// The depth test, when enabled.
#[derive(Clone, Copy, Debug)]
struct DepthTest {
    compare: CompareFunction,
    write: bool,
}

/// The stencil test, when it can reject a sample or change a value.
#[derive(Clone, Copy, Debug)]
struct StencilTest {
    front: StencilFaceState,
    back: StencilFaceState,
    read_mask: u8,
    write_mask: u8,
    /// The reference's low 8 bits (the stencil aspect's width).
    reference: u8,
}

/// A draw's depth and stencil tests and depth bias, ready for the hot
/// path; [`DepthStencilTests::default`] is a pipeline without
/// depth-stencil state.
#[derive(Clone, Debug)]
pub(crate) struct DepthStencilTests {
    format: Option<DepthFormat>,
    /// The viewport's depth range `[min, max]`, fragment depth is clamped to.
    pub(crate) depth_range: [f32; 2],
    depth: Option<DepthTest>,
    stencil: Option<StencilTest>,
    bias: DepthBiasState,
}

impl Default for DepthStencilTests {
    fn default() -> Self {
        DepthStencilTests {
            format: None,
            depth_range: [0.0, 1.0],
            depth: None,
            stencil: None,
            bias: DepthBiasState::default(),
        }
    }
}

/// Whether `a OP b` holds (WebGPU `GPUCompareFunction`, `a` the new value).
pub fn compare<T: PartialOrd>(function: CompareFunction, a: T, b: T) -> bool {
    match function {
        CompareFunction::Never => false,
        CompareFunction::Less => a < b,
        CompareFunction::Equal => a == b,
        CompareFunction::LessEqual => a <= b,
        CompareFunction::Greater => a > b,
        CompareFunction::NotEqual => a != b,
        CompareFunction::GreaterEqual => a >= b,
        CompareFunction::Always => true,
    }
}

/// The stencil value `op` makes of `stored` (before the write mask).
pub fn stencil_op(op: StencilOperation, stored: u8, reference: u8) -> u8 {
    match op {
        StencilOperation::Keep => stored,
        StencilOperation::Zero => 0,
        StencilOperation::Replace => reference,
        StencilOperation::Invert => !stored,
        StencilOperation::IncrementClamp => stored.saturating_add(1),
        StencilOperation::DecrementClamp => stored.saturating_sub(1),
        StencilOperation::IncrementWrap => stored.wrapping_add(1),
        StencilOperation::DecrementWrap => stored.wrapping_sub(1),
    }
}

/// Whether a face's stencil state can reject a sample or write a value.
fn stencil_face_active(face: &StencilFaceState, read_mask: u8, write_mask: u8) -> bool {
    // With a zero read mask the test compares 0 with 0.
    let can_fail = face.compare != CompareFunction::Always
        && (read_mask != 0 || !compare(face.compare, 0u8, 0u8));
    can_fail || (write_mask != 0 && !face.is_read_only())
}

impl DepthStencilTests {
    /// Validate `ds` (WebGPU's render pipeline rules that concern it) and
    /// prepare its tests, with the pass's stencil reference (its low 8 bits
    /// are used).
    pub(crate) fn new(
        ds: &DepthStencilState,
        stencil_reference: u32,
    ) -> Result<DepthStencilTests, RuntimeError> {
        let mut tests = DepthStencilTests::default();
        tests.set(ds, stencil_reference)?;
        Ok(tests)
    }

    /// Validate and prepare the depth and stencil tests.
    fn set(&mut self, ds: &DepthStencilState, stencil_reference: u32) -> Result<(), RuntimeError> {
        let format = DepthFormat::from_texture_format(ds.format)?;
        let write = ds.depth_write_enabled.unwrap_or(false);
        let stencil = &ds.stencil;
        let uses_depth_fail = stencil.front.depth_fail_op != StencilOperation::Keep
            || stencil.back.depth_fail_op != StencilOperation::Keep;
        if !format.has_depth()
            && (write
                || ds
                    .depth_compare
                    .is_some_and(|c| c != CompareFunction::Always))
        {
            return Err(error(format!(
                "depth/stencil format {:?} has no depth aspect, but the depth test or depth \
                 writes are enabled",
                ds.format
            )));
        }
        if format.has_depth() && ds.depth_compare.is_none() && (write || uses_depth_fail) {
            return Err(error(
                "depth_compare is required when depth writes are enabled or a stencil \
                 depth_fail_op is not Keep"
                    .into(),
            ));
        }
        let default_face = StencilFaceState::IGNORE;
        if !format.has_stencil() && (stencil.front != default_face || stencil.back != default_face)
        {
            return Err(error(format!(
                "depth/stencil format {:?} has no stencil aspect, but the stencil faces are not \
                 the default (Always, Keep, Keep, Keep)",
                ds.format
            )));
        }
        let compare = ds.depth_compare.unwrap_or(CompareFunction::Always);
        if format.has_depth() && (compare != CompareFunction::Always || write) {
            self.depth = Some(DepthTest { compare, write });
        }
        let (read_mask, write_mask) = (stencil.read_mask as u8, stencil.write_mask as u8);
        if format.has_stencil()
            && (stencil_face_active(&stencil.front, read_mask, write_mask)
                || stencil_face_active(&stencil.back, read_mask, write_mask))
        {
            self.stencil = Some(StencilTest {
                front: stencil.front,
                back: stencil.back,
                read_mask,
                write_mask,
                reference: stencil_reference as u8,
            });
        }
        self.format = Some(format);
        self.bias = ds.bias;
        Ok(())
    }

    /// The depth/stencil format, if the pipeline has one.
    pub(crate) fn format(&self) -> Option<DepthFormat> {
        self.format
    }

    /// Whether samples go through a depth test.
    pub(crate) fn depth_test_enabled(&self) -> bool {
        self.depth.is_some()
    }

    /// Whether passing samples write their depth.
    pub(crate) fn depth_write_enabled(&self) -> bool {
        self.depth.is_some_and(|d| d.write)
    }

    /// Whether the stencil test can reject a sample or the stencil ops can
    /// change a value.
    pub(crate) fn stencil_enabled(&self) -> bool {
        self.stencil.is_some()
    }

    /// Whether the pipeline's depth bias is non-zero.
    pub(crate) fn bias_enabled(&self) -> bool {
        self.bias.is_enabled()
    }

    /// The depth bias to add to a polygon's depth (Vulkan "Depth Bias"):
    /// `o = m * slope_scale + r * constant`, clamped by `clamp` when it is
    /// non-zero. `max_slope` is `m`, the largest of `|dz/dx|` and `|dz/dy|`
    /// over the polygon; `max_depth` is the largest `|z|` of its vertices.
    /// `r`, the minimum resolvable difference, is `1 / (2^n - 1)` for an
    /// `n`-bit unorm depth (as Mesa computes it) and `2^(e - 23)` for
    /// `depth32float`, `e` the exponent of `max_depth`. 0 without a depth
    /// aspect.
    pub(crate) fn depth_bias(&self, max_slope: f32, max_depth: f32) -> f32 {
        let Some(format) = self.format.filter(|f| f.has_depth()) else {
            return 0.0;
        };
        if !self.bias.is_enabled() {
            return 0.0;
        }
        let r = match format.unorm_bits() {
            Some(n) => 1.0 / ((1u64 << n) - 1) as f32,
            None => {
                let exponent = if max_depth == 0.0 || !max_depth.is_finite() {
                    -126
                } else {
                    ((max_depth.abs().to_bits() >> 23) & 0xFF) as i32 - 127
                };
                f32::powi(2.0, exponent - 23)
            }
        };
        let o = max_slope * self.bias.slope_scale + r * self.bias.constant as f32;
        let clamp = self.bias.clamp;
        if clamp > 0.0 {
            o.min(clamp)
        } else if clamp < 0.0 {
            o.max(clamp)
        } else {
            o
        }
    }

    /// The depth and stencil tests for the sample at texel `index` of `att`
    /// (in the module documentation's order), with fragment depth
    /// `z` (clamped to `[0, 1]`) on a front- or back-facing primitive;
    /// updates the stencil and depth values. `att` must have passed
    /// [`super::merge::MergeState::check_depth_stencil_attachment`] and `index` be inside it.
    #[inline]
    pub(crate) fn test(
        &self,
        att: &mut DepthStencilAttachment,
        index: usize,
        z: f32,
        front_facing: bool,
    ) -> DsOutcome {
        let (depth, stencil) = att.planes_mut();
        let face = self.stencil.as_ref().map(|s| {
            let face = if front_facing { &s.front } else { &s.back };
            (s, face)
        });
        if let Some((s, face)) = face {
            let stored = stencil[index];
            if !compare(
                face.compare,
                s.reference & s.read_mask,
                stored & s.read_mask,
            ) {
                stencil[index] = s.write(face.fail_op, stored);
                return DsOutcome::StencilFailed;
            }
        }
        if let (Some(test), Some(format)) = (&self.depth, self.format) {
            let [min, max] = self.depth_range;
            let z = format.quantise(if z.is_nan() { min } else { z.clamp(min, max) });
            if !compare(test.compare, z, depth[index]) {
                if let Some((s, face)) = face {
                    stencil[index] = s.write(face.depth_fail_op, stencil[index]);
                }
                return DsOutcome::DepthFailed;
            }
            if test.write {
                depth[index] = z;
            }
        }
        if let Some((s, face)) = face {
            stencil[index] = s.write(face.pass_op, stencil[index]);
        }
        DsOutcome::Passed
    }
}

impl StencilTest {
    /// `stored` after `op`, under the write mask.
    fn write(&self, op: StencilOperation, stored: u8) -> u8 {
        let new = stencil_op(op, stored, self.reference);
        (stored & !self.write_mask) | (new & self.write_mask)
    }
}
