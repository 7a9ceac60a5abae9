//! WGSL file tests: compute shaders that carry their own run directives in
//! `//!` comments (in the spirit of Cranelift's filetests), so a test is one
//! self-describing `.wgsl` file. wgsim's own suite (`tests/wgsl/`) and the
//! lavapipe conformance suite read the same files through this parser.
//!
//! ```text
//! //! entry NAME                       entry point (default: the only one)
//! //! override NAME=VALUE              pipeline-overridable constant (by name or @id)
//! //! dispatch X[,Y[,Z]]               workgroups (default 1,1,1)
//! //! buffer G:B size N                zero-filled storage buffer of N bytes
//! //! buffer G:B u32|i32|f32 v0 v1 ..  storage buffer holding these words
//! //!                                  (`f16`: these halves, two to a word)
//! //! uniform G:B u32|i32|f32 v0 ..    uniform buffer holding these words
//! //! immediates u32|i32|f32 v0 ..     the dispatch's immediate data (`var<immediate>`)
//! //! expect G:B u32|i32|f32 v0 ..     the buffer starts with these words; for f32
//! //!                                  the same bits, except `nan` (any NaN) and
//! //!                                  `~v` (within 4 ULP of v); `f16`: these
//! //!                                  halves (two to a word), exact or `nan`
//! //! error TEXT                       compiling or running fails with TEXT in the message
//! //! budget N                         instruction budget per warp
//! //! subgroup-size N                  run with warps of N lanes only (the
//! //!                                  results of subgroup operations depend
//! //!                                  on it; a subgroup is a warp)
//! ```

use crate::compute::Buffer;

/// How the words of a buffer are read.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum ElemKind {
    U32,
    I32,
    F32,
    /// `f16`s, two to a word (the first in the low half).
    F16,
}

/// One expected word.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum Expected {
    /// Exactly these bits.
    Bits(u32),
    /// Any NaN.
    AnyNan,
    /// Within [`NEAR_ULP`] of this value.
    Near(f32),
}

/// The tolerance of a `~v` expectation.
pub const NEAR_ULP: u64 = 4;

/// An `expect` line.
#[derive(Clone, Debug, PartialEq)]
pub struct Expect {
    pub group: u32,
    pub binding: u32,
    pub kind: ElemKind,
    pub values: Vec<Expected>,
    /// `file:line` of the directive.
    pub at: String,
}

/// Everything the directives of one file say.
#[derive(Clone, Debug, PartialEq)]
pub struct FileTest {
    pub entry: Option<String>,
    pub overrides: Vec<(String, f64)>,
    pub dispatch: [u32; 3],
    /// Storage and uniform buffers with their initial contents.
    pub buffers: Vec<Buffer>,
    /// Which of `buffers` are uniform buffers (by group and binding).
    pub uniforms: Vec<(u32, u32)>,
    pub expects: Vec<Expect>,
    pub error: Option<String>,
    pub budget: Option<u64>,
    /// The one warp width the expectations hold for (`subgroup-size`).
    pub subgroup_size: Option<usize>,
}

/// ULP distance between two f32 values: the number of representable f32
/// values between them, with +0 and -0 equal. `u64::MAX` when exactly one
/// is NaN; 0 when both are.
pub fn ulp_distance(a: f32, b: f32) -> u64 {
    match (a.is_nan(), b.is_nan()) {
        (true, true) => return 0,
        (true, false) | (false, true) => return u64::MAX,
        _ => {}
    }
    let key = |x: f32| {
        let i = x.to_bits() as i32;
        if i < 0 {
            -i64::from(i & i32::MAX)
        } else {
            i64::from(i)
        }
    };
    (key(a) - key(b)).unsigned_abs()
}

fn word(kind: ElemKind, v: &str) -> Option<u32> {
    match kind {
        ElemKind::U32 => v.parse::<u32>().ok().or_else(|| {
            v.strip_prefix("0x")
                .and_then(|h| u32::from_str_radix(h, 16).ok())
        }),
        ElemKind::I32 => v.parse::<i32>().ok().map(|x| x as u32),
        ElemKind::F32 => v.parse::<f32>().ok().map(f32::to_bits),
        // Rounded once, from the decimal's f64 value (`inf` too).
        ElemKind::F16 => v
            .parse::<f64>()
            .ok()
            .map(|x| u32::from(half::f16::from_f64(x).to_bits())),
    }
}

/// Halves, two to a word (a last odd one in the low half).
fn pack_halves(halves: &[u32]) -> Vec<u32> {
    halves
        .chunks(2)
        .map(|pair| pair[0] | pair.get(1).map_or(0, |h| h << 16))
        .collect()
}

fn kind(text: &str) -> Option<ElemKind> {
    match text {
        "u32" => Some(ElemKind::U32),
        "i32" => Some(ElemKind::I32),
        "f32" => Some(ElemKind::F32),
        "f16" => Some(ElemKind::F16),
        _ => None,
    }
}

