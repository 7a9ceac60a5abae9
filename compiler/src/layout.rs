//! Where the scalars of a WGSL type live: in registers and in memory.
//!
//! **Registers.** A value of a type with N scalar components occupies N
//! registers, flattened in a fixed order: vector components in order,
//! matrices column-major, struct members in order, array elements in
//! order, recursively.
//!
//! **Memory.** Uniform, storage and workgroup memory use WGSL's memory
//! layout (WGSL §"Memory Layout"): struct member offsets and array strides
//! come from the naga types (the front end computed them), a vector's
//! components are 4 bytes apart (2 for `f16`), a matrix's columns are
//! `AlignOf(vecR)` apart (8 bytes for two rows, 16 for three or four; 4
//! and 8 for `f16`).
//!
//! 32-bit scalars, `f16` and `bool` are supported; anything else is an
//! [`Unsupported`] naming the feature. An `f16` takes one register (its
//! `f32` value, see [`ScalarKind::Half`]) and 2 bytes of memory.

use naga::{ArraySize, Scalar, ScalarKind as NagaKind, Type, TypeInner, UniqueArena, VectorSize};
use std::borrow::Cow;
use wgsim_vm::bytecode::{MemType, MemVar, ScalarKind};

pub(crate) type Types = UniqueArena<Type>;

/// A type (or feature) the compiler does not handle; the text names it and
/// becomes an `unsupported: ...` diagnostic at the expression using it.
#[derive(Clone, Debug, PartialEq, Eq)]
pub(crate) struct Unsupported(pub String);

impl Unsupported {
    fn new(what: impl Into<String>) -> Unsupported {
        Unsupported(what.into())
    }
}

/// The register interpretation of a naga scalar (32-bit only).
pub(crate) fn scalar_kind(scalar: Scalar) -> Result<ScalarKind, Unsupported> {
    match (scalar.kind, scalar.width) {
        (NagaKind::Float, 4) => Ok(ScalarKind::Float),
        (NagaKind::Sint, 4) => Ok(ScalarKind::Sint),
        (NagaKind::Uint, 4) => Ok(ScalarKind::Uint),
        (NagaKind::Bool, _) => Ok(ScalarKind::Bool),
        (NagaKind::Float, 2) => Ok(ScalarKind::Half),
        (NagaKind::Float, 8) => Err(Unsupported::new("f64")),
        (NagaKind::Sint | NagaKind::Uint, 8) => Err(Unsupported::new("64-bit integers")),
        (NagaKind::Sint | NagaKind::Uint, 2) => Err(Unsupported::new("16-bit integers")),
        (NagaKind::AbstractInt | NagaKind::AbstractFloat, _) => {
            Err(Unsupported::new("abstract numeric type at run time"))
        }
        (kind, width) => Err(Unsupported::new(format!("{width}-byte {kind:?} scalars"))),
    }
}

/// The name of a type category the compiler cannot lower.
fn unsupported_type(inner: &TypeInner) -> Unsupported {
    Unsupported::new(match *inner {
        TypeInner::Image { .. } => "textures",
        TypeInner::Sampler { .. } => "samplers",
        TypeInner::AccelerationStructure { .. } => "acceleration structures",
        TypeInner::RayQuery { .. } => "ray queries",
        TypeInner::BindingArray { .. } => "binding arrays",
        TypeInner::CooperativeMatrix { .. } => "cooperative matrices",
        TypeInner::Array {
            size: ArraySize::Dynamic,
            ..
        } => "runtime-sized arrays outside storage buffers",
        TypeInner::Array {
            size: ArraySize::Pending(_),
            ..
        } => "override-sized arrays",
        TypeInner::Pointer { .. } | TypeInner::ValuePointer { .. } => "pointers stored in values",
        _ => "this type",
    })
}

fn rows_of(size: VectorSize) -> u32 {
    size as u32
}

