//! Both front ends compile to the same `Mission`; errors carry positions.

use std::path::{Path, PathBuf};

use serpens::mission::{
    compile, ControllerSpec, FrameSpec, Mission, ModeSetChoice, Next, TrajectoryKind, Trigger,
};

fn missions() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("tests/missions")
}

#[test]
fn yaml_and_rhai_missions_are_equal() {
    let y = Mission::load(&missions().join("head_circle.yaml")).expect("yaml loads");
    let r = Mission::load(&missions().join("head_circle.rhai")).expect("rhai loads");
    assert_eq!(y, r);
    // And they say what the file says.
    assert_eq!(y.phases.len(), 3);
    assert_eq!(y.params.k_p, vec![1.0]);
    assert_eq!(y.params.u_lim, 2.5);
    assert_eq!(y.params.k_v, 1.0, "defaults kept");
    assert!(
        matches!(y.frames["pad"], FrameSpec::Fixed(f) if (f.yaw_rad - std::f64::consts::FRAC_PI_2).abs() < 1e-12)
    );
    match &y.phases[0].controller {
        ControllerSpec::HeadPose { modes, head } => {
            assert_eq!(modes, &ModeSetChoice::Named("s1".into()));
            assert_eq!(head.frame, "pad");
            let TrajectoryKind::Waypoints { points, .. } = &head.kind else {
                panic!("waypoints expected")
            };
            assert!((points[1].pose[4] - 10f64.to_radians()).abs() < 1e-12);
        }
        other => panic!("head_pose expected, got {other:?}"),
    }
    assert_eq!(
        y.phases[0].transitions[0].next,
        Next::Phase {
            index: 1,
            name: "circle".into()
        }
    );
    assert_eq!(
        y.phases[0].transitions[1].next,
        Next::Abort {
            reason: "operator stop".into()
        }
    );
    assert!(matches!(
        y.phases[1].controller,
        ControllerSpec::HeadPose {
            modes: ModeSetChoice::Generate(3),
            ..
        }
    ));
}

#[test]
fn a_changed_rhai_mission_is_not_equal() {
    let dir = tempdir("changed");
    let text = std::fs::read_to_string(missions().join("head_circle.rhai"))
        .unwrap()
        .replace("timeout_s: 10.0", "timeout_s: 11.0")
        .replace(
            "../../missions",
            &format!("{}/missions", env!("CARGO_MANIFEST_DIR")),
        )
        .replace("m.script(\"head_circle_lib.rhai\");", "");
    let yaml = std::fs::read_to_string(missions().join("head_circle.yaml"))
        .unwrap()
        .replace(
            "../../missions",
            &format!("{}/missions", env!("CARGO_MANIFEST_DIR")),
        )
        .replace("script: head_circle_lib.rhai\n", "");
    std::fs::write(dir.join("m.rhai"), text).unwrap();
    std::fs::write(dir.join("m.yaml"), yaml).unwrap();
    let r = Mission::load(&dir.join("m.rhai")).expect("rhai loads");
    let y = Mission::load(&dir.join("m.yaml")).expect("yaml loads");
    assert_ne!(y, r);
}

fn tempdir(name: &str) -> PathBuf {
    let d = std::env::temp_dir().join(format!("serpens-mission-{name}-{}", std::process::id()));
    std::fs::create_dir_all(&d).unwrap();
    d
}

#[test]
fn bad_field_has_yaml_line_and_column() {
    let dir = tempdir("badfield");
    let text = std::fs::read_to_string(missions().join("head_circle.yaml"))
        .unwrap()
        .replace("    on_enter: log", "    on_entre: log");
    let p = dir.join("m.yaml");
    std::fs::write(&p, text).unwrap();
    let err = Mission::load(&p).unwrap_err().to_string();
    assert!(err.contains("m.yaml:24:5:"), "{err}");
    assert!(err.contains("on_entre"), "{err}");
}

#[test]
fn bad_value_in_rhai_mission_points_at_the_phase_call() {
    let dir = tempdir("badrhai");
    let text = std::fs::read_to_string(missions().join("head_circle.rhai"))
        .unwrap()
        .replace("controller: \"hold\"", "controller: \"hould\"");
    let p = dir.join("m.rhai");
    std::fs::write(&p, text).unwrap();
    let (m, d) = compile(&p).unwrap();
    assert!(m.is_none());
    assert_eq!(d.len(), 1, "{d:?}");
    assert_eq!(d[0].origin.line, 39, "{}", d[0]);
    assert!(d[0].message.contains("hould"), "{}", d[0]);
}

#[test]
fn rhai_syntax_error_has_file_position() {
    let (m, d) = compile(&missions().join("syntax_error.rhai")).unwrap();
    assert!(m.is_none());
    assert_eq!(d.len(), 1);
    assert!(d[0].origin.file.ends_with("syntax_error.rhai"));
    assert_eq!(d[0].origin.line, 4, "{}", d[0]);
    assert!(d[0].origin.column > 40, "{}", d[0]);
}

#[test]
fn inline_scripts_know_their_yaml_position() {
    let m = Mission::load(&missions().join("head_circle.yaml")).unwrap();
    let Trigger::When(w) = &m.phases[0].transitions[0].trigger else {
        panic!("when expected")
    };
    assert_eq!((w.origin.line, w.origin.column), (26, 15));
    let tick = m.phases[1].hooks.on_tick.as_ref().unwrap();
    assert_eq!((tick.origin.line, tick.origin.column), (38, 7));
    assert_eq!(tick.file_position(2, 4), (39, 10));
}
