//! `serpens preview`: a mission seen before it runs. The start poses (head, tail, hook, every
//! joint, the mission's frames), the ground contact and `V2`/`V3` there, each phase's targets in
//! the world frame with their distance from the start, and warnings about what will fail:
//! targets out of the robot's reach, joints near their limits, a start in collision, a start
//! whose true ground contact differs from the mode the first phase commands. `--svg` draws it.
//!
//! The start contact comes from the simulator (`backend::sim`) holding the start posture for
//! one selection period with that mode: the same plant a run uses, so what it says about tipping
//! is what the run will meet in its first second.

use std::collections::BTreeMap;
use std::fmt::Write as _;
use std::path::Path;

use serde::Serialize;

use crate::backend::sim::{Obstacle, SimBackend, SimParams, World};
use crate::backend::{Backend, Command};
use crate::control::evaluation::threshold;
use crate::kinematics::rank::{gram_det_columns, gram_det_rows};
use crate::kinematics::{head_pose_for_base, Chain, Geometry, Mode, ModelPhase, ModelRows};
use crate::mission::compile::reach::{
    phase_targets, phase_unreachable, unreachable_diagnostics, PhaseTarget, Reach, StartPoses,
    Unreachable,
};
use crate::mission::compile::Diagnostic;
use crate::mission::run::launch::{mission_start, world_frames, world_info, LaunchError};
use crate::mission::spec::{ControllerSpec, Curve, FramePose, Mission, MissionStart};
use crate::robot::Robot;
use crate::telemetry::record::WorldInfo;
use crate::telemetry::svg::escape;

/// A joint at or above this share of its limit is reported as near it.
pub const NEAR_LIMIT_RATIO: f64 = 0.9;
/// Candidate modes listed one by one up to this many; larger sets are summarised.
const LISTED_MODES: usize = 12;

/// Everything `serpens preview` prints. The JSON keys (`--json`) are a contract for scripts.
#[derive(Debug, Clone, Serialize)]
pub struct Preview {
    pub mission: String,
    pub robot: String,
    pub world: String,
    pub start: StartView,
    /// World poses `[x, y, z, yaw]` of the mission's frames (m, rad), `world` included.
    pub frames: BTreeMap<String, [f64; 4]>,
    pub contact: ContactView,
    /// `V2`/`V3` at the start over the first phase's candidate modes (model-based first phase).
    pub evaluation: Option<EvaluationView>,
    pub phases: Vec<PhaseView>,
    pub warnings: Vec<String>,
    /// How many of `warnings` (the first ones) are about the start posture itself.
    #[serde(skip)]
    start_warnings: usize,
    /// The targets out of reach (also in `warnings`), at their file:line:col.
    #[serde(skip)]
    unreachable: Vec<Diagnostic>,
    #[serde(skip)]
    drawing: Drawing,
}

/// The start posture in the world.
#[derive(Debug, Clone, Serialize)]
pub struct StartView {
    /// Centre of wheel `n_h+1` on the ground and the yaw of the first base link (m, rad).
    pub base: [f64; 3],
    /// Head pose `[x, y, z, R, P, Y]` (m, rad).
    pub head: [f64; 6],
    /// Tail pose `[x, y, Y]` (m, rad).
    pub tail: [f64; 3],
    /// Hook tip (m).
    pub hook_tip: [f64; 3],
    /// Joint angles (rad), joint k at index k−1, with their limits.
    pub joints: Vec<JointView>,
    /// Position of every joint (frame origins 2..2n), joint k at index k−1 (m).
    pub joint_positions: Vec<[f64; 3]>,
    /// Centre of every wheel's axle, wheel i at index i−1 (m).
    pub wheel_centers: Vec<[f64; 3]>,
}

/// One joint at the start.
#[derive(Debug, Clone, Serialize)]
pub struct JointView {
    pub angle_rad: f64,
    pub limit_rad: f64,
    /// The dead-zone threshold of `V1` (Eq. 30): beyond it the controller pushes back.
    pub threshold_rad: f64,
}

