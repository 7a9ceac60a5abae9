//! Binding textures and samplers to a program's slots, and the texture
//! unit the VM calls.
//!
//! [`TextureBindings::new`] checks every binding against the slot the
//! shader declares, like WebGPU's bind group validation against a
//! pipeline's layout: view dimension and arrayness, sample type (float,
//! uint, depth), multisampling, storage format, comparison samplers, and
//! the view's level and layer ranges. Errors name the WGSL variable and
//! its `@group`/`@binding`. Which sampler meets which texture is only known
//! per call, so the pairing rules (a comparison sampler only with a depth
//! texture and `textureSampleCompare*`; no sampling of storage, integer or
//! multisampled textures) are checked by each sample request, with errors
//! that trap the instruction.
//!
//! Out-of-range integer accesses follow WGSL's robust rules: `textureLoad`
//! clamps the coordinates, level, array layer and sample index into range
//! (returning the clamped texel), `textureStore` drops writes outside the
//! texture.

use super::error::TextureError;
use super::filter::{gather, sample, LodInput, SampleInput, ViewRef};
use super::format::{decode_bits, encode_bits, sample_type, SampleType};
use super::memory::Texture;
use super::sampler::Sampler;
use wgpu_types::{TextureFormat, TextureViewDimension};
use wgsim_vm::bytecode::ScalarKind;
use wgsim_vm::texture::{
    ImageClass, ImageDim, LoadRequest, Lod, Query, SampleRequest, SamplerSlot, StorageFormat,
    StoreRequest, TextureSlot, TextureUnit,
};

/// Which part of a texture a binding sees (WebGPU's
/// `GPUTextureViewDescriptor`). `None` fields take WebGPU's defaults: the
/// rest of the levels or layers, and the dimension the shader declares.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub struct TextureView {
    /// 1d, 2d, 2d-array, cube, cube-array or 3d (`None`: as declared).
    pub dimension: Option<TextureViewDimension>,
    /// The first mip level the view sees (its level 0).
    pub base_mip_level: u32,
    /// Levels seen (`None`: all from the base).
    pub mip_level_count: Option<u32>,
    /// The first array layer the view sees.
    pub base_array_layer: u32,
    /// Layers seen (`None`: all from the base; 6 per cube).
    pub array_layer_count: Option<u32>,
}

/// A texture bound through a view.
#[derive(Clone, Copy, Debug)]
pub struct BoundTexture<'a> {
    /// The texture.
    pub texture: &'a Texture,
    /// The part of it the shader sees.
    pub view: TextureView,
}

impl<'a> BoundTexture<'a> {
    /// The whole texture, viewed as the shader declares it.
    pub fn whole(texture: &'a Texture) -> Self {
        BoundTexture {
            texture,
            view: TextureView::default(),
        }
    }
}

/// A bound texture slot: the shader's declaration and the view.
struct TextureBinding<'a> {
    slot: TextureSlot,
    view: ViewRef<'a>,
}

/// A bound sampler slot.
struct SamplerBinding<'a> {
    slot: SamplerSlot,
    sampler: &'a Sampler,
}

/// The textures and samplers bound to one program, in the order of its
/// texture and sampler slots: the runtime's [`TextureUnit`].
pub struct TextureBindings<'a> {
    textures: Vec<TextureBinding<'a>>,
    samplers: Vec<SamplerBinding<'a>>,
}

/// `texture `albedo: texture_2d<f32>` (@group(0) @binding(1))`.
fn describe(slot: &TextureSlot) -> String {
    format!(
        "texture `{}: {}` (@group({}) @binding({}))",
        slot.name, slot.type_name, slot.binding.0, slot.binding.1
    )
}

/// `sampler `s` (@group(0) @binding(2))`.
fn describe_sampler(slot: &SamplerSlot) -> String {
    let kind = if slot.comparison {
        "sampler_comparison"
    } else {
        "sampler"
    };
    format!(
        "sampler `{}: {kind}` (@group({}) @binding({}))",
        slot.name, slot.binding.0, slot.binding.1
    )
}

/// The view dimension a slot declares.
fn slot_view_dimension(slot: &TextureSlot) -> Result<TextureViewDimension, TextureError> {
    Ok(match (slot.dim, slot.arrayed) {
        (ImageDim::D1, false) => TextureViewDimension::D1,
        (ImageDim::D2, false) => TextureViewDimension::D2,
        (ImageDim::D2, true) => TextureViewDimension::D2Array,
        (ImageDim::Cube, false) => TextureViewDimension::Cube,
        (ImageDim::Cube, true) => TextureViewDimension::CubeArray,
        (ImageDim::D3, false) => TextureViewDimension::D3,
        (dim, true) => {
            return Err(TextureError::new(format!(
                "{}: arrayed {dim:?} textures do not exist",
                describe(slot)
            )))
        }
    })
}

/// The texture format of a WGSL storage texel format, where wgsim stores it.
fn storage_texture_format(format: StorageFormat) -> Option<TextureFormat> {
    Some(match format {
        StorageFormat::Rgba8Unorm => TextureFormat::Rgba8Unorm,
        StorageFormat::Rgba8Uint => TextureFormat::Rgba8Uint,
        StorageFormat::Rgba16Float => TextureFormat::Rgba16Float,
        StorageFormat::R32Uint => TextureFormat::R32Uint,
        StorageFormat::R32Float => TextureFormat::R32Float,
        StorageFormat::Rg32Float => TextureFormat::Rg32Float,
        StorageFormat::Rgba32Float => TextureFormat::Rgba32Float,
        StorageFormat::Bgra8Unorm => TextureFormat::Bgra8Unorm,
        _ => return None,
    })
}

