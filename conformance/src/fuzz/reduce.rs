//! Delta debugging of a generated [`Program`]: statements are cut (halves,
//! quarters, .. single ones, in every statement list), compound statements
//! replaced by one of their bodies, helpers removed, and expression
//! subtrees replaced by a child of the same type or by a simple leaf, as
//! long as the caller's test still holds. The test sees only valid
//! candidates: it must check validity itself (a cut declaration makes the
//! program invalid, which must count as "not interesting").
//!
//! The safety wrappers of the generator (`fq_*`, `div_*`, masks) are part
//! of the operation nodes' text, so a replacement never removes one: a
//! reduced program is as free of undefined behaviour as the original.

use super::generate::{Expr, Node, Program, Scalar, Stmt, Ty};

/// Shrink `program` while `interesting` holds, trying at most `budget`
/// candidates. `interesting(program)` must hold at the start.
pub fn reduce(
    program: &Program,
    budget: usize,
    interesting: &mut dyn FnMut(&Program) -> bool,
) -> Program {
    let mut best = program.clone();
    let mut tries = 0usize;
    let mut test = |p: &Program, tries: &mut usize| -> bool {
        if *tries >= budget {
            return false;
        }
        *tries += 1;
        interesting(p)
    };
    loop {
        let before = (size(&best), tries);
        // Helpers.
        let mut h = 0;
        while h < best.helpers.len() && tries < budget {
            let mut c = best.clone();
            c.helpers.remove(h);
            if test(&c, &mut tries) {
                best = c;
            } else {
                h += 1;
            }
        }
        // Statement lists: chunks, halves down to single statements.
        let mut list = 0;
        while list < lists(&mut best.clone()) && tries < budget {
            let len = nth_list(&mut best.clone(), list).map_or(0, |l| l.len());
            let mut chunk = len.max(1).next_power_of_two();
            while chunk >= 1 && tries < budget {
                let mut start = 0;
                while start < nth_list(&mut best.clone(), list).map_or(0, |l| l.len())
                    && tries < budget
                {
                    let mut c = best.clone();
                    let l = nth_list(&mut c, list).expect("list exists");
                    let end = (start + chunk).min(l.len());
                    l.drain(start..end);
                    if test(&c, &mut tries) {
                        best = c;
                    } else {
                        start += chunk;
                    }
                }
                chunk /= 2;
            }
            // Compound statements replaced by one of their bodies.
            let mut i = 0;
            while i < nth_list(&mut best.clone(), list).map_or(0, |l| l.len()) && tries < budget {
                let mut replaced = false;
                let bodies = {
                    let mut c = best.clone();
                    let l = nth_list(&mut c, list).expect("list exists");
                    l[i].parts_mut().1.len()
                };
                for b in 0..bodies {
                    let mut c = best.clone();
                    let l = nth_list(&mut c, list).expect("list exists");
                    let inner = std::mem::take(l[i].parts_mut().1.remove(b));
                    l.splice(i..=i, inner);
                    if test(&c, &mut tries) {
                        best = c;
                        replaced = true;
                        break;
                    }
                }
                if !replaced {
                    i += 1;
                }
            }
            list += 1;
        }
        // Expressions: a node replaced by a same-typed child or a leaf.
        let mut n = 0;
        while n < expr_count(&mut best.clone()) && tries < budget {
            let candidates = {
                let mut c = best.clone();
                match nth_expr(&mut c, n) {
                    Some(e) => replacements(e),
                    None => Vec::new(),
                }
            };
            let mut done = false;
            for r in candidates {
                let mut c = best.clone();
                if let Some(e) = nth_expr(&mut c, n) {
                    if *e == r {
                        continue;
                    }
                    *e = r;
                }
                if test(&c, &mut tries) {
                    best = c;
                    done = true;
                    break;
                }
            }
            if !done {
                n += 1;
            }
        }
        if (size(&best), tries) == before || size(&best) == before.0 || tries >= budget {
            break;
        }
    }
    best
}

/// Statements and expression nodes of `p` (what reduction shrinks).
pub fn size(p: &Program) -> usize {
    fn body(b: &[Stmt]) -> usize {
        b.iter()
            .map(|s| {
                let mut s = s.clone();
                1 + {
                    let (e, b) = s.parts_mut();
                    e.iter().map(|e| e.size()).sum::<usize>()
                        + b.iter().map(|b| body(b)).sum::<usize>()
                }
            })
            .sum()
    }
    body(&p.body)
        + p.helpers
            .iter()
            .map(|h| 1 + body(&h.body) + h.ret_expr.size())
            .sum::<usize>()
}

