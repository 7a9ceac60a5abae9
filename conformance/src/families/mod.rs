//! Data-driven conformance families: many small cases, generated from
//! tables, each run by wgsim and by wgpu on lavapipe and classified as
//! bit-identical, within its family's tolerance, or beyond it.
//!
//! A render case is a scene (text in the scene format, 64x64 targets)
//! drawn with the shaders of `conformance/families/`; a compute case is a
//! WGSL kernel with its buffers. Every family states its tolerance and
//! why, next to its cases ([`render`], [`compute`]). A case beyond its
//! tolerance must be listed in [`KNOWN`] with its reason (and in
//! `KNOWN_DIFFERENCES.md`); `tests/families.rs` fails when a listed case
//! matches again, so the list stays true.
//!
//! [`table`] writes the Markdown table of `docs/conformance.md`.

pub mod compute;
pub mod render;

use std::fmt::Write as _;

/// How one case compared.
#[derive(Clone, Debug, PartialEq)]
pub enum Outcome {
    /// Every compared value is bit-identical.
    Exact,
    /// Some values differ, all within the case's tolerance.
    WithinTolerance,
    /// Some value is beyond the tolerance (the text says where).
    Beyond(String),
}

/// One case's result.
#[derive(Clone, Debug)]
pub struct CaseResult {
    /// The family's name.
    pub family: &'static str,
    /// The case's name, unique within its family.
    pub case: String,
    /// Exact, within tolerance, or beyond it.
    pub outcome: Outcome,
    /// The measured numbers, one line.
    pub detail: String,
}

/// A case of a family that is beyond the family's tolerance today, with
/// the reason (each also in `KNOWN_DIFFERENCES.md`).
#[derive(Clone, Copy, Debug)]
pub struct Known {
    /// The family's name.
    pub family: &'static str,
    /// The case's name, or a prefix of names ending in `*`.
    pub case: &'static str,
    /// The kind (wgsim bug, lavapipe deviation, spec latitude) and reason.
    pub why: &'static str,
}

impl Known {
    /// Whether this entry names `case` of `family`.
    pub fn covers(&self, family: &str, case: &str) -> bool {
        self.family == family
            && match self.case.strip_suffix('*') {
                Some(prefix) => case.starts_with(prefix),
                None => self.case == case,
            }
    }
}

/// The known differences beyond tolerance (see `KNOWN_DIFFERENCES.md`,
/// "Conformance families").
pub const KNOWN: &[Known] = &[
    Known {
        family: "interpolation",
        case: "perspective-centroid-4x",
        why: "lavapipe deviation: it divides by 1/w interpolated at the pixel centre while the varying is taken at the centroid (checked against an f64 computation of both: wgsim gives the perspective-correct value at the centroid); with one w for every vertex the case matches, and so does linear centroid",
    },
    Known {
        family: "interpolation",
        case: "perspective-sample-4x",
        why: "as perspective-centroid-4x, at sample positions: matches with a constant w and for linear interpolation",
    },
    Known {
        family: "derivatives",
        case: "coarse-*",
        why: "spec latitude: lavapipe computes coarse derivatives like fine ones (per row and column of the quad), wgsim once per quad from its top-left pixel; WGSL allows both (coarse \"may\" give fewer unique values); fine derivatives are bit-identical",
    },
    Known {
        family: "derivatives",
        case: "default-*",
        why: "dpdx/dpdy/fwidth without a suffix: each side computes them as its coarse ones, so as coarse-*",
    },
    Known {
        family: "sampling",
        case: "anisotropy-16-grazing",
        why: "spec latitude: both sides filter anisotropically (lavapipe's own image changes by up to 25 LSB between anisotropy 1 and 16), with different filters; Vulkan leaves the anisotropic filter implementation-dependent; with anisotropy 1 the same footprint is within 2 LSB",
    },
    Known {
        family: "sampling",
        case: "cube-corner-ties-4-nearest",
        why: "spec latitude: cube face selection when two coordinates have the same magnitude (the diagonals of the sweep) is implementation-dependent; without ties nearest sampling is bit-identical",
    },
    Known {
        family: "sampling",
        case: "cube-corner-ties-2-*",
        why: "face selection ties, as cube-corner-ties-4-nearest (and the corner texels, as cube-face-0-level-*)",
    },
    Known {
        family: "sampling",
        case: "cube-corner-ties-4-level-*",
        why: "face selection ties and corner texels, as cube-corner-ties-4-nearest and cube-face-0-level-*",
    },
    Known {
        family: "sampling",
        case: "cube-face-0-level-*",
        why: "seamless bilinear filtering at the cube's corners: a few pixels around the corners of the sweep, more on coarser levels (1 to 2 pixels at 8x8, 11 to 21 at 4x4), none along the edges away from corners: the texel missing at a corner is formed differently (wgsim takes it from one of the two faces beside the corner)",
    },
    Known {
        family: "sampling",
        case: "cube-face-1-level-2",
        why: "corner texels, as cube-face-0-level-*",
    },
    Known {
        family: "sampling",
        case: "cube-face-2-level-*",
        why: "corner texels, as cube-face-0-level-*",
    },
    Known {
        family: "sampling",
        case: "cube-face-4-level-*",
        why: "corner texels, as cube-face-0-level-*",
    },
];

