//! Collisions: link capsules against walls (top view; the walls' ends are the door's jambs),
//! against the door leaf (top view) and against each other (3D, non-adjacent links only). The
//! leaf resting on the body or pushed by it (`door.rs`) touches it without overlap and is not a
//! collision; the leaf overlaps a link only where `door.rs` found no clear angle within a step.
//!
//! Two capsules overlap when their clearance is below `−OVERLAP_TOLERANCE_M`: capsules that just
//! touch (a straight robot whose links are exactly twice the body radius long, the leaf resting
//! on a link) compute a clearance of ±1e-16 m from rounding and are not in collision.
//!
//! Collisions are *recorded*, never faults: the mission decides. A record is made at the onset
//! of each (link, obstacle) overlap; an overlap that persists is not recorded again until it
//! has cleared.
//!
//! Pairs that cannot matter are not measured: a pair of links whose bounding spheres, or a link
//! and a wall or the leaf whose top-view boxes, lie farther apart than both radii and
//! [`BROAD_PHASE_MARGIN_M`] cannot overlap, and a wall pair that far beyond the closest wall
//! clearance so far cannot lower it. The records and the closest clearance are those of
//! measuring every pair.

use super::capsule::Capsule;
use super::world::Wall;
pub use crate::backend::truth::{CollisionRecord, Obstacle};
use crate::kinematics::Chain;

/// Depth (m) an overlap must exceed to be a collision: 1 nm, far above the rounding of a
/// capsule clearance (≈1e-16 m for coordinates of about a metre) and far below any overlap
/// that matters (the body radius is centimetres).
pub const OVERLAP_TOLERANCE_M: f64 = 1e-9;

/// Two links whose bounding spheres are farther apart than this (m) are not checked further
/// for overlap: far beyond the rounding of the segment distance, far below any overlap.
pub const BROAD_PHASE_MARGIN_M: f64 = 1e-6;

/// The obstacle name under which an overlap with the door leaf is recorded (as a wall).
pub const LEAF_OBSTACLE: &str = "door leaf";

/// The link capsules of a chain, link 1 (head) to link 2n (tail).
pub fn link_capsules(chain: &Chain, radius_m: f64, out: &mut Vec<Capsule>) {
    out.clear();
    let frames = 2 * chain.geometry().n;
    for k in 1..=frames {
        let b = if k < frames {
            chain.origin(k + 1)
        } else {
            chain.tail_tip()
        };
        out.push(Capsule {
            a: chain.origin(k),
            b,
            radius_m,
        });
    }
}

/// Tracks which overlaps are active, to record onsets only.
#[derive(Debug, Clone, Default)]
pub struct CollisionTracker {
    /// `active_walls[link−1][wall]`.
    active_walls: Vec<Vec<bool>>,
    /// `active_leaf[link−1]`.
    active_leaf: Vec<bool>,
    /// `active_self[i][j]` for links i < j (0-based), flattened `i·links + j`.
    active_self: Vec<bool>,
    links: usize,
    /// The smallest top-view clearance between a link and a wall so far (m; negative while
    /// overlapping), with the link and the wall's index.
    closest_wall: Option<(f64, usize, usize)>,
    /// Scratch: each link's bounding sphere (centre, radius in m).
    spheres: Vec<(crate::math::DVec3, f64)>,
    /// Scratch: each wall's top-view box.
    wall_boxes: Vec<TopBox>,
}

impl CollisionTracker {
    pub fn new(links: usize, walls: usize) -> Self {
        CollisionTracker {
            active_walls: vec![vec![false; walls]; links],
            active_leaf: vec![false; links],
            active_self: vec![false; links * links],
            links,
            closest_wall: None,
            spheres: Vec::with_capacity(links),
            wall_boxes: Vec::with_capacity(walls),
        }
    }

