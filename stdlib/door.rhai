// The door-passing manoeuvre of the paper (Sec. 3, 6; Fig. 4) for any self-closing door of its
// kind, built from the run's door and robot (`door()` and `robot()`, docs/stdlib.md): hook the
// knob, pull the door open along the knob's arc about the hinge, bring the tail in through the
// gap at the free edge while the head holds the door, then push through. A mirrored door (hinge
// on the other side) gives the mirrored manoeuvre: every door-frame yaw is turned by `d.hand`.
//
// A mission keeps its plan in `mem.door` (a hook of each phase updates it, the targets read it):
//   reach:     on_enter `mem.door = door_reach_enter(mem, state)`,  head `door_reach(t, mem.door)`
//   search:    on_enter `mem.door = door_search_enter(mem.door, state)`, head `door_search(t, mem.door)`
//   centre:    on_enter `mem.door = door_centre_enter(mem.door, state)`, on_tick
//              `mem.door = door_centre_tick(mem.door, state)`, head `door_centre(t, mem.door)`
//   pull:      on_enter `mem.door = door_pull_enter(mem.door, state)`, head `door_pull(t, mem.door)`
//   recapture: on_enter `mem.door = door_recapture_enter(mem.door, state)`, head `door_back_off(t, mem.door)`
//   enter:     on_enter `mem.door = door_enter_enter(mem.door, state)`, tail `door_tail(t, mem.door)`
// (missions/door_pass.yaml). Every decision uses what the robot knows: the door description,
// the estimate, the hook state and time. Door frame: origin at the hinge, x along the closed
// leaf toward the free edge, y toward the inside, z up; the robot is outside (y < 0).

/// The manoeuvre's options; `door_reach_enter(mem, state, #{ pull_s: 10.0 })` overrides any.
fn door_defaults() {
    #{
        // Head pitch while hooking and pulling (rad): the head tilts up a little.
        head_pitch_rad: -0.15,
        // Minimum-jerk reach from the start to the knob (s).
        reach_s: 4.0,
        // How far the true start may be from the assumed one along the door's normal (m).
        placement_tolerance_m: 0.03,
        // Least clearance of the head link to the leaf face at the deepest hook position (m).
        leaf_margin_m: 0.005,
        // The search: lateral half-width (m) and time per lateral sweep of that width (s).
        search_lateral_m: 0.06,
        search_sweep_s: 1.5,
        // Pull: the door opens until its free edge has moved by this chord (m) (the paper door
        // at 45°: 2 · 0.47 · sin 22.5°), over pull_s (s), speeding up and slowing down over
        // pull_ramp_s (s) at each end.
        pull_chord_m: 0.36,
        pull_s: 12.0,
        pull_ramp_s: 2.5,
        // Where the hook is, along the normal, relative to the knob centre when it catches in
        // the search's lateral sweeps (m); a catch in the reach's approach is placed from the
        // centring (door_pull_enter).
        engaged_depth_m: -0.015,
        // Centring after the catch: the hook moves along the leaf until it loses the knob, back
        // across it until it loses it on the other side, then to the middle; each probe goes at
        // most centre_probe_m (m) at centre_speed_m_s (m/s) with centre_ramp_s (s) ramps.
        centre_probe_m: 0.075,
        centre_speed_m_s: 0.02,
        centre_ramp_s: 0.5,
        // Back-off before a recapture: how far out (m) and how long (s).
        back_off_m: 0.05,
        back_off_s: 3.0,
        // Tail path through the gap: [t_s, along from the free edge (m), inside (m)].
        tail_path: [[8.0, 0.08, -0.25], [14.0, -0.22, -0.06], [22.0, -0.27, 0.25]],
        // Push: speed (m/s, tail first) and the way beyond the body's length (m).
        push_speed_m_s: 0.08,
        push_extra_m: 0.84,
    }
}

