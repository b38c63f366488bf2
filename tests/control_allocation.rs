//! Properties of the prediction loop of mode selection: it does not allocate, sequentially or on
//! the rayon workers of the parallel path; both η methods predict alike; and the warm-started
//! SVDs need the sweeps the docs quote.
//!
//! A counting global allocator wraps the system allocator for this test binary only; it is the
//! one place in the project that needs `unsafe` (the `GlobalAlloc` trait is unsafe to
//! implement), and it only forwards to `System`. It counts every allocation, and separately
//! those made on rayon worker threads, where the parallel path runs its predictions.

use std::alloc::{GlobalAlloc, Layout, System};
use std::sync::atomic::{AtomicUsize, Ordering};
use std::sync::{Mutex, MutexGuard, PoisonError};

use serpens::control::joint_input::{controlled_variable, JointInput, Target};
use serpens::control::selection::{ModeSelector, Predictor};
use serpens::control::{ControlParams, EtaMethod};
use serpens::kinematics::mode::enumerate;
use serpens::kinematics::{Geometry, ModelPhase};
use serpens::perf::bench_posture;
use serpens::robot::Robot;

struct Counting;

static ALLOCATIONS: AtomicUsize = AtomicUsize::new(0);
/// Allocations on rayon worker threads (of any pool).
static WORKER_ALLOCATIONS: AtomicUsize = AtomicUsize::new(0);

fn count() {
    ALLOCATIONS.fetch_add(1, Ordering::Relaxed);
    // A read of a const-initialised thread-local: it does not allocate itself.
    if rayon::current_thread_index().is_some() {
        WORKER_ALLOCATIONS.fetch_add(1, Ordering::Relaxed);
    }
}

// SAFETY: every call forwards to the system allocator with the caller's arguments unchanged.
unsafe impl GlobalAlloc for Counting {
    unsafe fn alloc(&self, layout: Layout) -> *mut u8 {
        count();
        unsafe { System.alloc(layout) }
    }
    unsafe fn dealloc(&self, ptr: *mut u8, layout: Layout) {
        unsafe { System.dealloc(ptr, layout) }
    }
    unsafe fn realloc(&self, ptr: *mut u8, layout: Layout, new_size: usize) -> *mut u8 {
        count();
        unsafe { System.realloc(ptr, layout, new_size) }
    }
}

#[global_allocator]
static GLOBAL: Counting = Counting;

/// The counters are global: the tests of this binary run one at a time so that one test's
/// allocations do not land in another's window.
static SERIAL: Mutex<()> = Mutex::new(());

fn serial() -> MutexGuard<'static, ()> {
    SERIAL.lock().unwrap_or_else(PoisonError::into_inner)
}

#[test]
fn predicting_candidates_does_not_allocate_once_warm() {
    let _serial = serial();
    let robot = Robot::load(std::path::Path::new("missions/robots/paper_snake15.yaml"))
        .expect("paper robot");
    let g = Geometry::of(&robot);
    let start = bench_posture(&g);
    for (phase, w_len) in [(ModelPhase::HeadPose, 6), (ModelPhase::TwoPoint, 9)] {
        let modes = enumerate(g.n, g.n_h, robot.n_c, phase);
        let mut ji = JointInput::new(&g);
        ji.build(&start, &modes[0], phase);
        let w = controlled_variable(ji.chain(), phase);
        assert_eq!(w.len(), w_len);
        let mut rate = vec![0.0; w_len];
        rate[0] = 0.02;
        rate[5] = 0.05;
        let targets = [Target { w, w_rate: rate }];
        let params = ControlParams {
            parallel: false,
            ..Default::default()
        };
        let mut predictor = Predictor::new(&g);
        // Warm-up: the buffers grow to every matrix shape of the phase (n_σ varies by mode).
        for m in &modes {
            predictor.predict(&start, m, phase, &targets, &params);
        }
        let before = ALLOCATIONS.load(Ordering::Relaxed);
        let mut steps = 0;
        for m in modes.iter().take(200) {
            let p = predictor.predict(&start, m, phase, &targets, &params);
            steps += p.admissible_steps;
        }
        let allocated = ALLOCATIONS.load(Ordering::Relaxed) - before;
        assert_eq!(
            allocated, 0,
            "{phase:?}: {allocated} allocations in 200 predictions"
        );
        // The predictions did real work: over half of the 200 × 10 closed-loop steps were taken
        // (the rest were cut by the input limit, Eq. 22).
        assert!(steps > 1000, "{phase:?}: only {steps} prediction steps");
    }
}

