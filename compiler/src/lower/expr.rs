//! Expressions: constants, composites, indexing of values, operators,
//! conversions.
//!
//! Operators follow WGSL: integer division and remainder by zero and
//! `i32::MIN / -1` are defined by the VM's `SDiv`/`SRem`/`UDiv`/`URem`,
//! shift counts are taken modulo 32 by the VM, float `%` is `FRem`
//! (`x - y * trunc(x / y)`). Vector-scalar operands splat the scalar.
//! `a > b` is `FLt(b, a)` (and likewise for the other orderings), so NaN
//! compares false. Matrix products are sums of `FMul`s in index order,
//! never fused.
//!
//! Operations on constants are folded at compile time when the compiler
//! computes exactly what the VM would (see `fold` in the parent module).

use super::{FnCtx, Lowered, Lowerer, Place, Result};
use crate::layout;
use naga::{
    BinaryOperator as Bo, Expression as E, Handle, Literal, MathFunction as Mf, TypeInner,
    UnaryOperator as Uo,
};
use wgsim_vm::bytecode::{Math1, Op, Reg, ScalarKind};

/// `x` rounded to the nearest `f16` (ties to even, overflow to infinity),
/// as an `f32`: what [`Math1::QuantizeToF16`] computes.
fn round_to_half(x: f32) -> f32 {
    half::f16::from_f32(x).to_f32()
}

/// Builtins whose result, on `f16` arguments, is always an `f16` already
/// (no rounding needed after computing them in `f32`).
fn exact_on_halves(fun: Mf) -> bool {
    matches!(
        fun,
        Mf::Abs
            | Mf::Min
            | Mf::Max
            | Mf::Clamp
            | Mf::Saturate
            | Mf::Sign
            | Mf::Floor
            | Mf::Ceil
            | Mf::Trunc
            | Mf::Round
    )
}

/// A scalar of a constant expression; abstract numbers are converted to the
/// concrete kind their use needs.
#[derive(Clone, Copy, Debug)]
enum ConstScalar {
    Bits(u32),
    Int(i64),
    Float(f64),
}

/// A binary operator on scalars: the instruction, and whether its operands
/// are swapped (`a > b` is `b < a`).
type BinaryOp = (MakeOp2, bool);

/// Builds a two-operand instruction `make(dst, a, b)`.
pub(super) type MakeOp2 = fn(Reg, Reg, Reg) -> Op;

/// `v[i]`, or `v[0]` when `v` is a splatted scalar.
pub(super) fn lane(v: &[Reg], i: usize) -> Option<Reg> {
    if v.len() == 1 {
        v.first().copied()
    } else {
        v.get(i).copied()
    }
}

impl<'a> Lowerer<'a> {
    // ---- types --------------------------------------------------------------

