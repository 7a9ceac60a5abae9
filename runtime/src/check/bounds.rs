//! `--check bounds`: every index past the end of an array, vector or
//! matrix that robust access silently clamped (fixed-size arrays: the last
//! element is used) or discarded (runtime-sized arrays: reads give zero,
//! writes are dropped). On a GPU such a program "works" with a wrong
//! value; here each access site is reported once, with how often it went
//! out of bounds, the first invocation that did (the lowest workgroup,
//! then the lowest local index, so the report is the same at every warp
//! width), its index and the length.
//!
//! The compiler emits the checks only when asked
//! ([`CompileOptions::check_bounds`](wgsim_compiler::CompileOptions::check_bounds));
//! the state is one entry per access site.

use super::invocation::{Invocation, Numbering, RenderNumbering};
use std::collections::HashMap;
use wgsim_vm::bytecode::{Op, Program, SourceLoc, TexelAxis};
use wgsim_vm::exec::{OutOfBounds, TexelAccess};
use wgsim_vm::texture::{Query, TextureUnit};

/// One access site that went out of bounds.
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct BoundsViolation {
    /// The access as written (`data.values[i + 1u]`, `textureLoad(t, p, 0)`).
    pub text: String,
    /// For a texture instruction: the operand out of range (`x
    /// coordinate`, `array index`, `mip level`, `sample index`).
    pub operand: Option<&'static str>,
    /// `true`: clamped to the last element; `false`: read zero / write dropped.
    pub clamped: bool,
    /// The shader file, and where in it.
    pub file: String,
    pub line: u32,
    pub column: u32,
    /// Invocations (lanes) that indexed past the end here.
    pub count: u64,
    /// The first invocation that did (the lowest numbered), its index and
    /// the length.
    pub invocation: Invocation,
    /// The index (a signed texel operand may be negative).
    pub index: i64,
    pub len: u32,
    /// The largest index seen here.
    pub max_index: i64,
}

impl BoundsViolation {
    /// What robust access did instead.
    pub fn effect(&self) -> &'static str {
        match (self.operand.is_some(), self.clamped) {
            (false, true) => "clamped to the last element",
            (false, false) => "read as zero, or the write dropped",
            (true, true) => "clamped into range (another texel read)",
            (true, false) => "dropped (nothing stored)",
        }
    }
}

/// What the bounds checker found in one run.
#[derive(Clone, Debug, Default, PartialEq, Eq)]
pub struct BoundsReport {
    /// In source order.
    pub violations: Vec<BoundsViolation>,
}

impl BoundsReport {
    pub fn to_text(&self) -> String {
        let mut out = String::new();
        for v in &self.violations {
            out.push_str(&format!(
                "out of bounds: `{}`{} at {}:{}:{}: index {} with length {} by {}; {} invocation{} in all (largest index {}), each {}\n",
                v.text,
                v.operand.map_or_else(String::new, |o| format!(" ({o})")),
                v.file,
                v.line,
                v.column,
                v.index,
                v.len,
                v.invocation,
                v.count,
                if v.count == 1 { "" } else { "s" },
                v.max_index,
                v.effect(),
            ));
        }
        out
    }

    pub fn to_json(&self) -> serde_json::Value {
        serde_json::Value::Array(
            self.violations
                .iter()
                .map(|v| {
                    let mut fields = v.invocation.json_fields();
                    let more = serde_json::json!({
                        "access": v.text,
                        "operand": v.operand,
                        "file": v.file,
                        "line": v.line,
                        "column": v.column,
                        "count": v.count,
                        "index": v.index,
                        "len": v.len,
                        "max_index": v.max_index,
                        "effect": match (v.operand.is_some(), v.clamped) {
                            (_, true) => "clamped",
                            (false, false) => "zero or dropped",
                            (true, false) => "dropped",
                        },
                    });
                    if let serde_json::Value::Object(more) = more {
                        fields.extend(more);
                    }
                    serde_json::Value::Object(fields)
                })
                .collect(),
        )
    }
}

/// The bounds checker of one dispatch or render pass.
pub struct BoundsChecker {
    numbering: Numbering,
    programs: Vec<Sites>,
    /// The running program.
    program: usize,
    wg: u32,
    warp_base: u32,
    /// In a render pass: the number of each lane's invocation.
    lanes: Vec<(u32, u32)>,
}

