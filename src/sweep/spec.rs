//! The sweep file (`docs/sweeps.md`): parsed with unknown fields rejected (yaml_serde's errors
//! carry line and column), then checked field by field, each error at its `file:line:col`.

use std::path::{Path, PathBuf};

use serde::Deserialize;
use serde_yaml::Value;

use super::path::{as_number, FieldPath, FileKind};
use super::SweepError;
use crate::backend::physics::{PhysicsError, PhysicsParams, WheelAxles};
use crate::mission::compile::yaml_field_position;
use crate::mission::Diagnostic;

/// The file as written.
#[derive(Debug, Clone, Deserialize, schemars::JsonSchema)]
#[serde(deny_unknown_fields)]
struct SweepFile {
    /// Sweep name.
    #[serde(default)]
    name: Option<String>,
    /// Mission file, relative to the sweep file.
    mission: String,
    /// Backend the cases run on; default `kinematic`.
    #[serde(default)]
    #[schemars(with = "Option<BackendKind>")]
    backend: Option<String>,
    /// Number of cases drawn (distribution variables).
    #[serde(default)]
    samples: Option<u64>,
    /// Seed of the draws.
    #[serde(default)]
    seed: Option<u64>,
    /// How grid variables combine; default `product`.
    #[serde(default)]
    design: Option<Design>,
    /// Mission time limit of each case (s).
    #[serde(default)]
    time_limit_s: Option<f64>,
    /// The physics backend's time step and solver iterations (`backend: physics` only).
    #[serde(default)]
    physics: Option<PhysicsSolver>,
    /// What a passed case is.
    #[serde(default)]
    pass: PassCriteria,
    /// The swept variables.
    #[serde(default)]
    vary: Vec<VariableRaw>,
    /// Fields computed from the drawn ones.
    #[serde(default)]
    derive: Vec<DerivedRaw>,
}

/// The JSON Schema of a sweep file, from the type the loader deserializes.
pub fn sweep_file_schema() -> schemars::Schema {
    schemars::schema_for!(SweepFile)
}

/// The physics backend's solver settings a sweep may set; each absent one keeps its default
/// (`PhysicsParams::default`).
#[derive(Debug, Clone, Default, Deserialize, schemars::JsonSchema)]
#[serde(deny_unknown_fields)]
struct PhysicsSolver {
    /// Rigid-body time step (s); default 0.005.
    #[serde(default)]
    step_s: Option<f64>,
    /// Solver iterations per step; default 4.
    #[serde(default)]
    solver_iterations: Option<u32>,
    /// Gauss–Seidel iterations per solver iteration; default 1.
    #[serde(default)]
    pgs_iterations: Option<u32>,
    /// How the wheels turn on their links: `multibody` (default) or `impulse`.
    #[serde(default)]
    wheel_axles: Option<WheelAxles>,
}

/// The physics backend's solver settings (step, iterations, wheel axles) that every case of a
/// physics sweep runs with: the file's `physics:` section over the defaults
/// (`PhysicsParams::default`). `plan.json` records them.
#[derive(Debug, Clone, Copy, PartialEq, serde::Serialize, Deserialize)]
pub struct Solver {
    pub step_s: f64,
    pub solver_iterations: usize,
    /// Absent from the plans of sweeps written before it: their default.
    #[serde(default = "default_pgs_iterations")]
    pub pgs_iterations: usize,
    #[serde(default)]
    pub wheel_axles: WheelAxles,
}

fn default_pgs_iterations() -> usize {
    PhysicsParams::default().pgs_iterations
}

impl Default for Solver {
    fn default() -> Self {
        let d = PhysicsParams::default();
        Solver {
            step_s: d.step_s,
            solver_iterations: d.solver_iterations,
            pgs_iterations: d.pgs_iterations,
            wheel_axles: d.wheel_axles,
        }
    }
}

impl Solver {
    /// The physics backend's parameters: the defaults with this step and iteration count.
    pub fn params(self) -> PhysicsParams {
        PhysicsParams {
            step_s: self.step_s,
            solver_iterations: self.solver_iterations,
            pgs_iterations: self.pgs_iterations,
            wheel_axles: self.wheel_axles,
            ..PhysicsParams::default()
        }
    }
}

