//! The script layer: the sandboxed Rhai engine (`sandbox.rs`), the [`ScriptHost`] that owns a
//! mission's compiled scripts, and the `state` scripts see ([`state`]).
//!
//! It reads validated [`crate::mission::spec`] data only: never the loading and validation
//! files ([`crate::mission::compile`]) nor the run layer.
//!
//! ## Sandbox
//! The sandbox (`sandbox.rs`) starts from `Engine::new_raw()` (no functions at all) and adds only pure
//! packages — arithmetic, logic, math (`sin`, `sqrt`, `PI()`, …), arrays, maps, strings,
//! ranges, function pointers — plus our API ([`API`]): units (`deg`), trajectory helpers and
//! `log`. There is no file, network, time or `eval` access. `import` resolves only through
//! [`SandboxResolver`]: the stdlib ([`stdlib_module`]) and the mission's own folder.
//!
//! ## Budget
//! Every call (a condition, a hook, a target function) may use at most
//! [`ScriptLimits::max_operations_per_call`] operations, and all calls of one control cycle
//! together at most [`ScriptLimits::max_operations_per_tick`] (the runtime calls
//! [`ScriptHost::begin_tick`] each cycle). Both are enforced from Rhai's `on_progress`
//! callback; a script over budget stops with [`ScriptError::Budget`], which names the script.
//!
//! ## Scope
//! Scripts see `state` (see [`state::StateView`]), `t` (phase time, s, in target functions and
//! everywhere else) and `mem`, an object map that persists for the whole mission (hooks write
//! into it, conditions read it). The functions of the `stdlib:` modules and of the mission
//! script are visible to every script; those files define functions only (their top-level
//! statements are not run).

use std::collections::HashMap;
use std::path::PathBuf;
use std::sync::atomic::{AtomicU64, Ordering};
use std::sync::{Arc, Mutex};

use rhai::{Dynamic, Engine, Map, AST};

pub(crate) mod sandbox;
pub mod state;

use crate::mission::spec::{ControllerSpec, Mission, Next, Script, TrajectoryKind, Trigger};
use crate::origin::Origin;
use sandbox::{base_scope, runtime_error, sandbox_engine, syntax_error, Budget};
pub use sandbox::{
    check_syntax, stays_inside, stdlib_module, NativeFunctions, SandboxResolver, ScriptError,
    ScriptLimits, StdlibModule, API, STDLIB_ENV,
};
use state::{RhaiCache, StateView, STATE_KEYS};

/// Which script of a phase.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub enum Slot {
    OnEnter,
    OnTick,
    OnExit,
    OnAbort,
    /// The condition of transition `i`.
    When(usize),
    /// The head target function.
    Head,
    /// The tail target function.
    Tail,
}

struct Compiled {
    ast: AST,
    script: Script,
    /// What of `state` the script can see ([`state_use`]): only that is converted.
    state_use: StateUse,
}

