//! Compute conformance: every compute shader of the repository runs on
//! wgsim's VM and on wgpu/Vulkan/lavapipe, and every buffer is compared.
//!
//! Cases: every `tests/wgsl/*.wgsl` file test (but the `//! error` ones),
//! the kernels of `shaders/compute/`, integer operators and conversions
//! over edge values, and a sweep of float builtins over edge values and
//! dense ranges (storage scalars and uniform vec4s), where both sides are
//! also checked against WGSL's bound around the exact value.
//!
//! Integer buffers must be bit-exact. Float buffers must agree within the
//! tolerance of [`TOLERANCES`] (0 ULP where no entry applies), each entry
//! justified by WGSL's accuracy rules (`../shared/wgsl-accuracy.md`).
//! Every difference is listed, with its exact count, in [`KNOWN`] (beyond
//! tolerance), [`WITHIN_TOLERANCE`] and [`SWEEP_DIFFERING`] (within it, not
//! bit-identical) or [`KNOWN_BOUNDS`] (a side out of WGSL's bound), and in
//! `KNOWN_DIFFERENCES.md`; the counts are asserted as they are today, so
//! the test fails when a difference appears, changes or disappears.
//!
//! Without lavapipe the tests print `SKIPPED` and pass, unless
//! `WGSIM_REQUIRE_LAVAPIPE=1` (set by `.ci/run`) makes them fail.

use std::collections::HashMap;
use std::io::Write;
use std::ops::Range;
use std::path::{Path, PathBuf};
use wgsim_compiler::{compile, CompileOptions, ShaderModule};
use wgsim_conformance::{compare_buffers, BufferKind, BufferSpec, ElemKind, Lavapipe};
use wgsim_runtime::compute::{dispatch, Buffer, ComputeOptions};
use wgsim_runtime::filetest;
use wgsim_vm::bytecode::MemoryKind;

/// A float tolerance for elements `elems` of buffer `binding` of `case`
/// (the file name), in ULP, and why WGSL allows it.
struct Tolerance {
    case: &'static str,
    binding: (u32, u32),
    elems: Range<usize>,
    max_ulp: u64,
    why: &'static str,
}

const ALL: Range<usize> = 0..usize::MAX;

const fn t(case: &'static str, elems: Range<usize>, max_ulp: u64, why: &'static str) -> Tolerance {
    Tolerance {
        case,
        binding: (0, 1),
        elems,
        max_ulp,
        why,
    }
}

const B: &str = "builtins_more.wgsl";

const TOLERANCES: &[Tolerance] = &[
    // builtins_more.wgsl's `f` buffer, one builtin per element (inputs
    // a = 0.37, b = 1.7, c = -0.8).
    t(B, 0..2, 4200, "acos/asin: worse of 6.77e-5 abs or inherited from atan2(..) (4096 ULP) of sqrt (a few ULP)"),
    t(B, 2..4, 4096, "atan, atan2: 4096 ULP"),
    t(B, 4..9, 16, "acosh/asinh/atanh/sinh/cosh: inherited from their log/exp formulas (log 3 ULP outside [0.5, 2]; exp(1.7) 6.4 ULP, about 13 ULP of sinh/cosh(1.7))"),
    t(B, 9..10, 168, "tanh: abs error 1e-5, 168 ULP at |result| 0.66"),
    t(B, 10..11, 16384, "tan: inherited from sin(x) / cos(x), 2^-11 abs error each: over 20000 ULP at 0.39 (16384 is tighter)"),
    t(B, 11..12, 6, "exp(1.7): 3 + 2|x| = 6.4 ULP"),
    t(B, 12..13, 4, "exp2(-0.8): 3 + 2|x| = 4.6 ULP"),
    t(B, 13..15, 8, "log/log2 in [0.5, 2]: abs 2^-21, 8 ULP for results in [0.5, 1)"),
    t(B, 15..17, 1, "degrees/radians: inherited from x * constant, the constant rounded to f32"),
    t(B, 18..22, 3, "unpack4x8unorm / unpack2x16snorm / unpack2x16unorm: 3 ULP"),
    t(B, 23..24, 3, "unpack4x8unorm: 3 ULP"),
    Tolerance {
        case: "saxpy.wgsl",
        binding: (0, 1),
        elems: ALL,
        max_ulp: 1,
        why: "a * x + y: an implementation may fuse into an FMA (one rounding instead of two)",
    },
];

/// How a buffer is compared when its elements are not floats.
#[derive(Clone, Copy)]
enum Elems {
    Plain(ElemKind),
    /// Packed RGBA8 unorm, each channel within `max_diff` of the reference.
    Unorm8x4 {
        max_diff: u8,
    },
}

/// A known difference: buffer `binding` of `case` differs in exactly
/// `mismatches` elements (beyond the tolerance). `KNOWN_DIFFERENCES.md`
/// carries the same list with the full reasons.
struct Known {
    case: &'static str,
    binding: (u32, u32),
    mismatches: usize,
    why: &'static str,
}

const KNOWN: &[Known] = &[];

/// Buffers whose elements are within tolerance but not all bit-identical:
/// exactly `differing` elements differ (also in `KNOWN_DIFFERENCES.md`).
struct WithinTolerance {
    case: &'static str,
    binding: (u32, u32),
    differing: usize,
}

const WITHIN_TOLERANCE: &[WithinTolerance] = &[WithinTolerance {
    case: "builtins_more.wgsl",
    binding: (0, 1),
    differing: 10,
}];

