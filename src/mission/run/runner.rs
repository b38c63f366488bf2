//! The [`Runner`]: the state of a run between control cycles, and each cycle as its steps in
//! the order the data flows: read the backend → estimate → transitions → targets → controller
//! → command → record.

use super::targets::TargetSample;
use crate::backend::{Backend, BackendError, Command, SimTruth};
use crate::control::estimator::Estimator;
use crate::control::joint_input::StepOutput;
use crate::control::{ControlParams, Controller, EstimateSource};
use crate::kinematics::{head_pose_for_base, Geometry, Mode, ModelPhase};
use crate::mission::compile::reach::Reach;
use crate::mission::script::state::StateView;
use crate::mission::script::{ScriptHost, ScriptLimits};
use crate::mission::spec::{FramePose, Mission};
use crate::robot::Robot;
use crate::telemetry::record::{Header, PhaseSummary, TargetRecord};
use std::collections::{BTreeMap, BTreeSet};

use super::clock::{Clock, CycleTiming};
use super::control_step::Control;
use super::outcome::EndReason;
use super::phase::ActivePhase;
use super::record::{TickInputs, TickRecorder};
use super::stats::Stats;
use super::{robot_info, Progress, RunSetup, RuntimeError, SetupError};

/// What the backend measured this cycle.
pub(super) struct Sensed {
    /// All joints (rad), the lift mapping's first-link tilt taken out.
    pub psi: Vec<f64>,
    /// The model part of `psi`.
    pub psi_model: Vec<f64>,
    /// The estimated tail pose `[x, y, Y]` (m, rad).
    pub tail_est: [f64; 3],
    /// The estimated body points (m): head tip, every joint, tail tip.
    pub body_est: Vec<[f64; 3]>,
    pub truth: Option<SimTruth>,
}

/// A run between its control cycles.
pub(super) struct Runner<'a> {
    pub(super) mission: &'a Mission,
    pub(super) robot: &'a Robot,
    pub(super) backend: &'a mut dyn Backend,
    pub(super) setup: RunSetup,
    pub(super) progress: &'a mut dyn FnMut(&Progress),
    pub(super) g: Geometry,
    pub(super) params: ControlParams,
    pub(super) frames: BTreeMap<String, FramePose>,
    /// The frames as the scripts see them: `[x, y, z, yaw]` (m, rad).
    pub(super) frame_poses: BTreeMap<String, [f64; 4]>,
    pub(super) host: ScriptHost,
    pub(super) recorder: TickRecorder,
    pub(super) estimator: Estimator,
    pub(super) controller: Controller,
    pub(super) all_grounded: Mode,
    /// The joint limits (rad).
    pub(super) limits: Vec<f64>,
    /// The position goals (rad).
    pub(super) goals: Vec<f64>,
    /// The joints read last (rad), for a tick record when a read fails.
    pub(super) last_psi: Vec<f64>,
    pub(super) stats: Stats,
    pub(super) phases_done: Vec<PhaseSummary>,
    /// The last step of the joint input, while a model phase is in force.
    pub(super) last: Option<StepOutput>,
    pub(super) last_mode: Mode,
    /// The first-link tilt the lift mapping added for the last command (rad).
    pub(super) last_tilt_rad: f64,
    pub(super) held_before: BTreeSet<String>,
    pub(super) prev_psi_model: Option<Vec<f64>>,
    /// Mission time (s).
    pub(super) t: f64,
    /// Simulated time or the wall clock (`RunSetup::realtime`): the run's one clock.
    pub(super) clock: Clock,
    pub(super) events: Vec<String>,
    pub(super) end: Option<EndReason>,
    pub(super) active: Option<ActivePhase>,
    pub(super) pending_phase: Option<usize>,
    pub(super) tick_index: u64,
}

