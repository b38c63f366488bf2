//! The mission file as written (`docs/missions.md`), shared by both front ends: the YAML front
//! end deserializes it from YAML, the Rhai front end from the maps a `.rhai` mission builds.
//! Unknown fields are rejected everywhere. [`super::validate`] turns it into a [`super::Mission`].

use std::collections::BTreeMap;

use serde::Deserialize;

use crate::control::{ControlParams, EstimateSource};
use crate::robot::Angle;

/// The top level of a mission file.
#[derive(Debug, Clone, Deserialize, schemars::JsonSchema)]
#[serde(deny_unknown_fields)]
pub struct MissionFile {
    /// Mission name.
    pub name: String,
    /// `true` for a mission meant for the servos: its scripts may not read `state.sim_truth`. Default false.
    #[serde(default)]
    pub hardware: bool,
    /// Robot description file (`docs/robot-file.md`), relative to the mission file.
    pub robot: String,
    /// World file for the simulator (`docs/world-file.md`), relative to the mission file.
    #[serde(default)]
    pub world: Option<String>,
    /// Controller parameters; fields left out keep the paper's values (`docs/control.md`).
    #[serde(default)]
    pub params: Option<ControlParams>,
    /// Names of `stdlib/` modules whose functions every script of the mission sees (e.g. `units`, `frames`).
    #[serde(default)]
    pub stdlib: Vec<String>,
    /// A mission-local Rhai file (inside the mission folder) whose functions every script sees.
    #[serde(default)]
    pub script: Option<String>,
    /// Named frames: `{ world: NAME }` (pose from the world file, e.g. `door`) or a measured
    /// `{ x_m, y_m, z_m, yaw }`. `world` is built in.
    #[serde(default)]
    pub frames: BTreeMap<String, FrameRaw>,
    /// The phases in order; the first is entered first (at least one).
    pub phases: Vec<PhaseRaw>,
    /// What `serpens test` expects of the run.
    #[serde(default)]
    pub expect: Option<ExpectRaw>,
    /// The start posture, replacing the world file's `robot_start`.
    #[serde(default)]
    pub start: Option<StartRaw>,
    /// What drives the head estimate: `commanded` (the commanded input, the paper's) or
    /// `measured` (the measured joint motion); default commanded. `serpens run --estimate`
    /// overrides it.
    #[serde(default)]
    pub estimate: Option<EstimateSource>,
}

/// The initial posture: base pose (wheel `n_h+1` on the ground, first base link level) in a
/// frame, and every joint angle.
#[derive(Debug, Clone, Deserialize, schemars::JsonSchema)]
#[serde(deny_unknown_fields)]
pub struct StartRaw {
    /// Frame of the base pose; default `world`.
    #[serde(default)]
    pub frame: Option<String>,
    /// Centre of wheel `n_h+1` on the ground `[x, y]` in the frame (m).
    #[serde(default)]
    pub base_xy_m: Option<[f64; 2]>,
    /// Yaw of the first base link (frame `2n_h+3`) in the frame.
    #[serde(default)]
    pub base_yaw: Option<Angle>,
    /// All `2n-1` joint angles, yaw and pitch alternating.
    #[serde(default)]
    pub joints: Option<Vec<Angle>>,
    /// Instead of a posture: the door library's start in front of the knob (`src/door.rs`).
    #[serde(default)]
    pub door: Option<DoorStartRaw>,
}

/// `start: { door: { hook_gap_m } }`.
#[derive(Debug, Clone, Deserialize, schemars::JsonSchema)]
#[serde(deny_unknown_fields)]
pub struct DoorStartRaw {
    /// How far the hook starts short of the knob, along the door's normal (m); default 0.06.
    #[serde(default)]
    pub hook_gap_m: Option<f64>,
}

