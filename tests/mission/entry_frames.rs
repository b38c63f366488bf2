//! Targets in the frames fixed where a phase begins (`entry`, `head_at_entry`,
//! `tail_at_entry`): the same in YAML and Rhai, run on the simulator, shown by the preview.

use crate::common;

use std::path::{Path, PathBuf};

use serpens::mission::launch::{run_in_sim, RunOptions, SimRun};
use serpens::telemetry::Telemetry;

/// Offset of the head target in `head_at_entry`: x, y, z (m), R, P, Y (rad).
const OFFSET: [f64; 6] = [0.03, 0.02, 0.04, 0.0, -0.1, 0.1];

/// The open floor's start posture turned by 40° (so that a frame's yaw matters).
const START: &str = "start:\n  base_xy_m: [0.2, -0.1]\n  base_yaw: { deg: 40 }\n  joints: [0, -0.3, 0, -0.3, 0, 0.7, 0.0, 0.0, 0.4304, 0.0, 0.5997, 0.0, 0.4053, 0.0, -0.035, 0.0, -0.4541, 0.0, -0.5977, 0.0, -0.3788, 0.0, 0.0699, 0.0, 0.4762, 0.0, 0.5936, 0.0, 0.351]\n";

fn robot() -> PathBuf {
    common::root().join("missions/robots/paper_snake15.yaml")
}

/// `settle` (hold), then `nudge` (first phase when `first`): the head to OFFSET in `frame`.
fn yaml(frame: &str, first: bool) -> String {
    let settle = "  - name: settle\n    controller: hold\n    transitions:\n      - { timeout_s: 0.3, next: nudge }\n";
    format!(
        "name: nudge\nrobot: {}\nworld: {}\nparams: {{ k_p: [0.5] }}\n{START}phases:\n{}  - name: nudge\n    controller: head_pose\n    modes: s1\n    targets:\n      head:\n        frame: {frame}\n        waypoints:\n          - {{ t_s: 2.0, pose: {OFFSET:?} }}\n    transitions:\n      - {{ timeout_s: 2.5, next: done }}\n",
        robot().display(),
        common::root().join("missions/worlds/open_floor.yaml").display(),
        if first { "" } else { settle },
    )
}

fn write(dir: &Path, name: &str, text: &str) -> PathBuf {
    std::fs::create_dir_all(dir).unwrap();
    let p = dir.join(name);
    std::fs::write(&p, text).unwrap();
    p
}

/// `offset` (in a frame at `entry`'s position and yaw) in the world, computed here.
fn expected_world(entry: &[f64; 6], offset: &[f64; 6]) -> [f64; 6] {
    let (s, c) = entry[5].sin_cos();
    [
        entry[0] + c * offset[0] - s * offset[1],
        entry[1] + s * offset[0] + c * offset[1],
        entry[2] + offset[2],
        offset[3],
        offset[4],
        entry[5] + offset[5],
    ]
}

#[test]
fn a_head_target_at_entry_is_offset_from_where_the_head_was() {
    for frame in ["head_at_entry", "entry"] {
        let dir = common::out_dir("entry-frames", frame);
        let m = write(&dir, "m.yaml", &yaml(frame, false));
        let out = dir.join("out");
        let opts = SimRun::from(RunOptions {
            out_dir: Some(out.clone()),
            ..Default::default()
        });
        let (_, summary) = run_in_sim(&m, &opts, &mut |_| {}).expect("runs");
        assert_eq!(summary.outcome, "passed", "{frame}: {}", summary.reason);
        let t = Telemetry::read(&out.join("telemetry.jsonl")).unwrap();
        let nudge: Vec<_> = t
            .ticks
            .iter()
            .filter(|k| k.phase == "nudge" && k.target.head.is_some())
            .collect();
        let first = nudge.first().expect("the phase ran");
        // The entry pose: the estimate the phase began with (its first target, at t = 0).
        let entry = first.target.head.expect("a head target");
        for (a, b) in entry.iter().zip(&first.estimate.head) {
            assert!(
                (a - b).abs() < 1e-3,
                "{frame}: entry {entry:?} vs {:?}",
                first.estimate.head
            );
        }
        let last = nudge.last().unwrap().target.head.unwrap();
        let want = expected_world(&entry, &OFFSET);
        for k in 0..6 {
            assert!(
                (last[k] - want[k]).abs() < 1e-9,
                "{frame}: component {k}: target {last:?}, expected {want:?}"
            );
        }
        // The head followed it (a few mm).
        let head = nudge.last().unwrap().estimate.head;
        let d = ((head[0] - want[0]).powi(2)
            + (head[1] - want[1]).powi(2)
            + (head[2] - want[2]).powi(2))
        .sqrt();
        assert!(d < 0.01, "{frame}: the head ended {d:.4} m from its target");
    }
}

