//! "Did you mean" suggestions, as Gleam makes them: if there is only one candidate, offer
//! it; prefer a case-insensitive match; otherwise the closest candidate within an edit
//! distance of a third of the name's length (ties broken by candidate order).

/// The best suggestion for `name` among `candidates`, if any is close enough.
pub fn did_you_mean<'a>(
    name: &str,
    candidates: impl IntoIterator<Item = &'a str>,
) -> Option<String> {
    let candidates: Vec<&str> = candidates.into_iter().filter(|c| *c != name).collect();
    if let [only] = candidates.as_slice() {
        return Some(only.to_string());
    }
    if let Some(c) = candidates.iter().find(|c| c.eq_ignore_ascii_case(name)) {
        return Some(c.to_string());
    }
    let limit = (name.chars().count() / 3).max(1);
    candidates
        .iter()
        .map(|c| {
            (
                strsim::levenshtein(&name.to_lowercase(), &c.to_lowercase()),
                *c,
            )
        })
        .filter(|(d, _)| *d <= limit)
        .min_by_key(|(d, _)| *d)
        .map(|(_, c)| c.to_string())
}

#[cfg(test)]
mod tests {
    use super::did_you_mean;
    #[test]
    fn gleam_rules() {
        assert_eq!(
            did_you_mean("plce", ["place", "pick", "push"]).as_deref(),
            Some("place")
        );
        assert_eq!(
            did_you_mean("PICK", ["place", "pick"]).as_deref(),
            Some("pick")
        );
        assert_eq!(did_you_mean("zzzzzz", ["place", "pick"]), None);
        assert_eq!(did_you_mean("zzzzzz", ["place"]).as_deref(), Some("place"));
        assert_eq!(did_you_mean("x", Vec::<&str>::new()), None);
    }
}
