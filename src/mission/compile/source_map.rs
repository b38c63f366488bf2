//! Where each field of a YAML mission sits: a small pre-pass over the text.
//!
//! yaml_serde reports locations for parse errors only, so for semantic diagnostics and for
//! inline Rhai (conditions, hooks, target functions) we index the text ourselves. The pre-pass
//! understands the block style missions are written in — `key: value` lines, `- ` sequence items
//! (also at the indentation of their key), `|`/`>` block scalars, and one level of `{ k: v }`
//! flow maps on a line — and records, for every field path such as
//! `phases[1].transitions[0].when`, the line and column of the key and of the value. It never
//! decides what the YAML means (yaml_serde does); a path it cannot place falls back to its
//! nearest placed ancestor, and an inline script it cannot place is searched for by text.
//!
//! Script origins: a plain scalar starts at its value column, a quoted one a column later, a
//! block scalar (`|`) at the first content line, with every continuation line starting at the
//! block's content indentation. Escape sequences inside double-quoted scripts shift columns on
//! their line; write scripts as plain or block scalars for exact columns.

use std::collections::HashMap;
use std::path::{Path, PathBuf};

use super::context::Locator;
use crate::mission::spec::{Origin, Script};

#[derive(Debug, Clone, Default)]
struct Entry {
    line: usize,
    column: usize,
    value: Option<(usize, usize, String)>,
    block: Option<(usize, usize)>,
}

/// Field path → position index of one YAML file.
#[derive(Debug, Clone)]
pub struct SourceMap {
    file: PathBuf,
    lines: Vec<String>,
    entries: HashMap<String, Entry>,
}

#[derive(Debug, Clone, Copy, PartialEq, Eq)]
enum Kind {
    Key,
    Item,
}

fn key_of(content: &str) -> Option<(&str, &str)> {
    let first = content.chars().next()?;
    if matches!(first, '{' | '[' | '"' | '\'' | '#' | '|' | '>') {
        return None;
    }
    let colon = content.find(':')?;
    let key = &content[..colon];
    let rest = &content[colon + 1..];
    if key.is_empty()
        || !key
            .chars()
            .all(|c| c.is_alphanumeric() || c == '_' || c == '-')
    {
        return None;
    }
    if !(rest.is_empty() || rest.starts_with(' ')) {
        return None;
    }
    Some((key, rest))
}

