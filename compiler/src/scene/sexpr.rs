//! A recovering s-expression reader with byte spans (the syntax layer of BDDL).
//!
//! `read` never fails: it returns every expression it understood plus diagnostics for an
//! unexpected `)` (`E0602`) and for a `(` that is never closed (`E0601`). `;` starts a
//! comment that runs to the end of the line.
//!
//! Nesting is capped at [`MAX_DEPTH`]: a list that would open deeper is reported once
//! (`E0611`) and skipped up to its matching `)`, so that no later walk over the tree (the
//! importer, `Drop`) can recurse deeply enough to overflow the stack. The reader itself
//! never recurses.
//!
//! Recovery: when a list whose head is one of `sync_heads` (BDDL's section keywords such as
//! `:init`) opens deeper than `sync_depth`, the lists still open above that depth are taken
//! to be missing their `)`: they are closed there and reported, so that one forgotten
//! parenthesis does not swallow every later section.

use crate::diag::{Code, Diagnostic, SourceId, Span};

/// An s-expression: an atom (any run of characters other than whitespace, `(`, `)`, `;`)
/// or a parenthesised list.
#[derive(Clone, Debug, PartialEq)]
pub enum SExpr {
    Atom {
        text: String,
        span: Span,
    },
    /// `span` runs from the `(` to the `)` (or to the end of what was read, if unclosed).
    List {
        items: Vec<SExpr>,
        span: Span,
    },
}

impl SExpr {
    pub fn span(&self) -> Span {
        match self {
            SExpr::Atom { span, .. } | SExpr::List { span, .. } => span.clone(),
        }
    }
    pub fn atom(&self) -> Option<&str> {
        match self {
            SExpr::Atom { text, .. } => Some(text),
            SExpr::List { .. } => None,
        }
    }
    pub fn list(&self) -> Option<&[SExpr]> {
        match self {
            SExpr::List { items, .. } => Some(items),
            SExpr::Atom { .. } => None,
        }
    }
    /// The head atom of a list (`:init` for `(:init ...)`).
    pub fn head(&self) -> Option<&str> {
        self.list().and_then(|l| l.first()).and_then(SExpr::atom)
    }
}

/// The deepest list nesting the reader keeps (LIBERO's task files nest 5 deep).
pub const MAX_DEPTH: usize = 128;

struct Open {
    start: usize,
    items: Vec<SExpr>,
}

/// Read all top-level expressions of `text`. `sync_heads` are the heads of section-level
/// lists (`:init`, ...): one opening at a depth above `sync_depth` closes the lists left
/// open above that depth there, so one forgotten `)` costs one diagnostic.
pub fn read(
    text: &str,
    source: SourceId,
    sync_heads: &[&str],
    sync_depth: usize,
) -> (Vec<SExpr>, Vec<Diagnostic>) {
    let mut r = Reader {
        text,
        source,
        sync_heads,
        sync_depth,
        stack: vec![Open {
            start: 0,
            items: Vec::new(),
        }],
        diags: Vec::new(),
    };
    let bytes = text.as_bytes();
    let mut i = 0;
    while i < bytes.len() {
        match bytes[i] {
            b'(' if r.stack.len() > MAX_DEPTH => i = r.skip_too_deep(i),
            b'(' => {
                r.open(i);
                i += 1;
            }
            b')' => {
                r.close_paren(i);
                i += 1;
            }
            b';' => {
                while i < bytes.len() && bytes[i] != b'\n' {
                    i += 1;
                }
            }
            c if c.is_ascii_whitespace() => i += 1,
            _ => {
                let end = atom_end(bytes, i);
                r.push(SExpr::Atom {
                    text: text[i..end].to_string(),
                    span: i..end,
                });
                i = end;
            }
        }
    }
    r.finish()
}

/// The state of one [`read`]: the lists open so far (the top level at the bottom).
struct Reader<'t> {
    text: &'t str,
    source: SourceId,
    sync_heads: &'t [&'t str],
    sync_depth: usize,
    stack: Vec<Open>,
    diags: Vec<Diagnostic>,
}

