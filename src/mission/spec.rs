//! The validated mission description: what the YAML and the Rhai front ends both compile to.
//!
//! Everything here is plain data. Paths are already resolved against the mission's folder, angles
//! are in radians, and every cross reference (transition targets, mode-set names) has been
//! checked. The runtime reads a [`Mission`] and never the files it came from.

use std::collections::BTreeMap;
use std::path::PathBuf;

use crate::control::ControlParams;
use crate::kinematics::mode::{enumerate, spread_set, Mode, ModelPhase};
use crate::math::{euler_zyx, rot_zyx, wrap_angle, DMat3, DVec3};
use crate::robot::{Posture, Robot};

pub use crate::origin::Origin;

/// A piece of Rhai written inline (a condition, a hook or a target function) and where its first
/// character sits in the mission file, so that Rhai's position inside it maps onto the file.
/// Two scripts are equal when their text is (positions are metadata, see [`Origin`]).
#[derive(Debug, Clone)]
pub struct Script {
    pub source: String,
    pub origin: Origin,
    /// For a YAML block scalar (`|`), the column (1-based) at which every continuation line
    /// starts; `None` when continuation lines start at column 1 (a `.rhai` file's own text).
    pub block_column: Option<usize>,
}

impl PartialEq for Script {
    fn eq(&self, other: &Self) -> bool {
        self.source == other.source
    }
}

impl Script {
    /// Maps a position inside the script (1-based line and column, as Rhai reports them) onto
    /// the mission file.
    pub fn file_position(&self, line: usize, column: usize) -> (usize, usize) {
        if line <= 1 {
            (
                self.origin.line,
                self.origin.column + column.saturating_sub(1),
            )
        } else {
            let base = self.block_column.unwrap_or(1);
            (self.origin.line + line - 1, base + column.saturating_sub(1))
        }
    }
}

/// A frame's pose in the world: position (m) and yaw about the world z axis (rad).
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct FramePose {
    pub x_m: f64,
    pub y_m: f64,
    pub z_m: f64,
    pub yaw_rad: f64,
}

impl FramePose {
    /// A point `(x, y)` of this frame in the world (the frame's one 2-D transform: a turn by
    /// `yaw_rad` about z, then its origin).
    pub fn point_to_world(&self, x: f64, y: f64) -> (f64, f64) {
        let (s, c) = self.yaw_rad.sin_cos();
        (self.x_m + c * x - s * y, self.y_m + s * x + c * y)
    }

    /// A world point `(x, y)` in this frame (inverse of [`FramePose::point_to_world`]).
    pub fn point_from_world(&self, x: f64, y: f64) -> (f64, f64) {
        let (s, c) = self.yaw_rad.sin_cos();
        let (dx, dy) = (x - self.x_m, y - self.y_m);
        (c * dx + s * dy, -s * dx + c * dy)
    }

    /// A direction `(x, y)` of this frame in the world (turned, not moved).
    pub fn direction_to_world(&self, x: f64, y: f64) -> (f64, f64) {
        let (s, c) = self.yaw_rad.sin_cos();
        (c * x - s * y, s * x + c * y)
    }

    /// A robot posture whose base pose is given in this frame, in the world.
    pub fn posture_to_world(&self, p: &Posture) -> Posture {
        let (x, y) = self.point_to_world(p.base_x_m, p.base_y_m);
        Posture {
            base_x_m: x,
            base_y_m: y,
            base_yaw_rad: p.base_yaw_rad + self.yaw_rad,
            joints_rad: p.joints_rad.clone(),
        }
    }
}

/// The frames fixed where a phase begins, built in: `entry` (the target's own pose at phase
/// entry: the head's for a head target, the tail's for a tail target), `head_at_entry` and
/// `tail_at_entry`. Each is placed at that point's position with its yaw (a tail frame at
/// `z = 0`), so `[0, 0, 0.1, 0, 0, 0]` in `head_at_entry` is 10 cm above where the head was,
/// level, facing the way it faced.
pub const ENTRY_FRAMES: [&str; 3] = ["entry", "head_at_entry", "tail_at_entry"];

