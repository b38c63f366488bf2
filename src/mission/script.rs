//! The sandboxed Rhai engine and the [`ScriptHost`] that owns a mission's compiled scripts.
//!
//! ## Sandbox
//! [`sandbox_engine`] starts from `Engine::new_raw()` (no functions at all) and adds only pure
//! packages — arithmetic, logic, math (`sin`, `sqrt`, `PI()`, …), arrays, maps, strings,
//! ranges, function pointers — plus our API ([`API`]): units (`deg`), trajectory helpers and
//! `log`. There is no file, network, time or `eval` access. `import` resolves only through
//! [`SandboxResolver`]: the crate's `stdlib/` folder and the mission's own folder.
//!
//! ## Budget
//! Every call (a condition, a hook, a target function) may use at most
//! [`ScriptLimits::max_operations_per_call`] operations, and all calls of one control cycle
//! together at most [`ScriptLimits::max_operations_per_tick`] (the runtime calls
//! [`ScriptHost::begin_tick`] each cycle). Both are enforced from Rhai's `on_progress`
//! callback; a script over budget stops with [`ScriptError::Budget`], which names the script.
//!
//! ## Scope
//! Scripts see `state` (see [`super::StateView`]), `t` (phase time, s, in target functions and
//! everywhere else) and `mem`, an object map that persists for the whole mission (hooks write
//! into it, conditions read it). The functions of the `stdlib:` modules and of the mission
//! script are visible to every script; those files define functions only (their top-level
//! statements are not run).

use std::collections::HashMap;
use std::path::{Path, PathBuf};
use std::sync::atomic::{AtomicU64, Ordering};
use std::sync::{Arc, Mutex};

use rhai::module_resolvers::ModuleResolver;
use rhai::packages::{
    ArithmeticPackage, BasicArrayPackage, BasicFnPackage, BasicIteratorPackage, BasicMapPackage,
    BasicMathPackage, BasicStringPackage, LogicPackage, Package,
};
use rhai::{Dynamic, Engine, EvalAltResult, Map, Position, Scope, AST};
use thiserror::Error;

use super::spec::{ControllerSpec, Mission, Next, Script, TrajectoryKind, Trigger};
use super::state::StateView;
use super::validate::stays_inside;

/// Limits of every script call. Defaults suit a 10 Hz control cycle on a small computer.
#[derive(Debug, Clone, PartialEq)]
pub struct ScriptLimits {
    /// Operations one call may use (Rhai counts statements, expressions and calls). Default
    /// 100 000, about a millisecond of work.
    pub max_operations_per_call: u64,
    /// Operations all calls of one control cycle may use together. Default 500 000.
    pub max_operations_per_tick: u64,
    /// Depth of nested function calls. Default 32.
    pub max_call_levels: usize,
    /// Nesting depth of expressions at the top level and inside functions. Default (64, 32).
    pub max_expr_depths: (usize, usize),
    /// Longest string (bytes). Default 10 000.
    pub max_string_size: usize,
    /// Longest array. Default 10 000.
    pub max_array_size: usize,
    /// Largest object map. Default 1 000.
    pub max_map_size: usize,
    /// Number of modules a script may import. Default 16.
    pub max_modules: usize,
}

impl Default for ScriptLimits {
    fn default() -> Self {
        ScriptLimits {
            max_operations_per_call: 100_000,
            max_operations_per_tick: 500_000,
            max_call_levels: 32,
            max_expr_depths: (64, 32),
            max_string_size: 10_000,
            max_array_size: 10_000,
            max_map_size: 1_000,
            max_modules: 16,
        }
    }
}

/// A script that failed. Positions are in the file the script was written in.
#[derive(Debug, Clone, PartialEq, Error)]
pub enum ScriptError {
    #[error("{file}:{line}:{column}: Rhai syntax error: {message}")]
    Syntax {
        file: PathBuf,
        line: usize,
        column: usize,
        message: String,
    },
    #[error("{file}:{line}:{column}: script error: {message}")]
    Runtime {
        file: PathBuf,
        line: usize,
        column: usize,
        message: String,
    },
    #[error("{file}:{line}:{column}: script stopped: {message}")]
    Budget {
        file: PathBuf,
        line: usize,
        column: usize,
        message: String,
    },
    #[error("{file}: {message}")]
    File { file: PathBuf, message: String },
}

