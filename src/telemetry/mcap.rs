//! Export of a telemetry file to MCAP (<https://mcap.dev>), JSON-encoded with Foxglove's
//! well-known schemas, so Foxglove and Lichtblick open it without plugins. Topics are listed in
//! [`TOPICS`] and documented in `docs/telemetry.md`.
//!
//! Frames: `world` (the simulator's world frame, z up) and `link_1` … `link_2n`. Frame `link_k`
//! has its origin at the head-side end of link k (the head tip for k = 1, joint k−1 otherwise)
//! and its x axis along the link towards the head; it carries no roll, since the telemetry
//! records body points, not link orientations.

use std::collections::BTreeMap;
use std::fs::File;
use std::io::{BufWriter, Seek, Write};
use std::path::{Path, PathBuf};

use serde_json::{json, Value};
use thiserror::Error;

use crate::telemetry::foxglove as fx;
use crate::telemetry::log::{Telemetry, TelemetryError};
use crate::telemetry::record::{DoorInfo, Header, TickRecord};

/// Every topic an export may contain, with its schema name. `/world/door` and `/door` are
/// written only when the world has a door, `/robot/estimate` only when the run has ground truth,
/// `/forces` only when the header says the backend reports forces (`Header::forces`).
pub const TOPICS: [(&str, &str); 12] = [
    ("/tf", "foxglove.FrameTransforms"),
    ("/robot/body", "foxglove.SceneUpdate"),
    ("/robot/estimate", "foxglove.SceneUpdate"),
    ("/world/walls", "foxglove.SceneUpdate"),
    ("/world/door", "foxglove.SceneUpdate"),
    ("/evaluation", "serpens.Evaluation"),
    ("/mode", "serpens.Mode"),
    ("/joints", "serpens.Joints"),
    ("/poses", "serpens.Poses"),
    ("/door", "serpens.Door"),
    ("/events", "foxglove.Log"),
    ("/forces", "serpens.Forces"),
];

/// An export error.
#[derive(Debug, Error)]
pub enum McapExportError {
    #[error(transparent)]
    Telemetry(#[from] TelemetryError),
    #[error("{path}: {source}")]
    Io {
        path: PathBuf,
        source: std::io::Error,
    },
    #[error("{path}: MCAP: {source}")]
    Mcap {
        path: PathBuf,
        source: ::mcap::McapError,
    },
}

/// What an export wrote.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct ExportStats {
    /// Messages per topic.
    pub messages: BTreeMap<String, u64>,
}

/// Reads a telemetry file and writes it as MCAP to `out`.
pub fn export_mcap(telemetry_path: &Path, out: &Path) -> Result<ExportStats, McapExportError> {
    let tel = Telemetry::read(telemetry_path)?;
    let file = File::create(out).map_err(|source| McapExportError::Io {
        path: out.to_path_buf(),
        source,
    })?;
    write_mcap(&tel, BufWriter::new(file)).map_err(|source| McapExportError::Mcap {
        path: out.to_path_buf(),
        source,
    })
}

/// The schema name of a topic of [`TOPICS`] (empty for another).
pub fn schema_name(topic: &str) -> &'static str {
    TOPICS
        .iter()
        .find(|(t, _)| *t == topic)
        .map_or("", |(_, s)| *s)
}

struct Out<W: Write + Seek> {
    w: ::mcap::Writer<W>,
    channels: BTreeMap<&'static str, u16>,
    stats: ExportStats,
}

impl<W: Write + Seek> Out<W> {
    fn channel(&mut self, topic: &'static str, schema: &Value) -> ::mcap::McapResult<()> {
        let name = schema_name(topic);
        let data = serde_json::to_vec(schema).unwrap_or_default();
        let sid = self.w.add_schema(name, "jsonschema", &data)?;
        let cid = self.w.add_channel(sid, topic, "json", &BTreeMap::new())?;
        self.channels.insert(topic, cid);
        self.stats.messages.insert(topic.to_string(), 0);
        Ok(())
    }

