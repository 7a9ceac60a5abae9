//! Comparing the buffers a scene's shaders write, value by value in their
//! WGSL types: `f32` words within a ULP budget, integer words exact,
//! padding skipped, each difference named by its WGSL path
//! (`particles[17].vel.y`).

use crate::ulp_distance;
use wgsim_runtime::compute::le_words;
use wgsim_vm::bytecode::{describe_offset, MemType, MemVar, ScalarKind};

/// How the words of a written buffer are matched up.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum BufferOrder {
    /// Word by word, at the same offsets.
    InPlace,
    /// As a multiset of the elements of the array the buffer is: a buffer
    /// appended to in the order of atomic operations, which neither side
    /// fixes (WebGPU orders no two invocations' atomics).
    Unordered,
}

/// A buffer's comparison.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct BufferComparison {
    /// Scalars compared (padding excluded).
    pub scalars: usize,
    /// Scalars beyond the tolerance (for [`BufferOrder::Unordered`]: the
    /// scalars of elements left unmatched).
    pub mismatches: usize,
    /// The largest ULP distance and absolute difference between compared
    /// `f32`s (NaNs aside).
    pub max_ulp: u64,
    pub max_abs: f64,
    /// The first difference: its WGSL path, wgsim's value and lavapipe's.
    pub first: Option<(String, String, String)>,
}

impl BufferComparison {
    pub fn is_match(&self) -> bool {
        self.mismatches == 0
    }
}

/// The kind of the word at byte `offset` of a memory holding `vars`
/// (`None`: padding, or nothing declared there).
fn kind_at(vars: &[MemVar], offset: u32) -> Option<ScalarKind> {
    let var = vars.iter().rev().find(|v| v.offset <= offset)?;
    var.ty.scalar_at(offset - var.offset)
}

fn show(word: u32, kind: ScalarKind) -> String {
    match kind {
        ScalarKind::Float => format!("{:?}", f32::from_bits(word)),
        ScalarKind::Half => format!("{:?}h", half::f16::from_bits(word as u16).to_f32()),
        ScalarKind::Sint => format!("{}", word as i32),
        ScalarKind::Uint | ScalarKind::Bool => format!("{word}"),
    }
}

/// How far apart two `f32`s may be: they agree within either bound.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct FloatTolerance {
    pub max_ulp: u64,
    pub max_abs: f64,
}

impl FloatTolerance {
    pub const EXACT: FloatTolerance = FloatTolerance {
        max_ulp: 0,
        max_abs: 0.0,
    };
}

/// The distance of two `f16`s in `f16` ULPs (`u64::MAX` if either is NaN
/// and they are not both NaN; 0 for two NaNs, as [`ulp_distance`]).
fn half_ulp_distance(a: half::f16, b: half::f16) -> u64 {
    match (a.is_nan(), b.is_nan()) {
        (true, true) => 0,
        (true, false) | (false, true) => u64::MAX,
        (false, false) => {
            let ordered = |h: half::f16| {
                let bits = i64::from(h.to_bits());
                if bits & 0x8000 != 0 {
                    -(bits & 0x7fff)
                } else {
                    bits
                }
            };
            ordered(a).abs_diff(ordered(b))
        }
    }
}

/// Whether two words (for `f16`, the low 16 bits) of `kind` agree within
/// `tol`; for floats (not NaN) their ULP distance, in ULPs of their own
/// type, and absolute difference, recorded in `c`.
fn agree(x: u32, y: u32, kind: ScalarKind, tol: FloatTolerance, c: &mut BufferComparison) -> bool {
    match kind {
        ScalarKind::Float | ScalarKind::Half => {
            let (a, b, d) = if kind == ScalarKind::Half {
                let (a, b) = (
                    half::f16::from_bits(x as u16),
                    half::f16::from_bits(y as u16),
                );
                (a.to_f32(), b.to_f32(), half_ulp_distance(a, b))
            } else {
                let (a, b) = (f32::from_bits(x), f32::from_bits(y));
                (a, b, ulp_distance(a, b))
            };
            let abs = (f64::from(a) - f64::from(b)).abs();
            if d != u64::MAX {
                c.max_ulp = c.max_ulp.max(d);
                if abs.is_finite() {
                    c.max_abs = c.max_abs.max(abs);
                }
            }
            d <= tol.max_ulp || abs <= tol.max_abs
        }
        _ => x == y,
    }
}

/// Compare two buffers word by word, exactly (a buffer copies wrote,
/// whose type no shader declares).
pub fn compare_words(wgsim: &[u8], reference: &[u8]) -> BufferComparison {
    let (ours, theirs) = (le_words(wgsim), le_words(reference));
    let mut c = BufferComparison::default();
    if theirs.len() < ours.len() {
        c.mismatches += 1;
        c.first = Some((
            "the buffer's length".into(),
            format!("{} bytes", wgsim.len()),
            format!("{} bytes", reference.len()),
        ));
    }
    for (i, (a, b)) in ours.iter().zip(&theirs).enumerate() {
        c.scalars += 1;
        if a != b {
            c.mismatches += 1;
            if c.first.is_none() {
                c.first = Some((
                    format!("word {i} (byte {})", 4 * i),
                    format!("{a:#010x}"),
                    format!("{b:#010x}"),
                ));
            }
        }
    }
    c
}