/// What of the scope's `state` a script's statements can observe.
#[derive(Debug, Clone, PartialEq)]
enum StateUse {
    /// Nothing: it runs with an empty map there.
    Nothing,
    /// Only these entries, each read as `state.<key>`: it runs with a map of just those.
    Keys(Vec<&'static str>),
    /// The whole map.
    All,
}

/// What a script's source can observe of `state`. Only the script's own statements run in the
/// scope (the library contributes functions, which see their arguments only), so a script
/// whose text never holds the word `state` (as a name, in a string or a comment) nor calls
/// `is_def_var` cannot observe the map at all, and one whose every `state` is directly followed
/// by `.key` for a key of the map (and not a call, `.key(`) observes those entries only. Any
/// other occurrence — `state` alone, passed to a function, indexed, part of a longer name —
/// gets the whole map: a conservative test, never a guess.
fn state_use(source: &str) -> StateUse {
    if source.contains("is_def_var") {
        return StateUse::All;
    }
    let is_name = |c: char| c.is_alphanumeric() || c == '_';
    let mut keys = Vec::new();
    for (at, word) in source.match_indices("state") {
        let after = &source[at + word.len()..];
        if source[..at].chars().next_back().is_some_and(is_name) {
            return StateUse::All;
        }
        let Some(field) = after.strip_prefix('.') else {
            return StateUse::All;
        };
        let name = &field[..field.find(|c: char| !is_name(c)).unwrap_or(field.len())];
        let called = field[name.len()..].starts_with('(');
        match STATE_KEYS.iter().find(|k| **k == name) {
            Some(key) if !called => {
                if !keys.contains(key) {
                    keys.push(*key);
                }
            }
            _ => return StateUse::All,
        }
    }
    if keys.is_empty() {
        StateUse::Nothing
    } else {
        StateUse::Keys(keys)
    }
}

/// Owns the engine and every compiled script of one mission (compiled once, at load).
pub struct ScriptHost {
    engine: Engine,
    scripts: HashMap<(usize, Slot), Compiled>,
    transitions: Vec<Vec<crate::mission::spec::Transition>>,
    mem: Dynamic,
    log: Arc<Mutex<Vec<String>>>,
    budget: Arc<Budget>,
    /// Mission time of the cycle the tick budget counts (a new `state.t` starts a new cycle).
    tick_t_s: f64,
    /// The last conversion of `state`'s JSON-converted parts.
    state_cache: RhaiCache,
}

impl std::fmt::Debug for ScriptHost {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("ScriptHost")
            .field("scripts", &self.scripts.len())
            .finish()
    }
}

/// Every inline script of a mission with its phase and slot.
pub fn mission_scripts(m: &Mission) -> Vec<(usize, Slot, &Script)> {
    let mut out = Vec::new();
    for (i, p) in m.phases.iter().enumerate() {
        let h = &p.hooks;
        for (slot, s) in [
            (Slot::OnEnter, &h.on_enter),
            (Slot::OnTick, &h.on_tick),
            (Slot::OnExit, &h.on_exit),
            (Slot::OnAbort, &h.on_abort),
        ] {
            if let Some(s) = s {
                out.push((i, slot, s));
            }
        }
        for (j, t) in p.transitions.iter().enumerate() {
            if let Trigger::When(s) = &t.trigger {
                out.push((i, Slot::When(j), s));
            }
        }
        match &p.controller {
            ControllerSpec::HeadPose { head, .. } => {
                if let TrajectoryKind::Rhai(s) = &head.kind {
                    out.push((i, Slot::Head, s));
                }
            }
            ControllerSpec::TwoPoint { head, tail, .. } => {
                if let TrajectoryKind::Rhai(s) = &head.kind {
                    out.push((i, Slot::Head, s));
                }
                if let TrajectoryKind::Rhai(s) = &tail.kind {
                    out.push((i, Slot::Tail, s));
                }
            }
            _ => {}
        }
    }
    out
}

fn num(d: &Dynamic) -> Option<f64> {
    d.as_float()
        .ok()
        .or_else(|| d.as_int().ok().map(|i| i as f64))
}

impl ScriptHost {
    /// Compiles every script of `mission` (and its stdlib modules and mission script) once.
    /// Returns every syntax error found.
    pub fn new(mission: &Mission, limits: ScriptLimits) -> Result<ScriptHost, Vec<ScriptError>> {
        Self::with_functions(mission, limits, &NativeFunctions::default())
    }

