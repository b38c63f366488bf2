//! The runtime: ticks a validated [`Mission`] on a [`Backend`] at the control cycle `t_s`.
//!
//! Each control cycle, in this order (one way, as the project's design fixes it):
//! 1. read the backend (measured joints, hook state, faults);
//! 2. update the estimate: the head pose through the model of the mode in force (Sec. 6);
//! 3. run the phase's `on_tick` hook and evaluate its transitions in order (phase change:
//!    `on_exit`, then `on_enter` of the next phase);
//! 4. sample the targets (for mode selection also the targets over the coming `t_σ`);
//! 5. controller step: mode selection every `t_σ`, joint input (Eq. 12–14, 22), or shape
//!    fitting, joint interpolation, hold;
//! 6. command the backend (position goals, integrated from the input: `goal += u·t_s`, clamped
//!    to the joint limits; the wheel mode) and let `t_s` pass;
//! 7. write the telemetry line (flushed, so a crash loses nothing already written).
//!
//! An abort (a transition to `abort`, a script error, a backend fault, the time limit, the
//! operator's source asking for it) runs the
//! phase's `on_abort` hook, stops the backend safely (it holds its posture) and writes the
//! summary. Time is the simulator's in simulation (no sleeping) and a monotonic clock in real
//! time, where a cycle that overruns `t_s` is logged as missed.

use std::collections::BTreeMap;
use std::path::PathBuf;
use std::time::{Duration, Instant};

use thiserror::Error;

use crate::backend::{Backend, BackendError, Command, HookState};
use crate::control::estimator::Estimator;
use crate::control::joint_input::{ModelState, StepOutput, Target};
use crate::control::shape::{Curve as ShapeCurve, Profile};
use crate::control::{Controller, EstimateSource};
use crate::kinematics::{head_pose_for_base, Chain, Geometry, Mode, ModelPhase};
use crate::mission::script::NativeFunctions;
use crate::mission::spec::{ControllerSpec, Curve, FramePose, Mission, Next, TrajectoryKind};
use crate::mission::{
    EntryState, OperatorSource, ScriptError, ScriptHost, ScriptLimits, Slot, StateView,
    TargetSampler,
};
use crate::robot::Robot;
use crate::telemetry::record::{
    Header, Line, PhaseSummary, Poses, RobotInfo, ScoreRecord, SelectionRecord, Summary,
    TargetRecord, TickRecord, TruthRecord, WorldInfo,
};
use crate::telemetry::{TelemetryError, TelemetryWriter};

/// Where the robot starts: the pose of its first base link and its joint angles.
#[derive(Debug, Clone, PartialEq)]
pub struct StartPosture {
    pub base_x_m: f64,
    pub base_y_m: f64,
    pub base_yaw_rad: f64,
    /// All `2n−1` joint angles (rad).
    pub joints_rad: Vec<f64>,
}

/// Everything a run needs besides the mission and the backend.
#[derive(Debug)]
pub struct RunSetup {
    /// World poses of the frames the world file names (e.g. `door`); empty on hardware.
    pub world_frames: BTreeMap<String, FramePose>,
    /// The world for telemetry and the report.
    pub world_info: WorldInfo,
    /// The initial posture, the origin of the estimate.
    pub start: StartPosture,
    /// Operator input, sampled once per cycle: a scripted operator (`OperatorScript`, tests) or
    /// a live one (`SharedOperator`); none: no input.
    pub operator: Option<Box<dyn OperatorSource>>,
    /// Where to write telemetry (JSON lines); none: no file.
    pub telemetry_path: Option<PathBuf>,
    /// Pace ticks by a monotonic clock (hardware, or `--realtime` in simulation).
    pub realtime: bool,
    /// The run is stopped (outcome `failed`) after this much mission time (s).
    pub time_limit_s: f64,
    /// Which joint motion drives the head estimate.
    pub estimate_source: EstimateSource,
    /// Native Rust functions the mission's scripts may call (empty: none).
    pub functions: NativeFunctions,
}

