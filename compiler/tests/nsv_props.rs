//! Property tests of the `.nsv` front end: the parser never panics and keeps its spans
//! honest on any input; the formatter is idempotent and keeps the statements and comments
//! of every valid file.

use nsvla_compiler::diag::{Diagnostic, SourceId};
use nsvla_compiler::nsv::syntax::{File, Statement, Term, TermKind};
use nsvla_compiler::nsv::{self, fmt};
use nsvla_compiler::stdlib;
use proptest::prelude::*;

mod support;
use support::spans::check_span;

fn check_term(text: &str, t: &Term) {
    check_span(text, &t.span, "term");
    match &t.kind {
        TermKind::Call { name, args, .. } => {
            check_span(text, &name.span, "call name");
            args.iter().for_each(|a| check_term(text, a));
        }
        TermKind::Group { terms, .. } => terms.iter().for_each(|a| check_term(text, a)),
        _ => {}
    }
}

fn check_statement(text: &str, s: &Statement) {
    check_span(text, &s.span, "statement");
    check_span(text, &s.head.span, "head");
    s.docs.iter().for_each(|d| check_span(text, &d.span, "doc"));
    s.terms.iter().for_each(|t| check_term(text, t));
    if let Some(b) = &s.block {
        check_span(text, &b.span, "block");
        b.statements.iter().for_each(|c| check_statement(text, c));
    }
}

fn check_diags(text: &str, diags: &[Diagnostic]) {
    for d in diags {
        let p = d.primary.as_ref().expect("located");
        check_span(text, &p.span, "diagnostic");
        d.secondary
            .iter()
            .filter(|l| l.source == SourceId(0))
            .for_each(|l| check_span(text, &l.span, "label"));
        d.fixes
            .iter()
            .for_each(|f| check_span(text, &f.span, "fix"));
    }
}

/// Everything a front end does with a text; panics on a broken invariant.
fn run_all(text: &str) {
    let (file, diags) = nsv::parse(text, SourceId(0));
    check_diags(text, &diags);
    file.statements
        .iter()
        .for_each(|s| check_statement(text, s));
    let mut last = 0;
    for c in &file.comments {
        check_span(text, &c.span, "comment");
        assert!(c.span.start >= last, "comments out of order");
        last = c.span.end;
    }
    let (module, d) = nsv::lower(&file, SourceId(0));
    check_diags(text, &d);
    let std = stdlib::get();
    check_diags(text, &nsv::decl::check_against(&module, &std.vocab));
    let mut v = std.vocab.clone();
    let _ = v.extend(&module);
    let _ = fmt::format(text);
}

const FRAGMENTS: &[&str] = &[
    "type",
    "predicate",
    "primitive",
    "category",
    "scene",
    "plan",
    "test",
    "region",
    "on",
    "ranges",
    "yaw",
    "expect",
    "error",
    "compile",
    "check",
    "pre",
    "eff",
    "goal",
    "when",
    "hint",
    "alias",
    "frame",
    "verb",
    "noun",
    "fixture",
    "object",
    "init",
    "x",
    "_",
    "On",
    "Holding",
    "Graspable",
    "E0701",
    "(",
    ")",
    "{",
    "}",
    ":",
    ",",
    "=",
    "!",
    "|",
    "->",
    "*",
    ";",
    "\n",
    "\n\n",
    " ",
    "\"s\"",
    "\"é\\n\"",
    "\"open",
    "\"bad\\q\"",
    "// c",
    "/// d",
    "1.5",
    "-2",
    "1e3",
    "-",
    "¤",
    "é",
    "\t",
    "\r\n",
    "keyword",
    "0.27499999999999997",
];

proptest! {
    #![proptest_config(ProptestConfig { cases: 512, ..ProptestConfig::default() })]

    #[test]
    fn never_panics_on_arbitrary_text(text in "\\PC{0,200}") {
        run_all(&text);
    }

    #[test]
    fn never_panics_on_arbitrary_bytes_as_utf8(bytes in proptest::collection::vec(any::<u8>(), 0..200)) {
        run_all(&String::from_utf8_lossy(&bytes));
    }

    #[test]
    fn never_panics_on_token_soup(parts in proptest::collection::vec(proptest::sample::select(FRAGMENTS), 0..80),
                                  seps in proptest::collection::vec(proptest::sample::select(&["", " ", "\n"][..]), 80)) {
        let mut text = String::new();
        for (p, s) in parts.iter().zip(seps.iter()) {
            text.push_str(p);
            text.push_str(s);
        }
        run_all(&text);
        // When the soup happens to be valid, the formatter must keep it.
        let (_, d) = nsv::parse(&text, SourceId(0));
        if !nsvla_compiler::diag::has_errors(&d) {
            assert_formatter_laws(&text);
        }
    }

    #[test]
    fn formatter_laws_on_generated_files(src in file_strategy()) {
        let (_, d) = nsv::parse(&src, SourceId(0));
        prop_assert!(!nsvla_compiler::diag::has_errors(&d), "generator made an invalid file:\n{src}\n{d:#?}");
        assert_formatter_laws(&src);
    }
}

