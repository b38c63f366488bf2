//! What a new user sees first: `log()` lines on the terminal with the mission time, `--quiet`,
//! honest summaries (V2/V3 "not evaluated", no door verdict without a door), `serpens test` on a
//! folder of mixed files, the stdlib found from anywhere, and string concatenation in scripts.

use crate::common;
use common::{root, text};

use std::path::{Path, PathBuf};
use std::process::{Command, Output};

fn serpens_in(dir: &Path, args: &[&str]) -> Output {
    Command::new(env!("CARGO_BIN_EXE_serpens"))
        .current_dir(dir)
        .env_remove("SERPENS_STDLIB")
        .args(args)
        .output()
        .expect("serpens runs")
}

/// A folder with `m.yaml`: hold for 0.3 s, logging in `on_enter` what `body` builds.
/// `NAME.yaml` in `dir` checks clean and runs until the time limit `limit_s` (or passes
/// before it): nothing aborts it. Its output goes to `dir/out-TEMPLATE`.
fn checks_and_runs(dir: &Path, name: &str, limit_s: &str, template: &str) {
    let file = format!("{name}.yaml");
    let o = serpens_in(dir, &["check", &file]);
    assert_eq!(o.status.code(), Some(0), "{template}: {}", text(&o));
    let out = dir.join(format!("out-{template}"));
    let args = [
        "run",
        &file,
        "--time-limit-s",
        limit_s,
        "--out",
        out.to_str().unwrap(),
    ];
    let o = serpens_in(dir, &args);
    let stdout = String::from_utf8_lossy(&o.stdout);
    assert!(
        stdout.contains(&format!(
            "outcome: failed (time limit of {limit_s} s reached)"
        )) || stdout.contains("outcome: passed"),
        "{template} in {}: {}",
        dir.display(),
        text(&o)
    );
}

fn hold_mission(name: &str, stdlib: &str, body: &str) -> PathBuf {
    let dir = common::out_dir("cli-first-hour", name);
    std::fs::create_dir_all(&dir).unwrap();
    let robot = root().join("missions/robots/paper_snake15.yaml");
    let world = root().join("missions/worlds/open_floor.yaml");
    let text = format!(
        "name: {name}\nrobot: {}\nworld: {}\nstdlib: [{stdlib}]\nphases:\n  - name: wait\n    controller: hold\n    on_enter: '{body}'\n    transitions:\n      - {{ timeout_s: 0.3, next: done }}\n",
        robot.display(),
        world.display()
    );
    std::fs::write(dir.join("m.yaml"), text).unwrap();
    dir
}

#[test]
fn log_lines_reach_the_terminal_with_the_mission_time_unless_quiet() {
    let dir = hold_mission(
        "log",
        "",
        r#"log("gap " + 0.65 + " m, " + 3 + " tries, ok " + true); log(2 + " s, " + 1.5 + "x, " + false + "!")"#,
    );
    let out = dir.join("out");
    let o = serpens_in(&dir, &["run", "m.yaml", "--out", out.to_str().unwrap()]);
    assert_eq!(o.status.code(), Some(0), "{}", text(&o));
    let stdout = String::from_utf8_lossy(&o.stdout);
    assert!(
        stdout.contains("[    0.0 s] log: gap 0.65 m, 3 tries, ok true\n"),
        "{}",
        text(&o)
    );
    assert!(
        stdout.contains("[    0.0 s] log: 2 s, 1.5x, false!\n"),
        "{}",
        text(&o)
    );
    let o = serpens_in(
        &dir,
        &["run", "m.yaml", "--quiet", "--out", out.to_str().unwrap()],
    );
    assert_eq!(o.status.code(), Some(0), "{}", text(&o));
    assert_eq!(
        String::from_utf8_lossy(&o.stdout),
        "outcome: passed (mission done)\n",
        "{}",
        text(&o)
    );
}

