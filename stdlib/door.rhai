// The self-closing door of the paper (Sec. 3, Fig. 1, 4) in the `door` frame:
//   origin on the hinge axis at floor level, +x along the closed leaf from the hinge to the
//   knob, +z up, the robot outside at y < 0. The door opens towards the robot (it is pulled):
//   at opening angle phi the knob is at [w cos(phi), -w sin(phi), h].
// Phase 1 of the paper hooks the knob and pulls it open along an arc about the hinge; these
// helpers give those head targets. Sizes of the paper's door: width 0.47 m, knob 0.25 m high.

/// The knob position at opening angle `phi_rad` for a door `width_m` wide, knob `height_m` up.
fn knob(width_m, height_m, phi_rad) {
    [width_m * cos(phi_rad), -width_m * sin(phi_rad), height_m]
}

/// Head yaw that faces the leaf (perpendicular to it, looking at the outside face).
fn facing_yaw(phi_rad) {
    PI() / 2.0 - phi_rad
}

/// Head pose `standoff_m` in front of the closed door's knob, facing it, hook level with it.
fn knob_approach_pose(width_m, height_m, standoff_m) {
    [width_m, -standoff_m, height_m, 0.0, 0.0, facing_yaw(0.0)]
}

/// Minimum-jerk approach from `start` (a head pose) to `knob_approach_pose` over `duration_s`.
fn approach(t, duration_s, start, width_m, height_m, standoff_m) {
    let goal = knob_approach_pose(width_m, height_m, standoff_m);
    let s = min_jerk(t / duration_s);
    let out = [];
    for i in 0..6 { out.push(start[i] + (goal[i] - start[i]) * s); }
    out
}

/// Pull arc about the hinge: the hook follows the knob from closed to `to_rad` over
/// `duration_s` with the minimum-jerk law, the head staying perpendicular to the leaf.
fn pull(t, duration_s, width_m, height_m, to_rad) {
    let phi = to_rad * min_jerk(t / duration_s);
    let k = knob(width_m, height_m, phi);
    [k[0], k[1], k[2], 0.0, 0.0, facing_yaw(phi)]
}
