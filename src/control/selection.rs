//! Mode selection (Eq. 18–21).
//!
//! At `t_k = k·t_σ` the controller picks, from the phase's mode set, the mode that maximises
//! `J = V(q̂(t_{k+1}))` (`φ = V`, `Γ = 0`, `t_p = t_{k+1}`, Sec. 5.2). `q̂` is predicted by
//! integrating the closed loop with the kinematic model of each candidate over `[t_k, t_{k+1}]`
//! at the control step `t_s`, with the targets the mission will ask for over that interval.
//!
//! ## Exclusion rule
//! A candidate whose input becomes excessive (Eq. 22) at some prediction step is excluded; its
//! prediction stops there. If every candidate is excluded, the choice is made among those that
//! stayed admissible for the most prediction steps ("the modes which remain the last"), by `J`
//! evaluated at the last admissible predicted posture. Non-finite scores rank lowest (so does a
//! final posture whose SVD did not converge, scored NaN; a step whose SVD did not converge counts
//! as excessive input, see [`crate::control::joint_input`]); ties go to the earlier candidate, so a fixed candidate order gives a deterministic choice.
//!
//! Candidates are independent, so they are evaluated in parallel (rayon) when
//! [`ControlParams::parallel`] is set. The selector keeps one [`Predictor`] for the sequential
//! path and one per rayon worker thread, whose buffers are reused from candidate to candidate and
//! from selection to selection. Once they have grown to every matrix shape of the candidates
//! (after the first selections, or at once with [`ModeSelector::reserve`]), the prediction loop
//! does not allocate on either path (`tests/control_allocation.rs` counts). What a selection
//! still allocates is its result: the predictions, the scores and their modes, one each per
//! candidate. Every candidate's first step starts its SVDs cold, so the result does not depend on
//! which predictor evaluated it; its forward kinematics and rows, the same for every candidate,
//! each predictor computes once per start and copies ([`JointInput::share_start`]). The targets of the period are sampled once per selection by the
//! caller, not per candidate.

use std::cell::RefCell;
use std::sync::{Mutex, PoisonError};

use rayon::prelude::*;

use crate::control::factor::Kernels;
use crate::control::joint_input::{integrate, JointInput, ModelState, StepOutput, Target};
use crate::control::params::ControlParams;
use crate::kinematics::{Geometry, Mode, ModelPhase};

/// The score of one candidate.
#[derive(Debug, Clone, PartialEq, serde::Serialize)]
pub struct CandidateScore {
    pub mode: Mode,
    /// `J = V(q̂(t_{k+1}))`, or `V` at the last admissible posture if excluded.
    pub j: f64,
    /// Prediction steps completed before the input became excessive (all of them if admissible).
    pub admissible_steps: usize,
    /// The input became excessive during the prediction.
    pub excluded: bool,
}

/// The outcome of one selection.
#[derive(Debug, Clone, PartialEq, serde::Serialize)]
pub struct Selection {
    /// Index of the chosen candidate.
    pub index: usize,
    pub mode: Mode,
    /// Every candidate's score, in candidate order.
    pub scores: Vec<CandidateScore>,
}

/// What the prediction of one candidate gives (the score without the mode).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Prediction {
    /// `J = V(q̂(t_{k+1}))`, or `V` at the last admissible posture if excluded.
    pub j: f64,
    /// Prediction steps completed before the input became excessive.
    pub admissible_steps: usize,
    /// The input became excessive during the prediction.
    pub excluded: bool,
}

/// One worker's buffers for predicting candidates: after the first candidate of each matrix
/// shape, [`Predictor::predict`] does not allocate.
#[derive(Debug, Clone)]
pub struct Predictor {
    joint_input: JointInput,
    state: ModelState,
    out: StepOutput,
    kernels: Kernels,
}

impl Predictor {
    /// A predictor with the selection's kernels ([`Kernels::Gram`]).
    pub fn new(geometry: &Geometry) -> Self {
        Self::with_kernels(geometry, Kernels::Gram)
    }

