//! From the file as written ([`MissionFile`]) to the validated [`Mission`], collecting every
//! problem as a [`Diagnostic`] instead of stopping at the first.
//!
//! Positions come from a [`Locator`], which each front end implements: the YAML front end from
//! its source map (field path → line/column), the Rhai front end from the position of the
//! `m.phase(..)` call and a search for inline script text.

use std::collections::{BTreeMap, VecDeque};
use std::path::{Component, Path, PathBuf};

use super::diagnostic::Diagnostic;
use super::raw::*;
use super::script::stdlib_dir;
use super::spec::*;
use crate::robot::Robot;

/// Positions of fields and inline scripts in the mission file.
pub(crate) trait Locator {
    /// The mission file.
    fn file(&self) -> &Path;
    /// Line and column of a field path such as `phases[1].transitions[0].next`; the nearest
    /// located ancestor when the path itself is not located; `(0, 0)` when nothing is.
    fn locate(&self, path: &str) -> (usize, usize);
    /// An inline script at a field path, with the origin of its first character.
    fn script(&self, path: &str, text: &str) -> Script;
}

struct Ctx<'a> {
    loc: &'a dyn Locator,
    diags: Vec<Diagnostic>,
}

impl Ctx<'_> {
    fn error(&mut self, path: &str, message: String) {
        let (line, column) = self.loc.locate(path);
        self.diags
            .push(Diagnostic::error(self.loc.file(), line, column, message));
    }
    fn warning(&mut self, path: &str, message: String) {
        let (line, column) = self.loc.locate(path);
        self.diags
            .push(Diagnostic::warning(self.loc.file(), line, column, message));
    }
    fn origin(&self, path: &str) -> Origin {
        let (line, column) = self.loc.locate(path);
        Origin {
            file: self.loc.file().to_path_buf(),
            line,
            column,
        }
    }
}

/// Resolves `rel` against the mission folder. Absolute paths are kept.
pub(crate) fn resolve_path(mission_file: &Path, rel: &str) -> PathBuf {
    let dir = mission_file.parent().unwrap_or(Path::new(""));
    dir.join(rel)
}

/// Is `rel` a plain relative path that stays inside its folder (no `..`, not absolute)?
pub(crate) fn stays_inside(rel: &str) -> bool {
    Path::new(rel)
        .components()
        .all(|c| matches!(c, Component::Normal(_) | Component::CurDir))
}