/// Float builtins of the sweep whose results are within WGSL's bound on
/// both sides but not all bit-identical: `(builtin, differing inputs)`, the
/// same for the storage-scalar and uniform-vec4 variants (also in
/// `KNOWN_DIFFERENCES.md`).
const SWEEP_DIFFERING: &[(&str, usize)] = &[
    ("sin", 55),
    ("cos", 82),
    ("exp", 422),
    ("exp2", 393),
    ("log", 173),
    ("log2", 85),
    ("atan", 676),
];

fn lavapipe() -> Option<&'static Lavapipe> {
    match Lavapipe::get() {
        Ok(l) => Some(l),
        Err(e) => {
            if std::env::var("WGSIM_REQUIRE_LAVAPIPE").is_ok_and(|v| v == "1") {
                panic!("WGSIM_REQUIRE_LAVAPIPE=1 but there is no lavapipe adapter: {e}");
            }
            // Written to the real stderr, not through `eprintln!`, which the
            // test harness captures (and hides) for passing tests; once.
            static SAID: std::sync::Once = std::sync::Once::new();
            SAID.call_once(|| {
                let bar = "=".repeat(70);
                let _ = writeln!(
                    std::io::stderr(),
                    "\n{bar}\nSKIPPED: no lavapipe adapter ({e})\n\
                     The wgsim-conformance tests did not run. Install \
                     `mesa-vulkan-drivers libvulkan1`,\nor set \
                     WGSIM_REQUIRE_LAVAPIPE=1 to make this a failure.\n{bar}"
                );
            });
            None
        }
    }
}

/// One case: a shader, its entry point, overrides, buffers and dispatch,
/// and how each buffer's elements compare.
struct Case {
    name: String,
    source: String,
    entry: Option<String>,
    overrides: Vec<(String, f64)>,
    buffers: Vec<(u32, u32, Vec<u8>, bool)>, // (group, binding, data, uniform)
    elems: HashMap<(u32, u32), Elems>,
    dispatch: [u32; 3],
    /// Uses subgroups: wgsim runs with warps of lavapipe's subgroup size.
    subgroups: bool,
}

/// A `tests/wgsl` file test as a case, through the runtime's directive
/// parser (the one wgsim's own suite uses); `None` for `//! error` files,
/// which test wgsim's own error paths. Buffers with an `expect` line compare
/// as its element type, the others as u32 (bit-exact).
fn file_case(path: &Path) -> Option<Case> {
    let source = std::fs::read_to_string(path).unwrap();
    let name = path.file_name().unwrap().to_string_lossy().into_owned();
    let t = filetest::parse(&name, &source).unwrap_or_else(|e| panic!("{e}"));
    if t.error.is_some() {
        return None;
    }
    let elems = t
        .expects
        .iter()
        .map(|e| {
            let kind = match e.kind {
                filetest::ElemKind::U32 => ElemKind::U32,
                filetest::ElemKind::I32 => ElemKind::I32,
                filetest::ElemKind::F32 => ElemKind::F32 { max_ulp: 0 },
                // Both halves of each word, bit for bit.
                filetest::ElemKind::F16 => ElemKind::U32,
            };
            ((e.group, e.binding), Elems::Plain(kind))
        })
        .collect();
    Some(Case {
        name,
        source,
        entry: t.entry,
        overrides: t.overrides,
        buffers: t
            .buffers
            .into_iter()
            .map(|b| {
                let uniform = t.uniforms.contains(&(b.group, b.binding));
                (b.group, b.binding, b.data, uniform)
            })
            .collect(),
        elems,
        dispatch: t.dispatch,
        subgroups: t.subgroup_size.is_some(),
    })
}

fn kernel(name: &str) -> String {
    std::fs::read_to_string(root().join("shaders/compute").join(name)).unwrap()
}

fn root() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR"))
        .parent()
        .unwrap()
        .into()
}

/// Deterministic pseudo-random words (xorshift32).
fn noise(n: usize, mut seed: u32) -> Vec<u32> {
    (0..n)
        .map(|_| {
            seed ^= seed << 13;
            seed ^= seed >> 17;
            seed ^= seed << 5;
            seed
        })
        .collect()
}

fn bytes(words: &[u32]) -> Vec<u8> {
    words.iter().flat_map(|w| w.to_le_bytes()).collect()
}

fn float_bytes(values: &[f32]) -> Vec<u8> {
    values.iter().flat_map(|w| w.to_le_bytes()).collect()
}

