//! Textures, texture views and samplers, validated as WebGPU's
//! `createTexture`, `createView` and `createSampler` validate them.
//!
//! A texture is stored where the runtime uses it: single-sample textures
//! of a format the texture unit samples ([`wgsim_runtime::texture`]) as a
//! runtime [`Texture`] (sampled, written as storage, copied, and copied
//! into a render pass's attachment and back); other formats a render pass
//! can draw into (`rg8unorm`, `depth24plus`, `depth24plus-stencil8`, ...)
//! and every multisampled texture as the render pass's own attachment
//! images, one per mip level and layer, which passes draw into directly.

use crate::error::Checked;
use crate::shared::Shared;
use std::sync::atomic::{AtomicBool, Ordering};
use std::sync::{Arc, Mutex, MutexGuard};
use wgpu::custom::*;
use wgsim_runtime::render::attachment::{ColorAttachment, DepthStencilAttachment};
use wgsim_runtime::texture::{Texture as Texels, TextureDescriptor};

/// A copy region's first texel and size as the runtime's texture
/// memory takes them.
fn origin_of(o: wgpu::Origin3d) -> [u32; 3] {
    [o.x, o.y, o.z]
}

fn extent_of(e: wgpu::Extent3d) -> [u32; 3] {
    [e.width, e.height, e.depth_or_array_layers]
}

/// A render pass's image of one subresource.
#[derive(Debug)]
pub(crate) enum Image {
    Color(ColorAttachment),
    Depth(DepthStencilAttachment),
}

#[derive(Debug)]
pub(crate) enum Storage {
    Texels(Texels),
    /// Per `level * layers + layer`.
    Images(Mutex<Vec<Image>>),
}

/// A texture's description and contents, shared by its views.
#[derive(Debug)]
pub(crate) struct TextureShared {
    pub(crate) label: String,
    pub(crate) format: wgpu::TextureFormat,
    pub(crate) size: wgpu::Extent3d,
    pub(crate) dimension: wgpu::TextureDimension,
    pub(crate) mip_level_count: u32,
    pub(crate) sample_count: u32,
    pub(crate) usage: wgpu::TextureUsages,
    view_formats: Vec<wgpu::TextureFormat>,
    /// `None` for a texture whose creation failed.
    pub(crate) storage: Option<Storage>,
    destroyed: AtomicBool,
}

impl TextureShared {
    pub(crate) fn name(&self) -> String {
        if self.label.is_empty() {
            "the texture".into()
        } else {
            format!("texture `{}`", self.label)
        }
    }

    /// Array layers (1 for a 3D texture).
    pub(crate) fn layers(&self) -> u32 {
        match self.dimension {
            wgpu::TextureDimension::D3 => 1,
            _ => self.size.depth_or_array_layers,
        }
    }

    /// Width, height and depth (3D; 1 otherwise) of `level`.
    pub(crate) fn level_extent(&self, level: u32) -> [u32; 3] {
        let shrink = |n: u32| n.checked_shr(level).unwrap_or(0).max(1);
        match self.dimension {
            wgpu::TextureDimension::D1 => [shrink(self.size.width), 1, 1],
            wgpu::TextureDimension::D2 => [shrink(self.size.width), shrink(self.size.height), 1],
            wgpu::TextureDimension::D3 => [
                shrink(self.size.width),
                shrink(self.size.height),
                shrink(self.size.depth_or_array_layers),
            ],
        }
    }

    pub(crate) fn texels(&self) -> Option<&Texels> {
        match &self.storage {
            Some(Storage::Texels(t)) => Some(t),
            _ => None,
        }
    }

