//! Step 5 of a control cycle: the controller step. A model phase steps the joint input
//! (Eq. 12–14, 22) with mode selection every `t_σ` over the targets of the coming selection
//! period; shape fitting, joint interpolation and hold take their goals from the target
//! directly. The goals end clamped to the joint limits.

use super::targets::TargetSample;
use crate::control::joint_input::{ModelState, StepOutput, Target};
use crate::control::{EstimateSource, SelectionStart, TickOutcome};
use crate::kinematics::{Mode, ModelPhase};
use crate::mission::script::state::StateView;
use crate::mission::spec::{ControllerSpec, TrajectoryKind};
use crate::telemetry::record::{ScoreRecord, SelectionRecord, TargetRecord};

use super::outcome::EndReason;
use super::runner::{Runner, Sensed};

/// What the controller step decided this cycle.
pub(super) struct Control {
    pub mode: Mode,
    pub step: Option<StepOutput>,
    pub selection: Option<SelectionRecord>,
    pub target: TargetRecord,
}

impl Runner<'_> {
    /// Step 5: the controller step: the joint input of a model phase, or the direct goals of the
    /// others; the goals clamped to the joint limits.
    pub(super) fn control(
        &mut self,
        sensed: &Sensed,
        state: &StateView,
        sample: &TargetSample,
    ) -> Option<Control> {
        let model_phase = self.active.as_ref()?.model_phase;
        let mut target = TargetRecord {
            head: sample.head.map(|h| h.0),
            tail: sample.tail.map(|t| t.0),
            s_h_m: sample.curve_s_m,
        };
        let (mode, step, selection) = match (model_phase, &sample.head) {
            (Some(mp), Some(_)) => self.model_step(mp, sample, &sensed.psi_model, state)?,
            _ => (self.direct_step(sample, &mut target), None, None),
        };
        for (goal, lim) in self.goals.iter_mut().zip(&self.limits) {
            *goal = goal.clamp(-lim, *lim);
        }
        let mode_str = mode.to_string();
        if self
            .stats
            .last_mode
            .as_ref()
            .is_some_and(|m| *m != mode_str)
            && model_phase.is_some()
        {
            self.stats.mode_switches += 1;
        }
        self.stats.last_mode = Some(mode_str);
        self.last_mode = mode.clone();
        Some(Control {
            mode,
            step,
            selection,
            target,
        })
    }

    /// The joint input (Eq. 12–14, 22) with mode selection every `t_σ` (started one cycle
    /// ahead, `control::controller`); `goal += u·t_s` over the model joints. While the phase's
    /// first selection runs on the wall clock, the goals hold.
    fn model_step(
        &mut self,
        mp: ModelPhase,
        sample: &TargetSample,
        psi_model: &[f64],
        state: &StateView,
    ) -> Option<(Mode, Option<StepOutput>, Option<SelectionRecord>)> {
        let wait = self.clock.selection_wait();
        let candidates = &self.active.as_ref()?.candidates;
        self.controller.collect(candidates, wait);
        let start = self.controller.selection_start(candidates.len());
        let ahead = self.targets_ahead(sample, state, start)?;
        let a = self.active.as_ref()?;
        let state_m = ModelState {
            head_pose: self.estimator.head_pose,
            psi: psi_model.to_vec(),
        };
        let tick = match self
            .controller
            .tick(&a.candidates, &state_m, mp, &ahead, wait)
        {
            Some(TickOutcome::Step(tick)) => tick,
            Some(TickOutcome::Waiting) => return Some((self.last_mode.clone(), None, None)),
            None => {
                self.end = Some(EndReason::NoCandidates);
                return None;
            }
        };
        if tick.selection_late_cycles > 0 {
            self.events.push(format!(
                "selection late: taken {} cycles after its boundary",
                tick.selection_late_cycles
            ));
        }
        let selection = tick.selection.as_ref().map(|sel| SelectionRecord {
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
        let t_s = self.params.t_s;
        for (j, k) in self.g.model_joints().into_iter().enumerate() {
            self.goals[k - 1] += tick.step.u[j] * t_s;
        }
        if self.setup.estimate_source == EstimateSource::Commanded {
            self.estimator
                .advance_with_rate(&tick.step.w_rate[..6], t_s);
        }
        if tick.step.limited {
            self.stats.limit_trips += 1;
        }
        // The step already held still (u = 0); a factorisation that did not converge stops the
        // mission as a fault of this tick.
        if let Some(f) = tick.step.fault {
            self.events.push(format!("fault: controller: {f}"));
            self.end.get_or_insert(EndReason::Controller {
                message: f.to_string(),
            });
        }
        self.stats
            .note_terms(tick.step.terms.v2, tick.step.terms.v3, tick.step.limited);
        Some((tick.mode.clone(), Some(tick.step), selection))
    }

    /// This cycle's target, and the targets over the period of a selection starting this
    /// cycle: `s·t_s` from now for `s < t_σ/t_s` when it starts [`SelectionStart::Now`], one
    /// more (its period runs from the next cycle) for [`SelectionStart::NextCycle`]. Sampled
    /// ahead where the trajectory is a function of time, extrapolated at the present rate for
    /// teleoperation (whose integration only moves forward).
    fn targets_ahead(
        &mut self,
        sample: &TargetSample,
        state: &StateView,
        start: Option<SelectionStart>,
    ) -> Option<Vec<Target>> {
        let (head_w, head_r) = sample.head?;
        let mut w = head_w.to_vec();
        let mut w_rate = head_r.to_vec();
        if let Some((tw, tr)) = &sample.tail {
            w.extend_from_slice(tw);
            w_rate.extend_from_slice(tr);
        }
        let a = self.active.as_mut()?;
        let phase = &self.mission.phases[a.index];
        let phase_t = self.t - a.entered_s;
        let teleop = |k: &TrajectoryKind| matches!(k, TrajectoryKind::Teleop(_));
        let teleop = match &phase.controller {
            ControllerSpec::HeadPose { head, .. } => teleop(&head.kind),
            ControllerSpec::TwoPoint { head, tail, .. } => teleop(&head.kind) || teleop(&tail.kind),
            _ => false,
        };
        let mut ahead = vec![Target {
            w: w.clone(),
            w_rate: w_rate.clone(),
        }];
        let cycles = self.params.cycles_per_selection();
        let count = match start {
            None => return Some(ahead),
            Some(SelectionStart::Now) => cycles,
            Some(SelectionStart::NextCycle) => cycles + 1,
        };
        for j in 1..count {
            let tau = j as f64 * self.params.t_s;
            let future = if teleop {
                None
            } else {
                a.sampler
                    .sample(phase_t + tau, state, &self.frames, &mut self.host)
                    .ok()
            };
            ahead.push(match future {
                Some(f) => {
                    let mut fw = f.head.map(|h| h.0.to_vec()).unwrap_or_else(|| w.clone());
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
            });
        }
        Some(ahead)
    }

    /// Shape fitting, joint interpolation or hold: the goals come from the target directly,
    /// blended in from the entry posture. Every wheel stays down.
    fn direct_step(&mut self, sample: &TargetSample, target: &mut TargetRecord) -> Mode {
        let robot = self.robot;
        let g = &self.g;
        let Some(a) = self.active.as_mut() else {
            return self.all_grounded.clone();
        };
        let phase_t = self.t - a.entered_s;
        let direct = if let (Some(curve), Some(s_h)) = (&a.shape, sample.curve_s_m) {
            curve.joint_angles(s_h, g.link_length_m, g.joint_count(), &mut self.goals);
            target.s_h_m = Some(s_h);
            true
        } else if let Some(j) = &sample.joints {
            self.goals.clone_from(j);
            true
        } else {
            false
        };
        if direct {
            a.blend.apply(phase_t, &mut self.goals, |k| {
                robot.joint_speed_limit_rad_s(k)
            });
        }
        self.all_grounded.clone()
    }
}
