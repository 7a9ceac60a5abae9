//! Lowering of one naga entry point to a [`Program`].
//!
//! The lowering walks the entry point's body in statement order, inlining
//! every call (WGSL has no recursion), and writes scalar bytecode:
//!
//! - [`expr`]: expressions (evaluated at the `Emit` that covers them),
//!   operators, conversions and constants;
//! - [`builtins`]: WGSL's built-in functions (`naga::MathFunction`,
//!   `naga::RelationalFunction`);
//! - [`memory`]: pointers, loads, stores, atomics;
//! - [`image`]: textures, samplers and derivatives;
//! - [`stmt`]: statements and structured control flow, inlined calls;
//! - [`entry`]: entry point inputs and outputs, bound memories, the
//!   prologue;
//! - [`alias`]: which loads of `var`s may use the variable's registers
//!   instead of a copy.
//!
//! # Values and registers
//!
//! A value is the list of registers of its scalar components, in the
//! flattening order of [`crate::layout`]. Every instruction result is a
//! fresh register and registers are never reused while lowering (the
//! register allocator, [`crate::regalloc`], shares them afterwards), so a
//! value never changes once computed; swizzles, `AccessIndex` on values, splats and composes
//! therefore just rearrange register lists instead of copying. Where the
//! bytecode needs consecutive registers (`LoadIdx` over a value, packing,
//! debug variables) the compiler makes a consecutive copy when the list is
//! not one already.
//!
//! Only `var`s (function and private address space) and call results are
//! written more than once, with [`Op::MovMasked`] / [`Op::StoreIdx`]
//! (active lanes only), except for their initialisation at the start of the
//! program or of an inlined call, where a plain `Mov` is enough: no lane can
//! observe a `var` of a call it is not executing; and except for stores to
//! a function's own `var` at its top level ([`Lowerer::at_top_level`]),
//! where every lane left out of the mask has left the function.
//!
//! A `Load` of a `var` is a copy of its registers, except where [`alias`]
//! proves that no store can happen before the loaded value's last use:
//! then the value simply is the variable's registers.
//!
//! Constants are deduplicated by bit pattern into [`Program::constants`]
//! (one register per distinct 32-bit value). They are never written. The
//! only other preloaded registers are consecutive copies of constant
//! composites that a debugger variable (a named `let`) needs.
//!
//! # Masks
//!
//! ALU instructions write every lane. The compiler only reads a register
//! under (a subset of) the mask it was written under: expressions are
//! evaluated at their `Emit`, whose block dominates every use, and leaf
//! expressions that are lowered on first use (literals, constants,
//! arguments, variable pointers) produce no code.

mod alias;
mod builtins;
mod entry;
mod expr;
mod image;
mod memory;
mod stmt;
mod subgroup;

use crate::diagnostic::{Diagnostic, LineIndex};
use crate::layout::{self, Unsupported};
use naga::{Handle, Span};
use std::collections::HashMap;
use wgsim_vm::bytecode::{
    FunctionInfo, ImageOp, Mem, MemorySlot, Op, Pc, Program, Reg, ScalarKind, SourceLoc, VarInfo,
};
use wgsim_vm::texture::{SamplerSlot, TextureSlot};

pub(crate) type Result<T> = std::result::Result<T, Diagnostic>;

/// The most registers one program may use: a register is one `u32` per lane
/// of every warp, so this bounds the VM's memory use (64 MiB at 64 lanes).
const MAX_REGS: u32 = 1 << 18;

/// What a lowered expression is: a value in registers, or a pointer (a
/// compile-time description of a place).
#[derive(Clone, Debug)]
pub(crate) enum Lowered {
    Value(Vec<Reg>),
    Pointer(Place),
    /// A texture: an index into [`Program::textures`].
    Texture(u32),
    /// A sampler: an index into [`Program::samplers`].
    Sampler(u32),
}

/// A place a pointer designates.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub(crate) enum Place {
    /// Registers of a `var` (function or private address space), from
    /// `base`, with an optional dynamic index.
    Regs { base: Reg, index: Option<RegIndex> },
    /// Memory `mem`, at byte `addr[l] + offset` (`addr` absent: 0).
    Mem {
        mem: Mem,
        addr: Option<Reg>,
        offset: u32,
    },
}

/// A dynamic index into registers: element `min(reg, len - 1)` of
/// `stride` registers each ([`Op::LoadIdx`] / [`Op::StoreIdx`]).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub(crate) struct RegIndex {
    pub reg: Reg,
    pub stride: u32,
    pub len: u32,
}

/// The length of a runtime-sized array, computed once in the prologue.
#[derive(Clone, Copy, Debug)]
struct RuntimeArray {
    /// `arrayLength`: indices are clamped to it (one past the last element),
    /// so an out-of-range index reads zero and skips the write.
    len: Reg,
}

