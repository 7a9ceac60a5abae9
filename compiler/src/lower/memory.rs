//! Pointers, loads, stores and atomics.
//!
//! A pointer is a compile-time [`Place`]. In registers (function and
//! private `var`s) `AccessIndex` moves the base register and `Access` adds a
//! dynamic index; nested dynamic indices are folded into one flat index,
//! each clamped first, so that one `LoadIdx`/`StoreIdx` per scalar does the
//! access (`Restrict` policy). In memory (uniform, storage, workgroup)
//! `AccessIndex` adds to the static byte offset and `Access` adds
//! `min(index, len - 1) * stride` to a per-lane address register
//! (`Restrict`) for fixed-size arrays. A runtime-sized array's index is
//! clamped to `arrayLength` (computed once in the prologue) instead: an
//! index past the end then addresses the first byte after the buffer, so
//! the load reads zero and the store is skipped (`ReadZeroSkipWrite`, what
//! lavapipe gives through Vulkan's robust buffer access), and the address
//! cannot wrap around into the buffer.

use super::{FnCtx, Lowerer, Place, RegIndex, Result};
use crate::layout;
use naga::{AddressSpace, AtomicFunction, Expression as E, Handle, TypeInner};
use wgsim_vm::bytecode::{AtomicOp, Barrier, Op, Reg, ScalarKind};

impl<'a> Lowerer<'a> {
    /// The place of global variable `g`.
    pub(super) fn global(&self, g: Handle<naga::GlobalVariable>) -> Result<Place> {
        if let Some(&place) = self.globals.get(&g) {
            return Ok(place);
        }
        let module = self.module;
        let var = &module.global_variables[g];
        Err(match var.space {
            AddressSpace::Handle => match module.types[var.ty].inner {
                TypeInner::Image {
                    class: naga::ImageClass::External,
                    ..
                } => self.unsupported("external textures"),
                TypeInner::Image { .. } => self.internal("texture without a slot"),
                TypeInner::Sampler { .. } => self.internal("sampler without a slot"),
                TypeInner::AccelerationStructure { .. } => {
                    self.unsupported("acceleration structures")
                }
                TypeInner::BindingArray { .. } => self.unsupported("binding arrays"),
                _ => self.unsupported("handle types"),
            },
            AddressSpace::Immediate => self.unsupported("immediate data (push constants)"),
            AddressSpace::TaskPayload => self.unsupported("task payloads"),
            AddressSpace::RayPayload | AddressSpace::IncomingRayPayload => {
                self.unsupported("ray payloads")
            }
            _ => self.internal(format!(
                "global `{}` has no place",
                var.name.as_deref().unwrap_or("?")
            )),
        })
    }

    /// With `--check bounds`: check `idx < len` where the access is
    /// (the current span), before robust access clamps it.
    pub(super) fn check_index(&mut self, idx: Reg, len: Reg, clamped: bool) -> Result<()> {
        if !self.check_bounds {
            return Ok(());
        }
        let site = self.bounds_site(clamped, None)?;
        self.emit(Op::CheckBounds {
            index: idx,
            len,
            site,
        });
        Ok(())
    }

    /// A new bounds site for the access at the current span: its index.
    pub(super) fn bounds_site(
        &mut self,
        clamped: bool,
        operand: Option<wgsim_vm::bytecode::TexelOperand>,
    ) -> Result<u32> {
        let mut range = self.span.to_range().unwrap_or(0..0);
        if operand.is_some() {
            range.end = call_end(self.source, range.end);
        }
        let text = match self.source.get(range) {
            Some(t) if !t.trim().is_empty() => t.split_whitespace().collect::<Vec<_>>().join(" "),
            _ => "an indexed access".to_string(),
        };
        let site = u32::try_from(self.bounds.len())
            .map_err(|_| self.unsupported("more than 2^32 checked accesses"))?;
        self.bounds.push(wgsim_vm::bytecode::BoundsSite {
            text,
            clamped,
            operand,
        });
        Ok(site)
    }