/// The pose of entry frame `name` ([`ENTRY_FRAMES`]) for a head (`tail_target` false) or tail
/// target, from the head `[x, y, z, R, P, Y]` and tail `[x, y, Y]` at phase entry (m, rad).
/// `None` for any other name.
pub fn entry_frame(
    name: &str,
    tail_target: bool,
    head: &[f64; 6],
    tail: &[f64; 3],
) -> Option<FramePose> {
    let head_frame = FramePose {
        x_m: head[0],
        y_m: head[1],
        z_m: head[2],
        yaw_rad: head[5],
    };
    let tail_frame = FramePose {
        x_m: tail[0],
        y_m: tail[1],
        z_m: 0.0,
        yaw_rad: tail[2],
    };
    match name {
        "head_at_entry" => Some(head_frame),
        "tail_at_entry" => Some(tail_frame),
        "entry" if tail_target => Some(tail_frame),
        "entry" => Some(head_frame),
        _ => None,
    }
}

/// Where a named frame comes from.
#[derive(Debug, Clone, PartialEq)]
pub enum FrameSpec {
    /// A frame the world file defines (e.g. `door` in simulation); the runtime supplies it.
    World { name: String },
    /// A measured pose (on hardware, where there is no world file).
    Fixed(FramePose),
}

/// The controller of a phase, with the targets it needs.
#[derive(Debug, Clone, PartialEq)]
pub enum ControllerSpec {
    /// Phase 1 of the paper: head pose control (model of Eq. 3).
    HeadPose {
        modes: ModeSetChoice,
        head: Trajectory,
    },
    /// Phase 2 of the paper: two-point control of head and tail (model of Eq. 7).
    TwoPoint {
        modes: ModeSetChoice,
        head: Trajectory,
        tail: Trajectory,
    },
    /// Phase 3 of the paper: shape fitting to a backbone curve (Eq. 9–11).
    ShapeFit { curve: Curve, speed_m_s: f64 },
    /// Interpolate the joints to a posture over a duration.
    JointPose(JointTarget),
    /// Keep the posture at phase entry.
    Hold,
}

impl ControllerSpec {
    /// The name used in files: `head_pose`, `two_point`, `shape_fit`, `joint_pose`, `hold`.
    pub fn name(&self) -> &'static str {
        match self {
            ControllerSpec::HeadPose { .. } => "head_pose",
            ControllerSpec::TwoPoint { .. } => "two_point",
            ControllerSpec::ShapeFit { .. } => "shape_fit",
            ControllerSpec::JointPose(_) => "joint_pose",
            ControllerSpec::Hold => "hold",
        }
    }

    /// The kinematic model phase whose modes this controller uses, if any.
    pub fn model_phase(&self) -> Option<ModelPhase> {
        match self {
            ControllerSpec::HeadPose { .. } => Some(ModelPhase::HeadPose),
            ControllerSpec::TwoPoint { .. } => Some(ModelPhase::TwoPoint),
            _ => None,
        }
    }
}

/// Which mode candidates a phase selects from (Sec. 4.2).
#[derive(Debug, Clone, PartialEq)]
pub enum ModeSetChoice {
    /// A named set of the robot file (Table 3: `s1`, `s2`).
    Named(String),
    /// `k` admissible modes as different from each other as possible ([`spread_set`]).
    Generate(usize),
    /// Every admissible mode of the phase ([`enumerate`]).
    All,
    /// The robot's set `name` if its file has one (for this phase), else `otherwise`: a mission
    /// that names Table 3's sets and still runs on a robot without them. An `otherwise` of
    /// `Generate(k)` gives at most `k` (every admissible mode if the robot has fewer).
    Preferred {
        name: String,
        otherwise: Box<ModeSetChoice>,
    },
}

impl ModeSetChoice {
    /// The candidate modes for `robot` in model phase `phase`. `None` if a named set is missing.
    pub fn resolve(&self, robot: &Robot, phase: ModelPhase) -> Option<Vec<Mode>> {
        match self {
            ModeSetChoice::Named(name) => robot.mode_set(name).map(|(_, m)| m.to_vec()),
            ModeSetChoice::Generate(k) => Some(spread_set(
                &enumerate(robot.n, robot.n_h, robot.n_c, phase),
                *k,
            )),
            ModeSetChoice::All => Some(enumerate(robot.n, robot.n_h, robot.n_c, phase)),
            ModeSetChoice::Preferred { name, otherwise } => match robot.mode_set(name) {
                Some((_, m)) => Some(m.to_vec()),
                None => otherwise.resolve(robot, phase),
            },
        }
    }
}

