//! `wgsim conform --table FILE`: run every conformance family and write the
//! Markdown conformance table (docs/conformance.md, and the block of
//! README.md between `<!-- conformance-table -->` and
//! `<!-- /conformance-table -->`). This is the generator of those tables;
//! the `wgsim` binary only dispatches to it.
//!
//! The table's cases form one list ([`plan`]): the render families, the
//! compute families, the shipped scenes and the focused render cases, in
//! that order. `--shard I/N` runs case `k` (0-based) when `k mod N + 1 ==
//! I`, so shards 1/N to N/N together run each case once; with `--json` a
//! shard prints its report ([`report_json`]: every case's class), and
//! `--merge` checks that the reports are shards 1/N to N/N of this
//! table, each with all its cases, and prints and writes what one
//! unsharded run would ([`merge`]).

// Output that stops quietly when the reader goes away (`wgsim conform ...
// | head`) instead of panicking on a broken pipe.
macro_rules! println {
    ($($t:tt)*) => {{
        use std::io::Write as _;
        let _ = writeln!(std::io::stdout(), $($t)*);
    }};
}

use crate::families::{Summary, TableRow};
use crate::Lavapipe;
use serde_json::{json, Value as Json};
use std::path::{Path, PathBuf};
use std::process::ExitCode;
use wgsim_args::conform::Shard;

/// Write `text` to `file`, or between the markers of the conformance
/// table when `file` already holds them.
pub fn write_table(file: &Path, text: &str) -> Result<(), String> {
    const START: &str = "<!-- conformance-table -->";
    const END: &str = "<!-- /conformance-table -->";
    let old = std::fs::read_to_string(file).unwrap_or_default();
    let new = match (old.find(START), old.find(END)) {
        (Some(a), Some(b)) if a < b => {
            // Only the table's rows go into a document that embeds it.
            let rows: Vec<&str> = text.lines().filter(|l| l.starts_with('|')).collect();
            format!("{}{START}\n{}\n{}", &old[..a], rows.join("\n"), &old[b..])
        }
        _ => {
            if let Some(dir) = file.parent().filter(|d| !d.as_os_str().is_empty()) {
                std::fs::create_dir_all(dir)
                    .map_err(|e| format!("cannot create {}: {e}", dir.display()))?;
            }
            text.to_string()
        }
    };
    wgsim_runtime::output::write_file(file, new.as_bytes()).map_err(|e| e.to_string())
}

/// How a case counts in the table.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Class {
    /// Bit-identical.
    Exact,
    /// Different, within its tolerance.
    Within,
    /// Beyond its tolerance, a listed known difference.
    Known,
    /// Beyond its tolerance and not listed: a failure.
    Failing,
}

impl Class {
    const NAMES: [(Class, &'static str); 4] = [
        (Class::Exact, "exact"),
        (Class::Within, "within"),
        (Class::Known, "known"),
        (Class::Failing, "failing"),
    ];

    /// The name in reports.
    pub fn name(self) -> &'static str {
        Class::NAMES
            .iter()
            .find(|(c, _)| *c == self)
            .map_or("", |n| n.1)
    }

    fn from_name(name: &str) -> Option<Class> {
        Class::NAMES.iter().find(|(_, n)| *n == name).map(|n| n.0)
    }
}

/// A row of the table: a family, or a directory of scenes.
#[derive(Clone, Debug, PartialEq)]
pub struct Group {
    /// The family's name.
    pub name: String,
    /// What it covers.
    pub covers: String,
    /// Its tolerance in short.
    pub tolerance: String,
}

/// Runs one case: its class and the line reporting it, if any.
type CaseRun = Box<dyn FnOnce(&Lavapipe) -> Result<(Class, Option<String>), String>>;

/// A case of the table, not run yet.
pub struct PlannedCase {
    /// The index of its group in [`Plan::groups`].
    pub group: usize,
    /// Its name, unique within its group.
    pub name: String,
    run: CaseRun,
}

/// Every case of the table, in the table's order: the render families,
/// the compute families, the shipped scenes, the focused render cases.
/// `--shard I/N` splits this list.
pub struct Plan {
    /// The table's rows, in order.
    pub groups: Vec<Group>,
    /// The cases, group after group.
    pub cases: Vec<PlannedCase>,
}

