//! Test support: draft steps written by hand in a small notation, with spans found in the
//! instruction text (until tests go through the instruction parser end to end).
//!
//! ```text
//! step pick object=[the akita black bowl | between [the plate] & [the ramekin]]
//! step place_on object=it support=[the plate]
//! step place_in object=[both moka pots*] container=_
//! step place_rel object=[the pudding] relation=kw:right_of reference=[the plate]
//! ```
//! `[words | rel NP | rel NP]` is a description (`*` after a word marks a plural head;
//! a leading determiner, `both`/`all`/a numeral and an ordinal are recognised);
//! `it`/`this`/`them` are pronouns; `A & B` a conjunction; `_` a missing slot;
//! `kw:WORD` a keyword.

#![allow(dead_code)]

use nsvla_compiler::instr::ast::{
    ArgValue, Complement, Description, DraftArg, DraftStep, NounPhrase, Quantifier, Word,
};

pub struct Spanner<'t> {
    text: &'t str,
    lower: String,
    cursor: usize,
}

impl<'t> Spanner<'t> {
    pub fn new(text: &'t str) -> Self {
        Spanner {
            text,
            lower: text.to_lowercase(),
            cursor: 0,
        }
    }
    /// The span of the next occurrence of `word` (whole word) at or after the cursor
    /// (else anywhere), advancing the cursor.
    fn find(&mut self, word: &str) -> std::ops::Range<usize> {
        let w = word.to_lowercase();
        let is_b = |i: usize| i == 0 || !self.lower.as_bytes()[i - 1].is_ascii_alphanumeric();
        let is_e =
            |j: usize| j >= self.lower.len() || !self.lower.as_bytes()[j].is_ascii_alphanumeric();
        for from in [self.cursor, 0] {
            let mut at = from;
            while let Some(k) = self.lower[at..].find(&w) {
                let s = at + k;
                let e = s + w.len();
                if is_b(s) && is_e(e) {
                    self.cursor = e;
                    return s..e;
                }
                at = s + 1;
            }
        }
        panic!("`{word}` is not in the instruction `{}`", self.text)
    }
}

struct P<'a, 't> {
    toks: Vec<String>,
    i: usize,
    sp: &'a mut Spanner<'t>,
}

fn tokenize(s: &str) -> Vec<String> {
    let mut out = Vec::new();
    let mut cur = String::new();
    for c in s.chars() {
        if c == '[' || c == ']' || c == '|' || c == '&' {
            if !cur.is_empty() {
                out.push(std::mem::take(&mut cur));
            }
            out.push(c.to_string());
        } else if c.is_whitespace() {
            if !cur.is_empty() {
                out.push(std::mem::take(&mut cur));
            }
        } else {
            cur.push(c);
        }
    }
    if !cur.is_empty() {
        out.push(cur);
    }
    out
}

const ORDINALS: [&str; 6] = ["zeroth", "first", "second", "third", "fourth", "fifth"];
const NUMERALS: [&str; 6] = ["zero", "one", "two", "three", "four", "five"];

impl P<'_, '_> {
    fn peek(&self) -> Option<&str> {
        self.toks.get(self.i).map(String::as_str)
    }
    fn next(&mut self) -> String {
        self.i += 1;
        self.toks[self.i - 1].clone()
    }
    /// NP ('&' NP)*
    fn nps(&mut self) -> NounPhrase {
        let first = self.np();
        let mut items = vec![first];
        while self.peek() == Some("&") {
            self.next();
            items.push(self.np());
        }
        if items.len() == 1 {
            items.pop().unwrap()
        } else {
            let span = items[0].span().start..items.last().unwrap().span().end;
            NounPhrase::Conjunction { span, items }
        }
    }
    fn np(&mut self) -> NounPhrase {
        match self.peek() {
            Some("[") => {
                self.next();
                NounPhrase::Description(self.desc())
            }
            Some(p) if ["it", "this", "that", "them", "they"].contains(&p) => {
                let p = self.next();
                let span = self.sp.find(&p);
                NounPhrase::Pronoun {
                    plural: p == "them" || p == "they",
                    word: Word { text: p, span },
                }
            }
            other => panic!("expected a noun phrase, found {other:?}"),
        }
    }
    fn desc(&mut self) -> Description {
        let mut words = Vec::new();
        let mut determiner = None;
        let mut quantifier = None;
        let mut ordinal = None;
        let mut plural = false;
        let mut start = None;
        let mut end = 0;
        while let Some(t) = self.peek() {
            if t == "]" || t == "|" {
                break;
            }
            let mut t = self.next();
            if t.ends_with('*') {
                t.pop();
                plural = true;
            }
            let span = self.sp.find(&t);
            start.get_or_insert(span.start);
            end = span.end;
            let w = Word {
                text: t.to_lowercase(),
                span: span.clone(),
            };
            if words.is_empty()
                && determiner.is_none()
                && ["the", "a", "an", "this", "that"].contains(&w.text.as_str())
            {
                determiner = Some(w);
            } else if words.is_empty() && w.text == "both" {
                quantifier = Some(Quantifier::Both);
            } else if words.is_empty() && w.text == "all" {
                quantifier = Some(Quantifier::All);
            } else if let Some(n) = NUMERALS
                .iter()
                .position(|x| *x == w.text)
                .filter(|_| words.is_empty())
            {
                quantifier = Some(Quantifier::Count(n as u32));
            } else if let Some(n) = ORDINALS
                .iter()
                .position(|x| *x == w.text)
                .filter(|_| words.is_empty())
            {
                ordinal = Some((n as u32, span));
            } else {
                words.push(w);
            }
        }
        let mut relatives = Vec::new();
        while self.peek() == Some("|") {
            self.next();
            let rel = self.next();
            let np = self.nps();
            let s = np.span();
            end = end.max(s.end);
            relatives.push(Complement {
                relation: rel,
                span: s.clone(),
                np: Some(np),
                part: false,
            });
        }
        assert_eq!(self.next(), "]", "unclosed description");
        if matches!(quantifier, Some(Quantifier::Both | Quantifier::Count(2..))) {
            plural = true;
        }
        let start = start.unwrap_or(end);
        Description {
            span: start..end,
            determiner,
            quantifier,
            ordinal,
            words,
            plural,
            relatives,
        }
    }
}

