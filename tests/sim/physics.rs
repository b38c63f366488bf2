//! The physics backend (`docs/physics.md`): the robot at rest carries its weight on its
//! wheels, the servos follow and run out of torque where they should, the door's spring and
//! stops, determinism, and an unstable simulation reported as a fault.

use std::path::Path;

use serpens::backend::physics::{PhysicsBackend, PhysicsParams, WheelAxles};
use serpens::backend::sim::World;
use serpens::backend::{Backend, Command, Fault, SimTruth};
use serpens::kinematics::Mode;
use serpens::math::DVec3;
use serpens::robot::Robot;

fn manifest(rel: &str) -> std::path::PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join(rel)
}

fn robot() -> Robot {
    Robot::load(&manifest("missions/robots/paper_snake15.yaml")).unwrap()
}

fn all_grounded() -> Mode {
    "G".repeat(15).parse().unwrap()
}

fn hold(b: &mut PhysicsBackend, goals: &[f64], mode: &Mode, seconds: f64) {
    let cycles = (seconds / 0.1).round() as usize;
    for _ in 0..cycles {
        b.command(Command {
            goals_rad: goals,
            mode,
        })
        .unwrap();
        b.advance(0.1).unwrap();
    }
}

#[test]
fn at_rest_the_floor_carries_the_robots_weight_on_every_wheel() {
    let mut b = PhysicsBackend::new(&robot(), None, None, PhysicsParams::default()).unwrap();
    assert_eq!(b.multibody_dofs(), 6 + 29 + 30);
    rests_on_every_wheel(&mut b);
}

/// Impulse axles (each wheel its own body on an impulse joint) with four Gauss–Seidel
/// iterations per substep and 40 g hubs (links 30 g lighter: the same 6.3 kg). The multibody
/// keeps the links only, and the robot still rests on every wheel as the multibody's does.
#[test]
fn with_impulse_axles_and_heavier_hubs_the_robot_rests_on_every_wheel() {
    let (r, params) = on_impulse_axles(robot());
    let mut b = PhysicsBackend::new(&r, None, None, params).unwrap();
    assert_eq!(b.multibody_dofs(), 6 + 29);
    assert!((b.robot_mass_kg() - 6.3).abs() < 1e-9);
    rests_on_every_wheel(&mut b);
}

/// The robot file's own 10 g wheels on impulse axles, even with four Gauss–Seidel iterations,
/// do not rest as the multibody's do: after the same second some wheel slides or some axle
/// sits off the wheel radius by more than the 0.5 mm `rests_on_every_wheel` allows (the reason
/// the option is documented with heavier hubs). Should they ever hold, this fails, and the
/// docs' advice is out of date.
#[test]
fn the_robot_files_light_wheels_do_not_hold_on_impulse_axles() {
    let params = PhysicsParams {
        wheel_axles: WheelAxles::Impulse,
        pgs_iterations: 4,
        ..PhysicsParams::default()
    };
    let mut b = PhysicsBackend::new(&robot(), None, None, params).unwrap();
    hold(&mut b, &[0.0; 29], &all_grounded(), 1.0);
    let t = b.sim_truth().unwrap();
    let axle_off_m = t
        .wheel_heights_m
        .iter()
        .fold(0.0f64, |m, h| m.max((h - 0.04).abs()));
    eprintln!(
        "slip {:.4} m/s, axle off by up to {axle_off_m:.4} m",
        t.slip_m_s
    );
    assert!(t.slip_m_s >= 1e-3 || axle_off_m >= 5e-4);
}

/// `r` with 40 g hubs and 170 g links (the same 6.3 kg), and the physics parameters of impulse
/// axles with four Gauss–Seidel iterations per substep (`docs/physics.md`, *Speed*).
pub(super) fn on_impulse_axles(mut r: Robot) -> (Robot, PhysicsParams) {
    r.physics.link_mass_kg = 0.17;
    r.physics.wheel_mass_kg = 0.04;
    let params = PhysicsParams {
        wheel_axles: WheelAxles::Impulse,
        pgs_iterations: 4,
        ..PhysicsParams::default()
    };
    (r, params)
}

