//! Render pipelines, and running a recorded render pass on the runtime:
//! the pass's attachments become the runtime's attachment images (copied
//! from their textures, loaded or cleared), each draw runs
//! `wgsim_runtime::render::draw` with the state recorded for it, then the
//! store ops, resolves and the copies back into the textures.

use crate::error::Checked;
use crate::resource::{
    check_groups, check_layout, default_layout, set_bind_group, BufferShared, GroupShared,
    LayoutShared, PipelineLayout,
};
use crate::shader::compile_stage as compile;
use crate::shared::Shared;
use crate::texture::{Image, Storage, TextureView};
use std::sync::Arc;
use wgpu::custom::*;
use wgsim_runtime::render::attachment::{ColorAttachment, DepthStencilAttachment};
use wgsim_runtime::render::bind::BindGroups;
use wgsim_runtime::render::input_assembly::{VertexBufferBinding, VertexBufferLayout};
use wgsim_runtime::render::{DrawCall, Framebuffer, IndexBuffer, PassState, RenderOptions};
use wgsim_vm::bytecode::{Program, Stage};

/// A render pipeline: its compiled stages and fixed-function state.
#[derive(Debug)]
pub(crate) struct RenderShared {
    pub(crate) label: String,
    /// `None` when creation failed.
    pub(crate) stages: Option<(Arc<Program>, Option<Arc<Program>>)>,
    /// Per vertex buffer slot (`None` slots have no attributes).
    pub(crate) vertex_buffers: Vec<Option<VertexBufferLayout>>,
    pub(crate) primitive: wgpu::PrimitiveState,
    pub(crate) depth_stencil: Option<wgpu::DepthStencilState>,
    pub(crate) multisample: wgpu::MultisampleState,
    pub(crate) targets: Vec<Option<wgpu::ColorTargetState>>,
    pub(crate) groups: Vec<Arc<LayoutShared>>,
    /// The vertex and fragment stages' sources.
    pub(crate) sources: (
        Option<crate::shader::StageSource>,
        Option<crate::shader::StageSource>,
    ),
}

#[derive(Debug)]
pub struct RenderPipeline {
    pub(crate) shared: Arc<RenderShared>,
    device: Arc<Shared>,
}

impl RenderPipeline {
    pub(crate) fn new(
        device: &Arc<Shared>,
        desc: &wgpu::RenderPipelineDescriptor<'_>,
    ) -> RenderPipeline {
        let label = desc.label.unwrap_or_default().to_string();
        let built = RenderPipeline::build(device, desc);
        let (stages, groups) = match built {
            Ok((v, f, g)) => (Some((v, f)), g),
            Err(e) => {
                device.errors.validation(format!(
                    "create_render_pipeline{}: {e}",
                    if label.is_empty() {
                        String::new()
                    } else {
                        format!(" `{label}`")
                    }
                ));
                (None, Vec::new())
            }
        };
        let vertex_buffers = desc
            .vertex
            .buffers
            .iter()
            .map(|b| {
                b.as_ref().map(|b| VertexBufferLayout {
                    array_stride: b.array_stride,
                    step_mode: b.step_mode,
                    attributes: b.attributes.to_vec(),
                })
            })
            .collect();
        RenderPipeline {
            shared: Arc::new(RenderShared {
                label,
                stages,
                vertex_buffers,
                primitive: desc.primitive,
                depth_stencil: desc.depth_stencil.clone(),
                multisample: desc.multisample,
                targets: desc
                    .fragment
                    .as_ref()
                    .map(|f| f.targets.to_vec())
                    .unwrap_or_default(),
                groups,
                sources: (
                    crate::shader::stage_source(
                        desc.vertex.module,
                        &desc.vertex.compilation_options,
                    ),
                    desc.fragment.as_ref().and_then(|f| {
                        crate::shader::stage_source(f.module, &f.compilation_options)
                    }),
                ),
            }),
            device: device.clone(),
        }
    }

    #[allow(clippy::type_complexity)]
    fn build(
        device: &Shared,
        desc: &wgpu::RenderPipelineDescriptor<'_>,
    ) -> Checked<(Arc<Program>, Option<Arc<Program>>, Vec<Arc<LayoutShared>>)> {
        let v = &desc.vertex;
        let vertex = compile(
            v.module,
            v.entry_point,
            &v.compilation_options,
            Stage::Vertex,
        )?;
        let fragment = match &desc.fragment {
            Some(f) => Some(compile(
                f.module,
                f.entry_point,
                &f.compilation_options,
                Stage::Fragment,
            )?),
            None => None,
        };
        // Dual-source blend factors need their feature (WebGPU).
        let targets = desc.fragment.as_ref().map_or(&[][..], |f| f.targets);
        let dual = targets.iter().flatten().filter_map(|t| t.blend).any(|b| {
            [b.color, b.alpha].iter().any(|c| {
                c.src_factor.ref_second_blend_source() || c.dst_factor.ref_second_blend_source()
            })
        });
        if dual
            && !device
                .features
                .contains(wgpu::Features::DUAL_SOURCE_BLENDING)
        {
            return Err("a blend factor reads the second source colour (src1), which needs the DUAL_SOURCE_BLENDING feature".into());
        }
        wgsim_runtime::render::check_output_types(fragment.as_ref(), targets)
            .map_err(|e| e.to_string())?;
        let limits = &device.limits;
        if v.buffers.len() > limits.max_vertex_buffers as usize {
            return Err(format!(
                "{} vertex buffers, beyond maxVertexBuffers of {}",
                v.buffers.len(),
                limits.max_vertex_buffers
            ));
        }
        if let Some(f) = &desc.fragment {
            if f.targets.len() > limits.max_color_attachments as usize {
                return Err(format!(
                    "{} colour targets, beyond maxColorAttachments of {}",
                    f.targets.len(),
                    limits.max_color_attachments
                ));
            }
        }
        if ![1, 4].contains(&desc.multisample.count) {
            return Err(format!("sample count {} (1 or 4)", desc.multisample.count));
        }
        if desc.multiview_mask.is_some() {
            return Err("multiview is not supported".into());
        }
        let mut stages = vec![(&vertex, wgpu::ShaderStages::VERTEX)];
        if let Some(f) = &fragment {
            stages.push((f, wgpu::ShaderStages::FRAGMENT));
        }
        let groups = match desc.layout {
            None => default_layout(&stages),
            Some(l) => {
                let l = l
                    .as_custom::<PipelineLayout>()
                    .ok_or("a pipeline layout of another backend")?;
                if !l.valid {
                    return Err("its pipeline layout is invalid".into());
                }
                for (p, s) in &stages {
                    check_layout(p, *s, &l.groups)?;
                }
                l.groups.clone()
            }
        };
        Ok((Arc::new(vertex), fragment.map(Arc::new), groups))
    }
}

