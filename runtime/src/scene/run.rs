//! Loading and drawing a scene: [`Scene::load`] parses the file, builds
//! every mesh, texture, sampler and buffer, compiles every shader and
//! checks every binding, so that all mistakes are reported (at their line)
//! before anything is drawn; [`Scene::render`] then runs the passes in
//! order and returns the targets.

use super::file::{
    self, Address, BlendDesc, BlendPreset, DrawDesc, MeshDesc, SamplerDesc, SceneFile, Spanned,
    TextureDesc,
};
use super::mesh::Mesh;
use super::uniform::{pack, Context};
use crate::error::RuntimeError;
use crate::render::attachment::{ColorAttachment, DepthStencilAttachment};
use crate::render::bind::{BindGroups, GpuBuffer};
use crate::render::capture::{Captured, DrawHooks, OwnedTextures, WarpRunner};
use crate::render::input_assembly::{VertexBufferBinding, VertexBufferLayout};
use crate::render::{
    self, DrawCall, DrawReport, Framebuffer, IndexBuffer, PassState, RenderOptions, RenderPipeline,
};
use crate::texture::{BoundTexture, Sampler, Texture, TextureBindings};
use std::collections::BTreeMap;
use std::path::{Path, PathBuf};
use std::sync::Arc;
use wgpu_types::{
    BlendComponent, BlendFactor, BlendOperation, BlendState, ColorTargetState, ColorWrites,
    DepthBiasState, DepthStencilState, Extent3d, FilterMode, IndexFormat, MipmapFilterMode,
    MultisampleState, PrimitiveState, StencilFaceState, StencilState, TextureDimension,
    TextureFormat,
};
use wgsim_compiler::{compile, CompileOptions, ShaderModule};
use wgsim_vm::bytecode::Program;
use wgsim_vm::texture::{NoTextures, TextureUnit};

/// Settings of a scene run that the command line can override.
#[derive(Clone, Copy, Debug, Default)]
pub struct SceneOptions {
    /// Target size for targets without their own (`--size`).
    pub size: Option<[u32; 2]>,
    pub render: RenderOptions,
    /// Samples per pixel of every render target (`--samples`), overriding
    /// the scene.
    pub samples: Option<u32>,
    /// Filtering of every non-comparison sampler (`--filter`), overriding
    /// the scene.
    pub filter: Option<FilterSetting>,
    /// Sub-pixel bits (`--subpixel-bits`), overriding the scene's (which
    /// overrides `render.subpixel_bits`).
    pub subpixel_bits: Option<crate::raster::SubpixelBits>,
    /// Affine interpolation (`--interpolation`), overriding the scene.
    pub affine: Option<bool>,
    /// Math precision (`--precision`), overriding the scene.
    pub precision: Option<wgsim_vm::precision::Precision>,
    /// Flushing denormals (`--flush-denormals`), overriding the scene.
    pub flush_denormals: Option<bool>,
    /// The shading technique (`--shading`) of draws that offer several,
    /// overriding the scene.
    pub shading: Option<ShadingTechnique>,
}

/// How a lit surface is shaded: the per-pixel cost of lighting against
/// its smoothness. A draw names the entry points of each technique it
/// offers (`techniques` in the scene file); the scene's `shading` (or
/// `--shading`) picks one for every such draw.
#[derive(Clone, Copy, Debug, PartialEq, Eq, PartialOrd, Ord, Hash, serde::Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum ShadingTechnique {
    /// One colour per triangle (lighting from the face normal).
    Flat,
    /// Lighting per vertex, colours interpolated.
    Gouraud,
    /// Normals interpolated, lighting per fragment.
    Phong,
}

impl ShadingTechnique {
    /// Every technique, cheapest first.
    pub const ALL: [ShadingTechnique; 3] = [
        ShadingTechnique::Flat,
        ShadingTechnique::Gouraud,
        ShadingTechnique::Phong,
    ];

    /// The name used in scene files and on the command line.
    pub fn name(self) -> &'static str {
        match self {
            ShadingTechnique::Flat => "flat",
            ShadingTechnique::Gouraud => "gouraud",
            ShadingTechnique::Phong => "phong",
        }
    }
}

impl std::fmt::Display for ShadingTechnique {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str(self.name())
    }
}

impl std::str::FromStr for ShadingTechnique {
    type Err = String;

    fn from_str(s: &str) -> Result<ShadingTechnique, String> {
        ShadingTechnique::ALL
            .into_iter()
            .find(|t| t.name() == s)
            .ok_or_else(|| format!("unknown shading technique `{s}` (flat, gouraud, phong)"))
    }
}

/// A texture filtering setting for accuracy studies.
#[derive(Clone, Copy, Debug, PartialEq, Eq, serde::Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum FilterSetting {
    Nearest,
    Bilinear,
    Trilinear,
    /// Trilinear with up to this many anisotropic probes (2 to 16).
    Anisotropic(u16),
}

impl std::str::FromStr for FilterSetting {
    type Err = String;

    fn from_str(s: &str) -> Result<FilterSetting, String> {
        match s {
            "nearest" => Ok(FilterSetting::Nearest),
            "bilinear" => Ok(FilterSetting::Bilinear),
            "trilinear" => Ok(FilterSetting::Trilinear),
            _ => s
                .strip_prefix("aniso")
                .and_then(|n| n.parse::<u16>().ok())
                .filter(|n| (2..=16).contains(n))
                .map(FilterSetting::Anisotropic)
                .ok_or_else(|| {
                    format!(
                        "unknown filter `{s}` (nearest, bilinear, trilinear, aniso2 to aniso16)"
                    )
                }),
        }
    }
}

impl FilterSetting {
    /// `sampler` with this filtering (comparison samplers keep theirs).
    pub fn apply(self, sampler: &mut Sampler) {
        if sampler.compare.is_some() {
            return;
        }
        let (filter, mip, aniso) = match self {
            FilterSetting::Nearest => (FilterMode::Nearest, MipmapFilterMode::Nearest, 1),
            FilterSetting::Bilinear => (FilterMode::Linear, MipmapFilterMode::Nearest, 1),
            FilterSetting::Trilinear => (FilterMode::Linear, MipmapFilterMode::Linear, 1),
            FilterSetting::Anisotropic(n) => (FilterMode::Linear, MipmapFilterMode::Linear, n),
        };
        sampler.mag_filter = filter;
        sampler.min_filter = filter;
        sampler.mipmap_filter = mip;
        sampler.max_anisotropy = aniso;
    }
}

