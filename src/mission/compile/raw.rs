//! The mission file as written (`docs/missions.md`), shared by both front ends: the YAML front
//! end deserializes it from YAML, the Rhai front end from the maps a `.rhai` mission builds.
//! Unknown fields are rejected everywhere. [`super::validate`] turns it into a [`super::Mission`].

use std::collections::BTreeMap;

use serde::Deserialize;

use crate::control::ControlParams;
use crate::robot::Angle;

/// The top level of a mission file.
#[derive(Debug, Clone, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct MissionFile {
    pub name: String,
    #[serde(default)]
    pub hardware: bool,
    pub robot: String,
    #[serde(default)]
    pub world: Option<String>,
    #[serde(default)]
    pub params: Option<ControlParams>,
    #[serde(default)]
    pub stdlib: Vec<String>,
    #[serde(default)]
    pub script: Option<String>,
    #[serde(default)]
    pub frames: BTreeMap<String, FrameRaw>,
    pub phases: Vec<PhaseRaw>,
    #[serde(default)]
    pub expect: Option<ExpectRaw>,
    #[serde(default)]
    pub start: Option<StartRaw>,
}

/// The initial posture: base pose (wheel `n_h+1` on the ground, first base link level) in a
/// frame, and every joint angle.
#[derive(Debug, Clone, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct StartRaw {
    #[serde(default)]
    pub frame: Option<String>,
    #[serde(default)]
    pub base_xy_m: Option<[f64; 2]>,
    #[serde(default)]
    pub base_yaw: Option<Angle>,
    #[serde(default)]
    pub joints: Option<Vec<Angle>>,
    /// Instead of a posture: the door library's start in front of the knob (`src/door.rs`).
    #[serde(default)]
    pub door: Option<DoorStartRaw>,
}

/// `start: { door: { hook_gap_m } }`.
#[derive(Debug, Clone, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct DoorStartRaw {
    /// How far the hook starts short of the knob, along the door's normal (m); default 0.06.
    #[serde(default)]
    pub hook_gap_m: Option<f64>,
}

/// `{ world: door }` or `{ x_m, y_m, z_m, yaw }`.
#[derive(Debug, Clone, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct FrameRaw {
    #[serde(default)]
    pub world: Option<String>,
    #[serde(default)]
    pub x_m: Option<f64>,
    #[serde(default)]
    pub y_m: Option<f64>,
    #[serde(default)]
    pub z_m: Option<f64>,
    #[serde(default)]
    pub yaw: Option<Angle>,
}

/// The controller names.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum ControllerName {
    HeadPose,
    TwoPoint,
    ShapeFit,
    JointPose,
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
#[derive(Debug, Clone, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct PhaseRaw {
    pub name: String,
    pub controller: ControllerName,
    #[serde(default)]
    pub modes: Option<ModesRaw>,
    #[serde(default)]
    pub targets: TargetsRaw,
    #[serde(default)]
    pub on_enter: Option<String>,
    #[serde(default)]
    pub on_tick: Option<String>,
    #[serde(default)]
    pub on_exit: Option<String>,
    #[serde(default)]
    pub on_abort: Option<String>,
    #[serde(default)]
    pub transitions: Vec<TransitionRaw>,
}

/// `s1` / `all` or `{ generate: k }`.
#[derive(Debug, Clone)]
pub enum ModesRaw {
    Name(String),
    Generate(GenerateRaw),
}

/// `{ generate: k }`.
#[derive(Debug, Clone, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct GenerateRaw {
    pub generate: i64,
}

impl<'de> Deserialize<'de> for ModesRaw {
    fn deserialize<D: serde::Deserializer<'de>>(d: D) -> Result<Self, D::Error> {
        struct V;
        impl<'de> serde::de::Visitor<'de> for V {
            type Value = ModesRaw;
            fn expecting(&self, f: &mut std::fmt::Formatter) -> std::fmt::Result {
                f.write_str("a mode-set name of the robot, `all`, or `{ generate: k }`")
            }
            fn visit_str<E: serde::de::Error>(self, v: &str) -> Result<ModesRaw, E> {
                Ok(ModesRaw::Name(v.to_string()))
            }
            fn visit_map<A: serde::de::MapAccess<'de>>(self, m: A) -> Result<ModesRaw, A::Error> {
                GenerateRaw::deserialize(serde::de::value::MapAccessDeserializer::new(m))
                    .map(ModesRaw::Generate)
            }
        }
        d.deserialize_any(V)
    }
}

/// The targets of a phase; which ones a controller needs is checked in validation.
#[derive(Debug, Clone, Default, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct TargetsRaw {
    #[serde(default)]
    pub head: Option<TrajectoryRaw>,
    #[serde(default)]
    pub tail: Option<TrajectoryRaw>,
    #[serde(default)]
    pub joints: Option<JointsRaw>,
    #[serde(default)]
    pub curve: Option<CurveRaw>,
    #[serde(default)]
    pub speed_m_s: Option<f64>,
    /// How long `lower_head` takes (s).
    #[serde(default)]
    pub duration_s: Option<f64>,
}

