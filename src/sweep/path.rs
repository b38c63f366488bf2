//! Field paths into the files a mission is made of, and setting them on the parsed YAML tree.
//!
//! A path is dot-separated keys with optional `[i]` list indices or `[name]` (the list item whose
//! `name:` is that word): `door.knob.height_m`, `walls[wall_latch_side].from_m[1]`,
//! `robot.servos.zero_offsets[3]`, `params.k_p[0]`, `start.base_yaw`. Its first key says which
//! file it is in: `robot.…` the mission's robot file, `params.…` and `start.…` the mission file
//! (`mission.…` any other field of it), `world.…` or any other key the mission's world file.

use std::fmt;

use serde_yaml::Value;

/// Which file a field is in.
#[derive(Debug, Clone, Copy, PartialEq, Eq, PartialOrd, Ord)]
pub enum FileKind {
    Mission,
    Robot,
    World,
}

impl FileKind {
    /// The word used in messages.
    pub fn as_str(self) -> &'static str {
        match self {
            FileKind::Mission => "mission",
            FileKind::Robot => "robot",
            FileKind::World => "world",
        }
    }
}

/// One step of a path.
#[derive(Debug, Clone, PartialEq, Eq)]
enum Step {
    Key(String),
    Index(usize),
    Named(String),
}

/// A parsed field path.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct FieldPath {
    /// As written in the sweep file.
    pub text: String,
    pub file: FileKind,
    steps: Vec<Step>,
}

impl fmt::Display for FieldPath {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(&self.text)
    }
}

fn is_word(s: &str) -> bool {
    !s.is_empty()
        && s.chars()
            .all(|c| c.is_alphanumeric() || c == '_' || c == '-')
}

impl FieldPath {
    /// Parses `text`; the error says what is wrong with it.
    pub fn parse(text: &str) -> Result<FieldPath, String> {
        let mut steps = Vec::new();
        for part in text.split('.') {
            let (key, mut rest) = match part.find('[') {
                Some(i) => (&part[..i], &part[i..]),
                None => (part, ""),
            };
            if !is_word(key) {
                return Err(format!("`{text}`: `{part}` is not a field name"));
            }
            steps.push(Step::Key(key.to_string()));
            while !rest.is_empty() {
                let close = rest
                    .find(']')
                    .filter(|_| rest.starts_with('['))
                    .ok_or_else(|| format!("`{text}`: unbalanced `[` in `{part}`"))?;
                let inner = &rest[1..close];
                steps.push(match inner.parse::<usize>() {
                    Ok(i) => Step::Index(i),
                    Err(_) if is_word(inner) => Step::Named(inner.to_string()),
                    Err(_) => {
                        return Err(format!("`{text}`: `[{inner}]` is not an index or a name"))
                    }
                });
                rest = &rest[close + 1..];
            }
        }
        let first = match steps.first() {
            Some(Step::Key(k)) => k.clone(),
            _ => return Err(format!("`{text}` is not a field path")),
        };
        let (file, skip) = match first.as_str() {
            "robot" => (FileKind::Robot, 1),
            "world" => (FileKind::World, 1),
            "mission" => (FileKind::Mission, 1),
            "params" | "start" => (FileKind::Mission, 0),
            _ => (FileKind::World, 0),
        };
        steps.drain(..skip);
        if steps.is_empty() {
            return Err(format!("`{text}` names a whole file, not a field"));
        }
        Ok(FieldPath {
            text: text.to_string(),
            file,
            steps,
        })
    }

    /// The default variable name: the path with every non-alphanumeric run as `_`
    /// (`door.knob.height_m` → `door_knob_height_m`).
    pub fn default_name(&self) -> String {
        let mut out = String::new();
        for c in self.text.chars() {
            if c.is_ascii_alphanumeric() {
                out.push(c.to_ascii_lowercase());
            } else if !out.ends_with('_') && !out.is_empty() {
                out.push('_');
            }
        }
        out.trim_end_matches('_').to_string()
    }

    /// Is it a field of the mission's controller parameters (`params.…`), where a field the
    /// file does not write takes its default?
    fn in_params(&self) -> bool {
        self.file == FileKind::Mission && self.steps.first() == Some(&Step::Key("params".into()))
    }