impl RenderPipelineInterface for RenderPipeline {
    fn get_bind_group_layout(&self, index: u32) -> DispatchBindGroupLayout {
        let what = format!("render pipeline `{}`", self.shared.label);
        let valid = self.shared.stages.is_some();
        crate::resource::layout_at(&self.device, &what, valid, &self.shared.groups, index)
    }
}

/// What a draw draws.
#[derive(Debug, Clone)]
pub(crate) enum DrawKind {
    Direct {
        vertices: std::ops::Range<u32>,
        instances: std::ops::Range<u32>,
    },
    Indexed {
        indices: std::ops::Range<u32>,
        base_vertex: i32,
        instances: std::ops::Range<u32>,
    },
    /// The counts in a buffer (checked to hold them).
    Indirect {
        buffer: Arc<BufferShared>,
        offset: u64,
        indexed: bool,
    },
}

/// A bound vertex or index buffer range.
#[derive(Debug, Clone)]
pub(crate) struct BufferRange {
    pub(crate) buffer: Arc<BufferShared>,
    pub(crate) offset: u64,
    pub(crate) size: u64,
}

/// One draw with the state it runs with.
#[derive(Debug, Clone)]
pub(crate) struct Draw {
    pub(crate) pipeline: Arc<RenderShared>,
    pub(crate) groups: Vec<Option<(Arc<GroupShared>, Vec<u32>)>>,
    pub(crate) vertex_buffers: Vec<Option<BufferRange>>,
    pub(crate) index: Option<(BufferRange, wgpu::IndexFormat)>,
    pub(crate) state: PassState,
    /// The immediate data it runs with (`set_immediates`).
    pub(crate) immediates: Vec<u8>,
    /// The occlusion query it counts passing samples into.
    pub(crate) occlusion: Option<(Arc<QuerySetShared>, u32)>,
    pub(crate) kind: DrawKind,
}

#[derive(Debug, Clone)]
pub(crate) struct ColorTarget {
    pub(crate) view: TextureView,
    pub(crate) resolve: Option<TextureView>,
    pub(crate) ops: wgpu::Operations<wgpu::Color>,
}

#[derive(Debug, Clone)]
pub(crate) struct DepthTarget {
    pub(crate) view: TextureView,
    pub(crate) depth_ops: Option<wgpu::Operations<f32>>,
    pub(crate) stencil_ops: Option<wgpu::Operations<u32>>,
}

/// A recorded render pass.
#[derive(Debug, Clone)]
pub(crate) struct RenderPassCommands {
    pub(crate) colors: Vec<Option<ColorTarget>>,
    pub(crate) depth: Option<DepthTarget>,
    pub(crate) draws: Vec<Draw>,
    /// Occlusion queries begun in the pass (zeroed when it runs).
    pub(crate) queries: Vec<(Arc<QuerySetShared>, u32)>,
}

impl RenderPassCommands {
    /// The buffers it uses (which must be unmapped when it runs).
    pub(crate) fn buffers(&self) -> Vec<&Arc<BufferShared>> {
        let mut v = Vec::new();
        for d in &self.draws {
            v.extend(
                d.groups
                    .iter()
                    .flatten()
                    .flat_map(|(g, _)| g.buffers.values().map(|b| &b.buffer)),
            );
            v.extend(d.vertex_buffers.iter().flatten().map(|b| &b.buffer));
            v.extend(d.index.iter().map(|(b, _)| &b.buffer));
            if let DrawKind::Indirect { buffer, .. } = &d.kind {
                v.push(buffer);
            }
        }
        v
    }
}

/// The textures (as views) and samplers `groups` bind to `program`'s
/// slots, in slot order.
pub(crate) type BoundTextures<'g> = (
    Vec<wgsim_runtime::texture::BoundTexture<'g>>,
    Vec<&'g wgsim_runtime::texture::Sampler>,
);

pub(crate) fn bound_textures<'g>(
    program: &Program,
    groups: &'g [Option<(Arc<GroupShared>, Vec<u32>)>],
) -> Result<BoundTextures<'g>, String> {
    let group = |g: u32| {
        groups
            .get(g as usize)
            .and_then(|x| x.as_ref())
            .map(|(g, _)| g)
    };
    let mut textures = Vec::new();
    for slot in &program.textures {
        let (g, b) = slot.binding;
        let view = group(g)
            .and_then(|grp| grp.textures.get(&b))
            .ok_or_else(|| {
                format!(
                    "@group({g}) @binding({b}) (`{}`) has no texture bound",
                    slot.name
                )
            })?;
        let texels = view
            .texture
            .texels()
            .ok_or_else(|| format!("{} cannot be sampled", view.texture.name()))?;
        textures.push(wgsim_runtime::texture::BoundTexture {
            texture: texels,
            view: view.runtime_view(),
        });
    }
    let mut samplers = Vec::new();
    for slot in &program.samplers {
        let (g, b) = slot.binding;
        let s = group(g)
            .and_then(|grp| grp.samplers.get(&b))
            .ok_or_else(|| {
                format!(
                    "@group({g}) @binding({b}) (`{}`) has no sampler bound",
                    slot.name
                )
            })?;
        samplers.push(s);
    }
    Ok((textures, samplers))
}

/// The texture unit over `bound` for `program` (`None`: it binds none).
pub(crate) fn texture_unit<'g>(
    program: &Program,
    bound: &BoundTextures<'g>,
) -> Result<Option<wgsim_runtime::texture::TextureBindings<'g>>, String> {
    if program.textures.is_empty() && program.samplers.is_empty() {
        return Ok(None);
    }
    wgsim_runtime::texture::TextureBindings::new(
        &program.textures,
        &program.samplers,
        &bound.0,
        &bound.1,
    )
    .map(Some)
    .map_err(|e| e.0)
}

