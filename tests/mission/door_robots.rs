//! The door mission on robots other than the paper's: the same file, only its `robot:` line
//! changed. The phase-1 modes are Table 3's `s1` where the robot file has it and generated from
//! the robot otherwise; a robot that tips with its head part raised is diagnosed from the
//! simulator's truth (the run cannot know it, so it aborts for the mission's own reason).

use std::path::{Path, PathBuf};

use serpens::backend::sim::World;
use serpens::kinematics::mode::{enumerate, spread_set};
use serpens::kinematics::ModelPhase;
use serpens::mission::launch::{run_in_sim, RunOptions, SimRun};
use serpens::mission::{ControllerSpec, Mission};
use serpens::robot::Robot;
use serpens::telemetry::Telemetry;

fn root() -> &'static Path {
    Path::new(env!("CARGO_MANIFEST_DIR"))
}

/// A copy of `missions/door_pass.yaml` with robot `robot` (a shipped robot file), written next
/// to the original so that its relative paths resolve; the caller removes it.
fn door_mission_with(robot: &str, tag: &str) -> PathBuf {
    let text = std::fs::read_to_string(root().join("missions/door_pass.yaml")).expect("mission");
    let from = "robot: robots/paper_snake15.yaml";
    assert!(text.contains(from));
    let path = root()
        .join("missions")
        .join(format!(".{tag}-{}.yaml", std::process::id()));
    std::fs::write(
        &path,
        text.replacen(from, &format!("robot: robots/{robot}"), 1),
    )
    .expect("write mission");
    path
}

/// The phase-1 candidates each robot gets from the one mission file.
#[test]
fn the_door_mission_takes_table_3_or_modes_derived_from_the_robot() {
    for (file, k_expected) in [("paper_snake15.yaml", None), ("snake10_h3.yaml", Some(5))] {
        let path = door_mission_with(file, "modes");
        let m = Mission::load(&path);
        let _ = std::fs::remove_file(&path);
        let m = m.expect("the door mission compiles for every shipped robot");
        let robot = Robot::load(&root().join("missions/robots").join(file)).expect("robot");
        for phase in m.phases.iter().filter(|p| p.name != "enter") {
            let ControllerSpec::HeadPose { modes, .. } = &phase.controller else {
                continue;
            };
            let got = modes
                .resolve(&robot, ModelPhase::HeadPose)
                .expect("resolves");
            let want = match k_expected {
                None => robot.mode_set("s1").expect("s1").1.to_vec(),
                Some(k) => spread_set(
                    &enumerate(robot.n, robot.n_h, robot.n_c, ModelPhase::HeadPose),
                    k,
                ),
            };
            assert_eq!(got, want, "{file}, phase {}", phase.name);
            assert!(!got.is_empty());
        }
    }
}

/// `snake10_h3` tips when its head part is raised: the settled support leaves wheels the
/// commanded mode grounds off the floor. The run ends on the mission's own reason, and the
/// summary's diagnosis names the cause from the truth.
#[test]
fn a_robot_that_tips_with_its_head_raised_is_diagnosed() {
    let path = door_mission_with("snake10_h3.yaml", "tips");
    let out = std::env::temp_dir().join(format!("serpens-door-tips-{}", std::process::id()));
    let opts = SimRun::from(RunOptions {
        out_dir: Some(out.clone()),
        ..Default::default()
    });
    let result = run_in_sim(&path, &opts, &mut |_| {});
    let _ = std::fs::remove_file(&path);
    let telemetry = Telemetry::read(&out.join("telemetry.jsonl"));
    let _ = std::fs::remove_dir_all(&out);
    let (_, summary) = result.expect("mission runs");
    let telemetry = telemetry.expect("telemetry reads");
    assert_ne!(summary.outcome, "passed", "{}", summary.reason);
    // The truth's sentence comes first, then what the run measured (V2, V3, limits).
    let from_truth = summary
        .diagnosis
        .iter()
        .filter(|d| d.starts_with("true ground contact"))
        .count();
    assert_eq!(from_truth, 1, "{:?}", summary.diagnosis);
    let d = &summary.diagnosis[0];
    assert!(
        d.starts_with("true ground contact differed from the commanded mode from t = ")
            && d.contains("off the ground: the robot tips with its head part raised"),
        "{d}"
    );
    // The report shows the diagnosis and the door the run used (the paper door's file).
    let html = serpens::telemetry::report::render(&telemetry);
    assert!(html.contains("<h2>Diagnosis</h2>"));
    assert!(html.contains("true ground contact differed from the commanded mode"));
    let door = World::load(&root().join("missions/worlds/paper_door.yaml"))
        .expect("world")
        .door
        .expect("door");
    let door_section = &html[html.find("<h2>Door</h2>").expect("door section")..];
    for text in [
        "<th>hinge side (seen from outside)</th><td>left</td>".to_string(),
        format!("<td>{:.3} m</td>", door.width_m),
        format!(
            "{:.3} m from the hinge ({:.3} m from the free edge), at {:.3} m, {:.3} m off the leaf",
            door.knob_distance_m,
            door.width_m - door.knob_distance_m,
            door.knob_height_m,
            door.knob_standoff_m
        ),
        format!("<td>{:.2} N</td>", door.closing_force_n),
    ] {
        assert!(door_section.contains(&text), "{text}");
    }
    // The paper door's placement error is zero: no row for it.
    assert!(!door_section.contains("placement error"));
}

/// The paper robot cut to 8 wheel pairs takes the door start and hooks the knob, but has too
/// little body behind its head part to bring its tail through the gap while the head holds the
/// door: the start check (`serpens check`, and `serpens run` before it starts) says so, with
/// the numbers. The paper robot itself gets no such warning.
#[test]
fn a_robot_too_short_for_the_gap_is_warned_of_at_the_start() {
    let paper =
        std::fs::read_to_string(root().join("missions/robots/paper_snake15.yaml")).expect("robot");
    // Eight wheel pairs, without Table 3's sets (their modes have 15 wheels).
    let without_sets = &paper[..paper.find("mode_sets:").expect("mode sets")];
    let short = without_sets.replacen("wheel_pairs: 15 ", "wheel_pairs: 8 ", 1);
    assert_ne!(short, without_sets);
    let name = format!(".short8-{}.yaml", std::process::id());
    let robot_path = root().join("missions/robots").join(&name);
    std::fs::write(&robot_path, short).expect("write robot");
    let mission = door_mission_with(&name, "gap");
    let warnings = serpens::preview::start_check(&mission, None);
    let _ = std::fs::remove_file(&mission);
    let _ = std::fs::remove_file(&robot_path);
    let warnings = warnings.expect("the start posture exists");
    let gap: Vec<&String> = warnings
        .start
        .iter()
        .filter(|w| w.contains("too short for the door's gap"))
        .collect();
    assert_eq!(gap.len(), 1, "{warnings:?}");
    // 10 links of 0.0985 m behind joint 6; the paper door's knob puts joint 6 0.659 m out.
    assert!(
        gap[0].contains("0.985 m of body behind its head part (joint 6 to the tail tip)")
            && gap[0].contains("stands 0.659 m in front of the wall"),
        "{}",
        gap[0]
    );
    let mission = door_mission_with("paper_snake15.yaml", "nogap");
    let warnings = serpens::preview::start_check(&mission, None);
    let _ = std::fs::remove_file(&mission);
    let findings = warnings.expect("starts");
    assert!(
        findings.start.is_empty() && findings.targets.is_empty(),
        "{findings:?}"
    );
}
