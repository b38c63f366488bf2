//! `serpens check MISSION` as a library function: every problem a mission has, before it runs.
//!
//! Beyond what loading finds (unknown fields, bad values, unknown controllers or phases,
//! unreachable phases, mode sets the robot lacks, bad `generate` counts, missing targets),
//! the check compiles every script in the sandbox (syntax errors with file:line:col), scans
//! the scripts' tokens for reads of `state` fields that do not exist, for calls of our API
//! with the wrong number of arguments, for imports
//! the sandbox would refuse, and — in missions marked `hardware: true` — for any use of
//! `sim_truth`, which exists only in simulation.

use std::path::{Path, PathBuf};

use super::diagnostic::Diagnostic;
use crate::mission::script::state::StateView;
use crate::mission::script::{
    mission_scripts, stdlib_module, SandboxResolver, ScriptHost, ScriptLimits, API,
};
use crate::mission::spec::{Mission, Origin, Script};
use rhai::Map;

/// Every diagnostic of the mission at `path`, sorted by file and position. `serpens check`
/// prints them one a line and exits with 2 if any is an error.
pub fn check_mission(path: &Path) -> Vec<Diagnostic> {
    let (mission, mut diags) = match super::compile_partial(path) {
        Ok(r) => r,
        Err(e) => return vec![Diagnostic::error(path, 0, 0, e.to_string())],
    };
    if let Some(m) = &mission {
        diags.extend(check_scripts(m));
    }
    diags.sort_by(|a, b| {
        let (a, b) = (&a.origin, &b.origin);
        (&a.file, a.line, a.column).cmp(&(&b.file, b.line, b.column))
    });
    diags.dedup();
    diags
}

/// Does any diagnostic count as an error?
pub fn has_errors(diags: &[Diagnostic]) -> bool {
    diags.iter().any(Diagnostic::is_error)
}

/// The diagnostics as one JSON object for editors and CI annotations (`serpens check --format
/// json`): `{ "mission", "errors", "warnings", "diagnostics": [{ "file", "line", "column", "end",
/// "severity", "message" }] }`. Lines and columns are 1-based (0: unknown); `end` is
/// `{ "line", "column" }` just past the YAML or Rhai token at the position (exclusive), or `null`
/// where no token can be read there (unknown position, unreadable file, end of line).
pub fn diagnostics_json(mission: &Path, diags: &[Diagnostic]) -> serde_json::Value {
    let mut texts: std::collections::BTreeMap<&Path, Option<String>> = Default::default();
    let items: Vec<serde_json::Value> = diags
        .iter()
        .map(|d| {
            let text = texts
                .entry(d.origin.file.as_path())
                .or_insert_with(|| std::fs::read_to_string(&d.origin.file).ok());
            let end = text
                .as_deref()
                .and_then(|t| token_end(t, d.origin.line, d.origin.column))
                .map(|column| serde_json::json!({ "line": d.origin.line, "column": column }));
            serde_json::json!({
                "file": d.origin.file.display().to_string(),
                "line": d.origin.line,
                "column": d.origin.column,
                "end": end,
                "severity": if d.is_error() { "error" } else { "warning" },
                "message": d.message,
            })
        })
        .collect();
    let errors = diags.iter().filter(|d| d.is_error()).count();
    serde_json::json!({
        "mission": mission.display().to_string(),
        "errors": errors,
        "warnings": diags.len() - errors,
        "diagnostics": items,
    })
}

/// The column just past the token that starts at `line:column` of `text` (1-based, in
/// characters): a quoted string to its closing quote, else up to a YAML flow separator (`,`
/// `]` `}`), a `: ` or `#` comment, or the line's end, trailing blanks left out. `None` when the
/// position is unknown or no token starts there.
fn token_end(text: &str, line: usize, column: usize) -> Option<usize> {
    let chars: Vec<char> = text.lines().nth(line.checked_sub(1)?)?.chars().collect();
    let start = column.checked_sub(1)?;
    let rest = chars.get(start..)?;
    let len = match rest.first()? {
        q @ ('"' | '\'') => rest[1..]
            .iter()
            .position(|c| c == q)
            .map_or(rest.len(), |i| i + 2),
        _ => {
            let stop = (0..rest.len())
                .find(|&i| {
                    matches!(rest[i], ',' | ']' | '}' | '#')
                        || (rest[i] == ':' && rest.get(i + 1).is_none_or(|c| c.is_whitespace()))
                })
                .unwrap_or(rest.len());
            rest[..stop]
                .iter()
                .rposition(|c| !c.is_whitespace())
                .map_or(0, |i| i + 1)
        }
    };
    (len > 0).then_some(column + len)
}

