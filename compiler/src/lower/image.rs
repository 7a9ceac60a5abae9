//! Textures, samplers and derivatives.
//!
//! **Bindings.** Every texture and sampler global the entry point uses gets
//! a [`TextureSlot`] / [`SamplerSlot`] (sorted by group and binding); an
//! expression naming one lowers to [`Lowered::Texture`] / [`Lowered::Sampler`],
//! which inlined calls pass through like pointers.
//!
//! **Image instructions.** `textureSample*`, `textureLoad`, `textureStore`
//! and the queries become one [`Op::Image`] each, its operands in
//! [`Program::image_ops`](wgsim_vm::bytecode::Program::image_ops); vector
//! operands are made consecutive, results are fresh consecutive registers
//! (4, or 1 for depth textures). The level of detail:
//!
//! ```text
//! textureSample, textureSampleCompare   Implicit { bias: None }   (quad gradients)
//! textureSampleBias                     Implicit { bias }
//! textureSampleLevel                    Level (integer levels of depth textures: converted to f32)
//! textureSampleCompareLevel             Level 0.0
//! textureSampleGrad                     Gradient { ddx, ddy }
//! textureSampleBaseClampToEdge          Level 0.0, coordinates clamped first
//! ```
//!
//! `textureSampleBaseClampToEdge` clamps each coordinate to
//! `[0.5 / size, 1 - 0.5 / size]` of level 0 (a `textureDimensions` query,
//! then `max`/`min`), so the texture unit sees an ordinary level-0 sample.
//!
//! Integer operands keep their WGSL type: the request says whether the
//! coordinates (and the array layer of a sample) are signed, and a load's
//! level, layer and sample index are passed as they are (a negative `i32`
//! and a `u32` past the end are both out of range either way).
//!
//! **Derivatives.** `dpdx*`/`dpdy*` are one [`Op::Deriv`] per component;
//! plain `dpdx`/`dpdy` are the coarse variants; `fwidth*(e)` is
//! `abs(dpdx*(e)) + abs(dpdy*(e))` of the same variant.
//!
//! **Quads.** A program whose entry point or any callee uses a derivative
//! or implicit-LOD sampling is marked `uses_derivatives` before lowering
//! starts, since it changes how `discard` lowers (it demotes to a helper
//! instead of leaving, see `stmt`).

use super::{FnCtx, Lowered, Lowerer, Result};
use naga::{
    DerivativeAxis, DerivativeControl, Expression as E, Handle, ImageClass as NagaClass,
    SampleLevel, Statement as S, TypeInner,
};
use std::collections::HashSet;
use wgsim_vm::bytecode::{
    DerivAxis, ImageOp, ImageQuery, Op, Reg, SampleLod, ScalarKind, TexelAxis,
};
use wgsim_vm::texture::{ImageClass, ImageDim, SamplerSlot, StorageFormat, TextureSlot};

impl<'a> Lowerer<'a> {
    // ---- bindings -----------------------------------------------------------

    /// Slots for the texture and sampler globals `handles` (already sorted by
    /// binding). Binding arrays and external textures are left without a
    /// slot: they are reported where they are used.
    pub(super) fn texture_bindings(
        &mut self,
        handles: &[Handle<naga::GlobalVariable>],
    ) -> Result<()> {
        use naga::common::wgsl::TypeContext;
        let module = self.module;
        for &h in handles {
            let var = &module.global_variables[h];
            let saved = self.enter_span(module.global_variables.get_span(h));
            let binding = var
                .binding
                .as_ref()
                .map_or((0, 0), |b| (b.group, b.binding));
            let name = var.name.clone().unwrap_or_default();
            let lowered = match module.types[var.ty].inner {
                TypeInner::Image {
                    dim,
                    arrayed,
                    class,
                } => match self.image_class(class) {
                    Ok(Some(class)) => {
                        let dim = match dim {
                            naga::ImageDimension::D1 => ImageDim::D1,
                            naga::ImageDimension::D2 => ImageDim::D2,
                            naga::ImageDimension::D3 => ImageDim::D3,
                            naga::ImageDimension::Cube => ImageDim::Cube,
                        };
                        self.textures.push(TextureSlot {
                            binding,
                            dim,
                            arrayed,
                            class,
                            name,
                            type_name: module.to_ctx().type_to_string(var.ty),
                        });
                        Ok(Some(Lowered::Texture(self.textures.len() as u32 - 1)))
                    }
                    Ok(None) => Ok(None),
                    Err(e) => Err(e),
                },
                TypeInner::Sampler { comparison } => {
                    self.samplers.push(SamplerSlot {
                        binding,
                        comparison,
                        name,
                    });
                    Ok(Some(Lowered::Sampler(self.samplers.len() as u32 - 1)))
                }
                _ => Ok(None),
            };
            self.restore_span(saved);
            if let Some(lowered) = lowered? {
                self.handles.insert(h, lowered);
            }
        }
        Ok(())
    }

