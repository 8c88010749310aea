//! The `--format json` contract: every sub-command that has `--format json` prints exactly
//! one JSON document on stdout, on success and on every error path, and nothing else
//! there. Each document is a [`Document`]:
//!
//! ```json
//! { "format": "nsvlac.<kind>/1", "ok": true, "diagnostics": [ ... ], ...the kind's fields }
//! ```
//!
//! `format` names the kind of output and its version (a new version only for changes that
//! break readers); `ok` is false exactly when the command failed (its exit code is not 0);
//! `diagnostics` holds the diagnostics the command reported, errors, warnings and notes,
//! in the shape of [`JsonDiagnostic`] (kinds that report per file, `check`, `test` and
//! `fmt`, keep a file's diagnostics in its entry; the document's own list then holds
//! those about no file). The kind's own fields are `null` when the command failed before
//! it had them. No command streams: each prints its document when it ends.
//!
//! Each kind has a JSON Schema generated from these types (schemars) and kept in
//! `schema/` (`nsvlac schema --out schema` rewrites them; `tests/json_contract.rs` checks
//! that they are current and that the output of every command validates against its kind).

use nsvla_compiler::diag::render::{self, JsonDiagnostic};
use nsvla_compiler::diag::{Diagnostic, Sources};
use schemars::{JsonSchema, Schema, SchemaGenerator};
use serde::Serialize;
use std::borrow::Cow;
use std::marker::PhantomData;

/// The version of every kind's document.
pub const VERSION: u32 = 1;

/// The fields a kind of output adds to the [`Document`].
pub trait Body: Serialize + JsonSchema + Default {
    /// The kind's name (`compilation`, `check`, `test`, ...): `format` is
    /// `nsvlac.<KIND>/<VERSION>`.
    const KIND: &'static str;
    /// What the document reports, for the schema's description.
    const ABOUT: &'static str;
}

/// The `format` field: `nsvlac.<kind>/1`.
pub struct Tag<B>(PhantomData<B>);

impl<B: Body> Tag<B> {
    pub fn name() -> String {
        format!("nsvlac.{}/{VERSION}", B::KIND)
    }
}

impl<B: Body> Serialize for Tag<B> {
    fn serialize<S: serde::Serializer>(&self, s: S) -> Result<S::Ok, S::Error> {
        s.serialize_str(&Self::name())
    }
}

impl<B: Body> JsonSchema for Tag<B> {
    fn inline_schema() -> bool {
        true
    }
    fn schema_name() -> Cow<'static, str> {
        Cow::Borrowed("Format")
    }
    fn json_schema(_: &mut SchemaGenerator) -> Schema {
        schemars::json_schema!({
            "description": "The kind of output and its version.",
            "type": "string",
            "const": Self::name(),
        })
    }
}

/// One `--format json` document.
#[derive(Serialize, JsonSchema)]
#[schemars(bound = "B: Body")]
pub struct Document<B: Body> {
    pub format: Tag<B>,
    /// False exactly when the command failed (non-zero exit code).
    pub ok: bool,
    /// Every diagnostic the command reported (errors, warnings, notes).
    pub diagnostics: Vec<JsonDiagnostic>,
    #[serde(flatten)]
    pub body: B,
}

impl<B: Body> Document<B> {
    pub fn new(ok: bool, diagnostics: &[Diagnostic], sources: &Sources, body: B) -> Self {
        Document {
            format: Tag(PhantomData),
            ok,
            diagnostics: render::to_json_diagnostics(diagnostics, sources),
            body,
        }
    }

    /// A document whose diagnostics come from several source tables, already rendered.
    pub fn from_json(ok: bool, diagnostics: Vec<JsonDiagnostic>, body: B) -> Self {
        Document {
            format: Tag(PhantomData),
            ok,
            diagnostics,
            body,
        }
    }

    /// A failure before the kind's fields exist (they are `null` or empty).
    pub fn failure(diagnostics: &[Diagnostic], sources: &Sources) -> Self {
        Self::new(false, diagnostics, sources, B::default())
    }

    /// Print the document on stdout (pretty-printed).
    pub fn print(&self) {
        super::print_json(self);
    }
}

/// The schema of kind `B`, with `$id` and `title`.
pub fn schema_of<B: Body>() -> serde_json::Value {
    let generator = schemars::generate::SchemaSettings::draft2020_12().into_generator();
    let schema = generator.into_root_schema_for::<Document<B>>();
    let mut v = serde_json::to_value(schema).unwrap_or_default();
    if let Some(o) = v.as_object_mut() {
        o.insert(
            "$id".into(),
            format!("nsvlac.{}.schema.json", B::KIND).into(),
        );
        o.insert("title".into(), Tag::<B>::name().into());
        o.insert("description".into(), B::ABOUT.into());
    }
    v
}
