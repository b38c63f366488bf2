//! One simulated second of the paper robot (15 wheel pairs, 29 joints) in the door world with
//! moving joints: a serpenoid wave commanded every 0.1 s control cycle, internal step 10 ms.
//! The real-time factor is 1 s divided by the measured time (recorded in docs/performance.md).

use std::path::Path;

use criterion::{criterion_group, criterion_main, Criterion};
use serpens::backend::sim::{SimBackend, SimParams, World};
use serpens::backend::{Backend, Command};
use serpens::kinematics::Mode;
use serpens::robot::Robot;

fn one_simulated_second(c: &mut Criterion) {
    let root = Path::new(env!("CARGO_MANIFEST_DIR"));
    let robot = Robot::load(&root.join("missions/robots/paper_snake15.yaml")).expect("robot");
    let world = World::load(&root.join("missions/worlds/paper_door.yaml")).expect("world");
    let start = SimBackend::new(&robot, Some(world), None, SimParams::default()).expect("sim");
    let mode: Mode = "LLGGGLGGLLGGLLG".parse().expect("mode");
    let l = robot.link_length_m;
    let omega = 2.0 * std::f64::consts::TAU / 2.955;
    c.bench_function("sim_one_second_paper_robot", |b| {
        b.iter(|| {
            let mut sim = start.clone();
            for cycle in 1..=10 {
                let s_h = 0.01 * cycle as f64;
                let goals: Vec<f64> = (1..=robot.joint_count())
                    .map(|i| {
                        if i % 2 == 1 {
                            (omega * l).sin() * (omega * (s_h - i as f64 * l)).sin()
                        } else {
                            0.0
                        }
                    })
                    .collect();
                sim.read_joints().expect("read");
                sim.command(Command {
                    goals_rad: &goals,
                    mode: &mode,
                })
                .expect("command");
                sim.advance(0.1).expect("advance");
            }
            sim
        })
    });
}

criterion_group!(benches, one_simulated_second);
criterion_main!(benches);