/// A program's check sites: what each is, where, and what it saw.
struct Sites {
    file: String,
    /// Per site of [`DebugInfo::bounds`](wgsim_vm::bytecode::DebugInfo::bounds):
    /// its text, whether clamped, the operand of a texture instruction,
    /// and the place of its first check.
    info: Vec<(String, bool, Option<TexelAxis>, SourceLoc)>,
    seen: Vec<Option<Site>>,
    /// Per texture instruction (its image op): the sites of its operands.
    texel: HashMap<u32, Vec<(TexelAxis, u32)>>,
}

#[derive(Clone, Copy)]
struct Site {
    first: (u32, u32),
    index: i64,
    len: u32,
    count: u64,
    max_index: i64,
}

impl Sites {
    fn new(program: &Program) -> Sites {
        let info = program
            .debug
            .bounds
            .iter()
            .enumerate()
            .map(|(i, b)| {
                // The first instruction checking this site gives its place.
                let loc = program
                    .code
                    .iter()
                    .position(|op| match (op, b.operand) {
                        (Op::Image { index, .. }, Some(o)) => *index == o.image,
                        (Op::CheckBounds { site, .. }, None) => *site as usize == i,
                        _ => false,
                    })
                    .and_then(|pc| program.debug.locs.get(pc))
                    .copied()
                    .unwrap_or_default();
                (b.text.clone(), b.clamped, b.operand.map(|o| o.axis), loc)
            })
            .collect::<Vec<_>>();
        let mut texel: HashMap<u32, Vec<(TexelAxis, u32)>> = HashMap::new();
        for (i, b) in program.debug.bounds.iter().enumerate() {
            if let Some(o) = b.operand {
                texel.entry(o.image).or_default().push((o.axis, i as u32));
            }
        }
        Sites {
            file: program.debug.file.clone(),
            seen: vec![None; info.len()],
            info,
            texel,
        }
    }
}

impl BoundsChecker {
    /// The checker of a dispatch of `groups` workgroups of `program`.
    pub fn new(program: &Program, groups: [u32; 3]) -> BoundsChecker {
        BoundsChecker {
            numbering: Numbering::Dispatch {
                groups,
                workgroup_size: program.workgroup_size,
            },
            programs: vec![Sites::new(program)],
            program: 0,
            wg: 0,
            warp_base: 0,
            lanes: Vec::new(),
        }
    }

    /// The checker of a render pass: programs are added with
    /// [`BoundsChecker::add_program`], warps started with
    /// [`BoundsChecker::start_render_warp`], and the draws numbered by
    /// `numbering` (the race checker's, when both run).
    pub fn render_pass() -> BoundsChecker {
        BoundsChecker {
            numbering: Numbering::RenderPass(RenderNumbering::default()),
            programs: Vec::new(),
            program: 0,
            wg: 0,
            warp_base: 0,
            lanes: Vec::new(),
        }
    }

    /// The render pass's draws are numbered by `numbering`.
    pub(super) fn set_numbering(&mut self, numbering: RenderNumbering) {
        self.numbering = Numbering::RenderPass(numbering);
    }

    /// A render pass's draw runs `program`: its index.
    pub fn add_program(&mut self, program: &Program) -> usize {
        self.programs.push(Sites::new(program));
        self.programs.len() - 1
    }

    /// A warp of render program `program` is about to run; `lanes[i]`
    /// numbers lane `i`'s invocation.
    pub fn start_render_warp(&mut self, program: usize, lanes: &[(u32, u32)]) {
        self.program = program;
        self.lanes.clear();
        self.lanes.extend_from_slice(lanes);
    }

    pub fn start_workgroup(&mut self, linear: u64) {
        self.wg = linear as u32;
    }

    pub fn start_warp(&mut self, base: u32) {
        self.warp_base = base;
    }

    pub fn out_of_bounds(&mut self, o: OutOfBounds) {
        self.record(o.site, o.lane, i64::from(o.index), o.len);
    }