/// A run that could not go on.
#[derive(Debug, Error)]
pub enum RuntimeError {
    #[error("mission {mission}: {message}")]
    Setup { mission: String, message: String },
    #[error(transparent)]
    Telemetry(#[from] TelemetryError),
}

/// Progress the runtime reports as it goes (phase changes, the end).
#[derive(Debug, Clone, PartialEq)]
pub enum Progress {
    PhaseEntered { name: String, t_s: f64 },
    Event { t_s: f64, message: String },
}

/// The phase in force and what it needs between ticks.
struct ActivePhase {
    index: usize,
    entered_s: f64,
    sampler: TargetSampler,
    candidates: Vec<Mode>,
    model_phase: Option<ModelPhase>,
    shape: Option<ShapeCurve>,
    /// The ramp from the entry posture, for a phase that commands joint angles directly.
    blend: crate::mission::blend::Blend,
}

/// Running statistics for the summary.
#[derive(Default)]
struct Stats {
    max_joint_ratio: f64,
    min_v2: f64,
    min_v3: f64,
    mode_switches: usize,
    last_mode: Option<String>,
    door_max: Option<f64>,
    limit_trips: usize,
    collisions: usize,
    min_wall_clearance: Option<f64>,
    max_estimate_error: Option<f64>,
}

/// Converts a mission curve to the controller's backbone curve (Eq. 9), with the body's own
/// shape taken from the joints at phase entry (head at `s = 0`).
pub fn shape_curve(curve: &Curve, entry_joints: &[f64], link_length_m: f64) -> ShapeCurve {
    match curve {
        Curve::Serpenoid {
            amplitude_per_m,
            spatial_frequency_rad_m,
            phase_rad,
            bias_per_m,
            pitch,
        } => {
            // κ(s) = a·sin(ωs + β) + κ₀ = −αω·sin(ωs + β) + κ₀ with α = −a/ω.
            let w = *spatial_frequency_rad_m;
            let alpha = if w.abs() > 0.0 {
                -amplitude_per_m / w
            } else {
                0.0
            };
            let p = Profile::Serpenoid {
                amplitude_rad: alpha,
                spatial_frequency_rad_m: w,
                phase_rad: *phase_rad,
                bias_per_m: *bias_per_m,
            };
            if *pitch {
                ShapeCurve {
                    yaw: Profile::Zero,
                    pitch: p,
                    beyond: None,
                }
            } else {
                ShapeCurve::planar(p)
            }
        }
        Curve::Segments {
            start_s_m,
            segments,
        } => {
            // The first segment continues before its start and the last beyond its end
            // (docs/missions.md): pad both ends with a long segment of the same curvature.
            const PAD_M: f64 = 1.0e3;
            let padded = |pick: fn(&crate::mission::spec::CurveSegment) -> f64| {
                let mut v = Vec::with_capacity(segments.len() + 2);
                if let Some(first) = segments.first() {
                    v.push((PAD_M, pick(first)));
                }
                v.extend(segments.iter().map(|g| (g.length_m, pick(g))));
                if let Some(last) = segments.last() {
                    v.push((PAD_M, pick(last)));
                }
                v
            };
            let start = if segments.is_empty() {
                *start_s_m
            } else {
                start_s_m - PAD_M
            };
            ShapeCurve {
                yaw: Profile::Segments {
                    start_m: start,
                    segments: padded(|g| g.kappa_yaw_per_m),
                },
                pitch: Profile::Segments {
                    start_m: start,
                    segments: padded(|g| g.kappa_pitch_per_m),
                },
                beyond: None,
            }
        }
        Curve::OwnShape { extend } => {
            let beyond = extend
                .as_deref()
                .map(|c| shape_curve(c, entry_joints, link_length_m))
                .unwrap_or_else(|| ShapeCurve::planar(Profile::Zero));
            // The body's own *planar* shape (its yaw joints): the pitch joints are those of a
            // body lying on the floor, so entering shape fitting lowers a raised head (and lets
            // go of what its hook held) instead of carrying the raised head's bend backwards.
            let planar: Vec<f64> = entry_joints
                .iter()
                .enumerate()
                .map(|(k0, p)| if k0 % 2 == 0 { *p } else { 0.0 })
                .collect();
            ShapeCurve::own_shape(&planar, link_length_m, 0.0, beyond)
        }
    }
}

fn robot_info(robot: &Robot, mission: &Mission) -> RobotInfo {
    let joints = robot.joint_count();
    RobotInfo {
        name: robot.name.clone(),
        n: robot.n,
        n_h: robot.n_h,
        link_length_m: robot.link_length_m,
        wheel_radius_m: robot.wheel_radius_m,
        body_radius_m: robot.body_radius_m,
        joint_limits_rad: (1..=joints).map(|k| robot.joint_limit_rad(k)).collect(),
        joint_thresholds_rad: (1..=joints)
            .map(|k| crate::control::evaluation::threshold(k, &mission.params))
            .collect(),
    }
}

/// Points of the body: head tip, every joint, tail tip.
pub fn body_points(chain: &Chain) -> Vec<[f64; 3]> {
    let g = chain.geometry();
    let mut pts = vec![chain.head_tip().to_array()];
    pts.extend((1..=g.joint_count()).map(|k| chain.joint_position(k).to_array()));
    pts.push(chain.tail_tip().to_array());
    pts
}

/// Runs a mission to its end and returns the summary. Telemetry written so far stays readable
/// whatever happens.
///
/// ```
/// use serpens::backend::sim::{SimBackend, SimParams};
/// use serpens::mission::runtime::{run, RunSetup, StartPosture};
/// use serpens::mission::Mission;
/// use serpens::robot::Robot;
///
/// // A one-phase mission: hold the posture for 0.3 s.
/// let dir = std::env::temp_dir().join(format!("serpens-doc-run-{}", std::process::id()));
/// std::fs::create_dir_all(&dir)?;
/// let path = dir.join("hold.yaml");
/// std::fs::write(&path, format!(
///     "name: hold\nrobot: {}/missions/robots/paper_snake15.yaml\nphases:\n  \
///      - {{ name: wait, controller: hold, transitions: [{{ timeout_s: 0.3, next: done }}] }}\n",
///     env!("CARGO_MANIFEST_DIR")))?;
/// let mission = Mission::load(&path)?;
/// let robot = Robot::load(&mission.robot_path)?;
/// let mut backend = SimBackend::new(&robot, None, None, SimParams::default())?;
/// let setup = RunSetup {
///     world_frames: Default::default(),
///     world_info: Default::default(),
///     start: StartPosture {
///         base_x_m: 0.0,
///         base_y_m: 0.0,
///         base_yaw_rad: 0.0,
///         joints_rad: vec![0.0; robot.joint_count()],
///     },
///     operator: None,
///     telemetry_path: None,
///     realtime: false,
///     time_limit_s: 10.0,
///     estimate_source: Default::default(),
///     functions: Default::default(),
/// };
/// let summary = run(&mission, &robot, &mut backend, setup, &mut |_| {})?;
/// assert_eq!(summary.outcome, "passed");
/// assert!((summary.duration_s - 0.3).abs() < 1e-9);
/// # std::fs::remove_dir_all(&dir).ok();
/// # Ok::<(), Box<dyn std::error::Error>>(())
/// ```
pub fn run(
    mission: &Mission,
    robot: &Robot,
    backend: &mut dyn Backend,
    mut setup: RunSetup,
    progress: &mut dyn FnMut(&Progress),
) -> Result<Summary, RuntimeError> {
    let setup_err = |message: String| RuntimeError::Setup {
        mission: mission.name.clone(),
        message,
    };
    let g = Geometry::of(robot);
    let params = mission.params.clone();
    params.validate().map_err(|e| setup_err(e.to_string()))?;
    let t_s = params.t_s;
    let frames = mission
        .resolve_frames(&setup.world_frames)
        .map_err(|f| setup_err(format!("the world has no frame `{f}`")))?;
    if setup.start.joints_rad.len() != g.joint_count() {
        return Err(setup_err(format!(
            "the start posture has {} joints, the robot {}",
            setup.start.joints_rad.len(),
            g.joint_count()
        )));
    }
    let frame_poses: BTreeMap<String, [f64; 4]> = frames
        .iter()
        .map(|(k, f)| (k.clone(), [f.x_m, f.y_m, f.z_m, f.yaw_rad]))
        .collect();
    let mut host = ScriptHost::with_functions(mission, ScriptLimits::default(), &setup.functions)
        .map_err(|errs| {
        setup_err(
            errs.iter()
                .map(|e| e.message())
                .collect::<Vec<_>>()
                .join("; "),
        )
    })?;
    let mut writer = match &setup.telemetry_path {
        Some(p) => Some(TelemetryWriter::create(
            p,
            &Header {
                schema_version: crate::telemetry::record::SCHEMA_VERSION,
                mission: mission.name.clone(),
                backend: backend.name().to_string(),
                robot: robot_info(robot, mission),
                world: setup.world_info.clone(),
                t_s,
                w_v: params.w_v,
                phases: mission.phases.iter().map(|p| p.name.clone()).collect(),
            },
        )?),
        None => None,
    };
    backend
        .enable()
        .map_err(|e| setup_err(format!("backend {}: {e}", backend.name())))?;

    let start = &setup.start;
    let head0 = head_pose_for_base(
        &g,
        start.base_x_m,
        start.base_y_m,
        start.base_yaw_rad,
        &start.joints_rad,
    );
    let mut estimator = Estimator::new(&g, head0, setup.estimate_source);
    let mut controller = Controller::new(&g, params.clone());
    let all_grounded = Mode::all_grounded(g.n);
    let mut goals = start.joints_rad.clone();
    // The joints read last, for a tick record when a read fails.
    let mut last_psi = start.joints_rad.clone();
    let limits: Vec<f64> = (1..=g.joint_count())
        .map(|k| robot.joint_limit_rad(k))
        .collect();
    let mut stats = Stats {
        min_v2: f64::INFINITY,
        min_v3: f64::INFINITY,
        ..Default::default()
    };
    let mut phases_done: Vec<PhaseSummary> = Vec::new();
    let mut last: Option<StepOutput> = None;
    let mut last_mode = all_grounded.clone();
    let mut last_tilt = 0.0_f64;
    let mut held_before: std::collections::BTreeSet<String> = Default::default();
    let mut prev_psi_model: Option<Vec<f64>> = None;
    let mut t = 0.0_f64;
    let clock = Instant::now();
    let mut events: Vec<String> = Vec::new();

    let mut outcome: Option<(String, String)> = None;
    let mut active: Option<ActivePhase> = None;
    let mut pending_phase: Option<usize> = Some(0);
    let mut tick_index: u64 = 0;

    while outcome.is_none() {
        // 1. Read the backend.
        let reading = match backend.read_joints() {
            Ok(r) => r,
            Err(e) => {
                // The fault is an event of this tick, written before the abort path runs.
                events.push(format!("fault: {e}"));
                let state = StateView {
                    t_s: t,
                    phase_t_s: active.as_ref().map_or(0.0, |a| t - a.entered_s),
                    phase: active
                        .as_ref()
                        .map(|a| mission.phases[a.index].name.clone())
                        .unwrap_or_default(),
                    joints_rad: last_psi.clone(),
                    mode: last_mode.to_string(),
                    params: params.clone(),
                    ..Default::default()
                };
                write_tick(
                    &mut writer,
                    &state,
                    &estimator,
                    &g,
                    &goals,
                    &last_psi,
                    &last_mode,
                    None,
                    None,
                    &TargetRecord::default(),
                    backend.sim_truth().as_ref(),
                    backend.sent_goals_rad(),
                    &mut events,
                    "",
                )?;
                outcome = Some(("aborted".into(), format!("backend: {e}")));
                break;
            }
        };
        let faults = backend.take_faults();
        if let Some(f) = faults.first() {
            outcome = Some(("aborted".into(), format!("fault: {f}")));
            events.extend(faults.iter().map(|f| format!("fault: {f}")));
        }
        // The backend realises the mode by the lift mapping, which adds the first-link tilt to
        // joint 2n_h+2 (backend::lift); the controller's joint is the angle without it, so the
        // model sees the head part where it is while the tilted base lifts wheel n_h+2.
        let mut psi = reading.positions_rad.clone();
        if let Some(p) = psi.get_mut(2 * g.n_h + 1) {
            *p -= last_tilt;
        }
        if psi.len() != g.joint_count() {
            outcome = Some((
                "aborted".into(),
                format!(
                    "backend reported {} joints, expected {}",
                    psi.len(),
                    g.joint_count()
                ),
            ));
            break;
        }
        let psi_model = g.model_part(&psi);
        last_psi.clone_from(&psi);

        // 2. Estimate (the commanded input was integrated when it was commanded; measured
        // joint motion and the non-model phases integrate here).
        if let Some(prev) = &prev_psi_model {
            let model_phase = active.as_ref().and_then(|a| a.model_phase);
            match (model_phase, setup.estimate_source) {
                (Some(mp), EstimateSource::Measured) => {
                    estimator.advance_with_joints(prev, &psi_model, &last_mode, mp)
                }
                (None, _) => estimator.advance_with_joints(
                    prev,
                    &psi_model,
                    &all_grounded,
                    ModelPhase::HeadPose,
                ),
                _ => {}
            }
        }
        if let Some(e) = estimator.take_fault() {
            events.push(format!("fault: estimator: {e}"));
            outcome.get_or_insert(("aborted".into(), format!("estimator: {e}")));
        }
        prev_psi_model = Some(psi_model.clone());
        let tail_est = estimator.tail_pose(&psi_model);
        let truth = backend.sim_truth();

        // 3. Phase entry, on_tick, transitions.
        // Buttons act on their press: the state lists a button in the cycle it goes down, so a
        // held button switches one phase, not every phase whose transition names it.
        let held = setup
            .operator
            .as_mut()
            .map(|o| o.sample(t))
            .unwrap_or_default();
        if let Some(reason) = setup.operator.as_mut().and_then(|o| o.abort_requested()) {
            outcome.get_or_insert(("aborted".into(), format!("operator: {reason}")));
        }
        let mut operator = held.clone();
        operator.buttons.retain(|b| !held_before.contains(b));
        held_before = held.buttons;
        let mut state = StateView {
            t_s: t,
            phase_t_s: 0.0,
            phase: String::new(),
            head: estimator.head_pose,
            tail: tail_est,
            joints_rad: psi.clone(),
            mode: last_mode.to_string(),
            v: last
                .as_ref()
                .map(|s| [s.terms.v1, s.terms.v2, s.terms.v3])
                .unwrap_or_default(),
            limited: last.as_ref().is_some_and(|s| s.limited),
            hook: backend.hook_state(),
            operator,
            params: params.clone(),
            sim_truth: truth.clone(),
            frames: frame_poses.clone(),
        };
        host.begin_tick();
        // The reason names where the script failed: `file:line:col: script error: …`.
        let script_fail = |e: ScriptError, outcome: &mut Option<(String, String)>| {
            *outcome = Some(("aborted".into(), e.to_string()));
        };
        if outcome.is_none() {
            let mut hops = 0;
            loop {
                if let Some(index) = pending_phase.take() {
                    if let Some(a) = &active {
                        if let Some(p) = phases_done.last_mut() {
                            p.end_s = t;
                        }
                        state.phase = mission.phases[a.index].name.clone();
                        if let Err(e) = host.run_hook(a.index, Slot::OnExit, &state) {
                            script_fail(e, &mut outcome);
                            break;
                        }
                    }
                    let phase = &mission.phases[index];
                    let entry = EntryState {
                        head: estimator.head_pose,
                        tail: tail_est,
                        joints_rad: psi.clone(),
                        link_length_m: g.link_length_m,
                    };
                    let Some(sampler) = TargetSampler::new(mission, index, entry) else {
                        outcome = Some(("aborted".into(), format!("no phase {index}")));
                        break;
                    };
                    let model_phase = phase.controller.model_phase();
                    let candidates = match (&phase.controller, model_phase) {
                        (
                            ControllerSpec::HeadPose { modes, .. }
                            | ControllerSpec::TwoPoint { modes, .. },
                            Some(mp),
                        ) => modes.resolve(robot, mp).unwrap_or_default(),
                        _ => Vec::new(),
                    };
                    if model_phase.is_some() && candidates.is_empty() {
                        outcome = Some((
                            "aborted".into(),
                            format!("phase {}: no mode candidates", phase.name),
                        ));
                        break;
                    }
                    let shape = match &phase.controller {
                        ControllerSpec::ShapeFit { curve, .. } => {
                            Some(shape_curve(curve, &psi, g.link_length_m))
                        }
                        _ => None,
                    };
                    controller.reset();
                    goals = psi.clone();
                    active = Some(ActivePhase {
                        index,
                        entered_s: t,
                        sampler,
                        candidates,
                        model_phase,
                        shape,
                        blend: crate::mission::blend::Blend::new(&psi, params.blend_in_s),
                    });
                    phases_done.push(PhaseSummary {
                        name: phase.name.clone(),
                        start_s: t,
                        end_s: t,
                        exit: "running".into(),
                    });
                    events.push(format!("enter phase {}", phase.name));
                    progress(&Progress::PhaseEntered {
                        name: phase.name.clone(),
                        t_s: t,
                    });
                    state.phase = phase.name.clone();
                    state.phase_t_s = 0.0;
                    if let Err(e) = host.run_hook(index, Slot::OnEnter, &state) {
                        script_fail(e, &mut outcome);
                        break;
                    }
                }
                let Some(a) = &active else { break };
                state.phase = mission.phases[a.index].name.clone();
                state.phase_t_s = t - a.entered_s;
                if hops == 0 {
                    if let Err(e) = host.run_hook(a.index, Slot::OnTick, &state) {
                        script_fail(e, &mut outcome);
                        break;
                    }
                }
                match host.evaluate_transitions(a.index, &state) {
                    Err(e) => {
                        script_fail(e, &mut outcome);
                        break;
                    }
                    Ok(None) => break,
                    Ok(Some(next)) => {
                        let exit = match &next {
                            Next::Phase { name, .. } => format!("to {name}"),
                            Next::Done => "done".into(),
                            Next::Abort { reason } => format!("abort: {reason}"),
                        };
                        if let Some(p) = phases_done.last_mut() {
                            p.exit = exit;
                            p.end_s = t;
                        }
                        match next {
                            Next::Phase { index, .. } => pending_phase = Some(index),
                            Next::Done => {
                                if let Err(e) = host.run_hook(a.index, Slot::OnExit, &state) {
                                    script_fail(e, &mut outcome);
                                    break;
                                }
                                outcome = Some(("passed".into(), "mission done".into()));
                                break;
                            }
                            Next::Abort { reason } => {
                                outcome = Some(("aborted".into(), reason));
                                break;
                            }
                        }
                    }
                }
                hops += 1;
                // A button press switches one phase per cycle.
                state.operator.buttons.clear();
                if hops > mission.phases.len() {
                    outcome = Some((
                        "aborted".into(),
                        "transitions loop without a control cycle".into(),
                    ));
                    break;
                }
            }
        }
        for m in host.take_log() {
            events.push(format!("log: {m}"));
        }
        if t >= setup.time_limit_s && outcome.is_none() {
            outcome = Some((
                "failed".into(),
                format!("time limit of {:.0} s reached", setup.time_limit_s),
            ));
        }
        let Some(a) = active.as_mut().filter(|_| outcome.is_none()) else {
            write_tick(
                &mut writer,
                &state,
                &estimator,
                &g,
                &goals,
                &psi,
                &last_mode,
                None,
                None,
                &TargetRecord::default(),
                truth.as_ref(),
                backend.sent_goals_rad(),
                &mut events,
                "",
            )?;
            break;
        };
        let phase = &mission.phases[a.index];
        let phase_t = t - a.entered_s;

        // 4. Targets.
        let sample = match a.sampler.sample(phase_t, &state, &frames, &mut host) {
            Ok(s) => s,
            Err(e) => {
                outcome = Some(("aborted".into(), format!("target: {e}")));
                continue;
            }
        };
        let mut target_rec = TargetRecord {
            head: sample.head.map(|h| h.0),
            tail: sample.tail.map(|t| t.0),
            s_h_m: sample.curve_s_m,
        };

        // 5. Controller step.
        let mut step_out: Option<StepOutput> = None;
        let mut selection_rec = None;
        let mode = match (a.model_phase, &sample.head) {
            (Some(mp), Some((head_w, head_r))) => {
                let mut w = head_w.to_vec();
                let mut w_rate = head_r.to_vec();
                if let Some((tw, tr)) = &sample.tail {
                    w.extend_from_slice(tw);
                    w_rate.extend_from_slice(tr);
                }
                // The targets over the coming selection period: sampled ahead where the
                // trajectory is a function of time, extrapolated at the present rate for
                // teleoperation (whose integration only moves forward).
                let due = controller.selection_due() && a.candidates.len() > 1;
                let teleop = matches!(&phase.controller,
                    ControllerSpec::HeadPose { head, .. } if matches!(head.kind, TrajectoryKind::Teleop(_)))
                    || matches!(&phase.controller, ControllerSpec::TwoPoint { head, tail, .. }
                        if matches!(head.kind, TrajectoryKind::Teleop(_)) || matches!(tail.kind, TrajectoryKind::Teleop(_)));
                let mut ahead: Vec<Target> = vec![Target {
                    w: w.clone(),
                    w_rate: w_rate.clone(),
                }];
                if due {
                    for j in 1..params.cycles_per_selection() {
                        let tau = j as f64 * t_s;
                        let future = if teleop {
                            None
                        } else {
                            a.sampler
                                .sample(phase_t + tau, &state, &frames, &mut host)
                                .ok()
                        };
                        let target = match future {
                            Some(f) => {
                                let mut fw =
                                    f.head.map(|h| h.0.to_vec()).unwrap_or_else(|| w.clone());
                                let mut fr = f
                                    .head
                                    .map(|h| h.1.to_vec())
                                    .unwrap_or_else(|| w_rate.clone());
                                if let Some((tw, tr)) = f.tail {
                                    fw.extend_from_slice(&tw);
                                    fr.extend_from_slice(&tr);
                                }
                                Target { w: fw, w_rate: fr }
                            }
                            None => Target {
                                w: w.iter().zip(&w_rate).map(|(x, r)| x + r * tau).collect(),
                                w_rate: w_rate.clone(),
                            },
                        };
                        ahead.push(target);
                    }
                }
                let state_m = ModelState {
                    head_pose: estimator.head_pose,
                    psi: psi_model.clone(),
                };
                match controller.tick(&a.candidates, &state_m, mp, &ahead) {
                    Some(tick) => {
                        if let Some(sel) = &tick.selection {
                            selection_rec = Some(SelectionRecord {
                                chosen: sel.mode.to_string(),
                                scores: sel
                                    .scores
                                    .iter()
                                    .map(|s| ScoreRecord {
                                        mode: s.mode.to_string(),
                                        j: s.j,
                                        excluded: s.excluded,
                                        admissible_steps: s.admissible_steps,
                                    })
                                    .collect(),
                            });
                        }
                        // goal += u·t_s over the model joints.
                        for (j, k) in g.model_joints().into_iter().enumerate() {
                            goals[k - 1] += tick.step.u[j] * t_s;
                        }
                        if setup.estimate_source == EstimateSource::Commanded {
                            estimator.advance_with_rate(&tick.step.w_rate[..6], t_s);
                        }
                        if tick.step.limited {
                            stats.limit_trips += 1;
                        }
                        // The step already held still (u = 0); a factorisation that did not
                        // converge stops the mission as a fault of this tick.
                        if let Some(f) = tick.step.fault {
                            events.push(format!("fault: controller: {f}"));
                            outcome.get_or_insert(("aborted".into(), format!("controller: {f}")));
                        }
                        stats.min_v2 = stats.min_v2.min(tick.step.terms.v2);
                        stats.min_v3 = stats.min_v3.min(tick.step.terms.v3);
                        let m = tick.mode.clone();
                        step_out = Some(tick.step);
                        m
                    }
                    None => {
                        outcome = Some(("aborted".into(), "no mode candidates".into()));
                        continue;
                    }
                }
            }
            _ => {
                let direct = if let (Some(curve), Some(s_h)) = (&a.shape, sample.curve_s_m) {
                    curve.joint_angles(s_h, g.link_length_m, g.joint_count(), &mut goals);
                    target_rec.s_h_m = Some(s_h);
                    true
                } else if let Some(j) = &sample.joints {
                    goals.clone_from(j);
                    true
                } else {
                    false
                };
                if direct {
                    a.blend
                        .apply(phase_t, &mut goals, |k| robot.joint_speed_limit_rad_s(k));
                }
                all_grounded.clone()
            }
        };
        for (goal, lim) in goals.iter_mut().zip(&limits) {
            *goal = goal.clamp(-lim, *lim);
        }
        let mode_str = mode.to_string();
        if stats.last_mode.as_ref().is_some_and(|m| *m != mode_str) && a.model_phase.is_some() {
            stats.mode_switches += 1;
        }
        stats.last_mode = Some(mode_str);
        last_mode = mode.clone();

        // The tilt the backend's lift mapping adds to joint 2n_h+2 for this command.
        let mut lifted = goals.clone();
        last_tilt = crate::backend::lift::apply(robot, &mode, &mut lifted);

        // 6. Command and let time pass.
        if let Err(e) = backend
            .command(Command {
                goals_rad: &goals,
                mode: &mode,
            })
            .and_then(|_| backend.advance(t_s))
        {
            events.push(format!("fault: {e}"));
            outcome = Some(("aborted".into(), format!("backend: {e}")));
        }
        // Faults the backend raised while commanding or advancing belong to this tick too.
        let late = backend.take_faults();
        if let Some(f) = late.first() {
            outcome.get_or_insert(("aborted".into(), format!("fault: {f}")));
            events.extend(late.iter().map(|f| format!("fault: {f}")));
        }

        // Statistics on what was measured this tick.
        for (p, lim) in psi.iter().zip(&limits) {
            stats.max_joint_ratio = stats.max_joint_ratio.max(p.abs() / lim);
        }
        if let Some(tr) = &truth {
            stats.collisions = tr.collisions;
            stats.min_wall_clearance = tr.min_wall_clearance_m;
            if let Some(d) = tr.door_angle_rad {
                stats.door_max = Some(stats.door_max.map_or(d, |m: f64| m.max(d)));
            }
            let e = ((tr.head_pose[0] - estimator.head_pose[0]).powi(2)
                + (tr.head_pose[1] - estimator.head_pose[1]).powi(2)
                + (tr.head_pose[2] - estimator.head_pose[2]).powi(2))
            .sqrt();
            stats.max_estimate_error = Some(stats.max_estimate_error.map_or(e, |m: f64| m.max(e)));
        }

        // 7. Telemetry.
        write_tick(
            &mut writer,
            &state,
            &estimator,
            &g,
            &goals,
            &psi,
            &mode,
            step_out.as_ref(),
            selection_rec,
            &target_rec,
            truth.as_ref(),
            backend.sent_goals_rad(),
            &mut events,
            phase.controller.name(),
        )?;
        if let Some(reason) = writer.as_mut().and_then(TelemetryWriter::take_unreadable) {
            outcome.get_or_insert(("aborted".into(), format!("telemetry: {reason}")));
        }
        last = step_out.or(last);
        if a.model_phase.is_none() {
            last = None;
        }
        tick_index += 1;
        t = tick_index as f64 * t_s;
        if setup.realtime {
            let due = clock.elapsed();
            let target = Duration::from_secs_f64(t);
            if due > target + Duration::from_secs_f64(t_s) {
                events.push(format!(
                    "missed cycle: {:.1} ms late",
                    (due - target).as_secs_f64() * 1e3
                ));
            } else if target > due {
                std::thread::sleep(target - due);
            }
        }
    }

    let (outcome, reason) = outcome.unwrap_or_else(|| ("failed".into(), "stopped".into()));
    if outcome == "aborted" {
        if let Some(a) = &active {
            let state = StateView {
                t_s: t,
                phase: mission.phases[a.index].name.clone(),
                ..Default::default()
            };
            if let Err(e) = host.run_hook(a.index, Slot::OnAbort, &state) {
                events.push(format!("on_abort failed: {}", e.message()));
            }
        }
        if let Some(p) = phases_done.last_mut() {
            if p.exit == "running" {
                p.exit = format!("abort: {reason}");
            }
            p.end_s = t;
        }
        // The default on_abort (a phase without its own): hold still and, if the backend still
        // answers, lower a raised head so the robot rests on all its wheels.
        let default_abort = active
            .as_ref()
            .is_some_and(|a| mission.phases[a.index].hooks.on_abort.is_none());
        let backend_ok = !(reason.starts_with("backend") || reason.starts_with("fault"));
        if default_abort && backend_ok {
            events.push("on_abort (default): lowering a raised head".into());
            let mut lowering = LoweringContext {
                g: &g,
                t_s,
                last_tilt,
                params: &params,
                writer: &mut writer,
                estimator: &estimator,
            };
            match lower_head(&mut lowering, backend, &mut t, &mut events) {
                Ok(0) => {}
                Ok(cycles) => events.push(format!(
                    "on_abort (default): lowered the head in {cycles} cycles"
                )),
                Err(e) => events.push(format!("on_abort (default): could not lower the head: {e}")),
            }
        }
    }
    let sim_passed = backend.sim_truth().map(|t| t.passed);
    let stopped = backend.stop();
    if let Err(e) = &stopped {
        events.push(format!("stop failed: {e}"));
    }
    progress(&Progress::Event {
        t_s: t,
        message: format!("{outcome}: {reason}"),
    });
    let summary = Summary {
        outcome,
        reason,
        duration_s: t,
        phases: phases_done,
        collisions: stats.collisions,
        max_joint_ratio: stats.max_joint_ratio,
        min_v2: if stats.min_v2.is_finite() {
            stats.min_v2
        } else {
            0.0
        },
        min_v3: if stats.min_v3.is_finite() {
            stats.min_v3
        } else {
            0.0
        },
        mode_switches: stats.mode_switches,
        door_max_angle_rad: stats.door_max,
        limit_trips: stats.limit_trips,
        max_estimate_error_m: stats.max_estimate_error,
        min_wall_clearance_m: stats.min_wall_clearance,
        sim_passed,
    };
    if let Some(w) = writer.as_mut() {
        w.write(&Line::Summary(summary.clone()))?;
    }
    Ok(summary)
}

/// How long the default `on_abort` takes to lower a raised head (s).
pub const LOWER_HEAD_S: f64 = 2.0;

/// What lowering the head after an abort needs from the run.
struct LoweringContext<'a> {
    g: &'a Geometry,
    t_s: f64,
    last_tilt: f64,
    params: &'a crate::control::ControlParams,
    writer: &'a mut Option<TelemetryWriter>,
    estimator: &'a Estimator,
}

