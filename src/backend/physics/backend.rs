//! [`PhysicsBackend`]: the [`Backend`] on rigid bodies.
//!
//! Same contract as the kinematic simulator (`sim::SimBackend`): the runtime sees quantised
//! joint readings and the hook state; the truth (`sim_truth`) has what the kinematic simulator
//! reports — passed, collisions, door angle, hook, closest approach, computed the same way from
//! the bodies' poses — plus the forces ([`ForceTruth`]). `advance(dt)` runs as many rigid-body
//! steps as fit, carrying the remainder. One thread, fixed iteration orders: the same inputs
//! give bit-identical runs.
//!
//! **Unstable simulation.** After every step every body's pose must be finite and its speed
//! below [`PhysicsParams::max_speed_m_s`] / [`PhysicsParams::max_angular_speed_rad_s`];
//! otherwise the backend raises a [`Fault::Plant`] ("physics unstable"), stops stepping and
//! keeps reporting the last good state, so telemetry stays finite and readable.

use std::time::{Duration, Instant};

use rapier3d_f64::prelude::*;

use super::body::{self, RobotBodies};
use super::hook::{Hook, RopeLaw};
use super::params::PhysicsParams;
use super::scene::{self, Scene};
use super::servo::ServoLaw;
use super::PhysicsError;
use crate::backend::sim::capsule::Capsule;
use crate::backend::sim::contact::{link_capsules, CollisionRecord, CollisionTracker};
use crate::backend::sim::servo::quantise;
use crate::backend::sim::{PlantEvent, PlantEventKind, Posture, World};
use crate::backend::step_limit::StepLimiter;
use crate::backend::{
    lift, Backend, BackendError, Command, Fault, ForceTruth, HookState, JointReading, SimTruth,
};
use crate::kinematics::{head_pose_for_base, Chain, Geometry};
use crate::math::DVec3;
use crate::robot::Robot;

/// The robot on rigid bodies.
pub struct PhysicsBackend {
    robot: Robot,
    params: PhysicsParams,
    world: World,
    geometry: Geometry,
    physics: PhysicsWorld,
    bodies: RobotBodies,
    scene: Scene,
    hook: Hook,
    rope: RopeLaw,
    law: ServoLaw,
    /// Servo goals (rad), after the lift mapping and the step bound.
    goals: Vec<f64>,
    angles: Vec<f64>,
    speeds: Vec<f64>,
    chain: Chain,
    door_angle_rad: Option<f64>,
    forces: ForceTruth,
    grounded: Vec<bool>,
    slip_m_s: f64,
    max_slip_m_s: f64,
    door_contact: bool,
    tracker: CollisionTracker,
    collision_log: Vec<CollisionRecord>,
    events: Vec<PlantEvent>,
    faults: Vec<Fault>,
    passed_at_s: Option<f64>,
    time_s: f64,
    pending_s: f64,
    stopped: bool,
    unstable: bool,
    unsupported_since_s: Option<f64>,
    unsupported_faulted: bool,
    penetration_active: bool,
    capsules: Vec<Capsule>,
    limiter: StepLimiter,
    last_command_s: Option<f64>,
    /// The first-link tilt the lift mapping added in the last command (rad).
    last_tilt_rad: Option<f64>,
}

