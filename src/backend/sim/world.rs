//! The world around the robot: walls and a self-closing door (Fig. 1, Sec. 6), read from a
//! world file (`missions/worlds/*.yaml`, format in `docs/world-file.md`).
//!
//! World axes of the shipped `paper_door.yaml`: z up, ground z = 0; the wall runs along the
//! world y axis at x = 0; *inside* is x < 0, the robot starts *outside* at x > 0; the hinge is at
//! the origin and the doorway spans y ∈ [0, 0.47]. Missions express door-related targets in the
//! [`DoorFrame`]: origin at the hinge, `along` from the hinge toward the free edge of the closed
//! leaf, `inside` the inside normal of the wall, z up.

use std::path::{Path, PathBuf};

use serde::Deserialize;

use super::capsule::Capsule;
use super::SimError;
use crate::math::DVec3;
use crate::number::{check, Range};
use crate::robot::Angle;
pub use crate::robot::Posture;

/// A wall segment in the file.
#[derive(Debug, Clone, Deserialize, schemars::JsonSchema)]
#[serde(deny_unknown_fields)]
pub struct WallSpec {
    /// Wall name.
    pub name: String,
    /// Start of the wall's centre line `[x, y]` (m).
    pub from_m: [f64; 2],
    /// End of the wall's centre line `[x, y]` (m).
    pub to_m: [f64; 2],
    /// Wall thickness (m).
    pub thickness_m: f64,
}

/// The knob on the outside face of the leaf.
#[derive(Debug, Clone, Deserialize, schemars::JsonSchema)]
#[serde(deny_unknown_fields)]
pub struct KnobSpec {
    /// Distance of the knob from the hinge axis, along the leaf (m).
    pub distance_from_hinge_m: f64,
    /// Height of the knob above the ground (m) (Sec. 6: 0.25).
    pub height_m: f64,
    /// How far the knob stands off the leaf's outside face (m).
    pub standoff_m: f64,
}

/// The closing spring and damper at the hinge.
#[derive(Debug, Clone, Deserialize, schemars::JsonSchema)]
#[serde(deny_unknown_fields)]
pub struct SpringSpec {
    /// Force at the knob that holds the door closed, i.e. the force needed to start opening
    /// it (N) (Sec. 6: about 2.0).
    pub closing_force_n: f64,
    /// Extra closing torque per radian of opening (N·m/rad).
    pub stiffness_n_m_per_rad: f64,
    /// Viscous damping of the hinge (N·m·s/rad).
    pub damping_n_m_s_per_rad: f64,
    /// Moment of inertia of the leaf about the hinge (kg·m²).
    pub inertia_kg_m2: f64,
}

/// How the hook holds the knob.
#[derive(Debug, Clone, Deserialize, schemars::JsonSchema)]
#[serde(deny_unknown_fields)]
pub struct HookSpec {
    /// The hook engages when its tip comes this close to the knob, and loses the knob when it
    /// strays this far from the knob's arc (m).
    pub capture_distance_m: f64,
    /// Fastest door rotation the hook can drive without the knob slipping off (rad/s).
    pub max_angular_speed_rad_s: f64,
}

/// The door in the file.
#[derive(Debug, Clone, Deserialize, schemars::JsonSchema)]
#[serde(deny_unknown_fields)]
pub struct DoorSpec {
    /// The hinge axis position `[x, y]` (m); the axis is vertical.
    pub hinge_m: [f64; 2],
    /// Direction from the hinge to the free edge of the closed leaf (normalised on load).
    pub closed_direction: [f64; 2],
    /// The wall's inside normal (normalised on load; must be perpendicular to `closed_direction`).
    pub inside_normal: [f64; 2],
    /// Leaf width (m) (Sec. 6: 0.47).
    pub width_m: f64,
    /// Leaf height (m) (Sec. 6: 0.62).
    pub height_m: f64,
    /// Leaf thickness (m).
    pub thickness_m: f64,
    /// Largest opening angle (the door stop).
    pub max_opening: Angle,
    /// Opening angle at the start; default closed.
    #[serde(default)]
    pub initial_opening: Option<Angle>,
    /// The knob.
    pub knob: KnobSpec,
    /// The closing spring and damper.
    pub spring: SpringSpec,
    /// How the hook holds the knob.
    pub hook: HookSpec,
}