impl<'a> Runner<'a> {
    /// Checks the setup, creates the telemetry file and enables the backend.
    pub(super) fn new(
        mission: &'a Mission,
        robot: &'a Robot,
        backend: &'a mut dyn Backend,
        setup: RunSetup,
        progress: &'a mut dyn FnMut(&Progress),
    ) -> Result<Self, RuntimeError> {
        let setup_err = |cause: SetupError| RuntimeError::Setup {
            mission: mission.name.clone(),
            cause,
        };
        let g = Geometry::of(robot);
        let params = mission.params.clone();
        params.validate().map_err(|e| setup_err(e.into()))?;
        let frames = mission
            .resolve_frames(&setup.world_frames)
            .map_err(|f| setup_err(f.into()))?;
        let start_joints = setup
            .start
            .joints_for(robot)
            .map_err(|e| setup_err(SetupError::StartPosture(e)))?;
        let frame_poses = frames
            .iter()
            .map(|(k, f)| (k.clone(), [f.x_m, f.y_m, f.z_m, f.yaw_rad]))
            .collect();
        let host = ScriptHost::with_functions(mission, ScriptLimits::default(), &setup.functions)
            .map_err(|errs| setup_err(SetupError::Scripts(errs)))?;
        let header = Header {
            schema_version: crate::telemetry::record::SCHEMA_VERSION,
            mission: mission.name.clone(),
            backend: backend.name().to_string(),
            robot: robot_info(robot, mission),
            world: setup.world_info.clone(),
            t_s: params.t_s,
            w_v: params.w_v,
            phases: mission.phases.iter().map(|p| p.name.clone()).collect(),
            forces: backend.reports_forces(),
        };
        let recorder = TickRecorder::create(
            setup.telemetry_path.as_deref(),
            &header,
            setup.observers.clone(),
        )?;
        backend.enable().map_err(|source| {
            setup_err(SetupError::Enable {
                name: backend.name().to_string(),
                source,
            })
        })?;

        let start = &setup.start;
        let head0 = head_pose_for_base(
            &g,
            start.base_x_m,
            start.base_y_m,
            start.base_yaw_rad,
            &start_joints,
        );
        let estimator = Estimator::new(&g, head0, setup.estimate_source);
        let controller = Controller::new(&g, params.clone());
        let all_grounded = Mode::all_grounded(g.n);
        let limits = (1..=g.joint_count())
            .map(|k| robot.joint_limit_rad(k))
            .collect();
        Ok(Runner {
            mission,
            robot,
            goals: start_joints.clone(),
            last_psi: start_joints,
            backend,
            progress,
            g,
            params,
            frames,
            frame_poses,
            host,
            recorder,
            estimator,
            controller,
            last_mode: all_grounded.clone(),
            all_grounded,
            limits,
            stats: Stats::new(Reach::of(robot)),
            phases_done: Vec::new(),
            last: None,
            last_tilt_rad: 0.0,
            held_before: BTreeSet::new(),
            prev_psi_model: None,
            t: 0.0,
            clock: Clock::new(setup.realtime),
            events: Vec::new(),
            end: None,
            active: None,
            pending_phase: Some(0),
            tick_index: 0,
            setup,
        })
    }

    /// Whether the run has ended.
    pub(super) fn ended(&self) -> bool {
        self.end.is_some()
    }

    /// One control cycle. A step that ends the run sets [`Runner::end`] and cuts the cycle
    /// short where the run cannot go on.
    pub(super) fn cycle(&mut self) -> Result<(), RuntimeError> {
        self.clock.begin_cycle();
        let Some(psi) = self.read_backend()? else {
            return Ok(());
        };
        let sensed = self.estimate(psi);
        let mut state = self.state_view(&sensed);
        self.transitions(&sensed, &mut state);
        for m in self.host.take_log() {
            let message = format!("log: {m}");
            (self.progress)(&Progress::Event {
                t_s: self.t,
                message: message.clone(),
            });
            self.events.push(message);
        }
        if self.t >= self.setup.time_limit_s && self.end.is_none() {
            self.end = Some(EndReason::TimeLimit {
                limit_s: self.setup.time_limit_s,
            });
        }
        if self.end.is_some() || self.active.is_none() {
            self.record_idle(&state, &sensed.psi, sensed.truth.as_ref())?;
            self.end.get_or_insert(EndReason::Stopped);
            return Ok(());
        }
        let Some(sample) = self.targets(&state) else {
            return Ok(());
        };
        self.stats.at(state.t_s, &state.phase);
        self.stats.note_targets(
            sample.head.as_ref().map(|h| &h.0),
            sample.tail.as_ref().map(|t| &t.0),
        );
        let Some(control) = self.control(&sensed, &state, &sample) else {
            return Ok(());
        };
        self.command(&control.mode);
        let timing = self.clock.timing(self.tick_index, self.params.t_s);
        if let Some(late) = timing.filter(|t| t.missed_deadline) {
            self.events.push(format!(
                "missed deadline: the cycle's command went out {:.1} ms after its due time",
                late.late_ms
            ));
        }
        self.stats.observe(
            &sensed.psi,
            &self.limits,
            sensed.truth.as_ref(),
            &self.estimator,
        );
        self.stats.observe_timing(timing);
        self.record(&state, &sensed, &control, timing)?;
        self.next_cycle(control.step);
        Ok(())
    }

