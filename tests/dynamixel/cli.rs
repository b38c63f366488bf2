//! `serpens servo` and `serpens emulate` over a pseudo-terminal.

use std::io::{BufRead, BufReader};
use std::process::{Command, Stdio};
use std::sync::{Arc, Mutex};

use serpens::backend::dynamixel::emulator::{lock, EmulatedChain, PtyServer};

fn serpens(args: &[&str]) -> (i32, String, String) {
    let out = Command::new(env!("CARGO_BIN_EXE_serpens"))
        .args(args)
        .output()
        .unwrap();
    (
        out.status.code().unwrap_or(-1),
        String::from_utf8_lossy(&out.stdout).into_owned(),
        String::from_utf8_lossy(&out.stderr).into_owned(),
    )
}

fn server(ids: &[u8]) -> (Arc<Mutex<EmulatedChain>>, PtyServer) {
    let chain = Arc::new(Mutex::new(EmulatedChain::new(ids, 1_000_000)));
    let server = PtyServer::start(chain.clone()).unwrap();
    (chain, server)
}

#[test]
fn dump_packets_prints_every_packet_as_hex_lines() {
    let (_chain, srv) = server(&[1, 2]);
    let (code, out, err) = serpens(&[
        "servo",
        "ping",
        "--port",
        &srv.path,
        "--id",
        "1",
        "--dump-packets",
    ]);
    assert_eq!(code, 0, "{err}");
    let lines: Vec<&str> = out.lines().collect();
    // e-Manual Ping example bytes for id 1; the answer carries model 1120 = 0x0460, firmware 46.
    assert_eq!(lines[0], "> FF FF FD 00 01 03 00 01 19 4E");
    assert!(
        lines[1].starts_with("< FF FF FD 00 01 07 00 55 00 60 04 2E "),
        "{out}"
    );
    assert_eq!(lines[2], "id 1: model number 1120, firmware 46");
    for l in &lines[..2] {
        let hex = &l[2..];
        assert!(
            hex.split(' ')
                .all(|b| b.len() == 2 && u8::from_str_radix(b, 16).is_ok()),
            "{l}"
        );
    }
}

#[test]
fn read_write_torque_and_errors_in_physical_units() {
    let (chain, srv) = server(&[1, 2, 3]);
    let p = srv.path.as_str();
    let (code, out, _) = serpens(&[
        "servo",
        "read",
        "--port",
        p,
        "--id",
        "2",
        "present_position",
    ]);
    assert_eq!(code, 0);
    assert_eq!(
        out.trim(),
        "servo 2: present_position (132, 4 bytes) = 2048 = 0.000000 rad"
    );
    let (code, out, _) = serpens(&[
        "servo", "read", "--port", p, "--id", "2", "--addr", "144", "--size", "2",
    ]);
    assert_eq!(code, 0);
    assert_eq!(
        out.trim(),
        "servo 2: present_input_voltage (144, 2 bytes) = 120 = 12.000000 V"
    );
    let (code, _, err) = serpens(&[
        "servo",
        "write",
        "--port",
        p,
        "--id",
        "2",
        "goal_position",
        "--value",
        "3000",
    ]);
    assert_eq!(code, 0, "{err}");
    assert_eq!(
        lock(&chain).servo(2).unwrap().register("goal_position"),
        Some(3000)
    );
    let (code, _, _) = serpens(&["servo", "torque", "--port", p, "--id", "2", "on"]);
    assert_eq!(code, 0);
    let (code, _, err) = serpens(&[
        "servo",
        "write",
        "--port",
        p,
        "--id",
        "2",
        "return_delay_time",
        "--value",
        "1",
    ]);
    assert_eq!(code, 1);
    assert!(
        err.contains("servo 2, Write: servo reports Access Error"),
        "{err}"
    );
    let (code, _, err) = serpens(&[
        "servo",
        "read",
        "--port",
        p,
        "--id",
        "2",
        "no_such_register",
    ]);
    assert_eq!(code, 1);
    assert!(err.contains("no register `no_such_register`"), "{err}");
    let (code, _, _) = serpens(&["servo", "reboot", "--port", p, "--id", "2"]);
    assert_eq!(code, 0);
    assert_eq!(
        lock(&chain).servo(2).unwrap().register("torque_enable"),
        Some(0)
    );
}

#[test]
fn scan_lists_the_chain_and_a_missing_id_fails() {
    let (_chain, srv) = server(&[4, 9]);
    let (code, out, _) = serpens(&["servo", "scan", "--port", &srv.path]);
    assert_eq!(code, 0);
    assert!(
        out.contains("id 4: XM540-W270-R (model number 1120), firmware 46"),
        "{out}"
    );
    assert!(out.contains("2 servo(s) at 1000000 bit/s"), "{out}");
    let (code, _, err) = serpens(&["servo", "ping", "--port", &srv.path, "--id", "5"]);
    assert_eq!(code, 1);
    assert!(err.contains("servo 5, Ping: no status packet"), "{err}");
}

#[test]
fn emulate_prints_its_pty_and_serves_the_robot_chain() {
    let robot = concat!(
        env!("CARGO_MANIFEST_DIR"),
        "/missions/robots/snake10_h3.yaml"
    );
    let mut child = Command::new(env!("CARGO_BIN_EXE_serpens"))
        .args(["emulate", "--robot", robot])
        .stdout(Stdio::piped())
        .stderr(Stdio::null())
        .spawn()
        .unwrap();
    let mut path = String::new();
    BufReader::new(child.stdout.take().unwrap())
        .read_line(&mut path)
        .unwrap();
    let path = path.trim().to_string();
    let result = serpens(&["servo", "ping", "--port", &path, "--id", "19"]);
    child.kill().unwrap();
    child.wait().unwrap();
    assert!(path.starts_with("/dev/"), "{path}");
    assert_eq!(result.0, 0, "{}", result.2);
    assert!(
        result.1.contains("id 19: model number 1120"),
        "{}",
        result.1
    );
}
