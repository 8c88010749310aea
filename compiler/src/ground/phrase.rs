//! Descriptions written back as text ("the akita black bowl on the ramekin"), for
//! messages and for the fixes that insert a distinguishing word.

use crate::instr::ast::{Complement, Description, NounPhrase, Quantifier};

/// The description as the user wrote it, rebuilt from its words.
pub fn phrase_of(d: &Description) -> String {
    let mut parts: Vec<String> = Vec::new();
    if let Some(det) = &d.determiner {
        parts.push(det.text.clone());
    }
    match d.quantifier {
        Some(Quantifier::Both) => parts.push("both".into()),
        Some(Quantifier::All) => parts.push("all".into()),
        Some(Quantifier::Count(n)) => parts.push(n.to_string()),
        None => {}
    }
    if let Some((n, _)) = d.ordinal {
        parts.push(ordinal_word(n as usize));
    }
    parts.extend(d.words.iter().map(|w| w.text.clone()));
    for r in &d.relatives {
        parts.push(rel_phrase(r));
    }
    parts.join(" ")
}

fn rel_phrase(c: &Complement) -> String {
    let rel = match c.relation.as_str() {
        "left_of" => "to the left of".to_string(),
        "right_of" => "to the right of".to_string(),
        "front_of" => "in front of".to_string(),
        "next_to" => "next to".to_string(),
        r => r.replace('_', " "),
    };
    match &c.np {
        Some(NounPhrase::Description(d)) => format!("{rel} {}", phrase_of(d)),
        Some(NounPhrase::Pronoun { word, .. }) => format!("{rel} {}", word.text),
        Some(NounPhrase::Conjunction { items, .. }) => {
            let parts: Vec<String> = items
                .iter()
                .map(|i| match i {
                    NounPhrase::Description(d) => phrase_of(d),
                    NounPhrase::Pronoun { word, .. } => word.text.clone(),
                    NounPhrase::Conjunction { .. } => "...".into(),
                })
                .collect();
            format!("{rel} {}", parts.join(" and "))
        }
        None => rel,
    }
}

pub fn ordinal_word(n: usize) -> String {
    const W: [&str; 11] = [
        "zeroth", "first", "second", "third", "fourth", "fifth", "sixth", "seventh", "eighth",
        "ninth", "tenth",
    ];
    W.get(n)
        .map(|s| s.to_string())
        .unwrap_or_else(|| format!("{n}th"))
}

pub fn plural_s(n: usize) -> &'static str {
    if n == 1 {
        ""
    } else {
        "s"
    }
}
