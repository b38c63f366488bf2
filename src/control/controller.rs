//! The controller of Fig. 6 for the model-based phases: mode selection every `t_σ`, then the
//! joint input of the selected mode every `t_s`.
//!
//! ## The selection runs beside the control cycles
//! A selection over many candidates takes longer than a control cycle, so it never runs inside
//! one. The selection for the boundary `t_{k+1}` starts one cycle before it, on its own thread,
//! from the **predicted** state at `t_{k+1}`: the present state advanced by this cycle's input
//! over `t_s` (`ψ~ += u·t_s`, the head pose by the model's `ẇ = A_p⁺ B_p u`), the same
//! integration as the selection's own prediction, with the targets of the period
//! `[t_{k+1}, t_{k+1} + t_σ)` sampled in that cycle. It is collected at the boundary:
//! - [`SelectionWait::Block`] (a simulated clock): the boundary waits for it, so the result is
//!   the same on every run, whatever the machine's load;
//! - [`SelectionWait::Poll`] (the wall clock): the boundary takes it only if it has finished;
//!   otherwise the present mode stays in force and the result is taken at the first cycle
//!   after it arrives (the next selection then starts `t_σ − t_s` after that cycle).
//!
//! On entering a phase there is no cycle ahead: the first selection starts from the present
//! state. With `Block` it is collected in the same cycle; with `Poll` too if it finishes within
//! half a cycle, otherwise the controller holds (no mode, the caller keeps the goals) until it
//! arrives.

use std::thread::JoinHandle;

use crate::control::joint_input::{integrate, JointInput, ModelState, StepOutput, Target};
use crate::control::params::ControlParams;
use crate::control::selection::{ModeSelector, Selection, SelectionRequest};
use crate::kinematics::{Geometry, Mode, ModelPhase};

/// With [`SelectionWait::Poll`], the share of a cycle a phase's first selection may take and
/// still be used in the cycle it starts (a few candidates take about a millisecond).
const ENTRY_WAIT_FRACTION: f64 = 0.5;

/// How a selection boundary treats a selection that is still running.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum SelectionWait {
    /// Wait for it (a simulated clock: deterministic results).
    Block,
    /// Take it only if it has finished (the wall clock: the cycle never waits).
    Poll,
}

/// Which targets a selection started this cycle needs (see [`Controller::selection_start`]).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum SelectionStart {
    /// The first selection of a phase, from the present state: targets from this cycle on.
    Now,
    /// The selection for the next boundary, from the state predicted one cycle ahead: targets
    /// from the next cycle on.
    NextCycle,
}

/// One tick's result.
#[derive(Debug, Clone)]
pub struct Tick {
    /// The mode used this tick.
    pub mode: Mode,
    /// Present when a selection was collected this tick (the mode it chose is `mode`).
    pub selection: Option<Selection>,
    /// Control cycles between the boundary the selection was for and this tick (0: on time;
    /// more only with [`SelectionWait::Poll`]).
    pub selection_late_cycles: usize,
    pub step: StepOutput,
}

/// What a tick did.
#[derive(Debug, Clone)]
pub enum TickOutcome {
    /// The joint input of the mode in force.
    Step(Box<Tick>),
    /// The phase's first selection has not arrived yet ([`SelectionWait::Poll`] only): there is
    /// no mode to step; the caller holds the goals.
    Waiting,
}

/// A selection running on its own thread.
#[derive(Debug)]
struct Pending {
    handle: JoinHandle<(ModeSelector, Option<Selection>)>,
    /// `cycles_since_selection` at which the result is due.
    due_after_cycles: usize,
}

/// Mode selection (Eq. 18–21) plus joint input (Eq. 12–14, 22), ticked once per control cycle.
#[derive(Debug)]
pub struct Controller {
    pub params: ControlParams,
    geometry: Geometry,
    /// The selector, while no selection runs (a running one owns it).
    selector: Option<ModeSelector>,
    pending: Option<Pending>,
    joint_input: JointInput,
    mode: Option<Mode>,
    cycles_since_selection: usize,
    /// What [`Controller::collect`] took this cycle, for the tick's result.
    collected: Option<(Selection, usize)>,
}

