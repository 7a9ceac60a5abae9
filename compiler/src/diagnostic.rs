//! Errors about user WGSL, with file, line, column and a source excerpt.
//!
//! Every error the compiler reports is a [`Diagnostic`]. naga's own errors
//! (parsing, validation, override processing) keep naga's rendering; the
//! compiler's own errors ("unsupported: ...", internal errors) are rendered
//! by the same code, by wrapping them in a [`naga::WithSpan`], so all
//! excerpts look alike.

use naga::{Span, WithSpan};
use std::fmt;

/// A compile error with its source location.
///
/// `line` and `column` are 1-based (the column counts bytes, as naga's
/// [`naga::SourceLocation`] does); both are 0 when the error has no location
/// (internal errors, unknown entry points).
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct Diagnostic {
    /// One-line description, without location.
    pub message: String,
    pub file: String,
    pub line: u32,
    pub column: u32,
    /// The source excerpt (naga / codespan style), empty without a location.
    rendered: String,
}

impl Diagnostic {
    /// An error at `span` of `source` (no excerpt when the span is undefined).
    pub(crate) fn at(file: &str, source: &str, span: Span, message: String) -> Diagnostic {
        if span.to_range().is_none_or(|r| r.end > source.len()) {
            return Diagnostic::without_location(file, message);
        }
        let loc = span.location(source);
        let error = WithSpan::new(Message(message.clone())).with_span(span, "");
        let rendered = strip_header(&error.emit_to_string_with_path(source, file));
        Diagnostic {
            message,
            file: file.to_string(),
            line: loc.line_number,
            column: loc.line_position,
            rendered,
        }
    }

    /// An error that has no place in the source.
    pub(crate) fn without_location(file: &str, message: String) -> Diagnostic {
        Diagnostic {
            message,
            file: file.to_string(),
            line: 0,
            column: 0,
            rendered: String::new(),
        }
    }

    /// A compiler bug: never the user's fault, reported instead of panicking.
    pub(crate) fn internal(
        file: &str,
        source: &str,
        span: Span,
        message: impl fmt::Display,
    ) -> Diagnostic {
        Diagnostic::at(
            file,
            source,
            span,
            format!("internal compiler error: {message}"),
        )
    }

    /// A WGSL parse error.
    pub(crate) fn from_parse(
        file: &str,
        source: &str,
        error: &naga::front::wgsl::ParseError,
    ) -> Diagnostic {
        // The first label with a place in the source (naga's `location`
        // takes the first label, which may have none).
        let loc = error
            .labels()
            .map(|(span, _)| span)
            .find(|span| span.to_range().is_some_and(|r| r.end <= source.len()))
            .map(|span| span.location(source));
        Diagnostic {
            message: error.message().to_string(),
            file: file.to_string(),
            line: loc.map_or(0, |l| l.line_number),
            column: loc.map_or(0, |l| l.line_position),
            rendered: strip_header(&error.emit_to_string_with_path(source, file)),
        }
    }

    /// A naga validation error (also used for errors of override processing).
    ///
    /// The message joins the chain of causes (`Function [0] 'main' is invalid:
    /// Expression [3] is invalid: ...`); the location is the innermost span,
    /// which is the most specific one.
    pub(crate) fn from_validation<E: std::error::Error>(
        file: &str,
        source: &str,
        error: &WithSpan<E>,
    ) -> Diagnostic {
        let mut message = error.as_inner().to_string();
        let mut cause: Option<&dyn std::error::Error> = error.as_inner().source();
        while let Some(c) = cause {
            message.push_str(": ");
            message.push_str(&c.to_string());
            cause = c.source();
        }
        let loc = error
            .spans()
            .filter(|(span, _)| span.to_range().is_some_and(|r| r.end <= source.len()))
            .last()
            .map(|(span, _)| span.location(source));
        Diagnostic {
            message,
            file: file.to_string(),
            line: loc.map_or(0, |l| l.line_number),
            column: loc.map_or(0, |l| l.line_position),
            rendered: strip_header(&error.emit_to_string_with_path(source, file)),
        }
    }

    /// The source excerpt, as naga renders it (may be empty).
    pub fn excerpt(&self) -> &str {
        &self.rendered
    }
}

impl fmt::Display for Diagnostic {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        if self.line == 0 {
            write!(f, "{}: error: {}", self.file, self.message)?;
        } else {
            write!(
                f,
                "{}:{}:{}: error: {}",
                self.file, self.line, self.column, self.message
            )?;
        }
        if !self.rendered.is_empty() {
            write!(f, "\n{}", self.rendered.trim_end())?;
        }
        Ok(())
    }
}

impl std::error::Error for Diagnostic {}

/// A plain message, so that our own errors can use naga's renderer.
#[derive(Debug)]
struct Message(String);

impl fmt::Display for Message {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(&self.0)
    }
}

impl std::error::Error for Message {}

/// Drop the `error: message` line codespan starts with: [`Diagnostic`]'s
/// `Display` prints its own header with the location.
fn strip_header(rendered: &str) -> String {
    match rendered.split_once('\n') {
        Some((first, rest)) if first.starts_with("error") => rest.to_string(),
        _ => rendered.to_string(),
    }
}

/// The byte offset where `span` starts (0 when undefined).
pub(crate) fn span_start(span: Span) -> u32 {
    span.to_range().map_or(0, |r| r.start as u32)
}

/// Line and column lookup for debug locations: naga's [`Span::location`]
/// rescans the source on every call, which is quadratic over a program.
pub(crate) struct LineIndex {
    starts: Vec<u32>,
}

impl LineIndex {
    pub(crate) fn new(source: &str) -> LineIndex {
        let mut starts = vec![0];
        starts.extend(source.match_indices('\n').map(|(i, _)| i as u32 + 1));
        LineIndex { starts }
    }

    /// 1-based line and (byte) column of `span`'s start, as naga computes
    /// them; `(0, 0)` for an undefined span.
    pub(crate) fn location(&self, span: Span) -> wgsim_vm::bytecode::SourceLoc {
        let Some(range) = span.to_range() else {
            return wgsim_vm::bytecode::SourceLoc::default();
        };
        let offset = range.start as u32;
        let line = self.starts.partition_point(|&s| s <= offset);
        let start = self.starts[line.saturating_sub(1)];
        wgsim_vm::bytecode::SourceLoc {
            line: line as u32,
            column: offset - start + 1,
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn line_index_matches_naga() {
        let source = "fn a() {}\n\n  fn b() {\n    let x = 1;\n}\n";
        let index = LineIndex::new(source);
        for start in 0..source.len() as u32 {
            let span = Span::new(start, start + 1);
            let naga = span.location(source);
            let ours = index.location(span);
            assert_eq!(
                (ours.line, ours.column),
                (naga.line_number, naga.line_position),
                "offset {start}"
            );
        }
    }

    #[test]
    fn own_error_renders_location_and_excerpt() {
        let source = "fn main() {\n    let x = 1;\n}\n";
        let d = Diagnostic::at(
            "a.wgsl",
            source,
            Span::new(20, 25),
            "unsupported: thing".into(),
        );
        assert_eq!((d.line, d.column), (2, 9));
        let text = d.to_string();
        assert!(
            text.starts_with("a.wgsl:2:9: error: unsupported: thing\n"),
            "{text}"
        );
        assert!(text.contains("let x = 1;"), "{text}");
        assert!(text.contains("^^^^^"), "{text}");
    }

    #[test]
    fn without_location_has_no_line() {
        let d = Diagnostic::without_location("a.wgsl", "no entry point".into());
        assert_eq!(d.to_string(), "a.wgsl: error: no entry point");
    }
}
