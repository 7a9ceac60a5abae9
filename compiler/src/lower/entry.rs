//! The entry point: stage inputs and outputs, bound memories and the
//! prologue.
//!
//! **Memories.** Every uniform or storage buffer the entry point uses gets a
//! [`MemorySlot`] (sorted by group and binding); all its workgroup
//! variables share one more slot, each at an offset aligned as the naga
//! `Layouter` says. The runtime zero-fills workgroup memory.
//!
//! **Prologue.** Private variables and the entry function's locals are
//! initialised with `Mov`s at the start (the VM loads constant registers
//! once per warp, not once per run, so initial values of `var`s cannot be
//! preloaded). The length of every runtime-sized array is computed once
//! with `ArrayLength`.
//!
//! **Textures and samplers** get a slot each (see `image`).
//!
//! **Inputs and outputs.** One [`IoSlot`] per argument or struct member with
//! a `@builtin` or `@location`; the runtime fills input registers before the
//! run and reads output registers after it.

use super::{FnCtx, Lowered, Lowerer, Place, Result, RuntimeArray};
use crate::layout;
use naga::{AddressSpace, Binding, Handle, Span, TypeInner};
use wgsim_vm::bytecode::{
    BuiltIn, FunctionInfo, Interpolation, IoBinding, IoSlot, Mem, MemVar, MemoryKind, MemorySlot,
    Op, Program, Reg, Sampling, ScalarKind, Stage,
};

impl<'a> Lowerer<'a> {
    pub(super) fn entry_point(mut self, index: usize) -> Result<Program> {
        let (module, info) = (self.module, self.info);
        let Some(ep) = module.entry_points.get(index) else {
            return Err(self.internal("entry point index out of range"));
        };
        let ep_info = info.get_entry_point(index);
        let fun = &ep.function;
        // naga keeps no span for an entry point: point at its `fn`.
        let span = self
            .source
            .find(&format!("fn {}", ep.name))
            .map_or(Span::UNDEFINED, |at| {
                Span::new(at as u32, (at + 3 + ep.name.len()) as u32)
            });
        self.enter_span(span);
        let stage = match ep.stage {
            naga::ShaderStage::Vertex => Stage::Vertex,
            naga::ShaderStage::Fragment => Stage::Fragment,
            naga::ShaderStage::Compute => Stage::Compute,
            other => return Err(self.unsupported(format!("{other:?} shaders"))),
        };
        let workgroup_size = if stage == Stage::Compute {
            ep.workgroup_size
        } else {
            [1, 1, 1]
        };
        self.functions.push(FunctionInfo {
            name: ep.name.clone(),
        });

        // Known before lowering: it changes how `discard` lowers.
        self.uses_derivatives = super::image::needs_quads(module, fun, stage == Stage::Fragment);
        // WGSL allows subgroup operations in compute and fragment shaders.
        if stage == Stage::Vertex && super::image::uses_subgroups(module, fun) {
            return Err(self.error(format!(
                "entry point `{}`: subgroup operations are not allowed in vertex shaders \
                 (WGSL allows them in compute and fragment shaders only)",
                ep.name
            )));
        }
        // Private variables are in scope for the whole program.
        self.open_scope();
        self.globals_and_memories(ep_info)?;

        let mut inputs = Vec::new();
        let mut args = Vec::with_capacity(fun.arguments.len());
        for arg in &fun.arguments {
            let n = self.reg_count(&module.types[arg.ty].inner)?;
            let first = self.alloc(n)?;
            self.io_slots(
                arg.binding.as_ref(),
                arg.name.as_deref(),
                arg.ty,
                first,
                &mut inputs,
            )?;
            // The pipeline hands `f16` inputs over as `f32` (an attribute's
            // value, an interpolated varying): rounded here, once.
            let mut kinds = Vec::new();
            layout::component_kinds(&module.types, &module.types[arg.ty].inner, &mut kinds)
                .map_err(|e| self.layout_error(e))?;
            let mut value = Vec::with_capacity(n as usize);
            for (i, kind) in (0..n).zip(kinds) {
                value.push(match kind {
                    ScalarKind::Half => self.round_half(first.offset(i))?,
                    _ => first.offset(i),
                });
            }
            args.push(Lowered::Value(value));
        }
        let mut outputs = Vec::new();
        let result = match fun.result {
            Some(ref r) => {
                let n = self.reg_count(&module.types[r.ty].inner)?;
                let first = self.alloc(n)?;
                self.io_slots(r.binding.as_ref(), None, r.ty, first, &mut outputs)?;
                (0..n).map(|i| first.offset(i)).collect()
            }
            None => Vec::new(),
        };

        let mut ctx = FnCtx::new(module, info, fun, ep_info, 0, args, result);
        self.open_scope();
        self.declare_arguments(&ctx)?;
        self.init_locals(&mut ctx)?;
        self.push_region();
        self.enter_body(&mut ctx);
        self.block(&mut ctx, &fun.body, true)?;
        self.check_size()?;
        let end = self.emit(Op::End);
        self.pop_region(end);
        self.close_scope_at(end + 1);
        self.close_scope_at(end + 1);
        self.finish(ep.name.clone(), stage, workgroup_size, inputs, outputs)
    }

