//! Render attachments (WebGPU "Render Pass Encoding",
//! <https://www.w3.org/TR/webgpu/#render-pass-encoder-creation>): the
//! storage of a render target's samples, its load and store ops, the
//! multisample resolve and PNG output. The texel formats they hold, and
//! their conversions, are [`super::texel_format`]'s (re-exported here).
//!
//! A [`ColorAttachment`] keeps every sample's texel in WebGPU's standard byte
//! layout of its format (little-endian components in the order the format's
//! name gives them, the layout `textureLoad` and buffer copies see), so a
//! finished attachment is texture level 0 without conversion. A
//! [`DepthStencilAttachment`] keeps its depth as `f32` already quantised to
//! the format and its stencil as `u8`.
//!
//! **Sample layout** (both kinds): pixel-major, row-major from the top row,
//! the samples of one pixel consecutive. Texel index
//! `(y * width + x) * samples + sample`; a colour texel starts at byte
//! `index * texel_size`.

pub use super::texel_format::{
    decode, encode, linear_to_srgb, srgb8, srgb_to_linear, unorm8, Codec, ColorFormat,
    ComponentType, DecodeFn, DepthFormat, EncodeFn, Texel, MAX_TEXEL_SIZE,
};

use crate::error::RuntimeError;
use crate::output;
use image::ExtendedColorType;
use std::path::Path;
use wgpu_types::{Color, LoadOp, StoreOp, TextureFormat};

/// Check an attachment's size and sample count.
fn check_extent(
    what: &str,
    width: u32,
    height: u32,
    samples: u32,
    texel_bytes: usize,
) -> Result<(), RuntimeError> {
    if width == 0 || height == 0 {
        return Err(RuntimeError::Render {
            message: format!("{what} of {width}x{height} pixels is empty"),
        });
    }
    // WebGPU allows 1 and 4; 2, 8 and 16 (Vulkan's other standard
    // patterns) are there for accuracy studies.
    if !matches!(samples, 1 | 2 | 4 | 8 | 16) {
        return Err(RuntimeError::Render {
            message: format!(
                "{what} with {samples} samples (1 or 4 as in WebGPU, or 2, 8, 16 for accuracy studies)"
            ),
        });
    }
    let side = crate::limits::MAX_TEXTURE_DIMENSION_2D;
    RuntimeError::check_limit(side, || format!("the width of {what}"), width.into())?;
    RuntimeError::check_limit(side, || format!("the height of {what}"), height.into())?;
    let bytes = crate::limits::product(&[
        width.into(),
        height.into(),
        samples.into(),
        texel_bytes as u64,
    ]);
    RuntimeError::check_limit(
        crate::limits::MAX_ATTACHMENT_BYTES,
        || format!("{what} of {width}x{height} pixels and {samples} samples: its size in bytes"),
        bytes,
    )?;
    Ok(())
}

/// An error for a texel outside an attachment.
fn out_of_bounds(
    x: u32,
    y: u32,
    sample: u32,
    width: u32,
    height: u32,
    samples: u32,
) -> RuntimeError {
    RuntimeError::Render {
        message: format!(
            "texel ({x}, {y}) sample {sample} is outside the {width}x{height} attachment with {samples} samples"
        ),
    }
}

/// A colour attachment: every sample's texel in the format's byte layout
/// (see the module documentation for the sample layout).
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct ColorAttachment {
    format: ColorFormat,
    width: u32,
    height: u32,
    samples: u32,
    bytes: Vec<u8>,
}

impl ColorAttachment {
    /// A `width` x `height` attachment of `format` with `samples` samples
    /// per pixel (1 or 4), all bytes zero (transparent black, WebGPU's
    /// initial contents).
    pub fn new(
        format: TextureFormat,
        width: u32,
        height: u32,
        samples: u32,
    ) -> Result<ColorAttachment, RuntimeError> {
        let format = ColorFormat::from_texture_format(format)?;
        check_extent(
            "a colour attachment",
            width,
            height,
            samples,
            format.texel_size(),
        )?;
        let texels = width as usize * height as usize * samples as usize;
        Ok(ColorAttachment {
            format,
            width,
            height,
            samples,
            bytes: vec![0; texels * format.texel_size()],
        })
    }