    /// The value at this path in `tree`, if there is one.
    pub fn get<'a>(&self, tree: &'a Value) -> Option<&'a Value> {
        let mut v = tree;
        for s in &self.steps {
            v = step(v, s)?;
        }
        Some(v)
    }

    /// Sets the value at this path in `tree`. The field must be in the file, except under
    /// `params`, where a parameter the file does not give is added (the validation of the
    /// mission then rejects a name that is not a parameter).
    pub fn set(&self, tree: &mut Value, value: Value) -> Result<(), String> {
        let params = self.in_params();
        let mut v = tree;
        let last = self.steps.len() - 1;
        for (i, s) in self.steps.iter().enumerate() {
            let create = params && (i == last || i == 0);
            v = match (s, create) {
                (Step::Key(k), true) => {
                    if v.is_null() {
                        *v = Value::Mapping(Default::default());
                    }
                    let map = v.as_mapping_mut().ok_or_else(|| self.missing(i))?;
                    map.entry(Value::String(k.clone())).or_insert(Value::Null)
                }
                _ => step_mut(v, s).ok_or_else(|| self.missing(i))?,
            };
        }
        *v = value;
        Ok(())
    }

    fn missing(&self, depth: usize) -> String {
        let shown: Vec<String> = self.steps[..=depth]
            .iter()
            .map(|s| match s {
                Step::Key(k) => format!(".{k}"),
                Step::Index(i) => format!("[{i}]"),
                Step::Named(n) => format!("[{n}]"),
            })
            .collect();
        format!(
            "the {} file has no field `{}` (a field is swept only where the file writes it)",
            self.file.as_str(),
            shown.concat().trim_start_matches('.')
        )
    }

    /// Checks that the path can be set in `tree` (the file as written).
    pub fn check(&self, tree: &Value) -> Result<(), String> {
        let mut copy = tree.clone();
        self.set(&mut copy, Value::Null)
    }
}

fn step<'a>(v: &'a Value, s: &Step) -> Option<&'a Value> {
    match s {
        Step::Key(k) => v.as_mapping()?.get(k.as_str()),
        Step::Index(i) => v.as_sequence()?.get(*i),
        Step::Named(n) => v
            .as_sequence()?
            .iter()
            .find(|item| item.get("name").and_then(Value::as_str) == Some(n)),
    }
}

fn step_mut<'a>(v: &'a mut Value, s: &Step) -> Option<&'a mut Value> {
    match s {
        Step::Key(k) => v.as_mapping_mut()?.get_mut(k.as_str()),
        Step::Index(i) => v.as_sequence_mut()?.get_mut(*i),
        Step::Named(n) => v
            .as_sequence_mut()?
            .iter_mut()
            .find(|item| item.get("name").and_then(Value::as_str) == Some(n)),
    }
}

/// A YAML value as a number: a number, or an angle written `{ deg: x }` / `{ rad: x }` (in
/// radians).
pub fn as_number(v: &Value) -> Option<f64> {
    if let Some(x) = v.as_f64() {
        return Some(x);
    }
    let m = v.as_mapping()?;
    let deg = m.get("deg").and_then(Value::as_f64);
    let rad = m.get("rad").and_then(Value::as_f64);
    let other = m
        .keys()
        .any(|k| !matches!(k.as_str(), Some("deg") | Some("rad")));
    if other || (deg.is_none() && rad.is_none()) {
        return None;
    }
    Some(deg.unwrap_or(0.0).to_radians() + rad.unwrap_or(0.0))
}

#[cfg(test)]
mod tests {
    use super::*;

    const WORLD: &str = "walls:\n  - { name: a, from_m: [0.0, 1.0] }\n  - { name: b, from_m: [0.5, 2.0] }\ndoor:\n  knob: { height_m: 0.25 }\n  max_opening: { deg: 90 }\n";

    #[test]
    fn paths_name_their_file_and_fields() {
        let p = FieldPath::parse("door.knob.height_m").unwrap();
        assert_eq!(
            (p.file, p.default_name().as_str()),
            (FileKind::World, "door_knob_height_m")
        );
        assert_eq!(
            FieldPath::parse("robot.link_length_m").unwrap().file,
            FileKind::Robot
        );
        assert_eq!(
            FieldPath::parse("params.k_p[0]").unwrap().file,
            FileKind::Mission
        );
        assert_eq!(
            FieldPath::parse("start.base_yaw").unwrap().file,
            FileKind::Mission
        );
        assert!(FieldPath::parse("door..x").is_err());
        assert!(FieldPath::parse("walls[1").is_err());
        assert!(FieldPath::parse("robot").is_err());
    }

    #[test]
    fn set_changes_only_the_field_and_refuses_what_the_file_lacks() {
        let mut tree: Value = serde_yaml::from_str(WORLD).unwrap();
        let p = FieldPath::parse("walls[b].from_m[1]").unwrap();
        p.set(&mut tree, Value::from(2.5)).unwrap();
        assert_eq!(tree["walls"][1]["from_m"][1].as_f64(), Some(2.5));
        assert_eq!(tree["walls"][0]["from_m"][1].as_f64(), Some(1.0));
        assert_eq!(
            as_number(
                FieldPath::parse("door.max_opening")
                    .unwrap()
                    .get(&tree)
                    .unwrap()
            ),
            Some(90f64.to_radians())
        );
        let err = FieldPath::parse("door.knob.heigth_m")
            .unwrap()
            .check(&tree)
            .unwrap_err();
        assert!(err.contains("door.knob.heigth_m"), "{err}");
        assert!(FieldPath::parse("walls[2].from_m")
            .unwrap()
            .check(&tree)
            .is_err());
        // A controller parameter the mission does not give is added.
        let mut m: Value = serde_yaml::from_str("name: m\n").unwrap();
        FieldPath::parse("params.k_v")
            .unwrap()
            .set(&mut m, Value::from(0.5))
            .unwrap();
        assert_eq!(m["params"]["k_v"].as_f64(), Some(0.5));
    }
}
