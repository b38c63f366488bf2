//! A YAML mission and the same mission built by Rhai are one mission: they compile to equal
//! `Mission`s (`tests/mission/load.rs`) and, run on the simulator, write the same telemetry,
//! tick for tick.

use crate::common;

use std::path::{Path, PathBuf};

use serpens::mission::launch::{run_in_sim, RunOptions, SimRun};
use serpens::telemetry::Telemetry;

fn missions() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("tests/missions")
}

fn out_dir(name: &str) -> PathBuf {
    common::out_dir("yaml-rhai", name)
}

/// Runs a mission on the simulator and returns its telemetry lines as JSON values.
fn run(file: &str) -> (serpens::telemetry::Summary, Vec<serde_json::Value>, PathBuf) {
    let out = out_dir(file);
    let opts = SimRun::from(RunOptions {
        out_dir: Some(out.clone()),
        ..Default::default()
    });
    let (_, summary) =
        run_in_sim(&missions().join(file), &opts, &mut |_| {}).expect("mission runs");
    let path = out.join("telemetry.jsonl");
    let text = std::fs::read_to_string(&path).expect("telemetry written");
    let lines = text
        .lines()
        .map(|l| serde_json::from_str(l).expect("every line is JSON"))
        .collect();
    (summary, lines, out)
}

#[test]
fn yaml_and_rhai_missions_write_identical_telemetry() {
    let (ys, yaml, yaml_out) = run("head_circle.yaml");
    let (rs, rhai, rhai_out) = run("head_circle.rhai");

    // The mission runs through all its phases (it is not a trivially short run).
    assert_eq!(ys.outcome, "passed", "{}", ys.reason);
    let names: Vec<&str> = ys.phases.iter().map(|p| p.name.as_str()).collect();
    assert_eq!(names, ["raise", "circle", "rest"]);
    let t = Telemetry::read(&yaml_out.join("telemetry.jsonl")).expect("telemetry reads");
    assert!(t.ticks.len() > 100, "{} ticks", t.ticks.len());
    assert!(t.summary.is_some());

    // Line for line: header, every tick, summary. No field differs (the file names of the
    // missions appear nowhere in the telemetry), so nothing is removed before comparing.
    assert_eq!(yaml.len(), rhai.len(), "number of telemetry lines");
    for (i, (y, r)) in yaml.iter().zip(&rhai).enumerate() {
        assert_eq!(y, r, "telemetry line {} differs", i + 1);
    }
    assert_eq!(ys, rs);

    let _ = std::fs::remove_dir_all(&yaml_out);
    let _ = std::fs::remove_dir_all(&rhai_out);
}
