//! Native target sampling: what the controller should track at a given phase time.
//!
//! The runtime makes a [`TargetSampler`] at phase entry ([`TargetSampler::new`], with the
//! [`EntryState`]) and calls [`TargetSampler::sample`] once per control cycle. Poses and rates
//! come out in WORLD coordinates: a trajectory written in a frame (`frame: door`) is
//! interpolated in that frame and transformed by the frame's pose (x, y, z, yaw).
//!
//! Angles are interpolated as plain numbers (no wrapping): write yaw waypoints continuously.
//! Rates are exact derivatives of the sampled positions, except for arcs about a tilted axis
//! (orientation rate by central difference) and Rhai target functions that return no rate
//! (forward difference over [`RHAI_RATE_STEP_S`]).

use std::collections::BTreeMap;

use thiserror::Error;

use crate::control::shape::{Curve as ShapeCurve, Profile};
use crate::mission::script::state::StateView;
use crate::mission::script::{ScriptError, ScriptHost, Slot};
use crate::mission::spec::*;
pub use crate::mission::spec::{
    arc, head_from_world, head_rate_to_world, head_to_world, min_jerk, time_law, waypoints,
};

/// Time step of the forward difference that gives a Rhai target's rate when it returns none (s).
pub const RHAI_RATE_STEP_S: f64 = 1e-3;

/// The robot at phase entry, in the world.
#[derive(Debug, Clone, Default, PartialEq)]
pub struct EntryState {
    /// Head pose `[x, y, z, R, P, Y]` (m, rad).
    pub head: [f64; 6],
    /// Tail pose `[x, y, Y]` (m, rad).
    pub tail: [f64; 3],
    /// Joint angles (rad).
    pub joints_rad: Vec<f64>,
    /// `l`, the link length (m), for `own_shape` curves.
    pub link_length_m: f64,
}

/// The targets at one instant, in world coordinates.
#[derive(Debug, Clone, Default, PartialEq)]
pub struct TargetSample {
    /// Head pose and its rate (m, rad; m/s, rad/s).
    pub head: Option<([f64; 6], [f64; 6])>,
    /// Tail pose `[x, y, Y]` and its rate.
    pub tail: Option<([f64; 3], [f64; 3])>,
    /// Joint goals (rad) of `joint_pose` and `hold`.
    pub joints: Option<Vec<f64>>,
    /// Head position `s_h` on the backbone curve of `shape_fit` (m, Sec. 4.1).
    pub curve_s_m: Option<f64>,
}

/// Why a target could not be sampled.
#[derive(Debug, Clone, PartialEq, Error)]
pub enum TargetError {
    #[error(transparent)]
    Script(#[from] ScriptError),
    #[error("phase `{phase}`: frame `{frame}` has no pose (is it in the world file?)")]
    Frame { phase: String, frame: String },
    #[error("phase `{phase}`: {message}")]
    Invalid { phase: String, message: String },
}

fn tail6(p: &[f64; 3]) -> [f64; 6] {
    [p[0], p[1], 0.0, 0.0, 0.0, p[2]]
}

fn tail3(p: &[f64; 6]) -> [f64; 3] {
    [p[0], p[1], p[5]]
}

struct Teleop {
    pose: Vec<f64>,
    rate: Vec<f64>,
    last_t_s: f64,
}

/// Samples one phase's targets; made at phase entry.
pub struct TargetSampler {
    phase_index: usize,
    phase_name: String,
    controller: ControllerSpec,
    entry: EntryState,
    teleop: [Option<Teleop>; 2],
}

impl std::fmt::Debug for TargetSampler {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("TargetSampler")
            .field("phase", &self.phase_name)
            .finish()
    }
}

impl TargetSampler {
    /// A sampler for phase `index` of `mission`, entered in `entry`.
    pub fn new(mission: &Mission, index: usize, entry: EntryState) -> Option<TargetSampler> {
        let p = mission.phases.get(index)?;
        Some(TargetSampler {
            phase_index: index,
            phase_name: p.name.clone(),
            controller: p.controller.clone(),
            entry,
            teleop: [None, None],
        })
    }