/// Moves the head-part pitch joints to 0 over [`LOWER_HEAD_S`] (minimum jerk) with every wheel
/// down, holding every other joint, and writes a telemetry line per cycle (phase `abort`).
/// Returns the number of cycles (0 when the head was not raised).
fn lower_head(
    cx: &mut LoweringContext<'_>,
    backend: &mut dyn Backend,
    t: &mut f64,
    events: &mut Vec<String>,
) -> Result<usize, RuntimeError> {
    let g = cx.g;
    let mut from = backend.read_joints()?.positions_rad;
    if from.len() != g.joint_count() {
        return Ok(0);
    }
    from[2 * g.n_h + 1] -= cx.last_tilt;
    let head_pitch: Vec<usize> = (2..=2 * g.n_h + 2).step_by(2).collect();
    if head_pitch.iter().all(|k| from[k - 1].abs() < 0.02) {
        return Ok(0);
    }
    let mode = Mode::all_grounded(g.n);
    let cycles = (LOWER_HEAD_S / cx.t_s).ceil() as usize;
    let start_s = *t;
    for i in 1..=cycles {
        let s = crate::mission::trajectory::min_jerk(i as f64 / cycles as f64).0;
        let mut goals = from.clone();
        for k in &head_pitch {
            goals[k - 1] = from[k - 1] * (1.0 - s);
        }
        backend.command(Command {
            goals_rad: &goals,
            mode: &mode,
        })?;
        backend.advance(cx.t_s)?;
        *t += cx.t_s;
        let psi = backend.read_joints()?.positions_rad;
        let state = StateView {
            t_s: *t,
            phase: "abort".into(),
            phase_t_s: *t - start_s,
            params: cx.params.clone(),
            ..Default::default()
        };
        let truth = backend.sim_truth();
        write_tick(
            cx.writer,
            &state,
            cx.estimator,
            g,
            &goals,
            &psi,
            &mode,
            None,
            None,
            &TargetRecord::default(),
            truth.as_ref(),
            backend.sent_goals_rad(),
            events,
            "lower_head",
        )?;
    }
    Ok(cycles)
}

