//! What every check of the mission sees: where the fields sit ([`Locator`]) and the
//! diagnostics found so far ([`Ctx`]).

use std::path::Path;

use super::diagnostic::Diagnostic;
use crate::mission::spec::Script;
use crate::number::{check, Range};

/// Positions of fields and inline scripts in the mission file.
pub(crate) trait Locator {
    /// The mission file.
    fn file(&self) -> &Path;
    /// Line and column of a field path such as `phases[1].transitions[0].next`; the nearest
    /// located ancestor when the path itself is not located; `(0, 0)` when nothing is.
    fn locate(&self, path: &str) -> (usize, usize);
    /// An inline script at a field path, with the origin of its first character.
    fn script(&self, path: &str, text: &str) -> Script;
}

/// The validation context: the locator and the diagnostics so far.
pub(crate) struct Ctx<'a> {
    pub(crate) loc: &'a dyn Locator,
    pub(crate) diags: Vec<Diagnostic>,
}

impl Ctx<'_> {
    pub(crate) fn error(&mut self, path: &str, message: String) {
        let (line, column) = self.loc.locate(path);
        self.diags
            .push(Diagnostic::error(self.loc.file(), line, column, message));
    }
    pub(crate) fn warning(&mut self, path: &str, message: String) {
        let (line, column) = self.loc.locate(path);
        self.diags
            .push(Diagnostic::warning(self.loc.file(), line, column, message));
    }
    /// Checks a number of the mission with [`check`]: an error at `path` unless it is finite
    /// and in `range`. Returns whether it is.
    pub(crate) fn number(&mut self, path: &str, v: f64, range: Range) -> bool {
        match check(v, range) {
            Ok(_) => true,
            Err(m) => {
                let key = path.rsplit('.').next().unwrap_or(path);
                self.error(path, format!("`{key}` {m}"));
                false
            }
        }
    }
}