impl Reader<'_> {
    fn push(&mut self, e: SExpr) {
        self.stack
            .last_mut()
            .expect("the top level is never popped")
            .items
            .push(e);
    }

    /// Close the innermost open list at `end` (exclusive) and append it to its parent.
    fn close(&mut self, end: usize) {
        let open = self.stack.pop().expect("a list is open");
        self.push(SExpr::List {
            items: open.items,
            span: open.start..end,
        });
    }

    /// A `(` at `i`; a section-level head inside a list first closes what is left open.
    fn open(&mut self, i: usize) {
        let bytes = self.text.as_bytes();
        // Look ahead at the head atom for section-level resynchronisation.
        let head_start = skip_ws(bytes, i + 1);
        let head_end = atom_end(bytes, head_start);
        let head = &self.text[head_start..head_end];
        if self.stack.len() > self.sync_depth
            && self.sync_heads.iter().any(|h| h.eq_ignore_ascii_case(head))
        {
            self.resync(i, head, head_end);
        }
        self.stack.push(Open {
            start: i,
            items: Vec::new(),
        });
    }

    /// `E0601` for the lists open above the sync depth, closed at the last non-space byte
    /// before the section head's `(` at `i`.
    fn resync(&mut self, i: usize, head: &str, head_end: usize) {
        let source = self.source;
        let outer = &self.stack[self.sync_depth];
        let innermost = self.stack.last().expect("non-empty");
        let mut d = Diagnostic::new(
            Code::BddlUnclosedParen,
            format!("`{head}` starts before the list above it is closed"),
        )
        .at(
            source,
            outer.start..outer.start + 1,
            "this `(` is never closed",
        )
        .with_help("add the missing `)`");
        if self.stack.len() - 1 > self.sync_depth {
            d = d.with_label(
                source,
                innermost.start..innermost.start + 1,
                "the innermost list still open here",
            );
        }
        d = d.with_label(source, i..head_end, "this section begins inside it");
        self.diags.push(d);
        let end = trim_back(self.text.as_bytes(), i);
        while self.stack.len() > self.sync_depth {
            self.close(end);
        }
    }

    /// `E0611` for the list opening at `i`, one level deeper than [`MAX_DEPTH`]: it is
    /// skipped (comments respected) up to its matching `)` or the end of the text; returns
    /// the index after what was skipped.
    fn skip_too_deep(&mut self, i: usize) -> usize {
        let bytes = self.text.as_bytes();
        let mut depth = 0usize;
        let mut j = i;
        while j < bytes.len() {
            match bytes[j] {
                b'(' => depth += 1,
                b')' => {
                    depth -= 1;
                    if depth == 0 {
                        j += 1;
                        break;
                    }
                }
                b';' => {
                    while j < bytes.len() && bytes[j] != b'\n' {
                        j += 1;
                    }
                    continue;
                }
                _ => {}
            }
            j += 1;
        }
        self.diags.push(
            Diagnostic::new(
                Code::BddlNestingTooDeep,
                format!("lists are nested more than {MAX_DEPTH} deep"),
            )
            .at(
                self.source,
                i..i + 1,
                "this list is too deep and was skipped",
            )
            .with_note("BDDL task files nest a few levels deep; deeper nesting is not read"),
        );
        j
    }

    /// A `)` at `i`: closes the innermost list, or is `E0602` at the top level.
    fn close_paren(&mut self, i: usize) {
        if self.stack.len() == 1 {
            self.diags.push(
                Diagnostic::new(Code::BddlUnexpectedParen, "unexpected `)`")
                    .at(self.source, i..i + 1, "no `(` is open here")
                    .with_help("remove it, or add the `(` it was meant to close"),
            );
        } else {
            self.close(i + 1);
        }
    }

    /// The top-level expressions, after closing (with one `E0601`) what is still open at
    /// the end of the text.
    fn finish(mut self) -> (Vec<SExpr>, Vec<Diagnostic>) {
        let source = self.source;
        let end = trim_back(self.text.as_bytes(), self.text.len());
        if self.stack.len() > 1 {
            let outer = self.stack[1].start;
            let inner = self.stack.last().expect("non-empty").start;
            let n = self.stack.len() - 1;
            let mut d = Diagnostic::new(
                Code::BddlUnclosedParen,
                if n == 1 {
                    "a `(` is never closed".to_string()
                } else {
                    format!("{n} `(` are never closed")
                },
            )
            .at(source, outer..outer + 1, "this `(` has no matching `)`")
            .with_help(format!("add {} `)` at the end", n));
            if inner != outer {
                d = d.with_label(source, inner..inner + 1, "the innermost list still open");
            }
            self.diags.push(d);
            while self.stack.len() > 1 {
                self.close(end);
            }
        }
        let top = self.stack.pop().expect("top level");
        (top.items, self.diags)
    }
}

