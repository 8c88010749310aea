//! What the language server knows about one `.nsv` document: its diagnostics, and the
//! symbol under a cursor (for hover, go-to-definition) and what may be typed there
//! (completion). Positions here are byte offsets; the server converts.
//!
//! [`checks`] is the one place where a document's diagnostics are computed (the plan and
//! test checks of `nsvla_compiler::driver` are to be added there); [`analyze`] is its
//! text-in, diagnostics-out form.

use super::position::LineIndex;
use nsvla_compiler::diag::{Diagnostic, SourceId, Sources, Span};
use nsvla_compiler::nsv::decl::{self, Module, SceneImport, SceneRef, UseKind};
use nsvla_compiler::nsv::syntax::{File, Statement};
use nsvla_compiler::scene::{Entity, Region, Scene};
use nsvla_compiler::stdlib::{self, Stdlib};
use nsvla_compiler::vocab::{
    Category, DeclSite, Literal, Param, PredicateDecl, Primitive, Term, TypeDecl, Vocabulary,
    WordClass,
};
use std::fmt::Write as _;

/// The diagnostics of a document.
#[cfg_attr(not(test), allow(dead_code))]
pub fn analyze(text: &str) -> Vec<Diagnostic> {
    Analysis::new(text).diagnostics
}

/// The checks run on a parsed document, after its syntax errors: declarations (`E08xx`)
/// and every reference checked against stdlib. Extend here.
fn checks(_file: &File, module: &Module, _sources: &Sources) -> Vec<Diagnostic> {
    decl::check_against(module, &std().vocab)
}

/// One analysed document.
pub struct Analysis {
    pub text: String,
    /// stdlib's sources followed by this document (so labels into stdlib resolve).
    pub sources: Sources,
    /// This document's id in `sources`.
    pub source: SourceId,
    pub file: File,
    pub module: Module,
    pub diagnostics: Vec<Diagnostic>,
    pub index: LineIndex,
}

fn std() -> &'static Stdlib {
    stdlib::get()
}

impl Analysis {
    pub fn new(text: &str) -> Self {
        let mut sources = std().sources.clone();
        let source = sources.add("<document>", text);
        let (file, mut diagnostics) = nsvla_compiler::nsv::parse(text, source);
        let (module, d) = nsvla_compiler::nsv::lower(&file, source);
        diagnostics.extend(d);
        diagnostics.extend(checks(&file, &module, &sources));
        Analysis {
            text: text.to_string(),
            sources,
            source,
            file,
            module,
            diagnostics,
            index: LineIndex::new(text),
        }
    }
}

