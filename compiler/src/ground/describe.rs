//! Resolving descriptions ("the akita black bowl on the ramekin") to scene names.
//!
//! A description is matched against every referent of the [`World`]:
//! 1. **words**: a noun of the referent must occur in the words (longest match wins, so
//!    "cream cheese box" beats "box"; a noun of several words may have attributes of the
//!    referent between its words: "small porcelain dish" is the porcelain "small dish");
//!    every other word must be an attribute, a position word, or it is "unexplained". A
//!    colour the referent lacks rules it out, and so does an attribute it has after a
//!    negator ("neither red nor blue"); "open"/"closed" describe what the init says;
//! 2. **relatives** ("on the stove", "next to the plate", "of the cabinet", "between the
//!    plate and the ramekin", "from table center") filter the candidates by where they start
//!    (see [`super::spatial`]);
//! 3. **preferences** keep the candidates that explain the words best: fewest unexplained
//!    words, then fewest words left to position, then exact colours ("the white mug" is the
//!    all-white one, not the yellow-and-white one); a sub-region shadows its owner when both
//!    fit equally ("the drawer" is one of the drawers, not the cabinet);
//! 4. **position words** ("left", "front", "middle") select among what is left;
//! 5. **ordinals** ("the second plate") count from the left (from the back for equal y).
//!
//! Table regions (places with ranges: `table_center`, `stove_front_region`) are a second
//! tier: they are matched by the words of their names only when no object fits ("the front
//! of the stove", "table center"), or when the only object that fits needs a position word
//! to fit ("table center": the table itself is not "center").
//!
//! How many of the matches a description asks for ("the", "both", "two", a plural) is
//! decided afterwards, by the grounder (`select.rs`).

use super::candidates::{split_of, Candidate, Matched, WordFit, Words};
use super::phrase::{ordinal_word, phrase_of, plural_s};
use super::referents::{RefKind, Referent, World};
use super::reporter::Reporter;
use super::spatial;
use super::words::{contains_word, dir_of_word, noun_words, same_word, Dir, WordClasses};
use crate::diag::suggest::did_you_mean;
use crate::diag::{Code, Severity, Span};
use crate::instr::ast::{Complement, Description, NounPhrase, Word};
use crate::semantic::Decision;
use std::collections::BTreeSet;

/// Resolves the noun phrase of a relative to the sets of things it names (one per
/// conjunct).
pub type RelResolver<'r, 'a> =
    dyn FnMut(&World<'a>, &NounPhrase, &mut Reporter) -> Result<Vec<Vec<String>>, ()> + 'r;

/// A relative with its resolved references: (relation, sets, span, its noun phrase's span).
pub(super) type RelSet<'d> = (&'d str, Vec<Vec<String>>, Span, Option<Span>);

/// "in the middle", "on the left", "at the back": a relative that is only position words
/// selects by position, like "the middle bowl".
fn bare_position(c: &Complement, words: &WordClasses) -> bool {
    matches!(c.relation.as_str(), "in" | "on" | "at" | "to" | "from")
        && matches!(&c.np, Some(NounPhrase::Description(x)) if x.relatives.is_empty()
            && !split_of(x).words.is_empty()
            && split_of(x).words.iter().all(|w| words.is_position(&w.text)))
}

