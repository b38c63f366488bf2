//! Vertical settling: the body rests on the ground under gravity (quasi-static).
//!
//! Each wheel pair touches the ground at its two wheels; we take the two axle-end points
//! `c_i ± (w/2)·a_i` (axle centre `c_i`, unit axle `a_i`, track width `w`) of every pair. The
//! body rests on the facet of the *lower convex hull* of these points that lies below their
//! centroid: among the planes through three points that lie below (or on) every point, the one
//! highest at the centroid's `(x, y)`. (This is a 3-variable linear programme — maximise the
//! plane height at the centroid subject to every point lying above the plane — whose optimum is
//! a vertex, i.e. a plane through three points. [`support_plane`] finds it by the simplex
//! method in a few `O(2n)` pivots and scores the triples near its facet as the brute force over
//! all `C(2n, 3)` triples ([`support_plane_exhaustive`], the reference and fallback) does.)
//! The rigid correction then
//! rotates the whole body about the plane's point above the centroid, by the smallest rotation
//! that makes the plane horizontal, and shifts it vertically so that the plane is at height `r`
//! (the axle-end points of the supporting wheels are at wheel-radius height).
//!
//! The correction is a tilt about a horizontal axis plus a vertical shift: it changes z, roll
//! and pitch of the body and leaves the support point's horizontal position unchanged, so
//! horizontal motion comes only from the wheel constraints.
//!
//! Alternatives considered: (a) a penalty/spring contact per wheel with a dynamic body — needs
//! masses, stiffnesses and a much smaller step, and its answer for a statically
//! indeterminate support (more than three wheels) depends on made-up stiffnesses; (b) least
//! squares of all grounded wheels to height `r` — lets wheels sink into the ground and cannot
//! lift a wheel by itself; (c) keeping the commanded mode's wheels on the ground — would make
//! the plant obey the controller instead of the geometry. The support-plane rule has none of
//! these problems; its limits: the centroid of the contact points stands in for the centre of
//! mass, and a body that would tip over simply settles onto the next facet (no falling motion).

use crate::math::DVec3;

/// A supporting plane of the contact points.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct SupportPlane {
    /// The plane's point above the centroid of the contact points (world).
    pub pivot: DVec3,
    /// Unit upward normal.
    pub normal: DVec3,
}

/// Tolerance (m) for a point to count as "on or above" a candidate plane.
pub const SUPPORT_TOLERANCE_M: f64 = 1e-9;

/// The lower-hull facet below the centroid of `points` (see the module docs), or `None` if the
/// points are collinear in top view (no non-vertical plane through three of them).
///
/// Found by the simplex method on the 3-variable linear programme (a handful of pivots of
/// `O(m)` each), then scored exactly as [`support_plane_exhaustive`] scores its triples, over
/// the triples of the points that lie within [`NEAR_FACET_M`] of the facet: where the facet has
/// at most [`NEAR_FACET_MAX`] such points (in particular where the support plane is unique, three
/// points) the result is bit-identical to the exhaustive search. Where more points are coplanar
/// (a body on flat ground) every triple of them spans the same plane up to rounding and the
/// simplex's triple is taken.
pub fn support_plane(points: &[DVec3]) -> Option<SupportPlane> {
    let m = points.len();
    if m < 3 {
        return None;
    }
    let (cx, cy) = centroid_xy(points);
    let Some(mut tri) = simplex_facet(points, cx, cy) else {
        return support_plane_exhaustive(points);
    };
    tri.sort_unstable();
    let [i, j, k] = tri;
    let Some((z, n)) = triple_plane(points[i], points[j], points[k], cx, cy) else {
        return support_plane_exhaustive(points);
    };
    let a = points[i];
    if !supports(points, a, n) {
        return support_plane_exhaustive(points);
    }
    let mut near = [0usize; NEAR_FACET_MAX];
    let mut count = 0;
    for (p, q) in points.iter().enumerate() {
        if n.dot(*q - a) <= NEAR_FACET_M {
            if count == NEAR_FACET_MAX {
                return Some(SupportPlane {
                    pivot: DVec3::new(cx, cy, z),
                    normal: n,
                });
            }
            near[count] = p;
            count += 1;
        }
    }
    // The exhaustive search restricted to the points near the facet, in the same order.
    let near = &near[..count];
    let mut best: Option<(f64, DVec3, DVec3)> = None;
    for (x, &i) in near.iter().enumerate() {
        for (y, &j) in near.iter().enumerate().skip(x + 1) {
            for &k in &near[y + 1..] {
                consider(points, [i, j, k], cx, cy, &mut best);
            }
        }
    }
    best.map(|(_, pivot, normal)| SupportPlane { pivot, normal })
        .or(Some(SupportPlane {
            pivot: DVec3::new(cx, cy, z),
            normal: n,
        }))
}

