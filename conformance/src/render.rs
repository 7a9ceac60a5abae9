//! The reference side of render conformance: a loaded wgsim [`Scene`] drawn
//! with wgpu on the shared lavapipe device, every target read back.
//!
//! The scene is fully resolved by wgsim's loader (meshes, texture levels,
//! samplers, buffer bytes, pipeline state as wgpu-types structs), so this
//! module only translates it into wgpu objects, one to one:
//!
//! - buffers keep their bytes (every usage a scene can bind them with);
//! - textures upload every mip level from [`Texture::level_bytes`]; a cube
//!   map is a 6-layer 2D texture viewed as a cube where the shader declares
//!   `texture_cube`;
//! - render targets are textures with `RENDER_ATTACHMENT | TEXTURE_BINDING`
//!   (and `COPY_SRC` where the format allows it); multisampled targets
//!   resolve into their pass's resolve target;
//! - pipelines use wgpu's automatic layouts (`layout: None`), the WGSL
//!   source, entry points and overrides of each draw;
//! - passes run in order with the scene's load ops: clear where the scene
//!   gives a clear value, load otherwise; a compute pass is a compute pass
//!   with one (direct or indirect) dispatch, its pipeline's layout
//!   automatic too; textures a shader writes as storage textures get
//!   `STORAGE_BINDING`.
//!
//! Read back: every single-sampled colour target (texel bytes in the
//! format's layout), and `depth32float` targets (`f32` values).
//! `depth24plus` (and `depth24plus-stencil8`, `stencil8`) targets are **not**
//! read back: WebGPU forbids copying a `depth24plus` depth aspect, and the
//! format's bits are the implementation's choice (wgsim stores 24-bit unorm,
//! lavapipe may store 32-bit float), so only their effect on the colour
//! targets is compared. Multisampled targets cannot be copied either;
//! their resolve targets are read instead.
//!
//! [`Texture::level_bytes`]: wgsim_runtime::texture::Texture::level_bytes

use crate::Lavapipe;
use std::collections::BTreeMap;
use wgpu::util::DeviceExt;
use wgsim_runtime::scene::run::{swap_entries, ComputePlan, DispatchSize, DrawPlan, Resource};
use wgsim_runtime::scene::Scene;
use wgsim_vm::bytecode::{MemoryKind, Program};
use wgsim_vm::texture::{ImageClass, ImageDim, TextureSlot};

/// One target read back from the device.
#[derive(Clone, Debug, PartialEq)]
pub struct ReferenceImage {
    pub format: wgpu::TextureFormat,
    pub width: u32,
    pub height: u32,
    /// Texels row by row from the top, in the format's byte layout without
    /// row padding (`depth32float`: little-endian `f32` per pixel).
    pub bytes: Vec<u8>,
}

/// What a scene left on the device: its readable targets, and the
/// buffers its shaders write ([`Scene::written_buffers`]), read back.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct Reference {
    pub targets: BTreeMap<String, ReferenceImage>,
    pub buffers: BTreeMap<String, Vec<u8>>,
}

/// Why a target is not read back (`None`: it is).
pub fn unreadable_reason(format: wgpu::TextureFormat, samples: u32) -> Option<&'static str> {
    use wgpu::TextureFormat as F;
    if samples > 1 {
        return Some("multisampled textures cannot be copied (its resolve target is compared)");
    }
    match format {
        F::Depth24Plus | F::Depth24PlusStencil8 => Some(
            "depth24plus cannot be copied in WebGPU and its bits are the implementation's choice",
        ),
        F::Stencil8 | F::Depth32FloatStencil8 => {
            Some("stencil aspects are not compared (only their effect on colour targets)")
        }
        _ => None,
    }
}

/// Draw `scene` with wgpu on lavapipe and read back every target that can
/// be read (see the module documentation), by name.
pub fn render_scene(scene: &Scene) -> Result<Reference, String> {
    render_frames(scene, 1)
}

/// [`render_scene`] over `frames` frames (as `Scene::render` with
/// `SceneOptions::frames`): per-frame buffer contents written before each
/// frame, the scene's `swap` pairs traded between frames, the last frame
/// read back.
pub fn render_frames(scene: &Scene, frames: u32) -> Result<Reference, String> {
    let lp = Lavapipe::get()?;
    let scope = lp.device.push_error_scope(wgpu::ErrorFilter::Validation);
    let result = Renderer::new(lp, scene).and_then(|r| r.run(frames));
    if let Some(e) = pollster::block_on(scope.pop()) {
        return Err(format!("wgpu validation error: {e}"));
    }
    result
}

/// The device objects of one scene.
struct Renderer<'a> {
    lp: &'a Lavapipe,
    scene: &'a Scene,
    buffers: BTreeMap<String, wgpu::Buffer>,
    vertex_buffers: BTreeMap<String, (wgpu::Buffer, Option<wgpu::Buffer>)>,
    textures: BTreeMap<String, wgpu::Texture>,
    targets: BTreeMap<String, wgpu::Texture>,
    samplers: BTreeMap<String, wgpu::Sampler>,
    modules: BTreeMap<std::path::PathBuf, wgpu::ShaderModule>,
}