impl<'a> World<'a> {
    /// Match a description against the scene: words, relatives, preferences, positions,
    /// ordinal. Errors (nothing fits, a relative that rules everything out) are reported
    /// and give `Err(())`.
    ///
    /// A pseudo-partitive ("the can of alphabet soup", "a bottle of wine", "two boxes of
    /// cookies": a package noun, then `of` and a noun phrase without a determiner) names
    /// what is packaged: it is matched as "alphabet soup", then as "alphabet soup can", and
    /// read as written ("the can" owned by "alphabet soup") only when neither fits.
    pub fn match_description(
        &self,
        d: &Description,
        rep: &mut Reporter,
        resolve_rel: &mut RelResolver<'_, 'a>,
    ) -> Result<Matched, ()> {
        // "the drawer in the middle of the cabinet", read by its words only (not when the
        // owner would need the semantic route: "the bowl in the middle of the table").
        if let Some(reading) = self.position_of(d) {
            let mut scratch = rep.scratch();
            let m = self.match_as_written(&reading, &mut scratch, resolve_rel);
            if m.is_ok() && scratch.diags.iter().all(|x| x.severity == Severity::Note) {
                rep.diags.extend(scratch.diags);
                return m;
            }
        }
        for reading in self.pseudo_partitive(d) {
            let mut scratch = rep.scratch();
            if let Ok(m) = self.match_as_written(&reading, &mut scratch, resolve_rel) {
                rep.diags.extend(scratch.diags);
                return Ok(m);
            }
        }
        self.match_as_written(d, rep, resolve_rel)
    }

    /// The readings of a pseudo-partitive `d` (none when it is not one): the packaged
    /// noun phrase alone, then with the package noun as its head.
    fn pseudo_partitive(&self, d: &Description) -> Vec<Description> {
        let ws = split_of(d);
        if ws.words.is_empty() || !ws.words.iter().all(|w| self.words.is_package(&w.text)) {
            return Vec::new();
        }
        let head: Vec<Word> = ws.words.iter().map(|w| (*w).clone()).collect();
        let (inner_words, inner_relatives, others): (Vec<Word>, Vec<Complement>, Vec<Complement>) =
            if !ws.of_tail.is_empty() {
                (
                    ws.of_tail.iter().map(|w| (*w).clone()).collect(),
                    Vec::new(),
                    d.relatives.clone(),
                )
            } else {
                let Some(k) = d.relatives.iter().position(|c| {
                    c.relation == "of"
                        && matches!(&c.np, Some(NounPhrase::Description(x)) if x.determiner.is_none() && x.quantifier.is_none())
                }) else {
                    return Vec::new();
                };
                let Some(NounPhrase::Description(x)) = &d.relatives[k].np else {
                    return Vec::new();
                };
                let mut others = d.relatives.clone();
                others.remove(k);
                (x.words.clone(), x.relatives.clone(), others)
            };
        let reading = |words: Vec<Word>| Description {
            span: d.span.clone(),
            determiner: d.determiner.clone(),
            quantifier: d.quantifier,
            ordinal: d.ordinal.clone(),
            plural: d.plural,
            words,
            relatives: inner_relatives.iter().chain(&others).cloned().collect(),
        };
        let mut with_head = inner_words.clone();
        with_head.extend(head);
        vec![reading(inner_words), reading(with_head)]
    }

