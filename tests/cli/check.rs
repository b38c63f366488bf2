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
