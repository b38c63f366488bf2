//! The script host: conditions, hooks, targets, the budget and the import sandbox.

use std::path::{Path, PathBuf};

use serpens::mission::{
    Mission, Next, OperatorInput, ScriptError, ScriptHost, ScriptLimits, Slot, StateView,
};

fn missions() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("tests/missions")
}

fn host(name: &str) -> (Mission, ScriptHost) {
    let m = Mission::load(&missions().join(name)).expect("mission loads");
    let h = ScriptHost::new(&m, ScriptLimits::default()).expect("scripts compile");
    (m, h)
}

#[test]
fn transitions_are_tried_in_order() {
    let (_, mut h) = host("head_circle.yaml");
    let mut s = StateView {
        phase_t_s: 1.0,
        ..Default::default()
    };
    assert_eq!(h.evaluate_transitions(0, &s).unwrap(), None);
    s.operator.buttons.insert("stop".into());
    assert_eq!(
        h.evaluate_transitions(0, &s).unwrap(),
        Some(Next::Abort {
            reason: "operator stop".into()
        })
    );
    s.phase_t_s = 4.0;
    assert_eq!(
        h.evaluate_transitions(0, &s).unwrap(),
        Some(Next::Phase {
            index: 1,
            name: "circle".into()
        }),
        "the condition comes first"
    );
    s.phase_t_s = 9.9;
    assert_eq!(h.evaluate_transitions(1, &s).unwrap(), None);
    s.phase_t_s = 10.0;
    assert!(matches!(
        h.evaluate_transitions(1, &s).unwrap(),
        Some(Next::Phase { index: 2, .. })
    ));
    // A mission-script function in a condition.
    s.phase_t_s = 1.5;
    assert_eq!(h.evaluate_transitions(2, &s).unwrap(), Some(Next::Done));
}

#[test]
fn hooks_log_and_keep_mem() {
    let (_, mut h) = host("head_circle.yaml");
    let s = StateView::default();
    h.run_hook(0, Slot::OnEnter, &s).unwrap();
    assert_eq!(h.take_log(), vec!["raising".to_string()]);
    for _ in 0..3 {
        h.run_hook(1, Slot::OnTick, &s).unwrap();
    }
    let mem = h.mem().clone().cast::<rhai::Map>();
    assert_eq!(mem["ticks"].as_int().unwrap(), 3);
}

#[test]
fn target_function_uses_stdlib() {
    let (_, mut h) = host("head_circle.yaml");
    let (pose, rate) = h
        .target(1, Slot::Head, 0.0, &StateView::default(), 6)
        .unwrap();
    assert!((pose[0] - 0.35).abs() < 1e-12, "{pose:?}");
    assert!(rate.is_none());
}

#[test]
fn runaway_script_is_stopped_by_the_budget() {
    let (_, mut h) = host("runaway.yaml");
    h.begin_tick();
    let err = h
        .run_hook(0, Slot::OnTick, &StateView::default())
        .unwrap_err();
    assert!(matches!(err, ScriptError::Budget { .. }), "{err}");
    let text = err.to_string();
    assert!(text.contains("runaway.yaml:9:"), "{text}");
    assert!(text.contains("100000 operations"), "{text}");
}

#[test]
fn the_tick_budget_spans_calls() {
    let m = Mission::load(&missions().join("head_circle.yaml")).unwrap();
    let limits = ScriptLimits {
        max_operations_per_tick: 40,
        ..Default::default()
    };
    let mut h = ScriptHost::new(&m, limits).unwrap();
    let s = StateView::default();
    h.begin_tick();
    let mut failed = None;
    for i in 0..20 {
        if let Err(e) = h.run_hook(1, Slot::OnTick, &s) {
            failed = Some((i, e));
            break;
        }
    }
    let (i, e) = failed.expect("the cycle budget trips");
    assert!(i > 0, "one call alone fits");
    assert!(e.to_string().contains("control cycle"), "{e}");
    h.begin_tick();
    h.run_hook(1, Slot::OnTick, &s)
        .expect("a new cycle has a fresh budget");
    for _ in 0..20 {
        let _ = h.run_hook(1, Slot::OnTick, &s);
    }
    assert!(
        h.run_hook(1, Slot::OnTick, &s).is_err(),
        "same cycle: still over"
    );
    let later = StateView {
        t_s: 0.1,
        ..Default::default()
    };
    h.run_hook(1, Slot::OnTick, &later)
        .expect("a new mission time starts a new cycle");
}

