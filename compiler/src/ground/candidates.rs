//! Candidates of a description: the referents whose words fit it ([`WordFit`]: the noun
//! that matched, attributes, position words, unexplained words, colours not mentioned), and
//! the facts that keep each in the running ([`Candidate::evidence`]).

use super::referents::{Referent, World};
use super::words::{contains_word, each_form, find_run, form_hash, same_word, STOP_WORDS};
use crate::instr::ast::{Description, NounPhrase, Word};

/// How a referent's words fit a description.
#[derive(Clone, Debug)]
pub struct WordFit {
    /// Indices (into the description's words) of the noun that matched, if any.
    pub noun: Vec<usize>,
    pub noun_text: String,
    pub attrs: Vec<usize>,
    pub spatial: Vec<usize>,
    pub unexplained: Vec<usize>,
    /// Colours of the referent the description did not mention (when it mentions any).
    pub colour_extra: usize,
    /// The index of the phrase's last word when it is an unexplained noun after the noun
    /// that matched, and a noun that heads some category ("knife" in "butter knife", a
    /// stdlib category): English compounds are headed on the right, so the phrase names a
    /// kind of that last word, and the referent does not fit. A word no category is named
    /// by ("closest", "instead") stays an ignored word (`W0201`).
    pub foreign_head: Option<usize>,
    /// Words read as a near spelling of one of the referent's attributes ("yelow" for
    /// "yellow": one edit, both at least four letters, the only such attribute), with it:
    /// counted with `attrs`, always reported (`W0204`).
    pub misspelt: Vec<(usize, String)>,
    /// Negators and the attributes they deny, which the referent lacks ("neither red nor
    /// blue" of the pink block): explained words, said as "not red" in the evidence.
    pub denied: Vec<usize>,
}

impl WordFit {
    /// The fit of a referent chosen by something other than its words (a place's name,
    /// the semantic route): no word is accounted for.
    pub(super) fn none() -> WordFit {
        WordFit {
            noun: vec![],
            noun_text: String::new(),
            attrs: vec![],
            spatial: vec![],
            unexplained: vec![],
            colour_extra: 0,
            foreign_head: None,
            misspelt: vec![],
            denied: vec![],
        }
    }
    pub(super) fn key(&self) -> (usize, usize, usize) {
        (
            self.unexplained.len(),
            self.spatial.len(),
            self.colour_extra,
        )
    }
}

/// A candidate referent with the facts that keep it in the running.
#[derive(Clone, Debug)]
pub struct Candidate {
    pub idx: usize,
    pub fit: WordFit,
    pub evidence: Vec<String>,
}

/// The words of a description, with "X of Y" split off when the parser left "of" inside.
pub struct Words<'d> {
    pub words: Vec<&'d Word>,
    /// Words after an inner "of", as an implicit `of` relative.
    pub of_tail: Vec<&'d Word>,
}

impl Words<'_> {
    /// The words after an inner "of" as the noun phrase of an implicit `of` relative
    /// (`None` when there are none).
    pub fn of_tail_phrase(&self) -> Option<NounPhrase> {
        let (first, last) = (self.of_tail.first()?, self.of_tail.last()?);
        Some(NounPhrase::Description(Description {
            span: first.span.start..last.span.end,
            determiner: None,
            quantifier: None,
            ordinal: None,
            words: self.of_tail.iter().map(|w| (*w).clone()).collect(),
            plural: false,
            relatives: vec![],
        }))
    }
}

pub fn split_of(d: &Description) -> Words<'_> {
    let ws: Vec<&Word> = d
        .words
        .iter()
        .filter(|w| !STOP_WORDS.contains(&w.text.as_str()))
        .collect();
    match ws.iter().position(|w| w.text == "of") {
        Some(i) if i > 0 && i + 1 < ws.len() => Words {
            words: ws[..i].to_vec(),
            of_tail: ws[i + 1..].to_vec(),
        },
        _ => Words {
            words: ws,
            of_tail: Vec::new(),
        },
    }
}

