//! The door a mission passes, as the robot knows it: hinge, leaf, knob and which way it opens,
//! in the world, with the geometry the door library (`stdlib/door.rhai`) builds its phases from,
//! and the start posture in front of the knob for a given robot.
//!
//! The description comes from the `door:` section of a world file (`docs/world-file.md`): in
//! simulation the world the run uses, on hardware a world file holding the measured door
//! (`serpens run --backend dynamixel --world MEASURED.yaml`). It is pure data: nothing here
//! reads the simulator's state, so what a mission derives from it is what a real robot could
//! know before it starts.
//!
//! **Door frame** (as in `docs/world-file.md`): origin at the hinge on the ground, `along` from
//! the hinge toward the free edge of the closed leaf, `inside` the wall's inside normal, z up.
//! The door opens toward the outside (it is pulled): at opening θ the leaf points along
//! `along·cos θ − inside·sin θ`. When `inside = z × along` the frame is right-handed and the hinge
//! is on the left seen from the outside (the paper's door); otherwise the door is the mirror
//! image, and so is every manoeuvre built in its frame ([`Door::hand`]).

use serde::Serialize;
use thiserror::Error;

use crate::backend::sim::world::{DoorParams, Posture, World};
use crate::kinematics::{head_pose_for_base, Geometry};
use crate::math::{rot_zyx, DVec3};
use crate::robot::Robot;

/// Which side the hinge is on, seen from the outside (the robot's side) facing the door.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize)]
#[serde(rename_all = "snake_case")]
pub enum HingeSide {
    Left,
    Right,
}

/// The door as a mission sees it (world coordinates, metres, radians).
#[derive(Debug, Clone, PartialEq)]
pub struct Door {
    /// The hinge axis on the ground.
    pub hinge: DVec3,
    /// Unit vector from the hinge to the free edge of the closed leaf.
    pub along: DVec3,
    /// Unit inside normal of the wall.
    pub inside: DVec3,
    pub width_m: f64,
    pub height_m: f64,
    pub thickness_m: f64,
    pub max_opening_rad: f64,
    /// Knob: distance from the hinge along the leaf, height, standoff from the outside face.
    pub knob_distance_m: f64,
    pub knob_height_m: f64,
    pub knob_standoff_m: f64,
    /// The hook catches the knob within this distance (a property of hook and knob together).
    pub capture_distance_m: f64,
}

/// The door as scripts get it from `door()` (and the run's summary shows it).
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct DoorDescription {
    /// Hinge `[x, y]` (m, world).
    pub hinge_m: [f64; 2],
    /// Unit `along` and `inside` (world).
    pub along: [f64; 2],
    pub inside: [f64; 2],
    /// +1 when the door frame is right-handed (hinge on the left seen from outside), −1 when
    /// the door is the mirror image: multiply door-frame yaw angles (and yaw joints) by it.
    pub hand: f64,
    pub hinge_side: HingeSide,
    /// World yaw of the door frame's x axis (`along`).
    pub frame_yaw_rad: f64,
    pub width_m: f64,
    pub height_m: f64,
    pub thickness_m: f64,
    pub max_opening_rad: f64,
    /// Free edge of the closed leaf `[x, y]` (world).
    pub free_edge_m: [f64; 2],
    pub knob: KnobDescription,
    pub capture_distance_m: f64,
}

/// The knob of a [`DoorDescription`].
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct KnobDescription {
    pub distance_from_hinge_m: f64,
    pub height_m: f64,
    pub standoff_m: f64,
    /// Knob centre of the closed door in the door frame `[along, inside, up]` (m).
    pub door_m: [f64; 3],
    /// Knob centre of the closed door `[x, y, z]` (world).
    pub position_m: [f64; 3],
    /// Radius of the knob's arc about the hinge (m).
    pub radius_m: f64,
    /// Polar angle of the closed knob about the hinge, in the opening sense from `along` (rad):
    /// at opening θ the knob is at `radius·[cos(θ+β), −sin(θ+β)]` in the door frame.
    pub polar_rad: f64,
    /// World yaw the head faces the closed knob with (toward the inside).
    pub facing_yaw_rad: f64,
}

impl Door {
    /// The door of validated world-file parameters.
    pub fn from_params(p: &DoorParams) -> Door {
        Door {
            hinge: p.frame.hinge,
            along: p.frame.along,
            inside: p.frame.inside,
            width_m: p.width_m,
            height_m: p.height_m,
            thickness_m: p.thickness_m,
            max_opening_rad: p.max_opening_rad,
            knob_distance_m: p.knob_distance_m,
            knob_height_m: p.knob_height_m,
            knob_standoff_m: p.knob_standoff_m,
            capture_distance_m: p.capture_distance_m,
        }
    }

