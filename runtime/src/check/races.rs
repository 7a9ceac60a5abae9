//! `--check races`: the data races of a compute dispatch, in the terms of
//! WGSL's memory model.
//!
//! Two accesses to the same 32-bit word *race* when they come from
//! different invocations, at least one writes, neither is atomic, and
//! nothing orders them:
//!
//! - `var<workgroup>` memory: a `workgroupBarrier()` orders the accesses of
//!   a workgroup before it with those after it; each workgroup has its own
//!   memory, so workgroups never race on it.
//! - `var<storage, read_write>` memory: a `storageBarrier()` orders the
//!   storage accesses of a workgroup the same way; **nothing** orders the
//!   accesses of two workgroups of one dispatch.
//!
//! (Uniform and read-only storage buffers are never written, so never
//! raced on; atomics do not race with atomics, and WGSL allows no other
//! access to an atomic.)
//!
//! # How
//!
//! The VM shows the checker every access of every lane
//! ([`wgsim_vm::exec::Observer`]). Within a workgroup, time is cut into
//! *epochs* by the barriers (one count per barrier kind); every access
//! belongs to one. For each word touched in the current epoch the checker
//! keeps the two lowest-indexed invocations that wrote it and the two that
//! read it (each with the first instruction it used): that is enough to
//! tell whether two different invocations conflicted, and the choice does
//! not depend on the order in which warps ran, so the reports are the same
//! at every warp width. When the epoch ends (the barrier is released, or
//! the workgroup ends) the touched words are examined in address order.
//! For storage memory it also keeps, for the whole dispatch, the two
//! lowest-numbered workgroups that wrote each word and the two that read
//! it: any pair from different workgroups races. These are examined when
//! the dispatch ends. The shadow state is therefore bounded by the memory:
//! at most [`SHADOW_LIMIT`] bytes, allocated in pages as words are first
//! touched; accesses beyond it are counted as unchecked, never guessed at.
//!
//! Reports are merged per (variable, kind, pair of source lines): the first
//! element found, and how many elements share that pair. At most
//! [`MAX_REPORTS_PER_VARIABLE`] pairs are reported per variable; the rest
//! are counted.

use std::collections::{BTreeMap, HashMap};
use std::fmt;
use wgsim_vm::bytecode::{
    layout::describe_offset, Barrier, MemoryKind, MemorySlot, Pc, Program, SourceLoc,
};
use wgsim_vm::exec::{Access, AccessKind, Observer, TexelAccess};
use wgsim_vm::texture::{Query, TextureUnit};

use super::invocation::{Invocation, Numbering, RenderNumbering};

/// The most bytes of shadow state one dispatch keeps (beyond it, accesses
/// to words not yet tracked are counted as unchecked).
pub const SHADOW_LIMIT: u64 = 1 << 30;

/// The most distinct reports (pairs of source lines) per variable.
pub const MAX_REPORTS_PER_VARIABLE: usize = 8;

/// Whether the two accesses of a race both write.
#[derive(Clone, Copy, PartialEq, Eq, PartialOrd, Ord, Debug, Hash)]
pub enum RaceKind {
    /// Both write: which value remains depends on scheduling.
    WriteWrite,
    /// One writes, the other reads: the value read depends on scheduling.
    WriteRead,
}

impl fmt::Display for RaceKind {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(match self {
            RaceKind::WriteWrite => "write-write",
            RaceKind::WriteRead => "write-read",
        })
    }
}

/// One of the two accesses of a race.
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct RaceAccess {
    pub invocation: Invocation,
    pub write: bool,
    /// The instruction, in its program.
    pub pc: Pc,
    /// The shader file and where in it (1-based; 0 when the program has
    /// no locations).
    pub file: String,
    pub line: u32,
    pub column: u32,
}

/// A data race: two accesses to `element` that nothing orders.
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct Race {
    pub kind: RaceKind,
    /// The WGSL variable (`tile`, `out`).
    pub variable: String,
    /// The first element found racing between these two lines
    /// (`tile[3]`, `out.data[17].x`).
    pub element: String,
    /// `var<workgroup>` or `var<storage>` memory.
    pub workgroup_memory: bool,
    /// A storage texture's texel (`element` is `canvas(3, 4)`).
    pub texture: bool,
    /// The write (for a write-read race), else the lower-numbered invocation.
    pub first: RaceAccess,
    pub second: RaceAccess,
    /// How many words of the variable race between the same two lines.
    pub elements: u64,
}

impl Race {
    /// Whether the two accesses are in different workgroups of a dispatch.
    pub fn between_workgroups(&self) -> bool {
        self.first.invocation.workgroup_id() != self.second.invocation.workgroup_id()
    }

    /// Whether the two accesses are made by a render pass's shaders.
    pub fn in_render_pass(&self) -> bool {
        self.first.invocation.workgroup_id().is_none()
    }

    /// What would order the two accesses, in WGSL's terms.
    pub fn remedy(&self) -> String {
        let (a, b) = (self.first.line, self.second.line);
        if self.in_render_pass() {
            "nothing orders the storage accesses of a render pass's vertex and fragment \
             invocations, not even draw order or overlapping primitives: use atomics, let \
             only one invocation access the element, or move the accesses to different passes"
                .to_string()
        } else if self.between_workgroups() {
            "no barrier orders storage accesses of different workgroups of one dispatch: \
             use atomics, or split the work into two dispatches"
                .to_string()
        } else {
            let barrier = match (self.workgroup_memory, self.texture) {
                (true, _) => "workgroupBarrier()",
                (false, true) => "textureBarrier()",
                (false, false) => "storageBarrier()",
            };
            if a == b {
                format!(
                    "line {a} races with itself in another invocation: in a loop, a {barrier} \
                     at the end of the loop's body orders one iteration's accesses before the \
                     next's; otherwise let only one invocation access the element, or use atomics"
                )
            } else {
                format!("a {barrier} between line {a} and line {b} would order them")
            }
        }
    }
}