    /// As [`ScriptHost::new`], with native Rust functions registered into the sandbox before
    /// the scripts are compiled (see [`NativeFunctions`]).
    pub fn with_functions(
        mission: &Mission,
        limits: ScriptLimits,
        functions: &NativeFunctions,
    ) -> Result<ScriptHost, Vec<ScriptError>> {
        let log = Arc::new(Mutex::new(Vec::new()));
        let budget = Arc::new(Budget {
            per_call: limits.max_operations_per_call,
            per_tick: limits.max_operations_per_tick,
            used_tick: AtomicU64::new(0),
            used_call: AtomicU64::new(0),
        });
        let mut engine = sandbox_engine(
            &limits,
            &mission.origin.file,
            log.clone(),
            Some(budget.clone()),
        );
        functions.register_into(&mut engine);
        let mut errors = Vec::new();
        let mut lib = AST::empty();
        let mut files: Vec<(PathBuf, Result<String, String>)> = Vec::new();
        for n in &mission.stdlib {
            files.push(match stdlib_module(&mission.origin.file, n) {
                Some(m) => (m.file, Ok(m.text)),
                None => (
                    PathBuf::from(format!("stdlib/{n}.rhai")),
                    Err("no such stdlib module".to_string()),
                ),
            });
        }
        if let Some(f) = &mission.script_path {
            files.push((
                f.clone(),
                std::fs::read_to_string(f).map_err(|e| format!("cannot read: {e}")),
            ));
        }
        for (f, read) in files {
            match read {
                Ok(text) => {
                    let whole = Script {
                        source: text.clone(),
                        origin: Origin::new(f.clone(), 1, 1),
                        block_column: None,
                    };
                    match engine.compile(&text) {
                        Ok(mut ast) => {
                            ast.set_source(f.display().to_string());
                            lib = lib.merge(&ast.clone_functions_only());
                        }
                        Err(e) => errors.push(syntax_error(&whole, &e)),
                    }
                }
                Err(message) => errors.push(ScriptError::File {
                    file: f.clone(),
                    message,
                }),
            }
        }
        let scope = base_scope(
            Dynamic::from_map(Map::new()),
            0.0,
            Dynamic::from_map(Map::new()),
        );
        let mut scripts = HashMap::new();
        for (i, slot, s) in mission_scripts(mission) {
            match engine.compile_with_scope(&scope, &s.source) {
                Ok(ast) => {
                    scripts.insert(
                        (i, slot),
                        Compiled {
                            ast: lib.merge(&ast),
                            script: s.clone(),
                            state_use: state_use(&s.source),
                        },
                    );
                }
                Err(e) => errors.push(syntax_error(s, &e)),
            }
        }
        if !errors.is_empty() {
            return Err(errors);
        }
        Ok(ScriptHost {
            engine,
            scripts,
            transitions: mission
                .phases
                .iter()
                .map(|p| p.transitions.clone())
                .collect(),
            mem: Dynamic::from_map(Map::new()),
            log,
            budget,
            tick_t_s: f64::NAN,
            state_cache: RhaiCache::default(),
        })
    }

    /// Starts a control cycle: resets the per-cycle operation budget. A call with a new
    /// `state.t` also starts a cycle, so a runtime that never calls this still gets a fresh
    /// budget every cycle.
    pub fn begin_tick(&mut self) {
        self.budget.used_tick.store(0, Ordering::Relaxed);
    }

    /// Log lines the scripts wrote with `log(..)` since the last call (drained).
    pub fn take_log(&mut self) -> Vec<String> {
        self.log
            .lock()
            .map(|mut l| std::mem::take(&mut *l))
            .unwrap_or_default()
    }

    /// The persistent `mem` map.
    pub fn mem(&self) -> &Dynamic {
        &self.mem
    }

    /// Runs one script; `Ok(None)` when the phase has no script in that slot.
    pub fn run(
        &mut self,
        phase: usize,
        slot: Slot,
        t_s: f64,
        state: &StateView,
    ) -> Result<Option<Dynamic>, ScriptError> {
        if state.t_s.to_bits() != self.tick_t_s.to_bits() {
            self.tick_t_s = state.t_s;
            self.begin_tick();
        }
        let Some(c) = self.scripts.get(&(phase, slot)) else {
            return Ok(None);
        };
        let state = match &c.state_use {
            StateUse::All => state.to_rhai_with(&mut self.state_cache),
            StateUse::Keys(keys) => state.to_rhai_keys(&mut self.state_cache, keys),
            StateUse::Nothing => Dynamic::from_map(Map::new()),
        };
        // `mem` moves into the scope and back out (the last variable of that name, as a script
        // that shadows it leaves it), whether the script succeeded or not.
        let mut scope = base_scope(state, t_s, std::mem::take(&mut self.mem));
        self.budget.used_call.store(0, Ordering::Relaxed);
        let result = self
            .engine
            .eval_ast_with_scope::<Dynamic>(&mut scope, &c.ast);
        let used = self.budget.used_call.swap(0, Ordering::Relaxed);
        self.budget.used_tick.fetch_add(used, Ordering::Relaxed);
        if let Some(m) = scope.get_mut("mem") {
            self.mem = std::mem::take(m);
        }
        result.map(Some).map_err(|e| runtime_error(&c.script, &e))
    }