    /// A predictor with the given kernels: [`Kernels::Reference`] predicts as the control step
    /// computes, sum for sum (the reference the fast path is checked against).
    pub fn with_kernels(geometry: &Geometry, kernels: Kernels) -> Self {
        let dof = geometry.model_dof();
        let mut joint_input = JointInput::new(geometry);
        joint_input.set_kernels(kernels);
        joint_input.share_start();
        Predictor {
            joint_input,
            state: ModelState {
                head_pose: [0.0; 6],
                psi: vec![0.0; dof],
            },
            out: StepOutput::zeros(dof, 9),
            kernels,
        }
    }

    /// Predicts one candidate over one selection period: `cycles_per_selection` steps of the
    /// closed loop from `start`, step `s` tracking `targets[s]` (the last entry repeats if the
    /// slice is shorter), then `J = V` at the predicted posture.
    pub fn predict(
        &mut self,
        start: &ModelState,
        mode: &Mode,
        phase: ModelPhase,
        targets: &[Target],
        params: &ControlParams,
    ) -> Prediction {
        self.state.head_pose = start.head_pose;
        self.state.psi.clear();
        self.state.psi.extend_from_slice(&start.psi);
        let steps = params.cycles_per_selection();
        let mut admissible_steps = steps;
        let mut excluded = false;
        for s in 0..steps {
            let Some(target) = targets.get(s).or(targets.last()) else {
                break;
            };
            self.joint_input.set_warm_start(s > 0);
            self.joint_input
                .step_into(&self.state, mode, phase, target, params, &mut self.out);
            if self.out.limited {
                excluded = true;
                admissible_steps = s;
                break;
            }
            integrate(&mut self.state, &self.out, params.t_s);
        }
        self.joint_input.set_warm_start(admissible_steps > 0);
        match self.kernels {
            Kernels::Reference => self.joint_input.build(&self.state, mode, phase),
            Kernels::Fast | Kernels::Gram => {
                self.joint_input.build_values(&self.state, mode, phase)
            }
        }
        self.joint_input.set_warm_start(false);
        // A final posture whose SVD did not converge has no reliable V: it ranks lowest.
        let j = match self.joint_input.fault() {
            Some(_) => f64::NAN,
            None => self.joint_input.terms(&self.state, params).v,
        };
        Prediction {
            j,
            admissible_steps,
            excluded,
        }
    }
}

impl CandidateScore {
    fn of(mode: &Mode, p: Prediction) -> Self {
        CandidateScore {
            mode: mode.clone(),
            j: p.j,
            admissible_steps: p.admissible_steps,
            excluded: p.excluded,
        }
    }
}

/// The inputs of one selection, as [`ModeSelector::select`] takes them: what a benchmark or a
/// test replays ([`record_requests`]).
#[derive(Debug, Clone, PartialEq)]
pub struct SelectionRequest {
    pub candidates: Vec<Mode>,
    pub start: ModelState,
    pub phase: ModelPhase,
    /// `targets[s]` for prediction step `s`.
    pub targets: Vec<Target>,
}

impl SelectionRequest {
    /// Runs this selection on `selector`.
    pub fn select(&self, selector: &mut ModeSelector, params: &ControlParams) -> Option<Selection> {
        selector.select(
            &self.candidates,
            &self.start,
            self.phase,
            &self.targets,
            params,
        )
    }
}

thread_local! {
    /// The requests noted on this thread while [`record_requests`] runs.
    static RECORDED: RefCell<Option<Vec<SelectionRequest>>> = const { RefCell::new(None) };
}

/// Runs `f` and returns, with its result, every selection a [`crate::control::Controller`]
/// started on this thread meanwhile, in order (e.g. every selection of a simulated mission run).
pub fn record_requests<T>(f: impl FnOnce() -> T) -> (T, Vec<SelectionRequest>) {
    let outer = RECORDED.with(|r| r.borrow_mut().replace(Vec::new()));
    let out = f();
    let recorded = RECORDED.with(|r| std::mem::replace(&mut *r.borrow_mut(), outer));
    (out, recorded.unwrap_or_default())
}

/// Notes a request if [`record_requests`] runs on this thread (`make` is called only then).
pub(crate) fn note_request(make: impl FnOnce() -> SelectionRequest) {
    RECORDED.with(|r| {
        if let Some(list) = r.borrow_mut().as_mut() {
            list.push(make());
        }
    });
}

