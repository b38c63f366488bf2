//! The robot description file (`missions/robots/*.yaml`), documented in `docs/robot-file.md`.
//!
//! Angles are given either as a plain number (radians) or as `{ deg: 100 }` / `{ rad: 1.745 }`.
//! Parse errors name the file, line and column; validation errors name the field path.

use std::path::{Path, PathBuf};

use serde::Deserialize;
use thiserror::Error;

use crate::kinematics::mode::{Mode, ModelPhase};
use crate::kinematics::Geometry;
use crate::math::DVec3;
use crate::number::{check, Range};
use crate::origin::Origin;

/// An angle in a description file: a number in radians, or `{ deg: x }` / `{ rad: x }`.
#[derive(Debug, Clone, Copy, PartialEq, Deserialize, schemars::JsonSchema)]
#[serde(untagged)]
pub enum Angle {
    Radians(f64),
    Tagged(TaggedAngle),
}

/// The tagged form of an [`Angle`].
#[derive(Debug, Clone, Copy, PartialEq, Deserialize, schemars::JsonSchema)]
#[serde(deny_unknown_fields)]
pub struct TaggedAngle {
    /// Degrees.
    #[serde(default)]
    deg: Option<f64>,
    /// Radians.
    #[serde(default)]
    rad: Option<f64>,
}

impl Angle {
    /// The angle in radians (`{ deg, rad }` both given: their sum, which is rarely meant but exact).
    pub fn radians(self) -> f64 {
        match self {
            Angle::Radians(r) => r,
            Angle::Tagged(t) => t.deg.unwrap_or(0.0).to_radians() + t.rad.unwrap_or(0.0),
        }
    }
}

/// Joint limits of the yaw and pitch joints (symmetric: `|ψ_k| ≤ limit`).
#[derive(Debug, Clone, Deserialize, schemars::JsonSchema)]
#[serde(deny_unknown_fields)]
pub struct JointLimitsSpec {
    /// Limit of every yaw joint.
    pub yaw: Angle,
    /// Limit of every pitch joint.
    pub pitch: Angle,
}

/// Default largest joint speed (rad/s): the paper's `u_lim` (Sec. 6, Eq. 22).
pub const DEFAULT_JOINT_SPEED_RAD_S: f64 = 2.0;

/// Largest speed of the yaw and pitch joints (rad/s): every backend bounds each joint goal's
/// change per control cycle to this speed times the cycle (`backend::step_limit`).
#[derive(Debug, Clone, Deserialize, schemars::JsonSchema)]
#[serde(deny_unknown_fields)]
pub struct JointSpeedLimitsSpec {
    /// Largest speed of the yaw joints (rad/s).
    pub yaw_rad_s: f64,
    /// Largest speed of the pitch joints (rad/s).
    pub pitch_rad_s: f64,
}

/// Servo chain description: model, ids and calibration.
#[derive(Debug, Clone, Deserialize, schemars::JsonSchema)]
#[serde(deny_unknown_fields)]
pub struct ServoSpec {
    /// Servo model, e.g. `XM540-W270-R`.
    pub model: String,
    /// Servo id of each joint `1..2n-1`; default: joint k on id k.
    #[serde(default)]
    pub ids: Option<Vec<u8>>,
    /// Per-joint zero offset (rad, added to the joint angle to get the servo angle); default 0.
    #[serde(default)]
    pub zero_offsets: Option<Vec<Angle>>,
    /// Per-joint direction (+1 or −1); default +1.
    #[serde(default)]
    pub directions: Option<Vec<i8>>,
    /// Bus baud rate for the Dynamixel backend (bit/s); default 1 000 000.
    #[serde(default)]
    pub baud: Option<u32>,
}

/// Named mode sets shipped with the robot (e.g. Table 3's `s1`, `s2`).
#[derive(Debug, Clone, Deserialize, schemars::JsonSchema)]
#[serde(deny_unknown_fields)]
pub struct ModeSetSpec {
    /// `1` (head pose control) or `2` (two-point control).
    pub phase: u32,
    /// The wheel modes, each a string of `0` (grounded) and `1` (lifted) per base wheel pair.
    pub modes: Vec<String>,
}

