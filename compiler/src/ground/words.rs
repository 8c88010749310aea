//! Word-level helpers of grounding: tokenising names and nouns, plural-insensitive word
//! comparison, and the closed classes grounding reads from the vocabulary (colours,
//! position words, generic head nouns), with the nouns and attribute words of every
//! category and region declaration (`Noun`, `DeclWords`), computed once per vocabulary.
//! Lower layer of grounding: it imports nothing from the other grounding modules.

use super::decls::DeclTable;
use crate::vocab::Vocabulary;
use foldhash::fast::FixedState;
use std::collections::BTreeSet;
use std::hash::BuildHasher;
use std::sync::Arc;

/// Words that carry no meaning inside a noun or a name ("top of the cabinet").
pub const STOP_WORDS: [&str; 3] = ["the", "a", "an"];

/// Words of a region's local name that only say "this is a region".
pub const REGION_NAME_FILLER: [&str; 3] = ["region", "init", "area"];

/// A direction on the table, in the spatial convention (see `spatial.rs`): seen from
/// LIBERO's agentview camera at the table's +x end, looking back at the robot: right = +y,
/// left = -y, front = +x, back = -x.
#[derive(Clone, Copy, Debug, PartialEq, Eq, PartialOrd, Ord)]
pub enum Dir {
    Left,
    Right,
    Front,
    Back,
    Middle,
    Top,
    Bottom,
}

impl Dir {
    /// Every direction, in a fixed order (the order distinguishing words are tried in).
    pub const ALL: [Dir; 7] = [
        Dir::Left,
        Dir::Right,
        Dir::Front,
        Dir::Back,
        Dir::Middle,
        Dir::Top,
        Dir::Bottom,
    ];

    /// The word LIBERO's region names use for it (`plate_left_region`, `table_center`).
    pub fn name_words(self) -> &'static [&'static str] {
        match self {
            Dir::Left => &["left"],
            Dir::Right => &["right"],
            Dir::Front => &["front"],
            Dir::Back => &["back", "behind", "rear"],
            Dir::Middle => &["middle", "center", "centre", "between"],
            Dir::Top => &["top", "upper"],
            Dir::Bottom => &["bottom", "lower"],
        }
    }
    pub fn word(self) -> &'static str {
        self.name_words()[0]
    }
    /// The unit vector on the table (x, y), if the direction is horizontal.
    pub fn axis(self) -> Option<[f64; 2]> {
        match self {
            Dir::Left => Some([0.0, -1.0]),
            Dir::Right => Some([0.0, 1.0]),
            Dir::Front => Some([1.0, 0.0]),
            Dir::Back => Some([-1.0, 0.0]),
            _ => None,
        }
    }
    /// The direction a spatial relation class points to (`right_of` -> Right).
    pub fn of_relation(rel: &str) -> Option<Dir> {
        match rel {
            "left_of" => Some(Dir::Left),
            "right_of" => Some(Dir::Right),
            "front_of" => Some(Dir::Front),
            "behind" | "back_of" => Some(Dir::Back),
            _ => None,
        }
    }
}

/// The meaning of a position word (`left`, `leftmost`, `centre`, `upper`, `rear`, `far`...).
pub fn dir_of_word(w: &str) -> Option<Dir> {
    Some(match w {
        "left" | "leftmost" | "lefthand" => Dir::Left,
        "right" | "rightmost" | "righthand" => Dir::Right,
        "front" | "frontmost" | "near" | "nearest" | "closest" => Dir::Front,
        "back" | "rear" | "far" | "farthest" | "furthest" | "backmost" | "behind" => Dir::Back,
        "middle" | "center" | "centre" | "central" => Dir::Middle,
        "top" | "upper" | "uppermost" | "topmost" => Dir::Top,
        "bottom" | "lower" | "lowest" | "bottommost" => Dir::Bottom,
        _ => return None,
    })
}

/// Lower-case words of a name or phrase: `akita_black_bowl_1` -> akita, black, bowl, 1.
pub fn split_words(s: &str) -> Vec<String> {
    s.split(|c: char| c == '_' || c == '-' || c.is_whitespace())
        .filter(|w| !w.is_empty())
        .map(str::to_lowercase)
        .collect()
}

/// The words of an instance or category name, without a trailing instance number.
pub fn name_words(s: &str) -> Vec<String> {
    let mut w = split_words(s);
    while w
        .last()
        .is_some_and(|x| x.chars().all(|c| c.is_ascii_digit()))
    {
        w.pop();
    }
    w
}

