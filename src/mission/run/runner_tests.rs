//! The runner's steps one at a time, on an in-memory backend whose joints reach every goal at
//! once (the backend of the `Backend` trait's own example), so that what a step read, sent or
//! wrote is known exactly.

use std::path::{Path, PathBuf};

use super::Runner;
use crate::backend::{Backend, BackendError, Command, Fault, JointReading};
use crate::kinematics::Mode;
use crate::mission::compile::yaml::parse_yaml;
use crate::mission::run::outcome::EndReason;
use crate::mission::run::{Progress, RunSetup, StartPosture};
use crate::mission::spec::Mission;
use crate::robot::Robot;

/// Joints that are wherever they were last commanded; every command kept.
#[derive(Default)]
struct Memory {
    joints: Vec<f64>,
    commands: Vec<(Vec<f64>, Mode)>,
    faults: Vec<Fault>,
    advanced_s: f64,
    /// The lift tilt it reports having added (rad), if any.
    tilt_rad: Option<f64>,
}

impl Backend for Memory {
    fn name(&self) -> &str {
        "memory"
    }
    fn enable(&mut self) -> Result<(), BackendError> {
        Ok(())
    }
    fn read_joints(&mut self) -> Result<JointReading, BackendError> {
        Ok(JointReading {
            positions_rad: self.joints.clone(),
            velocities_rad_s: None,
        })
    }
    fn command(&mut self, c: Command<'_>) -> Result<(), BackendError> {
        self.joints.copy_from_slice(c.goals_rad);
        self.commands.push((c.goals_rad.to_vec(), c.mode.clone()));
        Ok(())
    }
    fn advance(&mut self, dt_s: f64) -> Result<(), BackendError> {
        self.advanced_s += dt_s;
        Ok(())
    }
    fn take_faults(&mut self) -> Vec<Fault> {
        std::mem::take(&mut self.faults)
    }
    fn lift_tilt_rad(&self) -> Option<f64> {
        self.tilt_rad
    }
    fn stop(&mut self) -> Result<(), BackendError> {
        Ok(())
    }
}

fn root() -> &'static Path {
    Path::new(env!("CARGO_MANIFEST_DIR"))
}

/// A mission of the given phases on the paper robot, compiled from YAML.
fn mission(name: &str, phases: &str) -> Mission {
    mission_with(name, "", phases)
}

const HOLD_1S: &str =
    "  - { name: wait, controller: hold, transitions: [{ timeout_s: 1.0, next: done }] }\n";

fn robot() -> Robot {
    Robot::load(&root().join("missions/robots/paper_snake15.yaml")).expect("robot")
}

/// A bent start posture (every joint 0.1 rad), so that reading it back is not trivially zero.
fn setup(robot: &Robot, telemetry_path: Option<PathBuf>) -> RunSetup {
    RunSetup {
        world_frames: Default::default(),
        world_info: Default::default(),
        start: StartPosture {
            base_x_m: 0.0,
            base_y_m: 0.0,
            base_yaw_rad: 0.0,
            joints_rad: Some(vec![0.1; robot.joint_count()]),
        },
        operator: None,
        telemetry_path,
        realtime: false,
        time_limit_s: 10.0,
        estimate_source: Default::default(),
        functions: Default::default(),
        observers: Default::default(),
    }
}

fn memory(robot: &Robot) -> Memory {
    Memory {
        joints: vec![0.1; robot.joint_count()],
        ..Memory::default()
    }
}

fn no_progress() -> impl FnMut(&Progress) {
    |_: &Progress| {}
}

#[test]
fn read_returns_the_measured_joints_and_a_fault_ends_the_run() {
    let (m, r) = (mission("runner_read", HOLD_1S), robot());
    let mut b = memory(&r);
    b.joints[3] = -0.25;
    let want = b.joints.clone();
    b.faults.push(Fault::Bus("cable".into()));
    let mut p = no_progress();
    let mut run = Runner::new(&m, &r, &mut b, setup(&r, None), &mut p).expect("runner");
    let psi = run.read_backend().expect("read").expect("joints");
    assert_eq!(psi, want);
    assert!(
        matches!(&run.end, Some(EndReason::Fault { message }) if message.contains("cable")),
        "end: {:?}",
        run.end
    );
}