/// The file as written.
#[derive(Debug, Clone, Deserialize, schemars::JsonSchema)]
#[serde(deny_unknown_fields)]
pub struct RobotFile {
    /// Robot name.
    pub name: String,
    /// `n`, the number of wheel pairs.
    pub wheel_pairs: usize,
    /// `n_h`, the number of head-part wheel pairs.
    pub head_wheels: usize,
    /// Length `l` of every link (m).
    pub link_length_m: f64,
    /// Wheel radius (m).
    pub wheel_radius_m: f64,
    /// Joint limits `|psi_k| <= limit`.
    pub joint_limits: JointLimitsSpec,
    /// Largest joint speeds (rad/s); default 2.0 for both, the paper's `u_lim` (Eq. 22), so a
    /// model-based step that passes the input constraint is never cut.
    #[serde(default)]
    pub joint_speed_limits: Option<JointSpeedLimitsSpec>,
    /// `n_c` of condition (i): adjacent lifted base wheel pairs at most.
    pub max_adjacent_lifted: usize,
    /// Hook tip in the head frame (m); default 3 cm ahead of the head tip, 2 cm below.
    #[serde(default)]
    pub hook_offset_m: Option<[f64; 3]>,
    /// Radius of the capsule around each link for collision checks (m); default 0.045.
    #[serde(default, deserialize_with = "written_number")]
    #[schemars(with = "f64", transform = without_default)]
    pub body_radius_m: Option<f64>,
    /// Height by which a lifted base wheel is raised (m); default 0.01.
    #[serde(default, deserialize_with = "written_number")]
    #[schemars(with = "f64", transform = without_default)]
    pub lift_height_m: Option<f64>,
    /// The servo chain.
    pub servos: ServoSpec,
    /// Named mode sets (Table 3's `s1`, `s2`).
    #[serde(default)]
    pub mode_sets: std::collections::BTreeMap<String, ModeSetSpec>,
    /// Masses and friction for the physics backend; every field has a default.
    #[serde(default)]
    pub physics: Option<PhysicsSpec>,
}

/// Default mass of one link (kg): an XM540-W270-R (165 g, ROBOTIS e-Manual) plus 35 g of frame
/// and shell; 30 links and 30 wheels of the paper robot make 6.3 kg.
pub const DEFAULT_LINK_MASS_KG: f64 = 0.2;
/// Default mass of one wheel (kg), two per pair.
pub const DEFAULT_WHEEL_MASS_KG: f64 = 0.01;
/// Default width of one wheel (m).
pub const DEFAULT_WHEEL_WIDTH_M: f64 = 0.015;
/// Default distance between the mid-planes of a pair's two wheels (m): the kinematic
/// simulator's track width.
pub const DEFAULT_WHEEL_TRACK_M: f64 = 0.1;
/// Default wheel–floor friction coefficient (silicone tyres, "sufficiently large", Sec. 2).
pub const DEFAULT_WHEEL_FRICTION: f64 = 1.0;
/// Default friction coefficient of the smooth outer shell against the door and walls.
pub const DEFAULT_BODY_FRICTION: f64 = 0.3;
/// Default pull (N) above which the hook slips off the knob.
pub const DEFAULT_HOOK_PULL_OFF_N: f64 = 15.0;

/// The robot's physical properties as written (the `physics:` section, `docs/robot-file.md`).
#[derive(Debug, Clone, Default, Deserialize, schemars::JsonSchema)]
#[serde(deny_unknown_fields)]
pub struct PhysicsSpec {
    /// Mass of one link (kg); default 0.2.
    #[serde(default, deserialize_with = "written_number")]
    #[schemars(with = "f64", transform = without_default)]
    pub link_mass_kg: Option<f64>,
    /// Mass of one wheel (kg); default 0.01.
    #[serde(default, deserialize_with = "written_number")]
    #[schemars(with = "f64", transform = without_default)]
    pub wheel_mass_kg: Option<f64>,
    /// Width of one wheel (m); default 0.015.
    #[serde(default, deserialize_with = "written_number")]
    #[schemars(with = "f64", transform = without_default)]
    pub wheel_width_m: Option<f64>,
    /// Distance between the mid-planes of a pair's wheels (m); default 0.1.
    #[serde(default, deserialize_with = "written_number")]
    #[schemars(with = "f64", transform = without_default)]
    pub wheel_track_m: Option<f64>,
    /// Wheel-floor friction coefficient; default 1.0.
    #[serde(default, deserialize_with = "written_number")]
    #[schemars(with = "f64", transform = without_default)]
    pub wheel_friction: Option<f64>,
    /// Friction coefficient of the shell against door and walls; default 0.3.
    #[serde(default, deserialize_with = "written_number")]
    #[schemars(with = "f64", transform = without_default)]
    pub body_friction: Option<f64>,
    /// Pull above which the hook slips off the knob (N); default 15.
    #[serde(default, deserialize_with = "written_number")]
    #[schemars(with = "f64", transform = without_default)]
    pub hook_pull_off_n: Option<f64>,
    #[serde(default, deserialize_with = "written_number")]
    #[schemars(with = "f64", transform = without_default)]
    pub servo_stall_torque_n_m: Option<f64>,
    #[serde(default, deserialize_with = "written_number")]
    #[schemars(with = "f64", transform = without_default)]
    pub servo_stiffness_n_m_per_rad: Option<f64>,
}

