//! The lift mapping: from a wheel mode to joint goals that lift the mode's lifted base wheels.
//!
//! One mapping for every backend (the simulator and the Dynamixel bus share [`apply`]). A lifted
//! base wheel is raised by `lift_height_m` while its grounded neighbours stay down. Between two
//! consecutive base wheels i and i+1 (two links, `2l` apart) the body takes the slope
//! `θ_i = asin((h_{i+1} − h_i) / 2l)`, rising toward the tail; the pitch joint 2i coaxial with
//! wheel i turns by the change of slope there, `θ_i − θ_{i−1}`.
//!
//! Wheel `n_h+1` (the first base wheel) is never lifted. When wheel `n_h+2` is lifted, the first
//! base link itself tilts by `θ_{n_h+1}` about wheel `n_h+1`'s axle: the head-part joint
//! `2n_h+2` (which the controller commands) gets that tilt *added* to its goal, so that the head
//! part keeps its pose while the base link tilts under it. The model (rows 3–4 of `A_σ`, `B_σ`)
//! holds the first base link level; this tilt of a few degrees is a deliberate, documented
//! disagreement between plant and model, as on the real robot.
//!
//! Sign: frame k+1 = frame k · Rot(y, ψ_k) and the body behind a joint lies along −x, so a
//! positive pitch angle raises the part behind the joint (`Ry(ψ)·(−x)` has z component `+sin ψ`).

use crate::kinematics::mode::Mode;
use crate::robot::Robot;

/// Height (m) of base wheel `i` in a mode: `lift_height_m` if lifted, 0 if grounded; wheels up
/// to `n_h+1` count as the ground reference.
fn height(robot: &Robot, mode: &Mode, wheel: usize) -> f64 {
    if wheel <= robot.n_h + 1 || mode.is_grounded(wheel) {
        0.0
    } else {
        robot.lift_height_m
    }
}

/// Slope (rad) of the segment from base wheel `i` to wheel `i+1`, rising toward the tail.
fn slope(robot: &Robot, mode: &Mode, wheel: usize) -> f64 {
    let span = 2.0 * robot.link_length_m;
    ((height(robot, mode, wheel + 1) - height(robot, mode, wheel)) / span)
        .clamp(-1.0, 1.0)
        .asin()
}

/// Goal angles (rad) of the base pitch joints `2n_h+4, 2n_h+6, …, 2n−2` for a mode, as
/// `(joint number, angle)` pairs.
pub fn base_pitch_goals(robot: &Robot, mode: &Mode) -> Vec<(usize, f64)> {
    (robot.n_h + 2..robot.n)
        .map(|i| {
            (
                2 * i,
                LIFT_SIGN * (slope(robot, mode, i) - slope(robot, mode, i - 1)),
            )
        })
        .collect()
}

/// Tilt (rad) added to head-part joint `2n_h+2` so that a lifted wheel `n_h+2` can rise while
/// the head part keeps its pose (0 when wheel `n_h+2` is grounded).
pub fn first_link_tilt(robot: &Robot, mode: &Mode) -> f64 {
    LIFT_SIGN * slope(robot, mode, robot.n_h + 1)
}

/// Applies the mode to a full goal vector (joint k at index k−1): base pitch goals replaced,
/// the first-link tilt added to joint `2n_h+2`.
pub fn apply(robot: &Robot, mode: &Mode, goals_rad: &mut [f64]) {
    for (joint, angle) in base_pitch_goals(robot, mode) {
        if let Some(g) = goals_rad.get_mut(joint - 1) {
            *g = angle;
        }
    }
    if let Some(g) = goals_rad.get_mut(2 * robot.n_h + 1) {
        *g += first_link_tilt(robot, mode);
    }
}

/// Sign of a pitch angle that raises the part of the body behind the joint (see module docs).
pub const LIFT_SIGN: f64 = 1.0;

#[cfg(test)]
mod tests {
    use super::*;
    use crate::kinematics::{Chain, Geometry};
    use crate::math::{euler_zyx, DMat3, DVec3};

    /// Places the chain so that the last head-part link (frame 2n_h+2) is level and wheel n_h+1
    /// is on the ground, as the head part stays while the base lifts its wheels.
    fn place_by_last_head_link(g: &Geometry, psi: &[f64]) -> Chain {
        let at_origin = Chain::new(g, &[0.0; 6], psi);
        let f = 2 * g.n_h + 2;
        let r_head = at_origin.rotation(f).transpose();
        let c = at_origin.wheel_center(g.n_h + 1);
        let o = DVec3::new(0.0, 0.0, g.wheel_radius_m) - r_head * c;
        let (roll, pitch, yaw) = euler_zyx(&r_head);
        Chain::new(g, &[o.x, o.y, o.z, roll, pitch, yaw], psi)
    }

    #[test]
    fn every_table_3_mode_lifts_exactly_its_lifted_wheels() {
        let robot = crate::robot::tests::paper_robot();
        let g = Geometry::of(&robot);
        for (_, _, modes) in &robot.mode_sets {
            for mode in modes {
                let mut psi = vec![0.0; robot.joint_count()];
                apply(&robot, mode, &mut psi);
                let chain = place_by_last_head_link(&g, &psi);
                assert!((chain.rotation(2 * g.n_h + 2) - DMat3::IDENTITY)
                    .abs_diff_eq(DMat3::ZERO, 1e-12));
                for i in g.n_h + 1..=g.n {
                    let want = robot.wheel_radius_m
                        + if mode.is_grounded(i) {
                            0.0
                        } else {
                            robot.lift_height_m
                        };
                    let z = chain.wheel_center(i).z;
                    assert!(
                        (z - want).abs() < 1e-12,
                        "{mode}: wheel {i} at {z}, want {want}"
                    );
                }
            }
        }
    }

    #[test]
    fn tilt_only_when_the_second_base_wheel_is_lifted() {
        let robot = crate::robot::tests::paper_robot();
        let lifted: Mode = "LLGLLGGLGLGLGLL".parse().unwrap();
        let grounded: Mode = "LLGGGLGGLLGGLLG".parse().unwrap();
        // asin(lift / 2l): 5 mm over 0.197 m.
        let want = (robot.lift_height_m / (2.0 * robot.link_length_m)).asin();
        assert!((first_link_tilt(&robot, &lifted) - want).abs() < 1e-12 && want > 0.02);
        assert_eq!(first_link_tilt(&robot, &grounded), 0.0);
    }
}