impl PhysicsBackend {
    /// `robot` in `world` (`None`: an empty floor), placed at `posture` (`None`: the world's
    /// `robot_start`, else straight at the origin), at rest with its wheels on the floor. The
    /// robot file's `physics.servo_stall_torque_n_m` and `physics.servo_stiffness_n_m_per_rad`,
    /// where given, replace `params`' own.
    pub fn new(
        robot: &Robot,
        world: Option<World>,
        posture: Option<Posture>,
        params: PhysicsParams,
    ) -> Result<PhysicsBackend, PhysicsError> {
        let params = PhysicsParams {
            stall_torque_n_m: robot
                .physics
                .servo_stall_torque_n_m
                .unwrap_or(params.stall_torque_n_m),
            servo_stiffness_n_m_per_rad: robot
                .physics
                .servo_stiffness_n_m_per_rad
                .unwrap_or(params.servo_stiffness_n_m_per_rad),
            ..params
        };
        params.validate()?;
        let world = world.unwrap_or_else(World::empty);
        let posture = posture.or_else(|| world.start.clone()).unwrap_or_default();
        let geometry = Geometry::of(robot);
        let joints = geometry.joint_count();
        let psi = posture.joints_for(robot).map_err(PhysicsError::Posture)?;
        let head = head_pose_for_base(
            &geometry,
            posture.base_x_m,
            posture.base_y_m,
            posture.base_yaw_rad,
            &psi,
        );
        let chain = Chain::new(&geometry, &head, &psi);
        let mut physics = PhysicsWorld {
            gravity: DVec3::new(0.0, 0.0, -params.gravity_m_s2),
            ..PhysicsWorld::default()
        };
        let ip = &mut physics.integration_parameters;
        ip.dt = params.step_s;
        ip.num_solver_iterations = params.solver_iterations;
        ip.num_internal_pgs_iterations = params.pgs_iterations;
        // Lengths of the robot are centimetres: allowed penetration 0.5 mm, not rapier's 5 mm
        // for a metre-sized world.
        ip.length_unit = 0.1;
        let scene = scene::build(
            &mut physics,
            &world,
            robot.physics.wheel_friction,
            robot.physics.body_friction,
        );
        let bodies = body::build(&mut physics, robot, &chain, &psi, params.wheel_axles);
        let links = 2 * geometry.n;
        let rope = RopeLaw {
            stiffness_n_per_m: params.rope_stiffness_n_per_m,
            damping_n_s_per_m: params.rope_damping_n_s_per_m,
        };
        let mut backend = PhysicsBackend {
            robot: robot.clone(),
            law: ServoLaw::of(&params),
            params,
            tracker: CollisionTracker::new(links, world.walls.len()),
            geometry,
            physics,
            bodies,
            scene,
            hook: Hook::default(),
            rope,
            goals: psi.clone(),
            angles: psi.clone(),
            speeds: vec![0.0; joints],
            chain,
            door_angle_rad: None,
            forces: ForceTruth::default(),
            grounded: vec![true; robot.n],
            slip_m_s: 0.0,
            max_slip_m_s: 0.0,
            door_contact: false,
            collision_log: Vec::new(),
            events: Vec::new(),
            faults: Vec::new(),
            passed_at_s: None,
            time_s: 0.0,
            pending_s: 0.0,
            stopped: false,
            unstable: false,
            unsupported_since_s: None,
            unsupported_faulted: false,
            penetration_active: false,
            capsules: Vec::with_capacity(links),
            limiter: StepLimiter::new(robot, &psi),
            last_command_s: None,
            last_tilt_rad: None,
            world,
        };
        backend.read_state();
        backend.measure_forces();
        backend.observe();
        Ok(backend)
    }

    /// The world (walls, door, door frame).
    pub fn world(&self) -> &World {
        &self.world
    }

    /// The parameters in use.
    pub fn params(&self) -> &PhysicsParams {
        &self.params
    }

    /// Simulated time (s).
    pub fn time_s(&self) -> f64 {
        self.time_s
    }

    /// Degrees of freedom of the chain's multibody: 6 for the free head link, one per joint,
    /// and one per wheel whose axle is in it ([`crate::backend::physics::WheelAxles`]).
    pub fn multibody_dofs(&self) -> usize {
        self.physics
            .multibody_joints
            .get_multibody(self.bodies.multibody)
            .map_or(0, |mb| mb.ndofs())
    }

    /// The robot's mass as rapier has it (kg): every link and wheel body.
    pub fn robot_mass_kg(&self) -> f64 {
        let b = &self.physics.bodies;
        let links: f64 = self.bodies.links.iter().map(|h| b[*h].mass()).sum();
        let wheels: f64 = self
            .bodies
            .wheels
            .iter()
            .flatten()
            .map(|h| b[*h].mass())
            .sum();
        links + wheels
    }

    /// Has the simulation blown up (and stopped)?
    pub fn unstable(&self) -> bool {
        self.unstable
    }

    /// Sets the head link's velocity (m/s, rad/s): scenario set-up and tests (a kick).
    pub fn kick_head(&mut self, linvel_m_s: DVec3, angvel_rad_s: DVec3) {
        let body = &mut self.physics.bodies[self.bodies.links[0]];
        body.set_linvel(linvel_m_s, true);
        body.set_angvel(angvel_rad_s, true);
        if let Some(mb) = self
            .physics
            .multibody_joints
            .get_multibody_mut(self.bodies.multibody)
        {
            let mut v = mb.generalized_velocity_mut();
            for c in 0..3 {
                v[c] = linvel_m_s[c];
                v[3 + c] = angvel_rad_s[c];
            }
        }
    }