/// An optional number of the robot file: optional as a key (absent, it takes its default), but
/// a key that is written needs a number. `link_mass_kg:` with nothing after it (YAML null) is an error at its
/// position, not the default: a value left out by mistake is not silently replaced.
fn written_number<'de, D: serde::Deserializer<'de>>(d: D) -> Result<Option<f64>, D::Error> {
    struct Written;
    impl<'de> serde::de::Visitor<'de> for Written {
        type Value = Option<f64>;
        fn expecting(&self, f: &mut std::fmt::Formatter) -> std::fmt::Result {
            f.write_str("a number")
        }
        fn visit_f64<E: serde::de::Error>(self, v: f64) -> Result<Self::Value, E> {
            Ok(Some(v))
        }
        fn visit_i64<E: serde::de::Error>(self, v: i64) -> Result<Self::Value, E> {
            Ok(Some(v as f64))
        }
        fn visit_u64<E: serde::de::Error>(self, v: u64) -> Result<Self::Value, E> {
            Ok(Some(v as f64))
        }
        fn visit_unit<E: serde::de::Error>(self) -> Result<Self::Value, E> {
            Err(E::custom(
                "the key has no value: write a number, or leave the key out for its default",
            ))
        }
    }
    d.deserialize_any(Written)
}

/// The schema of a [`written_number`]: a number; its default is in the description (the
/// `Option`'s `null` is not a value the file may write).
fn without_default(schema: &mut schemars::Schema) {
    schema.remove("default");
}

/// The robot's validated physical properties, used by the physics backend only.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct RobotPhysics {
    /// Mass of each of the `2n` links (kg), servo and frame, spread over the link's capsule.
    pub link_mass_kg: f64,
    /// Mass of each of the `2n` wheels (kg).
    pub wheel_mass_kg: f64,
    /// Width of each wheel (m).
    pub wheel_width_m: f64,
    /// Distance between the mid-planes of a pair's two wheels (m).
    pub wheel_track_m: f64,
    /// Wheel–floor friction coefficient.
    pub wheel_friction: f64,
    /// Friction coefficient of the body shell against the door leaf and walls.
    pub body_friction: f64,
    /// Pull (N) above which the hook slips off the knob.
    pub hook_pull_off_n: f64,
    /// The servos' stall torque (N·m), if the file sets it; else the physics backend's own
    /// (10.6, the XM540-W270-R at 12 V).
    pub servo_stall_torque_n_m: Option<f64>,
    /// The position gain of the servos' PD law (N·m/rad), if the file sets it (the servo's
    /// Position P Gain); else the physics backend's own (60).
    pub servo_stiffness_n_m_per_rad: Option<f64>,
}

impl Default for RobotPhysics {
    fn default() -> Self {
        RobotPhysics {
            link_mass_kg: DEFAULT_LINK_MASS_KG,
            wheel_mass_kg: DEFAULT_WHEEL_MASS_KG,
            wheel_width_m: DEFAULT_WHEEL_WIDTH_M,
            wheel_track_m: DEFAULT_WHEEL_TRACK_M,
            wheel_friction: DEFAULT_WHEEL_FRICTION,
            body_friction: DEFAULT_BODY_FRICTION,
            hook_pull_off_n: DEFAULT_HOOK_PULL_OFF_N,
            servo_stall_torque_n_m: None,
            servo_stiffness_n_m_per_rad: None,
        }
    }
}