    /// Step 1: reads the backend: the measured joints with the lift tilt taken out, and its faults.
    fn read_backend(&mut self) -> Result<Option<Vec<f64>>, RuntimeError> {
        let reading = match self.backend.read_joints() {
            Ok(r) => r,
            Err(e) => {
                self.read_failed(e)?;
                return Ok(None);
            }
        };
        let faults = self.backend.take_faults();
        if let Some(f) = faults.first() {
            self.end = Some(EndReason::Fault {
                message: f.to_string(),
            });
            self.events
                .extend(faults.iter().map(|f| format!("fault: {f}")));
        }
        // The backend realises the mode by the lift mapping, which adds the first-link tilt to
        // joint 2n_h+2 (backend::lift); the controller's joint is the angle without it, so the
        // model sees the head part where it is while the tilted base lifts wheel n_h+2.
        let mut psi = reading.positions_rad;
        if let Some(p) = psi.get_mut(2 * self.g.n_h + 1) {
            *p -= self.last_tilt_rad;
        }
        if psi.len() != self.g.joint_count() {
            self.end = Some(EndReason::BackendJoints {
                got: psi.len(),
                expected: self.g.joint_count(),
            });
            return Ok(None);
        }
        self.last_psi.clone_from(&psi);
        Ok(Some(psi))
    }

    /// A failed read: the fault is an event of this tick, written before the abort path runs.
    fn read_failed(&mut self, e: BackendError) -> Result<(), RuntimeError> {
        self.events.push(format!("fault: {e}"));
        let t = self.t;
        let active = self.active.as_ref();
        let state = StateView {
            t_s: t,
            phase_t_s: active.map_or(0.0, |a| t - a.entered_s),
            phase: active
                .map(|a| self.mission.phases[a.index].name.clone())
                .unwrap_or_default(),
            joints_rad: self.last_psi.clone(),
            mode: self.last_mode.to_string(),
            params: self.params.clone(),
            ..Default::default()
        };
        let truth = self.backend.sim_truth();
        self.recorder.record(
            TickInputs {
                state: &state,
                estimator: &self.estimator,
                geometry: &self.g,
                goals_rad: &self.goals,
                measured_rad: &self.last_psi,
                mode: &self.last_mode,
                step: None,
                selection: None,
                target: &TargetRecord::default(),
                truth: truth.as_ref(),
                sent_rad: self.backend.sent_goals_rad(),
                controller: "",
                compute_ms: None,
                missed_deadline: false,
            },
            &mut self.events,
        )?;
        self.end = Some(EndReason::Backend {
            message: e.to_string(),
        });
        Ok(())
    }

    /// Step 2: updates the estimate (the commanded input was integrated when it was commanded;
    /// measured joint motion and the non-model phases integrate here).
    fn estimate(&mut self, psi: Vec<f64>) -> Sensed {
        let psi_model = self.g.model_part(&psi);
        if let Some(prev) = &self.prev_psi_model {
            let model_phase = self.active.as_ref().and_then(|a| a.model_phase);
            match (model_phase, self.setup.estimate_source) {
                (Some(mp), EstimateSource::Measured) => {
                    self.estimator
                        .advance_with_joints(prev, &psi_model, &self.last_mode, mp)
                }
                (None, _) => self.estimator.advance_with_joints(
                    prev,
                    &psi_model,
                    &self.all_grounded,
                    ModelPhase::HeadPose,
                ),
                _ => {}
            }
        }
        if let Some(e) = self.estimator.take_fault() {
            self.events.push(format!("fault: estimator: {e}"));
            self.end.get_or_insert(EndReason::Estimator {
                message: e.to_string(),
            });
        }
        self.prev_psi_model = Some(psi_model.clone());
        let chain = self.estimator.chain(&psi_model);
        Sensed {
            psi,
            psi_model,
            tail_est: chain.tail_pose(),
            body_est: chain.body_points(),
            truth: self.backend.sim_truth(),
        }
    }

    /// The state the scripts see this cycle, with the operator's input sampled. Buttons act on
    /// their press: the state lists a button in the cycle it goes down, so a held button
    /// switches one phase, not every phase whose transition names it.
    fn state_view(&mut self, sensed: &Sensed) -> StateView {
        let t = self.t;
        let held = self
            .setup
            .operator
            .as_mut()
            .map(|o| o.sample(t))
            .unwrap_or_default();
        if let Some(reason) = self
            .setup
            .operator
            .as_mut()
            .and_then(|o| o.abort_requested())
        {
            self.end.get_or_insert(EndReason::Operator { reason });
        }
        let mut operator = held.clone();
        operator.buttons.retain(|b| !self.held_before.contains(b));
        self.held_before = held.buttons;
        StateView {
            t_s: t,
            phase_t_s: 0.0,
            phase: String::new(),
            head: self.estimator.head_pose,
            tail: sensed.tail_est,
            body: sensed.body_est.clone(),
            joints_rad: sensed.psi.clone(),
            mode: self.last_mode.to_string(),
            v: self
                .last
                .as_ref()
                .map(|s| [s.terms.v1, s.terms.v2, s.terms.v3])
                .unwrap_or_default(),
            limited: self.last.as_ref().is_some_and(|s| s.limited),
            hook: self.backend.hook_state(),
            operator,
            params: self.params.clone(),
            sim_truth: sensed.truth.clone(),
            frames: self.frame_poses.clone(),
        }
    }

