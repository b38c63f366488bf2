//! The evaluation function `V` (Eq. 23–30) and its gradient `η = ∂V/∂ψ~` (Eq. 15).
//!
//! `V = w1·V1 + w2·V2 + w3·V3` with `V1 = −Σ_k f(c_k, |ψ_k|)` over all `2n−1` joints (Eq. 24,
//! 29, 30), `V2 = det(A_pᵀA_p)` (Eq. 25) and `V3 = det(B_pB_pᵀ)` (Eq. 26).
//!
//! ## How η is computed
//! - `∂V1/∂ψ~` is analytic: `−2 (|ψ_k| − c_k) sign(ψ_k)` where `|ψ_k| > c_k`.
//! - `∂V2/∂ψ_j = 2 tr(adj(AᵀA) Aᵀ ∂A/∂ψ_j)` and `∂V3/∂ψ_j = 2 tr(adj(BBᵀ) ∂B/∂ψ_j Bᵀ)` (Jacobi's
//!   formula with the adjugate, which stays defined at singular postures; the adjugates come from
//!   the SVD of `A` and `B`). The matrix derivatives `∂A/∂ψ_j`, `∂B/∂ψ_j` are **central finite
//!   differences** of the analytic rows (step `fd_step_rad`, default 1e-6 rad): the constraint
//!   rows are analytic, their derivatives are not. The tests compare η with an independent central
//!   difference of the scalar `V`.
//! - `p_h` is held fixed (Eq. 16 splits `dV/dt` that way).

use crate::control::params::ControlParams;
use crate::kinematics::{Chain, Geometry, Mode, ModelPhase, ModelRows};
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

/// Singular values and the adjugate-times-matrix products that Jacobi's formula needs.
fn det_and_gradient_factor(m: &MatX, by_rows: bool) -> (f64, MatX) {
    // by_rows = false: M = AᵀA (columns), returns (det, A·adj(AᵀA)).
    // by_rows = true:  N = BBᵀ (rows),    returns (det, adj(BBᵀ)·B).
    let (rows, cols) = m.shape();
    let full = if by_rows { rows } else { cols };
    if (by_rows && rows > cols) || (!by_rows && rows < cols) {
        return (0.0, MatX::zeros(rows, cols));
    }
    let svd = m.clone().svd(true, true);
    let (Some(u), Some(v_t)) = (svd.u, svd.v_t) else {
        return (0.0, MatX::zeros(rows, cols));
    };
    let s = &svd.singular_values;
    let sq: Vec<f64> = s.iter().map(|x| x * x).collect();
    let det: f64 = sq.iter().product();
    // adj entries: product of all squared singular values but the i-th.
    let cof: Vec<f64> = (0..full)
        .map(|i| (0..full).filter(|&k| k != i).map(|k| sq[k]).product())
        .collect();
    if by_rows {
        // B = U Σ Vᵀ, adj(BBᵀ) = U diag(cof) Uᵀ, adj·B = U diag(cof·σ) Vᵀ.
        let mut scaled = v_t.clone();
        for i in 0..full {
            let f = cof[i] * s[i];
            scaled.row_mut(i).scale_mut(f);
        }
        (det, &u * scaled)
    } else {
        // A = U Σ Vᵀ, adj(AᵀA) = V diag(cof) Vᵀ, A·adj = U diag(σ·cof) Vᵀ.
        let mut scaled = u.clone();
        for i in 0..full {
            let f = cof[i] * s[i];
            scaled.column_mut(i).scale_mut(f);
        }
        (det, scaled * &v_t)
    }
}

