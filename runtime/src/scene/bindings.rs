//! A pass's or draw's `bind` table resolved into resources ([`Resource`]:
//! whole buffers and ranges, textures through views, targets, samplers)
//! and checked against what its shaders declare, each mistake at its
//! line.

use super::file::{self, Spanned};
use super::place::Place;
use super::state::{Resource, Scene};
use crate::error::RuntimeError;
use std::collections::BTreeMap;
use wgsim_vm::bytecode::{MemoryKind, Program, IMMEDIATE_DATA};
use wgsim_vm::texture::ImageClass;

impl Scene {
    /// A `bind` table's resources by `(group, binding)`.
    pub(super) fn resolve_bindings(
        &self,
        place: &Place,
        bind: &BTreeMap<String, Spanned<file::BindDesc>>,
    ) -> Result<BTreeMap<(u32, u32), Resource>, RuntimeError> {
        let mut bindings = BTreeMap::new();
        for (key, value) in bind {
            let (g, b) = key
                .split_once(':')
                .and_then(|(g, b)| {
                    Some((g.trim().parse::<u32>().ok()?, b.trim().parse::<u32>().ok()?))
                })
                .ok_or_else(|| place.at(value, format!("binding `{key}` is not GROUP:BINDING")))?;
            let desc = value.get_ref();
            let name = &desc.name().to_string();
            let kind_error = |what: &str| {
                place.at(
                    value,
                    format!(
                        "`{name}` is no {what} of the scene (a {{ {what} = .. }} entry binds one)"
                    ),
                )
            };
            let res = if let file::BindDesc::Buffer(r) = desc {
                let b = self.buffers.get(name).ok_or_else(|| kind_error("buffer"))?;
                let len = b.len() as u64;
                let size = r.size.unwrap_or(len.saturating_sub(r.offset));
                // WebGPU's minUniformBufferOffsetAlignment and
                // minStorageBufferOffsetAlignment: 256.
                if r.offset.checked_add(size).is_none_or(|end| end > len)
                    || size == 0
                    || !r.offset.is_multiple_of(256)
                    || !size.is_multiple_of(4)
                {
                    return Err(place.at(
                        value,
                        format!(
                            "{size} bytes at offset {} of buffer `{name}` ({len} bytes): a non-empty range inside the buffer, the offset a multiple of 256 and the size of 4",
                            r.offset
                        ),
                    ));
                }
                Resource::Buffer {
                    name: name.clone(),
                    offset: r.offset,
                    size,
                }
            } else if let file::BindDesc::Texture(v) = desc {
                let t = self
                    .textures
                    .get(name)
                    .ok_or_else(|| kind_error("texture"))?;
                let levels = t.mip_level_count();
                let layers = t.array_layer_count();
                let mips = v.mips.unwrap_or(levels.saturating_sub(v.base_mip));
                let count = v.layers.unwrap_or(layers.saturating_sub(v.base_layer));
                if mips == 0
                    || v.base_mip + mips > levels
                    || count == 0
                    || v.base_layer + count > layers
                {
                    return Err(place.at(
                        value,
                        format!(
                            "the view's mip levels {}..{} and layers {}..{} must be inside texture `{name}` ({levels} levels, {layers} layers)",
                            v.base_mip,
                            v.base_mip + mips,
                            v.base_layer,
                            v.base_layer + count
                        ),
                    ));
                }
                Resource::Texture {
                    name: name.clone(),
                    view: crate::texture::TextureView {
                        dimension: v.dimension,
                        base_mip_level: v.base_mip,
                        mip_level_count: v.mips,
                        base_array_layer: v.base_layer,
                        array_layer_count: v.layers,
                    },
                }
            } else if let Some(b) = self.buffers.get(name) {
                Resource::Buffer {
                    name: name.clone(),
                    offset: 0,
                    size: b.len() as u64,
                }
            } else if self.textures.contains_key(name) {
                Resource::Texture {
                    name: name.clone(),
                    view: crate::texture::TextureView::default(),
                }
            } else if self.samplers.contains_key(name) {
                Resource::Sampler(name.clone())
            } else if self.targets.contains_key(name) {
                Resource::Target(name.clone())
            } else {
                return Err(place.at(
                    value,
                    format!("`{name}` is no buffer, texture, sampler or target of the scene"),
                ));
            };
            bindings.insert((g, b), res);
        }
        Ok(bindings)
    }