    /// wgsim's form of a naga image class (`None`: external textures,
    /// reported where used).
    fn image_class(&self, class: NagaClass) -> Result<Option<ImageClass>> {
        Ok(Some(match class {
            NagaClass::Sampled { kind, multi } => ImageClass::Sampled {
                kind: match kind {
                    naga::ScalarKind::Sint => ScalarKind::Sint,
                    naga::ScalarKind::Uint => ScalarKind::Uint,
                    naga::ScalarKind::Float => ScalarKind::Float,
                    other => return Err(self.unsupported(format!("{other:?} textures"))),
                },
                multisampled: multi,
            },
            NagaClass::Depth { multi } => ImageClass::Depth {
                multisampled: multi,
            },
            NagaClass::External => return Ok(None),
            NagaClass::Storage { format, access } => ImageClass::Storage {
                format: self.storage_format(format)?,
                read: access.contains(naga::StorageAccess::LOAD),
                write: access.contains(naga::StorageAccess::STORE),
            },
        }))
    }

    fn storage_format(&self, format: naga::StorageFormat) -> Result<StorageFormat> {
        use naga::StorageFormat as N;
        Ok(match format {
            N::Rgba8Unorm => StorageFormat::Rgba8Unorm,
            N::Rgba8Snorm => StorageFormat::Rgba8Snorm,
            N::Rgba8Uint => StorageFormat::Rgba8Uint,
            N::Rgba8Sint => StorageFormat::Rgba8Sint,
            N::Rgba16Uint => StorageFormat::Rgba16Uint,
            N::Rgba16Sint => StorageFormat::Rgba16Sint,
            N::Rgba16Float => StorageFormat::Rgba16Float,
            N::R32Uint => StorageFormat::R32Uint,
            N::R32Sint => StorageFormat::R32Sint,
            N::R32Float => StorageFormat::R32Float,
            N::Rg32Uint => StorageFormat::Rg32Uint,
            N::Rg32Sint => StorageFormat::Rg32Sint,
            N::Rg32Float => StorageFormat::Rg32Float,
            N::Rgba32Uint => StorageFormat::Rgba32Uint,
            N::Rgba32Sint => StorageFormat::Rgba32Sint,
            N::Rgba32Float => StorageFormat::Rgba32Float,
            N::Bgra8Unorm => StorageFormat::Bgra8Unorm,
            other => return Err(self.unsupported(format!("storage texture format {other:?}"))),
        })
    }

    /// The lowered form of texture or sampler global `g`, if it has a slot.
    pub(super) fn handle_global(&self, g: Handle<naga::GlobalVariable>) -> Option<Lowered> {
        self.handles.get(&g).cloned()
    }

    /// The texture index of image expression `h`.
    fn texture(&mut self, ctx: &mut FnCtx<'a>, h: Handle<E>) -> Result<(u32, TextureSlot)> {
        match self.expr(ctx, h)? {
            Lowered::Texture(t) => match self.textures.get(t as usize) {
                Some(slot) => Ok((t, slot.clone())),
                None => Err(self.internal("texture without a slot")),
            },
            _ => Err(self.internal("expected a texture")),
        }
    }

    /// The sampler index of sampler expression `h`.
    fn sampler(&mut self, ctx: &mut FnCtx<'a>, h: Handle<E>) -> Result<u32> {
        match self.expr(ctx, h)? {
            Lowered::Sampler(s) => Ok(s),
            _ => Err(self.internal("expected a sampler")),
        }
    }

