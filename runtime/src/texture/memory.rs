//! The texture resource: every mip level and array layer of texel data in
//! WebGPU's byte layout, in atomic words.
//!
//! Level `l` is one dense block of texels in row-major order,
//! `((slice * height_l + y) * width_l + x) * samples + sample`, where
//! `slice` is the array layer of 1D/2D textures and the depth of 3D ones,
//! with the level's size from WebGPU's mip level size
//! (`max(1, size >> l)`, the depth too for 3D). A level's bytes are the
//! same as a tightly packed `GPUTexelCopyBufferLayout` of it, so a render
//! attachment's bytes become a texture with [`Texture::from_bytes`].
//!
//! The words are `AtomicU32`s accessed with `Relaxed` ordering: a shader's
//! `textureStore` needs only `&self`, and racing stores from several
//! threads are merely unordered, never undefined behaviour.

use super::error::TextureError;
use super::format::{check_supported, decode_float, encode_float, texel_size};
use std::sync::atomic::{AtomicU32, Ordering};
use wgpu_types::{Extent3d, TextureDimension, TextureFormat};

/// The largest texture wgsim allocates, in bytes (all levels).
const MAX_BYTES: u64 = 1 << 30;

/// What [`Texture::new`] creates (the parts of WebGPU's
/// `GPUTextureDescriptor` that matter to a CPU texture).
#[derive(Clone, Copy, PartialEq, Eq, Debug)]
pub struct TextureDescriptor {
    /// The texel format (one of the supported ones).
    pub format: TextureFormat,
    /// Width, height and depth (3D) or array layers (1D, 2D).
    pub size: Extent3d,
    /// 1D, 2D or 3D.
    pub dimension: TextureDimension,
    /// Mip levels, 1 to the full chain.
    pub mip_level_count: u32,
    /// Samples per texel, 1 or 4.
    pub sample_count: u32,
}

impl TextureDescriptor {
    /// A single-level, single-sample 2D texture of `layers` layers.
    pub fn d2(format: TextureFormat, width: u32, height: u32, layers: u32) -> Self {
        TextureDescriptor {
            format,
            size: Extent3d {
                width,
                height,
                depth_or_array_layers: layers,
            },
            dimension: TextureDimension::D2,
            mip_level_count: 1,
            sample_count: 1,
        }
    }
}

/// A texture: format, size, dimension, mip levels, samples, and texel data.
#[derive(Debug)]
pub struct Texture {
    pub(crate) desc: TextureDescriptor,
    /// Words of each mip level (little-endian bytes of the level's texels).
    pub(crate) levels: Vec<Vec<AtomicU32>>,
}

impl Texture {
    /// A copy of the texture and its texels (each render of a scene writes
    /// its own copy of the textures its passes write).
    pub fn duplicate(&self) -> Texture {
        Texture {
            desc: self.desc,
            levels: self
                .levels
                .iter()
                .map(|l| {
                    l.iter()
                        .map(|w| AtomicU32::new(w.load(Ordering::Relaxed)))
                        .collect()
                })
                .collect(),
        }
    }

    /// Set the texels to those of `from`, a texture of the same descriptor
    /// (a [`Texture::duplicate`] of this one).
    pub(crate) fn copy_texels_from(&self, from: &Texture) {
        debug_assert_eq!(self.desc, from.desc);
        for (level, from) in self.levels.iter().zip(&from.levels) {
            for (w, f) in level.iter().zip(from) {
                w.store(f.load(Ordering::Relaxed), Ordering::Relaxed);
            }
        }
    }