/// A time law: how the path parameter `s ∈ [0, 1]` grows with time over a duration.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum TimeLaw {
    /// `s = τ`: constant rate.
    Linear,
    /// `s = 10τ³ − 15τ⁴ + 6τ⁵`: zero velocity and acceleration at both ends.
    #[default]
    MinimumJerk,
}

/// One waypoint: the pose (6 numbers for the head, 3 for the tail) to reach at `t_s`.
#[derive(Debug, Clone, PartialEq)]
pub struct Waypoint {
    pub t_s: f64,
    pub pose: Vec<f64>,
}

/// An arc about a point, e.g. the door hinge.
#[derive(Debug, Clone, PartialEq)]
pub struct ArcSpec {
    /// Centre of the arc in the trajectory's frame (m).
    pub center_m: [f64; 3],
    /// Unit rotation axis (right-handed; `[0, 0, 1]` turns counter-clockwise seen from above).
    pub axis: [f64; 3],
    /// Radius (m).
    pub radius_m: f64,
    /// Start and end angle about the axis (rad), measured from the frame's x axis projected
    /// into the arc plane (or from the y axis when the axis is the x axis).
    pub from_rad: f64,
    pub to_rad: f64,
    /// Offset along the axis from the centre (m).
    pub along_axis_m: f64,
    /// Orientation at the start: `[R, P, Y]` for the head, `[Y]` for the tail (rad).
    pub orientation_rad: Vec<f64>,
    /// Whether the orientation turns with the arc.
    pub turn: bool,
    pub duration_s: f64,
    pub law: TimeLaw,
}

/// One pose component driven by an operator axis.
#[derive(Debug, Clone, PartialEq)]
pub struct TeleopAxis {
    /// Index of the pose component (head: x y z R P Y = 0..6; tail: x y Y = 0..3).
    pub component: usize,
    /// Operator axis name, e.g. `left_y`.
    pub axis: String,
    /// Rate at full deflection (m/s or rad/s); the axis value is in `[-1, 1]`.
    pub rate: f64,
}

/// How a target moves.
#[derive(Debug, Clone, PartialEq)]
pub enum TrajectoryKind {
    /// Interpolate waypoints; before the first, start from the pose at phase entry.
    Waypoints {
        points: Vec<Waypoint>,
        law: TimeLaw,
    },
    Arc(ArcSpec),
    /// The pose at phase entry.
    Hold,
    /// A Rhai expression of `t` (phase time, s) and `state` returning the pose as an array, or
    /// a map `#{ pose: [..], rate: [..] }`.
    Rhai(Script),
    /// Operator teleoperation: the axes give `ẇ_d`, integrated to `w_d` (the paper's `K_p = 0`).
    Teleop(Vec<TeleopAxis>),
}

/// A target trajectory in a named frame.
#[derive(Debug, Clone, PartialEq)]
pub struct Trajectory {
    /// Frame name (`world` or a key of [`Mission::frames`]).
    pub frame: String,
    pub kind: TrajectoryKind,
}

/// A curvature profile of a backbone curve (Eq. 9): `κ_y(s)`, `κ_p(s)`.
#[derive(Debug, Clone, PartialEq)]
pub enum Curve {
    /// `κ(s) = amplitude·sin(frequency·s + phase) + bias`, in the yaw or pitch plane.
    Serpenoid {
        amplitude_per_m: f64,
        spatial_frequency_rad_m: f64,
        phase_rad: f64,
        bias_per_m: f64,
        pitch: bool,
    },
    /// Piecewise-constant curvature, segments laid from `s = start_s_m` towards larger `s`; the
    /// last segment continues beyond its end, the first before its start.
    Segments {
        start_s_m: f64,
        segments: Vec<CurveSegment>,
    },
    /// The body's own planar shape at phase entry (head at `s = 0`, tail at `s = −2nl`; pitch
    /// joints flat), extended beyond the tail by `extend` (straight if `None`); see
    /// `runtime::shape_curve`, which turns it into the controller's curve.
    OwnShape { extend: Option<Box<Curve>> },
}

