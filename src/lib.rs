//! Serpens: declarative missions for wheeled snake robots.
//!
//! The crate follows the paper "Control of a snake robot for passing through a self-closing door"
//! (Nakajima, Tanaka, Tanaka) and the project's model conventions (`docs/model.md`).
//!
//! - [`robot`]: the robot description file (geometry, limits, servos, mode sets).
//! - [`kinematics`]: forward kinematics, constraint rows (Eq. 1–8), wheel modes (Sec. 4.2).
//! - [`backend`]: the [`backend::Backend`] trait that the simulator and the Dynamixel bus implement.
//! - [`sweep`]: robustness campaigns, one mission on many perturbed worlds, robots and starts.
#![forbid(unsafe_code)]

pub mod backend;
pub mod control;
pub mod door;
pub mod inspect;
pub mod kinematics;
pub mod math;
pub mod mission;
pub mod new;
pub mod number;
pub mod origin;
pub mod perf;
pub mod preview;
pub mod robot;
pub mod schema;
pub mod sweep;
pub mod telemetry;
