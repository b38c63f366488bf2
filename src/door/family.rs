//! The family of doors the door-passing mission is measured on, drawn from a seed, and the
//! verdict on one run.
//!
//! Each parameter is drawn uniformly and independently ([`FamilyRanges::paper_kind`]): leaf
//! width 0.40–0.65 m, thickness 1–3 cm, knob 3–8 cm from the free edge at 0.20–0.30 m, standing
//! off 3–5 cm, closing force 1–4 N, stiffness and damping ×0.5–×2 of the paper door's, the hinge
//! on either side, and the robot placed by hand up to ±3 cm and ±3° off the assumed start. The
//! leaf's height (0.62 m) and mass (1.5 kg) are the paper door's. [`DoorSample::world_yaml`]
//! writes the world file (`docs/world-file.md`) of a sample.

use crate::backend::sim::rng::SplitMix64;
use crate::telemetry::record::Summary;

/// The ranges of the family (each `[low, high]`).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct FamilyRanges {
    pub width_m: [f64; 2],
    pub thickness_m: [f64; 2],
    pub knob_from_free_edge_m: [f64; 2],
    pub knob_height_m: [f64; 2],
    pub standoff_m: [f64; 2],
    pub closing_force_n: [f64; 2],
    /// Factor on the paper door's stiffness (0.2 N·m/rad) and damping (1.0 N·m·s/rad).
    pub stiffness_factor: [f64; 2],
    pub damping_factor: [f64; 2],
    /// Largest placement error in each horizontal direction (m) and in yaw (rad).
    pub placement_xy_m: f64,
    pub placement_yaw_rad: f64,
}

impl FamilyRanges {
    /// The doors of the paper's kind the door mission is meant to pass.
    pub fn paper_kind() -> FamilyRanges {
        FamilyRanges {
            width_m: [0.40, 0.65],
            thickness_m: [0.01, 0.03],
            knob_from_free_edge_m: [0.03, 0.08],
            knob_height_m: [0.20, 0.30],
            standoff_m: [0.03, 0.05],
            closing_force_n: [1.0, 4.0],
            stiffness_factor: [0.5, 2.0],
            damping_factor: [0.5, 2.0],
            placement_xy_m: 0.03,
            placement_yaw_rad: 3f64.to_radians(),
        }
    }
}

/// One door of the family with the robot's placement error.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct DoorSample {
    pub width_m: f64,
    pub thickness_m: f64,
    pub knob_from_free_edge_m: f64,
    pub knob_height_m: f64,
    pub standoff_m: f64,
    pub closing_force_n: f64,
    pub stiffness_n_m_per_rad: f64,
    pub damping_n_m_s_per_rad: f64,
    /// Hinge on the right seen from outside: the mirror image of the paper's door.
    pub mirrored: bool,
    pub placement_dx_m: f64,
    pub placement_dy_m: f64,
    pub placement_yaw_rad: f64,
}

/// Paper door: stiffness (N·m/rad), damping (N·m·s/rad), leaf height (m) and mass (kg).
const PAPER_STIFFNESS: f64 = 0.2;
const PAPER_DAMPING: f64 = 1.0;
const LEAF_HEIGHT_M: f64 = 0.62;
const LEAF_MASS_KG: f64 = 1.5;
/// Gap between the leaf and each jamb's wall end (m), and the wall thickness (m).
const JAMB_GAP_M: f64 = 0.03;
const WALL_THICKNESS_M: f64 = 0.04;

