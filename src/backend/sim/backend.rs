//! [`SimBackend`]: the [`Backend`] that runs the plant, the servos and the world.
//!
//! The runtime sees only what a real robot would give it: quantised joint readings (4096
//! ticks/turn, optional noise) and the hook state. Everything else is ground truth, available
//! through [`Backend::sim_truth`] only. `advance(dt)` runs as many internal steps as fit into the
//! time accumulated so far (the remainder carries over), and never sleeps: pacing a run in real
//! time is the runtime's clock's job (`mission::run`). Runs are deterministic: the same inputs and seed give
//! bit-identical truth (no threads, no clocks in the physics, a seeded PRNG).

use super::capsule::Capsule;
use super::contact::{link_capsules, CollisionRecord, CollisionTracker};
use super::door::Door;
use super::plant::{Plant, PlantParams};
use super::servo::{ServoBank, XM540_W270_NO_LOAD_SPEED_RAD_S};
use super::support_watch::SupportWatch;
use super::world::{Posture, World};
use super::{PlantEvent, PlantEventKind, SimError};
use crate::backend::step_limit::StepLimiter;
use crate::backend::{
    lift, Backend, BackendError, Command, Fault, HookState, JointReading, SimTruth,
};
use crate::kinematics::{head_pose_for_base, Geometry};
use crate::robot::Robot;

/// Tuning of the simulator. Every field has a documented default.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct SimParams {
    /// Internal integration step (s). Default 0.01; usual range 0.002–0.02. The control step
    /// `t_s` (0.1 s in the paper) should be a multiple of it.
    pub step_s: f64,
    /// Servo speed bound (rad/s). Default: π, the XM540-W270-R no-load speed at 12 V
    /// (30 rev/min, ROBOTIS e-Manual).
    pub servo_speed_rad_s: f64,
    /// First-order servo lag time constant (s). Default 0 (off).
    pub servo_lag_s: f64,
    /// Standard deviation of the Gaussian reading noise (rad), before quantisation. Default 0.
    pub reading_noise_rad: f64,
    /// Seed of the noise PRNG. Default 0.
    pub seed: u64,
    /// Rolling-to-lateral friction ratio ρ of the wheels (see `plant.rs`). Default 0: ideal
    /// passive wheels that never slip sideways; 0.01–0.1 gives measurable slip.
    pub slip_ratio: f64,
    /// Track width of a wheel pair (m): distance between its two contact points. Default 0.1.
    pub track_width_m: f64,
    /// A wheel pair is grounded when its lower axle end is within this of the wheel radius
    /// (m). Default 0.002: a fifth of the paper robot's 0.01 m lift height. The lift mapping is
    /// exact for a straight base only; with yaw bends of 0.25 rad it leaves the neighbours of a
    /// lifted wheel up to ≈1.5 mm off the ground, which silicone wheels would still touch.
    pub ground_tolerance_m: f64,
    /// The control cycle the goals come at (s): each servo goal moves by at most its speed limit
    /// times the simulated time since the previous command, and at least this
    /// (`backend::step_limit`). Default 0.1, the paper's `t_s`.
    pub cycle_s: f64,
}

impl Default for SimParams {
    fn default() -> Self {
        SimParams {
            step_s: 0.01,
            servo_speed_rad_s: XM540_W270_NO_LOAD_SPEED_RAD_S,
            servo_lag_s: 0.0,
            reading_noise_rad: 0.0,
            seed: 0,
            slip_ratio: 0.0,
            track_width_m: 0.1,
            ground_tolerance_m: 0.002,
            cycle_s: 0.1,
        }
    }
}

impl SimParams {
    fn validate(&self) -> Result<(), SimError> {
        let check = |field: &'static str, ok: bool, v: f64| {
            if ok {
                Ok(())
            } else {
                Err(SimError::Params {
                    field,
                    message: format!("out of range: {v}"),
                })
            }
        };
        check(
            "step_s",
            self.step_s.is_finite() && self.step_s > 0.0,
            self.step_s,
        )?;
        let v = self.servo_speed_rad_s;
        check("servo_speed_rad_s", v.is_finite() && v > 0.0, v)?;
        let v = self.servo_lag_s;
        check("servo_lag_s", v.is_finite() && v >= 0.0, v)?;
        let v = self.reading_noise_rad;
        check("reading_noise_rad", v.is_finite() && v >= 0.0, v)?;
        let v = self.slip_ratio;
        check("slip_ratio", v.is_finite() && v >= 0.0, v)?;
        let v = self.track_width_m;
        check("track_width_m", v.is_finite() && v > 0.0, v)?;
        let v = self.ground_tolerance_m;
        check("ground_tolerance_m", v.is_finite() && v > 0.0, v)?;
        let v = self.cycle_s;
        check("cycle_s", v.is_finite() && v > 0.0, v)
    }
}

