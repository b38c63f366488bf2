//! The door leaf is a solid: on the simulator and on the shipped door run, checked with geometry
//! of this file (the leaf from the world file's door parameters, the links from the telemetry's
//! true body points), not the simulator's own.

use crate::common;

use serpens::backend::sim::{Obstacle, Posture, SimBackend, SimParams, World};
use serpens::backend::{Backend, Command};
use serpens::kinematics::Mode;
use serpens::mission::launch::{run_in_sim, RunOptions, SimRun};
use serpens::robot::Robot;
use serpens::telemetry::Telemetry;

fn robot(name: &str) -> Robot {
    Robot::load(&common::root().join("missions/robots").join(name)).expect("robot")
}

fn hold(sim: &mut SimBackend, n: usize, seconds: f64) {
    let goals = sim.sim_truth().expect("truth").joints_rad;
    let mode = Mode::all_grounded(n);
    for _ in 0..(seconds / 0.1).round() as usize {
        sim.command(Command {
            goals_rad: &goals,
            mode: &mode,
        })
        .expect("command");
        sim.advance(0.1).expect("advance");
    }
}

#[test]
fn a_straight_robot_at_rest_whose_links_are_twice_its_radius_does_not_collide_with_itself() {
    // snake10_h3's links of 0.09 m with a body radius of 0.045 m: links k and k+2 touch end to
    // end. A robot file with that radius is refused (a straight body would touch itself), so the
    // plant's contact tolerance is tested at it by setting the radius directly.
    let mut r = robot("snake10_h3.yaml");
    r.body_radius_m = 0.5 * r.link_length_m;
    assert_eq!(r.link_length_m, 2.0 * r.body_radius_m);
    let mut sim = SimBackend::new(&r, None, None, SimParams::default()).expect("sim");
    hold(&mut sim, r.n, 2.0);
    let t = sim.sim_truth().expect("truth");
    assert_eq!(t.collisions, 0, "{:?}", t.collision_log);
}

#[test]
fn a_leaf_set_into_a_body_at_rest_is_a_collision_not_a_jump() {
    // A straight body outside, parallel to the wall 0.2 m from it, across the doorway; the
    // leaf opened to 60° crosses it 0.23 m from the hinge. No motion of the body can clear the
    // leaf: it stays at 60° and the overlap is recorded as a collision with the leaf.
    let r = robot("paper_snake15.yaml");
    let world =
        World::load(&common::root().join("missions/worlds/paper_door.yaml")).expect("world");
    let posture = Posture {
        base_x_m: 0.2,
        base_y_m: 0.0,
        base_yaw_rad: std::f64::consts::FRAC_PI_2,
        joints_rad: None,
    };
    let mut sim =
        SimBackend::new(&r, Some(world), Some(posture), SimParams::default()).expect("sim");
    assert_eq!(sim.sim_truth().expect("truth").collisions, 0);
    sim.set_door_angle(60f64.to_radians());
    hold(&mut sim, r.n, 1.0);
    let t = sim.sim_truth().expect("truth");
    assert_eq!(t.door_angle_rad, Some(60f64.to_radians()));
    assert!(!t.collision_log.is_empty());
    assert!(t
        .collision_log
        .iter()
        .all(|c| c.with == Obstacle::Wall("door leaf".into())));
}

/// The door of the world file, in top view: hinge, closed direction, inside normal (unit).
struct Leaf {
    hinge: [f64; 2],
    along: [f64; 2],
    inside: [f64; 2],
    width_m: f64,
    half_thickness_m: f64,
    /// The free door's largest speed (rad/s): the spring from rest, `(F_c ρ_k + k θ_max)/c`,
    /// or the hook's limit.
    free_speed_rad_s: f64,
}

fn leaf_from_world_file() -> Leaf {
    let text = std::fs::read_to_string(common::root().join("missions/worlds/paper_door.yaml"))
        .expect("world file");
    let w: serde_yaml::Value = serde_yaml::from_str(&text).expect("yaml");
    let d = &w["door"];
    let f = |v: &serde_yaml::Value| v.as_f64().expect("number");
    let unit = |v: &serde_yaml::Value| {
        let (x, y) = (f(&v[0]), f(&v[1]));
        let n = x.hypot(y);
        [x / n, y / n]
    };
    let spring = &d["spring"];
    let max_opening_rad = f(&d["max_opening"]["deg"]).to_radians();
    let spring_speed = (f(&spring["closing_force_n"]) * f(&d["knob"]["distance_from_hinge_m"])
        + f(&spring["stiffness_n_m_per_rad"]) * max_opening_rad)
        / f(&spring["damping_n_m_s_per_rad"]);
    Leaf {
        hinge: [f(&d["hinge_m"][0]), f(&d["hinge_m"][1])],
        along: unit(&d["closed_direction"]),
        inside: unit(&d["inside_normal"]),
        width_m: f(&d["width_m"]),
        half_thickness_m: 0.5 * f(&d["thickness_m"]),
        free_speed_rad_s: spring_speed.max(f(&d["hook"]["max_angular_speed_rad_s"])),
    }
}

type P = [f64; 2];

fn sub(a: P, b: P) -> P {
    [a[0] - b[0], a[1] - b[1]]
}
fn dot(a: P, b: P) -> f64 {
    a[0] * b[0] + a[1] * b[1]
}
fn norm(a: P) -> f64 {
    dot(a, a).sqrt()
}
fn point_segment(p: P, a: P, b: P) -> f64 {
    let ab = sub(b, a);
    let l2 = dot(ab, ab);
    let t = if l2 > 0.0 {
        (dot(sub(p, a), ab) / l2).clamp(0.0, 1.0)
    } else {
        0.0
    };
    norm(sub(p, [a[0] + t * ab[0], a[1] + t * ab[1]]))
}

