//! `serpens sweep` from the command line: the sweep file's errors at file:line:col, the same
//! results whatever `--jobs`, resuming, which telemetry is kept, and the report's contents.

use crate::common;

use std::path::{Path, PathBuf};
use std::process::{Command, Output};

const SWEEP: &str = "tests/sweeps/short.yaml";

fn serpens(args: &[&str]) -> Output {
    Command::new(env!("CARGO_BIN_EXE_serpens"))
        .args(args)
        .current_dir(common::root())
        .output()
        .expect("serpens runs")
}

fn run_sweep(out: &Path, extra: &[&str]) -> Output {
    let o = serpens(
        &[
            &["sweep", "run", SWEEP, "--out", out.to_str().expect("utf-8")],
            extra,
        ]
        .concat(),
    );
    assert!(o.status.success(), "{}", common::text(&o));
    o
}

/// `results.csv` without its `wall_s` column (the last).
fn without_wall_time(csv: &str) -> Vec<String> {
    csv.lines()
        .map(|l| l.rsplit_once(',').map_or(l, |(a, _)| a).to_string())
        .collect()
}

fn read(p: PathBuf) -> String {
    std::fs::read_to_string(&p).unwrap_or_else(|e| panic!("{}: {e}", p.display()))
}

#[test]
fn one_job_and_two_jobs_give_the_same_results() {
    let a = common::out_dir("sweep", "jobs1");
    let b = common::out_dir("sweep", "jobs2");
    run_sweep(&a, &["--jobs", "1"]);
    run_sweep(&b, &["--jobs", "2"]);
    let (ca, cb) = (read(a.join("results.csv")), read(b.join("results.csv")));
    assert_eq!(without_wall_time(&ca), without_wall_time(&cb));
    // Six cases: the small input limit fails, the negative gain is invalid, the rest pass.
    let rows: Vec<Vec<String>> = ca
        .lines()
        .skip(1)
        .map(|l| l.split(',').map(str::to_string).collect())
        .collect();
    assert_eq!(rows.len(), 6, "{ca}");
    for r in &rows {
        let (u_lim, k_p, status) = (r[3].as_str(), r[4].as_str(), r[1].as_str());
        let want = match (u_lim, k_p) {
            (_, "-1.0") => "invalid",
            ("0.02", _) => "failed",
            _ => "passed",
        };
        assert_eq!(status, want, "{r:?}");
        // The derived start follows the drawn shift.
        let shift: f64 = r[5].parse().expect("shift");
        let (x, y): (f64, f64) = (r[6].parse().expect("x"), r[7].parse().expect("y"));
        assert!(
            (-0.1..=0.1).contains(&shift) && x == shift && y == 2.0 * shift,
            "{r:?}"
        );
    }
    assert_eq!(read(a.join("cases.jsonl")).lines().count(), 6);
    let _ = std::fs::remove_dir_all(&a);
    let _ = std::fs::remove_dir_all(&b);
}

#[test]
fn an_interrupted_sweep_resumes_and_keeps_what_was_asked() {
    let d = common::out_dir("sweep", "resume");
    run_sweep(&d, &["--jobs", "2"]);
    let first = read(d.join("results.csv"));
    let results = d.join("results");
    // Failed and invalid cases keep their telemetry (if they ran), passed ones do not.
    let cases = read(d.join("cases.jsonl"));
    for line in cases.lines() {
        let v: serde_json::Value = serde_json::from_str(line).expect("json");
        let kept = v["telemetry"].as_str();
        match v["status"].as_str() {
            Some("failed") => {
                let t = kept.expect("a failed case keeps its telemetry");
                assert!(d.join(t).is_file() && d.join(t).with_file_name("report.html").is_file());
            }
            Some("passed") => assert!(kept.is_none(), "{line}"),
            _ => {}
        }
    }
    // Remove two results as if the run had stopped before them: only those run again.
    let older = std::fs::metadata(results.join("000000.json"))
        .and_then(|m| m.modified())
        .expect("mtime");
    for i in [3, 5] {
        std::fs::remove_file(results.join(format!("{i:06}.json"))).expect("remove");
    }
    std::thread::sleep(std::time::Duration::from_millis(20));
    run_sweep(&d, &["--jobs", "1", "--keep-passed"]);
    let again = std::fs::metadata(results.join("000000.json"))
        .and_then(|m| m.modified())
        .expect("mtime");
    assert_eq!(older, again, "a case already done ran again");
    assert_eq!(
        without_wall_time(&first),
        without_wall_time(&read(d.join("results.csv")))
    );
    // Case 3 passed and ran again with --keep-passed: its telemetry is kept now.
    assert!(d.join("runs/000003/telemetry.jsonl").is_file());
    // Another seed in the same folder is refused.
    let o = serpens(&[
        "sweep",
        "run",
        SWEEP,
        "--out",
        d.to_str().unwrap(),
        "--seed",
        "4",
    ]);
    assert_eq!(o.status.code(), Some(1), "{}", common::text(&o));
    assert!(
        common::text(&o).contains("another sweep"),
        "{}",
        common::text(&o)
    );
    let _ = std::fs::remove_dir_all(&d);
}