#[test]
fn parallel_selection_does_not_allocate_on_the_workers_once_reserved() {
    let _serial = serial();
    let robot = Robot::load(std::path::Path::new("missions/robots/paper_snake15.yaml"))
        .expect("paper robot");
    let g = Geometry::of(&robot);
    let start = bench_posture(&g);
    let parallel = ControlParams {
        parallel: true,
        ..Default::default()
    };
    let sequential = ControlParams {
        parallel: false,
        ..Default::default()
    };
    for (phase, w_len) in [(ModelPhase::HeadPose, 6), (ModelPhase::TwoPoint, 9)] {
        let modes: Vec<_> = enumerate(g.n, g.n_h, robot.n_c, phase)
            .into_iter()
            .step_by(7)
            .collect();
        let mut ji = JointInput::new(&g);
        ji.build(&start, &modes[0], phase);
        let w = controlled_variable(ji.chain(), phase);
        assert_eq!(w.len(), w_len);
        let mut rate = vec![0.0; w_len];
        rate[0] = 0.02;
        rate[5] = 0.05;
        let targets = [Target { w, w_rate: rate }];
        // A fresh selector's workers grow their buffers during the selection: the counter sees
        // the workers' predictions.
        let mut fresh = ModeSelector::new(&g);
        let before = WORKER_ALLOCATIONS.load(Ordering::Relaxed);
        let reference = fresh.select(&modes, &start, phase, &targets, &parallel);
        let grown = WORKER_ALLOCATIONS.load(Ordering::Relaxed) - before;
        assert!(grown > 0, "{phase:?}: no allocation seen on the workers");

        let mut selector = ModeSelector::new(&g);
        selector.reserve(&modes, &start, phase, &parallel);
        let mut steps = 0;
        for _ in 0..3 {
            let before = WORKER_ALLOCATIONS.load(Ordering::Relaxed);
            let s = selector.select(&modes, &start, phase, &targets, &parallel);
            let allocated = WORKER_ALLOCATIONS.load(Ordering::Relaxed) - before;
            assert_eq!(
                allocated,
                0,
                "{phase:?}: {allocated} allocations on the workers in {} predictions",
                modes.len()
            );
            assert_eq!(s, reference, "{phase:?}: the result depends on the worker");
            steps += s.as_ref().map_or(0, |s| {
                s.scores.iter().map(|c| c.admissible_steps).sum::<usize>()
            });
        }
        assert!(
            steps > 3 * modes.len() * 5,
            "{phase:?}: only {steps} prediction steps"
        );
        // And the same result as the sequential path.
        let s = selector.select(&modes, &start, phase, &targets, &sequential);
        assert_eq!(s, reference, "{phase:?}: parallel and sequential differ");
    }
}

#[test]
fn predictions_with_analytic_and_finite_difference_eta_agree() {
    let _serial = serial();
    // The two η methods give the same prediction to well within the selection's resolution.
    let robot = Robot::load(std::path::Path::new("missions/robots/paper_snake15.yaml"))
        .expect("paper robot");
    let g = Geometry::of(&robot);
    let start = bench_posture(&g);
    let modes = enumerate(g.n, g.n_h, robot.n_c, ModelPhase::HeadPose);
    let targets = [Target::hold(&start.head_pose)];
    let mut predictor = Predictor::new(&g);
    for m in modes.iter().step_by(97) {
        let analytic = ControlParams {
            eta_method: EtaMethod::Analytic,
            ..Default::default()
        };
        let fd = ControlParams {
            eta_method: EtaMethod::FiniteDifference,
            ..Default::default()
        };
        let a = predictor.predict(&start, m, ModelPhase::HeadPose, &targets, &analytic);
        let b = predictor.predict(&start, m, ModelPhase::HeadPose, &targets, &fd);
        assert_eq!(a.excluded, b.excluded, "{m}");
        assert!(
            (a.j - b.j).abs() <= 1e-6 * (1.0 + a.j.abs()),
            "{m}: J {} (analytic) vs {} (finite differences)",
            a.j,
            b.j
        );
    }
}

#[test]
fn warm_started_svds_of_a_prediction_need_about_half_the_sweeps() {
    let _serial = serial();
    // The sweep counts docs/performance.md and docs/control.md quote: B_p factored cold at a
    // candidate's first step, then warm-started along its predicted closed loop.
    use serpens::control::factor::Factored;
    use serpens::control::joint_input::integrate;
    use serpens::kinematics::{Chain, ModelRows};
    let robot = Robot::load(std::path::Path::new("missions/robots/paper_snake15.yaml"))
        .expect("paper robot");
    let g = Geometry::of(&robot);
    let params = ControlParams::default();
    for phase in [ModelPhase::HeadPose, ModelPhase::TwoPoint] {
        let (mut cold, mut warm) = (Vec::new(), Vec::new());
        for m in enumerate(g.n, g.n_h, robot.n_c, phase).iter().step_by(31) {
            let mut state = bench_posture(&g);
            let mut ji = JointInput::new(&g);
            ji.build(&state, m, phase);
            let hold = Target::hold(&controlled_variable(ji.chain(), phase));
            let mut f = Factored::new();
            for s in 0..10 {
                let chain = Chain::from_model(&g, &state.head_pose, &state.psi);
                let (_, b) = ModelRows::of(&chain).matrices(m, phase);
                if s == 0 {
                    f.factor(&b);
                    cold.push(f.sweeps);
                } else {
                    f.refactor(&b);
                    warm.push(f.sweeps);
                }
                let out = ji.step(&state, m, phase, &hold, &params);
                if out.limited {
                    break;
                }
                integrate(&mut state, &out, params.t_s);
            }
        }
        let mean = |v: &[usize]| v.iter().sum::<usize>() as f64 / v.len() as f64;
        let (c, w) = (mean(&cold), mean(&warm));
        assert!(
            cold.iter().all(|&s| (7..=11).contains(&s)),
            "{phase:?} cold {cold:?}"
        );
        assert!(warm.iter().all(|&s| s <= 6), "{phase:?} warm {warm:?}");
        assert!(
            w <= 0.6 * c,
            "{phase:?}: {w:.1} sweeps warm against {c:.1} cold"
        );
    }
}
