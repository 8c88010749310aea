//! Lexing: a logos token stream with byte spans over the raw instruction, normalised into
//! words whose spans still point into the original text.
//!
//! Normalisation folds case, splits hyphen compounds ("yellow-white" is the two words
//! "yellow" and "white"; "top-left" is "top", "left"), resolves apostrophes ("don't" is
//! "do" + "not", "let's" is "let" + "us", "it's" is "it" + "is", "robot's" is "robot" plus a
//! possessive marker), reads numbers ("2", "2nd"), and drops repeated whitespace, quotes and
//! brackets. Every word keeps the byte range of the text it came from, on char boundaries.
//!
//! Classification against the lexicon is the next step ([`super::index`]); it reads the
//! same normalised words, and lexicon phrases are normalised by this very function, so a
//! phrase written "counter-clockwise" matches the instruction "counter clockwise".

use logos::Logos;

/// Raw tokens, as logos finds them.
#[derive(Logos, Clone, Copy, Debug, PartialEq, Eq)]
#[logos(skip r"\s+")]
enum Raw {
    /// Letters, with inner apostrophes and hyphens ("robot's", "yellow-white").
    #[regex(r"[\p{L}\p{M}][\p{L}\p{M}\p{N}]*(?:['’\-‐‑][\p{L}\p{M}\p{N}]+)*")]
    Word,
    #[regex(r"[0-9]+")]
    Number,
    #[regex(r"[0-9]+(?:st|nd|rd|th|ST|ND|RD|TH)")]
    Ordinal,
    #[token(",")]
    #[token(":")]
    #[token("，")]
    Comma,
    #[regex(r"[.;!?…。]+")]
    Stop,
    #[token("&")]
    #[token("+")]
    Amp,
    /// Quotes, brackets, dashes and stray apostrophes: they carry no meaning here.
    #[regex(r#"["'’‘“”«»()\[\]{}`*_~\-‐‑–—]"#)]
    Quiet,
}

/// What a normalised token is.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Kind {
    Word,
    /// "2" (saturating at `u32::MAX`).
    Number(u32),
    /// "2nd".
    Ordinal(u32),
    /// The possessive marker of "robot's".
    Possessive,
    /// `,` or `:`.
    Comma,
    /// `.`, `;`, `!`, `?`.
    Stop,
}

/// A normalised token. `text` is a byte range into [`Lexed::buf`]; `start..end` is the
/// byte range in the original text.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct Token {
    pub kind: Kind,
    pub start: u32,
    pub end: u32,
    pub text_start: u32,
    pub text_end: u32,
    /// Joined to the previous token by a hyphen ("left" in "top-left").
    pub joined: bool,
}

impl Token {
    pub fn span(&self) -> std::ops::Range<usize> {
        self.start as usize..self.end as usize
    }
}

/// The normalised token stream of one text.
#[derive(Clone, Debug, Default)]
pub struct Lexed {
    pub tokens: Vec<Token>,
    /// Normalised texts of the tokens, back to back.
    pub buf: String,
    /// Characters that mean nothing to the grammar and are not punctuation or quotes
    /// (emoji, `@`, `/`, ...): reported as a warning, then skipped.
    pub ignored: Vec<std::ops::Range<usize>>,
}

impl Lexed {
    pub fn text(&self, t: &Token) -> &str {
        &self.buf[t.text_start as usize..t.text_end as usize]
    }
    fn clear(&mut self) {
        self.tokens.clear();
        self.buf.clear();
        self.ignored.clear();
    }
}

/// Lex and normalise `text`.
pub fn lex(text: &str) -> Lexed {
    let mut out = Lexed::default();
    lex_into(text, &mut out);
    out
}