/// The simulated robot.
#[derive(Debug, Clone)]
pub struct SimBackend {
    robot: Robot,
    params: SimParams,
    world: World,
    plant: Plant,
    door: Option<Door>,
    tracker: CollisionTracker,
    collision_log: Vec<CollisionRecord>,
    events: Vec<PlantEvent>,
    faults: Vec<Fault>,
    passed_at_s: Option<f64>,
    pending_s: f64,
    max_slip_m_s: f64,
    stopped: bool,
    too_few_active: bool,
    penetration_active: bool,
    capsules: Vec<Capsule>,
    top_capsules: Vec<Capsule>,
    limiter: StepLimiter,
    /// Simulated time of the last command (s) and whether one was sent.
    last_command_s: Option<f64>,
    /// The wheel mode of the last command, and the watch of the true contact against it.
    commanded_mode: Option<crate::kinematics::Mode>,
    support_watch: SupportWatch,
    /// The first-link tilt the lift mapping added in the last command (rad).
    last_tilt_rad: Option<f64>,
}

impl SimBackend {
    /// A simulated `robot` in `world` (`None`: an empty floor), placed at `posture` (`None`:
    /// the world's `robot_start`, else straight at the origin) moved by the world's
    /// `placement_error` (the truth only: the caller's estimate starts from `posture`).
    pub fn new(
        robot: &Robot,
        world: Option<World>,
        posture: Option<Posture>,
        params: SimParams,
    ) -> Result<SimBackend, SimError> {
        params.validate()?;
        let world = world.unwrap_or_else(World::empty);
        let posture = posture.or_else(|| world.start.clone()).unwrap_or_default();
        // Placed by hand: the truth stands off the posture by the world's placement error.
        let posture = world.placement_error.apply(&posture);
        let geometry = Geometry::of(robot);
        let joints = geometry.joint_count();
        let psi = posture.joints_for(robot).map_err(SimError::Posture)?;
        let head = head_pose_for_base(
            &geometry,
            posture.base_x_m,
            posture.base_y_m,
            posture.base_yaw_rad,
            &psi,
        );
        let limits = (1..=joints).map(|k| robot.joint_limit_rad(k)).collect();
        let servos = ServoBank::new(
            &psi,
            limits,
            params.servo_speed_rad_s,
            params.servo_lag_s,
            params.reading_noise_rad,
            params.seed,
        );
        let plant = Plant::new(
            &geometry,
            head,
            servos,
            PlantParams {
                step_s: params.step_s,
                track_width_m: params.track_width_m,
                ground_tolerance_m: params.ground_tolerance_m,
                slip_ratio: params.slip_ratio,
            },
        );
        let door = world.door.clone().map(Door::new);
        let links = 2 * geometry.n;
        let mut sim = SimBackend {
            robot: robot.clone(),
            params,
            tracker: CollisionTracker::new(links, world.walls.len()),
            world,
            plant,
            door,
            collision_log: Vec::new(),
            events: Vec::new(),
            faults: Vec::new(),
            passed_at_s: None,
            pending_s: 0.0,
            max_slip_m_s: 0.0,
            stopped: false,
            too_few_active: false,
            penetration_active: false,
            capsules: Vec::with_capacity(links),
            top_capsules: Vec::with_capacity(links),
            limiter: StepLimiter::new(robot, &psi),
            last_command_s: None,
            commanded_mode: None,
            support_watch: SupportWatch::default(),
            last_tilt_rad: None,
        };
        sim.update_capsules();
        sim.observe();
        Ok(sim)
    }

    /// The world (walls, door, door frame).
    pub fn world(&self) -> &World {
        &self.world
    }

    /// The parameters in use.
    pub fn params(&self) -> &SimParams {
        &self.params
    }

    /// The door, if any (ground truth; for tests and scenario set-up).
    pub fn door(&self) -> Option<&Door> {
        self.door.as_ref()
    }

