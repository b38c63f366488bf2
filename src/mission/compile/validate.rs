//! From the file as written ([`MissionFile`]) to the validated [`Mission`], collecting every
//! problem as a [`Diagnostic`] instead of stopping at the first.
//!
//! Positions come from a [`Locator`], which each front end implements: the YAML front end from
//! its source map (field path → line/column), the Rhai front end from the position of the
//! `m.phase(..)` call and a search for inline script text.

use std::collections::{BTreeMap, VecDeque};
use std::path::{Path, PathBuf};

use super::context::{Ctx, Locator};
use super::diagnostic::Diagnostic;
use super::raw::*;
use super::source_map::SourceMap;
use super::validate_targets::controller;
use crate::backend::sim::{SimError, World};
use crate::control::ControlParams;
use crate::mission::script::{stays_inside, stdlib_module};
use crate::mission::spec::*;
use crate::number::Range;
use crate::robot::{Posture, Robot, RobotError};

impl Ctx<'_> {
    /// An error in another file the mission names (robot, world): at `line:column` of that
    /// file if given, else at the field path `field` placed in that file, else at the
    /// mission's own field `here`.
    fn error_in(&mut self, here: &str, file: &Path, at: FileSpot, message: String) {
        let (line, column) = match at {
            FileSpot::Position(l, c) => (l, c),
            FileSpot::Field(field) => match std::fs::read_to_string(file) {
                Ok(text) => SourceMap::new(file, &text).position(field),
                Err(_) => (0, 0),
            },
        };
        if line == 0 {
            self.error(here, format!("{}: {message}", file.display()));
        } else {
            self.diags
                .push(Diagnostic::error(file, line, column, message));
        }
    }
    fn origin(&self, path: &str) -> Origin {
        let (line, column) = self.loc.locate(path);
        Origin::new(self.loc.file(), line, column)
    }
}

/// Where in another file an error is.
enum FileSpot<'a> {
    Position(usize, usize),
    Field(&'a str),
}

/// Reports a robot-file error in the robot file, at the field it names.
fn robot_error(cx: &mut Ctx, e: &RobotError) {
    match e {
        RobotError::Io { .. } => cx.error("robot", format!("robot file: {e}")),
        RobotError::Parse { origin, message } => cx.error_in(
            "robot",
            &origin.file,
            FileSpot::Position(origin.line, origin.column),
            message.clone(),
        ),
        RobotError::Invalid {
            path,
            field,
            message,
        } => cx.error_in(
            "robot",
            path,
            FileSpot::Field(field),
            format!("{field}: {message}"),
        ),
    }
}

/// Loads the world file and reports its errors in it, at the field they name.
fn world_check(cx: &mut Ctx, path: &Path) {
    match World::load(path) {
        Ok(_) => {}
        Err(SimError::WorldParse { origin, message }) => cx.error_in(
            "world",
            &origin.file,
            FileSpot::Position(origin.line, origin.column),
            message,
        ),
        Err(SimError::WorldInvalid {
            path,
            field,
            message,
        }) => cx.error_in(
            "world",
            &path,
            FileSpot::Field(&field),
            format!("{field}: {message}"),
        ),
        Err(e) => cx.error("world", format!("world file: {e}")),
    }
}

/// The controller parameters' numbers, each at its own field (`docs/missions.md`).
fn params_check(cx: &mut Ctx, p: &ControlParams) {
    let mut ok = true;
    for (i, k) in p.k_p.iter().enumerate() {
        ok &= cx.number(&format!("params.k_p[{i}]"), *k, Range::NonNegative);
    }
    for (i, w) in p.w_v.iter().enumerate() {
        ok &= cx.number(&format!("params.w_v[{i}]"), *w, Range::NonNegative);
    }
    let pi = std::f64::consts::PI;
    ok &= cx.number("params.k_v", p.k_v, Range::NonNegative);
    ok &= cx.number("params.t_s", p.t_s, Range::Positive);
    if p.t_s.is_finite() {
        ok &= cx.number("params.t_sigma_s", p.t_sigma_s, Range::AtLeast(p.t_s));
    }
    ok &= cx.number("params.u_lim", p.u_lim, Range::Positive);
    ok &= cx.number("params.c_yaw_rad", p.c_yaw_rad, Range::Closed(0.0, pi));
    ok &= cx.number("params.c_pitch_rad", p.c_pitch_rad, Range::Closed(0.0, pi));
    ok &= cx.number("params.fd_step_rad", p.fd_step_rad, Range::Open(0.0, 1e-2));
    ok &= cx.number("params.blend_in_s", p.blend_in_s, Range::NonNegative);
    // What the numbers alone do not say (the length of `k_p`, `candidates`).
    if ok {
        if let Err(e) = p.validate() {
            cx.error(&format!("params.{}", e.field), e.to_string());
        }
    }
}