/// One case's result, as a report holds it.
#[derive(Clone, Debug, PartialEq)]
pub struct CaseRecord {
    /// Its index in [`Plan::cases`].
    pub index: usize,
    /// Its group's name.
    pub group: String,
    /// Its name.
    pub case: String,
    /// How it counts.
    pub class: Class,
    /// The line printed for it (cases beyond their tolerance).
    pub report: Option<String>,
}

/// The table's cases (nothing is run: building the plan only lists them).
pub fn plan() -> Result<Plan, String> {
    use crate::families::{self, compute, render, CaseResult, Outcome};
    use crate::scenes::{self, SceneClass};
    let classify = |r: CaseResult| match &r.outcome {
        Outcome::Exact => (Class::Exact, None),
        Outcome::WithinTolerance => (Class::Within, None),
        Outcome::Beyond(why) => {
            let known = families::known(r.family, &r.case);
            let listed = known.map_or("NOT LISTED".to_string(), |k| format!("known: {}", k.why));
            let line = format!(
                "{}/{}: beyond tolerance ({listed}): {why}",
                r.family, r.case
            );
            match known {
                Some(_) => (Class::Known, Some(line)),
                None => (Class::Failing, Some(line)),
            }
        }
    };
    let mut plan = Plan {
        groups: Vec::new(),
        cases: Vec::new(),
    };
    let group = |plan: &mut Plan, name: &str, covers: &str, tolerance: &str| {
        plan.groups.push(Group {
            name: name.to_string(),
            covers: covers.to_string(),
            tolerance: tolerance.to_string(),
        });
        plan.groups.len() - 1
    };
    for family in render::families() {
        let g = group(&mut plan, family.name, family.covers, family.tolerance);
        let name = family.name;
        for case in family.cases {
            plan.cases.push(PlannedCase {
                group: g,
                name: case.name.clone(),
                run: Box::new(move |_| render::run_case(name, &case).map(classify)),
            });
        }
    }
    for family in compute::families() {
        let g = group(&mut plan, family.name, family.covers, family.tolerance);
        let name = family.name;
        for case in family.cases {
            plan.cases.push(PlannedCase {
                group: g,
                name: case.name.clone(),
                run: Box::new(move |lavapipe| {
                    compute::run_case(lavapipe, name, &case).map(classify)
                }),
            });
        }
    }
    // The shipped scenes (at 256x256, as tests/render.rs draws them)
    // and the focused render cases, under their stated tolerances.
    for (family, covers, dir, size) in [
        (
            "scenes",
            "every scene of shaders/scenes/ (256x256), every readable target",
            scenes::scenes_dir(),
            Some([256, 256]),
        ),
        (
            "focused-render",
            "the focused cases of conformance/tests/render/ (fan, depth, blend, MSAA)",
            scenes::cases_dir(),
            None,
        ),
    ] {
        let g = group(
            &mut plan,
            family,
            covers,
            "per target, stated in KNOWN_DIFFERENCES.md (\"Rendering\")",
        );
        for path in scenes::tomls(&dir)? {
            let name = path
                .file_name()
                .map(|f| f.to_string_lossy().into_owned())
                .unwrap_or_default();
            let shown = name.clone();
            plan.cases.push(PlannedCase {
                group: g,
                name,
                run: Box::new(move |_| {
                    let results = scenes::run_scene(&path, size)?;
                    Ok(match scenes::classify(&shown, &results) {
                        SceneClass::Exact => (Class::Exact, None),
                        SceneClass::Within => (Class::Within, None),
                        SceneClass::Known => (Class::Known, None),
                        SceneClass::Failing => (
                            Class::Failing,
                            Some(format!("{family}/{shown}: beyond its stated tolerance")),
                        ),
                    })
                }),
            });
        }
    }
    Ok(plan)
}

/// The lines a run prints (each group's reported cases, then its counts)
/// and the table's rows, from `records` of `groups`.
pub fn summarize_records(groups: &[Group], records: &[CaseRecord]) -> (Vec<String>, Vec<TableRow>) {
    let mut lines = Vec::new();
    let mut rows = Vec::new();
    for g in groups {
        let mut s = Summary::default();
        for r in records.iter().filter(|r| r.group == g.name) {
            lines.extend(r.report.clone());
            s.cases += 1;
            match r.class {
                Class::Exact => s.exact += 1,
                Class::Within => s.within += 1,
                Class::Known => s.known += 1,
                Class::Failing => s.failing += 1,
            }
        }
        lines.push(format!(
            "{}: {} cases, {} exact, {} within tolerance, {} known, {} failing",
            g.name, s.cases, s.exact, s.within, s.known, s.failing
        ));
        rows.push(TableRow {
            family: g.name.clone(),
            covers: g.covers.clone(),
            tolerance: g.tolerance.clone(),
            summary: s,
        });
    }
    (lines, rows)
}

