//! A place for naga's parse errors that have none.
//!
//! naga 30 reports some errors it finds while lowering a function without
//! a span: the typifier's (`Invalid access into expression [1], indexed:
//! true` for `x[1]` on a scalar, `Invalid sub-access into type ...` for an
//! index chain deeper than the type). They are found again here by
//! parsing truncated copies of the source: naga lowers a function's
//! statements in order and stops at the first error, so a copy whose body
//! ends after statement `k` (the blocks left open closed again) reports
//! the same error exactly when statement `k` or an earlier one holds it.
//! A binary search over the statements of each function, then over the
//! statements inside the compound statement found, narrows it to one
//! simple statement, or to the header (`if` condition, loop header) of a
//! compound one, whose span is returned.
//!
//! Errors outside function bodies (in a `const` initializer, say) are not
//! located. Each step parses the module once; the search takes a number
//! of parses logarithmic in the number of functions and of statements per
//! nesting level, within a bound on the text parsed in all.

use naga::Span;

/// The most source text all the parses of one search may read together
/// (64 MiB: some 6 000 parses of a 10 KiB shader, 64 of a 1 MiB one), so
/// that the error path of a huge module stays short.
const MAX_PARSED_BYTES: usize = 64 << 20;

/// The span of the statement of `source` that makes naga report
/// `message` without a span, if one is found.
pub(crate) fn spanless_parse_error(source: &str, message: &str) -> Option<Span> {
    let scan = Scan::new(source);
    let mut budget = MAX_PARSED_BYTES;
    let mut reports = |text: &str| -> Option<bool> {
        budget = budget.checked_sub(text.len())?;
        Some(match naga::front::wgsl::parse_str(text) {
            Ok(_) => false,
            Err(e) => e.message() == message && e.labels().next().is_none(),
        })
    };
    // The function: the first `k` such that emptying the bodies of the
    // functions after it (their signatures stay, so calls still resolve)
    // keeps the error.
    let bodies = scan.function_bodies();
    let emptied_after = |k: usize| -> String {
        let mut text = String::with_capacity(source.len());
        let mut from = 0;
        for b in &bodies[k + 1..] {
            text.push_str(&source[from..=b.open]);
            from = b.close;
        }
        text.push_str(&source[from..]);
        text
    };
    let (mut lo, mut hi) = (0usize, bodies.len());
    while lo < hi {
        let mid = (lo + hi) / 2;
        if reports(&emptied_after(mid))? {
            hi = mid;
        } else {
            lo = mid + 1;
        }
    }
    let body = *bodies.get(lo)?;
    narrow(source, &scan, body, &mut reports)
}

/// Find the statement of the block `block` (known to hold the error) that
/// holds it, descending into compound statements.
fn narrow(
    source: &str,
    scan: &Scan,
    mut block: Block,
    reports: &mut dyn FnMut(&str) -> Option<bool>,
) -> Option<Span> {
    loop {
        // Candidate cut points, in order: after each statement of the
        // block. The copy cut after statement `k` closes the blocks open
        // there and goes on after the function's body.
        let statements = scan.statements(block);
        let tail = &source[block.function_close + 1..];
        let cut = |at: usize| -> String {
            let open = scan.depth_at(at) - scan.depth_at(block.function_open);
            format!("{}{}{}", &source[..at], "}".repeat(open), tail)
        };
        // The first statement whose inclusion makes the error appear.
        let (mut lo, mut hi) = (0usize, statements.len());
        while lo < hi {
            let mid = (lo + hi) / 2;
            if reports(&cut(statements[mid].end))? {
                hi = mid;
            } else {
                lo = mid + 1;
            }
        }
        let statement = *statements.get(lo)?;
        // A compound statement: is it in one of its blocks, or in a header?
        let inner = scan.blocks_in(statement, block.function_open, block.function_close);
        let mut found = None;
        for b in inner {
            // The header before this block, with the block left empty.
            if reports(&cut(b.open + 1))? {
                return Some(trimmed(scan, statement.start, b.open));
            }
            if reports(&cut(b.close))? {
                found = Some(b);
                break;
            }
        }
        match found {
            Some(b) => block = b,
            None => return Some(trimmed(scan, statement.start, statement.end)),
        }
    }
}