/// The lesser of two numbers.
fn door_lesser(a, b) { if a < b { a } else { b } }

// Every helper of the door `d` or of the plan `p` below has a method form as well,
// `d.door_point(along, inside, up)` or `p.door_head_at(lateral, depth)`, which reads the map in
// place: a function's arguments are copies, and these maps are large. The library calls the
// method forms; the function forms forward to them.

/// World point `[x, y, z]` of door-frame coordinates.
fn door_point(d, along_m, inside_m, up_m) { d.door_point(along_m, inside_m, up_m) }
fn door_point(along_m, inside_m, up_m) {
    [this.hinge_m[0] + along_m * this.along[0] + inside_m * this.inside[0],
     this.hinge_m[1] + along_m * this.along[1] + inside_m * this.inside[1],
     up_m]
}

/// World vector of a door-frame vector (no origin).
fn door_vector(d, along, inside) { d.door_vector(along, inside) }
fn door_vector(along, inside) {
    [along * this.along[0] + inside * this.inside[0],
     along * this.along[1] + inside * this.inside[1]]
}

/// Door-frame coordinates `[along, inside]` of a world point `[x, y, ..]`.
fn door_coords(d, p) { d.door_coords(p) }
fn door_coords(p) {
    let dx = p[0] - this.hinge_m[0];
    let dy = p[1] - this.hinge_m[1];
    [dx * this.along[0] + dy * this.along[1], dx * this.inside[0] + dy * this.inside[1]]
}

/// World yaw of a door-frame yaw (0 = along, π/2 = inside), continuous in the frame's yaw.
fn door_yaw(d, yaw_door) { d.door_yaw(yaw_door) }
fn door_yaw(yaw_door) { this.frame_yaw_rad + this.hand * yaw_door }

/// The hook tip of head pose `h` `[x, y, z, R, P, Y]` with hook offset `o` in the head frame.
fn door_hook_of(h, o) {
    let cr = cos(h[3]); let sr = sin(h[3]);
    let cp = cos(h[4]); let sp = sin(h[4]);
    let cy = cos(h[5]); let sy = sin(h[5]);
    let v1 = o[1] * cr - o[2] * sr;
    let v2 = o[1] * sr + o[2] * cr;
    let a = o[0] * cp + v2 * sp;
    let z = -o[0] * sp + v2 * cp;
    [h[0] + cy * a - sy * v1, h[1] + sy * a + cy * v1, h[2] + z]
}

/// The head pose (roll 0) that puts the hook tip at `hook` with the given pitch and yaw.
fn door_head_for(hook, pitch, yaw, o) {
    let a = o[0] * cos(pitch) + o[2] * sin(pitch);
    let z = -o[0] * sin(pitch) + o[2] * cos(pitch);
    [hook[0] - (cos(yaw) * a - sin(yaw) * o[1]),
     hook[1] - (sin(yaw) * a + cos(yaw) * o[1]),
     hook[2] - z, 0.0, pitch, yaw]
}

/// The plan: options, door, robot, the search depths, the knob estimate's correction.
fn door_plan(opts) {
    let o = door_defaults();
    for k in opts.keys() { o[k] = opts[k]; }
    let d = door();
    let r = robot();
    let off = r.hook_offset_m;
    // The head tip stands this far behind the hook along the facing direction.
    let behind = off[0] * cos(o.head_pitch_rad) + off[2] * sin(o.head_pitch_rad);
    // The deepest hook position past the knob centre (toward the leaf) at which link 1 keeps
    // leaf_margin_m to the leaf face.
    let safe = d.knob.standoff_m + behind - r.body_radius_m - o.leaf_margin_m;
    let cap = d.capture_distance_m;
    // First depth: safe even if the robot stands placement_tolerance_m closer than assumed.
    let depth1 = door_lesser(0.0, safe - o.placement_tolerance_m);
    // Second depth (searched only if the first missed, so the robot stands farther back than
    // cap + depth1): safe then, and its capture band meets the first one's.
    let depth2 = depth1 + cap + door_lesser(safe, cap) - 0.005;
    #{ o: o, d: d, r: r, depth: [depth1, depth2], fix: [0.0, 0.0], tries: 0,
       facing: d.door_yaw(PI() / 2.0), from: [], caught_in: "reach" }
}