/// The one attribute of `attrs` that `w` is a near spelling of: one edit apart (a letter
/// added, dropped, changed or two swapped), the attribute of at least four letters and `w`
/// of at least four, or three with a letter dropped ("blu" for "blue"; "rad" is not read
/// as "red"). `None` when no attribute or several are.
pub(super) fn near_spelling<'s>(
    attrs: impl IntoIterator<Item = &'s String>,
    w: &str,
) -> Option<&'s str> {
    if w.len() < 3 {
        return None;
    }
    let mut near = attrs.into_iter().filter(|a| is_near(a, w));
    match (near.next(), near.next()) {
        (Some(a), None) => Some(a.as_str()),
        _ => None,
    }
}

/// `w` is a near spelling of `a` by [`near_spelling`]'s rule.
pub(super) fn is_near(a: &str, w: &str) -> bool {
    a.len() >= 4
        && w.len() >= 3
        && (w.len() >= 4 || a.len() == w.len() + 1)
        && strsim::damerau_levenshtein(a, w) == 1
}

impl<'a> World<'a> {
    /// How `r` fits the words, or `None` if it does not (no noun, a colour it lacks, or a
    /// word saying the hand holds it when it does not).
    pub fn fit_words(&self, r: &Referent, words: &[&Word]) -> Option<WordFit> {
        let hay: Vec<&str> = words.iter().map(|w| w.text.as_str()).collect();
        self.fit_hay(r, &hay)
    }

    /// The referents (ascending indices) [`World::fit_hay`] can accept for `hay`: those with
    /// a noun starting with one of its words, or all of them when a word fits anything
    /// ("thing"). Every other referent has no noun to match, so `fit_hay` refuses it.
    pub fn may_fit(&self, hay: &[&str]) -> Vec<usize> {
        if hay.iter().any(|w| self.words.generic.contains(*w)) {
            return (0..self.refs.len()).collect();
        }
        let mut forms = Vec::new();
        let mut buf = String::new();
        for w in hay {
            each_form(w, &mut buf, |f| forms.push(form_hash(f)));
        }
        (0..self.refs.len())
            .filter(|&i| {
                let starts = &self.refs[i].starts;
                forms.iter().any(|h| starts.binary_search(h).is_ok())
            })
            .collect()
    }

    /// [`World::fit_words`] over the words' texts (a description's, split once for all
    /// referents).
    pub fn fit_hay(&self, r: &Referent, hay: &[&str]) -> Option<WordFit> {
        let mut best: Option<(usize, usize, usize, Vec<usize>)> = None; // (start, len, noun, at)
        for (k, n) in r.nouns.iter().enumerate() {
            let at = match find_run(hay, &n.head) {
                Some(start) => Some((start..start + n.head.len()).collect()),
                None => self.split_run(r, hay, &n.head),
            };
            if let Some(at) = at {
                let (start, len) = (at[0], n.head.len());
                let better = match &best {
                    None => true,
                    Some((bs, bl, _, _)) => len > *bl || (len == *bl && start > *bs),
                };
                if better {
                    best = Some((start, len, k, at));
                }
            }
        }
        let (noun, noun_text) = match best {
            Some((_, _, k, at)) => (at, r.nouns[k].head.join(" ")),
            None => match hay.iter().rposition(|w| self.words.generic.contains(*w)) {
                Some(i) => (vec![i], hay[i].to_string()),
                None => return None,
            },
        };
        let mut fit = WordFit {
            noun,
            noun_text,
            attrs: vec![],
            spatial: vec![],
            unexplained: vec![],
            colour_extra: 0,
            foreign_head: None,
            misspelt: vec![],
            denied: vec![],
        };
        let mut mentioned: Vec<&str> = Vec::new();
        let mut denied = false;
        for (i, w) in hay.iter().enumerate() {
            if fit.noun.contains(&i) {
                continue;
            }
            // "neither red nor blue": a negator and the attribute it denies are explained
            // by a referent without the attribute; one with it does not fit.
            let deny = std::mem::take(&mut denied);
            if self.words.negators.contains(*w) {
                fit.denied.push(i);
                denied = true;
                continue;
            }
            if deny && (self.words.is_colour(w) || self.decl_attr(w)) {
                if contains_word(&r.attrs, w) {
                    return None;
                }
                fit.denied.push(i);
                continue;
            }
            let colour = self.words.is_colour(w);
            if colour {
                mentioned.push(w);
            }
            if contains_word(&r.attrs, w) {
                fit.attrs.push(i);
            } else if colour || self.words.is_held(w) {
                return None;
            } else if self.words.is_position(w) {
                fit.spatial.push(i);
            } else if let Some(a) = near_spelling(&r.attrs, w) {
                if self.words.is_colour(a) {
                    mentioned.push(a);
                }
                fit.attrs.push(i);
                fit.misspelt.push((i, a.to_string()));
            } else {
                fit.unexplained.push(i);
            }
        }
        let last = hay.len().saturating_sub(1);
        if fit.unexplained.last() == Some(&last)
            && fit.noun.iter().all(|&n| n < last)
            && !self.words.generic.contains(hay[last])
            && !self.words.is_package(hay[last])
            && self.words.is_category_head(hay[last])
        {
            fit.foreign_head = Some(last);
        }
        if !mentioned.is_empty() {
            fit.colour_extra = r
                .colours
                .iter()
                .filter(|c| !mentioned.contains(&c.as_str()))
                .count();
        }
        Some(fit)
    }
}

