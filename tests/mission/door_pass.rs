//! The door-passing mission on the simulator: the paper's experiment end to end.
//!
//! What a successful run must show, checked on the simulator's truth: every link inside and the
//! door closed again (`passed`), no collision with walls or door frame, every joint within its
//! limit, V2 and V3 positive, the hook holding the knob through the whole pull, and the door
//! handed over to the body open: when the hook lets go, the leaf comes to rest on the body while
//! the doorway is still open wider than the body.

use crate::common;

use std::path::{Path, PathBuf};

use serpens::mission::launch::{run_in_sim, RunOptions, SimRun};
use serpens::telemetry::{Summary, Telemetry, TickRecord};

fn run(mission: &str, operator: Option<&str>, world: Option<PathBuf>) -> (Summary, Telemetry) {
    let root = Path::new(env!("CARGO_MANIFEST_DIR"));
    let out = std::env::temp_dir().join(format!(
        "serpens-{mission}-{}-{}",
        std::process::id(),
        world.is_some()
    ));
    let opts = SimRun::from(RunOptions {
        out_dir: Some(out.clone()),
        operator: operator.map(|o| root.join(o)),
        world,
        ..Default::default()
    });
    let (_, summary) = run_in_sim(&root.join(mission), &opts, &mut |_| {}).expect("mission runs");
    let t = Telemetry::read(&out.join("telemetry.jsonl")).expect("telemetry reads");
    let _ = std::fs::remove_dir_all(&out);
    (summary, t)
}

/// Runs a copy of the door mission with one line replaced, written next to the original so
/// that its relative robot and world paths resolve.
fn run_variant(name: &str, from: &str, to: &str) -> (Summary, Telemetry) {
    let root = Path::new(env!("CARGO_MANIFEST_DIR"));
    let text = std::fs::read_to_string(root.join("missions/door_pass.yaml")).expect("mission");
    assert!(text.contains(from), "{from}");
    let path = root
        .join("missions")
        .join(format!(".{name}-{}.yaml", std::process::id()));
    std::fs::write(&path, text.replacen(from, to, 1)).expect("write mission");
    let out = std::env::temp_dir().join(format!("serpens-{name}-{}", std::process::id()));
    let opts = SimRun::from(RunOptions {
        out_dir: Some(out.clone()),
        ..Default::default()
    });
    let result = run_in_sim(&path, &opts, &mut |_| {});
    let _ = std::fs::remove_file(&path);
    let (_, summary) = result.expect("mission runs");
    let t = Telemetry::read(&out.join("telemetry.jsonl")).expect("telemetry");
    let _ = std::fs::remove_dir_all(&out);
    (summary, t)
}

/// The first tick from phase `from` on in which the hook does not hold the knob.
pub fn first_tick_without_knob<'a>(t: &'a Telemetry, from: &str) -> Option<&'a TickRecord> {
    t.ticks
        .iter()
        .skip_while(|k| k.phase != from)
        .find(|k| k.hook != "engaged")
}