/// World hook point `lateral_m` along the leaf and `depth_m` toward it from the knob estimate.
fn door_hook_point(p, lateral_m, depth_m) { p.door_hook_point(lateral_m, depth_m) }
fn door_hook_point(lateral_m, depth_m) {
    let k = this.d.knob.door_m;
    this.d.door_point(k[0] + this.fix[0] + lateral_m, k[1] + this.fix[1] + depth_m, k[2])
}

/// The head pose with the hook at that point, facing the door.
fn door_head_at(p, lateral_m, depth_m) { p.door_head_at(lateral_m, depth_m) }
fn door_head_at(lateral_m, depth_m) {
    door_head_for(this.door_hook_point(lateral_m, depth_m), this.o.head_pitch_rad, this.facing,
                  this.r.hook_offset_m)
}

/// Minimum-jerk move through head poses `poses` reached at times `times` (s), from `p.from`.
fn door_path(t, p, times, poses) { p.door_path(t, times, poses) }
fn door_path(t, times, poses) {
    let a = this.from;
    let t0 = 0.0;
    for i in 0..times.len() {
        if t < times[i] {
            let tau = (t - t0) / (times[i] - t0);
            let s = min_jerk(tau);
            let ds = min_jerk_rate(tau) / (times[i] - t0);
            let b = poses[i];
            let pose = [];
            let rate = [];
            for j in 0..a.len() {
                pose.push(a[j] + (b[j] - a[j]) * s);
                rate.push((b[j] - a[j]) * ds);
            }
            return #{ pose: pose, rate: rate };
        }
        a = poses[i];
        t0 = times[i];
    }
    let rate = [];
    for j in 0..a.len() { rate.push(0.0); }
    #{ pose: a, rate: rate }
}

/// `p` with the estimated head pose at entry as the start of its next path.
fn door_from(p, state) {
    p.from = state.head;
    p
}

/// Entry of `reach`: plans the manoeuvre on the first entry (options `opts`).
fn door_reach_enter(mem, state, opts) {
    let p = if "door" in mem { mem.door } else { door_plan(opts) };
    door_from(p, state)
}
fn door_reach_enter(mem, state) { door_reach_enter(mem, state, #{}) }

/// `reach`: the hook to the knob estimate at the first search depth.
fn door_reach(t, p) {
    p.door_path(t, [p.o.reach_s], [p.door_head_at(0.0, p.depth[0])])
}

/// Duration of `reach` (s).
fn door_reach_s(p) { p.o.reach_s }

/// `search`: lateral sweeps across the knob estimate at the first, then the second depth.
fn door_search(t, p) {
    let w = p.o.search_lateral_m;
    let s = p.o.search_sweep_s;
    p.door_path(t, [s, 3.0 * s, 3.0 * s + 1.0, 5.0 * s + 1.0, 6.0 * s + 1.0],
              [p.door_head_at(w, p.depth[0]), p.door_head_at(-w, p.depth[0]),
               p.door_head_at(-w, p.depth[1]), p.door_head_at(w, p.depth[1]),
               p.door_head_at(0.0, p.depth[1])])
}

/// Entry of `search`: a catch from here on comes from a lateral sweep.
fn door_search_enter(p, state) {
    p.caught_in = "search";
    door_from(p, state)
}

/// Duration of `search` (s).
fn door_search_s(p) { 6.0 * p.o.search_sweep_s + 1.0 }

/// Door-frame coordinates `[along, inside]` of the estimated hook tip.
fn door_hook_coords(p, state) { p.door_hook_coords(state) }
fn door_hook_coords(state) { this.d.door_coords(door_hook_of(state.head, this.r.hook_offset_m)) }

/// A probe of the centring: the hook from `along_m` toward `to_m` along the leaf, at the
/// catch's inside coordinate and the knob's height, starting at phase time `t0_s`.
fn door_probe(p, t0_s, along_m, to_m) {
    #{ t0: t0_s, along: along_m, to: to_m,
       s: abs(to_m - along_m) / p.o.centre_speed_m_s + p.o.centre_ramp_s }
}

/// Entry of `centre` (the hook has just caught the knob): where along the leaf the hook
/// caught it says where the knob is only to within the capture distance, the radius of the
/// pull arc. So the hook first moves toward the hinge until it loses the knob. After a
/// recapture the knob's place along the leaf is known: no probe (stage 4).
fn door_centre_enter(p, state) {
    let h = p.door_hook_coords(state);
    let stage = if "knob_along_m" in p { 4 } else { 0 };
    let to = if stage == 4 { h[0] } else { h[0] - p.o.centre_probe_m };
    p.centre = #{ stage: stage, inside: h[1], caught_at: h[0], lost: [],
                  probe: door_probe(p, 0.0, h[0], to) };
    p
}

