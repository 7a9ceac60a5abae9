//! Running a loaded scene: [`Scene::render`] runs the passes in order
//! (clearing, drawing, resolving their attachments; a target rendered by
//! one pass becomes a texture for the next) and returns the targets, with
//! what each draw did and, for a debugger, what its hooks recorded.
//!
//! The scene's state is [`super::state`], made by [`super::load`]; the
//! items of both stay reachable here, where they were first defined.

pub use super::settings::{FilterSetting, SceneOptions, ShadingTechnique};
pub use super::state::{
    BufferSlice, ComputePlan, CopyPlan, DispatchSize, DrawPlan, Image, ImageRegion, MeshBuffers,
    PipelineState, Resource, Scene, TargetInfo, TexelLayout,
};

/// A compute pass's report (label, workgroup counts, dispatch) and what
/// its checks found.
type ComputeRun = (
    (String, Option<[u32; 3]>, crate::compute::ComputeReport),
    Option<crate::check::RaceReport>,
    Option<crate::check::BoundsReport>,
);

use super::file;
use crate::error::RuntimeError;
use crate::render::attachment::{ColorAttachment, DepthStencilAttachment};
use crate::render::bind::BindGroups;
use crate::render::capture::{Captured, DrawHooks, OwnedTextures, WarpRunner};
use crate::render::input_assembly::VertexBufferBinding;
use crate::render::{
    self, DrawCall, DrawReport, Framebuffer, IndexBuffer, PassState, PixelHeat, RenderPipeline,
};
use crate::texture::{BoundTexture, Texture, TextureBindings};
use std::collections::BTreeMap;
use std::path::Path;
use wgpu_types::{Extent3d, IndexFormat, LoadOp, TextureDimension, TextureFormat};
use wgsim_vm::bytecode::Program;
use wgsim_vm::texture::{NoTextures, TextureUnit};

/// A finished target.
pub enum TargetImage {
    Color(ColorAttachment),
    Depth(DepthStencilAttachment),
}

impl TargetImage {
    /// Write as PNG (depth as greyscale, 0 black and 1 white), by
    /// [`crate::output`]'s rule.
    pub fn save_png(&self, path: &Path) -> Result<(), RuntimeError> {
        match self {
            TargetImage::Color(c) => c.save_png(path),
            TargetImage::Depth(d) => d.save_png(path),
        }
    }

    /// [`Self::save_png`] as part of `batch` (written when it commits).
    pub fn stage_png(
        &self,
        batch: &mut crate::output::Batch,
        path: &Path,
    ) -> Result<(), RuntimeError> {
        match self {
            TargetImage::Color(c) => c.stage_png(batch, path),
            TargetImage::Depth(d) => d.stage_png(batch, path),
        }
    }
}

/// What one pass did.
pub struct PassReport {
    pub name: String,
    /// Per draw: its label (`shader.wgsl: vs/fs`) and report.
    pub draws: Vec<(String, DrawReport)>,
    /// A compute pass: its label (`shader.wgsl: main`), the workgroup
    /// counts it ran (`None`: an indirect dispatch over WebGPU's limits,
    /// skipped) and its report.
    pub dispatch: Option<(String, Option<[u32; 3]>, crate::compute::ComputeReport)>,
    /// With [`SceneOptions::checks`]: the data races among the pass's
    /// vertex and fragment invocations, and its indices out of bounds.
    pub races: Option<crate::check::RaceReport>,
    pub bounds: Option<crate::check::BoundsReport>,
}

/// The result of [`Scene::render`].
pub struct SceneOutput {
    pub targets: BTreeMap<String, TargetImage>,
    /// With [`RenderOptions::heat`]: the per-pixel shading counters of the
    /// last pass that has a colour target, summed over its draws, with
    /// its size.
    pub heat: Option<(u32, u32, Vec<PixelHeat>)>,
    /// The targets the scene asks to write, in order.
    pub outputs: Vec<String>,
    pub passes: Vec<PassReport>,
    /// Every buffer's contents after the last pass (each render starts from
    /// the contents the scene declares).
    pub buffers: BTreeMap<String, Vec<u8>>,
    /// With [`SceneHooks::until_pass`] at a compute pass that binds
    /// textures or samplers: copies of them, in its program's slot order,
    /// as the pass would find them (a debugger's session samples and
    /// writes these).
    pub compute_textures: Option<OwnedTextures>,
}

/// What one render of a scene reads and writes: its own copies of the
/// scene's buffers and of the textures its passes write as storage
/// textures, so that every render starts from the scene's contents.
struct Live {
    buffers: BTreeMap<String, std::sync::Arc<crate::render::bind::GpuBuffer>>,
    written: BTreeMap<String, Texture>,
}

