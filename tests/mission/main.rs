//! Integration tests, area `mission`: Missions through the library: loading (both front ends), validation and `check_mission`, the
//! script host, target sampling, the shipped and failing missions run on the simulator, and the
//! layering of `src/`.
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
//! Run one topic with `cargo test --test mission <topic>::`.

#[path = "../common/mod.rs"]
mod common;

mod check;
mod door_family;
mod door_pass;
mod door_robots;
mod entry_frames;
mod estimate;
mod failures;
mod head_circle;
mod joint_moves;
mod layering;
mod load;
mod sampling;
mod scripts;
mod tail_transport;
mod yaml_rhai;