/// The Markdown of the conformance table.
pub fn table_text(rows: &[TableRow], reference: &str) -> String {
    let mut text = crate::families::table(rows, reference);
    text.push_str(
        "\nA scene counts as exact when every readable target is bit-identical, \
         within when every target stays within its per-channel limit, known when some \
         pixels are over it as stated (texture filtering, see \
         `conformance/KNOWN_DIFFERENCES.md`). Not in the table: the compute file tests, \
         kernels, integer edge values and the scalar builtin sweep of \
         `conformance/tests/compute.rs` (their numbers are in \
         `conformance/KNOWN_DIFFERENCES.md`).\n",
    );
    text
}

/// A person's line: on standard output, or standard error when standard
/// output carries a JSON report.
fn say(json: bool, line: &str) {
    if json {
        eprintln!("{line}");
    } else {
        println!("{line}");
    }
}

/// The report format's version (a merge refuses others).
const REPORT_VERSION: u64 = 1;

/// The JSON report of a run of `shard` of a table of `total` cases.
pub fn report_json(shard: Shard, total: usize, reference: &str, records: &[CaseRecord]) -> Json {
    let cases: Vec<Json> = records
        .iter()
        .map(|r| {
            json!({
                "index": r.index, "family": r.group, "case": r.case,
                "class": r.class.name(), "report": r.report,
            })
        })
        .collect();
    let failing = records.iter().filter(|r| r.class == Class::Failing).count();
    json!({
        "wgsim_conform_report": REPORT_VERSION,
        "reference": reference,
        "shard": { "index": shard.index, "count": shard.count },
        "total_cases": total,
        "cases": cases,
        "pass": failing == 0,
    })
}

/// A shard's report, read back.
#[derive(Debug)]
pub struct Report {
    /// The shard it ran.
    pub shard: Shard,
    /// The number of cases in the whole table.
    pub total: usize,
    /// The reference it ran against.
    pub reference: String,
    /// Its cases.
    pub cases: Vec<CaseRecord>,
}

/// The largest report read (a whole table's is a few hundred KB).
const MAX_REPORT: u64 = 64 << 20;

/// Read the report in `path`; errors name the file and the field.
pub fn read_report(path: &Path) -> Result<Report, String> {
    let shown = path.display();
    let size = std::fs::metadata(path)
        .map_err(|e| format!("--merge {shown}: {e}"))?
        .len();
    if size > MAX_REPORT {
        return Err(format!(
            "--merge {shown}: {size} bytes is too large for a report (at most {MAX_REPORT})"
        ));
    }
    let text = std::fs::read_to_string(path).map_err(|e| format!("--merge {shown}: {e}"))?;
    parse_report(&text).map_err(|e| format!("--merge {shown}: {e}"))
}

