//! The [`Grounder`]: one grounding run over the draft steps of an instruction (or one loose
//! name of an external plan). Per step, in parameter order: keywords are checked against
//! the parameter's closed class (`E0305`); noun phrases are resolved (`describe`, `select`,
//! the `discourse` for pronouns) and fitted to the parameter's types (`slot_fit`); empty
//! slots are filled from the scene (`template`). A step whose one argument names several
//! things is distributed over them, in order, keeping the step's span (`E0206` if two
//! arguments are plural). A step with an error is left out (its referents are still
//! remembered, so later pronouns find them).

use super::discourse::{rel_sets, Discourse, Mention};
use super::model::{Bound, GroundArg, GroundStep, Resolution};
use super::referents::{SceneIndex, World};
use super::reporter::Reporter;
use super::typing::{fit, Fit};
use super::words::split_words;
use crate::diag::suggest::did_you_mean;
use crate::diag::{Code, Diagnostic, Severity, SourceId};
use crate::instr::ast::{ArgValue, Description, DraftStep, NounPhrase, Word};
use crate::scene::model::HOLDING;
use crate::scene::Scene;
use crate::vocab::{Param, Primitive, Term, Vocabulary};
use std::collections::BTreeSet;

/// The state of one grounding run.
pub(super) struct Grounder<'a> {
    pub(super) world: World<'a>,
    pub(super) rep: Reporter,
    pub(super) disc: Discourse,
    /// Unknown categories already noted.
    pub(super) noted_unknown: BTreeSet<String>,
    /// Things the current step's relatives named, remembered before its arguments.
    pub(super) relative_mentions: Vec<String>,
    /// The head noun of the description grounded last ("block"): what a head `one`
    /// stands for (see `anaphora`).
    pub(super) last_head: Option<String>,
    /// What the hand holds before the current step: the scene's `Holding` at the start,
    /// then what the steps' effects say (a step with `Holding(param)` takes it, one with
    /// `!Holding(param)` lets it go).
    pub(super) in_hand: Option<String>,
    /// The parameter being bound must be held (a precondition `Holding(param)`): of
    /// several things that fit, the one in the hand is meant (`N0208`).
    pub(super) held_slot: bool,
    /// What the step's earlier arguments are bound to while a later one is bound: the
    /// one mentioned last is never one of them ("put it on the left one").
    pub(super) bound_before: Vec<String>,
}

impl<'a> Grounder<'a> {
    /// `spans`: whether diagnostics point into `source` (false for an external plan's
    /// loose names, which the caller places).
    pub(super) fn new(
        scene: &'a Scene,
        vocab: &'a Vocabulary,
        index: &'a SceneIndex,
        source: SourceId,
        spans: bool,
    ) -> Self {
        Grounder {
            world: World::new(scene, vocab, index),
            rep: Reporter {
                source,
                spans,
                diags: Vec::new(),
            },
            disc: Discourse::default(),
            noted_unknown: BTreeSet::new(),
            relative_mentions: Vec::new(),
            last_head: None,
            in_hand: scene
                .init
                .iter()
                .find(|a| a.pred == HOLDING && a.args.len() == 1)
                .map(|a| a.args[0].clone()),
            held_slot: false,
            bound_before: Vec::new(),
        }
    }