#[test]
fn imports_outside_the_sandbox_are_rejected() {
    let (_, mut h) = host("escape.yaml");
    let s = StateView::default();
    let e = h.run_hook(0, Slot::OnEnter, &s).unwrap_err().to_string();
    assert!(e.contains("refused"), "{e}");
    assert!(e.contains("escape.yaml:8:"), "{e}");
    let e = h.run_hook(0, Slot::OnTick, &s).unwrap_err().to_string();
    assert!(e.contains("refused"), "{e}");
    h.run_hook(0, Slot::OnExit, &s)
        .expect("stdlib imports work");
    assert_eq!(h.take_log(), vec!["0.5".to_string()]);
}

#[test]
fn state_is_visible_to_scripts() {
    let dir = std::env::temp_dir().join(format!("serpens-state-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let p = dir.join("m.yaml");
    std::fs::write(
        &p,
        format!(
            "name: s\nrobot: {}/missions/robots/paper_snake15.yaml\nphases:\n  - name: a\n    controller: hold\n    transitions:\n      - when: |\n          state.head[2] > 0.1 && state.mode == \"LLG\" && state.hook == \"engaged\"\n            && state.operator.axes.left_y > 0.4 && \"x\" in state.operator.buttons\n            && state.params.u_lim == 2.0 && state.sim_truth.passed\n        next: done\n",
            env!("CARGO_MANIFEST_DIR")
        ),
    )
    .unwrap();
    let m = Mission::load(&p).unwrap();
    let mut h = ScriptHost::new(&m, ScriptLimits::default()).unwrap();
    let mut s = StateView {
        head: [0.0, 0.0, 0.2, 0.0, 0.0, 0.0],
        mode: "LLG".into(),
        hook: serpens::backend::HookState::Engaged,
        operator: OperatorInput {
            buttons: ["x".to_string()].into(),
            axes: [("left_y".to_string(), 0.5)].into(),
        },
        sim_truth: Some(serpens::backend::SimTruth {
            passed: true,
            ..Default::default()
        }),
        ..Default::default()
    };
    assert_eq!(h.evaluate_transitions(0, &s).unwrap(), Some(Next::Done));
    s.hook = serpens::backend::HookState::Free;
    assert_eq!(h.evaluate_transitions(0, &s).unwrap(), None);
    // Without sim_truth (hardware) the property access fails, at its YAML position.
    s.sim_truth = None;
    s.hook = serpens::backend::HookState::Engaged;
    let e = h.evaluate_transitions(0, &s).unwrap_err().to_string();
    assert!(e.contains("m.yaml:10:61:") && e.contains("passed"), "{e}");
}

#[test]
fn a_runaway_rhai_mission_is_stopped_at_load() {
    let dir = std::env::temp_dir().join(format!("serpens-runaway-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let p = dir.join("m.rhai");
    std::fs::write(
        &p,
        "let m = mission(\"x\");\nlet n = 0;\nwhile true { n += 1; }\n",
    )
    .unwrap();
    let (m, d) = serpens::mission::compile(&p).unwrap();
    assert!(m.is_none());
    assert_eq!(d.len(), 1);
    assert_eq!(d[0].origin.line, 3, "{}", d[0]);
    assert!(d[0].message.contains("script stopped"), "{}", d[0]);
}
