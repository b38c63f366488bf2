//! `serpens test`: run every mission under some paths on the simulator and compare the outcome
//! with what the mission expects (`expect: { outcome, max_duration_s }`).

use std::path::{Path, PathBuf};

use super::launch::{run_in_sim, RunOptions, SimRun};
use crate::mission::spec::Outcome;

/// One line per mission and the counts.
#[derive(Debug, Clone, Default)]
pub struct TestReport {
    pub lines: Vec<String>,
    pub passed: usize,
    pub failed: usize,
    /// Files found that are not missions (worlds, robots, sweeps, operator scripts, libraries).
    pub skipped: usize,
}

/// What a `.yaml`/`.rhai` file is, judged by its content: only missions are run.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum FileKind {
    Mission,
    World,
    Robot,
    Sweep,
    Operator,
    /// A Rhai file that builds no mission (a stdlib module or a mission's function library).
    ScriptLibrary,
    /// Neither (or not readable or not parsed as YAML).
    Other,
}

impl FileKind {
    /// How `serpens test` names it when it skips it.
    pub fn describe(self) -> &'static str {
        match self {
            FileKind::Mission => "a mission",
            FileKind::World => "a world file",
            FileKind::Robot => "a robot file",
            FileKind::Sweep => "a sweep file",
            FileKind::Operator => "an operator script",
            FileKind::ScriptLibrary => "a Rhai function library",
            FileKind::Other => "not a mission (no top-level `phases:`)",
        }
    }
}

/// The kind of the file at `path`: a YAML file by its top-level keys (`phases` → mission;
/// `walls`, `door` or `robot_start` → world; `wheel_pairs` or `joint_limits` → robot; `vary`,
/// `design` or `pass` → sweep; a list → operator script), a Rhai file by whether it calls
/// `mission(`.
pub fn file_kind(path: &Path) -> FileKind {
    let Ok(text) = std::fs::read_to_string(path) else {
        return FileKind::Other;
    };
    if path.extension().and_then(|e| e.to_str()) == Some("rhai") {
        return if text.contains("mission(") {
            FileKind::Mission
        } else {
            FileKind::ScriptLibrary
        };
    }
    match serde_yaml::from_str::<serde_yaml::Value>(&text) {
        Ok(serde_yaml::Value::Mapping(m)) => {
            let has = |k: &str| m.contains_key(k);
            if has("phases") {
                FileKind::Mission
            } else if has("walls") || has("door") || has("robot_start") {
                FileKind::World
            } else if has("wheel_pairs") || has("joint_limits") {
                FileKind::Robot
            } else if has("vary") || has("design") || has("pass") {
                FileKind::Sweep
            } else {
                FileKind::Other
            }
        }
        Ok(serde_yaml::Value::Sequence(_)) => FileKind::Operator,
        // A mission with a YAML error is still a mission: running it reports the error.
        _ if text.lines().any(|l| l.starts_with("phases:")) => FileKind::Mission,
        _ => FileKind::Other,
    }
}

/// Folders `serpens test` does not search: descriptions, operator scripts, sweeps, modules,
/// templates and build output.
const NOT_MISSION_FOLDERS: &[&str] = &[
    "robots",
    "worlds",
    "operator",
    "sweeps",
    "stdlib",
    "templates",
    "schemas",
    "target",
];

/// Mission files under a path: the file itself, or every `.yaml`/`.rhai` below a folder that
/// is a mission by [`file_kind`] (robot and world descriptions, operator scripts and sweep
/// files are skipped, as are folders named after them).
pub fn mission_files(path: &Path) -> std::io::Result<Vec<PathBuf>> {
    Ok(candidate_files(path)?
        .into_iter()
        .filter(|p| path.is_file() || file_kind(p) == FileKind::Mission)
        .collect())
}

/// Every `.yaml`/`.rhai` file under `path` outside [`NOT_MISSION_FOLDERS`] (or `path` itself).
fn candidate_files(path: &Path) -> std::io::Result<Vec<PathBuf>> {
    if path.is_file() {
        return Ok(vec![path.to_path_buf()]);
    }
    let mut out = Vec::new();
    let mut dirs = vec![path.to_path_buf()];
    while let Some(d) = dirs.pop() {
        let mut entries: Vec<PathBuf> = std::fs::read_dir(&d)?
            .filter_map(|e| e.ok().map(|e| e.path()))
            .collect();
        entries.sort();
        for p in entries {
            let name = p.file_name().and_then(|n| n.to_str()).unwrap_or("");
            if name.starts_with('.') {
                continue; // hidden files and folders are not missions
            }
            if p.is_dir() {
                if !NOT_MISSION_FOLDERS.contains(&name) {
                    dirs.push(p);
                }
            } else if matches!(
                p.extension().and_then(|e| e.to_str()),
                Some("yaml" | "yml" | "rhai")
            ) {
                out.push(p);
            }
        }
    }
    out.sort();
    Ok(out)
}

