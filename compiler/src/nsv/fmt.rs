//! The canonical `.nsv` formatter.
//!
//! Rules: one statement per line (`;` separators become line breaks); blocks indented by
//! two spaces, `{` at the end of the statement's line, `}` on its own line (an empty block
//! is `{}`); no space before `:`, `,` and `)`, none after `(` and `!`, one after `:` and
//! `,`, one on each side of `=`, `|`, `->` and `*`; a call keeps its `(` against the name.
//! Line breaks the author made inside a statement (where the language allows one) are
//! kept, with the continuation indented four spaces past the statement (a `)` that starts
//! a line goes back to the statement's column). Every comment and doc comment is kept
//! where it was (own line or end of line), trailing white space removed; runs of blank
//! lines between statements or comments become one blank line, and blank lines at the start
//! or end of a block go. Strings are written exactly as in the source (escapes kept).
//! The result ends with one newline (an empty file stays empty).
//!
//! [`format`] refuses a file with syntax errors (it returns them), so it never changes
//! the meaning of a file: `parse(format(x))` has the same statements as `parse(x)`, and
//! `format(format(x)) == format(x)`.

use super::parser::parse;
use super::syntax::{Block, Comment, File, Punct, Statement, Term, TermKind};
use crate::diag::{has_errors, Diagnostic, SourceId, Span};

/// Format `text`. `Err` holds the diagnostics of the parse (at least one error) when the
/// file has syntax errors; their source id is `SourceId(0)`.
pub fn format(text: &str) -> Result<String, Vec<Diagnostic>> {
    format_with(text, SourceId(0))
}

/// [`format`], with diagnostics pointing at `source`.
pub fn format_with(text: &str, source: SourceId) -> Result<String, Vec<Diagnostic>> {
    let (file, diags) = parse(text, source);
    if has_errors(&diags) {
        return Err(diags);
    }
    Ok(format_file(text, &file))
}

/// Format an already parsed file that has no syntax errors (`file` must come from
/// parsing `text`).
pub fn format_file(text: &str, file: &File) -> String {
    let mut f = Fmt {
        text,
        comments: &file.comments,
        ci: 0,
        out: String::new(),
        last_end: 0,
    };
    f.items(&file.statements, 0, text.len());
    while f.out.ends_with('\n') {
        f.out.pop();
    }
    if !f.out.is_empty() {
        f.out.push('\n');
    }
    f.out
}

#[derive(Clone, Copy, Debug, PartialEq, Eq)]
enum Kind {
    Word,
    CallOpen,
    GroupOpen,
    Close,
    Punct(Punct),
}

struct Atom<'a> {
    text: &'a str,
    kind: Kind,
    span: Span,
}

struct Fmt<'a> {
    text: &'a str,
    comments: &'a [Comment],
    /// The next comment to write.
    ci: usize,
    out: String,
    /// End of the last source item written (token or comment).
    last_end: usize,
}

fn indent(level: usize) -> String {
    "  ".repeat(level)
}

