//! The servo as a joint motor: a PD position law limited by the motor's torque–speed line.
//!
//! Torque the PD law asks for: `τ_pd = k (g − ψ) − c ψ̇` (goal `g`, gains `k`, `c`). The
//! motor can give it up to the **torque–speed line** of a DC motor,
//! `τ_max(ψ̇) = τ_stall (1 − |ψ̇| / ω_0)` (zero at the no-load speed `ω_0`), when it drives the
//! joint along its motion (`τ_pd ψ̇ > 0`), and up to `τ_stall` when it brakes. Rapier solves the
//! PD law implicitly inside the step (a force-based joint motor) with the impulse bounded by
//! `τ_max · h`; the bound is taken from the speed at the start of the step. Readings are
//! quantised to 4096 ticks per turn, as on the bus (`sim::servo::quantise`).

use super::params::PhysicsParams;

/// The motor law shared by every joint.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ServoLaw {
    pub stall_torque_n_m: f64,
    pub no_load_speed_rad_s: f64,
    pub stiffness_n_m_per_rad: f64,
    pub damping_n_m_s_per_rad: f64,
}

impl ServoLaw {
    /// The law of `params`.
    pub fn of(params: &PhysicsParams) -> ServoLaw {
        ServoLaw {
            stall_torque_n_m: params.stall_torque_n_m,
            no_load_speed_rad_s: params.no_load_speed_rad_s,
            stiffness_n_m_per_rad: params.servo_stiffness_n_m_per_rad,
            damping_n_m_s_per_rad: params.servo_damping_n_m_s_per_rad,
        }
    }

    /// The torque the PD law asks for (N·m), unlimited.
    pub fn demand_n_m(&self, goal_rad: f64, angle_rad: f64, speed_rad_s: f64) -> f64 {
        self.stiffness_n_m_per_rad * (goal_rad - angle_rad)
            - self.damping_n_m_s_per_rad * speed_rad_s
    }

    /// The largest torque (N·m) the motor gives at `speed_rad_s` toward `demand_n_m`: on the
    /// torque–speed line when driving along the motion, the stall torque when braking.
    pub fn available_n_m(&self, demand_n_m: f64, speed_rad_s: f64) -> f64 {
        if demand_n_m * speed_rad_s > 0.0 {
            self.stall_torque_n_m * (1.0 - speed_rad_s.abs() / self.no_load_speed_rad_s).max(0.0)
        } else {
            self.stall_torque_n_m
        }
    }

    /// The torque the servo applies (N·m): the demand within what is available.
    pub fn torque_n_m(&self, goal_rad: f64, angle_rad: f64, speed_rad_s: f64) -> f64 {
        let demand = self.demand_n_m(goal_rad, angle_rad, speed_rad_s);
        let limit = self.available_n_m(demand, speed_rad_s);
        demand.clamp(-limit, limit)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn law() -> ServoLaw {
        ServoLaw::of(&PhysicsParams::default())
    }

    #[test]
    fn the_torque_speed_line_runs_from_stall_to_no_load() {
        let s = law();
        let w0 = std::f64::consts::PI;
        // Driving along the motion: the XM540-W270-R's line, 10.6 N·m at rest, 0 at 30 rev/min.
        assert_eq!(s.available_n_m(1.0, 0.0), 10.6);
        assert!((s.available_n_m(1.0, 0.5 * w0) - 5.3).abs() < 1e-12);
        assert_eq!(s.available_n_m(-1.0, -w0), 0.0);
        assert_eq!(s.available_n_m(1.0, 2.0 * w0), 0.0);
        // Braking: the stall torque.
        assert_eq!(s.available_n_m(-1.0, 0.5 * w0), 10.6);
    }

    #[test]
    fn the_pd_demand_saturates_at_the_available_torque() {
        let s = law();
        // 0.1 rad of error at rest: 6 N·m, within the stall torque.
        assert!((s.torque_n_m(0.1, 0.0, 0.0) - 6.0).abs() < 1e-12);
        // 1 rad: 60 N·m asked, 10.6 given.
        assert_eq!(s.torque_n_m(1.0, 0.0, 0.0), 10.6);
        // The same error at half the no-load speed along the motion: half the stall torque.
        let w = 0.5 * std::f64::consts::PI;
        let t = s.torque_n_m(1.0, 0.0, w);
        assert!((t - 5.3).abs() < 1e-12, "{t}");
    }
}
