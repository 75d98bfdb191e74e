//! The JSON Schema (draft 2020-12) of the scene file, generated from the key table.

use serde_json::{Map, Value, json};

use super::fields::{Absent, FieldInfo, Kind};
use super::{SECTIONS, fields};
use crate::model::limits::{MAX_DIRECTION_COMPONENT, MAX_IDS, MAX_KEYFRAMES, MAX_STROKES};

fn property(f: &FieldInfo) -> Value {
    let mut p = match f.kind {
        Kind::Float(r) => {
            let mut m = json!({"type": "number", "maximum": r.max});
            m[if r.min_open { "exclusiveMinimum" } else { "minimum" }] = json!(r.min);
            m
        }
        Kind::Int(r) => json!({"type": "integer", "minimum": r.min, "maximum": r.max}),
        Kind::Vec3 { max_abs } => {
            json!({"type": "array", "minItems": 3, "maxItems": 3, "items": {"type": "number", "minimum": -max_abs, "maximum": max_abs}})
        }
        Kind::Direction => json!({"type": "array", "minItems": 3, "maxItems": 3,
            "items": {"type": "number", "minimum": -MAX_DIRECTION_COMPONENT, "maximum": MAX_DIRECTION_COMPONENT}, "description": "not all zero"}),
        Kind::Choice(c) => json!({"type": "string", "enum": c}),
        Kind::Bool => json!({"type": "boolean"}),
        Kind::Keyframes => json!({"type": "array", "minItems": 1, "maxItems": MAX_KEYFRAMES,
            "items": {"type": "array", "minItems": 4, "maxItems": 4, "items": {"type": "number"}}}),
        Kind::IdList => json!({"type": "array", "maxItems": MAX_IDS, "items": {"type": "integer", "minimum": 0, "maximum": u32::MAX}}),
        Kind::FloatList(r) => {
            let mut item = json!({"type": "number", "maximum": r.max});
            item[if r.min_open { "exclusiveMinimum" } else { "minimum" }] = json!(r.min);
            json!({"type": "array", "maxItems": MAX_IDS, "items": item})
        }
        Kind::Strokes { max_abs } => json!({"type": "array", "minItems": 1, "maxItems": MAX_STROKES,
            "items": {"type": "array", "minItems": 1, "items": {"type": "array", "minItems": 2, "maxItems": 2,
                "items": {"type": "number", "minimum": -max_abs, "maximum": max_abs}}}}),
    };
    let unit = if f.unit.is_empty() { String::new() } else { format!(" [{}]", f.unit) };
    p["description"] = Value::String(format!("{}{unit}. Allowed: {}.", f.doc, f.range_text()));
    if let Absent::Default(d) = &f.absent {
        p["default"] = d.clone();
    }
    p
}

/// `Scene::json_schema`.
pub(super) fn json_schema() -> Value {
    let all = fields();
    let mut sections = Map::new();
    for s in SECTIONS {
        let mut props = Map::new();
        for f in all.iter().filter(|f| f.key.split('.').next() == Some(s)) {
            let name = f.key.split('.').nth(1).expect("section.key");
            props.insert(name.to_string(), property(f));
        }
        sections.insert(s.to_string(), json!({"type": "object", "additionalProperties": false, "properties": props}));
    }
    json!({
        "$schema": "https://json-schema.org/draft/2020-12/schema",
        "title": "chalk scene",
        "description": "A chalk scene file (TOML 1.0, SI units). Every key is optional; see spec/model.md.",
        "type": "object",
        "additionalProperties": false,
        "properties": sections,
    })
}

/// A table cell: `|` escaped, so the text cannot end the cell.
fn cell(s: &str) -> String {
    s.replace('|', "\\|")
}

/// What a key takes when left out, as the keys table says it.
fn absent_text(a: &Absent) -> String {
    match a {
        Absent::Default(v) => format!("`{}`", serde_json::to_string(v).expect("a default is JSON")),
        Absent::Derived => "derived (see meaning)".to_string(),
        Absent::Required => "required".to_string(),
        Absent::Unset => "unset".to_string(),
    }
}

/// `Scene::keys_markdown`: `spec/scene-keys.md`, every key of every section with its type and
/// range, unit, default and meaning, generated from the one table of keys.
pub(super) fn keys_markdown() -> String {
    let all = fields();
    let mut out = String::from(
        "# Scene keys\n\n\
         Generated from the scene's one table of keys (`section!` in `src/model/scene/mod.rs`) by\n\
         `chalk schema --markdown`; `tests/it/scene.rs` fails when this file and the table differ.\n\
         This is the table `[scene.format]` and `[scene.ranges]` refer to: every key, what it\n\
         holds, the range a value must lie in (a value outside is an error naming the key and this\n\
         range), its unit and what it takes when left out. Ranges are written as intervals: `[a, b]`\n\
         includes both ends, `(a, b]` excludes a. Floats are binary64; a TOML integer is accepted\n\
         where a float is expected.\n",
    );
    for s in SECTIONS {
        out += &format!("\n## [{s}]\n\n| key | type and range | unit | when left out | meaning |\n|---|---|---|---|---|\n");
        for f in all.iter().filter(|f| f.key.split('.').next() == Some(s)) {
            let unit = if f.unit.is_empty() { String::new() } else { format!("`{}`", f.unit) };
            out += &format!(
                "| `{}` | {} | {} | {} | {} |\n",
                f.key,
                cell(&f.kind.range_text("")),
                cell(&unit),
                cell(&absent_text(&f.absent)),
                cell(f.doc)
            );
        }
    }
    out
}

impl super::Scene {
    /// JSON Schema (draft 2020-12) of the scene file, generated from [`fields`](super::fields).
    pub fn json_schema() -> serde_json::Value {
        json_schema()
    }

    /// `spec/scene-keys.md` (`[scene.format]`, `[scene.ranges]`): every key's type and range,
    /// unit, default and meaning as a Markdown table, generated from [`fields`](super::fields).
    pub fn keys_markdown() -> String {
        keys_markdown()
    }
}