    /// `place[idx]` for a place holding a value of type `ty`.
    pub(super) fn index_place(&mut self, place: Place, ty: &TypeInner, idx: Reg) -> Result<Place> {
        match place {
            Place::Regs { base, index } => {
                let (stride, len) = layout::reg_indexing(&self.module.types, ty)
                    .map_err(|e| self.layout_error(e))?;
                if self.check_bounds && self.const_value(idx).is_none() {
                    let n = self.konst(len)?;
                    self.check_index(idx, n, true)?;
                }
                if let Some(c) = self.const_value(idx) {
                    return Ok(Place::Regs {
                        base: base.offset(c.min(len - 1) * stride),
                        index,
                    });
                }
                let index = match index {
                    None => RegIndex {
                        reg: idx,
                        stride,
                        len,
                    },
                    Some(outer) => self.fold_index(outer, idx, stride, len)?,
                };
                Ok(Place::Regs {
                    base,
                    index: Some(index),
                })
            }
            Place::Mem { mem, addr, offset } => {
                let (stride, len) = layout::mem_indexing(ty).map_err(|e| self.layout_error(e))?;
                let last = match len {
                    Some(n) => {
                        if let Some(c) = self.const_value(idx) {
                            return Ok(Place::Mem {
                                mem,
                                addr,
                                offset: self.add_offset(offset, c.min(n - 1) * stride)?,
                            });
                        }
                        if self.check_bounds {
                            let len = self.konst(n)?;
                            self.check_index(idx, len, true)?;
                        }
                        self.konst(n - 1)?
                    }
                    None => match self.runtime_arrays.get(&mem) {
                        // Clamped to one past the end: the access is out of
                        // bounds, so it reads zero and the write is skipped,
                        // as Vulkan's robust buffer access does on lavapipe.
                        Some(array) => {
                            let len = array.len;
                            self.check_index(idx, len, false)?;
                            len
                        }
                        None => return Err(self.internal("runtime-sized array without a length")),
                    },
                };
                let clamped = self.op2(|dst, a, b| Op::UMin { dst, a, b }, idx, last)?;
                let stride = self.konst(stride)?;
                let scaled = self.op2(|dst, a, b| Op::IMul { dst, a, b }, clamped, stride)?;
                let addr = match addr {
                    Some(a) => self.op2(|dst, a, b| Op::IAdd { dst, a, b }, a, scaled)?,
                    None => scaled,
                };
                Ok(Place::Mem {
                    mem,
                    addr: Some(addr),
                    offset,
                })
            }
        }
    }

    /// Fold a dynamic index `idx` into elements of `stride` registers (`len`
    /// of them) inside the elements of an outer dynamic index: one flat
    /// index, both parts clamped.
    fn fold_index(&mut self, outer: RegIndex, idx: Reg, stride: u32, len: u32) -> Result<RegIndex> {
        let outer_last = self.konst(outer.len - 1)?;
        let outer_clamped = self.op2(|dst, a, b| Op::UMin { dst, a, b }, outer.reg, outer_last)?;
        let inner_last = self.konst(len - 1)?;
        let inner_clamped = self.op2(|dst, a, b| Op::UMin { dst, a, b }, idx, inner_last)?;
        let (outer_scale, inner_scale, flat_stride) =
            if stride > 0 && outer.stride.is_multiple_of(stride) {
                (outer.stride / stride, 1, stride)
            } else {
                (outer.stride, stride, 1)
            };
        let scale = |this: &mut Self, r: Reg, k: u32| -> Result<Reg> {
            if k == 1 {
                return Ok(r);
            }
            let k = this.konst(k)?;
            this.op2(|dst, a, b| Op::IMul { dst, a, b }, r, k)
        };
        let o = scale(self, outer_clamped, outer_scale)?;
        let i = scale(self, inner_clamped, inner_scale)?;
        let flat = self.op2(|dst, a, b| Op::IAdd { dst, a, b }, o, i)?;
        // The largest flat index, plus one.
        let len = (outer.len - 1) * outer_scale + (len - 1) * inner_scale + 1;
        Ok(RegIndex {
            reg: flat,
            stride: flat_stride,
            len,
        })
    }

    /// `place.member` (struct member, or constant element / component).
    pub(super) fn member_place(
        &mut self,
        place: Place,
        ty: &TypeInner,
        index: u32,
    ) -> Result<Place> {
        match place {
            Place::Regs {
                base,
                index: dynamic,
            } => {
                let offset = layout::reg_member(&self.module.types, ty, index)
                    .map_err(|e| self.layout_error(e))?;
                Ok(Place::Regs {
                    base: base.offset(offset),
                    index: dynamic,
                })
            }
            Place::Mem { mem, addr, offset } => {
                let delta = layout::mem_member(ty, index).map_err(|e| self.layout_error(e))?;
                Ok(Place::Mem {
                    mem,
                    addr,
                    offset: self.add_offset(offset, delta)?,
                })
            }
        }
    }

