//! The physics backend against the kinematic simulator where both should agree: the cases of
//! `tracking.rs` (the controller tracking a head move on a fixed mode) and `locomotion.rs` (a
//! serpenoid wave driving the robot along its curve), run through the same loop on both
//! backends. The differences are measured and checked against what the physics adds
//! (`docs/physics.md`, "Agreement with the kinematic simulator"):
//!
//! - **Sag** (tracking): the raised head part hangs on PD servos, so each pitch joint of the
//!   head part gives way by its gravity torque over the servo gain, `δ = τ/k`; through the
//!   head part's levers that lowers the head tip. The statics of the head part (computed here,
//!   independently of both simulators) give the least drop; the part's moment also tips the
//!   base forward about the first grounded pair, which lowers the tip further. All of the
//!   measured drop must be accounted for by what the robot's encoders read (each head-part
//!   pitch reading below the kinematic one, through its lever) and the base's tilt (from the
//!   next pair's axle height in the truth), within a reading tick through the levers.
//! - **Slip** (locomotion): the serpenoid's propulsion rests on the no-side-slip constraint
//!   of Eq. (1); on the physics backend the wheels may slide sideways, and whatever the body
//!   loses in progress along the curve it has lost by sliding. The lost progress is bounded by
//!   the side slip the truth measures, integrated over the run.
//! - **Lag** (both): a PD servo follows a moving goal `g(t)` with a steady lag of about
//!   `c ġ / k`, which delays the wave by `c/k` (8 ms at the defaults): negligible next to slip.

use std::path::Path;

use serpens::backend::physics::{PhysicsBackend, PhysicsParams};
use serpens::backend::sim::{Posture, SimBackend, SimParams, World};
use serpens::backend::{Backend, Command, SimTruth};
use serpens::kinematics::Mode;
use serpens::robot::Robot;

use super::locomotion::{curve_axis, serpenoid_curve, wheel_centroid};
use super::physics;
use super::tracking::{self, BASE_WAVE_SCALE, MOVE_M};

fn root() -> &'static Path {
    Path::new(env!("CARGO_MANIFEST_DIR"))
}

fn robot() -> Robot {
    Robot::load(&root().join("missions/robots/paper_snake15.yaml")).unwrap()
}

/// The servos' position gain on the physics backend: the robot file's, else the parameter's.
fn servo_stiffness_n_m_per_rad(r: &Robot, params: &PhysicsParams) -> f64 {
    r.physics
        .servo_stiffness_n_m_per_rad
        .unwrap_or(params.servo_stiffness_n_m_per_rad)
}

// ---- Tracking: the case of `tracking.rs` ----

/// The open floor's start with `tracking.rs`'s gentle base wave.
fn tracking_start(robot: &Robot) -> (World, Posture) {
    let world = World::load(&root().join("missions/worlds/open_floor.yaml")).unwrap();
    let mut start = world.start.clone().unwrap();
    let mut joints = start.joints_rad.clone().unwrap();
    for q in joints.iter_mut().skip(2 * robot.n_h + 2) {
        *q *= BASE_WAVE_SCALE;
    }
    start.joints_rad = Some(joints);
    (world, start)
}

/// What one cycle of the tracking loop leaves in the truth and the readings.
struct Cycle {
    /// The true head pose.
    head: [f64; 6],
    /// Wheel pairs 3 and 4's axle heights above the floor (m).
    pair3_m: f64,
    pair4_m: f64,
    /// The readings of the head part's pitch joints 2, 4, 6 (rad).
    pitch_rad: [f64; 3],
}

/// The tracking loop of `tracking.rs` on `b`; what every cycle ends with.
fn track(b: &mut dyn Backend, robot: &Robot, start: &Posture) -> Vec<Cycle> {
    let mut out = Vec::new();
    tracking::track(b, robot, start, &mut |b, _, _, _| {
        let truth = b.sim_truth().unwrap();
        let after = b.read_joints().unwrap().positions_rad;
        out.push(Cycle {
            head: truth.head_pose,
            pair3_m: truth.wheel_heights_m[2],
            pair4_m: truth.wheel_heights_m[3],
            pitch_rad: [after[1], after[3], after[5]],
        });
    });
    out
}

