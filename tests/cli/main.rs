//! Integration tests, area `cli`: The `serpens` command line as scripts use it: `model`, `run`/`test`, `check`, run-time
//! diagnostics, the field validation of every file format, `export --mcap` and the report's figures.
//!
//! The integration tests are a few binaries, one per area (`tests/<area>/main.rs` with one module
//! file per topic), so that `cargo test` links the crate a few times instead of once per file:
//! `tests/sim/` (the simulator), `tests/mission/` (missions through the library),
//! `tests/dynamixel/` (the servo bus), `tests/cli/` (the command line). Separate binaries only
//! where a test needs the process to itself: `control_allocation.rs` (its own global allocator),
//! `report_browser.rs` (a headless browser) and `cli_operator.rs` (pseudo-terminals and a child
//! process in raw mode).
//!
//! To add a test: put it in a new file `tests/<area>/<topic>.rs` and add `mod <topic>;` below
//! (a file of its own at the top of `tests/` is a binary of its own). Shared helpers are in
//! `tests/common/mod.rs`; a topic file reaches them with `use crate::common;`.
//! Run one topic with `cargo test --test cli <topic>::`.

#[path = "../common/mod.rs"]
mod common;

mod check;
mod closed_stdout;
mod export_mcap;
mod figures;
mod first_hour;
mod live;
mod model;
mod preview;
mod progress;
mod run;
mod run_diagnostics;
mod schemas;
mod validation_fields;