/// The robot's initial posture in the file (missions may override it).
#[derive(Debug, Clone, Deserialize, schemars::JsonSchema)]
#[serde(deny_unknown_fields)]
pub struct PostureSpec {
    /// Centre of wheel `n_h+1` on the ground `[x, y]` (m).
    pub base_xy_m: [f64; 2],
    /// Yaw of the first base link (frame `2n_h+3`).
    pub base_yaw: Angle,
    /// All `2n−1` joint angles; default straight.
    #[serde(default)]
    pub joints: Option<Vec<Angle>>,
}

/// How far the robot, placed by hand, stands from where the mission assumes it (the truth only).
#[derive(Debug, Clone, Deserialize, schemars::JsonSchema)]
#[serde(deny_unknown_fields)]
pub struct PlacementErrorSpec {
    /// Shift of the base `[dx, dy]` in the world (m).
    #[serde(default)]
    pub xy_m: Option<[f64; 2]>,
    /// Turn of the whole robot about its base (wheel `n_h+1`).
    #[serde(default)]
    pub yaw: Option<Angle>,
}

/// The file as written.
#[derive(Debug, Clone, Deserialize, schemars::JsonSchema)]
#[serde(deny_unknown_fields)]
pub struct WorldFile {
    /// World name.
    pub name: String,
    /// Wall segments.
    #[serde(default)]
    pub walls: Vec<WallSpec>,
    /// The self-closing door.
    #[serde(default)]
    pub door: Option<DoorSpec>,
    /// The robot's start posture (a mission's `start` replaces it).
    #[serde(default)]
    pub robot_start: Option<PostureSpec>,
    /// How far the robot stands from where the mission assumes (the truth only).
    #[serde(default)]
    pub placement_error: Option<PlacementErrorSpec>,
}

/// The error of the robot's placement: the simulator puts the robot's truth here relative to
/// the posture it is given; the estimate never sees it.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct PlacementError {
    /// Shift of the base in the world (m).
    pub dx_m: f64,
    pub dy_m: f64,
    /// Turn about the base (rad).
    pub yaw_rad: f64,
}

impl PlacementError {
    /// `posture` as the robot truly stands: turned about its base by `yaw_rad`, then shifted.
    pub fn apply(&self, posture: &Posture) -> Posture {
        Posture {
            base_x_m: posture.base_x_m + self.dx_m,
            base_y_m: posture.base_y_m + self.dy_m,
            base_yaw_rad: posture.base_yaw_rad + self.yaw_rad,
            joints_rad: posture.joints_rad.clone(),
        }
    }
}

/// A wall: a vertical slab, in top view a capsule around its centre line.
#[derive(Debug, Clone, PartialEq)]
pub struct Wall {
    pub name: String,
    pub capsule: Capsule,
}

/// The door frame missions express targets in: origin at the hinge (on the ground), `along`
/// toward the free edge of the closed leaf, `inside` the inside normal, z up.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct DoorFrame {
    pub hinge: DVec3,
    pub along: DVec3,
    pub inside: DVec3,
}

impl DoorFrame {
    /// World point of door-frame coordinates `(along, inside, up)` (m).
    pub fn to_world(&self, along_m: f64, inside_m: f64, up_m: f64) -> DVec3 {
        self.hinge + along_m * self.along + inside_m * self.inside + DVec3::new(0.0, 0.0, up_m)
    }

    /// Door-frame coordinates `(along, inside, up)` of a world point.
    pub fn from_world(&self, p: DVec3) -> (f64, f64, f64) {
        let d = p - self.hinge;
        (d.dot(self.along), d.dot(self.inside), d.z)
    }

    /// World yaw of a direction given by its door-frame yaw (0 = `along`, π/2 = `inside`).
    pub fn yaw_to_world(&self, yaw_door_rad: f64) -> f64 {
        let d = yaw_door_rad.cos() * self.along + yaw_door_rad.sin() * self.inside;
        d.y.atan2(d.x)
    }
}