/// Held at the all-zero posture for 1 s: the floor carries the 6.3 kg robot's weight, every
/// pair is on the floor, nothing slips, the axles at the wheel radius, the joints near zero.
fn rests_on_every_wheel(b: &mut PhysicsBackend) {
    hold(b, &[0.0; 29], &all_grounded(), 1.0);
    let t = b.sim_truth().unwrap();
    let f = t.forces.as_ref().unwrap();
    // 30 links and 30 wheels, 6.3 kg in all (0.2 and 0.01 kg: the robot file's defaults).
    let weight_n = 6.3 * 9.81;
    let total: f64 = f.wheel_normal_n.iter().sum();
    eprintln!(
        "floor force {total:.3} N for a weight of {weight_n:.3} N: {:?}",
        f.wheel_normal_n
    );
    assert!((total - weight_n).abs() < 0.02 * weight_n, "{total}");
    assert!(t.grounded.iter().all(|g| *g), "{:?}", t.grounded);
    // At rest: no slip, the axles at the wheel radius to within the contact's allowed
    // penetration (0.5 mm), the joints near their goals.
    assert!(t.slip_m_s < 1e-3, "{}", t.slip_m_s);
    for h in &t.wheel_heights_m {
        assert!((h - 0.04).abs() < 5e-4, "{h}");
    }
    assert!(
        t.joints_rad.iter().all(|q| q.abs() < 0.02),
        "{:?}",
        t.joints_rad
    );
}

/// Statics of the paper robot's head part (links 1–6, wheel pairs 1 and 2 on joints 2 and 4)
/// held up by the pitch joints 2, 4, 6 above a level base, each a PD servo of gain `k` about
/// its goal (`goals` for joints 2, 4, 6), solved by fixed point in the vertical plane: each
/// joint's torque is the weight ahead of it times its horizontal distance, and
/// `ψ = goal − τ/k`. Returns `([ψ2, ψ4, ψ6], [τ2, τ4, τ6])`.
pub(super) fn head_statics(r: &Robot, k: f64, goals: [f64; 3]) -> ([f64; 3], [f64; 3]) {
    let (m_link, m_wheel) = (r.physics.link_mass_kg, 2.0 * r.physics.wheel_mass_kg);
    let l = r.link_length_m;
    let mut psi = goals;
    let mut tau = [0.0; 3];
    for _ in 0..200 {
        // Elevation of links 5–6, 3–4 and 1–2; a positive pitch raises the part ahead.
        let e = [psi[2] + psi[1] + psi[0], psi[2] + psi[1], psi[2]];
        // Horizontal positions ahead of joint 6: joint 4, joint 2.
        let j4 = 2.0 * l * e[2].cos();
        let j2 = j4 + 2.0 * l * e[1].cos();
        // (mass, x) of links 6, 5 | 4, 3 | 2, 1 and the wheel pairs on joints 4 and 2.
        let masses = [
            (m_link, 0.5 * l * e[2].cos()),
            (m_link, 1.5 * l * e[2].cos()),
            (m_wheel, j4),
            (m_link, j4 + 0.5 * l * e[1].cos()),
            (m_link, j4 + 1.5 * l * e[1].cos()),
            (m_wheel, j2),
            (m_link, j2 + 0.5 * l * e[0].cos()),
            (m_link, j2 + 1.5 * l * e[0].cos()),
        ];
        let about = |x0: f64, from: usize| -> f64 {
            masses[from..]
                .iter()
                .map(|(m, x)| 9.81 * m * (x - x0))
                .sum()
        };
        tau = [about(j2, 6), about(j4, 3), about(0.0, 0)];
        psi = [
            goals[0] - tau[0] / k,
            goals[1] - tau[1] / k,
            goals[2] - tau[2] / k,
        ];
    }
    (psi, tau)
}