/// Validates a parsed mission. Returns the mission — complete only when there are no errors
/// (an invalid controller reads as `hold`) — and every diagnostic (errors and warnings) found.
pub(crate) fn validate(f: &MissionFile, loc: &dyn Locator) -> (Mission, Vec<Diagnostic>) {
    let mut cx = Ctx {
        loc,
        diags: Vec::new(),
    };
    let file = loc.file().to_path_buf();
    if f.name.trim().is_empty() {
        cx.error("name", "the mission needs a name".into());
    }
    let robot_path = resolve_path(&file, &f.robot);
    let robot = match Robot::load(&robot_path) {
        Ok(r) => Some(r),
        Err(e) => {
            cx.error("robot", format!("robot file: {e}"));
            None
        }
    };
    let params = f.params.clone().unwrap_or_default();
    if let Err(e) = params.validate() {
        cx.error(&format!("params.{}", e.field), e.to_string());
    }
    let stdlib = stdlib_dir(&file);
    for (i, name) in f.stdlib.iter().enumerate() {
        let ok = stays_inside(name)
            && stdlib
                .as_ref()
                .is_some_and(|d| d.join(format!("{name}.rhai")).is_file());
        if !ok {
            cx.error(
                &format!("stdlib[{i}]"),
                format!("no stdlib module `{name}` (looked for stdlib/{name}.rhai)"),
            );
        }
    }
    let script_path = f.script.as_ref().map(|s| {
        if !stays_inside(s) {
            cx.error(
                "script",
                format!("the mission script `{s}` must be inside the mission folder"),
            );
        } else if !resolve_path(&file, s).is_file() {
            cx.error("script", format!("mission script `{s}` not found"));
        }
        resolve_path(&file, s)
    });
    let mut frames = BTreeMap::new();
    for (name, fr) in &f.frames {
        let path = format!("frames.{name}");
        if name == "world" {
            cx.error(&path, "`world` is built in and cannot be redefined".into());
        }
        let fixed = fr.x_m.is_some() || fr.y_m.is_some() || fr.z_m.is_some() || fr.yaw.is_some();
        match (&fr.world, fixed) {
            (Some(w), false) => {
                frames.insert(name.clone(), FrameSpec::World { name: w.clone() });
            }
            (None, true) => {
                frames.insert(
                    name.clone(),
                    FrameSpec::Fixed(FramePose {
                        x_m: fr.x_m.unwrap_or(0.0),
                        y_m: fr.y_m.unwrap_or(0.0),
                        z_m: fr.z_m.unwrap_or(0.0),
                        yaw_rad: fr.yaw.map(|a| a.radians()).unwrap_or(0.0),
                    }),
                );
            }
            _ => cx.error(
                &path,
                "a frame is either `{ world: NAME }` or a measured `{ x_m, y_m, z_m, yaw }`".into(),
            ),
        }
    }
    if f.phases.is_empty() {
        cx.error("phases", "a mission needs at least one phase".into());
    }
    let names: Vec<&str> = f.phases.iter().map(|p| p.name.as_str()).collect();
    let mut phases = Vec::new();
    for (i, p) in f.phases.iter().enumerate() {
        let path = format!("phases[{i}]");
        if matches!(p.name.as_str(), "done" | "abort" | "") {
            cx.error(
                &format!("{path}.name"),
                format!("`{}` cannot be a phase name", p.name),
            );
        }
        if names[..i].contains(&p.name.as_str()) {
            cx.error(
                &format!("{path}.name"),
                format!("phase `{}` is defined twice", p.name),
            );
        }
        let controller = controller(&mut cx, &path, p, robot.as_ref(), &params, &frames);
        let hook = |cx: &mut Ctx, key: &str, s: &Option<String>| {
            s.as_ref()
                .map(|text| cx.loc.script(&format!("{path}.{key}"), text))
        };
        let hooks = Hooks {
            on_enter: hook(&mut cx, "on_enter", &p.on_enter),
            on_tick: hook(&mut cx, "on_tick", &p.on_tick),
            on_exit: hook(&mut cx, "on_exit", &p.on_exit),
            on_abort: hook(&mut cx, "on_abort", &p.on_abort),
        };
        let mut transitions = Vec::new();
        for (j, t) in p.transitions.iter().enumerate() {
            let tp = format!("{path}.transitions[{j}]");
            if let Some(t) = transition(&mut cx, &tp, t, &names) {
                transitions.push(t);
            }
        }
        phases.push(Phase {
            name: p.name.clone(),
            controller: controller.unwrap_or(ControllerSpec::Hold),
            hooks,
            transitions,
            origin: cx.origin(&path),
        });
    }
    // Reachability from the first phase.
    if !phases.is_empty() {
        let mut seen = vec![false; phases.len()];
        let mut queue = VecDeque::from([0usize]);
        seen[0] = true;
        while let Some(i) = queue.pop_front() {
            for t in &phases[i].transitions {
                if let Next::Phase { index, .. } = t.next {
                    if !seen[index] {
                        seen[index] = true;
                        queue.push_back(index);
                    }
                }
            }
        }
        for (i, p) in phases.iter().enumerate() {
            if !seen[i] {
                cx.warning(
                    &format!("phases[{i}].name"),
                    format!(
                        "phase `{}` is unreachable from the first phase `{}`",
                        p.name, phases[0].name
                    ),
                );
            }
        }
    }
    let expect = f.expect.as_ref().map(|e| {
        if let Some(d) = e.max_duration_s {
            if !(d.is_finite() && d > 0.0) {
                cx.error("expect.max_duration_s", format!("must be > 0, got {d}"));
            }
        }
        Expect {
            outcome: match e.outcome {
                OutcomeRaw::Passed => Outcome::Passed,
                OutcomeRaw::Failed => Outcome::Failed,
                OutcomeRaw::Aborted => Outcome::Aborted,
            },
            max_duration_s: e.max_duration_s,
        }
    });
    let start = f.start.as_ref().map(|st| {
        let frame = st.frame.clone().unwrap_or_else(|| "world".into());
        if frame != "world" && !frames.contains_key(&frame) {
            cx.error("start.frame", format!("unknown frame `{frame}`"));
        }
        let joints_rad: Vec<f64> = st.joints.iter().map(|a| a.radians()).collect();
        if let Some(r) = &robot {
            if joints_rad.len() != r.joint_count() {
                cx.error("start.joints", format!("needs {} joint angles (2n − 1), got {}", r.joint_count(), joints_rad.len()));
            }
            for (k0, a) in joints_rad.iter().enumerate() {
                if !(a.is_finite() && a.abs() <= r.joint_limit_rad(k0 + 1)) {
                    cx.error(&format!("start.joints[{k0}]"), format!("{a} rad is beyond the joint limit"));
                }
            }
        }
        let yaw = st.base_yaw.radians();
        if !(st.base_xy_m.iter().all(|v| v.is_finite()) && yaw.is_finite()) {
            cx.error("start", "base pose must be finite numbers".into());
        }
        Start { frame, base_x_m: st.base_xy_m[0], base_y_m: st.base_xy_m[1], base_yaw_rad: yaw, joints_rad }
    });
    let mission = Mission {
        name: f.name.clone(),
        origin: Origin {
            file: file.clone(),
            line: 1,
            column: 1,
        },
        hardware: f.hardware,
        robot_path,
        world_path: f.world.as_ref().map(|w| resolve_path(&file, w)),
        params,
        stdlib: f.stdlib.clone(),
        script_path,
        frames,
        phases,
        expect,
        start,
    };
    (mission, cx.diags)
}