    /// Runs a hook of a phase (nothing if it has none).
    pub fn run_hook(
        &mut self,
        phase: usize,
        slot: Slot,
        state: &StateView,
    ) -> Result<(), ScriptError> {
        self.run(phase, slot, state.phase_t_s, state).map(|_| ())
    }

    /// Evaluates the condition of transition `index` of `phase`.
    pub fn condition(
        &mut self,
        phase: usize,
        index: usize,
        state: &StateView,
    ) -> Result<bool, ScriptError> {
        let v = self.run(phase, Slot::When(index), state.phase_t_s, state)?;
        let Some(v) = v else { return Ok(false) };
        v.as_bool().map_err(|ty| {
            let s = &self.scripts[&(phase, Slot::When(index))].script;
            ScriptError::Runtime {
                origin: s.origin.clone(),
                message: format!("a condition must be true or false, got a value of type `{ty}`"),
            }
        })
    }

    /// Tries the transitions of `phase` in order; the first that fires gives the next step.
    pub fn evaluate_transitions(
        &mut self,
        phase: usize,
        state: &StateView,
    ) -> Result<Option<Next>, ScriptError> {
        let Some(list) = self.transitions.get(phase).cloned() else {
            return Ok(None);
        };
        for (j, t) in list.iter().enumerate() {
            let fired = match &t.trigger {
                Trigger::When(_) => self.condition(phase, j, state)?,
                Trigger::Timeout { after_s } => state.phase_t_s >= *after_s,
                Trigger::Button(b) => state.operator.pressed(b),
            };
            if fired {
                return Ok(Some(t.next.clone()));
            }
        }
        Ok(None)
    }

