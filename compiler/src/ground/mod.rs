//! Grounding: the noun phrases of draft steps to scene entities and regions, with
//! affordance typing and the scene-template route for slots the sentence left empty.
//!
//! Input: [`crate::instr::ast::DraftStep`]s, a [`crate::scene::Scene`], a
//! [`crate::vocab::Vocabulary`] and the scene's [`SceneIndex`] (built once per scene and
//! vocabulary). Output: [`GroundStep`]s plus diagnostics (`E02xx` grounding, `E03xx`
//! typing, `N02xx`/`N03xx` notes on inferences).
//!
//! This file is the API; the implementation is private:
//! - `grounder`: one run over the steps (parameters in order, distribution over plurals;
//!   a part standing for its whole, "the drawer handle", `N0205`);
//! - `one_at_a_time`: a group taken together and then put away is carried one thing at a
//!   time when the first step uses up what it needs (`N0206`, read from the primitives);
//! - `describe` (words, relatives, preferences, positions, ordinals) over `candidates`,
//!   with `spatial` (relations, position words, ordinals, `place_rel` targets, the spatial
//!   convention), then `select` (as many referents as the description asks for,
//!   ambiguity reports) and `discourse` (pronouns);
//! - `anaphora`: "there", a head "one" ("the left one": the noun said before) and
//!   demonstratives ("that compartment": the thing mentioned before, `N0207`);
//! - `slot_fit` and `typing` (fitting a referent to its parameter's types), `affordance`
//!   ([`types_of`]);
//! - `respell`: other readings of a description: near spellings of the scene's nouns
//!   ("buter", `W0205`) and position synonyms ("the rear slot": the back slot) when it fits
//!   nothing as written, and "the drawer in the middle of the cabinet" as the middle
//!   drawer of the cabinet;
//! - `template` (slots the sentence left empty);
//! - `route`: the semantic second route (`crate::semantic`) for a description the words
//!   cannot ground, when the [`SceneIndex`] has a route: `W0202` with the scores, or the
//!   best candidates as fixes of the `E0202`;
//! - `referents` ([`SceneIndex`] and the `World` of one call), `words` (tokenising,
//!   plural-insensitive comparison, the vocabulary's word classes), `decls` (a value per
//!   category and region declaration, computed once per vocabulary), `phrase`
//!   (descriptions written back as text), `reporter`, `model` (the output types).
//!
//! No primitive, category or word is named in the code: ops come from
//! `vocab.primitives`, nouns and colours from categories, position words from the
//! lexicon's `position` class (their meaning, the seven directions, is the code's).
//!
//! Invariant: every [`GroundStep`] returned has every parameter of its primitive bound to
//! a name of the scene that has the parameter's type (or to a keyword of the parameter's
//! class); a step with an error in any argument is left out, and the error is reported.

mod affordance;
mod anaphora;
mod candidates;
mod decls;
mod describe;
mod discourse;
mod grounder;
mod model;
mod one_at_a_time;
mod phrase;
mod purpose;
mod referents;
mod reporter;
mod respell;
mod route;
mod select;
mod slot_fit;
mod spatial;
mod template;
mod typing;
mod words;

pub use affordance::{satisfies, types_of};
pub use model::{GroundArg, GroundStep, Resolution};
pub use purpose::merge_purposes;
pub use referents::SceneIndex;
pub use words::WordClasses;

use crate::diag::{Diagnostic, SourceId};
use crate::instr::ast::{DraftStep, NounPhrase};
use crate::scene::Scene;
use crate::vocab::Vocabulary;
use grounder::Grounder;

/// Ground the draft steps of an instruction in a scene; `index` must be
/// `SceneIndex::new(scene, vocab)` (a caller grounding many instructions in one scene
/// builds it once). `mentions` are the noun phrases the instruction said outside its
/// action clauses ([`crate::instr::ast::Instruction::mentions`]): each one that names
/// exactly one thing is a mention a pronoun may refer to, older than every step's. Never
/// panics; every problem is a diagnostic whose primary span points into `source` (the
/// instruction) and whose secondary labels point into `scene.source` when it is set.
pub fn ground(
    steps: &[DraftStep],
    mentions: &[NounPhrase],
    scene: &Scene,
    vocab: &Vocabulary,
    index: &SceneIndex,
    source: SourceId,
) -> (Vec<GroundStep>, Vec<Diagnostic>) {
    let mut g = Grounder::new(scene, vocab, index, source, true);
    g.remember_context(mentions);
    let per_draft: Vec<Vec<GroundStep>> = steps.iter().map(|s| g.step(s)).collect();
    let out = one_at_a_time::interleave(per_draft, vocab, &mut g.rep);
    (out, g.rep.diags)
}

/// Resolve a loose name of an external plan (`white_mug`, `left_plate`, `basket`) for a
/// slot accepting `types` (empty: any); `index` as for [`ground`]. An exact scene name
/// wins as it is; otherwise the underscores are read as spaces and the words are grounded
/// like a noun phrase, and a whole entity is refined to its default region when the slot
/// needs it. The error has no span: the caller knows where the name was written.
#[allow(clippy::result_large_err)] // the contract: one `Diagnostic`, as every phase reports
pub fn resolve_name(
    text: &str,
    types: &[String],
    scene: &Scene,
    vocab: &Vocabulary,
    index: &SceneIndex,
) -> Result<String, Diagnostic> {
    if scene.has_name(text) {
        return Ok(text.to_string());
    }
    Grounder::new(scene, vocab, index, SourceId::default(), false).loose_name(text, types)
}