impl SourceMap {
    /// Indexes `text`, the contents of `file`.
    pub fn new(file: &Path, text: &str) -> SourceMap {
        let lines: Vec<String> = text.lines().map(str::to_string).collect();
        let mut entries: HashMap<String, Entry> = HashMap::new();
        let mut stack: Vec<(usize, Kind, String)> = Vec::new();
        let mut counters: HashMap<String, usize> = HashMap::new();
        let mut block: Option<(usize, String)> = None;
        for (i, raw) in lines.iter().enumerate() {
            let ln = i + 1;
            let indent = raw.len() - raw.trim_start_matches(' ').len();
            let trimmed = raw.trim();
            if let Some((parent_indent, path)) = &block {
                if trimmed.is_empty() || indent > *parent_indent {
                    if !trimmed.is_empty() {
                        if let Some(e) = entries.get_mut(path) {
                            if e.block.is_none() {
                                e.block = Some((ln, indent + 1));
                            }
                        }
                    }
                    continue;
                }
                block = None;
            }
            if trimmed.is_empty() || trimmed.starts_with('#') || trimmed == "---" {
                continue;
            }
            let mut indent = indent;
            let mut content = &raw[indent..];
            while content == "-" || content.starts_with("- ") {
                while let Some(top) = stack.last() {
                    if top.0 > indent || (top.0 == indent && top.1 == Kind::Item) {
                        stack.pop();
                    } else {
                        break;
                    }
                }
                let parent = stack.last().map(|t| t.2.clone()).unwrap_or_default();
                let counter = counters.entry(parent.clone()).or_insert(0);
                let path = format!("{parent}[{counter}]");
                *counter += 1;
                entries.insert(
                    path.clone(),
                    Entry {
                        line: ln,
                        column: indent + 1,
                        ..Entry::default()
                    },
                );
                stack.push((indent, Kind::Item, path));
                let after = content.get(1..).unwrap_or("");
                let skip = after.len() - after.trim_start_matches(' ').len();
                indent += 1 + skip;
                content = &after[skip..];
            }
            let Some((key, rest)) = key_of(content) else {
                if content.starts_with('{') {
                    let parent = stack.last().map(|t| t.2.clone()).unwrap_or_default();
                    Self::flow(&mut entries, &parent, ln, indent, content);
                }
                continue;
            };
            while let Some(top) = stack.last() {
                if top.0 >= indent {
                    stack.pop();
                } else {
                    break;
                }
            }
            let parent = stack.last().map(|t| t.2.clone()).unwrap_or_default();
            let path = if parent.is_empty() {
                key.to_string()
            } else {
                format!("{parent}.{key}")
            };
            let value_text = rest.trim_start();
            let value_col = indent + key.len() + 1 + (rest.len() - value_text.len()) + 1;
            let value_text = strip_comment(value_text);
            let mut e = Entry {
                line: ln,
                column: indent + 1,
                ..Entry::default()
            };
            if !value_text.is_empty() {
                e.value = Some((ln, value_col, value_text.to_string()));
            }
            entries.insert(path.clone(), e);
            if value_text.starts_with('|') || value_text.starts_with('>') {
                block = Some((indent, path.clone()));
            } else if value_text.starts_with('{') {
                Self::flow(&mut entries, &path, ln, value_col - 1, value_text);
            }
            stack.push((indent, Kind::Key, path));
        }
        SourceMap {
            file: file.to_path_buf(),
            lines,
            entries,
        }
    }

    /// Records the keys of a one-line flow map `{ a: 1, b: "x" }` starting at byte `start`.
    fn flow(
        entries: &mut HashMap<String, Entry>,
        parent: &str,
        ln: usize,
        start: usize,
        text: &str,
    ) {
        let bytes = text.as_bytes();
        let mut depth = 0usize;
        let mut quote: Option<u8> = None;
        let mut key_start: Option<usize> = None;
        let mut i = 0;
        while i < bytes.len() {
            let b = bytes[i];
            if let Some(q) = quote {
                if b == q {
                    quote = None;
                } else if b == b'\\' {
                    i += 1;
                }
                i += 1;
                continue;
            }
            match b {
                b'"' | b'\'' => quote = Some(b),
                b'{' | b'[' => {
                    depth += 1;
                    key_start = None;
                }
                b'}' | b']' => depth = depth.saturating_sub(1),
                b',' => key_start = None,
                b':' if depth == 1 => {
                    if let Some(ks) = key_start {
                        let key = text[ks..i].trim();
                        let rest = &text[i + 1..];
                        let v = rest.trim_start();
                        let vcol = start + i + 1 + (rest.len() - v.len()) + 1;
                        let end = flow_value_end(v);
                        let path = if parent.is_empty() {
                            key.to_string()
                        } else {
                            format!("{parent}.{key}")
                        };
                        entries.insert(
                            path,
                            Entry {
                                line: ln,
                                column: start + ks + 1,
                                value: Some((ln, vcol, v[..end].trim_end().to_string())),
                                block: None,
                            },
                        );
                        key_start = None;
                    }
                }
                b' ' => {}
                _ if depth == 1 && key_start.is_none() => key_start = Some(i),
                _ => {}
            }
            i += 1;
        }
    }

    /// Line and column (1-based) of a field path, or of its nearest placed ancestor.
    pub fn position(&self, path: &str) -> (usize, usize) {
        let mut p = path.to_string();
        loop {
            if let Some(e) = self.entries.get(&p) {
                return (e.line, e.column);
            }
            match p.rfind(['.', '[']) {
                Some(i) => p.truncate(i),
                None => return (0, 0),
            }
        }
    }

