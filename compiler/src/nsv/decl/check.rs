//! [`check_against`]: a module's [`Use`]s and plan steps against the names visible to it
//! (its own declarations, then a base vocabulary's): unknown names with did-you-mean,
//! arity, fixture/object categories, frame items, keyword atom arguments, and the
//! arguments of every plan step (`expect plan { ... }` included) against its primitive.

use super::lowering::{arity_error, with_suggestion};
use super::model::{ExpectKind, Module, PlanArg, StepDecl, Use, UseKind};
use crate::diag::suggest::did_you_mean;
use crate::diag::{Code, Diagnostic, SourceId};
use crate::vocab::{print, Category, CategoryKind, PredicateDecl, Primitive, Vocabulary};
use std::collections::BTreeSet;

/// Names visible to a module: its own declarations first, then the base vocabulary's.
struct VisibleNames<'a> {
    m: &'a Module,
    v: &'a Vocabulary,
}

impl<'a> VisibleNames<'a> {
    fn types(&self) -> Vec<&'a str> {
        dedup(
            self.m
                .types
                .iter()
                .map(|t| t.name.as_str())
                .chain(self.v.types.iter().map(|t| t.name.as_str())),
        )
    }
    fn predicate(&self, n: &str) -> Option<&'a PredicateDecl> {
        self.m
            .predicates
            .iter()
            .chain(self.v.predicates.iter())
            .find(|p| p.name == n)
    }
    fn predicates(&self) -> Vec<&'a str> {
        dedup(
            self.m
                .predicates
                .iter()
                .chain(self.v.predicates.iter())
                .map(|p| p.name.as_str()),
        )
    }
    fn primitive(&self, n: &str) -> Option<&'a Primitive> {
        self.m
            .primitives
            .iter()
            .chain(self.v.primitives.iter())
            .find(|p| p.name == n)
    }
    fn primitives(&self) -> Vec<&'a str> {
        dedup(
            self.m
                .primitives
                .iter()
                .chain(self.v.primitives.iter())
                .map(|p| p.name.as_str()),
        )
    }
    fn category(&self, n: &str) -> Option<&'a Category> {
        self.m
            .categories
            .iter()
            .chain(self.v.categories.iter())
            .find(|c| c.name == n)
    }
    fn categories(&self, kind: CategoryKind) -> Vec<&'a str> {
        dedup(
            self.m
                .categories
                .iter()
                .chain(self.v.categories.iter())
                .filter(|c| c.kind == kind)
                .map(|c| c.name.as_str()),
        )
    }
    fn verb_classes(&self) -> Vec<&'a str> {
        dedup(
            self.m
                .lexicon
                .verbs
                .iter()
                .chain(self.v.lexicon.verbs.iter())
                .map(|w| w.class.as_str()),
        )
    }
    /// Classes a frame may require: relations, particles and other word classes.
    fn word_classes(&self) -> Vec<&'a str> {
        let l = [&self.m.lexicon, &self.v.lexicon];
        dedup(
            l.iter()
                .flat_map(|x| {
                    x.relations
                        .iter()
                        .chain(x.particles.iter())
                        .chain(x.words.iter())
                })
                .map(|w| w.class.as_str()),
        )
    }
}

fn dedup<'a>(it: impl Iterator<Item = &'a str>) -> Vec<&'a str> {
    let mut seen = BTreeSet::new();
    it.filter(|x| seen.insert(*x)).collect()
}

/// Check a module's references and plan steps against `vocab` plus the module itself.
/// `vocab` may or may not already contain the module (a vocabulary extended with it).
pub fn check_against(m: &Module, vocab: &Vocabulary) -> Vec<Diagnostic> {
    let names = VisibleNames { m, v: vocab };
    let mut out: Vec<Diagnostic> = m.uses.iter().filter_map(|u| names.check_use(u)).collect();
    let steps = m.plans.iter().flat_map(|p| p.steps.iter()).chain(
        m.tests
            .iter()
            .flat_map(|t| t.expects.iter())
            .flat_map(|e| match &e.kind {
                ExpectKind::Steps(s) => s.as_slice(),
                _ => &[],
            }),
    );
    for step in steps {
        if let Some(p) = names.primitive(&step.op) {
            check_step(m.source, step, p, &mut out);
        }
    }
    out
}

