//! The lift mapping: from a wheel mode to the goal angles of the base pitch joints.
//!
//! One mapping for every backend (the simulator and the Dynamixel bus share it). A lifted base
//! wheel is raised by `lift_height_m` above the ground while its grounded neighbours stay down:
//! between two consecutive base wheels i and i+1 (two links, `2l` apart) the body takes the slope
//! `θ_i = asin((h_{i+1} − h_i) / 2l)`, and the pitch joint 2i coaxial with wheel i turns by the
//! change of slope there. Pitch joints bend about the link's local y axis; with z up and x forward
//! (to the head), raising the part behind joint 2i is a positive rotation about y... so the sign
//! below is fixed by a test against the forward kinematics rather than by hand.

use crate::kinematics::mode::Mode;
use crate::robot::Robot;

/// Goal angles (rad) of the base pitch joints `2n_h+4, 2n_h+6, …, 2n−2` for a mode, as
/// `(joint number, angle)` pairs. The first base wheel `n_h+1` is the reference (never lifted);
/// wheel heights are `lift_height_m` for lifted base wheels and 0 for grounded ones.
pub fn base_pitch_goals(robot: &Robot, mode: &Mode) -> Vec<(usize, f64)> {
    let (n, n_h) = (robot.n, robot.n_h);
    let span = 2.0 * robot.link_length_m;
    let height = |i: usize| {
        if i <= n_h + 1 || mode.is_grounded(i) {
            0.0
        } else {
            robot.lift_height_m
        }
    };
    // Slope of the segment from wheel i to wheel i+1 (i = n_h+1 .. n−1), rising toward the tail.
    let slope = |i: usize| ((height(i + 1) - height(i)) / span).clamp(-1.0, 1.0).asin();
    (n_h + 2..n)
        .map(|i| (2 * i, LIFT_SIGN * (slope(i) - slope(i - 1))))
        .collect()
}

/// Sign of a pitch angle that raises the part of the body behind the joint (toward the tail).
/// Frame k+1 = frame k · Rot(y, ψ); the body behind the joint lies along −x, and a positive
/// rotation about y tips −x upward (Ry(ψ)·(−x) has z component +sin ψ).
pub const LIFT_SIGN: f64 = 1.0;
