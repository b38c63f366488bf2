//! The door-passing mission on the simulator. What is asserted here is what works today:
//! phase 1 (hook the knob, pull the door open along the hinge arc) with no collision and every
//! joint inside its limit. Phase 2 does not yet keep the knob (see docs/door_pass.md); the full
//! `passed` outcome is the mission's own `expect`, which `serpens test missions` reports.

use std::path::Path;

use serpens::mission::launch::{run_in_sim, SimRun};
use serpens::telemetry::Telemetry;

#[test]
fn phase_1_hooks_the_knob_and_pulls_the_door_open() {
    let out = std::env::temp_dir().join(format!("serpens-door-pass-{}", std::process::id()));
    let opts = SimRun {
        out_dir: Some(out.clone()),
        ..Default::default()
    };
    let mission = Path::new(env!("CARGO_MANIFEST_DIR")).join("missions/door_pass.yaml");
    let (_, summary) = run_in_sim(&mission, &opts, &mut |_| {}).expect("mission runs");
    let t = Telemetry::read(&out.join("telemetry.jsonl")).expect("telemetry reads");
    let names: Vec<&str> = summary.phases.iter().map(|p| p.name.as_str()).collect();
    assert!(names.starts_with(&["reach", "pull", "enter"]), "{names:?}");
    assert_eq!(
        summary.phases[0].exit, "to pull",
        "the hook caught the knob"
    );
    assert_eq!(summary.phases[1].exit, "to enter", "the pull kept the knob");
    let door_at_end_of_pull = t
        .ticks
        .iter()
        .filter(|k| k.phase == "pull")
        .filter_map(|k| k.truth.as_ref().and_then(|tr| tr.door_angle_rad))
        .last()
        .expect("door angle");
    assert!(
        door_at_end_of_pull.to_degrees() > 35.0,
        "door opened only {:.1}°",
        door_at_end_of_pull.to_degrees()
    );
    // The hook held the knob for the whole pull, as the simulator's truth has it.
    assert!(t
        .ticks
        .iter()
        .filter(|k| k.phase == "pull")
        .all(|k| k.hook == "engaged"));
    assert_eq!(summary.collisions, 0);
    assert!(summary.max_joint_ratio < 1.0);
    assert!(summary.min_v2 > 0.0 && summary.min_v3 > 0.0);
    let _ = std::fs::remove_dir_all(&out);
}
