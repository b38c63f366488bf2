//! The crate's layers point one way: this test reads the module paths every file of `src/`
//! names (`crate::…`, `super::…`, `self::…` and a `mod.rs`'s own child modules) and fails on an
//! import against the direction below. Test code (from a file's first `#[cfg(test)]` on, and
//! the `tests.rs`/`*_tests.rs` files) is not read.
//!
//! Inside `mission/` (lowest first): `spec` (plain data) and `operator` (input sources) ←
//! `script` (Rhai engine, sandbox, `state`) ← `compile` (file formats, validation, `serpens
//! check`) and `run` (the tick loop, targets, launch, suite). Nothing imports `run` but `run`
//! itself, `main.rs` and callers of its entry points `run::launch` and `run::suite`. Code inside
//! `mission/` imports through the layers' own paths, not through the re-exports of
//! `mission/mod.rs` (the public paths kept for users).
//!
//! Across the crate (lowest first): `number`, `math`, `origin` ← `kinematics` ← `robot` ← `control` ←
//! `backend`, `telemetry` ← `mission` ← the commands. The files of `backend/` itself (the
//! `Backend` trait and what every backend shares) name no backend (`sim`, `dynamixel`, …).

use std::collections::BTreeSet;
use std::path::{Path, PathBuf};

/// One module path a file names, resolved from the crate root (`["mission", "run", "runner"]`).
type ModPath = Vec<String>;

/// A source file: its module path and its text without comments and test code.
struct Source {
    file: String,
    module: ModPath,
    code: String,
}

/// A violation: file, the path it names, and the rule.
#[derive(Debug, PartialEq)]
struct Violation {
    file: String,
    names: String,
    rule: &'static str,
}

fn seg(p: &[&str]) -> ModPath {
    p.iter().map(|s| s.to_string()).collect()
}

fn starts(p: &[String], prefix: &[&str]) -> bool {
    p.len() >= prefix.len() && p.iter().zip(prefix).all(|(a, b)| a == b)
}

/// The module path of a file below `src/` (`mission/run/mod.rs` → `mission::run`).
fn module_of(rel: &Path) -> ModPath {
    let mut parts: Vec<String> = rel
        .components()
        .map(|c| c.as_os_str().to_string_lossy().into_owned())
        .collect();
    let last = parts.pop().unwrap_or_default();
    let stem = last.trim_end_matches(".rs").to_string();
    let is_mod_rs = matches!(stem.as_str(), "mod" | "lib" | "main");
    if !is_mod_rs {
        parts.push(stem);
    } else if stem == "main" {
        parts.push("main".into());
    }
    parts
}

/// The text without comments and without the test code at the end of the file.
fn code_of(text: &str) -> String {
    let mut out = String::new();
    for line in text.lines() {
        let t = line.trim_start();
        if t.starts_with("#[cfg(test)]") {
            break;
        }
        let line = match line.find("//") {
            Some(i) => &line[..i],
            None => line,
        };
        out.push_str(line);
        out.push('\n');
    }
    out
}

/// The child modules a file declares (`mod x;`, `pub mod x;`, `pub(crate) mod x;`).
fn children(code: &str) -> BTreeSet<String> {
    let mut out = BTreeSet::new();
    for line in code.lines() {
        let mut t = line.trim();
        for p in ["pub(crate) ", "pub(super) ", "pub "] {
            t = t.strip_prefix(p).unwrap_or(t);
        }
        if let Some(rest) = t.strip_prefix("mod ") {
            if let Some(name) = rest.strip_suffix(';') {
                out.insert(name.trim().to_string());
            }
        }
    }
    out
}

