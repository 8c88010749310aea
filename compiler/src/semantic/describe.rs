//! What the route compares a phrase with: a referent's or verb class's description text,
//! and the lexical evidence a phrase gives for it. Both are built from [`Facts`], which
//! grounding fills from the scene index and the vocabulary (stdlib's categories and the
//! `knowledge` statements of `wordnet.nsv`).
//!
//! Lexical evidence, in units (weighed by [`super::LEX_WEIGHT`]; set before calibration, as
//! in the probe of `semantic/probe/RESULTS.md`): +1 a noun or synonym said, else +0.5 a
//! hypernym said; +0.5 per other attribute said (material, size, a word of the name); +1 a
//! colour said that the thing has, -2 one it does not have when its colours are known
//! (colours are exhaustive in stdlib).

/// What is known of one option.
#[derive(Clone, Debug, Default)]
pub struct Facts {
    /// The words of the category's name ("akita black bowl"), or of the region's.
    pub name: String,
    /// The category's doc comment, measurements in brackets left out.
    pub doc: Option<String>,
    pub nouns: Vec<String>,
    pub synonyms: Vec<String>,
    pub hypernyms: Vec<String>,
    pub attrs: Vec<String>,
    pub colours: Vec<String>,
    pub glosses: Vec<String>,
    pub parts: Vec<String>,
    /// For a region: the description of what it is part of ("of the wooden cabinet").
    pub owner: Option<String>,
}

/// One description string: what the thing is called, looks like and is for.
pub fn description(f: &Facts) -> String {
    let mut names: Vec<&str> = Vec::new();
    for n in f.nouns.iter().chain(&f.synonyms) {
        if !names.contains(&n.as_str()) {
            names.push(n);
        }
    }
    let mut parts = vec![match &f.owner {
        Some(o) => format!("{} of the {o}", f.name),
        None => f.name.clone(),
    }];
    if let Some(d) = &f.doc {
        parts.push(d.trim_end_matches('.').to_string());
    }
    if !names.is_empty() {
        parts.push(names.join(", "));
    }
    if !f.attrs.is_empty() {
        parts.push(f.attrs.join(", "));
    }
    if !f.parts.is_empty() {
        parts.push(format!("with a {}", f.parts.join(", ")));
    }
    if !f.hypernyms.is_empty() {
        let h: Vec<&str> = f.hypernyms.iter().take(6).map(String::as_str).collect();
        parts.push(format!("a kind of {}", h.join(", ")));
    }
    if let Some(g) = f.glosses.first() {
        parts.push(g.clone());
    }
    parts.retain(|p| !p.trim().is_empty());
    parts.join(". ") + "."
}

/// A doc comment without what is in brackets: "A small white bowl."
pub fn plain_doc(doc: &str) -> String {
    let mut out = String::new();
    let mut depth = 0i32;
    for c in doc.chars() {
        match c {
            '(' => depth += 1,
            ')' => depth -= 1,
            _ if depth <= 0 => out.push(c),
            _ => {}
        }
    }
    out.split_whitespace()
        .collect::<Vec<_>>()
        .join(" ")
        .replace(" .", ".")
        .replace(" ,", ",")
}

/// Lower-case words, a plural `s` dropped ("mugs" -> "mug").
pub fn words(text: &str) -> Vec<String> {
    text.to_lowercase()
        .split(|c: char| !c.is_alphanumeric())
        .filter(|w| !w.is_empty())
        .map(|w| {
            w.strip_suffix('s')
                .filter(|s| s.len() > 2)
                .unwrap_or(w)
                .to_string()
        })
        .collect()
}

fn contains_seq(hay: &[String], needle: &[String]) -> bool {
    !needle.is_empty() && hay.windows(needle.len()).any(|w| w == needle)
}

/// The lexical evidence `phrase` (its [`words`]) gives for `f` (see the module docs).
pub fn lexical(phrase: &[String], f: &Facts, colour_words: &[String]) -> f32 {
    let said = |w: &str| contains_seq(phrase, &words(w));
    let mut score = 0.0;
    if f.nouns.iter().chain(&f.synonyms).any(|n| said(n)) {
        score += 1.0;
    } else if f.hypernyms.iter().chain(&f.parts).any(|h| said(h)) {
        score += 0.5;
    }
    for a in &f.attrs {
        if !colour_words.contains(a) && said(a) {
            score += 0.5;
        }
    }
    for w in phrase {
        if colour_words.contains(w) {
            if f.colours.contains(w) {
                score += 1.0;
            } else if !f.colours.is_empty() {
                score -= 2.0;
            }
        }
    }
    score
}

#[cfg(test)]
mod tests {
    use super::*;

    fn mug() -> Facts {
        Facts {
            name: "porcelain mug".into(),
            nouns: vec!["mug".into(), "cup".into()],
            synonyms: vec!["mug".into()],
            hypernyms: vec!["drinking vessel".into()],
            attrs: vec!["white".into(), "porcelain".into()],
            colours: vec!["white".into()],
            ..Facts::default()
        }
    }

    #[test]
    fn a_contradicted_colour_weighs_against_a_referent_and_a_held_one_for_it() {
        let colours = vec!["white".to_string(), "red".to_string()];
        assert_eq!(lexical(&words("the crimson cup"), &mug(), &colours), 1.0);
        assert_eq!(lexical(&words("the red cup"), &mug(), &colours), -1.0);
        assert_eq!(
            lexical(&words("the white porcelain cups"), &mug(), &colours),
            2.5
        );
        assert_eq!(lexical(&words("a drinking vessel"), &mug(), &colours), 0.5);
    }

    #[test]
    fn a_description_names_the_thing_its_words_and_what_it_is_a_kind_of() {
        let d = description(&mug());
        assert_eq!(
            d,
            "porcelain mug. mug, cup. white, porcelain. a kind of drinking vessel."
        );
        assert_eq!(plain_doc("A small bowl (0.08 m across)."), "A small bowl.");
    }
}