/// The runtime's bind groups: each buffer binding's range, with its
/// dynamic offset.
pub(crate) fn runtime_groups(
    groups: &[Option<(Arc<GroupShared>, Vec<u32>)>],
) -> Result<BindGroups, String> {
    let mut out = BindGroups::new();
    for (g, entry) in groups.iter().enumerate() {
        let Some((group, offsets)) = entry else {
            continue;
        };
        for b in group.buffers.keys() {
            let Some(bound) = group.bound_buffer(*b, offsets) else {
                continue;
            };
            out.bind_range(
                g as u32,
                *b,
                bound.buffer.gpu.clone(),
                bound.offset as usize,
                bound.size as usize,
            )
            .map_err(|e| e.to_string())?;
        }
    }
    Ok(out)
}

/// An attachment taken out of its texture for the pass.
enum Taken<A> {
    /// Copied from a runtime texture's subresource: copied back after.
    Copied(A),
    /// One of the texture's own images: put back after.
    Own(A),
}

impl<A> Taken<A> {
    fn get(&mut self) -> &mut A {
        match self {
            Taken::Copied(a) | Taken::Own(a) => a,
        }
    }
}

fn image_index(view: &TextureView) -> usize {
    (view.base_mip_level * view.texture.layers() + view.base_array_layer) as usize
}

/// The texels of a view's subresource (level and layer; every sample of
/// a multisampled texture, whose one level and layer it is).
fn subresource_bytes(view: &TextureView) -> Checked<Vec<u8>> {
    let t = &view.texture;
    if let (Some(texels), true) = (t.texels(), t.sample_count > 1) {
        return Ok(texels.read_bytes(0, 0..texels.level_byte_len(0)));
    }
    let [w, h, _] = t.level_extent(view.base_mip_level);
    t.read_region(
        view.base_mip_level,
        wgpu::Origin3d {
            x: 0,
            y: 0,
            z: view.base_array_layer,
        },
        wgpu::Extent3d {
            width: w,
            height: h,
            depth_or_array_layers: 1,
        },
    )
}

fn set_subresource_bytes(view: &TextureView, bytes: &[u8]) -> Checked<()> {
    let t = &view.texture;
    if let (Some(texels), true) = (t.texels(), t.sample_count > 1) {
        return texels.write_bytes(0, 0, bytes).map_err(|e| e.0);
    }
    let [w, h, _] = t.level_extent(view.base_mip_level);
    t.write_region(
        view.base_mip_level,
        wgpu::Origin3d {
            x: 0,
            y: 0,
            z: view.base_array_layer,
        },
        wgpu::Extent3d {
            width: w,
            height: h,
            depth_or_array_layers: 1,
        },
        bytes,
    )
}

fn take_color(view: &TextureView) -> Checked<Taken<ColorAttachment>> {
    let t = &view.texture;
    let [w, h, _] = t.level_extent(view.base_mip_level);
    match &t.storage {
        Some(Storage::Texels(_)) => {
            let bytes = subresource_bytes(view)?;
            ColorAttachment::from_bytes(view.format, w, h, t.sample_count, bytes)
                .map(Taken::Copied)
                .map_err(|e| e.to_string())
        }
        Some(Storage::Images(images)) => {
            let mut images = images.lock().unwrap_or_else(|e| e.into_inner());
            let placeholder =
                ColorAttachment::new(view.format, 1, 1, 1).map_err(|e| e.to_string())?;
            match images.get_mut(image_index(view)) {
                Some(Image::Color(c)) => Ok(Taken::Own(std::mem::replace(c, placeholder))),
                _ => Err(format!("{} is not a colour attachment", t.name())),
            }
        }
        None => Err(format!("{} is invalid", t.name())),
    }
}

fn put_color(view: &TextureView, taken: Taken<ColorAttachment>) -> Checked<()> {
    let t = &view.texture;
    match taken {
        Taken::Copied(c) => set_subresource_bytes(view, c.bytes()),
        Taken::Own(c) => {
            if let Some(mut images) = t.images() {
                if let Some(slot) = images.get_mut(image_index(view)) {
                    *slot = Image::Color(c);
                }
            }
            Ok(())
        }
    }
}

/// Depth values of a depth texture's subresource bytes.
pub(crate) fn depth_from_bytes(format: wgpu::TextureFormat, bytes: &[u8]) -> Vec<f32> {
    match format {
        wgpu::TextureFormat::Depth16Unorm => bytes
            .chunks_exact(2)
            .map(|c| f32::from(u16::from_le_bytes([c[0], c[1]])) / 65535.0)
            .collect(),
        _ => bytes
            .chunks_exact(4)
            .map(|c| f32::from_le_bytes([c[0], c[1], c[2], c[3]]))
            .collect(),
    }
}

fn depth_to_bytes(format: wgpu::TextureFormat, depth: &[f32]) -> Vec<u8> {
    match format {
        wgpu::TextureFormat::Depth16Unorm => depth
            .iter()
            .flat_map(|d| ((d.clamp(0.0, 1.0) * 65535.0).round() as u16).to_le_bytes())
            .collect(),
        _ => depth.iter().flat_map(|d| d.to_le_bytes()).collect(),
    }
}

fn take_depth(view: &TextureView) -> Checked<Taken<DepthStencilAttachment>> {
    let t = &view.texture;
    let [w, h, _] = t.level_extent(view.base_mip_level);
    match &t.storage {
        Some(Storage::Texels(_)) => {
            let bytes = subresource_bytes(view)?;
            let mut att = DepthStencilAttachment::new(t.format, w, h, t.sample_count)
                .map_err(|e| e.to_string())?;
            att.depth_mut()
                .copy_from_slice(&depth_from_bytes(t.format, &bytes));
            Ok(Taken::Copied(att))
        }
        Some(Storage::Images(images)) => {
            let mut images = images.lock().unwrap_or_else(|e| e.into_inner());
            let placeholder =
                DepthStencilAttachment::new(t.format, 1, 1, 1).map_err(|e| e.to_string())?;
            match images.get_mut(image_index(view)) {
                Some(Image::Depth(d)) => Ok(Taken::Own(std::mem::replace(d, placeholder))),
                _ => Err(format!("{} is not a depth/stencil attachment", t.name())),
            }
        }
        None => Err(format!("{} is invalid", t.name())),
    }
}