fn comments(f: &File) -> Vec<String> {
    f.comments.iter().map(|c| c.text.clone()).collect()
}

fn assert_formatter_laws(src: &str) {
    let once = fmt::format(src).unwrap_or_else(|d| panic!("refused a valid file:\n{src}\n{d:#?}"));
    let twice =
        fmt::format(&once).unwrap_or_else(|d| panic!("refused its own output:\n{once}\n{d:#?}"));
    assert_eq!(twice, once, "not idempotent; input:\n{src}");
    let (a, _) = nsv::parse(src, SourceId(0));
    let (b, db) = nsv::parse(&once, SourceId(0));
    assert!(!nsvla_compiler::diag::has_errors(&db));
    assert_eq!(
        b.dump(),
        a.dump(),
        "statements changed; input:\n{src}\noutput:\n{once}"
    );
    assert_eq!(
        comments(&b),
        comments(&a),
        "comments changed; input:\n{src}\noutput:\n{once}"
    );
}

// ---- a generator of valid files -----------------------------------------------------------

#[derive(Clone, Debug)]
enum GTerm {
    Word(String),
    Punct(&'static str),
    Call(String, Vec<GTerm>),
    Group(Vec<GTerm>),
}

#[derive(Clone, Debug)]
struct GStmt {
    docs: Vec<String>,
    head: String,
    terms: Vec<GTerm>,
    block: Option<Vec<GStmt>>,
    trailing: Option<String>,
}

fn ident() -> impl Strategy<Value = String> {
    "[a-zA-Z_][a-zA-Z0-9_]{0,6}"
}

fn word() -> impl Strategy<Value = GTerm> {
    prop_oneof![
        4 => ident().prop_map(GTerm::Word),
        1 => "-?[0-9]{1,3}(\\.[0-9]{1,4})?".prop_map(GTerm::Word),
        1 => "([a-z é€\"]|\\\\\"|\\\\\\\\|\\\\n){0,6}".prop_map(|s| {
            // Escape lone quotes so the literal is well formed.
            let mut out = String::from("\"");
            let mut chars = s.chars().peekable();
            while let Some(c) = chars.next() {
                match c {
                    '\\' => { out.push('\\'); if let Some(n) = chars.next() { out.push(n); } }
                    '"' => out.push_str("\\\""),
                    c => out.push(c),
                }
            }
            out.push('"');
            GTerm::Word(out)
        }),
        2 => proptest::sample::select(&[":", ",", "=", "!", "|", "*", "->"][..]).prop_map(GTerm::Punct),
    ]
}

fn term() -> impl Strategy<Value = GTerm> {
    word().prop_recursive(3, 16, 4, |inner| {
        prop_oneof![
            (ident(), proptest::collection::vec(inner.clone(), 0..4))
                .prop_map(|(n, a)| GTerm::Call(n, a)),
            proptest::collection::vec(inner, 0..4).prop_map(GTerm::Group),
        ]
    })
}

fn comment() -> impl Strategy<Value = String> {
    "(// |///? ?)[a-z é/]{0,8}".prop_map(|s| s.trim_end().to_string())
}

fn stmt() -> impl Strategy<Value = GStmt> {
    let leaf = (
        proptest::collection::vec("[a-z é]{0,6}", 0..2),
        ident(),
        proptest::collection::vec(term(), 0..5),
        proptest::option::weighted(0.2, comment()),
    )
        .prop_map(|(docs, head, terms, trailing)| GStmt {
            docs,
            head,
            terms,
            block: None,
            trailing,
        });
    leaf.prop_recursive(2, 12, 4, |inner| {
        (
            proptest::collection::vec("[a-z é]{0,6}", 0..2),
            ident(),
            proptest::collection::vec(term(), 0..3),
            proptest::collection::vec(inner, 0..4),
            proptest::option::weighted(0.2, comment()),
        )
            .prop_map(|(docs, head, terms, block, trailing)| GStmt {
                docs,
                head,
                terms,
                block: Some(block),
                trailing,
            })
    })
}

/// Layout choices are drawn from a byte stream so one seed fixes the whole rendering.
struct Layout<'a> {
    bytes: &'a [u8],
    i: usize,
}

impl Layout<'_> {
    fn pick(&mut self, n: u8) -> u8 {
        let b = self.bytes.get(self.i).copied().unwrap_or(0);
        self.i += 1;
        b % n
    }
    fn spaces(&mut self, min: usize) -> String {
        " ".repeat(min + self.pick(3) as usize)
    }
}

fn is_wordish(t: &GTerm) -> bool {
    matches!(t, GTerm::Word(_) | GTerm::Call(..))
}

