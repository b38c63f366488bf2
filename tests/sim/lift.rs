//! Wheel lifting: the lift mapping's sign against the forward kinematics, and the plant lifting
//! exactly the mode's lifted base wheels once the servos have settled.

use std::path::Path;

use serpens::backend::sim::{Posture, SimBackend, SimParams};
use serpens::backend::{Backend, Command};
use serpens::kinematics::Mode;
use serpens::robot::Robot;

fn robot() -> Robot {
    Robot::load(&Path::new(env!("CARGO_MANIFEST_DIR")).join("missions/robots/paper_snake15.yaml"))
        .expect("paper robot")
}

/// Every mode of Table 3 (`s1` and `s2`); four of the `s2` modes lift wheel n_h+2, which tilts
/// the first base link (see `backend::lift`). The lift mapping's sign against the forward
/// kinematics is tested in `backend::lift`.
const MODES: [&str; 10] = [
    "LLGGGLGGLLGGLLG",
    "LLGGGLGLGLGLGLG",
    "LLGGGLLGGLLGGLG",
    "LLGGLGGLLGGLLGG",
    "LLGGLGLGLGLGLGG",
    "LLGLLGGLGLGLGLL",
    "LLGGLGLGLLGLLGL",
    "LLGLLGGLGLGLLGL",
    "LLGLLGLLGGLGLGL",
    "LLGLLGLLGLGGLGL",
];

fn lifted_after_settling(joints: Vec<f64>, m: &str) -> (Vec<bool>, Vec<f64>) {
    let r = robot();
    let posture = Posture {
        base_x_m: 0.0,
        base_y_m: 0.0,
        base_yaw_rad: 0.2,
        joints_rad: Some(joints.clone()),
    };
    let mut sim = SimBackend::new(&r, None, Some(posture), SimParams::default()).unwrap();
    let mode: Mode = m.parse().unwrap();
    for _ in 0..5 {
        sim.command(Command {
            goals_rad: &joints,
            mode: &mode,
        })
        .unwrap();
        sim.advance(0.1).unwrap();
    }
    let t = sim.sim_truth().unwrap();
    (t.grounded, t.wheel_heights_m)
}

#[test]
fn commanding_a_mode_lifts_exactly_its_lifted_base_wheels() {
    let r = robot();
    let straight = vec![0.0; r.joint_count()];
    let curved: Vec<f64> = (1..=r.joint_count())
        .map(|k| {
            if k % 2 == 1 {
                0.25 * (0.6 * k as f64).sin()
            } else {
                0.0
            }
        })
        .collect();
    // The lift mapping solves axle-centre heights through the forward kinematics; the plant
    // rests each pair on its wheels' contact points (the axle ends), and on a bent base the
    // axles roll a little, so a grounded pair's centre may sit a fraction of a millimetre high.
    for (name, joints, tol) in [("straight", straight, 1e-9), ("curved", curved, 1e-3)] {
        for m in MODES {
            let mode: Mode = m.parse().unwrap();
            let (grounded, heights) = lifted_after_settling(joints.clone(), m);
            for i in r.n_h + 1..=r.n {
                assert_eq!(
                    grounded[i - 1],
                    mode.is_grounded(i),
                    "{name} {m}: wheel {i}"
                );
                let lift = heights[i - 1] - r.wheel_radius_m;
                let expected = if mode.is_grounded(i) {
                    0.0
                } else {
                    r.lift_height_m
                };
                assert!(
                    (lift - expected).abs() < tol,
                    "{name} {m}: wheel {i} lifted {lift} m"
                );
            }
            // The lift mapping never touches the head part: its wheels stay down here (the
            // head is not raised).
            assert!(grounded[..r.n_h].iter().all(|g| *g), "{name} {m}");
        }
    }
}