/// Every cycle of `centre`: the hook state's changes drive the probe. Lost toward the hinge
/// (stage 0): back across the knob (1), caught again (2), lost on the far side: to the middle
/// of the two places it was lost at (3), where it catches it again.
fn door_centre_tick(p, state) {
    let c = p.centre;
    let engaged = state.hook == "engaged";
    let a = p.door_hook_coords(state)[0];
    if c.stage == 0 && !engaged {
        c.lost.push(a);
        c.stage = 1;
        c.probe = door_probe(p, state.phase_t, a, a + p.o.centre_probe_m + p.d.capture_distance_m);
    } else if c.stage == 1 && engaged {
        c.stage = 2;
    } else if c.stage == 2 && !engaged {
        c.lost.push(a);
        c.stage = 3;
        c.probe = door_probe(p, state.phase_t, a, 0.5 * (c.lost[0] + c.lost[1]));
    }
    p.centre = c;
    p
}

/// `centre`: the present probe at constant speed between ramps, the head facing the door.
fn door_centre(t, p) {
    let c = p.centre.probe;
    let law = door_ramped(t - c.t0, c.s, p.o.centre_ramp_s);
    let a = c.along + (c.to - c.along) * law[0];
    let hook = p.d.door_point(a, p.centre.inside, p.d.knob.height_m);
    let v = p.d.door_vector((c.to - c.along) * law[1], 0.0);
    #{ pose: door_head_for(hook, p.o.head_pitch_rad, p.facing, p.r.hook_offset_m),
       rate: [v[0], v[1], 0.0, 0.0, 0.0, 0.0] }
}

/// Has the centring ended with the hook on the knob at its middle (or no probe was needed)?
fn door_centred(p, state) {
    let c = p.centre;
    state.hook == "engaged"
        && (c.stage == 4 || (c.stage == 3 && state.phase_t >= c.probe.t0 + c.probe.s))
}

/// The longest the centring may take (s): both probes and the move to the middle, plus 2 s.
fn door_centre_s(p) {
    let probe = p.o.centre_probe_m / p.o.centre_speed_m_s + p.o.centre_ramp_s;
    3.0 * probe + 2.0
}

/// The door opening (rad) at which the free edge has moved by `pull_chord_m`, short of the stop.
fn door_pull_opening(p) { p.door_pull_opening() }
fn door_pull_opening() {
    let half = this.o.pull_chord_m / (2.0 * this.d.width_m);
    let theta = if half >= 1.0 { PI() } else { 2.0 * asin(half) };
    door_lesser(theta, this.d.max_opening_rad - 0.1)
}

