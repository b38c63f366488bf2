//! The simulated backend: a kinematic plant of the wheeled snake robot on a flat
//! floor, servos, and a world with walls and a self-closing door. Documented in
//! `docs/simulator.md`; the world file in `docs/world-file.md`.
//!
//! | file | concept |
//! |---|---|
//! | [`servo`] | position servos: bounded speed, limits, lag, 4096-tick readings |
//! | [`plant`] | head pose + joints, wheel constraints solved for the head-pose rates, RK2 |
//! | [`ground`] | vertical settling on the support plane of the wheel contacts |
//! | [`world`] | the world file: walls, door, door frame, initial posture |
//! | [`door`] | door leaf dynamics, body contact, the hook and the knob |
//! | [`contact`] | collision records: links against walls and each other |
//! | [`support_watch`] | the true ground contact against the commanded mode (diagnosis only) |
//! | [`capsule`] | capsules and segment distances |
//! | [`backend`] | [`SimBackend`], the [`crate::backend::Backend`] implementation, [`SimParams`] |
//! | [`rng`] | the seeded PRNG of the optional noise |

pub mod backend;
pub mod capsule;
pub mod contact;
pub mod door;
pub mod ground;
pub mod plant;
pub mod rng;
pub mod servo;
pub mod support_watch;
pub mod world;

use std::path::PathBuf;

use thiserror::Error;

use crate::origin::Origin;

pub use crate::backend::truth::{CollisionRecord, KnobLoss, Obstacle, PlantEvent, PlantEventKind};
pub use backend::{SimBackend, SimParams};
pub use world::{DoorFrame, Posture, World};

/// Errors of the simulator: world files, construction and commands.
#[derive(Debug, Error)]
pub enum SimError {
    #[error("{path}: cannot read world file: {message}")]
    WorldIo { path: PathBuf, message: String },
    #[error("{origin}: {message}")]
    WorldParse { origin: Origin, message: String },
    #[error("{path}: {field}: {message}")]
    WorldInvalid {
        path: PathBuf,
        field: String,
        message: String,
    },
    #[error("simulator parameter {field}: {message}")]
    Params {
        field: &'static str,
        message: String,
    },
    #[error("initial posture: {0}")]
    Posture(String),
    #[error("command: {0}")]
    Command(String),
}

impl From<SimError> for crate::backend::BackendError {
    fn from(e: SimError) -> Self {
        crate::backend::BackendError::Config(Box::new(e))
    }
}
