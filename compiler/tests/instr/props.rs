//! Properties: parsing and lowering never panic, and every span they report lies inside the
//! input on char boundaries.

use super::render::{run, Run};
use nsvla_compiler::diag::Span;
use nsvla_compiler::instr::ast::*;
use proptest::prelude::*;

fn np_spans(np: &NounPhrase, out: &mut Vec<Span>) {
    out.push(np.span());
    match np {
        NounPhrase::Pronoun { word, .. } => out.push(word.span.clone()),
        NounPhrase::Conjunction { items, .. } => items.iter().for_each(|i| np_spans(i, out)),
        NounPhrase::Description(d) => {
            out.extend(d.determiner.iter().map(|w| w.span.clone()));
            out.extend(d.ordinal.iter().map(|(_, s)| s.clone()));
            out.extend(d.words.iter().map(|w| w.span.clone()));
            for c in &d.relatives {
                out.push(c.span.clone());
                if let Some(n) = &c.np {
                    np_spans(n, out);
                }
            }
        }
    }
}

fn all_spans(r: &Run) -> Vec<Span> {
    let mut out = Vec::new();
    for c in &r.ins.clauses {
        out.push(c.span.clone());
        out.push(c.verb.span.clone());
        if let Some(o) = &c.object {
            np_spans(o, &mut out);
        }
        for k in &c.complements {
            out.push(k.span.clone());
            if let Some(n) = &k.np {
                np_spans(n, &mut out);
            }
        }
        out.extend(c.particles.iter().map(|p| p.span.clone()));
    }
    for s in &r.steps {
        out.push(s.span.clone());
        for a in &s.args {
            match &a.value {
                ArgValue::Np { np, .. } => np_spans(np, &mut out),
                ArgValue::Keyword { span, .. } => out.push(span.clone()),
                ArgValue::Missing => {}
            }
        }
    }
    for d in &r.diags {
        out.extend(d.primary.iter().map(|l| l.span.clone()));
        out.extend(d.secondary.iter().map(|l| l.span.clone()));
        out.extend(d.fixes.iter().map(|f| f.span.clone()));
    }
    out
}

fn check(text: &str) -> Result<(), TestCaseError> {
    let r = run(text);
    for s in all_spans(&r) {
        prop_assert!(
            s.start <= s.end && s.end <= text.len(),
            "span {s:?} outside {} bytes of {text:?}",
            text.len()
        );
        prop_assert!(
            text.is_char_boundary(s.start) && text.is_char_boundary(s.end),
            "span {s:?} splits a char of {text:?}"
        );
    }
    for c in &r.ins.clauses {
        prop_assert!(
            r.steps.iter().all(|s| s.clause < r.ins.clauses.len()),
            "step clause index out of range"
        );
        let _ = c;
    }
    // The same input gives the same output.
    let again = run(text);
    prop_assert_eq!(&again.summary(), &r.summary());
    prop_assert_eq!(again.codes(), r.codes());
    Ok(())
}

/// Pieces that make instruction-like strings: lexicon words, punctuation, apostrophes,
/// hyphens, numbers, multi-byte characters and odd whitespace.
const PIECES: &[&str] = &[
    "put",
    "pick",
    "up",
    "the",
    "a",
    "mug",
    "plate",
    "bowl",
    "on",
    "in",
    "inside",
    "to",
    "the",
    "left",
    "of",
    "right",
    "front",
    "next",
    "between",
    "and",
    "then",
    "after",
    "before",
    "once",
    "it",
    "them",
    "both",
    "all",
    "two",
    "2nd",
    "first",
    "one",
    "open",
    "close",
    "turn",
    "on",
    "off",
    "switch",
    "rotate",
    "push",
    "move",
    "please",
    "could",
    "you",
    "don't",
    "not",
    "if",
    "or",
    "robot's",
    "yellow-white",
    "top-left",
    "'",
    "-",
    ",",
    ";",
    ".",
    "!",
    "?",
    ":",
    "&",
    "putting",
    "opening",
    "é",
    "🙂",
    "\u{301}",
    "\t",
    "  ",
    "\n",
    "\"",
    "(",
    ")",
    "42",
    "99999999999",
    "that",
    "this one",
    "one",
    "from",
    "table",
    "center",
    "drawer",
    "of",
    "cabinet",
    "knob",
    "clockwise",
    "counter-clockwise",
    "ß",
    "İ",
];

fn pieces() -> impl Strategy<Value = String> {
    prop::collection::vec(
        (
            prop::sample::select(PIECES),
            prop::sample::select(&[" ", "", "  ", ", "][..]),
        ),
        0..24,
    )
    .prop_map(|v| v.into_iter().map(|(p, s)| format!("{p}{s}")).collect())
}

proptest! {
    #![proptest_config(ProptestConfig { cases: 512, ..ProptestConfig::default() })]

    #[test]
    fn arbitrary_text_never_panics_and_spans_are_sound(text in any::<String>()) {
        check(&text)?;
    }

    #[test]
    fn instruction_like_text_never_panics_and_spans_are_sound(text in pieces()) {
        check(&text)?;
    }
}

#[test]
fn very_long_input_is_cut_and_reported() {
    let text = "put the mug on the plate and ".repeat(300);
    let r = run(&text);
    assert!(r.codes().contains(&"E0112"), "{:?}", r.codes());
    check(&text).expect("spans");
}