    /// The smallest link–wall clearance seen so far (m; negative: overlap), with the link
    /// (1-based) and the wall index.
    pub fn closest_wall(&self) -> Option<(f64, usize, usize)> {
        self.closest_wall
    }

    /// Checks every pair (and every link against the door leaf's top-view capsule `leaf`, if
    /// any) and appends onsets to `log`.
    pub fn check(
        &mut self,
        time_s: f64,
        links: &[Capsule],
        walls: &[Wall],
        leaf: Option<&Capsule>,
        log: &mut Vec<CollisionRecord>,
    ) {
        // Top-view boxes: a pair whose boxes are farther apart than both radii and the margin
        // cannot overlap, nor come closer than the closest wall clearance so far when that is
        // smaller (module docs); its clearance need not be computed.
        let leaf_box = leaf.map(TopBox::of);
        self.wall_boxes.clear();
        self.wall_boxes
            .extend(walls.iter().map(|w| TopBox::of(&w.capsule)));
        for (i, link) in links.iter().enumerate() {
            let top = link.top_view();
            let link_box = TopBox::of(&top);
            for (w, wall) in walls.iter().enumerate() {
                let floor = self.closest_wall.map_or(f64::INFINITY, |(m, _, _)| m);
                let bound = link_box.clearance_bound(&self.wall_boxes[w]);
                if bound - BROAD_PHASE_MARGIN_M >= floor.max(-OVERLAP_TOLERANCE_M) {
                    self.active_walls[i][w] = false;
                    continue;
                }
                let c = top.clearance(&wall.capsule);
                if self.closest_wall.is_none_or(|(m, _, _)| c < m) {
                    self.closest_wall = Some((c, i + 1, w));
                }
                let hit = c < -OVERLAP_TOLERANCE_M;
                if hit && !self.active_walls[i][w] {
                    log.push(CollisionRecord {
                        time_s,
                        link: i + 1,
                        with: Obstacle::Wall(wall.name.clone()),
                        depth_m: -c,
                    });
                }
                self.active_walls[i][w] = hit;
            }
            let c = match (leaf, &leaf_box) {
                (Some(l), Some(b))
                    if link_box.clearance_bound(b) - BROAD_PHASE_MARGIN_M
                        < -OVERLAP_TOLERANCE_M =>
                {
                    l.clearance(&top)
                }
                _ => f64::INFINITY,
            };
            let hit = c < -OVERLAP_TOLERANCE_M;
            if hit && !self.active_leaf[i] {
                log.push(CollisionRecord {
                    time_s,
                    link: i + 1,
                    with: Obstacle::Wall(LEAF_OBSTACLE.into()),
                    depth_m: -c,
                });
            }
            self.active_leaf[i] = hit;
        }
        // Bounding spheres (midpoint, half length plus radius): two links whose spheres are
        // apart by more than BROAD_PHASE_MARGIN_M cannot overlap, and their clearance (only
        // ever compared with −OVERLAP_TOLERANCE_M) need not be computed.
        self.spheres.clear();
        self.spheres.extend(
            links
                .iter()
                .map(|l| (0.5 * (l.a + l.b), 0.5 * (l.b - l.a).length() + l.radius_m)),
        );
        for i in 0..links.len() {
            for j in i + 2..links.len() {
                let slot = i * self.links + j;
                let ((mi, ri), (mj, rj)) = (self.spheres[i], self.spheres[j]);
                let apart = ri + rj + BROAD_PHASE_MARGIN_M;
                if (mi - mj).length_squared() > apart * apart {
                    self.active_self[slot] = false;
                    continue;
                }
                let c = links[i].clearance(&links[j]);
                let hit = c < -OVERLAP_TOLERANCE_M;
                if hit && !self.active_self[slot] {
                    log.push(CollisionRecord {
                        time_s,
                        link: i + 1,
                        with: Obstacle::Link(j + 1),
                        depth_m: -c,
                    });
                }
                self.active_self[slot] = hit;
            }
        }
    }
}

