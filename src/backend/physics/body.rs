//! The robot as one rapier multibody: `2n` link bodies (capsules, the smooth outer shell of
//! Fig. 8(b)) joined by `2n−1` revolute joints with the robot file's axes and limits, and `2n`
//! wheels (cylinders) on free axles.
//!
//! Link k's body frame is frame k of the chain (`kinematics::chain`): origin at joint k−1 (the
//! head tip for k = 1), the link's capsule from there to `l` behind along −x. Joint k sits at
//! `(−l, 0, 0)` of body k and at the origin of body k+1, about z (odd k, yaw) or y (even k,
//! pitch), so that `R_{k+1} = R_k · Rot(axis, ψ_k)` as in the model. Wheel pair i < n turns on
//! the y axis of frame 2i+1 at its origin, pair n on the y axis of frame 2n at the tail tip;
//! the two wheels of a pair sit `±track/2` along the axle and turn independently.
//!
//! With [`WheelAxles::Impulse`] the wheels are instead free bodies on impulse revolute
//! joints, solved by the iterations beside the multibody of the links (`docs/physics.md`,
//! *Speed*).
//!
//! The chain is a **multibody** (reduced coordinates): the joints hold exactly whatever the
//! load, which an iterative solver of 59 impulse joints in series does not (it lets a long
//! chain stretch and sag). Its joint motors and limits are what the servos need; the one thing
//! rapier does not report for them is the impulse, so the joint torque is the servo law's own
//! (`servo.rs`), evaluated on the state after the step.

use rapier3d_f64::prelude::*;

use super::groups;
use super::params::WheelAxles;
use crate::kinematics::Chain;
use crate::math::{DMat3, DQuat, DVec3};
use crate::robot::Robot;

/// The handles of the robot's bodies, colliders and joints.
#[derive(Debug, Clone)]
pub struct RobotBodies {
    /// Link k's body at index k−1 (`2n`).
    pub links: Vec<RigidBodyHandle>,
    /// Link k's capsule at index k−1.
    pub link_colliders: Vec<ColliderHandle>,
    /// Wheel pair i's two bodies at index i−1 (`[+y side, −y side]`).
    pub wheels: Vec<[RigidBodyHandle; 2]>,
    /// Wheel pair i's two colliders at index i−1.
    pub wheel_colliders: Vec<[ColliderHandle; 2]>,
    /// The multibody the chain is.
    pub multibody: MultibodyIndex,
    /// The multibody link id of joint k (the link of body k+1) at index k−1.
    pub joint_links: Vec<usize>,
}

/// The pose of frame `k` (1-based) of `chain` as a rapier pose.
pub fn frame_pose(chain: &Chain, frame: usize) -> Pose {
    Pose::from_parts(chain.origin(frame), quat(&chain.rotation(frame)))
}

fn quat(r: &DMat3) -> DQuat {
    DQuat::from_mat3(r).normalize()
}