/// What must hold when the hook hands the door over to the body, on the simulator's truth:
/// after the hook lets go of the knob (the first tick from the pull on without it), the leaf
/// comes to rest on the body before its free edge has swung back to less than the body's width
/// (two body radii) from its closed place, so the doorway stays open for the body. (A hook that
/// lets go with the tail still out of the leaf's way lets the door shut.)
pub fn assert_door_handed_over_open(t: &Telemetry) {
    let root = Path::new(env!("CARGO_MANIFEST_DIR"));
    let world = serpens::backend::sim::World::load(&root.join("missions/worlds/paper_door.yaml"))
        .expect("world");
    let width_m = world.door.expect("door").width_m;
    let robot = serpens::robot::Robot::load(&root.join("missions/robots/paper_snake15.yaml"))
        .expect("robot");
    let body_width_m = 2.0 * robot.body_radius_m;
    let after: Vec<_> = t
        .ticks
        .iter()
        .skip_while(|k| k.phase != "pull")
        .skip_while(|k| k.hook == "engaged")
        .collect();
    let let_go = after.first().expect("the hook lets go");
    let mut rested = false;
    for k in &after {
        let tr = k.truth.as_ref().expect("truth");
        let angle = tr.door_angle_rad.expect("door");
        let edge_moved_m = 2.0 * width_m * (0.5 * angle).sin();
        assert!(
            edge_moved_m >= body_width_m,
            "the hook let go at t = {:.1} s ({}); at t = {:.1} s the free edge is {:.3} m from \
             its closed place, less than the body's width {:.3} m, and the leaf does not rest \
             on the body",
            let_go.t,
            let_go.phase,
            k.t,
            edge_moved_m,
            body_width_m
        );
        if tr.door_contact {
            rested = true;
            break;
        }
    }
    assert!(
        rested,
        "the leaf never came to rest on the body after the hook let go"
    );
}

/// Asserts a clean pass, on the simulator's truth.
pub fn assert_passed_cleanly(summary: &Summary, t: &Telemetry) {
    assert_eq!(summary.outcome, "passed", "{}", summary.reason);
    let last = t
        .ticks
        .last()
        .and_then(|k| k.truth.as_ref())
        .expect("truth");
    assert!(last.passed, "not every link is inside with the door closed");
    assert!(
        last.door_angle_rad.unwrap_or(1.0).abs() < 0.02,
        "the door is not closed"
    );
    assert_eq!(summary.collisions, 0, "collisions");
    assert!(summary.max_joint_ratio < 1.0, "a joint reached its limit");
    assert!(
        summary.min_v2 > 0.0 && summary.min_v3 > 0.0,
        "V2 {} V3 {}",
        summary.min_v2,
        summary.min_v3
    );
    // The hook keeps the knob for the whole pull (as the backend reports it and by the truth).
    let pull: Vec<_> = t.ticks.iter().filter(|k| k.phase == "pull").collect();
    assert!(!pull.is_empty() && pull.iter().all(|k| k.hook == "engaged"));
    assert!(pull
        .iter()
        .skip(1)
        .all(|k| k.truth.as_ref().is_some_and(|tr| tr.hook_engaged)));
    // The door rests on the body while it pushes through.
    assert!(t
        .ticks
        .iter()
        .filter(|k| k.phase == "push")
        .any(|k| k.truth.as_ref().is_some_and(|tr| tr.door_contact)));
    let opened = pull
        .last()
        .and_then(|k| k.truth.as_ref())
        .and_then(|tr| tr.door_angle_rad)
        .expect("door");
    assert!(
        opened.to_degrees() > 35.0,
        "door opened only {:.1}°",
        opened.to_degrees()
    );
    assert_door_handed_over_open(t);
    // No servo goal jumps, and the mission's own goals do not either: lowering the raised head
    // on entering `release` is a ramp, not a step.
    common::assert_no_joint_jumps(t, "missions/robots/paper_snake15.yaml");
}

#[test]
fn the_robot_opens_the_door_and_passes() {
    let (summary, t) = run("missions/door_pass.yaml", None, None);
    let names: Vec<&str> = summary.phases.iter().map(|p| p.name.as_str()).collect();
    assert_eq!(
        names,
        ["reach", "centre", "pull", "enter", "release", "push"]
    );
    assert_passed_cleanly(&summary, &t);
    // The true ground contact of the base wheels stayed the commanded mode's through phase 1
    // (reach, centre, pull): the hook's work rests on the model. In phase 2 the robot tips back
    // off wheels 3 and 5 for a while and still passes, as the teleoperated run and some offset
    // starts do (docs/door_pass.md, "Other robots").
    let enter_s = summary
        .phases
        .iter()
        .find(|p| p.name == "enter")
        .expect("enter")
        .start_s;
    for d in summary
        .diagnosis
        .iter()
        .filter(|d| d.starts_with("true ground contact"))
    {
        let from_s: f64 = d
            .split("from t = ")
            .nth(1)
            .and_then(|r| r.split(" s").next())
            .and_then(|x| x.parse().ok())
            .unwrap_or_else(|| panic!("no onset in {d}"));
        assert!(from_s >= enter_s, "phase 1 tips: {d}");
    }
}

