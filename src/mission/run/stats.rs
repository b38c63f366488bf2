//! Running statistics of a run, turned into its [`Summary`] at the end.

use super::clock::CycleTiming;
use super::outcome::outcome_str;
use crate::backend::SimTruth;
use crate::control::estimator::Estimator;
use crate::mission::compile::reach::Reach;
use crate::mission::spec::Outcome;
use crate::telemetry::record::{PhaseSummary, Summary};

/// Where and when an extreme of the run was measured.
#[derive(Debug, Clone, PartialEq)]
struct At {
    value: f64,
    t_s: f64,
    phase: String,
}

/// A joint at or above this share of its limit is named in the diagnosis.
const NEAR_LIMIT: f64 = 0.95;

/// Running statistics for the summary.
pub(super) struct Stats {
    /// Largest `|ψ_k| / limit_k` measured.
    max_joint_ratio: f64,
    /// Smallest `V₂`, `V₃` of the joint input's evaluation terms.
    min_v2: f64,
    min_v3: f64,
    pub mode_switches: usize,
    pub last_mode: Option<String>,
    /// Largest door angle the simulator reported (rad).
    door_max_rad: Option<f64>,
    pub limit_trips: usize,
    collisions: usize,
    min_wall_clearance_m: Option<f64>,
    /// Largest distance between the estimated and the true head position (m).
    max_estimate_error_m: Option<f64>,
    /// Cycles past their due time, on the wall clock.
    missed_deadlines: usize,
    /// The longest cycle compute time (ms), on the wall clock.
    max_compute_ms: Option<f64>,
    /// The mission time (s) and phase of the cycle being measured.
    now: (f64, String),
    min_v2_at: Option<At>,
    min_v3_at: Option<At>,
    /// The first time the input limit was active.
    first_limit_at: Option<At>,
    /// The joint (number) nearest its limit and when.
    joint_at: Option<(usize, At)>,
    /// The robot's reach, against which the targets are measured.
    reach: Reach,
    /// The first target outside the reachable range: when, and what was wrong.
    out_of_reach_at: Option<(At, String)>,
}

