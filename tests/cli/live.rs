//! The live view (`serpens run --live`, `serpens::telemetry::live`): a WebSocket client of the
//! Foxglove protocol connects, reads `serverInfo` and `advertise`, subscribes to two channels and
//! checks the binary message frames against the telemetry of the same tick; a client that stops
//! reading does not hold the control loop up.

use std::net::TcpStream;
use std::path::PathBuf;
use std::sync::{Arc, Mutex};
use std::time::{Duration, Instant};

use serde_json::Value;
use serpens::mission::launch::{run_in_sim, RunOptions, SimRun};
use serpens::telemetry::live::{LivePublisher, SUBPROTOCOL};
use serpens::telemetry::{Telemetry, TickObservers};
use tungstenite::client::IntoClientRequest;
use tungstenite::{Message, WebSocket};

use crate::common;

/// A mission that holds still for `seconds`.
fn hold_mission(tag: &str, seconds: f64) -> (PathBuf, PathBuf) {
    let dir = common::out_dir("live", tag);
    std::fs::create_dir_all(&dir).unwrap();
    let path = dir.join("hold.yaml");
    let robot = common::root().join("missions/robots/paper_snake15.yaml");
    std::fs::write(
        &path,
        format!(
            "name: hold\nrobot: {}\nphases:\n  - {{ name: wait, controller: hold, transitions: [{{ timeout_s: {seconds}, next: done }}] }}\n",
            robot.display()
        ),
    )
    .unwrap();
    (path, dir)
}

fn connect(
    addr: std::net::SocketAddr,
) -> WebSocket<tungstenite::stream::MaybeTlsStream<TcpStream>> {
    let mut req = format!("ws://{addr}").into_client_request().unwrap();
    req.headers_mut()
        .insert("Sec-WebSocket-Protocol", SUBPROTOCOL.parse().unwrap());
    let (ws, resp) = tungstenite::connect(req).expect("handshake");
    assert_eq!(
        resp.headers()
            .get("Sec-WebSocket-Protocol")
            .and_then(|v| v.to_str().ok()),
        Some(SUBPROTOCOL)
    );
    ws
}

fn read_text(ws: &mut WebSocket<tungstenite::stream::MaybeTlsStream<TcpStream>>) -> Value {
    loop {
        match ws.read().expect("read") {
            Message::Text(t) => return serde_json::from_str(&t).expect("JSON"),
            Message::Ping(_) | Message::Pong(_) => {}
            other => panic!("expected text, got {other:?}"),
        }
    }
}

fn channel_id(adv: &Value, topic: &str) -> u64 {
    adv["channels"]
        .as_array()
        .unwrap()
        .iter()
        .find(|c| c["topic"] == topic)
        .unwrap_or_else(|| panic!("no {topic} in {adv}"))["id"]
        .as_u64()
        .unwrap()
}

fn observers(p: LivePublisher) -> (TickObservers, Arc<Mutex<LivePublisher>>) {
    let shared = Arc::new(Mutex::new(p));
    let mut o = TickObservers::default();
    o.push(shared.clone());
    (o, shared)
}

