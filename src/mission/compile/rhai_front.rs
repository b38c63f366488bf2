//! The Rhai front end: a `.rhai` mission builds the same description as a YAML mission.
//!
//! The script runs once, at load, in the same sandbox as mission scripts, with this API:
//!
//! ```rhai
//! let m = mission("head_circle");            // exactly one per file
//! m.robot("../../missions/robots/paper_snake15.yaml");
//! m.world("worlds/flat.yaml");               // optional
//! m.hardware(false);                         // optional, default false
//! m.params(#{ k_p: [1.0] });                 // controller parameter overrides
//! m.stdlib(["units", "door"]);               // or one name: m.stdlib("units")
//! m.script("helpers.rhai");                  // mission-local functions
//! m.frame("door", #{ world: "door" });       // or #{ x_m: .., y_m: .., z_m: .., yaw: .. }
//! m.phase(#{ name: "circle", controller: "head_pose", modes: "s1",
//!            targets: #{ head: #{ rhai: "circle(t)" } },
//!            transitions: [#{ timeout_s: 10.0, next: "done" }] });
//! m.expect(#{ outcome: "passed", max_duration_s: 20.0 });
//! m.estimate("measured");                    // optional, default "commanded"
//! ```
//!
//! Every map has exactly the fields of the YAML format (`docs/missions.md`), with the same
//! names and the same unknown-field rejection: each map is deserialized into the same
//! [`super::raw`] types. Conditions, hooks and target functions are strings of Rhai, as in
//! YAML; the script may compute them (`"state.phase_t > " + t_max`). Angles may be written
//! `deg(60)` (a number in radians) or `#{ deg: 60 }`.
//!
//! Positions: errors in the script itself carry Rhai's line and column; errors in a phase map
//! point at its `m.phase(` call; inline scripts are found by searching their first line in the
//! file from that call on.

use std::collections::BTreeMap;
use std::path::{Path, PathBuf};
use std::sync::{Arc, Mutex};

use rhai::{Array, Dynamic, EvalAltResult, Map, NativeCallContext, Position};

use super::context::Locator;
use super::diagnostic::Diagnostic;
use super::raw::{ExpectRaw, FrameRaw, MissionFile, PhaseRaw};
use super::validate::validate;
use crate::control::ControlParams;
use crate::mission::script::sandbox::{engine_for_front, runtime_error, syntax_error};
use crate::mission::script::state::dynamic_to_json;
use crate::mission::script::ScriptError;
use crate::mission::spec::{Mission, Origin, Script};

#[derive(Debug, Default)]
struct State {
    name: String,
    at: (usize, usize),
    hardware: bool,
    robot: Option<String>,
    world: Option<String>,
    params: Option<ControlParams>,
    stdlib: Vec<String>,
    script: Option<String>,
    frames: BTreeMap<String, FrameRaw>,
    phases: Vec<PhaseRaw>,
    expect: Option<ExpectRaw>,
    start: Option<super::raw::StartRaw>,
    estimate: Option<crate::control::EstimateSource>,
    positions: BTreeMap<String, (usize, usize)>,
    errors: Vec<(usize, usize, String)>,
}

/// The value `mission(name)` returns; its methods fill one mission.
#[derive(Debug, Clone)]
pub struct MissionBuilder(Arc<Mutex<State>>);

fn pos(ctx: &NativeCallContext) -> (usize, usize) {
    let p: Position = ctx.call_position();
    (p.line().unwrap_or(0), p.position().unwrap_or(0))
}

impl MissionBuilder {
    fn with(&self, f: impl FnOnce(&mut State)) {
        if let Ok(mut s) = self.0.lock() {
            f(&mut s);
        }
    }

    /// Deserializes a Rhai value into a raw type; a mismatch is recorded at the call.
    fn take<T: serde::de::DeserializeOwned>(
        &self,
        ctx: &NativeCallContext,
        what: &str,
        v: &Dynamic,
    ) -> Option<T> {
        let at = pos(ctx);
        let parsed = dynamic_to_json(v)
            .and_then(|j| serde_json::from_value::<T>(j).map_err(|e| e.to_string()));
        match parsed {
            Ok(t) => Some(t),
            Err(e) => {
                self.with(|s| s.errors.push((at.0, at.1, format!("{what}: {e}"))));
                None
            }
        }
    }

    fn set_position(&self, key: &str, at: (usize, usize)) {
        self.with(|s| {
            s.positions.insert(key.to_string(), at);
        });
    }
}

