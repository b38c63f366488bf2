//! `serpens check` prints diagnostics and exits with 2 on errors.

use std::path::Path;
use std::process::Command;

fn check(mission: &str) -> (Option<i32>, String) {
    let path = Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("tests/missions")
        .join(mission);
    let out = Command::new(env!("CARGO_BIN_EXE_serpens"))
        .arg("check")
        .arg(&path)
        .output()
        .expect("serpens runs");
    (
        out.status.code(),
        String::from_utf8_lossy(&out.stderr).into_owned(),
    )
}

#[test]
fn check_exit_codes() {
    let (code, err) = check("bad_goto.yaml");
    assert_eq!(code, Some(2), "{err}");
    assert!(
        err.contains("bad_goto.yaml:9:9: transition to unknown phase"),
        "{err}"
    );
    let (code, err) = check("head_circle.yaml");
    assert_eq!(code, Some(0), "{err}");
    assert!(err.is_empty(), "{err}");
}

/// `serpens check` on a copy of `missions/door_pass.yaml` whose robot is `robot_text` (a robot
/// file written next to the shipped ones, so that the mission's relative paths resolve).
fn check_door_mission_with(tag: &str, robot_text: &str) -> (Option<i32>, String) {
    let root = Path::new(env!("CARGO_MANIFEST_DIR"));
    let id = format!(".{tag}-{}", std::process::id());
    let robot = root.join("missions/robots").join(format!("{id}.yaml"));
    let mission = root.join("missions").join(format!("{id}.yaml"));
    std::fs::write(&robot, robot_text).expect("write robot");
    let text = std::fs::read_to_string(root.join("missions/door_pass.yaml")).expect("mission");
    let from = "robot: robots/paper_snake15.yaml";
    assert!(text.contains(from));
    std::fs::write(
        &mission,
        text.replacen(from, &format!("robot: robots/{id}.yaml"), 1),
    )
    .expect("write mission");
    let out = Command::new(env!("CARGO_BIN_EXE_serpens"))
        .arg("check")
        .arg(&mission)
        .output();
    let _ = std::fs::remove_file(&robot);
    let _ = std::fs::remove_file(&mission);
    let out = out.expect("serpens runs");
    (
        out.status.code(),
        String::from_utf8_lossy(&out.stderr).into_owned(),
    )
}

fn shipped_robot(name: &str) -> String {
    let root = Path::new(env!("CARGO_MANIFEST_DIR"));
    std::fs::read_to_string(root.join("missions/robots").join(name)).expect("robot file")
}

/// The door mission runs on a robot without Table 3's mode sets; `snake10_h3` tips with its
/// head part raised, and `check` says so before the start.
#[test]
fn check_warns_that_the_door_start_tips_on_snake10_h3() {
    let (code, err) = check_door_mission_with("h3", &shipped_robot("snake10_h3.yaml"));
    assert_eq!(code, Some(0), "{err}");
    assert!(
        err.contains("warning: the start's contact differs from the mode")
            && err.contains("leaves the ground (the start tips)"),
        "{err}"
    );
    // The paper robot on the paper door: no warning.
    let (code, err) = check_door_mission_with("paper", &shipped_robot("paper_snake15.yaml"));
    assert_eq!(code, Some(0), "{err}");
    assert!(err.is_empty(), "{err}");
}

/// A robot too short for the door start's U, or whose joints cannot take it, is refused by
/// `check`, which names why.
#[test]
fn check_refuses_a_robot_that_cannot_take_the_door_start() {
    let paper = shipped_robot("paper_snake15.yaml");
    // Five wheel pairs, without Table 3's sets (their modes have 15 wheels).
    let without_sets = &paper[..paper.find("mode_sets:").expect("mode sets")];
    let short = without_sets.replacen("wheel_pairs: 15 ", "wheel_pairs: 5 ", 1);
    assert_ne!(short, without_sets);
    let (code, err) = check_door_mission_with("short", &short);
    assert_eq!(code, Some(2), "{err}");
    assert!(
        err.contains("the start: robot `paper_snake15` is too short for the door start posture"),
        "{err}"
    );
    let stiff = paper.replacen("yaw: { deg: 100 }", "yaw: { deg: 50 }", 1);
    assert_ne!(stiff, paper);
    let (code, err) = check_door_mission_with("stiff", &stiff);
    assert_eq!(code, Some(2), "{err}");
    assert!(err.contains("beyond its limit"), "{err}");
}

