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
use wgsim_vm::bytecode::{Op, Program, SourceLoc};
use wgsim_vm::exec::OutOfBounds;

/// One access site that went out of bounds.
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct BoundsViolation {
    /// The access as written (`data.values[i + 1u]`).
    pub text: String,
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
    pub index: u32,
    pub len: u32,
    /// The largest index seen here.
    pub max_index: u32,
}

impl BoundsViolation {
    /// What robust access did instead.
    pub fn effect(&self) -> &'static str {
        if self.clamped {
            "clamped to the last element"
        } else {
            "read as zero, or the write dropped"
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
                "out of bounds: `{}` at {}:{}:{}: index {} with length {} by {}; {} invocation{} in all (largest index {}), each {}\n",
                v.text,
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
                        "file": v.file,
                        "line": v.line,
                        "column": v.column,
                        "count": v.count,
                        "index": v.index,
                        "len": v.len,
                        "max_index": v.max_index,
                        "effect": if v.clamped { "clamped" } else { "zero or dropped" },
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
    /// its text, whether clamped, and the place of its first check.
    info: Vec<(String, bool, SourceLoc)>,
    seen: Vec<Option<Site>>,
}

#[derive(Clone, Copy)]
struct Site {
    first: (u32, u32),
    index: u32,
    len: u32,
    count: u64,
    max_index: u32,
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
                    .position(
                        |op| matches!(op, Op::CheckBounds { site, .. } if *site as usize == i),
                    )
                    .and_then(|pc| program.debug.locs.get(pc))
                    .copied()
                    .unwrap_or_default();
                (b.text.clone(), b.clamped, loc)
            })
            .collect::<Vec<_>>();
        Sites {
            file: program.debug.file.clone(),
            seen: vec![None; info.len()],
            info,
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
        let who = match self.lanes.get(o.lane as usize) {
            Some(&number) => number,
            None => (self.wg, self.warp_base + o.lane),
        };
        let Some(slot) = self
            .programs
            .get_mut(self.program)
            .and_then(|p| p.seen.get_mut(o.site as usize))
        else {
            return;
        };
        match slot {
            None => {
                *slot = Some(Site {
                    first: who,
                    index: o.index,
                    len: o.len,
                    count: 1,
                    max_index: o.index,
                })
            }
            Some(s) => {
                s.count += 1;
                s.max_index = s.max_index.max(o.index);
                if who < s.first {
                    (s.first, s.index, s.len) = (who, o.index, o.len);
                }
            }
        }
    }

    pub fn finish(self) -> BoundsReport {
        // A pass's programs may come from one file (and a shader may be
        // drawn twice): one report per site of the source.
        let mut merged: std::collections::BTreeMap<(&str, u32, u32, &str), (bool, Site)> =
            Default::default();
        for program in &self.programs {
            for ((text, clamped, loc), seen) in program.info.iter().zip(&program.seen) {
                let Some(s) = *seen else { continue };
                let key = (program.file.as_str(), loc.line, loc.column, text.as_str());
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
                |((file, line, column, text), (clamped, s))| BoundsViolation {
                    text: text.to_string(),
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
