//! The walk over a problem: `(define ...)` and what lies outside it (a `)` too many that
//! closes the problem early is one `E0602`, and the sections after it are still read), the
//! `(problem NAME)`, each section in any order (unknown ones skipped with `W0601`,
//! duplicates warned with `W0607` and both used), the sections a task needs (`E0603`,
//! `W0605` for a missing `:language`), then the checks that need every declaration.

use super::importer::{first_char_len, Atoms, DiagMut, Importer, RawRegion, SECTIONS};
use crate::diag::suggest::did_you_mean;
use crate::diag::{Code, Span};
use crate::scene::model::EntityKind;
use crate::scene::sexpr::SExpr;

/// What the sections declared that is checked once all of them are read.
#[derive(Default)]
struct Found {
    regions: Vec<RawRegion>,
    init: Atoms,
    goal: Atoms,
    goal_seen: bool,
}

impl Importer<'_> {
    /// Import the problem among `exprs` (the file's top-level expressions).
    pub(super) fn run(&mut self, exprs: &[SExpr]) {
        let Some((define, late)) = self.find_define(exprs) else {
            return;
        };
        let items = define.list().unwrap_or(&[]);
        let rest = self.problem_name(items);
        let mut found = Found::default();
        for sec in rest.iter().chain(late.iter().copied()) {
            self.section(sec, &mut found);
        }
        self.missing_sections(items[0].span(), found.goal_seen);
        self.check_entities();
        self.regions(found.regions);
        self.scene_atoms(found.init, found.goal);
        self.interest();
    }

    /// The `(define ...)` expression, and the sections that follow its closing `)` (a `)`
    /// too many closed it early). Anything else outside it is `E0602`.
    fn find_define<'e>(&mut self, exprs: &'e [SExpr]) -> Option<(&'e SExpr, Vec<&'e SExpr>)> {
        let mut define: Option<&'e SExpr> = None;
        // Sections that follow the problem's closing `)`: a `)` too many closed it early.
        let mut late: Vec<&'e SExpr> = Vec::new();
        for e in exprs {
            if define.is_none() && e.head().is_some_and(|h| h.eq_ignore_ascii_case("define")) {
                define = Some(e);
            } else if let (Some(d), Some(h)) = (define, e.head()) {
                if SECTIONS.contains(&h.to_ascii_lowercase().as_str()) {
                    if late.is_empty() {
                        let close = d.span().end.saturating_sub(1)..d.span().end;
                        self.err(
                            Code::BddlUnexpectedParen,
                            close,
                            "the problem is closed before its last sections",
                            "this `)` ends the problem",
                        )
                        .add_label(
                            e.span().start..e.span().start + 1 + h.len(),
                            "this section comes after it",
                        )
                        .set_help("remove the `)` that closes the problem early")
                        .add_note("the later sections are read as part of the problem");
                    }
                    late.push(e);
                } else {
                    self.err(
                        Code::BddlNotProblem,
                        e.span(),
                        "content outside `(define ...)`",
                        "this is after the problem",
                    )
                    .set_help("a BDDL file holds exactly one `(define (problem NAME) ...)`");
                }
            } else {
                let what = if define.is_some() {
                    "after the problem"
                } else {
                    "before the problem"
                };
                self.err(
                    Code::BddlNotProblem,
                    e.span(),
                    "content outside `(define ...)`",
                    format!("this is {what}"),
                )
                .set_help("a BDDL file holds exactly one `(define (problem NAME) ...)`");
            }
        }
        let Some(define) = define else {
            let span = 0..self.text.len().min(first_char_len(self.text));
            self.err(
                Code::BddlNotProblem,
                span,
                "this is not a BDDL problem",
                "expected `(define (problem NAME) ...)`",
            );
            return None;
        };
        Some((define, late))
    }

    /// `(problem NAME)` at the head of the problem; the items after it.
    fn problem_name<'e>(&mut self, items: &'e [SExpr]) -> &'e [SExpr] {
        let mut rest = &items[1..];
        match rest.first() {
            Some(p) if p.head().is_some_and(|h| h.eq_ignore_ascii_case("problem")) => {
                match p.list().and_then(|l| l.get(1)).and_then(SExpr::atom) {
                    Some(name) => self.scene.problem = Some(name.to_string()),
                    None => {
                        self.err(
                            Code::BddlMalformed,
                            p.span(),
                            "`(problem ...)` has no name",
                            "expected `(problem NAME)`",
                        );
                    }
                }
                rest = &rest[1..];
            }
            _ => {
                let at = items[0].span();
                self.err(
                    Code::BddlNotProblem,
                    at,
                    "the problem has no `(problem NAME)`",
                    "expected `(problem NAME)` after this",
                );
            }
        }
        rest
    }

    /// One section of the problem.
    fn section(&mut self, sec: &SExpr, found: &mut Found) {
        let Some(head) = sec.head() else {
            self.err(
                Code::BddlMalformed,
                sec.span(),
                "expected a section such as `(:objects ...)`",
                "not a section",
            );
            return;
        };
        let key = head.to_ascii_lowercase();
        let head_span = sec.list().expect("has a head")[0].span();
        let body = &sec.list().expect("has a head")[1..];
        if !SECTIONS.contains(&key.as_str()) {
            let hint = did_you_mean(&key, SECTIONS);
            let d = self.err(
                Code::BddlUnknownSection,
                head_span,
                format!("unknown section `{head}`"),
                "skipped",
            );
            if let Some(h) = hint {
                d.help = Some(format!("did you mean `{h}`?"));
            }
            return;
        }
        if let Some(prev) = self.seen.get(&key).cloned() {
            if key != ":language" && key != ":domain" {
                self.err(
                    Code::BddlDuplicateSection,
                    head_span.clone(),
                    format!("section `{head}` appears twice"),
                    "second occurrence",
                )
                .add_label(prev, "first occurrence")
                .notes
                .push("the entries of both are used".into());
            }
        }
        self.seen.insert(key.clone(), head_span.clone());
        match key.as_str() {
            ":domain" => {}
            ":language" => self.language(sec, body),
            ":regions" => {
                for r in body {
                    if let Some(r) = self.region(r) {
                        found.regions.push(r);
                    }
                }
            }
            ":fixtures" => self.entities(body, EntityKind::Fixture, sec.span()),
            ":objects" => self.entities(body, EntityKind::Object, sec.span()),
            ":obj_of_interest" => {
                for o in body {
                    match o.atom() {
                        Some(a) => self.interest.push((a.to_string(), o.span())),
                        None => {
                            self.err(
                                Code::BddlMalformed,
                                o.span(),
                                "expected a name",
                                "not a name",
                            );
                        }
                    }
                }
                // Checked after the declarations are known (the order of sections is free).
            }
            ":init" => {
                for a in body {
                    if let Some(at) = self.init_atom(a) {
                        found.init.push(at);
                    }
                }
            }
            ":goal" => {
                found.goal_seen = true;
                self.goal(sec, body, &mut found.goal);
            }
            _ => unreachable!("filtered by SECTIONS"),
        }
    }

    /// The sections every task needs, and the instruction.
    fn missing_sections(&mut self, define_head: Span, goal_seen: bool) {
        for (key, required) in [
            (":objects", true),
            (":init", true),
            (":goal", true),
            (":language", false),
        ] {
            if self.seen.contains_key(key) || (key == ":goal" && goal_seen) {
                continue;
            }
            if required {
                self.err(
                    Code::BddlMissingSection,
                    define_head.clone(),
                    format!("the problem has no `({key} ...)` section"),
                    "in this problem",
                )
                .set_help(format!("add `({key} ...)`"));
            } else {
                self.err(
                    Code::BddlNoLanguage,
                    define_head.clone(),
                    "the task has no `(:language ...)` instruction",
                    "in this problem",
                )
                .set_help("add `(:language put the mug on the plate)` to say what the task is");
            }
        }
    }

    pub(super) fn language(&mut self, sec: &SExpr, body: &[SExpr]) {
        if body.is_empty() {
            self.err(
                Code::BddlNoLanguage,
                sec.span(),
                "`(:language)` is empty",
                "no instruction here",
            );
            return;
        }
        let start = body[0].span().start;
        let end = body[body.len() - 1].span().end;
        let text: Vec<&str> = self.text[start..end].split_whitespace().collect();
        self.scene.language = Some(text.join(" "));
        self.scene.language_span = Some(start..end);
    }

    pub(super) fn interest(&mut self) {
        for (o, span) in std::mem::take(&mut self.interest) {
            if self.scene.has_name(&o) {
                self.scene.obj_of_interest.push(o);
            } else {
                let hint = did_you_mean(&o, self.all_names().iter().map(String::as_str));
                let d = self.err(
                    Code::BddlUndeclaredInterest,
                    span,
                    format!("object of interest `{o}` is not declared"),
                    "unknown name (dropped)",
                );
                if let Some(h) = hint {
                    d.help = Some(format!("did you mean `{h}`?"));
                }
            }
        }
    }
}
