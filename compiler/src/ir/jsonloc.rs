//! Byte spans of the values of a JSON text, addressed by JSON pointer, so that schema and
//! semantic errors in a plan file point at the offending value. serde_json gives no spans;
//! this scanner runs only over text serde_json already accepted.

use std::collections::BTreeMap;
use std::ops::Range;

/// Spans of every value (and of every object key, under `<pointer>#key`).
#[derive(Debug, Default)]
pub struct SpanMap {
    spans: BTreeMap<String, Range<usize>>,
}

impl SpanMap {
    /// Scan `text` (valid JSON). Returns an empty map if the text is not valid JSON.
    pub fn new(text: &str) -> SpanMap {
        let mut s = Scanner {
            b: text.as_bytes(),
            i: 0,
            map: SpanMap::default(),
        };
        s.ws();
        if s.value(String::new()).is_none() {
            return SpanMap::default();
        }
        s.map
    }
    /// The span of the value at `pointer` (`""` is the whole document), or of its nearest
    /// ancestor that has one.
    pub fn span(&self, pointer: &str) -> Option<Range<usize>> {
        let mut p = pointer.to_string();
        loop {
            if let Some(s) = self.spans.get(&p) {
                return Some(s.clone());
            }
            match p.rfind('/') {
                Some(i) => p.truncate(i),
                None => return None,
            }
        }
    }
    /// The span of the key of the member at `pointer`.
    pub fn key_span(&self, pointer: &str) -> Option<Range<usize>> {
        self.spans.get(&format!("{pointer}#key")).cloned()
    }
}

struct Scanner<'a> {
    b: &'a [u8],
    i: usize,
    map: SpanMap,
}

fn escape(seg: &str) -> String {
    seg.replace('~', "~0").replace('/', "~1")
}

impl Scanner<'_> {
    fn ws(&mut self) {
        while self.i < self.b.len() && matches!(self.b[self.i], b' ' | b'\t' | b'\n' | b'\r') {
            self.i += 1;
        }
    }
    fn value(&mut self, ptr: String) -> Option<()> {
        let start = self.i;
        match *self.b.get(self.i)? {
            b'{' => {
                self.i += 1;
                self.ws();
                if self.b.get(self.i) == Some(&b'}') {
                    self.i += 1;
                } else {
                    loop {
                        self.ws();
                        let ks = self.i;
                        let key = self.string()?;
                        let child = format!("{ptr}/{}", escape(&key));
                        self.map.spans.insert(format!("{child}#key"), ks..self.i);
                        self.ws();
                        (self.b.get(self.i) == Some(&b':')).then_some(())?;
                        self.i += 1;
                        self.ws();
                        self.value(child)?;
                        self.ws();
                        match self.b.get(self.i)? {
                            b',' => self.i += 1,
                            b'}' => {
                                self.i += 1;
                                break;
                            }
                            _ => return None,
                        }
                    }
                }
            }
            b'[' => {
                self.i += 1;
                self.ws();
                if self.b.get(self.i) == Some(&b']') {
                    self.i += 1;
                } else {
                    let mut n = 0;
                    loop {
                        self.ws();
                        self.value(format!("{ptr}/{n}"))?;
                        n += 1;
                        self.ws();
                        match self.b.get(self.i)? {
                            b',' => self.i += 1,
                            b']' => {
                                self.i += 1;
                                break;
                            }
                            _ => return None,
                        }
                    }
                }
            }
            b'"' => {
                self.string()?;
            }
            _ => {
                while self.i < self.b.len()
                    && !matches!(
                        self.b[self.i],
                        b',' | b']' | b'}' | b' ' | b'\t' | b'\n' | b'\r'
                    )
                {
                    self.i += 1;
                }
                (self.i > start).then_some(())?;
            }
        }
        self.map.spans.insert(ptr, start..self.i);
        Some(())
    }
    /// A string token; returns its decoded value (via serde_json for escapes).
    fn string(&mut self) -> Option<String> {
        (self.b.get(self.i) == Some(&b'"')).then_some(())?;
        let start = self.i;
        self.i += 1;
        while self.i < self.b.len() {
            match self.b[self.i] {
                b'\\' => self.i += 2,
                b'"' => {
                    self.i += 1;
                    let raw = std::str::from_utf8(&self.b[start..self.i]).ok()?;
                    return serde_json::from_str(raw).ok();
                }
                _ => self.i += 1,
            }
        }
        None
    }
}

/// Byte offset of a 1-based (line, column) position as serde_json reports it.
pub fn offset_of(text: &str, line: usize, column: usize) -> usize {
    let mut off = 0;
    for (i, l) in text.split_inclusive('\n').enumerate() {
        if i + 1 == line {
            let mut o = off + column.saturating_sub(1).min(l.len());
            while o > 0 && !text.is_char_boundary(o) {
                o -= 1;
            }
            return o.min(text.len());
        }
        off += l.len();
    }
    text.len()
}

#[cfg(test)]
mod tests {
    use super::*;
    #[test]
    fn pointers_map_to_spans() {
        let text =
            r#"[ {"op": "pick", "args": {"object": "white_mug"}}, {"op":"place_on","args":{}} ]"#;
        let m = SpanMap::new(text);
        let s = m.span("/0/args/object").unwrap();
        assert_eq!(&text[s], "\"white_mug\"");
        assert_eq!(&text[m.span("/1/op").unwrap()], "\"place_on\"");
        assert_eq!(&text[m.key_span("/0/args").unwrap()], "\"args\"");
        assert_eq!(&text[m.span("/1/args/missing").unwrap()], "{}");
        assert_eq!(m.span("").unwrap(), 0..text.len());
    }
    #[test]
    fn line_columns_become_offsets() {
        let t = "ab\ncdé\nf";
        assert_eq!(offset_of(t, 2, 2), 4);
        assert_eq!(offset_of(t, 9, 1), t.len());
    }
}
