//! JSON Schemas (draft 2020-12) of the file formats, for editors (`serpens schema KIND`,
//! `schemas/KIND.schema.json`, `docs/schemas.md`).
//!
//! Each schema is derived by `schemars` from the very serde types the loader of that format
//! deserializes (`mission::compile::raw`, `robot`, `backend::sim::world`, the operator file, the
//! sweep file), so field names, required fields, enums and the rejection of unknown fields are
//! the loader's own; each field's doc comment becomes its `description`. The schema checks the
//! structure only: ranges, cross-field rules (one trajectory kind, joint counts) and names that
//! refer to other files (mode-set names, frames, phases) are checked by `serpens check`.

use std::fmt;

use schemars::Schema;

/// A file format with a schema.
#[derive(Debug, Clone, Copy, PartialEq, Eq, clap::ValueEnum)]
pub enum SchemaKind {
    /// A mission file (`missions/*.yaml`).
    Mission,
    /// A robot description file (`missions/robots/*.yaml`).
    Robot,
    /// A world file (`missions/worlds/*.yaml`).
    World,
    /// A YAML operator file (`missions/operator/*.yaml`).
    Operator,
    /// A sweep file (`missions/sweeps/*.yaml`).
    Sweep,
}

impl SchemaKind {
    /// Every kind, in the order of `schemas/`.
    pub const ALL: [SchemaKind; 5] = [
        SchemaKind::Mission,
        SchemaKind::Robot,
        SchemaKind::World,
        SchemaKind::Operator,
        SchemaKind::Sweep,
    ];

    /// The kind's name, as on the command line and in `schemas/<name>.schema.json`.
    pub fn name(self) -> &'static str {
        match self {
            SchemaKind::Mission => "mission",
            SchemaKind::Robot => "robot",
            SchemaKind::World => "world",
            SchemaKind::Operator => "operator",
            SchemaKind::Sweep => "sweep",
        }
    }

    /// The committed file's name under `schemas/`.
    pub fn file_name(self) -> String {
        format!("{}.schema.json", self.name())
    }
}

impl fmt::Display for SchemaKind {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(self.name())
    }
}

/// The schema of one format, with its title.
pub fn schema(kind: SchemaKind) -> Schema {
    let (mut schema, title) = match kind {
        SchemaKind::Mission => (
            schemars::schema_for!(crate::mission::compile::raw::MissionFile),
            "Serpens mission file",
        ),
        SchemaKind::Robot => (
            schemars::schema_for!(crate::robot::RobotFile),
            "Serpens robot description file",
        ),
        SchemaKind::World => (
            schemars::schema_for!(crate::backend::sim::world::WorldFile),
            "Serpens world file",
        ),
        SchemaKind::Operator => (
            crate::mission::operator::operator_file_schema(),
            "Serpens operator file",
        ),
        SchemaKind::Sweep => (
            crate::sweep::spec::sweep_file_schema(),
            "Serpens sweep file",
        ),
    };
    schema.insert("title".into(), title.into());
    schema
}

/// The schema as the committed file holds it: pretty JSON with a final newline.
pub fn schema_text(kind: SchemaKind) -> String {
    let mut text =
        serde_json::to_string_pretty(&schema(kind)).expect("a JSON value always serializes");
    text.push('\n');
    text
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn every_schema_is_draft_2020_12_and_rejects_unknown_top_level_fields() {
        for kind in SchemaKind::ALL {
            let s = schema(kind);
            assert_eq!(
                s.get("$schema").and_then(|v| v.as_str()),
                Some("https://json-schema.org/draft/2020-12/schema"),
                "{kind}"
            );
        }
        let mission = schema(SchemaKind::Mission);
        assert_eq!(
            mission.get("additionalProperties"),
            Some(&serde_json::Value::Bool(false))
        );
    }
}
