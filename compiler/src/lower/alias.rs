//! Which loads of register variables may share the variable's registers.
//!
//! `Load` of a `var` in registers (function or private address space, no
//! dynamic index) could be a copy of its registers or simply *be* its
//! registers. Sharing is correct when no store to the variable can happen
//! between the load and the last use of the loaded value (or of any value
//! sharing its registers: composes, swizzles, ...). This pass decides that
//! for each `Load` of a function, conservatively, on the naga IR:
//!
//! - statements are numbered in lowering order; a `Load` is defined at the
//!   number of the `Emit` covering it;
//! - a value is used at every statement reading it (an `Emit` of an
//!   expression reading it, a condition, a stored or returned value, a call
//!   argument, ...); a named `let` is also used at the end of its block, so
//!   that the debugger sees the value, not the variable, for the whole
//!   scope; uses propagate from an expression to the operands whose
//!   registers it may share;
//! - a use inside a loop that does not contain the definition counts as a
//!   use at the loop's end (the next iteration reads the value again);
//! - stores are `Store` statements (by the variable the pointer is rooted
//!   at) and calls (to each variable passed by pointer, and to each private
//!   variable the callee writes). A pointer parameter may point to any
//!   caller variable, so stores through one conflict with every pointer
//!   parameter and private variable.
//!
//! A load may share iff no conflicting store is numbered in
//! `(definition, last use]` (a store *at* the last use, e.g. `v = v.yx`,
//! conflicts: it reads the value while writing the variable).

use naga::{Block, Expression as E, Function, Handle, Statement as S};

/// The variable a register pointer is rooted at.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
enum Root {
    Local(Handle<naga::LocalVariable>),
    Private(Handle<naga::GlobalVariable>),
    /// Some pointer parameter of the function.
    Argument,
}

impl Root {
    fn conflicts(self, other: Root) -> bool {
        match (self, other) {
            (Root::Argument, Root::Argument | Root::Private(_))
            | (Root::Private(_), Root::Argument) => true,
            (a, b) => a == b,
        }
    }
}

struct Walk<'a> {
    module: &'a naga::Module,
    info: &'a naga::valid::ModuleInfo,
    fun: &'a Function,
    seq: u32,
    /// Where each emitted expression is evaluated.
    defined: Vec<Option<u32>>,
    /// Statement numbers at which each expression is read.
    uses: Vec<Vec<u32>>,
    stores: Vec<(u32, Root)>,
    /// `[first, last]` statement numbers of each loop.
    loops: Vec<(u32, u32)>,
}

/// For each expression of `fun`: may its `Load` share the variable's registers?
pub(super) fn shareable_loads(
    module: &naga::Module,
    info: &naga::valid::ModuleInfo,
    fun: &Function,
) -> Vec<bool> {
    let n = fun.expressions.len();
    let mut walk = Walk {
        module,
        info,
        fun,
        seq: 0,
        defined: vec![None; n],
        uses: vec![Vec::new(); n],
        stores: Vec::new(),
        loops: Vec::new(),
    };
    walk.block(&fun.body);

    // Propagate uses to the operands whose registers a value may share:
    // operands have smaller handles, so one reverse pass suffices.
    for (h, expr) in fun.expressions.iter().rev() {
        let shared = shared_operands(expr);
        if shared.is_empty() || walk.uses[h.index()].is_empty() {
            continue;
        }
        let uses = walk.uses[h.index()].clone();
        for o in shared {
            walk.uses[o.index()].extend_from_slice(&uses);
        }
    }

    let mut shareable = vec![false; n];
    for (h, expr) in fun.expressions.iter() {
        let E::Load { pointer } = *expr else { continue };
        let (Some(def), Some(root)) = (walk.defined[h.index()], walk.root(pointer)) else {
            continue;
        };
        let last = walk.uses[h.index()]
            .iter()
            .map(|&u| walk.extend(u, def))
            .max()
            .unwrap_or(def);
        shareable[h.index()] = !walk
            .stores
            .iter()
            .any(|&(s, r)| s > def && s <= last && r.conflicts(root));
    }
    shareable
}