impl Controller {
    pub fn new(geometry: &Geometry, params: ControlParams) -> Self {
        Controller {
            params,
            geometry: geometry.clone(),
            selector: Some(ModeSelector::new(geometry)),
            pending: None,
            joint_input: JointInput::new(geometry),
            mode: None,
            cycles_since_selection: 0,
            collected: None,
        }
    }

    /// Forgets the current mode, so the next tick selects again (e.g. on entering a phase). A
    /// selection still running is for the phase left: its thread finishes on its own and its
    /// result is dropped.
    pub fn reset(&mut self) {
        self.mode = None;
        self.cycles_since_selection = 0;
        self.collected = None;
        if self.pending.take().is_some() {
            self.selector = Some(ModeSelector::new(&self.geometry));
        }
    }

    /// The mode in use, if any.
    pub fn mode(&self) -> Option<&Mode> {
        self.mode.as_ref()
    }

    /// Whether a selection is due at this tick: no mode is set yet (a phase was just entered) or
    /// `t_σ` has passed since the last one was collected, counted from the phase's entry.
    pub fn selection_due(&self) -> bool {
        self.mode.is_none() || self.cycles_since_selection >= self.params.cycles_per_selection()
    }

    /// Collects the selection due at this tick, if there is one and `wait` lets it. Call once
    /// per cycle before [`selection_start`](Self::selection_start) and [`tick`](Self::tick)
    /// (`tick` calls it itself otherwise; a second call in the same cycle does nothing): the
    /// tick's result carries what was collected.
    pub fn collect(&mut self, candidates: &[Mode], wait: SelectionWait) {
        if !self.selection_due() {
            return;
        }
        if candidates.len() == 1 {
            self.mode = candidates.first().cloned();
            self.cycles_since_selection = 0;
            return;
        }
        let ready = self
            .pending
            .as_ref()
            .is_some_and(|p| wait == SelectionWait::Block || p.handle.is_finished());
        let Some(pending) = self.pending.take_if(|_| ready) else {
            return;
        };
        let (selector, selection) = match pending.handle.join() {
            Ok(done) => done,
            // A panic in the selection is a panic of the controller, as if it had run inline.
            Err(panic) => std::panic::resume_unwind(panic),
        };
        self.selector = Some(selector);
        let late = self
            .cycles_since_selection
            .saturating_sub(pending.due_after_cycles);
        self.mode = selection
            .as_ref()
            .map(|s| s.mode.clone())
            .or_else(|| candidates.first().cloned());
        self.cycles_since_selection = 0;
        self.collected = selection.map(|s| (s, late));
    }

    /// Whether [`tick`](Self::tick) starts a selection this cycle, and from when its targets
    /// run: the first one of a phase (or one that is due and was never started) from now, the
    /// periodic one for the next boundary from the next cycle. `None` while one is running, with
    /// fewer than two candidates, or when the next boundary is further away than one cycle.
    pub fn selection_start(&self, candidates: usize) -> Option<SelectionStart> {
        if candidates < 2 || self.pending.is_some() {
            return None;
        }
        let cycles = self.params.cycles_per_selection();
        if self.mode.is_none() || self.cycles_since_selection >= cycles {
            Some(SelectionStart::Now)
        } else if self.cycles_since_selection + 1 >= cycles {
            Some(SelectionStart::NextCycle)
        } else {
            None
        }
    }