fn sweep_error(name: &str, text: &str) -> String {
    let dir = common::out_dir("sweep", name);
    std::fs::create_dir_all(&dir).expect("dir");
    let file = dir.join("s.yaml");
    let mission = common::root().join("tests/missions/sweep_short.yaml");
    std::fs::write(&file, format!("mission: {}\n{text}", mission.display())).expect("write");
    let o = serpens(&[
        "sweep",
        "run",
        file.to_str().unwrap(),
        "--out",
        dir.join("out").to_str().unwrap(),
    ]);
    assert_eq!(o.status.code(), Some(2), "{}", common::text(&o));
    let _ = std::fs::remove_dir_all(&dir);
    String::from_utf8_lossy(&o.stderr).to_string()
}

#[test]
fn sweep_file_errors_name_file_line_and_column() {
    // (folder, sweep file body after its `mission:` line, what the error must contain).
    let cases: [(&str, &str, &[&str]); 10] = [
        (
            "unknown",
            "samples: 2\nvary:\n  - field: params.u_lim\n    valuse: [1.0]\n",
            &["s.yaml:5:5:", "valuse"],
        ),
        ("backend", "backend: warp\n", &["s.yaml:2:1:", "unknown backend `warp`"]),
        // The world of this mission has no door; the range is the wrong way round.
        (
            "field",
            "vary:\n  - field: door.knob.height_m\n    values: [0.2]\n  - field: params.u_lim\n    uniform: [2.0, 1.0]\n",
            &["s.yaml:3:5:", "no field `door`", "s.yaml:6:5:", "lo ≤ hi"],
        ),
        (
            "samples",
            "vary:\n  - field: params.u_lim\n    normal: { mean: 1.0, sd: 0.1 }\n",
            &["s.yaml:3:3:", "samples: N"],
        ),
        (
            "expr",
            "derive:\n  - { field: params.u_lim, expr: \"1.0 +\" }\n",
            &["s.yaml:3:28:", "Rhai"],
        ),
        // The physics solver's settings: for the physics backend only, each in range.
        (
            "physics-kinematic",
            "physics: { step_s: 0.0025 }\n",
            &["s.yaml:2:1:", "needs `backend: physics`"],
        ),
        (
            "physics-step",
            "backend: physics\nphysics:\n  solver_iterations: 8\n  step_s: 0.5\n",
            &["s.yaml:5:3:", "0.5"],
        ),
        (
            "physics-field",
            "backend: physics\nphysics: { step: 0.01 }\n",
            &["s.yaml:3:", "step"],
        ),
        (
            "physics-axles",
            "backend: physics\nphysics: { wheel_axles: hinged }\n",
            &["s.yaml:3:", "hinged", "impulse"],
        ),
        (
            "physics-pgs",
            "backend: physics\nphysics:\n  pgs_iterations: 0\n",
            &["s.yaml:4:3:", "got 0"],
        ),
    ];
    for (name, body, expected) in cases {
        let e = sweep_error(name, body);
        for part in expected {
            assert!(e.contains(part), "{name}: no `{part}` in {e}");
        }
    }
}

/// Writes `dir/s.yaml`, the trivial mission with `body` (the sweep file after its `mission:`
/// line), and runs it into `dir/out` with `--keep-passed`.
fn run_trivial_sweep(dir: &Path, body: &str) -> Output {
    let mission = common::root().join("tests/missions/sweep_trivial.yaml");
    std::fs::create_dir_all(dir).expect("dir");
    let file = dir.join("s.yaml");
    std::fs::write(&file, format!("mission: {}\n{body}", mission.display())).expect("write");
    let out = dir.join("out");
    serpens(&[
        "sweep",
        "run",
        file.to_str().unwrap(),
        "--out",
        out.to_str().unwrap(),
        "--keep-passed",
    ])
}