    pub(crate) fn images(&self) -> Option<MutexGuard<'_, Vec<Image>>> {
        match &self.storage {
            Some(Storage::Images(m)) => Some(m.lock().unwrap_or_else(|e| e.into_inner())),
            _ => None,
        }
    }

    /// Why the texture cannot be used now.
    pub(crate) fn check_usable(&self, call: &str) -> Checked<()> {
        if self.storage.is_none() {
            return Err(format!("{call}: {} is invalid", self.name()));
        }
        if self.destroyed.load(Ordering::Acquire) {
            return Err(format!("{call}: {} was destroyed", self.name()));
        }
        Ok(())
    }

    /// Bytes of one texel block of the copyable `aspect`.
    pub(crate) fn block_size(&self, aspect: wgpu::TextureAspect) -> Option<u32> {
        self.format.block_copy_size(Some(aspect))
    }

    /// Check a copy region of `level` (texels `origin..origin + extent`,
    /// z: layers or depth slices).
    pub(crate) fn check_region(
        &self,
        call: &str,
        level: u32,
        origin: wgpu::Origin3d,
        extent: wgpu::Extent3d,
    ) -> Checked<()> {
        if level >= self.mip_level_count {
            return Err(format!(
                "{call}: mip level {level} of {}, which has {}",
                self.name(),
                self.mip_level_count
            ));
        }
        if self.sample_count > 1 {
            return Err(format!(
                "{call}: {} is multisampled (not copyable)",
                self.name()
            ));
        }
        let [w, h, d] = self.level_extent(level);
        let slices = if self.dimension == wgpu::TextureDimension::D3 {
            d
        } else {
            self.layers()
        };
        let fits = |o: u32, n: u32, max: u32| o.checked_add(n).is_some_and(|e| e <= max);
        if !(fits(origin.x, extent.width, w)
            && fits(origin.y, extent.height, h)
            && fits(origin.z, extent.depth_or_array_layers, slices))
        {
            return Err(format!(
                "{call}: {}x{}x{} texels at ({}, {}, {}) run past mip level {level} of {} ({w}x{h}x{slices})",
                extent.width,
                extent.height,
                extent.depth_or_array_layers,
                origin.x,
                origin.y,
                origin.z,
                self.name()
            ));
        }
        Ok(())
    }

    /// Rows of texels of a region, tightly packed (rows, then slices).
    /// Checked by [`TextureShared::check_region`]; colour images and
    /// runtime textures only.
    pub(crate) fn read_region(
        &self,
        level: u32,
        origin: wgpu::Origin3d,
        extent: wgpu::Extent3d,
    ) -> Checked<Vec<u8>> {
        let block = self
            .block_size(wgpu::TextureAspect::All)
            .ok_or_else(|| format!("{:?} textures cannot be copied whole", self.format))?
            as usize;
        let row = extent.width as usize * block;
        if let Some(t) = self.texels() {
            return t
                .read_region(level, origin_of(origin), extent_of(extent))
                .map_err(|e| e.0);
        }
        let mut out =
            Vec::with_capacity(row * (extent.height * extent.depth_or_array_layers) as usize);
        self.with_slices(
            level,
            origin.z,
            extent.depth_or_array_layers,
            |slice, pitch| {
                for y in origin.y..origin.y + extent.height {
                    let at = y as usize * pitch + origin.x as usize * block;
                    out.extend_from_slice(&slice[at..at + row]);
                }
                false
            },
        )?;
        Ok(out)
    }

    /// Write `bytes` (laid out as [`TextureShared::read_region`] gives)
    /// into a region.
    pub(crate) fn write_region(
        &self,
        level: u32,
        origin: wgpu::Origin3d,
        extent: wgpu::Extent3d,
        bytes: &[u8],
    ) -> Checked<()> {
        let block = self
            .block_size(wgpu::TextureAspect::All)
            .ok_or_else(|| format!("{:?} textures cannot be copied whole", self.format))?
            as usize;
        let row = extent.width as usize * block;
        if let Some(t) = self.texels() {
            return t
                .write_region(level, origin_of(origin), extent_of(extent), bytes)
                .map_err(|e| e.0);
        }
        let mut rows = bytes.chunks_exact(row.max(1));
        self.with_slices(
            level,
            origin.z,
            extent.depth_or_array_layers,
            |slice, pitch| {
                for y in origin.y..origin.y + extent.height {
                    let at = y as usize * pitch + origin.x as usize * block;
                    if let Some(r) = rows.next() {
                        slice[at..at + row].copy_from_slice(r);
                    }
                }
                true
            },
        )
    }

    /// Call `f` with the bytes of each of `count` layers from `first` of
    /// an attachment-image texture, and its row pitch; `f` returns whether
    /// it wrote them.
    fn with_slices(
        &self,
        level: u32,
        first: u32,
        count: u32,
        mut f: impl FnMut(&mut [u8], usize) -> bool,
    ) -> Checked<()> {
        let [_, h, _] = self.level_extent(level);
        match &self.storage {
            // Runtime textures are read and written by byte ranges.
            Some(Storage::Texels(_)) => Err(format!("{} is not an attachment image", self.name())),
            Some(Storage::Images(images)) => {
                let mut images = images.lock().unwrap_or_else(|e| e.into_inner());
                let layers = self.layers();
                for s in first..first + count {
                    match images.get_mut((level * layers + s) as usize) {
                        Some(Image::Color(c)) => {
                            let pitch = c.bytes().len() / h as usize;
                            f(c.bytes_mut(), pitch);
                        }
                        _ => {
                            return Err(format!(
                                "copies of {:?} textures are not supported by wgsim-wgpu yet",
                                self.format
                            ))
                        }
                    }
                }
                Ok(())
            }
            None => Err(format!("{} is invalid", self.name())),
        }
    }
}

