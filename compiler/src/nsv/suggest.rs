//! Did-you-mean, as Gleam does it: if only one candidate exists offer it; prefer a
//! case-insensitive match; else accept an edit distance up to a third of the name's length.

/// The best candidate for `name`, if any is close enough. Ties go to the first candidate
/// in iteration order, so the answer is deterministic for a deterministic input order.
pub fn did_you_mean<'a, I>(name: &str, candidates: I) -> Option<String>
where
    I: IntoIterator<Item = &'a str>,
{
    let all: Vec<&str> = candidates.into_iter().filter(|c| *c != name).collect();
    if all.len() == 1 {
        return Some(all[0].to_string());
    }
    if let Some(c) = all.iter().find(|c| c.eq_ignore_ascii_case(name)) {
        return Some(c.to_string());
    }
    let limit = name.chars().count() / 3;
    let mut best: Option<(usize, &str)> = None;
    for c in all {
        let d = strsim::levenshtein(name, c);
        if d <= limit && best.is_none_or(|(bd, _)| d < bd) {
            best = Some((d, c));
        }
    }
    best.map(|(_, c)| c.to_string())
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn gleam_rules() {
        assert_eq!(did_you_mean("x", ["only"]), Some("only".into()));
        assert_eq!(did_you_mean("graspable", ["Thing", "Graspable", "Graspables"]), Some("Graspable".into()));
        assert_eq!(did_you_mean("Grasable", ["Thing", "Graspable", "Surface"]), Some("Graspable".into()));
        assert_eq!(did_you_mean("Zzz", ["Thing", "Graspable"]), None);
        assert_eq!(did_you_mean("a", Vec::<&str>::new()), None);
    }
}