#[test]
fn a_raised_head_sags_by_its_torque_over_the_servo_gain_and_a_weak_servo_cannot_raise_it() {
    let r = robot();
    let mode: Mode = "LLGGGGGGGGGGGGG".parse().unwrap();
    let mut goals = vec![0.0; 29];
    goals[5] = 0.5;
    let params = PhysicsParams::default();
    let mut b = PhysicsBackend::new(&r, None, None, params).unwrap();
    assert!((b.robot_mass_kg() - 6.3).abs() < 1e-9);
    hold(&mut b, &goals, &mode, 3.0);
    let (psi, tau) = head_statics(&r, params.servo_stiffness_n_m_per_rad, [0.0, 0.0, 0.5]);
    let measured = b.read_joints().unwrap().positions_rad;
    let t = b.sim_truth().unwrap();
    let torque = &t.forces.as_ref().unwrap().joint_torque_n_m;
    for (i, joint) in [2usize, 4, 6].into_iter().enumerate() {
        let (q, tq) = (measured[joint - 1], torque[joint - 1]);
        eprintln!(
            "joint {joint}: statics {:.4} rad at {:.3} N·m; measured {q:.4} rad at {tq:.3} N·m",
            psi[i], tau[i]
        );
    }
    // Joint 6 carries the head: its reading within quantisation (0.8 mrad) plus 1 mrad of the
    // statics, its torque within 5 % (docs/physics.md: joints 2 and 4 still ring after 3 s).
    assert!(
        (measured[5] - psi[2]).abs() < 2e-3,
        "{} vs {}",
        measured[5],
        psi[2]
    );
    assert!((torque[5] - tau[2]).abs() < 0.05 * tau[2], "{}", torque[5]);
    // The head part's wheels are off the floor; the first base pair carries the head.
    eprintln!("grounded {:?}", t.grounded);
    assert!(
        !t.grounded[0] && !t.grounded[1] && t.grounded[2],
        "{:?}",
        t.grounded
    );

    // A servo of 1 N·m stalls under the same head part: it lags far behind its goal, at its
    // stall torque, and the readings show it.
    // (The robot file's stall torque, which the paper robot's file writes, replaces the
    // backend's default.)
    let mut weak = r.clone();
    weak.physics.servo_stall_torque_n_m = Some(1.0);
    let mut b = PhysicsBackend::new(&weak, None, None, params).unwrap();
    hold(&mut b, &goals, &mode, 1.5);
    let measured = b.read_joints().unwrap().positions_rad[5];
    let torque = b.sim_truth().unwrap().forces.unwrap().joint_torque_n_m[5];
    eprintln!("weak servo: joint 6 at {measured:.4} rad, {torque:.3} N·m");
    assert!(measured < 0.1, "{measured}");
    assert!((torque - 1.0).abs() < 1e-9, "{torque}");
}

/// A short run with moving yaw joints on the door world, as a string that prints every f64
/// exactly, and the readings.
fn wiggle(r: &Robot, params: PhysicsParams) -> (String, Vec<Vec<f64>>) {
    let w = World::load(&manifest("missions/worlds/paper_door.yaml")).unwrap();
    let mut b = PhysicsBackend::new(r, Some(w), None, params).unwrap();
    let readings = crate::determinism::wiggle(&mut b, r.joint_count(), 10);
    (format!("{:?}", b.sim_truth().unwrap()), readings)
}

#[test]
fn identical_runs_are_bit_identical() {
    let (r, impulse) = on_impulse_axles(robot());
    for (r, params) in [(robot(), PhysicsParams::default()), (r, impulse)] {
        let (a, ra) = wiggle(&r, params);
        let (b, rb) = wiggle(&r, params);
        assert!(a.contains("forces: Some"), "{a}");
        assert_eq!(a, b, "{:?}", params.wheel_axles);
        assert_eq!(ra, rb, "{:?}", params.wheel_axles);
        // The run moved: the readings are not all the start posture.
        assert_ne!(ra[0], ra[9]);
    }
}