/// Points within this distance (m) of the simplex's facet take part in the exact scoring.
pub const NEAR_FACET_M: f64 = 1e-6;
/// At most this many points near the facet are scored triple by triple; beyond, the facet is
/// degenerate and the simplex's triple is taken.
pub const NEAR_FACET_MAX: usize = 8;

fn centroid_xy(points: &[DVec3]) -> (f64, f64) {
    let inv = 1.0 / points.len() as f64;
    let cx = points.iter().map(|p| p.x).sum::<f64>() * inv;
    let cy = points.iter().map(|p| p.y).sum::<f64>() * inv;
    (cx, cy)
}

/// The plane through `a`, `b`, `c` as the exhaustive search scores it: its height at the
/// centroid `(cx, cy)` and its unit upward normal; `None` for a degenerate or vertical plane.
fn triple_plane(a: DVec3, b: DVec3, c: DVec3, cx: f64, cy: f64) -> Option<(f64, DVec3)> {
    let mut n = (b - a).cross(c - a);
    let len = n.length();
    if len <= 1e-15 {
        return None;
    }
    n /= len;
    if n.z < 0.0 {
        n = -n;
    }
    if n.z <= 1e-9 {
        return None; // vertical plane: the three points are collinear in top view
    }
    Some((a.z - (n.x * (cx - a.x) + n.y * (cy - a.y)) / n.z, n))
}

/// Every point on or above the plane through `a` with normal `n` (within the tolerance).
fn supports(points: &[DVec3], a: DVec3, n: DVec3) -> bool {
    points.iter().all(|p| n.dot(*p - a) >= -SUPPORT_TOLERANCE_M)
}

/// One step of the exhaustive search: the triple `t` replaces `best` if it is higher at the
/// centroid and supports every point.
fn consider(
    points: &[DVec3],
    [i, j, k]: [usize; 3],
    cx: f64,
    cy: f64,
    best: &mut Option<(f64, DVec3, DVec3)>,
) {
    let a = points[i];
    let Some((z_at_c, n)) = triple_plane(a, points[j], points[k], cx, cy) else {
        return;
    };
    if best.is_some_and(|(z, _, _)| z_at_c <= z) {
        return;
    }
    if supports(points, a, n) {
        *best = Some((z_at_c, DVec3::new(cx, cy, z_at_c), n));
    }
}

/// The support plane by brute force over all `C(m, 3)` triples: among the triples whose plane
/// has every point on or above it, the one highest at the centroid (the first in index order
/// on a tie). The reference [`support_plane`] is checked against, and its fallback.
pub fn support_plane_exhaustive(points: &[DVec3]) -> Option<SupportPlane> {
    let m = points.len();
    if m < 3 {
        return None;
    }
    let (cx, cy) = centroid_xy(points);
    let mut best: Option<(f64, DVec3, DVec3)> = None;
    for i in 0..m {
        for j in i + 1..m {
            for k in j + 1..m {
                consider(points, [i, j, k], cx, cy, &mut best);
            }
        }
    }
    best.map(|(_, pivot, normal)| SupportPlane { pivot, normal })
}

/// Side tests (m²) below this count as "on the line".
const SIDE_EPS_M2: f64 = 1e-14;