#[test]
fn check_format_json_gives_each_diagnostic_with_its_span() {
    let path = Path::new(env!("CARGO_MANIFEST_DIR")).join("tests/missions/bad_goto.yaml");
    let out = Command::new(env!("CARGO_BIN_EXE_serpens"))
        .args(["check", "--format", "json"])
        .arg(&path)
        .output()
        .expect("serpens runs");
    assert_eq!(out.status.code(), Some(2));
    let v: serde_json::Value = serde_json::from_slice(&out.stdout).expect("one JSON object");
    let d = v["diagnostics"].as_array().unwrap();
    let goto = d
        .iter()
        .find(|d| d["message"].as_str().unwrap().contains("unknown phase"))
        .unwrap_or_else(|| panic!("{v}"));
    assert_eq!(goto["severity"], "error");
    assert!(goto["file"].as_str().unwrap().ends_with("bad_goto.yaml"));
    assert_eq!(
        (goto["line"].as_u64(), goto["column"].as_u64()),
        (Some(9), Some(9))
    );
    // The span covers the key the position names (`next: opne_door` at 9:9), up to its colon.
    assert_eq!(goto["end"]["line"].as_u64(), Some(9), "{goto}");
    let line = std::fs::read_to_string(&path)
        .unwrap()
        .lines()
        .nth(8)
        .unwrap()
        .to_string();
    let end = goto["end"]["column"].as_u64().unwrap() as usize;
    let token: String = line.chars().skip(8).take(end - 9).collect();
    assert_eq!(token, "next", "{goto}");
    assert_eq!(
        v["errors"].as_u64(),
        Some(d.iter().filter(|d| d["severity"] == "error").count() as u64)
    );
    // A clean mission: an empty list, exit 0, nothing on stderr.
    let out = Command::new(env!("CARGO_BIN_EXE_serpens"))
        .args(["check", "--format", "json"])
        .arg(Path::new(env!("CARGO_MANIFEST_DIR")).join("missions/head_circle.yaml"))
        .output()
        .unwrap();
    assert_eq!(out.status.code(), Some(0));
    let v: serde_json::Value = serde_json::from_slice(&out.stdout).unwrap();
    assert_eq!(v["diagnostics"], serde_json::json!([]));
}

