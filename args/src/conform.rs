//! `wgsim conform`'s arguments: what to draw or dispatch with wgsim and
//! with wgpu on lavapipe, and how far apart the results may be. The
//! comparison itself is the conformance crate's (`wgsim_conformance::conform`,
//! built with the binary's `conform` feature); the arguments live here so
//! that `wgsim conform --help` is the same with or without it.

use clap::Args;
use std::fmt;
use std::path::PathBuf;

/// One part of the conformance cases for `--shard I/N`: case `k` (0-based,
/// in the table's order) runs in shard `k mod N + 1`, so shards `1/N` to
/// `N/N` together run every case exactly once.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct Shard {
    /// 1-based: 1 to `count`.
    pub index: usize,
    /// How many shards the cases are split into (at least 1).
    pub count: usize,
}

impl Shard {
    /// The whole list, unsplit.
    pub const ALL: Shard = Shard { index: 1, count: 1 };

    /// Whether case `k` (0-based, in the table's order) is this shard's.
    pub fn selects(&self, k: usize) -> bool {
        k % self.count + 1 == self.index
    }

    /// The shard of case `k` among `count` shards.
    pub fn of_case(k: usize, count: usize) -> Shard {
        Shard {
            index: k % count.max(1) + 1,
            count: count.max(1),
        }
    }
}

impl fmt::Display for Shard {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        write!(f, "{}/{}", self.index, self.count)
    }
}

/// The most shards `--shard` accepts (far more than there are cases).
pub const MAX_SHARDS: usize = 100_000;

/// Parse `--shard I/N`: 1 <= I <= N, 1 <= N <= [`MAX_SHARDS`].
pub fn parse_shard(text: &str) -> Result<Shard, String> {
    let usage = "expected I/N with 1 <= I <= N, like 2/4 (the second of four shards; \
                 a 0-based index such as JOB_COMPLETION_INDEX needs +1)";
    let (i, n) = text
        .split_once('/')
        .ok_or_else(|| format!("`{text}`: {usage}"))?;
    let number = |s: &str, what: &str| {
        let s = s.trim();
        if s.is_empty() || !s.bytes().all(|b| b.is_ascii_digit()) {
            return Err(format!(
                "`{text}`: {what} `{s}` is not a whole number; {usage}"
            ));
        }
        s.parse::<usize>()
            .ok()
            .filter(|&v| v <= MAX_SHARDS)
            .ok_or_else(|| format!("`{text}`: {what} `{s}` is over {MAX_SHARDS}"))
    };
    let (index, count) = (number(i, "I")?, number(n, "N")?);
    if count == 0 {
        return Err(format!("`{text}`: N must be at least 1; {usage}"));
    }
    if index == 0 || index > count {
        return Err(format!(
            "`{text}`: I must be between 1 and N ({count}); {usage}"
        ));
    }
    Ok(Shard { index, count })
}

