//! Attachment: which complements belong to the clause and which describe a noun phrase,
//! decided by the lexicon's frames for the verb (see [`TreeBuilder::attach`]); complex
//! relations re-read as a preposition plus a description when no frame accepts them
//! ("push the plate to the front of the stove").

use super::builder::TreeBuilder;
use super::clauses::{PendingClause, PendingComplement};
use super::phrases::{attach_to, plural_head};
use crate::diag::{Code, Diagnostic};
use crate::instr::ast::{Clause, Complement, Description, NounPhrase, Verb, Word};
use crate::instr::index::{class, FrameShape, Index, Item};

impl<'a> TreeBuilder<'a> {
    pub(super) fn finish(&mut self, mut raw: PendingClause) -> Option<Clause> {
        if let Some(n) = raw.neg {
            let w = self.text_of(n);
            self.diags.push(
                Diagnostic::new(Code::NegatedAction, format!("`{w}` asks the robot not to do something"))
                    .at(self.source, self.span(n), "negation")
                    .with_label(self.source, self.span_of(raw.start, raw.end), "this clause is left out")
                    .with_help("say what the robot should do instead; a plan cannot contain an action not to take"),
            );
            self.mentions.extend(raw.object);
            return None;
        }
        let mut verb = if raw.implied {
            let at = self.span(raw.start).start;
            Verb {
                class: class::WANT.to_string(),
                text: String::new(),
                span: at..at,
            }
        } else {
            Verb {
                class: self.class_of_verb(raw.verb),
                text: self.text_of(raw.verb),
                span: self.span(raw.verb),
            }
        };
        if verb.class == class::WANT && !raw.implied || raw.passive {
            if let Some(done) = self.wanted_done(&mut raw.object) {
                verb = done;
            }
        }
        if verb.class == class::LEAVE_ALONE {
            self.leave_alone(raw, &verb);
            return None;
        }
        if raw.speaker {
            let says = "says what the speaker will do: no step";
            self.no_step(
                &raw,
                Code::SpeakerClause,
                says,
                "the speaker's action, not the robot's",
            );
            self.mention_described(raw.object, raw.comps);
            return None;
        }
        if self.indefinite(&raw.object) {
            let says = "names no particular object: read as context";
            self.no_step(&raw, Code::ContextSentence, says, "context, not an action");
            let places = raw.comps.into_iter().filter_map(|c| c.np);
            self.mentions.extend(places);
            return None;
        }
        if verb.class == class::APPROACH {
            self.diags.push(
                Diagnostic::new(
                    Code::ApproachOnly,
                    format!("`{}` asks for no step of its own", verb.text),
                )
                .at(self.source, self.span_of(raw.start, raw.end), "no step")
                .with_note("the arm moves to what it acts on as part of the step that acts on it"),
            );
            self.mentions.extend(raw.object);
            return None;
        }
        let mut particles: Vec<(usize, Word)> =
            raw.particles.iter().map(|&i| (i, self.word(i))).collect();
        let mut comps = Vec::new();
        for c in raw.comps {
            let can_stand_alone = self.entry(c.rel).is_some_and(|e| e.particle.is_some());
            if c.np.is_none() && !can_stand_alone {
                particles.push((c.rel, self.word(c.rel)));
            } else {
                comps.push(c);
            }
        }
        particles.sort_by_key(|(i, _)| *i);
        // "i'd like some espresso": a wish no frame reads as a request (no place for the
        // thing) says what the speaker wants; context, and its object a mention.
        let reading = self.reading(&verb.class, &raw.object, &comps, &particles);
        if raw.implied && !self.implied_request(raw.start..raw.end, reading.is_some()) {
            return None;
        }
        if verb.class == class::WANT && particles.is_empty() && reading.is_none() {
            let span = self.span_of(raw.start, raw.end);
            let said = &self.text[span.clone()];
            self.diags.push(
                Diagnostic::new(
                    Code::ContextSentence,
                    format!("`{said}` says what is wanted, not where: read as context"),
                )
                .at(self.source, span, "context, not an action"),
            );
            self.mention_described(raw.object, comps);
            return None;
        }
        let (object, complements) = self.attach(reading, raw.object, comps);
        let start = self.span(raw.start).start;
        let end = if raw.end > raw.start {
            self.span(raw.end - 1).end
        } else {
            verb.span.end
        };
        Some(Clause {
            span: start..end.max(start),
            verb,
            object,
            complements,
            particles: particles.into_iter().map(|(_, w)| w).collect(),
            shares_object: raw.shares_object,
            purpose: raw.purpose,
        })
    }