fn kernel_cases() -> Vec<Case> {
    let case = |name: &str, buffers, elems: &[((u32, u32), Elems)], dispatch| Case {
        name: name.to_string(),
        source: kernel(name),
        entry: None,
        overrides: Vec::new(),
        buffers,
        elems: elems.iter().copied().collect(),
        dispatch,
        subgroups: false,
    };
    let f32_0 = Elems::Plain(ElemKind::F32 { max_ulp: 0 });
    // saxpy: x in [-8, 8), y in [-4, 4), a = 2.5.
    let xs: Vec<f32> = noise(1024, 7)
        .iter()
        .map(|w| (*w as f32 / u32::MAX as f32) * 16.0 - 8.0)
        .collect();
    let ys: Vec<f32> = noise(1024, 11)
        .iter()
        .map(|w| (*w as f32 / u32::MAX as f32) * 8.0 - 4.0)
        .collect();
    let mut a = float_bytes(&[2.5]);
    a.resize(16, 0);
    vec![
        case(
            "blinn_phong.wgsl",
            vec![(0, 0, vec![0; 1024 * 64 * 4], false)],
            &[((0, 0), Elems::Unorm8x4 { max_diff: 1 })],
            [8, 8, 1],
        ),
        case(
            "mandelbrot.wgsl",
            vec![(0, 0, vec![0; 256 * 64 * 4], false)],
            &[],
            [8, 8, 1],
        ),
        case(
            "prefix_sum.wgsl",
            vec![
                (
                    0,
                    0,
                    bytes(&noise(4000, 3).iter().map(|w| w % 1000).collect::<Vec<_>>()),
                    false,
                ),
                (0, 1, vec![0; 4000 * 4], false),
                (0, 2, vec![0; 16 * 4], false),
            ],
            &[],
            [16, 1, 1],
        ),
        case(
            "histogram.wgsl",
            vec![
                (0, 0, bytes(&noise(16384, 5)), false),
                (0, 1, vec![0; 1024], false),
            ],
            &[],
            [8, 1, 1],
        ),
        case(
            "saxpy.wgsl",
            vec![
                (0, 0, float_bytes(&xs), false),
                (0, 1, float_bytes(&ys), false),
                (0, 2, a, true),
            ],
            &[((0, 0), f32_0), ((0, 1), f32_0)],
            [4, 1, 1],
        ),
    ]
}

/// `(specs, wgsim's buffers, lavapipe's buffers)`.
type BothSides = (Vec<BufferSpec>, Vec<Vec<u8>>, Vec<Vec<u8>>);

/// The outputs of a case on both sides.
fn run_both(l: &Lavapipe, case: &Case) -> Result<BothSides, String> {
    let module = ShaderModule::parse(&case.name, &case.source).map_err(|d| d.to_string())?;
    let options = CompileOptions {
        overrides: case.overrides.iter().cloned().collect(),
        ..CompileOptions::default()
    };
    let program = compile(&module, case.entry.as_deref(), &options).map_err(|d| d.to_string())?;
    let specs: Vec<BufferSpec> = case
        .buffers
        .iter()
        .map(|(g, b, data, uniform)| {
            let declared = program
                .memories
                .iter()
                .find(|m| m.binding == Some((*g, *b)))
                .map(|m| m.kind);
            let kind = match declared {
                Some(MemoryKind::Uniform) => BufferKind::Uniform,
                Some(MemoryKind::Storage { read_only: true }) => BufferKind::ReadOnly,
                _ if *uniform => BufferKind::Uniform,
                _ => BufferKind::Storage,
            };
            (*g, *b, data.clone(), kind)
        })
        .collect();
    let mut buffers: Vec<Buffer> = case
        .buffers
        .iter()
        .map(|(g, b, data, _)| Buffer {
            group: *g,
            binding: *b,
            data: data.clone(),
        })
        .collect();
    let mut options = ComputeOptions::default();
    if case.subgroups {
        let size = l
            .subgroup_size()
            .ok_or("lavapipe has no subgroups of one size to compare with")?;
        options.warp_size = size as usize;
    }
    dispatch(&program, &mut buffers, case.dispatch, &options).map_err(|e| format!("wgsim: {e}"))?;
    let ours = buffers.into_iter().map(|b| b.data).collect();
    let overrides: Vec<(&str, f64)> = case
        .overrides
        .iter()
        .map(|(k, v)| (k.as_str(), *v))
        .collect();
    let reference = l
        .run_compute_with(
            &case.source,
            &program.entry,
            &overrides,
            &specs,
            case.dispatch,
        )
        .map_err(|e| format!("lavapipe: {e}"))?;
    Ok((specs, ours, reference))
}

/// Compare one buffer; returns the number of mismatches and a description.
fn compare(case: &Case, gb: (u32, u32), ours: &[u8], theirs: &[u8]) -> (usize, String) {
    let elems = case
        .elems
        .get(&gb)
        .copied()
        .unwrap_or(Elems::Plain(ElemKind::U32));
    let at = format!("{} @group({}) @binding({})", case.name, gb.0, gb.1);
    match elems {
        Elems::Plain(ElemKind::F32 { .. }) => {
            // Per element: the tolerance of the first entry covering it.
            let n = ours.len().min(theirs.len()) / 4;
            let mut mismatches = 0;
            let mut listed = Vec::new();
            let mut max_ulp = 0;
            for i in 0..n {
                let tol = TOLERANCES
                    .iter()
                    .find(|t| t.case == case.name && t.binding == gb && t.elems.contains(&i))
                    .map_or(0, |t| t.max_ulp);
                let c = compare_buffers(
                    &ours[i * 4..i * 4 + 4],
                    &theirs[i * 4..i * 4 + 4],
                    ElemKind::F32 { max_ulp: tol },
                );
                max_ulp = max_ulp.max(c.max_ulp);
                if !c.is_match() {
                    mismatches += 1;
                    let (_, a, b) = c.first_mismatch.unwrap();
                    if listed.len() < 32 {
                        listed.push(format!(
                            "\n    {at} element {i}: wgsim {a}, lavapipe {b}, {} ULP apart (tolerance {tol} ULP)",
                            c.max_ulp
                        ));
                    }
                }
            }
            let mut text = format!("{at}: f32, {n} elements, max {max_ulp} ULP apart");
            if mismatches > 0 {
                text += &format!(", {mismatches} beyond tolerance:{}", listed.concat());
            }
            (mismatches, text)
        }
        Elems::Plain(kind) => {
            let c = compare_buffers(ours, theirs, kind);
            let mut text = format!("{at}: {kind:?}, {} elements", c.elements);
            if let Some((i, a, b)) = &c.first_mismatch {
                text += &format!(
                    ", {} differ, first at element {i}: wgsim {a}, lavapipe {b}",
                    c.mismatches
                );
            } else {
                text += ", bit-exact";
            }
            (c.mismatches, text)
        }
        Elems::Unorm8x4 { max_diff } => {
            let mut mismatches = 0;
            let mut worst = 0u8;
            let mut exact = true;
            let mut first = None;
            for (i, (a, b)) in ours.chunks(4).zip(theirs.chunks(4)).enumerate() {
                let d = a
                    .iter()
                    .zip(b)
                    .map(|(x, y)| x.abs_diff(*y))
                    .max()
                    .unwrap_or(0);
                exact &= d == 0;
                worst = worst.max(d);
                if d > max_diff {
                    mismatches += 1;
                    if first.is_none() {
                        first = Some(format!("element {i}: wgsim {a:?}, lavapipe {b:?}"));
                    }
                }
            }
            let mut text = format!(
                "{at}: rgba8unorm, max channel difference {worst} (tolerance {max_diff}){}",
                if exact { ", bit-exact" } else { "" }
            );
            if let Some(f) = first {
                text += &format!(", {mismatches} beyond tolerance, first at {f}");
            }
            (mismatches, text)
        }
    }
}

