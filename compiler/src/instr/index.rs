//! The lexicon compiled for parsing: a phrase trie over word ids, the tag of every phrase,
//! frames in the shape the parser and the lowering match, and the candidates for
//! did-you-mean. Built once per [`Lexicon`] ([`super::Parser::new`]); parsing allocates
//! none of it.

use super::lexer::{self, Kind, Lexed};
use crate::vocab::{FrameItem, Lexicon, Vocabulary, WordClass};
use foldhash::fast::FixedState;
use std::collections::HashMap;

type Map<K, V> = HashMap<K, V, FixedState>;

pub const NONE: u32 = u32::MAX;

/// The tag symbols of grammar/instruction.pest.
pub mod tag {
    // Word-like tokens: a contiguous range, so the grammar matches them with one range.
    pub const WORD: u8 = b'0';
    pub const NUMERAL: u8 = b'1';
    pub const ORDINAL: u8 = b'2';
    pub const PARTICLE: u8 = b'3';
    pub const VERB: u8 = b'4';
    pub const GERUND: u8 = b'5';
    pub const POSSESSIVE: u8 = b'6';
    pub const RELATION: u8 = b'r';
    pub const OF: u8 = b'f';
    pub const DETERMINER: u8 = b'd';
    pub const DET_PRONOUN: u8 = b't';
    pub const PRONOUN: u8 = b'k';
    pub const QUANTIFIER: u8 = b'q';
    pub const AND: u8 = b'a';
    pub const SEQUENCE: u8 = b's';
    pub const BEFORE: u8 = b'b';
    pub const AFTER: u8 = b'e';
    pub const NEGATION: u8 = b'x';
    pub const CONDITION: u8 = b'c';
    pub const OR: u8 = b'h';
    pub const SUBJECT: u8 = b'y';
    /// A copula of verb class `be` ("is", "are"): states what holds.
    pub const COPULA: u8 = b'z';
    /// A copula of verb class `end_up` ("should be", "needs to be", "goes"): asks for it.
    pub const MODAL: u8 = b'w';
    /// A verb right after a copula, read as the state it names ("closed", "put").
    pub const STATE: u8 = b'p';
    /// "make sure", "ensure (that)": a goal stated as a state follows.
    pub const ENSURE: u8 = b'm';
    /// "so (that)", "in order to", "until", and `to` before a verb: a purpose clause follows.
    pub const PURPOSE: u8 = b'u';
    pub const COMMA: u8 = b',';
    pub const STOP: u8 = b'.';
    /// Fillers: dropped before parsing.
    pub const FILLER: u8 = 0;
}