#[test]
fn estimate_keeps_the_joints_and_the_tail_follows_them() {
    let (m, r) = (mission("runner_estimate", HOLD_1S), robot());
    let mut b = memory(&r);
    let mut p = no_progress();
    let mut run = Runner::new(&m, &r, &mut b, setup(&r, None), &mut p).expect("runner");
    let psi = run.read_backend().expect("read").expect("joints");
    let first = run.estimate(psi.clone());
    assert_eq!(first.psi, psi);
    assert_eq!(first.psi_model, run.g.model_part(&psi));
    // The same joints again: the estimate stays where it was.
    let again = run.estimate(psi.clone());
    assert_eq!(again.tail_est, first.tail_est);
    // Joint 1 (a yaw joint of the model) turned: the tail estimate moves.
    let mut bent = psi.clone();
    bent[0] += 0.2;
    let moved = run.estimate(bent);
    let shift: f64 = (0..3)
        .map(|k| (moved.tail_est[k] - first.tail_est[k]).abs())
        .sum();
    assert!(shift > 1e-3, "the tail estimate moved by {shift}");
}

#[test]
fn a_hold_phase_commands_its_entry_posture_all_wheels_grounded() {
    let (m, r) = (mission("runner_command", HOLD_1S), robot());
    let mut b = memory(&r);
    let mut p = no_progress();
    {
        let mut run = Runner::new(&m, &r, &mut b, setup(&r, None), &mut p).expect("runner");
        run.cycle().expect("cycle");
        assert!(!run.ended(), "end: {:?}", run.end);
    }
    assert_eq!(b.commands.len(), 1);
    let (goals, mode) = &b.commands[0];
    assert_eq!(goals, &vec![0.1; r.joint_count()]);
    assert_eq!(mode, &Mode::all_grounded(r.n));
    assert!((b.advanced_s - m.params.t_s).abs() < 1e-12);
}

#[test]
fn a_timeout_transition_ends_the_run_done_on_time() {
    let (m, r) = (mission("runner_transition", HOLD_1S), robot());
    let mut b = memory(&r);
    let mut entered = Vec::new();
    let mut p = |e: &Progress| {
        if let Progress::PhaseEntered { name, .. } = e {
            entered.push(name.clone());
        }
    };
    let mut run = Runner::new(&m, &r, &mut b, setup(&r, None), &mut p).expect("runner");
    let mut cycles = 0;
    while !run.ended() && cycles < 1000 {
        run.cycle().expect("cycle");
        cycles += 1;
    }
    assert_eq!(run.end, Some(EndReason::Done));
    let t_s = m.params.t_s;
    assert!(
        (run.t - 1.0).abs() <= t_s + 1e-9,
        "ended at {} s, the timeout is 1 s",
        run.t
    );
    drop(run);
    assert_eq!(entered, vec!["wait".to_string()]);
}

#[test]
fn record_writes_one_telemetry_line_per_cycle() {
    let dir = std::env::temp_dir().join(format!("serpens-runner-record-{}", std::process::id()));
    std::fs::create_dir_all(&dir).expect("temp dir");
    let path = dir.join("telemetry.jsonl");
    let (m, r) = (mission("runner_record", HOLD_1S), robot());
    let mut b = memory(&r);
    let mut p = no_progress();
    {
        let mut run =
            Runner::new(&m, &r, &mut b, setup(&r, Some(path.clone())), &mut p).expect("runner");
        for _ in 0..5 {
            run.cycle().expect("cycle");
        }
    }
    let t = crate::telemetry::Telemetry::read(&path).expect("telemetry reads back");
    assert_eq!(t.ticks.len(), 5);
    assert_eq!(t.header.mission, "runner_record");
    for (i, tick) in t.ticks.iter().enumerate() {
        assert_eq!(tick.phase, "wait", "tick {i}");
        assert_eq!(tick.joints_measured, vec![0.1; r.joint_count()], "tick {i}");
        assert_eq!(
            tick.joints_commanded,
            vec![0.1; r.joint_count()],
            "tick {i}"
        );
    }
    let _ = std::fs::remove_dir_all(&dir);
}

