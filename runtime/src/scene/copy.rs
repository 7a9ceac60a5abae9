//! Copy passes (`kind = "copy"`): each `[[pass.copy]]` checked at load as
//! WebGPU checks `copyBufferToBuffer`, `clearBuffer`,
//! `copyBufferToTexture`, `copyTextureToBuffer` and
//! `copyTextureToTexture` ([`Scene::plan_copies`]), and the region reads
//! and writes a run does with them ([`read_region`], [`write_region`]).

use super::file::{CopyDesc, CopyPlace, CopySize, PassDesc, Spanned};
use super::place::{names, Place};
use super::state::{BufferSlice, CopyPlan, Image, ImageRegion, Scene, TexelLayout};
use crate::error::RuntimeError;
use crate::render::attachment::{ColorAttachment, DepthStencilAttachment};
use crate::texture::Texture;
use wgpu_types::TextureFormat;

/// WebGPU's `COPY_BYTES_PER_ROW_ALIGNMENT`.
const BYTES_PER_ROW_ALIGNMENT: u64 = 256;

/// An image a copy reads or writes: a texture of the scene (written in
/// place: this render's copy) or a target's attachment.
pub enum ImageMut<'a> {
    Texture(&'a Texture),
    Color(&'a mut ColorAttachment),
    Depth(&'a mut DepthStencilAttachment),
}

impl Scene {
    /// Copy pass `p`'s copies, checked.
    pub(super) fn plan_copies(
        &self,
        place: &Place,
        pass: &PassDesc,
        p: usize,
    ) -> Result<Vec<CopyPlan>, RuntimeError> {
        let foreign = [
            ("color", !pass.color.is_empty()),
            ("depth", pass.depth.is_some()),
            ("draw", !pass.draws.is_empty()),
            ("shader", pass.shader.is_some()),
            ("bind", !pass.bind.is_empty()),
            (
                "dispatch",
                pass.dispatch.is_some() || pass.dispatch_indirect.is_some(),
            ),
            ("viewport", pass.viewport.is_some()),
            ("scissor", pass.scissor.is_some()),
        ];
        if let Some((key, _)) = foreign.iter().find(|k| k.1) {
            let at = pass.kind.as_ref().map(Spanned::span).unwrap_or_default();
            return Err(place.span(
                at,
                format!("pass {p}: a copy pass has `[[pass.copy]]` tables, no `{key}`"),
            ));
        }
        pass.copies
            .iter()
            .map(|c| {
                self.plan_copy(c.get_ref())
                    .map_err(|e| place.at(c, format!("pass {p}: {e}")))
            })
            .collect()
    }

    fn plan_copy(&self, c: &CopyDesc) -> Result<CopyPlan, String> {
        match (&c.from, c.size) {
            (None, CopySize::Bytes(size)) => {
                let to = self.buffer_side(&c.to, size, "clear")?;
                Ok(CopyPlan::Clear(to))
            }
            (None, CopySize::Extent(extent)) => {
                let to = self.image_side(&c.to, extent, "clear")?;
                Ok(CopyPlan::ClearImage(to))
            }
            (Some(from), CopySize::Bytes(size)) => {
                let from = self.buffer_side(from, size, "from")?;
                let to = self.buffer_side(&c.to, size, "to")?;
                if from.name == to.name {
                    return Err(format!(
                        "buffer `{}` is both the source and the destination of a copy",
                        from.name
                    ));
                }
                Ok(CopyPlan::Buffers {
                    from,
                    to_buffer: to.name,
                    to_offset: to.offset,
                })
            }
            (Some(from), CopySize::Extent(extent)) => {
                match (from.buffer.is_some(), c.to.buffer.is_some()) {
                    (true, true) => Err("a copy between two buffers gives `size` in bytes".into()),
                    (true, false) => {
                        let image = self.image_side(&c.to, extent, "to")?;
                        let (buffer, layout) = self.layout_side(from, &image, "from")?;
                        Ok(CopyPlan::BufferToImage {
                            buffer,
                            layout,
                            image,
                        })
                    }
                    (false, true) => {
                        let image = self.image_side(from, extent, "from")?;
                        let (buffer, layout) = self.layout_side(&c.to, &image, "to")?;
                        Ok(CopyPlan::ImageToBuffer {
                            image,
                            buffer,
                            layout,
                        })
                    }
                    (false, false) => {
                        let from = self.image_side(from, extent, "from")?;
                        let to = self.image_side(&c.to, extent, "to")?;
                        let (a, b) = (self.image_format(&from.image), self.image_format(&to.image));
                        if a.remove_srgb_suffix() != b.remove_srgb_suffix() {
                            return Err(format!(
                                "a copy from {a:?} to {b:?}: the formats must be the same (up to -srgb)"
                            ));
                        }
                        if from.image == to.image && from.mip == to.mip {
                            let overlap = (0..3).all(|k| {
                                from.origin[k] < to.origin[k] + extent[k]
                                    && to.origin[k] < from.origin[k] + extent[k]
                            });
                            if overlap {
                                return Err(
                                    "the copy's source and destination regions overlap".into()
                                );
                            }
                        }
                        Ok(CopyPlan::Images { from, to })
                    }
                }
            }
        }
    }

    /// A buffer range of `size` bytes (`what`: which side).
    fn buffer_side(&self, place: &CopyPlace, size: u64, what: &str) -> Result<BufferSlice, String> {
        let Some(name) = &place.buffer else {
            return Err(format!(
                "{what}: a copy of {size} bytes is between buffers: give `buffer`"
            ));
        };
        if place.texture.is_some() || place.target.is_some() {
            return Err(format!("{what}: one of `buffer`, `texture` or `target`"));
        }
        let Some(b) = self.buffers.get(name) else {
            return Err(format!(
                "{what}: no buffer named `{name}` (buffers: {})",
                names(&self.buffers)
            ));
        };
        let len = b.len() as u64;
        if !place.offset.is_multiple_of(4)
            || !size.is_multiple_of(4)
            || place.offset.checked_add(size).is_none_or(|end| end > len)
        {
            return Err(format!(
                "{what}: {size} bytes at offset {} of buffer `{name}` ({len} bytes): offset and size multiples of 4, inside the buffer",
                place.offset
            ));
        }
        Ok(BufferSlice {
            name: name.clone(),
            offset: place.offset,
            size,
        })
    }

    /// A region of `extent` texels of a texture or target.
    fn image_side(
        &self,
        place: &CopyPlace,
        extent: [u32; 3],
        what: &str,
    ) -> Result<ImageRegion, String> {
        let (image, size, levels, samples, format) = match (&place.texture, &place.target) {
            (Some(t), None) => {
                let Some(tex) = self.textures.get(t) else {
                    return Err(format!(
                        "{what}: no texture named `{t}` (textures: {})",
                        names(&self.textures)
                    ));
                };
                (
                    Image::Texture(t.clone()),
                    tex.level_extent(place.mip),
                    tex.mip_level_count(),
                    tex.sample_count(),
                    tex.format(),
                )
            }
            (None, Some(t)) => {
                let Some(info) = self.targets.get(t) else {
                    return Err(format!(
                        "{what}: no target named `{t}` (targets: {})",
                        names(&self.targets)
                    ));
                };
                if info.depth && info.format != TextureFormat::Depth32Float {
                    return Err(format!(
                        "{what}: target `{t}` is {:?}: of the depth formats only depth32float can be copied",
                        info.format
                    ));
                }
                let [w, h] = info.size;
                (Image::Target(t.clone()), [w, h, 1], 1, info.samples, info.format)
            }
            _ => {
                return Err(format!(
                    "{what}: a copy of texels names one `texture` or `target` (or a `buffer`, with the other side an image)"
                ))
            }
        };
        if place.bytes_per_row.is_some() || place.rows_per_image.is_some() || place.offset != 0 {
            return Err(format!(
                "{what}: offset, bytes-per-row and rows-per-image belong to the buffer side"
            ));
        }
        if samples != 1 {
            return Err(format!(
                "{what}: a multisampled {format:?} image cannot be copied"
            ));
        }
        if place.mip >= levels {
            return Err(format!(
                "{what}: mip {} of an image with {levels} levels",
                place.mip
            ));
        }
        let o = place.origin;
        if (0..3).any(|k| u64::from(o[k]) + u64::from(extent[k]) > u64::from(size[k])) {
            return Err(format!(
                "{what}: {extent:?} texels at {o:?} reach past mip {} ({size:?})",
                place.mip
            ));
        }
        Ok(ImageRegion {
            image,
            mip: place.mip,
            origin: o,
            extent,
        })
    }

    /// The buffer side of a copy with `image`: its name and layout, with
    /// the buffer holding every row.
    fn layout_side(
        &self,
        place: &CopyPlace,
        image: &ImageRegion,
        what: &str,
    ) -> Result<(String, TexelLayout), String> {
        let name = place.buffer.clone().unwrap_or_default();
        if place.texture.is_some() || place.target.is_some() {
            return Err(format!("{what}: one of `buffer`, `texture` or `target`"));
        }
        let Some(b) = self.buffers.get(&name) else {
            return Err(format!(
                "{what}: no buffer named `{name}` (buffers: {})",
                names(&self.buffers)
            ));
        };
        let block = texel_bytes(self.image_format(&image.image));
        let [w, h, d] = image.extent.map(u64::from);
        let row = w * block;
        let bytes_per_row = match place.bytes_per_row {
            Some(n) => u64::from(n),
            None if h > 1 || d > 1 => {
                return Err(format!(
                    "{what}: a copy of several rows gives bytes-per-row (a multiple of {BYTES_PER_ROW_ALIGNMENT})"
                ))
            }
            None => row,
        };
        if place.bytes_per_row.is_some()
            && (!bytes_per_row.is_multiple_of(BYTES_PER_ROW_ALIGNMENT) || bytes_per_row < row)
        {
            return Err(format!(
                "{what}: bytes-per-row {bytes_per_row}: a multiple of {BYTES_PER_ROW_ALIGNMENT}, at least the {row} bytes of a row"
            ));
        }
        let rows_per_image = match place.rows_per_image {
            Some(n) if u64::from(n) < h => {
                return Err(format!(
                    "{what}: rows-per-image {n} is less than the {h} rows"
                ))
            }
            Some(n) => u64::from(n),
            None if d > 1 => {
                return Err(format!(
                    "{what}: a copy of several layers gives rows-per-image"
                ))
            }
            None => h,
        };
        if !place.offset.is_multiple_of(block) {
            return Err(format!(
                "{what}: offset {} must be a multiple of the texel size {block}",
                place.offset
            ));
        }
        let needed = if w == 0 || h == 0 || d == 0 {
            0
        } else {
            // Saturating: a layout past any buffer is refused below.
            bytes_per_row
                .saturating_mul(rows_per_image)
                .saturating_mul(d - 1)
                .saturating_add(bytes_per_row.saturating_mul(h - 1))
                .saturating_add(row)
        };
        let len = b.len() as u64;
        if place.offset.checked_add(needed).is_none_or(|end| end > len) {
            return Err(format!(
                "{what}: the copy needs {needed} bytes from offset {} of buffer `{name}` ({len} bytes)",
                place.offset
            ));
        }
        Ok((
            name,
            TexelLayout {
                offset: place.offset,
                bytes_per_row,
                rows_per_image,
            },
        ))
    }

    /// The bytes of one row of region `r` (its texels' copy size).
    pub(super) fn row_bytes(&self, r: &ImageRegion) -> usize {
        r.extent[0] as usize * texel_bytes(self.image_format(&r.image)) as usize
    }

    fn image_format(&self, image: &Image) -> TextureFormat {
        match image {
            Image::Texture(t) => self.textures[t].format(),
            Image::Target(t) => self.targets[t].format,
        }
    }
}

/// Bytes per texel of a copyable format (depth32float's depth: 4).
fn texel_bytes(format: TextureFormat) -> u64 {
    match format {
        TextureFormat::Depth32Float => 4,
        f => u64::from(f.block_copy_size(None).unwrap_or(4)),
    }
}

/// The byte ranges of a region of a `width` x `height` image of `block`
/// bytes per texel (one slice).
fn rows(
    [width, _]: [u32; 2],
    block: usize,
    origin: [u32; 3],
    extent: [u32; 3],
) -> impl Iterator<Item = std::ops::Range<usize>> {
    let row = extent[0] as usize * block;
    (origin[1]..origin[1] + extent[1]).map(move |y| {
        let at = (y as usize * width as usize + origin[0] as usize) * block;
        at..at + row
    })
}

/// A region's texels, tightly packed (checked at load to fit).
pub fn read_region(image: &ImageMut, r: &ImageRegion) -> Result<Vec<u8>, RuntimeError> {
    let err = |e: crate::texture::TextureError| RuntimeError::Render { message: e.0 };
    Ok(match image {
        ImageMut::Texture(t) => t.read_region(r.mip, r.origin, r.extent).map_err(err)?,
        ImageMut::Color(c) => {
            let block = c.format().texel_size();
            let bytes = c.bytes();
            rows([c.width(), c.height()], block, r.origin, r.extent)
                .flat_map(|range| bytes[range].to_vec())
                .collect()
        }
        ImageMut::Depth(d) => {
            let depth = d.depth();
            rows([d.width(), d.height()], 1, r.origin, r.extent)
                .flat_map(|range| {
                    depth[range]
                        .iter()
                        .flat_map(|z| z.to_le_bytes())
                        .collect::<Vec<_>>()
                })
                .collect()
        }
    })
}

/// Overwrites a region with `bytes` (as [`read_region`] lays them out).
pub fn write_region(image: ImageMut, r: &ImageRegion, bytes: &[u8]) -> Result<(), RuntimeError> {
    let err = |e: crate::texture::TextureError| RuntimeError::Render { message: e.0 };
    match image {
        ImageMut::Texture(t) => t
            .write_region(r.mip, r.origin, r.extent, bytes)
            .map_err(err)?,
        ImageMut::Color(c) => {
            let block = c.format().texel_size();
            let size = [c.width(), c.height()];
            let mut at = 0;
            let out = c.bytes_mut();
            for range in rows(size, block, r.origin, r.extent) {
                let n = range.len();
                out[range].copy_from_slice(&bytes[at..at + n]);
                at += n;
            }
        }
        ImageMut::Depth(d) => {
            let size = [d.width(), d.height()];
            let mut values = bytes
                .chunks_exact(4)
                .map(|b| f32::from_le_bytes([b[0], b[1], b[2], b[3]]));
            let depth = d.depth_mut();
            for range in rows(size, 1, r.origin, r.extent) {
                for z in &mut depth[range] {
                    *z = values.next().unwrap_or(0.0);
                }
            }
        }
    }
    Ok(())
}
