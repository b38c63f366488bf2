//! [`PhysicsParams`]: the tuning of the physics backend, every field with its default, unit and
//! usual range (the robot's own masses and friction are robot-file fields, `RobotPhysics`).

use super::PhysicsError;
use crate::backend::sim::servo::XM540_W270_NO_LOAD_SPEED_RAD_S;
use crate::number::{check, Range};

/// Stall torque of the XM540-W270-R at 12.0 V (N·m), ROBOTIS e-Manual
/// (<https://emanual.robotis.com/docs/en/dxl/x/xm540-w270/>).
pub const XM540_W270_STALL_TORQUE_N_M: f64 = 10.6;

/// How each wheel is joined to its link (`docs/physics.md`, *Speed*).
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
pub enum WheelAxles {
    /// A revolute joint of the chain's multibody: exact axles, and the wheels' 30 degrees of
    /// freedom in the multibody's mass matrix (its cost grows with links × DOF²).
    #[default]
    Multibody,
    /// Each wheel its own rigid body on an impulse revolute joint to its link, solved by the
    /// iterations: the multibody shrinks to the 30 links, three to four times faster, but the
    /// axles hold only as well as the iterations make them (the robot file's 10 g wheels slide
    /// and sit off their axles at rest; 40 g hubs hold), and the door opens wider than on
    /// multibody axles: a faster plant, not the same one.
    Impulse,
}

/// Tuning of the physics backend.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct PhysicsParams {
    /// Rigid-body time step (s). Default 0.005 (200 Hz); usual range 0.002–0.01. The control
    /// step `t_s` should be a multiple of it.
    pub step_s: f64,
    /// Solver iterations per step (rapier's `num_solver_iterations`: substeps, each of which
    /// rebuilds the multibody's mass matrix). Default 4; 1–64.
    pub solver_iterations: usize,
    /// Projected Gauss–Seidel iterations per substep (rapier's `num_internal_pgs_iterations`).
    /// Default 1; 1–64. Impulse axles ([`WheelAxles::Impulse`]) need about 4.
    pub pgs_iterations: usize,
    /// How the wheels turn on their links. Default [`WheelAxles::Multibody`].
    pub wheel_axles: WheelAxles,
    /// Servo stall torque (N·m): the torque at zero speed. Default 10.6, the XM540-W270-R at
    /// 12 V.
    pub stall_torque_n_m: f64,
    /// Servo no-load speed (rad/s): where the torque–speed line reaches zero. Default π
    /// (30 rev/min, the XM540-W270-R at 12 V).
    pub no_load_speed_rad_s: f64,
    /// Position gain of the servos' PD law (N·m/rad). Default 60: the stall torque at a
    /// 10° error. Usual range 20–200.
    pub servo_stiffness_n_m_per_rad: f64,
    /// Velocity gain of the servos' PD law (N·m·s/rad). Default 0.5; usual range 0.1–5
    /// (`docs/physics.md`: the raised head rings for seconds at this value; 3.37, the slope of
    /// the torque–speed line, made the head-part joints vibrate in a first trial).
    pub servo_damping_n_m_s_per_rad: f64,
    /// Gravity (m/s², downward). Default 9.81.
    pub gravity_m_s2: f64,
    /// Stiffness of the hook's rope (N/m, `hook.rs`): its pull per metre of stretch beyond
    /// the length at capture. Default 1000 (15 N, the default pull-off force, at 1.5 cm of
    /// stretch, half the capture distance). Applied explicitly each step, so it must satisfy
    /// `step_s · √(k/m) < 2` for the lightest mass it acts on (the hook tip's effective mass,
    /// ≥ 0.05 kg for a 0.2 kg head link: 0.71 at the default step).
    pub rope_stiffness_n_per_m: f64,
    /// Damping of the hook's rope along its length (N·s/m), while stretched. Default 5
    /// (`step_s · c / m` = 0.5 at 0.05 kg and the default step).
    pub rope_damping_n_s_per_m: f64,
    /// A wheel pair counts as grounded when the floor pushes on it with more than this (N).
    /// Default 0.05 (the weight of 5 g).
    pub grounded_force_n: f64,
    /// The door counts as closed below this opening (rad). Default 0.005: the stop is a soft
    /// constraint that the preloaded spring presses a fraction of a milliradian into.
    pub closed_angle_rad: f64,
    /// Fewer than two grounded wheel pairs for this long (s) is a plant fault. Default 0.2: a
    /// wheel that bounces for a step or two is not a robot falling over.
    pub unsupported_fault_s: f64,
    /// Any body faster than this (m/s) means the simulation has blown up. Default 10.
    pub max_speed_m_s: f64,
    /// Any body turning faster than this (rad/s) means the simulation has blown up. Default
    /// 1000 (a free wheel at 10 m/s turns at 250 rad/s).
    pub max_angular_speed_rad_s: f64,
    /// Sleep so that simulated time keeps pace with wall time. Default false.
    pub realtime: bool,
    /// The control cycle the goals come at (s), for the per-cycle goal bound
    /// (`backend::step_limit`). Default 0.1, the paper's `t_s`.
    pub cycle_s: f64,
}