    /// Evaluates a target function at phase time `t_s`: an array (the pose, `dim` numbers) or
    /// a map `#{ pose, rate }`. Returns the pose and, if given, the rate.
    pub fn target(
        &mut self,
        phase: usize,
        slot: Slot,
        t_s: f64,
        state: &StateView,
        dim: usize,
    ) -> Result<(Vec<f64>, Option<Vec<f64>>), ScriptError> {
        let Some(v) = self.run(phase, slot, t_s, state)? else {
            return Err(ScriptError::File {
                file: PathBuf::new(),
                message: format!("phase {phase} has no {slot:?} target function"),
            });
        };
        let s = &self.scripts[&(phase, slot)].script;
        let bad = |message: String| ScriptError::Runtime {
            origin: s.origin.clone(),
            message,
        };
        let vector = |d: &Dynamic, what: &str| -> Result<Vec<f64>, ScriptError> {
            let a = d.clone().into_array().map_err(|ty| {
                bad(format!(
                    "target {what} must be an array of {dim} numbers, got `{ty}`"
                ))
            })?;
            let out: Option<Vec<f64>> = a.iter().map(num).collect();
            match out {
                Some(v) if v.len() == dim && v.iter().all(|x| x.is_finite()) => Ok(v),
                _ => Err(bad(format!(
                    "target {what} must be an array of {dim} finite numbers"
                ))),
            }
        };
        if v.is_map() {
            let m = v.clone().cast::<Map>();
            let pose = vector(m.get("pose").unwrap_or(&Dynamic::UNIT), "pose")?;
            let rate = match m.get("rate") {
                Some(r) => Some(vector(r, "rate")?),
                None => None,
            };
            Ok((pose, rate))
        } else {
            Ok((vector(&v, "pose")?, None))
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::backend::SimTruth;

    fn mission(body: &str) -> Mission {
        let dir = std::env::temp_dir().join(format!("serpens-script-{}", std::process::id()));
        std::fs::create_dir_all(&dir).ok();
        let path = dir.join("m.yaml");
        let text = format!(
            "name: m\nrobot: {}/missions/robots/paper_snake15.yaml\n{body}",
            env!("CARGO_MANIFEST_DIR")
        );
        let (m, d) = crate::mission::compile::yaml::parse_yaml(&text, &path);
        m.unwrap_or_else(|| panic!("{d:?}"))
    }

    fn hook(src: &str) -> Mission {
        mission(&format!(
            "stdlib: [trajectories]\nphases:\n  - name: a\n    controller: hold\n    on_tick: {src}\n"
        ))
    }

    #[test]
    fn the_sandbox_has_no_eval_sleep_or_unknown_variables() {
        let e = ScriptHost::new(&hook("eval(\"1\")"), ScriptLimits::default()).unwrap_err();
        assert!(
            matches!(&e[0], ScriptError::Syntax { origin, .. } if origin.line == 7),
            "{e:?}"
        );
        let e = ScriptHost::new(&hook("x + 1"), ScriptLimits::default()).unwrap_err();
        assert!(e[0].to_string().contains("m.yaml:7:14:"), "{}", e[0]);
        let mut h = ScriptHost::new(&hook("sleep(1)"), ScriptLimits::default()).unwrap();
        let err = h
            .run_hook(0, Slot::OnTick, &StateView::default())
            .unwrap_err();
        assert!(err.to_string().contains("sleep"), "{err}");
    }

    #[test]
    fn errors_inside_stdlib_functions_point_into_the_module() {
        let mut h =
            ScriptHost::new(&hook("lerp_pose([1.0], [], 0.5)"), ScriptLimits::default()).unwrap();
        let err = h
            .run_hook(0, Slot::OnTick, &StateView::default())
            .unwrap_err();
        let (file, line, _) = err.position();
        assert!(file.ends_with("stdlib/trajectories.rhai"), "{err}");
        assert_eq!(line, 7, "{err}");
        assert!(err.to_string().contains("lerp_pose"), "{err}");
    }

    #[test]
    fn the_door_helpers_give_the_same_in_function_and_method_style() {
        // A door whose hinge is at (1, 2) with the leaf along +y, inside toward −x, mirrored.
        let m = mission(
            "stdlib: [door]\nphases:\n  - name: a\n    controller: hold\n    on_tick: >-\n      \
             let d = #{ hinge_m: [1.0, 2.0], along: [0.0, 1.0], inside: [-1.0, 0.0],\n      \
             frame_yaw_rad: 0.5, hand: -1.0 };\n      \
             let p = #{ from: [0.0, 0.0] };\n      \
             mem.f = [door_point(d, 0.3, 0.1, 0.2), door_vector(d, 0.3, 0.1),\n      \
             door_coords(d, [1.5, 2.5]), [door_yaw(d, 0.4)],\n      \
             door_path(0.5, p, [1.0], [[1.0, 2.0]]).pose];\n      \
             mem.m = [d.door_point(0.3, 0.1, 0.2), d.door_vector(0.3, 0.1),\n      \
             d.door_coords([1.5, 2.5]), [d.door_yaw(0.4)],\n      \
             p.door_path(0.5, [1.0], [[1.0, 2.0]]).pose]\n",
        );
        let mut h = ScriptHost::new(&m, ScriptLimits::default()).unwrap();
        h.run_hook(0, Slot::OnTick, &StateView::default()).unwrap();
        let mem = h.mem().clone().cast::<Map>();
        let numbers = |key: &str| -> Vec<Vec<f64>> {
            let rows = mem[key].clone().into_array().unwrap();
            let row = |r: Dynamic| -> Vec<f64> {
                let values = r.into_array().unwrap();
                values.iter().map(|x| x.as_float().unwrap()).collect()
            };
            rows.into_iter().map(row).collect()
        };
        // hinge + 0.3·along + 0.1·inside; the vector without the hinge; (0.5, 0.5) from the
        // hinge is 0.5 along and −0.5 inside; 0.5 − 0.4 for the mirrored hand; half way from
        // the start to (1, 2) at t = 0.5 s of a minimum-jerk second.
        let expected = [
            vec![0.9, 2.3, 0.2],
            vec![-0.1, 0.3],
            vec![0.5, -0.5],
            vec![0.1],
            vec![0.5, 1.0],
        ];
        for key in ["f", "m"] {
            for (got, want) in numbers(key).iter().zip(&expected) {
                assert_eq!(got.len(), want.len(), "{key}");
                for (g, w) in got.iter().zip(want) {
                    assert!((g - w).abs() < 1e-12, "{key}: {got:?} against {want:?}");
                }
            }
        }
    }

    #[test]
    fn native_functions_are_visible_to_scripts() {
        let natives = NativeFunctions::new().with(|e: &mut Engine| {
            e.register_fn("twice", |x: i64| 2 * x);
        });
        let m = hook("mem.x = twice(21)");
        let mut h = ScriptHost::with_functions(&m, ScriptLimits::default(), &natives).unwrap();
        h.run_hook(0, Slot::OnTick, &StateView::default()).unwrap();
        let mem = h.mem().clone().cast::<Map>();
        assert_eq!(mem["x"].as_int().unwrap(), 42);
        // Without the registration the call is an error at the hook's position.
        let mut h = ScriptHost::new(&m, ScriptLimits::default()).unwrap();
        let err = h
            .run_hook(0, Slot::OnTick, &StateView::default())
            .unwrap_err();
        assert!(err.to_string().contains("m.yaml:7:"), "{err}");
        assert!(err.to_string().contains("twice"), "{err}");
    }

    #[test]
    fn a_missing_field_is_an_error_not_unit() {
        let m = mission("phases:\n  - name: a\n    controller: hold\n    transitions:\n      - { when: \"state.phase_time >= 1.0\", next: done }\n");
        let mut h = ScriptHost::new(&m, ScriptLimits::default()).unwrap();
        let state = StateView {
            phase_t_s: 5.0,
            ..StateView::default()
        };
        let e = h.evaluate_transitions(0, &state).unwrap_err();
        assert!(e.to_string().contains("phase_time"), "{e}");
        assert!(e.to_string().contains("m.yaml:7:"), "{e}");
        let mut h =
            ScriptHost::new(&hook("mem.count = mem.count + 1"), ScriptLimits::default()).unwrap();
        let e = h.run_hook(0, Slot::OnTick, &state).unwrap_err();
        assert!(e.to_string().contains("count"), "{e}");
    }

    #[test]
    fn mem_carries_from_run_to_run_and_keeps_what_a_failing_run_wrote() {
        let count =
            |h: &ScriptHost, key: &str| h.mem().clone().cast::<Map>()[key].as_int().unwrap();
        let mut h = ScriptHost::new(
            &hook("'if \"n\" in mem { mem.n += 1 } else { mem.n = 1 }'"),
            ScriptLimits::default(),
        )
        .unwrap();
        let state = StateView::default();
        for _ in 0..3 {
            h.run_hook(0, Slot::OnTick, &state).unwrap();
        }
        assert_eq!(count(&h, "n"), 3);
        let mut h = ScriptHost::new(
            &hook("'mem.n = 7; mem.m = mem.n + 1; throw \"stop\"'"),
            ScriptLimits::default(),
        )
        .unwrap();
        assert!(h.run_hook(0, Slot::OnTick, &state).is_err());
        assert_eq!((count(&h, "n"), count(&h, "m")), (7, 8));
    }

    #[test]
    fn a_script_gets_converted_only_what_it_can_see_of_state() {
        use StateUse::{All, Keys, Nothing};
        for (src, sees) in [
            ("state.hook == \"engaged\"", Keys(vec!["hook"])),
            (
                "state.phase_t >= door_reach_s(mem.door) + 1.0 && state.hook != \"engaged\"",
                Keys(vec!["phase_t", "hook"]),
            ),
            (
                "state.t > 1.0 && state.tail[0] < state.t",
                Keys(vec!["t", "tail"]),
            ),
            ("state.sim_truth.door_angle_rad", Keys(vec!["sim_truth"])),
            ("let s = state; s.t > 1.0", All),
            ("door_centred(mem.door, state)", All),
            ("state.keys().len()", All),
            ("state.hook(1)", All),
            ("state.nonexistent", All),
            ("state[\"hook\"]", All),
            ("mem.state", All),
            ("mystate.t", All),
            ("is_def_var(\"st\" + \"ate\")", All),
            ("// the state is not needed\nt * 2.0", All),
            ("door_reach(t, mem.door)", Nothing),
            ("mem.n = (mem.n ?? 0) + 1; t * 2.0", Nothing),
        ] {
            assert_eq!(state_use(src), sees, "{src}");
        }
        // A script that does not name `state` runs on the empty map with `t` and `mem` as
        // before; one that reads two keys sees them as the whole map has them, and no other;
        // one that asks for the variable by a computed name gets the whole map.
        let state = StateView {
            phase_t_s: 1.5,
            t_s: 4.0,
            ..StateView::default()
        };
        let m = hook("'mem.twice = t * 2.0'");
        let mut h = ScriptHost::new(&m, ScriptLimits::default()).unwrap();
        assert_eq!(h.scripts[&(0, Slot::OnTick)].state_use, Nothing);
        h.run_hook(0, Slot::OnTick, &state).unwrap();
        let mem = h.mem().clone().cast::<Map>();
        assert_eq!(mem["twice"].as_float().unwrap(), 3.0);
        let m = hook(
            "'mem.seen = [state.phase_t, state.hook]; \
             mem.all = if is_def_var(\"st\" + \"ate\") { state.keys().len() } else { -1 }'",
        );
        let mut h = ScriptHost::new(&m, ScriptLimits::default()).unwrap();
        h.run_hook(0, Slot::OnTick, &state).unwrap();
        let mem = h.mem().clone().cast::<Map>();
        assert_eq!(mem["all"].as_int().unwrap(), STATE_KEYS.len() as i64);
        let m = hook("'mem.seen = [state.phase_t, state.hook]'");
        let mut h = ScriptHost::new(&m, ScriptLimits::default()).unwrap();
        h.run_hook(0, Slot::OnTick, &state).unwrap();
        let seen = h.mem().clone().cast::<Map>()["seen"]
            .clone()
            .into_array()
            .unwrap();
        assert_eq!(seen[0].as_float().unwrap(), 1.5);
        assert_eq!(seen[1].clone().into_string().unwrap(), "unknown");
        let only = state.to_rhai_keys(&mut RhaiCache::default(), &["phase_t", "hook"]);
        assert_eq!(only.cast::<Map>().len(), 2);
    }

    #[test]
    fn the_state_map_has_every_key_of_the_list() {
        let map = StateView::default().to_rhai().cast::<Map>();
        let mut keys: Vec<&str> = map.keys().map(|k| k.as_str()).collect();
        let mut listed = STATE_KEYS.to_vec();
        keys.sort_unstable();
        listed.sort_unstable();
        assert_eq!(keys, listed);
    }

    #[test]
    fn every_run_sees_the_state_it_is_given() {
        // A hook that writes into `state` and notes what it read: the converted parts are
        // reused from run to run, so neither the write nor an old value may leak into the next.
        let m = hook(
            "'mem.seen = state.params.k_v; mem.door = state.sim_truth.door_angle_rad; \
             state.params.k_v = 99.0; state.sim_truth.door_angle_rad = 99.0'",
        );
        let mut h = ScriptHost::new(&m, ScriptLimits::default()).unwrap();
        let mut state = StateView {
            sim_truth: Some(SimTruth {
                door_angle_rad: Some(0.25),
                ..SimTruth::default()
            }),
            ..StateView::default()
        };
        let seen = |h: &ScriptHost| {
            let mem = h.mem().clone().cast::<Map>();
            (
                mem["seen"].as_float().unwrap(),
                mem["door"].as_float().unwrap(),
            )
        };
        let k_v = state.params.k_v;
        for _ in 0..2 {
            h.run_hook(0, Slot::OnTick, &state).unwrap();
            assert_eq!(seen(&h), (k_v, 0.25));
        }
        state.params.k_v = 0.5;
        state.sim_truth.as_mut().unwrap().door_angle_rad = Some(0.5);
        h.run_hook(0, Slot::OnTick, &state).unwrap();
        assert_eq!(seen(&h), (0.5, 0.5));
    }

    #[test]
    fn conditions_must_be_booleans() {
        let m = mission("phases:\n  - name: a\n    controller: hold\n    transitions:\n      - { when: \"1 + 1\", next: done }\n");
        let mut h = ScriptHost::new(&m, ScriptLimits::default()).unwrap();
        let e = h
            .evaluate_transitions(0, &StateView::default())
            .unwrap_err();
        assert!(e.to_string().contains("true or false"), "{e}");
    }
}
