//! `serpens preview`: the start poses against the published check values of the model
//! conventions and a frame transform worked out here, `V2`/`V3` at the start, the warnings of a
//! mission made to fail each way, and the drawing.

use crate::common;

use std::path::{Path, PathBuf};
use std::process::Command;

use serpens::preview::preview;

/// The conventions' check posture `ψ~` expanded to all 29 joints (base pitch joints 0).
fn check_joints() -> Vec<f64> {
    let mut psi = vec![0.2, -0.5, 0.1, -0.3, -0.2, 0.6];
    for j in 0..12 {
        psi.push(0.7 * (0.8 * j as f64).sin());
        if j < 11 {
            psi.push(0.0);
        }
    }
    psi
}

fn list(v: &[f64]) -> String {
    v.iter()
        .map(|x| format!("{x:?}"))
        .collect::<Vec<_>>()
        .join(", ")
}

/// Writes a mission with the given start and phases into a fresh folder; returns its path.
fn mission(name: &str, extra_top: &str, start: &str, phases: &str) -> PathBuf {
    let dir = common::out_dir("preview", name);
    std::fs::create_dir_all(&dir).unwrap();
    let robot = common::root().join("missions/robots/paper_snake15.yaml");
    let text = format!(
        "name: {name}\nrobot: {}\n{extra_top}start:\n{start}\nphases:\n{phases}",
        robot.display()
    );
    let path = dir.join(format!("{name}.yaml"));
    std::fs::write(&path, text).unwrap();
    path
}

fn reach_phase(head_z_m: f64) -> String {
    format!(
        "  - name: reach\n    controller: head_pose\n    modes: s1\n    targets:\n      head:\n        \
         waypoints:\n          - {{ t_s: 2.0, pose: [0.6, 0.0, {head_z_m}, 0.0, 0.0, 0.0] }}\n    \
         transitions:\n      - {{ timeout_s: 2.0, next: done }}\n"
    )
}

fn start(frame: Option<&str>, base: [f64; 3], joints: &[f64]) -> String {
    let frame = frame.map_or(String::new(), |f| format!("  frame: {f}\n"));
    format!(
        "{frame}  base_xy_m: [{}, {}]\n  base_yaw: {}\n  joints: [{}]",
        base[0],
        base[1],
        base[2],
        list(joints)
    )
}

fn close(a: f64, b: f64, tol: f64, what: &str) {
    assert!((a - b).abs() <= tol, "{what}: {a} vs {b}");
}

#[test]
fn start_poses_and_v2_v3_match_the_conventions_check_values() {
    let path = mission(
        "check_posture",
        "",
        &start(None, [0.0, 0.0, 0.0], &check_joints()),
        &reach_phase(0.2),
    );
    let p = preview(&path, None).expect("preview");
    // docs: model-conventions.md, "A public check value".
    let head = [0.53949, 0.03786, 0.17021, -0.12311, 0.17840, -0.14974];
    for (i, (got, want)) in p.start.head.iter().zip(head).enumerate() {
        close(*got, want, 1e-5, &format!("head[{i}]"));
    }
    close(p.start.tail[0], -1.37265, 1e-5, "tail x");
    close(p.start.tail[1], -1.32591, 1e-5, "tail y");
    close(p.start.tail[2], 1.70399, 1e-5, "tail yaw");
    // Wheel 3 (the first base wheel) on the ground at the base position.
    let w3 = p.start.wheel_centers[2];
    close(w3[0], 0.0, 1e-9, "wheel 3 x");
    close(w3[1], 0.0, 1e-9, "wheel 3 y");
    close(w3[2], 0.04, 1e-9, "wheel 3 z");
    // Joint k sits l = 0.0985 m from joint k−1 (a link), whatever the posture.
    for k in 1..p.start.joint_positions.len() {
        let (a, b) = (p.start.joint_positions[k - 1], p.start.joint_positions[k]);
        let d = ((a[0] - b[0]).powi(2) + (a[1] - b[1]).powi(2) + (a[2] - b[2]).powi(2)).sqrt();
        close(
            d,
            0.0985,
            1e-9,
            &format!("link between joints {k} and {}", k + 1),
        );
    }
    let ev = p.evaluation.as_ref().expect("a model-based first phase");
    assert_eq!(ev.modes, 5, "Table 3's set s1");
    let m = ev
        .listed
        .iter()
        .find(|m| m.mode == "LLGGGLGGLLGGLLG")
        .expect("the first mode of s1");
    close(m.v2, 20.007, 5e-4, "V2");
    close(m.v3 / 9.103e-12, 1.0, 1e-3, "V3 relative");
}