    /// The things the instruction's context names, as mentions older than every step's
    /// (see [`super::ground`]). Only a noun phrase that names exactly one thing, by its
    /// words and without any warning (no semantic-route guess), becomes one: a pronoun
    /// resolved through it says so in its evidence.
    pub(super) fn remember_context(&mut self, mentions: &[NounPhrase]) {
        for said in mentions {
            self.remember_relatives(said);
            // "one black bowl sits in the middle ... put the middle one on the plate": the
            // head noun of a context mention is what a later head `one` stands for.
            if let NounPhrase::Description(d) = said {
                let head = d.words.last().map(|w| w.text.as_str());
                if let Some(h) = head.filter(|h| self.world.words.is_category_head(h)) {
                    self.last_head = Some(h.to_string());
                }
            }
            let bare = bare_head(said);
            let mut scratch = self.rep.scratch();
            let mut sets = rel_sets(&self.world, said, &mut scratch, &Discourse::default());
            let mut np = said;
            // "take hold of the drawer handle and pull it open": a part stands for its whole.
            let owner = match said {
                NounPhrase::Description(d) => part_owner(d, &self.world.words),
                _ => None,
            };
            // Then the part's owner; then, "the bowl belongs in the top drawer": a relative
            // that rules its head out says where the thing should go, not where it is, and
            // the head alone is the mention.
            for other in owner.iter().chain(&bare) {
                let unsure =
                    sets.is_err() || scratch.diags.iter().any(|d| d.severity != Severity::Note);
                if !unsure {
                    break;
                }
                scratch = self.rep.scratch();
                sets = rel_sets(&self.world, other, &mut scratch, &Discourse::default());
                np = other;
            }
            if scratch.diags.iter().any(|d| d.severity != Severity::Note) {
                continue;
            }
            let Ok(sets) = sets else { continue };
            let via_owner = owner.as_ref().is_some_and(|o| std::ptr::eq(np, o));
            if let (NounPhrase::Description(d), true) = (said, via_owner) {
                let names: Vec<String> = sets.iter().flatten().cloned().collect();
                self.part_note(d, &names);
            }
            match sets.as_slice() {
                [one] => match one.as_slice() {
                    [name] => self.disc.mentions.push(Mention {
                        name: name.clone(),
                        opened: false,
                    }),
                    // "both lights are on. turn them off": a quantified phrase names a group
                    // the plural pronouns after it refer to.
                    group if group.len() > 1 && is_quantified(np) => {
                        self.disc.last_plural = Some(group.to_vec());
                    }
                    _ => {}
                },
                // "the bulb and the led ...": one thing per conjunct is a group too.
                many if many.len() > 1 && many.iter().all(|s| s.len() == 1) => {
                    self.disc.last_plural = Some(many.iter().map(|s| s[0].clone()).collect());
                }
                _ => {}
            }
        }
    }

    /// The things the relatives of a context mention name on their own, one each ("in the
    /// top drawer" of "the bowl belongs in the top drawer"): mentions too, older than it.
    fn remember_relatives(&mut self, said: &NounPhrase) {
        let NounPhrase::Description(d) = said else {
            return;
        };
        for np in d.relatives.iter().filter_map(|c| c.np.as_ref()) {
            let mut scratch = self.rep.scratch();
            let sets = rel_sets(&self.world, np, &mut scratch, &Discourse::default());
            if scratch.diags.iter().any(|d| d.severity != Severity::Note) {
                continue;
            }
            if let Ok([one]) = sets.as_deref() {
                if let [name] = one.as_slice() {
                    self.disc.mentions.push(Mention {
                        name: name.clone(),
                        opened: false,
                    });
                }
            }
        }
    }

