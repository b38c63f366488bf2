//! The hook on the head and the knob on the leaf: a **latching rope**.
//!
//! The hook engages when its tip comes within the world file's `capture_distance_m` of the
//! knob, as in the kinematic simulator. Engaging ties a **rope** between the hook tip (on the
//! head link) and the knob (on the leaf), as long as the distance at capture: a spring-damper
//! that pulls, `F = k s + c ṡ` for a stretch `s > 0` beyond that length (never below 0: it
//! cannot push), applied by this module to both bodies as equal and opposite forces at the two
//! points every step (`PhysicsParams::rope_stiffness_n_per_m`, `rope_damping_n_s_per_m`) — the
//! hook of the kinematic simulator, now with a force. It lets go (the latch breaks) when
//! - the horizontal part of its pull exceeds the robot file's `physics.hook_pull_off_n`
//!   (*pulled off*): a hook hanging on a knob carries the head's weight on the knob; what pulls
//!   it off is a pull across the knob, the one the door's spring makes;
//! - the tip strays more than the capture distance from the knob's height, e.g. the head
//!   lowers (*off arc*);
//! - the tip falls behind the knob, toward closing, by more than the capture distance
//!   (*separated*);
//! - it drives the door open faster than `max_angular_speed_rad_s` (*too fast*).
//!
//! Why a force and not rapier's `RopeJoint`: the head link belongs to a multibody, and rapier
//! (0.36) solves an impulse joint attached to a multibody link through its generic joint
//! constraint, which ignores the rope's coupled axes — the distance limit becomes a one-sided
//! limit on one coordinate of the head's frame, and the head fell as if free. The force is
//! also what the truth reports, exactly, with no impulse to read back.
//!
//! A hook that lost the knob catches it again only after its tip has left the capture
//! distance (pulled off, it is still within reach).
//!
//! Why a latch and not the contact of a hook shape with a knob shape: the paper gives neither
//! shape, a hook modelled as a few millimetres of geometry would need a far smaller step to
//! hold, and what the mission depends on — where the hook catches, how hard it can pull, when
//! it comes off — are the three numbers the latch takes.

use rapier3d_f64::prelude::*;

use super::scene::DoorBodies;
use crate::backend::sim::KnobLoss;
use crate::math::DVec3;

/// The shortest rope (m): a hook captured right on the knob still has a length to hold.
const MIN_ROPE_M: f64 = 1e-3;

/// The hook's state.
#[derive(Debug, Clone)]
pub struct Hook {
    /// The rope's length (m) while latched.
    rope_m: Option<f64>,
    pull_n: f64,
    /// The horizontal part of the pull (N).
    pull_across_n: f64,
    /// A hook that lost the knob catches again only after its tip has been farther than the
    /// capture distance from it (a hook pulled off is still within reach).
    armed: bool,
}

impl Default for Hook {
    fn default() -> Self {
        Hook {
            rope_m: None,
            pull_n: 0.0,
            pull_across_n: 0.0,
            armed: true,
        }
    }
}

/// What the hook did in one step.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub struct HookStep {
    pub engaged_now: bool,
    pub lost: Option<KnobLoss>,
}

/// The rope's spring-damper (N/m, N·s/m).
#[derive(Debug, Clone, Copy)]
pub struct RopeLaw {
    pub stiffness_n_per_m: f64,
    pub damping_n_s_per_m: f64,
}

impl Hook {
    pub fn engaged(&self) -> bool {
        self.rope_m.is_some()
    }

    /// The rope's pull in the last step (N), 0 while free.
    pub fn pull_n(&self) -> f64 {
        self.pull_n
    }

    /// Before a step: the rope's pull for this step from the present state, applied to the head
    /// link and the leaf (the head link's user forces are reset here: nothing else sets them).
    pub fn apply(
        &mut self,
        physics: &mut PhysicsWorld,
        door: &DoorBodies,
        head: RigidBodyHandle,
        hook_offset_m: DVec3,
        law: RopeLaw,
    ) {
        physics.bodies[head].reset_forces(false);
        physics.bodies[head].reset_torques(false);
        self.pull_n = 0.0;
        self.pull_across_n = 0.0;
        let Some(length_m) = self.rope_m else {
            return;
        };
        let head_body = &physics.bodies[head];
        let tip = head_body.position().transform_point(hook_offset_m);
        let tip_v = head_body.velocity_at_point(tip);
        let knob = door.knob_m(physics);
        let knob_v = physics.bodies[door.leaf].velocity_at_point(knob);
        let d = knob - tip;
        let distance = d.length();
        if distance <= length_m || distance < 1e-12 {
            return;
        }
        let u = d / distance;
        let stretch_rate = (knob_v - tip_v).dot(u);
        let pull = (law.stiffness_n_per_m * (distance - length_m)
            + law.damping_n_s_per_m * stretch_rate)
            .max(0.0);
        self.pull_n = pull;
        self.pull_across_n = pull * u.x.hypot(u.y);
        physics.bodies[head].add_force_at_point(pull * u, tip, true);
        physics.bodies[door.leaf].add_force_at_point(-pull * u, knob, true);
    }

    /// After a step: break the latch or form it. `head` is the head link's body,
    /// `hook_offset_m` the hook tip in its frame, `pull_off_n` the robot's pull-off force.
    pub fn update(
        &mut self,
        physics: &PhysicsWorld,
        door: &DoorBodies,
        head: RigidBodyHandle,
        hook_offset_m: DVec3,
        pull_off_n: f64,
    ) -> HookStep {
        let mut out = HookStep::default();
        let tip = physics.bodies[head]
            .position()
            .transform_point(hook_offset_m);
        let knob = door.knob_m(physics);
        let p = &door.params;
        let capture = p.capture_distance_m;
        if self.rope_m.is_some() {
            let theta = door.angle_rad(physics);
            let opening = door.geometry.knob(theta + 1e-6) - door.geometry.knob(theta);
            let opening = DVec3::new(opening.x, opening.y, 0.0).normalize_or_zero();
            let lost = if self.pull_across_n > pull_off_n {
                Some(KnobLoss::PulledOff)
            } else if (tip.z - knob.z).abs() > capture {
                Some(KnobLoss::OffArc)
            } else if (tip - knob).dot(opening) < -capture {
                Some(KnobLoss::Separated)
            } else if door.rate_rad_s(physics) > p.max_angular_speed_rad_s {
                Some(KnobLoss::TooFast)
            } else {
                None
            };
            if lost.is_some() {
                self.rope_m = None;
                self.armed = false;
                out.lost = lost;
            }
        } else if !self.armed {
            self.armed = tip.distance(knob) > capture;
        } else if tip.distance(knob) < capture {
            self.rope_m = Some(tip.distance(knob).max(MIN_ROPE_M));
            out.engaged_now = true;
        }
        out
    }
}