/// Picks the best candidate by the exclusion rule of the module docs.
pub fn choose(scores: &[CandidateScore]) -> Option<usize> {
    let mut best: Option<usize> = None;
    for i in ranked(scores) {
        if best.is_none_or(|b| rank_key(&scores[i]) > rank_key(&scores[b])) {
            best = Some(i);
        }
    }
    best
}

/// The candidates the exclusion rule ranks by `J`: the admissible ones, or, if every one was
/// excluded, those that stayed admissible for the most steps.
pub fn ranked(scores: &[CandidateScore]) -> Vec<usize> {
    let admissible: Vec<usize> = (0..scores.len()).filter(|&i| !scores[i].excluded).collect();
    if !admissible.is_empty() {
        return admissible;
    }
    let Some(longest) = scores.iter().map(|s| s.admissible_steps).max() else {
        return Vec::new();
    };
    (0..scores.len())
        .filter(|&i| scores[i].admissible_steps == longest)
        .collect()
}

/// The key [`choose`] ranks by: `J`, with non-finite scores lowest.
pub fn rank_key(s: &CandidateScore) -> f64 {
    if s.j.is_finite() {
        s.j
    } else {
        f64::NEG_INFINITY
    }
}

/// Evaluates candidates, with one [`Predictor`] for the sequential path and one per rayon
/// worker thread for the parallel path, kept from selection to selection.
#[derive(Debug)]
pub struct ModeSelector {
    geometry: Geometry,
    kernels: Kernels,
    predictor: Predictor,
    /// The parallel path's predictors, `workers[i]` used by rayon worker `i` (a lock that is
    /// never contended: each worker takes its own).
    workers: Vec<Mutex<Predictor>>,
}

impl Clone for ModeSelector {
    /// A selector with the same geometry and kernels and fresh buffers.
    fn clone(&self) -> Self {
        ModeSelector::with_kernels(&self.geometry, self.kernels)
    }
}

impl ModeSelector {
    /// The selector the controller uses ([`Kernels::Gram`]).
    pub fn new(geometry: &Geometry) -> Self {
        Self::with_kernels(geometry, Kernels::Gram)
    }

    /// The reference selection: every prediction with the control step's own kernels
    /// ([`Kernels::Reference`]), the selection as it was computed before the fast kernels.
    pub fn reference(geometry: &Geometry) -> Self {
        Self::with_kernels(geometry, Kernels::Reference)
    }

    /// A selector whose predictions factor with `kernels`.
    pub fn with_kernels(geometry: &Geometry, kernels: Kernels) -> Self {
        ModeSelector {
            geometry: geometry.clone(),
            kernels,
            predictor: Predictor::with_kernels(geometry, kernels),
            workers: Vec::new(),
        }
    }

    /// One predictor per thread of the current rayon pool.
    fn ensure_workers(&mut self) {
        let threads = rayon::current_num_threads().max(1);
        while self.workers.len() < threads {
            self.workers.push(Mutex::new(Predictor::with_kernels(
                &self.geometry,
                self.kernels,
            )));
        }
    }

    /// Grows the buffers of every predictor (the sequential one and each worker's) to the
    /// matrix shapes of `candidates`, so that later selections among them do not allocate in
    /// the prediction loop whichever worker predicts which candidate. Runs one prediction per
    /// shape and predictor, holding the start.
    pub fn reserve(
        &mut self,
        candidates: &[Mode],
        start: &ModelState,
        phase: ModelPhase,
        params: &ControlParams,
    ) {
        self.ensure_workers();
        let mut seen: Vec<usize> = Vec::new();
        let hold = [Target::hold(&[])];
        for mode in candidates {
            if seen.contains(&mode.n_sigma()) {
                continue;
            }
            seen.push(mode.n_sigma());
            self.predictor.predict(start, mode, phase, &hold, params);
            for w in &self.workers {
                let mut p = w.lock().unwrap_or_else(PoisonError::into_inner);
                p.predict(start, mode, phase, &hold, params);
            }
        }
    }