/// Parse a report's JSON text.
pub fn parse_report(text: &str) -> Result<Report, String> {
    let v: Json = serde_json::from_str(text).map_err(|e| {
        format!("not a JSON report ({e}); write one with `wgsim conform --shard I/N --json`")
    })?;
    let version = v.get("wgsim_conform_report").and_then(Json::as_u64);
    if version != Some(REPORT_VERSION) {
        return Err(format!(
            "not a `wgsim conform --shard I/N --json` report of version {REPORT_VERSION} (`wgsim_conform_report` is {})",
            v.get("wgsim_conform_report").map_or("missing".into(), |x| x.to_string())
        ));
    }
    let uint = |v: &Json, field: &str| {
        v.get(field)
            .and_then(Json::as_u64)
            .and_then(|n| usize::try_from(n).ok())
            .ok_or_else(|| format!("`{field}` is missing or not a whole number"))
    };
    let text_of = |v: &Json, field: &str| {
        v.get(field)
            .and_then(Json::as_str)
            .map(str::to_string)
            .ok_or_else(|| format!("`{field}` is missing or not a string"))
    };
    let shard = v.get("shard").ok_or("`shard` is missing")?;
    let shard = Shard {
        index: uint(shard, "index").map_err(|e| format!("shard: {e}"))?,
        count: uint(shard, "count").map_err(|e| format!("shard: {e}"))?,
    };
    if shard.count == 0 || shard.index == 0 || shard.index > shard.count {
        return Err(format!("`shard` {shard} is not a shard (1 <= I <= N)"));
    }
    let total = uint(&v, "total_cases")?;
    let reference = text_of(&v, "reference")?;
    let list = v
        .get("cases")
        .and_then(Json::as_array)
        .ok_or("`cases` is missing or not an array")?;
    let mut cases = Vec::new();
    for (i, c) in list.iter().enumerate() {
        let at = |e: String| format!("cases[{i}]: {e}");
        let class = text_of(c, "class").map_err(at)?;
        let report = match c.get("report") {
            None | Some(Json::Null) => None,
            Some(Json::String(s)) => Some(s.clone()),
            Some(_) => return Err(at("`report` is not a string".into())),
        };
        cases.push(CaseRecord {
            index: uint(c, "index").map_err(at)?,
            group: text_of(c, "family").map_err(at)?,
            case: text_of(c, "case").map_err(at)?,
            class: Class::from_name(&class).ok_or_else(|| {
                at(format!(
                    "`class` `{class}` is not exact, within, known or failing"
                ))
            })?,
            report,
        });
    }
    Ok(Report {
        shard,
        total,
        reference,
        cases,
    })
}

/// Check that `reports` are shards 1/N to N/N of `plan`'s cases, each
/// holding exactly its cases; the records of all, in the table's order,
/// and the reference. `names` shows each report in errors.
pub fn merge_reports(
    plan_cases: &[(String, String)],
    reports: &[(String, Report)],
) -> Result<(Vec<CaseRecord>, String), String> {
    let (first_name, first) = reports.first().ok_or("--merge needs the shards' reports")?;
    let count = first.shard.count;
    let mut seen: Vec<Option<&str>> = vec![None; count];
    for (name, r) in reports {
        if r.shard.count != count {
            return Err(format!(
                "{name} is shard {} but {first_name} is shard {}: the reports must split the cases into the same number of shards",
                r.shard, first.shard
            ));
        }
        if let Some(other) = seen[r.shard.index - 1] {
            return Err(format!("{other} and {name} are both shard {}", r.shard));
        }
        seen[r.shard.index - 1] = Some(name);
    }
    let missing: Vec<String> = (1..=count)
        .filter(|&i| seen[i - 1].is_none())
        .map(|i| format!("{i}/{count}"))
        .collect();
    if !missing.is_empty() {
        let (noun, verb) = match missing.len() {
            1 => ("shard", "is"),
            _ => ("shards", "are"),
        };
        return Err(format!(
            "{noun} {} {verb} missing: merge one report of each shard, 1/{count} to {count}/{count}",
            missing.join(", ")
        ));
    }
    for (name, r) in reports {
        if r.total != plan_cases.len() {
            return Err(format!(
                "{name} is of a table of {} cases; this wgsim's has {}: the shards ran another version",
                r.total,
                plan_cases.len()
            ));
        }
        if r.reference != first.reference {
            return Err(format!(
                "{name} ran against {} but {first_name} against {}: every shard must run on the same reference",
                r.reference, first.reference
            ));
        }
    }
    let mut slots: Vec<Option<CaseRecord>> = vec![None; plan_cases.len()];
    for (name, r) in reports {
        for c in &r.cases {
            let Some((group, case)) = plan_cases.get(c.index) else {
                return Err(format!(
                    "{name}: case {} is beyond the table's {} cases",
                    c.index,
                    plan_cases.len()
                ));
            };
            if (&c.group, &c.case) != (group, case) {
                return Err(format!(
                    "{name}: case {} is {}/{}, but this wgsim's case {} is {group}/{case}: the shards ran another version",
                    c.index, c.group, c.case, c.index
                ));
            }
            let owner = Shard::of_case(c.index, count);
            if owner != r.shard {
                return Err(format!(
                    "{name} (shard {}) holds case {} ({group}/{case}), which is shard {owner}'s",
                    r.shard, c.index
                ));
            }
            if slots[c.index].is_some() {
                return Err(format!(
                    "{name} holds case {} ({group}/{case}) twice",
                    c.index
                ));
            }
            slots[c.index] = Some(c.clone());
        }
    }
    let mut records = Vec::new();
    for (k, slot) in slots.into_iter().enumerate() {
        match slot {
            Some(r) => records.push(r),
            None => {
                let owner = Shard::of_case(k, count);
                let name = seen[owner.index - 1].unwrap_or("?");
                let (group, case) = &plan_cases[k];
                return Err(format!(
                    "{name} (shard {owner}) lacks case {k} ({group}/{case}): a shard's report must hold all its cases"
                ));
            }
        }
    }
    Ok((records, first.reference.clone()))
}