/// How grid variables combine.
#[derive(
    Debug, Clone, Copy, PartialEq, Eq, Deserialize, serde::Serialize, schemars::JsonSchema,
)]
#[serde(rename_all = "snake_case")]
pub enum Design {
    /// Every combination of the grids (the last variable fastest); distributions are drawn on
    /// every case.
    Product,
    /// One variable at a time takes each of its values, the others keep their nominal value.
    OneAtATime,
}

/// What a passed case is, beyond the mission's own `expect` (default `outcome: passed`).
#[derive(Debug, Clone, Default, PartialEq, Deserialize, serde::Serialize, schemars::JsonSchema)]
#[serde(deny_unknown_fields)]
pub struct PassCriteria {
    /// The simulator's truth must say passed (every link through, the door closed).
    #[serde(default)]
    pub sim_passed: bool,
    /// At most this many collisions.
    #[serde(default)]
    pub max_collisions: Option<usize>,
    /// Every joint stayed below its limit (`max_joint_ratio < 1`).
    #[serde(default)]
    pub joints_below_limit: bool,
    /// `V2` and `V3` stayed positive (no singular configuration, Eq. 15).
    #[serde(default)]
    pub v2_v3_positive: bool,
}

#[derive(Debug, Clone, Deserialize, schemars::JsonSchema)]
#[serde(deny_unknown_fields)]
struct VariableRaw {
    /// Field path it sets, e.g. `world.door.width_m` or `mission.params.k_v`.
    #[serde(default)]
    field: Option<String>,
    /// Name in derived expressions and results; default: the field path.
    #[serde(default)]
    name: Option<String>,
    /// A grid: each value in turn.
    #[serde(default)]
    #[schemars(with = "Option<Vec<serde_json::Value>>")]
    values: Option<Vec<Value>>,
    /// Uniform in `[lo, hi]`.
    #[serde(default)]
    uniform: Option<[f64; 2]>,
    /// Normal distribution.
    #[serde(default)]
    normal: Option<NormalRaw>,
    /// One of the values, each equally likely.
    #[serde(default)]
    #[schemars(with = "Option<Vec<serde_json::Value>>")]
    choice: Option<Vec<Value>>,
    /// Value when not swept (one-at-a-time designs).
    #[serde(default)]
    #[schemars(with = "Option<serde_json::Value>")]
    nominal: Option<Value>,
}

#[derive(Debug, Clone, Deserialize, schemars::JsonSchema)]
#[serde(deny_unknown_fields)]
struct NormalRaw {
    /// Mean.
    mean: f64,
    /// Standard deviation.
    sd: f64,
}

#[derive(Debug, Clone, Deserialize, schemars::JsonSchema)]
#[serde(deny_unknown_fields)]
struct DerivedRaw {
    /// Field path it sets.
    field: String,
    /// Name in the results; default: the field path.
    #[serde(default)]
    name: Option<String>,
    /// Rhai expression of the variables (and `nominal`).
    expr: String,
}

/// Where a variable's values come from.
#[derive(Debug, Clone, PartialEq)]
pub enum Source {
    /// A grid: each value in turn.
    Values(Vec<Value>),
    /// Uniform in `[lo, hi]`.
    Uniform { lo: f64, hi: f64 },
    /// Normal with mean and standard deviation.
    Normal { mean: f64, sd: f64 },
    /// One of the values, each equally likely.
    Choice(Vec<Value>),
}

/// A swept variable.
#[derive(Debug, Clone, PartialEq)]
pub struct Variable {
    /// The name derived expressions and the results use.
    pub name: String,
    /// The field it sets; none: a free variable only derived fields use.
    pub field: Option<FieldPath>,
    pub source: Source,
    /// The value when not swept (one-at-a-time designs): the file's, or `nominal:`.
    pub nominal: Option<Value>,
}

/// A field computed from the drawn ones by a Rhai expression.
#[derive(Debug, Clone, PartialEq)]
pub struct Derived {
    pub name: String,
    pub field: FieldPath,
    pub expr: String,
    /// Line of the expression in the sweep file (for script errors).
    pub line: usize,
    /// The file's value of the field, as a number if it is one (`nominal` in the expression).
    pub nominal: Option<f64>,
}

