//! Putting a mission on a backend: load the robot and world, build the simulator, the frames,
//! the start posture and the telemetry paths — what `serpens run` and `serpens test` share.

use std::collections::BTreeMap;
use std::path::{Path, PathBuf};

use thiserror::Error;

use super::{Progress, RunSetup};
use crate::backend::physics::{PhysicsBackend, PhysicsError, PhysicsParams};
use crate::backend::sim::{Posture, SimBackend, SimError, SimParams, World};
use crate::control::EstimateSource;
use crate::door::{Door, DoorStartError, HingeSide};
use crate::mission::compile::MissionError;
use crate::mission::operator::{OperatorError, OperatorScript, OperatorSource, SharedOperator};
use crate::mission::script::state::json_to_dynamic;
use crate::mission::script::NativeFunctions;
use crate::mission::spec::{FramePose, MissingFrame, Mission, MissionStart};
use crate::robot::{Robot, RobotError};
use crate::telemetry::record::{DoorDescribed, DoorInfo, SegmentInfo, Summary, WorldInfo};
use crate::telemetry::TelemetryError;

/// Anything that keeps a mission from starting.
#[derive(Debug, Error)]
pub enum LaunchError {
    #[error(transparent)]
    Mission(#[from] MissionError),
    #[error(transparent)]
    Robot(#[from] RobotError),
    /// The world file, or the simulator built on it.
    #[error(transparent)]
    World(#[from] SimError),
    #[error(transparent)]
    Physics(#[from] PhysicsError),
    #[error(transparent)]
    MissingFrame(#[from] MissingFrame),
    #[error("unknown frame `{0}`")]
    UnknownFrame(String),
    #[error(
        "`start: {{ door }}` needs a world with a door (give the world or the measured door file \
         with --world)"
    )]
    NoDoor,
    #[error(transparent)]
    DoorStart(#[from] DoorStartError),
    #[error(transparent)]
    Operator(#[from] OperatorError),
    #[error("give a scripted operator file or a live operator, not both")]
    TwoOperators,
    /// The report after the run.
    #[error(transparent)]
    Report(#[from] TelemetryError),
    /// The Dynamixel bus could not be opened.
    #[error("{port}: {source}")]
    Bus {
        port: String,
        source: crate::backend::BackendError,
    },
    /// A mission `serpens preview` cannot lay out (what and where).
    #[error("{0}")]
    Preview(String),
    #[error(transparent)]
    Runtime(#[from] super::RuntimeError),
}

/// What every run takes, whatever its backend: the files around the mission, where its
/// telemetry goes, the operator, the time limit and what watches it go.
#[derive(Debug, Clone, Default)]
pub struct RunOptions {
    /// Replaces the mission's world file (perturbation studies; on the bus, the measured door).
    pub world: Option<PathBuf>,
    /// Folder for `telemetry.jsonl` and `report.html`; none: no files.
    pub out_dir: Option<PathBuf>,
    /// Scripted operator input (a YAML or CSV operator file).
    pub operator: Option<PathBuf>,
    /// Live operator input (keyboard, gamepad), instead of `operator`; the caller keeps a clone
    /// to feed it, and a simulated run with it is paced in real time.
    pub live_operator: Option<SharedOperator>,
    /// Mission time limit (s); default 600.
    pub time_limit_s: Option<f64>,
    /// Which joint motion drives the head estimate (`docs/control.md`, *Estimator*); none:
    /// the mission's `estimate:` field, else the commanded input (the paper's).
    pub estimate_source: Option<EstimateSource>,
    /// Shown every tick record as it is made (progress bar, live view).
    pub observers: crate::telemetry::TickObservers,
    /// Write `telemetry.jsonl` only, no `report.html` (a sweep writes the report of a case it
    /// keeps, once it has judged it).
    pub telemetry_only: bool,
}

/// A run on the kinematic simulator: every run's options and the simulator's own.
///
/// ```
/// use serpens::mission::launch::{RunOptions, SimRun};
/// let opts = SimRun::from(RunOptions { time_limit_s: Some(5.0), ..Default::default() });
/// assert!(!opts.realtime && opts.sim.is_none());
/// ```
#[derive(Debug, Clone, Default)]
pub struct SimRun {
    pub run: RunOptions,
    /// Paces the simulated run on the wall clock (a live operator or a live view needs it).
    pub realtime: bool,
    /// Simulator parameters (defaults if none).
    pub sim: Option<SimParams>,
}

impl From<RunOptions> for SimRun {
    /// As fast as it computes, with the simulator's default parameters.
    fn from(run: RunOptions) -> Self {
        SimRun {
            run,
            ..Default::default()
        }
    }
}

/// The world as the telemetry draws it.
pub fn world_info(world: &World) -> WorldInfo {
    let segments = world
        .walls
        .iter()
        .map(|w| SegmentInfo {
            kind: w.name.clone(),
            a: [w.capsule.a.x, w.capsule.a.y],
            b: [w.capsule.b.x, w.capsule.b.y],
            height_m: 1.0,
        })
        .collect();
    let door = world.door.as_ref().map(|d| {
        let f = &d.frame;
        // Opening turns the leaf from `along` toward the outside (−inside).
        let cross = f.along.x * (-f.inside.y) - f.along.y * (-f.inside.x);
        DoorInfo {
            hinge: [f.hinge.x, f.hinge.y],
            closed_direction: [f.along.x, f.along.y],
            opening_sign: cross.signum(),
            width_m: d.width_m,
            height_m: d.height_m,
            knob_height_m: d.knob_height_m,
            described: Door::of_world(world).map(|door| DoorDescribed {
                hinge_side: match door.hinge_side() {
                    HingeSide::Left => "left".into(),
                    HingeSide::Right => "right".into(),
                },
                thickness_m: d.thickness_m,
                knob_from_hinge_m: d.knob_distance_m,
                knob_standoff_m: d.knob_standoff_m,
                closing_force_n: d.closing_force_n,
            }),
        }
    });
    let p = &world.placement_error;
    let placement_error =
        (p.dx_m != 0.0 || p.dy_m != 0.0 || p.yaw_rad != 0.0).then_some([p.dx_m, p.dy_m, p.yaw_rad]);
    WorldInfo {
        segments,
        door,
        placement_error,
    }
}

/// The frames a world defines for missions: `door` (origin at the hinge on the ground, x along
/// the closed leaf toward its free edge, y toward the inside when the door's inside normal is
/// z × along — as in `paper_door.yaml`).
pub fn world_frames(world: &World) -> BTreeMap<String, FramePose> {
    let mut out = BTreeMap::new();
    if let Some(f) = world.door_frame() {
        out.insert(
            "door".to_string(),
            FramePose {
                x_m: f.hinge.x,
                y_m: f.hinge.y,
                z_m: f.hinge.z,
                yaw_rad: f.along.y.atan2(f.along.x),
            },
        );
    }
    out
}

/// What every backend's run needs from the files: the robot, the world (for frames, the report
/// and the simulator), the start posture and the operator script.
struct Prepared {
    robot: Robot,
    world: World,
    frames: BTreeMap<String, FramePose>,
    posture: Posture,
    operator: Option<Box<dyn OperatorSource>>,
}

fn prepare(
    mission: &Mission,
    world_path: Option<&Path>,
    opts: &RunOptions,
) -> Result<Prepared, LaunchError> {
    let robot = Robot::load(&mission.robot_path)?;
    let world = match world_path {
        Some(p) => World::load(p)?,
        None => World::empty(),
    };
    prepare_loaded(mission, robot, world, opts)
}

/// As [`prepare`], with the robot and the world already loaded.
fn prepare_loaded(
    mission: &Mission,
    robot: Robot,
    world: World,
    opts: &RunOptions,
) -> Result<Prepared, LaunchError> {
    let frames = world_frames(&world);
    let posture = mission_start(mission, &robot, &world, &frames)?;
    let operator: Option<Box<dyn OperatorSource>> = match (&opts.operator, &opts.live_operator) {
        (Some(_), Some(_)) => return Err(LaunchError::TwoOperators),
        (Some(p), None) => Some(Box::new(OperatorScript::load(p)?)),
        (None, Some(live)) => Some(Box::new(live.clone())),
        (None, None) => None,
    };
    Ok(Prepared {
        robot,
        world,
        frames,
        posture,
        operator,
    })
}

/// The runtime's setup for a prepared mission: telemetry in `opts.out_dir`, the time limit, the
/// pacing, the estimate's source (the run's, else the mission's, else commanded) and the native
/// functions.
fn run_setup(
    mission: &Mission,
    frames: BTreeMap<String, FramePose>,
    world: &World,
    start: Posture,
    operator: Option<Box<dyn OperatorSource>>,
    paced: Paced<'_>,
    functions: NativeFunctions,
) -> RunSetup {
    let Paced { opts, realtime } = paced;
    RunSetup {
        world_frames: frames,
        world_info: world_info(world),
        start,
        operator,
        telemetry_path: opts.out_dir.as_ref().map(|d| d.join("telemetry.jsonl")),
        realtime,
        time_limit_s: opts.time_limit_s.unwrap_or(600.0),
        estimate_source: opts
            .estimate_source
            .or(mission.estimate)
            .unwrap_or_default(),
        functions,
        observers: opts.observers.clone(),
    }
}

/// Writes `report.html` next to the telemetry, if the run had an output folder and a report.
fn write_report_if(telemetry_path: &Option<PathBuf>, opts: &RunOptions) -> Result<(), LaunchError> {
    if let (Some(t), Some(d), false) = (telemetry_path, &opts.out_dir, opts.telemetry_only) {
        crate::telemetry::report::write_report(t, &d.join("report.html"))?;
    }
    Ok(())
}

/// Loads a mission, builds its simulator and runs it to the end.
///
/// ```
/// use std::path::Path;
/// use serpens::mission::launch::{run_in_sim, RunOptions, SimRun};
///
/// let mission = Path::new(env!("CARGO_MANIFEST_DIR")).join("missions/tail_transport.yaml");
/// let out = std::env::temp_dir().join(format!("serpens-doc-run-in-sim-{}", std::process::id()));
/// let opts = SimRun::from(RunOptions { out_dir: Some(out.clone()), ..Default::default() });
/// let (m, summary) = run_in_sim(&mission, &opts, &mut |_| {})?;
/// assert_eq!((m.name.as_str(), summary.outcome.as_str()), ("tail_transport", "passed"));
/// assert!(out.join("telemetry.jsonl").exists() && out.join("report.html").exists());
/// # std::fs::remove_dir_all(&out).ok();
/// # Ok::<(), serpens::mission::launch::LaunchError>(())
/// ```
pub fn run_in_sim(
    path: &Path,
    opts: &SimRun,
    progress: &mut dyn FnMut(&Progress),
) -> Result<(Mission, Summary), LaunchError> {
    run_in_sim_with(path, opts, &NativeFunctions::default(), progress)
}

/// As [`run_in_sim`], with native Rust functions the mission's scripts may call.
pub fn run_in_sim_with(
    path: &Path,
    opts: &SimRun,
    functions: &NativeFunctions,
    progress: &mut dyn FnMut(&Progress),
) -> Result<(Mission, Summary), LaunchError> {
    let mission = Mission::load(path)?;
    let world_path = opts
        .run
        .world
        .clone()
        .or_else(|| mission.world_path.clone());
    let prepared = prepare(&mission, world_path.as_deref(), &opts.run)?;
    let summary = run_prepared_in_sim(&mission, prepared, opts, functions, progress)?;
    Ok((mission, summary))
}

/// Runs a mission already loaded and validated on the simulator, with its robot and world given
/// instead of read from the mission's files (`serpens sweep` changes fields of all three before
/// validating them). `opts.run.world` is not used.
pub fn run_loaded_in_sim(
    mission: &Mission,
    robot: Robot,
    world: World,
    opts: &SimRun,
    progress: &mut dyn FnMut(&Progress),
) -> Result<Summary, LaunchError> {
    let prepared = prepare_loaded(mission, robot, world, &opts.run)?;
    run_prepared_in_sim(
        mission,
        prepared,
        opts,
        &NativeFunctions::default(),
        progress,
    )
}

fn run_prepared_in_sim(
    mission: &Mission,
    prepared: Prepared,
    opts: &SimRun,
    functions: &NativeFunctions,
    progress: &mut dyn FnMut(&Progress),
) -> Result<Summary, LaunchError> {
    let params = SimParams {
        cycle_s: mission.params.t_s,
        ..opts.sim.unwrap_or_default()
    };
    let build = |robot: &Robot, world: &World, posture: Posture| {
        Ok(SimBackend::new(
            robot,
            Some(world.clone()),
            Some(posture),
            params,
        )?)
    };
    let paced = Paced {
        opts: &opts.run,
        realtime: opts.realtime,
    };
    run_prepared(mission, prepared, paced, functions, build, progress)
}

/// Every run's options and whether a simulated run is paced on the wall clock.
#[derive(Clone, Copy)]
struct Paced<'a> {
    opts: &'a RunOptions,
    realtime: bool,
}

/// Runs a prepared mission on the backend `build` makes from the robot, the world and the start
/// posture: what every simulated run shares once its backend is chosen.
fn run_prepared<B: crate::backend::Backend>(
    mission: &Mission,
    prepared: Prepared,
    paced: Paced<'_>,
    functions: &NativeFunctions,
    build: impl FnOnce(&Robot, &World, Posture) -> Result<B, LaunchError>,
    progress: &mut dyn FnMut(&Progress),
) -> Result<Summary, LaunchError> {
    let Prepared {
        robot,
        world,
        frames,
        posture,
        operator,
    } = prepared;
    let mut backend = build(&robot, &world, posture.clone())?;
    report_door(&world, progress);
    let functions = door_functions(&world, &robot).and(functions);
    let setup = run_setup(mission, frames, &world, posture, operator, paced, functions);
    let telemetry_path = setup.telemetry_path.clone();
    let summary = super::run(mission, &robot, &mut backend, setup, progress)?;
    write_report_if(&telemetry_path, paced.opts)?;
    Ok(summary)
}

/// Loads a mission and runs it to the end on the physics backend (`docs/physics.md`) with
/// `params` (`params.realtime` paces the run on the wall clock). The mission file is the same
/// as for the kinematic simulator.
pub fn run_in_physics(
    path: &Path,
    opts: &RunOptions,
    params: PhysicsParams,
    progress: &mut dyn FnMut(&Progress),
) -> Result<(Mission, Summary), LaunchError> {
    let mission = Mission::load(path)?;
    let world_path = opts.world.clone().or_else(|| mission.world_path.clone());
    let prepared = prepare(&mission, world_path.as_deref(), opts)?;
    let summary = run_prepared_in_physics(&mission, prepared, opts, params, progress)?;
    Ok((mission, summary))
}

/// [`run_loaded_in_sim`] on the physics backend with `params`.
pub fn run_loaded_in_physics(
    mission: &Mission,
    robot: Robot,
    world: World,
    opts: &RunOptions,
    params: PhysicsParams,
    progress: &mut dyn FnMut(&Progress),
) -> Result<Summary, LaunchError> {
    let prepared = prepare_loaded(mission, robot, world, opts)?;
    run_prepared_in_physics(mission, prepared, opts, params, progress)
}

fn run_prepared_in_physics(
    mission: &Mission,
    prepared: Prepared,
    opts: &RunOptions,
    params: PhysicsParams,
    progress: &mut dyn FnMut(&Progress),
) -> Result<Summary, LaunchError> {
    // The run's clock paces the cycles; the backend itself never sleeps.
    let paced = Paced {
        opts,
        realtime: params.realtime,
    };
    let params = PhysicsParams {
        realtime: false,
        cycle_s: mission.params.t_s,
        ..params
    };
    let build = |robot: &Robot, world: &World, posture: Posture| {
        Ok(PhysicsBackend::new(
            robot,
            Some(world.clone()),
            Some(posture),
            params,
        )?)
    };
    let none = NativeFunctions::default();
    run_prepared(mission, prepared, paced, &none, build, progress)
}

/// The start posture: the mission's (its base pose taken from its frame into the world, or the
/// door library's for `robot` and the world's door), else the world's, else straight at the
/// origin.
pub fn mission_start(
    mission: &Mission,
    robot: &Robot,
    world: &World,
    frames: &BTreeMap<String, FramePose>,
) -> Result<Posture, LaunchError> {
    let st = match &mission.start {
        None => return Ok(world.start.clone().unwrap_or_default()),
        Some(MissionStart::Door { hook_gap_m }) => {
            let door = Door::of_world(world).ok_or(LaunchError::NoDoor)?;
            return Ok(crate::door::start_posture(&door, robot, *hook_gap_m)?);
        }
        Some(MissionStart::Posture(st)) => st,
    };
    let resolved = mission.resolve_frames(frames)?;
    let f = resolved
        .get(&st.frame)
        .ok_or_else(|| LaunchError::UnknownFrame(st.frame.clone()))?;
    Ok(f.posture_to_world(&st.posture))
}

/// Tells the run's progress which door it uses (if its world has one).
fn report_door(world: &World, progress: &mut dyn FnMut(&Progress)) {
    if let Some(d) = Door::of_world(world) {
        progress(&Progress::Event {
            t_s: 0.0,
            message: d.summary_line(),
        });
    }
}

/// The functions scripts call for the run's door and robot: `door()` (the world's door, see
/// [`crate::door::DoorDescription`]; an error in a world without one) and `robot()` (`n`, `n_h`,
/// `link_length_m`, `wheel_radius_m`, `body_radius_m`, `hook_offset_m`, `length_m`).
pub fn door_functions(world: &World, robot: &Robot) -> NativeFunctions {
    let door = Door::of_world(world)
        .map(|d| serde_json::to_value(d.describe()).unwrap_or(serde_json::Value::Null));
    let robot = serde_json::json!({
        "n": robot.n,
        "n_h": robot.n_h,
        "link_length_m": robot.link_length_m,
        "wheel_radius_m": robot.wheel_radius_m,
        "body_radius_m": robot.body_radius_m,
        "hook_offset_m": robot.hook_offset_m,
        "length_m": 2.0 * robot.n as f64 * robot.link_length_m,
    });
    NativeFunctions::new().with(move |engine: &mut rhai::Engine| {
        let door = door.clone();
        engine.register_fn(
            "door",
            move || -> Result<rhai::Dynamic, Box<rhai::EvalAltResult>> {
                match &door {
                    Some(d) => Ok(json_to_dynamic(d)),
                    None => Err("door(): the run's world has no door".into()),
                }
            },
        );
        let robot = robot.clone();
        engine.register_fn("robot", move || json_to_dynamic(&robot));
    })
}

/// Loads a mission and runs it on a Dynamixel bus at `port` (a serial device such as
/// `/dev/ttyUSB0`, or the pty `serpens emulate` prints), paced in real time.
///
/// The bus runs at `baud` if given, else at the robot file's `servos.baud`. The start posture
/// (the mission's, else its world file's, else straight at the origin) is the origin of the head
/// estimate: put the robot there before starting. The world file (`opts.world`, else the
/// mission's) only places the mission's frames, describes the measured door (`door()`, the door
/// start) and draws the report; there is no ground truth.
#[cfg(unix)]
pub fn run_on_dynamixel(
    path: &Path,
    port: &str,
    baud: Option<u32>,
    opts: &RunOptions,
    progress: &mut dyn FnMut(&Progress),
) -> Result<(Mission, Summary), LaunchError> {
    use crate::backend::dynamixel::{DynamixelBackend, DynamixelOptions};
    let mission = Mission::load(path)?;
    let Prepared {
        mut robot,
        world,
        frames,
        posture,
        operator,
    } = prepare(
        &mission,
        opts.world.as_deref().or(mission.world_path.as_deref()),
        opts,
    )?;
    if let Some(b) = baud {
        robot.baud = b;
    }
    // The servos' Bus Watchdog must outlast the host's silences, about a control cycle: the
    // backend sizes it for the mission's cycle (five cycles, see `watchdog_for_cycle_s`).
    let options = DynamixelOptions::for_cycle(mission.params.t_s);
    let mut backend = DynamixelBackend::open(robot.clone(), port, options).map_err(|source| {
        LaunchError::Bus {
            port: port.to_string(),
            source,
        }
    })?;
    report_door(&world, progress);
    let functions = door_functions(&world, &robot);
    let paced = Paced {
        opts,
        realtime: true,
    };
    let setup = run_setup(
        &mission, frames, &world, posture, operator, paced, functions,
    );
    let telemetry_path = setup.telemetry_path.clone();
    let summary = super::run(&mission, &robot, &mut backend, setup, progress)?;
    write_report_if(&telemetry_path, opts)?;
    Ok((mission, summary))
}