#[test]
fn a_start_in_a_frame_is_rotated_and_shifted_into_the_world() {
    let joints = check_joints();
    let yaw = 30f64.to_radians();
    let frames = format!("frames:\n  pad: {{ x_m: 1.0, y_m: 2.0, z_m: 0.0, yaw: {yaw} }}\n");
    let path = mission(
        "framed",
        &frames,
        &start(Some("pad"), [0.0, 0.0, 0.0], &joints),
        &reach_phase(0.2),
    );
    let p = preview(&path, None).expect("preview");
    let (s, c) = yaw.sin_cos();
    let head = [0.53949, 0.03786, 0.17021, -0.12311, 0.17840, -0.14974];
    close(p.start.head[0], 1.0 + c * head[0] - s * head[1], 1e-5, "x");
    close(p.start.head[1], 2.0 + s * head[0] + c * head[1], 1e-5, "y");
    close(p.start.head[2], head[2], 1e-5, "z");
    close(p.start.head[5], head[5] + yaw, 1e-5, "yaw");
    close(p.start.base[2], yaw, 1e-12, "base yaw");
    assert_eq!(p.frames["pad"], [1.0, 2.0, 0.0, yaw]);
    // The head waypoint at (0.6, 0, 0.2) in the world is that far from the start's head.
    let q = &p.phases[0].targets[0].points[0];
    let d = ((q.pose[0] - p.start.head[0]).powi(2)
        + (q.pose[1] - p.start.head[1]).powi(2)
        + (q.pose[2] - p.start.head[2]).powi(2))
    .sqrt();
    close(q.from_start_m, d, 1e-12, "distance from the start");
    close(q.pose[0], 0.6, 1e-12, "waypoint in the world frame");
}

#[test]
fn warnings_name_an_unreachable_target_a_joint_near_its_limit_and_a_collision() {
    // A clean mission first: no warnings.
    let good = mission(
        "clean",
        "",
        &start(None, [0.0, 0.0, 0.0], &check_joints()),
        &reach_phase(0.2),
    );
    let p = preview(&good, None).unwrap();
    assert!(p.warnings.is_empty(), "{:?}", p.warnings);

    // 1.5 m is above what the head part (3 links and the head, 0.36 m) stands up to.
    let high = mission(
        "high",
        "",
        &start(None, [0.0, 0.0, 0.0], &check_joints()),
        &reach_phase(1.5),
    );
    let p = preview(&high, None).unwrap();
    assert_eq!(p.warnings.len(), 1, "{:?}", p.warnings);
    assert!(p.warnings[0].contains("phase `reach`") && p.warnings[0].contains("1.500 m high"));

    // Joint 9 (a yaw joint, limit 100°) at 95° of it.
    let mut joints = check_joints();
    joints[8] = 95f64.to_radians();
    let near = mission(
        "near_limit",
        "",
        &start(None, [0.0, 0.0, 0.0], &joints),
        &reach_phase(0.2),
    );
    let p = preview(&near, None).unwrap();
    assert!(
        p.warnings
            .iter()
            .any(|w| w.starts_with("the start: joint 9 at 1.658 rad is 95 %")),
        "{:?}",
        p.warnings
    );

    // A two-point phase whose tail target is 4 m from the held head: more than the body's
    // 2.9 m between head and tail.
    let apart = mission(
        "apart",
        "",
        &start(None, [0.0, 0.0, 0.0], &check_joints()),
        "  - name: enter\n    controller: two_point\n    modes: s2\n    targets:\n      \
         head: { hold: true }\n      tail:\n        waypoints:\n          \
         - { t_s: 5.0, pose: [-3.46, 0.0, 0.0] }\n    transitions:\n      \
         - { timeout_s: 5.0, next: done }\n",
    );
    let p = preview(&apart, None).unwrap();
    assert_eq!(p.warnings.len(), 1, "{:?}", p.warnings);
    assert!(
        p.warnings[0].starts_with("phase `enter`: at 5.0 s the head and tail targets are 4.0"),
        "{:?}",
        p.warnings
    );

    // A wall across the straight body, 1 m behind the base.
    let dir = common::out_dir("preview", "wall_world");
    std::fs::create_dir_all(&dir).unwrap();
    let world = dir.join("wall.yaml");
    std::fs::write(
        &world,
        "name: wall\nwalls:\n  - { name: crossing, from_m: [-1.0, -1.0], to_m: [-1.0, 1.0], thickness_m: 0.04 }\n",
    )
    .unwrap();
    let straight = vec![0.0; 29];
    let hit = mission(
        "collision",
        "",
        &start(None, [0.0, 0.0, 0.0], &straight),
        &reach_phase(0.04),
    );
    let p = preview(&hit, Some(&world)).unwrap();
    assert!(
        p.warnings
            .iter()
            .any(|w| w.starts_with("the start is in collision: link") && w.contains("crossing")),
        "{:?}",
        p.warnings
    );
    assert!(p.contact.min_wall_clearance_m.is_some_and(|d| d < 0.0));
}