/// Lex and normalise `text` into `out`, reusing its buffers.
pub fn lex_into(text: &str, out: &mut Lexed) {
    out.clear();
    let mut lexer = Raw::lexer(text);
    while let Some(raw) = lexer.next() {
        let span = lexer.span();
        match raw {
            Ok(Raw::Word) => word(text, span.start, span.end, out),
            Ok(Raw::Number) => {
                let n = text[span.clone()].parse::<u32>().unwrap_or(u32::MAX);
                push(
                    out,
                    Kind::Number(n),
                    span.start,
                    span.end,
                    &text[span.clone()],
                );
            }
            Ok(Raw::Ordinal) => {
                let digits = text[span.clone()].trim_end_matches(|c: char| c.is_ascii_alphabetic());
                let n = digits.parse::<u32>().unwrap_or(u32::MAX);
                let lower = text[span.clone()].to_ascii_lowercase();
                push(out, Kind::Ordinal(n), span.start, span.end, &lower);
            }
            Ok(Raw::Comma) => push(out, Kind::Comma, span.start, span.end, ","),
            Ok(Raw::Stop) => push(out, Kind::Stop, span.start, span.end, "."),
            Ok(Raw::Amp) => push(out, Kind::Word, span.start, span.end, "and"),
            Ok(Raw::Quiet) => {}
            Err(()) => {
                // logos ends error tokens on a char boundary; merge runs of them.
                match out.ignored.last_mut() {
                    Some(last) if last.end == span.start => last.end = span.end,
                    _ => out.ignored.push(span),
                }
            }
        }
    }
}

fn push(out: &mut Lexed, kind: Kind, start: usize, end: usize, norm: &str) {
    let text_start = out.buf.len() as u32;
    out.buf.push_str(norm);
    out.tokens.push(Token {
        kind,
        start: start as u32,
        end: end as u32,
        text_start,
        text_end: out.buf.len() as u32,
        joined: false,
    });
}

/// Push the lower-cased form of `text[start..end]`.
fn push_lower(out: &mut Lexed, text: &str, start: usize, end: usize) {
    let s = &text[start..end];
    let text_start = out.buf.len() as u32;
    if s.is_ascii() {
        out.buf
            .extend(s.bytes().map(|b| b.to_ascii_lowercase() as char));
    } else {
        for c in s.chars() {
            if c == '’' {
                out.buf.push('\'');
            } else {
                out.buf.extend(c.to_lowercase());
            }
        }
    }
    out.tokens.push(Token {
        kind: Kind::Word,
        start: start as u32,
        end: end as u32,
        text_start,
        text_end: out.buf.len() as u32,
        joined: false,
    });
}

fn is_hyphen(c: char) -> bool {
    matches!(c, '-' | '‐' | '‑')
}

fn is_apostrophe(c: char) -> bool {
    matches!(c, '\'' | '’')
}

/// A word token: split hyphen compounds, then resolve apostrophes in each part.
fn word(text: &str, start: usize, end: usize, out: &mut Lexed) {
    let s = &text[start..end];
    if !s.contains(|c: char| is_hyphen(c) || is_apostrophe(c)) {
        push_lower(out, text, start, end);
        return;
    }
    let mut part_start = start;
    let mut parts = s
        .char_indices()
        .filter(|&(_, c)| is_hyphen(c))
        .map(|(i, c)| (start + i, c.len_utf8()));
    loop {
        let (part_end, next) = match parts.next() {
            Some((i, len)) => (i, Some(i + len)),
            None => (end, None),
        };
        let before = out.tokens.len();
        part(text, part_start, part_end, out);
        if part_start > start {
            if let Some(t) = out.tokens.get_mut(before) {
                t.joined = true;
            }
        }
        match next {
            Some(n) => part_start = n,
            None => break,
        }
    }
}

/// Subjects whose `'s` is "is" ("it's"), not a possessive.
const IS_STEMS: &[&str] = &[
    "it", "that", "there", "here", "what", "who", "he", "she", "where", "how", "this",
];

