//! Captures (`WGSIM_CAPTURE=DIR`, [`crate::Options::capture`]): every
//! submission, before it runs, written as a scene directory that wgsim's
//! CLI replays: `wgsim render DIR/.../scene.toml` redraws its targets,
//! `wgsim compute DIR/.../scene.toml` prints its buffers, `wgsim debug`
//! steps one of its invocations.
//!
//! A queue's captures go to a fresh `DIR/capture-K/` (the first `K` not
//! taken, so that nothing written before is replaced), one
//! `submit-NNNN/` per submission, written as `submit-NNNN.partial/` and
//! renamed when complete:
//!
//! - `scene.toml`: every buffer, texture, sampler and pass, the pipeline
//!   state of every draw and dispatch (WebGPU's spelling, as scene files
//!   read it), with the program's labels in the names;
//! - `shaders/`: the WGSL of each module, as the program gave it;
//! - `buffers/`, `textures/`, `targets/`: the contents the submission
//!   starts from, raw bytes (resources that are all zeros have no file).
//!
//! Textures the submission renders into become the scene's targets (2D,
//! one mip level and layer); the others raw textures. What the scene
//! format cannot say yet (rendering into a mip level or layer, texture
//! clears, queries, per-target blend states that differ) leaves that
//! submission uncaptured, with the reason on stderr; the program itself
//! runs on unchanged.

use crate::command::{Command, DispatchSize, Work};
use crate::render::{Draw, DrawKind, RenderPassCommands};
use crate::resource::{BufferShared, GroupShared};
use crate::shader::StageSource;
use crate::texture::{Image, Storage, TextureShared, TextureView};
use std::collections::{BTreeMap, HashMap, HashSet};
use std::fmt::Write as _;
use std::path::{Path, PathBuf};
use std::sync::atomic::{AtomicU64, Ordering};
use std::sync::{Arc, Mutex};

/// The debug markers (`CommandEncoder::insert_debug_marker`) a capture
/// between markers starts and stops at.
pub(crate) const BEGIN: &str = "wgsim-capture-begin";
pub(crate) const END: &str = "wgsim-capture-end";

/// `N`, `FIRST..LAST` (inclusive), `FIRST..` or `markers`.
pub(crate) fn parse_submissions(s: &str) -> Result<crate::CaptureSubmissions, String> {
    if s.trim() == "markers" {
        return Ok(crate::CaptureSubmissions::BetweenMarkers);
    }
    numbers(s).map(crate::CaptureSubmissions::Numbered)
}

fn numbers(s: &str) -> Result<std::ops::RangeInclusive<u64>, String> {
    let number = |t: &str| {
        t.trim()
            .parse::<u64>()
            .ok()
            .filter(|&n| n > 0)
            .ok_or_else(|| format!("`{t}` is not a submission number (1, 2, ...)"))
    };
    match s.split_once("..") {
        None => number(s).map(|n| n..=n),
        Some((a, "")) => number(a).map(|a| a..=u64::MAX),
        Some((a, b)) => {
            let (a, b) = (number(a)?, number(b.trim_start_matches('='))?);
            if a > b {
                return Err(format!("{a}..{b} is empty"));
            }
            Ok(a..=b)
        }
    }
}

/// A queue's captures.
#[derive(Debug)]
pub(crate) struct Captures {
    root: PathBuf,
    which: crate::CaptureSubmissions,
    /// Between a begin and an end marker (with `BetweenMarkers`).
    inside: std::sync::atomic::AtomicBool,
    /// `root/capture-K`, made at the first submission.
    dir: Mutex<Option<PathBuf>>,
    submitted: AtomicU64,
}

impl Captures {
    pub(crate) fn new(root: &Path, which: crate::CaptureSubmissions) -> Captures {
        Captures {
            root: root.to_path_buf(),
            which,
            inside: std::sync::atomic::AtomicBool::new(false),
            dir: Mutex::new(None),
            submitted: AtomicU64::new(0),
        }
    }

    /// Write one submission's capture (on the queue's thread, before the
    /// work runs); a failure is reported on stderr.
    pub(crate) fn write(&self, works: &[Work], features: wgpu::Features) {
        let n = self.submitted.fetch_add(1, Ordering::AcqRel) + 1;
        let empty = works
            .iter()
            .flat_map(|w| &w.commands)
            .all(|c| matches!(c, Command::Marker(_)));
        if !self.chosen(n, works) || empty {
            return;
        }
        if let Err(e) = self.try_write(n, works, features) {
            eprintln!("wgsim-wgpu: submission {n} was not captured: {e}");
        }
    }

    /// Whether submission `n` (of `works`) is one to capture.
    fn chosen(&self, n: u64, works: &[Work]) -> bool {
        match &self.which {
            crate::CaptureSubmissions::All => true,
            crate::CaptureSubmissions::Numbered(r) => r.contains(&n),
            crate::CaptureSubmissions::BetweenMarkers => {
                let has = |m: &str| {
                    works
                        .iter()
                        .flat_map(|w| &w.commands)
                        .any(|c| matches!(c, Command::Marker(l) if l == m))
                };
                let was = if has(BEGIN) {
                    self.inside.store(true, Ordering::Release);
                    true
                } else {
                    self.inside.load(Ordering::Acquire)
                };
                if has(END) {
                    self.inside.store(false, Ordering::Release);
                }
                was
            }
        }
    }