/// How many registers a value of this type occupies.
pub(crate) fn reg_count(types: &Types, inner: &TypeInner) -> Result<u32, Unsupported> {
    let too_big = || Unsupported::new("types with more than 2^32 scalars");
    Ok(match *inner {
        TypeInner::Scalar(s) | TypeInner::Atomic(s) => {
            scalar_kind(s)?;
            1
        }
        TypeInner::Vector { size, scalar } => {
            scalar_kind(scalar)?;
            size as u32
        }
        TypeInner::Matrix {
            columns,
            rows,
            scalar,
        } => {
            scalar_kind(scalar)?;
            columns as u32 * rows as u32
        }
        TypeInner::Array {
            base,
            size: ArraySize::Constant(n),
            ..
        } => reg_count(types, &types[base].inner)?
            .checked_mul(n.get())
            .ok_or_else(too_big)?,
        TypeInner::Struct { ref members, .. } => {
            let mut total = 0u32;
            for m in members {
                total = total
                    .checked_add(reg_count(types, &types[m.ty].inner)?)
                    .ok_or_else(too_big)?;
            }
            total
        }
        ref other => return Err(unsupported_type(other)),
    })
}

/// The scalar kind of each register of a value of this type, in order.
pub(crate) fn component_kinds(
    types: &Types,
    inner: &TypeInner,
    out: &mut Vec<ScalarKind>,
) -> Result<(), Unsupported> {
    match *inner {
        TypeInner::Scalar(s) | TypeInner::Atomic(s) => out.push(scalar_kind(s)?),
        TypeInner::Vector { size, scalar } => {
            let k = scalar_kind(scalar)?;
            out.extend(std::iter::repeat_n(k, size as usize));
        }
        TypeInner::Matrix {
            columns,
            rows,
            scalar,
        } => {
            let k = scalar_kind(scalar)?;
            out.extend(std::iter::repeat_n(k, columns as usize * rows as usize));
        }
        TypeInner::Array {
            base,
            size: ArraySize::Constant(n),
            ..
        } => {
            let mut element = Vec::new();
            component_kinds(types, &types[base].inner, &mut element)?;
            for _ in 0..n.get() {
                out.extend_from_slice(&element);
            }
        }
        TypeInner::Struct { ref members, .. } => {
            for m in members {
                component_kinds(types, &types[m.ty].inner, out)?;
            }
        }
        ref other => return Err(unsupported_type(other)),
    }
    Ok(())
}

/// The byte stride between matrix columns of `rows` rows of `scalar`s
/// (`AlignOf(vecR<T>)`).
pub(crate) fn column_stride(rows: VectorSize, scalar: Scalar) -> u32 {
    let e = u32::from(scalar.width);
    if rows == VectorSize::Bi {
        2 * e
    } else {
        4 * e
    }
}

/// The byte offset (from `base`) of each register of a value of this type,
/// in register order: how a value is loaded from or stored to memory.
pub(crate) fn mem_offsets(
    types: &Types,
    inner: &TypeInner,
    base: u32,
    out: &mut Vec<u32>,
) -> Result<(), Unsupported> {
    match *inner {
        TypeInner::Scalar(s) | TypeInner::Atomic(s) => {
            scalar_kind(s)?;
            out.push(base);
        }
        TypeInner::Vector { size, scalar } => {
            let e = scalar_kind(scalar)?.mem_bytes();
            out.extend((0..size as u32).map(|i| base + e * i));
        }
        TypeInner::Matrix {
            columns,
            rows,
            scalar,
        } => {
            let e = scalar_kind(scalar)?.mem_bytes();
            let stride = column_stride(rows, scalar);
            for c in 0..columns as u32 {
                out.extend((0..rows_of(rows)).map(|r| base + c * stride + e * r));
            }
        }
        TypeInner::Array {
            base: element,
            size: ArraySize::Constant(n),
            stride,
        } => {
            for i in 0..n.get() {
                mem_offsets(types, &types[element].inner, base + i * stride, out)?;
            }
        }
        TypeInner::Struct { ref members, .. } => {
            for m in members {
                mem_offsets(types, &types[m.ty].inner, base + m.offset, out)?;
            }
        }
        ref other => return Err(unsupported_type(other)),
    }
    Ok(())
}

