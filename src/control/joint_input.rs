//! The joint input (Eq. 12–14) and the input constraint (Eq. 22).
//!
//! `u_σ = u_σ,c + u_σ,ker` with `u_σ,c = B_p⁺ A_p (ẇ_d + K_p (w_d − w))` and
//! `u_σ,ker = k_v (I − B_p⁺ B_p) η`; if `‖u_σ‖ > u_lim` the input is zero (Eq. 22). `B_p⁺` is
//! the SVD pseudo-inverse with the rank tolerance of [`crate::kinematics::rank`]. Phase 1 controls
//! `w = p_h` (Eq. 3), phase 2 `w = [p_h; p~_t]` (Eq. 7).

use crate::control::evaluation::{Evaluation, Evaluator, Terms};
use crate::control::params::ControlParams;
use crate::kinematics::rank::pinv;
use crate::kinematics::{Chain, Geometry, Mode, ModelPhase, ModelRows};
use crate::math::{wrap_angle, MatX, VecX};

/// What the controller is asked to track at one instant, in world coordinates.
#[derive(Debug, Clone, PartialEq)]
pub struct Target {
    /// `w_d`: 6 entries (phase 1) or 9 (phase 2).
    pub w: Vec<f64>,
    /// `ẇ_d`, same length.
    pub w_rate: Vec<f64>,
}

impl Target {
    /// Hold still at `w`.
    pub fn hold(w: &[f64]) -> Self {
        Target {
            w: w.to_vec(),
            w_rate: vec![0.0; w.len()],
        }
    }
}

/// The posture the controller works on: estimated head pose and measured model joints `ψ~`.
#[derive(Debug, Clone, PartialEq)]
pub struct ModelState {
    pub head_pose: [f64; 6],
    /// `ψ~` (Eq. 2), `n + n_h + 1` entries.
    pub psi: Vec<f64>,
}

/// Everything one control step computes.
#[derive(Debug, Clone)]
pub struct StepOutput {
    /// `u_σ,c` (Eq. 13).
    pub u_c: VecX,
    /// `u_σ,ker` (Eq. 14).
    pub u_ker: VecX,
    /// `u_σ` after the input constraint (Eq. 22): zero if `limited`.
    pub u: VecX,
    /// `‖u_c + u_ker‖` before the constraint.
    pub u_norm: f64,
    /// The input constraint tripped.
    pub limited: bool,
    /// `V` and its terms at this posture and mode.
    pub terms: Terms,
    /// `η`.
    pub eta: VecX,
    /// The controlled variable `w` at this posture (6 or 9).
    pub w: Vec<f64>,
    /// The model's prediction of `ẇ` under `u`: `A_p⁺ B_p u` (6 or 9).
    pub w_rate: Vec<f64>,
}

/// Reusable buffers for one control step of one mode.
#[derive(Debug, Clone)]
pub struct JointInput {
    geometry: Geometry,
    chain: Chain,
    rows: ModelRows,
    evaluator: Evaluator,
    psi_full: Vec<f64>,
    a: MatX,
    b: MatX,
}

/// The controlled variable `w` of a phase from a chain: `p_h`, or `[p_h; p~_t]`.
pub fn controlled_variable(chain: &Chain, phase: ModelPhase) -> Vec<f64> {
    let mut w = chain.head_pose().to_vec();
    if phase == ModelPhase::TwoPoint {
        w.extend_from_slice(&chain.tail_pose());
    }
    w
}

/// Tracking error `w_d − w` with the angle entries wrapped to `(−π, π]`.
pub fn tracking_error(w_d: &[f64], w: &[f64]) -> Vec<f64> {
    w_d.iter()
        .zip(w)
        .enumerate()
        .map(|(i, (d, x))| {
            if matches!(i, 3..=5 | 8) {
                wrap_angle(d - x)
            } else {
                d - x
            }
        })
        .collect()
}

impl JointInput {
    pub fn new(geometry: &Geometry) -> Self {
        JointInput {
            geometry: geometry.clone(),
            chain: Chain::from_model(geometry, &[0.0; 6], &vec![0.0; geometry.model_dof()]),
            rows: ModelRows::new(geometry),
            evaluator: Evaluator::new(geometry),
            psi_full: vec![0.0; geometry.joint_count()],
            a: MatX::zeros(0, 0),
            b: MatX::zeros(0, 0),
        }
    }

