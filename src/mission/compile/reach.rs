//! Phase targets the robot cannot reach, found before the run: a head target above the height
//! the head part reaches stood up from the first base wheel, and head and tail targets of a
//! two-point phase farther apart than the head and tail of the straight body. `serpens check`,
//! `serpens run` (before the start) and `serpens preview` warn with these, each at the target's
//! file:line:col; the preview also draws the targets sampled here.
//!
//! The targets are sampled in the world as the run will sample them (the same `waypoints` and
//! `arc` laws of [`crate::mission::spec`]); the first phase starts from the start posture, so its
//! paths from the start pose and its entry-relative frames are known; a later phase's entry pose
//! is known only when the run gets there, so its paths are checked from their first waypoint
//! and its entry-relative targets are not checked.

use std::collections::BTreeMap;

use super::diagnostic::Diagnostic;
use crate::kinematics::{Chain, Geometry};
use crate::mission::spec::{
    arc, entry_frame, head_to_world, waypoints, ControllerSpec, FramePose, Mission, Phase,
    Trajectory, TrajectoryKind,
};
use crate::robot::Robot;

/// Points per sampled target path (for distances, the checks and the preview's drawing).
pub const PATH_POINTS: usize = 41;

/// The reach of the robot, from its straight posture.
#[derive(Debug, Clone, Copy)]
pub struct Reach {
    /// Largest height of the head pose's position: the head part stood up from the first base
    /// wheel's axle (m).
    pub head_z_max_m: f64,
    /// Largest distance between the head and the tail positions (m).
    pub head_tail_max_m: f64,
}

impl Reach {
    /// The reach of a robot: the straight body's forward kinematics.
    pub fn of(robot: &Robot) -> Reach {
        let g = Geometry::of(robot);
        let straight = Chain::new(&g, &[0.0; 6], &vec![0.0; g.joint_count()]);
        let head = straight.head_pose();
        let head_p = glam::DVec3::new(head[0], head[1], head[2]);
        let base = straight.wheel_center(g.n_h + 1);
        let tail = straight.tail_tip();
        Reach {
            head_z_max_m: robot.wheel_radius_m + (head_p - base).length(),
            head_tail_max_m: (head_p - tail).length(),
        }
    }

    /// What is wrong with a head target at height `z_m` (m), if it is above the reach.
    pub fn head_too_high(&self, z_m: f64) -> Option<String> {
        (z_m > self.head_z_max_m).then(|| {
            format!(
                "the head target is {z_m:.3} m high, above the {:.3} m the head part reaches \
                 stood up from the first base wheel",
                self.head_z_max_m
            )
        })
    }

    /// What is wrong with a head and a tail target `[x, y, …]` whose positions lie farther
    /// apart (top view) than the straight body's head and tail.
    pub fn too_far_apart(&self, head: &[f64], tail: &[f64]) -> Option<String> {
        let d = ((head[0] - tail[0]).powi(2) + (head[1] - tail[1]).powi(2)).sqrt();
        (d > self.head_tail_max_m).then(|| {
            format!(
                "the head and tail targets are {d:.3} m apart, more than the {:.3} m between \
                 head and tail of the straight body",
                self.head_tail_max_m
            )
        })
    }
}

/// The head pose `[x, y, z, R, P, Y]` and the tail pose `[x, y, Y]` at the start (m, rad).
#[derive(Debug, Clone, Copy)]
pub struct StartPoses {
    pub head: [f64; 6],
    pub tail: [f64; 3],
}

/// A sampled trajectory in the world: key points and the path (phase times with poses).
#[derive(Debug, Clone)]
pub struct Sampled {
    pub description: String,
    pub points: Vec<(f64, Vec<f64>)>,
    pub path: Vec<(f64, Vec<f64>)>,
}

/// A head (6 values) or tail (3 values) pose of `frame` in the world.
pub fn to_world(frame: &FramePose, pose: &[f64]) -> Vec<f64> {
    if pose.len() == 3 {
        let w = head_to_world(frame, &[pose[0], pose[1], 0.0, 0.0, 0.0, pose[2]]);
        vec![w[0], w[1], w[5]]
    } else {
        let mut p6 = [0.0; 6];
        p6.copy_from_slice(&pose[..6]);
        head_to_world(frame, &p6).to_vec()
    }
}

/// A world pose in `frame` (the inverse of [`to_world`]).
pub fn from_world(frame: &FramePose, pose: &[f64]) -> Vec<f64> {
    let (x, y) = frame.point_from_world(pose[0], pose[1]);
    if pose.len() == 3 {
        vec![x, y, pose[2] - frame.yaw_rad]
    } else {
        vec![
            x,
            y,
            pose[2] - frame.z_m,
            pose[3],
            pose[4],
            pose[5] - frame.yaw_rad,
        ]
    }
}