/// Run the cases; panic with every failure listed.
fn check(cases: &[Case]) {
    let Some(l) = lavapipe() else { return };
    eprintln!("reference: {}", l.describe());
    let mut failures = Vec::new();
    for case in cases {
        let (specs, ours, theirs) = match run_both(l, case) {
            Ok(r) => r,
            Err(e) => {
                failures.push(format!("{}: {e}", case.name));
                continue;
            }
        };
        let wrote = specs
            .iter()
            .zip(&theirs)
            .any(|(s, out)| s.3 == BufferKind::Storage && out != &s.2);
        if !wrote {
            failures.push(format!(
                "{}: lavapipe left every buffer as it was",
                case.name
            ));
        }
        for (i, spec) in specs.iter().enumerate() {
            if spec.3 == BufferKind::Uniform {
                continue;
            }
            let gb = (spec.0, spec.1);
            let (mismatches, text) = compare(case, gb, &ours[i], &theirs[i]);
            eprintln!("{text}");
            let differing = ours[i]
                .chunks(4)
                .zip(theirs[i].chunks(4))
                .filter(|(a, b)| a != b)
                .count();
            let listed = WITHIN_TOLERANCE
                .iter()
                .find(|w| w.case == case.name && w.binding == gb)
                .map_or(0, |w| w.differing);
            if differing != listed {
                failures.push(format!(
                    "{text}\n  {differing} elements are not bit-identical; KNOWN_DIFFERENCES.md \
                     (WITHIN_TOLERANCE) lists {listed}: update the list"
                ));
            }
            let known = KNOWN
                .iter()
                .find(|k| k.case == case.name && k.binding == gb);
            match known {
                Some(k) if k.mismatches != mismatches => failures.push(format!(
                    "{text}\n  KNOWN_DIFFERENCES.md lists {} mismatches here ({}); \
                     update the list",
                    k.mismatches, k.why
                )),
                Some(_) => {}
                None if mismatches > 0 => failures.push(text),
                None => {}
            }
        }
    }
    assert!(failures.is_empty(), "{}", failures.join("\n"));
}

#[test]
fn wgsl_file_tests_match_lavapipe() {
    let dir = root().join("tests/wgsl");
    let mut files: Vec<_> = std::fs::read_dir(&dir)
        .unwrap()
        .map(|e| e.unwrap().path())
        .filter(|p| p.extension().is_some_and(|e| e == "wgsl"))
        .collect();
    files.sort();
    let cases: Vec<Case> = files.iter().filter_map(|p| file_case(p)).collect();
    assert!(!cases.is_empty(), "no file tests in {}", dir.display());
    check(&cases);
}

#[test]
fn compute_kernels_match_lavapipe() {
    check(&kernel_cases());
}

#[test]
fn tolerances_and_known_differences_name_real_cases() {
    let mut names: Vec<String> = kernel_cases().into_iter().map(|c| c.name).collect();
    for e in std::fs::read_dir(root().join("tests/wgsl")).unwrap() {
        names.push(e.unwrap().file_name().to_string_lossy().into_owned());
    }
    let doc =
        std::fs::read_to_string(Path::new(env!("CARGO_MANIFEST_DIR")).join("KNOWN_DIFFERENCES.md"))
            .unwrap();
    for t in TOLERANCES {
        assert!(
            names.iter().any(|n| n == t.case),
            "tolerance for unknown case {}",
            t.case
        );
        assert!(!t.why.is_empty());
    }
    for w in WITHIN_TOLERANCE {
        let key = format!(
            "{} @group({}) @binding({})",
            w.case, w.binding.0, w.binding.1
        );
        assert!(doc.contains(&key), "KNOWN_DIFFERENCES.md lacks `{key}`");
    }
    for (builtin, _) in SWEEP_DIFFERING {
        let key = format!("| `{builtin}` |");
        assert!(
            doc.contains(&key),
            "KNOWN_DIFFERENCES.md lacks the sweep row `{key}`"
        );
    }
    for k in KNOWN {
        assert!(
            names.iter().any(|n| n == k.case),
            "known difference for unknown case {}",
            k.case
        );
        let key = format!(
            "{} @group({}) @binding({})",
            k.case, k.binding.0, k.binding.1
        );
        assert!(doc.contains(&key), "KNOWN_DIFFERENCES.md lacks `{key}`");
    }
}

