//! The document's outline: one entry per top-level declaration (scenes with their
//! fixtures, objects and regions; imported scenes; plans; tests; types, predicates,
//! primitives, categories and word classes), each with the span of its whole statement
//! and of its name, in source order. Statements lowering did not understand are left out.

use crate::analysis::Analysis;
use nsvla_compiler::diag::Span;
use nsvla_compiler::nsv::syntax::Statement;
use nsvla_compiler::scene::EntityKind;
use nsvla_compiler::vocab::DeclSite;

#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum OutlineKind {
    Scene,
    /// `scene "file.bddl"` or `scene NAME = "file.bddl"`.
    Import,
    Fixture,
    Object,
    Region,
    Plan,
    Test,
    Type,
    Predicate,
    Primitive,
    Category,
    /// A verb, relation, particle or word class of the lexicon.
    WordClass,
}

/// One entry of the outline.
#[derive(Clone, Debug, PartialEq)]
pub struct OutlineItem {
    pub name: String,
    pub kind: OutlineKind,
    /// A short description (an entity's category, a plan's step count, an import's path).
    pub detail: Option<String>,
    /// The whole statement.
    pub span: Span,
    /// The name (inside `span`).
    pub name_span: Span,
    pub children: Vec<OutlineItem>,
}

fn within(inner: &Span, outer: &Span) -> bool {
    outer.start <= inner.start && inner.end <= outer.end
}

fn item(name: &str, kind: OutlineKind, span: &Span, name_span: &Span) -> OutlineItem {
    OutlineItem {
        name: name.to_string(),
        kind,
        detail: None,
        span: span.clone(),
        name_span: name_span.clone(),
        children: Vec::new(),
    }
}

impl Analysis {
    /// The outline of the document (see the module docs).
    pub fn outline(&self) -> Vec<OutlineItem> {
        self.file()
            .statements
            .iter()
            .filter_map(|s| self.outline_item(s))
            .collect()
    }

    fn outline_item(&self, s: &Statement) -> Option<OutlineItem> {
        let m = self.module();
        let here =
            |site: &DeclSite| site.source == Some(self.source()) && within(&site.span, &s.span);
        let named = |name: &str, kind, site: &DeclSite| Some(item(name, kind, &s.span, &site.span));
        match s.head.name.as_str() {
            "scene" if s.block.is_some() => {
                let i = m.scene_sites.iter().position(|site| here(site))?;
                let sc = &m.scenes[i];
                let mut out = item(&sc.id, OutlineKind::Scene, &s.span, &m.scene_sites[i].span);
                out.detail = sc.language.clone();
                for e in sc.entities() {
                    let Some(ns) = e.span.clone() else { continue };
                    let kind = match e.kind {
                        EntityKind::Fixture => OutlineKind::Fixture,
                        EntityKind::Object => OutlineKind::Object,
                    };
                    let stmt = s
                        .children()
                        .iter()
                        .find(|c| within(&ns, &c.span))
                        .map_or(ns.clone(), |c| c.span.clone());
                    let mut child = item(&e.name, kind, &stmt, &ns);
                    child.detail = Some(e.category.clone());
                    out.children.push(child);
                }
                for r in &sc.regions {
                    let Some(ns) = r.span.clone() else { continue };
                    let stmt = s
                        .children()
                        .iter()
                        .find(|c| within(&ns, &c.span))
                        .map_or(ns.clone(), |c| c.span.clone());
                    let mut child = item(&r.name, OutlineKind::Region, &stmt, &ns);
                    child.detail = Some(format!("on {}", r.target));
                    out.children.push(child);
                }
                out.children.sort_by_key(|c| c.span.start);
                Some(out)
            }
            "scene" => {
                let imp = m.imports.iter().find(|i| within(&i.span, &s.span))?;
                let ns = imp.name_span.clone().unwrap_or(imp.path_span.clone());
                let mut out = item(&imp.id(), OutlineKind::Import, &s.span, &ns);
                out.detail = Some(imp.path.clone());
                Some(out)
            }
            "plan" => {
                let p = m.plans.iter().find(|p| here(&p.site))?;
                let mut out = item(&p.name, OutlineKind::Plan, &s.span, &p.site.span);
                let n = p.steps.len();
                out.detail = Some(format!("{n} step{}", if n == 1 { "" } else { "s" }));
                Some(out)
            }
            "test" => {
                let t = m.tests.iter().find(|t| within(&t.name_span, &s.span))?;
                Some(item(&t.name, OutlineKind::Test, &s.span, &t.name_span))
            }
            "type" => {
                let t = m.types.iter().find(|t| here(&t.site))?;
                named(&t.name, OutlineKind::Type, &t.site)
            }
            "predicate" => {
                let p = m.predicates.iter().find(|p| here(&p.site))?;
                named(&p.name, OutlineKind::Predicate, &p.site)
            }
            "primitive" => {
                let p = m.primitives.iter().find(|p| here(&p.site))?;
                named(&p.name, OutlineKind::Primitive, &p.site)
            }
            "category" => {
                let c = m.categories.iter().find(|c| here(&c.site))?;
                named(&c.name, OutlineKind::Category, &c.site)
            }
            "verb" | "relation" | "particle" | "word" => {
                let l = &m.lexicon;
                let w = [&l.verbs, &l.relations, &l.particles, &l.words]
                    .into_iter()
                    .flatten()
                    .find(|w| here(&w.site))?;
                let mut out = item(&w.class, OutlineKind::WordClass, &s.span, &w.site.span);
                out.detail = Some(s.head.name.clone());
                Some(out)
            }
            _ => None,
        }
    }
}
