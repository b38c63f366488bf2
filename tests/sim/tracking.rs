//! Phase-1 tracking in the plant: the real [`Controller`] on one fixed mode of Table 3
//! (`s1`, first mode) drives the simulator through a runtime-like loop, and the **true** head
//! (moved only by the plant's wheel constraints) is compared with the target, and the head
//! estimate (integrated through the model, Sec. 6) with the truth.
//!
//! Loop per control cycle `t_s`, as in `mission/run/runner.rs`: read the joints → model state from
//! the measured joints and the estimated head pose → controller step → `goals += u·t_s` →
//! estimate `+= (A_p⁺B_p u)·t_s` → command (goals and mode) → advance `t_s`.
//!
//! Target: from the start head pose, a 5 cm min-jerk move along the head's heading plus a yaw
//! change of 0.15 rad, over 4 s, then 1 s of hold.
//!
//! ## Tolerance for the default plant
//! The default servos have no lag and bound the speed at π rad/s; the input constraint keeps
//! `‖u‖ ≤ u_lim = 2 rad/s`, so a goal increment of at most `u_lim·t_s = 0.2 rad` is reached in
//! at most 0.064 s < `t_s`: the true joints land on the integrated goals every cycle. What is
//! left between target and true head is
//! - the readings' quantisation, `Δ = 2π/4096` rad: the controller works on a posture off by up
//!   to `Δ/2` per joint. Through the head part's lever arms (joint k of the head part, k = 1..6,
//!   sits `k·l` from the head tip) that is `Σ_k k·l·Δ/2 = 21·l·Δ/2 ≈ 1.6 mm` of head position
//!   per cycle's posture, which the feedback `K_p` (0.5 1/s, as in `head_circle.yaml`) does not
//!   see (it acts on the estimate);
//! - the servo path within a cycle: joints run at up to π rad/s and stop at the goal, not along
//!   the straight line `u·t` the model integrates; through the nonholonomic wheel constraints
//!   this is a second-order error per cycle.
//!
//! - the lift mapping (`backend/lift.rs`), exact for a straight base only: on the bent base
//!   the lifted wheels tilt the base slightly and the head drops by ≈ 2 mm at the first command
//!   (within the plant's 2 mm ground tolerance, which is the size of this term).
//!
//! We take twice the quantisation bound plus the same again for the path and lift terms:
//! **6.4 mm** (4 × 1.6 mm) for position, and for yaw `Δ/2` per yaw joint of the head part times
//! four (`4·3·Δ/2 ≈ 9.2 mrad`). The measured errors (printed with `--nocapture`, and in
//! `docs/simulator.md`) are inside. Slip (`slip_ratio > 0`) and servo lag (`servo_lag_s > 0`) break the model's
//! assumptions and must make the error measurably larger; that is asserted as an ordering.

use std::path::Path;

use serpens::backend::sim::{Posture, SimBackend, SimParams, World};
use serpens::backend::{Backend, Command};
use serpens::control::{
    ControlParams, Controller, EstimateSource, Estimator, ModelState, SelectionWait, Target, Tick,
    TickOutcome,
};
use serpens::kinematics::{head_pose_for_base, Geometry, Mode, ModelPhase};
use serpens::robot::Robot;

pub(super) const T_MOVE_S: f64 = 4.0;
pub(super) const T_HOLD_S: f64 = 1.0;
pub(super) const MOVE_M: f64 = 0.05;
pub(super) const YAW_RAD: f64 = 0.15;
/// The open floor's base wave (yaw bends up to 0.6 rad) scaled to bends of at most 0.24 rad:
/// the shared lift mapping is exact for a straight base only, and on the full wave lifting the
/// mode's base wheels leaves the base hanging on wheels 3 and 15 (a known limit of the lift mapping). With
/// bends of 0.25 rad the other wheels stay within the 2 mm ground tolerance (`docs/simulator.md`).
pub(super) const BASE_WAVE_SCALE: f64 = 0.4;
const QUANTUM_RAD: f64 = std::f64::consts::TAU / 4096.0;

fn root() -> &'static Path {
    Path::new(env!("CARGO_MANIFEST_DIR"))
}

/// Min-jerk law and its rate: `s(τ) = 10τ³ − 15τ⁴ + 6τ⁵`, τ = t/T clamped to [0, 1].
fn min_jerk(t: f64, total: f64) -> (f64, f64) {
    let tau = (t / total).clamp(0.0, 1.0);
    let s = tau.powi(3) * (10.0 - 15.0 * tau + 6.0 * tau * tau);
    let ds = if (0.0..1.0).contains(&tau) {
        30.0 * tau * tau * (1.0 - tau).powi(2) / total
    } else {
        0.0
    };
    (s, ds)
}

