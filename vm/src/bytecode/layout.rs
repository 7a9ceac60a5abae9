//! What a memory holds, in WGSL's terms: the variables of a
//! [`MemorySlot`](super::MemorySlot) and their types with WGSL's memory
//! layout, so that a byte address can be named the way the source names it
//! (`out.data[17].x`, `tile[3]`). The checkers (races, bounds) and the
//! debugger name memory with it; execution never looks at it.

use super::ScalarKind;
use std::fmt::Write;

/// A WGSL type as it is laid out in memory.
#[derive(Clone, PartialEq, Debug)]
pub enum MemType {
    /// A scalar: 4 bytes, 2 for `f16`.
    Scalar(ScalarKind),
    /// `atomic<T>`.
    Atomic(ScalarKind),
    /// `vecN<T>`: components `kind.mem_bytes()` apart.
    Vector { size: u8, kind: ScalarKind },
    /// `matCxR<T>` (`T` is `f32` or `f16`): `columns` column vectors of
    /// `rows`, `column_stride` bytes apart.
    Matrix {
        columns: u8,
        rows: u8,
        column_stride: u32,
        kind: ScalarKind,
    },
    /// `array<T, len>`, or a runtime-sized `array<T>` (`len` is `None`).
    Array {
        element: Box<MemType>,
        stride: u32,
        len: Option<u32>,
    },
    /// A struct: its members at their offsets, in declaration order.
    Struct { members: Vec<MemVar> },
}

/// A named value at a byte offset: a variable of a memory, or a struct member.
#[derive(Clone, PartialEq, Debug)]
pub struct MemVar {
    pub name: String,
    pub offset: u32,
    pub ty: MemType,
}

const COMPONENTS: [char; 4] = ['x', 'y', 'z', 'w'];

impl MemType {
    /// Append the WGSL access path of byte `offset` inside a value of this
    /// type to `out` (`[17].x`, `.pos[1]`). An offset in padding or past
    /// the end of a fixed-size value is named by the last element it
    /// follows and a `+N` byte offset; a sized array's index past its end
    /// is written as it is, so the name stays truthful.
    pub fn describe(&self, offset: u32, out: &mut String) {
        match self {
            MemType::Scalar(_) | MemType::Atomic(_) => {
                if offset != 0 {
                    let _ = write!(out, "+{offset}");
                }
            }
            MemType::Vector { size, kind } => {
                let e = kind.mem_bytes();
                let i = offset / e;
                match COMPONENTS.get(i as usize) {
                    Some(c) if i < *size as u32 => {
                        let _ = write!(out, ".{c}");
                        if !offset.is_multiple_of(e) {
                            let _ = write!(out, "+{}", offset % e);
                        }
                    }
                    _ => {
                        let _ = write!(out, "+{offset}");
                    }
                }
            }
            MemType::Matrix {
                columns,
                rows,
                column_stride,
                kind,
            } => {
                let stride = (*column_stride).max(1);
                let (c, within) = (offset / stride, offset % stride);
                if c >= *columns as u32 {
                    let _ = write!(out, "+{offset}");
                    return;
                }
                let _ = write!(out, "[{c}]");
                let e = kind.mem_bytes();
                let row = within / e;
                if row < *rows as u32 {
                    let _ = write!(out, "[{row}]");
                    if within % e != 0 {
                        let _ = write!(out, "+{}", within % e);
                    }
                } else {
                    let _ = write!(out, "+{within}");
                }
            }
            MemType::Array {
                element,
                stride,
                len: _,
            } => {
                let stride = (*stride).max(1);
                let _ = write!(out, "[{}]", offset / stride);
                element.describe(offset % stride, out);
            }
            MemType::Struct { members } => {
                // The last member that starts at or before `offset`.
                match members.iter().rev().find(|m| m.offset <= offset) {
                    Some(m) => {
                        let _ = write!(out, ".{}", m.name);
                        m.ty.describe(offset - m.offset, out);
                    }
                    None => {
                        let _ = write!(out, "+{offset}");
                    }
                }
            }
        }
    }

    /// The kind of the scalar that starts at byte `offset` (a 32-bit one,
    /// or an `f16`), or `None` where the type has padding there, no scalar
    /// starts there, or the type ends before it.
    pub fn scalar_at(&self, offset: u32) -> Option<ScalarKind> {
        match self {
            MemType::Scalar(k) | MemType::Atomic(k) => (offset == 0).then_some(*k),
            MemType::Vector { size, kind } => {
                let e = kind.mem_bytes();
                (offset.is_multiple_of(e) && offset / e < u32::from(*size)).then_some(*kind)
            }
            MemType::Matrix {
                columns,
                rows,
                column_stride,
                kind,
            } => {
                let (stride, e) = ((*column_stride).max(1), kind.mem_bytes());
                let (c, within) = (offset / stride, offset % stride);
                (c < u32::from(*columns) && within % e == 0 && within / e < u32::from(*rows))
                    .then_some(*kind)
            }
            MemType::Array {
                element,
                stride,
                len,
            } => {
                let stride = (*stride).max(1);
                if len.is_some_and(|n| offset / stride >= n) {
                    return None;
                }
                element.scalar_at(offset % stride)
            }
            MemType::Struct { members } => {
                let m = members.iter().rev().find(|m| m.offset <= offset)?;
                m.ty.scalar_at(offset - m.offset)
            }
        }
    }