    /// Append `image` to the program's image ops and emit its instruction.
    fn push_image(&mut self, image: ImageOp) -> Result<()> {
        let index = u32::try_from(self.image_ops.len())
            .map_err(|_| self.unsupported("more than 2^32 texture instructions"))?;
        let (regs, nregs) = image.reg_window();
        self.image_ops.push(image);
        self.emit(Op::Image { index, regs, nregs });
        Ok(())
    }

    /// With `--check bounds`: a bounds site for each integer operand of
    /// the texture instruction about to be pushed (its `ncoords`
    /// coordinates and the `operands` it has; `clamped`: a load).
    fn texel_sites<const N: usize>(
        &mut self,
        ncoords: u32,
        operands: [(bool, TexelAxis); N],
        clamped: bool,
    ) -> Result<()> {
        if !self.check_bounds {
            return Ok(());
        }
        let image = u32::try_from(self.image_ops.len())
            .map_err(|_| self.unsupported("more than 2^32 texture instructions"))?;
        let coords = TexelAxis::COORDS.into_iter().take(ncoords as usize);
        let others = operands.into_iter().filter(|o| o.0).map(|o| o.1);
        for axis in coords.chain(others) {
            let operand = wgsim_vm::bytecode::TexelOperand { image, axis };
            self.bounds_site(clamped, Some(operand))?;
        }
        Ok(())
    }

    /// Consecutive registers holding vector value `h`, and their count.
    fn operand(&mut self, ctx: &mut FnCtx<'a>, h: Handle<E>) -> Result<(Reg, u32)> {
        let regs = self.value(ctx, h)?;
        let first = self.contiguous(&regs)?;
        Ok((first, regs.len() as u32))
    }

    /// Whether integer expression `h` is signed.
    fn signed(&self, ctx: &FnCtx<'a>, h: Handle<E>) -> Result<bool> {
        Ok(self.kind_of(ctx, h)? == ScalarKind::Sint)
    }

    /// Fresh consecutive result registers for expression `h`.
    fn results(&mut self, ctx: &FnCtx<'a>, h: Handle<E>) -> Result<(Reg, u32)> {
        let n = self.reg_count(self.type_of(ctx, h))?;
        Ok((self.alloc(n)?, n))
    }

    // ---- sampling -----------------------------------------------------------

    /// `textureSample*` (naga's `ImageSample`), expression `h`.
    pub(super) fn image_sample(&mut self, ctx: &mut FnCtx<'a>, h: Handle<E>) -> Result<Vec<Reg>> {
        let E::ImageSample {
            image,
            sampler,
            gather,
            coordinate,
            array_index,
            offset,
            level,
            depth_ref,
            clamp_to_edge,
        } = ctx.fun.expressions[h]
        else {
            return Err(self.internal("expected an image sample"));
        };
        let (texture, slot) = self.texture(ctx, image)?;
        let gather = gather.map(|c| c as u8);
        let sampler = self.sampler(ctx, sampler)?;
        let (mut coords, ncoords) = self.operand(ctx, coordinate)?;
        if clamp_to_edge {
            coords = self.clamp_to_edge(texture, coords, ncoords)?;
        }
        let (array_index, array_index_signed) = match array_index {
            Some(a) => (Some(self.scalar(ctx, a)?), self.signed(ctx, a)?),
            None => (None, false),
        };
        let offset = match offset {
            Some(o) => self.const_offset(ctx, o)?,
            None => [0; 3],
        };
        let depth_ref = depth_ref.map(|d| self.scalar(ctx, d)).transpose()?;
        let lod = match level {
            SampleLevel::Auto => SampleLod::Implicit { bias: None },
            SampleLevel::Bias(b) => SampleLod::Implicit {
                bias: Some(self.scalar(ctx, b)?),
            },
            SampleLevel::Zero => SampleLod::Level(self.konst_f32(0.0)?),
            SampleLevel::Exact(l) => {
                let r = self.scalar(ctx, l)?;
                SampleLod::Level(match self.kind_of(ctx, l)? {
                    ScalarKind::Sint => self.op1(|dst, a| Op::S2F { dst, a }, r)?,
                    ScalarKind::Uint => self.op1(|dst, a| Op::U2F { dst, a }, r)?,
                    _ => r,
                })
            }
            SampleLevel::Gradient { x, y } => {
                let (ddx, _) = self.operand(ctx, x)?;
                let (ddy, _) = self.operand(ctx, y)?;
                SampleLod::Gradient { ddx, ddy }
            }
        };
        if matches!(lod, SampleLod::Implicit { .. }) && !self.uses_derivatives {
            return Err(self.internal("implicit-LOD sampling not found by the quad scan"));
        }
        let (dst, results) = self.results(ctx, h)?;
        if ncoords != slot.dim.coords() {
            return Err(self.internal("coordinates do not match the texture dimension"));
        }
        self.push_image(ImageOp::Sample {
            texture,
            sampler,
            dst,
            results,
            coords,
            ncoords,
            array_index,
            array_index_signed,
            depth_ref,
            lod,
            offset,
            gather,
        })?;
        Ok((0..results).map(|i| dst.offset(i)).collect())
    }