/// The backends a sweep can run on.
#[derive(
    Debug, Clone, Copy, PartialEq, Eq, serde::Serialize, Deserialize, schemars::JsonSchema,
)]
#[serde(rename_all = "snake_case")]
pub enum BackendKind {
    /// The kinematic simulator (`backend/sim`).
    Kinematic,
    /// The rigid-body simulator (`backend/physics`, `docs/physics.md`) with its default
    /// parameters.
    Physics,
}

/// Backend names a sweep file may give.
pub const BACKEND_NAMES: [&str; 2] = ["kinematic", "physics"];

fn backend_of(name: &str) -> Result<BackendKind, String> {
    match name {
        "kinematic" => Ok(BackendKind::Kinematic),
        "physics" => Ok(BackendKind::Physics),
        other => Err(format!(
            "unknown backend `{other}` (known: {})",
            BACKEND_NAMES.join(", ")
        )),
    }
}

/// A validated sweep.
#[derive(Debug, Clone)]
pub struct Sweep {
    /// The sweep file.
    pub path: PathBuf,
    pub name: String,
    /// The mission file (absolute or relative to the working folder, resolved from the sweep
    /// file's folder).
    pub mission: PathBuf,
    pub backend: BackendKind,
    /// The physics solver of the cases (`None` unless `backend` is the physics backend).
    pub solver: Option<Solver>,
    pub samples: u64,
    pub seed: u64,
    pub design: Design,
    pub time_limit_s: Option<f64>,
    pub pass: PassCriteria,
    pub variables: Vec<Variable>,
    pub derived: Vec<Derived>,
}

/// The YAML trees of a mission's files as written.
#[derive(Debug, Clone)]
pub struct Trees {
    pub mission_text: String,
    pub mission: Option<Value>,
    pub robot_path: PathBuf,
    pub robot: Value,
    pub world_path: Option<PathBuf>,
    pub world: Option<Value>,
}

fn read_tree(path: &Path) -> Result<(String, Value), SweepError> {
    let text = std::fs::read_to_string(path).map_err(|e| SweepError::Io {
        path: path.to_path_buf(),
        message: e.to_string(),
    })?;
    let tree = serde_yaml::from_str(&text).map_err(|e| {
        let (line, column, message) = crate::robot::yaml_error_parts(&e);
        SweepError::Invalid(vec![Diagnostic::error(path, line, column, message)])
    })?;
    Ok((text, tree))
}

impl Trees {
    /// Reads the mission and, through its `robot:` and `world:`, the other two files.
    pub fn read(mission: &Path) -> Result<Trees, SweepError> {
        let is_yaml = matches!(
            mission.extension().and_then(|e| e.to_str()),
            Some("yaml" | "yml")
        );
        let loaded = crate::mission::Mission::load(mission)
            .map_err(|e| SweepError::Mission(e.to_string()))?;
        let (mission_text, tree) = if is_yaml {
            let (t, v) = read_tree(mission)?;
            (t, Some(v))
        } else {
            (String::new(), None)
        };
        let (_, robot) = read_tree(&loaded.robot_path)?;
        let world = match &loaded.world_path {
            Some(p) => Some(read_tree(p)?.1),
            None => None,
        };
        Ok(Trees {
            mission_text,
            mission: tree,
            robot_path: loaded.robot_path,
            robot,
            world_path: loaded.world_path,
            world,
        })
    }

    /// The tree a field is in, if the mission has that file (as YAML).
    pub fn tree(&self, kind: FileKind) -> Option<&Value> {
        match kind {
            FileKind::Mission => self.mission.as_ref(),
            FileKind::Robot => Some(&self.robot),
            FileKind::World => self.world.as_ref(),
        }
    }

    /// The tree a field is in, to change.
    pub fn tree_mut(&mut self, kind: FileKind) -> Option<&mut Value> {
        match kind {
            FileKind::Mission => self.mission.as_mut(),
            FileKind::Robot => Some(&mut self.robot),
            FileKind::World => self.world.as_mut(),
        }
    }
}

/// Collects the errors of one sweep file, each at its field's position.
struct Checker<'a> {
    path: &'a Path,
    text: &'a str,
    errors: Vec<Diagnostic>,
}

impl Checker<'_> {
    fn error(&mut self, field: &str, message: String) {
        let (line, column) = yaml_field_position(self.path, self.text, field);
        self.errors
            .push(Diagnostic::error(self.path, line, column, message));
    }
}