    fn try_write(
        &self,
        n: u64,
        works: &[Work],
        features: wgpu::Features,
    ) -> Result<PathBuf, String> {
        let dir = self.queue_dir()?;
        let final_dir = dir.join(format!("submit-{n:04}"));
        let partial = dir.join(format!("submit-{n:04}.partial"));
        let _ = std::fs::remove_dir_all(&partial);
        let result = Writer::new(&partial).and_then(|mut w| {
            let commands: Vec<&Command> = works.iter().flat_map(|w| &w.commands).collect();
            let names: Vec<&str> = works.iter().map(|w| w.name.as_str()).collect();
            w.scene(n, &names, &commands, features)
        });
        match result {
            Ok(()) => {
                std::fs::rename(&partial, &final_dir)
                    .map_err(|e| format!("cannot rename {}: {e}", partial.display()))?;
                Ok(final_dir)
            }
            Err(e) => {
                let _ = std::fs::remove_dir_all(&partial);
                Err(e)
            }
        }
    }

    /// This queue's directory, `root/capture-K` for the first free `K`.
    fn queue_dir(&self) -> Result<PathBuf, String> {
        let mut dir = self.dir.lock().unwrap_or_else(|e| e.into_inner());
        if let Some(d) = dir.as_ref() {
            return Ok(d.clone());
        }
        std::fs::create_dir_all(&self.root)
            .map_err(|e| format!("cannot create {}: {e}", self.root.display()))?;
        for k in 1..100_000 {
            let d = self.root.join(format!("capture-{k}"));
            match std::fs::create_dir(&d) {
                Ok(()) => {
                    *dir = Some(d.clone());
                    return Ok(d);
                }
                Err(e) if e.kind() == std::io::ErrorKind::AlreadyExists => continue,
                Err(e) => return Err(format!("cannot create {}: {e}", d.display())),
            }
        }
        Err(format!("{} holds too many captures", self.root.display()))
    }
}

/// A value in TOML's syntax: strings quoted, enums in WebGPU's spelling.
fn val<T: serde::Serialize + ?Sized>(v: &T) -> String {
    toml::Value::try_from(v).map_or_else(|_| "\"?\"".into(), |v| v.to_string())
}

/// A table key: bare where TOML allows it (`b0-vertices`), else quoted.
fn key(name: &str) -> String {
    let bare = !name.is_empty()
        && name
            .chars()
            .all(|c| c.is_ascii_alphanumeric() || c == '-' || c == '_');
    if bare {
        name.to_string()
    } else {
        val(name)
    }
}

/// `label` reduced to a name part: letters, digits, `-` and `_`.
fn clean(label: &str) -> String {
    let s: String = label
        .chars()
        .map(|c| {
            if c.is_ascii_alphanumeric() || c == '_' {
                c
            } else {
                '-'
            }
        })
        .take(40)
        .collect();
    let s = s.trim_matches('-').to_string();
    if s.is_empty() {
        s
    } else {
        format!("-{s}")
    }
}

/// One capture being written.
struct Writer {
    dir: PathBuf,
    decls: String,
    passes: String,
    buffers: HashMap<*const BufferShared, String>,
    textures: HashMap<*const TextureShared, String>,
    /// The textures rendered into: the scene's targets.
    targets: HashSet<*const TextureShared>,
    /// Targets of single levels and layers (`(texture, mip, layer)`) of
    /// textures rendered into that have several.
    subresources: HashMap<(*const TextureShared, u32, u32), String>,
    samplers: Vec<(String, String)>,
    /// Occlusion query sets, as buffers of one `u64` per query.
    queries: HashMap<*const crate::render::QuerySetShared, String>,
    shaders: HashMap<String, String>,
    outputs: Vec<String>,
    /// Buffers made for immediate data so far.
    immediate_count: usize,
}

impl Writer {
    fn new(dir: &Path) -> Result<Writer, String> {
        for sub in ["", "shaders", "buffers", "textures", "targets"] {
            std::fs::create_dir_all(dir.join(sub))
                .map_err(|e| format!("cannot create {}: {e}", dir.join(sub).display()))?;
        }
        Ok(Writer {
            dir: dir.to_path_buf(),
            decls: String::new(),
            passes: String::new(),
            buffers: HashMap::new(),
            textures: HashMap::new(),
            targets: HashSet::new(),
            subresources: HashMap::new(),
            samplers: Vec::new(),
            queries: HashMap::new(),
            shaders: HashMap::new(),
            outputs: Vec::new(),
            immediate_count: 0,
        })
    }

    fn file(&self, rel: &str, bytes: &[u8]) -> Result<(), String> {
        let path = self.dir.join(rel);
        std::fs::write(&path, bytes).map_err(|e| format!("cannot write {}: {e}", path.display()))
    }