impl Live {
    fn new(scene: &Scene) -> Live {
        let buffers = scene
            .buffers
            .iter()
            .map(|(k, b)| {
                let copy = crate::render::bind::GpuBuffer::new(&b.bytes());
                (k.clone(), std::sync::Arc::new(copy))
            })
            .collect();
        let programs = scene
            .passes
            .iter()
            .flatten()
            .flat_map(|d| {
                let b = &d.bindings;
                std::iter::once((&d.vertex, b)).chain(d.fragment.as_ref().map(|f| (f, b)))
            })
            .chain(scene.computes.values().map(|c| (&c.program, &c.bindings)));
        let mut written = BTreeMap::new();
        // Swapped textures change hands: this render's copies.
        for pair in &scene.swaps {
            for t in pair {
                if let Some(texture) = scene.textures.get(t) {
                    written.insert(t.clone(), texture.duplicate());
                }
            }
        }
        for (program, bindings) in programs {
            for slot in &program.textures {
                let writes = matches!(
                    slot.class,
                    wgsim_vm::texture::ImageClass::Storage { write: true, .. }
                );
                if let (true, Some(Resource::Texture { name: t, .. })) =
                    (writes, bindings.get(&slot.binding))
                {
                    written
                        .entry(t.clone())
                        .or_insert_with(|| scene.textures[t].duplicate());
                }
            }
        }
        // Textures that copies write.
        for plan in scene.copies.values().flatten() {
            let to = match plan {
                CopyPlan::BufferToImage { image, .. } | CopyPlan::ClearImage(image) => image,
                CopyPlan::Images { to, .. } => to,
                _ => continue,
            };
            if let Image::Texture(t) = &to.image {
                written
                    .entry(t.clone())
                    .or_insert_with(|| scene.textures[t].duplicate());
            }
        }
        Live { buffers, written }
    }

    /// The texture named `t`: this render's copy if it writes it.
    fn texture<'s>(&'s self, scene: &'s Scene, t: &str) -> &'s Texture {
        self.written.get(t).unwrap_or(&scene.textures[t])
    }
}

/// A vertex whose warp a [`SceneHooks`] captures.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct VertexTarget {
    /// The pass (index in the scene) and the draw (index in the pass).
    pub pass: usize,
    pub draw: usize,
    /// `@builtin(vertex_index)` and `@builtin(instance_index)`.
    pub index: u32,
    pub instance: u32,
}

/// A debugger's hooks on a whole scene (see [`DrawHooks`]): the pixel
/// is recorded in every draw, the vertex in its own draw, in the last
/// frame of a multi-frame render.
#[derive(Default)]
pub struct SceneHooks<'a> {
    pub pixel: Option<[u32; 2]>,
    pub capture_fragments: bool,
    pub vertex: Option<VertexTarget>,
    pub fragment_runner: Option<&'a dyn WarpRunner>,
    /// Called with the targets after every frame (`--frames N --every`).
    pub on_frame: Option<FrameSink<'a>>,
    /// Stop before this pass (its index) of the last frame: the output
    /// then holds what the passes before it left (a debugger starting a
    /// compute pass's invocation from there).
    pub until_pass: Option<usize>,
}

/// What receives each frame's targets.
pub type FrameSink<'a> =
    &'a dyn Fn(u32, &BTreeMap<String, TargetImage>) -> Result<(), RuntimeError>;

/// What the hooks recorded in one draw, with copies of the textures its
/// captured warps ran with.
pub struct DrawCapture {
    pub pass: usize,
    pub draw: usize,
    pub captured: Captured,
    pub vertex_textures: Option<OwnedTextures>,
    pub fragment_textures: Option<OwnedTextures>,
}

impl Scene {
    /// Run every pass in order.
    pub fn render(&self, options: &SceneOptions) -> Result<SceneOutput, RuntimeError> {
        self.render_with(options, &SceneHooks::default())
            .map(|(out, _)| out)
    }

