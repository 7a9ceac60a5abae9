//! `wgsim fuzz diff`: differential fuzzing of wgsim against wgpu on
//! lavapipe with generated compute programs.
//!
//! [`generate`] makes program `index` of `seed` (the same text on every
//! machine); [`check`] runs it with wgsim's compute dispatch and on
//! lavapipe and compares the buffers ([`compare`]): integers, and floats
//! (which the generator keeps exact) bit for bit with ±0 equal; the
//! results of transcendental builtins against WGSL's bound around the
//! exact value at the inputs the program stored beside them. A program
//! that differs is reduced ([`reduce`]) while it still differs, and
//! written as a standalone case ([`write_case`]) with a command that
//! reproduces it (`wgsim conform`, which compares the `u32` words
//! exactly).

pub mod generate;
pub mod reduce;

use crate::families::compute::float_builtins;
use crate::{BufferKind, BufferSpec, Lavapipe};
use generate::{Program, SlotKind};
use std::fmt::Write as _;
use std::path::{Path, PathBuf};
use std::process::ExitCode;
use std::time::Instant;
use wgsim_args::fuzz::{FuzzArgs, FuzzCommand, FuzzDiffArgs};
use wgsim_runtime::compute::{dispatch, ComputeOptions};
use wgsim_runtime::output::Batch;

/// What running a program on both sides gave.
#[derive(Clone, Debug, PartialEq)]
pub enum Verdict {
    /// Every compared value agrees.
    Same,
    /// Values differ: one line each (the first few).
    Differs(Vec<String>),
    /// naga rejects the program (a generator bug, or a cut the reducer
    /// tried).
    Invalid(String),
    /// wgsim failed to compile or run a valid program (or panicked).
    WgsimFailed(String),
    /// wgpu/lavapipe failed on a program wgsim ran.
    LavapipeFailed(String),
}

impl Verdict {
    /// Whether this is a finding (not `Same`, not `Invalid`).
    pub fn is_finding(&self) -> bool {
        matches!(
            self,
            Verdict::Differs(_) | Verdict::WgsimFailed(_) | Verdict::LavapipeFailed(_)
        )
    }

    /// Whether `other` is the same kind of finding (what reduction keeps).
    pub fn same_kind(&self, other: &Verdict) -> bool {
        std::mem::discriminant(self) == std::mem::discriminant(other)
    }
}

/// The buffers a run ends with: `out`, `acc`, for each side.
#[derive(Clone, Debug, Default)]
pub struct Runs {
    pub wgsim: Vec<Vec<u8>>,
    pub lavapipe: Vec<Vec<u8>>,
}

/// The initial buffers of `p`: `out` (zeroed), `inp`, `acc` (zeroed).
pub fn buffers(p: &Program) -> Vec<BufferSpec> {
    let inp: Vec<u8> = p.input.iter().flat_map(|w| w.to_le_bytes()).collect();
    vec![
        (0, 0, vec![0; p.out_words() * 4], BufferKind::Storage),
        (0, 1, inp, BufferKind::ReadOnly),
        (
            0,
            2,
            vec![0; generate::ATOMICS as usize * 4],
            BufferKind::Storage,
        ),
    ]
}

fn panic_text(e: Box<dyn std::any::Any + Send>) -> String {
    e.downcast_ref::<&str>()
        .map(|s| s.to_string())
        .or_else(|| e.downcast_ref::<String>().cloned())
        .unwrap_or_else(|| "(no message)".into())
}

/// Parse and validate `wgsl` with naga, as wgsim does: `Err` names the
/// problem.
pub fn validate(wgsl: &str) -> Result<wgsim_compiler::ShaderModule, String> {
    wgsim_compiler::ShaderModule::parse("fuzz.wgsl", wgsl).map_err(|d| d.to_string())
}

