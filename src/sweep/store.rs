//! The sweep folder, shared by the local run and the Slurm tasks:
//!
//! - `plan.json`: the sweep file, seed, sample count and every case's values ([`Plan`]);
//! - `results/<i>.json`: one [`CaseRecord`] per case that ran, each written to a temporary file
//!   and renamed (atomic on one filesystem: a task killed mid-write leaves no half result);
//! - `runs/<i>/`: telemetry and report of the cases kept;
//! - `cases.jsonl` and `results.csv`: the merge of the results in case order.

use std::path::{Path, PathBuf};

use clap::ValueEnum;
use serde::{Deserialize, Serialize};
use serde_yaml::Value;

use super::case::{value_text, CaseRecord};
use super::spec::{BackendKind, Solver, Sweep, Trees};
use super::{io, SweepError};

/// One planned case.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct PlannedCase {
    pub index: u64,
    pub values: std::collections::BTreeMap<String, Value>,
    /// Why its values could not be drawn (a derived expression that failed).
    #[serde(default)]
    pub error: Option<String>,
}

/// `plan.json`.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Plan {
    /// The sweep file (absolute).
    pub sweep: PathBuf,
    pub name: String,
    pub seed: u64,
    pub samples: u64,
    pub keep_passed: bool,
    /// Variable and derived names in the file's order (the CSV's value columns).
    pub columns: Vec<String>,
    pub cases: Vec<PlannedCase>,
    /// The physics backend's step and solver iterations every case runs with (`backend:
    /// physics` only). A plan written before sweeps could set them has none: its cases ran
    /// with the defaults.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub physics: Option<Solver>,
}

impl Plan {
    /// Draws every case of a sweep.
    pub fn new(sweep: &Sweep, keep_passed: bool) -> Plan {
        let columns = sweep
            .variables
            .iter()
            .map(|v| v.name.clone())
            .chain(sweep.derived.iter().map(|d| d.name.clone()))
            .collect();
        let cases = (0..sweep.samples)
            .map(|i| match super::draw::case(sweep, i) {
                Ok(c) => PlannedCase {
                    index: i,
                    values: c.map(),
                    error: None,
                },
                Err(e) => PlannedCase {
                    index: i,
                    values: Default::default(),
                    error: Some(e),
                },
            })
            .collect();
        Plan {
            sweep: sweep.path.clone(),
            name: sweep.name.clone(),
            seed: sweep.seed,
            samples: sweep.samples,
            keep_passed,
            columns,
            cases,
            physics: sweep.solver,
        }
    }

    /// The settings the plan's cases ran with: the recorded ones, or the defaults for a physics
    /// plan from before they were recorded.
    fn solver_or_default(&self, backend: BackendKind) -> Option<Solver> {
        self.physics
            .or((backend == BackendKind::Physics).then(Solver::default))
    }

    /// An error if `sweep`'s solver settings are not the ones this plan's cases ran with
    /// (`place`: the sweep folder, for the message).
    fn check_solver(&self, sweep: &Sweep, place: &Path) -> Result<(), SweepError> {
        let (planned, now) = (self.solver_or_default(sweep.backend), sweep.solver);
        if planned != now {
            return Err(SweepError::Other(format!(
                "{}: the plan's cases run with the physics solver at {}, {} now sets {}: \
                 give another --out, or remove the folder",
                place.display(),
                describe(planned),
                self.sweep.display(),
                describe(now)
            )));
        }
        Ok(())
    }

    /// Reads `DIR/plan.json`.
    pub fn read(dir: &Path) -> Result<Plan, SweepError> {
        let p = dir.join("plan.json");
        let text = std::fs::read_to_string(&p).map_err(|e| io(&p, e))?;
        serde_json::from_str(&text).map_err(|e| io(&p, e))
    }