/// A declaration the debugger should see, made when lowering reaches the
/// source position of its declaration.
#[derive(Clone, Copy, Debug)]
enum Pending {
    Var(Handle<naga::LocalVariable>),
    /// A named `let` whose value no `Emit` covers (a constant).
    Let(Handle<naga::Expression>),
}

/// One inlined function (or the entry point) being lowered.
pub(crate) struct FnCtx<'a> {
    fun: &'a naga::Function,
    info: &'a naga::valid::FunctionInfo,
    /// Index into [`Program::functions`].
    id: u32,
    /// The arguments' values or pointers.
    args: Vec<Lowered>,
    /// Lowered expressions, by handle index.
    values: Vec<Option<Lowered>>,
    /// The first register of each local variable, by handle index.
    locals: Vec<Reg>,
    /// Consecutive registers receiving the return value; with
    /// `direct_result`, empty until the function's only (tail) `return`
    /// names the registers of its value.
    result: Vec<Reg>,
    direct_result: bool,
    /// Declarations not reached yet, sorted by descending source position.
    pending: Vec<(u32, Pending)>,
    /// Per expression: a `Load` that may share its variable's registers
    /// ([`alias`]).
    shareable: Vec<bool>,
    /// Per emitted expression: the statement sequence it was evaluated in.
    emitted_in: Vec<u32>,
    /// The region depth of the function's body, and the number of flat
    /// regions (see [`Lowerer::at_top_level`]) when it started.
    top_depth: usize,
    flat_base: usize,
}

impl<'a> FnCtx<'a> {
    fn new(
        module: &'a naga::Module,
        module_info: &'a naga::valid::ModuleInfo,
        fun: &'a naga::Function,
        info: &'a naga::valid::FunctionInfo,
        id: u32,
        args: Vec<Lowered>,
        result: Vec<Reg>,
    ) -> Self {
        let mut emitted = vec![false; fun.expressions.len()];
        mark_emitted(&fun.body, &mut emitted);
        let mut pending = Vec::new();
        for (h, var) in fun.local_variables.iter() {
            let span = fun.local_variables.get_span(h);
            if var.name.is_some() && span.is_defined() {
                pending.push((crate::diagnostic::span_start(span), Pending::Var(h)));
            }
        }
        for &h in fun.named_expressions.keys() {
            let span = fun.expressions.get_span(h);
            // Results of calls and atomics are declared by their statement,
            // arguments (which naga names too) with the call.
            let result = matches!(
                fun.expressions[h],
                naga::Expression::FunctionArgument(_)
                    | naga::Expression::CallResult(_)
                    | naga::Expression::AtomicResult { .. }
                    | naga::Expression::WorkGroupUniformLoadResult { .. }
                    | naga::Expression::SubgroupBallotResult
                    | naga::Expression::SubgroupOperationResult { .. }
                    | naga::Expression::RayQueryProceedResult
            );
            if !emitted[h.index()] && !result && span.is_defined() {
                pending.push((crate::diagnostic::span_start(span), Pending::Let(h)));
            }
        }
        pending.sort_by_key(|&(start, _)| std::cmp::Reverse(start));
        let shareable = alias::shareable_loads(module, module_info, fun);
        FnCtx {
            fun,
            info,
            id,
            args,
            values: vec![None; fun.expressions.len()],
            locals: Vec::new(),
            result,
            direct_result: false,
            pending,
            shareable,
            emitted_in: vec![u32::MAX; fun.expressions.len()],
            top_depth: 0,
            flat_base: 0,
        }
    }
}

/// Mark the expressions some `Emit` in `block` covers.
fn mark_emitted(block: &naga::Block, emitted: &mut [bool]) {
    use naga::Statement as S;
    for stmt in block.iter() {
        match *stmt {
            S::Emit(ref range) => {
                for h in range.clone() {
                    if let Some(e) = emitted.get_mut(h.index()) {
                        *e = true;
                    }
                }
            }
            S::Block(ref b) => mark_emitted(b, emitted),
            S::If {
                ref accept,
                ref reject,
                ..
            } => {
                mark_emitted(accept, emitted);
                mark_emitted(reject, emitted);
            }
            S::Switch { ref cases, .. } => {
                for case in cases {
                    mark_emitted(&case.body, emitted);
                }
            }
            S::Loop {
                ref body,
                ref continuing,
                ..
            } => {
                mark_emitted(body, emitted);
                mark_emitted(continuing, emitted);
            }
            _ => {}
        }
    }
}

/// The most instructions an entry point may have once its calls are
/// inlined. Every call is a copy of its function, so a call tree that
/// branches at each level grows exponentially; this bound turns that into
/// an error naming the call chain rather than memory exhausted. A warp
/// keeps its own verified copy of the code (24 bytes an instruction) and
/// per-instruction branch counters, so the bound also bounds a warp.
pub const MAX_INSTRUCTIONS: usize = 1 << 20;