/// Entry of `pull`: the hook has the knob. On the first catch the knob estimate is corrected:
/// along the leaf by the middle the centring found, along the normal by where the hook caught
/// it (a catch in the reach's approach along the normal is on the near side of the capture
/// sphere, `capture_distance_m` from the centre: `√(c² − δ²)` short of it for a catch `δ` to
/// the side; a catch in a lateral sweep is assumed `engaged_depth_m` off). The pull arc is
/// centred on the hinge moved with the knob. On a recapture the correction stays; the arc
/// starts where the hook caught the (closing) knob.
fn door_pull_enter(p, state) {
    let h = p.door_hook_coords(state);
    let k = p.d.knob.door_m;
    if !("pull" in p) {
        let depth = p.o.engaged_depth_m;
        let along = h[0];
        if "centre" in p && p.centre.stage == 3 {
            along = 0.5 * (p.centre.lost[0] + p.centre.lost[1]);
            p.knob_along_m = along;
            if p.caught_in == "reach" {
                let side = p.centre.caught_at - along;
                let cap = p.d.capture_distance_m;
                depth = if abs(side) < cap { -sqrt(cap * cap - side * side) } else { 0.0 };
            }
        }
        p.fix = [along - k[0], h[1] - k[1] - depth];
        let a = h[0] - p.fix[0];
        let i = h[1] - p.fix[1];
        let from = atan(-i, a);
        p.pull = #{ radius_m: sqrt(a * a + i * i), from_rad: from,
                    to_rad: from + p.door_pull_opening() };
    } else {
        let a = h[0] - p.fix[0];
        let i = h[1] - p.fix[1];
        p.pull.from_rad = atan(-i, a);
    }
    p
}

/// The pull's time law: fraction of the turn done at `t` (s) of `total_s`, and its rate (1/s);
/// constant speed between smooth (cubic) speed ramps of `ramp_s` at both ends.
fn door_ramped(t, total_s, ramp_s) {
    let v = 1.0 / (total_s - ramp_s);
    if t <= 0.0 { return [0.0, 0.0]; }
    if t >= total_s { return [1.0, 0.0]; }
    if t < ramp_s {
        let x = t / ramp_s;
        return [v * ramp_s * (x * x * x - 0.5 * x * x * x * x), v * x * x * (3.0 - 2.0 * x)];
    }
    if t > total_s - ramp_s {
        let y = (total_s - t) / ramp_s;
        return [1.0 - v * ramp_s * (y * y * y - 0.5 * y * y * y * y), v * y * y * (3.0 - 2.0 * y)];
    }
    [v * (0.5 * ramp_s + t - ramp_s), v]
}

/// `pull`: the hook on the knob's arc about the (corrected) hinge, from where it caught the
/// knob to the opening of `door_pull_opening`, the head facing as it reached. The speed is
/// held below the minimum-jerk law's peak: a leaf pulled in jerks swings ahead of the hook.
fn door_pull(t, p) {
    let law = door_ramped(t, p.o.pull_s, p.o.pull_ramp_s);
    let turn = p.pull.to_rad - p.pull.from_rad;
    let phi = p.pull.from_rad + turn * law[0];
    let rate = turn * law[1];
    let r = p.pull.radius_m;
    let a = p.fix[0] + r * cos(phi);
    let i = p.fix[1] - r * sin(phi);
    let hook = p.d.door_point(a, i, p.d.knob.height_m);
    let v = p.d.door_vector(-r * sin(phi) * rate, -r * cos(phi) * rate);
    #{ pose: door_head_for(hook, p.o.head_pitch_rad, p.facing, p.r.hook_offset_m),
       rate: [v[0], v[1], 0.0, 0.0, 0.0, 0.0] }
}

/// Duration of `pull` (s).
fn door_pull_s(p) { p.o.pull_s }

/// Entry of `recapture` (the knob was lost while pulling; the door is closing): counts the try.
fn door_recapture_enter(p, state) {
    p.tries += 1;
    door_from(p, state)
}

