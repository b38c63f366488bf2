//! `serpens test`: run every mission under some paths on the simulator and compare the outcome
//! with what the mission expects (`expect: { outcome, max_duration_s }`).

use std::path::{Path, PathBuf};

use super::launch::{run_in_sim, SimRun};
use crate::mission::spec::Outcome;

/// One line per mission and the counts.
#[derive(Debug, Clone, Default)]
pub struct TestReport {
    pub lines: Vec<String>,
    pub passed: usize,
    pub failed: usize,
}

/// Mission files under a path: the file itself, or every `.yaml`/`.rhai` below a folder that
/// parses as a mission (robot and world descriptions, operator scripts and sweep files are
/// skipped by their folders' names).
pub fn mission_files(path: &Path) -> std::io::Result<Vec<PathBuf>> {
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
                if !matches!(name, "robots" | "worlds" | "operator" | "sweeps") {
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
    let mut report = TestReport::default();
    for p in paths {
        let files = mission_files(p).map_err(|e| format!("{}: {e}", p.display()))?;
        for f in files {
            let result = run_in_sim(
                &f,
                &SimRun {
                    operator: scripted_operator(&f),
                    ..Default::default()
                },
                &mut |_| {},
            );
            let (ok, line) = match result {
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
            };
            if ok {
                report.passed += 1;
            } else {
                report.failed += 1;
            }
            report.lines.push(line);
        }
    }
    Ok(report)
}
