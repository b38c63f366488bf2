//! Does the selection the controller uses choose as the reference selection (the exhaustive
//! Eq. (20)–(21) argmax with the reference SVD kernels, `ModeSelector::reference`) over every
//! selection of a door mission, on each named door of the family and on doors drawn from it?
//!
//! ```sh
//! cargo run --release --example selection_agreement -- [--mission missions/door_pass.yaml]
//!     [--drawn 0] [--seed 1]
//! ```
//!
//! Each door: one simulated run of the mission with that world, every selection recorded
//! (`selection::record_requests`) and replayed with both selectors (`perf::agreement`). The
//! drawn doors are cases `0..N` of the family sweep `missions/sweeps/door_family.yaml` with the
//! given seed (its mission, robot and door; `--mission` applies to the named doors). One line
//! per door, then the totals: the largest difference of a candidate's `J` relative to its own
//! `J` and relative to the chosen `J`, and the smallest relative margin between the chosen and
//! the next best candidate (how near a choice came to a tie).

use std::path::{Path, PathBuf};

use serpens::control::selection::{record_requests, SelectionRequest};
use serpens::control::ControlParams;
use serpens::kinematics::Geometry;
use serpens::mission::launch::{run_loaded_in_sim, RunOptions, SimRun};
use serpens::mission::Mission;
use serpens::perf::{agreement, mission_selections, Agreement};
use serpens::robot::Robot;
use serpens::sweep::{case, Sweep};

const NAMED: [&str; 6] = ["paper", "narrow", "wide", "high_knob", "mirrored", "stiff"];

fn parse() -> Result<(PathBuf, u64, u64), String> {
    let (mut mission, mut drawn, mut seed) = (PathBuf::from("missions/door_pass.yaml"), 0, 1);
    let mut it = std::env::args().skip(1);
    while let Some(flag) = it.next() {
        let value = it.next().ok_or(format!("{flag} needs a value"))?;
        let number = |v: &str| v.parse::<u64>().map_err(|e| format!("{flag} {v}: {e}"));
        match flag.as_str() {
            "--mission" => mission = PathBuf::from(value),
            "--drawn" => drawn = number(&value)?,
            "--seed" => seed = number(&value)?,
            _ => return Err(format!("unknown option {flag}")),
        }
    }
    Ok((mission, drawn, seed))
}

fn main() -> Result<(), Box<dyn std::error::Error>> {
    let (mission, drawn, seed) = parse()?;
    let spec = Mission::load(&mission)?;
    let robot = Robot::load(&spec.robot_path)?;
    let g = Geometry::of(&robot);
    let params = ControlParams::default();
    let mut runs: Vec<(String, Vec<SelectionRequest>, String)> = Vec::new();
    for name in NAMED {
        let opts = SimRun {
            run: RunOptions {
                world: Some(PathBuf::from(format!("missions/worlds/{name}_door.yaml"))),
                ..Default::default()
            },
            ..SimRun::default()
        };
        let (requests, outcome) = mission_selections(&mission, &opts)?;
        runs.push((name.to_string(), requests, outcome));
    }
    if drawn > 0 {
        let (mut sweep, trees) = Sweep::load(Path::new("missions/sweeps/door_family.yaml"))?;
        sweep.seed = seed;
        for i in 0..drawn {
            let (mission, robot, world) = case::load_case(&sweep, &trees, i)?;
            let (run, requests) = record_requests(|| {
                run_loaded_in_sim(&mission, robot, world, &SimRun::default(), &mut |_| {})
            });
            runs.push((format!("drawn {i}"), requests, run?.outcome));
        }
    }
    let mut total = Agreement::default();
    for (name, requests, outcome) in &runs {
        let a = agreement(&g, requests, &params);
        println!(
            "{name:>10}: {outcome:<8} {:3} selections, {} chosen differently, {} exclusions \
             differing, largest relative J difference {:.1e} ({:.1e} of the chosen J), \
             smallest margin {}",
            a.selections,
            a.chosen_differently,
            a.exclusions_differing,
            a.max_relative_j_difference,
            a.max_j_difference_of_chosen,
            margin(&a)
        );
        total.add(&a);
    }
    println!(
        "{} doors: {} selections, {} chosen differently, {} exclusions differing, largest \
         relative J difference {:.1e} ({:.1e} of the chosen J), smallest margin {}",
        runs.len(),
        total.selections,
        total.chosen_differently,
        total.exclusions_differing,
        total.max_relative_j_difference,
        total.max_j_difference_of_chosen,
        margin(&total)
    );
    Ok(())
}

/// The smallest relative margin between the chosen and the next best candidate.
fn margin(a: &Agreement) -> String {
    a.min_relative_margin
        .map_or("none".to_string(), |m| format!("{m:.1e}"))
}
