//! Classification, the clause grammar and the builder of the syntax tree.
//!
//! 1. The lexer's words are classified against the lexicon, longest phrase first, into
//!    tokens with one tag symbol each (fillers are dropped here).
//! 2. pest parses the tag string with `grammar/instruction.pest`; the grammar is total, so
//!    every string parses, and what is not a clause comes back as `junk` runs.
//! 3. The builder maps pairs back to token spans, builds clauses and noun phrases, decides
//!    where each prepositional phrase attaches (to the clause or to a noun phrase) from the
//!    lexicon's frames, orders clauses by their ordering words, and explains every junk run.

use super::ast::*;
use super::index::{tag, Entry, FrameShape, Index, Item, NONE};
use super::lexer::{self, Kind, Lexed};
use super::MAX_TOKENS;
use crate::diag::{Code, Diagnostic, SourceId, Span};
use pest::iterators::Pair;
use pest::Parser as _;

#[derive(pest_derive::Parser)]
#[grammar = "../grammar/instruction.pest"]
struct Tags;

/// Forms of "be": a verb right after one is read as an adjective ("the drawer is open").
const COPULAS: [&str; 6] = ["is", "are", "was", "were", "be", "been"];

/// A classified token: one symbol of the tag string.
#[derive(Clone, Copy, Debug)]
struct CTok {
    tag: u8,
    /// Lexer tokens covered: `first..last`.
    first: u32,
    last: u32,
    /// Lexicon entry, or NONE.
    entry: u32,
    /// Value of a number or ordinal written in digits.
    value: u32,
    start: u32,
    end: u32,
}

struct RawComp {
    rel: usize,
    np: Option<NounPhrase>,
}

struct RawClause {
    /// Token range of the clause (`start..end`).
    start: usize,
    end: usize,
    verb: usize,
    neg: Option<usize>,
    object: Option<NounPhrase>,
    comps: Vec<RawComp>,
    particles: Vec<usize>,
}

enum Piece {
    Unit(Vec<RawClause>),
    Sep(usize),
    Junk(usize, usize),
}

struct Ctx<'a> {
    ix: &'a Index,
    text: &'a str,
    source: SourceId,
    lexed: Lexed,
    toks: Vec<CTok>,
    tags: String,
    ids: Vec<u32>,
    diags: Vec<Diagnostic>,
}

/// Buffers reused from one parse to the next on a thread.
#[derive(Default)]
struct Scratch {
    lexed: Lexed,
    toks: Vec<CTok>,
    tags: String,
    ids: Vec<u32>,
}

thread_local! {
    static SCRATCH: std::cell::RefCell<Scratch> = std::cell::RefCell::new(Scratch::default());
}

pub fn parse(ix: &Index, text: &str, source: SourceId) -> (Instruction, Vec<Diagnostic>) {
    let mut scratch = SCRATCH.with(|s| std::mem::take(&mut *s.borrow_mut()));
    lexer::lex_into(text, &mut scratch.lexed);
    scratch.toks.clear();
    scratch.tags.clear();
    let mut cx = Ctx {
        ix,
        text,
        source,
        lexed: scratch.lexed,
        toks: scratch.toks,
        tags: scratch.tags,
        ids: scratch.ids,
        diags: Vec::new(),
    };
    for r in std::mem::take(&mut cx.lexed.ignored) {
        let shown = &text[r.clone()];
        cx.diags.push(
            Diagnostic::new(Code::IgnoredCharacter, format!("ignored `{shown}`"))
                .at(
                    source,
                    r.clone(),
                    "this carries no meaning in an instruction",
                )
                .with_fix(source, r, "", "not needed"),
        );
    }
    cx.classify();
    let clauses = cx.run();
    let Ctx {
        lexed,
        toks,
        tags,
        ids,
        diags,
        ..
    } = cx;
    SCRATCH.with(|s| {
        *s.borrow_mut() = Scratch {
            lexed,
            toks,
            tags,
            ids,
        }
    });
    (Instruction { clauses }, diags)
}

fn is_np_start(t: u8) -> bool {
    matches!(
        t,
        tag::DETERMINER
            | tag::DET_PRONOUN
            | tag::PRONOUN
            | tag::QUANTIFIER
            | tag::NUMERAL
            | tag::ORDINAL
    )
}

fn is_wordish(t: u8) -> bool {
    (tag::WORD..=tag::POSSESSIVE).contains(&t)
}

/// A plural-looking head noun ("pots", "boxes"; not "glass", "bus").
fn plural_head(w: &str) -> bool {
    w.len() > 3
        && w.ends_with('s')
        && !w.ends_with("ss")
        && !w.ends_with("us")
        && !w.ends_with("is")
}

