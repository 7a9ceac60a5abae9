//! The fixed-point grid and pixel rectangles every rasterization stage
//! shares: [`SubpixelBits`] (the precision window positions are snapped
//! to), [`Rect`] (a scissor rectangle as WebGPU gives it) and
//! [`PixelBounds`] (inclusive pixel bounds, lavapipe's `u_rect`).
//!
//! Plain values with no dependency on any stage, so that sample patterns,
//! setup and coverage can all use them.

/// Number of fractional bits of the fixed-point grid that window positions
/// are snapped to before edge functions are set up. Lavapipe uses 8
/// (`FIXED_ORDER`); 4 to 16 are supported.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub struct SubpixelBits(u32);

impl SubpixelBits {
    /// Lavapipe's precision: 8 bits, 256 steps per pixel.
    pub const LAVAPIPE: SubpixelBits = SubpixelBits(8);

    /// `bits` fractional bits; `None` outside 4..=16.
    pub fn new(bits: u32) -> Option<SubpixelBits> {
        (4..=16).contains(&bits).then_some(SubpixelBits(bits))
    }

    /// The number of fractional bits.
    pub fn get(self) -> u32 {
        self.0
    }

    /// One pixel in fixed-point units, `2^bits`.
    pub fn one(self) -> i64 {
        1 << self.0
    }

    /// One pixel in fixed-point units as an `f32` (exact).
    pub fn one_f32(self) -> f32 {
        (1u32 << self.0) as f32
    }

    /// The largest framebuffer side, in pixels, that keeps every edge
    /// evaluation inside `i64` (see [`crate::raster`]'s overflow invariant).
    pub fn max_framebuffer_side(self) -> u32 {
        (1u32 << (30 - self.0)) - 1
    }
}

impl Default for SubpixelBits {
    fn default() -> SubpixelBits {
        SubpixelBits::LAVAPIPE
    }
}

/// A rectangle of pixels `[x, x + width) x [y, y + height)`, as a scissor
/// rectangle is given (`GPURenderPassEncoder.setScissorRect`).
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub struct Rect {
    pub x: u32,
    pub y: u32,
    pub width: u32,
    pub height: u32,
}

/// A non-empty rectangle of pixels with inclusive bounds, `x0..=x1` by
/// `y0..=y1` (lavapipe's `u_rect`).
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub struct PixelBounds {
    pub x0: u32,
    pub y0: u32,
    pub x1: u32,
    pub y1: u32,
}

impl PixelBounds {
    /// The pixels of `rect`, `None` when it is empty.
    pub fn from_rect(rect: Rect) -> Option<PixelBounds> {
        if rect.width == 0 || rect.height == 0 {
            return None;
        }
        Some(PixelBounds {
            x0: rect.x,
            y0: rect.y,
            x1: rect.x.saturating_add(rect.width - 1),
            y1: rect.y.saturating_add(rect.height - 1),
        })
    }

    /// Width in pixels.
    pub fn width(&self) -> u32 {
        self.x1 - self.x0 + 1
    }

    /// Height in pixels.
    pub fn height(&self) -> u32 {
        self.y1 - self.y0 + 1
    }

    /// Whether pixel `(x, y)` lies inside.
    pub fn contains(&self, x: u32, y: u32) -> bool {
        (self.x0..=self.x1).contains(&x) && (self.y0..=self.y1).contains(&y)
    }

    /// The common pixels, `None` when there are none.
    pub fn intersect(&self, other: &PixelBounds) -> Option<PixelBounds> {
        let b = PixelBounds {
            x0: self.x0.max(other.x0),
            y0: self.y0.max(other.y0),
            x1: self.x1.min(other.x1),
            y1: self.y1.min(other.y1),
        };
        (b.x0 <= b.x1 && b.y0 <= b.y1).then_some(b)
    }

    /// The pixels whose fixed-point reference points (`pixel << bits`) can
    /// lie in the fixed-point box `[min, max)`, clipped to `region`, with
    /// lavapipe's formula: `x0 = min_x >> bits`, `x1 = (max_x - 1) >> bits`
    /// (likewise y). Sample offsets lie in `[0, 1)` pixel from the reference
    /// point, so no covered sample is left out.
    pub fn of_fixed_box(
        min: [i64; 2],
        max: [i64; 2],
        bits: SubpixelBits,
        region: &PixelBounds,
    ) -> Option<PixelBounds> {
        let b = bits.get();
        let x0 = min[0] >> b;
        let y0 = min[1] >> b;
        let x1 = (max[0] - 1) >> b;
        let y1 = (max[1] - 1) >> b;
        if x1 < i64::from(region.x0)
            || y1 < i64::from(region.y0)
            || x0 > i64::from(region.x1)
            || y0 > i64::from(region.y1)
            || x1 < x0
            || y1 < y0
        {
            return None;
        }
        // In range of u32 now: clamped to the region on both sides.
        Some(PixelBounds {
            x0: x0.max(i64::from(region.x0)) as u32,
            y0: y0.max(i64::from(region.y0)) as u32,
            x1: x1.min(i64::from(region.x1)) as u32,
            y1: y1.min(i64::from(region.y1)) as u32,
        })
    }
}