    fn close_scope_at(&mut self, end: usize) {
        for index in self.scopes.pop().unwrap_or_default() {
            self.vars[index].scope.end = end as u32;
        }
    }

    /// Places for the global variables the entry point uses; memory slots;
    /// the prologue's private variable initialisation and array lengths.
    fn globals_and_memories(&mut self, ep_info: &'a naga::valid::FunctionInfo) -> Result<()> {
        use naga::common::wgsl::TypeContext;
        let module = self.module;
        let mut layouter = naga::proc::Layouter::default();
        layouter
            .update(module.to_ctx())
            .map_err(|e| self.internal(format!("layout: {e}")))?;
        let mut bound = Vec::new();
        let mut workgroup = Vec::new();
        let mut handles = Vec::new();
        for (h, var) in module.global_variables.iter() {
            if ep_info[h].is_empty() {
                continue;
            }
            match var.space {
                AddressSpace::Private => {
                    let saved = self.enter_span(module.global_variables.get_span(h));
                    let init = self.private_var(h);
                    self.restore_span(saved);
                    init?;
                }
                AddressSpace::WorkGroup => workgroup.push(h),
                AddressSpace::Uniform | AddressSpace::Storage { .. } | AddressSpace::Immediate => {
                    bound.push(h)
                }
                AddressSpace::Handle => handles.push(h),
                // Errors where they are used: textures, push constants, ...
                _ => {}
            }
        }
        let by_binding = |&h: &Handle<naga::GlobalVariable>| {
            module.global_variables[h]
                .binding
                .as_ref()
                .map(|b| (b.group, b.binding))
        };
        bound.sort_by_key(by_binding);
        handles.sort_by_key(by_binding);
        self.texture_bindings(&handles)?;
        for h in bound {
            let var = &module.global_variables[h];
            let saved = self.enter_span(module.global_variables.get_span(h));
            let mem = self.next_mem()?;
            let kind = match var.space {
                AddressSpace::Uniform => MemoryKind::Uniform,
                AddressSpace::Storage { access } => MemoryKind::Storage {
                    read_only: !access.contains(naga::StorageAccess::STORE),
                },
                AddressSpace::Immediate => MemoryKind::Immediate,
                _ => MemoryKind::Uniform,
            };
            let inner = &module.types[var.ty].inner;
            let (min_size, runtime_stride) =
                layout::binding_size(&module.types, inner, layouter[var.ty].size);
            let name = var.name.clone().unwrap_or_default();
            // A type the compiler cannot lower is an error where it is
            // used; unused, the binding is only left unnamed.
            let ty = layout::mem_type(&module.types, inner).ok();
            self.memories.push(MemorySlot {
                kind,
                binding: match kind {
                    MemoryKind::Immediate => Some(wgsim_vm::bytecode::IMMEDIATE_DATA),
                    _ => var.binding.as_ref().map(|b| (b.group, b.binding)),
                },
                min_size,
                runtime_stride,
                name: name.clone(),
                type_name: module.to_ctx().type_to_string(var.ty),
                vars: ty
                    .map(|ty| MemVar {
                        name,
                        offset: 0,
                        ty,
                    })
                    .into_iter()
                    .collect(),
            });
            self.globals.insert(
                h,
                Place::Mem {
                    mem,
                    addr: None,
                    offset: 0,
                },
            );
            if let (Some(stride), Some(offset)) = (
                runtime_stride,
                layout::runtime_array_offset(&module.types, inner),
            ) {
                let len = self.alloc(1)?;
                self.emit(Op::ArrayLength {
                    dst: len,
                    mem,
                    offset,
                    stride,
                });
                self.runtime_arrays.insert(mem, RuntimeArray { len });
            }
            self.restore_span(saved);
        }
        if !workgroup.is_empty() {
            let mem = self.next_mem()?;
            let mut size = 0u32;
            let (mut names, mut types, mut vars) = (Vec::new(), Vec::new(), Vec::new());
            for h in workgroup {
                let var = &module.global_variables[h];
                let l = layouter[var.ty];
                let offset = l.alignment.round_up(size);
                size = offset
                    .checked_add(l.size)
                    .ok_or_else(|| self.unsupported("workgroup memory over 4 GiB"))?;
                self.globals.insert(
                    h,
                    Place::Mem {
                        mem,
                        addr: None,
                        offset,
                    },
                );
                let name = var.name.clone().unwrap_or_default();
                if let Ok(ty) = layout::mem_type(&module.types, &module.types[var.ty].inner) {
                    vars.push(MemVar {
                        name: name.clone(),
                        offset,
                        ty,
                    });
                }
                names.push(name);
                types.push(module.to_ctx().type_to_string(var.ty));
            }
            self.memories.push(MemorySlot {
                kind: MemoryKind::Workgroup,
                binding: None,
                min_size: size,
                runtime_stride: None,
                name: names.join(", "),
                type_name: types.join(", "),
                vars,
            });
        }
        Ok(())
    }

