//! Locomotion on the simulator, all from the wheel constraints: joints still → no motion;
//! shape fitting (Eq. 9–11) along a line or an arc → no propulsion; a serpenoid wave → the robot
//! moves along the curve, head first when `s_h` increases and tail first when it decreases.
//!
//! The joint angles come from the controller's shape fitting (`serpens::control::shape`):
//! [`Profile::Serpenoid`] `κ_y(s) = −αω sin(ωs + β)` on a planar [`Curve`], Eq. (10) through
//! [`Curve::joint_angles`] with `s_h` moving at a speed, as the mission runtime does.

use std::path::Path;

use serpens::backend::sim::{Posture, SimBackend, SimParams};
use serpens::backend::{Backend, Command, SimTruth};
use serpens::control::{Curve, Profile};
use serpens::kinematics::Mode;
use serpens::robot::Robot;

fn robot() -> Robot {
    Robot::load(&Path::new(env!("CARGO_MANIFEST_DIR")).join("missions/robots/paper_snake15.yaml"))
        .expect("paper robot")
}

const ALPHA: f64 = 0.5;
/// Two wavelengths over the body (2n·l = 2.955 m).
const OMEGA: f64 = 2.0 * std::f64::consts::TAU / 2.955;

/// The serpenoid curve of these tests: yaw curvature `−αω sin(ωs)`, no pitch.
pub(super) fn serpenoid_curve() -> Curve {
    Curve::planar(Profile::Serpenoid {
        amplitude_rad: ALPHA,
        spatial_frequency_rad_m: OMEGA,
        phase_rad: 0.0,
        bias_per_m: 0.0,
    })
}

/// Joint angles of the serpenoid with the head at `s_h` (Eq. 10).
fn serpenoid(robot: &Robot, s_h: f64) -> Vec<f64> {
    let mut psi = vec![0.0; robot.joint_count()];
    serpenoid_curve().joint_angles(s_h, robot.link_length_m, psi.len(), &mut psi);
    psi
}

/// Runs shape fitting: `s_h` from 0 at `speed` for `seconds`, the goals of each cycle those of
/// the curve at the cycle's end.
fn run_serpenoid(sim: &mut SimBackend, robot: &Robot, speed_m_s: f64, seconds: f64) -> SimTruth {
    let mode = Mode::all_grounded(robot.n);
    let curve = serpenoid_curve();
    let mut goals = vec![0.0; robot.joint_count()];
    for k in 1..=(seconds / 0.1).round() as usize {
        let s_h_m = speed_m_s * 0.1 * k as f64;
        curve.joint_angles(s_h_m, robot.link_length_m, goals.len(), &mut goals);
        sim.read_joints().unwrap();
        sim.command(Command {
            goals_rad: &goals,
            mode: &mode,
        })
        .unwrap();
        sim.advance(0.1).unwrap();
    }
    sim.sim_truth().unwrap()
}

#[test]
fn the_shape_module_gives_the_closed_form_serpenoid() {
    // Eq. (10) for κ_y = −αω sin(ωs): ψ_i = 2α sin(ωl) sin(ω s_i), s_i = s_h − i·l (odd i).
    let r = robot();
    let l = r.link_length_m;
    for s_h in [0.0, 0.137, -0.4] {
        let psi = serpenoid(&r, s_h);
        for (k, q) in psi.iter().enumerate() {
            let i = k + 1;
            let want = if i % 2 == 1 {
                2.0 * ALPHA * (OMEGA * l).sin() * (OMEGA * (s_h - i as f64 * l)).sin()
            } else {
                0.0
            };
            assert!(
                (q - want).abs() < 1e-12,
                "joint {i} at s_h {s_h}: {q} vs {want}"
            );
        }
    }
}

/// Constant yaw curvature κ: Eq. (10) gives ψ_i = −2lκ for every yaw joint, whatever s_h.
fn arc(robot: &Robot, kappa: f64, _s_h: f64) -> Vec<f64> {
    (1..=robot.joint_count())
        .map(|i| {
            if i % 2 == 1 {
                -2.0 * robot.link_length_m * kappa
            } else {
                0.0
            }
        })
        .collect()
}

fn sim(robot: &Robot, joints: Vec<f64>, params: SimParams) -> SimBackend {
    let posture = Posture {
        base_x_m: 0.0,
        base_y_m: 0.0,
        base_yaw_rad: 0.0,
        joints_rad: Some(joints),
    };
    SimBackend::new(robot, None, Some(posture), params).expect("sim")
}

/// Runs the shape-fitting motion: `s_h` moves at `speed` for `seconds`, control step 0.1 s.
fn run_shape(
    sim: &mut SimBackend,
    robot: &Robot,
    shape: impl Fn(&Robot, f64) -> Vec<f64>,
    speed_m_s: f64,
    seconds: f64,
) -> SimTruth {
    let mode = Mode::all_grounded(robot.n);
    let cycles = (seconds / 0.1).round() as usize;
    for c in 1..=cycles {
        let goals = shape(robot, speed_m_s * 0.1 * c as f64);
        sim.read_joints().unwrap();
        sim.command(Command {
            goals_rad: &goals,
            mode: &mode,
        })
        .unwrap();
        sim.advance(0.1).unwrap();
    }
    sim.sim_truth().unwrap()
}