/// Resolves a view against its texture and checks it against the slot.
fn bind_texture<'a>(
    slot: &TextureSlot,
    bound: &BoundTexture<'a>,
) -> Result<ViewRef<'a>, TextureError> {
    let what = describe(slot);
    let texture = bound.texture;
    let expected = slot_view_dimension(slot)?;
    let dimension = bound.view.dimension.unwrap_or(expected);
    if dimension != expected {
        return Err(TextureError::new(format!(
            "{what}: a {dimension:?} view is bound where the shader declares {expected:?}"
        )));
    }
    if texture.dimension() != dimension.compatible_texture_dimension() {
        return Err(TextureError::new(format!(
            "{what}: a {:?} texture cannot be viewed as {dimension:?}",
            texture.dimension()
        )));
    }
    let range = |base: u32, count: Option<u32>, total: u32, what_range: &str| {
        let count = count.unwrap_or(total.saturating_sub(base));
        if count == 0 || base.checked_add(count).is_none_or(|end| end > total) {
            Err(TextureError::new(format!(
                "{what}: {what_range} {base}..{} are outside the texture's {total}",
                base.saturating_add(count)
            )))
        } else {
            Ok(count)
        }
    };
    let view = &bound.view;
    let level_count = range(
        view.base_mip_level,
        view.mip_level_count,
        texture.mip_level_count(),
        "mip levels",
    )?;
    let layer_count = range(
        view.base_array_layer,
        view.array_layer_count,
        texture.array_layer_count(),
        "array layers",
    )?;
    let layers_ok = match dimension {
        TextureViewDimension::Cube => layer_count == 6,
        TextureViewDimension::CubeArray => layer_count % 6 == 0,
        TextureViewDimension::D2Array => true,
        _ => layer_count == 1,
    };
    if !layers_ok {
        return Err(TextureError::new(format!(
            "{what}: a {dimension:?} view cannot have {layer_count} array layers"
        )));
    }
    let [w, h, _] = texture.level_extent(0);
    if matches!(
        dimension,
        TextureViewDimension::Cube | TextureViewDimension::CubeArray
    ) && w != h
    {
        return Err(TextureError::new(format!(
            "{what}: cube faces must be square, not {w}x{h}"
        )));
    }
    let format = texture.format();
    let multisampled = texture.sample_count() > 1;
    let class_error = |expected: &str| {
        Err(TextureError::new(format!(
            "{what}: expects {expected}, but the bound texture is {format:?} with {} sample(s)",
            texture.sample_count()
        )))
    };
    match slot.class {
        ImageClass::Sampled {
            kind,
            multisampled: ms,
        } => {
            let ok = match kind {
                ScalarKind::Float => {
                    matches!(sample_type(format), SampleType::Float | SampleType::Depth)
                }
                ScalarKind::Uint => sample_type(format) == SampleType::Uint,
                ScalarKind::Sint | ScalarKind::Bool | ScalarKind::Half => false,
            };
            if !ok || ms != multisampled {
                return class_error(&format!(
                    "a {}{kind:?} texture",
                    if ms { "multisampled " } else { "" }
                ));
            }
        }
        ImageClass::Depth { multisampled: ms } => {
            if sample_type(format) != SampleType::Depth || ms != multisampled {
                return class_error(if ms {
                    "a multisampled depth texture"
                } else {
                    "a depth texture"
                });
            }
        }
        ImageClass::Storage {
            format: storage, ..
        } => {
            let Some(expected_format) = storage_texture_format(storage) else {
                return Err(TextureError::new(format!(
                    "{what}: storage format {storage:?} is not supported"
                )));
            };
            if expected_format != format || multisampled {
                return class_error(&format!(
                    "a single-sampled {expected_format:?} storage texture"
                ));
            }
            if level_count != 1 {
                return Err(TextureError::new(format!(
                    "{what}: a storage texture view must have one mip level, not {level_count}"
                )));
            }
        }
    }
    Ok(ViewRef {
        texture,
        dimension,
        base_level: view.base_mip_level,
        level_count,
        base_layer: view.base_array_layer,
        layer_count,
    })
}

/// Lane `l` of an operand (0 past its end).
fn lane(values: &[u32], l: usize) -> u32 {
    values.get(l).copied().unwrap_or(0)
}

/// Lane `l` of a float operand.
fn lane_f32(values: &[u32], l: usize) -> f32 {
    f32::from_bits(lane(values, l))
}

/// Lane `l` of an integer operand, by its signedness.
pub(crate) fn lane_int(values: &[u32], l: usize, signed: bool) -> i64 {
    let v = lane(values, l);
    if signed {
        i64::from(v as i32)
    } else {
        i64::from(v)
    }
}

/// The lanes of a request: set bits of `mask` below `width`.
fn lanes(mask: u64, width: usize) -> impl Iterator<Item = usize> {
    (0..width.min(64)).filter(move |&l| mask >> l & 1 == 1)
}

/// Writes one lane's four components.
fn write_lane(out: &mut [&mut [u32]; 4], l: usize, value: [u32; 4]) {
    for (component, v) in out.iter_mut().zip(value) {
        if let Some(slot) = component.get_mut(l) {
            *slot = v;
        }
    }
}