    /// Opens the door to `angle_rad` and releases it (scenario set-up; tests).
    pub fn set_door_angle(&mut self, angle_rad: f64) {
        if let Some(d) = self.door.as_mut() {
            d.set_angle(angle_rad);
        }
    }

    /// The plant (ground truth; for tests and benchmarks).
    pub fn plant(&self) -> &Plant {
        &self.plant
    }

    /// Simulated time (s).
    pub fn time_s(&self) -> f64 {
        self.plant.time_s()
    }

    fn push_event(&mut self, kind: PlantEventKind) {
        self.events.push(PlantEvent {
            time_s: self.plant.time_s(),
            kind,
        });
    }

    /// One internal step: plant, door, contacts, events.
    fn step(&mut self) {
        let report = self.plant.step();
        if report.no_support_plane {
            self.push_event(PlantEventKind::NoSupportPlane);
        }
        self.update_capsules();
        if let Some(mut door) = self.door.take() {
            self.top_capsules.clear();
            self.top_capsules
                .extend(self.capsules.iter().map(Capsule::top_view));
            let was = door.engaged();
            let hook = self.plant.chain().hook_tip();
            let s = door.step(self.params.step_s, hook, &self.top_capsules);
            if let Some(reason) = s.lost {
                self.push_event(PlantEventKind::KnobLost { reason });
            }
            if s.engaged && !was {
                self.push_event(PlantEventKind::HookEngaged);
            }
            if s.leaf_blocked {
                self.push_event(PlantEventKind::LeafBlocked);
            }
            self.door = Some(door);
        }
        self.observe();
    }

    /// The link capsules of the plant's present chain, as the door and the collision checks
    /// see them (once per state).
    fn update_capsules(&mut self) {
        link_capsules(
            self.plant.chain(),
            self.robot.body_radius_m,
            &mut self.capsules,
        );
    }

    /// Collisions, support and passing checks on the present state (its link capsules as
    /// [`SimBackend::update_capsules`] has just computed them).
    fn observe(&mut self) {
        let t = self.plant.time_s();
        let leaf = self.door.as_ref().map(|d| d.leaf(d.angle_rad()).top_view());
        self.tracker.check(
            t,
            &self.capsules,
            &self.world.walls,
            leaf.as_ref(),
            &mut self.collision_log,
        );
        let grounded = self.plant.grounded().iter().filter(|g| **g).count();
        let too_few = grounded < 2;
        if too_few && !self.too_few_active {
            self.push_event(PlantEventKind::TooFewGrounded { grounded });
            self.faults.push(Fault::Plant(format!(
                "only {grounded} wheel(s) grounded at t = {t:.3} s: the body is not supported"
            )));
        }
        self.too_few_active = too_few;
        let low = self.plant.lowest_body_point_m();
        let below = low < 0.0;
        if below && !self.penetration_active {
            self.push_event(PlantEventKind::GroundPenetration { depth_m: -low });
        }
        self.penetration_active = below;
        if let Some(kind) = self.support_watch.step(
            t,
            self.commanded_mode.as_ref(),
            self.plant.grounded(),
            self.robot.n_h,
        ) {
            self.push_event(kind);
        }
        if self.passed_at_s.is_none() && self.passed() {
            self.passed_at_s = Some(t);
            self.push_event(PlantEventKind::Passed);
        }
    }

    /// Has the robot passed: every link capsule entirely inside (beyond the leaf plane by the
    /// body radius plus half the leaf thickness) and the door closed again?
    pub fn passed(&self) -> bool {
        let Some(door) = self.door.as_ref() else {
            return false;
        };
        let p = door.params();
        let margin = self.robot.body_radius_m + 0.5 * p.thickness_m;
        let chain = self.plant.chain();
        let frames = 2 * self.robot.n;
        door.closed()
            && (1..=frames)
                .map(|k| chain.origin(k))
                .chain([chain.tail_tip()])
                .all(|q| p.frame.from_world(q).1 >= margin)
    }
}

impl Backend for SimBackend {
    fn name(&self) -> &str {
        "sim"
    }

    fn enable(&mut self) -> Result<(), BackendError> {
        self.stopped = false;
        Ok(())
    }

    fn read_joints(&mut self) -> Result<JointReading, BackendError> {
        let mut positions = Vec::with_capacity(self.robot.joint_count());
        self.plant.servos_mut().read(&mut positions);
        Ok(JointReading {
            positions_rad: positions,
            velocities_rad_s: None,
        })
    }