/// Resolves `rel` against the mission folder. Absolute paths are kept.
pub(crate) fn resolve_path(mission_file: &Path, rel: &str) -> PathBuf {
    let dir = mission_file.parent().unwrap_or(Path::new(""));
    dir.join(rel)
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
            robot_error(&mut cx, &e);
            None
        }
    };
    if let Some(w) = &f.world {
        world_check(&mut cx, &resolve_path(&file, w));
    }
    let params = f.params.clone().unwrap_or_default();
    params_check(&mut cx, &params);
    stdlib_check(&mut cx, &file, &f.stdlib);
    let script_path = f.script.as_ref().map(|s| script_check(&mut cx, &file, s));
    let frames = frames(&mut cx, f);
    if f.phases.is_empty() {
        cx.error("phases", "a mission needs at least one phase".into());
    }
    let names: Vec<&str> = f.phases.iter().map(|p| p.name.as_str()).collect();
    let phases: Vec<Phase> = f
        .phases
        .iter()
        .enumerate()
        .map(|(i, p)| phase(&mut cx, i, p, &names, robot.as_ref(), &params, &frames))
        .collect();
    reachability(&mut cx, &phases);
    let expect = f.expect.as_ref().map(|e| expect(&mut cx, e));
    let start = f
        .start
        .as_ref()
        .and_then(|st| start(&mut cx, st, &frames, robot.as_ref()));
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
        estimate: f.estimate,
    };
    (mission, cx.diags)
}

/// Every `stdlib:` module names a file of `stdlib/`.
fn stdlib_check(cx: &mut Ctx, file: &Path, names: &[String]) {
    for (i, name) in names.iter().enumerate() {
        if stdlib_module(file, name).is_none() {
            cx.error(
                &format!("stdlib[{i}]"),
                format!(
                    "no stdlib module `{name}` (looked for stdlib/{name}.rhai in ${}, the mission's folders and the shipped stdlib)",
                    crate::mission::script::STDLIB_ENV
                ),
            );
        }
    }
}

/// The mission script: inside the mission folder, and there.
fn script_check(cx: &mut Ctx, file: &Path, s: &str) -> PathBuf {
    if !stays_inside(s) {
        cx.error(
            "script",
            format!("the mission script `{s}` must be inside the mission folder"),
        );
    } else if !resolve_path(file, s).is_file() {
        cx.error("script", format!("mission script `{s}` not found"));
    }
    resolve_path(file, s)
}