/// A texture.
#[derive(Debug)]
pub struct Texture {
    pub(crate) shared: Arc<TextureShared>,
    device: Arc<Shared>,
}

impl Texture {
    pub(crate) fn new(device: &Arc<Shared>, desc: &wgpu::TextureDescriptor<'_>) -> Texture {
        let label = desc.label.unwrap_or_default().to_string();
        let storage = match create(device, desc) {
            Ok(s) => Some(s),
            Err(e) => {
                device.errors.validation(format!(
                    "create_texture{}: {e}",
                    if label.is_empty() {
                        String::new()
                    } else {
                        format!(" `{label}`")
                    }
                ));
                None
            }
        };
        Texture {
            shared: Arc::new(TextureShared {
                label,
                format: desc.format,
                size: desc.size,
                dimension: desc.dimension,
                mip_level_count: desc.mip_level_count,
                sample_count: desc.sample_count,
                usage: desc.usage,
                view_formats: desc.view_formats.to_vec(),
                storage,
                destroyed: AtomicBool::new(false),
            }),
            device: device.clone(),
        }
    }
}

/// WebGPU's `createTexture` validation, then the storage.
fn create(device: &Shared, desc: &wgpu::TextureDescriptor<'_>) -> Checked<Storage> {
    use wgpu::TextureDimension as D;
    use wgpu::TextureUsages as U;
    let wgpu::Extent3d {
        width,
        height,
        depth_or_array_layers: depth,
    } = desc.size;
    if width == 0 || height == 0 || depth == 0 {
        return Err(format!("size {width}x{height}x{depth} has a zero side"));
    }
    if desc.usage.is_empty() {
        return Err("no usage".into());
    }
    let limits = &device.limits;
    let (max_side, max_depth, name) = match desc.dimension {
        D::D1 => (limits.max_texture_dimension_1d, 1, "maxTextureDimension1D"),
        D::D2 => (
            limits.max_texture_dimension_2d,
            limits.max_texture_array_layers,
            "maxTextureDimension2D",
        ),
        D::D3 => (
            limits.max_texture_dimension_3d,
            limits.max_texture_dimension_3d,
            "maxTextureDimension3D",
        ),
    };
    if width > max_side || (desc.dimension != D::D1 && height > max_side) {
        return Err(format!("{width}x{height} is beyond {name} of {max_side}"));
    }
    if desc.dimension == D::D1 && height != 1 {
        return Err("a 1D texture has height 1".into());
    }
    if depth > max_depth {
        return Err(format!(
            "{depth} {} is beyond the limit of {max_depth}",
            if desc.dimension == D::D3 {
                "slices"
            } else {
                "layers"
            }
        ));
    }
    let largest = match desc.dimension {
        D::D1 => 1,
        D::D2 => width.max(height),
        D::D3 => width.max(height).max(depth),
    };
    let max_levels = 32 - largest.leading_zeros();
    if desc.mip_level_count == 0 || desc.mip_level_count > max_levels {
        return Err(format!(
            "{} mip levels (a {largest}-texel side has 1 to {max_levels})",
            desc.mip_level_count
        ));
    }
    match desc.sample_count {
        1 => {}
        4 => {
            if desc.dimension != D::D2
                || desc.mip_level_count != 1
                || depth != 1
                || !desc.usage.contains(U::RENDER_ATTACHMENT)
                || desc.usage.contains(U::STORAGE_BINDING)
            {
                return Err("a multisampled texture is 2D with one level and one layer, a render attachment, not a storage texture".into());
            }
            if desc.usage.contains(U::TEXTURE_BINDING)
                && !wgsim_runtime::texture::is_supported(desc.format)
            {
                return Err(format!(
                    "sampling multisampled {:?} textures is not supported by wgsim",
                    desc.format
                ));
            }
        }
        n => return Err(format!("sample count {n} (1 or 4)")),
    }
    let format = desc.format;
    let sampleable = wgsim_runtime::texture::is_supported(format);
    // Multisampled textures are runtime textures when they are sampled
    // (`texture_multisampled_2d`), attachment images otherwise.
    let sampled_ms = desc.sample_count > 1 && desc.usage.contains(U::TEXTURE_BINDING);
    if sampleable && (desc.sample_count == 1 || sampled_ms) {
        let texels = Texels::new(TextureDescriptor {
            format,
            size: desc.size,
            dimension: desc.dimension,
            mip_level_count: desc.mip_level_count,
            sample_count: desc.sample_count,
        })
        .map_err(|e| e.0)?;
        return Ok(Storage::Texels(texels));
    }
    if desc
        .usage
        .intersects(U::TEXTURE_BINDING | U::STORAGE_BINDING)
    {
        return Err(format!(
            "{format:?} textures cannot be sampled or bound as storage by wgsim (only drawn into)"
        ));
    }
    if !desc.usage.contains(U::RENDER_ATTACHMENT) {
        return Err(format!("the format {format:?} is not supported"));
    }
    // Drawn into only: one attachment image per level and layer, all
    // together within the runtime's texture size limit (checked before
    // anything is allocated).
    let is_depth = format.is_depth_stencil_format();
    let texel = if is_depth {
        5
    } else {
        u64::from(format.block_copy_size(None).unwrap_or(16))
    };
    let total: u64 = (0..desc.mip_level_count)
        .map(|level| {
            let shrink = |n: u32| u64::from((n >> level).max(1));
            shrink(width) * shrink(height) * u64::from(depth) * u64::from(desc.sample_count) * texel
        })
        .sum();
    const MAX_BYTES: u64 = 1 << 30;
    if total > MAX_BYTES {
        return Err(format!(
            "{total} bytes of attachment images, beyond wgsim's limit of {MAX_BYTES} per texture"
        ));
    }
    let mut images = Vec::new();
    for level in 0..desc.mip_level_count {
        let shrink = |n: u32| (n >> level).max(1);
        for _ in 0..depth {
            let (w, h) = (shrink(width), shrink(height));
            let image = if is_depth {
                Image::Depth(
                    DepthStencilAttachment::new(format, w, h, desc.sample_count)
                        .map_err(|e| e.to_string())?,
                )
            } else {
                Image::Color(
                    ColorAttachment::new(format, w, h, desc.sample_count)
                        .map_err(|e| e.to_string())?,
                )
            };
            images.push(image);
        }
    }
    Ok(Storage::Images(Mutex::new(images)))
}