    /// The door of a world, if it has one.
    pub fn of_world(world: &World) -> Option<Door> {
        world.door.as_ref().map(Door::from_params)
    }

    /// +1 if `inside = z × along` (right-handed door frame), −1 for the mirror image.
    pub fn hand(&self) -> f64 {
        let z_cross_along = DVec3::new(-self.along.y, self.along.x, 0.0);
        if z_cross_along.dot(self.inside) >= 0.0 {
            1.0
        } else {
            -1.0
        }
    }

    /// The hinge side seen from the outside facing the door.
    pub fn hinge_side(&self) -> HingeSide {
        if self.hand() > 0.0 {
            HingeSide::Left
        } else {
            HingeSide::Right
        }
    }

    /// World point of door-frame coordinates `(along, inside, up)` (m).
    pub fn to_world(&self, along_m: f64, inside_m: f64, up_m: f64) -> DVec3 {
        self.hinge + along_m * self.along + inside_m * self.inside + DVec3::new(0.0, 0.0, up_m)
    }

    /// World yaw of a door-frame yaw (0 = `along`, π/2 = `inside`).
    pub fn yaw_to_world(&self, yaw_door_rad: f64) -> f64 {
        let d = yaw_door_rad.cos() * self.along + yaw_door_rad.sin() * self.inside;
        d.y.atan2(d.x)
    }

    /// How far the knob's centre stands off the leaf's mid-plane (m).
    pub fn knob_offset_m(&self) -> f64 {
        self.knob_standoff_m + 0.5 * self.thickness_m
    }

    /// Radius of the knob's arc about the hinge (m).
    pub fn knob_radius_m(&self) -> f64 {
        self.knob_distance_m.hypot(self.knob_offset_m())
    }

    /// Polar angle of the closed knob about the hinge, opening sense (rad).
    pub fn knob_polar_rad(&self) -> f64 {
        self.knob_offset_m().atan2(self.knob_distance_m)
    }

    /// The knob centre at opening `opening_rad`, door frame `[along, inside, up]` (m).
    pub fn knob_door(&self, opening_rad: f64) -> [f64; 3] {
        let a = opening_rad + self.knob_polar_rad();
        let r = self.knob_radius_m();
        [r * a.cos(), -r * a.sin(), self.knob_height_m]
    }

    /// The description scripts see.
    pub fn describe(&self) -> DoorDescription {
        let k = self.knob_door(0.0);
        let knob = self.to_world(k[0], k[1], k[2]);
        let edge = self.to_world(self.width_m, 0.0, 0.0);
        DoorDescription {
            hinge_m: [self.hinge.x, self.hinge.y],
            along: [self.along.x, self.along.y],
            inside: [self.inside.x, self.inside.y],
            hand: self.hand(),
            hinge_side: self.hinge_side(),
            frame_yaw_rad: self.along.y.atan2(self.along.x),
            width_m: self.width_m,
            height_m: self.height_m,
            thickness_m: self.thickness_m,
            max_opening_rad: self.max_opening_rad,
            free_edge_m: [edge.x, edge.y],
            knob: KnobDescription {
                distance_from_hinge_m: self.knob_distance_m,
                height_m: self.knob_height_m,
                standoff_m: self.knob_standoff_m,
                door_m: k,
                position_m: [knob.x, knob.y, knob.z],
                radius_m: self.knob_radius_m(),
                polar_rad: self.knob_polar_rad(),
                facing_yaw_rad: self.yaw_to_world(std::f64::consts::FRAC_PI_2),
            },
            capture_distance_m: self.capture_distance_m,
        }
    }

    /// One line for logs and the run's summary.
    pub fn summary_line(&self) -> String {
        format!(
            "door: hinge on the {} seen from outside, leaf {:.3} m wide, {:.3} m thick; knob \
             {:.3} m from the hinge ({:.3} m from the free edge) at {:.3} m, {:.3} m off the leaf",
            match self.hinge_side() {
                HingeSide::Left => "left",
                HingeSide::Right => "right",
            },
            self.width_m,
            self.thickness_m,
            self.knob_distance_m,
            self.width_m - self.knob_distance_m,
            self.knob_height_m,
            self.knob_standoff_m
        )
    }
}

