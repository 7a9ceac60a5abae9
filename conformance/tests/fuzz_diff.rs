//! `wgsim fuzz diff` (`wgsim_conformance::fuzz`): the generator is
//! deterministic and makes valid programs that wgsim compiles, shards
//! split the indices exactly, the reducer shrinks a planted difference,
//! and a short run against lavapipe finds no difference.
//!
//! Without lavapipe the end-to-end test prints `SKIPPED` and passes,
//! unless `WGSIM_REQUIRE_LAVAPIPE=1` makes it fail.

use wgsim_args::conform::Shard;
use wgsim_conformance::fuzz::generate::{generate, Program};
use wgsim_conformance::fuzz::{check, reduce, run_wgsim, validate, Verdict};
use wgsim_conformance::lavapipe_or_skip;

#[test]
fn the_generator_is_deterministic() {
    for index in [0, 1, 17, 123] {
        let a = generate(5, index);
        let b = generate(5, index);
        assert_eq!(a, b);
        assert_eq!(a.wgsl(), b.wgsl());
    }
    // Different indices and seeds give different programs.
    assert_ne!(generate(5, 0).wgsl(), generate(5, 1).wgsl());
    assert_ne!(generate(5, 0).wgsl(), generate(6, 0).wgsl());
}

#[test]
fn generated_programs_validate_and_compile() {
    let mut features = [0usize; 8];
    for index in 0..200 {
        let p = generate(1, index);
        let wgsl = p.wgsl();
        let module = validate(&wgsl).unwrap_or_else(|e| panic!("program {index}: {e}\n{wgsl}"));
        wgsim_compiler::compile(&module, None, &wgsim_compiler::CompileOptions::default())
            .unwrap_or_else(|e| panic!("program {index}: wgsim cannot compile it: {e}\n{wgsl}"));
        for (i, what) in [
            "switch ",
            "loop {",
            "for (",
            "workgroupBarrier();\n    let",
            "atomic",
            "fn h0(",
            "mat",
            "let x =",
        ]
        .iter()
        .enumerate()
        {
            features[i] += wgsl.contains(what) as usize;
        }
    }
    // Every kind of construct shows up in a good share of the programs.
    for (i, n) in features.iter().enumerate() {
        assert!(*n >= 20, "construct {i} only in {n} of 200 programs");
    }
}

#[test]
fn generated_programs_run_on_wgsim() {
    for index in 0..40 {
        let p = generate(2, index);
        let out = run_wgsim(&p, &p.wgsl()).unwrap_or_else(|v| panic!("program {index}: {v:?}"));
        assert_eq!(out[0].len(), p.out_words() * 4);
    }
}

#[test]
fn shards_split_the_indices_exactly() {
    for count in 1..=5 {
        let mut seen = vec![0usize; 50];
        for index in 1..=count {
            let s = Shard { index, count };
            for (k, n) in seen.iter_mut().enumerate() {
                *n += s.selects(k) as usize;
            }
        }
        assert!(seen.iter().all(|&n| n == 1), "{count} shards: {seen:?}");
    }
}

/// The first program of seed 1 that contains `needle`.
fn program_with(needle: &str) -> Program {
    (0..500)
        .map(|i| generate(1, i))
        .find(|p| p.wgsl().contains(needle) && reduce::size(p) > 40)
        .expect("a program with the operator")
}

#[test]
fn the_reducer_shrinks_a_planted_difference() {
    // A fake comparison: "differs" when the (valid) program still has
    // a countOneBits call in it.
    let needle = "countOneBits(";
    let p = program_with(needle);
    let mut interesting = |c: &Program| validate(&c.wgsl()).is_ok() && c.wgsl().contains(needle);
    assert!(interesting(&p));
    let r = reduce::reduce(&p, 2000, &mut interesting);
    assert!(interesting(&r), "the reduced program lost the difference");
    let (before, after) = (reduce::size(&p), reduce::size(&r));
    assert!(
        after <= 10 && after * 10 < before,
        "reduced from {before} only to {after}:\n{}",
        r.wgsl()
    );
}

#[test]
fn twenty_programs_agree_with_lavapipe() {
    let Some(lavapipe) = lavapipe_or_skip() else {
        return;
    };
    let mut findings = Vec::new();
    for index in 0..20 {
        let p = generate(3, index);
        let (v, _) = check(lavapipe, &p);
        assert!(!matches!(v, Verdict::Invalid(_)), "program {index}: {v:?}");
        if v != Verdict::Same {
            findings.push(format!("program {index}: {v:?}"));
        }
    }
    assert!(findings.is_empty(), "{}", findings.join("\n"));
}