/// One piece of a piecewise-constant curve.
#[derive(Debug, Clone, PartialEq)]
pub struct CurveSegment {
    pub length_m: f64,
    pub kappa_yaw_per_m: f64,
    pub kappa_pitch_per_m: f64,
}

/// The target of a `joint_pose` phase.
#[derive(Debug, Clone, PartialEq)]
pub struct JointTarget {
    /// Goal angle of every joint (rad), joint k at index k−1.
    pub joints_rad: Vec<f64>,
    /// The joints that move (indices k−1), when the phase names only those (`move:`,
    /// `lower_head`): every other joint keeps its angle at phase entry and its entry of
    /// `joints_rad` is not used. `None`: every joint moves.
    pub moved: Option<Vec<usize>>,
    pub duration_s: f64,
    pub law: TimeLaw,
}

/// How long a `lower_head` phase takes when it does not say (s).
pub const LOWER_HEAD_DEFAULT_S: f64 = 2.0;

/// Rhai hooks of a phase.
#[derive(Debug, Clone, PartialEq, Default)]
pub struct Hooks {
    pub on_enter: Option<Script>,
    pub on_tick: Option<Script>,
    pub on_exit: Option<Script>,
    pub on_abort: Option<Script>,
}

/// What triggers a transition.
#[derive(Debug, Clone, PartialEq)]
pub enum Trigger {
    /// A Rhai condition over `state`.
    When(Script),
    /// Phase time reached (s).
    Timeout { after_s: f64 },
    /// An operator button is down.
    Button(String),
}

/// Where a transition goes.
#[derive(Debug, Clone, PartialEq)]
pub enum Next {
    /// Another phase, by index into [`Mission::phases`] (and its name).
    Phase { index: usize, name: String },
    /// The mission is over and succeeded.
    Done,
    /// The mission is aborted.
    Abort { reason: String },
}

/// One transition; a phase tries its transitions in order.
#[derive(Debug, Clone, PartialEq)]
pub struct Transition {
    pub trigger: Trigger,
    pub next: Next,
    pub origin: Origin,
}

/// One phase.
#[derive(Debug, Clone, PartialEq)]
pub struct Phase {
    pub name: String,
    pub controller: ControllerSpec,
    pub hooks: Hooks,
    pub transitions: Vec<Transition>,
    pub origin: Origin,
}

/// The outcome a `serpens test` run expects.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Outcome {
    Passed,
    Failed,
    Aborted,
}

/// Expectations for `serpens test`.
#[derive(Debug, Clone, PartialEq)]
pub struct Expect {
    pub outcome: Outcome,
    pub max_duration_s: Option<f64>,
}

/// A mission frame that should come from the world, which does not define it.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
#[error("frame `{frame}` comes from the world, but the world defines no frame `{world_name}`")]
pub struct MissingFrame {
    pub frame: String,
    pub world_name: String,
}

/// A validated mission.
#[derive(Debug, Clone, PartialEq)]
pub struct Mission {
    pub name: String,
    /// The mission file (metadata; does not take part in equality).
    pub origin: Origin,
    /// Meant for hardware: may not read `sim_truth`.
    pub hardware: bool,
    /// Robot description file, resolved against the mission folder.
    pub robot_path: PathBuf,
    /// World file (simulation), resolved against the mission folder.
    pub world_path: Option<PathBuf>,
    /// Controller parameters: defaults overridden by the mission.
    pub params: ControlParams,
    /// Names of the `stdlib/` modules whose functions every script of the mission sees.
    pub stdlib: Vec<String>,
    /// The mission-local Rhai script (functions every script of the mission sees).
    pub script_path: Option<PathBuf>,
    pub frames: BTreeMap<String, FrameSpec>,
    pub phases: Vec<Phase>,
    pub expect: Option<Expect>,
    /// The initial posture (else the world's, else straight at the origin).
    pub start: Option<MissionStart>,
    /// What drives the head estimate, if the mission says (else the run's choice, by default
    /// the commanded input).
    pub estimate: Option<crate::control::EstimateSource>,
}