impl Leaf {
    /// Polar angle of `p` about the hinge in the opening sense, relative to the leaf at θ,
    /// in (−π, π]: positive beyond the leaf, negative between it and the frame.
    fn relative_angle(&self, theta: f64, p: P) -> f64 {
        let r = sub(p, self.hinge);
        let (u, w) = (dot(r, self.along), -dot(r, self.inside));
        let a = w.atan2(u) - theta;
        (a + std::f64::consts::PI).rem_euclid(std::f64::consts::TAU) - std::f64::consts::PI
    }

    /// Sides (−1, +1) of the leaf at θ on which the points of link `a–b` within the leaf's
    /// reach (`width + r + r_leaf` from the hinge) lie, sampled every millimetre.
    fn sides(&self, theta: f64, a: P, b: P, reach_m: f64) -> (bool, bool) {
        let n = (norm(sub(b, a)) / 1e-3).ceil().max(1.0) as usize;
        let (mut below, mut beyond) = (false, false);
        for k in 0..=n {
            let s = k as f64 / n as f64;
            let p = [a[0] + s * (b[0] - a[0]), a[1] + s * (b[1] - a[1])];
            if norm(sub(p, self.hinge)) < reach_m {
                let rel = self.relative_angle(theta, p);
                below |= rel < 0.0;
                beyond |= rel > 0.0;
            }
        }
        (below, beyond)
    }
}

#[test]
fn on_the_door_run_the_leaf_moves_within_its_bound_and_never_passes_a_link() {
    let out = common::out_dir("sim-door", "run");
    let opts = SimRun::from(RunOptions {
        out_dir: Some(out.clone()),
        ..Default::default()
    });
    let (_, summary) = run_in_sim(
        &common::root().join("missions/door_pass.yaml"),
        &opts,
        &mut |_| {},
    )
    .expect("mission runs");
    let t = Telemetry::read(&out.join("telemetry.jsonl")).expect("telemetry");
    let _ = std::fs::remove_dir_all(&out);
    assert_eq!(summary.outcome, "passed", "{}", summary.reason);
    let leaf = leaf_from_world_file();
    let r = t.header.robot.body_radius_m;
    let reach = leaf.width_m + r + leaf.half_thickness_m;
    let flat = |p: &[f64; 3]| [p[0], p[1]];
    let mut last: Option<(f64, f64, Vec<P>)> = None;
    // Side of each link while in the leaf's reach (−1 / +1), from the previous tick.
    let mut side: Vec<Option<i8>> = Vec::new();
    let mut largest_ratio: f64 = 0.0;
    for tick in &t.ticks {
        let tr = tick.truth.as_ref().expect("truth");
        let theta = tr.door_angle_rad.expect("door");
        let body: Vec<P> = tr.body.iter().map(flat).collect();
        side.resize(body.len() - 1, None);
        for k in 0..body.len() - 1 {
            let (a, b) = (body[k], body[k + 1]);
            let (below, beyond) = leaf.sides(theta, a, b, reach);
            assert!(
                !(below && beyond),
                "t = {:.1} s: link {} lies on both sides of the leaf",
                tick.t,
                k + 1
            );
            let now = match (below, beyond) {
                (true, _) => Some(-1),
                (_, true) => Some(1),
                _ => None,
            };
            if let (Some(was), Some(now)) = (side[k], now) {
                assert_eq!(
                    was,
                    now,
                    "t = {:.1} s: the leaf passed through link {}",
                    tick.t,
                    k + 1
                );
            }
            side[k] = now;
        }
        if let Some((t0, theta0, body0)) = &last {
            // The bound over this tick: the free door's speed times the time, plus the largest
            // push a link within reach can give, its surface's displacement over its least
            // distance from the contact (docs/simulator.md).
            let dt = tick.t - t0;
            let mut push: f64 = 0.0;
            for k in 0..body.len() - 1 {
                let (a0, b0, a1, b1) = (body0[k], body0[k + 1], body[k], body[k + 1]);
                let d0 = point_segment(leaf.hinge, a0, b0);
                let d1 = point_segment(leaf.hinge, a1, b1);
                if d0.min(d1) >= reach {
                    continue;
                }
                let u = |a: P, b: P| {
                    let v = sub(b, a);
                    [v[0] / norm(v), v[1] / norm(v)]
                };
                let turn = norm(sub(u(a1, b1), u(a0, b0)));
                let delta = norm(sub(a1, a0)).max(norm(sub(b1, b0))) + r * turn;
                let s = d0.max(d1) - delta - r - leaf.half_thickness_m;
                push = push.max(if s > 0.0 { delta / s } else { f64::INFINITY });
            }
            let bound = dt * leaf.free_speed_rad_s + push;
            let change = (theta - theta0).abs();
            assert!(
                change <= bound,
                "t = {:.1} s: the door turned {:.2}° in {dt:.2} s, bound {:.2}°",
                tick.t,
                change.to_degrees(),
                bound.to_degrees()
            );
            largest_ratio = largest_ratio.max(change / bound);
        }
        last = Some((tick.t, theta, body));
    }
    eprintln!("largest door step / bound: {largest_ratio:.2}");
    assert!(summary.collisions == 0, "{} collisions", summary.collisions);
}
