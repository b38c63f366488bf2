//! Every number of the mission, robot and world formats is refused by `serpens check` when it
//! is NaN, +inf, −inf or outside its range, with exit code 2, the position of the number and
//! no panic.
//!
//! The numbers are not listed by hand: the test walks the YAML value tree of the complete
//! files under `tests/missions/fields/` and mutates every numeric leaf. That those files hold
//! every field of each format is checked from the format itself: a probe key added to each
//! map makes the parser list the fields of the struct the map is (serde's "unknown field …,
//! expected one of …"), and every listed field must occur in the files. A field added to a
//! format therefore fails [`the_complete_files_hold_every_field`] until it is added to the
//! files, and then [`every_number_is_refused_with_its_position`] until its range is in
//! [`out_of_range`].

use crate::common;

use std::collections::{BTreeMap, BTreeSet};
use std::path::{Path, PathBuf};
use std::process::Command;

use serde_yaml::Value;

use common::{out_dir, root, text};

/// One format: its complete file (relative to `tests/missions/fields/`) and its parser.
struct Format {
    name: &'static str,
    file: &'static str,
    parse: fn(&str) -> Result<(), String>,
}

fn parse_as<T: serde::de::DeserializeOwned>(text: &str) -> Result<(), String> {
    serde_yaml::from_str::<T>(text)
        .map(|_| ())
        .map_err(|e| e.to_string())
}

const FORMATS: [Format; 4] = [
    Format {
        name: "mission",
        file: "every_field.yaml",
        parse: parse_as::<serpens::mission::raw::MissionFile>,
    },
    Format {
        name: "robot",
        file: "robots/every_field.yaml",
        parse: parse_as::<serpens::robot::RobotFile>,
    },
    Format {
        name: "world",
        file: "worlds/every_field.yaml",
        parse: parse_as::<serpens::backend::sim::world::WorldFile>,
    },
    // The alternative forms a mission cannot hold together with the ones above (a start is a
    // posture or the door start); their fields count for the mission format.
    Format {
        name: "mission",
        file: "alternatives.yaml",
        parse: parse_as::<serpens::mission::raw::MissionFile>,
    },
];

fn fields_dir() -> PathBuf {
    root().join("tests/missions/fields")
}

fn load(f: &Format) -> Value {
    let path = fields_dir().join(f.file);
    let t = std::fs::read_to_string(&path).unwrap_or_else(|e| panic!("{}: {e}", path.display()));
    serde_yaml::from_str(&t).unwrap_or_else(|e| panic!("{}: {e}", path.display()))
}

#[derive(Debug, Clone, PartialEq)]
enum Step {
    Key(String),
    Index(usize),
}

/// A path as a pattern: keys joined by `.`, every index as `[]`.
fn pattern(path: &[Step]) -> String {
    let mut s = String::new();
    for st in path {
        match st {
            Step::Key(k) => {
                if !s.is_empty() {
                    s.push('.');
                }
                s.push_str(k);
            }
            Step::Index(_) => s.push_str("[]"),
        }
    }
    s
}

/// Every node of the tree with its path, in document order.
fn walk<'a>(v: &'a Value, path: &mut Vec<Step>, out: &mut Vec<(Vec<Step>, &'a Value)>) {
    out.push((path.clone(), v));
    match v {
        Value::Mapping(m) => {
            for (k, x) in m {
                path.push(Step::Key(k.as_str().expect("string keys").to_string()));
                walk(x, path, out);
                path.pop();
            }
        }
        Value::Sequence(s) => {
            for (i, x) in s.iter().enumerate() {
                path.push(Step::Index(i));
                walk(x, path, out);
                path.pop();
            }
        }
        _ => {}
    }
}

fn nodes(v: &Value) -> Vec<(Vec<Step>, &Value)> {
    let mut out = Vec::new();
    walk(v, &mut Vec::new(), &mut out);
    out
}

fn node_mut<'a>(v: &'a mut Value, path: &[Step]) -> &'a mut Value {
    let mut here = v;
    for st in path {
        here = match st {
            Step::Key(k) => here.get_mut(k.as_str()).expect("path exists"),
            Step::Index(i) => here.get_mut(*i).expect("path exists"),
        };
    }
    here
}