/// The script checks of a loaded mission.
pub fn check_scripts(m: &Mission) -> Vec<Diagnostic> {
    let mut out = Vec::new();
    if let Err(errors) = ScriptHost::new(m, ScriptLimits::default()) {
        out.extend(errors.iter().map(Diagnostic::from));
    }
    let mut scripts: Vec<Script> = mission_scripts(m)
        .into_iter()
        .map(|(_, _, s)| s.clone())
        .collect();
    let mut files: Vec<(PathBuf, Option<String>)> = m
        .script_path
        .iter()
        .map(|f| (f.clone(), std::fs::read_to_string(f).ok()))
        .collect();
    for n in &m.stdlib {
        if let Some(module) = stdlib_module(&m.origin.file, n) {
            files.push((module.file, Some(module.text)));
        }
    }
    for (f, text) in files {
        if let Some(text) = text {
            scripts.push(Script {
                source: text,
                origin: Origin {
                    file: f,
                    line: 1,
                    column: 1,
                },
                block_column: None,
            });
        }
    }
    let defined: Vec<String> = scripts
        .iter()
        .flat_map(|s| {
            let t = tokens(&s.source);
            t.windows(2)
                .filter(|w| w[0].text == "fn" && w[1].kind == Kind::Ident)
                .map(|w| w[1].text.clone())
                .collect::<Vec<_>>()
        })
        .collect();
    for s in mission_scripts(m).into_iter().map(|(_, _, s)| s) {
        out.extend(state_field_errors(s));
    }
    let resolver = SandboxResolver::new(&m.origin.file);
    for s in &scripts {
        let at = |t: &Token| {
            let (line, column) = s.file_position(t.line, t.column);
            (s.origin.file.clone(), line, column)
        };
        let toks = tokens(&s.source);
        for (i, t) in toks.iter().enumerate() {
            if t.kind == Kind::Ident && t.text == "sim_truth" && m.hardware {
                let (f, l, c) = at(t);
                out.push(Diagnostic::error(
                    f,
                    l,
                    c,
                    "`sim_truth` exists only in simulation; this mission is marked `hardware: true`".into(),
                ));
            }
            if t.kind == Kind::Ident && t.text == "import" {
                if let Some(p) = toks.get(i + 1).filter(|p| p.kind == Kind::Str) {
                    if let Err(msg) = resolver.file_for(&p.text) {
                        let (f, l, c) = at(p);
                        out.push(Diagnostic::error(f, l, c, msg));
                    }
                }
            }
            if t.kind != Kind::Ident || defined.contains(&t.text) {
                continue;
            }
            let Some(&(name, arity, _)) = API.iter().find(|(n, _, _)| *n == t.text) else {
                continue;
            };
            let prev = i.checked_sub(1).map(|j| toks[j].text.as_str());
            if matches!(prev, Some("." | "fn" | "::")) {
                continue;
            }
            if toks.get(i + 1).map(|n| n.text.as_str()) != Some("(") {
                continue;
            }
            if let Some(got) = count_args(&toks[i + 1..]) {
                if got != arity {
                    let (f, l, c) = at(t);
                    out.push(Diagnostic::error(
                        f,
                        l,
                        c,
                        format!(
                            "`{name}` takes {arity} argument{}, got {got}",
                            if arity == 1 { "" } else { "s" }
                        ),
                    ));
                }
            }
        }
    }
    out
}