/// `{ world: door }` or `{ x_m, y_m, z_m, yaw }`.
#[derive(Debug, Clone, Deserialize, schemars::JsonSchema)]
#[serde(deny_unknown_fields)]
pub struct FrameRaw {
    /// Take the frame's pose from the world file: `door` (the hinge frame).
    #[serde(default)]
    pub world: Option<String>,
    /// Measured origin x in the world (m).
    #[serde(default)]
    pub x_m: Option<f64>,
    /// Measured origin y in the world (m).
    #[serde(default)]
    pub y_m: Option<f64>,
    /// Measured origin z in the world (m).
    #[serde(default)]
    pub z_m: Option<f64>,
    /// Measured yaw of the frame's x axis from the world's.
    #[serde(default)]
    pub yaw: Option<Angle>,
}

/// The controller names.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Deserialize, schemars::JsonSchema)]
#[serde(rename_all = "snake_case")]
pub enum ControllerName {
    /// Phase 1 model: the head pose (6 variables, Eq. 3).
    HeadPose,
    /// Phase 2 model: head and tail (3 + 3 variables, Eq. 7).
    TwoPoint,
    /// Shape fitting to a backbone curve (Sec. 4.1, Eq. 9-11).
    ShapeFit,
    /// Joint angles to a posture over a time.
    JointPose,
    /// Keep the posture at entry.
    Hold,
    /// The head part's pitch joints to 0 (head down, every other joint held): a `joint_pose`.
    LowerHead,
}

impl ControllerName {
    /// The name as written in files.
    pub fn as_str(self) -> &'static str {
        match self {
            ControllerName::HeadPose => "head_pose",
            ControllerName::TwoPoint => "two_point",
            ControllerName::ShapeFit => "shape_fit",
            ControllerName::JointPose => "joint_pose",
            ControllerName::Hold => "hold",
            ControllerName::LowerHead => "lower_head",
        }
    }
}

/// One phase as written.
#[derive(Debug, Clone, Deserialize, schemars::JsonSchema)]
#[serde(deny_unknown_fields)]
pub struct PhaseRaw {
    /// Unique phase name; not `done` or `abort`.
    pub name: String,
    /// The controller of the phase.
    pub controller: ControllerName,
    /// `head_pose`/`two_point` only; default `{ generate: params.candidates }`.
    #[serde(default)]
    pub modes: Option<ModesRaw>,
    /// What the controller tracks (which targets a controller needs: `docs/missions.md`).
    #[serde(default)]
    pub targets: TargetsRaw,
    /// Rhai run when the phase is entered.
    #[serde(default)]
    pub on_enter: Option<String>,
    /// Rhai run every control cycle of the phase.
    #[serde(default)]
    pub on_tick: Option<String>,
    /// Rhai run when the phase is left.
    #[serde(default)]
    pub on_exit: Option<String>,
    /// Rhai run when the mission aborts in this phase; default: hold, then lower a raised head over 2 s.
    #[serde(default)]
    pub on_abort: Option<String>,
    /// Tried in order every cycle; the first that fires wins.
    #[serde(default)]
    pub transitions: Vec<TransitionRaw>,
}

/// `s1` / `all`, `{ generate: k }` or `{ set: s1, otherwise: … }`.
#[derive(Debug, Clone)]
pub enum ModesRaw {
    Name(String),
    Map(ModesMapRaw),
}

/// The map forms: `{ generate: k }`, or `{ set: name, otherwise: choice }` (the robot's set
/// `name` if it has one, else `choice`). Which keys go together is checked in validation.
#[derive(Debug, Clone, Deserialize, schemars::JsonSchema)]
#[serde(deny_unknown_fields)]
pub struct ModesMapRaw {
    /// Number of admissible modes, as different as possible (1 to the number admissible).
    #[serde(default)]
    pub generate: Option<i64>,
    /// A mode-set name of the robot file, used when the robot has it.
    #[serde(default)]
    pub set: Option<String>,
    /// The choice when the robot has no set `set` (`all`, `{ generate: k }`, …).
    #[serde(default)]
    pub otherwise: Option<Box<ModesRaw>>,
}