/// Validated door parameters.
#[derive(Debug, Clone, PartialEq)]
pub struct DoorParams {
    pub frame: DoorFrame,
    pub width_m: f64,
    pub height_m: f64,
    pub thickness_m: f64,
    pub max_opening_rad: f64,
    pub initial_opening_rad: f64,
    pub knob_distance_m: f64,
    pub knob_height_m: f64,
    pub knob_standoff_m: f64,
    pub closing_force_n: f64,
    pub stiffness_n_m_per_rad: f64,
    pub damping_n_m_s_per_rad: f64,
    pub inertia_kg_m2: f64,
    pub capture_distance_m: f64,
    pub max_angular_speed_rad_s: f64,
}

/// A validated world.
#[derive(Debug, Clone, PartialEq, Default)]
pub struct World {
    pub name: String,
    pub walls: Vec<Wall>,
    pub door: Option<DoorParams>,
    pub start: Option<Posture>,
    /// Applied by the simulator to the truth of the start posture (default none).
    pub placement_error: PlacementError,
}

impl World {
    /// An empty floor.
    pub fn empty() -> World {
        World {
            name: "empty".into(),
            ..World::default()
        }
    }

    /// Reads and validates a world file.
    pub fn load(path: &Path) -> Result<World, SimError> {
        let text = std::fs::read_to_string(path).map_err(|e| SimError::WorldIo {
            path: path.to_path_buf(),
            message: e.to_string(),
        })?;
        Self::from_yaml_str(&text, path)
    }

    /// Parses and validates a world file; `path` is for messages only.
    pub fn from_yaml_str(text: &str, path: &Path) -> Result<World, SimError> {
        let file: WorldFile = serde_yaml::from_str(text).map_err(|e| {
            let (line, column, message) = crate::robot::yaml_error_parts(&e);
            SimError::WorldParse {
                origin: crate::origin::Origin::new(path, line, column),
                message,
            }
        })?;
        Self::from_file(file, path)
    }