/// Expands a path that may end in a `{…}` group (nested groups too) into its full paths.
fn expand(prefix: &[String], rest: &str, out: &mut Vec<ModPath>) {
    let rest = rest.trim();
    if let Some(inner) = rest.strip_prefix('{') {
        let inner = inner.strip_suffix('}').unwrap_or(inner);
        let mut depth = 0;
        let mut start = 0;
        for (i, c) in inner.char_indices() {
            match c {
                '{' => depth += 1,
                '}' => depth -= 1,
                ',' if depth == 0 => {
                    expand(prefix, &inner[start..i], out);
                    start = i + 1;
                }
                _ => {}
            }
        }
        expand(prefix, &inner[start..], out);
        return;
    }
    let mut p = prefix.to_vec();
    let mut rest = rest;
    loop {
        let end = rest
            .find(|c: char| !(c.is_ascii_alphanumeric() || c == '_'))
            .unwrap_or(rest.len());
        let name = &rest[..end];
        if name.is_empty() {
            break;
        }
        if name != "self" {
            p.push(name.to_string());
        }
        rest = &rest[end..];
        match rest.strip_prefix("::") {
            Some(r) if r.starts_with('{') => {
                let close = matching_brace(r);
                expand(&p, &r[..close], out);
                return;
            }
            Some(r) => rest = r,
            None => break,
        }
    }
    if !p.is_empty() {
        out.push(p);
    }
}

/// The end (exclusive) of the `{…}` group `s` starts with.
fn matching_brace(s: &str) -> usize {
    let mut depth = 0;
    for (i, c) in s.char_indices() {
        match c {
            '{' => depth += 1,
            '}' => {
                depth -= 1;
                if depth == 0 {
                    return i + 1;
                }
            }
            _ => {}
        }
    }
    s.len()
}

/// Every module path the code names, resolved from the crate root.
fn named_paths(src: &Source) -> Vec<ModPath> {
    let kids = children(&src.code);
    // The module `self::` names (`super::` is its parent); main.rs is a crate root of its own.
    let here: ModPath = if src.module == seg(&["main"]) {
        Vec::new()
    } else {
        src.module.clone()
    };
    let text = src.code.as_str();
    let bytes = text.as_bytes();
    let ident = |b: u8| b.is_ascii_alphanumeric() || b == b'_';
    let mut out = Vec::new();
    let mut i = 0;
    while i < bytes.len() {
        // A path starts at an identifier that follows neither `::` nor another identifier.
        let starts_path =
            ident(bytes[i]) && (i == 0 || !(ident(bytes[i - 1]) || bytes[i - 1] == b':'));
        if !starts_path {
            i += 1;
            continue;
        }
        let start = i;
        while i < bytes.len() && ident(bytes[i]) {
            i += 1;
        }
        if !text[i..].starts_with("::") {
            continue;
        }
        let mut base: ModPath = match &text[start..i] {
            "crate" | "serpens" => Vec::new(),
            "super" => here[..here.len().saturating_sub(1)].to_vec(),
            "self" => here.clone(),
            w if kids.contains(w) => {
                let mut b = here.clone();
                b.push(w.to_string());
                b
            }
            _ => continue,
        };
        let mut rest = &text[i + 2..];
        while let Some(r) = rest.strip_prefix("super::") {
            base.pop();
            rest = r;
        }
        // The path runs to the end of its group, or to the first character that ends a path.
        let end = if rest.starts_with('{') {
            matching_brace(rest)
        } else {
            let mut depth = 0;
            let mut end = rest.len();
            for (k, c) in rest.char_indices() {
                match c {
                    '{' => depth += 1,
                    '}' if depth > 0 => depth -= 1,
                    c if depth == 0 && !(c.is_ascii_alphanumeric() || c == '_' || c == ':') => {
                        end = k;
                        break;
                    }
                    _ => {}
                }
            }
            end
        };
        expand(&base, &rest[..end], &mut out);
        i = text.len() - rest.len() + end;
    }
    out
}

/// The rank of a top-level module across the crate; `None` for modules the rules leave free.
fn crate_rank(top: &str) -> Option<u8> {
    Some(match top {
        "number" | "math" | "origin" => 0,
        "kinematics" => 1,
        "robot" => 2,
        "control" => 3,
        "backend" | "telemetry" => 4,
        "mission" => 5,
        _ => return None,
    })
}