    /// A zeroed texture, validated like WebGPU's `createTexture`: supported
    /// format, non-zero size, 1D textures of height and depth 1, at most
    /// the full mip chain, 1 or 4 samples (multisampled textures are 2D with
    /// one level and one layer).
    pub fn new(desc: TextureDescriptor) -> Result<Texture, TextureError> {
        check_supported(desc.format)?;
        let Extent3d {
            width,
            height,
            depth_or_array_layers: depth,
        } = desc.size;
        if width == 0 || height == 0 || depth == 0 {
            return Err(TextureError::new(format!(
                "texture size {width}x{height}x{depth} has a zero dimension"
            )));
        }
        if desc.dimension == TextureDimension::D1 && (height != 1 || depth != 1) {
            return Err(TextureError::new(format!(
                "a 1D texture must have height and depth 1, not {width}x{height}x{depth}"
            )));
        }
        {
            use crate::limits::*;
            let check = |limit: Limit, what: &str, value: u32| {
                limit
                    .check(format!("the texture's {what}"), value.into())
                    .map_err(TextureError::new)
            };
            match desc.dimension {
                TextureDimension::D1 => check(MAX_TEXTURE_DIMENSION_1D, "width", width)?,
                TextureDimension::D2 => {
                    check(MAX_TEXTURE_DIMENSION_2D, "width", width)?;
                    check(MAX_TEXTURE_DIMENSION_2D, "height", height)?;
                    check(MAX_TEXTURE_ARRAY_LAYERS, "array layer count", depth)?;
                }
                TextureDimension::D3 => {
                    check(MAX_TEXTURE_DIMENSION_3D, "width", width)?;
                    check(MAX_TEXTURE_DIMENSION_3D, "height", height)?;
                    check(MAX_TEXTURE_DIMENSION_3D, "depth", depth)?;
                }
            }
        }
        let max_mips = desc.size.max_mips(desc.dimension);
        if desc.mip_level_count == 0 || desc.mip_level_count > max_mips {
            return Err(TextureError::new(format!(
                "mip level count {} is outside 1..={max_mips} for a {width}x{height}x{depth} texture",
                desc.mip_level_count
            )));
        }
        match desc.sample_count {
            1 => {}
            4 if desc.dimension == TextureDimension::D2
                && desc.mip_level_count == 1
                && depth == 1 => {}
            4 => {
                return Err(TextureError::new(
                    "a multisampled texture must be 2D with one mip level and one layer",
                ))
            }
            n => {
                return Err(TextureError::new(format!(
                    "sample count {n} is not supported (1 or 4)"
                )))
            }
        }
        let mut total = 0u64;
        let mut levels = Vec::with_capacity(desc.mip_level_count as usize);
        let texel = texel_size(desc.format) as u64;
        for level in 0..desc.mip_level_count {
            let e = desc.size.mip_level_size(level, desc.dimension);
            let bytes = [e.height, e.depth_or_array_layers, desc.sample_count]
                .into_iter()
                .try_fold(u64::from(e.width) * texel, |acc, n| {
                    acc.checked_mul(u64::from(n))
                })
                .unwrap_or(u64::MAX);
            total = total.saturating_add(bytes);
            if total > MAX_BYTES {
                return Err(TextureError::new(format!(
                    "texture {width}x{height}x{depth} of {:?} needs more than {MAX_BYTES} bytes",
                    desc.format
                )));
            }
            let words = bytes.div_ceil(4) as usize;
            levels.push((0..words).map(|_| AtomicU32::new(0)).collect());
        }
        Ok(Texture { desc, levels })
    }

    /// A single-level, single-sample texture whose level 0 is `bytes`, in
    /// the format's tightly packed layout (rows of `width * texel size`
    /// bytes, then rows of the next layer or depth slice).
    pub fn from_bytes(
        format: TextureFormat,
        size: Extent3d,
        dimension: TextureDimension,
        bytes: &[u8],
    ) -> Result<Texture, TextureError> {
        let texture = Texture::new(TextureDescriptor {
            format,
            size,
            dimension,
            mip_level_count: 1,
            sample_count: 1,
        })?;
        let expected = texture.level_byte_len(0);
        if bytes.len() != expected {
            return Err(TextureError::new(format!(
                "texture data of {} bytes does not match {}x{}x{} texels of {format:?} ({expected} bytes)",
                bytes.len(),
                size.width,
                size.height,
                size.depth_or_array_layers
            )));
        }
        texture.write_level(0, bytes);
        Ok(texture)
    }

    /// The texel format.
    pub fn format(&self) -> TextureFormat {
        self.desc.format
    }

    /// The size of level 0 (width, height, depth or layers).
    pub fn size(&self) -> Extent3d {
        self.desc.size
    }

    /// 1D, 2D or 3D.
    pub fn dimension(&self) -> TextureDimension {
        self.desc.dimension
    }

    /// Mip levels stored.
    pub fn mip_level_count(&self) -> u32 {
        self.desc.mip_level_count
    }

