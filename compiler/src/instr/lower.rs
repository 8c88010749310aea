//! Lowering: each clause through the lexicon's frames to one draft step.
//!
//! A frame `OP = VERB item...` matches a clause whose verb class is VERB when its items
//! consume the clause: the first slot takes the direct object; `WORD slot` takes a
//! complement of relation class WORD and binds its noun phrase (or leaves the slot Missing
//! when the relation stood alone as a particle, "put the bowl inside"); a lone `WORD` needs
//! a particle or bare relation of that class ("turn the stove on"); `slot slot` takes a
//! complement whose relation is a keyword of the first (a relation keyword of `place_rel`)
//! and binds its noun phrase to the second; a lone keyword slot takes a particle
//! ("turn it left"). Every complement must be consumed; unused particles are reported.
//! Among the frames that match, the one leaving fewest particles unused and fewest slots
//! Missing wins, then the first written. Parameters no item names are Missing.
//!
//! No picks are inserted and conjunctions are not distributed: that needs the scene.

use super::ast::*;
use super::index::{FrameShape, Index, Item};
use crate::diag::{Code, Diagnostic, SourceId};
use crate::vocab::{Primitive, Vocabulary};

pub fn lower(
    ix: &Index,
    ins: &Instruction,
    vocab: &Vocabulary,
    source: SourceId,
) -> (Vec<DraftStep>, Vec<Diagnostic>) {
    let mut steps = Vec::new();
    let mut diags = Vec::new();
    let mut reported_ops: Vec<String> = Vec::new();
    for (ci, clause) in ins.clauses.iter().enumerate() {
        let pclasses: Vec<_> = clause
            .particles
            .iter()
            .map(|p| particle_classes(ix, p))
            .collect();
        let mut best: Option<(usize, usize, &FrameShape, &Primitive, Bound)> = None;
        for f in ix.frames_for(&clause.verb.class) {
            let Some(prim) = vocab.primitive(&f.op) else {
                if !reported_ops.contains(&f.op) {
                    reported_ops.push(f.op.clone());
                    diags.push(
                        Diagnostic::new(
                            Code::FrameUnknownPrimitive,
                            format!("the lexicon's frame for `{}` names primitive `{}`, which the vocabulary does not declare", f.verb, f.op),
                        )
                        .at(source, clause.verb.span.clone(), "this verb uses the frame"),
                    );
                }
                continue;
            };
            if let Some(b) = match_frame(f, prim, clause, &pclasses) {
                let unused = (0..clause.particles.len())
                    .filter(|&p| p >= 64 || b.used & (1 << p) == 0)
                    .count();
                let missing = b.missing;
                if best
                    .as_ref()
                    .is_none_or(|(u, m, ..)| (unused, missing) < (*u, *m))
                {
                    best = Some((unused, missing, f, prim, b));
                }
            }
        }
        let Some((_, _, frame, prim, bound)) = best else {
            let frames: Vec<&FrameShape> = ix.frames_for(&clause.verb.class).collect();
            diags.push(no_frame(ix, clause, &frames, vocab, source));
            continue;
        };
        let mut dangling = false;
        for (i, p) in clause.particles.iter().enumerate() {
            if i < 64 && bound.used & (1 << i) != 0 {
                continue;
            }
            let entry = ix.lookup_text(&p.text);
            let is_relation = entry.is_some_and(|e| e.relation.is_some() && e.particle.is_none());
            if is_relation {
                dangling = true;
                diags.push(
                    Diagnostic::new(
                        Code::DanglingPreposition,
                        format!("`{}` has no noun phrase after it", p.text),
                    )
                    .at(source, p.span.clone(), format!("{} what?", p.text))
                    .with_label(source, clause.span.clone(), "in this clause"),
                );
            } else {
                diags.push(
                    Diagnostic::new(
                        Code::IgnoredParticle,
                        format!(
                            "`{}` does not change what `{}` does here",
                            p.text, clause.verb.text
                        ),
                    )
                    .at(source, p.span.clone(), "ignored"),
                );
            }
        }
        if dangling {
            continue;
        }
        let args = prim
            .params
            .iter()
            .map(|param| {
                let value = bound
                    .binds
                    .iter()
                    .find(|(name, _)| {
                        *name == param.name || param.aliases.iter().any(|a| a == name)
                    })
                    .map(|(_, v)| v.to_arg())
                    .unwrap_or(ArgValue::Missing);
                DraftArg {
                    slot: param.name.clone(),
                    value,
                }
            })
            .collect();
        steps.push(DraftStep {
            op: frame.op.clone(),
            span: clause.span.clone(),
            clause: ci,
            args,
            alternatives: frame.alternatives.clone(),
        });
        // "grab and raise the cube": two verbs of one primitive over one object, one step.
        let n = steps.len();
        if n >= 2
            && ci > 0
            && ins.clauses[ci - 1].shares_object
            && steps[n - 2].clause == ci - 1
            && steps[n - 2].op == steps[n - 1].op
        {
            let first = steps.remove(n - 2);
            diags.push(
                Diagnostic::new(
                    Code::OneActionTwoVerbs,
                    format!(
                        "`{}` and `{}` name one action here: one `{}` step",
                        ins.clauses[ci - 1].verb.text,
                        clause.verb.text,
                        first.op
                    ),
                )
                .at(source, first.span.clone(), "the same action"),
            );
        }
    }
    (steps, diags)
}