/// Run `p` with wgsim: the `out` and `acc` buffers afterwards.
pub fn run_wgsim(p: &Program, wgsl: &str) -> Result<Vec<Vec<u8>>, Verdict> {
    let module = validate(wgsl).map_err(Verdict::Invalid)?;
    let specs = buffers(p);
    let groups = [p.groups, 1, 1];
    let run = std::panic::catch_unwind(move || -> Result<Vec<Vec<u8>>, String> {
        let program =
            wgsim_compiler::compile(&module, None, &wgsim_compiler::CompileOptions::default())
                .map_err(|d| format!("compile: {d}"))?;
        let mut ours = crate::wgsim_buffers(&specs);
        dispatch(&program, &mut ours, groups, &ComputeOptions::default())
            .map_err(|e| format!("dispatch: {e}"))?;
        Ok(vec![ours[0].data.clone(), ours[2].data.clone()])
    });
    match run {
        Ok(Ok(b)) => Ok(b),
        Ok(Err(e)) => Err(Verdict::WgsimFailed(e)),
        Err(e) => Err(Verdict::WgsimFailed(format!("panic: {}", panic_text(e)))),
    }
}

/// Run `p` with wgsim and on lavapipe and compare.
pub fn check(lavapipe: &Lavapipe, p: &Program) -> (Verdict, Runs) {
    let wgsl = p.wgsl();
    let ours = match run_wgsim(p, &wgsl) {
        Ok(b) => b,
        Err(v) => return (v, Runs::default()),
    };
    let theirs = match lavapipe.run_compute(&wgsl, "main", &buffers(p), [p.groups, 1, 1]) {
        Ok(b) => vec![b[0].clone(), b[2].clone()],
        Err(e) => {
            return (
                Verdict::LavapipeFailed(e),
                Runs {
                    wgsim: ours,
                    lavapipe: Vec::new(),
                },
            )
        }
    };
    let diffs = compare(p, &ours, &theirs);
    let runs = Runs {
        wgsim: ours,
        lavapipe: theirs,
    };
    if diffs.is_empty() {
        (Verdict::Same, runs)
    } else {
        (Verdict::Differs(diffs), runs)
    }
}

fn word(d: &[u8], i: usize) -> u32 {
    d.get(i * 4..i * 4 + 4)
        .map_or(0, |b| u32::from_le_bytes(b.try_into().expect("4 bytes")))
}

/// The differences between `ours` and `theirs` (`out`, `acc`) by the
/// slot kinds of `p`, one line each (at most 8, then a count).
pub fn compare(p: &Program, ours: &[Vec<u8>], theirs: &[Vec<u8>]) -> Vec<String> {
    let mut lines = Vec::new();
    let mut more = 0usize;
    let mut say = |s: String| {
        if lines.len() < 8 {
            lines.push(s);
        } else {
            more += 1;
        }
    };
    let builtins = float_builtins();
    let slots = p.slots.len().max(1);
    let (a, b) = (&ours[0], &theirs[0]);
    if a.len() != b.len() {
        say(format!("out: {} bytes vs {}", a.len(), b.len()));
    }
    let words = a.len().min(b.len()) / 4;
    let per_invocation = (p.workgroup * p.groups) as usize * slots;
    for i in 0..words {
        let (x, y) = (word(a, i), word(b, i));
        let kind = if i < per_invocation {
            p.slots.get(i % slots).copied().unwrap_or(SlotKind::Int)
        } else {
            SlotKind::Int
        };
        let place = if i < per_invocation {
            format!("out[{i}] (invocation {}, slot {})", i / slots, i % slots)
        } else {
            let k = i - per_invocation;
            format!(
                "out[{i}] (workgroup {}, wat[{}])",
                k / generate::ATOMICS as usize,
                k % generate::ATOMICS as usize
            )
        };
        match kind {
            SlotKind::Int => {
                if x != y {
                    say(format!(
                        "{place}: wgsim {x} (0x{x:08x}, i32 {}), lavapipe {y} (0x{y:08x}, i32 {})",
                        x as i32, y as i32
                    ));
                }
            }
            SlotKind::Float => {
                let (fx, fy) = (f32::from_bits(x), f32::from_bits(y));
                if crate::ulp_distance(fx, fy) != 0 {
                    say(format!(
                        "{place}: f32 wgsim {fx:?} (0x{x:08x}), lavapipe {fy:?} (0x{y:08x})"
                    ));
                }
            }
            SlotKind::Builtin(bi) => {
                if x == y || i < 3 {
                    continue;
                }
                let arg = |k: usize| f32::from_bits(word(a, i - 3 + k)) as f64;
                let (ax, ay, az) = (arg(0), arg(1), arg(2));
                let fb = &builtins[bi];
                let exact = (fb.exact)(ax, ay, az);
                let bound = (fb.bound)(ax, ay, az, exact);
                if !exact.is_finite() || !bound.is_finite() {
                    continue;
                }
                for (side, bits) in [("wgsim", x), ("lavapipe", y)] {
                    let got = f32::from_bits(bits) as f64;
                    // NaN is beyond too.
                    let within = (got - exact).abs() <= bound;
                    if !within {
                        say(format!(
                            "{place}: {} at x={ax:?} y={ay:?} z={az:?}: {side} {got:e} is beyond \
                             WGSL's bound {bound:e} around {exact:e} (wgsim {:?}, lavapipe {:?})",
                            fb.expr,
                            f32::from_bits(x),
                            f32::from_bits(y)
                        ));
                    }
                }
            }
        }
    }
    let (a, b) = (&ours[1], &theirs[1]);
    for i in 0..a.len().min(b.len()) / 4 {
        let (x, y) = (word(a, i), word(b, i));
        if x != y {
            say(format!(
                "acc[{i}]: wgsim {x} (0x{x:08x}), lavapipe {y} (0x{y:08x})"
            ));
        }
    }
    if more > 0 {
        lines.push(format!("... and {more} more"));
    }
    lines
}