/// Reusable buffers for evaluating `V` and `η` at one posture and mode.
#[derive(Debug, Clone)]
pub struct Evaluator {
    geometry: Geometry,
    chain: Chain,
    rows: ModelRows,
    psi_full: Vec<f64>,
    psi_model: Vec<f64>,
    a_plus: MatX,
    a_minus: MatX,
    b_plus: MatX,
    b_minus: MatX,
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
            chain: Chain::from_model(geometry, &[0.0; 6], &vec![0.0; dof]),
            rows: ModelRows::new(geometry),
            psi_full: vec![0.0; geometry.joint_count()],
            psi_model: vec![0.0; dof],
            a_plus: MatX::zeros(0, 0),
            a_minus: MatX::zeros(0, 0),
            b_plus: MatX::zeros(0, 0),
            b_minus: MatX::zeros(0, 0),
        }
    }

    /// The terms of `V` for matrices already built at the posture `ψ~` (model joints).
    pub fn terms(
        &mut self,
        psi_model: &[f64],
        a: &MatX,
        b: &MatX,
        params: &ControlParams,
    ) -> Terms {
        self.geometry.expand_model(psi_model, &mut self.psi_full);
        let v1 = v1(&self.psi_full, params);
        let v2 = crate::kinematics::rank::gram_det_columns(a);
        let v3 = crate::kinematics::rank::gram_det_rows(b);
        Terms {
            v1,
            v2,
            v3,
            v: params.w_v[0] * v1 + params.w_v[1] * v2 + params.w_v[2] * v3,
        }
    }

    /// `V` and `η` at `(p_h, ψ~)` for `mode` in `phase`, given that mode's `A_p`, `B_p` at the
    /// same posture.
    #[allow(clippy::too_many_arguments)]
    pub fn evaluate(
        &mut self,
        head_pose: &[f64; 6],
        psi_model: &[f64],
        mode: &Mode,
        phase: ModelPhase,
        a: &MatX,
        b: &MatX,
        params: &ControlParams,
    ) -> Evaluation {
        let terms = self.terms(psi_model, a, b, params);
        let dof = self.geometry.model_dof();
        let mut eta = VecX::zeros(dof);
        // ∂V1/∂ψ~, analytic.
        for (j, k) in self.geometry.model_joints().into_iter().enumerate() {
            let p = psi_model[j];
            let c = threshold(k, params);
            if p.abs() > c {
                eta[j] += params.w_v[0] * (-2.0 * (p.abs() - c) * p.signum());
            }
        }
        // ∂V2/∂ψ~ and ∂V3/∂ψ~ by Jacobi's formula with finite-difference matrix derivatives.
        let (_, ga) = det_and_gradient_factor(a, false);
        let (_, gb) = det_and_gradient_factor(b, true);
        let h = params.fd_step_rad;
        self.psi_model.copy_from_slice(psi_model);
        for j in 0..dof {
            for (sign, is_plus) in [(1.0, true), (-1.0, false)] {
                self.psi_model[j] = psi_model[j] + sign * h;
                self.geometry
                    .expand_model(&self.psi_model, &mut self.psi_full);
                self.chain.update(head_pose, &self.psi_full);
                self.rows.compute(&self.chain);
                let (am, bm) = if is_plus {
                    (&mut self.a_plus, &mut self.b_plus)
                } else {
                    (&mut self.a_minus, &mut self.b_minus)
                };
                self.rows.phase_matrices(mode, phase, am, bm);
            }
            self.psi_model[j] = psi_model[j];
            let mut dv2 = 0.0;
            for (g, (ap, am)) in ga.iter().zip(self.a_plus.iter().zip(self.a_minus.iter())) {
                dv2 += g * (ap - am);
            }
            let mut dv3 = 0.0;
            for (g, (bp, bm)) in gb.iter().zip(self.b_plus.iter().zip(self.b_minus.iter())) {
                dv3 += g * (bp - bm);
            }
            eta[j] += params.w_v[1] * 2.0 * dv2 / (2.0 * h) + params.w_v[2] * 2.0 * dv3 / (2.0 * h);
        }
        Evaluation { terms, eta }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::kinematics::tests::check_value_posture;

    fn v_at(
        g: &Geometry,
        p: &[f64; 6],
        psi: &[f64],
        mode: &Mode,
        phase: ModelPhase,
        params: &ControlParams,
    ) -> f64 {
        let rows = ModelRows::of(&Chain::from_model(g, p, psi));
        let (a, b) = rows.matrices(mode, phase);
        Evaluator::new(g).terms(psi, &a, &b, params).v
    }

    #[test]
    fn eta_matches_central_difference_of_v() {
        let (g, p, mut psi) = check_value_posture();
        psi[0] = 1.4; // beyond the yaw threshold 10π/27 ≈ 1.164, so V1 contributes
        psi[3] = -1.7; // beyond the pitch threshold 4π/9 ≈ 1.396
        let params = ControlParams::default();
        for (mode, phase) in [
            ("LLGGGLGGLLGGLLG", ModelPhase::HeadPose),
            ("LLGLLGGLGLGLGLL", ModelPhase::TwoPoint),
        ] {
            let mode: Mode = mode.parse().unwrap();
            let rows = ModelRows::of(&Chain::from_model(&g, &p, &psi));
            let (a, b) = rows.matrices(&mode, phase);
            let ev = Evaluator::new(&g).evaluate(&p, &psi, &mode, phase, &a, &b, &params);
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
                    "{mode} η[{j}] = {} vs {fd}",
                    ev.eta[j]
                );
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
