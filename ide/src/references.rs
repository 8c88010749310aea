//! Find references and rename for the names a document declares: plans, scenes (inline,
//! and named imports) and the objects, fixtures and regions of its inline scenes.
//!
//! Occurrences come from what lowering recorded, not from a text search: the declaration
//! site, `Module::uses` (a test's `scene NAME`, `check PLAN`, `expect plan NAME`, the
//! scene's own atoms, region targets and `interest`), the arguments of plan steps and of
//! `expect plan { ... }` whose scene is that inline scene, and the arguments of the atoms
//! of `expect goal` in tests of that scene. A name of another scene that happens to be
//! spelled the same is not an occurrence.
//!
//! A region's full name is `<target>_<local>`: its declaration writes only `<local>`
//! (`region top_region on cabinet_1`), so that occurrence is the local part. Renaming an
//! entity renames the full names of its regions too (`cabinet_1_top_region` becomes
//! `new_top_region`); renaming a region must keep its target's prefix, and a region its
//! target's category declares (a site of the object, `contain_region` of a basket) keeps
//! its name.
//!
//! Names declared outside the document (stdlib's vocabulary, objects of an imported BDDL
//! scene or of the default scene) have no references here and cannot be renamed.

use crate::analysis::Analysis;
use crate::symbols::Symbol;
use nsvla_compiler::diag::Span;
use nsvla_compiler::nsv::decl::{ExpectKind, SceneRef, UseKind};
use nsvla_compiler::nsv::lexer::{lex, TokenKind};
use nsvla_compiler::scene::Scene;

/// What a name denotes, as far as references and rename are concerned.
#[derive(Clone, Debug, PartialEq, Eq)]
pub enum Target {
    Plan(String),
    /// Inline scene `index` of `Module::scenes`.
    Scene(usize),
    /// Named import `index` of `Module::imports`.
    Import(usize),
    /// An object or fixture of inline scene `scene`.
    Entity {
        scene: usize,
        name: String,
    },
    /// A region of inline scene `scene`, by its full name.
    Region {
        scene: usize,
        name: String,
    },
}

/// One occurrence of a name.
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct Occurrence {
    pub span: Span,
    /// The declaration (as opposed to a use).
    pub declaration: bool,
}

/// The occurrences of the name under a cursor.
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct References {
    /// The name, in full (a region's full name).
    pub name: String,
    pub target: Target,
    /// In source order, each span once.
    pub occurrences: Vec<Occurrence>,
}

/// Why a rename cannot be done.
#[derive(Clone, Debug, PartialEq, Eq)]
pub enum RenameError {
    /// No name of this document's plans, scenes or scene entities is under the cursor.
    NothingToRename,
    /// The new name is not an identifier (`[A-Za-z_][A-Za-z0-9_]*`).
    NotAnIdentifier(String),
    /// Another name of the same kind is already spelled so.
    Clash(String),
    /// A region's new name must start with `<target>_`.
    RegionPrefix { target: String },
    /// The region is a site its target's category declares (`contain_region` of a
    /// basket): its name says which part of the object it is.
    CategoryRegion { local: String, category: String },
    /// An import without a name is named by its file: the name cannot be edited.
    UnnamedImport,
}

impl std::fmt::Display for RenameError {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        match self {
            RenameError::NothingToRename => write!(
                f,
                "only plans, scenes and the objects, fixtures and regions of this document's scenes can be renamed"
            ),
            RenameError::NotAnIdentifier(n) => write!(f, "`{n}` is not a name (letters, digits and `_`, not starting with a digit)"),
            RenameError::Clash(n) => write!(f, "`{n}` is already declared"),
            RenameError::RegionPrefix { target } => write!(
                f,
                "a region of `{target}` is named `{target}_...`; keep that prefix"
            ),
            RenameError::CategoryRegion { local, category } => write!(
                f,
                "`{local}` is a region that category `{category}` declares: the name says which part of the object it is"
            ),
            RenameError::UnnamedImport => write!(
                f,
                "this imported scene is named by its file; write `scene NAME = \"...\"` to give it a name"
            ),
        }
    }
}

/// One text edit: replace `span` of the document with `text`.
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct Edit {
    pub span: Span,
    pub text: String,
}

fn is_identifier(s: &str) -> bool {
    let mut chars = s.chars();
    matches!(chars.next(), Some(c) if c.is_ascii_alphabetic() || c == '_')
        && chars.all(|c| c.is_ascii_alphanumeric() || c == '_')
}

fn entity_or_region_exists(sc: &Scene, name: &str) -> bool {
    sc.entity(name).is_some() || sc.region(name).is_some()
}