/// Print a run's lines, write the table to `files`; the exit status.
fn finish(
    groups: &[Group],
    records: &[CaseRecord],
    reference: &str,
    files: &[PathBuf],
    json: bool,
    start: std::time::Instant,
) -> Result<ExitCode, String> {
    let (lines, rows) = summarize_records(groups, records);
    for line in &lines {
        say(json, line);
    }
    let text = table_text(&rows, reference);
    for file in files {
        write_table(file, &text)?;
        say(
            json,
            &format!(
                "wrote {} ({} families) in {:.1} s",
                file.display(),
                rows.len(),
                start.elapsed().as_secs_f64()
            ),
        );
    }
    let failing: usize = rows.iter().map(|r| r.summary.failing).sum();
    Ok(if failing == 0 {
        ExitCode::SUCCESS
    } else {
        ExitCode::from(1)
    })
}

/// `wgsim conform --table FILE` (and `--shard I/N`): run the cases of
/// `shard` (every case for [`Shard::ALL`]), print each case beyond its
/// tolerance and each family's counts, write the table (Markdown) to
/// `files` (a shard writes none), and with `json` print the run's report
/// on standard output (the lines go to standard error then). Exit status
/// 1 when a case is beyond its tolerance and not a listed known
/// difference.
pub fn run(
    files: &[PathBuf],
    lavapipe: &Lavapipe,
    shard: Shard,
    json: bool,
) -> Result<ExitCode, String> {
    let start = std::time::Instant::now();
    let plan = plan()?;
    let total = plan.cases.len();
    let groups = plan.groups;
    let mut records = Vec::new();
    let progress = std::sync::Arc::new(wgsim_runtime::progress::Progress::new());
    progress.add_work((0..total).filter(|&i| shard.selects(i)).count() as u64);
    let bar = wgsim_args::progress_bar::Bar::follow(&progress, "cases");
    for (index, case) in plan.cases.into_iter().enumerate() {
        if !shard.selects(index) {
            continue;
        }
        let (class, report) = (case.run)(lavapipe)?;
        progress.advance(1);
        records.push(CaseRecord {
            index,
            group: groups[case.group].name.clone(),
            case: case.name,
            class,
            report,
        });
    }
    drop(bar);
    if shard != Shard::ALL {
        say(
            json,
            &format!(
                "shard {shard}: {} of the table's {total} cases",
                records.len()
            ),
        );
    }
    let reference = lavapipe.describe();
    let status = finish(&groups, &records, &reference, files, json, start)?;
    if json {
        println!("{}", report_json(shard, total, &reference, &records));
    }
    Ok(status)
}

/// `wgsim conform --merge REPORT... [--table FILE]`: the whole table's
/// lines, table and exit status from the reports of shards 1/N to N/N,
/// as one unsharded run gives them; with `json`, the merged report.
pub fn merge(paths: &[PathBuf], files: &[PathBuf], json: bool) -> Result<ExitCode, String> {
    let start = std::time::Instant::now();
    let mut reports = Vec::new();
    for p in paths {
        reports.push((p.display().to_string(), read_report(p)?));
    }
    let plan = plan()?;
    let names: Vec<(String, String)> = plan
        .cases
        .iter()
        .map(|c| (plan.groups[c.group].name.clone(), c.name.clone()))
        .collect();
    let (records, reference) =
        merge_reports(&names, &reports).map_err(|e| format!("--merge: {e}"))?;
    let status = finish(&plan.groups, &records, &reference, files, json, start)?;
    if json {
        println!(
            "{}",
            report_json(Shard::ALL, names.len(), &reference, &records)
        );
    }
    Ok(status)
}

#[cfg(test)]
mod tests {
    use super::*;