impl<'de> Deserialize<'de> for ModesRaw {
    fn deserialize<D: serde::Deserializer<'de>>(d: D) -> Result<Self, D::Error> {
        struct V;
        impl<'de> serde::de::Visitor<'de> for V {
            type Value = ModesRaw;
            fn expecting(&self, f: &mut std::fmt::Formatter) -> std::fmt::Result {
                f.write_str(
                    "a mode-set name of the robot, `all`, `{ generate: k }` or `{ set: name, otherwise: … }`",
                )
            }
            fn visit_str<E: serde::de::Error>(self, v: &str) -> Result<ModesRaw, E> {
                Ok(ModesRaw::Name(v.to_string()))
            }
            fn visit_map<A: serde::de::MapAccess<'de>>(self, m: A) -> Result<ModesRaw, A::Error> {
                ModesMapRaw::deserialize(serde::de::value::MapAccessDeserializer::new(m))
                    .map(ModesRaw::Map)
            }
        }
        d.deserialize_any(V)
    }
}

impl schemars::JsonSchema for ModesRaw {
    fn schema_name() -> std::borrow::Cow<'static, str> {
        "Modes".into()
    }

    fn json_schema(generator: &mut schemars::SchemaGenerator) -> schemars::Schema {
        schemars::json_schema!({
            "description": "The wheel modes the phase selects from: a mode-set name of the robot file (`mode_sets`, e.g. `s1`), `all` (every mode that satisfies conditions (i)-(v)), `{ generate: k }` (a diverse set of k modes), or `{ set: name, otherwise: choice }` (the robot's set if it has one, else the choice).",
            "anyOf": [
                { "type": "string", "examples": ["all", "s1", "s2"] },
                generator.subschema_for::<ModesMapRaw>()
            ]
        })
    }
}

/// The targets of a phase; which ones a controller needs is checked in validation.
#[derive(Debug, Clone, Default, Deserialize, schemars::JsonSchema)]
#[serde(deny_unknown_fields)]
pub struct TargetsRaw {
    /// Head pose target (6: x, y, z, R, P, Y for `head_pose`; 3: x, y, Y for `two_point`).
    #[serde(default)]
    pub head: Option<TrajectoryRaw>,
    /// Tail pose target of `two_point` (x, y, Y).
    #[serde(default)]
    pub tail: Option<TrajectoryRaw>,
    /// Joint posture of `joint_pose`.
    #[serde(default)]
    pub joints: Option<JointsRaw>,
    /// Backbone curve of `shape_fit`.
    #[serde(default)]
    pub curve: Option<CurveRaw>,
    /// Speed of the head along the curve of `shape_fit` (m/s; negative: tail first).
    #[serde(default)]
    pub speed_m_s: Option<f64>,
    /// How long `lower_head` takes (s).
    #[serde(default)]
    pub duration_s: Option<f64>,
}

/// A trajectory: `frame` plus exactly one of `waypoints`, `arc`, `hold`, `rhai`, `teleop`.
#[derive(Debug, Clone, Default, Deserialize, schemars::JsonSchema)]
#[serde(deny_unknown_fields)]
pub struct TrajectoryRaw {
    /// Frame of the poses; default `world`.
    #[serde(default)]
    pub frame: Option<String>,
    /// Poses at times; after the last one the pose is held.
    #[serde(default)]
    pub waypoints: Option<Vec<WaypointRaw>>,
    /// Time law between waypoints; default `min_jerk`.
    #[serde(default)]
    pub law: Option<LawRaw>,
    /// A circle about a point (e.g. the door hinge).
    #[serde(default)]
    pub arc: Option<ArcRaw>,
    /// `true`: the pose at phase entry.
    #[serde(default)]
    pub hold: Option<bool>,
    /// A Rhai expression of `t` (phase time, s) and `state` giving the pose, or `#{ pose, rate }`.
    #[serde(default)]
    pub rhai: Option<String>,
    /// Operator teleoperation: per pose component (head: `x y z roll pitch yaw`; tail: `x y yaw`) an operator axis and its rate.
    #[serde(default)]
    pub teleop: Option<BTreeMap<String, TeleopRaw>>,
}

/// A time law name.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Deserialize, schemars::JsonSchema)]
#[serde(rename_all = "snake_case")]
pub enum LawRaw {
    /// Constant rate.
    Linear,
    /// Minimum jerk: zero rate and acceleration at both ends.
    MinJerk,
}