/// Class names the grammar reads (see stdlib/lexicon.nsv).
pub mod class {
    pub const DETERMINER: &str = "determiner";
    pub const PRONOUN: &str = "pronoun";
    pub const PLURAL_PRONOUN: &str = "plural_pronoun";
    pub const BOTH: &str = "both";
    pub const ALL: &str = "all";
    pub const NUMERAL: &str = "numeral";
    pub const ORDINAL: &str = "ordinal";
    /// Phrases that say "first" ("start with"): the ordinal 1.
    pub const FIRST: &str = "first";
    pub const AND: &str = "and";
    pub const OR: &str = "or";
    pub const SEQUENCE: &str = "sequence";
    pub const BEFORE: &str = "before";
    pub const AFTER: &str = "after";
    pub const NEGATION: &str = "negation";
    pub const CONDITION: &str = "condition";
    /// "so (that)", "in order to", "until": the clause after it says what the one before
    /// it is for ("press the button so the lamp comes on").
    pub const PURPOSE: &str = "purpose";
    /// The relation class that, before a verb, starts a purpose ("push the button to turn
    /// the lamp off").
    pub const TO: &str = "to";
    pub const SUBJECT: &str = "subject";
    /// "make sure (that)", "ensure": the clause after it states a goal.
    pub const ENSURE: &str = "ensure";
    /// The verb class of copulas that state ("the drawer is shut").
    pub const BE: &str = "be";
    /// The verb class of copulas that ask ("the bowl should be put", "the bowl goes").
    pub const END_UP: &str = "end_up";
    /// The relation class that nests descriptions: "the top drawer of the cabinet".
    pub const OF: &str = "of";
    /// The verb class of prohibitions said as a command ("leave the mug alone", "leave the
    /// bowl on the stove"): the clause asks for no step, like a negated one, and its object
    /// (with the complements, which say where it is) is a mention.
    pub const LEAVE_ALONE: &str = "leave_alone";
    /// The verb class of approach verbs ("head over to", "reach for"): a clause with one
    /// asks for no step; its object is a mention later pronouns may refer to.
    pub const APPROACH: &str = "approach";
    /// The verb class of wishes ("i need", "i would like"): with a destination it asks for
    /// the thing there, like `carry` ("i need the bowl on the plate"); with an object
    /// alone it says what the speaker wants ("i'd like some espresso"), context that asks
    /// for no step, and its object is a mention.
    pub const WANT: &str = "want";
    /// "there is a bowl next to the ramekin", "you're holding the red block": a sentence
    /// that says what there is; context, its noun phrase a mention.
    pub const EXISTENTIAL: &str = "existential";
    /// "so i can put something in it": a subject that is the speaker; the clause says what
    /// the speaker will do and asks for no step (tagged as a subject).
    pub const SPEAKER: &str = "speaker";
    /// "something", "anything": an object that names no particular thing ("i want to put
    /// something away"); its clause is context.
    pub const INDEFINITE: &str = "indefinite";
}

/// The form of a verb phrase.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Form {
    Base,
    /// "putting", "picking up"
    Gerund,
}

/// A relation phrase of the shape "P (the) N... of" ("to the front of", "on top of"): it
/// can be re-read as the relation P and the description "(the) N of ...".
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct Decomp {
    /// Relation class of the leading word.
    pub lead_class: u16,
    /// Index of a determiner word after the lead, if any.
    pub det: Option<u8>,
    /// Word range of the noun words (within the phrase).
    pub noun: (u8, u8),
}

/// Everything the lexicon says about one phrase.
#[derive(Clone, Debug, Default)]
pub struct Entry {
    pub verb: Option<(u16, Form)>,
    pub relation: Option<u16>,
    pub particle: Option<u16>,
    pub filler: bool,
    pub determiner: bool,
    /// `Some(plural)` for pronouns.
    pub pronoun: Option<bool>,
    pub both: bool,
    pub all: bool,
    pub numeral: Option<u32>,
    pub ordinal: Option<u32>,
    pub and: bool,
    pub or: bool,
    pub sequence: bool,
    pub before: bool,
    pub after: bool,
    pub negation: bool,
    pub condition: bool,
    pub purpose: bool,
    pub subject: bool,
    pub ensure: bool,
    /// Opens a sentence that says what there is ("there is", "you are holding"): context,
    /// its noun phrase a mention.
    pub existential: bool,
    /// A subject that is the speaker ("i can"): see [`class::SPEAKER`].
    pub speaker: bool,
    /// An object that names no particular thing: see [`class::INDEFINITE`].
    pub indefinite: bool,
    pub decomp: Option<Decomp>,
    /// The tag symbol of the grammar ([`tag`]).
    pub tag: u8,
}