/// Simpler expressions that could replace `e`: its children of the same
/// type, then a plain leaf of the type.
fn replacements(e: &Expr) -> Vec<Expr> {
    let mut out = Vec::new();
    if let Node::Op { args, .. } = &e.node {
        out.extend(args.iter().filter(|a| a.ty == e.ty).cloned());
    }
    if let Some(l) = simple_leaf(e.ty) {
        out.push(l);
    }
    out
}

/// The simplest run-time value of `ty`: an input word, converted exactly.
fn simple_leaf(ty: Ty) -> Option<Expr> {
    let scalar = |s: Scalar| match s {
        Scalar::U32 => "inp[0]",
        Scalar::I32 => "bitcast<i32>(inp[0])",
        Scalar::F32 => "fin(inp[0])",
        Scalar::Bool => "(inp[0] == 0u)",
    };
    let text = match ty {
        Ty::S(s) => scalar(s).to_string(),
        Ty::V(_, s) => format!("{}({})", ty.wgsl(), scalar(s)),
        Ty::M(n) => format!("{}(fin(inp[0]) * 0.0 + 1.0)", Ty::M(n).wgsl()),
    };
    Some(Expr {
        ty,
        node: Node::Leaf {
            text,
            runtime: true,
        },
    })
}

/// The statement lists of `p`, in pre-order: each helper's body, then the
/// entry point's, each followed by the lists nested in it.
fn lists(p: &mut Program) -> usize {
    p.helpers
        .iter_mut()
        .map(|h| count_lists(&mut h.body))
        .sum::<usize>()
        + count_lists(&mut p.body)
}

/// Lists in `b` and nested in it (`b` itself included).
fn count_lists(b: &mut [Stmt]) -> usize {
    1 + b
        .iter_mut()
        .map(|s| {
            s.parts_mut()
                .1
                .into_iter()
                .map(|b| count_lists(b))
                .sum::<usize>()
        })
        .sum::<usize>()
}

/// List `n` of [`lists`]'s order.
fn nth_list(p: &mut Program, n: usize) -> Option<&mut Vec<Stmt>> {
    fn find(b: &mut Vec<Stmt>, mut n: usize) -> Option<&mut Vec<Stmt>> {
        if n == 0 {
            return Some(b);
        }
        n -= 1;
        for s in b.iter_mut() {
            for sub in s.parts_mut().1 {
                let c = count_lists(sub);
                if n < c {
                    return find(sub, n);
                }
                n -= c;
            }
        }
        None
    }
    let mut n = n;
    for h in p.helpers.iter_mut() {
        let c = count_lists(&mut h.body);
        if n < c {
            return find(&mut h.body, n);
        }
        n -= c;
    }
    find(&mut p.body, n)
}

/// Every root expression of `p` (statements' and helpers' returns).
fn roots(p: &mut Program) -> Vec<&mut Expr> {
    fn body<'a>(b: &'a mut [Stmt], out: &mut Vec<&'a mut Expr>) {
        for s in b.iter_mut() {
            let (exprs, bodies) = s.parts_mut();
            out.extend(exprs);
            for sub in bodies {
                body(sub, out);
            }
        }
    }
    let mut out = Vec::new();
    for h in p.helpers.iter_mut() {
        body(&mut h.body, &mut out);
        out.push(&mut h.ret_expr);
    }
    body(&mut p.body, &mut out);
    out
}

fn expr_count(p: &mut Program) -> usize {
    roots(p).iter().map(|e| e.size()).sum()
}

/// Expression node `n` in pre-order over [`roots`].
fn nth_expr(p: &mut Program, n: usize) -> Option<&mut Expr> {
    fn find(e: &mut Expr, mut n: usize) -> Option<&mut Expr> {
        if n == 0 {
            return Some(e);
        }
        n -= 1;
        if let Node::Op { args, .. } = &mut e.node {
            for a in args.iter_mut() {
                let c = a.size();
                if n < c {
                    return find(a, n);
                }
                n -= c;
            }
        }
        None
    }
    let mut n = n;
    for r in roots(p) {
        let c = r.size();
        if n < c {
            return find(r, n);
        }
        n -= c;
    }
    None
}