impl<'a> Ctx<'a> {
    fn classify(&mut self) {
        let toks = &self.lexed.tokens;
        let mut ids = std::mem::take(&mut self.ids);
        ids.clear();
        ids.extend(toks.iter().map(|t| match t.kind {
            Kind::Word | Kind::Possessive => self.ix.word_id(self.lexed.text(t)),
            _ => NONE,
        }));
        let mut i = 0;
        while i < toks.len() {
            let t = toks[i];
            let (tag, len, entry, value) = match t.kind {
                Kind::Comma => (tag::COMMA, 1, NONE, 0),
                Kind::Stop => (tag::STOP, 1, NONE, 0),
                Kind::Number(v) => (tag::NUMERAL, 1, NONE, v),
                Kind::Ordinal(v) => (tag::ORDINAL, 1, NONE, v),
                Kind::Word | Kind::Possessive => match self.ix.longest(&ids[i..]) {
                    // The second part of a hyphen compound is part of a word ("top-left").
                    Some((e, len))
                        if t.joined
                            && matches!(
                                self.ix.entries[e as usize].tag,
                                tag::PARTICLE | tag::VERB | tag::GERUND
                            ) =>
                    {
                        (tag::WORD, len, e, 0)
                    }
                    Some((e, len)) => (self.ix.entries[e as usize].tag, len, e, 0),
                    None => (
                        if t.kind == Kind::Possessive {
                            tag::POSSESSIVE
                        } else {
                            tag::WORD
                        },
                        1,
                        NONE,
                        0,
                    ),
                },
            };
            // After a copula a verb is an adjective: "if the drawer is open", "are closed".
            let tag = if matches!(tag, tag::VERB | tag::GERUND)
                && self.toks.last().is_some_and(|p| {
                    p.tag == tag::WORD
                        && COPULAS.contains(&self.lexed.text(&toks[p.first as usize]))
                }) {
                tag::WORD
            } else {
                tag
            };
            let last = toks[i + len - 1];
            if tag != tag::FILLER {
                self.toks.push(CTok {
                    tag,
                    first: i as u32,
                    last: (i + len) as u32,
                    entry,
                    value,
                    start: t.start,
                    end: last.end,
                });
            }
            i += len;
        }
        if self.toks.len() > MAX_TOKENS {
            let span = self.toks[MAX_TOKENS].start as usize..self.text.len();
            self.diags.push(
                Diagnostic::new(
                    Code::InstructionTooLong,
                    format!(
                        "the instruction has {} words; only the first {MAX_TOKENS} are read",
                        self.toks.len()
                    ),
                )
                .at(self.source, span, "not read"),
            );
            self.toks.truncate(MAX_TOKENS);
        }
        self.ids = ids;
        self.tags.clear();
        self.tags.extend(self.toks.iter().map(|t| t.tag as char));
    }

    // ---- tokens -------------------------------------------------------------------

    fn span(&self, i: usize) -> Span {
        let t = &self.toks[i];
        t.start as usize..t.end as usize
    }

    fn span_of(&self, start: usize, end: usize) -> Span {
        if start >= end || end > self.toks.len() {
            let at = self
                .toks
                .get(start)
                .map(|t| t.start as usize)
                .unwrap_or(self.text.len());
            return at..at;
        }
        self.toks[start].start as usize..self.toks[end - 1].end as usize
    }