/// The ground contact at the start, from the simulator.
#[derive(Debug, Clone, Serialize)]
pub struct ContactView {
    /// The wheels on the ground as the plant settles the start posture (`G`/`L`, head first).
    pub settled: String,
    /// The first phase's candidate modes held for one selection period each (all of them up to
    /// a dozen, else the best), with the contact the plant reached under each.
    pub held: Vec<HeldMode>,
    /// Links overlapping a wall or the door at the start (`link k: NAME`).
    pub collisions: Vec<String>,
    /// Top-view clearance from the body to the nearest wall (m).
    pub min_wall_clearance_m: Option<f64>,
}

/// A mode held at the start, and the wheels on the ground the plant reached under it.
#[derive(Debug, Clone, Serialize)]
pub struct HeldMode {
    pub mode: String,
    pub reached: String,
}

/// `V2`, `V3` of the candidate modes at the start.
#[derive(Debug, Clone, Serialize)]
pub struct EvaluationView {
    pub phase: String,
    pub modes: usize,
    /// Modes with `V2 > 0` and `V3 > 0`.
    pub regular: usize,
    /// The mode with the largest `w2·V2 + w3·V3` (the static part of Eq. 23).
    pub best: ModeView,
    /// Every mode, if the set has at most a dozen.
    pub listed: Vec<ModeView>,
}

/// One mode's evaluation at the start.
#[derive(Debug, Clone, Serialize)]
pub struct ModeView {
    pub mode: String,
    pub v2: f64,
    pub v3: f64,
}

/// One phase's targets.
#[derive(Debug, Clone, Serialize)]
pub struct PhaseView {
    pub name: String,
    pub controller: String,
    pub targets: Vec<TargetView>,
}

/// One target of a phase.
#[derive(Debug, Clone, Serialize)]
pub struct TargetView {
    /// `head`, `tail`, `curve` or `joints`.
    pub part: String,
    pub frame: String,
    /// What kind of target and what is known of it before the run.
    pub description: String,
    /// The target's key points in the world: waypoints, an arc's ends.
    pub points: Vec<TargetPoint>,
}

/// A target point in the world.
#[derive(Debug, Clone, Serialize)]
pub struct TargetPoint {
    /// Phase time (s).
    pub t_s: f64,
    /// Head `[x, y, z, R, P, Y]` or tail `[x, y, Y]` (m, rad).
    pub pose: Vec<f64>,
    /// Distance of its position from the start's head (or tail) position (m).
    pub from_start_m: f64,
}

/// What the drawing needs beyond the report.
#[derive(Debug, Clone, Default)]
struct Drawing {
    world: WorldInfo,
    body: Vec<[f64; 3]>,
    /// Sampled target paths: label and points.
    paths: Vec<(String, Vec<[f64; 3]>)>,
}

/// What the checks of a mission's start found (see [`start_check`]).
#[derive(Debug, Clone, Default)]
pub struct StartFindings {
    /// About the start posture itself (no position in the mission file).
    pub start: Vec<String>,
    /// Phase targets the robot cannot reach, each a warning at its target.
    pub targets: Vec<Diagnostic>,
}

/// The checks of a mission that need its robot and world, as `serpens check` and `serpens run`
/// make them before the start: an error if the robot has no start posture (a door start: too
/// short for it, or its joints cannot take it), else the warnings about the start posture (a
/// joint near its limit, a collision, a contact that differs from the first phase's modes: the
/// start tips) and about targets out of reach (`mission::compile::reach`).
pub fn start_check(path: &Path, world: Option<&Path>) -> Result<StartFindings, LaunchError> {
    let p = preview(path, world)?;
    Ok(StartFindings {
        start: p.warnings[..p.start_warnings].to_vec(),
        targets: p.unreachable,
    })
}