// ---------------------------------------------------------------------------
// Float builtins in the way the WebGPU CTS tests them: each builtin over
// edge values and dense ranges, inputs from a storage buffer, every result
// of BOTH sides checked against WGSL's accuracy bound around the exact
// value (computed in f64), and the two sides compared with each other.

/// WGSL's accuracy bound for one builtin result.
#[derive(Clone, Copy)]
enum Bound {
    /// Accuracy undefined here (outside the stated range, or an Inf/NaN
    /// input or result: WGSL's finite math assumption): anything passes.
    Any,
    /// Correctly rounded: the exact value, or a neighbour when it is not
    /// representable.
    Exact,
    /// Within N ULP of the exact value.
    Ulp(f64),
    /// Within an absolute error.
    Abs(f64),
}

/// `(name, WGSL expression of x, exact value, bound)`.
type Builtin = (&'static str, &'static str, fn(f64) -> f64, fn(f64) -> Bound);

fn finite(x: f64, then: Bound) -> Bound {
    if x.is_finite() {
        then
    } else {
        Bound::Any
    }
}

const BUILTINS: &[Builtin] = &[
    ("abs", "abs(x)", f64::abs, |x| finite(x, Bound::Exact)),
    ("floor", "floor(x)", f64::floor, |x| finite(x, Bound::Exact)),
    ("ceil", "ceil(x)", f64::ceil, |x| finite(x, Bound::Exact)),
    ("trunc", "trunc(x)", f64::trunc, |x| finite(x, Bound::Exact)),
    ("round", "round(x)", f64::round_ties_even, |x| {
        finite(x, Bound::Exact)
    }),
    (
        "sign",
        "sign(x)",
        |x| if x == 0.0 { 0.0 } else { x.signum() },
        |x| finite(x, Bound::Exact),
    ),
    // Inherited from x - floor(x): one correctly rounded subtraction.
    (
        "fract",
        "fract(x)",
        |x| x - x.floor(),
        |x| finite(x, Bound::Ulp(1.0)),
    ),
    ("sin", "sin(x)", f64::sin, |x| {
        if x.abs() <= std::f64::consts::PI {
            Bound::Abs(2f64.powi(-11))
        } else {
            Bound::Any
        }
    }),
    ("cos", "cos(x)", f64::cos, |x| {
        if x.abs() <= std::f64::consts::PI {
            Bound::Abs(2f64.powi(-11))
        } else {
            Bound::Any
        }
    }),
    ("exp", "exp(x)", f64::exp, |x| {
        if x.is_finite() && x.exp() <= f32::MAX as f64 {
            Bound::Ulp(3.0 + 2.0 * x.abs())
        } else {
            Bound::Any
        }
    }),
    ("exp2", "exp2(x)", f64::exp2, |x| {
        if x.is_finite() && x.exp2() <= f32::MAX as f64 {
            Bound::Ulp(3.0 + 2.0 * x.abs())
        } else {
            Bound::Any
        }
    }),
    ("log", "log(x)", f64::ln, log_bound),
    ("log2", "log2(x)", f64::log2, log_bound),
    (
        "inverseSqrt",
        "inverseSqrt(x)",
        |x| 1.0 / x.sqrt(),
        |x| {
            if x.is_finite() && x >= f32::MIN_POSITIVE as f64 {
                Bound::Ulp(2.0)
            } else {
                Bound::Any
            }
        },
    ),
    // Inherited from 1.0 / inverseSqrt(x): 2 ULP, then a 2.5 ULP division.
    ("sqrt", "sqrt(x)", f64::sqrt, |x| {
        if x.is_finite() && x >= f32::MIN_POSITIVE as f64 {
            Bound::Ulp(5.0)
        } else {
            Bound::Any
        }
    }),
    ("atan", "atan(x)", f64::atan, |x| {
        finite(x, Bound::Ulp(4096.0))
    }),
];

fn log_bound(x: f64) -> Bound {
    if !x.is_finite() || x < f32::MIN_POSITIVE as f64 {
        Bound::Any
    } else if (0.5..=2.0).contains(&x) {
        Bound::Abs(2f64.powi(-21))
    } else {
        Bound::Ulp(3.0)
    }
}

/// The f32 ULP at `v` (spec definition: the gap between the f32 values
/// around it; 2^-149 in the subnormal range).
fn ulp_at(v: f64) -> f64 {
    let a = v.abs();
    if a < f32::MIN_POSITIVE as f64 {
        return 2f64.powi(-149);
    }
    let e = a.log2().floor() as i32;
    // log2 can be off by one at powers of two; fix it up.
    let e = if 2f64.powi(e) > a {
        e - 1
    } else if 2f64.powi(e + 1) <= a {
        e + 1
    } else {
        e
    };
    2f64.powi(e.min(127) - 23)
}

/// Whether `got` is allowed for `bound` around `exact` (input `x`).
/// Subnormal inputs may be flushed to zero, and so may subnormal results.
fn allowed(b: &Builtin, x: f32, got: f32) -> bool {
    let mut xs = vec![x as f64];
    if x != 0.0 && x.is_subnormal() {
        xs.push(0.0);
    }
    xs.iter().any(|&x| {
        let exact = (b.2)(x);
        let g = got as f64;
        let within = match (b.3)(x) {
            Bound::Any => return true,
            _ if !exact.is_finite() || exact.abs() > f32::MAX as f64 => return true,
            Bound::Exact => {
                let r = exact as f32;
                r as f64 == exact && got == r
                    || r as f64 != exact && (g - exact).abs() <= ulp_at(exact)
            }
            Bound::Ulp(n) => (g - exact).abs() <= n * ulp_at(exact),
            Bound::Abs(e) => (g - exact).abs() <= e,
        };
        within || got == 0.0 && (exact.abs() < f32::MIN_POSITIVE as f64)
    })
}

