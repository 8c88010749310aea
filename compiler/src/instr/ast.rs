//! Syntax of instructions, and the draft steps lowered from it.
//!
//! This is the contract between the parser and the grounder: noun phrases keep every
//! word with its byte span, and leave deciding which words name a category, an attribute
//! or a position to grounding, which knows the scene.

use crate::diag::Span;
use serde::Serialize;

/// A normalised word (lower case, apostrophes and hyphens resolved) and where it was.
#[derive(Clone, Debug, PartialEq, Eq, Serialize)]
pub struct Word {
    pub text: String,
    pub span: Span,
}

/// A parsed instruction: its clauses in execution order.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct Instruction {
    pub clauses: Vec<Clause>,
    /// Noun phrases said outside the action clauses, in text order: the subject of a context
    /// sentence ("*the bowl on the stove* will get hot. put it on the plate"), the object
    /// of a prohibited action ("don't put *the bowl* on the plate, put it on the stove").
    /// A pronoun with nothing else to refer to may refer to them.
    #[serde(skip_serializing_if = "Vec::is_empty")]
    pub mentions: Vec<NounPhrase>,
}

/// One action clause: "put the white mug on the left plate".
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct Clause {
    pub span: Span,
    pub verb: Verb,
    /// The direct object, if the clause has one ("it", "the bowl", "both moka pots").
    pub object: Option<NounPhrase>,
    /// Prepositional complements in order: "on the plate", "to the right of the plate",
    /// or a bare particle such as "inside" (then `np` is `None`).
    pub complements: Vec<Complement>,
    /// Other particles that carry meaning: "up" in "lift it up", "left" in "turn it left",
    /// and a preposition left without its noun phrase ("on" in "turn the stove on"). The
    /// text is the normalised phrase ("to the left").
    pub particles: Vec<Word>,
    /// The verb shares its object with the next clause's ("*grab* and raise the cube").
    #[serde(skip_serializing_if = "std::ops::Not::not")]
    pub shares_object: bool,
    /// The clause says what the one before it is for ("press the button *so the lamp
    /// comes on*"): its step decides or confirms the one before (see `ground::purpose`).
    #[serde(skip_serializing_if = "std::ops::Not::not")]
    pub purpose: bool,
}

/// The verb of a clause, classified by the lexicon.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct Verb {
    /// Verb class from the lexicon (`pick`, `place`, `push`, `open`, ...).
    pub class: String,
    /// The words as written ("pick up", "switch on").
    pub text: String,
    pub span: Span,
}

/// A preposition or relation with its noun phrase.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct Complement {
    /// Relation class from the lexicon: `on`, `in`, `to`, `under`, `left_of`, `right_of`,
    /// `front_of`, `behind`, `between`, `next_to`, `from`, ...
    pub relation: String,
    /// The relation's own words ("to the right of"); the noun phrase has its own span.
    pub span: Span,
    /// `None` only for a relation that may stand alone (a lexicon particle too: "inside").
    pub np: Option<NounPhrase>,
    /// Re-read from a complex relation ("to the front of the stove" as "to" + "the front of
    /// the stove"): the noun phrase names a part of its reference, so the complement fills
    /// only a parameter that takes a place. Not part of the serialised syntax tree.
    #[serde(skip)]
    pub part: bool,
}

#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize)]
#[serde(rename_all = "lowercase")]
pub enum Quantifier {
    /// "both"
    Both,
    /// "all", "every", "each"
    All,
    /// "two", "three", ...
    Count(u32),
}

#[derive(Clone, Debug, PartialEq, Serialize)]
#[serde(tag = "kind", rename_all = "lowercase")]
pub enum NounPhrase {
    /// "it", "them", "that", "this one".
    Pronoun { word: Word, plural: bool },
    /// A description: "the black bowl on the stove".
    Description(Description),
    /// A coordination inside a noun phrase: "the alphabet soup and the tomato sauce".
    Conjunction { span: Span, items: Vec<NounPhrase> },
}

impl NounPhrase {
    pub fn span(&self) -> Span {
        match self {
            NounPhrase::Pronoun { word, .. } => word.span.clone(),
            NounPhrase::Description(d) => d.span.clone(),
            NounPhrase::Conjunction { span, .. } => span.clone(),
        }
    }
}

#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct Description {
    pub span: Span,
    /// "the", "a", "that", ... (as written, normalised)
    pub determiner: Option<Word>,
    pub quantifier: Option<Quantifier>,
    /// "first" = 1, "second" = 2, ... with the ordinal word's span.
    pub ordinal: Option<(u32, Span)>,
    /// Adjectives and nouns in order ("akita", "black", "bowl"; "cream", "cheese", "box";
    /// "yellow", "white", "mug" for "yellow and white mug" / "yellow-white mug").
    pub words: Vec<Word>,
    /// The head noun was plural ("moka pots").
    pub plural: bool,
    /// Relative descriptions: "on the stove", "next to the plate", "of the cabinet",
    /// "between the plate and the ramekin", "in the middle", "from table center".
    pub relatives: Vec<Complement>,
}

/// An argument of a draft step before grounding.
#[derive(Clone, Debug, PartialEq, Serialize)]
#[serde(tag = "kind", rename_all = "lowercase")]
pub enum ArgValue {
    /// A noun phrase to ground in the scene.
    Np {
        np: NounPhrase,
        /// The relation class the clause introduced it with ("under" in "put the pan
        /// under the shelf"), where the frame names one: grounding takes a region of the
        /// entity that the category says that relation means.
        #[serde(skip_serializing_if = "Option::is_none")]
        via: Option<String>,
    },
    /// A closed-class keyword: a relation for `place_rel` (`right_of`), a direction for
    /// `rotate` (`left`).
    Keyword { word: String, span: Span },
    /// A slot the sentence left empty ("put the bowl inside"): the scene-template route
    /// fills it or reports it.
    Missing,
}

/// One argument slot of a draft step.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct DraftArg {
    /// Parameter name of the primitive (`object`, `support`, ...).
    pub slot: String,
    pub value: ArgValue,
}

/// A primitive step as the sentence states it, before grounding and checking.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct DraftStep {
    /// Primitive name from the vocabulary (`pick`, `place_on`, ...).
    pub op: String,
    /// The clause (or part of it) this step comes from.
    pub span: Span,
    /// Index of the clause in [`Instruction::clauses`].
    pub clause: usize,
    pub args: Vec<DraftArg>,
    /// Other primitives the step may be, with the same arguments: the state decides when
    /// the plan is checked ("press the button" turns the lamp on or off).
    #[serde(skip_serializing_if = "Vec::is_empty")]
    pub alternatives: Vec<String>,
}
