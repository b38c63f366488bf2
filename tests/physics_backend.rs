//! The physics backend (`docs/physics.md`): the robot at rest carries its weight on its
//! wheels, the servos hold and run out of torque where they should, the door's spring and
//! stops, the hook's latch, determinism, and an unstable simulation reported as a fault.

use std::path::Path;

use serpens::backend::physics::{PhysicsBackend, PhysicsParams};
use serpens::backend::sim::World;
use serpens::backend::{Backend, Command};
use serpens::kinematics::Mode;
use serpens::robot::Robot;

fn robot() -> Robot {
    Robot::load(&Path::new(env!("CARGO_MANIFEST_DIR")).join("missions/robots/paper_snake15.yaml"))
        .unwrap()
}

fn hold(b: &mut PhysicsBackend, goals: &[f64], mode: &Mode, seconds: f64) {
    let cycles = (seconds / 0.1).round() as usize;
    for _ in 0..cycles {
        b.command(Command {
            goals_rad: goals,
            mode,
        })
        .unwrap();
        b.advance(0.1).unwrap();
    }
}

#[test]
fn probe() {
    let r = robot();
    let mut b = PhysicsBackend::new(&r, None, None, PhysicsParams::default()).unwrap();
    let mode: Mode = "G".repeat(15).parse().unwrap();
    let goals = vec![0.0; 29];
    let t0 = std::time::Instant::now();
    hold(&mut b, &goals, &mode, 1.0);
    eprintln!("1 s in {:?}", t0.elapsed());
    let t = b.sim_truth().unwrap();
    let f = t.forces.clone().unwrap();
    eprintln!("head {:?}", t.head_pose);
    eprintln!(
        "normal {:?} sum {}",
        f.wheel_normal_n,
        f.wheel_normal_n.iter().sum::<f64>()
    );
    eprintln!("torque {:?}", f.joint_torque_n_m);
    eprintln!("joints {:?}", t.joints_rad);
    eprintln!("heights {:?}", t.wheel_heights_m);
    eprintln!("grounded {:?} events {:?}", t.grounded, t.events);
}
