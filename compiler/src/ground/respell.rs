//! Near spellings of nouns: when no referent fits a description by its words, a word that
//! no declaration of the vocabulary knows and that is one edit from exactly one noun word
//! of the scene (or part word) is read as that word ("the buter" is the butter, "the dor"
//! the door), and the description is matched again. Never silent: each such reading is a
//! `W0205` with a fix (the grounder reports it; this file only finds the reading).
//!
//! The rule is [`super::candidates::near_spelling`]'s (one edit; the noun at least four
//! letters, the word at least four, or three with a letter dropped), applied to the scene's
//! nouns instead of a candidate's attributes, and only to words the vocabulary does not
//! know at all: a known word is never re-read as another ("cap" stays "cap").
//!
//! A position word that names its direction by another word than a noun of the scene
//! does ("the rear slot" for the caddy's "back slot") is read as the direction's own word
//! in a second try, said in the evidence (a synonym of the lexicon, not a guess).
//!
//! "The drawer in the middle of the cabinet" (a relative whose noun phrase is only
//! position words with an `of` owner) is read first as "the middle drawer of the
//! cabinet": the position selects among the owner's parts (`World::position_of`).

use super::candidates::{is_near, near_spelling, split_of, Matched};
use super::describe::RelResolver;
use super::referents::{RefKind, World};
use super::reporter::Reporter;
use super::words::{contains_word, dir_of_word, same_word, split_words};
use crate::diag::Code;
use crate::instr::ast::{Complement, Description, NounPhrase, Word};
use std::collections::BTreeSet;

/// Nothing in `r` came from the semantic route: a re-reading is kept only when its words
/// ground it.
fn by_words(r: &Reporter) -> bool {
    !r.diags.iter().any(|d| d.code == Code::SemanticNounPhrase)
}

/// A word of a description read as a near spelling of a noun word: the word as written
/// and the noun word it is read as.
pub(super) type Respelling = (Word, String);

impl<'a> World<'a> {
    /// `d` with every word that is a near spelling of a noun word of the scene replaced by
    /// it (spans kept), and the replacements; `None` when no word is one.
    pub(super) fn respelt(&self, d: &Description) -> Option<(Description, Vec<Respelling>)> {
        let ws = split_of(d);
        let known = self.known_words();
        let targets: BTreeSet<String> = self
            .refs
            .iter()
            .filter(|r| r.kind != RefKind::TableRegion)
            .flat_map(|r| r.nouns.iter().flat_map(|n| n.head.iter().cloned()))
            .chain(self.words.parts.iter().flat_map(|p| split_words(p)))
            .collect();
        let mut out = d.clone();
        let mut changes = Vec::new();
        for w in &ws.words {
            if contains_word(&known, &w.text) || w.text.chars().any(|c| !c.is_alphabetic()) {
                continue;
            }
            let Some(noun) = near_spelling(&targets, &w.text) else {
                continue;
            };
            // One edit from another known word too: no reading is chosen.
            if known.iter().any(|k| k != noun && is_near(k, &w.text)) {
                continue;
            }
            for x in out.words.iter_mut().filter(|x| x.span == w.span) {
                x.text = noun.to_string();
            }
            changes.push(((*w).clone(), noun.to_string()));
        }
        (!changes.is_empty()).then_some((out, changes))
    }

    /// Every word the vocabulary's declarations and word classes know: the words of every
    /// category's and region's nouns and attributes, and the lexicon's closed classes.
    fn known_words(&self) -> BTreeSet<String> {
        let mut known: BTreeSet<String> = BTreeSet::new();
        let mut add = |s: &str| known.extend(split_words(s));
        for c in &self.vocab.categories {
            c.nouns.iter().chain(&c.attrs).for_each(|s| add(s));
            add(&c.name);
            for r in &c.regions {
                r.nouns.iter().chain(&r.attrs).for_each(|s| add(s));
            }
        }
        let lex = &self.vocab.lexicon;
        for class in lex
            .words
            .iter()
            .chain(&lex.verbs)
            .chain(&lex.relations)
            .chain(&lex.particles)
        {
            class.phrases.iter().for_each(|s| add(s));
        }
        lex.fillers.iter().for_each(|s| add(s));
        known
    }

