//! `serpens bench`: timings of the control core on the paper robot (median of repeated runs).
//!
//! Measured: (a) one control step with the mode fixed (model + input + evaluation), (b) one mode
//! selection over the 5-mode set of Table 3, (c) one selection over every admissible mode of
//! phase 1 and of phase 2. Run it in release mode; debug timings mean little.

use std::path::Path;
use std::time::Instant;

use serde::Serialize;

use crate::backend::sim::{SimBackend, SimParams, World};
use crate::backend::{Backend, BackendError, Command};
use crate::control::joint_input::{controlled_variable, JointInput, ModelState, Target};
use crate::control::selection::ModeSelector;
use crate::control::ControlParams;
use crate::kinematics::mode::enumerate;
use crate::kinematics::Mode;
use crate::kinematics::{head_pose_for_base, Geometry, ModelPhase};
use crate::mission::launch::{run_in_sim, LaunchError, SimRun};
use crate::robot::Robot;

/// The figures `serpens bench --json` prints (keys are a contract).
#[derive(Debug, Clone, Serialize)]
pub struct BenchReport {
    pub control_step_us: f64,
    pub select_5_ms: f64,
    pub select_all_phase1_ms: f64,
    pub select_all_phase2_ms: f64,
    pub modes_phase1: usize,
    pub modes_phase2: usize,
    pub threads: usize,
    pub parallel: bool,
    pub repeats: usize,
    /// Simulated time over wall time for one simulated second of the robot in the world (see
    /// [`sim_realtime_factor`]); `None` when no world was given.
    pub sim_realtime_factor: Option<f64>,
    /// Mission time over wall time of one whole simulated run of the door mission (see
    /// [`door_run_realtime_factor`]); `None` when no mission was given.
    pub door_run_realtime_factor: Option<f64>,
}

fn median(mut v: Vec<f64>) -> f64 {
    v.sort_by(f64::total_cmp);
    v[v.len() / 2]
}

fn time_median(repeats: usize, mut f: impl FnMut()) -> f64 {
    f(); // warm-up
    median(
        (0..repeats)
            .map(|_| {
                let t = Instant::now();
                f();
                t.elapsed().as_secs_f64()
            })
            .collect(),
    )
}

/// The check-value posture of the conventions: a typical raised-head posture.
pub fn bench_posture(g: &Geometry) -> ModelState {
    let mut psi: Vec<f64> = vec![0.2, -0.5, 0.1, -0.3, -0.2, 0.6];
    psi.extend((0..g.model_dof() - 6).map(|j| 0.7 * (0.8 * j as f64).sin()));
    let mut full = vec![0.0; g.joint_count()];
    g.expand_model(&psi, &mut full);
    ModelState {
        head_pose: head_pose_for_base(g, 0.0, 0.0, 0.0, &full),
        psi,
    }
}

/// Runs the benchmark. `repeats` timings per figure (the selections over all modes use fewer).
pub fn run(robot: &Robot, params: &ControlParams, repeats: usize) -> BenchReport {
    let g = Geometry::of(robot);
    let state = bench_posture(&g);
    let (phase1_set, phase2_set) = (
        robot
            .mode_set("s1")
            .map(|(_, m)| m.to_vec())
            .unwrap_or_else(|| {
                enumerate(g.n, g.n_h, robot.n_c, ModelPhase::HeadPose)
                    .into_iter()
                    .take(5)
                    .collect()
            }),
        robot
            .mode_set("s2")
            .map(|(_, m)| m.to_vec())
            .unwrap_or_default(),
    );
    let mut ji = JointInput::new(&g);
    ji.build(&state, &phase1_set[0], ModelPhase::HeadPose);
    let w = controlled_variable(ji.chain(), ModelPhase::HeadPose);
    let target = Target {
        w,
        w_rate: vec![0.02, 0.0, 0.01, 0.0, 0.0, 0.05],
    };
    let control_step = time_median(repeats.max(1) * 10, || {
        std::hint::black_box(ji.step(
            &state,
            &phase1_set[0],
            ModelPhase::HeadPose,
            &target,
            params,
        ));
    });
    let targets = [target.clone()];
    let mut selector = ModeSelector::new(&g);
    let select_5 = time_median(repeats.max(1), || {
        std::hint::black_box(selector.select(
            &phase1_set,
            &state,
            ModelPhase::HeadPose,
            &targets,
            params,
        ));
    });
    let all1 = enumerate(g.n, g.n_h, robot.n_c, ModelPhase::HeadPose);
    let all2 = enumerate(g.n, g.n_h, robot.n_c, ModelPhase::TwoPoint);
    let few = (repeats / 4).max(1);
    let select_all1 = time_median(few, || {
        std::hint::black_box(selector.select(
            &all1,
            &state,
            ModelPhase::HeadPose,
            &targets,
            params,
        ));
    });
    ji.build(&state, &all2[0], ModelPhase::TwoPoint);
    let w2 = controlled_variable(ji.chain(), ModelPhase::TwoPoint);
    let target2 = Target::hold(&w2);
    let targets2 = [target2];
    let select_all2 = time_median(few, || {
        std::hint::black_box(selector.select(
            &all2,
            &state,
            ModelPhase::TwoPoint,
            &targets2,
            params,
        ));
    });
    let _ = phase2_set;
    BenchReport {
        control_step_us: control_step * 1e6,
        select_5_ms: select_5 * 1e3,
        select_all_phase1_ms: select_all1 * 1e3,
        select_all_phase2_ms: select_all2 * 1e3,
        modes_phase1: all1.len(),
        modes_phase2: all2.len(),
        threads: if params.parallel {
            rayon::current_num_threads()
        } else {
            1
        },
        parallel: params.parallel,
        repeats,
        sim_realtime_factor: None,
        door_run_realtime_factor: None,
    }
}