    /// A request without a verb ("white mug on the left plate, please"): read like "i need
    /// the white mug on the left plate" when a frame of the wish class takes its
    /// complements (`N0107`, true); else `E0102` as for any clause without a verb (false).
    fn implied_request(&mut self, toks: std::ops::Range<usize>, readable: bool) -> bool {
        let span = self.span_of(toks.start, toks.end);
        let said = format!("`{}`", super::junk::one_line(&self.text[span.clone()]));
        if !readable {
            self.no_verb(span);
            return false;
        }
        self.diags.push(
            Diagnostic::new(
                Code::ImpliedRequest,
                format!("{said} has no verb: read as a request to have it there"),
            )
            .at(self.source, span, "read like `i need ...`")
            .with_note("the step is the one `i need` with these complements asks for"),
        );
        true
    }

    /// A note that the clause `raw` asks for no step: "`<clause>` <says>".
    fn no_step(&mut self, raw: &PendingClause, code: Code, says: &str, label: &str) {
        let span = self.span_of(raw.start, raw.end);
        let said = super::junk::one_line(&self.text[span.clone()]);
        let d = Diagnostic::new(code, format!("`{said}` {says}")).at(self.source, span, label);
        self.diags.push(d);
    }

    /// "i need the sliding door moved to the right", "i want the drawer opened" (and a
    /// clause gapped after a passive: "..., and then the led turned on"): a wish
    /// whose object ends in a past participle (`-ed`, `-en`) of a verb of the lexicon asks
    /// for that verb's action. The participle leaves the object and is returned as the
    /// clause's verb; `None` (the object untouched) otherwise.
    fn wanted_done(&self, object: &mut Option<NounPhrase>) -> Option<Verb> {
        let Some(NounPhrase::Description(d)) = object else {
            return None;
        };
        if d.words.len() < 2 || !d.relatives.is_empty() {
            return None;
        }
        let w = d.words.last()?;
        let lower = w.text.to_lowercase();
        let head = lower.split_whitespace().next()?;
        if !(head.ends_with("ed") || head.ends_with("en")) {
            return None;
        }
        let ids: Vec<u32> = lower
            .split_whitespace()
            .map(|x| self.ix.word_id(x))
            .collect();
        let (e, n) = self.ix.longest(&ids)?;
        if n != ids.len() {
            return None;
        }
        let (c, _) = self.ix.entries[e as usize].verb?;
        let name = self.ix.class_name(c);
        if [
            class::WANT,
            class::BE,
            class::END_UP,
            class::LEAVE_ALONE,
            class::APPROACH,
        ]
        .contains(&name)
        {
            return None;
        }
        let w = d.words.pop()?;
        if let Some(last) = d.words.last() {
            d.span.end = last.span.end;
            d.plural = d.plural || plural_head(&last.text);
        }
        Some(Verb {
            class: name.to_string(),
            text: w.text,
            span: w.span,
        })
    }

    /// Is `object` a word of the indefinite class ("something")?
    fn indefinite(&self, object: &Option<NounPhrase>) -> bool {
        let Some(NounPhrase::Description(d)) = object else {
            return false;
        };
        let [w] = d.words.as_slice() else {
            return false;
        };
        d.determiner.is_none()
            && self
                .ix
                .longest(&[self.ix.word_id(&w.text.to_lowercase())])
                .is_some_and(|(e, _)| self.ix.entries[e as usize].indefinite)
    }