/// Builds the preview of the mission at `path`; `world` replaces the mission's world file.
pub fn preview(path: &Path, world: Option<&Path>) -> Result<Preview, LaunchError> {
    let mission = Mission::load(path)?;
    let robot = Robot::load(&mission.robot_path)?;
    let world_path = world.map(Path::to_path_buf).or(mission.world_path.clone());
    let world = match &world_path {
        Some(p) => World::load(p)?,
        None => World::empty(),
    };
    let frames = mission.resolve_frames(&world_frames(&world))?;
    let posture = mission_start(&mission, &robot, &world, &world_frames(&world))?;
    let g = Geometry::of(&robot);
    let psi = posture
        .joints_rad
        .clone()
        .unwrap_or_else(|| vec![0.0; g.joint_count()]);
    let head = head_pose_for_base(
        &g,
        posture.base_x_m,
        posture.base_y_m,
        posture.base_yaw_rad,
        &psi,
    );
    let chain = Chain::new(&g, &head, &psi);
    let start = start_view(
        &mission,
        &robot,
        &chain,
        &psi,
        [posture.base_x_m, posture.base_y_m, posture.base_yaw_rad],
    );
    let mut warnings = Vec::new();
    joint_warnings("the start", &start.joints, &mut warnings);

    let evaluation = first_phase_evaluation(&mission, &robot, &chain);
    let contact = contact_view(&mission, &robot, &world, &posture, &evaluation)
        .map_err(LaunchError::Preview)?;
    contact_warnings(&contact, &mut warnings);
    if let (Some(MissionStart::Door { hook_gap_m }), Some(door)) =
        (&mission.start, crate::door::Door::of_world(&world))
    {
        warnings.extend(crate::door::gap_warning(&door, &robot, *hook_gap_m));
    }
    let start_warnings = warnings.len();

    let reach = Reach::of(&robot);
    let mut paths = Vec::new();
    let mut unreachable = Vec::new();
    let phases = mission
        .phases
        .iter()
        .enumerate()
        .map(|(i, p)| {
            let view = phase_view(i, p, &mission, &robot, &frames, &start, &reach, &mut paths);
            view.map(|(v, w, u)| {
                warnings.extend(w);
                unreachable.extend(u);
                v
            })
        })
        .collect::<Result<Vec<_>, String>>()
        .map_err(LaunchError::Preview)?;

    Ok(Preview {
        mission: mission.name.clone(),
        robot: robot.name.clone(),
        world: world.name.clone(),
        frames: frames
            .iter()
            .map(|(k, f)| (k.clone(), [f.x_m, f.y_m, f.z_m, f.yaw_rad]))
            .collect(),
        start,
        contact,
        evaluation,
        phases,
        warnings,
        start_warnings,
        unreachable: unreachable_diagnostics(&mission, &unreachable),
        drawing: Drawing {
            world: world_info(&world),
            body: chain.body_points(),
            paths,
        },
    })
}

fn start_view(
    mission: &Mission,
    robot: &Robot,
    chain: &Chain,
    psi: &[f64],
    base: [f64; 3],
) -> StartView {
    let g = chain.geometry();
    StartView {
        base,
        head: chain.head_pose(),
        tail: chain.tail_pose(),
        hook_tip: chain.hook_tip().to_array(),
        joints: psi
            .iter()
            .enumerate()
            .map(|(k0, q)| JointView {
                angle_rad: *q,
                limit_rad: robot.joint_limit_rad(k0 + 1),
                threshold_rad: threshold(k0 + 1, &mission.params),
            })
            .collect(),
        joint_positions: (1..=g.joint_count())
            .map(|k| chain.joint_position(k).to_array())
            .collect(),
        wheel_centers: (1..=g.n)
            .map(|i| chain.wheel_center(i).to_array())
            .collect(),
    }
}

fn joint_warnings(at: &str, joints: &[JointView], out: &mut Vec<String>) {
    for (k0, j) in joints.iter().enumerate() {
        if j.angle_rad.abs() >= NEAR_LIMIT_RATIO * j.limit_rad {
            out.push(format!(
                "{at}: joint {} at {:.3} rad is {:.0} % of its limit {:.3} rad",
                k0 + 1,
                j.angle_rad,
                100.0 * j.angle_rad.abs() / j.limit_rad,
                j.limit_rad
            ));
        }
    }
}

