//! The head-circle mission (valve turning) on the simulator: the engine is not door-specific.

use crate::common;

use std::path::Path;

use serpens::mission::launch::{run_in_sim, RunOptions, SimRun};
use serpens::telemetry::Telemetry;

#[test]
fn head_circle_tracks_the_circle_in_the_plant() {
    let out = std::env::temp_dir().join(format!("serpens-head-circle-{}", std::process::id()));
    let opts = SimRun::from(RunOptions {
        out_dir: Some(out.clone()),
        ..Default::default()
    });
    let mission = Path::new(env!("CARGO_MANIFEST_DIR")).join("missions/head_circle.yaml");
    let (_, summary) = run_in_sim(&mission, &opts, &mut |_| {}).expect("mission runs");
    assert_eq!(summary.outcome, "passed", "{}", summary.reason);
    assert_eq!(summary.collisions, 0);
    assert_eq!(summary.limit_trips, 0);
    assert!(summary.max_joint_ratio < 1.0);
    assert!(summary.min_v2 > 0.0 && summary.min_v3 > 0.0);

    // The true head (the plant's, moved only through the wheel constraints) follows the target.
    let t = Telemetry::read(&out.join("telemetry.jsonl")).expect("telemetry reads");
    common::assert_no_joint_jumps(&t, "missions/robots/paper_snake15.yaml");
    let mut worst = 0.0_f64;
    let mut travelled = 0.0_f64;
    let mut prev: Option<[f64; 3]> = None;
    for tick in t.ticks.iter().filter(|k| k.phase == "circle") {
        let (Some(target), Some(truth)) = (tick.target.head, &tick.truth) else {
            continue;
        };
        let h = truth.poses.head;
        let err =
            ((target[0] - h[0]).powi(2) + (target[1] - h[1]).powi(2) + (target[2] - h[2]).powi(2))
                .sqrt();
        worst = worst.max(err);
        if let Some(p) = prev {
            travelled += ((h[0] - p[0]).powi(2) + (h[1] - p[1]).powi(2)).sqrt();
        }
        prev = Some([h[0], h[1], h[2]]);
    }
    assert!(
        worst < 0.02,
        "true head strays {worst:.4} m from the circle"
    );
    // A full circle of radius 0.05 m is 0.314 m long.
    assert!(
        (travelled - 0.314).abs() < 0.03,
        "head travelled {travelled:.3} m"
    );
    assert!(out.join("report.html").exists());
    let _ = std::fs::remove_dir_all(&out);
}