    /// The whole scene of a submission of `commands`.
    fn scene(
        &mut self,
        n: u64,
        names: &[&str],
        commands: &[&Command],
        features: wgpu::Features,
    ) -> Result<(), String> {
        for c in commands {
            if let Command::Render(r) = c {
                let views = r
                    .colors
                    .iter()
                    .flatten()
                    .flat_map(|c| std::iter::once(&c.view).chain(c.resolve.as_ref()))
                    .chain(r.depth.iter().map(|d| &d.view));
                for v in views {
                    self.targets.insert(Arc::as_ptr(&v.texture));
                }
            }
            // Textures stored as attachment images (formats the texture
            // unit does not sample) are targets wherever they appear.
            for t in c.textures() {
                if matches!(t.storage, Some(Storage::Images(_))) {
                    self.targets.insert(Arc::as_ptr(t));
                }
            }
        }
        for c in commands {
            for b in c.buffers() {
                self.buffer(b)?;
            }
            for t in c.textures() {
                if !self.split(t) {
                    self.texture(t)?;
                }
            }
        }
        let mut copies = Vec::new();
        for c in commands {
            match c {
                Command::Render(r) => {
                    // The queries it begins start from zero (also those
                    // no draw counts into).
                    for (set, q) in &r.queries {
                        let name = self.query_set(set)?;
                        copies.push(format!(
                            "to = {{ buffer = {}, offset = {} }}\nsize = 8\n",
                            val(&name),
                            8 * u64::from(*q)
                        ));
                    }
                    self.flush_copies(&mut copies);
                    self.render_pass(r)?;
                }
                Command::Dispatch(d) => {
                    self.flush_copies(&mut copies);
                    self.dispatch(d)?;
                }
                other => copies.push(self.copy(other)?),
            }
        }
        self.flush_copies(&mut copies);
        let mut scene = format!(
            "# Submission {n} of a wgpu program on wgsim ({}), captured before it ran.\n\
             # wgsim render scene.toml: its targets; wgsim compute scene.toml: its buffers.\n",
            names.join(", ")
        );
        if !self.outputs.is_empty() {
            let _ = writeln!(scene, "output = {}", val(&self.outputs));
        }
        if features.contains(wgpu::Features::INDIRECT_FIRST_INSTANCE) {
            scene.push_str("indirect-first-instance = true\n");
        }
        scene.push_str(&self.decls);
        for (name, desc) in &self.samplers {
            let _ = write!(scene, "\n[samplers.{}]\n{desc}", key(name));
        }
        scene.push_str(&self.passes);
        self.file("scene.toml", scene.as_bytes())?;
        // Folders nothing went into.
        for sub in ["shaders", "buffers", "textures", "targets"] {
            let _ = std::fs::remove_dir(self.dir.join(sub));
        }
        Ok(())
    }

    fn buffer(&mut self, b: &Arc<BufferShared>) -> Result<String, String> {
        if let Some(name) = self.buffers.get(&Arc::as_ptr(b)) {
            return Ok(name.clone());
        }
        let name = format!("b{}{}", self.buffers.len(), clean(&b.label));
        let bytes = b.read(0..b.size);
        let _ = write!(
            self.decls,
            "\n[buffers.{}]\nsize = {}\n",
            key(&name),
            b.size
        );
        self.contents("buffers", &name, &bytes)?;
        self.buffers.insert(Arc::as_ptr(b), name.clone());
        Ok(name)
    }

    /// Whether `t` is rendered into and has several levels or layers (or
    /// depth slices): then each one the submission uses is a target of
    /// its own ([`Writer::subresource`]).
    fn split(&self, t: &Arc<TextureShared>) -> bool {
        self.targets.contains(&Arc::as_ptr(t))
            && (t.dimension != wgpu::TextureDimension::D2
                || t.mip_level_count != 1
                || t.layers() != 1)
    }

    /// The scene's name for texture `t` (for a split one, the stem of its
    /// subresources' names).
    fn stem(&mut self, t: &Arc<TextureShared>) -> String {
        let next = self.textures.len();
        self.textures
            .entry(Arc::as_ptr(t))
            .or_insert_with(|| format!("t{next}{}", clean(&t.label)))
            .clone()
    }

    /// The target of level `mip`, layer (or depth slice) `layer` of `t`.
    fn subresource(
        &mut self,
        t: &Arc<TextureShared>,
        mip: u32,
        layer: u32,
    ) -> Result<String, String> {
        if !self.split(t) {
            return self.texture(t);
        }
        if let Some(name) = self.subresources.get(&(Arc::as_ptr(t), mip, layer)) {
            return Ok(name.clone());
        }
        let name = format!("{}-m{mip}-l{layer}", self.stem(t));
        let [w, h, _] = t.level_extent(mip);
        let bytes = subresource_bytes(t, mip, layer)?;
        self.declare_target(&name, t, [w, h], &bytes)?;
        self.subresources
            .insert((Arc::as_ptr(t), mip, layer), name.clone());
        Ok(name)
    }

    fn declare_target(
        &mut self,
        name: &str,
        t: &TextureShared,
        [w, h]: [u32; 2],
        bytes: &[u8],
    ) -> Result<(), String> {
        let _ = write!(
            self.decls,
            "\n[targets.{}]\nformat = {}\nsize = [{w}, {h}]\nsamples = {}\n",
            key(name),
            val(&t.format),
            t.sample_count
        );
        self.contents("targets", name, bytes)
    }

    /// A resource's `file = ...` line and its file `DIR/NAME.bin`, unless
    /// every byte is zero (the contents a scene starts from without one).
    /// A buffer of the scene holding immediate data `bytes` (one per
    /// dispatch or draw that has some).
    fn immediates(&mut self, bytes: &[u8]) -> Result<String, String> {
        let name = format!("immediates{}", self.immediate_count);
        self.immediate_count += 1;
        let _ = write!(
            self.decls,
            "\n[buffers.{}]\nsize = {}\n",
            key(&name),
            bytes.len()
        );
        self.contents("buffers", &name, bytes)?;
        Ok(name)
    }

    fn contents(&mut self, dir: &str, name: &str, bytes: &[u8]) -> Result<(), String> {
        if bytes.iter().any(|&x| x != 0) {
            let rel = format!("{dir}/{name}.bin");
            self.file(&rel, bytes)?;
            let _ = writeln!(self.decls, "file = {}", val(&rel));
        }
        Ok(())
    }

