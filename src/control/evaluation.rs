//! The evaluation function `V` (Eq. 23–30) and its gradient `η = ∂V/∂ψ~` (Eq. 15).
//!
//! `V = w1·V1 + w2·V2 + w3·V3` with `V1 = −Σ_k f(c_k, |ψ_k|)` over all `2n−1` joints (Eq. 24,
//! 29, 30), `V2 = det(A_pᵀA_p)` (Eq. 25) and `V3 = det(B_pB_pᵀ)` (Eq. 26).
//!
//! ## How η is computed
//! - `∂V1/∂ψ~` is analytic: `−2 (|ψ_k| − c_k) sign(ψ_k)` where `|ψ_k| > c_k`.
//! - `∂V2/∂ψ_j = 2 tr(adj(AᵀA) Aᵀ ∂A/∂ψ_j)` and `∂V3/∂ψ_j = 2 tr(adj(BBᵀ) ∂B/∂ψ_j Bᵀ)` (Jacobi's
//!   formula with the adjugate, which stays defined at singular postures; the adjugate factors
//!   come from the SVDs of `A` and `B`, [`Factored`]). Both are contractions
//!   `Σ W ∘ ∂M/∂ψ_j` with fixed weights `W`, which [`RowGradient`] evaluates **analytically**
//!   from the joint axes, without forming any `∂M/∂ψ_j` (default, [`EtaMethod::Analytic`]).
//! - [`EtaMethod::FiniteDifference`] is a reference: central differences of the
//!   analytic rows with step `fd_step_rad` (2·(n+n_h+1) forward kinematics per `η`).
//! - The tests compare η, by either method, with an independent central difference of the scalar
//!   `V`.
//! - `p_h` is held fixed (Eq. 16 splits `dV/dt` that way).

use crate::control::factor::Factored;
use crate::control::params::{ControlParams, EtaMethod};
use crate::kinematics::{Chain, Geometry, Mode, ModelPhase, ModelRows, RowGradient};
use crate::math::{MatX, VecX};

/// The three terms of `V`, unweighted, and the weighted sum.
#[derive(Debug, Clone, Copy, Default, PartialEq, serde::Serialize)]
pub struct Terms {
    pub v1: f64,
    pub v2: f64,
    pub v3: f64,
    /// `w_v · [V1, V2, V3]`.
    pub v: f64,
}

impl Terms {
    /// The weighted terms `V'_i = w_i V_i` (Fig. 9(b)).
    pub fn weighted(&self, params: &ControlParams) -> [f64; 3] {
        [
            params.w_v[0] * self.v1,
            params.w_v[1] * self.v2,
            params.w_v[2] * self.v3,
        ]
    }
}

/// `f(x, y)` of Eq. (29): `(y − x)²` if `x < y`, else 0.
pub fn dead_zone(x: f64, y: f64) -> f64 {
    if x < y {
        (y - x) * (y - x)
    } else {
        0.0
    }
}

/// `V1` of Eq. (24) over all joints `ψ` (joint k at index k−1).
pub fn v1(psi_full: &[f64], params: &ControlParams) -> f64 {
    -psi_full
        .iter()
        .enumerate()
        .map(|(k0, p)| dead_zone(threshold(k0 + 1, params), p.abs()))
        .sum::<f64>()
}

/// `c_ψ,k` of Eq. (30): the yaw threshold for odd k, the pitch threshold for even k.
pub fn threshold(joint: usize, params: &ControlParams) -> f64 {
    if joint % 2 == 1 {
        params.c_yaw_rad
    } else {
        params.c_pitch_rad
    }
}

/// Reusable buffers for evaluating `V` and `η` at one posture and mode.
#[derive(Debug, Clone)]
pub struct Evaluator {
    geometry: Geometry,
    psi_full: Vec<f64>,
    model_joints: Vec<usize>,
    gradient: RowGradient,
    gradient_out: Vec<f64>,
    /// Buffers of the finite-difference reference ([`EtaMethod::FiniteDifference`]).
    fd: FiniteDifference,
}

/// `V`, its terms and `η` at one posture for one mode.
#[derive(Debug, Clone)]
pub struct Evaluation {
    pub terms: Terms,
    /// `η = ∂V/∂ψ~` (Eq. 15).
    pub eta: VecX,
}