/// Samples a trajectory in the world; `entry` is the pose at phase entry in the world, if known.
pub fn sample(t: &Trajectory, frame: &FramePose, dim: usize, entry: Option<&[f64]>) -> Sampled {
    match &t.kind {
        TrajectoryKind::Waypoints { points, law } => {
            let pts: Vec<(f64, Vec<f64>)> = points
                .iter()
                .map(|p| (p.t_s, to_world(frame, &p.pose)))
                .collect();
            let end = points.last().map_or(0.0, |p| p.t_s);
            // The interpolation runs in the trajectory's frame; the entry pose is taken there.
            let entry_in_frame = entry.map(|e| from_world(frame, e));
            let first = points.first().map(|p| p.pose.clone());
            let path = match entry_in_frame.or(if points.first().is_some_and(|p| p.t_s <= 0.0) {
                first
            } else {
                None
            }) {
                Some(e) => (0..PATH_POINTS)
                    .map(|k| {
                        let tk = end * k as f64 / (PATH_POINTS - 1) as f64;
                        (tk, to_world(frame, &waypoints(&e, points, *law, tk).0))
                    })
                    .collect(),
                // Before the first waypoint the target starts from the pose at entry, unknown
                // here: draw from the first waypoint on.
                None => pts.clone(),
            };
            Sampled {
                description: format!("{} waypoint(s) over {:.1} s", points.len(), end),
                points: pts,
                path,
            }
        }
        TrajectoryKind::Arc(a) => {
            let path: Vec<(f64, Vec<f64>)> = (0..PATH_POINTS)
                .map(|k| {
                    let tk = a.duration_s * k as f64 / (PATH_POINTS - 1) as f64;
                    (tk, to_world(frame, &arc(a, tk, dim).0))
                })
                .collect();
            let ends = vec![path[0].clone(), path[PATH_POINTS - 1].clone()];
            Sampled {
                description: format!(
                    "arc of radius {:.3} m about ({:.3}, {:.3}) in frame {}, {:.1}° over {:.1} s",
                    a.radius_m,
                    a.center_m[0],
                    a.center_m[1],
                    t.frame,
                    (a.to_rad - a.from_rad).to_degrees(),
                    a.duration_s
                ),
                points: ends,
                path,
            }
        }
        TrajectoryKind::Hold => Sampled {
            description: "held at the pose of phase entry".into(),
            points: entry.map(|e| vec![(0.0, e.to_vec())]).unwrap_or_default(),
            path: Vec::new(),
        },
        TrajectoryKind::Rhai(s) => Sampled {
            description: format!(
                "scripted (`{}`), evaluated while the mission runs",
                s.source
            ),
            points: Vec::new(),
            path: Vec::new(),
        },
        TrajectoryKind::Teleop(axes) => Sampled {
            description: format!(
                "teleoperated ({} axes), from the pose of phase entry",
                axes.len()
            ),
            points: Vec::new(),
            path: Vec::new(),
        },
    }
}

/// Where a phase's head and tail targets lie in the world, as far as is known before the run.
pub enum PhaseTarget {
    /// Sampled in the world.
    Sampled(Sampled),
    /// In a frame fixed at a later phase's entry: known only when the run gets there.
    AtEntry,
}

/// The head and tail targets of phase `index` (`head`, `tail` with their pose sizes),
/// sampled in the world; an error names a frame without a pose.
pub fn phase_targets<'a>(
    index: usize,
    phase: &'a Phase,
    frames: &BTreeMap<String, FramePose>,
    start: &StartPoses,
) -> Result<Vec<(&'static str, &'a Trajectory, PhaseTarget)>, String> {
    let parts: Vec<(&'static str, &Trajectory)> = match &phase.controller {
        ControllerSpec::HeadPose { head, .. } => vec![("head", head)],
        ControllerSpec::TwoPoint { head, tail, .. } => vec![("head", head), ("tail", tail)],
        _ => Vec::new(),
    };
    parts
        .into_iter()
        .map(|(part, traj)| {
            let tail = part == "tail";
            let frame = match entry_frame(&traj.frame, tail, &start.head, &start.tail) {
                Some(_) if index > 0 => return Ok((part, traj, PhaseTarget::AtEntry)),
                // The first phase begins at the start.
                Some(f) => f,
                None => frames.get(&traj.frame).copied().ok_or_else(|| {
                    format!("phase `{}`: frame `{}` has no pose", phase.name, traj.frame)
                })?,
            };
            let at_start: &[f64] = if tail { &start.tail } else { &start.head };
            let entry = (index == 0).then_some(at_start);
            let dim = if tail { 3 } else { 6 };
            Ok((
                part,
                traj,
                PhaseTarget::Sampled(sample(traj, &frame, dim, entry)),
            ))
        })
        .collect()
}

/// One target the robot cannot reach: the phase, the field path of the target in a YAML
/// mission (`phases[2].targets.head.waypoints[1]`) and what is wrong.
#[derive(Debug, Clone, PartialEq)]
pub struct Unreachable {
    pub phase: usize,
    pub field: String,
    pub message: String,
}