/// The head tip for the head part's statics ([`physics::head_statics`]: the pitch joints 2, 4, 6
/// PD servos of gain `k` about `goals`): its height above joint 6 with the servos rigid and with
/// them giving way, its horizontal reach from joint 6 (m) and the horizontal distance from each
/// of joints 2, 4, 6 to the tip (m), sagging: `(rigid, sagging, reach, levers)`.
fn head_tip_height_m(r: &Robot, k: f64, goals: [f64; 3]) -> (f64, f64, f64, [f64; 3]) {
    let l = r.link_length_m;
    // Elevations of links 5–6, 3–4, 1–2 for pitch angles ψ2, ψ4, ψ6; a positive pitch
    // raises the part ahead (the start posture lowers the head by joints 2 and 4).
    let elevations = |psi: [f64; 3]| [psi[2] + psi[1] + psi[0], psi[2] + psi[1], psi[2]];
    let height = |psi: [f64; 3]| {
        let e = elevations(psi);
        2.0 * l * (e[0].sin() + e[1].sin() + e[2].sin())
    };
    let reach = |psi: [f64; 3]| {
        let e = elevations(psi);
        2.0 * l * (e[0].cos() + e[1].cos() + e[2].cos())
    };
    let (psi, _) = physics::head_statics(r, k, goals);
    let e = elevations(psi);
    let to_tip_from_2 = 2.0 * l * e[0].cos();
    let to_tip_from_4 = to_tip_from_2 + 2.0 * l * e[1].cos();
    let levers = [to_tip_from_2, to_tip_from_4, reach(psi)];
    (height(goals), height(psi), reach(psi), levers)
}

#[test]
fn tracking_on_physics_differs_from_the_kinematic_simulator_by_the_head_parts_sag() {
    tracking_agreement(&robot(), PhysicsParams::default(), 1.0);
}

/// On impulse axles the head part's swing after the start decays more slowly than on the
/// multibody: 1 s in, its trough comes 0.6 mm above the statics' sag (on the multibody it stays
/// 2.7 mm below), so the comparison with the statics starts at 2 s.
#[test]
fn tracking_on_impulse_axles_differs_from_the_kinematic_simulator_by_the_head_parts_sag() {
    let (r, params) = physics::on_impulse_axles(robot());
    tracking_agreement(&r, params, 2.0);
}