impl TextureInterface for Texture {
    fn create_view(&self, desc: &wgpu::TextureViewDescriptor<'_>) -> DispatchTextureView {
        let view = TextureView::new(&self.shared, desc);
        if let Err(e) = &view {
            self.device
                .errors
                .validation(format!("create_view of {}: {e}", self.shared.name()));
        }
        DispatchTextureView::custom(view.unwrap_or_else(|_| TextureView::invalid(&self.shared)))
    }

    fn destroy(&self) {
        self.shared.destroyed.store(true, Ordering::Release);
    }
}

/// A view: the part of a texture a binding or an attachment sees.
#[derive(Debug, Clone)]
pub struct TextureView {
    pub(crate) texture: Arc<TextureShared>,
    pub(crate) format: wgpu::TextureFormat,
    pub(crate) dimension: wgpu::TextureViewDimension,
    pub(crate) aspect: wgpu::TextureAspect,
    pub(crate) base_mip_level: u32,
    pub(crate) mip_level_count: u32,
    pub(crate) base_array_layer: u32,
    pub(crate) array_layer_count: u32,
    pub(crate) valid: bool,
}

impl TextureViewInterface for TextureView {}

impl TextureView {
    fn invalid(texture: &Arc<TextureShared>) -> TextureView {
        TextureView {
            texture: texture.clone(),
            format: texture.format,
            dimension: wgpu::TextureViewDimension::D2,
            aspect: wgpu::TextureAspect::All,
            base_mip_level: 0,
            mip_level_count: 0,
            base_array_layer: 0,
            array_layer_count: 0,
            valid: false,
        }
    }