/// `{ t_s, pose: [..] }`.
#[derive(Debug, Clone, Deserialize, schemars::JsonSchema)]
#[serde(deny_unknown_fields)]
pub struct WaypointRaw {
    /// Phase time of the waypoint (s).
    pub t_s: f64,
    /// The pose (m for positions, angles for R, P, Y).
    pub pose: Vec<Angle>,
}

/// An arc about a point.
#[derive(Debug, Clone, Deserialize, schemars::JsonSchema)]
#[serde(deny_unknown_fields)]
pub struct ArcRaw {
    /// Centre of the circle `[x, y, z]` in the frame (m).
    pub center_m: [f64; 3],
    /// Normal of the circle's plane; default `[0, 0, 1]`.
    #[serde(default)]
    pub axis: Option<[f64; 3]>,
    /// Radius (m).
    pub radius_m: f64,
    /// Start angle, from the frame's x axis projected into the plane.
    pub from: Angle,
    /// End angle.
    pub to: Angle,
    /// Offset along the axis from the centre (m).
    #[serde(default)]
    pub along_axis_m: Option<f64>,
    /// `[R, P, Y]` (head) or `[Y]` (tail) at the start.
    pub orientation: Vec<Angle>,
    /// The orientation turns with the arc; default true.
    #[serde(default)]
    pub turn: Option<bool>,
    /// Time from `from` to `to` (s).
    pub duration_s: f64,
    /// Time law; default `min_jerk`.
    #[serde(default)]
    pub law: Option<LawRaw>,
}

/// `{ axis: left_y, rate: 0.02 }`.
#[derive(Debug, Clone, Deserialize, schemars::JsonSchema)]
#[serde(deny_unknown_fields)]
pub struct TeleopRaw {
    /// Operator axis name (in [-1, 1]), e.g. `left_y`.
    pub axis: String,
    /// Rate at full deflection (m/s or rad/s).
    pub rate: f64,
}

/// The `joints` target of `joint_pose`.
#[derive(Debug, Clone, Deserialize, schemars::JsonSchema)]
#[serde(deny_unknown_fields)]
pub struct JointsRaw {
    /// Every joint's goal; or
    #[serde(default)]
    pub to: Option<Vec<Angle>>,
    /// only the joints that change, by joint number (1-based): `{ 6: { deg: 20 } }`.
    #[serde(default, rename = "move")]
    pub moves: Option<BTreeMap<JointKey, Angle>>,
    /// Time to get there (s).
    pub duration_s: f64,
    /// Time law; default `min_jerk`.
    #[serde(default)]
    pub law: Option<LawRaw>,
}

/// A joint number as a map key: a YAML integer (`6:`) or a Rhai map's string key (`"6"`).
#[derive(Debug, Clone, Copy, PartialEq, Eq, PartialOrd, Ord, Deserialize)]
#[serde(try_from = "JointKeyRaw")]
pub struct JointKey(pub u64);

impl schemars::JsonSchema for JointKey {
    fn schema_name() -> std::borrow::Cow<'static, str> {
        "JointNumber".into()
    }

    fn json_schema(_: &mut schemars::SchemaGenerator) -> schemars::Schema {
        schemars::json_schema!({
            "description": "A joint number, 1 to 2n - 1.",
            "type": "string",
            "pattern": "^[1-9][0-9]*$"
        })
    }
}

#[derive(Deserialize)]
#[serde(untagged)]
enum JointKeyRaw {
    Number(u64),
    Text(String),
}

impl TryFrom<JointKeyRaw> for JointKey {
    type Error = String;
    fn try_from(k: JointKeyRaw) -> Result<Self, String> {
        match k {
            JointKeyRaw::Number(n) => Ok(JointKey(n)),
            JointKeyRaw::Text(s) => s
                .trim()
                .parse()
                .map(JointKey)
                .map_err(|_| format!("`{s}` is not a joint number")),
        }
    }
}

