//! The run layer: ticks a validated [`Mission`] on a [`Backend`] at the control cycle `t_s`.
//!
//! Top of the mission's layers: it uses the script layer ([`crate::mission::script`]) and the
//! validated data ([`crate::mission::spec`]); nothing below imports it. Its public entry points
//! are [`run`] (any backend), [`launch`] (`serpens run` on the simulator or the bus) and
//! [`suite`] (`serpens test`). Also published as `mission::runtime`.
//!
//! Each control cycle, in this order (one way, as the project's design fixes it):
//! 1. read the backend (measured joints, hook state, faults);
//! 2. update the estimate: the head pose through the model of the mode in force (Sec. 6);
//! 3. run the phase's `on_tick` hook and evaluate its transitions in order (phase change:
//!    `on_exit`, then `on_enter` of the next phase);
//! 4. sample the targets (for mode selection also the targets over the coming `t_σ`);
//! 5. controller step: mode selection every `t_σ`, joint input (Eq. 12–14, 22), or shape
//!    fitting, joint interpolation, hold;
//! 6. command the backend (position goals, integrated from the input: `goal += u·t_s`, clamped
//!    to the joint limits; the wheel mode) and let `t_s` pass;
//! 7. write the telemetry line (flushed, so a crash loses nothing already written).
//!
//! An abort (a transition to `abort`, a script error, a backend fault, the time limit, the
//! operator's source asking for it) runs the
//! phase's `on_abort` hook, stops the backend safely (it holds its posture) and writes the
//! summary. Time is the simulator's in simulation (no sleeping) and a monotonic clock in real
//! time, where a cycle that overruns `t_s` is logged as missed.
//!
//! The loop's state is a private `Runner` (`runner.rs`) whose cycle calls one method per step;
//! `phase.rs` holds step 3, `control_step.rs` step 5, `record.rs` the `TickRecorder` of step 7,
//! `abort.rs` the end of a run, `outcome.rs` the typed `EndReason` and `stats.rs` the summary's
//! statistics, `targets.rs` the target sampling of step 4 and `blend.rs` the blend-in of a
//! phase that commands joints directly.

use std::collections::BTreeMap;
use std::path::PathBuf;

use thiserror::Error;

use crate::backend::{Backend, BackendError};

use crate::control::params::ParamError;
use crate::control::EstimateSource;
use crate::kinematics::Chain;
use crate::mission::operator::OperatorSource;
use crate::mission::script::NativeFunctions;
use crate::mission::script::ScriptError;
use crate::mission::spec::{FramePose, MissingFrame, Mission};
use crate::robot::{Posture, Robot};
use crate::telemetry::record::{RobotInfo, Summary, WorldInfo};
use crate::telemetry::{TelemetryError, TickObservers};

mod abort;
pub mod blend;
mod clock;
mod control_step;
pub mod launch;
mod outcome;
mod phase;
mod record;
mod runner;
mod stats;
pub mod suite;
pub mod targets;

use runner::Runner;

/// Where the robot starts (the origin of the estimate): the robot's one posture type, kept
/// under this name for the run's public path.
pub use crate::robot::Posture as StartPosture;

/// Everything a run needs besides the mission and the backend.
#[derive(Debug)]
pub struct RunSetup {
    /// World poses of the frames the world file names (e.g. `door`); empty on hardware.
    pub world_frames: BTreeMap<String, FramePose>,
    /// The world for telemetry and the report.
    pub world_info: WorldInfo,
    /// The initial posture, the origin of the estimate.
    pub start: Posture,
    /// Operator input, sampled once per cycle: a scripted operator (`OperatorScript`, tests) or
    /// a live one (`SharedOperator`); none: no input.
    pub operator: Option<Box<dyn OperatorSource>>,
    /// Where to write telemetry (JSON lines); none: no file.
    pub telemetry_path: Option<PathBuf>,
    /// Pace ticks by a monotonic clock (hardware, or `--realtime` in simulation).
    pub realtime: bool,
    /// The run is stopped (outcome `failed`) after this much mission time (s).
    pub time_limit_s: f64,
    /// Which joint motion drives the head estimate.
    pub estimate_source: EstimateSource,
    /// Native Rust functions the mission's scripts may call (empty: none).
    pub functions: NativeFunctions,
    /// Shown every tick record as the recorder makes it (progress bar, live view); empty: none.
    pub observers: TickObservers,
}

