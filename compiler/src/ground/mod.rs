//! Grounding: the noun phrases of draft steps to scene entities and regions, with
//! affordance typing and the scene-template route for slots the sentence left empty.
//!
//! Input: [`crate::instr::ast::DraftStep`]s, a [`crate::scene::Scene`], a
//! [`crate::vocab::Vocabulary`]. Output: [`GroundStep`]s plus diagnostics (`E02xx`
//! grounding, `E03xx` typing, `N02xx`/`N03xx` notes on inferences).
//!
//! Entry points: [`ground`] (draft steps of an instruction), [`types_of`] (the affordance
//! types of a scene name, for the checker's `when` guards) and [`resolve_name`] (a loose
//! name of an external plan, such as `white_mug` or `left_plate`).
//!
//! Per step, in parameter order: keywords are checked against the parameter's closed
//! class; noun phrases are resolved ([`describe`]: words, relatives, preferences,
//! positions, ordinals; pronouns from the discourse); each referent is fitted to the
//! parameter's types ([`typing`]: direct, refined to a default region, lifted to the owner);
//! empty slots are filled from the scene ([`template`]). A step whose one argument names
//! several things ("both moka pots", "the soup and the cream cheese box", "them") is
//! distributed over them, in order, keeping the step's span.
//!
//! Invariant: every [`GroundStep`] returned has every parameter of its primitive bound to
//! a name of the scene (or a keyword of the parameter's class); a step with an error in
//! any argument is left out, and the error is reported.

mod describe;
mod referents;
mod spatial;
mod template;
mod typing;
mod words;

pub use typing::types_of;

use crate::diag::{Code, Diagnostic, SourceId, Span};
use crate::instr::ast::{ArgValue, Description, DraftStep, NounPhrase, Quantifier, Word};
use crate::scene::Scene;
use crate::vocab::{Param, Primitive, Vocabulary};
use describe::{phrase_of, Cand, Reporter};
pub use referents::SceneIndex;
use referents::{RefKind, World};
use serde::Serialize;
use std::collections::BTreeSet;
use typing::Fit;
pub use words::WordClasses;

/// How an argument was resolved (shown in notes, hovers and `--explain` output).
#[derive(Clone, Debug, PartialEq, Serialize)]
#[serde(rename_all = "snake_case")]
pub enum Resolution {
    /// The words of the noun phrase picked it out.
    Words,
    /// A pronoun or ellipsis resolved from the discourse ("it" = the last object).
    Discourse,
    /// Filled from what the scene affords (the paper's template route).
    SceneTemplate,
    /// A closed-class keyword (relation, direction).
    Keyword,
}

/// One bound argument of a grounded step.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct GroundArg {
    /// Parameter name of the primitive.
    pub slot: String,
    /// Scene name (entity or full region name) or keyword.
    pub value: String,
    /// The words of the instruction it came from, if any.
    pub span: Option<Span>,
    pub resolution: Resolution,
    /// Facts that singled it out ("category plate", "initialised in plate_left_region").
    pub evidence: Vec<String>,
}

/// A primitive step with every argument bound to a scene name.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct GroundStep {
    pub op: String,
    pub span: Span,
    pub clause: usize,
    pub args: Vec<GroundArg>,
}

impl GroundStep {
    pub fn arg(&self, slot: &str) -> Option<&str> {
        self.args
            .iter()
            .find(|a| a.slot == slot)
            .map(|a| a.value.as_str())
    }
}

/// Ground draft steps in a scene. Never panics; every problem is a diagnostic whose
/// primary span points into `source` (the instruction) and whose secondary labels point
/// into `scene.source` when it is set.
pub fn ground(
    steps: &[DraftStep],
    scene: &Scene,
    vocab: &Vocabulary,
    source: SourceId,
) -> (Vec<GroundStep>, Vec<Diagnostic>) {
    ground_indexed(steps, scene, vocab, &SceneIndex::new(scene, vocab), source)
}