    /// The constant texel offset `o` (a const-expression).
    fn const_offset(&mut self, ctx: &mut FnCtx<'a>, o: Handle<E>) -> Result<[i32; 3]> {
        let regs = self.value(ctx, o)?;
        let mut offset = [0i32; 3];
        for (slot, r) in offset.iter_mut().zip(regs) {
            *slot = self
                .const_value(r)
                .ok_or_else(|| self.internal("texel offset is not a constant"))?
                as i32;
        }
        Ok(offset)
    }

    /// `textureSampleBaseClampToEdge`'s coordinates: each clamped to
    /// `[0.5 / size, 1 - 0.5 / size]` of level 0.
    fn clamp_to_edge(&mut self, texture: u32, coords: Reg, n: u32) -> Result<Reg> {
        let size = self.alloc(n)?;
        self.push_image(ImageOp::Query {
            texture,
            dst: size,
            results: n,
            query: ImageQuery::Size { level: None },
        })?;
        let (half, one) = (self.konst_f32(0.5)?, self.konst_f32(1.0)?);
        let out = self.alloc(n)?;
        for k in 0..n {
            let size_f = self.op1(|dst, a| Op::U2F { dst, a }, size.offset(k))?;
            let lo = self.op2(|dst, a, b| Op::FDiv { dst, a, b }, half, size_f)?;
            let hi = self.op2(|dst, a, b| Op::FSub { dst, a, b }, one, lo)?;
            let c = self.op2(|dst, a, b| Op::FMax { dst, a, b }, coords.offset(k), lo)?;
            let c = self.op2(|dst, a, b| Op::FMin { dst, a, b }, c, hi)?;
            self.place(c, out.offset(k));
        }
        Ok(out)
    }

    // ---- loads, stores, queries ---------------------------------------------

    /// `textureLoad` (naga's `ImageLoad`), expression `h`.
    pub(super) fn image_load(&mut self, ctx: &mut FnCtx<'a>, h: Handle<E>) -> Result<Vec<Reg>> {
        let E::ImageLoad {
            image,
            coordinate,
            array_index,
            sample,
            level,
        } = ctx.fun.expressions[h]
        else {
            return Err(self.internal("expected an image load"));
        };
        let (texture, slot) = self.texture(ctx, image)?;
        let (coords, ncoords) = self.operand(ctx, coordinate)?;
        if slot.dim == ImageDim::Cube || ncoords != slot.dim.coords() {
            return Err(self.internal("load coordinates do not match the texture dimension"));
        }
        let coords_signed = self.signed(ctx, coordinate)?;
        let array_index = array_index.map(|a| self.scalar(ctx, a)).transpose()?;
        let sample = sample.map(|s| self.scalar(ctx, s)).transpose()?;
        let level = level.map(|l| self.scalar(ctx, l)).transpose()?;
        let (dst, results) = self.results(ctx, h)?;
        let operands = [
            (array_index.is_some(), TexelAxis::ArrayIndex),
            (level.is_some(), TexelAxis::Level),
            (sample.is_some(), TexelAxis::Sample),
        ];
        self.texel_sites(ncoords, operands, true)?;
        self.push_image(ImageOp::Load {
            texture,
            dst,
            results,
            coords,
            ncoords,
            coords_signed,
            array_index,
            level,
            sample,
        })?;
        Ok((0..results).map(|i| dst.offset(i)).collect())
    }

