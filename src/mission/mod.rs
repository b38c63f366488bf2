//! Missions: what a run does, phase by phase.
//!
//! A mission is written in YAML (`*.yaml`, [`yaml`]) or built by a Rhai script (`*.rhai`,
//! [`rhai_front`]); both compile to one validated [`Mission`] (see `docs/missions.md`), so the
//! runtime cannot tell them apart. The door-passing motion of the paper (Sec. 3, 5, 6) is
//! three phases: `head_pose` hooks the knob and pulls the door open, `two_point` drives head
//! and tail (tail first through the door), `shape_fit` pushes the body through.
//!
//! The layers, each importing only those below it (a test, `tests/mission/layering.rs`, keeps it so):
//!
//! - [`spec`]: the validated description — [`Mission`], [`Phase`], [`ControllerSpec`],
//!   [`ModeSetChoice`], [`Trajectory`], [`Curve`], [`Transition`], [`Next`]. Plain data.
//! - [`operator`]: [`OperatorInput`], its sources ([`OperatorSource`]): scripted operator files
//!   and live input (keyboard, gamepad).
//! - [`script`]: the sandboxed Rhai engine and the [`ScriptHost`] (conditions, hooks, target
//!   functions; budget; imports limited to `stdlib/` and the mission folder); [`state`]:
//!   [`StateView`], the `state` scripts see.
//! - [`compile`]: the file as written ([`raw`]), the YAML and Rhai front ends, validation with
//!   file:line:column [`Diagnostic`]s, and `serpens check` ([`check_mission`]).
//! - [`run`] (also `mission::runtime`): the tick loop, target sampling ([`trajectory`],
//!   [`TargetSampler`]), [`launch`] (`serpens run`) and the suite ([`testing`], `serpens test`).

pub mod compile;
pub mod operator;
pub mod run;
pub mod script;
pub mod spec;

// The public paths of the modules, as they were before the layers (`mission::launch`,
// `mission::runtime`, ...). The crate's own code imports through the layers' paths.
pub use compile::{check, raw, rhai_front, yaml};
pub use run as runtime;
pub use run::{blend, launch, suite as testing, targets as trajectory};
pub use script::state;

pub use check::check_mission;
pub use compile::{compile, Diagnostic, MissionError, Severity};
pub use operator::{OperatorInput, OperatorScript, OperatorSource, SharedOperator};
pub use script::{ScriptError, ScriptHost, ScriptLimits, Slot};
pub use spec::*;
pub use state::StateView;
pub use trajectory::{EntryState, TargetError, TargetSample, TargetSampler};