fn law(l: Option<LawRaw>) -> TimeLaw {
    match l {
        Some(LawRaw::Linear) => TimeLaw::Linear,
        Some(LawRaw::MinJerk) | None => TimeLaw::MinimumJerk,
    }
}

fn transition(cx: &mut Ctx, path: &str, t: &TransitionRaw, names: &[&str]) -> Option<Transition> {
    let count = usize::from(t.when.is_some())
        + usize::from(t.timeout_s.is_some())
        + usize::from(t.button.is_some());
    if count != 1 {
        cx.error(
            path,
            "a transition needs exactly one of `when`, `timeout_s`, `button`".into(),
        );
        return None;
    }
    let trigger = if let Some(w) = &t.when {
        Trigger::When(cx.loc.script(&format!("{path}.when"), w))
    } else if let Some(after_s) = t.timeout_s {
        if !(after_s.is_finite() && after_s >= 0.0) {
            cx.error(
                &format!("{path}.timeout_s"),
                format!("must be ≥ 0 s, got {after_s}"),
            );
        }
        Trigger::Timeout { after_s }
    } else {
        Trigger::Button(t.button.clone().unwrap_or_default())
    };
    let next = match t.next.as_str() {
        "done" => Next::Done,
        "abort" => Next::Abort {
            reason: t
                .reason
                .clone()
                .unwrap_or_else(|| "aborted by a transition".into()),
        },
        name => match names.iter().position(|n| *n == name) {
            Some(index) => Next::Phase {
                index,
                name: name.to_string(),
            },
            None => {
                cx.error(
                    &format!("{path}.next"),
                    format!(
                        "transition to unknown phase `{name}` (phases: {}; or `done`, `abort`)",
                        names.join(", ")
                    ),
                );
                return None;
            }
        },
    };
    if t.reason.is_some() && !matches!(next, Next::Abort { .. }) {
        cx.error(
            &format!("{path}.reason"),
            "`reason` belongs to `next: abort` only".into(),
        );
    }
    Some(Transition {
        trigger,
        next,
        origin: cx.origin(path),
    })
}

