//! Descriptions that point back at the discourse (the grounder's methods, used by
//! `Grounder::np` before a description is matched as written):
//! - **"there"** (a description of that one word) is a locative pro-form: it refers back
//!   like "it", for the slot's types ("drop it in there" after "the basket");
//! - **"one"** as the head ("the left one", "the blu one") stands for the head noun of the
//!   description grounded last, or of the last context mention ("stack the middle block
//!   on the left one": the left block).
//!   The reading is kept only when it grounds to things the slot accepts ("put it on the
//!   left one" after "the red mug" is still any left thing, the plate); the evidence says
//!   which noun `one` stood for;
//! - **a partitive "one of"** ("the left one of the two black bowls") is the words before
//!   `one` said of the group the `of` phrase names, which must ground as said ("the left
//!   black bowl" among those two);
//! - **"one" in a relative** of a description stands for the description's own head ("the
//!   upper block off the lower one": the lower block);
//! - **its own part** ("close the desk drawer by its handle", "lift the mug by its
//!   handle"): a relative whose noun phrase is only a possessive and a part word says how
//!   the thing is handled, not where it is; it is left out, with `N0205`;
//! - **a demonstrative** ("that compartment", "this plate") means what the words mean when
//!   they ground as written; when they ground nothing, it is the last thing mentioned
//!   that the words fit or that was named by a noun with the same head ("the bottom
//!   compartment of the white cupboard ... push that compartment shut"), with `N0207`.

use super::candidates::split_of;
use super::grounder::Grounder;
use super::model::{Bound, Resolution};
use super::phrase::phrase_of;
use super::typing::{fit, Fit};
use super::words::same_word;
use crate::diag::Code;
use crate::instr::ast::{Description, NounPhrase, Quantifier, Word};

/// Determiners that point back at one thing mentioned before.
const DEMONSTRATIVES: [&str; 2] = ["that", "this"];

/// Possessive determiners: "its handle" is a part of the thing just named.
const POSSESSIVES: [&str; 2] = ["its", "their"];

/// Head words that stand for the noun said before ("the left one", "the red ones").
const ONE: [&str; 2] = ["one", "ones"];

/// The word "there" when `d` is nothing else.
fn locative_pronoun(d: &Description) -> Option<&Word> {
    match d.words.as_slice() {
        [w] if w.text == "there"
            && d.determiner.is_none()
            && d.relatives.is_empty()
            && d.quantifier.is_none()
            && d.ordinal.is_none() =>
        {
            Some(w)
        }
        _ => None,
    }
}

impl<'a> Grounder<'a> {
    /// "there": like "it", for the slot (`None` when `d` is not that word alone).
    pub(super) fn there(
        &mut self,
        d: &Description,
        want: &[String],
        exclude: &[String],
    ) -> Option<Result<Vec<Bound>, ()>> {
        let word = locative_pronoun(d)?;
        Some(
            self.disc
                .pronoun(word, false, want, exclude, &self.world, &mut self.rep),
        )
    }

    /// `d` without its relatives that name a part of the thing itself ("by its handle"),
    /// with `N0205` for each; `None` when it has none.
    pub(super) fn without_own_parts(&mut self, d: &Description) -> Option<Description> {
        let words = self.world.words;
        let own = |np: &Option<NounPhrase>| {
            matches!(np, Some(NounPhrase::Description(x))
                if x.relatives.is_empty()
                    && x.determiner.as_ref().is_some_and(|w| POSSESSIVES.contains(&w.text.as_str()))
                    && matches!(x.words.as_slice(), [w] if words.is_part(&w.text)))
        };
        if !d.relatives.iter().any(|c| own(&c.np)) {
            return None;
        }
        let mut read = d.clone();
        for c in d.relatives.iter().filter(|c| own(&c.np)) {
            let Some(NounPhrase::Description(x)) = &c.np else {
                continue;
            };
            let dg = self
                .rep
                .diag(
                    Code::PartForWhole,
                    format!(
                        "`{}` is part of the thing itself: it says how to handle it, not which it is",
                        phrase_of(x)
                    ),
                    &x.span,
                    "a part of the thing itself",
                )
                .with_note("the step acts on the thing; the part is left out of its description");
            self.rep.push(dg);
        }
        read.relatives.retain(|c| !own(&c.np));
        Some(read)
    }

