//! The physics backend: the same robot, world and missions as the kinematic simulator
//! (`backend::sim`), as rigid bodies on rapier (`rapier3d-f64`), so that the door pushes back,
//! wheels skid and servos run out of torque. Documented in `docs/physics.md`.
//!
//! | file | concept |
//! |---|---|
//! | [`params`] | [`PhysicsParams`]: time step, solver, servo law, fault thresholds |
//! | [`servo`] | the servo as a PD joint motor on the XM540-W270-R's torque–speed line |
//! | [`body`] | the robot as one multibody: capsule links, revolute joints, wheels on free axles |
//! | [`scene`] | floor, walls and the door (hinge, spring, damper, stops, knob) |
//! | [`hook`] | the hook's latching rope: capture, pull, pull-off |
//! | [`backend`] | [`PhysicsBackend`], the [`crate::backend::Backend`] implementation, its truth |

pub mod backend;
pub mod body;
pub mod hook;
pub mod params;
pub mod scene;
pub mod servo;

use thiserror::Error;

pub use backend::PhysicsBackend;
pub use params::{PhysicsParams, WheelAxles, XM540_W270_STALL_TORQUE_N_M};

/// Errors of the physics backend: construction and commands.
#[derive(Debug, Error)]
pub enum PhysicsError {
    #[error("physics parameter {field}: {message}")]
    Params {
        field: &'static str,
        message: String,
    },
    #[error("initial posture: {0}")]
    Posture(String),
    #[error("command: {0}")]
    Command(String),
}

impl From<PhysicsError> for crate::backend::BackendError {
    fn from(e: PhysicsError) -> Self {
        crate::backend::BackendError::Config(Box::new(e))
    }
}

/// Collision groups: who touches whom.
pub(crate) mod groups {
    use rapier3d_f64::prelude::Group;

    /// The floor: touches the wheels.
    pub const FLOOR: Group = Group::GROUP_1;
    /// The walls and jambs: touch the link shells.
    pub const WALL: Group = Group::GROUP_2;
    /// The door leaf: touches the link shells.
    pub const LEAF: Group = Group::GROUP_3;
    /// The knob: touches nothing (the hook holds it by its latch).
    pub const KNOB: Group = Group::GROUP_4;
    /// The link shells: touch the walls and the leaf.
    pub const LINK: Group = Group::GROUP_5;
    /// The wheels: touch the floor.
    pub const WHEEL: Group = Group::GROUP_6;
}