/// The tracking case on both backends, compared from `settle_s` on.
fn tracking_agreement(r: &Robot, params: PhysicsParams, settle_s: f64) {
    let (world, start) = tracking_start(r);
    let mut sim = SimBackend::new(
        r,
        Some(world.clone()),
        Some(start.clone()),
        SimParams::default(),
    )
    .unwrap();
    let mut phys = PhysicsBackend::new(r, Some(world), Some(start.clone()), params).unwrap();
    let kin = track(&mut sim, r, &start);
    let phy = track(&mut phys, r, &start);
    let joints0 = start.joints_rad.clone().unwrap();
    let (rigid, sagging, reach, levers) = head_tip_height_m(
        r,
        servo_stiffness_n_m_per_rad(r, &params),
        [joints0[1], joints0[3], joints0[5]],
    );
    let sag_m = rigid - sagging;
    // Pair 3 (at joint 6) carries the raised head part; the part's moment tips the base
    // forward about it, lifting pair 4 (2l behind) by `Δz₄` relative to it, which lowers the
    // head tip by `(Δz₄ − Δz₃) · reach / 2l` more, and pair 3's axle itself may sit lower by
    // `−Δz₃` (its wheels pressed into the contact under the head's weight). The truth
    // measures both axle heights.
    let l = r.link_length_m;
    let settle = (settle_s / 0.1).round() as usize;
    let mut worst_short: f64 = f64::INFINITY;
    let mut read_residual = (f64::INFINITY, f64::NEG_INFINITY);
    let (mut drop, mut tilt, mut pair3_low) = (read_residual, read_residual, read_residual);
    let mut worst_plane: f64 = 0.0;
    let mut worst_yaw: f64 = 0.0;
    for (k, p) in kin.iter().zip(&phy).skip(settle) {
        let (hk, hp) = (k.head, p.head);
        let dz = hk[2] - hp[2];
        let (dz3, dz4) = (p.pair3_m - k.pair3_m, p.pair4_m - k.pair4_m);
        let tilt_m = (dz4 - dz3) * reach / (2.0 * l) - dz3;
        // The drop as the head part's encoders read it: each pitch joint's reading below the
        // kinematic one, through its lever to the tip.
        let read_m: f64 = (0..3)
            .map(|j| (k.pitch_rad[j] - p.pitch_rad[j]) * levers[j])
            .sum();
        let residual = dz - read_m - tilt_m;
        read_residual = (read_residual.0.min(residual), read_residual.1.max(residual));
        drop = (drop.0.min(dz), drop.1.max(dz));
        tilt = (tilt.0.min(tilt_m), tilt.1.max(tilt_m));
        pair3_low = (pair3_low.0.min(-dz3), pair3_low.1.max(-dz3));
        worst_short = worst_short.min(dz - sag_m);
        worst_plane = worst_plane.max((hk[0] - hp[0]).hypot(hk[1] - hp[1]));
        worst_yaw = worst_yaw.max(serpens::math::wrap_angle(hk[5] - hp[5]).abs());
    }
    let tick_rad = std::f64::consts::TAU / 4096.0;
    let read_bound_m = tick_rad * levers.iter().sum::<f64>() + 0.5e-3;
    // How far short of the statics the drop comes from 1 s on, whatever `settle_s` (the
    // head's swing after the start has not always died out by then).
    let short_from_1_s = kin
        .iter()
        .zip(&phy)
        .skip(10)
        .map(|(k, p)| k.head[2] - p.head[2] - sag_m)
        .fold(f64::INFINITY, f64::min);
    let moved = |run: &[Cycle]| {
        let (a, b) = (run[0].head, run[run.len() - 1].head);
        (a[0] - b[0]).hypot(a[1] - b[1])
    };
    eprintln!(
        "tracking (after {settle_s} s): head-part statics sag {:.1} mm; drop {:.1} to {:.1} mm, \
         exceeding the statics by at least {:.1} mm (from 1 s: {:.1} mm); the base's tilt about \
         pair 3 {:.1} to {:.1} mm, pair 3's axle lower by {:.2} to {:.2} mm; drop less the read \
         sag and the tilt {:.2} to {:.2} mm (bound {:.2}); in the plane {:.1} mm, yaw {:.1} mrad \
         apart; moved {:.1} (kinematic) / {:.1} mm",
        1e3 * sag_m,
        1e3 * drop.0,
        1e3 * drop.1,
        1e3 * worst_short,
        1e3 * short_from_1_s,
        1e3 * tilt.0,
        1e3 * tilt.1,
        1e3 * pair3_low.0,
        1e3 * pair3_low.1,
        1e3 * read_residual.0,
        1e3 * read_residual.1,
        1e3 * read_bound_m,
        1e3 * worst_plane,
        1e3 * worst_yaw,
        1e3 * moved(&kin),
        1e3 * moved(&phy),
    );
    // Sag: once settled the head hangs lower on physics by at least the head part's own
    // statics (the base's tilt only adds to it), less the contacts' allowed penetration
    // (0.5 mm, `length_unit` 0.1) ...
    assert!(sag_m > 0.005, "the statics predict a sag: {sag_m}");
    assert!(
        worst_short > -0.5e-3,
        "drop short of the statics by {worst_short} m"
    );
    // ... and all of the drop is where the encoders and the wheels put it: the head part's
    // pitch readings below the kinematic ones through their levers, plus the base's tilt,
    // within one reading tick (2π/4096, both backends' readings rounded by half a tick)
    // through the levers and the contacts' allowed penetration (0.5 mm, `length_unit` 0.1).
    assert!(
        read_residual.0 > -read_bound_m && read_residual.1 < read_bound_m,
        "drop less the read sag and the tilt: {read_residual:?} m, bound {read_bound_m} m"
    );
    // In the plane the head still makes the move.
    assert!(moved(&phy) > 0.5 * MOVE_M, "the head moved on physics");
}

// ---- Locomotion: the serpenoid case of `locomotion.rs` ----

