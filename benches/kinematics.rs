//! Building the model of the paper robot: `A_σ, B_σ` (phase 1) and `A~_σ, B~_σ` (phase 2), one
//! SVD of each (ours and nalgebra's) and one control step with the mode fixed. Mode selection has
//! its own benchmark, `benches/selection.rs`.

use criterion::{criterion_group, criterion_main, Criterion};

use serpens::control::factor::Factored;
use serpens::control::joint_input::{controlled_variable, JointInput, Target};
use serpens::control::ControlParams;
use serpens::kinematics::{Chain, Geometry, Mode, ModelPhase, ModelRows};
use serpens::perf::bench_posture;
use serpens::robot::Robot;

fn model(c: &mut Criterion) {
    let robot = Robot::load(std::path::Path::new("missions/robots/paper_snake15.yaml"))
        .expect("paper robot");
    let g = Geometry::of(&robot);
    let state = bench_posture(&g);
    let mut psi = vec![0.0; g.joint_count()];
    g.expand_model(&state.psi, &mut psi);
    let mut chain = Chain::new(&g, &state.head_pose, &psi);
    let mut rows = ModelRows::new(&g);
    let m1: Mode = "LLGGGLGGLLGGLLG".parse().expect("mode");
    let m2: Mode = "LLGLLGGLGLGLGLL".parse().expect("mode");
    let (mut a, mut b) = rows.matrices(&m1, ModelPhase::HeadPose);
    c.bench_function("phase1_matrices", |bench| {
        bench.iter(|| {
            chain.update(&state.head_pose, &psi);
            rows.compute(&chain);
            rows.phase_matrices(&m1, ModelPhase::HeadPose, &mut a, &mut b);
        })
    });
    c.bench_function("phase2_matrices", |bench| {
        bench.iter(|| {
            chain.update(&state.head_pose, &psi);
            rows.compute(&chain);
            rows.phase_matrices(&m2, ModelPhase::TwoPoint, &mut a, &mut b);
        })
    });
    // One SVD of B_σ (phase 1): nalgebra's Golub–Kahan against our one-sided Jacobi.
    rows.phase_matrices(&m1, ModelPhase::HeadPose, &mut a, &mut b);
    c.bench_function("svd_b_nalgebra", |bench| {
        bench.iter(|| b.clone().svd(true, true))
    });
    let mut factored = Factored::new();
    c.bench_function("svd_b_jacobi", |bench| bench.iter(|| factored.factor(&b)));
    c.bench_function("svd_a_nalgebra", |bench| {
        bench.iter(|| a.clone().svd(true, true))
    });
    c.bench_function("svd_a_jacobi", |bench| bench.iter(|| factored.factor(&a)));
    let params = ControlParams::default();
    let mut ji = JointInput::new(&g);
    ji.build(&state, &m1, ModelPhase::HeadPose);
    let target = Target {
        w: controlled_variable(ji.chain(), ModelPhase::HeadPose),
        w_rate: vec![0.02, 0.0, 0.01, 0.0, 0.0, 0.05],
    };
    c.bench_function("control_step_phase1", |bench| {
        bench.iter(|| ji.step(&state, &m1, ModelPhase::HeadPose, &target, &params))
    });
}

criterion_group!(benches, model);
criterion_main!(benches);