#[test]
fn a_blown_up_simulation_is_a_plant_fault_with_finite_truth_and_no_panic() {
    let r = robot();
    let mut b = PhysicsBackend::new(&r, None, None, PhysicsParams::default()).unwrap();
    hold(&mut b, &[0.0; 29], &all_grounded(), 0.2);
    assert!(b.take_faults().is_empty());
    let before = b.sim_truth().unwrap();
    // A kick far beyond anything the robot can do.
    b.kick_head(DVec3::new(0.0, 0.0, 1e4), DVec3::ZERO);
    hold(&mut b, &[0.0; 29], &all_grounded(), 0.3);
    let faults = b.take_faults();
    assert_eq!(faults.len(), 1, "{faults:?}");
    assert!(
        matches!(&faults[0], Fault::Plant(m) if m.contains("physics unstable")),
        "{faults:?}"
    );
    assert!(b.unstable());
    let t = b.sim_truth().unwrap();
    // The last good state: finite, and it serialises (telemetry stays readable).
    assert!(t.head_pose.iter().all(|v| v.is_finite()));
    assert!(t
        .forces
        .as_ref()
        .unwrap()
        .wheel_normal_n
        .iter()
        .all(|v| v.is_finite()));
    let json = serde_json::to_string(&t.forces).unwrap();
    assert!(!json.contains("null"), "{json}");
    // It stopped one step after the kick, at the state before it.
    assert!(
        (t.time_s - before.time_s - 0.005).abs() < 1e-9,
        "{}",
        t.time_s
    );
    assert_eq!(t.head_pose, before.head_pose);
    // More commands are refused by nothing and do not panic; no second fault.
    hold(&mut b, &[0.0; 29], &all_grounded(), 0.2);
    assert!(b.take_faults().is_empty());
}

/// Closing time (s) of the world file's door from `from_rad` at rest, by RK4 of
/// `I θ̈ = −(F_c ρ_k + k θ) − c θ̇` at 0.1 ms, independent of both simulators.
fn closing_time_s(w: &World, from_rad: f64) -> f64 {
    let d = w.door.as_ref().unwrap();
    let acc = |th: f64, om: f64| {
        -(d.closing_force_n * d.knob_distance_m
            + d.stiffness_n_m_per_rad * th
            + d.damping_n_m_s_per_rad * om)
            / d.inertia_kg_m2
    };
    let (mut th, mut om, mut t) = (from_rad, 0.0, 0.0);
    let h = 1e-4;
    while th > 0.0 {
        let (k1t, k1o) = (om, acc(th, om));
        let (k2t, k2o) = (
            om + 0.5 * h * k1o,
            acc(th + 0.5 * h * k1t, om + 0.5 * h * k1o),
        );
        let (k3t, k3o) = (
            om + 0.5 * h * k2o,
            acc(th + 0.5 * h * k2t, om + 0.5 * h * k2o),
        );
        let (k4t, k4o) = (om + h * k3o, acc(th + h * k3t, om + h * k3o));
        th += h / 6.0 * (k1t + 2.0 * k2t + 2.0 * k3t + k4t);
        om += h / 6.0 * (k1o + 2.0 * k2o + 2.0 * k3o + k4o);
        t += h;
    }
    t
}