    /// An attachment over existing texel `bytes` (for a `Load` of a
    /// texture's level 0), in the sample layout of the module
    /// documentation; an error when the length does not match.
    pub fn from_bytes(
        format: TextureFormat,
        width: u32,
        height: u32,
        samples: u32,
        bytes: Vec<u8>,
    ) -> Result<ColorAttachment, RuntimeError> {
        let color = ColorFormat::from_texture_format(format)?;
        check_extent(
            "a colour attachment",
            width,
            height,
            samples,
            color.texel_size(),
        )?;
        let needed = width as usize * height as usize * samples as usize * color.texel_size();
        if bytes.len() != needed {
            return Err(RuntimeError::Render {
                message: format!(
                    "a {width}x{height} {format:?} attachment with {samples} samples needs {needed} \
                     bytes, got {}",
                    bytes.len()
                ),
            });
        }
        Ok(ColorAttachment {
            format: color,
            width,
            height,
            samples,
            bytes,
        })
    }

    /// The format.
    pub fn format(&self) -> ColorFormat {
        self.format
    }

    /// Width in pixels.
    pub fn width(&self) -> u32 {
        self.width
    }

    /// Height in pixels.
    pub fn height(&self) -> u32 {
        self.height
    }

    /// Samples per pixel.
    pub fn samples(&self) -> u32 {
        self.samples
    }

    /// Every texel, in the sample layout of the module documentation.
    pub fn bytes(&self) -> &[u8] {
        &self.bytes
    }

    /// Every texel, writable (the output merger's view).
    pub fn bytes_mut(&mut self) -> &mut [u8] {
        &mut self.bytes
    }

    /// The bytes, giving up the attachment (texture level 0).
    pub fn into_bytes(self) -> Vec<u8> {
        self.bytes
    }

    /// The texel index of `(x, y)`, `sample` (inside the attachment).
    pub fn index(&self, x: u32, y: u32, sample: u32) -> usize {
        (y as usize * self.width as usize + x as usize) * self.samples as usize + sample as usize
    }

    /// Fill every sample with `color` (converted as [`ColorFormat::clear_bits`]
    /// and encoded).
    pub fn clear(&mut self, color: [f64; 4]) {
        let texel = encode(self.format, self.format.clear_bits(color));
        for chunk in self.bytes.chunks_exact_mut(self.format.texel_size()) {
            chunk.copy_from_slice(texel.as_bytes());
        }
    }

    /// Apply a render pass's load op: clear to the colour, or keep the
    /// contents (`Load`; `DontCare` keeps them too).
    pub fn load(&mut self, op: LoadOp<Color>) {
        if let LoadOp::Clear(c) = op {
            self.clear([c.r, c.g, c.b, c.a]);
        }
    }

    /// Apply a render pass's store op: `Discard` leaves the attachment
    /// zeroed (what WebGPU reads from a discarded texture).
    pub fn store(&mut self, op: StoreOp) {
        if op == StoreOp::Discard {
            self.bytes.fill(0);
        }
    }

    /// The bytes of texel `(x, y)`, `sample`.
    pub fn texel(&self, x: u32, y: u32, sample: u32) -> Result<&[u8], RuntimeError> {
        if x >= self.width || y >= self.height || sample >= self.samples {
            return Err(out_of_bounds(
                x,
                y,
                sample,
                self.width,
                self.height,
                self.samples,
            ));
        }
        let size = self.format.texel_size();
        let start = self.index(x, y, sample) * size;
        Ok(&self.bytes[start..start + size])
    }

    /// Texel `(x, y)`, `sample`, decoded to RGBA (sRGB as linear).
    pub fn decode_texel(&self, x: u32, y: u32, sample: u32) -> Result<[f32; 4], RuntimeError> {
        Ok(self.format.decode(self.texel(x, y, sample)?))
    }

