//! `serpens run` on a mission with errors prints the same `file:line:col: message` lines as
//! `serpens check` and exits with 2, before anything runs.

use crate::common;

use std::path::Path;
use std::process::{Command, Output};

use common::{out_dir, root, text};

fn serpens(args: &[&std::ffi::OsStr]) -> Output {
    Command::new(env!("CARGO_BIN_EXE_serpens"))
        .args(args)
        .current_dir(root())
        .output()
        .expect("serpens runs")
}

/// The stderr lines that are diagnostics of `file` (`file:line:col: …`).
fn diagnostics(o: &Output, file: &Path) -> Vec<String> {
    let prefix = format!("{}:", file.display());
    String::from_utf8_lossy(&o.stderr)
        .lines()
        .filter(|l| l.starts_with(&prefix))
        .map(str::to_string)
        .collect()
}

fn mission(body: &str) -> String {
    format!(
        "name: broken\nrobot: {}/missions/robots/paper_snake15.yaml\n{body}",
        root().display()
    )
}

#[test]
fn run_prints_the_diagnostics_of_check_and_exits_2() {
    let hold = "phases:\n  - name: a\n    controller: hold\n";
    let cases = [
        ("yaml_syntax", mission(&format!("{hold}    transitions: [ {{ timeout_s: 1, next: done }}\n")), 7),
        ("unknown_field", mission(&format!("{hold}    colour: red\n")), 6),
        (
            "rhai_hook",
            mission(&format!("{hold}    on_enter: let x = ;\n    transitions:\n      - {{ timeout_s: 1, next: done }}\n")),
            6,
        ),
        (
            "bad_number",
            mission(&format!("{hold}    transitions:\n      - {{ timeout_s: .nan, next: done }}\n")),
            7,
        ),
    ];
    let dir = out_dir("run-diagnostics", "missions");
    std::fs::create_dir_all(&dir).unwrap();
    for (name, text_of_mission, line) in cases {
        let path = dir.join(format!("{name}.yaml"));
        std::fs::write(&path, &text_of_mission).unwrap();
        let checked = serpens(&["check".as_ref(), path.as_os_str()]);
        let out = dir.join(format!("{name}-out"));
        let run = serpens(&[
            "run".as_ref(),
            path.as_os_str(),
            "--out".as_ref(),
            out.as_os_str(),
        ]);
        assert_eq!(checked.status.code(), Some(2), "{name}: {}", text(&checked));
        assert_eq!(run.status.code(), Some(2), "{name}: {}", text(&run));
        let from_check = diagnostics(&checked, &path);
        let from_run = diagnostics(&run, &path);
        assert!(!from_check.is_empty(), "{name}: {}", text(&checked));
        assert_eq!(from_run, from_check, "{name}: {}", text(&run));
        let at = format!("{}:{line}:", path.display());
        assert!(
            from_check.iter().any(|d| d.starts_with(&at)),
            "{name}: no diagnostic at line {line}: {from_check:?}"
        );
        assert!(!out.join("telemetry.jsonl").exists(), "{name}: it ran");
    }
}