/// The plane `z = γ + s·(x − cx, y − cy)` through three points, as `(s, γ)`; `None` if they are
/// collinear in top view.
fn plane_coefficients(p: [DVec3; 3], cx: f64, cy: f64) -> Option<([f64; 2], f64)> {
    let q = p.map(|v| DVec3::new(v.x - cx, v.y - cy, v.z));
    let n = (q[1] - q[0]).cross(q[2] - q[0]);
    if n.z.abs() <= SIDE_EPS_M2 {
        return None;
    }
    let s = [-n.x / n.z, -n.y / n.z];
    Some((s, q[0].z - s[0] * q[0].x - s[1] * q[0].y))
}

/// `(b − a) × (p − a)` in top view: positive when `p` is left of the line from `a` to `b`.
fn side(a: DVec3, b: DVec3, px: f64, py: f64) -> f64 {
    (b.x - a.x) * (py - a.y) - (b.y - a.y) * (px - a.x)
}

/// The three points spanning the lower-hull facet above the centroid, by the simplex method:
/// a feasible vertex (a plane through three points with every point on or above it) is found by
/// lifting the horizontal plane through the lowest point about that point, then about the line
/// to the second point met; then, while the centroid lies beyond an edge of the triangle from
/// its third point, the plane is turned about that edge (upwards on the centroid's side) until
/// it meets another point, which replaces the third. `None` if this fails (collinear points,
/// or no end within the pivot budget): the caller falls back to the exhaustive search.
fn simplex_facet(points: &[DVec3], cx: f64, cy: f64) -> Option<[usize; 3]> {
    let m = points.len();
    let slack = |p: usize, s: [f64; 2], g: f64| {
        points[p].z - (g + s[0] * (points[p].x - cx) + s[1] * (points[p].y - cy))
    };
    // The lowest point; the horizontal plane through it is feasible.
    let i1 = (0..m).fold(0, |b, p| if points[p].z < points[b].z { p } else { b });
    let a = points[i1];
    // Turn about a horizontal axis through it, rising towards the centroid.
    let (mut ux, mut uy) = (cx - a.x, cy - a.y);
    if ux.hypot(uy) <= 1e-9 {
        (ux, uy) = (1.0, 0.0);
    }
    let mut i2 = None;
    let mut t_min = f64::INFINITY;
    for (p, q) in points.iter().enumerate() {
        let rise = ux * (q.x - a.x) + uy * (q.y - a.y);
        if p == i1 || rise <= 1e-9 {
            continue;
        }
        let t = (q.z - a.z).max(0.0) / rise;
        if t < t_min {
            (t_min, i2) = (t, Some(p));
        }
    }
    let i2 = i2?;
    // Turn about the line through the two, rising on the centroid's side (or where points are).
    let b = points[i2];
    let c_side = side(a, b, cx, cy);
    let dir = if c_side.abs() > SIDE_EPS_M2 {
        c_side.signum()
    } else {
        1.0
    };
    let s1 = [t_min * ux, t_min * uy];
    let g1 = a.z - s1[0] * (a.x - cx) - s1[1] * (a.y - cy);
    let mut best3 = None;
    for pass in [dir, -dir] {
        let mut t_min = f64::INFINITY;
        for (p, q) in points.iter().enumerate() {
            let rise = pass * side(a, b, q.x, q.y);
            if p == i1 || p == i2 || rise <= SIDE_EPS_M2 {
                continue;
            }
            let t = slack(p, s1, g1).max(0.0) / rise;
            if t < t_min {
                (t_min, best3) = (t, Some(p));
            }
        }
        if best3.is_some() {
            break;
        }
    }
    let mut tri = [i1, i2, best3?];
    // Simplex pivots.
    for _ in 0..4 * m {
        let mut pivot = None;
        for drop in 0..3 {
            let (e0, e1, d) = (tri[(drop + 1) % 3], tri[(drop + 2) % 3], tri[drop]);
            let (pa, pb) = (points[e0], points[e1]);
            let c_side = side(pa, pb, cx, cy);
            let d_side = side(pa, pb, points[d].x, points[d].y);
            if c_side.abs() > SIDE_EPS_M2 && c_side * d_side < 0.0 {
                pivot = Some((drop, c_side.signum()));
                break;
            }
        }
        let Some((drop, dir)) = pivot else {
            return Some(tri);
        };
        let (e0, e1) = (tri[(drop + 1) % 3], tri[(drop + 2) % 3]);
        let (s, g) = plane_coefficients(tri.map(|p| points[p]), cx, cy)?;
        let (pa, pb) = (points[e0], points[e1]);
        // The first point met; among points met together (a degenerate, coplanar facet), the
        // one farthest beyond the edge, so that the triangle walks towards the centroid.
        let mut next = None;
        let (mut t_min, mut rise_max) = (f64::INFINITY, 0.0);
        for (p, q) in points.iter().enumerate() {
            let rise = dir * side(pa, pb, q.x, q.y);
            if p == e0 || p == e1 || rise <= SIDE_EPS_M2 {
                continue;
            }
            let t = slack(p, s, g).max(0.0) / rise;
            let tie = (t - t_min).abs() <= 1e-12 * (1.0 + t_min.abs());
            if (t < t_min && !tie) || (tie && rise > rise_max) {
                (t_min, rise_max, next) = (t.min(t_min), rise, Some(p));
            }
        }
        tri[drop] = next?;
    }
    None
}

