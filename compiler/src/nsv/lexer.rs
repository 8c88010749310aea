//! The `.nsv` lexer: a logos token stream with byte spans.
//!
//! Comments and doc comments are tokens (the parser files them as trivia, the formatter
//! writes them back). Horizontal white space is skipped; newlines are tokens because they
//! end statements. The lexer never fails: characters no rule accepts become one
//! [`TokenKind::Junk`] token per run (on char boundaries), and a string with no closing
//! quote on its line becomes [`TokenKind::UnterminatedString`].

use crate::diag::Span;
use logos::Logos;

/// What a token is. `Copy` and payload-free: the text is `&source[span]`.
#[derive(Logos, Clone, Copy, Debug, PartialEq, Eq, Hash)]
#[logos(skip r"[ \t\r\f]+")]
pub enum TokenKind {
    #[regex(r"[A-Za-z_][A-Za-z0-9_]*")]
    Ident,
    #[regex(r"-?[0-9]+(\.[0-9]+)?([eE][+-]?[0-9]+)?")]
    Number,
    #[regex(r#""([^"\\\n]|\\[^\n])*""#)]
    String,
    /// A `"` with no closing quote before the end of the line.
    #[regex(r#""([^"\\\n]|\\[^\n])*\\?"#)]
    UnterminatedString,
    /// `/// text` (but not `////`).
    #[regex(r"///([^/\n][^\n]*)?", priority = 10, allow_greedy = true)]
    DocComment,
    /// `// text`.
    #[regex(r"//[^\n]*", allow_greedy = true)]
    Comment,
    #[token("\n")]
    Newline,
    #[token("(")]
    LParen,
    #[token(")")]
    RParen,
    #[token("{")]
    LBrace,
    #[token("}")]
    RBrace,
    #[token(":")]
    Colon,
    #[token(",")]
    Comma,
    #[token("=")]
    Eq,
    #[token("!")]
    Bang,
    #[token("|")]
    Pipe,
    #[token("*")]
    Star,
    #[token("->")]
    Arrow,
    #[token(";")]
    Semi,
    /// Characters no rule accepts (one token per run).
    Junk,
}

impl TokenKind {
    /// True for tokens the parser never sees as terms.
    pub fn is_trivia(self) -> bool {
        matches!(self, TokenKind::Comment | TokenKind::DocComment)
    }
    /// How the token is named in messages.
    pub fn describe(self) -> &'static str {
        match self {
            TokenKind::Ident => "a name",
            TokenKind::Number => "a number",
            TokenKind::String => "a string",
            TokenKind::UnterminatedString => "an unterminated string",
            TokenKind::DocComment => "a doc comment",
            TokenKind::Comment => "a comment",
            TokenKind::Newline => "the end of the line",
            TokenKind::LParen => "`(`",
            TokenKind::RParen => "`)`",
            TokenKind::LBrace => "`{`",
            TokenKind::RBrace => "`}`",
            TokenKind::Colon => "`:`",
            TokenKind::Comma => "`,`",
            TokenKind::Eq => "`=`",
            TokenKind::Bang => "`!`",
            TokenKind::Pipe => "`|`",
            TokenKind::Star => "`*`",
            TokenKind::Arrow => "`->`",
            TokenKind::Semi => "`;`",
            TokenKind::Junk => "unexpected characters",
        }
    }
}

/// A token: its kind and byte span.
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct Token {
    pub kind: TokenKind,
    pub span: Span,
}

/// Tokenise `text`. Every byte of `text` that is not horizontal white space is covered by
/// exactly one token; spans are increasing and lie on char boundaries.
pub fn lex(text: &str) -> Vec<Token> {
    let mut out: Vec<Token> = Vec::new();
    let mut lexer = TokenKind::lexer(text);
    while let Some(res) = lexer.next() {
        let mut span = lexer.span();
        // Keep spans on char boundaries whatever the lexer does with multibyte junk.
        while span.start > 0 && !text.is_char_boundary(span.start) {
            span.start -= 1;
        }
        while span.end < text.len() && !text.is_char_boundary(span.end) {
            span.end += 1;
        }
        let kind = res.unwrap_or(TokenKind::Junk);
        if let Some(last) = out.last_mut() {
            // One junk token per run of junk; also absorb overlaps produced by widening.
            if last.span.end > span.start {
                if last.kind == TokenKind::Junk && kind == TokenKind::Junk {
                    last.span.end = last.span.end.max(span.end);
                    continue;
                }
                span.start = last.span.end;
                if span.start >= span.end {
                    continue;
                }
            }
            if kind == TokenKind::Junk
                && last.kind == TokenKind::Junk
                && last.span.end == span.start
            {
                last.span.end = span.end;
                continue;
            }
        }
        out.push(Token { kind, span });
    }
    out
}