    /// `d` matched with its near spellings of nouns read as the nouns (`W0205` each, with a
    /// fix), when it has some and then fits; `None` (nothing reported) otherwise.
    pub(super) fn match_respelt(
        &self,
        d: &Description,
        rep: &mut Reporter,
        resolve_rel: &mut RelResolver<'_, 'a>,
    ) -> Option<Matched> {
        let (respelt, changes) = self.respelt(d)?;
        let mut scratch = rep.scratch();
        let m = self
            .match_as_written(&respelt, &mut scratch, resolve_rel)
            .ok()?;
        if !by_words(&scratch) {
            return None;
        }
        for (w, noun) in changes {
            let note = format!(
                "no word of the vocabulary is `{}`; the scene's `{noun}` is one letter away",
                w.text
            );
            rep.misspelt(Code::GroundMisspeltNoun, &w, &noun, note);
        }
        rep.diags.extend(scratch.diags);
        Some(m)
    }

    /// `d` matched with its position words read as their directions' own words ("rear"
    /// as "back", "upper" as "top"), when it has some that differ and then fits; the
    /// evidence says so. `None` (nothing reported) otherwise.
    pub(super) fn match_positions_named(
        &self,
        d: &Description,
        rep: &mut Reporter,
        resolve_rel: &mut RelResolver<'_, 'a>,
    ) -> Option<Matched> {
        let mut read = d.clone();
        let mut said = Vec::new();
        for w in read.words.iter_mut() {
            let Some(dir) = dir_of_word(&w.text).filter(|_| self.words.is_position(&w.text)) else {
                continue;
            };
            if !same_word(dir.word(), &w.text) {
                said.push(format!("`{}` = `{}`", w.text, dir.word()));
                w.text = dir.word().to_string();
            }
        }
        if said.is_empty() {
            return None;
        }
        let mut scratch = rep.scratch();
        let mut m = self
            .match_as_written(&read, &mut scratch, resolve_rel)
            .ok()?;
        if !by_words(&scratch) {
            return None;
        }
        rep.diags.extend(scratch.diags);
        for c in &mut m.cands {
            c.evidence.extend(said.iter().cloned());
        }
        Some(m)
    }

    /// "the drawer in the middle of the cabinet" read as "the middle drawer of the
    /// cabinet": `d` with its relative `in`/`on`/`at`/`to` whose noun phrase is position
    /// words and an owner (`of`) replaced by those words before its own and the `of`
    /// relative; `None` when it has no such relative.
    pub(super) fn position_of(&self, d: &Description) -> Option<Description> {
        let (k, positions, owner) = d.relatives.iter().enumerate().find_map(|(k, c)| {
            if !matches!(c.relation.as_str(), "in" | "on" | "at" | "to") {
                return None;
            }
            let Some(NounPhrase::Description(x)) = &c.np else {
                return None;
            };
            let ws = split_of(x);
            if ws.words.is_empty() || !ws.words.iter().all(|w| self.words.is_position(&w.text)) {
                return None;
            }
            let owner = if let Some(np) = ws.of_tail_phrase() {
                Complement {
                    relation: "of".to_string(),
                    span: np.span(),
                    np: Some(np),
                    part: false,
                }
            } else {
                match x.relatives.as_slice() {
                    [of] if of.relation == "of" && of.np.is_some() => of.clone(),
                    _ => return None,
                }
            };
            let positions: Vec<Word> = ws.words.iter().map(|w| (*w).clone()).collect();
            Some((k, positions, owner))
        })?;
        let mut read = d.clone();
        read.relatives[k] = owner;
        let mut words = positions;
        words.extend(read.words);
        read.words = words;
        Some(read)
    }
}
