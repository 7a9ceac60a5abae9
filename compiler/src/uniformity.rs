//! Barriers in non-uniform control flow: WGSL's uniformity rule for
//! `workgroupBarrier`, `storageBarrier`, `textureBarrier` and
//! `workgroupUniformLoad`, which naga 30 does not enforce (its analysis
//! records the requirement and never reports it).
//!
//! WGSL makes a barrier reached under a condition that may differ between
//! the invocations of a workgroup a *shader-creation error*
//! (<https://www.w3.org/TR/WGSL/#uniformity>). Its analysis tracks local
//! variables through every assignment; this check is deliberately a
//! subset that never rejects a program WGSL accepts: a value counts as
//! non-uniform only when it is computed, through expressions alone, from
//!
//! - a non-uniform built-in parameter of the entry point
//!   (`local_invocation_id`, `local_invocation_index`,
//!   `global_invocation_id`, `subgroup_invocation_id`, `subgroup_id`),
//! - a load from a `read_write` storage buffer or from workgroup memory,
//! - the result of an atomic,
//!
//! and control flow is non-uniform inside an `if` or `switch` whose
//! condition or selector is such a value. A barrier there, or a call of a
//! function that contains one, is refused at the barrier (or the call),
//! naming the condition. Values that pass through a `var`, a function
//! parameter or a call's result are not followed, nor are loops and early
//! `return`s made non-uniform: WGSL may refuse more than this does.

use naga::{Barrier, BuiltIn, Expression, Function, Handle, Module, Span, Statement};

/// Why a value or a place in the control flow is non-uniform.
#[derive(Clone, Debug)]
struct Cause {
    /// What the value depends on, in words.
    what: &'static str,
}

/// The first barrier (or call of a function with one) in non-uniform
/// control flow, as its span and a message; `None` if there is none.
pub(crate) fn check(source: &str, module: &Module) -> Option<(Span, String)> {
    // Functions may only call functions declared before them, so one pass
    // in order knows every callee's barrier before its callers.
    let mut barrier_in: Vec<Option<&'static str>> = Vec::with_capacity(module.functions.len());
    for (_, f) in module.functions.iter() {
        barrier_in.push(first_barrier(&f.body, &barrier_in));
    }
    for (_, f) in module.functions.iter() {
        if let Some(found) = check_function(source, module, f, None, &barrier_in) {
            return Some(found);
        }
    }
    for ep in &module.entry_points {
        if let Some(found) = check_function(source, module, &ep.function, Some(ep), &barrier_in) {
            return Some(found);
        }
    }
    None
}

/// How a barrier statement is spelled in WGSL, if `s` is one the rule
/// covers.
fn barrier_name(s: &Statement) -> Option<&'static str> {
    match *s {
        Statement::ControlBarrier(b) => {
            if b.contains(Barrier::WORK_GROUP) {
                Some("workgroupBarrier")
            } else if b.contains(Barrier::STORAGE) {
                Some("storageBarrier")
            } else if b.contains(Barrier::TEXTURE) {
                Some("textureBarrier")
            } else {
                None
            }
        }
        Statement::WorkGroupUniformLoad { .. } => Some("workgroupUniformLoad"),
        _ => None,
    }
}