    /// Samples per texel.
    pub fn sample_count(&self) -> u32 {
        self.desc.sample_count
    }

    /// Array layers (1 for 3D textures, whose third size is depth).
    pub fn array_layer_count(&self) -> u32 {
        match self.desc.dimension {
            TextureDimension::D3 => 1,
            _ => self.desc.size.depth_or_array_layers,
        }
    }

    /// Width, height and slice count (depth for 3D, layers otherwise) of
    /// `level`: WebGPU's mip level size.
    /// Any `level` is defined (past the last, every size is 1).
    pub fn level_extent(&self, level: u32) -> [u32; 3] {
        let shrink = |n: u32| n.checked_shr(level).unwrap_or(0).max(1);
        let Extent3d {
            width,
            height,
            depth_or_array_layers: depth,
        } = self.desc.size;
        match self.desc.dimension {
            TextureDimension::D3 => [shrink(width), shrink(height), shrink(depth)],
            _ => [shrink(width), shrink(height), depth],
        }
    }

    /// Bytes of one level, all layers and samples.
    pub fn level_byte_len(&self, level: u32) -> usize {
        let [w, h, d] = self.level_extent(level);
        w as usize
            * h as usize
            * d as usize
            * self.desc.sample_count as usize
            * texel_size(self.desc.format)
    }

    /// A copy of the bytes of `level` (empty if there is no such level).
    pub fn level_bytes(&self, level: u32) -> Vec<u8> {
        let Some(words) = self.levels.get(level as usize) else {
            return Vec::new();
        };
        let mut out: Vec<u8> = words
            .iter()
            .flat_map(|w| w.load(Ordering::Relaxed).to_le_bytes())
            .collect();
        out.truncate(self.level_byte_len(level));
        out
    }

    /// A copy of bytes `range` of `level` (in the layout of
    /// [`Texture::level_bytes`]; clamped to the level).
    pub fn read_bytes(&self, level: u32, range: std::ops::Range<usize>) -> Vec<u8> {
        let Some(words) = self.levels.get(level as usize) else {
            return Vec::new();
        };
        let end = range.end.min(self.level_byte_len(level));
        let start = range.start.min(end);
        wgsim_vm::exec::read_word_bytes(words, start..end)
    }

    /// Overwrites bytes of `level` from `offset` with `bytes` (which must
    /// lie inside the level).
    pub fn write_bytes(&self, level: u32, offset: usize, bytes: &[u8]) -> Result<(), TextureError> {
        let Some(words) = self.levels.get(level as usize) else {
            return Err(TextureError::new(format!(
                "mip level {level} does not exist"
            )));
        };
        if offset
            .checked_add(bytes.len())
            .is_none_or(|end| end > self.level_byte_len(level))
        {
            return Err(TextureError::new(format!(
                "{} bytes at offset {offset} run past mip level {level} ({} bytes)",
                bytes.len(),
                self.level_byte_len(level)
            )));
        }
        wgsim_vm::exec::write_word_bytes(words, offset, bytes);
        Ok(())
    }

    /// The byte ranges of `level` holding a region (`origin` its first
    /// texel, `z` the slice; `extent` texels), row by row, slice by slice:
    /// an error naming the level's size when it does not fit (or the
    /// texture is multisampled, whose samples are not copied by region).
    fn region_ranges(
        &self,
        level: u32,
        origin: [u32; 3],
        extent: [u32; 3],
    ) -> Result<Vec<std::ops::Range<usize>>, TextureError> {
        let size = self.level_extent(level);
        let fits =
            (0..3).all(|k| u64::from(origin[k]) + u64::from(extent[k]) <= u64::from(size[k]));
        if level >= self.desc.mip_level_count || !fits || self.desc.sample_count != 1 {
            return Err(TextureError::new(format!(
                "the region {extent:?} at {origin:?} is not inside mip level {level} ({size:?}) of a single-sampled texture with {} levels",
                self.desc.mip_level_count
            )));
        }
        let block = texel_size(self.desc.format);
        let [w, h, _] = size.map(|n| n as usize);
        let row = extent[0] as usize * block;
        let mut out = Vec::new();
        for z in origin[2] as usize..(origin[2] + extent[2]) as usize {
            if origin[0] == 0 && extent[0] as usize == w {
                // Whole rows: one range for the slice's part.
                let at = (z * h + origin[1] as usize) * row;
                out.push(at..at + row * extent[1] as usize);
                continue;
            }
            for y in origin[1] as usize..(origin[1] + extent[1]) as usize {
                let at = ((z * h + y) * w + origin[0] as usize) * block;
                out.push(at..at + row);
            }
        }
        Ok(out)
    }