    /// [`Self::match_description`] of `d` read as written.
    pub(super) fn match_as_written(
        &self,
        d: &Description,
        rep: &mut Reporter,
        resolve_rel: &mut RelResolver<'_, 'a>,
    ) -> Result<Matched, ()> {
        let ws = split_of(d);
        let rel_sets = self.resolve_relatives(d, &ws, rep, resolve_rel)?;
        // 1. Words, tier 1 (objects, fixtures, sub-regions). A referent named only by a
        // modifier of the phrase's head ("butter" in "the butter knife") does not fit.
        let (mut cands, foreign): (Vec<Candidate>, Vec<Candidate>) = self
            .word_candidates(&ws)
            .into_iter()
            .partition(|c| c.fit.foreign_head.is_none());
        if cands.is_empty() && !foreign.is_empty() && ws.of_tail.is_empty() {
            if let Some(places) = self.match_places(&ws, &rel_sets) {
                return Ok(Matched {
                    cands: places,
                    set_aside: vec![],
                });
            }
            self.report_foreign_head(rep, d, &ws, &foreign);
            return Err(());
        }
        let word_fitting = cands.len();
        // 2. Relatives.
        for (rel, sets, span, _) in &rel_sets {
            if cands.is_empty() {
                break;
            }
            match spatial::filter_relation(self, rel, &cands, sets) {
                None => {
                    let d = rep
                        .diag(
                            Code::GroundRelation,
                            format!("cannot tell what `{rel}` means in a description"),
                            span,
                            "this relation",
                        )
                        .with_help("describe the object by its name, colour or position instead");
                    rep.push(d);
                    return Err(());
                }
                Some(k) if k.is_empty() => {
                    // Only an `of` ("the can of alphabet soup", "the door of the
                    // cabinet") may be a name the words did not take: a spatial relation
                    // the scene contradicts stays an error.
                    let rejected = if *rel == "of" {
                        match self.semantic_match(d, rep) {
                            Ok(m) => return Ok(m),
                            Err(rejected) => rejected,
                        }
                    } else {
                        None
                    };
                    self.report_relation_fails(
                        rep,
                        d,
                        (rel, sets, span),
                        &cands,
                        rejected.as_ref(),
                    );
                    return Err(());
                }
                Some(k) => cands = k,
            }
        }
        // Tier 2 (table regions) when no object fits, or the only fitting one needs a
        // position word it cannot be selected by.
        let spatial_singleton = {
            let best = cands.iter().map(|c| c.fit.key()).min();
            let top: Vec<&Candidate> = cands.iter().filter(|c| Some(c.fit.key()) == best).collect();
            top.len() == 1 && !top[0].fit.spatial.is_empty()
        };
        if cands.is_empty() || spatial_singleton {
            if let Some(places) = self.match_places(&ws, &rel_sets) {
                return Ok(Matched {
                    cands: places,
                    set_aside: vec![],
                });
            }
        }
        if cands.is_empty() {
            if word_fitting == 0 {
                if let Some(m) = self.match_respelt(d, rep, resolve_rel) {
                    return Ok(m);
                }
                if let Some(m) = self.match_positions_named(d, rep, resolve_rel) {
                    return Ok(m);
                }
                let rejected = match self.semantic_match(d, rep) {
                    Ok(m) => return Ok(m),
                    Err(rejected) => rejected,
                };
                self.report_no_match(rep, d, &ws, rejected.as_ref());
            }
            return Err(());
        }
        // 3. Preferences.
        let (mut cands, set_aside) = self.prefer(cands, &ws);
        self.warn_unexplained(&cands, &ws, rep);
        // 4. Position words.
        let mut spatial_words: Vec<(&Word, bool)> = cands
            .first()
            .map(|c| {
                c.fit
                    .spatial
                    .iter()
                    .map(|&i| (ws.words[i], false))
                    .collect()
            })
            .unwrap_or_default();
        spatial_words.extend(self.position_relatives(d).into_iter().map(|w| (w, true)));
        for (w, absolute) in spatial_words {
            if cands.len() < 2 {
                break;
            }
            let Some(dir) = dir_of_word(&w.text) else {
                continue;
            };
            cands = spatial::select(self, &cands, dir, &w.text, absolute);
        }
        // 5. Ordinal.
        if let Some((n, span)) = &d.ordinal {
            cands = vec![self.select_ordinal(cands, *n as usize, span, rep)?];
        }
        Ok(Matched { cands, set_aside })
    }