/// The name of the first barrier in `block` or in a function it calls.
fn first_barrier(block: &naga::Block, barrier_in: &[Option<&'static str>]) -> Option<&'static str> {
    for s in block.iter() {
        if let Some(name) = barrier_name(s) {
            return Some(name);
        }
        let found = match *s {
            Statement::Call { function, .. } => barrier_in.get(function.index()).copied().flatten(),
            _ => children(s).find_map(|b| first_barrier(b, barrier_in)),
        };
        if found.is_some() {
            return found;
        }
    }
    None
}

/// The blocks directly inside `s`.
fn children(s: &Statement) -> impl Iterator<Item = &naga::Block> {
    let blocks: Vec<&naga::Block> = match s {
        Statement::Block(b) => vec![b],
        Statement::If { accept, reject, .. } => vec![accept, reject],
        Statement::Switch { cases, .. } => cases.iter().map(|c| &c.body).collect(),
        Statement::Loop {
            body, continuing, ..
        } => vec![body, continuing],
        _ => Vec::new(),
    };
    blocks.into_iter()
}

fn check_function(
    source: &str,
    module: &Module,
    f: &Function,
    entry: Option<&naga::EntryPoint>,
    barrier_in: &[Option<&'static str>],
) -> Option<(Span, String)> {
    let values = non_uniform_values(module, f, entry);
    let walk = Walk {
        f,
        values: &values,
        barrier_in,
        module,
        source,
    };
    walk.block(&f.body, None)
}

/// Which expressions of `f` are non-uniform, and why (see the module
/// documentation for what is followed). Operands come before their users
/// in naga's arena, so one pass in order suffices.
fn non_uniform_values(
    module: &Module,
    f: &Function,
    entry: Option<&naga::EntryPoint>,
) -> Vec<Option<Cause>> {
    let mut out: Vec<Option<Cause>> = Vec::with_capacity(f.expressions.len());
    let of = |out: &Vec<Option<Cause>>, h: Handle<Expression>| -> Option<Cause> {
        out.get(h.index()).cloned().flatten()
    };
    for (_, e) in f.expressions.iter() {
        let cause = match *e {
            Expression::FunctionArgument(i) if entry.is_some() => f
                .arguments
                .get(i as usize)
                .and_then(|a| a.binding.as_ref())
                .and_then(builtin_cause),
            Expression::AccessIndex { base, index } => {
                // A member of an entry point's struct argument has its own
                // binding; anything else is as uniform as its base.
                let member = match f.expressions.try_get(base) {
                    Ok(Expression::FunctionArgument(i)) if entry.is_some() => f
                        .arguments
                        .get(*i as usize)
                        .and_then(|a| match module.types.get_handle(a.ty).map(|t| &t.inner) {
                            Ok(naga::TypeInner::Struct { members, .. }) => {
                                members.get(index as usize)
                            }
                            _ => None,
                        }),
                    _ => None,
                };
                match member {
                    Some(m) => m.binding.as_ref().and_then(builtin_cause),
                    None => of(&out, base),
                }
            }
            Expression::Load { pointer } => loaded_from(module, f, pointer),
            Expression::AtomicResult { .. } => Some(Cause {
                what: "the result of an atomic",
            }),
            Expression::Access { base, index } => of(&out, base).or_else(|| of(&out, index)),
            Expression::Splat { value, .. } => of(&out, value),
            Expression::Swizzle { vector, .. } => of(&out, vector),
            Expression::Compose { ref components, .. } => {
                components.iter().find_map(|&c| of(&out, c))
            }
            Expression::Unary { expr, .. } => of(&out, expr),
            Expression::Binary { left, right, .. } => of(&out, left).or_else(|| of(&out, right)),
            Expression::Select {
                condition,
                accept,
                reject,
            } => of(&out, condition)
                .or_else(|| of(&out, accept))
                .or_else(|| of(&out, reject)),
            Expression::Relational { argument, .. } => of(&out, argument),
            Expression::Math {
                arg,
                arg1,
                arg2,
                arg3,
                ..
            } => [Some(arg), arg1, arg2, arg3]
                .into_iter()
                .flatten()
                .find_map(|a| of(&out, a)),
            Expression::As { expr, .. } => of(&out, expr),
            _ => None,
        };
        out.push(cause);
    }
    out
}

/// A non-uniform built-in input's cause.
fn builtin_cause(binding: &naga::Binding) -> Option<Cause> {
    let what = match *binding {
        naga::Binding::BuiltIn(BuiltIn::LocalInvocationId) => "`local_invocation_id`",
        naga::Binding::BuiltIn(BuiltIn::LocalInvocationIndex) => "`local_invocation_index`",
        naga::Binding::BuiltIn(BuiltIn::GlobalInvocationId) => "`global_invocation_id`",
        naga::Binding::BuiltIn(BuiltIn::SubgroupInvocationId) => "`subgroup_invocation_id`",
        naga::Binding::BuiltIn(BuiltIn::SubgroupId) => "`subgroup_id`",
        _ => return None,
    };
    Some(Cause { what })
}

/// Whether a load through `pointer` reads memory other invocations may
/// write: a `read_write` storage buffer or workgroup memory.
fn loaded_from(module: &Module, f: &Function, mut pointer: Handle<Expression>) -> Option<Cause> {
    // Follow the access chain to its root (bounded by the arena's size).
    for _ in 0..=f.expressions.len() {
        match f.expressions.try_get(pointer).ok()? {
            Expression::Access { base, .. } | Expression::AccessIndex { base, .. } => {
                pointer = *base
            }
            Expression::GlobalVariable(g) => {
                let var = module.global_variables.try_get(*g).ok()?;
                return match var.space {
                    naga::AddressSpace::WorkGroup => Some(Cause {
                        what: "a load from workgroup memory",
                    }),
                    naga::AddressSpace::Storage { access }
                        if access.contains(naga::StorageAccess::STORE) =>
                    {
                        Some(Cause {
                            what: "a load from a read_write storage buffer",
                        })
                    }
                    _ => None,
                };
            }
            _ => return None,
        }
    }
    None
}

struct Walk<'a> {
    f: &'a Function,
    values: &'a [Option<Cause>],
    barrier_in: &'a [Option<&'static str>],
    module: &'a Module,
    source: &'a str,
}

impl Walk<'_> {
    /// `line:column` of the start of `span`.
    fn place(&self, span: Span) -> String {
        let start = span
            .to_range()
            .map_or(0, |r| r.start)
            .min(self.source.len());
        let before = self.source.get(..start).unwrap_or("");
        let line = before.matches('\n').count() + 1;
        let column = before.rsplit('\n').next().map_or(0, |l| l.chars().count()) + 1;
        format!("{line}:{column}")
    }

    /// The first offence in `block`; `context`: the non-uniform condition
    /// the block is under (its span and cause).
    fn block(
        &self,
        block: &naga::Block,
        context: Option<(Span, &Cause, &'static str)>,
    ) -> Option<(Span, String)> {
        for (s, span) in block.span_iter() {
            if let Some((at, cause, construct)) = context {
                let offence = match *s {
                    Statement::Call { function, .. } => self
                        .barrier_in
                        .get(function.index())
                        .copied()
                        .flatten()
                        .map(|name| {
                            let callee = self
                                .module
                                .functions
                                .try_get(function)
                                .ok()
                                .and_then(|f| f.name.clone())
                                .unwrap_or_default();
                            format!("this call of `{callee}`, which calls `{name}`,")
                        }),
                    _ => barrier_name(s).map(|name| format!("`{name}`")),
                };
                if let Some(what) = offence {
                    return Some((
                        *span,
                        format!(
                            "{what} must be reached in uniform control flow, by every \
                             invocation of the workgroup or by none, but it is inside a \
                             `{construct}` whose {} at {} depends on {}, which can differ \
                             between invocations",
                            if construct == "switch" {
                                "selector"
                            } else {
                                "condition"
                            },
                            self.place(at),
                            cause.what
                        ),
                    ));
                }
            }
            let found = match *s {
                Statement::If {
                    condition,
                    ref accept,
                    ref reject,
                } => {
                    let inner = self.under(condition, "if").or(context);
                    self.block(accept, inner)
                        .or_else(|| self.block(reject, inner))
                }
                Statement::Switch {
                    selector,
                    ref cases,
                } => {
                    let inner = self.under(selector, "switch").or(context);
                    cases.iter().find_map(|c| self.block(&c.body, inner))
                }
                Statement::Block(ref b) => self.block(b, context),
                Statement::Loop {
                    ref body,
                    ref continuing,
                    ..
                } => self
                    .block(body, context)
                    .or_else(|| self.block(continuing, context)),
                _ => None,
            };
            if found.is_some() {
                return found;
            }
        }
        None
    }

    /// The context inside a construct branching on `value`, if the value is
    /// non-uniform.
    fn under(
        &self,
        value: Handle<Expression>,
        construct: &'static str,
    ) -> Option<(Span, &Cause, &'static str)> {
        let cause = self.values.get(value.index())?.as_ref()?;
        Some((self.f.expressions.get_span(value), cause, construct))
    }
}
