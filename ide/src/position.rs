//! Byte offsets <-> line/column positions (0-based line, column in UTF-16 code units, the
//! encoding LSP clients count in). The library's own [`LineCol`]: the server converts it to
//! and from `lsp_types::Position` field by field.
//!
//! Lines end at `\n`; the `\r` of a `\r\n` belongs to no column a client can address (a
//! position past the end of a line's text maps to the end of that text). Conversions never
//! fail: positions beyond the text clamp to its end, offsets are floored to a char
//! boundary, and a position inside a surrogate pair maps to the start of its character.

/// A position: 0-based line, and column in UTF-16 code units within that line.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, PartialOrd, Ord)]
pub struct LineCol {
    pub line: u32,
    /// UTF-16 code units from the start of the line.
    pub col: u32,
}

impl LineCol {
    pub fn new(line: u32, col: u32) -> Self {
        LineCol { line, col }
    }
}

/// `offset` clamped to `text` and floored to a char boundary.
pub fn floor_char_boundary(text: &str, offset: usize) -> usize {
    let mut offset = offset.min(text.len());
    while !text.is_char_boundary(offset) {
        offset -= 1;
    }
    offset
}

/// Line starts of a text, for conversions in both directions.
#[derive(Clone, Debug)]
pub struct LineIndex {
    /// Byte offset of the start of each line (the first is 0).
    starts: Vec<usize>,
}

impl LineIndex {
    pub fn new(text: &str) -> Self {
        let mut starts = vec![0];
        starts.extend(text.match_indices('\n').map(|(i, _)| i + 1));
        LineIndex { starts }
    }

    /// The text of line `line` without its line ending.
    fn line_text<'t>(&self, text: &'t str, line: usize) -> &'t str {
        let start = self.starts[line].min(text.len());
        let end = self
            .starts
            .get(line + 1)
            .map(|e| e - 1)
            .unwrap_or(text.len())
            .min(text.len());
        let s = &text[start..end.max(start)];
        s.strip_suffix('\r').unwrap_or(s)
    }

    /// The position of byte `offset` (clamped to the text and floored to a char boundary).
    pub fn position(&self, text: &str, offset: usize) -> LineCol {
        let offset = floor_char_boundary(text, offset);
        let line = self.starts.partition_point(|&s| s <= offset) - 1;
        let start = self.starts[line];
        let content = self.line_text(text, line);
        let upto = (offset - start).min(content.len());
        let col: usize = content[..upto].chars().map(char::len_utf16).sum();
        LineCol {
            line: line as u32,
            col: col as u32,
        }
    }

    /// The byte offset of `pos` (clamped as described in the module docs).
    pub fn offset(&self, text: &str, pos: LineCol) -> usize {
        let line = pos.line as usize;
        if line >= self.starts.len() {
            return text.len();
        }
        let start = self.starts[line];
        let content = self.line_text(text, line);
        let mut units = 0usize;
        for (i, c) in content.char_indices() {
            let next = units + c.len_utf16();
            if next > pos.col as usize {
                return start + i;
            }
            units = next;
        }
        start + content.len()
    }

    /// The positions of a byte range's ends.
    pub fn range(&self, text: &str, span: &std::ops::Range<usize>) -> (LineCol, LineCol) {
        (
            self.position(text, span.start),
            self.position(text, span.end),
        )
    }

    /// The position just past the end of the text.
    pub fn end(&self, text: &str) -> LineCol {
        self.position(text, text.len())
    }

    pub fn line_count(&self) -> usize {
        self.starts.len()
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use proptest::prelude::*;

    fn pos(line: u32, col: u32) -> LineCol {
        LineCol { line, col }
    }

    #[test]
    fn ascii_multibyte_and_astral_characters_count_in_utf16_units() {
        // é: 2 bytes, 1 UTF-16 unit; 😀: 4 bytes, 2 units.
        let text = "ab\né😀x\r\nlast";
        let ix = LineIndex::new(text);
        assert_eq!(ix.position(text, 0), pos(0, 0));
        assert_eq!(ix.position(text, 2), pos(0, 2));
        assert_eq!(ix.position(text, 3), pos(1, 0));
        assert_eq!(ix.position(text, 5), pos(1, 1)); // after é
        assert_eq!(ix.position(text, 9), pos(1, 3)); // after 😀
        assert_eq!(ix.position(text, 10), pos(1, 4)); // after x, at \r
        assert_eq!(ix.position(text, 11), pos(1, 4)); // the \n of \r\n
        assert_eq!(ix.position(text, 12), pos(2, 0));
        assert_eq!(ix.end(text), pos(2, 4));
        assert_eq!(ix.offset(text, pos(1, 1)), 5);
        assert_eq!(ix.offset(text, pos(1, 3)), 9);
        assert_eq!(
            ix.offset(text, pos(1, 2)),
            5,
            "inside the surrogate pair: start of 😀"
        );
        assert_eq!(
            ix.offset(text, pos(1, 99)),
            10,
            "past the line: end of its text"
        );
        assert_eq!(ix.offset(text, pos(9, 0)), text.len());
        assert_eq!(
            ix.position(text, 6),
            pos(1, 1),
            "inside 😀: floored to its start"
        );
    }

    #[test]
    fn an_empty_text_and_a_trailing_newline_have_positions() {
        let ix = LineIndex::new("");
        assert_eq!(ix.position("", 0), pos(0, 0));
        assert_eq!(ix.offset("", pos(3, 3)), 0);
        let t = "a\n";
        let ix = LineIndex::new(t);
        assert_eq!(ix.end(t), pos(1, 0));
        assert_eq!(ix.line_count(), 2);
    }

    proptest! {
        #[test]
        fn round_trips_on_every_char_boundary(text in "(\\PC|\n|\r\n|😀|é){0,40}") {
            let ix = LineIndex::new(&text);
            for (o, _) in text.char_indices().chain(std::iter::once((text.len(), ' '))) {
                let p = ix.position(&text, o);
                // `\r` of `\r\n` has no column of its own.
                let back = ix.offset(&text, p);
                if text[..o].ends_with('\r') && text[o..].starts_with('\n') {
                    prop_assert_eq!(back, o - 1);
                } else {
                    prop_assert_eq!(back, o);
                }
            }
        }

        #[test]
        fn any_position_maps_inside_on_a_boundary(text in "(\\PC|\n|😀){0,30}", line in 0u32..8, ch in 0u32..40) {
            let ix = LineIndex::new(&text);
            let o = ix.offset(&text, LineCol { line, col: ch });
            prop_assert!(o <= text.len() && text.is_char_boundary(o));
        }
    }
}
