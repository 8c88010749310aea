//! The semantic route of grounding (`crate::semantic`): a description nothing in the scene
//! fits by its words, or whose relatives rule every candidate out, is ranked against every
//! object, fixture and sub-region of the scene. An accepted referent is a candidate with a
//! `W0202` warning (what was assumed and the scores); a rejected ranking adds its best
//! candidates to the `E0202` as notes and machine-applicable fixes ("the black bowl").
//! Without a route nothing here runs.

use super::candidates::{Candidate, Matched, WordFit};
use super::phrase::phrase_of;
use super::referents::{RefKind, Referent, World};
use super::reporter::Reporter;
use super::words::name_words;
use crate::diag::{Code, Diagnostic};
use crate::instr::ast::Description;
use crate::semantic::describe::{description, lexical, plain_doc, words, Facts};
use crate::semantic::{Decision, Option_};
use crate::vocab::KnowledgeOf;

/// How many candidates a rejected ranking offers as fixes.
const SUGGESTIONS: usize = 2;

impl<'a> World<'a> {
    /// What the route knows of `r`.
    fn facts(&self, r: &Referent) -> Facts {
        let cat = r.category.as_deref().and_then(|c| self.vocab.category(c));
        let colours: Vec<String> = r.colours.iter().cloned().collect();
        let attrs: Vec<String> = r.attrs.iter().cloned().collect();
        let nouns: Vec<String> = r.nouns.iter().map(|n| n.text.clone()).collect();
        match r.kind {
            RefKind::Entity => {
                let know = cat.and_then(|c| self.vocab.knowledge(KnowledgeOf::Category, &c.name));
                Facts {
                    name: match cat {
                        Some(c) => name_words(&c.name).join(" "),
                        None => name_words(&r.name).join(" "),
                    },
                    doc: cat.and_then(|c| c.doc.as_deref()).map(plain_doc),
                    nouns,
                    synonyms: know.map(|k| k.synonyms.clone()).unwrap_or_default(),
                    hypernyms: know.map(|k| k.hypernyms.clone()).unwrap_or_default(),
                    attrs,
                    colours,
                    glosses: know.map(|k| k.glosses.clone()).unwrap_or_default(),
                    parts: know.map(|k| k.parts.clone()).unwrap_or_default(),
                    owner: None,
                }
            }
            _ => {
                let local = match (&r.owner, r.name.len()) {
                    (Some(o), _) if r.name.starts_with(o.as_str()) => &r.name[o.len()..],
                    _ => r.name.as_str(),
                };
                Facts {
                    name: nouns
                        .first()
                        .cloned()
                        .unwrap_or_else(|| name_words(local).join(" ")),
                    nouns,
                    attrs,
                    colours,
                    owner: cat.map(|c| name_words(&c.name).join(" ")),
                    ..Facts::default()
                }
            }
        }
    }

    /// The route's decision for `d` over the scene's objects, fixtures and sub-regions;
    /// `None` without a route, or when the encoder failed (then nothing is assumed).
    fn route_decision(&self, d: &Description) -> Option<(Decision, Vec<usize>)> {
        let route = self.route?;
        let phrase = phrase_of(d);
        let said = words(&phrase);
        let colour_words: Vec<String> = self.words.colours.iter().cloned().collect();
        let mut idx = Vec::new();
        let mut options = Vec::new();
        for (i, r) in self.refs.iter().enumerate() {
            if r.kind == RefKind::TableRegion {
                continue;
            }
            let f = self.facts(r);
            idx.push(i);
            options.push(Option_ {
                key: r.name.clone(),
                group: r.owner.clone().unwrap_or_else(|| r.name.clone()),
                description: description(&f),
                lexical: lexical(&said, &f, &colour_words),
            });
        }
        let decision = route.decide(&phrase, &options, route.nouns).ok()?;
        Some((decision, idx))
    }

    /// The route for a description the words could not ground: `Ok` with the assumed
    /// referent (and a `W0202` pushed), or `Err` with the rejected ranking (for
    /// [`World::suggest_from_route`]).
    pub(super) fn semantic_match(
        &self,
        d: &Description,
        rep: &mut Reporter,
    ) -> Result<Matched, Option<Decision>> {
        let Some((decision, idx)) = self.route_decision(d) else {
            return Err(None);
        };
        let best = match decision.best() {
            Some(b) if decision.accepted => b.clone(),
            _ => return Err(Some(decision)),
        };
        let i = idx
            .into_iter()
            .find(|&i| self.refs[i].name == best.key)
            .expect("ranked options are scene referents");
        let r = &self.refs[i];
        let route = self.route.expect("a decision needs a route");
        let phrase = phrase_of(d);
        let dg = rep
            .diag(
                Code::SemanticNounPhrase,
                format!("assumed `{phrase}` is {}", r.label()),
                &d.span,
                format!("grounded by the semantic route to `{}`", r.name),
            )
            .with_note(decision.accepted_note(&route.model()))
            .with_help(format!(
                "say `{}` to ground it by its words",
                self.words_for(r)
            ));
        let dg = if rep.spans {
            dg.with_fix(rep.source, d.span.clone(), self.words_for(r), "say")
        } else {
            dg
        };
        rep.push(dg);
        Ok(Matched {
            cands: vec![Candidate {
                idx: i,
                fit: WordFit::none(),
                evidence: vec![format!("the semantic route: {}", decision.explain())],
            }],
            set_aside: vec![],
        })
    }

    /// A phrase of stdlib's words for `r`: "the black bowl", "the top drawer".
    pub(super) fn words_for(&self, r: &Referent) -> String {
        let noun = r.noun();
        let colours: Vec<&str> = r
            .colours
            .iter()
            .map(String::as_str)
            .filter(|c| !noun.split(' ').any(|w| w == *c))
            .collect();
        if r.kind == RefKind::Entity && !colours.is_empty() {
            format!("the {} {noun}", colours.join(" and "))
        } else {
            format!("the {noun}")
        }
    }

    /// Add a rejected ranking's best candidates to `dg` (the error it could not avoid).
    pub(super) fn suggest_from_route(
        &self,
        rep: &Reporter,
        d: &Description,
        decision: &Decision,
        mut dg: Diagnostic,
    ) -> Diagnostic {
        let best: Vec<&Referent> = decision
            .ranked
            .iter()
            .take(SUGGESTIONS)
            .filter_map(|s| self.refs.iter().find(|r| r.name == s.key))
            .collect();
        if best.is_empty() {
            return dg;
        }
        let listed: Vec<String> = decision
            .ranked
            .iter()
            .take(SUGGESTIONS)
            .map(|s| format!("`{}` ({:.2})", s.key, s.score))
            .collect();
        dg = dg.with_note(format!(
            "the semantic route's best candidates are {}: not assumed ({}; it needs a score of at least {:.2} and a lead of at least {:.2})",
            listed.join(", "),
            decision.explain(),
            decision.thresholds.accept,
            decision.thresholds.margin
        ));
        if rep.spans {
            for r in best {
                dg = dg.with_fix(
                    rep.source,
                    d.span.clone(),
                    self.words_for(r),
                    "did you mean",
                );
            }
        }
        dg
    }
}