/// A mission with top-level `extra` lines (e.g. `params:`) before its phases.
fn mission_with(name: &str, extra: &str, phases: &str) -> Mission {
    let robot = root().join("missions/robots/paper_snake15.yaml");
    let text = format!(
        "name: {name}\nrobot: {}\n{extra}phases:\n{phases}",
        robot.display()
    );
    let path = root().join(format!("tests/missions/{name}.yaml"));
    let (m, d) = parse_yaml(&text, &path);
    m.unwrap_or_else(|| panic!("mission {name}: {d:?}"))
}

/// Runs cycles until the mission time reaches `t_s` (or the run ends).
fn run_until(run: &mut Runner<'_>, t_s: f64) {
    while run.t < t_s - 1e-9 && !run.ended() {
        run.cycle().expect("cycle");
    }
}

#[test]
fn targets_interpolate_from_the_pose_at_phase_entry() {
    // One waypoint 1 s after entry, reached along the linear law: half-way at 0.5 s.
    let goal = [0.40, 0.05, 0.20, 0.0, -0.1, 0.3];
    let phases = format!(
        "  - name: move\n    controller: head_pose\n    modes: s1\n    targets:\n      head:\n        \
         frame: world\n        law: linear\n        waypoints:\n          - {{ t_s: 1.0, pose: {goal:?} }}\n    \
         transitions: [{{ timeout_s: 2.0, next: done }}]\n"
    );
    let (m, r) = (mission("runner_targets", &phases), robot());
    let mut b = memory(&r);
    let mut p = no_progress();
    let mut run = Runner::new(&m, &r, &mut b, setup(&r, None), &mut p).expect("runner");
    // The phase is entered in the first cycle, before anything moved: its entry pose is the
    // head of the start posture.
    let g = crate::kinematics::Geometry::of(&r);
    let entry =
        crate::kinematics::head_pose_for_base(&g, 0.0, 0.0, 0.0, &vec![0.1; r.joint_count()]);
    run_until(&mut run, 0.5);
    let psi = run.read_backend().expect("read").expect("joints");
    let sensed = run.estimate(psi);
    let state = run.state_view(&sensed);
    let sample = run.targets(&state).expect("a target");
    let (head, rate) = sample.head.expect("a head target");
    for k in 0..6 {
        let want = entry[k] + 0.5 * (goal[k] - entry[k]);
        assert!(
            (head[k] - want).abs() < 1e-9,
            "component {k}: {} against {want}",
            head[k]
        );
        let want_rate = goal[k] - entry[k];
        assert!(
            (rate[k] - want_rate).abs() < 1e-9,
            "rate {k}: {} against {want_rate}",
            rate[k]
        );
    }
}

#[test]
fn the_controller_step_closes_the_head_error_at_the_rate_k_p_sets() {
    // A constant head target 2 cm above the start: with joints that reach every goal, the
    // joint input `u = J⁺ k_p e` (Eq. 12) makes the error decay by `(1 − k_p t_s)` per cycle.
    let r = robot();
    let g = crate::kinematics::Geometry::of(&r);
    let entry =
        crate::kinematics::head_pose_for_base(&g, 0.0, 0.0, 0.0, &vec![0.1; r.joint_count()]);
    let mut goal = entry;
    goal[2] += 0.02;
    let phases = format!(
        "  - name: raise\n    controller: head_pose\n    modes: s1\n    targets:\n      head:\n        \
         frame: world\n        waypoints:\n          - {{ t_s: 0.0, pose: {goal:?} }}\n    \
         transitions: [{{ timeout_s: 5.0, next: done }}]\n"
    );
    let m = mission_with("runner_control", "params: { k_p: [0.5] }\n", &phases);
    let (k_p, t_s) = (0.5, m.params.t_s);
    let mut b = memory(&r);
    let mut p = no_progress();
    // The estimate follows the joints the backend measured, so it sees what the step sent.
    let measured = RunSetup {
        estimate_source: crate::control::EstimateSource::Measured,
        ..setup(&r, None)
    };
    let mut run = Runner::new(&m, &r, &mut b, measured, &mut p).expect("runner");
    let error = |run: &Runner<'_>| {
        let h = run.estimator.head_pose;
        (0..3).map(|k| (h[k] - goal[k]).powi(2)).sum::<f64>().sqrt()
    };
    let e0 = error(&run);
    assert!((e0 - 0.02).abs() < 1e-9, "start error {e0}");
    let cycles = 10;
    for _ in 0..cycles {
        run.cycle().expect("cycle");
    }
    assert!(!run.ended(), "end: {:?}", run.end);
    let want = e0 * (1.0 - k_p * t_s).powi(cycles);
    let got = error(&run);
    // The first cycle enters the phase (no step); the model is linearised about each posture,
    // so a 2 cm move lands within a tenth of the predicted decay.
    let one_fewer = e0 * (1.0 - k_p * t_s).powi(cycles - 1);
    assert!(
        got > 0.9 * want && got < 1.1 * one_fewer,
        "error after {cycles} cycles {got} m, the law gives {want}..{one_fewer} m"
    );
}