#[test]
fn the_door_closes_from_sixty_degrees_on_its_spring_and_stays_on_its_stop() {
    let r = robot();
    let mut w = World::load(&manifest("missions/worlds/paper_door.yaml")).unwrap();
    let from = 60f64.to_radians();
    w.door.as_mut().unwrap().initial_opening_rad = from;
    let expected = closing_time_s(&w, from);
    let mut b = PhysicsBackend::new(&r, Some(w), None, PhysicsParams::default()).unwrap();
    let mut t_closed = None;
    for _ in 0..160 {
        b.command(Command {
            goals_rad: &[0.0; 29],
            mode: &all_grounded(),
        })
        .unwrap();
        b.advance(0.01).unwrap();
        let t = b.sim_truth().unwrap();
        if t_closed.is_none() && t.door_angle_rad.unwrap() < 1e-3 {
            t_closed = Some(t.time_s);
        }
    }
    let t_closed = t_closed.expect("the door closed");
    eprintln!("closed in {t_closed:.3} s; RK4 of the hinge law: {expected:.3} s");
    assert!(
        (t_closed - expected).abs() < 0.03,
        "{t_closed} vs {expected}"
    );
    // On the closed stop, pressed by the preload: within the stop's softness, not bouncing.
    let angle = b.sim_truth().unwrap().door_angle_rad.unwrap();
    assert!(angle.abs() < 2e-3, "{angle}");
}

#[test]
fn robot_files_with_empty_zero_negative_or_non_finite_masses_or_friction_are_refused() {
    let text = std::fs::read_to_string(manifest("missions/robots/paper_snake15.yaml")).unwrap();
    // The paper robot's own `physics:` section is its last: cut it to write another.
    let text = format!("{}\n", text.split("\nphysics:").next().unwrap());
    let ok = format!("{text}physics:\n  link_mass_kg: 0.25\n  wheel_friction: 0.8\n");
    let r = Robot::from_yaml_str(&ok, Path::new("r.yaml")).unwrap();
    assert_eq!(r.physics.link_mass_kg, 0.25);
    assert_eq!(r.physics.wheel_friction, 0.8);
    assert_eq!(r.physics.body_friction, 0.3, "the default");
    for (field, value) in [
        ("link_mass_kg", "0"),
        ("link_mass_kg", ".nan"),
        ("wheel_mass_kg", "-0.01"),
        ("wheel_friction", "0"),
        ("wheel_friction", ".inf"),
        ("body_friction", "0"),
        ("hook_pull_off_n", "0"),
        ("servo_stall_torque_n_m", "-1"),
        ("servo_stiffness_n_m_per_rad", ".nan"),
        ("wheel_width_m", "0.2"),
    ] {
        let bad = format!("{text}physics:\n  {field}: {value}\n");
        let err = Robot::from_yaml_str(&bad, Path::new("r.yaml"))
            .unwrap_err()
            .to_string();
        assert!(
            err.contains(&format!("physics.{field}")),
            "{field}={value}: {err}"
        );
        assert!(err.starts_with("r.yaml: "), "{err}");
    }
    // A key written without a value is refused at its position, not given its default.
    let lines = text.lines().count();
    for (field, value) in [("link_mass_kg", ""), ("wheel_friction", " ~")] {
        let bad = format!("{text}physics:\n  {field}:{value}\n");
        let err = Robot::from_yaml_str(&bad, Path::new("r.yaml"))
            .unwrap_err()
            .to_string();
        let at = format!("r.yaml:{}:", lines + 2);
        assert!(err.starts_with(&at), "{field}:{value}: {err}");
        assert!(err.contains(&format!("physics.{field}")), "{err}");
        assert!(err.contains("no value"), "{err}");
    }
    let unknown = format!("{text}physics:\n  link_mass: 0.2\n");
    let err = Robot::from_yaml_str(&unknown, Path::new("r.yaml"))
        .unwrap_err()
        .to_string();
    assert!(err.contains("link_mass"), "{err}");
}

