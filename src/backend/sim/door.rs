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
//! **Body contact.** The leaf cannot pass through the robot's links (capsules of
//! `body_radius_m`, top view). When the spring would close the leaf into the body, the door
//! comes to rest on it (θ is found by bisection at the touching angle, θ̇ = 0); when the body
//! moves into the leaf, the leaf is pushed to the nearest angle that clears the body. This is
//! the *intended* contact of phase 3 (Fig. 4(c)), not a collision. The forces of the door on
//! the robot are **not** modelled (as in the paper, Sec. 6): the robot's motion never depends
//! on the door.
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

use super::capsule::Capsule;
use super::world::DoorParams;
use crate::math::DVec3;

/// Why the hook lost the knob.
#[derive(Debug, Clone, Copy, PartialEq, Eq, serde::Serialize)]
#[serde(rename_all = "snake_case")]
pub enum KnobLoss {
    TooFast,
    OffArc,
    Separated,
}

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
}

/// Clearance (m) below which the leaf counts as resting on the body.
pub const CONTACT_CLEARANCE_M: f64 = 1e-3;

/// Search step (rad) for the nearest clear angle when the body has moved into the leaf.
const SEARCH_STEP_RAD: f64 = 0.5 * std::f64::consts::PI / 180.0;

impl Door {
    pub fn new(params: DoorParams) -> Door {
        Door {
            angle_rad: params.initial_opening_rad,
            params,
            rate_rad_s: 0.0,
            grip: None,
            contact: false,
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

    fn clearance(&self, angle_rad: f64, body: &[Capsule]) -> f64 {
        let leaf = self.leaf(angle_rad);
        body.iter()
            .map(|c| leaf.clearance(c))
            .fold(f64::INFINITY, f64::min)
    }

    /// One step of `dt_s`: spring, hook, then body contact. `body` holds the top-view link
    /// capsules, `hook_tip` the hook tip in the world.
    pub fn step(&mut self, dt_s: f64, hook_tip: DVec3, body: &[Capsule]) -> DoorStep {
        let p = &self.params;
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
        let mut contact = false;
        if !body.is_empty() && self.clearance(theta, body) < 0.0 {
            contact = true;
            if theta < prev && self.clearance(prev, body) >= 0.0 {
                theta = self.bisect(theta, prev, body);
            } else if let Some(t) = self.nearest_clear(theta, body) {
                theta = t;
            } else {
                out.leaf_blocked = true;
            }
            rate = 0.0;
        }
        if !body.is_empty() && self.clearance(theta, body) < CONTACT_CLEARANCE_M {
            contact = true;
        }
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

    /// The boundary between a penetrating angle `bad` and a clear angle `good`, on the clear
    /// side (48 halvings: far below a micro-radian).
    fn bisect(&self, mut bad: f64, mut good: f64, body: &[Capsule]) -> f64 {
        for _ in 0..48 {
            let mid = 0.5 * (bad + good);
            if self.clearance(mid, body) >= 0.0 {
                good = mid;
            } else {
                bad = mid;
            }
        }
        good
    }

    /// The clear angle nearest to the penetrating angle `theta` (upward first on ties).
    fn nearest_clear(&self, theta: f64, body: &[Capsule]) -> Option<f64> {
        let max = self.params.max_opening_rad;
        let steps = (max / SEARCH_STEP_RAD).ceil() as usize + 1;
        for i in 1..=steps {
            let delta = i as f64 * SEARCH_STEP_RAD;
            let up = (theta + delta).min(max);
            if self.clearance(up, body) >= 0.0 {
                return Some(self.bisect(theta, up, body));
            }
            let down = (theta - delta).max(0.0);
            if self.clearance(down, body) >= 0.0 {
                return Some(self.bisect(theta, down, body));
            }
        }
        None
    }
}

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
