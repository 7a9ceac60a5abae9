//! Comparing a wgsim target with the reference's.
//!
//! Differences are measured per channel in the format's own units: for
//! unorm formats (all 8-bit here) in LSB of the stored byte (sRGB formats
//! compare their encoded bytes), for float formats (and depth) as the
//! absolute difference of the values, for integer formats as the absolute
//! difference of the integers. A pixel is *over* the tolerance when any of
//! its channels differs by more than [`Tolerance::max_channel`]. PSNR is
//! computed over the RGBA8 view of both images (what the PNG files show).

use crate::render::ReferenceImage;
use std::path::Path;
use wgsim_runtime::render::attachment::{unorm8, ColorAttachment, ComponentType};
use wgsim_runtime::scene::TargetImage;

/// How far a target may be from the reference.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Tolerance {
    /// Largest per-channel difference that is not counted: LSB of the
    /// format for unorm, absolute for float and depth, integer steps for
    /// integer formats.
    pub max_channel: f32,
    /// Largest fraction of pixels over `max_channel` that still passes.
    pub max_fraction_over: f64,
    /// Why this tolerance is allowed.
    pub why: &'static str,
}

impl Tolerance {
    /// Exact equality of every channel of every pixel.
    pub const EXACT: Tolerance = Tolerance {
        max_channel: 0.0,
        max_fraction_over: 0.0,
        why: "bit-exact",
    };
}

/// The numbers of one comparison.
#[derive(Clone, Debug, PartialEq)]
pub struct ImageComparison {
    pub width: u32,
    pub height: u32,
    /// Channels compared per pixel.
    pub channels: usize,
    /// Per channel, the largest difference (format units, see the module
    /// documentation).
    pub max_diff: Vec<f64>,
    /// Pixels with a channel beyond the tolerance's `max_channel`.
    pub pixels_over: usize,
    /// `pixels_over` over all pixels.
    pub fraction_over: f64,
    /// PSNR in dB over the RGBA8 view (infinite when identical there).
    pub psnr: f64,
    /// Per pixel, whether it is over the tolerance (row-major).
    pub over: Vec<bool>,
    /// RGBA8 views of the wgsim image and the reference.
    pub wgsim_rgba8: Vec<u8>,
    pub reference_rgba8: Vec<u8>,
}

impl ImageComparison {
    /// The largest difference over all channels.
    pub fn max(&self) -> f64 {
        self.max_diff.iter().copied().fold(0.0, f64::max)
    }

    /// Whether the comparison is within `tolerance`.
    pub fn passes(&self, tolerance: &Tolerance) -> bool {
        self.fraction_over <= tolerance.max_fraction_over
    }

    /// The diff image: each pixel the reference's grey level darkened to a
    /// quarter, plus the RGB differences of the RGBA8 views amplified x8;
    /// pixels over the tolerance in magenta. RGBA8, row-major.
    pub fn diff_image(&self) -> Vec<u8> {
        let mut out = Vec::with_capacity(self.over.len() * 4);
        for (i, &over) in self.over.iter().enumerate() {
            if over {
                out.extend_from_slice(&[255, 0, 255, 255]);
                continue;
            }
            let a = &self.wgsim_rgba8[i * 4..i * 4 + 4];
            let b = &self.reference_rgba8[i * 4..i * 4 + 4];
            let grey = (b[0] as u32 * 299 + b[1] as u32 * 587 + b[2] as u32 * 114) / 1000;
            let base = grey / 4;
            for c in 0..3 {
                let d = (a[c] as i32 - b[c] as i32).unsigned_abs();
                out.push((base + d * 8).min(255) as u8);
            }
            out.push(255);
        }
        out
    }

    /// Write [`Self::diff_image`] as a PNG file.
    /// Written by [`wgsim_runtime::output`]'s rule.
    pub fn save_diff_png(&self, path: &Path) -> Result<(), String> {
        let rgba = self.diff_image();
        wgsim_runtime::output::write_png(
            path,
            self.width,
            self.height,
            image::ExtendedColorType::Rgba8,
            &rgba,
        )?;
        Ok(())
    }
}

/// One image as per-pixel channel values in format units, with its RGBA8
/// view.
struct Decoded {
    channels: usize,
    values: Vec<f64>,
    rgba8: Vec<u8>,
}

