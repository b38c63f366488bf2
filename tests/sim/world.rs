//! The door world on the simulator: collisions with a wall, the door closing and resting on the
//! body, passing, and invalid commands.

use std::path::Path;

use serpens::backend::sim::{Obstacle, Posture, SimBackend, SimParams, World};
use serpens::backend::{Backend, Command, HookState};
use serpens::kinematics::Mode;
use serpens::robot::Robot;

fn robot() -> Robot {
    Robot::load(&Path::new(env!("CARGO_MANIFEST_DIR")).join("missions/robots/paper_snake15.yaml"))
        .expect("paper robot")
}

fn world() -> World {
    World::load(&Path::new(env!("CARGO_MANIFEST_DIR")).join("missions/worlds/paper_door.yaml"))
        .expect("paper door world")
}

fn straight(x: f64, y: f64, yaw: f64) -> Option<Posture> {
    Some(Posture {
        base_x_m: x,
        base_y_m: y,
        base_yaw_rad: yaw,
        joints_rad: None,
    })
}

fn hold(sim: &mut SimBackend, seconds: f64) {
    let r = robot();
    let goals = sim.sim_truth().unwrap().joints_rad;
    let mode = Mode::all_grounded(r.n);
    for _ in 0..(seconds / 0.1).round() as usize {
        sim.command(Command {
            goals_rad: &goals,
            mode: &mode,
        })
        .unwrap();
        sim.advance(0.1).unwrap();
    }
}

#[test]
fn world_start_posture_is_clear_and_outside() {
    let sim = SimBackend::new(&robot(), Some(world()), None, SimParams::default()).unwrap();
    let t = sim.sim_truth().unwrap();
    assert_eq!(t.collisions, 0, "{:?}", t.collision_log);
    assert!(!t.passed);
    assert_eq!(t.door_angle_rad, Some(0.0));
    assert_eq!(sim.hook_state(), HookState::Free);
}

#[test]
fn a_link_through_the_wall_is_recorded_with_time_and_link() {
    // Straight robot crossing the wall 1.5 m from the hinge: base outside at x = 0.3, head
    // pointing inside (yaw π), so the head part (links 1..≈6) crosses x = 0.
    let mut sim = SimBackend::new(
        &robot(),
        Some(world()),
        straight(0.3, -1.5, std::f64::consts::PI),
        SimParams::default(),
    )
    .unwrap();
    let t = sim.sim_truth().unwrap();
    assert!(t.collisions >= 1);
    let rec = &t.collision_log[0];
    assert_eq!(rec.time_s, 0.0);
    assert_eq!(rec.with, Obstacle::Wall("wall_hinge_side".into()));
    // Head tip at x = 0.3 − 6·0.0985 = −0.291: only links of the head end (1..6) reach the
    // wall at x = 0.
    assert!(
        t.collision_log.iter().all(|c| c.link <= 6),
        "{:?}",
        t.collision_log
    );
    // Onsets only: holding still records nothing new.
    let n = t.collisions;
    hold(&mut sim, 0.5);
    assert_eq!(sim.sim_truth().unwrap().collisions, n);
    assert!(!sim.sim_truth().unwrap().passed);
}

#[test]
fn released_door_closes_and_rests_on_a_body_in_the_doorway() {
    // Far from the door: it closes.
    let mut sim = SimBackend::new(&robot(), Some(world()), None, SimParams::default()).unwrap();
    sim.set_door_angle(60f64.to_radians());
    hold(&mut sim, 4.0);
    let t = sim.sim_truth().unwrap();
    assert_eq!(t.door_angle_rad, Some(0.0));
    assert!(!t.door_contact);

    // A straight body lying through the doorway, 0.25 m from the hinge: the door comes to rest
    // on it.
    let mut sim = SimBackend::new(
        &robot(),
        Some(world()),
        straight(0.6, 0.25, std::f64::consts::PI),
        SimParams::default(),
    )
    .unwrap();
    // Placed through the closed leaf, the body overlaps it: collisions at t = 0 only.
    let at_start = sim.sim_truth().unwrap().collisions;
    assert!(sim
        .sim_truth()
        .unwrap()
        .collision_log
        .iter()
        .all(|c| c.time_s == 0.0 && c.with == Obstacle::Wall("door leaf".into())));
    // Opened beyond the body (60° would put the leaf into it, a set-up collision), the leaf
    // closes onto it.
    sim.set_door_angle(70f64.to_radians());
    hold(&mut sim, 4.0);
    let t = sim.sim_truth().unwrap();
    let angle = t.door_angle_rad.unwrap();
    assert!(t.door_contact);
    // Leaf tip over the body: 0.47·cos θ = 0.25 − 0.045 − 0.01.
    let expected = ((0.25 - 0.045 - 0.01) / 0.47f64).acos();
    assert!((angle - expected).abs() < 1e-3, "{angle} vs {expected}");
    assert_eq!(t.collisions, at_start, "contact is not a collision");
    assert!(!t.passed);
}

#[test]
fn passed_is_detected_inside_with_the_door_closed() {
    // Entirely inside, parallel to the wall.
    let mut sim = SimBackend::new(
        &robot(),
        Some(world()),
        straight(-0.5, -1.0, std::f64::consts::FRAC_PI_2),
        SimParams::default(),
    )
    .unwrap();
    let t = sim.sim_truth().unwrap();
    assert!(t.passed);
    assert_eq!(t.passed_at_s, Some(0.0));
    // Open door: not passed until it has closed again.
    sim.set_door_angle(0.5);
    assert!(!sim.sim_truth().unwrap().passed);
    hold(&mut sim, 3.0);
    assert!(sim.sim_truth().unwrap().passed);
}

#[test]
fn invalid_commands_are_errors_not_panics() {
    let r = robot();
    let mut sim = SimBackend::new(&r, None, None, SimParams::default()).unwrap();
    let mode = Mode::all_grounded(r.n);
    let short = vec![0.0; 3];
    assert!(sim
        .command(Command {
            goals_rad: &short,
            mode: &mode
        })
        .is_err());
    let goals = vec![0.0; r.joint_count()];
    let bad_mode = Mode::all_grounded(4);
    assert!(sim
        .command(Command {
            goals_rad: &goals,
            mode: &bad_mode
        })
        .is_err());
    let mut nan = goals.clone();
    nan[3] = f64::NAN;
    assert!(sim
        .command(Command {
            goals_rad: &nan,
            mode: &mode
        })
        .is_err());
    assert!(sim.advance(-1.0).is_err());
    // A wrong posture is an error at construction.
    let bad = Posture {
        joints_rad: Some(vec![0.0; 5]),
        ..Posture::default()
    };
    assert!(SimBackend::new(&r, None, Some(bad), SimParams::default()).is_err());
}

#[test]
fn readings_are_quantised_truth_is_not() {
    let r = robot();
    let joints: Vec<f64> = (0..r.joint_count())
        .map(|k| 0.01 * k as f64 + 0.0003)
        .collect();
    let posture = Posture {
        joints_rad: Some(joints.clone()),
        ..Posture::default()
    };
    let mut sim = SimBackend::new(&r, None, Some(posture), SimParams::default()).unwrap();
    let reading = sim.read_joints().unwrap();
    let tick = std::f64::consts::TAU / 4096.0;
    for (q, truth) in reading.positions_rad.iter().zip(&joints) {
        assert!(((q / tick) - (q / tick).round()).abs() < 1e-9);
        assert!((q - truth).abs() <= 0.5 * tick + 1e-12);
    }
    assert_eq!(sim.sim_truth().unwrap().joints_rad, joints);
}