    fn write(&mut self, topic: &'static str, t_s: f64, msg: &Value) -> ::mcap::McapResult<()> {
        let Some(&channel_id) = self.channels.get(topic) else {
            return Ok(());
        };
        let count = self.stats.messages.entry(topic.to_string()).or_default();
        let header = ::mcap::records::MessageHeader {
            channel_id,
            sequence: u32::try_from(*count).unwrap_or(u32::MAX),
            log_time: fx::nanos(t_s),
            publish_time: fx::nanos(t_s),
        };
        *count += 1;
        let data = serde_json::to_vec(msg).unwrap_or_default();
        self.w.write_to_known_channel(&header, &data)
    }
}

fn body_of(t: &TickRecord) -> &[[f64; 3]] {
    match &t.truth {
        Some(tr) if !tr.body.is_empty() => &tr.body,
        _ => &t.estimate_body,
    }
}

/// The link frames of one tick: `(child frame, origin, rotation)`.
pub fn link_frames(body: &[[f64; 3]]) -> Vec<(String, [f64; 3], fx::Quat)> {
    body.windows(2)
        .enumerate()
        .map(|(i, w)| {
            let (front, back) = (w[0], w[1]);
            let d = [front[0] - back[0], front[1] - back[1], front[2] - back[2]];
            let yaw = d[1].atan2(d[0]);
            let pitch = -d[2].atan2(d[0].hypot(d[1]));
            (
                format!("link_{}", i + 1),
                front,
                fx::yaw_pitch_quat(yaw, pitch),
            )
        })
        .collect()
}

fn door_leaf(d: &DoorInfo, angle_rad: f64) -> Value {
    let a = angle_rad * d.opening_sign;
    let (s, c) = a.sin_cos();
    let dir = [
        d.closed_direction[0] * c - d.closed_direction[1] * s,
        d.closed_direction[0] * s + d.closed_direction[1] * c,
    ];
    let center = [
        d.hinge[0] + 0.5 * d.width_m * dir[0],
        d.hinge[1] + 0.5 * d.width_m * dir[1],
        0.5 * d.height_m,
    ];
    fx::cube(
        center,
        [d.width_m, 0.03, d.height_m],
        dir[1].atan2(dir[0]),
        fx::color("#8c564b", 0.8),
    )
}

/// The channels of a run's export, topic and schema, in order: the MCAP export and the live
/// view (`telemetry::live`) advertise the same. `has_truth`: the run reports the simulator's
/// truth (then `/robot/estimate` is apart from `/robot/body`).
pub fn channels(h: &Header, has_truth: bool) -> Vec<(&'static str, Value)> {
    let mut out = Vec::new();
    let mut push = |topic: &'static str, schema: &Value| out.push((topic, schema.clone()));
    let door = h.world.door.as_ref();
    let num = fx::number_schema;
    let nums = fx::numbers_schema;
    let text = fx::string_schema;
    push("/tf", &fx::frame_transforms_schema());
    let scene = fx::scene_update_schema();
    push("/robot/body", &scene);
    if has_truth {
        push("/robot/estimate", &scene);
    }
    push("/world/walls", &scene);
    if door.is_some() {
        push("/world/door", &scene);
        push(
            "/door",
            &fx::series_schema(
                "serpens.Door",
                &[("angle_rad", num()), ("angle_deg", num())],
            ),
        );
    }
    push(
        "/evaluation",
        &fx::series_schema(
            "serpens.Evaluation",
            &[
                ("phase", text()),
                ("v1", num()),
                ("v2", num()),
                ("v3", num()),
                ("v1_weighted", num()),
                ("v2_weighted", num()),
                ("v3_weighted", num()),
                ("u_norm", num()),
            ],
        ),
    );
    push(
        "/mode",
        &fx::series_schema(
            "serpens.Mode",
            &[
                ("mode", text()),
                ("grounded", nums()),
                ("grounded_count", num()),
                ("phase", text()),
                ("controller", text()),
            ],
        ),
    );
    push(
        "/joints",
        &fx::series_schema(
            "serpens.Joints",
            &[
                ("measured_rad", nums()),
                ("commanded_rad", nums()),
                ("ratio_of_limit", nums()),
            ],
        ),
    );
    push(
        "/poses",
        &fx::series_schema(
            "serpens.Poses",
            &[
                ("head_estimate", nums()),
                ("head_target", fx::optional_numbers_schema()),
                ("head_truth", fx::optional_numbers_schema()),
                ("tail_estimate", nums()),
                ("tail_target", fx::optional_numbers_schema()),
                ("tail_truth", fx::optional_numbers_schema()),
            ],
        ),
    );
    push("/events", &fx::log_schema());
    if h.forces {
        push(
            "/forces",
            &fx::series_schema(
                "serpens.Forces",
                &[
                    ("hook_pull_n", num()),
                    ("door_push_n", num()),
                    ("wheel_normal_n", nums()),
                    ("wheel_slip_m_s", nums()),
                    ("joint_torque_n_m", nums()),
                ],
            ),
        );
    }
    out
}