    fn push_event(&mut self, kind: PlantEventKind) {
        self.events.push(PlantEvent {
            time_s: self.time_s,
            kind,
        });
    }

    /// One rigid-body step: servo motors, door spring, rapier, then the truth.
    fn step(&mut self) {
        if self.unstable {
            return;
        }
        let (k, c) = (
            self.law.stiffness_n_m_per_rad,
            self.law.damping_n_m_s_per_rad,
        );
        for k0 in 0..self.goals.len() {
            let (goal, speed) = (self.goals[k0], self.speeds[k0]);
            let demand = self.law.demand_n_m(goal, self.angles[k0], speed);
            let limit = self.law.available_n_m(demand, speed);
            self.bodies
                .set_motor(&mut self.physics, k0, goal, k, c, limit);
        }
        if let Some(door) = &self.scene.door {
            door.apply_spring(&mut self.physics);
            self.hook.apply(
                &mut self.physics,
                door,
                self.bodies.links[0],
                self.geometry.hook_offset_m,
                self.rope,
            );
        }
        self.physics.step();
        self.time_s += self.params.step_s;
        if let Some(what) = self.blow_up() {
            self.unstable = true;
            self.push_event(PlantEventKind::Unstable);
            self.faults.push(Fault::Plant(format!(
                "physics unstable at t = {:.3} s: {what}; the simulation stopped at its last \
                 good state",
                self.time_s
            )));
            return;
        }
        self.read_state();
        if let Some(door) = &self.scene.door {
            let s = self.hook.update(
                &self.physics,
                door,
                self.bodies.links[0],
                self.geometry.hook_offset_m,
                self.robot.physics.hook_pull_off_n,
            );
            if s.engaged_now {
                self.push_event(PlantEventKind::HookEngaged);
            }
            if let Some(reason) = s.lost {
                self.push_event(PlantEventKind::KnobLost { reason });
            }
        }
        self.measure_forces();
        self.observe();
    }

    /// Why the simulation counts as blown up, if it does: a non-finite pose or a body faster
    /// than the thresholds.
    fn blow_up(&self) -> Option<String> {
        for (_, b) in self.physics.bodies.iter() {
            let p = b.position();
            let finite = p.translation.is_finite()
                && p.rotation.is_finite()
                && b.linvel().is_finite()
                && b.angvel().is_finite();
            if !finite {
                return Some("a body's pose or velocity is not finite".into());
            }
            let v = b.linvel().length();
            if v > self.params.max_speed_m_s {
                return Some(format!("a body moves at {v:.3e} m/s"));
            }
            let w = b.angvel().length();
            if w > self.params.max_angular_speed_rad_s {
                return Some(format!("a body turns at {w:.3e} rad/s"));
            }
        }
        None
    }

    /// Joint angles and speeds, the chain and the door angle from the bodies.
    fn read_state(&mut self) {
        self.bodies
            .joint_state(&self.physics, &mut self.angles, &mut self.speeds);
        let head = self.bodies.head_pose(&self.physics);
        self.chain.update(&head, &self.angles);
        self.door_angle_rad = self.scene.door.as_ref().map(|d| d.angle_rad(&self.physics));
    }