    /// The single-sample attachment holding each pixel's samples averaged
    /// (decoded values, sRGB in linear space, re-encoded). Integer formats
    /// cannot be resolved (WebGPU).
    pub fn resolve(&self) -> Result<ColorAttachment, RuntimeError> {
        if self.samples == 1 {
            return Ok(self.clone());
        }
        if self.format.is_integer() {
            return Err(RuntimeError::Render {
                message: format!(
                    "a multisampled {:?} attachment cannot be resolved (integer format)",
                    self.format.texture_format()
                ),
            });
        }
        let size = self.format.texel_size();
        let n = self.samples as usize;
        let mut out = Vec::with_capacity(self.bytes.len() / n);
        let mut texel = [0u8; MAX_TEXEL_SIZE];
        for pixel in self.bytes.chunks_exact(size * n) {
            let mut sum = [0f32; 4];
            for sample in pixel.chunks_exact(size) {
                let v = self.format.decode(sample);
                for c in 0..4 {
                    sum[c] += v[c];
                }
            }
            let mean = sum.map(|s| (s / n as f32).to_bits());
            self.format.encode_into(mean, &mut texel);
            out.extend_from_slice(&texel[..size]);
        }
        Ok(ColorAttachment {
            format: self.format,
            width: self.width,
            height: self.height,
            samples: 1,
            bytes: out,
        })
    }

    /// RGBA8 pixels for an image file, row-major from the top: 8-bit unorm
    /// components as they are (sRGB formats keep their encoded bytes, BGRA
    /// swizzled to RGBA), float formats clamped to `[0, 1]` then unorm8,
    /// integer formats saturated to 255; one-component formats as grey,
    /// two-component ones with blue 0; alpha 255 where the format has none.
    /// A multisampled attachment is resolved first (integer formats show
    /// sample 0).
    pub fn to_rgba8(&self) -> Vec<u8> {
        let resolved;
        let (att, step) = if self.samples == 1 {
            (self, 1)
        } else {
            match self.resolve() {
                Ok(r) => {
                    resolved = r;
                    (&resolved, 1)
                }
                Err(_) => (self, self.samples as usize),
            }
        };
        let size = att.format.texel_size();
        let channels = att.format.channels();
        let mut out = Vec::with_capacity(att.width as usize * att.height as usize * 4);
        for texel in att.bytes.chunks_exact(size).step_by(step) {
            let rgba: [u8; 4] = match att.format.component_type() {
                ComponentType::Unorm | ComponentType::UnormSrgb => {
                    let mut v = [0, 0, 0, 255];
                    for (c, out) in v.iter_mut().enumerate().take(channels) {
                        *out = texel[att.format.component_offset(c)];
                    }
                    v
                }
                ComponentType::Float => att.format.decode(texel).map(unorm8),
                ComponentType::Uint => att.format.decode(texel).map(|v| v.min(255.0) as u8),
                ComponentType::Sint => att.format.decode(texel).map(|v| v.clamp(0.0, 255.0) as u8),
            };
            let rgba = match channels {
                1 => [rgba[0], rgba[0], rgba[0], 255],
                2 => [rgba[0], rgba[1], 0, 255],
                _ => rgba,
            };
            out.extend_from_slice(&rgba);
        }
        out
    }

    /// Write [`Self::to_rgba8`] as a PNG file at `path`, by
    /// [`crate::output`]'s rule (an existing file is never left
    /// half-written, a device is written in place).
    pub fn save_png(&self, path: &Path) -> Result<(), RuntimeError> {
        let mut batch = output::Batch::new();
        self.stage_png(&mut batch, path)?;
        Ok(batch.commit()?)
    }

    /// [`Self::save_png`] as part of `batch` (written when it commits).
    pub fn stage_png(&self, batch: &mut output::Batch, path: &Path) -> Result<(), RuntimeError> {
        let rgba = self.to_rgba8();
        batch.write_png(
            path,
            self.width,
            self.height,
            ExtendedColorType::Rgba8,
            &rgba,
        )?;
        Ok(())
    }
}

/// A depth/stencil attachment: per sample, the depth quantised to the
/// format and the 8-bit stencil value (same sample layout as colour).
/// An aspect the format lacks has an empty vector.
#[derive(Clone, Debug, PartialEq)]
pub struct DepthStencilAttachment {
    format: DepthFormat,
    width: u32,
    height: u32,
    samples: u32,
    depth: Vec<f32>,
    stencil: Vec<u8>,
}

impl DepthStencilAttachment {
    /// A `width` x `height` attachment of `format`, `samples` samples per
    /// pixel, depth and stencil zero.
    pub fn new(
        format: TextureFormat,
        width: u32,
        height: u32,
        samples: u32,
    ) -> Result<DepthStencilAttachment, RuntimeError> {
        let format = DepthFormat::from_texture_format(format)?;
        // 4 bytes of depth and 1 of stencil per sample at most.
        check_extent("a depth/stencil attachment", width, height, samples, 5)?;
        let texels = width as usize * height as usize * samples as usize;
        Ok(DepthStencilAttachment {
            format,
            width,
            height,
            samples,
            depth: vec![0.0; if format.has_depth() { texels } else { 0 }],
            stencil: vec![0; if format.has_stencil() { texels } else { 0 }],
        })
    }

