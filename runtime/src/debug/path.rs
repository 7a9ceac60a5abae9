//! Variable paths: a variable's name and the steps into it (`p.pos.x`,
//! `a[2]`, `color.rgb`).
//!
//! The bottom of the debugger's modules: plain data that the parser
//! (`syntax`) builds and values (`value`) follow, so neither of them
//! needs the other.

use std::fmt;

/// One step of a variable path.
#[derive(Clone, Debug, PartialEq, Eq)]
pub enum PathStep {
    /// `.name`: a struct member, or a vector swizzle (`.x`, `.zyx`, `.rgb`).
    Member(String),
    /// `[i]`: an array element, vector component or matrix column.
    Index(u32),
}

/// A variable and the steps into it: `p.pos.x`, `a[2]`.
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct Path {
    pub root: String,
    pub steps: Vec<PathStep>,
}

impl fmt::Display for Path {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(&self.root)?;
        for s in &self.steps {
            match s {
                PathStep::Member(m) => write!(f, ".{m}")?,
                PathStep::Index(i) => write!(f, "[{i}]")?,
            }
        }
        Ok(())
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn paths_print_as_written() {
        let p = Path {
            root: "a".into(),
            steps: vec![
                PathStep::Index(2),
                PathStep::Member("pos".into()),
                PathStep::Member("xy".into()),
            ],
        };
        assert_eq!(p.to_string(), "a[2].pos.xy");
    }
}