/// The value of a string literal (`"..."` or unterminated) with escapes resolved, plus the
/// spans (into the whole source, offset by `start`) of unknown escapes, which are kept as
/// written.
pub fn unescape(literal: &str, start: usize) -> (String, Vec<Span>) {
    let inner = literal.strip_prefix('"').unwrap_or(literal);
    let inner = inner
        .strip_suffix('"')
        .filter(|_| literal.len() >= 2)
        .unwrap_or(inner);
    let mut out = String::with_capacity(inner.len());
    let mut bad = Vec::new();
    let mut chars = inner.char_indices().peekable();
    while let Some((i, c)) = chars.next() {
        if c != '\\' {
            out.push(c);
            continue;
        }
        match chars.next() {
            Some((_, '"')) => out.push('"'),
            Some((_, '\\')) => out.push('\\'),
            Some((_, 'n')) => out.push('\n'),
            Some((_, 't')) => out.push('\t'),
            Some((j, other)) => {
                let s = start + 1 + i;
                bad.push(s..start + 1 + j + other.len_utf8());
                out.push('\\');
                out.push(other);
            }
            None => {
                bad.push(start + 1 + i..start + 1 + i + 1);
                out.push('\\');
            }
        }
    }
    (out, bad)
}

/// Write `value` as a string literal that [`unescape`] reads back as `value`.
pub fn escape(value: &str) -> String {
    let mut out = String::with_capacity(value.len() + 2);
    out.push('"');
    for c in value.chars() {
        match c {
            '"' => out.push_str("\\\""),
            '\\' => out.push_str("\\\\"),
            '\n' => out.push_str("\\n"),
            '\t' => out.push_str("\\t"),
            c => out.push(c),
        }
    }
    out.push('"');
    out
}

#[cfg(test)]
mod tests {
    use super::*;
    use TokenKind::*;

    fn kinds(s: &str) -> Vec<(TokenKind, &str)> {
        lex(s).into_iter().map(|t| (t.kind, &s[t.span])).collect()
    }

    #[test]
    fn statement_tokens() {
        assert_eq!(
            kinds("pre !Open(c) when c: Openable hint \"open it\""),
            vec![
                (Ident, "pre"),
                (Bang, "!"),
                (Ident, "Open"),
                (LParen, "("),
                (Ident, "c"),
                (RParen, ")"),
                (Ident, "when"),
                (Ident, "c"),
                (Colon, ":"),
                (Ident, "Openable"),
                (Ident, "hint"),
                (String, "\"open it\""),
            ]
        );
    }

    #[test]
    fn numbers_and_arrows() {
        assert_eq!(
            kinds("(0.27499999999999997, -0.03, 1e-3) -> x"),
            vec![
                (LParen, "("),
                (Number, "0.27499999999999997"),
                (Comma, ","),
                (Number, "-0.03"),
                (Comma, ","),
                (Number, "1e-3"),
                (RParen, ")"),
                (Arrow, "->"),
                (Ident, "x"),
            ]
        );
    }

    #[test]
    fn comments_are_tokens() {
        assert_eq!(
            kinds("/// doc\n// plain\n//// not doc\n///\ntype"),
            vec![
                (DocComment, "/// doc"),
                (Newline, "\n"),
                (Comment, "// plain"),
                (Newline, "\n"),
                (Comment, "//// not doc"),
                (Newline, "\n"),
                (DocComment, "///"),
                (Newline, "\n"),
                (Ident, "type"),
            ]
        );
    }

    #[test]
    fn junk_and_unterminated_strings() {
        assert_eq!(
            kinds("a ¤€ b \"open\nc"),
            vec![
                (Ident, "a"),
                (Junk, "¤€"),
                (Ident, "b"),
                (UnterminatedString, "\"open"),
                (Newline, "\n"),
                (Ident, "c")
            ]
        );
        assert_eq!(kinds("\"a\\\"b\""), vec![(String, "\"a\\\"b\"")]);
        assert_eq!(kinds("\"ab\\"), vec![(UnterminatedString, "\"ab\\")]);
        assert_eq!(kinds("- x"), vec![(Junk, "-"), (Ident, "x")]);
    }

    #[test]
    fn escapes_round_trip() {
        let (v, bad) = unescape(r#""a\"b\\c\nd\te\q""#, 10);
        assert_eq!(v, "a\"b\\c\nd\te\\q");
        assert_eq!(bad, vec![10 + 14..10 + 16]);
        let s = "quote \" back \\ nl \n tab \t é";
        assert_eq!(unescape(&escape(s), 0), (s.to_string(), vec![]));
    }
}