    /// Writes `DIR/plan.json`, or checks that the one there is this plan (a resumed sweep
    /// must be the same sweep).
    pub fn write_or_check(&self, dir: &Path, sweep: &Sweep) -> Result<(), SweepError> {
        std::fs::create_dir_all(dir.join("results")).map_err(|e| io(dir, e))?;
        let p = dir.join("plan.json");
        if p.exists() {
            let old = Plan::read(dir)?;
            if old.cases != self.cases || old.sweep != self.sweep || old.columns != self.columns {
                return Err(SweepError::Other(format!(
                    "{} holds the plan of another sweep (file, seed, samples or values differ): \
                     give another --out, or remove the folder",
                    dir.display()
                )));
            }
            old.check_solver(sweep, dir)?;
            if old == *self {
                return Ok(());
            }
        }
        let text = serde_json::to_string_pretty(self).map_err(|e| io(&p, e))?;
        write_atomic(&p, text.as_bytes())
    }

    /// Loads the plan's sweep (of the sweep folder `dir`) with the plan's seed and sample count,
    /// and checks that the sweep file still sets the planned physics solver.
    pub fn sweep(&self, dir: &Path) -> Result<(Sweep, Trees), SweepError> {
        let (mut sweep, trees) = Sweep::load(&self.sweep)?;
        sweep.seed = self.seed;
        sweep.samples = self.samples;
        self.check_solver(&sweep, dir)?;
        Ok((sweep, trees))
    }

    /// Checks that case `i` of the plan is what the sweep draws now.
    pub fn check_case(&self, sweep: &Sweep, i: u64) -> Result<(), SweepError> {
        let planned = self.cases.get(i as usize).ok_or_else(|| {
            SweepError::Other(format!("case {i}: the plan has {} cases", self.cases.len()))
        })?;
        let now = super::draw::case(sweep, i)
            .map(|c| c.map())
            .unwrap_or_default();
        if now != planned.values {
            return Err(SweepError::Other(format!(
                "case {i}: {} now draws other values than the plan: re-plan",
                self.sweep.display()
            )));
        }
        Ok(())
    }
}

fn describe(solver: Option<Solver>) -> String {
    match solver {
        Some(s) => format!(
            "{} s, {} iterations of {} PGS, {} wheel axles",
            s.step_s,
            s.solver_iterations,
            s.pgs_iterations,
            // The name the command line and the sweep file give it.
            s.wheel_axles
                .to_possible_value()
                .map_or_else(String::new, |v| v.get_name().to_owned())
        ),
        None => "(none: not the physics backend)".into(),
    }
}

/// Writes a file through a temporary file in the same folder and a rename.
pub fn write_atomic(path: &Path, bytes: &[u8]) -> Result<(), SweepError> {
    let tmp = path.with_extension(format!("tmp.{}", std::process::id()));
    std::fs::write(&tmp, bytes).map_err(|e| io(&tmp, e))?;
    std::fs::rename(&tmp, path).map_err(|e| io(path, e))
}

/// `DIR/results/<i>.json`.
pub fn result_path(dir: &Path, i: u64) -> PathBuf {
    dir.join("results").join(format!("{i:06}.json"))
}

/// Writes one case's result atomically.
pub fn write_result(dir: &Path, r: &CaseRecord) -> Result<(), SweepError> {
    let p = result_path(dir, r.index);
    let text = serde_json::to_string(r).map_err(|e| io(&p, e))?;
    write_atomic(&p, text.as_bytes())
}

/// One case's result, if it ran (an unreadable result counts as not run).
pub fn read_result(dir: &Path, i: u64) -> Option<CaseRecord> {
    let text = std::fs::read_to_string(result_path(dir, i)).ok()?;
    serde_json::from_str(&text).ok()
}

/// What a merge found.
#[derive(Debug, Clone, Default, PartialEq)]
pub struct Collected {
    pub records: Vec<CaseRecord>,
    /// Planned cases without a result.
    pub missing: Vec<u64>,
}

