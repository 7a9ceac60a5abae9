//! `wgsim conform --table FILE`: run every conformance family and write the
//! Markdown conformance table (docs/conformance.md, and the block of
//! README.md between `<!-- conformance-table -->` and
//! `<!-- /conformance-table -->`). This is the generator of those tables;
//! the `wgsim` binary only dispatches to it.

// Output that stops quietly when the reader goes away (`wgsim conform ...
// | head`) instead of panicking on a broken pipe.
macro_rules! println {
    ($($t:tt)*) => {{
        use std::io::Write as _;
        let _ = writeln!(std::io::stdout(), $($t)*);
    }};
}

use crate::Lavapipe;
use std::path::{Path, PathBuf};
use std::process::ExitCode;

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

/// `wgsim conform --table FILE`: run every family, print each case
/// beyond its tolerance, write the table (Markdown) to `file`; exit
/// status 1 when a case is beyond its tolerance and not a listed
/// known difference.
pub fn run(files: &[PathBuf], lavapipe: &Lavapipe) -> Result<ExitCode, String> {
    use crate::families::{self, compute, render, summarize, Outcome, TableRow};
    let start = std::time::Instant::now();
    let mut rows = Vec::new();
    let report = |name: &str, results: &[families::CaseResult]| {
        for r in results {
            if let Outcome::Beyond(why) = &r.outcome {
                let listed = families::known(r.family, &r.case)
                    .map_or("NOT LISTED".to_string(), |k| format!("known: {}", k.why));
                println!("{name}/{}: beyond tolerance ({listed}): {why}", r.case);
            }
        }
        let s = summarize(results);
        println!(
            "{name}: {} cases, {} exact, {} within tolerance, {} known, {} failing",
            s.cases, s.exact, s.within, s.known, s.failing
        );
        s
    };
    for family in render::families() {
        let results = family
            .cases
            .iter()
            .map(|c| render::run_case(family.name, c))
            .collect::<Result<Vec<_>, _>>()?;
        rows.push(TableRow {
            family: family.name.to_string(),
            covers: family.covers.to_string(),
            tolerance: family.tolerance.to_string(),
            summary: report(family.name, &results),
        });
    }
    for family in compute::families() {
        let results = family
            .cases
            .iter()
            .map(|c| compute::run_case(lavapipe, family.name, c))
            .collect::<Result<Vec<_>, _>>()?;
        rows.push(TableRow {
            family: family.name.to_string(),
            covers: family.covers.to_string(),
            tolerance: family.tolerance.to_string(),
            summary: report(family.name, &results),
        });
    }
    // The shipped scenes (at 256x256, as tests/render.rs draws them)
    // and the focused render cases, under their stated tolerances.
    use crate::scenes::{self, SceneClass};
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
        let mut summary = families::Summary::default();
        for path in scenes::tomls(&dir)? {
            let name = path
                .file_name()
                .map(|f| f.to_string_lossy().into_owned())
                .unwrap_or_default();
            let results = scenes::run_scene(&path, size)?;
            summary.cases += 1;
            match scenes::classify(&name, &results) {
                SceneClass::Exact => summary.exact += 1,
                SceneClass::Within => summary.within += 1,
                SceneClass::Known => summary.known += 1,
                SceneClass::Failing => {
                    println!("{family}/{name}: beyond its stated tolerance");
                    summary.failing += 1
                }
            }
        }
        println!(
            "{family}: {} cases, {} exact, {} within tolerance, {} known, {} failing",
            summary.cases, summary.exact, summary.within, summary.known, summary.failing
        );
        rows.push(TableRow {
            family: family.to_string(),
            covers: covers.to_string(),
            tolerance: "per target, stated in KNOWN_DIFFERENCES.md (\"Rendering\")".to_string(),
            summary,
        });
    }
    let mut text = families::table(&rows, &lavapipe.describe());
    text.push_str(
        "\nA scene counts as exact when every readable target is bit-identical, \
         within when every target stays within its per-channel limit, known when some \
         pixels are over it as stated (texture filtering, see \
         `conformance/KNOWN_DIFFERENCES.md`). Not in the table: the compute file tests, \
         kernels, integer edge values and the scalar builtin sweep of \
         `conformance/tests/compute.rs` (their numbers are in \
         `conformance/KNOWN_DIFFERENCES.md`).\n",
    );
    for file in files {
        write_table(file, &text)?;
        println!(
            "wrote {} ({} families) in {:.1} s",
            file.display(),
            rows.len(),
            start.elapsed().as_secs_f64()
        );
    }
    let failing: usize = rows.iter().map(|r| r.summary.failing).sum();
    Ok(if failing == 0 {
        ExitCode::SUCCESS
    } else {
        ExitCode::from(1)
    })
}

#[cfg(test)]
mod tests {
    use super::write_table;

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