/// What the race checker found in one dispatch.
#[derive(Clone, Debug, Default, PartialEq, Eq)]
pub struct RaceReport {
    pub races: Vec<Race>,
    /// Per variable, the reports left out past [`MAX_REPORTS_PER_VARIABLE`]
    /// (pairs of lines, each possibly over many elements).
    pub omitted: Vec<(String, u64)>,
    /// Accesses not checked because the shadow state reached [`SHADOW_LIMIT`].
    pub unchecked_accesses: u64,
}

impl RaceReport {
    /// The report as text, one race per paragraph.
    pub fn to_text(&self) -> String {
        let mut out = String::new();
        for r in &self.races {
            let side = |s: &RaceAccess| {
                format!(
                    "{} at {}:{}:{} by {}",
                    if s.write { "write" } else { "read " },
                    s.file,
                    s.line,
                    s.column,
                    s.invocation
                )
            };
            let space = match (r.workgroup_memory, r.texture) {
                (true, _) => "var<workgroup>",
                (false, true) => "storage texture",
                (false, false) => "var<storage>",
            };
            let more = match r.elements {
                0 | 1 => String::new(),
                n => format!(" (and {} more elements of `{}`)", n - 1, r.variable),
            };
            out.push_str(&format!(
                "race: {} on `{}` ({space} {}){more}\n  {}\n  {}\n  {}\n",
                r.kind,
                r.element,
                r.variable,
                side(&r.first),
                side(&r.second),
                r.remedy()
            ));
        }
        for (var, n) in &self.omitted {
            out.push_str(&format!(
                "race: {n} more pairs of racing lines on `{var}` not shown\n"
            ));
        }
        if self.unchecked_accesses > 0 {
            out.push_str(&format!(
                "race check: {} accesses not checked (the checker's shadow memory reached {} MiB)\n",
                self.unchecked_accesses,
                SHADOW_LIMIT >> 20
            ));
        }
        out
    }

    /// The report as JSON (for `--json`).
    pub fn to_json(&self) -> serde_json::Value {
        let side = |s: &RaceAccess| {
            let mut fields = s.invocation.json_fields();
            for (k, v) in [
                (
                    "access",
                    serde_json::json!(if s.write { "write" } else { "read" }),
                ),
                ("file", serde_json::json!(s.file)),
                ("line", serde_json::json!(s.line)),
                ("column", serde_json::json!(s.column)),
            ] {
                fields.insert(k.to_string(), v);
            }
            serde_json::Value::Object(fields)
        };
        serde_json::json!({
            "races": self.races.iter().map(|r| serde_json::json!({
                "kind": r.kind.to_string(),
                "variable": r.variable,
                "element": r.element,
                "space": match (r.workgroup_memory, r.texture) {
                    (true, _) => "workgroup",
                    (false, true) => "texture",
                    (false, false) => "storage",
                },
                "elements": r.elements,
                "first": side(&r.first),
                "second": side(&r.second),
                "remedy": r.remedy(),
            })).collect::<Vec<_>>(),
            "omitted": self.omitted.iter().map(|(v, n)| serde_json::json!({
                "variable": v, "pairs": n,
            })).collect::<Vec<_>>(),
            "unchecked_accesses": self.unchecked_accesses,
        })
    }
}

/// An access as the shadow state keeps it: who, and the first
/// instruction it made that kind of access with. `wg == NONE`: empty.
#[derive(Clone, Copy, PartialEq, Eq, Debug)]
struct Who {
    wg: u32,
    local: u32,
    pc: Pc,
}

const NONE: u32 = u32::MAX;
const EMPTY: Who = Who {
    wg: NONE,
    local: NONE,
    pc: 0,
};

impl Who {
    fn is_some(self) -> bool {
        self.wg != NONE
    }
}

/// The two smallest accessors of a word, distinct by `key` (the local
/// index within an epoch, the workgroup across a dispatch); for one key,
/// the smallest local index, and for one invocation its first access.
#[derive(Clone, Copy, PartialEq, Eq, Debug)]
struct Two([Who; 2]);

impl Two {
    const EMPTY: Two = Two([EMPTY; 2]);

    fn keep(&mut self, who: Who, key: fn(Who) -> u64) {
        for i in 0..2 {
            let cur = self.0[i];
            if !cur.is_some() {
                self.0[i] = who;
                return;
            }
            if key(cur) == key(who) {
                if (who.wg, who.local) < (cur.wg, cur.local) {
                    self.0[i] = who;
                }
                return;
            }
            if key(who) < key(cur) {
                if i == 0 {
                    self.0[1] = self.0[0];
                }
                self.0[i] = who;
                return;
            }
        }
    }
}

/// The accessors of one word: the two smallest writers and readers.
#[derive(Clone, Copy, PartialEq, Eq, Debug)]
struct Word {
    writers: Two,
    readers: Two,
}

impl Word {
    const EMPTY: Word = Word {
        writers: Two::EMPTY,
        readers: Two::EMPTY,
    };

    fn keep(&mut self, who: Who, write: bool, key: fn(Who) -> u64) {
        if write {
            self.writers.keep(who, key)
        } else {
            self.readers.keep(who, key)
        }
    }