#[test]
fn a_client_subscribes_to_two_channels_and_gets_the_ticks_of_the_run() {
    let (mission, dir) = hold_mission("frames", 2.0);
    let server = LivePublisher::bind("127.0.0.1:0").expect("bind");
    let addr = server.addr();
    let (obs, _keep) = observers(server);
    let opts = SimRun {
        run: RunOptions {
            out_dir: Some(dir.clone()),
            observers: obs,
            ..Default::default()
        },
        realtime: true,
        ..Default::default()
    };
    let run = std::thread::spawn(move || run_in_sim(&mission, &opts, &mut |_| {}).map(|(_, s)| s));
    let mut ws = connect(addr);
    let info = read_text(&mut ws);
    assert_eq!(info["op"], "serverInfo", "{info}");
    let adv = read_text(&mut ws);
    assert_eq!(adv["op"], "advertise", "{adv}");
    for c in adv["channels"].as_array().unwrap() {
        assert_eq!(c["encoding"], "json");
        assert_eq!(c["schemaEncoding"], "jsonschema");
        let schema: Value = serde_json::from_str(c["schema"].as_str().unwrap()).expect("schema");
        assert!(schema.is_object());
    }
    let (joints, mode) = (channel_id(&adv, "/joints"), channel_id(&adv, "/mode"));
    ws.send(Message::text(format!(
        r#"{{"op":"subscribe","subscriptions":[{{"id":10,"channelId":{joints}}},{{"id":11,"channelId":{mode}}}]}}"#
    )))
    .unwrap();
    let mut frames: Vec<(u32, u64, Value)> = Vec::new();
    while frames.len() < 12 {
        match ws.read().expect("frame") {
            Message::Binary(b) => {
                assert_eq!(b[0], 1, "opcode");
                let sub = u32::from_le_bytes(b[1..5].try_into().unwrap());
                let ts = u64::from_le_bytes(b[5..13].try_into().unwrap());
                let payload: Value = serde_json::from_slice(&b[13..]).expect("JSON payload");
                frames.push((sub, ts, payload));
            }
            Message::Close(_) => break,
            _ => {}
        }
    }
    let summary = run.join().unwrap().expect("run");
    assert_eq!(summary.outcome, "passed");
    let tel = Telemetry::read(&dir.join("telemetry.jsonl")).unwrap();
    assert!(frames.len() >= 12, "{} frames", frames.len());
    for sub in [10, 11] {
        assert!(
            frames.iter().filter(|f| f.0 == sub).count() >= 3,
            "subscription {sub}"
        );
    }
    for (sub, ts, payload) in &frames {
        let tick = tel
            .ticks
            .iter()
            .find(|t| (t.t * 1e9).round() as u64 == *ts)
            .unwrap_or_else(|| panic!("no tick at {ts} ns"));
        match sub {
            10 => {
                let m: Vec<f64> = serde_json::from_value(payload["measured_rad"].clone()).unwrap();
                assert_eq!(m, tick.joints_measured, "at {} s", tick.t);
            }
            11 => {
                assert_eq!(payload["mode"], tick.mode.as_str(), "at {} s", tick.t);
                assert_eq!(payload["phase"], tick.phase.as_str());
            }
            other => panic!("frame of subscription {other}"),
        }
    }
}

#[test]
fn a_client_that_stops_reading_does_not_hold_the_loop_up() {
    // 60 s of mission time as fast as the simulator goes: 600 ticks of every topic, far more
    // than the socket buffers of a client that never reads.
    let (mission, dir) = hold_mission("stalled", 60.0);
    let server = LivePublisher::bind("127.0.0.1:0").expect("bind");
    let addr = server.addr();
    let (obs, publisher) = observers(server);
    let mut ws = connect(addr);
    let opts = SimRun::from(RunOptions {
        out_dir: Some(dir),
        observers: obs,
        ..Default::default()
    });
    let run = std::thread::spawn(move || {
        let start = Instant::now();
        run_in_sim(&mission, &opts, &mut |_| {}).map(|(_, s)| (s, start.elapsed()))
    });
    // Take serverInfo and advertise, subscribe to every channel, then never read again.
    let _info = read_text(&mut ws);
    let adv = read_text(&mut ws);
    let subs: Vec<String> = adv["channels"]
        .as_array()
        .unwrap()
        .iter()
        .map(|c| format!(r#"{{"id":{0},"channelId":{0}}}"#, c["id"]))
        .collect();
    ws.send(Message::text(format!(
        r#"{{"op":"subscribe","subscriptions":[{}]}}"#,
        subs.join(",")
    )))
    .unwrap();
    let (summary, took) = run.join().unwrap().expect("run");
    assert_eq!(summary.outcome, "passed");
    // The client's socket stops taking bytes long before 600 ticks; had the loop waited for it,
    // the run would last at least the server's write timeout (5 s) for that client.
    assert!(took < Duration::from_secs(4), "the run took {took:?}");
    let p = publisher.lock().unwrap();
    assert!(p.sent > 0, "nothing handed over");
    drop(ws);
}