impl RobotPhysics {
    /// Total mass of the robot (kg): `2n` links and `2n` wheels.
    pub fn total_mass_kg(&self, n: usize) -> f64 {
        2.0 * n as f64 * (self.link_mass_kg + self.wheel_mass_kg)
    }
}

/// Validates the `physics:` section; `number` checks one field by its path.
fn physics_of(
    spec: Option<&PhysicsSpec>,
    number: &dyn Fn(&str, f64, Range) -> Result<f64, RobotError>,
) -> Result<RobotPhysics, RobotError> {
    let d = RobotPhysics::default();
    let Some(s) = spec else {
        return Ok(d);
    };
    let field = |name: &str, v: Option<f64>, default: f64, range: Range| {
        number(&format!("physics.{name}"), v.unwrap_or(default), range)
    };
    let wheel_track_m = field(
        "wheel_track_m",
        s.wheel_track_m,
        d.wheel_track_m,
        Range::Positive,
    )?;
    Ok(RobotPhysics {
        link_mass_kg: field(
            "link_mass_kg",
            s.link_mass_kg,
            d.link_mass_kg,
            Range::Positive,
        )?,
        wheel_mass_kg: field(
            "wheel_mass_kg",
            s.wheel_mass_kg,
            d.wheel_mass_kg,
            Range::Positive,
        )?,
        // The two wheels of a pair must not overlap.
        wheel_width_m: field(
            "wheel_width_m",
            s.wheel_width_m,
            d.wheel_width_m,
            Range::Open(0.0, wheel_track_m),
        )?,
        wheel_track_m,
        wheel_friction: field(
            "wheel_friction",
            s.wheel_friction,
            d.wheel_friction,
            Range::OpenClosed(0.0, 10.0),
        )?,
        body_friction: field(
            "body_friction",
            s.body_friction,
            d.body_friction,
            Range::OpenClosed(0.0, 10.0),
        )?,
        hook_pull_off_n: field(
            "hook_pull_off_n",
            s.hook_pull_off_n,
            d.hook_pull_off_n,
            Range::Positive,
        )?,
        servo_stall_torque_n_m: s
            .servo_stall_torque_n_m
            .map(|v| number("physics.servo_stall_torque_n_m", v, Range::Positive))
            .transpose()?,
        servo_stiffness_n_m_per_rad: s
            .servo_stiffness_n_m_per_rad
            .map(|v| number("physics.servo_stiffness_n_m_per_rad", v, Range::Positive))
            .transpose()?,
    })
}

/// A validated robot description.
#[derive(Debug, Clone)]
pub struct Robot {
    pub name: String,
    /// `n`, the number of wheel pairs (`2n` links, `2n−1` joints).
    pub n: usize,
    /// `n_h`, the number of head-part wheel pairs.
    pub n_h: usize,
    /// `l`, the link length (m).
    pub link_length_m: f64,
    /// `r`, the wheel radius (m).
    pub wheel_radius_m: f64,
    /// Limit of the yaw joints (rad).
    pub yaw_limit_rad: f64,
    /// Limit of the pitch joints (rad).
    pub pitch_limit_rad: f64,
    /// Largest speed of the yaw joints (rad/s).
    pub yaw_speed_rad_s: f64,
    /// Largest speed of the pitch joints (rad/s).
    pub pitch_speed_rad_s: f64,
    /// `n_c` of condition (i).
    pub n_c: usize,
    /// Hook tip in the head frame (m).
    pub hook_offset_m: [f64; 3],
    /// Capsule radius of every link for collision checks (m).
    pub body_radius_m: f64,
    /// Lift height of a lifted base wheel (m).
    pub lift_height_m: f64,
    pub servo_model: String,
    /// Servo id of joint k at index k−1.
    pub servo_ids: Vec<u8>,
    /// Zero offset of joint k at index k−1 (rad).
    pub zero_offsets_rad: Vec<f64>,
    /// Direction of joint k at index k−1 (+1 or −1).
    pub directions: Vec<i8>,
    pub baud: u32,
    /// Named mode sets with their phase.
    pub mode_sets: Vec<(String, ModelPhase, Vec<Mode>)>,
    /// Masses and friction (physics backend only).
    pub physics: RobotPhysics,
}

/// An error in a robot file.
#[derive(Debug, Error)]
pub enum RobotError {
    #[error("{path}: cannot read: {source}")]
    Io {
        path: PathBuf,
        source: std::io::Error,
    },
    #[error("{origin}: {message}")]
    Parse { origin: Origin, message: String },
    #[error("{path}: {field}: {message}")]
    Invalid {
        path: PathBuf,
        field: String,
        message: String,
    },
}

