//! `wgsim fuzz`'s arguments. `wgsim fuzz diff` generates random valid
//! compute programs, runs each with wgsim and with wgpu on lavapipe, and
//! reduces and writes every program whose results differ; the work is the
//! conformance crate's (`wgsim_conformance::fuzz`, built with the binary's
//! `conform` feature), the arguments live here so that `wgsim fuzz --help`
//! is the same with or without it.

use crate::conform::{parse_shard, Shard};
use clap::{Args, Subcommand};
use std::path::PathBuf;

/// Arguments of `wgsim fuzz`.
#[derive(Args)]
pub struct FuzzArgs {
    #[command(subcommand)]
    pub command: FuzzCommand,
}

/// The fuzzers.
#[derive(Subcommand)]
pub enum FuzzCommand {
    /// Compare wgsim with wgpu on lavapipe on generated compute programs.
    Diff(FuzzDiffArgs),
}

/// The most programs one run may generate.
pub const MAX_COUNT: u64 = 1 << 40;

fn parse_count(text: &str) -> Result<u64, String> {
    let n: u64 = text
        .trim()
        .parse()
        .map_err(|_| format!("`{text}` is not a whole number"))?;
    if n > MAX_COUNT {
        return Err(format!("`{text}` is over {MAX_COUNT}"));
    }
    Ok(n)
}

/// Arguments of `wgsim fuzz diff`.
#[derive(Args)]
pub struct FuzzDiffArgs {
    /// Seed of the programs: program k of seed S is the same on every
    /// machine.
    #[arg(long, default_value_t = 1)]
    pub seed: u64,
    /// Programs to generate: indices 0 to COUNT - 1.
    #[arg(long, default_value_t = 100, value_parser = parse_count, allow_hyphen_values = true)]
    pub count: u64,
    /// Run only shard I of N (I from 1 to N): index k runs in shard
    /// k mod N + 1, so shards 1/N to N/N together run every index once.
    #[arg(long, value_name = "I/N", value_parser = parse_shard, allow_hyphen_values = true)]
    pub shard: Option<Shard>,
    /// Where each difference is written, as DIR/seedS-K/ (the reduced
    /// program, the original, the buffers and a command to reproduce it).
    #[arg(long, value_name = "DIR", default_value = "fuzz-diff")]
    pub out: PathBuf,
    /// Candidates the reducer may run per difference.
    #[arg(long, default_value_t = 400)]
    pub reduce_budget: usize,
    /// Write the programs that differ as generated, unreduced.
    #[arg(long)]
    pub no_reduce: bool,
}

#[cfg(test)]
mod tests {
    use super::*;
    use clap::Parser;

    #[derive(Parser)]
    struct Cli {
        #[command(flatten)]
        fuzz: FuzzArgs,
    }

    #[test]
    fn diff_arguments_parse_and_bad_ones_are_refused() {
        let cli = Cli::try_parse_from([
            "fuzz", "diff", "--seed", "7", "--count", "50", "--shard", "2/3", "--out", "d",
        ])
        .unwrap();
        let FuzzCommand::Diff(d) = cli.fuzz.command;
        assert_eq!((d.seed, d.count), (7, 50));
        assert_eq!(d.shard, Some(Shard { index: 2, count: 3 }));
        assert_eq!(d.out, PathBuf::from("d"));
        let cli = Cli::try_parse_from(["fuzz", "diff"]).unwrap();
        let FuzzCommand::Diff(d) = cli.fuzz.command;
        assert_eq!((d.seed, d.count, d.shard), (1, 100, None));
        assert_eq!(d.out, PathBuf::from("fuzz-diff"));
        for (bad, text) in [
            (vec!["--shard", "4/3"], "between 1 and N (3)"),
            (vec!["--count", "-1"], "not a whole number"),
            (vec!["--count", "99999999999999999"], "is over"),
            (vec!["--seed", "x"], "--seed"),
        ] {
            let mut argv = vec!["fuzz", "diff"];
            argv.extend(bad.iter());
            let e = Cli::try_parse_from(argv).err().unwrap().to_string();
            assert!(e.contains(text), "{bad:?}: {e}");
        }
    }
}