impl Analysis {
    /// What the name under `offset` denotes, if it is one of the document's plans, scenes
    /// or scene entities, with the span of the name at the cursor.
    pub fn target_at(&self, offset: usize) -> Option<(Target, Span)> {
        let hit = self.symbol_at(offset)?;
        let m = self.module();
        let mine = |site: &nsvla_compiler::vocab::DeclSite| site.source == Some(self.source());
        let target = match hit.symbol {
            Symbol::Plan(p) if mine(&p.site) => Target::Plan(p.name.clone()),
            Symbol::Scene(sc, _) => Target::Scene(m.scenes.iter().position(|s| s.id == sc.id)?),
            Symbol::Import(imp) => Target::Import(m.imports.iter().position(|i| i == imp)?),
            Symbol::Entity(sc, e) => Target::Entity {
                scene: self.scene_index(sc)?,
                name: e.name.clone(),
            },
            Symbol::Region(sc, r) => Target::Region {
                scene: self.scene_index(sc)?,
                name: r.name.clone(),
            },
            _ => return None,
        };
        Some((target, hit.span))
    }

    /// The index of an inline scene of the document (by identity, not by name).
    fn scene_index(&self, sc: &Scene) -> Option<usize> {
        self.module()
            .scenes
            .iter()
            .position(|s| std::ptr::eq(s, sc))
    }

    /// Every occurrence of the name under `offset` (see the module docs).
    pub fn references(&self, offset: usize) -> Option<References> {
        let (target, _) = self.target_at(offset)?;
        let name = self.target_name(&target)?;
        let mut occurrences = self.occurrences(&target);
        occurrences.sort_by_key(|o| (o.span.start, o.span.end));
        occurrences.dedup_by(|a, b| a.span == b.span);
        Some(References {
            name,
            target,
            occurrences,
        })
    }

    fn target_name(&self, t: &Target) -> Option<String> {
        let m = self.module();
        Some(match t {
            Target::Plan(n) | Target::Entity { name: n, .. } | Target::Region { name: n, .. } => {
                n.clone()
            }
            Target::Scene(i) => m.scenes.get(*i)?.id.clone(),
            Target::Import(i) => m.imports.get(*i)?.id(),
        })
    }

    fn occurrences(&self, t: &Target) -> Vec<Occurrence> {
        let m = self.module();
        let decl = |span: Span| Occurrence {
            span,
            declaration: true,
        };
        let use_ = |span: Span| Occurrence {
            span,
            declaration: false,
        };
        let mut out = Vec::new();
        match t {
            Target::Plan(name) => {
                if let Some(p) = m.plans.iter().find(|p| &p.name == name) {
                    out.push(decl(p.site.span.clone()));
                }
                out.extend(
                    m.uses
                        .iter()
                        .filter(|u| u.kind == UseKind::Plan && &u.name == name)
                        .map(|u| use_(u.span.clone())),
                );
            }
            Target::Scene(_) | Target::Import(_) => {
                let (id, site) = match t {
                    Target::Scene(i) => (
                        m.scenes[*i].id.clone(),
                        m.scene_sites.get(*i).map(|s| s.span.clone()),
                    ),
                    Target::Import(i) => (m.imports[*i].id(), m.imports[*i].name_span.clone()),
                    _ => unreachable!("a scene target"),
                };
                out.extend(site.map(decl));
                out.extend(
                    m.uses
                        .iter()
                        .filter(|u| u.kind == UseKind::Scene && u.name == id)
                        .map(|u| use_(u.span.clone())),
                );
            }
            Target::Entity { scene, name } => {
                let sc = &m.scenes[*scene];
                if let Some(sp) = sc.entity(name).and_then(|e| e.span.clone()) {
                    out.push(decl(sp));
                }
                out.extend(self.scene_name_uses(*scene, name).into_iter().map(use_));
            }
            Target::Region { scene, name } => {
                let sc = &m.scenes[*scene];
                if let Some(sp) = sc.region(name).and_then(|r| r.span.clone()) {
                    out.push(decl(sp));
                }
                out.extend(self.scene_name_uses(*scene, name).into_iter().map(use_));
            }
        }
        out
    }

    /// The spans where inline scene `scene`'s entity or region `name` is used: the scene's
    /// own statements, steps of plans and of `expect plan { }` of that scene, atoms of
    /// `expect goal` in its tests.
    fn scene_name_uses(&self, scene: usize, name: &str) -> Vec<Span> {
        let m = self.module();
        let here = Some(SceneRef::Inline(scene));
        let mut out: Vec<Span> = m
            .uses
            .iter()
            .filter(|u| u.kind == UseKind::SceneName { scene } && u.name == name)
            .map(|u| u.span.clone())
            .collect();
        let steps = m
            .plans
            .iter()
            .filter(|p| p.scene == here)
            .flat_map(|p| p.steps.iter())
            .chain(
                m.tests
                    .iter()
                    .filter(|t| t.scene == here)
                    .flat_map(|t| t.expects.iter())
                    .filter_map(|e| match &e.kind {
                        ExpectKind::Steps(s) => Some(s.iter()),
                        _ => None,
                    })
                    .flatten(),
            );
        for step in steps {
            let prim = self.primitive(&step.op);
            for (i, a) in step.args.iter().enumerate() {
                let param = prim.and_then(|p| match &a.param {
                    Some((n, _)) => p.param(n),
                    None => p.params.get(i),
                });
                let keyword = param.is_some_and(|q| q.keyword.is_some());
                if a.value == name && !keyword {
                    out.push(a.value_span.clone());
                }
            }
        }
        for t in m.tests.iter().filter(|t| t.scene == here) {
            for e in &t.expects {
                if let ExpectKind::Goal(atoms) = &e.kind {
                    for (_, span) in atoms {
                        out.extend(self.atom_arguments(span, name));
                    }
                }
            }
        }
        out
    }

