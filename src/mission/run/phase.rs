//! Step 3 of a control cycle: the phase in force and its transitions. A phase change runs
//! `on_exit` of the phase left, then `on_enter` of the next; the phase in force runs `on_tick`
//! once per cycle before its transitions are evaluated in order.

use super::blend::Blend;
use super::targets::{shape_curve, EntryState, TargetSampler};
use crate::control::shape::Curve as ShapeCurve;
use crate::kinematics::{Mode, ModelPhase};
use crate::mission::script::state::StateView;
use crate::mission::script::Slot;
use crate::mission::spec::{ControllerSpec, Next};
use crate::telemetry::record::PhaseSummary;

use super::outcome::EndReason;
use super::runner::{Runner, Sensed};
use super::Progress;

/// The phase in force and what it needs between ticks.
pub(super) struct ActivePhase {
    pub index: usize,
    /// Mission time the phase was entered at (s).
    pub entered_s: f64,
    pub sampler: TargetSampler,
    pub candidates: Vec<Mode>,
    pub model_phase: Option<ModelPhase>,
    pub shape: Option<ShapeCurve>,
    /// The ramp from the entry posture, for a phase that commands joint angles directly.
    pub blend: Blend,
}

impl Runner<'_> {
    /// Step 3: phase entry, `on_tick`, transitions; a button press switches one phase per cycle.
    pub(super) fn transitions(&mut self, sensed: &Sensed, state: &mut StateView) {
        self.host.begin_tick();
        if self.end.is_some() {
            return;
        }
        let mut hops = 0;
        loop {
            if let Some(index) = self.pending_phase.take() {
                if !self.switch_phase(index, sensed, state) {
                    return;
                }
            }
            let Some(a) = &self.active else { return };
            let index = a.index;
            state.phase = self.mission.phases[index].name.clone();
            state.phase_t_s = self.t - a.entered_s;
            if hops == 0 {
                if let Err(e) = self.host.run_hook(index, Slot::OnTick, state) {
                    self.end = Some(EndReason::Script(e));
                    return;
                }
            }
            match self.host.evaluate_transitions(index, state) {
                Err(e) => {
                    self.end = Some(EndReason::Script(e));
                    return;
                }
                Ok(None) => return,
                Ok(Some(next)) => {
                    if !self.take_transition(index, next, state) {
                        return;
                    }
                }
            }
            hops += 1;
            state.operator.buttons.clear();
            if hops > self.mission.phases.len() {
                self.end = Some(EndReason::TransitionLoop);
                return;
            }
        }
    }

    /// Closes the phase in force with the transition taken; false when the run ends with it.
    fn take_transition(&mut self, index: usize, next: Next, state: &StateView) -> bool {
        let exit = match &next {
            Next::Phase { name, .. } => format!("to {name}"),
            Next::Done => "done".into(),
            Next::Abort { reason } => format!("abort: {reason}"),
        };
        if let Some(p) = self.phases_done.last_mut() {
            p.exit = exit;
            p.end_s = self.t;
        }
        match next {
            Next::Phase { index, .. } => {
                self.pending_phase = Some(index);
                true
            }
            Next::Done => {
                self.end = Some(match self.host.run_hook(index, Slot::OnExit, state) {
                    Err(e) => EndReason::Script(e),
                    Ok(_) => EndReason::Done,
                });
                false
            }
            Next::Abort { reason } => {
                self.end = Some(EndReason::Transition { reason });
                false
            }
        }
    }

    /// Leaves the phase in force (`on_exit`) and enters phase `index` (`on_enter`); false when
    /// the run ends instead.
    fn switch_phase(&mut self, index: usize, sensed: &Sensed, state: &mut StateView) -> bool {
        let mission = self.mission;
        let t = self.t;
        if let Some(a) = &self.active {
            if let Some(p) = self.phases_done.last_mut() {
                p.end_s = t;
            }
            state.phase = mission.phases[a.index].name.clone();
            if let Err(e) = self.host.run_hook(a.index, Slot::OnExit, state) {
                self.end = Some(EndReason::Script(e));
                return false;
            }
        }
        let phase = &mission.phases[index];
        let psi = &sensed.psi;
        let entry = EntryState {
            head: self.estimator.head_pose,
            tail: sensed.tail_est,
            joints_rad: psi.clone(),
            link_length_m: self.g.link_length_m,
        };
        let Some(sampler) = TargetSampler::new(mission, index, entry) else {
            self.end = Some(EndReason::NoPhase { index });
            return false;
        };
        let model_phase = phase.controller.model_phase();
        let candidates = match (&phase.controller, model_phase) {
            (
                ControllerSpec::HeadPose { modes, .. } | ControllerSpec::TwoPoint { modes, .. },
                Some(mp),
            ) => modes.resolve(self.robot, mp).unwrap_or_default(),
            _ => Vec::new(),
        };
        if model_phase.is_some() && candidates.is_empty() {
            self.end = Some(EndReason::NoPhaseCandidates {
                phase: phase.name.clone(),
            });
            return false;
        }
        let shape = match &phase.controller {
            ControllerSpec::ShapeFit { curve, .. } => {
                Some(shape_curve(curve, psi, self.g.link_length_m))
            }
            _ => None,
        };
        self.controller.reset();
        self.goals = psi.clone();
        self.active = Some(ActivePhase {
            index,
            entered_s: t,
            sampler,
            candidates,
            model_phase,
            shape,
            blend: Blend::new(psi, self.params.blend_in_s),
        });
        self.phases_done.push(PhaseSummary {
            name: phase.name.clone(),
            start_s: t,
            end_s: t,
            exit: "running".into(),
        });
        self.events.push(format!("enter phase {}", phase.name));
        (self.progress)(&Progress::PhaseEntered {
            name: phase.name.clone(),
            t_s: t,
        });
        state.phase = phase.name.clone();
        state.phase_t_s = 0.0;
        if let Err(e) = self.host.run_hook(index, Slot::OnEnter, state) {
            self.end = Some(EndReason::Script(e));
            return false;
        }
        true
    }
}
