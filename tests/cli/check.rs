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
