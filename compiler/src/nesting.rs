//! How deeply an expression nests, bounded before naga sees the source.
//!
//! naga's WGSL front end parses a chain of binary operators
//! (`x + x + ... + x`) iteratively but lowers it recursively, one stack
//! frame group per operator, and wgsim's own lowering recurses over
//! operands too: an expression of some ten thousand terms overflows the
//! thread's stack, which aborts the process. So the source is scanned
//! first, on the text (comments skipped), for the depth an expression can
//! reach: every open bracket (`(`, `[`) adds one level plus the operators
//! already chained at its own level, and every operator character adds one
//! within its level; a `,` starts a new operand list item, and `;`, `{`,
//! `}` start a new statement. This over-counts (a `<` of a template list,
//! a unary minus, each character of `<<`), never under-counts, and real
//! shaders stay far below [`MAX_EXPRESSION_DEPTH`]; parsing and compiling
//! then also run on a thread with a stack sized for that depth
//! ([`STACK_SIZE`]), whatever thread the caller is on.

use naga::Span;

/// The deepest expression wgsim accepts, in the units above.
pub const MAX_EXPRESSION_DEPTH: usize = 1024;

/// The stack of the thread that parses and compiles: room for
/// [`MAX_EXPRESSION_DEPTH`] levels of naga's and wgsim's recursion with a
/// wide margin (8 MiB held about 8000 levels in a release build).
pub const STACK_SIZE: usize = 64 << 20;

/// The first place where the expression depth exceeds `limit`, as a span
/// of the character that does it, with the depth reached.
pub fn too_deep(source: &str, limit: usize) -> Option<(Span, usize)> {
    let b = source.as_bytes();
    // For each open bracket: the depth of its level and the operators
    // chained there when it opened.
    let mut stack: Vec<(usize, usize)> = Vec::new();
    let (mut base, mut chain) = (0usize, 0usize);
    let mut i = 0;
    while i < b.len() {
        let c = b[i];
        match c {
            b'/' if b.get(i + 1) == Some(&b'/') => {
                while i < b.len() && b[i] != b'\n' {
                    i += 1;
                }
                continue;
            }
            b'/' if b.get(i + 1) == Some(&b'*') => {
                // Block comments nest in WGSL.
                let mut depth = 0usize;
                while i < b.len() {
                    if b[i] == b'/' && b.get(i + 1) == Some(&b'*') {
                        depth += 1;
                        i += 2;
                    } else if b[i] == b'*' && b.get(i + 1) == Some(&b'/') {
                        depth -= 1;
                        i += 2;
                        if depth == 0 {
                            break;
                        }
                    } else {
                        i += 1;
                    }
                }
                continue;
            }
            b'(' | b'[' => {
                stack.push((base, chain));
                base += chain + 1;
                chain = 0;
            }
            b')' | b']' => {
                (base, chain) = stack.pop().unwrap_or((0, 0));
            }
            b',' => chain = 0,
            b';' | b'{' | b'}' => {
                stack.clear();
                (base, chain) = (0, 0);
            }
            b'+' | b'-' | b'*' | b'/' | b'%' | b'&' | b'|' | b'^' | b'<' | b'>' | b'!' | b'~'
            | b'=' => chain += 1,
            _ => {}
        }
        if base + chain > limit {
            let at = i as u32;
            return Some((Span::new(at, at + 1), base + chain));
        }
        i += 1;
    }
    None
}

/// Runs `f` on a thread with a [`STACK_SIZE`] stack (a panic in it
/// resumes on the caller's thread; if no thread can be started, `f` runs
/// on the caller's).
pub fn with_stack<T: Send, F: FnOnce() -> T + Send>(f: F) -> T {
    let slot = std::sync::Mutex::new(Some(f));
    let run = || {
        let f = slot.lock().ok().and_then(|mut f| f.take());
        f.map(|f| f())
    };
    let outcome = std::thread::scope(|scope| {
        std::thread::Builder::new()
            .name("wgsim-compile".into())
            .stack_size(STACK_SIZE)
            .spawn_scoped(scope, run)
            .ok()
            .map(|worker| worker.join())
    });
    match outcome {
        Some(Ok(Some(value))) => value,
        Some(Err(panic)) => std::panic::resume_unwind(panic),
        // The thread did not start (or never took `f`): run it here.
        _ => match slot.into_inner().ok().flatten() {
            Some(f) => f(),
            None => unreachable!("the compiler's thread took the work and returned nothing"),
        },
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn depth(source: &str) -> Option<usize> {
        too_deep(source, 0).map(|_| {
            (0..)
                .find(|&limit| too_deep(source, limit).is_none())
                .unwrap()
        })
    }

    #[test]
    fn operators_chain_and_brackets_nest() {
        assert_eq!(depth("let a = b;"), Some(1));
        assert_eq!(depth("x = a + b + c;"), Some(3));
        // A bracket adds one level over what its level has chained.
        assert_eq!(depth("x = a + (b + (c + d));"), Some(6));
        assert_eq!(depth("f(f(f(a)))"), Some(3));
    }

    #[test]
    fn lists_and_statements_start_again() {
        // Array items and arguments are separate operands.
        let lut = format!(
            "const L = array<f32, 3>({});",
            vec!["-1.0"; 5000].join(", ")
        );
        assert!(depth(&lut).unwrap() < 10, "{:?}", depth(&lut));
        let lets: String = (0..5000).map(|i| format!("let a{i} = b + c;\n")).collect();
        assert!(depth(&lets).unwrap() < 10);
    }

    #[test]
    fn comments_do_not_count() {
        let plus = "+".repeat(5000);
        let src = format!("// {plus}\n/* /* {plus} */ {plus} */ let a = 1;");
        assert_eq!(depth(&src), Some(1));
    }

    #[test]
    fn the_place_is_where_the_limit_is_passed() {
        let src = "let a = b + c + d;";
        let (span, reached) = too_deep(src, 2).unwrap();
        assert_eq!(reached, 3);
        assert_eq!(&src[span.to_range().unwrap()], "+");
    }

    #[test]
    fn a_deep_chain_is_refused_before_naga_overflows() {
        let terms = vec!["x"; 20_000].join(" + ");
        let src = format!("fn f(x: f32) -> f32 {{ return {terms}; }}");
        assert!(too_deep(&src, MAX_EXPRESSION_DEPTH).is_some());
    }

    #[test]
    fn the_worker_thread_returns_and_panics_like_the_caller() {
        assert_eq!(with_stack(|| 7), 7);
        let caught = std::panic::catch_unwind(|| with_stack(|| panic!("boom")));
        assert!(caught.is_err());
    }
}
