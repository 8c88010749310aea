//! The statement tree of a `.nsv` file (layer 1 of grammar/nsv.md): what the recovering
//! parser understood, with a byte span on every node, doc comments attached to the
//! statement they precede, and every comment kept as trivia for the formatter.
//!
//! Invariants: spans lie inside the parsed text on char boundaries; statements, terms and
//! comments are in source order; `File::comments` holds every comment and doc comment of
//! the file exactly once (doc comments are also copied into the statement they document).

use crate::diag::Span;
use std::fmt::Write as _;

/// A parsed file.
#[derive(Clone, Debug, PartialEq, Default)]
pub struct File {
    pub statements: Vec<Statement>,
    /// Every comment and doc comment, in source order.
    pub comments: Vec<Comment>,
}

#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum CommentKind {
    /// `// ...`
    Line,
    /// `/// ...`
    Doc,
}

/// A comment as written (`text` includes the slashes, not the newline).
#[derive(Clone, Debug, PartialEq)]
pub struct Comment {
    pub kind: CommentKind,
    pub text: String,
    pub span: Span,
}

/// A doc comment line attached to a statement: the text after `///` (one leading space
/// removed).
#[derive(Clone, Debug, PartialEq)]
pub struct Doc {
    pub text: String,
    pub span: Span,
}

/// A name with its span.
#[derive(Clone, Debug, PartialEq)]
pub struct Ident {
    pub name: String,
    pub span: Span,
}

/// `{doc} head {term} [block]`.
#[derive(Clone, Debug, PartialEq)]
pub struct Statement {
    pub docs: Vec<Doc>,
    pub head: Ident,
    pub terms: Vec<Term>,
    pub block: Option<Block>,
    /// From the head to the end of the last term or of the block (docs excluded).
    pub span: Span,
}

impl Statement {
    /// The doc comment as one string (lines joined by `\n`), if any.
    pub fn doc(&self) -> Option<String> {
        if self.docs.is_empty() {
            None
        } else {
            Some(
                self.docs
                    .iter()
                    .map(|d| d.text.as_str())
                    .collect::<Vec<_>>()
                    .join("\n"),
            )
        }
    }
    /// The statements of the block (empty if there is none).
    pub fn children(&self) -> &[Statement] {
        self.block
            .as_ref()
            .map(|b| b.statements.as_slice())
            .unwrap_or(&[])
    }
    /// Span of the terms only (head excluded), or an empty span right after the head.
    pub fn terms_span(&self) -> Span {
        match (self.terms.first(), self.terms.last()) {
            (Some(a), Some(b)) => a.span.start..b.span.end,
            _ => self.head.span.end..self.head.span.end,
        }
    }
}

/// `{ statement... }`.
#[derive(Clone, Debug, PartialEq)]
pub struct Block {
    pub statements: Vec<Statement>,
    /// From `{` to `}` inclusive (to the end of the file if `closed` is false).
    pub span: Span,
    pub closed: bool,
}

#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Punct {
    Colon,
    Comma,
    Eq,
    Bang,
    Pipe,
    Star,
    Arrow,
}

impl Punct {
    pub fn as_str(self) -> &'static str {
        match self {
            Punct::Colon => ":",
            Punct::Comma => ",",
            Punct::Eq => "=",
            Punct::Bang => "!",
            Punct::Pipe => "|",
            Punct::Star => "*",
            Punct::Arrow => "->",
        }
    }
}

#[derive(Clone, Debug, PartialEq)]
pub enum TermKind {
    Ident(String),
    /// A string literal: its value with escapes resolved.
    Str(String),
    /// A number as written.
    Number(String),
    /// `name(args)`, no space before `(`.
    Call {
        name: Ident,
        args: Vec<Term>,
        closed: bool,
    },
    /// `(terms)`.
    Group {
        terms: Vec<Term>,
        closed: bool,
    },
    Punct(Punct),
}

