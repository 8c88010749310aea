//! Classification: the lexer's words against the lexicon's phrase trie, longest match
//! first, into [`TaggedToken`]s with one tag symbol each; fillers are dropped, a verb after
//! a copula is read as the state it names ("the drawer is open", "should be put"), and an instruction longer than
//! [`MAX_TOKENS`] is cut (`E0112`).

use super::builder::{TaggedToken, TreeBuilder};
use crate::diag::{Code, Diagnostic};
use crate::instr::index::{class, tag, Index, NONE};
use crate::instr::lexer::{Kind, Token};

/// The most classified tokens one instruction may have; the rest is reported (E0112).
pub const MAX_TOKENS: usize = 1000;

/// Forms of "be": a verb right after one is read as an adjective ("the drawer is open").
const COPULAS: [&str; 6] = ["is", "are", "was", "were", "be", "been"];

impl<'a> TreeBuilder<'a> {
    pub(super) fn classify(&mut self) {
        let toks = &self.lexed.tokens;
        let mut ids = std::mem::take(&mut self.ids);
        ids.clear();
        ids.extend(toks.iter().map(|t| match t.kind {
            Kind::Word | Kind::Possessive => self.ix.word_id(self.lexed.text(t)),
            _ => NONE,
        }));
        let mut i = 0;
        while i < toks.len() {
            let t = toks[i];
            let (tag, len, entry, value) = match t.kind {
                Kind::Comma => (tag::COMMA, 1, NONE, 0),
                Kind::Stop => (tag::STOP, 1, NONE, 0),
                Kind::Number(v) => (tag::NUMERAL, 1, NONE, v),
                Kind::Ordinal(v) => (tag::ORDINAL, 1, NONE, v),
                Kind::Word | Kind::Possessive => match self.ix.longest(&ids[i..]) {
                    // The second part of a hyphen compound is part of a word ("top-left").
                    Some((e, len))
                        if t.joined
                            && matches!(
                                self.ix.entries[e as usize].tag,
                                tag::PARTICLE | tag::VERB | tag::GERUND
                            ) =>
                    {
                        (tag::WORD, len, e, 0)
                    }
                    Some((e, len)) => (self.ix.entries[e as usize].tag, len, e, 0),
                    None => (
                        if t.kind == Kind::Possessive {
                            tag::POSSESSIVE
                        } else {
                            tag::WORD
                        },
                        1,
                        NONE,
                        0,
                    ),
                },
            };
            // A verb right after an article, a quantifier or a noun is a noun ("the light",
            // "the led light", "both lights", "the switch"): an imperative verb starts its
            // clause. A copula after an article or a quantifier is a noun too ("both lights
            // are on"). Right after a noun, a verb that is also a particle names the state
            // the verb leaves its object in ("pull the drawer open", "push it shut").
            let prev = self.toks.last().map(|p| p.tag);
            let after_noun = matches!(prev, Some(tag::WORD | tag::PRONOUN))
                && !(self.toks.len() >= 2
                    && matches!(self.toks[self.toks.len() - 2].tag, tag::COPULA | tag::MODAL));
            let resultative = entry != NONE && self.ix.entries[entry as usize].particle.is_some();
            let tag = if tag == tag::VERB && after_noun && resultative {
                tag::PARTICLE
            } else if tag == tag::VERB
                && matches!(prev, Some(tag::DETERMINER | tag::WORD | tag::QUANTIFIER))
                || matches!(tag, tag::COPULA | tag::MODAL)
                    && matches!(prev, Some(tag::DETERMINER | tag::QUANTIFIER))
            {
                tag::WORD
            } else {
                tag
            };
            // A number word that starts a hyphen compound is part of a word ("two-tone").
            let tag = if tag == tag::NUMERAL
                && t.kind == Kind::Word
                && toks.get(i + len).is_some_and(|n| n.joined)
            {
                tag::WORD
            } else {
                tag
            };
            // After a copula of the lexicon (maybe with one adverb between: "is still
            // open") a verb names a state: "if the drawer is open", "should be put". After a
            // copula the lexicon does not declare, it is an adjective.
            let n = self.toks.len();
            let copula = |k: usize| matches!(self.toks[k].tag, tag::COPULA | tag::MODAL);
            let tag = if !matches!(tag, tag::VERB | tag::GERUND) {
                tag
            } else if n >= 1 && copula(n - 1)
                || n >= 2 && self.toks[n - 1].tag == tag::WORD && copula(n - 2)
            {
                tag::STATE
            } else if self.toks.last().is_some_and(|p| {
                p.tag == tag::WORD && COPULAS.contains(&self.lexed.text(&toks[p.first as usize]))
            }) {
                tag::WORD
            } else {
                tag
            };
            // `to` right before a verb starts a purpose: "push the button to turn it off".
            // A longer phrase of the class that ends in a `to` of its own ("up to") gives
            // its words before that `to` back: "move the switch up to turn the bulb on".
            if matches!(tag, tag::VERB) && self.toks.last().is_some_and(|p| is_to(self.ix, p)) {
                split_purpose_to(self.ix, toks, &mut self.toks, &ids);
                if let Some(p) = self.toks.last_mut() {
                    p.tag = tag::PURPOSE;
                }
            }
            // "right next to the plate", "directly behind the box": a degree word right
            // before a relation (other than a bare `to`: "slide it right to the edge")
            // sharpens the relation; it is no direction and no word of a description.
            if tag == tag::RELATION && !is_to_entry(self.ix, entry) && self.intensifier_last() {
                self.toks.pop();
            }
            let last = toks[i + len - 1];
            if tag != tag::FILLER {
                self.toks.push(TaggedToken {
                    tag,
                    first: i as u32,
                    last: (i + len) as u32,
                    entry,
                    value,
                    start: t.start,
                    end: last.end,
                });
            }
            i += len;
        }
        if self.toks.len() > MAX_TOKENS {
            let span = self.toks[MAX_TOKENS].start as usize..self.text.len();
            self.diags.push(
                Diagnostic::new(
                    Code::InstructionTooLong,
                    format!(
                        "the instruction has {} words; only the first {MAX_TOKENS} are read",
                        self.toks.len()
                    ),
                )
                .at(self.source, span, "not read"),
            );
            self.toks.truncate(MAX_TOKENS);
        }
        self.ids = ids;
        self.tags.clear();
        self.tags.extend(self.toks.iter().map(|t| t.tag as char));
    }
}

