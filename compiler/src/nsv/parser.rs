//! The recovering recursive-descent parser of the uniform statement syntax
//! (grammar/nsv.md §1).
//!
//! It never fails and never panics: it returns every statement it understood plus one
//! diagnostic per problem (`E07xx`), resynchronising at the end of the line or at a brace.
//! Nesting deeper than [`MAX_DEPTH`] is reported instead of recursing, so hostile input
//! cannot exhaust the stack.

use super::lexer::{lex, unescape, Token, TokenKind};
use super::syntax::*;
use crate::diag::{Code, Diagnostic, SourceId, Span};

/// The deepest nesting of `( )` and `{ }` the parser follows.
pub const MAX_DEPTH: usize = 128;

/// Parse `text` (registered as `source`) into a statement tree and its syntax diagnostics.
pub fn parse(text: &str, source: SourceId) -> (File, Vec<Diagnostic>) {
    let tokens = lex(text);
    let mut p = Parser {
        text,
        source,
        tokens,
        pos: 0,
        comments: Vec::new(),
        diags: Vec::new(),
        last: None,
        depth: 0,
    };
    let statements = p.items(false);
    let file = File {
        statements,
        comments: p.comments,
    };
    (file, p.diags)
}

struct Parser<'a> {
    text: &'a str,
    source: SourceId,
    tokens: Vec<Token>,
    pos: usize,
    comments: Vec<Comment>,
    diags: Vec<Diagnostic>,
    /// The last significant token consumed inside the current statement.
    last: Option<TokenKind>,
    depth: usize,
}

fn continues(kind: Option<TokenKind>) -> bool {
    matches!(
        kind,
        Some(TokenKind::Comma | TokenKind::Eq | TokenKind::Pipe | TokenKind::Arrow)
    )
}