/// Reads of `state` fields that do not exist (`state.phase_time` for `state.phase_t`): an
/// error at the misspelled name. The fields are those of [`StateView::to_rhai`]; inside a
/// field that is a map of fixed fields (`state.operator`, `state.params`) those are checked
/// too, while maps keyed by name (`state.frames`, `state.operator.axes`) and `sim_truth` are
/// not. A script that binds its own `state` is skipped.
fn state_field_errors(s: &Script) -> Vec<Diagnostic> {
    let toks = tokens(&s.source);
    let rebinds = toks
        .windows(2)
        .any(|w| matches!(w[0].text.as_str(), "let" | "const" | "fn") && w[1].text == "state");
    if rebinds {
        return Vec::new();
    }
    let shape = StateView::default().to_rhai();
    let mut out = Vec::new();
    for (i, t) in toks.iter().enumerate() {
        let after_dot = i > 0 && toks[i - 1].text == ".";
        if t.kind != Kind::Ident || t.text != "state" || after_dot {
            continue;
        }
        let mut here = shape.clone();
        let mut path = String::from("state");
        let mut j = i + 1;
        while let (Some(dot), Some(name)) = (toks.get(j), toks.get(j + 1)) {
            if dot.text != "." || name.kind != Kind::Ident {
                break;
            }
            if toks.get(j + 2).is_some_and(|n| n.text == "(") {
                break; // a method call
            }
            let Some(fields) = here.read_lock::<Map>().map(|m| m.clone()) else {
                break;
            };
            if fields.is_empty() {
                break; // keyed by name
            }
            let Some(next) = fields.get(name.text.as_str()) else {
                let (line, column) = s.file_position(name.line, name.column);
                let known: Vec<&str> = fields.keys().map(|k| k.as_str()).collect();
                out.push(Diagnostic::error(
                    s.origin.file.clone(),
                    line,
                    column,
                    format!(
                        "`{path}` has no field `{}` (it has: {})",
                        name.text,
                        known.join(", ")
                    ),
                ));
                break;
            };
            here = next.clone();
            path = format!("{path}.{}", name.text);
            j += 2;
        }
    }
    out
}

#[derive(Debug, Clone, Copy, PartialEq, Eq)]
enum Kind {
    Ident,
    Str,
    Punct,
    Other,
}

#[derive(Debug, Clone)]
struct Token {
    kind: Kind,
    text: String,
    line: usize,
    column: usize,
}

/// A rough Rhai tokenizer: identifiers, string literals (content only), punctuation; comments
/// and numbers skipped. Lines and columns are 1-based.
fn tokens(src: &str) -> Vec<Token> {
    let chars: Vec<char> = src.chars().collect();
    let mut out = Vec::new();
    let (mut i, mut line, mut col) = (0usize, 1usize, 1usize);
    let advance = |i: &mut usize, line: &mut usize, col: &mut usize, chars: &[char]| {
        if chars[*i] == '\n' {
            *line += 1;
            *col = 1;
        } else {
            *col += 1;
        }
        *i += 1;
    };
    while i < chars.len() {
        let c = chars[i];
        let (l0, c0) = (line, col);
        if c == '/' && chars.get(i + 1) == Some(&'/') {
            while i < chars.len() && chars[i] != '\n' {
                advance(&mut i, &mut line, &mut col, &chars);
            }
        } else if c == '/' && chars.get(i + 1) == Some(&'*') {
            while i < chars.len() && !(chars[i] == '*' && chars.get(i + 1) == Some(&'/')) {
                advance(&mut i, &mut line, &mut col, &chars);
            }
            for _ in 0..2 {
                if i < chars.len() {
                    advance(&mut i, &mut line, &mut col, &chars);
                }
            }
        } else if c == '"' || c == '`' || c == '\'' {
            advance(&mut i, &mut line, &mut col, &chars);
            let mut text = String::new();
            while i < chars.len() && chars[i] != c {
                if chars[i] == '\\' && i + 1 < chars.len() {
                    advance(&mut i, &mut line, &mut col, &chars);
                }
                text.push(chars[i]);
                advance(&mut i, &mut line, &mut col, &chars);
            }
            if i < chars.len() {
                advance(&mut i, &mut line, &mut col, &chars);
            }
            out.push(Token {
                kind: Kind::Str,
                text,
                line: l0,
                column: c0,
            });
        } else if c.is_alphabetic() || c == '_' {
            let mut text = String::new();
            while i < chars.len() && (chars[i].is_alphanumeric() || chars[i] == '_') {
                text.push(chars[i]);
                advance(&mut i, &mut line, &mut col, &chars);
            }
            out.push(Token {
                kind: Kind::Ident,
                text,
                line: l0,
                column: c0,
            });
        } else if c.is_ascii_digit() {
            while i < chars.len()
                && (chars[i].is_alphanumeric() || chars[i] == '_' || chars[i] == '.')
            {
                if chars[i] == '.' && !chars.get(i + 1).is_some_and(|d| d.is_ascii_digit()) {
                    break;
                }
                advance(&mut i, &mut line, &mut col, &chars);
            }
            out.push(Token {
                kind: Kind::Other,
                text: "0".into(),
                line: l0,
                column: c0,
            });
        } else if c.is_whitespace() {
            advance(&mut i, &mut line, &mut col, &chars);
        } else {
            let text = if c == ':' && chars.get(i + 1) == Some(&':') {
                advance(&mut i, &mut line, &mut col, &chars);
                "::".to_string()
            } else {
                c.to_string()
            };
            advance(&mut i, &mut line, &mut col, &chars);
            out.push(Token {
                kind: Kind::Punct,
                text,
                line: l0,
                column: c0,
            });
        }
    }
    out
}

