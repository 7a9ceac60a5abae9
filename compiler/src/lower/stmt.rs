//! Statements and structured control flow.
//!
//! Each naga construct becomes the bytecode construct of the same shape
//! (see `wgsim_vm::bytecode`):
//!
//! ```text
//! if c { A } else { B }     If{c, else_pc} A Else{end_pc} B EndIf     (no Else if B is empty)
//! loop { A continuing { B   LoopBegin{exit_pc} A LoopContinuing{end_pc} B
//!        break if c } }     BreakIf{c} LoopEnd{body_pc}
//! switch s { case .. }      conditions; SwitchBegin Case{cond, fallthrough, next_pc} ... SwitchEnd
//! f(args)                   CallBegin{func} body CallEnd              (inlined)
//! ```
//!
//! `break`, `continue`, `return` and `discard` empty the exec mask, so they
//! skip to the next instruction that can re-enable lanes: the `Else` or
//! `EndIf` of the innermost `if` branch, the next `Case` or the `SwitchEnd`,
//! the `LoopContinuing` of a loop body, the `CallEnd` of an inlined call or
//! the final `End`. Statements after an early exit in the same block are
//! dead and not lowered.
//!
//! A switch's multi-value cases (`case 1, 2:` are naga cases with empty
//! bodies falling through) become one `Case` whose condition ORs the
//! values; `default` is "no other value matched". Conditions are computed
//! before `SwitchBegin`, under the switch's mask.
//!
//! Three shapes get a cheaper lowering with the same semantics:
//!
//! - an `if` on a constant condition is just the branch taken (naga's
//!   `while (true)` is `loop { if true {} else { break } ... }`);
//! - `if c { ...; exit } REST` (exit = `break`, `continue`, `return`,
//!   `discard`) is `if c { ...; exit } else { REST }`, so a warp whose
//!   lanes all leave does not run REST with an empty mask (the exit test of
//!   every `for` and `while`, early returns);
//! - naga's short-circuit `a && b` / `a || b` (an `if` storing to a
//!   temporary) becomes a `Select` when `b` is a few pure expressions:
//!   evaluating them in every lane cannot trap.
//!
//! A called function whose only `return` is its last statement needs no
//! result registers: its value's registers are the call's result (unless
//! they belong to a `var`, which may change after the call).

use super::{FnCtx, Lowered, Lowerer, Result};
use naga::{Block, Expression as E, Handle, Span, Statement as S, SwitchCase, SwitchValue};
use wgsim_vm::bytecode::{Barrier, Op, Pc, Reg};