    /// `textureStore` (naga's `ImageStore` statement).
    pub(super) fn image_store(
        &mut self,
        ctx: &mut FnCtx<'a>,
        image: Handle<E>,
        coordinate: Handle<E>,
        array_index: Option<Handle<E>>,
        value: Handle<E>,
    ) -> Result<()> {
        let (texture, slot) = self.texture(ctx, image)?;
        let (coords, ncoords) = self.operand(ctx, coordinate)?;
        if slot.dim == ImageDim::Cube || ncoords != slot.dim.coords() {
            return Err(self.internal("store coordinates do not match the texture dimension"));
        }
        let coords_signed = self.signed(ctx, coordinate)?;
        let array_index = array_index.map(|a| self.scalar(ctx, a)).transpose()?;
        let (value, n) = self.operand(ctx, value)?;
        if n != 4 {
            return Err(self.internal("textureStore value is not a vec4"));
        }
        let operands = [(array_index.is_some(), TexelAxis::ArrayIndex)];
        self.texel_sites(ncoords, operands, false)?;
        self.push_image(ImageOp::Store {
            texture,
            coords,
            ncoords,
            coords_signed,
            array_index,
            value,
        })
    }

    /// `textureDimensions`, `textureNumLevels`, `textureNumLayers`,
    /// `textureNumSamples` (naga's `ImageQuery`), expression `h`.
    pub(super) fn image_query(
        &mut self,
        ctx: &mut FnCtx<'a>,
        h: Handle<E>,
        image: Handle<E>,
        query: naga::ImageQuery,
    ) -> Result<Vec<Reg>> {
        let (texture, _) = self.texture(ctx, image)?;
        let query = match query {
            naga::ImageQuery::Size { level } => ImageQuery::Size {
                level: level.map(|l| self.scalar(ctx, l)).transpose()?,
            },
            naga::ImageQuery::NumLevels => ImageQuery::NumLevels,
            naga::ImageQuery::NumLayers => ImageQuery::NumLayers,
            naga::ImageQuery::NumSamples => ImageQuery::NumSamples,
        };
        let (dst, results) = self.results(ctx, h)?;
        self.push_image(ImageOp::Query {
            texture,
            dst,
            results,
            query,
        })?;
        Ok((0..results).map(|i| dst.offset(i)).collect())
    }

    // ---- derivatives --------------------------------------------------------

    /// `dpdx*`, `dpdy*`, `fwidth*` of `expr`, per component.
    pub(super) fn derivative(
        &mut self,
        ctx: &mut FnCtx<'a>,
        axis: DerivativeAxis,
        ctrl: DerivativeControl,
        expr: Handle<E>,
    ) -> Result<Vec<Reg>> {
        if !self.uses_derivatives {
            return Err(self.internal("derivative not found by the quad scan"));
        }
        let fine = ctrl == DerivativeControl::Fine;
        let v = self.value(ctx, expr)?;
        let mut out = Vec::with_capacity(v.len());
        for a in v {
            let deriv = |this: &mut Self, axis: DerivAxis| -> Result<Reg> {
                let dst = this.alloc(1)?;
                this.emit(Op::Deriv { axis, fine, dst, a });
                Ok(dst)
            };
            out.push(match axis {
                DerivativeAxis::X => deriv(self, DerivAxis::X)?,
                DerivativeAxis::Y => deriv(self, DerivAxis::Y)?,
                DerivativeAxis::Width => {
                    let dx = deriv(self, DerivAxis::X)?;
                    let dy = deriv(self, DerivAxis::Y)?;
                    let ax = self.op1(|dst, a| Op::FAbs { dst, a }, dx)?;
                    let ay = self.op1(|dst, a| Op::FAbs { dst, a }, dy)?;
                    self.op2(|dst, a, b| Op::FAdd { dst, a, b }, ax, ay)?
                }
            });
        }
        Ok(out)
    }
}