impl<'a> TextureBindings<'a> {
    /// Binds `textures[i]` to `texture_slots[i]` and `samplers[i]` to
    /// `sampler_slots[i]` (a program's `textures` and `samplers`),
    /// validating each sampler and each binding against its slot.
    pub fn new(
        texture_slots: &[TextureSlot],
        sampler_slots: &[SamplerSlot],
        textures: &[BoundTexture<'a>],
        samplers: &[&'a Sampler],
    ) -> Result<Self, TextureError> {
        if let Some(slot) = texture_slots.get(textures.len()) {
            return Err(TextureError::new(format!(
                "{}: no texture is bound",
                describe(slot)
            )));
        }
        if let Some(slot) = sampler_slots.get(samplers.len()) {
            return Err(TextureError::new(format!(
                "{}: no sampler is bound",
                describe_sampler(slot)
            )));
        }
        if textures.len() > texture_slots.len() || samplers.len() > sampler_slots.len() {
            return Err(TextureError::new(format!(
                "{} textures and {} samplers are bound to a program with {} texture and {} sampler slots",
                textures.len(),
                samplers.len(),
                texture_slots.len(),
                sampler_slots.len()
            )));
        }
        let textures = texture_slots
            .iter()
            .zip(textures)
            .map(|(slot, bound)| {
                Ok(TextureBinding {
                    slot: slot.clone(),
                    view: bind_texture(slot, bound)?,
                })
            })
            .collect::<Result<Vec<_>, TextureError>>()?;
        let samplers = sampler_slots
            .iter()
            .zip(samplers)
            .map(|(slot, &sampler)| {
                let what = describe_sampler(slot);
                sampler
                    .validate()
                    .map_err(|e| TextureError::new(format!("{what}: {e}")))?;
                if slot.comparison != sampler.compare.is_some() {
                    let (expected, got) = if slot.comparison {
                        ("a comparison sampler", "a sampler without compare")
                    } else {
                        ("a filtering sampler", "a comparison sampler")
                    };
                    return Err(TextureError::new(format!(
                        "{what}: expects {expected}, but {got} is bound"
                    )));
                }
                Ok(SamplerBinding {
                    slot: slot.clone(),
                    sampler,
                })
            })
            .collect::<Result<Vec<_>, TextureError>>()?;
        Ok(TextureBindings { textures, samplers })
    }

    fn texture(&self, index: u32) -> Result<&TextureBinding<'a>, TextureError> {
        self.textures
            .get(index as usize)
            .ok_or_else(|| TextureError::new(format!("texture slot {index} is not bound")))
    }

    fn sampler(&self, index: u32) -> Result<&SamplerBinding<'a>, TextureError> {
        self.samplers
            .get(index as usize)
            .ok_or_else(|| TextureError::new(format!("sampler slot {index} is not bound")))
    }

    /// Checks that a sample request pairs its texture and sampler legally.
    fn check_sample(
        &self,
        t: &TextureBinding,
        s: &SamplerBinding,
        compare: bool,
        gather: bool,
    ) -> Result<(), TextureError> {
        let what = describe(&t.slot);
        match t.slot.class {
            ImageClass::Storage { .. } => {
                return Err(TextureError::new(format!(
                    "{what}: storage textures cannot be sampled"
                )))
            }
            ImageClass::Sampled {
                multisampled: true, ..
            }
            | ImageClass::Depth { multisampled: true } => {
                return Err(TextureError::new(format!(
                    "{what}: multisampled textures cannot be sampled"
                )))
            }
            // Integer textures are gathered, never filtered.
            ImageClass::Sampled { kind, .. } if kind != ScalarKind::Float && !gather => {
                return Err(TextureError::new(format!(
                    "{what}: {kind:?} textures cannot be sampled"
                )))
            }
            _ => {}
        }
        let is_depth = matches!(t.slot.class, ImageClass::Depth { .. });
        let comparison = s.sampler.compare.is_some();
        if comparison && !is_depth {
            return Err(TextureError::new(format!(
                "{what}: the comparison {} needs a depth texture",
                describe_sampler(&s.slot)
            )));
        }
        if compare != comparison {
            return Err(TextureError::new(format!(
                "{what}: a depth comparison needs a comparison sampler and only it, not {}",
                describe_sampler(&s.slot)
            )));
        }
        Ok(())
    }
}

impl TextureUnit for TextureBindings<'_> {
    fn sample(
        &self,
        req: &SampleRequest,
        mut out: [&mut [u32]; 4],
    ) -> Result<(), wgsim_vm::texture::TextureError> {
        let t = self.texture(req.texture)?;
        let s = self.sampler(req.sampler)?;
        self.check_sample(t, s, req.depth_ref.is_some(), req.gather.is_some())?;
        let width = out[0].len();
        for l in lanes(req.mask, width) {
            let coords = req.coords.map(|c| lane_f32(c, l));
            let lod = match req.lod {
                Lod::Level(level) => LodInput::Level(lane_f32(level, l)),
                Lod::Gradient { ddx, ddy, bias } => LodInput::Gradient {
                    ddx: ddx.map(|c| lane_f32(c, l)),
                    ddy: ddy.map(|c| lane_f32(c, l)),
                    bias: bias.map_or(0.0, |b| lane_f32(b, l)),
                },
            };
            let input = SampleInput {
                coords,
                array_index: req
                    .array_index
                    .map_or(0, |a| lane_int(a, l, req.array_index_signed)),
                lod,
                offset: req.offset,
                depth_ref: req.depth_ref.map(|r| lane_f32(r, l)),
                gather: req.gather,
            };
            let value = match req.gather {
                Some(_) => gather(&t.view, s.sampler, &input),
                None => sample(&t.view, s.sampler, &input).map(f32::to_bits),
            };
            write_lane(&mut out, l, value);
        }
        Ok(())
    }

    fn load(
        &self,
        req: &LoadRequest,
        mut out: [&mut [u32]; 4],
    ) -> Result<(), wgsim_vm::texture::TextureError> {
        let t = self.texture(req.texture)?;
        let what = describe(&t.slot);
        if let ImageClass::Storage { read: false, .. } = t.slot.class {
            return Err(TextureError::new(format!(
                "{what}: a write-only storage texture cannot be loaded"
            ))
            .into());
        }
        let view = &t.view;
        if view.is_cube() {
            return Err(
                TextureError::new(format!("{what}: cube textures cannot be loaded")).into(),
            );
        }
        let format = view.texture.format();
        let samples = view.texture.sample_count();
        let width = out[0].len();
        for l in lanes(req.mask, width) {
            let last = i64::from(view.level_count) - 1;
            let level = req
                .level
                .map_or(0, |v| lane_int(v, l, req.coords_signed).clamp(0, last))
                as u32;
            let size = view.level_size(level);
            let mut at = [0u32; 3];
            for a in 0..view.axes() {
                at[a] = lane_int(req.coords[a], l, req.coords_signed)
                    .clamp(0, i64::from(size[a]) - 1) as u32;
            }
            if view.dimension != TextureViewDimension::D3 {
                let layer = req
                    .array_index
                    .map_or(0, |v| lane_int(v, l, req.coords_signed));
                at[2] = view.base_layer + layer.clamp(0, i64::from(view.layer_count) - 1) as u32;
            }
            let sample = req
                .sample
                .map_or(0, |v| lane_int(v, l, req.coords_signed))
                .clamp(0, i64::from(samples) - 1);
            let bytes = view
                .texture
                .read_texel(view.base_level + level, at, sample as u32);
            write_lane(&mut out, l, decode_bits(format, &bytes));
        }
        Ok(())
    }

    fn store(&self, req: &StoreRequest) -> Result<(), wgsim_vm::texture::TextureError> {
        let t = self.texture(req.texture)?;
        if !matches!(t.slot.class, ImageClass::Storage { write: true, .. }) {
            return Err(TextureError::new(format!(
                "{}: is not a writable storage texture",
                describe(&t.slot)
            ))
            .into());
        }
        let view = &t.view;
        let format = view.texture.format();
        let size = view.level_size(0);
        let width = req.value[0].len();
        'lanes: for l in lanes(req.mask, width) {
            let mut at = [0u32; 3];
            for a in 0..view.axes() {
                let c = lane_int(req.coords[a], l, req.coords_signed);
                if !(0..i64::from(size[a])).contains(&c) {
                    continue 'lanes;
                }
                at[a] = c as u32;
            }
            if view.dimension != TextureViewDimension::D3 {
                let layer = req
                    .array_index
                    .map_or(0, |v| lane_int(v, l, req.coords_signed));
                if !(0..i64::from(view.layer_count)).contains(&layer) {
                    continue;
                }
                at[2] = view.base_layer + layer as u32;
            }
            let value = req.value.map(|c| lane(c, l));
            let mut bytes = [0u8; 16];
            encode_bits(format, value, &mut bytes);
            view.texture.write_texel(view.base_level, at, 0, &bytes);
        }
        Ok(())
    }

    /// The view's texture and its first level and layer, hashed: two
    /// bindings of the same view of one texture have the same identity.
    fn identity(&self, texture: u32) -> Option<usize> {
        use std::hash::{Hash, Hasher};
        let view = &self.texture(texture).ok()?.view;
        let mut h = std::collections::hash_map::DefaultHasher::new();
        (
            view.texture as *const Texture as usize,
            view.base_level,
            view.base_layer,
        )
            .hash(&mut h);
        Some(h.finish() as usize)
    }

    /// `Size` is the view's level size, `max(1, size >> level)` (the depth
    /// too for 3D; 1 for axes the view lacks, layers included); the counts
    /// are in component 0, the other components 0.
    fn query(
        &self,
        texture: u32,
        query: Query,
    ) -> Result<[u32; 3], wgsim_vm::texture::TextureError> {
        let view = &self.texture(texture)?.view;
        Ok(match query {
            Query::Size { level } => view.level_size(level),
            Query::NumLevels => [view.level_count, 0, 0],
            Query::NumLayers => [view.shader_layers(), 0, 0],
            Query::NumSamples => [view.texture.sample_count(), 0, 0],
        })
    }
}