/// Parse the directives of `source`; errors name `file:line`.
pub fn parse(file: &str, source: &str) -> Result<FileTest, String> {
    let mut t = FileTest {
        entry: None,
        overrides: Vec::new(),
        dispatch: [1, 1, 1],
        buffers: Vec::new(),
        uniforms: Vec::new(),
        expects: Vec::new(),
        error: None,
        budget: None,
        subgroup_size: None,
    };
    for (n, line) in source.lines().enumerate() {
        let Some(d) = line.trim().strip_prefix("//!") else {
            continue;
        };
        let at = format!("{file}:{}", n + 1);
        let bad = |what: &str| format!("{at}: {what} in directive `{}`", d.trim());
        let binding = |text: &str| -> Result<(u32, u32), String> {
            let (g, b) = text.split_once(':').ok_or_else(|| bad("expected G:B"))?;
            Ok((
                g.parse().map_err(|_| bad("bad group"))?,
                b.parse().map_err(|_| bad("bad binding"))?,
            ))
        };
        let words = |k: &str, values: &[&str]| -> Result<Vec<u32>, String> {
            let k = kind(k).ok_or_else(|| bad("expected u32, i32, f32 or f16"))?;
            let words = values
                .iter()
                .map(|v| word(k, v).ok_or_else(|| bad(&format!("`{v}` is not a {k:?}"))))
                .collect::<Result<Vec<u32>, String>>()?;
            Ok(if k == ElemKind::F16 {
                pack_halves(&words)
            } else {
                words
            })
        };
        let parts: Vec<&str> = d.split_whitespace().collect();
        match parts.as_slice() {
            ["entry", name] => t.entry = Some(name.to_string()),
            ["override", kv] => {
                let (k, v) = kv
                    .split_once('=')
                    .ok_or_else(|| bad("expected NAME=VALUE"))?;
                let v = match v {
                    "true" => 1.0,
                    "false" => 0.0,
                    _ => v.parse().map_err(|_| bad("bad value"))?,
                };
                t.overrides.push((k.to_string(), v));
            }
            ["dispatch", xyz] => {
                let counts: Vec<&str> = xyz.split(',').collect();
                if counts.len() > 3 {
                    return Err(bad("expected X[,Y[,Z]]"));
                }
                for (i, v) in counts.iter().enumerate() {
                    t.dispatch[i] = v.parse().map_err(|_| bad("bad workgroup count"))?;
                }
            }
            ["budget", n] => t.budget = Some(n.parse().map_err(|_| bad("bad budget"))?),
            ["subgroup-size", n] => {
                let n: usize = n.parse().map_err(|_| bad("bad subgroup size"))?;
                if !matches!(n, 4 | 8 | 16 | 32 | 64) {
                    return Err(bad("a subgroup size is 4, 8, 16, 32 or 64"));
                }
                t.subgroup_size = Some(n);
            }
            ["buffer", gb, "size", size] => {
                let (g, b) = binding(gb)?;
                let size = size.parse().map_err(|_| bad("bad size"))?;
                t.buffers.push(Buffer::zeroed(g, b, size));
            }
            ["immediates", k, values @ ..] => {
                let (g, b) = wgsim_vm::bytecode::IMMEDIATE_DATA;
                t.buffers.push(Buffer::from_u32(g, b, &words(k, values)?));
            }
            [space @ ("buffer" | "uniform"), gb, k, values @ ..] => {
                let (g, b) = binding(gb)?;
                t.buffers.push(Buffer::from_u32(g, b, &words(k, values)?));
                if *space == "uniform" {
                    t.uniforms.push((g, b));
                }
            }
            ["expect", gb, k, values @ ..] => {
                let (group, binding) = binding(gb)?;
                let kind = kind(k).ok_or_else(|| bad("expected u32, i32, f32 or f16"))?;
                let values = values
                    .iter()
                    .map(|v| match (kind, *v) {
                        (ElemKind::F32 | ElemKind::F16, "nan") => Ok(Expected::AnyNan),
                        (ElemKind::F32, v) if v.starts_with('~') => v[1..]
                            .parse()
                            .map(Expected::Near)
                            .map_err(|_| bad(&format!("`{v}` is not ~f32"))),
                        (k, v) => word(k, v)
                            .map(Expected::Bits)
                            .ok_or_else(|| bad(&format!("`{v}` is not a {k:?}"))),
                    })
                    .collect::<Result<_, _>>()?;
                t.expects.push(Expect {
                    group,
                    binding,
                    kind,
                    values,
                    at: at.clone(),
                });
            }
            ["error", text @ ..] if !text.is_empty() => t.error = Some(text.join(" ")),
            _ => return Err(bad("unknown directive")),
        }
    }
    Ok(t)
}