/// A thing a name in the document denotes.
#[derive(Clone, Debug)]
pub enum Symbol<'a> {
    Type(&'a TypeDecl),
    Predicate(&'a PredicateDecl),
    Primitive(&'a Primitive),
    Param(&'a Primitive, &'a Param),
    Category(&'a Category),
    WordClass(&'static str, &'a WordClass),
    /// A closed-class word: (the word, what it belongs to).
    Keyword(String, String),
    Entity(&'a Scene, &'a Entity),
    Region(&'a Scene, &'a Region),
    Scene(&'a Scene, &'a DeclSite),
    Import(&'a SceneImport),
    Plan(&'a decl::PlanDecl),
}

/// A symbol and the span of the name that refers to it.
pub struct Hit<'a> {
    pub symbol: Symbol<'a>,
    pub span: Span,
}

fn covers(span: &Span, offset: usize) -> bool {
    span.start <= offset && offset <= span.end
}

impl Analysis {
    fn vocab(&self) -> &'static Vocabulary {
        &std().vocab
    }
    fn type_decl(&self, n: &str) -> Option<&TypeDecl> {
        self.module
            .types
            .iter()
            .find(|t| t.name == n)
            .or_else(|| self.vocab().type_decl(n))
    }
    fn predicate(&self, n: &str) -> Option<&PredicateDecl> {
        self.module
            .predicates
            .iter()
            .chain(self.vocab().predicates.iter())
            .find(|p| p.name == n)
    }
    fn primitive(&self, n: &str) -> Option<&Primitive> {
        self.module
            .primitives
            .iter()
            .find(|p| p.name == n)
            .or_else(|| self.vocab().primitive(n))
    }
    fn category(&self, n: &str) -> Option<&Category> {
        self.module
            .categories
            .iter()
            .find(|c| c.name == n)
            .or_else(|| self.vocab().category(n))
    }
    fn word_class(&self, n: &str, verbs: bool) -> Option<Symbol<'_>> {
        let lexes = [&self.module.lexicon, &self.vocab().lexicon];
        for l in lexes {
            let lists: Vec<(&'static str, &Vec<WordClass>)> = if verbs {
                vec![("verb", &l.verbs)]
            } else {
                vec![
                    ("relation", &l.relations),
                    ("particle", &l.particles),
                    ("word", &l.words),
                ]
            };
            for (kind, list) in lists {
                if let Some(w) = list.iter().find(|w| w.class == n) {
                    return Some(Symbol::WordClass(kind, w));
                }
            }
        }
        None
    }
    fn scene_name(&self, scene: usize, n: &str) -> Option<Symbol<'_>> {
        let sc = self.module.scenes.get(scene)?;
        if let Some(e) = sc.entity(n) {
            return Some(Symbol::Entity(sc, e));
        }
        sc.region(n).map(|r| Symbol::Region(sc, r))
    }
    fn scene_by_name(&self, n: &str) -> Option<Symbol<'_>> {
        if let Some(i) = self.module.scenes.iter().position(|s| s.id == n) {
            return Some(Symbol::Scene(
                &self.module.scenes[i],
                &self.module.scene_sites[i],
            ));
        }
        self.module
            .imports
            .iter()
            .find(|i| i.id() == n)
            .map(Symbol::Import)
    }

    /// The symbol whose name is under `offset`, if any.
    pub fn symbol_at(&self, offset: usize) -> Option<Hit<'_>> {
        let m = &self.module;
        // References.
        for u in m.uses.iter().filter(|u| covers(&u.span, offset)) {
            let symbol = match &u.kind {
                UseKind::Type => self.type_decl(&u.name).map(Symbol::Type),
                UseKind::Predicate { .. } => self.predicate(&u.name).map(Symbol::Predicate),
                UseKind::Primitive => self.primitive(&u.name).map(Symbol::Primitive),
                UseKind::Category { .. } => self.category(&u.name).map(Symbol::Category),
                UseKind::VerbClass => self.word_class(&u.name, true),
                UseKind::FrameItem { op } => match self
                    .primitive(op)
                    .and_then(|p| p.param(&u.name).map(|q| (p, q)))
                {
                    Some((p, q)) => Some(Symbol::Param(p, q)),
                    None => self.word_class(&u.name, false),
                },
                UseKind::AtomArg { pred, .. } => Some(Symbol::Keyword(
                    u.name.clone(),
                    format!("predicate `{pred}`"),
                )),
                UseKind::SceneName { scene } => self.scene_name(*scene, &u.name),
                UseKind::Scene => self.scene_by_name(&u.name),
                UseKind::Plan => m.plans.iter().find(|p| p.name == u.name).map(Symbol::Plan),
            };
            if let Some(symbol) = symbol {
                return Some(Hit {
                    symbol,
                    span: u.span.clone(),
                });
            }
        }
        // Plan-step arguments: scene names, keywords, parameter names.
        let steps = m
            .plans
            .iter()
            .map(|p| (p.scene, &p.steps))
            .chain(m.tests.iter().flat_map(|t| {
                t.expects.iter().filter_map(move |e| match &e.kind {
                    decl::ExpectKind::Steps(s) => Some((t.scene, s)),
                    _ => None,
                })
            }));
        for (scene, steps) in steps {
            for step in steps.iter().filter(|s| covers(&s.span, offset)) {
                let prim = self.primitive(&step.op);
                for (i, a) in step.args.iter().enumerate() {
                    if let (Some((name, nsp)), Some(p)) = (&a.param, prim) {
                        if covers(nsp, offset) {
                            if let Some(q) = p.param(name) {
                                return Some(Hit {
                                    symbol: Symbol::Param(p, q),
                                    span: nsp.clone(),
                                });
                            }
                        }
                    }
                    if !covers(&a.value_span, offset) {
                        continue;
                    }
                    let param = prim.and_then(|p| match &a.param {
                        Some((n, _)) => p.param(n),
                        None => p.params.get(i),
                    });
                    if let Some(q) = param.filter(|q| q.keyword.is_some()) {
                        let of = format!("parameter `{}` of `{}`", q.name, step.op);
                        return Some(Hit {
                            symbol: Symbol::Keyword(a.value.clone(), of),
                            span: a.value_span.clone(),
                        });
                    }
                    if let Some(SceneRef::Inline(si)) = scene {
                        if let Some(symbol) = self.scene_name(si, &a.value) {
                            return Some(Hit {
                                symbol,
                                span: a.value_span.clone(),
                            });
                        }
                    }
                }
            }
        }
        // Declarations themselves.
        let here = |site: &DeclSite| site.source == Some(self.source) && covers(&site.span, offset);
        if let Some(t) = m.types.iter().find(|t| here(&t.site)) {
            return Some(Hit {
                symbol: Symbol::Type(t),
                span: t.site.span.clone(),
            });
        }
        if let Some(p) = m.predicates.iter().find(|p| here(&p.site)) {
            return Some(Hit {
                symbol: Symbol::Predicate(p),
                span: p.site.span.clone(),
            });
        }
        if let Some(p) = m.primitives.iter().find(|p| here(&p.site)) {
            return Some(Hit {
                symbol: Symbol::Primitive(p),
                span: p.site.span.clone(),
            });
        }
        if let Some(c) = m.categories.iter().find(|c| here(&c.site)) {
            return Some(Hit {
                symbol: Symbol::Category(c),
                span: c.site.span.clone(),
            });
        }
        for (kind, list) in [
            ("verb", &m.lexicon.verbs),
            ("relation", &m.lexicon.relations),
            ("particle", &m.lexicon.particles),
            ("word", &m.lexicon.words),
        ] {
            if let Some(w) = list.iter().find(|w| here(&w.site)) {
                return Some(Hit {
                    symbol: Symbol::WordClass(kind, w),
                    span: w.site.span.clone(),
                });
            }
        }
        if let Some(p) = m.plans.iter().find(|p| here(&p.site)) {
            return Some(Hit {
                symbol: Symbol::Plan(p),
                span: p.site.span.clone(),
            });
        }
        for (i, sc) in m.scenes.iter().enumerate() {
            if let Some(site) = m.scene_sites.get(i).filter(|s| here(s)) {
                return Some(Hit {
                    symbol: Symbol::Scene(sc, site),
                    span: site.span.clone(),
                });
            }
            for e in sc.entities() {
                if let Some(sp) = e.span.as_ref().filter(|sp| covers(sp, offset)) {
                    return Some(Hit {
                        symbol: Symbol::Entity(sc, e),
                        span: sp.clone(),
                    });
                }
            }
            for r in &sc.regions {
                if let Some(sp) = r.span.as_ref().filter(|sp| covers(sp, offset)) {
                    return Some(Hit {
                        symbol: Symbol::Region(sc, r),
                        span: sp.clone(),
                    });
                }
            }
        }
        for imp in &m.imports {
            if let Some(sp) = imp.name_span.as_ref().filter(|sp| covers(sp, offset)) {
                return Some(Hit {
                    symbol: Symbol::Import(imp),
                    span: sp.clone(),
                });
            }
        }
        None
    }

    /// Markdown for a hover on `symbol`.
    pub fn hover_text(&self, symbol: &Symbol) -> String {
        let mut out = String::new();
        let code = |out: &mut String, body: &str| {
            let _ = write!(out, "```nsv\n{body}\n```\n");
        };
        let doc = |out: &mut String, d: &Option<String>| {
            if let Some(d) = d {
                let _ = write!(out, "\n{d}\n");
            }
        };
        match symbol {
            Symbol::Type(t) => {
                let sup = if t.supertypes.is_empty() {
                    String::new()
                } else {
                    format!(": {}", t.supertypes.join(", "))
                };
                code(&mut out, &format!("type {}{sup}", t.name));
                doc(&mut out, &t.doc);
            }
            Symbol::Predicate(p) => {
                code(&mut out, &predicate_signature(p));
                doc(&mut out, &p.doc);
            }
            Symbol::Primitive(p) => {
                code(&mut out, &primitive_text(p));
                doc(&mut out, &p.doc);
            }
            Symbol::Param(p, q) => {
                code(&mut out, &param_text(q));
                let _ = writeln!(out, "\nparameter of `{}`", p.name);
                if !q.aliases.is_empty() {
                    let _ = writeln!(out, "\nalso accepted as: {}", q.aliases.join(", "));
                }
            }
            Symbol::Category(c) => {
                code(
                    &mut out,
                    &format!("category {}: {}", c.name, c.types.join(", ")),
                );
                doc(&mut out, &c.doc);
                self.category_details(c, &mut out);
            }
            Symbol::WordClass(kind, w) => {
                let phrases: Vec<String> = w.phrases.iter().map(|p| format!("{p:?}")).collect();
                code(
                    &mut out,
                    &format!("{kind} {} = {}", w.class, phrases.join(", ")),
                );
            }
            Symbol::Keyword(word, of) => {
                let _ = writeln!(out, "keyword `{word}` of {of}");
            }
            Symbol::Entity(sc, e) => {
                let kw = match e.kind {
                    nsvla_compiler::scene::EntityKind::Fixture => "fixture",
                    nsvla_compiler::scene::EntityKind::Object => "object",
                };
                code(&mut out, &format!("{kw} {}: {}", e.name, e.category));
                let _ = writeln!(out, "\nin scene `{}`", sc.id);
                match self.category(&e.category) {
                    Some(c) => {
                        let _ = writeln!(
                            out,
                            "\n**affordances:** {}",
                            self.affordances(&c.types).join(", ")
                        );
                        doc(&mut out, &c.doc);
                        self.category_details(c, &mut out);
                    }
                    None => {
                        let _ = writeln!(out, "\n(category `{}` is not declared)", e.category);
                    }
                }
                let regions: Vec<&str> = sc.regions_of(&e.name).map(|r| r.name.as_str()).collect();
                if !regions.is_empty() {
                    let _ = writeln!(out, "\n**regions:** {}", regions.join(", "));
                }
            }
            Symbol::Region(sc, r) => {
                let mut line = format!("region {} on {}", r.local, r.target);
                for rg in &r.ranges {
                    let _ = write!(line, " ({}, {}, {}, {})", rg[0], rg[1], rg[2], rg[3]);
                }
                code(&mut out, &line);
                let _ = writeln!(out, "\n`{}` in scene `{}`", r.name, sc.id);
                let decl = sc
                    .entity(&r.target)
                    .and_then(|e| self.category(&e.category))
                    .and_then(|c| c.region(&r.local));
                if let Some(d) = decl {
                    let _ = writeln!(
                        out,
                        "\n**affordances:** {}",
                        self.affordances(&d.types).join(", ")
                    );
                }
            }
            Symbol::Scene(sc, _) => {
                code(&mut out, &format!("scene {}", sc.id));
                let _ = writeln!(
                    out,
                    "\n{} fixtures, {} objects, {} regions",
                    sc.fixtures.len(),
                    sc.objects.len(),
                    sc.regions.len()
                );
                if let Some(l) = &sc.language {
                    let _ = writeln!(out, "\n> {l}");
                }
            }
            Symbol::Import(i) => {
                code(&mut out, &format!("scene {} = {:?}", i.id(), i.path));
                doc(&mut out, &i.doc);
            }
            Symbol::Plan(p) => {
                let mut body = format!("plan {} {{\n", p.name);
                for s in &p.steps {
                    let args: Vec<String> = s
                        .args
                        .iter()
                        .map(|a| match &a.param {
                            Some((n, _)) => format!("{n}: {}", a.value),
                            None => a.value.clone(),
                        })
                        .collect();
                    let _ = writeln!(body, "  {} {}", s.op, args.join(", "));
                }
                body.push('}');
                code(&mut out, &body);
                doc(&mut out, &p.doc);
            }
        }
        out
    }

    fn category_details(&self, c: &Category, out: &mut String) {
        if !c.nouns.is_empty() {
            let _ = writeln!(out, "\n**nouns:** {}", c.nouns.join(", "));
        }
        if !c.attrs.is_empty() {
            let _ = writeln!(out, "\n**attributes:** {}", c.attrs.join(", "));
        }
        for r in &c.regions {
            let _ = writeln!(out, "\n**region** `{}`: {}", r.name, r.types.join(", "));
        }
    }

    /// The types and all their supertypes, in order, without repeats.
    fn affordances(&self, types: &[String]) -> Vec<String> {
        let mut out: Vec<String> = Vec::new();
        let mut stack: Vec<String> = types.iter().rev().cloned().collect();
        while let Some(t) = stack.pop() {
            if out.contains(&t) {
                continue;
            }
            if let Some(d) = self.type_decl(&t) {
                stack.extend(d.supertypes.iter().rev().cloned());
            }
            out.push(t);
        }
        out
    }

    /// Where `symbol` is declared: (source id in `self.sources`, span).
    pub fn definition(&self, symbol: &Symbol) -> Option<(SourceId, Span)> {
        let site = |s: &DeclSite| s.source.map(|src| (src, s.span.clone()));
        match symbol {
            Symbol::Type(t) => site(&t.site),
            Symbol::Predicate(p) => site(&p.site),
            Symbol::Primitive(p) => site(&p.site),
            Symbol::Param(p, _) => site(&p.site),
            Symbol::Category(c) => site(&c.site),
            Symbol::WordClass(_, w) => site(&w.site),
            Symbol::Keyword(..) => None,
            Symbol::Entity(sc, e) => Some((sc.source?, e.span.clone()?)),
            Symbol::Region(sc, r) => Some((sc.source?, r.span.clone()?)),
            Symbol::Scene(_, s) => site(s),
            Symbol::Import(i) => Some((self.source, i.path_span.clone())),
            Symbol::Plan(p) => site(&p.site),
        }
    }

    /// The innermost statement whose block contains `offset` (the cursor is inside its
    /// braces), with its parent chain's heads.
    fn enclosing(&self, offset: usize) -> Vec<&Statement> {
        let mut chain = Vec::new();
        let mut list = &self.file.statements;
        'outer: loop {
            for s in list {
                if let Some(b) = &s.block {
                    let inside = offset > b.span.start && (offset < b.span.end || !b.closed);
                    if inside {
                        chain.push(s);
                        list = &b.statements;
                        continue 'outer;
                    }
                }
            }
            break;
        }
        chain
    }

    /// The inline scene in effect at `offset`: the scene whose block holds the cursor, else
    /// the last inline scene declared above it.
    fn scene_at(&self, offset: usize) -> Option<&Scene> {
        let m = &self.module;
        let mut best = None;
        for (i, site) in m.scene_sites.iter().enumerate() {
            if site.span.start <= offset {
                best = Some(&m.scenes[i]);
            }
        }
        best
    }

    /// Completion items at `offset`.
    pub fn completions(&self, offset: usize) -> Vec<Completion> {
        let offset = floor_boundary(&self.text, offset);
        let before = &self.text[..offset];
        let line_start = before.rfind('\n').map(|i| i + 1).unwrap_or(0);
        let word_start = before
            .char_indices()
            .rev()
            .take_while(|(_, c)| c.is_ascii_alphanumeric() || *c == '_')
            .last()
            .map(|(i, _)| i)
            .unwrap_or(offset);
        let at_head = self.text[line_start..word_start].trim().is_empty();
        let chain = self.enclosing(offset);
        let heads: Vec<&str> = chain.iter().map(|s| s.head.name.as_str()).collect();
        let mut out = Vec::new();
        let keywords = |ks: &[&str], out: &mut Vec<Completion>| {
            for k in ks {
                out.push(Completion {
                    label: k.to_string(),
                    kind: CompletionKind::Keyword,
                    detail: None,
                    doc: None,
                });
            }
        };
        let in_steps = matches!(heads.last(), Some(&"plan") | Some(&"expect"));
        if at_head && !in_steps {
            match heads.as_slice() {
                [] => keywords(decl::TOP_KEYWORDS, &mut out),
                [.., "region"] if heads.len() >= 2 && heads[heads.len() - 2] == "category" => {
                    keywords(decl::REGION_KEYWORDS, &mut out)
                }
                [.., "primitive"] => keywords(decl::PRIMITIVE_KEYWORDS, &mut out),
                [.., "category"] => keywords(decl::CATEGORY_KEYWORDS, &mut out),
                [.., "scene"] => keywords(decl::SCENE_KEYWORDS, &mut out),
                [.., "test"] => keywords(decl::TEST_KEYWORDS, &mut out),
                _ => {}
            }
            return out;
        }
        // Primitive names (the heads of plan steps, and words anywhere else).
        let prims = self
            .module
            .primitives
            .iter()
            .chain(self.vocab().primitives.iter());
        for p in prims {
            if out.iter().any(|c: &Completion| c.label == p.name) {
                continue;
            }
            out.push(Completion {
                label: p.name.clone(),
                kind: CompletionKind::Primitive,
                detail: Some(primitive_signature(p)),
                doc: p.doc.clone(),
            });
        }
        if in_steps && at_head {
            return out;
        }
        if let Some(sc) = self.scene_at(offset) {
            for e in sc.entities() {
                out.push(Completion {
                    label: e.name.clone(),
                    kind: CompletionKind::SceneObject,
                    detail: Some(format!("{}: {}", e.name, e.category)),
                    doc: None,
                });
            }
            for r in &sc.regions {
                out.push(Completion {
                    label: r.name.clone(),
                    kind: CompletionKind::SceneObject,
                    detail: Some(format!("region {} on {}", r.local, r.target)),
                    doc: None,
                });
            }
        }
        if !in_steps {
            for t in self.module.types.iter().chain(self.vocab().types.iter()) {
                out.push(Completion {
                    label: t.name.clone(),
                    kind: CompletionKind::Type,
                    detail: None,
                    doc: t.doc.clone(),
                });
            }
            for p in self
                .module
                .predicates
                .iter()
                .chain(self.vocab().predicates.iter())
            {
                out.push(Completion {
                    label: p.name.clone(),
                    kind: CompletionKind::Predicate,
                    detail: Some(predicate_signature(p)),
                    doc: p.doc.clone(),
                });
            }
            for c in self
                .module
                .categories
                .iter()
                .chain(self.vocab().categories.iter())
            {
                out.push(Completion {
                    label: c.name.clone(),
                    kind: CompletionKind::Category,
                    detail: Some(format!("category {}: {}", c.name, c.types.join(", "))),
                    doc: c.doc.clone(),
                });
            }
        }
        let mut seen = std::collections::BTreeSet::new();
        out.retain(|c| seen.insert((c.label.clone(), c.kind as u8)));
        out
    }
}