    /// Wheel normal forces and slip, the door's push, the joint torques.
    fn measure_forces(&mut self) {
        let h = self.params.step_s;
        let np = &self.physics.narrow_phase;
        let floor = self.scene.floor_collider;
        let n = self.robot.n;
        let f = &mut self.forces;
        f.wheel_normal_n.resize(n, 0.0);
        f.wheel_slip_m_s.resize(n, 0.0);
        self.slip_m_s = 0.0;
        for i in 0..n {
            let mut normal = 0.0;
            let mut slip: f64 = 0.0;
            for s in 0..2 {
                let c = self.bodies.wheel_colliders[i][s];
                let push = np
                    .contact_pair(floor, c)
                    .map_or(0.0, |pair| pair.total_impulse().length() / h);
                normal += push;
                if push > 0.0 {
                    let b = &self.physics.bodies[self.bodies.wheels[i][s]];
                    let axle = b.rotation() * DVec3::Y;
                    slip = slip.max(b.linvel().dot(axle).abs());
                }
            }
            f.wheel_normal_n[i] = normal;
            self.grounded[i] = normal > self.params.grounded_force_n;
            f.wheel_slip_m_s[i] = if self.grounded[i] { slip } else { 0.0 };
            if self.grounded[i] {
                self.slip_m_s = self.slip_m_s.max(slip);
            }
        }
        let mut push = 0.0;
        let mut touching = false;
        if let Some(door) = &self.scene.door {
            for &c in &self.bodies.link_colliders {
                if let Some(pair) = np.contact_pair(door.leaf_collider, c) {
                    push += pair.total_impulse().length() / h;
                    touching |= pair.has_any_active_contact();
                }
            }
        }
        f.door_push_n = push;
        self.door_contact = touching;
        f.hook_pull_n = self.hook.pull_n();
        f.joint_torque_n_m.clear();
        for k0 in 0..self.goals.len() {
            f.joint_torque_n_m.push(self.law.torque_n_m(
                self.goals[k0],
                self.angles[k0],
                self.speeds[k0],
            ));
        }
    }

    /// Collisions, support, ground penetration and passing on the present state.
    fn observe(&mut self) {
        let t = self.time_s;
        link_capsules(&self.chain, self.robot.body_radius_m, &mut self.capsules);
        let leaf = self
            .scene
            .door
            .as_ref()
            .zip(self.door_angle_rad)
            .map(|(d, a)| {
                d.geometry
                    .leaf(a.clamp(0.0, d.params.max_opening_rad))
                    .top_view()
            });
        self.tracker.check(
            t,
            &self.capsules,
            &self.world.walls,
            leaf.as_ref(),
            &mut self.collision_log,
        );
        let grounded = self.grounded.iter().filter(|g| **g).count();
        if grounded < 2 {
            let since = *self.unsupported_since_s.get_or_insert(t);
            if !self.unsupported_faulted && t - since >= self.params.unsupported_fault_s {
                self.unsupported_faulted = true;
                self.push_event(PlantEventKind::TooFewGrounded { grounded });
                self.faults.push(Fault::Plant(format!(
                    "only {grounded} wheel pair(s) on the floor since t = {since:.3} s: the \
                     body is not supported"
                )));
            }
        } else {
            self.unsupported_since_s = None;
            self.unsupported_faulted = false;
        }
        let frames = 2 * self.robot.n;
        let low = (1..=frames)
            .map(|k| self.chain.origin(k).z)
            .chain([self.chain.tail_tip().z, self.chain.hook_tip().z])
            .fold(f64::INFINITY, f64::min);
        let below = low < 0.0;
        if below && !self.penetration_active {
            self.push_event(PlantEventKind::GroundPenetration { depth_m: -low });
        }
        self.penetration_active = below;
        if self.passed_at_s.is_none() && self.passed() {
            self.passed_at_s = Some(t);
            self.push_event(PlantEventKind::Passed);
        }
    }

    /// Has the robot passed: every frame origin and the tail tip inside by the body radius plus
    /// half the leaf thickness, and the door closed again (below `closed_angle_rad`)?
    pub fn passed(&self) -> bool {
        let (Some(door), Some(angle)) = (self.scene.door.as_ref(), self.door_angle_rad) else {
            return false;
        };
        let p = &door.params;
        let margin = self.robot.body_radius_m + 0.5 * p.thickness_m;
        let frames = 2 * self.robot.n;
        angle < self.params.closed_angle_rad
            && (1..=frames)
                .map(|k| self.chain.origin(k))
                .chain([self.chain.tail_tip()])
                .all(|q| p.frame.from_world(q).1 >= margin)
    }
}

impl Backend for PhysicsBackend {
    fn name(&self) -> &str {
        "physics"
    }

    fn enable(&mut self) -> Result<(), BackendError> {
        self.stopped = false;
        Ok(())
    }

    fn read_joints(&mut self) -> Result<JointReading, BackendError> {
        Ok(JointReading {
            positions_rad: self.angles.iter().map(|a| quantise(*a)).collect(),
            velocities_rad_s: None,
        })
    }