/// Reduce `p` while [`check`] still finds the same kind of finding as
/// `verdict`, trying at most `budget` candidates.
pub fn reduce_finding(
    lavapipe: &Lavapipe,
    p: &Program,
    verdict: &Verdict,
    budget: usize,
) -> Program {
    reduce::reduce(p, budget, &mut |c| {
        // Invalid candidates are cheap to refuse before either side runs.
        validate(&c.wgsl()).is_ok() && check(lavapipe, c).0.same_kind(verdict)
    })
}

fn le_bytes(words: &[u32]) -> Vec<u8> {
    words.iter().flat_map(|w| w.to_le_bytes()).collect()
}

/// Write finding `name` into `dir/name/`: the reduced program
/// (`case.wgsl`), the original (`original.wgsl`), the input buffer
/// (`inp.bin`), both sides' `out` and `acc` buffers, and `README.txt` with
/// the dispatch, the differences and the command that reproduces it. All
/// or nothing (one [`Batch`]). Returns the case's directory.
pub fn write_case(
    dir: &Path,
    name: &str,
    original: &Program,
    reduced: &Program,
    verdict: &Verdict,
    runs: &Runs,
) -> Result<PathBuf, String> {
    let case = wgsim_runtime::output::path_in(dir, name)?;
    std::fs::create_dir_all(&case).map_err(|e| format!("cannot create {}: {e}", case.display()))?;
    let mut batch = Batch::new();
    let wgsl = reduced.wgsl();
    batch.write_file(&case.join("case.wgsl"), wgsl.as_bytes())?;
    batch.write_file(&case.join("original.wgsl"), original.wgsl().as_bytes())?;
    batch.write_file(&case.join("inp.bin"), &le_bytes(&reduced.input))?;
    for (side, bufs) in [("wgsim", &runs.wgsim), ("lavapipe", &runs.lavapipe)] {
        for (i, what) in ["out", "acc"].iter().enumerate() {
            if let Some(b) = bufs.get(i) {
                batch.write_file(&case.join(format!("{side}-{what}.bin")), b)?;
            }
        }
    }
    let mut readme = String::new();
    let _ = writeln!(readme, "wgsim fuzz diff finding {name}\n");
    let _ = writeln!(
        readme,
        "dispatch: {} workgroups of @workgroup_size({})",
        reduced.groups, reduced.workgroup
    );
    let _ = writeln!(
        readme,
        "buffers: @binding(0) out: {} u32 words (zeroed), @binding(1) inp: inp.bin, \
         @binding(2) acc: {} words (zeroed)",
        reduced.out_words(),
        generate::ATOMICS
    );
    let _ = writeln!(
        readme,
        "slots per invocation: {} (out[invocation * slots + slot]; after them each \
         workgroup's {} workgroup atomics)",
        reduced.slots.len().max(1),
        generate::ATOMICS
    );
    for (i, k) in reduced.slots.iter().enumerate() {
        if let SlotKind::Builtin(b) = k {
            let _ = writeln!(
                readme,
                "  slot {i}: `{}` of slots {}..{} (x, y, z), compared within WGSL's bound",
                float_builtins()[*b].expr,
                i - 3,
                i - 1
            );
        }
    }
    let _ = writeln!(readme, "\nfinding (reduced program):");
    match verdict {
        Verdict::Differs(lines) => {
            for l in lines {
                let _ = writeln!(readme, "  {l}");
            }
        }
        Verdict::WgsimFailed(e) => {
            let _ = writeln!(readme, "  wgsim failed: {e}");
        }
        Verdict::LavapipeFailed(e) => {
            let _ = writeln!(readme, "  lavapipe failed: {e}");
        }
        Verdict::Same | Verdict::Invalid(_) => {}
    }
    let _ = writeln!(
        readme,
        "\nreproduce (from this directory; compares the u32 words exactly, so \
         builtin slots may differ within their bound too):\n  wgsim conform case.wgsl \
         --dispatch {} --buffer 0:0:{} --buffer 0:1=inp.bin --buffer 0:2:{}",
        reduced.groups,
        reduced.out_words() * 4,
        generate::ATOMICS * 4
    );
    batch.write_file(&case.join("README.txt"), readme.as_bytes())?;
    batch.commit()?;
    Ok(case)
}

