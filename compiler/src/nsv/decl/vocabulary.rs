//! Lowering the vocabulary statements other than primitives: `type`, `predicate`,
//! `category` (with its `region`s), and the lexicon (`verb`, `relation`, `particle`,
//! `word`, `filler`, `frame`; frames stay unresolved [`FrameDecl`]s until
//! `Vocabulary::extend`).

use super::cursor::TermCursor;
use super::lowering::{same_frame, site, Lowering};
use super::model::{FrameDecl, UseKind, CATEGORY_KEYWORDS, REGION_KEYWORDS};
use crate::diag::{Code, Diagnostic, Span};
use crate::nsv::syntax::{span_of, split_commas, Punct, Statement, Term, TermKind};
use crate::vocab::{Category, CategoryKind, PredicateDecl, RegionDecl, TypeDecl, WordClass};

impl Lowering {
    pub(super) fn type_decl(&mut self, s: &Statement) {
        self.no_block(s);
        let mut cur = TermCursor::new(s);
        let Some((name, span)) = self.expect_ident(&mut cur, "the type's name") else {
            return;
        };
        let mut supertypes = Vec::new();
        if cur.eat(Punct::Colon) {
            for (n, sp) in self.name_list(&mut cur, "a supertype") {
                self.use_(UseKind::Type, &n, &sp);
                supertypes.push(n);
            }
        }
        self.expect_end(&cur, "the type declaration");
        if let Some(prev) = self.m.types.iter().find(|t| t.name == name) {
            let first = prev.site.span.clone();
            self.duplicate("type", name, &span, &first);
            return;
        }
        self.m.types.push(TypeDecl {
            name: name.to_string(),
            supertypes,
            doc: s.doc(),
            site: site(self.source, &span),
        });
    }

    pub(super) fn predicate(&mut self, s: &Statement) {
        self.no_block(s);
        let mut cur = TermCursor::new(s);
        let Some(t) = cur.next() else {
            self.expected(&cur, "`Name(Type, ...)`");
            return;
        };
        let TermKind::Call { name, args, .. } = &t.kind else {
            let msg = format!("expected `Name(Type, ...)`, found {}", t.describe());
            self.err(
                Code::NsvMalformed,
                msg,
                t.span.clone(),
                "a predicate is declared like `On(Thing, Thing)`",
            );
            return;
        };
        let mut params = Vec::new();
        let mut keywords = Vec::new();
        for item in split_commas(args) {
            match item {
                [Term {
                    kind: TermKind::Ident(ty),
                    span,
                }] => {
                    self.use_(UseKind::Type, ty, span);
                    params.push(ty.clone());
                    keywords.push(None);
                }
                [Term {
                    kind:
                        TermKind::Call {
                            name: k,
                            args: words,
                            ..
                        },
                    ..
                }] if k.name == "keyword" => {
                    let mut c = TermCursor::over(words, k.span.clone());
                    let ws = self.name_list(&mut c, "a keyword");
                    params.push("keyword".to_string());
                    keywords.push(Some(ws.into_iter().map(|(w, _)| w).collect()));
                }
                _ => {
                    let span = span_of(item).unwrap_or(t.span.clone());
                    self.err(
                        Code::NsvMalformed,
                        "expected a type or `keyword(word, ...)`",
                        span,
                        "a predicate parameter is a type name",
                    );
                }
            }
        }
        self.expect_end(&cur, "the predicate declaration");
        if let Some(prev) = self.m.predicates.iter().find(|p| p.name == name.name) {
            let first = prev.site.span.clone();
            self.duplicate("predicate", &name.name, &name.span, &first);
            return;
        }
        self.m.predicates.push(PredicateDecl {
            name: name.name.clone(),
            params,
            keywords,
            doc: s.doc(),
            site: site(self.source, &name.span),
        });
    }
    pub(super) fn category(&mut self, s: &Statement) {
        let mut cur = TermCursor::new(s);
        let Some((name, span)) = self.expect_ident(&mut cur, "the category's name") else {
            return;
        };
        let mut types = Vec::new();
        if self.expect_punct(&mut cur, Punct::Colon, "`:` and the category's types") {
            for (n, sp) in self.name_list(&mut cur, "a type") {
                self.use_(UseKind::Type, &n, &sp);
                types.push(n);
            }
        }
        self.expect_end(&cur, "the category's types");
        let kind = if types.iter().any(|t| t == "Fixture") {
            CategoryKind::Fixture
        } else {
            CategoryKind::Object
        };
        let mut cat = Category {
            name: name.to_string(),
            kind,
            types,
            nouns: Vec::new(),
            attrs: Vec::new(),
            regions: Vec::new(),
            drives: Vec::new(),
            doc: s.doc(),
            site: site(self.source, &span),
        };
        for c in s.children() {
            match c.head.name.as_str() {
                "noun" | "attr" => self.nouns_or_attrs(c, &mut cat.nouns, &mut cat.attrs),
                "drives" => {
                    self.no_block(c);
                    let mut cur = TermCursor::new(c);
                    for (n, sp) in self.name_list(&mut cur, "a category") {
                        self.use_(UseKind::AnyCategory, &n, &sp);
                        cat.drives.push(n);
                    }
                }
                "region" => {
                    if let Some(r) = self.category_region(c) {
                        if let Some(prev) = cat.regions.iter().find(|p| p.name == r.name) {
                            let first = prev.site.span.clone();
                            self.duplicate("region", &r.name, &r.site.span, &first);
                        } else {
                            cat.regions.push(r);
                        }
                    }
                }
                _ => self.unknown_keyword(c, CATEGORY_KEYWORDS, "in a category"),
            }
        }
        if let Some(prev) = self.m.categories.iter().find(|c| c.name == cat.name) {
            let first = prev.site.span.clone();
            self.duplicate("category", name, &span, &first);
            return;
        }
        self.m.categories.push(cat);
    }
    /// `noun "phrase", ...` or `attr word, ...` in a category or one of its regions.
    fn nouns_or_attrs(&mut self, c: &Statement, nouns: &mut Vec<String>, attrs: &mut Vec<String>) {
        self.no_block(c);
        if c.head.name == "noun" {
            let mut cur = TermCursor::new(c);
            nouns.extend(self.string_list(&mut cur, "a noun phrase"));
        } else {
            attrs.extend(self.attrs(c));
        }
    }

