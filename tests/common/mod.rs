//! Helpers shared by the integration tests (`mod common;` in each test file that needs them).
// Each test binary uses only some of these.
#![allow(dead_code)]

use std::path::{Path, PathBuf};
use std::process::Output;

/// The repository root.
pub fn root() -> &'static Path {
    Path::new(env!("CARGO_MANIFEST_DIR"))
}

/// An empty output folder `serpens-{tag}-{pid}-{name}` under the temp dir (removed first if a
/// previous run left it).
pub fn out_dir(tag: &str, name: &str) -> PathBuf {
    let d = std::env::temp_dir().join(format!("serpens-{tag}-{}-{name}", std::process::id()));
    let _ = std::fs::remove_dir_all(&d);
    d
}

/// A command's stdout and stderr, for assertion messages.
pub fn text(o: &Output) -> String {
    format!(
        "stdout:\n{}\nstderr:\n{}",
        String::from_utf8_lossy(&o.stdout),
        String::from_utf8_lossy(&o.stderr)
    )
}

/// The largest change of each servo goal between consecutive ticks of a run, over the bound
/// `speed_k · t_s` of the robot file (≤ 1 when no commanded step exceeds it). Panics when the
/// telemetry carries no servo goals.
pub fn servo_step_ratio(t: &serpens::telemetry::Telemetry, robot: &serpens::robot::Robot) -> f64 {
    let t_s = t.header.t_s;
    let mut worst = 0.0_f64;
    let mut prev: Option<&[f64]> = None;
    let mut counted = 0;
    for tick in &t.ticks {
        let sent = tick.servo_goals_rad.as_slice();
        if sent.is_empty() {
            continue;
        }
        if let Some(p) = prev {
            for (k, (a, b)) in sent.iter().zip(p).enumerate() {
                let bound = robot.joint_speed_limit_rad_s(k + 1) * t_s;
                worst = worst.max((a - b).abs() / bound);
            }
            counted += 1;
        }
        prev = Some(sent);
    }
    assert!(counted > 0, "the telemetry has no servo goals");
    worst
}

/// Asserts that no servo goal of a run changed by more than its speed limit times `t_s` in
/// one cycle (a relative margin of 1e-9 for rounding).
pub fn assert_servo_steps_bounded(
    t: &serpens::telemetry::Telemetry,
    robot: &serpens::robot::Robot,
) {
    let r = servo_step_ratio(t, robot);
    assert!(
        r <= 1.0 + 1e-9,
        "a servo goal stepped {r:.3}× its per-cycle bound"
    );
}

/// Asserts that no servo goal of a run stepped beyond the per-cycle bound of the robot file
/// `robot` (a path below the repository root), and that no phase's entry made the controller's
/// own goals jump (the blend-in). A phase's own targets may still move faster than the joints
/// can follow (a shape-fitting curve passing a sharp bend); the step bound cuts those.
pub fn assert_no_joint_jumps(t: &serpens::telemetry::Telemetry, robot: &str) {
    let robot = serpens::robot::Robot::load(&root().join(robot)).expect("robot");
    assert_servo_steps_bounded(t, &robot);
    let r = entry_step_ratio(t, &robot);
    assert!(
        r <= 1.0 + 1e-9,
        "a phase entry stepped a joint goal {r:.3}× its per-cycle bound"
    );
}

/// The largest change of a controller goal (`joints_commanded`, before the lift mapping and the
/// step bound) into the first two ticks of each phase, over the same bound.
pub fn entry_step_ratio(t: &serpens::telemetry::Telemetry, robot: &serpens::robot::Robot) -> f64 {
    let t_s = t.header.t_s;
    let ticks = &t.ticks;
    let mut worst = 0.0_f64;
    for i in 1..ticks.len() {
        let entry = ticks[i].phase != ticks[i - 1].phase
            || (i >= 2 && ticks[i - 1].phase != ticks[i - 2].phase);
        if !entry {
            continue;
        }
        for (k, (a, b)) in ticks[i]
            .joints_commanded
            .iter()
            .zip(&ticks[i - 1].joints_commanded)
            .enumerate()
        {
            let bound = robot.joint_speed_limit_rad_s(k + 1) * t_s;
            worst = worst.max((a - b).abs() / bound);
        }
    }
    worst
}