/// A trajectory: `frame` plus exactly one of `waypoints`, `arc`, `hold`, `rhai`, `teleop`.
#[derive(Debug, Clone, Default, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct TrajectoryRaw {
    #[serde(default)]
    pub frame: Option<String>,
    #[serde(default)]
    pub waypoints: Option<Vec<WaypointRaw>>,
    #[serde(default)]
    pub law: Option<LawRaw>,
    #[serde(default)]
    pub arc: Option<ArcRaw>,
    #[serde(default)]
    pub hold: Option<bool>,
    #[serde(default)]
    pub rhai: Option<String>,
    #[serde(default)]
    pub teleop: Option<BTreeMap<String, TeleopRaw>>,
}

/// A time law name.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum LawRaw {
    Linear,
    MinJerk,
}

/// `{ t_s, pose: [..] }`.
#[derive(Debug, Clone, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct WaypointRaw {
    pub t_s: f64,
    pub pose: Vec<Angle>,
}

/// An arc about a point.
#[derive(Debug, Clone, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct ArcRaw {
    pub center_m: [f64; 3],
    #[serde(default)]
    pub axis: Option<[f64; 3]>,
    pub radius_m: f64,
    pub from: Angle,
    pub to: Angle,
    #[serde(default)]
    pub along_axis_m: Option<f64>,
    pub orientation: Vec<Angle>,
    #[serde(default)]
    pub turn: Option<bool>,
    pub duration_s: f64,
    #[serde(default)]
    pub law: Option<LawRaw>,
}

/// `{ axis: left_y, rate: 0.02 }`.
#[derive(Debug, Clone, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct TeleopRaw {
    pub axis: String,
    pub rate: f64,
}

/// The `joints` target of `joint_pose`.
#[derive(Debug, Clone, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct JointsRaw {
    /// Every joint's goal; or
    #[serde(default)]
    pub to: Option<Vec<Angle>>,
    /// only the joints that change, by joint number (1-based): `{ 6: { deg: 20 } }`.
    #[serde(default, rename = "move")]
    pub moves: Option<BTreeMap<JointKey, Angle>>,
    pub duration_s: f64,
    #[serde(default)]
    pub law: Option<LawRaw>,
}

/// A joint number as a map key: a YAML integer (`6:`) or a Rhai map's string key (`"6"`).
#[derive(Debug, Clone, Copy, PartialEq, Eq, PartialOrd, Ord, Deserialize)]
#[serde(try_from = "JointKeyRaw")]
pub struct JointKey(pub u64);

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
#[derive(Debug, Clone, Default, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct CurveRaw {
    #[serde(default)]
    pub serpenoid: Option<SerpenoidRaw>,
    #[serde(default)]
    pub segments: Option<Vec<SegmentRaw>>,
    #[serde(default)]
    pub start_s_m: Option<f64>,
    #[serde(default)]
    pub own_shape: Option<OwnShapeRaw>,
}

/// Serpenoid curvature parameters.
#[derive(Debug, Clone, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct SerpenoidRaw {
    pub amplitude_per_m: f64,
    pub spatial_frequency_rad_m: f64,
    #[serde(default)]
    pub phase: Option<Angle>,
    #[serde(default)]
    pub bias_per_m: Option<f64>,
    #[serde(default)]
    pub plane: Option<PlaneRaw>,
}

/// The plane a serpenoid bends in.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum PlaneRaw {
    Yaw,
    Pitch,
}

/// One piecewise-constant segment.
#[derive(Debug, Clone, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct SegmentRaw {
    pub length_m: f64,
    #[serde(default)]
    pub kappa_yaw_per_m: Option<f64>,
    #[serde(default)]
    pub kappa_pitch_per_m: Option<f64>,
}

/// `own_shape: { extend: <curve> }`.
#[derive(Debug, Clone, Default, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct OwnShapeRaw {
    #[serde(default)]
    pub extend: Option<Box<CurveRaw>>,
}

/// A transition: exactly one of `when`, `timeout_s`, `button`; then `next` (a phase, `done` or
/// `abort`) and, for `abort`, a `reason`.
#[derive(Debug, Clone, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct TransitionRaw {
    #[serde(default)]
    pub when: Option<String>,
    #[serde(default)]
    pub timeout_s: Option<f64>,
    #[serde(default)]
    pub button: Option<String>,
    pub next: String,
    #[serde(default)]
    pub reason: Option<String>,
}

/// `expect: { outcome, max_duration_s }`.
#[derive(Debug, Clone, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct ExpectRaw {
    pub outcome: OutcomeRaw,
    #[serde(default)]
    pub max_duration_s: Option<f64>,
}

/// `passed`, `failed`, `aborted`.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum OutcomeRaw {
    Passed,
    Failed,
    Aborted,
}
