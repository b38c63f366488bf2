//! Where something was written: the one position type of every positioned error and finding
//! (mission, robot, world, operator and sweep files, and the scripts inside them).

use std::fmt;
use std::path::{Path, PathBuf};

/// A file and a 1-based line and column in it (0 when unknown). Printed `file:line:column`,
/// the form editors and compilers use.
///
/// A position is diagnostic metadata only: two origins always compare equal, so a YAML mission
/// and the Rhai mission that builds the same thing compare equal, and two errors compare by what
/// they say, not where.
#[derive(Debug, Clone, Default)]
pub struct Origin {
    pub file: PathBuf,
    pub line: usize,
    pub column: usize,
}

impl Origin {
    /// `file` at `line`, `column`.
    pub fn new(file: impl Into<PathBuf>, line: usize, column: usize) -> Self {
        Origin {
            file: file.into(),
            line,
            column,
        }
    }

    /// The file.
    pub fn file(&self) -> &Path {
        &self.file
    }
}

impl PartialEq for Origin {
    fn eq(&self, _other: &Self) -> bool {
        true
    }
}

impl fmt::Display for Origin {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        write!(f, "{}:{}:{}", self.file.display(), self.line, self.column)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn prints_as_editors_read_it() {
        assert_eq!(Origin::new("m.yaml", 3, 7).to_string(), "m.yaml:3:7");
    }

    #[test]
    fn positions_do_not_make_values_differ() {
        assert_eq!(Origin::new("a.yaml", 1, 1), Origin::new("b.rhai", 9, 4));
    }
}