impl VisibleNames<'_> {
    /// What is wrong with the use `u`, if anything.
    fn check_use(&self, u: &Use) -> Option<Diagnostic> {
        match &u.kind {
            UseKind::Type => (!self.types().contains(&u.name.as_str()))
                .then(|| self.unknown(Code::NsvUnknownType, "type", u, self.types())),
            UseKind::Predicate { arity } => self.predicate_use(u, *arity),
            UseKind::Primitive => self.primitive(&u.name).is_none().then(|| {
                self.unknown(Code::NsvUnknownPrimitive, "primitive", u, self.primitives())
            }),
            UseKind::Category { kind } => self.category_use(u, *kind),
            UseKind::AnyCategory => self.category(&u.name).is_none().then(|| {
                let mut all = self.categories(CategoryKind::Object);
                all.extend(self.categories(CategoryKind::Fixture));
                self.unknown(Code::NsvUnknownCategory, "category", u, all)
            }),
            UseKind::VerbClass => (!self.verb_classes().contains(&u.name.as_str())).then(|| {
                self.unknown(
                    Code::NsvUnknownWordClass,
                    "verb class",
                    u,
                    self.verb_classes(),
                )
            }),
            UseKind::FrameItem { op } => self.frame_item_use(u, op),
            UseKind::SceneName { .. } | UseKind::Scene | UseKind::Plan => None,
            UseKind::AtomArg { pred, index, scene } => self.atom_arg_use(u, pred, *index, *scene),
        }
    }

    /// `unknown {what} `name``, with did-you-mean over `cands`.
    fn unknown(&self, code: Code, what: &str, u: &Use, cands: Vec<&str>) -> Diagnostic {
        let src = self.m.source;
        let sugg = did_you_mean(&u.name, cands.iter().copied());
        let d = Diagnostic::new(code, format!("unknown {what} `{}`", u.name)).at(
            src,
            u.span.clone(),
            format!("not a declared {what}"),
        );
        with_suggestion(d, src, u.span.clone(), sugg)
    }

    /// A predicate applied to `arity` arguments (the module's own predicates were checked
    /// by `lower`).
    fn predicate_use(&self, u: &Use, arity: usize) -> Option<Diagnostic> {
        if self.m.predicates.iter().any(|p| p.name == u.name) {
            return None;
        }
        match self.predicate(&u.name) {
            None => {
                Some(self.unknown(Code::NsvUnknownPredicate, "predicate", u, self.predicates()))
            }
            Some(p) if p.params.len() != arity => {
                let mut d = arity_error(self.m.source, p, arity, u.span.clone());
                if let Some(s) = p.site.source {
                    d = d.with_label(s, p.site.span.clone(), "declared here");
                }
                Some(d)
            }
            Some(_) => None,
        }
    }

    /// The category of an entity declared as `kind` (`fixture` or `object`).
    fn category_use(&self, u: &Use, kind: CategoryKind) -> Option<Diagnostic> {
        let c = match self.category(&u.name) {
            None => {
                return Some(self.unknown(
                    Code::NsvUnknownCategory,
                    "category",
                    u,
                    self.categories(kind),
                ))
            }
            Some(c) if c.kind != kind => c,
            Some(_) => return None,
        };
        let (decl, is) = match kind {
            CategoryKind::Fixture => ("a fixture", "an object category"),
            CategoryKind::Object => ("an object", "a fixture category (it has type `Fixture`)"),
        };
        let mut d = Diagnostic::new(Code::NsvCategoryKind, format!("`{}` is {is}", u.name))
            .at(self.m.source, u.span.clone(), format!("declared as {decl}"))
            .with_help(match kind {
                CategoryKind::Fixture => "declare it with `object`",
                CategoryKind::Object => "declare it with `fixture`",
            });
        if let Some(s) = c.site.source {
            d = d.with_label(s, c.site.span.clone(), "category declared here");
        }
        Some(d)
    }

    /// An item of a frame of `op`: one of its parameters, or a word class.
    fn frame_item_use(&self, u: &Use, op: &str) -> Option<Diagnostic> {
        let src = self.m.source;
        let p = self.primitive(op)?;
        if p.param(&u.name).is_some() || self.word_classes().contains(&u.name.as_str()) {
            return None;
        }
        let mut cands: Vec<&str> = p.params.iter().map(|q| q.name.as_str()).collect();
        cands.extend(self.word_classes());
        let sugg = did_you_mean(&u.name, cands);
        let d = Diagnostic::new(
            Code::NsvFrameItem,
            format!(
                "`{}` is neither a parameter of `{op}` nor a word class",
                u.name
            ),
        )
        .at(src, u.span.clone(), "unknown frame item")
        .with_note(format!(
            "the parameters of `{op}` are: {}",
            p.params
                .iter()
                .map(|q| q.name.as_str())
                .collect::<Vec<_>>()
                .join(", ")
        ));
        Some(with_suggestion(d, src, u.span.clone(), sugg))
    }

    /// Argument `index` of a `pred` atom in inline scene `scene` that is not a name of the
    /// scene: valid only as a keyword the predicate declares.
    fn atom_arg_use(&self, u: &Use, pred: &str, index: usize, scene: usize) -> Option<Diagnostic> {
        let src = self.m.source;
        let is_kw = self
            .predicate(pred)
            .and_then(|p| p.keywords.get(index).cloned().flatten())
            .is_some_and(|ws| ws.contains(&u.name));
        if is_kw {
            return None;
        }
        let sc = self.m.scenes.get(scene)?;
        let names: Vec<&str> = sc
            .entities()
            .map(|e| e.name.as_str())
            .chain(sc.regions.iter().map(|r| r.name.as_str()))
            .collect();
        let sugg = did_you_mean(&u.name, names);
        let d = Diagnostic::new(
            Code::NsvUnknownSceneName,
            format!("scene `{}` has no entity or region `{}`", sc.id, u.name),
        )
        .at(src, u.span.clone(), "not declared in the scene");
        Some(with_suggestion(d, src, u.span.clone(), sugg))
    }
}