fn skip_ws(bytes: &[u8], mut i: usize) -> usize {
    while i < bytes.len() && bytes[i].is_ascii_whitespace() {
        i += 1;
    }
    i
}

/// End of an atom starting at `i`. Atoms end at ASCII whitespace, parentheses or `;`, so
/// the end is always a char boundary (multi-byte characters are kept inside atoms).
fn atom_end(bytes: &[u8], mut i: usize) -> usize {
    while i < bytes.len()
        && !matches!(bytes[i], b'(' | b')' | b';')
        && !bytes[i].is_ascii_whitespace()
    {
        i += 1;
    }
    i
}

fn trim_back(bytes: &[u8], mut end: usize) -> usize {
    while end > 0 && bytes[end - 1].is_ascii_whitespace() {
        end -= 1;
    }
    end
}

#[cfg(test)]
mod tests {
    use super::*;

    fn rd(s: &str) -> (Vec<SExpr>, Vec<Diagnostic>) {
        read(s, SourceId(0), &[":init", ":goal"], 2)
    }

    #[test]
    fn spans_cover_lists_and_atoms() {
        let (e, d) = rd("(a (b c) ; comment\n d)");
        assert!(d.is_empty());
        assert_eq!(e.len(), 1);
        assert_eq!(e[0].span(), 0..22);
        let l = e[0].list().unwrap();
        assert_eq!(l[1].span(), 3..8);
        assert_eq!(l[2].atom(), Some("d"));
    }

    #[test]
    fn stray_close_is_reported_and_skipped() {
        let (e, d) = rd("(a)) (b)");
        assert_eq!(e.len(), 2);
        assert_eq!(d.len(), 1);
        assert_eq!(d[0].code, Code::BddlUnexpectedParen);
        assert_eq!(d[0].primary.as_ref().unwrap().span, 3..4);
    }

    #[test]
    fn unclosed_section_resynchronises() {
        let (e, d) = rd("(define (:init (On a b) (:goal (On a b)))");
        assert_eq!(d.len(), 1, "{d:?}");
        assert_eq!(d[0].code, Code::BddlUnclosedParen);
        assert_eq!(d[0].primary.as_ref().unwrap().span, 8..9);
        let define = e[0].list().unwrap();
        assert_eq!(define.len(), 3, "{define:?}");
        assert_eq!(define[2].head(), Some(":goal"));
    }

    #[test]
    fn unclosed_at_eof() {
        let (e, d) = rd("(a (b");
        assert_eq!(e.len(), 1);
        assert_eq!(d.len(), 1);
        assert_eq!(d[0].secondary.len(), 1);
    }

    #[test]
    fn nesting_deeper_than_the_limit_is_reported_once_and_skipped() {
        let deep = 200_000;
        let text = format!("(a {}{} b)", "(".repeat(deep), ")".repeat(deep));
        let (e, d) = rd(&text);
        assert_eq!(d.len(), 1, "{d:?}");
        assert_eq!(d[0].code, Code::BddlNestingTooDeep);
        let mut depth = 0;
        let mut cur = &e[0];
        while let Some(items) = cur.list() {
            depth += 1;
            match items.iter().find(|x| x.list().is_some()) {
                Some(next) => cur = next,
                None => break,
            }
        }
        assert_eq!(depth, MAX_DEPTH);
        assert_eq!(e[0].list().unwrap().last().unwrap().atom(), Some("b"));
    }

    #[test]
    fn an_unclosed_deep_list_still_reports_the_outer_parenthesis() {
        let text = "(".repeat(MAX_DEPTH + 50);
        let (_, d) = rd(&text);
        let codes: Vec<Code> = d.iter().map(|d| d.code).collect();
        assert_eq!(codes, [Code::BddlNestingTooDeep, Code::BddlUnclosedParen]);
    }

    #[test]
    fn multibyte_atoms_keep_char_boundaries() {
        let text = "(café ü)";
        let (e, _) = rd(text);
        for it in e[0].list().unwrap() {
            let s = it.span();
            assert!(text.is_char_boundary(s.start) && text.is_char_boundary(s.end));
        }
    }
}