/// Whether `fun` or a function it calls uses a derivative or samples with
/// an implicit level of detail (so the program needs 2x2 quads), or, with
/// `subgroups` (fragment shaders), a subgroup operation.
pub(super) fn needs_quads(module: &naga::Module, fun: &naga::Function, subgroups: bool) -> bool {
    reaches(module, fun, |e| {
        (subgroups && is_subgroup(e))
            || matches!(
                e,
                E::Derivative { .. }
                    | E::ImageSample {
                        gather: None,
                        level: SampleLevel::Auto | SampleLevel::Bias(_),
                        ..
                    }
            )
    })
}

/// Whether `fun` or a function it calls uses a subgroup operation.
pub(super) fn uses_subgroups(module: &naga::Module, fun: &naga::Function) -> bool {
    reaches(module, fun, is_subgroup)
}

/// The result of a subgroup operation.
fn is_subgroup(e: &E) -> bool {
    matches!(
        e,
        E::SubgroupBallotResult | E::SubgroupOperationResult { .. }
    )
}

/// Whether an expression of `fun` or of a function it calls satisfies
/// `pred`.
fn reaches(module: &naga::Module, fun: &naga::Function, pred: impl Fn(&E) -> bool) -> bool {
    fn calls(block: &naga::Block, out: &mut Vec<Handle<naga::Function>>) {
        for stmt in block.iter() {
            match *stmt {
                S::Call { function, .. } => out.push(function),
                S::Block(ref b) => calls(b, out),
                S::If {
                    ref accept,
                    ref reject,
                    ..
                } => {
                    calls(accept, out);
                    calls(reject, out);
                }
                S::Switch { ref cases, .. } => {
                    for case in cases {
                        calls(&case.body, out);
                    }
                }
                S::Loop {
                    ref body,
                    ref continuing,
                    ..
                } => {
                    calls(body, out);
                    calls(continuing, out);
                }
                _ => {}
            }
        }
    }
    let uses = |f: &naga::Function| f.expressions.iter().any(|(_, e)| pred(e));
    let mut seen = HashSet::new();
    let mut todo = Vec::new();
    calls(&fun.body, &mut todo);
    if uses(fun) {
        return true;
    }
    while let Some(f) = todo.pop() {
        if !seen.insert(f) {
            continue;
        }
        let callee = &module.functions[f];
        if uses(callee) {
            return true;
        }
        calls(&callee.body, &mut todo);
    }
    false
}

#[cfg(test)]
mod tests {
    use crate::{compile, CompileOptions, ShaderModule};
    use std::sync::Mutex;
    use wgsim_vm::bytecode::{IoBinding, Program};
    use wgsim_vm::exec::{words_from_bytes, ExecOptions, Warp};
    use wgsim_vm::texture::{
        LoadRequest, Lod, Query, SampleRequest, StoreRequest, TextureError, TextureUnit,
    };

    fn program(source: &str) -> Program {
        let module = ShaderModule::parse("t.wgsl", source).unwrap_or_else(|e| panic!("{e}"));
        compile(&module, None, &CompileOptions::default()).unwrap_or_else(|e| panic!("{e}"))
    }

    /// Set input `@location(location)` of every lane (one component).
    fn set_input(warp: &mut Warp, p: &Program, location: u32, values: &[u32]) {
        let slot = p
            .inputs
            .iter()
            .find(|s| s.binding == IoBinding::Location(location))
            .expect("input declared");
        warp.reg_mut(slot.first)[..values.len()].copy_from_slice(values);
    }