/// Compare wgsim's contents of a buffer with lavapipe's (`reference`, at
/// least as long: lavapipe's buffers are padded to whole words), the
/// buffer holding `vars` (the variable a shader writes it through).
pub fn compare_typed(
    wgsim: &[u8],
    reference: &[u8],
    vars: &[MemVar],
    tol: FloatTolerance,
    order: BufferOrder,
) -> BufferComparison {
    let ours = le_words(wgsim);
    let theirs = le_words(reference);
    let n = ours.len().min(theirs.len());
    let mut c = BufferComparison::default();
    if theirs.len() < ours.len() {
        c.mismatches += 1;
        c.first = Some((
            "the buffer's length".into(),
            format!("{} bytes", wgsim.len()),
            format!("{} bytes", reference.len()),
        ));
    }
    // Word by word for the unordered case (a word starting with an `f16`
    // is compared exactly, as bits).
    let kinds: Vec<Option<ScalarKind>> = (0..n)
        .map(|i| {
            kind_at(vars, 4 * i as u32).map(|k| match k {
                ScalarKind::Half => ScalarKind::Uint,
                k => k,
            })
        })
        .collect();
    let element = match (order, vars) {
        (
            BufferOrder::Unordered,
            [MemVar {
                offset: 0,
                ty: MemType::Array { stride, .. },
                ..
            }],
        ) if *stride >= 4 && stride % 4 == 0 => Some(*stride as usize / 4),
        _ => None,
    };
    let Some(words_per) = element else {
        // Scalar by scalar: a word may hold two `f16`s, or one and padding.
        for at in (0..4 * n).step_by(2) {
            let Some(kind) = kind_at(vars, at as u32) else {
                continue;
            };
            let shift = 8 * (at % 4);
            let (x, y) = match kind {
                ScalarKind::Half => (ours[at / 4] >> shift, theirs[at / 4] >> shift),
                _ if shift == 0 => (ours[at / 4], theirs[at / 4]),
                _ => continue,
            };
            c.scalars += 1;
            if !agree(x, y, kind, tol, &mut c) {
                c.mismatches += 1;
                if c.first.is_none() {
                    let path = describe_offset(vars, at as u64).unwrap_or_default();
                    c.first = Some((path, show(x, kind), show(y, kind)));
                }
            }
        }
        return c;
    };
    // Unordered: sort both sides' elements by their values, then match
    // them up in that order.
    let elements = n / words_per;
    let key = |words: &[u32], e: usize| -> Vec<i64> {
        (0..words_per)
            .filter_map(|k| {
                let w = words[e * words_per + k];
                Some(match kinds[k]? {
                    // Floats in their order (-0 and +0 alike).
                    ScalarKind::Float => match w as i32 {
                        i if i < 0 => -i64::from(i & i32::MAX),
                        i => i64::from(i),
                    },
                    ScalarKind::Sint => i64::from(w as i32),
                    _ => i64::from(w),
                })
            })
            .collect()
    };
    let sorted = |words: &[u32]| {
        let mut e: Vec<usize> = (0..elements).collect();
        e.sort_by_cached_key(|&i| key(words, i));
        e
    };
    let (a, b) = (sorted(&ours), sorted(&theirs));
    for (&x, &y) in a.iter().zip(&b) {
        let mut element_ok = true;
        let mut first = None;
        let mut scalars = 0;
        for k in 0..words_per {
            let Some(kind) = kinds[k] else { continue };
            scalars += 1;
            let (u, v) = (ours[x * words_per + k], theirs[y * words_per + k]);
            let ok = agree(u, v, kind, tol, &mut c);
            if !ok && first.is_none() {
                let path =
                    describe_offset(vars, 4 * (x * words_per + k) as u64).unwrap_or_default();
                first = Some((path, show(u, kind), show(v, kind)));
            }
            element_ok &= ok;
        }
        c.scalars += scalars;
        if !element_ok {
            c.mismatches += scalars;
            if c.first.is_none() {
                c.first = first;
            }
        }
    }
    c
}

#[cfg(test)]
mod tests {
    use super::*;

    fn particle_array() -> Vec<MemVar> {
        // array<struct { pos: vec3<f32>, id: u32 }>: 16 bytes each.
        vec![MemVar {
            name: "ps".into(),
            offset: 0,
            ty: MemType::Array {
                element: Box::new(MemType::Struct {
                    members: vec![
                        MemVar {
                            name: "pos".into(),
                            offset: 0,
                            ty: MemType::Vector {
                                size: 3,
                                kind: ScalarKind::Float,
                            },
                        },
                        MemVar {
                            name: "id".into(),
                            offset: 12,
                            ty: MemType::Scalar(ScalarKind::Uint),
                        },
                    ],
                }),
                stride: 16,
                len: None,
            },
        }]
    }

