//! The debugger's command language: a small recursive-descent parser over
//! the tokens of [`super::syntax`], with conditions from [`super::expr`].
//!
//! ```text
//! command   := "break" LINE ["if" expr] | "break" "nan" ["any"] | "break" "diverge"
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
use super::syntax::{parse_path, Parser};

/// What a breakpoint stops on.
#[derive(Clone, Debug, PartialEq)]
pub enum BreakKind {
    /// Entering a source line, optionally only when a condition holds.
    Line { line: u32, condition: Option<Expr> },
    /// The first instruction that produces a NaN or an infinity from
    /// finite operands, in the selected lane (`any_lane` false) or in any
    /// active lane of the warp.
    Nan { any_lane: bool },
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
    let tokens = lex(text)?;
    let Some((first, rest)) = tokens.split_first() else {
        return Ok(None);
    };
    let Token::Word(name) = first else {
        return Err(ParseError(format!(
            "expected a command, found `{first}` (try `help`)"
        )));
    };
    let mut p = Parser {
        tokens: rest,
        pos: 0,
    };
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
            "unexpected `{extra}` after `{name}` command"
        )));
    }
    Ok(Some(command))
}

/// The parts of the commands' grammar.
impl Parser<'_> {
    fn break_kind(&mut self) -> Result<BreakKind, ParseError> {
        const USAGE: &str =
            "`break` needs a line number, `nan` or `diverge`, e.g. `break 12 if x > 0.5`";
        match self.peek() {
            Some(Token::Word(w)) if w == "nan" => {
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
                Ok(BreakKind::Nan { any_lane })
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
                "`break` needs a line number, `nan` or `diverge`, e.g. `break 12 if x > 0.5`",
            ),
            (
                "break foo",
                "`break` needs a line number, `nan` or `diverge`, e.g. `break 12 if x > 0.5`",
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
            ("break 4 if (x < 1", "expected `)`"),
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
}
