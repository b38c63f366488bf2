//! Mode selection (Eq. 18–21) on the paper robot at the conventions' check posture, the
//! workloads of `serpens bench` (`serpens::perf`): Table 3's 5-mode set `s1`, and every
//! admissible mode of phase 1 (2015) and of phase 2 (894), on all cores (rayon). Each figure of
//! `serpens bench` has its benchmark here: `select_5_phase1` (`select_5_ms`),
//! `select_all_phase1` / `select_all_phase2` (`select_all_phase{1,2}_ms`, the selector the
//! controller uses), their `_reference` twins (`select_all_phase{1,2}_reference_ms`, the
//! reference kernels) and `_jacobi` twins (`select_all_phase{1,2}_jacobi_ms`, the fast Jacobi
//! kernels without the Gram factorisation). Quick by design: 10 samples, 1 s of warm-up.
//!
//! `cargo bench --bench selection`

use std::path::Path;
use std::time::Duration;

use criterion::{criterion_group, criterion_main, Criterion};

use serpens::control::factor::Kernels;
use serpens::control::selection::{ModeSelector, SelectionRequest};
use serpens::control::ControlParams;
use serpens::kinematics::{Geometry, ModelPhase};
use serpens::perf::{all_modes_at_check_posture, five_modes_at_check_posture};
use serpens::robot::Robot;

fn selection(c: &mut Criterion) {
    let root = Path::new(env!("CARGO_MANIFEST_DIR"));
    let robot = Robot::load(&root.join("missions/robots/paper_snake15.yaml")).expect("robot");
    let g = Geometry::of(&robot);
    let params = ControlParams::default();
    let five = five_modes_at_check_posture(&robot);
    let all1 = all_modes_at_check_posture(&robot, ModelPhase::HeadPose);
    let all2 = all_modes_at_check_posture(&robot, ModelPhase::TwoPoint);
    let jacobi = || ModeSelector::with_kernels(&g, Kernels::Fast);
    let cases: [(&str, &SelectionRequest, ModeSelector); 7] = [
        ("select_5_phase1", &five, ModeSelector::new(&g)),
        ("select_all_phase1", &all1, ModeSelector::new(&g)),
        ("select_all_phase2", &all2, ModeSelector::new(&g)),
        (
            "select_all_phase1_reference",
            &all1,
            ModeSelector::reference(&g),
        ),
        (
            "select_all_phase2_reference",
            &all2,
            ModeSelector::reference(&g),
        ),
        ("select_all_phase1_jacobi", &all1, jacobi()),
        ("select_all_phase2_jacobi", &all2, jacobi()),
    ];
    let mut group = c.benchmark_group("selection");
    group
        .sample_size(10)
        .warm_up_time(Duration::from_secs(1))
        .measurement_time(Duration::from_secs(3));
    for (name, request, mut selector) in cases {
        group.bench_function(name, |bench| {
            bench.iter(|| request.select(&mut selector, &params))
        });
    }
    group.finish();
}

criterion_group!(benches, selection);
criterion_main!(benches);