/// The physics solver of a sweep: the defaults with the file's `physics:` section, each number
/// checked as the command line's are (`PhysicsParams::validate`); `None` for another backend.
fn check_physics(
    c: &mut Checker,
    written: Option<&PhysicsSolver>,
    backend: BackendKind,
) -> Option<Solver> {
    if backend != BackendKind::Physics {
        if written.is_some() {
            c.error(
                "physics",
                "`physics:` sets the physics backend's solver: it needs `backend: physics`".into(),
            );
        }
        return None;
    }
    let d = Solver::default();
    let solver = written.map_or(d, |w| Solver {
        step_s: w.step_s.unwrap_or(d.step_s),
        solver_iterations: w
            .solver_iterations
            .map_or(d.solver_iterations, |n| n as usize),
        pgs_iterations: w.pgs_iterations.map_or(d.pgs_iterations, |n| n as usize),
        wheel_axles: w.wheel_axles.unwrap_or(d.wheel_axles),
    });
    if let Err(e) = solver.params().validate() {
        match &e {
            PhysicsError::Params { field, message } => {
                c.error(&format!("physics.{field}"), message.clone())
            }
            _ => c.error("physics", e.to_string()),
        }
    }
    Some(solver)
}

fn valid_name(n: &str) -> bool {
    let mut c = n.chars();
    c.next()
        .is_some_and(|f| f.is_ascii_alphabetic() || f == '_')
        && c.all(|x| x.is_ascii_alphanumeric() || x == '_')
        && n != "nominal"
}

fn scalar(v: &Value) -> bool {
    match v {
        Value::Number(n) => n.as_f64().is_some_and(f64::is_finite),
        Value::String(_) | Value::Bool(_) => true,
        _ => as_number(v).is_some_and(f64::is_finite),
    }
}

impl Sweep {
    /// Reads and checks a sweep file, and the mission it names (which must load).
    pub fn load(path: &Path) -> Result<(Sweep, Trees), SweepError> {
        let text = std::fs::read_to_string(path).map_err(|e| SweepError::Io {
            path: path.to_path_buf(),
            message: e.to_string(),
        })?;
        Self::from_str(&text, path)
    }

    /// Parses and checks a sweep held in `text` (`path`: the file it came from; the mission is
    /// relative to its folder).
    pub fn from_str(text: &str, path: &Path) -> Result<(Sweep, Trees), SweepError> {
        let f: SweepFile = serde_yaml::from_str(text).map_err(|e| {
            let (line, column, message) = crate::robot::yaml_error_parts(&e);
            SweepError::Invalid(vec![Diagnostic::error(path, line, column, message)])
        })?;
        let mut c = Checker {
            path,
            text,
            errors: Vec::new(),
        };
        let mission = path.parent().unwrap_or(Path::new(".")).join(&f.mission);
        let trees = match Trees::read(&mission) {
            Ok(t) => Some(t),
            Err(e) => {
                c.error("mission", format!("`{}`: {e}", f.mission));
                None
            }
        };
        let backend = match backend_of(f.backend.as_deref().unwrap_or("kinematic")) {
            Ok(b) => b,
            Err(m) => {
                c.error("backend", m);
                BackendKind::Kinematic
            }
        };
        if let Some(t) = f.time_limit_s {
            if !(t.is_finite() && t > 0.0) {
                c.error(
                    "time_limit_s",
                    format!("must be a positive number of seconds, got {t}"),
                );
            }
        }
        let solver = check_physics(&mut c, f.physics.as_ref(), backend);
        let design = f.design.unwrap_or(Design::Product);
        let mut variables = Vec::new();
        for (i, v) in f.vary.iter().enumerate() {
            if let Some(var) = check_variable(&mut c, i, v, trees.as_ref(), design) {
                variables.push(var);
            }
        }
        let mut derived = Vec::new();
        for (i, d) in f.derive.iter().enumerate() {
            if let Some(x) = check_derived(&mut c, i, d, trees.as_ref()) {
                derived.push(x);
            }
        }
        check_names(&mut c, &variables, &derived);
        let samples = check_samples(&mut c, f.samples, design, &variables);
        if !c.errors.is_empty() {
            return Err(SweepError::Invalid(c.errors));
        }
        let trees = trees.ok_or_else(|| SweepError::Mission("the mission did not load".into()))?;
        let name = f.name.unwrap_or_else(|| {
            path.file_stem()
                .and_then(|s| s.to_str())
                .unwrap_or("sweep")
                .to_string()
        });
        Ok((
            Sweep {
                path: path.to_path_buf(),
                name,
                mission,
                backend,
                solver,
                samples,
                seed: f.seed.unwrap_or(0),
                design,
                time_limit_s: f.time_limit_s,
                pass: f.pass,
                variables,
                derived,
            },
            trees,
        ))
    }