    fn entry(&self, i: usize) -> Option<&'a Entry> {
        let e = self.toks.get(i)?.entry;
        let ix: &'a Index = self.ix;
        (e != NONE).then(|| &ix.entries[e as usize])
    }

    /// The normalised text of a token ("pick up", "to the left").
    fn text_of(&self, i: usize) -> String {
        let t = &self.toks[i];
        let mut s = String::new();
        for k in t.first..t.last {
            if k > t.first {
                s.push(' ');
            }
            s.push_str(self.lexed.text(&self.lexed.tokens[k as usize]));
        }
        s
    }

    fn word(&self, i: usize) -> Word {
        Word {
            text: self.text_of(i),
            span: self.span(i),
        }
    }

    fn lex_word(&self, k: usize) -> Word {
        let t = &self.lexed.tokens[k];
        Word {
            text: self.lexed.text(t).to_string(),
            span: t.span(),
        }
    }

    fn class_of_verb(&self, i: usize) -> String {
        match self.entry(i).and_then(|e| e.verb) {
            Some((c, _)) => self.ix.class_name(c).to_string(),
            None => String::new(),
        }
    }

    fn relation_class(&self, i: usize) -> &'a str {
        let ix: &'a Index = self.ix;
        match self.entry(i).and_then(|e| e.relation) {
            Some(c) => ix.class_name(c),
            None => "",
        }
    }

    fn number(&self, i: usize) -> u32 {
        match self.entry(i) {
            Some(e) => e.numeral.or(e.ordinal).unwrap_or(0),
            None => self.toks[i].value,
        }
    }

    // ---- the parse ------------------------------------------------------------------

    fn run(&mut self) -> Vec<Clause> {
        if self.toks.is_empty() {
            let span = 0..self.text.len();
            let msg = if self.lexed.tokens.is_empty() {
                "the instruction is empty".to_string()
            } else {
                "the instruction has only words that carry no action".to_string()
            };
            self.diags.push(
                Diagnostic::new(Code::EmptyInstruction, msg)
                    .at(self.source, span, "nothing to do")
                    .with_help(format!("say what to do, e.g. `{}`", self.example())),
            );
            return Vec::new();
        }
        let tags = std::mem::take(&mut self.tags);
        let pieces = match Tags::parse(Rule::instruction, &tags) {
            Ok(mut pairs) => match pairs.next() {
                Some(top) => top
                    .into_inner()
                    .filter_map(|p| self.piece(p))
                    .collect::<Vec<_>>(),
                None => Vec::new(),
            },
            Err(e) => {
                // The grammar is total; reaching this is a bug in it.
                let span = 0..self.text.len();
                self.diags.push(
                    Diagnostic::new(Code::Internal, "the clause grammar rejected a tag string")
                        .at(self.source, span, "here")
                        .with_note(format!("tags `{tags}`: {e}")),
                );
                Vec::new()
            }
        };
        self.tags = tags;
        self.assemble(pieces)
    }

    fn piece(&mut self, p: Pair<'_, Rule>) -> Option<Piece> {
        let s = p.as_span();
        match p.as_rule() {
            Rule::pre_sub | Rule::main => Some(Piece::Unit(self.unit(p))),
            Rule::sep => Some(Piece::Sep(s.start())),
            Rule::junk => Some(Piece::Junk(s.start(), s.end())),
            _ => None,
        }
    }

    fn assemble(&mut self, mut pieces: Vec<Piece>) -> Vec<Clause> {
        let unit_at: Vec<usize> = pieces
            .iter()
            .enumerate()
            .filter(|(_, p)| matches!(p, Piece::Unit(_)))
            .map(|(i, _)| i)
            .collect();
        let any_unit = !unit_at.is_empty();
        for k in 0..pieces.len() {
            let Piece::Junk(a, b) = pieces[k] else {
                continue;
            };
            let adjacent = k > 0 && matches!(pieces[k - 1], Piece::Unit(_));
            let leading = unit_at.first().is_none_or(|&u| u > k);
            let unit_after = unit_at.last().is_some_and(|&u| u > k);
            self.junk(a, b, adjacent, leading, unit_after, any_unit);
            if adjacent {
                // The clause before the junk could not be read to its end: drop it.
                if let Piece::Unit(cls) = &mut pieces[k - 1] {
                    if let Some(last) = (0..cls.len()).max_by_key(|&i| cls[i].start) {
                        cls.remove(last);
                    }
                }
            }
        }
        // A connective with nothing after it.
        let last_meaningful = pieces.iter().rev().find(
            |p| !matches!(p, Piece::Sep(i) if matches!(self.toks[*i].tag, tag::STOP | tag::COMMA)),
        );
        if let Some(Piece::Sep(i)) = last_meaningful {
            let i = *i;
            let w = self.text_of(i);
            self.diags.push(
                Diagnostic::new(
                    Code::DanglingConnective,
                    format!("`{w}` is not followed by an action"),
                )
                .at(self.source, self.span(i), "expected a clause after this")
                .with_help("finish the instruction, or remove the connective"),
            );
        }
        let mut out = Vec::new();
        for p in pieces {
            if let Piece::Unit(cls) = p {
                for c in cls {
                    if let Some(c) = self.finish(c) {
                        out.push(c);
                    }
                }
            }
        }
        if out.is_empty() && !self.diags.iter().any(|d| d.is_error()) {
            let span = 0..self.text.len();
            self.diags.push(
                Diagnostic::new(Code::EmptyInstruction, "the instruction asks for no action")
                    .at(self.source, span, "nothing to do")
                    .with_help(format!("say what to do, e.g. `{}`", self.example())),
            );
        }
        out
    }

    fn example(&self) -> String {
        let verb = self
            .ix
            .verb_phrases
            .iter()
            .find(|(p, _)| p == "put")
            .or(self.ix.verb_phrases.first());
        match verb {
            Some((p, _)) => format!("{p} the mug on the plate"),
            None => "put the mug on the plate".to_string(),
        }
    }

    // ---- units and clauses ----------------------------------------------------------

    /// A `pre_sub` or `main` pair: its clauses in execution order.
    fn unit(&mut self, inner: Pair<'_, Rule>) -> Vec<RawClause> {
        let mut order = tag::AFTER;
        let mut sub = Vec::new();
        let mut mains: Vec<RawClause> = Vec::new();
        for c in inner.into_inner() {
            match c.as_rule() {
                Rule::order => order = self.toks[c.as_span().start()].tag,
                Rule::sub => sub.push(self.clause(c)),
                Rule::clause => mains.push(self.clause(c)),
                Rule::gapped => {
                    if let Some(v) = mains.last().map(|m| m.verb) {
                        let g = self.gapped(c, v);
                        mains.push(g);
                    }
                }
                Rule::post_sub => {
                    for d in c.into_inner() {
                        match d.as_rule() {
                            Rule::order => order = self.toks[d.as_span().start()].tag,
                            Rule::sub => sub.push(self.clause(d)),
                            _ => {}
                        }
                    }
                }
                _ => {}
            }
        }
        // "X before Y", "before Y, X": X first. "X after Y", "after Y, X": Y first.
        if order == tag::BEFORE {
            mains.extend(sub);
            mains
        } else {
            sub.extend(mains);
            sub
        }
    }

    fn clause(&mut self, p: Pair<'_, Rule>) -> RawClause {
        let s = p.as_span();
        let mut rc = RawClause {
            start: s.start(),
            end: s.end(),
            verb: s.start(),
            neg: None,
            object: None,
            comps: Vec::new(),
            particles: Vec::new(),
        };
        for c in p.into_inner() {
            match c.as_rule() {
                Rule::neg => rc.neg = Some(c.as_span().start()),
                Rule::verb | Rule::gerund => {
                    rc.verb = c.as_span().start();
                    rc.start = rc.verb;
                }
                Rule::ptcl => rc.particles.push(c.as_span().start()),
                Rule::np => rc.object = Some(self.np(c)),
                Rule::comp => self.comp(c, &mut rc),
                _ => {}
            }
        }
        rc
    }

    fn gapped(&mut self, p: Pair<'_, Rule>, verb: usize) -> RawClause {
        let s = p.as_span();
        let mut rc = RawClause {
            start: s.start(),
            end: s.end(),
            verb,
            neg: None,
            object: None,
            comps: Vec::new(),
            particles: Vec::new(),
        };
        for c in p.into_inner() {
            match c.as_rule() {
                Rule::np => {
                    rc.start = c.as_span().start();
                    rc.object = Some(self.np(c));
                }
                Rule::comp => self.comp(c, &mut rc),
                _ => {}
            }
        }
        rc
    }

    fn comp(&mut self, p: Pair<'_, Rule>, rc: &mut RawClause) {
        // A complement starts with its relation token.
        let rel = p.as_span().start();
        let np = p
            .into_inner()
            .find(|c| c.as_rule() == Rule::cnp)
            .map(|c| self.np(c));
        rc.comps.push(RawComp { rel, np });
    }

    // ---- noun phrases ---------------------------------------------------------------

    fn np(&mut self, p: Pair<'_, Rule>) -> NounPhrase {
        let s = p.as_span();
        let span = self.span_of(s.start(), s.end());
        let mut quant = None;
        let mut items = Vec::new();
        for c in p.into_inner() {
            match c.as_rule() {
                Rule::quant => {
                    quant = self.entry(c.as_span().start()).map(|e| {
                        if e.both {
                            Quantifier::Both
                        } else {
                            Quantifier::All
                        }
                    })
                }
                Rule::pronoun => items.push(self.pronoun(c.as_span().start())),
                Rule::desc => items.push(self.desc(c)),
                Rule::list | Rule::clist => {
                    for it in c.into_inner() {
                        match it.as_rule() {
                            Rule::pronoun => items.push(self.pronoun(it.as_span().start())),
                            Rule::desc => items.push(self.desc(it)),
                            _ => {}
                        }
                    }
                }
                _ => {}
            }
        }
        if items.len() == 1 {
            let mut np = items.pop().unwrap_or(NounPhrase::Conjunction {
                span: span.clone(),
                items: Vec::new(),
            });
            if let NounPhrase::Description(d) = &mut np {
                if quant.is_some() {
                    if d.quantifier.is_none() {
                        d.quantifier = quant;
                    }
                    d.span.start = span.start;
                    d.plural |= matches!(quant, Some(Quantifier::Both));
                }
            }
            np
        } else {
            NounPhrase::Conjunction { span, items }
        }
    }

    fn pronoun(&self, i: usize) -> NounPhrase {
        let plural = self.entry(i).and_then(|e| e.pronoun).unwrap_or(false);
        NounPhrase::Pronoun {
            word: self.word(i),
            plural,
        }
    }

    fn desc(&mut self, p: Pair<'_, Rule>) -> NounPhrase {
        let mut base: Option<Description> = None;
        let mut tails: Vec<(usize, NounPhrase)> = Vec::new();
        for c in p.into_inner() {
            match c.as_rule() {
                Rule::flat => base = Some(self.flat(c)),
                Rule::of_tail => {
                    // An `of` tail starts with its `of` token.
                    let of = c.as_span().start();
                    let np = c.into_inner().next().map(|d| match d.as_rule() {
                        Rule::pronoun => self.pronoun(d.as_span().start()),
                        _ => NounPhrase::Description(self.flat(d)),
                    });
                    if let Some(np) = np {
                        tails.push((of, np));
                    }
                }
                _ => {}
            }
        }
        let Some(mut base) = base else {
            return NounPhrase::Conjunction {
                span: 0..0,
                items: Vec::new(),
            };
        };
        // "the drawer of the cabinet of the kitchen": each `of` nests in the one before.
        let mut acc: Option<(usize, NounPhrase)> = None;
        while let Some((of, mut np)) = tails.pop() {
            if let Some((of2, inner)) = acc.take() {
                let c = Complement {
                    relation: self.relation_class(of2).to_string(),
                    span: self.span(of2),
                    np: Some(inner),
                };
                match &mut np {
                    NounPhrase::Description(d) => push_relative(d, c),
                    _ => push_relative(&mut base, c),
                }
            }
            acc = Some((of, np));
        }
        if let Some((of, inner)) = acc {
            let c = Complement {
                relation: self.relation_class(of).to_string(),
                span: self.span(of),
                np: Some(inner),
            };
            push_relative(&mut base, c);
        }
        NounPhrase::Description(base)
    }

    fn flat(&mut self, p: Pair<'_, Rule>) -> Description {
        let s = p.as_span();
        let mut d = Description {
            span: self.span_of(s.start(), s.end()),
            determiner: None,
            quantifier: None,
            ordinal: None,
            words: Vec::new(),
            plural: false,
            relatives: Vec::new(),
        };
        let mut plural_det = false;
        // Where possessive markers split the words ("the cabinet's top drawer"): the index
        // into `d.words` and the marker's token.
        let mut possessives: Vec<(usize, usize)> = Vec::new();
        for c in p.into_inner() {
            match c.as_rule() {
                Rule::det => {
                    let i = c.as_span().start();
                    plural_det = self.entry(i).and_then(|e| e.pronoun) == Some(true);
                    d.determiner = Some(self.word(i));
                }
                Rule::count => {
                    d.quantifier = Some(Quantifier::Count(self.number(c.as_span().start())))
                }
                Rule::ord => {
                    let i = c.as_span().start();
                    d.ordinal = Some((self.number(i), self.span(i)));
                }
                Rule::words => {
                    let ws = c.as_span();
                    for i in ws.start()..ws.end() {
                        match self.toks[i].tag {
                            tag::POSSESSIVE => possessives.push((d.words.len(), i)),
                            tag::AND => {}
                            _ => d.words.push(self.word(i)),
                        }
                    }
                }
                Rule::sole => d.words.push(self.word(c.as_span().start())),
                _ => {}
            }
        }
        self.possessives(&mut d, &possessives);
        let head_plural = d.words.last().is_some_and(|w| plural_head(&w.text));
        d.plural = head_plural
            || plural_det
            || matches!(d.quantifier, Some(Quantifier::Count(n)) if n > 1);
        d
    }

    /// "the cabinet's top drawer" is "top drawer of the cabinet": the words before a
    /// possessive marker become an `of` relative of the words after it (nesting for
    /// several: "the cabinet's drawer's handle"). A marker with nothing after it is left
    /// alone ("put it in the cabinet's").
    fn possessives(&self, d: &mut Description, marks: &[(usize, usize)]) {
        let marks: Vec<(usize, usize)> = marks
            .iter()
            .copied()
            .filter(|&(k, _)| k > 0 && k < d.words.len())
            .collect();
        let Some(&(last, _)) = marks.last() else {
            return;
        };
        let mut words = std::mem::take(&mut d.words);
        d.words = words.split_off(last);
        let mut owner: Option<(Description, usize)> = None;
        let mut from = 0;
        for &(k, tok) in &marks {
            let seg: Vec<Word> = words[from..k].to_vec();
            let start = owner.as_ref().map_or(d.span.start, |(o, _)| o.span.start);
            let mut o = Description {
                span: start..self.span(tok).end,
                determiner: if owner.is_none() {
                    d.determiner.take()
                } else {
                    None
                },
                quantifier: None,
                ordinal: None,
                plural: seg.last().is_some_and(|w| plural_head(&w.text)),
                words: seg,
                relatives: Vec::new(),
            };
            if let Some((inner, itok)) = owner.take() {
                o.relatives.push(Complement {
                    relation: "of".to_string(),
                    span: self.span(itok),
                    np: Some(NounPhrase::Description(inner)),
                });
            }
            owner = Some((o, tok));
            from = k;
        }
        if let Some((o, tok)) = owner {
            d.relatives.insert(
                0,
                Complement {
                    relation: "of".to_string(),
                    span: self.span(tok),
                    np: Some(NounPhrase::Description(o)),
                },
            );
        }
    }

    // ---- clauses and attachment -----------------------------------------------------

    fn finish(&mut self, raw: RawClause) -> Option<Clause> {
        if let Some(n) = raw.neg {
            let w = self.text_of(n);
            self.diags.push(
                Diagnostic::new(Code::NegatedAction, format!("`{w}` asks the robot not to do something"))
                    .at(self.source, self.span(n), "negation")
                    .with_label(self.source, self.span_of(raw.start, raw.end), "this clause is left out")
                    .with_help("say what the robot should do instead; a plan cannot contain an action not to take"),
            );
            return None;
        }
        let verb = Verb {
            class: self.class_of_verb(raw.verb),
            text: self.text_of(raw.verb),
            span: self.span(raw.verb),
        };
        let mut particles: Vec<(usize, Word)> =
            raw.particles.iter().map(|&i| (i, self.word(i))).collect();
        let mut comps = Vec::new();
        for c in raw.comps {
            let can_stand_alone = self.entry(c.rel).is_some_and(|e| e.particle.is_some());
            if c.np.is_none() && !can_stand_alone {
                particles.push((c.rel, self.word(c.rel)));
            } else {
                comps.push(c);
            }
        }
        particles.sort_by_key(|(i, _)| *i);
        let (object, complements) = self.attach(&verb.class, raw.object, comps, &particles);
        let start = self.span(raw.start).start;
        let end = if raw.end > raw.start {
            self.span(raw.end - 1).end
        } else {
            verb.span.end
        };
        Some(Clause {
            span: start..end.max(start),
            verb,
            object,
            complements,
            particles: particles.into_iter().map(|(_, w)| w).collect(),
        })
    }

    /// Decide which complements belong to the clause and which describe a noun phrase.
    ///
    /// A reading says which complements are the clause's; each other complement attaches
    /// to the nearest noun phrase before it ("the bowl in the top drawer of the cabinet"),
    /// which must be a description. A reading is valid when a frame of the verb accepts the
    /// clause-level complements. Preferred: the most complements at the clause level; then
    /// the most accepted by their own preposition (`on <support>`) rather than as a relation
    /// keyword (`<relation> <reference>`); then right association ("in [the drawer on the
    /// left]"), unless a preposition repeats, when the first describes the object ("[the bowl
    /// on the stove] on the plate"). If no reading is valid, complex relations are re-read as
    /// a relation plus a description ("to the front of the stove" = "to" + "the front of the
    /// stove"); if still none, all complements stay with the clause and lowering reports it.
    fn attach(
        &self,
        verb: &str,
        mut object: Option<NounPhrase>,
        comps: Vec<RawComp>,
        particles: &[(usize, Word)],
    ) -> (Option<NounPhrase>, Vec<Complement>) {
        let n = comps.len();
        let frames: Vec<&FrameShape> = self.ix.frames_for(verb).collect();
        let pinfo: Vec<(Option<&str>, Option<&str>)> = particles
            .iter()
            .map(|(i, _)| {
                let e = self.entry(*i);
                (
                    e.and_then(|e| e.particle).map(|c| self.ix.class_name(c)),
                    e.and_then(|e| e.relation).map(|c| self.ix.class_name(c)),
                )
            })
            .collect();
        // Readings: (mask of clause-level complements, re-read complements).
        let mut choice: Option<(u32, u32)> = None;
        if n <= 8 && !frames.is_empty() {
            // A repeated preposition ("the bowl on the stove on the plate") makes the first
            // describe the object; otherwise a phrase describes the noun just before it
            // ("in the drawer on the left").
            let dup = (0..n).any(|i| {
                (0..i)
                    .any(|j| self.relation_class(comps[i].rel) == self.relation_class(comps[j].rel))
            });
            'search: for reanalyse in [false, true] {
                for count in (0..=n).rev() {
                    // (specific items used, index sum) -> best reading
                    let mut best: Option<((usize, i64), u32, u32)> = None;
                    for mask in 0..(1u32 << n) {
                        if mask.count_ones() as usize != count
                            || !self.targets_ok(mask, &object, &comps)
                        {
                            continue;
                        }
                        for f in &frames {
                            if let Some((re, specific)) =
                                self.loose_match(f, mask, &comps, &pinfo, reanalyse)
                            {
                                let sum: i64 = (0..n)
                                    .filter(|&i| mask & (1 << i) != 0)
                                    .map(|i| i as i64)
                                    .sum();
                                let key = (specific, if dup { sum } else { -sum });
                                if best.as_ref().is_none_or(|(k, _, _)| key > *k) {
                                    best = Some((key, mask, re));
                                }
                            }
                        }
                    }
                    if let Some((_, mask, re)) = best {
                        choice = Some((mask, re));
                        break 'search;
                    }
                }
            }
        }
        let all = if n >= 32 { u32::MAX } else { (1u32 << n) - 1 };
        let (mask, re) = choice.unwrap_or((all, 0));
        let at_clause = |i: usize| i >= 32 || mask & (1 << i) != 0;
        let mut slots: Vec<Option<RawComp>> = comps.into_iter().map(Some).collect();
        let mut relatives: Vec<Option<Complement>> = (0..n).map(|_| None).collect();
        // Attach from the right, so that a phrase carries its own relatives when it moves.
        for i in (0..n).rev() {
            if at_clause(i) {
                continue;
            }
            let Some(c) = slots[i].take() else { continue };
            let comp = self.complement(c);
            let target = (0..i)
                .rev()
                .find(|&j| slots[j].as_ref().is_some_and(|s| s.np.is_some()));
            let np = match target {
                Some(j) => slots[j].as_mut().and_then(|s| s.np.as_mut()),
                None => object.as_mut(),
            };
            match np {
                Some(np) => attach_to(np, comp),
                None => relatives[i] = Some(comp),
            }
        }
        let mut out = Vec::new();
        for (i, slot) in slots.into_iter().enumerate() {
            if let Some(c) = slot {
                let reanalysed = i < 32 && re & (1 << i) != 0;
                out.push(if reanalysed {
                    self.reanalysed(c)
                } else {
                    self.complement(c)
                });
            } else if let Some(c) = relatives[i].take() {
                out.push(c);
            }
        }
        (object, out)
    }

    fn targets_ok(&self, mask: u32, object: &Option<NounPhrase>, comps: &[RawComp]) -> bool {
        (0..comps.len()).all(|i| {
            if mask & (1 << i) != 0 {
                return true;
            }
            if comps[i].np.is_none() {
                return false;
            }
            let target = (0..i).rev().find(|&j| comps[j].np.is_some());
            let np = match target {
                Some(j) => comps[j].np.as_ref(),
                None => object.as_ref(),
            };
            np.is_some_and(attachable)
        })
    }

    /// Does frame `f` accept the clause-level complements `mask` and the particles? Returns
    /// the complements it accepted only by re-reading a complex relation, and how many it
    /// accepted by their own preposition (a `WORD slot` item) rather than as a keyword.
    fn loose_match(
        &self,
        f: &FrameShape,
        mask: u32,
        comps: &[RawComp],
        pinfo: &[(Option<&str>, Option<&str>)],
        reanalyse: bool,
    ) -> Option<(u32, usize)> {
        // Clause-level complements, in order (at most 8: see `attach`).
        let mut sel = [0usize; 8];
        let mut nsel = 0;
        for i in 0..comps.len().min(8) {
            if mask & (1 << i) != 0 {
                sel[nsel] = i;
                nsel += 1;
            }
        }
        let sel = &sel[..nsel];
        let mut ci = 0;
        let mut used = 0u64;
        let free = |used: u64, p: usize| p < 64 && used & (1 << p) == 0;
        let mut re = 0u32;
        let mut specific = 0;
        for item in &f.items {
            match item {
                Item::Obj(_) => {}
                Item::Rel { class, .. } => {
                    let &k = sel.get(ci)?;
                    let c = &comps[k];
                    if self.relation_class(c.rel) == class {
                        ci += 1;
                        specific += 1;
                    } else if reanalyse
                        && c.np.is_some()
                        && self.lead_class(c.rel) == Some(class.as_str())
                    {
                        re |= 1 << k;
                        ci += 1;
                    } else {
                        return None;
                    }
                }
                Item::Bare(class) => {
                    let p = (0..pinfo.len()).find(|&p| {
                        free(used, p)
                            && (pinfo[p].0 == Some(class.as_str())
                                || pinfo[p].1 == Some(class.as_str()))
                    });
                    if let Some(p) = p {
                        used |= 1 << p;
                    } else {
                        let &k = sel.get(ci)?;
                        if comps[k].np.is_some() || self.relation_class(comps[k].rel) != class {
                            return None;
                        }
                        ci += 1;
                    }
                }
                Item::KwRel { .. } => {
                    let &k = sel.get(ci)?;
                    if comps[k].np.is_none()
                        || self.relation_class(comps[k].rel) == super::index::class::OF
                    {
                        return None;
                    }
                    ci += 1;
                }
                Item::Kw(_) => {
                    let p = (0..pinfo.len()).find(|&p| free(used, p) && pinfo[p].0.is_some())?;
                    used |= 1 << p;
                }
            }
        }
        (ci == sel.len()).then_some((re, specific))
    }

    fn lead_class(&self, rel: usize) -> Option<&'a str> {
        let ix: &'a Index = self.ix;
        self.entry(rel)
            .and_then(|e| e.decomp)
            .map(|d| ix.class_name(d.lead_class))
    }

    fn complement(&self, c: RawComp) -> Complement {
        Complement {
            relation: self.relation_class(c.rel).to_string(),
            span: self.span(c.rel),
            np: c.np,
        }
    }

    /// "to the front of the stove" read as "to" + "the front of the stove".
    fn reanalysed(&self, c: RawComp) -> Complement {
        let Some(d) = self.entry(c.rel).and_then(|e| e.decomp) else {
            return self.complement(c);
        };
        let t = self.toks[c.rel];
        let first = t.first as usize;
        let of = t.last as usize - 1;
        let determiner = d.det.map(|k| self.lex_word(first + k as usize));
        let words: Vec<Word> = (first + d.noun.0 as usize..first + d.noun.1 as usize)
            .map(|k| self.lex_word(k))
            .collect();
        let start = determiner
            .as_ref()
            .or(words.first())
            .map(|w| w.span.start)
            .unwrap_or(t.start as usize);
        let end =
            c.np.as_ref()
                .map(|np| np.span().end)
                .unwrap_or(t.end as usize);
        let of_word = self.lex_word(of);
        let desc = Description {
            span: start..end,
            determiner,
            quantifier: None,
            ordinal: None,
            plural: words.last().is_some_and(|w| plural_head(&w.text)),
            words,
            relatives: vec![Complement {
                relation: super::index::class::OF.to_string(),
                span: of_word.span,
                np: c.np,
            }],
        };
        let lead = self.lex_word(first);
        Complement {
            relation: self.ix.class_name(d.lead_class).to_string(),
            span: lead.span,
            np: Some(NounPhrase::Description(desc)),
        }
    }

    // ---- what is not a clause -------------------------------------------------------

    fn junk(
        &mut self,
        a: usize,
        b: usize,
        adjacent: bool,
        leading: bool,
        unit_after: bool,
        any_unit: bool,
    ) {
        let span = self.span_of(a, b);
        let tags = self.tags.as_bytes()[a..b].to_vec();
        let quoted = format!("`{}`", &self.text[span.clone()]);
        let find = |t: u8| tags.iter().position(|&x| x == t).map(|i| a + i);
        // Constructs the language does not have: the first marker word explains the run.
        // (marker, code, message with `{w}` for the word, label, help, whether the rest of
        // the run is labelled as left out)
        const UNSUPPORTED: [(u8, Code, &str, &str, &str, bool); 3] = [
            (
                tag::NEGATION,
                Code::NegatedAction,
                "`{w}` asks the robot not to do something",
                "negation",
                "say what the robot should do instead; a plan cannot contain an action not to take",
                false,
            ),
            (
                tag::CONDITION,
                Code::ConditionalAction,
                "conditions (`{w} ...`) are not supported",
                "condition",
                "a plan is fixed before it runs: say what to do, without a condition",
                true,
            ),
            (
                tag::OR,
                Code::Alternatives,
                "alternatives (`{w}`) are not supported",
                "choose one",
                "name one object or one action",
                true,
            ),
        ];
        for (marker, code, message, label, help, rest) in UNSUPPORTED {
            if let Some(i) = find(marker) {
                let w = self.text_of(i);
                let mut d = Diagnostic::new(code, message.replace("{w}", &w))
                    .at(self.source, self.span(i), label)
                    .with_help(help);
                if rest {
                    d = d.with_label(self.source, span, "this part is left out");
                }
                self.diags.push(d);
                return;
            }
        }
        let first = tags[0];
        if matches!(first, tag::BEFORE | tag::AFTER) {
            let w = self.text_of(a);
            self.diags.push(
                Diagnostic::new(
                    Code::DanglingConnective,
                    format!("`{w}` must be followed by an action"),
                )
                .at(self.source, self.span(a), "expected a verb after this")
                .with_label(self.source, span, "not an action")
                .with_help(format!(
                    "e.g. `{w} opening the drawer, put the bowl inside`"
                )),
            );
            return;
        }
        if adjacent {
            let det_alone = is_np_start(first) && !tags.get(1).is_some_and(|&t| is_wordish(t));
            if det_alone {
                let w = self.text_of(a);
                self.diags.push(
                    Diagnostic::new(
                        Code::IncompleteNounPhrase,
                        format!("`{w}` is not followed by a noun"),
                    )
                    .at(
                        self.source,
                        self.span(a),
                        "expected a noun after this",
                    ),
                );
            } else if first == tag::OF && b - a == 1 {
                let w = self.text_of(a);
                self.diags.push(
                    Diagnostic::new(
                        Code::DanglingPreposition,
                        format!("`{w}` has no noun phrase after it"),
                    )
                    .at(self.source, self.span(a), "of what?"),
                );
            } else {
                self.diags.push(
                    Diagnostic::new(
                        Code::UnexpectedWords,
                        format!("cannot place {quoted} in the clause before it"),
                    )
                    .at(self.source, span, "not understood here")
                    .with_help("start a new clause with `and` and a verb, or rephrase"),
                );
            }
            return;
        }
        if first == tag::GERUND {
            let w = self.text_of(a);
            self.diags.push(
                Diagnostic::new(
                    Code::NoVerb,
                    format!("{quoted} has no verb in the imperative"),
                )
                .at(self.source, span, "no action")
                .with_help(format!(
                    "say it as a command (not `{w}`), or join it with `after` / `before`"
                )),
            );
            return;
        }
        if first == tag::WORD {
            let w = self.text_of(a);
            let suggestion = self.suggest(&w);
            let imperative = tags.get(1).is_some_and(|&t| is_np_start(t));
            if imperative || suggestion.is_some() || !any_unit {
                self.unknown_verb(a, suggestion);
                return;
            }
        }
        if leading && unit_after {
            self.diags.push(
                Diagnostic::new(
                    Code::ContextSentence,
                    format!("{quoted} asks for no action: read as context"),
                )
                .at(self.source, span, "context, not an action"),
            );
            return;
        }
        self.diags.push(
            Diagnostic::new(Code::NoVerb, format!("{quoted} has no action verb"))
                .at(self.source, span, "no verb")
                .with_help(format!(
                    "start the clause with a verb: {}",
                    self.verb_examples()
                )),
        );
    }

    fn verb_examples(&self) -> String {
        let mut seen = Vec::new();
        for (p, c) in &self.ix.verb_phrases {
            if !seen.iter().any(|(_, k)| k == c) {
                seen.push((p.as_str(), *c));
            }
        }
        seen.iter()
            .map(|(p, _)| format!("`{p}`"))
            .collect::<Vec<_>>()
            .join(", ")
    }

    fn unknown_verb(&mut self, i: usize, suggestion: Option<String>) {
        let span = self.span(i);
        let mut d = Diagnostic::new(
            Code::UnknownVerb,
            format!("unknown verb `{}`", &self.text[span.clone()]),
        )
        .at(self.source, span.clone(), "not a verb the lexicon knows");
        match suggestion {
            Some(s) => {
                let written = &self.text[span.clone()];
                let replacement = if written.chars().next().is_some_and(char::is_uppercase) {
                    let mut c = s.chars();
                    c.next()
                        .map(|f| f.to_uppercase().chain(c).collect())
                        .unwrap_or_default()
                } else {
                    s.clone()
                };
                d = d.with_fix(self.source, span, replacement, "did you mean");
            }
            None => {
                d = d.with_help(format!("known verbs include {}", self.verb_examples()));
            }
        }
        self.diags.push(d);
    }

    /// Did-you-mean over the lexicon's verb words: a case-insensitive match, else the
    /// closest within an edit distance of a third of the word's length.
    fn suggest(&self, w: &str) -> Option<String> {
        let limit = w.chars().count() / 3;
        if limit == 0 {
            return None;
        }
        let mut best: Option<(usize, &str)> = None;
        for (p, _) in &self.ix.verb_phrases {
            let head = p.split(' ').next().unwrap_or(p);
            for cand in [p.as_str(), head] {
                if cand.eq_ignore_ascii_case(w) {
                    continue;
                }
                let d = strsim::osa_distance(w, cand);
                if d <= limit && best.is_none_or(|(bd, _)| d < bd) {
                    best = Some((d, cand));
                }
            }
        }
        best.map(|(_, c)| c.to_string())
    }
}

