//! Missions: what a run does, phase by phase.
//!
//! A mission is written in YAML (`*.yaml`, [`yaml`]) or built by a Rhai script (`*.rhai`,
//! [`rhai_front`]); both compile to one validated [`Mission`] (see `docs/missions.md`), so the
//! runtime cannot tell them apart. The door-passing motion of the paper (Sec. 3, 5, 6) is
//! three phases: `head_pose` hooks the knob and pulls the door open, `two_point` drives head
//! and tail (tail first through the door), `shape_fit` pushes the body through.
//!
//! - [`spec`]: the validated description — [`Mission`], [`Phase`], [`ControllerSpec`],
//!   [`ModeSetChoice`], [`Trajectory`], [`Curve`], [`Transition`], [`Next`].
//! - `raw`, `validate`, `source_map`: the file format, its checks, field positions.
//! - [`script`]: the sandboxed Rhai engine and the [`ScriptHost`] (conditions, hooks, target
//!   functions; budget; imports limited to `stdlib/` and the mission folder).
//! - [`state`]: [`StateView`], the `state` scripts see.
//! - [`trajectory`]: native target sampling ([`TargetSampler`]).
//! - [`operator`]: [`OperatorInput`], its sources ([`OperatorSource`]): scripted operator files
//!   and live input (keyboard, gamepad).
//! - [`check`]: `serpens check` as a library function ([`check_mission`]).

pub mod blend;
pub mod check;
mod diagnostic;
pub mod launch;
pub mod operator;
pub mod raw;
pub mod rhai_front;
pub mod runtime;
mod sandbox;
pub mod script;
mod source_map;
pub mod spec;
pub mod state;
pub mod testing;
pub mod trajectory;
mod validate;
mod validate_targets;
pub mod yaml;

use std::path::{Path, PathBuf};

use thiserror::Error;

pub use check::check_mission;
pub use diagnostic::{Diagnostic, Severity};
pub use operator::{OperatorInput, OperatorScript, OperatorSource, SharedOperator};
pub use script::{ScriptError, ScriptHost, ScriptLimits, Slot};
pub use spec::*;
pub use state::StateView;
pub use trajectory::{EntryState, TargetError, TargetSample, TargetSampler};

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