    /// Builds the model of `mode` at `state`: after this, [`JointInput::matrices`] are `A_p, B_p`.
    pub fn build(&mut self, state: &ModelState, mode: &Mode, phase: ModelPhase) {
        self.geometry.expand_model(&state.psi, &mut self.psi_full);
        self.chain.update(&state.head_pose, &self.psi_full);
        self.rows.compute(&self.chain);
        self.rows
            .phase_matrices(mode, phase, &mut self.a, &mut self.b);
    }

    /// `A_p` and `B_p` of the last [`JointInput::build`].
    pub fn matrices(&self) -> (&MatX, &MatX) {
        (&self.a, &self.b)
    }

    /// The chain of the last [`JointInput::build`].
    pub fn chain(&self) -> &Chain {
        &self.chain
    }

    /// `V` and `η` for the model of the last build.
    pub fn evaluate(
        &mut self,
        state: &ModelState,
        mode: &Mode,
        phase: ModelPhase,
        params: &ControlParams,
    ) -> Evaluation {
        self.evaluator.evaluate(
            &state.head_pose,
            &state.psi,
            mode,
            phase,
            &self.a,
            &self.b,
            params,
        )
    }

    /// The terms of `V` only (no gradient) for the model of the last build.
    pub fn terms(&mut self, state: &ModelState, params: &ControlParams) -> Terms {
        self.evaluator.terms(&state.psi, &self.a, &self.b, params)
    }

    /// One control step, Eq. (12)–(14) and (22).
    pub fn step(
        &mut self,
        state: &ModelState,
        mode: &Mode,
        phase: ModelPhase,
        target: &Target,
        params: &ControlParams,
    ) -> StepOutput {
        self.build(state, mode, phase);
        let w = controlled_variable(&self.chain, phase);
        let err = tracking_error(&target.w, &w);
        let reference = VecX::from_iterator(
            w.len(),
            (0..w.len())
                .map(|i| target.w_rate.get(i).copied().unwrap_or(0.0) + params.k_p_at(i) * err[i]),
        );
        let b_pinv = pinv(&self.b);
        let u_c = &b_pinv * (&self.a * reference);
        let ev = self.evaluate(state, mode, phase, params);
        let dof = self.geometry.model_dof();
        let projector = MatX::identity(dof, dof) - &b_pinv * &self.b;
        let u_ker = (projector * &ev.eta) * params.k_v;
        let raw = &u_c + &u_ker;
        let u_norm = raw.norm();
        // A NaN norm (a degenerate model) counts as excessive too.
        let limited = u_norm.is_nan() || u_norm > params.u_lim;
        let u = if limited { VecX::zeros(dof) } else { raw };
        let w_rate = (pinv(&self.a) * (&self.b * &u)).iter().copied().collect();
        StepOutput {
            u_c,
            u_ker,
            u,
            u_norm,
            limited,
            terms: ev.terms,
            eta: ev.eta,
            w,
            w_rate,
        }
    }
}