    /// [`Scene::render`] with a debugger's `hooks`; also returns what they
    /// recorded, per draw that recorded something.
    pub fn render_with(
        &self,
        options: &SceneOptions,
        hooks: &SceneHooks,
    ) -> Result<(SceneOutput, Vec<DrawCapture>), RuntimeError> {
        let mut captures = Vec::new();
        let live = Live::new(self);
        let mut images: BTreeMap<String, TargetImage> = BTreeMap::new();
        for (name, info) in &self.targets {
            let [w, h] = info.size;
            let contents = self.target_contents.get(name);
            let image = if info.depth {
                let mut d = DepthStencilAttachment::new(info.format, w, h, info.samples)?;
                if let Some(bytes) = contents {
                    // Checked at load: every depth, then every stencil byte.
                    let (depth, stencil) = d.planes_mut();
                    let (zs, ss) = bytes.split_at(4 * depth.len());
                    for (z, b) in depth.iter_mut().zip(zs.chunks_exact(4)) {
                        *z = f32::from_le_bytes([b[0], b[1], b[2], b[3]]);
                    }
                    let n = stencil.len().min(ss.len());
                    stencil[..n].copy_from_slice(&ss[..n]);
                }
                TargetImage::Depth(d)
            } else {
                TargetImage::Color(match contents {
                    Some(bytes) => {
                        ColorAttachment::from_bytes(info.format, w, h, info.samples, bytes.clone())?
                    }
                    None => ColorAttachment::new(info.format, w, h, info.samples)?,
                })
            };
            images.insert(name.clone(), image);
        }
        // Targets sampled by later passes, as textures (made when needed).
        let mut sampled: BTreeMap<String, Texture> = BTreeMap::new();
        let mut reports = Vec::new();
        let mut heat = None;
        let frames = self.frames(options);
        let mut live = live;
        let mut compute_textures = None;
        'frames: for frame in 0..frames {
            if frame > 0 {
                self.next_frame(&mut live, &mut images, frame);
                reports.clear();
                heat = None;
            }
            for (p, (pass, plans)) in self.desc.passes.iter().zip(&self.passes).enumerate() {
                let pass_name = pass.name.clone().unwrap_or_else(|| format!("pass {p}"));
                // Targets this pass samples, converted from their latest contents.
                let compute = self.computes.get(&p);
                let bindings = plans
                    .iter()
                    .map(|d| &d.bindings)
                    .chain(compute.map(|c| &c.bindings));
                for res in bindings.flat_map(|b| b.values()) {
                    if let Resource::Target(t) = res {
                        sampled.insert(t.clone(), target_texture(&images[t])?);
                    }
                }
                if hooks.until_pass == Some(p) && frame + 1 == frames {
                    if let Some(plan) = compute {
                        compute_textures = self.owned_textures(
                            &live,
                            &plan.program,
                            &plan.bindings,
                            &plan.label,
                            &sampled,
                        )?;
                    }
                    break 'frames;
                }
                if let Some(copies) = self.copies.get(&p) {
                    for plan in copies {
                        self.run_copy(plan, &live, &mut images).map_err(|e| {
                            RuntimeError::Render {
                                message: format!("{pass_name}: {e}"),
                            }
                        })?;
                    }
                    reports.push(PassReport {
                        name: pass_name,
                        draws: Vec::new(),
                        dispatch: None,
                        races: None,
                        bounds: None,
                    });
                    continue;
                }
                if let Some(plan) = compute {
                    let (dispatch, races, bounds) =
                        self.run_compute(plan, &live, &sampled, options)?;
                    reports.push(PassReport {
                        name: pass_name,
                        draws: Vec::new(),
                        dispatch: Some(dispatch),
                        races,
                        bounds,
                    });
                    continue;
                }
                // Take this pass's attachments out of the map.
                let mut colors: Vec<ColorAttachment> = Vec::new();
                for c in &pass.color {
                    let Some(TargetImage::Color(mut att)) = images.remove(c.target.get_ref())
                    else {
                        return Err(RuntimeError::Render {
                            message: format!(
                                "target `{}` is used twice in {pass_name}",
                                c.target.get_ref()
                            ),
                        });
                    };
                    if let Some(clear) = c.clear {
                        att.clear(clear);
                    }
                    colors.push(att);
                }
                let mut depth = match &pass.depth {
                    Some(d) => {
                        let Some(TargetImage::Depth(mut att)) = images.remove(d.target.get_ref())
                        else {
                            return Err(RuntimeError::Render {
                                message: format!(
                                    "target `{}` is used twice in {pass_name}",
                                    d.target.get_ref()
                                ),
                            });
                        };
                        // Each aspect cleared or loaded on its own.
                        let load = |c: Option<f32>| c.map_or(LoadOp::Load, LoadOp::Clear);
                        let stencil = d.stencil_clear.map_or(LoadOp::Load, LoadOp::Clear);
                        att.load(Some(load(d.clear)), Some(stencil))?;
                        Some(att)
                    }
                    None => None,
                };
                let mut draws = Vec::new();
                // Occlusion queries begin with the pass.
                for (b, offset) in plans.iter().filter_map(|d| d.occlusion_query.as_ref()) {
                    live.buffers[b].write(*offset as usize, &[0; 8]);
                }
                let mut pass_heat: Option<Vec<PixelHeat>> = None;
                let checks =
                    crate::check::PassChecks::new(options.checks).map(std::sync::Mutex::new);
                for (d, plan) in plans.iter().enumerate() {
                    // A debugger's hooks watch the last frame only.
                    let last = frame + 1 == frames;
                    let draw_hooks = DrawHooks {
                        checks: checks.as_ref(),
                        pixel: hooks.pixel.filter(|_| last),
                        capture_fragments: hooks.capture_fragments,
                        vertex: hooks
                            .vertex
                            .filter(|v| last && (v.pass, v.draw) == (p, d))
                            .map(|v| (v.index, v.instance)),
                        fragment_runner: hooks.fragment_runner.filter(|_| last),
                        ..DrawHooks::none()
                    };
                    let mut report = self.run_draw(
                        (&live, &sampled),
                        plan,
                        pass,
                        (&mut colors, depth.as_mut()),
                        options,
                        &draw_hooks,
                    )?;
                    if let Some((b, offset)) = &plan.occlusion_query {
                        let at = *offset as usize;
                        let buffer = &live.buffers[b];
                        let before = buffer.read(at..at + 8);
                        let count = u64::from_le_bytes(before.try_into().unwrap_or([0; 8]));
                        let total = count.wrapping_add(report.samples_written);
                        buffer.write(at, &total.to_le_bytes());
                    }
                    let mut captured = draw_hooks.take();
                    if !captured.fragments.is_empty() || captured.vertex.is_some() {
                        for f in &mut captured.fragments {
                            (f.record.pass, f.record.draw) = (p, d);
                        }
                        let owned = |program: Option<&Program>, wanted: bool| match program {
                            Some(program) if wanted => self.owned_textures(
                                &live,
                                program,
                                &plan.bindings,
                                &plan.label,
                                &sampled,
                            ),
                            _ => Ok(None),
                        };
                        let keeps_fragments = captured.fragments.iter().any(|f| f.warp.is_some());
                        captures.push(DrawCapture {
                            pass: p,
                            draw: d,
                            vertex_textures: owned(Some(&plan.vertex), captured.vertex.is_some())?,
                            fragment_textures: owned(plan.fragment.as_ref(), keeps_fragments)?,
                            captured,
                        });
                    }
                    if let Some(h) = report.heat.take() {
                        match pass_heat.as_mut() {
                            Some(acc) => {
                                for (a, b) in acc.iter_mut().zip(&h) {
                                    a.invocations += b.invocations;
                                    a.cost += b.cost;
                                    a.simd += b.simd;
                                }
                            }
                            None => pass_heat = Some(h),
                        }
                    }
                    draws.push((plan.label.clone(), report));
                }
                if let (Some(h), Some(c)) = (pass_heat, colors.first()) {
                    heat = Some((c.width(), c.height(), h));
                }
                // Resolve, store and put the attachments back.
                for (c, mut att) in pass.color.iter().zip(colors) {
                    if let Some(r) = &c.resolve {
                        images.insert(r.get_ref().clone(), TargetImage::Color(att.resolve()?));
                    }
                    att.store(c.store.unwrap_or(wgpu_types::StoreOp::Store));
                    images.insert(c.target.get_ref().clone(), TargetImage::Color(att));
                }
                if let (Some(d), Some(mut att)) = (&pass.depth, depth) {
                    att.store(d.store, d.stencil_store);
                    images.insert(d.target.get_ref().clone(), TargetImage::Depth(att));
                }
                let (races, bounds) = match checks {
                    Some(c) => c.into_inner().unwrap_or_else(|e| e.into_inner()).finish(),
                    None => (None, None),
                };
                reports.push(PassReport {
                    name: pass_name,
                    draws,
                    dispatch: None,
                    races,
                    bounds,
                });
            }
            if let Some(on_frame) = hooks.on_frame {
                on_frame(frame, &images)?;
            }
        }
        let out = SceneOutput {
            heat,
            targets: images,
            outputs: self.outputs.clone(),
            passes: reports,
            buffers: live
                .buffers
                .iter()
                .map(|(k, b)| (k.clone(), b.bytes()))
                .collect(),
            compute_textures,
        };
        Ok((out, captures))
    }

    /// Frame `frame` begins: the pairs of `swap` trade the contents the
    /// frame before left, and buffers with per-frame fields get this
    /// frame's.
    fn next_frame(&self, live: &mut Live, images: &mut BTreeMap<String, TargetImage>, frame: u32) {
        for [a, b] in &self.swaps {
            swap_entries(&mut live.buffers, a, b);
            swap_entries(&mut live.written, a, b);
            swap_entries(images, a, b);
        }
        for name in self.buffers.keys() {
            if let Some(bytes) = self.frame_bytes(name, frame) {
                let buffer = crate::render::bind::GpuBuffer::new(&bytes);
                live.buffers
                    .insert(name.clone(), std::sync::Arc::new(buffer));
            }
        }
    }

    /// `options.render` with the accuracy settings the command line gives
    /// or, failing that, the scene file: what every draw and dispatch runs
    /// with.
    fn render_options(&self, options: &SceneOptions) -> render::RenderOptions {
        let mut render_options = options.render.clone();
        if let Some(bits) = options.subpixel_bits.or(self
            .desc
            .subpixel_bits
            .and_then(crate::raster::SubpixelBits::new))
        {
            render_options.subpixel_bits = bits;
        }
        if let Some(affine) = options.affine.or(self
            .desc
            .interpolation
            .map(|i| i == file::InterpolationSetting::Affine))
        {
            render_options.affine = affine;
        }
        if let Some(p) =
            options
                .precision
                .or(self.desc.precision.as_deref().and_then(|p| p.parse().ok()))
        {
            render_options.math.precision = p;
        }
        if let Some(f) = options.flush_denormals.or(self.desc.flush_denormals) {
            render_options.math.flush_denormals = f;
        }
        render_options
    }

    /// Run compute pass `plan`: its report, and what the checks found.
    fn run_compute(
        &self,
        plan: &ComputePlan,
        live: &Live,
        sampled: &BTreeMap<String, Texture>,
        options: &SceneOptions,
    ) -> Result<ComputeRun, RuntimeError> {
        let err = |e: RuntimeError| RuntimeError::Render {
            message: format!("{}: {e}", plan.label),
        };
        let groups = match &plan.dispatch {
            DispatchSize::Direct(g) => Some(*g),
            DispatchSize::Indirect { buffer, offset } => {
                // Checked at load: three whole words inside the buffer.
                let bytes = live.buffers[buffer].bytes();
                let at = *offset as usize;
                let word = |k: usize| {
                    let b = &bytes[at + 4 * k..at + 4 * k + 4];
                    u32::from_le_bytes([b[0], b[1], b[2], b[3]])
                };
                let g = [word(0), word(1), word(2)];
                // WebGPU: an indirect dispatch over the limit does nothing.
                let max = crate::limits::MAX_COMPUTE_WORKGROUPS_PER_DIMENSION.max;
                g.iter().all(|&n| u64::from(n) <= max).then_some(g)
            }
        };
        // Each bound range once: (buffer, first word, words).
        let mut bound: Vec<(
            &std::sync::Arc<crate::render::bind::GpuBuffer>,
            usize,
            usize,
        )> = Vec::new();
        let find = |g, b| match plan.bindings.get(&(g, b)) {
            Some(Resource::Buffer { name, offset, size }) => Some((name, *offset, *size)),
            _ => None,
        };
        let mut index = BTreeMap::new();
        for slot in &plan.program.memories {
            if let Some(key @ (name, offset, size)) = slot.binding.and_then(|(g, b)| find(g, b)) {
                let next = bound.len();
                index.entry(key).or_insert_with(|| {
                    let start = (offset / 4) as usize;
                    bound.push((
                        &live.buffers[name],
                        start,
                        (offset + size).div_ceil(4) as usize,
                    ));
                    next
                });
            }
        }
        let Some(groups) = groups else {
            let report = crate::compute::ComputeReport::default();
            return Ok(((plan.label.clone(), None, report), None, None));
        };
        let binding = crate::compute::bind_with(&plan.program, groups, |g, b| {
            let key = find(g, b)?;
            Some((index[&key], key.2 as usize))
        })
        .map_err(err)?;
        let words: Vec<wgsim_vm::exec::Memory> = bound
            .iter()
            .map(|(b, start, end)| &b.words()[*start..*end])
            .collect();
        let units = self.texture_unit(live, &plan.program, &plan.bindings, &plan.label, sampled)?;
        let textures: &dyn TextureUnit = match &units {
            Some(t) => t,
            None => &NoTextures,
        };
        let r = self.render_options(options);
        let compute_options = crate::compute::ComputeOptions {
            warp_size: r.warp_size,
            budget: r.budget,
            stop: r.stop.clone(),
            progress: None,
            profile: false,
            threads: if r.parallel {
                rayon::current_num_threads()
            } else {
                1
            },
            math: r.math,
            checks: options.checks,
        };
        let mut report = crate::compute::dispatch_bound(
            &plan.program,
            &binding,
            &words,
            textures,
            groups,
            &compute_options,
        )
        .map_err(err)?;
        let (races, bounds) = (report.races.take(), report.bounds.take());
        Ok(((plan.label.clone(), Some(groups), report), races, bounds))
    }

    fn run_draw(
        &self,
        (live, sampled): (&Live, &BTreeMap<String, Texture>),
        plan: &DrawPlan,
        pass: &file::PassDesc,
        (colors, depth): (&mut [ColorAttachment], Option<&mut DepthStencilAttachment>),
        options: &SceneOptions,
        hooks: &DrawHooks,
    ) -> Result<DrawReport, RuntimeError> {
        let mut groups = BindGroups::new();
        for (&(g, b), res) in &plan.bindings {
            if let Resource::Buffer { name, offset, size } = res {
                let buffer = live.buffers[name].clone();
                groups.bind_range(g, b, buffer, *offset as usize, *size as usize)?;
            }
        }
        let unit = |program| self.texture_unit(live, program, &plan.bindings, &plan.label, sampled);
        let vertex_units = unit(&plan.vertex)?;
        let fragment_units = match &plan.fragment {
            Some(f) => Some(unit(f)?),
            None => None,
        };
        let vertex_textures: &dyn TextureUnit = match &vertex_units {
            Some(t) => t,
            None => &NoTextures,
        };
        let fragment_textures: &dyn TextureUnit =
            match fragment_units.as_ref().and_then(|u| u.as_ref()) {
                Some(t) => t,
                None => &NoTextures,
            };
        let counts = match draw_counts(self, live, plan) {
            Ok(counts) => counts,
            Err(skipped) => {
                return Ok(DrawReport {
                    skipped: Some(skipped),
                    ..DrawReport::default()
                })
            }
        };
        // Read when the draw runs: an earlier pass may have written it.
        let instance_bytes = plan
            .instance_buffer
            .as_ref()
            .map(|b| live.buffers[b].bytes());
        // A draw's own buffers, read when it runs.
        let own: Vec<Vec<u8>> = plan
            .vertex_buffers
            .iter()
            .chain(plan.index_buffer.as_ref().map(|(s, _)| s))
            .map(|s| live.buffers[&s.name].read(s.offset as usize..(s.offset + s.size) as usize))
            .collect();
        let (mut buffers, index_buffer) = match &plan.mesh {
            Some(m) => {
                let mb = &self.meshes[m];
                let ib = (mb.index_count > 0).then(|| IndexBuffer {
                    format: IndexFormat::Uint32,
                    data: &mb.indices,
                    offset: 0,
                    base_vertex: counts.base_vertex,
                });
                (
                    vec![VertexBufferBinding {
                        data: &mb.vertices,
                        offset: 0,
                    }],
                    ib,
                )
            }
            None => {
                let vertex = &own[..plan.vertex_buffers.len()];
                let ib = plan.index_buffer.as_ref().map(|(_, format)| IndexBuffer {
                    format: *format,
                    data: &own[plan.vertex_buffers.len()],
                    offset: 0,
                    base_vertex: counts.base_vertex,
                });
                let vb = vertex
                    .iter()
                    .map(|data| VertexBufferBinding { data, offset: 0 })
                    .collect();
                (vb, ib)
            }
        };
        if let Some(bytes) = &instance_bytes {
            buffers.push(VertexBufferBinding {
                data: bytes,
                offset: 0,
            });
        }
        let s = &plan.pipeline_state;
        let pipeline = RenderPipeline {
            vertex: &plan.vertex,
            fragment: plan.fragment.as_ref(),
            vertex_buffers: s.vertex_buffers.clone(),
            primitive: s.primitive,
            depth_stencil: s.depth_stencil.clone(),
            multisample: s.multisample,
            targets: s.targets.clone(),
        };
        let call = DrawCall {
            vertices: counts.vertices,
            instances: counts.instances,
            index_buffer,
            vertex_buffers: &buffers,
            bind_groups: &groups,
            vertex_textures,
            fragment_textures,
        };
        let state = PassState {
            viewport: plan.viewport.or(pass
                .viewport
                .as_ref()
                .map(super::file::Spanned::get_ref)
                .map(|v| crate::raster::viewport::Viewport {
                    x: v.x,
                    y: v.y,
                    width: v.width,
                    height: v.height,
                    min_depth: v.min_depth,
                    max_depth: v.max_depth,
                })),
            scissor: plan
                .scissor
                .or(pass
                    .scissor
                    .as_ref()
                    .map(|s| *s.get_ref())
                    .map(|[x, y, width, height]| crate::raster::Rect {
                        x,
                        y,
                        width,
                        height,
                    })),
            blend_constant: plan.blend_constant,
            stencil_reference: plan.stencil_reference,
        };
        let mut fb = Framebuffer {
            colors: colors.iter_mut().map(Some).collect(),
            depth_stencil: depth,
        };
        let render_options = self.render_options(options);
        render::draw_with(&pipeline, &call, &state, &mut fb, &render_options, hooks).map_err(|e| {
            RuntimeError::Render {
                message: format!("{}: {e}", plan.label),
            }
        })
    }

    /// Run one copy of a copy pass (checked at load: every range and
    /// region is inside its resource).
    fn run_copy(
        &self,
        plan: &CopyPlan,
        live: &Live,
        images: &mut BTreeMap<String, TargetImage>,
    ) -> Result<(), RuntimeError> {
        use super::copy::{read_region, write_region, ImageMut};
        let range = |s: &BufferSlice| s.offset as usize..(s.offset + s.size) as usize;
        fn image<'a>(
            scene: &'a Scene,
            live: &'a Live,
            images: &'a mut BTreeMap<String, TargetImage>,
            i: &Image,
        ) -> Result<ImageMut<'a>, RuntimeError> {
            match i {
                Image::Texture(t) => Ok(ImageMut::Texture(live.texture(scene, t))),
                Image::Target(t) => match images.get_mut(t) {
                    Some(TargetImage::Color(c)) => Ok(ImageMut::Color(c)),
                    Some(TargetImage::Depth(d)) => Ok(ImageMut::Depth(d)),
                    None => Err(RuntimeError::Render {
                        message: format!("target `{t}` is missing"),
                    }),
                },
            }
        }
        // The buffer rows of a region: (byte offset, length) per row.
        let rows = |layout: &TexelLayout, r: &ImageRegion, row: usize| -> Vec<(usize, usize)> {
            let [_, h, d] = r.extent.map(u64::from);
            let mut out = Vec::new();
            for z in 0..d {
                for y in 0..h {
                    let at = layout.offset
                        + z * layout.bytes_per_row * layout.rows_per_image
                        + y * layout.bytes_per_row;
                    out.push((at as usize, row));
                }
            }
            out
        };
        match plan {
            CopyPlan::Buffers {
                from,
                to_buffer,
                to_offset,
            } => {
                let bytes = live.buffers[&from.name].read(range(from));
                live.buffers[to_buffer].write(*to_offset as usize, &bytes);
            }
            CopyPlan::Clear(s) => {
                live.buffers[&s.name].write(s.offset as usize, &vec![0; s.size as usize]);
            }
            CopyPlan::ClearImage(r) => {
                let zeros = vec![0; self.row_bytes(r) * (r.extent[1] * r.extent[2]) as usize];
                write_region(image(self, live, images, &r.image)?, r, &zeros)?;
            }
            CopyPlan::BufferToImage {
                buffer,
                layout,
                image: r,
            } => {
                let b = &live.buffers[buffer];
                let row = self.row_bytes(r);
                let mut bytes = Vec::new();
                for (at, n) in rows(layout, r, row) {
                    bytes.extend_from_slice(&b.read(at..at + n));
                }
                write_region(image(self, live, images, &r.image)?, r, &bytes)?;
            }
            CopyPlan::ImageToBuffer {
                image: r,
                buffer,
                layout,
            } => {
                let bytes = read_region(&image(self, live, images, &r.image)?, r)?;
                let row = self.row_bytes(r);
                let b = &live.buffers[buffer];
                for ((at, n), chunk) in rows(layout, r, row)
                    .into_iter()
                    .zip(bytes.chunks(row.max(1)))
                {
                    b.write(at, &chunk[..n.min(chunk.len())]);
                }
            }
            CopyPlan::Images { from, to } => {
                let bytes = read_region(&image(self, live, images, &from.image)?, from)?;
                write_region(image(self, live, images, &to.image)?, to, &bytes)?;
            }
        }
        Ok(())
    }

    /// Copies of the textures and samplers bound to `program`'s slots (for
    /// a debugging session that outlives the render).
    fn owned_textures(
        &self,
        live: &Live,
        program: &Program,
        bindings: &BTreeMap<(u32, u32), Resource>,
        label: &str,
        sampled: &BTreeMap<String, Texture>,
    ) -> Result<Option<OwnedTextures>, RuntimeError> {
        if program.textures.is_empty() && program.samplers.is_empty() {
            return Ok(None);
        }
        let (textures, samplers) = self.bound_textures(live, program, bindings, sampled);
        OwnedTextures::copy(&textures, &samplers)
            .map(Some)
            .map_err(|e| RuntimeError::Render {
                message: format!("{label}: {}", e.0),
            })
    }

    /// The texture unit for `program`'s texture and sampler slots.
    fn texture_unit<'s>(
        &'s self,
        live: &'s Live,
        program: &Program,
        bindings: &BTreeMap<(u32, u32), Resource>,
        label: &str,
        sampled: &'s BTreeMap<String, Texture>,
    ) -> Result<Option<TextureBindings<'s>>, RuntimeError> {
        if program.textures.is_empty() && program.samplers.is_empty() {
            return Ok(None);
        }
        let (textures, samplers) = self.bound_textures(live, program, bindings, sampled);
        TextureBindings::new(&program.textures, &program.samplers, &textures, &samplers)
            .map(Some)
            .map_err(|e| RuntimeError::Render {
                message: format!("{label}: {}", e.0),
            })
    }

    /// The textures and samplers `bindings` puts in `program`'s slots, in
    /// slot order (every slot is bound: checked at load).
    fn bound_textures<'s>(
        &'s self,
        live: &'s Live,
        program: &Program,
        bindings: &BTreeMap<(u32, u32), Resource>,
        sampled: &'s BTreeMap<String, Texture>,
    ) -> (Vec<BoundTexture<'s>>, Vec<&'s crate::texture::Sampler>) {
        let mut textures = Vec::new();
        for slot in &program.textures {
            match bindings.get(&slot.binding) {
                Some(Resource::Texture { name, view }) => textures.push(BoundTexture {
                    texture: live.texture(self, name),
                    view: *view,
                }),
                Some(Resource::Target(t)) => textures.push(BoundTexture::whole(&sampled[t])),
                _ => unreachable!("checked at load"),
            }
        }
        let mut samplers = Vec::new();
        for slot in &program.samplers {
            match bindings.get(&slot.binding) {
                Some(Resource::Sampler(s)) => samplers.push(&self.samplers[s]),
                _ => unreachable!("checked at load"),
            }
        }
        (textures, samplers)
    }
}

