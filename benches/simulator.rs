//! One simulated second of the paper robot (15 wheel pairs, 29 joints) in the door world with
//! moving joints: a serpenoid wave commanded every 0.1 s control cycle, internal step 10 ms.
//! The real-time factor is 1 s divided by the measured time (recorded in docs/performance.md).

use std::path::Path;

use criterion::{criterion_group, criterion_main, Criterion};
use serpens::backend::sim::{SimBackend, SimParams, World};
use serpens::kinematics::Mode;
use serpens::perf::simulated_second;
use serpens::robot::Robot;

fn one_simulated_second(c: &mut Criterion) {
    let root = Path::new(env!("CARGO_MANIFEST_DIR"));
    let robot = Robot::load(&root.join("missions/robots/paper_snake15.yaml")).expect("robot");
    let world = World::load(&root.join("missions/worlds/paper_door.yaml")).expect("world");
    let start = SimBackend::new(&robot, Some(world), None, SimParams::default()).expect("sim");
    let mode: Mode = "LLGGGLGGLLGGLLG".parse().expect("mode");
    c.bench_function("sim_one_second_paper_robot", |b| {
        b.iter(|| {
            let mut sim = start.clone();
            simulated_second(&mut sim, &robot, &mode).expect("simulated second");
            sim
        })
    });
}

criterion_group!(benches, one_simulated_second);
criterion_main!(benches);