/// The curve's axis, a unit vector from the tail tip to the head tip (the serpenoid start spans
/// two whole wavelengths).
pub(super) fn curve_axis(t0: &SimTruth) -> [f64; 2] {
    let d = [
        t0.head_pose[0] - t0.tail_pose[0],
        t0.head_pose[1] - t0.tail_pose[1],
    ];
    let n = d[0].hypot(d[1]);
    [d[0] / n, d[1] / n]
}

pub(super) fn wheel_centroid(t: &SimTruth) -> [f64; 2] {
    // The head tip and tail tip average is a poor centroid for an undulating body; use the
    // head pose and tail pose average over a whole number of wavelengths instead.
    [
        0.5 * (t.head_pose[0] + t.tail_pose[0]),
        0.5 * (t.head_pose[1] + t.tail_pose[1]),
    ]
}

#[test]
fn joints_still_all_wheels_grounded_no_motion_exactly() {
    let r = robot();
    let mut s = sim(&r, serpenoid(&r, 0.0), SimParams::default());
    let before = s.sim_truth().unwrap();
    assert!(before.grounded.iter().all(|g| *g));
    let after = run_shape(&mut s, &r, |r, _| serpenoid(r, 0.0), 0.0, 2.0);
    assert_eq!(after.head_pose, before.head_pose);
    assert_eq!(after.tail_pose, before.tail_pose);
    assert_eq!(after.slip_m_s, 0.0);
}

#[test]
fn shape_fitting_along_a_line_or_an_arc_gives_no_propulsion() {
    let r = robot();
    for kappa in [0.0, 0.3] {
        let mut s = sim(&r, arc(&r, kappa, 0.0), SimParams::default());
        let before = s.sim_truth().unwrap();
        let after = run_shape(&mut s, &r, |r, s_h| arc(r, kappa, s_h), 0.1, 2.0);
        assert_eq!(after.joints_rad, before.joints_rad, "κ = {kappa}");
        assert_eq!(after.head_pose, before.head_pose, "κ = {kappa}");
    }
}

#[test]
fn serpenoid_propels_along_the_curve_head_first_and_tail_first() {
    let r = robot();
    let start = sim(&r, serpenoid(&r, 0.0), SimParams::default());
    let t0 = start.sim_truth().unwrap();
    let axis = curve_axis(&t0);
    let c0 = wheel_centroid(&t0);
    let ds = 0.3;
    let mut progress = Vec::new();
    for speed in [0.1, -0.1] {
        let mut s = start.clone();
        let t = run_serpenoid(&mut s, &r, speed, ds / 0.1);
        let c = wheel_centroid(&t);
        let along = (c[0] - c0[0]) * axis[0] + (c[1] - c0[1]) * axis[1];
        let across = -(c[0] - c0[0]) * axis[1] + (c[1] - c0[1]) * axis[0];
        assert!(t.grounded.iter().all(|g| *g), "wheels stay on the ground");
        assert!(t.wheel_heights_m.iter().all(|z| (z - 0.04).abs() < 1e-9));
        progress.push((along, across, t.max_slip_m_s));
    }
    eprintln!("serpenoid progress (along, across, slip): {progress:?}");
    let (fwd, fwd_across, _) = progress[0];
    let (back, _, _) = progress[1];
    // Head first when s_h increases, tail first when it decreases, by a good part of |Δs_h|.
    assert!(fwd > 0.5 * ds, "forward progress {fwd} m ({progress:?})");
    assert!(
        back < -0.5 * ds,
        "backward progress {back} m ({progress:?})"
    );
    assert!(
        fwd_across.abs() < 0.5 * fwd,
        "drift across the axis {fwd_across} m"
    );
}

#[test]
fn slip_reduces_the_propulsion_measurably() {
    let r = robot();
    let mut ideal = sim(&r, serpenoid(&r, 0.0), SimParams::default());
    let mut slipping = sim(
        &r,
        serpenoid(&r, 0.0),
        SimParams {
            slip_ratio: 0.05,
            ..SimParams::default()
        },
    );
    let c0 = wheel_centroid(&ideal.sim_truth().unwrap());
    let a = run_serpenoid(&mut ideal, &r, 0.1, 2.0);
    let b = run_serpenoid(&mut slipping, &r, 0.1, 2.0);
    let dist = |t: &SimTruth| {
        let c = wheel_centroid(t);
        (c[0] - c0[0]).hypot(c[1] - c0[1])
    };
    eprintln!(
        "ideal {} m (slip {} m/s), slipping {} m (slip {} m/s)",
        dist(&a),
        a.max_slip_m_s,
        dist(&b),
        b.max_slip_m_s
    );
    assert!(b.max_slip_m_s > a.max_slip_m_s);
    assert!(dist(&b) < 0.95 * dist(&a), "{} vs {}", dist(&b), dist(&a));
    assert!(dist(&b) > 0.0);
}