/// A mesh's buffers (the standard layout of [`Mesh::vertex_layout`]).
pub struct MeshBuffers {
    pub vertices: Vec<u8>,
    /// `u32` indices (empty: draw the vertices in order).
    pub indices: Vec<u8>,
    pub index_count: u32,
    pub vertex_count: u32,
    pub layout: VertexBufferLayout,
}

/// A target's declared format, size and sample count.
#[derive(Clone, Copy, Debug)]
pub struct TargetInfo {
    pub format: TextureFormat,
    pub size: [u32; 2],
    pub samples: u32,
    /// A depth or stencil format.
    pub depth: bool,
}

/// What a binding refers to.
#[derive(Clone, Debug, PartialEq, Eq)]
pub enum Resource {
    Buffer(String),
    Texture(String),
    /// A render target sampled as a texture.
    Target(String),
    Sampler(String),
}

/// One draw, compiled and checked.
pub struct DrawPlan {
    /// `shader.wgsl: vs/fs`, for reports.
    pub label: String,
    /// The WGSL file (resolved against the scene's directory) and its source.
    pub shader_path: PathBuf,
    pub shader_source: String,
    pub vertex_entry: String,
    /// `None`: a depth-only draw.
    pub fragment_entry: Option<String>,
    /// The override values the shaders were compiled with.
    pub overrides: BTreeMap<String, f64>,
    pub vertex: Program,
    pub fragment: Option<Program>,
    pub pipeline_state: PipelineState,
    /// The mesh whose vertex and index buffers are drawn.
    pub mesh: Option<String>,
    /// Vertices (or indices, with a mesh that has them) drawn.
    pub vertices: std::ops::Range<u32>,
    pub instances: u32,
    /// `(group, binding) -> resource`.
    pub bindings: BTreeMap<(u32, u32), Resource>,
    pub blend_constant: [f64; 4],
    pub stencil_reference: u32,
}

/// The owned parts of a [`RenderPipeline`].
pub struct PipelineState {
    pub vertex_buffers: Vec<VertexBufferLayout>,
    pub primitive: PrimitiveState,
    pub depth_stencil: Option<DepthStencilState>,
    pub multisample: MultisampleState,
    pub targets: Vec<Option<ColorTargetState>>,
}

/// A loaded scene, ready to draw.
///
/// Everything is resolved and public (read it, do not change it): a second
/// renderer (the conformance side) can draw the same scene from these
/// fields alone.
pub struct Scene {
    /// The scene file, as given.
    pub path: PathBuf,
    pub description: Option<String>,
    /// The parsed file (pass attachments, clear values, viewport, scissor).
    pub desc: SceneFile,
    pub meshes: BTreeMap<String, MeshBuffers>,
    pub textures: BTreeMap<String, Texture>,
    pub samplers: BTreeMap<String, Sampler>,
    pub buffers: BTreeMap<String, Arc<GpuBuffer>>,
    pub targets: BTreeMap<String, TargetInfo>,
    /// Per pass of `desc.passes`, its draws.
    pub passes: Vec<Vec<DrawPlan>>,
    /// The targets the scene writes, in order.
    pub outputs: Vec<String>,
}

/// A finished target.
pub enum TargetImage {
    Color(ColorAttachment),
    Depth(DepthStencilAttachment),
}

impl TargetImage {
    /// Write as PNG (depth as greyscale, 0 black and 1 white).
    pub fn save_png(&self, path: &Path) -> Result<(), RuntimeError> {
        match self {
            TargetImage::Color(c) => c.save_png(path),
            TargetImage::Depth(d) => d.save_png(path),
        }
    }
}

/// What one pass did.
pub struct PassReport {
    pub name: String,
    /// Per draw: its label (`shader.wgsl: vs/fs`) and report.
    pub draws: Vec<(String, DrawReport)>,
}

/// The result of [`Scene::render`].
pub struct SceneOutput {
    pub targets: BTreeMap<String, TargetImage>,
    /// With [`RenderOptions::heat`]: the per-pixel shading counters of the
    /// last pass that has a colour target, summed over its draws, with
    /// its size.
    pub heat: Option<(u32, u32, Vec<crate::render::fragment_processing::PixelHeat>)>,
    /// The targets the scene asks to write, in order.
    pub outputs: Vec<String>,
    pub passes: Vec<PassReport>,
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
/// is recorded in every draw, the vertex in its own draw.
#[derive(Default)]
pub struct SceneHooks<'a> {
    pub pixel: Option<[u32; 2]>,
    pub capture_fragments: bool,
    pub vertex: Option<VertexTarget>,
    pub fragment_runner: Option<&'a dyn WarpRunner>,
}

/// What the hooks recorded in one draw, with copies of the textures its
/// captured warps ran with.
pub struct DrawCapture {
    pub pass: usize,
    pub draw: usize,
    pub captured: Captured,
    pub vertex_textures: Option<OwnedTextures>,
    pub fragment_textures: Option<OwnedTextures>,
}

/// Errors at a place of the scene file.
struct Place<'a> {
    file: &'a str,
    text: &'a str,
}

impl Place<'_> {
    fn at<T>(&self, spanned: &Spanned<T>, message: impl Into<String>) -> RuntimeError {
        let (line, column) = file::line_col(self.text, spanned.span().start);
        RuntimeError::Scene {
            file: self.file.to_string(),
            line,
            column,
            message: message.into(),
        }
    }

    fn whole(&self, message: impl Into<String>) -> RuntimeError {
        RuntimeError::Scene {
            file: self.file.to_string(),
            line: 0,
            column: 0,
            message: message.into(),
        }
    }
}

fn names<T>(map: &BTreeMap<String, T>) -> String {
    if map.is_empty() {
        "none declared".into()
    } else {
        map.keys().cloned().collect::<Vec<_>>().join(", ")
    }
}

impl Scene {
    /// Read, build and check the scene at `path`.
    pub fn load(path: &Path, options: &SceneOptions) -> Result<Scene, RuntimeError> {
        let shown = path.display().to_string();
        let text = std::fs::read_to_string(path).map_err(|e| RuntimeError::Scene {
            file: shown.clone(),
            line: 0,
            column: 0,
            message: format!("cannot read the scene: {e}"),
        })?;
        let dir = path.parent().unwrap_or(Path::new(".")).to_path_buf();
        Scene::from_text(&shown, &text, &dir, options)
    }

