//! Validation of a phase's controller, mode set, trajectories and curves (part of
//! [`super::validate`]).

use std::collections::BTreeMap;

use super::context::Ctx;
use super::raw::*;
use crate::mission::spec::*;
use crate::number::Range;
use crate::robot::{Angle, Robot};

fn law(l: Option<LawRaw>) -> TimeLaw {
    match l {
        Some(LawRaw::Linear) => TimeLaw::Linear,
        Some(LawRaw::MinJerk) | None => TimeLaw::MinimumJerk,
    }
}

/// A phase's targets as written, and the controller they are for.
struct Written<'a> {
    p: &'a PhaseRaw,
    /// The field path of the targets (`phases[i].targets`).
    tp: String,
}

impl Written<'_> {
    /// An error for each target given that the controller takes no such target
    /// (`[head, tail, joints, curve]`: which it takes).
    fn allow(&self, cx: &mut Ctx, takes: [bool; 4]) {
        let t = &self.p.targets;
        let [head, tail, joints, curve] = takes;
        let given = [
            ("head", t.head.is_some(), head),
            ("tail", t.tail.is_some(), tail),
            ("joints", t.joints.is_some(), joints),
            ("curve", t.curve.is_some(), curve),
            ("speed_m_s", t.speed_m_s.is_some(), curve),
        ];
        for (name, present, allowed) in given {
            if present && !allowed {
                cx.error(
                    &format!("{}.{name}", self.tp),
                    format!(
                        "controller `{}` takes no `{name}` target",
                        self.p.controller.as_str()
                    ),
                );
            }
        }
    }

    /// An error: the controller needs a `what` target.
    fn need(&self, cx: &mut Ctx, what: &str) {
        cx.error(
            &self.tp,
            format!(
                "controller `{}` needs a `{what}` target",
                self.p.controller.as_str()
            ),
        );
    }
}

pub(super) fn controller(
    cx: &mut Ctx,
    path: &str,
    p: &PhaseRaw,
    robot: Option<&Robot>,
    params: &crate::control::ControlParams,
    frames: &BTreeMap<String, FrameSpec>,
) -> Option<ControllerSpec> {
    let w = Written {
        p,
        tp: format!("{path}.targets"),
    };
    let uses_modes = matches!(
        p.controller,
        ControllerName::HeadPose | ControllerName::TwoPoint
    );
    if p.modes.is_some() && !uses_modes {
        cx.error(
            &format!("{path}.modes"),
            "only `head_pose` and `two_point` phases select wheel modes".into(),
        );
    }
    let spec = match p.controller {
        ControllerName::HeadPose | ControllerName::TwoPoint => {
            pose_controller(cx, path, &w, robot, params, frames)
        }
        ControllerName::ShapeFit => shape_fit(cx, &w),
        ControllerName::JointPose => joint_pose(cx, &w, robot),
        ControllerName::Hold => {
            w.allow(cx, [false; 4]);
            Some(ControllerSpec::Hold)
        }
        ControllerName::LowerHead => lower_head(cx, &w, robot),
    };
    if p.targets.duration_s.is_some() && p.controller != ControllerName::LowerHead {
        cx.error(
            &format!("{path}.targets.duration_s"),
            format!(
                "controller `{}` takes no `duration_s` target (only `lower_head` does)",
                p.controller.as_str()
            ),
        );
    }
    spec
}

/// `head_pose` and `two_point`: the mode set and the head (and tail) targets.
fn pose_controller(
    cx: &mut Ctx,
    path: &str,
    w: &Written,
    robot: Option<&Robot>,
    params: &crate::control::ControlParams,
    frames: &BTreeMap<String, FrameSpec>,
) -> Option<ControllerSpec> {
    let (p, t) = (w.p, &w.p.targets);
    let two = p.controller == ControllerName::TwoPoint;
    w.allow(cx, [true, two, false, false]);
    let phase = if two {
        crate::kinematics::ModelPhase::TwoPoint
    } else {
        crate::kinematics::ModelPhase::HeadPose
    };
    let modes = modes(
        cx,
        &format!("{path}.modes"),
        p.modes.as_ref(),
        robot,
        params,
        phase,
    );
    let head = match &t.head {
        Some(h) => trajectory(cx, &format!("{}.head", w.tp), h, 6, frames),
        None => {
            w.need(cx, "head");
            None
        }
    };
    if two {
        let tail = match &t.tail {
            Some(h) => trajectory(cx, &format!("{}.tail", w.tp), h, 3, frames),
            None => {
                w.need(cx, "tail");
                None
            }
        };
        Some(ControllerSpec::TwoPoint {
            modes: modes?,
            head: head?,
            tail: tail?,
        })
    } else {
        Some(ControllerSpec::HeadPose {
            modes: modes?,
            head: head?,
        })
    }
}

