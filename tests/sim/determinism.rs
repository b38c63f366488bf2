//! Determinism: two identical runs (noise, lag and slip on, same seed) give bit-identical truth;
//! another seed gives other readings.

use std::path::Path;

use serpens::backend::sim::{SimBackend, SimParams, World};
use serpens::backend::{Backend, Command};
use serpens::kinematics::Mode;
use serpens::robot::Robot;

/// Moves the yaw joints of a robot of `joints` joints in a travelling sine (pitch joints 0) in
/// one fixed mode for `cycles` cycles of 0.1 s on `backend`; the readings of every cycle.
pub(crate) fn wiggle(backend: &mut dyn Backend, joints: usize, cycles: usize) -> Vec<Vec<f64>> {
    let mode: Mode = "LLGGGLGGLLGGLLG".parse().unwrap();
    let mut readings = Vec::new();
    for c in 0..cycles {
        readings.push(backend.read_joints().unwrap().positions_rad);
        let goals: Vec<f64> = (1..=joints)
            .map(|k| {
                if k % 2 == 1 {
                    0.3 * (0.5 * k as f64 - 0.4 * c as f64).sin()
                } else {
                    0.0
                }
            })
            .collect();
        backend
            .command(Command {
                goals_rad: &goals,
                mode: &mode,
            })
            .unwrap();
        backend.advance(0.1).unwrap();
    }
    readings
}

fn run(seed: u64) -> (String, Vec<Vec<f64>>) {
    let root = Path::new(env!("CARGO_MANIFEST_DIR"));
    let r = Robot::load(&root.join("missions/robots/paper_snake15.yaml")).unwrap();
    let w = World::load(&root.join("missions/worlds/paper_door.yaml")).unwrap();
    let params = SimParams {
        reading_noise_rad: 0.002,
        servo_lag_s: 0.05,
        slip_ratio: 0.02,
        seed,
        ..SimParams::default()
    };
    let mut sim = SimBackend::new(&r, Some(w), None, params).unwrap();
    sim.set_door_angle(0.8);
    let readings = wiggle(&mut sim, r.joint_count(), 20);
    // `{:?}` prints every f64 exactly (shortest round-trip form), so equal strings mean
    // bit-identical values.
    (format!("{:?}", sim.sim_truth().unwrap()), readings)
}

#[test]
fn identical_runs_are_bit_identical() {
    let (a, ra) = run(7);
    let (b, rb) = run(7);
    assert_eq!(a, b);
    assert_eq!(ra, rb);
    let (_, rc) = run(8);
    assert_ne!(ra, rc, "the seed drives the reading noise");
}