impl<'a> Renderer<'a> {
    /// Create every resource of the scene.
    fn new(lp: &'a Lavapipe, scene: &'a Scene) -> Result<Self, String> {
        let device = &lp.device;
        if scene.desc.indirect_first_instance == Some(true) {
            return Err(
                "indirect-first-instance: the lavapipe device is created without the feature"
                    .into(),
            );
        }
        if scene
            .passes
            .iter()
            .flatten()
            .any(|d| d.occlusion_query.is_some())
        {
            return Err("occlusion queries do not run on lavapipe yet".into());
        }
        for t in scene.target_contents.keys() {
            let info = &scene.targets[t];
            if info.depth || info.samples > 1 {
                return Err(format!(
                    "target `{t}`: initial contents (`file`) of a depth or multisampled target cannot be uploaded to a WebGPU texture"
                ));
            }
        }
        let mut r = Renderer {
            lp,
            scene,
            buffers: BTreeMap::new(),
            vertex_buffers: BTreeMap::new(),
            textures: BTreeMap::new(),
            targets: BTreeMap::new(),
            samplers: BTreeMap::new(),
            modules: BTreeMap::new(),
        };
        for (name, b) in &scene.buffers {
            let mut bytes = b.bytes();
            bytes.resize(bytes.len().max(4).next_multiple_of(4), 0);
            let buffer = device.create_buffer_init(&wgpu::util::BufferInitDescriptor {
                label: Some(name),
                contents: &bytes,
                usage: wgpu::BufferUsages::UNIFORM
                    | wgpu::BufferUsages::STORAGE
                    | wgpu::BufferUsages::INDIRECT
                    | wgpu::BufferUsages::VERTEX
                    | wgpu::BufferUsages::INDEX
                    | wgpu::BufferUsages::COPY_DST
                    | wgpu::BufferUsages::COPY_SRC,
            });
            r.buffers.insert(name.clone(), buffer);
        }
        for (name, m) in &scene.meshes {
            let padded = |b: &[u8]| {
                let mut v = b.to_vec();
                v.resize(v.len().max(4).next_multiple_of(4), 0);
                v
            };
            let vertices = device.create_buffer_init(&wgpu::util::BufferInitDescriptor {
                label: Some(name),
                contents: &padded(&m.vertices),
                usage: wgpu::BufferUsages::VERTEX,
            });
            let indices = (m.index_count > 0).then(|| {
                device.create_buffer_init(&wgpu::util::BufferInitDescriptor {
                    label: Some(name),
                    contents: &padded(&m.indices),
                    usage: wgpu::BufferUsages::INDEX,
                })
            });
            r.vertex_buffers.insert(name.clone(), (vertices, indices));
        }
        // Textures some shader writes as a storage texture.
        let programs = scene
            .passes
            .iter()
            .flatten()
            .flat_map(|d| {
                std::iter::once((&d.vertex, &d.bindings))
                    .chain(d.fragment.as_ref().map(|f| (f, &d.bindings)))
            })
            .chain(scene.computes.values().map(|c| (&c.program, &c.bindings)));
        let mut storage = std::collections::BTreeSet::new();
        for (program, bindings) in programs {
            for slot in &program.textures {
                if let (ImageClass::Storage { .. }, Some(Resource::Texture { name: t, .. })) =
                    (slot.class, bindings.get(&slot.binding))
                {
                    storage.insert(t.clone());
                }
            }
        }
        for (name, t) in &scene.textures {
            let texture = r.upload_texture(name, t, storage.contains(name))?;
            r.textures.insert(name.clone(), texture);
        }
        for (name, info) in &scene.targets {
            let mut usage =
                wgpu::TextureUsages::RENDER_ATTACHMENT | wgpu::TextureUsages::TEXTURE_BINDING;
            if unreadable_reason(info.format, info.samples).is_none() {
                usage |= wgpu::TextureUsages::COPY_SRC | wgpu::TextureUsages::COPY_DST;
            }
            let texture = device.create_texture(&wgpu::TextureDescriptor {
                label: Some(name),
                size: wgpu::Extent3d {
                    width: info.size[0],
                    height: info.size[1],
                    depth_or_array_layers: 1,
                },
                mip_level_count: 1,
                sample_count: info.samples,
                dimension: wgpu::TextureDimension::D2,
                format: info.format,
                usage,
                view_formats: &[],
            });
            if let Some(bytes) = scene.target_contents.get(name) {
                // Colour, single-sampled: checked above.
                let [w, h] = info.size;
                lp.queue.write_texture(
                    texture.as_image_copy(),
                    bytes,
                    wgpu::TexelCopyBufferLayout {
                        offset: 0,
                        bytes_per_row: Some(bytes.len() as u32 / h.max(1)),
                        rows_per_image: None,
                    },
                    wgpu::Extent3d {
                        width: w,
                        height: h,
                        depth_or_array_layers: 1,
                    },
                );
            }
            r.targets.insert(name.clone(), texture);
        }
        for (name, s) in &scene.samplers {
            let sampler = device.create_sampler(&wgpu::SamplerDescriptor {
                label: Some(name),
                address_mode_u: s.address_mode_u,
                address_mode_v: s.address_mode_v,
                address_mode_w: s.address_mode_w,
                mag_filter: s.mag_filter,
                min_filter: s.min_filter,
                mipmap_filter: s.mipmap_filter,
                lod_min_clamp: s.lod_min_clamp,
                lod_max_clamp: s.lod_max_clamp,
                compare: s.compare,
                anisotropy_clamp: s.max_anisotropy,
                // Needed (and allowed) only with a clamp-to-border mode.
                border_color: [s.address_mode_u, s.address_mode_v, s.address_mode_w]
                    .contains(&wgpu::AddressMode::ClampToBorder)
                    .then_some(s.border_color),
            });
            r.samplers.insert(name.clone(), sampler);
        }
        let shaders = scene
            .passes
            .iter()
            .flatten()
            .flat_map(|d| {
                std::iter::once((&d.shader_path, &d.label, &d.shader_source)).chain(
                    d.fragment_shader
                        .as_ref()
                        .map(|(path, source)| (path, &d.label, source)),
                )
            })
            .chain(
                scene
                    .computes
                    .values()
                    .map(|c| (&c.shader_path, &c.label, &c.shader_source)),
            );
        for (path, label, source) in shaders {
            if !r.modules.contains_key(path) {
                let module = device.create_shader_module(wgpu::ShaderModuleDescriptor {
                    label: Some(label),
                    source: wgpu::ShaderSource::Wgsl(wgsim_compiler::directives::for_naga(source)),
                });
                r.modules.insert(path.clone(), module);
            }
        }
        Ok(r)
    }