#[test]
fn a_start_whose_contact_differs_from_the_mode_is_said_to_tip() {
    // The head part bent down below the base: the body rests on wheel 1 and the tail instead of
    // on the base wheels the modes ground.
    let mut joints = vec![0.0; 29];
    joints[5] = -0.3;
    let path = mission(
        "tips",
        "",
        &start(None, [0.0, 0.0, 0.0], &joints),
        &reach_phase(0.2),
    );
    let p = preview(&path, None).unwrap();
    assert_eq!(p.contact.held.len(), 5);
    let w1 = p.start.wheel_centers[0][2];
    assert!(w1 < 0.04, "wheel 1 below the axle height of the base: {w1}");
    assert!(p.contact.settled.starts_with('G'), "{}", p.contact.settled);
    let tips: Vec<&String> = p
        .warnings
        .iter()
        .filter(|w| w.starts_with("the start's contact differs from the mode"))
        .collect();
    assert_eq!(tips.len(), 5, "{:?}", p.warnings);
    assert!(tips
        .iter()
        .all(|w| w.contains("wheel 1 stays down") && w.contains("(the start tips)")));

    // The check posture: every mode of s1 keeps its contact.
    let ok = mission(
        "keeps",
        "",
        &start(None, [0.0, 0.0, 0.0], &check_joints()),
        &reach_phase(0.2),
    );
    let p = preview(&ok, None).unwrap();
    assert_eq!(p.contact.held.len(), 5);
    for h in &p.contact.held {
        assert_eq!(h.mode, h.reached);
    }
}

#[test]
fn a_door_mission_previews_from_the_command_line_with_a_drawing() {
    let dir = common::out_dir("preview", "cli");
    std::fs::create_dir_all(&dir).unwrap();
    let svg = dir.join("door.svg");
    let mission = common::root().join("tests/missions/door_phases.yaml");
    let out = Command::new(env!("CARGO_BIN_EXE_serpens"))
        .args(["preview", "--json", "--svg"])
        .arg(&svg)
        .arg(&mission)
        .output()
        .unwrap();
    assert!(out.status.success(), "{}", common::text(&out));
    let v: serde_json::Value = serde_json::from_slice(&out.stdout).expect("one JSON object");
    assert_eq!(v["mission"], "door_phases");
    let names: Vec<&str> = v["phases"]
        .as_array()
        .unwrap()
        .iter()
        .map(|p| p["name"].as_str().unwrap())
        .collect();
    assert_eq!(names, ["approach", "pull", "enter", "push"]);
    // The approach waypoint is the door-frame pose (0.47, −0.05, 0.25) turned into the world by
    // the door frame of paper_door.yaml (hinge at the origin, closed leaf along +y).
    let reach = &v["phases"][0]["targets"][0]["points"][0]["pose"];
    close(reach[0].as_f64().unwrap(), 0.05, 1e-9, "approach x");
    close(reach[1].as_f64().unwrap(), 0.47, 1e-9, "approach y");
    close(reach[2].as_f64().unwrap(), 0.25, 1e-12, "approach z");
    // This mission starts with the head part on the floor, while every mode of s1 lifts wheels
    // 1 and 2: one warning per mode.
    let warnings = v["warnings"].as_array().unwrap();
    assert_eq!(warnings.len(), 5, "{warnings:?}");
    for w in warnings {
        let w = w.as_str().unwrap();
        assert!(
            w.starts_with("the start's contact differs from the mode")
                && w.contains("wheels 1, 2 stay down")
                && !w.contains("tips"),
            "{w}"
        );
    }

    let text = std::fs::read_to_string(&svg).unwrap();
    assert!(text.starts_with("<svg ") && text.trim_end().ends_with("</svg>"));
    // Three sampled target paths (approach, pull, enter's tail), each in the top and side view.
    assert_eq!(text.matches(r#"class="target""#).count(), 6);
    assert_eq!(text.matches(r#"class="body""#).count(), 2);
    assert_eq!(text.matches(r#"class="door""#).count(), 1);
    assert_eq!(text.matches('<').count(), text.matches('>').count());

    // Plain text for a person.
    let out = Command::new(env!("CARGO_BIN_EXE_serpens"))
        .arg("preview")
        .arg(&mission)
        .output()
        .unwrap();
    let s = String::from_utf8_lossy(&out.stdout);
    assert!(s.contains("phase 3 `enter` (two_point):"), "{s}");
    assert!(s.contains("warning: the start's contact differs"), "{s}");
}

#[test]
fn a_bad_mission_is_refused_with_its_position() {
    let path = Path::new(env!("CARGO_MANIFEST_DIR")).join("tests/missions/syntax_error.yaml");
    let out = Command::new(env!("CARGO_BIN_EXE_serpens"))
        .arg("preview")
        .arg(&path)
        .output()
        .unwrap();
    assert_eq!(out.status.code(), Some(2), "{}", common::text(&out));
    let err = String::from_utf8_lossy(&out.stderr);
    assert!(err.contains("syntax_error.yaml:"), "{err}");
}
