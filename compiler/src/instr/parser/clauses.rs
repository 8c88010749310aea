//! Clauses: running the clause grammar over the tag string, turning its pairs into
//! [`PendingClause`]s (verb, object, complements not yet attached, particles), putting the
//! clauses of a sentence in execution order ("X before Y", "after Y, X"), dropping a clause
//! that junk cut short, and finishing each one into an [`ast::Clause`](Clause).

use super::builder::{Rule, Tags, TreeBuilder};
use super::junk::JunkContext;
use crate::diag::{Code, Diagnostic};
use crate::instr::ast::{Clause, NounPhrase};

use crate::instr::index::tag;
use pest::iterators::Pair;
use pest::Parser as _;

pub(super) struct PendingComplement {
    pub(super) rel: usize,
    pub(super) np: Option<NounPhrase>,
}

pub(super) struct PendingClause {
    /// Token range of the clause (`start..end`).
    pub(super) start: usize,
    pub(super) end: usize,
    pub(super) verb: usize,
    /// The second verb of "grab and raise the cube": it takes the clause's object and
    /// complements, `verb` the object alone.
    pub(super) coverb: Option<usize>,
    /// Set on the first clause of such a pair.
    pub(super) shares_object: bool,
    /// The clause says what the one before it is for ("so the lamp comes on").
    pub(super) purpose: bool,
    /// Said with a trailing "first" ("open the drawer first"): done before the clauses
    /// said before it.
    pub(super) first: bool,
    /// A request without a verb ("white mug on the left plate, please"): `verb` is the
    /// clause's first token, and the clause is read with the frames of the wish class.
    pub(super) implied: bool,
    /// The subject is the speaker ("so i can put something in it"): no step.
    pub(super) speaker: bool,
    /// Gapped after a stated goal with a state word ("the drawer should be opened, and then
    /// the led turned on"): a participle closing the object is the clause's verb.
    pub(super) passive: bool,
    pub(super) neg: Option<usize>,
    pub(super) object: Option<NounPhrase>,
    pub(super) comps: Vec<PendingComplement>,
    pub(super) particles: Vec<usize>,
}

impl PendingClause {
    /// A clause over the tokens `range` with its verb at token `verb`, nothing else read.
    fn new(range: std::ops::Range<usize>, verb: usize) -> Self {
        PendingClause {
            start: range.start,
            end: range.end,
            verb,
            coverb: None,
            shares_object: false,
            purpose: false,
            first: false,
            implied: false,
            speaker: false,
            passive: false,
            neg: None,
            object: None,
            comps: Vec::new(),
            particles: Vec::new(),
        }
    }
}

pub(super) enum Piece {
    Unit(Vec<PendingClause>),
    /// The objects of the clause before, in order, with their token ranges.
    Listing(Vec<(std::ops::Range<usize>, NounPhrase)>),
    Sep(usize),
    Junk(usize, usize),
}

