//! Reading plan files written by people or produced by a VLM: a full IR document, or the
//! paper's strict `[{"op", "args"}]` array (appendix A). Schema violations come back as
//! `E05xx` diagnostics pointing at the offending JSON value.

use super::jsonloc::{offset_of, SpanMap};
use super::schema::{validate, Form};
use crate::diag::{Code, Diagnostic, SourceId, Span};
use serde_json::Value;

#[derive(Clone, Debug, PartialEq)]
pub struct ExternalArg {
    pub key: String,
    pub key_span: Span,
    pub value: String,
    pub value_span: Span,
}

#[derive(Clone, Debug, PartialEq)]
pub struct ExternalStep {
    pub op: String,
    pub op_span: Span,
    /// The whole step object.
    pub span: Span,
    pub args: Vec<ExternalArg>,
}

#[derive(Clone, Debug, PartialEq)]
pub struct ExternalPlan {
    pub form: Form,
    pub instruction: Option<String>,
    pub scene: Option<String>,
    pub scene_span: Option<Span>,
    pub steps: Vec<ExternalStep>,
}

/// Parse and schema-check a plan file. `None` when the file cannot be read as a plan.
pub fn parse(text: &str, source: SourceId) -> (Option<ExternalPlan>, Vec<Diagnostic>) {
    let value: Value = match serde_json::from_str(text) {
        Ok(v) => v,
        Err(e) => {
            let at = offset_of(text, e.line(), e.column());
            let end = text[at..]
                .chars()
                .next()
                .map(|c| at + c.len_utf8())
                .unwrap_or(at);
            let d = Diagnostic::new(
                Code::MalformedJson,
                format!("the plan is not valid JSON: {e}"),
            )
            .at(source, at..end, "here")
            .with_help(
                "a plan is a JSON array of {\"op\", \"args\"} steps, or an nsvla.plan/1 document",
            );
            return (None, vec![d]);
        }
    };
    let spans = SpanMap::new(text);
    let span_of = |ptr: &str| spans.span(ptr).unwrap_or(0..text.len());
    let form = if value.is_array() {
        Form::Strict
    } else {
        Form::Document
    };
    let mut diags = Vec::new();
    if form == Form::Document {
        if let Some(v) = value.get("version").and_then(Value::as_str) {
            if v != super::VERSION {
                diags.push(
                    Diagnostic::new(
                        Code::UnsupportedVersion,
                        format!("this compiler reads `{}`, not `{v}`", super::VERSION),
                    )
                    .at(source, span_of("/version"), "unsupported version"),
                );
                return (None, diags);
            }
        }
    }
    for err in validate(&value, form) {
        let label = if err.pointer.is_empty() {
            "the document".to_string()
        } else {
            format!("at {}", err.pointer)
        };
        let mut d = Diagnostic::new(Code::SchemaViolation, err.message.clone()).at(
            source,
            span_of(&err.pointer),
            label,
        );
        if form == Form::Strict && err.message.contains("Additional properties") {
            d = d.with_note(
                "the strict contract allows exactly the keys \"op\" and \"args\" in each step",
            );
        }
        diags.push(d);
    }
    if !diags.is_empty() {
        return (None, diags);
    }
    let steps_ptr = if form == Form::Strict { "" } else { "/steps" };
    let steps_val = if form == Form::Strict {
        &value
    } else {
        &value["steps"]
    };
    let steps = steps_val
        .as_array()
        .map(|a| a.as_slice())
        .unwrap_or_default()
        .iter()
        .enumerate()
        .map(|(i, s)| {
            let base = format!("{steps_ptr}/{i}");
            let args = s["args"]
                .as_object()
                .map(|m| {
                    m.iter()
                        .map(|(k, v)| {
                            let p =
                                format!("{base}/args/{}", k.replace('~', "~0").replace('/', "~1"));
                            ExternalArg {
                                key: k.clone(),
                                key_span: spans.key_span(&p).unwrap_or_else(|| span_of(&p)),
                                value: v.as_str().unwrap_or_default().to_string(),
                                value_span: span_of(&p),
                            }
                        })
                        .collect()
                })
                .unwrap_or_default();
            ExternalStep {
                op: s["op"].as_str().unwrap_or_default().to_string(),
                op_span: span_of(&format!("{base}/op")),
                span: span_of(&base),
                args,
            }
        })
        .collect();
    let plan = ExternalPlan {
        form,
        instruction: value
            .get("instruction")
            .and_then(Value::as_str)
            .map(str::to_string),
        scene: value
            .get("scene")
            .and_then(Value::as_str)
            .map(str::to_string),
        scene_span: value.get("scene").map(|_| span_of("/scene")),
        steps,
    };
    (Some(plan), diags)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn strict_array_parses_with_spans() {
        let text = r#"[
  { "op": "pick",     "args": { "object": "white_mug" } },
  { "op": "place_on", "args": { "object": "white_mug", "support": "left_plate" } }
]"#;
        let (plan, diags) = parse(text, SourceId(0));
        assert!(diags.is_empty(), "{diags:?}");
        let plan = plan.unwrap();
        assert_eq!(plan.form, Form::Strict);
        assert_eq!(plan.steps.len(), 2);
        let a = &plan.steps[1].args[1];
        assert_eq!(
            (a.key.as_str(), a.value.as_str()),
            ("support", "left_plate")
        );
        assert_eq!(&text[a.value_span.clone()], "\"left_plate\"");
        assert_eq!(&text[plan.steps[1].op_span.clone()], "\"place_on\"");
    }

    #[test]
    fn malformed_json_points_at_the_error() {
        let text = "[{\"op\": \"pick\", \"args\": {\"object\": \"mug\"},]";
        let (plan, diags) = parse(text, SourceId(0));
        assert!(plan.is_none());
        assert_eq!(diags[0].code, Code::MalformedJson);
        let span = diags[0].primary.as_ref().unwrap().span.clone();
        assert!(span.start >= text.find("},").unwrap(), "{span:?}");
    }

    #[test]
    fn schema_errors_point_at_values() {
        let text = r#"[{"op": "pick", "args": {"object": 7}, "support": "x"}]"#;
        let (plan, diags) = parse(text, SourceId(0));
        assert!(plan.is_none());
        assert_eq!(diags.len(), 2, "{diags:?}");
        assert!(diags.iter().all(|d| d.code == Code::SchemaViolation));
        let spans: Vec<&str> = diags
            .iter()
            .map(|d| &text[d.primary.as_ref().unwrap().span.clone()])
            .collect();
        assert!(spans.contains(&"7"), "{spans:?}");
    }

    #[test]
    fn other_versions_are_refused() {
        let text = r#"{"version": "nsvla.plan/9", "instruction": "", "scene": "s", "steps": [], "goal": []}"#;
        let (plan, diags) = parse(text, SourceId(0));
        assert!(plan.is_none());
        assert_eq!(diags[0].code, Code::UnsupportedVersion);
    }
}