#[cfg(test)]
mod tests {
    use super::super::memory::TextureDescriptor;
    use super::*;
    use wgpu_types::{AddressMode, CompareFunction, Extent3d, FilterMode, TextureDimension};

    fn slot(
        name: &str,
        type_name: &str,
        dim: ImageDim,
        arrayed: bool,
        class: ImageClass,
    ) -> TextureSlot {
        TextureSlot {
            binding: (0, 1),
            dim,
            arrayed,
            class,
            name: name.into(),
            type_name: type_name.into(),
        }
    }

    const FLOAT: ImageClass = ImageClass::Sampled {
        kind: ScalarKind::Float,
        multisampled: false,
    };

    fn albedo() -> TextureSlot {
        slot("albedo", "texture_2d<f32>", ImageDim::D2, false, FLOAT)
    }

    fn sampler_slot(comparison: bool) -> SamplerSlot {
        SamplerSlot {
            binding: (0, 2),
            comparison,
            name: "samp".into(),
        }
    }

    fn rgba32(w: u32, h: u32, layers: u32, texel: impl Fn(u32) -> [f32; 4]) -> Texture {
        let bytes: Vec<u8> = (0..w * h * layers)
            .flat_map(&texel)
            .flat_map(f32::to_le_bytes)
            .collect();
        let size = Extent3d {
            width: w,
            height: h,
            depth_or_array_layers: layers,
        };
        Texture::from_bytes(
            TextureFormat::Rgba32Float,
            size,
            TextureDimension::D2,
            &bytes,
        )
        .unwrap()
    }

    fn bind_error(slot: TextureSlot, texture: BoundTexture) -> String {
        match TextureBindings::new(&[slot], &[], &[texture], &[]) {
            Ok(_) => panic!("binding should fail"),
            Err(e) => e.0,
        }
    }