    /// Add the `immediates` range of a draw or compute pass to `bindings`,
    /// under [`IMMEDIATE_DATA`] (where the program's `var<immediate>`
    /// finds it).
    pub(super) fn bind_immediates(
        &self,
        place: &Place,
        immediates: Option<&Spanned<file::BufferRangeDesc>>,
        bindings: &mut BTreeMap<(u32, u32), Resource>,
    ) -> Result<(), RuntimeError> {
        let Some(at) = immediates else {
            return Ok(());
        };
        let r = at.get_ref();
        let Some(b) = self.buffers.get(&r.buffer) else {
            return Err(place.at(at, format!("immediates: no buffer named `{}`", r.buffer)));
        };
        let len = b.len() as u64;
        let size = r.size.unwrap_or(len.saturating_sub(r.offset));
        if r.offset.checked_add(size).is_none_or(|end| end > len)
            || !r.offset.is_multiple_of(4)
            || !size.is_multiple_of(4)
        {
            return Err(place.at(
                at,
                format!(
                    "immediates: {size} bytes at offset {} of buffer `{}` ({len} bytes): a range inside the buffer, offset and size multiples of 4",
                    r.offset, r.buffer
                ),
            ));
        }
        bindings.insert(
            IMMEDIATE_DATA,
            Resource::Buffer {
                name: r.buffer.clone(),
                offset: r.offset,
                size,
            },
        );
        Ok(())
    }

    /// Every binding `program` declares must be bound by `bindings`
    /// (`who`: "the draw", "the pass"), with a resource of the right kind.
    pub(super) fn check_bindings(
        &self,
        place: &Place,
        shader: &Spanned<String>,
        program: &Program,
        bindings: &BTreeMap<(u32, u32), Resource>,
        who: &str,
    ) -> Result<(), RuntimeError> {
        for slot in &program.memories {
            if slot.kind == MemoryKind::Immediate && !bindings.contains_key(&IMMEDIATE_DATA) {
                return Err(place.at(shader, format!(
                    "the shader needs var<immediate> `{}: {}`, but {who} sets no `immediates` (a buffer range)",
                    slot.name, slot.type_name
                )));
            }
            if let Some(key) = slot.binding {
                match bindings.get(&key) {
                    Some(Resource::Buffer { .. }) => {}
                    Some(other) => {
                        return Err(place.at(shader, format!(
                            "@group({}) @binding({}) `{}: {}` needs a buffer, but the scene binds {other:?}",
                            key.0, key.1, slot.name, slot.type_name
                        )))
                    }
                    None => {
                        return Err(place.at(shader, format!(
                            "the shader needs @group({}) @binding({}) `{}: {}`, but {who} binds nothing there (add it to `bind`)",
                            key.0, key.1, slot.name, slot.type_name
                        )))
                    }
                }
            }
        }
        for slot in &program.textures {
            let writes = matches!(slot.class, ImageClass::Storage { write: true, .. });
            match bindings.get(&slot.binding) {
                Some(Resource::Texture { .. }) => {}
                Some(Resource::Target(t)) if writes => {
                    return Err(place.at(shader, format!(
                        "@group({}) @binding({}) `{}: {}` is written, but `{t}` is a render target: bind a texture of the scene (`[textures.NAME]`)",
                        slot.binding.0, slot.binding.1, slot.name, slot.type_name
                    )))
                }
                Some(Resource::Target(_)) => {}
                _ => {
                    return Err(place.at(shader, format!(
                        "the shader needs texture @group({}) @binding({}) `{}: {}`, but {who} binds no texture or target there",
                        slot.binding.0, slot.binding.1, slot.name, slot.type_name
                    )))
                }
            }
        }
        for slot in &program.samplers {
            match bindings.get(&slot.binding) {
                Some(Resource::Sampler(_)) => {}
                _ => {
                    return Err(place.at(shader, format!(
                        "the shader needs sampler @group({}) @binding({}) `{}`, but {who} binds no sampler there",
                        slot.binding.0, slot.binding.1, slot.name
                    )))
                }
            }
        }
        Ok(())
    }
}