    pub(super) fn category_region(&mut self, s: &Statement) -> Option<RegionDecl> {
        let mut cur = TermCursor::new(s);
        let (name, span) = self.expect_ident(&mut cur, "the region's name")?;
        let mut types = Vec::new();
        if self.expect_punct(&mut cur, Punct::Colon, "`:` and the region's types") {
            for (n, sp) in self.name_list(&mut cur, "a type") {
                self.use_(UseKind::Type, &n, &sp);
                types.push(n);
            }
        }
        self.expect_end(&cur, "the region's types");
        let mut r = RegionDecl {
            name: name.to_string(),
            types,
            nouns: Vec::new(),
            attrs: Vec::new(),
            joint: None,
            default_for: Vec::new(),
            relations: Vec::new(),
            site: site(self.source, &span),
        };
        for c in s.children() {
            match c.head.name.as_str() {
                "noun" | "attr" => self.nouns_or_attrs(c, &mut r.nouns, &mut r.attrs),
                "joint" => {
                    self.no_block(c);
                    let mut cur = TermCursor::new(c);
                    if let Some((j, jsp)) = self.expect_ident(&mut cur, "the joint's name") {
                        if r.joint.is_some() {
                            self.err(
                                Code::NsvMalformed,
                                "a region rides on one joint",
                                jsp,
                                "second `joint`",
                            );
                        } else {
                            r.joint = Some(j.to_string());
                        }
                    }
                    self.expect_end(&cur, "the joint's name");
                }
                "default" => {
                    self.no_block(c);
                    let mut cur = TermCursor::new(c);
                    for (t, tsp) in self.name_list(&mut cur, "a type") {
                        self.use_(UseKind::Type, &t, &tsp);
                        if !r.types.contains(&t) {
                            let msg = format!(
                                "`default {t}`: the region `{}` does not have type `{t}`",
                                r.name
                            );
                            let d = Diagnostic::new(Code::NsvMalformed, msg)
                                .at(self.source, tsp, "not one of the region's types")
                                .with_help(format!(
                                    "the region's types are: {}",
                                    r.types.join(", ")
                                ));
                            self.push(d);
                        } else if !r.default_for.contains(&t) {
                            r.default_for.push(t);
                        }
                    }
                }
                "relation" => {
                    self.no_block(c);
                    let mut cur = TermCursor::new(c);
                    for (rel, _) in self.name_list(&mut cur, "a relation class") {
                        if !r.relations.contains(&rel) {
                            r.relations.push(rel);
                        }
                    }
                }
                _ => self.unknown_keyword(c, REGION_KEYWORDS, "in a region"),
            }
        }
        Some(r)
    }
    pub(super) fn word_class(&mut self, s: &Statement) {
        self.no_block(s);
        let mut cur = TermCursor::new(s);
        let Some((class, span)) = self.expect_ident(&mut cur, "the word class") else {
            return;
        };
        if !self.expect_punct(&mut cur, Punct::Eq, "`=` and the phrases of the class") {
            return;
        }
        let phrases = self.string_list(&mut cur, "a phrase");
        let list = match s.head.name.as_str() {
            "verb" => &mut self.m.lexicon.verbs,
            "relation" => &mut self.m.lexicon.relations,
            "particle" => &mut self.m.lexicon.particles,
            _ => &mut self.m.lexicon.words,
        };
        if let Some(prev) = list.iter().find(|w| w.class == class) {
            let first = prev.site.span.clone();
            let what = format!("{} class", s.head.name);
            self.duplicate(&what, class, &span, &first);
            return;
        }
        list.push(WordClass {
            class: class.to_string(),
            phrases,
            site: site(self.source, &span),
        });
    }

