//! Blending into a phase that commands joint angles directly (shape fitting, joint postures):
//! the commanded posture moves from the one at phase entry to the phase's own goals along a
//! minimum-jerk ramp, so a phase whose first goals differ from where the robot stands never
//! commands the difference at once.
//!
//! The commanded goal of joint k at phase time τ is
//! `ψ_k(τ) = ψ_k,entry + s(τ/T)·(ψ_k,phase(τ) − ψ_k,entry)`, with `s` the minimum-jerk law
//! (`s(0) = 0`, `s(1) = 1`, zero rate at both ends) and `T` the ramp's duration: the mission's
//! `blend_in_s`, lengthened where needed so that the ramp's peak speed `15/8·|Δ_k|/T` stays
//! within each joint's speed limit for the gap `Δ_k` the phase starts with. After `T` the
//! phase's goals pass unchanged. Model-based phases need no blend: their goals integrate a
//! bounded input from the posture at entry.

use crate::mission::spec::min_jerk;

/// Peak of the minimum-jerk law's rate, `max ds/dτ = 15/8`.
const MIN_JERK_PEAK_RATE: f64 = 15.0 / 8.0;

/// A ramp from the posture at phase entry into the phase's goals.
#[derive(Debug, Clone, PartialEq)]
pub struct Blend {
    from_rad: Vec<f64>,
    /// The ramp's duration (s); fixed on the first goals the phase gives.
    duration_s: Option<f64>,
    least_s: f64,
}

impl Blend {
    /// A ramp from `entry_rad` lasting at least `least_s` (0: only as long as the joints'
    /// speed limits need).
    pub fn new(entry_rad: &[f64], least_s: f64) -> Blend {
        Blend {
            from_rad: entry_rad.to_vec(),
            duration_s: None,
            least_s: least_s.max(0.0),
        }
    }

    /// The ramp's duration, once the first goals have fixed it (s).
    pub fn duration_s(&self) -> Option<f64> {
        self.duration_s
    }

    /// Blends `goals_rad` (the phase's own goals at phase time `phase_t_s`) in place;
    /// `speed_rad_s(k)` is the largest speed of joint k (1-based).
    pub fn apply(
        &mut self,
        phase_t_s: f64,
        goals_rad: &mut [f64],
        speed_rad_s: impl Fn(usize) -> f64,
    ) {
        let from = &self.from_rad;
        let least = self.least_s;
        let duration = *self.duration_s.get_or_insert_with(|| {
            goals_rad
                .iter()
                .zip(from)
                .enumerate()
                .map(|(i, (g, f))| MIN_JERK_PEAK_RATE * (g - f).abs() / speed_rad_s(i + 1))
                .filter(|t| t.is_finite())
                .fold(least, f64::max)
        });
        if duration <= 0.0 || phase_t_s >= duration {
            return;
        }
        let (s, _) = min_jerk(phase_t_s / duration);
        for (g, f) in goals_rad.iter_mut().zip(from) {
            *g = f + s * (*g - f);
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn starts_at_entry_ends_on_the_phase_and_keeps_the_speed_limit() {
        let entry = [0.0, 1.14, -0.2];
        let phase = [0.3, 0.0, -0.2];
        let mut b = Blend::new(&entry, 1.0);
        let speed = |_k: usize| 2.0;
        let dt = 0.1;
        let mut prev = entry.to_vec();
        let mut at = |t: f64| {
            let mut g = phase.to_vec();
            b.apply(t, &mut g, speed);
            g
        };
        let first = at(0.0);
        assert_eq!(
            first,
            entry.to_vec(),
            "the ramp starts at the entry posture"
        );
        // 15/8 · 1.14 / 2.0 = 1.069 s > the 1 s asked for.
        let mut t = dt;
        while t < 3.0 {
            let g = at(t);
            for (a, b) in g.iter().zip(&prev) {
                assert!(
                    (a - b).abs() <= 2.0 * dt + 1e-12,
                    "step {} at {t}",
                    (a - b).abs()
                );
            }
            prev = g;
            t += dt;
        }
        assert_eq!(
            prev,
            phase.to_vec(),
            "after the ramp the phase's goals pass"
        );
        assert!((b.duration_s().unwrap() - 15.0 / 8.0 * 1.14 / 2.0).abs() < 1e-12);
    }

    #[test]
    fn a_phase_that_starts_where_the_robot_stands_is_unchanged_after_the_least_time() {
        let entry = [0.1, 0.2];
        let mut b = Blend::new(&entry, 0.0);
        let mut g = entry.to_vec();
        b.apply(0.0, &mut g, |_| 2.0);
        assert_eq!(b.duration_s(), Some(0.0));
        assert_eq!(g, entry.to_vec());
    }
}
