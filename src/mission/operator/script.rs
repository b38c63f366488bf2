//! Scripted operators: operator input over time, read from a file (tests, replays).
//!
//! ## Scripted operator files
//! Each line is the complete input from its `time_s` on (sample and hold), times increasing.
//! YAML: a list of `{ time_s: 1.5, buttons: [next], axes: { left_y: 0.5 } }`.
//! CSV: a header `time_s,buttons,<axis>,<axis>…`, then one row per line; `buttons` holds button
//! names separated by `|` (empty for none), every other column is an axis value in `[-1, 1]`.

use std::collections::{BTreeMap, BTreeSet};
use std::path::{Path, PathBuf};

use serde::Deserialize;
use thiserror::Error;

use super::{OperatorInput, OperatorSource};
use crate::origin::Origin;

/// An error in a scripted operator file.
#[derive(Debug, Error)]
pub enum OperatorError {
    #[error("{path}: cannot read: {source}")]
    Io {
        path: PathBuf,
        source: std::io::Error,
    },
    #[error("{origin}: {message}")]
    Parse { origin: Origin, message: String },
}

/// One line of an operator file: the inputs from `time_s` until the next line.
#[derive(Debug, Deserialize, schemars::JsonSchema)]
#[serde(deny_unknown_fields)]
struct Line {
    /// Time from which this line holds (s); increasing.
    time_s: f64,
    /// Buttons held.
    #[serde(default)]
    buttons: BTreeSet<String>,
    /// Axis values in [-1, 1] by name.
    #[serde(default)]
    axes: BTreeMap<String, f64>,
}

/// The JSON Schema of a YAML operator file (a list of lines), as [`OperatorScript::load`] reads it.
pub fn operator_file_schema() -> schemars::Schema {
    schemars::schema_for!(Vec<Line>)
}

/// A recorded or written operator: inputs over time.
#[derive(Debug, Clone, Default, PartialEq)]
pub struct OperatorScript {
    /// `(time_s, input)`, times increasing.
    pub lines: Vec<(f64, OperatorInput)>,
}

impl OperatorScript {
    /// Reads a `.yaml`/`.yml` or `.csv` operator file.
    pub fn load(path: &Path) -> Result<OperatorScript, OperatorError> {
        let text = std::fs::read_to_string(path).map_err(|source| OperatorError::Io {
            path: path.to_path_buf(),
            source,
        })?;
        if path.extension().is_some_and(|e| e == "csv") {
            Self::from_csv(&text, path)
        } else {
            Self::from_yaml(&text, path)
        }
    }

    /// Parses the YAML form; `path` is for messages.
    pub fn from_yaml(text: &str, path: &Path) -> Result<OperatorScript, OperatorError> {
        let lines: Vec<Line> = serde_yaml::from_str(text).map_err(|e| {
            let (line, column, message) = crate::robot::yaml_error_parts(&e);
            OperatorError::Parse {
                origin: Origin::new(path, line, column),
                message,
            }
        })?;
        let out = OperatorScript {
            lines: lines
                .into_iter()
                .map(|l| {
                    (
                        l.time_s,
                        OperatorInput {
                            buttons: l.buttons,
                            axes: l.axes,
                        },
                    )
                })
                .collect(),
        };
        out.check_times(path, |i| (i + 1, 1))
    }

    /// Parses the CSV form; `path` is for messages.
    pub fn from_csv(text: &str, path: &Path) -> Result<OperatorScript, OperatorError> {
        let err = |line: usize, column: usize, message: String| OperatorError::Parse {
            origin: Origin::new(path, line, column),
            message,
        };
        let mut rows = text
            .lines()
            .enumerate()
            .filter(|(_, l)| !l.trim().is_empty() && !l.trim_start().starts_with('#'));
        let Some((_, header)) = rows.next() else {
            return Ok(OperatorScript::default());
        };
        let columns: Vec<&str> = header.split(',').map(str::trim).collect();
        if columns.first() != Some(&"time_s") {
            return Err(err(1, 1, "the first column must be `time_s`".into()));
        }
        let mut lines = Vec::new();
        for (i, row) in rows {
            let cells: Vec<&str> = row.split(',').map(str::trim).collect();
            if cells.len() != columns.len() {
                return Err(err(
                    i + 1,
                    1,
                    format!("{} cells, the header has {}", cells.len(), columns.len()),
                ));
            }
            let mut input = OperatorInput::default();
            let mut time_s = 0.0;
            let mut col = 1;
            for (name, cell) in columns.iter().zip(&cells) {
                match *name {
                    "time_s" => {
                        time_s = cell
                            .parse()
                            .map_err(|_| err(i + 1, col, format!("bad time `{cell}`")))?;
                    }
                    "buttons" => {
                        input.buttons = cell
                            .split('|')
                            .map(str::trim)
                            .filter(|b| !b.is_empty())
                            .map(str::to_string)
                            .collect();
                    }
                    axis => {
                        let v: f64 = cell.parse().map_err(|_| {
                            err(i + 1, col, format!("bad value `{cell}` for axis `{axis}`"))
                        })?;
                        input.axes.insert(axis.to_string(), v);
                    }
                }
                col += cell.len() + 1;
            }
            lines.push((time_s, input));
        }
        OperatorScript { lines }.check_times(path, |i| (i + 2, 1))
    }

    fn check_times(
        self,
        path: &Path,
        position: impl Fn(usize) -> (usize, usize),
    ) -> Result<OperatorScript, OperatorError> {
        let mut last = -f64::INFINITY;
        for (i, (t, _)) in self.lines.iter().enumerate() {
            if !(t.is_finite() && *t > last) {
                let (line, column) = position(i);
                return Err(OperatorError::Parse {
                    origin: Origin::new(path, line, column),
                    message: format!("times must increase, got time_s = {t}"),
                });
            }
            last = *t;
        }
        Ok(self)
    }

    /// The input at time `t_s`: the last line at or before it (no input before the first).
    pub fn at(&self, t_s: f64) -> OperatorInput {
        let i = self.lines.partition_point(|(t, _)| *t <= t_s);
        if i == 0 {
            OperatorInput::default()
        } else {
            self.lines[i - 1].1.clone()
        }
    }
}

impl OperatorSource for OperatorScript {
    /// [`OperatorScript::at`]: the script ignores the wall clock, so a run is deterministic.
    fn sample(&mut self, t_s: f64) -> OperatorInput {
        self.at(t_s)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn yaml_and_csv_agree() {
        let y = OperatorScript::from_yaml(
            "- { time_s: 0.0, axes: { left_y: 0.5 } }\n- { time_s: 2.0, buttons: [next] }\n",
            Path::new("o.yaml"),
        )
        .unwrap();
        let c = OperatorScript::from_csv(
            "time_s,buttons,left_y\n0.0,,0.5\n2.0,next,0\n",
            Path::new("o.csv"),
        )
        .unwrap();
        assert_eq!(y.at(1.0).axis("left_y"), 0.5);
        assert_eq!(c.at(1.0).axis("left_y"), 0.5);
        assert!(y.at(2.5).pressed("next") && c.at(2.5).pressed("next"));
        assert!(!y.at(-1.0).pressed("next"));
    }

    #[test]
    fn decreasing_times_are_rejected_with_line() {
        let e = OperatorScript::from_csv("time_s,buttons\n1.0,\n0.5,a\n", Path::new("o.csv"))
            .unwrap_err()
            .to_string();
        assert!(e.starts_with("o.csv:3:"), "{e}");
    }
}