/// `shape_fit`: the curve and the speed along it.
fn shape_fit(cx: &mut Ctx, w: &Written) -> Option<ControllerSpec> {
    let t = &w.p.targets;
    w.allow(cx, [false, false, false, true]);
    let speed_m_s = match t.speed_m_s {
        Some(v) => cx
            .number(&format!("{}.speed_m_s", w.tp), v, Range::Finite)
            .then_some(v),
        None => {
            w.need(cx, "speed_m_s");
            None
        }
    };
    let curve = match &t.curve {
        Some(c) => curve(cx, &format!("{}.curve", w.tp), c, true),
        None => {
            w.need(cx, "curve");
            None
        }
    };
    Some(ControllerSpec::ShapeFit {
        curve: curve?,
        speed_m_s: speed_m_s?,
    })
}

/// `lower_head`: the head part's pitch joints (2, 4, …, 2n_h+2) to 0 over `duration_s`
/// (minimum jerk), every other joint held: what the default `on_abort` does, as a phase.
fn lower_head(cx: &mut Ctx, w: &Written, robot: Option<&Robot>) -> Option<ControllerSpec> {
    w.allow(cx, [false; 4]);
    let duration_s = w.p.targets.duration_s.unwrap_or(LOWER_HEAD_DEFAULT_S);
    cx.number(&format!("{}.duration_s", w.tp), duration_s, Range::Positive);
    let r = robot?;
    Some(ControllerSpec::JointPose(JointTarget {
        joints_rad: vec![0.0; r.joint_count()],
        moved: Some((2..=2 * r.n_h + 2).step_by(2).map(|k| k - 1).collect()),
        duration_s,
        law: TimeLaw::MinimumJerk,
    }))
}

/// `joint_pose`: the joint angles to reach (`to:` every joint, or `move:` only those that
/// change) and how.
fn joint_pose(cx: &mut Ctx, w: &Written, robot: Option<&Robot>) -> Option<ControllerSpec> {
    let t = &w.p.targets;
    w.allow(cx, [false, false, true, false]);
    let Some(j) = &t.joints else {
        w.need(cx, "joints");
        return None;
    };
    let jp = format!("{}.joints", w.tp);
    let (joints_rad, moved) = match (&j.to, &j.moves) {
        (Some(to), None) => (to.iter().map(|a| a.radians()).collect::<Vec<f64>>(), None),
        (None, Some(moves)) => {
            let (q, moved) = joint_moves(cx, &jp, moves, robot)?;
            (q, Some(moved))
        }
        _ => {
            cx.error(
                &jp,
                "give either `to: [every joint]` or `move: { JOINT: angle, .. }` (the joints that change)".into(),
            );
            return None;
        }
    };
    if let (Some(r), None) = (robot, &moved) {
        if joints_rad.len() != r.joint_count() {
            cx.error(
                &format!("{jp}.to"),
                format!(
                    "need {} joint angles for robot `{}`, got {}",
                    r.joint_count(),
                    r.name,
                    joints_rad.len()
                ),
            );
        }
    }
    for (k, q) in joints_rad.iter().enumerate() {
        if moved.as_ref().is_some_and(|m: &Vec<usize>| !m.contains(&k)) {
            continue;
        }
        let range = match robot {
            Some(r) => Range::AbsAtMost(r.joint_limit_rad(k + 1)),
            None => Range::Finite,
        };
        let field = if moved.is_some() {
            format!("{jp}.move.{}", k + 1)
        } else {
            format!("{jp}.to[{k}]")
        };
        cx.number(&field, *q, range);
    }
    cx.number(&format!("{jp}.duration_s"), j.duration_s, Range::Positive);
    Some(ControllerSpec::JointPose(JointTarget {
        joints_rad,
        moved,
        duration_s: j.duration_s,
        law: law(j.law),
    }))
}