fn put_depth(view: &TextureView, taken: Taken<DepthStencilAttachment>) -> Checked<()> {
    let t = &view.texture;
    match taken {
        Taken::Copied(d) => set_subresource_bytes(view, &depth_to_bytes(t.format, d.depth())),
        Taken::Own(d) => {
            if let Some(mut images) = t.images() {
                if let Some(slot) = images.get_mut(image_index(view)) {
                    *slot = Image::Depth(d);
                }
            }
            Ok(())
        }
    }
}

/// The counts of an indirect draw, read when it runs; `None` when WebGPU
/// makes it a no-op: a first instance other than 0 without the
/// `INDIRECT_FIRST_INSTANCE` feature.
fn indirect_counts(
    buffer: &BufferShared,
    offset: u64,
    indexed: bool,
    first_instance: bool,
) -> Option<DrawKind> {
    let n = if indexed { 5 } else { 4 };
    let bytes = buffer.read(offset..offset + 4 * n);
    let w = |k: usize| {
        u32::from_le_bytes([
            bytes[4 * k],
            bytes[4 * k + 1],
            bytes[4 * k + 2],
            bytes[4 * k + 3],
        ])
    };
    let first = if indexed { w(4) } else { w(3) };
    if first != 0 && !first_instance {
        return None;
    }
    Some(if indexed {
        DrawKind::Indexed {
            indices: w(2)..w(2).saturating_add(w(0)),
            base_vertex: w(3) as i32,
            instances: first..first.saturating_add(w(1)),
        }
    } else {
        DrawKind::Direct {
            vertices: w(2)..w(2).saturating_add(w(0)),
            instances: first..first.saturating_add(w(1)),
        }
    })
}

/// Run a render pass: load, draw, store, resolve, put back.
pub(crate) fn execute(device: &Shared, pass: &RenderPassCommands) -> Result<(), String> {
    let mut colors: Vec<Option<Taken<ColorAttachment>>> = Vec::new();
    for c in &pass.colors {
        colors.push(match c {
            Some(c) => {
                let mut att = take_color(&c.view)?;
                att.get().load(c.ops.load);
                Some(att)
            }
            None => None,
        });
    }
    let mut depth = match &pass.depth {
        Some(d) => {
            let mut att = take_depth(&d.view)?;
            att.get()
                .load(d.depth_ops.map(|o| o.load), d.stencil_ops.map(|o| o.load))
                .map_err(|e| e.to_string())?;
            Some(att)
        }
        None => None,
    };
    for (set, q) in &pass.queries {
        if let Some(r) = set
            .results
            .lock()
            .unwrap_or_else(|e| e.into_inner())
            .get_mut(*q as usize)
        {
            *r = 0;
        }
    }
    let mut result = Ok(());
    for (k, draw) in pass.draws.iter().enumerate() {
        let fb = Framebuffer {
            colors: colors
                .iter_mut()
                .map(|c| c.as_mut().map(Taken::get))
                .collect(),
            depth_stencil: depth.as_mut().map(Taken::get),
        };
        match run_draw(device, draw, fb) {
            Ok(samples) => {
                if let Some((set, q)) = &draw.occlusion {
                    if let Some(r) = set
                        .results
                        .lock()
                        .unwrap_or_else(|e| e.into_inner())
                        .get_mut(*q as usize)
                    {
                        *r += samples;
                    }
                }
            }
            Err(e) => {
                result = Err(format!(
                    "draw {k} with render pipeline `{}`: {e}",
                    draw.pipeline.label
                ));
                break;
            }
        }
    }
    // Store, resolve and put back, whatever happened.
    for (c, att) in pass.colors.iter().zip(colors) {
        let (Some(c), Some(mut att)) = (c, att) else {
            continue;
        };
        if let Some(r) = &c.resolve {
            let resolved = att.get().resolve().map_err(|e| e.to_string())?;
            let mut target = take_color(r)?;
            *target.get() = resolved;
            put_color(r, target)?;
        }
        att.get().store(c.ops.store);
        put_color(&c.view, att)?;
    }
    if let (Some(d), Some(mut att)) = (&pass.depth, depth) {
        att.get()
            .store(d.depth_ops.map(|o| o.store), d.stencil_ops.map(|o| o.store));
        put_depth(&d.view, att)?;
    }
    result
}

/// Run one draw: the samples that passed the depth and stencil tests.
fn run_draw(device: &Shared, draw: &Draw, mut fb: Framebuffer) -> Result<u64, String> {
    let p = &draw.pipeline;
    let Some((vertex, fragment)) = &p.stages else {
        return Ok(0);
    };
    let kind = match &draw.kind {
        DrawKind::Indirect {
            buffer,
            offset,
            indexed,
        } => {
            let first_instance = device
                .features
                .contains(wgpu::Features::INDIRECT_FIRST_INSTANCE);
            match indirect_counts(buffer, *offset, *indexed, first_instance) {
                Some(k) => k,
                None => return Ok(0),
            }
        }
        k => k.clone(),
    };
    let (vertices, instances, base_vertex) = match &kind {
        DrawKind::Direct {
            vertices,
            instances,
        } => (vertices.clone(), instances.clone(), 0),
        DrawKind::Indexed {
            indices,
            base_vertex,
            instances,
        } => (indices.clone(), instances.clone(), *base_vertex),
        // Resolved into counts above.
        DrawKind::Indirect { .. } => return Ok(0),
    };
    if vertices.is_empty() || instances.is_empty() {
        return Ok(0);
    }
    let mut groups = runtime_groups(&draw.groups)?;
    if !draw.immediates.is_empty() {
        groups.set_immediates(&draw.immediates);
    }
    let vertex_bound = bound_textures(vertex, &draw.groups)?;
    let vertex_unit = texture_unit(vertex, &vertex_bound)?;
    let fragment_bound = match fragment {
        Some(f) => Some(bound_textures(f, &draw.groups)?),
        None => None,
    };
    let fragment_unit = match (fragment, &fragment_bound) {
        (Some(f), Some(b)) => texture_unit(f, b)?,
        _ => None,
    };
    let none = wgsim_vm::texture::NoTextures;
    // Vertex buffers: each bound range's bytes.
    let data: Vec<Vec<u8>> = p
        .vertex_buffers
        .iter()
        .enumerate()
        .map(
            |(slot, _)| match draw.vertex_buffers.get(slot).and_then(|b| b.as_ref()) {
                Some(b) => b.buffer.read(b.offset..b.offset + b.size),
                None => Vec::new(),
            },
        )
        .collect();
    let bindings: Vec<VertexBufferBinding> = data
        .iter()
        .map(|d| VertexBufferBinding { data: d, offset: 0 })
        .collect();
    let index_data = draw
        .index
        .as_ref()
        .map(|(b, _)| b.buffer.read(b.offset..b.offset + b.size));
    let index_buffer = match (&kind, &draw.index, &index_data) {
        (DrawKind::Indexed { .. }, Some((_, format)), Some(data)) => Some(IndexBuffer {
            format: *format,
            data,
            offset: 0,
            base_vertex,
        }),
        (DrawKind::Indexed { .. }, _, _) => {
            return Err("an indexed draw without an index buffer".into())
        }
        _ => None,
    };
    let pipeline = wgsim_runtime::render::RenderPipeline {
        vertex,
        fragment: fragment.as_deref(),
        vertex_buffers: p
            .vertex_buffers
            .iter()
            .map(|l| {
                l.clone().unwrap_or(VertexBufferLayout {
                    array_stride: 0,
                    step_mode: wgpu::VertexStepMode::Vertex,
                    attributes: Vec::new(),
                })
            })
            .collect(),
        primitive: p.primitive,
        depth_stencil: p.depth_stencil.clone(),
        multisample: p.multisample,
        targets: p.targets.clone(),
    };
    let call = DrawCall {
        vertices,
        instances,
        index_buffer,
        vertex_buffers: &bindings,
        bind_groups: &groups,
        vertex_textures: vertex_unit
            .as_ref()
            .map_or(&none as &dyn wgsim_vm::texture::TextureUnit, |u| u),
        fragment_textures: fragment_unit
            .as_ref()
            .map_or(&none as &dyn wgsim_vm::texture::TextureUnit, |u| u),
    };
    let options = RenderOptions {
        warp_size: device.options.warp_size,
        parallel: device.options.threads > 1,
        math: device.options.math,
        ..RenderOptions::default()
    };
    wgsim_runtime::render::draw(&pipeline, &call, &draw.state, &mut fb, &options)
        .map(|report| report.samples_written)
        .map_err(|e| e.to_string())
}