/// Run `wgsim fuzz ...`.
pub fn run(args: FuzzArgs) -> Result<ExitCode, String> {
    match args.command {
        FuzzCommand::Diff(d) => diff(d),
    }
}

/// Run `wgsim fuzz diff`.
fn diff(args: FuzzDiffArgs) -> Result<ExitCode, String> {
    let lavapipe = Lavapipe::get()?;
    let shard = args.shard.unwrap_or(wgsim_args::conform::Shard::ALL);
    let started = Instant::now();
    let (mut ran, mut found, mut invalid) = (0u64, 0u64, 0u64);
    let mut last_report = Instant::now();
    for index in 0..args.count {
        if !shard.selects(index as usize) {
            continue;
        }
        let p = generate::generate(args.seed, index);
        let (verdict, _) = check(lavapipe, &p);
        ran += 1;
        match &verdict {
            Verdict::Same => {}
            Verdict::Invalid(e) => {
                // A generator bug: say so, never count it as wgsim's.
                invalid += 1;
                eprintln!(
                    "seed {} index {index}: generated an invalid program: {e}",
                    args.seed
                );
            }
            _ => {
                found += 1;
                let name = format!("seed{}-{index}", args.seed);
                println!("{name}: {}", summary(&verdict));
                let reduced = if args.no_reduce {
                    p.clone()
                } else {
                    reduce_finding(lavapipe, &p, &verdict, args.reduce_budget)
                };
                let (v, runs) = check(lavapipe, &reduced);
                let (v, runs, reduced) = if v.same_kind(&verdict) {
                    (v, runs, reduced)
                } else {
                    // Not reproducible (should not happen): keep the original.
                    let (v, runs) = check(lavapipe, &p);
                    (v, runs, p.clone())
                };
                let case = write_case(&args.out, &name, &p, &reduced, &v, &runs)?;
                println!(
                    "  reduced from {} to {} statements and nodes: {}",
                    reduce::size(&p),
                    reduce::size(&reduced),
                    case.display()
                );
            }
        }
        if last_report.elapsed().as_secs() >= 30 {
            last_report = Instant::now();
            eprintln!(
                "{ran} programs, {found} differences, {:.1} programs/s",
                ran as f64 / started.elapsed().as_secs_f64()
            );
        }
    }
    let secs = started.elapsed().as_secs_f64();
    println!(
        "fuzz diff seed {} shard {shard}: {ran} programs run, {found} differences, {invalid} \
         invalid programs, {:.1} programs/s ({secs:.1} s) against {}",
        args.seed,
        ran as f64 / secs.max(1e-9),
        lavapipe.describe()
    );
    Ok(if found > 0 || invalid > 0 {
        ExitCode::from(1)
    } else {
        ExitCode::SUCCESS
    })
}

fn summary(v: &Verdict) -> String {
    match v {
        Verdict::Same => "same".into(),
        Verdict::Differs(l) => format!(
            "{} differing value(s); first: {}",
            l.len(),
            l.first().map_or("", String::as_str)
        ),
        Verdict::Invalid(e) => format!("invalid: {e}"),
        Verdict::WgsimFailed(e) => format!("wgsim failed: {}", e.lines().next().unwrap_or("")),
        Verdict::LavapipeFailed(e) => {
            format!("lavapipe failed: {}", e.lines().next().unwrap_or(""))
        }
    }
}