    pub(super) fn scene(&self) -> &'a Scene {
        self.world.scene
    }
    pub(super) fn vocab(&self) -> &'a Vocabulary {
        self.world.vocab
    }

    /// Ground one draft step: zero steps on error, several when it is distributed.
    pub(super) fn step(&mut self, step: &DraftStep) -> Vec<GroundStep> {
        let Some(prim) = self.primitive_of(step) else {
            return vec![];
        };
        let mut ok = self.slots_known(prim, step);
        // Bind each parameter in order; empty slots wait for the others.
        let mut values: Vec<Option<Vec<Bound>>> = vec![None; prim.params.len()];
        let mut missing: Vec<usize> = Vec::new();
        for (pi, p) in prim.params.iter().enumerate() {
            let arg = step
                .args
                .iter()
                .find(|a| prim.param(&a.slot).is_some_and(|q| q.name == p.name));
            match arg.map(|a| &a.value) {
                Some(ArgValue::Missing) | None => missing.push(pi),
                Some(value) => match self.bind(prim, p, value, &values) {
                    Some(bs) => values[pi] = Some(bs),
                    None => ok = false,
                },
            }
        }
        for pi in missing {
            match self.fill(step, prim, pi, &values) {
                Some(b) => values[pi] = Some(vec![b]),
                None => ok = false,
            }
        }
        if !ok {
            // Still remember what was named, so later pronouns find it.
            self.remember(prim, &values);
            return vec![];
        }
        let values: Vec<Vec<Bound>> = values.into_iter().map(|v| v.unwrap_or_default()).collect();
        self.distribute(step, prim, values)
    }

    /// The step's primitive (`E0304` with did-you-mean when the vocabulary has none).
    fn primitive_of(&mut self, step: &DraftStep) -> Option<&'a Primitive> {
        if let Some(p) = self.vocab().primitive(&step.op) {
            return Some(p);
        }
        let names: Vec<&str> = self
            .vocab()
            .primitives
            .iter()
            .map(|p| p.name.as_str())
            .collect();
        let mut d = self.rep.diag(
            Code::TypeUnknownSlot,
            format!("unknown primitive `{}`", step.op),
            &step.span,
            "in this step",
        );
        if let Some(s) = did_you_mean(&step.op, names.iter().copied()) {
            d = d.with_help(format!("did you mean `{s}`?"));
        }
        self.rep.push(d);
        None
    }

    /// False (after an `E0304` for each) if the step names parameters `prim` lacks.
    fn slots_known(&mut self, prim: &Primitive, step: &DraftStep) -> bool {
        let mut ok = true;
        for a in &step.args {
            if prim.param(&a.slot).is_none() {
                let names: Vec<&str> = prim.params.iter().map(|p| p.name.as_str()).collect();
                let d = self
                    .rep
                    .diag(
                        Code::TypeUnknownSlot,
                        format!("`{}` has no parameter `{}`", prim.name, a.slot),
                        &step.span,
                        "in this step",
                    )
                    .with_note(format!("its parameters are {}", names.join(", ")));
                self.rep.push(d);
                ok = false;
            }
        }
        ok
    }

    /// Bind parameter `p` to what the sentence said for it; `values` holds the earlier
    /// parameters' referents. `None` after reporting why it cannot be bound.
    fn bind(
        &mut self,
        prim: &Primitive,
        p: &Param,
        value: &ArgValue,
        values: &[Option<Vec<Bound>>],
    ) -> Option<Vec<Bound>> {
        match (value, &p.keyword) {
            (ArgValue::Keyword { word, span }, Some(words)) => {
                if words.contains(word) {
                    return Some(vec![keyword(word.clone(), span.clone())]);
                }
                let d = self
                    .rep
                    .diag(
                        Code::TypeKeyword,
                        format!("`{word}` is not a {} of `{}`", p.name, prim.name),
                        span,
                        "not accepted here",
                    )
                    .with_note(format!("`{}` takes one of: {}", p.name, words.join(", ")));
                self.rep.push(d);
                None
            }
            (ArgValue::Np { np, .. }, Some(words)) => {
                // A one-word noun phrase that is a keyword ("turn it left" parsed as a noun).
                if let NounPhrase::Description(d) = np {
                    if d.words.len() == 1 && words.contains(&d.words[0].text) {
                        let w = d.words[0].clone();
                        return Some(vec![keyword(w.text, w.span)]);
                    }
                }
                let d = self
                    .rep
                    .diag(
                        Code::TypeKeyword,
                        format!("`{}` of `{}` is a keyword, not a thing", p.name, prim.name),
                        &np.span(),
                        "expected a keyword",
                    )
                    .with_note(format!("`{}` takes one of: {}", p.name, words.join(", ")));
                self.rep.push(d);
                None
            }
            (ArgValue::Keyword { word, span }, None) => {
                let d = self.rep.diag(
                    Code::TypeKeyword,
                    format!(
                        "`{}` of `{}` needs a thing, not the keyword `{word}`",
                        p.name, prim.name
                    ),
                    span,
                    "a keyword here",
                );
                self.rep.push(d);
                None
            }
            (ArgValue::Np { np, via }, None) => {
                let exclude: Vec<String> = values
                    .iter()
                    .flatten()
                    .flatten()
                    .map(|b| b.name.clone())
                    .collect();
                self.held_slot = prim.pre.iter().any(|c| {
                    let l = &c.literal;
                    !l.negated && l.pred == HOLDING && l.args == [Term::Param(p.name.clone())]
                });
                self.bound_before = exclude.clone();
                let bound = self.np(np, &p.types, &exclude);
                self.held_slot = false;
                self.bound_before.clear();
                let bound = bound.and_then(|bs| match via {
                    Some(rel) if self.world.words.region_relations.contains(rel) => {
                        self.via_region(rel, bs, np)
                    }
                    _ => Ok(bs),
                });
                self.type_all(prim, p, bound.ok()?, np)
            }
            (ArgValue::Missing, _) => None,
        }
    }

    /// The grounded steps of `prim` with `values` (one list of referents per parameter):
    /// one step, or one per referent of the single plural argument (`E0206` when two
    /// arguments are plural).
    fn distribute(
        &mut self,
        step: &DraftStep,
        prim: &Primitive,
        values: Vec<Vec<Bound>>,
    ) -> Vec<GroundStep> {
        let plural: Vec<usize> = (0..values.len()).filter(|&i| values[i].len() > 1).collect();
        if plural.len() > 1 {
            let names: Vec<String> = plural
                .iter()
                .map(|&i| prim.params[i].name.clone())
                .collect();
            let d = self
                .rep
                .diag(
                    Code::GroundTwoPlurals,
                    format!("`{}` and `{}` both name several things", names[0], names[1]),
                    &step.span,
                    "in this step",
                )
                .with_help("say the steps one by one: \"put the first ... then ...\"");
            self.rep.push(d);
            self.remember(prim, &values.iter().cloned().map(Some).collect::<Vec<_>>());
            return vec![];
        }
        let n = plural.first().map(|&i| values[i].len()).unwrap_or(1);
        let mut out = Vec::new();
        for k in 0..n {
            let args = prim
                .params
                .iter()
                .enumerate()
                .map(|(i, p)| {
                    let b = if values[i].len() > 1 {
                        &values[i][k]
                    } else {
                        &values[i][0]
                    };
                    GroundArg {
                        slot: p.name.clone(),
                        value: b.name.clone(),
                        span: b.span.clone(),
                        resolution: b.resolution.clone(),
                        evidence: b.evidence.clone(),
                    }
                })
                .collect();
            out.push(GroundStep {
                op: prim.name.clone(),
                span: step.span.clone(),
                clause: step.clause,
                args,
                alternatives: step.alternatives.clone(),
            });
        }
        self.remember(prim, &values.into_iter().map(Some).collect::<Vec<_>>());
        out
    }

    /// Record a step's referents in the discourse.
    fn remember(&mut self, prim: &Primitive, values: &[Option<Vec<Bound>>]) {
        let scene = self.scene();
        let relatives = std::mem::take(&mut self.relative_mentions);
        self.disc.remember(prim, values, relatives, scene);
        for l in prim.effects.iter().filter(|l| l.pred == HOLDING) {
            let [Term::Param(param)] = l.args.as_slice() else {
                continue;
            };
            let Some(pi) = prim.params.iter().position(|p| &p.name == param) else {
                continue;
            };
            self.in_hand = match (l.negated, values[pi].as_deref()) {
                (false, Some([b])) => Some(b.name.clone()),
                (false, _) => None,
                (true, _) => None,
            };
        }
    }

    /// A relation that names a region of the entity it is said of ("under the shelf": the
    /// shelf's region declared `relation under`): each bound entity is replaced by that
    /// region of it. An entity without one is `E0205`.
    pub(super) fn via_region(
        &mut self,
        rel: &str,
        bs: Vec<Bound>,
        np: &NounPhrase,
    ) -> Result<Vec<Bound>, ()> {
        let (scene, vocab) = (self.scene(), self.vocab());
        let mut out = Vec::with_capacity(bs.len());
        for mut b in bs {
            let region = scene.entity(&b.name).and_then(|e| {
                let cat = vocab.category(&e.category)?;
                scene
                    .regions_of(&e.name)
                    .find(|r| {
                        cat.region(&r.local)
                            .is_some_and(|d| d.relations.iter().any(|x| x == rel))
                    })
                    .map(|r| r.name.clone())
            });
            match region {
                Some(r) => {
                    b.evidence
                        .push(format!("`{rel}` `{}` = its region `{r}`", b.name));
                    b.name = r;
                    out.push(b);
                }
                None => {
                    let span = b.span.clone().unwrap_or_else(|| np.span());
                    let d = self
                        .rep
                        .diag(
                            Code::GroundRelation,
                            format!("nothing is `{rel}` `{}` in this scene", b.name),
                            &span,
                            format!("has no region `{rel}` it"),
                        )
                        .with_note(format!(
                            "`{rel}` names a region of a fixture that declares one (a shelf's lower layer)"
                        ));
                    self.rep.push(d);
                    return Err(());
                }
            }
        }
        Ok(out)
    }

    /// Resolve a loose name of an external plan (`white_mug`, `left_plate`) that is not a
    /// scene name: its words (underscores are spaces) grounded like a description, then
    /// fitted to the slot's `types`. The error has no span.
    #[allow(clippy::result_large_err)] // the contract: one `Diagnostic`, as every phase reports
    pub(super) fn loose_name(
        &mut self,
        text: &str,
        types: &[String],
    ) -> Result<String, Diagnostic> {
        let words: Vec<Word> = split_words(text)
            .into_iter()
            .map(|t| Word {
                text: t,
                span: 0..0,
            })
            .collect();
        let desc = Description {
            span: 0..0,
            determiner: None,
            quantifier: None,
            ordinal: None,
            words,
            plural: false,
            relatives: vec![],
        };
        let Ok(found) = self.description(&desc, types) else {
            let first_error = self.rep.diags.iter().find(|d| d.is_error()).cloned();
            return Err(first_error.unwrap_or_else(|| {
                Diagnostic::new(
                    Code::GroundNoMatch,
                    format!("`{text}` names nothing in the scene"),
                )
            }));
        };
        let [one] = found.as_slice() else {
            return Err(Diagnostic::new(
                Code::GroundAmbiguous,
                format!("`{text}` names {} things in the scene", found.len()),
            ));
        };
        match fit(&one.name, types, &self.world) {
            Fit::Direct | Fit::No => Ok(one.name.clone()),
            Fit::Refined(r) | Fit::Lifted(r) | Fit::Driven(r) => Ok(r),
            Fit::RefineAmbiguous(rs) | Fit::DrivenAmbiguous(rs) => Err(Diagnostic::new(
                Code::GroundAmbiguous,
                format!("`{text}` could be any of {}", rs.join(", ")),
            )),
        }
    }

    /// Resolve a noun phrase for a slot accepting `want`; `exclude` are the names the
    /// step's earlier arguments are bound to (a pronoun does not refer to them).
    pub(super) fn np(
        &mut self,
        np: &NounPhrase,
        want: &[String],
        exclude: &[String],
    ) -> Result<Vec<Bound>, ()> {
        match np {
            NounPhrase::Pronoun { word, plural } => {
                self.disc
                    .pronoun(word, *plural, want, exclude, &self.world, &mut self.rep)
            }
            NounPhrase::Description(d) => {
                if let Some(r) = self.there(d, want, exclude) {
                    return r;
                }
                if let Some(r) = self.partitive(d, want, exclude) {
                    return r;
                }
                if let Some(r) = self.one_anaphora(d, want, exclude) {
                    return r;
                }
                if let Some(r) = self.demonstrative(d, want, exclude) {
                    return r;
                }
                match part_owner(d, &self.world.words) {
                    Some(owner) => self.part_or_whole(d, &owner, want, exclude),
                    None => self.description(d, want),
                }
            }
            NounPhrase::Conjunction { items, .. } => {
                let mut out = Vec::new();
                let mut ok = true;
                for it in items {
                    match self.np(it, want, exclude) {
                        Ok(bs) => out.extend(bs),
                        Err(()) => ok = false,
                    }
                }
                if ok {
                    Ok(out)
                } else {
                    Err(())
                }
            }
        }
    }
}

