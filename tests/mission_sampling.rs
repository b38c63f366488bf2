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
