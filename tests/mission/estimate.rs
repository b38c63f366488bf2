//! The head estimate's source: the mission's `estimate:` field (both front ends) and the run's
//! option (`RunOptions::estimate_source`, `serpens run --estimate`), which overrides it.

use crate::common::{self, root};

use std::path::{Path, PathBuf};

use serpens::backend::sim::SimParams;
use serpens::control::EstimateSource;
use serpens::mission::launch::{run_in_sim, RunOptions, SimRun};
use serpens::mission::Mission;
use serpens::telemetry::Telemetry;

/// `missions/head_circle.yaml` with its files named absolutely and `extra` appended, written to
/// a folder of this test.
fn head_circle_with(tag: &str, extra: &str) -> PathBuf {
    let text = std::fs::read_to_string(root().join("missions/head_circle.yaml")).unwrap();
    let robots = root().join("missions/robots/paper_snake15.yaml");
    let worlds = root().join("missions/worlds/open_floor.yaml");
    let text = text
        .replace(
            "robot: robots/paper_snake15.yaml",
            &format!("robot: {}", robots.display()),
        )
        .replace(
            "world: worlds/open_floor.yaml",
            &format!("world: {}", worlds.display()),
        );
    assert!(
        text.contains(&robots.display().to_string()),
        "robot line replaced"
    );
    let dir = common::out_dir("mission-estimate", tag);
    std::fs::create_dir_all(&dir).unwrap();
    let path = dir.join("head_circle.yaml");
    std::fs::write(&path, format!("{text}{extra}")).unwrap();
    path
}

/// Runs `mission` for 4 s on the simulator with lagging servos (a first-order lag of 1 s:
/// the joints trail their goals, so the commanded input runs ahead of the joint motion) and
/// returns the estimated head of every tick and the summary's largest estimate error (m).
fn lagging_run(mission: &Path, tag: &str, source: Option<EstimateSource>) -> (Vec<[f64; 6]>, f64) {
    let out = common::out_dir("mission-estimate-run", tag);
    let opts = SimRun {
        run: RunOptions {
            out_dir: Some(out.clone()),
            time_limit_s: Some(4.0),
            estimate_source: source,
            ..Default::default()
        },
        realtime: false,
        sim: Some(SimParams {
            servo_lag_s: 1.0,
            ..Default::default()
        }),
    };
    let (_, summary) = run_in_sim(mission, &opts, &mut |_| {}).expect("mission runs");
    let t = Telemetry::read(&out.join("telemetry.jsonl")).expect("telemetry reads");
    let heads = t.ticks.iter().map(|k| k.estimate.head).collect();
    let err = summary
        .max_estimate_error_m
        .expect("the simulator reports the estimate error");
    (heads, err)
}

#[test]
fn the_estimate_source_reaches_the_runner_and_the_run_overrides_the_mission() {
    let plain = head_circle_with("plain", "");
    let measured = head_circle_with("measured", "estimate: measured\n");
    let (commanded_heads, commanded_err) = lagging_run(&plain, "default", None);
    let (option_heads, option_err) = lagging_run(&plain, "option", Some(EstimateSource::Measured));
    let (field_heads, _) = lagging_run(&measured, "field", None);
    let (overridden_heads, _) =
        lagging_run(&measured, "overridden", Some(EstimateSource::Commanded));

    // The run's option and the mission's field choose the same estimate; the run's choice wins
    // over the mission's.
    assert_eq!(option_heads, field_heads);
    assert_eq!(overridden_heads, commanded_heads);
    // Where the joints lag, the measured estimate is another estimate, and closer to the truth:
    // the commanded one integrates motion the joints have not made yet.
    assert_ne!(option_heads, commanded_heads);
    assert!(
        option_err < 0.5 * commanded_err,
        "largest estimate error: measured {option_err} m, commanded {commanded_err} m"
    );
}

#[test]
fn both_front_ends_read_the_estimate_field() {
    let dir = common::out_dir("mission-estimate", "fronts");
    std::fs::create_dir_all(&dir).unwrap();
    let robot = root().join("missions/robots/paper_snake15.yaml");
    let phase = "phases:\n  - { name: wait, controller: hold, transitions: [{ timeout_s: 0.3, next: done }] }\n";
    let yaml = |name: &str, extra: &str| {
        let path = dir.join(format!("{name}.yaml"));
        std::fs::write(
            &path,
            format!("name: est\nrobot: {}\n{extra}{phase}", robot.display()),
        )
        .unwrap();
        path
    };
    let rhai = |name: &str, extra: &str| {
        let path = dir.join(format!("{name}.rhai"));
        std::fs::write(
            &path,
            format!(
                "let m = mission(\"est\");\nm.robot(\"{}\");\n{extra}m.phase(#{{ name: \"wait\", \
                 controller: \"hold\", transitions: [#{{ timeout_s: 0.3, next: \"done\" }}] }});\n",
                robot.display()
            ),
        )
        .unwrap();
        path
    };
    let y = Mission::load(&yaml("measured", "estimate: measured\n")).expect("yaml loads");
    let r = Mission::load(&rhai("measured", "m.estimate(\"measured\");\n")).expect("rhai loads");
    assert_eq!(y.estimate, Some(EstimateSource::Measured));
    assert_eq!(r.estimate, Some(EstimateSource::Measured));
    let y = Mission::load(&yaml("commanded", "estimate: commanded\n")).expect("yaml loads");
    assert_eq!(y.estimate, Some(EstimateSource::Commanded));
    let y = Mission::load(&yaml("none", "")).expect("yaml loads");
    let r = Mission::load(&rhai("none", "")).expect("rhai loads");
    assert_eq!((y.estimate, r.estimate), (None, None));

    // A source that is neither is refused, naming the field, at its line.
    let e = Mission::load(&yaml("bad", "estimate: guessed\n")).expect_err("refused");
    let msg = e.to_string();
    assert!(msg.contains("estimate") && msg.contains("guessed"), "{msg}");
    assert!(msg.contains(":3:"), "{msg}");
    let e = Mission::load(&rhai("bad", "m.estimate(\"guessed\");\n")).expect_err("refused");
    let msg = e.to_string();
    assert!(msg.contains("estimate") && msg.contains("guessed"), "{msg}");
    assert!(msg.contains(":3:"), "{msg}");
}
