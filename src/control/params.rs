//! Controller parameters, with the paper's values (Sec. 6) as defaults.

use serde::{Deserialize, Serialize};

/// Every tuning knob of the controller. Loadable from YAML; a partial map keeps the defaults for
/// the fields it does not name, and unknown fields are rejected.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize, schemars::JsonSchema)]
#[serde(default, deny_unknown_fields)]
pub struct ControlParams {
    /// `K_p`, the gain on the tracking error `w_d − w` (1/s), one entry per controlled variable
    /// (6 in phase 1, 9 in phase 2; a single entry applies to all). Default 0: the paper's
    /// operator gave `ẇ_d` directly (Sec. 6).
    pub k_p: Vec<f64>,
    /// `k_v ≥ 0`, the gain of the redundancy input `u_ker` (Eq. 14). Default 1.0.
    pub k_v: f64,
    /// `t_σ`, the period of mode selection (s, Eq. 19). Default 1.0.
    pub t_sigma_s: f64,
    /// `u_lim`, the norm above which the input is set to zero (rad/s, Eq. 22). Default 2.0.
    pub u_lim: f64,
    /// `c_ψ,y`, the dead-zone threshold of the yaw joints in `V1` (rad, Eq. 30). Default 10π/27.
    pub c_yaw_rad: f64,
    /// `c_ψ,p`, the dead-zone threshold of the pitch joints in `V1` (rad, Eq. 30). Default 4π/9.
    pub c_pitch_rad: f64,
    /// `w_v`, the weights of `[V1, V2, V3]` (Eq. 23). Default `[1.5, 2e-3, 3e8]`.
    pub w_v: [f64; 3],
    /// `t_s`, the control cycle (s). Default 0.10.
    pub t_s: f64,
    /// Number of mode candidates of a generated mode set (`{ generate: k }`). Default 5 (Sec. 6).
    pub candidates: usize,
    /// Evaluate mode candidates in parallel (rayon). Default true.
    pub parallel: bool,
    /// How `η` contracts the matrix derivatives (`control::evaluation`). Default `analytic`.
    pub eta_method: EtaMethod,
    /// Central-difference step for `∂A/∂ψ~`, `∂B/∂ψ~` with `eta_method: finite_difference` (rad).
    /// Default 1e-6.
    pub fd_step_rad: f64,
    /// The least duration of the ramp by which a phase that commands joint angles directly
    /// (shape fitting, joint postures) blends in from the posture at its entry (s, minimum
    /// jerk; `mission::blend`). The ramp lasts longer where the joints' speed limits need it.
    /// Default 1.0; 0 blends only as fast as the speed limits allow.
    pub blend_in_s: f64,
}

/// How `η` gets the derivatives of `A_p`, `B_p` (docs/control.md).
#[derive(
    Debug, Clone, Copy, Default, PartialEq, Eq, Serialize, Deserialize, schemars::JsonSchema,
)]
#[serde(rename_all = "snake_case")]
pub enum EtaMethod {
    /// Closed form from the joint axes (`kinematics::row_gradient`).
    #[default]
    Analytic,
    /// Central differences of the rows, `2(n + n_h + 1)` forward kinematics: the reference.
    FiniteDifference,
}

impl Default for ControlParams {
    fn default() -> Self {
        use std::f64::consts::PI;
        ControlParams {
            k_p: vec![0.0],
            k_v: 1.0,
            t_sigma_s: 1.0,
            u_lim: 2.0,
            c_yaw_rad: 10.0 * PI / 27.0,
            c_pitch_rad: 4.0 * PI / 9.0,
            w_v: [1.5, 2e-3, 3e8],
            t_s: 0.10,
            candidates: 5,
            parallel: true,
            eta_method: EtaMethod::Analytic,
            fd_step_rad: 1e-6,
            blend_in_s: 1.0,
        }
    }
}

/// A parameter set that cannot work.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
#[error("controller parameter {field}: {message}")]
pub struct ParamError {
    pub field: &'static str,
    pub message: String,
}

impl ControlParams {
    /// Checks ranges; the error names the field.
    pub fn validate(&self) -> Result<(), ParamError> {
        let err = |field, message: &str| {
            Err(ParamError {
                field,
                message: message.to_string(),
            })
        };
        if !(self.k_p.len() == 1 || self.k_p.len() == 6 || self.k_p.len() == 9) {
            return err("k_p", "give 1, 6 or 9 entries");
        }
        if self.k_p.iter().any(|k| !k.is_finite() || *k < 0.0) {
            return err("k_p", "entries must be finite and ≥ 0");
        }
        if !(self.k_v.is_finite() && self.k_v >= 0.0) {
            return err("k_v", "must be finite and ≥ 0");
        }
        if !(self.t_s.is_finite() && self.t_s > 0.0) {
            return err("t_s", "must be > 0");
        }
        if !(self.t_sigma_s.is_finite() && self.t_sigma_s >= self.t_s) {
            return err("t_sigma_s", "must be at least one control cycle t_s");
        }
        if !(self.u_lim.is_finite() && self.u_lim > 0.0) {
            return err("u_lim", "must be > 0");
        }
        if self.candidates == 0 {
            return err("candidates", "must be ≥ 1");
        }
        if !(self.fd_step_rad > 0.0 && self.fd_step_rad < 1e-2) {
            return err("fd_step_rad", "must be in (0, 0.01)");
        }
        if self.w_v.iter().any(|w| !w.is_finite()) {
            return err("w_v", "weights must be finite");
        }
        if !(self.blend_in_s.is_finite() && self.blend_in_s >= 0.0) {
            return err("blend_in_s", "must be finite and ≥ 0");
        }
        Ok(())
    }

    /// `K_p` entry for controlled variable `i`.
    pub fn k_p_at(&self, i: usize) -> f64 {
        if self.k_p.len() == 1 {
            self.k_p[0]
        } else {
            self.k_p.get(i).copied().unwrap_or(0.0)
        }
    }

    /// Number of control cycles per mode-selection period, `round(t_σ / t_s)` (at least 1).
    pub fn cycles_per_selection(&self) -> usize {
        ((self.t_sigma_s / self.t_s).round() as usize).max(1)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn partial_yaml_keeps_defaults() {
        let p: ControlParams = serde_yaml::from_str("k_p: [1.0]\nu_lim: 3.0\n").unwrap();
        assert_eq!(p.u_lim, 3.0);
        assert_eq!(p.k_v, 1.0);
        assert!(p.validate().is_ok());
        assert!(serde_yaml::from_str::<ControlParams>("u_limit: 3.0\n").is_err());
        let bad = ControlParams {
            t_sigma_s: 0.01,
            ..Default::default()
        };
        assert_eq!(bad.validate().unwrap_err().field, "t_sigma_s");
    }
}