/// How a mission gives its start.
#[derive(Debug, Clone, PartialEq)]
pub enum MissionStart {
    /// A posture written in the mission.
    Posture(Start),
    /// The door library's start posture for the run's robot and door (`serpens::door`): the
    /// hook `hook_gap_m` short of the knob.
    Door { hook_gap_m: f64 },
}

/// The initial posture of a mission: where the first base link stands, in a named frame, and
/// every joint angle. The paper chose it from simulation (Sec. 6).
#[derive(Debug, Clone, PartialEq)]
pub struct Start {
    /// Frame of the base pose (`world` or a key of [`Mission::frames`]).
    pub frame: String,
    /// The base pose in `frame`, and every joint angle (always given).
    pub posture: Posture,
}

impl Mission {
    /// Index of the phase called `name`.
    pub fn phase_index(&self, name: &str) -> Option<usize> {
        self.phases.iter().position(|p| p.name == name)
    }

    /// Loads the mission's robot file.
    pub fn load_robot(&self) -> Result<Robot, crate::robot::RobotError> {
        Robot::load(&self.robot_path)
    }

    /// The world poses of every frame a target may name: `world` (identity), the fixed frames,
    /// and the world-file frames taken from `world_frames` (which the runtime fills from the
    /// world file).
    pub fn resolve_frames(
        &self,
        world_frames: &BTreeMap<String, FramePose>,
    ) -> Result<BTreeMap<String, FramePose>, MissingFrame> {
        let mut out = BTreeMap::new();
        out.insert("world".to_string(), FramePose::default());
        for (name, spec) in &self.frames {
            let pose = match spec {
                FrameSpec::Fixed(p) => *p,
                FrameSpec::World { name: w } => {
                    *world_frames.get(w).ok_or_else(|| MissingFrame {
                        frame: name.clone(),
                        world_name: w.clone(),
                    })?
                }
            };
            out.insert(name.clone(), pose);
        }
        Ok(out)
    }
}

/// The minimum-jerk law `s(τ) = 10τ³ − 15τ⁴ + 6τ⁵` and `ds/dτ`, τ clamped to `[0, 1]`.
pub fn min_jerk(tau: f64) -> (f64, f64) {
    let t = tau.clamp(0.0, 1.0);
    let s = t * t * t * (10.0 - 15.0 * t + 6.0 * t * t);
    let ds = 30.0 * t * t * (1.0 - t) * (1.0 - t);
    (s, ds)
}

/// `s(τ)` and `ds/dτ` of a time law, τ clamped to `[0, 1]` (rate 0 outside).
pub fn time_law(law: TimeLaw, tau: f64) -> (f64, f64) {
    match law {
        TimeLaw::Linear if tau <= 0.0 => (0.0, 0.0),
        TimeLaw::Linear if tau >= 1.0 => (1.0, 0.0),
        TimeLaw::Linear => (tau, 1.0),
        TimeLaw::MinimumJerk => min_jerk(tau),
    }
}

// Target geometry: pure functions of the data above, shared by the run layer's target
// sampling and by tools that look at a mission before it runs (`serpens preview`).

/// Head pose from a frame into the world.
pub fn head_to_world(f: &FramePose, p: &[f64; 6]) -> [f64; 6] {
    let (x, y) = f.point_to_world(p[0], p[1]);
    [x, y, f.z_m + p[2], p[3], p[4], p[5] + f.yaw_rad]
}

/// Head pose from the world into a frame (inverse of [`head_to_world`]).
pub fn head_from_world(f: &FramePose, p: &[f64; 6]) -> [f64; 6] {
    let (x, y) = f.point_from_world(p[0], p[1]);
    [x, y, p[2] - f.z_m, p[3], p[4], p[5] - f.yaw_rad]
}

/// Head pose rate from a frame into the world (Euler rates are unchanged by a yaw offset).
pub fn head_rate_to_world(f: &FramePose, r: &[f64; 6]) -> [f64; 6] {
    let (x, y) = f.direction_to_world(r[0], r[1]);
    [x, y, r[2], r[3], r[4], r[5]]
}