impl Collected {
    /// Counts of passed, failed and invalid cases.
    pub fn counts(&self) -> (usize, usize, usize) {
        use super::case::Status;
        let n = |s: Status| self.records.iter().filter(|r| r.status == s).count();
        (n(Status::Passed), n(Status::Failed), n(Status::Invalid))
    }
}

/// Merges the results of a planned sweep into `cases.jsonl` and `results.csv`.
pub fn collect(dir: &Path) -> Result<Collected, SweepError> {
    let plan = Plan::read(dir)?;
    let mut out = Collected::default();
    for c in &plan.cases {
        match read_result(dir, c.index) {
            Some(r) => out.records.push(r),
            None => out.missing.push(c.index),
        }
    }
    let mut jsonl = String::new();
    for r in &out.records {
        jsonl.push_str(&serde_json::to_string(r).map_err(|e| io(dir, e))?);
        jsonl.push('\n');
    }
    write_atomic(&dir.join("cases.jsonl"), jsonl.as_bytes())?;
    write_atomic(
        &dir.join("results.csv"),
        csv(&plan, &out.records).as_bytes(),
    )?;
    Ok(out)
}

/// Reads `DIR/cases.jsonl`.
pub fn read_cases(dir: &Path) -> Result<Vec<CaseRecord>, SweepError> {
    let p = dir.join("cases.jsonl");
    let text = std::fs::read_to_string(&p).map_err(|e| io(&p, e))?;
    text.lines()
        .enumerate()
        .filter(|(_, l)| !l.trim().is_empty())
        .map(|(n, l)| serde_json::from_str(l).map_err(|e| io(&p, format!("line {}: {e}", n + 1))))
        .collect()
}

fn field(s: &str) -> String {
    if s.contains([',', '"', '\n']) {
        format!("\"{}\"", s.replace('"', "\"\""))
    } else {
        s.to_string()
    }
}

fn opt<T: ToString>(v: Option<T>) -> String {
    v.map(|x| x.to_string()).unwrap_or_default()
}

/// The summary columns of `results.csv` after the values (`wall_s` last).
pub const SUMMARY_COLUMNS: [&str; 12] = [
    "outcome",
    "duration_s",
    "collisions",
    "sim_passed",
    "min_wall_clearance_m",
    "door_max_angle_rad",
    "max_joint_ratio",
    "min_v2",
    "min_v3",
    "mode_switches",
    "limit_trips",
    "wall_s",
];

/// `results.csv`: one row per case that ran, in case order.
pub fn csv(plan: &Plan, records: &[CaseRecord]) -> String {
    let mut head = vec!["index".to_string(), "status".into(), "reason".into()];
    head.extend(plan.columns.iter().cloned());
    head.extend(SUMMARY_COLUMNS.iter().map(|s| s.to_string()));
    let mut out = head.join(",");
    out.push('\n');
    for r in records {
        let mut row = vec![
            r.index.to_string(),
            r.status.as_str().to_string(),
            field(&r.reason),
        ];
        for c in &plan.columns {
            row.push(field(&r.values.get(c).map(value_text).unwrap_or_default()));
        }
        let s = r.summary.as_ref();
        row.extend([
            opt(s.map(|s| s.outcome.clone())),
            opt(s.map(|s| s.duration_s)),
            opt(s.map(|s| s.collisions)),
            opt(s.and_then(|s| s.sim_passed)),
            opt(s.and_then(|s| s.min_wall_clearance_m)),
            opt(s.and_then(|s| s.door_max_angle_rad)),
            opt(s.map(|s| s.max_joint_ratio)),
            opt(s.map(|s| s.min_v2)),
            opt(s.map(|s| s.min_v3)),
            opt(s.map(|s| s.mode_switches)),
            opt(s.map(|s| s.limit_trips)),
            format!("{:.3}", r.wall_s),
        ]);
        out.push_str(&row.join(","));
        out.push('\n');
    }
    out
}
