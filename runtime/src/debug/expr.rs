//! Breakpoint conditions: variable paths, numbers, comparisons, `!`, `&&`
//! and `||`.
//!
//! ```text
//! or      := and ("||" and)*
//! and     := unary ("&&" unary)*
//! unary   := "!" unary | compare
//! compare := operand [("<" | "<=" | ">" | ">=" | "==" | "!=") operand]
//! operand := ["-"] NUMBER | "true" | "false" | path | "(" or ")"
//! ```
//!
//! Numbers compare as real numbers whatever their WGSL type (every `f32`,
//! `i32` and `u32` is exact in an `f64`), so `i < 3` and `x >= 0.5` work
//! without suffixes; a NaN compares unequal to everything (IEEE 754).
//!
//! Conditions are parsed with [`super::syntax`] and evaluated on
//! [`super::value`]s; the command parser (`command`) builds on them.

use super::syntax::{parse_path, ParseError, Parser, Token};
use super::value::{Value, ValueError};
// Paths were first defined here; they live in `path` now.
pub use super::path::{Path, PathStep};
use std::fmt;
use wgsim_vm::bytecode::ScalarKind;

/// A literal operand.
#[derive(Clone, Debug, PartialEq)]
pub enum Literal {
    Int(i64),
    Float(f64),
    Bool(bool),
}

/// A comparison operator.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum CmpOp {
    Lt,
    Le,
    Gt,
    Ge,
    Eq,
    Ne,
}

/// A condition.
#[derive(Clone, Debug, PartialEq)]
pub enum Expr {
    Literal(Literal),
    Path(Path),
    Cmp(CmpOp, Box<Expr>, Box<Expr>),
    Not(Box<Expr>),
    And(Box<Expr>, Box<Expr>),
    Or(Box<Expr>, Box<Expr>),
}

impl fmt::Display for Expr {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            Expr::Literal(Literal::Int(i)) => write!(f, "{i}"),
            Expr::Literal(Literal::Float(x)) => write!(f, "{x:?}"),
            Expr::Literal(Literal::Bool(b)) => write!(f, "{b}"),
            Expr::Path(p) => write!(f, "{p}"),
            Expr::Cmp(op, a, b) => {
                let op = match op {
                    CmpOp::Lt => "<",
                    CmpOp::Le => "<=",
                    CmpOp::Gt => ">",
                    CmpOp::Ge => ">=",
                    CmpOp::Eq => "==",
                    CmpOp::Ne => "!=",
                };
                write!(f, "{a} {op} {b}")
            }
            Expr::Not(a) => write!(f, "!({a})"),
            Expr::And(a, b) => write!(f, "({a} && {b})"),
            Expr::Or(a, b) => write!(f, "({a} || {b})"),
        }
    }
}

/// Parse a condition from the parser's position. Nesting is bounded
/// ([`super::syntax::MAX_DEPTH`]): each bracket, `!` and `&&` or `||`
/// deepens the tree (and the recursion that evaluates, prints and drops
/// it) by one.
pub(crate) fn parse_expr(p: &mut Parser<'_>) -> Result<Expr, ParseError> {
    let mut left = parse_and(p)?;
    let mut levels = 0;
    while p.peek() == Some(&Token::Or) {
        if let Err(e) = p.enter() {
            p.leave(levels);
            return Err(e);
        }
        levels += 1;
        p.pos += 1;
        let right = parse_and(p);
        let right = right.inspect_err(|_| p.leave(levels))?;
        left = Expr::Or(Box::new(left), Box::new(right));
    }
    p.leave(levels);
    Ok(left)
}

fn parse_and(p: &mut Parser<'_>) -> Result<Expr, ParseError> {
    let mut left = parse_unary(p)?;
    let mut levels = 0;
    while p.peek() == Some(&Token::And) {
        if let Err(e) = p.enter() {
            p.leave(levels);
            return Err(e);
        }
        levels += 1;
        p.pos += 1;
        let right = parse_unary(p);
        let right = right.inspect_err(|_| p.leave(levels))?;
        left = Expr::And(Box::new(left), Box::new(right));
    }
    p.leave(levels);
    Ok(left)
}

fn parse_unary(p: &mut Parser<'_>) -> Result<Expr, ParseError> {
    if p.peek() == Some(&Token::Not) {
        p.enter()?;
        p.pos += 1;
        let inner = parse_unary(p);
        p.leave(1);
        return Ok(Expr::Not(Box::new(inner?)));
    }
    let left = parse_operand(p, None)?;
    let op = match p.peek() {
        Some(Token::Lt) => CmpOp::Lt,
        Some(Token::Le) => CmpOp::Le,
        Some(Token::Gt) => CmpOp::Gt,
        Some(Token::Ge) => CmpOp::Ge,
        Some(Token::Eq) => CmpOp::Eq,
        Some(Token::Ne) => CmpOp::Ne,
        _ => return Ok(left),
    };
    let after = p.next().cloned();
    let right = parse_operand(p, after.as_ref())?;
    Ok(Expr::Cmp(op, Box::new(left), Box::new(right)))
}

