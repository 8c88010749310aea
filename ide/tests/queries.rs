//! The library's answers to an editor, on fixtures: each
//! `tests/fixtures/<request>/<what it shows, as a sentence>.nsv` marks the cursor with
//! `$0` (removed before analysis; the document's directory is the fixture's, so imports
//! resolve); outline, highlight and folding fixtures have no cursor. The snapshot shows
//! the cursor's line, the document's diagnostic codes (a fixture meant to be valid shows
//! `(none)`), and the answer: hover Markdown with the span of the name; the definition's
//! source, 1-based line:column (bytes) and text; completion items one per line (stdlib's
//! 144 categories, offered wherever types are, are counted rather than listed); every
//! occurrence of a name; the document after a rename (the new name is written in the
//! fixture's first line, `// new name: NAME`) or why it was refused; each quick fix with
//! the document after it; the outline as a tree; every classified token; every fold.
//! Review changes with `cargo insta review`.

use nsvla_ide::{Analysis, CompletionKind, Definition, Edit};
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
    load_at(&marked, marked.find(CURSOR).unwrap(), path)
}

/// A fixture without a cursor: its analysis and the diagnostics line.
fn load_whole(path: &Path) -> (Analysis, String) {
    let text = std::fs::read_to_string(path).unwrap();
    assert!(!text.contains(CURSOR), "no cursor in {path:?}");
    let (a, _, header) = load_at(&text, 0, path);
    let diagnostics = header.lines().nth(1).unwrap_or("").to_string();
    (a, diagnostics + "\n")
}

fn load_at(marked: &str, offset: usize, path: &Path) -> (Analysis, usize, String) {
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

/// `line:col-line:col `text``, 1-based, columns in bytes, in the document.
fn at(a: &Analysis, span: &std::ops::Range<usize>) -> String {
    let p = place(a, a.source(), span);
    p.split_once(' ')
        .map_or(p.clone(), |(_, rest)| rest.to_string())
}

/// `text` with `edits` (sorted, not overlapping) applied.
fn apply(text: &str, edits: &[Edit]) -> String {
    let mut out = String::new();
    let mut from = 0;
    for e in edits {
        out.push_str(&text[from..e.span.start]);
        out.push_str(&e.text);
        from = e.span.end;
    }
    out.push_str(&text[from..]);
    out
}

fn references(path: &Path) -> String {
    let (a, offset, mut out) = load(path);
    out.push_str("----- references -----\n");
    match a.references(offset) {
        Some(r) => {
            let _ = writeln!(out, "{} ({:?})", r.name, r.target);
            for o in &r.occurrences {
                let what = if o.declaration { "declaration" } else { "use" };
                let _ = writeln!(out, "{what:<11} {}", at(&a, &o.span));
            }
        }
        None => out.push_str("(none)\n"),
    }
    out
}

fn rename(path: &Path) -> String {
    let (a, offset, mut out) = load(path);
    let first = a.text().lines().next().unwrap_or("");
    let new_name = first
        .strip_prefix("// new name: ")
        .unwrap_or_else(|| panic!("{path:?} starts with `// new name: NAME`"));
    let _ = writeln!(out, "----- rename to {new_name} -----");
    match a.prepare_rename(offset) {
        Ok(span) => {
            let _ = writeln!(out, "renames {}", at(&a, &span));
        }
        Err(e) => {
            let _ = writeln!(out, "cannot rename: {e}");
        }
    }
    match a.rename(offset, new_name) {
        Ok(edits) => {
            let _ = writeln!(out, "{} edits", edits.len());
            let after = apply(a.text(), &edits);
            let codes: Vec<&str> = Analysis::with_dir(&after, path.parent())
                .diagnostics()
                .iter()
                .map(|d| d.code.as_str())
                .collect();
            let _ = writeln!(
                out,
                "diagnostics after: {}",
                if codes.is_empty() {
                    "(none)".to_string()
                } else {
                    codes.join(", ")
                }
            );
            out.push_str(&after);
        }
        Err(e) => {
            let _ = writeln!(out, "refused: {e}");
        }
    }
    out
}

fn actions(path: &Path) -> String {
    let (a, offset, mut out) = load(path);
    out.push_str("----- code actions -----\n");
    let actions = a.code_actions(offset..offset);
    if actions.is_empty() {
        out.push_str("(none)\n");
    }
    for c in actions {
        let d = &a.diagnostics()[c.diagnostic];
        let _ = writeln!(
            out,
            "{}{} (fixes {})",
            c.title,
            if c.preferred { " [preferred]" } else { "" },
            d.code.as_str()
        );
        out.push_str(&apply(a.text(), &c.edits));
    }
    out
}

fn outline(path: &Path) -> String {
    let (a, mut out) = load_whole(path);
    out.push_str("----- outline -----\n");
    fn walk(a: &Analysis, items: &[nsvla_ide::OutlineItem], depth: usize, out: &mut String) {
        for i in items {
            let _ = write!(
                out,
                "{:width$}{:?} {}",
                "",
                i.kind,
                i.name,
                width = depth * 2
            );
            if let Some(d) = &i.detail {
                let _ = write!(out, " -- {d}");
            }
            let _ = writeln!(
                out,
                " [{}; name {}]",
                at(a, &i.span).split(' ').next().unwrap_or(""),
                at(a, &i.name_span)
            );
            walk(a, &i.children, depth + 1, out);
        }
    }
    walk(&a, &a.outline(), 0, &mut out);
    out
}

fn highlight(path: &Path) -> String {
    let (a, mut out) = load_whole(path);
    out.push_str("----- highlights -----\n");
    for h in a.highlights() {
        let _ = write!(out, "{} {:?}", at(&a, &h.span), h.class);
        if h.declaration {
            out.push_str(" declaration");
        }
        if h.stdlib {
            out.push_str(" stdlib");
        }
        out.push('\n');
    }
    out
}

fn folding(path: &Path) -> String {
    let (a, mut out) = load_whole(path);
    out.push_str("----- folds -----\n");
    for f in a.folding_ranges() {
        let (l0, _) = a.sources().line_col(a.source(), f.span.start);
        let (l1, _) = a.sources().line_col(a.source(), f.span.end);
        let first = a.text().lines().nth(l0).unwrap_or("");
        let _ = writeln!(out, "{:?} lines {}-{}: {first}", f.kind, l0 + 1, l1 + 1);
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

#[test]
fn references_match_their_snapshots() {
    insta::glob!("fixtures/references/*.nsv", |path| {
        insta::assert_snapshot!(references(path));
    });
}

#[test]
fn renames_match_their_snapshots() {
    insta::glob!("fixtures/rename/*.nsv", |path| {
        insta::assert_snapshot!(rename(path));
    });
}

#[test]
fn code_actions_match_their_snapshots() {
    insta::glob!("fixtures/actions/*.nsv", |path| {
        insta::assert_snapshot!(actions(path));
    });
}

#[test]
fn outlines_match_their_snapshots() {
    insta::glob!("fixtures/outline/*.nsv", |path| {
        insta::assert_snapshot!(outline(path));
    });
}

#[test]
fn highlights_match_their_snapshots() {
    insta::glob!("fixtures/highlight/*.nsv", |path| {
        insta::assert_snapshot!(highlight(path));
    });
}

#[test]
fn folds_match_their_snapshots() {
    insta::glob!("fixtures/folding/*.nsv", |path| {
        insta::assert_snapshot!(folding(path));
    });
}
