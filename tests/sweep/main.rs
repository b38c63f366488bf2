//! Integration tests, area `sweep`: `serpens sweep` — the sweep file and its errors, the local
//! run (`--jobs 1` against `--jobs 2`, resuming), the shipped sweeps' cases, and a real Slurm
//! job array against the local run.
//!
//! The integration tests are a few binaries, one per area (`tests/<area>/main.rs` with one module
//! file per topic); see `tests/sim/main.rs` for the list and how to add a test. The sweep report in
//! headless Chromium is `sweep_report_browser.rs`, a binary of its own like `report_browser.rs`.
//! Run one topic with `cargo test --test sweep <topic>::`.

#[path = "../common/mod.rs"]
mod common;

mod cli;
mod shipped;
mod slurm;
