//! The debugger's command language: a small recursive-descent parser over
//! the tokens of [`super::syntax`], with conditions from [`super::expr`].
//!
//! ```text
//! command   := "break" LINE ["if" expr] | "break" ("nan" | "race") ["any"] | "break" "diverge"
//!            | "delete" N | "step" | "next" | "finish" | "stepi"
//!            | "reverse-step" | "reverse-continue" | "continue" | "run"
//!            | "print" [path] | "lanes" path | "bt" | "history" | "list" [LINE] | "disasm"
//!            | "watch" [path] | "info" ("breakpoints" | "locals" | "watch")
//!            | "help" | "quit"
//! path      := IDENT ("." IDENT | "[" INT "]")*
//! ```
//!
//! Every command has a short alias (`b`, `d`, `s`, `n`, `fin`, `si`, `rs`,
//! `rc`, `c`, `r`, `p`, `l`, `i b`, `h`, `q`), as in gdb. Every malformed
//! command is a [`ParseError`] of one line.
//!
//! The top of the language's modules (`path` < `syntax` < `value` <
//! `expr` < `command`). The lexer and the path parser live in
//! [`super::syntax`]; their public items are re-exported here, where they
//! were first defined.

use super::expr::{self, Expr};
use super::path::Path;
pub use super::syntax::{lex, parse_path_text, ParseError, Token};
use super::syntax::{lex_with_columns, parse_path, Parser};

/// What a breakpoint stops on.
#[derive(Clone, Debug, PartialEq)]
pub enum BreakKind {
    /// Entering a source line, optionally only when a condition holds.
    Line { line: u32, condition: Option<Expr> },
    /// The first instruction that produces a NaN or an infinity from
    /// finite operands, in the selected lane (`any_lane` false) or in any
    /// active lane of the warp.
    Nan { any_lane: bool },
    /// An access to workgroup or storage memory that races with an earlier
    /// access by another invocation (see [`crate::check::races`]), in the
    /// selected lane or in any lane of the warp.
    Race { any_lane: bool },
    /// A branch where the active lanes of the warp split.
    Diverge,
}

/// What `info` shows.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum InfoTopic {
    Breakpoints,
    Locals,
    Watch,
}

/// One parsed command.
#[derive(Clone, Debug, PartialEq)]
pub enum Command {
    Break(BreakKind),
    Delete(u32),
    Step,
    Next,
    Finish,
    StepInstruction,
    ReverseStep,
    ReverseContinue,
    Continue,
    Run,
    /// `print` alone: every variable in scope.
    Print(Option<Path>),
    Lanes(Path),
    Backtrace,
    /// The pixel history of the debugged fragment.
    History,
    /// `list` around the current line, or around a given line.
    List(Option<u32>),
    Disasm,
    /// `watch` alone: the history of every watched variable.
    Watch(Option<Path>),
    Info(InfoTopic),
    Help,
    Quit,
}

/// Parse one command line. An empty line is `Ok(None)` (the front end
/// repeats nothing: there is no implicit command).
pub fn parse(text: &str) -> Result<Option<Command>, ParseError> {
    let (tokens, columns) = lex_with_columns(text)?;
    let Some((first, rest)) = tokens.split_first() else {
        return Ok(None);
    };
    let Token::Word(name) = first else {
        return Err(ParseError(format!(
            "expected a command, found `{first}` (try `help`)"
        )));
    };
    let mut p = Parser::new(rest, &columns[1..]);
    let command = match name.as_str() {
        "break" | "b" => Command::Break(p.break_kind()?),
        "delete" | "d" => {
            let n = p.integer("`delete` needs a breakpoint number, e.g. `delete 1`")?;
            Command::Delete(n)
        }
        "step" | "s" => Command::Step,
        "next" | "n" => Command::Next,
        "finish" | "fin" => Command::Finish,
        "stepi" | "si" => Command::StepInstruction,
        "reverse-step" | "rs" => Command::ReverseStep,
        "reverse-continue" | "rc" => Command::ReverseContinue,
        "continue" | "c" => Command::Continue,
        "run" | "r" => Command::Run,
        "print" | "p" => Command::Print(p.optional_path()?),
        "lanes" => match p.optional_path()? {
            Some(path) => Command::Lanes(path),
            None => {
                return Err(ParseError(
                    "`lanes` needs a variable, e.g. `lanes x`".into(),
                ))
            }
        },
        "bt" | "backtrace" | "where" => Command::Backtrace,
        "history" => Command::History,
        "list" | "l" => {
            if p.at_end() {
                Command::List(None)
            } else {
                Command::List(Some(
                    p.integer("`list` takes a line number, e.g. `list 10`")?,
                ))
            }
        }
        "disasm" | "x" => Command::Disasm,
        "watch" | "w" => Command::Watch(p.optional_path()?),
        "info" | "i" => Command::Info(p.info_topic()?),
        "help" | "h" | "?" => Command::Help,
        "quit" | "q" | "exit" => Command::Quit,
        other => {
            return Err(ParseError(format!(
                "unknown command `{other}` (try `help`)"
            )))
        }
    };
    if let Some(extra) = p.peek() {
        return Err(ParseError(format!(
            "unexpected `{}` after `{name}` command",
            super::syntax::cut(&extra.to_string())
        )));
    }
    Ok(Some(command))
}

