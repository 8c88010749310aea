//! The statement walker of [`lower`]: the [`Lowering`] state (the module being built, the
//! diagnostics, the scene in effect), the dispatch on head keywords, and what every kind of
//! statement shares (reporting "expected X", duplicates and unknown keywords; name and
//! string lists). One file per statement family adds its own methods: `vocabulary`,
//! `primitive`, `scene`, `plans`.

use super::cursor::TermCursor;
use super::model::{FrameDecl, Module, SceneRef, Use, UseKind, TOP_KEYWORDS};
use crate::diag::suggest::did_you_mean;
use crate::diag::{Code, Diagnostic, SourceId, Span};
use crate::nsv::lexer::escape;
use crate::nsv::syntax::{span_of, File, Punct, Statement, Term};
use crate::vocab::{print, DeclSite, PredicateDecl};

/// Lower a parsed file.
pub fn lower(file: &File, source: SourceId) -> (Module, Vec<Diagnostic>) {
    let mut l = Lowering {
        source,
        m: Module {
            source,
            ..Module::default()
        },
        diags: Vec::new(),
        current_scene: None,
        scene_name_spans: Vec::new(),
    };
    let mut pending_plans: Vec<(String, Span)> = Vec::new();
    for s in &file.statements {
        l.top(s, &mut pending_plans);
    }
    // Plans may be declared after the tests that name them.
    for (name, span) in pending_plans {
        if !l.m.plans.iter().any(|p| p.name == name) {
            let cands: Vec<&str> = l.m.plans.iter().map(|p| p.name.as_str()).collect();
            let sugg = did_you_mean(&name, cands);
            let d = Diagnostic::new(
                Code::NsvUnknownPlan,
                format!("no plan named `{name}` in this file"),
            )
            .at(source, span.clone(), "not a plan of this file");
            l.diags.push(with_suggestion(d, source, span, sugg));
        }
    }
    (l.m, l.diags)
}

/// Attach a did-you-mean as a machine-applicable fix (renderers show it as help:
/// "did you mean: `name`").
pub(super) fn with_suggestion(
    mut d: Diagnostic,
    source: SourceId,
    span: Span,
    sugg: Option<String>,
) -> Diagnostic {
    if let Some(s) = sugg {
        d = d.with_fix(source, span, s, "did you mean");
    }
    d
}

/// The state of one [`lower`] run: the module built so far and what was reported.
pub(super) struct Lowering {
    pub(super) source: SourceId,
    pub(super) m: Module,
    pub(super) diags: Vec<Diagnostic>,
    /// The last scene declared (what a plan or test below it refers to).
    pub(super) current_scene: Option<SceneRef>,
    /// The name span of each inline scene (the scene model has no field for it).
    pub(super) scene_name_spans: Vec<Span>,
}

pub(super) fn site(source: SourceId, span: &Span) -> DeclSite {
    DeclSite {
        source: Some(source),
        span: span.clone(),
    }
}
impl Lowering {
    pub(super) fn push(&mut self, d: Diagnostic) {
        self.diags.push(d);
    }
    pub(super) fn err(
        &mut self,
        code: Code,
        msg: impl Into<String>,
        span: Span,
        label: impl Into<String>,
    ) {
        let d = Diagnostic::new(code, msg).at(self.source, span, label);
        self.push(d);
    }
    pub(super) fn use_(&mut self, kind: UseKind, name: &str, span: &Span) {
        self.m.uses.push(Use {
            kind,
            name: name.to_string(),
            span: span.clone(),
        });
    }

