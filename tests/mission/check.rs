//! `check_mission` finds each kind of failure, with positions.

use std::path::{Path, PathBuf};

use serpens::mission::check::has_errors;
use serpens::mission::{check_mission, Diagnostic};

fn missions() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("tests/missions")
}

fn check(name: &str) -> Vec<Diagnostic> {
    check_mission(&missions().join(name))
}

fn find<'a>(d: &'a [Diagnostic], needle: &str) -> &'a Diagnostic {
    d.iter()
        .find(|x| x.message.contains(needle))
        .unwrap_or_else(|| panic!("no diagnostic with `{needle}` in {d:#?}"))
}

#[test]
fn good_missions_are_clean() {
    for m in ["head_circle.yaml", "head_circle.rhai"] {
        let d = check(m);
        assert!(d.is_empty(), "{m}: {d:#?}");
    }
}

#[test]
fn transition_to_nowhere_and_unreachable_phase() {
    let d = check("bad_goto.yaml");
    assert!(has_errors(&d));
    let g = find(&d, "unknown phase `opne_door`");
    assert_eq!((g.origin.line, g.origin.column), (9, 9), "{g}");
    let u = find(&d, "unreachable");
    assert!(!u.is_error());
    assert_eq!(u.origin.line, 10, "{u}");
    assert!(g.to_string().contains("bad_goto.yaml:9:9: "), "{g}");
}

#[test]
fn syntax_errors_point_into_the_yaml() {
    let d = check("syntax_error.yaml");
    assert_eq!(d.len(), 2, "{d:#?}");
    let hook = &d[0];
    assert!(hook.message.contains("syntax"), "{hook}");
    assert_eq!(hook.origin.line, 9, "{hook}");
    assert_eq!(hook.origin.column, 18, "{hook}");
    assert_eq!(d[1].origin.line, 11, "{}", d[1]);
}

#[test]
fn sim_truth_in_a_hardware_mission() {
    let d = check("hardware_sim_truth.yaml");
    let s = find(&d, "sim_truth");
    assert_eq!((s.origin.line, s.origin.column), (9, 21), "{s}");
}

#[test]
fn escapes_are_flagged() {
    let d = check("escape.yaml");
    assert_eq!(
        d.iter().filter(|x| x.message.contains("refused")).count(),
        2,
        "{d:#?}"
    );
    assert_eq!(find(&d, "../../Cargo").origin.line, 8);
}

#[test]
fn mode_sets_counts_targets_and_arity() {
    let d = check("check_kinds.yaml");
    assert_eq!(find(&d, "no mode set `s3`").origin.line, 7);
    assert_eq!(find(&d, "k ≥ 1").origin.line, 15);
    assert_eq!(find(&d, "admissible").origin.line, 23);
    let tails = d
        .iter()
        .filter(|x| x.message.contains("`tail` target"))
        .count();
    assert_eq!(tails, 2, "{d:#?}");
    let arity = find(&d, "`deg` takes 1 argument, got 2");
    assert_eq!(
        (arity.origin.line, arity.origin.column),
        (11, 31),
        "{arity}"
    );
    // And on its own.
    let dir = std::env::temp_dir().join(format!("serpens-arity-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let p = dir.join("m.yaml");
    std::fs::write(
        &p,
        format!(
            "name: a\nrobot: {}/missions/robots/paper_snake15.yaml\nphases:\n  - name: a\n    controller: hold\n    transitions:\n      - when: state.t > deg(1, 2) + lerp(1.0, 2.0, 0.5)\n        next: done\n",
            env!("CARGO_MANIFEST_DIR")
        ),
    )
    .unwrap();
    let d = check_mission(&p);
    assert_eq!(d.len(), 1, "{d:#?}");
    assert_eq!((d[0].origin.line, d[0].origin.column), (7, 25), "{}", d[0]);
    assert!(
        d[0].message.contains("`deg` takes 1 argument, got 2"),
        "{}",
        d[0]
    );
}

#[test]
fn unknown_field_and_missing_file() {
    let d = check_mission(&missions().join("no_such.yaml"));
    assert!(has_errors(&d));
    let dir = std::env::temp_dir().join(format!("serpens-unk-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let p = dir.join("m.yaml");
    std::fs::write(&p, "name: a\nrobot: r.yaml\nphasez: []\n").unwrap();
    let d = check_mission(&p);
    assert_eq!(d[0].origin.line, 3, "{}", d[0]);
    assert!(d[0].message.contains("phasez"), "{}", d[0]);
}

#[test]
fn world_frames_on_hardware_and_inline_errors_in_rhai_missions() {
    let dir = std::env::temp_dir().join(format!("serpens-hw-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let robot = format!(
        "{}/missions/robots/paper_snake15.yaml",
        env!("CARGO_MANIFEST_DIR")
    );
    let p = dir.join("hw.yaml");
    std::fs::write(
        &p,
        format!("name: h\nhardware: true\nrobot: {robot}\nframes:\n  door: {{ world: door }}\nphases:\n  - {{ name: a, controller: hold }}\n"),
    )
    .unwrap();
    let d = check_mission(&p);
    assert_eq!(find(&d, "measured pose").origin.line, 5, "{d:#?}");
    let p = dir.join("m.rhai");
    std::fs::write(
        &p,
        format!("let m = mission(\"r\");\nm.robot(\"{robot}\");\nm.phase(#{{ name: \"a\", controller: \"hold\",\n  transitions: [#{{ when: \"state.t > (1\", next: \"done\" }}] }});\n"),
    )
    .unwrap();
    let d = check_mission(&p);
    assert_eq!(d.len(), 1, "{d:#?}");
    assert_eq!(d[0].origin.line, 4, "{}", d[0]);
    assert!(d[0].origin.column > 26, "{}", d[0]);
    assert!(d[0].message.contains("syntax"), "{}", d[0]);
}