impl Walk<'_> {
    fn next(&mut self) -> u32 {
        self.seq += 1;
        self.seq
    }

    fn use_at(&mut self, h: Handle<E>, at: u32) {
        if let Some(u) = self.uses.get_mut(h.index()) {
            u.push(at);
        }
    }

    /// A use at `u` of a value defined at `def`, moved to the end of the
    /// outermost loop containing the use but not the definition.
    fn extend(&self, u: u32, def: u32) -> u32 {
        self.loops
            .iter()
            .filter(|&&(first, last)| first <= u && u <= last && first > def)
            .map(|&(_, last)| last)
            .max()
            .unwrap_or(u)
    }

    /// The register variable pointer `h` is rooted at, if any.
    fn root(&self, mut h: Handle<E>) -> Option<Root> {
        loop {
            match self.fun.expressions[h] {
                E::Access { base, .. } | E::AccessIndex { base, .. } => h = base,
                E::LocalVariable(l) => return Some(Root::Local(l)),
                E::GlobalVariable(g) => {
                    return (self.module.global_variables[g].space == naga::AddressSpace::Private)
                        .then_some(Root::Private(g))
                }
                E::FunctionArgument(_) => return Some(Root::Argument),
                _ => return None,
            }
        }
    }

    fn block(&mut self, block: &Block) {
        for stmt in block.iter() {
            self.statement(stmt);
        }
        // The end of the block: the end of the scope of its `let`s.
        let end = self.next();
        for stmt in block.iter() {
            if let S::Emit(ref range) = *stmt {
                for h in range.clone() {
                    if self.fun.named_expressions.contains_key(&h) {
                        self.use_at(h, end);
                    }
                }
            }
        }
    }

    fn statement(&mut self, stmt: &S) {
        let at = self.next();
        match *stmt {
            S::Emit(ref range) => {
                for h in range.clone() {
                    if let Some(d) = self.defined.get_mut(h.index()) {
                        *d = Some(at);
                    }
                    for o in operands(&self.fun.expressions[h]) {
                        self.use_at(o, at);
                    }
                }
            }
            S::Block(ref b) => self.block(b),
            S::If {
                condition,
                ref accept,
                ref reject,
            } => {
                self.use_at(condition, at);
                self.block(accept);
                self.block(reject);
            }
            S::Switch {
                selector,
                ref cases,
            } => {
                self.use_at(selector, at);
                for case in cases {
                    self.block(&case.body);
                }
            }
            S::Loop {
                ref body,
                ref continuing,
                break_if,
            } => {
                self.block(body);
                self.block(continuing);
                let end = self.next();
                if let Some(c) = break_if {
                    self.use_at(c, end);
                }
                self.loops.push((at, end));
            }
            S::Return { value: Some(v) } => self.use_at(v, at),
            S::Store { pointer, value } => {
                self.use_at(pointer, at);
                self.use_at(value, at);
                if let Some(root) = self.root(pointer) {
                    self.stores.push((at, root));
                }
            }
            S::Call {
                function,
                ref arguments,
                ..
            } => {
                for &a in arguments {
                    self.use_at(a, at);
                    if let Some(root) = self.root(a) {
                        self.stores.push((at, root));
                    }
                }
                let callee = &self.info[function];
                for (g, var) in self.module.global_variables.iter() {
                    if var.space == naga::AddressSpace::Private
                        && callee[g].contains(naga::valid::GlobalUse::WRITE)
                    {
                        self.stores.push((at, Root::Private(g)));
                    }
                }
            }
            S::Atomic {
                pointer,
                ref fun,
                value,
                ..
            } => {
                self.use_at(pointer, at);
                self.use_at(value, at);
                if let naga::AtomicFunction::Exchange { compare: Some(c) } = *fun {
                    self.use_at(c, at);
                }
            }
            S::WorkGroupUniformLoad { pointer, .. } => self.use_at(pointer, at),
            S::ImageStore {
                coordinate,
                array_index,
                value,
                ..
            } => {
                self.use_at(coordinate, at);
                self.use_at(value, at);
                if let Some(a) = array_index {
                    self.use_at(a, at);
                }
            }
            _ => {}
        }
    }
}

/// The operands an expression reads.
fn operands(expr: &E) -> Vec<Handle<E>> {
    match *expr {
        E::Compose { ref components, .. } => components.clone(),
        E::Access { base, index } => vec![base, index],
        E::AccessIndex { base, .. } => vec![base],
        E::Splat { value, .. } => vec![value],
        E::Swizzle { vector, .. } => vec![vector],
        E::Load { pointer } => vec![pointer],
        E::Unary { expr, .. } => vec![expr],
        E::Binary { left, right, .. } => vec![left, right],
        E::Select {
            condition,
            accept,
            reject,
        } => vec![condition, accept, reject],
        E::Relational { argument, .. } => vec![argument],
        E::Math {
            arg,
            arg1,
            arg2,
            arg3,
            ..
        } => [Some(arg), arg1, arg2, arg3]
            .into_iter()
            .flatten()
            .collect(),
        E::As { expr, .. } => vec![expr],
        E::ArrayLength(p) => vec![p],
        E::Derivative { expr, .. } => vec![expr],
        E::ImageSample {
            coordinate,
            array_index,
            offset,
            level,
            depth_ref,
            ..
        } => {
            let mut v = vec![coordinate];
            v.extend(array_index);
            v.extend(offset);
            v.extend(depth_ref);
            match level {
                naga::SampleLevel::Exact(e) | naga::SampleLevel::Bias(e) => v.push(e),
                naga::SampleLevel::Gradient { x, y } => v.extend([x, y]),
                naga::SampleLevel::Auto | naga::SampleLevel::Zero => {}
            }
            v
        }
        E::ImageLoad {
            coordinate,
            array_index,
            sample,
            level,
            ..
        } => [Some(coordinate), array_index, sample, level]
            .into_iter()
            .flatten()
            .collect(),
        E::ImageQuery {
            query: naga::ImageQuery::Size { level: Some(l) },
            ..
        } => vec![l],
        _ => Vec::new(),
    }
}