impl<'a> Lowerer<'a> {
    /// Lower `block` in a scope of its own. `tail`: this is a function's
    /// body, whose final `return` needs no `Return` instruction.
    pub(super) fn block(
        &mut self,
        ctx: &mut FnCtx<'a>,
        block: &'a Block,
        tail: bool,
    ) -> Result<()> {
        self.open_scope();
        let stmts: Vec<(&'a naga::Statement, Span)> =
            block.span_iter().map(|(s, &span)| (s, span)).collect();
        let result = self.statements(ctx, &stmts, tail);
        self.close_scope();
        result
    }

    /// Lower a sequence of statements of one block.
    ///
    /// `if c { ...; break } REST` (or `return`, `continue`, `discard`; or
    /// the mirror `if c {} else { ...; break }`) is lowered as
    /// `if c { ...; break } else { REST }`: the same semantics, since lanes
    /// taking the exiting branch never reach REST, but a warp whose lanes
    /// all leave skips REST instead of running it with no lane active.
    /// This is the exit test of every `for` and `while` loop.
    fn statements(
        &mut self,
        ctx: &mut FnCtx<'a>,
        stmts: &[(&'a naga::Statement, Span)],
        tail: bool,
    ) -> Result<()> {
        let outer = self.block_id;
        self.block_id = self.next_block_id;
        self.next_block_id += 1;
        let result = self.statements_in_block(ctx, stmts, tail);
        self.block_id = outer;
        result
    }

    fn statements_in_block(
        &mut self,
        ctx: &mut FnCtx<'a>,
        stmts: &[(&'a naga::Statement, Span)],
        tail: bool,
    ) -> Result<()> {
        for (i, &(stmt, span)) in stmts.iter().enumerate() {
            if span.is_defined() {
                self.declare_pending(ctx, crate::diagnostic::span_start(span))?;
            }
            let rest = &stmts[i + 1..];
            let saved = self.enter_span(span);
            let exits = match *stmt {
                S::If {
                    condition,
                    ref accept,
                    ref reject,
                } if !rest.is_empty()
                    && ((self.always_exits(accept) && reject.is_empty())
                        || (accept.is_empty() && self.always_exits(reject))) =>
                {
                    self.if_then_rest(ctx, condition, accept, reject, rest, tail)
                        .map(|()| true)
                }
                _ => self.statement(ctx, stmt, tail && rest.is_empty()),
            };
            self.restore_span(saved);
            if exits? {
                break;
            }
        }
        Ok(())
    }

    /// `if c { exit } REST` as `if c { exit } else { REST }`, or
    /// `if c {} else { exit } REST` as `if c { REST } else { exit }`.
    fn if_then_rest(
        &mut self,
        ctx: &mut FnCtx<'a>,
        condition: Handle<E>,
        accept: &'a Block,
        reject: &'a Block,
        rest: &[(&'a naga::Statement, Span)],
        tail: bool,
    ) -> Result<()> {
        let cond = self.scalar(ctx, condition)?;
        let rest_first = !self.always_exits(accept);
        if let Some(bits) = self.const_value(cond) {
            // Only one branch runs: lower it in place.
            return match (bits != 0, rest_first) {
                (true, true) | (false, false) => self.statements(ctx, rest, tail),
                (true, false) => self.block(ctx, accept, false),
                (false, true) => self.block(ctx, reject, false),
            };
        }
        // REST after the exit keeps the top level's flatness: the lanes not
        // running it left in the then-branch. (REST before the exit does
        // not: the lanes waiting for the else-branch still read `var`s.)
        let flat = !rest_first && self.at_top_level(ctx);
        let if_pc = self.emit(Op::If { cond, else_pc: 0 });
        self.push_region();
        if rest_first {
            self.statements(ctx, rest, tail)?;
        } else {
            self.block(ctx, accept, false)?;
        }
        let else_pc = self.emit(Op::Else { end_pc: 0 });
        self.pop_region(else_pc);
        self.push_region();
        if rest_first {
            self.block(ctx, reject, false)?;
        } else {
            self.flat_regions += usize::from(flat);
            self.statements(ctx, rest, tail)?;
            self.flat_regions -= usize::from(flat);
        }
        let end = self.emit(Op::EndIf);
        self.pop_region(end);
        self.code[else_pc] = Op::Else { end_pc: end as Pc };
        self.code[if_pc] = Op::If {
            cond,
            else_pc: else_pc as Pc,
        };
        Ok(())
    }

    /// Lower one statement; `Ok(true)` if it always leaves the block.
    fn statement(
        &mut self,
        ctx: &mut FnCtx<'a>,
        stmt: &'a naga::Statement,
        tail: bool,
    ) -> Result<bool> {
        match *stmt {
            S::Emit(ref range) => {
                for h in range.clone() {
                    self.emit_expr(ctx, h)?;
                    if let Some(name) = ctx.fun.named_expressions.get(&h) {
                        let name = name.clone();
                        self.declare_let(ctx, h, name)?;
                    }
                }
            }
            S::Block(ref block) => self.block(ctx, block, false)?,
            S::If {
                condition,
                ref accept,
                ref reject,
            } => self.if_(ctx, condition, accept, reject)?,
            S::Switch {
                selector,
                ref cases,
            } => self.switch(ctx, selector, cases)?,
            S::Loop {
                ref body,
                ref continuing,
                break_if,
            } => self.loop_(ctx, body, continuing, break_if)?,
            S::Break => {
                self.emit_exit(|skip| Op::Break { skip })?;
                return Ok(true);
            }
            S::Continue => {
                self.emit_exit(|skip| Op::Continue { skip })?;
                return Ok(true);
            }
            S::Return { value } => {
                if let Some(v) = value {
                    let regs = self.value(ctx, v)?;
                    if ctx.direct_result && tail {
                        if regs.iter().all(|&r| !self.is_var(r)) {
                            // The only return: its value is the result (it is
                            // computed under the call's whole mask).
                            ctx.result = regs;
                            return Ok(true);
                        }
                        // A `var`'s registers change later: copy.
                        ctx.result = self.alloc_value(regs.len() as u32)?;
                    }
                    if regs.len() != ctx.result.len() {
                        return Err(self.internal("return value does not match the result type"));
                    }
                    for (i, src) in regs.into_iter().enumerate() {
                        let dst = ctx.result[i];
                        self.emit(Op::MovMasked { dst, src });
                    }
                }
                if !tail {
                    self.emit_exit(|skip| Op::Return { skip })?;
                }
                return Ok(true);
            }
            S::Kill => {
                self.emit_exit(|skip| Op::Kill { skip })?;
                // With derivatives, `discard` demotes to a helper: the lanes
                // keep running the rest (for their neighbours' derivatives).
                return Ok(!self.uses_derivatives);
            }
            // A warp runs in lockstep: nothing to wait for within a subgroup.
            S::ControlBarrier(flags) | S::MemoryBarrier(flags)
                if flags == naga::Barrier::SUB_GROUP => {}
            S::ControlBarrier(flags) | S::MemoryBarrier(flags) => {
                let kind = if flags.contains(naga::Barrier::WORK_GROUP) {
                    Barrier::Workgroup
                } else if flags.contains(naga::Barrier::STORAGE) {
                    Barrier::Storage
                } else if flags.contains(naga::Barrier::TEXTURE) {
                    Barrier::Texture
                } else {
                    Barrier::Workgroup
                };
                self.emit(Op::Barrier { kind });
            }
            S::Store { pointer, value } => self.store(ctx, pointer, value)?,
            S::ImageStore {
                image,
                coordinate,
                array_index,
                value,
            } => self.image_store(ctx, image, coordinate, array_index, value)?,
            S::Atomic {
                pointer,
                ref fun,
                value,
                result,
            } => self.atomic(ctx, pointer, fun, value, result)?,
            S::ImageAtomic { .. } => return Err(self.unsupported("texture atomics")),
            S::WorkGroupUniformLoad { pointer, result } => {
                self.workgroup_uniform_load(ctx, pointer, result)?
            }
            S::Call {
                function,
                ref arguments,
                result,
            } => self.call(ctx, function, arguments, result)?,
            S::RayQuery { .. } => return Err(self.unsupported("ray queries")),
            S::RayPipelineFunction(_) => return Err(self.unsupported("ray tracing pipelines")),
            S::SubgroupBallot { result, predicate } => {
                self.subgroup_ballot(ctx, result, predicate)?
            }
            S::SubgroupGather {
                mode,
                argument,
                result,
            } => self.subgroup_gather(ctx, mode, argument, result)?,
            S::SubgroupCollectiveOperation {
                op,
                collective_op,
                argument,
                result,
            } => self.subgroup_collective(ctx, op, collective_op, argument, result)?,
            S::CooperativeStore { .. } => return Err(self.unsupported("cooperative matrices")),
        }
        Ok(false)
    }

    fn if_(
        &mut self,
        ctx: &mut FnCtx<'a>,
        condition: Handle<E>,
        accept: &'a Block,
        reject: &'a Block,
    ) -> Result<()> {
        let cond = self.scalar(ctx, condition)?;
        if let Some(bits) = self.const_value(cond) {
            // Only one branch runs: lower it in place.
            return self.block(ctx, if bits != 0 { accept } else { reject }, false);
        }
        if let Some((temp, value, other)) = short_circuit(ctx.fun, accept, reject) {
            return self.speculate(ctx, cond, accept, temp, value, other);
        }
        let if_pc = self.emit(Op::If { cond, else_pc: 0 });
        self.push_region();
        self.block(ctx, accept, false)?;
        if reject.is_empty() {
            let end = self.emit(Op::EndIf);
            self.pop_region(end);
            self.code[if_pc] = Op::If {
                cond,
                else_pc: end as Pc,
            };
        } else {
            let else_pc = self.emit(Op::Else { end_pc: 0 });
            self.pop_region(else_pc);
            self.push_region();
            self.block(ctx, reject, false)?;
            let end = self.emit(Op::EndIf);
            self.pop_region(end);
            self.code[else_pc] = Op::Else { end_pc: end as Pc };
            self.code[if_pc] = Op::If {
                cond,
                else_pc: else_pc as Pc,
            };
        }
        Ok(())
    }

    /// naga's `a && b` / `a || b`: `if c { t = b } else { t = k }` with a
    /// pure, small `b`. Evaluating `b` in every lane is safe (no expression
    /// can trap or have an effect), so this is `t = select(k, b, c)`
    /// without a branch: `c & b` for `k = false` (`&&`), `!c | b` for
    /// `k = true` (naga's `||` is `if !a { t = b } else { t = true }`, so
    /// that is `a | b`). The temporary `t` is written once and read right
    /// after, so it becomes the register holding the result (no masked
    /// move; its zero initialisation is left dead).
    fn speculate(
        &mut self,
        ctx: &mut FnCtx<'a>,
        cond: Reg,
        accept: &'a Block,
        temp: Handle<naga::LocalVariable>,
        value: Handle<E>,
        other: Handle<E>,
    ) -> Result<()> {
        for (stmt, &span) in accept.span_iter() {
            if let S::Emit(ref range) = *stmt {
                let saved = self.enter_span(span);
                let r = range.clone().try_for_each(|h| self.emit_expr(ctx, h));
                self.restore_span(saved);
                r?;
            }
        }
        let t = self.scalar(ctx, value)?;
        let f = self.scalar(ctx, other)?;
        let picked = match (self.const_value(t), self.const_value(f)) {
            (Some(a), Some(b)) if a == b => t,
            (_, Some(0)) => self.op2(|dst, a, b| Op::And { dst, a, b }, cond, t)?,
            (_, Some(1)) => {
                let not_cond = match self.negation_of(cond) {
                    Some(a) => a,
                    None => self.op1(|dst, a| Op::BoolNot { dst, a }, cond)?,
                };
                self.op2(|dst, a, b| Op::Or { dst, a, b }, not_cond, t)?
            }
            _ => {
                let dst = self.alloc(1)?;
                self.emit(Op::Select { dst, cond, t, f });
                dst
            }
        };
        let Some(local) = ctx.locals.get_mut(temp.index()) else {
            return Err(self.internal("short-circuit temporary without a register"));
        };
        *local = picked;
        Ok(())
    }

    /// `a` if `cond` was computed as `BoolNot a` and `a` has not changed
    /// since.
    fn negation_of(&self, cond: Reg) -> Option<Reg> {
        // Results come first among an instruction's operands; an operand
        // range that only reads counts as a write too (never wrong).
        let may_write = |op: &Op, r: Reg| {
            op.reg_ranges()
                .first()
                .is_some_and(|&(first, n)| (first.0..first.0 + n).contains(&r.0))
                || matches!(op, Op::StoreIdx { .. } | Op::Image { .. })
        };
        let at = self.code.iter().rposition(|op| may_write(op, cond))?;
        let Op::BoolNot { dst, a } = self.code[at] else {
            return None;
        };
        let unchanged = !self.code[at + 1..].iter().any(|op| may_write(op, a));
        (dst == cond && unchanged).then_some(a)
    }

    fn loop_(
        &mut self,
        ctx: &mut FnCtx<'a>,
        body: &'a Block,
        continuing: &'a Block,
        break_if: Option<Handle<E>>,
    ) -> Result<()> {
        let begin = self.emit(Op::LoopBegin { exit_pc: 0 });
        self.push_region();
        self.block(ctx, body, false)?;
        let cont = self.emit(Op::LoopContinuing { end_pc: 0 });
        self.pop_region(cont);
        self.push_region();
        self.block(ctx, continuing, false)?;
        if let Some(c) = break_if {
            let saved = self.enter_span(ctx.fun.expressions.get_span(c));
            let cond = self.scalar(ctx, c);
            if let Ok(cond) = cond {
                self.emit(Op::BreakIf { cond });
            }
            self.restore_span(saved);
            cond?;
        }
        let end = self.emit(Op::LoopEnd {
            body_pc: begin as Pc + 1,
        });
        self.pop_region(end);
        self.code[cont] = Op::LoopContinuing { end_pc: end as Pc };
        self.code[begin] = Op::LoopBegin {
            exit_pc: end as Pc + 1,
        };
        Ok(())
    }

    fn switch(
        &mut self,
        ctx: &mut FnCtx<'a>,
        selector: Handle<E>,
        cases: &'a [SwitchCase],
    ) -> Result<()> {
        /// Cases sharing one body: `case 1, 2, default: { ... }`.
        struct Group<'b> {
            values: Vec<SwitchValue>,
            body: Option<&'b Block>,
            /// The previous group's body falls through into this one.
            fallthrough: bool,
        }
        let sel = self.scalar(ctx, selector)?;
        let mut groups = Vec::new();
        let mut values = Vec::new();
        let mut carried = false;
        for case in cases {
            values.push(case.value);
            if case.fall_through && case.body.is_empty() {
                continue;
            }
            groups.push(Group {
                values: std::mem::take(&mut values),
                body: Some(&case.body),
                fallthrough: carried,
            });
            carried = case.fall_through;
        }
        if !values.is_empty() {
            groups.push(Group {
                values,
                body: None,
                fallthrough: carried,
            });
        }

        // Conditions, before SwitchBegin.
        let or = |this: &mut Self, a: Option<Reg>, b: Reg| -> Result<Reg> {
            match a {
                None => Ok(b),
                Some(a) => this.op2(|dst, a, b| Op::Or { dst, a, b }, a, b),
            }
        };
        let mut any = None;
        let mut conds = Vec::with_capacity(groups.len());
        for group in &groups {
            let mut cond = None;
            for value in &group.values {
                let bits = match *value {
                    SwitchValue::I32(v) => v as u32,
                    SwitchValue::U32(v) => v,
                    SwitchValue::Default => continue,
                };
                let k = self.konst(bits)?;
                let eq = self.op2(|dst, a, b| Op::IEq { dst, a, b }, sel, k)?;
                cond = Some(or(self, cond, eq)?);
                any = Some(or(self, any, eq)?);
            }
            conds.push(cond);
        }
        let default = match any {
            Some(any) => self.op1(|dst, a| Op::BoolNot { dst, a }, any)?,
            None => self.konst(1)?,
        };
        let mut final_conds = Vec::with_capacity(groups.len());
        for (group, cond) in groups.iter().zip(conds) {
            let cond = if group.values.contains(&SwitchValue::Default) {
                or(self, cond, default)?
            } else {
                match cond {
                    Some(c) => c,
                    None => self.konst(0)?,
                }
            };
            final_conds.push(cond);
        }

        self.emit(Op::SwitchBegin);
        let mut previous: Option<usize> = None;
        for (group, cond) in groups.iter().zip(final_conds) {
            let pc = self.emit(Op::Case {
                cond,
                fallthrough: group.fallthrough,
                next_pc: 0,
            });
            if let Some(p) = previous {
                self.set_next_case(p, pc);
                self.pop_region(pc);
            }
            self.push_region();
            if let Some(body) = group.body {
                self.block(ctx, body, false)?;
            }
            previous = Some(pc);
        }
        let end = self.emit(Op::SwitchEnd);
        if let Some(p) = previous {
            self.set_next_case(p, end);
            self.pop_region(end);
        }
        Ok(())
    }

    fn set_next_case(&mut self, case_pc: usize, next: usize) {
        if let Some(Op::Case { next_pc, .. }) = self.code.get_mut(case_pc) {
            *next_pc = next as Pc;
        }
    }

    /// Inline a call of `function`.
    fn call(
        &mut self,
        ctx: &mut FnCtx<'a>,
        function: Handle<naga::Function>,
        arguments: &[Handle<E>],
        result: Option<Handle<E>>,
    ) -> Result<()> {
        let (module, info) = (self.module, self.info);
        let callee = &module.functions[function];
        let callee_info = &info[function];
        let mut args = Vec::with_capacity(arguments.len());
        for &a in arguments {
            args.push(match self.expr(ctx, a)? {
                // Consecutive, so that the debugger can show the argument.
                Lowered::Value(regs) => {
                    let first = self.contiguous(&regs)?;
                    Lowered::Value((0..regs.len() as u32).map(|i| first.offset(i)).collect())
                }
                pointer => pointer,
            });
        }
        let direct = callee.result.is_some() && only_tail_return(&callee.body);
        let result_regs = match callee.result {
            Some(ref r) if !direct => {
                let n = self.reg_count(&module.types[r.ty].inner)?;
                self.alloc_value(n)?
            }
            _ => Vec::new(),
        };
        let id = self.function_id(function);
        self.call_chain.push(id);
        self.check_size()?;
        self.emit(Op::CallBegin { func: id });
        let mut inner = FnCtx::new(module, info, callee, callee_info, id, args, result_regs);
        inner.direct_result = direct;
        self.open_scope();
        self.declare_arguments(&inner)?;
        self.init_locals(&mut inner)?;
        self.push_region();
        self.enter_body(&mut inner);
        self.block(&mut inner, &callee.body, true)?;
        let end = self.emit(Op::CallEnd);
        self.check_size()?;
        self.call_chain.pop();
        self.pop_region(end);
        self.close_scope();
        if let Some(r) = result {
            if inner.result.is_empty() {
                return Err(self.internal("call result without a return value"));
            }
            self.bind(ctx, r, inner.result)?;
        }
        Ok(())
    }

    /// Debug variables for the named arguments of `ctx`'s function.
    pub(super) fn declare_arguments(&mut self, ctx: &FnCtx<'a>) -> Result<()> {
        use naga::common::wgsl::TypeContext;
        let module = self.module;
        for (arg, lowered) in ctx.fun.arguments.iter().zip(&ctx.args) {
            let Some(ref name) = arg.name else { continue };
            let (first, ty) = match *lowered {
                Lowered::Value(ref regs) => match regs.first() {
                    Some(&first) => (first, arg.ty),
                    None => continue,
                },
                Lowered::Pointer(super::Place::Regs { base, index: None }) => {
                    match module.types[arg.ty].inner {
                        naga::TypeInner::Pointer { base: pointee, .. } => (base, pointee),
                        _ => continue,
                    }
                }
                Lowered::Pointer(_) | Lowered::Texture(_) | Lowered::Sampler(_) => continue,
            };
            let mut kinds = Vec::new();
            crate::layout::component_kinds(&module.types, &module.types[ty].inner, &mut kinds)
                .map_err(|e| self.layout_error(e))?;
            let type_name = module.to_ctx().type_to_string(arg.ty);
            self.declare(ctx.id, name.clone(), type_name, kinds, first);
        }
        Ok(())
    }

    /// Give every local variable its registers and initial value (the
    /// declared constant initialiser or zero). naga keeps an initialiser on
    /// the variable only when it may be hoisted to the function's start; the
    /// others are `Store` statements where the declaration is.
    pub(super) fn init_locals(&mut self, ctx: &mut FnCtx<'a>) -> Result<()> {
        let (fun, module) = (ctx.fun, self.module);
        for (h, var) in fun.local_variables.iter() {
            let saved = self.enter_span(fun.local_variables.get_span(h));
            let result = (|| {
                let n = self.reg_count(&module.types[var.ty].inner)?;
                let base = self.alloc(n)?;
                ctx.locals.push(base);
                let init = match var.init {
                    Some(e) => self.value(ctx, e)?,
                    None => vec![self.konst(0)?; n as usize],
                };
                if init.len() != n as usize {
                    return Err(self.internal("initialiser does not match its variable"));
                }
                for (i, &src) in init.iter().enumerate() {
                    self.emit(Op::Mov {
                        dst: base.offset(i as u32),
                        src,
                    });
                }
                self.mark_var(base, n);
                Ok(())
            })();
            self.restore_span(saved);
            result?;
        }
        Ok(())
    }
}

impl Lowerer<'_> {
    /// Whether `block` ends with `break`, `continue`, `return` or `discard`
    /// (not `discard` in programs with derivatives, where it demotes the
    /// lanes to helpers that keep running).
    fn always_exits(&self, block: &Block) -> bool {
        match block.last() {
            Some(S::Break | S::Continue | S::Return { .. }) => true,
            Some(S::Kill) => !self.uses_derivatives,
            _ => false,
        }
    }
}

/// Whether the only `return` of a function body is its last statement.
fn only_tail_return(body: &Block) -> bool {
    fn has_return(stmt: &S) -> bool {
        let any = |block: &Block| block.iter().any(has_return);
        match *stmt {
            S::Return { .. } => true,
            S::Block(ref b) => any(b),
            S::If {
                ref accept,
                ref reject,
                ..
            } => any(accept) || any(reject),
            S::Switch { ref cases, .. } => cases.iter().any(|c| any(&c.body)),
            S::Loop {
                ref body,
                ref continuing,
                ..
            } => any(body) || any(continuing),
            _ => false,
        }
    }
    match body.split_last() {
        Some((S::Return { value: Some(_) }, init)) => !init.iter().any(has_return),
        _ => false,
    }
}

/// The most expressions a speculated short-circuit operand may have.
const SPECULATE_LIMIT: usize = 16;

/// Recognise naga's lowering of `&&` and `||`: `accept` is only `Emit`s and
/// `t = value`, `reject` is `t = other`, with `t` an unnamed `bool`
/// temporary. Returns `(t, value, other)`.
fn short_circuit(
    fun: &naga::Function,
    accept: &Block,
    reject: &Block,
) -> Option<(Handle<naga::LocalVariable>, Handle<E>, Handle<E>)> {
    let temp_of = |pointer: Handle<E>| match fun.expressions[pointer] {
        E::LocalVariable(t) if fun.local_variables[t].name.is_none() => Some(t),
        _ => None,
    };
    let [S::Store {
        pointer: p_other,
        value: other,
    }] = reject[..]
    else {
        return None;
    };
    let (
        S::Store {
            pointer: p_value,
            value,
        },
        emits,
    ) = accept.split_last()?
    else {
        return None;
    };
    let temp = temp_of(p_other)?;
    if temp_of(*p_value)? != temp {
        return None;
    }
    let mut count = 0;
    for stmt in emits {
        let S::Emit(ref range) = *stmt else {
            return None;
        };
        count += range.clone().count();
    }
    (count <= SPECULATE_LIMIT).then_some((temp, *value, other))
}
