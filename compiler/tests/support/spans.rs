//! Test support: the span oracle shared by the property tests and the fuzzer.

#![allow(dead_code)]

/// `s` lies inside `text` and on its character boundaries.
pub fn check_span(text: &str, s: &std::ops::Range<usize>, what: &str) {
    assert!(
        s.start <= s.end && s.end <= text.len(),
        "{what} span {s:?} outside 0..{}",
        text.len()
    );
    assert!(
        text.is_char_boundary(s.start) && text.is_char_boundary(s.end),
        "{what} span {s:?} not on char boundaries"
    );
}
