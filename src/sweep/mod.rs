//! Robustness campaigns (`serpens sweep`, `docs/sweeps.md`): one mission run on many perturbed
//! worlds, robots, parameters and starts, on this machine or as a Slurm job array.
//!
//! - [`spec`]: the sweep file ([`Sweep`]), checked with file:line:col errors.
//! - [`path`]: field paths (`door.knob.height_m`, `robot.…`, `params.…`, `start.…`) set on the
//!   parsed YAML trees before the files are validated.
//! - [`draw`]: case `i`'s values from (seed, `i`) alone; derived fields by Rhai expressions.
//! - [`case`]: one case set up, validated, run, judged ([`CaseRecord`]).
//! - [`store`]: the sweep folder: the plan, one result file per case (written atomically), the
//!   merged `cases.jsonl` and `results.csv`.
//! - [`local`]: `serpens sweep run`, the cases on worker threads with a progress bar, resumable.
//! - [`slurm`]: `serpens sweep plan --slurm`, `case`, `collect`: the same on a cluster.
//! - [`report`]: `serpens sweep report`, the HTML page.

pub mod case;
pub mod draw;
pub mod local;
pub mod path;
pub mod report;
pub mod slurm;
pub mod spec;
pub mod store;

use std::path::PathBuf;

use thiserror::Error;

pub use case::{CaseRecord, Status};
pub use spec::Sweep;
pub use store::Plan;

use crate::mission::Diagnostic;

/// Anything that keeps a sweep from being planned, run, collected or reported. A case that
/// does not validate or fails is a result ([`CaseRecord`]), not an error.
#[derive(Debug, Error)]
pub enum SweepError {
    #[error("{path}: {message}")]
    Io { path: PathBuf, message: String },
    #[error("{}", join(.0))]
    Invalid(Vec<Diagnostic>),
    #[error("{0}")]
    Mission(String),
    #[error("{0}")]
    Other(String),
}

fn join(d: &[Diagnostic]) -> String {
    d.iter()
        .map(ToString::to_string)
        .collect::<Vec<_>>()
        .join("\n")
}

/// An I/O error with its path.
pub(crate) fn io(path: &std::path::Path, e: impl std::fmt::Display) -> SweepError {
    SweepError::Io {
        path: path.to_path_buf(),
        message: e.to_string(),
    }
}

/// Wilson score interval of a proportion: `passed` of `n` at the normal quantile `z` (1.96
/// for 95 %). `(0, 1)` when `n` is 0.
pub fn wilson(passed: u64, n: u64, z: f64) -> (f64, f64) {
    if n == 0 {
        return (0.0, 1.0);
    }
    let n = n as f64;
    let p = passed as f64 / n;
    let z2 = z * z;
    let centre = (p + z2 / (2.0 * n)) / (1.0 + z2 / n);
    let half = z / (1.0 + z2 / n) * (p * (1.0 - p) / n + z2 / (4.0 * n * n)).sqrt();
    ((centre - half).max(0.0), (centre + half).min(1.0))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn wilson_matches_published_values() {
        // Newcombe (1998), Table I: 81/263 → 0.2553–0.3662; 15/148 → 0.0624–0.1605;
        // 0/20 → 0–0.1611.
        let close =
            |a: (f64, f64), b: (f64, f64)| (a.0 - b.0).abs() < 5e-5 && (a.1 - b.1).abs() < 5e-5;
        assert!(
            close(wilson(81, 263, 1.959964), (0.2553, 0.3662)),
            "{:?}",
            wilson(81, 263, 1.959964)
        );
        assert!(
            close(wilson(15, 148, 1.959964), (0.0624, 0.1605)),
            "{:?}",
            wilson(15, 148, 1.959964)
        );
        assert!(
            close(wilson(0, 20, 1.959964), (0.0, 0.1611)),
            "{:?}",
            wilson(0, 20, 1.959964)
        );
    }
}