/// Why the door library has no start posture for a robot.
#[derive(Debug, Clone, PartialEq, Error)]
pub enum DoorStartError {
    #[error(
        "robot `{robot}` is too short for the door start posture: the U needs yaw joints \
         {first}, {}, {} behind the head part (joints 1..{head_joints}), the robot has \
         joints 1..{joints}",
        first + 2,
        first + 4
    )]
    TooShort {
        robot: String,
        first: usize,
        head_joints: usize,
        joints: usize,
    },
    #[error(
        "robot `{robot}`: the door start posture needs joint {joint} at {angle_rad:.3} rad, \
         beyond its limit {limit_rad:.3} rad"
    )]
    JointLimit {
        robot: String,
        joint: usize,
        angle_rad: f64,
        limit_rad: f64,
    },
}

/// How much body the door manoeuvre needs behind the head part, and how much the robot has.
///
/// While the head holds the door open (phase 2), the head part stays at the knob and the rest
/// of the body must bring the tail round into the room: from the head part's last joint `B`,
/// which in the start posture stands [`GapReach::wall_distance_m`] in front of the wall with the
/// body behind it heading away from the wall, the body turns back toward the wall (yaw bends
/// of at most the joint limit each, one link pair apart) and reaches through the gap to
/// [`GapReach::depth_m`] beyond the wall plane. Holding the knob of an open door puts `B`
/// farther out still, so [`GapReach::needed_m`] is a lower bound: a robot with less body than
/// that behind its head part cannot pass, whatever the controller does.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct GapReach {
    /// Distance of the head part's last joint from the wall plane in the start posture (m).
    pub wall_distance_m: f64,
    /// How far beyond the wall plane the tail must reach (m).
    pub depth_m: f64,
    /// Yaw bends the turn back toward the wall needs (each at most the yaw joint limit).
    pub bends: usize,
    /// The least body length behind the head part that can do it (m).
    pub needed_m: f64,
    /// The body length behind the head part: from its last joint to the tail tip (m).
    pub available_m: f64,
}

/// How far beyond the wall plane the tail must reach while the head holds the door (m): the
/// door library's tail path ends 25 cm into the room (`stdlib/door.rhai`, `tail_path`) before
/// the hook lets go.
pub const TAIL_DEPTH_M: f64 = 0.25;

/// [`GapReach`] of `robot` in front of `door`, from the door start posture `psi`
/// ([`start_joints`], right-handed; the mirror image needs the same) with the hook
/// `hook_gap_m` short of the knob.
pub fn gap_reach(door: &Door, robot: &Robot, psi: &[f64], hook_gap_m: f64) -> GapReach {
    let g = Geometry::of(robot);
    let head = head_pose_for_base(&g, 0.0, 0.0, std::f64::consts::FRAC_PI_2, psi);
    let chain = crate::kinematics::Chain::new(&g, &head, psi);
    let b_joint = 2 * robot.n_h + 2;
    let points: Vec<DVec3> = (b_joint..=robot.joint_count())
        .map(|k| chain.joint_position(k))
        .chain([chain.tail_tip()])
        .collect();
    let available_m: f64 = points.windows(2).map(|w| w[0].distance(w[1])).sum();
    // The start puts the hook `hook_gap` short of the knob; B is behind the hook along the
    // head arm (door frame of `start_hook_door`: base at the origin, head arm along +y).
    let hook = start_hook_door(robot, psi);
    let k = door.knob_door(0.0);
    let wall_distance_m = (hook.y - points[0].y) - k[1] + hook_gap_m;
    let l = robot.link_length_m;
    let limit = robot.joint_limit_rad(b_joint + 1).min(std::f64::consts::PI);
    let bends = (std::f64::consts::PI / limit).ceil() as usize;
    // B to the first yaw joint (one link, away from the wall), the turn (link pairs between
    // the bends; after the last bend but one the heading is at most one limit short of facing
    // the wall), then straight to the depth.
    let turn_m = 2.0 * l * (bends - 1) as f64;
    let toward_m = turn_m * (-limit.cos()).max(0.0);
    let depth_m = TAIL_DEPTH_M;
    let needed_m = l + turn_m + (wall_distance_m + l + depth_m - toward_m).max(0.0);
    GapReach {
        wall_distance_m,
        depth_m,
        bends,
        needed_m,
        available_m,
    }
}

