//! The route for verbs: a clause that starts with a word the lexicon does not have
//! (`E0101`) is ranked against each verb class of the lexicon (its phrases, and the
//! WordNet synonyms and glosses of `knowledge verb` statements). The driver keeps an
//! accepted assumption only when the instruction then parses without a clause error,
//! and reports it as `W0203`.

use super::describe::words;
use super::{Decision, Option_, Route};
use crate::diag::{Code, Diagnostic, Fix, Severity, SourceId, Span};
use crate::instr::ast::Instruction;
use crate::instr::Parser;
use crate::vocab::{KnowledgeOf, Vocabulary};
use std::sync::Arc;

/// The description of verb class `class`: "put, place, set ... . put into a certain place".
pub fn class_description(vocab: &Vocabulary, class: &str) -> String {
    let mut names: Vec<&str> = Vec::new();
    let phrases = vocab
        .lexicon
        .verbs
        .iter()
        .find(|c| c.class == class)
        .map(|c| c.phrases.as_slice())
        .unwrap_or(&[]);
    let know = vocab.knowledge(KnowledgeOf::Verb, class);
    for p in phrases
        .iter()
        .chain(know.iter().flat_map(|k| k.synonyms.iter()))
    {
        if !names.contains(&p.as_str()) {
            names.push(p);
        }
    }
    let mut text = names.join(", ");
    if let Some(g) = know.and_then(|k| k.glosses.first()) {
        text.push_str(": ");
        text.push_str(g);
    }
    text
}

/// Rank the verb classes for `word` (as written); `None` when the encoder failed.
pub fn rank_verb(route: &Route, vocab: &Vocabulary, word: &str) -> Option<Decision> {
    let said = words(word);
    let options: Vec<Option_> = vocab
        .lexicon
        .verbs
        .iter()
        .map(|c| {
            let synonym = vocab
                .knowledge(KnowledgeOf::Verb, &c.class)
                .is_some_and(|k| k.synonyms.iter().any(|s| words(s) == said));
            Option_ {
                key: c.class.clone(),
                group: c.class.clone(),
                description: class_description(vocab, &c.class),
                lexical: if synonym { 1.0 } else { 0.0 },
            }
        })
        .collect();
    route
        .decide(&word.to_lowercase(), &options, route.verbs)
        .ok()
}

/// A parse redone with verbs the route assumed.
pub struct Reparsed {
    /// The parser over the lexicon with the assumed verbs (lower with it too).
    pub parser: Arc<Parser>,
    pub syntax: Instruction,
    /// The new parse's diagnostics, with a `W0203` per assumption.
    pub diags: Vec<Diagnostic>,
}

/// How many verb classes a rejected ranking offers as fixes.
const SUGGESTIONS: usize = 2;

fn clause_errors(diags: &[Diagnostic]) -> usize {
    diags
        .iter()
        .filter(|d| d.severity == Severity::Error && d.code.as_str().starts_with("E01"))
        .count()
}

/// The verb route over a parse of `text` whose diagnostics are `diags`: each unknown verb
/// (`E0101`) is ranked against the verb classes. When some are accepted and the
/// instruction, parsed again with them, has fewer clause errors (`E01xx`) and none at an
/// assumed word, that parse is returned. Otherwise `diags` keeps its errors, and each
/// `E0101` gains the route's best classes as a note and fixes.
pub fn verb_route(
    route: &Route,
    vocab: &Vocabulary,
    text: &str,
    source: SourceId,
    diags: &mut [Diagnostic],
) -> Option<Reparsed> {
    let mut assumed: Vec<(usize, String, String, Decision)> = Vec::new(); // diag, word, class
    for (i, d) in diags.iter_mut().enumerate() {
        if d.code != Code::UnknownVerb {
            continue;
        }
        let Some(span) = d.primary.as_ref().map(|l| l.span.clone()) else {
            continue;
        };
        let Some(word) = text.get(span.clone()) else {
            continue;
        };
        let Some(decision) = rank_verb(route, vocab, word) else {
            continue;
        };
        match decision.best() {
            Some(b) if decision.accepted => {
                let class = b.key.clone();
                assumed.push((i, word.to_lowercase(), class, decision));
            }
            _ => suggest(d, source, span, vocab, &decision),
        }
    }
    if assumed.is_empty() {
        return None;
    }
    let mut extended = vocab.clone();
    for (_, word, class, _) in &assumed {
        if let Some(c) = extended
            .lexicon
            .verbs
            .iter_mut()
            .find(|c| &c.class == class)
        {
            c.phrases.push(word.clone());
        }
    }
    let parser = Arc::new(Parser::new(&extended));
    let (syntax, mut new_diags) = parser.parse(text, source);
    let spans: Vec<Span> = assumed
        .iter()
        .filter_map(|(i, ..)| diags[*i].primary.as_ref().map(|l| l.span.clone()))
        .collect();
    let error_at_word = new_diags.iter().any(|d| {
        d.severity == Severity::Error
            && d.primary.as_ref().is_some_and(|l| {
                spans
                    .iter()
                    .any(|s| s.start < l.span.end && l.span.start < s.end)
            })
    });
    if error_at_word || clause_errors(&new_diags) >= clause_errors(diags) {
        for (i, word, class, decision) in &assumed {
            let note = format!(
                "the semantic route read `{word}` as the verb class `{class}` ({}), but the instruction does not parse with it either",
                decision.explain()
            );
            let d = &mut diags[*i];
            d.notes.push(note);
        }
        return None;
    }
    for ((_, word, class, decision), span) in assumed.iter().zip(&spans) {
        let example = vocab
            .lexicon
            .verbs
            .iter()
            .find(|c| &c.class == class)
            .and_then(|c| c.phrases.first())
            .cloned()
            .unwrap_or_else(|| class.clone());
        let d = Diagnostic::new(
            Code::SemanticVerb,
            format!("assumed `{word}` means `{example}` (verb class `{class}`)"),
        )
        .at(source, span.clone(), "read by the semantic route")
        .with_note(decision.accepted_note(&route.model()))
        .with_fix(source, span.clone(), example.clone(), "say");
        new_diags.insert(0, d);
    }
    Some(Reparsed {
        parser,
        syntax,
        diags: new_diags,
    })
}

/// Add a rejected ranking's best classes to an `E0101`.
fn suggest(
    d: &mut Diagnostic,
    source: SourceId,
    span: Span,
    vocab: &Vocabulary,
    decision: &Decision,
) {
    let best: Vec<(String, String)> = decision
        .ranked
        .iter()
        .take(SUGGESTIONS)
        .filter_map(|s| {
            let c = vocab.lexicon.verbs.iter().find(|c| c.class == s.key)?;
            Some((
                c.phrases.first()?.clone(),
                format!("`{}` ({:.2})", s.key, s.score),
            ))
        })
        .collect();
    if best.is_empty() {
        return;
    }
    let listed: Vec<&str> = best.iter().map(|b| b.1.as_str()).collect();
    d.notes.push(format!(
        "the semantic route's best verb classes are {}: not assumed ({}; it needs a score of at least {:.2} and a lead of at least {:.2})",
        listed.join(", "),
        decision.explain(),
        decision.thresholds.accept,
        decision.thresholds.margin
    ));
    if d.fixes.is_empty() {
        for (phrase, _) in best {
            d.fixes.push(Fix {
                source,
                span: span.clone(),
                replacement: phrase,
                message: "did you mean".into(),
            });
        }
    }
}