/// The fields the parser names for a map with an unknown key in it, or `None` when the map
/// is not a struct (a map keyed by name, such as `frames`).
fn declared_fields(message: &str) -> Option<Vec<String>> {
    if message.contains("untagged enum Angle") {
        return Some(vec!["deg".into(), "rad".into()]);
    }
    let i = message.find("unknown field `zz_probe`, expected ")?;
    let rest = &message[i..];
    let list = rest
        .split_once("expected ")
        .map(|(_, r)| r)
        .unwrap_or_default();
    let fields: Vec<String> = list
        .split('`')
        .skip(1)
        .step_by(2)
        .map(str::to_string)
        .collect();
    Some(fields)
}

#[test]
fn the_complete_files_hold_every_field() {
    // Per format: struct (by its declared fields) → fields present in some instance.
    type Seen = BTreeMap<Vec<String>, (String, BTreeSet<String>)>;
    let mut by_format: BTreeMap<&str, Seen> = BTreeMap::new();
    for f in &FORMATS {
        let tree = load(f);
        (f.parse)(&serde_yaml::to_string(&tree).unwrap()).unwrap_or_else(|e| panic!("{e}"));
        let seen = by_format.entry(f.name).or_default();
        for (path, v) in nodes(&tree) {
            if let Value::Sequence(s) = v {
                assert!(
                    !s.is_empty(),
                    "{}: `{}` is empty, so its entries' fields are not covered",
                    f.file,
                    pattern(&path)
                );
            }
            let Value::Mapping(m) = v else { continue };
            let mut probed = tree.clone();
            node_mut(&mut probed, &path)
                .as_mapping_mut()
                .unwrap()
                .insert(Value::from("zz_probe"), Value::from(0));
            let err = (f.parse)(&serde_yaml::to_string(&probed).unwrap())
                .expect_err("an unknown key is refused");
            let Some(declared) = declared_fields(&err) else {
                continue;
            };
            let entry = seen
                .entry(declared)
                .or_insert_with(|| (pattern(&path), BTreeSet::new()));
            entry
                .1
                .extend(m.keys().map(|k| k.as_str().unwrap().to_string()));
        }
        assert!(
            seen.len() >= 3,
            "{}: too few structs found ({seen:?})",
            f.file
        );
    }
    for (name, seen) in &by_format {
        for (declared, (first, present)) in seen {
            let missing: Vec<&String> = declared.iter().filter(|d| !present.contains(*d)).collect();
            assert!(
                missing.is_empty(),
                "{name}: the struct at `{first}` has fields {missing:?} that no instance in the files sets",
            );
        }
    }
}