fn first_phase_evaluation(
    mission: &Mission,
    robot: &Robot,
    chain: &Chain,
) -> Option<EvaluationView> {
    let first = mission.phases.first()?;
    let (phase, set) = match &first.controller {
        ControllerSpec::HeadPose { modes, .. } => (ModelPhase::HeadPose, modes),
        ControllerSpec::TwoPoint { modes, .. } => (ModelPhase::TwoPoint, modes),
        _ => return None,
    };
    let modes = set.resolve(robot, phase)?;
    let rows = ModelRows::of(chain);
    let w = mission.params.w_v;
    let views: Vec<ModeView> = modes
        .iter()
        .map(|m| {
            let (a, b) = rows.matrices(m, phase);
            ModeView {
                mode: m.to_string(),
                v2: gram_det_columns(&a).unwrap_or(f64::NAN),
                v3: gram_det_rows(&b).unwrap_or(f64::NAN),
            }
        })
        .collect();
    let score = |v: &ModeView| w[1] * v.v2 + w[2] * v.v3;
    let best = views
        .iter()
        .filter(|v| v.v2.is_finite() && v.v3.is_finite())
        .max_by(|a, b| score(a).total_cmp(&score(b)))?
        .clone();
    Some(EvaluationView {
        phase: first.name.clone(),
        modes: views.len(),
        regular: views.iter().filter(|v| v.v2 > 0.0 && v.v3 > 0.0).count(),
        best,
        listed: if views.len() <= LISTED_MODES {
            views
        } else {
            Vec::new()
        },
    })
}

fn pattern(grounded: &[bool]) -> String {
    grounded
        .iter()
        .map(|g| if *g { 'G' } else { 'L' })
        .collect()
}

/// The plant at the start, then holding the start posture for one selection period with each
/// candidate mode of the first phase (the best one for sets of more than a dozen).
fn contact_view(
    mission: &Mission,
    robot: &Robot,
    world: &World,
    posture: &crate::backend::sim::Posture,
    evaluation: &Option<EvaluationView>,
) -> Result<ContactView, String> {
    let params = SimParams {
        cycle_s: mission.params.t_s,
        ..SimParams::default()
    };
    let fresh = || {
        SimBackend::new(robot, Some(world.clone()), Some(posture.clone()), params)
            .map_err(|e| format!("the simulator refuses the start: {e}"))
    };
    let at_start = fresh()?.sim_truth().unwrap_or_default();
    let collisions = at_start
        .collision_log
        .iter()
        .map(|c| match &c.with {
            Obstacle::Wall(w) => {
                format!("link {} overlaps {w} by {:.1} mm", c.link, 1e3 * c.depth_m)
            }
            Obstacle::Link(k) => format!("link {} overlaps link {k}", c.link),
        })
        .collect();
    let mut view = ContactView {
        settled: pattern(&at_start.grounded),
        held: Vec::new(),
        collisions,
        min_wall_clearance_m: at_start.min_wall_clearance_m,
    };
    let Some(ev) = evaluation else {
        return Ok(view);
    };
    let modes: Vec<&ModeView> = if ev.listed.is_empty() {
        vec![&ev.best]
    } else {
        ev.listed.iter().collect()
    };
    for m in modes {
        let mode = Mode::parse_for(&m.mode, robot.n).map_err(|e| e.to_string())?;
        let mut sim = fresh()?;
        sim.enable().map_err(|e| e.to_string())?;
        for _ in 0..mission.params.cycles_per_selection() {
            sim.command(Command {
                goals_rad: &at_start.joints_rad,
                mode: &mode,
            })
            .map_err(|e| e.to_string())?;
            sim.advance(mission.params.t_s).map_err(|e| e.to_string())?;
        }
        let held = sim.sim_truth().unwrap_or_default();
        view.held.push(HeldMode {
            mode: m.mode.clone(),
            reached: pattern(&held.grounded),
        });
    }
    Ok(view)
}