/// The state of lowering one entry point.
pub(crate) struct Lowerer<'a> {
    module: &'a naga::Module,
    info: &'a naga::valid::ModuleInfo,
    file: &'a str,
    source: &'a str,
    lines: LineIndex,

    code: Vec<Op>,
    locs: Vec<SourceLoc>,
    num_regs: u32,
    constants: Vec<(Reg, u32)>,
    /// Constant registers by bit pattern, and back.
    const_regs: HashMap<u32, Reg>,
    const_bits: HashMap<Reg, u32>,
    memories: Vec<MemorySlot>,
    /// Places of the global variables the entry point uses.
    globals: HashMap<Handle<naga::GlobalVariable>, Place>,
    runtime_arrays: HashMap<Mem, RuntimeArray>,
    /// Texture and sampler bindings, and the globals naming them.
    textures: Vec<TextureSlot>,
    samplers: Vec<SamplerSlot>,
    handles: HashMap<Handle<naga::GlobalVariable>, Lowered>,
    image_ops: Vec<ImageOp>,
    /// The entry point (or a callee) uses derivatives or implicit-LOD
    /// sampling: `discard` demotes to helper instead of leaving.
    uses_derivatives: bool,
    functions: Vec<FunctionInfo>,
    function_ids: HashMap<Handle<naga::Function>, u32>,
    /// The calls being inlined, outermost first (ids into `functions`),
    /// for the error when the program outgrows [`MAX_INSTRUCTIONS`].
    call_chain: Vec<u32>,
    vars: Vec<VarInfo>,

    /// The span of the statement or expression being lowered (for errors
    /// and debug locations).
    span: Span,
    loc: SourceLoc,
    /// Early exits (`break`, `continue`, `return`, `discard`) waiting for
    /// their skip target, per enclosing re-enable point.
    regions: Vec<Vec<usize>>,
    /// How many of `regions` are flat: the `else { REST }` of an
    /// `if c { ...; exit } REST` at a function's top level, whose inactive
    /// lanes have all left the function.
    flat_regions: usize,
    /// Debug variables whose scope ends with the current block.
    scopes: Vec<Vec<usize>>,
    /// The statement sequence being lowered (a new one for each block and
    /// each branch): values computed in it share its mask.
    block_id: u32,
    next_block_id: u32,
    /// The consecutive copy the last `index_value` made, if any.
    last_copy: Option<Reg>,
    /// Registers of `var`s (written after their definition), by index.
    var_regs: Vec<bool>,
    /// Emit `CheckBounds` before dynamic indices ([`crate::CompileOptions::check_bounds`]),
    /// for the accesses recorded in `bounds`.
    check_bounds: bool,
    bounds: Vec<wgsim_vm::bytecode::BoundsSite>,
}

/// Lower entry point `index` of `module` (already processed for overrides).
pub(crate) fn lower_entry_point(
    module: &naga::Module,
    info: &naga::valid::ModuleInfo,
    index: usize,
    file: &str,
    source: &str,
    check_bounds: bool,
) -> Result<Program> {
    let lowerer = Lowerer {
        check_bounds,
        bounds: Vec::new(),
        module,
        info,
        file,
        source,
        lines: LineIndex::new(source),
        code: Vec::new(),
        locs: Vec::new(),
        num_regs: 0,
        constants: Vec::new(),
        const_regs: HashMap::new(),
        const_bits: HashMap::new(),
        memories: Vec::new(),
        globals: HashMap::new(),
        runtime_arrays: HashMap::new(),
        textures: Vec::new(),
        samplers: Vec::new(),
        handles: HashMap::new(),
        image_ops: Vec::new(),
        uses_derivatives: false,
        functions: Vec::new(),
        function_ids: HashMap::new(),
        call_chain: Vec::new(),
        vars: Vec::new(),
        span: Span::UNDEFINED,
        loc: SourceLoc::default(),
        regions: Vec::new(),
        flat_regions: 0,
        scopes: Vec::new(),
        block_id: 0,
        next_block_id: 1,
        last_copy: None,
        var_regs: Vec::new(),
    };
    lowerer.entry_point(index)
}

impl<'a> Lowerer<'a> {
    // ---- errors -------------------------------------------------------------

    /// An error at the current statement or expression.
    fn error(&self, message: impl Into<String>) -> Diagnostic {
        Diagnostic::at(self.file, self.source, self.span, message.into())
    }

    /// `unsupported: <what>` at the current statement or expression.
    fn unsupported(&self, what: impl std::fmt::Display) -> Diagnostic {
        self.error(format!("unsupported: {what}"))
    }

