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

use wgsim_vm::bytecode::Program;
use wgsim_vm::exec::OutOfBounds;

/// One access site that went out of bounds.
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct BoundsViolation {
    /// The access as written (`data.values[i + 1u]`).
    pub text: String,
    /// `true`: clamped to the last element; `false`: read zero / write dropped.
    pub clamped: bool,
    pub line: u32,
    pub column: u32,
    /// Invocations (lanes) that indexed past the end here.
    pub count: u64,
    /// The first invocation that did, its index and the length.
    pub workgroup_id: [u32; 3],
    pub local_invocation_id: [u32; 3],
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
    pub fn to_text(&self, file: &str) -> String {
        let mut out = String::new();
        for v in &self.violations {
            let [wx, wy, wz] = v.workgroup_id;
            let [lx, ly, lz] = v.local_invocation_id;
            out.push_str(&format!(
                "out of bounds: `{}` at {file}:{}:{}: index {} with length {} by workgroup ({wx}, {wy}, {wz}) local ({lx}, {ly}, {lz}); {} invocation{} in all (largest index {}), each {}\n",
                v.text,
                v.line,
                v.column,
                v.index,
                v.len,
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
                    serde_json::json!({
                        "access": v.text,
                        "line": v.line,
                        "column": v.column,
                        "count": v.count,
                        "workgroup_id": v.workgroup_id,
                        "local_invocation_id": v.local_invocation_id,
                        "index": v.index,
                        "len": v.len,
                        "max_index": v.max_index,
                        "effect": if v.clamped { "clamped" } else { "zero or dropped" },
                    })
                })
                .collect(),
        )
    }
}

/// The bounds checker of one dispatch.
pub struct BoundsChecker<'p> {
    program: &'p Program,
    groups: [u32; 3],
    wg: u32,
    warp_base: u32,
    /// Per check site: `(first (wg, local), index, len)`, count, max index.
    sites: Vec<Option<Site>>,
}

#[derive(Clone, Copy)]
struct Site {
    first: (u32, u32),
    index: u32,
    len: u32,
    count: u64,
    max_index: u32,
}

impl<'p> BoundsChecker<'p> {
    pub fn new(program: &'p Program, groups: [u32; 3]) -> BoundsChecker<'p> {
        BoundsChecker {
            program,
            groups,
            wg: 0,
            warp_base: 0,
            sites: vec![None; program.debug.bounds.len()],
        }
    }

    pub fn start_workgroup(&mut self, linear: u64) {
        self.wg = linear as u32;
    }

    pub fn start_warp(&mut self, base: u32) {
        self.warp_base = base;
    }

    pub fn out_of_bounds(&mut self, o: OutOfBounds) {
        let Some(slot) = self.sites.get_mut(o.site as usize) else {
            return;
        };
        let who = (self.wg, self.warp_base + o.lane);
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
        let [gx, gy, _] = self.groups;
        let [sx, sy, _] = self.program.workgroup_size;
        let mut violations: Vec<BoundsViolation> = Vec::new();
        for (i, site) in self.sites.iter().enumerate() {
            let Some(s) = site else { continue };
            let info = &self.program.debug.bounds[i];
            // The first instruction checking this site gives its place.
            let loc = self
                .program
                .code
                .iter()
                .position(|op| {
                    matches!(op, wgsim_vm::bytecode::Op::CheckBounds { site, .. } if *site as usize == i)
                })
                .and_then(|pc| self.program.debug.locs.get(pc))
                .copied()
                .unwrap_or_default();
            let (g, l) = s.first;
            violations.push(BoundsViolation {
                text: info.text.clone(),
                clamped: info.clamped,
                line: loc.line,
                column: loc.column,
                count: s.count,
                workgroup_id: [g % gx, (g / gx) % gy, g / (gx * gy)],
                local_invocation_id: [l % sx, (l / sx) % sy, l / (sx * sy)],
                index: s.index,
                len: s.len,
                max_index: s.max_index,
            });
        }
        violations.sort_by_key(|v| (v.line, v.column));
        BoundsReport { violations }
    }
}