/// The span of `start..end` without the white space and comments around it.
fn trimmed(scan: &Scan, mut start: usize, mut end: usize) -> Span {
    let blank = |i: usize| scan.text[i].is_ascii_whitespace() || !scan.is_code(i);
    while start < end && blank(start) {
        start += 1;
    }
    while end > start && blank(end - 1) {
        end -= 1;
    }
    Span::new(start as u32, end as u32)
}

/// A `{ ... }` block: the byte offsets of its braces, and those of the
/// body of the function it is in.
#[derive(Clone, Copy, Debug)]
struct Block {
    open: usize,
    close: usize,
    function_open: usize,
    function_close: usize,
}

/// A statement: `start..end` (after its `;` or its last `}`).
#[derive(Clone, Copy, Debug)]
struct Statement {
    start: usize,
    end: usize,
}

/// The source's structure, from one pass over its bytes: which bytes are
/// code (not comments), and the brace depth before each byte.
struct Scan<'a> {
    text: &'a [u8],
    /// `depth[i]`: braces open before byte `i` (comments skipped).
    depth: Vec<u32>,
    /// `code[i]`: byte `i` is outside comments.
    code: Vec<bool>,
    /// For each `{`, its matching `}` (both code).
    matching: std::collections::HashMap<usize, usize>,
}