    /// Finds the first line of `text` in the file at or after line `from` (1-based).
    fn search(&self, from: usize, text: &str) -> Option<(usize, usize)> {
        let first = text.lines().next().unwrap_or("").trim();
        if first.is_empty() {
            return None;
        }
        for (i, l) in self.lines.iter().enumerate().skip(from.saturating_sub(1)) {
            if let Some(c) = l.find(first) {
                return Some((i + 1, l[..c].chars().count() + 1));
            }
        }
        None
    }
}

/// Removes a trailing ` # comment` from a plain scalar (not inside quotes).
fn strip_comment(v: &str) -> &str {
    if v.starts_with('"') || v.starts_with('\'') {
        return v;
    }
    match v.find(" #") {
        Some(i) => v[..i].trim_end(),
        None => v,
    }
}

/// Where a flow-map value ends (at the next top-level `,` or `}`).
fn flow_value_end(v: &str) -> usize {
    let bytes = v.as_bytes();
    let mut depth = 0i32;
    let mut quote: Option<u8> = None;
    let mut i = 0;
    while i < bytes.len() {
        let b = bytes[i];
        if let Some(q) = quote {
            if b == b'\\' {
                i += 1;
            } else if b == q {
                quote = None;
            }
        } else {
            match b {
                b'"' | b'\'' => quote = Some(b),
                b'{' | b'[' => depth += 1,
                b'}' | b']' if depth == 0 => return i,
                b'}' | b']' => depth -= 1,
                b',' if depth == 0 => return i,
                _ => {}
            }
        }
        i += 1;
    }
    v.len()
}

impl Locator for SourceMap {
    fn file(&self) -> &Path {
        &self.file
    }

    fn locate(&self, path: &str) -> (usize, usize) {
        self.position(path)
    }

    fn script(&self, path: &str, text: &str) -> Script {
        let origin = |line, column| Origin {
            file: self.file.clone(),
            line,
            column,
        };
        if let Some(e) = self.entries.get(path) {
            if let Some((line, column)) = e.block {
                return Script {
                    source: text.to_string(),
                    origin: origin(line, column),
                    block_column: Some(column),
                };
            }
            if let Some((line, column, v)) = &e.value {
                let quoted = v.starts_with('"') || v.starts_with('\'');
                return Script {
                    source: text.to_string(),
                    origin: origin(*line, column + usize::from(quoted)),
                    block_column: None,
                };
            }
        }
        let (from, _) = self.position(path);
        let (line, column) = self.search(from, text).unwrap_or((from, 0));
        Script {
            source: text.to_string(),
            origin: origin(line, column),
            block_column: None,
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    const TEXT: &str = "name: m
phases:
- name: a
  controller: hold
  on_tick: |
    let x = 1;
    x + 2
  transitions:
    - when: \"state.t > 1\"
      next: b
    - { timeout_s: 3, next: done }
- name: b
  controller: hold
";

    #[test]
    fn paths_are_placed() {
        let m = SourceMap::new(Path::new("m.yaml"), TEXT);
        assert_eq!(m.position("name"), (1, 1));
        assert_eq!(m.position("phases[0]"), (3, 1));
        assert_eq!(m.position("phases[0].controller"), (4, 3));
        assert_eq!(m.position("phases[0].transitions[0].next"), (10, 7));
        assert_eq!(m.position("phases[0].transitions[1].next"), (11, 23));
        assert_eq!(m.position("phases[1].name"), (12, 3));
        assert_eq!(m.position("phases[1].targets.head"), (12, 1));
    }

    #[test]
    fn scripts_are_placed() {
        let m = SourceMap::new(Path::new("m.yaml"), TEXT);
        let s = m.script("phases[0].on_tick", "let x = 1;\nx + 2\n");
        assert_eq!((s.origin.line, s.origin.column), (6, 5));
        assert_eq!(s.file_position(2, 3), (7, 7));
        let w = m.script("phases[0].transitions[0].when", "state.t > 1");
        assert_eq!((w.origin.line, w.origin.column), (9, 14));
        assert_eq!(w.file_position(1, 7), (9, 20));
    }
}
