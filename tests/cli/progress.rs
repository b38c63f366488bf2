//! The progress bar of `serpens run`: drawn when stdout is a terminal (here a pseudo-terminal
//! made by util-linux `script`), with the mission time, the phase and the real-time factor;
//! nothing of it when stdout is a pipe.

use crate::common;
use common::{root, text};

use std::process::Command;

/// `serpens run missions/head_circle.yaml --time-limit-s 2 --realtime --out OUT` on a
/// terminal 120 columns wide: paced on the wall clock, so the bar's real-time factor is near 1
/// and it is drawn several times.
fn run_command(out: &std::path::Path) -> String {
    format!(
        "stty cols 120 rows 40; {} run missions/head_circle.yaml --time-limit-s 2 --realtime --out {}",
        env!("CARGO_BIN_EXE_serpens"),
        out.display()
    )
}

/// Every bar message drawn: `t X s · PHASE · F× real time`, as (X, PHASE, F).
fn bar_messages(screen: &str) -> Vec<(f64, String, f64)> {
    screen
        .split("t ")
        .skip(1)
        .filter_map(|rest| {
            let (t, rest) = rest.split_once(" s · ")?;
            let (phase, rest) = rest.split_once(" · ")?;
            let (f, _) = rest.split_once("× real time")?;
            Some((t.parse().ok()?, phase.to_string(), f.parse().ok()?))
        })
        .collect()
}

#[test]
fn on_a_terminal_the_bar_shows_mission_time_phase_and_real_time_factor() {
    assert!(
        Command::new("script").arg("--version").output().is_ok(),
        "util-linux `script` is needed for this test (Debian: bsdutils)"
    );
    let out = common::out_dir("cli-progress", "tty");
    let o = Command::new("script")
        .current_dir(root())
        .args(["-qfec", &run_command(&out), "/dev/null"])
        .output()
        .expect("script runs");
    let screen = String::from_utf8_lossy(&o.stdout).into_owned();
    // Cut by the time limit: exit 1, passed on by `script -e`.
    assert_eq!(o.status.code(), Some(1), "{}", text(&o));
    let msgs = bar_messages(&screen);
    assert!(
        !msgs.is_empty(),
        "no bar drawn on the terminal:\n{screen:?}"
    );
    for (t, phase, f) in &msgs {
        assert!((0.0..=2.0).contains(t), "mission time {t} in {screen:?}");
        assert!(
            phase == "settle" || phase == "circle",
            "phase `{phase}` in {screen:?}"
        );
        // Paced in real time: never faster (the start-up counts as wall time too).
        assert!(*f >= 0.0 && *f <= 1.5, "factor {f} in {screen:?}");
    }
    // The bar follows the run: later messages have later times, and it reaches the circle
    // phase (settle ends at 0.5 s) at about real time.
    let (t_first, _, _) = msgs[0];
    let (t_last, phase_last, f_last) = msgs.last().unwrap();
    assert!(
        msgs.len() >= 3 && *t_last > t_first + 0.5,
        "{msgs:?} in {screen:?}"
    );
    assert_eq!(phase_last, "circle", "{screen:?}");
    assert!(*f_last >= 0.5, "{msgs:?}");
    assert!(
        screen.contains("outcome: failed (time limit of 2 s reached)"),
        "{screen:?}"
    );
    let _ = std::fs::remove_dir_all(&out);
}

#[test]
fn off_a_terminal_the_run_prints_no_bar() {
    let out = common::out_dir("cli-progress", "pipe");
    let o = Command::new(env!("CARGO_BIN_EXE_serpens"))
        .current_dir(root())
        .args([
            "run",
            "missions/head_circle.yaml",
            "--time-limit-s",
            "2",
            "--realtime",
        ])
        .arg("--out")
        .arg(&out)
        .output()
        .expect("serpens runs");
    assert_eq!(o.status.code(), Some(1), "{}", text(&o));
    let stdout = String::from_utf8_lossy(&o.stdout);
    assert!(stdout.contains("outcome: failed"), "{}", text(&o));
    assert!(bar_messages(&stdout).is_empty(), "{}", text(&o));
    assert!(!stdout.contains("× real time"), "{}", text(&o));
    assert!(
        !stdout.contains('\x1b'),
        "no terminal escapes: {}",
        text(&o)
    );
    let _ = std::fs::remove_dir_all(&out);
}