    /// A texture with every mip level (and layer) uploaded.
    fn upload_texture(
        &self,
        name: &str,
        t: &wgsim_runtime::texture::Texture,
        storage: bool,
    ) -> Result<wgpu::Texture, String> {
        let format = t.format();
        let texel = format
            .block_copy_size(None)
            .ok_or_else(|| format!("texture `{name}`: {format:?} has no single copy size"))?;
        let texture = self.lp.device.create_texture(&wgpu::TextureDescriptor {
            label: Some(name),
            size: t.size(),
            mip_level_count: t.mip_level_count(),
            sample_count: t.sample_count(),
            dimension: t.dimension(),
            format,
            usage: wgpu::TextureUsages::TEXTURE_BINDING
                | wgpu::TextureUsages::COPY_DST
                | wgpu::TextureUsages::COPY_SRC
                | if storage {
                    wgpu::TextureUsages::STORAGE_BINDING
                } else {
                    wgpu::TextureUsages::empty()
                },
            view_formats: &[],
        });
        for level in 0..t.mip_level_count() {
            let [w, h, d] = t.level_extent(level);
            self.lp.queue.write_texture(
                wgpu::TexelCopyTextureInfo {
                    texture: &texture,
                    mip_level: level,
                    origin: wgpu::Origin3d::ZERO,
                    aspect: wgpu::TextureAspect::All,
                },
                &t.level_bytes(level),
                wgpu::TexelCopyBufferLayout {
                    offset: 0,
                    bytes_per_row: Some(w * texel),
                    rows_per_image: Some(h),
                },
                wgpu::Extent3d {
                    width: w,
                    height: h,
                    depth_or_array_layers: d,
                },
            );
        }
        Ok(texture)
    }

    /// The view a texture slot of a shader sees.
    fn texture_view(
        &self,
        res: &Resource,
        slot: &TextureSlot,
    ) -> Result<wgpu::TextureView, String> {
        let (texture, view) = match res {
            Resource::Texture { name, view } => (&self.textures[name], *view),
            Resource::Target(t) => (&self.targets[t], Default::default()),
            other => return Err(format!("{} is bound to {other:?}", slot.name)),
        };
        let dimension = match (slot.dim, slot.arrayed) {
            (ImageDim::D1, _) => wgpu::TextureViewDimension::D1,
            (ImageDim::D2, false) => wgpu::TextureViewDimension::D2,
            (ImageDim::D2, true) => wgpu::TextureViewDimension::D2Array,
            (ImageDim::D3, _) => wgpu::TextureViewDimension::D3,
            (ImageDim::Cube, false) => wgpu::TextureViewDimension::Cube,
            (ImageDim::Cube, true) => wgpu::TextureViewDimension::CubeArray,
        };
        let aspect = match slot.class {
            ImageClass::Depth { .. } => wgpu::TextureAspect::DepthOnly,
            _ if texture.format().is_depth_stencil_format() => wgpu::TextureAspect::DepthOnly,
            _ => wgpu::TextureAspect::All,
        };
        Ok(texture.create_view(&wgpu::TextureViewDescriptor {
            dimension: Some(view.dimension.unwrap_or(dimension)),
            aspect,
            base_mip_level: view.base_mip_level,
            mip_level_count: view.mip_level_count,
            base_array_layer: view.base_array_layer,
            array_layer_count: view.array_layer_count,
            ..Default::default()
        }))
    }