impl<'a> Parser<'a> {
    fn kind(&self) -> Option<TokenKind> {
        self.tokens.get(self.pos).map(|t| t.kind)
    }
    fn span(&self) -> Span {
        match self.tokens.get(self.pos) {
            Some(t) => t.span.clone(),
            None => self.text.len()..self.text.len(),
        }
    }
    fn slice(&self, span: &Span) -> &'a str {
        &self.text[span.clone()]
    }
    fn bump(&mut self) -> Token {
        let t = self.tokens[self.pos].clone();
        self.pos += 1;
        t
    }
    fn error(
        &mut self,
        code: Code,
        msg: impl Into<String>,
        span: Span,
        label: impl Into<String>,
    ) -> &mut Diagnostic {
        self.diags
            .push(Diagnostic::new(code, msg).at(self.source, span, label));
        self.diags.last_mut().expect("just pushed")
    }
    /// Record the comment at the cursor and advance. Returns it.
    fn take_comment(&mut self) -> Comment {
        let t = self.bump();
        let text = self.slice(&t.span).trim_end().to_string();
        let kind = if t.kind == TokenKind::DocComment {
            CommentKind::Doc
        } else {
            CommentKind::Line
        };
        let c = Comment {
            kind,
            text,
            span: t.span,
        };
        self.comments.push(c.clone());
        c
    }
    /// Skip comments (recording them) and return the kind of the next token.
    fn skip_trivia(&mut self) -> Option<TokenKind> {
        while let Some(k) = self.kind() {
            if k.is_trivia() {
                self.take_comment();
            } else {
                break;
            }
        }
        self.kind()
    }
    /// The kind of the first token after the newlines and comments at the cursor, without
    /// consuming anything.
    fn peek_past_newlines(&self) -> Option<TokenKind> {
        self.tokens[self.pos..]
            .iter()
            .map(|t| t.kind)
            .find(|k| *k != TokenKind::Newline && !k.is_trivia())
    }
    /// Skip newlines and comments (recording comments).
    fn skip_newlines(&mut self) {
        while let Some(k) = self.kind() {
            if k == TokenKind::Newline {
                self.pos += 1;
            } else if k.is_trivia() {
                self.take_comment();
            } else {
                break;
            }
        }
    }

    fn lexical_error(&mut self, t: &Token) {
        match t.kind {
            TokenKind::Junk => {
                let s = self.slice(&t.span);
                let msg = if s.chars().count() == 1 {
                    format!("unexpected character `{s}`")
                } else {
                    format!("unexpected characters `{s}`")
                };
                let d = self.error(
                    Code::NsvUnexpectedChar,
                    msg,
                    t.span.clone(),
                    "not part of the .nsv language",
                );
                if s.starts_with('-') {
                    d.help = Some("`-` only starts a number (`-0.5`) or an arrow (`->`)".into());
                }
            }
            TokenKind::UnterminatedString => {
                self.error(
                    Code::NsvUnterminatedString,
                    "unterminated string",
                    t.span.clone(),
                    "this string has no closing `\"` on its line",
                )
                .help = Some("add a `\"` at the end of the string".into());
            }
            _ => {}
        }
    }

    /// Statements until EOF (top level) or until a `}` (inside a block; not consumed).
    fn items(&mut self, in_block: bool) -> Vec<Statement> {
        let mut out: Vec<Statement> = Vec::new();
        let mut docs: Vec<Doc> = Vec::new();
        // Where the last statement ended: a doc comment later on its line (a `;` may come
        // between) trails it, as it does right after the statement; it is not a doc of the
        // next one.
        let mut last_end: Option<usize> = None;
        while let Some(kind) = self.kind() {
            match kind {
                TokenKind::Newline | TokenKind::Semi => {
                    self.pos += 1;
                }
                TokenKind::Comment => {
                    self.take_comment();
                }
                TokenKind::DocComment
                    if last_end.is_some_and(|e| {
                        let start = self.span().start;
                        start >= e && !self.slice(&(e..start)).contains('\n')
                    }) =>
                {
                    self.take_comment();
                }
                TokenKind::DocComment => {
                    let c = self.take_comment();
                    let body = &c.text[3..];
                    let body = body.strip_prefix(' ').unwrap_or(body);
                    docs.push(Doc {
                        text: body.to_string(),
                        span: c.span,
                    });
                }
                TokenKind::RBrace if in_block => break,
                TokenKind::RParen => {
                    let t = self.bump();
                    self.error(
                        Code::NsvUnmatchedDelimiter,
                        "unmatched `)`",
                        t.span,
                        "there is no `(` for this `)`",
                    )
                    .help = Some("remove it, or add the `(` it closes".into());
                }
                TokenKind::RBrace => {
                    let t = self.bump();
                    self.error(
                        Code::NsvUnmatchedDelimiter,
                        "unmatched `}`",
                        t.span,
                        "there is no `{` for this `}`",
                    )
                    .help = Some("remove it, or add the `{` it closes".into());
                }
                TokenKind::Ident => {
                    let s = self.statement(std::mem::take(&mut docs));
                    last_end = Some(s.span.end);
                    out.push(s);
                }
                TokenKind::LBrace => {
                    // A block on the line after its statement.
                    let open = self.span();
                    let prev_has_no_block = out.last().is_some_and(|s| s.block.is_none());
                    let d = self.error(
                        Code::NsvExpectedStatement,
                        "a block must start on the line of its statement",
                        open.clone(),
                        "this `{` starts a line",
                    );
                    d.help = Some("move the `{` to the end of the previous line".into());
                    if let Some(b) = self.block() {
                        if prev_has_no_block {
                            let prev = out.last_mut().expect("checked");
                            prev.span.end = b.span.end;
                            prev.block = Some(b);
                        }
                    }
                }
                _ => {
                    let start = self.span();
                    let t_kind = kind;
                    if matches!(t_kind, TokenKind::Junk | TokenKind::UnterminatedString) {
                        let t = self.bump();
                        self.lexical_error(&t);
                        continue;
                    }
                    let what = t_kind.describe();
                    self.error(
                        Code::NsvExpectedStatement,
                        format!("expected a statement, found {what}"),
                        start,
                        "a statement starts with a name such as `type` or `plan`",
                    );
                    self.skip_line();
                }
            }
        }
        if let Some(first) = docs.first() {
            let span = first.span.start..docs.last().map(|d| d.span.end).unwrap_or(first.span.end);
            self.error(
                Code::NsvDanglingDoc,
                "this doc comment documents nothing",
                span,
                "no declaration follows",
            )
            .help = Some(
                "write it just above the declaration it describes, or make it a `//` comment"
                    .into(),
            );
        }
        out
    }

    /// Skip to the end of the line (or a brace), reporting lexical errors on the way and
    /// keeping comments.
    fn skip_line(&mut self) {
        while let Some(k) = self.kind() {
            match k {
                TokenKind::Newline | TokenKind::Semi | TokenKind::LBrace | TokenKind::RBrace => {
                    break
                }
                k if k.is_trivia() => {
                    self.take_comment();
                }
                TokenKind::Junk | TokenKind::UnterminatedString => {
                    let t = self.bump();
                    self.lexical_error(&t);
                }
                _ => {
                    self.pos += 1;
                }
            }
        }
    }

    /// Skip to the bracket that closes the one just consumed (or to the end of the file),
    /// without recursing; comments are kept.
    fn skip_nested(&mut self, open: TokenKind, close: TokenKind) {
        let mut depth = 1usize;
        while let Some(k) = self.kind() {
            if k.is_trivia() {
                self.take_comment();
                continue;
            }
            self.pos += 1;
            if k == open {
                depth += 1;
            } else if k == close {
                depth -= 1;
                if depth == 0 {
                    break;
                }
            }
        }
    }

    fn statement(&mut self, docs: Vec<Doc>) -> Statement {
        let head_tok = self.bump();
        let head = Ident {
            name: self.slice(&head_tok.span).to_string(),
            span: head_tok.span.clone(),
        };
        self.last = Some(TokenKind::Ident);
        let mut terms = Vec::new();
        let mut block = None;
        let mut end = head_tok.span.end;
        while let Some(kind) = self.skip_trivia() {
            match kind {
                TokenKind::Newline => {
                    if continues(self.last) {
                        match self.peek_past_newlines() {
                            None | Some(TokenKind::RBrace) => break,
                            _ => self.skip_newlines(),
                        }
                    } else {
                        self.pos += 1;
                        break;
                    }
                }
                TokenKind::Semi => {
                    if continues(self.last) {
                        let sp = self.span();
                        let d = self.error(
                            Code::NsvDanglingContinuation,
                            "the statement ends right after a continuation token",
                            sp,
                            "this `;` ends it",
                        );
                        d.help = Some(
                            "remove the `,`, `=`, `|` or `->` before the `;`, or finish the \
                             statement"
                                .into(),
                        );
                    }
                    self.pos += 1;
                    break;
                }
                TokenKind::RBrace => break,
                TokenKind::LBrace => {
                    if let Some(b) = self.block() {
                        end = b.span.end;
                        block = Some(b);
                    }
                    // The block ends the statement.
                    match self.skip_trivia() {
                        None | Some(TokenKind::RBrace) => {}
                        Some(TokenKind::Newline | TokenKind::Semi) => self.pos += 1,
                        // Reported by the next statement's parse.
                        Some(TokenKind::Junk | TokenKind::UnterminatedString) => {}
                        Some(_) => {
                            let sp = self.span();
                            let d = self.error(
                                Code::NsvExpectedStatementEnd,
                                "expected the end of the statement after `}`",
                                sp,
                                "this starts a new statement",
                            );
                            d.help = Some(
                                "put the next statement on its own line, or separate it with `;`"
                                    .into(),
                            );
                        }
                    }
                    break;
                }
                TokenKind::RParen => {
                    let t = self.bump();
                    self.error(
                        Code::NsvUnmatchedDelimiter,
                        "unmatched `)`",
                        t.span,
                        "there is no `(` for this `)`",
                    )
                    .help = Some("remove it, or add the `(` it closes".into());
                }
                _ => {
                    if let Some(t) = self.term() {
                        end = t.span.end;
                        terms.push(t);
                    }
                }
            }
        }
        self.last = None;
        Statement {
            docs,
            span: head_tok.span.start..end,
            head,
            terms,
            block,
        }
    }

    /// `{ statements }`; the cursor is on `{`. `None` if nesting is too deep (the brace
    /// is then skipped).
    fn block(&mut self) -> Option<Block> {
        let open = self.bump();
        if self.depth >= MAX_DEPTH {
            self.error(
                Code::NsvNestingTooDeep,
                "blocks are nested too deeply",
                open.span,
                "the block from here is skipped",
            );
            self.skip_nested(TokenKind::LBrace, TokenKind::RBrace);
            return None;
        }
        self.depth += 1;
        let saved_last = self.last.take();
        let statements = self.items(true);
        self.last = saved_last;
        self.depth -= 1;
        let (end, closed) = if self.kind() == Some(TokenKind::RBrace) {
            let t = self.bump();
            (t.span.end, true)
        } else {
            let eof = self.text.len();
            let source = self.source;
            let d = self.error(
                Code::NsvUnclosedDelimiter,
                "unclosed `{`",
                open.span.clone(),
                "this `{` is never closed",
            );
            d.secondary.push(crate::diag::Label {
                source,
                span: eof..eof,
                message: "the file ends here".into(),
            });
            d.help = Some("add a `}` where the block ends".into());
            (eof, false)
        };
        self.last = Some(TokenKind::RBrace);
        Some(Block {
            statements,
            span: open.span.start..end,
            closed,
        })
    }

    /// One term at the cursor (which is not a newline, `;`, brace or `)`). `None` for a
    /// token that is reported and dropped.
    fn term(&mut self) -> Option<Term> {
        let t = self.bump();
        let kind = t.kind;
        let term = match kind {
            TokenKind::Ident => {
                let name = self.slice(&t.span).to_string();
                let call = self
                    .tokens
                    .get(self.pos)
                    .is_some_and(|n| n.kind == TokenKind::LParen && n.span.start == t.span.end);
                if call {
                    let ident = Ident {
                        name,
                        span: t.span.clone(),
                    };
                    self.last = Some(TokenKind::Ident);
                    let open = self.bump();
                    match self.group_body(open.span.clone()) {
                        Some((args, end, closed)) => Term {
                            kind: TermKind::Call {
                                name: ident,
                                args,
                                closed,
                            },
                            span: t.span.start..end,
                        },
                        None => Term {
                            kind: TermKind::Ident(ident.name),
                            span: ident.span,
                        },
                    }
                } else {
                    Term {
                        kind: TermKind::Ident(name),
                        span: t.span.clone(),
                    }
                }
            }
            TokenKind::Number => Term {
                kind: TermKind::Number(self.slice(&t.span).to_string()),
                span: t.span.clone(),
            },
            TokenKind::String | TokenKind::UnterminatedString => {
                if kind == TokenKind::UnterminatedString {
                    self.lexical_error(&t);
                }
                let (value, bad) = unescape(self.slice(&t.span), t.span.start);
                for b in bad {
                    let esc = self.slice(&b).to_string();
                    self.error(
                        Code::NsvUnknownEscape,
                        format!("unknown escape `{esc}` in a string"),
                        b,
                        "not an escape",
                    )
                    .help = Some("the escapes are `\\\"`, `\\\\`, `\\n` and `\\t`; write `\\\\` for a backslash".into());
                }
                Term {
                    kind: TermKind::Str(value),
                    span: t.span.clone(),
                }
            }
            TokenKind::LParen => match self.group_body(t.span.clone()) {
                Some((terms, end, closed)) => Term {
                    kind: TermKind::Group { terms, closed },
                    span: t.span.start..end,
                },
                None => return None,
            },
            TokenKind::Colon => punct(Punct::Colon, &t),
            TokenKind::Comma => punct(Punct::Comma, &t),
            TokenKind::Eq => punct(Punct::Eq, &t),
            TokenKind::Bang => punct(Punct::Bang, &t),
            TokenKind::Pipe => punct(Punct::Pipe, &t),
            TokenKind::Star => punct(Punct::Star, &t),
            TokenKind::Arrow => punct(Punct::Arrow, &t),
            TokenKind::Junk => {
                self.lexical_error(&t);
                return None;
            }
            // Callers never hand these over; drop them defensively.
            TokenKind::Newline
            | TokenKind::Semi
            | TokenKind::LBrace
            | TokenKind::RBrace
            | TokenKind::RParen
            | TokenKind::Comment
            | TokenKind::DocComment => return None,
        };
        if !matches!(term.kind, TermKind::Call { .. } | TermKind::Group { .. }) {
            self.last = Some(kind);
        }
        Some(term)
    }

    /// The inside of `( ... )`; the cursor is after `(`. Returns the terms, the end of the
    /// group and whether it was closed; `None` if nesting is too deep.
    fn group_body(&mut self, open: Span) -> Option<(Vec<Term>, usize, bool)> {
        if self.depth >= MAX_DEPTH {
            self.error(
                Code::NsvNestingTooDeep,
                "parentheses are nested too deeply",
                open,
                "the group from here is skipped",
            );
            self.skip_nested(TokenKind::LParen, TokenKind::RParen);
            self.last = Some(TokenKind::RParen);
            return None;
        }
        self.depth += 1;
        self.last = Some(TokenKind::LParen);
        let mut terms = Vec::new();
        let mut end = open.end;
        let mut closed = false;
        loop {
            let kind = self.skip_trivia();
            match kind {
                Some(TokenKind::RParen) => {
                    end = self.bump().span.end;
                    closed = true;
                    break;
                }
                Some(TokenKind::Newline) => {
                    let allowed = continues(self.last)
                        || self.last == Some(TokenKind::LParen)
                        || self.peek_past_newlines() == Some(TokenKind::RParen);
                    if allowed && self.peek_past_newlines().is_some() {
                        self.skip_newlines();
                        continue;
                    }
                    break;
                }
                None | Some(TokenKind::LBrace | TokenKind::RBrace | TokenKind::Semi) => break,
                Some(_) => {
                    if let Some(t) = self.term() {
                        end = t.span.end;
                        terms.push(t);
                    }
                }
            }
        }
        self.depth -= 1;
        if !closed {
            let at = self.span().start;
            let source = self.source;
            let d = self.error(
                Code::NsvUnclosedDelimiter,
                "unclosed `(`",
                open,
                "this `(` is never closed",
            );
            d.secondary.push(crate::diag::Label {
                source,
                span: at..at,
                message: "expected `)` before this point".into(),
            });
            d.help = Some("add the missing `)`; a group may only continue on the next line after `(`, `,`, `=`, `|` or `->`".into());
        }
        self.last = Some(TokenKind::RParen);
        Some((terms, end, closed))
    }
}

