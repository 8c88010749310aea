//! The things of a scene as grounding sees them: every entity and region with the nouns
//! that name it, its attributes and colours, where it starts, and its position on the
//! table.

use super::affordance::types_of;
use super::words::{
    dir_of_word, name_words, noun_starts, same_word, split_words, Noun, WordClasses,
    REGION_NAME_FILLER,
};
use crate::scene::model::HOLDING;

/// The predicate of an open thing and the type of what can be opened (the vocabulary's).
const OPEN: &str = "Open";
const OPENABLE: &str = "Openable";
use crate::scene::{Atom, Scene};
use crate::semantic::Route;
use crate::vocab::Vocabulary;
use std::borrow::Cow;
use std::collections::{BTreeMap, BTreeSet};
use std::sync::Arc;

#[derive(Clone, Copy, Debug, PartialEq, Eq, PartialOrd, Ord)]
pub enum RefKind {
    /// An object or fixture.
    Entity,
    /// A region of an entity without ranges (a site: a drawer, a basket's inside).
    SubRegion,
    /// A region with ranges on a table (or another fixture): a place.
    TableRegion,
}

#[derive(Clone, Debug)]
pub struct Referent {
    pub name: String,
    pub kind: RefKind,
    /// The name of the entity's category, or (for sub-regions) the owner's, when the
    /// vocabulary has it.
    pub category: Option<String>,
    /// The region's target entity.
    pub owner: Option<String>,
    /// Shared with the declaration when the nouns are its.
    pub nouns: Arc<[Noun]>,
    /// [`noun_starts`] of `nouns` (shared with the declaration when the nouns are its).
    pub starts: Arc<[u64]>,
    pub attrs: BTreeSet<String>,
    pub colours: BTreeSet<String>,
    /// For table regions: the significant words of the local name (`table_center` ->
    /// table, center).
    pub place_words: BTreeSet<String>,
    /// The entity's category is not in the vocabulary: it is named by its own words.
    pub unknown_category: bool,
}

impl Referent {
    /// A short human description: "the white mug `porcelain_mug_1`".
    pub fn label(&self) -> String {
        match self.nouns.first() {
            Some(n) => format!("`{}` ({})", self.name, n.text),
            None => format!("`{}`", self.name),
        }
    }
    /// The noun a user would say for it.
    pub fn noun(&self) -> String {
        self.nouns
            .first()
            .map(|n| n.head.join(" "))
            .unwrap_or_else(|| name_words(&self.name).join(" "))
    }
}

/// What grounding knows about a scene for one vocabulary, independent of any
/// instruction: the word classes and every referent with its nouns and attributes. Built
/// once per scene ([`SceneIndex::new`]) and shared by every instruction grounded in it.
/// Invariant: valid only for the scene and vocabulary it was built from (the driver's
/// `PreparedScene` keeps the three together).
#[derive(Clone, Debug)]
pub struct SceneIndex {
    /// The vocabulary's word classes (shared: they depend on the vocabulary only).
    pub words: Arc<WordClasses>,
    pub refs: Vec<Referent>,
    /// The affordance types (with supertypes) of every entity and region.
    pub types: BTreeMap<String, Arc<[String]>>,
    /// The semantic route, when the session has one (set by the driver's `prepare`).
    pub route: Option<Arc<Route>>,
}

/// Everything grounding knows about a scene, for one grounding call: the scene, the
/// vocabulary and the scene's index, borrowed.
pub struct World<'a> {
    pub scene: &'a Scene,
    pub vocab: &'a Vocabulary,
    pub words: &'a WordClasses,
    pub refs: &'a [Referent],
    pub types: &'a BTreeMap<String, Arc<[String]>>,
    pub route: Option<&'a Route>,
}

impl<'a> World<'a> {
    pub fn new(scene: &'a Scene, vocab: &'a Vocabulary, index: &'a SceneIndex) -> Self {
        World {
            scene,
            vocab,
            words: &index.words,
            refs: &index.refs,
            types: &index.types,
            route: index.route.as_deref(),
        }
    }

    /// The affordance types of a name, as [`types_of`]: from the index for the scene's
    /// names, computed for any other.
    pub fn types_of(&self, name: &str) -> Cow<'a, [String]> {
        match self.types.get(name) {
            Some(t) => Cow::Borrowed(&t[..]),
            None => Cow::Owned(types_of(name, self.scene, self.vocab)),
        }
    }
}

impl SceneIndex {
    pub fn new(scene: &Scene, vocab: &Vocabulary) -> Self {
        Self::with_words(scene, vocab, Arc::new(WordClasses::from_vocab(vocab)))
    }