    /// "leave the bowl on the stove", "leave the mug alone": a prohibition said as a
    /// command. It is reported as a negated action (an error alone, `W0103` beside what to
    /// do instead), and its object, described by the complements (where it is), becomes a
    /// mention.
    fn leave_alone(&mut self, raw: PendingClause, verb: &Verb) {
        self.diags.push(
            Diagnostic::new(
                Code::NegatedAction,
                format!("`{}` asks the robot not to move something", verb.text),
            )
            .at(self.source, verb.span.clone(), "a prohibition")
            .with_label(
                self.source,
                self.span_of(raw.start, raw.end),
                "this clause is left out",
            )
            .with_help(
                "say what the robot should do instead; a plan cannot contain an action not to take",
            ),
        );
        self.mention_described(raw.object, raw.comps);
    }

    /// The object of a clause that asks for no step becomes a mention later pronouns may
    /// refer to, described by the complements that carry a noun phrase (where it is).
    fn mention_described(&mut self, object: Option<NounPhrase>, comps: Vec<PendingComplement>) {
        let Some(mut object) = object else {
            return;
        };
        for c in comps.into_iter().filter(|c| c.np.is_some()) {
            let comp = self.complement(c);
            attach_to(&mut object, comp);
        }
        self.mentions.push(object);
    }

    /// Decide which complements belong to the clause and which describe a noun phrase.
    ///
    /// A reading says which complements are the clause's; each other complement attaches
    /// to the nearest noun phrase before it ("the bowl in the top drawer of the cabinet"),
    /// which must be a description. A reading is valid when a frame of the verb accepts the
    /// clause-level complements. Preferred: the most complements at the clause level; then
    /// the most accepted by their own preposition (`on <support>`) rather than as a relation
    /// keyword (`<relation> <reference>`); then right association ("in [the drawer on the
    /// left]"), unless a preposition repeats, when the first describes the object ("[the bowl
    /// on the stove] on the plate"). If no reading is valid, complex relations are re-read as
    /// a relation plus a description ("to the front of the stove" = "to" + "the front of the
    /// stove"); if still none, all complements stay with the clause and lowering reports it.
    /// `reading` is [`Self::reading`] of these complements.
    pub(super) fn attach(
        &self,
        reading: Option<(u32, u32)>,
        mut object: Option<NounPhrase>,
        comps: Vec<PendingComplement>,
    ) -> (Option<NounPhrase>, Vec<Complement>) {
        let n = comps.len();
        let all = if n >= 32 { u32::MAX } else { (1u32 << n) - 1 };
        let (mask, re) = reading.unwrap_or((all, 0));
        let at_clause = |i: usize| i >= 32 || mask & (1 << i) != 0;
        let mut slots: Vec<Option<PendingComplement>> = comps.into_iter().map(Some).collect();
        let mut relatives: Vec<Option<Complement>> = (0..n).map(|_| None).collect();
        // Attach from the right, so that a phrase carries its own relatives when it moves.
        for i in (0..n).rev() {
            if at_clause(i) {
                continue;
            }
            let Some(c) = slots[i].take() else { continue };
            let comp = self.complement(c);
            let target = (0..i)
                .rev()
                .find(|&j| slots[j].as_ref().is_some_and(|s| s.np.is_some()));
            let np = match target {
                Some(j) => slots[j].as_mut().and_then(|s| s.np.as_mut()),
                None => object.as_mut(),
            };
            match np {
                Some(np) => attach_to(np, comp),
                None => relatives[i] = Some(comp),
            }
        }
        let mut out = Vec::new();
        for (i, slot) in slots.into_iter().enumerate() {
            if let Some(c) = slot {
                let reanalysed = i < 32 && re & (1 << i) != 0;
                out.push(if reanalysed {
                    self.reanalysed(c)
                } else {
                    self.complement(c)
                });
            } else if let Some(c) = relatives[i].take() {
                out.push(c);
            }
        }
        (object, out)
    }

