//! The debugger's small language, shared by commands and conditions: a
//! [`logos`] lexer, a cursor over its tokens, and variable paths.
//!
//! ```text
//! path      := IDENT ("." IDENT | "[" INT "]")*
//! ```
//!
//! Words (`reverse-step` may contain dashes), numbers as written
//! (`42`, `0.5`, `1e-3`, `3u`, `0xff`) and the operators of conditions.
//! Every malformed input is a [`ParseError`] of one line. The command
//! grammar (`command`) and the condition grammar (`expr`) are built on
//! this module; it needs neither.

use super::path::{Path, PathStep};
use logos::Logos;
use std::fmt;

/// A token of the debugger's language.
#[derive(Logos, Clone, Debug, PartialEq)]
#[logos(skip r"[ \t\r\n]+")]
pub enum Token {
    /// A word: a command name (`reverse-step` may contain dashes) or a
    /// WGSL identifier.
    #[regex(r"[A-Za-z_][A-Za-z0-9_]*(-[A-Za-z]+)*", |lex| lex.slice().to_string())]
    Word(String),
    /// A number as written (`42`, `0.5`, `1e-3`, `3u`, `-` is separate).
    #[regex(r"[0-9]+(\.[0-9]*)?([eE][+-]?[0-9]+)?[fiu]?", |lex| lex.slice().to_string())]
    #[regex(r"\.[0-9]+([eE][+-]?[0-9]+)?f?", |lex| lex.slice().to_string())]
    #[regex(r"0[xX][0-9a-fA-F]+[iu]?", |lex| lex.slice().to_string())]
    Number(String),
    #[token(".")]
    Dot,
    #[token("[")]
    LBracket,
    #[token("]")]
    RBracket,
    #[token("(")]
    LParen,
    #[token(")")]
    RParen,
    #[token("<")]
    Lt,
    #[token("<=")]
    Le,
    #[token(">")]
    Gt,
    #[token(">=")]
    Ge,
    #[token("==")]
    Eq,
    #[token("!=")]
    Ne,
    #[token("&&")]
    And,
    #[token("||")]
    Or,
    #[token("!")]
    Not,
    #[token("-")]
    Minus,
}

impl fmt::Display for Token {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        let s = match self {
            Token::Word(w) | Token::Number(w) => return write!(f, "{w}"),
            Token::Dot => ".",
            Token::LBracket => "[",
            Token::RBracket => "]",
            Token::LParen => "(",
            Token::RParen => ")",
            Token::Lt => "<",
            Token::Le => "<=",
            Token::Gt => ">",
            Token::Ge => ">=",
            Token::Eq => "==",
            Token::Ne => "!=",
            Token::And => "&&",
            Token::Or => "||",
            Token::Not => "!",
            Token::Minus => "-",
        };
        f.write_str(s)
    }
}

/// A malformed command: one line saying what is wrong.
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct ParseError(pub String);

impl fmt::Display for ParseError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(&self.0)
    }
}

impl std::error::Error for ParseError {}

/// The longest command or expression accepted, in bytes.
pub const MAX_INPUT: usize = 64 * 1024;

/// The deepest nesting accepted in an expression: each bracket, `!` and
/// `&&` or `||` operator is one level. Parsing and evaluation recurse
/// once per level, so this bounds their stack.
pub const MAX_DEPTH: usize = 256;

/// Split `text` into tokens; an unknown character is an error naming it.
pub fn lex(text: &str) -> Result<Vec<Token>, ParseError> {
    lex_with_columns(text).map(|(tokens, _)| tokens)
}

/// The tokens of `text` and the 1-based column where each starts, with
/// one more column: the end of the text.
pub(crate) fn lex_with_columns(text: &str) -> Result<(Vec<Token>, Vec<usize>), ParseError> {
    if text.len() > MAX_INPUT {
        return Err(ParseError(format!(
            "the input is {} bytes long; at most {MAX_INPUT} are accepted",
            text.len()
        )));
    }
    let mut lexer = Token::lexer(text);
    let mut tokens = Vec::new();
    let mut columns = Vec::new();
    while let Some(token) = lexer.next() {
        match token {
            Ok(t) => {
                tokens.push(t);
                columns.push(lexer.span().start + 1);
            }
            Err(()) => {
                // Control characters (a NUL byte) are shown escaped.
                let shown: String = lexer
                    .slice()
                    .chars()
                    .flat_map(|c| match c.is_control() {
                        true => c.escape_default().collect::<Vec<_>>(),
                        false => vec![c],
                    })
                    .collect();
                return Err(ParseError(format!(
                    "unexpected `{shown}` at column {}",
                    lexer.span().start + 1
                )));
            }
        }
    }
    columns.push(text.len() + 1);
    Ok((tokens, columns))
}

/// Parse `text` as a variable path alone (`n`, `color.rgb`, `a[2].pos`).
pub fn parse_path_text(text: &str) -> Result<Path, ParseError> {
    let (tokens, columns) = lex_with_columns(text)?;
    let mut p = Parser::new(&tokens, &columns);
    let path = parse_path(&mut p)?;
    if let Some(extra) = p.peek() {
        return Err(ParseError(format!("unexpected `{extra}` after `{path}`")));
    }
    Ok(path)
}

/// A cursor over tokens (for a command: the tokens after its name).
pub(crate) struct Parser<'t> {
    pub(crate) tokens: &'t [Token],
    /// The column of each token, and of the end of the text.
    columns: &'t [usize],
    pub(crate) pos: usize,
    /// Levels of nesting entered (at most [`MAX_DEPTH`]).
    depth: usize,
}