/// Entries `a` and `b` of `m` trade places (where `m` has both; checked
/// at load: a pair is of one kind).
pub fn swap_entries<T>(m: &mut BTreeMap<String, T>, a: &str, b: &str) {
    if !(m.contains_key(a) && m.contains_key(b)) {
        return;
    }
    if let (Some(x), Some(y)) = (m.remove(a), m.remove(b)) {
        m.insert(a.to_string(), y);
        m.insert(b.to_string(), x);
    }
}

/// What a draw draws: its vertices (or indices), instances and base vertex.
struct DrawCounts {
    vertices: std::ops::Range<u32>,
    instances: std::ops::Range<u32>,
    base_vertex: i32,
}

/// `plan`'s counts: its own, or for an indirect draw those in its buffer,
/// validated as WebGPU validates indirect draws; `Err`: why the draw is
/// skipped (a no-op, as on a WebGPU device).
fn draw_counts(scene: &Scene, live: &Live, plan: &DrawPlan) -> Result<DrawCounts, String> {
    let Some(ind) = &plan.indirect else {
        return Ok(DrawCounts {
            vertices: plan.vertices.clone(),
            instances: plan.first_instance..plan.first_instance.saturating_add(plan.instances),
            base_vertex: plan.base_vertex,
        });
    };
    // Checked at load: whole words inside the buffer.
    let bytes = live.buffers[&ind.buffer].bytes();
    let word = |k: u64| {
        let at = (ind.offset + 4 * k) as usize;
        u32::from_le_bytes([bytes[at], bytes[at + 1], bytes[at + 2], bytes[at + 3]])
    };
    let (count, instance_count, first, base_vertex, first_instance) = if ind.indexed {
        (word(0), word(1), word(2), word(3) as i32, word(4))
    } else {
        (word(0), word(1), word(2), 0, word(3))
    };
    let what = if ind.indexed { "indices" } else { "vertices" };
    if first_instance != 0 && scene.desc.indirect_first_instance != Some(true) {
        return Err(format!(
            "indirect first instance {first_instance}: without the indirect-first-instance feature (`indirect-first-instance = true`) a draw must start at instance 0"
        ));
    }
    let end = u64::from(first) + u64::from(count);
    if let Some(m) = &plan.mesh {
        let mb = &scene.meshes[m];
        let available = if ind.indexed {
            mb.index_count
        } else {
            mb.vertex_count
        };
        if end > u64::from(available) {
            return Err(format!(
                "indirect {what} {first}..{end} reach past the mesh's {available} {what}"
            ));
        }
    }
    if let Some(b) = &plan.instance_buffer {
        let stride = plan
            .pipeline_state
            .vertex_buffers
            .last()
            .map_or(0, |l| l.array_stride);
        let elements = match stride {
            0 => u64::MAX,
            s => live.buffers[b].len() as u64 / s,
        };
        if u64::from(first_instance) + u64::from(instance_count) > elements {
            return Err(format!(
                "indirect instance count {instance_count} reaches past the {elements} elements of instance buffer `{b}`"
            ));
        }
    }
    let end = u32::try_from(end).map_err(|_| format!("indirect {what} past 2^32"))?;
    Ok(DrawCounts {
        vertices: first..end,
        instances: first_instance..first_instance.saturating_add(instance_count),
        base_vertex,
    })
}

/// A target's contents as a sampleable texture.
fn target_texture(image: &TargetImage) -> Result<Texture, RuntimeError> {
    let err = |e: crate::texture::TextureError| RuntimeError::Render { message: e.0 };
    match image {
        TargetImage::Color(c) => {
            let c = c.resolve()?;
            Texture::from_bytes(
                c.format().texture_format(),
                Extent3d {
                    width: c.width(),
                    height: c.height(),
                    depth_or_array_layers: 1,
                },
                TextureDimension::D2,
                c.bytes(),
            )
            .map_err(err)
        }
        TargetImage::Depth(d) => {
            let bytes: Vec<u8> = d
                .depth()
                .iter()
                .step_by(d.samples() as usize)
                .flat_map(|z| z.to_le_bytes())
                .collect();
            Texture::from_bytes(
                TextureFormat::Depth32Float,
                Extent3d {
                    width: d.width(),
                    height: d.height(),
                    depth_or_array_layers: 1,
                },
                TextureDimension::D2,
                &bytes,
            )
            .map_err(err)
        }
    }
}