    /// Identifiers spelled `name` among the arguments of the atom written at `span`
    /// (`On(a, b)`: the predicate is not an argument).
    fn atom_arguments(&self, span: &Span, name: &str) -> Vec<Span> {
        let Some(text) = self.text().get(span.clone()) else {
            return Vec::new();
        };
        lex(text)
            .into_iter()
            .filter(|t| t.kind == TokenKind::Ident)
            .skip(1)
            .map(|t| span.start + t.span.start..span.start + t.span.end)
            .filter(|sp| &self.text()[sp.clone()] == name)
            .collect()
    }

    /// Where the name under `offset` can be renamed: its span, or why not.
    pub fn prepare_rename(&self, offset: usize) -> Result<Span, RenameError> {
        let (target, span) = self.target_at(offset).ok_or(RenameError::NothingToRename)?;
        if let Target::Import(i) = target {
            if self.module().imports[i].name.is_none() {
                return Err(RenameError::UnnamedImport);
            }
        }
        Ok(span)
    }

    /// The edits that rename the name under `offset` to `new_name` everywhere in the
    /// document, sorted by position and not overlapping.
    pub fn rename(&self, offset: usize, new_name: &str) -> Result<Vec<Edit>, RenameError> {
        self.prepare_rename(offset)?;
        let (target, _) = self.target_at(offset).ok_or(RenameError::NothingToRename)?;
        if !is_identifier(new_name) {
            return Err(RenameError::NotAnIdentifier(new_name.to_string()));
        }
        let m = self.module();
        let old = self.target_name(&target).unwrap_or_default();
        if old == new_name {
            return Ok(Vec::new());
        }
        let clash = match &target {
            Target::Plan(_) => m.plans.iter().any(|p| p.name == new_name),
            Target::Scene(_) | Target::Import(_) => {
                m.scenes.iter().any(|s| s.id == new_name)
                    || m.imports.iter().any(|i| i.id() == new_name)
            }
            Target::Entity { scene, .. } | Target::Region { scene, .. } => {
                entity_or_region_exists(&m.scenes[*scene], new_name)
            }
        };
        if clash {
            return Err(RenameError::Clash(new_name.to_string()));
        }
        let mut edits = Vec::new();
        let occurrences = self
            .references(offset)
            .map(|r| r.occurrences)
            .unwrap_or_default();
        match &target {
            Target::Region { scene, name } => {
                let sc = &m.scenes[*scene];
                let target_entity = sc
                    .region(name)
                    .map(|r| r.target.clone())
                    .unwrap_or_default();
                if let Some((r, c)) = sc.region(name).zip(
                    sc.entity(&target_entity)
                        .and_then(|e| self.category(&e.category)),
                ) {
                    if c.region(&r.local).is_some() {
                        return Err(RenameError::CategoryRegion {
                            local: r.local.clone(),
                            category: c.name.clone(),
                        });
                    }
                }
                let prefix = format!("{target_entity}_");
                let Some(local) = new_name.strip_prefix(&prefix).filter(|l| !l.is_empty()) else {
                    return Err(RenameError::RegionPrefix {
                        target: target_entity,
                    });
                };
                for o in occurrences {
                    let text = if o.declaration { local } else { new_name };
                    edits.push(Edit {
                        span: o.span,
                        text: text.to_string(),
                    });
                }
            }
            Target::Entity { scene, name } => {
                let sc = &m.scenes[*scene];
                // The entity's regions are renamed with it; none may clash either.
                let regions: Vec<(String, String)> = sc
                    .regions
                    .iter()
                    .filter(|r| &r.target == name)
                    .map(|r| (r.name.clone(), format!("{new_name}_{}", r.local)))
                    .collect();
                if let Some((_, n)) = regions.iter().find(|(_, n)| entity_or_region_exists(sc, n)) {
                    return Err(RenameError::Clash(n.clone()));
                }
                edits.extend(occurrences.into_iter().map(|o| Edit {
                    span: o.span,
                    text: new_name.to_string(),
                }));
                for (full, renamed) in &regions {
                    edits.extend(
                        self.scene_name_uses(*scene, full)
                            .into_iter()
                            .map(|span| Edit {
                                span,
                                text: renamed.clone(),
                            }),
                    );
                }
            }
            _ => edits.extend(occurrences.into_iter().map(|o| Edit {
                span: o.span,
                text: new_name.to_string(),
            })),
        }
        edits.sort_by_key(|e| (e.span.start, e.span.end));
        edits.dedup_by(|a, b| a.span == b.span);
        Ok(edits)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn identifiers_are_what_the_lexer_calls_identifiers() {
        assert!(is_identifier("basket_1"));
        assert!(is_identifier("_x"));
        assert!(!is_identifier("1basket"));
        assert!(!is_identifier("a-b"));
        assert!(!is_identifier(""));
    }
}
