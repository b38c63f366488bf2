//! Plug in a custom backend through the `Backend` trait: "perfect servos", a pure-kinematic
//! robot whose joints reach every goal within one control cycle, run by the runtime itself
//! (`serpens::mission::runtime::run` with a `RunSetup`). It counts the commands it gets.
//!
//! `cargo run --example custom_backend [MISSION]` (default: `missions/head_circle.yaml`).

use std::path::PathBuf;

use serpens::backend::sim::World;
use serpens::backend::{lift, Backend, BackendError, Command, JointReading};
use serpens::mission::launch::{mission_start, world_frames, world_info};
use serpens::mission::runtime::{self, RunSetup, StartPosture};
use serpens::mission::Mission;
use serpens::robot::Robot;

/// Joints that are wherever they were last told to be.
struct PerfectServos {
    robot: Robot,
    joints_rad: Vec<f64>,
    commands: usize,
    time_s: f64,
}

impl Backend for PerfectServos {
    fn name(&self) -> &str {
        "perfect_servos"
    }

    fn enable(&mut self) -> Result<(), BackendError> {
        Ok(())
    }

    fn read_joints(&mut self) -> Result<JointReading, BackendError> {
        Ok(JointReading {
            positions_rad: self.joints_rad.clone(),
            velocities_rad_s: None,
        })
    }

    fn command(&mut self, command: Command<'_>) -> Result<(), BackendError> {
        if command.goals_rad.len() != self.joints_rad.len() {
            return Err(BackendError::Config(
                format!(
                    "{} goals for {} joints",
                    command.goals_rad.len(),
                    self.joints_rad.len()
                )
                .into(),
            ));
        }
        self.joints_rad.copy_from_slice(command.goals_rad);
        // Every backend lifts wheels the same way: the shared lift mapping.
        lift::apply(&self.robot, command.mode, &mut self.joints_rad);
        self.commands += 1;
        Ok(())
    }

    fn advance(&mut self, dt_s: f64) -> Result<(), BackendError> {
        self.time_s += dt_s;
        Ok(())
    }

    fn stop(&mut self) -> Result<(), BackendError> {
        println!("stopped at {:.1} s", self.time_s);
        Ok(())
    }
}

fn main() -> Result<(), Box<dyn std::error::Error>> {
    let path = PathBuf::from(
        std::env::args()
            .nth(1)
            .unwrap_or_else(|| "missions/head_circle.yaml".into()),
    );
    let mission = Mission::load(&path)?;
    let robot = Robot::load(&mission.robot_path)?;
    // The world only gives the start posture and the frames here: nothing simulates it.
    let world = match &mission.world_path {
        Some(p) => World::load(p)?,
        None => World::empty(),
    };
    let frames = world_frames(&world);
    let posture = mission_start(&mission, &robot, &world, &frames)?;
    let joints_rad = posture
        .joints_rad
        .clone()
        .unwrap_or_else(|| vec![0.0; robot.joint_count()]);
    let setup = RunSetup {
        world_frames: frames,
        world_info: world_info(&world),
        start: StartPosture {
            base_x_m: posture.base_x_m,
            base_y_m: posture.base_y_m,
            base_yaw_rad: posture.base_yaw_rad,
            joints_rad: Some(joints_rad.clone()),
        },
        operator: None,
        telemetry_path: None,
        realtime: false,
        time_limit_s: 120.0,
        estimate_source: Default::default(),
        functions: Default::default(),
        observers: Default::default(),
    };
    let mut backend = PerfectServos {
        robot: robot.clone(),
        joints_rad,
        commands: 0,
        time_s: 0.0,
    };
    let summary = runtime::run(&mission, &robot, &mut backend, setup, &mut |_| {})?;
    println!(
        "{} on {}: {} ({}) after {:.1} s, {} commands, {} mode switches",
        mission.name,
        backend.name(),
        summary.outcome,
        summary.reason,
        summary.duration_s,
        backend.commands,
        summary.mode_switches
    );
    Ok(())
}