/// How much `serpens test` prints.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum Verbosity {
    /// Only failing missions.
    Quiet,
    /// One line per mission, and the files skipped.
    #[default]
    Normal,
    /// Also every mission's phases, `log()` lines and events, with the mission time.
    Verbose,
}

/// The scripted operator of a teleoperated mission: `operator/<mission stem>.yaml` (or `.csv`)
/// next to the mission file, if there is one.
pub fn scripted_operator(mission: &Path) -> Option<PathBuf> {
    let stem = mission.file_stem()?;
    let dir = mission.parent()?.join("operator");
    ["yaml", "csv"]
        .iter()
        .map(|ext| dir.join(stem).with_extension(ext))
        .find(|p| p.is_file())
}

fn outcome_name(o: Outcome) -> &'static str {
    match o {
        Outcome::Passed => "passed",
        Outcome::Failed => "failed",
        Outcome::Aborted => "aborted",
    }
}

/// Runs every mission found under `paths`.
pub fn run_paths(paths: &[PathBuf]) -> Result<TestReport, String> {
    run_paths_with(paths, Verbosity::Normal)
}

/// Runs every mission found under `paths`, the lines as `verbosity` asks. A file given by name
/// that is not a mission is skipped with a line that says what it is.
pub fn run_paths_with(paths: &[PathBuf], verbosity: Verbosity) -> Result<TestReport, String> {
    let mut report = TestReport::default();
    for p in paths {
        let files = candidate_files(p).map_err(|e| format!("{}: {e}", p.display()))?;
        for f in files {
            let kind = file_kind(&f);
            if kind != FileKind::Mission {
                report.skipped += 1;
                if p.is_file() && verbosity != Verbosity::Quiet {
                    report
                        .lines
                        .push(format!("skip {}: {}", f.display(), kind.describe()));
                }
                continue;
            }
            let (ok, line) = test_one(&f, verbosity, &mut report.lines);
            if ok {
                report.passed += 1;
            } else {
                report.failed += 1;
            }
            if !ok || verbosity != Verbosity::Quiet {
                report.lines.push(line);
            }
        }
    }
    Ok(report)
}

/// Runs one mission; whether it met its expectation, and its line. In verbose mode the run's
/// progress goes to `lines` as it comes.
fn test_one(f: &Path, verbosity: Verbosity, lines: &mut Vec<String>) -> (bool, String) {
    let mut progress = |p: &super::Progress| {
        if verbosity != Verbosity::Verbose {
            return;
        }
        match p {
            super::Progress::PhaseEntered { name, t_s } => {
                lines.push(format!("    [{t_s:>7.1} s] phase {name}"));
            }
            super::Progress::Event { t_s, message } => {
                lines.push(format!("    [{t_s:>7.1} s] {message}"));
            }
        }
    };
    let result = run_in_sim(
        f,
        &SimRun::from(RunOptions {
            operator: scripted_operator(f),
            ..Default::default()
        }),
        &mut progress,
    );
    match result {
        Ok((mission, summary)) => {
            let want = mission
                .expect
                .as_ref()
                .map(|e| outcome_name(e.outcome))
                .unwrap_or("passed");
            let max = mission.expect.as_ref().and_then(|e| e.max_duration_s);
            let in_time = max.is_none_or(|m| summary.duration_s <= m);
            let ok = summary.outcome == want && in_time;
            let detail = format!(
                "{} in {:.1} s ({})",
                summary.outcome, summary.duration_s, summary.reason
            );
            let expect = match max {
                Some(m) => format!("expected {want} within {m:.0} s"),
                None => format!("expected {want}"),
            };
            (
                ok,
                format!(
                    "{} {}: {detail}; {expect}",
                    if ok { "ok  " } else { "FAIL" },
                    f.display()
                ),
            )
        }
        Err(e) => (false, format!("FAIL {}: {e}", f.display())),
    }
}