fn floor_boundary(text: &str, offset: usize) -> usize {
    let mut o = offset.min(text.len());
    while !text.is_char_boundary(o) {
        o -= 1;
    }
    o
}

#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum CompletionKind {
    Keyword,
    Primitive,
    SceneObject,
    Type,
    Predicate,
    Category,
}

#[derive(Clone, Debug)]
pub struct Completion {
    pub label: String,
    pub kind: CompletionKind,
    pub detail: Option<String>,
    pub doc: Option<String>,
}

fn param_text(q: &Param) -> String {
    match &q.keyword {
        Some(ws) => format!("{}: keyword({})", q.name, ws.join(", ")),
        None => format!("{}: {}", q.name, q.types.join(" | ")),
    }
}

pub fn primitive_signature(p: &Primitive) -> String {
    let params: Vec<String> = p.params.iter().map(param_text).collect();
    format!("{}({})", p.name, params.join(", "))
}

pub fn predicate_signature(p: &PredicateDecl) -> String {
    let params: Vec<String> = p
        .params
        .iter()
        .enumerate()
        .map(|(i, t)| match p.keywords.get(i).cloned().flatten() {
            Some(ws) => format!("keyword({})", ws.join(", ")),
            None => t.clone(),
        })
        .collect();
    format!("predicate {}({})", p.name, params.join(", "))
}