    /// A texture instruction is about to run: each operand of each lane
    /// out of range is recorded at its site.
    pub fn texels(&mut self, access: &TexelAccess, textures: &dyn TextureUnit) {
        let Some(sites) = self
            .programs
            .get(self.program)
            .and_then(|p| p.texel.get(&access.image))
            .cloned()
        else {
            return;
        };
        let r = &access.texels;
        let int = |v: &[u32], l: usize| crate::texture::lane_int(v, l, r.coords_signed);
        let query = |q| textures.query(r.texture, q).map_or(0, |v| v[0]);
        let levels = query(Query::NumLevels);
        let mut sizes: Vec<(i64, [u32; 3])> = Vec::new();
        for l in (0..64).filter(|l| r.mask >> l & 1 == 1) {
            if r.coords[0].len() <= l {
                break;
            }
            // The level first: the coordinates are checked against the
            // size of the level the load clamps it to.
            let mut level = 0;
            if let Some(v) = r.level {
                let asked = int(v, l);
                if let Some(&(_, site)) = sites.iter().find(|s| s.0 == TexelAxis::Level) {
                    if !(0..i64::from(levels)).contains(&asked) {
                        self.record(site, l as u32, asked, levels);
                    }
                }
                level = asked.clamp(0, i64::from(levels.max(1)) - 1);
            }
            let size = match sizes.iter().find(|s| s.0 == level) {
                Some(&(_, size)) => size,
                None => {
                    let q = Query::Size {
                        level: level as u32,
                    };
                    let size = textures.query(r.texture, q).unwrap_or([0; 3]);
                    sizes.push((level, size));
                    size
                }
            };
            for &(axis, site) in &sites {
                let (value, len) = match axis {
                    TexelAxis::X | TexelAxis::Y | TexelAxis::Z => {
                        let a = axis as usize;
                        (int(r.coords[a], l), size[a])
                    }
                    TexelAxis::ArrayIndex => match r.array_index {
                        Some(v) => (int(v, l), query(Query::NumLayers)),
                        None => continue,
                    },
                    TexelAxis::Sample => match r.sample {
                        Some(v) => (int(v, l), query(Query::NumSamples)),
                        None => continue,
                    },
                    TexelAxis::Level => continue,
                };
                if !(0..i64::from(len)).contains(&value) {
                    self.record(site, l as u32, value, len);
                }
            }
        }
    }

    /// Lane `lane` indexed site `site` of the running program with
    /// `index`, out of `len`.
    fn record(&mut self, site: u32, lane: u32, index: i64, len: u32) {
        let who = match self.lanes.get(lane as usize) {
            Some(&number) => number,
            None => (self.wg, self.warp_base + lane),
        };
        let o = (index, len);
        let Some(slot) = self
            .programs
            .get_mut(self.program)
            .and_then(|p| p.seen.get_mut(site as usize))
        else {
            return;
        };
        match slot {
            None => {
                *slot = Some(Site {
                    first: who,
                    index: o.0,
                    len: o.1,
                    count: 1,
                    max_index: o.0,
                })
            }
            Some(s) => {
                s.count += 1;
                s.max_index = s.max_index.max(o.0);
                if who < s.first {
                    (s.first, s.index, s.len) = (who, o.0, o.1);
                }
            }
        }
    }

    pub fn finish(self) -> BoundsReport {
        // A pass's programs may come from one file (and a shader may be
        // drawn twice): one report per site of the source.
        type Key<'s> = (&'s str, u32, u32, &'s str, Option<TexelAxis>);
        let mut merged: std::collections::BTreeMap<Key, (bool, Site)> = Default::default();
        for program in &self.programs {
            for ((text, clamped, axis, loc), seen) in program.info.iter().zip(&program.seen) {
                let Some(s) = *seen else { continue };
                let key = (
                    program.file.as_str(),
                    loc.line,
                    loc.column,
                    text.as_str(),
                    *axis,
                );
                merged
                    .entry(key)
                    .and_modify(|(_, m)| {
                        m.count += s.count;
                        m.max_index = m.max_index.max(s.max_index);
                        if s.first < m.first {
                            (m.first, m.index, m.len) = (s.first, s.index, s.len);
                        }
                    })
                    .or_insert((*clamped, s));
            }
        }
        let violations = merged
            .into_iter()
            .map(
                |((file, line, column, text, axis), (clamped, s))| BoundsViolation {
                    text: text.to_string(),
                    operand: axis.map(TexelAxis::name),
                    clamped,
                    file: file.to_string(),
                    line,
                    column,
                    count: s.count,
                    invocation: self.numbering.decode(s.first),
                    index: s.index,
                    len: s.len,
                    max_index: s.max_index,
                },
            )
            .collect();
        BoundsReport { violations }
    }
}