    /// "expected X": at the next term if there is one, else after the last one read.
    pub(super) fn expected(&mut self, cur: &TermCursor, what: &str) {
        cur.failed.set(true);
        match cur.peek() {
            Some(t) => {
                let msg = format!("expected {what}, found {}", t.describe());
                self.err(
                    Code::NsvMalformed,
                    msg,
                    t.span.clone(),
                    format!("expected {what}"),
                );
            }
            None => {
                let msg = format!("expected {what}");
                self.err(
                    Code::NsvMalformed,
                    msg,
                    cur.last.clone(),
                    format!("expected {what} after this"),
                );
            }
        }
    }
    pub(super) fn expect_ident<'t>(
        &mut self,
        cur: &mut TermCursor<'t>,
        what: &str,
    ) -> Option<(&'t str, Span)> {
        match cur.peek().and_then(Term::ident) {
            Some(name) => {
                let t = cur.next().expect("peeked");
                Some((name, t.span.clone()))
            }
            None => {
                self.expected(cur, what);
                None
            }
        }
    }
    pub(super) fn expect_punct(&mut self, cur: &mut TermCursor, p: Punct, what: &str) -> bool {
        if cur.eat(p) {
            true
        } else {
            self.expected(cur, what);
            false
        }
    }
    /// Report terms left over at the end of a statement.
    pub(super) fn expect_end(&mut self, cur: &TermCursor, after: &str) {
        if cur.failed.get() {
            return;
        }
        if let Some(rest) = span_of(cur.rest()) {
            let first = cur.peek().expect("non-empty").describe();
            self.err(
                Code::NsvMalformed,
                format!("expected the end of the statement after {after}, found {first}"),
                rest,
                "not part of the statement",
            );
        }
    }
    pub(super) fn no_block(&mut self, s: &Statement) {
        if let Some(b) = &s.block {
            let sp = b.span.start..(b.span.start + 1);
            self.err(
                Code::NsvMalformed,
                format!("`{}` takes no block", s.head.name),
                sp,
                "this block is not expected here",
            );
        }
    }
    pub(super) fn unknown_keyword(&mut self, s: &Statement, allowed: &[&str], context: &str) {
        let name = &s.head.name;
        let sugg = did_you_mean(name, allowed.iter().copied());
        let d = Diagnostic::new(
            Code::NsvUnknownKeyword,
            format!("unknown statement `{name}` {context}"),
        )
        .at(self.source, s.head.span.clone(), "not a keyword here")
        .with_note(format!("expected one of: {}", allowed.join(", ")));
        let d = with_suggestion(d, self.source, s.head.span.clone(), sugg);
        self.push(d);
    }
    pub(super) fn duplicate(&mut self, what: &str, name: &str, span: &Span, first: &Span) {
        let d = Diagnostic::new(
            Code::NsvDuplicate,
            format!("{what} `{name}` is declared twice"),
        )
        .at(self.source, span.clone(), "declared again here")
        .with_label(self.source, first.clone(), "first declared here");
        self.push(d);
    }

    pub(super) fn top(&mut self, s: &Statement, pending_plans: &mut Vec<(String, Span)>) {
        match s.head.name.as_str() {
            "type" => self.type_decl(s),
            "predicate" => self.predicate(s),
            "primitive" => self.primitive(s),
            "category" => self.category(s),
            "verb" | "relation" | "particle" | "word" => self.word_class(s),
            "filler" => self.filler(s),
            "frame" => self.frame(s),
            "knowledge" => self.knowledge(s),
            "scene" => self.scene(s),
            "plan" => self.plan(s),
            "test" => self.test(s, pending_plans),
            _ => self.unknown_keyword(s, TOP_KEYWORDS, "at the top level of a file"),
        }
    }
    /// `item, item, ...` (at least one) up to the end of the terms. `item` reads one
    /// element or reports why it cannot (the rest of the statement is then skipped).
    fn comma_list<'t, T>(
        &mut self,
        cur: &mut TermCursor<'t>,
        mut item: impl FnMut(&mut Self, &mut TermCursor<'t>) -> Option<T>,
    ) -> Vec<T> {
        let mut out = Vec::new();
        loop {
            match item(self, cur) {
                Some(x) => out.push(x),
                None => {
                    cur.skip_all();
                    break;
                }
            }
            if cur.at_end() {
                break;
            }
            if !self.expect_punct(cur, Punct::Comma, "`,`") {
                cur.skip_all();
                break;
            }
        }
        out
    }

    /// `a, b, c` (at least one name) up to the end of the terms.
    pub(super) fn name_list(&mut self, cur: &mut TermCursor, what: &str) -> Vec<(String, Span)> {
        self.comma_list(cur, |l, cur| {
            l.expect_ident(cur, what).map(|(n, sp)| (n.to_string(), sp))
        })
    }

    /// `"a", "b"` (at least one string). Identifiers get a fix that quotes them.
    pub(super) fn string_list(&mut self, cur: &mut TermCursor, what: &str) -> Vec<String> {
        self.comma_list(cur, |l, cur| match cur.peek() {
            Some(t) if t.string().is_some() => {
                cur.next();
                t.string().map(str::to_string)
            }
            Some(t) if t.ident().is_some() => {
                let word = t.ident().expect("checked");
                let d = Diagnostic::new(
                    Code::NsvMalformed,
                    format!("expected {what} in quotes, found `{word}`"),
                )
                .at(l.source, t.span.clone(), "phrases are strings")
                .with_fix(l.source, t.span.clone(), escape(word), "quote it");
                l.push(d);
                cur.next();
                Some(word.to_string())
            }
            _ => {
                l.expected(cur, what);
                None
            }
        })
    }

    /// `attr white, "light blue"`: names or strings.
    pub(super) fn attrs(&mut self, c: &Statement) -> Vec<String> {
        let mut cur = TermCursor::new(c);
        self.comma_list(&mut cur, |l, cur| match cur.peek() {
            Some(t) if t.ident().is_some() || t.string().is_some() => {
                cur.next();
                t.ident().or(t.string()).map(str::to_string)
            }
            _ => {
                l.expected(cur, "an attribute");
                None
            }
        })
    }
}

pub(super) fn same_frame(a: &FrameDecl, b: &FrameDecl) -> bool {
    a.op == b.op
        && a.alternatives == b.alternatives
        && a.verb == b.verb
        && a.items.len() == b.items.len()
        && a.items.iter().zip(&b.items).all(|(x, y)| x.0 == y.0)
}

/// `E0805`: predicate `p` applied to `got` arguments at `span`.
pub(super) fn arity_error(
    source: SourceId,
    p: &PredicateDecl,
    got: usize,
    span: Span,
) -> Diagnostic {
    let (pred, expected) = (&p.name, p.params.len());
    let plural = |n: usize| if n == 1 { "argument" } else { "arguments" };
    Diagnostic::new(
        Code::NsvArity,
        format!(
            "`{pred}` takes {expected} {}, but {got} {} given",
            plural(expected),
            if got == 1 { "is" } else { "are" }
        ),
    )
    .at(source, span, format!("given {got} {}", plural(got)))
    .with_note(format!("`{}`", print::predicate_signature(p)))
}
