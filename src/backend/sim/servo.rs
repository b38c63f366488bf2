//! The joint servos: position servos with a bounded velocity, joint-limit clamps, an optional
//! first-order lag, and readings quantised like the Dynamixel encoder.
//!
//! Default speed: the XM540-W270-R (the paper's servo, Sec. 6) has a no-load speed of
//! 30 rev/min at 12.0 V (ROBOTIS e-Manual, XM540-W270-T/R specifications,
//! <https://emanual.robotis.com/docs/en/dxl/x/xm540-w270/>), i.e. π rad/s, and a resolution of
//! 4096 pulse/rev. Under load a real servo is slower; lower [`SimParams::servo_speed_rad_s`]
//! (crate::backend::sim::SimParams) to model that.

use super::rng::SplitMix64;

/// No-load speed of the XM540-W270-R at 12.0 V: 30 rev/min = π rad/s (ROBOTIS e-Manual).
pub const XM540_W270_NO_LOAD_SPEED_RAD_S: f64 = 30.0 * std::f64::consts::TAU / 60.0;

/// Encoder resolution of the X series: 4096 ticks per turn (ROBOTIS e-Manual).
pub const TICKS_PER_TURN: f64 = 4096.0;

/// One angle step of the encoder (rad).
pub const TICK_RAD: f64 = std::f64::consts::TAU / TICKS_PER_TURN;

/// Rounds an angle to the encoder grid (ties away from zero, as `f64::round`).
pub fn quantise(angle_rad: f64) -> f64 {
    (angle_rad / TICK_RAD).round() * TICK_RAD
}

/// The servos of every joint, joint k at index k−1.
#[derive(Debug, Clone)]
pub struct ServoBank {
    /// Actual (true) joint angles (rad).
    actual_rad: Vec<f64>,
    /// Goal angles after clamping to the limits (rad).
    goal_rad: Vec<f64>,
    /// Joint velocities of the last step (rad/s).
    velocity_rad_s: Vec<f64>,
    limit_rad: Vec<f64>,
    max_speed_rad_s: f64,
    lag_s: f64,
    noise_rad: f64,
    rng: SplitMix64,
}

impl ServoBank {
    /// Servos at `initial_rad` (clamped to the limits), holding that position as their goal.
    /// `limit_rad[k−1]` is the symmetric limit of joint k; `lag_s = 0` disables the lag,
    /// `noise_rad = 0` the reading noise.
    pub fn new(
        initial_rad: &[f64],
        limit_rad: Vec<f64>,
        max_speed_rad_s: f64,
        lag_s: f64,
        noise_rad: f64,
        seed: u64,
    ) -> Self {
        let actual: Vec<f64> = initial_rad
            .iter()
            .zip(&limit_rad)
            .map(|(q, lim)| q.clamp(-lim, *lim))
            .collect();
        ServoBank {
            goal_rad: actual.clone(),
            velocity_rad_s: vec![0.0; actual.len()],
            actual_rad: actual,
            limit_rad,
            max_speed_rad_s,
            lag_s,
            noise_rad,
            rng: SplitMix64::new(seed),
        }
    }

    /// Number of joints.
    pub fn len(&self) -> usize {
        self.actual_rad.len()
    }

    /// True when there are no joints.
    pub fn is_empty(&self) -> bool {
        self.actual_rad.is_empty()
    }

    /// Sets the goal of joint index `j` (0-based), clamped to the joint limit.
    pub fn set_goal(&mut self, j: usize, goal_rad: f64) {
        let lim = self.limit_rad[j];
        self.goal_rad[j] = goal_rad.clamp(-lim, lim);
    }

    /// Goals after clamping (rad).
    pub fn goals(&self) -> &[f64] {
        &self.goal_rad
    }

    /// Actual joint angles (rad), the plant's truth.
    pub fn actual(&self) -> &[f64] {
        &self.actual_rad
    }

    /// Joint velocities over the last step (rad/s).
    pub fn velocities(&self) -> &[f64] {
        &self.velocity_rad_s
    }

