//! The vocabulary the compiler works with, loaded from stdlib's `.nsv` files (and from any
//! user `.nsv` file that extends it): affordance types, predicates, typed primitives with
//! preconditions and effects, object categories, and the lexicon of the instruction language.
//!
//! Invariant: no phase hard-codes knowledge of a particular primitive, category or word;
//! everything op-specific is read from a [`Vocabulary`].
//!
//! [`Vocabulary::extend`] (`extend.rs`) assembles a vocabulary from `.nsv` modules;
//! [`print`](mod@print) is the one printer of its items for people (diagnostics, hover).

mod extend;
pub mod print;

use crate::diag::{SourceId, Span};
use foldhash::fast::FixedState;
use serde::Serialize;
use std::collections::HashMap;
use std::sync::OnceLock;

/// Where a declaration was written (for diagnostics and go-to-definition).
#[derive(Clone, Debug, Default, PartialEq, Eq, Serialize)]
pub struct DeclSite {
    #[serde(skip)]
    pub source: Option<SourceId>,
    #[serde(skip)]
    pub span: Span,
}

/// `type Container: Thing` — an affordance type with its supertypes.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct TypeDecl {
    pub name: String,
    pub supertypes: Vec<String>,
    pub doc: Option<String>,
    pub site: DeclSite,
}

/// `predicate On(Thing, Thing)`, `predicate Rotated(Rotatable, keyword(left, right))`.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct PredicateDecl {
    pub name: String,
    /// Parameter types; a closed-class parameter is written `keyword` here and its words
    /// are in `keywords`.
    pub params: Vec<String>,
    /// Parallel to `params`: `Some(words)` for a `keyword(...)` parameter.
    pub keywords: Vec<Option<Vec<String>>>,
    pub doc: Option<String>,
    pub site: DeclSite,
}

/// A term in a literal of a primitive: a parameter, a constant, or `_`.
#[derive(Clone, Debug, PartialEq, Eq, Serialize)]
#[serde(tag = "kind", content = "name", rename_all = "lowercase")]
pub enum Term {
    Param(String),
    Const(String),
    Wildcard,
}

/// `!On(object, _)`, `Holding(object)`.
#[derive(Clone, Debug, PartialEq, Eq, Serialize)]
pub struct Literal {
    pub negated: bool,
    pub pred: String,
    pub args: Vec<Term>,
}

/// A precondition, optionally guarded by a type test on a parameter
/// (`pre Open(container) when container: Openable`) or by a literal that, holding, waives
/// it (`pre HandEmpty() unless Holding(object)`).
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct Condition {
    pub literal: Literal,
    /// `(param, type)`: the condition applies only if the argument has this type.
    pub when: Option<(String, String)>,
    /// `unless Holding(object)`: the condition does not apply while this literal holds
    /// (`pre HandEmpty() unless Holding(object)`: an empty hand, or the object in it).
    pub unless: Option<Literal>,
    /// What to tell the user when the condition does not hold ("open it first").
    pub hint: Option<String>,
    /// `repair pick(object)`: the step the compiler may insert (flagged in the IR) to make
    /// the condition hold, when that step's own preconditions hold at that point.
    pub repair: Option<RepairCall>,
}

/// A primitive call template used to repair an unmet precondition.
#[derive(Clone, Debug, PartialEq, Eq, Serialize)]
pub struct RepairCall {
    pub op: String,
    /// Arguments in the repair primitive's parameter order (terms of the enclosing primitive).
    pub args: Vec<Term>,
}

/// A parameter of a primitive: `support: Surface`, `container: Container | Region`.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct Param {
    pub name: String,
    /// Accepted types (any of).
    pub types: Vec<String>,
    /// Other keys accepted for this slot in external plans (`support` for `container`).
    pub aliases: Vec<String>,
    /// `kind: keyword` parameters take a closed-class word instead of a scene object
    /// (the relation of `place_rel`, the direction of `rotate`).
    pub keyword: Option<Vec<String>>,
}

/// `primitive place_in(object: Graspable, container: Container) { ... }`.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct Primitive {
    pub name: String,
    pub params: Vec<Param>,
    pub pre: Vec<Condition>,
    /// Effects, applied in order (deletes with `!`, wildcards allowed in deletes).
    pub effects: Vec<Literal>,
    /// Atoms this step contributes to the plan's goal when the instruction asks for it.
    pub goal: Vec<Literal>,
    pub doc: Option<String>,
    pub site: DeclSite,
}

