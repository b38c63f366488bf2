//! One case: its values set on the parsed YAML trees of the mission, robot and world, each file
//! then validated as `serpens run` would (an out-of-range value is an invalid case that names
//! the field), run on the backend, judged, and recorded.

use std::path::{Path, PathBuf};
use std::time::Instant;

use serde::{Deserialize, Serialize};
use serde_yaml::Value;

use super::draw::Case;
use super::path::FileKind;
use super::spec::{BackendKind, Sweep, Trees};
use crate::backend::sim::World;
use crate::mission::launch::{run_loaded_in_physics, run_loaded_in_sim, RunOptions, SimRun};
use crate::telemetry::report::write_report;

use crate::mission::{Mission, MissionError};
use crate::robot::Robot;
use crate::telemetry::Summary;

/// What became of a case.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum Status {
    /// Ran and met the mission's expectation and the sweep's `pass` criteria.
    Passed,
    /// Ran and did not.
    Failed,
    /// Its values did not validate, or the run could not start or errored.
    Invalid,
}

impl Status {
    /// The word in `results.csv`.
    pub fn as_str(self) -> &'static str {
        match self {
            Status::Passed => "passed",
            Status::Failed => "failed",
            Status::Invalid => "invalid",
        }
    }
}

/// One line of `cases.jsonl` (keys are a contract, `docs/sweeps.md`).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct CaseRecord {
    pub index: u64,
    /// Every variable and derived field by name.
    pub values: std::collections::BTreeMap<String, Value>,
    pub status: Status,
    /// Why it failed or is invalid, without the case's numbers (failures group by it); empty
    /// when passed.
    pub reason: String,
    /// The whole message of an invalid case.
    #[serde(default)]
    pub error: Option<String>,
    /// The run summary (`serpens run --summary-json`), if the case ran.
    pub summary: Option<Summary>,
    /// Wall time of the case (s): setting the values, validating, running, writing.
    pub wall_s: f64,
    /// The case's telemetry relative to the sweep folder, if kept.
    pub telemetry: Option<String>,
}

/// The folder of case `i`'s telemetry and report, relative to the sweep folder.
pub fn run_dir(i: u64) -> PathBuf {
    PathBuf::from("runs").join(format!("{i:06}"))
}

fn invalid_reason(e: &CaseError) -> String {
    match e {
        CaseError::Draw(_) => "derived field".into(),
        CaseError::Field(f, _) => format!("invalid {f}"),
        CaseError::Robot(crate::robot::RobotError::Invalid { field, .. }) => {
            format!("invalid robot.{field}")
        }
        CaseError::World(crate::backend::sim::SimError::WorldInvalid { field, .. }) => {
            format!("invalid {field}")
        }
        CaseError::Mission(_) => "invalid mission".into(),
        CaseError::Robot(_) => "invalid robot file".into(),
        CaseError::World(_) => "invalid world file".into(),
        CaseError::Run(_) => "run error".into(),
    }
}

/// Why a case did not run.
#[derive(Debug, thiserror::Error)]
enum CaseError {
    #[error("{0}")]
    Draw(String),
    #[error("{0}: {1}")]
    Field(String, String),
    #[error("{0}")]
    Mission(String),
    #[error(transparent)]
    Robot(crate::robot::RobotError),
    #[error(transparent)]
    World(crate::backend::sim::SimError),
    #[error("{0}")]
    Run(String),
}

/// Sets the case's values on copies of the trees.
fn apply(sweep: &Sweep, trees: &Trees, case: &Case) -> Result<Trees, CaseError> {
    let mut t = trees.clone();
    let fields = sweep
        .variables
        .iter()
        .filter(|v| case.set.contains(&v.name))
        .filter_map(|v| v.field.as_ref().map(|f| (&v.name, f)))
        .chain(sweep.derived.iter().map(|d| (&d.name, &d.field)));
    for (name, field) in fields {
        let value = case
            .values
            .iter()
            .find(|(n, _)| n == name)
            .map(|(_, v)| v.clone())
            .unwrap_or(Value::Null);
        let tree = t
            .tree_mut(field.file)
            .ok_or_else(|| CaseError::Field(field.text.clone(), "no such file".into()))?;
        field
            .set(tree, value)
            .map_err(|m| CaseError::Field(field.text.clone(), m))?;
    }
    Ok(t)
}