impl Geometry {
    /// The geometry of a validated robot.
    pub fn of(robot: &Robot) -> Self {
        Geometry {
            n: robot.n,
            n_h: robot.n_h,
            link_length_m: robot.link_length_m,
            wheel_radius_m: robot.wheel_radius_m,
            hook_offset_m: DVec3::from_array(robot.hook_offset_m),
        }
    }
}

impl Robot {
    /// Reads and validates a robot file.
    pub fn load(path: &Path) -> Result<Robot, RobotError> {
        let text = std::fs::read_to_string(path).map_err(|source| RobotError::Io {
            path: path.to_path_buf(),
            source,
        })?;
        Self::from_yaml_str(&text, path)
    }

    /// Parses and validates a robot description; `path` is used in error messages only.
    pub fn from_yaml_str(text: &str, path: &Path) -> Result<Robot, RobotError> {
        let file: RobotFile = serde_yaml::from_str(text).map_err(|e| yaml_error(path, &e))?;
        Self::from_file(file, path)
    }

    /// Validates a parsed description.
    pub fn from_file(f: RobotFile, path: &Path) -> Result<Robot, RobotError> {
        let invalid = |field: &str, message: String| RobotError::Invalid {
            path: path.to_path_buf(),
            field: field.to_string(),
            message,
        };
        let n = f.wheel_pairs;
        let n_h = f.head_wheels;
        if n < 4 {
            return Err(invalid("wheel_pairs", format!("need n ≥ 4, got {n}")));
        }
        if n_h < 1 || n_h + 3 > n {
            return Err(invalid(
                "head_wheels",
                format!("need 1 ≤ n_h ≤ n − 3 = {}, got {n_h}", n - 3),
            ));
        }
        let number =
            |field: &str, v: f64, range: Range| check(v, range).map_err(|m| invalid(field, m));
        if f.max_adjacent_lifted < 1 || f.max_adjacent_lifted > n - n_h {
            return Err(invalid(
                "max_adjacent_lifted",
                format!(
                    "need 1 ≤ n_c ≤ n − n_h = {}, got {}",
                    n - n_h,
                    f.max_adjacent_lifted
                ),
            ));
        }
        let link_length_m = number("link_length_m", f.link_length_m, Range::Positive)?;
        let wheel_radius_m = number("wheel_radius_m", f.wheel_radius_m, Range::Positive)?;
        let limit = Range::OpenClosed(0.0, std::f64::consts::PI);
        let yaw_limit_rad = number("joint_limits.yaw", f.joint_limits.yaw.radians(), limit)?;
        let pitch_limit_rad = number("joint_limits.pitch", f.joint_limits.pitch.radians(), limit)?;
        let (yaw_speed, pitch_speed) = f.joint_speed_limits.as_ref().map_or(
            (DEFAULT_JOINT_SPEED_RAD_S, DEFAULT_JOINT_SPEED_RAD_S),
            |s| (s.yaw_rad_s, s.pitch_rad_s),
        );
        let yaw_speed_rad_s = number("joint_speed_limits.yaw_rad_s", yaw_speed, Range::Positive)?;
        let pitch_speed_rad_s = number(
            "joint_speed_limits.pitch_rad_s",
            pitch_speed,
            Range::Positive,
        )?;
        let hook_offset_m = f.hook_offset_m.unwrap_or([0.03, 0.0, -0.02]);
        for (i, v) in hook_offset_m.iter().enumerate() {
            number(&format!("hook_offset_m[{i}]"), *v, Range::Finite)?;
        }
        // A capsule of half a link or more touches the capsule two links on when the body is
        // straight: every standing robot would be in self-collision.
        let body_radius_m = check(
            f.body_radius_m.unwrap_or(0.045),
            Range::Open(0.0, 0.5 * link_length_m),
        )
        .map_err(|m| {
            invalid(
                "body_radius_m",
                format!("{m} (less than half the link length: a straight body would touch itself)"),
            )
        })?;
        let lift_height_m = number(
            "lift_height_m",
            f.lift_height_m.unwrap_or(0.01),
            Range::Open(0.0, link_length_m),
        )?;
        let joints = 2 * n - 1;
        let servo_ids = match f.servos.ids {
            Some(ids) => {
                if ids.len() != joints {
                    return Err(invalid(
                        "servos.ids",
                        format!("need {joints} ids, got {}", ids.len()),
                    ));
                }
                let mut sorted = ids.clone();
                sorted.sort_unstable();
                if sorted.windows(2).any(|w| w[0] == w[1]) {
                    return Err(invalid("servos.ids", "ids must be unique".into()));
                }
                if let Some(i) = ids.iter().position(|&id| id > 252) {
                    return Err(invalid(
                        &format!("servos.ids[{i}]"),
                        format!("id {} is outside 0..=252", ids[i]),
                    ));
                }
                ids
            }
            None => {
                if joints > 252 {
                    return Err(invalid(
                        "servos.ids",
                        "too many joints for default ids".into(),
                    ));
                }
                (1..=joints as u8).collect()
            }
        };
        let zero_offsets_rad = match f.servos.zero_offsets {
            Some(v) if v.len() != joints => {
                return Err(invalid(
                    "servos.zero_offsets",
                    format!("need {joints} entries, got {}", v.len()),
                ))
            }
            Some(v) => {
                let mut out = Vec::with_capacity(joints);
                for (i, a) in v.into_iter().enumerate() {
                    let field = format!("servos.zero_offsets[{i}]");
                    out.push(number(
                        &field,
                        a.radians(),
                        Range::AbsAtMost(std::f64::consts::PI),
                    )?);
                }
                out
            }
            None => vec![0.0; joints],
        };
        let directions = match f.servos.directions {
            Some(v) if v.len() != joints => {
                return Err(invalid(
                    "servos.directions",
                    format!("need {joints} entries, got {}", v.len()),
                ))
            }
            Some(v) => {
                if let Some(i) = v.iter().position(|d| *d != 1 && *d != -1) {
                    return Err(invalid(
                        &format!("servos.directions[{i}]"),
                        "must be 1 or -1".into(),
                    ));
                }
                v
            }
            None => vec![1; joints],
        };
        let baud = f.servos.baud.unwrap_or(1_000_000);
        number("servos.baud", f64::from(baud), Range::Positive)?;
        let mut mode_sets = Vec::new();
        for (name, set) in f.mode_sets {
            let field = format!("mode_sets.{name}");
            let phase = ModelPhase::from_number(set.phase).ok_or_else(|| {
                invalid(
                    &format!("{field}.phase"),
                    format!("must be 1 or 2, got {}", set.phase),
                )
            })?;
            let mut modes = Vec::new();
            for (i, s) in set.modes.iter().enumerate() {
                let m = Mode::parse_for(s, n)
                    .and_then(|m| m.check(phase, n_h, f.max_adjacent_lifted).map(|_| m))
                    .map_err(|e| invalid(&format!("{field}.modes[{i}]"), e.to_string()))?;
                modes.push(m);
            }
            if modes.is_empty() {
                return Err(invalid(
                    &format!("{field}.modes"),
                    "a mode set needs at least one mode".into(),
                ));
            }
            mode_sets.push((name, phase, modes));
        }
        let physics = physics_of(f.physics.as_ref(), &number)?;
        Ok(Robot {
            name: f.name,
            n,
            n_h,
            link_length_m,
            wheel_radius_m,
            yaw_limit_rad,
            pitch_limit_rad,
            yaw_speed_rad_s,
            pitch_speed_rad_s,
            n_c: f.max_adjacent_lifted,
            hook_offset_m,
            body_radius_m,
            lift_height_m,
            servo_model: f.servos.model,
            servo_ids,
            zero_offsets_rad,
            directions,
            baud,
            mode_sets,
            physics,
        })
    }