/// Runs a sweep of the trivial mission in a folder of its own (`body` as for
/// [`run_trivial_sweep`]) and returns its output folder.
fn trivial_sweep(name: &str, body: &str) -> PathBuf {
    let dir = common::out_dir("sweep", name);
    let o = run_trivial_sweep(&dir, body);
    assert!(o.status.success(), "{}", common::text(&o));
    dir.join("out")
}

/// The sweep file body of one physics case of the trivial mission, with `physics` (a
/// `physics:` section, or nothing).
fn one_physics_case(physics: &str) -> String {
    format!(
        "backend: physics\n{physics}samples: 1\nvary:\n  - field: params.k_v\n    values: [1.0]\n"
    )
}

/// The truth of that case's run.
fn physics_case_truth(name: &str, physics: &str) -> Vec<String> {
    let out = trivial_sweep(name, &one_physics_case(physics));
    let telemetry = read(out.join("runs/000000/telemetry.jsonl"));
    telemetry
        .lines()
        .filter_map(|l| serde_json::from_str::<serde_json::Value>(l).ok())
        .filter(|v| v["type"] == "tick")
        .map(|v| v["truth"].to_string())
        .collect()
}

#[test]
fn a_sweep_folder_is_not_resumed_with_another_physics_solver() {
    let dir = common::out_dir("sweep", "solver-resume");
    let _ = std::fs::remove_dir_all(dir.join("out"));
    let run = |physics: &str| run_trivial_sweep(&dir, &one_physics_case(physics));
    assert!(run("").status.success());
    // The default written out is the same solver: the folder resumes (nothing left to run).
    let same = run("physics: { step_s: 0.005 }\n");
    assert!(same.status.success(), "{}", common::text(&same));
    let other = run("physics: { step_s: 0.0025 }\n");
    assert!(!other.status.success());
    let text = common::text(&other);
    assert!(
        text.contains("0.005 s, 4 iterations") && text.contains("0.0025 s, 4 iterations"),
        "{text}"
    );
    let axles = run("physics: { wheel_axles: impulse, pgs_iterations: 4 }\n");
    assert!(!axles.status.success());
    let text = common::text(&axles);
    assert!(
        text.contains("1 PGS, multibody wheel axles")
            && text.contains("4 PGS, impulse wheel axles"),
        "{text}"
    );
    let _ = std::fs::remove_dir_all(&dir);
}

#[test]
fn a_physics_sweep_runs_its_cases_with_the_solver_it_sets() {
    let default = physics_case_truth("solver-default", "");
    assert!(!default.is_empty());
    // The default step written out changes nothing; another step changes the truth.
    let same = physics_case_truth(
        "solver-same",
        "physics: { step_s: 0.005, solver_iterations: 4 }\n",
    );
    assert_eq!(same, default);
    let finer = physics_case_truth("solver-finer", "physics: { step_s: 0.0025 }\n");
    assert_ne!(finer, default);
    let iterations = physics_case_truth("solver-iterations", "physics: { solver_iterations: 2 }\n");
    assert_ne!(iterations, default);
    let pgs = physics_case_truth("solver-pgs", "physics: { pgs_iterations: 2 }\n");
    assert_ne!(pgs, default);
    let axles = physics_case_truth(
        "solver-axles",
        "physics: { wheel_axles: impulse, pgs_iterations: 2 }\n",
    );
    assert_ne!(axles, pgs);
}

#[test]
fn a_sweep_runs_its_cases_on_the_backend_it_names() {
    let headers: Vec<String> = ["kinematic", "physics"]
        .iter()
        .map(|backend| {
            let out = trivial_sweep(
                &format!("backend-{backend}"),
                &format!("backend: {backend}\nsamples: 2\nseed: 4\nvary:\n  - field: params.k_v\n    uniform: [0.5, 1.5]\n"),
            );
            let cases = read(out.join("cases.jsonl"));
            assert_eq!(cases.lines().count(), 2);
            let mut kept = Vec::new();
            for line in cases.lines() {
                let v: serde_json::Value = serde_json::from_str(line).expect("json");
                assert_eq!(v["status"], "passed", "{backend}: {line}");
                kept.push(v["telemetry"].as_str().expect("kept telemetry").to_string());
            }
            let telemetry = read(out.join(&kept[0]));
            let header: serde_json::Value =
                serde_json::from_str(telemetry.lines().next().expect("header")).expect("json");
            header["backend"].as_str().expect("backend").to_string()
        })
        .collect();
    assert_eq!(headers, ["sim", "physics"]);
}
