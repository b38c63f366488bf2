//! The one interface between the runtime and a robot: the [`Backend`] trait.
//!
//! Two implementations: the simulator (`sim`, the default, used by every test) and the Dynamixel
//! Protocol 2.0 bus (`dynamixel`). A mission never names its backend.
//!
//! ## Contract
//! - Timing belongs to the runtime. Each control cycle the runtime calls, in this order,
//!   [`Backend::read_joints`], then [`Backend::command`], then [`Backend::advance`] with the control
//!   step `t_s`. A simulator integrates `t_s` internally at its own finer step and never sleeps; a
//!   hardware backend ignores the step (real time passes on its own).
//! - Joint goals are **positions** (rad, model joint angles before calibration). The runtime turns
//!   the controller's velocity input into position goals by integration,
//!   `goal(t + t_s) = goal(t) + u·t_s`, clamped to the joint limits.
//! - The wheel mode is commanded with the goals. The backend lifts the lifted base wheels by
//!   applying [`lift::apply`] to the goals (one shared mapping for
//!   every backend), so the runtime never writes base pitch joints directly. A backend that
//!   does reports the first-link tilt it added through [`Backend::lift_tilt_rad`], so the
//!   mapping is solved once per cycle; the runtime solves it itself for one that does not.
//! - No servo goal jumps: every backend bounds the change of each servo goal per command with
//!   a [`step_limit::StepLimiter`] (the robot file's joint speed limits times the cycle), after
//!   the lift mapping, and reports what it sent through [`Backend::sent_goals_rad`].

pub mod dynamixel;
pub mod lift;
pub mod physics;
pub mod sim;
pub mod step_limit;
pub mod truth;

use thiserror::Error;

use crate::kinematics::mode::Mode;

pub use truth::{
    CollisionRecord, ForceTruth, KnobLoss, Obstacle, PlantEvent, PlantEventKind, SimTruth,
};

/// Measured joint state, joint k at index k−1.
#[derive(Debug, Clone, Default, PartialEq)]
pub struct JointReading {
    /// Measured joint angles (rad).
    pub positions_rad: Vec<f64>,
    /// Measured joint velocities (rad/s), where the backend has them.
    pub velocities_rad_s: Option<Vec<f64>>,
}

/// The state of the head's hook as far as the backend can tell.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, serde::Serialize)]
#[serde(rename_all = "snake_case")]
pub enum HookState {
    /// The backend has no way to tell (e.g. hardware without a hook sensor).
    #[default]
    Unknown,
    /// The hook holds the knob.
    Engaged,
    /// The hook is free.
    Free,
}

/// A fault the backend reports. Any fault stops the mission safely.
#[derive(Debug, Clone, PartialEq, Error)]
pub enum Fault {
    #[error("servo {id} (joint {joint}): {what}")]
    Servo { id: u8, joint: usize, what: String },
    #[error("bus: {0}")]
    Bus(String),
    /// Servos whose bus watchdog expired: they stopped at their present position and refuse new
    /// goals. `host_silence_s` is the longest gap between two transmissions the host measured
    /// since its previous read (`None` if it has no record); a gap shorter than `watchdog_s`
    /// points at the bus (cable, adapter) rather than the host.
    #[error(
        "bus watchdog expired on servo {} (joint {}): set to {watchdog_s:.2} s, {}; the servos \
         stopped at their present position and refuse new goals",
        list(ids), list(joints), silence(*host_silence_s)
    )]
    Watchdog {
        ids: Vec<u8>,
        joints: Vec<usize>,
        watchdog_s: f64,
        host_silence_s: Option<f64>,
    },
    #[error("plant: {0}")]
    Plant(String),
}

fn list<T: std::fmt::Display>(items: &[T]) -> String {
    let items: Vec<String> = items.iter().map(T::to_string).collect();
    items.join(", ")
}

fn silence(host_silence_s: Option<f64>) -> String {
    match host_silence_s {
        Some(s) => format!("the host's longest silence before this read was {s:.3} s"),
        None => "the host has no record of its silences".into(),
    }
}

