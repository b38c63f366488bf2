//! The sandbox every mission script runs in: the raw engine with pure packages and our API,
//! the limits, the import resolver, and positioned errors. See [`super::script`] for how
//! scripts are compiled and run.

use std::collections::HashMap;
use std::path::{Component, Path, PathBuf};
use std::sync::atomic::{AtomicU64, Ordering};
use std::sync::{Arc, Mutex};

use rhai::module_resolvers::ModuleResolver;
use rhai::packages::{
    ArithmeticPackage, BasicArrayPackage, BasicFnPackage, BasicIteratorPackage, BasicMapPackage,
    BasicMathPackage, BasicStringPackage, LogicPackage, Package,
};
use rhai::{Dynamic, Engine, EvalAltResult, Map, Position, Scope};
use thiserror::Error;

use crate::mission::spec::{min_jerk, Script};
use crate::origin::Origin;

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
    #[error("{origin}: Rhai syntax error: {message}")]
    Syntax { origin: Origin, message: String },
    #[error("{origin}: script error: {message}")]
    Runtime { origin: Origin, message: String },
    #[error("{origin}: script stopped: {message}")]
    Budget { origin: Origin, message: String },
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

    /// File, line and column of the error (0 when unknown).
    pub fn position(&self) -> (&Path, usize, usize) {
        match self {
            ScriptError::Syntax { origin, .. }
            | ScriptError::Runtime { origin, .. }
            | ScriptError::Budget { origin, .. } => (&origin.file, origin.line, origin.column),
            ScriptError::File { file, .. } => (file, 0, 0),
        }
    }
}

/// The environment variable that names a folder searched for stdlib modules before any other.
pub const STDLIB_ENV: &str = "SERPENS_STDLIB";

/// The shipped `stdlib/*.rhai`, built into the binary so that an installed `serpens` has them.
const SHIPPED_STDLIB: &[(&str, &str)] = &[
    ("door", include_str!("../../../stdlib/door.rhai")),
    ("frames", include_str!("../../../stdlib/frames.rhai")),
    (
        "trajectories",
        include_str!("../../../stdlib/trajectories.rhai"),
    ),
    ("units", include_str!("../../../stdlib/units.rhai")),
];

/// A stdlib module found for a mission: the file it was read from (for a built-in module,
/// `(built in)/stdlib/NAME.rhai`) and its text.
#[derive(Debug, Clone, PartialEq)]
pub struct StdlibModule {
    pub file: PathBuf,
    pub text: String,
}

/// Finds stdlib module `name` (without `.rhai`) for the mission file `mission`, in this order:
/// the folder `$SERPENS_STDLIB` names; the nearest ancestor folder of the mission with a
/// `stdlib/NAME.rhai` (a `stdlib/` folder without that file does not hide the others); the
/// shipped module built into the binary. `None` if none has it or `name` leaves its folder.
pub fn stdlib_module(mission: &Path, name: &str) -> Option<StdlibModule> {
    if !stays_inside(name) {
        return None;
    }
    let file_name = format!("{name}.rhai");
    let read = |dir: PathBuf| -> Option<StdlibModule> {
        let file = dir.join(&file_name);
        let (root, canon) = (dir.canonicalize().ok()?, file.canonicalize().ok()?);
        if !canon.starts_with(&root) || !canon.is_file() {
            return None;
        }
        let text = std::fs::read_to_string(&canon).ok()?;
        Some(StdlibModule { file, text })
    };
    if let Some(dir) = std::env::var_os(STDLIB_ENV).filter(|d| !d.is_empty()) {
        if let Some(m) = read(PathBuf::from(dir)) {
            return Some(m);
        }
    }
    let abs = std::path::absolute(mission).unwrap_or_else(|_| mission.to_path_buf());
    if let Some(m) = abs.ancestors().skip(1).find_map(|a| read(a.join("stdlib"))) {
        return Some(m);
    }
    SHIPPED_STDLIB
        .iter()
        .find(|(n, _)| *n == name)
        .map(|(n, text)| StdlibModule {
            file: PathBuf::from(format!("(built in)/stdlib/{n}.rhai")),
            text: (*text).to_string(),
        })
}

