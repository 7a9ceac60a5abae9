//! WGSL's `enable subgroups;` for naga 30, which implements subgroups
//! (behind a validator capability) but refuses the enable-extension that
//! names them. [`for_naga`] blanks the `subgroups` entries of the leading
//! `enable` directives with spaces, so every other byte stays where it was
//! and naga's spans still point into the user's source.

use std::borrow::Cow;

/// The enable-extensions wgsim implements that naga does not accept.
const ACCEPTED: &[&str] = &["subgroups"];

/// `source` with the [`ACCEPTED`] names of its `enable` directives (the
/// ones before the first declaration) blanked out; a directive naming
/// nothing else is blanked whole. Anything this scan does not understand
/// (a comment inside a directive, say) is left to naga.
pub fn for_naga(source: &str) -> Cow<'_, str> {
    let bytes = source.as_bytes();
    let mut blank: Vec<(usize, usize)> = Vec::new();
    let mut i = skip_trivia(bytes, 0);
    while let Some(word_end) = word_at(bytes, i) {
        let word = &source[i..word_end];
        if !matches!(word, "enable" | "requires" | "diagnostic") {
            break;
        }
        let Some(semi) = source[word_end..].find(';').map(|k| word_end + k) else {
            break;
        };
        let body = &source[word_end..semi];
        if word == "enable" && !body.contains("//") && !body.contains("/*") {
            blank.extend(accepted_entries(body, word_end, (i, semi + 1)));
        }
        i = skip_trivia(bytes, semi + 1);
    }
    if blank.is_empty() {
        return Cow::Borrowed(source);
    }
    let mut out = source.as_bytes().to_vec();
    for (start, end) in blank {
        out[start..end].fill(b' ');
    }
    // Only ASCII bytes were replaced by spaces.
    Cow::Owned(String::from_utf8(out).expect("blanking ASCII keeps UTF-8"))
}

/// The byte ranges to blank in one `enable` directive whose names are
/// `body` (starting at byte `at`) and which spans `whole`.
fn accepted_entries(body: &str, at: usize, whole: (usize, usize)) -> Vec<(usize, usize)> {
    // Entries with the byte range of each, comma included where one follows.
    let mut entries = Vec::new();
    let mut start = 0;
    for (k, c) in body.char_indices().chain([(body.len(), ',')]) {
        if c == ',' {
            let name = body[start..k].trim();
            let end = (k + 1).min(body.len());
            entries.push((name, at + start, at + end));
            start = k + 1;
        }
    }
    let named: Vec<_> = entries.iter().filter(|(n, _, _)| !n.is_empty()).collect();
    let accepted = named
        .iter()
        .filter(|(n, _, _)| ACCEPTED.contains(n))
        .count();
    if accepted == 0 {
        Vec::new()
    } else if accepted == named.len() {
        vec![whole]
    } else {
        // `enable f16, subgroups;`: blank `subgroups` and its comma; if it
        // was last, the comma before it instead (a trailing comma is
        // allowed, but a leading one is not).
        let mut out = Vec::new();
        for (k, &(name, start, end)) in entries.iter().enumerate() {
            if ACCEPTED.contains(&name) {
                let is_last = entries[k + 1..].iter().all(|(n, _, _)| n.is_empty());
                if is_last && k > 0 {
                    out.push((entries[k - 1].2 - 1, end));
                } else {
                    out.push((start, end));
                }
            }
        }
        out
    }
}

/// The end of the identifier starting at `i`, if one does.
fn word_at(bytes: &[u8], i: usize) -> Option<usize> {
    let len = bytes[i..]
        .iter()
        .take_while(|b| b.is_ascii_alphanumeric() || **b == b'_')
        .count();
    (len > 0).then_some(i + len)
}

/// Past whitespace and comments (line and nested block comments) from `i`.
fn skip_trivia(bytes: &[u8], mut i: usize) -> usize {
    loop {
        while i < bytes.len() && bytes[i].is_ascii_whitespace() {
            i += 1;
        }
        if bytes[i..].starts_with(b"//") {
            while i < bytes.len() && bytes[i] != b'\n' {
                i += 1;
            }
        } else if bytes[i..].starts_with(b"/*") {
            let mut depth = 0usize;
            while i < bytes.len() {
                if bytes[i..].starts_with(b"/*") {
                    depth += 1;
                    i += 2;
                } else if bytes[i..].starts_with(b"*/") {
                    depth -= 1;
                    i += 2;
                    if depth == 0 {
                        break;
                    }
                } else {
                    i += 1;
                }
            }
        } else {
            return i;
        }
    }
}

#[cfg(test)]
mod tests {
    use super::for_naga;

    #[test]
    fn the_subgroups_extension_is_blanked_in_place() {
        let src = "// shader\nenable subgroups;\n@compute fn f() {}";
        let out = for_naga(src);
        assert_eq!(out, "// shader\n                 \n@compute fn f() {}");
        assert_eq!(out.len(), src.len());
    }

    #[test]
    fn other_extensions_stay() {
        assert_eq!(for_naga("enable f16, subgroups;"), "enable f16           ;");
        assert_eq!(for_naga("enable subgroups, f16;"), "enable            f16;");
        assert_eq!(for_naga("enable subgroups,f16,;"), "enable           f16,;");
        assert_eq!(for_naga("enable f16;\nfn f() {}"), "enable f16;\nfn f() {}");
        let src = "/* a /* nested */ comment */ requires readonly_and_readwrite_storage_textures;\ndiagnostic(off, derivative_uniformity);\nenable subgroups;";
        assert!(for_naga(src).ends_with(";\n                 "));
    }

    #[test]
    fn only_leading_directives_and_whole_words_count() {
        for src in [
            "fn f() {}\nenable subgroups;",
            "enable subgroupsx;",
            "enable /* c */ subgroups;",
            "enable subgroups",
            "",
            "/* unterminated",
            "enable",
        ] {
            assert_eq!(for_naga(src), src);
        }
    }
}