    fn ulp(max_ulp: u64) -> FloatTolerance {
        FloatTolerance {
            max_ulp,
            max_abs: 0.0,
        }
    }

    #[test]
    fn floats_within_the_absolute_bound_agree_too() {
        let vars = particle_array();
        let small = |f: f32| f.to_bits();
        let a = bytes(&[small(1e-7), 0, 0, 1]);
        let b = bytes(&[small(-1e-7), 0, 0, 1]);
        let tol = FloatTolerance {
            max_ulp: 0,
            max_abs: 1e-6,
        };
        let c = compare_typed(&a, &b, &vars, tol, BufferOrder::InPlace);
        assert!(c.is_match(), "{c:?}");
        assert!((c.max_abs - 2e-7).abs() < 1e-12, "{c:?}");
        assert!(!compare_typed(&a, &b, &vars, ulp(1000), BufferOrder::InPlace).is_match());
    }

    fn bytes(words: &[u32]) -> Vec<u8> {
        words.iter().flat_map(|w| w.to_le_bytes()).collect()
    }

    #[test]
    fn floats_within_the_ulp_budget_agree_integers_must_be_equal() {
        let vars = particle_array();
        let one = 1.0f32.to_bits();
        let a = bytes(&[one, one, one, 7, one, one, one, 8]);
        let b = bytes(&[one + 2, one, one, 7, one, one, one, 8]);
        let c = compare_typed(&a, &b, &vars, ulp(2), BufferOrder::InPlace);
        assert!(c.is_match(), "{c:?}");
        assert_eq!((c.scalars, c.max_ulp), (8, 2));
        let c = compare_typed(&a, &b, &vars, ulp(1), BufferOrder::InPlace);
        assert_eq!(c.mismatches, 1);
        assert_eq!(
            c.first,
            Some(("ps[0].pos.x".into(), "1.0".into(), "1.0000002".into()))
        );
        // An off-by-one integer is a difference at any ULP budget.
        let b = bytes(&[one, one, one, 7, one, one, one, 9]);
        let c = compare_typed(&a, &b, &vars, ulp(1000), BufferOrder::InPlace);
        assert_eq!(c.first, Some(("ps[1].id".into(), "8".into(), "9".into())));
    }

    #[test]
    fn unordered_buffers_match_as_multisets_of_elements() {
        let vars = vec![MemVar {
            name: "visible".into(),
            offset: 0,
            ty: MemType::Array {
                element: Box::new(MemType::Scalar(ScalarKind::Uint)),
                stride: 4,
                len: Some(4),
            },
        }];
        let a = bytes(&[3, 1, 2, 0]);
        let b = bytes(&[1, 2, 3, 0]);
        assert!(
            !compare_typed(&a, &b, &vars, FloatTolerance::EXACT, BufferOrder::InPlace).is_match()
        );
        assert!(
            compare_typed(&a, &b, &vars, FloatTolerance::EXACT, BufferOrder::Unordered).is_match()
        );
        let b = bytes(&[1, 2, 2, 0]);
        let c = compare_typed(&a, &b, &vars, FloatTolerance::EXACT, BufferOrder::Unordered);
        assert_eq!(c.mismatches, 1);
        // Structs: elements match whole, with the ULP budget per float.
        let vars = particle_array();
        let one = 1.0f32.to_bits();
        let two = 2.0f32.to_bits();
        let a = bytes(&[one, one, one, 7, two, two, two, 8]);
        let b = bytes(&[two, two, two + 1, 8, one, one, one, 7]);
        let c = compare_typed(&a, &b, &vars, ulp(1), BufferOrder::Unordered);
        assert!(c.is_match(), "{c:?}");
        assert_eq!(c.max_ulp, 1);
    }

    #[test]
    fn padding_is_not_compared_and_a_short_reference_is_a_difference() {
        // array<vec3<f32>>: the fourth word of each element is padding.
        let vars = vec![MemVar {
            name: "v".into(),
            offset: 0,
            ty: MemType::Array {
                element: Box::new(MemType::Vector {
                    size: 3,
                    kind: ScalarKind::Float,
                }),
                stride: 16,
                len: None,
            },
        }];
        let a = bytes(&[0, 0, 0, 9]);
        let b = bytes(&[0, 0, 0, 5, 0]);
        let c = compare_typed(&a, &b, &vars, FloatTolerance::EXACT, BufferOrder::InPlace);
        assert!(c.is_match(), "{c:?}");
        assert_eq!(c.scalars, 3);
        let c = compare_typed(&b, &a, &vars, FloatTolerance::EXACT, BufferOrder::InPlace);
        assert!(!c.is_match());
        assert_eq!(c.first.unwrap().0, "the buffer's length");
    }
}