    /// The format.
    pub fn format(&self) -> DepthFormat {
        self.format
    }

    /// Width in pixels.
    pub fn width(&self) -> u32 {
        self.width
    }

    /// Height in pixels.
    pub fn height(&self) -> u32 {
        self.height
    }

    /// Samples per pixel.
    pub fn samples(&self) -> u32 {
        self.samples
    }

    /// The texel index of `(x, y)`, `sample` (inside the attachment).
    pub fn index(&self, x: u32, y: u32, sample: u32) -> usize {
        (y as usize * self.width as usize + x as usize) * self.samples as usize + sample as usize
    }

    /// Each sample's stored depth (empty without a depth aspect).
    pub fn depth(&self) -> &[f32] {
        &self.depth
    }

    /// Each sample's stored depth, writable (values must stay quantised).
    pub fn depth_mut(&mut self) -> &mut [f32] {
        &mut self.depth
    }

    /// Each sample's stencil value (empty without a stencil aspect).
    pub fn stencil(&self) -> &[u8] {
        &self.stencil
    }

    /// Each sample's stencil value, writable.
    pub fn stencil_mut(&mut self) -> &mut [u8] {
        &mut self.stencil
    }

    /// Depth and stencil, writable together (the output merger's view).
    pub fn planes_mut(&mut self) -> (&mut [f32], &mut [u8]) {
        (&mut self.depth, &mut self.stencil)
    }

    /// Fill every sample with `depth` (quantised; WebGPU requires it in
    /// `[0, 1]`) and the low 8 bits of `stencil`.
    pub fn clear(&mut self, depth: f32, stencil: u32) -> Result<(), RuntimeError> {
        if !(0.0..=1.0).contains(&depth) {
            return Err(RuntimeError::Render {
                message: format!("depth clear value {depth} is outside [0, 1]"),
            });
        }
        self.depth.fill(self.format.quantise(depth));
        self.stencil.fill(stencil as u8);
        Ok(())
    }

    /// Apply a render pass's load ops for the depth and the stencil aspect
    /// (`None`: the aspect is read-only or absent, and kept).
    pub fn load(
        &mut self,
        depth: Option<LoadOp<f32>>,
        stencil: Option<LoadOp<u32>>,
    ) -> Result<(), RuntimeError> {
        if let Some(LoadOp::Clear(d)) = depth {
            if !(0.0..=1.0).contains(&d) {
                return Err(RuntimeError::Render {
                    message: format!("depth clear value {d} is outside [0, 1]"),
                });
            }
            self.depth.fill(self.format.quantise(d));
        }
        if let Some(LoadOp::Clear(s)) = stencil {
            self.stencil.fill(s as u8);
        }
        Ok(())
    }

    /// Apply a render pass's store ops: a discarded aspect is zeroed.
    pub fn store(&mut self, depth: Option<StoreOp>, stencil: Option<StoreOp>) {
        if depth == Some(StoreOp::Discard) {
            self.depth.fill(0.0);
        }
        if stencil == Some(StoreOp::Discard) {
            self.stencil.fill(0);
        }
    }

    /// The stored depth of `(x, y)`, `sample` (0 without a depth aspect).
    pub fn depth_at(&self, x: u32, y: u32, sample: u32) -> Result<f32, RuntimeError> {
        self.check(x, y, sample)?;
        Ok(self
            .depth
            .get(self.index(x, y, sample))
            .copied()
            .unwrap_or(0.0))
    }

    /// The stencil value of `(x, y)`, `sample` (0 without a stencil aspect).
    pub fn stencil_at(&self, x: u32, y: u32, sample: u32) -> Result<u8, RuntimeError> {
        self.check(x, y, sample)?;
        Ok(self
            .stencil
            .get(self.index(x, y, sample))
            .copied()
            .unwrap_or(0))
    }