/// An error from a backend call.
#[derive(Debug, Error)]
pub enum BackendError {
    /// The backend cannot be built or configured as asked (its own error kept as the source).
    #[error("backend configuration: {0}")]
    Config(Box<dyn std::error::Error + Send + Sync>),
    #[error(transparent)]
    Fault(#[from] Fault),
    #[error("backend I/O: {0}")]
    Io(String),
}

/// What the runtime commands once per control cycle.
#[derive(Debug, Clone, Copy)]
pub struct Command<'a> {
    /// Goal angle of every joint (rad), joint k at index k−1. Base pitch goals are overridden by
    /// the lift mapping of `mode`.
    pub goals_rad: &'a [f64],
    /// The wheel mode σ to realise (which base wheels to lift).
    pub mode: &'a Mode,
}

/// One robot: a simulator or a servo bus.
///
/// A backend of your own only needs the required methods; `examples/custom_backend.rs` runs
/// missions on one. Here, joints that reach every goal at once:
///
/// ```
/// use serpens::backend::{Backend, BackendError, Command, JointReading};
/// use serpens::kinematics::Mode;
///
/// struct Perfect(Vec<f64>);
///
/// impl Backend for Perfect {
///     fn name(&self) -> &str { "perfect" }
///     fn enable(&mut self) -> Result<(), BackendError> { Ok(()) }
///     fn read_joints(&mut self) -> Result<JointReading, BackendError> {
///         Ok(JointReading { positions_rad: self.0.clone(), velocities_rad_s: None })
///     }
///     fn command(&mut self, c: Command<'_>) -> Result<(), BackendError> {
///         self.0.copy_from_slice(c.goals_rad);
///         Ok(())
///     }
///     fn advance(&mut self, _dt_s: f64) -> Result<(), BackendError> { Ok(()) }
///     fn stop(&mut self) -> Result<(), BackendError> { Ok(()) }
/// }
///
/// let mut b = Perfect(vec![0.0; 3]);
/// let mode: Mode = "GGG".parse().unwrap();
/// b.enable()?;
/// b.command(Command { goals_rad: &[0.1, 0.2, 0.3], mode: &mode })?;
/// b.advance(0.1)?;
/// assert_eq!(b.read_joints()?.positions_rad, vec![0.1, 0.2, 0.3]);
/// assert!(b.sim_truth().is_none() && b.take_faults().is_empty());
/// # Ok::<(), BackendError>(())
/// ```
pub trait Backend: Send {
    /// A short name for logs (`sim`, `dynamixel`).
    fn name(&self) -> &str;

    /// Configures the joints and enables torque. Called once before the first cycle.
    fn enable(&mut self) -> Result<(), BackendError>;

    /// Reads the measured joint angles (and velocities where available).
    fn read_joints(&mut self) -> Result<JointReading, BackendError>;

    /// Commands joint goal positions and the wheel mode for the coming cycle.
    fn command(&mut self, command: Command<'_>) -> Result<(), BackendError>;

    /// Lets `dt_s` of time pass: a simulator integrates its plant, hardware does nothing.
    fn advance(&mut self, dt_s: f64) -> Result<(), BackendError>;

    /// The state of the hook on the head.
    fn hook_state(&self) -> HookState {
        HookState::Unknown
    }

    /// Faults raised since the last call (drained).
    fn take_faults(&mut self) -> Vec<Fault> {
        Vec::new()
    }

    /// Stops safely: hold the present posture (servos keep position) and stop commanding.
    fn stop(&mut self) -> Result<(), BackendError>;

    /// Ground truth, in simulation only.
    fn sim_truth(&self) -> Option<SimTruth> {
        None
    }

    /// Does the truth carry forces ([`SimTruth::forces`] on every step)? Written into the
    /// telemetry header (`forces: true`) so that readers know before the first tick.
    fn reports_forces(&self) -> bool {
        false
    }

    /// The first-link tilt (rad) the lift mapping ([`lift::apply`]) added to joint `2n_h+2` in
    /// the last command that succeeded, which the runtime takes out of the next reading. `None`
    /// before the first command or where the backend does not apply the mapping: the runtime
    /// then solves it itself.
    fn lift_tilt_rad(&self) -> Option<f64> {
        None
    }

    /// The servo goals (rad, joint k at index k−1) the last command sent: after the lift
    /// mapping and the step bound. `None` before the first command or where the backend does
    /// not tell.
    fn sent_goals_rad(&self) -> Option<&[f64]> {
        None
    }
}