    /// The targets at phase time `t_phase_s` (s), in world coordinates. `frames` are the
    /// world poses of the named frames ([`Mission::resolve_frames`]).
    pub fn sample(
        &mut self,
        t_phase_s: f64,
        state: &StateView,
        frames: &BTreeMap<String, FramePose>,
        host: &mut ScriptHost,
    ) -> Result<TargetSample, TargetError> {
        let mut out = TargetSample::default();
        match self.controller.clone() {
            ControllerSpec::HeadPose { head, .. } => {
                out.head = Some(self.pose(0, &head, t_phase_s, state, frames, host)?);
            }
            ControllerSpec::TwoPoint { head, tail, .. } => {
                out.head = Some(self.pose(0, &head, t_phase_s, state, frames, host)?);
                let (p, r) = self.pose(1, &tail, t_phase_s, state, frames, host)?;
                out.tail = Some((tail3(&p), tail3(&r)));
            }
            ControllerSpec::ShapeFit { speed_m_s, .. } => {
                out.curve_s_m = Some(speed_m_s * t_phase_s.max(0.0));
            }
            ControllerSpec::JointPose(j) => {
                if j.joints_rad.len() != self.entry.joints_rad.len() {
                    return Err(TargetError::Invalid {
                        phase: self.phase_name.clone(),
                        message: format!(
                            "joint_pose has {} joints, the robot reports {}",
                            j.joints_rad.len(),
                            self.entry.joints_rad.len()
                        ),
                    });
                }
                let (s, _) = time_law(j.law, t_phase_s / j.duration_s);
                out.joints = Some(
                    self.entry
                        .joints_rad
                        .iter()
                        .zip(&j.joints_rad)
                        .enumerate()
                        .map(|(k, (a, b))| match &j.moved {
                            Some(moved) if !moved.contains(&k) => *a,
                            _ => a + (b - a) * s,
                        })
                        .collect(),
                );
            }
            ControllerSpec::Hold => out.joints = Some(self.entry.joints_rad.clone()),
        }
        Ok(out)
    }

    /// Curvatures `(κ_y, κ_p)` (1/m) of the phase's backbone curve at `s_m` (Eq. 9); zero for
    /// phases without a curve.
    pub fn curvature(&self, s_m: f64) -> (f64, f64) {
        match &self.controller {
            ControllerSpec::ShapeFit { curve, .. } => {
                shape_curve(curve, &self.entry.joints_rad, self.entry.link_length_m).curvature(s_m)
            }
            _ => (0.0, 0.0),
        }
    }

    /// Samples target `which` (0 head, 1 tail) as a 6-vector in the world (tail: x, y, ·, Y).
    fn pose(
        &mut self,
        which: usize,
        traj: &Trajectory,
        t: f64,
        state: &StateView,
        frames: &BTreeMap<String, FramePose>,
        host: &mut ScriptHost,
    ) -> Result<([f64; 6], [f64; 6]), TargetError> {
        let built_in = entry_frame(&traj.frame, which == 1, &self.entry.head, &self.entry.tail);
        let frame = match &built_in {
            Some(f) => f,
            None => frames.get(&traj.frame).ok_or_else(|| TargetError::Frame {
                phase: self.phase_name.clone(),
                frame: traj.frame.clone(),
            })?,
        };
        let dim = if which == 0 { 6 } else { 3 };
        let entry_world = if which == 0 {
            self.entry.head
        } else {
            tail6(&self.entry.tail)
        };
        let entry = head_from_world(frame, &entry_world);
        let entry_v: Vec<f64> = if dim == 6 {
            entry.to_vec()
        } else {
            tail3(&entry).to_vec()
        };
        let (p, r): (Vec<f64>, Vec<f64>) = match &traj.kind {
            TrajectoryKind::Hold => (entry_v, vec![0.0; dim]),
            TrajectoryKind::Waypoints { points, law } => waypoints(&entry_v, points, *law, t),
            TrajectoryKind::Arc(a) => arc(a, t, dim),
            TrajectoryKind::Rhai(_) => {
                let slot = if which == 0 { Slot::Head } else { Slot::Tail };
                let (p, r) = host.target(self.phase_index, slot, t, state, dim)?;
                match r {
                    Some(r) => (p, r),
                    None => {
                        let (q, _) =
                            host.target(self.phase_index, slot, t + RHAI_RATE_STEP_S, state, dim)?;
                        let r = p
                            .iter()
                            .zip(&q)
                            .map(|(a, b)| (b - a) / RHAI_RATE_STEP_S)
                            .collect();
                        (p, r)
                    }
                }
            }
            TrajectoryKind::Teleop(axes) => {
                let tel = self.teleop[which].get_or_insert_with(|| Teleop {
                    pose: entry_v.clone(),
                    rate: vec![0.0; dim],
                    last_t_s: 0.0,
                });
                let dt = (t - tel.last_t_s).max(0.0);
                for (x, v) in tel.pose.iter_mut().zip(&tel.rate) {
                    *x += v * dt;
                }
                tel.last_t_s = t;
                let mut rate = vec![0.0; dim];
                for a in axes {
                    if let Some(slot) = rate.get_mut(a.component) {
                        *slot += a.rate * state.operator.axis(&a.axis);
                    }
                }
                tel.rate = rate.clone();
                (tel.pose.clone(), rate)
            }
        };
        let (p6, r6) = if dim == 6 {
            (to6(&p), to6(&r))
        } else {
            (
                [p[0], p[1], 0.0, 0.0, 0.0, p[2]],
                [r[0], r[1], 0.0, 0.0, 0.0, r[2]],
            )
        };
        Ok((head_to_world(frame, &p6), head_rate_to_world(frame, &r6)))
    }
}

