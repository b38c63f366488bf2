// Trajectory helpers for `rhai:` targets. A head pose is [x, y, z, R, P, Y] (m, rad), a tail
// pose [x, y, Y]. `t` is phase time (s). All functions are pure.

/// Pose `a` to pose `b` by the fraction `s` (component by component).
fn lerp_pose(a, b, s) {
    let out = [];
    for i in 0..a.len() { out.push(a[i] + (b[i] - a[i]) * s); }
    out
}

/// Minimum-jerk move from pose `a` to pose `b` over `duration_s`; holds `b` afterwards.
fn line(t, duration_s, a, b) {
    lerp_pose(a, b, min_jerk(t / duration_s))
}

/// Head on a horizontal circle about `center` ([x, y, z]) with `radius_m`, one turn per
/// `period_s`, starting at angle 0 (+x of the centre), facing along the direction of travel.
fn circle(t, center, radius_m, period_s) {
    let w = 2.0 * PI() / period_s;
    let a = w * t;
    [center[0] + radius_m * cos(a), center[1] + radius_m * sin(a), center[2],
     0.0, 0.0, a + PI() / 2.0]
}

/// The same circle with its exact rate, as a `#{ pose, rate }` map.
fn circle_with_rate(t, center, radius_m, period_s) {
    let w = 2.0 * PI() / period_s;
    let a = w * t;
    #{ pose: circle(t, center, radius_m, period_s),
       rate: [-radius_m * w * sin(a), radius_m * w * cos(a), 0.0, 0.0, 0.0, w] }
}
