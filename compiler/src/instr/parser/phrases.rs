//! Noun phrases: quantifiers, pronouns, conjunctions, descriptions with their `of` tails
//! (each `of` nesting in the one before), and possessives read as `of` chains written the
//! other way round ("the cabinet's top drawer" = "top drawer of the cabinet").

use super::builder::{Rule, TreeBuilder};
use crate::instr::ast::{Complement, Description, NounPhrase, Quantifier, Word};
use crate::instr::index::tag;
use pest::iterators::Pair;

impl<'a> TreeBuilder<'a> {
    pub(super) fn np(&mut self, p: Pair<'_, Rule>) -> NounPhrase {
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
                Rule::list | Rule::clist | Rule::slist => {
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

    pub(super) fn pronoun(&self, i: usize) -> NounPhrase {
        let plural = self.entry(i).and_then(|e| e.pronoun).unwrap_or(false);
        NounPhrase::Pronoun {
            word: self.word(i),
            plural,
        }
    }

    pub(super) fn desc(&mut self, p: Pair<'_, Rule>) -> NounPhrase {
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
                    part: false,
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
                part: false,
            };
            push_relative(&mut base, c);
        }
        NounPhrase::Description(base)
    }

    pub(super) fn flat(&mut self, p: Pair<'_, Rule>) -> Description {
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
    pub(super) fn possessives(&self, d: &mut Description, marks: &[(usize, usize)]) {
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
                    part: false,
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
                    part: false,
                },
            );
        }
    }
}

/// A plural-looking head noun ("pots", "boxes"; not "glass", "bus").
pub(super) fn plural_head(w: &str) -> bool {
    w.len() > 3
        && w.ends_with('s')
        && !w.ends_with("ss")
        && !w.ends_with("us")
        && !w.ends_with("is")
}

pub(super) fn push_relative(d: &mut Description, c: Complement) {
    if let Some(np) = &c.np {
        d.span.end = d.span.end.max(np.span().end);
    }
    d.span.end = d.span.end.max(c.span.end);
    d.relatives.push(c);
}

/// Make `c` a relative of `np` (of the last conjunct of a coordination; a pronoun takes
/// none).
pub(super) fn attach_to(np: &mut NounPhrase, c: Complement) {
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