    #[test]
    fn binding_errors_name_the_variable_and_binding() {
        let t3 = Texture::new(TextureDescriptor {
            dimension: TextureDimension::D3,
            ..TextureDescriptor::d2(TextureFormat::Rgba8Unorm, 2, 2, 2)
        })
        .unwrap();
        let e = bind_error(albedo(), BoundTexture::whole(&t3));
        assert!(
            e.contains("`albedo: texture_2d<f32>` (@group(0) @binding(1))"),
            "{e}"
        );
        assert!(e.contains("D3"), "{e}");
        // A 2-layer texture is not a plain 2D view.
        let layered = rgba32(2, 2, 2, |_| [0.0; 4]);
        assert!(bind_error(albedo(), BoundTexture::whole(&layered)).contains("2 array layers"));
        // Sample type.
        let uint_slot = slot(
            "ids",
            "texture_2d<u32>",
            ImageDim::D2,
            false,
            ImageClass::Sampled {
                kind: ScalarKind::Uint,
                multisampled: false,
            },
        );
        let flat = rgba32(2, 2, 1, |_| [0.0; 4]);
        let e = bind_error(uint_slot, BoundTexture::whole(&flat));
        assert!(
            e.contains("`ids") && e.contains("Uint") && e.contains("Rgba32Float"),
            "{e}"
        );
        let depth_slot = slot(
            "shadow",
            "texture_depth_2d",
            ImageDim::D2,
            false,
            ImageClass::Depth {
                multisampled: false,
            },
        );
        assert!(bind_error(depth_slot, BoundTexture::whole(&flat)).contains("depth texture"));
        // Multisampling must match.
        let ms = Texture::new(TextureDescriptor {
            sample_count: 4,
            ..TextureDescriptor::d2(TextureFormat::Rgba8Unorm, 2, 2, 1)
        })
        .unwrap();
        assert!(bind_error(albedo(), BoundTexture::whole(&ms)).contains("4 sample(s)"));
        // Storage format must match.
        let storage = slot(
            "out_image",
            "texture_storage_2d<rgba8unorm, write>",
            ImageDim::D2,
            false,
            ImageClass::Storage {
                format: StorageFormat::Rgba8Unorm,
                read: false,
                write: true,
            },
        );
        assert!(bind_error(storage, BoundTexture::whole(&flat)).contains("Rgba8Unorm storage"));
        // Cubes need 6 square layers.
        let cube_slot = slot("sky", "texture_cube<f32>", ImageDim::Cube, false, FLOAT);
        let five = rgba32(2, 2, 5, |_| [0.0; 4]);
        assert!(
            bind_error(cube_slot.clone(), BoundTexture::whole(&five)).contains("5 array layers")
        );
        let wide = rgba32(4, 2, 6, |_| [0.0; 4]);
        assert!(bind_error(cube_slot, BoundTexture::whole(&wide)).contains("square"));
        // View ranges.
        let view = BoundTexture {
            texture: &flat,
            view: TextureView {
                base_mip_level: 1,
                ..TextureView::default()
            },
        };
        assert!(bind_error(albedo(), view).contains("mip levels 1..1"));
        // An explicit view dimension must match the declaration.
        let view = BoundTexture {
            texture: &layered,
            view: TextureView {
                dimension: Some(TextureViewDimension::D2Array),
                ..TextureView::default()
            },
        };
        assert!(bind_error(albedo(), view).contains("D2Array"));
        // Missing bindings.
        let e = TextureBindings::new(&[albedo()], &[], &[], &[])
            .err()
            .unwrap()
            .0;
        assert!(e.contains("albedo") && e.contains("no texture"), "{e}");
    }

    #[test]
    fn sampler_binding_errors() {
        let flat = rgba32(2, 2, 1, |_| [0.0; 4]);
        let bound = [BoundTexture::whole(&flat)];
        let plain = Sampler::default();
        let e = TextureBindings::new(&[albedo()], &[sampler_slot(true)], &bound, &[&plain])
            .err()
            .unwrap()
            .0;
        assert!(
            e.contains("`samp: sampler_comparison` (@group(0) @binding(2))")
                && e.contains("comparison"),
            "{e}"
        );
        let cmp = Sampler {
            compare: Some(CompareFunction::Less),
            ..Sampler::default()
        };
        assert!(
            TextureBindings::new(&[albedo()], &[sampler_slot(false)], &bound, &[&cmp]).is_err()
        );
        let bad = Sampler {
            max_anisotropy: 8,
            ..Sampler::default()
        };
        let e = TextureBindings::new(&[albedo()], &[sampler_slot(false)], &bound, &[&bad])
            .err()
            .unwrap()
            .0;
        assert!(e.contains("samp") && e.contains("max_anisotropy"), "{e}");
    }

    /// Lane-major operand columns of `W = 4` lanes.
    fn col(values: [f32; 4]) -> Vec<u32> {
        values.map(f32::to_bits).to_vec()
    }

    #[test]
    fn sample_fills_only_masked_lanes() {
        // 2x1: red, green.
        let t = rgba32(2, 1, 1, |i| {
            if i == 0 {
                [1.0, 0.0, 0.0, 1.0]
            } else {
                [0.0, 1.0, 0.0, 1.0]
            }
        });
        let s = Sampler::default();
        let b = TextureBindings::new(
            &[albedo()],
            &[sampler_slot(false)],
            &[BoundTexture::whole(&t)],
            &[&s],
        )
        .unwrap();
        let u = col([0.25, 0.75, 0.75, 0.25]);
        let v = col([0.5; 4]);
        let level = col([0.0; 4]);
        let req = SampleRequest {
            texture: 0,
            sampler: 0,
            mask: 0b1011,
            coords: [&u, &v, &[]],
            array_index: None,
            array_index_signed: false,
            depth_ref: None,
            lod: Lod::Level(&level),
            offset: [0; 3],
            gather: None,
        };
        let mut out = [[7u32; 4]; 4];
        let [r, g, bl, a] = &mut out;
        b.sample(&req, [r, g, bl, a]).unwrap();
        assert_eq!(out[0], [1.0f32.to_bits(), 0, 7, 1.0f32.to_bits()]);
        assert_eq!(out[1], [0, 1.0f32.to_bits(), 7, 0]);
        assert_eq!(out[3][2], 7);
    }

    #[test]
    fn comparison_sampling_through_the_unit() {
        let size = Extent3d {
            width: 1,
            height: 1,
            depth_or_array_layers: 1,
        };
        let depth = Texture::from_bytes(
            TextureFormat::Depth32Float,
            size,
            TextureDimension::D2,
            &0.5f32.to_le_bytes(),
        )
        .unwrap();
        let shadow = slot(
            "shadow",
            "texture_depth_2d",
            ImageDim::D2,
            false,
            ImageClass::Depth {
                multisampled: false,
            },
        );
        let s = Sampler {
            compare: Some(CompareFunction::LessEqual),
            mag_filter: FilterMode::Linear,
            min_filter: FilterMode::Linear,
            ..Sampler::default()
        };
        let b = TextureBindings::new(
            &[shadow],
            &[sampler_slot(true)],
            &[BoundTexture::whole(&depth)],
            &[&s],
        )
        .unwrap();
        let c = col([0.5; 4]);
        let refs = col([0.25, 0.5, 0.75, 1.0]);
        let zero = col([0.0; 4]);
        let mut req = SampleRequest {
            texture: 0,
            sampler: 0,
            mask: 0b1111,
            coords: [&c, &c, &[]],
            array_index: None,
            array_index_signed: false,
            depth_ref: Some(&refs),
            lod: Lod::Level(&zero),
            offset: [0; 3],
            gather: None,
        };
        let mut out = [[0u32; 4]; 4];
        let [r, g, bl, a] = &mut out;
        b.sample(&req, [r, g, bl, a]).unwrap();
        assert_eq!(out[0], [1.0, 1.0, 0.0, 0.0].map(f32::to_bits));
        // Without a reference, a comparison sampler is an error.
        req.depth_ref = None;
        let [r, g, bl, a] = &mut out;
        assert!(b
            .sample(&req, [r, g, bl, a])
            .unwrap_err()
            .0
            .contains("comparison"));
    }