fn builtin_inputs() -> Vec<f32> {
    let mut v = vec![
        0.0,
        -0.0,
        f32::from_bits(1),
        -f32::from_bits(1),
        f32::from_bits(0x007f_ffff),
        f32::MIN_POSITIVE,
        -f32::MIN_POSITIVE,
        f32::MAX,
        f32::MIN,
        f32::INFINITY,
        f32::NEG_INFINITY,
        f32::NAN,
        1.0,
        -1.0,
        0.5,
        -0.5,
        1.5,
        -1.5,
        2.5,
        -2.5,
        2.0,
        std::f32::consts::PI,
        -std::f32::consts::PI,
        std::f32::consts::FRAC_PI_2,
        88.0,
        -87.0,
        127.5,
        -126.5,
        8388607.5,
        16777216.0,
    ];
    // Dense over [-pi, pi] (sin, cos), over [0.25, 4] (log near 1).
    let pi = std::f32::consts::PI;
    v.extend((0..=256).map(|i| -pi + 2.0 * pi * i as f32 / 256.0));
    v.extend((0..=128).map(|i| 0.25 + 3.75 * i as f32 / 128.0));
    // Sparse over every finite magnitude, both signs.
    for i in 0..256u32 {
        let bits = i * (0x7f80_0000 / 256) + 12345;
        v.push(f32::from_bits(bits));
        v.push(-f32::from_bits(bits));
    }
    v
}

/// The builtin sweep's shader: `x` read as a scalar from a storage buffer,
/// or (`uniform_vec4`) as a vec4 of four consecutive inputs from a uniform
/// buffer of `n` floats; result `k` of input `i` lands at `out[k * n + i]`.
fn builtin_shader(uniform_vec4: bool, n: usize) -> String {
    let (decl, ty, count) = if uniform_vec4 {
        (
            format!("var<uniform> xs: array<vec4<f32>, {}>", n / 4),
            "vec4<f32>",
            format!("{}u", n / 4),
        )
    } else {
        (
            "var<storage, read> xs: array<f32>".to_string(),
            "f32",
            "arrayLength(&xs)".to_string(),
        )
    };
    let mut s = format!(
        "@group(0) @binding(0) {decl};\n\
         @group(0) @binding(1) var<storage, read_write> out: array<{ty}>;\n\n\
         @compute @workgroup_size(64)\n\
         fn main(@builtin(global_invocation_id) id: vec3<u32>) {{\n    \
         let n = {count};\n    let i = id.x;\n    \
         if (i >= n) {{ return; }}\n    let x = xs[i];\n",
    );
    for (k, b) in BUILTINS.iter().enumerate() {
        s += &format!("    out[{k}u * n + i] = {};\n", b.1);
    }
    s += "}\n";
    s
}

/// A builtin where one side is out of WGSL's bound on exactly `count`
/// inputs (`side`: "wgsim" or "lavapipe"); listed in KNOWN_DIFFERENCES.md
/// under "float builtin `NAME`: SIDE".
struct KnownBound {
    builtin: &'static str,
    side: &'static str,
    count: usize,
}

const KNOWN_BOUNDS: &[KnownBound] = &[];

#[test]
fn float_builtins_within_wgsl_bounds() {
    let Some(l) = lavapipe() else { return };
    let mut inputs = builtin_inputs();
    // A whole number of vec4s for the uniform variant.
    while !inputs.len().is_multiple_of(4) {
        inputs.push(1.0);
    }
    let mut failures = Vec::new();
    for (variant, uniform_vec4) in [("storage f32", false), ("uniform vec4<f32>", true)] {
        failures.extend(builtin_sweep(l, &inputs, variant, uniform_vec4));
    }
    assert!(failures.is_empty(), "{}", failures.join("\n"));
}