/// Integrates a model state over `dt_s` under input `u` through the model's own prediction
/// `ṗ_h = (A_p⁺ B_p u)[0..6]` — the closed loop the paper uses both to predict (Sec. 5.2) and to
/// estimate the head pose (Sec. 6).
pub fn integrate(state: &mut ModelState, output: &StepOutput, dt_s: f64) {
    for (p, u) in state.psi.iter_mut().zip(output.u.iter()) {
        *p += u * dt_s;
    }
    for (p, r) in state.head_pose.iter_mut().zip(&output.w_rate) {
        *p += r * dt_s;
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::kinematics::tests::check_value_posture;

    #[test]
    fn check_value_input_norm() {
        let (g, p, psi) = check_value_posture();
        let mut ji = JointInput::new(&g);
        let params = ControlParams {
            k_v: 0.0,
            ..Default::default()
        };
        let state = ModelState { head_pose: p, psi };
        let mode: Mode = "LLGGGLGGLLGGLLG".parse().unwrap();
        let target = Target {
            w: p.to_vec(),
            w_rate: vec![0.02, 0.0, 0.01, 0.0, 0.0, 0.05],
        };
        let out = ji.step(&state, &mode, ModelPhase::HeadPose, &target, &params);
        assert!((out.u_c.norm() - 0.21405).abs() < 1e-5);
        assert!(!out.limited);
        // The model reproduces the commanded head rate (A full column rank, B full row rank).
        for (a, b) in out.w_rate.iter().zip(&target.w_rate) {
            assert!((a - b).abs() < 1e-9);
        }
    }

    #[test]
    fn input_limit_zeroes_the_input() {
        let (g, p, psi) = check_value_posture();
        let mut ji = JointInput::new(&g);
        let params = ControlParams {
            k_v: 0.0,
            u_lim: 0.1,
            ..Default::default()
        };
        let state = ModelState { head_pose: p, psi };
        let mode: Mode = "LLGGGLGGLLGGLLG".parse().unwrap();
        let target = Target {
            w: p.to_vec(),
            w_rate: vec![0.02, 0.0, 0.01, 0.0, 0.0, 0.05],
        };
        let out = ji.step(&state, &mode, ModelPhase::HeadPose, &target, &params);
        assert!(out.limited);
        assert!((out.u_norm - 0.21405).abs() < 1e-5);
        assert_eq!(out.u.norm(), 0.0);
        assert!(out.w_rate.iter().all(|r| r.abs() < 1e-15));
    }

    #[test]
    fn closed_loop_converges_with_kp() {
        // Eq. (17): with K_p > 0 on a fixed mode, w → w_d.
        let (g, p, psi) = check_value_posture();
        let mut ji = JointInput::new(&g);
        let params = ControlParams {
            k_p: vec![1.0],
            k_v: 0.0,
            ..Default::default()
        };
        let mode: Mode = "LLGGGLGGLLGGLLG".parse().unwrap();
        let mut goal = p;
        goal[0] += 0.03;
        goal[2] += 0.02;
        goal[5] += 0.1;
        let target = Target::hold(&goal);
        let mut state = ModelState { head_pose: p, psi };
        for _ in 0..80 {
            let out = ji.step(&state, &mode, ModelPhase::HeadPose, &target, &params);
            assert!(!out.limited);
            integrate(&mut state, &out, params.t_s);
        }
        // Re-derive the head pose from the joints that moved through the model: the estimate
        // integrates A⁺Bu, so compare it with the goal.
        let err: f64 = tracking_error(&goal, &state.head_pose)
            .iter()
            .map(|e| e * e)
            .sum::<f64>()
            .sqrt();
        assert!(err < 1e-3, "error {err}");
    }

    #[test]
    fn kernel_step_does_not_decrease_v() {
        // Eq. (16): with u_c = 0, a small step along u_ker does not decrease V.
        let (g, p, mut psi) = check_value_posture();
        psi[1] = -1.5; // pitch joint 2 beyond its threshold: V1 < 0 and its gradient acts
        let params = ControlParams::default();
        for (mode, phase, w_len) in [
            ("LLGGGLGGLLGGLLG", ModelPhase::HeadPose, 6),
            ("LLGLLGGLGLGLGLL", ModelPhase::TwoPoint, 9),
        ] {
            let mode: Mode = mode.parse().unwrap();
            let mut ji = JointInput::new(&g);
            let state = ModelState {
                head_pose: p,
                psi: psi.clone(),
            };
            ji.build(&state, &mode, phase);
            let w = controlled_variable(ji.chain(), phase);
            assert_eq!(w.len(), w_len);
            let out = ji.step(&state, &mode, phase, &Target::hold(&w), &params);
            assert!(out.u_c.norm() < 1e-12);
            assert!(out.u_ker.norm() > 1e-6);
            let v0 = out.terms.v;
            let dt = 1e-4;
            let mut moved = state.clone();
            integrate(&mut moved, &out, dt);
            ji.build(&moved, &mode, phase);
            let v1 = ji.terms(&moved, &params).v;
            assert!(v1 >= v0, "{mode}: V went from {v0} to {v1}");
        }
    }

    #[test]
    fn joint_limit_avoidance_raises_v1() {
        let (g, p, mut psi) = check_value_posture();
        psi[0] = 1.35; // yaw joint 1 beyond 10π/27
        let params = ControlParams::default();
        let mode: Mode = "LLGGGLGGLLGGLLG".parse().unwrap();
        let mut ji = JointInput::new(&g);
        let mut state = ModelState { head_pose: p, psi };
        ji.build(&state, &mode, ModelPhase::HeadPose);
        let hold = Target::hold(&controlled_variable(ji.chain(), ModelPhase::HeadPose));
        let first = ji
            .step(&state, &mode, ModelPhase::HeadPose, &hold, &params)
            .terms
            .v1;
        assert!(first < 0.0);
        let mut last = first;
        for _ in 0..40 {
            let out = ji.step(&state, &mode, ModelPhase::HeadPose, &hold, &params);
            assert!(out.terms.v1 >= last - 1e-12, "V1 decreased");
            last = out.terms.v1;
            integrate(&mut state, &out, params.t_s);
        }
        assert!(last > 0.5 * first, "V1 went from {first} to {last}");
    }
}