/// The field path of the part of `traj` that gives the target at phase time `t_s`: the first
/// waypoint at or after it (the segment ending there), or the arc.
fn target_field(index: usize, part: &str, traj: &Trajectory, t_s: f64) -> String {
    let base = format!("phases[{index}].targets.{part}");
    match &traj.kind {
        TrajectoryKind::Waypoints { points, .. } => {
            let k = points
                .iter()
                .position(|p| p.t_s >= t_s - 1e-9)
                .unwrap_or(points.len().saturating_sub(1));
            format!("{base}.waypoints[{k}]")
        }
        TrajectoryKind::Arc(_) => format!("{base}.arc"),
        _ => base,
    }
}

/// The unreachable targets of phase `index`; `targets` from [`phase_targets`].
pub fn phase_unreachable(
    index: usize,
    phase: &Phase,
    targets: &[(&'static str, &Trajectory, PhaseTarget)],
    start: &StartPoses,
    reach: &Reach,
) -> Vec<Unreachable> {
    let mut out = Vec::new();
    let sampled = |want: &str| {
        targets.iter().find_map(|(part, traj, t)| match t {
            PhaseTarget::Sampled(s) if *part == want => Some((*traj, s)),
            _ => None,
        })
    };
    if let Some((traj, s)) = sampled("head") {
        if let Some((t_s, what)) = s
            .points
            .iter()
            .chain(&s.path)
            .find_map(|(t_s, pose)| reach.head_too_high(pose[2]).map(|w| (t_s, w)))
        {
            out.push(Unreachable {
                phase: index,
                field: format!("{}.pose", target_field(index, "head", traj, *t_s)),
                message: format!("phase `{}`: at {t_s:.1} s {what}", phase.name),
            });
        }
    }
    if let (Some((head_traj, head)), Some((tail_traj, tail))) = (sampled("head"), sampled("tail")) {
        let head_at = |t: f64| -> Option<Vec<f64>> {
            if head.path.is_empty() {
                // A held head is the start's in the first phase; otherwise unknown.
                if matches!(head_traj.kind, TrajectoryKind::Hold) && index == 0 {
                    return Some(start.head.to_vec());
                }
                return head
                    .points
                    .iter()
                    .rfind(|(tp, _)| *tp <= t)
                    .or(head.points.first())
                    .map(|(_, p)| p.clone());
            }
            head.path
                .iter()
                .min_by(|a, b| (a.0 - t).abs().total_cmp(&(b.0 - t).abs()))
                .map(|(_, p)| p.clone())
        };
        for (t_s, tp) in tail.points.iter().chain(&tail.path) {
            let Some(hp) = head_at(*t_s) else { continue };
            if let Some(what) = reach.too_far_apart(&hp, tp) {
                out.push(Unreachable {
                    phase: index,
                    field: format!("{}.pose", target_field(index, "tail", tail_traj, *t_s)),
                    message: format!("phase `{}`: at {t_s:.1} s {what}", phase.name),
                });
                break;
            }
        }
    }
    out
}

/// Every unreachable target of `mission` for `robot` starting at `start`, with the mission's
/// frames resolved in the world (`frames`). Phases whose frames have no pose are skipped (the
/// loader reports those).
pub fn unreachable_targets(
    mission: &Mission,
    robot: &Robot,
    frames: &BTreeMap<String, FramePose>,
    start: &StartPoses,
) -> Vec<Unreachable> {
    let reach = Reach::of(robot);
    let mut out = Vec::new();
    for (i, p) in mission.phases.iter().enumerate() {
        if let Ok(targets) = phase_targets(i, p, frames, start) {
            out.extend(phase_unreachable(i, p, &targets, start, &reach));
        }
    }
    out
}

/// The findings as warnings at their targets: the field's line and column in a YAML mission,
/// the phase's position otherwise (a Rhai mission, or a field the index cannot place).
pub fn unreachable_diagnostics(mission: &Mission, found: &[Unreachable]) -> Vec<Diagnostic> {
    let file = &mission.origin.file;
    let yaml = std::fs::read_to_string(file)
        .ok()
        .filter(|_| file.extension().is_none_or(|e| e != "rhai"));
    found
        .iter()
        .map(|u| {
            let placed = yaml
                .as_deref()
                .map(|text| super::yaml_field_position(file, text, &u.field))
                .filter(|&(line, _)| line > 0);
            let (f, line, column) = match (placed, mission.phases.get(u.phase)) {
                (Some((line, column)), _) => (file.clone(), line, column),
                (None, Some(p)) => (p.origin.file.clone(), p.origin.line, p.origin.column),
                (None, None) => (file.clone(), 0, 0),
            };
            Diagnostic::warning(f, line, column, u.message.clone())
        })
        .collect()
}