/// The start check's warning when `robot` has less body behind its head part than the door
/// manoeuvre needs ([`gap_reach`]): it can take the start posture and hook the knob, but not
/// bring its tail through the gap while the head holds the door. `None` when it has enough or
/// has no door start posture at all (refused by [`start_posture`]).
pub fn gap_warning(door: &Door, robot: &Robot, hook_gap_m: f64) -> Option<String> {
    let psi = start_joints(robot).ok()?;
    let g = gap_reach(door, robot, &psi, hook_gap_m);
    let b_joint = 2 * robot.n_h + 2;
    (g.available_m < g.needed_m).then(|| {
        format!(
            "robot `{}` is too short for the door's gap: it has {:.3} m of body behind its head \
             part (joint {b_joint} to the tail tip), the manoeuvre needs at least {:.3} m while \
             the head holds the knob (joint {b_joint} stands {:.3} m in front of the wall, the \
             body behind it turns back toward the wall with {} yaw bends of at most {:.0}° and \
             reaches {:.2} m into the room through the gap); it will lose the knob before the \
             tail is through",
            robot.name,
            g.available_m,
            g.needed_m,
            g.wall_distance_m,
            g.bends,
            robot.joint_limit_rad(b_joint + 1).to_degrees(),
            g.depth_m
        )
    })
}

/// The door start posture's head raise: each lifted head-part wheel's pitch joint bends by
/// this (rad), and the last head-part joint lifts the head back so that the head pitches
/// [`HEAD_PITCH_RAD`] (the paper robot: joints 2, 4, 6 at −0.3, −0.3, 0.75).
pub const HEAD_RAISE_RAD: f64 = -0.3;
/// Head pitch of the door start posture (rad): the head tilts up a little toward the knob.
pub const HEAD_PITCH_RAD: f64 = -0.15;
/// Each of the U's three yaw bends (rad).
pub const U_BEND_RAD: f64 = std::f64::consts::FRAC_PI_3;

/// The joint angles of the door start posture for `robot`, right-handed door (mirror: negate
/// the yaw joints). A U with head and tail facing the door (Sec. 6): the head part raised
/// ([`HEAD_RAISE_RAD`]), the head arm straight, three yaw bends of [`U_BEND_RAD`] at the first
/// three odd joints from joint `n` on, the tail arm straight beside the head arm on the side
/// the yaw bends turn to (the free-edge side).
pub fn start_joints(robot: &Robot) -> Result<Vec<f64>, DoorStartError> {
    let joints = robot.joint_count();
    let head_joints = 2 * robot.n_h + 2;
    let first = if robot.n % 2 == 1 {
        robot.n
    } else {
        robot.n + 1
    }
    .max(head_joints + 1);
    let first = if first % 2 == 0 { first + 1 } else { first };
    if first + 4 > joints {
        return Err(DoorStartError::TooShort {
            robot: robot.name.clone(),
            first,
            head_joints,
            joints,
        });
    }
    let mut psi = vec![0.0; joints];
    for i in 1..=robot.n_h {
        psi[2 * i - 1] = HEAD_RAISE_RAD;
    }
    psi[head_joints - 1] = -(robot.n_h as f64) * HEAD_RAISE_RAD - HEAD_PITCH_RAD;
    for k in [first, first + 2, first + 4] {
        psi[k - 1] = U_BEND_RAD;
    }
    for (k0, q) in psi.iter().enumerate() {
        let limit_rad = robot.joint_limit_rad(k0 + 1);
        if q.abs() > limit_rad {
            return Err(DoorStartError::JointLimit {
                robot: robot.name.clone(),
                joint: k0 + 1,
                angle_rad: *q,
                limit_rad,
            });
        }
    }
    Ok(psi)
}

/// The hook tip of `robot` in the door start posture `psi` (right-handed), with the base at
/// the origin of the door frame and the head arm along `inside` (door-frame coordinates).
pub fn start_hook_door(robot: &Robot, psi: &[f64]) -> DVec3 {
    let g = Geometry::of(robot);
    let head = head_pose_for_base(&g, 0.0, 0.0, std::f64::consts::FRAC_PI_2, psi);
    let r = rot_zyx(head[3], head[4], head[5]);
    DVec3::new(head[0], head[1], head[2]) + r * DVec3::from_array(robot.hook_offset_m)
}