/// Is `p` a relation of class `to`?
fn is_to(ix: &Index, p: &TaggedToken) -> bool {
    p.tag == tag::RELATION && is_to_entry(ix, p.entry)
}

/// Is the lexicon entry `entry` a relation of class `to`?
fn is_to_entry(ix: &Index, entry: u32) -> bool {
    ix.entries
        .get(entry as usize)
        .is_some_and(|e| e.relation.is_some_and(|r| ix.class_name(r) == class::TO))
}

/// Words that, right before a relation, only say how exactly it holds.
const INTENSIFIERS: [&str; 4] = ["right", "directly", "immediately", "exactly"];

impl TreeBuilder<'_> {
    /// Is the last token one word of [`INTENSIFIERS`] that no determiner or relation comes
    /// right before ("the right", "to right" stay a position or a direction)?
    fn intensifier_last(&self) -> bool {
        let n = self.toks.len();
        let Some(p) = self.toks.last() else {
            return false;
        };
        let word = self
            .lexed
            .text(&self.lexed.tokens[p.first as usize])
            .to_lowercase();
        p.last - p.first == 1
            && matches!(p.tag, tag::PARTICLE | tag::WORD)
            && INTENSIFIERS.contains(&word.as_str())
            && !(n >= 2 && matches!(self.toks[n - 2].tag, tag::DETERMINER | tag::RELATION))
    }
}

/// The last token of `out` is a `to` phrase of several words ("up to") before a verb: when
/// its last word alone is a `to` phrase too, the words before it are classified again on
/// their own (longest match, fillers dropped) and the last token keeps only that word.
fn split_purpose_to(ix: &Index, toks: &[Token], out: &mut Vec<TaggedToken>, ids: &[u32]) {
    let Some(&p) = out.last() else {
        return;
    };
    let (first, last) = (p.first as usize, p.last as usize);
    if last - first < 2 {
        return;
    }
    let Some((e, 1)) = ix.longest(&ids[last - 1..last]) else {
        return;
    };
    let alone = TaggedToken { entry: e, ..p };
    if !is_to(ix, &alone) {
        return;
    }
    out.pop();
    let mut k = first;
    while k < last - 1 {
        let (tag, len, entry) = match ix.longest(&ids[k..last - 1]) {
            Some((e, len)) => (ix.entries[e as usize].tag, len, e),
            None => (tag::WORD, 1, NONE),
        };
        if tag != tag::FILLER {
            out.push(TaggedToken {
                tag,
                first: k as u32,
                last: (k + len) as u32,
                entry,
                value: 0,
                start: toks[k].start,
                end: toks[k + len - 1].end,
            });
        }
        k += len;
    }
    let t = toks[last - 1];
    out.push(TaggedToken {
        first: (last - 1) as u32,
        start: t.start,
        ..alone
    });
}