impl<'a> Fmt<'a> {
    fn gap(&self, from: usize, to: usize) -> &'a str {
        if from <= to && to <= self.text.len() {
            &self.text[from..to]
        } else {
            ""
        }
    }
    fn newline(&mut self) {
        while self.out.ends_with(' ') {
            self.out.pop();
        }
        self.out.push('\n');
    }

    /// The statements of a block (or of the file) at `level`, and the comments up to
    /// `end` (the block's `}` or the end of the file).
    fn items(&mut self, stmts: &[Statement], level: usize, end: usize) {
        let mut first = true;
        for s in stmts {
            self.own_line_comments(s.span.start, level, &mut first);
            self.separate(first, s.span.start);
            self.statement(s, level);
            first = false;
        }
        self.own_line_comments(end, level, &mut first);
    }

    /// A blank line before an item if the source had one (never first in a block).
    fn separate(&mut self, first: bool, start: usize) {
        if !first && self.gap(self.last_end, start).matches('\n').count() >= 2 {
            self.out.push('\n');
        }
    }

    /// Comments before `pos`, each on its own line at `level`.
    fn own_line_comments(&mut self, pos: usize, level: usize, first: &mut bool) {
        while let Some(c) = self.comments.get(self.ci) {
            if c.span.start >= pos {
                break;
            }
            self.separate(*first, c.span.start);
            self.out.push_str(&indent(level));
            self.out.push_str(&c.text);
            self.newline();
            self.last_end = c.span.end;
            self.ci += 1;
            *first = false;
        }
    }

    /// A comment on the same line right after `self.last_end` (only blanks and `;` in
    /// between), written at the end of the current line.
    fn trailing_comment(&mut self) {
        if let Some(c) = self.comments.get(self.ci) {
            let gap = self.gap(self.last_end, c.span.start);
            if c.span.start >= self.last_end
                && gap
                    .chars()
                    .all(|ch| ch == ' ' || ch == '\t' || ch == ';' || ch == '\r')
            {
                self.out.push(' ');
                self.out.push_str(&c.text);
                self.last_end = c.span.end;
                self.ci += 1;
            }
        }
    }

    fn statement(&mut self, s: &Statement, level: usize) {
        self.out.push_str(&indent(level));
        let mut atoms = vec![Atom {
            text: &s.head.name,
            kind: Kind::Word,
            span: s.head.span.clone(),
        }];
        for t in &s.terms {
            self.flatten(t, &mut atoms);
        }
        let cont = indent(level) + "    ";
        for (i, a) in atoms.iter().enumerate() {
            if i > 0 {
                let prev = &atoms[i - 1];
                let mut broke = false;
                // Comments between the two tokens (only where a line may break).
                while let Some(c) = self.comments.get(self.ci) {
                    if c.span.start >= a.span.start {
                        break;
                    }
                    if self.gap(self.last_end, c.span.start).contains('\n') {
                        self.newline();
                        self.out.push_str(&cont);
                    } else {
                        self.out.push(' ');
                    }
                    self.out.push_str(&c.text);
                    self.last_end = c.span.end;
                    self.ci += 1;
                    broke = true;
                }
                if broke || self.gap(self.last_end, a.span.start).contains('\n') {
                    self.newline();
                    if a.kind == Kind::Close {
                        self.out.push_str(&indent(level));
                    } else {
                        self.out.push_str(&cont);
                    }
                } else if space_between(prev.kind, a.kind) {
                    self.out.push(' ');
                }
            }
            self.out.push_str(a.text);
            self.last_end = a.span.end;
        }
        if let Some(b) = &s.block {
            self.block(b, level);
        }
        self.trailing_comment();
        self.newline();
    }

    fn block(&mut self, b: &Block, level: usize) {
        let close = b.span.end.saturating_sub(1);
        let has_comments = self
            .comments
            .get(self.ci)
            .is_some_and(|c| c.span.start < close);
        if b.statements.is_empty() && !has_comments {
            self.out.push_str(" {}");
            self.last_end = b.span.end;
            return;
        }
        self.out.push_str(" {");
        self.last_end = b.span.start + 1;
        self.trailing_comment();
        self.newline();
        self.items(&b.statements, level + 1, close);
        self.out.push_str(&indent(level));
        self.out.push('}');
        self.last_end = b.span.end;
    }

    fn flatten(&self, t: &'a Term, out: &mut Vec<Atom<'a>>) {
        match &t.kind {
            TermKind::Ident(_) | TermKind::Number(_) | TermKind::Str(_) => out.push(Atom {
                text: &self.text[t.span.clone()],
                kind: Kind::Word,
                span: t.span.clone(),
            }),
            TermKind::Punct(p) => out.push(Atom {
                text: p.as_str(),
                kind: Kind::Punct(*p),
                span: t.span.clone(),
            }),
            TermKind::Call { name, args, closed } => {
                out.push(Atom {
                    text: &name.name,
                    kind: Kind::Word,
                    span: name.span.clone(),
                });
                let open = name.span.end..name.span.end + 1;
                out.push(Atom {
                    text: "(",
                    kind: Kind::CallOpen,
                    span: open,
                });
                for a in args {
                    self.flatten(a, out);
                }
                if *closed {
                    out.push(Atom {
                        text: ")",
                        kind: Kind::Close,
                        span: t.span.end - 1..t.span.end,
                    });
                }
            }
            TermKind::Group { terms, closed } => {
                out.push(Atom {
                    text: "(",
                    kind: Kind::GroupOpen,
                    span: t.span.start..t.span.start + 1,
                });
                for a in terms {
                    self.flatten(a, out);
                }
                if *closed {
                    out.push(Atom {
                        text: ")",
                        kind: Kind::Close,
                        span: t.span.end - 1..t.span.end,
                    });
                }
            }
        }
    }
}

