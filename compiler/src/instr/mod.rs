//! The instruction language: natural-language robot instructions.
//!
//! Phases, each a module with one entry point:
//! - [`lexer`]: logos token stream with byte spans; normalisation (case, apostrophes,
//!   hyphens, numbers) keeping spans into the original text;
//! - `index`: the lexicon compiled once per [`Lexicon`]: phrase trie, tags, frame shapes;
//! - `parser`: longest-match classification of the words against the lexicon, the clause
//!   grammar (`grammar/instruction.pest`, over a tag string of the classified tokens) and the
//!   builder of the syntax tree of [`ast`]; never fails, returns what it understood plus
//!   every error;
//! - `lower`: clauses to draft primitive steps through the lexicon's frames.
//!
//! Data flows one way: text -> tokens -> [`ast::Instruction`] -> [`ast::DraftStep`]s, which
//! `ground` resolves against a scene.
//!
//! The entry point is a [`Parser`]: the lexicon compiled once ([`Parser::new`]), then
//! [`Parser::parse`] and [`Parser::lower`] per instruction. The driver keeps one per
//! vocabulary (stdlib's is shared process-wide) and rebuilds it when a `.nsv` file extends
//! the lexicon. [`lexer`] is public for the language server's semantic tokens.
//!
//! # Why logos for the words and pest for the clauses
//!
//! Words need a lexer that is fast, keeps byte spans, and never fails: logos compiles the
//! token regexes (letters with inner apostrophes/hyphens, numbers, `2nd`, punctuation) into
//! one DFA and gives error tokens on char boundaries. Normalisation (case folding, `don't` =
//! `do not`, `let's` = `let us`, `robot's` = `robot` + possessive, hyphen compounds split
//! into words but marked as joined) happens on those tokens and keeps spans into the
//! original text.
//!
//! Clauses need a grammar a reader can check: ordered choice, lookahead and repetition over
//! *word classes*, not over characters. pest parses `&str` only and has no external-lexer
//! support, so each classified token becomes one ASCII symbol (`4` verb, `d` determiner,
//! `r` relation, `0` other word, ...; the table is at the top of the grammar) and pest
//! parses that string; a pair's byte offset is a token index. Multi-word phrases ("pick
//! up", "to the left of", "i want you to") are already single tokens by then (longest
//! match in a phrase trie over word ids), and fillers are dropped before the tag string is
//! built.
//!
//! pest reports one error per parse and cannot recover, so the grammar is **total** by
//! construction: `instruction = (unit | sep | junk)*`, where `junk` is any run of tokens up
//! to the next boundary (`,` `.` `then` an ordering word, a verb, `and` + verb). A property
//! test checks that every string over the tag alphabet parses. The builder then explains
//! each junk run on its own (unknown verb with did-you-mean, no verb, dangling determiner,
//! negation, condition, `or`, connective without an action), so one run reports every
//! problem and keeps every clause around them. The grammar has no input-driven recursion
//! (`of` chains are flat repetitions), so stack depth does not grow with the input. A
//! possessive is an `of` chain written the other way round: the builder turns "the
//! cabinet's top drawer" into "top drawer of the cabinet" (and "the cabinet's drawer's
//! handle" into nested `of`s), so grounding sees one form; a marker with no words after it
//! is left alone.
//!
//! # What the grammar does not decide, and who does
//!
//! - **Where a prepositional phrase attaches** ("pick the bowl *on the stove*" describes the
//!   bowl; "put the bowl *on the plate*" is the destination): `parser/attach.rs` enumerates
//!   readings (which complements belong to the clause; each other one attaches to the
//!   nearest noun phrase before it) and keeps one that a lexicon frame of the verb accepts:
//!   most complements at the clause level, then those accepted by their own preposition
//!   over the generic `<relation> <reference>` slot, then right association, except that a
//!   repeated preposition makes the first describe the object. If none fits, a complex
//!   relation is re-read as preposition + description ("push the plate *to the front of
//!   the stove*" = `to` + "the front of the stove"), since push_to has no relation
//!   parameter.
//! - **Which primitive a clause means**: only the lexicon's `frame` statements
//!   (stdlib/lexicon.nsv). No Rust code names a verb, relation or primitive. The grammar
//!   knows closed word classes by name (`determiner`, `pronoun`, `sequence`, `before`, ...).
//! - **What the noun phrases denote**: grounding. Noun phrases keep every word with its
//!   span; `Missing` marks a slot the sentence left empty ("put the bowl inside"),
//!   conjunctions stay one `NounPhrase::Conjunction` ("both the soup and the cream cheese
//!   box"), no picks are inserted.
//!
//! # Invariants
//!
//! - `parse` and `lower` never panic and never fail; every span (AST, steps, diagnostics,
//!   fixes) is a byte range of the input on char boundaries (property-tested on arbitrary
//!   UTF-8 and on instruction-like strings).
//! - Clauses are in execution order: "close the drawer after putting the bowl inside" gives
//!   `[place_in, close]`; `DraftStep::clause` indexes `Instruction::clauses`.
//! - A clause that was not understood to its end is not in the output; its error is.
//! - Lexicon phrases are normalised by the same lexer as instructions.
//! - Instructions longer than [`MAX_TOKENS`] classified tokens are cut and reported
//!   (`E0112`).

pub mod ast;
mod index;
pub mod lexer;
mod lower;
mod parser;

pub use parser::MAX_TOKENS;

use crate::diag::{Diagnostic, SourceId};
use crate::vocab::Vocabulary;

/// A lexicon compiled for parsing and lowering. Build it once per lexicon.
#[derive(Debug)]
pub struct Parser {
    index: index::Index,
}

impl Parser {
    /// The parser of `vocab`'s lexicon (its frames' parameter types come from the
    /// vocabulary's primitives).
    pub fn new(vocab: &Vocabulary) -> Parser {
        Parser {
            index: index::Index::new(vocab),
        }
    }

    /// Parse an instruction into clauses in execution order.
    ///
    /// Never fails and never panics: a partly understood instruction keeps every clause it
    /// understood, and each problem is reported as its own diagnostic (`E01xx`, `W01xx`,
    /// `N01xx`). Spans are byte ranges into `text` on char boundaries.
    pub fn parse(&self, text: &str, source: SourceId) -> (ast::Instruction, Vec<Diagnostic>) {
        parser::parse(&self.index, text, source)
    }

    /// Lower a parsed instruction to draft steps through the lexicon's frames: one step per
    /// clause, no inserted picks, conjoined objects kept as one noun phrase, `Missing` for a
    /// slot the sentence left empty. A clause no frame matches is an error naming the verb,
    /// the pattern it saw and the patterns the verb accepts. `vocab` gives the primitives'
    /// parameters; its lexicon should be the one this parser was built from.
    pub fn lower(
        &self,
        ins: &ast::Instruction,
        vocab: &Vocabulary,
        source: SourceId,
    ) -> (Vec<ast::DraftStep>, Vec<Diagnostic>) {
        lower::lower(&self.index, ins, vocab, source)
    }
}