    /// A compiler bug at the current position.
    fn internal(&self, message: impl std::fmt::Display) -> Diagnostic {
        Diagnostic::internal(self.file, self.source, self.span, message)
    }

    fn layout_error(&self, e: Unsupported) -> Diagnostic {
        self.unsupported(e.0)
    }

    /// Make `span` the current position; returns the previous one for
    /// [`Self::restore_span`].
    fn enter_span(&mut self, span: Span) -> (Span, SourceLoc) {
        let saved = (self.span, self.loc);
        if span.is_defined() {
            self.span = span;
            self.loc = self.lines.location(span);
        }
        saved
    }

    fn restore_span(&mut self, saved: (Span, SourceLoc)) {
        (self.span, self.loc) = saved;
    }

    /// An error once the code outgrows [`MAX_INSTRUCTIONS`].
    fn check_size(&self) -> Result<()> {
        if self.code.len() <= MAX_INSTRUCTIONS {
            return Ok(());
        }
        Err(self.outgrown(&format!("{MAX_INSTRUCTIONS} instructions")))
    }

    /// The program needs more than `what` (instructions, registers):
    /// inside inlined calls, the error names the chain of calls being
    /// inlined, as calls are what multiply a program's size.
    fn outgrown(&self, what: &str) -> Diagnostic {
        if self.call_chain.is_empty() {
            return self.unsupported(format!("programs needing more than {what}"));
        }
        let mut chain = vec![self.functions[0].name.as_str()];
        chain.extend(
            self.call_chain
                .iter()
                .map(|&id| self.functions[id as usize].name.as_str()),
        );
        self.error(format!(
            "the entry point needs more than {what} once its calls are inlined \
             (while inlining {}); every call is a copy of its function, so calls that branch at \
             every level grow exponentially: call in a loop instead",
            chain.join(" -> ")
        ))
    }

    // ---- code and registers -------------------------------------------------

    fn pc(&self) -> Pc {
        self.code.len() as Pc
    }

    /// Append `op` at the current source location; returns its pc.
    fn emit(&mut self, op: Op) -> usize {
        self.code.push(op);
        self.locs.push(self.loc);
        self.code.len() - 1
    }

    /// `n` fresh consecutive registers.
    fn alloc(&mut self, n: u32) -> Result<Reg> {
        let first = self.num_regs;
        match first.checked_add(n) {
            Some(end) if end <= MAX_REGS => {
                self.num_regs = end;
                Ok(Reg(first))
            }
            _ => Err(self.outgrown(&format!("{MAX_REGS} registers"))),
        }
    }

    /// `n` fresh consecutive registers, as a value.
    fn alloc_value(&mut self, n: u32) -> Result<Vec<Reg>> {
        let first = self.alloc(n)?;
        Ok((0..n).map(|i| first.offset(i)).collect())
    }

    /// Mark `n` registers from `base` as holding a `var`.
    fn mark_var(&mut self, base: Reg, n: u32) {
        let end = (base.0 + n) as usize;
        if self.var_regs.len() < end {
            self.var_regs.resize(end, false);
        }
        self.var_regs[base.idx()..end].fill(true);
    }

    fn is_var(&self, r: Reg) -> bool {
        self.var_regs.get(r.idx()).copied().unwrap_or(false)
    }

    /// The constant register holding `bits`.
    fn konst(&mut self, bits: u32) -> Result<Reg> {
        if let Some(&r) = self.const_regs.get(&bits) {
            return Ok(r);
        }
        let r = self.alloc(1)?;
        self.constants.push((r, bits));
        self.const_regs.insert(bits, r);
        self.const_bits.insert(r, bits);
        Ok(r)
    }

    fn konst_f32(&mut self, value: f32) -> Result<Reg> {
        self.konst(value.to_bits())
    }

    /// The bits of `reg` if it is a constant register.
    fn const_value(&self, reg: Reg) -> Option<u32> {
        self.const_bits.get(&reg).copied()
    }

    /// `dst = make(dst, a)` into a fresh register, or the constant result
    /// when `a` is constant and the operation folds ([`fold`]).
    fn op1(&mut self, make: impl Fn(Reg, Reg) -> Op, a: Reg) -> Result<Reg> {
        if let Some(bits) = fold(&make(Reg(0), a), |r| self.const_value(r)) {
            return self.konst(bits);
        }
        let dst = self.alloc(1)?;
        self.emit(make(dst, a));
        Ok(dst)
    }