fn punct(p: Punct, t: &Token) -> Term {
    Term {
        kind: TermKind::Punct(p),
        span: t.span.clone(),
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn dump(text: &str) -> (String, Vec<String>) {
        let (f, d) = parse(text, SourceId(0));
        (
            f.dump(),
            d.iter()
                .map(|d| {
                    format!(
                        "{} {:?} {}",
                        d.code,
                        d.primary.as_ref().map(|p| p.span.clone()),
                        d.message
                    )
                })
                .collect(),
        )
    }

    #[test]
    fn statements_and_blocks() {
        let src = "/// Doc.\n/// More.\ntype A: Thing\nprimitive p(o: A | B) {\n  pre !H(o) hint \"x\"\n  eff H(o), !G(o, _)\n}\n";
        let (d, e) = dump(src);
        assert!(e.is_empty(), "{e:?}");
        assert_eq!(
            d,
            "/// Doc.\n/// More.\ntype A : Thing\nprimitive p(o : A | B) {\n  pre ! H(o) hint \"x\"\n  eff H(o) , ! G(o , _)\n}\n"
        );
    }

    #[test]
    fn continuation_lines() {
        let (d, e) = dump("filler \"a\",\n  // c\n  \"b\"\nword x =\n  \"y\"\nrange (1,\n  2\n)\n");
        assert!(e.is_empty(), "{e:?}");
        assert_eq!(d, "filler \"a\" , \"b\"\nword x = \"y\"\nrange #(1 , 2)\n");
    }

    #[test]
    fn semicolons_and_one_line_blocks() {
        let (d, e) = dump("primitive t(o: S) { pre H(); eff T(o) }; type X\n");
        assert!(e.is_empty(), "{e:?}");
        assert_eq!(
            d,
            "primitive t(o : S) {\n  pre H()\n  eff T(o)\n}\ntype X\n"
        );
    }

    #[test]
    fn recovers_from_every_error() {
        let src = "type A: (Thing\ntype B ¤ C\n) x\n\"open\ntype D\n}\nscene s {\n  object o: c\n";
        let (d, e) = dump(src);
        assert_eq!(
            d,
            "type A : #(Thing?\ntype B C\nx\ntype D\nscene s {?\n  object o : c\n}\n"
        );
        let codes: Vec<&str> = e.iter().map(|s| &s[..5]).collect();
        assert_eq!(
            codes,
            ["E0701", "E0703", "E0702", "E0704", "E0702", "E0701"],
            "{e:#?}"
        );
    }

    #[test]
    fn a_doc_comment_at_the_end_of_a_statements_line_documents_nothing() {
        // With or without a `;` in between it trails the statement (the formatter keeps it
        // there), so neither reading may make it the next statement's doc; on its own line
        // it is.
        let (trailing, e) = dump("goal a; /// d\ntype B\n");
        assert!(e.is_empty(), "{e:?}");
        assert_eq!(trailing, dump("goal a /// d\ntype B\n").0);
        assert_eq!(trailing, dump("goal a\ntype B\n").0);
        let (own_line, _) = dump("goal a\n/// d\ntype B\n");
        assert_ne!(own_line, trailing);
        // The case proptest found: the formatter's output must read as its input did.
        let src = "; goalpre;/// d\ncompile *\n";
        let once = crate::nsv::fmt::format(src).expect("valid");
        assert_eq!(dump(&once).0, dump(src).0, "{once}");
    }

    #[test]
    fn dangling_docs_warn() {
        let (_, e) = dump("type A\n/// nothing\n");
        assert_eq!(e.len(), 1);
        assert!(e[0].starts_with("W0701"));
    }

    #[test]
    fn deep_nesting_is_reported_not_recursed() {
        let src = "x ".to_string() + &"(".repeat(100_000);
        let (_, e) = parse(&src, SourceId(0));
        assert!(e.iter().any(|d| d.code == Code::NsvNestingTooDeep));
        let src = "x ".to_string() + &"{".repeat(100_000);
        let (_, e) = parse(&src, SourceId(0));
        assert!(e.iter().any(|d| d.code == Code::NsvNestingTooDeep));
    }
}