    #[test]
    fn signed_array_indices_are_clamped() {
        let t = rgba32(1, 1, 3, |i| [i as f32, 0.0, 0.0, 1.0]);
        let arr = slot("layers", "texture_2d_array<f32>", ImageDim::D2, true, FLOAT);
        let s = Sampler::default();
        let b = TextureBindings::new(
            &[arr],
            &[sampler_slot(false)],
            &[BoundTexture::whole(&t)],
            &[&s],
        )
        .unwrap();
        let c = col([0.5; 4]);
        let layers = [-1i32, 1, 7, 2].map(|i| i as u32).to_vec();
        let req = SampleRequest {
            texture: 0,
            sampler: 0,
            mask: 0b1111,
            coords: [&c, &c, &[]],
            array_index: Some(&layers),
            array_index_signed: true,
            depth_ref: None,
            lod: Lod::Level(&c),
            offset: [0; 3],
            gather: None,
        };
        let mut out = [[0u32; 4]; 4];
        let [r, g, bl, a] = &mut out;
        b.sample(&req, [r, g, bl, a]).unwrap();
        assert_eq!(out[0], [0.0, 1.0, 2.0, 2.0].map(f32::to_bits));
    }

    #[test]
    fn comparison_sampler_with_a_colour_texture_is_an_error() {
        let t = rgba32(1, 1, 1, |_| [0.0; 4]);
        let s = Sampler {
            compare: Some(CompareFunction::Less),
            ..Sampler::default()
        };
        let b = TextureBindings::new(
            &[albedo()],
            &[sampler_slot(true)],
            &[BoundTexture::whole(&t)],
            &[&s],
        )
        .unwrap();
        let c = col([0.5; 4]);
        let req = SampleRequest {
            texture: 0,
            sampler: 0,
            mask: 1,
            coords: [&c, &c, &[]],
            array_index: None,
            array_index_signed: false,
            depth_ref: Some(&c),
            lod: Lod::Level(&c),
            offset: [0; 3],
            gather: None,
        };
        let mut out = [[0u32; 4]; 4];
        let [r, g, bl, a] = &mut out;
        let e = b.sample(&req, [r, g, bl, a]).unwrap_err().0;
        assert!(e.contains("albedo") && e.contains("depth texture"), "{e}");
    }

    fn storage_slot(read: bool) -> TextureSlot {
        slot(
            "img",
            "texture_storage_2d_array<rgba32float, read_write>",
            ImageDim::D2,
            true,
            ImageClass::Storage {
                format: StorageFormat::Rgba32Float,
                read,
                write: true,
            },
        )
    }

    #[test]
    fn storage_round_trip_and_robust_access() {
        let t = Texture::new(TextureDescriptor::d2(TextureFormat::Rgba32Float, 3, 2, 2)).unwrap();
        let b = TextureBindings::new(&[storage_slot(true)], &[], &[BoundTexture::whole(&t)], &[])
            .unwrap();
        let ints = |v: [i32; 4]| v.map(|i| i as u32).to_vec();
        let (x, y, layer) = (ints([0, 2, 3, -1]), ints([1, 0, 0, 0]), ints([1, 0, 0, 0]));
        let values: [Vec<u32>; 4] = [
            col([1.0, 2.0, 3.0, 4.0]),
            col([0.5; 4]),
            col([-1.0; 4]),
            col([8.0; 4]),
        ];
        let store = StoreRequest {
            texture: 0,
            mask: 0b1111,
            coords: [&x, &y, &[]],
            coords_signed: true,
            array_index: Some(&layer),
            value: [&values[0], &values[1], &values[2], &values[3]],
        };
        b.store(&store).unwrap();
        // Lanes 2 (x = 3) and 3 (x = -1) are out of range: dropped.
        let written: Vec<usize> = t
            .level_bytes(0)
            .chunks(16)
            .enumerate()
            .filter(|(_, c)| c.iter().any(|&b| b != 0))
            .map(|(i, _)| i)
            .collect();
        // Texel index = (layer * 2 + y) * 3 + x: lane 0 -> 9, lane 1 -> 2.
        assert_eq!(written, vec![2, 9]);
        // Loads clamp: (5, 7) in layer 4 reads (2, 1) of layer 1 (zero),
        // (-3, 1) of layer 1 reads (0, 1), i.e. lane 0's texel.
        let (lx, ly, ll) = (ints([0, 2, 5, -3]), ints([1, 0, 7, 1]), ints([1, 0, 4, 1]));
        let load = LoadRequest {
            texture: 0,
            mask: 0b1111,
            coords: [&lx, &ly, &[]],
            coords_signed: true,
            array_index: Some(&ll),
            level: None,
            sample: None,
        };
        let mut out = [[0u32; 4]; 4];
        let [r, g, bl, a] = &mut out;
        b.load(&load, [r, g, bl, a]).unwrap();
        assert_eq!(out[0], [1.0, 2.0, 0.0, 1.0].map(f32::to_bits));
        assert_eq!(out[3], [8.0, 8.0, 0.0, 8.0].map(f32::to_bits));
        // A write-only storage texture cannot be loaded.
        let w = TextureBindings::new(&[storage_slot(false)], &[], &[BoundTexture::whole(&t)], &[])
            .unwrap();
        let [r, g, bl, a] = &mut out;
        assert!(w
            .load(&load, [r, g, bl, a])
            .unwrap_err()
            .0
            .contains("write-only"));
    }