    fn new(
        texture: &Arc<TextureShared>,
        desc: &wgpu::TextureViewDescriptor<'_>,
    ) -> Checked<TextureView> {
        use wgpu::TextureViewDimension as V;
        texture.check_usable("create_view")?;
        let format = desc.format.unwrap_or(texture.format);
        if format != texture.format && !texture.view_formats.contains(&format) {
            return Err(format!(
                "format {format:?} is neither the texture's ({:?}) nor one of its view formats",
                texture.format
            ));
        }
        let layers = texture.layers();
        let dimension = desc.dimension.unwrap_or(match texture.dimension {
            wgpu::TextureDimension::D1 => V::D1,
            wgpu::TextureDimension::D2 if layers > 1 && desc.array_layer_count != Some(1) => {
                V::D2Array
            }
            wgpu::TextureDimension::D2 => V::D2,
            wgpu::TextureDimension::D3 => V::D3,
        });
        if dimension.compatible_texture_dimension() != texture.dimension {
            return Err(format!(
                "a {dimension:?} view of a {:?} texture",
                texture.dimension
            ));
        }
        let levels = desc
            .mip_level_count
            .unwrap_or(texture.mip_level_count.saturating_sub(desc.base_mip_level));
        if levels == 0
            || desc
                .base_mip_level
                .checked_add(levels)
                .is_none_or(|e| e > texture.mip_level_count)
        {
            return Err(format!(
                "mip levels {}..{} of a texture of {}",
                desc.base_mip_level,
                desc.base_mip_level.saturating_add(levels),
                texture.mip_level_count
            ));
        }
        let count = desc.array_layer_count.unwrap_or(match dimension {
            V::D1 | V::D2 | V::D3 => 1,
            V::Cube => 6,
            _ => layers.saturating_sub(desc.base_array_layer),
        });
        if count == 0
            || desc
                .base_array_layer
                .checked_add(count)
                .is_none_or(|e| e > layers)
        {
            return Err(format!(
                "layers {}..{} of a texture of {layers}",
                desc.base_array_layer,
                desc.base_array_layer.saturating_add(count)
            ));
        }
        let layers_ok = match dimension {
            V::D1 | V::D2 | V::D3 => count == 1,
            V::Cube => count == 6,
            V::CubeArray => count.is_multiple_of(6),
            V::D2Array => true,
        };
        if !layers_ok {
            return Err(format!("a {dimension:?} view of {count} layers"));
        }
        Ok(TextureView {
            texture: texture.clone(),
            format,
            dimension,
            aspect: desc.aspect,
            base_mip_level: desc.base_mip_level,
            mip_level_count: levels,
            base_array_layer: desc.base_array_layer,
            array_layer_count: count,
            valid: true,
        })
    }