/// What a pass's attachments are, for checking pipelines against them.
#[derive(Debug, Clone, Default)]
pub(crate) struct Targets {
    pub(crate) formats: Vec<Option<wgpu::TextureFormat>>,
    pub(crate) depth: Option<wgpu::TextureFormat>,
    pub(crate) samples: u32,
    pub(crate) size: [u32; 2],
    /// The attachments' subresources: texture, level, layer.
    pub(crate) subresources: Vec<(usize, u32, u32)>,
}

/// An attachment's view, checked; for a 3D texture, the view of its
/// `depth_slice` (as its layer).
fn attachment_view(
    what: &str,
    view: &wgpu::TextureView,
    depth_slice: Option<u32>,
) -> Checked<TextureView> {
    let view = view
        .as_custom::<TextureView>()
        .ok_or_else(|| format!("{what}: a texture view of another backend"))?;
    if !view.valid {
        return Err(format!("{what}: the texture view is invalid"));
    }
    let t = &view.texture;
    t.check_usable(what)?;
    if !t.usage.contains(wgpu::TextureUsages::RENDER_ATTACHMENT) {
        return Err(format!(
            "{what}: {} lacks the usage RENDER_ATTACHMENT",
            t.name()
        ));
    }
    if view.mip_level_count != 1 || view.array_layer_count != 1 {
        return Err(format!(
            "{what}: an attachment view sees one mip level and one layer"
        ));
    }
    match (t.dimension, depth_slice) {
        (wgpu::TextureDimension::D2, None) => {}
        (wgpu::TextureDimension::D3, Some(slice)) => {
            let depth = t.level_extent(view.base_mip_level)[2];
            if slice >= depth {
                return Err(format!(
                    "{what}: depth slice {slice} of a level with {depth} slices"
                ));
            }
            if t.texels().is_none() {
                return Err(format!(
                    "{what}: 3D {:?} attachments are not supported",
                    t.format
                ));
            }
            let mut v = view.clone();
            v.base_array_layer = slice;
            return Ok(v);
        }
        (wgpu::TextureDimension::D3, None) => {
            return Err(format!("{what}: a 3D attachment needs a depth_slice"));
        }
        (_, Some(_)) => {
            return Err(format!("{what}: depth_slice is for 3D attachments"));
        }
        (d, None) => {
            return Err(format!("{what}: {} is {d:?}, not 2D or 3D", t.name()));
        }
    }
    Ok(view.clone())
}