    #[test]
    fn loads_of_levels_integers_and_samples() {
        // r32uint 2x2 with two levels.
        let t = Texture::new(TextureDescriptor {
            mip_level_count: 2,
            ..TextureDescriptor::d2(TextureFormat::R32Uint, 2, 2, 1)
        })
        .unwrap();
        let put = |level, at: [u32; 3], v: u32| t.write_texel(level, at, 0, &v.to_le_bytes());
        put(0, [1, 0, 0], 11);
        put(1, [0, 0, 0], 99);
        let ids = slot(
            "ids",
            "texture_2d<u32>",
            ImageDim::D2,
            false,
            ImageClass::Sampled {
                kind: ScalarKind::Uint,
                multisampled: false,
            },
        );
        let b = TextureBindings::new(&[ids], &[], &[BoundTexture::whole(&t)], &[]).unwrap();
        let (x, y, level) = (vec![1u32, 1, 1, 0], vec![0u32; 4], vec![0u32, 1, 9, 0]);
        let req = LoadRequest {
            texture: 0,
            mask: 0b0111,
            coords: [&x, &y, &[]],
            coords_signed: false,
            array_index: None,
            level: Some(&level),
            sample: None,
        };
        let mut out = [[5u32; 4]; 4];
        let [r, g, bl, a] = &mut out;
        b.load(&req, [r, g, bl, a]).unwrap();
        // Level 9 clamps to 1; coordinates clamp to level 1's 1x1.
        assert_eq!(out[0], [11, 99, 99, 5]);
        assert_eq!(out[3], [1, 1, 1, 5]);

        // A multisampled texture: sample s of texel 0 holds s + 1.
        let ms = Texture::new(TextureDescriptor {
            sample_count: 4,
            ..TextureDescriptor::d2(TextureFormat::R32Float, 1, 1, 1)
        })
        .unwrap();
        for s in 0..4 {
            ms.write_texel(0, [0, 0, 0], s, &(s as f32 + 1.0).to_le_bytes());
        }
        let ms_slot = slot(
            "msaa",
            "texture_multisampled_2d<f32>",
            ImageDim::D2,
            false,
            ImageClass::Sampled {
                kind: ScalarKind::Float,
                multisampled: true,
            },
        );
        let b = TextureBindings::new(&[ms_slot], &[], &[BoundTexture::whole(&ms)], &[]).unwrap();
        let zero = vec![0u32; 4];
        let samples = vec![0u32, 3, 2, 7];
        let req = LoadRequest {
            texture: 0,
            mask: 0b1111,
            coords: [&zero, &zero, &[]],
            coords_signed: false,
            array_index: None,
            level: Some(&zero),
            sample: Some(&samples),
        };
        let [r, g, bl, a] = &mut out;
        b.load(&req, [r, g, bl, a]).unwrap();
        assert_eq!(out[0], [1.0, 4.0, 3.0, 4.0].map(f32::to_bits));
        assert_eq!(b.query(0, Query::NumSamples).unwrap()[0], 4);
    }

    proptest::proptest! {
        #[test]
        fn loads_return_the_clamped_texel(
            x in proptest::num::i32::ANY,
            y in -8i32..16,
            layer in -4i32..8,
            level in -2i32..6,
        ) {
            // 8x4, 3 layers, full mip chain (4 levels); texel value encodes
            // (level, layer, y, x).
            let t = Texture::new(TextureDescriptor {
                mip_level_count: 4,
                ..TextureDescriptor::d2(TextureFormat::R32Uint, 8, 4, 3)
            })
            .unwrap();
            for l in 0..4u32 {
                let [w, h, layers] = t.level_extent(l);
                for z in 0..layers {
                    for yy in 0..h {
                        for xx in 0..w {
                            let v = l * 1000 + z * 100 + yy * 10 + xx;
                            t.write_texel(l, [xx, yy, z], 0, &v.to_le_bytes());
                        }
                    }
                }
            }
            let ids = slot(
                "ids",
                "texture_2d_array<u32>",
                ImageDim::D2,
                true,
                ImageClass::Sampled { kind: ScalarKind::Uint, multisampled: false },
            );
            let b = TextureBindings::new(&[ids], &[], &[BoundTexture::whole(&t)], &[]).unwrap();
            let col = |v: i32| vec![v as u32];
            let (cx, cy, cl, cv) = (col(x), col(y), col(layer), col(level));
            let req = LoadRequest {
                texture: 0,
                mask: 1,
                coords: [&cx, &cy, &[]],
                coords_signed: true,
                array_index: Some(&cl),
                level: Some(&cv),
                sample: None,
            };
            let mut out = [[0u32; 1]; 4];
            let [r, g, bl, a] = &mut out;
            b.load(&req, [r, g, bl, a]).unwrap();
            let l = level.clamp(0, 3);
            let (w, h) = ((8 >> l).max(1), (4 >> l).max(1));
            let expected = l * 1000 + layer.clamp(0, 2) * 100 + y.clamp(0, h - 1) * 10 + x.clamp(0, w - 1);
            proptest::prop_assert_eq!(out[0][0], expected as u32);
            proptest::prop_assert_eq!([out[1][0], out[2][0], out[3][0]], [0, 0, 1]);
        }
    }

