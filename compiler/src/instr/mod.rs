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
//! [`parse`] and [`lower`] build the compiled lexicon on first use and keep it in a
//! per-thread cache keyed by the lexicon's content; a caller that parses many instructions
//! with one lexicon can hold a [`Parser`] instead and skip even the cache check.

pub mod ast;
mod index;
pub mod lexer;
mod lower;
mod parser;

use crate::diag::{Diagnostic, SourceId};
use crate::vocab::{Lexicon, Vocabulary};
use std::cell::RefCell;
use std::rc::Rc;

/// The most classified tokens one instruction may have; the rest is reported (E0112).
pub const MAX_TOKENS: usize = 1000;

/// A lexicon compiled for parsing and lowering. Build it once per lexicon.
#[derive(Debug)]
pub struct Parser {
    index: index::Index,
}

impl Parser {
    pub fn new(lexicon: &Lexicon) -> Parser {
        Parser {
            index: index::Index::new(lexicon),
        }
    }

    /// Parse an instruction (see [`parse`]).
    pub fn parse(&self, text: &str, source: SourceId) -> (ast::Instruction, Vec<Diagnostic>) {
        parser::parse(&self.index, text, source)
    }

    /// Lower a parsed instruction to draft steps (see [`lower`]). `vocab` gives the
    /// primitives' parameters; its lexicon should be the one this parser was built from.
    pub fn lower(
        &self,
        ins: &ast::Instruction,
        vocab: &Vocabulary,
        source: SourceId,
    ) -> (Vec<ast::DraftStep>, Vec<Diagnostic>) {
        lower::lower(&self.index, ins, vocab, source)
    }
}

/// Parse an instruction into clauses in execution order.
///
/// Never fails and never panics: a partly understood instruction keeps every clause it
/// understood, and each problem is reported as its own diagnostic (`E01xx`, `W01xx`,
/// `N01xx`). Spans are byte ranges into `text` on char boundaries.
pub fn parse(
    text: &str,
    source: SourceId,
    lexicon: &Lexicon,
) -> (ast::Instruction, Vec<Diagnostic>) {
    with_parser(lexicon, |p| p.parse(text, source))
}

/// Lower a parsed instruction to draft steps through the lexicon's frames: one step per
/// clause, no inserted picks, conjoined objects kept as one noun phrase, `Missing` for a
/// slot the sentence left empty. A clause no frame matches is an error naming the verb, the
/// pattern it saw and the patterns the verb accepts.
pub fn lower(
    ins: &ast::Instruction,
    vocab: &Vocabulary,
    source: SourceId,
) -> (Vec<ast::DraftStep>, Vec<Diagnostic>) {
    with_parser(&vocab.lexicon, |p| p.lower(ins, vocab, source))
}

thread_local! {
    static CACHE: RefCell<Option<(u64, Rc<Parser>)>> = const { RefCell::new(None) };
}

fn with_parser<R>(lexicon: &Lexicon, f: impl FnOnce(&Parser) -> R) -> R {
    let key = fingerprint(lexicon);
    let parser = CACHE.with(|c| match &*c.borrow() {
        Some((k, p)) if *k == key => Some(p.clone()),
        _ => None,
    });
    let parser = match parser {
        Some(p) => p,
        None => {
            let p = Rc::new(Parser::new(lexicon));
            CACHE.with(|c| *c.borrow_mut() = Some((key, p.clone())));
            p
        }
    };
    f(&parser)
}

/// A hash of the lexicon's content (not its address: a lexicon rebuilt with the same
/// content shares the compiled tables, an edited one gets new ones).
fn fingerprint(lex: &Lexicon) -> u64 {
    use std::hash::{BuildHasher, Hash, Hasher};
    let mut h = foldhash::fast::FixedState::with_seed(0x6e73_766c_615f_6c78).build_hasher();
    for group in [&lex.verbs, &lex.relations, &lex.particles, &lex.words] {
        group.len().hash(&mut h);
        for c in group.iter() {
            c.class.hash(&mut h);
            c.phrases.hash(&mut h);
        }
    }
    lex.fillers.hash(&mut h);
    lex.frames.len().hash(&mut h);
    for f in &lex.frames {
        f.op.hash(&mut h);
        f.verb.hash(&mut h);
        f.pattern.len().hash(&mut h);
        for it in &f.pattern {
            match it {
                crate::vocab::FrameItem::Word(w) => (0u8, w).hash(&mut h),
                crate::vocab::FrameItem::Slot(s) => (1u8, s).hash(&mut h),
            }
        }
    }
    h.finish()
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::vocab::WordClass;

    fn lexicon(phrase: &str) -> Lexicon {
        Lexicon {
            verbs: vec![WordClass {
                class: "pick".into(),
                phrases: vec![phrase.into()],
                site: Default::default(),
            }],
            ..Default::default()
        }
    }

    #[test]
    fn the_cache_follows_content_not_addresses() {
        let a = lexicon("grab");
        let b = lexicon("grip");
        assert_ne!(fingerprint(&a), fingerprint(&b));
        assert_eq!(fingerprint(&a), fingerprint(&lexicon("grab")));
        let src = SourceId(0);
        assert_eq!(parse("grab it", src, &a).0.clauses.len(), 1);
        assert_eq!(
            parse("grab it", src, &b).0.clauses.len(),
            0,
            "a stale cache would still know `grab`"
        );
        let mut c = lexicon("grab");
        assert_eq!(parse("grab it", src, &c).0.clauses.len(), 1);
        c.verbs[0].phrases[0].replace_range(.., "grip");
        assert_eq!(
            parse("grab it", src, &c).0.clauses.len(),
            0,
            "edited in place"
        );
    }
}