fn contact_warnings(c: &ContactView, out: &mut Vec<String>) {
    for col in &c.collisions {
        out.push(format!("the start is in collision: {col}"));
    }
    for h in &c.held {
        let differ = |want: char, got: char| -> Vec<String> {
            h.mode
                .chars()
                .zip(h.reached.chars())
                .enumerate()
                .filter(|(_, (w, g))| *w == want && *g == got)
                .map(|(i, _)| (i + 1).to_string())
                .collect()
        };
        let (lifted, down) = (differ('G', 'L'), differ('L', 'G'));
        if lifted.is_empty() && down.is_empty() {
            continue;
        }
        let mut msg = format!(
            "the start's contact differs from the mode: held under mode {}, the plant settles \
             on {}",
            h.mode, h.reached
        );
        let wheels = |w: &[String], one: &str, many: &str| {
            if w.len() == 1 {
                format!("; wheel {} {one}", w[0])
            } else {
                format!("; wheels {} {many}", w.join(", "))
            }
        };
        if !lifted.is_empty() {
            msg.push_str(&wheels(&lifted, "leaves the ground", "leave the ground"));
            msg.push_str(" (the start tips)");
        }
        if !down.is_empty() {
            msg.push_str(&wheels(&down, "stays down", "stay down"));
        }
        msg.push_str("; the model assumes the mode's contact");
        out.push(msg);
    }
}

fn controller_name(c: &ControllerSpec) -> &'static str {
    match c {
        ControllerSpec::HeadPose { .. } => "head_pose",
        ControllerSpec::TwoPoint { .. } => "two_point",
        ControllerSpec::ShapeFit { .. } => "shape_fit",
        ControllerSpec::JointPose(_) => "joint_pose",
        ControllerSpec::Hold => "hold",
    }
}

fn distance(a: &[f64], b: &[f64], dim: usize) -> f64 {
    let n = if dim == 3 { 2 } else { 3 };
    (0..n).map(|i| (a[i] - b[i]).powi(2)).sum::<f64>().sqrt()
}

#[allow(clippy::too_many_arguments)]
fn phase_view(
    index: usize,
    p: &crate::mission::spec::Phase,
    mission: &Mission,
    robot: &Robot,
    frames: &BTreeMap<String, FramePose>,
    start: &StartView,
    reach: &Reach,
    paths: &mut Vec<(String, Vec<[f64; 3]>)>,
) -> Result<(PhaseView, Vec<String>, Vec<Unreachable>), String> {
    let poses = StartPoses {
        head: start.head,
        tail: start.tail,
    };
    let sampled = phase_targets(index, p, frames, &poses)?;
    let unreachable = phase_unreachable(index, p, &sampled, &poses, reach);
    let mut warnings: Vec<String> = unreachable.iter().map(|u| u.message.clone()).collect();
    let mut targets = Vec::new();
    for (part, traj, target) in &sampled {
        let s = match target {
            // Where a later phase begins is known only when the run gets there.
            PhaseTarget::AtEntry => {
                targets.push(TargetView {
                    part: (*part).into(),
                    frame: traj.frame.clone(),
                    description: format!(
                        "relative to phase entry (frame `{}`): the entry pose is known only when the run reaches this phase",
                        traj.frame
                    ),
                    points: Vec::new(),
                });
                continue;
            }
            PhaseTarget::Sampled(s) => s,
        };
        let (at_start, dim): (&[f64], usize) = if *part == "tail" {
            (&start.tail, 3)
        } else {
            (&start.head, 6)
        };
        let points = s
            .points
            .iter()
            .map(|(t_s, pose)| TargetPoint {
                t_s: *t_s,
                pose: pose.clone(),
                from_start_m: distance(pose, at_start, dim),
            })
            .collect();
        if !s.path.is_empty() {
            paths.push((
                format!("{} · {part}", p.name),
                s.path
                    .iter()
                    .map(|(_, q)| {
                        if dim == 3 {
                            [q[0], q[1], 0.0]
                        } else {
                            [q[0], q[1], q[2]]
                        }
                    })
                    .collect(),
            ));
        }
        targets.push(TargetView {
            part: (*part).into(),
            frame: traj.frame.clone(),
            description: s.description.clone(),
            points,
        });
    }
    match &p.controller {
        ControllerSpec::ShapeFit { curve, speed_m_s } => targets.push(TargetView {
            part: "curve".into(),
            frame: "body".into(),
            description: format!(
                "{}, head at s = {speed_m_s} m/s · t along it (the curve is not placed in the \
                 world: the body creeps along its own backbone)",
                curve_name(curve)
            ),
            points: Vec::new(),
        }),
        ControllerSpec::JointPose(j) => {
            let views: Vec<JointView> = j
                .joints_rad
                .iter()
                .enumerate()
                .filter(|(k0, _)| j.moved.as_ref().is_none_or(|m| m.contains(k0)))
                .map(|(k0, q)| JointView {
                    angle_rad: *q,
                    limit_rad: robot.joint_limit_rad(k0 + 1),
                    threshold_rad: threshold(k0 + 1, &mission.params),
                })
                .collect();
            joint_warnings(&format!("phase `{}`", p.name), &views, &mut warnings);
            targets.push(TargetView {
                part: "joints".into(),
                frame: "joints".into(),
                description: format!("joint posture over {:.1} s", j.duration_s),
                points: Vec::new(),
            });
        }
        _ => {}
    }
    Ok((
        PhaseView {
            name: p.name.clone(),
            controller: controller_name(&p.controller).into(),
            targets,
        },
        warnings,
        unreachable,
    ))
}