/// The rigid correction that puts `plane` horizontal at height `height_m`: rotation `rot`
/// about `pivot`, then the vertical shift `dz_m`. Apply as
/// `p' = pivot + rot·(p − pivot) + dz·ẑ`.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Correction {
    pub pivot: DVec3,
    pub rot: crate::math::DMat3,
    pub dz_m: f64,
    /// Tilt angle of the correction (rad).
    pub tilt_rad: f64,
}

/// Corrections smaller than this (in tilt rad and shift m) are not applied, so that a body at
/// rest stays bit-identical.
pub const CORRECTION_EPS: f64 = 1e-12;

impl Correction {
    /// The correction for a support plane; `None` if it is below [`CORRECTION_EPS`].
    pub fn for_plane(plane: &SupportPlane, height_m: f64) -> Option<Correction> {
        let n = plane.normal;
        let axis = n.cross(DVec3::Z);
        let s = axis.length();
        let tilt = s.atan2(n.z);
        let dz = height_m - plane.pivot.z;
        if tilt.abs() < CORRECTION_EPS && dz.abs() < CORRECTION_EPS {
            return None;
        }
        let rot = if s > 1e-15 {
            crate::math::DMat3::from_axis_angle(axis / s, tilt)
        } else {
            crate::math::DMat3::IDENTITY
        };
        Some(Correction {
            pivot: plane.pivot,
            rot,
            dz_m: dz,
            tilt_rad: tilt,
        })
    }

    /// Applies the correction to a world point.
    pub fn apply(&self, p: DVec3) -> DVec3 {
        self.pivot + self.rot * (p - self.pivot) + DVec3::new(0.0, 0.0, self.dz_m)
    }
}