/// `recapture`: back off from the closing door to `back_off_m` outside the knob estimate.
fn door_back_off(t, p) {
    p.door_path(t, [p.o.back_off_s], [p.door_head_at(0.0, p.depth[0] - p.o.back_off_m)])
}

/// Duration of the back-off (s).
fn door_back_off_s(p) { p.o.back_off_s }

/// Entry of `enter`: the tail's path starts from the estimated tail pose.
fn door_enter_enter(p, state) {
    p.from = state.tail;
    p
}

/// `enter`: the tail through the gap at the free edge and the doorway (the knob estimate's
/// correction moves the path with the door), facing the inside.
fn door_tail(t, p) {
    let times = [];
    let poses = [];
    let yaw = p.d.door_yaw(-PI() / 2.0);
    for w in p.o.tail_path {
        let q = p.d.door_point(p.d.width_m + w[1] + p.fix[0], w[2] + p.fix[1], 0.0);
        times.push(w[0]);
        poses.push([q[0], q[1], yaw]);
    }
    p.door_path(t, times, poses)
}

/// Duration of the tail's path (s).
fn door_tail_s(p) { p.o.tail_path[p.o.tail_path.len() - 1][0] }

/// The opening (rad) at which a leaf let go from the pull's opening comes to rest on the
/// estimated body `body` (`state.body`), 0 if nothing is in its way: closing, the leaf (a
/// segment from the corrected hinge, the width long) first meets a body point on its closing
/// side within the body radius plus half the leaf's thickness. Checked at 100 openings.
fn door_leaf_rest(p, body) { p.door_leaf_rest(body) }
fn door_leaf_rest(body) {
    let open = this.door_pull_opening();
    let reach = this.r.body_radius_m + 0.5 * this.d.thickness_m;
    let w = this.d.width_m;
    let pts = [];
    for q in body {
        let c = this.d.door_coords(q);
        let a = c[0] - this.fix[0];
        let i = c[1] - this.fix[1];
        // Only points on the closing side of the open leaf can hold it.
        if atan(-i, a) < open { pts.push([a, i]); }
    }
    for k in 0..100 {
        let theta = open * (100 - k) / 100.0;
        let ua = cos(theta);
        let ui = -sin(theta);
        for q in pts {
            let s = q[0] * ua + q[1] * ui;
            let s = if s < 0.0 { 0.0 } else if s > w { w } else { s };
            let da = q[0] - s * ua;
            let di = q[1] - s * ui;
            if da * da + di * di < reach * reach { return theta; }
        }
    }
    0.0
}

/// Every cycle of `enter`: half a second after the hook has let go (the leaf closing meanwhile
/// onto whatever is in its way), whether it is held open by the body by at least the body's
/// width at the free edge (`handed_over`); the mission aborts if it is not.
fn door_enter_tick(p, state) {
    if state.hook == "engaged" || "handed_over" in p { return p; }
    if !("let_go_s" in p) { p.let_go_s = state.phase_t; }
    if state.phase_t >= p.let_go_s + 0.5 {
        let rest = p.door_leaf_rest(state.body);
        p.handed_over = 2.0 * p.d.width_m * sin(0.5 * rest) >= 2.0 * p.r.body_radius_m;
    }
    p
}

/// Has the hook let go in `enter` with the body not in the leaf's way (see `door_enter_tick`)?
fn door_shut_out(p) { "handed_over" in p && !p.handed_over }

/// The inside coordinate (m) of the estimated tail `[x, y, Y]`, relative to the door estimate.
fn door_tail_inside(p, tail) { p.d.door_coords(tail)[1] - p.fix[1] }

/// How long to push (s): the body's length plus `push_extra_m` at `push_speed_m_s`.
fn door_push_s(p) { (p.r.length_m + p.o.push_extra_m) / p.o.push_speed_m_s }