/// One part of a hyphen compound: "robot's", "don't", "let's", "o'clock".
fn part(text: &str, start: usize, end: usize, out: &mut Lexed) {
    if start >= end {
        return;
    }
    let s = &text[start..end];
    let apos = s
        .char_indices()
        .filter(|&(_, c)| is_apostrophe(c))
        .collect::<Vec<_>>();
    if apos.len() != 1 {
        push_lower(out, text, start, end);
        return;
    }
    let (ai, ac) = apos[0];
    let stem_end = start + ai;
    let stem = s[..ai].to_lowercase();
    let clitic = s[ai + ac.len_utf8()..].to_lowercase();
    match clitic.as_str() {
        "t" if stem.len() > 1 && s[..ai].ends_with(['n', 'N']) => {
            // "don't" = "do" + "not"; "can't" = "can" + "not"; "won't" = "will" + "not".
            let (base, base_end) = match stem.as_str() {
                "can" => ("can".to_string(), stem_end),
                "won" => ("will".to_string(), stem_end),
                "shan" => ("shall".to_string(), stem_end),
                other => (
                    other.strip_suffix('n').unwrap_or(other).to_string(),
                    stem_end - 1,
                ),
            };
            push(out, Kind::Word, start, base_end, &base);
            push(out, Kind::Word, base_end, end, "not");
        }
        "s" => {
            push_lower(out, text, start, stem_end);
            if IS_STEMS.contains(&stem.as_str()) {
                push(out, Kind::Word, stem_end, end, "is");
            } else if stem == "let" {
                push(out, Kind::Word, stem_end, end, "us");
            } else {
                push(out, Kind::Possessive, stem_end, end, "'s");
            }
        }
        "ll" | "re" | "ve" | "m" | "d" => {
            let full = match clitic.as_str() {
                "ll" => "will",
                "re" => "are",
                "ve" => "have",
                "m" => "am",
                _ => "would",
            };
            push_lower(out, text, start, stem_end);
            push(out, Kind::Word, stem_end, end, full);
        }
        _ => push_lower(out, text, start, end),
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn words(text: &str) -> Vec<(String, String)> {
        let l = lex(text);
        l.tokens
            .iter()
            .map(|t| (l.text(t).to_string(), text[t.span()].to_string()))
            .collect()
    }

    #[test]
    fn case_whitespace_and_punctuation() {
        let w = words("  Put   the MUG,on the plate!! ");
        let texts: Vec<_> = w.iter().map(|(a, _)| a.as_str()).collect();
        assert_eq!(texts, ["put", "the", "mug", ",", "on", "the", "plate", "."]);
        assert_eq!(w[2].1, "MUG");
    }

    #[test]
    fn apostrophes_keep_original_spans() {
        let w = words("Don't touch the robot’s bowl, let's go; it's can't");
        let pairs: Vec<_> = w.iter().map(|(a, b)| format!("{a}={b}")).collect();
        assert_eq!(
            pairs,
            [
                "do=Do",
                "not=n't",
                "touch=touch",
                "the=the",
                "robot=robot",
                "'s=’s",
                "bowl=bowl",
                ",=,",
                "let=let",
                "us='s",
                "go=go",
                ".=;",
                "it=it",
                "is='s",
                "can=can",
                "not='t"
            ]
        );
    }

    #[test]
    fn hyphens_split_words() {
        let w = words("the yellow-white mug at the top‐left");
        let pairs: Vec<_> = w.iter().map(|(a, b)| format!("{a}={b}")).collect();
        assert_eq!(
            pairs,
            [
                "the=the",
                "yellow=yellow",
                "white=white",
                "mug=mug",
                "at=at",
                "the=the",
                "top=top",
                "left=left"
            ]
        );
        let joined: Vec<bool> = lex("the yellow-white mug at the top‐left")
            .tokens
            .iter()
            .map(|t| t.joined)
            .collect();
        assert_eq!(
            joined,
            [false, false, true, false, false, false, false, true]
        );
    }

    #[test]
    fn numbers_and_ordinals() {
        let l = lex("the 2nd drawer, 3 bowls, 99999999999");
        let kinds: Vec<_> = l.tokens.iter().map(|t| t.kind).collect();
        assert_eq!(
            kinds,
            [
                Kind::Word,
                Kind::Ordinal(2),
                Kind::Word,
                Kind::Comma,
                Kind::Number(3),
                Kind::Word,
                Kind::Comma,
                Kind::Number(u32::MAX)
            ]
        );
    }

    #[test]
    fn unknown_characters_are_collected_on_char_boundaries() {
        let text = "put the mug 🙂🙂 on @ the plate \"now\"";
        let l = lex(text);
        assert_eq!(l.ignored.len(), 2);
        for r in &l.ignored {
            assert!(text.is_char_boundary(r.start) && text.is_char_boundary(r.end));
        }
        assert_eq!(&text[l.ignored[0].clone()], "🙂🙂");
        assert_eq!(&text[l.ignored[1].clone()], "@");
        assert!(l.tokens.iter().any(|t| l.text(t) == "now"));
    }

    #[test]
    fn unicode_case_folding() {
        let w = words("PUT the CAFÉ Mug");
        assert_eq!(w[2].0, "café");
        assert_eq!(w[2].1, "CAFÉ");
    }
}