fn curve_name(c: &Curve) -> String {
    match c {
        Curve::Serpenoid {
            amplitude_per_m,
            spatial_frequency_rad_m,
            ..
        } => format!(
            "serpenoid (amplitude {amplitude_per_m} 1/m, spatial frequency {spatial_frequency_rad_m} rad/m)"
        ),
        Curve::Segments { segments, .. } => format!("{} curvature segment(s)", segments.len()),
        Curve::OwnShape { extend } => match extend {
            Some(e) => format!("the body's own shape at entry, then {}", curve_name(e)),
            None => "the body's own shape at entry".into(),
        },
    }
}

fn fmt_pose(p: &[f64]) -> String {
    let parts: Vec<String> = p
        .iter()
        .enumerate()
        .map(|(i, v)| {
            let angle = (p.len() == 6 && i >= 3) || (p.len() == 3 && i == 2);
            if angle {
                format!("{:.1}°", v.to_degrees())
            } else {
                format!("{v:.3}")
            }
        })
        .collect();
    format!("[{}]", parts.join(", "))
}

impl Preview {
    /// The preview as text, for a terminal.
    pub fn render(&self) -> String {
        let mut s = String::new();
        let _ = writeln!(
            s,
            "mission {} · robot {} · world {}",
            self.mission, self.robot, self.world
        );
        let st = &self.start;
        let _ = writeln!(s, "start (world frame; m, angles in degrees):");
        let _ = writeln!(
            s,
            "  base  x {:.3}  y {:.3}  yaw {:.1}°",
            st.base[0],
            st.base[1],
            st.base[2].to_degrees()
        );
        let _ = writeln!(s, "  head  {}", fmt_pose(&st.head));
        let _ = writeln!(s, "  tail  {}", fmt_pose(&st.tail));
        let _ = writeln!(
            s,
            "  hook  [{:.3}, {:.3}, {:.3}]",
            st.hook_tip[0], st.hook_tip[1], st.hook_tip[2]
        );
        for (name, f) in &self.frames {
            let _ = writeln!(
                s,
                "  frame {name}: [{:.3}, {:.3}, {:.3}] yaw {:.1}°",
                f[0],
                f[1],
                f[2],
                f[3].to_degrees()
            );
        }
        let _ = writeln!(s, "  joints (angle / limit):");
        for (k0, (j, p)) in st.joints.iter().zip(&st.joint_positions).enumerate() {
            let _ = writeln!(
                s,
                "    {:>2}  {:>7.1}° / {:>5.1}°  at [{:.3}, {:.3}, {:.3}]",
                k0 + 1,
                j.angle_rad.to_degrees(),
                j.limit_rad.to_degrees(),
                p[0],
                p[1],
                p[2]
            );
        }
        let c = &self.contact;
        let _ = writeln!(s, "ground contact (simulator): settled {}", c.settled);
        for h in &c.held {
            let _ = writeln!(
                s,
                "  held with mode {} for one selection period: {}",
                h.mode, h.reached
            );
        }
        match c.min_wall_clearance_m {
            Some(d) => {
                let _ = writeln!(s, "  clearance to the walls: {:.1} mm", 1e3 * d);
            }
            None => {
                let _ = writeln!(s, "  no walls");
            }
        }
        if let Some(e) = &self.evaluation {
            let _ = writeln!(
                s,
                "V2/V3 at the start ({} candidate modes of phase `{}`, {} regular):",
                e.modes, e.phase, e.regular
            );
            let rows = if e.listed.is_empty() {
                std::slice::from_ref(&e.best)
            } else {
                e.listed.as_slice()
            };
            for m in rows {
                let mark = if m.mode == e.best.mode { "  best" } else { "" };
                let _ = writeln!(s, "  {}  V2 {:.4e}  V3 {:.4e}{mark}", m.mode, m.v2, m.v3);
            }
        }
        for (i, p) in self.phases.iter().enumerate() {
            let _ = writeln!(s, "phase {} `{}` ({}):", i + 1, p.name, p.controller);
            for t in &p.targets {
                let _ = writeln!(s, "  {}: {}", t.part, t.description);
                for q in &t.points {
                    let _ = writeln!(
                        s,
                        "    t {:>5.1} s  {}  {:.3} m from the start",
                        q.t_s,
                        fmt_pose(&q.pose),
                        q.from_start_m
                    );
                }
            }
        }
        if self.warnings.is_empty() {
            let _ = writeln!(s, "no warnings");
        } else {
            for w in &self.warnings {
                let _ = writeln!(s, "warning: {w}");
            }
        }
        s
    }

