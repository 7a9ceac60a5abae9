//! Output merging (WebGPU #output-merging) for one `rgba8unorm` colour
//! target without blending or depth: each fragment's `@location(0)`
//! replaces the pixel, converted like `pack4x8unorm` (clamped to `[0, 1]`,
//! NaN as 0, `floor(c * 255 + 0.5)`). PNG output through the `image` crate.

use crate::error::RuntimeError;
use std::path::Path;

/// An `rgba8unorm` render target, rows top to bottom, 4 bytes a pixel.
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct Target {
    width: u32,
    height: u32,
    pixels: Vec<u8>,
}

/// `c` as an 8-bit unorm value.
pub fn unorm8(c: f32) -> u8 {
    let c = if c.is_nan() { 0.0 } else { c.clamp(0.0, 1.0) };
    (c * 255.0 + 0.5).floor() as u8
}

impl Target {
    /// A `width` x `height` target cleared to transparent black.
    pub fn new(width: u32, height: u32) -> Target {
        Target {
            width,
            height,
            pixels: vec![0; width as usize * height as usize * 4],
        }
    }

    /// A `width` x `height` target with every pixel `rgba`.
    pub fn filled(width: u32, height: u32, rgba: [u8; 4]) -> Target {
        Target {
            width,
            height,
            pixels: rgba
                .iter()
                .copied()
                .cycle()
                .take(width as usize * height as usize * 4)
                .collect(),
        }
    }

    pub fn width(&self) -> u32 {
        self.width
    }

    pub fn height(&self) -> u32 {
        self.height
    }

    /// The bytes, RGBA, row-major from the top row.
    pub fn pixels(&self) -> &[u8] {
        &self.pixels
    }

    /// Pixel `(x, y)`.
    pub fn pixel(&self, x: u32, y: u32) -> [u8; 4] {
        let i = (y as usize * self.width as usize + x as usize) * 4;
        [0, 1, 2, 3].map(|c| self.pixels[i + c])
    }

    /// Store `color` at `(x, y)` (inside the target).
    pub fn write(&mut self, x: u32, y: u32, color: [f32; 4]) {
        let i = (y as usize * self.width as usize + x as usize) * 4;
        for (c, v) in color.into_iter().enumerate() {
            self.pixels[i + c] = unorm8(v);
        }
    }

    /// Encode as PNG into `path`.
    pub fn write_png(&self, path: &Path) -> Result<(), RuntimeError> {
        let error = |message: String| RuntimeError::Output {
            path: path.display().to_string(),
            message,
        };
        let image = image::RgbaImage::from_raw(self.width, self.height, self.pixels.clone())
            .ok_or_else(|| error("pixel buffer does not match the size".into()))?;
        image
            .save_with_format(path, image::ImageFormat::Png)
            .map_err(|e| error(e.to_string()))
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn unorm8_rounds_to_nearest_and_clamps() {
        assert_eq!(unorm8(0.0), 0);
        assert_eq!(unorm8(1.0), 255);
        assert_eq!(unorm8(0.5), 128);
        assert_eq!(unorm8(0.5 / 255.0 - 1e-6), 0);
        assert_eq!(unorm8(1.5 / 255.0), 2);
        assert_eq!(unorm8(-3.0), 0);
        assert_eq!(unorm8(7.0), 255);
        assert_eq!(unorm8(f32::NAN), 0);
        assert_eq!(unorm8(f32::INFINITY), 255);
    }
}