#[test]
fn the_teleoperated_variant_passes_under_a_scripted_operator() {
    let (summary, t) = run(
        "missions/door_pass_teleop.yaml",
        Some("missions/operator/door_pass_teleop.yaml"),
        None,
    );
    assert_passed_cleanly(&summary, &t);
}

#[test]
fn yaml_and_rhai_door_missions_write_identical_telemetry() {
    let root = Path::new(env!("CARGO_MANIFEST_DIR"));
    let mut texts = Vec::new();
    for m in ["missions/door_pass.yaml", "missions/door_pass.rhai"] {
        let out = std::env::temp_dir().join(format!(
            "serpens-door-front-{}-{}",
            std::process::id(),
            texts.len()
        ));
        let opts = SimRun::from(RunOptions {
            out_dir: Some(out.clone()),
            ..Default::default()
        });
        let (_, summary) = run_in_sim(&root.join(m), &opts, &mut |_| {}).expect("mission runs");
        assert_eq!(summary.outcome, "passed", "{m}");
        texts.push(std::fs::read_to_string(out.join("telemetry.jsonl")).expect("telemetry"));
        let _ = std::fs::remove_dir_all(&out);
    }
    assert!(texts[0].lines().count() > 700);
    assert!(
        texts[0] == texts[1],
        "the YAML and Rhai door missions differ"
    );
}

/// A copy of the paper door with some lines replaced, written to a temp file.
fn perturbed_world(name: &str, replace: &[(&str, &str)]) -> PathBuf {
    let root = Path::new(env!("CARGO_MANIFEST_DIR"));
    let mut text =
        std::fs::read_to_string(root.join("missions/worlds/paper_door.yaml")).expect("world");
    for (from, to) in replace {
        assert!(text.contains(from), "{from}");
        text = text.replacen(from, to, 1);
    }
    let path =
        std::env::temp_dir().join(format!("serpens-world-{name}-{}.yaml", std::process::id()));
    std::fs::write(&path, text).expect("write world");
    path
}

#[test]
fn the_robot_passes_from_offset_starts() {
    // Placed by hand 2 cm toward the hinge, 2 cm closer to the wall, 2° turned: the world's
    // placement error moves the truth only, the estimate starts where the mission assumes.
    // The family measurement in docs/door_pass.md draws up to ±3 cm and ±3°.
    for (name, error) in [
        ("toward_hinge", "xy_m: [0.0, -0.02]"),
        ("closer", "xy_m: [-0.02, 0.0]"),
        ("turned", "yaw: { deg: 2 }"),
    ] {
        let world = perturbed_world(
            name,
            &[(
                "placement_error: { xy_m: [0.0, 0.0], yaw: 0.0 }",
                &format!("placement_error: {{ {error} }}"),
            )],
        );
        let (summary, t) = run("missions/door_pass.yaml", None, Some(world.clone()));
        let _ = std::fs::remove_file(&world);
        eprintln!("placement error: {name}");
        assert_passed_cleanly(&summary, &t);
    }
}

