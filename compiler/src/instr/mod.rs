//! The instruction language: natural-language robot instructions.
//!
//! Phases, each a module with one entry point:
//! - `lexer`: logos token stream with byte spans; normalisation and word classification
//!   against the stdlib lexicon;
//! - `parser`: the clause grammar (`grammar/instruction.pest`) producing the syntax tree of
//!   [`ast`]; never fails, returns what it understood plus every error;
//! - `lower`: clauses to draft primitive steps through the lexicon's frames.
//!
//! Data flows one way: text -> tokens -> [`ast::Instruction`] -> [`ast::DraftStep`]s, which
//! `ground` resolves against a scene.

pub mod ast;