/// A frame in the shape matching works with.
#[derive(Clone, Debug, PartialEq, Eq)]
pub enum Item {
    /// The direct object fills this parameter.
    Obj(String),
    /// A complement of this relation class; its noun phrase fills the parameter. `place`:
    /// the parameter takes a place (a type in [`PLACE_TYPES`]), so a re-read complex
    /// relation ("to" + "the front of the stove", which names a part of the stove) may fill
    /// it; a container parameter never takes one ("slide the plate in front of the stove" is
    /// not `push_in` into "front of the stove").
    Rel {
        class: String,
        param: String,
        place: bool,
    },
    /// A particle (or a bare relation) of this class must appear.
    Bare(String),
    /// A relation class written between the object and a complement item, without a slot
    /// of its own (`move object from to support`): the object must carry a relative of this
    /// class ("move the bowl *from the stove* to the plate"), which stays in its
    /// description; a stated source makes the clause a transport rather than a push.
    ObjRel(String),
    /// A complement whose relation is the keyword parameter `kw`; its noun phrase fills
    /// `np` ("place object relation reference").
    KwRel { kw: String, np: String },
    /// A particle that is the keyword parameter ("turn object direction").
    Kw(String),
}

#[derive(Clone, Debug)]
pub struct FrameShape {
    pub op: String,
    /// Other primitives the frame may select (see [`crate::vocab::Frame`]).
    pub alternatives: Vec<String>,
    pub verb: String,
    pub items: Vec<Item>,
}

#[derive(Debug)]
pub struct Index {
    word_ids: Map<Box<str>, u32>,
    /// (node, word id) -> child node; node 0 is the root.
    edges: Map<(u32, u32), u32>,
    /// Entry of each node, or NONE.
    node_entry: Vec<u32>,
    pub entries: Vec<Entry>,
    /// Class names, indexed by the u16 in entries.
    pub classes: Vec<String>,
    /// Base-form verb phrases with their class (did-you-mean and help texts).
    pub verb_phrases: Vec<(String, u16)>,
    pub frames: Vec<FrameShape>,
    frames_by_verb: Map<String, Vec<usize>>,
    /// The first phrase of each relation class, for messages ("on", "to the left of").
    pub relation_phrase: Map<String, String>,
}

impl Index {
    pub fn new(vocab: &Vocabulary) -> Index {
        let lex = &vocab.lexicon;
        let mut ix = Index {
            word_ids: Map::default(),
            edges: Map::default(),
            node_entry: vec![NONE],
            entries: Vec::new(),
            classes: Vec::new(),
            verb_phrases: Vec::new(),
            frames: Vec::new(),
            frames_by_verb: Map::default(),
            relation_phrase: Map::default(),
        };
        let mut scratch = Lexed::default();
        ix.add_verbs(lex, &mut scratch);
        ix.add_relations(lex, &mut scratch);
        ix.add_particles(lex, &mut scratch);
        ix.add_fillers(lex, &mut scratch);
        ix.add_words(lex, &mut scratch);
        ix.add_decompositions(lex, &mut scratch);
        ix.assign_tags();
        ix.add_frames(vocab);
        ix
    }

