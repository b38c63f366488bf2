//! The physics backend's speed: one simulated second of the paper robot at rest in the door
//! world (`docs/physics.md`, "Speed"). Real time is 1 s per iteration; the target is 0.1 s.
//! The last case has impulse wheel axles with four Gauss–Seidel iterations per substep, on
//! the robot with 40 g hubs and 170 g links (the same 6.3 kg).
//!
//! `cargo bench --bench physics`

use std::path::Path;

use criterion::{criterion_group, criterion_main, Criterion};
use serpens::backend::physics::{PhysicsBackend, PhysicsParams, WheelAxles};
use serpens::backend::sim::World;
use serpens::backend::{Backend, Command};
use serpens::kinematics::Mode;
use serpens::robot::Robot;

fn one_second(c: &mut Criterion) {
    let root = Path::new(env!("CARGO_MANIFEST_DIR"));
    let robot = Robot::load(&root.join("missions/robots/paper_snake15.yaml")).unwrap();
    let world = World::load(&root.join("missions/worlds/paper_door.yaml")).unwrap();
    let mode: Mode = "LLGGGLGGLLGGLLG".parse().unwrap();
    let mut hubs = robot.clone();
    hubs.physics.link_mass_kg = 0.17;
    hubs.physics.wheel_mass_kg = 0.04;
    let mut group = c.benchmark_group("physics");
    group.sample_size(10);
    for (name, robot, params) in [
        ("door_world_1s_step_5ms", &robot, PhysicsParams::default()),
        (
            "door_world_1s_step_2.5ms",
            &robot,
            PhysicsParams {
                step_s: 0.0025,
                ..PhysicsParams::default()
            },
        ),
        (
            "door_world_1s_step_5ms_impulse_axles",
            &hubs,
            PhysicsParams {
                wheel_axles: WheelAxles::Impulse,
                pgs_iterations: 4,
                ..PhysicsParams::default()
            },
        ),
    ] {
        group.bench_function(name, |b| {
            b.iter_batched(
                || PhysicsBackend::new(robot, Some(world.clone()), None, params).unwrap(),
                |mut sim| {
                    let goals = vec![0.0; robot.joint_count()];
                    for _ in 0..10 {
                        sim.command(Command {
                            goals_rad: &goals,
                            mode: &mode,
                        })
                        .unwrap();
                        sim.advance(0.1).unwrap();
                    }
                    sim
                },
                criterion::BatchSize::LargeInput,
            )
        });
    }
    group.finish();
}

criterion_group!(benches, one_second);
criterion_main!(benches);
