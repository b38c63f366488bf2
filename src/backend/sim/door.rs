//! The self-closing door (Fig. 1, Sec. 2, Sec. 6) and the hook on the head.
//!
//! **Leaf.** A vertical slab on a vertical hinge, opening toward the outside (a pulling door).
//! Its opening angle θ (0 = closed, at most `max_opening_rad`) turns the leaf from the door
//! frame's `along` direction toward the outside: leaf direction
//! `d(θ) = along·cos θ − inside·sin θ`. In top view the leaf is a capsule from the hinge to
//! `hinge + width·d(θ)` with radius `thickness/2`.
//!
//! **Spring.** Damped second order with a preloaded spring:
//! `I θ̈ = −(F_c ρ_k + k θ) − c θ̇` for θ > 0, with `F_c` the closing force at the knob
//! (≈ 2.0 N, Sec. 6), `ρ_k` the knob's distance from the hinge, `k` the extra stiffness, `c`
//! the damper and `I` the leaf's inertia; integrated by semi-implicit Euler at the plant's step.
//! The frame is an inelastic stop: at θ = 0 the door stays closed (a latch-free door that does
//! not bounce). The opening stop at `max_opening_rad` is inelastic too.
//!
//! **Body contact.** The leaf is a solid: it cannot pass through the robot's links (capsules of
//! `body_radius_m`, top view) and moves continuously. For each link within its reach the angles
//! at which the leaf would overlap it form one interval `[a, b]` (the link is convex and does not
//! hold the hinge). A link lies on one side of the leaf and stays there: on the *closing side*
//! (`b ≤ θ`, between the leaf and the closed position) it holds the leaf at `θ ≥ b`, on the
//! *opening side* (`a ≥ θ`) at `θ ≤ a`. The spring and the hook give the free angle θ_f; the
//! leaf goes to θ_f clamped to what its links allow, so it comes to rest on a link the spring
//! closes it onto (θ̇ = 0) and is pushed by a link that moves into it, in the direction the
//! link moves. This is the *intended* contact of phase 3 (Fig. 4(c)), not a collision.
//!
//! **Collision through the leaf.** A link pushes the leaf only by moving into it. Where no clear
//! angle exists that way within the step — a link that has come out beyond the leaf on the other
//! side (it crossed it), a link at rest that the leaf was set into, links on both sides
//! squeezing the leaf, a link pushing it past a stop, a link covering the hinge — the leaf stays
//! where it was (it never jumps) and [`DoorStep::leaf_blocked`] is set; the overlap is recorded
//! as a collision (`contact.rs`). How far a step can turn the leaf is bounded by the body's
//! motion (docs/simulator.md, "Physical bound of a step"; checked by the tests). The forces of
//! the door on the robot are **not** modelled (as in the paper, Sec. 6): the robot's motion
//! never depends on the door.
//!
//! **Hook.** The hook engages when its tip comes within `capture_distance_m` of the knob. While
//! engaged, the hook's polar angle about the hinge (plus the offset it had when it engaged)
//! gives the angle θ_h the hook holds the door at. The hook pulls but cannot push:
//! θ = max(θ_spring, θ_h). It loses the knob (and the spring takes over) when
//! - it would drive the door open faster than `max_angular_speed_rad_s` (*too fast*);
//! - its tip strays more than `capture_distance_m` from the knob's arc, radially or vertically
//!   (*off the arc*);
//! - it moves toward closing faster than the spring closes the door, so that the knob is left
//!   more than `capture_distance_m` behind along the arc (*separated*).

use super::capsule::{flat, point_segment_distance, Capsule};
use super::world::DoorParams;
pub use crate::backend::truth::KnobLoss;
use crate::math::DVec3;

/// What the door did in one step.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub struct DoorStep {
    pub engaged: bool,
    pub lost: Option<KnobLoss>,
    /// The leaf overlaps the body and no clear angle exists (a collision through the leaf).
    pub leaf_blocked: bool,
}

#[derive(Debug, Clone, Copy, PartialEq)]
struct Grip {
    offset_rad: f64,
}

/// The door's state.
#[derive(Debug, Clone, PartialEq)]
pub struct Door {
    params: DoorParams,
    angle_rad: f64,
    rate_rad_s: f64,
    grip: Option<Grip>,
    contact: bool,
    /// The side of the leaf each link (by index in `body`) lies on; `None` while out of reach.
    sides: Vec<Option<Side>>,
    /// The body of the previous step (top view), for the push bound.
    prev_body: Vec<Capsule>,
    /// [`Door::blocked_interval`] of every link of `prev_body`: a link that has not moved since
    /// keeps it (it depends on the link and the door's fixed geometry only).
    intervals: Vec<Option<(f64, f64)>>,
}