fn decode_color(att: &ColorAttachment) -> Decoded {
    let format = att.format();
    let channels = format.channels();
    let size = format.texel_size();
    let mut values = Vec::with_capacity(att.bytes().len() / size * channels);
    for texel in att.bytes().chunks_exact(size) {
        match format.component_type() {
            ComponentType::Unorm | ComponentType::UnormSrgb => {
                for c in 0..channels {
                    values.push(texel[format.component_offset(c)] as f64);
                }
            }
            _ => {
                let v = format.decode(texel);
                values.extend(v[..channels].iter().map(|&x| x as f64));
            }
        }
    }
    Decoded {
        channels,
        values,
        rgba8: att.to_rgba8(),
    }
}

fn decode_depth(depth: &[f32]) -> Decoded {
    let mut rgba8 = Vec::with_capacity(depth.len() * 4);
    for &z in depth {
        let g = unorm8(z);
        rgba8.extend_from_slice(&[g, g, g, 255]);
    }
    Decoded {
        channels: 1,
        values: depth.iter().map(|&z| z as f64).collect(),
        rgba8,
    }
}

/// Compare wgsim's `image` with `reference` under `tolerance`; an error
/// when their formats or sizes differ, or a format cannot be compared.
pub fn compare_images(
    image: &TargetImage,
    reference: &ReferenceImage,
    tolerance: &Tolerance,
) -> Result<ImageComparison, String> {
    let (w, h) = (reference.width, reference.height);
    let (ours, theirs) = match image {
        TargetImage::Color(att) => {
            let att = att.resolve().map_err(|e| e.to_string())?;
            if att.format().texture_format() != reference.format
                || (att.width(), att.height()) != (w, h)
            {
                return Err(format!(
                    "wgsim's target is {}x{} {:?}, the reference {w}x{h} {:?}",
                    att.width(),
                    att.height(),
                    att.format().texture_format(),
                    reference.format
                ));
            }
            let r = ColorAttachment::from_bytes(reference.format, w, h, 1, reference.bytes.clone())
                .map_err(|e| e.to_string())?;
            (decode_color(&att), decode_color(&r))
        }
        TargetImage::Depth(d) => {
            if d.format().texture_format() != reference.format
                || (d.width(), d.height()) != (w, h)
                || d.samples() != 1
            {
                return Err(format!(
                    "wgsim's depth target is {}x{} {:?} ({} samples), the reference {w}x{h} {:?}",
                    d.width(),
                    d.height(),
                    d.format().texture_format(),
                    d.samples(),
                    reference.format
                ));
            }
            let z: Vec<f32> = reference
                .bytes
                .chunks_exact(4)
                .map(|b| f32::from_le_bytes([b[0], b[1], b[2], b[3]]))
                .collect();
            (decode_depth(d.depth()), decode_depth(&z))
        }
    };
    Ok(compare_decoded(w, h, &ours, &theirs, tolerance))
}