/// A closed-class word bound to its slot.
fn keyword(word: String, span: crate::diag::Span) -> Bound {
    Bound {
        name: word,
        span: Some(span),
        resolution: Resolution::Keyword,
        evidence: vec![],
    }
}

/// A description with a quantifier ("both lights", "all the blocks", "the two bowls").
fn is_quantified(np: &NounPhrase) -> bool {
    matches!(np, NounPhrase::Description(d) if d.quantifier.is_some())
}

impl<'a> Grounder<'a> {
    /// "the drawer handle", "its door": the part as written when something in the scene
    /// is it, else its owner, with `N0205`; when neither grounds, the errors of the phrase
    /// as written.
    fn part_or_whole(
        &mut self,
        d: &Description,
        owner: &NounPhrase,
        want: &[String],
        exclude: &[String],
    ) -> Result<Vec<Bound>, ()> {
        let (as_written, written) = self.on_scratch(|g| g.description(d, want));
        if as_written.is_ok() {
            self.rep.diags.extend(written.diags);
            return as_written;
        }
        let (whole, found) = self.on_scratch(|g| g.np(owner, want, exclude));
        match whole {
            Ok(bs) => {
                self.rep.diags.extend(found.diags);
                let names: Vec<String> = bs.iter().map(|b| b.name.clone()).collect();
                self.part_note(d, &names);
                Ok(bs)
            }
            Err(()) => {
                self.rep.diags.extend(written.diags);
                Err(())
            }
        }
    }
}

