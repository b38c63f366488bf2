//! `serpens run --operator`: a scripted operator file, or a person at the keyboard or a gamepad.
//!
//! The keyboard runs are driven through a pseudo-terminal standing in for the operator's terminal:
//! the test types keys, answers the terminal queries as a legacy terminal or as one that speaks
//! the kitty keyboard protocol, and checks the phase switch, the axis reaching the mission, the
//! abort on Esc and the terminal restored afterwards.

mod common;
use common::{root, text};

use std::path::{Path, PathBuf};
use std::process::{Child, Command, Output, Stdio};
use std::time::{Duration, Instant};

use serpens::telemetry::Telemetry;

fn out_dir(name: &str) -> PathBuf {
    common::out_dir("cli-op", name)
}

/// Waits for `child` at most `limit`; kills it and fails if it takes longer (it hangs).
fn wait_at_most(mut child: Child, limit: Duration) -> Output {
    let start = Instant::now();
    while child.try_wait().expect("try_wait").is_none() {
        if start.elapsed() > limit {
            let _ = child.kill();
            let o = child.wait_with_output().expect("output");
            panic!("still running after {limit:?}: {}", text(&o));
        }
        std::thread::sleep(Duration::from_millis(50));
    }
    child.wait_with_output().expect("output")
}

fn serpens(args: &[&str]) -> Command {
    let mut c = Command::new(env!("CARGO_BIN_EXE_serpens"));
    c.current_dir(root()).args(args);
    c
}

#[test]
fn an_operator_file_still_drives_the_teleop_mission() {
    let out = out_dir("file");
    let o = serpens(&[
        "run",
        "missions/door_pass_teleop.yaml",
        "--operator",
        "missions/operator/door_pass_teleop.yaml",
        "--time-limit-s",
        "4",
        "--out",
    ])
    .arg(&out)
    .output()
    .expect("runs");
    // The scripted `next` at 2.5 s switches to `pull`; the time limit ends the run (exit 1).
    assert_eq!(o.status.code(), Some(1), "{}", text(&o));
    let stdout = String::from_utf8_lossy(&o.stdout);
    assert!(stdout.contains("phase pull"), "{}", text(&o));
    assert!(stdout.contains("time limit of 4 s reached"), "{}", text(&o));
    let _ = std::fs::remove_dir_all(&out);
}

#[test]
fn a_path_spelled_with_a_folder_is_a_file_not_the_keyboard() {
    let o = serpens(&[
        "run",
        "missions/door_pass_teleop.yaml",
        "--operator",
        "./keyboard",
    ])
    .stdin(Stdio::null())
    .output()
    .expect("runs");
    assert_eq!(o.status.code(), Some(2), "{}", text(&o));
    let stderr = String::from_utf8_lossy(&o.stderr);
    assert!(stderr.contains("./keyboard: cannot read"), "{}", text(&o));
}

#[test]
fn the_keyboard_without_a_terminal_is_a_clear_error_at_once() {
    let child = serpens(&[
        "run",
        "missions/door_pass_teleop.yaml",
        "--operator",
        "keyboard",
    ])
    .stdin(Stdio::null())
    .stdout(Stdio::piped())
    .stderr(Stdio::piped())
    .spawn()
    .expect("spawns");
    let o = wait_at_most(child, Duration::from_secs(20));
    assert_eq!(o.status.code(), Some(2), "{}", text(&o));
    let stderr = String::from_utf8_lossy(&o.stderr);
    assert!(
        stderr.contains("--operator keyboard: standard input is not a terminal"),
        "{}",
        text(&o)
    );
}

#[cfg(not(feature = "gamepad"))]
#[test]
fn the_gamepad_without_the_feature_says_how_to_build_it() {
    let o = serpens(&[
        "run",
        "missions/door_pass_teleop.yaml",
        "--operator",
        "gamepad",
    ])
    .stdin(Stdio::null())
    .output()
    .expect("runs");
    assert_eq!(o.status.code(), Some(2), "{}", text(&o));
    let stderr = String::from_utf8_lossy(&o.stderr);
    assert!(
        stderr.contains("--operator gamepad:") && stderr.contains("--features gamepad"),
        "{}",
        text(&o)
    );
}

#[test]
fn the_help_names_the_live_operators_and_realtime() {
    let o = serpens(&["run", "--help"]).output().expect("runs");
    let help = String::from_utf8_lossy(&o.stdout);
    assert!(help.contains("FILE|keyboard|gamepad"), "{help}");
    assert!(help.contains("implies --realtime"), "{help}");
}

