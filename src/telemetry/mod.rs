//! Telemetry: the per-tick JSON-lines log (`docs/telemetry.md`) and the mission report.
//!
//! - [`record`]: the schema (version 1).
//! - [`log`]: writing (flushed per line) and reading back.
//! - [`report`]: the self-contained HTML report with plots and a replay.
//! - [`svg`]: small SVG plots written directly.
//! - [`mcap`]: export to MCAP with Foxglove's schemas ([`foxglove`]: the schemas, as JSON).

pub mod foxglove;
pub mod log;
pub mod mcap;
pub mod record;
pub mod report;
pub mod svg;

pub use log::{Telemetry, TelemetryError, TelemetryWriter};
pub use record::{Header, Line, Summary, TickRecord};