/// Fallback when no supporting plane exists (points collinear in top view): a pure vertical
/// shift that puts the lowest point at `height_m`. Documented in `docs/simulator.md`.
pub fn lowest_point_shift(points: &[DVec3], height_m: f64) -> f64 {
    let low = points.iter().map(|p| p.z).fold(f64::INFINITY, f64::min);
    if low.is_finite() {
        height_m - low
    } else {
        0.0
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn v(x: f64, y: f64, z: f64) -> DVec3 {
        DVec3::new(x, y, z)
    }

    #[test]
    fn flat_points_give_the_level_plane() {
        let pts = [v(0., 0., 1.), v(1., 0., 1.), v(0., 1., 1.), v(1., 1., 1.2)];
        let p = support_plane(&pts).unwrap();
        assert!((p.normal - DVec3::Z).length() < 1e-12);
        assert!((p.pivot.z - 1.0).abs() < 1e-12);
        assert!(Correction::for_plane(&p, 1.0).is_none());
    }

    #[test]
    fn raised_point_is_not_on_the_support() {
        // Four corners of a square, one raised: the body rests on three (the plane under the
        // centroid), and every point is on or above the result.
        let pts = [
            v(0., 0., 0.),
            v(2., 0., 0.),
            v(0., 2., 0.),
            v(2., 2., 0.5),
            v(1., 1., 0.3),
        ];
        let p = support_plane(&pts).unwrap();
        for q in pts {
            assert!(p.normal.dot(q - p.pivot) >= -1e-9);
        }
        // The lower hull under (1, 1) is the triangle of the three low corners' plane z = 0 ...
        // the centroid (1, 1) lies on its diagonal, so the plane is z = 0.
        assert!((p.normal - DVec3::Z).length() < 1e-12);
    }

    #[test]
    fn tilted_support_is_levelled_about_the_pivot() {
        // Points on the plane z = 0.1·x + 0.5.
        let pts: Vec<DVec3> = [(0., 0.), (1., 0.), (0., 1.), (1., 1.)]
            .iter()
            .map(|&(x, y)| v(x, y, 0.1 * x + 0.5))
            .collect();
        let p = support_plane(&pts).unwrap();
        let c = Correction::for_plane(&p, 0.04).unwrap();
        for q in &pts {
            assert!((c.apply(*q).z - 0.04).abs() < 1e-12);
        }
        // The pivot moves only vertically.
        let piv = c.apply(p.pivot);
        assert!((piv.x - p.pivot.x).abs() < 1e-15 && (piv.y - p.pivot.y).abs() < 1e-15);
    }

    #[test]
    fn collinear_points_have_no_plane() {
        let pts = [v(0., 0., 0.), v(1., 0., 0.), v(2., 0., 1.)];
        assert!(support_plane(&pts).is_none());
        assert!((lowest_point_shift(&pts, 0.04) - 0.04).abs() < 1e-15);
    }

    use crate::backend::sim::rng::SplitMix64;
    use crate::kinematics::{Chain, Geometry};

    fn bits(p: &SupportPlane) -> [u64; 6] {
        [
            p.pivot.x, p.pivot.y, p.pivot.z, p.normal.x, p.normal.y, p.normal.z,
        ]
        .map(f64::to_bits)
    }

    fn uniform(rng: &mut SplitMix64, lo: f64, hi: f64) -> f64 {
        lo + (hi - lo) * rng.next_open01()
    }

    /// The axle-end points of the paper robot at a random posture, as the plant takes them.
    fn robot_points(g: &Geometry, rng: &mut SplitMix64) -> Vec<DVec3> {
        let psi: Vec<f64> = (0..g.joint_count())
            .map(|k| {
                let amp = if k % 2 == 0 { 1.0 } else { 0.3 };
                uniform(rng, -amp, amp)
            })
            .collect();
        let head = [
            uniform(rng, -1.0, 1.0),
            uniform(rng, -1.0, 1.0),
            uniform(rng, 0.0, 0.3),
            uniform(rng, -0.2, 0.2),
            uniform(rng, -0.2, 0.2),
            uniform(rng, -3.0, 3.0),
        ];
        let chain = Chain::new(g, &head, &psi);
        let half = 0.05;
        (1..=g.n)
            .flat_map(|i| {
                let (c, a) = (chain.wheel_center(i), chain.wheel_axle(i));
                [c + half * a, c - half * a]
            })
            .collect()
    }

    #[test]
    fn the_simplex_facet_is_bit_identical_to_the_exhaustive_search_where_it_is_unique() {
        let g = Geometry::of(&crate::robot::tests::paper_robot());
        let mut rng = SplitMix64::new(7);
        let mut unique = 0;
        for case in 0..600 {
            let pts = if case % 2 == 0 {
                robot_points(&g, &mut rng)
            } else {
                // A snake-like cloud of 30 points in general position.
                (0..30)
                    .map(|i| {
                        let s = 0.09 * (i / 2) as f64;
                        let w = if i % 2 == 0 { 0.05 } else { -0.05 };
                        v(
                            s + uniform(&mut rng, -0.03, 0.03),
                            0.2 * (3.0 * s).sin() + w + uniform(&mut rng, -0.03, 0.03),
                            uniform(&mut rng, 0.0, 0.05),
                        )
                    })
                    .collect()
            };
            let (cx, cy) = centroid_xy(&pts);
            let fast = support_plane(&pts).unwrap();
            let slow = support_plane_exhaustive(&pts).unwrap();
            assert_eq!(
                bits(&fast),
                bits(&slow),
                "case {case}: {fast:?} vs {slow:?}"
            );
            // The simplex itself ends on the exhaustive search's triple (not via the fallback).
            let mut tri = simplex_facet(&pts, cx, cy).expect("the simplex finishes");
            tri.sort_unstable();
            let (z, n) = triple_plane(pts[tri[0]], pts[tri[1]], pts[tri[2]], cx, cy).unwrap();
            assert!(supports(&pts, pts[tri[0]], n), "case {case}");
            let own = SupportPlane {
                pivot: DVec3::new(cx, cy, z),
                normal: n,
            };
            // Where the facet holds only its three points, that triple is the exhaustive
            // search's; where more lie within NEAR_FACET_M the exact scoring above chose
            // among them, and the simplex's triple spans the same plane up to rounding.
            let near = pts
                .iter()
                .filter(|q| n.dot(**q - pts[tri[0]]) <= NEAR_FACET_M)
                .count();
            if near == 3 {
                unique += 1;
                assert_eq!(bits(&own), bits(&slow), "case {case}: the simplex's triple");
            } else {
                assert!((own.normal - slow.normal).length() < 1e-9, "case {case}");
                assert!((own.pivot - slow.pivot).length() < 1e-9, "case {case}");
            }
        }
        assert!(unique > 500, "{unique} of 600 cases with a unique facet");
    }

    #[test]
    fn a_coplanar_support_gives_the_same_plane_up_to_rounding() {
        // The robot's points put on one plane (flat or tilted ground), with and without a few
        // wheels lifted off it, and with rounding-level noise: many triples span the facet.
        let g = Geometry::of(&crate::robot::tests::paper_robot());
        let mut rng = SplitMix64::new(11);
        for case in 0..200 {
            let (sx, sy) = if case % 2 == 0 {
                (0.0, 0.0)
            } else {
                (uniform(&mut rng, -0.1, 0.1), uniform(&mut rng, -0.1, 0.1))
            };
            let lifted = case % 5;
            let pts: Vec<DVec3> = robot_points(&g, &mut rng)
                .into_iter()
                .enumerate()
                .map(|(i, p)| {
                    let lift = if i < 2 * lifted { 0.05 } else { 0.0 };
                    let noise = 1e-16 * uniform(&mut rng, -1.0, 1.0);
                    v(p.x, p.y, 0.04 + sx * p.x + sy * p.y + lift + noise)
                })
                .collect();
            let (cx, cy) = centroid_xy(&pts);
            assert!(simplex_facet(&pts, cx, cy).is_some(), "case {case}");
            let fast = support_plane(&pts).unwrap();
            let slow = support_plane_exhaustive(&pts).unwrap();
            // The exhaustive search's own choice among the coplanar triples is rounding noise,
            // amplified up to ~1e-12 by triples of nearly coincident points: agreement to the
            // support tolerance.
            let tol = SUPPORT_TOLERANCE_M;
            assert!(
                (fast.normal - slow.normal).length() < tol,
                "case {case}: {fast:?} vs {slow:?}"
            );
            assert!((fast.pivot - slow.pivot).length() < tol, "case {case}");
            for q in &pts {
                assert!(fast.normal.dot(*q - fast.pivot) >= -1e-9, "case {case}");
            }
        }
    }
}