fn changed(sweep: &Sweep, kind: FileKind) -> bool {
    sweep
        .variables
        .iter()
        .filter_map(|v| v.field.as_ref())
        .chain(sweep.derived.iter().map(|d| &d.field))
        .any(|f| f.file == kind)
}

/// The validated mission, robot and world of a case.
fn load(sweep: &Sweep, trees: &Trees) -> Result<(Mission, Robot, World), CaseError> {
    let mission = match (&trees.mission, changed(sweep, FileKind::Mission)) {
        (Some(tree), true) => {
            let text =
                serde_yaml::to_string(tree).map_err(|e| CaseError::Mission(e.to_string()))?;
            let (m, diags) = crate::mission::yaml::parse_yaml(&text, &sweep.mission);
            m.ok_or_else(|| {
                CaseError::Mission(MissionError::Invalid(diags).to_string().replace(
                    &sweep.mission.display().to_string(),
                    &format!("{} (as changed by the case)", sweep.mission.display()),
                ))
            })?
        }
        _ => Mission::load(&sweep.mission).map_err(|e| CaseError::Mission(e.to_string()))?,
    };
    let robot = serde_yaml::from_value(trees.robot.clone())
        .map_err(|e| CaseError::Mission(format!("{}: {e}", trees.robot_path.display())))
        .and_then(|f| Robot::from_file(f, &trees.robot_path).map_err(CaseError::Robot))?;
    let world = match (&trees.world, &trees.world_path) {
        (Some(w), Some(p)) => serde_yaml::from_value(w.clone())
            .map_err(|e| CaseError::Mission(format!("{}: {e}", p.display())))
            .and_then(|f| World::from_file(f, p).map_err(CaseError::World))?,
        _ => World::empty(),
    };
    Ok((mission, robot, world))
}

/// Case `i`'s mission, robot and world, validated, without running it (to look at a case).
pub fn load_case(sweep: &Sweep, trees: &Trees, i: u64) -> Result<(Mission, Robot, World), String> {
    let case = super::draw::case(sweep, i)?;
    let t = apply(sweep, trees, &case).map_err(|e| e.to_string())?;
    load(sweep, &t).map_err(|e| e.to_string())
}

/// The names and values this case sets, for messages.
fn described(case: &Case) -> String {
    let shown: Vec<String> = case
        .values
        .iter()
        .map(|(n, v)| format!("{n} = {}", value_text(v)))
        .collect();
    shown.join(", ")
}

/// A value as the CSV and messages show it.
pub fn value_text(v: &Value) -> String {
    match v {
        Value::String(s) => s.clone(),
        Value::Null => String::new(),
        Value::Number(n) => n.to_string(),
        Value::Bool(b) => b.to_string(),
        other => serde_json::to_string(other).unwrap_or_default(),
    }
}

