//! The `serpens run` and `serpens test` contracts: exit codes, the summary JSON keys, the files
//! written, and the test report's lines. Every mission in `missions/` is run here.

use crate::common;
use common::{root, text};

use std::path::PathBuf;
use std::process::{Command, Output};

fn serpens(args: &[&std::ffi::OsStr]) -> Output {
    Command::new(env!("CARGO_BIN_EXE_serpens"))
        .current_dir(root())
        .args(args)
        .output()
        .expect("serpens runs")
}

fn out_dir(name: &str) -> PathBuf {
    common::out_dir("cli-run", name)
}

#[test]
fn run_writes_summary_json_telemetry_and_report() {
    let out = out_dir("tail");
    let summary = out.join("summary.json");
    let o = serpens(&[
        "run".as_ref(),
        "missions/tail_transport.yaml".as_ref(),
        "--out".as_ref(),
        out.as_os_str(),
        "--summary-json".as_ref(),
        summary.as_os_str(),
    ]);
    assert_eq!(o.status.code(), Some(0), "{}", text(&o));
    assert!(out.join("telemetry.jsonl").is_file());
    assert!(out.join("report.html").is_file());

    let s: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(&summary).unwrap()).unwrap();
    assert_eq!(s["outcome"], "passed", "{s}");
    assert!(s["reason"].is_string(), "{s}");
    assert!(s["duration_s"].as_f64().unwrap() > 0.0, "{s}");
    for key in [
        "collisions",
        "max_joint_ratio",
        "min_v2",
        "min_v3",
        "mode_switches",
    ] {
        assert!(s[key].is_number(), "`{key}` missing or not a number: {s}");
    }
    // No door in this world: the key is there, and null.
    assert!(
        s.as_object().unwrap().contains_key("door_max_angle_rad"),
        "{s}"
    );
    assert!(s["door_max_angle_rad"].is_null(), "{s}");
    let phases = s["phases"].as_array().expect("phases is an array");
    let names: Vec<&str> = phases.iter().map(|p| p["name"].as_str().unwrap()).collect();
    assert_eq!(names, ["settle", "move_tail"]);
    for p in phases {
        assert!(p["start_s"].is_number() && p["end_s"].is_number(), "{p}");
        assert!(p["exit"].is_string(), "{p}");
        assert!(p["start_s"].as_f64() <= p["end_s"].as_f64(), "{p}");
    }
    assert_eq!(phases[1]["exit"], "done");
    let _ = std::fs::remove_dir_all(&out);
}

#[test]
fn run_exits_1_for_an_aborted_mission_and_2_for_a_bad_file() {
    let out = out_dir("abort");
    let summary = out.join("summary.json");
    let o = serpens(&[
        "run".as_ref(),
        "tests/missions/unreachable.yaml".as_ref(),
        "--out".as_ref(),
        out.as_os_str(),
        "--summary-json".as_ref(),
        summary.as_os_str(),
    ]);
    assert_eq!(o.status.code(), Some(1), "{}", text(&o));
    let s: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(&summary).unwrap()).unwrap();
    assert_eq!(s["outcome"], "aborted", "{s}");
    assert!(out.join("telemetry.jsonl").is_file());

    let o = serpens(&[
        "run".as_ref(),
        "tests/missions/bad_goto.yaml".as_ref(),
        "--out".as_ref(),
        out.join("bad").as_os_str(),
    ]);
    assert_eq!(o.status.code(), Some(2), "{}", text(&o));
    assert!(
        String::from_utf8_lossy(&o.stderr).contains("bad_goto.yaml:9:9:"),
        "{}",
        text(&o)
    );
    assert!(!out.join("bad/telemetry.jsonl").exists());
    let o = serpens(&[
        "run".as_ref(),
        "tests/missions/no_such_mission.yaml".as_ref(),
    ]);
    assert_eq!(o.status.code(), Some(2), "{}", text(&o));
    let _ = std::fs::remove_dir_all(&out);
}