    /// "the left one of the two black bowls": the words before `one` with the group's
    /// words and relatives, when the group grounds as said (`None`: not a partitive, or the
    /// group does not ground; `d` is then read otherwise).
    pub(super) fn partitive(
        &mut self,
        d: &Description,
        want: &[String],
        exclude: &[String],
    ) -> Option<Result<Vec<Bound>, ()>> {
        let last = d.words.last()?;
        if !ONE.contains(&last.text.as_str()) {
            return None;
        }
        let k = d.relatives.iter().position(|c| {
            c.relation == "of"
                && matches!(&c.np, Some(NounPhrase::Description(x)) if x.plural
                    || matches!(x.quantifier, Some(Quantifier::Count(_) | Quantifier::Both | Quantifier::All)))
        })?;
        let Some(NounPhrase::Description(group)) = d.relatives[k].np.clone() else {
            return None;
        };
        let (said, _) = self.on_scratch(|g| g.description(&group, &[]));
        said.ok()?;
        let mut read = d.clone();
        read.relatives.remove(k);
        read.words.pop();
        read.words.extend(group.words.iter().cloned());
        read.relatives.extend(group.relatives.iter().cloned());
        read.ordinal = read.ordinal.or(group.ordinal.clone());
        let (r, found) = self.on_scratch(|g| g.description(&read, want));
        let bs = r.ok()?;
        if bs.iter().any(|b| exclude.contains(&b.name)) {
            return None;
        }
        self.rep.diags.extend(found.diags);
        Some(Ok(bs))
    }

    /// `d` with its head `one` read as the noun grounded last, when that reading grounds
    /// to things the slot accepts (`None`: read `d` as written).
    pub(super) fn one_anaphora(
        &mut self,
        d: &Description,
        want: &[String],
        exclude: &[String],
    ) -> Option<Result<Vec<Bound>, ()>> {
        let head = self.last_head.clone()?;
        let last = d.words.last()?;
        if !ONE.contains(&last.text.as_str()) {
            return None;
        }
        let mut read = d.clone();
        let n = read.words.len();
        read.words[n - 1].text = head.clone();
        let (r, found) = self.on_scratch(|g| g.description(&read, want));
        let bs = r.ok()?;
        if bs
            .iter()
            .any(|b| fit(&b.name, want, &self.world) == Fit::No || exclude.contains(&b.name))
        {
            // Nor a thing the step already names ("put it on the left one" when it is the
            // left block): that reading is no reading.
            return None;
        }
        self.rep.diags.extend(found.diags);
        let why = format!("`{}` = `{head}`, the noun said before", last.text);
        Some(Ok(bs
            .into_iter()
            .map(|mut b| {
                b.evidence.insert(0, why.clone());
                b
            })
            .collect()))
    }

    /// "that compartment": as written when it grounds, else the last thing mentioned that
    /// it fits or that a noun with its head named (`N0207`); `None` when `d` is not a
    /// demonstrative of one thing or nothing mentioned fits (read `d` as written).
    pub(super) fn demonstrative(
        &mut self,
        d: &Description,
        want: &[String],
        exclude: &[String],
    ) -> Option<Result<Vec<Bound>, ()>> {
        let det = d.determiner.as_ref()?;
        if !DEMONSTRATIVES.contains(&det.text.as_str()) || d.plural || d.quantifier.is_some() {
            return None;
        }
        let (r, found) = self.on_scratch(|g| g.description(d, want));
        if r.is_ok() {
            self.rep.diags.extend(found.diags);
            return Some(r);
        }
        let head = d.words.last()?;
        let words = split_of(d).words;
        let world = &self.world;
        let fits = |name: &str| {
            world.refs.iter().find(|r| r.name == name).is_some_and(|r| {
                world.fit_words(r, &words).is_some()
                    || r.nouns
                        .iter()
                        .any(|n| n.head.last().is_some_and(|h| same_word(h, &head.text)))
            })
        };
        let name = self
            .disc
            .mentions
            .iter()
            .rev()
            .map(|m| m.name.as_str())
            .filter(|n| !exclude.iter().any(|e| e == n))
            .find(|n| fits(n) && fit(n, want, world) != Fit::No)?
            .to_string();
        let phrase = phrase_of(d);
        let dg = self
            .rep
            .diag(
                Code::DemonstrativeBack,
                format!("`{phrase}` is read as `{name}`, mentioned before"),
                &d.span,
                "points back",
            )
            .with_note(format!(
                "nothing in the scene is `{phrase}` by its words; `{name}` is the last thing mentioned that is a `{}`",
                head.text
            ));
        self.rep.push(dg);
        Some(Ok(vec![Bound {
            name: name.clone(),
            span: Some(d.span.clone()),
            resolution: Resolution::Discourse,
            evidence: vec![format!(
                "`{phrase}` = the last thing mentioned that is a `{}`",
                head.text
            )],
        }]))
    }
}

/// `np` with a head `one` read as `head` (the head noun of the description it is a
/// relative of: "the upper block off the lower one"); `None` when its head is not `one`.
pub(super) fn one_as(np: &NounPhrase, head: &Word) -> Option<NounPhrase> {
    let NounPhrase::Description(x) = np else {
        return None;
    };
    let last = x.words.last()?;
    if !ONE.contains(&last.text.as_str()) || ONE.contains(&head.text.as_str()) {
        return None;
    }
    let mut read = x.clone();
    let n = read.words.len();
    read.words[n - 1].text = head.text.clone();
    Some(NounPhrase::Description(read))
}
