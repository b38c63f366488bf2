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
use super::validate_targets::controller;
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

/// The validation context: the locator and the diagnostics so far.
pub(super) struct Ctx<'a> {
    pub(super) loc: &'a dyn Locator,
    pub(super) diags: Vec<Diagnostic>,
}

impl Ctx<'_> {
    pub(super) fn error(&mut self, path: &str, message: String) {
        let (line, column) = self.loc.locate(path);
        self.diags
            .push(Diagnostic::error(self.loc.file(), line, column, message));
    }
    pub(super) fn warning(&mut self, path: &str, message: String) {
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
                cx.error(
                    "start.joints",
                    format!(
                        "needs {} joint angles (2n − 1), got {}",
                        r.joint_count(),
                        joints_rad.len()
                    ),
                );
            }
            for (k0, a) in joints_rad.iter().enumerate() {
                if !(a.is_finite() && a.abs() <= r.joint_limit_rad(k0 + 1)) {
                    cx.error(
                        &format!("start.joints[{k0}]"),
                        format!("{a} rad is beyond the joint limit"),
                    );
                }
            }
        }
        let yaw = st.base_yaw.radians();
        if !(st.base_xy_m.iter().all(|v| v.is_finite()) && yaw.is_finite()) {
            cx.error("start", "base pose must be finite numbers".into());
        }
        Start {
            frame,
            base_x_m: st.base_xy_m[0],
            base_y_m: st.base_xy_m[1],
            base_yaw_rad: yaw,
            joints_rad,
        }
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