    /// The non-empty phrases of `classes`, normalised, each with its class's id and name.
    fn class_phrases<'l>(
        &mut self,
        classes: &'l [WordClass],
        scratch: &mut Lexed,
    ) -> Vec<(u16, &'l str, Vec<String>)> {
        let mut out = Vec::new();
        for c in classes {
            let cid = self.class_id(&c.class);
            for p in &c.phrases {
                let words = norm_words(p, scratch);
                if !words.is_empty() {
                    out.push((cid, c.class.as_str(), words));
                }
            }
        }
        out
    }

    /// Verb phrases in base form, and their gerunds ("opening").
    fn add_verbs(&mut self, lex: &Lexicon, scratch: &mut Lexed) {
        for (cid, class, words) in self.class_phrases(&lex.verbs, scratch) {
            let copula = class == class::BE || class == class::END_UP;
            let e = self.entry_for(&words);
            if self.entries[e].verb.is_none() {
                self.entries[e].verb = Some((cid, Form::Base));
                if !copula {
                    self.verb_phrases.push((words.join(" "), cid));
                }
            }
            if copula {
                continue;
            }
            for g in gerunds(&words[0]) {
                let mut gw = words.clone();
                gw[0] = g;
                let e = self.entry_for(&gw);
                if self.entries[e].verb.is_none() {
                    self.entries[e].verb = Some((cid, Form::Gerund));
                }
            }
        }
    }

    /// Relation phrases; the first of each class is the one messages show.
    fn add_relations(&mut self, lex: &Lexicon, scratch: &mut Lexed) {
        for (cid, class, words) in self.class_phrases(&lex.relations, scratch) {
            self.relation_phrase
                .entry(class.to_string())
                .or_insert_with(|| words.join(" "));
            let e = self.entry_for(&words);
            if self.entries[e].relation.is_none() {
                self.entries[e].relation = Some(cid);
            }
        }
    }

    /// Particles ("up", "down").
    fn add_particles(&mut self, lex: &Lexicon, scratch: &mut Lexed) {
        for (cid, _, words) in self.class_phrases(&lex.particles, scratch) {
            let e = self.entry_for(&words);
            if self.entries[e].particle.is_none() {
                self.entries[e].particle = Some(cid);
            }
        }
    }

    /// Fillers: phrases that carry no action ("please").
    fn add_fillers(&mut self, lex: &Lexicon, scratch: &mut Lexed) {
        for p in &lex.fillers {
            let words = norm_words(p, scratch);
            if !words.is_empty() {
                let e = self.entry_for(&words);
                self.entries[e].filler = true;
            }
        }
    }

    /// The closed word classes the grammar knows by name (determiners, pronouns, ordering words, ...).
    fn add_words(&mut self, lex: &Lexicon, scratch: &mut Lexed) {
        for c in &lex.words {
            for (n, p) in c.phrases.iter().enumerate() {
                let words = norm_words(p, scratch);
                if words.is_empty() {
                    continue;
                }
                let e = self.entry_for(&words);
                let en = &mut self.entries[e];
                let n = n as u32;
                match c.class.as_str() {
                    class::DETERMINER => en.determiner = true,
                    class::PRONOUN => en.pronoun = Some(en.pronoun.unwrap_or(false)),
                    class::PLURAL_PRONOUN => en.pronoun = Some(true),
                    class::BOTH => en.both = true,
                    class::ALL => en.all = true,
                    class::NUMERAL => en.numeral = en.numeral.or(Some(n)),
                    class::ORDINAL => en.ordinal = en.ordinal.or(Some(n)),
                    class::FIRST => en.ordinal = en.ordinal.or(Some(1)),
                    class::AND => en.and = true,
                    class::OR => en.or = true,
                    class::SEQUENCE => en.sequence = true,
                    class::BEFORE => en.before = true,
                    class::AFTER => en.after = true,
                    class::NEGATION => en.negation = true,
                    class::CONDITION => en.condition = true,
                    class::PURPOSE => en.purpose = true,
                    class::SUBJECT => en.subject = true,
                    class::ENSURE => en.ensure = true,
                    class::EXISTENTIAL => en.existential = true,
                    class::SPEAKER => en.speaker = true,
                    class::INDEFINITE => en.indefinite = true,
                    _ => {} // other classes (position, ...) are for grounding
                }
            }
        }
    }

    /// Decompositions of complex relations, once every phrase is known.
    fn add_decompositions(&mut self, lex: &Lexicon, scratch: &mut Lexed) {
        for c in &lex.relations {
            for p in &c.phrases {
                let words = norm_words(p, scratch);
                if let Some(d) = self.decompose(&words) {
                    if let Some(e) = self.lookup(&words) {
                        self.entries[e as usize].decomp = Some(d);
                    }
                }
            }
        }
    }

    /// Each entry's tag symbol, from what it is.
    fn assign_tags(&mut self) {
        let of = self
            .classes
            .iter()
            .position(|c| c == class::OF)
            .map(|i| i as u16);
        let id = |name: &str| {
            self.classes
                .iter()
                .position(|c| c == name)
                .map(|i| i as u16)
        };
        let classes = TagClasses {
            of,
            be: id(class::BE),
            end_up: id(class::END_UP),
        };
        for e in &mut self.entries {
            e.tag = tag_of(e, &classes);
        }
    }

    /// The frames' shapes, by verb class.
    fn add_frames(&mut self, vocab: &Vocabulary) {
        for f in &vocab.lexicon.frames {
            let mut items = shape_of(&f.pattern);
            for item in &mut items {
                // Only a relation can be the object's relative: a particle there ("place
                // object down on support") must appear as itself.
                if let Item::ObjRel(c) = item {
                    if !vocab.lexicon.relations.iter().any(|r| r.class == *c) {
                        *item = Item::Bare(std::mem::take(c));
                    }
                }
                if let Item::Rel { param, place, .. } = item {
                    *place = vocab
                        .primitive(&f.op)
                        .and_then(|p| p.params.iter().find(|q| q.name == *param))
                        .is_some_and(|q| q.types.iter().any(|t| PLACE_TYPES.contains(&t.as_str())));
                }
            }
            let shape = FrameShape {
                op: f.op.clone(),
                alternatives: f.alternatives.clone(),
                verb: f.verb.clone(),
                items,
            };
            self.frames_by_verb
                .entry(f.verb.clone())
                .or_default()
                .push(self.frames.len());
            self.frames.push(shape);
        }
    }

    fn class_id(&mut self, name: &str) -> u16 {
        match self.classes.iter().position(|c| c == name) {
            Some(i) => i as u16,
            None => {
                self.classes.push(name.to_string());
                (self.classes.len() - 1) as u16
            }
        }
    }

    pub fn class_name(&self, id: u16) -> &str {
        self.classes
            .get(id as usize)
            .map(String::as_str)
            .unwrap_or("")
    }

    fn word_id_or_insert(&mut self, w: &str) -> u32 {
        if let Some(&id) = self.word_ids.get(w) {
            return id;
        }
        let id = self.word_ids.len() as u32;
        self.word_ids.insert(w.into(), id);
        id
    }

    /// The entry for a phrase, created if needed.
    fn entry_for(&mut self, words: &[String]) -> usize {
        let mut node = 0u32;
        for w in words {
            let id = self.word_id_or_insert(w);
            node = match self.edges.get(&(node, id)) {
                Some(&n) => n,
                None => {
                    let n = self.node_entry.len() as u32;
                    self.node_entry.push(NONE);
                    self.edges.insert((node, id), n);
                    n
                }
            };
        }
        if self.node_entry[node as usize] == NONE {
            self.node_entry[node as usize] = self.entries.len() as u32;
            self.entries.push(Entry::default());
        }
        self.node_entry[node as usize] as usize
    }

    /// The entry of a phrase given as normalised words.
    pub fn lookup<S: AsRef<str>>(&self, words: &[S]) -> Option<u32> {
        let mut node = 0u32;
        for w in words {
            let id = *self.word_ids.get(w.as_ref())?;
            node = *self.edges.get(&(node, id))?;
        }
        let e = self.node_entry[node as usize];
        (e != NONE).then_some(e)
    }

    /// The entry of a phrase written as one string ("to the left").
    pub fn lookup_text(&self, text: &str) -> Option<&Entry> {
        let mut node = 0u32;
        for w in text.split(' ').filter(|w| !w.is_empty()) {
            let id = *self.word_ids.get(w)?;
            node = *self.edges.get(&(node, id))?;
        }
        let e = self.node_entry[node as usize];
        (e != NONE).then(|| &self.entries[e as usize])
    }

    /// Id of a normalised word, if the lexicon uses it.
    pub fn word_id(&self, w: &str) -> u32 {
        self.word_ids.get(w).copied().unwrap_or(NONE)
    }

    /// Longest phrase starting with the word ids `ids`: (entry, number of words).
    pub fn longest(&self, ids: &[u32]) -> Option<(u32, usize)> {
        let mut node = 0u32;
        let mut best = None;
        for (i, &id) in ids.iter().enumerate() {
            if id == NONE {
                break;
            }
            match self.edges.get(&(node, id)) {
                Some(&n) => node = n,
                None => break,
            }
            let e = self.node_entry[node as usize];
            if e != NONE {
                best = Some((e, i + 1));
            }
        }
        best
    }

    pub fn frames_for(&self, verb_class: &str) -> impl Iterator<Item = &FrameShape> {
        self.frames_by_verb
            .get(verb_class)
            .into_iter()
            .flatten()
            .map(move |&i| &self.frames[i])
    }

    fn decompose(&self, words: &[String]) -> Option<Decomp> {
        if words.len() < 3 {
            return None;
        }
        let last = self.lookup(&words[words.len() - 1..])?;
        let last_rel = self.entries[last as usize].relation?;
        if self.class_name(last_rel) != class::OF {
            return None;
        }
        let lead = self.lookup(&words[..1])?;
        let lead_class = self.entries[lead as usize].relation?;
        let mut i = 1;
        let det = match self.lookup(&words[1..2]) {
            Some(e) if self.entries[e as usize].determiner => {
                i = 2;
                Some(1u8)
            }
            _ => None,
        };
        let end = words.len() - 1;
        (i < end).then_some(Decomp {
            lead_class,
            det,
            noun: (i as u8, end as u8),
        })
    }
}