/// The side of the leaf a link lies on.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
enum Side {
    /// Between the leaf and its closed position (smaller angles): the link holds the leaf open.
    Closing,
    /// Beyond the leaf (larger angles): the link holds the leaf closed.
    Opening,
}

/// Clearance (m) below which the leaf counts as resting on the body.
pub const CONTACT_CLEARANCE_M: f64 = 1e-3;

/// Angular resolution (rad) of the leaf's contact angles: the bisection finds them far closer
/// (≈1e-14 rad), so a link at rest whose contact angle is within this of the leaf's does not
/// push it.
const ANGLE_RESOLUTION_RAD: f64 = 1e-9;

impl Door {
    pub fn new(params: DoorParams) -> Door {
        Door {
            angle_rad: params.initial_opening_rad,
            params,
            rate_rad_s: 0.0,
            grip: None,
            contact: false,
            sides: Vec::new(),
            prev_body: Vec::new(),
            intervals: Vec::new(),
        }
    }

    pub fn params(&self) -> &DoorParams {
        &self.params
    }
    pub fn angle_rad(&self) -> f64 {
        self.angle_rad
    }
    pub fn engaged(&self) -> bool {
        self.grip.is_some()
    }
    pub fn contact(&self) -> bool {
        self.contact
    }

    /// Sets the opening angle (released, at rest): for tests and scenario set-up.
    pub fn set_angle(&mut self, angle_rad: f64) {
        self.angle_rad = angle_rad.clamp(0.0, self.params.max_opening_rad);
        self.rate_rad_s = 0.0;
        self.grip = None;
        self.sides.clear();
    }

    /// Is the door closed (θ = 0 on the stop, to 1e-9 rad)?
    pub fn closed(&self) -> bool {
        self.angle_rad <= 1e-9
    }

    /// Unit direction of the leaf at opening θ.
    pub fn leaf_direction(&self, angle_rad: f64) -> DVec3 {
        let f = &self.params.frame;
        angle_rad.cos() * f.along - angle_rad.sin() * f.inside
    }

    /// Top-view capsule of the leaf at opening θ.
    pub fn leaf(&self, angle_rad: f64) -> Capsule {
        let h = self.params.frame.hinge;
        Capsule {
            a: h,
            b: h + self.params.width_m * self.leaf_direction(angle_rad),
            radius_m: 0.5 * self.params.thickness_m,
        }
    }

    /// The knob's position (world) at opening θ.
    pub fn knob(&self, angle_rad: f64) -> DVec3 {
        let f = &self.params.frame;
        let d = self.leaf_direction(angle_rad);
        let out = -angle_rad.cos() * f.inside - angle_rad.sin() * f.along;
        let standoff = self.params.knob_standoff_m + 0.5 * self.params.thickness_m;
        let p = f.hinge + self.params.knob_distance_m * d + standoff * out;
        DVec3::new(p.x, p.y, self.params.knob_height_m)
    }

    /// Radius of the knob's arc about the hinge (m).
    fn knob_radius_m(&self) -> f64 {
        let s = self.params.knob_standoff_m + 0.5 * self.params.thickness_m;
        self.params.knob_distance_m.hypot(s)
    }

    /// Polar angle (in the opening sense, 0 = along) and radius of a point about the hinge.
    fn polar(&self, p: DVec3) -> (f64, f64) {
        let f = &self.params.frame;
        let d = p - f.hinge;
        let u = d.dot(f.along);
        let w = -d.dot(f.inside);
        (w.atan2(u), u.hypot(w))
    }

    /// Whether some link of `body` is within [`CONTACT_CLEARANCE_M`] of the leaf at `angle_rad`.
    fn touches(&self, angle_rad: f64, body: &[Capsule]) -> bool {
        let leaf = self.leaf(angle_rad);
        body.iter().any(|c| leaf.clearance(c) < CONTACT_CLEARANCE_M)
    }