/// The serpenoid loop of `locomotion.rs` on `b` (`s_h` from 0 at `speed_m_s`); the truth after
/// every cycle.
fn serpenoid(b: &mut dyn Backend, r: &Robot, speed_m_s: f64, seconds: f64) -> Vec<SimTruth> {
    let mode = Mode::all_grounded(r.n);
    let curve = serpenoid_curve();
    let mut goals = vec![0.0; r.joint_count()];
    b.enable().unwrap();
    (1..=(seconds / 0.1).round() as usize)
        .map(|k| {
            curve.joint_angles(
                speed_m_s * 0.1 * k as f64,
                r.link_length_m,
                goals.len(),
                &mut goals,
            );
            b.read_joints().unwrap();
            b.command(Command {
                goals_rad: &goals,
                mode: &mode,
            })
            .unwrap();
            b.advance(0.1).unwrap();
            b.sim_truth().unwrap()
        })
        .collect()
}

#[test]
fn serpenoid_progress_on_physics_falls_short_of_the_kinematic_by_what_the_wheels_slip() {
    serpenoid_agreement(&robot(), PhysicsParams::default());
}

/// The same on impulse axles with four Gauss–Seidel iterations, on 40 g hubs and 170 g links
/// (the same 6.3 kg; `docs/physics.md`, *Speed*).
#[test]
fn serpenoid_progress_on_impulse_axles_falls_short_by_what_the_wheels_slip() {
    let (r, params) = physics::on_impulse_axles(robot());
    serpenoid_agreement(&r, params);
}

fn serpenoid_agreement(r: &Robot, params: PhysicsParams) {
    let mut start = vec![0.0; r.joint_count()];
    serpenoid_curve().joint_angles(0.0, r.link_length_m, start.len(), &mut start);
    let posture = Posture {
        base_x_m: 0.0,
        base_y_m: 0.0,
        base_yaw_rad: 0.0,
        joints_rad: Some(start),
    };
    let mut sim = SimBackend::new(r, None, Some(posture.clone()), SimParams::default()).unwrap();
    let mut phys = PhysicsBackend::new(r, None, Some(posture), params).unwrap();
    let t0 = sim.sim_truth().unwrap();
    let axis = curve_axis(&t0);
    let c0 = wheel_centroid(&t0);
    let along = |t: &SimTruth| {
        let c = wheel_centroid(t);
        (c[0] - c0[0]) * axis[0] + (c[1] - c0[1]) * axis[1]
    };
    let (speed, seconds) = (0.1, 3.0);
    let kin = serpenoid(&mut sim, r, speed, seconds);
    let phy = serpenoid(&mut phys, r, speed, seconds);
    let (kin_along, phy_along) = (along(kin.last().unwrap()), along(phy.last().unwrap()));
    // Side slip integrated over the run: every cycle's fastest sliding pair for the cycle.
    let slid_m: f64 = phy.iter().map(|t| t.max_slip_m_s * 0.1).sum();
    // The wave's delay by the servos' lag c/k, as progress.
    let lag_m =
        speed * params.servo_damping_n_m_s_per_rad / servo_stiffness_n_m_per_rad(r, &params);
    let grounded = phy.iter().all(|t| t.grounded.iter().all(|g| *g));
    eprintln!(
        "serpenoid: progress kinematic {:.1} mm, physics {:.1} mm (short by {:.1} mm); side \
         slip integrated {:.1} mm, largest {:.1} mm/s; lag term {:.2} mm; all grounded {grounded}",
        1e3 * kin_along,
        1e3 * phy_along,
        1e3 * (kin_along - phy_along),
        1e3 * slid_m,
        1e3 * phy.iter().fold(0.0f64, |m, t| m.max(t.max_slip_m_s)),
        1e3 * lag_m,
    );
    // Both propel head first by a good part of the wave's travel.
    assert!(kin_along > 0.5 * speed * seconds, "{kin_along}");
    assert!(phy_along > 0.5 * speed * seconds, "{phy_along}");
    // What the physics loses is bounded by what its wheels slid (every lost millimetre of
    // progress is a wheel sliding along its axle) and the lag's delay.
    let short = kin_along - phy_along;
    assert!(
        short.abs() <= slid_m + lag_m,
        "short by {short} m; slid {slid_m} m, lag {lag_m} m"
    );
    assert!(grounded, "every wheel stays on the floor");
}