#[test]
fn a_knob_lost_before_the_body_is_in_the_leafs_way_aborts() {
    // Turned 5° (beyond the family's ±3°), the hook lets go in `enter` while the tail is still
    // out beyond the free edge: half a second later no part of the body holds the leaf, which
    // shuts in front of the tail, so the mission aborts.
    let world = perturbed_world(
        "turned_minus_5",
        &[(
            "placement_error: { xy_m: [0.0, 0.0], yaw: 0.0 }",
            "placement_error: { yaw: { deg: -5 } }",
        )],
    );
    let (summary, t) = run("missions/door_pass.yaml", None, Some(world.clone()));
    let _ = std::fs::remove_file(&world);
    assert_eq!(summary.outcome, "aborted", "{}", summary.reason);
    assert!(
        summary
            .reason
            .contains("before the body was in the leaf's way"),
        "{}",
        summary.reason
    );
    let let_go = first_tick_without_knob(&t, "enter").expect("the hook lets go in enter");
    let aborted = t
        .ticks
        .iter()
        .find(|k| k.phase == "abort")
        .expect("abort ticks");
    assert!(
        aborted.t >= let_go.t + 0.5 - 1e-9 && aborted.t <= let_go.t + 1.0,
        "let go at {:.1} s, aborted at {:.1} s",
        let_go.t,
        aborted.t
    );
    assert_eq!(
        summary.collisions, 0,
        "the abort comes before the tail meets the door"
    );
}

#[test]
fn collisions_are_reported_with_link_and_wall() {
    // With the tail's way into the gap moved 23 cm toward the latch jamb (1 cm beyond the free
    // edge instead of 22 cm inside it), the body scrapes it on its way through: every collision
    // the summary counts is in the telemetry with its link and the wall.
    let (summary, t) = run_variant(
        "grazing",
        "on_enter: mem.door = door_reach_enter(mem, state)",
        "on_enter: 'mem.door = door_reach_enter(mem, state, #{ tail_path: \
         [[8.0, 0.08, -0.25], [14.0, 0.01, -0.06], [22.0, -0.27, 0.25]] })'",
    );
    assert!(summary.collisions > 0, "expected the jamb to be grazed");
    let onsets: Vec<_> = t
        .ticks
        .iter()
        .filter_map(|k| k.truth.as_ref())
        .flat_map(|tr| tr.collision_onsets.clone())
        .collect();
    assert_eq!(onsets.len(), summary.collisions);
    assert!(
        onsets
            .iter()
            .all(|c| c.with == "wall wall_latch_side" && c.depth_m > 0.0 && c.link >= 1),
        "{onsets:?}"
    );
}

#[test]
fn the_physics_setup_is_the_door_mission_with_stiff_servos_and_the_measured_estimate() {
    // missions/door_pass_physics.yaml is door_pass.yaml for the physics backend: the same
    // phases, parameters and start, its own robot file (the servos at 200 N·m/rad) and the
    // measured estimate; on the kinematic simulator it passes as door_pass.yaml does.
    use serpens::control::EstimateSource;
    use serpens::mission::Mission;
    let root = Path::new(env!("CARGO_MANIFEST_DIR"));
    let plain = Mission::load(&root.join("missions/door_pass.yaml")).expect("loads");
    let physics = Mission::load(&root.join("missions/door_pass_physics.yaml")).expect("loads");
    assert_eq!(physics.phases, plain.phases);
    assert_eq!(physics.params, plain.params);
    assert_eq!(physics.start, plain.start);
    assert_eq!(physics.world_path, plain.world_path);
    assert_eq!(
        (plain.estimate, physics.estimate),
        (None, Some(EstimateSource::Measured))
    );
    let robot = physics.load_robot().expect("robot");
    assert_eq!(robot.physics.servo_stiffness_n_m_per_rad, Some(200.0));
    // The kinematic simulator ignores the physics section: the same robot otherwise.
    let paper = plain.load_robot().expect("robot");
    assert_eq!(
        (robot.n, robot.n_h, robot.link_length_m, robot.lift_height_m),
        (paper.n, paper.n_h, paper.link_length_m, paper.lift_height_m)
    );

    let (summary, t) = run("missions/door_pass_physics.yaml", None, None);
    assert_passed_cleanly(&summary, &t);
}