    #[test]
    fn discard_demotes_so_neighbours_keep_their_derivatives() {
        let p = program(
            "@group(0) @binding(0) var<storage, read_write> out: array<f32, 8>;
            @fragment
            fn main(@location(0) v: f32, @location(1) @interpolate(flat) i: u32)
                -> @location(0) vec4<f32> {
                if (i % 2u == 1u) { discard; }
                out[i] = dpdxFine(v) + fwidthCoarse(v);
                return vec4<f32>(1.0);
            }",
        );
        assert!(p.uses_derivatives);
        let words = words_from_bytes(&[0u8; 32]);
        let mut warp = Warp::new(&p, 8).unwrap();
        warp.start(0xff);
        let v: Vec<u32> = (0..8).map(|l| ((l * l) as f32).to_bits()).collect();
        set_input(&mut warp, &p, 0, &v);
        set_input(&mut warp, &p, 1, &(0..8).collect::<Vec<u32>>());
        warp.run(&p, &[&words], &ExecOptions::default()).unwrap();
        let out: Vec<f32> = words
            .iter()
            .map(|w| f32::from_bits(w.load(std::sync::atomic::Ordering::Relaxed)))
            .collect();
        // v = l*l; quad 0 = 0 1 4 9: fine dpdx 1 (top), 5 (bottom); coarse
        // fwidth |1| + |4| = 5. Quad 1 = 16 25 36 49: 9, 13; |9| + |20| = 29.
        // Odd lanes discarded: they do not store, but feed the differences.
        assert_eq!(out, [6.0, 0.0, 10.0, 0.0, 38.0, 0.0, 42.0, 0.0]);
        assert_eq!(warp.discarded(), 0xaa);
    }

    /// One recorded sample request: coordinates, explicit level, depth
    /// reference, and whether it came with gradients.
    type Sampled = (Vec<Vec<f32>>, Option<Vec<f32>>, Option<Vec<f32>>, bool);

    /// One recorded store: coordinates, whether signed, value.
    type Stored = (Vec<Vec<u32>>, bool, Vec<Vec<u32>>);

    /// Records sample and store requests; size queries answer
    /// `[64 >> level, 32 >> level, 1]`.
    #[derive(Default)]
    struct Recorder {
        samples: Mutex<Vec<Sampled>>,
        stores: Mutex<Vec<Stored>>,
    }

    fn floats(s: &[u32]) -> Vec<f32> {
        s.iter().map(|&b| f32::from_bits(b)).collect()
    }

    impl TextureUnit for Recorder {
        fn sample(&self, req: &SampleRequest, _: [&mut [u32]; 4]) -> Result<(), TextureError> {
            let coords = req.coords.iter().map(|c| floats(c)).collect();
            let (level, gradient) = match req.lod {
                Lod::Level(l) => (Some(floats(l)), false),
                Lod::Gradient { .. } => (None, true),
            };
            let depth_ref = req.depth_ref.map(floats);
            self.samples
                .lock()
                .unwrap()
                .push((coords, level, depth_ref, gradient));
            Ok(())
        }
        fn load(&self, _: &LoadRequest, _: [&mut [u32]; 4]) -> Result<(), TextureError> {
            Ok(())
        }
        fn store(&self, req: &StoreRequest) -> Result<(), TextureError> {
            let coords = req.coords.iter().filter(|c| !c.is_empty());
            let coords = coords.map(|c| c.to_vec()).collect();
            let value = req.value.iter().map(|c| c.to_vec()).collect();
            self.stores
                .lock()
                .unwrap()
                .push((coords, req.coords_signed, value));
            Ok(())
        }
        fn query(&self, _: u32, query: Query) -> Result<[u32; 3], TextureError> {
            match query {
                Query::Size { level } => Ok([64 >> level, 32 >> level, 1]),
                _ => Err(TextureError("unexpected query".into())),
            }
        }
    }