    /// [`SceneIndex::new`] with the vocabulary's word classes computed beforehand (`words`
    /// must be `WordClasses::from_vocab(vocab)`).
    pub fn with_words(scene: &Scene, vocab: &Vocabulary, words: Arc<WordClasses>) -> Self {
        let mut refs = Vec::new();
        for e in scene.entities() {
            let cat = vocab.category(&e.category);
            let declared = cat.and_then(|c| words.decls.category(&c.name));
            let cat_words = name_words(&e.category);
            let (nouns, starts): (Arc<[Noun]>, Arc<[u64]>) = match declared {
                Some(d) => (d.nouns.clone(), d.starts.clone()),
                None => {
                    let mut nouns = Vec::new();
                    if cat.is_none() {
                        // Unknown category: its last word is the head noun, the whole name
                        // a noun too.
                        if cat_words.len() > 1 {
                            nouns.push(Noun::new(&cat_words.join(" ")));
                        }
                        if let Some(last) = cat_words.last() {
                            nouns.push(Noun::new(last));
                        }
                    }
                    let starts = noun_starts(&nouns);
                    (nouns.into(), starts)
                }
            };
            let mut attrs: BTreeSet<String> = declared.map(|d| d.attrs.clone()).unwrap_or_default();
            attrs.extend(cat_words.iter().cloned());
            attrs.extend(name_words(&e.name));
            // Held at the start (`Holding(e)` in the init): "the held block" fits it.
            if scene
                .init
                .iter()
                .any(|a| a.pred == HOLDING && a.args.first() == Some(&e.name))
            {
                attrs.extend(words.held.iter().cloned());
            }
            let colours = attrs
                .iter()
                .filter(|a| words.is_colour(a))
                .cloned()
                .collect();
            refs.push(Referent {
                name: e.name.clone(),
                kind: RefKind::Entity,
                category: cat.map(|c| c.name.clone()),
                owner: None,
                nouns,
                starts,
                attrs,
                colours,
                place_words: BTreeSet::new(),
                unknown_category: cat.is_none(),
            });
        }
        for r in &scene.regions {
            let owner_cat = scene
                .entity(&r.target)
                .and_then(|e| vocab.category(&e.category));
            let decl = owner_cat.and_then(|c| c.region(&r.local));
            let declared = owner_cat.and_then(|c| words.decls.region(&c.name, &r.local));
            let local_words: Vec<String> = split_words(&r.local);
            let significant: BTreeSet<String> = local_words
                .iter()
                .filter(|w| !REGION_NAME_FILLER.contains(&w.as_str()))
                .cloned()
                .collect();
            let kind = if r.ranges.is_empty() {
                RefKind::SubRegion
            } else {
                RefKind::TableRegion
            };
            // A sub-region the category does not declare is named by its local name.
            let own = (kind == RefKind::SubRegion && decl.is_none())
                .then(|| {
                    let w: Vec<&str> = local_words
                        .iter()
                        .map(String::as_str)
                        .filter(|w| !REGION_NAME_FILLER.contains(w))
                        .collect();
                    w.join(" ")
                })
                .filter(|w| !w.is_empty());
            let (nouns, starts): (Arc<[Noun]>, Arc<[u64]>) = match (declared, own) {
                (Some(d), None) => (d.nouns.clone(), d.starts.clone()),
                (d, own) => {
                    let mut nouns: Vec<Noun> = d.map(|d| d.nouns.to_vec()).unwrap_or_default();
                    nouns.extend(own.map(|w| Noun::new(&w)));
                    let starts = noun_starts(&nouns);
                    (nouns.into(), starts)
                }
            };
            let mut attrs: BTreeSet<String> = declared.map(|d| d.attrs.clone()).unwrap_or_default();
            if kind == RefKind::SubRegion {
                attrs.extend(significant.iter().cloned());
            }
            let colours = attrs
                .iter()
                .filter(|a| words.is_colour(a))
                .cloned()
                .collect();
            refs.push(Referent {
                name: r.name.clone(),
                kind,
                category: owner_cat.map(|c| c.name.clone()),
                owner: Some(r.target.clone()),
                nouns,
                starts,
                attrs,
                colours,
                place_words: if kind == RefKind::TableRegion {
                    significant
                } else {
                    BTreeSet::new()
                },
                unknown_category: false,
            });
        }
        let types: BTreeMap<String, Arc<[String]>> = scene
            .entities()
            .map(|e| e.name.as_str())
            .chain(scene.regions.iter().map(|r| r.name.as_str()))
            .map(|n| (n.to_string(), words.types.types_of(n, scene)))
            .collect();
        // "the open drawer": what the init says is open, or an openable thing it does not.
        let open = |n: &str| scene.init.iter().any(|a| a.pred == OPEN && a.args == [n]);
        for r in refs.iter_mut().filter(|r| r.kind != RefKind::TableRegion) {
            if open(&r.name) {
                r.attrs.extend(words.open_state.iter().cloned());
            } else if types
                .get(&r.name)
                .is_some_and(|t| t.iter().any(|t| t == OPENABLE))
            {
                r.attrs.extend(words.closed_state.iter().cloned());
            }
        }
        SceneIndex {
            words,
            refs,
            types,
            route: None,
        }
    }

    /// The affordance types of a name of `scene` (the scene it was built from).
    pub fn types_of<'s>(
        &'s self,
        name: &str,
        scene: &Scene,
        vocab: &Vocabulary,
    ) -> Cow<'s, [String]> {
        match self.types.get(name) {
            Some(t) => Cow::Borrowed(&t[..]),
            None => Cow::Owned(types_of(name, scene, vocab)),
        }
    }
}

