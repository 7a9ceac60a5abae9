//! The README generator of `wgsim bench accuracy --readme FILE`: the
//! blocks of a Markdown file between `<!-- accuracy-NAME -->` and
//! `<!-- /accuracy-NAME -->` get the table named NAME; the rest of the file
//! is left as it is.

/// `text` with each block between `<!-- accuracy-NAME -->` and
/// `<!-- /accuracy-NAME -->` holding the table named NAME in `tables`;
/// and the names replaced.
pub fn fill_blocks(text: &str, tables: &[(String, String)]) -> (String, Vec<String>) {
    let mut out = text.to_string();
    let mut replaced = Vec::new();
    for (name, table) in tables {
        let (start, end) = (
            format!("<!-- accuracy-{name} -->"),
            format!("<!-- /accuracy-{name} -->"),
        );
        let (Some(a), Some(b)) = (out.find(&start), out.find(&end)) else {
            continue;
        };
        if a > b {
            continue;
        }
        out = format!("{}{start}\n{}\n{}", &out[..a], table.trim_end(), &out[b..]);
        replaced.push(name.clone());
    }
    (out, replaced)
}

#[cfg(test)]
mod tests {
    use super::fill_blocks;

    #[test]
    fn readme_blocks_get_their_tables() {
        let text =
            "a\n<!-- accuracy-lit -->\nold\n<!-- /accuracy-lit -->\nb\n<!-- accuracy-x -->\n";
        let tables = vec![
            ("lit".to_string(), "| new |\n".to_string()),
            ("x".to_string(), "| x |\n".to_string()),
        ];
        let (out, replaced) = fill_blocks(text, &tables);
        assert_eq!(
            out,
            "a\n<!-- accuracy-lit -->\n| new |\n<!-- /accuracy-lit -->\nb\n<!-- accuracy-x -->\n"
        );
        assert_eq!(replaced, ["lit"]);
    }
}