impl ScriptError {
    /// The message without the position, prefixed with the kind of error.
    pub fn message(&self) -> String {
        match self {
            ScriptError::Syntax { message, .. } => format!("Rhai syntax error: {message}"),
            ScriptError::Runtime { message, .. } => format!("script error: {message}"),
            ScriptError::Budget { message, .. } => format!("script stopped: {message}"),
            ScriptError::File { message, .. } => message.clone(),
        }
    }

    /// The error as a diagnostic.
    pub fn to_diagnostic(&self) -> super::Diagnostic {
        let (file, line, column) = self.position();
        super::Diagnostic::error(file, line, column, self.message())
    }

    /// File, line and column of the error (0 when unknown).
    pub fn position(&self) -> (&Path, usize, usize) {
        match self {
            ScriptError::Syntax {
                file, line, column, ..
            }
            | ScriptError::Runtime {
                file, line, column, ..
            }
            | ScriptError::Budget {
                file, line, column, ..
            } => (file, *line, *column),
            ScriptError::File { file, .. } => (file, 0, 0),
        }
    }
}

/// The crate's `stdlib/` folder: the first ancestor of `mission` that has one, else the one in
/// `CARGO_MANIFEST_DIR`.
pub fn stdlib_dir(mission: &Path) -> Option<PathBuf> {
    let abs = std::path::absolute(mission).unwrap_or_else(|_| mission.to_path_buf());
    abs.ancestors()
        .skip(1)
        .map(|a| a.join("stdlib"))
        .find(|d| d.is_dir())
        .or_else(|| {
            let d = Path::new(env!("CARGO_MANIFEST_DIR")).join("stdlib");
            d.is_dir().then_some(d)
        })
}

/// Resolves `import "name"` to `stdlib/name.rhai` or `<mission folder>/name.rhai` and nothing
/// else: absolute paths, `..` and paths that leave the two folders through links are rejected.
#[derive(Debug)]
pub struct SandboxResolver {
    stdlib: Option<PathBuf>,
    mission_dir: PathBuf,
    cache: Mutex<HashMap<PathBuf, rhai::Shared<rhai::Module>>>,
}

impl SandboxResolver {
    /// A resolver for the mission file `mission`.
    pub fn new(mission: &Path) -> Self {
        SandboxResolver {
            stdlib: stdlib_dir(mission),
            mission_dir: mission.parent().unwrap_or(Path::new(".")).to_path_buf(),
            cache: Mutex::new(HashMap::new()),
        }
    }

    /// The file an import path names, or why it is refused.
    pub fn file_for(&self, path: &str) -> Result<PathBuf, String> {
        if !stays_inside(path) {
            return Err(format!(
                "import `{path}` refused: only modules in stdlib/ or the mission folder may be imported"
            ));
        }
        let with_ext = if path.ends_with(".rhai") {
            path.to_string()
        } else {
            format!("{path}.rhai")
        };
        let mut candidates = Vec::new();
        if let Some(rest) = with_ext.strip_prefix("stdlib/") {
            candidates.extend(self.stdlib.iter().map(|d| (d.clone(), d.join(rest))));
        } else {
            candidates.push((self.mission_dir.clone(), self.mission_dir.join(&with_ext)));
            candidates.extend(self.stdlib.iter().map(|d| (d.clone(), d.join(&with_ext))));
        }
        for (root, file) in candidates {
            if let (Ok(root), Ok(file)) = (root.canonicalize(), file.canonicalize()) {
                if file.starts_with(&root) && file.is_file() {
                    return Ok(file);
                }
            }
        }
        Err(format!(
            "import `{path}`: no such module in stdlib/ or the mission folder"
        ))
    }
}