impl Expect {
    /// Check `words` (the buffer's contents) against this line.
    pub fn check(&self, words: &[u32]) -> Result<(), String> {
        let needed = match self.kind {
            ElemKind::F16 => self.values.len().div_ceil(2),
            _ => self.values.len(),
        };
        if words.len() < needed {
            return Err(format!(
                "{}: the buffer has {} words, {needed} expected",
                self.at,
                words.len(),
            ));
        }
        if self.kind == ElemKind::F16 {
            return self.check_halves(words);
        }
        for (i, (&got, want)) in words.iter().zip(&self.values).enumerate() {
            let g = f32::from_bits(got);
            let ok = match *want {
                Expected::Bits(b) => got == b,
                Expected::AnyNan => g.is_nan(),
                Expected::Near(v) => ulp_distance(g, v) <= NEAR_ULP,
            };
            if !ok {
                let shown = match self.kind {
                    ElemKind::I32 => format!("{}", got as i32),
                    ElemKind::F32 | ElemKind::F16 => format!("{g:?}"),
                    ElemKind::U32 => format!("{got}"),
                };
                let wanted = match (*want, self.kind) {
                    (Expected::Bits(b), ElemKind::I32) => format!("{}", b as i32),
                    (Expected::Bits(b), ElemKind::F32 | ElemKind::F16) => {
                        format!("{:?}", f32::from_bits(b))
                    }
                    (Expected::Bits(b), ElemKind::U32) => format!("{b}"),
                    (Expected::AnyNan, _) => "NaN".into(),
                    (Expected::Near(v), _) => format!("~{v:?}"),
                };
                return Err(format!(
                    "{}: word {i} of @group({}) @binding({}): got {shown}, expected {wanted}",
                    self.at, self.group, self.binding
                ));
            }
        }
        Ok(())
    }

    /// [`Expect::check`] of `f16` values, two to a word.
    fn check_halves(&self, words: &[u32]) -> Result<(), String> {
        let half = |b: u32| half::f16::from_bits(b as u16).to_f32();
        for (i, want) in self.values.iter().enumerate() {
            let got = words[i / 2] >> (16 * (i % 2)) & 0xffff;
            let ok = match *want {
                Expected::Bits(b) => got == b,
                Expected::AnyNan => half(got).is_nan(),
                Expected::Near(_) => false,
            };
            if !ok {
                let wanted = match *want {
                    Expected::Bits(b) => format!("{:?}", half(b)),
                    _ => "NaN".into(),
                };
                return Err(format!(
                    "{}: f16 {i} of @group({}) @binding({}): got {:?}, expected {wanted}",
                    self.at,
                    self.group,
                    self.binding,
                    half(got)
                ));
            }
        }
        Ok(())
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn parses_every_directive() {
        let t = parse(
            "t.wgsl",
            "//! entry main\n//! override gain=2.5\n//! override on=true\n//! dispatch 2,3\n\
             //! buffer 0:0 size 8\n//! uniform 0:1 f32 1.5 -2\n//! expect 0:0 f32 ~0.1 nan 3\n\
             //! budget 100\n//! error oops here\nfn x() {}\n",
        )
        .unwrap();
        assert_eq!(t.entry.as_deref(), Some("main"));
        assert_eq!(t.overrides, [("gain".into(), 2.5), ("on".into(), 1.0)]);
        assert_eq!(t.dispatch, [2, 3, 1]);
        assert_eq!(t.buffers[0], Buffer::zeroed(0, 0, 8));
        assert_eq!(
            t.buffers[1].words(),
            [1.5f32.to_bits(), (-2.0f32).to_bits()]
        );
        assert_eq!(t.uniforms, [(0, 1)]);
        let e = &t.expects[0];
        assert_eq!(
            e.values,
            [
                Expected::Near(0.1),
                Expected::AnyNan,
                Expected::Bits(3.0f32.to_bits())
            ]
        );
        assert_eq!(t.budget, Some(100));
        assert_eq!(t.error.as_deref(), Some("oops here"));
    }

    #[test]
    fn errors_name_the_line() {
        let e = parse("t.wgsl", "fn x() {}\n//! buffer 0 size 8\n").unwrap_err();
        assert!(e.starts_with("t.wgsl:2: expected G:B"), "{e}");
        let e = parse("t.wgsl", "//! frobnicate\n").unwrap_err();
        assert!(e.contains("unknown directive"), "{e}");
        let e = parse("t.wgsl", "//! expect 0:0 u32 x\n").unwrap_err();
        assert!(e.contains("`x` is not a U32"), "{e}");
    }

    #[test]
    fn expectations_check_words() {
        let t = parse(
            "t.wgsl",
            "//! expect 0:0 f32 ~1 nan\n//! expect 0:1 i32 -1\n",
        )
        .unwrap();
        let near = f32::from_bits(1.0f32.to_bits() + 4);
        assert!(t.expects[0]
            .check(&[near.to_bits(), f32::NAN.to_bits()])
            .is_ok());
        let far = f32::from_bits(1.0f32.to_bits() + 5);
        let err = t.expects[0].check(&[far.to_bits(), 0]).unwrap_err();
        assert!(err.contains("word 0 of @group(0) @binding(0)"), "{err}");
        assert!(t.expects[1].check(&[u32::MAX]).is_ok());
        assert!(t.expects[1].check(&[]).is_err());
    }
}