    fn texture(&mut self, t: &Arc<TextureShared>) -> Result<String, String> {
        if self.split(t) {
            return Err(format!(
                "{} is rendered into and is used whole ({} mip levels, {} layers): only its single levels and layers are captured",
                t.name(),
                t.mip_level_count,
                t.layers()
            ));
        }
        if let Some(name) = self.textures.get(&Arc::as_ptr(t)) {
            return Ok(name.clone());
        }
        let name = self.stem(t);
        let [w, h, _] = t.level_extent(0);
        if self.targets.contains(&Arc::as_ptr(t)) {
            let bytes = subresource_bytes(t, 0, 0)?;
            self.declare_target(&name, t, [w, h], &bytes)?;
        } else {
            let Some(texels) = t.texels() else {
                return Err(format!(
                    "{} ({:?}) is copied but never rendered into: its format is not a texture format wgsim samples",
                    t.name(),
                    t.format
                ));
            };
            let mut bytes = Vec::new();
            for level in 0..t.mip_level_count {
                bytes.extend_from_slice(&texels.level_bytes(level));
            }
            let rel = format!("textures/{name}.bin");
            self.file(&rel, &bytes)?;
            let _ = write!(
                self.decls,
                "\n[textures.{}]\nkind = \"raw\"\nfile = {}\nformat = {}\nsize = [{w}, {h}, {}]\ndimension = {}\nmip-levels = {}\n",
                key(&name),
                val(&rel),
                val(&t.format),
                t.size.depth_or_array_layers,
                val(&t.dimension),
                t.mip_level_count
            );
        }
        Ok(name)
    }

    /// The buffer holding an occlusion query set's results (as they are
    /// when the submission starts).
    fn query_set(&mut self, set: &Arc<crate::render::QuerySetShared>) -> Result<String, String> {
        if let Some(name) = self.queries.get(&Arc::as_ptr(set)) {
            return Ok(name.clone());
        }
        let name = format!("q{}-occlusion", self.queries.len());
        let results = set
            .results
            .lock()
            .unwrap_or_else(|e| e.into_inner())
            .clone();
        let bytes: Vec<u8> = results.iter().flat_map(|r| r.to_le_bytes()).collect();
        let _ = write!(
            self.decls,
            "\n# occlusion query set of {} queries\n[buffers.{}]\nsize = {}\n",
            set.count,
            key(&name),
            8 * u64::from(set.count).max(1)
        );
        self.contents("buffers", &name, &bytes)?;
        self.queries.insert(Arc::as_ptr(set), name.clone());
        Ok(name)
    }

    fn sampler(&mut self, s: &wgsim_runtime::texture::Sampler) -> String {
        let mut desc = format!(
            "mag-filter = {}\nmin-filter = {}\nmipmap-filter = {}\naddress = [{}, {}, {}]\nanisotropy = {}\nlod-min = {:?}\nlod-max = {:?}\n",
            val(&s.mag_filter),
            val(&s.min_filter),
            val(&s.mipmap_filter),
            val(&s.address_mode_u),
            val(&s.address_mode_v),
            val(&s.address_mode_w),
            s.max_anisotropy,
            s.lod_min_clamp,
            s.lod_max_clamp
        );
        if let Some(c) = s.compare {
            let _ = writeln!(desc, "compare = {}", val(&c));
        }
        let _ = writeln!(desc, "border = {}", val(&s.border_color));
        if let Some((name, _)) = self.samplers.iter().find(|(_, d)| *d == desc) {
            return name.clone();
        }
        let name = format!("s{}", self.samplers.len());
        self.samplers.push((name.clone(), desc));
        name
    }

    /// The file of a stage's WGSL (one per module source).
    fn shader(&mut self, s: &StageSource) -> Result<String, String> {
        if let Some(f) = self.shaders.get(&s.source) {
            return Ok(f.clone());
        }
        let rel = format!("shaders/m{}{}.wgsl", self.shaders.len(), clean(&s.module));
        self.file(&rel, s.source.as_bytes())?;
        self.shaders.insert(s.source.clone(), rel.clone());
        Ok(rel)
    }

    /// `bind = { .. }` of bind groups with their dynamic offsets.
    fn bind(&mut self, groups: &[Option<(Arc<GroupShared>, Vec<u32>)>]) -> Result<String, String> {
        let mut entries = Vec::new();
        for (g, entry) in groups.iter().enumerate() {
            let Some((group, offsets)) = entry else {
                continue;
            };
            let mut items: BTreeMap<u32, String> = BTreeMap::new();
            for b in group.buffers.keys() {
                if let Some(r) = group.bound_buffer(*b, offsets) {
                    let name = self.buffer(&r.buffer)?;
                    items.insert(
                        *b,
                        format!(
                            "{{ buffer = {}, offset = {}, size = {} }}",
                            val(&name),
                            r.offset,
                            r.size
                        ),
                    );
                }
            }
            for (b, v) in &group.textures {
                items.insert(*b, self.view(v)?);
            }
            for (b, s) in &group.samplers {
                items.insert(*b, val(&self.sampler(s)));
            }
            for (b, item) in items {
                entries.push(format!("\"{g}:{b}\" = {item}"));
            }
        }
        Ok(if entries.is_empty() {
            "{}".to_string()
        } else {
            format!("{{ {} }}", entries.join(", "))
        })
    }

    /// A texture view bound for sampling or storage.
    fn view(&mut self, v: &TextureView) -> Result<String, String> {
        if self.split(&v.texture) {
            let single = v.mip_level_count == 1
                && v.array_layer_count == 1
                && v.dimension == wgpu::TextureViewDimension::D2;
            if !single || v.format != v.texture.format {
                return Err(format!(
                    "{} is rendered into and sampled through a view of several levels or layers (or another format) in one submission: not captured yet",
                    v.texture.name()
                ));
            }
            let name = self.subresource(&v.texture, v.base_mip_level, v.base_array_layer)?;
            return Ok(val(&name));
        }
        let name = self.texture(&v.texture)?;
        if self.targets.contains(&Arc::as_ptr(&v.texture)) {
            if v.format != v.texture.format {
                return Err(format!(
                    "{} is sampled as {:?}: views of render targets in another format are not captured yet",
                    v.texture.name(),
                    v.format
                ));
            }
            return Ok(val(&name));
        }
        Ok(format!(
            "{{ texture = {}, base-mip = {}, mips = {}, base-layer = {}, layers = {}, dimension = {} }}",
            val(&name),
            v.base_mip_level,
            v.mip_level_count,
            v.base_array_layer,
            v.array_layer_count,
            val(&v.dimension)
        ))
    }