    fn command(&mut self, command: Command<'_>) -> Result<(), BackendError> {
        let joints = self.robot.joint_count();
        if self.stopped {
            return Err(
                SimError::Command("the backend is stopped (call enable first)".into()).into(),
            );
        }
        if command.goals_rad.len() != joints {
            return Err(SimError::Command(format!(
                "need {joints} joint goals, got {}",
                command.goals_rad.len()
            ))
            .into());
        }
        if let Some(k) = command.goals_rad.iter().position(|g| !g.is_finite()) {
            return Err(SimError::Command(format!("goal of joint {} is not finite", k + 1)).into());
        }
        if command.mode.len() != self.robot.n {
            return Err(SimError::Command(format!(
                "mode `{}` has {} wheels, the robot has {}",
                command.mode,
                command.mode.len(),
                self.robot.n
            ))
            .into());
        }
        let mut goals = command.goals_rad.to_vec();
        self.last_tilt_rad = Some(lift::apply(&self.robot, command.mode, &mut goals));
        let now_s = self.plant.time_s();
        let dt_s = self.last_command_s.map_or(self.params.cycle_s, |t| {
            (now_s - t).max(self.params.cycle_s)
        });
        self.limiter.limit(&mut goals, dt_s);
        self.last_command_s = Some(now_s);
        if self.commanded_mode.as_ref() != Some(command.mode) {
            self.commanded_mode = Some(command.mode.clone());
        }
        let servos = self.plant.servos_mut();
        for (j, g) in goals.iter().enumerate() {
            servos.set_goal(j, *g);
        }
        Ok(())
    }

    fn lift_tilt_rad(&self) -> Option<f64> {
        self.last_tilt_rad
    }

    fn advance(&mut self, dt_s: f64) -> Result<(), BackendError> {
        if !dt_s.is_finite() || dt_s < 0.0 {
            return Err(SimError::Command(format!("advance by {dt_s} s")).into());
        }
        self.pending_s += dt_s;
        let h = self.params.step_s;
        self.max_slip_m_s = 0.0;
        // Tolerance: a control step that is a multiple of the internal step must not lose a
        // step to rounding.
        while self.pending_s >= h * (1.0 - 1e-9) {
            self.step();
            self.max_slip_m_s = self.max_slip_m_s.max(self.plant.slip_m_s());
            self.pending_s -= h;
        }
        if self.pending_s < 0.0 {
            self.pending_s = 0.0;
        }
        Ok(())
    }

    fn hook_state(&self) -> HookState {
        match &self.door {
            Some(d) if d.engaged() => HookState::Engaged,
            _ => HookState::Free,
        }
    }

    fn take_faults(&mut self) -> Vec<Fault> {
        std::mem::take(&mut self.faults)
    }

    fn stop(&mut self) -> Result<(), BackendError> {
        let servos = self.plant.servos_mut();
        let actual = servos.actual().to_vec();
        for (j, q) in actual.into_iter().enumerate() {
            servos.set_goal(j, q);
        }
        self.stopped = true;
        Ok(())
    }

    fn sent_goals_rad(&self) -> Option<&[f64]> {
        self.last_command_s.map(|_| self.limiter.last_rad())
    }

    fn sim_truth(&self) -> Option<SimTruth> {
        let chain = self.plant.chain();
        let hook = chain.hook_tip();
        Some(SimTruth {
            head_pose: self.plant.head_pose(),
            tail_pose: chain.tail_pose(),
            joints_rad: self.plant.servos().actual().to_vec(),
            grounded: self.plant.grounded().to_vec(),
            door_angle_rad: self.door.as_ref().map(Door::angle_rad),
            passed: self.passed(),
            collisions: self.collision_log.len(),
            min_wall_clearance_m: self.tracker.closest_wall().map(|(c, _, _)| c),
            slip_m_s: self.plant.slip_m_s(),
            max_slip_m_s: self.max_slip_m_s,
            time_s: self.plant.time_s(),
            wheel_heights_m: self.plant.wheel_heights_m(),
            hook_tip_m: [hook.x, hook.y, hook.z],
            hook_engaged: self.door.as_ref().is_some_and(Door::engaged),
            door_contact: self.door.as_ref().is_some_and(Door::contact),
            collision_log: self.collision_log.clone(),
            events: self.events.clone(),
            passed_at_s: self.passed_at_s,
            forces: None,
        })
    }
}