/// Waypoint interpolation; before the first waypoint (if it is after 0 s) from `entry`.
pub fn waypoints(entry: &[f64], points: &[Waypoint], law: TimeLaw, t: f64) -> (Vec<f64>, Vec<f64>) {
    let dim = entry.len();
    let mut knots: Vec<(f64, &[f64])> = Vec::with_capacity(points.len() + 1);
    if points.first().is_none_or(|p| p.t_s > 0.0) {
        knots.push((0.0, entry));
    }
    knots.extend(points.iter().map(|p| (p.t_s, p.pose.as_slice())));
    let zero = vec![0.0; dim];
    let Some(&(t_first, p_first)) = knots.first() else {
        return (entry.to_vec(), zero);
    };
    if t <= t_first || knots.len() == 1 {
        let p = if t <= t_first {
            p_first
        } else {
            knots[knots.len() - 1].1
        };
        return (p.to_vec(), zero);
    }
    for w in knots.windows(2) {
        let ((t0, p0), (t1, p1)) = (w[0], w[1]);
        if t <= t1 {
            let span = t1 - t0;
            let (s, ds) = time_law(law, (t - t0) / span);
            let pose = p0.iter().zip(p1).map(|(a, b)| a + (b - a) * s).collect();
            let rate = p0
                .iter()
                .zip(p1)
                .map(|(a, b)| (b - a) * ds / span)
                .collect();
            return (pose, rate);
        }
    }
    (knots[knots.len() - 1].1.to_vec(), zero)
}

fn v3(a: [f64; 3]) -> DVec3 {
    DVec3::new(a[0], a[1], a[2])
}

/// The arc's in-plane basis: `e1` (angle 0) and `e2 = axis × e1`.
fn arc_basis(axis: DVec3) -> (DVec3, DVec3) {
    let reference = if axis.x.abs() > 0.9 {
        DVec3::Y
    } else {
        DVec3::X
    };
    let e1 = (reference - axis * reference.dot(axis)).normalize();
    (e1, axis.cross(e1))
}

/// An arc about a point: position on the circle and orientation turned with it.
pub fn arc(a: &ArcSpec, t: f64, dim: usize) -> (Vec<f64>, Vec<f64>) {
    let (s, ds) = time_law(a.law, t / a.duration_s);
    let sweep = a.to_rad - a.from_rad;
    let theta = a.from_rad + sweep * s;
    let theta_dot = sweep * ds / a.duration_s;
    let axis = v3(a.axis);
    let (e1, e2) = arc_basis(axis);
    let (sn, cs) = theta.sin_cos();
    let pos = v3(a.center_m) + axis * a.along_axis_m + (e1 * cs + e2 * sn) * a.radius_m;
    let vel = (e2 * cs - e1 * sn) * (a.radius_m * theta_dot);
    let turned = if a.turn { theta - a.from_rad } else { 0.0 };
    if dim == 3 {
        let sign = if a.turn { axis.z.signum() } else { 0.0 };
        let yaw0 = a.orientation_rad.first().copied().unwrap_or(0.0);
        return (
            vec![pos.x, pos.y, yaw0 + sign * turned],
            vec![vel.x, vel.y, sign * theta_dot],
        );
    }
    let o = |k: usize| a.orientation_rad.get(k).copied().unwrap_or(0.0);
    let (r0, p0, y0) = (o(0), o(1), o(2));
    let vertical = axis.x.abs() < 1e-12 && axis.y.abs() < 1e-12;
    let (rpy, rpy_rate) = if !a.turn {
        ([r0, p0, y0], [0.0; 3])
    } else if vertical {
        let sign = axis.z.signum();
        ([r0, p0, y0 + sign * turned], [0.0, 0.0, sign * theta_dot])
    } else {
        let start = rot_zyx(r0, p0, y0);
        let at = |angle: f64| {
            let (r, p, y) = euler_zyx(&(DMat3::from_axis_angle(axis, angle) * start));
            [r, p, y]
        };
        let now = at(turned);
        let h = 1e-6;
        let (before, after) = (at(turned - theta_dot * h), at(turned + theta_dot * h));
        let mut rate = [0.0; 3];
        for k in 0..3 {
            rate[k] = wrap_angle(after[k] - before[k]) / (2.0 * h);
        }
        (now, rate)
    };
    (
        vec![pos.x, pos.y, pos.z, rpy[0], rpy[1], rpy[2]],
        vec![vel.x, vel.y, vel.z, rpy_rate[0], rpy_rate[1], rpy_rate[2]],
    )
}