impl Default for PhysicsParams {
    fn default() -> Self {
        PhysicsParams {
            step_s: 0.005,
            solver_iterations: 4,
            pgs_iterations: 1,
            wheel_axles: WheelAxles::Multibody,
            stall_torque_n_m: XM540_W270_STALL_TORQUE_N_M,
            no_load_speed_rad_s: XM540_W270_NO_LOAD_SPEED_RAD_S,
            servo_stiffness_n_m_per_rad: 60.0,
            servo_damping_n_m_s_per_rad: 0.5,
            gravity_m_s2: 9.81,
            rope_stiffness_n_per_m: 1000.0,
            rope_damping_n_s_per_m: 5.0,
            grounded_force_n: 0.05,
            closed_angle_rad: 0.005,
            unsupported_fault_s: 0.2,
            max_speed_m_s: 10.0,
            max_angular_speed_rad_s: 1000.0,
            realtime: false,
            cycle_s: 0.1,
        }
    }
}

impl PhysicsParams {
    /// Every number finite and in range.
    pub fn validate(&self) -> Result<(), PhysicsError> {
        let fields: [(&'static str, f64, Range); 15] = [
            ("step_s", self.step_s, Range::OpenClosed(0.0, 0.05)),
            (
                "solver_iterations",
                self.solver_iterations as f64,
                Range::Closed(1.0, 64.0),
            ),
            (
                "pgs_iterations",
                self.pgs_iterations as f64,
                Range::Closed(1.0, 64.0),
            ),
            ("stall_torque_n_m", self.stall_torque_n_m, Range::Positive),
            (
                "no_load_speed_rad_s",
                self.no_load_speed_rad_s,
                Range::Positive,
            ),
            (
                "servo_stiffness_n_m_per_rad",
                self.servo_stiffness_n_m_per_rad,
                Range::Positive,
            ),
            (
                "servo_damping_n_m_s_per_rad",
                self.servo_damping_n_m_s_per_rad,
                Range::NonNegative,
            ),
            ("gravity_m_s2", self.gravity_m_s2, Range::NonNegative),
            (
                "rope_stiffness_n_per_m",
                self.rope_stiffness_n_per_m,
                Range::Positive,
            ),
            (
                "rope_damping_n_s_per_m",
                self.rope_damping_n_s_per_m,
                Range::NonNegative,
            ),
            ("grounded_force_n", self.grounded_force_n, Range::Positive),
            ("closed_angle_rad", self.closed_angle_rad, Range::Positive),
            (
                "unsupported_fault_s",
                self.unsupported_fault_s,
                Range::NonNegative,
            ),
            ("max_speed_m_s", self.max_speed_m_s, Range::Positive),
            ("cycle_s", self.cycle_s, Range::Positive),
        ];
        for (field, v, range) in fields {
            check(v, range).map_err(|message| PhysicsError::Params { field, message })?;
        }
        check(self.max_angular_speed_rad_s, Range::Positive).map_err(|message| {
            PhysicsError::Params {
                field: "max_angular_speed_rad_s",
                message,
            }
        })?;
        Ok(())
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_iteration_counts_are_checked_against_their_documented_range() {
        for (count, ok) in [(0, false), (1, true), (64, true), (65, false)] {
            let solver = PhysicsParams {
                solver_iterations: count,
                ..PhysicsParams::default()
            };
            let pgs = PhysicsParams {
                pgs_iterations: count,
                ..PhysicsParams::default()
            };
            for (params, name) in [(solver, "solver_iterations"), (pgs, "pgs_iterations")] {
                match params.validate() {
                    Ok(()) => assert!(ok, "{name} = {count} accepted"),
                    Err(PhysicsError::Params { field, .. }) => {
                        assert!(!ok, "{name} = {count} refused");
                        assert_eq!(field, name);
                    }
                    Err(e) => panic!("{name} = {count}: {e}"),
                }
            }
        }
    }
}