impl<'a> TreeBuilder<'a> {
    pub(super) fn run(&mut self) -> Vec<Clause> {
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

    pub(super) fn piece(&mut self, p: Pair<'_, Rule>) -> Option<Piece> {
        let s = p.as_span();
        match p.as_rule() {
            Rule::pre_sub | Rule::main | Rule::request => Some(Piece::Unit(self.unit(p))),
            Rule::sep => Some(Piece::Sep(s.start())),
            Rule::listing => {
                let nps = p
                    .into_inner()
                    .filter(|c| c.as_rule() == Rule::lnp)
                    .map(|c| {
                        let r = c.as_span().start()..c.as_span().end();
                        (r, self.np(c))
                    })
                    .collect();
                Some(Piece::Listing(nps))
            }
            Rule::junk => Some(Piece::Junk(s.start(), s.end())),
            _ => None,
        }
    }

    pub(super) fn assemble(&mut self, mut pieces: Vec<Piece>) -> Vec<Clause> {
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
            let at = JunkContext {
                adjacent,
                leading,
                unit_after,
                any_unit,
            };
            self.junk(a, b, at);
            if let Some(topic) = self.topic.take() {
                self.take_topic(&mut pieces[k + 1..], topic);
            }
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
        let mut pending: Vec<PendingClause> = Vec::new();
        for p in pieces {
            match p {
                Piece::Unit(cls) => pending.extend(cls),
                Piece::Listing(nps) => self.listing(&mut pending, nps),
                _ => {}
            }
        }
        self.do_first(&mut pending);
        let mut out = Vec::new();
        for c in pending {
            if let Some(c) = self.finish(c) {
                out.push(c);
            }
        }
        // A prohibition beside a positive alternative ("don't touch the plate, just put the
        // bowl in the basket") asks for no step: a warning. Alone, it stays an error.
        if !out.is_empty() {
            for d in self
                .diags
                .iter_mut()
                .filter(|d| d.code == Code::NegatedAction)
            {
                d.code = Code::ProhibitionLeftOut;
                d.severity = Code::ProhibitionLeftOut.default_severity();
                d.help = Some(
                    "the plan does only what the rest of the instruction asks; nothing checks that it avoids this".into(),
                );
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

    /// "the dairy goes in the basket: first the cream cheese box, then the butter": the last
    /// clause is done for each listed noun phrase in place of its object (`N0109`). A list
    /// with no clause before it has no verb (`E0102`).
    fn listing(
        &mut self,
        pending: &mut Vec<PendingClause>,
        nps: Vec<(std::ops::Range<usize>, NounPhrase)>,
    ) {
        let (Some(first), Some(last)) = (nps.first(), nps.last()) else {
            return;
        };
        let toks = first.0.start..last.0.end;
        let Some(m) = pending.pop() else {
            self.no_verb(self.span_of(toks.start, toks.end));
            return;
        };
        let clause = self.span_of(m.start, m.end);
        let mut d = Diagnostic::new(
            Code::ListedObjects,
            format!(
                "the list names the objects of `{}`: one step each, in order",
                super::junk::one_line(&self.text[clause.clone()])
            ),
        )
        .at(
            self.source,
            self.span_of(toks.start, toks.end),
            "the objects",
        )
        .with_label(self.source, clause, "done for each");
        if let Some(o) = &m.object {
            let said = &self.text[o.span()];
            d = d.with_note(format!("`{said}` is read as the listed objects"));
        }
        self.diags.push(d);
        for (r, np) in nps {
            let mut rc = repeat(&m, r);
            rc.speaker = m.speaker;
            rc.neg = m.neg;
            rc.object = Some(np);
            pending.push(rc);
        }
    }

    /// Clauses said with a trailing "first" move, in the order said, before every clause
    /// said before them (`N0105` for each one that moves).
    fn do_first(&mut self, pending: &mut Vec<PendingClause>) {
        let mut front = 0;
        for k in 0..pending.len() {
            if !pending[k].first {
                continue;
            }
            if k > front {
                // "the bowl belongs in the top drawer. open that drawer first": what the
                // clauses it now comes before name was still said before it, so it is
                // context that its pronouns and demonstratives may point back at.
                for jumped in &pending[front..k] {
                    let places = jumped.comps.iter().filter_map(|c| c.np.as_ref());
                    let said: Vec<NounPhrase> =
                        jumped.object.iter().chain(places).cloned().collect();
                    self.mentions.extend(said);
                }
                let c = pending.remove(k);
                let span = self.span_of(c.start, c.end);
                let before = self.span_of(pending[front].start, pending[front].end);
                self.diags.push(
                    Diagnostic::new(
                        Code::DoneFirst,
                        format!(
                            "`{}` is said to come first: it is done before `{}`",
                            &self.text[span.clone()],
                            &self.text[before.clone()]
                        ),
                    )
                    .at(self.source, span, "done first")
                    .with_label(self.source, before, "done after it")
                    .with_note("what the clauses said before it name is context for it"),
                );
                pending.insert(front, c);
            }
            front += 1;
        }
    }

    pub(super) fn example(&self) -> String {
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

    /// A `pre_sub` or `main` pair: its clauses in execution order.
    pub(super) fn unit(&mut self, inner: Pair<'_, Rule>) -> Vec<PendingClause> {
        let mut order = tag::AFTER;
        let mut sub = Vec::new();
        let mut mains: Vec<PendingClause> = Vec::new();
        let mut purposes: Vec<PendingClause> = Vec::new();
        for c in inner.into_inner() {
            match c.as_rule() {
                Rule::purpose => {
                    for d in c.into_inner() {
                        if d.as_rule() == Rule::clause {
                            let mut pc = self.clause(d);
                            pc.purpose = true;
                            purposes.push(pc);
                        }
                    }
                }
                Rule::order => order = self.toks[c.as_span().start()].tag,
                Rule::sub => sub.push(self.clause(c)),
                Rule::clause => {
                    let c = self.clause(c);
                    mains.extend(split_coverb(c));
                }
                Rule::bare => {
                    let mut pc = self.clause(c);
                    pc.implied = true;
                    mains.push(pc);
                }
                Rule::gapped => {
                    if let Some((v, implied)) = mains.last().map(|m| (m.verb, m.implied)) {
                        let mut g = self.gapped(c, v);
                        g.implied = implied;
                        g.passive = self.toks[v].tag == tag::STATE;
                        if g.comps.is_empty() {
                            g.verb = self.copula_of(v);
                        }
                        mains.push(g);
                    }
                }
                Rule::gapped_obj => {
                    if let Some(prev) = mains.last() {
                        let mut g = self.gapped_object(c, prev);
                        g.passive = self.toks[prev.verb].tag == tag::STATE;
                        mains.push(g);
                    }
                }
                Rule::appos => {
                    let i = c.as_span().end() - 1;
                    self.appositive(i, mains.last());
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
        let mut out = if order == tag::BEFORE {
            mains.extend(sub);
            mains
        } else {
            sub.extend(mains);
            sub
        };
        for pc in purposes {
            if let Some(pc) = self.complete_by_purpose(out.last_mut(), pc) {
                out.push(pc);
            }
        }
        out
    }

    /// "put the moka pots on the stove: both of them": a plural pronoun at token `i` after a
    /// clause with a plural object restates it (`N0106`); any other pronoun there cannot be
    /// placed (`E0104`).
    fn appositive(&mut self, i: usize, clause: Option<&PendingClause>) {
        let plural = |np: &NounPhrase| match np {
            NounPhrase::Pronoun { plural, .. } => *plural,
            NounPhrase::Description(d) => d.plural,
            NounPhrase::Conjunction { .. } => true,
        };
        let restates =
            plural(&self.pronoun(i)) && clause.and_then(|c| c.object.as_ref()).is_some_and(plural);
        let w = self.text_of(i);
        let d = if restates {
            Diagnostic::new(
                Code::Restated,
                format!("`{w}` repeats the object said before"),
            )
            .at(self.source, self.span(i), "said again: nothing more to do")
        } else {
            Diagnostic::new(
                Code::UnexpectedWords,
                format!("cannot place `{w}` in the clause before it"),
            )
            .at(self.source, self.span(i), "not understood here")
            .with_help("say what it stands for with a verb of its own, or leave it out")
        };
        self.diags.push(d);
    }

    /// "nudge the cube until it drops into the drawer": a stated result about the means'
    /// own object (a pronoun) whose complements the means lacks says where the means takes
    /// it, as "nudge the cube into the drawer" does; the purpose clause goes into the means
    /// (`N0104`). Any other purpose clause is returned, to be compiled after its means.
    fn complete_by_purpose(
        &mut self,
        means: Option<&mut PendingClause>,
        pc: PendingClause,
    ) -> Option<PendingClause> {
        let Some(m) = means else {
            return Some(pc);
        };
        let stated = matches!(self.toks[pc.verb].tag, tag::MODAL | tag::STATE);
        let about_it = matches!(pc.object, Some(NounPhrase::Pronoun { plural: false, .. }));
        if !(stated && about_it && m.object.is_some() && m.comps.is_empty() && !pc.comps.is_empty())
        {
            return Some(pc);
        }
        let said = self.text[self.span_of(pc.start, pc.end)].to_string();
        let verb = self.text_of(m.verb);
        self.diags.push(
            Diagnostic::new(
                Code::PurposeRead,
                format!("`{said}` says where `{verb}` takes its object"),
            )
            .at(
                self.source,
                self.span_of(pc.start, pc.end),
                "read as the destination",
            ),
        );
        m.comps = pc.comps;
        m.particles.extend(pc.particles);
        m.end = pc.end;
        None
    }

    pub(super) fn clause(&mut self, p: Pair<'_, Rule>) -> PendingClause {
        let s = p.as_span();
        let mut rc = PendingClause::new(s.start()..s.end(), s.start());
        rc.speaker = self.entry(s.start()).is_some_and(|e| e.speaker);
        for c in p.into_inner() {
            match c.as_rule() {
                Rule::neg => rc.neg = Some(c.as_span().start()),
                Rule::coverb => rc.coverb = Some(c.as_span().end() - 1),
                Rule::verb | Rule::gerund => {
                    rc.verb = c.as_span().start();
                    rc.start = rc.verb;
                }
                // A stated goal: the copula is the verb unless a state word follows it.
                Rule::copula | Rule::modal | Rule::state => rc.verb = c.as_span().start(),
                Rule::ptcl => rc.particles.push(c.as_span().start()),
                Rule::np => rc.object = Some(self.np(c)),
                Rule::comp => self.comp(c, &mut rc),
                Rule::scomp => self.subject_comp(c, &mut rc),
                Rule::trail => self.trail(c.as_span().start(), &mut rc),
                _ => {}
            }
        }
        rc
    }

    /// "open the drawer first": the clause goes before the ones said before it. Another
    /// ordinal closing a clause ("open the drawer second") is reported.
    fn trail(&mut self, i: usize, rc: &mut PendingClause) {
        if self.number(i) == 1 {
            rc.first = true;
            return;
        }
        let w = self.text_of(i);
        self.diags.push(
            Diagnostic::new(
                Code::UnexpectedWords,
                format!("cannot place `{w}` in the clause before it"),
            )
            .at(self.source, self.span(i), "not understood here")
            .with_help("say the order with `first`, `then`, `before` or `after`"),
        );
    }

    /// The noun phrase (with its relatives) a context sentence starting at token `a`
    /// begins with becomes a mention ("the bowl on the stove will get hot").
    pub(super) fn context_mention(&mut self, a: usize) {
        if a > self.tags.len() {
            return;
        }
        let masked = ".".repeat(a) + &self.tags[a..];
        let Ok(mut pairs) = Tags::parse(Rule::mention, &masked) else {
            return;
        };
        let Some(m) = pairs.next() else {
            return;
        };
        let mut rc = PendingClause::new(a..a, a);
        for c in m.into_inner() {
            match c.as_rule() {
                Rule::np => rc.object = Some(self.np(c)),
                Rule::scomp => self.subject_comp(c, &mut rc),
                _ => {}
            }
        }
        self.mentions.extend(rc.object);
    }

    /// A complement of a stated goal's subject ("the bowl *next to the plate* should go on
    /// the plate"): a relative of the subject, not of the clause.
    fn subject_comp(&mut self, p: Pair<'_, Rule>, rc: &mut PendingClause) {
        let pending = self.pending_comp(p);
        let comp = self.complement(pending);
        if let Some(subject) = rc.object.as_mut() {
            super::phrases::attach_to(subject, comp);
        }
    }

    /// A topic set off by a comma ("the bowl on top of the cabinet, put it on the plate")
    /// is what a singular pronoun object of the next clause stands for: the clause takes
    /// it as its object, and the context note says so. Otherwise it stays a context
    /// mention.
    fn take_topic(&mut self, after: &mut [Piece], topic: NounPhrase) {
        let next = after.iter_mut().find_map(|p| match p {
            Piece::Unit(cls) => cls.iter_mut().min_by_key(|c| c.start),
            _ => None,
        });
        let Some(clause) =
            next.filter(|c| matches!(c.object, Some(NounPhrase::Pronoun { plural: false, .. })))
        else {
            self.mentions.push(topic);
            return;
        };
        let Some(NounPhrase::Pronoun { word, .. }) = clause.object.replace(topic) else {
            return;
        };
        if let Some(d) = self
            .diags
            .iter_mut()
            .rev()
            .find(|d| d.code == Code::ContextSentence)
        {
            d.notes.push(format!(
                "`{}` in the clause after it stands for it",
                word.text
            ));
        }
    }

    pub(super) fn gapped(&mut self, p: Pair<'_, Rule>, verb: usize) -> PendingClause {
        let s = p.as_span();
        let mut rc = PendingClause::new(s.start()..s.end(), verb);
        for c in p.into_inner() {
            match c.as_rule() {
                Rule::np => {
                    rc.start = c.as_span().start();
                    rc.object = Some(self.np(c));
                }
                Rule::comp => self.comp(c, &mut rc),
                Rule::ptcl => rc.particles.push(c.as_span().start()),
                _ => {}
            }
        }
        rc
    }

    /// The verb a gapped clause with particles alone takes from the clause before, whose
    /// verb is at `v`: the copula before a state word ("the mug should be *put* in the
    /// microwave, and then the microwave closed" says "should be ... closed"), else `v`.
    fn copula_of(&self, v: usize) -> usize {
        if self.toks[v].tag != tag::STATE {
            return v;
        }
        (v.saturating_sub(2)..v)
            .rev()
            .find(|&k| matches!(self.toks[k].tag, tag::COPULA | tag::MODAL))
            .unwrap_or(v)
    }

    /// "..., then the cheese": a new object for the verb, complements and particles of
    /// the clause before.
    fn gapped_object(&mut self, p: Pair<'_, Rule>, prev: &PendingClause) -> PendingClause {
        let s = p.as_span();
        let mut rc = repeat(prev, s.start()..s.end());
        for c in p.into_inner() {
            if c.as_rule() == Rule::np {
                rc.start = c.as_span().start();
                rc.object = Some(self.np(c));
            }
        }
        rc
    }

    pub(super) fn comp(&mut self, p: Pair<'_, Rule>, rc: &mut PendingClause) {
        let c = self.pending_comp(p);
        rc.comps.push(c);
    }

    /// A `comp` or `scomp` pair: its relation token (where it starts) and noun phrase.
    fn pending_comp(&mut self, p: Pair<'_, Rule>) -> PendingComplement {
        let rel = p.as_span().start();
        let np = p
            .into_inner()
            .find(|c| matches!(c.as_rule(), Rule::cnp | Rule::snp))
            .map(|c| self.np(c));
        PendingComplement { rel, np }
    }
}

/// A clause over the tokens `range` with the verb, complements and particles of `prev` (and
/// no object yet): "..., then the cheese" and listed objects.
fn repeat(prev: &PendingClause, range: std::ops::Range<usize>) -> PendingClause {
    let mut rc = PendingClause::new(range, prev.verb);
    rc.implied = prev.implied;
    rc.comps = prev
        .comps
        .iter()
        .map(|c| PendingComplement {
            rel: c.rel,
            np: c.np.clone(),
        })
        .collect();
    rc.particles = prev.particles.clone();
    rc
}

/// "grab and raise the cube": the first verb's clause with the object alone, then the
/// second verb's with the object and everything after it.
fn split_coverb(mut c: PendingClause) -> Vec<PendingClause> {
    let Some(second) = c.coverb.take() else {
        return vec![c];
    };
    let first = PendingClause {
        start: c.start,
        end: second,
        verb: c.verb,
        coverb: None,
        shares_object: true,
        purpose: false,
        first: false,
        implied: false,
        speaker: false,
        passive: false,
        neg: c.neg,
        object: c.object.clone(),
        comps: Vec::new(),
        particles: Vec::new(),
    };
    c.start = second;
    c.verb = second;
    vec![first, c]
}