#[cfg(target_os = "linux")]
mod terminal {
    use super::*;
    use std::io::{Read, Write};
    use std::sync::atomic::{AtomicBool, Ordering};
    use std::sync::{Arc, Mutex};

    use serialport::{SerialPort, TTYPort};

    /// A pseudo-terminal: the test holds the master side, the child gets the slave side as its
    /// standard input and output.
    struct Terminal {
        master: TTYPort,
        /// Held open for the terminal's life: once the last slave descriptor closes (the child
        /// exits), Linux discards what the master has not read yet and reads fail.
        _slave: TTYPort,
        slave_path: String,
        output: Arc<Mutex<Vec<u8>>>,
        stop: Arc<AtomicBool>,
        reader: Option<std::thread::JoinHandle<()>>,
    }

    impl Terminal {
        /// `kitty`: answer the keyboard-protocol query as a terminal that supports it.
        fn open(kitty: bool) -> Terminal {
            let (master, slave) = TTYPort::pair().expect("a pseudo-terminal");
            let slave_path = slave.name().expect("the slave's path");
            // `pair` leaves it raw; a fresh terminal is cooked.
            let s = Command::new("stty")
                .args(["-F", &slave_path, "sane"])
                .status()
                .expect("stty");
            assert!(s.success());
            let output = Arc::new(Mutex::new(Vec::new()));
            let stop = Arc::new(AtomicBool::new(false));
            let mut port = master.try_clone_native().expect("a second handle");
            let reader = {
                let (output, stop) = (output.clone(), stop.clone());
                std::thread::spawn(move || {
                    let mut buf = [0u8; 4096];
                    let (mut flags_answered, mut attributes_answered) = (false, false);
                    while !stop.load(Ordering::Relaxed) {
                        match port.read(&mut buf) {
                            Ok(0) => break,
                            Ok(n) => output.lock().unwrap().extend_from_slice(&buf[..n]),
                            Err(e) if e.kind() == std::io::ErrorKind::TimedOut => {}
                            Err(_) => std::thread::sleep(Duration::from_millis(20)),
                        }
                        let seen = output.lock().unwrap().clone();
                        let has = |n: &[u8]| seen.windows(n.len()).any(|w| w == n);
                        if kitty && !flags_answered && has(b"\x1b[?u") {
                            port.write_all(b"\x1b[?0u").unwrap();
                            flags_answered = true;
                        }
                        if !attributes_answered && has(b"\x1b[c") {
                            port.write_all(b"\x1b[?62c").unwrap();
                            attributes_answered = true;
                        }
                    }
                })
            };
            Terminal {
                master,
                _slave: slave,
                slave_path,
                output,
                stop,
                reader: Some(reader),
            }
        }

        /// `serpens ARGS` in its own session (no controlling terminal but this one).
        fn spawn(&self, args: &[&str]) -> Child {
            let open = || {
                std::fs::OpenOptions::new()
                    .read(true)
                    .write(true)
                    .open(&self.slave_path)
                    .expect("the slave side opens")
            };
            Command::new("setsid")
                .arg(env!("CARGO_BIN_EXE_serpens"))
                .args(args)
                .current_dir(root())
                .stdin(Stdio::from(open()))
                .stdout(Stdio::from(open()))
                .stderr(Stdio::piped())
                .spawn()
                .expect("serpens spawns")
        }

        fn send(&mut self, bytes: &[u8]) {
            self.master.write_all(bytes).expect("typed");
            self.master.flush().expect("flushed");
        }

        fn text(&self) -> String {
            String::from_utf8_lossy(&self.output.lock().unwrap()).into_owned()
        }

        fn wait_for(&self, needle: &str, limit: Duration) {
            let start = Instant::now();
            while !self.text().contains(needle) {
                assert!(
                    start.elapsed() < limit,
                    "no `{needle}` within {limit:?}; the terminal shows:\n{}",
                    self.text()
                );
                std::thread::sleep(Duration::from_millis(20));
            }
        }

        /// The terminal's settings now (`stty -a`).
        fn settings(&self) -> String {
            let o = Command::new("stty")
                .args(["-F", &self.slave_path, "-a"])
                .output()
                .expect("stty");
            String::from_utf8_lossy(&o.stdout).into_owned()
        }
    }

