//! Binding textures and samplers to a program's slots, and the texture
//! unit the VM calls.
//!
//! [`TextureBindings::new`] checks every binding against the slot the
//! shader declares, like WebGPU's bind group validation against a
//! pipeline's layout: view dimension and arrayness, sample type (float,
//! uint, depth), multisampling, storage format, comparison samplers, and
//! the view's level and layer ranges. Errors name the WGSL variable and
//! its `@group`/`@binding`.
//!
//! Out-of-range integer accesses follow WGSL's robust rules: `textureLoad`
//! clamps the coordinates, level, array layer and sample index into range
//! (returning the clamped texel), `textureStore` drops writes outside the
//! texture.

use super::filter::{sample, LodInput, SampleInput, ViewRef};
use super::format::{decode_bits, encode_bits, sample_type, SampleType};
use super::memory::Texture;
use super::sampler::Sampler;
use super::TextureError;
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
    pub dimension: Option<TextureViewDimension>,
    pub base_mip_level: u32,
    pub mip_level_count: Option<u32>,
    pub base_array_layer: u32,
    pub array_layer_count: Option<u32>,
}

/// A texture bound through a view.
#[derive(Clone, Copy, Debug)]
pub struct BoundTexture<'a> {
    pub texture: &'a Texture,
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
                ScalarKind::Sint | ScalarKind::Bool => false,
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
fn lane_int(values: &[u32], l: usize, signed: bool) -> i64 {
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
            ImageClass::Sampled { kind, .. } if kind != ScalarKind::Float => {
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
        self.check_sample(t, s, req.depth_ref.is_some())?;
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
            };
            let value = sample(&t.view, s.sampler, &input);
            write_lane(&mut out, l, value.map(f32::to_bits));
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