    /// `(group, case)` of every planned case.
    fn names() -> Vec<(String, String)> {
        let plan = plan().unwrap();
        plan.cases
            .iter()
            .map(|c| (plan.groups[c.group].name.clone(), c.name.clone()))
            .collect()
    }

    /// A made-up result for every case (no case is run).
    fn records(names: &[(String, String)]) -> Vec<CaseRecord> {
        names
            .iter()
            .enumerate()
            .map(|(index, (group, case))| {
                let class = [
                    Class::Exact,
                    Class::Within,
                    Class::Exact,
                    Class::Known,
                    Class::Failing,
                ][index % 5];
                CaseRecord {
                    index,
                    group: group.clone(),
                    case: case.clone(),
                    class,
                    report: (class == Class::Failing).then(|| format!("{group}/{case}: beyond")),
                }
            })
            .collect()
    }

    /// The reports of shards 1/N to N/N of `all`, through their JSON text.
    fn shard_reports(all: &[CaseRecord], count: usize) -> Vec<(String, Report)> {
        (1..=count)
            .map(|index| {
                let shard = Shard { index, count };
                let mine: Vec<CaseRecord> = all
                    .iter()
                    .filter(|r| shard.selects(r.index))
                    .cloned()
                    .collect();
                let text = report_json(shard, all.len(), "llvmpipe", &mine).to_string();
                (format!("shard-{index}.json"), parse_report(&text).unwrap())
            })
            .collect()
    }

    #[test]
    fn the_shards_together_hold_every_case_once() {
        let names = names();
        assert!(names.len() > 100, "{}", names.len());
        for count in [1, 2, 3, 7, names.len(), names.len() + 5] {
            let mut seen = vec![0; names.len()];
            for index in 1..=count {
                let shard = Shard { index, count };
                for (k, n) in seen.iter_mut().enumerate() {
                    if shard.selects(k) {
                        *n += 1;
                    }
                }
            }
            assert!(seen.iter().all(|&n| n == 1), "{count} shards");
        }
        // The order is the table's, and the same on every listing.
        assert_eq!(names, super::tests::names());
        let groups: Vec<&str> = names.iter().map(|n| n.0.as_str()).collect();
        assert_eq!(groups.last(), Some(&"focused-render"));
    }

    #[test]
    fn merged_shards_give_the_unsharded_summary_and_table() {
        let names = names();
        let all = records(&names);
        let groups = plan().unwrap().groups;
        let whole = summarize_records(&groups, &all);
        let whole_table = table_text(&whole.1, "llvmpipe");
        for count in [1, 2, 4, 9] {
            let reports = shard_reports(&all, count);
            let (merged, reference) = merge_reports(&names, &reports).unwrap();
            assert_eq!(merged, all);
            assert_eq!(reference, "llvmpipe");
            let (lines, rows) = summarize_records(&groups, &merged);
            assert_eq!(lines, whole.0);
            assert_eq!(table_text(&rows, &reference), whole_table);
            // The order of the reports does not matter.
            let mut reversed = reports;
            reversed.reverse();
            assert_eq!(merge_reports(&names, &reversed).unwrap().0, all);
        }
    }

    #[test]
    fn merge_refuses_mismatched_missing_and_foreign_shards() {
        let names = names();
        let all = records(&names);
        let err = |reports: &[(String, Report)]| merge_reports(&names, reports).unwrap_err();
        let three = || shard_reports(&all, 3);
        // A missing shard.
        let mut r = three();
        r.remove(1);
        assert_eq!(
            err(&r),
            "shard 2/3 is missing: merge one report of each shard, 1/3 to 3/3"
        );
        let mut r = three();
        r.truncate(1);
        assert!(
            err(&r).starts_with("shards 2/3, 3/3 are missing"),
            "{}",
            err(&r)
        );
        assert_eq!(
            merge_reports(&names, &[]).unwrap_err(),
            "--merge needs the shards' reports"
        );
        // A shard twice.
        let mut r = three();
        let again = shard_reports(&all, 3).remove(0);
        r.push(("copy.json".into(), again.1));
        assert_eq!(err(&r), "shard-1.json and copy.json are both shard 1/3");
        // Shards of different splits.
        let mut r = three();
        r[2] = shard_reports(&all, 4).remove(2);
        assert!(
            err(&r).contains("is shard 3/4 but shard-1.json is shard 1/3"),
            "{}",
            err(&r)
        );
        // A report of another table.
        let mut r = three();
        r[0].1.total += 1;
        assert!(
            err(&r).contains("shard-1.json is of a table of"),
            "{}",
            err(&r)
        );
        let mut r = three();
        r[1].1.cases[0].case = "renamed".into();
        assert!(err(&r).contains("shard-2.json: case 1 is"), "{}", err(&r));
        // A case of another shard, or one left out.
        let mut r = three();
        let stray = r[0].1.cases[0].clone();
        r[1].1.cases.push(stray);
        assert!(
            err(&r).contains("shard-2.json (shard 2/3) holds case 0"),
            "{}",
            err(&r)
        );
        let mut r = three();
        r[2].1.cases.pop();
        assert!(
            err(&r).contains("shard-3.json (shard 3/3) lacks case"),
            "{}",
            err(&r)
        );
        // Another reference.
        let mut r = three();
        r[1].1.reference = "swiftshader".into();
        assert!(err(&r).contains("every shard must run on the same reference"));
    }

