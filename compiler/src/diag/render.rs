//! Renderers: one per output format. They only read diagnostics; they never decide
//! anything about them.

use super::{Diagnostic, Severity, SourceId, Sources};
use ariadne::{Config, IndexType, Label as ALabel, Report, ReportKind};
use schemars::JsonSchema;
use serde::Serialize;
use serde_json::Value;

/// Options for the terminal renderer.
#[derive(Clone, Copy, Debug)]
pub struct TextOptions {
    pub color: bool,
}

impl Default for TextOptions {
    fn default() -> Self {
        TextOptions { color: false }
    }
}

/// Render diagnostics for a terminal with ariadne (byte offsets, as all nsvla spans are).
pub fn to_text(diags: &[Diagnostic], sources: &Sources, opts: TextOptions) -> String {
    let mut out = Vec::new();
    for d in diags {
        write_one(d, sources, opts, &mut out);
    }
    String::from_utf8_lossy(&out).into_owned()
}

fn kind(sev: Severity) -> ReportKind<'static> {
    match sev {
        Severity::Error => ReportKind::Error,
        Severity::Warning => ReportKind::Warning,
        Severity::Note => ReportKind::Advice,
    }
}

fn write_one(d: &Diagnostic, sources: &Sources, opts: TextOptions, out: &mut Vec<u8>) {
    let Some(primary) = &d.primary else {
        // No location: a plain header line plus notes, in the same shape ariadne uses.
        let sev = match d.severity {
            Severity::Error => "Error",
            Severity::Warning => "Warning",
            Severity::Note => "Advice",
        };
        out.extend(format!("[{}] {}: {}\n", d.code, sev, d.message).bytes());
        for n in &d.notes {
            out.extend(format!("  note: {n}\n").bytes());
        }
        if let Some(h) = &d.help {
            out.extend(format!("  help: {h}\n").bytes());
        }
        return;
    };
    let name = |id: SourceId| sources.name(id).to_string();
    let span = |id: SourceId, s: &std::ops::Range<usize>| (name(id), sources.clamp(id, s));
    let config = Config::default()
        .with_index_type(IndexType::Byte)
        .with_color(opts.color);
    let mut report = Report::build(kind(d.severity), span(primary.source, &primary.span))
        .with_config(config)
        .with_code(d.code)
        .with_message(&d.message)
        .with_label(
            ALabel::new(span(primary.source, &primary.span))
                .with_message(&primary.message)
                .with_order(0),
        );
    for (i, l) in d.secondary.iter().enumerate() {
        report = report.with_label(
            ALabel::new(span(l.source, &l.span))
                .with_message(&l.message)
                .with_order(i as i32 + 1),
        );
    }
    for n in &d.notes {
        report = report.with_note(n);
    }
    let mut help = d.help.clone();
    for f in &d.fixes {
        let line = if f.replacement.is_empty() {
            format!("{} (remove the text)", f.message)
        } else {
            format!("{}: `{}`", f.message, f.replacement)
        };
        help = Some(match help {
            Some(h) if !h.contains(&line) => format!("{h}\n{line}"),
            Some(h) => h,
            None => line,
        });
    }
    if let Some(h) = help {
        report = report.with_help(h);
    }
    let cache = ariadne::sources(sources.iter().map(|(id, f)| (name(id), f.text.clone())));
    if report.finish().write(cache, &mut *out).is_err() {
        out.extend(format!("[{}] {}\n", d.code, d.message).bytes());
    }
}

/// One diagnostic as JSON: the stable machine interface of `--format json` (and of the
/// plan IR's `diagnostics`). Positions are 1-based lines and columns (columns count bytes,
/// as `Sources::line_col` does) besides the byte `span`; `file`, `span`, `line` and
/// `column` are `null` for a diagnostic with no location. `labels` lists the primary label
/// first.
#[derive(Clone, Debug, PartialEq, Serialize, JsonSchema)]
pub struct JsonDiagnostic {
    /// The stable code, e.g. `E0401` (`nsvlac explain CODE`).
    #[schemars(regex(pattern = r"^[ENW][0-9]{4}$"))]
    pub code: String,
    #[schemars(schema_with = "severity_schema")]
    pub severity: Severity,
    pub message: String,
    pub file: Option<String>,
    /// Byte range `[start, end)` in `file`.
    pub span: Option<[usize; 2]>,
    pub line: Option<usize>,
    pub column: Option<usize>,
    pub labels: Vec<JsonLabel>,
    pub notes: Vec<String>,
    pub help: Option<String>,
    /// Machine-applicable edits.
    pub fixes: Vec<JsonFix>,
}

/// A labelled span of a [`JsonDiagnostic`].
#[derive(Clone, Debug, PartialEq, Serialize, JsonSchema)]
pub struct JsonLabel {
    pub file: String,
    pub span: [usize; 2],
    pub line: usize,
    pub column: usize,
    pub message: String,
    pub primary: bool,
}

