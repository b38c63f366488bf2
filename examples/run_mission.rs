//! Run a mission on the simulator from Rust and read its summary and telemetry.
//!
//! `cargo run --example run_mission [MISSION] [OUT_DIR]` (default: `missions/tail_transport.yaml`,
//! a folder in the system's temp directory).

use std::path::PathBuf;

use serpens::mission::launch::{run_in_sim, RunOptions, SimRun};
use serpens::mission::runtime::Progress;
use serpens::telemetry::Telemetry;

fn main() -> Result<(), Box<dyn std::error::Error>> {
    let mut args = std::env::args().skip(1);
    let mission = PathBuf::from(
        args.next()
            .unwrap_or_else(|| "missions/tail_transport.yaml".into()),
    );
    let out = args
        .next()
        .map(PathBuf::from)
        .unwrap_or_else(|| std::env::temp_dir().join("serpens-run-mission"));
    let opts = SimRun::from(RunOptions {
        out_dir: Some(out.clone()),
        ..Default::default()
    });
    // Progress arrives as the mission runs: phase entries and the end.
    let mut progress = |p: &Progress| match p {
        Progress::PhaseEntered { name, t_s } => println!("[{t_s:6.1} s] phase {name}"),
        Progress::Event { t_s, message } => println!("[{t_s:6.1} s] {message}"),
    };
    let (m, summary) = run_in_sim(&mission, &opts, &mut progress)?;

    println!(
        "mission {}: {} ({}) after {:.1} s",
        m.name, summary.outcome, summary.reason, summary.duration_s
    );
    for p in &summary.phases {
        println!(
            "  {:<12} {:6.1} s … {:6.1} s  {}",
            p.name, p.start_s, p.end_s, p.exit
        );
    }
    println!(
        "mode switches {}, min V2 {:.3e}, min V3 {:.3e}, collisions {}",
        summary.mode_switches, summary.min_v2, summary.min_v3, summary.collisions
    );

    // The telemetry: a header, one line per control cycle, the summary.
    let t = Telemetry::read(&out.join("telemetry.jsonl"))?;
    if let (Some(first), Some(last)) = (t.ticks.first(), t.ticks.last()) {
        let d = |a: [f64; 3], b: [f64; 3]| ((a[0] - b[0]).powi(2) + (a[1] - b[1]).powi(2)).sqrt();
        println!(
            "{} ticks of {} s; the tail moved {:.3} m",
            t.ticks.len(),
            t.header.t_s,
            d(first.estimate.tail, last.estimate.tail)
        );
    }
    println!("report: {}", out.join("report.html").display());
    Ok(())
}