impl DoorSample {
    /// Door `index` of the family drawn from `seed` (independent of the other indices).
    pub fn draw(ranges: &FamilyRanges, seed: u64, index: u64) -> DoorSample {
        let mut rng = SplitMix64::new(seed ^ index.wrapping_mul(0xA24B_AED4_963E_E407));
        let mut u = |r: [f64; 2]| r[0] + (r[1] - r[0]) * rng.next_open01();
        let width_m = u(ranges.width_m);
        let thickness_m = u(ranges.thickness_m);
        let knob_from_free_edge_m = u(ranges.knob_from_free_edge_m);
        let knob_height_m = u(ranges.knob_height_m);
        let standoff_m = u(ranges.standoff_m);
        let closing_force_n = u(ranges.closing_force_n);
        let stiffness_n_m_per_rad = PAPER_STIFFNESS * u(ranges.stiffness_factor);
        let damping_n_m_s_per_rad = PAPER_DAMPING * u(ranges.damping_factor);
        let mirrored = u([0.0, 1.0]) < 0.5;
        let xy = ranges.placement_xy_m;
        let yaw = ranges.placement_yaw_rad;
        DoorSample {
            width_m,
            thickness_m,
            knob_from_free_edge_m,
            knob_height_m,
            standoff_m,
            closing_force_n,
            stiffness_n_m_per_rad,
            damping_n_m_s_per_rad,
            mirrored,
            placement_dx_m: u([-xy, xy]),
            placement_dy_m: u([-xy, xy]),
            placement_yaw_rad: u([-yaw, yaw]),
        }
    }

    /// One line describing the sample.
    pub fn describe(&self) -> String {
        format!(
            "w {:.3} t {:.3} knob {:.3} from edge at {:.3} standoff {:.3} F {:.2} N k {:.3} c {:.3} {} placed {:+.3} {:+.3} m {:+.2}°",
            self.width_m,
            self.thickness_m,
            self.knob_from_free_edge_m,
            self.knob_height_m,
            self.standoff_m,
            self.closing_force_n,
            self.stiffness_n_m_per_rad,
            self.damping_n_m_s_per_rad,
            if self.mirrored { "mirrored" } else { "as the paper's" },
            self.placement_dx_m,
            self.placement_dy_m,
            self.placement_yaw_rad.to_degrees()
        )
    }

    /// The world file of the sample: the wall along world y at x = 0, inside x < 0, the robot
    /// outside; the paper's door has its hinge at the origin and its leaf along +y, the mirrored
    /// one its hinge at `y = width + gap` and its leaf along −y, so that both doorways span
    /// about the same part of the wall.
    pub fn world_yaml(&self, name: &str) -> String {
        let w = self.width_m;
        let (hinge_y, dir, hinge_wall, latch_wall) = if self.mirrored {
            let h = w + JAMB_GAP_M;
            (h, -1.0, [h + JAMB_GAP_M, 4.0], [-4.0, h - w - JAMB_GAP_M])
        } else {
            (0.0, 1.0, [-4.0, -JAMB_GAP_M], [w + JAMB_GAP_M, 4.0])
        };
        format!(
            "# A door of the paper's family: {desc}\n\
             name: {name}\n\
             walls:\n  \
               - {{ name: wall_hinge_side, from_m: [0.0, {h0}], to_m: [0.0, {h1}], thickness_m: {wt} }}\n  \
               - {{ name: wall_latch_side, from_m: [0.0, {l0}], to_m: [0.0, {l1}], thickness_m: {wt} }}\n\
             door:\n  \
               hinge_m: [0.0, {hinge_y}]\n  \
               closed_direction: [0.0, {dir:.1}]\n  \
               inside_normal: [-1.0, 0.0]\n  \
               width_m: {w}\n  \
               height_m: {height}\n  \
               thickness_m: {t}\n  \
               max_opening: {{ deg: 110 }}\n  \
               knob: {{ distance_from_hinge_m: {kd}, height_m: {kh}, standoff_m: {ks} }}\n  \
               spring: {{ closing_force_n: {f}, stiffness_n_m_per_rad: {k}, damping_n_m_s_per_rad: {c}, inertia_kg_m2: {i} }}\n  \
               hook: {{ capture_distance_m: 0.03, max_angular_speed_rad_s: 1.5 }}\n\
             placement_error: {{ xy_m: [{dx}, {dy}], yaw: {yaw} }}\n",
            desc = self.describe(),
            h0 = hinge_wall[0],
            h1 = hinge_wall[1],
            l0 = latch_wall[0],
            l1 = latch_wall[1],
            wt = WALL_THICKNESS_M,
            height = LEAF_HEIGHT_M,
            t = self.thickness_m,
            kd = w - self.knob_from_free_edge_m,
            kh = self.knob_height_m,
            ks = self.standoff_m,
            f = self.closing_force_n,
            k = self.stiffness_n_m_per_rad,
            c = self.damping_n_m_s_per_rad,
            i = LEAF_MASS_KG * w * w / 3.0,
            dx = self.placement_dx_m,
            dy = self.placement_dy_m,
            yaw = self.placement_yaw_rad,
        )
    }
}