/// The register offset of component `index` (struct member, array element,
/// matrix column or vector component) within a value of type `inner`.
pub(crate) fn reg_member(types: &Types, inner: &TypeInner, index: u32) -> Result<u32, Unsupported> {
    Ok(match *inner {
        TypeInner::Vector { .. } => index,
        TypeInner::Matrix { rows, .. } => index * rows_of(rows),
        TypeInner::Array { base, .. } => index * reg_count(types, &types[base].inner)?,
        TypeInner::Struct { ref members, .. } => {
            let mut offset = 0;
            for m in members.iter().take(index as usize) {
                offset += reg_count(types, &types[m.ty].inner)?;
            }
            offset
        }
        ref other => return Err(unsupported_type(other)),
    })
}

/// The byte offset of component `index` within a value of type `inner` in memory.
pub(crate) fn mem_member(inner: &TypeInner, index: u32) -> Result<u32, Unsupported> {
    Ok(match *inner {
        TypeInner::Vector { scalar, .. } => u32::from(scalar.width) * index,
        TypeInner::Matrix { rows, scalar, .. } => index * column_stride(rows, scalar),
        TypeInner::Array { stride, .. } => index * stride,
        TypeInner::Struct { ref members, .. } => match members.get(index as usize) {
            Some(m) => m.offset,
            None => return Err(Unsupported::new("struct member index out of range")),
        },
        ref other => return Err(unsupported_type(other)),
    })
}

/// Dynamic indexing of a value in registers: `(stride, len)` in registers
/// per element and elements.
pub(crate) fn reg_indexing(types: &Types, inner: &TypeInner) -> Result<(u32, u32), Unsupported> {
    Ok(match *inner {
        TypeInner::Vector { size, .. } => (1, size as u32),
        TypeInner::Matrix { columns, rows, .. } => (rows_of(rows), columns as u32),
        TypeInner::Array {
            base,
            size: ArraySize::Constant(n),
            ..
        } => (reg_count(types, &types[base].inner)?, n.get()),
        ref other => return Err(unsupported_type(other)),
    })
}

/// Dynamic indexing in memory: `(stride in bytes, len)`; `len` is `None`
/// for a runtime-sized array (its length is `arrayLength`).
pub(crate) fn mem_indexing(inner: &TypeInner) -> Result<(u32, Option<u32>), Unsupported> {
    Ok(match *inner {
        TypeInner::Vector { size, scalar } => (u32::from(scalar.width), Some(size as u32)),
        TypeInner::Matrix {
            columns,
            rows,
            scalar,
        } => (column_stride(rows, scalar), Some(columns as u32)),
        TypeInner::Array {
            size: ArraySize::Constant(n),
            stride,
            ..
        } => (stride, Some(n.get())),
        TypeInner::Array {
            size: ArraySize::Dynamic,
            stride,
            ..
        } => (stride, None),
        ref other => return Err(unsupported_type(other)),
    })
}

/// The type a pointer type points to.
pub(crate) fn pointee<'a>(types: &'a Types, inner: &'a TypeInner) -> Option<Cow<'a, TypeInner>> {
    match *inner {
        TypeInner::Pointer { base, .. } => Some(Cow::Borrowed(&types[base].inner)),
        TypeInner::ValuePointer {
            size: Some(size),
            scalar,
            ..
        } => Some(Cow::Owned(TypeInner::Vector { size, scalar })),
        TypeInner::ValuePointer {
            size: None, scalar, ..
        } => Some(Cow::Owned(TypeInner::Scalar(scalar))),
        _ => None,
    }
}

/// The minimum binding size of a buffer of type `inner` (for a runtime-sized
/// array, its size with zero elements) and the runtime array's stride.
pub(crate) fn binding_size(types: &Types, inner: &TypeInner, sized: u32) -> (u32, Option<u32>) {
    match *inner {
        TypeInner::Array {
            size: ArraySize::Dynamic,
            stride,
            ..
        } => (0, Some(stride)),
        TypeInner::Struct { ref members, .. } => match members.last() {
            Some(last) => match types[last.ty].inner {
                TypeInner::Array {
                    size: ArraySize::Dynamic,
                    stride,
                    ..
                } => (last.offset, Some(stride)),
                _ => (sized, None),
            },
            None => (sized, None),
        },
        _ => (sized, None),
    }
}