    fn dispatch(&mut self, d: &crate::command::Dispatch) -> Result<(), String> {
        let (Some(program), Some(source)) = (&d.pipeline.program, &d.pipeline.source) else {
            return Ok(());
        };
        let shader = self.shader(source)?;
        let bind = self.bind(&d.groups)?;
        let mut pass = format!(
            "\n[[pass]]\nname = {}\nkind = \"compute\"\nshader = {}\nentry-point = {}\nbind = {bind}\n",
            val(&d.pipeline.label),
            val(&shader),
            val(&program.entry)
        );
        push_overrides(&mut pass, &source.overrides);
        if !d.immediates.is_empty() {
            let name = self.immediates(&d.immediates)?;
            let _ = writeln!(pass, "immediates = {{ buffer = {} }}", val(&name));
        }
        match &d.size {
            DispatchSize::Direct([x, y, z]) => {
                let _ = writeln!(pass, "dispatch = [{x}, {y}, {z}]");
            }
            DispatchSize::Indirect { buffer, offset } => {
                let name = self.buffer(buffer)?;
                let _ = writeln!(
                    pass,
                    "dispatch-indirect = {{ buffer = {}, offset = {offset} }}",
                    val(&name)
                );
            }
        }
        self.passes.push_str(&pass);
        Ok(())
    }

    /// A copy command as a `[[pass.copy]]` table.
    fn copy(&mut self, c: &Command) -> Result<String, String> {
        let image = |w: &mut Writer, t: &crate::texture::TextureCopy| -> Result<String, String> {
            let o = t.origin;
            if w.split(&t.texture) {
                let name = w.subresource(&t.texture, t.mip_level, o.z)?;
                return Ok(format!(
                    "{{ target = {}, origin = [{}, {}, 0] }}",
                    val(&name),
                    o.x,
                    o.y
                ));
            }
            let name = w.texture(&t.texture)?;
            Ok(if w.targets.contains(&Arc::as_ptr(&t.texture)) {
                format!(
                    "{{ target = {}, origin = [{}, {}, {}] }}",
                    val(&name),
                    o.x,
                    o.y,
                    o.z
                )
            } else {
                format!(
                    "{{ texture = {}, mip = {}, origin = [{}, {}, {}] }}",
                    val(&name),
                    t.mip_level,
                    o.x,
                    o.y,
                    o.z
                )
            })
        };
        let linear = |name: &str, l: &crate::texture::Linear| {
            format!(
                "{{ buffer = {}, offset = {}, bytes-per-row = {}, rows-per-image = {} }}",
                val(name),
                l.offset,
                l.bytes_per_row,
                l.rows_per_image
            )
        };
        let extent = |e: &wgpu::Extent3d| {
            format!("[{}, {}, {}]", e.width, e.height, e.depth_or_array_layers)
        };
        Ok(match c {
            Command::CopyBuffer {
                source,
                source_offset,
                destination,
                destination_offset,
                size,
            } => format!(
                "from = {{ buffer = {}, offset = {source_offset} }}\nto = {{ buffer = {}, offset = {destination_offset} }}\nsize = {size}\n",
                val(&self.buffer(source)?),
                val(&self.buffer(destination)?)
            ),
            Command::ClearBuffer { buffer, range } => format!(
                "to = {{ buffer = {}, offset = {} }}\nsize = {}\n",
                val(&self.buffer(buffer)?),
                range.start,
                range.end - range.start
            ),
            Command::BufferToTexture {
                buffer,
                linear: l,
                texture,
                extent: e,
            } => {
                let b = self.buffer(buffer)?;
                format!(
                    "from = {}\nto = {}\nsize = {}\n",
                    linear(&b, l),
                    image(self, texture)?,
                    extent(e)
                )
            }
            Command::TextureToBuffer {
                texture,
                buffer,
                linear: l,
                extent: e,
            } => {
                let b = self.buffer(buffer)?;
                format!(
                    "from = {}\nto = {}\nsize = {}\n",
                    image(self, texture)?,
                    linear(&b, l),
                    extent(e)
                )
            }
            Command::TextureToTexture {
                source,
                destination,
                extent: e,
            } => format!(
                "from = {}\nto = {}\nsize = {}\n",
                image(self, source)?,
                image(self, destination)?,
                extent(e)
            ),
            Command::ClearTexture {
                texture,
                levels,
                layers,
            } => {
                // One clear per level and layer (or depth slice).
                let mut out = Vec::new();
                for mip in levels.clone() {
                    let [w, h, d] = texture.level_extent(mip);
                    let slices = if texture.dimension == wgpu::TextureDimension::D3 {
                        0..d
                    } else {
                        layers.clone()
                    };
                    for z in slices {
                        let place = crate::texture::TextureCopy {
                            texture: texture.clone(),
                            mip_level: mip,
                            origin: wgpu::Origin3d { x: 0, y: 0, z },
                            block: 0,
                        };
                        out.push(format!("to = {}\nsize = [{w}, {h}, 1]\n", image(self, &place)?));
                    }
                }
                out.join("\n[[pass.copy]]\n")
            }
            Command::ResolveQueries {
                set,
                queries,
                buffer,
                offset,
            } => {
                let from = self.query_set(set)?;
                format!(
                    "from = {{ buffer = {}, offset = {} }}\nto = {{ buffer = {}, offset = {offset} }}\nsize = {}\n",
                    val(&from),
                    8 * u64::from(queries.start),
                    val(&self.buffer(buffer)?),
                    8 * u64::from(queries.end - queries.start)
                )
            }
            Command::Render(_) | Command::Dispatch(_) | Command::Marker(_) => String::new(),
        })
    }