    /// Scores every candidate and picks one (Eq. 20). `targets[s]` is the target of prediction
    /// step `s`, at `t_k + s·t_s` (one entry per step of the selection period; a shorter slice
    /// repeats its last entry). Returns `None` only for an empty candidate list.
    pub fn select(
        &mut self,
        candidates: &[Mode],
        start: &ModelState,
        phase: ModelPhase,
        targets: &[Target],
        params: &ControlParams,
    ) -> Option<Selection> {
        let predictions: Vec<Prediction> = if params.parallel && candidates.len() > 1 {
            self.ensure_workers();
            let workers = &self.workers;
            candidates
                .par_iter()
                .map(|mode| {
                    let i = rayon::current_thread_index().unwrap_or(0) % workers.len();
                    let mut p = workers[i].lock().unwrap_or_else(PoisonError::into_inner);
                    p.predict(start, mode, phase, targets, params)
                })
                .collect()
        } else {
            candidates
                .iter()
                .map(|m| self.predictor.predict(start, m, phase, targets, params))
                .collect()
        };
        let scores: Vec<CandidateScore> = candidates
            .iter()
            .zip(predictions)
            .map(|(m, p)| CandidateScore::of(m, p))
            .collect();
        let index = choose(&scores)?;
        Some(Selection {
            index,
            mode: candidates[index].clone(),
            scores,
        })
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::kinematics::tests::check_value_posture;

    fn score(j: f64, steps: usize, excluded: bool) -> CandidateScore {
        CandidateScore {
            mode: "LLG".parse().unwrap(),
            j,
            admissible_steps: steps,
            excluded,
        }
    }

    #[test]
    fn choose_follows_the_exclusion_rule() {
        assert_eq!(
            choose(&[
                score(1.0, 10, false),
                score(5.0, 3, true),
                score(2.0, 10, false)
            ]),
            Some(2)
        );
        // All excluded: the ones that lasted longest compete.
        assert_eq!(
            choose(&[
                score(9.0, 2, true),
                score(1.0, 6, true),
                score(3.0, 6, true)
            ]),
            Some(2)
        );
        assert_eq!(
            choose(&[score(f64::NAN, 10, false), score(-1.0, 10, false)]),
            Some(1)
        );
        assert_eq!(choose(&[]), None);
    }

    /// Phase-1 candidates, all admissible (conditions (i)–(iv), `n_c = 2`).
    const PHASE_1: [&str; 4] = [
        "LLGGGLGGLLGGLLG",
        "LLGGLGLGLGLGLGG",
        "LLGLGGLGGLGGLGG",
        "LLGGGGGGGGGGGGG",
    ];

    fn modes(strings: &[&str]) -> Vec<Mode> {
        strings.iter().map(|s| s.parse().unwrap()).collect()
    }

    /// `V` of Eq. (23)–(30) at the check posture, computed directly: `V1` from the thresholds,
    /// `V2 = det(AᵀA)` and `V3 = det(BBᵀ)` from the Gram matrices by LU (nalgebra), not through
    /// the Jacobi SVD or the evaluator the controller uses.
    fn v_by_definition(state: &ModelState, mode: &Mode, params: &ControlParams) -> f64 {
        let (g, _, _) = check_value_posture();
        let mut psi = vec![0.0; g.joint_count()];
        g.expand_model(&state.psi, &mut psi);
        let v1: f64 = -psi
            .iter()
            .enumerate()
            .map(|(k, q)| {
                let c = if k % 2 == 0 {
                    params.c_yaw_rad
                } else {
                    params.c_pitch_rad
                };
                if c < q.abs() {
                    (q.abs() - c).powi(2)
                } else {
                    0.0
                }
            })
            .sum::<f64>();
        let chain = crate::kinematics::Chain::new(&g, &state.head_pose, &psi);
        let (a, b) = crate::kinematics::ModelRows::of(&chain).matrices(mode, ModelPhase::HeadPose);
        let v2 = (a.transpose() * &a).determinant();
        let v3 = (&b * b.transpose()).determinant();
        params.w_v[0] * v1 + params.w_v[1] * v2 + params.w_v[2] * v3
    }

    fn argmax(v: &[f64]) -> usize {
        (0..v.len()).fold(0, |b, i| if v[i] > v[b] { i } else { b })
    }

    #[test]
    fn selection_picks_the_candidate_of_largest_j() {
        // k_v = 0 and a target held at the start: u = 0 at every prediction step, so the
        // predicted posture is the start and J is V there, which `v_by_definition` gives.
        let (g, p, psi) = check_value_posture();
        let start = ModelState { head_pose: p, psi };
        let params = ControlParams {
            k_v: 0.0,
            ..Default::default()
        };
        let set = modes(&PHASE_1);
        let expected: Vec<f64> = set
            .iter()
            .map(|m| v_by_definition(&start, m, &params))
            .collect();
        let best = argmax(&expected);
        let mut sorted = expected.clone();
        sorted.sort_by(|a, b| b.total_cmp(a));
        assert!(
            sorted[0] - sorted[1] > 1e-3 * sorted[0].abs(),
            "{expected:?}"
        );
        let targets = [Target::hold(&p)];
        for parallel in [false, true] {
            let params = ControlParams {
                parallel,
                ..params.clone()
            };
            let mut sel = ModeSelector::new(&g);
            let s = sel
                .select(&set, &start, ModelPhase::HeadPose, &targets, &params)
                .unwrap();
            assert_eq!(s.index, best);
            assert_eq!(s.mode, set[best]);
            for (c, v) in s.scores.iter().zip(&expected) {
                assert!(!c.excluded);
                assert!(
                    (c.j - v).abs() < 1e-7 * v.abs(),
                    "{}: J {} vs V {v}",
                    c.mode,
                    c.j
                );
            }
            let rev: Vec<Mode> = set.iter().rev().cloned().collect();
            let s = sel
                .select(&rev, &start, ModelPhase::HeadPose, &targets, &params)
                .unwrap();
            assert_eq!(s.index, set.len() - 1 - best);
            assert_eq!(s.mode, set[best]);
        }
    }

    #[test]
    fn a_mode_that_trips_the_limit_is_excluded() {
        // One prediction step (t_σ = t_s), k_v = 0: the first input of each candidate is
        // u = B⁺A ṗ_d, whose norm the test computes with nalgebra's pseudo-inverse. u_lim between
        // the smallest norm and the next leaves exactly one admissible candidate.
        let (g, p, psi) = check_value_posture();
        let start = ModelState { head_pose: p, psi };
        let fast = Target {
            w: p.to_vec(),
            w_rate: vec![0.05, 0.0, 0.02, 0.0, 0.0, 0.1],
        };
        let set = modes(&PHASE_1);
        let chain = crate::kinematics::Chain::from_model(&g, &p, &start.psi);
        let rows = crate::kinematics::ModelRows::of(&chain);
        let pdot = crate::math::VecX::from_column_slice(&fast.w_rate);
        let norms: Vec<f64> = set
            .iter()
            .map(|m| {
                let (a, b) = rows.matrices(m, ModelPhase::HeadPose);
                (crate::kinematics::rank::pinv(&b).unwrap() * (a * &pdot)).norm()
            })
            .collect();
        let survivor = (0..set.len()).fold(0, |b, i| if norms[i] < norms[b] { i } else { b });
        let mut sorted = norms.clone();
        sorted.sort_by(f64::total_cmp);
        assert!(sorted[1] > 1.02 * sorted[0], "{norms:?}");
        let base = ControlParams {
            k_v: 0.0,
            t_sigma_s: 0.1,
            u_lim: 0.5 * (sorted[0] + sorted[1]),
            ..Default::default()
        };
        assert_eq!(base.cycles_per_selection(), 1);
        let v_start: Vec<f64> = set
            .iter()
            .map(|m| v_by_definition(&start, m, &base))
            .collect();
        let targets = [fast];
        // Without the exclusion rule another candidate would win on V.
        assert_ne!(argmax(&v_start), survivor, "{v_start:?}");
        for parallel in [false, true] {
            let params = ControlParams {
                parallel,
                ..base.clone()
            };
            let s = ModeSelector::new(&g)
                .select(&set, &start, ModelPhase::HeadPose, &targets, &params)
                .unwrap();
            assert_eq!(s.index, survivor, "{:?}", s.scores);
            for (i, c) in s.scores.iter().enumerate() {
                assert_eq!(c.excluded, i != survivor, "{}", c.mode);
                assert_eq!(c.admissible_steps, usize::from(i == survivor));
            }
            // Every candidate trips: all last 0 steps, and J is V at the start.
            let params = ControlParams {
                u_lim: 0.5 * sorted[0],
                ..params
            };
            let s = ModeSelector::new(&g)
                .select(&set, &start, ModelPhase::HeadPose, &targets, &params)
                .unwrap();
            assert!(s
                .scores
                .iter()
                .all(|c| c.excluded && c.admissible_steps == 0));
            assert_eq!(s.index, argmax(&v_start));
        }
    }

    /// Tolerance of the fast selection's `J` against the reference's, relative to the largest
    /// `|J|` of the selection: the kernels differ by rounding only, which the ten prediction
    /// steps carry forward through the posture.
    const J_TOLERANCE: f64 = 1e-10;

    /// The fast and the reference selection on `request`: the same chosen mode, the same
    /// exclusions and steps, every `J` within [`J_TOLERANCE`]. Returns the largest relative
    /// difference.
    fn assert_same_choice(request: &SelectionRequest, params: &ControlParams) -> f64 {
        let (g, _, _) = check_value_posture();
        let fast = request.select(&mut ModeSelector::new(&g), params).unwrap();
        let reference = request
            .select(&mut ModeSelector::reference(&g), params)
            .unwrap();
        assert_eq!(fast.mode, reference.mode, "{:?}", request.start);
        assert_eq!(fast.index, reference.index);
        let scale = reference
            .scores
            .iter()
            .map(|c| c.j.abs())
            .filter(|j| j.is_finite())
            .fold(0.0, f64::max);
        let mut worst = 0.0_f64;
        for (a, b) in fast.scores.iter().zip(&reference.scores) {
            assert_eq!(
                (a.excluded, a.admissible_steps),
                (b.excluded, b.admissible_steps),
                "{}",
                a.mode
            );
            let d = (a.j - b.j).abs() / scale;
            assert!(d <= J_TOLERANCE, "{}: J {} vs {} ({d:e})", a.mode, a.j, b.j);
            worst = worst.max(d);
        }
        worst
    }

    #[test]
    fn the_fast_selection_chooses_as_the_reference_one() {
        // Every 25th admissible mode of each phase (81 and 36), at the check posture and at six
        // postures drawn around it (joints moved by up to ±0.4 rad, a fixed linear
        // congruential sequence), tracking a moving target: the chosen mode, the exclusions
        // and every J agree with the reference selection.
        let (g, p, psi) = check_value_posture();
        let params = ControlParams::default();
        let mut draw = 0x2545_f491_4f6c_dd1d_u64;
        let mut uniform = move || {
            draw = draw
                .wrapping_mul(6_364_136_223_846_793_005)
                .wrapping_add(1_442_695_040_888_963_407);
            (draw >> 11) as f64 / (1u64 << 53) as f64
        };
        let mut postures = vec![psi.clone()];
        for _ in 0..6 {
            postures.push(psi.iter().map(|q| q + 0.8 * (uniform() - 0.5)).collect());
        }
        let mut worst = 0.0_f64;
        for (phase, rate) in moving_rates() {
            let all = crate::kinematics::mode::enumerate(g.n, g.n_h, 2, phase);
            let candidates: Vec<Mode> = all.iter().step_by(25).cloned().collect();
            for psi in &postures {
                let start = ModelState {
                    head_pose: p,
                    psi: psi.clone(),
                };
                let targets = moving_targets(&g, &start, &candidates[0], phase, &rate, &params);
                let request = SelectionRequest {
                    candidates: candidates.clone(),
                    start,
                    phase,
                    targets,
                };
                worst = worst.max(assert_same_choice(&request, &params));
            }
        }
        eprintln!("largest relative J difference {worst:e}");
    }

    /// A rate of the controlled variable for each model phase: the targets move, so the
    /// predicted postures leave the start.
    fn moving_rates() -> [(ModelPhase, Vec<f64>); 2] {
        [
            (ModelPhase::HeadPose, vec![0.02, 0.0, 0.01, 0.0, 0.0, 0.05]),
            (
                ModelPhase::TwoPoint,
                vec![0.02, 0.0, 0.0, 0.0, 0.0, 0.05, 0.01, 0.0, 0.0],
            ),
        ]
    }

    /// One selection period of targets from the controlled variable at `start` (in `mode`),
    /// moving at `rate`.
    fn moving_targets(
        g: &Geometry,
        start: &ModelState,
        mode: &Mode,
        phase: ModelPhase,
        rate: &[f64],
        params: &ControlParams,
    ) -> Vec<Target> {
        let mut ji = JointInput::new(g);
        ji.build(start, mode, phase);
        let w = crate::control::joint_input::controlled_variable(ji.chain(), phase);
        (0..params.cycles_per_selection())
            .map(|s| Target {
                w: w.iter()
                    .zip(rate)
                    .map(|(w, r)| w + r * s as f64 * params.t_s)
                    .collect(),
                w_rate: rate.to_vec(),
            })
            .collect()
    }

    fn selection_bits(s: &Selection) -> (usize, Vec<(u64, usize, bool)>) {
        (
            s.index,
            s.scores
                .iter()
                .map(|c| (c.j.to_bits(), c.admissible_steps, c.excluded))
                .collect(),
        )
    }

    #[test]
    fn a_prediction_from_a_shared_start_is_bit_identical_to_one_from_scratch() {
        // One predictor predicts a candidate of each phase from two starts in turn (the second
        // and later candidates from a start copy the chain and rows the first computed); a new
        // predictor, which computes them, must give the same bits for each.
        let (g, p, psi) = check_value_posture();
        let params = ControlParams::default();
        let mut moved = psi.clone();
        moved[0] += 0.05;
        moved[7] -= 0.04;
        let starts = [
            ModelState {
                head_pose: p,
                psi: psi.clone(),
            },
            ModelState {
                head_pose: p,
                psi: moved,
            },
        ];
        let mut shared = Predictor::new(&g);
        for (phase, rate) in moving_rates() {
            let set = if phase == ModelPhase::HeadPose {
                modes(&PHASE_1)
            } else {
                modes(&["LLGLLGGLGLGLGLL", "LLGGLGLGLGLGLGG", "LLLGGLGGLGGLGLL"])
            };
            for start in &starts {
                let targets = moving_targets(&g, start, &set[0], phase, &rate, &params);
                for mode in &set {
                    let bits = |pr: Prediction| (pr.j.to_bits(), pr.admissible_steps, pr.excluded);
                    let from_shared = shared.predict(start, mode, phase, &targets, &params);
                    let fresh = Predictor::new(&g).predict(start, mode, phase, &targets, &params);
                    assert_eq!(bits(from_shared), bits(fresh), "{mode} {phase:?}");
                }
            }
        }
    }

    #[test]
    fn the_selection_is_bit_identical_to_the_one_with_the_reference_adjugate_factor() {
        // Every 40th admissible mode of each phase, at the check posture and two others, with a
        // moving target so that the predicted postures leave the start: the whole selection
        // (chosen index, every J to the bit, steps, exclusions) equals the one computed with
        // the adjugate factor written through nalgebra's column views.
        let (g, p, psi) = check_value_posture();
        let params = ControlParams {
            parallel: false,
            ..Default::default()
        };
        for (phase, rate) in moving_rates() {
            let all = crate::kinematics::mode::enumerate(g.n, g.n_h, 2, phase);
            let set: Vec<Mode> = all.iter().step_by(40).cloned().collect();
            assert!(set.len() > 20, "{} modes", set.len());
            for shift in [0.0, 0.15, -0.3] {
                let psi: Vec<f64> = psi
                    .iter()
                    .enumerate()
                    .map(|(j, q)| q + shift * (0.5 + j as f64).cos())
                    .collect();
                let start = ModelState { head_pose: p, psi };
                let targets = moving_targets(&g, &start, &set[0], phase, &rate, &params);
                let mut sel = ModeSelector::new(&g);
                let fast = sel.select(&set, &start, phase, &targets, &params).unwrap();
                let slow = crate::control::factor::reference::with_column_views(|| {
                    ModeSelector::new(&g).select(&set, &start, phase, &targets, &params)
                })
                .unwrap();
                assert_eq!(
                    selection_bits(&fast),
                    selection_bits(&slow),
                    "{phase:?} {shift}"
                );
                assert_eq!(fast.mode, slow.mode);
            }
        }
    }
}