/// The layer of a module inside `mission/` (the re-exported public paths count as the layer
/// they come from).
fn mission_layer(p: &[String]) -> Option<&'static str> {
    if !starts(p, &["mission"]) {
        return None;
    }
    Some(match p.get(1).map(String::as_str) {
        Some("spec") => "spec",
        Some(
            "operator" | "OperatorInput" | "OperatorScript" | "OperatorSource" | "SharedOperator",
        ) => "operator",
        Some(
            "script" | "state" | "StateView" | "ScriptError" | "ScriptHost" | "ScriptLimits"
            | "Slot",
        ) => "script",
        Some(
            "compile" | "check" | "raw" | "yaml" | "rhai_front" | "check_mission" | "Diagnostic"
            | "Severity" | "MissionError",
        ) => "compile",
        Some(
            "run" | "runtime" | "launch" | "testing" | "trajectory" | "blend" | "EntryState"
            | "TargetError" | "TargetSample" | "TargetSampler",
        ) => "run",
        _ => "facade",
    })
}

/// Is `p` an entry point of the run layer others may call (`launch`, `suite`)?
fn run_entry_point(p: &[String]) -> bool {
    [
        &["mission", "launch"][..],
        &["mission", "run", "launch"],
        &["mission", "testing"],
        &["mission", "run", "suite"],
    ]
    .iter()
    .any(|e| starts(p, e))
}

/// The layer modules of `mission/`.
const LAYERS: [&str; 5] = ["spec", "operator", "script", "compile", "run"];

/// The backends: the folders of `src/backend/` (`sim`, `dynamixel`, …).
fn backends() -> Vec<String> {
    let dir = Path::new(env!("CARGO_MANIFEST_DIR")).join("src/backend");
    let mut out: Vec<String> = std::fs::read_dir(dir)
        .expect("read src/backend")
        .filter_map(Result::ok)
        .filter(|e| e.path().is_dir())
        .map(|e| e.file_name().to_string_lossy().into_owned())
        .collect();
    out.sort();
    out
}

/// The violations of one file.
fn check(src: &Source) -> Vec<Violation> {
    let m = &src.module;
    let top = m.first().map(String::as_str).unwrap_or("");
    // main.rs, lib.rs and the re-exports of mission/mod.rs may name anything.
    if top == "main" || m.is_empty() || m == &seg(&["mission"]) {
        return Vec::new();
    }
    let backend_own_file = top == "backend" && !src.file["backend/".len()..].contains('/');
    let backends = backends();
    let from_layer = mission_layer(m);
    let mut out = Vec::new();
    for p in named_paths(src) {
        let mut bad = |rule: &'static str| {
            out.push(Violation {
                file: src.file.clone(),
                names: p.join("::"),
                rule,
            })
        };
        let to_top = p.first().map(String::as_str).unwrap_or("");
        if let (Some(from), Some(to)) = (crate_rank(top), crate_rank(to_top)) {
            if to > from && !run_entry_point(&p) {
                bad("a lower module imports a higher one");
            }
        }
        if top == "kinematics" && to_top == "robot" {
            bad("the kinematics does not depend on the robot file");
        }
        if backend_own_file && to_top == "backend" && p.get(1).is_some_and(|b| backends.contains(b))
        {
            bad("backend/'s own files name no backend");
        }
        let to_layer = mission_layer(&p);
        if to_layer == Some("run") && from_layer != Some("run") && !run_entry_point(&p) {
            bad("nothing imports the run layer but its entry points");
        }
        let (Some(from), Some(to)) = (from_layer, to_layer) else {
            continue;
        };
        if p.len() > 1 && !LAYERS.contains(&p[1].as_str()) {
            bad("inside mission/, import through the layer's own path");
            continue;
        }
        let allowed: &[&str] = match from {
            "spec" => &["spec"],
            "operator" => &["operator"],
            "script" => &["script", "spec", "operator"],
            "compile" => &["compile", "script", "spec", "operator"],
            _ => &LAYERS,
        };
        if !allowed.contains(&to) {
            bad("a mission layer imports one above it");
        }
    }
    out
}

