//! `serpens new door|head|transport|blank NAME`: a commented mission to start from, that passes
//! `serpens check` and runs.
//!
//! The templates are built into the binary (`templates/*.yaml`; the door template is
//! `missions/door_pass.yaml` itself). The robot and world files they name are the shipped ones
//! (found from the new file's folder upwards, else in the source tree the binary was built
//! from), written as paths relative to the new file; where neither is there, copies of them are
//! written next to the new mission (`robots/`, `worlds/`). The first line points editors at
//! the shipped `schemas/mission.schema.json` the same way (a copy, `mission.schema.json`, next
//! to the mission when the tree is not there).

use std::path::{Component, Path, PathBuf};

use thiserror::Error;

/// The templates `serpens new` knows.
pub const TEMPLATES: [&str; 4] = ["door", "head", "transport", "blank"];

const ROBOT: &str = "missions/robots/paper_snake15.yaml";
const OPEN_WORLD: &str = "missions/worlds/open_floor.yaml";
const DOOR_WORLD: &str = "missions/worlds/paper_door.yaml";
const SCHEMA: &str = "schemas/mission.schema.json";

/// Files written when the shipped tree cannot be found, with their text.
const SHIPPED_FILES: &[(&str, &str)] = &[
    (ROBOT, include_str!("../missions/robots/paper_snake15.yaml")),
    (
        OPEN_WORLD,
        include_str!("../missions/worlds/open_floor.yaml"),
    ),
    (
        DOOR_WORLD,
        include_str!("../missions/worlds/paper_door.yaml"),
    ),
    (SCHEMA, include_str!("../schemas/mission.schema.json")),
];

/// Why `serpens new` wrote nothing.
#[derive(Debug, Error)]
pub enum NewError {
    #[error("unknown template `{0}` (templates: door, head, transport, blank)")]
    Template(String),
    #[error("`{0}` is not a mission name: use letters, digits, `_` and `-`")]
    Name(String),
    #[error("{0}: already exists (not overwritten)")]
    Exists(PathBuf),
    #[error("{path}: cannot write: {source}")]
    Write {
        path: PathBuf,
        source: std::io::Error,
    },
}

/// Writes mission `NAME.yaml` from template `template` into `dir`; returns its path. The
/// robot, worlds and schema are the shipped tree's (found from `dir` upwards, else the tree this
/// binary was built from), else copies written next to the mission.
pub fn write_mission(template: &str, name: &str, dir: &Path) -> Result<PathBuf, NewError> {
    write_mission_with(template, name, dir, shipped_tree(dir).as_deref())
}

/// As [`write_mission`], with the shipped tree given: `Some(root)` refers to its files by paths
/// relative to `dir`; `None` writes copies of the robot and world files under `dir` (`robots/`,
/// `worlds/`) and of the mission schema (`mission.schema.json`), as for an installed binary
/// whose tree is gone.
pub fn write_mission_with(
    template: &str,
    name: &str,
    dir: &Path,
    tree: Option<&Path>,
) -> Result<PathBuf, NewError> {
    let text = match template {
        "blank" => include_str!("../templates/blank.yaml").to_string(),
        "head" => include_str!("../templates/head.yaml").to_string(),
        "transport" => include_str!("../templates/transport.yaml").to_string(),
        "door" => door_template(),
        other => return Err(NewError::Template(other.to_string())),
    };
    let stem = name.strip_suffix(".yaml").unwrap_or(name);
    if stem.is_empty()
        || !stem
            .chars()
            .all(|c| c.is_ascii_alphanumeric() || c == '_' || c == '-')
    {
        return Err(NewError::Name(name.to_string()));
    }
    let file = dir.join(format!("{stem}.yaml"));
    if file.exists() {
        return Err(NewError::Exists(file));
    }
    let write = |path: &Path, text: &str| -> Result<(), NewError> {
        if let Some(parent) = path.parent() {
            std::fs::create_dir_all(parent).map_err(|source| NewError::Write {
                path: parent.to_path_buf(),
                source,
            })?;
        }
        std::fs::write(path, text).map_err(|source| NewError::Write {
            path: path.to_path_buf(),
            source,
        })
    };
    let place = |shipped: &str| -> Result<String, NewError> {
        match tree {
            Some(root) => Ok(relative(dir, &root.join(shipped))),
            None => {
                let local = shipped
                    .trim_start_matches("missions/")
                    .trim_start_matches("schemas/");
                let copy = dir.join(local);
                if !copy.exists() {
                    let (_, body) = SHIPPED_FILES
                        .iter()
                        .find(|(p, _)| *p == shipped)
                        .expect("every placed file is shipped");
                    write(&copy, body)?;
                }
                Ok(local.to_string())
            }
        }
    };
    let robot = place(ROBOT)?;
    let open = place(OPEN_WORLD)?;
    let door = place(DOOR_WORLD)?;
    let schema = match tree {
        Some(root) if root.join(SCHEMA).is_file() => relative(dir, &root.join(SCHEMA)),
        Some(_) => "mission.schema.json".to_string(),
        None => place(SCHEMA)?,
    };
    let text = text
        .replace("{{SCHEMA}}", &schema)
        .replace("{{NAME}}", stem)
        .replace("{{FILE}}", &format!("{stem}.yaml"))
        .replace("{{ROBOT}}", &robot)
        .replace("{{WORLD_OPEN}}", &open)
        .replace("{{WORLD_DOOR}}", &door);
    write(&file, &text)?;
    Ok(file)
}