/// WebGPU's `beginRenderPass` checks: renderable attachments of one size
/// and sample count, resolve targets that fit.
#[allow(clippy::type_complexity)]
pub(crate) fn check_attachments(
    desc: &wgpu::RenderPassDescriptor<'_>,
    max_colors: u32,
) -> Checked<(Vec<Option<ColorTarget>>, Option<DepthTarget>, Targets)> {
    if desc.color_attachments.len() > max_colors as usize {
        return Err(format!(
            "{} colour attachments, beyond maxColorAttachments of {max_colors}",
            desc.color_attachments.len()
        ));
    }
    let mut targets = Targets::default();
    let mut extents = Vec::new();
    let mut colors = Vec::new();
    for (i, c) in desc.color_attachments.iter().enumerate() {
        let Some(c) = c else {
            colors.push(None);
            targets.formats.push(None);
            continue;
        };
        let what = format!("colour attachment {i}");
        let view = attachment_view(&what, c.view, c.depth_slice)?;
        if view.format.is_depth_stencil_format() {
            return Err(format!("{what}: {:?} is a depth format", view.format));
        }
        let [w, h, _] = view.texture.level_extent(view.base_mip_level);
        extents.push((w, h, view.texture.sample_count));
        let resolve = match c.resolve_target {
            Some(r) => {
                let r = attachment_view(&format!("{what}'s resolve target"), r, None)?;
                if view.texture.sample_count == 1 || r.texture.sample_count != 1 {
                    return Err(format!("{what}: a resolve target resolves a multisampled attachment into a single-sampled one"));
                }
                if r.format != view.format
                    || r.texture.level_extent(r.base_mip_level)[..2] != [w, h]
                {
                    return Err(format!(
                        "{what}: the resolve target's format or size differs"
                    ));
                }
                Some(r)
            }
            None => None,
        };
        targets.formats.push(Some(view.format));
        colors.push(Some(ColorTarget {
            view,
            resolve,
            ops: c.ops,
        }));
    }
    let depth = match &desc.depth_stencil_attachment {
        Some(d) => {
            let view = attachment_view("the depth/stencil attachment", d.view, None)?;
            if !view.format.is_depth_stencil_format() {
                return Err(format!(
                    "the depth/stencil attachment: {:?} is not a depth format",
                    view.format
                ));
            }
            let [w, h, _] = view.texture.level_extent(view.base_mip_level);
            extents.push((w, h, view.texture.sample_count));
            targets.depth = Some(view.format);
            // Ops on an aspect the format lacks are errors; a missing aspect's ops are ignored.
            if d.depth_ops.is_some() && !view.format.has_depth_aspect() {
                return Err(format!(
                    "depth ops on {:?}, which has no depth",
                    view.format
                ));
            }
            if d.stencil_ops.is_some() && !view.format.has_stencil_aspect() {
                return Err(format!(
                    "stencil ops on {:?}, which has no stencil",
                    view.format
                ));
            }
            Some(DepthTarget {
                view,
                depth_ops: d.depth_ops,
                stencil_ops: d.stencil_ops,
            })
        }
        None => None,
    };
    let Some(&(w, h, samples)) = extents.first() else {
        return Err("a render pass needs at least one attachment".into());
    };
    // One subresource may be one attachment (or resolve target) only.
    let mut seen = std::collections::BTreeSet::new();
    let views = colors
        .iter()
        .flatten()
        .flat_map(|c| std::iter::once(&c.view).chain(c.resolve.as_ref()))
        .chain(depth.iter().map(|d| &d.view));
    for v in views {
        let key = (
            Arc::as_ptr(&v.texture) as usize,
            v.base_mip_level,
            v.base_array_layer,
        );
        targets.subresources.push(key);
        if !seen.insert(key) {
            return Err(format!(
                "mip level {} layer {} of {} is used by two attachments",
                v.base_mip_level,
                v.base_array_layer,
                v.texture.name()
            ));
        }
    }
    if let Some(other) = extents.iter().find(|e| **e != (w, h, samples)) {
        return Err(format!(
            "attachments differ in size or sample count: {w}x{h} with {samples} samples and {}x{} with {}",
            other.0, other.1, other.2
        ));
    }
    targets.samples = samples;
    targets.size = [w, h];
    Ok((colors, depth, targets))
}

/// A draw's pipeline against the pass's attachments.
pub(crate) fn check_pipeline(p: &RenderShared, targets: &Targets) -> Checked<()> {
    if p.stages.is_none() {
        return Err(format!("render pipeline `{}` is invalid", p.label));
    }
    let formats: Vec<Option<wgpu::TextureFormat>> = p
        .targets
        .iter()
        .map(|t| t.as_ref().map(|t| t.format))
        .collect();
    let trim = |v: &[Option<wgpu::TextureFormat>]| {
        let n = v.iter().rposition(Option::is_some).map_or(0, |i| i + 1);
        v[..n].to_vec()
    };
    if trim(&formats) != trim(&targets.formats) {
        return Err(format!(
            "render pipeline `{}` writes targets {formats:?}, the pass has {:?}",
            p.label, targets.formats
        ));
    }
    let depth = p.depth_stencil.as_ref().map(|d| d.format);
    if depth != targets.depth {
        return Err(format!(
            "render pipeline `{}` has depth/stencil {depth:?}, the pass {:?}",
            p.label, targets.depth
        ));
    }
    if p.multisample.count != targets.samples {
        return Err(format!(
            "render pipeline `{}` has {} samples, the pass's attachments {}",
            p.label, p.multisample.count, targets.samples
        ));
    }
    Ok(())
}

/// The drawing state of a render pass or a render bundle encoder (what
/// `set_pipeline`, `set_bind_group`, `set_vertex_buffer` and
/// `set_index_buffer` set), and the draws recorded with it, each checked
/// as WebGPU checks a draw.
#[derive(Debug)]
pub(crate) struct Recorder {
    device: Arc<Shared>,
    pub(crate) targets: Targets,
    pipeline: Option<Arc<RenderShared>>,
    groups: Vec<Option<(Arc<GroupShared>, Vec<u32>)>>,
    vertex_buffers: Vec<Option<BufferRange>>,
    index: Option<(BufferRange, wgpu::IndexFormat)>,
    /// Pass state (a bundle's draws take the executing pass's).
    pub(crate) state: PassState,
    /// The immediate data set so far, from byte 0 (a bundle's draws keep
    /// the bundle's own).
    pub(crate) immediates: Vec<u8>,
    /// The occlusion query the draws count samples into.
    pub(crate) occlusion: Option<(Arc<QuerySetShared>, u32)>,
    pub(crate) draws: Vec<Draw>,
}

impl Recorder {
    pub(crate) fn device(&self) -> &Shared {
        &self.device
    }

    pub(crate) fn new(device: &Arc<Shared>, targets: Targets) -> Recorder {
        Recorder {
            device: device.clone(),
            targets,
            pipeline: None,
            groups: Vec::new(),
            vertex_buffers: Vec::new(),
            index: None,
            state: PassState::default(),
            immediates: Vec::new(),
            occlusion: None,
            draws: Vec::new(),
        }
    }

    /// After `execute_bundles`, WebGPU clears the pass's bindings.
    pub(crate) fn clear_bindings(&mut self) {
        self.pipeline = None;
        self.groups.clear();
        self.vertex_buffers.clear();
        self.index = None;
        self.immediates.clear();
    }

    /// `set_immediates` on the pass or bundle.
    pub(crate) fn set_immediates(&mut self, offset: u32, data: &[u8]) -> Checked<()> {
        let max = crate::resource::immediate_limit(&self.device);
        crate::resource::set_immediates(&mut self.immediates, offset, data, max)
    }

    pub(crate) fn set_pipeline(&mut self, pipeline: &DispatchRenderPipeline) -> Checked<()> {
        let p = pipeline
            .as_custom::<RenderPipeline>()
            .ok_or("set_pipeline: a pipeline of another backend")?;
        self.pipeline = Some(p.shared.clone());
        Ok(())
    }

    pub(crate) fn set_bind_group(
        &mut self,
        index: u32,
        bind_group: Option<&DispatchBindGroup>,
        offsets: &[wgpu::DynamicOffset],
    ) -> Checked<()> {
        set_bind_group(&self.device, &mut self.groups, index, bind_group, offsets)
    }