    /// Number of joints, `2n − 1`.
    pub fn joint_count(&self) -> usize {
        2 * self.n - 1
    }

    /// Length of the model joint vector `ψ~` (Eq. 2): `n + n_h + 1`.
    pub fn model_dof(&self) -> usize {
        self.n + self.n_h + 1
    }

    /// Limit of joint `k` (1-based): yaw limit for odd k, pitch limit for even k.
    pub fn joint_limit_rad(&self, k: usize) -> f64 {
        if k % 2 == 1 {
            self.yaw_limit_rad
        } else {
            self.pitch_limit_rad
        }
    }

    /// Largest speed of joint `k` (1-based, rad/s): yaw joints are odd, pitch joints even.
    pub fn joint_speed_limit_rad_s(&self, k: usize) -> f64 {
        if k % 2 == 1 {
            self.yaw_speed_rad_s
        } else {
            self.pitch_speed_rad_s
        }
    }

    /// A named mode set.
    pub fn mode_set(&self, name: &str) -> Option<(ModelPhase, &[Mode])> {
        self.mode_sets
            .iter()
            .find(|(n, _, _)| n == name)
            .map(|(_, p, m)| (*p, m.as_slice()))
    }
}

/// Where a YAML error is and what it says: `(line, column, message)`, 1-based (0 when the
/// parser gives no place), the message without serde_yaml's own " at line L column C". Every
/// file format of the project reports its parse errors through this.
pub fn yaml_error_parts(e: &serde_yaml::Error) -> (usize, usize, String) {
    let (line, column) = e
        .location()
        .map(|l| (l.line(), l.column()))
        .unwrap_or((0, 0));
    (line, column, strip_location(&e.to_string()))
}