fn builtin_sweep(l: &Lavapipe, inputs: &[f32], variant: &str, uniform_vec4: bool) -> Vec<String> {
    let n = inputs.len();
    let name = format!("float_builtins ({variant})");
    let case = Case {
        name: name.clone(),
        source: builtin_shader(uniform_vec4, n),
        entry: None,
        overrides: Vec::new(),
        buffers: vec![
            (0, 0, float_bytes(inputs), uniform_vec4),
            (0, 1, vec![0; n * BUILTINS.len() * 4], false),
        ],
        elems: HashMap::new(),
        dispatch: [n.div_ceil(64) as u32, 1, 1],
        subgroups: false,
    };
    let (_, ours, theirs) = run_both(l, &case).unwrap_or_else(|e| panic!("{name}: {e}"));
    let word = |b: &[u8], i: usize| f32::from_le_bytes(b[i * 4..i * 4 + 4].try_into().unwrap());
    let mut failures = Vec::new();
    for (k, b) in BUILTINS.iter().enumerate() {
        let (mut exact, mut defined, mut max_ulp, mut max_ulp_normal) = (0, 0, 0, 0);
        let mut flushed = [0usize; 2];
        let mut out_of_bound = [(0usize, Vec::new()), (0usize, Vec::new())];
        for (i, &x) in inputs.iter().enumerate() {
            let ws = word(&ours[1], k * n + i);
            let lp = word(&theirs[1], k * n + i);
            if matches!((b.3)(x as f64), Bound::Any) {
                continue;
            }
            defined += 1;
            let d = wgsim_conformance::ulp_distance(ws, lp);
            exact += usize::from(d == 0);
            if d != u64::MAX {
                max_ulp = max_ulp.max(d);
                if ws.is_normal() && lp.is_normal() {
                    max_ulp_normal = max_ulp_normal.max(d);
                }
                if ws == 0.0 && lp.is_subnormal() {
                    flushed[0] += 1;
                }
                if lp == 0.0 && ws.is_subnormal() {
                    flushed[1] += 1;
                }
            }
            for (side, got) in [(0, ws), (1, lp)] {
                if !allowed(b, x, got) {
                    out_of_bound[side].0 += 1;
                    if out_of_bound[side].1.len() < 8 {
                        out_of_bound[side].1.push(format!(
                            "\n    {name} @group(0) @binding(1) element {}: {}({x:e}) = wgsim {ws:e}, lavapipe {lp:e}, exact {:e}",
                            k * n + i,
                            b.0,
                            (b.2)(x as f64)
                        ));
                    }
                }
            }
        }
        eprintln!(
            "{name} {}: {defined} defined inputs, {exact} bit-exact, max {max_ulp} ULP apart \
             ({max_ulp_normal} where both are normal), subnormal results flushed to 0: \
             wgsim {}, lavapipe {}; out of WGSL's bound: wgsim {}, lavapipe {}",
            b.0, flushed[0], flushed[1], out_of_bound[0].0, out_of_bound[1].0
        );
        let differing = defined - exact;
        let listed = SWEEP_DIFFERING
            .iter()
            .find(|d| d.0 == b.0)
            .map_or(0, |d| d.1);
        if differing != listed {
            failures.push(format!(
                "{name} `{}`: {differing} defined inputs give different bits on the two sides; \
                 KNOWN_DIFFERENCES.md (SWEEP_DIFFERING) lists {listed}: update the list",
                b.0
            ));
        }
        for (side, who) in [(0, "wgsim"), (1, "lavapipe")] {
            let want = KNOWN_BOUNDS
                .iter()
                .find(|kb| kb.builtin == b.0 && kb.side == who)
                .map_or(0, |kb| kb.count);
            if out_of_bound[side].0 != want {
                failures.push(format!(
                    "{name} `{}`: {who} is out of WGSL's bound on {} inputs \
                     (KNOWN_DIFFERENCES.md lists {want}):{}",
                    b.0,
                    out_of_bound[side].0,
                    out_of_bound[side].1.concat()
                ));
            }
        }
    }
    failures
}

#[test]
fn bound_checker_rejects_wrong_results() {
    let find = |name: &str| BUILTINS.iter().find(|b| b.0 == name).unwrap();
    let sin = find("sin");
    assert!(allowed(sin, 0.5, 0.5f32.sin()));
    assert!(allowed(sin, 0.5, 0.5f32.sin() + 2f32.powi(-12)));
    assert!(!allowed(sin, 0.5, 0.5f32.sin() + 2f32.powi(-10)));
    assert!(
        allowed(sin, 100.0, 7.0),
        "sin outside [-pi, pi] is unbounded"
    );
    let floor = find("floor");
    assert!(allowed(floor, -1.5, -2.0));
    assert!(!allowed(floor, -1.5, -1.0));
    let exp = find("exp");
    let e1 = 1f32.exp();
    assert!(allowed(exp, 1.0, f32::from_bits(e1.to_bits() + 5)));
    assert!(!allowed(exp, 1.0, f32::from_bits(e1.to_bits() + 6)));
    assert!(
        allowed(exp, -100.0, 0.0),
        "a subnormal result may be flushed"
    );
    let log = find("log");
    assert!(!allowed(log, 1.0, 1e-5));
    assert!(allowed(log, -1.0, 123.0), "log of a negative is unbounded");
    let atan = find("atan");
    let a = 0.37f32.atan();
    assert!(allowed(atan, 0.37, f32::from_bits(a.to_bits() + 4000)));
    assert!(!allowed(atan, 0.37, f32::from_bits(a.to_bits() + 5000)));
}

// ---------------------------------------------------------------------------
// Integer semantics and conversions over edge values: every pair of a
// set of edge i32 values through every operator (bit-exact), and float to
// integer conversions (clamping, truncation toward zero) and back.

const INT_EDGES: &[i32] = &[
    0,
    1,
    -1,
    2,
    -2,
    3,
    7,
    -7,
    31,
    32,
    33,
    65535,
    i32::MAX,
    i32::MIN,
    i32::MIN + 1,
    0x5555_5555,
];

const INT_SHADER: &str = "
@group(0) @binding(0) var<storage, read> a: array<i32>;
@group(0) @binding(1) var<storage, read> b: array<i32>;
@group(0) @binding(2) var<storage, read_write> si: array<i32>;
@group(0) @binding(3) var<storage, read_write> su: array<u32>;