/// Judges a run's summary as the sweep judges its cases: the mission's expectation, then the
/// sweep's `pass` criteria; the first that fails is the reason. Empty: passed.
pub fn judge(sweep: &Sweep, mission: &Mission, s: &Summary) -> String {
    let want = mission
        .expect
        .as_ref()
        .map(|e| match e.outcome {
            crate::mission::Outcome::Passed => "passed",
            crate::mission::Outcome::Failed => "failed",
            crate::mission::Outcome::Aborted => "aborted",
        })
        .unwrap_or("passed");
    if s.outcome != want {
        return format!("{}: {}", s.outcome, s.reason);
    }
    if let Some(max) = mission.expect.as_ref().and_then(|e| e.max_duration_s) {
        if s.duration_s > max {
            return format!("took longer than {max} s");
        }
    }
    if sweep.pass.sim_passed && s.sim_passed != Some(true) {
        return "the simulator's truth: not passed".into();
    }
    if let Some(m) = sweep.pass.max_collisions {
        if s.collisions > m {
            return format!("more than {m} collision(s)");
        }
    }
    if sweep.pass.joints_below_limit && s.max_joint_ratio >= 1.0 {
        return "a joint reached its limit".into();
    }
    if sweep.pass.v2_v3_positive && !(s.min_v2 > 0.0 && s.min_v3 > 0.0) {
        return "V2 or V3 reached zero".into();
    }
    String::new()
}

/// Draws, sets up, runs and judges case `i`. Telemetry goes to `dir/runs/<i>/`, and is removed
/// afterwards if the case passed and `keep_passed` is false; a case kept gets its report
/// there too (written after the judgement, so that a case removed costs none).
pub fn run_case(sweep: &Sweep, trees: &Trees, i: u64, dir: &Path, keep_passed: bool) -> CaseRecord {
    let start = Instant::now();
    let rel = run_dir(i);
    let out = dir.join(&rel);
    let drawn = super::draw::case(sweep, i);
    let values = drawn.as_ref().map(Case::map).unwrap_or_default();
    let shown = drawn.as_ref().map(described).unwrap_or_default();
    let result = drawn.map_err(CaseError::Draw).and_then(|case| {
        let (mission, robot, world) = load(sweep, &apply(sweep, trees, &case)?)?;
        let _ = std::fs::remove_dir_all(&out);
        let opts = RunOptions {
            out_dir: Some(out.clone()),
            time_limit_s: sweep.time_limit_s,
            telemetry_only: true,
            ..Default::default()
        };
        match sweep.backend {
            BackendKind::Kinematic => {
                let opts = SimRun::from(opts);
                run_loaded_in_sim(&mission, robot, world, &opts, &mut |_| {})
            }
            BackendKind::Physics => {
                let params = sweep.solver.unwrap_or_default().params();
                run_loaded_in_physics(&mission, robot, world, &opts, params, &mut |_| {})
            }
        }
        .map(|s| (mission, s))
        .map_err(|e| CaseError::Run(e.to_string()))
    });
    let mut record = CaseRecord {
        index: i,
        values,
        status: Status::Invalid,
        reason: String::new(),
        error: None,
        summary: None,
        wall_s: 0.0,
        telemetry: None,
    };
    match result {
        Ok((mission, summary)) => {
            record.reason = judge(sweep, &mission, &summary);
            record.status = if record.reason.is_empty() {
                Status::Passed
            } else {
                Status::Failed
            };
            record.summary = Some(summary);
        }
        Err(e) => {
            record.reason = invalid_reason(&e);
            record.error = Some(format!("case {i} ({shown}): {e}"));
        }
    }
    let keep = record.status != Status::Passed || keep_passed;
    let telemetry = out.join("telemetry.jsonl");
    if keep && telemetry.is_file() {
        record.telemetry = Some(rel.join("telemetry.jsonl").display().to_string());
        // A run that ended gets its report (one that failed with an error never had one); a
        // report that cannot be written is a run error, as a run's own report was.
        let report = match record.error {
            None => write_report(&telemetry, &out.join("report.html")),
            Some(_) => Ok(()),
        };
        if let Err(e) = report {
            let e = CaseError::Run(e.to_string());
            record.status = Status::Invalid;
            record.reason = invalid_reason(&e);
            record.error = Some(format!("case {i} ({shown}): {e}"));
        }
    } else {
        let _ = std::fs::remove_dir_all(&out);
    }
    record.wall_s = start.elapsed().as_secs_f64();
    record
}