fn attachable(np: &NounPhrase) -> bool {
    match np {
        NounPhrase::Description(_) => true,
        NounPhrase::Conjunction { items, .. } => items
            .last()
            .is_some_and(|i| matches!(i, NounPhrase::Description(_))),
        NounPhrase::Pronoun { .. } => false,
    }
}

fn push_relative(d: &mut Description, c: Complement) {
    if let Some(np) = &c.np {
        d.span.end = d.span.end.max(np.span().end);
    }
    d.span.end = d.span.end.max(c.span.end);
    d.relatives.push(c);
}

fn attach_to(np: &mut NounPhrase, c: Complement) {
    match np {
        NounPhrase::Description(d) => push_relative(d, c),
        NounPhrase::Conjunction { span, items } => {
            if let Some(NounPhrase::Description(d)) = items.last_mut() {
                push_relative(d, c);
                span.end = span.end.max(d.span.end);
            }
        }
        NounPhrase::Pronoun { .. } => {}
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use proptest::prelude::*;

    proptest! {
        /// Every tag string parses: what is not a clause is junk, never a parse error.
        #[test]
        fn the_clause_grammar_is_total(tags in "[0-6rfdtkqasbexchy,.]{0,48}") {
            let parsed = Tags::parse(Rule::instruction, &tags);
            prop_assert!(parsed.is_ok(), "{tags}: {parsed:?}");
        }
    }
}