/// The messages of the world at the start of a run (the walls), at mission time `t0`.
pub fn start_messages(h: &Header, t0: f64) -> Vec<(&'static str, Value)> {
    let walls: Vec<Value> = h
        .world
        .segments
        .iter()
        .map(|s| {
            let d = [s.b[0] - s.a[0], s.b[1] - s.a[1]];
            let center = [
                0.5 * (s.a[0] + s.b[0]),
                0.5 * (s.a[1] + s.b[1]),
                0.5 * s.height_m,
            ];
            fx::cube(
                center,
                [d[0].hypot(d[1]), 0.02, s.height_m],
                d[1].atan2(d[0]),
                fx::color("#7f7f7f", 0.6),
            )
        })
        .collect();
    vec![(
        "/world/walls",
        fx::scene_update(vec![fx::entity(t0, "world", "walls", vec![], walls)]),
    )]
}

/// The messages of one tick, topic and JSON payload, each stamped with the tick's time `t.t`.
pub fn tick_messages(h: &Header, t: &TickRecord, has_truth: bool) -> Vec<(&'static str, Value)> {
    let mut out = Vec::new();
    let door = h.world.door.as_ref();
    let thickness = 2.0 * h.robot.body_radius_m;
    let body = body_of(t);
    let transforms: Vec<Value> = link_frames(body)
        .into_iter()
        .map(|(child, p, q)| fx::frame_transform(t.t, "world", &child, p, q))
        .collect();
    out.push(("/tf", json!({ "transforms": transforms })));
    let line = fx::line_strip(body, thickness, fx::color("#1f77b4", 1.0));
    out.push((
        "/robot/body",
        fx::scene_update(vec![fx::entity(t.t, "world", "body", vec![line], vec![])]),
    ));
    if has_truth {
        let line = fx::line_strip(&t.estimate_body, 0.01, fx::color("#ff7f0e", 1.0));
        out.push((
            "/robot/estimate",
            fx::scene_update(vec![fx::entity(
                t.t,
                "world",
                "estimate",
                vec![line],
                vec![],
            )]),
        ));
    }
    let angle = t.truth.as_ref().and_then(|tr| tr.door_angle_rad);
    if let Some(d) = door {
        let a = angle.unwrap_or(0.0);
        out.push((
            "/world/door",
            fx::scene_update(vec![fx::entity(
                t.t,
                "world",
                "door",
                vec![],
                vec![door_leaf(d, a)],
            )]),
        ));
        if angle.is_some() {
            out.push((
                "/door",
                json!({"angle_rad": a, "angle_deg": a.to_degrees()}),
            ));
        }
    }
    out.push((
        "/evaluation",
        json!({
            "phase": t.phase,
            "v1": t.v[0], "v2": t.v[1], "v3": t.v[2],
            "v1_weighted": t.v_weighted[0], "v2_weighted": t.v_weighted[1],
            "v3_weighted": t.v_weighted[2], "u_norm": t.u_norm,
        }),
    ));
    let grounded: Vec<f64> = t
        .mode
        .chars()
        .map(|c| if c == 'G' { 1.0 } else { 0.0 })
        .collect();
    out.push((
        "/mode",
        json!({
            "mode": t.mode,
            "grounded_count": grounded.iter().sum::<f64>(),
            "grounded": grounded,
            "phase": t.phase,
            "controller": t.controller,
        }),
    ));
    let ratio: Vec<f64> = t
        .joints_measured
        .iter()
        .zip(&h.robot.joint_limits_rad)
        .map(|(p, l)| p.abs() / l)
        .collect();
    out.push((
        "/joints",
        json!({
            "measured_rad": t.joints_measured,
            "commanded_rad": t.joints_commanded,
            "ratio_of_limit": ratio,
        }),
    ));
    let truth = t.truth.as_ref().map(|tr| &tr.poses);
    out.push((
        "/poses",
        json!({
            "head_estimate": t.estimate.head,
            "head_target": t.target.head,
            "head_truth": truth.map(|p| p.head),
            "tail_estimate": t.estimate.tail,
            "tail_target": t.target.tail,
            "tail_truth": truth.map(|p| p.tail),
        }),
    ));
    for e in &t.events {
        out.push(("/events", fx::log(t.t, e)));
    }
    if let Some(f) = t.truth.as_ref().and_then(|tr| tr.forces.as_ref()) {
        out.push((
            "/forces",
            json!({
                "hook_pull_n": f.hook_pull_n,
                "door_push_n": f.door_push_n,
                "wheel_normal_n": f.wheel_normal_n,
                "wheel_slip_m_s": f.wheel_slip_m_s,
                "joint_torque_n_m": f.joint_torque_n_m,
            }),
        ));
    }
    out
}

