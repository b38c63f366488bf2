//! The head pose estimator (Sec. 6): the head pose cannot be measured on the real robot, so it is
//! integrated through the model of the selected mode — the closed loop the paper uses.
//!
//! Two sources of joint motion, chosen by [`EstimateSource`]:
//! - `Commanded` (the paper): `ṗ_h = (A_p⁺ B_p u)[0..6]` with the commanded input `u`;
//! - `Measured`: the same map applied to the measured joint motion `Δψ~ / Δt`, which follows the
//!   servos' real lag at the price of quantisation noise.
//!
//! The measured form needs the pseudo-inverse of `A_p`: if its SVD fails (a non-finite entry, or
//! no convergence in the iteration budget of [`crate::kinematics::rank`]),
//! [`Estimator::try_advance_with_joints`] returns the error and leaves the estimate where it was;
//! [`Estimator::advance_with_joints`] does the same and keeps the error for
//! [`Estimator::take_fault`].

use thiserror::Error;

use crate::kinematics::rank::{pinv, RankError};
use crate::kinematics::{Chain, Geometry, Mode, ModelPhase, ModelRows};
use crate::math::VecX;

/// Which joint motion drives the estimate.
#[derive(
    Debug,
    Clone,
    Copy,
    PartialEq,
    Eq,
    Default,
    serde::Serialize,
    serde::Deserialize,
    schemars::JsonSchema,
    clap::ValueEnum,
)]
#[serde(rename_all = "snake_case")]
pub enum EstimateSource {
    /// The commanded input through the mode's model (the paper's).
    #[default]
    Commanded,
    /// The measured joint motion through the mode's model: follows the servos' lag.
    Measured,
}

/// Why the estimate could not advance.
#[derive(Debug, Clone, PartialEq, Error)]
pub enum EstimatorError {
    #[error("head pose estimate through mode {mode} (phase {phase}): {source}")]
    Model {
        mode: Mode,
        phase: u32,
        source: RankError,
    },
}

/// The estimated head pose.
#[derive(Debug, Clone)]
pub struct Estimator {
    geometry: Geometry,
    pub head_pose: [f64; 6],
    pub source: EstimateSource,
    /// The first failure of [`Estimator::advance_with_joints`] not yet taken.
    fault: Option<EstimatorError>,
}

impl Estimator {
    /// Starts from a known head pose (the initial posture).
    pub fn new(geometry: &Geometry, head_pose: [f64; 6], source: EstimateSource) -> Self {
        Estimator {
            geometry: geometry.clone(),
            head_pose,
            source,
            fault: None,
        }
    }

    /// Integrates a head-pose rate (the model's `A_p⁺B_p u`, first 6 entries) over `dt_s`.
    pub fn advance_with_rate(&mut self, head_rate: &[f64], dt_s: f64) {
        for (p, r) in self.head_pose.iter_mut().zip(head_rate) {
            *p += r * dt_s;
        }
    }

    /// Integrates the measured joint motion from `psi_before` to `psi_after` (model joints)
    /// through the model of `mode` at the midpoint posture. On failure the estimate does not
    /// move and the error is returned.
    pub fn try_advance_with_joints(
        &mut self,
        psi_before: &[f64],
        psi_after: &[f64],
        mode: &Mode,
        phase: ModelPhase,
    ) -> Result<(), EstimatorError> {
        let mid: Vec<f64> = psi_before
            .iter()
            .zip(psi_after)
            .map(|(a, b)| 0.5 * (a + b))
            .collect();
        let chain = Chain::from_model(&self.geometry, &self.head_pose, &mid);
        let (a, b) = ModelRows::of(&chain).matrices(mode, phase);
        let a_pinv = pinv(&a).map_err(|source| EstimatorError::Model {
            mode: mode.clone(),
            phase: phase.number(),
            source,
        })?;
        let dpsi = VecX::from_iterator(
            mid.len(),
            psi_after.iter().zip(psi_before).map(|(x, y)| x - y),
        );
        let dw = a_pinv * (b * dpsi);
        for (p, d) in self.head_pose.iter_mut().zip(dw.iter()) {
            *p += d;
        }
        Ok(())
    }

    /// [`Estimator::try_advance_with_joints`], keeping a failure for [`Estimator::take_fault`]
    /// (the first one, until taken) instead of returning it; the estimate then does not move.
    pub fn advance_with_joints(
        &mut self,
        psi_before: &[f64],
        psi_after: &[f64],
        mode: &Mode,
        phase: ModelPhase,
    ) {
        if let Err(e) = self.try_advance_with_joints(psi_before, psi_after, mode, phase) {
            self.fault.get_or_insert(e);
        }
    }

    /// The failure kept by [`Estimator::advance_with_joints`], if any; clears it.
    pub fn take_fault(&mut self) -> Option<EstimatorError> {
        self.fault.take()
    }

    /// The estimated tail pose `p~_t` from the estimated head pose and model joints.
    pub fn tail_pose(&self, psi_model: &[f64]) -> [f64; 3] {
        self.chain(psi_model).tail_pose()
    }

    /// The estimated body: the chain placed at the estimated head pose with the model joints.
    pub fn chain(&self, psi_model: &[f64]) -> Chain {
        Chain::from_model(&self.geometry, &self.head_pose, psi_model)
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::kinematics::tests::check_value_posture;

    #[test]
    fn a_failed_model_leaves_the_estimate_and_reports_why() {
        let (g, p, psi) = check_value_posture();
        let mode: Mode = "LLGGGLGGLLGGLLG".parse().unwrap();
        let mut est = Estimator::new(&g, p, EstimateSource::Measured);
        let mut moved = psi.clone();
        moved[0] += 0.01;
        est.try_advance_with_joints(&psi, &moved, &mode, ModelPhase::HeadPose)
            .unwrap();
        assert_ne!(
            est.head_pose, p,
            "a yaw step of the head moves the estimate"
        );
        let before = est.head_pose;
        let mut bad = moved.clone();
        bad[3] = f64::NAN;
        let err = est
            .try_advance_with_joints(&moved, &bad, &mode, ModelPhase::HeadPose)
            .unwrap_err();
        assert!(matches!(
            err,
            EstimatorError::Model {
                source: RankError::NonFinite { .. },
                ..
            }
        ));
        assert_eq!(est.head_pose, before);
        est.advance_with_joints(&moved, &bad, &mode, ModelPhase::HeadPose);
        assert_eq!(est.head_pose, before);
        assert_eq!(est.take_fault(), Some(err));
        assert_eq!(est.take_fault(), None);
    }
}