    fn next_mem(&self) -> Result<Mem> {
        u16::try_from(self.memories.len())
            .map(Mem)
            .map_err(|_| self.unsupported("more than 65535 bindings"))
    }

    /// Registers and initialisation for `var<private>` `h`.
    fn private_var(&mut self, h: Handle<naga::GlobalVariable>) -> Result<()> {
        let module = self.module;
        let var = &module.global_variables[h];
        let inner = &module.types[var.ty].inner;
        let n = self.reg_count(inner)?;
        let base = self.alloc(n)?;
        let init = match var.init {
            Some(init) => {
                let mut kinds = Vec::new();
                layout::component_kinds(&module.types, inner, &mut kinds)
                    .map_err(|e| self.layout_error(e))?;
                self.constant(init, &kinds)?
            }
            None => vec![self.konst(0)?; n as usize],
        };
        for (i, &src) in init.iter().enumerate() {
            self.emit(Op::Mov {
                dst: base.offset(i as u32),
                src,
            });
        }
        self.mark_var(base, n);
        self.globals.insert(h, Place::Regs { base, index: None });
        if let Some(ref name) = var.name {
            use naga::common::wgsl::TypeContext;
            let mut kinds = Vec::new();
            layout::component_kinds(&module.types, inner, &mut kinds)
                .map_err(|e| self.layout_error(e))?;
            let type_name = module.to_ctx().type_to_string(var.ty);
            self.declare(0, name.clone(), type_name, kinds, base);
            if let Some(var) = self.vars.last_mut() {
                var.module_scope = true;
            }
        }
        Ok(())
    }

    /// The IO slots of an entry point argument or result of type `ty` in
    /// registers from `first`: itself if it has a binding, else one per
    /// member of its struct.
    fn io_slots(
        &mut self,
        binding: Option<&Binding>,
        name: Option<&str>,
        ty: Handle<naga::Type>,
        first: Reg,
        out: &mut Vec<IoSlot>,
    ) -> Result<()> {
        let module = self.module;
        if let Some(b) = binding {
            let slot = self.io_slot(b, name.unwrap_or(""), ty, first)?;
            out.push(slot);
            return Ok(());
        }
        let TypeInner::Struct { ref members, .. } = module.types[ty].inner else {
            return Err(self.internal("entry point input or output without a binding"));
        };
        for (i, m) in members.iter().enumerate() {
            let offset = layout::reg_member(&module.types, &module.types[ty].inner, i as u32)
                .map_err(|e| self.layout_error(e))?;
            let Some(ref b) = m.binding else {
                return Err(self.internal("entry point struct member without a binding"));
            };
            let slot = self.io_slot(
                b,
                m.name.as_deref().unwrap_or(""),
                m.ty,
                first.offset(offset),
            )?;
            out.push(slot);
        }
        Ok(())
    }