fn register(engine: &mut rhai::Engine, slot: Arc<Mutex<Vec<MissionBuilder>>>) {
    engine.register_type_with_name::<MissionBuilder>("Mission");
    engine.register_fn("mission", move |ctx: NativeCallContext, name: &str| {
        let b = MissionBuilder(Arc::new(Mutex::new(State {
            name: name.to_string(),
            at: pos(&ctx),
            ..State::default()
        })));
        if let Ok(mut v) = slot.lock() {
            v.push(b.clone());
        }
        b
    });
    engine.register_fn(
        "robot",
        |ctx: NativeCallContext, b: &mut MissionBuilder, p: &str| {
            b.set_position("robot", pos(&ctx));
            b.with(|s| s.robot = Some(p.to_string()));
        },
    );
    engine.register_fn(
        "world",
        |ctx: NativeCallContext, b: &mut MissionBuilder, p: &str| {
            b.set_position("world", pos(&ctx));
            b.with(|s| s.world = Some(p.to_string()));
        },
    );
    engine.register_fn("hardware", |b: &mut MissionBuilder, on: bool| {
        b.with(|s| s.hardware = on);
    });
    engine.register_fn(
        "params",
        |ctx: NativeCallContext, b: &mut MissionBuilder, m: Map| {
            b.set_position("params", pos(&ctx));
            if let Some(p) = b.take::<ControlParams>(&ctx, "params", &Dynamic::from_map(m)) {
                b.with(|s| s.params = Some(p));
            }
        },
    );
    engine.register_fn(
        "stdlib",
        |ctx: NativeCallContext, b: &mut MissionBuilder, names: Array| {
            b.set_position("stdlib", pos(&ctx));
            if let Some(v) = b.take::<Vec<String>>(&ctx, "stdlib", &Dynamic::from_array(names)) {
                b.with(|s| s.stdlib.extend(v));
            }
        },
    );
    engine.register_fn(
        "stdlib",
        |ctx: NativeCallContext, b: &mut MissionBuilder, name: &str| {
            b.set_position("stdlib", pos(&ctx));
            b.with(|s| s.stdlib.push(name.to_string()));
        },
    );
    engine.register_fn(
        "script",
        |ctx: NativeCallContext, b: &mut MissionBuilder, p: &str| {
            b.set_position("script", pos(&ctx));
            b.with(|s| s.script = Some(p.to_string()));
        },
    );
    register_sections(engine);
}

/// The builder's methods for the mission's maps: frames, phases, `expect`, `estimate`, `start`.
fn register_sections(engine: &mut rhai::Engine) {
    engine.register_fn(
        "frame",
        |ctx: NativeCallContext, b: &mut MissionBuilder, name: &str, m: Map| {
            b.set_position(&format!("frames.{name}"), pos(&ctx));
            if let Some(f) = b.take::<FrameRaw>(&ctx, "frame", &Dynamic::from_map(m)) {
                b.with(|s| {
                    s.frames.insert(name.to_string(), f);
                });
            }
        },
    );
    engine.register_fn(
        "phase",
        |ctx: NativeCallContext, b: &mut MissionBuilder, m: Map| {
            let at = pos(&ctx);
            let name = m
                .get("name")
                .and_then(|n| n.clone().into_string().ok())
                .unwrap_or_default();
            if let Some(p) =
                b.take::<PhaseRaw>(&ctx, &format!("phase `{name}`"), &Dynamic::from_map(m))
            {
                b.with(|s| {
                    let i = s.phases.len();
                    s.positions.insert(format!("phases[{i}]"), at);
                    s.phases.push(p);
                });
            }
        },
    );
    engine.register_fn(
        "expect",
        |ctx: NativeCallContext, b: &mut MissionBuilder, m: Map| {
            b.set_position("expect", pos(&ctx));
            if let Some(e) = b.take::<ExpectRaw>(&ctx, "expect", &Dynamic::from_map(m)) {
                b.with(|s| s.expect = Some(e));
            }
        },
    );
    engine.register_fn(
        "estimate",
        |ctx: NativeCallContext, b: &mut MissionBuilder, source: &str| {
            b.set_position("estimate", pos(&ctx));
            if let Some(e) = b.take::<crate::control::EstimateSource>(
                &ctx,
                "estimate",
                &Dynamic::from(source.to_string()),
            ) {
                b.with(|s| s.estimate = Some(e));
            }
        },
    );
    engine.register_fn(
        "start",
        |ctx: NativeCallContext, b: &mut MissionBuilder, m: Map| {
            b.set_position("start", pos(&ctx));
            if let Some(st) = b.take::<super::raw::StartRaw>(&ctx, "start", &Dynamic::from_map(m)) {
                b.with(|s| s.start = Some(st));
            }
        },
    );
}

