//! The bound on every commanded joint step: no goal a backend sends moves a joint by more than
//! its speed limit times the control cycle from the goal it sent before.
//!
//! Every backend passes its servo goals (after the lift mapping, [`super::lift::apply`])
//! through one [`StepLimiter`] before they reach the servos, so nothing a mission says, and no
//! mode switch, can make a servo jump. The bound of joint k per command is
//! `Δ_k = ψ̇_max,k · Δt`, with `ψ̇_max,k` from the robot file (`joint_speed_limits`, default
//! 2.0 rad/s, the paper's `u_lim`, Eq. 22) and `Δt` the time the goal is for: the control cycle
//! `t_s` on the servo bus, the simulated time since the previous command (at least `t_s`) in the
//! simulator. The first command is bounded against the posture the backend started from. A goal
//! that the bound cuts is approached by `Δ_k` per command until it is reached (a rate limit, not
//! a refusal).

use crate::robot::Robot;

/// Bounds the change of each joint goal per command.
#[derive(Debug, Clone, PartialEq)]
pub struct StepLimiter {
    /// Largest speed of each joint (rad/s).
    speed_rad_s: Vec<f64>,
    /// The goals sent last (or the starting posture).
    last_rad: Vec<f64>,
}

impl StepLimiter {
    /// A limiter for `robot`, starting from the posture `start_rad`.
    pub fn new(robot: &Robot, start_rad: &[f64]) -> StepLimiter {
        StepLimiter {
            speed_rad_s: (1..=robot.joint_count())
                .map(|k| robot.joint_speed_limit_rad_s(k))
                .collect(),
            last_rad: start_rad.to_vec(),
        }
    }

    /// The largest speed of joint `k` (1-based, rad/s).
    pub fn speed_rad_s(&self, k: usize) -> f64 {
        self.speed_rad_s[k - 1]
    }

    /// Bounds `goals_rad` in place to within `speed · dt_s` of the goals sent last and
    /// remembers them as sent. Returns whether the bound cut any goal. Non-finite goals are the
    /// caller's to refuse first; one here is replaced by the last goal.
    pub fn limit(&mut self, goals_rad: &mut [f64], dt_s: f64) -> bool {
        let dt_s = if dt_s.is_finite() && dt_s > 0.0 {
            dt_s
        } else {
            0.0
        };
        let mut cut = false;
        for ((g, last), speed) in goals_rad
            .iter_mut()
            .zip(&mut self.last_rad)
            .zip(&self.speed_rad_s)
        {
            let max = speed * dt_s;
            let bounded = if g.is_finite() {
                g.clamp(*last - max, *last + max)
            } else {
                *last
            };
            cut |= bounded != *g;
            *g = bounded;
            *last = bounded;
        }
        cut
    }

    /// The goals sent last (rad).
    pub fn last_rad(&self) -> &[f64] {
        &self.last_rad
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_jump_becomes_a_ramp_at_the_speed_limit() {
        let robot = crate::robot::tests::paper_robot();
        let n = robot.joint_count();
        let mut l = StepLimiter::new(&robot, &vec![0.0; n]);
        // Joint 6 (pitch) asked to jump by 1.14 rad, joint 1 (yaw) by a small step.
        let mut goal = vec![0.0; n];
        goal[5] = -1.14;
        goal[0] = 0.05;
        let mut sent = Vec::new();
        let mut cuts = 0;
        for _ in 0..10 {
            let mut g = goal.clone();
            cuts += usize::from(l.limit(&mut g, 0.1));
            sent.push(g);
        }
        let max6 = l.speed_rad_s(6) * 0.1;
        assert!((max6 - 0.2).abs() < 1e-12);
        assert_eq!(sent[0][0], 0.05, "a small step passes unchanged");
        assert!((sent[0][5] + 0.2).abs() < 1e-12);
        assert!((sent[4][5] + 1.0).abs() < 1e-12);
        assert_eq!(sent[5][5], -1.14, "reached after six commands");
        for w in sent.windows(2) {
            for (a, b) in w[0].iter().zip(&w[1]) {
                assert!((a - b).abs() <= max6 + 1e-15);
            }
        }
        assert_eq!(
            cuts, 5,
            "cut on the five commands before the goal is reached"
        );
    }

    #[test]
    fn a_non_finite_goal_holds_the_last_one() {
        let robot = crate::robot::tests::paper_robot();
        let n = robot.joint_count();
        let mut l = StepLimiter::new(&robot, &vec![0.3; n]);
        let mut g = vec![0.3; n];
        g[2] = f64::NAN;
        g[3] = f64::INFINITY;
        assert!(l.limit(&mut g, 0.1));
        assert_eq!(g[2], 0.3);
        assert_eq!(g[3], 0.3);
    }
}