impl Primitive {
    pub fn param(&self, name: &str) -> Option<&Param> {
        self.params
            .iter()
            .find(|p| p.name == name || p.aliases.iter().any(|a| a == name))
    }
}

#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize)]
#[serde(rename_all = "lowercase")]
pub enum CategoryKind {
    Object,
    Fixture,
}

/// A sub-region of a category: `region top_region: Container, Openable { ... }`.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct RegionDecl {
    /// Local name as LIBERO's BDDL uses it (`top_region`, `contain_region`, `cook_region`).
    pub name: String,
    pub types: Vec<String>,
    /// Phrases that name it ("top drawer", "top layer of the drawer", "top compartment").
    pub nouns: Vec<String>,
    pub attrs: Vec<String>,
    /// The articulation joint it rides on, if any (`top_level`).
    pub joint: Option<String>,
    /// Use this region when the whole entity is named where a slot needs one of its types
    /// (putting something "in the basket" means its `contain_region`).
    pub default_for: Vec<String>,
    /// Relation classes of the lexicon that name this region when said of the whole entity
    /// ("under the shelf" is the shelf's `bottom_region`).
    pub relations: Vec<String>,
    pub site: DeclSite,
}

/// `category porcelain_mug: Graspable { ... }`.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct Category {
    pub name: String,
    pub kind: CategoryKind,
    pub types: Vec<String>,
    /// Noun phrases that name it ("mug", "cup", "coffee mug").
    pub nouns: Vec<String>,
    /// Visual and material attributes ("white", "porcelain").
    pub attrs: Vec<String>,
    pub regions: Vec<RegionDecl>,
    /// Categories of the devices a control drives (`drives led_lamp`): a sentence about the
    /// control ("press the button") acts on the scene's one such device.
    #[serde(skip_serializing_if = "Vec::is_empty")]
    pub drives: Vec<String>,
    pub doc: Option<String>,
    pub site: DeclSite,
}

impl Category {
    pub fn region(&self, local: &str) -> Option<&RegionDecl> {
        self.regions.iter().find(|r| r.name == local)
    }
}

/// A class of words with the phrases that belong to it: `verb pick = "pick up", "grab"`.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct WordClass {
    pub class: String,
    pub phrases: Vec<String>,
    pub site: DeclSite,
}

/// One element of a frame pattern.
#[derive(Clone, Debug, PartialEq, Eq, Serialize)]
#[serde(tag = "kind", content = "name", rename_all = "lowercase")]
pub enum FrameItem {
    /// A word class that must appear (`on`, `in`, `to`, `up`).
    Word(String),
    /// A parameter of the primitive, filled by a noun phrase or a keyword.
    Slot(String),
}

/// `frame place_on = place object on support`: a verb class and a complement pattern
/// that select a primitive and bind its parameters.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct Frame {
    pub op: String,
    /// Other primitives the frame may select; the state decides ([`crate::check`]).
    #[serde(skip_serializing_if = "Vec::is_empty")]
    pub alternatives: Vec<String>,
    pub verb: String,
    pub pattern: Vec<FrameItem>,
    pub site: DeclSite,
}

/// The lexicon of the instruction language.
#[derive(Clone, Debug, Default, PartialEq, Serialize)]
pub struct Lexicon {
    /// `verb <class> = "phrase", ...`
    pub verbs: Vec<WordClass>,
    /// `relation <class> = "phrase", ...` (prepositions and spatial relations)
    pub relations: Vec<WordClass>,
    /// `particle <class> = "phrase", ...` ("up", "down", "left", "right")
    pub particles: Vec<WordClass>,
    /// `filler "please", "could you", ...`: words that carry no action.
    pub fillers: Vec<String>,
    /// `frame op = verb slot word slot`
    pub frames: Vec<Frame>,
    /// `word <class> = ...` for any other closed class the grammar needs
    /// (`determiner`, `pronoun`, `ordinal`, `quantifier`, `sequence`, `position`).
    pub words: Vec<WordClass>,
}

/// What a [`Knowledge`] statement is about.
#[derive(Clone, Copy, Debug, PartialEq, Eq, PartialOrd, Ord, Serialize)]
#[serde(rename_all = "lowercase")]
pub enum KnowledgeOf {
    /// `knowledge category NAME`: an object or fixture category.
    Category,
    /// `knowledge verb CLASS`: a verb class of the lexicon.
    Verb,
}