impl Evaluator {
    pub fn new(geometry: &Geometry) -> Self {
        let dof = geometry.model_dof();
        Evaluator {
            geometry: geometry.clone(),
            psi_full: vec![0.0; geometry.joint_count()],
            model_joints: geometry.model_joints(),
            gradient: RowGradient::new(geometry),
            gradient_out: vec![0.0; dof],
            fd: FiniteDifference::new(geometry),
        }
    }

    /// The terms of `V` at the posture `ψ~` (model joints), from the SVDs of that posture's
    /// `A_p` (`fa`) and `B_p` (`fb`).
    pub fn terms(
        &mut self,
        psi_model: &[f64],
        fa: &Factored,
        fb: &Factored,
        params: &ControlParams,
    ) -> Terms {
        self.geometry.expand_model(psi_model, &mut self.psi_full);
        let v1 = v1(&self.psi_full, params);
        let v2 = fa.gram_det(false);
        let v3 = fb.gram_det(true);
        Terms {
            v1,
            v2,
            v3,
            v: params.w_v[0] * v1 + params.w_v[1] * v2 + params.w_v[2] * v3,
        }
    }

    /// `η` at the chain's posture for `mode` in `phase`, written into `eta` (length `n + n_h + 1`),
    /// given the SVDs `(fa, fb)` of that posture's `A_p`, `B_p`. `(w_a, w_b)` are buffers for
    /// Jacobi's weights `W_A = 2 w2 A·adj(AᵀA)`, `W_B = 2 w3 adj(BBᵀ)·B` (resized to the shapes
    /// of `A_p`, `B_p` if needed). Allocation-free with [`EtaMethod::Analytic`] once the buffers
    /// fit.
    #[allow(clippy::too_many_arguments)]
    pub fn eta_into(
        &mut self,
        chain: &Chain,
        psi_model: &[f64],
        mode: &Mode,
        phase: ModelPhase,
        (fa, fb): (&Factored, &Factored),
        (w_a, w_b): (&mut MatX, &mut MatX),
        params: &ControlParams,
        eta: &mut VecX,
    ) {
        eta.fill(0.0);
        // ∂V1/∂ψ~, analytic.
        for (j, &k) in self.model_joints.iter().enumerate() {
            let p = psi_model[j];
            let c = threshold(k, params);
            if p.abs() > c {
                eta[j] += params.w_v[0] * (-2.0 * (p.abs() - c) * p.signum());
            }
        }
        // ∂V2/∂ψ~ and ∂V3/∂ψ~ by Jacobi's formula.
        fa.adjugate_factor(false, w_a);
        fb.adjugate_factor(true, w_b);
        w_a.scale_mut(2.0 * params.w_v[1]);
        w_b.scale_mut(2.0 * params.w_v[2]);
        match params.eta_method {
            EtaMethod::Analytic => {
                self.gradient
                    .compute(chain, mode, phase, w_a, w_b, &mut self.gradient_out)
            }
            EtaMethod::FiniteDifference => self.fd.contract(
                chain,
                psi_model,
                mode,
                phase,
                w_a,
                w_b,
                params.fd_step_rad,
                &mut self.gradient_out,
            ),
        }
        for (e, g) in eta.iter_mut().zip(&self.gradient_out) {
            *e += g;
        }
    }
}

/// The reference way of contracting the matrix derivatives: central differences of the rows,
/// `2(n + n_h + 1)` forward kinematics per `η`.
#[derive(Debug, Clone)]
struct FiniteDifference {
    geometry: Geometry,
    chain: Chain,
    rows: ModelRows,
    psi_full: Vec<f64>,
    psi_model: Vec<f64>,
    a: MatX,
    b: MatX,
}

impl FiniteDifference {
    fn new(geometry: &Geometry) -> Self {
        let dof = geometry.model_dof();
        FiniteDifference {
            geometry: geometry.clone(),
            chain: Chain::from_model(geometry, &[0.0; 6], &vec![0.0; dof]),
            rows: ModelRows::new(geometry),
            psi_full: vec![0.0; geometry.joint_count()],
            psi_model: vec![0.0; dof],
            a: MatX::zeros(0, 0),
            b: MatX::zeros(0, 0),
        }
    }