/// The real-time factor of the simulator (`benches/simulator.rs` times the same loop): one
/// simulated second of `robot` in `world`, a serpenoid wave of the yaw joints commanded every
/// 0.1 s (10 cycles of read, command, advance), internal step as [`SimParams::default`];
/// 1 s over the median wall time of `repeats` runs.
pub fn sim_realtime_factor(robot: &Robot, world: &World, repeats: usize) -> Result<f64, String> {
    let start = SimBackend::new(robot, Some(world.clone()), None, SimParams::default())
        .map_err(|e| e.to_string())?;
    let mode = robot
        .mode_set("s1")
        .and_then(|(_, m)| m.first().cloned())
        .unwrap_or_else(|| Mode::all_grounded(robot.n));
    let mut failure = None;
    let seconds = time_median(repeats.max(1), || {
        let mut sim = start.clone();
        if let Err(e) = simulated_second(&mut sim, robot, &mode) {
            failure = Some(e.to_string());
            return;
        }
        std::hint::black_box(&sim);
    });
    match failure {
        Some(e) => Err(e),
        None => Ok(1.0 / seconds),
    }
}

/// One simulated second on `backend`: a serpenoid wave of `robot`'s yaw joints (pitch joints
/// 0) commanded in `mode` every 0.1 s, 10 cycles of read, command, advance. The workload of
/// [`sim_realtime_factor`] and of `benches/simulator.rs`.
pub fn simulated_second(
    backend: &mut dyn Backend,
    robot: &Robot,
    mode: &Mode,
) -> Result<(), BackendError> {
    let l = robot.link_length_m;
    let omega = 2.0 * std::f64::consts::TAU / 2.955;
    for cycle in 1..=10 {
        let s_h = 0.01 * f64::from(cycle);
        let goals: Vec<f64> = (1..=robot.joint_count())
            .map(|i| {
                if i % 2 == 1 {
                    (omega * l).sin() * (omega * (s_h - i as f64 * l)).sin()
                } else {
                    0.0
                }
            })
            .collect();
        backend.read_joints()?;
        backend.command(Command {
            goals_rad: &goals,
            mode,
        })?;
        backend.advance(0.1)?;
    }
    Ok(())
}

/// The real-time factor of a whole simulated mission run (no telemetry files): its mission
/// time over the wall time of the run, and the run's outcome.
pub fn door_run_realtime_factor(mission: &Path) -> Result<(f64, String), LaunchError> {
    let t = Instant::now();
    let (_, summary) = run_in_sim(mission, &SimRun::default(), &mut |_| {})?;
    let wall_s = t.elapsed().as_secs_f64();
    Ok((summary.duration_s / wall_s, summary.outcome))
}

#[cfg(test)]
mod tests {
    use super::*;

    fn root() -> &'static Path {
        Path::new(env!("CARGO_MANIFEST_DIR"))
    }

    #[test]
    fn the_json_report_keeps_its_keys_and_adds_the_simulator_figures() {
        let r = BenchReport {
            control_step_us: 1.0,
            select_5_ms: 1.0,
            select_all_phase1_ms: 1.0,
            select_all_phase2_ms: 1.0,
            modes_phase1: 1,
            modes_phase2: 1,
            threads: 1,
            parallel: false,
            repeats: 1,
            sim_realtime_factor: Some(1.0),
            door_run_realtime_factor: None,
        };
        let v = serde_json::to_value(&r).unwrap();
        let keys: Vec<&str> = v.as_object().unwrap().keys().map(String::as_str).collect();
        for k in [
            "control_step_us",
            "select_5_ms",
            "select_all_phase1_ms",
            "select_all_phase2_ms",
            "modes_phase1",
            "modes_phase2",
            "threads",
            "sim_realtime_factor",
            "door_run_realtime_factor",
        ] {
            assert!(keys.contains(&k), "{k} missing from {keys:?}");
        }
        assert!(v["door_run_realtime_factor"].is_null());
    }

    #[test]
    fn the_simulator_and_whole_run_factors_are_measured() {
        let robot = Robot::load(&root().join("missions/robots/paper_snake15.yaml")).unwrap();
        let world = World::load(&root().join("missions/worlds/paper_door.yaml")).unwrap();
        let f = sim_realtime_factor(&robot, &world, 1).unwrap();
        assert!(f.is_finite() && f > 0.0, "{f}");
        let (f, outcome) =
            door_run_realtime_factor(&root().join("missions/tail_transport.yaml")).unwrap();
        assert!(f.is_finite() && f > 0.0, "{f}");
        assert_eq!(outcome, "passed");
    }
}