/// The head target at time `t` from the start head pose `p0`.
pub(super) fn target(p0: &[f64; 6], t: f64) -> Target {
    let (s, ds) = min_jerk(t, T_MOVE_S);
    let (sy, cy) = p0[5].sin_cos();
    let mut w = p0.to_vec();
    w[0] += MOVE_M * s * cy;
    w[1] += MOVE_M * s * sy;
    w[5] += YAW_RAD * s;
    let mut w_rate = vec![0.0; 6];
    w_rate[0] = MOVE_M * ds * cy;
    w_rate[1] = MOVE_M * ds * sy;
    w_rate[5] = YAW_RAD * ds;
    Target { w, w_rate }
}

/// What one run measured.
#[derive(Debug, Clone, Copy)]
struct Tracking {
    /// Largest distance true head ↔ target (m), and at the end.
    max_err_m: f64,
    final_err_m: f64,
    /// Largest |true yaw − target yaw| (rad).
    max_yaw_err_rad: f64,
    /// Estimator drift: largest and final distance estimated head ↔ true head (m).
    max_drift_m: f64,
    final_drift_m: f64,
    /// Final |estimated yaw − true yaw| (rad).
    final_yaw_drift_rad: f64,
    /// Distance the true head moved (m).
    moved_m: f64,
    limit_trips: usize,
}

fn dist3(a: &[f64], b: &[f64]) -> f64 {
    (0..3).map(|i| (a[i] - b[i]).powi(2)).sum::<f64>().sqrt()
}

fn run(params: SimParams) -> Tracking {
    let robot = Robot::load(&root().join("missions/robots/paper_snake15.yaml")).unwrap();
    let world = World::load(&root().join("missions/worlds/open_floor.yaml")).unwrap();
    // The open floor's start posture with its base wave scaled to a gentle one (see
    // `BASE_WAVE_SCALE`); the head part as it is.
    let mut start = world.start.clone().unwrap();
    let mut joints0 = start.joints_rad.clone().unwrap();
    for q in joints0.iter_mut().skip(2 * robot.n_h + 2) {
        *q *= BASE_WAVE_SCALE;
    }
    start.joints_rad = Some(joints0.clone());
    let g = Geometry::of(&robot);
    let mut sim = SimBackend::new(&robot, Some(world), Some(start.clone()), params).unwrap();
    let (_, s1) = robot.mode_set("s1").unwrap();
    assert_eq!(s1[0].to_string(), "LLGGGLGGLLGGLLG");
    let head0 = start_head_pose(&g, &start);
    let truth0 = sim.sim_truth().unwrap();
    assert!(dist3(&truth0.head_pose, &head0) < 1e-9, "start pose agrees");

    let mut out = Tracking {
        max_err_m: 0.0,
        final_err_m: 0.0,
        max_yaw_err_rad: 0.0,
        max_drift_m: 0.0,
        final_drift_m: 0.0,
        final_yaw_drift_rad: 0.0,
        moved_m: 0.0,
        limit_trips: 0,
    };
    track(&mut sim, &robot, &start, &mut |b, tick, estimator, t| {
        out.limit_trips += usize::from(tick.step.limited);
        // After the step: compare at t + t_s.
        let truth = b.sim_truth().unwrap();
        let want = target(&head0, t);
        let err = dist3(&truth.head_pose, &want.w);
        let yaw_err = serpens::math::wrap_angle(truth.head_pose[5] - want.w[5]).abs();
        let drift = dist3(&truth.head_pose, &estimator.head_pose);
        out.max_err_m = out.max_err_m.max(err);
        out.max_yaw_err_rad = out.max_yaw_err_rad.max(yaw_err);
        out.max_drift_m = out.max_drift_m.max(drift);
        out.final_err_m = err;
        out.final_drift_m = drift;
        out.final_yaw_drift_rad =
            serpens::math::wrap_angle(truth.head_pose[5] - estimator.head_pose[5]).abs();
        out.moved_m = dist3(&truth.head_pose, &head0);
    });
    out
}

/// The head pose of the start posture (its joints given), by the robot's kinematics.
fn start_head_pose(g: &Geometry, start: &Posture) -> [f64; 6] {
    let joints = start
        .joints_rad
        .as_deref()
        .expect("the start gives its joints");
    head_pose_for_base(
        g,
        start.base_x_m,
        start.base_y_m,
        start.base_yaw_rad,
        joints,
    )
}