/// The tag symbol of an entry, by the precedence the grammar needs.
/// The class ids [`tag_of`] tells apart: the relation `of` and the two copula verb classes.
struct TagClasses {
    of: Option<u16>,
    be: Option<u16>,
    end_up: Option<u16>,
}

fn tag_of(e: &Entry, classes: &TagClasses) -> u8 {
    let of = classes.of;
    if e.filler {
        tag::FILLER
    } else if e.ensure {
        tag::ENSURE
    } else if e.verb.is_some_and(|(c, _)| Some(c) == classes.be) {
        tag::COPULA
    } else if e.verb.is_some_and(|(c, _)| Some(c) == classes.end_up) {
        tag::MODAL
    } else if e.sequence {
        tag::SEQUENCE
    } else if e.before {
        tag::BEFORE
    } else if e.after {
        tag::AFTER
    } else if e.negation {
        tag::NEGATION
    } else if e.condition {
        tag::CONDITION
    } else if e.purpose {
        tag::PURPOSE
    } else if e.or {
        tag::OR
    } else if e.and {
        tag::AND
    } else if let Some(r) = e.relation {
        if Some(r) == of {
            tag::OF
        } else {
            tag::RELATION
        }
    } else if let Some((_, form)) = e.verb {
        if form == Form::Gerund {
            tag::GERUND
        } else {
            tag::VERB
        }
    } else if e.particle.is_some() {
        tag::PARTICLE
    } else if e.determiner && e.pronoun.is_some() {
        tag::DET_PRONOUN
    } else if e.determiner {
        tag::DETERMINER
    } else if e.pronoun.is_some() {
        tag::PRONOUN
    } else if e.both || e.all {
        tag::QUANTIFIER
    } else if e.ordinal.is_some() {
        tag::ORDINAL
    } else if e.numeral.is_some() {
        tag::NUMERAL
    } else if e.subject || e.speaker {
        tag::SUBJECT
    } else {
        tag::WORD
    }
}