impl Stats {
    /// Statistics of a run of a robot with this reach.
    pub(super) fn new(reach: Reach) -> Self {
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
            missed_deadlines: 0,
            max_compute_ms: None,
            now: (0.0, String::new()),
            min_v2_at: None,
            min_v3_at: None,
            first_limit_at: None,
            joint_at: None,
            reach,
            out_of_reach_at: None,
        }
    }

    /// The cycle measured next: mission time (s) and the phase in force.
    pub(super) fn at(&mut self, t_s: f64, phase: &str) {
        if self.now.1 != phase {
            self.now.1 = phase.to_string();
        }
        self.now.0 = t_s;
    }

    fn here(&self, value: f64) -> At {
        At {
            value,
            t_s: self.now.0,
            phase: self.now.1.clone(),
        }
    }

    /// Takes in the evaluation terms `V₂`, `V₃` of a model-based step and whether the input
    /// limit was active.
    pub(super) fn note_terms(&mut self, v2: f64, v3: f64, limited: bool) {
        if v2 < self.min_v2 {
            self.min_v2 = v2;
            self.min_v2_at = Some(self.here(v2));
        }
        if v3 < self.min_v3 {
            self.min_v3 = v3;
            self.min_v3_at = Some(self.here(v3));
        }
        if limited && self.first_limit_at.is_none() {
            self.first_limit_at = Some(self.here(1.0));
        }
    }

    /// Takes in the head (world `[x, y, z, R, P, Y]`) and tail (`[x, y, Y]`) targets of this
    /// cycle: the first one outside the robot's reach (`mission::compile::reach`, the rule
    /// `serpens check` warns with) is kept for the diagnosis.
    pub(super) fn note_targets(&mut self, head: Option<&[f64; 6]>, tail: Option<&[f64; 3]>) {
        if self.out_of_reach_at.is_some() {
            return;
        }
        let what = head
            .and_then(|h| self.reach.head_too_high(h[2]))
            .or_else(|| match (head, tail) {
                (Some(h), Some(t)) => self.reach.too_far_apart(h, t),
                _ => None,
            });
        if let Some(what) = what {
            self.out_of_reach_at = Some((self.here(0.0), what));
        }
    }

    /// What the run measured that explains an end other than `passed`: a target outside the
    /// reachable range, when the input limit first acted, where `V₂` and `V₃` were smallest, a
    /// joint at its limit.
    pub(super) fn diagnosis(&self) -> Vec<String> {
        let mut out = Vec::new();
        if let Some((a, what)) = &self.out_of_reach_at {
            out.push(format!(
                "a target outside the reachable range from {:.1} s in phase `{}`: {what}",
                a.t_s, a.phase
            ));
        }
        if let Some(a) = &self.first_limit_at {
            out.push(format!(
                "the input limit first acted at {:.1} s in phase `{}` ({} cycles in all)",
                a.t_s, a.phase, self.limit_trips
            ));
        }
        for (name, at, what) in [
            (
                "V2",
                &self.min_v2_at,
                "det(AᵀA), Eq. 25: near 0 at a singular configuration of A",
            ),
            (
                "V3",
                &self.min_v3_at,
                "det(BBᵀ), Eq. 26: near 0 at a singular configuration of B",
            ),
        ] {
            if let Some(a) = at {
                out.push(format!(
                    "smallest {name} ({what}): {:.3e} at {:.1} s in phase `{}`",
                    a.value, a.t_s, a.phase
                ));
            }
        }
        if let Some((k, a)) = &self.joint_at {
            if a.value >= NEAR_LIMIT {
                out.push(format!(
                    "joint {k} reached {:.0} % of its limit at {:.1} s in phase `{}`",
                    100.0 * a.value,
                    a.t_s,
                    a.phase
                ));
            }
        }
        out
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
        for (k0, (p, lim)) in psi.iter().zip(limits).enumerate() {
            let r = p.abs() / lim;
            if r > self.max_joint_ratio {
                self.max_joint_ratio = r;
                self.joint_at = Some((k0 + 1, self.here(r)));
            }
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

    /// Takes in a cycle's timing on the wall clock (`None` on simulated time).
    pub(super) fn observe_timing(&mut self, timing: Option<CycleTiming>) {
        if let Some(t) = timing {
            self.missed_deadlines += usize::from(t.missed_deadline);
            self.max_compute_ms = Some(
                self.max_compute_ms
                    .map_or(t.compute_ms, |m| m.max(t.compute_ms)),
            );
        }
    }

    /// The summary of a run that ended with `outcome` for `reason` at `duration_s`;
    /// `truth_diagnosis` from the simulator's truth, then (when it did not pass) the run's own.
    pub(super) fn summary(
        &self,
        outcome: Outcome,
        reason: String,
        duration_s: f64,
        phases: Vec<PhaseSummary>,
        sim_passed: Option<bool>,
        truth_diagnosis: Vec<String>,
    ) -> Summary {
        let finite_or_zero = |v: f64| if v.is_finite() { v } else { 0.0 };
        Summary {
            outcome: outcome_str(outcome).to_string(),
            reason,
            duration_s,
            phases,
            collisions: self.collisions,
            max_joint_ratio: self.max_joint_ratio,
            min_v2: finite_or_zero(self.min_v2),
            min_v3: finite_or_zero(self.min_v3),
            v_evaluated: self.min_v2.is_finite() || self.min_v3.is_finite(),
            diagnosis: if outcome == Outcome::Passed {
                truth_diagnosis
            } else {
                truth_diagnosis
                    .into_iter()
                    .chain(self.diagnosis())
                    .collect()
            },
            mode_switches: self.mode_switches,
            door_max_angle_rad: self.door_max_rad,
            limit_trips: self.limit_trips,
            max_estimate_error_m: self.max_estimate_error_m,
            min_wall_clearance_m: self.min_wall_clearance_m,
            sim_passed,
            missed_deadlines: self.missed_deadlines,
            max_compute_ms: self.max_compute_ms,
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    const REACH: Reach = Reach {
        head_z_max_m: 0.4,
        head_tail_max_m: 2.0,
    };

    fn cause(s: &Stats) -> Option<String> {
        s.diagnosis()
            .into_iter()
            .find(|l| l.starts_with("a target outside the reachable range"))
    }

    #[test]
    fn the_first_target_out_of_reach_is_named_with_its_time_and_phase() {
        let mut s = Stats::new(REACH);
        s.at(0.5, "lift");
        s.note_targets(Some(&[0.5, 0.0, 0.39, 0.0, 0.0, 0.0]), None);
        s.note_targets(Some(&[0.0; 6]), Some(&[-1.9, 0.0, 0.0]));
        assert_eq!(cause(&s), None, "within reach: {:?}", s.diagnosis());
        s.at(1.2, "lift");
        s.note_targets(Some(&[0.5, 0.0, 0.41, 0.0, 0.0, 0.0]), None);
        s.at(2.0, "other");
        s.note_targets(Some(&[0.0; 6]), Some(&[-2.5, 0.0, 0.0]));
        let line = cause(&s).expect("named");
        assert!(
            line.starts_with("a target outside the reachable range from 1.2 s in phase `lift`: the head target is 0.410 m high, above the 0.400 m"),
            "{line}"
        );
    }

    #[test]
    fn head_and_tail_targets_farther_apart_than_the_body_are_out_of_reach() {
        let mut s = Stats::new(REACH);
        s.at(3.0, "tail");
        s.note_targets(
            Some(&[1.0, 0.0, 0.1, 0.0, 0.0, 0.0]),
            Some(&[-1.1, 0.0, 0.0]),
        );
        let line = cause(&s).expect("named");
        assert!(
            line.contains("from 3.0 s in phase `tail`: the head and tail targets are 2.100 m apart, more than the 2.000 m"),
            "{line}"
        );
        // A head target alone (no tail) is never measured against the body's length.
        let mut s = Stats::new(REACH);
        s.note_targets(Some(&[9.0, 0.0, 0.1, 0.0, 0.0, 0.0]), None);
        assert_eq!(cause(&s), None);
    }
}
