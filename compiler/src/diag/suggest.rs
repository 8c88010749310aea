//! Did-you-mean, as Gleam does it: if there is only one candidate, offer it; prefer a
//! case-insensitive match; otherwise accept the closest candidate within a (Damerau-Levenshtein: a swap counts once) edit distance
//! of a third of the name's length (ties go to the earliest candidate, so the result is
//! deterministic).

/// The candidate to suggest for `name`, if any.
pub fn did_you_mean<'a, I>(name: &str, candidates: I) -> Option<String>
where
    I: IntoIterator<Item = &'a str>,
{
    let cands: Vec<&str> = candidates.into_iter().filter(|c| *c != name).collect();
    if cands.len() == 1 {
        return Some(cands[0].to_string());
    }
    if let Some(c) = cands.iter().find(|c| c.eq_ignore_ascii_case(name)) {
        return Some(c.to_string());
    }
    let limit = (name.chars().count() / 3).max(1);
    let lower = name.to_lowercase();
    let mut best: Option<(usize, &str)> = None;
    for c in &cands {
        let d = strsim::damerau_levenshtein(&lower, &c.to_lowercase());
        if d <= limit && best.is_none_or(|(bd, _)| d < bd) {
            best = Some((d, c));
        }
    }
    best.map(|(_, c)| c.to_string())
}

#[cfg(test)]
mod tests {
    use super::did_you_mean;
    #[test]
    fn gleam_rules() {
        assert_eq!(did_you_mean("x", ["only"]), Some("only".into()));
        assert_eq!(
            did_you_mean("Plate", ["mug", "plate"]),
            Some("plate".into())
        );
        assert_eq!(
            did_you_mean("plaet", ["mug", "plate", "bowl"]),
            Some("plate".into())
        );
        assert_eq!(did_you_mean("kettle", ["mug", "plate", "bowl"]), None);
    }
}
