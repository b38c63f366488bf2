//! The controller of Fig. 6 for the model-based phases: mode selection every `t_σ`, then the
//! joint input of the selected mode every `t_s`.

use crate::control::joint_input::{JointInput, ModelState, StepOutput, Target};
use crate::control::params::ControlParams;
use crate::control::selection::{ModeSelector, Selection};
use crate::kinematics::{Geometry, Mode, ModelPhase};

/// One tick's result.
#[derive(Debug, Clone)]
pub struct Tick {
    /// The mode used this tick.
    pub mode: Mode,
    /// Present when a selection ran this tick.
    pub selection: Option<Selection>,
    pub step: StepOutput,
}

/// Mode selection (Eq. 18–21) plus joint input (Eq. 12–14, 22), ticked once per control cycle.
#[derive(Debug, Clone)]
pub struct Controller {
    pub params: ControlParams,
    selector: ModeSelector,
    joint_input: JointInput,
    mode: Option<Mode>,
    cycles_since_selection: usize,
}

impl Controller {
    pub fn new(geometry: &Geometry, params: ControlParams) -> Self {
        Controller {
            params,
            selector: ModeSelector::new(geometry),
            joint_input: JointInput::new(geometry),
            mode: None,
            cycles_since_selection: 0,
        }
    }

    /// Forgets the current mode, so the next tick selects again (e.g. on entering a phase).
    pub fn reset(&mut self) {
        self.mode = None;
        self.cycles_since_selection = 0;
    }

    /// The mode in use, if any.
    pub fn mode(&self) -> Option<&Mode> {
        self.mode.as_ref()
    }

    /// Whether the next [`tick`](Self::tick) selects a mode: no mode is set yet (a phase was
    /// just entered) or `t_σ` has passed since the last selection, counted from the phase's
    /// entry. The caller samples the targets over the coming `t_σ` exactly when this holds;
    /// this is the one place that decides the selection cadence.
    pub fn selection_due(&self) -> bool {
        self.mode.is_none() || self.cycles_since_selection >= self.params.cycles_per_selection()
    }

    /// One control cycle: select a mode if `t_σ` has passed (or none is set), then compute the
    /// input. `targets[s]` is the target `s·t_s` from now: `targets[0]` is this tick's target,
    /// and a selection uses one entry per cycle of the coming period (a shorter slice repeats
    /// its last entry). Returns `None` for an empty candidate list or no target.
    pub fn tick(
        &mut self,
        candidates: &[Mode],
        state: &ModelState,
        phase: ModelPhase,
        targets: &[Target],
    ) -> Option<Tick> {
        let now = targets.first()?;
        let mut selection = None;
        if self.selection_due() {
            let s = if candidates.len() == 1 {
                None
            } else {
                self.selector
                    .select(candidates, state, phase, targets, &self.params)
            };
            self.mode = Some(
                s.as_ref()
                    .map(|s| s.mode.clone())
                    .or_else(|| candidates.first().cloned())?,
            );
            selection = s;
            self.cycles_since_selection = 0;
        }
        self.cycles_since_selection += 1;
        let mode = self.mode.clone()?;
        let step = self
            .joint_input
            .step(state, &mode, phase, now, &self.params);
        Some(Tick {
            mode,
            selection,
            step,
        })
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::control::joint_input::integrate;
    use crate::kinematics::tests::check_value_posture;

    #[test]
    fn selects_every_t_sigma() {
        let (g, p, psi) = check_value_posture();
        let params = ControlParams {
            t_sigma_s: 0.3,
            parallel: false,
            ..Default::default()
        };
        let mut c = Controller::new(&g, params.clone());
        let set: Vec<Mode> = ["LLGGGLGGLLGGLLG", "LLGGLGLGLGLGLGG"]
            .iter()
            .map(|s| s.parse().unwrap())
            .collect();
        let mut state = ModelState { head_pose: p, psi };
        let mut selected_at = Vec::new();
        for k in 0..7 {
            let hold = [Target::hold(&state.head_pose)];
            let t = c.tick(&set, &state, ModelPhase::HeadPose, &hold).unwrap();
            if t.selection.is_some() {
                selected_at.push(k);
            }
            integrate(&mut state, &t.step, params.t_s);
        }
        assert_eq!(selected_at, vec![0, 3, 6]);
    }
}