/// The words of a noun phrase, determiners dropped.
pub fn noun_words(s: &str) -> Vec<String> {
    split_words(s)
        .into_iter()
        .filter(|w| !STOP_WORDS.contains(&w.as_str()))
        .collect()
}

/// Singular forms a word may stand for (a crude English singulariser: enough to match
/// "pots" to "pot", "boxes" to "box", "cookies" to "cookie", "knives" to "knife"). Each
/// form is a prefix of the word and a short suffix, so that comparing forms allocates
/// nothing (grounding compares words in its inner loops).
fn variants(w: &str) -> ([(&str, &'static str); 7], usize) {
    let mut v = [("", ""); 7];
    v[0] = (w, "");
    let mut n = 1;
    if w.len() > 3 {
        if let Some(s) = w.strip_suffix("ies") {
            v[n] = (s, "y");
            v[n + 1] = (s, "ie");
            n += 2;
        }
        if let Some(s) = w.strip_suffix("ves") {
            v[n] = (s, "f");
            v[n + 1] = (s, "fe");
            n += 2;
        }
        if let Some(s) = w.strip_suffix("es") {
            v[n] = (s, "");
            n += 1;
        }
        if let Some(s) = w.strip_suffix('s') {
            if !s.ends_with('s') {
                v[n] = (s, "");
                n += 1;
            }
        }
    }
    (v, n)
}

/// Calls `f` with every singular form of `w` as one string (`w` itself first), built in
/// `buf`: two words are [`same_word`] exactly when a form of one is a form of the other,
/// so an index keyed by forms finds every word [`same_word`] would accept.
pub fn each_form(w: &str, buf: &mut String, mut f: impl FnMut(&str)) {
    let (v, n) = variants(w);
    for (stem, suffix) in &v[..n] {
        buf.clear();
        buf.push_str(stem);
        buf.push_str(suffix);
        f(buf);
    }
}

/// The hash of a word form, as [`noun_starts`] lists them.
pub fn form_hash(form: &str) -> u64 {
    FixedState::default().hash_one(form)
}

/// The hashes (sorted, distinct) of every form of the first word of each noun's head: a
/// phrase can match one of the nouns only if one of its words has a form among them.
pub fn noun_starts(nouns: &[Noun]) -> Arc<[u64]> {
    let mut out = Vec::new();
    let mut buf = String::new();
    for n in nouns {
        if let Some(first) = n.head.first() {
            each_form(first, &mut buf, |f| out.push(form_hash(f)));
        }
    }
    out.sort_unstable();
    out.dedup();
    out.into()
}

/// `a.0 + a.1 == b.0 + b.1`, without building the strings.
fn same_form(a: (&str, &str), b: (&str, &str)) -> bool {
    if a.0.len() + a.1.len() != b.0.len() + b.1.len() {
        return false;
    }
    let (long, short) = if a.0.len() >= b.0.len() {
        (a, b)
    } else {
        (b, a)
    };
    // long.0 = short.0 + mid, and short.1 = mid + long.1
    long.0.starts_with(short.0) && {
        let mid = &long.0[short.0.len()..];
        short.1.starts_with(mid) && &short.1[mid.len()..] == long.1
    }
}

/// True if two words are the same up to plural inflection.
pub fn same_word(a: &str, b: &str) -> bool {
    if a == b {
        return true;
    }
    // Every singular form keeps the word's first byte and drops at most two bytes
    // (`boxes` -> `box`, `knives` -> `knife`): most pairs are told apart here.
    if a.len().abs_diff(b.len()) > 2 || a.as_bytes().first() != b.as_bytes().first() {
        return false;
    }
    let (va, na) = variants(a);
    let (vb, nb) = variants(b);
    va[..na]
        .iter()
        .any(|x| vb[..nb].iter().any(|y| same_form(*x, *y)))
}

/// True if `set` holds `w` up to plural inflection.
pub fn contains_word<'a>(set: impl IntoIterator<Item = &'a String>, w: &str) -> bool {
    set.into_iter().any(|x| same_word(x, w))
}

/// Where `needle` occurs as a contiguous run of `hay` (plural-insensitive), rightmost first.
pub fn find_run(hay: &[&str], needle: &[String]) -> Option<usize> {
    if needle.is_empty() || needle.len() > hay.len() {
        return None;
    }
    (0..=hay.len() - needle.len()).rev().find(|&i| {
        needle
            .iter()
            .enumerate()
            .all(|(k, n)| same_word(hay[i + k], n))
    })
}

/// The closed word classes grounding reads from the vocabulary (and, computed with them
/// once per vocabulary, the declarations' nouns and affordance types).
#[derive(Clone, Debug, Default)]
pub struct WordClasses {
    /// `word colour = ...`: attributes that are colours (matched exhaustively).
    pub colours: BTreeSet<String>,
    /// `word position = ...`: words that select by position.
    pub positions: BTreeSet<String>,
    /// `word generic_noun = ...`: head nouns that fit anything ("one", "thing").
    pub generic: BTreeSet<String>,
    /// `word place_noun = ...`: head nouns of a place ("the area in front of the stove").
    pub place_nouns: BTreeSet<String>,
    /// The last word of every noun of every category ("knife", "glass"): a word that can
    /// head a noun phrase naming a thing.
    pub category_heads: BTreeSet<String>,
    /// `word held = ...`: words that fit only what the hand holds at the start ("held",
    /// "in your hand"), read against the scene's `Holding` atoms.
    pub held: BTreeSet<String>,
    /// `word open_state = ...` and `word closed_state = ...`: what an open (closed) thing
    /// is described as ("the open drawer"), read against the scene's `Open` atoms.
    pub open_state: BTreeSet<String>,
    /// `word negator = ...`: words that deny the attribute after them ("neither red nor
    /// blue").
    pub negators: BTreeSet<String>,
    pub closed_state: BTreeSet<String>,
    /// `word package = ...`: nouns of packaging and measure ("can", "box", "bottle"): "the
    /// can of alphabet soup" names the soup (see `World::match_description`).
    pub packages: BTreeSet<String>,
    /// `word part = ...`: parts a thing is handled by ("handle", "door"): "the drawer
    /// handle", "its door" stand for the thing when no referent is the part itself.
    pub parts: BTreeSet<String>,
    /// Relation classes some category's region declares it is named by (`relation under`):
    /// said of an entity, they mean that region of it.
    pub region_relations: BTreeSet<String>,
    /// The nouns and attributes of every category and region declaration.
    pub decls: DeclWords,
    /// The affordance types of every category and region declaration.
    pub types: super::affordance::TypeTable,
}

impl WordClasses {
    pub fn from_vocab(v: &Vocabulary) -> Self {
        let class = |name: &str| -> BTreeSet<String> {
            v.lexicon
                .words
                .iter()
                .filter(|w| w.class == name)
                .flat_map(|w| w.phrases.iter().map(|p| p.to_lowercase()))
                .collect()
        };
        let mut positions = class("position");
        if positions.is_empty() {
            // A vocabulary without the lexicon still knows the directions' own names.
            for d in Dir::ALL {
                positions.extend(d.name_words().iter().map(|s| s.to_string()));
            }
        }
        // Superlatives of position words are position words too.
        for p in positions.clone() {
            positions.insert(format!("{p}most"));
        }
        WordClasses {
            colours: class("colour"),
            positions,
            generic: class("generic_noun"),
            place_nouns: class("place_noun"),
            category_heads: v
                .categories
                .iter()
                .flat_map(|c| &c.nouns)
                .filter_map(|n| split_words(n).pop())
                .collect(),
            held: class("held"),
            open_state: class("open_state"),
            negators: class("negator"),
            closed_state: class("closed_state"),
            packages: class("package"),
            parts: class("part"),
            region_relations: v
                .categories
                .iter()
                .flat_map(|c| &c.regions)
                .flat_map(|r| r.relations.iter().cloned())
                .collect(),
            decls: DeclTable::of(
                v,
                |c| DeclaredWords::of(&c.nouns, &c.attrs),
                |r| DeclaredWords::of(&r.nouns, &r.attrs),
            ),
            types: super::affordance::TypeTable::of(v),
        }
    }
    pub fn is_position(&self, w: &str) -> bool {
        self.positions.contains(w) && dir_of_word(w).is_some()
    }
    /// A packaging or measure noun, singular or plural ("can", "boxes").
    pub fn is_package(&self, w: &str) -> bool {
        self.packages.contains(w)
            || w.strip_suffix("es")
                .is_some_and(|s| self.packages.contains(s))
            || w.strip_suffix('s')
                .is_some_and(|s| self.packages.contains(s))
    }
    /// A noun that heads some category's name ("knife" of "butter knife"), singular or
    /// plural.
    pub fn is_category_head(&self, w: &str) -> bool {
        contains_word(&self.category_heads, w)
    }
    /// A part noun, singular or plural ("handle", "doors").
    pub fn is_part(&self, w: &str) -> bool {
        contains_word(&self.parts, w)
    }
    pub fn is_colour(&self, w: &str) -> bool {
        self.colours.contains(w)
    }
    pub fn is_held(&self, w: &str) -> bool {
        self.held.contains(w)
    }
}

/// A noun phrase that names a referent. A noun with "of" ("top of the cabinet") keeps
/// only its head (`top`): what follows "of" names the owner, which a description's `of`
/// relative checks against the region's target.
#[derive(Clone, Debug)]
pub struct Noun {
    pub text: String,
    pub head: Vec<String>,
}

impl Noun {
    pub fn new(text: &str) -> Self {
        let words = noun_words(text);
        match words.iter().position(|w| w == "of") {
            Some(i) if i > 0 => Noun {
                text: text.to_string(),
                head: words[..i].to_vec(),
            },
            _ => Noun {
                text: text.to_string(),
                head: words,
            },
        }
    }
}

/// The nouns and attribute words of a category or region declaration, as a referent of
/// it gets them.
#[derive(Clone, Debug, Default)]
pub struct DeclaredWords {
    pub nouns: Arc<[Noun]>,
    pub attrs: BTreeSet<String>,
    /// [`noun_starts`] of `nouns`, shared by every referent of the declaration.
    pub starts: Arc<[u64]>,
}

impl DeclaredWords {
    fn of(nouns: &[String], attrs: &[String]) -> Self {
        let nouns: Vec<Noun> = nouns.iter().map(|n| Noun::new(n)).collect();
        DeclaredWords {
            starts: noun_starts(&nouns),
            nouns: nouns.into(),
            attrs: attrs.iter().flat_map(|a| split_words(a)).collect(),
        }
    }
}

/// [`DeclaredWords`] of every category of a vocabulary and of its regions, computed once
/// per vocabulary (in [`WordClasses::from_vocab`]) instead of once per scene.
pub type DeclWords = DeclTable<DeclaredWords>;

#[cfg(test)]
mod tests {
    use super::*;
    #[test]
    fn plurals() {
        for (a, b) in [
            ("pots", "pot"),
            ("boxes", "box"),
            ("cookies", "cookie"),
            ("knives", "knife"),
            ("glasses", "glass"),
            ("berries", "berry"),
        ] {
            assert!(same_word(a, b), "{a} {b}");
        }
        assert!(!same_word("glass", "gla"));
        assert!(!same_word("bowl", "bowls_x"));
    }
    fn forms(w: &str) -> Vec<String> {
        let mut out = Vec::new();
        each_form(w, &mut String::new(), |f| out.push(f.to_string()));
        out
    }

    #[test]
    fn the_forms_of_a_word_start_with_the_word_and_include_its_singular() {
        assert_eq!(forms("pot"), ["pot"]);
        assert!(forms("knives").contains(&"knife".to_string()));
        assert!(forms("berries").contains(&"berry".to_string()));
        assert_eq!(forms("boxes")[0], "boxes");
    }

    proptest::proptest! {
        /// The index of referents by noun forms finds exactly what `same_word` accepts.
        #[test]
        fn two_words_are_the_same_exactly_when_they_share_a_form(
            a in "[a-c]{1,4}(ies|ves|es|s|y|ie|f|fe)?",
            b in "[a-c]{1,4}(ies|ves|es|s|y|ie|f|fe)?",
        ) {
            let (fa, fb) = (forms(&a), forms(&b));
            let share = fa.iter().any(|x| fb.contains(x));
            proptest::prop_assert_eq!(same_word(&a, &b), share, "{} {}", a, b);
        }
    }

    #[test]
    fn runs() {
        let hay = ["cream", "cheese", "box"];
        assert_eq!(find_run(&hay, &["cheese".into(), "box".into()]), Some(1));
        assert_eq!(find_run(&hay, &["box".into()]), Some(2));
        assert_eq!(find_run(&hay, &["boxes".into()]), Some(2));
        assert_eq!(find_run(&hay, &["mug".into()]), None);
        assert_eq!(name_words("akita_black_bowl_1"), ["akita", "black", "bowl"]);
        assert_eq!(noun_words("top of the cabinet"), ["top", "of", "cabinet"]);
    }
}