    /// The number of grid combinations (product) or grid values (one at a time).
    pub fn grid_size(&self) -> u64 {
        grid_size(self.design, &self.variables)
    }
}

fn grid_size(design: Design, vars: &[Variable]) -> u64 {
    let sizes = vars.iter().filter_map(|v| match &v.source {
        Source::Values(x) => Some(x.len() as u64),
        _ => None,
    });
    match design {
        Design::Product => sizes.fold(1u64, |a, b| a.saturating_mul(b)),
        Design::OneAtATime => sizes.sum(),
    }
}

fn check_samples(c: &mut Checker, samples: Option<u64>, design: Design, vars: &[Variable]) -> u64 {
    let random = vars
        .iter()
        .position(|v| !matches!(v.source, Source::Values(_)));
    match samples {
        Some(0) => {
            c.error("samples", "must be at least 1".into());
            0
        }
        Some(n) => n,
        None if random.is_some() => {
            c.error(
                &format!("vary[{}]", random.unwrap_or(0)),
                "give `samples: N` (a sweep with distributions has no natural size)".into(),
            );
            0
        }
        None if design == Design::OneAtATime && vars.is_empty() => {
            c.error("vary", "a one-at-a-time sweep needs a grid variable".into());
            0
        }
        None => grid_size(design, vars),
    }
}

fn check_variable(
    c: &mut Checker,
    i: usize,
    v: &VariableRaw,
    trees: Option<&Trees>,
    design: Design,
) -> Option<Variable> {
    let at = format!("vary[{i}]");
    let field = match &v.field {
        Some(text) => match FieldPath::parse(text) {
            Ok(p) => Some(p),
            Err(m) => {
                c.error(&format!("{at}.field"), m);
                return None;
            }
        },
        None => None,
    };
    let mut nominal = v.nominal.clone();
    if let (Some(p), Some(t)) = (&field, trees) {
        match t.tree(p.file) {
            None if p.file == FileKind::Mission => {
                c.error(
                    &format!("{at}.field"),
                    format!(
                        "`{p}`: the mission is a Rhai file; only its robot and world can be swept"
                    ),
                );
                return None;
            }
            None => {
                c.error(
                    &format!("{at}.field"),
                    format!("`{p}`: the mission has no world file"),
                );
                return None;
            }
            Some(tree) => {
                if let Err(m) = p.check(tree) {
                    c.error(&format!("{at}.field"), format!("`{p}`: {m}"));
                    return None;
                }
                if nominal.is_none() {
                    nominal = p.get(tree).cloned();
                }
            }
        }
    }
    let given = [
        v.values.is_some(),
        v.uniform.is_some(),
        v.normal.is_some(),
        v.choice.is_some(),
    ];
    if given.iter().filter(|g| **g).count() != 1 {
        c.error(
            &at,
            "give exactly one of `values`, `uniform`, `normal`, `choice`".into(),
        );
        return None;
    }
    let list = |c: &mut Checker, key: &str, l: &Vec<Value>| -> Option<Vec<Value>> {
        if l.is_empty() {
            c.error(&format!("{at}.{key}"), "must not be empty".into());
            return None;
        }
        if let Some(j) = l.iter().position(|x| !scalar(x)) {
            c.error(
                &format!("{at}.{key}"),
                format!("entry {j} must be a finite number, an angle, a string or a boolean"),
            );
            return None;
        }
        Some(l.clone())
    };
    let source = if let Some(l) = &v.values {
        Source::Values(list(c, "values", l)?)
    } else if let Some(l) = &v.choice {
        Source::Choice(list(c, "choice", l)?)
    } else if let Some([lo, hi]) = v.uniform {
        if !(lo.is_finite() && hi.is_finite() && lo <= hi) {
            c.error(
                &format!("{at}.uniform"),
                format!("need finite lo ≤ hi, got [{lo}, {hi}]"),
            );
            return None;
        }
        Source::Uniform { lo, hi }
    } else if let Some(n) = &v.normal {
        if !(n.mean.is_finite() && n.sd.is_finite() && n.sd >= 0.0) {
            c.error(
                &format!("{at}.normal"),
                format!(
                    "need a finite mean and sd ≥ 0, got mean {} sd {}",
                    n.mean, n.sd
                ),
            );
            return None;
        }
        Source::Normal {
            mean: n.mean,
            sd: n.sd,
        }
    } else {
        return None;
    };
    if design == Design::OneAtATime {
        if !matches!(source, Source::Values(_)) {
            c.error(
                &at,
                "a one-at-a-time sweep takes grids (`values`) only".into(),
            );
            return None;
        }
        if nominal.is_none() {
            c.error(
                &at,
                "a variable without a field needs `nominal:` here".into(),
            );
            return None;
        }
    }
    let name = match (&v.name, &field) {
        (Some(n), _) => n.clone(),
        (None, Some(p)) => p.default_name(),
        (None, None) => {
            c.error(&at, "a variable without a field needs a `name`".into());
            return None;
        }
    };
    Some(Variable {
        name,
        field,
        source,
        nominal,
    })
}

