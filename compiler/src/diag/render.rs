//! Renderers: one per output format. They only read diagnostics; they never decide
//! anything about them.

use super::escape::{escape, escape_str, Escaped};
use super::{Diagnostic, Severity, SourceId, Sources};
use ariadne::{Config, IndexType, Label as ALabel, Report, ReportKind};
use serde_json::{json, Value};
use std::borrow::Cow;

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
/// Control characters of the sources and messages are shown escaped ([`super::escape`]);
/// each source is prepared once for all diagnostics, so the output is linear in them.
pub fn to_text(diags: &[Diagnostic], sources: &Sources, opts: TextOptions) -> String {
    let mut used: Vec<SourceId> = diags
        .iter()
        .flat_map(|d| d.primary.iter().chain(&d.secondary))
        .map(|l| l.source)
        .collect();
    used.sort();
    used.dedup();
    let texts: Vec<(SourceId, Escaped)> = used
        .iter()
        .map(|&id| (id, escape(sources.text(id))))
        .collect();
    let mut cache = ariadne::sources(
        texts
            .iter()
            .map(|(id, e)| (Key::of(*id, sources), e.text.to_string())),
    );
    let mut out = Vec::new();
    for d in diags {
        write_one(d, sources, &texts, opts, &mut cache, &mut out);
    }
    String::from_utf8_lossy(&out).into_owned()
}

/// A source as ariadne knows it: by id (names may repeat), shown by its name.
#[derive(Clone, Debug, PartialEq, Eq, Hash)]
struct Key(SourceId, String);

impl Key {
    fn of(id: SourceId, sources: &Sources) -> Key {
        Key(id, escape_str(sources.name(id)).into_owned())
    }
}

impl std::fmt::Display for Key {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str(&self.1)
    }
}

fn kind(sev: Severity) -> ReportKind<'static> {
    match sev {
        Severity::Error => ReportKind::Error,
        Severity::Warning => ReportKind::Warning,
        Severity::Note => ReportKind::Advice,
    }
}

fn write_one(
    d: &Diagnostic,
    sources: &Sources,
    texts: &[(SourceId, Escaped)],
    opts: TextOptions,
    cache: &mut impl ariadne::Cache<Key>,
    out: &mut Vec<u8>,
) {
    let message = escape_str(&d.message);
    let notes: Vec<Cow<str>> = d.notes.iter().map(|n| escape_str(n)).collect();
    let Some(primary) = &d.primary else {
        // No location: a plain header line plus notes, in the same shape ariadne uses.
        let sev = match d.severity {
            Severity::Error => "Error",
            Severity::Warning => "Warning",
            Severity::Note => "Advice",
        };
        out.extend(format!("[{}] {}: {}\n", d.code, sev, message).bytes());
        for n in &notes {
            out.extend(format!("  note: {n}\n").bytes());
        }
        if let Some(h) = &d.help {
            out.extend(format!("  help: {}\n", escape_str(h)).bytes());
        }
        return;
    };
    // A span of the original text, clamped to it, then moved into the escaped text.
    let span = |id: SourceId, s: &std::ops::Range<usize>| {
        let s = sources.clamp(id, s);
        let e = texts.iter().find(|(i, _)| *i == id).map(|(_, e)| e);
        let s = e.map_or(s.clone(), |e| e.offset(s.start)..e.offset(s.end));
        (Key::of(id, sources), s)
    };
    let config = Config::default()
        .with_index_type(IndexType::Byte)
        .with_color(opts.color);
    let mut report = Report::build(kind(d.severity), span(primary.source, &primary.span))
        .with_config(config)
        .with_code(d.code)
        .with_message(&message)
        .with_label(
            ALabel::new(span(primary.source, &primary.span))
                .with_message(escape_str(&primary.message))
                .with_order(0),
        );
    for (i, l) in d.secondary.iter().enumerate() {
        report = report.with_label(
            ALabel::new(span(l.source, &l.span))
                .with_message(escape_str(&l.message))
                .with_order(i as i32 + 1),
        );
    }
    for n in &notes {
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
        report = report.with_help(escape_str(&h));
    }
    if report.finish().write(cache, &mut *out).is_err() {
        out.extend(format!("[{}] {}\n", d.code, message).bytes());
    }
}

/// One diagnostic as JSON (the stable machine interface, `--format json`).
///
/// Shape: `{"code","severity","message","file","span":[s,e],"line","column",
/// "labels":[{"file","span","line","column","message"}],"notes","help","fixes"}`;
/// `line`/`column` are 1-based, columns count bytes.
pub fn to_json_value(d: &Diagnostic, sources: &Sources) -> Value {
    let loc = |id: SourceId, s: &std::ops::Range<usize>| {
        let (line, col) = sources.line_col(id, s.start);
        (
            sources.name(id).to_string(),
            json!([s.start, s.end]),
            line + 1,
            col + 1,
        )
    };
    let (file, span, line, column) = match &d.primary {
        Some(p) => {
            let (f, s, l, c) = loc(p.source, &p.span);
            (json!(f), s, json!(l), json!(c))
        }
        None => (Value::Null, Value::Null, Value::Null, Value::Null),
    };
    let mut labels = Vec::new();
    if let Some(p) = &d.primary {
        let (f, s, l, c) = loc(p.source, &p.span);
        labels.push(json!({"file": f, "span": s, "line": l, "column": c, "message": p.message, "primary": true}));
    }
    for lab in &d.secondary {
        let (f, s, l, c) = loc(lab.source, &lab.span);
        labels.push(json!({"file": f, "span": s, "line": l, "column": c, "message": lab.message, "primary": false}));
    }
    let fixes: Vec<Value> = d
        .fixes
        .iter()
        .map(|f| {
            json!({"file": sources.name(f.source), "span": [f.span.start, f.span.end],
                   "replacement": f.replacement, "message": f.message})
        })
        .collect();
    json!({
        "code": d.code.as_str(),
        "severity": d.severity,
        "message": d.message,
        "file": file,
        "span": span,
        "line": line,
        "column": column,
        "labels": labels,
        "notes": d.notes,
        "help": d.help,
        "fixes": fixes,
    })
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
    fn control_characters_of_the_input_are_escaped_in_text_but_kept_in_json() {
        let mut sources = Sources::new();
        let text = "put the mug \u{1b}]0;x\u{7} on the plate";
        let id = sources.add("<instruction>", text);
        let at = text.find("on").unwrap();
        let d = Diagnostic::new(Code::Usage, "saw \u{1b}[31m").at(id, at..at + 2, "here");
        let out = to_text(std::slice::from_ref(&d), &sources, TextOptions::default());
        assert!(!out.contains('\u{1b}') && !out.contains('\u{7}'), "{out:?}");
        assert!(out.contains("\u{241b}]0;x\u{2407}"), "{out}");
        // The underline starts under `on`, the escapes before it one column each.
        let marked = out.lines().find(|l| l.contains('┬')).unwrap();
        let source_line = out.lines().find(|l| l.contains("put the mug")).unwrap();
        let col = |l: &str, at: usize| l[..at].chars().count();
        assert_eq!(
            col(marked, marked.find('─').unwrap()),
            col(source_line, source_line.find("on the").unwrap()),
            "{out}"
        );
        let v = to_json_value(&d, &sources);
        assert_eq!(v["message"], "saw \u{1b}[31m");
        assert!(serde_json::to_string(&v).unwrap().contains("\\u001b"));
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
