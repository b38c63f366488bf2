//! The hook on the head and the knob on the leaf: a **latching rope**.
//!
//! The hook engages when its tip comes within the world file's `capture_distance_m` of the
//! knob, as in the kinematic simulator. Engaging forms a rope joint (rapier's `RopeJoint`)
//! between the hook tip (on the head link's body) and the knob (on the leaf), as long as the
//! distance at capture: it pulls, it cannot push — the hook of the kinematic simulator, now
//! with a force. It lets go (the latch breaks) when
//! - its pull exceeds the robot file's `physics.hook_pull_off_n` (*pulled off*);
//! - the tip strays more than the capture distance from the knob's height, e.g. the head
//!   lowers (*off arc*);
//! - the tip falls behind the knob, toward closing, by more than the capture distance
//!   (*separated*);
//! - it drives the door open faster than `max_angular_speed_rad_s` (*too fast*).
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
    rope: Option<ImpulseJointHandle>,
    pull_n: f64,
    /// A hook that lost the knob catches again only after its tip has been farther than the
    /// capture distance from it (a hook pulled off is still within reach).
    armed: bool,
}

impl Default for Hook {
    fn default() -> Self {
        Hook {
            rope: None,
            pull_n: 0.0,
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

impl Hook {
    pub fn engaged(&self) -> bool {
        self.rope.is_some()
    }

    /// The rope's pull in the last step (N), 0 while free.
    pub fn pull_n(&self) -> f64 {
        self.pull_n
    }

    /// After a step: measure the pull, break the latch or form it. `head` is the head link's
    /// body, `hook_offset_m` the hook tip in its frame, `pull_off_n` the robot's pull-off force.
    pub fn update(
        &mut self,
        physics: &mut PhysicsWorld,
        door: &DoorBodies,
        head: RigidBodyHandle,
        hook_offset_m: DVec3,
        pull_off_n: f64,
        step_s: f64,
    ) -> HookStep {
        let mut out = HookStep::default();
        let tip = physics.bodies[head]
            .position()
            .transform_point(hook_offset_m);
        let knob = door.knob_m(physics);
        let p = &door.params;
        let capture = p.capture_distance_m;
        if let Some(rope) = self.rope {
            let impulse = physics.impulse_joints.get(rope).map_or(0.0, |j| {
                DVec3::new(j.impulses[0], j.impulses[1], j.impulses[2]).length()
            });
            self.pull_n = impulse / step_s;
            let theta = door.angle_rad(physics);
            let opening = door.geometry.knob(theta + 1e-6) - door.geometry.knob(theta);
            let opening = DVec3::new(opening.x, opening.y, 0.0).normalize_or_zero();
            let lost = if self.pull_n > pull_off_n {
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
                physics.remove_impulse_joint(rope);
                self.rope = None;
                self.pull_n = 0.0;
                self.armed = false;
                out.lost = lost;
            }
        } else if !self.armed {
            self.armed = tip.distance(knob) > capture;
        } else if tip.distance(knob) < capture {
            let local_tip = hook_offset_m;
            let rope = RopeJointBuilder::new(tip.distance(knob).max(MIN_ROPE_M))
                .local_anchor1(local_tip)
                .local_anchor2(door.knob_local_m)
                .contacts_enabled(false);
            self.rope = Some(physics.insert_impulse_joint(head, door.leaf, rope));
            out.engaged_now = true;
        }
        out
    }
}