/// Resolves `import "name"` to `stdlib/name.rhai` (see [`stdlib_module`]) or
/// `<mission folder>/name.rhai` and nothing else: absolute paths, `..` and paths that leave the
/// folders through links are rejected.
#[derive(Debug)]
pub struct SandboxResolver {
    mission: PathBuf,
    mission_dir: PathBuf,
    cache: Mutex<HashMap<PathBuf, rhai::Shared<rhai::Module>>>,
}

impl SandboxResolver {
    /// A resolver for the mission file `mission`.
    pub fn new(mission: &Path) -> Self {
        SandboxResolver {
            mission: mission.to_path_buf(),
            mission_dir: mission.parent().unwrap_or(Path::new(".")).to_path_buf(),
            cache: Mutex::new(HashMap::new()),
        }
    }

    /// The file an import path names, or why it is refused.
    pub fn file_for(&self, path: &str) -> Result<PathBuf, String> {
        self.source_for(path).map(|m| m.file)
    }

    /// The file and text an import path names, or why it is refused.
    pub fn source_for(&self, path: &str) -> Result<StdlibModule, String> {
        if !stays_inside(path) {
            return Err(format!(
                "import `{path}` refused: only modules in stdlib/ or the mission folder may be imported"
            ));
        }
        let stem = path.strip_suffix(".rhai").unwrap_or(path);
        if let Some(rest) = stem.strip_prefix("stdlib/") {
            return stdlib_module(&self.mission, rest)
                .ok_or_else(|| format!("import `{path}`: no such module in stdlib/"));
        }
        let file = self.mission_dir.join(format!("{stem}.rhai"));
        if let (Ok(root), Ok(canon)) = (self.mission_dir.canonicalize(), file.canonicalize()) {
            if canon.starts_with(&root) && canon.is_file() {
                if let Ok(text) = std::fs::read_to_string(&canon) {
                    return Ok(StdlibModule { file: canon, text });
                }
            }
        }
        stdlib_module(&self.mission, stem).ok_or_else(|| {
            format!("import `{path}`: no such module in stdlib/ or the mission folder")
        })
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
        let StdlibModule { file, text } = self
            .source_for(path)
            .map_err(|m| EvalAltResult::ErrorRuntime(Dynamic::from(m), pos))?;
        if let Some(m) = self.cache.lock().ok().and_then(|c| c.get(&file).cloned()) {
            return Ok(m);
        }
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
    (
        "log",
        1,
        "adds a line to the mission log (telemetry and terminal)",
    ),
];

/// Native Rust functions a library user adds to the sandbox (see `docs/missions.md`).
///
/// Each registrar gets the sandboxed [`Engine`] after our API is registered and before any
/// script of the mission is compiled, so every hook, condition and target function can call
/// what it registers. The functions are trusted host code: the sandbox's guarantees (no file,
/// network or time access) and the operation budget do not reach inside them (a call counts as
/// one operation), so keep them pure and fast.
///
/// ```
/// use serpens::mission::script::NativeFunctions;
///
/// let natives = NativeFunctions::new().with(|engine: &mut rhai::Engine| {
///     engine.register_fn("double", |x: f64| 2.0 * x);
/// });
/// assert_eq!(natives.len(), 1);
/// ```
#[derive(Clone, Default)]
pub struct NativeFunctions {
    registrars: Vec<Registrar>,
}

/// Registers functions into an engine.
type Registrar = Arc<dyn Fn(&mut Engine) + Send + Sync>;

impl NativeFunctions {
    /// No functions.
    pub fn new() -> Self {
        Self::default()
    }

    /// Adds a registrar (builder style).
    pub fn with(mut self, register: impl Fn(&mut Engine) + Send + Sync + 'static) -> Self {
        self.add(register);
        self
    }

    /// Adds a registrar.
    pub fn add(&mut self, register: impl Fn(&mut Engine) + Send + Sync + 'static) {
        self.registrars.push(Arc::new(register));
    }

    /// These registrars, then `other`'s (which may replace functions of the same signature).
    pub fn and(mut self, other: &NativeFunctions) -> Self {
        self.registrars.extend(other.registrars.iter().cloned());
        self
    }

    /// Number of registrars.
    pub fn len(&self) -> usize {
        self.registrars.len()
    }