    /// Build a scene from its text; relative paths are relative to `dir`.
    pub fn from_text(
        file_name: &str,
        text: &str,
        dir: &Path,
        options: &SceneOptions,
    ) -> Result<Scene, RuntimeError> {
        let place = Place {
            file: file_name,
            text,
        };
        let desc: SceneFile = file::parse(text).map_err(|e| {
            let (line, column) = e
                .span()
                .map(|s| file::line_col(text, s.start))
                .unwrap_or((0, 0));
            RuntimeError::Scene {
                file: file_name.to_string(),
                line,
                column,
                message: e.message().to_string(),
            }
        })?;
        let size = options.size.or(desc.size).unwrap_or([512, 512]);
        if size[0] == 0 || size[1] == 0 || size[0] > 8192 || size[1] > 8192 {
            return Err(place.whole(format!(
                "size {}x{} is not between 1 and 8192 pixels a side",
                size[0], size[1]
            )));
        }
        let aspect = size[0] as f32 / size[1] as f32;
        if let Some(p) = &desc.precision {
            p.parse::<wgsim_vm::precision::Precision>()
                .map_err(|e| place.whole(format!("precision: {e}")))?;
        }
        if let Some(bits) = desc.subpixel_bits {
            if crate::raster::SubpixelBits::new(bits).is_none() {
                return Err(place.whole(format!("subpixel-bits = {bits}: from 4 to 16")));
            }
        }
        let technique = options
            .shading
            .or(desc.shading)
            .unwrap_or(ShadingTechnique::Phong);
        let offers_techniques = desc
            .passes
            .iter()
            .any(|p| p.draws.iter().any(|d| !d.techniques.is_empty()));
        if !offers_techniques && (options.shading.is_some() || desc.shading.is_some()) {
            return Err(place.whole(format!(
                "shading = {technique}: no draw of this scene offers shading techniques (give a draw `techniques`)"
            )));
        }
        let resolve = |name: &str| dir.join(name);

        let mut meshes = BTreeMap::new();
        for (name, m) in &desc.meshes {
            let mesh =
                build_mesh(m, &resolve).map_err(|e| place.whole(format!("mesh `{name}`: {e}")))?;
            let vertices = mesh.vertex_bytes();
            let index_count = mesh.indices.len() as u32;
            meshes.insert(
                name.clone(),
                MeshBuffers {
                    vertex_count: mesh.positions.len() as u32,
                    indices: mesh.index_bytes(),
                    index_count,
                    vertices,
                    layout: Mesh::vertex_layout(),
                },
            );
        }
        let mut textures = BTreeMap::new();
        for (name, t) in &desc.textures {
            if matches!(t, TextureDesc::Array { .. } | TextureDesc::Volume { .. }) {
                continue;
            }
            let texture = build_texture(t, &resolve)
                .map_err(|e| place.whole(format!("texture `{name}`: {e}")))?;
            textures.insert(name.clone(), texture);
        }
        // Stacks of the textures above, as array layers or 3D slices.
        for (name, t) in &desc.textures {
            let (parts, dimension, mips) = match t {
                TextureDesc::Array { layers, mips } => (layers, TextureDimension::D2, *mips),
                TextureDesc::Volume { slices, mips } => (slices, TextureDimension::D3, *mips),
                _ => continue,
            };
            let texture =
                stack_textures(&place, &textures, parts, dimension, mips).map_err(|e| match e {
                    RuntimeError::Scene { message, .. } => {
                        place.whole(format!("texture `{name}`: {message}"))
                    }
                    other => place.whole(format!("texture `{name}`: {other}")),
                })?;
            textures.insert(name.clone(), texture);
        }
        let mut samplers = BTreeMap::new();
        for (name, s) in &desc.samplers {
            let mut sampler = build_sampler(s);
            if let Some(f) = options.filter.or(desc.filter) {
                f.apply(&mut sampler);
            }
            sampler
                .validate()
                .map_err(|e| place.whole(format!("sampler `{name}`: {}", e.0)))?;
            samplers.insert(name.clone(), sampler);
        }
        let ctx = Context {
            cameras: &desc.cameras,
            transforms: &desc.transforms,
            aspect,
        };
        let mut buffers = BTreeMap::new();
        for (name, b) in &desc.buffers {
            let mut bytes =
                pack(&b.fields, &ctx).map_err(|e| place.whole(format!("buffer `{name}`: {e}")))?;
            if let Some(size) = b.size {
                if (size as usize) < bytes.len() {
                    return Err(place.whole(format!(
                        "buffer `{name}`: size {size} is smaller than its {} bytes of fields",
                        bytes.len()
                    )));
                }
                bytes.resize(size as usize, 0);
            }
            if bytes.is_empty() {
                return Err(place.whole(format!("buffer `{name}` has neither fields nor a size")));
            }
            buffers.insert(name.clone(), Arc::new(GpuBuffer::new(&bytes)));
        }
        let mut targets = BTreeMap::new();
        for (name, t) in &desc.targets {
            let depth = t.format.is_depth_stencil_format();
            let info = TargetInfo {
                format: t.format,
                size: t.size.unwrap_or(size),
                samples: options.samples.or(desc.samples).unwrap_or(t.samples),
                depth,
            };
            // Creating one checks the format and size.
            let check = if depth {
                DepthStencilAttachment::new(t.format, 1, 1, info.samples).map(|_| ())
            } else {
                ColorAttachment::new(t.format, 1, 1, info.samples).map(|_| ())
            };
            check.map_err(|e| place.whole(format!("target `{name}`: {e}")))?;
            targets.insert(name.clone(), info);
        }

        let mut scene = Scene {
            path: PathBuf::from(file_name),
            description: desc.description.clone(),
            meshes,
            textures,
            samplers,
            buffers,
            targets,
            passes: Vec::new(),
            outputs: Vec::new(),
            desc: desc.clone(),
        };
        let mut modules: BTreeMap<PathBuf, ShaderModule> = BTreeMap::new();
        for (p, pass) in desc.passes.iter().enumerate() {
            let mut plans = Vec::new();
            let colors: Vec<TargetInfo> = pass
                .color
                .iter()
                .map(|c| scene.target_info(&place, &c.target, false))
                .collect::<Result<_, _>>()?;
            let depth = match &pass.depth {
                Some(d) => Some(scene.target_info(&place, &d.target, true)?),
                None => None,
            };
            let first = colors.first().copied().or(depth);
            let Some(first) = first else {
                return Err(place.whole(format!("pass {p} has no attachments")));
            };
            for (c, info) in pass.color.iter().zip(&colors) {
                if (info.size, info.samples) != (first.size, first.samples) {
                    return Err(place.at(
                        &c.target,
                        "the pass's attachments differ in size or sample count",
                    ));
                }
                if let Some(r) = &c.resolve {
                    let ri = scene.target_info(&place, r, false)?;
                    if ri.samples != 1 || ri.size != info.size || ri.format != info.format {
                        return Err(place.at(
                            r,
                            "a resolve target must be single-sampled, of the same size and format",
                        ));
                    }
                }
            }
            for (d, draw) in pass.draws.iter().enumerate() {
                let plan = scene.plan_draw(
                    &place,
                    dir,
                    &mut modules,
                    draw,
                    technique,
                    (p, d),
                    &colors,
                    depth,
                    first.samples,
                )?;
                plans.push(plan);
            }
            // Render-to-texture hazards: a pass may not sample its own attachments.
            for plan in &plans {
                for res in plan.bindings.values() {
                    if let Resource::Target(t) = res {
                        let own = pass.color.iter().any(|c| c.target.get_ref() == t)
                            || pass.depth.as_ref().is_some_and(|d| d.target.get_ref() == t);
                        if own {
                            let message =
                                format!("pass {p} samples target `{t}` while rendering into it");
                            let bound = pass
                                .draws
                                .iter()
                                .flat_map(|d| d.bind.values())
                                .find(|v| v.get_ref() == t);
                            return Err(match bound {
                                Some(v) => place.at(v, message),
                                None => place.whole(message),
                            });
                        }
                    }
                }
            }
            scene.passes.push(plans);
        }
        scene.outputs = if desc.output.is_empty() {
            desc.passes
                .last()
                .and_then(|p| {
                    p.color
                        .first()
                        .map(|c| c.resolve.as_ref().unwrap_or(&c.target).get_ref().clone())
                })
                .into_iter()
                .collect()
        } else {
            let mut out = Vec::new();
            for o in &desc.output {
                if !scene.targets.contains_key(o.get_ref()) {
                    return Err(place.at(
                        o,
                        format!(
                            "no target named `{}` (targets: {})",
                            o.get_ref(),
                            names(&scene.targets)
                        ),
                    ));
                }
                out.push(o.get_ref().clone());
            }
            out
        };
        if scene.outputs.is_empty() {
            return Err(place.whole(
                "the scene draws nothing to write (no pass with a colour target and no `output`)",
            ));
        }
        Ok(scene)
    }