/// Render terms; `in_parens` allows a line break after `(` and `,`.
fn render_terms(
    ts: &[GTerm],
    out: &mut String,
    lay: &mut Layout,
    in_parens: bool,
    prev_wordish: &mut bool,
) {
    for t in ts {
        // Separation from the previous token.
        let need_space = *prev_wordish && (is_wordish(t) || matches!(t, GTerm::Group(_)));
        out.push_str(&lay.spaces(if need_space { 1 } else { 0 }));
        match t {
            GTerm::Word(w) => {
                out.push_str(w);
                *prev_wordish = true;
            }
            GTerm::Punct(p) => {
                // `-` of a number after `->`/`!` is fine; after a word it would join a number: keep a space.
                out.push_str(p);
                *prev_wordish = false;
                if matches!(*p, "," | "=" | "|" | "->") && lay.pick(5) == 0 {
                    if lay.pick(3) == 0 {
                        out.push_str(" // cont");
                    }
                    out.push('\n');
                    out.push_str(&lay.spaces(2));
                }
            }
            GTerm::Call(n, args) => {
                out.push_str(n);
                out.push('(');
                let mut pw = false;
                render_terms(args, out, lay, true, &mut pw);
                if lay.pick(6) == 0 {
                    out.push('\n');
                }
                out.push(')');
                *prev_wordish = false;
            }
            GTerm::Group(ts) => {
                out.push('(');
                if lay.pick(6) == 0 {
                    out.push('\n');
                }
                let mut pw = false;
                render_terms(ts, out, lay, true, &mut pw);
                out.push(')');
                *prev_wordish = false;
            }
        }
        let _ = in_parens;
    }
}

fn render(stmts: &[GStmt], level: usize, out: &mut String, lay: &mut Layout) {
    for s in stmts {
        for _ in 0..lay.pick(3) / 2 {
            out.push('\n');
        }
        if lay.pick(5) == 0 {
            out.push_str(&"  ".repeat(level));
            out.push_str("// note\n");
        }
        let pad = " ".repeat(level * 2 + lay.pick(2) as usize);
        for d in &s.docs {
            out.push_str(&pad);
            out.push_str("/// ");
            out.push_str(d.trim_end());
            out.push('\n');
        }
        out.push_str(&pad);
        out.push_str(&s.head);
        let mut pw = true;
        // A newline after a continuation punct at the very end would join the next
        // statement: strip a trailing continuation by ending with a word.
        let mut terms = s.terms.clone();
        if matches!(terms.last(), Some(GTerm::Punct(_))) {
            terms.push(GTerm::Word("end".into()));
        }
        render_terms(&terms, out, lay, false, &mut pw);
        if let Some(children) = &s.block {
            out.push_str(&lay.spaces(1));
            out.push('{');
            if lay.pick(4) == 0 {
                out.push_str(" // open");
            }
            out.push('\n');
            render(children, level + 1, out, lay);
            if lay.pick(4) == 0 {
                out.push_str(&"  ".repeat(level + 1));
                out.push_str("// closing\n");
            }
            out.push_str(&"  ".repeat(level));
            out.push('}');
        }
        if let Some(c) = &s.trailing {
            out.push(' ');
            out.push_str(c);
        }
        out.push('\n');
    }
}

fn file_strategy() -> impl Strategy<Value = String> {
    (
        proptest::collection::vec(stmt(), 0..6),
        proptest::collection::vec(any::<u8>(), 256),
    )
        .prop_map(|(stmts, bytes)| {
            let mut out = String::new();
            let mut lay = Layout {
                bytes: &bytes,
                i: 0,
            };
            render(&stmts, 0, &mut out, &mut lay);
            out
        })
}

#[test]
fn formatter_laws_on_stdlib_and_examples() {
    let mut files: Vec<(String, String)> = stdlib::FILES
        .iter()
        .map(|(n, t)| (format!("stdlib/{n}"), t.to_string()))
        .collect();
    let root = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("..");
    for dir in ["examples", "compiler/tests/nsv"] {
        if let Ok(rd) = std::fs::read_dir(root.join(dir)) {
            let mut paths: Vec<_> = rd.filter_map(|e| e.ok()).map(|e| e.path()).collect();
            paths.sort();
            for p in paths
                .into_iter()
                .filter(|p| p.extension().is_some_and(|e| e == "nsv"))
            {
                files.push((
                    p.display().to_string(),
                    std::fs::read_to_string(&p).unwrap(),
                ));
            }
        }
    }
    let mut checked = 0;
    for (name, text) in &files {
        let (_, d) = nsv::parse(text, SourceId(0));
        if nsvla_compiler::diag::has_errors(&d) {
            continue; // fixtures of syntax errors
        }
        assert_formatter_laws(text);
        checked += 1;
        let _ = name;
    }
    assert!(checked >= 7, "only {checked} files checked");
}

#[test]
fn own_stdlib_files_are_formatted() {
    for (name, text) in stdlib::FILES
        .iter()
        .filter(|(n, _)| *n == "types.nsv" || *n == "primitives.nsv")
    {
        assert_eq!(
            &fmt::format(text).unwrap(),
            text,
            "stdlib/{name} is not formatted"
        );
    }
}