    #[test]
    fn reports_that_are_not_reports_are_refused_naming_the_field() {
        for (text, message) in [
            ("", "not a JSON report"),
            ("[]", "not a `wgsim conform --shard I/N --json` report"),
            (
                r#"{"wgsim_conform_report": 2}"#,
                "of version 1 (`wgsim_conform_report` is 2)",
            ),
            (r#"{"wgsim_conform_report": 1}"#, "`shard` is missing"),
            (
                r#"{"wgsim_conform_report": 1, "shard": {"index": 0, "count": 2}}"#,
                "`shard` 0/2 is not a shard",
            ),
            (
                r#"{"wgsim_conform_report": 1, "shard": {"index": 3, "count": 2}}"#,
                "`shard` 3/2 is not a shard",
            ),
            (
                r#"{"wgsim_conform_report": 1, "shard": {"index": 1, "count": -2}}"#,
                "shard: `count` is missing or not a whole number",
            ),
            (
                r#"{"wgsim_conform_report": 1, "shard": {"index": 1, "count": 1}, "total_cases": 3, "reference": "x", "cases": [{"index": 0, "family": "f", "case": "c", "class": "great"}]}"#,
                "cases[0]: `class` `great` is not exact",
            ),
            (
                r#"{"wgsim_conform_report": 1, "shard": {"index": 1, "count": 1}, "total_cases": 3, "reference": "x", "cases": [{"family": "f"}]}"#,
                "cases[0]: `class` is missing",
            ),
        ] {
            let e = parse_report(text).unwrap_err();
            assert!(e.contains(message), "{text}: {e}");
        }
        let dir = std::env::temp_dir().join(format!("wgsim-report-{}", std::process::id()));
        std::fs::create_dir_all(&dir).unwrap();
        let file = dir.join("bad.json");
        std::fs::write(&file, "{").unwrap();
        let e = read_report(&file).unwrap_err();
        assert!(
            e.starts_with(&format!("--merge {}: not a JSON report", file.display())),
            "{e}"
        );
        let e = read_report(&dir.join("none.json")).unwrap_err();
        assert!(e.contains("none.json"), "{e}");
        let _ = std::fs::remove_dir_all(&dir);
    }

    #[test]
    fn the_table_replaces_only_what_lies_between_its_markers() {
        let dir = std::env::temp_dir().join(format!("wgsim-table-{}", std::process::id()));
        std::fs::create_dir_all(&dir).unwrap();
        let table = "# Title\n\nText.\n\n| a | b |\n|---|---|\n| 1 | 2 |\n\nMore.\n";
        let readme = dir.join("README.md");
        std::fs::write(
            &readme,
            "intro\n<!-- conformance-table -->\n| old |\n<!-- /conformance-table -->\nrest\n",
        )
        .unwrap();
        write_table(&readme, table).unwrap();
        assert_eq!(
            std::fs::read_to_string(&readme).unwrap(),
            "intro\n<!-- conformance-table -->\n| a | b |\n|---|---|\n| 1 | 2 |\n<!-- /conformance-table -->\nrest\n"
        );
        let whole = dir.join("docs/table.md");
        write_table(&whole, table).unwrap();
        assert_eq!(std::fs::read_to_string(&whole).unwrap(), table);
        let _ = std::fs::remove_dir_all(&dir);
    }
}