/// The goals of `move: { JOINT: angle }`: every joint's slot (0 where it does not move) and
/// the indices that move. Joint numbers run 1..=2n−1.
fn joint_moves(
    cx: &mut Ctx,
    jp: &str,
    moves: &BTreeMap<JointKey, Angle>,
    robot: Option<&Robot>,
) -> Option<(Vec<f64>, Vec<usize>)> {
    let r = robot?;
    let count = r.joint_count();
    let mut q = vec![0.0; count];
    let mut moved = Vec::new();
    for (key, angle) in moves.iter() {
        let number = Some(key.0);
        match number.and_then(|n| usize::try_from(n).ok()) {
            Some(k) if (1..=count).contains(&k) => {
                q[k - 1] = angle.radians();
                moved.push(k - 1);
            }
            _ => cx.error(
                &format!("{jp}.move"),
                format!(
                    "`{}` is not a joint of robot `{}`: joints are numbered 1 to {count}",
                    key.0, r.name
                ),
            ),
        }
    }
    if moved.is_empty() {
        cx.error(&format!("{jp}.move"), "names no joint".into());
        return None;
    }
    moved.sort_unstable();
    Some((q, moved))
}

fn modes(
    cx: &mut Ctx,
    path: &str,
    m: Option<&ModesRaw>,
    robot: Option<&Robot>,
    params: &crate::control::ControlParams,
    phase: crate::kinematics::ModelPhase,
) -> Option<ModeSetChoice> {
    let choice = match m {
        None => ModeSetChoice::Generate(params.candidates),
        Some(m) => mode_choice(cx, path, m)?,
    };
    match robot {
        Some(robot) => check_modes(cx, path, &choice, robot, phase).then_some(choice),
        None => Some(choice),
    }
}

/// The choice a `modes:` value spells, before it is checked against the robot.
fn mode_choice(cx: &mut Ctx, path: &str, m: &ModesRaw) -> Option<ModeSetChoice> {
    match m {
        ModesRaw::Name(n) if n == "all" => Some(ModeSetChoice::All),
        ModesRaw::Name(n) => Some(ModeSetChoice::Named(n.clone())),
        ModesRaw::Map(ModesMapRaw {
            generate: Some(k),
            set: None,
            otherwise: None,
        }) => {
            if *k < 1 {
                cx.error(path, format!("`generate` needs k ≥ 1, got {k}"));
                return None;
            }
            Some(ModeSetChoice::Generate(*k as usize))
        }
        ModesRaw::Map(ModesMapRaw {
            generate: None,
            set: Some(name),
            otherwise: Some(other),
        }) => {
            let otherwise = match other.as_ref() {
                ModesRaw::Map(ModesMapRaw { set: Some(_), .. }) => {
                    cx.error(
                        &format!("{path}.otherwise"),
                        "`otherwise` is `all` or `{ generate: k }`, not another set".into(),
                    );
                    return None;
                }
                o => mode_choice(cx, &format!("{path}.otherwise"), o)?,
            };
            Some(ModeSetChoice::Preferred {
                name: name.clone(),
                otherwise: Box::new(otherwise),
            })
        }
        ModesRaw::Map(_) => {
            cx.error(
                path,
                "write `{ generate: k }` or `{ set: name, otherwise: all | { generate: k } }`"
                    .into(),
            );
            None
        }
    }
}