fn parse_operand(p: &mut Parser<'_>, after: Option<&Token>) -> Result<Expr, ParseError> {
    let missing = || match after {
        Some(t) => ParseError(format!("expected a value after `{t}`")),
        None => ParseError("expected a value".into()),
    };
    match p.peek().cloned() {
        None => Err(missing()),
        Some(Token::Minus) => {
            p.pos += 1;
            let at = p.column();
            match p.next().cloned() {
                Some(Token::Number(n)) => Ok(Expr::Literal(negate(number(&n)?))),
                Some(other) => Err(ParseError(format!(
                    "expected a number after `-`, found `{}` at column {at}",
                    super::syntax::cut(&other.to_string())
                ))),
                None => Err(ParseError("expected a number after `-`".into())),
            }
        }
        Some(Token::Number(n)) => {
            p.pos += 1;
            Ok(Expr::Literal(number(&n)?))
        }
        Some(Token::Word(w)) if w == "true" || w == "false" => {
            p.pos += 1;
            Ok(Expr::Literal(Literal::Bool(w == "true")))
        }
        Some(Token::Word(_)) => Ok(Expr::Path(parse_path(p)?)),
        Some(Token::LParen) => {
            p.enter()?;
            p.pos += 1;
            let e = parse_expr(p);
            p.leave(1);
            let e = e?;
            if p.peek() != Some(&Token::RParen) {
                return Err(ParseError(format!("expected `)` at column {}", p.column())));
            }
            p.pos += 1;
            Ok(e)
        }
        Some(other) => Err(ParseError(format!("expected a value, found `{other}`"))),
    }
}

/// A number token as a literal: decimal or hex integers (with an optional
/// `i`/`u` suffix) and floats (with an optional `f`).
fn number(text: &str) -> Result<Literal, ParseError> {
    let bad = || ParseError(format!("`{}` is not a number", super::syntax::cut(text)));
    let t = text.trim_end_matches(['i', 'u']);
    if let Some(hex) = t.strip_prefix("0x").or_else(|| t.strip_prefix("0X")) {
        return i64::from_str_radix(hex, 16)
            .map(Literal::Int)
            .map_err(|_| bad());
    }
    if let Ok(i) = t.parse::<i64>() {
        return Ok(Literal::Int(i));
    }
    text.trim_end_matches('f')
        .parse::<f64>()
        .map(Literal::Float)
        .map_err(|_| bad())
}

fn negate(l: Literal) -> Literal {
    match l {
        Literal::Int(i) => Literal::Int(-i),
        Literal::Float(f) => Literal::Float(-f),
        b => b,
    }
}

/// A scalar during evaluation.
#[derive(Clone, Copy, Debug, PartialEq)]
enum Scalar {
    Num(f64),
    Bool(bool),
}

/// Evaluate `e`, reading variables with `lookup`.
pub fn eval(e: &Expr, lookup: &dyn Fn(&Path) -> Result<Value, ValueError>) -> Result<bool, String> {
    match eval_scalar(e, lookup)? {
        Scalar::Bool(b) => Ok(b),
        Scalar::Num(_) => {
            Err("the condition is a number, not a bool (compare it: `x != 0`)".into())
        }
    }
}

