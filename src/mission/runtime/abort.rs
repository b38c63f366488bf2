//! The default `on_abort`: lowering a raised head so the robot rests on all its wheels.

use crate::backend::{Backend, Command};
use crate::control::estimator::Estimator;
use crate::control::ControlParams;
use crate::kinematics::{Geometry, Mode};
use crate::mission::StateView;
use crate::telemetry::record::TargetRecord;

use super::record::{TickInputs, TickRecorder};
use super::{RuntimeError, LOWER_HEAD_S};

/// What lowering the head after an abort needs from the run.
pub(super) struct Lowering<'a> {
    pub g: &'a Geometry,
    /// The control cycle (s).
    pub t_s: f64,
    /// The first-link tilt the lift mapping added for the last command (rad).
    pub last_tilt_rad: f64,
    pub params: &'a ControlParams,
    pub recorder: &'a mut TickRecorder,
    pub estimator: &'a Estimator,
}

/// Moves the head-part pitch joints to 0 over [`LOWER_HEAD_S`] (minimum jerk) with every wheel
/// down, holding every other joint, and writes a telemetry line per cycle (phase `abort`).
/// Returns the number of cycles (0 when the head was not raised).
pub(super) fn lower_head(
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
            },
            events,
        )?;
    }
    Ok(cycles)
}