/// The tracking loop on `b` from `start`: s1's first mode, `k_p` 0.5, the head along
/// [`target`] for the move and the hold; each cycle reads the joints, steps the controller,
/// integrates the goals (clamped to the joint limits) and the estimate, commands and advances.
/// `after(b, tick, estimator, t)` runs after each cycle's advance, `t` the time it reached.
pub(super) fn track(
    b: &mut dyn Backend,
    robot: &Robot,
    start: &Posture,
    after: &mut dyn FnMut(&mut dyn Backend, &Tick, &Estimator, f64),
) {
    let g = Geometry::of(robot);
    let joints0 = start.joints_rad.clone().unwrap();
    b.enable().unwrap();
    let (_, s1) = robot.mode_set("s1").unwrap();
    let mode: Mode = s1[0].clone();
    let control = ControlParams {
        k_p: vec![0.5],
        parallel: false,
        ..Default::default()
    };
    let t_s = control.t_s;
    let head0 = start_head_pose(&g, start);
    let mut estimator = Estimator::new(&g, head0, EstimateSource::Commanded);
    let mut controller = Controller::new(&g, control.clone());
    let mut goals = joints0.clone();
    let model_joints = g.model_joints();
    let cycles = ((T_MOVE_S + T_HOLD_S) / t_s).round() as usize;
    for c in 0..cycles {
        let t = c as f64 * t_s;
        let reading = b.read_joints().unwrap();
        let state = ModelState {
            head_pose: estimator.head_pose,
            psi: g.model_part(&reading.positions_rad),
        };
        let Some(TickOutcome::Step(tick)) = controller.tick(
            std::slice::from_ref(&mode),
            &state,
            ModelPhase::HeadPose,
            &[target(&head0, t)],
            SelectionWait::Block,
        ) else {
            panic!("one candidate: the tick steps");
        };
        for (j, k) in model_joints.iter().enumerate() {
            let lim = robot.joint_limit_rad(*k);
            goals[k - 1] = (goals[k - 1] + tick.step.u[j] * t_s).clamp(-lim, lim);
        }
        estimator.advance_with_rate(&tick.step.w_rate[..6], t_s);
        b.command(Command {
            goals_rad: &goals,
            mode: &mode,
        })
        .unwrap();
        b.advance(t_s).unwrap();
        after(b, &tick, &estimator, t + t_s);
    }
}

fn report(name: &str, r: &Tracking) {
    eprintln!(
        "{name:<22} head error max {:6.2} mm final {:6.2} mm, yaw error max {:6.2} mrad | \
         estimate drift max {:6.2} mm final {:6.2} mm, yaw {:6.2} mrad | moved {:5.1} mm",
        1e3 * r.max_err_m,
        1e3 * r.final_err_m,
        1e3 * r.max_yaw_err_rad,
        1e3 * r.max_drift_m,
        1e3 * r.final_drift_m,
        1e3 * r.final_yaw_drift_rad,
        1e3 * r.moved_m,
    );
}

#[test]
fn true_head_tracks_a_min_jerk_move_on_a_fixed_mode() {
    let ideal = run(SimParams::default());
    report("default plant", &ideal);
    // Position: 4 × Σ_{k=1..6} k·l·Δ/2; yaw: 4 × 3 yaw joints of the head part × Δ/2.
    let l = 0.0985;
    let tol_m = 4.0 * 21.0 * l * QUANTUM_RAD / 2.0;
    let tol_yaw = 4.0 * 3.0 * QUANTUM_RAD / 2.0;
    assert_eq!(ideal.limit_trips, 0, "the input constraint never trips");
    assert!(
        (ideal.moved_m - MOVE_M).abs() < tol_m,
        "the head moved {:.4} m",
        ideal.moved_m
    );
    assert!(
        ideal.max_err_m < tol_m,
        "true head strays {:.4} m from the target (tolerance {tol_m:.4} m)",
        ideal.max_err_m
    );
    assert!(
        ideal.max_yaw_err_rad < tol_yaw,
        "true yaw strays {:.4} rad (tolerance {tol_yaw:.4} rad)",
        ideal.max_yaw_err_rad
    );
    // The estimate is the model's integral: within the same bound of the truth.
    assert!(ideal.max_drift_m < tol_m, "{ideal:?}");
}

#[test]
fn slip_and_servo_lag_make_the_head_stray_measurably_more() {
    let ideal = run(SimParams::default());
    let slip = run(SimParams {
        slip_ratio: 0.05,
        ..SimParams::default()
    });
    let lag = run(SimParams {
        servo_lag_s: 0.1,
        ..SimParams::default()
    });
    report("default plant", &ideal);
    report("slip_ratio 0.05", &slip);
    report("servo_lag_s 0.1", &lag);
    // "Measurably": by at least a reading quantum's worth of head motion (≈ 1.6 mm / 21).
    let margin = 0.0985 * QUANTUM_RAD;
    assert!(
        slip.max_err_m > ideal.max_err_m + margin,
        "slip {:.5} m vs ideal {:.5} m",
        slip.max_err_m,
        ideal.max_err_m
    );
    assert!(
        lag.max_err_m > ideal.max_err_m + margin,
        "lag {:.5} m vs ideal {:.5} m",
        lag.max_err_m,
        ideal.max_err_m
    );
    assert!(
        lag.max_yaw_err_rad > ideal.max_yaw_err_rad,
        "lag yaw {:.5} rad vs ideal {:.5} rad",
        lag.max_yaw_err_rad,
        ideal.max_yaw_err_rad
    );
    // The estimator cannot see slip: its drift grows too.
    assert!(
        slip.final_drift_m > ideal.final_drift_m,
        "slip drift {:.5} m vs ideal {:.5} m",
        slip.final_drift_m,
        ideal.final_drift_m
    );
}