impl<'a> Scan<'a> {
    fn new(source: &'a str) -> Scan<'a> {
        let text = source.as_bytes();
        let mut depth = Vec::with_capacity(text.len() + 1);
        let mut code = Vec::with_capacity(text.len());
        let mut matching = std::collections::HashMap::new();
        let mut open: Vec<usize> = Vec::new();
        let mut comment = 0usize;
        let mut line_comment = false;
        let mut i = 0;
        while i < text.len() {
            depth.push(open.len() as u32);
            let c = text[i];
            let next = text.get(i + 1).copied();
            if line_comment {
                line_comment = c != b'\n';
                code.push(false);
            } else if c == b'/' && next == Some(b'*') {
                comment += 1;
                code.push(false);
                depth.push(open.len() as u32);
                code.push(false);
                i += 2;
                continue;
            } else if comment > 0 {
                if c == b'*' && next == Some(b'/') {
                    comment -= 1;
                    code.push(false);
                    depth.push(open.len() as u32);
                    code.push(false);
                    i += 2;
                    continue;
                }
                code.push(false);
            } else if c == b'/' && next == Some(b'/') {
                line_comment = true;
                code.push(false);
            } else {
                code.push(true);
                match c {
                    b'{' => open.push(i),
                    b'}' => {
                        if let Some(o) = open.pop() {
                            matching.insert(o, i);
                        }
                    }
                    _ => {}
                }
            }
            i += 1;
        }
        depth.push(open.len() as u32);
        Scan {
            text,
            depth,
            code,
            matching,
        }
    }

    fn depth_at(&self, i: usize) -> usize {
        self.depth.get(i).copied().unwrap_or(0) as usize
    }

    fn is_code(&self, i: usize) -> bool {
        self.code.get(i).copied().unwrap_or(false)
    }

    /// Whether the identifier `word` starts at `i` (code, not inside a
    /// longer identifier).
    fn word_at(&self, i: usize, word: &str) -> bool {
        let ident = |c: u8| c.is_ascii_alphanumeric() || c == b'_';
        self.text[i..].starts_with(word.as_bytes())
            && self.is_code(i)
            && (i == 0 || !ident(self.text[i - 1]))
            && !self.text.get(i + word.len()).copied().is_some_and(ident)
    }

    /// The bodies of the functions declared at the top level, in order.
    fn function_bodies(&self) -> Vec<Block> {
        let mut out = Vec::new();
        let mut i = 0;
        while i < self.text.len() {
            if self.depth_at(i) == 0 && self.word_at(i, "fn") {
                // The body: the first `{` at depth 0 after the name.
                let open = (i..self.text.len())
                    .find(|&j| self.text[j] == b'{' && self.is_code(j) && self.depth_at(j) == 0);
                let Some(open) = open else { break };
                let Some(&close) = self.matching.get(&open) else {
                    break;
                };
                out.push(Block {
                    open,
                    close,
                    function_open: open,
                    function_close: close,
                });
                i = close;
            }
            i += 1;
        }
        out
    }

    /// The statements directly in `block`: each ends after a `;` at the
    /// block's depth outside brackets, or after a `}` back at its depth
    /// that no `else` or `continuing`-style keyword continues.
    fn statements(&self, block: Block) -> Vec<Statement> {
        let inner = self.depth_at(block.open) + 1;
        let mut out = Vec::new();
        let mut start = block.open + 1;
        let mut brackets = 0i64;
        let mut i = block.open + 1;
        while i < block.close {
            if !self.is_code(i) {
                i += 1;
                continue;
            }
            let c = self.text[i];
            let at_level = self.depth_at(i) == inner;
            match c {
                b'(' | b'[' if at_level => brackets += 1,
                b')' | b']' if at_level => brackets -= 1,
                b';' if at_level && brackets <= 0 => {
                    out.push(Statement { start, end: i + 1 });
                    start = i + 1;
                }
                b'}' if self.depth_at(i) == inner + 1 => {
                    // A block of this level closes: the statement ends here
                    // unless `else` follows.
                    let mut j = i + 1;
                    while j < block.close
                        && (self.text[j].is_ascii_whitespace() || !self.is_code(j))
                    {
                        j += 1;
                    }
                    if !self.word_at(j, "else") {
                        out.push(Statement { start, end: i + 1 });
                        start = i + 1;
                    }
                }
                _ => {}
            }
            i += 1;
        }
        out
    }

    /// The blocks directly inside `statement`, in order.
    fn blocks_in(
        &self,
        statement: Statement,
        function_open: usize,
        function_close: usize,
    ) -> Vec<Block> {
        let level = self.depth_at(statement.start);
        let mut out = Vec::new();
        let mut i = statement.start;
        while i < statement.end {
            if self.text[i] == b'{' && self.is_code(i) && self.depth_at(i) == level {
                if let Some(&close) = self.matching.get(&i) {
                    out.push(Block {
                        open: i,
                        close,
                        function_open,
                        function_close,
                    });
                    i = close;
                }
            }
            i += 1;
        }
        out
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn located(source: &str) -> Option<String> {
        let message = match naga::front::wgsl::parse_str(source) {
            Ok(_) => return None,
            Err(e) => e.message().to_string(),
        };
        let span = spanless_parse_error(source, &message)?;
        let r = span.to_range()?;
        Some(source[r].to_string())
    }

    #[test]
    fn a_scalar_indexed_is_found_at_its_statement() {
        let source = "fn f() -> f32 {\n    let x = 1.0;\n    /* { */ let y = x + 1.0; // }\n    return x[1];\n}\n";
        assert_eq!(located(source).as_deref(), Some("return x[1];"));
    }

    #[test]
    fn the_search_descends_into_blocks_and_headers() {
        let inner = "@compute @workgroup_size(1) fn main() {\n    var a = 0.0;\n    for (var i = 0; i < 4; i++) {\n        if i == 2 {\n            a += 1.0;\n        } else {\n            a = a[0];\n        }\n    }\n}\n";
        assert_eq!(located(inner).as_deref(), Some("a = a[0];"));
        let header =
            "fn g() {\n    let v = 2.0;\n    if v[0] > 1.0 {\n        let w = 1.0;\n    }\n}\n";
        assert_eq!(located(header).as_deref(), Some("if v[0] > 1.0"));
    }

    #[test]
    fn a_module_of_many_functions_takes_few_parses() {
        let mut source = String::new();
        for i in 0..3000 {
            source.push_str(&format!(
                "fn g{i}() -> f32 {{ let a = {i}.0; return a; }}\n"
            ));
        }
        source.push_str("fn bad() -> f32 { let s = 1.0; return s[0]; }\n");
        // A binary search: some twenty parses, not three thousand (each
        // takes the whole module; the budget would not allow 3000).
        assert!(MAX_PARSED_BYTES / source.len() < 1000);
        assert_eq!(located(&source).as_deref(), Some("return s[0];"));
    }

    #[test]
    fn the_right_function_is_found() {
        let source = "fn a() -> f32 { return 1.0; }\nfn b() -> f32 { let s = 3.0; return s[2]; }\nfn c() -> f32 { return b(); }\n";
        assert_eq!(located(source).as_deref(), Some("return s[2];"));
    }
}