    /// A region's texels, tightly packed (rows, then slices).
    pub fn read_region(
        &self,
        level: u32,
        origin: [u32; 3],
        extent: [u32; 3],
    ) -> Result<Vec<u8>, TextureError> {
        let mut out = Vec::new();
        for r in self.region_ranges(level, origin, extent)? {
            out.extend_from_slice(&self.read_bytes(level, r));
        }
        Ok(out)
    }

    /// Overwrites a region with `bytes` laid out as
    /// [`Texture::read_region`] gives them.
    pub fn write_region(
        &self,
        level: u32,
        origin: [u32; 3],
        extent: [u32; 3],
        bytes: &[u8],
    ) -> Result<(), TextureError> {
        let ranges = self.region_ranges(level, origin, extent)?;
        let needed: usize = ranges.iter().map(|r| r.len()).sum();
        if bytes.len() != needed {
            return Err(TextureError::new(format!(
                "{} bytes for a region of {needed}",
                bytes.len()
            )));
        }
        let mut at = 0;
        for r in ranges {
            let n = r.len();
            self.write_bytes(level, r.start, &bytes[at..at + n])?;
            at += n;
        }
        Ok(())
    }

    /// Overwrites `level` with `bytes` in the layout of
    /// [`Texture::level_bytes`] (uploading a mip level or a storage
    /// texture's initial contents).
    pub fn set_level_bytes(&self, level: u32, bytes: &[u8]) -> Result<(), TextureError> {
        if level >= self.desc.mip_level_count {
            return Err(TextureError::new(format!(
                "mip level {level} does not exist (the texture has {})",
                self.desc.mip_level_count
            )));
        }
        let expected = self.level_byte_len(level);
        if bytes.len() != expected {
            return Err(TextureError::new(format!(
                "mip level {level} needs {expected} bytes, not {}",
                bytes.len()
            )));
        }
        self.write_level(level, bytes);
        Ok(())
    }

    /// Overwrites `level` with `bytes` (its exact byte length).
    pub(crate) fn write_level(&self, level: u32, bytes: &[u8]) {
        let Some(words) = self.levels.get(level as usize) else {
            return;
        };
        for (word, chunk) in words.iter().zip(bytes.chunks(4)) {
            let mut b = [0u8; 4];
            b[..chunk.len()].copy_from_slice(chunk);
            word.store(u32::from_le_bytes(b), Ordering::Relaxed);
        }
    }

    /// Byte offset of a texel in its level; coordinates must be in range.
    fn texel_offset(&self, level: u32, x: u32, y: u32, slice: u32, sample: u32) -> usize {
        let [w, h, _] = self.level_extent(level);
        let index = ((slice as usize * h as usize + y as usize) * w as usize + x as usize)
            * self.desc.sample_count as usize
            + sample as usize;
        index * texel_size(self.desc.format)
    }

    /// The raw bytes of one texel (in-range coordinates; out-of-range ones
    /// read zeros). Texels of 1 or 2 bytes lie within one word, larger ones
    /// are whole words, because texels are aligned to their size.
    pub(crate) fn read_texel(&self, level: u32, [x, y, slice]: [u32; 3], sample: u32) -> [u8; 16] {
        let mut out = [0u8; 16];
        let size = texel_size(self.desc.format);
        let Some(words) = self.levels.get(level as usize) else {
            return out;
        };
        let offset = self.texel_offset(level, x, y, slice, sample);
        if size >= 4 {
            for i in 0..size / 4 {
                if let Some(w) = words.get(offset / 4 + i) {
                    out[4 * i..4 * i + 4].copy_from_slice(&w.load(Ordering::Relaxed).to_le_bytes());
                }
            }
        } else if let Some(w) = words.get(offset / 4) {
            let bytes = w.load(Ordering::Relaxed).to_le_bytes();
            let at = offset % 4;
            out[..size].copy_from_slice(&bytes[at..at + size]);
        }
        out
    }