impl ModuleResolver for SandboxResolver {
    fn resolve(
        &self,
        engine: &Engine,
        _source: Option<&str>,
        path: &str,
        pos: Position,
    ) -> Result<rhai::Shared<rhai::Module>, Box<EvalAltResult>> {
        let file = self
            .file_for(path)
            .map_err(|m| EvalAltResult::ErrorRuntime(Dynamic::from(m), pos))?;
        if let Some(m) = self.cache.lock().ok().and_then(|c| c.get(&file).cloned()) {
            return Ok(m);
        }
        let text = std::fs::read_to_string(&file)
            .map_err(|e| EvalAltResult::ErrorModuleNotFound(format!("{path}: {e}"), pos))?;
        let mut ast = engine
            .compile(&text)
            .map_err(|e| EvalAltResult::ErrorInModule(path.to_string(), Box::new(e.into()), pos))?;
        ast.set_source(file.display().to_string());
        let m: rhai::Shared<rhai::Module> =
            rhai::Module::eval_ast_as_new(Scope::new(), &ast, engine)?.into();
        if let Ok(mut c) = self.cache.lock() {
            c.insert(file, m.clone());
        }
        Ok(m)
    }
}

/// The functions of our API with their arity, for documentation and for `serpens check`.
pub const API: &[(&str, usize, &str)] = &[
    ("deg", 1, "degrees → radians"),
    (
        "min_jerk",
        1,
        "minimum-jerk time law s(τ), τ clamped to [0, 1]",
    ),
    ("min_jerk_rate", 1, "ds/dτ of the minimum-jerk law"),
    ("lerp", 3, "lerp(a, b, s) = a + (b − a)·s"),
    ("clamp", 3, "clamp(x, lo, hi)"),
    ("wrap_angle", 1, "angle wrapped to (−π, π]"),
    ("log", 1, "adds a line to the mission log"),
];

fn num(d: &Dynamic) -> Option<f64> {
    d.as_float()
        .ok()
        .or_else(|| d.as_int().ok().map(|i| i as f64))
}

struct Budget {
    per_call: u64,
    per_tick: u64,
    used_tick: AtomicU64,
    used_call: AtomicU64,
}

/// The sandboxed engine: raw engine, pure packages, our API, limits and the resolver.
/// `log` lines go to `log`; the budget is enforced through `budget`.
fn sandbox_engine(
    limits: &ScriptLimits,
    mission: &Path,
    log: Arc<Mutex<Vec<String>>>,
    budget: Option<Arc<Budget>>,
) -> Engine {
    let mut e = Engine::new_raw();
    ArithmeticPackage::new().register_into_engine(&mut e);
    LogicPackage::new().register_into_engine(&mut e);
    BasicMathPackage::new().register_into_engine(&mut e);
    BasicArrayPackage::new().register_into_engine(&mut e);
    BasicMapPackage::new().register_into_engine(&mut e);
    BasicStringPackage::new().register_into_engine(&mut e);
    BasicIteratorPackage::new().register_into_engine(&mut e);
    BasicFnPackage::new().register_into_engine(&mut e);
    e.disable_symbol("eval");
    e.set_strict_variables(true);
    e.set_max_call_levels(limits.max_call_levels);
    e.set_max_expr_depths(limits.max_expr_depths.0, limits.max_expr_depths.1);
    e.set_max_string_size(limits.max_string_size);
    e.set_max_array_size(limits.max_array_size);
    e.set_max_map_size(limits.max_map_size);
    e.set_max_modules(limits.max_modules);
    e.set_module_resolver(SandboxResolver::new(mission));
    e.register_fn("deg", |x: f64| x.to_radians());
    e.register_fn("deg", |x: i64| (x as f64).to_radians());
    e.register_fn("min_jerk", |tau: f64| super::trajectory::min_jerk(tau).0);
    e.register_fn("min_jerk_rate", |tau: f64| {
        super::trajectory::min_jerk(tau).1
    });
    e.register_fn("lerp", |a: f64, b: f64, s: f64| a + (b - a) * s);
    e.register_fn("clamp", |x: f64, lo: f64, hi: f64| x.max(lo).min(hi));
    e.register_fn("wrap_angle", crate::math::wrap_angle);
    e.register_fn("log", move |msg: &str| {
        if let Ok(mut l) = log.lock() {
            l.push(msg.to_string());
        }
    });
    if let Some(b) = budget {
        e.on_progress(move |ops| {
            b.used_call.store(ops, Ordering::Relaxed);
            if ops > b.per_call {
                Some(Dynamic::from(format!(
                    "over its budget of {} operations per call",
                    b.per_call
                )))
            } else if b.used_tick.load(Ordering::Relaxed) + ops > b.per_tick {
                Some(Dynamic::from(format!(
                    "the scripts of this control cycle went over their budget of {} operations",
                    b.per_tick
                )))
            } else {
                None
            }
        });
    }
    e
}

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
}