    /// A top view and a side view (x–z) of the start posture, the walls and door and the
    /// target paths, as a self-contained SVG.
    pub fn svg(&self) -> String {
        let d = &self.drawing;
        // Zoomed to the robot, its targets and the door; walls are clipped to the view.
        let mut pts: Vec<[f64; 3]> = d.body.clone();
        for (_, p) in &d.paths {
            pts.extend(p);
        }
        if let Some(door) = &d.world.door {
            pts.push([door.hinge[0], door.hinge[1], door.height_m.min(0.4)]);
            pts.push([
                door.hinge[0] + door.closed_direction[0] * door.width_m,
                door.hinge[1] + door.closed_direction[1] * door.width_m,
                0.0,
            ]);
        }
        let (mut lo, mut hi) = ([f64::INFINITY; 3], [f64::NEG_INFINITY; 3]);
        for p in &pts {
            for i in 0..3 {
                lo[i] = lo[i].min(p[i]);
                hi[i] = hi[i].max(p[i]);
            }
        }
        lo[2] = lo[2].min(0.0);
        let margin = 0.15;
        let (w_m, h_m, z_m) = (
            hi[0] - lo[0] + 2.0 * margin,
            hi[1] - lo[1] + 2.0 * margin,
            hi[2] - lo[2] + 2.0 * margin,
        );
        let scale = 600.0 / w_m.max(h_m).max(1e-3);
        let (top_h, side_h) = (h_m * scale, z_m * scale);
        let width = w_m * scale;
        let top = |p: [f64; 3]| {
            (
                (p[0] - lo[0] + margin) * scale,
                (hi[1] + margin - p[1]) * scale + 30.0,
            )
        };
        let side_y0 = top_h + 70.0;
        let side = |p: [f64; 3]| {
            (
                (p[0] - lo[0] + margin) * scale,
                side_y0 + (hi[2] + margin - p[2]) * scale,
            )
        };
        let poly = |f: &dyn Fn([f64; 3]) -> (f64, f64), ps: &[[f64; 3]]| {
            ps.iter()
                .map(|p| {
                    let (x, y) = f(*p);
                    format!("{x:.1},{y:.1}")
                })
                .collect::<Vec<_>>()
                .join(" ")
        };
        let legend_w = 200.0;
        let mut s = String::new();
        let _ = writeln!(
            s,
            r#"<svg xmlns="http://www.w3.org/2000/svg" width="{:.0}" height="{:.0}" font-family="sans-serif" font-size="12">"#,
            width + legend_w,
            side_y0 + side_h + 20.0
        );
        let _ = writeln!(
            s,
            r#"<defs><clipPath id="top"><rect x="0" y="30" width="{width:.1}" height="{top_h:.1}"/></clipPath></defs>"#
        );
        let _ = writeln!(
            s,
            r#"<text x="4" y="16">{} — top view (x right, y up), {:.0} px/m</text><text x="4" y="{:.0}">side view (x right, z up)</text>"#,
            escape(&self.mission),
            scale,
            side_y0 - 8.0
        );
        let _ = writeln!(
            s,
            r##"<rect x="0" y="30" width="{width:.1}" height="{top_h:.1}" fill="none" stroke="#ddd"/>"##
        );
        s.push_str("<g clip-path=\"url(#top)\">\n");
        for seg in &d.world.segments {
            let (a, b) = (
                top([seg.a[0], seg.a[1], 0.0]),
                top([seg.b[0], seg.b[1], 0.0]),
            );
            let _ = writeln!(
                s,
                r##"<line class="wall" x1="{:.1}" y1="{:.1}" x2="{:.1}" y2="{:.1}" stroke="#555" stroke-width="3"/>"##,
                a.0, a.1, b.0, b.1
            );
        }
        if let Some(door) = &d.world.door {
            let h = [door.hinge[0], door.hinge[1], 0.0];
            let e = [
                door.hinge[0] + door.closed_direction[0] * door.width_m,
                door.hinge[1] + door.closed_direction[1] * door.width_m,
                0.0,
            ];
            let (a, b) = (top(h), top(e));
            let _ = writeln!(
                s,
                r##"<line class="door" x1="{:.1}" y1="{:.1}" x2="{:.1}" y2="{:.1}" stroke="#8c564b" stroke-width="4"/>"##,
                a.0, a.1, b.0, b.1
            );
        }
        s.push_str("</g>\n");
        let floor = (
            side([lo[0] - margin, 0.0, 0.0]),
            side([hi[0] + margin, 0.0, 0.0]),
        );
        let _ = writeln!(
            s,
            r##"<line class="floor" x1="{:.1}" y1="{:.1}" x2="{:.1}" y2="{:.1}" stroke="#999"/>"##,
            floor.0 .0, floor.0 .1, floor.1 .0, floor.1 .1
        );
        for f in [&top as &dyn Fn([f64; 3]) -> (f64, f64), &side] {
            let _ = writeln!(
                s,
                r##"<polyline class="body" points="{}" fill="none" stroke="#1f77b4" stroke-width="4" stroke-linejoin="round"/>"##,
                poly(f, &d.body)
            );
            if let Some(h) = d.body.first() {
                let (x, y) = f(*h);
                let _ = writeln!(
                    s,
                    r##"<circle class="head" cx="{x:.1}" cy="{y:.1}" r="4" fill="#d62728"/>"##
                );
            }
        }
        let colors = [
            "#ff7f0e", "#2ca02c", "#9467bd", "#e377c2", "#17becf", "#bcbd22",
        ];
        for (i, (label, path)) in d.paths.iter().enumerate() {
            let c = colors[i % colors.len()];
            for f in [&top as &dyn Fn([f64; 3]) -> (f64, f64), &side] {
                let _ = writeln!(
                    s,
                    r#"<polyline class="target" points="{}" fill="none" stroke="{c}" stroke-width="2" stroke-dasharray="5 3"/>"#,
                    poly(f, path)
                );
            }
            let _ = writeln!(
                s,
                r#"<text x="{:.1}" y="{:.1}" fill="{c}">{}</text>"#,
                width + 10.0,
                30.0 + 14.0 * (i + 1) as f64,
                escape(label)
            );
        }
        s.push_str("</svg>\n");
        s
    }
}
