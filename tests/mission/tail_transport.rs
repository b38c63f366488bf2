//! Two-point control moving the tail while the head holds still (transport), on the simulator.

use crate::common;

use std::path::Path;

use serpens::mission::launch::{run_in_sim, RunOptions, SimRun};
use serpens::telemetry::Telemetry;

#[test]
fn tail_reaches_its_target_while_the_head_holds() {
    let out = std::env::temp_dir().join(format!("serpens-tail-transport-{}", std::process::id()));
    let opts = SimRun::from(RunOptions {
        out_dir: Some(out.clone()),
        ..Default::default()
    });
    let mission = Path::new(env!("CARGO_MANIFEST_DIR")).join("missions/tail_transport.yaml");
    let (_, summary) = run_in_sim(&mission, &opts, &mut |_| {}).expect("mission runs");
    assert_eq!(summary.outcome, "passed", "{}", summary.reason);
    assert_eq!(summary.limit_trips, 0);
    let t = Telemetry::read(&out.join("telemetry.jsonl")).expect("telemetry reads");
    common::assert_no_joint_jumps(&t, "missions/robots/paper_snake15.yaml");
    let moving: Vec<_> = t.ticks.iter().filter(|k| k.phase == "move_tail").collect();
    let first = moving.first().and_then(|k| k.truth.clone()).expect("truth");
    let last = moving.last().expect("ticks");
    let truth = last.truth.as_ref().expect("truth");
    let goal = [-1.50, -1.20];
    let tail_err =
        ((truth.poses.tail[0] - goal[0]).powi(2) + (truth.poses.tail[1] - goal[1]).powi(2)).sqrt();
    assert!(tail_err < 0.01, "true tail {tail_err:.4} m from its goal");
    let tail_moved = ((truth.poses.tail[0] - first.poses.tail[0]).powi(2)
        + (truth.poses.tail[1] - first.poses.tail[1]).powi(2))
    .sqrt();
    assert!(tail_moved > 0.09, "the tail moved only {tail_moved:.3} m");
    let h0 = first.poses.head;
    let h1 = truth.poses.head;
    let head_moved =
        ((h1[0] - h0[0]).powi(2) + (h1[1] - h0[1]).powi(2) + (h1[2] - h0[2]).powi(2)).sqrt();
    assert!(
        head_moved < 0.03,
        "the head drifted {head_moved:.3} m while holding"
    );
    let _ = std::fs::remove_dir_all(&out);
}