    /// The conflicting pairs among the accessors kept (at most one per
    /// kind): two writers with different keys, and a writer and a reader
    /// with different keys (the writer first).
    fn conflicts(&self, key: fn(Who) -> u64) -> [Option<(RaceKind, Who, Who)>; 2] {
        let [w0, w1] = self.writers.0;
        let [r0, r1] = self.readers.0;
        let ww = (w0.is_some() && w1.is_some()).then_some((RaceKind::WriteWrite, w0, w1));
        let differ = |w: Who, r: Who| w.is_some() && r.is_some() && key(w) != key(r);
        let wr = [(w0, r0), (w0, r1), (w1, r0)]
            .into_iter()
            .find(|&(w, r)| differ(w, r))
            .map(|(w, r)| (RaceKind::WriteRead, w, r));
        [ww, wr]
    }
}

fn by_local(w: Who) -> u64 {
    w.local.into()
}

fn by_workgroup(w: Who) -> u64 {
    w.wg.into()
}

/// The whole invocation (in a render pass, where every invocation is
/// unordered with every other).
fn by_invocation(w: Who) -> u64 {
    u64::from(w.wg) << 32 | u64::from(w.local)
}

/// How the checker tracks one memory of the program.
#[derive(Clone)]
enum Tracked {
    /// Never written (uniform, read-only storage): nothing to check.
    No,
    /// `var<workgroup>`: per epoch only.
    Workgroup,
    /// `var<storage, read_write>`: per epoch, and across workgroups in
    /// pages of [`PAGE`] words allocated when first touched.
    Storage { pages: Vec<Option<Box<[Word]>>> },
}

const PAGE: usize = 1024;

/// Where a report is merged: the variable, the kind, both lines (with
/// their file: `file << 32 | line`), and whether the accesses are in
/// different workgroups.
type Key = (u16, usize, RaceKind, u64, u64, bool);

/// A memory of the running program that the checker does not track.
const UNTRACKED: u16 = u16::MAX;

/// A program whose accesses the checker sees: its instructions are
/// numbered from `base` in the checker's code space.
#[derive(Clone)]
struct CodeSpace {
    base: Pc,
    file: String,
    /// Its memories' indices among the checker's ([`UNTRACKED`]: none).
    memories: Vec<u16>,
    /// Its texture slots' indices among the checker's memories (storage
    /// textures of a render pass; [`UNTRACKED`] for the rest).
    textures: Vec<u16>,
}

/// The race checker of one dispatch: an [`Observer`] for its warps, told
/// by the dispatch where each warp's lanes start, and when barriers are
/// released and workgroups end.
#[derive(Clone)]
pub struct RaceChecker {
    /// What the reports need of the programs (owned, so that a debugger
    /// session can keep a checker beside its program): the memories
    /// tracked (a dispatch's program's; a render pass's buffers, each as
    /// the first program to bind it declares it), and the source location
    /// of every instruction of every program, one code space after another.
    memories: Vec<MemorySlot>,
    locs: Vec<SourceLoc>,
    programs: Vec<CodeSpace>,
    /// The running program.
    program: usize,
    /// How invocations are numbered (`Who::wg`, `Who::local`).
    numbering: Numbering,
    /// In a render pass no barrier orders anything: accesses are checked
    /// between invocations over the whole pass, never per epoch.
    render: bool,
    /// Per tracked memory: its size in words and how it is tracked.
    words: Vec<usize>,
    tracked: Vec<Tracked>,
    /// The workgroup running (its linear index) and the local index of
    /// lane 0 of the warp running.
    wg: u32,
    warp_base: u32,
    /// In a render pass: the number of each lane's invocation.
    lanes: Vec<(u32, u32)>,
    /// Render-pass buffers (`false`) and storage textures (`true`)
    /// already tracked, by identity.
    buffers: HashMap<(bool, usize), u16>,
    /// Per tracked memory, for a storage texture: its texels' extent
    /// (width, height, depth or layers), to name a texel.
    extents: Vec<Option<[u32; 3]>>,
    /// The words touched in the current epoch, per barrier kind.
    /// Indexed by [`WORKGROUP`], [`STORAGE`], [`TEXTURE`].
    epochs: [Epoch; 3],
    shadow_bytes: u64,
    /// [`SHADOW_LIMIT`], or less in tests.
    shadow_limit: u64,
    unchecked: u64,
    found: BTreeMap<Key, Race>,
    /// The words each report covers (to count distinct elements).
    elements: HashMap<Key, std::collections::HashSet<u32>>,
    /// Discovery order of `found`'s keys, so reports read in the order
    /// their races happened.
    order: Vec<Key>,
    per_variable: HashMap<(u16, usize), usize>,
    omitted: BTreeMap<(u16, usize), u64>,
    omitted_keys: std::collections::HashSet<Key>,
    /// While set, each access that races with one made before it is
    /// recorded in `hits` as it happens (the debugger's `break race`).
    watch: bool,
    hits: Vec<RaceHit>,
}

/// An access that raced with an earlier one, seen as it happened
/// ([`RaceChecker::watch`]).
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct RaceHit {
    /// The lane of the warp that made it, and what it did.
    pub lane: u32,
    pub write: bool,
    pub kind: RaceKind,
    /// The element (`partial[4]`).
    pub element: String,
    pub workgroup_memory: bool,
    /// The earlier access it races with.
    pub other: RaceAccess,
}

impl RaceChecker {
    /// A checker for a dispatch of `groups` workgroups of `program`, whose
    /// memories (in the program's order) hold `words[i]` 32-bit words.
    pub fn new(program: &Program, groups: [u32; 3], words: Vec<usize>) -> RaceChecker {
        let tracked = program
            .memories
            .iter()
            .zip(&words)
            .map(|(slot, &n)| match slot.kind {
                MemoryKind::Workgroup => Tracked::Workgroup,
                MemoryKind::Storage { read_only: false } => Tracked::Storage {
                    pages: (0..n.div_ceil(PAGE)).map(|_| None).collect(),
                },
                _ => Tracked::No,
            })
            .collect();
        RaceChecker {
            memories: program.memories.clone(),
            locs: program.debug.locs.clone(),
            programs: vec![CodeSpace {
                base: 0,
                file: program.debug.file.clone(),
                memories: (0..program.memories.len() as u16).collect(),
                textures: Vec::new(),
            }],
            extents: vec![None; program.memories.len()],
            words,
            tracked,
            ..RaceChecker::blank(Numbering::Dispatch {
                groups,
                workgroup_size: program.workgroup_size,
            })
        }
    }