    /// One step of `dt_s`: spring, hook, then body contact. `body` holds the top-view link
    /// capsules, `hook_tip` the hook tip in the world.
    pub fn step(&mut self, dt_s: f64, hook_tip: DVec3, body: &[Capsule]) -> DoorStep {
        let p = self.params.clone();
        let p = &p;
        let mut out = DoorStep::default();
        let prev = self.angle_rad;
        // Spring and damper (semi-implicit Euler), inelastic stops.
        let mut rate = self.rate_rad_s;
        let mut theta_s = prev;
        if prev > 0.0 || rate > 0.0 {
            let torque = -(p.closing_force_n * p.knob_distance_m + p.stiffness_n_m_per_rad * prev)
                - p.damping_n_m_s_per_rad * rate;
            rate += dt_s * torque / p.inertia_kg_m2;
            theta_s = prev + dt_s * rate;
            if theta_s <= 0.0 {
                theta_s = 0.0;
                rate = 0.0;
            }
        }
        if theta_s >= p.max_opening_rad {
            theta_s = p.max_opening_rad;
            rate = 0.0;
        }
        let mut theta = theta_s;
        // Hook.
        let (phi, rho) = self.polar(hook_tip);
        if let Some(grip) = self.grip {
            let theta_h = phi + grip.offset_rad;
            let off_arc = (rho - self.knob_radius_m()).hypot(hook_tip.z - p.knob_height_m);
            if off_arc > p.capture_distance_m {
                out.lost = Some(KnobLoss::OffArc);
            } else if theta_h > theta_s {
                if (theta_h - prev) / dt_s > p.max_angular_speed_rad_s {
                    out.lost = Some(KnobLoss::TooFast);
                } else {
                    theta = theta_h.min(p.max_opening_rad);
                    rate = (theta - prev) / dt_s;
                }
            } else if self.knob_radius_m() * (theta_s - theta_h) > p.capture_distance_m {
                out.lost = Some(KnobLoss::Separated);
            }
            if out.lost.is_some() {
                self.grip = None;
            }
        }
        // Body contact.
        let clamped = self.body_contact(prev, theta, body, &mut out);
        if clamped != theta {
            theta = clamped;
            rate = 0.0;
        }
        let contact = self.touches(theta, body);
        self.angle_rad = theta;
        self.rate_rad_s = rate;
        self.contact = contact;
        // Engagement (after the door has moved, against the knob's new position).
        if self.grip.is_none()
            && out.lost.is_none()
            && hook_tip.distance(self.knob(theta)) < p.capture_distance_m
        {
            self.grip = Some(Grip {
                offset_rad: theta - phi,
            });
        }
        out.engaged = self.grip.is_some();
        out
    }

    /// The free angle `theta_free` (spring and hook, from `prev`) limited by the links of
    /// `body`: each holds the leaf on its side. Sets `out.leaf_blocked` (and keeps the leaf at
    /// `prev`) where no clear angle exists within the step.
    fn body_contact(
        &mut self,
        prev: f64,
        theta_free: f64,
        body: &[Capsule],
        out: &mut DoorStep,
    ) -> f64 {
        if self.sides.len() != body.len() {
            self.sides.clear();
            self.sides.resize(body.len(), None);
        }
        // `intervals` always has the length of `prev_body` (both are set for every step's body).
        let have_prev = self.prev_body.len() == body.len();
        if !have_prev {
            self.intervals.clear();
            self.intervals.resize(body.len(), None);
        }
        for (i, link) in body.iter().enumerate() {
            if !have_prev || self.prev_body[i] != *link {
                let hint = self.intervals[i].filter(|(a, b)| a.is_finite() && b.is_finite());
                self.intervals[i] = self.blocked_interval(link, hint);
            }
        }
        let (mut lo, mut hi) = (0.0, self.params.max_opening_rad);
        let up = (theta_free - prev).max(0.0) + ANGLE_RESOLUTION_RAD;
        let down = (prev - theta_free).max(0.0) + ANGLE_RESOLUTION_RAD;
        let mut blocked = false;
        for (i, link) in body.iter().enumerate() {
            let Some((a, b)) = self.intervals[i] else {
                self.sides[i] = None;
                continue;
            };
            if !(a.is_finite() && b.is_finite()) {
                // The link covers the hinge: the leaf overlaps it at every angle.
                blocked = true;
                continue;
            }
            let side = self.sides[i].unwrap_or(if b <= prev {
                Side::Closing
            } else if a >= prev || 0.5 * (a + b) >= prev {
                Side::Opening
            } else {
                Side::Closing
            });
            self.sides[i] = Some(side);
            // A link pushes the leaf only by moving into it; one that has come out beyond it
            // on the other side has crossed it (clearing it would be a jump).
            let moved = have_prev && self.prev_body[i] != *link;
            match side {
                Side::Closing if b - prev <= up || (moved && a <= prev) => lo = f64::max(lo, b),
                Side::Opening if prev - a <= down || (moved && b >= prev) => hi = f64::min(hi, a),
                _ => blocked = true,
            }
        }
        let theta = if blocked || lo > hi {
            out.leaf_blocked = true;
            prev
        } else {
            theta_free.clamp(lo, hi)
        };
        // A link the leaf is clear of lies on the side it is on now (a link still overlapping
        // keeps the side it came from).
        for (i, interval) in self.intervals.iter().enumerate() {
            if let Some((a, b)) = interval.filter(|(a, _)| a.is_finite()) {
                if b <= theta {
                    self.sides[i] = Some(Side::Closing);
                } else if a >= theta {
                    self.sides[i] = Some(Side::Opening);
                }
            }
        }
        self.prev_body.clear();
        self.prev_body.extend_from_slice(body);
        theta
    }