fn check_derived(
    c: &mut Checker,
    i: usize,
    d: &DerivedRaw,
    trees: Option<&Trees>,
) -> Option<Derived> {
    let at = format!("derive[{i}]");
    let field = match FieldPath::parse(&d.field) {
        Ok(p) => p,
        Err(m) => {
            c.error(&format!("{at}.field"), m);
            return None;
        }
    };
    let mut nominal = None;
    if let Some(t) = trees {
        match t.tree(field.file) {
            None => {
                c.error(
                    &format!("{at}.field"),
                    format!("`{field}`: the mission has no such file in YAML"),
                );
                return None;
            }
            Some(tree) => {
                if let Err(m) = field.check(tree) {
                    c.error(&format!("{at}.field"), format!("`{field}`: {m}"));
                    return None;
                }
                nominal = field.get(tree).and_then(as_number);
            }
        }
    }
    let (line, _) = yaml_field_position(c.path, c.text, &format!("{at}.expr"));
    if let Err(e) = rhai::Engine::new_raw().compile_expression(&d.expr) {
        c.error(&format!("{at}.expr"), format!("not a Rhai expression: {e}"));
        return None;
    }
    Some(Derived {
        name: d.name.clone().unwrap_or_else(|| field.default_name()),
        field,
        expr: d.expr.clone(),
        line,
        nominal,
    })
}

fn check_names(c: &mut Checker, vars: &[Variable], derived: &[Derived]) {
    let mut seen: Vec<&str> = Vec::new();
    let names = vars
        .iter()
        .enumerate()
        .map(|(i, v)| (format!("vary[{i}]"), v.name.as_str()))
        .chain(
            derived
                .iter()
                .enumerate()
                .map(|(i, d)| (format!("derive[{i}]"), d.name.as_str())),
        );
    for (at, n) in names {
        if !valid_name(n) {
            c.error(
                &at,
                format!("`{n}` is not a usable name (letters, digits, `_`; not `nominal`)"),
            );
        } else if seen.contains(&n) {
            c.error(&at, format!("the name `{n}` is used twice"));
        }
        seen.push(n);
    }
    let mut fields: Vec<&str> = Vec::new();
    let all = vars
        .iter()
        .filter_map(|v| v.field.as_ref())
        .chain(derived.iter().map(|d| &d.field));
    for f in all {
        if fields.contains(&f.text.as_str()) {
            c.error("vary", format!("the field `{f}` is set twice"));
        }
        fields.push(&f.text);
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_plan_written_before_the_gauss_seidel_and_axle_settings_reads_as_their_defaults() {
        let old: Solver = serde_json::from_str(r#"{"step_s":0.005,"solver_iterations":4}"#)
            .expect("an older plan's solver");
        assert_eq!(old, Solver::default());
        let impulse: Solver = serde_json::from_str(
            r#"{"step_s":0.005,"solver_iterations":4,"pgs_iterations":4,"wheel_axles":"impulse"}"#,
        )
        .expect("a plan's solver");
        assert_eq!(impulse.params().wheel_axles, WheelAxles::Impulse);
        assert_eq!(impulse.params().pgs_iterations, 4);
    }
}