    /// `dst = make(dst, a, b)` into a fresh register, or the constant result.
    ///
    /// A float division by a constant power of two is a multiplication by
    /// its reciprocal ([`exact_reciprocal`]): the same bits, without the
    /// divider.
    fn op2(&mut self, make: impl Fn(Reg, Reg, Reg) -> Op, a: Reg, b: Reg) -> Result<Reg> {
        if let Some(bits) = fold(&make(Reg(0), a, b), |r| self.const_value(r)) {
            return self.konst(bits);
        }
        if let Op::FDiv { .. } = make(Reg(0), a, b) {
            if let Some(r) = self.const_value(b).and_then(exact_reciprocal) {
                // (`a` is not a constant: the division would have folded.)
                let b = self.konst(r)?;
                let dst = self.alloc(1)?;
                self.emit(Op::FMul { dst, a, b });
                return Ok(dst);
            }
        }
        let dst = self.alloc(1)?;
        self.emit(make(dst, a, b));
        Ok(dst)
    }

    /// Make `dst` hold `value`, a result just computed for this purpose:
    /// the instruction that computed it (the last one) is made to write
    /// `dst` instead, else (a folded constant) `value` is copied.
    ///
    /// Only for values no other expression has seen yet.
    fn place(&mut self, value: Reg, dst: Reg) {
        let constant = self.const_value(value).is_some();
        if let Some(last) = self.code.last_mut().and_then(Op::single_dst_mut) {
            if *last == value && !constant {
                *last = dst;
                return;
            }
        }
        self.emit(Op::Mov { dst, src: value });
    }

    /// The first of consecutive registers holding `regs`: `regs` itself when
    /// they already are consecutive, else a copy (constants are copied by
    /// preloading, not by instructions).
    /// `regs` if they are consecutive registers or all constants (whose
    /// consecutive copy [`Self::contiguous`] makes without an instruction).
    fn consecutive(&self, regs: &[Reg]) -> Option<Vec<Reg>> {
        regs.first()?;
        let constant = regs.iter().all(|&r| self.const_value(r).is_some());
        (is_consecutive(regs) || constant).then(|| regs.to_vec())
    }

    fn contiguous(&mut self, regs: &[Reg]) -> Result<Reg> {
        let Some(&first) = regs.first() else {
            return self.alloc(0);
        };
        if is_consecutive(regs) {
            return Ok(first);
        }
        let dst = self.alloc(regs.len() as u32)?;
        // Copies of constants are constants too, preloaded instead of moved
        // (the copy is never written again: it holds a `let`, a call
        // argument or an instruction's operand), so they also fold.
        for (i, &src) in regs.iter().enumerate() {
            let d = dst.offset(i as u32);
            match self.const_value(src) {
                Some(bits) => {
                    self.constants.push((d, bits));
                    self.const_bits.insert(d, bits);
                }
                None => {
                    self.emit(Op::Mov { dst: d, src });
                }
            }
        }
        Ok(dst)
    }

    // ---- skip targets -------------------------------------------------------

    /// Start a region whose early exits skip to an instruction emitted later.
    fn push_region(&mut self) {
        self.regions.push(Vec::new());
    }

    /// Start lowering the body of `ctx`'s function (its region pushed).
    fn enter_body(&self, ctx: &mut FnCtx<'a>) {
        ctx.top_depth = self.regions.len();
        ctx.flat_base = self.flat_regions;
    }

    /// Whether code emitted now runs at the top level of `ctx`'s function:
    /// every lane it leaves inactive has left the function (returned or
    /// discarded) or was never in it, so none of them reads the function's
    /// own `var`s again, and a store to one may write every lane.
    fn at_top_level(&self, ctx: &FnCtx<'a>) -> bool {
        let flat = self.flat_regions - ctx.flat_base;
        self.regions.len() - flat == ctx.top_depth
    }

    /// End the innermost region: its early exits skip to `target`.
    fn pop_region(&mut self, target: usize) {
        for pc in self.regions.pop().unwrap_or_default() {
            if let Some(
                Op::Break { skip }
                | Op::Continue { skip }
                | Op::Return { skip }
                | Op::Kill { skip },
            ) = self.code.get_mut(pc)
            {
                *skip = target as Pc;
            }
        }
    }

    /// Emit an early exit whose skip target is patched by [`Self::pop_region`].
    fn emit_exit(&mut self, make: fn(Pc) -> Op) -> Result<()> {
        let pc = self.emit(make(0));
        match self.regions.last_mut() {
            Some(region) => {
                region.push(pc);
                Ok(())
            }
            None => Err(self.internal("early exit outside any region")),
        }
    }

    // ---- debug variables ----------------------------------------------------

    fn function_id(&mut self, handle: Handle<naga::Function>) -> u32 {
        if let Some(&id) = self.function_ids.get(&handle) {
            return id;
        }
        let id = self.functions.len() as u32;
        let name = self.module.functions[handle]
            .name
            .clone()
            .unwrap_or_else(|| format!("function{}", handle.index()));
        self.functions.push(FunctionInfo { name });
        self.function_ids.insert(handle, id);
        id
    }