fn literal_text(l: &Literal) -> String {
    let args: Vec<String> = l
        .args
        .iter()
        .map(|t| match t {
            Term::Param(p) => p.clone(),
            Term::Const(c) => c.clone(),
            Term::Wildcard => "_".into(),
        })
        .collect();
    format!(
        "{}{}({})",
        if l.negated { "!" } else { "" },
        l.pred,
        args.join(", ")
    )
}

/// A primitive as `.nsv` text (its declaration without doc comments).
pub fn primitive_text(p: &Primitive) -> String {
    let mut out = format!("primitive {}", primitive_signature(p));
    let mut body = String::new();
    for q in p.params.iter().filter(|q| !q.aliases.is_empty()) {
        let _ = writeln!(body, "  alias {} = {}", q.name, q.aliases.join(", "));
    }
    for c in &p.pre {
        let _ = write!(body, "  pre {}", literal_text(&c.literal));
        if let Some((param, ty)) = &c.when {
            let _ = write!(body, " when {param}: {ty}");
        }
        if let Some(h) = &c.hint {
            let _ = write!(body, " hint {h:?}");
        }
        body.push('\n');
    }
    for (kw, lits) in [("eff", &p.effects), ("goal", &p.goal)] {
        if !lits.is_empty() {
            let _ = writeln!(
                body,
                "  {kw} {}",
                lits.iter().map(literal_text).collect::<Vec<_>>().join(", ")
            );
        }
    }
    if !body.is_empty() {
        let _ = write!(out, " {{\n{body}}}");
    }
    out
}