/// Builds the robot at the posture of `chain` (joint angles `psi_rad`) into `world`.
pub fn build(
    world: &mut PhysicsWorld,
    robot: &Robot,
    chain: &Chain,
    psi_rad: &[f64],
    axles: WheelAxles,
) -> RobotBodies {
    let n = robot.n;
    let l = robot.link_length_m;
    let p = robot.physics;
    let link_groups = InteractionGroups::new(
        groups::LINK,
        groups::WALL | groups::LEAF,
        InteractionTestMode::And,
    );
    let wheel_groups =
        InteractionGroups::new(groups::WHEEL, groups::FLOOR, InteractionTestMode::And);
    let mut links = Vec::with_capacity(2 * n);
    let mut link_colliders = Vec::with_capacity(2 * n);
    for k in 1..=2 * n {
        let body = RigidBodyBuilder::dynamic()
            .pose(frame_pose(chain, k))
            .can_sleep(false);
        let shell = ColliderBuilder::capsule_from_endpoints(
            DVec3::ZERO,
            DVec3::new(-l, 0.0, 0.0),
            robot.body_radius_m,
        )
        .mass(p.link_mass_kg)
        .friction(p.body_friction)
        .restitution(0.0)
        .collision_groups(link_groups);
        let (h, c) = world.insert(body, shell);
        links.push(h);
        link_colliders.push(c);
    }
    let half_track = 0.5 * p.wheel_track_m;
    let mut wheels = Vec::with_capacity(n);
    let mut wheel_colliders = Vec::with_capacity(n);
    let mut wheel_anchors = Vec::with_capacity(n);
    for i in 1..=n {
        let (frame, x) = if i < n { (2 * i + 1, 0.0) } else { (2 * n, -l) };
        let base = frame_pose(chain, frame);
        let mut pair = [links[0]; 2];
        let mut pair_colliders = [link_colliders[0]; 2];
        let mut anchors = [DVec3::ZERO; 2];
        for (s, side) in [1.0, -1.0].into_iter().enumerate() {
            let anchor = DVec3::new(x, side * half_track, 0.0);
            let pose = base * Pose::from_translation(anchor);
            let body = RigidBodyBuilder::dynamic().pose(pose).can_sleep(false);
            let tyre = ColliderBuilder::cylinder(0.5 * p.wheel_width_m, robot.wheel_radius_m)
                .mass(p.wheel_mass_kg)
                .friction(p.wheel_friction)
                .restitution(0.0)
                .collision_groups(wheel_groups);
            let (h, c) = world.insert(body, tyre);
            pair[s] = h;
            pair_colliders[s] = c;
            anchors[s] = anchor;
        }
        wheels.push(pair);
        wheel_colliders.push(pair_colliders);
        wheel_anchors.push((frame, anchors));
    }
    for k in 1..2 * n {
        let axis = if k % 2 == 1 { DVec3::Z } else { DVec3::Y };
        let lim = robot.joint_limit_rad(k);
        let joint = RevoluteJointBuilder::new(axis)
            .local_anchor1(DVec3::new(-l, 0.0, 0.0))
            .local_anchor2(DVec3::ZERO)
            .limits([-lim, lim])
            .motor_model(MotorModel::ForceBased)
            .contacts_enabled(false);
        world.insert_multibody_joint(links[k - 1], links[k], joint);
    }
    for (i, (frame, anchors)) in wheel_anchors.iter().enumerate() {
        for s in 0..2 {
            let axle = RevoluteJointBuilder::new(DVec3::Y)
                .local_anchor1(anchors[s])
                .local_anchor2(DVec3::ZERO)
                .contacts_enabled(false);
            match axles {
                WheelAxles::Multibody => {
                    world.insert_multibody_joint(links[frame - 1], wheels[i][s], axle);
                }
                WheelAxles::Impulse => {
                    world
                        .impulse_joints
                        .insert(links[frame - 1], wheels[i][s], axle, true);
                }
            }
        }
    }
    let root = *world
        .multibody_joints
        .rigid_body_link(links[0])
        .expect("the head link is the root of the chain's multibody");
    let joint_links: Vec<usize> = (1..2 * n)
        .map(|k| {
            world
                .multibody_joints
                .rigid_body_link(links[k])
                .map(|id| id.id)
                .expect("every link is in the chain's multibody")
        })
        .collect();
    let PhysicsWorld {
        bodies,
        multibody_joints,
        ..
    } = world;
    if let Some(mb) = multibody_joints.get_multibody_mut(root.multibody) {
        let mut disp = vec![0.0; mb.ndofs()];
        for (k0, &id) in joint_links.iter().enumerate() {
            if let Some(link) = mb.link(id) {
                disp[link.assembly_id()] = psi_rad[k0];
            }
        }
        mb.apply_displacements(&disp);
        // The servos are the only damping of the joints; the wheels turn freely.
        mb.damping_mut().fill(0.0);
        mb.forward_kinematics(bodies, true);
        mb.update_rigid_bodies(bodies, true);
    }
    RobotBodies {
        links,
        link_colliders,
        wheels,
        wheel_colliders,
        multibody: root.multibody,
        joint_links,
    }
}

impl RobotBodies {
    /// Joint angles (rad) and speeds (rad/s), joint k at index k−1, into `angles`, `speeds`.
    pub fn joint_state(&self, world: &PhysicsWorld, angles: &mut Vec<f64>, speeds: &mut Vec<f64>) {
        angles.clear();
        speeds.clear();
        let Some(mb) = world.multibody_joints.get_multibody(self.multibody) else {
            return;
        };
        for &id in &self.joint_links {
            let (a, v) = mb.link(id).map_or((f64::NAN, f64::NAN), |link| {
                (link.joint().coords()[3], mb.joint_velocity(link)[0])
            });
            angles.push(a);
            speeds.push(v);
        }
    }

    /// Sets joint k's motor (index k−1): PD toward `goal_rad` with at most `max_torque_n_m`.
    pub fn set_motor(
        &self,
        world: &mut PhysicsWorld,
        k0: usize,
        goal_rad: f64,
        stiffness: f64,
        damping: f64,
        max_torque_n_m: f64,
    ) {
        let Some(mb) = world.multibody_joints.get_multibody_mut(self.multibody) else {
            return;
        };
        if let Some(link) = mb.link_mut(self.joint_links[k0]) {
            link.joint
                .data
                .set_motor(JointAxis::AngX, goal_rad, 0.0, stiffness, damping)
                .set_motor_max_force(JointAxis::AngX, max_torque_n_m);
        }
    }

    /// The head pose `[x, y, z, R, P, Y]` of the head link's body (frame 1).
    pub fn head_pose(&self, world: &PhysicsWorld) -> [f64; 6] {
        let pose = world.bodies[self.links[0]].position();
        let t = pose.translation;
        let (roll, pitch, yaw) = crate::math::euler_zyx(&DMat3::from_quat(pose.rotation));
        [t.x, t.y, t.z, roll, pitch, yaw]
    }
}
