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
        mentions: Vec::new(),
        topic: None,
    };
    let ignored = std::mem::take(&mut cx.lexed.ignored);
    cx.diags.extend(ignored_characters(text, &ignored, source));
    cx.lexed.ignored = ignored;
    cx.classify();
    let clauses = cx.run();
    let TreeBuilder {
        lexed,
        toks,
        tags,
        ids,
        diags,
        mentions,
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
    (Instruction { clauses, mentions }, diags)
}

/// Ignored runs a merged `W0101` labels; the others are counted ("and N more").
pub const SHOWN_IGNORED: usize = 8;

/// One `W0101` for all the runs of characters the lexer ignored: the first is the primary
/// label, up to [`SHOWN_IGNORED`] are labelled (each with its removal fix), the rest
/// counted in a note. One diagnostic however many runs, so the rendered output stays linear
/// in the input.
fn ignored_characters(
    text: &str,
    ignored: &[std::ops::Range<usize>],
    source: SourceId,
) -> Option<Diagnostic> {
    let first = ignored.first()?;
    let shown = |r: &std::ops::Range<usize>| format!("`{}`", &text[r.clone()]);
    let message = match ignored.len() {
        1 => format!("ignored {}", shown(first)),
        n => {
            let some: Vec<String> = ignored.iter().take(3).map(shown).collect();
            let more = if n > 3 {
                format!(" and {} more", n - 3)
            } else {
                String::new()
            };
            format!("ignored {}{more}", some.join(", "))
        }
    };
    let label = "this carries no meaning in an instruction";
    let mut d = Diagnostic::new(Code::IgnoredCharacter, message).at(source, first.clone(), label);
    for r in ignored.iter().take(SHOWN_IGNORED).skip(1) {
        d = d.with_label(source, r.clone(), "this too");
    }
    if ignored.len() > SHOWN_IGNORED {
        d = d.with_note(format!(
            "and {} more places, not labelled here",
            ignored.len() - SHOWN_IGNORED
        ));
    }
    for r in ignored.iter().take(SHOWN_IGNORED) {
        d = d.with_fix(source, r.clone(), "", "not needed");
    }
    Some(d)
}