#[cfg(test)]
mod tests {
    use super::*;

    const DOC: &str = concat!(
        "category mug: Graspable {\n  noun \"mug\"\n}\n",
        "category table: Fixture, Surface\n",
        "scene kitchen {\n  fixture main_table: table\n  object mug_1: mug\n",
        "  region plate_region on main_table ranges (0, 0, 1, 1)\n",
        "  init On(mug_1, main_table_plate_region)\n}\n",
        "plan p {\n  pick mug_1\n  place_on mug_1 main_table_plate_region\n  rotate mug_1 left\n}\n",
        "test \"t\" {\n  check p\n  expect valid\n}\n",
    );

    fn at(a: &Analysis, needle: &str, nth: usize) -> usize {
        a.text
            .match_indices(needle)
            .nth(nth)
            .map(|(i, _)| i + 1)
            .unwrap_or_else(|| panic!("{needle}"))
    }

    #[test]
    fn analyze_is_clean_on_a_valid_document() {
        assert!(analyze(DOC).is_empty(), "{:#?}", analyze(DOC));
    }

    #[test]
    fn hover_on_primitives_entities_and_plans() {
        let a = Analysis::new(DOC);
        let h = a.symbol_at(at(&a, "place_on", 0)).unwrap();
        assert!(matches!(h.symbol, Symbol::Primitive(p) if p.name == "place_on"));
        let text = a.hover_text(&h.symbol);
        assert!(
            text.contains("primitive place_on(object: Graspable, support: Surface)"),
            "{text}"
        );
        assert!(
            text.contains("pre Holding(object) hint \"pick it up first\""),
            "{text}"
        );
        assert!(text.contains("Put the held object on a surface."), "{text}");

        let h = a.symbol_at(at(&a, "mug_1", 2)).unwrap(); // in `pick mug_1`
        let text = a.hover_text(&h.symbol);
        assert!(
            text.contains("object mug_1: mug") && text.contains("Graspable, Thing, Pushable"),
            "{text}"
        );

        let h = a.symbol_at(at(&a, "left", 0)).unwrap();
        assert!(matches!(h.symbol, Symbol::Keyword(ref w, _) if w == "left"));

        let h = a.symbol_at(at(&a, "check p", 0) + 6).unwrap();
        assert!(matches!(h.symbol, Symbol::Plan(p) if p.name == "p"));
        assert!(a
            .hover_text(&h.symbol)
            .contains("place_on mug_1, main_table_plate_region"));

        let h = a.symbol_at(at(&a, "main_table_plate_region", 1)).unwrap();
        assert!(matches!(h.symbol, Symbol::Region(_, r) if r.local == "plate_region"));
        let h = a.symbol_at(at(&a, "Graspable", 0)).unwrap();
        assert!(a.hover_text(&h.symbol).contains("The gripper can hold it"));
    }

