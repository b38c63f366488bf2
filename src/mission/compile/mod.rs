//! From a mission file to a validated [`Mission`]: the file as written ([`raw`]), its two front
//! ends ([`yaml`], [`rhai_front`]), field positions (`source_map`), the checks (`validate`,
//! `validate_targets`) and their [`Diagnostic`]s, and `serpens check` ([`check`]).
//!
//! This layer produces [`crate::mission::spec`] data; it may use the script layer (the Rhai
//! front end runs in its sandbox) but never the run layer.

pub mod check;
mod context;
mod diagnostic;
pub mod raw;
pub mod reach;
pub mod rhai_front;
mod source_map;
mod validate;
mod validate_targets;
pub mod yaml;

use std::path::{Path, PathBuf};

use thiserror::Error;

pub use diagnostic::{Diagnostic, Severity};

use crate::mission::spec::Mission;

/// A mission that cannot be loaded.
#[derive(Debug, Error)]
pub enum MissionError {
    #[error("{path}: cannot read: {source}")]
    Io {
        path: PathBuf,
        source: std::io::Error,
    },
    #[error("{path}: a mission is a `.yaml` or a `.rhai` file")]
    UnknownKind { path: PathBuf },
    #[error("{}", join(.0))]
    Invalid(Vec<Diagnostic>),
}

fn join(d: &[Diagnostic]) -> String {
    d.iter()
        .map(ToString::to_string)
        .collect::<Vec<_>>()
        .join("\n")
}

impl Mission {
    /// Reads and validates a mission file (`.yaml`/`.yml` or `.rhai`).
    ///
    /// ```
    /// use std::path::Path;
    /// use serpens::mission::Mission;
    ///
    /// let dir = Path::new(env!("CARGO_MANIFEST_DIR"));
    /// let m = Mission::load(&dir.join("missions/tail_transport.yaml"))?;
    /// assert_eq!(m.name, "tail_transport");
    /// assert_eq!(m.phases[1].name, "move_tail");
    /// // A transition to a phase that does not exist: the errors carry file:line:col.
    /// let err = Mission::load(&dir.join("tests/missions/bad_goto.yaml")).unwrap_err();
    /// assert!(err.to_string().contains("bad_goto.yaml:9:9: transition to unknown phase"));
    /// # Ok::<(), serpens::mission::MissionError>(())
    /// ```
    pub fn load(path: &Path) -> Result<Mission, MissionError> {
        let (m, diags) = compile(path)?;
        m.ok_or(MissionError::Invalid(
            diags.into_iter().filter(Diagnostic::is_error).collect(),
        ))
    }
}

/// Reads a mission file and runs its front end: the mission if it has no errors, and every
/// diagnostic found (warnings too).
pub fn compile(path: &Path) -> Result<(Option<Mission>, Vec<Diagnostic>), MissionError> {
    let (m, d) = compile_partial(path)?;
    let ok = !d.iter().any(Diagnostic::is_error);
    Ok((m.filter(|_| ok), d))
}

/// As [`compile`], but the mission is returned even when validation found errors (for
/// `serpens check`, which goes on to check its scripts).
pub(crate) fn compile_partial(
    path: &Path,
) -> Result<(Option<Mission>, Vec<Diagnostic>), MissionError> {
    let ext = path.extension().and_then(|e| e.to_str()).unwrap_or("");
    if !matches!(ext, "yaml" | "yml" | "rhai") {
        return Err(MissionError::UnknownKind {
            path: path.to_path_buf(),
        });
    }
    let text = std::fs::read_to_string(path).map_err(|source| MissionError::Io {
        path: path.to_path_buf(),
        source,
    })?;
    Ok(if ext == "rhai" {
        rhai_front::parse_rhai_partial(&text, path)
    } else {
        yaml::parse_yaml_partial(&text, path)
    })
}

/// Line and column (1-based; 0 when unknown) of a field path such as `vary[2].uniform` in a
/// YAML file of the block style missions are written in: the mission loader's own index, for
/// other YAML files that report errors by position (sweep files).
pub fn yaml_field_position(file: &std::path::Path, text: &str, field: &str) -> (usize, usize) {
    source_map::SourceMap::new(file, text).position(field)
}
