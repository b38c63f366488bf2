//! Target sampling through the public API: frames, waypoints, arcs, Rhai targets, teleop,
//! joint postures and curves.

use std::collections::BTreeMap;
use std::path::{Path, PathBuf};

use serpens::mission::trajectory::head_to_world;
use serpens::mission::{
    EntryState, FramePose, Mission, OperatorScript, ScriptHost, ScriptLimits, StateView,
    TargetSampler,
};

fn missions() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("tests/missions")
}

fn entry() -> EntryState {
    EntryState {
        head: [0.4, -0.2, 0.1, 0.0, 0.0, 0.3],
        tail: [-1.0, 0.1, 0.2],
        joints_rad: vec![0.1; 29],
        link_length_m: 0.0985,
    }
}

fn write(name: &str, body: &str) -> PathBuf {
    let dir = std::env::temp_dir().join(format!("serpens-sampling-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let p = dir.join(name);
    std::fs::write(
        &p,
        format!(
            "name: s\nrobot: {}/missions/robots/paper_snake15.yaml\n{body}",
            env!("CARGO_MANIFEST_DIR")
        ),
    )
    .unwrap();
    p
}

#[test]
fn waypoints_in_a_frame_come_out_in_the_world() {
    let m = Mission::load(&missions().join("head_circle.yaml")).unwrap();
    let frames = m.resolve_frames(&BTreeMap::new()).unwrap();
    let mut host = ScriptHost::new(&m, ScriptLimits::default()).unwrap();
    let mut s = TargetSampler::new(&m, 0, entry()).unwrap();
    let st = StateView::default();
    let at = |s: &mut TargetSampler, host: &mut ScriptHost, t| {
        s.sample(t, &st, &frames, host).unwrap().head.unwrap()
    };
    let (p0, r0) = at(&mut s, &mut host, 0.0);
    for k in 0..6 {
        assert!(
            (p0[k] - entry().head[k]).abs() < 1e-12,
            "starts at the entry pose"
        );
        assert!(r0[k].abs() < 1e-12);
    }
    let (p2, r2) = at(&mut s, &mut host, 2.0);
    let want = [0.8, 0.0, 0.15, 0.0, 0.0, std::f64::consts::FRAC_PI_2];
    for k in 0..6 {
        assert!((p2[k] - want[k]).abs() < 1e-12, "{p2:?}");
        assert!(r2[k].abs() < 1e-12, "min-jerk waypoint: at rest");
    }
    let h = 1e-6;
    for t in [0.3, 1.1, 2.7, 3.5] {
        let (_, r) = at(&mut s, &mut host, t);
        let (a, _) = at(&mut s, &mut host, t - h);
        let (b, _) = at(&mut s, &mut host, t + h);
        for k in 0..6 {
            let fd = (b[k] - a[k]) / (2.0 * h);
            assert!((fd - r[k]).abs() < 1e-6, "t={t} k={k}: {} vs {fd}", r[k]);
        }
    }
}

#[test]
fn rhai_target_rate_by_difference_matches_the_exact_rate() {
    let p = write(
        "rhai.yaml",
        "stdlib: [trajectories]\nphases:\n  - name: a\n    controller: head_pose\n    targets:\n      head: { rhai: \"circle(t, [0.3, 0.0, 0.2], 0.05, 10.0)\" }\n  - name: b\n    controller: head_pose\n    targets:\n      head: { rhai: \"circle_with_rate(t, [0.3, 0.0, 0.2], 0.05, 10.0)\" }\n",
    );
    let m = Mission::load(&p).unwrap();
    let frames = m.resolve_frames(&BTreeMap::new()).unwrap();
    let mut host = ScriptHost::new(&m, ScriptLimits::default()).unwrap();
    let st = StateView::default();
    let mut a = TargetSampler::new(&m, 0, entry()).unwrap();
    let mut b = TargetSampler::new(&m, 1, entry()).unwrap();
    for t in [0.0, 1.3, 4.0] {
        host.begin_tick();
        let (pa, ra) = a.sample(t, &st, &frames, &mut host).unwrap().head.unwrap();
        let (pb, rb) = b.sample(t, &st, &frames, &mut host).unwrap().head.unwrap();
        for k in 0..6 {
            assert!((pa[k] - pb[k]).abs() < 1e-12);
            assert!(
                (ra[k] - rb[k]).abs() < 1e-4,
                "t={t} k={k}: {} vs {}",
                ra[k],
                rb[k]
            );
        }
    }
}

#[test]
fn teleop_integrates_operator_axes() {
    let p = write(
        "teleop.yaml",
        "frames:\n  f: { x_m: 1.0, y_m: 0.0, z_m: 0.0, yaw: { deg: 90 } }\nphases:\n  - name: a\n    controller: head_pose\n    targets:\n      head:\n        frame: f\n        teleop: { x: { axis: left_y, rate: 0.1 }, yaw: { axis: right_x, rate: -0.5 } }\n",
    );
    let m = Mission::load(&p).unwrap();
    let frames = m.resolve_frames(&BTreeMap::new()).unwrap();
    let mut host = ScriptHost::new(&m, ScriptLimits::default()).unwrap();
    let op = OperatorScript::from_csv(
        "time_s,buttons,left_y,right_x\n0.0,,0.5,0.0\n1.0,,0.0,1.0\n",
        Path::new("op.csv"),
    )
    .unwrap();
    let mut s = TargetSampler::new(&m, 0, entry()).unwrap();
    let mut last = None;
    for k in 0..=20 {
        let t = k as f64 * 0.1;
        let st = StateView {
            operator: op.at(t),
            ..Default::default()
        };
        last = s.sample(t, &st, &frames, &mut host).unwrap().head;
        if k == 5 {
            let (_, r) = last.unwrap();
            // 0.05 m/s along the frame's x, which is the world's y.
            assert!(r[0].abs() < 1e-12 && (r[1] - 0.05).abs() < 1e-12, "{r:?}");
        }
    }
    let (p, r) = last.unwrap();
    // 1 s at 0.05 m/s along world y, then 1 s of yaw at −0.5 rad/s.
    assert!((p[1] - (entry().head[1] + 0.05)).abs() < 1e-9, "{p:?}");
    assert!((p[0] - entry().head[0]).abs() < 1e-9, "{p:?}");
    assert!((p[5] - (entry().head[5] - 0.5)).abs() < 1e-9, "{p:?}");
    assert!((r[5] + 0.5).abs() < 1e-12);
}

#[test]
fn door_mission_phases_sample() {
    let m = Mission::load(&missions().join("door_phases.yaml")).unwrap();
    assert!(
        serpens::mission::check::check_scripts(&m).is_empty(),
        "{:#?}",
        serpens::mission::check::check_scripts(&m)
    );
    // The door frame comes from the world; without it the runtime gets a clear error.
    let missing = m.resolve_frames(&BTreeMap::new()).unwrap_err();
    assert_eq!(missing.world_name, "door");
    assert!(missing.to_string().contains("frame `door`"), "{missing}");
    let door = FramePose {
        x_m: 2.0,
        y_m: 1.0,
        z_m: 0.0,
        yaw_rad: 0.5,
    };
    let frames = m
        .resolve_frames(&BTreeMap::from([("door".to_string(), door)]))
        .unwrap();
    let mut host = ScriptHost::new(&m, ScriptLimits::default()).unwrap();
    let st = StateView::default();
    // Pull: the hook stays on the knob's circle about the hinge, facing the leaf.
    let mut pull = TargetSampler::new(&m, 1, entry()).unwrap();
    for t in [0.0, 5.0, 10.0] {
        let (p, _) = pull
            .sample(t, &st, &frames, &mut host)
            .unwrap()
            .head
            .unwrap();
        let phi = 60f64.to_radians() * serpens::mission::trajectory::min_jerk(t / 10.0).0;
        let knob = head_to_world(
            &door,
            &[
                0.47 * phi.cos(),
                -0.47 * phi.sin(),
                0.25,
                0.0,
                0.0,
                std::f64::consts::FRAC_PI_2 - phi,
            ],
        );
        for k in 0..6 {
            assert!(
                (p[k] - knob[k]).abs() < 1e-9,
                "t={t} k={k}: {p:?} vs {knob:?}"
            );
        }
    }
    // Enter: head held at entry, tail moving.
    let mut enter = TargetSampler::new(&m, 2, entry()).unwrap();
    let s = enter.sample(15.0, &st, &frames, &mut host).unwrap();
    assert_eq!(s.head.unwrap().0, entry().head);
    assert!(s.tail.unwrap().1.iter().any(|r| r.abs() > 1e-4));
    // Push: tail first along the curve; the body's own shape behind the head.
    let mut push = TargetSampler::new(&m, 3, entry()).unwrap();
    let s = push.sample(10.0, &st, &frames, &mut host).unwrap();
    assert!((s.curve_s_m.unwrap() + 0.2).abs() < 1e-12);
    let (ky, _) = push.curvature(-0.0985 * 1.0);
    assert!((ky + 0.1 / (2.0 * 0.0985)).abs() < 1e-9, "{ky}");
    // Beyond the tail (s below −2nl) the curve is the `extend` curve; nothing lies ahead of the
    // head (own shape is for propagating the body backwards, Sec. 3).
    let (ky, kp) = push.curvature(-3.5);
    assert!(
        (ky - 2.0 * (6.0f64 * -3.5).sin()).abs() < 1e-9 && kp == 0.0,
        "{ky} {kp}"
    );
    assert_eq!(push.curvature(0.1), (0.0, 0.0));
}

#[test]
fn joint_pose_interpolates_and_hold_holds() {
    let to: Vec<String> = (0..29).map(|_| "0.5".to_string()).collect();
    let p = write(
        "joints.yaml",
        &format!(
            "phases:\n  - name: a\n    controller: joint_pose\n    targets:\n      joints: {{ to: [{}], duration_s: 2.0, law: linear }}\n    transitions:\n      - {{ timeout_s: 2.0, next: b }}\n  - name: b\n    controller: hold\n",
            to.join(", ")
        ),
    );
    let m = Mission::load(&p).unwrap();
    let frames = m.resolve_frames(&BTreeMap::new()).unwrap();
    let mut host = ScriptHost::new(&m, ScriptLimits::default()).unwrap();
    let st = StateView::default();
    let mut a = TargetSampler::new(&m, 0, entry()).unwrap();
    let j = a
        .sample(1.0, &st, &frames, &mut host)
        .unwrap()
        .joints
        .unwrap();
    assert!(j.iter().all(|q| (q - 0.3).abs() < 1e-12), "{j:?}");
    let j = a
        .sample(5.0, &st, &frames, &mut host)
        .unwrap()
        .joints
        .unwrap();
    assert!(j.iter().all(|q| (q - 0.5).abs() < 1e-12));
    let mut b = TargetSampler::new(&m, 1, entry()).unwrap();
    assert_eq!(
        b.sample(3.0, &st, &frames, &mut host)
            .unwrap()
            .joints
            .unwrap(),
        entry().joints_rad
    );
    // Wrong joint count is caught at load, with the robot's count.
    let p = write(
        "joints_bad.yaml",
        "phases:\n  - name: a\n    controller: joint_pose\n    targets:\n      joints: { to: [0.1, 0.2], duration_s: 2.0 }\n",
    );
    let e = Mission::load(&p).unwrap_err().to_string();
    assert!(
        e.contains("need 29 joint angles") && e.contains("joints_bad.yaml:7:"),
        "{e}"
    );
}

/// A phase entered off the selection grid (at tick 3 with `t_σ/t_s = 10`) still predicts each of
/// its selections with the targets at the coming ticks, Eq. (20): the logged scores are
/// reproduced from targets the test computes itself (a linear waypoint law, so the target at
/// phase time τ is `e + (p₁ − e)·τ/T`), and not from the present target repeated.
#[test]
fn a_phase_entered_off_the_selection_grid_predicts_with_the_coming_targets() {
    use serpens::control::joint_input::{ModelState, Target};
    use serpens::control::selection::ModeSelector;
    use serpens::kinematics::{head_pose_for_base, Geometry, ModelPhase};
    use serpens::mission::launch::{run_in_sim, RunOptions, SimRun};
    use serpens::robot::Robot;
    use serpens::telemetry::Telemetry;

    let robot_path =
        Path::new(env!("CARGO_MANIFEST_DIR")).join("missions/robots/paper_snake15.yaml");
    let robot = Robot::load(&robot_path).unwrap();
    let g = Geometry::of(&robot);
    let mut joints = vec![0.0; 29];
    joints[1] = -0.3;
    joints[3] = -0.3;
    joints[5] = 0.75;
    let head = head_pose_for_base(&g, 0.0, 0.0, 0.0, &joints);
    let goal: Vec<f64> = head
        .iter()
        .zip([0.06, 0.04, -0.02, 0.0, 0.05, 0.1])
        .map(|(a, d)| a + d)
        .collect();
    let duration_s = 4.0;
    let joints_yaml: Vec<String> = joints.iter().map(|j| format!("{j}")).collect();
    let goal_yaml: Vec<String> = goal.iter().map(|v| format!("{v:?}")).collect();
    let path = write(
        "off_grid.yaml",
        &format!(
            "start: {{ base_xy_m: [0.0, 0.0], base_yaw: 0.0, joints: [{}] }}\n\
             params: {{ k_p: [0.8] }}\n\
             phases:\n\
             \x20 - {{ name: wait, controller: hold, transitions: [{{ timeout_s: 0.3, next: track }}] }}\n\
             \x20 - name: track\n\
             \x20   controller: head_pose\n\
             \x20   modes: s1\n\
             \x20   targets: {{ head: {{ law: linear, waypoints: [{{ t_s: {duration_s}, pose: [{}] }}] }} }}\n\
             \x20   transitions: [{{ timeout_s: 2.5, next: done }}]\n",
            joints_yaml.join(", "),
            goal_yaml.join(", ")
        ),
    );
    let out = std::env::temp_dir().join(format!("serpens-off-grid-{}", std::process::id()));
    let opts = SimRun::from(RunOptions {
        out_dir: Some(out.clone()),
        ..Default::default()
    });
    let (_, summary) = run_in_sim(&path, &opts, &mut |_| {}).expect("runs");
    assert_eq!(summary.outcome, "passed", "{}", summary.reason);
    let t = Telemetry::read(&out.join("telemetry.jsonl")).expect("telemetry reads");
    let mission = Mission::load(&path).unwrap();
    let params = mission.params.clone();
    let cycles = params.cycles_per_selection();
    assert_eq!(cycles, 10);

    let track: Vec<_> = t.ticks.iter().filter(|k| k.phase == "track").collect();
    let entry_tick = t.ticks.iter().position(|k| k.phase == "track").unwrap();
    assert_eq!(entry_tick, 3, "the phase is entered at tick 3");
    let e = track[0].target.head.expect("a head target");
    let target_at = |tau: f64| -> Target {
        let s = (tau / duration_s).clamp(0.0, 1.0);
        let moving = tau < duration_s;
        Target {
            w: (0..6).map(|i| e[i] + (goal[i] - e[i]) * s).collect(),
            w_rate: (0..6)
                .map(|i| {
                    if moving {
                        (goal[i] - e[i]) / duration_s
                    } else {
                        0.0
                    }
                })
                .collect(),
        }
    };
    // The logged targets follow the test's own law (the last tick, where the mission ends,
    // samples none).
    for k in &track[..track.len() - 1] {
        let w = target_at(k.phase_t).w;
        let logged = k.target.head.expect("a head target");
        for i in 0..6 {
            assert!(
                (w[i] - logged[i]).abs() < 1e-12,
                "target at {} s",
                k.phase_t
            );
        }
    }

    let (_, candidates) = robot.mode_set("s1").unwrap();
    let mut selector = ModeSelector::new(&g);
    let mut checked = 0;
    for (i, k) in track.iter().enumerate() {
        let Some(sel) = &k.selection else { continue };
        assert_eq!(i % cycles, 0, "selections every t_σ from the phase's entry");
        if i == 0 {
            continue;
        }
        // The selection started a tick earlier from the state predicted for this tick: that
        // tick's joints read advanced by its input over `t_s`, and its estimate after its step
        // (logged there: the estimate integrates the commanded input, as the prediction does).
        let before = &track[i - 1];
        let mut psi = g.model_part(&before.joints_measured);
        for (p, u) in psi.iter_mut().zip(&before.u) {
            *p += u * params.t_s;
        }
        let state = ModelState {
            head_pose: before.estimate.head,
            psi,
        };
        let coming: Vec<Target> = (0..cycles)
            .map(|j| target_at(k.phase_t + j as f64 * params.t_s))
            .collect();
        let frozen = vec![target_at(k.phase_t)];
        let with_coming = selector
            .select(candidates, &state, ModelPhase::HeadPose, &coming, &params)
            .expect("a selection");
        let with_frozen = selector
            .select(candidates, &state, ModelPhase::HeadPose, &frozen, &params)
            .expect("a selection");
        let mut frozen_differs = false;
        for ((logged, c), f) in sel
            .scores
            .iter()
            .zip(&with_coming.scores)
            .zip(&with_frozen.scores)
        {
            assert_eq!(logged.mode, c.mode.to_string());
            assert_eq!(logged.excluded, c.excluded);
            assert!(
                (logged.j - c.j).abs() <= 1e-9 * c.j.abs().max(1.0),
                "at {} s mode {}: logged J {} but the coming targets give {}",
                k.t,
                logged.mode,
                logged.j,
                c.j
            );
            frozen_differs |= (f.j - c.j).abs() > 1e-6 * c.j.abs().max(1.0);
        }
        assert!(
            frozen_differs,
            "the frozen target must give other scores here"
        );
        checked += 1;
    }
    assert!(checked >= 2, "{checked} selections off the grid checked");
    let _ = std::fs::remove_dir_all(&out);
}