    /// Whether the scalar at byte `offset` is an atomic.
    pub fn is_atomic_at(&self, offset: u32) -> bool {
        match self {
            MemType::Atomic(_) => true,
            MemType::Scalar(_) | MemType::Vector { .. } | MemType::Matrix { .. } => false,
            MemType::Array {
                element, stride, ..
            } => element.is_atomic_at(offset % (*stride).max(1)),
            MemType::Struct { members } => members
                .iter()
                .rev()
                .find(|m| m.offset <= offset)
                .is_some_and(|m| m.ty.is_atomic_at(offset - m.offset)),
        }
    }
}

/// The WGSL access path of byte `offset` in a memory holding `vars` (the
/// variable whose range it falls in, then the path inside it), or `None`
/// when no variable is declared there.
pub fn describe_offset(vars: &[MemVar], offset: u64) -> Option<String> {
    let offset = u32::try_from(offset).ok()?;
    let var = vars.iter().rev().find(|v| v.offset <= offset)?;
    let mut out = var.name.clone();
    var.ty.describe(offset - var.offset, &mut out);
    Some(out)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn scalar_at_names_each_word_and_skips_padding() {
        let ty = &data()[0].ty;
        assert_eq!(ty.scalar_at(0), Some(ScalarKind::Uint));
        // `pos` (a vec3<f32> at 16): x, y, z, then its padding word.
        assert_eq!(ty.scalar_at(4), None);
        assert_eq!(ty.scalar_at(16), Some(ScalarKind::Float));
        assert_eq!(ty.scalar_at(24), Some(ScalarKind::Float));
        assert_eq!(ty.scalar_at(28), None);
        // The runtime-sized `data`, far along.
        assert_eq!(ty.scalar_at(32 + 8 * 1000 + 4), Some(ScalarKind::Float));
        let sized = MemType::Array {
            element: Box::new(MemType::Scalar(ScalarKind::Sint)),
            stride: 4,
            len: Some(3),
        };
        assert_eq!(sized.scalar_at(8), Some(ScalarKind::Sint));
        assert_eq!(sized.scalar_at(12), None);
        let m = MemType::Matrix {
            columns: 2,
            rows: 3,
            column_stride: 16,
            kind: ScalarKind::Float,
        };
        assert_eq!(m.scalar_at(20), Some(ScalarKind::Float));
        assert_eq!(m.scalar_at(28), None);
        assert_eq!(m.scalar_at(32), None);
        // mat2x3<f16>: columns 8 bytes apart, rows 2.
        let h = MemType::Matrix {
            columns: 2,
            rows: 3,
            column_stride: 8,
            kind: ScalarKind::Half,
        };
        assert_eq!(h.scalar_at(2), Some(ScalarKind::Half));
        assert_eq!(h.scalar_at(6), None, "padding after the column");
        assert_eq!(h.scalar_at(12), Some(ScalarKind::Half));
        assert_eq!(h.scalar_at(3), None);
        let v = MemType::Vector {
            size: 3,
            kind: ScalarKind::Half,
        };
        assert_eq!(v.scalar_at(4), Some(ScalarKind::Half));
        assert_eq!(v.scalar_at(6), None);
        let mut name = String::from("v");
        v.describe(2, &mut name);
        h.describe(8 + 4, &mut name);
        assert_eq!(name, "v.y[1][2]");
    }

    fn data() -> Vec<MemVar> {
        // struct Out { count: atomic<u32>, pos: vec3<f32>, data: array<vec2<f32>> }
        let ty = MemType::Struct {
            members: vec![
                MemVar {
                    name: "count".into(),
                    offset: 0,
                    ty: MemType::Atomic(ScalarKind::Uint),
                },
                MemVar {
                    name: "pos".into(),
                    offset: 16,
                    ty: MemType::Vector {
                        size: 3,
                        kind: ScalarKind::Float,
                    },
                },
                MemVar {
                    name: "data".into(),
                    offset: 32,
                    ty: MemType::Array {
                        element: Box::new(MemType::Vector {
                            size: 2,
                            kind: ScalarKind::Float,
                        }),
                        stride: 8,
                        len: None,
                    },
                },
            ],
        };
        vec![MemVar {
            name: "out".into(),
            offset: 0,
            ty,
        }]
    }

    #[test]
    fn names_members_elements_and_components() {
        let vars = data();
        let name = |o| describe_offset(&vars, o).unwrap();
        assert_eq!(name(0), "out.count");
        assert_eq!(name(4), "out.count+4", "padding after the atomic");
        assert_eq!(name(20), "out.pos.y");
        assert_eq!(name(28), "out.pos+12", "padding after vec3");
        assert_eq!(name(32 + 17 * 8 + 4), "out.data[17].y");
        assert!(vars[0].ty.is_atomic_at(0));
        assert!(!vars[0].ty.is_atomic_at(32));
    }

    #[test]
    fn names_workgroup_variables_and_matrices() {
        let vars = vec![
            MemVar {
                name: "tile".into(),
                offset: 0,
                ty: MemType::Array {
                    element: Box::new(MemType::Scalar(ScalarKind::Float)),
                    stride: 4,
                    len: Some(64),
                },
            },
            MemVar {
                name: "m".into(),
                offset: 256,
                ty: MemType::Matrix {
                    columns: 3,
                    rows: 3,
                    column_stride: 16,
                    kind: ScalarKind::Float,
                },
            },
        ];
        let name = |o| describe_offset(&vars, o).unwrap();
        assert_eq!(name(12), "tile[3]");
        assert_eq!(name(256 + 16 + 8), "m[1][2]");
        assert_eq!(name(256 + 12), "m[0]+12");
        assert_eq!(describe_offset(&[], 0), None);
    }
}