impl<'a> World<'a> {
    pub fn get(&self, name: &str) -> Option<&'a Referent> {
        self.refs.iter().find(|r| r.name == name)
    }

    /// [`Referent::label`] of a name, or the name alone when it is no referent.
    pub fn label(&self, name: &str) -> String {
        self.get(name)
            .map(|r| r.label())
            .unwrap_or_else(|| format!("`{name}`"))
    }

    /// The entity a name belongs to: itself, or a region's owner.
    pub fn owner_or_self(&self, name: &str) -> String {
        match self.scene.region(name) {
            Some(r) => r.target.clone(),
            None => name.to_string(),
        }
    }

    /// Where `name` starts: its first `On`/`In` init atom.
    pub fn location(&self, name: &str) -> Option<(usize, &'a Atom)> {
        self.scene.initial_location(name)
    }

    /// The region (or thing) `name` starts on or in.
    pub fn support(&self, name: &str) -> Option<&'a str> {
        self.location(name).map(|(_, a)| a.args[1].as_str())
    }

    /// The significant words of the name of the place `name` starts in (the local name of
    /// its init region: `plate_left_region` -> plate, left), or of `name` itself if it is a
    /// table region.
    pub fn place_words_of(&self, name: &str) -> BTreeSet<String> {
        if let Some(r) = self.scene.region(name) {
            if !r.ranges.is_empty() {
                return significant(&r.local);
            }
        }
        match self.support(name).and_then(|s| self.scene.region(s)) {
            Some(r) if !r.ranges.is_empty() => significant(&r.local),
            _ => BTreeSet::new(),
        }
    }

    /// Phrases that name `name` in region names: its nouns, its category's head word,
    /// and the words of the table region it starts in (`cookies_1` in `box_region`: box).
    /// A phrase names a region if all its words are in the region's name.
    pub fn identity_phrases(&self, name: &str) -> Vec<Vec<String>> {
        let mut out: Vec<Vec<String>> = Vec::new();
        if let Some(r) = self.get(name) {
            out.extend(r.nouns.iter().map(|n| n.head.clone()));
            if let Some(e) = self.scene.entity(name) {
                let cw = name_words(&e.category);
                if let Some(last) = cw.last() {
                    out.push(vec![last.clone()]);
                }
                out.push(cw);
            }
        }
        let place: Vec<String> = self
            .place_words_of(name)
            .into_iter()
            .filter(|w| dir_of_word(w).is_none() && w != "next" && w != "to" && w != "between")
            .collect();
        if !place.is_empty() {
            out.push(place);
        }
        out.retain(|p| !p.is_empty());
        out
    }

    /// True if one of `name`'s identity phrases is all in `words`; returns the phrase.
    pub fn names_in(&self, name: &str, words: &BTreeSet<String>) -> Option<Vec<String>> {
        self.identity_phrases(name)
            .into_iter()
            .find(|p| p.iter().all(|w| words.iter().any(|x| same_word(x, w))))
    }

    /// The position (table frame, x, y) of `name`, with the frame's name: a table region's
    /// centre; an entity's init place; a sub-region's owner.
    pub fn position(&self, name: &str) -> Option<(String, [f64; 2])> {
        let mut cur = name.to_string();
        for _ in 0..8 {
            if let Some(r) = self.scene.region(&cur) {
                if let Some(c) = r.centre() {
                    return Some((r.target.clone(), c));
                }
                cur = r.target.clone();
                continue;
            }
            match self.support(&cur) {
                Some(s) => cur = s.to_string(),
                None => return None,
            }
        }
        None
    }
}

/// The significant words of a region's local name.
pub fn significant(local: &str) -> BTreeSet<String> {
    split_words(local)
        .into_iter()
        .filter(|w| !REGION_NAME_FILLER.contains(&w.as_str()))
        .collect()
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::stdlib;

    /// `World::may_fit` only skips referents `World::fit_hay` would refuse: over every
    /// stdlib scene, every referent is found by each of its nouns' heads, and a phrase of
    /// no noun of the scene finds only what a generic word allows.
    #[test]
    fn a_referent_is_among_the_candidates_of_every_noun_it_has() {
        let std = stdlib::get();
        for scene in &std.scenes {
            let index = SceneIndex::new(scene, &std.vocab);
            let world = World::new(scene, &std.vocab, &index);
            for (i, r) in index.refs.iter().enumerate() {
                for n in r.nouns.iter() {
                    let hay: Vec<&str> = n.head.iter().map(String::as_str).collect();
                    assert!(world.may_fit(&hay).contains(&i), "{} {:?}", r.name, n.head);
                }
            }
            for (i, r) in index.refs.iter().enumerate() {
                let hay = ["zzyzx"];
                if world.fit_hay(r, &hay).is_some() {
                    assert!(world.may_fit(&hay).contains(&i));
                }
            }
        }
    }
}