/// Number of arguments of a call whose `(` is `toks[0]`; `None` if unbalanced.
fn count_args(toks: &[Token]) -> Option<usize> {
    let mut depth = 0usize;
    let mut args = 0usize;
    let mut any = false;
    for t in toks {
        if t.kind == Kind::Punct {
            match t.text.as_str() {
                "(" | "[" | "{" => {
                    depth += 1;
                    if depth == 1 {
                        continue;
                    }
                }
                ")" | "]" | "}" => {
                    depth = depth.checked_sub(1)?;
                    if depth == 0 {
                        return Some(if any { args + 1 } else { 0 });
                    }
                }
                "," if depth == 1 => {
                    args += 1;
                    continue;
                }
                _ => {}
            }
        }
        if depth >= 1 {
            any = true;
        }
    }
    None
}

#[cfg(test)]
mod tests {
    #[test]
    fn a_token_ends_at_a_flow_separator_a_key_colon_a_quote_or_the_line() {
        let t = "a:\n  - { name: a, controler: hold }\n  x: \"s p\" # c\n  y: 12  \n";
        assert_eq!(super::token_end(t, 2, 16), Some(25), "the key `controler`");
        assert_eq!(super::token_end(t, 2, 27), Some(31), "`hold` before ` }}`");
        assert_eq!(super::token_end(t, 3, 6), Some(11), "a quoted string");
        assert_eq!(
            super::token_end(t, 4, 6),
            Some(8),
            "trailing blanks left out"
        );
        assert_eq!(super::token_end(t, 4, 9), None, "only blanks");
        assert_eq!(super::token_end(t, 0, 0), None, "unknown position");
        assert_eq!(super::token_end(t, 9, 1), None, "past the end");
    }

    use super::*;

    fn script(source: &str) -> Script {
        Script {
            source: source.into(),
            origin: Origin {
                file: "m.yaml".into(),
                line: 7,
                column: 14,
            },
            block_column: None,
        }
    }

    #[test]
    fn unknown_state_fields_are_errors_at_their_name() {
        let d = state_field_errors(&script("state.t > 1.0 && state.phase_time >= 1.0"));
        assert_eq!(d.len(), 1, "{d:?}");
        assert_eq!(
            (d[0].origin.line, d[0].origin.column),
            (7, 14 + 23),
            "{}",
            d[0]
        );
        assert!(d[0].message.contains("`phase_time`"), "{}", d[0]);
        assert!(d[0].message.contains("phase_t"), "{}", d[0]);
        let d = state_field_errors(&script("state.params.kv > 0.0 || state.operator.button"));
        let names: Vec<&str> = d.iter().map(|x| x.message.as_str()).collect();
        assert_eq!(d.len(), 2, "{names:?}");
        assert!(
            names[0].starts_with("`state.params` has no field `kv`"),
            "{names:?}"
        );
        assert!(
            names[1].starts_with("`state.operator` has no field `button`"),
            "{names:?}"
        );
    }

    #[test]
    fn known_state_fields_and_named_maps_pass() {
        let ok = [
            "state.phase_t >= 1.0 && state.limited",
            "state.params.k_v > 0.0 && state.operator.buttons.len() > 0",
            "state.frames.door[0] > 0.0 || state.operator.axes.left_y > 0.5",
            "state.sim_truth.passed",
            "state.head[2] > mem.state.height",
            "let state = #{ a: 1 }; state.a",
        ];
        for src in ok {
            let d = state_field_errors(&script(src));
            assert!(d.is_empty(), "{src}: {d:?}");
        }
    }

    #[test]
    fn arguments_are_counted() {
        let t = tokens("deg(a, f(b, c), [1, 2])");
        assert_eq!(count_args(&t[1..]), Some(3));
        let t = tokens("log()");
        assert_eq!(count_args(&t[1..]), Some(0));
        let t = tokens("x // deg(1, 2)\n \"deg(3)\" deg(1.5)");
        assert_eq!(t.iter().filter(|t| t.text == "deg").count(), 1);
    }
}