struct RhaiLocator<'a> {
    file: PathBuf,
    lines: Vec<&'a str>,
    at: (usize, usize),
    positions: BTreeMap<String, (usize, usize)>,
}

impl Locator for RhaiLocator<'_> {
    fn file(&self) -> &Path {
        &self.file
    }

    fn locate(&self, path: &str) -> (usize, usize) {
        let mut p = path.to_string();
        loop {
            if let Some(at) = self.positions.get(&p) {
                return *at;
            }
            match p.rfind(['.', '[']) {
                Some(i) => p.truncate(i),
                None => return self.at,
            }
        }
    }

    fn script(&self, path: &str, text: &str) -> Script {
        let (from, _) = self.locate(path);
        let first = text.lines().next().unwrap_or("").trim();
        let found = (!first.is_empty())
            .then(|| {
                self.lines
                    .iter()
                    .enumerate()
                    .skip(from.saturating_sub(1))
                    .find_map(|(i, l)| l.find(first).map(|c| (i + 1, l[..c].chars().count() + 1)))
            })
            .flatten();
        let (line, column) = found.unwrap_or((from, 0));
        Script {
            source: text.to_string(),
            origin: Origin {
                file: self.file.clone(),
                line,
                column,
            },
            block_column: None,
        }
    }
}

/// Runs and validates a `.rhai` mission held in `text`; `path` is the file it came from.
/// Returns the mission if there are no errors, and every diagnostic.
pub fn parse_rhai(text: &str, path: &Path) -> (Option<Mission>, Vec<Diagnostic>) {
    let (m, d) = parse_rhai_partial(text, path);
    let ok = !d.iter().any(Diagnostic::is_error);
    (m.filter(|_| ok), d)
}

/// As [`parse_rhai`], but also returns the (partial) mission when validation found errors.
pub(crate) fn parse_rhai_partial(text: &str, path: &Path) -> (Option<Mission>, Vec<Diagnostic>) {
    let slot = Arc::new(Mutex::new(Vec::new()));
    let mut engine = engine_for_front(path, Arc::default());
    register(&mut engine, slot.clone());
    let whole = Script {
        source: text.to_string(),
        origin: Origin {
            file: path.to_path_buf(),
            line: 1,
            column: 1,
        },
        block_column: None,
    };
    let diag = |e: ScriptError| Diagnostic::from(&e);
    let ast = match engine.compile(text) {
        Ok(a) => a,
        Err(e) => return (None, vec![diag(syntax_error(&whole, &e))]),
    };
    if let Err(e) = engine.run_ast(&ast) {
        let e: Box<EvalAltResult> = e;
        return (None, vec![diag(runtime_error(&whole, &e))]);
    }
    let builders = slot.lock().map(|v| v.clone()).unwrap_or_default();
    let [builder] = builders.as_slice() else {
        return (
            None,
            vec![Diagnostic::error(
                path,
                1,
                1,
                format!(
                    "a .rhai mission calls `mission(name)` exactly once, this one calls it {} times",
                    builders.len()
                ),
            )],
        );
    };
    let Ok(state) = builder.0.lock() else {
        return (
            None,
            vec![Diagnostic::error(
                path,
                0,
                0,
                "internal: builder lock".into(),
            )],
        );
    };
    let mut diags: Vec<Diagnostic> = state
        .errors
        .iter()
        .map(|(l, c, m)| Diagnostic::error(path, *l, *c, m.clone()))
        .collect();
    let Some(robot) = state.robot.clone() else {
        diags.push(Diagnostic::error(
            path,
            state.at.0,
            state.at.1,
            "the mission names no robot (`m.robot(\"robots/x.yaml\")`)".into(),
        ));
        return (None, diags);
    };
    if !diags.is_empty() {
        return (None, diags);
    }
    let file = MissionFile {
        name: state.name.clone(),
        hardware: state.hardware,
        robot,
        world: state.world.clone(),
        params: state.params.clone(),
        stdlib: state.stdlib.clone(),
        script: state.script.clone(),
        frames: state.frames.clone(),
        phases: state.phases.clone(),
        expect: state.expect.clone(),
        start: state.start.clone(),
        estimate: state.estimate,
    };
    let loc = RhaiLocator {
        file: path.to_path_buf(),
        lines: text.lines().collect(),
        at: state.at,
        positions: state.positions.clone(),
    };
    let (m, d) = validate(&file, &loc);
    (Some(m), d)
}