    /// The render pipeline of one draw (automatic layout).
    fn pipeline(&self, plan: &DrawPlan) -> wgpu::RenderPipeline {
        let module = &self.modules[&plan.shader_path];
        let state = &plan.pipeline_state;
        let constants: Vec<(&str, f64)> = plan
            .overrides
            .iter()
            .map(|(k, v)| (k.as_str(), *v))
            .collect();
        let vertex_buffers: Vec<Option<wgpu::VertexBufferLayout>> = state
            .vertex_buffers
            .iter()
            .map(|l| {
                Some(wgpu::VertexBufferLayout {
                    array_stride: l.array_stride,
                    step_mode: l.step_mode,
                    attributes: &l.attributes,
                })
            })
            .collect();
        let options = || wgpu::PipelineCompilationOptions {
            constants: &constants,
            zero_initialize_workgroup_memory: true,
        };
        let fragment_module = plan
            .fragment_shader
            .as_ref()
            .map_or(module, |(path, _)| &self.modules[path]);
        let fragment = plan
            .fragment_entry
            .as_deref()
            .map(|entry| wgpu::FragmentState {
                module: fragment_module,
                entry_point: Some(entry),
                compilation_options: options(),
                targets: &state.targets,
            });
        let depth_stencil = state.depth_stencil.clone().map(|mut d| {
            // wgsim's "no depth test": always pass, and write when asked.
            if d.depth_compare.is_none() {
                d.depth_compare = Some(wgpu::CompareFunction::Always);
            }
            d
        });
        self.lp
            .device
            .create_render_pipeline(&wgpu::RenderPipelineDescriptor {
                label: Some(&plan.label),
                layout: None,
                vertex: wgpu::VertexState {
                    module,
                    entry_point: Some(&plan.vertex_entry),
                    compilation_options: options(),
                    buffers: &vertex_buffers,
                },
                primitive: state.primitive,
                depth_stencil,
                multisample: state.multisample,
                fragment,
                multiview_mask: None,
                cache: None,
            })
    }

    /// The bind groups of one draw, by group index: only the bindings its
    /// programs use (an automatic layout holds only those).
    /// The bytes of a draw's or pass's `immediates` range, from the
    /// buffer's contents as the scene loaded them (a conformance scene does
    /// not write the buffers it takes immediates from).
    fn immediates(&self, bindings: &BTreeMap<(u32, u32), Resource>) -> Option<Vec<u8>> {
        match bindings.get(&wgsim_vm::bytecode::IMMEDIATE_DATA)? {
            Resource::Buffer { name, offset, size } => {
                let (start, size) = (*offset as usize, *size as usize);
                Some(self.scene.buffers[name].read(start..start + size))
            }
            _ => None,
        }
    }

    fn bind_groups(
        &self,
        (label, programs, bindings): (&str, &[&Program], &BTreeMap<(u32, u32), Resource>),
        layout: impl Fn(u32) -> wgpu::BindGroupLayout,
    ) -> Result<Vec<(u32, wgpu::BindGroup)>, String> {
        enum Used<'s> {
            Buffer,
            Texture(&'s TextureSlot),
            Sampler,
        }
        let mut used: BTreeMap<(u32, u32), Used> = BTreeMap::new();
        for program in programs {
            // Immediate data is set on the pass (`immediates`), not bound.
            for slot in program
                .memories
                .iter()
                .filter(|s| s.kind != MemoryKind::Immediate)
            {
                if let Some(key) = slot.binding {
                    used.insert(key, Used::Buffer);
                }
            }
            for slot in &program.textures {
                used.insert(slot.binding, Used::Texture(slot));
            }
            for slot in &program.samplers {
                used.insert(slot.binding, Used::Sampler);
            }
        }
        let mut views = BTreeMap::new();
        for (key, u) in &used {
            if let Used::Texture(slot) = u {
                let res = bindings
                    .get(key)
                    .ok_or_else(|| format!("{label}: {} is not bound", slot.name))?;
                views.insert(*key, self.texture_view(res, slot)?);
            }
        }
        let groups: std::collections::BTreeSet<u32> = used.keys().map(|k| k.0).collect();
        let mut out = Vec::new();
        for g in groups {
            let mut entries = Vec::new();
            for (key, u) in used.range((g, 0)..=(g, u32::MAX)) {
                let res = bindings.get(key).ok_or_else(|| {
                    format!(
                        "{label}: @group({}) @binding({}) is not bound",
                        key.0, key.1
                    )
                })?;
                let resource = match (u, res) {
                    (Used::Buffer, Resource::Buffer { name, offset, size }) => {
                        wgpu::BindingResource::Buffer(wgpu::BufferBinding {
                            buffer: &self.buffers[name],
                            offset: *offset,
                            // lavapipe's buffers are padded to whole words.
                            size: wgpu::BufferSize::new(size.next_multiple_of(4)),
                        })
                    }
                    (Used::Texture(_), _) => wgpu::BindingResource::TextureView(&views[key]),
                    (Used::Sampler, Resource::Sampler(s)) => {
                        wgpu::BindingResource::Sampler(&self.samplers[s])
                    }
                    (_, other) => {
                        return Err(format!(
                            "{label}: @group({}) @binding({}) is bound to {other:?}",
                            key.0, key.1
                        ))
                    }
                };
                entries.push(wgpu::BindGroupEntry {
                    binding: key.1,
                    resource,
                });
            }
            let group = self
                .lp
                .device
                .create_bind_group(&wgpu::BindGroupDescriptor {
                    label: Some(label),
                    layout: &layout(g),
                    entries: &entries,
                });
            out.push((g, group));
        }
        Ok(out)
    }