#[allow(clippy::too_many_arguments)]
fn write_tick(
    writer: &mut Option<TelemetryWriter>,
    state: &StateView,
    estimator: &Estimator,
    g: &Geometry,
    goals: &[f64],
    psi: &[f64],
    mode: &Mode,
    step: Option<&StepOutput>,
    selection: Option<SelectionRecord>,
    target: &TargetRecord,
    truth: Option<&crate::backend::SimTruth>,
    sent: Option<&[f64]>,
    events: &mut Vec<String>,
    controller: &str,
) -> Result<(), RuntimeError> {
    let Some(w) = writer.as_mut() else {
        events.clear();
        return Ok(());
    };
    let t = state.t_s;
    let est_chain = Chain::from_model(g, &estimator.head_pose, &g.model_part(psi));
    let truth_rec = truth.map(|tr| {
        let chain = Chain::new(
            g,
            &tr.head_pose,
            if tr.joints_rad.len() == g.joint_count() {
                &tr.joints_rad
            } else {
                psi
            },
        );
        TruthRecord {
            poses: Poses {
                head: tr.head_pose,
                tail: tr.tail_pose,
            },
            body: body_points(&chain),
            joints_rad: tr.joints_rad.clone(),
            grounded: tr.grounded.clone(),
            door_angle_rad: tr.door_angle_rad,
            passed: tr.passed,
            collisions: tr.collisions,
            slip_m_s: tr.slip_m_s,
            door_contact: tr.door_contact,
            hook_engaged: tr.hook_engaged,
            collision_onsets: tr
                .collision_log
                .iter()
                .filter(|c| c.time_s > t - state.params.t_s - 1e-9 && c.time_s <= t + 1e-9)
                .map(|c| crate::telemetry::record::CollisionNote {
                    time_s: c.time_s,
                    link: c.link,
                    with: match &c.with {
                        crate::backend::sim::Obstacle::Wall(w) => format!("wall {w}"),
                        crate::backend::sim::Obstacle::Link(k) => format!("link {k}"),
                    },
                    depth_m: c.depth_m,
                })
                .collect(),
        }
    });
    let vec =
        |v: Option<&crate::math::VecX>| v.map(|x| x.iter().copied().collect()).unwrap_or_default();
    let terms = step.map(|s| s.terms).unwrap_or_default();
    let rec = TickRecord {
        t,
        phase: state.phase.clone(),
        phase_t: state.phase_t_s,
        controller: controller.to_string(),
        mode: mode.to_string(),
        target: target.clone(),
        estimate: Poses {
            head: estimator.head_pose,
            tail: est_chain.tail_pose(),
        },
        estimate_body: body_points(&est_chain),
        joints_commanded: goals.to_vec(),
        joints_measured: psi.to_vec(),
        servo_goals_rad: sent.map(<[f64]>::to_vec).unwrap_or_default(),
        u_c: vec(step.map(|s| &s.u_c)),
        u_ker: vec(step.map(|s| &s.u_ker)),
        u: vec(step.map(|s| &s.u)),
        u_norm: step.map_or(0.0, |s| s.u_norm),
        limited: step.is_some_and(|s| s.limited),
        v: [terms.v1, terms.v2, terms.v3],
        v_weighted: [
            terms.v1 * state.params.w_v[0],
            terms.v2 * state.params.w_v[1],
            terms.v3 * state.params.w_v[2],
        ],
        selection,
        hook: match state.hook {
            HookState::Engaged => "engaged",
            HookState::Free => "free",
            HookState::Unknown => "unknown",
        }
        .to_string(),
        truth: truth_rec,
        events: std::mem::take(events),
    };
    w.write(&Line::Tick(Box::new(rec)))?;
    Ok(())
}

impl From<BackendError> for RuntimeError {
    fn from(e: BackendError) -> Self {
        RuntimeError::Setup {
            mission: String::new(),
            message: e.to_string(),
        }
    }
}