    /// One control cycle: collect a selection due now (as [`collect`](Self::collect)), start
    /// one as [`selection_start`](Self::selection_start) says, and compute the input of the mode
    /// in force. `targets[s]` is the target `s·t_s` from now: `targets[0]` is this tick's target;
    /// a selection started [`SelectionStart::Now`] tracks `targets[0..]`, one started
    /// [`SelectionStart::NextCycle`] `targets[1..]`, one entry per cycle of its period (a
    /// shorter slice repeats its last entry). Returns `None` for an empty candidate list or no
    /// target.
    pub fn tick(
        &mut self,
        candidates: &[Mode],
        state: &ModelState,
        phase: ModelPhase,
        targets: &[Target],
        wait: SelectionWait,
    ) -> Option<TickOutcome> {
        let now = targets.first()?;
        if candidates.is_empty() {
            return None;
        }
        self.collect(candidates, wait);
        let start = self.selection_start(candidates.len());
        if start == Some(SelectionStart::Now) {
            self.spawn(candidates, state.clone(), phase, targets.to_vec(), 0);
            if wait == SelectionWait::Poll {
                self.wait_at_most(ENTRY_WAIT_FRACTION * self.params.t_s);
            }
            self.collect(candidates, wait);
        }
        let Some(mode) = self.mode.clone() else {
            // Only a `Poll` selection still running leaves no mode.
            self.collected = None;
            self.cycles_since_selection += 1;
            return self.pending.as_ref().map(|_| TickOutcome::Waiting);
        };
        self.cycles_since_selection += 1;
        let step = self
            .joint_input
            .step(state, &mode, phase, now, &self.params);
        if start == Some(SelectionStart::NextCycle) {
            let mut predicted = state.clone();
            integrate(&mut predicted, &step, self.params.t_s);
            let ahead = targets
                .get(1..)
                .filter(|t| !t.is_empty())
                .unwrap_or(targets);
            let due = self.params.cycles_per_selection();
            self.spawn(candidates, predicted, phase, ahead.to_vec(), due);
        }
        let (selection, selection_late_cycles) = match self.collected.take() {
            Some((s, late)) => (Some(s), late),
            None => (None, 0),
        };
        Some(TickOutcome::Step(Box::new(Tick {
            mode,
            selection,
            selection_late_cycles,
            step,
        })))
    }

    /// Waits for the running selection until it has finished or `budget_s` has passed.
    fn wait_at_most(&self, budget_s: f64) {
        let deadline = std::time::Instant::now() + std::time::Duration::from_secs_f64(budget_s);
        while self
            .pending
            .as_ref()
            .is_some_and(|p| !p.handle.is_finished())
            && std::time::Instant::now() < deadline
        {
            std::thread::sleep(std::time::Duration::from_micros(100));
        }
    }