impl<'a> World<'a> {
    /// A noun of several words said with adjectives of `r` between them ("small porcelain
    /// dish" for the porcelain ramekin's noun "small dish"): the indices of its words,
    /// the head the last occurrence of its last word, every word between an attribute of
    /// `r` or a position word. `None` when the noun is one word or not said so.
    fn split_run(&self, r: &Referent, hay: &[&str], noun: &[String]) -> Option<Vec<usize>> {
        let (head, mods) = noun.split_last()?;
        if mods.is_empty() {
            return None;
        }
        let end = hay.iter().rposition(|w| same_word(w, head))?;
        let mut at = Vec::with_capacity(noun.len());
        let mut i = 0;
        for m in mods {
            i += hay[i..end].iter().position(|w| same_word(w, m))?;
            at.push(i);
            i += 1;
        }
        at.push(end);
        let between = (at[0]..end).filter(|k| !at.contains(k));
        let adjectives = between
            .clone()
            .all(|k| contains_word(&r.attrs, hay[k]) || self.words.is_position(hay[k]));
        (adjectives && between.count() > 0).then_some(at)
    }

    /// `w` is an attribute some referent of the scene has.
    fn decl_attr(&self, w: &str) -> bool {
        self.refs.iter().any(|r| contains_word(&r.attrs, w))
    }
}

/// The result of matching a description before counting: the candidates and whether a
/// preference (not the words themselves) decided between fitting candidates.
pub struct Matched {
    pub cands: Vec<Candidate>,
    /// Candidates a preference set aside, with the reason (for notes).
    pub set_aside: Vec<(usize, String)>,
}

#[cfg(test)]
mod tests {
    use super::near_spelling;
    use std::collections::BTreeSet;

    #[test]
    fn a_near_spelling_is_one_edit_from_exactly_one_long_enough_attribute() {
        let attrs: BTreeSet<String> = ["yellow", "white", "red", "wooden", "woolen"]
            .map(String::from)
            .into();
        assert_eq!(near_spelling(&attrs, "yelow"), Some("yellow"));
        assert_eq!(near_spelling(&attrs, "whtie"), Some("white"));
        // Too short to tell a typo from another word.
        assert_eq!(near_spelling(&attrs, "rad"), None);
        // Two edits away.
        assert_eq!(near_spelling(&attrs, "yllw"), None);
        // One edit from two attributes: no reading is chosen.
        assert_eq!(near_spelling(&attrs, "wooen"), None);
        // Three letters: only a dropped letter of a longer attribute.
        let blue: BTreeSet<String> = ["blue", "red"].map(String::from).into();
        assert_eq!(near_spelling(&blue, "blu"), Some("blue"));
        assert_eq!(near_spelling(&blue, "bleu"), Some("blue"));
        assert_eq!(near_spelling(&blue, "bla"), None);
    }
}