    /// No registrars?
    pub fn is_empty(&self) -> bool {
        self.registrars.is_empty()
    }

    /// Runs every registrar on `engine`, in the order they were added.
    pub(crate) fn register_into(&self, engine: &mut Engine) {
        for r in &self.registrars {
            r(engine);
        }
    }
}

impl std::fmt::Debug for NativeFunctions {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("NativeFunctions")
            .field("registrars", &self.registrars.len())
            .finish()
    }
}

/// Operation counters behind `on_progress`.
pub(crate) struct Budget {
    pub(crate) per_call: u64,
    pub(crate) per_tick: u64,
    pub(crate) used_tick: AtomicU64,
    pub(crate) used_call: AtomicU64,
}

/// The sandboxed engine: raw engine, pure packages, our API, limits and the resolver.
/// `log` lines go to `log`; the budget is enforced through `budget`.
pub(crate) fn sandbox_engine(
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
    // Reading a map field that is not there is an error, not `()`: a misspelled `state` field
    // in a condition would otherwise read as `()` and the guard would never fire. Test for an
    // optional field with `"name" in map`.
    e.set_fail_on_invalid_map_property(true);
    e.set_max_call_levels(limits.max_call_levels);
    e.set_max_expr_depths(limits.max_expr_depths.0, limits.max_expr_depths.1);
    e.set_max_string_size(limits.max_string_size);
    e.set_max_array_size(limits.max_array_size);
    e.set_max_map_size(limits.max_map_size);
    e.set_max_modules(limits.max_modules);
    e.set_module_resolver(SandboxResolver::new(mission));
    e.register_fn("deg", |x: f64| x.to_radians());
    e.register_fn("deg", |x: i64| (x as f64).to_radians());
    e.register_fn("min_jerk", |tau: f64| min_jerk(tau).0);
    e.register_fn("min_jerk_rate", |tau: f64| min_jerk(tau).1);
    e.register_fn("lerp", |a: f64, b: f64, s: f64| a + (b - a) * s);
    e.register_fn("clamp", |x: f64, lo: f64, hi: f64| x.max(lo).min(hi));
    e.register_fn("wrap_angle", crate::math::wrap_angle);
    register_string_concat(&mut e);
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

/// `"text " + 0.65`, `2 + " s"`, `"ok: " + true` and the like: the string concatenations users
/// write, both orders (the raw engine has only string + string and string + char). Floats print
/// as Rhai's `to_string` does (`1.0`, `0.65`).
fn register_string_concat(e: &mut Engine) {
    use rhai::ImmutableString as S;
    let float = |x: f64| format!("{x:?}");
    e.register_fn("+", move |s: S, x: f64| format!("{s}{}", float(x)));
    e.register_fn("+", move |x: f64, s: S| format!("{}{s}", float(x)));
    e.register_fn("+", |s: S, x: i64| format!("{s}{x}"));
    e.register_fn("+", |x: i64, s: S| format!("{x}{s}"));
    e.register_fn("+", |s: S, x: bool| format!("{s}{x}"));
    e.register_fn("+", |x: bool, s: S| format!("{x}{s}"));
}

/// The scope every script is compiled and run with.
pub(crate) fn base_scope(state: Dynamic, t_s: f64, mem: Dynamic) -> Scope<'static> {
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
        origin: Origin::new(script.origin.file.clone(), line, column),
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
    let origin = match library {
        Some((src, err)) => {
            let p = deepest_position(err);
            Origin::new(src, p.line().unwrap_or(0), p.position().unwrap_or(0))
        }
        None => {
            let p = e.position();
            let (l, c) = script.file_position(p.line().unwrap_or(0), p.position().unwrap_or(0));
            Origin::new(script.origin.file.clone(), l, c)
        }
    };
    match inner {
        EvalAltResult::ErrorTerminated(token, _) => ScriptError::Budget {
            origin,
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
            origin,
            message: "too many operations".into(),
        },
        _ => ScriptError::Runtime { origin, message },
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

/// Is `rel` a plain relative path that stays inside its folder (no `..`, not absolute)?
pub fn stays_inside(rel: &str) -> bool {
    Path::new(rel)
        .components()
        .all(|c| matches!(c, Component::Normal(_) | Component::CurDir))
}