/// Arguments of a plan step against its primitive's parameters.
fn check_step(src: SourceId, step: &StepDecl, p: &Primitive, out: &mut Vec<Diagnostic>) {
    let mut bound: Vec<Option<&PlanArg>> = vec![None; p.params.len()];
    let mut positional = 0;
    let mut unknown_param = false;
    for a in &step.args {
        let idx = match &a.param {
            None => {
                let i = positional;
                positional += 1;
                if i >= p.params.len() {
                    let n = p.params.len();
                    let d = Diagnostic::new(
                        Code::NsvArity,
                        format!(
                            "`{}` takes {n} {}, but more are given",
                            p.name,
                            if n == 1 { "argument" } else { "arguments" }
                        ),
                    )
                    .at(src, a.value_span.clone(), "one argument too many")
                    .with_note(signature(p));
                    out.push(d);
                    continue;
                }
                i
            }
            Some((name, nsp)) => match p
                .params
                .iter()
                .position(|q| &q.name == name || q.aliases.contains(name))
            {
                Some(i) => i,
                None => {
                    let sugg = did_you_mean(name, p.params.iter().map(|q| q.name.as_str()));
                    let d = Diagnostic::new(
                        Code::NsvUnknownParam,
                        format!("`{}` has no parameter `{name}`", p.name),
                    )
                    .at(src, nsp.clone(), "not a parameter")
                    .with_note(signature(p));
                    out.push(with_suggestion(d, src, nsp.clone(), sugg));
                    unknown_param = true;
                    continue;
                }
            },
        };
        if let Some(prev) = bound[idx] {
            let d = Diagnostic::new(
                Code::NsvDuplicate,
                format!("parameter `{}` is given twice", p.params[idx].name),
            )
            .at(src, a.value_span.clone(), "given again here")
            .with_label(src, prev.value_span.clone(), "first given here");
            out.push(d);
            continue;
        }
        bound[idx] = Some(a);
        if let Some(words) = &p.params[idx].keyword {
            if !words.contains(&a.value) {
                let sugg = did_you_mean(&a.value, words.iter().map(String::as_str));
                let d = Diagnostic::new(
                    Code::NsvBadKeyword,
                    format!(
                        "`{}` is not a valid `{}` of `{}`",
                        a.value, p.params[idx].name, p.name
                    ),
                )
                .at(src, a.value_span.clone(), "not one of the keywords")
                .with_note(format!("expected one of: {}", words.join(", ")));
                out.push(with_suggestion(d, src, a.value_span.clone(), sugg));
            }
        }
    }
    let missing: Vec<&str> = p
        .params
        .iter()
        .zip(&bound)
        .filter(|(_, b)| b.is_none())
        .map(|(q, _)| q.name.as_str())
        .collect();
    if !missing.is_empty() && !unknown_param {
        let list = missing
            .iter()
            .map(|m| format!("`{m}`"))
            .collect::<Vec<_>>()
            .join(", ");
        let d = Diagnostic::new(
            Code::NsvArity,
            format!(
                "step `{}` is missing {} {list}",
                p.name,
                if missing.len() == 1 {
                    "argument"
                } else {
                    "arguments"
                }
            ),
        )
        .at(src, step.op_span.clone(), "incomplete step")
        .with_note(signature(p));
        out.push(d);
    }
}

fn signature(p: &Primitive) -> String {
    format!("`{}`", print::primitive_signature(p))
}
