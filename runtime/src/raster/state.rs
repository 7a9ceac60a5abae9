//! The fixed-function state of rasterization ([`RasterState`]): front
//! face and cull mode (`GPUPrimitiveState`), the sample pattern
//! (`GPUMultisampleState`'s count, [`super::multisample`]), the target size
//! and the scissor rectangle, with the sub-pixel precision. Built once per
//! draw, read by setup and coverage.

use super::grid::{PixelBounds, Rect, SubpixelBits};
use super::multisample::SamplePattern;
use std::fmt;
use wgpu_types::{Face, FrontFace};

/// The fixed-function state setup and coverage need: what
/// `GPUPrimitiveState` (front face, cull mode), `GPUMultisampleState`
/// (sample count), the render target size and the scissor rectangle say,
/// plus the sub-pixel precision.
#[derive(Clone, Debug, PartialEq)]
pub struct RasterState {
    /// Which winding is front-facing (WebGPU `frontFace`, default `Ccw`).
    pub front_face: FrontFace,
    /// Which faces are culled (WebGPU `cullMode`, default none).
    pub cull_mode: Option<Face>,
    pattern: SamplePattern,
    framebuffer: [u32; 2],
    region: Option<PixelBounds>,
}

/// An unsupported [`RasterState`].
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum RasterStateError {
    /// Not one of the standard sample counts 1, 2, 4, 8, 16.
    SampleCount(u32),
    /// A framebuffer side is zero or larger than
    /// [`SubpixelBits::max_framebuffer_side`].
    FramebufferSize { width: u32, height: u32, max: u32 },
}

impl fmt::Display for RasterStateError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            RasterStateError::SampleCount(n) => {
                write!(f, "unsupported sample count {n} (expected 1, 2, 4, 8 or 16)")
            }
            RasterStateError::FramebufferSize { width, height, max } => write!(
                f,
                "framebuffer {width}x{height} is empty or exceeds {max} pixels a side at this sub-pixel precision"
            ),
        }
    }
}

impl std::error::Error for RasterStateError {}

impl RasterState {
    /// State for a `width` x `height` target with `sample_count` samples per
    /// pixel at the standard locations, snapping to `bits` fractional bits;
    /// front face `Ccw`, no culling, the scissor covering the target.
    pub fn new(
        width: u32,
        height: u32,
        sample_count: u32,
        bits: SubpixelBits,
    ) -> Result<RasterState, RasterStateError> {
        let max = bits.max_framebuffer_side();
        if width == 0 || height == 0 || width > max || height > max {
            return Err(RasterStateError::FramebufferSize { width, height, max });
        }
        let pattern = SamplePattern::standard(sample_count, bits)
            .ok_or(RasterStateError::SampleCount(sample_count))?;
        Ok(RasterState {
            front_face: FrontFace::Ccw,
            cull_mode: None,
            pattern,
            framebuffer: [width, height],
            region: PixelBounds::from_rect(Rect {
                x: 0,
                y: 0,
                width,
                height,
            }),
        })
    }

    /// The same state with the scissor rectangle `scissor`: coverage is
    /// limited to framebuffer ∩ scissor.
    pub fn with_scissor(mut self, scissor: Rect) -> RasterState {
        let fb = PixelBounds::from_rect(Rect {
            x: 0,
            y: 0,
            width: self.framebuffer[0],
            height: self.framebuffer[1],
        });
        self.region = match (fb, PixelBounds::from_rect(scissor)) {
            (Some(fb), Some(s)) => fb.intersect(&s),
            _ => None,
        };
        self
    }

    /// The same state with another front face.
    pub fn with_front_face(mut self, front_face: FrontFace) -> RasterState {
        self.front_face = front_face;
        self
    }

    /// The same state with another cull mode.
    pub fn with_cull_mode(mut self, cull_mode: Option<Face>) -> RasterState {
        self.cull_mode = cull_mode;
        self
    }

    /// Sample locations, their snapped offsets and the snapping origin.
    pub fn pattern(&self) -> &SamplePattern {
        &self.pattern
    }

    /// The sub-pixel precision.
    pub fn bits(&self) -> SubpixelBits {
        self.pattern.bits()
    }

    /// Framebuffer width and height.
    pub fn framebuffer(&self) -> [u32; 2] {
        self.framebuffer
    }

    /// Framebuffer ∩ scissor, `None` when empty (nothing is drawn).
    pub fn region(&self) -> Option<PixelBounds> {
        self.region
    }
}