/// The shape of a frame pattern (see [`Item`]).
/// The types of a parameter that names a place: a part of a thing ("the front of the
/// stove", "the top of the cabinet") can fill it.
pub const PLACE_TYPES: &[&str] = &["Surface", "Region"];

/// A frame pattern as items (the `place` flags are set by [`Index::new`]).
pub fn shape_of(pattern: &[FrameItem]) -> Vec<Item> {
    let mut items = Vec::new();
    let mut i = 0;
    let mut have_obj = false;
    while i < pattern.len() {
        match (&pattern[i], pattern.get(i + 1)) {
            (FrameItem::Word(c), Some(FrameItem::Slot(p))) => {
                items.push(Item::Rel {
                    class: c.clone(),
                    param: p.clone(),
                    place: false,
                });
                i += 2;
            }
            // Right after the object and before a complement item: the object's relative.
            (FrameItem::Word(c), Some(FrameItem::Word(_)))
                if matches!(items.last(), Some(Item::Obj(_)))
                    && matches!(pattern.get(i + 2), Some(FrameItem::Slot(_))) =>
            {
                items.push(Item::ObjRel(c.clone()));
                i += 1;
            }
            (FrameItem::Word(c), _) => {
                items.push(Item::Bare(c.clone()));
                i += 1;
            }
            (FrameItem::Slot(p), _) if !have_obj => {
                have_obj = true;
                items.push(Item::Obj(p.clone()));
                i += 1;
            }
            (FrameItem::Slot(a), Some(FrameItem::Slot(b))) => {
                items.push(Item::KwRel {
                    kw: a.clone(),
                    np: b.clone(),
                });
                i += 2;
            }
            (FrameItem::Slot(p), _) => {
                items.push(Item::Kw(p.clone()));
                i += 1;
            }
        }
    }
    items
}