    /// A static byte offset plus `delta`, within 4 GiB.
    fn add_offset(&self, offset: u32, delta: u32) -> Result<u32> {
        offset
            .checked_add(delta)
            .ok_or_else(|| self.unsupported("memory offsets beyond 4 GiB"))
    }

    /// The type pointer `h` points to.
    fn pointee_of(&self, ctx: &FnCtx<'a>, h: Handle<E>) -> Result<std::borrow::Cow<'a, TypeInner>> {
        let module = self.module;
        layout::pointee(&module.types, self.type_of(ctx, h))
            .ok_or_else(|| self.internal("expected a pointer type"))
    }

    /// `Load` expression `h`: a copy, or the variable's own registers when
    /// no store can intervene before the value's last use.
    pub(super) fn load(
        &mut self,
        ctx: &mut FnCtx<'a>,
        h: Handle<E>,
        pointer: Handle<E>,
    ) -> Result<Vec<Reg>> {
        let ty = self.pointee_of(ctx, pointer)?;
        let place = self.pointer(ctx, pointer)?;
        if let Place::Regs { base, index: None } = place {
            if ctx.shareable.get(h.index()).copied().unwrap_or(false) {
                let n = self.reg_count(&ty)?;
                return Ok((0..n).map(|i| base.offset(i)).collect());
            }
        }
        self.load_place(place, &ty)
    }

    /// The byte offset (from `base`) and kind of each scalar of a value of
    /// type `ty` in memory, in register order.
    fn mem_scalars(&self, ty: &TypeInner, base: u32) -> Result<(Vec<u32>, Vec<ScalarKind>)> {
        let (mut offsets, mut kinds) = (Vec::new(), Vec::new());
        layout::mem_offsets(&self.module.types, ty, base, &mut offsets)
            .and_then(|()| layout::component_kinds(&self.module.types, ty, &mut kinds))
            .map_err(|e| self.layout_error(e))?;
        if offsets.len() != kinds.len() {
            return Err(self.internal("memory layout and kinds differ"));
        }
        Ok((offsets, kinds))
    }

    /// Copy the value of type `ty` at `place` into fresh registers.
    pub(super) fn load_place(&mut self, place: Place, ty: &TypeInner) -> Result<Vec<Reg>> {
        match place {
            Place::Regs { base, index } => {
                let n = self.reg_count(ty)?;
                let dst = self.alloc_value(n)?;
                for (c, &d) in dst.iter().enumerate() {
                    let src = base.offset(c as u32);
                    self.emit(match index {
                        None => Op::Mov { dst: d, src },
                        Some(ix) => Op::LoadIdx {
                            dst: d,
                            base: src,
                            index: ix.reg,
                            stride: ix.stride,
                            len: ix.len,
                        },
                    });
                }
                Ok(dst)
            }
            Place::Mem { mem, addr, offset } => {
                let addr = match addr {
                    Some(a) => a,
                    None => self.konst(0)?,
                };
                if let TypeInner::Atomic(_) = *ty {
                    let (dst, zero) = (self.alloc(1)?, self.konst(0)?);
                    self.emit(Op::Atomic {
                        op: AtomicOp::Load,
                        dst,
                        mem,
                        addr,
                        offset,
                        value: zero,
                    });
                    return Ok(vec![dst]);
                }
                let (offsets, kinds) = self.mem_scalars(ty, offset)?;
                let dst = self.alloc_value(offsets.len() as u32)?;
                for ((&d, &offset), &kind) in dst.iter().zip(&offsets).zip(&kinds) {
                    self.emit(match kind {
                        ScalarKind::Half => Op::LoadF16 {
                            dst: d,
                            mem,
                            addr,
                            offset,
                        },
                        _ => Op::Load {
                            dst: d,
                            mem,
                            addr,
                            offset,
                        },
                    });
                }
                Ok(dst)
            }
        }
    }

    pub(super) fn store(
        &mut self,
        ctx: &mut FnCtx<'a>,
        pointer: Handle<E>,
        value: Handle<E>,
    ) -> Result<()> {
        let ty = self.pointee_of(ctx, pointer)?;
        let place = self.pointer(ctx, pointer)?;
        let v = self.value(ctx, value)?;
        // A store to the function's own `var` at its top level may write
        // every lane ([`Lowerer::at_top_level`]): a plain `Mov`, which the
        // peephole can then fold into the instruction computing the value.
        let every_lane = self.at_top_level(ctx) && own_local(ctx.fun, pointer);
        self.store_place(place, &ty, &v, every_lane)
    }

    /// Store `v` (a value of type `ty`) to `place`, in the active lanes
    /// (in every lane of registers when `every_lane`).
    fn store_place(
        &mut self,
        place: Place,
        ty: &TypeInner,
        v: &[Reg],
        every_lane: bool,
    ) -> Result<()> {
        match place {
            Place::Regs { base, index } => {
                for (c, &src) in v.iter().enumerate() {
                    let dst = base.offset(c as u32);
                    self.emit(match index {
                        None if every_lane => Op::Mov { dst, src },
                        None => Op::MovMasked { dst, src },
                        Some(ix) => Op::StoreIdx {
                            base: dst,
                            index: ix.reg,
                            stride: ix.stride,
                            len: ix.len,
                            src,
                        },
                    });
                }
            }
            Place::Mem { mem, addr, offset } => {
                let addr = match addr {
                    Some(a) => a,
                    None => self.konst(0)?,
                };
                if let TypeInner::Atomic(_) = *ty {
                    let (&value, dst) = (
                        v.first()
                            .ok_or_else(|| self.internal("empty atomic store"))?,
                        self.alloc(1)?,
                    );
                    self.emit(Op::Atomic {
                        op: AtomicOp::Store,
                        dst,
                        mem,
                        addr,
                        offset,
                        value,
                    });
                    return Ok(());
                }
                let (offsets, kinds) = self.mem_scalars(ty, offset)?;
                if offsets.len() != v.len() {
                    return Err(self.internal("stored value does not match its pointer's type"));
                }
                for ((&src, &offset), &kind) in v.iter().zip(&offsets).zip(&kinds) {
                    self.emit(match kind {
                        ScalarKind::Half => Op::StoreF16 {
                            mem,
                            addr,
                            offset,
                            src,
                        },
                        _ => Op::Store {
                            mem,
                            addr,
                            offset,
                            src,
                        },
                    });
                }
            }
        }
        Ok(())
    }

    /// `Statement::Atomic`.
    pub(super) fn atomic(
        &mut self,
        ctx: &mut FnCtx<'a>,
        pointer: Handle<E>,
        fun: &AtomicFunction,
        value: Handle<E>,
        result: Option<Handle<E>>,
    ) -> Result<()> {
        let ty = self.pointee_of(ctx, pointer)?;
        let TypeInner::Atomic(scalar) = *ty else {
            return Err(self.internal("atomic on a non-atomic type"));
        };
        let kind = match layout::scalar_kind(scalar).map_err(|e| self.layout_error(e))? {
            ScalarKind::Float => return Err(self.unsupported("f32 atomics")),
            kind => kind,
        };
        let Place::Mem { mem, addr, offset } = self.pointer(ctx, pointer)? else {
            return Err(self.internal("atomic outside memory"));
        };
        let addr = match addr {
            Some(a) => a,
            None => self.konst(0)?,
        };
        let v = self.scalar(ctx, value)?;
        let signed = kind == ScalarKind::Sint;
        let dst = match *fun {
            AtomicFunction::Exchange { compare: Some(cmp) } => {
                let cmp = self.scalar(ctx, cmp)?;
                let dst = self.alloc(2)?;
                self.emit(Op::AtomicCmpXchg {
                    dst,
                    mem,
                    addr,
                    offset,
                    cmp,
                    value: v,
                });
                vec![dst, dst.offset(1)]
            }
            ref f => {
                let op = match *f {
                    AtomicFunction::Add => AtomicOp::Add,
                    AtomicFunction::Subtract => AtomicOp::Sub,
                    AtomicFunction::And => AtomicOp::And,
                    AtomicFunction::ExclusiveOr => AtomicOp::Xor,
                    AtomicFunction::InclusiveOr => AtomicOp::Or,
                    AtomicFunction::Min if signed => AtomicOp::SMin,
                    AtomicFunction::Min => AtomicOp::UMin,
                    AtomicFunction::Max if signed => AtomicOp::SMax,
                    AtomicFunction::Max => AtomicOp::UMax,
                    AtomicFunction::Exchange { .. } => AtomicOp::Exchange,
                };
                let dst = self.alloc(1)?;
                self.emit(Op::Atomic {
                    op,
                    dst,
                    mem,
                    addr,
                    offset,
                    value: v,
                });
                vec![dst]
            }
        };
        if let Some(r) = result {
            self.bind(ctx, r, dst)?;
        }
        Ok(())
    }

    /// `workgroupUniformLoad(p)`: barrier, load, barrier.
    pub(super) fn workgroup_uniform_load(
        &mut self,
        ctx: &mut FnCtx<'a>,
        pointer: Handle<E>,
        result: Handle<E>,
    ) -> Result<()> {
        self.emit(Op::Barrier {
            kind: Barrier::Workgroup,
        });
        let ty = self.pointee_of(ctx, pointer)?;
        let place = self.pointer(ctx, pointer)?;
        let v = self.load_place(place, &ty)?;
        self.emit(Op::Barrier {
            kind: Barrier::Workgroup,
        });
        self.bind(ctx, result, v)
    }

    /// `arrayLength(p)`: computed once in the prologue.
    pub(super) fn array_length(&mut self, ctx: &mut FnCtx<'a>, pointer: Handle<E>) -> Result<Reg> {
        match self.pointer(ctx, pointer)? {
            Place::Mem { mem, .. } => match self.runtime_arrays.get(&mem) {
                Some(array) => Ok(array.len),
                None => Err(self.internal("arrayLength of a buffer without a runtime-sized array")),
            },
            Place::Regs { .. } => Err(self.internal("arrayLength of a register array")),
        }
    }

    /// Give result expression `h` (of a call, atomic, ...) its registers.
    pub(super) fn bind(&mut self, ctx: &mut FnCtx<'a>, h: Handle<E>, regs: Vec<Reg>) -> Result<()> {
        match ctx.values.get_mut(h.index()) {
            Some(slot) => *slot = Some(super::Lowered::Value(regs)),
            None => return Err(self.internal("result expression out of range")),
        }
        if let Some(name) = ctx.fun.named_expressions.get(&h) {
            self.declare_let(ctx, h, name.clone())?;
        }
        Ok(())
    }
}

/// Whether `pointer` is (a component of) one of `fun`'s own local
/// variables, not a pointer argument into a caller's.
fn own_local(fun: &naga::Function, mut pointer: Handle<E>) -> bool {
    loop {
        match fun.expressions[pointer] {
            E::LocalVariable(_) => return true,
            E::AccessIndex { base, .. } | E::Access { base, .. } => pointer = base,
            _ => return false,
        }
    }
}

/// Where a call whose name ends at `end` of `source` ends: past the
/// parenthesis closing its arguments (a texture built-in's span names only
/// the function); `end` itself when no argument list follows.
fn call_end(source: &str, end: usize) -> usize {
    let Some(rest) = source.get(end..) else {
        return end;
    };
    let open = rest.len() - rest.trim_start().len();
    if !rest[open..].starts_with('(') {
        return end;
    }
    let mut depth = 0usize;
    for (i, c) in rest.char_indices().skip_while(|&(i, _)| i < open) {
        match c {
            '(' => depth += 1,
            ')' => {
                depth -= 1;
                if depth == 0 {
                    return end + i + 1;
                }
            }
            _ => {}
        }
    }
    end
}

#[cfg(test)]
mod tests {
    #[test]
    fn a_call_ends_past_its_closing_parenthesis() {
        let src = "x = textureLoad(t, f(a, (b)), 0) + 1;";
        let end = "x = textureLoad".len();
        assert_eq!(
            &src[4..super::call_end(src, end)],
            "textureLoad(t, f(a, (b)), 0)"
        );
        assert_eq!(super::call_end(src, 1), 1, "no argument list");
        assert_eq!(super::call_end("f(a", 1), 1, "unclosed");
    }
}