    /// An error when `(x, y)`, `sample` is outside.
    fn check(&self, x: u32, y: u32, sample: u32) -> Result<(), RuntimeError> {
        if x >= self.width || y >= self.height || sample >= self.samples {
            return Err(out_of_bounds(
                x,
                y,
                sample,
                self.width,
                self.height,
                self.samples,
            ));
        }
        Ok(())
    }

    /// The depth aspect for sampling as a depth texture: one little-endian
    /// `f32` per sample, in the sample layout (empty without depth).
    pub fn depth_bytes(&self) -> Vec<u8> {
        self.depth.iter().flat_map(|d| d.to_le_bytes()).collect()
    }

    /// One grey byte per pixel (sample 0), row-major from the top: depth 0
    /// black, 1 white (unorm8 of the depth); `stencil8` shows the stencil
    /// value.
    pub fn to_grey8(&self) -> Vec<u8> {
        let step = self.samples as usize;
        if self.format.has_depth() {
            self.depth
                .iter()
                .step_by(step)
                .map(|&d| unorm8(d))
                .collect()
        } else {
            self.stencil.iter().step_by(step).copied().collect()
        }
    }

    /// Write [`Self::to_grey8`] as a greyscale PNG at `path`, by
    /// [`crate::output`]'s rule.
    pub fn save_png(&self, path: &Path) -> Result<(), RuntimeError> {
        let mut batch = output::Batch::new();
        self.stage_png(&mut batch, path)?;
        Ok(batch.commit()?)
    }