    #[test]
    fn explicit_levels_compare_levels_and_clamp_to_edge() {
        let p = program(
            "@group(0) @binding(0) var t: texture_2d<f32>;
            @group(0) @binding(1) var s: sampler;
            @group(0) @binding(2) var td: texture_depth_2d;
            @group(0) @binding(3) var sc: sampler_comparison;
            @fragment
            fn main(@location(0) u: f32) -> @location(0) vec4<f32> {
                let a = textureSampleBaseClampToEdge(t, s, vec2<f32>(u, 1.0 - u));
                let b = textureSampleLevel(td, s, vec2<f32>(u), 3);
                let c = textureSampleCompareLevel(td, sc, vec2<f32>(u), 0.75);
                return a + vec4<f32>(b, c, 0.0, 0.0);
            }",
        );
        assert!(!p.uses_derivatives, "no implicit LOD");
        assert_eq!(p.textures.len(), 2);
        assert_eq!(p.samplers.len(), 2);
        let unit = Recorder::default();
        let mut warp = Warp::new(&p, 4).unwrap();
        warp.start(0xf);
        let u = [0.0f32, 0.25, 0.5, 1.0].map(f32::to_bits);
        set_input(&mut warp, &p, 0, &u);
        warp.run_with(&p, &[], &unit, &ExecOptions::default())
            .unwrap();
        let samples = unit.samples.lock().unwrap();
        let [a, b, c] = &samples[..] else {
            panic!("three samples")
        };
        // 64x32 texels: x clamped to [1/128, 127/128], y to [1/64, 63/64].
        assert_eq!(a.0[0], [1.0 / 128.0, 0.25, 0.5, 127.0 / 128.0]);
        assert_eq!(a.0[1], [63.0 / 64.0, 0.75, 0.5, 1.0 / 64.0]);
        assert_eq!(a.1, Some(vec![0.0; 4]));
        // The integer level of a depth texture is converted to f32.
        assert_eq!(b.1, Some(vec![3.0; 4]));
        assert_eq!(b.2, None);
        // Compare-level samples level 0 with the reference.
        assert_eq!(c.1, Some(vec![0.0; 4]));
        assert_eq!(c.2, Some(vec![0.75; 4]));
        assert!(!a.3 && !b.3 && !c.3);
    }

    #[test]
    fn stores_and_per_lane_size_queries() {
        let p = program(
            "@group(0) @binding(0) var img: texture_storage_2d<rgba32uint, write>;
            @group(0) @binding(1) var t: texture_2d<f32>;
            @group(0) @binding(2) var<storage, read_write> out: array<u32, 4>;
            @compute @workgroup_size(4)
            fn main(@builtin(local_invocation_index) i: u32) {
                let d = textureDimensions(t, i);
                out[i] = d.x * 100u + d.y;
                textureStore(img, vec2<u32>(i, 2u * i), vec4<u32>(i, 1u, 2u, 3u));
            }",
        );
        let unit = Recorder::default();
        let words = words_from_bytes(&[0u8; 16]);
        let mut warp = Warp::new(&p, 4).unwrap();
        warp.start(0xf);
        let index = p.inputs[0].first;
        warp.reg_mut(index).copy_from_slice(&[0, 1, 2, 3]);
        warp.run_with(&p, &[&words], &unit, &ExecOptions::default())
            .unwrap();
        let out: Vec<u32> = words
            .iter()
            .map(|w| w.load(std::sync::atomic::Ordering::Relaxed))
            .collect();
        assert_eq!(out, [6432, 3216, 1608, 804]);
        let stores = unit.stores.lock().unwrap();
        let [(coords, signed, value)] = &stores[..] else {
            panic!("one store")
        };
        assert_eq!(coords, &[vec![0, 1, 2, 3], vec![0, 2, 4, 6]]);
        assert!(!signed);
        assert_eq!(value[0], [0, 1, 2, 3]);
        assert_eq!(value[3], [3; 4]);
    }

    #[test]
    fn image_ops_keep_their_operands_in_the_side_table() {
        let p = program(
            "@group(0) @binding(0) var t: texture_2d_array<f32>;
            @group(0) @binding(1) var s: sampler;
            fn shade(tex: texture_2d_array<f32>, smp: sampler, uv: vec2<f32>) -> vec4<f32> {
                return textureSample(tex, smp, uv, 2);
            }
            @fragment
            fn main(@location(0) uv: vec2<f32>) -> @location(0) vec4<f32> {
                return shade(t, s, uv) + vec4<f32>(dpdy(uv.x));
            }",
        );
        // Found through the inlined call.
        assert!(p.uses_derivatives);
        let [wgsim_vm::bytecode::ImageOp::Sample {
            texture: 0,
            sampler: 0,
            results: 4,
            ncoords: 2,
            array_index: Some(_),
            array_index_signed: true,
            lod: wgsim_vm::bytecode::SampleLod::Implicit { bias: None },
            ..
        }] = p.image_ops[..]
        else {
            panic!("{:?}", p.image_ops)
        };
        let images = p
            .code
            .iter()
            .filter(|op| matches!(op, wgsim_vm::bytecode::Op::Image { index: 0, .. }))
            .count();
        assert_eq!(images, 1);
        p.verify().unwrap();
    }
}
