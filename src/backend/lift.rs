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
use crate::kinematics::{head_pose_for_base, Chain, Geometry};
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

/// Applies the mode to a full goal vector (joint k at index k−1) and returns the first-link tilt
/// added to joint `2n_h+2` (rad).
///
/// The pitch angles are solved through the forward kinematics of the commanded posture, so they
/// are exact for a base bent by its yaw joints too (the closed form of [`base_pitch_goals`] is
/// exact only for a straight base). With the head part held where it is when the base lies flat
/// (frame `2n_h+3` level, wheel `n_h+1` on the floor), the joints are found one after the other
/// from the head: joint `2(n_h+m)` is the last joint before wheel `n_h+m+1`, so it sets that
/// wheel's height without moving the wheels before it. Each is a one-dimensional Newton solve
/// on the wheel's axle height (`lift_height_m` above the floor if lifted, on it if grounded),
/// started from the closed form.
pub fn apply(robot: &Robot, mode: &Mode, goals_rad: &mut [f64]) -> f64 {
    let g = Geometry::of(robot);
    if goals_rad.len() != g.joint_count() || mode.len() != g.n {
        return 0.0;
    }
    let tilt_joint = 2 * robot.n_h + 2;
    if goals_rad.iter().any(|q| !q.is_finite()) {
        // A non-finite goal is the caller's to refuse; the solve through the forward kinematics
        // would spread it to every base pitch goal, so these get the closed form and the bad
        // goal stays the only bad one.
        for (joint, angle) in base_pitch_goals(robot, mode) {
            goals_rad[joint - 1] = angle;
        }
        let tilt = first_link_tilt(robot, mode);
        goals_rad[tilt_joint - 1] += tilt;
        return tilt;
    }
    let commanded_tilt_joint = goals_rad[tilt_joint - 1];
    // The reference: base pitch joints at 0, the head part placed by the level first base link.
    for (joint, _) in base_pitch_goals(robot, mode) {
        goals_rad[joint - 1] = 0.0;
    }
    let head = head_pose_for_base(&g, 0.0, 0.0, 0.0, goals_rad);
    let closed_form = base_pitch_goals(robot, mode);
    goals_rad[tilt_joint - 1] += first_link_tilt(robot, mode);
    for (joint, angle) in &closed_form {
        goals_rad[joint - 1] = *angle;
    }
    let mut frames = Frames {
        chain: Chain::new(&g, &head, goals_rad),
        valid: 2 * g.n,
    };
    for m in 1..g.n - g.n_h {
        let wheel = g.n_h + 1 + m;
        let joint = 2 * (g.n_h + m);
        let want = robot.wheel_radius_m + height(robot, mode, wheel);
        for _ in 0..MAX_NEWTON_STEPS {
            let err = frames.wheel_z(goals_rad, wheel) - want;
            if err.abs() < LIFT_TOLERANCE_M {
                break;
            }
            let q = goals_rad[joint - 1];
            goals_rad[joint - 1] = q + FD_STEP_RAD;
            frames.changed(joint);
            let slope = (frames.wheel_z(goals_rad, wheel) - want - err) / FD_STEP_RAD;
            goals_rad[joint - 1] = q;
            if slope.abs() < 1e-9 {
                frames.changed(joint);
                break; // the joint cannot change this wheel's height here; keep the guess
            }
            goals_rad[joint - 1] = q - err / slope;
            frames.changed(joint);
        }
    }
    goals_rad[tilt_joint - 1] - commanded_tilt_joint
}

/// The chain of the lift solve, brought up to date only as far as a wheel needs: each Newton
/// step turns one pitch joint, which moves only the frames behind it, and a wheel's height
/// depends only on the frames up to its own.
struct Frames {
    chain: Chain,
    /// Frames with a 0-based index below this one match the goals.
    valid: usize,
}

impl Frames {
    /// Joint `joint`'s goal has changed: the frames behind it are stale.
    fn changed(&mut self, joint: usize) {
        self.valid = self.valid.min(joint);
    }