fn compare_decoded(
    width: u32,
    height: u32,
    a: &Decoded,
    b: &Decoded,
    tolerance: &Tolerance,
) -> ImageComparison {
    let n = a.channels;
    let pixels = width as usize * height as usize;
    let mut max_diff = vec![0.0f64; n];
    let mut over = vec![false; pixels];
    let pairs = a.values.chunks_exact(n).zip(b.values.chunks_exact(n));
    for (over, (pa, pb)) in over.iter_mut().zip(pairs) {
        for (c, (&x, &y)) in pa.iter().zip(pb).enumerate() {
            // NaN against NaN is equal; NaN against a number is infinitely far.
            let d = match (x.is_nan(), y.is_nan()) {
                (true, true) => 0.0,
                (false, false) if x == y => 0.0,
                (false, false) => (x - y).abs(),
                _ => f64::INFINITY,
            };
            max_diff[c] = max_diff[c].max(d);
            if d > tolerance.max_channel as f64 {
                *over = true;
            }
        }
    }
    let pixels_over = over.iter().filter(|&&o| o).count();
    let sq: f64 = a
        .rgba8
        .iter()
        .zip(&b.rgba8)
        .map(|(&x, &y)| (x as f64 - y as f64).powi(2))
        .sum();
    let mse = sq / (pixels.max(1) * 4) as f64;
    let psnr = if mse == 0.0 {
        f64::INFINITY
    } else {
        10.0 * (255.0f64 * 255.0 / mse).log10()
    };
    ImageComparison {
        width,
        height,
        channels: n,
        max_diff,
        pixels_over,
        fraction_over: pixels_over as f64 / pixels.max(1) as f64,
        psnr,
        over,
        wgsim_rgba8: a.rgba8.clone(),
        reference_rgba8: b.rgba8.clone(),
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use wgpu::TextureFormat as F;

    fn color(format: F, w: u32, h: u32, bytes: Vec<u8>) -> TargetImage {
        TargetImage::Color(ColorAttachment::from_bytes(format, w, h, 1, bytes).unwrap())
    }

    fn reference(format: F, w: u32, h: u32, bytes: Vec<u8>) -> ReferenceImage {
        ReferenceImage {
            format,
            width: w,
            height: h,
            bytes,
        }
    }

    const ONE: Tolerance = Tolerance {
        max_channel: 1.0,
        max_fraction_over: 0.0,
        why: "test",
    };

    #[test]
    fn identical_images_have_no_difference() {
        let bytes: Vec<u8> = (0..16).collect();
        let c = compare_images(
            &color(F::Rgba8Unorm, 2, 2, bytes.clone()),
            &reference(F::Rgba8Unorm, 2, 2, bytes),
            &Tolerance::EXACT,
        )
        .unwrap();
        assert_eq!(c.max_diff, vec![0.0; 4]);
        assert_eq!(c.pixels_over, 0);
        assert!(c.psnr.is_infinite());
        assert!(c.passes(&Tolerance::EXACT));
    }

    #[test]
    fn unorm_differences_count_in_lsb() {
        // Pixel 0: green off by 1 (within ONE); pixel 1: alpha off by 3.
        let a = vec![10, 20, 30, 40, 0, 0, 0, 255];
        let b = vec![10, 21, 30, 40, 0, 0, 0, 252];
        let c = compare_images(
            &color(F::Rgba8Unorm, 2, 1, a),
            &reference(F::Rgba8Unorm, 2, 1, b),
            &ONE,
        )
        .unwrap();
        assert_eq!(c.max_diff, vec![0.0, 1.0, 0.0, 3.0]);
        assert_eq!(c.pixels_over, 1);
        assert_eq!(c.over, vec![false, true]);
        assert_eq!(c.fraction_over, 0.5);
        assert!(!c.passes(&ONE));
        // MSE = (1 + 9) / 8; PSNR = 10 log10(65025 * 8 / 10).
        let expected = 10.0 * (65025.0f64 * 0.8).log10();
        assert!((c.psnr - expected).abs() < 1e-9, "{}", c.psnr);
        // The diff image: pixel 1 magenta; pixel 0 grey/4 + 8 in green.
        let d = c.diff_image();
        assert_eq!(&d[4..8], &[255, 0, 255, 255]);
        let grey = (10 * 299 + 21 * 587 + 30 * 114) / 1000 / 4;
        assert_eq!(&d[0..4], &[grey as u8, grey as u8 + 8, grey as u8, 255]);
    }

    #[test]
    fn float_and_depth_differences_are_absolute() {
        let f = |v: &[f32]| v.iter().flat_map(|x| x.to_le_bytes()).collect::<Vec<u8>>();
        let c = compare_images(
            &color(F::R32Float, 2, 1, f(&[0.5, f32::NAN])),
            &reference(F::R32Float, 2, 1, f(&[0.25, f32::NAN])),
            &Tolerance {
                max_channel: 0.3,
                ..ONE
            },
        )
        .unwrap();
        assert_eq!(c.max_diff, vec![0.25]);
        assert_eq!(c.pixels_over, 0);

        let mut d = wgsim_runtime::render::attachment::DepthStencilAttachment::new(
            F::Depth32Float,
            2,
            1,
            1,
        )
        .unwrap();
        d.depth_mut().copy_from_slice(&[0.5, 1.0]);
        let c = compare_images(
            &TargetImage::Depth(d),
            &reference(F::Depth32Float, 2, 1, f(&[0.5, 0.75])),
            &Tolerance {
                max_channel: 0.1,
                ..ONE
            },
        )
        .unwrap();
        assert_eq!(c.max_diff, vec![0.25]);
        assert_eq!(c.over, vec![false, true]);
    }

    #[test]
    fn mismatched_formats_and_sizes_are_errors() {
        let e = compare_images(
            &color(F::Rgba8Unorm, 1, 1, vec![0; 4]),
            &reference(F::Rgba8UnormSrgb, 1, 1, vec![0; 4]),
            &ONE,
        )
        .unwrap_err();
        assert!(e.contains("Rgba8UnormSrgb"), "{e}");
        let e = compare_images(
            &color(F::Rgba8Unorm, 1, 1, vec![0; 4]),
            &reference(F::Rgba8Unorm, 2, 1, vec![0; 8]),
            &ONE,
        )
        .unwrap_err();
        assert!(e.contains("2x1"), "{e}");
    }
}