    /// Record a debugger-visible variable from now to the end of the
    /// current scope.
    fn declare(
        &mut self,
        function: u32,
        name: String,
        type_name: String,
        components: Vec<ScalarKind>,
        first: Reg,
    ) {
        let pc = self.pc();
        let index = self.vars.len();
        self.vars.push(VarInfo {
            name,
            type_name,
            components,
            first,
            scope: pc..pc,
            function,
            module_scope: false,
        });
        if let Some(scope) = self.scopes.last_mut() {
            scope.push(index);
        }
    }

    fn open_scope(&mut self) {
        self.scopes.push(Vec::new());
    }

    fn close_scope(&mut self) {
        let end = self.pc();
        for index in self.scopes.pop().unwrap_or_default() {
            self.vars[index].scope.end = end;
        }
    }

    /// Declare the pending variables declared at or before source offset `upto`.
    fn declare_pending(&mut self, ctx: &mut FnCtx<'a>, upto: u32) -> Result<()> {
        while let Some(&(start, pending)) = ctx.pending.last() {
            if start > upto {
                break;
            }
            ctx.pending.pop();
            match pending {
                Pending::Var(h) => self.declare_var(ctx, h)?,
                Pending::Let(h) => {
                    if let Some(name) = ctx.fun.named_expressions.get(&h) {
                        let name = name.clone();
                        self.declare_let(ctx, h, name)?;
                    }
                }
            }
        }
        Ok(())
    }

    fn declare_var(&mut self, ctx: &FnCtx<'a>, h: Handle<naga::LocalVariable>) -> Result<()> {
        use naga::common::wgsl::TypeContext;
        let var = &ctx.fun.local_variables[h];
        let Some(name) = var.name.clone() else {
            return Ok(());
        };
        let Some(&first) = ctx.locals.get(h.index()) else {
            return Err(self.internal("local variable without registers"));
        };
        let mut kinds = Vec::new();
        layout::component_kinds(
            &self.module.types,
            &self.module.types[var.ty].inner,
            &mut kinds,
        )
        .map_err(|e| self.layout_error(e))?;
        let type_name = self.module.to_ctx().type_to_string(var.ty);
        self.declare(ctx.id, name, type_name, kinds, first);
        Ok(())
    }

    /// Declare the `let` `name` bound to expression `h` (already lowered or
    /// a constant).
    fn declare_let(
        &mut self,
        ctx: &mut FnCtx<'a>,
        h: Handle<naga::Expression>,
        name: String,
    ) -> Result<()> {
        use naga::common::wgsl::TypeContext;
        let module = self.module;
        let types = &module.types;
        let info = ctx.info;
        let resolution = &info[h].ty;
        let inner = resolution.inner_with(types);
        let (first, ty) = match self.expr(ctx, h)? {
            Lowered::Value(regs) => {
                let first = self.contiguous(&regs)?;
                // Later uses read the consecutive copy too (it is made where
                // the value is, so under the same mask).
                if regs.first() != Some(&first) {
                    let copy = (0..regs.len() as u32).map(|i| first.offset(i)).collect();
                    if let Some(slot) = ctx.values.get_mut(h.index()) {
                        *slot = Some(Lowered::Value(copy));
                    }
                }
                (first, std::borrow::Cow::Borrowed(inner))
            }
            Lowered::Pointer(Place::Regs { base, index: None }) => {
                match layout::pointee(types, inner) {
                    Some(pointee) => (base, pointee),
                    None => return Ok(()),
                }
            }
            // Pointers into memory or with a dynamic index, textures and
            // samplers have no register form to show.
            Lowered::Pointer(_) | Lowered::Texture(_) | Lowered::Sampler(_) => return Ok(()),
        };
        let mut kinds = Vec::new();
        layout::component_kinds(types, &ty, &mut kinds).map_err(|e| self.layout_error(e))?;
        let type_name = module.to_ctx().type_resolution_to_string(resolution);
        self.declare(ctx.id, name, type_name, kinds, first);
        Ok(())
    }

    /// Finish the program: the code must already end with `End`.
    fn finish(
        self,
        entry: String,
        stage: wgsim_vm::bytecode::Stage,
        workgroup_size: [u32; 3],
        inputs: Vec<wgsim_vm::bytecode::IoSlot>,
        outputs: Vec<wgsim_vm::bytecode::IoSlot>,
    ) -> Result<Program> {
        let mut program = Program {
            entry,
            stage,
            workgroup_size,
            code: self.code,
            num_regs: self.num_regs,
            constants: self.constants,
            inputs,
            outputs,
            memories: self.memories,
            textures: self.textures,
            samplers: self.samplers,
            image_ops: self.image_ops,
            uses_derivatives: self.uses_derivatives,
            functions: self.functions,
            debug: wgsim_vm::bytecode::DebugInfo {
                file: self.file.to_string(),
                locs: self.locs,
                vars: self.vars,
                bounds: self.bounds,
            },
        };
        crate::peephole::remove_dead_code(&mut program);
        crate::peephole::fuse_mul_add(&mut program);
        crate::peephole::coalesce_copies(&mut program);
        crate::peephole::vectorize(&mut program);
        program.verify().map_err(|e| {
            Diagnostic::internal(
                self.file,
                self.source,
                Span::UNDEFINED,
                format!("generated {e}"),
            )
        })?;
        Ok(program)
    }
}

