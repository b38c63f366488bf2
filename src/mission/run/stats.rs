//! Running statistics of a run, turned into its [`Summary`] at the end.

use crate::backend::SimTruth;
use crate::control::estimator::Estimator;
use crate::telemetry::record::{PhaseSummary, Summary};

/// Running statistics for the summary.
pub(super) struct Stats {
    /// Largest `|ψ_k| / limit_k` measured.
    max_joint_ratio: f64,
    /// Smallest `V₂`, `V₃` of the joint input's evaluation terms.
    pub min_v2: f64,
    pub min_v3: f64,
    pub mode_switches: usize,
    pub last_mode: Option<String>,
    /// Largest door angle the simulator reported (rad).
    door_max_rad: Option<f64>,
    pub limit_trips: usize,
    collisions: usize,
    min_wall_clearance_m: Option<f64>,
    /// Largest distance between the estimated and the true head position (m).
    max_estimate_error_m: Option<f64>,
}

impl Stats {
    pub(super) fn new() -> Self {
        Stats {
            max_joint_ratio: 0.0,
            min_v2: f64::INFINITY,
            min_v3: f64::INFINITY,
            mode_switches: 0,
            last_mode: None,
            door_max_rad: None,
            limit_trips: 0,
            collisions: 0,
            min_wall_clearance_m: None,
            max_estimate_error_m: None,
        }
    }

    /// Takes in what was measured this tick: joints `psi` (rad) against their `limits` (rad),
    /// and the simulator's truth against the estimate.
    pub(super) fn observe(
        &mut self,
        psi: &[f64],
        limits: &[f64],
        truth: Option<&SimTruth>,
        estimator: &Estimator,
    ) {
        for (p, lim) in psi.iter().zip(limits) {
            self.max_joint_ratio = self.max_joint_ratio.max(p.abs() / lim);
        }
        if let Some(tr) = truth {
            self.collisions = tr.collisions;
            self.min_wall_clearance_m = tr.min_wall_clearance_m;
            if let Some(d) = tr.door_angle_rad {
                self.door_max_rad = Some(self.door_max_rad.map_or(d, |m: f64| m.max(d)));
            }
            let e = ((tr.head_pose[0] - estimator.head_pose[0]).powi(2)
                + (tr.head_pose[1] - estimator.head_pose[1]).powi(2)
                + (tr.head_pose[2] - estimator.head_pose[2]).powi(2))
            .sqrt();
            self.max_estimate_error_m =
                Some(self.max_estimate_error_m.map_or(e, |m: f64| m.max(e)));
        }
    }

    /// The summary of a run that ended with `outcome` for `reason` at `duration_s`.
    pub(super) fn summary(
        &self,
        outcome: &str,
        reason: String,
        duration_s: f64,
        phases: Vec<PhaseSummary>,
        sim_passed: Option<bool>,
    ) -> Summary {
        let finite_or_zero = |v: f64| if v.is_finite() { v } else { 0.0 };
        Summary {
            outcome: outcome.to_string(),
            reason,
            duration_s,
            phases,
            collisions: self.collisions,
            max_joint_ratio: self.max_joint_ratio,
            min_v2: finite_or_zero(self.min_v2),
            min_v3: finite_or_zero(self.min_v3),
            v_evaluated: self.min_v2.is_finite() || self.min_v3.is_finite(),
            mode_switches: self.mode_switches,
            door_max_angle_rad: self.door_max_rad,
            limit_trips: self.limit_trips,
            max_estimate_error_m: self.max_estimate_error_m,
            min_wall_clearance_m: self.min_wall_clearance_m,
            sim_passed,
        }
    }
}