/// A phrase normalised as instructions are.
fn norm_words(phrase: &str, scratch: &mut Lexed) -> Vec<String> {
    lexer::lex_into(phrase, scratch);
    scratch
        .tokens
        .iter()
        .filter(|t| matches!(t.kind, Kind::Word | Kind::Possessive))
        .map(|t| scratch.text(t).to_string())
        .collect()
}

/// -ing forms of a verb (English spelling rules; where doubling the final consonant
/// depends on stress, both spellings are produced).
pub fn gerunds(verb: &str) -> Vec<String> {
    let b = verb.as_bytes();
    if b.len() < 2 || !verb.is_ascii() {
        return vec![format!("{verb}ing")];
    }
    let vowel = |c: u8| matches!(c, b'a' | b'e' | b'i' | b'o' | b'u');
    if let Some(stem) = verb.strip_suffix("ie") {
        return vec![format!("{stem}ying")];
    }
    if verb.ends_with('e')
        && !verb.ends_with("ee")
        && !verb.ends_with("ye")
        && !verb.ends_with("oe")
    {
        return vec![format!("{}ing", &verb[..verb.len() - 1])];
    }
    let n = b.len();
    let cvc = n >= 3
        && !vowel(b[n - 1])
        && !matches!(b[n - 1], b'w' | b'x' | b'y')
        && vowel(b[n - 2])
        && !vowel(b[n - 3]);
    if cvc {
        let groups =
            b.windows(2).filter(|w| !vowel(w[0]) && vowel(w[1])).count() + usize::from(vowel(b[0]));
        let doubled = format!("{verb}{}ing", b[n - 1] as char);
        return if groups <= 1 {
            vec![doubled]
        } else {
            vec![format!("{verb}ing"), doubled]
        };
    }
    vec![format!("{verb}ing")]
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn gerund_spelling() {
        assert_eq!(gerunds("put"), ["putting"]);
        assert_eq!(gerunds("place"), ["placing"]);
        assert_eq!(gerunds("open"), ["opening", "openning"]);
        assert_eq!(gerunds("pick"), ["picking"]);
        assert_eq!(gerunds("shut"), ["shutting"]);
        assert_eq!(gerunds("lay"), ["laying"]);
        assert_eq!(gerunds("push"), ["pushing"]);
        assert_eq!(gerunds("grab"), ["grabbing"]);
        assert_eq!(gerunds("tie"), ["tying"]);
    }
}