/// `knowledge category stove { synonym "range"; hypernym "kitchen appliance"; gloss "..." }`:
/// what a lexical database says of a category or verb class (stdlib's `wordnet.nsv`,
/// generated from WordNet 3.0). The instruction grammar does not read it; the semantic
/// route of grounding does (descriptions and lexical evidence, `crate::semantic`).
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct Knowledge {
    pub of: KnowledgeOf,
    /// The category or verb class.
    pub name: String,
    /// Sense keys of the synsets it is (`bowl%1:06:00::`).
    pub senses: Vec<String>,
    /// Sense keys of the synsets it is a kind of (no synset of its own).
    pub kind_of: Vec<String>,
    pub synonyms: Vec<String>,
    /// Nearest first.
    pub hypernyms: Vec<String>,
    /// Words of the parts it is known by ("sliding door").
    pub parts: Vec<String>,
    pub glosses: Vec<String>,
    pub doc: Option<String>,
    pub site: DeclSite,
}

/// Everything the compiler knows about the world's vocabulary.
#[derive(Clone, Debug, Default, PartialEq, Serialize)]
pub struct Vocabulary {
    pub types: Vec<TypeDecl>,
    pub predicates: Vec<PredicateDecl>,
    pub primitives: Vec<Primitive>,
    pub categories: Vec<Category>,
    pub lexicon: Lexicon,
    /// Lexical knowledge of categories and verb classes (at most one per name and kind).
    pub knowledge: Vec<Knowledge>,
    /// Where each name is in `primitives`, `categories` and `types` (a lookup cache).
    #[serde(skip)]
    pub(crate) positions: Positions,
}

/// Positions by name in the vocabulary's lists, built on the first lookup: names are unique
/// in each list ([`Vocabulary::extend`] refuses a second declaration), so a name's position
/// is the one a search from the front finds. A cache, not part of the vocabulary's value
/// (equality ignores it). Invariant: a lookup answers as a search from the front would,
/// however the public lists were changed since: a hit is checked against the list, and a
/// miss is trusted only while the list has the length the table was built for.
#[derive(Clone, Debug, Default)]
pub(crate) struct Positions {
    primitives: OnceLock<NameTable>,
    categories: OnceLock<NameTable>,
    types: OnceLock<NameTable>,
}

impl PartialEq for Positions {
    fn eq(&self, _: &Positions) -> bool {
        true
    }
}

#[derive(Clone, Debug)]
struct NameTable {
    len: usize,
    at: HashMap<String, usize, FixedState>,
}

impl NameTable {
    fn find<'v, T>(
        cell: &OnceLock<NameTable>,
        list: &'v [T],
        name_of: impl Fn(&T) -> &str,
        name: &str,
    ) -> Option<&'v T> {
        let table = cell.get_or_init(|| {
            let mut at = HashMap::with_capacity_and_hasher(list.len(), FixedState::default());
            for (i, x) in list.iter().enumerate() {
                at.entry(name_of(x).to_string()).or_insert(i);
            }
            NameTable {
                len: list.len(),
                at,
            }
        });
        match table.at.get(name).and_then(|&i| list.get(i)) {
            Some(x) if name_of(x) == name => Some(x),
            None if table.len == list.len() => None,
            _ => list.iter().find(|x| name_of(*x) == name),
        }
    }
}

impl Vocabulary {
    pub fn primitive(&self, name: &str) -> Option<&Primitive> {
        NameTable::find(
            &self.positions.primitives,
            &self.primitives,
            |p| p.name.as_str(),
            name,
        )
    }
    pub fn category(&self, name: &str) -> Option<&Category> {
        NameTable::find(
            &self.positions.categories,
            &self.categories,
            |c| c.name.as_str(),
            name,
        )
    }
    /// The lexical knowledge of a category or verb class, if any.
    pub fn knowledge(&self, of: KnowledgeOf, name: &str) -> Option<&Knowledge> {
        self.knowledge.iter().find(|k| k.of == of && k.name == name)
    }
    pub fn type_decl(&self, name: &str) -> Option<&TypeDecl> {
        NameTable::find(
            &self.positions.types,
            &self.types,
            |t| t.name.as_str(),
            name,
        )
    }
    /// True if type `sub` is `sup` or one of its (transitive) subtypes.
    pub fn is_subtype(&self, sub: &str, sup: &str) -> bool {
        let mut stack = vec![sub];
        let mut seen = std::collections::BTreeSet::new();
        while let Some(t) = stack.pop() {
            if t == sup {
                return true;
            }
            if !seen.insert(t) {
                continue;
            }
            if let Some(d) = self.type_decl(t) {
                stack.extend(d.supertypes.iter().map(String::as_str));
            }
        }
        false
    }
}
