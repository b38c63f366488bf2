//! `serpens export --mcap`: the head-circle run read back with the mcap crate's reader.

use std::collections::BTreeMap;
use std::path::Path;
use std::process::Command;

use serpens::mission::launch::{run_in_sim, RunOptions, SimRun};
use serpens::telemetry::Telemetry;

#[test]
fn head_circle_exports_frames_scene_and_series() {
    let out = std::env::temp_dir().join(format!("serpens-mcap-{}", std::process::id()));
    let opts = SimRun::from(RunOptions {
        out_dir: Some(out.clone()),
        ..Default::default()
    });
    let mission = Path::new(env!("CARGO_MANIFEST_DIR")).join("missions/head_circle.yaml");
    run_in_sim(&mission, &opts, &mut |_| {}).expect("mission runs");
    let telemetry = out.join("telemetry.jsonl");
    let mcap_path = out.join("run.mcap");
    let status = Command::new(env!("CARGO_BIN_EXE_serpens"))
        .arg("export")
        .arg(&telemetry)
        .arg("--mcap")
        .arg(&mcap_path)
        .status()
        .expect("serpens runs");
    assert!(status.success());

    let tel = Telemetry::read(&telemetry).unwrap();
    let ticks = tel.ticks.len() as u64;
    let events: u64 = tel.ticks.iter().map(|t| t.events.len() as u64).sum();
    assert!(ticks > 100 && events > 0);

    let bytes = std::fs::read(&mcap_path).unwrap();
    let summary = mcap::Summary::read(&bytes)
        .unwrap()
        .expect("a summary section");
    let topics: BTreeMap<String, (String, String, String)> = summary
        .channels
        .values()
        .map(|c| {
            let s = c.schema.as_ref().expect("every channel has a schema");
            (
                c.topic.clone(),
                (
                    s.name.clone(),
                    s.encoding.clone(),
                    c.message_encoding.clone(),
                ),
            )
        })
        .collect();
    // head_circle has no door and no walls, but ground truth (simulator).
    let expected = [
        ("/tf", "foxglove.FrameTransforms"),
        ("/robot/body", "foxglove.SceneUpdate"),
        ("/robot/estimate", "foxglove.SceneUpdate"),
        ("/world/walls", "foxglove.SceneUpdate"),
        ("/evaluation", "serpens.Evaluation"),
        ("/mode", "serpens.Mode"),
        ("/joints", "serpens.Joints"),
        ("/poses", "serpens.Poses"),
        ("/events", "foxglove.Log"),
    ];
    assert_eq!(topics.keys().cloned().collect::<Vec<_>>(), {
        let mut v: Vec<String> = expected.iter().map(|(t, _)| t.to_string()).collect();
        v.sort();
        v
    });
    for (topic, schema) in expected {
        let (name, encoding, msg_enc) = &topics[topic];
        assert_eq!(name, schema, "{topic}");
        assert_eq!(encoding, "jsonschema", "{topic}");
        assert_eq!(msg_enc, "json", "{topic}");
    }
    // Every chunk is zstd-compressed, and compression pays: the chunks shrink to less than half.
    assert!(!summary.chunk_indexes.is_empty());
    for c in &summary.chunk_indexes {
        assert_eq!(c.compression, "zstd");
        assert!(
            2 * c.compressed_size < c.uncompressed_size,
            "{} of {} bytes",
            c.compressed_size,
            c.uncompressed_size
        );
    }
    // Each schema is a JSON Schema object titled with its name.
    for s in summary.schemas.values() {
        let v: serde_json::Value = serde_json::from_slice(&s.data).unwrap();
        assert_eq!(v["title"], s.name.as_str());
        assert_eq!(v["type"], "object");
    }

    // Message counts: one per tick on every per-tick topic, one walls update, one log per event.
    let mut counts: BTreeMap<String, u64> = BTreeMap::new();
    let mut first_tf = None;
    for m in mcap::MessageStream::new(&bytes).unwrap() {
        let m = m.unwrap();
        *counts.entry(m.channel.topic.clone()).or_default() += 1;
        if m.channel.topic == "/tf" && m.log_time == 0 {
            first_tf = Some(m.data.into_owned());
        }
    }
    for topic in [
        "/tf",
        "/robot/body",
        "/robot/estimate",
        "/evaluation",
        "/mode",
        "/joints",
        "/poses",
    ] {
        assert_eq!(counts[topic], ticks, "{topic}");
    }
    assert_eq!(counts["/world/walls"], 1);
    assert_eq!(counts["/events"], events);
    let stats = summary.stats.expect("statistics");
    assert_eq!(stats.message_count, counts.values().sum::<u64>());

    // The first FrameTransforms: link_k starts at body point k−1 of the first tick, x along it.
    let msg: serde_json::Value =
        serde_json::from_slice(&first_tf.expect("a /tf at t = 0")).unwrap();
    let transforms = msg["transforms"].as_array().unwrap();
    let body = &tel.ticks[0].truth.as_ref().unwrap().body;
    assert_eq!(transforms.len(), 2 * tel.header.robot.n);
    assert_eq!(transforms.len() + 1, body.len());
    for (k, tf) in transforms.iter().enumerate() {
        assert_eq!(tf["parent_frame_id"], "world");
        assert_eq!(tf["child_frame_id"], format!("link_{}", k + 1));
        assert_eq!(tf["timestamp"], serde_json::json!({"sec": 0, "nsec": 0}));
        let p = [
            &tf["translation"]["x"],
            &tf["translation"]["y"],
            &tf["translation"]["z"],
        ]
        .map(|v| v.as_f64().unwrap());
        for i in 0..3 {
            approx::assert_relative_eq!(p[i], body[k][i], epsilon = 1e-6);
        }
        let q = [
            &tf["rotation"]["x"],
            &tf["rotation"]["y"],
            &tf["rotation"]["z"],
            &tf["rotation"]["w"],
        ]
        .map(|v| v.as_f64().unwrap());
        let x_axis = [
            1.0 - 2.0 * (q[1] * q[1] + q[2] * q[2]),
            2.0 * (q[0] * q[1] + q[2] * q[3]),
            2.0 * (q[0] * q[2] - q[1] * q[3]),
        ];
        let d: Vec<f64> = (0..3).map(|i| body[k][i] - body[k + 1][i]).collect();
        let len = d.iter().map(|v| v * v).sum::<f64>().sqrt();
        approx::assert_relative_eq!(len, tel.header.robot.link_length_m, epsilon = 1e-3);
        for i in 0..3 {
            approx::assert_relative_eq!(x_axis[i], d[i] / len, epsilon = 1e-6);
        }
    }
    let _ = std::fs::remove_dir_all(&out);
}