#[test]
fn the_same_mission_twice_writes_bit_identical_telemetry() {
    use serpens::mission::launch::{run_in_physics, RunOptions};
    let run = |tag: &str| {
        let out = std::env::temp_dir().join(format!(
            "serpens-physics-determinism-{tag}-{}",
            std::process::id()
        ));
        let opts = RunOptions {
            out_dir: Some(out.clone()),
            time_limit_s: Some(0.6),
            ..Default::default()
        };
        run_in_physics(
            &manifest("missions/tail_transport.yaml"),
            &opts,
            PhysicsParams::default(),
            &mut |_| {},
        )
        .unwrap();
        let text = std::fs::read_to_string(out.join("telemetry.jsonl")).unwrap();
        let report = std::fs::read_to_string(out.join("report.html")).unwrap();
        let mcap = serpens::telemetry::mcap::export_mcap(
            &out.join("telemetry.jsonl"),
            &out.join("run.mcap"),
        )
        .unwrap();
        let ticks = text
            .lines()
            .filter(|l| l.contains("\"type\":\"tick\""))
            .count();
        assert_eq!(mcap.messages.get("/forces"), Some(&(ticks as u64)));
        std::fs::remove_dir_all(&out).ok();
        (text, report)
    };
    let ((a, report), (b, _)) = (run("a"), run("b"));
    // The report plots the forces (docs/physics.md), under its own heading.
    assert!(report.contains("<h2>Forces (physics backend)</h2>"));
    assert!(report.contains("Largest servo torque (truth)"));
    assert!(a.contains("\"forces\":{"), "the telemetry has the forces");
    let header = a.lines().next().unwrap_or_default();
    assert!(header.contains("\"forces\":true"), "{header}");
    assert!(a.lines().count() > 5);
    assert_eq!(a, b);
}

/// The door world opened to `opening_rad` with its knob moved onto the hook tip of the door
/// mission's start posture, and that posture.
fn knob_on_the_hook(r: &Robot, opening_rad: f64) -> (World, serpens::backend::sim::Posture) {
    let mut w = World::load(&manifest("missions/worlds/paper_door.yaml")).unwrap();
    let mut joints = vec![0.0; 29];
    joints[1] = -0.3;
    joints[3] = -0.3;
    joints[5] = 0.75;
    for k in [15usize, 17, 19] {
        joints[k - 1] = 60f64.to_radians();
    }
    // door_pass.yaml's start, from the door frame (hinge at the origin, along +y) to the world.
    let posture = serpens::backend::sim::Posture {
        base_x_m: 0.66,
        base_y_m: 0.42,
        base_yaw_rad: std::f64::consts::PI,
        joints_rad: Some(joints),
    };
    let b = PhysicsBackend::new(
        r,
        Some(w.clone()),
        Some(posture.clone()),
        PhysicsParams::default(),
    )
    .unwrap();
    let hook = b.sim_truth().unwrap().hook_tip_m;
    let d = w.door.as_mut().unwrap();
    // Along is +y, the outside normal +x at the closed leaf; opened by θ the leaf points along
    // (sin θ, cos θ) and its outside normal along (cos θ, −sin θ).
    let (s, c) = opening_rad.sin_cos();
    d.initial_opening_rad = opening_rad;
    d.knob_distance_m = hook[0] * s + hook[1] * c;
    d.knob_standoff_m = hook[0] * c - hook[1] * s - 0.5 * d.thickness_m;
    d.knob_height_m = hook[2];
    (w, posture)
}

fn hold_steps(b: &mut PhysicsBackend, goals: &[f64], mode: &Mode, steps: usize) -> Vec<SimTruth> {
    (0..steps)
        .map(|_| {
            b.command(Command {
                goals_rad: goals,
                mode,
            })
            .unwrap();
            b.advance(0.005).unwrap();
            b.sim_truth().unwrap()
        })
        .collect()
}