#[test]
fn test_prints_a_line_per_mission_and_the_counts() {
    // Two that meet their expectations (one expects to abort) and one that does not (the
    // native function it calls is not registered by `serpens test`).
    let o = serpens(&[
        "test".as_ref(),
        "tests/missions/unreachable.yaml".as_ref(),
        "tests/missions/runaway_hook.yaml".as_ref(),
        "tests/missions/native_function.yaml".as_ref(),
    ]);
    assert_eq!(o.status.code(), Some(1), "{}", text(&o));
    let stdout = String::from_utf8_lossy(&o.stdout);
    let lines: Vec<&str> = stdout.lines().collect();
    assert_eq!(lines.len(), 4, "{}", text(&o));
    assert!(
        lines[0].starts_with("ok   tests/missions/unreachable.yaml: aborted"),
        "{}",
        lines[0]
    );
    assert!(
        lines[1].starts_with("ok   tests/missions/runaway_hook.yaml: aborted"),
        "{}",
        lines[1]
    );
    assert!(
        lines[2].starts_with("FAIL tests/missions/native_function.yaml: aborted"),
        "{}",
        lines[2]
    );
    assert_eq!(lines[3], "2 passed, 1 failed");

    let o = serpens(&["test".as_ref(), "tests/missions/unreachable.yaml".as_ref()]);
    assert_eq!(o.status.code(), Some(0), "{}", text(&o));
    assert!(String::from_utf8_lossy(&o.stdout).ends_with("1 passed, 0 failed\n"));
}

/// Every mission in `missions/` (robots and worlds excluded), run by `serpens test`.
const MISSIONS: &[&str] = &["missions/head_circle.yaml", "missions/tail_transport.yaml"];
/// The door-passing missions (the paper's experiment), listed apart from the others.
const DOOR_MISSIONS: &[&str] = &[
    "missions/door_pass.yaml",
    "missions/door_pass.rhai",
    "missions/door_pass_teleop.yaml",
    "missions/door_pass_physics.yaml",
];

#[test]
fn serpens_test_passes_every_mission_in_missions() {
    let listed: Vec<&str> = MISSIONS.iter().chain(DOOR_MISSIONS).copied().collect();
    let mut args: Vec<&std::ffi::OsStr> = vec!["test".as_ref()];
    args.extend(listed.iter().map(std::ffi::OsStr::new));
    let o = serpens(&args);
    assert_eq!(o.status.code(), Some(0), "{}", text(&o));
    let stdout = String::from_utf8_lossy(&o.stdout);
    for m in &listed {
        assert!(stdout.contains(&format!("ok   {m}:")), "{m}: {}", text(&o));
    }
    assert!(
        stdout.ends_with(&format!("{} passed, 0 failed\n", listed.len())),
        "{}",
        text(&o)
    );
}

#[test]
fn every_file_in_missions_is_listed_for_a_test() {
    // `serpens test missions` would pick up exactly these files.
    let found = serpens::mission::testing::mission_files(&root().join("missions")).unwrap();
    let listed: Vec<PathBuf> = MISSIONS
        .iter()
        .chain(DOOR_MISSIONS)
        .map(|m| root().join(m))
        .collect();
    for f in &found {
        assert!(
            listed.contains(f),
            "{} is in missions/ but no test runs it: add it to MISSIONS in tests/cli/run.rs",
            f.display()
        );
    }
    for l in &listed {
        assert!(found.contains(l), "{} is listed but not found", l.display());
    }
}

#[test]
fn run_estimate_chooses_the_head_estimate_source() {
    // The kinematic simulator's readings are quantised to the encoder's ticks, so an estimate
    // driven by the measured joints differs from one driven by the commanded input.
    let heads = |tag: &str, extra: &[&str]| -> Vec<serde_json::Value> {
        let out = out_dir(&format!("estimate-{tag}"));
        let mut args: Vec<&std::ffi::OsStr> = vec![
            "run".as_ref(),
            "missions/head_circle.yaml".as_ref(),
            "--time-limit-s".as_ref(),
            "2".as_ref(),
            "-q".as_ref(),
            "--out".as_ref(),
            out.as_os_str(),
        ];
        args.extend(extra.iter().map(std::ffi::OsStr::new));
        let o = serpens(&args);
        // Stopped by the time limit: outcome failed, exit code 1.
        assert_eq!(o.status.code(), Some(1), "{}", text(&o));
        std::fs::read_to_string(out.join("telemetry.jsonl"))
            .unwrap()
            .lines()
            .map(|l| serde_json::from_str::<serde_json::Value>(l).unwrap())
            .filter(|v| v["type"] == "tick")
            .map(|v| v["estimate"]["head"].clone())
            .collect()
    };
    let default = heads("default", &[]);
    let commanded = heads("commanded", &["--estimate", "commanded"]);
    let measured = heads("measured", &["--estimate", "measured"]);
    assert!(default.len() >= 20, "{} ticks", default.len());
    assert_eq!(commanded, default, "commanded is the default");
    assert_eq!(measured.len(), default.len());
    assert_ne!(measured, default, "--estimate measured reaches the run");

    let o = serpens(&[
        "run".as_ref(),
        "missions/head_circle.yaml".as_ref(),
        "--estimate".as_ref(),
        "guessed".as_ref(),
    ]);
    assert_eq!(o.status.code(), Some(2), "{}", text(&o));
    assert!(text(&o).contains("guessed"), "{}", text(&o));
}