    /// The runtime's view of it, for the texture unit.
    pub(crate) fn runtime_view(&self) -> wgsim_runtime::texture::TextureView {
        wgsim_runtime::texture::TextureView {
            dimension: Some(self.dimension),
            base_mip_level: self.base_mip_level,
            mip_level_count: Some(self.mip_level_count),
            base_array_layer: self.base_array_layer,
            array_layer_count: Some(self.array_layer_count),
        }
    }
}

/// A sampler: the runtime's sampler state.
#[derive(Debug)]
pub struct Sampler {
    pub(crate) sampler: Option<wgsim_runtime::texture::Sampler>,
}

impl SamplerInterface for Sampler {}

impl Sampler {
    pub(crate) fn new(device: &Shared, desc: &wgpu::SamplerDescriptor<'_>) -> Sampler {
        let s = wgsim_runtime::texture::Sampler {
            address_mode_u: desc.address_mode_u,
            address_mode_v: desc.address_mode_v,
            address_mode_w: desc.address_mode_w,
            mag_filter: desc.mag_filter,
            min_filter: desc.min_filter,
            mipmap_filter: desc.mipmap_filter,
            lod_min_clamp: desc.lod_min_clamp,
            lod_max_clamp: desc.lod_max_clamp,
            compare: desc.compare,
            max_anisotropy: desc.anisotropy_clamp,
            border_color: desc
                .border_color
                .unwrap_or(wgpu::SamplerBorderColor::TransparentBlack),
        };
        match s.validate() {
            Ok(()) => Sampler { sampler: Some(s) },
            Err(e) => {
                device.errors.validation(format!(
                    "create_sampler{}: {}",
                    desc.label.map(|l| format!(" `{l}`")).unwrap_or_default(),
                    e.0
                ));
                Sampler { sampler: None }
            }
        }
    }
}

/// A linear layout of texel rows in a buffer or in `write_texture`'s data
/// (WebGPU's `GPUTexelCopyBufferLayout`), validated for one copy.
#[derive(Clone, Copy, Debug)]
pub(crate) struct Linear {
    pub(crate) offset: u64,
    pub(crate) bytes_per_row: u64,
    pub(crate) rows_per_image: u64,
    /// Bytes of one row of the copy.
    pub(crate) row: u64,
    pub(crate) rows: u64,
    pub(crate) images: u64,
}