    fn target_info(
        &self,
        place: &Place,
        name: &Spanned<String>,
        depth: bool,
    ) -> Result<TargetInfo, RuntimeError> {
        let info = self.targets.get(name.get_ref()).ok_or_else(|| {
            place.at(
                name,
                format!(
                    "no target named `{}` (targets: {})",
                    name.get_ref(),
                    names(&self.targets)
                ),
            )
        })?;
        if info.depth != depth {
            return Err(place.at(
                name,
                format!(
                    "target `{}` is {:?}: not a {} format",
                    name.get_ref(),
                    info.format,
                    if depth { "depth-stencil" } else { "colour" }
                ),
            ));
        }
        Ok(*info)
    }

    #[allow(clippy::too_many_arguments)]
    fn plan_draw(
        &self,
        place: &Place,
        dir: &Path,
        modules: &mut BTreeMap<PathBuf, ShaderModule>,
        draw: &DrawDesc,
        technique: ShadingTechnique,
        (p, d): (usize, usize),
        colors: &[TargetInfo],
        depth: Option<TargetInfo>,
        samples: u32,
    ) -> Result<DrawPlan, RuntimeError> {
        let shader_path = dir.join(draw.shader.get_ref());
        if !modules.contains_key(&shader_path) {
            let source = std::fs::read_to_string(&shader_path).map_err(|e| {
                place.at(
                    &draw.shader,
                    format!("cannot read {}: {e}", shader_path.display()),
                )
            })?;
            let module = ShaderModule::parse(&shader_path.display().to_string(), &source)
                .map_err(|diag| place.at(&draw.shader, diag.to_string()))?;
            modules.insert(shader_path.clone(), module);
        }
        let module = &modules[&shader_path];
        let shader_source = module.source().to_string();
        let pick =
            |stage, wanted: Option<&String>, what: &str| -> Result<Option<String>, RuntimeError> {
                let all: Vec<String> = module
                    .entry_points()
                    .into_iter()
                    .filter(|(_, s)| *s == stage)
                    .map(|(n, _)| n)
                    .collect();
                match wanted {
                    Some(w) if all.contains(w) => Ok(Some(w.clone())),
                    Some(w) => Err(place.at(
                        &draw.shader,
                        format!(
                            "{what} entry point `{w}` not found (found: {})",
                            all.join(", ")
                        ),
                    )),
                    None if all.len() == 1 => Ok(Some(all[0].clone())),
                    None if all.is_empty() => Ok(None),
                    None => Err(place.at(
                        &draw.shader,
                        format!(
                            "several {what} entry points ({}): name one with {what}-entry",
                            all.join(", ")
                        ),
                    )),
                }
            };
        let (vertex_entry, fragment_entry) = if draw.techniques.is_empty() {
            (draw.vertex_entry.as_ref(), draw.fragment_entry.as_ref())
        } else {
            let t = draw.techniques.get(&technique).ok_or_else(|| {
                let offered: Vec<&str> = draw.techniques.keys().map(|t| t.name()).collect();
                place.at(
                    &draw.shader,
                    format!(
                        "this draw has no `{technique}` shading technique (it offers {})",
                        offered.join(", ")
                    ),
                )
            })?;
            (
                t.vertex_entry.as_ref().or(draw.vertex_entry.as_ref()),
                t.fragment_entry.as_ref().or(draw.fragment_entry.as_ref()),
            )
        };
        let vs = pick(wgsim_vm::bytecode::Stage::Vertex, vertex_entry, "vertex")?
            .ok_or_else(|| place.at(&draw.shader, "the shader has no @vertex entry point"))?;
        let fs = pick(
            wgsim_vm::bytecode::Stage::Fragment,
            fragment_entry,
            "fragment",
        )?;
        let options = CompileOptions {
            overrides: draw
                .overrides
                .iter()
                .map(|(k, v)| (k.clone(), *v))
                .collect(),
            ..CompileOptions::default()
        };
        let compile_one = |entry: &str| {
            compile(module, Some(entry), &options)
                .map_err(|diag| place.at(&draw.shader, diag.to_string()))
        };
        let vertex = compile_one(&vs)?;
        let fragment = match &fs {
            Some(f) if !colors.is_empty() => Some(compile_one(f)?),
            _ => None,
        };
        let label = format!(
            "{}: {}{}",
            draw.shader.get_ref(),
            vs,
            fs.as_ref()
                .filter(|_| fragment.is_some())
                .map(|f| format!("/{f}"))
                .unwrap_or_default()
        );
        let (mesh, vertices) = match &draw.mesh {
            Some(m) => {
                let buffers = self.meshes.get(m.get_ref()).ok_or_else(|| {
                    place.at(
                        m,
                        format!(
                            "no mesh named `{}` (meshes: {})",
                            m.get_ref(),
                            names(&self.meshes)
                        ),
                    )
                })?;
                let count = if buffers.index_count > 0 {
                    buffers.index_count
                } else {
                    buffers.vertex_count
                };
                (
                    Some(m.get_ref().clone()),
                    0..draw.vertices.unwrap_or(count).min(count),
                )
            }
            None => (None, 0..draw.vertices.unwrap_or(3)),
        };
        let mut bindings = BTreeMap::new();
        for (key, value) in &draw.bind {
            let (g, b) = key
                .split_once(':')
                .and_then(|(g, b)| {
                    Some((g.trim().parse::<u32>().ok()?, b.trim().parse::<u32>().ok()?))
                })
                .ok_or_else(|| place.at(value, format!("binding `{key}` is not GROUP:BINDING")))?;
            let name = value.get_ref();
            let res = if self.buffers.contains_key(name) {
                Resource::Buffer(name.clone())
            } else if self.textures.contains_key(name) {
                Resource::Texture(name.clone())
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
        // Every binding the shaders declare must be bound, with the right kind.
        for program in std::iter::once(&vertex).chain(fragment.as_ref()) {
            for slot in &program.memories {
                if let Some(key) = slot.binding {
                    match bindings.get(&key) {
                        Some(Resource::Buffer(_)) => {}
                        Some(other) => {
                            return Err(place.at(&draw.shader, format!(
                                "@group({}) @binding({}) `{}: {}` needs a buffer, but the scene binds {other:?}",
                                key.0, key.1, slot.name, slot.type_name
                            )))
                        }
                        None => {
                            return Err(place.at(&draw.shader, format!(
                                "the shader needs @group({}) @binding({}) `{}: {}`, but the draw binds nothing there (add it to `bind`)",
                                key.0, key.1, slot.name, slot.type_name
                            )))
                        }
                    }
                }
            }
            for slot in &program.textures {
                match bindings.get(&slot.binding) {
                    Some(Resource::Texture(_) | Resource::Target(_)) => {}
                    _ => {
                        return Err(place.at(&draw.shader, format!(
                            "the shader needs texture @group({}) @binding({}) `{}: {}`, but the draw binds no texture or target there",
                            slot.binding.0, slot.binding.1, slot.name, slot.type_name
                        )))
                    }
                }
            }
            for slot in &program.samplers {
                match bindings.get(&slot.binding) {
                    Some(Resource::Sampler(_)) => {}
                    _ => {
                        return Err(place.at(&draw.shader, format!(
                            "the shader needs sampler @group({}) @binding({}) `{}`, but the draw binds no sampler there",
                            slot.binding.0, slot.binding.1, slot.name
                        )))
                    }
                }
            }
        }
        let blend = draw.blend.map(blend_state);
        let write_mask = match &draw.write_mask {
            None => ColorWrites::ALL,
            Some(m) => parse_write_mask(m).ok_or_else(|| {
                place.at(
                    &draw.shader,
                    format!("write-mask `{m}`: use letters of \"rgba\""),
                )
            })?,
        };
        let targets = colors
            .iter()
            .map(|c| {
                Some(ColorTargetState {
                    format: c.format,
                    blend,
                    write_mask,
                })
            })
            .collect();
        let depth_stencil = depth.map(|dt| {
            let stencil = draw.stencil.as_ref().map(|s| {
                let face = |f: &file::StencilFaceDesc| StencilFaceState {
                    compare: f.compare,
                    fail_op: f.fail,
                    depth_fail_op: f.depth_fail,
                    pass_op: f.pass,
                };
                StencilState {
                    front: face(&s.front),
                    back: face(s.back.as_ref().unwrap_or(&s.front)),
                    read_mask: s.read_mask,
                    write_mask: s.write_mask,
                }
            });
            DepthStencilState {
                format: dt.format,
                depth_write_enabled: Some(draw.depth_compare.is_some() && draw.depth_write),
                depth_compare: draw.depth_compare,
                stencil: stencil.unwrap_or_default(),
                bias: draw
                    .depth_bias
                    .map(|b| DepthBiasState {
                        constant: b.constant,
                        slope_scale: b.slope_scale,
                        clamp: b.clamp,
                    })
                    .unwrap_or_default(),
            }
        });
        let pipeline_state = PipelineState {
            vertex_buffers: mesh
                .as_ref()
                .map(|m| vec![self.meshes[m].layout.clone()])
                .unwrap_or_default(),
            primitive: PrimitiveState {
                topology: draw.topology,
                strip_index_format: draw.strip_index_format.or_else(|| {
                    let strip = matches!(
                        draw.topology,
                        wgpu_types::PrimitiveTopology::LineStrip
                            | wgpu_types::PrimitiveTopology::TriangleStrip
                    );
                    (strip && mesh.is_some()).then_some(IndexFormat::Uint32)
                }),
                front_face: draw.front_face,
                cull_mode: draw.cull,
                ..PrimitiveState::default()
            },
            depth_stencil,
            multisample: MultisampleState {
                count: samples,
                mask: !0,
                alpha_to_coverage_enabled: draw.alpha_to_coverage,
            },
            targets,
        };
        let _ = (p, d);
        // The mesh's vertex formats must suit the shader's inputs (reported
        // here, at the draw, rather than when the pass runs).
        crate::render::input_assembly::VertexInput::new(&vertex, &pipeline_state.vertex_buffers)
            .map_err(|e| match &draw.mesh {
                Some(m) => place.at(m, format!("mesh `{}` cannot feed `{vs}`: {e}", m.get_ref())),
                None => place.at(
                    &draw.shader,
                    format!("`{vs}` reads vertex attributes but the draw has no mesh: {e}"),
                ),
            })?;
        Ok(DrawPlan {
            label,
            shader_path: shader_path.clone(),
            shader_source,
            vertex_entry: vs.clone(),
            fragment_entry: fs.clone().filter(|_| fragment.is_some()),
            overrides: draw.overrides.clone(),
            vertex,
            fragment,
            pipeline_state,
            mesh,
            vertices,
            instances: draw.instances,
            bindings,
            blend_constant: draw.blend_constant,
            stencil_reference: draw.stencil.as_ref().map_or(0, |s| s.reference),
        })
    }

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
        let mut images: BTreeMap<String, TargetImage> = BTreeMap::new();
        for (name, info) in &self.targets {
            let [w, h] = info.size;
            let image = if info.depth {
                TargetImage::Depth(DepthStencilAttachment::new(
                    info.format,
                    w,
                    h,
                    info.samples,
                )?)
            } else {
                TargetImage::Color(ColorAttachment::new(info.format, w, h, info.samples)?)
            };
            images.insert(name.clone(), image);
        }
        // Targets sampled by later passes, as textures (made when needed).
        let mut sampled: BTreeMap<String, Texture> = BTreeMap::new();
        let mut reports = Vec::new();
        let mut heat = None;
        for (p, (pass, plans)) in self.desc.passes.iter().zip(&self.passes).enumerate() {
            let pass_name = pass.name.clone().unwrap_or_else(|| format!("pass {p}"));
            // Targets this pass samples, converted from their latest contents.
            for plan in plans {
                for res in plan.bindings.values() {
                    if let Resource::Target(t) = res {
                        sampled.insert(t.clone(), target_texture(&images[t])?);
                    }
                }
            }
            // Take this pass's attachments out of the map.
            let mut colors: Vec<ColorAttachment> = Vec::new();
            for c in &pass.color {
                let Some(TargetImage::Color(mut att)) = images.remove(c.target.get_ref()) else {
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
                    if d.clear.is_some() || d.stencil_clear.is_some() {
                        let keep_depth = att.depth().first().copied().unwrap_or(1.0);
                        att.clear(d.clear.unwrap_or(keep_depth), d.stencil_clear.unwrap_or(0))?;
                    }
                    Some(att)
                }
                None => None,
            };
            let mut draws = Vec::new();
            let mut pass_heat: Option<Vec<crate::render::fragment_processing::PixelHeat>> = None;
            for (d, plan) in plans.iter().enumerate() {
                let draw_hooks = DrawHooks {
                    pixel: hooks.pixel,
                    capture_fragments: hooks.capture_fragments,
                    vertex: hooks
                        .vertex
                        .filter(|v| (v.pass, v.draw) == (p, d))
                        .map(|v| (v.index, v.instance)),
                    fragment_runner: hooks.fragment_runner,
                    ..DrawHooks::none()
                };
                let mut report = self.run_draw(
                    plan,
                    pass,
                    (&mut colors, depth.as_mut()),
                    &sampled,
                    options,
                    &draw_hooks,
                )?;
                let mut captured = draw_hooks.take();
                if !captured.fragments.is_empty() || captured.vertex.is_some() {
                    for f in &mut captured.fragments {
                        (f.record.pass, f.record.draw) = (p, d);
                    }
                    let owned = |program: Option<&Program>, wanted: bool| match program {
                        Some(program) if wanted => self.owned_textures(program, plan, &sampled),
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
            // Resolve and put the attachments back.
            for (c, att) in pass.color.iter().zip(colors) {
                if let Some(r) = &c.resolve {
                    images.insert(r.get_ref().clone(), TargetImage::Color(att.resolve()?));
                }
                images.insert(c.target.get_ref().clone(), TargetImage::Color(att));
            }
            if let (Some(d), Some(att)) = (&pass.depth, depth) {
                images.insert(d.target.get_ref().clone(), TargetImage::Depth(att));
            }
            reports.push(PassReport {
                name: pass_name,
                draws,
            });
        }
        let out = SceneOutput {
            heat,
            targets: images,
            outputs: self.outputs.clone(),
            passes: reports,
        };
        Ok((out, captures))
    }

    fn run_draw(
        &self,
        plan: &DrawPlan,
        pass: &file::PassDesc,
        (colors, depth): (&mut [ColorAttachment], Option<&mut DepthStencilAttachment>),
        sampled: &BTreeMap<String, Texture>,
        options: &SceneOptions,
        hooks: &DrawHooks,
    ) -> Result<DrawReport, RuntimeError> {
        let mut groups = BindGroups::new();
        for (&(g, b), res) in &plan.bindings {
            if let Resource::Buffer(name) = res {
                groups.bind_buffer(g, b, self.buffers[name].clone());
            }
        }
        let vertex_units = self.texture_unit(&plan.vertex, plan, sampled)?;
        let fragment_units = match &plan.fragment {
            Some(f) => Some(self.texture_unit(f, plan, sampled)?),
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
        let (buffers, index_buffer) = match &plan.mesh {
            Some(m) => {
                let mb = &self.meshes[m];
                let ib = (mb.index_count > 0).then(|| IndexBuffer {
                    format: IndexFormat::Uint32,
                    data: &mb.indices,
                    offset: 0,
                    base_vertex: 0,
                });
                (
                    vec![VertexBufferBinding {
                        data: &mb.vertices,
                        offset: 0,
                    }],
                    ib,
                )
            }
            None => (Vec::new(), None),
        };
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
            vertices: plan.vertices.clone(),
            instances: 0..plan.instances,
            index_buffer,
            vertex_buffers: &buffers,
            bind_groups: &groups,
            vertex_textures,
            fragment_textures,
        };
        let state = PassState {
            viewport: pass.viewport.map(|v| crate::raster::viewport::Viewport {
                x: v.x,
                y: v.y,
                width: v.width,
                height: v.height,
                min_depth: v.min_depth,
                max_depth: v.max_depth,
            }),
            scissor: pass
                .scissor
                .map(|[x, y, width, height]| crate::raster::Rect {
                    x,
                    y,
                    width,
                    height,
                }),
            blend_constant: plan.blend_constant,
            stencil_reference: plan.stencil_reference,
        };
        let mut fb = Framebuffer {
            colors: colors.iter_mut().map(Some).collect(),
            depth_stencil: depth,
        };
        let mut render_options = options.render;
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
        render::draw_with(&pipeline, &call, &state, &mut fb, &render_options, hooks).map_err(|e| {
            RuntimeError::Render {
                message: format!("{}: {e}", plan.label),
            }
        })
    }

    /// Copies of the textures and samplers bound to `program`'s slots (for
    /// a debugging session that outlives the render).
    fn owned_textures(
        &self,
        program: &Program,
        plan: &DrawPlan,
        sampled: &BTreeMap<String, Texture>,
    ) -> Result<Option<OwnedTextures>, RuntimeError> {
        if program.textures.is_empty() && program.samplers.is_empty() {
            return Ok(None);
        }
        let mut textures = Vec::new();
        for slot in &program.textures {
            match plan.bindings.get(&slot.binding) {
                Some(Resource::Texture(t)) => textures.push(&self.textures[t]),
                Some(Resource::Target(t)) => textures.push(&sampled[t]),
                _ => unreachable!("checked at load"),
            }
        }
        let mut samplers = Vec::new();
        for slot in &program.samplers {
            match plan.bindings.get(&slot.binding) {
                Some(Resource::Sampler(s)) => samplers.push(&self.samplers[s]),
                _ => unreachable!("checked at load"),
            }
        }
        OwnedTextures::copy(&textures, &samplers)
            .map(Some)
            .map_err(|e| RuntimeError::Render {
                message: format!("{}: {}", plan.label, e.0),
            })
    }

    /// The texture unit for `program`'s texture and sampler slots.
    fn texture_unit<'s>(
        &'s self,
        program: &Program,
        plan: &DrawPlan,
        sampled: &'s BTreeMap<String, Texture>,
    ) -> Result<Option<TextureBindings<'s>>, RuntimeError> {
        if program.textures.is_empty() && program.samplers.is_empty() {
            return Ok(None);
        }
        let mut textures = Vec::new();
        for slot in &program.textures {
            let texture = match plan.bindings.get(&slot.binding) {
                Some(Resource::Texture(t)) => &self.textures[t],
                Some(Resource::Target(t)) => &sampled[t],
                _ => unreachable!("checked at load"),
            };
            textures.push(BoundTexture::whole(texture));
        }
        let mut samplers = Vec::new();
        for slot in &program.samplers {
            match plan.bindings.get(&slot.binding) {
                Some(Resource::Sampler(s)) => samplers.push(&self.samplers[s]),
                _ => unreachable!("checked at load"),
            }
        }
        TextureBindings::new(&program.textures, &program.samplers, &textures, &samplers)
            .map(Some)
            .map_err(|e| RuntimeError::Render {
                message: format!("{}: {}", plan.label, e.0),
            })
    }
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

fn build_mesh(m: &MeshDesc, resolve: &dyn Fn(&str) -> PathBuf) -> Result<Mesh, String> {
    let r = match m {
        MeshDesc::Cube { size } => Mesh::cube(*size),
        MeshDesc::Sphere {
            radius,
            segments,
            rings,
        } => Mesh::sphere(*radius, *segments, *rings),
        MeshDesc::Plane { size, subdivisions } => Mesh::plane(*size, *subdivisions),
        MeshDesc::Torus {
            major,
            minor,
            segments,
            sides,
        } => Mesh::torus(*major, *minor, *segments, *sides),
        MeshDesc::Quad {} => Ok(Mesh::quad()),
        MeshDesc::Obj { file } => Mesh::load_obj(&resolve(file)),
        MeshDesc::Inline {
            positions,
            normals,
            uvs,
            indices,
        } => {
            let n = positions.len();
            if normals.as_ref().is_some_and(|v| v.len() != n)
                || uvs.as_ref().is_some_and(|v| v.len() != n)
            {
                return Err(format!("normals and uvs need one entry per position ({n})"));
            }
            if let Some(bad) = indices.iter().flatten().find(|&&i| i as usize >= n) {
                return Err(format!("index {bad} is past the {n} positions"));
            }
            let mut mesh = Mesh {
                positions: positions.clone(),
                normals: normals.clone().unwrap_or_else(|| vec![[0.0, 0.0, 1.0]; n]),
                uvs: uvs.clone().unwrap_or_else(|| vec![[0.0; 2]; n]),
                tangents: vec![[1.0, 0.0, 0.0, 1.0]; n],
                indices: indices.clone().unwrap_or_default(),
            };
            if !mesh.indices.is_empty() && uvs.is_some() {
                mesh.compute_tangents();
            }
            Ok(mesh)
        }
    };
    r.map_err(|e| e.to_string())
}

fn build_texture(t: &TextureDesc, resolve: &dyn Fn(&str) -> PathBuf) -> Result<Texture, String> {
    let (texture, mips) = match t {
        TextureDesc::Checker {
            size,
            cells,
            colors,
            mips,
        } => (Texture::checker(*size, *cells, colors[0], colors[1]), *mips),
        TextureDesc::Noise {
            size,
            seed,
            octaves,
            mips,
        } => (Texture::noise(*size, *seed, *octaves), *mips),
        TextureDesc::File { file, srgb, mips } => {
            (Texture::from_image(resolve(file), *srgb), *mips)
        }
        TextureDesc::Sky { size, mips } => (Texture::sky_cube(*size, [0.4, 0.7, 0.6]), *mips),
        TextureDesc::Array { .. } | TextureDesc::Volume { .. } => {
            unreachable!("stacks are built after the textures they stack")
        }
    };
    let mut texture = texture.map_err(|e| e.0)?;
    if mips {
        texture.generate_mips().map_err(|e| e.0)?;
    }
    Ok(texture)
}

/// `parts` (2D single-layer textures of one size and format) as the layers
/// of a 2D array or the slices of a 3D texture.
fn stack_textures(
    place: &Place,
    textures: &BTreeMap<String, Texture>,
    parts: &[String],
    dimension: TextureDimension,
    mips: bool,
) -> Result<Texture, RuntimeError> {
    let err = |e: crate::texture::TextureError| RuntimeError::Render { message: e.0 };
    let mut first: Option<&Texture> = None;
    let mut bytes = Vec::new();
    for part in parts {
        let t = textures.get(part).ok_or_else(|| {
            place.whole(format!(
                "no 2D texture named `{part}` (textures: {})",
                names(textures)
            ))
        })?;
        let [w, h, layers] = t.level_extent(0);
        if t.dimension() != TextureDimension::D2 || layers != 1 {
            return Err(place.whole(format!("`{part}` is not a single-layer 2D texture")));
        }
        if let Some(f) = first {
            if f.format() != t.format() || f.level_extent(0) != [w, h, 1] {
                return Err(place.whole(format!(
                    "`{part}` differs in size or format from the first layer"
                )));
            }
        }
        first.get_or_insert(t);
        bytes.extend_from_slice(&t.level_bytes(0));
    }
    let Some(first) = first else {
        return Err(RuntimeError::Render {
            message: "a texture stack needs at least one layer".into(),
        });
    };
    let [w, h, _] = first.level_extent(0);
    let mut texture = Texture::from_bytes(
        first.format(),
        Extent3d {
            width: w,
            height: h,
            depth_or_array_layers: parts.len() as u32,
        },
        dimension,
        &bytes,
    )
    .map_err(err)?;
    if mips {
        texture.generate_mips().map_err(err)?;
    }
    Ok(texture)
}

fn build_sampler(s: &SamplerDesc) -> Sampler {
    let [u, v, w] = match s.address {
        None => [wgpu_types::AddressMode::ClampToEdge; 3],
        Some(Address::All(a)) => [a; 3],
        Some(Address::Axes(a)) => a,
    };
    let filter = s.filter.unwrap_or(FilterMode::Linear);
    Sampler {
        address_mode_u: u,
        address_mode_v: v,
        address_mode_w: w,
        mag_filter: s.mag_filter.unwrap_or(filter),
        min_filter: s.min_filter.unwrap_or(filter),
        mipmap_filter: s.mipmap_filter.unwrap_or(MipmapFilterMode::Nearest),
        lod_min_clamp: s.lod_min.unwrap_or(0.0),
        lod_max_clamp: s.lod_max.unwrap_or(32.0),
        compare: s.compare,
        max_anisotropy: s.anisotropy,
        border_color: s
            .border
            .unwrap_or(wgpu_types::SamplerBorderColor::TransparentBlack),
    }
}

fn blend_state(b: BlendDesc) -> BlendState {
    match b {
        BlendDesc::Preset(BlendPreset::Alpha) => BlendState::ALPHA_BLENDING,
        BlendDesc::Preset(BlendPreset::Premultiplied) => BlendState::PREMULTIPLIED_ALPHA_BLENDING,
        BlendDesc::Preset(BlendPreset::Additive) => BlendState {
            color: BlendComponent {
                src_factor: BlendFactor::One,
                dst_factor: BlendFactor::One,
                operation: BlendOperation::Add,
            },
            alpha: BlendComponent {
                src_factor: BlendFactor::One,
                dst_factor: BlendFactor::One,
                operation: BlendOperation::Add,
            },
        },
        BlendDesc::Custom { color, alpha } => {
            let c = |c: file::BlendComponentDesc| BlendComponent {
                src_factor: c.src,
                dst_factor: c.dst,
                operation: c.operation,
            };
            BlendState {
                color: c(color),
                alpha: c(alpha),
            }
        }
    }
}

fn parse_write_mask(m: &str) -> Option<ColorWrites> {
    let mut w = ColorWrites::empty();
    for ch in m.chars() {
        w |= match ch {
            'r' => ColorWrites::RED,
            'g' => ColorWrites::GREEN,
            'b' => ColorWrites::BLUE,
            'a' => ColorWrites::ALPHA,
            _ => return None,
        };
    }
    Some(w)
}

#[cfg(test)]
mod tests {
    use super::*;

    const SHADER: &str = "
@group(0) @binding(0) var layers: texture_2d_array<f32>;
@group(0) @binding(1) var volume: texture_3d<f32>;
@group(0) @binding(2) var nearest: sampler;

struct V { @builtin(position) p: vec4<f32>, @location(0) uv: vec2<f32> }

@vertex fn vs(@builtin(vertex_index) i: u32) -> V {
    let uv = vec2<f32>(f32((i << 1u) & 2u), f32(i & 2u));
    return V(vec4<f32>(uv.x * 2.0 - 1.0, 1.0 - uv.y * 2.0, 0.0, 1.0), uv);
}

@fragment fn fs(in: V) -> @location(0) vec4<f32> {
    if (in.uv.x < 0.5) {
        return textureSampleLevel(layers, nearest, in.uv, 1, 0.0);
    }
    return textureSampleLevel(volume, nearest, vec3<f32>(in.uv, 0.25), 0.0);
}
";

    fn scene(extra: &str) -> Result<Scene, RuntimeError> {
        let dir = std::env::temp_dir().join(format!("wgsim-scene-test-{}", std::process::id()));
        std::fs::create_dir_all(&dir).unwrap();
        std::fs::write(dir.join("stack.wgsl"), SHADER).unwrap();
        let text = format!(
            r#"
size = [8, 8]

[textures.red]
kind = "checker"
size = [4, 4]
cells = 1
colors = [[1, 0, 0, 1], [1, 0, 0, 1]]

[textures.green]
kind = "checker"
size = [4, 4]
cells = 1
colors = [[0, 1, 0, 1], [0, 1, 0, 1]]

{extra}

[samplers.nearest]
filter = "nearest"

[targets.color]
format = "rgba8unorm"

[[pass]]
color = [{{ target = "color", clear = [0, 0, 0, 1] }}]

[[pass.draw]]
shader = "stack.wgsl"
bind = {{ "0:0" = "layers", "0:1" = "volume", "0:2" = "nearest" }}
"#
        );
        Scene::from_text("stack.toml", &text, &dir, &SceneOptions::default())
    }

    #[test]
    fn array_layers_and_volume_slices_stack_other_textures() {
        let s = scene(
            "[textures.layers]\nkind = \"array\"\nlayers = [\"red\", \"green\"]\n\n\
             [textures.volume]\nkind = \"volume\"\nslices = [\"green\", \"red\"]\n",
        )
        .unwrap_or_else(|e| panic!("{e}"));
        let out = s.render(&SceneOptions::default()).unwrap();
        let TargetImage::Color(c) = &out.targets["color"] else {
            panic!()
        };
        // Left: layer 1 of the array (green). Right: w = 0.25 is slice 0 (green).
        assert_eq!(c.texel(1, 4, 0).unwrap(), &[0, 255, 0, 255]);
        assert_eq!(c.texel(6, 4, 0).unwrap(), &[0, 255, 0, 255]);
    }

    #[test]
    fn stacks_name_their_bad_layers() {
        let e = scene(
            "[textures.layers]\nkind = \"array\"\nlayers = [\"red\", \"blue\"]\n\n\
             [textures.volume]\nkind = \"volume\"\nslices = [\"red\"]\n",
        )
        .err()
        .expect("an unknown layer is an error")
        .to_string();
        assert!(
            e.contains("stack.toml:") && e.contains("texture `layers`") && e.contains("`blue`"),
            "{e}"
        );
    }
}