/// `1 / x` for a constant `x = ±2^e` (a normal `f32` with no mantissa
/// bits), whose reciprocal `±2^-e` is exactly an `f32` (down to `2^-127`,
/// a subnormal): then `y / x` and `y * (1 / x)` are the same real number,
/// rounded once, for every `y` (subnormal, infinite and NaN ones too).
fn exact_reciprocal(bits: u32) -> Option<u32> {
    let x = f32::from_bits(bits);
    (x.is_normal() && bits & 0x007f_ffff == 0).then(|| (1.0 / x).to_bits())
}

/// The result of `op` when its operands are constants (`value` gives the
/// bits of constant registers): [`Op::fold_scalar`], the VM's own scalar
/// arithmetic for the instructions its table marks foldable (IEEE `f32`
/// arithmetic, wrapping integers, comparisons), so folded and executed
/// results are the same bits. Transcendental functions and integer
/// divisions are left to the VM.
fn fold(op: &Op, value: impl Fn(Reg) -> Option<u32>) -> Option<u32> {
    op.fold_scalar(value)
}

/// Whether `regs` are `r, r + 1, r + 2, ...`.
fn is_consecutive(regs: &[Reg]) -> bool {
    regs.iter()
        .zip(regs.first().map_or(0, |r| r.0)..)
        .all(|(r, want)| r.0 == want)
}

#[cfg(test)]
mod tests {
    use super::*;

    fn compile(source: &str) -> Program {
        let module = naga::front::wgsl::parse_str(source).expect("test WGSL parses");
        let info = naga::valid::Validator::new(
            naga::valid::ValidationFlags::all(),
            naga::valid::Capabilities::all(),
        )
        .validate(&module)
        .expect("test WGSL validates");
        lower_entry_point(&module, &info, 0, "test.wgsl", source, false)
            .unwrap_or_else(|e| panic!("{e}"))
    }

    #[test]
    fn nested_dynamic_indices_fold_into_one_clamped_index() {
        // grid: 4 rows of (w: f32, cols: array<f32, 3>) = 4 registers per row.
        let program = compile(
            "struct Row { w: f32, cols: array<f32, 3> }
            @group(0) @binding(0) var<storage, read_write> out: array<f32, 4>;
            @compute @workgroup_size(1)
            fn main(@builtin(local_invocation_index) i: u32) {
                var grid: array<Row, 4>;
                grid[i].cols[i + 1u] = 1.0;
                out[0] = grid[i].w;
            }",
        );
        let stores: Vec<Op> = program
            .code
            .iter()
            .filter(|op| matches!(op, Op::StoreIdx { .. }))
            .copied()
            .collect();
        // Base = grid + 1 (`cols`), flat index = min(i, 3) * 4 + min(i + 1, 2):
        // largest 14, so len 15, stride 1.
        let [Op::StoreIdx {
            stride: 1, len: 15, ..
        }] = stores[..]
        else {
            panic!("{stores:?}")
        };
        let loads: Vec<Op> = program
            .code
            .iter()
            .filter(|op| matches!(op, Op::LoadIdx { .. }))
            .copied()
            .collect();
        let [Op::LoadIdx {
            stride: 4, len: 4, ..
        }] = loads[..]
        else {
            panic!("{loads:?}")
        };
        let clamps = program
            .code
            .iter()
            .filter(|op| matches!(op, Op::UMin { .. }))
            .count();
        assert!(clamps >= 2, "both indices are clamped before folding");
    }

