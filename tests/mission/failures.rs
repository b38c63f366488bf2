//! Failure missions (`tests/missions/`) run through the runtime on the simulator: each ends the
//! way it should, says why, and leaves telemetry that reads and ends with a summary.

use crate::common;

use std::path::{Path, PathBuf};
use std::process::Command;

use serpens::mission::launch::{run_in_sim, run_in_sim_with, RunOptions, SimRun};
use serpens::mission::script::NativeFunctions;
use serpens::telemetry::{Summary, Telemetry};

fn missions() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("tests/missions")
}

fn out_dir(name: &str) -> PathBuf {
    common::out_dir("failures", name)
}

/// Runs a mission with `functions` and returns its summary and its telemetry, checked to be
/// readable and to end with the same summary.
fn run_with(file: &str, functions: &NativeFunctions) -> (Summary, Telemetry) {
    let out = out_dir(file);
    let opts = SimRun::from(RunOptions {
        out_dir: Some(out.clone()),
        ..Default::default()
    });
    let (_, summary) =
        run_in_sim_with(&missions().join(file), &opts, functions, &mut |_| {}).expect("runs");
    let t = Telemetry::read(&out.join("telemetry.jsonl")).expect("telemetry reads");
    // Whatever the mission asks, no servo goal jumps.
    let mission = serpens::mission::Mission::load(&missions().join(file)).expect("loads");
    let robot = serpens::robot::Robot::load(&mission.robot_path).expect("robot");
    common::assert_servo_steps_bounded(&t, &robot);
    assert_eq!(
        t.summary.as_ref(),
        Some(&summary),
        "telemetry ends with the summary"
    );
    let last = std::fs::read_to_string(out.join("telemetry.jsonl")).unwrap();
    let last = last.lines().last().unwrap();
    assert!(last.starts_with(r#"{"type":"summary""#), "{last}");
    assert!(!t.ticks.is_empty());
    assert!(out.join("report.html").exists());
    let _ = std::fs::remove_dir_all(&out);
    (summary, t)
}

fn run(file: &str) -> (Summary, Telemetry) {
    run_with(file, &NativeFunctions::default())
}

#[test]
fn an_unreachable_target_times_out_and_aborts() {
    let (s, t) = run("unreachable.yaml");
    assert_eq!(s.outcome, "aborted", "{}", s.reason);
    assert_eq!(s.reason, "the head target is out of reach");
    assert!((s.duration_s - 3.0).abs() < 1e-9, "{}", s.duration_s);
    assert_eq!(s.phases.len(), 1);
    assert_eq!(s.phases[0].exit, "abort: the head target is out of reach");
    // The controller pushed against its input limit on the way, and never got there.
    assert!(s.limit_trips > 0);
    assert!(t.ticks.iter().any(|k| k.limited));
    let last = t.ticks.last().unwrap();
    assert!(last.estimate.head[2] < 1.0, "{:?}", last.estimate.head);
    assert!(t.ticks.iter().all(|k| k.phase == "reach"));
    // The diagnosis names the cause: the head target above the robot's reach, from the
    // first cycle of the phase (the path starts below and rises to 2 m by t = 1 s).
    let line = s
        .diagnosis
        .iter()
        .find(|l| l.starts_with("a target outside the reachable range from "))
        .unwrap_or_else(|| panic!("{:?}", s.diagnosis));
    assert!(line.contains("in phase `reach`"), "{line}");
    assert!(line.contains("the head target is "), "{line}");
    let from_s: f64 = line["a target outside the reachable range from ".len()..]
        .split(' ')
        .next()
        .and_then(|v| v.parse().ok())
        .expect("a time");
    let high: f64 = line
        .split("the head target is ")
        .nth(1)
        .and_then(|r| r.split(' ').next())
        .and_then(|v| v.parse().ok())
        .expect("a height");
    // The head part of the paper robot stands up to 3 links, the head and a wheel radius
    // (0.36 m and less): the first target sample above that lies before 1 s, below 2 m.
    assert!(from_s > 0.0 && from_s < 1.0, "{line}");
    assert!(high > 0.3 && high < 2.0, "{line}");
}

#[test]
fn a_runaway_hook_is_stopped_by_the_budget_and_aborts() {
    let (s, t) = run("runaway_hook.yaml");
    assert_eq!(s.outcome, "aborted", "{}", s.reason);
    assert!(s.reason.contains("budget"), "{}", s.reason);
    assert!(s.reason.contains("script stopped"), "{}", s.reason);
    assert!(s.reason.contains("runaway_hook.yaml:16:"), "{}", s.reason);
    // Stopped in the first cycle of the spinning phase, not at its timeout.
    assert_eq!(s.phases.len(), 2);
    assert_eq!(s.phases[1].name, "spin");
    assert!(
        s.phases[1].exit.starts_with("abort: "),
        "{}",
        s.phases[1].exit
    );
    // (duration_s also counts the default on_abort lowering the head afterwards.)
    assert!(s.phases[1].end_s < 0.75, "{}", s.phases[1].end_s);
    assert!(t.ticks.iter().any(|k| k.phase == "settle"));
}

#[test]
fn a_rhai_error_in_a_hook_aborts_with_its_position() {
    let (s, _) = run("hook_error.yaml");
    assert_eq!(s.outcome, "aborted", "{}", s.reason);
    // `joints[29]` on line 16: the reason is `file:line:col: script error: …`.
    let path = missions().join("hook_error.yaml");
    let prefix = format!("{}:16:", path.display());
    assert!(s.reason.starts_with(&prefix), "{}", s.reason);
    let col: usize = s.reason[prefix.len()..]
        .split(':')
        .next()
        .and_then(|c| c.parse().ok())
        .expect("a column");
    assert!(
        (7..=37).contains(&col),
        "column {col} is not on the line's code"
    );
    assert!(s.reason.contains("script error"), "{}", s.reason);
    assert!(s.reason.contains("out of bounds"), "{}", s.reason);
    assert_eq!(s.phases[1].name, "broken");
}

#[test]
fn a_transition_to_a_missing_phase_is_rejected_by_check() {
    let path = missions().join("bad_goto.yaml");
    let out = Command::new(env!("CARGO_BIN_EXE_serpens"))
        .arg("check")
        .arg(&path)
        .output()
        .expect("serpens runs");
    let err = String::from_utf8_lossy(&out.stderr);
    assert_eq!(out.status.code(), Some(2), "{err}");
    let want = format!(
        "{}:9:9: transition to unknown phase `opne_door`",
        path.display()
    );
    assert!(err.contains(&want), "{err}");
    // And it never reaches the runtime.
    assert!(run_in_sim(&path, &SimRun::default(), &mut |_| {}).is_err());
}

#[test]
fn a_native_function_is_called_by_the_mission_and_missing_it_aborts() {
    let natives = NativeFunctions::new().with(|e: &mut rhai::Engine| {
        e.register_fn("settle_time_s", || 0.7_f64);
    });
    let (s, _) = run_with("native_function.yaml", &natives);
    assert_eq!(s.outcome, "passed", "{}", s.reason);
    assert!((s.duration_s - 0.7).abs() < 1e-6, "{}", s.duration_s);

    let (s, _) = run("native_function.yaml");
    assert_eq!(s.outcome, "aborted", "{}", s.reason);
    assert!(
        s.reason.contains("native_function.yaml:11:"),
        "{}",
        s.reason
    );
    assert!(s.reason.contains("settle_time_s"), "{}", s.reason);
}

#[test]
fn the_default_on_abort_lowers_a_raised_head() {
    let (s, t) = run("abort_lowers_head.yaml");
    assert_eq!(s.outcome, "aborted");
    let lowering: Vec<_> = t.ticks.iter().filter(|k| k.phase == "abort").collect();
    assert!(!lowering.is_empty(), "no lowering cycles in the telemetry");
    assert!(lowering[0]
        .events
        .iter()
        .any(|e| e.contains("lowering a raised head")));
    let first_head_z = t
        .ticks
        .first()
        .and_then(|k| k.truth.as_ref())
        .map(|tr| tr.poses.head[2])
        .unwrap();
    let last = lowering.last().unwrap();
    let head_z = last.truth.as_ref().map(|tr| tr.poses.head[2]).unwrap();
    assert!(
        first_head_z > 0.2 && head_z < 0.06,
        "head from {first_head_z:.3} m to {head_z:.3} m"
    );
    // Every head-part pitch joint is down, every wheel on the ground.
    for k in [2, 4, 6] {
        assert!(
            last.joints_measured[k - 1].abs() < 0.01,
            "joint {k}: {}",
            last.joints_measured[k - 1]
        );
    }
    assert!(last.truth.as_ref().unwrap().grounded.iter().all(|g| *g));
}

/// Where the wrapped backend fails.
#[derive(Clone, Copy, Debug)]
enum FailAt {
    /// `read_joints` returns an error on this call.
    Read(usize),
    /// `command` returns an error on this call.
    Command(usize),
    /// A servo fault is raised during this `advance`.
    Advance(usize),
}

/// A simulator that fails once, where the test says.
struct Failing {
    inner: serpens::backend::sim::SimBackend,
    at: FailAt,
    reads: usize,
    commands: usize,
    advances: usize,
    raised: Vec<serpens::backend::Fault>,
}

impl serpens::backend::Backend for Failing {
    fn name(&self) -> &str {
        "failing"
    }
    fn enable(&mut self) -> Result<(), serpens::backend::BackendError> {
        self.inner.enable()
    }
    fn read_joints(
        &mut self,
    ) -> Result<serpens::backend::JointReading, serpens::backend::BackendError> {
        self.reads += 1;
        if matches!(self.at, FailAt::Read(n) if n == self.reads) {
            return Err(serpens::backend::BackendError::Io("port gone".into()));
        }
        self.inner.read_joints()
    }
    fn command(
        &mut self,
        c: serpens::backend::Command<'_>,
    ) -> Result<(), serpens::backend::BackendError> {
        self.commands += 1;
        if matches!(self.at, FailAt::Command(n) if n == self.commands) {
            return Err(serpens::backend::Fault::Servo {
                id: 7,
                joint: 7,
                what: "overload (sent goal 0.12 rad)".into(),
            }
            .into());
        }
        self.inner.command(c)
    }
    fn advance(&mut self, dt_s: f64) -> Result<(), serpens::backend::BackendError> {
        self.advances += 1;
        if matches!(self.at, FailAt::Advance(n) if n == self.advances) {
            self.raised.push(serpens::backend::Fault::Servo {
                id: 12,
                joint: 12,
                what: "overheating".into(),
            });
        }
        self.inner.advance(dt_s)
    }
    fn take_faults(&mut self) -> Vec<serpens::backend::Fault> {
        std::mem::take(&mut self.raised)
    }
    fn stop(&mut self) -> Result<(), serpens::backend::BackendError> {
        self.inner.stop()
    }
    fn sent_goals_rad(&self) -> Option<&[f64]> {
        serpens::backend::Backend::sent_goals_rad(&self.inner)
    }
    fn sim_truth(&self) -> Option<serpens::backend::SimTruth> {
        self.inner.sim_truth()
    }
}

/// On the wall clock (`--realtime`) the default `on_abort`'s lowering is paced like the run's
/// own cycles: the run cannot end before its mission time, lowering included (1 s of holding,
/// then 2 s of lowering).
#[test]
fn the_default_on_abort_lowers_the_head_on_the_wall_clock() {
    let opts = SimRun {
        realtime: true,
        ..Default::default()
    };
    let start = std::time::Instant::now();
    let (_, s) = run_in_sim(
        &missions().join("abort_lowers_head.yaml"),
        &opts,
        &mut |_| {},
    )
    .expect("runs");
    let wall_s = start.elapsed().as_secs_f64();
    assert_eq!(s.outcome, "aborted", "{}", s.reason);
    let lowering_s = serpens::mission::runtime::LOWER_HEAD_S;
    assert!(s.duration_s >= 1.0 + lowering_s - 1e-9, "{}", s.duration_s);
    assert!(
        wall_s >= s.duration_s - 0.05,
        "{wall_s:.2} s of wall time for {:.2} s of mission",
        s.duration_s
    );
}

/// A backend fault is an event of the tick in which it happened, the run aborts on it, and the
/// telemetry stays readable and ends with the summary.
#[test]
fn a_backend_fault_is_written_as_an_event_of_its_tick() {
    use serpens::backend::sim::{SimBackend, SimParams};
    use serpens::mission::runtime::{run, RunSetup, StartPosture};
    use serpens::mission::Mission;
    use serpens::robot::Robot;

    let path = missions().join("abort_lowers_head.yaml");
    let mission = Mission::load(&path).expect("loads");
    let robot = Robot::load(&mission.robot_path).expect("robot");
    for (at, tick, needle) in [
        (FailAt::Read(4), 3, "port gone"),
        (
            FailAt::Command(4),
            3,
            "servo 7 (joint 7): overload (sent goal 0.12 rad)",
        ),
        (FailAt::Advance(4), 3, "servo 12 (joint 12): overheating"),
    ] {
        let out = out_dir(&format!("fault-{at:?}"));
        std::fs::create_dir_all(&out).unwrap();
        let telemetry = out.join("telemetry.jsonl");
        let joints = vec![0.0; robot.joint_count()];
        let inner = SimBackend::new(&robot, None, None, SimParams::default()).expect("sim");
        let mut backend = Failing {
            inner,
            at,
            reads: 0,
            commands: 0,
            advances: 0,
            raised: Vec::new(),
        };
        let setup = RunSetup {
            world_frames: Default::default(),
            world_info: Default::default(),
            start: StartPosture {
                base_x_m: 0.0,
                base_y_m: 0.0,
                base_yaw_rad: 0.0,
                joints_rad: Some(joints),
            },
            operator: None,
            telemetry_path: Some(telemetry.clone()),
            realtime: false,
            time_limit_s: 10.0,
            estimate_source: Default::default(),
            functions: Default::default(),
            observers: Default::default(),
        };
        let s = run(&mission, &robot, &mut backend, setup, &mut |_| {}).expect("runs");
        assert_eq!(s.outcome, "aborted", "{at:?}: {}", s.reason);
        assert!(s.reason.contains(needle), "{at:?}: {}", s.reason);
        let t = Telemetry::read(&telemetry).expect("telemetry reads");
        assert_eq!(t.summary.as_ref(), Some(&s));
        let with_fault: Vec<usize> = t
            .ticks
            .iter()
            .enumerate()
            .filter(|(_, k)| {
                k.events
                    .iter()
                    .any(|e| e.starts_with("fault: ") && e.contains(needle))
            })
            .map(|(i, _)| i)
            .collect();
        assert_eq!(
            with_fault,
            vec![tick],
            "{at:?}: the fault is an event of tick {tick}"
        );
        assert!((t.ticks[tick].t - tick as f64 * 0.1).abs() < 1e-9);
        // Nothing runs after the faulting tick but the abort path (no lowering: the backend
        // faulted), and the servo goals stayed bounded.
        assert_eq!(t.ticks.len(), tick + 1, "{at:?}");
        let _ = std::fs::remove_dir_all(&out);
    }
}

/// Whatever a test mission asks (it may fail or abort), no servo goal of its run steps beyond
/// the per-cycle bound: every mission of `tests/missions/` that loads, run for at most 20 s.
#[test]
fn no_test_mission_makes_a_servo_jump() {
    let mut ran = 0;
    for entry in std::fs::read_dir(missions()).expect("tests/missions") {
        let path = entry.expect("entry").path();
        let ext = path.extension().and_then(|e| e.to_str());
        if !matches!(ext, Some("yaml" | "rhai")) {
            continue;
        }
        let Ok(mission) = serpens::mission::Mission::load(&path) else {
            continue; // a file that is there to be refused by `check`
        };
        let name = path.file_name().unwrap().to_string_lossy().into_owned();
        let out = out_dir(&format!("steps-{name}"));
        let opts = SimRun::from(RunOptions {
            out_dir: Some(out.clone()),
            time_limit_s: Some(20.0),
            ..Default::default()
        });
        if run_in_sim(&path, &opts, &mut |_| {}).is_err() {
            continue; // needs what this test does not give (an operator file, natives)
        }
        let t = Telemetry::read(&out.join("telemetry.jsonl")).expect("telemetry reads");
        let _ = std::fs::remove_dir_all(&out);
        if t.ticks
            .iter()
            .filter(|k| !k.servo_goals_rad.is_empty())
            .count()
            < 2
        {
            continue; // ended before its second command
        }
        let robot = serpens::robot::Robot::load(&mission.robot_path).expect("robot");
        common::assert_servo_steps_bounded(&t, &robot);
        ran += 1;
    }
    assert!(ran >= 8, "only {ran} test missions ran");
}

/// The summary of a failed run says what the run measured: for the unreachable target, when
/// the input limit acted and where V2 and V3 were smallest, in the phase where it happened,
/// the numbers the telemetry's ticks hold.
#[test]
fn an_aborted_run_names_the_input_limit_and_the_smallest_v2_v3() {
    // Its own output folder: `an_unreachable_target_times_out_and_aborts` runs the same file.
    let out = common::out_dir("failures", "diagnosis");
    let opts = SimRun::from(RunOptions {
        out_dir: Some(out.clone()),
        ..Default::default()
    });
    let (_, s) = run_in_sim_with(
        &missions().join("unreachable.yaml"),
        &opts,
        &NativeFunctions::default(),
        &mut |_| {},
    )
    .expect("runs");
    let t = Telemetry::read(&out.join("telemetry.jsonl")).expect("telemetry reads");
    assert_eq!(
        s.reason, "the head target is out of reach",
        "the reason text stays"
    );
    let first_limited = t.ticks.iter().find(|k| k.limited).expect("the limit acted");
    let limit = s
        .diagnosis
        .iter()
        .find(|d| d.starts_with("the input limit first acted"))
        .unwrap_or_else(|| panic!("{:?}", s.diagnosis));
    assert!(
        limit.contains(&format!("at {:.1} s in phase `reach`", first_limited.t)),
        "{limit} (first limited tick at {} s)",
        first_limited.t
    );
    let v2 = s
        .diagnosis
        .iter()
        .find(|d| d.starts_with("smallest V2"))
        .unwrap();
    assert!(
        v2.contains(&format!("{:.3e}", s.min_v2)),
        "{v2} vs {}",
        s.min_v2
    );
    assert!(v2.contains("in phase `reach`"), "{v2}");
}

/// A joint driven to its limit is named, with the phase it got there in.
#[test]
fn a_failed_run_names_the_joint_at_its_limit() {
    let robot =
        serpens::robot::Robot::load(&common::root().join("missions/robots/paper_snake15.yaml"))
            .unwrap();
    let goal = 0.98 * robot.joint_limit_rad(7);
    let dir = common::out_dir("failures", "joint-limit");
    std::fs::create_dir_all(&dir).unwrap();
    let m = dir.join("m.yaml");
    std::fs::write(
        &m,
        format!(
            "name: bend\nrobot: {}\nworld: {}\nphases:\n  - name: bend\n    controller: joint_pose\n    targets:\n      joints: {{ duration_s: 1.0, move: {{ 7: {goal} }} }}\n",
            common::root().join("missions/robots/paper_snake15.yaml").display(),
            common::root().join("missions/worlds/open_floor.yaml").display(),
        ),
    )
    .unwrap();
    let opts = SimRun::from(RunOptions {
        time_limit_s: Some(2.0),
        ..Default::default()
    });
    let (_, s) = run_in_sim_with(&m, &opts, &NativeFunctions::default(), &mut |_| {}).unwrap();
    assert_eq!(s.outcome, "failed", "{}", s.reason);
    assert!(
        s.diagnosis
            .iter()
            .any(|d| d.starts_with("joint 7 reached 98 % of its limit")
                && d.contains("phase `bend`")),
        "{:?}",
        s.diagnosis
    );
}
