//! The door mission on doors other than the paper's: the named doors of `missions/worlds/`, a
//! small seeded sample of the door family (`serpens::door::family`; the full measurement is
//! `cargo run --release --example door_family`, docs/door_pass.md), and the placement error
//! that the simulator applies to the truth only.

use crate::common;

use std::path::{Path, PathBuf};

use serpens::door::family::{DoorSample, FamilyRanges, Verdict};
use serpens::mission::launch::{run_in_sim, RunOptions, SimRun};
use serpens::telemetry::{Summary, Telemetry};

fn run(world: &Path, time_limit_s: Option<f64>) -> (Summary, Telemetry) {
    let name = world.file_stem().and_then(|s| s.to_str()).unwrap_or("door");
    let out = common::out_dir("door-family", name);
    let opts = SimRun::from(RunOptions {
        world: Some(world.to_path_buf()),
        out_dir: Some(out.clone()),
        time_limit_s,
        ..Default::default()
    });
    let mission = common::root().join("missions/door_pass.yaml");
    let (_, summary) = run_in_sim(&mission, &opts, &mut |_| {}).expect("mission runs");
    let t = Telemetry::read(&out.join("telemetry.jsonl")).expect("telemetry");
    let _ = std::fs::remove_dir_all(&out);
    (summary, t)
}

fn write_world(name: &str, text: &str) -> PathBuf {
    let path = std::env::temp_dir().join(format!("serpens-{name}-{}.yaml", std::process::id()));
    std::fs::write(&path, text).expect("write world");
    path
}

/// Every named door of the family passes with the one mission file, cleanly by the family's
/// criterion, and the hook lets go only in `release`.
#[test]
fn the_named_doors_pass() {
    for name in ["narrow", "wide", "high_knob", "mirrored", "stiff"] {
        let world = common::root().join(format!("missions/worlds/{name}_door.yaml"));
        let (summary, t) = run(&world, None);
        assert_eq!(
            Verdict::of(&summary),
            Verdict::Passed,
            "{name}: {summary:?}"
        );
        let first_free = t
            .ticks
            .iter()
            .skip_while(|k| k.phase == "reach" || k.phase == "search")
            .find(|k| k.hook != "engaged")
            .expect("the hook lets go");
        assert_eq!(first_free.phase, "release", "{name}");
    }
}

/// A seeded sample of the family passes (the doors are drawn, not chosen: a regression of the
/// mission or the library on the family shows here first).
#[test]
fn a_seeded_sample_of_the_family_passes() {
    let ranges = FamilyRanges::paper_kind();
    for i in 0..2 {
        let door = DoorSample::draw(&ranges, 2026, i);
        let world = write_world(&format!("family-{i}"), &door.world_yaml("family"));
        let (summary, _) = run(&world, None);
        let _ = std::fs::remove_file(&world);
        assert_eq!(
            Verdict::of(&summary),
            Verdict::Passed,
            "{}: {summary:?}",
            door.describe()
        );
    }
}

/// The world's placement error moves the simulated robot; the estimate starts where the mission
/// assumes the robot is.
#[test]
fn placement_error_moves_the_truth_not_the_estimate() {
    let paper =
        std::fs::read_to_string(common::root().join("missions/worlds/paper_door.yaml")).unwrap();
    assert!(paper.contains("placement_error: { xy_m: [0.0, 0.0], yaw: 0.0 }"));
    let moved = paper.replace(
        "placement_error: { xy_m: [0.0, 0.0], yaw: 0.0 }",
        "placement_error: { xy_m: [0.02, -0.03] }",
    );
    let head0 = |text: &str, name: &str| {
        let world = write_world(name, text);
        let (_, t) = run(&world, Some(0.2));
        let _ = std::fs::remove_file(&world);
        let k = &t.ticks[0];
        (k.estimate.head, k.truth.as_ref().expect("truth").poses.head)
    };
    let (est0, truth0) = head0(&paper, "placed-exactly");
    let (est1, truth1) = head0(&moved, "placed-off");
    // The same estimate; the truth shifted by the error (the first tick is before any motion).
    for i in 0..6 {
        assert!((est0[i] - est1[i]).abs() < 1e-12, "estimate {i}");
    }
    assert!((truth0[0] - est0[0]).abs() < 1e-3 && (truth0[1] - est0[1]).abs() < 1e-3);
    assert!((truth1[0] - truth0[0] - 0.02).abs() < 1e-3, "{truth1:?}");
    assert!((truth1[1] - truth0[1] + 0.03).abs() < 1e-3, "{truth1:?}");
}
