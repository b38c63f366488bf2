//! The Dynamixel Protocol 2.0 backend for chains of XM540-W270-R servos.
//!
//! Layers, bottom up (see `docs/dynamixel.md`):
//! - [`codec`]: the pure packet codec (no I/O).
//! - [`error`]: codec, transport and servo-reported errors, kept apart.
//! - [`transport`]: a serial port with read deadlines from the baud rate.
//! - [`control_table`]: the XM540-W270 control table as data, raw↔physical conversions.
//! - [`bus`]: one exchange at a time (ping, read, write, sync read/write), safe retries.
//! - [`watchdog`]: the Bus Watchdog setting for a control cycle, the per-cycle read block that
//!   reports it, the host's record of its own silences.
//! - [`backend`]: [`DynamixelBackend`], the [`crate::backend::Backend`] trait on the bus.
//! - [`emulator`]: an emulated chain with fault injection, in-process or on a pty.
//! - `cli` (unix): `serpens servo …` and `serpens emulate`.

pub mod backend;
pub mod bus;
#[cfg(unix)]
pub mod cli;
pub mod codec;
pub mod control_table;
pub mod emulator;
pub mod error;
pub mod transport;
pub mod watchdog;

pub use backend::{DynamixelBackend, DynamixelOptions};
pub use watchdog::{watchdog_for_cycle_s, ReadBlock};
