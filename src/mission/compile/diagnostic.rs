//! Diagnostics: `file:line:col: message`, as `serpens check` prints them.

use std::fmt;
use std::path::PathBuf;

use crate::mission::script::ScriptError;
use crate::origin::Origin;

/// How bad a diagnostic is. Errors make a mission unloadable (`serpens check` exits with 2).
#[derive(Debug, Clone, Copy, PartialEq, Eq, PartialOrd, Ord)]
pub enum Severity {
    Warning,
    Error,
}

/// One finding about a mission, with its position (line and column 1-based, 0 when unknown).
///
/// Two diagnostics compare by severity and message, not position (see [`Origin`]).
#[derive(Debug, Clone, PartialEq)]
pub struct Diagnostic {
    pub severity: Severity,
    pub origin: Origin,
    pub message: String,
}

impl Diagnostic {
    /// An error at a position.
    pub fn error(file: impl Into<PathBuf>, line: usize, column: usize, message: String) -> Self {
        Diagnostic::at(Severity::Error, Origin::new(file, line, column), message)
    }

    /// A finding of `severity` at `origin`.
    pub fn at(severity: Severity, origin: Origin, message: String) -> Self {
        Diagnostic {
            severity,
            origin,
            message,
        }
    }

    /// A warning at a position.
    pub fn warning(file: impl Into<PathBuf>, line: usize, column: usize, message: String) -> Self {
        Diagnostic::at(Severity::Warning, Origin::new(file, line, column), message)
    }

    /// Is this an error?
    pub fn is_error(&self) -> bool {
        self.severity == Severity::Error
    }
}

impl From<&ScriptError> for Diagnostic {
    /// A script error as an error at its position.
    fn from(e: &ScriptError) -> Self {
        let (file, line, column) = e.position();
        Diagnostic::error(file, line, column, e.message())
    }
}

impl fmt::Display for Diagnostic {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        let tag = match self.severity {
            Severity::Warning => "warning: ",
            Severity::Error => "",
        };
        write!(f, "{}: {tag}{}", self.origin, self.message)
    }
}