    pub(super) fn filler(&mut self, s: &Statement) {
        self.no_block(s);
        let mut cur = TermCursor::new(s);
        for p in self.string_list(&mut cur, "a filler phrase") {
            if !self.m.lexicon.fillers.contains(&p) {
                self.m.lexicon.fillers.push(p);
            }
        }
    }

    pub(super) fn frame(&mut self, s: &Statement) {
        self.no_block(s);
        let mut cur = TermCursor::new(s);
        let Some((op, op_span)) = self.expect_ident(&mut cur, "the primitive the frame selects")
        else {
            return;
        };
        // `frame turn_on | turn_off = press object`: the state decides between them.
        let mut alternatives: Vec<(String, Span)> = Vec::new();
        while cur.peek().is_some_and(|t| t.is_punct(Punct::Pipe)) {
            cur.next();
            match self.expect_ident(&mut cur, "another primitive the frame may select") {
                Some((alt, alt_span)) => alternatives.push((alt.to_string(), alt_span.clone())),
                None => return,
            }
        }
        if !self.expect_punct(
            &mut cur,
            Punct::Eq,
            "`=`, the verb class and the frame's items",
        ) {
            return;
        }
        let Some((verb, verb_span)) = self.expect_ident(&mut cur, "a verb class") else {
            return;
        };
        self.use_(UseKind::Primitive, op, &op_span);
        for (alt, alt_span) in &alternatives {
            self.use_(UseKind::Primitive, alt, alt_span);
        }
        self.use_(UseKind::VerbClass, verb, &verb_span);
        let mut items = Vec::new();
        while let Some(t) = cur.peek() {
            match t.ident() {
                Some(item) => {
                    // Every item must be a parameter (or word class) of each alternative.
                    for o in std::iter::once(op).chain(alternatives.iter().map(|(a, _)| a.as_str()))
                    {
                        self.use_(UseKind::FrameItem { op: o.to_string() }, item, &t.span);
                    }
                    items.push((item.to_string(), t.span.clone()));
                    cur.next();
                }
                None => {
                    self.expected(&cur, "a parameter or a word class");
                    break;
                }
            }
        }
        let decl = FrameDecl {
            op: op.to_string(),
            op_span: op_span.clone(),
            alternatives: alternatives.into_iter().map(|(a, _)| a).collect(),
            verb: verb.to_string(),
            verb_span,
            items,
            site: site(self.source, &op_span),
        };
        if let Some(prev) = self.m.frames.iter().find(|f| same_frame(f, &decl)) {
            let first = prev.site.span.clone();
            self.duplicate("frame", op, &op_span, &first);
            return;
        }
        self.m.frames.push(decl);
    }
}