    fn flush_copies(&mut self, copies: &mut Vec<String>) {
        if copies.is_empty() {
            return;
        }
        copies.retain(|c| !c.is_empty());
        if copies.is_empty() {
            return;
        }
        self.passes.push_str("\n[[pass]]\nkind = \"copy\"\n");
        for c in copies.drain(..) {
            let _ = write!(self.passes, "\n[[pass.copy]]\n{c}");
        }
    }

    /// The target an attachment's view (one level and layer or depth
    /// slice) renders into.
    fn attachment(&mut self, v: &TextureView) -> Result<String, String> {
        self.subresource(&v.texture, v.base_mip_level, v.base_array_layer)
    }

    fn render_pass(&mut self, r: &RenderPassCommands) -> Result<(), String> {
        let mut colors = Vec::new();
        for c in &r.colors {
            let Some(c) = c else {
                return Err(
                    "a render pass with an empty colour attachment slot is not captured yet".into(),
                );
            };
            let target = self.attachment(&c.view)?;
            let mut item = format!("target = {}", val(&target));
            if let wgpu::LoadOp::Clear(k) = c.ops.load {
                let _ = write!(
                    item,
                    ", clear = [{:?}, {:?}, {:?}, {:?}]",
                    k.r, k.g, k.b, k.a
                );
            }
            if let Some(res) = &c.resolve {
                let name = self.attachment(res)?;
                let _ = write!(item, ", resolve = {}", val(&name));
                self.outputs.retain(|o| *o != name);
                self.outputs.push(name);
            }
            if c.ops.store == wgpu::StoreOp::Discard {
                item.push_str(", store = \"discard\"");
            } else {
                self.outputs.retain(|o| *o != target);
                self.outputs.push(target);
            }
            colors.push(format!("{{ {item} }}"));
        }
        let mut pass = format!("\n[[pass]]\ncolor = [{}]\n", colors.join(", "));
        if let Some(d) = &r.depth {
            let target = self.attachment(&d.view)?;
            let mut item = format!("target = {}", val(&target));
            if let Some(wgpu::Operations {
                load: wgpu::LoadOp::Clear(z),
                ..
            }) = d.depth_ops
            {
                let _ = write!(item, ", clear = {z:?}");
            }
            if let Some(wgpu::Operations {
                load: wgpu::LoadOp::Clear(s),
                ..
            }) = d.stencil_ops
            {
                let _ = write!(item, ", stencil-clear = {s}");
            }
            if d.depth_ops
                .is_some_and(|o| o.store == wgpu::StoreOp::Discard)
            {
                item.push_str(", store = \"discard\"");
            }
            if d.stencil_ops
                .is_some_and(|o| o.store == wgpu::StoreOp::Discard)
            {
                item.push_str(", stencil-store = \"discard\"");
            }
            let _ = writeln!(pass, "depth = {{ {item} }}");
        }
        for draw in &r.draws {
            pass.push_str(&self.draw(draw)?);
        }
        self.passes.push_str(&pass);
        Ok(())
    }