    /// A checker of nothing yet, numbering invocations by `numbering`.
    fn blank(numbering: Numbering) -> RaceChecker {
        RaceChecker {
            memories: Vec::new(),
            locs: Vec::new(),
            programs: Vec::new(),
            program: 0,
            render: matches!(numbering, Numbering::RenderPass(_)),
            numbering,
            words: Vec::new(),
            tracked: Vec::new(),
            wg: 0,
            warp_base: 0,
            lanes: Vec::new(),
            buffers: HashMap::new(),
            extents: Vec::new(),
            epochs: Default::default(),
            shadow_bytes: 0,
            shadow_limit: SHADOW_LIMIT,
            unchecked: 0,
            found: BTreeMap::new(),
            elements: HashMap::new(),
            order: Vec::new(),
            per_variable: HashMap::new(),
            omitted: BTreeMap::new(),
            omitted_keys: std::collections::HashSet::new(),
            watch: false,
            hits: Vec::new(),
        }
    }

    /// A checker for a render pass: its draws' programs are added with
    /// [`RaceChecker::add_program`], its warps started with
    /// [`RaceChecker::start_render_warp`].
    pub fn render_pass() -> RaceChecker {
        RaceChecker::blank(Numbering::RenderPass(RenderNumbering::default()))
    }

    /// The render pass's draws are numbered by `numbering`.
    pub(super) fn set_numbering(&mut self, numbering: RenderNumbering) {
        self.numbering = Numbering::RenderPass(numbering);
    }

    /// A render pass's draw runs `program`, whose memories are backed by
    /// `buffers` (for each: the buffer's identity and size in words, or
    /// `None` for private memory) and whose textures `textures` serves;
    /// its index for [`RaceChecker::start_render_warp`]. Accesses to one
    /// buffer or storage texture through any binding of any program are
    /// checked against each other. (Sampled textures are not tracked: a
    /// pass may not write what it samples.)
    pub fn add_program(
        &mut self,
        program: &Program,
        buffers: &[Option<(usize, usize)>],
        textures: &dyn TextureUnit,
    ) -> usize {
        let base = self.locs.len() as Pc;
        let mut memories = Vec::with_capacity(program.memories.len());
        for (slot, buffer) in program.memories.iter().zip(buffers) {
            let bound = matches!(slot.kind, MemoryKind::Uniform | MemoryKind::Storage { .. });
            let m = match *buffer {
                Some((id, words)) if bound => self.track((false, id), words, None, || slot.clone()),
                _ => UNTRACKED,
            };
            memories.push(m);
        }
        let mut texture_memories = Vec::with_capacity(program.textures.len());
        for (t, slot) in program.textures.iter().enumerate() {
            texture_memories.push(self.track_texture(t as u32, slot, textures));
        }
        self.locs.extend_from_slice(&program.debug.locs);
        self.locs
            .resize(base as usize + program.code.len(), SourceLoc::default());
        self.programs.push(CodeSpace {
            base,
            file: program.debug.file.clone(),
            memories,
            textures: texture_memories,
        });
        self.programs.len() - 1
    }

    /// The checker's memory for the buffer or texture `id` of `words`
    /// words (texels), tracked from its first binding on.
    fn track(
        &mut self,
        id: (bool, usize),
        words: usize,
        extent: Option<[u32; 3]>,
        slot: impl FnOnce() -> MemorySlot,
    ) -> u16 {
        if let Some(&m) = self.buffers.get(&id) {
            return m;
        }
        if self.memories.len() >= UNTRACKED as usize {
            return UNTRACKED;
        }
        self.memories.push(slot());
        self.words.push(words);
        self.extents.push(extent);
        self.tracked.push(Tracked::Storage {
            pages: (0..words.div_ceil(PAGE)).map(|_| None).collect(),
        });
        let m = self.memories.len() as u16 - 1;
        self.buffers.insert(id, m);
        m
    }

    /// A warp of render program `program` (from
    /// [`RaceChecker::add_program`]) is about to run; `lanes[i]` numbers
    /// lane `i`'s invocation ([`RenderNumbering`]).
    pub fn start_render_warp(&mut self, program: usize, lanes: &[(u32, u32)]) {
        self.program = program;
        self.lanes.clear();
        self.lanes.extend_from_slice(lanes);
    }

    /// Record races as they happen ([`RaceChecker::take_hits`]) or not.
    pub fn watch(&mut self, on: bool) {
        self.watch = on;
    }

    /// The accesses recorded while watching, since the last call.
    pub fn take_hits(&mut self) -> Vec<RaceHit> {
        std::mem::take(&mut self.hits)
    }

    /// Workgroup `linear` (x fastest) starts.
    pub fn start_workgroup(&mut self, linear: u64) {
        self.wg = linear as u32;
    }

    /// The warp about to run holds local invocation indices from `base`.
    pub fn start_warp(&mut self, base: u32) {
        self.warp_base = base;
    }

    /// Every warp of the workgroup still running waits at a barrier of
    /// `kind`: it is released, ending the epoch of that kind.
    pub fn barrier(&mut self, kind: Barrier) {
        match kind {
            Barrier::Workgroup => self.end_epoch(WORKGROUP),
            Barrier::Storage => self.end_epoch(STORAGE),
            Barrier::Texture => self.end_epoch(TEXTURE),
        }
    }