/// A slot's value, borrowed from the clause until the best frame is known.
#[derive(Clone, Copy)]
enum Val<'c> {
    /// A noun phrase, and the relation class of the complement it came in.
    Np(&'c NounPhrase, Option<&'c str>),
    Keyword(&'c str, &'c crate::diag::Span),
    Missing,
}

impl Val<'_> {
    fn to_arg(self) -> ArgValue {
        match self {
            Val::Np(np, via) => ArgValue::Np {
                np: np.clone(),
                via: via.map(str::to_string),
            },
            Val::Keyword(word, span) => ArgValue::Keyword {
                word: word.to_string(),
                span: span.clone(),
            },
            Val::Missing => ArgValue::Missing,
        }
    }
}

struct Bound<'f, 'c> {
    binds: Vec<(&'f str, Val<'c>)>,
    /// Particles used, as a bit set.
    used: u64,
    missing: usize,
}

/// A slot's noun phrase, with the relation class of the complement it came in (`via`).
fn np_value<'c>(np: &'c Option<NounPhrase>, via: Option<&'c str>) -> Val<'c> {
    match np {
        Some(np) => Val::Np(np, via),
        None => Val::Missing,
    }
}

fn keywords<'p>(prim: &'p Primitive, param: &str) -> Option<&'p [String]> {
    prim.param(param).and_then(|p| p.keyword.as_deref())
}

/// The classes a particle's phrase belongs to: (particle class, relation class).
pub(super) fn particle_classes<'i>(ix: &'i Index, w: &Word) -> (Option<&'i str>, Option<&'i str>) {
    match ix.lookup_text(&w.text) {
        Some(e) => (
            e.particle.map(|c| ix.class_name(c)),
            e.relation.map(|c| ix.class_name(c)),
        ),
        None => (None, None),
    }
}

fn match_frame<'f, 'c>(
    f: &'f FrameShape,
    prim: &Primitive,
    clause: &'c Clause,
    pclasses: &[(Option<&'c str>, Option<&'c str>)],
) -> Option<Bound<'f, 'c>>
where
    'f: 'c,
{
    let comps = &clause.complements;
    let mut b = Bound {
        binds: Vec::with_capacity(4),
        used: 0,
        missing: 0,
    };
    let free = |used: u64, p: usize| p < 64 && used & (1 << p) == 0;
    let mut ci = 0;
    for item in &f.items {
        match item {
            Item::Obj(p) => {
                prim.param(p)?;
                b.binds.push((p, np_value(&clause.object, None)));
            }
            Item::Rel {
                class,
                param,
                place,
            } => {
                prim.param(param)?;
                let c = comps.get(ci)?;
                if &c.relation != class || (c.part && !place) {
                    return None;
                }
                b.binds.push((param, np_value(&c.np, Some(&c.relation))));
                ci += 1;
            }
            Item::Bare(class) => {
                let p = (0..pclasses.len()).find(|&p| {
                    free(b.used, p)
                        && (pclasses[p].0 == Some(class.as_str())
                            || pclasses[p].1 == Some(class.as_str()))
                });
                if let Some(p) = p {
                    b.used |= 1 << p;
                } else {
                    let c = comps.get(ci)?;
                    if c.np.is_some() || &c.relation != class {
                        return None;
                    }
                    ci += 1;
                }
            }
            Item::ObjRel(class) => {
                if !clause
                    .object
                    .as_ref()
                    .is_some_and(|np| has_relative(np, class))
                {
                    return None;
                }
            }
            Item::KwRel { kw, np } => {
                let allowed = keywords(prim, kw)?;
                prim.param(np)?;
                let c = comps.get(ci)?;
                if c.np.is_none() || !allowed.iter().any(|k| k == &c.relation) {
                    return None;
                }
                b.binds.push((kw, Val::Keyword(&c.relation, &c.span)));
                b.binds.push((np, np_value(&c.np, None)));
                ci += 1;
            }
            Item::Kw(param) => {
                let allowed = keywords(prim, param)?;
                let p = (0..pclasses.len()).find(|&p| {
                    free(b.used, p)
                        && pclasses[p]
                            .0
                            .is_some_and(|c| allowed.iter().any(|k| k == c))
                })?;
                b.used |= 1 << p;
                let word = pclasses[p].0.unwrap_or_default();
                b.binds
                    .push((param, Val::Keyword(word, &clause.particles[p].span)));
            }
        }
    }
    if ci != comps.len() {
        return None;
    }
    let named = |n: &str| b.binds.iter().any(|(k, _)| *k == n);
    b.missing = prim
        .params
        .iter()
        .filter(|p| !named(&p.name) && !p.aliases.iter().any(|a| named(a)))
        .count()
        + b.binds
            .iter()
            .filter(|(_, v)| matches!(v, Val::Missing))
            .count();
    Some(b)
}