/// The parts of the commands' grammar.
impl Parser<'_> {
    fn break_kind(&mut self) -> Result<BreakKind, ParseError> {
        const USAGE: &str =
            "`break` needs a line number, `nan`, `race` or `diverge`, e.g. `break 12 if x > 0.5`";
        match self.peek() {
            Some(Token::Word(w)) if w == "nan" || w == "race" => {
                let race = w == "race";
                self.pos += 1;
                let any_lane = match self.peek() {
                    Some(Token::Word(w)) if w == "any" => {
                        self.pos += 1;
                        true
                    }
                    Some(Token::Word(w)) if w == "lane" => {
                        self.pos += 1;
                        false
                    }
                    _ => false,
                };
                Ok(if race {
                    BreakKind::Race { any_lane }
                } else {
                    BreakKind::Nan { any_lane }
                })
            }
            Some(Token::Word(w)) if w == "diverge" || w == "divergence" => {
                self.pos += 1;
                Ok(BreakKind::Diverge)
            }
            Some(Token::Number(_)) => {
                let line = self.integer(USAGE)?;
                if line == 0 {
                    return Err(ParseError("line numbers start at 1".into()));
                }
                let condition = match self.peek() {
                    None => None,
                    Some(Token::Word(w)) if w == "if" => {
                        self.pos += 1;
                        if self.at_end() {
                            return Err(ParseError(
                                "`if` needs a condition, e.g. `break 12 if i == 3`".into(),
                            ));
                        }
                        Some(expr::parse_expr(self)?)
                    }
                    Some(other) => {
                        return Err(ParseError(format!(
                            "expected `if` after the line number, found `{other}`"
                        )))
                    }
                };
                Ok(BreakKind::Line { line, condition })
            }
            Some(Token::Minus) => Err(ParseError(format!("{USAGE} (not a negative number)"))),
            _ => Err(ParseError(USAGE.into())),
        }
    }

    fn optional_path(&mut self) -> Result<Option<Path>, ParseError> {
        if self.at_end() {
            return Ok(None);
        }
        parse_path(self).map(Some)
    }

    fn info_topic(&mut self) -> Result<InfoTopic, ParseError> {
        const USAGE: &str = "`info` takes `breakpoints`, `locals` or `watch`";
        match self.next() {
            Some(Token::Word(w)) => match w.as_str() {
                "breakpoints" | "break" | "b" => Ok(InfoTopic::Breakpoints),
                "locals" | "l" => Ok(InfoTopic::Locals),
                "watch" | "w" => Ok(InfoTopic::Watch),
                _ => Err(ParseError(format!("{USAGE}, not `{w}`"))),
            },
            _ => Err(ParseError(USAGE.into())),
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::debug::expr::{CmpOp, Literal};
    use crate::debug::path::PathStep;

    fn ok(text: &str) -> Command {
        parse(text).unwrap().unwrap()
    }

    fn err(text: &str) -> String {
        parse(text).unwrap_err().0
    }

    fn path(root: &str, steps: Vec<PathStep>) -> Path {
        Path {
            root: root.into(),
            steps,
        }
    }

    #[test]
    fn parses_every_command() {
        assert_eq!(
            ok("break 42"),
            Command::Break(BreakKind::Line {
                line: 42,
                condition: None
            })
        );
        assert_eq!(
            ok("b 42 if n.z < 0"),
            Command::Break(BreakKind::Line {
                line: 42,
                condition: Some(Expr::Cmp(
                    CmpOp::Lt,
                    Box::new(Expr::Path(path("n", vec![PathStep::Member("z".into())]))),
                    Box::new(Expr::Literal(Literal::Int(0))),
                ))
            })
        );
        assert_eq!(
            ok("break nan"),
            Command::Break(BreakKind::Nan { any_lane: false })
        );
        assert_eq!(
            ok("break nan any"),
            Command::Break(BreakKind::Nan { any_lane: true })
        );
        assert_eq!(ok("break diverge"), Command::Break(BreakKind::Diverge));
        assert_eq!(ok("delete 3"), Command::Delete(3));
        assert_eq!(ok("d 1"), Command::Delete(1));
        for (text, c) in [
            ("step", Command::Step),
            ("s", Command::Step),
            ("next", Command::Next),
            ("n", Command::Next),
            ("finish", Command::Finish),
            ("stepi", Command::StepInstruction),
            ("si", Command::StepInstruction),
            ("reverse-step", Command::ReverseStep),
            ("rs", Command::ReverseStep),
            ("reverse-continue", Command::ReverseContinue),
            ("rc", Command::ReverseContinue),
            ("continue", Command::Continue),
            ("c", Command::Continue),
            ("run", Command::Run),
            ("bt", Command::Backtrace),
            ("history", Command::History),
            ("backtrace", Command::Backtrace),
            ("list", Command::List(None)),
            ("list 7", Command::List(Some(7))),
            ("disasm", Command::Disasm),
            ("watch", Command::Watch(None)),
            ("print", Command::Print(None)),
            ("info breakpoints", Command::Info(InfoTopic::Breakpoints)),
            ("i b", Command::Info(InfoTopic::Breakpoints)),
            ("info locals", Command::Info(InfoTopic::Locals)),
            ("info watch", Command::Info(InfoTopic::Watch)),
            ("help", Command::Help),
            ("quit", Command::Quit),
            ("q", Command::Quit),
        ] {
            assert_eq!(ok(text), c, "{text}");
        }
        assert_eq!(ok("print v"), Command::Print(Some(path("v", vec![]))));
        assert_eq!(
            ok("p v.x"),
            Command::Print(Some(path("v", vec![PathStep::Member("x".into())])))
        );
        assert_eq!(
            ok("print a[2].pos.xy"),
            Command::Print(Some(path(
                "a",
                vec![
                    PathStep::Index(2),
                    PathStep::Member("pos".into()),
                    PathStep::Member("xy".into())
                ]
            )))
        );
        assert_eq!(ok("lanes v"), Command::Lanes(path("v", vec![])));
        assert_eq!(ok("watch acc"), Command::Watch(Some(path("acc", vec![]))));
        assert_eq!(parse("   ").unwrap(), None);
    }

    #[test]
    fn every_error_is_one_line() {
        let cases = [
            ("frobnicate", "unknown command `frobnicate` (try `help`)"),
            ("42", "expected a command, found `42` (try `help`)"),
            (
                "break",
                "`break` needs a line number, `nan`, `race` or `diverge`, e.g. `break 12 if x > 0.5`",
            ),
            (
                "break foo",
                "`break` needs a line number, `nan`, `race` or `diverge`, e.g. `break 12 if x > 0.5`",
            ),
            ("break 0", "line numbers start at 1"),
            (
                "break 4 when x",
                "expected `if` after the line number, found `when`",
            ),
            (
                "break 4 if",
                "`if` needs a condition, e.g. `break 12 if i == 3`",
            ),
            ("break 4 if x <", "expected a value after `<`"),
            ("break 4 if (x < 1", "expected `)` at column 18"),
            ("break 4 if x < 1 1", "unexpected `1` after `break` command"),
            (
                "delete",
                "`delete` needs a breakpoint number, e.g. `delete 1`",
            ),
            (
                "delete 1.5",
                "`1.5` is not a whole number: `delete` needs a breakpoint number, e.g. `delete 1`",
            ),
            ("step 2", "unexpected `2` after `step` command"),
            ("lanes", "`lanes` needs a variable, e.g. `lanes x`"),
            ("print 3", "expected a variable name, found `3`"),
            ("print v.", "expected a member or swizzle after `.` in `v`"),
            ("print v.3", "expected a member or swizzle after `.` in `v`"),
            (
                "print a[i]",
                "expected a constant index after `[`, e.g. `a[2]`",
            ),
            ("print a[1", "expected `]` after the index"),
            ("print a[1.5]", "index `1.5` is not a whole number"),
            ("list x", "`list` takes a line number, e.g. `list 10`"),
            ("info", "`info` takes `breakpoints`, `locals` or `watch`"),
            (
                "info cats",
                "`info` takes `breakpoints`, `locals` or `watch`, not `cats`",
            ),
            ("print #", "unexpected `#` at column 7"),
        ];
        for (text, message) in cases {
            let e = err(text);
            assert_eq!(e, message, "{text}");
            assert!(!e.contains('\n'));
        }
    }

    #[test]
    fn nesting_is_bounded_with_the_column() {
        use crate::debug::syntax::MAX_DEPTH;
        // At the limit it parses; one more level is refused where it
        // starts, however deep the input goes.
        let ok_depth = format!(
            "break 3 if {}x == 1{}",
            "(".repeat(MAX_DEPTH),
            ")".repeat(MAX_DEPTH)
        );
        assert!(parse(&ok_depth).is_ok(), "{:?}", parse(&ok_depth));
        for n in [MAX_DEPTH + 1, 10_000, 30_000] {
            let text = format!("break 3 if {}x == 1{}", "(".repeat(n), ")".repeat(n));
            let e = err(&text);
            let column = "break 3 if ".len() + MAX_DEPTH + 1;
            assert_eq!(
                e,
                format!("the expression nests deeper than {MAX_DEPTH} levels (brackets, `!`, `&&` and `||`) at column {column}")
            );
            let nots = format!("break 3 if {}b", "!".repeat(n));
            assert!(
                err(&nots).contains(&format!("at column {column}")),
                "{}",
                err(&nots)
            );
            let chain = format!("break 3 if b{}", " && b".repeat(n.min(12_000)));
            assert!(
                err(&chain).contains("nests deeper than 256"),
                "{}",
                err(&chain)
            );
            let mixed = format!("break 3 if {}b", "!(".repeat(n));
            assert!(err(&mixed).contains("nests deeper than 256"));
        }
        // Unbalanced input fails at its end, without recursing further.
        assert_eq!(
            err(&format!("break 3 if {}b", "(".repeat(200))),
            format!("expected `)` at column {}", "break 3 if ".len() + 202)
        );
        // `-` takes only a number, and indices only constants: these do
        // not nest at all.
        assert_eq!(
            err("break 3 if x == ------1"),
            "expected a number after `-`, found `-` at column 18"
        );
        assert_eq!(
            err(&format!("print {}0{}", "a[".repeat(1000), "]".repeat(1000))),
            "expected a constant index after `[`, e.g. `a[2]`"
        );
    }

    #[test]
    fn hostile_numbers_and_text_are_clean_errors() {
        assert_eq!(
            err("break 99999999999999999999"),
            "`99999999999999999999` is too large (at most 4294967295): `break` needs a line number, `nan`, `race` or `diverge`, e.g. `break 12 if x > 0.5`"
        );
        assert_eq!(
            err("break 4294967296"),
            "`4294967296` is too large (at most 4294967295): `break` needs a line number, `nan`, `race` or `diverge`, e.g. `break 12 if x > 0.5`"
        );
        assert_eq!(
            ok("break 4294967295"),
            Command::Break(BreakKind::Line {
                line: u32::MAX,
                condition: None
            })
        );
        assert!(err("break -1").ends_with("(not a negative number)"));
        assert!(err("delete -1").ends_with("(not a negative number)"));
        assert!(err("list -5").ends_with("(not a negative number)"));
        assert_eq!(
            err("step 18446744073709551616"),
            "unexpected `18446744073709551616` after `step` command"
        );
        assert!(err(&format!("delete {}", "9".repeat(5000))).contains("is too large"));
        assert!(err(&format!("delete {}", "9".repeat(5000))).len() < 200);
        assert_eq!(
            err("print a[99999999999]"),
            "index `99999999999` is too large (at most 4294967295)"
        );
        // Literals beyond i64 become floats; beyond f64, infinities.
        assert!(parse("break 3 if x > 99999999999999999999999").is_ok());
        assert!(parse(&format!("break 3 if x > 1{}", "0".repeat(400))).is_ok());
        assert!(parse("break 3 if x > -9223372036854775808").is_ok());
        assert!(err("break 3 if x > 0xffffffffffffffffff").contains("is not a number"));
        // NUL and other control characters are named, escaped.
        assert_eq!(err("print x\0"), "unexpected `\\u{0}` at column 8");
        assert_eq!(err("\u{7}step"), "unexpected `\\u{7}` at column 1");
        assert_eq!(err("print é"), "unexpected `é` at column 7");
        // A megabyte of input is refused before it is lexed.
        let long = format!("print {}", "x".repeat(1 << 20));
        assert_eq!(
            err(&long),
            "the input is 1048582 bytes long; at most 65536 are accepted"
        );
        // Long but accepted input does not echo itself back whole.
        let e = err(&format!("step {}", "y".repeat(60_000)));
        assert!(e.len() < 200, "{}", e.len());
    }
}