    /// The angles `[a, b]` (rad, opening sense, within π of the middle of the opening range) at
    /// which the leaf overlaps `link`, to the clear side of each end by less than a
    /// micro-radian; `None` if the leaf cannot reach it, `(−∞, ∞)` if the link covers the
    /// hinge.
    ///
    /// The leaf at θ overlaps the link when its axis meets `K`, the link's axis grown by both
    /// radii, within the leaf's width of the hinge: when the ray from the hinge at θ meets the
    /// convex set `K ∩ disk(hinge, width)`. Seen from the hinge (outside `K`) a convex set fills
    /// one interval of directions narrower than π, which holds the direction `φ` of the link's
    /// point nearest the hinge; both ends are found by bisection within `φ ± π`. `hint`, the
    /// interval of the link a step earlier, only makes the bisection cheaper ([`Door::boundary`]).
    fn blocked_interval(&self, link: &Capsule, hint: Option<(f64, f64)>) -> Option<(f64, f64)> {
        let h = flat(self.params.frame.hinge);
        let (a, b) = (flat(link.a), flat(link.b));
        let reach = link.radius_m + 0.5 * self.params.thickness_m;
        let d = point_segment_distance(h, a, b);
        if d >= self.params.width_m + reach {
            return None;
        }
        if d <= reach {
            return Some((f64::NEG_INFINITY, f64::INFINITY));
        }
        let ab = b - a;
        let t = if ab.length_squared() > 0.0 {
            ((h - a).dot(ab) / ab.length_squared()).clamp(0.0, 1.0)
        } else {
            0.0
        };
        let (mut phi, _) = self.polar(a + t * ab);
        let middle = 0.5 * self.params.max_opening_rad;
        let tau = std::f64::consts::TAU;
        while phi > middle + std::f64::consts::PI {
            phi -= tau;
        }
        while phi <= middle - std::f64::consts::PI {
            phi += tau;
        }
        let pi = std::f64::consts::PI;
        let lower = self.boundary(phi, phi - pi, link, hint.map(|h| h.0));
        let upper = self.boundary(phi, phi + pi, link, hint.map(|h| h.1));
        Some((lower, upper))
    }

    /// The boundary between an overlapping angle `bad` and a clear angle `good` of the leaf
    /// against one link, on the clear side (48 halvings of at most π: ≈1e-14 rad).
    ///
    /// With a `hint` near the boundary the halvings are the same but most need no clearance:
    /// [`Door::bracket`] finds angles `x_bad`, `x_good` on either side of the boundary, closer
    /// than [`BRACKET_HALF_WIDTH_RAD`] to it; the angles of the leaf overlapping the link form
    /// one interval holding `bad` (see [`Door::blocked_interval`]), so every angle from `bad` to
    /// `x_bad` overlaps and every angle from `x_good` to `good` is clear, and only the halvings
    /// between them are evaluated. The result is the bisection's, bit for bit.
    fn boundary(&self, mut bad: f64, mut good: f64, link: &Capsule, hint: Option<f64>) -> f64 {
        let clear = |theta: f64| self.leaf(theta).clearance(link) >= 0.0;
        let dir = good - bad;
        let bracket = hint.and_then(|h| self.bracket(bad, good, h, link));
        for _ in 0..48 {
            let mid = 0.5 * (bad + good);
            let is_clear = match bracket {
                Some((x_bad, _)) if (mid - x_bad) * dir <= 0.0 => false,
                Some((_, x_good)) if (mid - x_good) * dir >= 0.0 => true,
                _ => clear(mid),
            };
            if is_clear {
                good = mid;
            } else {
                bad = mid;
            }
        }
        good
    }

