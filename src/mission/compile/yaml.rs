//! The YAML front end: `*.yaml` missions (`docs/missions.md`).
//!
//! yaml_serde parses into [`MissionFile`] with unknown fields rejected (its errors carry
//! line and column); [`SourceMap`] places every field for the semantic checks and for inline
//! Rhai, and [`super::validate`] produces the [`Mission`].

use std::path::Path;

use super::diagnostic::Diagnostic;
use super::raw::MissionFile;
use super::source_map::SourceMap;
use super::validate::validate;
use crate::mission::spec::Mission;

/// Parses and validates a YAML mission held in `text`; `path` is the file it came from (paths
/// in the mission are relative to its folder). Returns the mission if there are no errors,
/// and every diagnostic.
pub fn parse_yaml(text: &str, path: &Path) -> (Option<Mission>, Vec<Diagnostic>) {
    let (m, d) = parse_yaml_partial(text, path);
    let ok = !d.iter().any(Diagnostic::is_error);
    (m.filter(|_| ok), d)
}

/// As [`parse_yaml`], but also returns the (partial) mission when validation found errors, so
/// that `serpens check` can still check its scripts. `None` only when the YAML does not parse.
pub(crate) fn parse_yaml_partial(text: &str, path: &Path) -> (Option<Mission>, Vec<Diagnostic>) {
    let file: MissionFile = match serde_yaml::from_str(text) {
        Ok(f) => f,
        Err(e) => {
            let (line, column, message) = crate::robot::yaml_error_parts(&e);
            let message = match indent_hint(text, line, column, &message) {
                Some(hint) => format!("{message} — {hint}"),
                None => message,
            };
            return (None, vec![Diagnostic::error(path, line, column, message)]);
        }
    };
    let map = SourceMap::new(path, text);
    let (m, d) = validate(&file, &map);
    (Some(m), d)
}

/// For a "missing field `X`" error on the map whose first key is at `line:column`: the line
/// below it that writes `X:` at another column (a map split by its indentation), said so.
fn indent_hint(text: &str, line: usize, column: usize, message: &str) -> Option<String> {
    let field = message.split("missing field `").nth(1)?.split('`').next()?;
    let lines: Vec<&str> = text.lines().collect();
    let key = format!("{field}:");
    for (i, l) in lines.iter().enumerate().skip(line) {
        let body = l.trim_start();
        let col = l.len() - body.len() + 1;
        // The next item of the same list or a key left of the map ends the search.
        let ends_map = !body.is_empty()
            && !body.starts_with('#')
            && col < column
            && !body.starts_with(&key)
            && (body.starts_with("- ") || col + 2 < column);
        if ends_map {
            break;
        }
        if body.starts_with(&key) && col != column {
            return Some(format!(
                "line {} writes `{key}` at column {col}, the map's other fields start at column {column}: is this line indented like the others?",
                i + 1
            ));
        }
    }
    None
}

#[cfg(test)]
mod tests {
    use super::*;

    fn robot_line() -> String {
        format!(
            "robot: {}/missions/robots/paper_snake15.yaml\n",
            env!("CARGO_MANIFEST_DIR")
        )
    }

    #[test]
    fn unknown_field_has_its_line() {
        let text = format!(
            "name: m\n{}phases:\n  - name: a\n    controller: hold\n    colour: red\n",
            robot_line()
        );
        let (m, d) = parse_yaml(&text, Path::new("m.yaml"));
        assert!(m.is_none());
        assert_eq!(d.len(), 1);
        assert_eq!((d[0].origin.line, d[0].origin.column), (6, 5), "{}", d[0]);
        assert!(d[0].message.contains("colour"), "{}", d[0]);
    }

    /// A phase written `-  name:` (three columns to `name`) whose `controller:` line is indented
    /// like the other phases loses its controller: the error says which line is out of step.
    #[test]
    fn a_field_indented_unlike_its_map_is_named() {
        let text = format!(
            "name: m\n{}phases:\n  - name: a\n    controller: hold\n  -  name: b\n    controller: hold\n",
            robot_line()
        );
        let (m, d) = parse_yaml(&text, Path::new("m.yaml"));
        assert!(m.is_none());
        assert_eq!(d.len(), 1, "{d:?}");
        assert!(
            d[0].message.contains("missing field `controller`"),
            "{}",
            d[0]
        );
        assert!(
            d[0].message.contains(
                "line 7 writes `controller:` at column 5, the map's other fields start at column 6"
            ) && d[0].message.contains("indented like the others"),
            "{}",
            d[0]
        );
        // Indented like its map, the same text has no hint (and no error).
        let (m, d) = parse_yaml(
            &text.replace("  -  name: b\n", "  - name: b\n"),
            Path::new("m.yaml"),
        );
        assert!(m.is_some(), "{d:?}");
    }

    #[test]
    fn unknown_controller_is_rejected() {
        let text = format!(
            "name: m\n{}phases:\n  - name: a\n    controller: hed_pose\n",
            robot_line()
        );
        let (_, d) = parse_yaml(&text, Path::new("m.yaml"));
        assert_eq!((d[0].origin.line, d[0].origin.column), (5, 17), "{}", d[0]);
        assert!(d[0].message.contains("hed_pose"), "{}", d[0]);
    }

    #[test]
    fn two_point_needs_head_and_tail() {
        let text = format!(
            "name: m\n{}phases:\n  - name: a\n    controller: two_point\n    modes: s2\n    targets:\n      head: {{ hold: true }}\n",
            robot_line()
        );
        let (m, d) = parse_yaml(&text, Path::new("m.yaml"));
        assert!(m.is_none());
        assert!(
            d.iter()
                .any(|x| x.message.contains("`tail`") && x.origin.line == 7),
            "{d:?}"
        );
    }

    #[test]
    fn bad_mode_choice_says_what_is_expected() {
        let text = format!(
            "name: m\n{}phases:\n  - name: a\n    controller: head_pose\n    modes: 3\n",
            robot_line()
        );
        let (_, d) = parse_yaml(&text, Path::new("m.yaml"));
        assert_eq!(d[0].origin.line, 6, "{}", d[0]);
        assert!(d[0].message.contains("generate: k"), "{}", d[0]);
        let text = text.replace("modes: 3", "modes: { generate: 2, extra: 1 }");
        let (_, d) = parse_yaml(&text, Path::new("m.yaml"));
        assert!(d[0].message.contains("extra"), "{}", d[0]);
    }
}