@compute @workgroup_size(64)
fn main(@builtin(global_invocation_id) id: vec3<u32>) {
    let n = arrayLength(&a);
    let i = id.x;
    if (i >= n) { return; }
    let x = a[i];
    let y = b[i];
    let ux = bitcast<u32>(x);
    let uy = bitcast<u32>(y);
    si[0u * n + i] = x + y;
    si[1u * n + i] = x - y;
    si[2u * n + i] = x * y;
    si[3u * n + i] = x / y;
    si[4u * n + i] = x % y;
    si[5u * n + i] = x << uy;
    si[6u * n + i] = x >> uy;
    si[7u * n + i] = min(x, y);
    si[8u * n + i] = max(x, y);
    si[9u * n + i] = clamp(x, min(y, 5), max(y, 5));
    si[10u * n + i] = abs(x);
    si[11u * n + i] = -x;
    si[12u * n + i] = sign(x);
    si[13u * n + i] = countLeadingZeros(x) + 64 * firstLeadingBit(x);
    si[14u * n + i] = extractBits(x, uy & 31u, 5u);
    si[15u * n + i] = insertBits(x, y, ux & 31u, 7u);
    su[0u * n + i] = ux / uy;
    su[1u * n + i] = ux % uy;
    su[2u * n + i] = ux * uy;
    su[3u * n + i] = ux >> uy;
    su[4u * n + i] = ux << uy;
    su[5u * n + i] = countOneBits(ux) | (countTrailingZeros(ux) << 8u) | (firstTrailingBit(ux) << 16u);
    su[6u * n + i] = reverseBits(ux);
    su[7u * n + i] = firstLeadingBit(ux);
    su[8u * n + i] = extractBits(ux, uy & 31u, 9u);
    su[9u * n + i] = select(0u, 1u, x < y) | select(0u, 2u, ux < uy) | select(0u, 4u, x == y);
    su[10u * n + i] = dot4U8Packed(ux, uy);
    su[11u * n + i] = bitcast<u32>(dot4I8Packed(ux, uy));
}
";

const CONVERT_SHADER: &str = "
@group(0) @binding(0) var<storage, read> xs: array<f32>;
@group(0) @binding(1) var<storage, read> ks: array<i32>;
@group(0) @binding(2) var<storage, read_write> ints: array<i32>;
@group(0) @binding(3) var<storage, read_write> floats: array<f32>;

@compute @workgroup_size(64)
fn main(@builtin(global_invocation_id) id: vec3<u32>) {
    let n = arrayLength(&xs);
    let i = id.x;
    if (i >= n) { return; }
    let x = xs[i];
    let k = ks[i];
    ints[0u * n + i] = i32(x);
    ints[1u * n + i] = bitcast<i32>(u32(x));
    floats[0u * n + i] = f32(k);
    floats[1u * n + i] = f32(bitcast<u32>(k));
}
";

fn int_cases() -> Vec<Case> {
    let pairs: Vec<(i32, i32)> = INT_EDGES
        .iter()
        .flat_map(|&x| INT_EDGES.iter().map(move |&y| (x, y)))
        .collect();
    let n = pairs.len();
    let words = |v: Vec<i32>| bytes(&v.into_iter().map(|x| x as u32).collect::<Vec<_>>());
    let ints = Case {
        name: "int_edges".into(),
        source: INT_SHADER.into(),
        entry: None,
        overrides: Vec::new(),
        buffers: vec![
            (0, 0, words(pairs.iter().map(|p| p.0).collect()), false),
            (0, 1, words(pairs.iter().map(|p| p.1).collect()), false),
            (0, 2, vec![0; 16 * n * 4], false),
            (0, 3, vec![0; 12 * n * 4], false),
        ],
        elems: [((0, 2), Elems::Plain(ElemKind::I32))]
            .into_iter()
            .collect(),
        dispatch: [n.div_ceil(64) as u32, 1, 1],
        subgroups: false,
    };
    // Float inputs (NaN is left out: its conversion is indeterminate).
    let xs: Vec<f32> = vec![
        0.0,
        -0.0,
        0.5,
        -0.5,
        0.99999994,
        1.0,
        -1.0,
        1.5,
        -1.5,
        2.5,
        -2.5,
        1e9,
        -1e9,
        2147483520.0,
        2147483648.0,
        -2147483648.0,
        -2147483904.0,
        4294967040.0,
        4294967296.0,
        1e20,
        -1e20,
        f32::MAX,
        f32::MIN,
        f32::INFINITY,
        f32::NEG_INFINITY,
        f32::from_bits(1),
        16777217.0,
        3e9,
    ];
    let ks: Vec<i32> = (0..xs.len())
        .map(|i| INT_EDGES[i % INT_EDGES.len()].wrapping_add(i as i32 * 0x0101_0101 - 16777217))
        .collect();
    let n = xs.len();
    let convert = Case {
        name: "conversions".into(),
        source: CONVERT_SHADER.into(),
        entry: None,
        overrides: Vec::new(),
        buffers: vec![
            (0, 0, float_bytes(&xs), false),
            (0, 1, words(ks), false),
            (0, 2, vec![0; 2 * n * 4], false),
            (0, 3, vec![0; 2 * n * 4], false),
        ],
        elems: [
            ((0, 0), Elems::Plain(ElemKind::F32 { max_ulp: 0 })),
            ((0, 1), Elems::Plain(ElemKind::I32)),
            ((0, 2), Elems::Plain(ElemKind::I32)),
            ((0, 3), Elems::Plain(ElemKind::F32 { max_ulp: 0 })),
        ]
        .into_iter()
        .collect(),
        dispatch: [n.div_ceil(64) as u32, 1, 1],
        subgroups: false,
    };
    vec![ints, convert]
}

#[test]
fn integer_semantics_and_conversions_match_lavapipe() {
    check(&int_cases());
}