/// Writes the telemetry as MCAP, each chunk compressed with zstd.
pub fn write_mcap<W: Write + Seek>(tel: &Telemetry, w: W) -> ::mcap::McapResult<ExportStats> {
    let writer = ::mcap::WriteOptions::new()
        .compression(Some(::mcap::Compression::Zstd))
        .profile("")
        .create(w)?;
    let mut out = Out {
        w: writer,
        channels: BTreeMap::new(),
        stats: ExportStats {
            messages: BTreeMap::new(),
        },
    };
    let h = &tel.header;
    let has_truth = tel.ticks.iter().any(|t| t.truth.is_some());
    for (topic, schema) in channels(h, has_truth) {
        out.channel(topic, &schema)?;
    }
    let mut meta = BTreeMap::new();
    meta.insert("mission".to_string(), h.mission.clone());
    meta.insert("backend".to_string(), h.backend.clone());
    meta.insert(
        "robot".to_string(),
        serde_json::to_string(&h.robot).unwrap_or_default(),
    );
    if let Some(s) = &tel.summary {
        meta.insert(
            "summary".to_string(),
            serde_json::to_string(s).unwrap_or_default(),
        );
    }
    out.w.write_metadata(&::mcap::records::Metadata {
        name: "serpens".into(),
        metadata: meta,
    })?;

    let t0 = tel.ticks.first().map_or(0.0, |t| t.t);
    for (topic, msg) in start_messages(h, t0) {
        out.write(topic, t0, &msg)?;
    }
    for t in &tel.ticks {
        for (topic, msg) in tick_messages(h, t, has_truth) {
            out.write(topic, t.t, &msg)?;
        }
    }
    out.w.finish()?;
    Ok(out.stats)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn link_frames_start_at_the_head_side_end() {
        let body = [[1.0, 0.0, 0.0], [0.0, 0.0, 0.0], [0.0, -1.0, 0.0]];
        let f = link_frames(&body);
        assert_eq!(f.len(), 2);
        assert_eq!(f[0].0, "link_1");
        assert_eq!(f[0].1, [1.0, 0.0, 0.0]);
        // link_2 points from (0,-1) to (0,0): yaw +90°.
        let q = f[1].2;
        approx::assert_relative_eq!(q[2], (std::f64::consts::FRAC_PI_4).sin(), epsilon = 1e-12);
    }

    #[test]
    fn a_world_with_a_door_gets_door_and_wall_channels() {
        use crate::telemetry::record::*;
        let header = Header {
            schema_version: 1,
            mission: "door".into(),
            backend: "sim".into(),
            robot: RobotInfo {
                name: "r".into(),
                n: 1,
                n_h: 0,
                link_length_m: 1.0,
                wheel_radius_m: 0.04,
                body_radius_m: 0.045,
                joint_limits_rad: vec![1.0],
                joint_thresholds_rad: vec![0.5],
            },
            world: WorldInfo {
                segments: vec![SegmentInfo {
                    kind: "wall".into(),
                    a: [0.0, 1.0],
                    b: [2.0, 1.0],
                    height_m: 1.0,
                }],
                door: Some(DoorInfo {
                    hinge: [2.0, 1.0],
                    closed_direction: [1.0, 0.0],
                    opening_sign: 1.0,
                    width_m: 0.8,
                    height_m: 2.0,
                    knob_height_m: 1.0,
                    described: None,
                }),
                placement_error: None,
            },
            t_s: 0.1,
            w_v: [1.0; 3],
            phases: vec!["p".into()],
            forces: false,
        };
        let ticks: Vec<TickRecord> = (0..3)
            .map(|i| TickRecord {
                t: 0.1 * i as f64,
                mode: "GG".into(),
                estimate_body: vec![[2.0, 0.0, 0.0], [1.0, 0.0, 0.0], [0.0, 0.0, 0.0]],
                truth: Some(TruthRecord {
                    body: vec![[2.0, 0.0, 0.0], [1.0, 0.0, 0.0], [0.0, 0.0, 0.0]],
                    door_angle_rad: Some(0.1 * i as f64),
                    ..Default::default()
                }),
                ..Default::default()
            })
            .collect();
        let tel = Telemetry {
            header,
            ticks,
            summary: None,
        };
        let mut buf = std::io::Cursor::new(Vec::new());
        let stats = write_mcap(&tel, &mut buf).unwrap();
        assert_eq!(stats.messages["/world/door"], 3);
        assert_eq!(stats.messages["/door"], 3);
        assert_eq!(stats.messages["/world/walls"], 1);
        assert!(
            !stats.messages.contains_key("/forces"),
            "no forces in the truth"
        );
        let bytes = buf.into_inner();
        let mut last_door = None;
        for m in ::mcap::MessageStream::new(&bytes).unwrap() {
            let m = m.unwrap();
            if m.channel.topic == "/world/door" {
                last_door = Some(serde_json::from_slice::<Value>(&m.data).unwrap());
            }
        }
        // At 0.2 rad the leaf's centre is 0.4 m from the hinge along the turned direction.
        let door = last_door.unwrap();
        let c = &door["entities"][0]["cubes"][0]["pose"]["position"];
        approx::assert_relative_eq!(
            c["x"].as_f64().unwrap(),
            2.0 + 0.4 * 0.2_f64.cos(),
            epsilon = 1e-6
        );
        approx::assert_relative_eq!(
            c["y"].as_f64().unwrap(),
            1.0 + 0.4 * 0.2_f64.sin(),
            epsilon = 1e-6
        );
    }

    #[test]
    fn the_forces_topic_follows_the_headers_forces_field_not_the_backend_name() {
        use crate::telemetry::record::*;
        let tick = |i: usize| TickRecord {
            t: 0.1 * i as f64,
            mode: "G".into(),
            estimate_body: vec![[0.0; 3], [-1.0, 0.0, 0.0]],
            truth: Some(TruthRecord {
                forces: Some(ForceRecord {
                    hook_pull_n: 1.5,
                    wheel_normal_n: vec![9.8],
                    wheel_slip_m_s: vec![0.0],
                    joint_torque_n_m: vec![0.25],
                    ..Default::default()
                }),
                ..Default::default()
            }),
            ..Default::default()
        };
        let export = |backend: &str, forces: bool| {
            let header = Header {
                schema_version: 1,
                mission: "m".into(),
                backend: backend.into(),
                robot: RobotInfo {
                    name: "r".into(),
                    n: 1,
                    n_h: 0,
                    link_length_m: 1.0,
                    wheel_radius_m: 0.04,
                    body_radius_m: 0.045,
                    joint_limits_rad: vec![1.0],
                    joint_thresholds_rad: vec![0.5],
                },
                world: WorldInfo::default(),
                t_s: 0.1,
                w_v: [1.0; 3],
                phases: vec!["p".into()],
                forces,
            };
            let tel = Telemetry {
                header,
                ticks: (0..4).map(tick).collect(),
                summary: None,
            };
            let mut buf = std::io::Cursor::new(Vec::new());
            let stats = write_mcap(&tel, &mut buf).unwrap();
            (stats.messages.get("/forces").copied(), buf.into_inner())
        };
        // Any backend that says it reports forces gets the topic, one message per tick.
        let (count, bytes) = export("some_backend", true);
        assert_eq!(count, Some(4));
        let pull = ::mcap::MessageStream::new(&bytes)
            .unwrap()
            .map(|m| m.unwrap())
            .find(|m| m.channel.topic == "/forces")
            .map(|m| serde_json::from_slice::<Value>(&m.data).unwrap()["hook_pull_n"].clone());
        assert_eq!(pull, Some(json!(1.5)));
        // The name alone does not: without the field, no channel.
        assert_eq!(export("physics", false).0, None);
    }
}