    impl Drop for Terminal {
        fn drop(&mut self) {
            self.stop.store(true, Ordering::Relaxed);
            if let Some(r) = self.reader.take() {
                let _ = r.join();
            }
        }
    }

    /// How far the head's target moved during `reach` (m, in the floor plane), and in how many
    /// cycles it moved.
    fn reach_target_travel(out: &Path) -> (f64, usize) {
        let t = Telemetry::read(&out.join("telemetry.jsonl")).expect("telemetry reads");
        let heads: Vec<[f64; 6]> = t
            .ticks
            .iter()
            .filter(|k| k.phase == "reach")
            .filter_map(|k| k.target.head)
            .collect();
        let (a, b) = (heads.first().expect("reach ticks"), heads.last().unwrap());
        let moving = heads.windows(2).filter(|w| w[0] != w[1]).count();
        ((b[0] - a[0]).hypot(b[1] - a[1]), moving)
    }

    /// Types `w`, `Enter` and `Esc` in the encoding of the terminal (`kitty` or legacy) and checks
    /// what the run did.
    fn drive(kitty: bool) {
        let out = out_dir(if kitty { "kitty" } else { "legacy" });
        let mut term = Terminal::open(kitty);
        let out_arg = out.to_string_lossy().into_owned();
        let child = term.spawn(&[
            "run",
            "missions/door_pass_teleop.yaml",
            "--operator",
            "keyboard",
            "--time-limit-s",
            "60",
            "--out",
            &out_arg,
        ]);
        term.wait_for("phase reach  t", Duration::from_secs(60));
        if kitty {
            // Held for 1.5 s with no repeat: only a release ends it.
            term.send(b"\x1b[119u");
            std::thread::sleep(Duration::from_millis(1500));
            term.send(b"\x1b[119;1:3u");
        } else {
            for _ in 0..20 {
                term.send(b"w");
                std::thread::sleep(Duration::from_millis(40));
            }
        }
        term.wait_for("left_y +1.00", Duration::from_secs(5));
        std::thread::sleep(Duration::from_millis(1000));
        term.send(if kitty {
            b"\x1b[13u\x1b[13;1:3u"
        } else {
            b"\r"
        });
        term.wait_for("phase pull", Duration::from_secs(10));
        term.send(if kitty { b"\x1b[27u" } else { b"\x1b" });
        let o = wait_at_most(child, Duration::from_secs(30));
        // The process has exited, but the reader thread may not have drained the pty yet: wait
        // for the summary's last phase line before reading what the terminal shows.
        term.wait_for("to pull", Duration::from_secs(5));
        let shown = term.text();
        let all = format!("{}\nterminal:\n{shown}", text(&o));
        assert_eq!(o.status.code(), Some(1), "{all}");
        assert!(
            String::from_utf8_lossy(&o.stderr).contains("aborted: operator: keyboard Esc"),
            "{all}"
        );
        // One press, one phase: reach → pull, then the abort.
        assert!(
            shown.contains("reach") && shown.contains("to pull"),
            "{all}"
        );
        assert!(!shown.contains("phase enter"), "{all}");
        let (travel, cycles) = reach_target_travel(&out);
        assert!(travel > 0.01, "W moved the head target {travel} m; {all}");
        if kitty {
            // 1.5 s held = 15 cycles of 0.1 s; without the release logic W would lapse after
            // 0.7 s (7 cycles). 10: room for a slow machine.
            assert!(cycles >= 10, "W held for {cycles} cycles only; {all}");
            assert!(
                shown.contains("releases: a key holds until released"),
                "{all}"
            );
            assert!(
                shown.contains("\x1b[>11u") && shown.contains("\x1b[<1u"),
                "{all}"
            );
        } else {
            assert!(
                shown.contains("no key releases from this terminal"),
                "{all}"
            );
        }
        let settings = term.settings();
        let flags: Vec<&str> = settings.split_whitespace().collect();
        for cooked in ["icanon", "echo", "isig"] {
            assert!(
                flags.contains(&cooked),
                "`{cooked}` not restored: {settings}"
            );
        }
        let _ = std::fs::remove_dir_all(&out);
    }

    #[test]
    fn a_person_at_a_legacy_terminal_switches_a_phase_moves_an_axis_and_aborts() {
        drive(false);
    }

    #[test]
    fn a_person_at_a_kitty_protocol_terminal_does_the_same_with_release_events() {
        drive(true);
    }
}