    /// The tick line of a cycle that ends the run before its controller step.
    fn record_idle(
        &mut self,
        state: &StateView,
        psi: &[f64],
        truth: Option<&SimTruth>,
    ) -> Result<(), RuntimeError> {
        self.recorder.record(
            TickInputs {
                state,
                estimator: &self.estimator,
                geometry: &self.g,
                goals_rad: &self.goals,
                measured_rad: psi,
                mode: &self.last_mode,
                step: None,
                selection: None,
                target: &TargetRecord::default(),
                truth,
                sent_rad: self.backend.sent_goals_rad(),
                controller: "",
                compute_ms: None,
                missed_deadline: false,
            },
            &mut self.events,
        )
    }

    /// Step 4: samples the phase's targets.
    fn targets(&mut self, state: &StateView) -> Option<TargetSample> {
        let a = self.active.as_mut()?;
        let phase_t = self.t - a.entered_s;
        match a
            .sampler
            .sample(phase_t, state, &self.frames, &mut self.host)
        {
            Ok(s) => Some(s),
            Err(e) => {
                self.end = Some(EndReason::Target {
                    message: e.to_string(),
                });
                None
            }
        }
    }

    /// Step 6: commands the backend and lets `t_s` pass; faults it raises belong to this tick.
    fn command(&mut self, mode: &Mode) {
        let sent = self.backend.command(Command {
            goals_rad: &self.goals,
            mode,
        });
        // The tilt the backend's lift mapping added to joint 2n_h+2 for this command; solved
        // here only for a backend that does not report it (or a command that failed).
        self.last_tilt_rad = match (&sent, self.backend.lift_tilt_rad()) {
            (Ok(()), Some(tilt_rad)) => tilt_rad,
            _ => crate::backend::lift::apply(self.robot, mode, &mut self.goals.clone()),
        };
        let t_s = self.params.t_s;
        if let Err(e) = sent.and_then(|_| self.backend.advance(t_s)) {
            self.events.push(format!("fault: {e}"));
            self.end = Some(EndReason::Backend {
                message: e.to_string(),
            });
        }
        let late = self.backend.take_faults();
        if let Some(f) = late.first() {
            self.end.get_or_insert(EndReason::Fault {
                message: f.to_string(),
            });
            self.events
                .extend(late.iter().map(|f| format!("fault: {f}")));
        }
    }

    /// Step 7: writes the cycle's tick line.
    fn record(
        &mut self,
        state: &StateView,
        sensed: &Sensed,
        control: &Control,
        timing: Option<CycleTiming>,
    ) -> Result<(), RuntimeError> {
        let controller = self
            .active
            .as_ref()
            .map_or("", |a| self.mission.phases[a.index].controller.name());
        self.recorder.record(
            TickInputs {
                state,
                estimator: &self.estimator,
                geometry: &self.g,
                goals_rad: &self.goals,
                measured_rad: &sensed.psi,
                mode: &control.mode,
                step: control.step.as_ref(),
                selection: control.selection.clone(),
                target: &control.target,
                truth: sensed.truth.as_ref(),
                sent_rad: self.backend.sent_goals_rad(),
                controller,
                compute_ms: timing.map(|t| t.compute_ms),
                missed_deadline: timing.is_some_and(|t| t.missed_deadline),
            },
            &mut self.events,
        )?;
        if let Some(reason) = self.recorder.take_unreadable() {
            self.end.get_or_insert(EndReason::Telemetry { reason });
        }
        Ok(())
    }

    /// Advances mission time by `t_s`; on the wall clock, sleeps to the cycle's due time first
    /// (a cycle past it was counted as a missed deadline when it commanded).
    fn next_cycle(&mut self, step: Option<StepOutput>) {
        let model_phase = self.active.as_ref().and_then(|a| a.model_phase);
        self.last = if model_phase.is_some() {
            step.or(self.last.take())
        } else {
            None
        };
        let t_s = self.params.t_s;
        self.clock.wait_for_cycle_end(self.tick_index, t_s);
        self.tick_index += 1;
        self.t = self.tick_index as f64 * t_s;
    }
}

#[cfg(test)]
#[path = "runner_tests.rs"]
mod tests;