/// What a number outside its field's range is, by format and field pattern: `Some(Some(v))`
/// a value the format refuses; `Some(None)` for the fields where every finite value is legal
/// (positions, angles of a pose or a frame, curve parameters, gains of a teleop axis, the
/// components of direction vectors, whose zero length or skew is a separate check); `None`
/// for a field this table does not know (the test fails: decide its range).
fn out_of_range(format: &str, field: &str) -> Option<Option<f64>> {
    let any = Some(None);
    let v = |x: f64| Some(Some(x));
    let rest = |p: &str| field.strip_prefix(p).map(str::to_string);
    match format {
        "mission" => {
            if let Some(r) = rest("phases[].targets.") {
                return match r.as_str() {
                    "speed_m_s" => any,
                    "head.waypoints[].t_s" => v(-1.0),
                    "head.waypoints[].pose[]"
                    | "head.waypoints[].pose[].deg"
                    | "head.waypoints[].pose[].rad" => any,
                    "head.arc.center_m[]"
                    | "head.arc.axis[]"
                    | "head.arc.from"
                    | "head.arc.to.deg"
                    | "head.arc.along_axis_m"
                    | "head.arc.orientation[]"
                    | "head.arc.orientation[].deg"
                    | "head.arc.orientation[].rad" => any,
                    "head.arc.radius_m" | "head.arc.duration_s" => v(0.0),
                    "head.teleop.x.rate" => any,
                    "joints.to[]" => v(4.0),
                    "joints.duration_s" | "duration_s" => v(0.0),
                    "joints.move.7" => v(4.0),
                    "curve.serpenoid.amplitude_per_m"
                    | "curve.serpenoid.spatial_frequency_rad_m"
                    | "curve.serpenoid.phase.deg"
                    | "curve.serpenoid.bias_per_m"
                    | "curve.start_s_m"
                    | "curve.segments[].kappa_yaw_per_m"
                    | "curve.segments[].kappa_pitch_per_m"
                    | "curve.own_shape.extend.segments[].kappa_pitch_per_m" => any,
                    "curve.segments[].length_m" | "curve.own_shape.extend.segments[].length_m" => {
                        v(0.0)
                    }
                    _ => None,
                };
            }
            match field {
                "params.k_p[]" | "params.k_v" | "params.w_v[]" => v(-1.0),
                "params.t_sigma_s" => v(0.05),
                "params.u_lim" | "params.t_s" | "params.candidates" => v(0.0),
                "params.c_yaw_rad" => v(4.0),
                "params.c_pitch_rad" => v(-0.1),
                "params.fd_step_rad" => v(0.5),
                "params.blend_in_s" => v(-1.0),
                "frames.fixed.x_m"
                | "frames.fixed.y_m"
                | "frames.fixed.z_m"
                | "frames.fixed.yaw.deg"
                | "frames.turned.x_m"
                | "frames.turned.yaw.rad" => any,
                "start.base_xy_m[]" | "start.base_yaw" => any,
                "start.joints[]" => v(4.0),
                "start.door.hook_gap_m" => v(-1.0),
                "phases[].modes.generate" | "phases[].modes.otherwise.generate" => v(0.0),
                "phases[].transitions[].timeout_s" => v(-1.0),
                "expect.max_duration_s" => v(0.0),
                _ => None,
            }
        }
        "robot" => match field {
            "wheel_pairs" => v(3.0),
            "head_wheels" => v(0.0),
            "link_length_m" | "wheel_radius_m" | "servos.baud" => v(0.0),
            "joint_limits.yaw.deg" => v(200.0),
            "joint_limits.pitch.rad" => v(4.0),
            "max_adjacent_lifted" => v(0.0),
            "hook_offset_m[]" => any,
            "body_radius_m" => v(0.05),
            "lift_height_m" => v(0.1),
            "joint_speed_limits.yaw_rad_s" | "joint_speed_limits.pitch_rad_s" => v(0.0),
            "servos.ids[]" => v(253.0),
            "servos.zero_offsets[]" | "servos.zero_offsets[].rad" => v(4.0),
            "servos.zero_offsets[].deg" => v(200.0),
            "servos.directions[]" => v(0.0),
            "mode_sets.s1.phase" | "mode_sets.s2.phase" => v(3.0),
            "physics.link_mass_kg"
            | "physics.wheel_mass_kg"
            | "physics.wheel_width_m"
            | "physics.wheel_track_m"
            | "physics.hook_pull_off_n"
            | "physics.servo_stall_torque_n_m"
            | "physics.servo_stiffness_n_m_per_rad" => v(0.0),
            "physics.wheel_friction" | "physics.body_friction" => v(11.0),
            _ => None,
        },
        "world" => match field {
            "walls[].from_m[]" | "walls[].to_m[]" => any,
            "walls[].thickness_m" => v(0.0),
            "door.hinge_m[]" | "door.closed_direction[]" | "door.inside_normal[]" => any,
            "door.width_m" | "door.height_m" | "door.thickness_m" => v(0.0),
            "door.max_opening.deg" => v(200.0),
            "door.initial_opening.rad" => v(2.5),
            "door.knob.distance_from_hinge_m" | "door.knob.height_m" => v(0.9),
            "door.knob.standoff_m"
            | "door.spring.closing_force_n"
            | "door.spring.stiffness_n_m_per_rad" => v(-1.0),
            "door.spring.damping_n_m_s_per_rad"
            | "door.spring.inertia_kg_m2"
            | "door.hook.capture_distance_m"
            | "door.hook.max_angular_speed_rad_s" => v(0.0),
            "robot_start.base_xy_m[]" | "robot_start.base_yaw.deg" => any,
            "robot_start.joints[]" => v(4.0),
            "placement_error.xy_m[]" => any,
            "placement_error.yaw.deg" => v(200.0),
            _ => None,
        },
        _ => None,
    }
}

/// One mutated file: which format, which number, what it was set to, the text to write and
/// the lines (1-based) a diagnostic may name: the number's own, or that of the key holding
/// it (a `{ deg }` angle, or a list checked as a whole).
struct Case {
    format: usize,
    field: String,
    value: String,
    text: String,
    lines: [usize; 2],
}

const MARKER: f64 = 271828.125;

/// The line of the marker in `text` and the line of the key above it.
fn marker_lines(text: &str) -> [usize; 2] {
    let lines: Vec<&str> = text.lines().collect();
    let at = lines
        .iter()
        .position(|l| l.contains("271828.125"))
        .expect("the marker is in the text");
    let indent = |l: &str| l.len() - l.trim_start().len();
    let item = lines[at].trim_start().starts_with("- ");
    let parent = (0..at)
        .rev()
        .find(|&i| {
            let (a, b) = (indent(lines[i]), indent(lines[at]));
            a < b || (a == b && item && !lines[i].trim_start().starts_with("- "))
        })
        .unwrap_or(at);
    [at + 1, parent + 1]
}

