//! File tests: every `tests/wgsl/*.wgsl` compute shader carries `//!` run
//! directives in its header; each is compiled, run at every warp width, and
//! checked. All widths must give bit-identical buffers (width 1 is the
//! scalar reference), and the buffers must match the `expect` lines.
//!
//! Directives (one per line, anywhere in the file):
//!
//! ```text
//! //! entry NAME                       entry point (default: the only one)
//! //! override NAME=VALUE              pipeline-overridable constant
//! //! dispatch X[,Y[,Z]]               workgroups (default 1)
//! //! buffer G:B size N                zero-filled storage buffer of N bytes
//! //! buffer G:B u32|i32|f32 v0 v1 ..  storage buffer with these words
//! //! uniform G:B u32|i32|f32 v0 ..    uniform buffer with these words
//! //! expect G:B u32|i32|f32 v0 ..     the buffer starts with these words (f32: same bits,
//! //!                                  except `nan` matches any NaN; `~v` allows 4 ULP)
//! //! error TEXT                       compiling or running fails with TEXT in the message
//! //! budget N                         instruction budget per warp
//! ```

use std::path::Path;
use wgsim_compiler::{compile, CompileOptions, ShaderModule};
use wgsim_runtime::compute::{dispatch, Buffer, ComputeOptions};
use wgsim_vm::exec::WIDTHS;

#[derive(Default)]
struct Spec {
    entry: Option<String>,
    options: CompileOptions,
    dispatch: [u32; 3],
    buffers: Vec<Buffer>,
    expects: Vec<(u32, u32, String, Vec<String>)>,
    error: Option<String>,
    budget: Option<u64>,
}

fn words(kind: &str, values: &[&str], at: &str) -> Vec<u32> {
    values
        .iter()
        .map(|v| {
            let parsed = match kind {
                "u32" => v.parse::<u32>().ok().or_else(|| {
                    v.strip_prefix("0x")
                        .and_then(|h| u32::from_str_radix(h, 16).ok())
                }),
                "i32" => v.parse::<i32>().ok().map(|x| x as u32),
                "f32" => v.parse::<f32>().ok().map(f32::to_bits),
                _ => None,
            };
            parsed.unwrap_or_else(|| panic!("{at}: `{v}` is not a {kind}"))
        })
        .collect()
}

fn binding(text: &str, at: &str) -> (u32, u32) {
    let (g, b) = text
        .split_once(':')
        .unwrap_or_else(|| panic!("{at}: expected G:B"));
    (g.parse().unwrap(), b.parse().unwrap())
}

fn parse_spec(path: &Path, source: &str) -> Spec {
    let mut spec = Spec {
        dispatch: [1, 1, 1],
        ..Spec::default()
    };
    for (n, line) in source.lines().enumerate() {
        let Some(d) = line.trim().strip_prefix("//!") else {
            continue;
        };
        let at = format!("{}:{}", path.display(), n + 1);
        let parts: Vec<&str> = d.split_whitespace().collect();
        match parts.as_slice() {
            ["entry", name] => spec.entry = Some(name.to_string()),
            ["override", kv] => {
                let (k, v) = kv.split_once('=').unwrap();
                spec.options.overrides.insert(k.into(), v.parse().unwrap());
            }
            ["dispatch", xyz] => {
                for (i, v) in xyz.split(',').enumerate() {
                    spec.dispatch[i] = v.parse().unwrap();
                }
            }
            ["budget", n] => spec.budget = Some(n.parse().unwrap()),
            ["buffer", gb, "size", size] => {
                let (g, b) = binding(gb, &at);
                spec.buffers
                    .push(Buffer::zeroed(g, b, size.parse().unwrap()));
            }
            ["buffer" | "uniform", gb, kind, values @ ..] => {
                let (g, b) = binding(gb, &at);
                spec.buffers
                    .push(Buffer::from_u32(g, b, &words(kind, values, &at)));
            }
            ["expect", gb, kind, values @ ..] => {
                let (g, b) = binding(gb, &at);
                spec.expects.push((
                    g,
                    b,
                    kind.to_string(),
                    values.iter().map(|s| s.to_string()).collect(),
                ));
            }
            ["error", text @ ..] => spec.error = Some(text.join(" ")),
            _ => panic!("{at}: unknown directive `{d}`"),
        }
    }
    spec
}

fn ulp_distance(a: f32, b: f32) -> u64 {
    let key = |x: f32| {
        let i = x.to_bits() as i32;
        if i < 0 {
            i64::from(i32::MIN) - i64::from(i)
        } else {
            i64::from(i)
        }
    };
    (key(a) - key(b)).unsigned_abs()
}

