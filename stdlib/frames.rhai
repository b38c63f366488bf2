// Poses in named frames, for conditions written in the frame the targets use.
// `f` is a frame pose `[x, y, z, yaw]` as in `state.frames` (e.g. `state.frames.door`).

/// The position `[x, y, z]` of world point or pose `p` (its first three entries) in frame `f`.
fn in_frame(f, p) {
    let c = cos(f[3]);
    let s = sin(f[3]);
    let dx = p[0] - f[0];
    let dy = p[1] - f[1];
    [c * dx + s * dy, -s * dx + c * dy, p[2] - f[2]]
}

/// The planar pose `[x, y, yaw]` of a world tail pose `p` (`[x, y, yaw]`) in frame `f`.
fn tail_in_frame(f, p) {
    let q = in_frame(f, [p[0], p[1], 0.0]);
    [q[0], q[1], p[2] - f[3]]
}