/// Is `choice` available on `robot` for a controller of model phase `phase`? Reports why not.
fn check_modes(
    cx: &mut Ctx,
    path: &str,
    choice: &ModeSetChoice,
    robot: &Robot,
    phase: crate::kinematics::ModelPhase,
) -> bool {
    let wrong_phase = |cx: &mut Ctx, n: &str, p: crate::kinematics::ModelPhase| {
        cx.error(
            path,
            format!(
                "mode set `{n}` is for phase {}, this controller uses phase {} modes",
                p.number(),
                phase.number()
            ),
        );
        false
    };
    match choice {
        ModeSetChoice::Named(n) => match robot.mode_set(n) {
            None => {
                let known: Vec<&str> = robot.mode_sets.iter().map(|(n, _, _)| n.as_str()).collect();
                cx.error(
                    path,
                    format!(
                        "robot `{}` has no mode set `{n}` (it has: {}; or use `all`, `{{ generate: k }}`, \
                         `{{ set: {n}, otherwise: {{ generate: k }} }}`)",
                        robot.name,
                        if known.is_empty() { "none".to_string() } else { known.join(", ") }
                    ),
                );
                false
            }
            Some((p, _)) if p != phase => wrong_phase(cx, n, p),
            Some(_) => true,
        },
        ModeSetChoice::Preferred { name, otherwise } => match robot.mode_set(name) {
            Some((p, _)) if p != phase => wrong_phase(cx, name, p),
            Some(_) => true,
            // A fallback for robots without the set: up to `k` generated modes (all of them
            // if the robot has fewer admissible), so that it fits short robots too.
            None => match otherwise.as_ref() {
                ModeSetChoice::Generate(_) => {
                    let available =
                        crate::kinematics::mode::enumerate(robot.n, robot.n_h, robot.n_c, phase)
                            .len();
                    if available == 0 {
                        cx.error(
                            &format!("{path}.otherwise"),
                            format!(
                                "robot `{}` has no admissible phase {} mode",
                                robot.name,
                                phase.number()
                            ),
                        );
                    }
                    available > 0
                }
                o => check_modes(cx, &format!("{path}.otherwise"), o, robot, phase),
            },
        },
        ModeSetChoice::Generate(k) => {
            let available =
                crate::kinematics::mode::enumerate(robot.n, robot.n_h, robot.n_c, phase).len();
            if *k > available {
                cx.error(
                    path,
                    format!(
                        "`generate: {k}` asks for more modes than the {available} admissible in phase {}",
                        phase.number()
                    ),
                );
                return false;
            }
            true
        }
        ModeSetChoice::All => true,
    }
}

const HEAD_COMPONENTS: [&str; 6] = ["x", "y", "z", "roll", "pitch", "yaw"];
const TAIL_COMPONENTS: [&str; 3] = ["x", "y", "yaw"];

fn trajectory(
    cx: &mut Ctx,
    path: &str,
    t: &TrajectoryRaw,
    dim: usize,
    frames: &BTreeMap<String, FrameSpec>,
) -> Option<Trajectory> {
    let frame = t.frame.clone().unwrap_or_else(|| "world".into());
    if frame != "world" && !ENTRY_FRAMES.contains(&frame.as_str()) && !frames.contains_key(&frame) {
        cx.error(
            &format!("{path}.frame"),
            format!(
                "unknown frame `{frame}` (declare it under `frames:`, or use world, {})",
                ENTRY_FRAMES.join(", ")
            ),
        );
    }
    let count = usize::from(t.waypoints.is_some())
        + usize::from(t.arc.is_some())
        + usize::from(t.hold.is_some())
        + usize::from(t.rhai.is_some())
        + usize::from(t.teleop.is_some());
    if count != 1 {
        cx.error(
            path,
            "a target needs exactly one of `waypoints`, `arc`, `hold`, `rhai`, `teleop`".into(),
        );
        return None;
    }
    if t.law.is_some() && t.waypoints.is_none() {
        cx.error(
            &format!("{path}.law"),
            "`law` belongs to `waypoints`".into(),
        );
    }
    let kind = if let Some(w) = &t.waypoints {
        waypoints(cx, path, w, t.law, dim)
    } else if let Some(a) = &t.arc {
        arc(cx, path, a, dim)?
    } else if let Some(h) = t.hold {
        if !h {
            cx.error(
                &format!("{path}.hold"),
                "write `hold: true` (or leave it out)".into(),
            );
        }
        TrajectoryKind::Hold
    } else if let Some(r) = &t.rhai {
        TrajectoryKind::Rhai(cx.loc.script(&format!("{path}.rhai"), r))
    } else {
        let names: &[&str] = if dim == 6 {
            &HEAD_COMPONENTS
        } else {
            &TAIL_COMPONENTS
        };
        let mut axes = Vec::new();
        for (key, a) in t.teleop.iter().flatten() {
            match names.iter().position(|n| n == key) {
                Some(component) => {
                    cx.number(&format!("{path}.teleop.{key}.rate"), a.rate, Range::Finite);
                    axes.push(TeleopAxis {
                        component,
                        axis: a.axis.clone(),
                        rate: a.rate,
                    });
                }
                None => cx.error(
                    &format!("{path}.teleop.{key}"),
                    format!("unknown pose component `{key}` (use {})", names.join(", ")),
                ),
            }
        }
        TrajectoryKind::Teleop(axes)
    };
    Some(Trajectory { frame, kind })
}

