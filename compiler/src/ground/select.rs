//! Selecting as many referents as a description asks for: one for a singular, two for
//! "both", n for a numeral, all for a plural. Too many is narrowed by the slot's types
//! ("open the drawer": only drawers are Openable), then by discourse salience (the one
//! mentioned last), else `E0201` with a label at each candidate's init atom in the scene
//! source, notes of where each is, a help line and one machine-applicable fix per
//! candidate inserting a distinguishing word (a colour, a position, or " on the
//! ramekin"); too few is `E0204`. A preference that decided between candidates by colour
//! is noted (`N0202`); a category stdlib does not know is noted once (`N0201`).

use super::anaphora::one_as;
use super::candidates::{split_of, Candidate, Matched};
use super::discourse::rel_sets;
use super::grounder::Grounder;
use super::model::{Bound, Resolution};
use super::phrase::phrase_of;
use super::referents::World;
use super::reporter::Reporter;
use super::spatial;
use super::typing::{fit, Fit};
use crate::diag::Code;
use crate::instr::ast::{Description, NounPhrase, Quantifier, Word};

/// How many things a description asks for (`None`: all that fit).
fn asked_count(d: &Description) -> Option<usize> {
    match d.quantifier {
        Some(Quantifier::Both) => Some(2),
        Some(Quantifier::Count(k)) => Some(k as usize),
        Some(Quantifier::All) => None,
        None if d.plural => None,
        None => Some(1),
    }
}

impl<'a> Grounder<'a> {
    /// Resolve a description to as many referents as it asks for.
    pub(super) fn description(
        &mut self,
        d: &Description,
        want: &[String],
    ) -> Result<Vec<Bound>, ()> {
        let own = self.without_own_parts(d);
        let d = own.as_ref().unwrap_or(d);
        let Matched {
            mut cands,
            set_aside,
        } = self.matched(d)?;
        if let Some(k) = asked_count(d) {
            if cands.len() > k {
                cands = self.narrow(d, cands, want, k)?;
            }
            if cands.len() < k {
                self.report_too_few(d, &cands, k);
                return Err(());
            }
        }
        // Notes for decisions made by preferences, and for unknown categories.
        self.note_preference(d, &cands, &set_aside);
        if let Some(c) = cands.first() {
            let head = c.fit.noun_text.split(' ').next_back().unwrap_or_default();
            if !head.is_empty() && !self.world.words.generic.contains(head) {
                self.last_head = Some(head.to_string());
            }
        }
        Ok(self.bound(d, cands))
    }

    /// The description matched against the scene; the things its relatives name on their
    /// own ("the bowl in the top drawer") become mentions too: "... and close it" may mean
    /// the drawer.
    fn matched(&mut self, d: &Description) -> Result<Matched, ()> {
        let disc = &self.disc;
        let mut named: Vec<String> = Vec::new();
        let head = d
            .words
            .last()
            .filter(|h| !self.world.words.generic.contains(&h.text));
        let mut rel = |w: &World<'a>, np: &NounPhrase, rep: &mut Reporter| {
            // "the upper block off the lower one": `one` is the lower block.
            let own = head.and_then(|h| one_as(np, h));
            let r = rel_sets(w, own.as_ref().unwrap_or(np), rep, disc);
            if let Ok(sets) = &r {
                named.extend(sets.iter().filter(|s| s.len() == 1).map(|s| s[0].clone()));
            }
            r
        };
        let m = self.world.match_description(d, &mut self.rep, &mut rel);
        self.relative_mentions.extend(named);
        m
    }

    /// More than `k` candidates: the slot's types decide, else the one mentioned last
    /// (for one thing), else `E0201`.
    fn narrow(
        &mut self,
        d: &Description,
        cands: Vec<Candidate>,
        want: &[String],
        k: usize,
    ) -> Result<Vec<Candidate>, ()> {
        let typed: Vec<Candidate> = cands
            .iter()
            .filter(|c| fit(&self.world.refs[c.idx].name, want, &self.world) != Fit::No)
            .cloned()
            .collect();
        if typed.len() == k {
            return Ok(typed
                .into_iter()
                .map(|mut c| {
                    c.evidence
                        .push(format!("the only one that is {}", want.join(" or ")));
                    c
                })
                .collect());
        }
        let shown = if typed.len() > k { typed } else { cands };
        // A thing the step needs held ("release the block into the drawer"): the one in
        // the hand, when it is among them.
        if let (1, true, Some(held)) = (k, self.held_slot, self.in_hand.clone()) {
            if let Some(c) = shown.iter().find(|c| self.world.refs[c.idx].name == held) {
                let mut c = c.clone();
                c.evidence.push("the one in the hand".to_string());
                let phrase = phrase_of(d);
                let dg = self
                    .rep
                    .diag(
                        Code::HeldOneMeant,
                        format!("`{phrase}` is read as `{held}`, the one in the hand"),
                        &d.span,
                        format!("{} things fit; the step needs it held", shown.len()),
                    )
                    .with_help(format!("name it to say so: {}", self.world.label(&held)));
                self.rep.push(dg);
                return Ok(vec![c]);
            }
        }
        // A definite description of one thing prefers the one the instruction talked
        // about last ("open the bottom drawer ... then close the drawer").
        let salient = (k == 1)
            .then(|| {
                self.disc
                    .mentions
                    .iter()
                    .rev()
                    .filter(|m| !self.bound_before.contains(&m.name))
                    .find_map(|m| shown.iter().find(|c| self.world.refs[c.idx].name == m.name))
            })
            .flatten()
            .cloned();
        match salient {
            Some(mut c) => {
                c.evidence.push("the one mentioned last".to_string());
                Ok(vec![c])
            }
            None => {
                self.report_ambiguous(d, &shown, k);
                Err(())
            }
        }
    }

    /// `E0204`: fewer things fit than the description asks for.
    fn report_too_few(&mut self, d: &Description, cands: &[Candidate], k: usize) {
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
        for c in cands {
            dg = dg.with_note(format!("{} fits", self.world.refs[c.idx].label()));
        }
        self.rep.push(dg);
    }

    /// `N0202` when a colour preference chose the one candidate over others.
    fn note_preference(
        &mut self,
        d: &Description,
        cands: &[Candidate],
        set_aside: &[(usize, String)],
    ) {
        if cands.len() != 1 || set_aside.is_empty() {
            return;
        }
        let chosen = &self.world.refs[cands[0].idx];
        let others: Vec<String> = set_aside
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
        if set_aside.iter().any(|(_, w)| w.starts_with("it is also")) {
            self.rep.push(dg);
        }
    }

    /// The chosen candidates as bound referents (`N0201` once per unknown category).
    fn bound(&mut self, d: &Description, cands: Vec<Candidate>) -> Vec<Bound> {
        let scene = self.scene();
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
        out
    }

    /// E0201: several things fit where `k` were asked for.
    fn report_ambiguous(&mut self, d: &Description, cands: &[Candidate], k: usize) {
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
        let insert_at = split_of(d)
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
}