    /// The position words of the description's bare-position relatives ("in the middle").
    fn position_relatives<'d>(&self, d: &'d Description) -> Vec<&'d Word> {
        d.relatives
            .iter()
            .filter(|c| bare_position(c, self.words))
            .flat_map(|c| match &c.np {
                Some(NounPhrase::Description(x)) => x
                    .words
                    .iter()
                    .filter(|w| self.words.is_position(&w.text))
                    .collect::<Vec<_>>(),
                _ => vec![],
            })
            .collect()
    }

    /// Every relative that is not a bare position, with its noun phrase resolved once
    /// ("top layer of drawer" with "of" left inside the words is an implicit `of`
    /// relative).
    fn resolve_relatives<'d>(
        &self,
        d: &'d Description,
        ws: &Words,
        rep: &mut Reporter,
        resolve_rel: &mut RelResolver<'_, 'a>,
    ) -> Result<Vec<RelSet<'d>>, ()> {
        let mut relatives: Vec<(&str, Option<&NounPhrase>, Span)> = d
            .relatives
            .iter()
            .filter(|c| !bare_position(c, self.words))
            .map(|c| (c.relation.as_str(), c.np.as_ref(), c.span.clone()))
            .collect();
        let implicit_of = ws.of_tail_phrase();
        if let Some(np) = &implicit_of {
            relatives.push(("of", Some(np), np.span()));
        }
        let mut rel_sets: Vec<RelSet> = Vec::new();
        for (rel, np, span) in relatives {
            match np {
                Some(np) => {
                    let sets = resolve_rel(self, np, rep)?;
                    rel_sets.push((rel, sets, span, Some(np.span())));
                }
                None => rel_sets.push((rel, vec![], span, None)),
            }
        }
        Ok(rel_sets)
    }

    /// Referents of tier 1 (not table regions) whose words fit the description.
    fn word_candidates(&self, ws: &Words) -> Vec<Candidate> {
        let mut cands: Vec<Candidate> = Vec::new();
        let hay: Vec<&str> = ws.words.iter().map(|w| w.text.as_str()).collect();
        for i in self.may_fit(&hay) {
            let r = &self.refs[i];
            if r.kind == RefKind::TableRegion {
                continue;
            }
            if let Some(fit) = self.fit_hay(r, &hay) {
                let mut ev = if self.words.generic.contains(&fit.noun_text) {
                    vec![format!("`{}` fits anything", fit.noun_text)]
                } else {
                    vec![format!("`{}` names {}", fit.noun_text, describe_cat(r))]
                };
                for a in &fit.attrs {
                    ev.push(format!("it is {}", ws.words[*a].text));
                }
                for &a in &fit.denied {
                    let w = &ws.words[a].text;
                    if !self.words.negators.contains(w) {
                        ev.push(format!("it is not {w}"));
                    }
                }
                cands.push(Candidate {
                    idx: i,
                    fit,
                    evidence: ev,
                });
            }
        }
        cands
    }

    /// Keep the candidates that explain the words best; the others are set aside with the
    /// reason. A sub-region shadows its owner when both fit equally ("the drawer").
    fn prefer(&self, cands: Vec<Candidate>, ws: &Words) -> (Vec<Candidate>, Vec<(usize, String)>) {
        let mut set_aside = Vec::new();
        let best = cands.iter().map(|c| c.fit.key()).min().expect("non-empty");
        let (keep, drop): (Vec<Candidate>, Vec<Candidate>) =
            cands.into_iter().partition(|c| c.fit.key() == best);
        for c in &drop {
            let k = c.fit.key();
            let why = if k.0 > best.0 {
                "fewer of the words describe it".to_string()
            } else if k.1 > best.1 {
                "the words name the others more precisely".to_string()
            } else {
                let r = &self.refs[c.idx];
                let said: Vec<&str> = ws.words.iter().map(|w| w.text.as_str()).collect();
                let extra: Vec<String> = r
                    .colours
                    .iter()
                    .filter(|c| !said.contains(&c.as_str()))
                    .cloned()
                    .collect();
                format!("it is also {}", extra.join(" and "))
            };
            set_aside.push((c.idx, why));
        }
        let mut cands = keep;
        let owners: BTreeSet<String> = cands
            .iter()
            .filter_map(|c| self.refs[c.idx].owner.clone())
            .collect();
        if cands
            .iter()
            .any(|c| self.refs[c.idx].kind == RefKind::SubRegion)
        {
            cands.retain(|c| !owners.contains(&self.refs[c.idx].name));
        }
        (cands, set_aside)
    }

    /// `W0201` for each word of the description that describes none of the candidates,
    /// `W0204` for each word read as a near spelling of an attribute.
    fn warn_unexplained(&self, cands: &[Candidate], ws: &Words, rep: &mut Reporter) {
        let Some(c) = cands.first() else {
            return;
        };
        for (i, attr) in &c.fit.misspelt {
            let w = ws.words[*i];
            let note = format!(
                "`{}` is {attr}, one letter away from `{}`",
                self.refs[c.idx].name, w.text
            );
            rep.misspelt(Code::GroundMisspelt, w, attr, note);
        }
        for &i in &c.fit.unexplained {
            let w = ws.words[i];
            let names: Vec<String> = cands
                .iter()
                .map(|c| format!("`{}`", self.refs[c.idx].name))
                .collect();
            let dg = rep
                .diag(
                    Code::GroundIgnoredWord,
                    format!("`{}` does not describe {}", w.text, names.join(" or ")),
                    &w.span,
                    "ignored",
                )
                .with_note(format!("grounded by `{}` alone", c.fit.noun_text));
            rep.push(dg);
        }
    }

    /// The `n`th candidate counting from the left (`E0204` when there is none).
    fn select_ordinal(
        &self,
        cands: Vec<Candidate>,
        n: usize,
        span: &Span,
        rep: &mut Reporter,
    ) -> Result<Candidate, ()> {
        let mut ordered = cands;
        spatial::order_left_to_right(self, &mut ordered);
        if n == 0 || n > ordered.len() {
            let dg = rep
                .diag(
                    Code::GroundCount,
                    format!(
                        "there is no {} one: {} thing{} fit{}",
                        ordinal_word(n),
                        ordered.len(),
                        plural_s(ordered.len()),
                        if ordered.len() == 1 { "s" } else { "" }
                    ),
                    span,
                    "this ordinal",
                )
                .with_note("ordinals count from the left, as seen from the camera");
            rep.push(dg);
            return Err(());
        }
        let mut c = ordered.swap_remove(n - 1);
        c.evidence
            .push(format!("{} from the left", ordinal_word(n)));
        Ok(c)
    }

    /// Table regions matched by the words of their names ("table center", "the front of the
    /// stove"). `None` if no region fits.
    fn match_places(&self, ws: &Words, rels: &[RelSet]) -> Option<Vec<Candidate>> {
        let mut scored: Vec<(usize, usize)> = Vec::new(); // (leftover, idx)
        'regions: for (i, r) in self.refs.iter().enumerate() {
            if r.kind != RefKind::TableRegion {
                continue;
            }
            let w = &r.place_words;
            let target_nouns: BTreeSet<String> = r
                .owner
                .as_deref()
                .and_then(|o| self.get(o))
                .map(|o| o.nouns.iter().flat_map(|n| n.head.clone()).collect())
                .unwrap_or_default();
            let mut matched: BTreeSet<String> = BTreeSet::new();
            for word in &ws.words {
                let t = word.text.as_str();
                let hit = w.iter().find(|p| {
                    same_word(p, t)
                        || (dir_of_word(p).is_some() && dir_of_word(p) == dir_of_word(t))
                });
                match hit {
                    Some(p) => {
                        matched.insert(p.clone());
                    }
                    None if contains_word(&target_nouns, t)
                        || self.words.place_nouns.contains(t) => {}
                    None => continue 'regions,
                }
            }
            for (rel, sets, _, _) in rels {
                let dir_words: Vec<&str> = match *rel {
                    "of" | "at" | "from" | "off" | "on" | "in" => vec![],
                    "next_to" => vec!["next"],
                    "between" => vec!["between"],
                    r => match Dir::of_relation(r) {
                        Some(d) => d.name_words().to_vec(),
                        None => continue 'regions,
                    },
                };
                if !dir_words.is_empty() {
                    match w.iter().find(|p| dir_words.contains(&p.as_str())) {
                        Some(p) => {
                            matched.insert(p.clone());
                        }
                        None => continue 'regions,
                    }
                }
                for set in sets {
                    match set.iter().find_map(|n| self.names_in(n, w)) {
                        Some(phrase) => {
                            matched.extend(
                                w.iter()
                                    .filter(|p| phrase.iter().any(|x| same_word(p, x)))
                                    .cloned(),
                            );
                        }
                        None => continue 'regions,
                    }
                }
            }
            if matched.is_empty() {
                continue;
            }
            let leftover = w
                .iter()
                .filter(|p| !matched.contains(*p) && !contains_word(&target_nouns, p))
                .count();
            scored.push((leftover, i));
        }
        let best = scored.iter().map(|s| s.0).min()?;
        let out: Vec<Candidate> = scored
            .into_iter()
            .filter(|s| s.0 == best)
            .map(|(_, i)| Candidate {
                idx: i,
                fit: WordFit::none(),
                evidence: vec![format!("the place `{}` is named so", self.refs[i].name)],
            })
            .collect();
        Some(out)
    }

    fn report_no_match(
        &self,
        rep: &mut Reporter,
        d: &Description,
        ws: &Words,
        rejected: Option<&Decision>,
    ) {
        let phrase = phrase_of(d);
        let mut dg = rep.diag(
            Code::GroundNoMatch,
            format!("nothing in the scene is `{phrase}`"),
            &d.span,
            "not found in the scene",
        );
        // Which word is the problem? The last one that no referent has as a noun word.
        let scene_nouns: Vec<String> = self
            .refs
            .iter()
            .filter(|r| r.kind != RefKind::TableRegion)
            .flat_map(|r| r.nouns.iter().map(|n| n.head.join(" ")))
            .collect();
        let scene_noun_words: BTreeSet<String> = scene_nouns
            .iter()
            .flat_map(|n| n.split(' ').map(str::to_string))
            .collect();
        let head = ws.words.iter().rev().find(|w| {
            !contains_word(&scene_noun_words, &w.text)
                && !self.words.is_position(&w.text)
                && !self.words.is_colour(&w.text)
        });
        let stdlib_cat = |w: &str| {
            self.vocab.categories.iter().find(|c| {
                c.nouns
                    .iter()
                    .any(|n| noun_words(n).iter().any(|x| same_word(x, w)))
            })
        };
        if let Some(h) = head {
            let mut uniq: Vec<&str> = scene_noun_words.iter().map(String::as_str).collect();
            uniq.dedup();
            if let Some(s) = did_you_mean(&h.text, uniq.iter().copied())
                .filter(|s| strsim::damerau_levenshtein(s, &h.text) <= (h.text.len() / 3).max(1))
            {
                if rep.spans {
                    dg = dg.with_fix(rep.source, h.span.clone(), s.clone(), "did you mean");
                } else {
                    dg = dg.with_help(format!("did you mean `{s}`?"));
                }
            } else if let Some(c) = stdlib_cat(&h.text) {
                dg = dg.with_note(format!(
                    "`{}` names the stdlib category `{}`, but this scene has none",
                    h.text, c.name
                ));
            } else {
                dg = dg.with_note(format!(
                    "no category of this scene or of stdlib is called `{}`",
                    h.text
                ));
            }
        } else {
            // Every word is known, but not together: e.g. a colour no such object has.
            let colours: Vec<&str> = ws
                .words
                .iter()
                .map(|w| w.text.as_str())
                .filter(|w| self.words.is_colour(w))
                .collect();
            if !colours.is_empty() {
                let nouns: Vec<&Word> = ws
                    .words
                    .iter()
                    .copied()
                    .filter(|w| !self.words.is_colour(&w.text))
                    .collect();
                let same: Vec<String> = self
                    .refs
                    .iter()
                    .filter(|r| r.kind != RefKind::TableRegion)
                    .filter(|r| {
                        let plain: Vec<&Word> = nouns.clone();
                        self.fit_words(r, &plain).is_some()
                    })
                    .map(describe_with_colour)
                    .collect();
                if !same.is_empty() {
                    dg = dg.with_note(format!("this scene has {}", same.join(", ")));
                }
            }
        }
        let things: Vec<String> = self
            .refs
            .iter()
            .filter(|r| r.kind == RefKind::Entity)
            .map(|r| r.noun())
            .collect::<BTreeSet<_>>()
            .into_iter()
            .collect();
        dg = dg.with_help(format!("the scene has: {}", things.join(", ")));
        if let Some(r) = rejected {
            dg = self.suggest_from_route(rep, d, r, dg);
        }
        rep.push(dg);
    }

    /// `E0207`: the phrase's head noun is nothing in the scene; the referents its modifiers
    /// name are offered as fixes ("the butter knife" -> "the butter").
    fn report_foreign_head(
        &self,
        rep: &mut Reporter,
        d: &Description,
        ws: &Words,
        foreign: &[Candidate],
    ) {
        let Some(h) = foreign[0].fit.foreign_head.map(|i| ws.words[i]) else {
            return;
        };
        let phrase = phrase_of(d);
        let modifier = &foreign[0].fit.noun_text;
        let mut dg = rep
            .diag(
                Code::GroundForeignHead,
                format!("nothing in the scene is a `{}`", h.text),
                &h.span,
                format!("`{phrase}` is a kind of `{}`", h.text),
            )
            .with_note(format!(
                "`{modifier}` names {}, but here it only describes the `{}`",
                foreign
                    .iter()
                    .map(|c| format!("`{}`", self.refs[c.idx].name))
                    .collect::<Vec<_>>()
                    .join(" or "),
                h.text
            ));
        // The fix replaces the words up to the head; relatives after it stay.
        let start = d
            .determiner
            .as_ref()
            .map_or(ws.words[0].span.start, |w| w.span.start);
        let words_span = start..h.span.end;
        let mut offered: Vec<String> = Vec::new();
        for c in foreign {
            let say = self.words_for(&self.refs[c.idx]);
            if offered.contains(&say) || offered.len() >= 3 {
                continue;
            }
            dg = if rep.spans {
                dg.with_fix(
                    rep.source,
                    words_span.clone(),
                    say.clone(),
                    "if you meant it, say",
                )
            } else {
                dg.with_help(format!(
                    "if you meant {}, say `{say}`",
                    self.refs[c.idx].label()
                ))
            };
            offered.push(say);
        }
        rep.push(dg);
    }

    /// `relative`: the relation, the sets its noun phrase names, and its span.
    fn report_relation_fails(
        &self,
        rep: &mut Reporter,
        d: &Description,
        relative: (&str, &[Vec<String>], &Span),
        before: &[Candidate],
        rejected: Option<&Decision>,
    ) {
        let (rel, sets, span) = relative;
        let phrase = phrase_of(d);
        let refs: Vec<String> = sets.iter().flatten().map(|n| format!("`{n}`")).collect();
        let mut dg = rep.diag(
            Code::GroundNoMatch,
            format!("nothing in the scene is `{phrase}`"),
            span,
            format!(
                "no candidate is {} {}",
                rel.replace('_', " "),
                refs.join(" or ")
            ),
        );
        for c in before {
            let r = &self.refs[c.idx];
            let wh = match self.location(&r.name) {
                Some((_, a)) => format!("{} starts at `{a}`", r.label()),
                None => format!("{} has no initial place in the scene", r.label()),
            };
            dg = dg.with_note(wh);
        }
        dg = dg.with_help("check the description against where things start in the scene");
        if let Some(r) = rejected {
            dg = self.suggest_from_route(rep, d, r, dg);
        }
        rep.push(dg);
    }
}

fn describe_cat(r: &Referent) -> String {
    match (&r.kind, &r.category) {
        (RefKind::Entity, Some(c)) => format!("category `{c}`"),
        (RefKind::Entity, None) => "its category's own name".to_string(),
        (_, _) => format!("region `{}`", r.name),
    }
}

fn describe_with_colour(r: &Referent) -> String {
    if r.colours.is_empty() {
        format!("{} (no colour known)", r.label())
    } else {
        format!(
            "{} ({})",
            r.label(),
            r.colours.iter().cloned().collect::<Vec<_>>().join(" and ")
        )
    }
}