    /// Angles `(x_bad, x_good)` strictly between `bad` and `good`, the first overlapping the
    /// link and the second clear of it, [`BRACKET_HALF_WIDTH_RAD`] either side of the boundary
    /// as found by the secant method from `hint`; `None` where the secant leaves the range or
    /// the two angles do not check out (the caller then bisects the whole range).
    fn bracket(&self, bad: f64, good: f64, hint: f64, link: &Capsule) -> Option<(f64, f64)> {
        let clearance = |theta: f64| self.leaf(theta).clearance(link);
        let dir = (good - bad).signum();
        let within = |theta: f64| (theta - bad) * dir > 0.0 && (good - theta) * dir > 0.0;
        let (mut t0, mut t1) = (hint, hint + SECANT_FIRST_STEP_RAD * dir);
        if !(within(t0) && within(t1)) {
            return None;
        }
        let (mut c0, mut c1) = (clearance(t0), clearance(t1));
        for _ in 0..SECANT_MAX_STEPS {
            let t2 = t1 - c1 * (t1 - t0) / (c1 - c0);
            if !within(t2) {
                return None;
            }
            (t0, c0) = (t1, c1);
            t1 = t2;
            if (t1 - t0).abs() < SECANT_DONE_RAD {
                break;
            }
            c1 = clearance(t1);
        }
        let (x_bad, x_good) = (
            t1 - BRACKET_HALF_WIDTH_RAD * dir,
            t1 + BRACKET_HALF_WIDTH_RAD * dir,
        );
        (within(x_bad) && within(x_good) && clearance(x_bad) < 0.0 && clearance(x_good) >= 0.0)
            .then_some((x_bad, x_good))
    }
}

/// Half the width (rad) of the bracket [`Door::bracket`] puts about a boundary: far above the
/// rounding of the boundary angle (a clearance rounds at about 1e-16 m, on a lever of
/// centimetres: 1e-14 rad), so that no bisection angle outside it is near enough to the boundary
/// for rounding to decide its side.
const BRACKET_HALF_WIDTH_RAD: f64 = 1e-9;
/// The secant's first step from the hint (rad), and the step below which it stops.
const SECANT_FIRST_STEP_RAD: f64 = 1e-6;
const SECANT_DONE_RAD: f64 = 1e-11;
/// Secant steps at most: from a hint a step old it converges in three or four.
const SECANT_MAX_STEPS: usize = 8;

#[cfg(test)]
mod tests {
    use super::*;
    use crate::backend::sim::world::World;

    fn door() -> Door {
        let w = World::load(&crate::backend::sim::world::tests::paper_door_path()).unwrap();
        Door::new(w.door.unwrap())
    }

    const FAR: DVec3 = DVec3::new(5.0, 5.0, 0.0);

    fn run(d: &mut Door, seconds: f64, hook: DVec3, body: &[Capsule]) -> Vec<DoorStep> {
        (0..(seconds / 0.01).round() as usize)
            .map(|_| d.step(0.01, hook, body))
            .collect()
    }

    #[test]
    fn a_hinted_blocked_interval_is_the_bisection_bit_for_bit() {
        let d = door();
        let mut bracketed = 0;
        let mut links = 0;
        for r in [0.12, 0.25, 0.38, 0.5] {
            for alpha_deg in [5.0f64, 30.0, 60.0, 95.0] {
                for heading_deg in [0.0f64, 50.0, 120.0] {
                    let (alpha, heading) = (alpha_deg.to_radians(), heading_deg.to_radians());
                    let centre = DVec3::new(r * alpha.sin(), r * alpha.cos(), 0.0);
                    let half = 0.03 * DVec3::new(heading.cos(), heading.sin(), 0.0);
                    let link = |shift: DVec3| Capsule {
                        a: centre - half + shift,
                        b: centre + half + shift,
                        radius_m: 0.045,
                    };
                    let Some(before) = d.blocked_interval(&link(DVec3::ZERO), None) else {
                        continue;
                    };
                    links += 1;
                    for shift in [DVec3::new(4e-4, -2e-4, 0.0), DVec3::new(-1e-3, 1.5e-3, 0.0)] {
                        let moved = link(shift);
                        let plain = d.blocked_interval(&moved, None);
                        assert_eq!(d.blocked_interval(&moved, Some(before)), plain);
                        let Some((a, b)) = plain else { continue };
                        let pi = std::f64::consts::PI;
                        if d.bracket(a + 1.0, a - pi, before.0, &moved).is_some()
                            || d.bracket(b - 1.0, b + pi, before.1, &moved).is_some()
                        {
                            bracketed += 1;
                        }
                    }
                }
            }
        }
        // The shortcut is taken, not only the fallback.
        assert!(
            links >= 20 && bracketed >= links,
            "{links} links, {bracketed} bracketed"
        );
    }