fn to6(v: &[f64]) -> [f64; 6] {
    let mut o = [0.0; 6];
    for (a, b) in o.iter_mut().zip(v) {
        *a = *b;
    }
    o
}

/// Converts a mission curve to the controller's backbone curve (Eq. 9), with the body's own
/// shape taken from the joints at phase entry (head at `s = 0`).
pub fn shape_curve(curve: &Curve, entry_joints: &[f64], link_length_m: f64) -> ShapeCurve {
    match curve {
        Curve::Serpenoid {
            amplitude_per_m,
            spatial_frequency_rad_m,
            phase_rad,
            bias_per_m,
            pitch,
        } => {
            // κ(s) = a·sin(ωs + β) + κ₀ = −αω·sin(ωs + β) + κ₀ with α = −a/ω.
            let w = *spatial_frequency_rad_m;
            let alpha = if w.abs() > 0.0 {
                -amplitude_per_m / w
            } else {
                0.0
            };
            let p = Profile::Serpenoid {
                amplitude_rad: alpha,
                spatial_frequency_rad_m: w,
                phase_rad: *phase_rad,
                bias_per_m: *bias_per_m,
            };
            if *pitch {
                ShapeCurve {
                    yaw: Profile::Zero,
                    pitch: p,
                    beyond: None,
                }
            } else {
                ShapeCurve::planar(p)
            }
        }
        Curve::Segments {
            start_s_m,
            segments,
        } => {
            // The first segment continues before its start and the last beyond its end
            // (docs/missions.md): pad both ends with a long segment of the same curvature.
            const PAD_M: f64 = 1.0e3;
            let padded = |pick: fn(&crate::mission::spec::CurveSegment) -> f64| {
                let mut v = Vec::with_capacity(segments.len() + 2);
                if let Some(first) = segments.first() {
                    v.push((PAD_M, pick(first)));
                }
                v.extend(segments.iter().map(|g| (g.length_m, pick(g))));
                if let Some(last) = segments.last() {
                    v.push((PAD_M, pick(last)));
                }
                v
            };
            let start = if segments.is_empty() {
                *start_s_m
            } else {
                start_s_m - PAD_M
            };
            ShapeCurve {
                yaw: Profile::Segments {
                    start_m: start,
                    segments: padded(|g| g.kappa_yaw_per_m),
                },
                pitch: Profile::Segments {
                    start_m: start,
                    segments: padded(|g| g.kappa_pitch_per_m),
                },
                beyond: None,
            }
        }
        Curve::OwnShape { extend } => {
            let beyond = extend
                .as_deref()
                .map(|c| shape_curve(c, entry_joints, link_length_m))
                .unwrap_or_else(|| ShapeCurve::planar(Profile::Zero));
            // The body's own *planar* shape (its yaw joints): the pitch joints are those of a
            // body lying on the floor, so entering shape fitting lowers a raised head (and lets
            // go of what its hook held) instead of carrying the raised head's bend backwards.
            let planar: Vec<f64> = entry_joints
                .iter()
                .enumerate()
                .map(|(k0, p)| if k0 % 2 == 0 { *p } else { 0.0 })
                .collect();
            ShapeCurve::own_shape(&planar, link_length_m, 0.0, beyond)
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn fd_check(f: impl Fn(f64) -> (Vec<f64>, Vec<f64>), t_end: f64) {
        let h = 1e-6;
        let mut t = 0.013;
        while t < t_end {
            let (_, r) = f(t);
            let (a, _) = f(t - h);
            let (b, _) = f(t + h);
            for k in 0..r.len() {
                let fd = (b[k] - a[k]) / (2.0 * h);
                assert!(
                    (fd - r[k]).abs() < 1e-5,
                    "t={t} k={k}: rate {} vs fd {fd}",
                    r[k]
                );
            }
            t += 0.137;
        }
    }

    #[test]
    fn min_jerk_ends_at_rest() {
        assert_eq!(min_jerk(0.0), (0.0, 0.0));
        assert_eq!(min_jerk(1.0), (1.0, 0.0));
        assert!((min_jerk(0.5).0 - 0.5).abs() < 1e-12);
        assert!((min_jerk(0.5).1 - 1.875).abs() < 1e-12);
    }

    #[test]
    fn waypoint_rates_match_finite_differences() {
        let entry = vec![0.0, 0.0, 0.1];
        let pts = vec![
            Waypoint {
                t_s: 1.0,
                pose: vec![0.2, 0.0, 0.5],
            },
            Waypoint {
                t_s: 3.0,
                pose: vec![0.2, 0.4, -0.5],
            },
        ];
        for law in [TimeLaw::Linear, TimeLaw::MinimumJerk] {
            fd_check(|t| waypoints(&entry, &pts, law, t), 3.5);
        }
        let (p, r) = waypoints(&entry, &pts, TimeLaw::MinimumJerk, 1.0);
        assert!((p[0] - 0.2).abs() < 1e-12 && r.iter().all(|v| v.abs() < 1e-12));
        let (p, r) = waypoints(&entry, &pts, TimeLaw::MinimumJerk, 0.0);
        assert_eq!(p, entry);
        assert!(r.iter().all(|v| *v == 0.0));
        let (p, _) = waypoints(&entry, &pts, TimeLaw::Linear, 10.0);
        assert_eq!(p, vec![0.2, 0.4, -0.5]);
    }

    #[test]
    fn arc_rates_match_finite_differences_and_stay_on_circle() {
        let mut a = ArcSpec {
            center_m: [1.0, 0.5, 0.2],
            axis: [0.0, 0.0, 1.0],
            radius_m: 0.4,
            from_rad: 0.3,
            to_rad: -1.2,
            along_axis_m: 0.05,
            orientation_rad: vec![0.1, -0.2, 0.4],
            turn: true,
            duration_s: 2.0,
            law: TimeLaw::MinimumJerk,
        };
        fd_check(|t| arc(&a, t, 6), 2.0);
        fd_check(|t| arc(&a, t, 3), 2.0);
        let (p, _) = arc(&a, 1.3, 6);
        let d = ((p[0] - 1.0).powi(2) + (p[1] - 0.5).powi(2)).sqrt();
        assert!((d - 0.4).abs() < 1e-12 && (p[2] - 0.25).abs() < 1e-12);
        let (_, r_end) = arc(&a, 2.0, 6);
        assert!(r_end.iter().all(|v| v.abs() < 1e-9));
        let n = (0.2f64 * 0.2 + 0.3 * 0.3 + 1.0).sqrt();
        a.axis = [0.2 / n, 0.3 / n, 1.0 / n];
        a.law = TimeLaw::Linear;
        fd_check(|t| arc(&a, t, 6), 1.9);
    }

    #[test]
    fn frames_round_trip() {
        let f = FramePose {
            x_m: 1.0,
            y_m: -2.0,
            z_m: 0.1,
            yaw_rad: 0.7,
        };
        let p = [0.3, 0.4, 0.2, 0.1, 0.2, 0.3];
        let back = head_from_world(&f, &head_to_world(&f, &p));
        for k in 0..6 {
            assert!((back[k] - p[k]).abs() < 1e-12);
        }
        let w = head_to_world(&f, &[1.0, 0.0, 0.0, 0.0, 0.0, 0.0]);
        assert!((w[0] - (1.0 + 0.7f64.cos())).abs() < 1e-12 && (w[5] - 0.7).abs() < 1e-12);
    }
}