    /// The workgroup ended: its last epochs end.
    pub fn end_workgroup(&mut self) {
        for e in [WORKGROUP, STORAGE, TEXTURE] {
            self.end_epoch(e);
        }
    }

    /// A round of the workgroup's warps ended this way.
    pub fn end_round(&mut self, end: RoundEnd) {
        match end {
            RoundEnd::Barrier(kind) => self.barrier(kind),
            RoundEnd::Workgroup => self.end_workgroup(),
            RoundEnd::Nothing => {}
        }
    }

    /// The dispatch ended: the races between workgroups, and the report.
    pub fn finish(mut self) -> RaceReport {
        let across = if self.render {
            by_invocation
        } else {
            by_workgroup
        };
        for m in 0..self.tracked.len() {
            let Tracked::Storage { pages } = std::mem::replace(&mut self.tracked[m], Tracked::No)
            else {
                continue;
            };
            for (p, page) in pages.iter().enumerate() {
                let Some(page) = page else { continue };
                for (i, word) in page.iter().enumerate() {
                    let address = ((p * PAGE + i) * 4) as u64;
                    for conflict in word.conflicts(across).into_iter().flatten() {
                        self.found(m as u16, address, conflict);
                    }
                }
            }
        }
        let mut races = Vec::with_capacity(self.order.len());
        for key in &self.order {
            if let Some(r) = self.found.remove(key) {
                races.push(r);
            }
        }
        let omitted = self
            .omitted
            .iter()
            .map(|(&(m, v), &n)| (self.variable_name(m, v), n))
            .collect();
        RaceReport {
            races,
            omitted,
            unchecked_accesses: self.unchecked,
        }
    }

    fn end_epoch(&mut self, e: usize) {
        let epoch = &mut self.epochs[e];
        if epoch.words.is_empty() {
            return;
        }
        self.shadow_bytes = self
            .shadow_bytes
            .saturating_sub(epoch.words.len() as u64 * EPOCH_ENTRY_BYTES);
        let mut words = epoch.take();
        words.sort_unstable_by_key(|&(k, _)| k);
        for &((m, w), word) in &words {
            for conflict in word.conflicts(by_local).into_iter().flatten() {
                self.found(m, w as u64 * 4, conflict);
            }
        }
        words.clear();
        self.epochs[e].words = words;
    }

    /// Merge one conflict on byte `address` of memory `m` into the reports.
    fn found(&mut self, m: u16, address: u64, (kind, a, b): (RaceKind, Who, Who)) {
        let slot = &self.memories[m as usize];
        let var = slot
            .vars
            .iter()
            .rposition(|v| v.offset as u64 <= address)
            .unwrap_or(0);
        let (la, lb) = (self.line(a.pc), self.line(b.pc));
        // Write-write pairs are unordered: one key for both orders.
        let (first, second, la, lb) = if kind == RaceKind::WriteWrite && lb < la {
            (b, a, lb, la)
        } else {
            (a, b, la, lb)
        };
        let key = (m, var, kind, la, lb, self.render || a.wg != b.wg);
        if let Some(race) = self.found.get_mut(&key) {
            let words = self.elements.entry(key).or_default();
            let word = (address / 4) as u32;
            if !words.contains(&word) && self.shadow_bytes + 16 <= self.shadow_limit {
                self.shadow_bytes += 16;
                words.insert(word);
                race.elements = words.len() as u64;
            }
            return;
        }
        let count = self.per_variable.entry((m, var)).or_default();
        if *count >= MAX_REPORTS_PER_VARIABLE {
            // Bounded: at most one key per pair of lines of the program.
            if self.omitted_keys.insert(key) {
                *self.omitted.entry((m, var)).or_default() += 1;
            }
            return;
        }
        *count += 1;
        let element = self.element(m, address);
        let race = Race {
            kind,
            variable: self.variable_name(m, var),
            element,
            workgroup_memory: slot.kind == MemoryKind::Workgroup,
            texture: matches!(self.extents.get(m as usize), Some(Some(_))),
            first: self.side(first, true),
            second: self.side(second, kind == RaceKind::WriteWrite),
            elements: 1,
        };
        self.found.insert(key, race);
        self.elements
            .entry(key)
            .or_default()
            .insert((address / 4) as u32);
        self.order.push(key);
    }

    /// The element at byte `address` of memory `m` (`out.data[17].x`, or
    /// for a storage texture its texel: `canvas(3, 4)`).
    fn element(&self, m: u16, address: u64) -> String {
        let slot = &self.memories[m as usize];
        if let Some(Some([w, h, _])) = self.extents.get(m as usize) {
            let texel = address / 4;
            let (w, h) = (u64::from((*w).max(1)), u64::from((*h).max(1)));
            let (x, y, z) = (texel % w, texel / w % h, texel / (w * h));
            return match z {
                0 => format!("{}({x}, {y})", slot.name),
                _ => format!("{}({x}, {y}, {z})", slot.name),
            };
        }
        describe_offset(&slot.vars, address).unwrap_or_else(|| format!("{}+{address}", slot.name))
    }

    fn variable_name(&self, m: u16, var: usize) -> String {
        let slot = &self.memories[m as usize];
        slot.vars
            .get(var)
            .map_or_else(|| slot.name.clone(), |v| v.name.clone())
    }

    /// The code space holding checker pc `pc`.
    fn code_space(&self, pc: Pc) -> usize {
        self.programs
            .partition_point(|p| p.base <= pc)
            .saturating_sub(1)
    }

    /// The line of checker pc `pc`, with its program's index as the high
    /// half (lines of different files never merge).
    fn line(&self, pc: Pc) -> u64 {
        let line = self.locs.get(pc as usize).map_or(0, |l| l.line);
        (self.code_space(pc) as u64) << 32 | u64::from(line)
    }