    fn body_along_x(y: f64) -> Vec<Capsule> {
        vec![Capsule {
            a: DVec3::new(-1.0, y, 0.0),
            b: DVec3::new(1.5, y, 0.0),
            radius_m: 0.045,
        }]
    }

    #[test]
    fn released_at_sixty_degrees_it_closes() {
        let mut d = door();
        d.set_angle(60f64.to_radians());
        run(&mut d, 0.5, FAR, &[]);
        assert!(d.angle_rad() < 60f64.to_radians() && d.angle_rad() > 0.0);
        run(&mut d, 5.0, FAR, &[]);
        assert!(d.closed(), "angle {}", d.angle_rad());
        // Closing time of the shipped door from 60° (documented in docs/simulator.md).
        let mut d = door();
        d.set_angle(60f64.to_radians());
        let mut t = 0.0;
        while !d.closed() && t < 10.0 {
            d.step(0.01, FAR, &[]);
            t += 0.01;
        }
        eprintln!("door closes from 60° in {t:.2} s");
        assert!((1.0..2.0).contains(&t), "closes in {t} s");
    }

    #[test]
    fn rests_on_a_body_and_follows_it() {
        let mut d = door();
        d.set_angle(60f64.to_radians());
        let body = body_along_x(0.3);
        run(&mut d, 3.0, FAR, &body);
        assert!(d.contact());
        let rest = d.angle_rad();
        // The leaf closes onto the body from the open side: width·cos θ = 0.3 − 0.045 − 0.01.
        let expected = ((0.3 - 0.045 - 0.01) / 0.47f64).acos();
        assert!((rest - expected).abs() < 1e-6, "{rest} vs {expected}");
        // The body slides toward the hinge (y decreasing): it pushes the leaf further open...
        for k in 1..=20 {
            let body = body_along_x(0.3 - 0.005 * k as f64);
            run(&mut d, 0.05, FAR, &body);
            assert!(d.contact(), "lost contact at step {k}");
        }
        assert!(d.angle_rad() > rest);
        // ... and as it slides away from the hinge (y increasing) the spring closes the leaf
        // after it, still resting on it.
        let before = d.angle_rad();
        for k in 1..=10 {
            let body = body_along_x(0.2 + 0.005 * k as f64);
            run(&mut d, 0.3, FAR, &body);
            assert!(d.contact());
        }
        assert!(d.angle_rad() < before);
    }

    /// A disk (a link of zero length, body radius) at polar angle `phi_rad` (opening sense)
    /// and distance `rho_m` from the hinge.
    fn disk(d: &Door, phi_rad: f64, rho_m: f64) -> Capsule {
        let f = &d.params().frame;
        let p = f.hinge + rho_m * (phi_rad.cos() * f.along - phi_rad.sin() * f.inside);
        Capsule {
            a: p,
            b: p,
            radius_m: 0.045,
        }
    }

    /// Independent geometry of the leaf at θ against a disk: (clearance in m, the side of the
    /// leaf the disk's centre is on: +1 beyond it, −1 between it and the frame).
    fn leaf_vs_disk(d: &Door, theta: f64, c: &Capsule) -> (f64, f64) {
        let p = d.params();
        let f = &p.frame;
        let dir = theta.cos() * f.along - theta.sin() * f.inside;
        let out = -theta.sin() * f.along - theta.cos() * f.inside;
        let rel = c.a - f.hinge;
        let s = rel.dot(dir).clamp(0.0, p.width_m);
        let dist = (rel - s * dir).length();
        (
            dist - c.radius_m - 0.5 * p.thickness_m,
            rel.dot(out).signum(),
        )
    }

