//! Completion: what may be typed at a cursor. The context is read from the syntax tree
//! (the chain of blocks around the cursor) and the text before it on its line:
//!
//! - at the head of a statement outside plan steps: the keywords of the enclosing block
//!   (top level, `primitive`, `category`, a category's `region`, `scene`, `test`);
//! - at the head of a plan step (in a `plan` or an `expect steps`): primitive names only;
//! - elsewhere: primitive names, the names of the inline scene in effect (the last one
//!   declared at or above the cursor), and outside plan steps types, predicates and
//!   categories too.
//!
//! The document's declarations come before stdlib's; a (label, kind) pair is offered once.

use crate::analysis::Analysis;
use crate::position::floor_char_boundary;
use crate::signature::{predicate_signature, primitive_signature};
use nsvla_compiler::nsv::decl;
use nsvla_compiler::nsv::syntax::Statement;
use nsvla_compiler::scene::Scene;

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

impl Completion {
    fn new(label: &str, kind: CompletionKind, detail: Option<String>, doc: Option<String>) -> Self {
        Completion {
            label: label.to_string(),
            kind,
            detail,
            doc,
        }
    }
}

/// Where the cursor is.
struct Context<'a> {
    /// Only whitespace between the line's start and the word being typed.
    at_head: bool,
    /// The heads of the enclosing blocks, outermost first.
    heads: Vec<&'a str>,
    /// The innermost block is a `plan` or an `expect` (its statements are plan steps).
    in_steps: bool,
}

impl Analysis {
    /// Completion items at `offset`.
    pub fn completions(&self, offset: usize) -> Vec<Completion> {
        let offset = floor_char_boundary(self.text(), offset);
        let cx = self.context(offset);
        if cx.at_head && !cx.in_steps {
            return keywords(&cx.heads);
        }
        let mut out = Vec::new();
        self.primitives(&mut out);
        if cx.in_steps && cx.at_head {
            return out;
        }
        if let Some(sc) = self.scene_at(offset) {
            scene_names(sc, &mut out);
        }
        if !cx.in_steps {
            self.vocabulary_names(&mut out);
        }
        let mut seen = std::collections::BTreeSet::new();
        out.retain(|c| seen.insert((c.label.clone(), c.kind as u8)));
        out
    }

    fn context(&self, offset: usize) -> Context<'_> {
        let text = self.text();
        let before = &text[..offset];
        let line_start = before.rfind('\n').map(|i| i + 1).unwrap_or(0);
        let word_start = before
            .char_indices()
            .rev()
            .take_while(|(_, c)| c.is_ascii_alphanumeric() || *c == '_')
            .last()
            .map(|(i, _)| i)
            .unwrap_or(offset);
        let heads: Vec<&str> = self
            .enclosing(offset)
            .iter()
            .map(|s| s.head.name.as_str())
            .collect();
        Context {
            at_head: text[line_start..word_start].trim().is_empty(),
            in_steps: matches!(heads.last(), Some(&"plan") | Some(&"expect")),
            heads,
        }
    }

    /// The innermost statement whose block contains `offset` (the cursor is inside its
    /// braces), with its parent chain's heads.
    fn enclosing(&self, offset: usize) -> Vec<&Statement> {
        let mut chain = Vec::new();
        let mut list = &self.file().statements;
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

    /// The inline scene in effect at `offset`: the last inline scene whose declaration
    /// starts at or before it (so the scene whose block holds the cursor, if any).
    fn scene_at(&self, offset: usize) -> Option<&Scene> {
        let m = self.module();
        let mut best = None;
        for (i, site) in m.scene_sites.iter().enumerate() {
            if site.span.start <= offset {
                best = Some(&m.scenes[i]);
            }
        }
        best
    }

    /// Every primitive, the document's first; one per name.
    fn primitives(&self, out: &mut Vec<Completion>) {
        let prims = self
            .module()
            .primitives
            .iter()
            .chain(self.vocab().primitives.iter());
        for p in prims {
            if out.iter().any(|c: &Completion| c.label == p.name) {
                continue;
            }
            let detail = Some(primitive_signature(p));
            out.push(Completion::new(
                &p.name,
                CompletionKind::Primitive,
                detail,
                p.doc.clone(),
            ));
        }
    }

    /// Types, predicates and categories, the document's first.
    fn vocabulary_names(&self, out: &mut Vec<Completion>) {
        let (m, v) = (self.module(), self.vocab());
        for t in m.types.iter().chain(v.types.iter()) {
            out.push(Completion::new(
                &t.name,
                CompletionKind::Type,
                None,
                t.doc.clone(),
            ));
        }
        for p in m.predicates.iter().chain(v.predicates.iter()) {
            let detail = Some(predicate_signature(p));
            out.push(Completion::new(
                &p.name,
                CompletionKind::Predicate,
                detail,
                p.doc.clone(),
            ));
        }
        for c in m.categories.iter().chain(v.categories.iter()) {
            let detail = Some(format!("category {}: {}", c.name, c.types.join(", ")));
            out.push(Completion::new(
                &c.name,
                CompletionKind::Category,
                detail,
                c.doc.clone(),
            ));
        }
    }
}

/// The keywords of the innermost block (`heads`: the enclosing blocks' heads).
fn keywords(heads: &[&str]) -> Vec<Completion> {
    let ks: &[&str] = match heads {
        [] => decl::TOP_KEYWORDS,
        [.., "region"] if heads.len() >= 2 && heads[heads.len() - 2] == "category" => {
            decl::REGION_KEYWORDS
        }
        [.., "primitive"] => decl::PRIMITIVE_KEYWORDS,
        [.., "category"] => decl::CATEGORY_KEYWORDS,
        [.., "knowledge"] => decl::KNOWLEDGE_KEYWORDS,
        [.., "scene"] => decl::SCENE_KEYWORDS,
        [.., "test"] => decl::TEST_KEYWORDS,
        _ => &[],
    };
    ks.iter()
        .map(|k| Completion::new(k, CompletionKind::Keyword, None, None))
        .collect()
}

/// A scene's objects, fixtures and regions.
fn scene_names(sc: &Scene, out: &mut Vec<Completion>) {
    for e in sc.entities() {
        let detail = Some(format!("{}: {}", e.name, e.category));
        out.push(Completion::new(
            &e.name,
            CompletionKind::SceneObject,
            detail,
            None,
        ));
    }
    for r in &sc.regions {
        let detail = Some(format!("region {} on {}", r.local, r.target));
        out.push(Completion::new(
            &r.name,
            CompletionKind::SceneObject,
            detail,
            None,
        ));
    }
}