    fn command(&mut self, command: Command<'_>) -> Result<(), BackendError> {
        let joints = self.robot.joint_count();
        if self.stopped {
            return Err(
                PhysicsError::Command("the backend is stopped (call enable first)".into()).into(),
            );
        }
        if command.goals_rad.len() != joints {
            return Err(PhysicsError::Command(format!(
                "need {joints} joint goals, got {}",
                command.goals_rad.len()
            ))
            .into());
        }
        if let Some(k) = command.goals_rad.iter().position(|g| !g.is_finite()) {
            return Err(
                PhysicsError::Command(format!("goal of joint {} is not finite", k + 1)).into(),
            );
        }
        if command.mode.len() != self.robot.n {
            return Err(PhysicsError::Command(format!(
                "mode `{}` has {} wheels, the robot has {}",
                command.mode,
                command.mode.len(),
                self.robot.n
            ))
            .into());
        }
        let mut goals = command.goals_rad.to_vec();
        self.last_tilt_rad = Some(lift::apply(&self.robot, command.mode, &mut goals));
        let now_s = self.time_s;
        let dt_s = self.last_command_s.map_or(self.params.cycle_s, |t| {
            (now_s - t).max(self.params.cycle_s)
        });
        self.limiter.limit(&mut goals, dt_s);
        self.last_command_s = Some(now_s);
        for (k0, g) in goals.iter().enumerate() {
            let lim = self.robot.joint_limit_rad(k0 + 1);
            self.goals[k0] = g.clamp(-lim, lim);
        }
        Ok(())
    }

    fn advance(&mut self, dt_s: f64) -> Result<(), BackendError> {
        if !dt_s.is_finite() || dt_s < 0.0 {
            return Err(PhysicsError::Command(format!("advance by {dt_s} s")).into());
        }
        let start = self.params.realtime.then(Instant::now);
        self.pending_s += dt_s;
        let h = self.params.step_s;
        self.max_slip_m_s = 0.0;
        while self.pending_s >= h * (1.0 - 1e-9) {
            self.step();
            self.max_slip_m_s = self.max_slip_m_s.max(self.slip_m_s);
            self.pending_s -= h;
        }
        if self.pending_s < 0.0 {
            self.pending_s = 0.0;
        }
        if let Some(start) = start {
            let target = Duration::from_secs_f64(dt_s);
            let elapsed = start.elapsed();
            if elapsed < target {
                std::thread::sleep(target - elapsed);
            }
        }
        Ok(())
    }

    fn hook_state(&self) -> HookState {
        if self.hook.engaged() {
            HookState::Engaged
        } else {
            HookState::Free
        }
    }

    fn take_faults(&mut self) -> Vec<Fault> {
        std::mem::take(&mut self.faults)
    }

    fn stop(&mut self) -> Result<(), BackendError> {
        self.goals.copy_from_slice(&self.angles);
        self.stopped = true;
        Ok(())
    }

    fn lift_tilt_rad(&self) -> Option<f64> {
        self.last_tilt_rad
    }

    fn sent_goals_rad(&self) -> Option<&[f64]> {
        self.last_command_s.map(|_| self.limiter.last_rad())
    }

    fn reports_forces(&self) -> bool {
        true
    }

    fn sim_truth(&self) -> Option<SimTruth> {
        let hook = self.chain.hook_tip();
        let n = self.robot.n;
        Some(SimTruth {
            head_pose: self.chain.head_pose(),
            tail_pose: self.chain.tail_pose(),
            joints_rad: self.angles.clone(),
            grounded: self.grounded.clone(),
            door_angle_rad: self.door_angle_rad,
            passed: self.passed(),
            collisions: self.collision_log.len(),
            min_wall_clearance_m: self.tracker.closest_wall().map(|(c, _, _)| c),
            slip_m_s: self.slip_m_s,
            max_slip_m_s: self.max_slip_m_s,
            time_s: self.time_s,
            wheel_heights_m: (1..=n).map(|i| self.chain.wheel_center(i).z).collect(),
            hook_tip_m: [hook.x, hook.y, hook.z],
            hook_engaged: self.hook.engaged(),
            door_contact: self.door_contact,
            collision_log: self.collision_log.clone(),
            events: self.events.clone(),
            passed_at_s: self.passed_at_s,
            forces: Some(self.forces.clone()),
        })
    }
}