impl<'t> Parser<'t> {
    /// A cursor at the first of `tokens`, which start at `columns` (one
    /// more column: where the text ends).
    pub(crate) fn new(tokens: &'t [Token], columns: &'t [usize]) -> Self {
        Parser {
            tokens,
            columns,
            pos: 0,
            depth: 0,
        }
    }

    /// The 1-based column of the next token (or of the text's end).
    pub(crate) fn column(&self) -> usize {
        let last = self.columns.last().copied().unwrap_or(1);
        self.columns.get(self.pos).copied().unwrap_or(last)
    }

    /// Enter one more level of nesting at the next token, or an error
    /// naming its column beyond [`MAX_DEPTH`] levels.
    pub(crate) fn enter(&mut self) -> Result<(), ParseError> {
        if self.depth >= MAX_DEPTH {
            return Err(ParseError(format!(
                "the expression nests deeper than {MAX_DEPTH} levels (brackets, `!`, `&&` and `||`) at column {}",
                self.column()
            )));
        }
        self.depth += 1;
        Ok(())
    }

    /// Leave `levels` levels of nesting.
    pub(crate) fn leave(&mut self, levels: usize) {
        self.depth = self.depth.saturating_sub(levels);
    }

    pub(crate) fn peek(&self) -> Option<&Token> {
        self.tokens.get(self.pos)
    }

    pub(crate) fn next(&mut self) -> Option<&Token> {
        let t = self.tokens.get(self.pos);
        self.pos += 1;
        t
    }

    pub(crate) fn at_end(&self) -> bool {
        self.pos >= self.tokens.len()
    }

    /// A non-negative decimal integer, or `message` as the error.
    pub(crate) fn integer(&mut self, message: &str) -> Result<u32, ParseError> {
        match self.next() {
            Some(Token::Number(n)) => {
                whole_number(n).map_err(|why| ParseError(format!("`{}` {why}: {message}", cut(n))))
            }
            Some(Token::Minus) => Err(ParseError(format!("{message} (not a negative number)"))),
            _ => Err(ParseError(message.to_string())),
        }
    }
}

/// `text` as a `u32`, or why not ("is not a whole number", "is too
/// large").
fn whole_number(text: &str) -> Result<u32, String> {
    if text.is_empty() || !text.bytes().all(|b| b.is_ascii_digit()) {
        return Err("is not a whole number".into());
    }
    text.parse::<u32>()
        .map_err(|_| format!("is too large (at most {})", u32::MAX))
}

/// At most 40 characters of `text`, for a message.
pub(crate) fn cut(text: &str) -> String {
    match text.char_indices().nth(40) {
        Some((at, _)) => format!("{}...", &text[..at]),
        None => text.to_string(),
    }
}

/// `IDENT ("." IDENT | "[" INT "]")*`.
pub(crate) fn parse_path(p: &mut Parser<'_>) -> Result<Path, ParseError> {
    let root = match p.next() {
        Some(Token::Word(w)) => w.clone(),
        Some(other) => {
            return Err(ParseError(format!(
                "expected a variable name, found `{other}`"
            )))
        }
        None => return Err(ParseError("expected a variable name".into())),
    };
    let mut steps = Vec::new();
    loop {
        match p.peek() {
            Some(Token::Dot) => {
                p.pos += 1;
                match p.next() {
                    Some(Token::Word(w)) => steps.push(PathStep::Member(w.clone())),
                    _ => {
                        return Err(ParseError(format!(
                            "expected a member or swizzle after `.` in `{root}`"
                        )))
                    }
                }
            }
            // `v.3` lexes as `v` and the number `.3`.
            Some(Token::Number(n)) if n.starts_with('.') => {
                return Err(ParseError(format!(
                    "expected a member or swizzle after `.` in `{root}`"
                )))
            }
            Some(Token::LBracket) => {
                p.pos += 1;
                let index = match p.next() {
                    Some(Token::Number(n)) => whole_number(n.trim_end_matches(['u', 'i']))
                        .map_err(|why| ParseError(format!("index `{}` {why}", cut(n))))?,
                    _ => {
                        return Err(ParseError(
                            "expected a constant index after `[`, e.g. `a[2]`".into(),
                        ))
                    }
                };
                if p.next() != Some(&Token::RBracket) {
                    return Err(ParseError("expected `]` after the index".into()));
                }
                steps.push(PathStep::Index(index));
            }
            _ => break,
        }
    }
    Ok(Path { root, steps })
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn lexes_words_numbers_and_operators() {
        let t = lex("reverse-step x.y[2] <= -0.5e3 && 3u != .5").unwrap();
        assert_eq!(
            t,
            vec![
                Token::Word("reverse-step".into()),
                Token::Word("x".into()),
                Token::Dot,
                Token::Word("y".into()),
                Token::LBracket,
                Token::Number("2".into()),
                Token::RBracket,
                Token::Le,
                Token::Minus,
                Token::Number("0.5e3".into()),
                Token::And,
                Token::Number("3u".into()),
                Token::Ne,
                Token::Number(".5".into()),
            ]
        );
        // `x-1` is not a command word with a dash.
        assert_eq!(
            lex("x-1").unwrap(),
            vec![
                Token::Word("x".into()),
                Token::Minus,
                Token::Number("1".into())
            ]
        );
        assert_eq!(lex("print $x").unwrap_err().0, "unexpected `$` at column 7");
    }
}
