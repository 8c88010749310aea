//! Hover: Markdown describing the symbol under the cursor. Declarations are shown as
//! `.nsv` code blocks (primitives with their pre/eff/goal), followed by their doc comment;
//! categories with their nouns, attributes and regions; scene objects and regions with
//! their scene, category and affordances (the category's types and all their supertypes);
//! scenes with their size and instruction; plans with their steps.

use crate::analysis::Analysis;
use crate::signature::{param_text, plan_text, predicate_signature, primitive_text};
use crate::symbols::Symbol;
use nsvla_compiler::diag::Span;
use nsvla_compiler::scene::{Entity, EntityKind, Region, Scene};
use nsvla_compiler::vocab::Category;
use std::fmt::Write as _;

/// What a hover shows: Markdown, and the span of the name it is about.
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct HoverResult {
    pub markdown: String,
    pub span: Span,
}

fn code(out: &mut String, body: &str) {
    let _ = write!(out, "```nsv\n{body}\n```\n");
}

fn doc(out: &mut String, d: &Option<String>) {
    if let Some(d) = d {
        let _ = write!(out, "\n{d}\n");
    }
}

impl Analysis {
    /// The hover for the name under `offset`, if it names something.
    pub fn hover(&self, offset: usize) -> Option<HoverResult> {
        let hit = self.symbol_at(offset)?;
        Some(HoverResult {
            markdown: self.hover_text(&hit.symbol),
            span: hit.span,
        })
    }

    /// Markdown for a hover on `symbol`.
    pub fn hover_text(&self, symbol: &Symbol) -> String {
        let mut out = String::new();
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
                category_details(c, &mut out);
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
            Symbol::Entity(sc, e) => self.entity_hover(sc, e, &mut out),
            Symbol::Region(sc, r) => self.region_hover(sc, r, &mut out),
            Symbol::Scene(sc, _) => scene_hover(sc, &mut out),
            Symbol::Import(i) => {
                code(&mut out, &format!("scene {} = {:?}", i.id(), i.path));
                doc(&mut out, &i.doc);
            }
            Symbol::Plan(p) => {
                code(&mut out, &plan_text(p));
                doc(&mut out, &p.doc);
            }
        }
        out
    }

    fn entity_hover(&self, sc: &Scene, e: &Entity, out: &mut String) {
        let kw = match e.kind {
            EntityKind::Fixture => "fixture",
            EntityKind::Object => "object",
        };
        code(out, &format!("{kw} {}: {}", e.name, e.category));
        let _ = writeln!(out, "\nin scene `{}`", sc.id);
        match self.category(&e.category) {
            Some(c) => {
                let _ = writeln!(
                    out,
                    "\n**affordances:** {}",
                    self.affordances(&c.types).join(", ")
                );
                doc(out, &c.doc);
                category_details(c, out);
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

    fn region_hover(&self, sc: &Scene, r: &Region, out: &mut String) {
        let mut line = format!("region {} on {}", r.local, r.target);
        for rg in &r.ranges {
            let _ = write!(line, " ({}, {}, {}, {})", rg[0], rg[1], rg[2], rg[3]);
        }
        code(out, &line);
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
}

fn scene_hover(sc: &Scene, out: &mut String) {
    code(out, &format!("scene {}", sc.id));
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

fn category_details(c: &Category, out: &mut String) {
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
