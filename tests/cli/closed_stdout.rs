//! A reader that goes away (`serpens schema mission | head -1`) ends `serpens` quietly with 141,
//! the shell's code for a broken pipe, not with a panic.

use std::process::{Command, Stdio};

#[test]
fn a_closed_standard_output_ends_the_program_with_141_and_no_panic() {
    // The read end is closed before the program starts, so its first write fails whatever the
    // pipe's buffer size.
    let (reader, writer) = std::io::pipe().expect("a pipe");
    drop(reader);
    let out = Command::new(env!("CARGO_BIN_EXE_serpens"))
        .args(["schema", "mission"])
        .stdout(Stdio::from(writer))
        .stderr(Stdio::piped())
        .output()
        .expect("serpens runs");
    let err = String::from_utf8_lossy(&out.stderr);
    assert_eq!(out.status.code(), Some(141), "{err}");
    assert!(!err.contains("panicked"), "{err}");
    assert!(err.is_empty(), "quiet: {err}");
}