/// The door held open by the latched hook: the leaf's statics say the rope's torque about the
/// hinge is the spring's, `F_c ρ_k + k θ`, up to the damper `c θ̇` and the inertia `I θ̈`
/// (bounded by the largest rate and acceleration of the window); and the head, which sags
/// 3 cm and more within 0.3 s without the rope, stays on the knob's height.
#[test]
fn the_latched_hook_holds_the_head_and_pulls_with_the_leafs_spring_torque_over_its_lever() {
    let r = robot();
    let opening = 0.1;
    let (w, posture) = knob_on_the_hook(&r, opening);
    let door = w.door.clone().unwrap();
    let geometry = serpens::backend::sim::door::Door::new(door.clone());
    let mut b =
        PhysicsBackend::new(&r, Some(w), Some(posture.clone()), PhysicsParams::default()).unwrap();
    let goals = posture.joints_rad.clone().unwrap();
    let mode: Mode = "LLGGGGGGGGGGGGG".parse().unwrap();
    let h = 0.005;
    let run = hold_steps(&mut b, &goals, &mode, 200);
    assert!(run.iter().all(|t| t.hook_engaged), "the latch holds");
    let window = &run[100..];
    let angles: Vec<f64> = run[99..]
        .iter()
        .map(|t| t.door_angle_rad.unwrap())
        .collect();
    let rates: Vec<f64> = angles.windows(2).map(|a| (a[1] - a[0]) / h).collect();
    let accels: Vec<f64> = rates.windows(2).map(|v| (v[1] - v[0]) / h).collect();
    let max_rate = rates.iter().fold(0.0f64, |m, v| m.max(v.abs()));
    let max_accel = accels.iter().fold(0.0f64, |m, v| m.max(v.abs()));
    let bound = door.damping_n_m_s_per_rad * max_rate + door.inertia_kg_m2 * max_accel + 1e-3;
    let mut worst: f64 = 0.0;
    let mut mean_difference = 0.0;
    for t in window {
        let theta = t.door_angle_rad.unwrap();
        let f = t.forces.as_ref().unwrap();
        assert!(f.hook_pull_n > 0.0, "the rope pulls at {}", t.time_s);
        let tip = DVec3::from(t.hook_tip_m);
        let knob = geometry.knob(theta);
        let knob = DVec3::new(knob.x, knob.y, door.knob_height_m);
        let u = (tip - knob).normalize();
        let lever = knob - door.frame.hinge;
        let rope_torque = lever.cross(u).z.abs() * f.hook_pull_n;
        let spring =
            door.closing_force_n * door.knob_distance_m + door.stiffness_n_m_per_rad * theta;
        worst = worst.max((rope_torque - spring).abs());
        mean_difference += (rope_torque - spring) / window.len() as f64;
        // Held on the knob's height: within the capture distance, far less than the sag.
        assert!((tip.z - door.knob_height_m).abs() < 0.01, "{:?}", tip);
    }
    let last = window.last().unwrap();
    eprintln!(
        "pull {:.3} N at θ = {:.4} rad; worst torque difference {worst:.4} N·m, bound {bound:.4} \
         (max rate {max_rate:.4} rad/s, accel {max_accel:.3} rad/s²)",
        last.forces.as_ref().unwrap().hook_pull_n,
        last.door_angle_rad.unwrap()
    );
    assert!(worst <= bound, "{worst} > {bound}");
    // Averaged over the window the leaf's law integrates exactly: the mean of the rope's torque
    // less the spring's is (I Δθ̇ + c Δθ) / T, the rates taken over the window's first and last
    // steps; 2 mN·m (0.2 % of the spring's torque) for the pull being computed from the pose at
    // the start of each step and the torque here from the pose at its end.
    let span_s = h * window.len() as f64;
    let mean_bound = (door.inertia_kg_m2 * (rates[rates.len() - 1] - rates[0])
        + door.damping_n_m_s_per_rad * (angles[angles.len() - 1] - angles[0]))
        / span_s;
    eprintln!("mean torque difference {mean_difference:.5} N·m, law {mean_bound:.5} N·m");
    assert!(
        (mean_difference - mean_bound).abs() < 2e-3,
        "{mean_difference} against {mean_bound}"
    );
}