/// The operands whose registers the lowered value of `expr` may contain.
fn shared_operands(expr: &E) -> Vec<Handle<E>> {
    match *expr {
        E::Compose { ref components, .. } => components.clone(),
        E::Access { base, .. } | E::AccessIndex { base, .. } => vec![base],
        E::Splat { value, .. } => vec![value],
        E::Swizzle { vector, .. } => vec![vector],
        // Same-bits conversions and bitcasts return their operand.
        E::As { expr, .. } => vec![expr],
        // A select with a constant condition returns an operand.
        E::Select { accept, reject, .. } => vec![accept, reject],
        // all/any of one component; abs of unsigned; transpose.
        E::Relational { argument, .. } => vec![argument],
        E::Math {
            fun: naga::MathFunction::Abs | naga::MathFunction::Transpose,
            arg,
            ..
        } => vec![arg],
        _ => Vec::new(),
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The shareable `Load`s of the entry point, by the name of the `let`
    /// each initialises.
    fn shareable_lets(source: &str) -> Vec<(String, bool)> {
        let module = naga::front::wgsl::parse_str(source).expect("test WGSL parses");
        let info = naga::valid::Validator::new(
            naga::valid::ValidationFlags::all(),
            naga::valid::Capabilities::all(),
        )
        .validate(&module)
        .expect("test WGSL validates");
        let fun = &module.entry_points[0].function;
        let shareable = shareable_loads(&module, &info, fun);
        let mut lets: Vec<(String, bool)> = fun
            .named_expressions
            .iter()
            .filter(|(h, _)| matches!(fun.expressions[**h], E::Load { .. }))
            .map(|(h, name)| (name.clone(), shareable[h.index()]))
            .collect();
        lets.sort();
        lets
    }

    #[test]
    fn a_store_before_the_last_use_forbids_sharing() {
        let lets = shareable_lets(
            "@compute @workgroup_size(1) fn main() {
                var x = 1u;
                var y = 2u;
                let a = x;      // x is stored while `a` is in scope
                x = 5u;
                let b = y;      // y is never stored again
                let c = x + b + a;
            }",
        );
        assert_eq!(lets, [("a".into(), false), ("b".into(), true)]);
    }

    #[test]
    fn loops_extend_uses_and_calls_store_private_variables() {
        let lets = shareable_lets(
            "var<private> p: u32;
            fn bump() { p += 1u; }
            fn read(q: ptr<function, u32>) -> u32 { return *q; }
            @compute @workgroup_size(1) fn main() {
                var x = 1u;
                var z = 3u;
                {
                    let before = p;
                    bump();
                    let kept = z;
                    let r = read(&z);
                    x = before + kept + r;
                }
                for (var i = 0u; i < 4u; i++) {
                    let now = x;
                    x = now + 1u;
                }
            }",
        );
        // `before` sees the call that writes `p`; `kept` the call taking `&z`;
        // `now` is stored in the same block, after its definition.
        assert_eq!(
            lets,
            [
                ("before".into(), false),
                ("kept".into(), false),
                ("now".into(), false)
            ]
        );
    }

    #[test]
    fn unnamed_loads_share_until_a_store() {
        let source = "@compute @workgroup_size(1) fn main() {
            var v = vec2<u32>(1u, 2u);
            v = v.yx;            // the load of v is read by the store itself
            var n = 0u;
            n += 1u;             // the load is used before the store
        }";
        let module = naga::front::wgsl::parse_str(source).unwrap();
        let info = naga::valid::Validator::new(
            naga::valid::ValidationFlags::all(),
            naga::valid::Capabilities::all(),
        )
        .validate(&module)
        .unwrap();
        let fun = &module.entry_points[0].function;
        let shareable = shareable_loads(&module, &info, fun);
        let loads: Vec<bool> = fun
            .expressions
            .iter()
            .filter(|(_, e)| matches!(e, E::Load { .. }))
            .map(|(h, _)| shareable[h.index()])
            .collect();
        // `v = v.yx`: a swizzle of the load is stored: a copy. `n += 1u`:
        // the add's result is fresh, so the load may share.
        assert_eq!(loads, [false, true]);
    }
}
