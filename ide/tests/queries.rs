//! Hover, go-to-definition and completion through the library, on fixtures: each
//! `tests/fixtures/<request>/<what it shows, as a sentence>.nsv` marks the cursor with
//! `$0` (removed before analysis; the document's directory is the fixture's, so imports
//! resolve). The snapshot shows the cursor's line, the document's diagnostic codes (a
//! fixture meant to be valid shows `(none)`), and the answer: hover Markdown with the
//! span of the name; the definition's source, 1-based line:column (bytes) and text;
//! completion items one per line (stdlib's 144 categories, offered wherever types are,
//! are counted rather than listed). Review changes with `cargo insta review`.

use nsvla_ide::{Analysis, CompletionKind, Definition};
use std::fmt::Write as _;
use std::path::Path;

const CURSOR: &str = "$0";

/// The analysis of a fixture and its cursor offset, with the snapshot's header.
fn load(path: &Path) -> (Analysis, usize, String) {
    let marked = std::fs::read_to_string(path).unwrap();
    assert_eq!(
        marked.matches(CURSOR).count(),
        1,
        "one {CURSOR} in {path:?}"
    );
    let offset = marked.find(CURSOR).unwrap();
    let text = marked.replacen(CURSOR, "", 1);
    let a = Analysis::with_dir(&text, path.parent());
    let line = marked[..offset].matches('\n').count();
    let codes: Vec<&str> = a.diagnostics().iter().map(|d| d.code.as_str()).collect();
    let header = format!(
        "cursor: line {}: {}\ndiagnostics: {}\n",
        line + 1,
        marked.lines().nth(line).unwrap_or(""),
        if codes.is_empty() {
            "(none)".to_string()
        } else {
            codes.join(", ")
        }
    );
    (a, offset, header)
}

/// `source line:col-line:col `text``, 1-based, columns in bytes.
fn place(
    a: &Analysis,
    source: nsvla_compiler::diag::SourceId,
    span: &std::ops::Range<usize>,
) -> String {
    let s = a.sources();
    let (l0, c0) = s.line_col(source, span.start);
    let (l1, c1) = s.line_col(source, span.end);
    let text = &s.text(source)[span.clone()];
    format!(
        "{} {}:{}-{}:{} `{text}`",
        s.name(source),
        l0 + 1,
        c0 + 1,
        l1 + 1,
        c1 + 1
    )
}

fn hover(path: &Path) -> String {
    let (a, offset, mut out) = load(path);
    match a.hover(offset) {
        Some(h) => {
            let _ = writeln!(
                out,
                "----- hover on {} -----",
                place(&a, a.source(), &h.span)
            );
            out.push_str(&h.markdown);
        }
        None => out.push_str("----- hover -----\n(none)\n"),
    }
    out
}

fn definition(path: &Path) -> String {
    let (a, offset, mut out) = load(path);
    out.push_str("----- definition -----\n");
    match a.definition(offset) {
        Some(Definition::Decl { source, span }) => {
            let _ = writeln!(out, "{}", place(&a, source, &span));
        }
        Some(Definition::File(p)) => {
            let _ = writeln!(out, "file {p}");
        }
        None => out.push_str("(none)\n"),
    }
    out
}

fn completion(path: &Path) -> String {
    let (a, offset, mut out) = load(path);
    out.push_str("----- completion -----\n");
    let mut stdlib_categories = 0;
    for c in a.completions(offset) {
        let declared_here = a.module().categories.iter().any(|d| d.name == c.label);
        if c.kind == CompletionKind::Category && !declared_here {
            stdlib_categories += 1;
            continue;
        }
        let _ = write!(out, "{:?} {}", c.kind, c.label);
        if let Some(d) = &c.detail {
            let _ = write!(out, " -- {d}");
        }
        if c.doc.is_some() {
            out.push_str(" (documented)");
        }
        out.push('\n');
    }
    if stdlib_categories > 0 {
        let _ = writeln!(out, "and {stdlib_categories} categories of stdlib");
    }
    out
}

#[test]
fn hover_answers_match_their_snapshots() {
    insta::glob!("fixtures/hover/*.nsv", |path| {
        insta::assert_snapshot!(hover(path));
    });
}

#[test]
fn definitions_match_their_snapshots() {
    insta::glob!("fixtures/definition/*.nsv", |path| {
        insta::assert_snapshot!(definition(path));
    });
}

#[test]
fn completions_match_their_snapshots() {
    insta::glob!("fixtures/completion/*.nsv", |path| {
        insta::assert_snapshot!(completion(path));
    });
}