/// Waypoints of a `dim`-component pose, in increasing time.
fn waypoints(
    cx: &mut Ctx,
    path: &str,
    w: &[WaypointRaw],
    law_raw: Option<LawRaw>,
    dim: usize,
) -> TrajectoryKind {
    let mut points = Vec::new();
    let mut last = -f64::INFINITY;
    for (i, p) in w.iter().enumerate() {
        let wp = format!("{path}.waypoints[{i}]");
        if cx.number(&format!("{wp}.t_s"), p.t_s, Range::NonNegative) && p.t_s <= last {
            cx.error(
                &format!("{wp}.t_s"),
                format!(
                    "waypoint times must increase, got t_s = {} after {last}",
                    p.t_s
                ),
            );
        }
        last = last.max(p.t_s);
        for (k, a) in p.pose.iter().enumerate() {
            cx.number(&format!("{wp}.pose[{k}]"), a.radians(), Range::Finite);
        }
        if p.pose.len() != dim {
            cx.error(
                &wp,
                format!("pose needs {dim} numbers, got {}", p.pose.len()),
            );
        }
        points.push(Waypoint {
            t_s: p.t_s,
            pose: p.pose.iter().map(|a| a.radians()).collect(),
        });
    }
    if points.is_empty() {
        cx.error(
            &format!("{path}.waypoints"),
            "need at least one waypoint".into(),
        );
    }
    TrajectoryKind::Waypoints {
        points,
        law: law(law_raw),
    }
}

/// An arc about an axis (a tail arc turns about the vertical); `None` when its centre or axis
/// is unusable.
fn arc(cx: &mut Ctx, path: &str, a: &ArcRaw, dim: usize) -> Option<TrajectoryKind> {
    let ap = format!("{path}.arc");
    let axis = a.axis.unwrap_or([0.0, 0.0, 1.0]);
    let mut finite = true;
    for (key, v) in [("center_m", a.center_m), ("axis", axis)] {
        for (i, x) in v.iter().enumerate() {
            finite &= cx.number(&format!("{ap}.{key}[{i}]"), *x, Range::Finite);
        }
    }
    for (key, v) in [
        ("from", a.from.radians()),
        ("to", a.to.radians()),
        ("along_axis_m", a.along_axis_m.unwrap_or(0.0)),
    ] {
        cx.number(&format!("{ap}.{key}"), v, Range::Finite);
    }
    for (i, o) in a.orientation.iter().enumerate() {
        cx.number(
            &format!("{ap}.orientation[{i}]"),
            o.radians(),
            Range::Finite,
        );
    }
    if !finite {
        return None;
    }
    let norm = axis.iter().map(|v| v * v).sum::<f64>().sqrt();
    if !(norm.is_finite() && norm > 1e-9) {
        cx.error(
            &format!("{ap}.axis"),
            "the axis must be a non-zero vector".into(),
        );
        return None;
    }
    if dim == 3 && (axis[0].abs() > 1e-9 || axis[1].abs() > 1e-9) {
        cx.error(
            &format!("{ap}.axis"),
            "a tail arc turns about the vertical axis".into(),
        );
    }
    cx.number(&format!("{ap}.radius_m"), a.radius_m, Range::Positive);
    cx.number(&format!("{ap}.duration_s"), a.duration_s, Range::Positive);
    let want = if dim == 6 { 3 } else { 1 };
    if a.orientation.len() != want {
        cx.error(
            &format!("{ap}.orientation"),
            format!(
                "need {want} angle(s) ({}), got {}",
                if dim == 6 { "R, P, Y" } else { "Y" },
                a.orientation.len()
            ),
        );
    }
    Some(TrajectoryKind::Arc(ArcSpec {
        center_m: a.center_m,
        axis: [axis[0] / norm, axis[1] / norm, axis[2] / norm],
        radius_m: a.radius_m,
        from_rad: a.from.radians(),
        to_rad: a.to.radians(),
        along_axis_m: a.along_axis_m.unwrap_or(0.0),
        orientation_rad: a.orientation.iter().map(|x| x.radians()).collect(),
        turn: a.turn.unwrap_or(true),
        duration_s: a.duration_s,
        law: law(a.law),
    }))
}

