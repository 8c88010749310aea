//! Classification, the clause grammar and the builder of the syntax tree.
//!
//! 1. The lexer's words are classified against the lexicon, longest phrase first, into
//!    tokens with one tag symbol each (fillers are dropped here): `classify`.
//! 2. pest parses the tag string with `grammar/instruction.pest`; the grammar is total, so
//!    every string parses, and what is not a clause comes back as `junk` runs: `clauses`.
//! 3. The builder maps pairs back to token spans, builds clauses (`clauses`) and noun
//!    phrases (`phrases`), decides where each prepositional phrase attaches (to the clause
//!    or to a noun phrase) from the lexicon's frames (`attach`), orders clauses by their
//!    ordering words, and explains every junk run (`junk`).
//!
//! `builder` holds the [`TreeBuilder`](builder::TreeBuilder) state that every step shares
//! and its token accessors.

mod attach;
mod builder;
mod classify;
mod clauses;
mod junk;
mod phrases;

pub use classify::MAX_TOKENS;

use super::ast::Instruction;
use super::index::Index;
use super::lexer::{self, Lexed};
use crate::diag::{Code, Diagnostic, SourceId};
use builder::{TaggedToken, TreeBuilder};

/// Buffers reused from one parse to the next on a thread.
#[derive(Default)]
struct Scratch {
    lexed: Lexed,
    toks: Vec<TaggedToken>,
    tags: String,
    ids: Vec<u32>,
}

thread_local! {
    static SCRATCH: std::cell::RefCell<Scratch> = std::cell::RefCell::new(Scratch::default());
}

/// Parse `text` with the compiled lexicon `ix` (see [`crate::instr::Parser::parse`]).
pub fn parse(ix: &Index, text: &str, source: SourceId) -> (Instruction, Vec<Diagnostic>) {
    let mut scratch = SCRATCH.with(|s| std::mem::take(&mut *s.borrow_mut()));
    lexer::lex_into(text, &mut scratch.lexed);
    scratch.toks.clear();
    scratch.tags.clear();
    let mut cx = TreeBuilder {
        ix,
        text,
        source,
        lexed: scratch.lexed,
        toks: scratch.toks,
        tags: scratch.tags,
        ids: scratch.ids,
        diags: Vec::new(),
    };
    for r in std::mem::take(&mut cx.lexed.ignored) {
        let shown = &text[r.clone()];
        cx.diags.push(
            Diagnostic::new(Code::IgnoredCharacter, format!("ignored `{shown}`"))
                .at(
                    source,
                    r.clone(),
                    "this carries no meaning in an instruction",
                )
                .with_fix(source, r, "", "not needed"),
        );
    }
    cx.classify();
    let clauses = cx.run();
    let TreeBuilder {
        lexed,
        toks,
        tags,
        ids,
        diags,
        ..
    } = cx;
    SCRATCH.with(|s| {
        *s.borrow_mut() = Scratch {
            lexed,
            toks,
            tags,
            ids,
        }
    });
    (Instruction { clauses }, diags)
}