    /// The type of expression `h` of the current function.
    pub(super) fn type_of(&self, ctx: &FnCtx<'a>, h: Handle<E>) -> &'a TypeInner {
        let (info, module) = (ctx.info, self.module);
        info[h].ty.inner_with(&module.types)
    }

    /// How instructions treat the scalars of `h`'s type: `Float` for `f32`
    /// and `f16` alike (an `f16` register holds its `f32` value; results are
    /// rounded to `f16` where expressions are lowered, [`Self::round_halves`]).
    pub(super) fn kind_of(&self, ctx: &FnCtx<'a>, h: Handle<E>) -> Result<ScalarKind> {
        let inner = self.type_of(ctx, h);
        let scalar = match *inner {
            TypeInner::Atomic(s) => s,
            ref other => other
                .scalar()
                .ok_or_else(|| self.internal("expected a scalar, vector or matrix"))?,
        };
        match layout::scalar_kind(scalar).map_err(|e| self.layout_error(e))? {
            ScalarKind::Half => Ok(ScalarKind::Float),
            kind => Ok(kind),
        }
    }

    /// `v`, the value of `h` computed in `f32`, with its `f16` components
    /// rounded to `f16` (round to nearest even, overflow to infinity): each
    /// WGSL operator, conversion and builtin call on `f16` rounds its result
    /// once. For `+ - * /` and `sqrt` this is the correctly rounded `f16`
    /// result (`f32`'s 24 bits are at least 2 * 11 + 2, so the double
    /// rounding is innocuous); results that are always exact (`abs`, `min`,
    /// `floor`, ...) are left as they are.
    fn round_halves(&mut self, ctx: &FnCtx<'a>, h: Handle<E>, v: Vec<Reg>) -> Result<Vec<Reg>> {
        let kinds = self.kinds(ctx, h)?;
        if !kinds.contains(&ScalarKind::Half) {
            return Ok(v);
        }
        if kinds.len() != v.len() {
            return Err(self.internal("value does not match its type"));
        }
        v.iter()
            .zip(kinds)
            .map(|(&r, kind)| match kind {
                ScalarKind::Half => self.round_half(r),
                _ => Ok(r),
            })
            .collect()
    }

    /// `f32(f16(r))` into a fresh register.
    pub(super) fn round_half(&mut self, r: Reg) -> Result<Reg> {
        match self.const_value(r) {
            Some(bits) => self.konst(round_to_half(f32::from_bits(bits)).to_bits()),
            None => self.op1(
                |dst, a| Op::Math1 {
                    f: Math1::QuantizeToF16,
                    dst,
                    a,
                },
                r,
            ),
        }
    }

    /// The scalar kinds of the registers of `h`'s value.
    pub(super) fn kinds(&self, ctx: &FnCtx<'a>, h: Handle<E>) -> Result<Vec<ScalarKind>> {
        let mut kinds = Vec::new();
        layout::component_kinds(&self.module.types, self.type_of(ctx, h), &mut kinds)
            .map_err(|e| self.layout_error(e))?;
        Ok(kinds)
    }

    pub(super) fn reg_count(&self, inner: &TypeInner) -> Result<u32> {
        layout::reg_count(&self.module.types, inner).map_err(|e| self.layout_error(e))
    }

    // ---- lowering with caching ----------------------------------------------

    /// Lower `h` (or return it if already lowered). Expressions lowered on
    /// first use are cached only if they produced no code: a register
    /// computed under an inner mask must not be read under an outer one.
    pub(super) fn expr(&mut self, ctx: &mut FnCtx<'a>, h: Handle<E>) -> Result<Lowered> {
        if let Some(Some(v)) = ctx.values.get(h.index()) {
            return Ok(v.clone());
        }
        let before = self.code.len();
        let saved = self.enter_span(ctx.fun.expressions.get_span(h));
        let lowered = self.lower_expr(ctx, h);
        self.restore_span(saved);
        let lowered = lowered?;
        if self.code.len() == before {
            if let Some(slot) = ctx.values.get_mut(h.index()) {
                *slot = Some(lowered.clone());
            }
        }
        Ok(lowered)
    }

    /// Evaluate `h` at the `Emit` statement covering it.
    pub(super) fn emit_expr(&mut self, ctx: &mut FnCtx<'a>, h: Handle<E>) -> Result<()> {
        if matches!(ctx.values.get(h.index()), Some(Some(_))) {
            return Ok(());
        }
        let saved = self.enter_span(ctx.fun.expressions.get_span(h));
        let lowered = self.lower_expr(ctx, h);
        self.restore_span(saved);
        let lowered = lowered?;
        match (
            ctx.values.get_mut(h.index()),
            ctx.emitted_in.get_mut(h.index()),
        ) {
            (Some(slot), Some(block)) => {
                *slot = Some(lowered);
                *block = self.block_id;
                Ok(())
            }
            _ => Err(self.internal("expression handle out of range")),
        }
    }

    /// The registers of value `h`.
    pub(super) fn value(&mut self, ctx: &mut FnCtx<'a>, h: Handle<E>) -> Result<Vec<Reg>> {
        match self.expr(ctx, h)? {
            Lowered::Value(regs) => Ok(regs),
            Lowered::Pointer(_) => Err(self.internal("expected a value, found a pointer")),
            Lowered::Texture(_) | Lowered::Sampler(_) => {
                Err(self.internal("expected a value, found a texture or sampler"))
            }
        }
    }

    /// The register of scalar value `h`.
    pub(super) fn scalar(&mut self, ctx: &mut FnCtx<'a>, h: Handle<E>) -> Result<Reg> {
        match self.value(ctx, h)?[..] {
            [r] => Ok(r),
            _ => Err(self.internal("expected a scalar value")),
        }
    }

    /// The place pointer `h` designates.
    pub(super) fn pointer(&mut self, ctx: &mut FnCtx<'a>, h: Handle<E>) -> Result<Place> {
        match self.expr(ctx, h)? {
            Lowered::Pointer(place) => Ok(place),
            Lowered::Value(_) => Err(self.internal("expected a pointer, found a value")),
            Lowered::Texture(_) | Lowered::Sampler(_) => {
                Err(self.internal("expected a pointer, found a texture or sampler"))
            }
        }
    }

    fn lower_expr(&mut self, ctx: &mut FnCtx<'a>, h: Handle<E>) -> Result<Lowered> {
        let (fun, module) = (ctx.fun, self.module);
        let value = |v: Vec<Reg>| Ok(Lowered::Value(v));
        match fun.expressions[h] {
            E::Literal(lit) => value(vec![self.literal(lit)?]),
            E::Constant(c) => {
                let kinds = self.kinds(ctx, h)?;
                value(self.constant(module.constants[c].init, &kinds)?)
            }
            E::Override(_) => {
                Err(self.internal("override expression left after override processing"))
            }
            E::ZeroValue(ty) => {
                let n = self.reg_count(&module.types[ty].inner)?;
                let zero = self.konst(0)?;
                value(vec![zero; n as usize])
            }
            E::Compose { ref components, .. } => {
                let mut regs = Vec::new();
                for &c in components {
                    regs.extend(self.value(ctx, c)?);
                }
                value(regs)
            }
            E::Access { base, index } => self.access(ctx, base, index),
            E::AccessIndex { base, index } => self.access_index(ctx, h, base, index),
            E::Splat { size, value: v } => {
                let r = self.scalar(ctx, v)?;
                value(vec![r; size as usize])
            }
            E::Swizzle {
                size,
                vector,
                pattern,
            } => {
                let v = self.value(ctx, vector)?;
                let mut out = Vec::with_capacity(size as usize);
                for &c in &pattern[..size as usize] {
                    out.push(
                        *v.get(c as usize)
                            .ok_or_else(|| self.internal("swizzle out of range"))?,
                    );
                }
                value(out)
            }
            E::FunctionArgument(i) => ctx
                .args
                .get(i as usize)
                .cloned()
                .ok_or_else(|| self.internal("function argument out of range")),
            E::GlobalVariable(g) => match self.handle_global(g) {
                Some(handle) => Ok(handle),
                None => self.global(g).map(Lowered::Pointer),
            },
            E::LocalVariable(l) => match ctx.locals.get(l.index()) {
                Some(&base) => Ok(Lowered::Pointer(Place::Regs { base, index: None })),
                None => Err(self.internal("local variable without registers")),
            },
            E::Load { pointer } => value(self.load(ctx, h, pointer)?),
            E::ImageSample { .. } => value(self.image_sample(ctx, h)?),
            E::ImageLoad { .. } => value(self.image_load(ctx, h)?),
            E::ImageQuery { image, query } => value(self.image_query(ctx, h, image, query)?),
            E::Unary { op, expr } => value(self.unary(ctx, op, expr)?),
            E::Binary { op, left, right } => {
                let v = self.binary(ctx, op, left, right)?;
                value(self.round_halves(ctx, h, v)?)
            }
            E::Select {
                condition,
                accept,
                reject,
            } => value(self.select(ctx, condition, accept, reject)?),
            E::Derivative { axis, ctrl, expr } => value(self.derivative(ctx, axis, ctrl, expr)?),
            E::Relational { fun, argument } => value(self.relational(ctx, fun, argument)?),
            E::Math {
                fun,
                arg,
                arg1,
                arg2,
                arg3,
            } => {
                let v = self.math(ctx, fun, arg, [arg1, arg2, arg3])?;
                if exact_on_halves(fun) {
                    value(v)
                } else {
                    value(self.round_halves(ctx, h, v)?)
                }
            }
            E::As {
                expr,
                convert: Some(_),
                ..
            } => {
                let v = self.convert(ctx, h, expr, true)?;
                value(self.round_halves(ctx, h, v)?)
            }
            E::As {
                expr,
                convert: None,
                ..
            } => value(self.convert(ctx, h, expr, false)?),
            E::CallResult(_) | E::AtomicResult { .. } | E::WorkGroupUniformLoadResult { .. } => {
                Err(self.internal("result expression used before its statement"))
            }
            E::ArrayLength(pointer) => value(vec![self.array_length(ctx, pointer)?]),
            E::RayQueryVertexPositions { .. }
            | E::RayQueryProceedResult
            | E::RayQueryGetIntersection { .. } => Err(self.unsupported("ray queries")),
            E::SubgroupBallotResult | E::SubgroupOperationResult { .. } => {
                Err(self.internal("a subgroup result before its statement"))
            }
            E::CooperativeLoad { .. } | E::CooperativeMultiplyAdd { .. } => {
                Err(self.unsupported("cooperative matrices"))
            }
        }
    }

    // ---- constants ----------------------------------------------------------

    fn literal_bits(&self, lit: Literal) -> Result<u32> {
        Ok(match lit {
            Literal::F32(v) => v.to_bits(),
            Literal::U32(v) => v,
            Literal::I32(v) => v as u32,
            Literal::Bool(v) => v as u32,
            // naga concretises abstract literals in function bodies.
            Literal::AbstractInt(v) => v as u32,
            Literal::AbstractFloat(v) => (v as f32).to_bits(),
            Literal::F16(v) => v.to_f32().to_bits(),
            Literal::F64(_) => return Err(self.unsupported("f64")),
            Literal::I64(_) | Literal::U64(_) => return Err(self.unsupported("64-bit integers")),
            Literal::I16(_) | Literal::U16(_) => return Err(self.unsupported("16-bit integers")),
        })
    }

    pub(super) fn literal(&mut self, lit: Literal) -> Result<Reg> {
        let bits = self.literal_bits(lit)?;
        self.konst(bits)
    }

    /// The constant registers of global (constant) expression `init`, whose
    /// scalars have `kinds`.
    pub(super) fn constant(&mut self, init: Handle<E>, kinds: &[ScalarKind]) -> Result<Vec<Reg>> {
        let mut scalars = Vec::new();
        self.const_scalars(init, &mut scalars)?;
        if scalars.len() != kinds.len() {
            return Err(self.internal("constant has the wrong number of components"));
        }
        let mut out = Vec::with_capacity(kinds.len());
        for (s, &kind) in scalars.into_iter().zip(kinds) {
            let bits = match s {
                ConstScalar::Bits(b) => b,
                ConstScalar::Int(i) => match kind {
                    ScalarKind::Float => (i as f32).to_bits(),
                    ScalarKind::Half => half::f16::from_f64(i as f64).to_f32().to_bits(),
                    ScalarKind::Bool => (i != 0) as u32,
                    ScalarKind::Sint | ScalarKind::Uint => i as u32,
                },
                ConstScalar::Float(f) => match kind {
                    ScalarKind::Float => (f as f32).to_bits(),
                    ScalarKind::Half => half::f16::from_f64(f).to_f32().to_bits(),
                    ScalarKind::Bool => (f != 0.0) as u32,
                    ScalarKind::Sint => f as i32 as u32,
                    ScalarKind::Uint => f as u32,
                },
            };
            out.push(self.konst(bits)?);
        }
        Ok(out)
    }

    fn const_scalars(&self, h: Handle<E>, out: &mut Vec<ConstScalar>) -> Result<()> {
        let module = self.module;
        match module.global_expressions[h] {
            E::Literal(Literal::AbstractInt(i)) => out.push(ConstScalar::Int(i)),
            E::Literal(Literal::AbstractFloat(f)) => out.push(ConstScalar::Float(f)),
            E::Literal(lit) => out.push(ConstScalar::Bits(self.literal_bits(lit)?)),
            E::Constant(c) => self.const_scalars(module.constants[c].init, out)?,
            E::ZeroValue(ty) => {
                let n = self.reg_count(&module.types[ty].inner)?;
                out.extend(std::iter::repeat_n(ConstScalar::Bits(0), n as usize));
            }
            E::Compose { ref components, .. } => {
                for &c in components {
                    self.const_scalars(c, out)?;
                }
            }
            E::Splat { size, value } => {
                let mut one = Vec::new();
                self.const_scalars(value, &mut one)?;
                for _ in 0..size as usize {
                    out.extend_from_slice(&one);
                }
            }
            _ => return Err(self.internal("constant expression was not evaluated")),
        }
        Ok(())
    }

    // ---- composites -----------------------------------------------------------

    fn access(
        &mut self,
        ctx: &mut FnCtx<'a>,
        base: Handle<E>,
        index: Handle<E>,
    ) -> Result<Lowered> {
        let module = self.module;
        let base_ty = self.type_of(ctx, base);
        let lowered = self.expr(ctx, base)?;
        let idx = self.scalar(ctx, index)?;
        match lowered {
            Lowered::Pointer(place) => {
                let pointee = layout::pointee(&module.types, base_ty)
                    .ok_or_else(|| self.internal("Access through a non-pointer"))?;
                Ok(Lowered::Pointer(self.index_place(place, &pointee, idx)?))
            }
            Lowered::Value(regs) => {
                self.last_copy = None;
                let element = self.index_value(&regs, base_ty, idx)?;
                // `index_value` may have copied `base` to consecutive
                // registers: reuse the copy where it is valid (same mask).
                if let Some(first) = self.last_copy.take() {
                    if ctx.emitted_in.get(base.index()) == Some(&self.block_id) {
                        let copy = (0..regs.len() as u32).map(|i| first.offset(i)).collect();
                        ctx.values[base.index()] = Some(Lowered::Value(copy));
                    }
                }
                Ok(Lowered::Value(element))
            }
            Lowered::Texture(_) | Lowered::Sampler(_) => Err(self.unsupported("binding arrays")),
        }
    }

    fn access_index(
        &mut self,
        ctx: &mut FnCtx<'a>,
        h: Handle<E>,
        base: Handle<E>,
        index: u32,
    ) -> Result<Lowered> {
        let module = self.module;
        let base_ty = self.type_of(ctx, base);
        match self.expr(ctx, base)? {
            Lowered::Pointer(place) => {
                let pointee = layout::pointee(&module.types, base_ty)
                    .ok_or_else(|| self.internal("AccessIndex through a non-pointer"))?;
                Ok(Lowered::Pointer(self.member_place(place, &pointee, index)?))
            }
            Lowered::Value(regs) => {
                let offset = layout::reg_member(&module.types, base_ty, index)
                    .map_err(|e| self.layout_error(e))? as usize;
                let n = self.reg_count(self.type_of(ctx, h))? as usize;
                match regs.get(offset..offset + n) {
                    Some(part) => Ok(Lowered::Value(part.to_vec())),
                    None => Err(self.internal("AccessIndex out of range")),
                }
            }
            Lowered::Texture(_) | Lowered::Sampler(_) => Err(self.unsupported("binding arrays")),
        }
    }

    /// Element `idx` (clamped) of a vector, matrix or array value.
    fn index_value(&mut self, regs: &[Reg], ty: &TypeInner, idx: Reg) -> Result<Vec<Reg>> {
        let (stride, len) =
            layout::reg_indexing(&self.module.types, ty).map_err(|e| self.layout_error(e))?;
        if let Some(c) = self.const_value(idx) {
            let first = (c.min(len - 1) * stride) as usize;
            return match regs.get(first..first + stride as usize) {
                Some(part) => Ok(part.to_vec()),
                None => Err(self.internal("constant index out of range")),
            };
        }
        if self.check_bounds {
            let n = self.konst(len)?;
            self.check_index(idx, n, true)?;
        }
        let base = self.contiguous(regs)?;
        if Some(&base) != regs.first() {
            self.last_copy = Some(base);
        }
        let dst = self.alloc_value(stride)?;
        for (c, &d) in dst.iter().enumerate() {
            self.emit(Op::LoadIdx {
                dst: d,
                base: base.offset(c as u32),
                index: idx,
                stride,
                len,
            });
        }
        Ok(dst)
    }

    // ---- operators ------------------------------------------------------------

    fn unary(&mut self, ctx: &mut FnCtx<'a>, op: Uo, expr: Handle<E>) -> Result<Vec<Reg>> {
        let kind = self.kind_of(ctx, expr)?;
        let v = self.value(ctx, expr)?;
        let make: fn(Reg, Reg) -> Op = match (op, kind) {
            (Uo::Negate, ScalarKind::Float) => |dst, a| Op::FNeg { dst, a },
            (Uo::Negate, _) => |dst, a| Op::INeg { dst, a },
            (Uo::LogicalNot, _) | (Uo::BitwiseNot, ScalarKind::Bool) => {
                |dst, a| Op::BoolNot { dst, a }
            }
            (Uo::BitwiseNot, _) => |dst, a| Op::Not { dst, a },
        };
        v.iter().map(|&a| self.op1(make, a)).collect()
    }

    fn binary_op(&self, op: Bo, kind: ScalarKind) -> Result<BinaryOp> {
        use ScalarKind::{Bool, Float, Sint, Uint};
        let direct = |make: fn(Reg, Reg, Reg) -> Op| Ok((make, false));
        let swapped = |make: fn(Reg, Reg, Reg) -> Op| Ok((make, true));
        let kind = if kind == ScalarKind::Half {
            Float
        } else {
            kind
        };
        match (op, kind) {
            (Bo::Add, Float) => direct(|dst, a, b| Op::FAdd { dst, a, b }),
            (Bo::Add, _) => direct(|dst, a, b| Op::IAdd { dst, a, b }),
            (Bo::Subtract, Float) => direct(|dst, a, b| Op::FSub { dst, a, b }),
            (Bo::Subtract, _) => direct(|dst, a, b| Op::ISub { dst, a, b }),
            (Bo::Multiply, Float) => direct(|dst, a, b| Op::FMul { dst, a, b }),
            (Bo::Multiply, _) => direct(|dst, a, b| Op::IMul { dst, a, b }),
            (Bo::Divide, Float) => direct(|dst, a, b| Op::FDiv { dst, a, b }),
            (Bo::Divide, Sint) => direct(|dst, a, b| Op::SDiv { dst, a, b }),
            (Bo::Divide, Uint) => direct(|dst, a, b| Op::UDiv { dst, a, b }),
            (Bo::Modulo, Float) => direct(|dst, a, b| Op::FRem { dst, a, b }),
            (Bo::Modulo, Sint) => direct(|dst, a, b| Op::SRem { dst, a, b }),
            (Bo::Modulo, Uint) => direct(|dst, a, b| Op::URem { dst, a, b }),
            (Bo::Equal, Float) => direct(|dst, a, b| Op::FEq { dst, a, b }),
            (Bo::Equal, _) => direct(|dst, a, b| Op::IEq { dst, a, b }),
            (Bo::NotEqual, Float) => direct(|dst, a, b| Op::FNe { dst, a, b }),
            (Bo::NotEqual, _) => direct(|dst, a, b| Op::INe { dst, a, b }),
            (Bo::Less, Float) => direct(|dst, a, b| Op::FLt { dst, a, b }),
            (Bo::Less, Sint) => direct(|dst, a, b| Op::SLt { dst, a, b }),
            (Bo::Less, Uint) => direct(|dst, a, b| Op::ULt { dst, a, b }),
            (Bo::LessEqual, Float) => direct(|dst, a, b| Op::FLe { dst, a, b }),
            (Bo::LessEqual, Sint) => direct(|dst, a, b| Op::SLe { dst, a, b }),
            (Bo::LessEqual, Uint) => direct(|dst, a, b| Op::ULe { dst, a, b }),
            (Bo::Greater, Float) => swapped(|dst, a, b| Op::FLt { dst, a, b }),
            (Bo::Greater, Sint) => swapped(|dst, a, b| Op::SLt { dst, a, b }),
            (Bo::Greater, Uint) => swapped(|dst, a, b| Op::ULt { dst, a, b }),
            (Bo::GreaterEqual, Float) => swapped(|dst, a, b| Op::FLe { dst, a, b }),
            (Bo::GreaterEqual, Sint) => swapped(|dst, a, b| Op::SLe { dst, a, b }),
            (Bo::GreaterEqual, Uint) => swapped(|dst, a, b| Op::ULe { dst, a, b }),
            (Bo::And | Bo::LogicalAnd, _) => direct(|dst, a, b| Op::And { dst, a, b }),
            (Bo::InclusiveOr | Bo::LogicalOr, _) => direct(|dst, a, b| Op::Or { dst, a, b }),
            (Bo::ExclusiveOr, _) => direct(|dst, a, b| Op::Xor { dst, a, b }),
            (Bo::ShiftLeft, _) => direct(|dst, a, b| Op::Shl { dst, a, b }),
            (Bo::ShiftRight, Sint) => direct(|dst, a, b| Op::ShrS { dst, a, b }),
            (Bo::ShiftRight, _) => direct(|dst, a, b| Op::ShrU { dst, a, b }),
            (op, Bool) => Err(self.internal(format!("{op:?} on booleans"))),
            (_, ScalarKind::Half) => Err(self.internal("f16 operands were made Float")),
        }
    }

    /// Component-wise `op` with scalar operands splatted.
    pub(super) fn componentwise(
        &mut self,
        op: Bo,
        kind: ScalarKind,
        a: &[Reg],
        b: &[Reg],
    ) -> Result<Vec<Reg>> {
        let (make, swap) = self.binary_op(op, kind)?;
        let n = a.len().max(b.len());
        let mut out = Vec::with_capacity(n);
        for i in 0..n {
            let (Some(x), Some(y)) = (lane(a, i), lane(b, i)) else {
                return Err(self.internal("operand sizes differ"));
            };
            let (x, y) = if swap { (y, x) } else { (x, y) };
            out.push(self.op2(make, x, y)?);
        }
        Ok(out)
    }

    fn binary(
        &mut self,
        ctx: &mut FnCtx<'a>,
        op: Bo,
        left: Handle<E>,
        right: Handle<E>,
    ) -> Result<Vec<Reg>> {
        let (lt, rt) = (self.type_of(ctx, left), self.type_of(ctx, right));
        let a = self.value(ctx, left)?;
        let b = self.value(ctx, right)?;
        if op == Bo::Multiply {
            match (lt, rt) {
                (
                    &TypeInner::Matrix {
                        columns: k,
                        rows: r,
                        ..
                    },
                    &TypeInner::Matrix { columns: c, .. },
                ) => {
                    return self.mat_mat(&a, &b, r as usize, k as usize, c as usize);
                }
                (&TypeInner::Matrix { columns, rows, .. }, &TypeInner::Vector { .. }) => {
                    return self.mat_vec(&a, &b, rows as usize, columns as usize);
                }
                (&TypeInner::Vector { .. }, &TypeInner::Matrix { columns, rows, .. }) => {
                    return self.vec_mat(&a, &b, rows as usize, columns as usize);
                }
                _ => {}
            }
        }
        let kind = self.kind_of(ctx, left)?;
        self.componentwise(op, kind, &a, &b)
    }

    /// `sum_i a[i] * b[i]` over `pairs`, in order, with `FMul`/`FAdd`.
    fn sum_of_products(&mut self, pairs: impl IntoIterator<Item = (Reg, Reg)>) -> Result<Reg> {
        let mut acc = None;
        for (x, y) in pairs {
            let p = self.op2(|dst, a, b| Op::FMul { dst, a, b }, x, y)?;
            acc = Some(match acc {
                None => p,
                Some(s) => self.op2(|dst, a, b| Op::FAdd { dst, a, b }, s, p)?,
            });
        }
        acc.ok_or_else(|| self.internal("empty product"))
    }

    /// `m * v` for a matrix of `columns` columns and `rows` rows.
    fn mat_vec(&mut self, m: &[Reg], v: &[Reg], rows: usize, columns: usize) -> Result<Vec<Reg>> {
        if m.len() != rows * columns || v.len() != columns {
            return Err(self.internal("matrix-vector sizes"));
        }
        let dst = self.alloc_value(rows as u32)?;
        for (r, &d) in dst.iter().enumerate() {
            let sum = self.sum_of_products((0..columns).map(|c| (m[c * rows + r], v[c])))?;
            self.place(sum, d);
        }
        Ok(dst)
    }

    /// `v * m`: component `c` is `dot(v, m[c])`.
    fn vec_mat(&mut self, v: &[Reg], m: &[Reg], rows: usize, columns: usize) -> Result<Vec<Reg>> {
        if m.len() != rows * columns || v.len() != rows {
            return Err(self.internal("vector-matrix sizes"));
        }
        let dst = self.alloc_value(columns as u32)?;
        for (c, &d) in dst.iter().enumerate() {
            let sum = self.sum_of_products((0..rows).map(|r| (v[r], m[c * rows + r])))?;
            self.place(sum, d);
        }
        Ok(dst)
    }

    /// `a * b` for `a` with `k` columns of `rows` rows and `b` with
    /// `columns` columns of `k` rows.
    fn mat_mat(
        &mut self,
        a: &[Reg],
        b: &[Reg],
        rows: usize,
        k: usize,
        columns: usize,
    ) -> Result<Vec<Reg>> {
        if a.len() != rows * k || b.len() != k * columns {
            return Err(self.internal("matrix-matrix sizes"));
        }
        let dst = self.alloc_value((rows * columns) as u32)?;
        for c in 0..columns {
            for r in 0..rows {
                let sum = self.sum_of_products((0..k).map(|i| (a[i * rows + r], b[c * k + i])))?;
                self.place(sum, dst[c * rows + r]);
            }
        }
        Ok(dst)
    }

    fn select(
        &mut self,
        ctx: &mut FnCtx<'a>,
        condition: Handle<E>,
        accept: Handle<E>,
        reject: Handle<E>,
    ) -> Result<Vec<Reg>> {
        let c = self.value(ctx, condition)?;
        let t = self.value(ctx, accept)?;
        let f = self.value(ctx, reject)?;
        let mut out = Vec::with_capacity(t.len());
        for (i, (&tv, &fv)) in t.iter().zip(&f).enumerate() {
            let cond = lane(&c, i).ok_or_else(|| self.internal("select condition size"))?;
            out.push(match self.const_value(cond) {
                Some(bits) => {
                    if bits != 0 {
                        tv
                    } else {
                        fv
                    }
                }
                None => {
                    let dst = self.alloc(1)?;
                    self.emit(Op::Select {
                        dst,
                        cond,
                        t: tv,
                        f: fv,
                    });
                    dst
                }
            });
        }
        Ok(out)
    }

    /// Value conversions (`convert`; the caller rounds `f16` results) and
    /// bitcasts.
    fn convert(
        &mut self,
        ctx: &mut FnCtx<'a>,
        h: Handle<E>,
        expr: Handle<E>,
        convert: bool,
    ) -> Result<Vec<Reg>> {
        let from = self.kind_of(ctx, expr)?;
        // Checks that the result type is supported.
        let result_kinds = self.kinds(ctx, h)?;
        let v = self.value(ctx, expr)?;
        if !convert {
            // (naga 30 types `bitcast` between `vec2<f16>` and 32-bit
            // scalars component by component and rejects it: every bitcast
            // it accepts keeps the number of components.)
            return if v.len() == result_kinds.len() {
                Ok(v)
            } else {
                Err(self.internal("bitcast changes the number of components"))
            };
        }
        let to = match result_kinds.first() {
            Some(ScalarKind::Half) => ScalarKind::Float,
            Some(&kind) => kind,
            None => return Err(self.internal("conversion to an empty type")),
        };
        v.iter()
            .map(|&a| self.convert_scalar(a, from, to))
            .collect()
    }

    pub(super) fn convert_scalar(
        &mut self,
        a: Reg,
        from: ScalarKind,
        to: ScalarKind,
    ) -> Result<Reg> {
        use ScalarKind::{Bool, Float, Sint, Uint};
        Ok(match (from, to) {
            (Float, Sint) => self.op1(|dst, a| Op::F2S { dst, a }, a)?,
            (Float, Uint) => self.op1(|dst, a| Op::F2U { dst, a }, a)?,
            (Sint, Float) => self.op1(|dst, a| Op::S2F { dst, a }, a)?,
            (Uint, Float) => self.op1(|dst, a| Op::U2F { dst, a }, a)?,
            // bool(x) is x != 0 (true for NaN, false for -0.0).
            (Float, Bool) => {
                let zero = self.konst_f32(0.0)?;
                self.op2(|dst, a, b| Op::FNe { dst, a, b }, a, zero)?
            }
            (Sint | Uint, Bool) => {
                let zero = self.konst(0)?;
                self.op2(|dst, a, b| Op::INe { dst, a, b }, a, zero)?
            }
            (Bool, Float) => {
                let (one, zero) = (self.konst_f32(1.0)?, self.konst_f32(0.0)?);
                let dst = self.alloc(1)?;
                self.emit(Op::Select {
                    dst,
                    cond: a,
                    t: one,
                    f: zero,
                });
                dst
            }
            // Same bits: i32 <-> u32, and bool -> integer (0 or 1).
            _ => a,
        })
    }
}