#[test]
fn the_hook_lets_go_when_the_head_lowers_off_the_knob() {
    use serpens::backend::sim::{KnobLoss, PlantEventKind};
    let r = robot();
    let (w, posture) = knob_on_the_hook(&r, 0.0);
    let mut b =
        PhysicsBackend::new(&r, Some(w), Some(posture.clone()), PhysicsParams::default()).unwrap();
    let mut goals = posture.joints_rad.clone().unwrap();
    let mode: Mode = "LLGGGGGGGGGGGGG".parse().unwrap();
    let held = hold_steps(&mut b, &goals, &mode, 20);
    // Captured in the first step: the tip starts on the knob; held while the head is up.
    let events = &held.last().unwrap().events;
    assert!(
        matches!(events[0].kind, PlantEventKind::HookEngaged),
        "{events:?}"
    );
    assert!(events[0].time_s <= 0.005 + 1e-12);
    assert!(held.iter().all(|t| t.hook_engaged));
    // The head lowers (joint 6 down): the latch breaks, off the arc or pulled off.
    goals[5] = 0.0;
    let run = hold_steps(&mut b, &goals, &mode, 100);
    let events = &run.last().unwrap().events;
    eprintln!("{events:?}");
    assert!(!run.last().unwrap().hook_engaged);
    assert!(events.iter().any(|e| matches!(
        e.kind,
        PlantEventKind::KnobLost {
            reason: KnobLoss::OffArc | KnobLoss::PulledOff
        }
    )));
}

/// What the latched hook's second (`the_latched_hook_holds_the_head…`) ends with at a step
/// of `step_s`: the door angle (rad), the hook tip (m) and the hook's pull (N).
fn held_door_at_step(step_s: f64) -> (f64, [f64; 3], f64) {
    let r = robot();
    let (w, posture) = knob_on_the_hook(&r, 0.1);
    let params = PhysicsParams {
        step_s,
        ..PhysicsParams::default()
    };
    let mut b = PhysicsBackend::new(&r, Some(w), Some(posture.clone()), params).unwrap();
    let goals = posture.joints_rad.clone().unwrap();
    let mode: Mode = "LLGGGGGGGGGGGGG".parse().unwrap();
    hold(&mut b, &goals, &mode, 1.0);
    let t = b.sim_truth().unwrap();
    assert!(t.hook_engaged, "the latch holds at a step of {step_s} s");
    (
        t.door_angle_rad.unwrap(),
        t.hook_tip_m,
        t.forces.unwrap().hook_pull_n,
    )
}

/// Halving the step changes the result by less than the truth and the mission tell apart:
/// the door angle by less than `closed_angle_rad` (5 mrad, the resolution at which the truth
/// calls the door closed), the hook tip by less than a tenth of the capture distance (3 mm),
/// the pull by less than 5 %.
#[test]
fn halving_the_step_changes_the_held_door_the_hook_tip_and_the_pull_by_little() {
    let step = PhysicsParams::default().step_s;
    let (a_angle, a_tip, a_pull) = held_door_at_step(step);
    let (b_angle, b_tip, b_pull) = held_door_at_step(0.5 * step);
    let tip_m = (0..3)
        .map(|i| (a_tip[i] - b_tip[i]).powi(2))
        .sum::<f64>()
        .sqrt();
    eprintln!(
        "step {step} s → {}: door {a_angle:.5} → {b_angle:.5} rad, hook tip moved {:.2} mm, \
         pull {a_pull:.3} → {b_pull:.3} N",
        0.5 * step,
        1e3 * tip_m
    );
    let closed = PhysicsParams::default().closed_angle_rad;
    assert!((a_angle - b_angle).abs() < closed, "{a_angle} vs {b_angle}");
    assert!(tip_m < 3e-3, "{tip_m}");
    assert!(
        (a_pull - b_pull).abs() < 0.05 * b_pull,
        "{a_pull} vs {b_pull}"
    );
}