/// The byte offset of the runtime-sized array in a buffer of type `inner`.
pub(crate) fn runtime_array_offset(types: &Types, inner: &TypeInner) -> Option<u32> {
    match *inner {
        TypeInner::Array {
            size: ArraySize::Dynamic,
            ..
        } => Some(0),
        TypeInner::Struct { ref members, .. } => {
            let last = members.last()?;
            matches!(
                types[last.ty].inner,
                TypeInner::Array {
                    size: ArraySize::Dynamic,
                    ..
                }
            )
            .then_some(last.offset)
        }
        _ => None,
    }
}

/// The memory layout of a value of type `inner`, as the checkers and the
/// debugger name addresses with it ([`MemType`]). Member names fall back to
/// their index when the struct has none.
pub(crate) fn mem_type(types: &Types, inner: &TypeInner) -> Result<MemType, Unsupported> {
    Ok(match *inner {
        TypeInner::Scalar(s) => MemType::Scalar(scalar_kind(s)?),
        TypeInner::Atomic(s) => MemType::Atomic(scalar_kind(s)?),
        TypeInner::Vector { size, scalar } => MemType::Vector {
            size: size as u8,
            kind: scalar_kind(scalar)?,
        },
        TypeInner::Matrix {
            columns,
            rows,
            scalar,
        } => MemType::Matrix {
            columns: columns as u8,
            rows: rows as u8,
            column_stride: column_stride(rows, scalar),
            kind: scalar_kind(scalar)?,
        },
        TypeInner::Array { base, size, stride } => MemType::Array {
            element: Box::new(mem_type(types, &types[base].inner)?),
            stride,
            len: match size {
                ArraySize::Constant(n) => Some(n.get()),
                _ => None,
            },
        },
        TypeInner::Struct { ref members, .. } => MemType::Struct {
            members: members
                .iter()
                .enumerate()
                .map(|(i, m)| {
                    Ok(MemVar {
                        name: m.name.clone().unwrap_or_else(|| i.to_string()),
                        offset: m.offset,
                        ty: mem_type(types, &types[m.ty].inner)?,
                    })
                })
                .collect::<Result<_, Unsupported>>()?,
        },
        ref other => return Err(unsupported_type(other)),
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The module and the type of the global named `name`.
    fn global_type(source: &str, name: &str) -> (naga::Module, naga::Handle<Type>) {
        let module = naga::front::wgsl::parse_str(source).expect("test WGSL parses");
        let ty = module
            .global_variables
            .iter()
            .find(|(_, g)| g.name.as_deref() == Some(name))
            .map(|(_, g)| g.ty)
            .expect("global exists");
        (module, ty)
    }

    const SOURCE: &str = "
        struct Light { dir: vec3<f32>, power: f32, color: vec3<f32>, m: mat3x3<f32>, k: mat2x2<f32> }
        struct Scene { count: u32, lights: array<Light, 2>, data: array<vec2<u32>> }
        @group(0) @binding(0) var<storage, read_write> scene: Scene;
        var<private> grid: array<array<f32, 3>, 4>;
    ";

    #[test]
    fn register_layout_flattens_in_order() {
        let (module, ty) = global_type(SOURCE, "scene");
        let TypeInner::Struct { ref members, .. } = module.types[ty].inner else {
            panic!()
        };
        let light = &module.types[members[1].ty].inner;
        let TypeInner::Array { base, .. } = *light else {
            panic!()
        };
        let light_inner = &module.types[base].inner;
        // 3 + 1 + 3 + 9 + 4 scalars.
        assert_eq!(reg_count(&module.types, light_inner), Ok(20));
        assert_eq!(reg_count(&module.types, light), Ok(40));
        assert_eq!(reg_member(&module.types, light_inner, 2), Ok(4));
        assert_eq!(reg_member(&module.types, light_inner, 4), Ok(16));
        assert_eq!(reg_member(&module.types, light, 1), Ok(20));
        let mut kinds = Vec::new();
        component_kinds(&module.types, light_inner, &mut kinds).unwrap();
        assert_eq!(kinds, vec![ScalarKind::Float; 20]);
        // A runtime-sized array has no register form.
        assert!(reg_count(&module.types, &module.types[ty].inner).is_err());
    }

    #[test]
    fn memory_layout_follows_wgsl_rules() {
        let (module, ty) = global_type(SOURCE, "scene");
        let inner = &module.types[ty].inner;
        let TypeInner::Struct { ref members, .. } = *inner else {
            panic!()
        };
        let TypeInner::Array { base, stride, .. } = module.types[members[1].ty].inner else {
            panic!()
        };
        // Light: dir@0 power@12 color@16 m@32 (3 columns of 16) k@80 (2 columns of 8): size 96.
        assert_eq!(stride, 96);
        let mut offsets = Vec::new();
        mem_offsets(&module.types, &module.types[base].inner, 0, &mut offsets).unwrap();
        assert_eq!(
            offsets,
            vec![0, 4, 8, 12, 16, 20, 24, 32, 36, 40, 48, 52, 56, 64, 68, 72, 80, 84, 88, 92]
        );
        // Scene: count@0, lights@16 (align 16), data@208.
        assert_eq!(mem_member(inner, 1), Ok(16));
        assert_eq!(binding_size(&module.types, inner, 0), (208, Some(8)));
        assert_eq!(runtime_array_offset(&module.types, inner), Some(208));
        assert_eq!(
            mem_indexing(&module.types[members[2].ty].inner),
            Ok((8, None))
        );
    }

    #[test]
    fn nested_arrays_index_shapes() {
        let (module, ty) = global_type(SOURCE, "grid");
        let inner = &module.types[ty].inner;
        assert_eq!(reg_indexing(&module.types, inner), Ok((3, 4)));
        let TypeInner::Array { base, .. } = *inner else {
            panic!()
        };
        assert_eq!(
            reg_indexing(&module.types, &module.types[base].inner),
            Ok((1, 3))
        );
    }

    #[test]
    fn f16_values_take_two_bytes_with_their_alignments() {
        let source = "
            enable f16;
            struct H { a: f16, v: vec3<f16>, m: mat2x3<f16>, n: mat3x2<f16>, c: u32 }
            @group(0) @binding(0) var<storage, read_write> h: H;
        ";
        let (module, ty) = global_type(source, "h");
        let inner = &module.types[ty].inner;
        let mut offsets = Vec::new();
        mem_offsets(&module.types, inner, 0, &mut offsets).unwrap();
        // a at 0; v at 8 (vec3<f16> is 8-aligned); m's columns 8 bytes
        // apart from 16; n's columns 4 bytes apart from 32; c at 44.
        assert_eq!(
            offsets,
            [0, 8, 10, 12, 16, 18, 20, 24, 26, 28, 32, 34, 36, 38, 40, 42, 44]
        );
        let mut kinds = Vec::new();
        component_kinds(&module.types, inner, &mut kinds).unwrap();
        assert_eq!(kinds[..16], [ScalarKind::Half; 16]);
        assert_eq!(kinds[16], ScalarKind::Uint);
        let TypeInner::Struct { ref members, .. } = *inner else {
            panic!()
        };
        let m = &module.types[members[2].ty].inner;
        assert_eq!(mem_member(m, 1), Ok(8));
        assert_eq!(mem_indexing(m), Ok((8, Some(2))));
        let v = &module.types[members[1].ty].inner;
        assert_eq!(mem_member(v, 2), Ok(4));
        assert_eq!(mem_indexing(v), Ok((2, Some(3))));
        // The debugger's view names the halves.
        let t = mem_type(&module.types, inner).unwrap();
        let mut name = String::from("h");
        t.describe(26, &mut name);
        assert_eq!(name, "h.m[1][1]");
        assert_eq!(t.scalar_at(42), Some(ScalarKind::Half));
        assert_eq!(t.scalar_at(44), Some(ScalarKind::Uint));
    }

    #[test]
    fn unsupported_scalars_are_named() {
        assert_eq!(scalar_kind(Scalar::F16), Ok(ScalarKind::Half));
        assert_eq!(scalar_kind(Scalar::F64), Err(Unsupported("f64".into())));
        assert_eq!(
            scalar_kind(Scalar::I64),
            Err(Unsupported("64-bit integers".into()))
        );
        assert_eq!(scalar_kind(Scalar::BOOL), Ok(ScalarKind::Bool));
    }
}
