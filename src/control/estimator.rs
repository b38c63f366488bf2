//! The head pose estimator (Sec. 6): the head pose cannot be measured on the real robot, so it is
//! integrated through the model of the selected mode — the closed loop the paper uses.
//!
//! Two sources of joint motion, chosen by [`EstimateSource`]:
//! - `Commanded` (the paper): `ṗ_h = (A_p⁺ B_p u)[0..6]` with the commanded input `u`;
//! - `Measured`: the same map applied to the measured joint motion `Δψ~ / Δt`, which follows the
//!   servos' real lag at the price of quantisation noise.

use crate::kinematics::rank::pinv;
use crate::kinematics::{Chain, Geometry, Mode, ModelPhase, ModelRows};
use crate::math::VecX;

/// Which joint motion drives the estimate.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, serde::Serialize, serde::Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum EstimateSource {
    #[default]
    Commanded,
    Measured,
}

/// The estimated head pose.
#[derive(Debug, Clone)]
pub struct Estimator {
    geometry: Geometry,
    pub head_pose: [f64; 6],
    pub source: EstimateSource,
}

impl Estimator {
    /// Starts from a known head pose (the initial posture).
    pub fn new(geometry: &Geometry, head_pose: [f64; 6], source: EstimateSource) -> Self {
        Estimator {
            geometry: geometry.clone(),
            head_pose,
            source,
        }
    }

    /// Integrates a head-pose rate (the model's `A_p⁺B_p u`, first 6 entries) over `dt_s`.
    pub fn advance_with_rate(&mut self, head_rate: &[f64], dt_s: f64) {
        for (p, r) in self.head_pose.iter_mut().zip(head_rate) {
            *p += r * dt_s;
        }
    }

    /// Integrates the measured joint motion from `psi_before` to `psi_after` (model joints)
    /// through the model of `mode` at the midpoint posture.
    pub fn advance_with_joints(
        &mut self,
        psi_before: &[f64],
        psi_after: &[f64],
        mode: &Mode,
        phase: ModelPhase,
    ) {
        let mid: Vec<f64> = psi_before
            .iter()
            .zip(psi_after)
            .map(|(a, b)| 0.5 * (a + b))
            .collect();
        let chain = Chain::from_model(&self.geometry, &self.head_pose, &mid);
        let (a, b) = ModelRows::of(&chain).matrices(mode, phase);
        let dpsi = VecX::from_iterator(
            mid.len(),
            psi_after.iter().zip(psi_before).map(|(x, y)| x - y),
        );
        let dw = pinv(&a) * (b * dpsi);
        for (p, d) in self.head_pose.iter_mut().zip(dw.iter()) {
            *p += d;
        }
    }

    /// The estimated tail pose `p~_t` from the estimated head pose and model joints.
    pub fn tail_pose(&self, psi_model: &[f64]) -> [f64; 3] {
        Chain::from_model(&self.geometry, &self.head_pose, psi_model).tail_pose()
    }
}