fn cases() -> Vec<Case> {
    let mut out = Vec::new();
    let mut unknown = Vec::new();
    for (fi, f) in FORMATS.iter().enumerate() {
        let tree = load(f);
        for (path, v) in nodes(&tree) {
            if !matches!(v, Value::Number(_)) {
                continue;
            }
            let field = pattern(&path);
            let Some(bad) = out_of_range(f.name, &field) else {
                unknown.push(format!("{}: {field}", f.name));
                continue;
            };
            let mut marked = tree.clone();
            *node_mut(&mut marked, &path) = Value::from(MARKER);
            let text = serde_yaml::to_string(&marked).unwrap();
            let lines = marker_lines(&text);
            let mut values = vec![".nan".to_string(), ".inf".into(), "-.inf".into()];
            values.extend(bad.map(|b| b.to_string()));
            for value in values {
                out.push(Case {
                    format: fi,
                    field: field.clone(),
                    text: text.replace("271828.125", &value),
                    value,
                    lines,
                });
            }
        }
    }
    assert!(
        unknown.is_empty(),
        "numbers whose range the test does not know (add them to `out_of_range`): {unknown:#?}"
    );
    out
}

/// A copy of `tests/missions/fields/` to mutate.
fn copy_fields(to: &Path) {
    for sub in ["", "robots", "worlds"] {
        std::fs::create_dir_all(to.join(sub)).unwrap();
        for e in std::fs::read_dir(fields_dir().join(sub)).unwrap() {
            let p = e.unwrap().path();
            if p.is_file() {
                std::fs::copy(&p, to.join(sub).join(p.file_name().unwrap())).unwrap();
            }
        }
    }
}

fn check(mission: &Path) -> std::process::Output {
    Command::new(env!("CARGO_BIN_EXE_serpens"))
        .arg("check")
        .arg(mission)
        .output()
        .expect("serpens runs")
}

/// Runs the cases in `dir`; returns a description of every case that was not refused right.
fn run_cases(dir: &Path, cases: &[&Case]) -> Vec<String> {
    let mut failures = Vec::new();
    for c in cases {
        let f = &FORMATS[c.format];
        let file = dir.join(f.file);
        let mission = if f.name == "mission" {
            file.clone()
        } else {
            dir.join(FORMATS[0].file)
        };
        let original = std::fs::read_to_string(&file).unwrap();
        std::fs::write(&file, &c.text).unwrap();
        let o = check(&mission);
        std::fs::write(&file, original).unwrap();
        let stderr = String::from_utf8_lossy(&o.stderr);
        let placed = c.lines.iter().any(|l| {
            stderr
                .lines()
                .any(|d| d.starts_with(&format!("{}:{l}:", file.display())))
        });
        if o.status.code() != Some(2) || stderr.contains("panicked") || !placed {
            failures.push(format!(
                "{} `{}` = {} (expected a diagnostic at {}:{:?}): exit {:?}\n{}",
                f.name,
                c.field,
                c.value,
                f.file,
                c.lines,
                o.status.code(),
                text(&o)
            ));
        }
    }
    failures
}

#[test]
fn every_number_is_refused_with_its_position() {
    let cases = cases();
    assert!(cases.len() > 300, "{} cases", cases.len());
    let base = out_dir("fields", "base");
    copy_fields(&base);
    let o = check(&base.join(FORMATS[0].file));
    assert_eq!(
        o.status.code(),
        Some(0),
        "the complete files check clean: {}",
        text(&o)
    );
    let workers = 2;
    let failures: Vec<String> = std::thread::scope(|s| {
        let handles: Vec<_> = (0..workers)
            .map(|w| {
                let mine: Vec<&Case> = cases.iter().skip(w).step_by(workers).collect();
                s.spawn(move || {
                    let dir = out_dir("fields", &format!("worker{w}"));
                    copy_fields(&dir);
                    run_cases(&dir, &mine)
                })
            })
            .collect();
        handles
            .into_iter()
            .flat_map(|h| h.join().expect("worker"))
            .collect()
    });
    assert!(
        failures.is_empty(),
        "{} of {} cases not refused with their position:\n{}",
        failures.len(),
        cases.len(),
        failures.join("\n")
    );
}