    /// Validates a parsed file.
    pub fn from_file(f: WorldFile, path: &Path) -> Result<World, SimError> {
        let invalid = |field: &str, message: String| SimError::WorldInvalid {
            path: PathBuf::from(path),
            field: field.to_string(),
            message,
        };
        let number =
            |field: &str, v: f64, range: Range| check(v, range).map_err(|m| invalid(field, m));
        let positive = |field: &str, v: f64| number(field, v, Range::Positive);
        let non_negative = |field: &str, v: f64| number(field, v, Range::NonNegative);
        let finite2 = |field: &str, v: [f64; 2]| {
            for (i, x) in v.iter().enumerate() {
                number(&format!("{field}[{i}]"), *x, Range::Finite)?;
            }
            Ok(DVec3::new(v[0], v[1], 0.0))
        };
        let mut walls = Vec::new();
        for (i, w) in f.walls.iter().enumerate() {
            let field = format!("walls[{i}]");
            let a = finite2(&format!("{field}.from_m"), w.from_m)?;
            let b = finite2(&format!("{field}.to_m"), w.to_m)?;
            let t = positive(&format!("{field}.thickness_m"), w.thickness_m)?;
            walls.push(Wall {
                name: w.name.clone(),
                capsule: Capsule {
                    a,
                    b,
                    radius_m: 0.5 * t,
                },
            });
        }
        let door = match f.door {
            None => None,
            Some(d) => {
                let hinge = finite2("door.hinge_m", d.hinge_m)?;
                let unit = |field: &str, v: [f64; 2]| {
                    let v = finite2(field, v)?;
                    if v.length() < 1e-9 {
                        return Err(invalid(field, "must not be zero".into()));
                    }
                    Ok(v.normalize())
                };
                let along = unit("door.closed_direction", d.closed_direction)?;
                let inside = unit("door.inside_normal", d.inside_normal)?;
                if along.dot(inside).abs() > 1e-6 {
                    return Err(invalid(
                        "door.inside_normal",
                        "must be perpendicular to closed_direction".into(),
                    ));
                }
                let width_m = positive("door.width_m", d.width_m)?;
                let max_opening_rad = number(
                    "door.max_opening",
                    d.max_opening.radians(),
                    Range::OpenClosed(0.0, std::f64::consts::PI),
                )?;
                // The opening lies between closed and the door stop.
                let initial = number(
                    "door.initial_opening",
                    d.initial_opening.map(Angle::radians).unwrap_or(0.0),
                    Range::Closed(0.0, max_opening_rad),
                )?;
                // The knob is on the leaf.
                let knob_distance_m = number(
                    "door.knob.distance_from_hinge_m",
                    d.knob.distance_from_hinge_m,
                    Range::OpenClosed(0.0, width_m),
                )?;
                let height_m = positive("door.height_m", d.height_m)?;
                let knob_height_m = number(
                    "door.knob.height_m",
                    d.knob.height_m,
                    Range::OpenClosed(0.0, height_m),
                )?;
                Some(DoorParams {
                    frame: DoorFrame {
                        hinge,
                        along,
                        inside,
                    },
                    width_m,
                    height_m,
                    thickness_m: positive("door.thickness_m", d.thickness_m)?,
                    max_opening_rad,
                    initial_opening_rad: initial,
                    knob_distance_m,
                    knob_height_m,
                    knob_standoff_m: non_negative("door.knob.standoff_m", d.knob.standoff_m)?,
                    closing_force_n: non_negative(
                        "door.spring.closing_force_n",
                        d.spring.closing_force_n,
                    )?,
                    stiffness_n_m_per_rad: non_negative(
                        "door.spring.stiffness_n_m_per_rad",
                        d.spring.stiffness_n_m_per_rad,
                    )?,
                    damping_n_m_s_per_rad: positive(
                        "door.spring.damping_n_m_s_per_rad",
                        d.spring.damping_n_m_s_per_rad,
                    )?,
                    inertia_kg_m2: positive("door.spring.inertia_kg_m2", d.spring.inertia_kg_m2)?,
                    capture_distance_m: positive(
                        "door.hook.capture_distance_m",
                        d.hook.capture_distance_m,
                    )?,
                    max_angular_speed_rad_s: positive(
                        "door.hook.max_angular_speed_rad_s",
                        d.hook.max_angular_speed_rad_s,
                    )?,
                })
            }
        };
        let start = match f.robot_start {
            None => None,
            Some(s) => {
                let xy = finite2("robot_start.base_xy_m", s.base_xy_m)?;
                let yaw = number("robot_start.base_yaw", s.base_yaw.radians(), Range::Finite)?;
                let joints_rad = match s.joints {
                    None => None,
                    Some(j) => {
                        let mut out = Vec::with_capacity(j.len());
                        for (i, a) in j.into_iter().enumerate() {
                            // A joint turns less than half a turn either way; the robot's
                            // own limits are checked against the mission's robot.
                            out.push(number(
                                &format!("robot_start.joints[{i}]"),
                                a.radians(),
                                Range::AbsAtMost(std::f64::consts::PI),
                            )?);
                        }
                        Some(out)
                    }
                };
                Some(Posture {
                    base_x_m: xy.x,
                    base_y_m: xy.y,
                    base_yaw_rad: yaw,
                    joints_rad,
                })
            }
        };
        let placement_error = match f.placement_error {
            None => PlacementError::default(),
            Some(p) => {
                let xy = finite2("placement_error.xy_m", p.xy_m.unwrap_or([0.0, 0.0]))?;
                PlacementError {
                    dx_m: xy.x,
                    dy_m: xy.y,
                    yaw_rad: number(
                        "placement_error.yaw",
                        p.yaw.map(Angle::radians).unwrap_or(0.0),
                        Range::AbsAtMost(std::f64::consts::PI),
                    )?,
                }
            }
        };
        Ok(World {
            name: f.name,
            walls,
            door,
            start,
            placement_error,
        })
    }

    /// The door frame, if the world has a door.
    pub fn door_frame(&self) -> Option<DoorFrame> {
        self.door.as_ref().map(|d| d.frame)
    }
}

#[cfg(test)]
pub(crate) mod tests {
    use super::*;

    pub(crate) fn paper_door_path() -> PathBuf {
        Path::new(env!("CARGO_MANIFEST_DIR")).join("missions/worlds/paper_door.yaml")
    }

