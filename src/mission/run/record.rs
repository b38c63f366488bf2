//! The telemetry of a run: a [`TickRecorder`] owns the writer (or none) and takes one
//! [`TickInputs`] per control cycle, turning it into the schema's tick line.

use std::path::Path;

use crate::backend::Obstacle;
use crate::backend::{HookState, SimTruth};
use crate::control::estimator::Estimator;
use crate::control::joint_input::StepOutput;
use crate::kinematics::{Chain, Geometry, Mode};
use crate::mission::script::state::StateView;
use crate::telemetry::record::{
    CollisionNote, ForceRecord, Header, Line, Poses, SelectionRecord, Summary, TargetRecord,
    TickRecord, TruthRecord,
};
use crate::telemetry::{TelemetryWriter, TickObservers};

use super::{body_points, RuntimeError};

/// What one control cycle recorded: everything a tick line is made of.
pub(crate) struct TickInputs<'a> {
    /// The state the scripts saw (time, phase, hook, parameters).
    pub state: &'a StateView,
    pub estimator: &'a Estimator,
    pub geometry: &'a Geometry,
    /// The position goals commanded (rad).
    pub goals_rad: &'a [f64],
    /// The joints measured (rad), the lift tilt taken out.
    pub measured_rad: &'a [f64],
    pub mode: &'a Mode,
    /// The joint input's step, for a model phase.
    pub step: Option<&'a StepOutput>,
    pub selection: Option<SelectionRecord>,
    pub target: &'a TargetRecord,
    pub truth: Option<&'a SimTruth>,
    /// The goals the backend sent to its servos (rad), where it reports them.
    pub sent_rad: Option<&'a [f64]>,
    /// The controller's name (empty outside a phase).
    pub controller: &'a str,
    /// On the wall clock: the cycle's compute time (ms).
    pub compute_ms: Option<f64>,
    /// On the wall clock: the cycle's command went out after its due time.
    pub missed_deadline: bool,
}

/// The telemetry writer of a run, or none (no file asked for).
pub(crate) struct TickRecorder {
    writer: Option<TelemetryWriter>,
    /// Shown each record as it is made (progress bar, live view).
    observers: TickObservers,
}

impl TickRecorder {
    /// Creates the file with its header, or a recorder that writes nothing.
    /// The observers get the header now and every record after.
    pub(crate) fn create(
        path: Option<&Path>,
        header: &Header,
        observers: TickObservers,
    ) -> Result<Self, RuntimeError> {
        let writer = match path {
            Some(p) => Some(TelemetryWriter::create(p, header)?),
            None => None,
        };
        observers.header(header);
        Ok(TickRecorder { writer, observers })
    }

    /// Writes one tick line with the events of the cycle (taken; cleared without a file).
    pub(crate) fn record(
        &mut self,
        tick: TickInputs<'_>,
        events: &mut Vec<String>,
    ) -> Result<(), RuntimeError> {
        if self.writer.is_none() && self.observers.is_empty() {
            events.clear();
            return Ok(());
        }
        let rec = tick_record(&tick, std::mem::take(events));
        self.observers.tick(&rec);
        if let Some(w) = self.writer.as_mut() {
            w.write(&Line::Tick(Box::new(rec)))?;
        }
        Ok(())
    }

    /// Why the writer could not write its last line readably, once.
    pub(crate) fn take_unreadable(&mut self) -> Option<String> {
        self.writer
            .as_mut()
            .and_then(TelemetryWriter::take_unreadable)
    }

    /// Writes the summary line.
    pub(crate) fn summary(&mut self, summary: &Summary) -> Result<(), RuntimeError> {
        self.observers.summary(summary);
        if let Some(w) = self.writer.as_mut() {
            w.write(&Line::Summary(summary.clone()))?;
        }
        Ok(())
    }
}

fn tick_record(tick: &TickInputs<'_>, events: Vec<String>) -> TickRecord {
    let g = tick.geometry;
    let state = tick.state;
    let psi = tick.measured_rad;
    let est_chain = Chain::from_model(g, &tick.estimator.head_pose, &g.model_part(psi));
    let truth = tick.truth.map(|tr| truth_record(tr, g, psi, state));
    let vec =
        |v: Option<&crate::math::VecX>| v.map(|x| x.iter().copied().collect()).unwrap_or_default();
    let step = tick.step;
    let terms = step.map(|s| s.terms).unwrap_or_default();
    TickRecord {
        t: state.t_s,
        phase: state.phase.clone(),
        phase_t: state.phase_t_s,
        controller: tick.controller.to_string(),
        mode: tick.mode.to_string(),
        target: tick.target.clone(),
        estimate: Poses {
            head: tick.estimator.head_pose,
            tail: est_chain.tail_pose(),
        },
        estimate_body: body_points(&est_chain),
        joints_commanded: tick.goals_rad.to_vec(),
        joints_measured: psi.to_vec(),
        servo_goals_rad: tick.sent_rad.map(<[f64]>::to_vec).unwrap_or_default(),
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
        selection: tick.selection.clone(),
        compute_ms: tick.compute_ms,
        missed_deadline: tick.missed_deadline,
        hook: match state.hook {
            HookState::Engaged => "engaged",
            HookState::Free => "free",
            HookState::Unknown => "unknown",
        }
        .to_string(),
        truth,
        events,
    }
}

/// The simulator's truth of this cycle, with the collisions that began in it.
fn truth_record(tr: &SimTruth, g: &Geometry, psi: &[f64], state: &StateView) -> TruthRecord {
    let t = state.t_s;
    let joints = if tr.joints_rad.len() == g.joint_count() {
        &tr.joints_rad
    } else {
        psi
    };
    let chain = Chain::new(g, &tr.head_pose, joints);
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
        forces: tr.forces.as_ref().map(|f| ForceRecord {
            hook_pull_n: f.hook_pull_n,
            door_push_n: f.door_push_n,
            wheel_normal_n: f.wheel_normal_n.clone(),
            wheel_slip_m_s: f.wheel_slip_m_s.clone(),
            joint_torque_n_m: f.joint_torque_n_m.clone(),
        }),
        collision_onsets: tr
            .collision_log
            .iter()
            .filter(|c| c.time_s > t - state.params.t_s - 1e-9 && c.time_s <= t + 1e-9)
            .map(|c| CollisionNote {
                time_s: c.time_s,
                link: c.link,
                with: match &c.with {
                    Obstacle::Wall(w) => format!("wall {w}"),
                    Obstacle::Link(k) => format!("link {k}"),
                },
                depth_m: c.depth_m,
            })
            .collect(),
    }
}