/// Arguments of `wgsim conform`.
#[derive(Args)]
pub struct ConformArgs {
    /// A scene (.toml), a bare render shader (.wgsl: one @vertex and one
    /// @fragment entry point, no bindings), or a directory (every *.toml in
    /// it, sorted). Not needed with `--table`.
    pub input: Option<PathBuf>,
    /// Largest per-channel difference not counted: LSB for unorm formats,
    /// absolute for float and depth formats.
    #[arg(long, default_value_t = 1.0)]
    pub tolerance: f32,
    /// Fraction of pixels that may be over the tolerance (0 to 1).
    #[arg(long, default_value_t = 0.0)]
    pub max_fraction: f64,
    /// Target size WxH (a bare shader: default 256x256; a scene: its targets
    /// without their own size).
    #[arg(long, value_name = "WxH")]
    pub size: Option<String>,
    /// Render a scene's passes N times both ways (per-frame buffer fields
    /// and `swap` pairs, as `wgsim render --frames`) and compare the last
    /// frame.
    /// (default: the scene's `frames`, or 1)
    #[arg(long, value_name = "N")]
    pub frames: Option<u32>,
    /// Vertices a bare shader draws (triangle-list).
    #[arg(long, default_value_t = 3)]
    pub vertices: u32,
    /// A compute shader: workgroups to dispatch, X[,Y[,Z]] (compares its
    /// storage buffers instead of images).
    #[arg(long, value_name = "X[,Y[,Z]]")]
    pub dispatch: Option<String>,
    /// A compute shader's storage buffer: G:B:SIZE (zero-filled) or G:B=FILE.
    #[arg(long = "buffer", value_name = "G:B:SIZE|G:B=FILE")]
    pub buffers: Vec<String>,
    /// A compute shader's uniform buffer: G:B=FILE.
    #[arg(long = "uniform", value_name = "G:B=FILE")]
    pub uniforms: Vec<String>,
    /// A compute shader's entry point (needed when it has several).
    #[arg(long)]
    pub entry: Option<String>,
    /// ULP two `f32` buffer elements may be apart (integers are exact).
    #[arg(long, default_value_t = 0)]
    pub max_ulp: u64,
    /// The absolute difference two `f32` values of a scene's written
    /// buffers may have (they agree within this or within --max-ulp).
    #[arg(long, default_value_t = 0.0, value_name = "DIFF")]
    pub max_abs: f64,
    /// Write a diff image per target here (SCENE-TARGET-diff.png).
    #[arg(long, value_name = "DIR")]
    pub diff_dir: Option<PathBuf>,
    /// Print one JSON object with every number instead of lines.
    #[arg(long)]
    pub json: bool,
    /// Run every conformance family (render and compute) and write the
    /// Markdown conformance table to FILE (e.g. docs/conformance.md);
    /// repeatable. A file that holds the markers `<!-- conformance-table -->`
    /// and `<!-- /conformance-table -->` (README.md) gets only the text
    /// between them replaced.
    #[arg(long, value_name = "FILE")]
    pub table: Vec<PathBuf>,
    /// Run only shard I of N of `--table`'s cases (I from 1 to N): case k,
    /// 0-based in the table's order, runs in shard k mod N + 1. A shard
    /// writes no table: give `--json` for its report, and merge the
    /// reports with `--merge`.
    #[arg(long, value_name = "I/N", value_parser = parse_shard, allow_hyphen_values = true)]
    pub shard: Option<Shard>,
    /// Merge the `--shard --json` reports of shards 1/N to N/N (one each)
    /// into the whole run's summary, exit status and, with `--table`, its
    /// table; `--json` prints the merged report. Runs nothing.
    #[arg(long, value_name = "REPORT", num_args = 1..)]
    pub merge: Vec<PathBuf>,
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn shards_are_parsed_and_bad_ones_refused() {
        assert_eq!(parse_shard("2/4"), Ok(Shard { index: 2, count: 4 }));
        assert_eq!(parse_shard("1/1"), Ok(Shard::ALL));
        assert_eq!(parse_shard(" 3 / 3 "), Ok(Shard { index: 3, count: 3 }));
        for (bad, text) in [
            ("0/4", "I must be between 1 and N (4)"),
            ("5/4", "I must be between 1 and N (4)"),
            ("1/0", "N must be at least 1"),
            ("0/0", "N must be at least 1"),
            ("-1/4", "I `-1` is not a whole number"),
            ("1/-4", "N `-4` is not a whole number"),
            ("2", "expected I/N"),
            ("a/b", "I `a` is not a whole number"),
            ("1/4/5", "N `4/5` is not a whole number"),
            (
                "1/99999999999999999999999",
                "N `99999999999999999999999` is over 100000",
            ),
            ("", "expected I/N"),
        ] {
            let e = parse_shard(bad).unwrap_err();
            assert!(e.contains(text), "{bad}: {e}");
        }
    }

    #[test]
    fn every_case_is_in_exactly_one_shard() {
        for count in 1..=9 {
            for k in 0..100 {
                let owners: Vec<usize> = (1..=count)
                    .filter(|&index| Shard { index, count }.selects(k))
                    .collect();
                assert_eq!(owners, [k % count + 1], "case {k} of {count} shards");
                assert_eq!(Shard::of_case(k, count).index, owners[0]);
            }
        }
    }

    #[test]
    fn the_flag_goes_through_clap() {
        use clap::Parser;
        #[derive(Parser)]
        struct Cli {
            #[command(flatten)]
            conform: ConformArgs,
        }
        let cli = Cli::try_parse_from(["conform", "--shard", "3/8", "--json"]).unwrap();
        assert_eq!(cli.conform.shard, Some(Shard { index: 3, count: 8 }));
        let e = Cli::try_parse_from(["conform", "--shard", "9/8"])
            .err()
            .unwrap()
            .to_string();
        assert!(
            e.contains("--shard") && e.contains("between 1 and N (8)"),
            "{e}"
        );
        let e = Cli::try_parse_from(["conform", "--shard", "-1/8"])
            .err()
            .unwrap()
            .to_string();
        assert!(e.contains("I `-1` is not a whole number"), "{e}");
        let cli =
            Cli::try_parse_from(["conform", "--merge", "a.json", "b.json", "--table", "t.md"])
                .unwrap();
        assert_eq!(cli.conform.merge.len(), 2);
        assert_eq!(cli.conform.table.len(), 1);
    }
}