#[test]
fn yaml_and_rhai_write_entry_frames_alike_and_unknown_frames_are_positioned() {
    let dir = common::out_dir("entry-frames", "rhai");
    let y = write(&dir, "m.yaml", &yaml("tail_at_entry", false));
    let rhai = format!(
        r#"let m = mission("nudge");
m.robot("{}");
m.world("{}");
m.params(#{{ k_p: [0.5] }});
m.start(#{{ base_xy_m: [0.2, -0.1], base_yaw: #{{ deg: 40 }}, joints: [0, -0.3, 0, -0.3, 0, 0.7, 0.0, 0.0, 0.4304, 0.0, 0.5997, 0.0, 0.4053, 0.0, -0.035, 0.0, -0.4541, 0.0, -0.5977, 0.0, -0.3788, 0.0, 0.0699, 0.0, 0.4762, 0.0, 0.5936, 0.0, 0.351] }});
m.phase(#{{ name: "settle", controller: "hold", transitions: [#{{ timeout_s: 0.3, next: "nudge" }}] }});
m.phase(#{{
    name: "nudge", controller: "head_pose", modes: "s1",
    targets: #{{ head: #{{ frame: "tail_at_entry", waypoints: [#{{ t_s: 2.0, pose: [0.03, 0.02, 0.04, 0.0, -0.1, 0.1] }}] }} }},
    transitions: [#{{ timeout_s: 2.5, next: "done" }}],
}});
m
"#,
        robot().display(),
        common::root()
            .join("missions/worlds/open_floor.yaml")
            .display()
    );
    let r = write(&dir, "m.rhai", &rhai);
    let ym = serpens::mission::Mission::load(&y).expect("yaml loads");
    let rm = serpens::mission::Mission::load(&r).expect("rhai loads");
    assert_eq!(ym, rm);
    // A misspelt built-in frame is an error at its field, listing the built-in frames.
    let bad = write(&dir, "bad.yaml", &yaml("head_at_entr", false));
    let diags = serpens::mission::check_mission(&bad);
    let d = diags
        .iter()
        .find(|d| d.message.contains("head_at_entr"))
        .expect("an error names the frame");
    assert_eq!(d.origin.line, 19, "{d}");
    assert!(d.message.contains("head_at_entry, tail_at_entry"), "{d}");
    // A mission's own frame may not take a built-in name.
    let clash = yaml("world", false).replace("phases:", "frames:\n  entry: { x_m: 1.0 }\nphases:");
    let clash = write(&dir, "clash.yaml", &clash);
    let diags = serpens::mission::check_mission(&clash);
    assert!(
        diags
            .iter()
            .any(|d| d.message.contains("`entry` is built in") && d.origin.line == 10),
        "{diags:?}"
    );
}

#[test]
fn the_preview_places_a_first_phase_entry_target_from_the_start() {
    let dir = common::out_dir("entry-frames", "preview");
    let m = write(&dir, "m.yaml", &yaml("head_at_entry", true));
    let p = serpens::preview::preview(&m, None).expect("previews");
    let head = p.start.head;
    let view = &p.phases[0].targets[0];
    let point = view.points.last().expect("a waypoint in the world");
    let want = expected_world(&head, &OFFSET);
    for k in 0..6 {
        assert!(
            (point.pose[k] - want[k]).abs() < 1e-9,
            "{:?} vs {want:?}",
            point.pose
        );
    }
    // After another phase the entry is not known before the run: said, not drawn.
    let m = write(&dir, "later.yaml", &yaml("head_at_entry", false));
    let p = serpens::preview::preview(&m, None).expect("previews");
    let view = &p.phases[1].targets[0];
    assert!(view.points.is_empty());
    assert!(
        view.description.contains("relative to phase entry"),
        "{}",
        view.description
    );
}
