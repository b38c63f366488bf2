//! `joint_pose` with `move:` (only the joints that change) and `lower_head`: on the simulator the
//! named joints reach their goals, every other joint stays where it was, and nothing jumps.

use crate::common;

use std::path::PathBuf;

use serpens::mission::launch::{run_in_sim, RunOptions, SimRun};
use serpens::telemetry::Telemetry;

/// Runs `phase` (YAML lines of the second phase, after 0.3 s of `hold`) on the open floor.
fn run(name: &str, phase: &str) -> Telemetry {
    let dir = common::out_dir("joint-moves", name);
    std::fs::create_dir_all(&dir).unwrap();
    let text = format!(
        "name: {name}\nrobot: {}\nworld: {}\nphases:\n  - name: settle\n    controller: hold\n    transitions:\n      - {{ timeout_s: 0.3, next: act }}\n  - name: act\n{phase}    transitions:\n      - {{ timeout_s: 3.0, next: done }}\n",
        common::root().join("missions/robots/paper_snake15.yaml").display(),
        common::root().join("missions/worlds/open_floor.yaml").display(),
    );
    let m: PathBuf = dir.join("m.yaml");
    std::fs::write(&m, text).unwrap();
    let out = dir.join("out");
    let opts = SimRun::from(RunOptions {
        out_dir: Some(out.clone()),
        ..Default::default()
    });
    let (_, s) = run_in_sim(&m, &opts, &mut |_| {}).expect("runs");
    assert_eq!(s.outcome, "passed", "{name}: {}", s.reason);
    common::assert_no_joint_jumps(
        &Telemetry::read(&out.join("telemetry.jsonl")).unwrap(),
        "missions/robots/paper_snake15.yaml",
    );
    Telemetry::read(&out.join("telemetry.jsonl")).unwrap()
}

/// The measured joints at the first and the last tick of phase `act`.
fn ends(t: &Telemetry) -> (Vec<f64>, Vec<f64>) {
    let act: Vec<_> = t.ticks.iter().filter(|k| k.phase == "act").collect();
    (
        act.first().unwrap().joints_measured.clone(),
        act.last().unwrap().joints_measured.clone(),
    )
}

#[test]
fn move_changes_only_the_named_joints() {
    let t = run(
        "move",
        "    controller: joint_pose\n    targets:\n      joints:\n        duration_s: 2.0\n        move: { 7: { deg: 20 }, 9: -0.1 }\n",
    );
    let (first, last) = ends(&t);
    assert!(
        (last[6] - 20f64.to_radians()).abs() < 0.01,
        "joint 7: {}",
        last[6]
    );
    assert!((last[8] + 0.1).abs() < 0.01, "joint 9: {}", last[8]);
    for k in (0..first.len()).filter(|k| ![6, 8].contains(k)) {
        assert!(
            (last[k] - first[k]).abs() < 0.01,
            "joint {} moved from {} to {}",
            k + 1,
            first[k],
            last[k]
        );
    }
}

#[test]
fn lower_head_brings_the_head_pitch_joints_to_zero_and_holds_the_rest() {
    let t = run(
        "lower",
        "    controller: lower_head\n    targets: { duration_s: 2.0 }\n",
    );
    let (first, last) = ends(&t);
    // paper_snake15: n_h = 2, so the head part's pitch joints are 2, 4 and 6.
    let pitch = [1usize, 3, 5];
    assert!(
        pitch.iter().any(|&k| first[k].abs() > 0.2),
        "the open floor's start raises the head: {first:?}"
    );
    for k in 0..first.len() {
        let want = if pitch.contains(&k) { 0.0 } else { first[k] };
        assert!(
            (last[k] - want).abs() < 0.01,
            "joint {}: {} at the end, expected {want}",
            k + 1,
            last[k]
        );
    }
}

#[test]
fn move_names_joints_of_the_robot_only() {
    let dir = common::out_dir("joint-moves", "bad");
    std::fs::create_dir_all(&dir).unwrap();
    let text = format!(
        "name: bad\nrobot: {}\nphases:\n  - name: act\n    controller: joint_pose\n    targets:\n      joints: {{ duration_s: 1.0, move: {{ 30: 0.1 }} }}\n",
        common::root().join("missions/robots/paper_snake15.yaml").display(),
    );
    let m = dir.join("m.yaml");
    std::fs::write(&m, text).unwrap();
    let diags = serpens::mission::check_mission(&m);
    assert!(
        diags
            .iter()
            .any(|d| d.message.contains("`30` is not a joint")
                && d.message.contains("1 to 29")
                && d.origin.line == 7),
        "{diags:?}"
    );
}