    /// The physical bound of one step's change of the door angle (docs/simulator.md): the
    /// free door's largest speed (the spring's `(F_c ρ_k + k θ_max)/c` from rest, or the hook's
    /// limit) times the step, plus what a disk moving by `delta_m` at `rho_m` from the hinge can
    /// push: `delta/(rho − delta − r − r_leaf)`.
    fn step_bound(d: &Door, dt_s: f64, delta_m: f64, rho_m: f64) -> f64 {
        let p = d.params();
        let spring = (p.closing_force_n * p.knob_distance_m
            + p.stiffness_n_m_per_rad * p.max_opening_rad)
            / p.damping_n_m_s_per_rad;
        let free = spring.max(p.max_angular_speed_rad_s);
        dt_s * free + delta_m / (rho_m - delta_m - 0.045 - 0.5 * p.thickness_m)
    }

    /// Sweeps a disk at 0.35 m from the hinge from `from_deg` to `to_deg` at `rate_rad_s`,
    /// checking every step: the leaf clear of it, on the side it started, within the bound.
    /// Returns the last polar angle of the disk.
    fn sweep(d: &mut Door, from_deg: f64, to_deg: f64, rate_rad_s: f64) -> f64 {
        let rho = 0.35;
        let (from, to) = (from_deg.to_radians(), to_deg.to_radians());
        let dt = 0.01;
        let side = leaf_vs_disk(d, d.angle_rad(), &disk(d, from, rho)).1;
        let n = (((to - from).abs() / (rate_rad_s * dt)).ceil() as usize).max(1);
        let mut phi = from;
        for k in 0..=n {
            let next = from + (to - from) * k as f64 / n as f64;
            let delta = (disk(d, next, rho).a - disk(d, phi, rho).a).length();
            phi = next;
            let before = d.angle_rad();
            let s = d.step(dt, FAR, &[disk(d, phi, rho)]);
            let (clear, now) = leaf_vs_disk(d, d.angle_rad(), &disk(d, phi, rho));
            assert!(!s.leaf_blocked, "blocked at {:.2}°", phi.to_degrees());
            assert!(
                clear >= -1e-9,
                "overlap {clear} at {:.2}°",
                phi.to_degrees()
            );
            assert_eq!(
                now,
                side,
                "the leaf passed the disk at {:.2}°",
                phi.to_degrees()
            );
            let change = (d.angle_rad() - before).abs();
            assert!(
                change <= step_bound(d, dt, delta, rho),
                "step of {change} rad at {:.2}°",
                phi.to_degrees()
            );
        }
        phi
    }

    #[test]
    fn a_body_sweeping_in_from_the_inside_pushes_the_leaf_open_continuously() {
        let mut d = door();
        d.set_angle(45f64.to_radians());
        // The spring closes the leaf onto a disk at 20°, then the disk turns open at 1 rad/s.
        let phi = sweep(&mut d, 20.0, 20.0, 1.0);
        let at_rest = disk(&d, phi, 0.35);
        run(&mut d, 2.0, FAR, &[at_rest]);
        let rest = d.angle_rad();
        let phi = sweep(&mut d, 20.0, 60.0, 1.0);
        // Held open by the disk: the leaf's axis passes the disk's centre at r + r_leaf.
        let touching = phi + (0.055f64 / 0.35).asin();
        assert!(
            (d.angle_rad() - touching).abs() < 1e-6,
            "{} vs {touching}",
            d.angle_rad()
        );
        assert!(d.angle_rad() > rest && d.contact());
    }

    #[test]
    fn a_body_sweeping_in_from_the_outside_pushes_the_leaf_closed_continuously() {
        let mut d = door();
        d.set_angle(60f64.to_radians());
        // From 80° toward closing at 3 rad/s, faster than the spring closes the leaf
        // (≤ 1.22 rad/s): the disk catches up with it and pushes it shut ahead of it.
        let phi = sweep(&mut d, 80.0, 25.0, 3.0);
        let touching = phi - (0.055f64 / 0.35).asin();
        assert!(
            (d.angle_rad() - touching).abs() < 1e-6,
            "{} vs {touching}",
            d.angle_rad()
        );
        assert!(d.contact());
    }