fn sources(root: &Path) -> Vec<Source> {
    let mut files = Vec::new();
    let mut stack = vec![root.to_path_buf()];
    while let Some(dir) = stack.pop() {
        for entry in std::fs::read_dir(&dir).expect("read src/") {
            let path: PathBuf = entry.expect("dir entry").path();
            if path.is_dir() {
                stack.push(path);
            } else if path.extension().is_some_and(|e| e == "rs") {
                files.push(path);
            }
        }
    }
    files.sort();
    files
        .into_iter()
        .filter(|p| {
            let name = p.file_name().unwrap_or_default().to_string_lossy();
            name != "tests.rs" && !name.ends_with("_tests.rs")
        })
        .map(|p| {
            let rel = p.strip_prefix(root).expect("below src/").to_path_buf();
            let module = module_of(&rel);
            let text = std::fs::read_to_string(&p).expect("read a source file");
            Source {
                file: rel.to_string_lossy().into_owned(),
                module,
                code: code_of(&text),
            }
        })
        .collect()
}

#[test]
fn every_import_of_src_points_down_the_layers() {
    let root = Path::new(env!("CARGO_MANIFEST_DIR")).join("src");
    let srcs = sources(&root);
    assert!(srcs.len() > 50, "src/ read: {} files", srcs.len());
    let v: Vec<Violation> = srcs.iter().flat_map(check).collect();
    assert!(
        v.is_empty(),
        "imports against the layers:\n{}",
        v.iter()
            .map(|v| format!("  {}: names {} ({})", v.file, v.names, v.rule))
            .collect::<Vec<_>>()
            .join("\n")
    );
}

/// A source file given as text, for the checks of the checker itself.
fn fake(file: &str, text: &str) -> Source {
    let module = module_of(Path::new(file));
    Source {
        file: file.into(),
        module,
        code: code_of(text),
    }
}

fn rules(file: &str, text: &str) -> Vec<&'static str> {
    check(&fake(file, text))
        .into_iter()
        .map(|v| v.rule)
        .collect()
}

#[test]
fn each_forbidden_direction_is_found() {
    let cases = [
        (
            "mission/script/state.rs",
            "use crate::mission::compile::raw::MissionFile;",
        ),
        (
            "mission/script/sandbox.rs",
            "use super::super::run::targets::min_jerk;",
        ),
        (
            "mission/compile/validate.rs",
            "use crate::mission::run::RunSetup;",
        ),
        ("mission/spec.rs", "use crate::mission::script::Slot;"),
        ("mission/run/runner.rs", "use crate::mission::StateView;"),
        (
            "backend/mod.rs",
            "pub mod sim;\nfn f(_: sim::PlantEvent) {}",
        ),
        ("backend/mod.rs", "use crate::backend::sim::Obstacle;"),
        ("kinematics/chain.rs", "use crate::robot::Robot;"),
        (
            "control/controller.rs",
            "use crate::mission::{spec::Mission, run::Progress};",
        ),
        ("sweep/mod.rs", "use crate::mission::run::runner::Runner;"),
        (
            "mission/operator/mod.rs",
            "let x = crate::mission::script::API;",
        ),
    ];
    for (file, text) in cases {
        assert!(!rules(file, text).is_empty(), "{file}: `{text}` not found");
    }
}

#[test]
fn allowed_directions_and_test_code_pass() {
    let cases = [
        ("mission/run/runner.rs", "use crate::mission::script::{state::StateView, Slot};"),
        ("mission/run/phase.rs", "use super::targets::TargetSampler;"),
        ("mission/compile/check.rs", "use crate::mission::script::ScriptHost;"),
        ("sweep/mod.rs", "use crate::mission::launch::{run_in_sim, SimRun};"),
        ("main.rs", "use serpens::mission::runtime::Progress;"),
        ("backend/mod.rs", "pub mod truth;\npub use truth::SimTruth;"),
        ("backend/sim/contact.rs", "pub use crate::backend::truth::Obstacle;"),
        ("robot.rs", "use crate::kinematics::Geometry;"),
        (
            "mission/script/mod.rs",
            "use crate::mission::spec::Mission;\n#[cfg(test)]\nmod tests { use crate::mission::compile::yaml; }",
        ),
        ("mission/spec.rs", "// see crate::mission::run for how it runs\nuse crate::robot::Robot;"),
    ];
    for (file, text) in cases {
        assert_eq!(rules(file, text), Vec::<&str>::new(), "{file}: `{text}`");
    }
}