    /// Encode every pass, submit, and read the targets back.
    fn run(mut self, frames: u32) -> Result<Reference, String> {
        for frame in 0..frames.max(1) {
            if frame > 0 {
                self.next_frame(frame);
            }
            let encoder = self.encode_frame()?;
            self.lp.queue.submit([encoder.finish()]);
        }
        let encoder = self
            .lp
            .device
            .create_command_encoder(&wgpu::CommandEncoderDescriptor::default());
        self.read_back(encoder)
    }

    /// Frame `frame` begins: `swap`'s pairs trade places, per-frame
    /// buffers get this frame's contents.
    fn next_frame(&mut self, frame: u32) {
        for [a, b] in &self.scene.swaps {
            swap_entries(&mut self.buffers, a, b);
            swap_entries(&mut self.textures, a, b);
            swap_entries(&mut self.targets, a, b);
        }
        for name in self.scene.buffers.keys() {
            if let Some(mut bytes) = self.scene.frame_bytes(name, frame) {
                bytes.resize(bytes.len().max(4).next_multiple_of(4), 0);
                self.lp.queue.write_buffer(&self.buffers[name], 0, &bytes);
            }
        }
    }

    /// Encode every pass of one frame.
    fn encode_frame(&self) -> Result<wgpu::CommandEncoder, String> {
        let device = &self.lp.device;
        let mut encoder = device.create_command_encoder(&wgpu::CommandEncoderDescriptor::default());
        for (p, (pass, plans)) in self
            .scene
            .desc
            .passes
            .iter()
            .zip(&self.scene.passes)
            .enumerate()
        {
            if let Some(plan) = self.scene.computes.get(&p) {
                self.compute_pass(&mut encoder, pass.name.as_deref(), plan)?;
                continue;
            }
            if let Some(copies) = self.scene.copies.get(&p) {
                self.copy_pass(&mut encoder, copies)?;
                continue;
            }
            let mut prepared = Vec::new();
            for plan in plans {
                let pipeline = self.pipeline(plan);
                let programs: Vec<&Program> = std::iter::once(&plan.vertex)
                    .chain(plan.fragment.as_ref())
                    .collect();
                let groups = self.bind_groups((&plan.label, &programs, &plan.bindings), |g| {
                    pipeline.get_bind_group_layout(g)
                })?;
                prepared.push((plan, pipeline, groups));
            }
            let views: Vec<(wgpu::TextureView, Option<wgpu::TextureView>)> = pass
                .color
                .iter()
                .map(|c| {
                    let view = self.targets[c.target.get_ref()].create_view(&Default::default());
                    let resolve = c
                        .resolve
                        .as_ref()
                        .map(|r| self.targets[r.get_ref()].create_view(&Default::default()));
                    (view, resolve)
                })
                .collect();
            let color_attachments: Vec<Option<wgpu::RenderPassColorAttachment>> = pass
                .color
                .iter()
                .zip(&views)
                .map(|(c, (view, resolve))| {
                    Some(wgpu::RenderPassColorAttachment {
                        view,
                        depth_slice: None,
                        resolve_target: resolve.as_ref(),
                        ops: wgpu::Operations {
                            load: match c.clear {
                                Some([r, g, b, a]) => {
                                    wgpu::LoadOp::Clear(wgpu::Color { r, g, b, a })
                                }
                                None => wgpu::LoadOp::Load,
                            },
                            store: c.store.unwrap_or(wgpu::StoreOp::Store),
                        },
                    })
                })
                .collect();
            let depth_view = pass
                .depth
                .as_ref()
                .map(|d| self.targets[d.target.get_ref()].create_view(&Default::default()));
            let depth_stencil_attachment =
                pass.depth
                    .as_ref()
                    .zip(depth_view.as_ref())
                    .map(|(d, view)| {
                        let format = self.scene.targets[d.target.get_ref()].format;
                        wgpu::RenderPassDepthStencilAttachment {
                            view,
                            depth_ops: format.has_depth_aspect().then_some(wgpu::Operations {
                                load: match d.clear {
                                    Some(z) => wgpu::LoadOp::Clear(z),
                                    None => wgpu::LoadOp::Load,
                                },
                                store: d.store.unwrap_or(wgpu::StoreOp::Store),
                            }),
                            stencil_ops: format.has_stencil_aspect().then_some(wgpu::Operations {
                                load: match d.stencil_clear {
                                    Some(s) => wgpu::LoadOp::Clear(s),
                                    None => wgpu::LoadOp::Load,
                                },
                                store: d.stencil_store.unwrap_or(wgpu::StoreOp::Store),
                            }),
                        }
                    });
            let mut rp = encoder.begin_render_pass(&wgpu::RenderPassDescriptor {
                label: pass.name.as_deref(),
                color_attachments: &color_attachments,
                depth_stencil_attachment,
                timestamp_writes: None,
                occlusion_query_set: None,
                multiview_mask: None,
            });
            if let Some(v) = pass.viewport.as_ref().map(|v| v.get_ref()) {
                rp.set_viewport(v.x, v.y, v.width, v.height, v.min_depth, v.max_depth);
            }
            if let Some(&[x, y, w, h]) = pass.scissor.as_ref().map(|s| s.get_ref()) {
                rp.set_scissor_rect(x, y, w, h);
            }
            for (plan, pipeline, groups) in &prepared {
                rp.set_pipeline(pipeline);
                for (g, group) in groups {
                    rp.set_bind_group(*g, group, &[]);
                }
                if let Some(data) = self.immediates(&plan.bindings) {
                    rp.set_immediates(0, &data);
                }
                let [r, g, b, a] = plan.blend_constant;
                rp.set_blend_constant(wgpu::Color { r, g, b, a });
                rp.set_stencil_reference(plan.stencil_reference);
                let viewport = plan.viewport.or(pass.viewport.as_ref().map(|v| {
                    let v = v.get_ref();
                    wgsim_runtime::raster::viewport::Viewport {
                        x: v.x,
                        y: v.y,
                        width: v.width,
                        height: v.height,
                        min_depth: v.min_depth,
                        max_depth: v.max_depth,
                    }
                }));
                // Draws with their own viewport or scissor: every draw of
                // the pass sets both (its own, the pass's or the whole).
                let own = plans
                    .iter()
                    .any(|p| p.viewport.is_some() || p.scissor.is_some());
                if own {
                    let [w, h] = pass
                        .color
                        .first()
                        .map(|c| &c.target)
                        .or(pass.depth.as_ref().map(|d| &d.target))
                        .map_or([1, 1], |t| self.scene.targets[t.get_ref()].size);
                    let v = viewport.unwrap_or(wgsim_runtime::raster::viewport::Viewport {
                        x: 0.0,
                        y: 0.0,
                        width: w as f32,
                        height: h as f32,
                        min_depth: 0.0,
                        max_depth: 1.0,
                    });
                    rp.set_viewport(v.x, v.y, v.width, v.height, v.min_depth, v.max_depth);
                    let [x, y, sw, sh] = plan
                        .scissor
                        .map(|s| [s.x, s.y, s.width, s.height])
                        .or(pass.scissor.as_ref().map(|s| *s.get_ref()))
                        .unwrap_or([0, 0, w, h]);
                    rp.set_scissor_rect(x, y, sw, sh);
                }
                for (slot, s) in plan.vertex_buffers.iter().enumerate() {
                    let b = &self.buffers[&s.name];
                    rp.set_vertex_buffer(slot as u32, b.slice(s.offset..s.offset + s.size));
                }
                if let Some((s, format)) = &plan.index_buffer {
                    let b = &self.buffers[&s.name];
                    rp.set_index_buffer(b.slice(s.offset..s.offset + s.size), *format);
                }
                let indexed = match &plan.mesh {
                    Some(m) => {
                        let (vb, ib) = &self.vertex_buffers[m];
                        rp.set_vertex_buffer(0, vb.slice(..));
                        if let Some(ib) = ib {
                            rp.set_index_buffer(ib.slice(..), wgpu::IndexFormat::Uint32);
                        }
                        ib.is_some()
                    }
                    None => plan.index_buffer.is_some(),
                };
                if let Some(b) = &plan.instance_buffer {
                    let slot = u32::from(plan.mesh.is_some());
                    rp.set_vertex_buffer(slot, self.buffers[b].slice(..));
                }
                let instances =
                    plan.first_instance..plan.first_instance.saturating_add(plan.instances);
                match (&plan.indirect, indexed) {
                    (Some(i), true) => rp.draw_indexed_indirect(&self.buffers[&i.buffer], i.offset),
                    (Some(i), false) => rp.draw_indirect(&self.buffers[&i.buffer], i.offset),
                    (None, true) => {
                        rp.draw_indexed(plan.vertices.clone(), plan.base_vertex, instances)
                    }
                    (None, false) => rp.draw(plan.vertices.clone(), instances),
                }
            }
        }
        Ok(encoder)
    }