#[test]
fn a_run_without_a_model_phase_or_a_door_says_so() {
    let dir = hold_mission("honest", "", r#"log("x")"#);
    let out = dir.join("out");
    let json = dir.join("summary.json");
    let o = serpens_in(
        &dir,
        &[
            "run",
            "m.yaml",
            "--out",
            out.to_str().unwrap(),
            "--summary-json",
            json.to_str().unwrap(),
        ],
    );
    assert_eq!(o.status.code(), Some(0), "{}", text(&o));
    let stdout = String::from_utf8_lossy(&o.stdout);
    assert!(stdout.contains("min V2, V3: not evaluated"), "{stdout}");
    assert!(!stdout.contains("min V2: 0"), "{stdout}");
    assert!(!stdout.contains("through the door"), "{stdout}");
    let s: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(&json).unwrap()).unwrap();
    assert_eq!(s["v_evaluated"], false, "{s}");
    assert!(s["min_v2"].is_number() && s["min_v3"].is_number(), "{s}");
    assert!(s["sim_passed"].is_null(), "{s}");
    let report = std::fs::read_to_string(out.join("report.html")).unwrap();
    assert!(report.contains("not evaluated"), "the report says so too");
}

#[test]
fn test_runs_missions_and_skips_what_is_not_one() {
    let dir = hold_mission("suite", "", r#"log("x")"#);
    std::fs::copy(
        root().join("missions/worlds/open_floor.yaml"),
        dir.join("floor.yaml"),
    )
    .unwrap();
    std::fs::copy(
        root().join("missions/robots/paper_snake15.yaml"),
        dir.join("snake.yaml"),
    )
    .unwrap();
    std::fs::write(dir.join("lib.rhai"), "fn twice(x) { 2 * x }\n").unwrap();
    let o = serpens_in(&dir, &["test", "."]);
    assert_eq!(o.status.code(), Some(0), "{}", text(&o));
    let stdout = String::from_utf8_lossy(&o.stdout);
    assert!(stdout.contains("ok   ./m.yaml"), "{stdout}");
    assert!(
        stdout.ends_with("1 passed, 0 failed (3 file(s) that are not missions skipped)\n"),
        "{stdout}"
    );
    let o = serpens_in(&dir, &["test", "floor.yaml"]);
    assert_eq!(o.status.code(), Some(0), "{}", text(&o));
    let stdout = String::from_utf8_lossy(&o.stdout);
    assert!(stdout.contains("skip floor.yaml: a world file"), "{stdout}");
    // `-v` shows the mission's phases and log lines with their time.
    let o = serpens_in(&dir, &["test", "-v", "m.yaml"]);
    let stdout = String::from_utf8_lossy(&o.stdout);
    assert!(stdout.contains("[    0.0 s] log: x"), "{stdout}");
    assert!(stdout.contains("[    0.0 s] phase wait"), "{stdout}");
}

#[test]
fn the_shipped_stdlib_is_found_past_an_empty_stdlib_folder_and_can_be_overridden() {
    let dir = hold_mission("stdlib", "units", r#"log("cm " + cm(5))"#);
    std::fs::create_dir_all(dir.join("stdlib")).unwrap();
    let o = serpens_in(&dir, &["check", "m.yaml"]);
    assert_eq!(o.status.code(), Some(0), "{}", text(&o));
    let out = dir.join("out");
    let o = serpens_in(&dir, &["run", "m.yaml", "--out", out.to_str().unwrap()]);
    assert!(
        String::from_utf8_lossy(&o.stdout).contains("log: cm 0.05\n"),
        "{}",
        text(&o)
    );
    // A folder named by SERPENS_STDLIB comes first.
    let own = dir.join("own");
    std::fs::create_dir_all(&own).unwrap();
    std::fs::write(own.join("units.rhai"), "fn cm(x) { 100.0 }\n").unwrap();
    let o = Command::new(env!("CARGO_BIN_EXE_serpens"))
        .current_dir(&dir)
        .env("SERPENS_STDLIB", &own)
        .args(["run", "m.yaml", "--out", out.to_str().unwrap()])
        .output()
        .unwrap();
    assert!(
        String::from_utf8_lossy(&o.stdout).contains("log: cm 100.0\n"),
        "{}",
        text(&o)
    );
    // An unknown module is an error at check, naming where it was looked for.
    std::fs::write(
        dir.join("m.yaml"),
        std::fs::read_to_string(dir.join("m.yaml"))
            .unwrap()
            .replace("[units]", "[unitz]"),
    )
    .unwrap();
    let o = serpens_in(&dir, &["check", "m.yaml"]);
    assert_eq!(o.status.code(), Some(2), "{}", text(&o));
    assert!(
        String::from_utf8_lossy(&o.stderr).contains("no stdlib module `unitz`"),
        "{}",
        text(&o)
    );
}

#[test]
fn every_template_checks_and_runs() {
    let dir = common::out_dir("cli-first-hour", "new");
    std::fs::create_dir_all(&dir).unwrap();
    // A mission folder inside the shipped tree (so paths climb to missions/ and schemas/)…
    let inside = root()
        .join("target")
        .join(format!("new-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&inside);
    std::fs::create_dir_all(&inside).unwrap();
    for (where_, limit_s) in [(&dir, "1.5"), (&inside, "1.5")] {
        for t in ["door", "head", "transport", "blank"] {
            let name = format!("my_{t}");
            let o = serpens_in(where_, &["new", t, &name]);
            assert_eq!(o.status.code(), Some(0), "{t}: {}", text(&o));
            let file = where_.join(format!("{name}.yaml"));
            let body = std::fs::read_to_string(&file).unwrap();
            let first = body.lines().next().unwrap();
            assert!(
                first.starts_with("# yaml-language-server: $schema="),
                "{first}"
            );
            assert!(first.ends_with("mission.schema.json"), "{first}");
            assert!(!body.contains("{{"), "{t}: a placeholder is left: {body}");
            checks_and_runs(where_, &name, limit_s, t);
            // Writing the same name again does not overwrite it.
            let o = serpens_in(where_, &["new", t, &name]);
            assert_eq!(o.status.code(), Some(2), "{t}: {}", text(&o));
        }
    }
    // Outside the tree the paths lead to the tree the binary was built from.
    let blank = std::fs::read_to_string(dir.join("my_blank.yaml")).unwrap();
    let robot = blank
        .lines()
        .find_map(|l| l.strip_prefix("robot: "))
        .and_then(|r| r.split_whitespace().next())
        .unwrap();
    assert_eq!(
        dir.join(robot).canonicalize().unwrap(),
        root()
            .join("missions/robots/paper_snake15.yaml")
            .canonicalize()
            .unwrap()
    );
    let head = std::fs::read_to_string(inside.join("my_head.yaml")).unwrap();
    assert!(
        head.contains("robot: ../../missions/robots/paper_snake15.yaml"),
        "{head}"
    );
    let _ = std::fs::remove_dir_all(&inside);
}

/// Where no shipped tree is found (an installed binary whose source tree is gone), `new` writes
/// copies of the robot, the worlds and the mission schema next to the mission, refers to them
/// by those relative paths, and the mission passes `check` and runs.
#[test]
fn without_the_shipped_tree_new_writes_copies_that_check_and_run() {
    let dir = common::out_dir("cli-first-hour", "new-copies");
    std::fs::create_dir_all(&dir).unwrap();
    for t in serpens::new::TEMPLATES {
        let name = format!("my_{t}");
        let file = serpens::new::write_mission_with(t, &name, &dir, None).expect("written");
        assert_eq!(file, dir.join(format!("{name}.yaml")));
        let body = std::fs::read_to_string(&file).unwrap();
        assert_eq!(
            body.lines().next(),
            Some("# yaml-language-server: $schema=mission.schema.json"),
            "{t}"
        );
        let robot = body
            .lines()
            .find_map(|l| l.strip_prefix("robot: "))
            .and_then(|r| r.split_whitespace().next());
        assert_eq!(robot, Some("robots/paper_snake15.yaml"), "{t}: {body}");
        let world = body
            .lines()
            .find_map(|l| l.strip_prefix("world: "))
            .and_then(|r| r.split_whitespace().next());
        if let Some(w) = world {
            assert!(w.starts_with("worlds/"), "{t}: {w}");
            assert!(dir.join(w).is_file(), "{t}: {w}");
        }
        checks_and_runs(&dir, &name, "1.5", t);
    }
    // The copies are the shipped files, byte for byte; the schema is the committed one.
    for (copy, shipped) in [
        (
            "robots/paper_snake15.yaml",
            "missions/robots/paper_snake15.yaml",
        ),
        ("worlds/open_floor.yaml", "missions/worlds/open_floor.yaml"),
        ("worlds/paper_door.yaml", "missions/worlds/paper_door.yaml"),
        ("mission.schema.json", "schemas/mission.schema.json"),
    ] {
        assert_eq!(
            std::fs::read(dir.join(copy)).unwrap_or_default(),
            std::fs::read(root().join(shipped)).unwrap(),
            "{copy}"
        );
    }
    let _ = std::fs::remove_dir_all(&dir);
}