    /// `out_j = Σ W_A ∘ ∂A/∂ψ~_j + Σ W_B ∘ ∂B/∂ψ~_j` by central differences of step `h`.
    #[allow(clippy::too_many_arguments)]
    fn contract(
        &mut self,
        chain: &Chain,
        psi_model: &[f64],
        mode: &Mode,
        phase: ModelPhase,
        w_a: &MatX,
        w_b: &MatX,
        h: f64,
        out: &mut [f64],
    ) {
        let head_pose = chain.head_pose();
        self.psi_model.copy_from_slice(psi_model);
        for (j, o) in out.iter_mut().enumerate() {
            let mut sum = 0.0;
            for sign in [1.0, -1.0] {
                self.psi_model[j] = psi_model[j] + sign * h;
                self.geometry
                    .expand_model(&self.psi_model, &mut self.psi_full);
                self.chain.update(&head_pose, &self.psi_full);
                self.rows.compute(&self.chain);
                self.rows
                    .phase_matrices(mode, phase, &mut self.a, &mut self.b);
                let contracted: f64 = w_a
                    .iter()
                    .zip(self.a.iter())
                    .map(|(w, a)| w * a)
                    .sum::<f64>()
                    + w_b
                        .iter()
                        .zip(self.b.iter())
                        .map(|(w, b)| w * b)
                        .sum::<f64>();
                sum += sign * contracted;
            }
            self.psi_model[j] = psi_model[j];
            *o = sum / (2.0 * h);
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::kinematics::tests::check_value_posture;

    /// `V` straight from its definition (nalgebra's SVD), independent of [`Factored`].
    fn v_at(
        g: &Geometry,
        p: &[f64; 6],
        psi: &[f64],
        mode: &Mode,
        phase: ModelPhase,
        params: &ControlParams,
    ) -> f64 {
        use crate::kinematics::rank::{gram_det_columns, gram_det_rows};
        let rows = ModelRows::of(&Chain::from_model(g, p, psi));
        let (a, b) = rows.matrices(mode, phase);
        let mut full = vec![0.0; g.joint_count()];
        g.expand_model(psi, &mut full);
        params.w_v[0] * v1(&full, params)
            + params.w_v[1] * gram_det_columns(&a).unwrap()
            + params.w_v[2] * gram_det_rows(&b).unwrap()
    }

    #[test]
    fn eta_matches_central_difference_of_v() {
        let (g, p, mut psi) = check_value_posture();
        psi[0] = 1.4; // beyond the yaw threshold 10π/27 ≈ 1.164, so V1 contributes
        psi[3] = -1.7; // beyond the pitch threshold 4π/9 ≈ 1.396
        for method in [EtaMethod::Analytic, EtaMethod::FiniteDifference] {
            let params = ControlParams {
                eta_method: method,
                ..Default::default()
            };
            for (mode, phase) in [
                ("LLGGGLGGLLGGLLG", ModelPhase::HeadPose),
                ("LLGLLGGLGLGLGLL", ModelPhase::TwoPoint),
            ] {
                let mode: Mode = mode.parse().unwrap();
                let state = crate::control::ModelState {
                    head_pose: p,
                    psi: psi.clone(),
                };
                let mut ji = crate::control::JointInput::new(&g);
                ji.build(&state, &mode, phase);
                let ev = ji.evaluate(&state, &mode, phase, &params);
                let h = 1e-5;
                for j in 0..psi.len() {
                    let mut up = psi.clone();
                    let mut dn = psi.clone();
                    up[j] += h;
                    dn[j] -= h;
                    let fd = (v_at(&g, &p, &up, &mode, phase, &params)
                        - v_at(&g, &p, &dn, &mode, phase, &params))
                        / (2.0 * h);
                    let tol = 1e-4 * (1.0 + fd.abs());
                    assert!(
                        (ev.eta[j] - fd).abs() < tol,
                        "{method:?} {mode} η[{j}] = {} vs {fd}",
                        ev.eta[j]
                    );
                }
                assert!((ev.terms.v - v_at(&g, &p, &psi, &mode, phase, &params)).abs() < 1e-9);
            }
        }
    }

    #[test]
    fn v1_dead_zone() {
        let params = ControlParams::default();
        assert_eq!(v1(&[0.5, -0.5, 1.0], &params), 0.0);
        let over = params.c_yaw_rad + 0.1;
        assert!((v1(&[over, 0.0, 0.0], &params) + 0.01).abs() < 1e-12);
        assert!((v1(&[0.0, -(params.c_pitch_rad + 0.2), 0.0], &params) + 0.04).abs() < 1e-12);
    }
}