    fn side(&self, who: Who, write: bool) -> RaceAccess {
        let loc = self.locs.get(who.pc as usize).copied().unwrap_or_default();
        let space = self.programs.get(self.code_space(who.pc));
        RaceAccess {
            invocation: self.numbering.decode((who.wg, who.local)),
            write,
            pc: who.pc - space.map_or(0, |p| p.base),
            file: space.map_or_else(String::new, |p| p.file.clone()),
            line: loc.line,
            column: loc.column,
        }
    }

    /// Room for `bytes` more shadow state, or `false` (counted unchecked).
    fn reserve(&mut self, bytes: u64) -> bool {
        if self.shadow_bytes + bytes > self.shadow_limit {
            self.unchecked += 1;
            return false;
        }
        self.shadow_bytes += bytes;
        true
    }
}

/// The words touched in one epoch: their accessors in the order first
/// touched, found through a map of indices with a cheap hash (the keys are
/// small integers from the program, not chosen by an adversary).
#[derive(Clone, Default)]
struct Epoch {
    index: HashMap<(u16, u32), u32, std::hash::BuildHasherDefault<WordHasher>>,
    words: Vec<((u16, u32), Word)>,
}

impl Epoch {
    fn get(&self, key: (u16, u32)) -> Option<&Word> {
        self.index.get(&key).map(|&i| &self.words[i as usize].1)
    }

    fn entry(&mut self, key: (u16, u32)) -> &mut Word {
        let next = self.words.len() as u32;
        let i = *self.index.entry(key).or_insert(next);
        if i == next {
            self.words.push((key, Word::EMPTY));
        }
        &mut self.words[i as usize].1
    }

    /// The words, leaving the epoch empty (the map keeps its capacity).
    fn take(&mut self) -> Vec<((u16, u32), Word)> {
        self.index.clear();
        std::mem::take(&mut self.words)
    }
}

/// A multiplicative hash for `(memory, word)` keys.
#[derive(Default)]
struct WordHasher(u64);

impl std::hash::Hasher for WordHasher {
    fn finish(&self) -> u64 {
        self.0
    }
    fn write(&mut self, bytes: &[u8]) {
        for &b in bytes {
            self.write_u64(b as u64);
        }
    }
    fn write_u16(&mut self, v: u16) {
        self.write_u64(v as u64);
    }
    fn write_u32(&mut self, v: u32) {
        self.write_u64(v as u64);
    }
    fn write_u64(&mut self, v: u64) {
        self.0 = (self.0.rotate_left(26) ^ v).wrapping_mul(0x9e37_79b9_7f4a_7c15);
    }
}

/// Level 0 of texture slot `t`: width, height, and depth or layers.
fn texel_extent(textures: &dyn TextureUnit, t: u32) -> Option<[u32; 3]> {
    let [w, h, d] = textures.query(t, Query::Size { level: 0 }).ok()?;
    let layers = textures
        .query(t, Query::NumLayers)
        .map_or(1, |v| v[0].max(1));
    Some([w, h, d.max(1) * layers])
}

/// What one word touched in an epoch costs (key, value and the map's
/// overhead, roughly).
const EPOCH_ENTRY_BYTES: u64 = 64;

impl Observer for RaceChecker {
    fn access(&mut self, a: Access) {
        // Shadow state is kept per 32-bit word: the 2-byte accesses of
        // `f16` values are not tracked (two invocations writing the two
        // halves of one word are no race, and would look like one).
        if a.kind == AccessKind::Atomic || a.bytes != 4 || !a.addr.is_multiple_of(4) {
            return;
        }
        let Some(space) = self.programs.get(self.program) else {
            return;
        };
        let m = match space.memories.get(a.mem.0 as usize) {
            Some(&m) if m != UNTRACKED => m as usize,
            _ => return,
        };
        let Some(&words) = self.words.get(m) else {
            return;
        };
        let word = a.addr / 4;
        if word >= words as u64 {
            return; // out of bounds: nothing is read or written
        }
        let write = a.kind == AccessKind::Write;
        let pc = space.base + a.pc;
        let (wg, local) = match self.lanes.get(a.lane as usize) {
            Some(&number) if self.render => number,
            _ => (self.wg, self.warp_base + a.lane),
        };
        let who = Who { wg, local, pc };
        let key = (m as u16, word as u32);
        let workgroup = match self.tracked[m] {
            Tracked::No => return,
            Tracked::Workgroup => true,
            Tracked::Storage { .. } => false,
        };
        if self.render {
            self.track_across(m, word as usize, who, write, by_invocation);
            return;
        }
        let e = if workgroup { WORKGROUP } else { STORAGE };
        self.record(key, who, write, e);
    }
}

/// The epochs of a workgroup, one per barrier kind: what
/// `workgroupBarrier()`, `storageBarrier()` and `textureBarrier()` order.
const WORKGROUP: usize = 0;
const STORAGE: usize = 1;
const TEXTURE: usize = 2;

impl RaceChecker {
    /// In a dispatch: `who`'s access to word `key` in the current epoch of
    /// kind `e`, and (storage buffers and textures) across workgroups.
    fn record(&mut self, key: (u16, u32), who: Who, write: bool, e: usize) {
        if self.watch {
            self.watch_access(key, who, write, e);
        }
        if self.epochs[e].get(key).is_none() && !self.reserve(EPOCH_ENTRY_BYTES) {
            return;
        }
        self.epochs[e].entry(key).keep(who, write, by_local);
        if e != WORKGROUP {
            self.track_across(key.0 as usize, key.1 as usize, who, write, by_workgroup);
        }
    }

