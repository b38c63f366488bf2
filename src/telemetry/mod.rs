//! Telemetry: the per-tick JSON-lines log (`docs/telemetry.md`) and the mission report.
//!
//! - [`record`]: the schema (version 1).
//! - [`log`]: writing (flushed per line) and reading back.
//! - [`report`]: the self-contained HTML report with plots and a replay.
//! - [`svg`]: small SVG plots written directly; [`raster`]: a PNG of one of them.
//! - [`observer`]: what a run shows as it goes gets each tick record ([`progress`]: the bar).
//! - [`mcap`]: export to MCAP with Foxglove's schemas ([`foxglove`]: the schemas, as JSON).

mod finite;
pub mod foxglove;
pub mod live;
pub mod log;
pub mod mcap;
pub mod observer;
pub mod progress;
pub mod raster;
pub mod record;
pub mod report;
mod snapshots;
pub mod svg;

pub use log::{Telemetry, TelemetryError, TelemetryWriter};
pub use observer::{SharedObserver, TickObserver, TickObservers};
pub use record::{Header, Line, Summary, TickRecord};