    #[test]
    fn definitions_in_the_document_and_in_stdlib() {
        let a = Analysis::new(DOC);
        let h = a.symbol_at(at(&a, "mug_1", 2)).unwrap();
        let (src, span) = a.definition(&h.symbol).unwrap();
        assert_eq!(src, a.source);
        assert_eq!(&DOC[span.clone()], "mug_1");
        assert_eq!(span.start, DOC.find("mug_1").unwrap());
        let h = a.symbol_at(at(&a, "pick", 0)).unwrap();
        let (src, span) = a.definition(&h.symbol).unwrap();
        assert_ne!(src, a.source);
        assert_eq!(&a.sources.text(src)[span], "pick");
    }

    #[test]
    fn completion_by_context() {
        let a = Analysis::new(DOC);
        let labels = |o: usize| {
            a.completions(o)
                .into_iter()
                .map(|c| c.label)
                .collect::<Vec<_>>()
        };
        // At the head of a plan step: primitives only.
        let in_plan = at(&a, "  pick mug_1", 0) + 1;
        let l = labels(in_plan);
        assert!(
            l.contains(&"place_on".to_string()) && !l.contains(&"mug_1".to_string()),
            "{l:?}"
        );
        // After a step's op: scene objects too.
        let l = labels(at(&a, "pick mug_1", 0) + 5);
        assert!(
            l.contains(&"mug_1".to_string()) && l.contains(&"main_table_plate_region".to_string()),
            "{l:?}"
        );
        // Top level and inside a scene: keywords.
        assert!(labels(0).contains(&"primitive".to_string()));
        let l = labels(at(&a, "  object mug_1", 0) + 1);
        assert!(
            l.contains(&"fixture".to_string()) && l.contains(&"init".to_string()),
            "{l:?}"
        );
    }
}