    /// Starts a selection among `candidates` from `start` on its own thread, due when
    /// `due_after_cycles` cycles have passed since the last one was collected.
    fn spawn(
        &mut self,
        candidates: &[Mode],
        start: ModelState,
        phase: ModelPhase,
        targets: Vec<Target>,
        due_after_cycles: usize,
    ) {
        let mut selector = self
            .selector
            .take()
            .unwrap_or_else(|| ModeSelector::new(&self.geometry));
        let candidates = candidates.to_vec();
        crate::control::selection::note_request(|| SelectionRequest {
            candidates: candidates.clone(),
            start: start.clone(),
            phase,
            targets: targets.clone(),
        });
        let params = self.params.clone();
        let handle = std::thread::spawn(move || {
            let selection = selector.select(&candidates, &start, phase, &targets, &params);
            (selector, selection)
        });
        self.pending = Some(Pending {
            handle,
            due_after_cycles,
        });
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::kinematics::tests::check_value_posture;

    fn two_modes() -> Vec<Mode> {
        ["LLGGGLGGLLGGLLG", "LLGGLGLGLGLGLGG"]
            .iter()
            .map(|s| s.parse().unwrap())
            .collect()
    }

    /// A target moving at a constant rate, `s·t_s` from `t`.
    fn moving(p: &[f64; 6], t: f64, steps: usize, t_s: f64) -> Vec<Target> {
        let rate = [0.02, -0.01, 0.0, 0.0, 0.0, 0.05];
        (0..steps)
            .map(|s| {
                let tau = t + s as f64 * t_s;
                Target {
                    w: p.iter().zip(&rate).map(|(x, r)| x + r * tau).collect(),
                    w_rate: rate.to_vec(),
                }
            })
            .collect()
    }

    fn step_of(outcome: Option<TickOutcome>) -> Tick {
        match outcome {
            Some(TickOutcome::Step(t)) => *t,
            other => panic!("expected a step, got {other:?}"),
        }
    }

    #[test]
    fn selects_every_t_sigma() {
        let (g, p, psi) = check_value_posture();
        let params = ControlParams {
            t_sigma_s: 0.3,
            parallel: false,
            ..Default::default()
        };
        let mut c = Controller::new(&g, params.clone());
        let set = two_modes();
        let mut state = ModelState { head_pose: p, psi };
        let mut selected_at = Vec::new();
        for k in 0..7 {
            let hold = [Target::hold(&state.head_pose)];
            let t = step_of(c.tick(
                &set,
                &state,
                ModelPhase::HeadPose,
                &hold,
                SelectionWait::Block,
            ));
            if t.selection.is_some() {
                selected_at.push(k);
            }
            assert_eq!(t.selection_late_cycles, 0);
            integrate(&mut state, &t.step, params.t_s);
        }
        assert_eq!(selected_at, vec![0, 3, 6]);
    }

    /// With `Block`, each selection is exactly the selection of the present code run inline: at
    /// the phase's entry from the present state and targets, and at each later boundary from
    /// the state predicted one cycle before it (that cycle's state advanced by its input) with
    /// the targets from the boundary on.
    #[test]
    fn a_blocking_selection_equals_the_inline_one_from_the_predicted_state() {
        let (g, p, psi) = check_value_posture();
        let params = ControlParams {
            t_sigma_s: 0.3,
            parallel: false,
            ..Default::default()
        };
        let n = params.cycles_per_selection();
        let mut c = Controller::new(&g, params.clone());
        let mut reference = ModeSelector::new(&g);
        let set = two_modes();
        let mut state = ModelState { head_pose: p, psi };
        let mut expected = None;
        let mut checked = 0;
        for k in 0..8 {
            let t = k as f64 * params.t_s;
            let targets = moving(&p, t, n + 1, params.t_s);
            if k == 0 {
                expected =
                    reference.select(&set, &state, ModelPhase::HeadPose, &targets[..n], &params);
            }
            let tick = step_of(c.tick(
                &set,
                &state,
                ModelPhase::HeadPose,
                &targets,
                SelectionWait::Block,
            ));
            if let Some(sel) = &tick.selection {
                assert_eq!(Some(sel), expected.as_ref(), "tick {k}");
                assert_eq!(tick.mode, sel.mode);
                checked += 1;
            }
            if k % n == n - 1 {
                let mut predicted = state.clone();
                integrate(&mut predicted, &tick.step, params.t_s);
                expected = reference.select(
                    &set,
                    &predicted,
                    ModelPhase::HeadPose,
                    &targets[1..],
                    &params,
                );
            }
            integrate(&mut state, &tick.step, params.t_s);
        }
        assert_eq!(checked, 3);
    }

    /// With `Poll`, the phase's first tick does not wait: it has no mode yet; the selection
    /// collected later is the one from the entry state.
    #[test]
    fn a_polled_selection_never_holds_up_the_tick() {
        let (g, p, psi) = check_value_posture();
        // A 2 ms cycle: 500 prediction steps per candidate, far more than half a cycle.
        let params = ControlParams {
            parallel: false,
            t_s: 0.002,
            ..Default::default()
        };
        let mut c = Controller::new(&g, params.clone());
        let set = two_modes();
        let state = ModelState { head_pose: p, psi };
        let targets = moving(&p, 0.0, params.cycles_per_selection(), params.t_s);
        let expected = ModeSelector::new(&g)
            .select(&set, &state, ModelPhase::HeadPose, &targets, &params)
            .unwrap();
        let first = c.tick(
            &set,
            &state,
            ModelPhase::HeadPose,
            &targets,
            SelectionWait::Poll,
        );
        assert!(matches!(first, Some(TickOutcome::Waiting)), "{first:?}");
        let mut waited = 1;
        let tick = loop {
            match c.tick(
                &set,
                &state,
                ModelPhase::HeadPose,
                &targets,
                SelectionWait::Poll,
            ) {
                Some(TickOutcome::Waiting) => {
                    waited += 1;
                    std::thread::sleep(std::time::Duration::from_millis(1));
                }
                other => break step_of(other),
            }
        };
        assert_eq!(tick.selection.as_ref(), Some(&expected));
        assert_eq!(tick.selection_late_cycles, waited);
        c.reset();
        assert!(c.mode().is_none() && c.selection_due());
    }
}