/// A run that could not go on.
#[derive(Debug, Error)]
pub enum RuntimeError {
    /// The run could not start.
    #[error("mission {mission}: {cause}")]
    Setup { mission: String, cause: SetupError },
    /// The backend failed while the run was lowering the head after an abort.
    #[error("backend while stopping: {0}")]
    Backend(#[from] BackendError),
    #[error(transparent)]
    Telemetry(#[from] TelemetryError),
}

/// Why a run could not start.
#[derive(Debug, Error)]
pub enum SetupError {
    #[error(transparent)]
    Params(#[from] ParamError),
    #[error("the world has no frame `{0}`")]
    Frame(#[from] MissingFrame),
    #[error("the start posture: {0}")]
    StartPosture(String),
    /// The mission's scripts did not compile (every error, positioned).
    #[error("{}", .0.iter().map(ScriptError::message).collect::<Vec<_>>().join("; "))]
    Scripts(Vec<ScriptError>),
    #[error("backend {name}: {source}")]
    Enable { name: String, source: BackendError },
}

/// Progress the runtime reports as it goes (phase changes, the end).
#[derive(Debug, Clone, PartialEq)]
pub enum Progress {
    PhaseEntered { name: String, t_s: f64 },
    Event { t_s: f64, message: String },
}

pub(crate) fn robot_info(robot: &Robot, mission: &Mission) -> RobotInfo {
    let joints = robot.joint_count();
    RobotInfo {
        name: robot.name.clone(),
        n: robot.n,
        n_h: robot.n_h,
        link_length_m: robot.link_length_m,
        wheel_radius_m: robot.wheel_radius_m,
        body_radius_m: robot.body_radius_m,
        joint_limits_rad: (1..=joints).map(|k| robot.joint_limit_rad(k)).collect(),
        joint_thresholds_rad: (1..=joints)
            .map(|k| crate::control::evaluation::threshold(k, &mission.params))
            .collect(),
    }
}

/// Points of the body: head tip, every joint, tail tip.
pub fn body_points(chain: &Chain) -> Vec<[f64; 3]> {
    chain.body_points()
}

/// Runs a mission to its end and returns the summary. Telemetry written so far stays readable
/// whatever happens.
///
/// ```
/// use serpens::backend::sim::{SimBackend, SimParams};
/// use serpens::mission::runtime::{run, RunSetup, StartPosture};
/// use serpens::mission::Mission;
/// use serpens::robot::Robot;
///
/// // A one-phase mission: hold the posture for 0.3 s.
/// let dir = std::env::temp_dir().join(format!("serpens-doc-run-{}", std::process::id()));
/// std::fs::create_dir_all(&dir)?;
/// let path = dir.join("hold.yaml");
/// std::fs::write(&path, format!(
///     "name: hold\nrobot: {}/missions/robots/paper_snake15.yaml\nphases:\n  \
///      - {{ name: wait, controller: hold, transitions: [{{ timeout_s: 0.3, next: done }}] }}\n",
///     env!("CARGO_MANIFEST_DIR")))?;
/// let mission = Mission::load(&path)?;
/// let robot = Robot::load(&mission.robot_path)?;
/// let mut backend = SimBackend::new(&robot, None, None, SimParams::default())?;
/// let setup = RunSetup {
///     world_frames: Default::default(),
///     world_info: Default::default(),
///     start: StartPosture {
///         base_x_m: 0.0,
///         base_y_m: 0.0,
///         base_yaw_rad: 0.0,
///         joints_rad: Some(vec![0.0; robot.joint_count()]),
///     },
///     operator: None,
///     telemetry_path: None,
///     realtime: false,
///     time_limit_s: 10.0,
///     estimate_source: Default::default(),
///     functions: Default::default(),
///     observers: Default::default(),
/// };
/// let summary = run(&mission, &robot, &mut backend, setup, &mut |_| {})?;
/// assert_eq!(summary.outcome, "passed");
/// assert!((summary.duration_s - 0.3).abs() < 1e-9);
/// # std::fs::remove_dir_all(&dir).ok();
/// # Ok::<(), Box<dyn std::error::Error>>(())
/// ```
pub fn run(
    mission: &Mission,
    robot: &Robot,
    backend: &mut dyn Backend,
    setup: RunSetup,
    progress: &mut dyn FnMut(&Progress),
) -> Result<Summary, RuntimeError> {
    let mut runner = Runner::new(mission, robot, backend, setup, progress)?;
    while !runner.ended() {
        runner.cycle()?;
    }
    runner.finish()
}

/// How long the default `on_abort` takes to lower a raised head (s).
pub const LOWER_HEAD_S: f64 = 2.0;