/// The door start posture of `robot` in front of `door` (world): the head arm perpendicular to
/// the wall in front of the knob, the hook level with the head and `hook_gap_m` short of the
/// knob along the door's normal, the tail arm on the free-edge side; mirrored for a mirrored
/// door.
pub fn start_posture(
    door: &Door,
    robot: &Robot,
    hook_gap_m: f64,
) -> Result<Posture, DoorStartError> {
    let mut psi = start_joints(robot)?;
    let hook = start_hook_door(robot, &psi);
    let k = door.knob_door(0.0);
    let base_along = k[0] - hook.x;
    let base_inside = k[1] - hook_gap_m - hook.y;
    let base = door.to_world(base_along, base_inside, 0.0);
    let hand = door.hand();
    for (k0, q) in psi.iter_mut().enumerate() {
        // Odd joints (1-based) are yaw joints: the mirror image turns them the other way.
        if k0 % 2 == 0 {
            *q *= hand;
        }
    }
    Ok(Posture {
        base_x_m: base.x,
        base_y_m: base.y,
        base_yaw_rad: door.yaw_to_world(std::f64::consts::FRAC_PI_2),
        joints_rad: Some(psi),
    })
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::kinematics::Chain;
    use std::path::Path;

    fn paper_door() -> Door {
        let p = Path::new(env!("CARGO_MANIFEST_DIR")).join("missions/worlds/paper_door.yaml");
        Door::of_world(&World::load(&p).unwrap()).unwrap()
    }

    fn robot(name: &str) -> Robot {
        let p = Path::new(env!("CARGO_MANIFEST_DIR")).join(format!("missions/robots/{name}.yaml"));
        Robot::load(&p).unwrap()
    }

    fn mirrored(d: &Door) -> Door {
        Door {
            along: -d.along,
            hinge: d.hinge + (d.width_m + 0.03) * d.along,
            ..d.clone()
        }
    }

    #[test]
    fn the_paper_door_is_left_hinged_and_its_knob_is_on_the_outside() {
        let d = paper_door();
        assert_eq!(d.hinge_side(), HingeSide::Left);
        let desc = d.describe();
        // Knob 0.42 m from the hinge, 0.04 + 0.01 m outside the leaf's mid-plane (world x > 0).
        let [x, y, z] = desc.knob.position_m;
        assert!((x - 0.05).abs() < 1e-12 && (y - 0.42).abs() < 1e-12 && z == 0.25);
        assert!((desc.knob.radius_m - 0.42f64.hypot(0.05)).abs() < 1e-12);
        // The head faces the knob looking toward the inside (world −x).
        assert!((desc.knob.facing_yaw_rad.abs() - std::f64::consts::PI).abs() < 1e-12);
    }

    #[test]
    fn the_knob_turns_about_the_hinge_toward_the_outside() {
        let d = paper_door();
        for deg in [0.0f64, 20.0, 45.0, 90.0] {
            let k = d.knob_door(deg.to_radians());
            // Same radius at every opening; the inside coordinate decreases as it opens.
            assert!((k[0].hypot(k[1]) - d.knob_radius_m()).abs() < 1e-12);
            // Independent: the leaf point at the knob's distance, moved off the leaf by the
            // offset toward the outside of the open leaf.
            let t = deg.to_radians();
            let leaf = [t.cos(), -t.sin()];
            let out = [-t.sin(), -t.cos()];
            let e = [
                d.knob_distance_m * leaf[0] + d.knob_offset_m() * out[0],
                d.knob_distance_m * leaf[1] + d.knob_offset_m() * out[1],
            ];
            assert!(
                (k[0] - e[0]).abs() < 1e-12 && (k[1] - e[1]).abs() < 1e-12,
                "{deg}°"
            );
        }
    }

    #[test]
    fn a_mirrored_door_is_right_hinged_and_its_start_is_the_mirror_image() {
        let d = paper_door();
        let m = mirrored(&d);
        assert_eq!(m.hand(), -1.0);
        assert_eq!(m.hinge_side(), HingeSide::Right);
        let r = robot("paper_snake15");
        let a = start_posture(&d, &r, 0.06).unwrap();
        let b = start_posture(&m, &r, 0.06).unwrap();
        // Mirror plane: the world line y = yc between the two hinges' knobs.
        let yc = 0.5 * (d.knob_distance_m + (d.width_m + 0.03 - d.knob_distance_m));
        let g = Geometry::of(&r);
        let ha = head_pose_for_base(
            &g,
            a.base_x_m,
            a.base_y_m,
            a.base_yaw_rad,
            a.joints_rad.as_ref().unwrap(),
        );
        let hb = head_pose_for_base(
            &g,
            b.base_x_m,
            b.base_y_m,
            b.base_yaw_rad,
            b.joints_rad.as_ref().unwrap(),
        );
        let ca = Chain::new(&g, &ha, a.joints_rad.as_ref().unwrap());
        let cb = Chain::new(&g, &hb, b.joints_rad.as_ref().unwrap());
        for (pa, pb) in [
            (ca.hook_tip(), cb.hook_tip()),
            (ca.tail_tip(), cb.tail_tip()),
        ] {
            assert!((pa.x - pb.x).abs() < 1e-9, "{pa} {pb}");
            assert!((pa.y - yc - (yc - pb.y)).abs() < 1e-9, "{pa} {pb}");
            assert!((pa.z - pb.z).abs() < 1e-9);
        }
    }

    #[test]
    fn the_start_puts_the_hook_in_front_of_the_knob_at_the_gap() {
        let d = paper_door();
        let r = robot("paper_snake15");
        let s = start_posture(&d, &r, 0.06).unwrap();
        let psi = s.joints_rad.clone().unwrap();
        // The paper robot's joints: head raised (2, 4, 6), bends at 15, 17, 19.
        let mut paper = vec![0.0; 29];
        paper[1] = -0.3;
        paper[3] = -0.3;
        paper[5] = 0.75;
        for k in [15, 17, 19] {
            paper[k - 1] = 60f64.to_radians();
        }
        for (a, b) in psi.iter().zip(&paper) {
            assert!((a - b).abs() < 1e-12, "{psi:?}");
        }
        let g = Geometry::of(&r);
        let head = head_pose_for_base(&g, s.base_x_m, s.base_y_m, s.base_yaw_rad, &psi);
        let hook = Chain::new(&g, &head, &psi).hook_tip();
        let knob = d.describe().knob.position_m;
        // Hook 6 cm outside the knob (world +x), level with the head's lateral position.
        assert!((hook.y - knob[1]).abs() < 1e-9, "{hook}");
        assert!((hook.x - (knob[0] + 0.06)).abs() < 1e-9, "{hook}");
        // The head faces the door: the head's yaw is the facing yaw.
        assert!(
            (head[5].abs() - std::f64::consts::PI).abs() < 1e-9,
            "{head:?}"
        );
    }

    #[test]
    fn the_gap_reach_counts_the_body_behind_the_head_part_and_the_way_round() {
        let d = paper_door();
        let full = robot("paper_snake15");
        let mut short = full.clone();
        short.n = 8;
        for r in [&full, &short] {
            let psi = start_joints(r).unwrap();
            let g = gap_reach(&d, r, &psi, 0.06);
            // Behind joint 2 n_h + 2 = 6: the links 6..2n, each l long, straight or bent.
            let links = (2 * r.n - (2 * r.n_h + 2)) as f64;
            assert!(
                (g.available_m - links * r.link_length_m).abs() < 1e-9,
                "{g:?}"
            );
            // Independently: joint 6 of the start posture placed in the world stands that far
            // outside the wall plane (world x > 0 is outside the paper door).
            let s = start_posture(&d, r, 0.06).unwrap();
            let q = s.joints_rad.clone().unwrap();
            let geo = Geometry::of(r);
            let head = head_pose_for_base(&geo, s.base_x_m, s.base_y_m, s.base_yaw_rad, &q);
            let b = Chain::new(&geo, &head, &q).joint_position(6);
            assert!((b.x - g.wall_distance_m).abs() < 1e-9, "{b} {g:?}");
            // Yaw joints up to 100°: two bends turn the body round.
            assert_eq!(g.bends, 2);
        }
        let (gf, gs) = (
            gap_reach(&d, &full, &start_joints(&full).unwrap(), 0.06),
            gap_reach(&d, &short, &start_joints(&short).unwrap(), 0.06),
        );
        assert!(gap_warning(&d, &full, 0.06).is_none(), "{gf:?}");
        let w = gap_warning(&d, &short, 0.06).expect("cut to 8 wheel pairs: too short");
        assert!(w.contains("0.985 m of body behind its head part"), "{w}");
        assert!(gs.needed_m > gs.available_m && gf.needed_m == gs.needed_m);
    }

    #[test]
    fn a_robot_too_short_for_the_u_is_refused_with_its_joints() {
        let mut r = robot("snake10_h3");
        r.n = 5;
        let e = start_joints(&r).unwrap_err();
        assert!(e.to_string().contains("too short"), "{e}");
        let r = robot("snake10_h3");
        assert!(start_joints(&r).is_ok());
    }
}
