//! Making input text safe to print on a terminal: the text renderer passes every source
//! line and every message through [`escape`], so that control characters from a hostile
//! file or instruction (`ESC ]0;title BEL`, a lone carriage return, a bidi override) are
//! shown, not executed.
//!
//! C0 controls other than tab and line feed (and a carriage return that is not part of
//! `\r\n`) and DEL become their Unicode control pictures (`␛`, `␇`, `␡`), one column wide;
//! C1 controls and the invisible direction and format characters become `\u{..}` escapes.
//! Byte offsets shift by the replacements; [`Escaped::offset`] maps an offset of the
//! original text to the escaped one, so spans still underline what they pointed at.
//! The JSON renderer does not use this: JSON keeps the data (serde escapes it).

use std::borrow::Cow;

/// A text with its control characters replaced, and where the replacements happened.
pub struct Escaped<'t> {
    pub text: Cow<'t, str>,
    /// `(original offset after a replaced character, bytes added so far)`, ascending.
    shifts: Vec<(usize, usize)>,
}

impl Escaped<'_> {
    /// The offset in [`Escaped::text`] of `offset` (a char boundary) of the original text.
    pub fn offset(&self, offset: usize) -> usize {
        let i = self.shifts.partition_point(|&(end, _)| end <= offset);
        offset + if i == 0 { 0 } else { self.shifts[i - 1].1 }
    }
}

/// How a character is shown, if it must not reach the terminal as it is.
fn replacement(c: char, next: Option<char>) -> Option<Cow<'static, str>> {
    match c {
        '\t' | '\n' => None,
        '\r' if next == Some('\n') => None,
        '\u{0}'..='\u{1f}' => char::from_u32(0x2400 + c as u32).map(|p| p.to_string().into()),
        '\u{7f}' => Some("\u{2421}".into()),
        '\u{80}'..='\u{9f}'
        | '\u{200b}'..='\u{200f}'
        | '\u{2028}'..='\u{202e}'
        | '\u{2066}'..='\u{2069}'
        | '\u{feff}' => Some(format!("\\u{{{:x}}}", c as u32).into()),
        _ => None,
    }
}

/// `text` with its control characters replaced (see the module docs).
pub fn escape(text: &str) -> Escaped<'_> {
    let needs = text
        .char_indices()
        .any(|(i, c)| replacement(c, text[i + c.len_utf8()..].chars().next()).is_some());
    if !needs {
        return Escaped {
            text: Cow::Borrowed(text),
            shifts: Vec::new(),
        };
    }
    let mut out = String::with_capacity(text.len() + 16);
    let mut shifts = Vec::new();
    let mut added = 0;
    let mut chars = text.char_indices().peekable();
    while let Some((i, c)) = chars.next() {
        match replacement(c, chars.peek().map(|&(_, n)| n)) {
            Some(r) => {
                out.push_str(&r);
                added += r.len() - c.len_utf8();
                shifts.push((i + c.len_utf8(), added));
            }
            None => out.push(c),
        }
    }
    Escaped {
        text: Cow::Owned(out),
        shifts,
    }
}

/// [`escape`] for a message, where no offsets are needed.
pub fn escape_str(text: &str) -> Cow<'_, str> {
    escape(text).text
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn an_osc_sequence_is_shown_not_sent() {
        let e = escape("put the mug \u{1b}]0;x\u{7} on the plate");
        assert_eq!(e.text, "put the mug \u{241b}]0;x\u{2407} on the plate");
        assert!(!e.text.chars().any(|c| c.is_control() && c != '\n'));
    }

    #[test]
    fn offsets_after_a_replacement_shift_by_its_extra_bytes() {
        let text = "a\u{1b}b\u{202e}c";
        let e = escape(text);
        assert_eq!(e.offset(0), 0);
        assert_eq!(e.offset(1), 1);
        let b = text.find('b').unwrap();
        assert_eq!(&e.text[e.offset(b)..e.offset(b + 1)], "b");
        let c = text.find('c').unwrap();
        assert_eq!(&e.text[e.offset(c)..], "c");
    }

    #[test]
    fn tabs_newlines_and_crlf_are_kept() {
        let e = escape("a\tb\r\nc\n");
        assert!(matches!(e.text, Cow::Borrowed(_)));
        assert_eq!(escape("a\rb").text, "a\u{240d}b");
    }
}