/// Why a run did not pass, or `Passed`.
#[derive(Debug, Clone, PartialEq, Eq, PartialOrd, Ord)]
pub enum Verdict {
    Passed,
    /// The mission did not end `passed`: its outcome and reason.
    Outcome(String),
    /// Ended `passed` but the simulator says the robot is not through or the door not closed.
    NotThrough,
    Collision,
    JointLimit,
    /// V2 or V3 reached zero (a singular configuration).
    Singular,
}

impl Verdict {
    /// A door counts as passed when the outcome is `passed`, every link is inside and the door
    /// closed (the simulator's truth), there was no collision, every joint stayed below its
    /// limit and V2 and V3 stayed positive. The first criterion that fails is the cause.
    pub fn of(s: &Summary) -> Verdict {
        if s.outcome != "passed" {
            Verdict::Outcome(format!("{}: {}", s.outcome, s.reason))
        } else if s.sim_passed != Some(true) {
            Verdict::NotThrough
        } else if s.collisions > 0 {
            Verdict::Collision
        } else if s.max_joint_ratio >= 1.0 {
            Verdict::JointLimit
        } else if !(s.min_v2 > 0.0 && s.min_v3 > 0.0) {
            Verdict::Singular
        } else {
            Verdict::Passed
        }
    }

    /// A short label for tables.
    pub fn label(&self) -> String {
        match self {
            Verdict::Passed => "passed".into(),
            Verdict::Outcome(r) => r.clone(),
            Verdict::NotThrough => "not through / door not closed".into(),
            Verdict::Collision => "collision".into(),
            Verdict::JointLimit => "joint at its limit".into(),
            Verdict::Singular => "V2 or V3 reached zero".into(),
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::backend::sim::World;
    use crate::door::{Door, HingeSide};
    use std::path::Path;

    #[test]
    fn samples_are_in_their_ranges_reproducible_and_load_as_worlds() {
        let r = FamilyRanges::paper_kind();
        let mut mirrored = 0;
        for i in 0..200 {
            let s = DoorSample::draw(&r, 7, i);
            assert_eq!(s, DoorSample::draw(&r, 7, i));
            let inside = |v: f64, [a, b]: [f64; 2]| (a..=b).contains(&v);
            assert!(inside(s.width_m, r.width_m) && inside(s.thickness_m, r.thickness_m));
            assert!(inside(s.knob_from_free_edge_m, r.knob_from_free_edge_m));
            assert!(inside(s.knob_height_m, r.knob_height_m) && inside(s.standoff_m, r.standoff_m));
            assert!(inside(s.closing_force_n, r.closing_force_n));
            assert!(inside(s.stiffness_n_m_per_rad, [0.1, 0.4]));
            assert!(inside(s.damping_n_m_s_per_rad, [0.5, 2.0]));
            assert!(s.placement_dx_m.abs() <= 0.03 && s.placement_dy_m.abs() <= 0.03);
            assert!(s.placement_yaw_rad.abs() <= 3f64.to_radians());
            mirrored += s.mirrored as usize;
            let w = World::from_yaml_str(&s.world_yaml("x"), Path::new("x.yaml")).unwrap();
            let d = Door::of_world(&w).unwrap();
            let side = if s.mirrored {
                HingeSide::Right
            } else {
                HingeSide::Left
            };
            assert_eq!(d.hinge_side(), side);
            assert!((d.width_m - d.knob_distance_m - s.knob_from_free_edge_m).abs() < 1e-12);
            assert_eq!(w.placement_error.dx_m, s.placement_dx_m);
        }
        // Both hinge sides come up (a fair coin: 100 ± 30 of 200).
        assert!((70..=130).contains(&mirrored), "{mirrored}");
        assert_ne!(DoorSample::draw(&r, 7, 0), DoorSample::draw(&r, 8, 0));
    }
}