/// The entry of [`KNOWN`] that names a case.
pub fn known(family: &str, case: &str) -> Option<&'static Known> {
    KNOWN.iter().find(|k| k.covers(family, case))
}

/// A family's summary line in the table.
#[derive(Clone, Debug, Default, PartialEq, Eq)]
pub struct Summary {
    /// Cases run.
    pub cases: usize,
    /// Bit-identical.
    pub exact: usize,
    /// Different, within tolerance.
    pub within: usize,
    /// Beyond tolerance and listed in [`KNOWN`].
    pub known: usize,
    /// Beyond tolerance and not listed: failures.
    pub failing: usize,
}

/// Count the outcomes of `results` (of one family).
pub fn summarize<'a>(results: impl IntoIterator<Item = &'a CaseResult>) -> Summary {
    let mut s = Summary::default();
    for r in results {
        s.cases += 1;
        match &r.outcome {
            Outcome::Exact => s.exact += 1,
            Outcome::WithinTolerance => s.within += 1,
            Outcome::Beyond(_) if known(r.family, &r.case).is_some() => s.known += 1,
            Outcome::Beyond(_) => s.failing += 1,
        }
    }
    s
}

/// One row of the conformance table: a family (or a group of scenes),
/// what it covers, its tolerance, and its counts.
#[derive(Clone, Debug)]
pub struct TableRow {
    /// The family's name.
    pub family: String,
    /// What it covers.
    pub covers: String,
    /// Its tolerance in short.
    pub tolerance: String,
    /// Its counts.
    pub summary: Summary,
}

/// The Markdown table of `docs/conformance.md`: one row per family, and
/// a total.
pub fn table(rows: &[TableRow], reference: &str) -> String {
    let mut out = String::new();
    let _ = writeln!(
        out,
        "# Conformance against lavapipe\n\n\
         Generated by `wgsim conform --table docs/conformance.md`: every case \
         run by wgsim and by wgpu 30 on Vulkan on {reference}.\n\
         \"Exact\": bit-identical; \"within\": differs, inside the family's \
         tolerance (stated and justified next to the cases, in \
         `conformance/src/families/`); \"known\": beyond it, listed with its \
         reason in `conformance/KNOWN_DIFFERENCES.md`.\n"
    );
    out.push_str("| family | covers | tolerance | cases | exact | within | known | failing |\n");
    out.push_str("|---|---|---|---:|---:|---:|---:|---:|\n");
    let mut total = Summary::default();
    for r in rows {
        let s = &r.summary;
        let _ = writeln!(
            out,
            "| {} | {} | {} | {} | {} | {} | {} | {} |",
            r.family, r.covers, r.tolerance, s.cases, s.exact, s.within, s.known, s.failing
        );
        total.cases += s.cases;
        total.exact += s.exact;
        total.within += s.within;
        total.known += s.known;
        total.failing += s.failing;
    }
    let _ = writeln!(
        out,
        "| **total** | | | **{}** | **{}** | **{}** | **{}** | **{}** |",
        total.cases, total.exact, total.within, total.known, total.failing
    );
    out
}

#[cfg(test)]
mod tests {
    use super::*;

    fn result(family: &'static str, case: &str, outcome: Outcome) -> CaseResult {
        CaseResult {
            family,
            case: case.into(),
            outcome,
            detail: String::new(),
        }
    }

    #[test]
    fn known_entries_match_names_and_prefixes() {
        let k = Known {
            family: "f",
            case: "lines-*",
            why: "",
        };
        assert!(k.covers("f", "lines-strip"));
        assert!(!k.covers("g", "lines-strip"));
        assert!(!k.covers("f", "points"));
        let k = Known {
            family: "f",
            case: "points",
            why: "",
        };
        assert!(k.covers("f", "points"));
        assert!(!k.covers("f", "points-indexed"));
    }

    #[test]
    fn summaries_count_each_outcome_once() {
        let rs = [
            result("f", "a", Outcome::Exact),
            result("f", "b", Outcome::WithinTolerance),
            result("f", "c", Outcome::Beyond("x".into())),
            result("f", "d", Outcome::Exact),
        ];
        assert_eq!(
            summarize(&rs),
            Summary {
                cases: 4,
                exact: 2,
                within: 1,
                known: 0,
                failing: 1
            }
        );
    }

    #[test]
    fn the_table_has_a_row_per_family_and_a_total() {
        let rows = [
            TableRow {
                family: "a".into(),
                covers: "x".into(),
                tolerance: "exact".into(),
                summary: Summary {
                    cases: 3,
                    exact: 3,
                    ..Summary::default()
                },
            },
            TableRow {
                family: "b".into(),
                covers: "y".into(),
                tolerance: "1 LSB".into(),
                summary: Summary {
                    cases: 2,
                    exact: 1,
                    within: 1,
                    ..Summary::default()
                },
            },
        ];
        let t = table(&rows, "lavapipe");
        assert!(t.contains("| a | x | exact | 3 | 3 | 0 | 0 | 0 |"), "{t}");
        assert!(t.contains("| b | y | 1 LSB | 2 | 1 | 1 | 0 | 0 |"), "{t}");
        assert!(
            t.contains("| **total** | | | **5** | **4** | **1** | **0** | **0** |"),
            "{t}"
        );
    }
}
