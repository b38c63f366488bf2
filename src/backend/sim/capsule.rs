//! Capsules and segment distances: the body links, walls and the door leaf are all segments
//! with a radius. Top-view checks drop z (walls and the door are taller than the robot);
//! self-collision uses 3D.

use crate::math::DVec3;

/// A segment with a radius (a capsule).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Capsule {
    pub a: DVec3,
    pub b: DVec3,
    pub radius_m: f64,
}

impl Capsule {
    /// The same capsule projected on the ground plane (z = 0).
    pub fn top_view(&self) -> Capsule {
        Capsule {
            a: flat(self.a),
            b: flat(self.b),
            radius_m: self.radius_m,
        }
    }

    /// Signed clearance to another capsule (m): segment distance minus both radii; negative
    /// means overlap.
    pub fn clearance(&self, other: &Capsule) -> f64 {
        segment_distance(self.a, self.b, other.a, other.b) - self.radius_m - other.radius_m
    }
}

/// `p` with z = 0.
pub fn flat(p: DVec3) -> DVec3 {
    DVec3::new(p.x, p.y, 0.0)
}

/// Closest distance between segments `p1–q1` and `p2–q2` (Ericson, *Real-Time Collision
/// Detection*, 5.1.9), robust for degenerate (point) segments and parallel segments.
pub fn segment_distance(p1: DVec3, q1: DVec3, p2: DVec3, q2: DVec3) -> f64 {
    const EPS: f64 = 1e-18;
    let d1 = q1 - p1;
    let d2 = q2 - p2;
    let r = p1 - p2;
    let a = d1.dot(d1);
    let e = d2.dot(d2);
    let f = d2.dot(r);
    let (s, t);
    if a <= EPS && e <= EPS {
        return r.length();
    }
    if a <= EPS {
        s = 0.0;
        t = (f / e).clamp(0.0, 1.0);
    } else {
        let c = d1.dot(r);
        if e <= EPS {
            t = 0.0;
            s = (-c / a).clamp(0.0, 1.0);
        } else {
            let b = d1.dot(d2);
            let denom = a * e - b * b;
            let mut s0 = if denom > EPS {
                ((b * f - c * e) / denom).clamp(0.0, 1.0)
            } else {
                0.0
            };
            let mut t0 = (b * s0 + f) / e;
            if t0 < 0.0 {
                t0 = 0.0;
                s0 = (-c / a).clamp(0.0, 1.0);
            } else if t0 > 1.0 {
                t0 = 1.0;
                s0 = ((b - c) / a).clamp(0.0, 1.0);
            }
            s = s0;
            t = t0;
        }
    }
    ((p1 + d1 * s) - (p2 + d2 * t)).length()
}

/// Distance from point `p` to segment `a–b`.
pub fn point_segment_distance(p: DVec3, a: DVec3, b: DVec3) -> f64 {
    segment_distance(p, p, a, b)
}

#[cfg(test)]
mod tests {
    use super::*;

    fn v(x: f64, y: f64, z: f64) -> DVec3 {
        DVec3::new(x, y, z)
    }

    #[test]
    fn crossing_parallel_and_point_cases() {
        // Crossing in the plane.
        let d = segment_distance(v(-1., 0., 0.), v(1., 0., 0.), v(0., -1., 0.), v(0., 1., 0.));
        assert!(d.abs() < 1e-15);
        // Skew, 0.5 apart in z.
        let d = segment_distance(
            v(-1., 0., 0.),
            v(1., 0., 0.),
            v(0., -1., 0.5),
            v(0., 1., 0.5),
        );
        assert!((d - 0.5).abs() < 1e-15);
        // Parallel, offset.
        let d = segment_distance(
            v(0., 0., 0.),
            v(1., 0., 0.),
            v(0.5, 0.3, 0.),
            v(2., 0.3, 0.),
        );
        assert!((d - 0.3).abs() < 1e-15);
        // End to end.
        let d = segment_distance(v(0., 0., 0.), v(1., 0., 0.), v(2., 0., 0.), v(3., 0., 0.));
        assert!((d - 1.0).abs() < 1e-15);
        // Point to segment.
        let d = point_segment_distance(v(0.5, 2.0, 0.), v(0., 0., 0.), v(1., 0., 0.));
        assert!((d - 2.0).abs() < 1e-15);
    }

    #[test]
    fn capsule_clearance_subtracts_radii() {
        let a = Capsule {
            a: v(0., 0., 0.),
            b: v(1., 0., 0.),
            radius_m: 0.1,
        };
        let b = Capsule {
            a: v(0., 0.5, 3.),
            b: v(1., 0.5, 3.),
            radius_m: 0.2,
        };
        assert!((a.top_view().clearance(&b.top_view()) - 0.2).abs() < 1e-15);
        assert!(a.clearance(&b) > 2.0);
    }
}