impl Linear {
    /// WebGPU's "validating linear texture data" for a copy of `extent`
    /// texels of `block` bytes from (or into) `len` bytes; buffer copies
    /// (`buffer`) also need rows 256 bytes apart and an aligned offset.
    pub(crate) fn check(
        call: &str,
        layout: wgpu::TexelCopyBufferLayout,
        extent: wgpu::Extent3d,
        block: u32,
        len: u64,
        buffer: bool,
    ) -> Checked<Linear> {
        let row = u64::from(extent.width) * u64::from(block);
        let (rows, images) = (
            u64::from(extent.height),
            u64::from(extent.depth_or_array_layers),
        );
        if (rows > 1 || images > 1) && layout.bytes_per_row.is_none() {
            return Err(format!(
                "{call}: bytes_per_row is needed for more than one row"
            ));
        }
        if images > 1 && layout.rows_per_image.is_none() {
            return Err(format!(
                "{call}: rows_per_image is needed for more than one image"
            ));
        }
        let bytes_per_row = layout.bytes_per_row.map_or(row, u64::from);
        let rows_per_image = layout.rows_per_image.map_or(rows, u64::from);
        if bytes_per_row < row {
            return Err(format!(
                "{call}: bytes_per_row {bytes_per_row} is less than a row of {row} bytes"
            ));
        }
        if rows_per_image < rows {
            return Err(format!(
                "{call}: rows_per_image {rows_per_image} is less than the copy's {rows} rows"
            ));
        }
        if buffer {
            if layout
                .bytes_per_row
                .is_some_and(|b| b % wgpu::COPY_BYTES_PER_ROW_ALIGNMENT != 0)
            {
                return Err(format!(
                    "{call}: bytes_per_row {bytes_per_row} is not a multiple of {}",
                    wgpu::COPY_BYTES_PER_ROW_ALIGNMENT
                ));
            }
            if !layout.offset.is_multiple_of(u64::from(block)) {
                return Err(format!(
                    "{call}: offset {} is not a multiple of the texel size {block}",
                    layout.offset
                ));
            }
        }
        let needed = if row == 0 || rows == 0 || images == 0 {
            0
        } else {
            bytes_per_row * rows_per_image * (images - 1) + bytes_per_row * (rows - 1) + row
        };
        if layout
            .offset
            .checked_add(needed)
            .is_none_or(|end| end > len)
        {
            return Err(format!(
                "{call}: the copy needs {needed} bytes from offset {}, the {} has {len}",
                layout.offset,
                if buffer { "buffer" } else { "data" }
            ));
        }
        Ok(Linear {
            offset: layout.offset,
            bytes_per_row,
            rows_per_image,
            row,
            rows,
            images,
        })
    }

    /// The byte ranges of the rows, in order (rows, then images).
    pub(crate) fn row_ranges(&self) -> impl Iterator<Item = std::ops::Range<u64>> + '_ {
        (0..self.images).flat_map(move |i| {
            (0..self.rows).map(move |r| {
                let at = self.offset + (i * self.rows_per_image + r) * self.bytes_per_row;
                at..at + self.row
            })
        })
    }
}

/// A copy's texture side (WebGPU's `GPUTexelCopyTextureInfo`), checked.
#[derive(Debug, Clone)]
pub(crate) struct TextureCopy {
    pub(crate) texture: Arc<TextureShared>,
    pub(crate) mip_level: u32,
    pub(crate) origin: wgpu::Origin3d,
    pub(crate) block: u32,
}

impl TextureCopy {
    pub(crate) fn check(
        call: &str,
        info: &wgpu::TexelCopyTextureInfo<'_>,
        extent: wgpu::Extent3d,
        usage: wgpu::TextureUsages,
    ) -> Checked<TextureCopy> {
        let Some(t) = info.texture.as_custom::<Texture>() else {
            return Err(format!("{call}: a texture of another backend"));
        };
        let t = t.shared.clone();
        t.check_usable(call)?;
        if !t.usage.contains(usage) {
            return Err(format!("{call}: {} lacks the usage {usage:?}", t.name()));
        }
        let block = t.block_size(info.aspect).ok_or_else(|| {
            format!(
                "{call}: the {:?} aspect of {:?} cannot be copied",
                info.aspect, t.format
            )
        })?;
        if t.format.is_depth_stencil_format() && t.texels().is_none() {
            return Err(format!(
                "{call}: copies of {:?} textures are not supported by wgsim-wgpu yet",
                t.format
            ));
        }
        t.check_region(call, info.mip_level, info.origin, extent)?;
        Ok(TextureCopy {
            texture: t,
            mip_level: info.mip_level,
            origin: info.origin,
            block,
        })
    }
}