    #[test]
    fn division_by_a_power_of_two_is_multiplication_by_its_reciprocal() {
        use super::exact_reciprocal;
        assert_eq!(exact_reciprocal(3.0f32.to_bits()), None);
        assert_eq!(exact_reciprocal(0.0f32.to_bits()), None);
        assert_eq!(exact_reciprocal(f32::INFINITY.to_bits()), None);
        assert_eq!(exact_reciprocal(1e-40f32.to_bits()), None); // subnormal
        assert_eq!(
            exact_reciprocal((-0.25f32).to_bits()),
            Some((-4.0f32).to_bits())
        );
        // Every normal power of two against a spread of dividends: normal,
        // subnormal, huge (overflowing), zero, infinite and NaN.
        let mut seed = 0x9e37_79b9u32;
        let mut ys: Vec<f32> = (0..2000)
            .map(|_| {
                seed ^= seed << 13;
                seed ^= seed >> 17;
                seed ^= seed << 5;
                f32::from_bits(seed)
            })
            .collect();
        ys.extend([
            0.0,
            -0.0,
            1e-45,
            -3e-39,
            f32::MAX,
            f32::INFINITY,
            f32::NAN,
            1.0,
            3.0,
        ]);
        for e in -126..=127 {
            let x = 2f32.powi(e);
            for x in [x, -x] {
                let r = f32::from_bits(exact_reciprocal(x.to_bits()).unwrap());
                for &y in &ys {
                    let (div, mul) = (y / x, y * r);
                    assert!(
                        div.to_bits() == mul.to_bits() || (div.is_nan() && mul.is_nan()),
                        "{y:e} / {x:e} = {div:e}, * {r:e} = {mul:e}"
                    );
                }
            }
        }
        // And the lowering uses it.
        let module = crate::ShaderModule::parse(
            "t.wgsl",
            "@group(0) @binding(0) var<storage, read_write> o: array<f32>;
             @compute @workgroup_size(1) fn main() { o[0] = o[1] / 1024.0 + o[2] / 3.0; }",
        )
        .unwrap();
        let code = crate::compile(&module, None, &crate::CompileOptions::default())
            .unwrap()
            .code;
        let divs = code
            .iter()
            .filter(|op| matches!(op, Op::FDiv { .. }))
            .count();
        assert_eq!(divs, 1, "{code:?}");
    }

    #[test]
    fn constant_folding_matches_the_vm_formulas() {
        let constants: HashMap<Reg, u32> = [
            (Reg(1), 3.0f32.to_bits()),
            (Reg(2), 0.5f32.to_bits()),
            (Reg(3), u32::MAX),
            (Reg(4), 2),
        ]
        .into();
        let value = |r: Reg| constants.get(&r).copied();
        let dst = Reg(0);
        assert_eq!(
            fold(
                &Op::FMul {
                    dst,
                    a: Reg(1),
                    b: Reg(2)
                },
                value
            ),
            Some(1.5f32.to_bits())
        );
        assert_eq!(
            fold(
                &Op::IAdd {
                    dst,
                    a: Reg(3),
                    b: Reg(4)
                },
                value
            ),
            Some(1)
        );
        assert_eq!(
            fold(
                &Op::SLt {
                    dst,
                    a: Reg(3),
                    b: Reg(4)
                },
                value
            ),
            Some(1)
        );
        assert_eq!(
            fold(
                &Op::ULt {
                    dst,
                    a: Reg(3),
                    b: Reg(4)
                },
                value
            ),
            Some(0)
        );
        assert_eq!(
            fold(&Op::FNeg { dst, a: Reg(2) }, value),
            Some((-0.5f32).to_bits())
        );
        // Not constant, or not folded (left to the VM).
        assert_eq!(
            fold(
                &Op::FAdd {
                    dst,
                    a: Reg(1),
                    b: Reg(9)
                },
                value
            ),
            None
        );
        assert_eq!(
            fold(
                &Op::SDiv {
                    dst,
                    a: Reg(3),
                    b: Reg(4)
                },
                value
            ),
            None
        );
        assert_eq!(
            fold(
                &Op::Math1 {
                    f: wgsim_vm::bytecode::Math1::Sin,
                    dst,
                    a: Reg(1)
                },
                value
            ),
            None
        );
    }

    #[test]
    fn exits_skip_to_the_next_reenable_point() {
        let program = compile(
            "@group(0) @binding(0) var<storage, read_write> out: array<u32, 8>;
            @compute @workgroup_size(8)
            fn main(@builtin(local_invocation_index) i: u32) {
                var n = 0u;
                loop {
                    if (n == i) { break; }
                    switch (n) {
                        case 1u: { n += 2u; continue; }
                        default: { n += 1u; }
                    }
                }
                out[i] = n;
            }",
        );
        for (pc, op) in program.code.iter().enumerate() {
            if let Some(skip) = match *op {
                Op::Break { skip }
                | Op::Continue { skip }
                | Op::Return { skip }
                | Op::Kill { skip } => Some(skip),
                _ => None,
            } {
                let target = program.code[skip as usize];
                assert!(
                    matches!(
                        target,
                        Op::Else { .. }
                            | Op::EndIf
                            | Op::Case { .. }
                            | Op::SwitchEnd
                            | Op::LoopContinuing { .. }
                            | Op::LoopEnd { .. }
                            | Op::CallEnd
                            | Op::End
                    ),
                    "{pc}: {op:?} skips to {target:?}"
                );
                assert!(skip as usize > pc);
            }
        }
        assert!(program
            .code
            .iter()
            .any(|op| matches!(op, Op::Continue { .. })));
    }
}