    /// Writes the raw bytes of one texel (in-range coordinates). Sub-word
    /// texels are merged into their word with an atomic read-modify-write.
    pub(crate) fn write_texel(
        &self,
        level: u32,
        [x, y, slice]: [u32; 3],
        sample: u32,
        bytes: &[u8],
    ) {
        let size = texel_size(self.desc.format);
        let Some(words) = self.levels.get(level as usize) else {
            return;
        };
        let offset = self.texel_offset(level, x, y, slice, sample);
        if size >= 4 {
            for i in 0..size / 4 {
                if let Some(w) = words.get(offset / 4 + i) {
                    let v = u32::from_le_bytes([
                        bytes[4 * i],
                        bytes[4 * i + 1],
                        bytes[4 * i + 2],
                        bytes[4 * i + 3],
                    ]);
                    w.store(v, Ordering::Relaxed);
                }
            }
        } else if let Some(w) = words.get(offset / 4) {
            let at = offset % 4;
            let _ = w.fetch_update(Ordering::Relaxed, Ordering::Relaxed, |old| {
                let mut b = old.to_le_bytes();
                b[at..at + size].copy_from_slice(&bytes[..size]);
                Some(u32::from_le_bytes(b))
            });
        }
    }

    /// One texel decoded to linear RGBA floats.
    pub(crate) fn texel_f32(&self, level: u32, at: [u32; 3], sample: u32) -> [f32; 4] {
        decode_float(self.desc.format, &self.read_texel(level, at, sample))
    }