fn eval_scalar(
    e: &Expr,
    lookup: &dyn Fn(&Path) -> Result<Value, ValueError>,
) -> Result<Scalar, String> {
    let as_bool = |e: &Expr, what: &str| match eval_scalar(e, lookup)? {
        Scalar::Bool(b) => Ok(b),
        Scalar::Num(_) => Err(format!("`{what}` needs bools on both sides")),
    };
    Ok(match e {
        Expr::Literal(Literal::Int(i)) => Scalar::Num(*i as f64),
        Expr::Literal(Literal::Float(f)) => Scalar::Num(*f),
        Expr::Literal(Literal::Bool(b)) => Scalar::Bool(*b),
        Expr::Path(path) => {
            let v = lookup(path).map_err(|e| e.to_string())?;
            match v.as_scalar() {
                Some((ScalarKind::Bool, bits)) => Scalar::Bool(bits != 0),
                Some((ScalarKind::Float | ScalarKind::Half, bits)) => {
                    Scalar::Num(f32::from_bits(bits) as f64)
                }
                Some((ScalarKind::Sint, bits)) => Scalar::Num(bits as i32 as f64),
                Some((ScalarKind::Uint, bits)) => Scalar::Num(bits as f64),
                None => {
                    return Err(format!(
                        "`{path}` is a {}, not a scalar: compare one component (`{path}.x`, `{path}[0]`)",
                        v.ty
                    ))
                }
            }
        }
        Expr::Not(a) => Scalar::Bool(!as_bool(a, "!")?),
        Expr::And(a, b) => Scalar::Bool(as_bool(a, "&&")? && as_bool(b, "&&")?),
        Expr::Or(a, b) => Scalar::Bool(as_bool(a, "||")? || as_bool(b, "||")?),
        Expr::Cmp(op, a, b) => {
            let (a, b) = (eval_scalar(a, lookup)?, eval_scalar(b, lookup)?);
            match (a, b) {
                (Scalar::Num(a), Scalar::Num(b)) => Scalar::Bool(match op {
                    CmpOp::Lt => a < b,
                    CmpOp::Le => a <= b,
                    CmpOp::Gt => a > b,
                    CmpOp::Ge => a >= b,
                    CmpOp::Eq => a == b,
                    CmpOp::Ne => a != b,
                }),
                (Scalar::Bool(a), Scalar::Bool(b)) => Scalar::Bool(match op {
                    CmpOp::Eq => a == b,
                    CmpOp::Ne => a != b,
                    _ => return Err("bools compare only with `==` and `!=`".into()),
                }),
                _ => return Err("cannot compare a bool with a number".into()),
            }
        }
    })
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::debug::syntax::lex_with_columns;
    use crate::debug::value::Ty;

    fn parse(text: &str) -> Expr {
        let (tokens, columns) = lex_with_columns(text).unwrap();
        let mut p = Parser::new(&tokens, &columns);
        let e = parse_expr(&mut p).unwrap();
        assert!(p.at_end(), "{text}");
        e
    }

    /// Variables: `x = 0.75`, `i = -3i`, `n = 7u`, `b = true`,
    /// `v = vec2<f32>(1.0, NaN)`.
    fn lookup(path: &Path) -> Result<Value, ValueError> {
        let root = match path.root.as_str() {
            "x" => Value::scalar(ScalarKind::Float, 0.75f32.to_bits()),
            "i" => Value::scalar(ScalarKind::Sint, (-3i32) as u32),
            "n" => Value::scalar(ScalarKind::Uint, 7),
            "b" => Value::scalar(ScalarKind::Bool, 1),
            "v" => Value {
                ty: Ty::Vector(2, ScalarKind::Float),
                bits: vec![1.0f32.to_bits(), f32::NAN.to_bits()],
            },
            _ => return Err(ValueError(format!("no variable `{}` in scope", path.root))),
        };
        root.project(&path.steps)
    }

    fn check(text: &str) -> Result<bool, String> {
        eval(&parse(text), &lookup)
    }

    #[test]
    fn comparisons_of_every_kind() {
        assert_eq!(check("x > 0.5"), Ok(true));
        assert_eq!(check("x <= 0.5"), Ok(false));
        assert_eq!(check("x == 0.75"), Ok(true));
        assert_eq!(check("i < 0"), Ok(true));
        assert_eq!(check("i == -3"), Ok(true));
        assert_eq!(check("i >= -2"), Ok(false));
        assert_eq!(check("n != 7u"), Ok(false));
        assert_eq!(check("n == 0x7"), Ok(true));
        assert_eq!(check("b"), Ok(true));
        assert_eq!(check("b == false"), Ok(false));
        assert_eq!(check("!b || n > 6"), Ok(true));
        assert_eq!(check("x > 0.5 && (i > 0 || n == 7)"), Ok(true));
        // `&&` binds tighter than `||`.
        assert_eq!(check("true || false && false"), Ok(true));
        assert_eq!(check("v.x == 1.0 && v[0] == 1"), Ok(true));
    }

    #[test]
    fn nan_is_unordered() {
        assert_eq!(check("v.y == v.y"), Ok(false));
        assert_eq!(check("v.y != v.y"), Ok(true));
        assert_eq!(check("v.y < 0 || v.y >= 0"), Ok(false));
    }

    #[test]
    fn errors_name_the_problem() {
        assert_eq!(
            check("v > 0"),
            Err("`v` is a vec2<f32>, not a scalar: compare one component (`v.x`, `v[0]`)".into())
        );
        assert_eq!(check("q > 0"), Err("no variable `q` in scope".into()));
        assert_eq!(
            check("x"),
            Err("the condition is a number, not a bool (compare it: `x != 0`)".into())
        );
        assert_eq!(
            check("b < true"),
            Err("bools compare only with `==` and `!=`".into())
        );
        assert_eq!(
            check("b == 1"),
            Err("cannot compare a bool with a number".into())
        );
        assert_eq!(
            check("x && b"),
            Err("`&&` needs bools on both sides".into())
        );
    }

    #[test]
    fn literals() {
        assert_eq!(parse("1.5f"), Expr::Literal(Literal::Float(1.5)));
        assert_eq!(parse("-2"), Expr::Literal(Literal::Int(-2)));
        assert_eq!(parse("1e3"), Expr::Literal(Literal::Float(1000.0)));
        assert_eq!(parse("0xffu"), Expr::Literal(Literal::Int(255)));
    }

    #[test]
    fn the_deepest_accepted_condition_evaluates_and_prints() {
        use crate::debug::syntax::MAX_DEPTH;
        let text = format!(
            "{}b{}",
            "!(".repeat(MAX_DEPTH / 2),
            ")".repeat(MAX_DEPTH / 2)
        );
        // An even number of `!`: `b` itself.
        assert_eq!(check(&text), Ok(true));
        assert!(parse(&text).to_string().starts_with("!(!("));
        let chain = format!("b{}", " && b".repeat(MAX_DEPTH));
        assert_eq!(check(&chain), Ok(true));
    }
}