/// The mission's named frames.
fn frames(cx: &mut Ctx, f: &MissionFile) -> BTreeMap<String, FrameSpec> {
    let mut frames = BTreeMap::new();
    for (name, fr) in &f.frames {
        let path = format!("frames.{name}");
        if name == "world" || crate::mission::spec::ENTRY_FRAMES.contains(&name.as_str()) {
            cx.error(
                &path,
                format!("`{name}` is built in and cannot be redefined"),
            );
        }
        let fixed = fr.x_m.is_some() || fr.y_m.is_some() || fr.z_m.is_some() || fr.yaw.is_some();
        match (&fr.world, fixed) {
            (Some(w), false) => {
                if f.hardware {
                    cx.error(
                        &path,
                        format!("a hardware mission has no world to take frame `{name}` from; give its measured pose {{ x_m, y_m, z_m, yaw }}"),
                    );
                } else if f.world.is_none() {
                    cx.warning(
                        &path,
                        format!("frame `{name}` comes from the world, but the mission names no `world` file"),
                    );
                }
                frames.insert(name.clone(), FrameSpec::World { name: w.clone() });
            }
            (None, true) => {
                for (key, v) in [("x_m", fr.x_m), ("y_m", fr.y_m), ("z_m", fr.z_m)] {
                    cx.number(&format!("{path}.{key}"), v.unwrap_or(0.0), Range::Finite);
                }
                let yaw = fr.yaw.map(|a| a.radians()).unwrap_or(0.0);
                cx.number(&format!("{path}.yaw"), yaw, Range::Finite);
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
    frames
}

/// One phase: its name, controller, hooks and transitions.
fn phase(
    cx: &mut Ctx,
    i: usize,
    p: &PhaseRaw,
    names: &[&str],
    robot: Option<&Robot>,
    params: &ControlParams,
    frames: &BTreeMap<String, FrameSpec>,
) -> Phase {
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
    let controller = controller(cx, &path, p, robot, params, frames);
    let hook = |cx: &mut Ctx, key: &str, s: &Option<String>| {
        s.as_ref()
            .map(|text| cx.loc.script(&format!("{path}.{key}"), text))
    };
    let hooks = Hooks {
        on_enter: hook(cx, "on_enter", &p.on_enter),
        on_tick: hook(cx, "on_tick", &p.on_tick),
        on_exit: hook(cx, "on_exit", &p.on_exit),
        on_abort: hook(cx, "on_abort", &p.on_abort),
    };
    let mut transitions = Vec::new();
    for (j, t) in p.transitions.iter().enumerate() {
        let tp = format!("{path}.transitions[{j}]");
        if let Some(t) = transition(cx, &tp, t, names) {
            transitions.push(t);
        }
    }
    Phase {
        name: p.name.clone(),
        controller: controller.unwrap_or(ControllerSpec::Hold),
        hooks,
        transitions,
        origin: cx.origin(&path),
    }
}

/// A warning for every phase the first phase does not reach.
fn reachability(cx: &mut Ctx, phases: &[Phase]) {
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
}

/// The expected outcome of `serpens test`.
fn expect(cx: &mut Ctx, e: &ExpectRaw) -> Expect {
    if let Some(d) = e.max_duration_s {
        cx.number("expect.max_duration_s", d, Range::Positive);
    }
    Expect {
        outcome: match e.outcome {
            OutcomeRaw::Passed => Outcome::Passed,
            OutcomeRaw::Failed => Outcome::Failed,
            OutcomeRaw::Aborted => Outcome::Aborted,
        },
        max_duration_s: e.max_duration_s,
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
        cx.number(&format!("{path}.timeout_s"), after_s, Range::NonNegative);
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

/// The mission's start: a posture, or the door library's (`start: { door: {..} }`).
fn start(
    cx: &mut Ctx,
    st: &StartRaw,
    frames: &BTreeMap<String, FrameSpec>,
    robot: Option<&Robot>,
) -> Option<MissionStart> {
    if let Some(d) = &st.door {
        if st.frame.is_some()
            || st.base_xy_m.is_some()
            || st.base_yaw.is_some()
            || st.joints.is_some()
        {
            cx.error(
                "start.door",
                "a door start computes the posture: give `door` alone, without frame, base_xy_m, base_yaw or joints".into(),
            );
        }
        let gap = d.hook_gap_m.unwrap_or(0.06);
        cx.number("start.door.hook_gap_m", gap, Range::NonNegative);
        return Some(MissionStart::Door { hook_gap_m: gap });
    }
    let frame = st.frame.clone().unwrap_or_else(|| "world".into());
    if frame != "world" && !frames.contains_key(&frame) {
        cx.error("start.frame", format!("unknown frame `{frame}`"));
    }
    let (Some(xy), Some(yaw), Some(joints)) = (&st.base_xy_m, &st.base_yaw, &st.joints) else {
        cx.error(
            "start",
            "needs base_xy_m, base_yaw and joints (or `door: {}` for the door start)".into(),
        );
        return None;
    };
    let joints_rad: Vec<f64> = joints.iter().map(|a| a.radians()).collect();
    if let Some(r) = robot {
        if joints_rad.len() != r.joint_count() {
            cx.error(
                "start.joints",
                format!(
                    "needs {} joint angles (2n − 1), got {}",
                    r.joint_count(),
                    joints_rad.len()
                ),
            );
        }
    }
    for (k0, a) in joints_rad.iter().enumerate() {
        let range = match robot {
            Some(r) => Range::AbsAtMost(r.joint_limit_rad(k0 + 1)),
            None => Range::Finite,
        };
        cx.number(&format!("start.joints[{k0}]"), *a, range);
    }
    let yaw = yaw.radians();
    for (i, v) in xy.iter().enumerate() {
        cx.number(&format!("start.base_xy_m[{i}]"), *v, Range::Finite);
    }
    cx.number("start.base_yaw", yaw, Range::Finite);
    Some(MissionStart::Posture(Start {
        frame,
        posture: Posture {
            base_x_m: xy[0],
            base_y_m: xy[1],
            base_yaw_rad: yaw,
            joints_rad: Some(joints_rad),
        },
    }))
}
