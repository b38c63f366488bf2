//! The world around the robot as rigid bodies: the floor, the walls and the door.
//!
//! - **Floor**: a fixed slab with its top at z = 0; only the wheels touch it (the shell's
//!   radius exceeds the wheel radius, as in the kinematic simulator: the wheels stand out below
//!   the shell).
//! - **Walls**: each wall of the world file a fixed vertical slab 1 m high with round ends, in
//!   top view the same capsule the kinematic simulator uses; the ends next to the doorway are
//!   the jambs. They touch the link shells.
//! - **Door**: the leaf a dynamic slab on a revolute hinge (an impulse joint to the floor) with
//!   the opening stop and the closed stop as joint limits `[0, θ_max]`, the leaf's inertia
//!   about the hinge from the world file (a uniform slab of mass `3I/w²`), and the world file's
//!   preloaded spring and damper applied as a hinge torque every step:
//!   `τ = −(F_c ρ_k + k θ) − c θ̇` (the kinematic simulator's law). The knob is a small ball on
//!   the leaf at the world file's knob position; it touches nothing (the head's shell encloses
//!   the hook tip, so a solid knob would fight the hook's latch, `hook.rs`).

use rapier3d_f64::prelude::*;

use super::groups;
use crate::backend::sim::door::Door as DoorGeometry;
use crate::backend::sim::world::{DoorParams, World};
use crate::math::{DQuat, DVec3};

/// Height of the walls (m), taller than the robot.
const WALL_HEIGHT_M: f64 = 1.0;
/// Gap between the leaf's lower edge and the floor (m).
const LEAF_GAP_M: f64 = 0.005;
/// Radius of the knob ball (m).
const KNOB_RADIUS_M: f64 = 0.015;

/// The door as rigid bodies.
#[derive(Debug, Clone)]
pub struct DoorBodies {
    pub params: DoorParams,
    /// The leaf's body: origin at the hinge on the floor, world-aligned when closed.
    pub leaf: RigidBodyHandle,
    pub leaf_collider: ColliderHandle,
    pub hinge: ImpulseJointHandle,
    /// The knob in the leaf body's frame (m).
    pub knob_local_m: DVec3,
    /// The opening axis (±z, world).
    pub axis: DVec3,
    /// The door's geometry as the kinematic simulator has it (leaf and knob at an angle).
    pub geometry: DoorGeometry,
}

/// The static scene and the door.
#[derive(Debug, Clone)]
pub struct Scene {
    pub floor: RigidBodyHandle,
    pub floor_collider: ColliderHandle,
    pub door: Option<DoorBodies>,
}

/// Builds the floor, the walls and the door of `world` into `physics`.
pub fn build(
    physics: &mut PhysicsWorld,
    world: &World,
    wheel_friction: f64,
    body_friction: f64,
) -> Scene {
    let (floor, floor_collider) = physics.insert(
        RigidBodyBuilder::fixed(),
        ColliderBuilder::cuboid(100.0, 100.0, 0.5)
            .translation(DVec3::new(0.0, 0.0, -0.5))
            .friction(wheel_friction)
            .restitution(0.0)
            .collision_groups(InteractionGroups::new(
                groups::FLOOR,
                groups::WHEEL,
                InteractionTestMode::And,
            )),
    );
    let wall_groups = InteractionGroups::new(groups::WALL, groups::LINK, InteractionTestMode::And);
    for wall in &world.walls {
        let (a, b) = (wall.capsule.a, wall.capsule.b);
        let r = wall.capsule.radius_m;
        let z = 0.5 * WALL_HEIGHT_M;
        let mut shapes = Vec::new();
        let d = DVec3::new(b.x - a.x, b.y - a.y, 0.0);
        let length = d.length();
        // An upright cylinder: rapier's cylinders stand on their local y axis.
        let upright = DQuat::from_rotation_x(std::f64::consts::FRAC_PI_2);
        if length > 1e-9 {
            let yaw = d.y.atan2(d.x);
            let centre = DVec3::new(0.5 * (a.x + b.x), 0.5 * (a.y + b.y), z);
            shapes.push((
                Pose::from_parts(centre, DQuat::from_rotation_z(yaw)),
                SharedShape::cuboid(0.5 * length, r, z),
            ));
        }
        for end in [a, b] {
            shapes.push((
                Pose::from_parts(DVec3::new(end.x, end.y, z), upright),
                SharedShape::cylinder(z, r),
            ));
        }
        physics.insert(
            RigidBodyBuilder::fixed(),
            ColliderBuilder::compound(shapes)
                .friction(body_friction)
                .restitution(0.0)
                .collision_groups(wall_groups),
        );
    }
    let door = world
        .door
        .clone()
        .map(|p| build_door(physics, floor, p, body_friction));
    Scene {
        floor,
        floor_collider,
        door,
    }
}