    /// The reading [`Self::attach`] keeps: (mask of clause-level complements, re-read
    /// complements), or `None` when no frame of `verb` accepts any reading.
    pub(super) fn reading(
        &self,
        verb: &str,
        object: &Option<NounPhrase>,
        comps: &[PendingComplement],
        particles: &[(usize, Word)],
    ) -> Option<(u32, u32)> {
        let n = comps.len();
        let frames: Vec<&FrameShape> = self.ix.frames_for(verb).collect();
        let pinfo: Vec<(Option<&str>, Option<&str>)> = particles
            .iter()
            .map(|(i, _)| {
                let e = self.entry(*i);
                (
                    e.and_then(|e| e.particle).map(|c| self.ix.class_name(c)),
                    e.and_then(|e| e.relation).map(|c| self.ix.class_name(c)),
                )
            })
            .collect();
        // Readings: (mask of clause-level complements, re-read complements).
        let mut choice: Option<(u32, u32)> = None;
        if n <= 8 && !frames.is_empty() {
            // A repeated preposition ("the bowl on the stove on the plate") makes the first
            // describe the object; otherwise a phrase describes the noun just before it
            // ("in the drawer on the left").
            let dup = (0..n).any(|i| {
                (0..i)
                    .any(|j| self.relation_class(comps[i].rel) == self.relation_class(comps[j].rel))
            });
            'search: for reanalyse in [false, true] {
                for count in (0..=n).rev() {
                    // (specific items used, index sum) -> best reading
                    let mut best: Option<((usize, i64), u32, u32)> = None;
                    for mask in 0..(1u32 << n) {
                        if mask.count_ones() as usize != count
                            || !self.targets_ok(mask, object, comps)
                        {
                            continue;
                        }
                        for f in &frames {
                            if let Some((re, specific)) =
                                self.loose_match(f, mask, comps, &pinfo, reanalyse)
                            {
                                let sum: i64 = (0..n)
                                    .filter(|&i| mask & (1 << i) != 0)
                                    .map(|i| i as i64)
                                    .sum();
                                let key = (specific, if dup { sum } else { -sum });
                                if best.as_ref().is_none_or(|(k, _, _)| key > *k) {
                                    best = Some((key, mask, re));
                                }
                            }
                        }
                    }
                    if let Some((_, mask, re)) = best {
                        choice = Some((mask, re));
                        break 'search;
                    }
                }
            }
        }
        choice
    }

    pub(super) fn targets_ok(
        &self,
        mask: u32,
        object: &Option<NounPhrase>,
        comps: &[PendingComplement],
    ) -> bool {
        (0..comps.len()).all(|i| {
            if mask & (1 << i) != 0 {
                return true;
            }
            if comps[i].np.is_none() {
                return false;
            }
            let target = (0..i).rev().find(|&j| comps[j].np.is_some());
            let np = match target {
                Some(j) => comps[j].np.as_ref(),
                None => object.as_ref(),
            };
            np.is_some_and(attachable)
        })
    }

    /// Does frame `f` accept the clause-level complements `mask` and the particles? Returns
    /// the complements it accepted only by re-reading a complex relation, and how many it
    /// accepted by their own preposition (a `WORD slot` item) rather than as a keyword.
    pub(super) fn loose_match(
        &self,
        f: &FrameShape,
        mask: u32,
        comps: &[PendingComplement],
        pinfo: &[(Option<&str>, Option<&str>)],
        reanalyse: bool,
    ) -> Option<(u32, usize)> {
        // Clause-level complements, in order (at most 8: see `attach`).
        let mut sel = [0usize; 8];
        let mut nsel = 0;
        for i in 0..comps.len().min(8) {
            if mask & (1 << i) != 0 {
                sel[nsel] = i;
                nsel += 1;
            }
        }
        let sel = &sel[..nsel];
        let mut ci = 0;
        let mut used = 0u64;
        let free = |used: u64, p: usize| p < 64 && used & (1 << p) == 0;
        let mut re = 0u32;
        let mut specific = 0;
        for item in &f.items {
            match item {
                Item::Obj(_) => {}
                Item::Rel { class, place, .. } => {
                    let &k = sel.get(ci)?;
                    let c = &comps[k];
                    if self.relation_class(c.rel) == class {
                        ci += 1;
                        specific += 1;
                    } else if reanalyse
                        && *place
                        && c.np.is_some()
                        && self.lead_class(c.rel) == Some(class.as_str())
                    {
                        re |= 1 << k;
                        ci += 1;
                    } else {
                        return None;
                    }
                }
                Item::Bare(class) => {
                    let p = (0..pinfo.len()).find(|&p| {
                        free(used, p)
                            && (pinfo[p].0 == Some(class.as_str())
                                || pinfo[p].1 == Some(class.as_str()))
                    });
                    if let Some(p) = p {
                        used |= 1 << p;
                    } else {
                        let &k = sel.get(ci)?;
                        if comps[k].np.is_some() || self.relation_class(comps[k].rel) != class {
                            return None;
                        }
                        ci += 1;
                    }
                }
                // A complement of this class left to describe the object (no noun phrase
                // with a complement before it to take it instead).
                Item::ObjRel(class) => {
                    let on_object = (0..comps.len().min(8)).any(|k| {
                        mask & (1 << k) == 0
                            && comps[k].np.is_some()
                            && self.relation_class(comps[k].rel) == class
                            && (0..k).all(|j| comps[j].np.is_none())
                    });
                    if !on_object {
                        return None;
                    }
                }
                Item::KwRel { .. } => {
                    let &k = sel.get(ci)?;
                    if comps[k].np.is_none() || self.relation_class(comps[k].rel) == class::OF {
                        return None;
                    }
                    ci += 1;
                }
                Item::Kw(_) => {
                    let p = (0..pinfo.len()).find(|&p| free(used, p) && pinfo[p].0.is_some())?;
                    used |= 1 << p;
                }
            }
        }
        (ci == sel.len()).then_some((re, specific))
    }

    pub(super) fn lead_class(&self, rel: usize) -> Option<&'a str> {
        let ix: &'a Index = self.ix;
        self.entry(rel)
            .and_then(|e| e.decomp)
            .map(|d| ix.class_name(d.lead_class))
    }

    pub(super) fn complement(&self, c: PendingComplement) -> Complement {
        Complement {
            relation: self.relation_class(c.rel).to_string(),
            span: self.span(c.rel),
            np: c.np,
            part: false,
        }
    }

    /// "to the front of the stove" read as "to" + "the front of the stove".
    pub(super) fn reanalysed(&self, c: PendingComplement) -> Complement {
        let Some(d) = self.entry(c.rel).and_then(|e| e.decomp) else {
            return self.complement(c);
        };
        let t = self.toks[c.rel];
        let first = t.first as usize;
        let of = t.last as usize - 1;
        let determiner = d.det.map(|k| self.lex_word(first + k as usize));
        let words: Vec<Word> = (first + d.noun.0 as usize..first + d.noun.1 as usize)
            .map(|k| self.lex_word(k))
            .collect();
        let start = determiner
            .as_ref()
            .or(words.first())
            .map(|w| w.span.start)
            .unwrap_or(t.start as usize);
        let end =
            c.np.as_ref()
                .map(|np| np.span().end)
                .unwrap_or(t.end as usize);
        let of_word = self.lex_word(of);
        let desc = Description {
            span: start..end,
            determiner,
            quantifier: None,
            ordinal: None,
            plural: words.last().is_some_and(|w| plural_head(&w.text)),
            words,
            relatives: vec![Complement {
                relation: class::OF.to_string(),
                span: of_word.span,
                np: c.np,
                part: false,
            }],
        };
        let lead = self.lex_word(first);
        Complement {
            relation: self.ix.class_name(d.lead_class).to_string(),
            span: lead.span,
            np: Some(NounPhrase::Description(desc)),
            part: true,
        }
    }
}

fn attachable(np: &NounPhrase) -> bool {
    match np {
        NounPhrase::Description(_) => true,
        NounPhrase::Conjunction { items, .. } => items
            .last()
            .is_some_and(|i| matches!(i, NounPhrase::Description(_))),
        NounPhrase::Pronoun { .. } => false,
    }
}