    /// Encode a copy pass's copies (clears of texture regions as copies
    /// from a buffer of zeros: lavapipe's device has no CLEAR_TEXTURE).
    fn copy_pass(
        &self,
        encoder: &mut wgpu::CommandEncoder,
        copies: &[wgsim_runtime::scene::run::CopyPlan],
    ) -> Result<(), String> {
        use wgsim_runtime::scene::run::{CopyPlan, Image, ImageRegion, TexelLayout};
        let image = |r: &ImageRegion| {
            let (texture, aspect) = match &r.image {
                Image::Texture(t) => (&self.textures[t], wgpu::TextureAspect::All),
                Image::Target(t) => {
                    let depth = self.scene.targets[t].depth;
                    let aspect = if depth {
                        wgpu::TextureAspect::DepthOnly
                    } else {
                        wgpu::TextureAspect::All
                    };
                    (&self.targets[t], aspect)
                }
            };
            wgpu::TexelCopyTextureInfo {
                texture,
                mip_level: r.mip,
                origin: wgpu::Origin3d {
                    x: r.origin[0],
                    y: r.origin[1],
                    z: r.origin[2],
                },
                aspect,
            }
        };
        let extent = |r: &ImageRegion| wgpu::Extent3d {
            width: r.extent[0],
            height: r.extent[1],
            depth_or_array_layers: r.extent[2],
        };
        let layout = |l: &TexelLayout| wgpu::TexelCopyBufferLayout {
            offset: l.offset,
            bytes_per_row: Some(l.bytes_per_row as u32),
            rows_per_image: Some(l.rows_per_image as u32),
        };
        for c in copies {
            match c {
                CopyPlan::Buffers {
                    from,
                    to_buffer,
                    to_offset,
                } => encoder.copy_buffer_to_buffer(
                    &self.buffers[&from.name],
                    from.offset,
                    &self.buffers[to_buffer],
                    *to_offset,
                    from.size,
                ),
                CopyPlan::Clear(s) => {
                    encoder.clear_buffer(&self.buffers[&s.name], s.offset, Some(s.size))
                }
                CopyPlan::ClearImage(r) => {
                    let info = image(r);
                    let block = u64::from(
                        info.texture
                            .format()
                            .block_copy_size(Some(info.aspect))
                            .unwrap_or(4),
                    );
                    let row = (u64::from(r.extent[0]) * block).next_multiple_of(256);
                    let rows = u64::from(r.extent[1]) * u64::from(r.extent[2]);
                    let zeros = self.lp.device.create_buffer(&wgpu::BufferDescriptor {
                        label: Some("zeros"),
                        size: (row * rows).max(4),
                        usage: wgpu::BufferUsages::COPY_SRC,
                        mapped_at_creation: false,
                    });
                    encoder.copy_buffer_to_texture(
                        wgpu::TexelCopyBufferInfo {
                            buffer: &zeros,
                            layout: wgpu::TexelCopyBufferLayout {
                                offset: 0,
                                bytes_per_row: Some(row as u32),
                                rows_per_image: Some(r.extent[1]),
                            },
                        },
                        info,
                        extent(r),
                    );
                }
                CopyPlan::BufferToImage {
                    buffer,
                    layout: l,
                    image: r,
                } => encoder.copy_buffer_to_texture(
                    wgpu::TexelCopyBufferInfo {
                        buffer: &self.buffers[buffer],
                        layout: layout(l),
                    },
                    image(r),
                    extent(r),
                ),
                CopyPlan::ImageToBuffer {
                    image: r,
                    buffer,
                    layout: l,
                } => encoder.copy_texture_to_buffer(
                    image(r),
                    wgpu::TexelCopyBufferInfo {
                        buffer: &self.buffers[buffer],
                        layout: layout(l),
                    },
                    extent(r),
                ),
                CopyPlan::Images { from, to } => {
                    encoder.copy_texture_to_texture(image(from), image(to), extent(from))
                }
            }
        }
        Ok(())
    }