    /// Height (m) of wheel pair `wheel`'s centre with the joints at `goals_rad`.
    fn wheel_z(&mut self, goals_rad: &[f64], wheel: usize) -> f64 {
        let n = self.chain.geometry().n;
        // The centre is on frame 2·wheel+1 (0-based 2·wheel); the tail tip hangs off the last.
        let through = if wheel < n { 2 * wheel } else { 2 * n - 1 };
        if self.valid <= through {
            self.chain.update_frames(goals_rad, self.valid, through);
            self.valid = through + 1;
        }
        self.chain.wheel_center(wheel).z
    }
}

/// Height accuracy of the solved lift (m).
pub const LIFT_TOLERANCE_M: f64 = 1e-9;
const MAX_NEWTON_STEPS: usize = 8;
const FD_STEP_RAD: f64 = 1e-6;

/// Sign of a pitch angle that raises the part of the body behind the joint (see module docs).
pub const LIFT_SIGN: f64 = 1.0;

#[cfg(test)]
mod tests {
    use super::*;
    use crate::kinematics::{Chain, Geometry};
    use crate::math::DMat3;

    /// Every Table 3 mode, on a straight base with the head down and on a U-shaped base (three
    /// 60° yaw bends) with the head raised: after `apply`, with the robot placed as it was when
    /// the base lay flat, the head part keeps its pose and every base wheel is where the mode
    /// wants it. The straight base is exact (the closed form); the bent one is Newton-solved.
    #[test]
    fn every_table_3_mode_lifts_exactly_its_lifted_wheels() {
        let robot = crate::robot::tests::paper_robot();
        let g = Geometry::of(&robot);
        let straight = vec![0.0; robot.joint_count()];
        let mut bent = straight.clone();
        bent[1] = -0.3;
        bent[3] = -0.3;
        bent[5] = 0.75;
        for k in [15, 17, 19] {
            bent[k - 1] = 60f64.to_radians();
        }
        for (posture, tol_m) in [(straight, 1e-12), (bent, 1e-8)] {
            for (_, _, modes) in &robot.mode_sets {
                for mode in modes {
                    let reference = head_pose_for_base(&g, 0.0, 0.0, 0.0, &posture);
                    let head_before = Chain::new(&g, &reference, &posture).rotation(2 * g.n_h + 2);
                    let mut psi = posture.clone();
                    apply(&robot, mode, &mut psi);
                    let chain = Chain::new(&g, &reference, &psi);
                    assert!((chain.rotation(2 * g.n_h + 2) - head_before)
                        .abs_diff_eq(DMat3::ZERO, 1e-12));
                    for i in g.n_h + 1..=g.n {
                        let lift = if mode.is_grounded(i) {
                            0.0
                        } else {
                            robot.lift_height_m
                        };
                        let z = chain.wheel_center(i).z;
                        let want = robot.wheel_radius_m + lift;
                        assert!(
                            (z - want).abs() < tol_m,
                            "{mode}: wheel {i} at {z}, want {want}"
                        );
                    }
                }
            }
        }
    }

    #[test]
    fn a_non_finite_goal_stays_where_it_is() {
        let robot = crate::robot::tests::paper_robot();
        let mode: Mode = "LLGLLGGLGLGLGLL".parse().unwrap();
        for bad in [f64::NAN, f64::INFINITY, f64::NEG_INFINITY] {
            let mut goals = vec![0.1; robot.joint_count()];
            goals[0] = bad;
            apply(&robot, &mode, &mut goals);
            assert!(goals[0].is_nan() || goals[0] == bad);
            for (k, q) in goals.iter().enumerate().skip(1) {
                assert!(q.is_finite(), "joint {} became {q}", k + 1);
            }
            for (joint, angle) in base_pitch_goals(&robot, &mode) {
                assert_eq!(goals[joint - 1], angle);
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