/// The top-view bounding box of a capsule: its segment's extent in x and y, and its radius.
#[derive(Debug, Clone, Copy)]
struct TopBox {
    min: [f64; 2],
    max: [f64; 2],
    radius_m: f64,
}

impl TopBox {
    fn of(c: &Capsule) -> TopBox {
        TopBox {
            min: [c.a.x.min(c.b.x), c.a.y.min(c.b.y)],
            max: [c.a.x.max(c.b.x), c.a.y.max(c.b.y)],
            radius_m: c.radius_m,
        }
    }

    /// A lower bound of the top-view clearance of the two capsules (m): the larger gap between
    /// the boxes along x or y is at most the distance between any two points of the segments.
    fn clearance_bound(&self, other: &TopBox) -> f64 {
        let gap = |k: usize| (other.min[k] - self.max[k]).max(self.min[k] - other.max[k]);
        gap(0).max(gap(1)) - self.radius_m - other.radius_m
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::math::DVec3;

    fn cap(ax: f64, ay: f64, bx: f64, by: f64) -> Capsule {
        Capsule {
            a: DVec3::new(ax, ay, 0.04),
            b: DVec3::new(bx, by, 0.04),
            radius_m: 0.045,
        }
    }

    #[test]
    fn onsets_are_recorded_once() {
        let wall = Wall {
            name: "w".into(),
            capsule: Capsule {
                a: DVec3::new(0.0, -1.0, 0.0),
                b: DVec3::new(0.0, 1.0, 0.0),
                radius_m: 0.02,
            },
        };
        let links = vec![cap(0.5, 0.0, 0.2, 0.0), cap(0.2, 0.0, -0.1, 0.0)];
        let mut t = CollisionTracker::new(2, 1);
        let mut log = Vec::new();
        t.check(0.0, &links, std::slice::from_ref(&wall), None, &mut log);
        t.check(0.1, &links, std::slice::from_ref(&wall), None, &mut log);
        assert_eq!(log.len(), 1);
        assert_eq!(log[0].link, 2);
        assert_eq!(log[0].with, Obstacle::Wall("w".into()));
    }

    #[test]
    fn non_adjacent_links_collide_adjacent_do_not() {
        // A tight hairpin: link 3 folds back onto link 1.
        let links = vec![
            cap(0.0, 0.0, 0.1, 0.0),
            cap(0.1, 0.0, 0.1, 0.05),
            cap(0.1, 0.05, 0.0, 0.05),
        ];
        let mut t = CollisionTracker::new(3, 0);
        let mut log = Vec::new();
        t.check(0.0, &links, &[], None, &mut log);
        assert_eq!(log.len(), 1);
        assert_eq!((log[0].link, log[0].with.clone()), (1, Obstacle::Link(3)));
    }

    #[test]
    fn touching_links_are_not_a_collision_a_millimetre_of_overlap_is() {
        // Three collinear links of twice the body radius (0.09 m, r = 0.045 m, as in
        // `snake10_h3`): links 1 and 3 touch end to end. Placed where rounding makes their
        // clearance negative (about −1e-17 m), as on the straight robot.
        let l = 0.09;
        let straight_at = |x0: f64, shift: f64| {
            vec![
                cap(x0, 0.1, x0 + l, 0.1),
                cap(x0 + l, 0.1, x0 + 2.0 * l, 0.1),
                cap(x0 + 2.0 * l - shift, 0.1, x0 + 3.0 * l - shift, 0.1),
            ]
        };
        let x0 = (0..1000)
            .map(|i| i as f64 * 0.01)
            .find(|&x0| {
                let c = straight_at(x0, 0.0);
                c[0].clearance(&c[2]) < 0.0
            })
            .expect("a placement where rounding gives a negative clearance");
        let straight = |shift: f64| straight_at(x0, shift);
        let mut log = Vec::new();
        CollisionTracker::new(3, 0).check(0.0, &straight(0.0), &[], None, &mut log);
        assert!(log.is_empty(), "{log:?}");
        // Link 3 moved 1 mm back onto link 1: a collision of 1 mm.
        CollisionTracker::new(3, 0).check(0.0, &straight(0.001), &[], None, &mut log);
        assert_eq!(log.len(), 1);
        assert_eq!((log[0].link, log[0].with.clone()), (1, Obstacle::Link(3)));
        assert!((log[0].depth_m - 0.001).abs() < 1e-12, "{}", log[0].depth_m);
    }

    #[test]
    fn an_overlap_with_the_leaf_is_recorded_once() {
        let leaf = Capsule {
            a: DVec3::new(0.0, 0.0, 0.0),
            b: DVec3::new(0.0, 0.47, 0.0),
            radius_m: 0.01,
        };
        // Link 1 5 mm into the leaf, link 2 touching it, link 3 clear of it.
        let links = [
            cap(0.05, 0.2, 0.3, 0.2),
            cap(0.055, 0.4, 0.3, 0.4),
            cap(-0.1, 0.3, -0.3, 0.3),
        ];
        let mut t = CollisionTracker::new(3, 0);
        let mut log = Vec::new();
        t.check(0.0, &links, &[], Some(&leaf), &mut log);
        t.check(0.1, &links, &[], Some(&leaf), &mut log);
        let leaf_hits: Vec<_> = log
            .iter()
            .filter(|c| c.with == Obstacle::Wall(LEAF_OBSTACLE.into()))
            .map(|c| (c.link, c.depth_m))
            .collect();
        assert_eq!(leaf_hits.len(), 1, "{log:?}");
        assert_eq!(leaf_hits[0].0, 1);
        assert!((leaf_hits[0].1 - 0.005).abs() < 1e-12);
    }

    /// Sweeps a chain of 30 links from x = 0.8 m to `x_end_m` past two walls along x = 0 with a
    /// doorway between them and a swinging leaf, with one tracker; returns its records against
    /// walls and leaf and its closest wall clearance, and the same measured on every pair.
    #[allow(clippy::type_complexity)]
    fn sweep_past_walls(
        x_end_m: f64,
    ) -> [(Vec<(f64, usize, Obstacle)>, Option<(f64, usize, usize)>); 2] {
        let wall = |name: &str, y0: f64, y1: f64| Wall {
            name: name.into(),
            capsule: Capsule {
                a: DVec3::new(0.0, y0, 0.0),
                b: DVec3::new(0.0, y1, 0.0),
                radius_m: 0.02,
            },
        };
        let walls = [wall("a", -4.0, -0.03), wall("b", 0.5, 4.0)];
        let mut rng = crate::backend::sim::rng::SplitMix64::new(11);
        let mut tracker = CollisionTracker::new(30, walls.len());
        let (mut log, mut expected) = (Vec::new(), Vec::new());
        let mut active = [[false; 3]; 30];
        let mut closest: Option<(f64, usize, usize)> = None;
        let steps = 400;
        for step in 0..steps {
            let t = step as f64 * 0.01;
            let angle = 1.4 * (0.5 + 0.5 * (0.05 * step as f64).sin());
            let leaf = Capsule {
                a: DVec3::ZERO,
                b: 0.47 * DVec3::new(angle.sin(), angle.cos(), 0.0),
                radius_m: 0.01,
            };
            let x = 0.8 + (x_end_m - 0.8) * step as f64 / steps as f64;
            let mut p = DVec3::new(x, -0.3 + 0.3 * rng.next_open01(), 0.0);
            let links: Vec<Capsule> = (0..30)
                .map(|_| {
                    let a = p;
                    p += 0.09 * DVec3::new(0.3 * (rng.next_open01() - 0.5), 1.0, 0.0).normalize();
                    Capsule {
                        a,
                        b: p,
                        radius_m: 0.045,
                    }
                })
                .collect();
            tracker.check(t, &links, &walls, Some(&leaf), &mut log);
            for (i, link) in links.iter().enumerate() {
                let top = link.top_view();
                let clearances = walls.iter().map(|w| top.clearance(&w.capsule));
                for (k, c) in clearances.chain([leaf.clearance(&top)]).enumerate() {
                    if k < walls.len() && closest.is_none_or(|(m, _, _)| c < m) {
                        closest = Some((c, i + 1, k));
                    }
                    let hit = c < -OVERLAP_TOLERANCE_M;
                    if hit && !active[i][k] {
                        let name = walls.get(k).map_or(LEAF_OBSTACLE, |w| &w.name);
                        expected.push((t, i + 1, Obstacle::Wall(name.into())));
                    }
                    active[i][k] = hit;
                }
            }
        }
        let walls_and_leaf = log
            .into_iter()
            .filter(|c| matches!(c.with, Obstacle::Wall(_)))
            .map(|c| (c.time_s, c.link, c.with))
            .collect();
        [
            (walls_and_leaf, tracker.closest_wall()),
            (expected, closest),
        ]
    }

    #[test]
    fn the_box_cull_keeps_every_wall_and_leaf_overlap_and_the_closest_wall_clearance() {
        // Through the doorway into the walls, and short of them (the closest clearance stays
        // positive, and only the pairs near it are measured).
        for x_end_m in [-0.8, 0.3] {
            let [got, expected] = sweep_past_walls(x_end_m);
            assert_eq!(got, expected, "to x = {x_end_m} m");
            let leaf_hits = expected
                .0
                .iter()
                .filter(|r| r.2 == Obstacle::Wall(LEAF_OBSTACLE.into()));
            assert!(
                leaf_hits.count() > 5,
                "to x = {x_end_m} m: the leaf must hit"
            );
            let closest = expected.1.map(|c| c.0);
            if x_end_m > 0.0 {
                assert!(closest.is_some_and(|c| c > 0.05), "{closest:?}");
            } else {
                assert!(expected.0.len() > 20, "{:?}", expected.0);
            }
        }
    }

    #[test]
    fn the_broad_phase_keeps_every_overlap_of_the_all_pairs_check() {
        // Random link chains folded into a small box, so that many pairs overlap, some touch
        // and most are apart: the tracker logs exactly the pairs whose clearance, computed
        // directly, is below the tolerance.
        let mut rng = crate::backend::sim::rng::SplitMix64::new(3);
        let mut overlaps = 0;
        for _ in 0..200 {
            let mut p = DVec3::ZERO;
            let links: Vec<Capsule> = (0..30)
                .map(|_| {
                    let dir = DVec3::new(
                        rng.next_open01() - 0.5,
                        rng.next_open01() - 0.5,
                        0.2 * (rng.next_open01() - 0.5),
                    )
                    .normalize();
                    let a = p;
                    p = (a + 0.09 * dir).clamp(DVec3::splat(-0.25), DVec3::splat(0.25));
                    Capsule {
                        a,
                        b: p,
                        radius_m: 0.045,
                    }
                })
                .collect();
            let mut log = Vec::new();
            CollisionTracker::new(links.len(), 0).check(0.0, &links, &[], None, &mut log);
            let got: Vec<(usize, Obstacle)> = log.into_iter().map(|c| (c.link, c.with)).collect();
            let mut expected = Vec::new();
            for i in 0..links.len() {
                for j in i + 2..links.len() {
                    if links[i].clearance(&links[j]) < -OVERLAP_TOLERANCE_M {
                        expected.push((i + 1, Obstacle::Link(j + 1)));
                    }
                }
            }
            overlaps += expected.len();
            assert_eq!(got, expected);
        }
        assert!(
            overlaps > 1000,
            "{overlaps} overlaps: the cases must overlap often"
        );
    }
}
