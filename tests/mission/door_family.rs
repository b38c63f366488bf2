//! The door mission on doors other than the paper's: the named doors of `missions/worlds/`, a
//! small seeded sample of the door family measured as the full measurement is (`serpens sweep
//! run missions/sweeps/door_family.yaml`, docs/door_pass.md), and the placement error that the
//! simulator applies to the truth only.

use crate::common;
use crate::door_pass::first_tick_without_knob;

use std::path::{Path, PathBuf};

use serpens::mission::launch::{run_in_sim, RunOptions, SimRun};
use serpens::mission::Mission;
use serpens::sweep::{case, local, report, Status, Sweep};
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

fn family_sweep() -> Sweep {
    let path = common::root().join("missions/sweeps/door_family.yaml");
    Sweep::load(&path).expect("the family sweep loads").0
}

/// Every named door of the family passes with the one mission file, by the family
/// measurement's own verdict, and after the centring the hook lets go only in `release`.
#[test]
fn the_named_doors_pass() {
    let sweep = family_sweep();
    let mission = Mission::load(&common::root().join("missions/door_pass.yaml")).expect("loads");
    for name in ["narrow", "wide", "high_knob", "mirrored", "stiff"] {
        let world = common::root().join(format!("missions/worlds/{name}_door.yaml"));
        let (summary, t) = run(&world, None);
        assert_eq!(
            case::judge(&sweep, &mission, &summary),
            "",
            "{name}: {summary:?}"
        );
        let first_free = first_tick_without_knob(&t, "pull").expect("the hook lets go");
        assert_eq!(first_free.phase, "release", "{name}");
    }
}

/// A seeded sample of the family passes, run as the full measurement runs it (the doors are
/// drawn, not chosen: a regression of the mission or the library on the family shows here).
#[test]
fn a_seeded_sample_of_the_family_passes() {
    let (mut sweep, trees) =
        Sweep::load(&common::root().join("missions/sweeps/door_family.yaml")).expect("loads");
    sweep.samples = 2;
    sweep.seed = 2026;
    let dir = common::out_dir("door-family", "sample");
    let opts = local::RunOptions {
        jobs: 1,
        keep_passed: false,
        progress: false,
    };
    let c = local::run(&sweep, &trees, &dir, &opts).expect("the sweep runs");
    let _ = std::fs::remove_dir_all(&dir);
    assert_eq!(c.records.len(), 2);
    for r in &c.records {
        assert_eq!(
            r.status,
            Status::Passed,
            "case {}: {} {:?}",
            r.index,
            r.reason,
            r.values
        );
    }
    assert!(
        report::text_summary(&c.records).starts_with("pass rate 100.0 % (2 of 2)"),
        "{}",
        report::text_summary(&c.records)
    );
}

/// A door of the family on which the hook lets go in `enter` once the tail is near the doorway
/// (case 7 of the measurement, seed 1: a 0.61 m leaf, the robot turned 2.6°): the tail keeps to
/// its path, and the door passes. (Ending `enter` at that moment started the push with the tail
/// at the doorway, and the body scraped the latch jamb.)
#[test]
fn a_door_handed_over_early_still_passes() {
    let (mut sweep, trees) =
        Sweep::load(&common::root().join("missions/sweeps/door_family.yaml")).expect("loads");
    sweep.seed = 1;
    let mission = Mission::load(&common::root().join("missions/door_pass.yaml")).expect("loads");
    let dir = common::out_dir("door-family", "early-hand-over");
    let r = case::run_case(&sweep, &trees, 7, &dir, true);
    let t = r
        .telemetry
        .as_ref()
        .map(|rel| Telemetry::read(&dir.join(rel)).expect("telemetry"));
    let _ = std::fs::remove_dir_all(&dir);
    let t = t.expect("the case ran and kept its telemetry");
    let enter: Vec<_> = t.ticks.iter().filter(|k| k.phase == "enter").collect();
    let (entered_s, left_s) = match (enter.first(), enter.last()) {
        (Some(a), Some(b)) => (a.t, b.t),
        _ => panic!("no enter phase"),
    };
    let first_free = first_tick_without_knob(&t, "pull").expect("the hook lets go");
    assert!(
        first_free.t < entered_s + 20.0,
        "the hook let go at {:.1} s, {:.1} s into enter: case 7 no longer hands the door over \
         early; pick a case that does",
        first_free.t,
        first_free.t - entered_s
    );
    assert!(
        left_s - entered_s >= 22.0,
        "enter ended {:.1} s in, before the tail's path (22 s)",
        left_s - entered_s
    );
    let summary = r.summary.expect("summary");
    assert_eq!(case::judge(&sweep, &mission, &summary), "", "{summary:?}");
    assert_eq!(r.status, Status::Passed, "{}", r.reason);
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
