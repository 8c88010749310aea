//! The state the builder steps share ([`TreeBuilder`]: the text, the lexer's words, the
//! classified [`TaggedToken`]s and their tag string, the diagnostics) and its accessors
//! from token indices (what pest's pairs hold) back to spans and words.

use crate::diag::{Diagnostic, SourceId, Span};
use crate::instr::ast::{NounPhrase, Word};
use crate::instr::index::{Entry, Index, NONE};
use crate::instr::lexer::Lexed;

#[derive(pest_derive::Parser)]
#[grammar = "../grammar/instruction.pest"]
pub(super) struct Tags;

/// A classified token: one symbol of the tag string.
#[derive(Clone, Copy, Debug)]
pub(super) struct TaggedToken {
    pub(super) tag: u8,
    /// Lexer tokens covered: `first..last`.
    pub(super) first: u32,
    pub(super) last: u32,
    /// Lexicon entry, or NONE.
    pub(super) entry: u32,
    /// Value of a number or ordinal written in digits.
    pub(super) value: u32,
    pub(super) start: u32,
    pub(super) end: u32,
}

/// One parse: the input, its words and classified tokens, and what was reported.
pub(super) struct TreeBuilder<'a> {
    pub(super) ix: &'a Index,
    pub(super) text: &'a str,
    pub(super) source: SourceId,
    pub(super) lexed: Lexed,
    pub(super) toks: Vec<TaggedToken>,
    /// The tag string pest parses: one symbol per token of `toks`.
    pub(super) tags: String,
    /// Scratch: the lexicon word id of each lexer token.
    pub(super) ids: Vec<u32>,
    pub(super) diags: Vec<Diagnostic>,
    /// See [`crate::instr::ast::Instruction::mentions`].
    pub(super) mentions: Vec<NounPhrase>,
    /// A noun phrase set off by a comma before a clause ("the bowl on the cabinet, put it
    /// on the plate"), until the clause after it takes it for its pronoun.
    pub(super) topic: Option<NounPhrase>,
}

impl<'a> TreeBuilder<'a> {
    pub(super) fn span(&self, i: usize) -> Span {
        let t = &self.toks[i];
        t.start as usize..t.end as usize
    }

    pub(super) fn span_of(&self, start: usize, end: usize) -> Span {
        if start >= end || end > self.toks.len() {
            let at = self
                .toks
                .get(start)
                .map(|t| t.start as usize)
                .unwrap_or(self.text.len());
            return at..at;
        }
        self.toks[start].start as usize..self.toks[end - 1].end as usize
    }

    pub(super) fn entry(&self, i: usize) -> Option<&'a Entry> {
        let e = self.toks.get(i)?.entry;
        let ix: &'a Index = self.ix;
        (e != NONE).then(|| &ix.entries[e as usize])
    }

    /// The normalised text of a token ("pick up", "to the left").
    pub(super) fn text_of(&self, i: usize) -> String {
        let t = &self.toks[i];
        let mut s = String::new();
        for k in t.first..t.last {
            if k > t.first {
                s.push(' ');
            }
            s.push_str(self.lexed.text(&self.lexed.tokens[k as usize]));
        }
        s
    }

    pub(super) fn word(&self, i: usize) -> Word {
        Word {
            text: self.text_of(i),
            span: self.span(i),
        }
    }

    pub(super) fn lex_word(&self, k: usize) -> Word {
        let t = &self.lexed.tokens[k];
        Word {
            text: self.lexed.text(t).to_string(),
            span: t.span(),
        }
    }

    pub(super) fn class_of_verb(&self, i: usize) -> String {
        match self.entry(i).and_then(|e| e.verb) {
            Some((c, _)) => self.ix.class_name(c).to_string(),
            None => String::new(),
        }
    }

    pub(super) fn relation_class(&self, i: usize) -> &'a str {
        let ix: &'a Index = self.ix;
        match self.entry(i).and_then(|e| e.relation) {
            Some(c) => ix.class_name(c),
            None => "",
        }
    }

    pub(super) fn number(&self, i: usize) -> u32 {
        match self.entry(i) {
            Some(e) => e.numeral.or(e.ordinal).unwrap_or(0),
            None => self.toks[i].value,
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use pest::Parser as _;
    use proptest::prelude::*;

    proptest! {
        /// Every tag string parses: what is not a clause is junk, never a parse error.
        #[test]
        fn the_clause_grammar_is_total(tags in "[0-6rfdtkqasbexchy,.]{0,48}") {
            let parsed = Tags::parse(Rule::instruction, &tags);
            prop_assert!(parsed.is_ok(), "{tags}: {parsed:?}");
        }
    }
}