/// The door template: the shipped door mission with its own name and the placeholders.
fn door_template() -> String {
    let body = include_str!("../missions/door_pass.yaml")
        .lines()
        .map(|l| match l {
            l if l.starts_with("name: ") => "name: {{NAME}}".to_string(),
            l if l.starts_with("robot: ") => "robot: {{ROBOT}}".to_string(),
            l if l.starts_with("world: ") => {
                "world: {{WORLD_DOOR}}   # try --world for other doors".to_string()
            }
            l => l.to_string(),
        })
        .collect::<Vec<_>>()
        .join("\n");
    format!(
        "# yaml-language-server: $schema={{{{SCHEMA}}}}\n# {{{{NAME}}}}: from the door template (the shipped missions/door_pass.yaml). Check it with\n# `serpens check {{{{FILE}}}}`, preview it with `serpens preview {{{{FILE}}}}`, run it with\n# `serpens run {{{{FILE}}}}`; docs/door_pass.md says how it works.\n{body}\n"
    )
}

/// The shipped tree: the nearest ancestor of `dir` with the shipped robot file, else the
/// source tree this binary was built from, if it is still there.
fn shipped_tree(dir: &Path) -> Option<PathBuf> {
    let abs = std::path::absolute(dir).ok()?;
    abs.ancestors()
        .find(|a| a.join(ROBOT).is_file())
        .map(Path::to_path_buf)
        .or_else(|| {
            let built = Path::new(env!("CARGO_MANIFEST_DIR"));
            built.join(ROBOT).is_file().then(|| built.to_path_buf())
        })
}

/// `to` relative to the folder `from` (both made absolute), with `/` separators.
fn relative(from: &Path, to: &Path) -> String {
    let norm = |p: &Path| -> Vec<String> {
        let abs = std::path::absolute(p).unwrap_or_else(|_| p.to_path_buf());
        let mut out: Vec<String> = Vec::new();
        for c in abs.components() {
            match c {
                Component::ParentDir => {
                    out.pop();
                }
                Component::Normal(s) => out.push(s.to_string_lossy().into_owned()),
                _ => {}
            }
        }
        out
    };
    let (f, t) = (norm(from), norm(to));
    let common = f.iter().zip(&t).take_while(|(a, b)| a == b).count();
    let mut parts: Vec<String> = vec!["..".to_string(); f.len() - common];
    parts.extend(t[common..].iter().cloned());
    parts.join("/")
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn relative_paths_climb_and_descend() {
        assert_eq!(
            relative(Path::new("/a/b/c"), Path::new("/a/x/y.yaml")),
            "../../x/y.yaml"
        );
        assert_eq!(
            relative(Path::new("/a"), Path::new("/a/m/r.yaml")),
            "m/r.yaml"
        );
    }
}