    #[test]
    fn bgra_storage_writes_swizzle() {
        let t = Texture::new(TextureDescriptor::d2(TextureFormat::Bgra8Unorm, 1, 1, 1)).unwrap();
        let out_slot = slot(
            "frame",
            "texture_storage_2d<bgra8unorm, write>",
            ImageDim::D2,
            false,
            ImageClass::Storage {
                format: StorageFormat::Bgra8Unorm,
                read: false,
                write: true,
            },
        );
        let b = TextureBindings::new(&[out_slot], &[], &[BoundTexture::whole(&t)], &[]).unwrap();
        let zero = vec![0u32];
        let (r, g, bl, a) = (col1(1.0), col1(0.2), col1(-3.0), col1(0.4));
        let req = StoreRequest {
            texture: 0,
            mask: 1,
            coords: [&zero, &zero, &[]],
            coords_signed: false,
            array_index: None,
            value: [&r, &g, &bl, &a],
        };
        b.store(&req).unwrap();
        // Bytes B, G, R, A; unorm clamped and rounded: 0.2 * 255 = 51.
        assert_eq!(t.level_bytes(0), vec![0, 51, 255, 102]);
        // A sampled (not storage) binding cannot be stored to.
        let sampled =
            TextureBindings::new(&[albedo()], &[], &[BoundTexture::whole(&t)], &[]).unwrap();
        assert!(sampled.store(&req).unwrap_err().0.contains("albedo"));
    }

    fn col1(v: f32) -> Vec<u32> {
        vec![v.to_bits()]
    }

    #[test]
    fn queries() {
        let mut t =
            Texture::new(TextureDescriptor::d2(TextureFormat::Rgba8Unorm, 8, 5, 3)).unwrap();
        t.generate_mips().unwrap();
        let arr = slot("layers", "texture_2d_array<f32>", ImageDim::D2, true, FLOAT);
        let b = TextureBindings::new(&[arr], &[], &[BoundTexture::whole(&t)], &[]).unwrap();
        assert_eq!(b.query(0, Query::Size { level: 0 }).unwrap(), [8, 5, 1]);
        assert_eq!(b.query(0, Query::Size { level: 1 }).unwrap(), [4, 2, 1]);
        assert_eq!(b.query(0, Query::Size { level: 2 }).unwrap(), [2, 1, 1]);
        assert_eq!(b.query(0, Query::Size { level: 3 }).unwrap(), [1, 1, 1]);
        assert_eq!(
            b.query(0, Query::Size { level: u32::MAX }).unwrap(),
            [1, 1, 1]
        );
        assert_eq!(b.query(0, Query::NumLevels).unwrap()[0], 4);
        assert_eq!(b.query(0, Query::NumLayers).unwrap()[0], 3);
        assert_eq!(b.query(0, Query::NumSamples).unwrap()[0], 1);
        // A view of levels 1.. and layers 1..3.
        let view = BoundTexture {
            texture: &t,
            view: TextureView {
                base_mip_level: 1,
                base_array_layer: 1,
                array_layer_count: Some(2),
                ..TextureView::default()
            },
        };
        let arr = slot("layers", "texture_2d_array<f32>", ImageDim::D2, true, FLOAT);
        let b = TextureBindings::new(&[arr], &[], &[view], &[]).unwrap();
        assert_eq!(b.query(0, Query::Size { level: 0 }).unwrap(), [4, 2, 1]);
        assert_eq!(b.query(0, Query::NumLevels).unwrap()[0], 3);
        assert_eq!(b.query(0, Query::NumLayers).unwrap()[0], 2);
        assert!(b.query(1, Query::NumLevels).is_err());
        // 3D sizes shrink the depth too; cubes count cubes.
        let t3 = Texture::new(TextureDescriptor {
            dimension: TextureDimension::D3,
            mip_level_count: 2,
            ..TextureDescriptor::d2(TextureFormat::R32Float, 4, 4, 4)
        })
        .unwrap();
        let vol = slot("vol", "texture_3d<f32>", ImageDim::D3, false, FLOAT);
        let b = TextureBindings::new(&[vol], &[], &[BoundTexture::whole(&t3)], &[]).unwrap();
        assert_eq!(b.query(0, Query::Size { level: 1 }).unwrap(), [2, 2, 2]);
        let cubes = Texture::new(TextureDescriptor::d2(TextureFormat::R32Float, 4, 4, 12)).unwrap();
        let cube = slot(
            "sky",
            "texture_cube_array<f32>",
            ImageDim::Cube,
            true,
            FLOAT,
        );
        let b = TextureBindings::new(&[cube], &[], &[BoundTexture::whole(&cubes)], &[]).unwrap();
        assert_eq!(b.query(0, Query::NumLayers).unwrap()[0], 2);
        assert_eq!(b.query(0, Query::Size { level: 0 }).unwrap(), [4, 4, 1]);
    }

    #[test]
    fn cube_sampling_through_the_unit() {
        // 9 texels: the centre texel's centre is the face's centre.
        let sky = Texture::sky_cube(9, [0.0, 1.0, 0.0]).unwrap();
        let cube = slot("sky", "texture_cube<f32>", ImageDim::Cube, false, FLOAT);
        let s = Sampler::linear(AddressMode::Repeat);
        let b = TextureBindings::new(
            &[cube],
            &[sampler_slot(false)],
            &[BoundTexture::whole(&sky)],
            &[&s],
        )
        .unwrap();
        // Straight up is the sun on +Y (radiance 50).
        let (x, y, z) = (col([0.0; 4]), col([1.0; 4]), col([0.0; 4]));
        let zero = col([0.0; 4]);
        let req = SampleRequest {
            texture: 0,
            sampler: 0,
            mask: 1,
            coords: [&x, &y, &z],
            array_index: None,
            array_index_signed: false,
            depth_ref: None,
            lod: Lod::Gradient {
                ddx: [&zero, &zero, &zero],
                ddy: [&zero, &zero, &zero],
                bias: None,
            },
            offset: [0; 3],
            gather: None,
        };
        let mut out = [[0u32; 4]; 4];
        let [r, g, bl, a] = &mut out;
        b.sample(&req, [r, g, bl, a]).unwrap();
        assert!(f32::from_bits(out[0][0]) > 40.0);
        // Loading a cube is an error.
        let load = LoadRequest {
            texture: 0,
            mask: 1,
            coords: [&zero, &zero, &zero],
            coords_signed: false,
            array_index: None,
            level: Some(&zero),
            sample: None,
        };
        let [r, g, bl, a] = &mut out;
        assert!(b.load(&load, [r, g, bl, a]).unwrap_err().0.contains("cube"));
    }
}