#[derive(Clone, Debug, PartialEq)]
pub struct Term {
    pub kind: TermKind,
    pub span: Span,
}

impl Term {
    pub fn ident(&self) -> Option<&str> {
        match &self.kind {
            TermKind::Ident(s) => Some(s),
            _ => None,
        }
    }
    pub fn string(&self) -> Option<&str> {
        match &self.kind {
            TermKind::Str(s) => Some(s),
            _ => None,
        }
    }
    pub fn number(&self) -> Option<&str> {
        match &self.kind {
            TermKind::Number(s) => Some(s),
            _ => None,
        }
    }
    pub fn is_punct(&self, p: Punct) -> bool {
        matches!(self.kind, TermKind::Punct(q) if q == p)
    }
    /// How the term is named in messages.
    pub fn describe(&self) -> String {
        match &self.kind {
            TermKind::Ident(s) => format!("`{s}`"),
            TermKind::Str(_) => "a string".into(),
            TermKind::Number(n) => format!("the number `{n}`"),
            TermKind::Call { name, .. } => format!("`{}(...)`", name.name),
            TermKind::Group { .. } => "a parenthesised group".into(),
            TermKind::Punct(p) => format!("`{}`", p.as_str()),
        }
    }
}

/// Split terms at top-level commas (a trailing comma gives no empty item; two commas in a
/// row give an empty item, which callers report).
pub fn split_commas(terms: &[Term]) -> Vec<&[Term]> {
    let mut out = Vec::new();
    let mut start = 0;
    for (i, t) in terms.iter().enumerate() {
        if t.is_punct(Punct::Comma) {
            out.push(&terms[start..i]);
            start = i + 1;
        }
    }
    if start < terms.len() {
        out.push(&terms[start..]);
    }
    out
}

/// Span covering a non-empty run of terms.
pub fn span_of(terms: &[Term]) -> Option<Span> {
    Some(terms.first()?.span.start..terms.last()?.span.end)
}

impl File {
    /// A span-free rendering of the tree, one statement per line, nested blocks indented:
    /// what snapshot tests show and what "same statements" means.
    pub fn dump(&self) -> String {
        let mut out = String::new();
        for s in &self.statements {
            dump_statement(s, 0, &mut out);
        }
        out
    }
}

fn dump_statement(s: &Statement, indent: usize, out: &mut String) {
    let pad = "  ".repeat(indent);
    for d in &s.docs {
        let _ = writeln!(out, "{pad}/// {}", d.text);
    }
    let _ = write!(out, "{pad}{}", s.head.name);
    for t in &s.terms {
        out.push(' ');
        dump_term(t, out);
    }
    match &s.block {
        None => out.push('\n'),
        Some(b) => {
            out.push_str(if b.closed { " {\n" } else { " {?\n" });
            for c in &b.statements {
                dump_statement(c, indent + 1, out);
            }
            let _ = writeln!(out, "{pad}}}");
        }
    }
}

fn dump_term(t: &Term, out: &mut String) {
    match &t.kind {
        TermKind::Ident(s) => out.push_str(s),
        TermKind::Str(s) => out.push_str(&super::lexer::escape(s)),
        TermKind::Number(n) => out.push_str(n),
        TermKind::Punct(p) => out.push_str(p.as_str()),
        TermKind::Call { name, args, closed } => {
            out.push_str(&name.name);
            out.push('(');
            dump_terms(args, out);
            out.push_str(if *closed { ")" } else { "?" });
        }
        TermKind::Group { terms, closed } => {
            out.push_str("#(");
            dump_terms(terms, out);
            out.push_str(if *closed { ")" } else { "?" });
        }
    }
}

fn dump_terms(ts: &[Term], out: &mut String) {
    for (i, t) in ts.iter().enumerate() {
        if i > 0 {
            out.push(' ');
        }
        dump_term(t, out);
    }
}
