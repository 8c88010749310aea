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

use super::candidates::{is_near, near_spelling, split_of};
use super::referents::{RefKind, World};
use super::words::{contains_word, split_words};
use crate::instr::ast::{Description, Word};
use std::collections::BTreeSet;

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
}
