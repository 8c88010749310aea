//! The published JSON Schema of the plan IR (`compiler/schema/plan.schema.json`) and
//! validation against it (jsonschema, pinned, without network resolvers).

use serde_json::{json, Value};
use std::sync::OnceLock;

/// The schema text, as published in the repository.
pub const SCHEMA_TEXT: &str = include_str!("../../schema/plan.schema.json");

/// Which shape a plan file has.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Form {
    /// A full IR document (`{"version": "nsvla.plan/1", ...}`).
    Document,
    /// The paper's strict bare array `[{"op", "args"}]`.
    Strict,
}

/// One schema violation: where (JSON pointer) and what.
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct SchemaError {
    pub pointer: String,
    pub message: String,
}

fn validator(form: Form) -> &'static jsonschema::Validator {
    static DOC: OnceLock<jsonschema::Validator> = OnceLock::new();
    static STRICT: OnceLock<jsonschema::Validator> = OnceLock::new();
    let build = |def: &str| {
        let mut schema: Value =
            serde_json::from_str(SCHEMA_TEXT).expect("the embedded schema is valid JSON (tested)");
        let defs = schema["$defs"].take();
        let root = json!({
            "$schema": "https://json-schema.org/draft/2020-12/schema",
            "$defs": defs,
            "$ref": format!("#/$defs/{def}"),
        });
        jsonschema::validator_for(&root).expect("the embedded schema compiles (tested)")
    };
    match form {
        Form::Document => DOC.get_or_init(|| build("document")),
        Form::Strict => STRICT.get_or_init(|| build("strict_plan")),
    }
}

/// Every violation of `value` against the schema of `form`, sorted by pointer.
pub fn validate(value: &Value, form: Form) -> Vec<SchemaError> {
    let mut errs: Vec<SchemaError> = validator(form)
        .iter_errors(value)
        .map(|e| SchemaError {
            pointer: e.instance_path().as_str().to_string(),
            message: e.to_string(),
        })
        .collect();
    errs.sort_by(|a, b| a.pointer.cmp(&b.pointer).then(a.message.cmp(&b.message)));
    errs.dedup();
    errs
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_published_schema_is_itself_valid_and_self_consistent() {
        let schema: Value = serde_json::from_str(SCHEMA_TEXT).unwrap();
        assert!(jsonschema::meta::is_valid(&schema));
        // The top-level `$ref` is the document form.
        assert_eq!(schema["$ref"], "#/$defs/document");
        jsonschema::validator_for(&schema).unwrap();
    }

    #[test]
    fn strict_form_accepts_the_papers_example_and_rejects_extra_fields() {
        let paper = json!([
            { "op": "pick", "args": { "object": "white_mug" } },
            { "op": "place_on", "args": { "object": "white_mug", "support": "left_plate" } }
        ]);
        assert!(validate(&paper, Form::Strict).is_empty());
        let extra = json!([{ "op": "pick", "args": { "object": "white_mug" }, "support": "x" }]);
        let errs = validate(&extra, Form::Strict);
        assert_eq!(errs.len(), 1, "{errs:?}");
        assert_eq!(errs[0].pointer, "/0");
        let bad = json!([{ "op": "Pick!", "args": { "object": 3 } }]);
        let ptrs: Vec<_> = validate(&bad, Form::Strict)
            .into_iter()
            .map(|e| e.pointer)
            .collect();
        assert_eq!(ptrs, vec!["/0/args/object", "/0/op"]);
    }

    #[test]
    fn document_form_checks_version_and_atoms() {
        let doc = json!({
            "version": "nsvla.plan/1", "instruction": "x", "scene": "s",
            "steps": [{"op": "pick", "args": {"object": "a"}, "pre": ["HandEmpty()"], "effects": ["!HandEmpty()", "Holding(a)"]}],
            "goal": ["On(a, b)"]
        });
        assert!(
            validate(&doc, Form::Document).is_empty(),
            "{:?}",
            validate(&doc, Form::Document)
        );
        let mut bad = doc.clone();
        bad["version"] = json!("nsvla.plan/2");
        bad["goal"] = json!(["On(a,b"]);
        let ptrs: Vec<_> = validate(&bad, Form::Document)
            .into_iter()
            .map(|e| e.pointer)
            .collect();
        assert_eq!(ptrs, vec!["/goal/0", "/version"]);
    }
}