    /// Encode compute pass `plan`: its pipeline (automatic layout), bind
    /// groups and dispatch.
    fn compute_pass(
        &self,
        encoder: &mut wgpu::CommandEncoder,
        name: Option<&str>,
        plan: &ComputePlan,
    ) -> Result<(), String> {
        let constants: Vec<(&str, f64)> = plan
            .overrides
            .iter()
            .map(|(k, v)| (k.as_str(), *v))
            .collect();
        let pipeline = self
            .lp
            .device
            .create_compute_pipeline(&wgpu::ComputePipelineDescriptor {
                label: Some(&plan.label),
                layout: None,
                module: &self.modules[&plan.shader_path],
                entry_point: Some(&plan.entry_point),
                compilation_options: wgpu::PipelineCompilationOptions {
                    constants: &constants,
                    zero_initialize_workgroup_memory: true,
                },
                cache: None,
            });
        let groups = self.bind_groups((&plan.label, &[&plan.program], &plan.bindings), |g| {
            pipeline.get_bind_group_layout(g)
        })?;
        let mut cp = encoder.begin_compute_pass(&wgpu::ComputePassDescriptor {
            label: name,
            timestamp_writes: None,
        });
        cp.set_pipeline(&pipeline);
        for (g, group) in &groups {
            cp.set_bind_group(*g, group, &[]);
        }
        if let Some(data) = self.immediates(&plan.bindings) {
            cp.set_immediates(0, &data);
        }
        match &plan.dispatch {
            DispatchSize::Direct([x, y, z]) => cp.dispatch_workgroups(*x, *y, *z),
            DispatchSize::Indirect { buffer, offset } => {
                cp.dispatch_workgroups_indirect(&self.buffers[buffer], *offset)
            }
        }
        Ok(())
    }