/// [`ground`] with the scene's index built beforehand (`index` must come from `scene` and
/// `vocab`): what a caller grounding many instructions in one scene uses.
pub fn ground_indexed(
    steps: &[DraftStep],
    scene: &Scene,
    vocab: &Vocabulary,
    index: &SceneIndex,
    source: SourceId,
) -> (Vec<GroundStep>, Vec<Diagnostic>) {
    let mut g = Grounder::new(scene, vocab, index, source, true);
    let mut out = Vec::new();
    for (i, s) in steps.iter().enumerate() {
        out.extend(g.step(i, s));
    }
    (out, g.rep.diags)
}

/// Resolve a loose name of an external plan (`white_mug`, `left_plate`, `basket`) for a
/// slot accepting `types` (empty: any). An exact scene name wins as it is; otherwise the
/// underscores are read as spaces and the words are grounded like a noun phrase, and a
/// whole entity is refined to its default region when the slot needs it. The error has no
/// span: the caller knows where the name was written.
#[allow(clippy::result_large_err)] // the contract: one `Diagnostic`, as every phase reports
pub fn resolve_name(
    text: &str,
    types: &[String],
    scene: &Scene,
    vocab: &Vocabulary,
) -> Result<String, Diagnostic> {
    resolve_name_indexed(text, types, scene, vocab, &SceneIndex::new(scene, vocab))
}