    #[test]
    fn paper_door_loads_with_section_6_sizes() {
        let w = World::load(&paper_door_path()).unwrap();
        let d = w.door.as_ref().unwrap();
        assert_eq!((d.width_m, d.height_m, d.knob_height_m), (0.47, 0.62, 0.25));
        assert!((d.closing_force_n - 2.0).abs() < 1e-12);
        assert!(w.walls.len() >= 2);
        let f = w.door_frame().unwrap();
        let p = f.to_world(0.2, -0.5, 0.1);
        let (a, i, u) = f.from_world(p);
        assert!((a - 0.2).abs() < 1e-12 && (i + 0.5).abs() < 1e-12 && (u - 0.1).abs() < 1e-12);
        // Inside is x < 0 in the shipped world.
        assert!(f.inside.x < -0.99);
    }

    #[test]
    fn unknown_field_is_an_error_with_line_and_column() {
        let text = "name: x\nwalls: []\nwindow: 3\n";
        let e = World::from_yaml_str(text, Path::new("w.yaml")).unwrap_err();
        let msg = e.to_string();
        assert!(msg.starts_with("w.yaml:3:"), "{msg}");
        assert!(msg.contains("window"), "{msg}");
    }

    #[test]
    fn invalid_values_name_the_field() {
        let text = std::fs::read_to_string(paper_door_path())
            .unwrap()
            .replace("width_m: 0.47", "width_m: -1");
        let e = World::from_yaml_str(&text, Path::new("w.yaml")).unwrap_err();
        assert!(e.to_string().contains("door.width_m"), "{e}");
    }

    fn with_placement(error: &str) -> Result<World, SimError> {
        let text = std::fs::read_to_string(paper_door_path()).unwrap();
        let written = "placement_error: { xy_m: [0.0, 0.0], yaw: 0.0 }";
        assert!(
            text.contains(written),
            "paper_door.yaml writes a zero placement error"
        );
        let text = text.replace(written, &format!("placement_error: {error}"));
        World::from_yaml_str(&text, Path::new("w.yaml"))
    }

    #[test]
    fn placement_error_is_read_and_checked_like_every_number() {
        let w = with_placement("{ xy_m: [0.02, -0.03], yaw: { deg: 3 } }").unwrap();
        let p = w.placement_error;
        assert_eq!((p.dx_m, p.dy_m), (0.02, -0.03));
        assert!((p.yaw_rad - 3f64.to_radians()).abs() < 1e-15);
        // Either part may be left out; no field means no error.
        assert_eq!(
            with_placement("{ yaw: 0.01 }")
                .unwrap()
                .placement_error
                .dx_m,
            0.0
        );
        let none = World::load(&paper_door_path()).unwrap().placement_error;
        assert_eq!(none, PlacementError::default());
        for (bad, field) in [
            ("{ xy_m: [.nan, 0.0] }", "placement_error.xy_m[0]"),
            ("{ xy_m: [0.0, .inf] }", "placement_error.xy_m[1]"),
            ("{ yaw: 4.0 }", "placement_error.yaw"),
        ] {
            let e = with_placement(bad).unwrap_err().to_string();
            assert!(e.contains(field), "{bad}: {e}");
        }
        // Unknown fields are refused at their line and column.
        let e = with_placement("{ z_m: 0.1 }").unwrap_err().to_string();
        assert!(e.starts_with("w.yaml:") && e.contains("z_m"), "{e}");
    }

    #[test]
    fn placement_error_turns_about_the_base_then_shifts() {
        let p = PlacementError {
            dx_m: 0.01,
            dy_m: -0.02,
            yaw_rad: 0.05,
        };
        let at = Posture {
            base_x_m: 0.3,
            base_y_m: -0.6,
            base_yaw_rad: 1.5,
            joints_rad: Some(vec![0.1; 3]),
        };
        let moved = p.apply(&at);
        assert!((moved.base_x_m - 0.31).abs() < 1e-15 && (moved.base_y_m + 0.62).abs() < 1e-15);
        assert!((moved.base_yaw_rad - 1.55).abs() < 1e-15);
        assert_eq!(moved.joints_rad, at.joints_rad);
    }

    #[test]
    fn a_mirrored_door_loads_with_a_left_handed_frame() {
        let p = Path::new(env!("CARGO_MANIFEST_DIR")).join("missions/worlds/mirrored_door.yaml");
        let f = World::load(&p).unwrap().door_frame().unwrap();
        // along × inside points down: the mirror image of the paper door's frame.
        assert!(f.along.cross(f.inside).z < -0.99);
    }
}