/// `tests/missions/unreachable.yaml` asks the head for 2 m, above what the head part stands up
/// to: `check` (and `check --format json`) warn at the waypoint's `pose`, the mission still
/// passes (warnings only); with the target at a reachable height there is no warning.
#[test]
fn check_warns_at_a_target_the_robot_cannot_reach() {
    let path = Path::new(env!("CARGO_MANIFEST_DIR")).join("tests/missions/unreachable.yaml");
    let text = std::fs::read_to_string(&path).unwrap();
    let (line0, line_text) = text
        .lines()
        .enumerate()
        .find(|(_, l)| l.contains("pose: [0.5, 0.0, 2.0"))
        .expect("the waypoint's line");
    let (line, column) = (line0 + 1, line_text.find("pose").unwrap() + 1);

    let (code, err) = check("unreachable.yaml");
    assert_eq!(code, Some(0), "{err}");
    let want = format!(
        "{}:{line}:{column}: warning: phase `reach`: at 1.0 s the head target is 2.000 m high, \
         above the ",
        path.display()
    );
    assert!(err.contains(&want), "{want}\n{err}");

    let out = Command::new(env!("CARGO_BIN_EXE_serpens"))
        .args(["check", "--format", "json"])
        .arg(&path)
        .output()
        .expect("serpens runs");
    assert_eq!(out.status.code(), Some(0));
    let v: serde_json::Value = serde_json::from_slice(&out.stdout).expect("one JSON object");
    let d = v["diagnostics"].as_array().unwrap();
    assert_eq!(d.len(), 1, "{v}");
    let w = &d[0];
    assert_eq!(w["severity"], "warning", "{w}");
    assert!(w["file"].as_str().unwrap().ends_with("unreachable.yaml"));
    assert_eq!(
        (w["line"].as_u64(), w["column"].as_u64()),
        (Some(line as u64), Some(column as u64))
    );
    // The span is the key `pose`, up to its colon.
    assert_eq!(w["end"]["line"].as_u64(), Some(line as u64), "{w}");
    assert_eq!(w["end"]["column"].as_u64(), Some(column as u64 + 4), "{w}");
    assert!(
        w["message"].as_str().unwrap().contains("2.000 m high"),
        "{w}"
    );
    assert_eq!(
        (v["errors"].as_u64(), v["warnings"].as_u64()),
        (Some(0), Some(1))
    );

    // The same mission with the head asked for 0.2 m: no warning.
    let dir = common_dir("reachable");
    let low = dir.join("reachable.yaml");
    std::fs::write(
        &low,
        text.replace("pose: [0.5, 0.0, 2.0", "pose: [0.5, 0.0, 0.2")
            .replace(
                "../../missions/",
                &format!("{}/missions/", env!("CARGO_MANIFEST_DIR")),
            ),
    )
    .unwrap();
    let out = Command::new(env!("CARGO_BIN_EXE_serpens"))
        .arg("check")
        .arg(&low)
        .output()
        .expect("serpens runs");
    assert_eq!(out.status.code(), Some(0));
    assert!(
        out.stderr.is_empty(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    let _ = std::fs::remove_dir_all(&dir);
}

/// A fresh folder for a test's files.
fn common_dir(name: &str) -> std::path::PathBuf {
    let d = crate::common::out_dir("cli-check", name);
    std::fs::create_dir_all(&d).unwrap();
    d
}

/// A warning of the start itself (the door start tips on `snake10_h3`) is in the JSON too, as
/// a warning of the mission file without a position.
#[test]
fn check_format_json_gives_the_start_warnings_as_warnings() {
    let root = Path::new(env!("CARGO_MANIFEST_DIR"));
    let id = format!(".h3json-{}", std::process::id());
    let robot = root.join("missions/robots").join(format!("{id}.yaml"));
    let mission = root.join("missions").join(format!("{id}.yaml"));
    std::fs::write(&robot, shipped_robot("snake10_h3.yaml")).unwrap();
    let text = std::fs::read_to_string(root.join("missions/door_pass.yaml")).unwrap();
    std::fs::write(
        &mission,
        text.replacen(
            "robot: robots/paper_snake15.yaml",
            &format!("robot: robots/{id}.yaml"),
            1,
        ),
    )
    .unwrap();
    let out = Command::new(env!("CARGO_BIN_EXE_serpens"))
        .args(["check", "--format", "json"])
        .arg(&mission)
        .output();
    let _ = std::fs::remove_file(&robot);
    let _ = std::fs::remove_file(&mission);
    let out = out.expect("serpens runs");
    assert_eq!(out.status.code(), Some(0));
    let v: serde_json::Value = serde_json::from_slice(&out.stdout).expect("one JSON object");
    let tips = v["diagnostics"]
        .as_array()
        .unwrap()
        .iter()
        .find(|d| {
            d["message"]
                .as_str()
                .unwrap()
                .contains("leaves the ground (the start tips)")
        })
        .unwrap_or_else(|| panic!("{v}"));
    assert_eq!(tips["severity"], "warning", "{tips}");
    assert_eq!(
        (tips["line"].as_u64(), tips["column"].as_u64()),
        (Some(0), Some(0))
    );
    assert!(tips["end"].is_null(), "{tips}");
    assert_eq!(v["errors"].as_u64(), Some(0), "{v}");
}