fn curve(cx: &mut Ctx, path: &str, c: &CurveRaw, allow_own: bool) -> Option<Curve> {
    let count = usize::from(c.serpenoid.is_some())
        + usize::from(c.segments.is_some())
        + usize::from(c.own_shape.is_some());
    if count != 1 {
        cx.error(
            path,
            "a curve needs exactly one of `serpenoid`, `segments`, `own_shape`".into(),
        );
        return None;
    }
    if c.start_s_m.is_some() && c.segments.is_none() {
        cx.error(
            &format!("{path}.start_s_m"),
            "`start_s_m` belongs to `segments`".into(),
        );
    }
    if let Some(s) = &c.serpenoid {
        let sp = format!("{path}.serpenoid");
        for (key, v) in [
            ("amplitude_per_m", s.amplitude_per_m),
            ("spatial_frequency_rad_m", s.spatial_frequency_rad_m),
            ("phase", s.phase.map(|a| a.radians()).unwrap_or(0.0)),
            ("bias_per_m", s.bias_per_m.unwrap_or(0.0)),
        ] {
            cx.number(&format!("{sp}.{key}"), v, Range::Finite);
        }
        Some(Curve::Serpenoid {
            amplitude_per_m: s.amplitude_per_m,
            spatial_frequency_rad_m: s.spatial_frequency_rad_m,
            phase_rad: s.phase.map(|a| a.radians()).unwrap_or(0.0),
            bias_per_m: s.bias_per_m.unwrap_or(0.0),
            pitch: s.plane == Some(PlaneRaw::Pitch),
        })
    } else if let Some(segs) = &c.segments {
        if segs.is_empty() {
            cx.error(
                &format!("{path}.segments"),
                "need at least one segment".into(),
            );
        }
        let mut segments = Vec::new();
        if let Some(s0) = c.start_s_m {
            cx.number(&format!("{path}.start_s_m"), s0, Range::Finite);
        }
        for (i, s) in segs.iter().enumerate() {
            let sp = format!("{path}.segments[{i}]");
            cx.number(&format!("{sp}.length_m"), s.length_m, Range::Positive);
            for (key, v) in [
                ("kappa_yaw_per_m", s.kappa_yaw_per_m),
                ("kappa_pitch_per_m", s.kappa_pitch_per_m),
            ] {
                cx.number(&format!("{sp}.{key}"), v.unwrap_or(0.0), Range::Finite);
            }
            segments.push(CurveSegment {
                length_m: s.length_m,
                kappa_yaw_per_m: s.kappa_yaw_per_m.unwrap_or(0.0),
                kappa_pitch_per_m: s.kappa_pitch_per_m.unwrap_or(0.0),
            });
        }
        Some(Curve::Segments {
            start_s_m: c.start_s_m.unwrap_or(0.0),
            segments,
        })
    } else {
        if !allow_own {
            cx.error(
                &format!("{path}.own_shape"),
                "`own_shape` cannot extend itself".into(),
            );
            return None;
        }
        let own = c.own_shape.clone().unwrap_or_default();
        let extend = match &own.extend {
            Some(e) => Some(Box::new(curve(
                cx,
                &format!("{path}.own_shape.extend"),
                e,
                false,
            )?)),
            None => None,
        };
        Some(Curve::OwnShape { extend })
    }
}