/// A curve: exactly one of `serpenoid`, `segments`, `own_shape`.
#[derive(Debug, Clone, Default, Deserialize, schemars::JsonSchema)]
#[serde(deny_unknown_fields)]
pub struct CurveRaw {
    /// A serpenoid curvature `amplitude sin(frequency s + phase) + bias`.
    #[serde(default)]
    pub serpenoid: Option<SerpenoidRaw>,
    /// Piecewise-constant curvature towards larger `s`.
    #[serde(default)]
    pub segments: Option<Vec<SegmentRaw>>,
    /// Curve position of the first segment (m); default 0.
    #[serde(default)]
    pub start_s_m: Option<f64>,
    /// The body's planar shape at phase entry, extended beyond the tail.
    #[serde(default)]
    pub own_shape: Option<OwnShapeRaw>,
}

/// Serpenoid curvature parameters.
#[derive(Debug, Clone, Deserialize, schemars::JsonSchema)]
#[serde(deny_unknown_fields)]
pub struct SerpenoidRaw {
    /// Curvature amplitude (1/m).
    pub amplitude_per_m: f64,
    /// Spatial frequency (rad/m).
    pub spatial_frequency_rad_m: f64,
    /// Phase of the wave; default 0.
    #[serde(default)]
    pub phase: Option<Angle>,
    /// Constant curvature added (1/m); default 0.
    #[serde(default)]
    pub bias_per_m: Option<f64>,
    /// Plane the curve bends in; default `yaw`.
    #[serde(default)]
    pub plane: Option<PlaneRaw>,
}

/// The plane a serpenoid bends in.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Deserialize, schemars::JsonSchema)]
#[serde(rename_all = "snake_case")]
pub enum PlaneRaw {
    Yaw,
    Pitch,
}

/// One piecewise-constant segment.
#[derive(Debug, Clone, Deserialize, schemars::JsonSchema)]
#[serde(deny_unknown_fields)]
pub struct SegmentRaw {
    /// Length of the segment (m).
    pub length_m: f64,
    /// Curvature in the yaw plane (1/m); default 0.
    #[serde(default)]
    pub kappa_yaw_per_m: Option<f64>,
    /// Curvature in the pitch plane (1/m); default 0.
    #[serde(default)]
    pub kappa_pitch_per_m: Option<f64>,
}

/// `own_shape: { extend: <curve> }`.
#[derive(Debug, Clone, Default, Deserialize, schemars::JsonSchema)]
#[serde(deny_unknown_fields)]
pub struct OwnShapeRaw {
    /// The curve beyond the tail; straight if omitted.
    #[serde(default)]
    pub extend: Option<Box<CurveRaw>>,
}

/// A transition: exactly one of `when`, `timeout_s`, `button`; then `next` (a phase, `done` or
/// `abort`) and, for `abort`, a `reason`.
#[derive(Debug, Clone, Deserialize, schemars::JsonSchema)]
#[serde(deny_unknown_fields)]
pub struct TransitionRaw {
    /// A Rhai condition over `state`.
    #[serde(default)]
    pub when: Option<String>,
    /// Fires when the phase time reaches this (s).
    #[serde(default)]
    pub timeout_s: Option<f64>,
    /// Fires while the operator holds this button.
    #[serde(default)]
    pub button: Option<String>,
    /// A phase name, `done` (success) or `abort`.
    pub next: String,
    /// With `next: abort`, the reason reported.
    #[serde(default)]
    pub reason: Option<String>,
}

/// `expect: { outcome, max_duration_s }`.
#[derive(Debug, Clone, Deserialize, schemars::JsonSchema)]
#[serde(deny_unknown_fields)]
pub struct ExpectRaw {
    /// The expected outcome.
    pub outcome: OutcomeRaw,
    /// Longest mission time the run may take (s).
    #[serde(default)]
    pub max_duration_s: Option<f64>,
}

/// `passed`, `failed`, `aborted`.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Deserialize, schemars::JsonSchema)]
#[serde(rename_all = "snake_case")]
pub enum OutcomeRaw {
    Passed,
    Failed,
    Aborted,
}