fn build_door(
    physics: &mut PhysicsWorld,
    floor: RigidBodyHandle,
    p: DoorParams,
    body_friction: f64,
) -> DoorBodies {
    let f = p.frame;
    // Opening turns the leaf from `along` toward −inside: about +z or −z.
    let axis = if DVec3::Z.cross(f.along).dot(-f.inside) >= 0.0 {
        DVec3::Z
    } else {
        -DVec3::Z
    };
    let across = DVec3::Z.cross(f.along);
    let closed =
        DQuat::from_mat3(&crate::math::DMat3::from_cols(f.along, across, DVec3::Z)).normalize();
    let mass_kg = 3.0 * p.inertia_kg_m2 / (p.width_m * p.width_m);
    let (w, h, t) = (p.width_m, p.height_m, p.thickness_m);
    let com = f.along * (0.5 * w) + DVec3::Z * (LEAF_GAP_M + 0.5 * h);
    // About the vertical through the centre m(w² + t²)/12 ≈ m w²/12, so m w²/3 about the hinge;
    // the horizontal axes only matter to the hinge's reactions.
    let izz = mass_kg * (w * w + t * t) / 12.0;
    let ixy = mass_kg * (w * w + h * h) / 12.0;
    let start = p.initial_opening_rad;
    let leaf_pose = Pose::from_parts(f.hinge, DQuat::from_axis_angle(axis, start));
    let leaf = physics.insert_body(
        RigidBodyBuilder::dynamic()
            .pose(leaf_pose)
            .additional_mass_properties(MassProperties::new(
                com,
                mass_kg,
                DVec3::new(ixy, ixy, izz),
            ))
            .can_sleep(false),
    );
    let leaf_collider = physics.insert_collider(
        ColliderBuilder::cuboid(0.5 * w, 0.5 * t, 0.5 * h)
            .position(Pose::from_parts(com, closed))
            .density(0.0)
            .friction(body_friction)
            .restitution(0.0)
            .collision_groups(InteractionGroups::new(
                groups::LEAF,
                groups::LINK,
                InteractionTestMode::And,
            )),
        Some(leaf),
    );
    let geometry = DoorGeometry::new(p.clone());
    let knob_world = geometry.knob(0.0);
    let knob_local_m = knob_world - f.hinge;
    physics.insert_collider(
        ColliderBuilder::ball(KNOB_RADIUS_M)
            .translation(knob_local_m)
            .density(0.0)
            .collision_groups(InteractionGroups::new(
                groups::KNOB,
                Group::NONE,
                InteractionTestMode::And,
            )),
        Some(leaf),
    );
    let hinge = physics.insert_impulse_joint(
        floor,
        leaf,
        RevoluteJointBuilder::new(axis)
            .local_anchor1(f.hinge)
            .local_anchor2(DVec3::ZERO)
            .limits([0.0, p.max_opening_rad])
            .contacts_enabled(false),
    );
    DoorBodies {
        params: p,
        leaf,
        leaf_collider,
        hinge,
        knob_local_m,
        axis,
        geometry,
    }
}

impl DoorBodies {
    /// Opening angle θ (rad) of the leaf body.
    pub fn angle_rad(&self, physics: &PhysicsWorld) -> f64 {
        let q = physics.bodies[self.leaf].rotation();
        let v = DVec3::new(q.x, q.y, q.z);
        2.0 * v.dot(self.axis).atan2(q.w)
    }

    /// Opening rate θ̇ (rad/s).
    pub fn rate_rad_s(&self, physics: &PhysicsWorld) -> f64 {
        physics.bodies[self.leaf].angvel().dot(self.axis)
    }

    /// The knob in the world (m).
    pub fn knob_m(&self, physics: &PhysicsWorld) -> DVec3 {
        physics.bodies[self.leaf]
            .position()
            .transform_point(self.knob_local_m)
    }

    /// The spring and damper's torque on the leaf for this step (the kinematic simulator's law);
    /// resets the leaf's other user forces (the hook's rope adds its own after this).
    pub fn apply_spring(&self, physics: &mut PhysicsWorld) {
        let p = &self.params;
        let theta = self.angle_rad(physics);
        let rate = self.rate_rad_s(physics);
        let closing = p.closing_force_n * p.knob_distance_m
            + p.stiffness_n_m_per_rad * theta.max(0.0)
            + p.damping_n_m_s_per_rad * rate;
        let body = &mut physics.bodies[self.leaf];
        body.reset_forces(false);
        body.reset_torques(false);
        body.add_torque(-closing * self.axis, true);
    }
}