/// Turns a YAML error into file:line:column form (the column of the offending token).
pub fn yaml_error(path: &Path, e: &serde_yaml::Error) -> RobotError {
    let (line, column, message) = yaml_error_parts(e);
    RobotError::Parse {
        origin: Origin::new(path, line, column),
        message,
    }
}

/// Removes the trailing " at line L column C" that serde_yaml appends to its messages, since we
/// print the location in front.
pub fn strip_location(message: &str) -> String {
    match message.rfind(" at line ") {
        Some(i) => message[..i].to_string(),
        None => message.to_string(),
    }
}

/// The robot's placement: by its base (see [`crate::kinematics::head_pose_for_base`]).
#[derive(Debug, Clone, PartialEq)]
pub struct Posture {
    pub base_x_m: f64,
    pub base_y_m: f64,
    pub base_yaw_rad: f64,
    /// All `2n−1` joint angles (rad); `None` = straight.
    pub joints_rad: Option<Vec<f64>>,
}

impl Posture {
    /// All joint angles of the posture for `robot` (straight where it gives none), checked: as
    /// many as the robot has, every value finite and every joint within its limit. The error
    /// says which.
    pub fn joints_for(&self, robot: &Robot) -> Result<Vec<f64>, String> {
        let joints = robot.joint_count();
        let psi = self.joints_rad.clone().unwrap_or_else(|| vec![0.0; joints]);
        if psi.len() != joints {
            return Err(format!("need {joints} joint angles, got {}", psi.len()));
        }
        let values = [self.base_x_m, self.base_y_m, self.base_yaw_rad];
        if psi.iter().chain(&values).any(|v| !v.is_finite()) {
            return Err("non-finite value".into());
        }
        for (k, q) in psi.iter().enumerate() {
            let lim = robot.joint_limit_rad(k + 1);
            if q.abs() > lim {
                return Err(format!(
                    "joint {} at {q} rad is beyond its limit {lim} rad",
                    k + 1
                ));
            }
        }
        Ok(psi)
    }
}

impl Default for Posture {
    /// Straight, wheel `n_h+1` at the origin, base yaw 0.
    fn default() -> Self {
        Posture {
            base_x_m: 0.0,
            base_y_m: 0.0,
            base_yaw_rad: 0.0,
            joints_rad: None,
        }
    }
}

#[cfg(test)]
pub(crate) mod tests {
    use super::*;

    pub(crate) fn paper_robot() -> Robot {
        let path = Path::new(env!("CARGO_MANIFEST_DIR")).join("missions/robots/paper_snake15.yaml");
        Robot::load(&path).expect("paper robot loads")
    }

    pub(crate) fn second_robot() -> Robot {
        let path = Path::new(env!("CARGO_MANIFEST_DIR")).join("missions/robots/snake10_h3.yaml");
        Robot::load(&path).expect("second robot loads")
    }