    /// A dispatch's storage textures, served by `textures`, are tracked
    /// (texels in [`TEXTURE`] epochs, ordered by `textureBarrier()`).
    pub fn add_textures(&mut self, program: &Program, textures: &dyn TextureUnit) {
        let mut memories = Vec::with_capacity(program.textures.len());
        for (t, slot) in program.textures.iter().enumerate() {
            memories.push(self.track_texture(t as u32, slot, textures));
        }
        if let Some(space) = self.programs.get_mut(self.program) {
            space.textures = memories;
        }
    }

    /// Texture slot `t` as a tracked memory when it is a storage texture
    /// whose identity and size `textures` knows.
    fn track_texture(
        &mut self,
        t: u32,
        slot: &wgsim_vm::texture::TextureSlot,
        textures: &dyn TextureUnit,
    ) -> u16 {
        let storage = matches!(slot.class, wgsim_vm::texture::ImageClass::Storage { .. });
        match (storage, textures.identity(t), texel_extent(textures, t)) {
            (true, Some(id), Some(extent)) => {
                let words = extent.iter().map(|&e| e as usize).product();
                self.track((true, id), words, Some(extent), || MemorySlot {
                    kind: MemoryKind::Storage { read_only: false },
                    binding: Some(slot.binding),
                    min_size: 0,
                    runtime_stride: None,
                    name: slot.name.clone(),
                    type_name: slot.type_name.clone(),
                    vars: Vec::new(),
                })
            }
            _ => UNTRACKED,
        }
    }

    /// A texture instruction of a render pass's program is about to run:
    /// each lane's texel of a tracked storage texture, if in range (a
    /// store out of range is dropped; a storage texture has one level),
    /// is an access to one word.
    pub fn texels(&mut self, access: &TexelAccess, textures: &dyn TextureUnit) {
        let Some(space) = self.programs.get(self.program) else {
            return;
        };
        let m = match space.textures.get(access.texels.texture as usize) {
            Some(&m) if m != UNTRACKED => m as usize,
            _ => return,
        };
        let Some(Some([w, h, d])) = self.extents.get(m).copied() else {
            return;
        };
        let _ = textures;
        let r = access.texels;
        let int = |v: &[u32], l: usize| crate::texture::lane_int(v, l, r.coords_signed);
        let pc = space.base + access.pc;
        for l in (0..64).filter(|l| r.mask >> l & 1 == 1) {
            if r.coords[0].len() <= l {
                break;
            }
            let x = int(r.coords[0], l);
            let y = if r.coords[1].is_empty() {
                0
            } else {
                int(r.coords[1], l)
            };
            // The third axis: the 3D texture's z, or the array layer.
            let z = match (r.coords[2].is_empty(), r.array_index) {
                (false, _) => int(r.coords[2], l),
                (true, Some(a)) => int(a, l),
                (true, None) => 0,
            };
            let inside = (0..i64::from(w)).contains(&x)
                && (0..i64::from(h)).contains(&y)
                && (0..i64::from(d)).contains(&z);
            if !inside {
                continue;
            }
            let word = ((z as u64 * u64::from(h) + y as u64) * u64::from(w) + x as u64) as usize;
            if !self.render {
                let local = self.warp_base + l as u32;
                let who = Who {
                    wg: self.wg,
                    local,
                    pc,
                };
                self.record((m as u16, word as u32), who, access.write, TEXTURE);
                continue;
            }
            let Some(&(wg, local)) = self.lanes.get(l) else {
                continue;
            };
            let who = Who { wg, local, pc };
            self.track_across(m, word, who, access.write, by_invocation);
        }
    }

    /// Keep `who`'s access to `word` of storage memory `m` in the
    /// dispatch- or pass-wide shadow state, distinct by `key`.
    fn track_across(&mut self, m: usize, word: usize, who: Who, write: bool, key: fn(Who) -> u64) {
        let (p, i) = (word / PAGE, word % PAGE);
        let page_bytes = (PAGE * std::mem::size_of::<Word>()) as u64;
        let missing = matches!(&self.tracked[m], Tracked::Storage { pages } if pages[p].is_none());
        if missing && !self.reserve(page_bytes) {
            return;
        }
        if let Tracked::Storage { pages } = &mut self.tracked[m] {
            let page = pages[p].get_or_insert_with(|| vec![Word::EMPTY; PAGE].into_boxed_slice());
            page[i].keep(who, write, key);
        }
    }
}

impl RaceChecker {
    /// While watching: whether the access `who` is making to word `key`
    /// races with one made before it (in this epoch by another invocation
    /// of the workgroup, or, for storage, by another workgroup).
    fn watch_access(&mut self, key: (u16, u32), who: Who, write: bool, e: usize) {
        let conflict = |word: &Word, key_of: fn(Who) -> u64| {
            let other = |two: &Two| {
                two.0
                    .into_iter()
                    .find(|w| w.is_some() && key_of(*w) != key_of(who))
            };
            match other(&word.writers) {
                Some(w) => Some((w, true)),
                None if write => other(&word.readers).map(|r| (r, false)),
                None => None,
            }
        };
        let mut found = self.epochs[e].get(key).and_then(|w| conflict(w, by_local));
        if found.is_none() {
            if let Tracked::Storage { pages } = &self.tracked[key.0 as usize] {
                let (p, i) = (key.1 as usize / PAGE, key.1 as usize % PAGE);
                if let Some(Some(page)) = pages.get(p) {
                    found = conflict(&page[i], by_workgroup);
                }
            }
        }
        let Some((other, other_writes)) = found else {
            return;
        };
        let slot = &self.memories[key.0 as usize];
        let element = self.element(key.0, key.1 as u64 * 4);
        let kind = if write && other_writes {
            RaceKind::WriteWrite
        } else {
            RaceKind::WriteRead
        };
        let hit = RaceHit {
            lane: who.local - self.warp_base,
            write,
            kind,
            element,
            workgroup_memory: slot.kind == MemoryKind::Workgroup,
            other: self.side(other, other_writes),
        };
        // One per lane and instruction is enough to stop on.
        if self.hits.len() < 64 && !self.hits.iter().any(|h| h.lane == hit.lane) {
            self.hits.push(hit);
        }
    }
}