/// [`resolve_name`] with the scene's index built beforehand (`index` must come from `scene`
/// and `vocab`): a plan with many loose names builds it once.
#[allow(clippy::result_large_err)]
pub fn resolve_name_indexed(
    text: &str,
    types: &[String],
    scene: &Scene,
    vocab: &Vocabulary,
    index: &SceneIndex,
) -> Result<String, Diagnostic> {
    if scene.has_name(text) {
        return Ok(text.to_string());
    }
    let mut g = Grounder::new(scene, vocab, index, SourceId::default(), false);
    let words: Vec<Word> = words::split_words(text)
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
    let first_error = |g: &Grounder| g.rep.diags.iter().find(|d| d.is_error()).cloned();
    let Ok(found) = g.description(&desc, types) else {
        return Err(first_error(&g).unwrap_or_else(|| {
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
    match typing::fit(&one.name, types, &g.world) {
        Fit::Direct | Fit::No => Ok(one.name.clone()),
        Fit::Refined(r) | Fit::Lifted(r) => Ok(r),
        Fit::RefineAmbiguous(rs) => Err(Diagnostic::new(
            Code::GroundAmbiguous,
            format!("`{text}` could be any of {}", rs.join(", ")),
        )),
    }
}

/// A referent bound to a slot.
#[derive(Clone, Debug)]
struct Bound {
    name: String,
    span: Option<Span>,
    resolution: Resolution,
    evidence: Vec<String>,
}

#[derive(Clone, Debug)]
struct Mention {
    name: String,
    /// A step made it open (it is "the last opened container").
    opened: bool,
}

/// What earlier steps talked about.
#[derive(Clone, Debug, Default)]
struct Discourse {
    mentions: Vec<Mention>,
    /// The objects acted on by the last step (its first parameter).
    last_object: Vec<String>,
    /// The last group of several things ("both moka pots").
    last_plural: Option<Vec<String>>,
    /// The stack the last step made, `(top, base)`: it put one movable object on another
    /// ("stack the left bowl on the right bowl"). "them" after it is the stack, which is
    /// moved by moving its base ("... and place them in the tray").
    last_stack: Option<(String, String)>,
    /// The last step's object could not be grounded: a pronoun after it is not guessed
    /// (its error was already reported).
    last_failed: bool,
}

struct Grounder<'a> {
    world: World<'a>,
    rep: Reporter,
    disc: Discourse,
    /// Unknown categories already noted.
    noted_unknown: BTreeSet<String>,
    /// Things the current step's relatives named, remembered before its arguments.
    relative_mentions: Vec<String>,
}

/// What a step needs of its argument slots.
fn slot_types(p: &Param) -> &[String] {
    &p.types
}

impl<'a> Grounder<'a> {
    fn new(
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
        }
    }

    fn scene(&self) -> &'a Scene {
        self.world.scene
    }
    fn vocab(&self) -> &'a Vocabulary {
        self.world.vocab
    }

    /// Ground one draft step: zero steps on error, several when it is distributed.
    fn step(&mut self, _index: usize, step: &DraftStep) -> Vec<GroundStep> {
        let Some(prim) = self.vocab().primitive(&step.op) else {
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
            if let Some(s) = crate::diag::suggest::did_you_mean(&step.op, names.iter().copied()) {
                d = d.with_help(format!("did you mean `{s}`?"));
            }
            self.rep.push(d);
            return vec![];
        };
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
        // Bind each parameter in order; empty slots wait for the others.
        let mut values: Vec<Option<Vec<Bound>>> = vec![None; prim.params.len()];
        let mut missing: Vec<usize> = Vec::new();
        for (pi, p) in prim.params.iter().enumerate() {
            let arg = step
                .args
                .iter()
                .find(|a| prim.param(&a.slot).is_some_and(|q| q.name == p.name));
            let value = arg.map(|a| &a.value);
            match (value, &p.keyword) {
                (Some(ArgValue::Keyword { word, span }), Some(words)) => {
                    if words.contains(word) {
                        values[pi] = Some(vec![Bound {
                            name: word.clone(),
                            span: Some(span.clone()),
                            resolution: Resolution::Keyword,
                            evidence: vec![],
                        }]);
                    } else {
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
                        ok = false;
                    }
                }
                (Some(ArgValue::Np { np, .. }), Some(words)) => {
                    // A one-word noun phrase that is a keyword ("turn it left" parsed as a noun).
                    let single = match np {
                        NounPhrase::Description(d)
                            if d.words.len() == 1 && words.contains(&d.words[0].text) =>
                        {
                            Some(d.words[0].clone())
                        }
                        _ => None,
                    };
                    match single {
                        Some(w) => {
                            values[pi] = Some(vec![Bound {
                                name: w.text,
                                span: Some(w.span),
                                resolution: Resolution::Keyword,
                                evidence: vec![],
                            }])
                        }
                        None => {
                            let d = self
                                .rep
                                .diag(
                                    Code::TypeKeyword,
                                    format!(
                                        "`{}` of `{}` is a keyword, not a thing",
                                        p.name, prim.name
                                    ),
                                    &np.span(),
                                    "expected a keyword",
                                )
                                .with_note(format!(
                                    "`{}` takes one of: {}",
                                    p.name,
                                    words.join(", ")
                                ));
                            self.rep.push(d);
                            ok = false;
                        }
                    }
                }
                (Some(ArgValue::Keyword { word, span }), None) => {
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
                    ok = false;
                }
                (Some(ArgValue::Np { np, via }), None) => {
                    let exclude: Vec<String> = values
                        .iter()
                        .flatten()
                        .flatten()
                        .map(|b| b.name.clone())
                        .collect();
                    let bound = self
                        .np(np, slot_types(p), &exclude)
                        .and_then(|bs| match via {
                            Some(rel) if self.world.words.region_relations.contains(rel) => {
                                self.via_region(rel, bs, np)
                            }
                            _ => Ok(bs),
                        });
                    match bound {
                        Ok(bs) => match self.type_all(prim, p, bs, np) {
                            Some(bs) => values[pi] = Some(bs),
                            None => ok = false,
                        },
                        Err(()) => ok = false,
                    }
                }
                (Some(ArgValue::Missing) | None, _) => missing.push(pi),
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
            });
        }
        self.remember(prim, &values.into_iter().map(Some).collect::<Vec<_>>());
        out
    }

    /// A relation that names a region of the entity it is said of ("under the shelf": the
    /// shelf's region declared `relation under`): each bound entity is replaced by that
    /// region of it. An entity without one is `E0205`.
    fn via_region(&mut self, rel: &str, bs: Vec<Bound>, np: &NounPhrase) -> Result<Vec<Bound>, ()> {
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

    /// Record a step's referents in the discourse.
    fn remember(&mut self, prim: &Primitive, values: &[Option<Vec<Bound>>]) {
        for name in std::mem::take(&mut self.relative_mentions) {
            self.disc.mentions.push(Mention {
                name,
                opened: false,
            });
        }
        let mut first_object = true;
        for (pi, p) in prim.params.iter().enumerate() {
            if p.keyword.is_some() {
                continue;
            }
            let Some(bs) = &values[pi] else {
                if first_object {
                    self.disc.last_object.clear();
                    self.disc.last_failed = true;
                }
                first_object = false;
                continue;
            };
            let opened = prim.effects.iter().any(|l| {
                !l.negated
                    && l.pred == "Open"
                    && l.args == [crate::vocab::Term::Param(p.name.clone())]
            });
            for b in bs {
                self.disc.mentions.push(Mention {
                    name: b.name.clone(),
                    opened,
                });
            }
            if first_object {
                self.disc.last_object = bs.iter().map(|b| b.name.clone()).collect();
                self.disc.last_failed = false;
                first_object = false;
            }
            if bs.len() > 1 {
                self.disc.last_plural = Some(bs.iter().map(|b| b.name.clone()).collect());
            }
        }
        self.disc.last_stack = self.stack_made(prim, values);
    }

    /// `(top, base)` if the step puts one movable object on another: an effect
    /// `On(a, b)` with each parameter bound to a single object of the scene.
    fn stack_made(
        &self,
        prim: &Primitive,
        values: &[Option<Vec<Bound>>],
    ) -> Option<(String, String)> {
        let single = |param: &str| {
            let pi = prim.params.iter().position(|p| p.name == param)?;
            match values.get(pi)?.as_deref()? {
                [b] => self
                    .scene()
                    .entity(&b.name)
                    .filter(|e| e.kind == crate::scene::model::EntityKind::Object)
                    .map(|e| e.name.clone()),
                _ => None,
            }
        };
        prim.effects
            .iter()
            .find_map(|l| match (l.negated, l.pred.as_str(), l.args.as_slice()) {
                (false, "On", [crate::vocab::Term::Param(a), crate::vocab::Term::Param(b)]) => {
                    Some((single(a)?, single(b)?))
                }
                _ => None,
            })
    }

    /// Resolve a noun phrase for a slot accepting `want`; `exclude` are the names the
    /// step's earlier arguments are bound to (a pronoun does not refer to them).
    fn np(
        &mut self,
        np: &NounPhrase,
        want: &[String],
        exclude: &[String],
    ) -> Result<Vec<Bound>, ()> {
        match np {
            NounPhrase::Pronoun { word, plural } => self.pronoun(word, *plural, want, exclude),
            NounPhrase::Description(d) => self.description(d, want),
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

    fn pronoun(
        &mut self,
        word: &Word,
        plural: bool,
        want: &[String],
        exclude: &[String],
    ) -> Result<Vec<Bound>, ()> {
        if plural {
            if let Some((top, base)) = self.disc.last_stack.clone() {
                return Ok(vec![Bound {
                    name: base.clone(),
                    span: Some(word.span.clone()),
                    resolution: Resolution::Discourse,
                    evidence: vec![format!(
                        "`{}` = the stack just made (`{top}` on `{base}`), carried by its base",
                        word.text
                    )],
                }]);
            }
            if let Some(group) = self.disc.last_plural.clone() {
                return Ok(group
                    .into_iter()
                    .map(|n| Bound {
                        name: n,
                        span: Some(word.span.clone()),
                        resolution: Resolution::Discourse,
                        evidence: vec![format!(
                            "`{}` = the things named together before",
                            word.text
                        )],
                    })
                    .collect());
            }
            let d = self
                .rep
                .diag(
                    Code::GroundNoAntecedent,
                    format!("`{}` has nothing to refer to", word.text),
                    &word.span,
                    "no group of things was named before",
                )
                .with_help("name the things, e.g. \"both moka pots\"");
            self.rep.push(d);
            return Err(());
        }
        if self.disc.last_failed {
            // What "it" means was not grounded: its error is already reported.
            return Err(());
        }
        let fits = |n: &str| {
            !exclude.iter().any(|e| e == n) && typing::fit(n, want, &self.world) != Fit::No
        };
        let pick = self
            .disc
            .last_object
            .last()
            .filter(|n| fits(n))
            .map(|n| (n.clone(), "the last thing acted on".to_string()))
            .or_else(|| {
                self.disc
                    .mentions
                    .iter()
                    .rev()
                    .find(|m| fits(&m.name))
                    .map(|m| {
                        let t = if want.is_empty() {
                            "".to_string()
                        } else {
                            format!(" that is {}", want.join(" or "))
                        };
                        (m.name.clone(), format!("the last thing mentioned{t}"))
                    })
            });
        match pick {
            Some((n, why)) => Ok(vec![Bound {
                name: n,
                span: Some(word.span.clone()),
                resolution: Resolution::Discourse,
                evidence: vec![format!("`{}` = {why}", word.text)],
            }]),
            None => {
                let mut d = self.rep.diag(
                    Code::GroundNoAntecedent,
                    format!("`{}` has nothing to refer to", word.text),
                    &word.span,
                    if self.disc.mentions.is_empty() {
                        "nothing was mentioned before".to_string()
                    } else {
                        format!("nothing mentioned before is {}", want.join(" or "))
                    },
                );
                if !self.disc.mentions.is_empty() {
                    let named: Vec<String> = self
                        .disc
                        .mentions
                        .iter()
                        .map(|m| format!("`{}`", m.name))
                        .collect::<BTreeSet<_>>()
                        .into_iter()
                        .collect();
                    d = d.with_note(format!("mentioned before: {}", named.join(", ")));
                }
                d = d.with_help("name the thing instead of using a pronoun");
                self.rep.push(d);
                Err(())
            }
        }
    }

    /// Resolve a description to as many referents as it asks for.
    fn description(&mut self, d: &Description, want: &[String]) -> Result<Vec<Bound>, ()> {
        let disc = self.disc.clone();
        let mut named: Vec<String> = Vec::new();
        let m = {
            // Things a relative names on its own ("the bowl in the top drawer") become
            // mentions too: "... and close it" may mean the drawer.
            let mut rel = |w: &World<'a>, np: &NounPhrase, rep: &mut Reporter| {
                let r = rel_sets(w, np, rep, &disc);
                if let Ok(sets) = &r {
                    named.extend(sets.iter().filter(|s| s.len() == 1).map(|s| s[0].clone()));
                }
                r
            };
            self.world.match_description(d, &mut self.rep, &mut rel)
        };
        self.relative_mentions.extend(named);
        let m = m?;
        let mut cands = m.cands;
        let asked: Option<usize> = match d.quantifier {
            Some(Quantifier::Both) => Some(2),
            Some(Quantifier::Count(k)) => Some(k as usize),
            Some(Quantifier::All) => None,
            None if d.plural => None,
            None => Some(1),
        };
        let scene = self.scene();
        if let Some(k) = asked {
            if cands.len() > k {
                // Let the slot's types decide ("open the drawer": only drawers are Openable).
                let typed: Vec<Cand> = cands
                    .iter()
                    .filter(|c| {
                        typing::fit(&self.world.refs[c.idx].name, want, &self.world) != Fit::No
                    })
                    .cloned()
                    .collect();
                if typed.len() == k {
                    cands = typed
                        .into_iter()
                        .map(|mut c| {
                            c.evidence
                                .push(format!("the only one that is {}", want.join(" or ")));
                            c
                        })
                        .collect();
                } else {
                    let shown = if typed.len() > k {
                        typed
                    } else {
                        cands.clone()
                    };
                    // A definite description of one thing prefers the one the instruction
                    // talked about last ("open the bottom drawer ... then close the drawer").
                    let salient = (k == 1)
                        .then(|| {
                            self.disc.mentions.iter().rev().find_map(|m| {
                                shown.iter().find(|c| self.world.refs[c.idx].name == m.name)
                            })
                        })
                        .flatten()
                        .cloned();
                    match salient {
                        Some(mut c) => {
                            c.evidence.push("the one mentioned last".to_string());
                            cands = vec![c];
                        }
                        None => {
                            self.report_ambiguous(d, &shown, k);
                            return Err(());
                        }
                    }
                }
            }
            if cands.len() < k {
                let phrase = phrase_of(d);
                let mut dg = self.rep.diag(
                    Code::GroundCount,
                    format!(
                        "`{phrase}` asks for {k} things, but {} fit{} in the scene",
                        cands.len(),
                        if cands.len() == 1 { "s" } else { "" }
                    ),
                    &d.span,
                    format!("{} found", cands.len()),
                );
                for c in &cands {
                    dg = dg.with_note(format!("{} fits", self.world.refs[c.idx].label()));
                }
                self.rep.push(dg);
                return Err(());
            }
        }
        // Notes for decisions made by preferences, and for unknown categories.
        if cands.len() == 1 && !m.set_aside.is_empty() {
            let chosen = &self.world.refs[cands[0].idx];
            let others: Vec<String> = m
                .set_aside
                .iter()
                .map(|(i, why)| format!("`{}` ({why})", self.world.refs[*i].name))
                .collect();
            let dg = self
                .rep
                .diag(
                    Code::GroundPreferred,
                    format!("`{}` is taken to be `{}`", phrase_of(d), chosen.name),
                    &d.span,
                    "resolved by preference",
                )
                .with_note(format!("rather than {}", others.join(", ")))
                .with_help("add a word if you meant another one");
            if m.set_aside.iter().any(|(_, w)| w.starts_with("it is also")) {
                self.rep.push(dg);
            }
        }
        let mut out = Vec::new();
        for c in cands {
            let r = &self.world.refs[c.idx];
            if r.unknown_category {
                let cat = scene
                    .entity(&r.name)
                    .map(|e| e.category.clone())
                    .unwrap_or_default();
                if self.noted_unknown.insert(cat.clone()) {
                    let dg = self
                        .rep
                        .diag(Code::GroundUnknownCategory, format!("category `{cat}` is not in stdlib: `{}` was matched by the words of its name", r.name), &d.span, "grounded by name")
                        .with_help(format!("declare `category {cat}: ... {{ noun ... }}` in a .nsv file to give it nouns and affordances"));
                    self.rep.push(dg);
                }
            }
            out.push(Bound {
                name: r.name.clone(),
                span: Some(d.span.clone()),
                resolution: Resolution::Words,
                evidence: c.evidence,
            });
        }
        Ok(out)
    }

    /// E0201: several things fit where `k` were asked for.
    fn report_ambiguous(&mut self, d: &Description, cands: &[Cand], k: usize) {
        let phrase = phrase_of(d);
        let w = &self.world;
        let mut dg = self.rep.diag(
            Code::GroundAmbiguous,
            if k == 1 {
                format!("`{phrase}` could mean {} things in the scene", cands.len())
            } else {
                format!("`{phrase}` asks for {k} things, but {} fit", cands.len())
            },
            &d.span,
            "ambiguous",
        );
        let said: Vec<String> = d.words.iter().map(|w| w.text.clone()).collect();
        let insert_at = describe::split_of(d)
            .words
            .first()
            .map(|w| w.span.start)
            .unwrap_or(d.span.start);
        let mut helps = Vec::new();
        let idxs: Vec<usize> = cands.iter().map(|c| c.idx).collect();
        for c in cands {
            let r = &w.refs[c.idx];
            let mut facts = Vec::new();
            if let Some((ai, a)) = w.location(&r.name) {
                facts.push(format!("starts at `{a}`"));
                if let (Some(src), Some(sp), true) =
                    (w.scene.source, w.scene.init_span(ai), self.rep.spans)
                {
                    dg = dg.with_label(src, sp, format!("`{}` starts here", r.name));
                }
            } else if let (Some(src), Some(sp), true) =
                (w.scene.source, w.scene.decl_span(&r.name), self.rep.spans)
            {
                dg = dg.with_label(src, sp, format!("`{}` is declared here", r.name));
            }
            if !r.colours.is_empty() {
                facts.push(r.colours.iter().cloned().collect::<Vec<_>>().join(" and "));
            }
            if let Some((_, p)) = w.position(&r.name) {
                facts.push(format!("at x {:.2}, y {:.2}", p[0], p[1]));
            }
            dg = dg.with_note(format!("{}: {}", r.label(), facts.join(", ")));
            let others: Vec<usize> = idxs.iter().copied().filter(|&o| o != c.idx).collect();
            if let Some((before, after)) = spatial::distinguishing(w, c.idx, &others, &said) {
                let mut fixed = d.clone();
                if let Some(b) = &before {
                    fixed.words.insert(
                        0,
                        Word {
                            text: b.clone(),
                            span: 0..0,
                        },
                    );
                }
                let mut text = phrase_of(&fixed);
                if let Some(a) = &after {
                    text = format!("{text} {a}");
                }
                helps.push(format!("`{text}` for `{}`", r.name));
                if self.rep.spans {
                    let source = self.rep.source;
                    dg = match (before, after) {
                        (Some(b), _) => dg.with_fix(
                            source,
                            insert_at..insert_at,
                            format!("{b} "),
                            format!("to mean `{}`", r.name),
                        ),
                        (None, Some(a)) => dg.with_fix(
                            source,
                            d.span.end..d.span.end,
                            format!(" {a}"),
                            format!("to mean `{}`", r.name),
                        ),
                        (None, None) => dg,
                    };
                }
            }
        }
        if !helps.is_empty() {
            dg = dg.with_help(format!("say {}", helps.join(", or ")));
        } else {
            dg = dg.with_help("add a colour, a position (left, right, front, back) or where it is (\"on the plate\")");
        }
        // The fix suggestions are alternatives: keep them, the help lists them.
        self.rep.push(dg);
    }

    /// Fit each referent to the parameter's types (refining or lifting); errors are
    /// reported and give `None`.
    fn type_all(
        &mut self,
        prim: &Primitive,
        p: &Param,
        bs: Vec<Bound>,
        np: &NounPhrase,
    ) -> Option<Vec<Bound>> {
        let mut out = Vec::new();
        let mut ok = true;
        for mut b in bs {
            match typing::fit(&b.name, &p.types, &self.world) {
                Fit::Direct => out.push(b),
                Fit::Refined(r) => {
                    b.evidence.push(format!(
                        "`{}` is where things go when `{}` is named as a {}",
                        r,
                        b.name,
                        p.types.join(" or ")
                    ));
                    b.name = r;
                    out.push(b);
                }
                Fit::Lifted(o) => {
                    b.evidence.push(format!(
                        "`{}` belongs to `{o}`, which is {}",
                        b.name,
                        p.types.join(" or ")
                    ));
                    b.name = o;
                    out.push(b);
                }
                Fit::RefineAmbiguous(rs) => {
                    ok = false;
                    let span = b.span.clone().unwrap_or_else(|| np.span());
                    let mut dg = self
                        .rep
                        .diag(
                            Code::GroundAmbiguous,
                            format!(
                                "which part of `{}`? {} of its regions are {}",
                                b.name,
                                rs.len(),
                                p.types.join(" or ")
                            ),
                            &span,
                            "ambiguous",
                        )
                        .with_note(format!("`{}` needs {}", prim.name, p.types.join(" or ")));
                    let owner_noun = self
                        .world
                        .get(&b.name)
                        .map(|r| r.noun())
                        .unwrap_or_default();
                    let mut helps = Vec::new();
                    for r in &rs {
                        if let Some(rr) = self.world.get(r) {
                            let text = format!("the {} of the {owner_noun}", rr.noun());
                            helps.push(format!("`{text}`"));
                            if self.rep.spans {
                                dg = dg.with_fix(
                                    self.rep.source,
                                    span.clone(),
                                    text,
                                    format!("to mean `{r}`"),
                                );
                            }
                        }
                    }
                    dg = dg.with_help(format!("say {}", helps.join(" or ")));
                    self.rep.push(dg);
                }
                Fit::No => {
                    ok = false;
                    let span = b.span.clone().unwrap_or_else(|| np.span());
                    self.report_type(prim, p, &b.name, &span);
                }
            }
        }
        ok.then_some(out)
    }

    /// E0301: `name` lacks the types of `p`.
    fn report_type(&mut self, prim: &Primitive, p: &Param, name: &str, span: &Span) {
        let scene = self.scene();
        let vocab = self.vocab();
        let have = self.world.types_of(name);
        let want = p.types.join(" or ");
        let what = self
            .world
            .get(name)
            .map(|r| r.label())
            .unwrap_or_else(|| format!("`{name}`"));
        let mut dg = self
            .rep
            .diag(
                Code::TypeMismatch,
                format!(
                    "`{}` needs its {} to be {want}, but {what} is not",
                    prim.name, p.name,
                ),
                span,
                format!("not {want}"),
            )
            .with_note(format!("`{name}` is {}", have.join(", ")));
        // A default region the category declares but the scene lacks.
        if let Some(e) = scene.entity(name) {
            if let Some(c) = vocab.category(&e.category) {
                for r in &c.regions {
                    if r.default_for.iter().any(|t| p.types.contains(t))
                        && scene.region(&format!("{name}_{}", r.name)).is_none()
                    {
                        dg = dg.with_note(format!("its category has a region `{}` for that, but the scene does not declare `{name}_{}`", r.name, r.name));
                    }
                }
            }
        }
        let fitting: Vec<String> = self
            .world
            .refs
            .iter()
            .filter(|r| r.kind != RefKind::TableRegion)
            .filter(|r| typing::satisfies(&self.world.types_of(&r.name), &p.types, vocab))
            .map(|r| r.label())
            .collect();
        if fitting.is_empty() {
            dg = dg.with_help(format!("nothing in this scene is {want}"));
        } else {
            let more = if fitting.len() > 6 {
                format!(" and {} more", fitting.len() - 6)
            } else {
                String::new()
            };
            dg = dg.with_help(format!(
                "things in this scene that are {want}: {}{more}",
                fitting
                    .iter()
                    .take(6)
                    .cloned()
                    .collect::<Vec<_>>()
                    .join(", ")
            ));
        }
        self.rep.push(dg);
    }

    /// Fill an empty slot from the scene (the template route).
    fn fill(
        &mut self,
        step: &DraftStep,
        prim: &Primitive,
        pi: usize,
        values: &[Option<Vec<Bound>>],
    ) -> Option<Bound> {
        template::fill(self, step, prim, pi, values)
    }
}

/// The candidate sets a relative's noun phrase names: one set per conjunct ("between the
/// plate and the ramekin" gives two).
fn rel_sets<'a>(
    w: &World<'a>,
    np: &NounPhrase,
    rep: &mut Reporter,
    disc: &Discourse,
) -> Result<Vec<Vec<String>>, ()> {
    match np {
        NounPhrase::Pronoun { word, plural } => {
            let group: Vec<String> = if *plural {
                disc.last_plural.clone().unwrap_or_default()
            } else {
                disc.last_object
                    .last()
                    .cloned()
                    .or_else(|| disc.mentions.last().map(|m| m.name.clone()))
                    .into_iter()
                    .collect()
            };
            if group.is_empty() {
                let d = rep.diag(
                    Code::GroundNoAntecedent,
                    format!("`{}` has nothing to refer to", word.text),
                    &word.span,
                    "nothing was mentioned before",
                );
                rep.push(d);
                return Err(());
            }
            Ok(if *plural {
                group.into_iter().map(|g| vec![g]).collect()
            } else {
                vec![group]
            })
        }
        NounPhrase::Description(d) => {
            let m =
                w.match_description(d, rep, &mut |w2, np2, rep2| rel_sets(w2, np2, rep2, disc))?;
            let names: Vec<String> = m.cands.iter().map(|c| w.refs[c.idx].name.clone()).collect();
            if d.plural || matches!(d.quantifier, Some(Quantifier::Both | Quantifier::Count(_))) {
                // "between the plates": one set per thing.
                Ok(names.into_iter().map(|n| vec![n]).collect())
            } else {
                Ok(vec![names])
            }
        }
        NounPhrase::Conjunction { items, .. } => {
            let mut out = Vec::new();
            for it in items {
                out.extend(rel_sets(w, it, rep, disc)?);
            }
            Ok(out)
        }
    }
}
