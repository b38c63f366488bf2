//! Vertical settling: the body rests on the ground under gravity (quasi-static).
//!
//! Each wheel pair touches the ground at its two wheels; we take the two axle-end points
//! `c_i ± (w/2)·a_i` (axle centre `c_i`, unit axle `a_i`, track width `w`) of every pair. The
//! body rests on the facet of the *lower convex hull* of these points that lies below their
//! centroid: among the planes through three points that lie below (or on) every point, the one
//! highest at the centroid's `(x, y)`. (This is a 3-variable linear programme — maximise the
//! plane height at the centroid subject to every point lying above the plane — whose optimum is
//! a vertex, i.e. a plane through three points; with `2n` points, brute force over the
//! `C(2n, 3)` triples is fast enough and has no special cases.) The rigid correction then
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
pub fn support_plane(points: &[DVec3]) -> Option<SupportPlane> {
    let m = points.len();
    if m < 3 {
        return None;
    }
    let inv = 1.0 / m as f64;
    let cx = points.iter().map(|p| p.x).sum::<f64>() * inv;
    let cy = points.iter().map(|p| p.y).sum::<f64>() * inv;
    let mut best: Option<(f64, DVec3, DVec3)> = None;
    for i in 0..m {
        for j in i + 1..m {
            for k in j + 1..m {
                let (a, b, c) = (points[i], points[j], points[k]);
                let mut n = (b - a).cross(c - a);
                let len = n.length();
                if len <= 1e-15 {
                    continue;
                }
                n /= len;
                if n.z < 0.0 {
                    n = -n;
                }
                if n.z <= 1e-9 {
                    continue; // vertical plane: the three points are collinear in top view
                }
                let z_at_c = a.z - (n.x * (cx - a.x) + n.y * (cy - a.y)) / n.z;
                if best.is_some_and(|(z, _, _)| z_at_c <= z) {
                    continue;
                }
                if points.iter().all(|p| n.dot(*p - a) >= -SUPPORT_TOLERANCE_M) {
                    best = Some((z_at_c, DVec3::new(cx, cy, z_at_c), n));
                }
            }
        }
    }
    best.map(|(_, pivot, normal)| SupportPlane { pivot, normal })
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
}