    #[test]
    fn paper_robot_matches_section_6() {
        let r = paper_robot();
        assert_eq!((r.n, r.n_h, r.n_c), (15, 2, 2));
        assert!((r.yaw_limit_rad - 5.0 * std::f64::consts::PI / 9.0).abs() < 1e-12);
        assert!((r.pitch_limit_rad - 2.0 * std::f64::consts::PI / 3.0).abs() < 1e-12);
        assert_eq!(r.servo_ids, (1..=29).collect::<Vec<u8>>());
        let (p1, s1) = r.mode_set("s1").unwrap();
        assert_eq!(p1, ModelPhase::HeadPose);
        assert_eq!(s1.len(), 5);
        let (p2, s2) = r.mode_set("s2").unwrap();
        assert_eq!(p2, ModelPhase::TwoPoint);
        assert_eq!(s2.len(), 5);
        for m in s1.iter() {
            assert_eq!(m.n_sigma(), 8, "{m}");
            assert!(m.check(ModelPhase::HeadPose, r.n_h, r.n_c).is_ok());
        }
        for m in s2.iter() {
            assert_eq!(m.n_sigma(), 6, "{m}");
            assert!(m.check(ModelPhase::TwoPoint, r.n_h, r.n_c).is_ok());
        }
    }

    #[test]
    fn parse_error_names_line_and_column() {
        let text = "name: x\nwheel_pairs: 15\nhead_wheels: two\n";
        let err = Robot::from_yaml_str(text, Path::new("r.yaml"))
            .unwrap_err()
            .to_string();
        assert!(err.starts_with("r.yaml:3:"), "{err}");
    }

    #[test]
    fn a_number_written_without_a_value_is_refused_at_its_line() {
        let text = std::fs::read_to_string(
            Path::new(env!("CARGO_MANIFEST_DIR")).join("missions/robots/paper_snake15.yaml"),
        )
        .unwrap();
        // The paper robot writes both (lines 14 and 15); written empty, neither takes its
        // default.
        for (field, line) in [("body_radius_m", 14), ("lift_height_m", 15)] {
            let empty: Vec<String> = text
                .lines()
                .map(|l| match l.starts_with(&format!("{field}:")) {
                    true => format!("{field}:"),
                    false => l.to_string(),
                })
                .collect();
            let err = Robot::from_yaml_str(&empty.join("\n"), Path::new("r.yaml"))
                .unwrap_err()
                .to_string();
            assert!(err.starts_with(&format!("r.yaml:{line}:")), "{err}");
            assert!(err.contains(field) && err.contains("no value"), "{err}");
        }
    }

    #[test]
    fn unknown_field_is_rejected() {
        let text = std::fs::read_to_string(
            Path::new(env!("CARGO_MANIFEST_DIR")).join("missions/robots/paper_snake15.yaml"),
        )
        .unwrap()
        .replace("wheel_pairs:", "wheel_pears:");
        let err = Robot::from_yaml_str(&text, Path::new("r.yaml"))
            .unwrap_err()
            .to_string();
        assert!(err.contains("wheel_pears"), "{err}");
        assert!(err.starts_with("r.yaml:"), "{err}");
    }

    #[test]
    fn a_body_radius_of_half_a_link_is_refused() {
        let text = std::fs::read_to_string(
            Path::new(env!("CARGO_MANIFEST_DIR")).join("missions/robots/snake10_h3.yaml"),
        )
        .unwrap();
        assert!(second_robot().body_radius_m < 0.5 * second_robot().link_length_m);
        for radius in ["0.045", "0.05"] {
            let bad = text.replace("body_radius_m: 0.04", &format!("body_radius_m: {radius}"));
            let err = Robot::from_yaml_str(&bad, Path::new("r.yaml"))
                .unwrap_err()
                .to_string();
            assert!(err.contains("body_radius_m"), "{err}");
            assert!(err.contains("half the link length"), "{err}");
        }
        let ok = text.replace("body_radius_m: 0.04", "body_radius_m: 0.0449");
        assert!(Robot::from_yaml_str(&ok, Path::new("r.yaml")).is_ok());
    }

    #[test]
    fn degrees_and_radians_agree() {
        assert!(
            (Angle::Tagged(TaggedAngle {
                deg: Some(100.0),
                rad: None
            })
            .radians()
                - 1.745329)
                .abs()
                < 1e-6
        );
        let err = Robot::from_yaml_str(
            &std::fs::read_to_string(
                Path::new(env!("CARGO_MANIFEST_DIR")).join("missions/robots/paper_snake15.yaml"),
            )
            .unwrap()
            .replace("head_wheels: 2", "head_wheels: 13"),
            Path::new("r.yaml"),
        )
        .unwrap_err()
        .to_string();
        assert!(err.contains("head_wheels"), "{err}");
    }
}