fn space_between(prev: Kind, next: Kind) -> bool {
    !matches!(
        (prev, next),
        (
            _,
            Kind::Close | Kind::CallOpen | Kind::Punct(Punct::Colon | Punct::Comma)
        ) | (
            Kind::CallOpen | Kind::GroupOpen | Kind::Punct(Punct::Bang),
            _
        )
    )
}

#[cfg(test)]
mod tests {
    use super::*;

    fn fmt(s: &str) -> String {
        let out = format(s).unwrap_or_else(|d| panic!("{d:#?}"));
        assert_eq!(format(&out).unwrap(), out, "not idempotent");
        out
    }

    #[test]
    fn canonical_spacing() {
        assert_eq!(
            fmt("type  Graspable :Thing ,Pushable"),
            "type Graspable: Thing, Pushable\n"
        );
        assert_eq!(
            fmt("primitive p( o :A|B ,k:keyword( x,y ) ){pre ! H( o ) when o:A hint \"x\"}"),
            "primitive p(o: A | B, k: keyword(x, y)) {\n  pre !H(o) when o: A hint \"x\"\n}\n"
        );
        // `ranges(` is a call, `ranges (` a name and a group: the formatter keeps the difference.
        assert_eq!(
            fmt("region r on t ranges(1,2,3,4)  yaw ( 0 , 1 )"),
            "region r on t ranges(1, 2, 3, 4) yaw (0, 1)\n"
        );
        assert_eq!(
            fmt("verb  v=\"a\" ,\"b\"\nframe f=v a->b * c"),
            "verb v = \"a\", \"b\"\nframe f = v a -> b * c\n"
        );
    }

    #[test]
    fn statements_blocks_and_blank_lines() {
        let src = "\n\n// head\n\n\n\ntype A; type B\n\n\nscene s {\n\n  object o: c\n\n\n\n  init On(o, o)\n\n}\nplan p {  }\n";
        assert_eq!(
            fmt(src),
            "// head\n\ntype A\ntype B\n\nscene s {\n  object o: c\n\n  init On(o, o)\n}\nplan p {}\n"
        );
    }

    #[test]
    fn comments_stay_where_they_were() {
        let src = concat!(
            "/// Doc.\n",
            "type A // trailing\n",
            "scene s { // after brace\n",
            "    // inside\n",
            "  object o: c; // after semicolon\n",
            "      // before close\n",
            "} // after close\n",
            "filler \"a\", // in continuation\n",
            "   // own line in continuation\n",
            "  \"b\"\n",
            "// end\n",
        );
        assert_eq!(
            fmt(src),
            concat!(
                "/// Doc.\n",
                "type A // trailing\n",
                "scene s { // after brace\n",
                "  // inside\n",
                "  object o: c // after semicolon\n",
                "  // before close\n",
                "} // after close\n",
                "filler \"a\", // in continuation\n",
                "    // own line in continuation\n",
                "    \"b\"\n",
                "// end\n",
            )
        );
    }

    #[test]
    fn line_breaks_inside_statements_are_kept() {
        let src = "primitive place_rel(object: Graspable, relation: keyword(left_of, right_of),\n          reference: Thing\n) {\n  alias target = support\n}\n";
        assert_eq!(
            fmt(src),
            "primitive place_rel(object: Graspable, relation: keyword(left_of, right_of),\n    reference: Thing\n) {\n  alias target = support\n}\n"
        );
    }

    #[test]
    fn strings_keep_their_escapes() {
        assert_eq!(
            fmt("noun \"a \\\"b\\\" \\\\ é\""),
            "noun \"a \\\"b\\\" \\\\ é\"\n"
        );
    }

    #[test]
    fn refuses_syntax_errors_and_keeps_warnings() {
        let err = format("type A: (Thing\n").unwrap_err();
        assert!(err.iter().any(|d| d.is_error()));
        assert_eq!(fmt("type A\n/// dangling\n"), "type A\n/// dangling\n");
        assert_eq!(fmt(""), "");
        assert_eq!(fmt("\n\n  \n"), "");
        assert_eq!(fmt("// only\r\n"), "// only\n");
    }
}
