//! What is not a clause: each junk run of the grammar explained on its own (unsupported
//! constructs such as negation, conditions and `or`; a dangling connective, determiner or
//! preposition; words the clause before cannot take; no verb, or an unknown one with
//! did-you-mean over the lexicon's verbs; context sentences), so that one run reports
//! every problem and keeps every clause around them.

use super::builder::TreeBuilder;
use crate::diag::{Code, Diagnostic, Span};
use crate::instr::index::{class, tag};

/// Constructs the language does not have: the first marker word explains the run.
/// (marker, code, message with `{w}` for the word, label, help, whether the rest of the run
/// is labelled as left out)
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

/// Where a junk run stands among the pieces of the instruction.
#[derive(Clone, Copy)]
pub(super) struct JunkContext {
    /// Right after a clause (which could not be read to its end).
    pub(super) adjacent: bool,
    /// Before every clause of the instruction.
    pub(super) leading: bool,
    /// Some clause comes after it.
    pub(super) unit_after: bool,
    /// The instruction has a clause somewhere.
    pub(super) any_unit: bool,
}

impl<'a> TreeBuilder<'a> {
    /// Explain the junk run of tokens `a..b` with one diagnostic.
    pub(super) fn junk(&mut self, a: usize, b: usize, at: JunkContext) {
        let span = self.span_of(a, b);
        let tags = self.tags.as_bytes()[a..b].to_vec();
        if self.unsupported(a, &tags, &span) {
            return;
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
        if at.adjacent {
            self.after_clause(a, b, &tags, span);
            return;
        }
        self.without_clause(a, &tags, span, at);
    }

    /// A construct the language does not have ([`UNSUPPORTED`]); false if there is none.
    fn unsupported(&mut self, a: usize, tags: &[u8], span: &Span) -> bool {
        for (marker, code, message, label, help, rest) in UNSUPPORTED {
            let Some(i) = tags.iter().position(|&x| x == marker).map(|i| a + i) else {
                continue;
            };
            let w = self.text_of(i);
            let mut d = Diagnostic::new(code, message.replace("{w}", &w))
                .at(self.source, self.span(i), label)
                .with_help(help);
            if rest {
                d = d.with_label(self.source, span.clone(), "this part is left out");
            }
            self.diags.push(d);
            return true;
        }
        false
    }

    /// Junk right after a clause: words the clause could not take.
    fn after_clause(&mut self, a: usize, b: usize, tags: &[u8], span: Span) {
        let first = tags[0];
        let det_alone = is_np_start(first) && !tags.get(1).is_some_and(|&t| is_wordish(t));
        if det_alone {
            let w = self.text_of(a);
            self.diags.push(
                Diagnostic::new(
                    Code::IncompleteNounPhrase,
                    format!("`{w}` is not followed by a noun"),
                )
                .at(self.source, self.span(a), "expected a noun after this"),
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
            let quoted = format!("`{}`", &self.text[span.clone()]);
            self.diags.push(
                Diagnostic::new(
                    Code::UnexpectedWords,
                    format!("cannot place {quoted} in the clause before it"),
                )
                .at(self.source, span, "not understood here")
                .with_help("start a new clause with `and` and a verb, or rephrase"),
            );
        }
    }

    /// Junk that is a sentence of its own: no verb, an unknown verb, or context.
    fn without_clause(&mut self, a: usize, tags: &[u8], span: Span, at: JunkContext) {
        let first = tags[0];
        let quoted = format!("`{}`", &self.text[span.clone()]);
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
        let existential = first == tag::WORD && self.entry(a).is_some_and(|e| e.existential);
        if existential && at.unit_after {
            // "there's a bowl next to the ramekin. put it on the plate."
            self.context_mention(a + 1);
            self.context_note(span);
            return;
        }
        // A one-word sentence before the request ("too bright. flip the switch") is not an
        // unknown verb: nothing follows it.
        let one_word = tags.len() == 1 && at.leading && at.unit_after;
        if first == tag::WORD && at.leading && at.unit_after && self.after_let_us(a) {
            // "let's heat the bowl up. put it on the stove": a proposal the rest carries out.
            let w = self.text_of(a);
            self.diags.push(
                Diagnostic::new(
                    Code::ProposalAsPurpose,
                    format!("{quoted}: `{w}` is not a verb the lexicon knows; read as what the rest is for"),
                )
                .at(self.source, span, "no step of its own")
                .with_note("the plan does only what the sentences after it ask"),
            );
            self.context_mention(a + 1);
            return;
        }
        if first == tag::WORD && !one_word {
            let w = self.text_of(a);
            let suggestion = self.suggest(&w);
            let imperative = tags.get(1).is_some_and(|&t| is_np_start(t));
            if imperative || suggestion.is_some() || !at.any_unit {
                self.unknown_verb(a, suggestion);
                return;
            }
        }
        if !at.unit_after && at.any_unit && self.restates(a, tags.len()) {
            // "slide the door to the left. not to the right, to the left."
            self.diags.push(
                Diagnostic::new(
                    Code::Restated,
                    format!("{quoted} repeats what the instruction said before"),
                )
                .at(self.source, span, "said again: nothing more to do"),
            );
            return;
        }
        // "..., the bowl right next to the plate, put that on the plate": a noun phrase
        // set off by a comma before a clause is its topic, wherever it stands.
        if at.unit_after && self.dislocated(a, tags) {
            let before = self.mentions.len();
            self.context_mention(a);
            if self.mentions.len() > before {
                self.topic = self.mentions.pop();
            }
            self.context_note(span);
            return;
        }
        if at.leading && at.unit_after {
            self.context_mention(a);
            self.context_note(span);
            return;
        }
        self.no_verb(span);
    }

    /// `E0102` for the words at `span`, which have no verb.
    pub(super) fn no_verb(&mut self, span: Span) {
        let quoted = format!("`{}`", one_line(&self.text[span.clone()]));
        self.diags.push(
            Diagnostic::new(Code::NoVerb, format!("{quoted} has no action verb"))
                .at(self.source, span, "no verb")
                .with_help(format!(
                    "start the clause with a verb: {}",
                    self.verb_examples()
                )),
        );
    }

    /// Do the words "let us" ("let's") come right before token `a`?
    fn after_let_us(&self, a: usize) -> bool {
        let f = self.toks[a].first as usize;
        let word = |k: usize| self.lexed.text(&self.lexed.tokens[k]).to_lowercase();
        f >= 2 && word(f - 2) == "let" && word(f - 1) == "us"
    }

    /// Are the junk `tags` from token `a` a noun phrase that a comma ends ("the bowl on
    /// the plate, put it ...")?
    fn dislocated(&self, a: usize, tags: &[u8]) -> bool {
        let comma = tags.last() == Some(&tag::COMMA)
            || self.tags.as_bytes().get(a + tags.len()) == Some(&tag::COMMA);
        comma && is_np_start(tags[0])
    }

    /// `N0101` for the context sentence at `span`.
    fn context_note(&mut self, span: Span) {
        let quoted = format!("`{}`", &self.text[span.clone()]);
        self.diags.push(
            Diagnostic::new(
                Code::ContextSentence,
                format!("{quoted} asks for no action: read as context"),
            )
            .at(self.source, span, "context, not an action"),
        );
    }

    /// Do the `n` tokens from `a` (a phrase: a noun phrase or a complement, at least two
    /// tokens) repeat, word for word, tokens said before them?
    fn restates(&self, a: usize, n: usize) -> bool {
        let phrase = self.tags.as_bytes()[a];
        let words = self.toks[a + n - 1].last - self.toks[a].first;
        if words < 2 || !(is_np_start(phrase) || matches!(phrase, tag::RELATION | tag::PARTICLE)) {
            return false;
        }
        let same = |j: usize| (0..n).all(|k| self.text_of(j + k) == self.text_of(a + k));
        (0..a.saturating_sub(n - 1)).any(|j| j + n <= a && same(j))
    }

    pub(super) fn verb_examples(&self) -> String {
        let mut seen = Vec::new();
        for (p, c) in &self.ix.verb_phrases {
            // A prohibition ("leave"), an approach ("head over to") or a wish ("i need")
            // is not an example of an action verb.
            let name = self.ix.class_name(*c);
            if name == class::LEAVE_ALONE || name == class::APPROACH || name == class::WANT {
                continue;
            }
            if !seen.iter().any(|(_, k)| k == c) {
                seen.push((p.as_str(), *c));
            }
        }
        seen.iter()
            .map(|(p, _)| format!("`{p}`"))
            .collect::<Vec<_>>()
            .join(", ")
    }

    pub(super) fn unknown_verb(&mut self, i: usize, suggestion: Option<String>) {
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
    pub(super) fn suggest(&self, w: &str) -> Option<String> {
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

/// `text` with each run of whitespace (line breaks included) as one space: a quotation in a
/// message stays on one line.
pub(super) fn one_line(text: &str) -> String {
    text.split_whitespace().collect::<Vec<_>>().join(" ")
}

pub(super) fn is_np_start(t: u8) -> bool {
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