    /// Moves every joint toward its goal over `dt_s`: velocity
    /// `q̇ = clamp((g − q) / max(τ, dt), ±v_max)`, constant over the step, so that without lag
    /// a joint reaches its goal exactly when it is within one step's travel. The new angle is
    /// clamped to the limit (the goal already is).
    pub fn step(&mut self, dt_s: f64) {
        let horizon = self.lag_s.max(dt_s);
        for j in 0..self.actual_rad.len() {
            let q = self.actual_rad[j];
            let v = ((self.goal_rad[j] - q) / horizon)
                .clamp(-self.max_speed_rad_s, self.max_speed_rad_s);
            let lim = self.limit_rad[j];
            let reaches = (self.goal_rad[j] - q).abs() <= self.max_speed_rad_s * dt_s;
            let q_new = if self.lag_s == 0.0 && reaches {
                self.goal_rad[j]
            } else {
                (q + v * dt_s).clamp(-lim, lim)
            };
            self.velocity_rad_s[j] = (q_new - q) / dt_s;
            self.actual_rad[j] = q_new;
        }
    }

    /// The readings the runtime sees: actual angle plus optional Gaussian noise, quantised to
    /// 4096 ticks per turn.
    pub fn read(&mut self, out: &mut Vec<f64>) {
        out.clear();
        for j in 0..self.actual_rad.len() {
            let noise = if self.noise_rad > 0.0 {
                self.noise_rad * self.rng.next_gaussian()
            } else {
                0.0
            };
            out.push(quantise(self.actual_rad[j] + noise));
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn bank(lag_s: f64) -> ServoBank {
        ServoBank::new(&[0.0, 0.0], vec![1.0, 2.0], 1.0, lag_s, 0.0, 0)
    }

    #[test]
    fn default_speed_is_thirty_rpm() {
        assert!((XM540_W270_NO_LOAD_SPEED_RAD_S - std::f64::consts::PI).abs() < 1e-12);
    }

    #[test]
    fn moves_at_bounded_speed_then_stops_on_goal() {
        let mut s = bank(0.0);
        s.set_goal(0, 0.5);
        s.step(0.1);
        assert!((s.actual()[0] - 0.1).abs() < 1e-12);
        assert!((s.velocities()[0] - 1.0).abs() < 1e-12);
        for _ in 0..10 {
            s.step(0.1);
        }
        assert_eq!(s.actual()[0], 0.5);
        assert_eq!(s.velocities()[0], 0.0);
        assert_eq!(s.actual()[1], 0.0);
    }

    #[test]
    fn goals_clamp_at_limits() {
        let mut s = bank(0.0);
        s.set_goal(0, 3.0);
        s.set_goal(1, -3.0);
        for _ in 0..40 {
            s.step(0.1);
        }
        assert_eq!(s.actual(), &[1.0, -2.0]);
    }

    #[test]
    fn lag_is_first_order() {
        let mut s = bank(0.5);
        s.set_goal(0, 0.1);
        s.step(0.01);
        // q̇ = 0.1 / 0.5 = 0.2 rad/s (below the speed bound).
        assert!((s.actual()[0] - 0.002).abs() < 1e-12);
    }

    #[test]
    fn readings_are_quantised() {
        let mut s = ServoBank::new(&[0.1234567], vec![1.0], 1.0, 0.0, 0.0, 0);
        let mut out = Vec::new();
        s.read(&mut out);
        let ticks = out[0] / TICK_RAD;
        assert!((ticks - ticks.round()).abs() < 1e-9);
        assert!((out[0] - 0.1234567).abs() <= TICK_RAD / 2.0 + 1e-15);
    }

    #[test]
    fn noise_is_seeded() {
        let mut a = ServoBank::new(&[0.3; 4], vec![1.0; 4], 1.0, 0.0, 0.01, 42);
        let mut b = ServoBank::new(&[0.3; 4], vec![1.0; 4], 1.0, 0.0, 0.01, 42);
        let (mut ra, mut rb) = (Vec::new(), Vec::new());
        a.read(&mut ra);
        b.read(&mut rb);
        assert_eq!(ra, rb);
        assert!(ra.iter().any(|q| (q - quantise(0.3)).abs() > 0.0));
    }
}