    /// Copy every readable target into a buffer, submit, and unpad.
    fn read_back(&self, mut encoder: wgpu::CommandEncoder) -> Result<Reference, String> {
        let device = &self.lp.device;
        let mut written = Vec::new();
        let by_shaders = self.scene.written_buffers();
        let copied = self.scene.copied_buffers();
        for name in by_shaders.keys().chain(copied.iter()) {
            let source = &self.buffers[*name];
            let staging = device.create_buffer(&wgpu::BufferDescriptor {
                label: Some(name),
                size: source.size(),
                usage: wgpu::BufferUsages::MAP_READ | wgpu::BufferUsages::COPY_DST,
                mapped_at_creation: false,
            });
            encoder.copy_buffer_to_buffer(source, 0, &staging, 0, source.size());
            written.push((name.to_string(), staging));
        }
        let mut staged = Vec::new();
        for (name, info) in &self.scene.targets {
            if unreadable_reason(info.format, info.samples).is_some() {
                continue;
            }
            let texel = info
                .format
                .block_copy_size(Some(wgpu::TextureAspect::All))
                .ok_or_else(|| format!("target `{name}`: {:?} cannot be copied", info.format))?;
            let [w, h] = info.size;
            let row = w * texel;
            let padded = row.next_multiple_of(wgpu::COPY_BYTES_PER_ROW_ALIGNMENT);
            let buffer = device.create_buffer(&wgpu::BufferDescriptor {
                label: Some(name),
                size: padded as u64 * h as u64,
                usage: wgpu::BufferUsages::MAP_READ | wgpu::BufferUsages::COPY_DST,
                mapped_at_creation: false,
            });
            encoder.copy_texture_to_buffer(
                wgpu::TexelCopyTextureInfo {
                    texture: &self.targets[name],
                    mip_level: 0,
                    origin: wgpu::Origin3d::ZERO,
                    aspect: wgpu::TextureAspect::All,
                },
                wgpu::TexelCopyBufferInfo {
                    buffer: &buffer,
                    layout: wgpu::TexelCopyBufferLayout {
                        offset: 0,
                        bytes_per_row: Some(padded),
                        rows_per_image: Some(h),
                    },
                },
                wgpu::Extent3d {
                    width: w,
                    height: h,
                    depth_or_array_layers: 1,
                },
            );
            staged.push((name.clone(), *info, row, padded, buffer));
        }
        self.lp.queue.submit([encoder.finish()]);
        let (tx, rx) = std::sync::mpsc::channel();
        let names = staged
            .iter()
            .map(|s| (&s.0, &s.4))
            .chain(written.iter().map(|(n, b)| (n, b)));
        let names: Vec<(&String, &wgpu::Buffer)> = names.collect();
        for (i, (_, buffer)) in names.iter().enumerate() {
            let tx = tx.clone();
            buffer.map_async(wgpu::MapMode::Read, .., move |r| {
                let _ = tx.send((i, r));
            });
        }
        drop(tx);
        device
            .poll(wgpu::PollType::wait_indefinitely())
            .map_err(|e| format!("lavapipe: poll failed: {e}"))?;
        for (i, r) in rx.iter() {
            r.map_err(|e| format!("mapping the readback of `{}`: {e}", names[i].0))?;
        }
        drop(names);
        let mut buffers = BTreeMap::new();
        for (name, staging) in written {
            let bytes = staging
                .get_mapped_range(..)
                .map_err(|e| format!("reading buffer `{name}`: {e:?}"))?
                .to_vec();
            staging.unmap();
            buffers.insert(name, bytes);
        }
        let mut out = BTreeMap::new();
        for (name, info, row, padded, buffer) in staged {
            let view = buffer
                .get_mapped_range(..)
                .map_err(|e| format!("reading `{name}`: {e:?}"))?;
            let mut bytes = Vec::with_capacity(row as usize * info.size[1] as usize);
            for r in view.chunks(padded as usize) {
                bytes.extend_from_slice(&r[..row as usize]);
            }
            drop(view);
            buffer.unmap();
            out.insert(
                name,
                ReferenceImage {
                    format: info.format,
                    width: info.size[0],
                    height: info.size[1],
                    bytes,
                },
            );
        }
        Ok(Reference {
            targets: out,
            buffers,
        })
    }
}