/// Owns the engine and every compiled script of one mission (compiled once, at load).
pub struct ScriptHost {
    engine: Engine,
    scripts: HashMap<(usize, Slot), Compiled>,
    transitions: Vec<Vec<super::spec::Transition>>,
    mem: Dynamic,
    log: Arc<Mutex<Vec<String>>>,
    budget: Arc<Budget>,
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

/// The scope every script is compiled and run with.
fn base_scope(state: Dynamic, t_s: f64, mem: Dynamic) -> Scope<'static> {
    let mut s = Scope::new();
    s.push_dynamic("state", state);
    s.push("t", t_s);
    s.push_dynamic("mem", mem);
    s
}

pub(crate) fn syntax_error(script: &Script, e: &rhai::ParseError) -> ScriptError {
    let (line, column) = script.file_position(
        e.position().line().unwrap_or(0),
        e.position().position().unwrap_or(0),
    );
    ScriptError::Syntax {
        file: script.origin.file.clone(),
        line,
        column,
        message: e.err_type().to_string(),
    }
}

/// Turns a Rhai runtime error into a positioned [`ScriptError`]: inside a function of a
/// library file, the position in that file; otherwise the position in the inline script.
pub(crate) fn runtime_error(script: &Script, e: &EvalAltResult) -> ScriptError {
    let mut inner = e;
    let mut library: Option<(String, &EvalAltResult)> = None;
    let mut context = Vec::new();
    while let EvalAltResult::ErrorInFunctionCall(name, src, next, _) = inner {
        context.push(name.clone());
        if !src.is_empty() {
            library = Some((src.clone(), next));
        }
        inner = next;
    }
    let message = {
        let m = match inner {
            EvalAltResult::ErrorRuntime(d, _) if d.is_string() => d.to_string(),
            _ => strip_rhai_position(&inner.to_string()),
        };
        if context.is_empty() {
            m
        } else {
            format!("{m} (in {})", context.join(" → "))
        }
    };
    let (file, line, column) = match library {
        Some((src, err)) => {
            let p = deepest_position(err);
            (
                PathBuf::from(src),
                p.line().unwrap_or(0),
                p.position().unwrap_or(0),
            )
        }
        None => {
            let p = e.position();
            let (l, c) = script.file_position(p.line().unwrap_or(0), p.position().unwrap_or(0));
            (script.origin.file.clone(), l, c)
        }
    };
    match inner {
        EvalAltResult::ErrorTerminated(token, _) => ScriptError::Budget {
            file,
            line,
            column,
            message: format!(
                "{} {}",
                if context.is_empty() {
                    "script".to_string()
                } else {
                    format!("function `{}`", context.join(" → "))
                },
                token.clone().into_string().unwrap_or_default()
            ),
        },
        EvalAltResult::ErrorTooManyOperations(_) => ScriptError::Budget {
            file,
            line,
            column,
            message: "too many operations".into(),
        },
        _ => ScriptError::Runtime {
            file,
            line,
            column,
            message,
        },
    }
}

fn deepest_position(e: &EvalAltResult) -> Position {
    match e {
        EvalAltResult::ErrorInFunctionCall(_, _, next, pos) => {
            let p = deepest_position(next);
            if p.is_none() {
                *pos
            } else {
                p
            }
        }
        other => other.position(),
    }
}

/// Removes Rhai's own " (line L, position C)" suffix: we print positions in front.
fn strip_rhai_position(m: &str) -> String {
    match m.rfind(" (line ") {
        Some(i) => m[..i].to_string(),
        None => m.to_string(),
    }
}

