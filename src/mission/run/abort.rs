//! The end of a run: the abort path (the phase's `on_abort` hook, or the default one lowering a
//! raised head so the robot rests on all its wheels), the backend stopped, the summary written.

use crate::backend::{Backend, Command, SimTruth};
use crate::control::estimator::Estimator;
use crate::control::ControlParams;
use crate::kinematics::{Geometry, Mode};
use crate::mission::script::state::StateView;
use crate::mission::script::Slot;
use crate::mission::spec::{min_jerk, Outcome};
use crate::telemetry::record::{Summary, TargetRecord};

use super::clock::Clock;
use super::outcome::{outcome_str, EndReason};
use super::record::{TickInputs, TickRecorder};
use super::runner::Runner;
use super::{Progress, RuntimeError, LOWER_HEAD_S};

impl Runner<'_> {
    /// The end of the run: the abort path if it aborted, the backend stopped, the summary
    /// written.
    pub(super) fn finish(mut self) -> Result<Summary, RuntimeError> {
        let reason = self.end.take().unwrap_or(EndReason::Stopped);
        let outcome = reason.outcome();
        let reason_text = reason.to_string();
        if outcome == Outcome::Aborted {
            self.abort(&reason, &reason_text);
        }
        // "Through the door" only means something in a world with a door.
        let truth = self.backend.sim_truth();
        let sim_passed = truth
            .as_ref()
            .filter(|t| t.door_angle_rad.is_some())
            .map(|t| t.passed);
        let diagnosis = truth.as_ref().map(SimTruth::diagnosis).unwrap_or_default();
        if let Err(e) = self.backend.stop() {
            self.events.push(format!("stop failed: {e}"));
        }
        (self.progress)(&Progress::Event {
            t_s: self.t,
            message: format!("{}: {reason_text}", outcome_str(outcome)),
        });
        let summary = self.stats.summary(
            outcome,
            reason_text,
            self.t,
            self.phases_done,
            sim_passed,
            diagnosis,
        );
        self.recorder.summary(&summary)?;
        Ok(summary)
    }

    /// The abort path: the phase's `on_abort` hook, the phase closed, and the default
    /// `on_abort` (a phase without its own) lowering a raised head while the backend answers.
    fn abort(&mut self, reason: &EndReason, reason_text: &str) {
        if let Some(a) = &self.active {
            let state = StateView {
                t_s: self.t,
                phase: self.mission.phases[a.index].name.clone(),
                ..Default::default()
            };
            if let Err(e) = self.host.run_hook(a.index, Slot::OnAbort, &state) {
                self.events
                    .push(format!("on_abort failed: {}", e.message()));
            }
        }
        if let Some(p) = self.phases_done.last_mut() {
            if p.exit == "running" {
                p.exit = format!("abort: {reason_text}");
            }
            p.end_s = self.t;
        }
        let default_abort = self
            .active
            .as_ref()
            .is_some_and(|a| self.mission.phases[a.index].hooks.on_abort.is_none());
        if !default_abort || reason.backend_lost() {
            return;
        }
        self.events
            .push("on_abort (default): lowering a raised head".into());
        let mut lowering = Lowering {
            g: &self.g,
            t_s: self.params.t_s,
            last_tilt_rad: self.last_tilt_rad,
            params: &self.params,
            recorder: &mut self.recorder,
            estimator: &self.estimator,
            clock: &self.clock,
            tick_index: self.tick_index,
        };
        match lower_head(&mut lowering, self.backend, &mut self.t, &mut self.events) {
            Ok(0) => {}
            Ok(cycles) => self.events.push(format!(
                "on_abort (default): lowered the head in {cycles} cycles"
            )),
            Err(e) => self
                .events
                .push(format!("on_abort (default): could not lower the head: {e}")),
        }
    }
}

/// What lowering the head after an abort needs from the run.
struct Lowering<'a> {
    pub g: &'a Geometry,
    /// The control cycle (s).
    pub t_s: f64,
    /// The first-link tilt the lift mapping added for the last command (rad).
    pub last_tilt_rad: f64,
    pub params: &'a ControlParams,
    pub recorder: &'a mut TickRecorder,
    pub estimator: &'a Estimator,
    /// The run's clock: on the wall clock the lowering's cycles are paced at `t_s` like the
    /// run's own.
    pub clock: &'a Clock,
    /// The cycle the run ended in (it commanded nothing): the lowering's first cycle takes its
    /// place, so lowering cycle `i` (from 1) is the run's cycle `tick_index + i − 1`.
    pub tick_index: u64,
}

/// Moves the head-part pitch joints to 0 over [`LOWER_HEAD_S`] (minimum jerk) with every wheel
/// down, holding every other joint, and writes a telemetry line per cycle (phase `abort`); on
/// the wall clock each cycle ends at its due time, as the run's cycles do. Returns the number
/// of cycles (0 when the head was not raised).
fn lower_head(
    cx: &mut Lowering<'_>,
    backend: &mut dyn Backend,
    t: &mut f64,
    events: &mut Vec<String>,
) -> Result<usize, RuntimeError> {
    let g = cx.g;
    let mut from = backend.read_joints()?.positions_rad;
    if from.len() != g.joint_count() {
        return Ok(0);
    }
    from[2 * g.n_h + 1] -= cx.last_tilt_rad;
    let head_pitch: Vec<usize> = (2..=2 * g.n_h + 2).step_by(2).collect();
    if head_pitch.iter().all(|k| from[k - 1].abs() < 0.02) {
        return Ok(0);
    }
    let mode = Mode::all_grounded(g.n);
    let cycles = (LOWER_HEAD_S / cx.t_s).ceil() as usize;
    let start_s = *t;
    for i in 1..=cycles {
        let s = min_jerk(i as f64 / cycles as f64).0;
        let mut goals = from.clone();
        for k in &head_pitch {
            goals[k - 1] = from[k - 1] * (1.0 - s);
        }
        backend.command(Command {
            goals_rad: &goals,
            mode: &mode,
        })?;
        backend.advance(cx.t_s)?;
        cx.clock
            .wait_for_cycle_end(cx.tick_index + (i - 1) as u64, cx.t_s);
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
        cx.recorder.record(
            TickInputs {
                state: &state,
                estimator: cx.estimator,
                geometry: g,
                goals_rad: &goals,
                measured_rad: &psi,
                mode: &mode,
                step: None,
                selection: None,
                target: &TargetRecord::default(),
                truth: truth.as_ref(),
                sent_rad: backend.sent_goals_rad(),
                controller: "lower_head",
                compute_ms: None,
                missed_deadline: false,
            },
            events,
        )?;
    }
    Ok(cycles)
}
