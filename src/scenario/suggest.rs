//! "Did you mean …?" for typos in keys, names and values of a scenario file.

/// The candidate closest to `word`, if it is close enough to be a plausible typo: a
/// case-insensitive match, a Jaro–Winkler similarity of at least 0.8, or (for words of two
/// or more characters, like `to`) one edit away.
pub fn suggest<'a>(word: &str, candidates: impl IntoIterator<Item = &'a str>) -> Option<String> {
    let mut best: Option<(f64, &str)> = None;
    for cand in candidates {
        let score = if cand.eq_ignore_ascii_case(word) {
            2.0
        } else {
            strsim::jaro_winkler(word, cand)
        };
        let plausible = score >= 0.8 || (word.len() >= 2 && strsim::osa_distance(word, cand) <= 1);
        if plausible && best.is_none_or(|(s, _)| score > s) {
            best = Some((score, cand));
        }
    }
    best.map(|(_, c)| c.to_owned())
}

/// `" (did you mean `x`?)"`, or nothing when no candidate is close.
pub fn did_you_mean<'a>(word: &str, candidates: impl IntoIterator<Item = &'a str>) -> String {
    suggest(word, candidates).map_or(String::new(), |s| format!(" (did you mean `{s}`?)"))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn suggestions() {
        assert_eq!(
            suggest("curvatur", ["curvature", "radius"]),
            Some("curvature".to_owned())
        );
        assert_eq!(suggest("To", ["to", "from"]), Some("to".to_owned()));
        assert_eq!(suggest("xyz", ["curvature", "radius"]), None);
        assert_eq!(
            did_you_mean("slidng", ["sliding", "rolling"]),
            " (did you mean `sliding`?)"
        );
    }
}