/// Keeps what an observer is shown.
#[derive(Default)]
struct Seen {
    headers: usize,
    ticks: Vec<crate::telemetry::TickRecord>,
    summaries: usize,
}

impl crate::telemetry::TickObserver for Seen {
    fn header(&mut self, _: &crate::telemetry::Header) {
        self.headers += 1;
    }
    fn tick(&mut self, t: &crate::telemetry::TickRecord) {
        self.ticks.push(t.clone());
    }
    fn summary(&mut self, _: &crate::telemetry::Summary) {
        self.summaries += 1;
    }
}

#[test]
fn observers_see_every_tick_record_the_file_gets() {
    let (m, r) = (mission("runner_observed", HOLD_1S), robot());
    let dir = std::env::temp_dir().join(format!("serpens-observed-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let path = dir.join("telemetry.jsonl");
    let seen = std::sync::Arc::new(std::sync::Mutex::new(Seen::default()));
    let mut s = setup(&r, Some(path.clone()));
    s.observers.push(seen.clone());
    let mut b = memory(&r);
    let mut p = no_progress();
    crate::mission::run::run(&m, &r, &mut b, s, &mut p).expect("runs");
    let file = crate::telemetry::Telemetry::read(&path).expect("telemetry");
    let seen = seen.lock().unwrap();
    assert_eq!((seen.headers, seen.summaries), (1, 1));
    assert!(file.ticks.len() >= 10, "{}", file.ticks.len());
    assert_eq!(seen.ticks, file.ticks);
    std::fs::remove_dir_all(&dir).ok();
}
/// The lift mapping is solved once per cycle: the runner takes the tilt out of the next reading
/// as the backend reports having added it, and solves the mapping itself only for a backend
/// that does not report one.
#[test]
fn the_lift_tilt_taken_out_is_the_one_the_backend_reports() {
    let (m, r) = (mission("runner_tilt", HOLD_1S), robot());
    // The second base wheel lifted: the first base link tilts.
    let mode: Mode = "LLGLLGGLGLGLGLL".parse().expect("mode");
    let k = 2 * r.n_h + 1;
    let mut solved = vec![0.1; r.joint_count()];
    let solved_tilt = crate::backend::lift::apply(&r, &mode, &mut solved);
    assert!(
        solved_tilt.abs() > 1e-3,
        "the mode tilts the first link: {solved_tilt}"
    );
    for reported in [Some(0.0123), None] {
        let mut b = memory(&r);
        b.tilt_rad = reported;
        let mut p = no_progress();
        let mut run = Runner::new(&m, &r, &mut b, setup(&r, None), &mut p).expect("runner");
        run.command(&mode);
        let want = reported.unwrap_or(solved_tilt);
        assert_eq!(run.last_tilt_rad, want, "reported {reported:?}");
        let psi = run.read_backend().expect("read").expect("joints");
        assert!(
            (psi[k] - (0.1 - want)).abs() < 1e-15,
            "reported {reported:?}: {}",
            psi[k]
        );
    }
}