impl ScriptHost {
    /// Compiles every script of `mission` (and its stdlib modules and mission script) once.
    /// Returns every syntax error found.
    pub fn new(mission: &Mission, limits: ScriptLimits) -> Result<ScriptHost, Vec<ScriptError>> {
        let log = Arc::new(Mutex::new(Vec::new()));
        let budget = Arc::new(Budget {
            per_call: limits.max_operations_per_call,
            per_tick: limits.max_operations_per_tick,
            used_tick: AtomicU64::new(0),
            used_call: AtomicU64::new(0),
        });
        let engine = sandbox_engine(
            &limits,
            &mission.origin.file,
            log.clone(),
            Some(budget.clone()),
        );
        let mut errors = Vec::new();
        let mut lib = AST::empty();
        let mut files: Vec<PathBuf> = Vec::new();
        if let Some(dir) = stdlib_dir(&mission.origin.file) {
            files.extend(mission.stdlib.iter().map(|n| dir.join(format!("{n}.rhai"))));
        }
        files.extend(mission.script_path.iter().cloned());
        for f in files {
            match std::fs::read_to_string(&f) {
                Ok(text) => {
                    let whole = Script {
                        source: text.clone(),
                        origin: super::spec::Origin {
                            file: f.clone(),
                            line: 1,
                            column: 1,
                        },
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
                Err(e) => errors.push(ScriptError::File {
                    file: f.clone(),
                    message: format!("cannot read: {e}"),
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
        })
    }

    /// Starts a control cycle: resets the per-cycle operation budget.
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
        let Some(c) = self.scripts.get(&(phase, slot)) else {
            return Ok(None);
        };
        let mut scope = base_scope(state.to_rhai(), t_s, self.mem.clone());
        self.budget.used_call.store(0, Ordering::Relaxed);
        let result = self
            .engine
            .eval_ast_with_scope::<Dynamic>(&mut scope, &c.ast);
        let used = self.budget.used_call.swap(0, Ordering::Relaxed);
        self.budget.used_tick.fetch_add(used, Ordering::Relaxed);
        if let Some(m) = scope.get_value::<Dynamic>("mem") {
            self.mem = m;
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
                file: s.origin.file.clone(),
                line: s.origin.line,
                column: s.origin.column,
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
        let v = self.run(phase, slot, t_s, state)?.unwrap_or(Dynamic::UNIT);
        let s = &self.scripts[&(phase, slot)].script;
        let bad = |message: String| ScriptError::Runtime {
            file: s.origin.file.clone(),
            line: s.origin.line,
            column: s.origin.column,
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

/// Compiles one piece of Rhai in the sandbox (for `serpens check` and tests).
pub fn check_syntax(script: &Script, mission: &Path) -> Result<(), ScriptError> {
    let engine = sandbox_engine(&ScriptLimits::default(), mission, Arc::default(), None);
    let scope = base_scope(
        Dynamic::from_map(Map::new()),
        0.0,
        Dynamic::from_map(Map::new()),
    );
    engine
        .compile_with_scope(&scope, &script.source)
        .map(|_| ())
        .map_err(|e| syntax_error(script, &e))
}

/// The sandbox for evaluating a `.rhai` mission once (budget: one control cycle's worth).
pub(crate) fn engine_for_front(mission: &Path, log: Arc<Mutex<Vec<String>>>) -> Engine {
    let l = ScriptLimits::default();
    let budget = Arc::new(Budget {
        per_call: l.max_operations_per_tick,
        per_tick: l.max_operations_per_tick,
        used_tick: AtomicU64::new(0),
        used_call: AtomicU64::new(0),
    });
    sandbox_engine(&l, mission, log, Some(budget))
}

#[cfg(test)]
mod tests {
    use super::*;

    fn mission(body: &str) -> Mission {
        let dir = std::env::temp_dir().join(format!("serpens-script-{}", std::process::id()));
        std::fs::create_dir_all(&dir).ok();
        let path = dir.join("m.yaml");
        let text = format!(
            "name: m\nrobot: {}/missions/robots/paper_snake15.yaml\n{body}",
            env!("CARGO_MANIFEST_DIR")
        );
        let (m, d) = super::super::yaml::parse_yaml(&text, &path);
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
        assert!(matches!(e[0], ScriptError::Syntax { line: 7, .. }), "{e:?}");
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
    fn conditions_must_be_booleans() {
        let m = mission("phases:\n  - name: a\n    controller: hold\n    transitions:\n      - { when: \"1 + 1\", next: done }\n");
        let mut h = ScriptHost::new(&m, ScriptLimits::default()).unwrap();
        let e = h
            .evaluate_transitions(0, &StateView::default())
            .unwrap_err();
        assert!(e.to_string().contains("true or false"), "{e}");
    }
}
