//! The JSON Schemas of the file formats (`schemas/`, `serpens schema`, `docs/schemas.md`): the
//! committed files are the generated ones, every shipped YAML file names its schema in its first
//! line and validates against it with a separate validator (Python `jsonschema`, Draft 2020-12,
//! through `scripts/validate-schemas.py`), and the malformed files of `tests/schema_invalid/`,
//! which our own loaders reject for a structural reason, are rejected by the schemas too.
//!
//! The Python checks skip with a message when `python3 -c "import jsonschema, yaml"` fails,
//! unless `SERPENS_REQUIRE_JSONSCHEMA=1` (set by `.ci/run`, which installs Debian's
//! `python3-jsonschema` and `python3-yaml`).

use std::path::{Path, PathBuf};
use std::process::Command;

use serpens::schema::{schema_text, SchemaKind};

use crate::common;

const HEADER: &str = "# yaml-language-server: $schema=";

/// Every YAML file that ships or is a valid test fixture with a schema line.
fn shipped_yaml() -> Vec<PathBuf> {
    fn walk(dir: &Path, out: &mut Vec<PathBuf>) {
        let mut entries: Vec<_> = std::fs::read_dir(dir).unwrap().flatten().collect();
        entries.sort_by_key(|e| e.path());
        for e in entries {
            let p = e.path();
            if p.is_dir() {
                walk(&p, out);
            } else if p.extension().is_some_and(|x| x == "yaml") {
                out.push(p);
            }
        }
    }
    let root = common::root();
    let mut files = Vec::new();
    walk(&root.join("missions"), &mut files);
    walk(&root.join("tests/sweeps"), &mut files);
    walk(&root.join("tests/missions/fields"), &mut files);
    files
}

fn malformed() -> Vec<PathBuf> {
    let dir = common::root().join("tests/schema_invalid");
    let mut files: Vec<PathBuf> = std::fs::read_dir(dir)
        .unwrap()
        .flatten()
        .map(|e| e.path())
        .collect();
    files.sort();
    files
}

/// The schema a file's first line names, as a path.
fn named_schema(file: &Path) -> PathBuf {
    let text = std::fs::read_to_string(file).unwrap();
    let first = text.lines().next().unwrap_or("");
    let rel = first.strip_prefix(HEADER).unwrap_or_else(|| {
        panic!(
            "{}: first line `{first}` is not the schema line",
            file.display()
        )
    });
    file.parent().unwrap().join(rel)
}

/// `None` when the validator is missing and not required (the test then skips).
fn validator(args: &[&Path], expect_invalid: bool) -> Option<(bool, String)> {
    let probe = Command::new("python3")
        .args(["-c", "import jsonschema, yaml"])
        .output();
    if !probe.is_ok_and(|o| o.status.success()) {
        assert!(
            std::env::var("SERPENS_REQUIRE_JSONSCHEMA").is_err(),
            "SERPENS_REQUIRE_JSONSCHEMA is set but python3 jsonschema/yaml are missing"
        );
        eprintln!("skipped: python3 jsonschema and yaml are not installed");
        return None;
    }
    let mut cmd = Command::new("python3");
    cmd.arg(common::root().join("scripts/validate-schemas.py"));
    if expect_invalid {
        cmd.arg("--expect-invalid");
    }
    let o = cmd.args(args).output().unwrap();
    Some((o.status.success(), common::text(&o)))
}

#[test]
fn committed_schemas_are_the_generated_ones() {
    for kind in SchemaKind::ALL {
        let path = common::root().join("schemas").join(kind.file_name());
        let committed = std::fs::read_to_string(&path).unwrap_or_default();
        assert!(
            committed == schema_text(kind),
            "{} differs from `serpens schema {kind}`: regenerate it with\n  \
             for k in mission robot world operator sweep; do cargo run -q -- schema $k > schemas/$k.schema.json; done",
            path.display()
        );
    }
    let o = Command::new(env!("CARGO_BIN_EXE_serpens"))
        .args(["schema", "robot"])
        .output()
        .unwrap();
    assert!(o.status.success(), "{}", common::text(&o));
    assert_eq!(
        String::from_utf8_lossy(&o.stdout),
        schema_text(SchemaKind::Robot)
    );
}

#[test]
fn every_shipped_file_names_the_schema_of_its_kind() {
    let files = shipped_yaml();
    assert!(files.len() > 15, "{files:?}");
    for f in &files {
        let schema = named_schema(f);
        let dir = f.parent().unwrap().file_name().unwrap().to_string_lossy();
        let kind = match dir.as_ref() {
            "robots" => "robot",
            "worlds" => "world",
            "operator" => "operator",
            "sweeps" => "sweep",
            _ => "mission",
        };
        assert!(
            schema.ends_with(format!("schemas/{kind}.schema.json")) && schema.is_file(),
            "{}: names {}",
            f.display(),
            schema.display()
        );
    }
}

#[test]
fn every_shipped_file_validates_against_its_schema() {
    let files = shipped_yaml();
    let args: Vec<&Path> = files.iter().map(PathBuf::as_path).collect();
    let Some((ok, out)) = validator(&args, false) else {
        return;
    };
    assert!(ok, "{out}");
    assert_eq!(
        out.lines().filter(|l| l.starts_with("valid ")).count(),
        files.len(),
        "{out}"
    );
}

/// Our own loader of the file's kind (by its name's prefix) rejects it.
fn our_loader_rejects(file: &Path) -> bool {
    let name = file.file_name().unwrap().to_string_lossy();
    if name.starts_with("mission_") {
        serpens::mission::check::has_errors(&serpens::mission::check_mission(file))
    } else if name.starts_with("robot_") {
        serpens::robot::Robot::load(file).is_err()
    } else if name.starts_with("world_") {
        serpens::backend::sim::world::World::load(file).is_err()
    } else if name.starts_with("operator_") {
        serpens::mission::operator::OperatorScript::load(file).is_err()
    } else if name.starts_with("sweep_") {
        serpens::sweep::Sweep::load(file).is_err()
    } else {
        panic!("{name}: no kind prefix")
    }
}

#[test]
fn malformed_files_are_rejected_by_our_loaders_and_by_the_schemas() {
    let files = malformed();
    assert!(files.len() >= 12, "{files:?}");
    for f in &files {
        assert!(our_loader_rejects(f), "{} loads", f.display());
    }
    let args: Vec<&Path> = files.iter().map(PathBuf::as_path).collect();
    let Some((ok, out)) = validator(&args, true) else {
        return;
    };
    assert!(ok, "a malformed file passed its schema:\n{out}");
    assert_eq!(
        out.lines().filter(|l| l.starts_with("invalid ")).count(),
        files.len(),
        "{out}"
    );
}