    fn io_slot(
        &self,
        binding: &Binding,
        name: &str,
        ty: Handle<naga::Type>,
        first: Reg,
    ) -> Result<IoSlot> {
        let module = self.module;
        let inner = &module.types[ty].inner;
        let components = self.reg_count(inner)?;
        let mut kinds = Vec::new();
        layout::component_kinds(&module.types, inner, &mut kinds)
            .map_err(|e| self.layout_error(e))?;
        let kind = kinds.first().copied().unwrap_or(ScalarKind::Float);
        let (binding, interpolation, sampling) = match *binding {
            Binding::BuiltIn(b) => (
                IoBinding::BuiltIn(self.builtin(b)?),
                Interpolation::default(),
                Sampling::default(),
            ),
            // `@location(0) @blend_src(1)`: dual-source blending's second colour.
            Binding::Location {
                blend_src: Some(1), ..
            } => (
                IoBinding::SecondBlendSource,
                Interpolation::default(),
                Sampling::default(),
            ),
            Binding::Location {
                location,
                interpolation,
                sampling,
                ..
            } => {
                let interpolation = match interpolation {
                    None if kind.is_float() => Interpolation::Perspective,
                    None => Interpolation::Flat,
                    Some(naga::Interpolation::Perspective) => Interpolation::Perspective,
                    Some(naga::Interpolation::Linear) => Interpolation::Linear,
                    Some(naga::Interpolation::Flat) => Interpolation::Flat,
                    Some(other) => return Err(self.unsupported(format!("interpolation {other:?}"))),
                };
                let sampling = match sampling {
                    None | Some(naga::Sampling::Center) => Sampling::Center,
                    Some(naga::Sampling::Centroid) => Sampling::Centroid,
                    Some(naga::Sampling::Sample) => Sampling::Sample,
                    Some(naga::Sampling::First) => Sampling::First,
                    Some(naga::Sampling::Either) => Sampling::Either,
                };
                (IoBinding::Location(location), interpolation, sampling)
            }
        };
        Ok(IoSlot {
            binding,
            first,
            components,
            kind,
            interpolation,
            sampling,
            name: name.to_string(),
        })
    }

    fn builtin(&self, b: naga::BuiltIn) -> Result<BuiltIn> {
        use naga::BuiltIn as N;
        Ok(match b {
            N::Position { .. } => BuiltIn::Position,
            N::VertexIndex => BuiltIn::VertexIndex,
            N::InstanceIndex => BuiltIn::InstanceIndex,
            N::FrontFacing => BuiltIn::FrontFacing,
            N::FragDepth => BuiltIn::FragDepth,
            N::SampleIndex => BuiltIn::SampleIndex,
            N::SampleMask => BuiltIn::SampleMask,
            N::GlobalInvocationId => BuiltIn::GlobalInvocationId,
            N::LocalInvocationId => BuiltIn::LocalInvocationId,
            N::LocalInvocationIndex => BuiltIn::LocalInvocationIndex,
            N::WorkGroupId => BuiltIn::WorkgroupId,
            N::NumWorkGroups => BuiltIn::NumWorkgroups,
            N::PrimitiveIndex => BuiltIn::PrimitiveIndex,
            N::SubgroupSize => BuiltIn::SubgroupSize,
            N::SubgroupInvocationId => BuiltIn::SubgroupInvocationId,
            N::SubgroupId => BuiltIn::SubgroupId,
            N::NumSubgroups => BuiltIn::NumSubgroups,
            N::ClipDistances => BuiltIn::ClipDistances,
            other => return Err(self.unsupported(format!("builtin `{}`", builtin_name(other)))),
        })
    }
}

/// The WGSL spelling of a builtin we do not support.
fn builtin_name(b: naga::BuiltIn) -> String {
    use naga::BuiltIn as N;
    match b {
        N::ViewIndex => "view_index".into(),
        N::DrawIndex => "draw_index".into(),
        N::Barycentric { .. } => "barycentric".into(),
        other => format!("{other:?}"),
    }
}