    /// [`Self::save_png`] as part of `batch` (written when it commits).
    pub fn stage_png(&self, batch: &mut output::Batch, path: &Path) -> Result<(), RuntimeError> {
        let grey = self.to_grey8();
        batch.write_png(path, self.width, self.height, ExtendedColorType::L8, &grey)?;
        Ok(())
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn clear_values_convert_per_format() {
        assert_eq!(
            ColorFormat::Rgba8Uint.clear_bits([3.7, -1.0, 300.0, f64::NAN]),
            [3, 0, 255, 0]
        );
        assert_eq!(
            ColorFormat::Rgba8Sint.clear_bits([-3.7, -200.0, 200.0, 1.0]),
            [(-3i32) as u32, (-128i32) as u32, 127, 1]
        );
        assert_eq!(
            ColorFormat::Rgba16Uint.clear_bits([70000.0, 0.0, 0.0, 0.0])[0],
            65535
        );
        let mut a = ColorAttachment::new(TextureFormat::Rgba8UnormSrgb, 2, 1, 4).unwrap();
        a.clear([0.5, 0.2, 1.0, 0.5]);
        assert_eq!(a.bytes(), [188, 124, 255, 128].repeat(8));
        a.load(LoadOp::Clear(Color {
            r: 0.0,
            g: 0.0,
            b: 0.0,
            a: 1.0,
        }));
        assert_eq!(a.texel(1, 0, 3).unwrap(), [0, 0, 0, 255]);
        a.load(LoadOp::Load);
        assert_eq!(a.texel(0, 0, 0).unwrap(), [0, 0, 0, 255]);
        a.store(StoreOp::Discard);
        assert!(a.bytes().iter().all(|&b| b == 0));
    }

    #[test]
    fn attachments_check_their_arguments() {
        let e = ColorAttachment::new(TextureFormat::Rgb10a2Unorm, 1, 1, 1).unwrap_err();
        assert!(e.to_string().contains("Rgb10a2Unorm"), "{e}");
        let e = ColorAttachment::new(TextureFormat::Rgba8Unorm, 0, 1, 1).unwrap_err();
        assert!(e.to_string().contains("0x1"), "{e}");
        let e = ColorAttachment::new(TextureFormat::Rgba8Unorm, 1, 1, 3).unwrap_err();
        assert!(e.to_string().contains("3 samples"), "{e}");
        assert!(ColorAttachment::new(TextureFormat::Rgba8Unorm, 1, 1, 16).is_ok());
        let e = DepthStencilAttachment::new(TextureFormat::R8Unorm, 1, 1, 1).unwrap_err();
        assert!(e.to_string().contains("R8Unorm"), "{e}");
        let a = ColorAttachment::new(TextureFormat::Rgba8Unorm, 2, 2, 1).unwrap();
        assert!(a.texel(2, 0, 0).is_err());
        assert!(a.texel(0, 0, 1).is_err());
        assert!(decode(ColorFormat::Rgba32Float, &[0; 8]).is_err());
    }

    #[test]
    fn from_bytes_checks_the_length() {
        let a = ColorAttachment::from_bytes(TextureFormat::Rg8Unorm, 2, 1, 1, vec![1, 2, 3, 4])
            .unwrap();
        assert_eq!(a.texel(1, 0, 0).unwrap(), [3, 4]);
        let e =
            ColorAttachment::from_bytes(TextureFormat::Rg8Unorm, 2, 1, 4, vec![0; 4]).unwrap_err();
        assert!(e.to_string().contains("needs 16 bytes, got 4"), "{e}");
    }

    #[test]
    fn samples_are_consecutive_within_a_pixel() {
        let mut a = ColorAttachment::new(TextureFormat::R8Unorm, 3, 2, 4).unwrap();
        assert_eq!(a.index(0, 0, 3), 3);
        assert_eq!(a.index(1, 0, 0), 4);
        assert_eq!(a.index(0, 1, 2), 14);
        a.bytes_mut()[14] = 9;
        assert_eq!(a.texel(0, 1, 2).unwrap(), [9]);
    }

    #[test]
    fn resolve_averages_decoded_samples() {
        let mut a = ColorAttachment::new(TextureFormat::Rgba8Unorm, 1, 1, 4).unwrap();
        a.bytes_mut()
            .copy_from_slice(&[255, 0, 0, 255, 255, 0, 0, 255, 0, 0, 0, 255, 0, 0, 1, 0]);
        let r = a.resolve().unwrap();
        // red (255 + 255) / 4 / 255 = 0.5 -> 128; alpha 0.75 * 255 = 191.25 -> 191;
        // blue 1 / 4 / 255 * 255 = 0.25 -> 0
        assert_eq!((r.samples(), r.bytes()), (1, &[128u8, 0, 0, 191][..]));

        // sRGB averages in linear space: half white half black is linear
        // 0.5, code 188 (not 128).
        let mut s = ColorAttachment::new(TextureFormat::Bgra8UnormSrgb, 1, 1, 4).unwrap();
        s.bytes_mut().copy_from_slice(&[
            255, 255, 255, 255, 255, 255, 255, 255, 0, 0, 0, 255, 0, 0, 0, 255,
        ]);
        assert_eq!(s.resolve().unwrap().bytes(), [188, 188, 188, 255]);

        let mut f = ColorAttachment::new(TextureFormat::R32Float, 1, 1, 4).unwrap();
        f.bytes_mut()
            .copy_from_slice(&[1.0f32, 2.0, 3.0, 6.0].map(f32::to_le_bytes).concat());
        assert_eq!(f.resolve().unwrap().bytes(), 3.0f32.to_le_bytes());

        let i = ColorAttachment::new(TextureFormat::Rgba8Uint, 1, 1, 4).unwrap();
        let e = i.resolve().unwrap_err();
        assert!(e.to_string().contains("Rgba8Uint"), "{e}");
        assert!(ColorAttachment::new(TextureFormat::Rgba8Uint, 1, 1, 1)
            .unwrap()
            .resolve()
            .is_ok());
    }

    #[test]
    fn to_rgba8_per_format() {
        let mut a = ColorAttachment::new(TextureFormat::Bgra8UnormSrgb, 1, 1, 1).unwrap();
        a.bytes_mut().copy_from_slice(&[1, 2, 3, 4]);
        assert_eq!(a.to_rgba8(), [3, 2, 1, 4]);
        let mut r = ColorAttachment::new(TextureFormat::R8Unorm, 2, 1, 1).unwrap();
        r.bytes_mut().copy_from_slice(&[7, 9]);
        assert_eq!(r.to_rgba8(), [7, 7, 7, 255, 9, 9, 9, 255]);
        let mut rg = ColorAttachment::new(TextureFormat::Rg8Unorm, 1, 1, 1).unwrap();
        rg.bytes_mut().copy_from_slice(&[7, 9]);
        assert_eq!(rg.to_rgba8(), [7, 9, 0, 255]);
        let mut f = ColorAttachment::new(TextureFormat::Rgba32Float, 1, 1, 1).unwrap();
        f.bytes_mut()
            .copy_from_slice(&[0.5f32, 2.0, -1.0, f32::NAN].map(f32::to_le_bytes).concat());
        assert_eq!(f.to_rgba8(), [128, 255, 0, 0]);
        let mut g = ColorAttachment::new(TextureFormat::R32Float, 1, 1, 1).unwrap();
        g.bytes_mut().copy_from_slice(&0.2f32.to_le_bytes());
        assert_eq!(g.to_rgba8(), [51, 51, 51, 255]);
        let mut u = ColorAttachment::new(TextureFormat::R32Uint, 1, 1, 4).unwrap();
        u.bytes_mut()[..4].copy_from_slice(&1000u32.to_le_bytes());
        assert_eq!(u.to_rgba8(), [255, 255, 255, 255]);
        let mut m = ColorAttachment::new(TextureFormat::Rgba8Unorm, 1, 1, 4).unwrap();
        m.bytes_mut()[..4].copy_from_slice(&[255, 255, 255, 255]);
        assert_eq!(m.to_rgba8(), [64, 64, 64, 64]);
    }

    #[test]
    fn png_round_trip_and_errors_name_the_path() {
        let dir = std::env::temp_dir().join(format!("wgsim-attachment-{}", std::process::id()));
        std::fs::create_dir_all(&dir).unwrap();
        let path = dir.join("colour.png");
        let mut a = ColorAttachment::new(TextureFormat::Rgba8Unorm, 2, 1, 1).unwrap();
        a.bytes_mut().copy_from_slice(&[1, 2, 3, 4, 5, 6, 7, 8]);
        a.save_png(&path).unwrap();
        let back = image::open(&path).unwrap().to_rgba8();
        assert_eq!(back.as_raw(), a.bytes());
        // overwriting leaves no temporary file behind
        a.save_png(&path).unwrap();
        let names: Vec<_> = std::fs::read_dir(&dir)
            .unwrap()
            .map(|e| e.unwrap().file_name())
            .collect();
        assert_eq!(names, ["colour.png"]);

        let mut d = DepthStencilAttachment::new(TextureFormat::Depth32Float, 2, 1, 1).unwrap();
        d.depth_mut().copy_from_slice(&[0.0, 1.0]);
        let dpath = dir.join("depth.png");
        d.save_png(&dpath).unwrap();
        assert_eq!(image::open(&dpath).unwrap().to_luma8().as_raw(), &[0, 255]);

        let bad = dir.join("missing-dir").join("x.png");
        let e = a.save_png(&bad).unwrap_err();
        assert!(e.to_string().contains("missing-dir"), "{e}");
        std::fs::remove_dir_all(&dir).unwrap();
    }

    #[test]
    fn depth_stencil_clear_load_store_and_bytes() {
        let mut d =
            DepthStencilAttachment::new(TextureFormat::Depth24PlusStencil8, 2, 1, 4).unwrap();
        d.clear(0.5, 0x1_03).unwrap();
        assert!(d
            .depth()
            .iter()
            .all(|&z| z == (8388608.0f64 / 16777215.0) as f32));
        assert_eq!(d.stencil(), [3; 8]);
        assert!(d.clear(1.5, 0).is_err());
        assert!(d.clear(f32::NAN, 0).is_err());
        d.load(Some(LoadOp::Clear(1.0)), Some(LoadOp::Load))
            .unwrap();
        assert_eq!(d.depth_at(1, 0, 3).unwrap(), 1.0);
        assert_eq!(d.stencil_at(1, 0, 3).unwrap(), 3);
        assert!(d.depth_at(2, 0, 0).is_err());
        d.store(Some(StoreOp::Store), Some(StoreOp::Discard));
        assert_eq!(d.stencil(), [0; 8]);
        assert_eq!(d.depth_bytes()[..4], [0x00, 0x00, 0x80, 0x3F]);
        assert_eq!(d.depth_bytes().len(), 32);
        assert_eq!(d.to_grey8(), [255, 255]);

        let s = DepthStencilAttachment::new(TextureFormat::Stencil8, 1, 1, 1).unwrap();
        assert!(s.depth().is_empty() && s.depth_bytes().is_empty());
        assert_eq!(s.stencil().len(), 1);
        let z = DepthStencilAttachment::new(TextureFormat::Depth16Unorm, 1, 1, 1).unwrap();
        assert!(z.stencil().is_empty());
        assert_eq!(z.stencil_at(0, 0, 0).unwrap(), 0);
    }
}