/// What ends once every unfinished warp of a workgroup has run its part
/// of a round (to its next barrier or its end).
#[derive(Clone, Copy, PartialEq, Eq, Debug)]
pub enum RoundEnd {
    /// They all wait at a barrier of this kind: it is released.
    Barrier(Barrier),
    /// None is unfinished: the workgroup.
    Workgroup,
    /// Nothing: they wait at barriers of different kinds, which WGSL's
    /// uniformity rules forbid, so no epoch ends.
    Nothing,
}

/// How the round of `unfinished` (the warps of a workgroup that have not
/// ended) ends: each waits at the barrier before its pc.
pub(crate) fn round_end<'w>(
    program: &Program,
    unfinished: impl IntoIterator<Item = &'w wgsim_vm::exec::Warp>,
) -> RoundEnd {
    let waiting_at = |pc: Pc| match program.code.get(pc.checked_sub(1)? as usize)? {
        wgsim_vm::bytecode::Op::Barrier { kind } => Some(*kind),
        _ => None,
    };
    let mut kind = None;
    for warp in unfinished {
        match waiting_at(warp.pc()) {
            Some(here) if kind.is_none_or(|k| k == here) => kind = Some(here),
            _ => return RoundEnd::Nothing,
        }
    }
    kind.map_or(RoundEnd::Workgroup, RoundEnd::Barrier)
}

#[cfg(test)]
mod tests {
    use super::*;

    fn who(wg: u32, local: u32, pc: Pc) -> Who {
        Who { wg, local, pc }
    }

    #[test]
    fn two_keeps_the_smallest_distinct_accessors_whatever_the_order() {
        let accesses = [
            who(0, 5, 1),
            who(0, 2, 7),
            who(0, 5, 0),
            who(0, 9, 3),
            who(0, 2, 9),
        ];
        let mut orders = vec![accesses.to_vec()];
        orders.push(accesses.iter().rev().copied().collect());
        let mut kept = Vec::new();
        for order in orders {
            let mut two = Two::EMPTY;
            for &a in &order {
                two.keep(a, by_local);
            }
            kept.push(two);
        }
        // Locals 2 and 5; for one invocation, the access that came first
        // (an invocation's own accesses come in program order, so which
        // one is first does not depend on the warp width).
        assert_eq!(kept[0].0.map(|w| w.local), [2, 5]);
        assert_eq!(kept[1].0.map(|w| w.local), [2, 5]);
    }

    #[test]
    fn across_workgroups_the_lowest_invocation_of_each_workgroup_is_kept() {
        let mut two = Two::EMPTY;
        for a in [
            who(3, 4, 0),
            who(1, 7, 0),
            who(1, 2, 0),
            who(2, 0, 0),
            who(3, 1, 0),
        ] {
            two.keep(a, by_workgroup);
        }
        assert_eq!(two.0.map(|w| (w.wg, w.local)), [(1, 2), (2, 0)]);
    }

    #[test]
    fn conflicts_need_two_invocations_and_a_write() {
        let mut word = Word::EMPTY;
        word.keep(who(0, 3, 1), true, by_local);
        word.keep(who(0, 3, 2), false, by_local);
        assert_eq!(word.conflicts(by_local), [None, None], "one invocation");
        word.keep(who(0, 4, 5), false, by_local);
        let [ww, wr] = word.conflicts(by_local);
        assert_eq!(ww, None);
        assert_eq!(wr, Some((RaceKind::WriteRead, who(0, 3, 1), who(0, 4, 5))));
        let mut readers = Word::EMPTY;
        readers.keep(who(0, 1, 0), false, by_local);
        readers.keep(who(0, 2, 0), false, by_local);
        assert_eq!(
            readers.conflicts(by_local),
            [None, None],
            "reads never race"
        );
        let mut writers = Word::EMPTY;
        writers.keep(who(0, 1, 0), true, by_local);
        writers.keep(who(0, 2, 0), true, by_local);
        assert!(writers.conflicts(by_local)[0].is_some());
    }

    #[test]
    fn past_the_shadow_limit_accesses_are_counted_unchecked() {
        let src = "@group(0) @binding(0) var<storage, read_write> b: array<u32>;\n\
                   @compute @workgroup_size(1) fn main() { for (var i = 0u; i < 4096u; i++) { b[i] = i; } }";
        let module = wgsim_compiler::ShaderModule::parse("t.wgsl", src).unwrap();
        let program =
            wgsim_compiler::compile(&module, None, &wgsim_compiler::CompileOptions::default())
                .unwrap();
        let mut checker = RaceChecker::new(&program, [1, 1, 1], vec![4096]);
        // Room for the epoch entries of about 100 words and no page.
        checker.shadow_limit = 100 * EPOCH_ENTRY_BYTES;
        for w in 0..4096u64 {
            checker.access(Access {
                mem: wgsim_vm::bytecode::Mem(0),
                addr: w * 4,
                bytes: 4,
                lane: 0,
                pc: 0,
                kind: AccessKind::Write,
            });
        }
        checker.end_workgroup();
        let report = checker.finish();
        assert_eq!(report.races, []);
        assert_eq!(report.unchecked_accesses, 4096);
        assert!(report.to_text().contains("4096 accesses not checked"));
    }
}