impl<'a> Grounder<'a> {
    /// Run `f` with a scratch reporter in place of the grounder's; its result and what it
    /// reported (for the caller to keep or drop).
    pub(super) fn on_scratch<T>(&mut self, f: impl FnOnce(&mut Self) -> T) -> (T, Reporter) {
        let outer = {
            let r = self.rep.scratch();
            std::mem::replace(&mut self.rep, r)
        };
        let out = f(self);
        (out, std::mem::replace(&mut self.rep, outer))
    }

    /// `N0205`: the part phrase `d` was grounded as `names`, the thing it is part of.
    fn part_note(&mut self, d: &Description, names: &[String]) {
        let names: Vec<String> = names.iter().map(|n| format!("`{n}`")).collect();
        let phrase = super::phrase::phrase_of(d);
        let dg = self
            .rep
            .diag(
                Code::PartForWhole,
                format!(
                    "`{phrase}` is read as {}, the thing it is part of",
                    names.join(" and ")
                ),
                &d.span,
                "a part standing for its whole",
            )
            .with_note("nothing in the scene is named by the part itself");
        self.rep.push(dg);
    }
}

/// A description with relatives, without them (`None` for anything else).
fn bare_head(np: &NounPhrase) -> Option<NounPhrase> {
    match np {
        NounPhrase::Description(d) if !d.relatives.is_empty() => {
            let mut bare = d.clone();
            bare.relatives.clear();
            let end = bare.words.last()?.span.end;
            bare.span = d.span.start..end;
            Some(NounPhrase::Description(bare))
        }
        _ => None,
    }
}

/// The owner a part phrase names, when `d` is one: a description whose head is a part
/// word (`word part`) with its owner said as an `of` relative ("the door of the
/// cabinet"), a possessive determiner ("its door": the pronoun), or a noun before it ("the
/// drawer handle": "the drawer").
fn part_owner(d: &Description, words: &super::words::WordClasses) -> Option<NounPhrase> {
    let head = d.words.last()?;
    if !words.is_part(&head.text) {
        return None;
    }
    if let Some(of) = d.relatives.iter().rev().find(|c| c.relation == "of") {
        return of.np.clone();
    }
    if let Some(det) = &d.determiner {
        if d.words.len() == 1 && matches!(det.text.as_str(), "its" | "their") {
            return Some(NounPhrase::Pronoun {
                word: det.clone(),
                plural: det.text == "their",
            });
        }
    }
    if d.words.len() >= 2 {
        let mut whole = d.clone();
        whole.words.pop();
        whole.span = d.span.start..whole.words.last()?.span.end;
        return Some(NounPhrase::Description(whole));
    }
    None
}