    /// A bound buffer range (`size` `None`: the rest of the buffer).
    fn range(
        &self,
        call: &str,
        buffer: &DispatchBuffer,
        offset: u64,
        size: Option<wgpu::BufferSize>,
        usage: wgpu::BufferUsages,
    ) -> Checked<BufferRange> {
        let b = buffer
            .as_custom::<crate::resource::Buffer>()
            .ok_or_else(|| format!("{call}: a buffer of another backend"))?
            .shared
            .clone();
        if !b.valid {
            return Err(format!("{call}: {} is invalid", b.name()));
        }
        if !b.usage.contains(usage) {
            return Err(format!("{call}: {} lacks the usage {usage:?}", b.name()));
        }
        let size = size.map_or(b.size.saturating_sub(offset), |s| s.get());
        if offset.checked_add(size).is_none_or(|e| e > b.size) {
            return Err(format!(
                "{call}: {size} bytes at offset {offset} run past the end of {} ({} bytes)",
                b.name(),
                b.size
            ));
        }
        Ok(BufferRange {
            buffer: b,
            offset,
            size,
        })
    }

    pub(crate) fn set_index_buffer(
        &mut self,
        buffer: &DispatchBuffer,
        format: wgpu::IndexFormat,
        offset: u64,
        size: Option<wgpu::BufferSize>,
    ) -> Checked<()> {
        let call = "set_index_buffer";
        let element = format.byte_size() as u64;
        if !offset.is_multiple_of(element) {
            return Err(format!(
                "{call}: offset {offset} is not a multiple of {element}"
            ));
        }
        let r = self.range(call, buffer, offset, size, wgpu::BufferUsages::INDEX)?;
        self.index = Some((r, format));
        Ok(())
    }

    pub(crate) fn set_vertex_buffer(
        &mut self,
        slot: u32,
        buffer: Option<&DispatchBuffer>,
        offset: u64,
        size: Option<wgpu::BufferSize>,
    ) -> Checked<()> {
        let call = "set_vertex_buffer";
        let max = self.device.limits.max_vertex_buffers;
        if slot >= max {
            return Err(format!("{call}({slot}): beyond maxVertexBuffers of {max}"));
        }
        if !offset.is_multiple_of(4) {
            return Err(format!("{call}: offset {offset} is not a multiple of 4"));
        }
        let range = match buffer {
            None => None,
            Some(b) => Some(self.range(call, b, offset, size, wgpu::BufferUsages::VERTEX)?),
        };
        let i = slot as usize;
        if self.vertex_buffers.len() <= i {
            self.vertex_buffers.resize(i + 1, None);
        }
        self.vertex_buffers[i] = range;
        Ok(())
    }

    /// Record a draw after WebGPU's checks of the state it runs with.
    pub(crate) fn draw(&mut self, call: &str, kind: DrawKind) -> Checked<()> {
        let Some(pipeline) = &self.pipeline else {
            return Err(format!("{call}: no pipeline is set"));
        };
        check_pipeline(pipeline, &self.targets).map_err(|e| format!("{call}: {e}"))?;
        check_groups(call, &pipeline.groups, &self.groups)?;
        // A texture drawn into cannot be bound in the same pass.
        for (g, group) in self.groups.iter().enumerate() {
            let Some((group, _)) = group else { continue };
            for (b, v) in &group.textures {
                let t = Arc::as_ptr(&v.texture) as usize;
                let levels = v.base_mip_level..v.base_mip_level + v.mip_level_count;
                let layers = v.base_array_layer..v.base_array_layer + v.array_layer_count;
                if self
                    .targets
                    .subresources
                    .iter()
                    .any(|&(a, l, y)| a == t && levels.contains(&l) && layers.contains(&y))
                {
                    return Err(format!(
                        "{call}: {} is an attachment of the pass and bound at @group({g}) @binding({b})",
                        v.texture.name()
                    ));
                }
            }
        }
        for (slot, layout) in pipeline.vertex_buffers.iter().enumerate() {
            let needed = layout.as_ref().is_some_and(|l| !l.attributes.is_empty());
            if needed
                && self
                    .vertex_buffers
                    .get(slot)
                    .and_then(|b| b.as_ref())
                    .is_none()
            {
                return Err(format!("{call}: vertex buffer slot {slot} is not set"));
            }
        }
        let indexed = matches!(
            kind,
            DrawKind::Indexed { .. } | DrawKind::Indirect { indexed: true, .. }
        );
        if indexed && self.index.is_none() {
            return Err(format!("{call}: no index buffer is set"));
        }
        self.draws.push(Draw {
            pipeline: pipeline.clone(),
            groups: self.groups.clone(),
            vertex_buffers: self.vertex_buffers.clone(),
            index: self.index.clone(),
            state: self.state,
            immediates: self.immediates.clone(),
            occlusion: self.occlusion.clone(),
            kind,
        });
        Ok(())
    }

    /// Record an indirect draw whose arguments are at `offset` of `buffer`.
    pub(crate) fn indirect(
        &mut self,
        call: &str,
        buffer: &DispatchBuffer,
        offset: u64,
        indexed: bool,
    ) -> Checked<()> {
        let bytes = if indexed { 20 } else { 16 };
        let b = buffer
            .as_custom::<crate::resource::Buffer>()
            .ok_or_else(|| format!("{call}: a buffer of another backend"))?
            .shared
            .clone();
        if !b.valid || !b.usage.contains(wgpu::BufferUsages::INDIRECT) {
            return Err(format!(
                "{call}: {} is invalid or lacks the usage INDIRECT",
                b.name()
            ));
        }
        if !offset.is_multiple_of(4) || offset.checked_add(bytes).is_none_or(|e| e > b.size) {
            return Err(format!(
                "{call}: offset {offset} must be a multiple of 4 with {bytes} bytes after it in {}",
                b.name()
            ));
        }
        self.draw(
            call,
            DrawKind::Indirect {
                buffer: b,
                offset,
                indexed,
            },
        )
    }
}

/// A finished render bundle: its draws (their pass state comes from the
/// pass that executes it) and the attachments it draws into.
#[derive(Debug)]
pub struct RenderBundle {
    pub(crate) draws: Vec<Draw>,
    pub(crate) targets: Targets,
    pub(crate) valid: bool,
}