fn controller(
    cx: &mut Ctx,
    path: &str,
    p: &PhaseRaw,
    robot: Option<&Robot>,
    params: &crate::control::ControlParams,
    frames: &BTreeMap<String, FrameSpec>,
) -> Option<ControllerSpec> {
    let t = &p.targets;
    let tp = format!("{path}.targets");
    let allow = |cx: &mut Ctx, head: bool, tail: bool, joints: bool, curve: bool| {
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
                    &format!("{tp}.{name}"),
                    format!(
                        "controller `{}` takes no `{name}` target",
                        p.controller.as_str()
                    ),
                );
            }
        }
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
    let need = |cx: &mut Ctx, what: &str| {
        cx.error(
            &tp,
            format!(
                "controller `{}` needs a `{what}` target",
                p.controller.as_str()
            ),
        );
    };
    match p.controller {
        ControllerName::HeadPose | ControllerName::TwoPoint => {
            let two = p.controller == ControllerName::TwoPoint;
            allow(cx, true, two, false, false);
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
                Some(h) => trajectory(cx, &format!("{tp}.head"), h, 6, frames),
                None => {
                    need(cx, "head");
                    None
                }
            };
            if two {
                let tail = match &t.tail {
                    Some(h) => trajectory(cx, &format!("{tp}.tail"), h, 3, frames),
                    None => {
                        need(cx, "tail");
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
        ControllerName::ShapeFit => {
            allow(cx, false, false, false, true);
            let speed_m_s = match t.speed_m_s {
                Some(v) if v.is_finite() => Some(v),
                Some(v) => {
                    cx.error(
                        &format!("{tp}.speed_m_s"),
                        format!("must be finite, got {v}"),
                    );
                    None
                }
                None => {
                    need(cx, "speed_m_s");
                    None
                }
            };
            let curve = match &t.curve {
                Some(c) => curve(cx, &format!("{tp}.curve"), c, true),
                None => {
                    need(cx, "curve");
                    None
                }
            };
            Some(ControllerSpec::ShapeFit {
                curve: curve?,
                speed_m_s: speed_m_s?,
            })
        }
        ControllerName::JointPose => {
            allow(cx, false, false, true, false);
            let Some(j) = &t.joints else {
                need(cx, "joints");
                return None;
            };
            let jp = format!("{tp}.joints");
            let joints_rad: Vec<f64> = j.to.iter().map(|a| a.radians()).collect();
            if let Some(r) = robot {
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
                for (k, q) in joints_rad.iter().enumerate() {
                    if q.abs() > r.joint_limit_rad(k + 1) {
                        cx.error(
                            &format!("{jp}.to"),
                            format!("joint {} angle {q:.3} rad exceeds its limit", k + 1),
                        );
                    }
                }
            }
            if !(j.duration_s.is_finite() && j.duration_s > 0.0) {
                cx.error(&format!("{jp}.duration_s"), "must be > 0 s".into());
            }
            Some(ControllerSpec::JointPose(JointTarget {
                joints_rad,
                duration_s: j.duration_s,
                law: law(j.law),
            }))
        }
        ControllerName::Hold => {
            allow(cx, false, false, false, false);
            Some(ControllerSpec::Hold)
        }
    }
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
        Some(ModesRaw::Name(n)) if n == "all" => ModeSetChoice::All,
        Some(ModesRaw::Name(n)) => ModeSetChoice::Named(n.clone()),
        Some(ModesRaw::Generate(g)) => {
            if g.generate < 1 {
                cx.error(path, format!("`generate` needs k ≥ 1, got {}", g.generate));
                return None;
            }
            ModeSetChoice::Generate(g.generate as usize)
        }
    };
    let robot = robot?;
    match &choice {
        ModeSetChoice::Named(n) => match robot.mode_set(n) {
            None => {
                let known: Vec<&str> = robot.mode_sets.iter().map(|(n, _, _)| n.as_str()).collect();
                cx.error(
                    path,
                    format!(
                        "robot `{}` has no mode set `{n}` (it has: {}; or use `all`, `{{ generate: k }}`)",
                        robot.name,
                        if known.is_empty() { "none".to_string() } else { known.join(", ") }
                    ),
                );
                return None;
            }
            Some((p, _)) if p != phase => {
                cx.error(
                    path,
                    format!(
                        "mode set `{n}` is for phase {}, this controller uses phase {} modes",
                        p.number(),
                        phase.number()
                    ),
                );
                return None;
            }
            Some(_) => {}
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
                return None;
            }
        }
        ModeSetChoice::All => {}
    }
    Some(choice)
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
    if frame != "world" && !frames.contains_key(&frame) {
        cx.error(
            &format!("{path}.frame"),
            format!("unknown frame `{frame}` (declare it under `frames:`)"),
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
        let mut points = Vec::new();
        let mut last = -f64::INFINITY;
        for (i, p) in w.iter().enumerate() {
            let wp = format!("{path}.waypoints[{i}]");
            if !(p.t_s.is_finite() && p.t_s >= 0.0 && p.t_s > last) {
                cx.error(
                    &wp,
                    format!(
                        "waypoint times must be ≥ 0 and increasing, got t_s = {}",
                        p.t_s
                    ),
                );
            }
            last = p.t_s;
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
            law: law(t.law),
        }
    } else if let Some(a) = &t.arc {
        let ap = format!("{path}.arc");
        let axis = a.axis.unwrap_or([0.0, 0.0, 1.0]);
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
        if !(a.radius_m.is_finite() && a.radius_m > 0.0) {
            cx.error(
                &format!("{ap}.radius_m"),
                format!("must be > 0 m, got {}", a.radius_m),
            );
        }
        if !(a.duration_s.is_finite() && a.duration_s > 0.0) {
            cx.error(
                &format!("{ap}.duration_s"),
                format!("must be > 0 s, got {}", a.duration_s),
            );
        }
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
        TrajectoryKind::Arc(ArcSpec {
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
        })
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
                    if !a.rate.is_finite() {
                        cx.error(
                            &format!("{path}.teleop.{key}.rate"),
                            "must be finite".into(),
                        );
                    }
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
        let all = [
            s.amplitude_per_m,
            s.spatial_frequency_rad_m,
            s.bias_per_m.unwrap_or(0.0),
        ];
        if all.iter().any(|v| !v.is_finite()) {
            cx.error(
                &format!("{path}.serpenoid"),
                "parameters must be finite".into(),
            );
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
        for (i, s) in segs.iter().enumerate() {
            if !(s.length_m.is_finite() && s.length_m > 0.0) {
                cx.error(
                    &format!("{path}.segments[{i}].length_m"),
                    format!("must be > 0 m, got {}", s.length_m),
                );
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
