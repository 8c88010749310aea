//! What a name in a document denotes: [`Analysis::symbol_at`] resolves the name under a
//! byte offset to a [`Symbol`] (a declaration of the document or of stdlib, a scene
//! object, a keyword, ...) and the span of that name. Hover and go-to-definition read it.
//!
//! Resolution order, first hit wins: references (`Module::uses`: every use of a vocabulary
//! name, scene name, scene or plan, with its span), then plan-step arguments (parameter
//! names, keyword values, scene names of the plan's inline scene), then declaration sites
//! in the document. The document's declarations shadow stdlib's of the same name.

use crate::analysis::Analysis;
use nsvla_compiler::diag::Span;
use nsvla_compiler::nsv::decl::{self, SceneImport, SceneRef, UseKind};
use nsvla_compiler::scene::{Entity, Region, Scene};
use nsvla_compiler::vocab::{
    Category, DeclSite, Param, PredicateDecl, Primitive, TypeDecl, WordClass,
};

/// A thing a name in the document denotes.
#[derive(Clone, Debug)]
pub enum Symbol<'a> {
    Type(&'a TypeDecl),
    Predicate(&'a PredicateDecl),
    Primitive(&'a Primitive),
    Param(&'a Primitive, &'a Param),
    Category(&'a Category),
    /// A word class: (`verb`, `relation`, `particle` or `word`, the class).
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

fn hit<'a>(symbol: Symbol<'a>, span: &Span) -> Hit<'a> {
    Hit {
        symbol,
        span: span.clone(),
    }
}

fn covers(span: &Span, offset: usize) -> bool {
    span.start <= offset && offset <= span.end
}

/// Look-ups by name: the document's declarations first, then stdlib's.
impl Analysis {
    pub(crate) fn type_decl(&self, n: &str) -> Option<&TypeDecl> {
        self.module()
            .types
            .iter()
            .find(|t| t.name == n)
            .or_else(|| self.vocab().type_decl(n))
    }

    fn predicate(&self, n: &str) -> Option<&PredicateDecl> {
        self.module()
            .predicates
            .iter()
            .chain(self.vocab().predicates.iter())
            .find(|p| p.name == n)
    }

    fn primitive(&self, n: &str) -> Option<&Primitive> {
        self.module()
            .primitives
            .iter()
            .find(|p| p.name == n)
            .or_else(|| self.vocab().primitive(n))
    }

    pub(crate) fn category(&self, n: &str) -> Option<&Category> {
        self.module()
            .categories
            .iter()
            .find(|c| c.name == n)
            .or_else(|| self.vocab().category(n))
    }

    /// A verb class (`verbs`), else a relation, particle or word class.
    fn word_class(&self, n: &str, verbs: bool) -> Option<Symbol<'_>> {
        let lexes = [&self.module().lexicon, &self.vocab().lexicon];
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

    /// An object, fixture or region of the document's inline scene number `scene`.
    fn scene_name(&self, scene: usize, n: &str) -> Option<Symbol<'_>> {
        let sc = self.module().scenes.get(scene)?;
        if let Some(e) = sc.entity(n) {
            return Some(Symbol::Entity(sc, e));
        }
        sc.region(n).map(|r| Symbol::Region(sc, r))
    }

    /// An inline scene, else an imported one.
    fn scene_by_name(&self, n: &str) -> Option<Symbol<'_>> {
        let m = self.module();
        if let Some(i) = m.scenes.iter().position(|s| s.id == n) {
            return Some(Symbol::Scene(&m.scenes[i], &m.scene_sites[i]));
        }
        m.imports.iter().find(|i| i.id() == n).map(Symbol::Import)
    }

    /// The symbol whose name is under `offset`, if any.
    pub fn symbol_at(&self, offset: usize) -> Option<Hit<'_>> {
        self.reference_at(offset)
            .or_else(|| self.step_argument_at(offset))
            .or_else(|| self.declaration_at(offset))
    }

    /// A reference recorded in `Module::uses` that resolves.
    fn reference_at(&self, offset: usize) -> Option<Hit<'_>> {
        let m = self.module();
        for u in m.uses.iter().filter(|u| covers(&u.span, offset)) {
            let symbol = match &u.kind {
                UseKind::Type => self.type_decl(&u.name).map(Symbol::Type),
                UseKind::Predicate { .. } => self.predicate(&u.name).map(Symbol::Predicate),
                UseKind::Primitive => self.primitive(&u.name).map(Symbol::Primitive),
                UseKind::Category { .. } | UseKind::AnyCategory => {
                    self.category(&u.name).map(Symbol::Category)
                }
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
                return Some(hit(symbol, &u.span));
            }
        }
        None
    }

    /// An argument of a plan step (in a plan or an `expect steps`): a parameter name, a
    /// keyword value, or a name of the plan's inline scene.
    fn step_argument_at(&self, offset: usize) -> Option<Hit<'_>> {
        let m = self.module();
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
                                return Some(hit(Symbol::Param(p, q), nsp));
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
                        return Some(hit(Symbol::Keyword(a.value.clone(), of), &a.value_span));
                    }
                    if let Some(SceneRef::Inline(si)) = scene {
                        if let Some(symbol) = self.scene_name(si, &a.value) {
                            return Some(hit(symbol, &a.value_span));
                        }
                    }
                }
            }
        }
        None
    }

    /// The name of a declaration in this document.
    fn declaration_at(&self, offset: usize) -> Option<Hit<'_>> {
        let m = self.module();
        let here =
            |site: &DeclSite| site.source == Some(self.source()) && covers(&site.span, offset);
        if let Some(t) = m.types.iter().find(|t| here(&t.site)) {
            return Some(hit(Symbol::Type(t), &t.site.span));
        }
        if let Some(p) = m.predicates.iter().find(|p| here(&p.site)) {
            return Some(hit(Symbol::Predicate(p), &p.site.span));
        }
        if let Some(p) = m.primitives.iter().find(|p| here(&p.site)) {
            return Some(hit(Symbol::Primitive(p), &p.site.span));
        }
        if let Some(c) = m.categories.iter().find(|c| here(&c.site)) {
            return Some(hit(Symbol::Category(c), &c.site.span));
        }
        for (kind, list) in [
            ("verb", &m.lexicon.verbs),
            ("relation", &m.lexicon.relations),
            ("particle", &m.lexicon.particles),
            ("word", &m.lexicon.words),
        ] {
            if let Some(w) = list.iter().find(|w| here(&w.site)) {
                return Some(hit(Symbol::WordClass(kind, w), &w.site.span));
            }
        }
        if let Some(p) = m.plans.iter().find(|p| here(&p.site)) {
            return Some(hit(Symbol::Plan(p), &p.site.span));
        }
        for (i, sc) in m.scenes.iter().enumerate() {
            if let Some(site) = m.scene_sites.get(i).filter(|s| here(s)) {
                return Some(hit(Symbol::Scene(sc, site), &site.span));
            }
            for e in sc.entities() {
                if let Some(sp) = e.span.as_ref().filter(|sp| covers(sp, offset)) {
                    return Some(hit(Symbol::Entity(sc, e), sp));
                }
            }
            for r in &sc.regions {
                if let Some(sp) = r.span.as_ref().filter(|sp| covers(sp, offset)) {
                    return Some(hit(Symbol::Region(sc, r), sp));
                }
            }
        }
        m.imports.iter().find_map(|imp| {
            let sp = imp.name_span.as_ref().filter(|sp| covers(sp, offset))?;
            Some(hit(Symbol::Import(imp), sp))
        })
    }
}