fn check_expect(at: &str, buf: &Buffer, kind: &str, values: &[String]) {
    let got = buf.words();
    assert!(
        got.len() >= values.len(),
        "{at}: buffer has {} words, expected {}",
        got.len(),
        values.len()
    );
    for (i, v) in values.iter().enumerate() {
        let g = got[i];
        let ok = match kind {
            "u32" | "i32" => g == words(kind, &[v], at)[0],
            "f32" => {
                let gf = f32::from_bits(g);
                if v == "nan" {
                    gf.is_nan()
                } else if let Some(approx) = v.strip_prefix('~') {
                    ulp_distance(gf, approx.parse().unwrap()) <= 4
                } else {
                    g == words(kind, &[v], at)[0]
                }
            }
            _ => panic!("{at}: unknown kind {kind}"),
        };
        let shown = match kind {
            "i32" => format!("{}", g as i32),
            "f32" => format!("{:?}", f32::from_bits(g)),
            _ => format!("{g}"),
        };
        assert!(
            ok,
            "{at}: word {i} of @group({}) @binding({}): got {shown}, expected {v}",
            buf.group, buf.binding
        );
    }
}

fn run_file(path: &Path) {
    let source = std::fs::read_to_string(path).unwrap();
    let spec = parse_spec(path, &source);
    let at = path.display().to_string();
    let result = ShaderModule::parse(&at, &source)
        .map_err(|d| d.to_string())
        .and_then(|m| compile(&m, spec.entry.as_deref(), &spec.options).map_err(|d| d.to_string()));
    let program = match (result, &spec.error) {
        (Err(message), Some(want)) => {
            assert!(
                message.contains(want.as_str()),
                "{at}: error `{message}` lacks `{want}`"
            );
            return;
        }
        (Err(message), None) => panic!("{at}: {message}"),
        (Ok(p), _) => p,
    };
    let mut reference: Option<Vec<Buffer>> = None;
    // Every width on one thread, then width 32 on three threads (the file
    // tests are free of races between workgroups, so all must agree).
    let configs = WIDTHS.iter().map(|&w| (w, 1)).chain([(32, 3)]);
    for (w, threads) in configs {
        let mut buffers = spec.buffers.clone();
        let mut options = ComputeOptions {
            warp_size: w,
            threads,
            ..ComputeOptions::default()
        };
        if let Some(b) = spec.budget {
            options.budget = b;
        }
        let run = dispatch(&program, &mut buffers, spec.dispatch, &options);
        match (run, &spec.error) {
            (Err(e), Some(want)) => {
                let message = e.to_string();
                assert!(
                    message.contains(want.as_str()),
                    "{at} (warp {w}): error `{message}` lacks `{want}`"
                );
                continue;
            }
            (Err(e), None) => panic!("{at} (warp {w}): {e}"),
            (Ok(_), Some(want)) => panic!("{at} (warp {w}): expected an error with `{want}`"),
            (Ok(_), None) => {}
        }
        match &reference {
            None => reference = Some(buffers.clone()),
            Some(r) => {
                for (a, b) in r.iter().zip(&buffers) {
                    assert_eq!(
                        a.words(),
                        b.words(),
                        "{at}: warp {w} ({threads} threads) differs from warp 1 at @group({}) @binding({})",
                        a.group,
                        a.binding
                    );
                }
            }
        }
        for (g, b, kind, values) in &spec.expects {
            let buf = buffers
                .iter()
                .find(|x| x.group == *g && x.binding == *b)
                .unwrap_or_else(|| panic!("{at}: no buffer {g}:{b}"));
            check_expect(&format!("{at} (warp {w})"), buf, kind, values);
        }
    }
}

#[test]
fn wgsl_file_tests() {
    let dir = Path::new(env!("CARGO_MANIFEST_DIR")).join("tests/wgsl");
    let mut files: Vec<_> = std::fs::read_dir(&dir)
        .unwrap()
        .map(|e| e.unwrap().path())
        .filter(|p| p.extension().is_some_and(|e| e == "wgsl"))
        .collect();
    files.sort();
    assert!(!files.is_empty(), "no tests in {}", dir.display());
    let mut failures = Vec::new();
    for f in &files {
        if let Err(e) = std::panic::catch_unwind(|| run_file(f)) {
            let msg = e
                .downcast_ref::<String>()
                .cloned()
                .or_else(|| e.downcast_ref::<&str>().map(|s| s.to_string()));
            failures.push(msg.unwrap_or_default());
        }
    }
    assert!(
        failures.is_empty(),
        "{} of {} files failed:\n{}",
        failures.len(),
        files.len(),
        failures.join("\n")
    );
}