/// Does the noun phrase (the last conjunct of a coordination, which carries the relatives
/// said after it) have a relative of relation class `class`?
fn has_relative(np: &NounPhrase, class: &str) -> bool {
    match np {
        NounPhrase::Description(d) => d.relatives.iter().any(|c| c.relation == class),
        NounPhrase::Conjunction { items, .. } => {
            items.last().is_some_and(|i| has_relative(i, class))
        }
        NounPhrase::Pronoun { .. } => false,
    }
}

/// How a frame reads to a person: `put <object> on <support>`.
fn render_frame(ix: &Index, verb: &str, f: &FrameShape) -> String {
    let mut s = verb.to_string();
    for item in &f.items {
        s.push(' ');
        match item {
            Item::Obj(p) | Item::Kw(p) => s.push_str(&format!("<{p}>")),
            Item::Rel { class, param, .. } => {
                s.push_str(&format!("{} <{param}>", phrase(ix, class)))
            }
            Item::Bare(class) => s.push_str(&phrase(ix, class)),
            // The object's own relative: "move <object> from <place> to <support>".
            Item::ObjRel(class) => s.push_str(&format!("{} <place>", phrase(ix, class))),
            Item::KwRel { kw, np } => s.push_str(&format!("<{kw}> <{np}>")),
        }
    }
    s
}

fn phrase(ix: &Index, class: &str) -> String {
    ix.relation_phrase
        .get(class)
        .cloned()
        .unwrap_or_else(|| class.to_string())
}

/// How the clause reads: `put <object> under <noun phrase>`.
fn render_clause(ix: &Index, clause: &Clause) -> String {
    let mut s = clause.verb.text.clone();
    if clause.object.is_some() {
        s.push_str(" <object>");
    }
    for c in &clause.complements {
        s.push(' ');
        s.push_str(&phrase(ix, &c.relation));
        if c.np.is_some() {
            s.push_str(" <noun phrase>");
        }
    }
    for p in &clause.particles {
        s.push(' ');
        s.push_str(&p.text);
    }
    s
}

fn no_frame(
    ix: &Index,
    clause: &Clause,
    frames: &[&FrameShape],
    vocab: &Vocabulary,
    source: SourceId,
) -> Diagnostic {
    let seen = render_clause(ix, clause);
    let mut d = Diagnostic::new(
        Code::NoFrame,
        format!("`{}` cannot be used as `{seen}`", clause.verb.text),
    )
    .at(
        source,
        clause.span.clone(),
        "no frame of the lexicon matches this clause",
    );
    for c in &clause.complements {
        d = d.with_label(source, c.span.clone(), format!("relation `{}`", c.relation));
    }
    if frames.is_empty() {
        d = d.with_note(format!(
            "the lexicon has no frame for verb class `{}`",
            clause.verb.class
        ));
    } else {
        let accepted: Vec<String> = frames
            .iter()
            .map(|f| format!("`{}`", render_frame(ix, &clause.verb.text, f)))
            .collect();
        d = d.with_note(format!(
            "`{}` takes: {}",
            clause.verb.text,
            accepted.join(", ")
        ));
        for f in frames {
            for item in &f.items {
                if let Item::KwRel { kw, .. } | Item::Kw(kw) = item {
                    if let Some(kws) = vocab.primitive(&f.op).and_then(|p| keywords(p, kw)) {
                        let list: Vec<String> =
                            kws.iter().map(|k| format!("`{}`", phrase(ix, k))).collect();
                        let note = format!("<{kw}> of `{}` is one of {}", f.op, list.join(", "));
                        if !d.notes.contains(&note) {
                            d = d.with_note(note);
                        }
                    }
                }
            }
        }
    }
    d
}