/// A machine-applicable edit: replace `span` of `file` by `replacement`.
#[derive(Clone, Debug, PartialEq, Serialize, JsonSchema)]
pub struct JsonFix {
    pub file: String,
    pub span: [usize; 2],
    pub replacement: String,
    pub message: String,
}

fn severity_schema(_: &mut schemars::SchemaGenerator) -> schemars::Schema {
    schemars::json_schema!({ "enum": ["error", "warning", "note"] })
}

impl JsonDiagnostic {
    pub fn new(d: &Diagnostic, sources: &Sources) -> Self {
        let label = |id: SourceId, s: &std::ops::Range<usize>, message: &str, primary: bool| {
            let (line, col) = sources.line_col(id, s.start);
            JsonLabel {
                file: sources.name(id).to_string(),
                span: [s.start, s.end],
                line: line + 1,
                column: col + 1,
                message: message.to_string(),
                primary,
            }
        };
        let mut labels: Vec<JsonLabel> = Vec::new();
        if let Some(p) = &d.primary {
            labels.push(label(p.source, &p.span, &p.message, true));
        }
        for l in &d.secondary {
            labels.push(label(l.source, &l.span, &l.message, false));
        }
        let primary = d.primary.as_ref().map(|_| &labels[0]);
        JsonDiagnostic {
            code: d.code.as_str().to_string(),
            severity: d.severity,
            message: d.message.clone(),
            file: primary.map(|l| l.file.clone()),
            span: primary.map(|l| l.span),
            line: primary.map(|l| l.line),
            column: primary.map(|l| l.column),
            notes: d.notes.clone(),
            help: d.help.clone(),
            fixes: d
                .fixes
                .iter()
                .map(|f| JsonFix {
                    file: sources.name(f.source).to_string(),
                    span: [f.span.start, f.span.end],
                    replacement: f.replacement.clone(),
                    message: f.message.clone(),
                })
                .collect(),
            labels,
        }
    }
}

/// One diagnostic as a JSON value ([`JsonDiagnostic`]).
pub fn to_json_value(d: &Diagnostic, sources: &Sources) -> Value {
    serde_json::to_value(JsonDiagnostic::new(d, sources)).unwrap_or(Value::Null)
}

/// Diagnostics as [`JsonDiagnostic`]s.
pub fn to_json_diagnostics(diags: &[Diagnostic], sources: &Sources) -> Vec<JsonDiagnostic> {
    diags
        .iter()
        .map(|d| JsonDiagnostic::new(d, sources))
        .collect()
}

pub fn to_json(diags: &[Diagnostic], sources: &Sources) -> Value {
    Value::Array(diags.iter().map(|d| to_json_value(d, sources)).collect())
}

/// Apply the machine-applicable fixes of `diags` that target `id` to its text
/// (non-overlapping fixes only, first wins). Used by `--fix` style tooling and tests.
pub fn apply_fixes(diags: &[Diagnostic], sources: &Sources, id: SourceId) -> String {
    let text = sources.text(id);
    let mut fixes: Vec<_> = diags
        .iter()
        .flat_map(|d| d.fixes.iter())
        .filter(|f| f.source == id)
        .collect();
    fixes.sort_by_key(|f| (f.span.start, f.span.end));
    let mut out = String::new();
    let mut at = 0;
    for f in fixes {
        let s = sources.clamp(id, &f.span);
        if s.start < at {
            continue;
        }
        out.push_str(&text[at..s.start]);
        out.push_str(&f.replacement);
        at = s.end;
    }
    out.push_str(&text[at..]);
    out
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::diag::{Code, Diagnostic};

    #[test]
    fn text_rendering_uses_byte_offsets() {
        let mut sources = Sources::new();
        // "é" is two bytes: a char-offset renderer would underline the wrong word.
        let id = sources.add("<instruction>", "put the café mug on the plate");
        let start = "put the café ".len();
        let d = Diagnostic::new(Code::Usage, "test").at(id, start..start + 3, "this word");
        let text = to_text(&[d], &sources, TextOptions::default());
        assert!(text.contains("[E0003]"), "{text}");
        let underline_line = text
            .lines()
            .find(|l| l.contains('─') && l.contains('┬'))
            .unwrap_or("");
        let source_line = text.lines().find(|l| l.contains("put the café")).unwrap();
        let col_src = source_line.find("mug").unwrap();
        let col_mark = underline_line.find('┬').unwrap();
        // Both are byte columns of the rendered text; "é" shifts both by the same amount
        // only if the renderer agrees with our byte offsets.
        assert!(col_mark >= col_src && col_mark < col_src + 6, "{text}");
    }

    #[test]
    fn json_has_one_based_positions() {
        let mut sources = Sources::new();
        let id = sources.add("f", "ab\ncd");
        let d = Diagnostic::new(Code::Usage, "m").at(id, 3..4, "x");
        let v = to_json_value(&d, &sources);
        assert_eq!(v["line"], 2);
        assert_eq!(v["column"], 1);
        assert_eq!(v["code"], "E0003");
    }
}