/// Split `slot=VALUE slot=VALUE` at the `name=` tokens outside brackets.
fn pairs(rest: &str) -> Vec<(String, String)> {
    let chars: Vec<char> = rest.chars().collect();
    let mut depth = 0i32;
    let mut starts = Vec::new();
    for i in 0..chars.len() {
        match chars[i] {
            '[' => depth += 1,
            ']' => depth -= 1,
            _ => {}
        }
        if depth == 0 && (i == 0 || chars[i - 1] == ' ') && chars[i].is_ascii_alphabetic() {
            let mut j = i;
            while j < chars.len() && (chars[j].is_ascii_alphanumeric() || chars[j] == '_') {
                j += 1;
            }
            if j < chars.len() && chars[j] == '=' {
                starts.push((i, j));
            }
        }
    }
    let mut out = Vec::new();
    for (k, &(s, eq)) in starts.iter().enumerate() {
        let end = starts.get(k + 1).map(|x| x.0).unwrap_or(chars.len());
        let slot: String = chars[s..eq].iter().collect();
        let val: String = chars[eq + 1..end].iter().collect();
        out.push((slot, val.trim().to_string()));
    }
    out
}

/// Parse `step` lines into draft steps, finding spans in `instruction`.
pub fn parse_steps(lines: &[&str], instruction: &str) -> Vec<DraftStep> {
    let mut sp = Spanner::new(instruction);
    let mut steps = Vec::new();
    let mut prev_end = 0;
    for (clause, line) in lines.iter().enumerate() {
        let rest = line
            .trim()
            .strip_prefix("step ")
            .unwrap_or_else(|| panic!("not a step line: {line}"));
        let (op, rest) = rest.split_once(' ').unwrap_or((rest, ""));
        let mut args = Vec::new();
        let mut max_end = prev_end;
        for (slot, val) in pairs(rest) {
            let value = if val == "_" {
                ArgValue::Missing
            } else if let Some(k) = val.strip_prefix("kw:") {
                let last = k.split('_').next_back().unwrap_or(k).to_string();
                let span = sp.find(&last);
                ArgValue::Keyword {
                    word: k.to_string(),
                    span,
                }
            } else {
                let mut p = P {
                    toks: tokenize(&val),
                    i: 0,
                    sp: &mut sp,
                };
                let np = p.nps();
                assert!(p.peek().is_none(), "trailing tokens in `{val}`");
                ArgValue::Np { np, via: None }
            };
            match &value {
                ArgValue::Np { np, .. } => max_end = max_end.max(np.span().end),
                ArgValue::Keyword { span, .. } => max_end = max_end.max(span.end),
                ArgValue::Missing => {}
            }
            args.push(DraftArg { slot, value });
        }
        // The step's span: the text since the previous step (a particle such as "inside"
        // after the last argument is included), without a leading "and".
        let text = instruction;
        let mut s = prev_end;
        let mut e = max_end.max(s);
        let tail = &text[e..];
        let next_and = tail.find(" and ").map(|k| e + k).unwrap_or(text.len());
        if args.iter().any(|a| matches!(a.value, ArgValue::Missing)) || e == s {
            e = next_and;
        }
        let seg = &text[s..e];
        s += seg.len() - seg.trim_start().len();
        for lead in ["and then ", "and ", "then "] {
            if text[s..].to_lowercase().starts_with(lead) {
                s += lead.len();
            }
        }
        steps.push(DraftStep {
            op: op.to_string(),
            span: s..e.max(s),
            clause,
            args,
            alternatives: Vec::new(),
        });
        prev_end = e;
    }
    steps
}
