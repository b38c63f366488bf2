//! A sweep on a real Slurm cluster: planned as a job array, submitted, collected, and compared
//! with the local run of the same sweep (identical results apart from wall times). A case
//! whose result is lost is listed by `collect` and planned again by `plan --missing`.
//!
//! Needs a cluster that answers `sinfo` with an idle node (`.ci/slurm-up` starts one on this
//! machine). Without Slurm the test prints SKIPPED, unless `SERPENS_REQUIRE_SLURM=1` (CI).

use crate::common;

use std::path::Path;
use std::process::{Command, Output};
use std::time::{Duration, Instant};

const SWEEP: &str = "tests/sweeps/short.yaml";

fn serpens(args: &[&str]) -> Output {
    Command::new(env!("CARGO_BIN_EXE_serpens"))
        .args(args)
        .current_dir(common::root())
        .output()
        .expect("serpens runs")
}

fn cluster_up() -> bool {
    Command::new("sinfo")
        .args(["-h", "-o", "%t"])
        .output()
        .is_ok_and(|o| {
            o.status.success()
                && String::from_utf8_lossy(&o.stdout)
                    .lines()
                    .any(|l| matches!(l.trim(), "idle" | "mix" | "alloc"))
        })
}

fn without_wall_time(csv: &str) -> Vec<String> {
    csv.lines()
        .map(|l| l.rsplit_once(',').map_or(l, |(a, _)| a).to_string())
        .collect()
}

fn read(p: &Path) -> String {
    std::fs::read_to_string(p).unwrap_or_else(|e| panic!("{}: {e}", p.display()))
}

/// Waits until none of the jobs is queued or running.
fn wait_for(jobs: &[&str], limit: Duration) {
    let start = Instant::now();
    loop {
        let o = Command::new("squeue")
            .args(["-h", "-o", "%i", "-j", &jobs.join(",")])
            .output()
            .expect("squeue");
        if String::from_utf8_lossy(&o.stdout).trim().is_empty() {
            return;
        }
        assert!(
            start.elapsed() < limit,
            "the jobs did not end within {limit:?}"
        );
        std::thread::sleep(Duration::from_millis(500));
    }
}

#[test]
fn a_sweep_on_slurm_gives_the_local_results() {
    if !cluster_up() {
        if std::env::var("SERPENS_REQUIRE_SLURM").as_deref() == Ok("1") {
            panic!("SERPENS_REQUIRE_SLURM=1 but no Slurm cluster answers (run .ci/slurm-up)");
        }
        eprintln!("SKIPPED sweep slurm: no Slurm cluster (see .ci/slurm-up)");
        return;
    }
    let local = common::out_dir("slurm", "local");
    let o = serpens(&[
        "sweep",
        "run",
        SWEEP,
        "--out",
        local.to_str().unwrap(),
        "--jobs",
        "2",
    ]);
    assert!(o.status.success(), "{}", common::text(&o));

    let dir = common::out_dir("slurm", "cluster");
    let d = dir.to_str().unwrap();
    let o = serpens(&[
        "sweep",
        "plan",
        SWEEP,
        "--out",
        d,
        "--slurm",
        "--array-max",
        "2",
        "--time",
        "00:05:00",
        "--submit",
    ]);
    assert!(o.status.success(), "{}", common::text(&o));
    let out = String::from_utf8_lossy(&o.stdout).to_string();
    let ids: Vec<&str> = out
        .lines()
        .find_map(|l| l.strip_prefix("submitted: array job "))
        .map(|l| l.split(", collect job ").collect())
        .unwrap_or_else(|| panic!("no job ids in: {out}"));
    assert_eq!(ids.len(), 2, "{out}");
    let script = read(&dir.join("slurm/array.sbatch"));
    assert!(script.contains("#SBATCH --array=0-5%2"), "{script}");
    wait_for(&ids, Duration::from_secs(300));
    let collected = dir.join("slurm/collect.out");
    assert!(
        read(&collected).contains("6 cases:"),
        "collect job output: {}",
        read(&collected)
    );
    assert_eq!(
        without_wall_time(&read(&local.join("results.csv"))),
        without_wall_time(&read(&dir.join("results.csv")))
    );
    // The cases.jsonl lines agree too, apart from the wall time.
    let strip = |text: String| -> Vec<serde_json::Value> {
        text.lines()
            .map(|l| {
                let mut v: serde_json::Value = serde_json::from_str(l).expect("json");
                v["wall_s"] = serde_json::Value::Null;
                v
            })
            .collect()
    };
    assert_eq!(
        strip(read(&local.join("cases.jsonl"))),
        strip(read(&dir.join("cases.jsonl")))
    );

    // A lost result: `collect` lists it, `plan --missing` plans just that case.
    std::fs::remove_file(dir.join("results/000004.json")).expect("remove");
    let o = serpens(&["sweep", "collect", d]);
    assert_eq!(o.status.code(), Some(1), "{}", common::text(&o));
    assert!(
        common::text(&o).contains("did not run: 4"),
        "{}",
        common::text(&o)
    );
    let o = serpens(&[
        "sweep",
        "plan",
        SWEEP,
        "--out",
        d,
        "--slurm",
        "--missing",
        "--submit",
    ]);
    assert!(o.status.success(), "{}", common::text(&o));
    assert!(read(&dir.join("slurm/array.sbatch")).contains("#SBATCH --array=4\n"));
    let out = String::from_utf8_lossy(&o.stdout).to_string();
    let ids: Vec<&str> = out
        .lines()
        .find_map(|l| l.strip_prefix("submitted: array job "))
        .map(|l| l.split(", collect job ").collect())
        .unwrap_or_else(|| panic!("no job ids in: {out}"));
    wait_for(&ids, Duration::from_secs(120));
    assert_eq!(
        without_wall_time(&read(&local.join("results.csv"))),
        without_wall_time(&read(&dir.join("results.csv")))
    );
    let _ = std::fs::remove_dir_all(&local);
    let _ = std::fs::remove_dir_all(&dir);
}