impl RenderBundleInterface for RenderBundle {}

/// A render bundle encoder: a recorder without pass state.
#[derive(Debug)]
pub struct RenderBundleEncoder {
    label: String,
    recorder: Recorder,
    invalid: bool,
}

impl RenderBundleEncoder {
    pub(crate) fn new(
        device: &Arc<Shared>,
        desc: &wgpu::RenderBundleEncoderDescriptor<'_>,
    ) -> RenderBundleEncoder {
        let targets = Targets {
            formats: desc.color_formats.to_vec(),
            depth: desc.depth_stencil.map(|d| d.format),
            samples: desc.sample_count,
            size: [0, 0],
            subresources: Vec::new(),
        };
        let mut encoder = RenderBundleEncoder {
            label: desc.label.unwrap_or_default().to_string(),
            recorder: Recorder::new(device, targets),
            invalid: false,
        };
        if desc.multiview.is_some() {
            encoder.check(Err("multiview is not supported".into()));
        } else if ![1, 4].contains(&desc.sample_count) {
            encoder.check(Err(format!("sample count {} (1 or 4)", desc.sample_count)));
        } else if desc.color_formats.len() > device.limits.max_color_attachments as usize {
            encoder.check(Err(format!(
                "{} colour formats, beyond maxColorAttachments of {}",
                desc.color_formats.len(),
                device.limits.max_color_attachments
            )));
        }
        encoder
    }

    fn check(&mut self, result: Checked<()>) {
        if let Err(e) = result {
            self.invalid = true;
            let name = if self.label.is_empty() {
                "render bundle encoder".to_string()
            } else {
                format!("render bundle encoder `{}`", self.label)
            };
            self.recorder
                .device
                .errors
                .validation(format!("{name}: {e}"));
        }
    }
}

impl RenderBundleEncoderInterface for RenderBundleEncoder {
    fn set_pipeline(&mut self, pipeline: &DispatchRenderPipeline) {
        let r = self.recorder.set_pipeline(pipeline);
        self.check(r);
    }

    fn set_bind_group(
        &mut self,
        index: u32,
        bind_group: Option<&DispatchBindGroup>,
        offsets: &[wgpu::DynamicOffset],
    ) {
        let r = self.recorder.set_bind_group(index, bind_group, offsets);
        self.check(r);
    }

    fn set_index_buffer(
        &mut self,
        buffer: &DispatchBuffer,
        format: wgpu::IndexFormat,
        offset: u64,
        size: Option<wgpu::BufferSize>,
    ) {
        let r = self.recorder.set_index_buffer(buffer, format, offset, size);
        self.check(r);
    }

    fn set_vertex_buffer(
        &mut self,
        slot: u32,
        buffer: Option<&DispatchBuffer>,
        offset: u64,
        size: Option<wgpu::BufferSize>,
    ) {
        let r = self.recorder.set_vertex_buffer(slot, buffer, offset, size);
        self.check(r);
    }

    fn set_immediates(&mut self, offset: u32, data: &[u8]) {
        let r = self.recorder.set_immediates(offset, data);
        self.check(r);
    }

    fn draw(&mut self, vertices: std::ops::Range<u32>, instances: std::ops::Range<u32>) {
        let r = self.recorder.draw(
            "draw",
            DrawKind::Direct {
                vertices,
                instances,
            },
        );
        self.check(r);
    }

    fn draw_indexed(
        &mut self,
        indices: std::ops::Range<u32>,
        base_vertex: i32,
        instances: std::ops::Range<u32>,
    ) {
        let r = self.recorder.draw(
            "draw_indexed",
            DrawKind::Indexed {
                indices,
                base_vertex,
                instances,
            },
        );
        self.check(r);
    }

    fn draw_indirect(&mut self, indirect_buffer: &DispatchBuffer, indirect_offset: u64) {
        let r = self
            .recorder
            .indirect("draw_indirect", indirect_buffer, indirect_offset, false);
        self.check(r);
    }

    fn draw_indexed_indirect(&mut self, indirect_buffer: &DispatchBuffer, indirect_offset: u64) {
        let r = self.recorder.indirect(
            "draw_indexed_indirect",
            indirect_buffer,
            indirect_offset,
            true,
        );
        self.check(r);
    }

    fn finish(self, _desc: &wgpu::RenderBundleDescriptor<'_>) -> DispatchRenderBundle
    where
        Self: Sized,
    {
        DispatchRenderBundle::custom(RenderBundle {
            draws: self.recorder.draws,
            targets: self.recorder.targets,
            valid: !self.invalid,
        })
    }

    fn finish_boxed(
        self: Box<Self>,
        desc: &wgpu::RenderBundleDescriptor<'_>,
    ) -> DispatchRenderBundle {
        (*self).finish(desc)
    }
}

/// A query set: occlusion queries only (timestamps and pipeline
/// statistics need features wgsim does not offer). Each query holds the
/// samples that passed the depth and stencil tests while it was active.
#[derive(Debug)]
pub(crate) struct QuerySetShared {
    pub(crate) count: u32,
    pub(crate) results: std::sync::Mutex<Vec<u64>>,
    pub(crate) valid: bool,
}

#[derive(Debug)]
pub struct QuerySet {
    pub(crate) shared: Arc<QuerySetShared>,
}

impl QuerySetInterface for QuerySet {
    fn destroy(&self) {}
}

impl QuerySet {
    pub(crate) fn new(device: &Shared, desc: &wgpu::QuerySetDescriptor<'_>) -> QuerySet {
        let label = desc.label.unwrap_or_default();
        let error = match desc.ty {
            wgpu::QueryType::Occlusion if desc.count > 4096 => {
                Some(format!("{} queries, beyond the limit of 4096", desc.count))
            }
            wgpu::QueryType::Occlusion => None,
            other => Some(format!(
                "{other:?} queries need a feature wgsim does not offer"
            )),
        };
        if let Some(e) = &error {
            device.errors.validation(format!(
                "create_query_set{}: {e}",
                if label.is_empty() {
                    String::new()
                } else {
                    format!(" `{label}`")
                }
            ));
        }
        let count = if error.is_none() { desc.count } else { 0 };
        QuerySet {
            shared: Arc::new(QuerySetShared {
                count,
                results: std::sync::Mutex::new(vec![0; count as usize]),
                valid: error.is_none(),
            }),
        }
    }
}