    /// Encodes and writes one texel from linear RGBA floats.
    pub(crate) fn set_texel_f32(&self, level: u32, at: [u32; 3], value: [f32; 4]) {
        let mut bytes = [0u8; 16];
        encode_float(self.desc.format, value, &mut bytes);
        self.write_texel(level, at, 0, &bytes);
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn byte_ranges_read_and_write_what_the_level_holds() {
        // r8unorm: one byte per texel, so ranges start and end mid-word.
        let t = Texture::new(TextureDescriptor::d2(TextureFormat::R8Unorm, 5, 3, 1)).unwrap();
        let bytes: Vec<u8> = (0..15).collect();
        t.set_level_bytes(0, &bytes).unwrap();
        assert_eq!(t.read_bytes(0, 0..15), bytes);
        assert_eq!(t.read_bytes(0, 3..9), vec![3, 4, 5, 6, 7, 8]);
        assert_eq!(t.read_bytes(0, 4..7), vec![4, 5, 6]);
        // Clamped to the level.
        assert_eq!(t.read_bytes(0, 13..40), vec![13, 14]);
        t.write_bytes(0, 2, &[90, 91, 92, 93, 94]).unwrap();
        assert_eq!(
            t.level_bytes(0),
            vec![0, 1, 90, 91, 92, 93, 94, 7, 8, 9, 10, 11, 12, 13, 14]
        );
        assert!(t.write_bytes(0, 12, &[1, 2, 3, 4]).is_err());
        assert!(t.write_bytes(1, 0, &[1]).is_err());
    }

    #[test]
    fn zero_sizes_bad_formats_and_mips_are_errors() {
        let mut d = TextureDescriptor::d2(TextureFormat::Rgba8Unorm, 0, 4, 1);
        assert!(Texture::new(d).unwrap_err().0.contains("zero"));
        d.size.width = 4;
        d.mip_level_count = 4; // 4x4 has 3 levels.
        assert!(Texture::new(d).unwrap_err().0.contains("mip level count 4"));
        d.mip_level_count = 3;
        assert!(Texture::new(d).is_ok());
        d.format = TextureFormat::Rgb10a2Unorm;
        assert!(Texture::new(d).unwrap_err().0.contains("Rgb10a2Unorm"));
        // Sizes whose byte count overflows are errors, not panics.
        let huge = TextureDescriptor::d2(TextureFormat::Rgba32Float, u32::MAX, u32::MAX, u32::MAX);
        let e = Texture::new(huge).unwrap_err().0;
        assert!(e.contains("maxTextureDimension2D of 8192"), "{e}");
        // Within the dimension limits, but beyond the memory bound.
        let big = TextureDescriptor::d2(TextureFormat::Rgba32Float, 8192, 8192, 2);
        let e = Texture::new(big).unwrap_err().0;
        assert!(e.contains("more than"), "{e}");
        let mut deep = TextureDescriptor::d2(TextureFormat::R8Unorm, 4, 4, 300);
        assert!(Texture::new(deep)
            .unwrap_err()
            .0
            .contains("maxTextureArrayLayers"));
        deep.size.depth_or_array_layers = 256;
        assert!(Texture::new(deep).is_ok());
    }

    #[test]
    fn from_bytes_checks_length_and_keeps_layout() {
        let size = Extent3d {
            width: 2,
            height: 2,
            depth_or_array_layers: 1,
        };
        let e = Texture::from_bytes(
            TextureFormat::R8Unorm,
            size,
            TextureDimension::D2,
            &[1, 2, 3],
        )
        .unwrap_err();
        assert!(e.0.contains("3 bytes"), "{e}");
        let t = Texture::from_bytes(
            TextureFormat::R8Unorm,
            size,
            TextureDimension::D2,
            &[1, 2, 3, 4],
        )
        .unwrap();
        // Texel (1, 1) is byte 3 (row-major).
        assert_eq!(t.read_texel(0, [1, 1, 0], 0)[0], 4);
        assert_eq!(t.read_texel(0, [1, 0, 0], 0)[0], 2);
        t.write_texel(0, [0, 1, 0], 0, &[9]);
        assert_eq!(t.level_bytes(0), vec![1, 2, 9, 4]);
        assert!(t
            .set_level_bytes(0, &[5, 6])
            .unwrap_err()
            .0
            .contains("4 bytes"));
        assert!(t
            .set_level_bytes(1, &[5])
            .unwrap_err()
            .0
            .contains("mip level 1"));
        t.set_level_bytes(0, &[5, 6, 7, 8]).unwrap();
        assert_eq!(t.read_texel(0, [0, 1, 0], 0)[0], 7);
    }

    #[test]
    fn depth16_is_stored_as_u16() {
        let size = Extent3d {
            width: 3,
            height: 1,
            depth_or_array_layers: 1,
        };
        let bytes: Vec<u8> = [0u16, 65535, 13107]
            .iter()
            .flat_map(|d| d.to_le_bytes())
            .collect();
        let t = Texture::from_bytes(
            TextureFormat::Depth16Unorm,
            size,
            TextureDimension::D2,
            &bytes,
        )
        .unwrap();
        assert_eq!(t.texel_f32(0, [1, 0, 0], 0)[0], 1.0);
        assert_eq!(t.texel_f32(0, [2, 0, 0], 0)[0], 0.2);
        assert_eq!(t.level_bytes(0), bytes);
    }

    #[test]
    fn racing_sub_word_writes_keep_their_neighbours() {
        // Four threads write the four bytes of each word of an r8unorm
        // texture: the read-modify-writes must not lose each other's bytes.
        let t = Texture::new(TextureDescriptor::d2(TextureFormat::R8Unorm, 64, 16, 1)).unwrap();
        std::thread::scope(|scope| {
            for lane in 0..4u32 {
                let t = &t;
                scope.spawn(move || {
                    for y in 0..16 {
                        for x in (lane..64).step_by(4) {
                            t.write_texel(0, [x, y, 0], 0, &[(x + y) as u8]);
                        }
                    }
                });
            }
        });
        let expected: Vec<u8> = (0..16u32)
            .flat_map(|y| (0..64).map(move |x| (x + y) as u8))
            .collect();
        assert_eq!(t.level_bytes(0), expected);
    }

    #[test]
    fn levels_follow_webgpu_mip_sizes() {
        let t = Texture::new(TextureDescriptor {
            format: TextureFormat::Rgba8Unorm,
            size: Extent3d {
                width: 5,
                height: 3,
                depth_or_array_layers: 4,
            },
            dimension: TextureDimension::D3,
            mip_level_count: 3,
            sample_count: 1,
        })
        .unwrap();
        assert_eq!(t.level_extent(0), [5, 3, 4]);
        assert_eq!(t.level_extent(1), [2, 1, 2]);
        assert_eq!(t.level_extent(2), [1, 1, 1]);
        assert_eq!(t.level_byte_len(1), 2 * 2 * 4);
        assert_eq!(t.array_layer_count(), 1);
    }
}
