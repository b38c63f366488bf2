//! Register a native Rust function that a mission's scripts call from Rhai.
//!
//! `tests/missions/native_function.yaml` calls `settle_time_s()` in its `on_enter` hook. The
//! host registers it into the sandbox before the scripts are compiled (`NativeFunctions`) and
//! runs the mission on the simulator (`run_in_sim_with`). Here the value comes from a constant;
//! a real host might read a sensor or a configuration the mission must not open itself.
//!
//! `cargo run --example native_function`

use std::path::Path;

use serpens::mission::launch::{run_in_sim_with, SimRun};
use serpens::mission::script::NativeFunctions;

fn main() -> Result<(), Box<dyn std::error::Error>> {
    let settle_s = 0.8;
    let functions = NativeFunctions::new().with(move |engine: &mut rhai::Engine| {
        engine.register_fn("settle_time_s", move || settle_s);
        // More than one function (and overloads) may be registered in one registrar.
        engine.register_fn("scaled", |x: f64, k: f64| x * k);
    });
    let mission = Path::new("tests/missions/native_function.yaml");
    let (_, summary) = run_in_sim_with(mission, &SimRun::default(), &functions, &mut |_| {})?;
    println!(
        "{}: {} after {:.1} s (settle_time_s() = {settle_s})",
        summary.outcome, summary.reason, summary.duration_s
    );
    // Without the registration the call fails, and the reason says where.
    let (_, without) = run_in_sim_with(
        mission,
        &SimRun::default(),
        &NativeFunctions::default(),
        &mut |_| {},
    )?;
    println!("without it: {} ({})", without.outcome, without.reason);
    Ok(())
}