    #[test]
    fn a_body_that_would_need_a_jump_blocks_the_leaf_instead() {
        // The leaf is set (scenario set-up) onto a disk at rest: no motion of the body can
        // push it clear, so clearing it would be a jump. It stays, and the step reports the
        // leaf blocked (a collision in the simulator).
        let mut d = door();
        let still = disk(&d, 40f64.to_radians(), 0.35);
        run(&mut d, 0.1, FAR, &[still]);
        d.set_angle(38f64.to_radians());
        for _ in 0..10 {
            let s = d.step(0.01, FAR, &[still]);
            assert!(s.leaf_blocked);
            assert_eq!(d.angle_rad(), 38f64.to_radians());
        }

        // Squeezed: the leaf rests on a disk at 20°; a second disk comes from 60° toward
        // closing. The leaf cannot pass either: blocked, never below the first disk's contact
        // or beyond the second.
        let mut d = door();
        d.set_angle(45f64.to_radians());
        let inner = disk(&d, 20f64.to_radians(), 0.35);
        run(&mut d, 2.0, FAR, &[inner]);
        let rest = d.angle_rad();
        let mut blocked = false;
        // The outer disk's contact angle reaches the leaf at 38.1°; it stops at 34°, still
        // beyond the leaf.
        for k in 0..=26 {
            let outer = disk(&d, (60.0 - k as f64).to_radians(), 0.35);
            let s = d.step(0.01, FAR, &[inner, outer]);
            blocked |= s.leaf_blocked;
            assert_eq!(d.angle_rad(), rest, "the leaf moved through a disk");
            assert_eq!(leaf_vs_disk(&d, d.angle_rad(), &outer).1, 1.0);
        }
        assert!(blocked);
    }

    /// Hook tip on the knob's arc at door angle θ (the knob itself).
    fn hook_at(d: &Door, theta: f64) -> DVec3 {
        d.knob(theta)
    }

    #[test]
    fn hook_pulls_the_door_open() {
        let mut d = door();
        let steps = d.step(0.01, hook_at(&d, 0.0), &[]);
        assert!(steps.engaged);
        // Pull at 0.5 rad/s to 60°.
        let target = 60f64.to_radians();
        let mut theta = 0.0;
        while theta < target {
            theta = (theta + 0.005).min(target);
            let s = d.step(0.01, hook_at(&d, theta), &[]);
            assert!(s.engaged && s.lost.is_none());
        }
        // The leaf's momentum may carry it a little past the hook (the hook does not push).
        assert!((d.angle_rad() - target).abs() < 0.01, "{}", d.angle_rad());
        // Holding still, the spring does not close it past the hook.
        let hold = hook_at(&d, target);
        run(&mut d, 1.0, hold, &[]);
        assert!((d.angle_rad() - target).abs() < 1e-9, "{}", d.angle_rad());
        assert!(d.engaged());
    }

    #[test]
    fn hook_does_not_push_and_loses_the_knob_when_too_fast_or_off_the_arc() {
        // Does not push: from 60°, the hook moves toward closing at 3 rad/s; the door only
        // follows at the spring's pace, falls behind, and the knob is lost ("separated").
        let mut d = door();
        d.step(0.01, hook_at(&d, 0.0), &[]);
        let mut theta = 0.0;
        while theta < 1.0 {
            theta += 0.005;
            d.step(0.01, hook_at(&d, theta), &[]);
        }
        let mut lost = None;
        for _ in 0..30 {
            theta -= 0.03;
            let s = d.step(0.01, hook_at(&d, theta), &[]);
            assert!(d.angle_rad() >= theta - 1e-12, "door ahead of the hook");
            lost = lost.or(s.lost);
        }
        assert_eq!(lost, Some(KnobLoss::Separated));
        // A free hook does not move the door either: it closes on its own.
        run(&mut d, 5.0, FAR, &[]);
        assert!(d.closed());

        // Too fast: a jump of 0.1 rad in 10 ms is 10 rad/s.
        let mut d = door();
        d.step(0.01, hook_at(&d, 0.0), &[]);
        let s = d.step(0.01, hook_at(&d, 0.1), &[]);
        assert_eq!(s.lost, Some(KnobLoss::TooFast));
        assert!(d.angle_rad() < 1e-9);

        // Off the arc: lift the hook 5 cm.
        let mut d = door();
        d.step(0.01, hook_at(&d, 0.0), &[]);
        let s = d.step(0.01, hook_at(&d, 0.0) + DVec3::new(0.0, 0.0, 0.05), &[]);
        assert_eq!(s.lost, Some(KnobLoss::OffArc));
        assert!(!d.engaged());
    }
}