    fn draw(&mut self, d: &Draw) -> Result<String, String> {
        let p = &d.pipeline;
        let (Some((vertex, fragment)), (Some(vs), fs)) = (&p.stages, &p.sources) else {
            return Ok(String::new());
        };
        let mut out = format!(
            "\n[[pass.draw]]\n# render pipeline {}\nshader = {}\nvertex-entry = {}\n",
            val(&p.label),
            val(&self.shader(vs)?),
            val(&vertex.entry)
        );
        if let (Some(f), Some(fs)) = (fragment, fs) {
            let file = self.shader(fs)?;
            if fs.source != vs.source {
                let _ = writeln!(out, "fragment-shader = {}", val(&file));
            }
            let _ = writeln!(out, "fragment-entry = {}", val(&f.entry));
            if fs.overrides != vs.overrides && !fs.overrides.is_empty() && !vs.overrides.is_empty()
            {
                return Err(format!(
                    "render pipeline `{}` sets different override constants per stage: not captured yet",
                    p.label
                ));
            }
        }
        let overrides = match fs {
            Some(fs) if vs.overrides.is_empty() => &fs.overrides,
            _ => &vs.overrides,
        };
        push_overrides(&mut out, overrides);
        self.primitive(&mut out, p)?;
        // Vertex and index buffers.
        let mut slots = Vec::new();
        for (k, layout) in p.vertex_buffers.iter().enumerate() {
            let layout = layout.clone().unwrap_or(
                wgsim_runtime::render::input_assembly::VertexBufferLayout {
                    array_stride: 0,
                    step_mode: wgpu::VertexStepMode::Vertex,
                    attributes: Vec::new(),
                },
            );
            let Some(Some(b)) = d.vertex_buffers.get(k) else {
                return Err(format!("vertex buffer slot {k} is not bound"));
            };
            let name = self.buffer(&b.buffer)?;
            let attributes: Vec<String> = layout
                .attributes
                .iter()
                .map(|a| {
                    format!(
                        "{{ location = {}, format = {}, offset = {} }}",
                        a.shader_location,
                        val(&a.format),
                        a.offset
                    )
                })
                .collect();
            slots.push(format!(
                "  {{ buffer = {}, offset = {}, size = {}, stride = {}, step-mode = {}, attributes = [{}] }},\n",
                val(&name),
                b.offset,
                b.size,
                layout.array_stride,
                val(&layout.step_mode),
                attributes.join(", ")
            ));
        }
        if !slots.is_empty() {
            let _ = writeln!(out, "vertex-buffers = [\n{}]", slots.concat());
        }
        let indexed = matches!(
            d.kind,
            DrawKind::Indexed { .. } | DrawKind::Indirect { indexed: true, .. }
        );
        if let Some((b, format)) = d.index.as_ref().filter(|_| indexed) {
            let name = self.buffer(&b.buffer)?;
            let _ = writeln!(
                out,
                "index-buffer = {{ buffer = {}, format = {}, offset = {}, size = {} }}",
                val(&name),
                val(format),
                b.offset,
                b.size
            );
        }
        match &d.kind {
            DrawKind::Direct {
                vertices,
                instances,
            } => {
                let _ = writeln!(
                    out,
                    "first-vertex = {}\nvertices = {}\nfirst-instance = {}\ninstances = {}",
                    vertices.start,
                    vertices.len(),
                    instances.start,
                    instances.len()
                );
            }
            DrawKind::Indexed {
                indices,
                base_vertex,
                instances,
            } => {
                let _ = writeln!(
                    out,
                    "first-index = {}\nindices = {}\nbase-vertex = {base_vertex}\nfirst-instance = {}\ninstances = {}",
                    indices.start,
                    indices.len(),
                    instances.start,
                    instances.len()
                );
            }
            DrawKind::Indirect {
                buffer,
                offset,
                indexed,
            } => {
                let name = self.buffer(buffer)?;
                let key = if *indexed {
                    "draw-indexed-indirect"
                } else {
                    "draw-indirect"
                };
                let _ = writeln!(
                    out,
                    "{key} = {{ buffer = {}, offset = {offset} }}",
                    val(&name)
                );
            }
        }
        if let Some((set, q)) = &d.occlusion {
            let name = self.query_set(set)?;
            let _ = writeln!(
                out,
                "occlusion-query = {{ buffer = {}, offset = {} }}",
                val(&name),
                8 * u64::from(*q)
            );
        }
        let s = &d.state;
        if let Some(v) = &s.viewport {
            let _ = writeln!(
                out,
                "viewport = {{ x = {:?}, y = {:?}, width = {:?}, height = {:?}, min-depth = {:?}, max-depth = {:?} }}",
                v.x, v.y, v.width, v.height, v.min_depth, v.max_depth
            );
        }
        if let Some(r) = &s.scissor {
            let _ = writeln!(
                out,
                "scissor = [{}, {}, {}, {}]",
                r.x, r.y, r.width, r.height
            );
        }
        let [r, g, b, a] = s.blend_constant;
        let _ = writeln!(out, "blend-constant = [{r:?}, {g:?}, {b:?}, {a:?}]");
        let bind = self.bind(&d.groups)?;
        let _ = writeln!(out, "bind = {bind}");
        if !d.immediates.is_empty() {
            let name = self.immediates(&d.immediates)?;
            let _ = writeln!(out, "immediates = {{ buffer = {} }}", val(&name));
        }
        if let Some(ds) = &p.depth_stencil {
            let _ = writeln!(
                out,
                "depth-compare = {}\ndepth-write = {}",
                val(&ds.depth_compare.unwrap_or(wgpu::CompareFunction::Always)),
                ds.depth_write_enabled.unwrap_or(false)
            );
            let bias = ds.bias;
            if bias.constant != 0 || bias.slope_scale != 0.0 || bias.clamp != 0.0 {
                let _ = writeln!(
                    out,
                    "depth-bias = {{ constant = {}, slope-scale = {:?}, clamp = {:?} }}",
                    bias.constant, bias.slope_scale, bias.clamp
                );
            }
            let st = &ds.stencil;
            let face = |f: &wgpu::StencilFaceState| {
                format!(
                    "{{ compare = {}, fail = {}, depth-fail = {}, pass = {} }}",
                    val(&f.compare),
                    val(&f.fail_op),
                    val(&f.depth_fail_op),
                    val(&f.pass_op)
                )
            };
            let _ = writeln!(
                out,
                "stencil = {{ front = {}, back = {}, read-mask = {}, write-mask = {}, reference = {} }}",
                face(&st.front),
                face(&st.back),
                st.read_mask,
                st.write_mask,
                s.stencil_reference
            );
        }
        Ok(out)
    }

