//! Measure a door mission on doors drawn from the door family (`serpens::door::family`): the
//! pass rate and the failures by cause.
//!
//! ```sh
//! cargo run --release --example door_family -- [--n 40] [--seed 1] [--first 0] [--jobs 1]
//!     [--mission missions/door_pass.yaml] [--keep DIR]
//! ```
//!
//! Each door is one `serpens run MISSION --world DOOR.yaml` (the world file of the sample, kept
//! in `--keep DIR` if given); a door passes as `Verdict::of` says. One line per door as it ends,
//! then the rate and the causes. Runs are CPU-bound: `--jobs` runs that many at once.

use std::collections::BTreeMap;
use std::path::PathBuf;
use std::sync::atomic::{AtomicU64, Ordering};
use std::sync::Mutex;

use serpens::door::family::{DoorSample, FamilyRanges, Verdict};
use serpens::mission::launch::{run_in_sim, RunOptions, SimRun};

struct Args {
    n: u64,
    seed: u64,
    first: u64,
    jobs: usize,
    mission: PathBuf,
    keep: Option<PathBuf>,
}

fn parse() -> Result<Args, String> {
    let mut a = Args {
        n: 40,
        seed: 1,
        first: 0,
        jobs: 1,
        mission: PathBuf::from("missions/door_pass.yaml"),
        keep: None,
    };
    let mut it = std::env::args().skip(1);
    while let Some(flag) = it.next() {
        let value = it.next().ok_or(format!("{flag} needs a value"))?;
        let number = |v: &str| v.parse::<u64>().map_err(|e| format!("{flag} {v}: {e}"));
        match flag.as_str() {
            "--n" => a.n = number(&value)?,
            "--seed" => a.seed = number(&value)?,
            "--first" => a.first = number(&value)?,
            "--jobs" => a.jobs = number(&value)?.max(1) as usize,
            "--mission" => a.mission = PathBuf::from(value),
            "--keep" => a.keep = Some(PathBuf::from(value)),
            _ => return Err(format!("unknown option {flag}")),
        }
    }
    Ok(a)
}

fn main() -> Result<(), Box<dyn std::error::Error>> {
    let args = parse()?;
    let dir = args.keep.clone().unwrap_or_else(|| {
        std::env::temp_dir().join(format!("serpens-door-family-{}", std::process::id()))
    });
    std::fs::create_dir_all(&dir)?;
    let ranges = FamilyRanges::paper_kind();
    let next = AtomicU64::new(args.first);
    let results = Mutex::new(Vec::new());
    std::thread::scope(|scope| {
        for _ in 0..args.jobs {
            scope.spawn(|| loop {
                let i = next.fetch_add(1, Ordering::Relaxed);
                if i >= args.first + args.n {
                    break;
                }
                let sample = DoorSample::draw(&ranges, args.seed, i);
                let world = dir.join(format!("door_{}_{i}.yaml", args.seed));
                let verdict = match std::fs::write(&world, sample.world_yaml(&format!("door_{i}")))
                {
                    Err(e) => Verdict::Outcome(format!("cannot write {}: {e}", world.display())),
                    Ok(()) => {
                        let opts = SimRun::from(RunOptions {
                            world: Some(world.clone()),
                            ..Default::default()
                        });
                        match run_in_sim(&args.mission, &opts, &mut |_| {}) {
                            Ok((_, s)) => Verdict::of(&s),
                            Err(e) => Verdict::Outcome(format!("did not start: {e}")),
                        }
                    }
                };
                println!("door {i:3}: {:<40} {}", verdict.label(), sample.describe());
                if let Ok(mut r) = results.lock() {
                    r.push((i, sample, verdict));
                }
            });
        }
    });
    let results = results.into_inner().unwrap_or_default();
    let passed = results.iter().filter(|r| r.2 == Verdict::Passed).count();
    let mut causes: BTreeMap<String, Vec<u64>> = BTreeMap::new();
    for (i, _, v) in &results {
        if *v != Verdict::Passed {
            causes.entry(v.label()).or_default().push(*i);
        }
    }
    println!(
        "\n{} of {} doors passed ({:.1} %), seed {}, doors {}..{}",
        passed,
        results.len(),
        100.0 * passed as f64 / results.len().max(1) as f64,
        args.seed,
        args.first,
        args.first + args.n
    );
    for (cause, doors) in &causes {
        println!("  {:3} × {cause}: doors {doors:?}", doors.len());
    }
    if args.keep.is_none() {
        std::fs::remove_dir_all(&dir).ok();
    }
    Ok(())
}
