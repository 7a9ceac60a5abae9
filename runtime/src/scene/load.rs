//! Loading a scene: [`Scene::load`] parses the file, builds every mesh,
//! texture, sampler and buffer, compiles every shader and checks every
//! binding, so that all mistakes are reported at their `file:line:col`
//! before anything is drawn. The result is a [`Scene`] (its state, in
//! [`super::state`]), fully resolved.

use super::draw_input::{check_scissor, check_viewport};
use super::file::{
    self, Address, BlendDesc, BlendPreset, DrawDesc, IndirectDesc, MeshDesc, PassKind, SamplerDesc,
    SceneFile, Spanned, TextureDesc,
};
use super::mesh::Mesh;
use super::place::{load_module, names, Place};
use super::settings::{SceneOptions, ShadingTechnique};
use super::state::{
    ComputePlan, DispatchSize, DrawPlan, IndirectDraw, MeshBuffers, PipelineState, Resource, Scene,
    TargetInfo,
};
use super::uniform::{pack, Context};
use crate::error::RuntimeError;
use crate::limits::{
    self, MAX_BUFFER_SIZE, MAX_COLOR_ATTACHMENTS, MAX_COMPUTE_WORKGROUPS_PER_DIMENSION,
    MAX_TEXTURE_DIMENSION_2D, MAX_VERTEX_INVOCATIONS_PER_DRAW,
};
use crate::output;
use crate::render::attachment::{ColorAttachment, DepthStencilAttachment};
use crate::render::bind::GpuBuffer;
use crate::texture::{Sampler, Texture};
use std::collections::BTreeMap;
use std::path::{Path, PathBuf};
use std::sync::Arc;
use wgpu_types::{
    BlendComponent, BlendFactor, BlendOperation, BlendState, ColorTargetState, ColorWrites,
    DepthBiasState, DepthStencilState, Extent3d, FilterMode, IndexFormat, MipmapFilterMode,
    MultisampleState, PrimitiveState, StencilFaceState, StencilState, TextureDimension,
};
use wgsim_compiler::{compile, CompileOptions, ShaderModule};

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
        let max_side = MAX_TEXTURE_DIMENSION_2D;
        if size[0] == 0 || size[1] == 0 || u64::from(size[0].max(size[1])) > max_side.max {
            return Err(place.whole(format!(
                "size {}x{} is not between 1 and {} pixels a side ({max_side})",
                size[0], size[1], max_side.max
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
        if let Some(f) = desc.frames.as_ref().filter(|f| *f.get_ref() == 0) {
            return Err(place.at(f, "frames = 0: at least one frame"));
        }
        let frame_time = desc.frame_time.unwrap_or(1.0 / 60.0);
        if !(frame_time.is_finite() && frame_time >= 0.0) {
            return Err(place.whole(format!(
                "frame-time = {frame_time}: seconds between frames, finite and not negative"
            )));
        }
        let ctx = Context {
            cameras: &desc.cameras,
            transforms: &desc.transforms,
            aspect,
            frame: 0,
            frame_time,
        };
        let mut buffers = BTreeMap::new();
        for (name, b) in &desc.buffers {
            let mut bytes = match (&b.fill, &b.file) {
                (Some(f), _) if !b.fields.is_empty() => {
                    return Err(
                        place.at(f, format!("buffer `{name}`: `fields` or `fill`, not both"))
                    )
                }
                (None, Some(f)) if !b.fields.is_empty() => {
                    return Err(
                        place.at(f, format!("buffer `{name}`: `fields` or `file`, not both"))
                    )
                }
                (Some(f), Some(_)) => {
                    return Err(place.at(f, format!("buffer `{name}`: `fill` or `file`, not both")))
                }
                (Some(f), None) => {
                    let Some(size) = &b.size else {
                        return Err(place.at(f, format!("buffer `{name}`: `fill` needs a `size`")));
                    };
                    let size = *size.get_ref();
                    MAX_BUFFER_SIZE
                        .check(format!("buffer `{name}`: its size"), size)
                        .map_err(|e| place.at(f, e))?;
                    if !size.is_multiple_of(4) {
                        return Err(place.at(
                            f,
                            format!("buffer `{name}`: `fill` writes words: size {size} must be a multiple of 4"),
                        ));
                    }
                    f.get_ref()
                        .words(size as usize / 4)
                        .iter()
                        .flat_map(|w| w.to_le_bytes())
                        .collect()
                }
                (None, Some(file)) => {
                    let path = resolve(file.get_ref());
                    let err = |e: std::io::Error| {
                        place.at(
                            file,
                            format!("buffer `{name}`: cannot read {}: {e}", path.display()),
                        )
                    };
                    let len = std::fs::metadata(&path).map_err(err)?.len();
                    MAX_BUFFER_SIZE
                        .check(
                            format!("buffer `{name}`: the size of {}", path.display()),
                            len,
                        )
                        .map_err(|e| place.at(file, e))?;
                    std::fs::read(&path).map_err(err)?
                }
                (None, None) => pack(&b.fields, &ctx)
                    .map_err(|e| place.whole(format!("buffer `{name}`: {e}")))?,
            };
            if let Some(spanned) = &b.size {
                let size = *spanned.get_ref();
                MAX_BUFFER_SIZE
                    .check(format!("buffer `{name}`: its size"), size)
                    .map_err(|e| place.at(spanned, e))?;
                if (size as usize) < bytes.len() {
                    return Err(place.whole(format!(
                        "buffer `{name}`: size {size} is smaller than its {} bytes of contents",
                        bytes.len()
                    )));
                }
                bytes.resize(size as usize, 0);
            }
            if bytes.is_empty() {
                return Err(place.whole(format!(
                    "buffer `{name}` has no contents: give `fields`, `fill`, `file` or a `size`"
                )));
            }
            MAX_BUFFER_SIZE
                .check(
                    format!("buffer `{name}`: the size of its fields"),
                    bytes.len() as u64,
                )
                .map_err(|e| place.whole(e))?;
            buffers.insert(name.clone(), Arc::new(GpuBuffer::new(&bytes)));
        }
        let mut targets = BTreeMap::new();
        let mut target_contents = BTreeMap::new();
        for (spanned, t) in &desc.targets {
            let name = spanned.get_ref();
            // Target names become output file names (`SCENE-NAME.png`,
            // conformance diff images): one plain name, so that outputs
            // stay in the directory they are written to.
            output::check_file_name(name).map_err(|reason| {
                place.at(
                    spanned,
                    format!("target name {name:?} cannot name an output file: {reason}"),
                )
            })?;
            let depth = t.format.is_depth_stencil_format();
            if let Some([w, h]) = t.size {
                if w == 0 || h == 0 || u64::from(w.max(h)) > max_side.max {
                    return Err(place.at(
                        spanned,
                        format!(
                            "target `{name}`: size {w}x{h} is not between 1 and {} pixels a side ({max_side})",
                            max_side.max
                        ),
                    ));
                }
            }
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
            if let Some(f) = &t.file {
                let bytes = read_target_file(&resolve(f.get_ref()), &info)
                    .map_err(|e| place.at(f, format!("target `{name}`: {e}")))?;
                target_contents.insert(name.clone(), bytes);
            }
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
            target_contents,
            passes: Vec::new(),
            computes: BTreeMap::new(),
            copies: BTreeMap::new(),
            aspect,
            frame_time,
            swaps: Vec::new(),
            outputs: Vec::new(),
            desc: desc.clone(),
        };
        let mut modules: BTreeMap<PathBuf, ShaderModule> = BTreeMap::new();
        for (p, pass) in desc.passes.iter().enumerate() {
            if pass.kind.as_ref().map(|k| *k.get_ref()) == Some(PassKind::Copy) {
                let plans = scene.plan_copies(&place, pass, p)?;
                scene.copies.insert(p, plans);
                scene.passes.push(Vec::new());
                continue;
            }
            if let Some(c) = pass.copies.first() {
                return Err(place.at(
                    c,
                    format!("pass {p}: `[[pass.copy]]` belongs to a copy pass (kind = \"copy\")"),
                ));
            }
            if pass.kind.as_ref().map(|k| *k.get_ref()) == Some(PassKind::Compute) {
                let plan = scene.plan_compute(
                    &place,
                    dir,
                    &mut modules,
                    pass,
                    p,
                    options.checks.bounds,
                )?;
                scene.computes.insert(p, plan);
                scene.passes.push(Vec::new());
                continue;
            }
            let compute_only: [(&str, Option<std::ops::Range<usize>>); 6] = [
                ("shader", pass.shader.as_ref().map(Spanned::span)),
                ("entry-point", pass.entry_point.as_ref().map(Spanned::span)),
                ("dispatch", pass.dispatch.as_ref().map(Spanned::span)),
                (
                    "dispatch-indirect",
                    pass.dispatch_indirect.as_ref().map(Spanned::span),
                ),
                ("bind", pass.bind.values().next().map(Spanned::span)),
                ("overrides", (!pass.overrides.is_empty()).then_some(0..0)),
            ];
            if let Some((key, span)) = compute_only.iter().find(|k| k.1.is_some()) {
                let message = format!(
                    "pass {p}: `{key}` belongs to a compute pass (add kind = \"compute\"; a render pass's draws name their shaders)"
                );
                return Err(match span.clone().filter(|s| !s.is_empty()) {
                    Some(s) => place.span(s, message),
                    None => place.whole(message),
                });
            }
            MAX_COLOR_ATTACHMENTS
                .check(
                    format!("pass {p}: the number of colour attachments"),
                    pass.color.len() as u64,
                )
                .map_err(|e| place.whole(e))?;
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
            if let Some(v) = &pass.viewport {
                check_viewport(v.get_ref())
                    .map_err(|e| place.at(v, format!("pass {p}: viewport: {e}")))?;
            }
            if let Some(s) = &pass.scissor {
                check_scissor(*s.get_ref(), first.size)
                    .map_err(|e| place.at(s, format!("pass {p}: scissor {e}")))?;
            }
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
                    (technique, options.checks.bounds),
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
                                .find(|v| v.get_ref().name() == t);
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
                .iter()
                .rev()
                .find(|p| !p.color.is_empty())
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
        // A scene of compute and copy passes writes buffers, not images.
        let writes_buffers = !scene.computes.is_empty() || !scene.copies.is_empty();
        if scene.outputs.is_empty() && !writes_buffers {
            return Err(place.whole(
                "the scene draws nothing to write (no pass with a colour target and no `output`)",
            ));
        }
        scene.swaps = scene.check_swaps(&place, &desc.swap)?;
        Ok(scene)
    }

    /// `swap`'s pairs, checked: names of the scene, of one kind, size and
    /// format, each in one pair at most.
    fn check_swaps(
        &self,
        place: &Place,
        swaps: &[Spanned<[String; 2]>],
    ) -> Result<Vec<[String; 2]>, RuntimeError> {
        let mut seen: BTreeMap<&str, usize> = BTreeMap::new();
        let mut out = Vec::new();
        for (i, pair) in swaps.iter().enumerate() {
            let [a, b] = pair.get_ref();
            for name in [a, b] {
                if let Some(j) = seen.insert(name, i) {
                    return Err(place.at(
                        pair,
                        format!(
                            "swap: `{name}` is in pair {j} already (each name trades places with one other)"
                        ),
                    ));
                }
            }
            let what = |n: &str| -> Option<String> {
                if let Some(b) = self.buffers.get(n) {
                    Some(format!("a buffer of {} bytes", b.len()))
                } else if let Some(t) = self.targets.get(n) {
                    Some(format!(
                        "a {}x{} {:?} target with {} samples",
                        t.size[0], t.size[1], t.format, t.samples
                    ))
                } else {
                    self.textures.get(n).map(|t| {
                        let s = t.size();
                        format!(
                            "a {}x{}x{} {:?} texture with {} levels",
                            s.width,
                            s.height,
                            s.depth_or_array_layers,
                            t.format(),
                            t.mip_level_count()
                        )
                    })
                }
            };
            let (wa, wb) = match (what(a), what(b)) {
                (Some(wa), Some(wb)) => (wa, wb),
                (None, _) | (_, None) => {
                    let missing = if what(a).is_none() { a } else { b };
                    return Err(place.at(
                        pair,
                        format!("swap: `{missing}` is no buffer, target or texture of the scene"),
                    ));
                }
            };
            if a == b || wa != wb {
                return Err(place.at(
                    pair,
                    format!("swap: `{a}` ({wa}) and `{b}` ({wb}) cannot trade places"),
                ));
            }
            out.push([a.clone(), b.clone()]);
        }
        Ok(out)
    }

    /// Compute pass `p`: its shader compiled, its bindings and workgroup
    /// counts checked.
    fn plan_compute(
        &self,
        place: &Place,
        dir: &Path,
        modules: &mut BTreeMap<PathBuf, ShaderModule>,
        pass: &file::PassDesc,
        p: usize,
        check_bounds: bool,
    ) -> Result<ComputePlan, RuntimeError> {
        let kind = pass.kind.as_ref().expect("a compute pass");
        // What only render passes have.
        let render_only: [(&str, Option<std::ops::Range<usize>>); 5] = [
            ("color", pass.color.first().map(|c| c.target.span())),
            ("depth", pass.depth.as_ref().map(|d| d.target.span())),
            ("viewport", pass.viewport.as_ref().map(Spanned::span)),
            ("scissor", pass.scissor.as_ref().map(Spanned::span)),
            ("draw", pass.draws.first().map(|d| d.shader.span())),
        ];
        if let Some((key, span)) = render_only.iter().find(|k| k.1.is_some()) {
            let message =
                format!("pass {p} is a compute pass: it has no `{key}` (only render passes do)");
            return Err(match span.clone().filter(|s| !s.is_empty()) {
                Some(s) => place.span(s, message),
                None => place.at(kind, message),
            });
        }
        let Some(shader) = &pass.shader else {
            return Err(place.at(kind, format!("compute pass {p} needs a `shader`")));
        };
        let dispatch = match (&pass.dispatch, &pass.dispatch_indirect) {
            (Some(d), None) => {
                let groups = *d.get_ref();
                for (axis, &n) in ["x", "y", "z"].iter().zip(&groups) {
                    MAX_COMPUTE_WORKGROUPS_PER_DIMENSION
                        .check(
                            format!("compute pass {p}: the dispatch's workgroup count in {axis}"),
                            u64::from(n),
                        )
                        .map_err(|e| place.at(d, e))?;
                }
                DispatchSize::Direct(groups)
            }
            (None, Some(i)) => {
                let IndirectDesc { buffer, offset } = i.get_ref();
                let Some(b) = self.buffers.get(buffer) else {
                    return Err(place.at(
                        i,
                        format!(
                            "dispatch-indirect: no buffer named `{buffer}` (buffers: {})",
                            names(&self.buffers)
                        ),
                    ));
                };
                if !offset.is_multiple_of(4) || offset.saturating_add(12) > b.len() as u64 {
                    return Err(place.at(
                        i,
                        format!(
                            "dispatch-indirect: offset {offset} of buffer `{buffer}` ({} bytes) must be a multiple of 4 with 12 bytes after it",
                            b.len()
                        ),
                    ));
                }
                DispatchSize::Indirect {
                    buffer: buffer.clone(),
                    offset: *offset,
                }
            }
            (Some(d), Some(_)) => {
                return Err(place.at(
                    d,
                    format!("compute pass {p}: `dispatch` or `dispatch-indirect`, not both"),
                ))
            }
            (None, None) => {
                return Err(place.at(
                    kind,
                    format!("compute pass {p} needs `dispatch = [x, y, z]` or `dispatch-indirect = {{ buffer, offset }}`"),
                ))
            }
        };
        let (shader_path, module) = load_module(place, dir, modules, shader)?;
        let all: Vec<String> = module
            .entry_points()
            .into_iter()
            .filter(|(_, s)| *s == wgsim_vm::bytecode::Stage::Compute)
            .map(|(n, _)| n)
            .collect();
        let entry = match &pass.entry_point {
            Some(e) if all.contains(e.get_ref()) => e.get_ref().clone(),
            Some(e) => {
                return Err(place.at(
                    e,
                    format!(
                        "compute entry point `{}` not found (found: {})",
                        e.get_ref(),
                        if all.is_empty() {
                            "none".to_string()
                        } else {
                            all.join(", ")
                        }
                    ),
                ))
            }
            None if all.len() == 1 => all[0].clone(),
            None if all.is_empty() => {
                return Err(place.at(shader, "the shader has no @compute entry point"))
            }
            None => {
                return Err(place.at(
                    shader,
                    format!(
                        "several compute entry points ({}): name one with entry-point",
                        all.join(", ")
                    ),
                ))
            }
        };
        let options = CompileOptions {
            overrides: pass
                .overrides
                .iter()
                .map(|(k, v)| (k.clone(), *v))
                .collect(),
            check_bounds,
            ..CompileOptions::default()
        };
        let program = compile(module, Some(&entry), &options)
            .map_err(|diag| place.at(shader, diag.to_string()))?;
        let mut bindings = self.resolve_bindings(place, &pass.bind)?;
        self.bind_immediates(place, pass.immediates.as_ref(), &mut bindings)?;
        self.check_bindings(place, shader, &program, &bindings, "the pass")?;
        // Checked here as a dispatch checks it, so that the error names the
        // scene and the pass before anything runs.
        let find = |g, b| match bindings.get(&(g, b)) {
            Some(Resource::Buffer { size, .. }) => Some((0, *size as usize)),
            _ => None,
        };
        let groups = match dispatch {
            DispatchSize::Direct(g) => g,
            DispatchSize::Indirect { .. } => [1, 1, 1],
        };
        crate::compute::bind_with(&program, groups, find)
            .map_err(|e| place.at(shader, format!("compute pass {p}: {e}")))?;
        Ok(ComputePlan {
            label: format!("{}: {entry}", shader.get_ref()),
            shader_path,
            shader_source: module.source().to_string(),
            entry_point: entry,
            overrides: pass.overrides.clone(),
            program,
            dispatch,
            bindings,
        })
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
        (technique, check_bounds): (ShadingTechnique, bool),
        (p, d): (usize, usize),
        colors: &[TargetInfo],
        depth: Option<TargetInfo>,
        samples: u32,
    ) -> Result<DrawPlan, RuntimeError> {
        let fragment_shader = match &draw.fragment_shader {
            Some(f) => {
                let (path, m) = load_module(place, dir, modules, f)?;
                Some((path, m.source().to_string(), f))
            }
            None => None,
        };
        let (shader_path, _) = load_module(place, dir, modules, &draw.shader)?;
        let modules: &BTreeMap<PathBuf, ShaderModule> = modules;
        let module = &modules[&shader_path];
        let fragment_module = fragment_shader.as_ref().map_or(module, |f| &modules[&f.0]);
        let fragment_spanned = fragment_shader.as_ref().map_or(&draw.shader, |f| f.2);
        let shader_source = module.source().to_string();
        let pick = |(module, shader): (&ShaderModule, &Spanned<String>),
                    stage,
                    wanted: Option<&String>,
                    what: &str|
         -> Result<Option<String>, RuntimeError> {
            let all: Vec<String> = module
                .entry_points()
                .into_iter()
                .filter(|(_, s)| *s == stage)
                .map(|(n, _)| n)
                .collect();
            match wanted {
                Some(w) if all.contains(w) => Ok(Some(w.clone())),
                Some(w) => Err(place.at(
                    shader,
                    format!(
                        "{what} entry point `{w}` not found (found: {})",
                        all.join(", ")
                    ),
                )),
                None if all.len() == 1 => Ok(Some(all[0].clone())),
                None if all.is_empty() => Ok(None),
                None => Err(place.at(
                    shader,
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
        let vs = pick(
            (module, &draw.shader),
            wgsim_vm::bytecode::Stage::Vertex,
            vertex_entry,
            "vertex",
        )?
        .ok_or_else(|| place.at(&draw.shader, "the shader has no @vertex entry point"))?;
        let fs = pick(
            (fragment_module, fragment_spanned),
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
            check_bounds,
            ..CompileOptions::default()
        };
        let compile_one = |(module, shader): (&ShaderModule, &Spanned<String>), entry: &str| {
            compile(module, Some(entry), &options)
                .map_err(|diag| place.at(shader, diag.to_string()))
        };
        let vertex = compile_one((module, &draw.shader), &vs)?;
        let fragment = match &fs {
            Some(f) if !colors.is_empty() => {
                Some(compile_one((fragment_module, fragment_spanned), f)?)
            }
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
        let input = super::draw_input::plan(place, draw, &self.buffers)?;
        let size = colors.first().or(depth.as_ref()).map_or([1, 1], |t| t.size);
        let (viewport, scissor) = super::draw_input::view_state(place, draw, size)?;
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
                    0..draw
                        .vertices
                        .as_ref()
                        .map_or(count, |v| *v.get_ref())
                        .min(count),
                )
            }
            None => match input.as_ref().and_then(|i| i.index_buffer.as_ref()) {
                Some(ib) => {
                    if let Some(v) = &draw.vertices {
                        return Err(place.at(v, "an indexed draw counts `indices`, not `vertices`"));
                    }
                    (None, super::draw_input::index_range(place, draw, ib)?)
                }
                None => {
                    let count = draw.vertices.as_ref().map_or(3, |v| *v.get_ref());
                    let first = draw.first_vertex;
                    let end = first.checked_add(count).ok_or_else(|| {
                        place.at(&draw.shader, "first-vertex + vertices is past 2^32")
                    })?;
                    (None, first..end)
                }
            },
        };
        if input.as_ref().is_none_or(|i| i.index_buffer.is_none())
            && (draw.first_index != 0 || draw.base_vertex != 0)
        {
            return Err(place.at(
                &draw.shader,
                "first-index and base-vertex belong to a draw with an `index-buffer`",
            ));
        }
        let instances = *draw.instances.get_ref();
        let invocations = limits::product(&[vertices.len() as u64, u64::from(instances)]);
        MAX_VERTEX_INVOCATIONS_PER_DRAW
            .check(
                format!(
                    "draw {d} of pass {p} ({} vertices, {} instances): its vertex invocations",
                    vertices.len(),
                    instances
                ),
                invocations,
            )
            .map_err(|e| {
                // At the count that makes it too many.
                if instances > 1 && !draw.instances.span().is_empty() {
                    place.at(&draw.instances, e)
                } else if let Some(v) = &draw.vertices {
                    place.at(v, e)
                } else {
                    place.at(&draw.shader, e)
                }
            })?;
        let mut bindings = self.resolve_bindings(place, &draw.bind)?;
        self.bind_immediates(place, draw.immediates.as_ref(), &mut bindings)?;
        for program in std::iter::once(&vertex).chain(fragment.as_ref()) {
            self.check_bindings(place, &draw.shader, program, &bindings, "the draw")?;
        }
        let mask = |m: &Option<String>| match m {
            None => Ok(ColorWrites::ALL),
            Some(m) => parse_write_mask(m).ok_or_else(|| {
                place.at(
                    &draw.shader,
                    format!("write-mask `{m}`: use letters of \"rgba\""),
                )
            }),
        };
        let (blend, write_mask) = (draw.blend.map(blend_state), mask(&draw.write_mask)?);
        if let Some(first) = draw.color_targets.first() {
            if draw.color_targets.len() != colors.len() {
                return Err(place.at(
                    first,
                    format!(
                        "color-targets: {} entries for the pass's {} colour attachments",
                        draw.color_targets.len(),
                        colors.len()
                    ),
                ));
            }
        }
        let mut targets = Vec::new();
        for (k, c) in colors.iter().enumerate() {
            let own = draw.color_targets.get(k).map(Spanned::get_ref);
            targets.push(Some(ColorTargetState {
                format: c.format,
                blend: own.map_or(blend, |o| o.blend.map(blend_state)),
                write_mask: match own {
                    Some(o) => mask(&o.write_mask)?,
                    None => write_mask,
                },
            }));
        }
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
        let mut vertex_buffers: Vec<_> = match (&mesh, &input) {
            (Some(m), _) => vec![self.meshes[m].layout.clone()],
            (None, Some(i)) => i.layouts.clone(),
            (None, None) => Vec::new(),
        };
        let instance_buffer = match &draw.instance_buffer {
            Some(ib) => {
                let desc = ib.get_ref();
                if !self.buffers.contains_key(&desc.buffer) {
                    return Err(place.at(
                        ib,
                        format!(
                            "instance-buffer: no buffer named `{}` (buffers: {})",
                            desc.buffer,
                            names(&self.buffers)
                        ),
                    ));
                }
                vertex_buffers.push(crate::render::input_assembly::VertexBufferLayout {
                    array_stride: desc.stride,
                    step_mode: wgpu_types::VertexStepMode::Instance,
                    attributes: desc
                        .attributes
                        .iter()
                        .map(|a| wgpu_types::VertexAttribute {
                            format: a.format,
                            offset: a.offset,
                            shader_location: a.location,
                        })
                        .collect(),
                });
                Some(desc.buffer.clone())
            }
            None => None,
        };
        let indirect = match (&draw.draw_indirect, &draw.draw_indexed_indirect) {
            (Some(a), Some(_)) => {
                return Err(place.at(a, "draw-indirect or draw-indexed-indirect, not both"))
            }
            (Some(i), None) | (None, Some(i)) => {
                let indexed = draw.draw_indexed_indirect.is_some();
                let key = if indexed {
                    "draw-indexed-indirect"
                } else {
                    "draw-indirect"
                };
                let IndirectDesc { buffer, offset } = i.get_ref();
                let Some(b) = self.buffers.get(buffer) else {
                    return Err(place.at(
                        i,
                        format!(
                            "{key}: no buffer named `{buffer}` (buffers: {})",
                            names(&self.buffers)
                        ),
                    ));
                };
                let size = if indexed { 20 } else { 16 };
                if !offset.is_multiple_of(4) || offset.saturating_add(size) > b.len() as u64 {
                    return Err(place.at(
                        i,
                        format!(
                            "{key}: offset {offset} of buffer `{buffer}` ({} bytes) must be a multiple of 4 with {size} bytes after it",
                            b.len()
                        ),
                    ));
                }
                let has_indices = mesh
                    .as_ref()
                    .is_some_and(|m| self.meshes[m].index_count > 0)
                    || input.as_ref().is_some_and(|i| i.index_buffer.is_some());
                if indexed && !has_indices {
                    return Err(place.at(
                        i,
                        "draw-indexed-indirect needs a mesh with indices or an index-buffer",
                    ));
                }
                if !indexed && has_indices {
                    return Err(place.at(i, "the mesh has indices: use draw-indexed-indirect"));
                }
                if let Some(v) = draw.vertices.as_ref().or(draw.indices.as_ref()) {
                    return Err(place.at(
                        v,
                        format!("{key} gives the counts: no `vertices` or `indices`"),
                    ));
                }
                if *draw.instances.get_ref() != 1 || !draw.instances.span().is_empty() {
                    return Err(place.at(
                        &draw.instances,
                        format!("{key} gives the counts: no `instances`"),
                    ));
                }
                Some(IndirectDraw {
                    buffer: buffer.clone(),
                    offset: *offset,
                    indexed,
                })
            }
            (None, None) => None,
        };
        if let (Some(ib), None) = (&draw.instance_buffer, &indirect) {
            let desc = ib.get_ref();
            let len = self.buffers[&desc.buffer].len() as u64;
            let instances = u64::from(*draw.instances.get_ref());
            if desc.stride > 0 && instances > len / desc.stride {
                return Err(place.at(
                    ib,
                    format!(
                        "instance-buffer `{}` holds {} elements of {} bytes, fewer than the draw's {instances} instances",
                        desc.buffer,
                        len / desc.stride,
                        desc.stride
                    ),
                ));
            }
        }
        let pipeline_state = PipelineState {
            vertex_buffers,
            primitive: PrimitiveState {
                topology: draw.topology,
                strip_index_format: draw.strip_index_format.or_else(|| {
                    let strip = matches!(
                        draw.topology,
                        wgpu_types::PrimitiveTopology::LineStrip
                            | wgpu_types::PrimitiveTopology::TriangleStrip
                    );
                    let indexed =
                        mesh.is_some() || input.as_ref().is_some_and(|i| i.index_buffer.is_some());
                    match input.as_ref().and_then(|i| i.index_buffer.as_ref()) {
                        Some((_, format)) if strip => Some(*format),
                        _ => (strip && indexed).then_some(IndexFormat::Uint32),
                    }
                }),
                front_face: draw.front_face,
                cull_mode: draw.cull,
                ..PrimitiveState::default()
            },
            depth_stencil,
            multisample: MultisampleState {
                count: samples,
                mask: draw.sample_mask.map_or(!0, u64::from),
                alpha_to_coverage_enabled: draw.alpha_to_coverage,
            },
            targets,
        };
        let _ = (p, d);
        // The mesh's vertex formats must suit the shader's inputs (reported
        // here, at the draw, rather than when the pass runs).
        crate::render::input_assembly::VertexInput::new(&vertex, &pipeline_state.vertex_buffers)
            .map_err(|e| match &draw.mesh {
                Some(m) if draw.instance_buffer.is_none() => {
                    place.at(m, format!("mesh `{}` cannot feed `{vs}`: {e}", m.get_ref()))
                }
                Some(m) => place.at(
                    m,
                    format!(
                        "mesh `{}` and the instance buffer cannot feed `{vs}`: {e}",
                        m.get_ref()
                    ),
                ),
                None if draw.instance_buffer.is_some() => place.at(
                    &draw.shader,
                    format!(
                        "the instance buffer cannot feed `{vs}` (and the draw has no mesh): {e}"
                    ),
                ),
                None if input.is_some() => place.at(
                    &draw.shader,
                    format!("the draw's vertex-buffers cannot feed `{vs}`: {e}"),
                ),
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
            instances,
            bindings,
            indirect,
            instance_buffer,
            blend_constant: draw.blend_constant,
            stencil_reference: draw.stencil.as_ref().map_or(0, |s| s.reference),
            first_instance: draw.first_instance,
            base_vertex: draw.base_vertex,
            viewport,
            scissor,
            fragment_shader: fragment_shader.map(|(path, source, _)| (path, source)),
            occlusion_query: super::draw_input::occlusion_query(place, draw, &self.buffers)?,
            vertex_buffers: input
                .as_ref()
                .map(|i| i.vertex_buffers.clone())
                .unwrap_or_default(),
            index_buffer: input.and_then(|i| i.index_buffer),
        })
    }
}

/// A target's initial contents from a file, its size checked before it
/// is read: colour texels (every sample), or every depth as an `f32` and
/// then every stencil byte.
fn read_target_file(path: &Path, info: &TargetInfo) -> Result<Vec<u8>, String> {
    let [w, h] = info.size;
    let samples = w as u64 * h as u64 * u64::from(info.samples);
    let texel = if info.depth {
        5
    } else {
        ColorAttachment::new(info.format, 1, 1, 1)
            .map_err(|e| e.to_string())?
            .bytes()
            .len() as u64
    };
    let expected = samples * texel;
    let len = std::fs::metadata(path)
        .map_err(|e| format!("cannot read {}: {e}", path.display()))?
        .len();
    if len != expected {
        return Err(format!(
            "{} holds {len} bytes; {w}x{h} {:?} with {} samples needs {expected}",
            path.display(),
            info.format,
            info.samples
        ));
    }
    std::fs::read(path).map_err(|e| format!("cannot read {}: {e}", path.display()))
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
        TextureDesc::Zeroed {
            size: [w, h],
            format,
            layers,
        } => (
            Texture::new(crate::texture::TextureDescriptor::d2(
                *format, *w, *h, *layers,
            )),
            false,
        ),
        TextureDesc::Raw {
            file,
            format,
            size,
            dimension,
            mip_levels,
        } => (
            Texture::from_raw_file(resolve(file), *format, size, *dimension, *mip_levels),
            false,
        ),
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
    use crate::scene::run::TargetImage;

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