    /// Primitive, multisample and colour-target state.
    fn primitive(
        &mut self,
        out: &mut String,
        p: &crate::render::RenderShared,
    ) -> Result<(), String> {
        let pr = &p.primitive;
        if pr.unclipped_depth || pr.polygon_mode != wgpu::PolygonMode::Fill || pr.conservative {
            return Err(format!(
                "render pipeline `{}`: unclipped depth, polygon modes and conservative rasterization are not captured",
                p.label
            ));
        }
        let _ = writeln!(out, "topology = {}", val(&pr.topology));
        if let Some(f) = pr.strip_index_format {
            let _ = writeln!(out, "strip-index-format = {}", val(&f));
        }
        let _ = writeln!(out, "front-face = {}", val(&pr.front_face));
        if let Some(c) = pr.cull_mode {
            let _ = writeln!(out, "cull = {}", val(&c));
        }
        let ms = &p.multisample;
        if ms.alpha_to_coverage_enabled {
            out.push_str("alpha-to-coverage = true\n");
        }
        if ms.mask & 0xffff_ffff != 0xffff_ffff {
            let _ = writeln!(out, "sample-mask = {}", ms.mask & 0xffff_ffff);
        }
        let states: Vec<&wgpu::ColorTargetState> = p.targets.iter().flatten().collect();
        if p.targets.len() != states.len() {
            return Err(format!(
                "render pipeline `{}`: an empty colour target slot is not captured yet",
                p.label
            ));
        }
        let blend = |b: &wgpu::BlendState| {
            let comp = |c: &wgpu::BlendComponent| {
                format!(
                    "{{ src = {}, dst = {}, operation = {} }}",
                    val(&c.src_factor),
                    val(&c.dst_factor),
                    val(&c.operation)
                )
            };
            format!(
                "{{ color = {}, alpha = {} }}",
                comp(&b.color),
                comp(&b.alpha)
            )
        };
        let mask = |m: wgpu::ColorWrites| -> String {
            let letters: String = [
                (wgpu::ColorWrites::RED, 'r'),
                (wgpu::ColorWrites::GREEN, 'g'),
                (wgpu::ColorWrites::BLUE, 'b'),
                (wgpu::ColorWrites::ALPHA, 'a'),
            ]
            .iter()
            .filter(|(w, _)| m.contains(*w))
            .map(|(_, c)| *c)
            .collect();
            val(&letters)
        };
        let Some(first) = states.first() else {
            return Ok(());
        };
        let same = states
            .iter()
            .all(|s| s.blend == first.blend && s.write_mask == first.write_mask);
        if same {
            if let Some(b) = &first.blend {
                let _ = writeln!(out, "blend = {}", blend(b));
            }
            let _ = writeln!(out, "write-mask = {}", mask(first.write_mask));
        } else {
            let entries: Vec<String> = states
                .iter()
                .map(|s| {
                    let b = s
                        .blend
                        .as_ref()
                        .map(|b| format!("blend = {}, ", blend(b)))
                        .unwrap_or_default();
                    format!("{{ {b}write-mask = {} }}", mask(s.write_mask))
                })
                .collect();
            let _ = writeln!(out, "color-targets = [{}]", entries.join(", "));
        }
        Ok(())
    }
}

fn push_overrides(out: &mut String, overrides: &[(String, f64)]) {
    if overrides.is_empty() {
        return;
    }
    let items: Vec<String> = overrides
        .iter()
        .map(|(k, v)| format!("{} = {v:?}", val(k)))
        .collect();
    let _ = writeln!(out, "overrides = {{ {} }}", items.join(", "));
}

/// Level `mip`, layer `layer` of a texture rendered into, in the layout
/// of a scene target's `file`: colour texels (every sample), or every
/// depth as an `f32` and then every stencil byte.
fn subresource_bytes(t: &TextureShared, mip: u32, layer: u32) -> Result<Vec<u8>, String> {
    let [w, h, _] = t.level_extent(mip);
    if let Some(texels) = t.texels() {
        // A multisampled texture has one level and layer, every sample.
        let bytes = if t.sample_count > 1 {
            texels.read_bytes(0, 0..texels.level_byte_len(0))
        } else {
            texels
                .read_region(mip, [0, 0, layer], [w, h, 1])
                .map_err(|e| e.0)?
        };
        return Ok(if t.format.is_depth_stencil_format() {
            depth_planes(t.format, &bytes)
        } else {
            bytes
        });
    }
    let images = t
        .images()
        .ok_or_else(|| format!("{} is invalid", t.name()))?;
    match images.get((mip * t.layers() + layer) as usize) {
        Some(Image::Color(c)) => Ok(c.bytes().to_vec()),
        Some(Image::Depth(d)) => Ok(depth_image_bytes(d)),
        None => Err(format!("{} has no level {mip}, layer {layer}", t.name())),
    }
}

/// A depth texture's texel bytes as a depth target's file: the depths as
/// `f32`s, then a zero stencil byte each.
fn depth_planes(format: wgpu::TextureFormat, bytes: &[u8]) -> Vec<u8> {
    let depths = crate::render::depth_from_bytes(format, bytes);
    let mut out: Vec<u8> = depths.iter().flat_map(|z| z.to_le_bytes()).collect();
    out.resize(out.len() + depths.len(), 0);
    out
}

/// A depth-stencil attachment as a depth target's file.
fn depth_image_bytes(d: &wgsim_runtime::render::attachment::DepthStencilAttachment) -> Vec<u8> {
    // Both planes, each of one value per sample.
    let n = (d.width() * d.height() * d.samples()) as usize;
    let mut depth = d.depth().to_vec();
    depth.resize(n, 0.0);
    let mut out: Vec<u8> = depth.iter().flat_map(|z| z.to_le_bytes()).collect();
    let mut stencil = d.stencil().to_vec();
    stencil.resize(n, 0);
    out.extend_from_slice(&stencil);
    out
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn submission_ranges_parse_or_say_why_not() {
        use crate::CaptureSubmissions::*;
        assert_eq!(parse_submissions("3"), Ok(Numbered(3..=3)));
        assert_eq!(parse_submissions("2..5"), Ok(Numbered(2..=5)));
        assert_eq!(parse_submissions("2..=5"), Ok(Numbered(2..=5)));
        assert_eq!(parse_submissions("7.."), Ok(Numbered(7..=u64::MAX)));
        assert_eq!(parse_submissions("markers"), Ok(BetweenMarkers));
        assert!(parse_submissions("0").unwrap_err().contains("`0`"));
        assert!(parse_submissions("5..2").unwrap_err().contains("empty"));
        assert!(parse_submissions("x..2").unwrap_err().contains("`x`"));
    }

    #[test]
    fn names_are_plain_and_keys_bare_where_toml_allows() {
        assert_eq!(clean("my texture #1"), "-my-texture--1");
        assert_eq!(clean(""), "");
        assert_eq!(key("b0-vertices"), "b0-vertices");
        assert_eq!(key("a.b"), "\"a.b\"");
    }
}
