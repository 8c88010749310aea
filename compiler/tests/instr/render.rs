//! Readable renderings of parse and lowering results, for snapshots and comparisons.

use nsvla_compiler::diag::{render, Diagnostic, Sources};
use nsvla_compiler::instr::{ast::*, Parser};
use nsvla_compiler::vocab::Vocabulary;
use std::sync::Arc;

/// stdlib's vocabulary: primitives from stdlib/primitives.nsv, the lexicon from
/// stdlib/lexicon.nsv.
pub fn vocab() -> &'static Vocabulary {
    &nsvla_compiler::stdlib::get().vocab
}

/// The instruction parser for stdlib's lexicon (compiled once per process).
pub fn parser() -> Arc<Parser> {
    nsvla_compiler::driver::stdlib_parser()
}

/// `(the akita black bowl [between (and (the plate) (the ramekin))])`; `*` marks plural,
/// `#n` an ordinal, `both:` / `all:` / `n:` a quantifier.
pub fn np(n: &NounPhrase) -> String {
    match n {
        NounPhrase::Pronoun { word, plural } => {
            format!("{}{}", word.text, if *plural { "*" } else { "" })
        }
        NounPhrase::Conjunction { items, .. } => {
            format!(
                "(and {})",
                items.iter().map(np).collect::<Vec<_>>().join(" ")
            )
        }
        NounPhrase::Description(d) => {
            let mut parts: Vec<String> = Vec::new();
            match d.quantifier {
                Some(Quantifier::Both) => parts.push("both:".into()),
                Some(Quantifier::All) => parts.push("all:".into()),
                Some(Quantifier::Count(n)) => parts.push(format!("{n}:")),
                None => {}
            }
            if let Some(det) = &d.determiner {
                parts.push(det.text.clone());
            }
            if let Some((n, _)) = d.ordinal {
                parts.push(format!("#{n}"));
            }
            parts.extend(d.words.iter().map(|w| w.text.clone()));
            for r in &d.relatives {
                parts.push(format!(
                    "[{} {}]",
                    r.relation,
                    r.np.as_ref().map(np).unwrap_or_else(|| "-".into())
                ));
            }
            format!("({}{})", parts.join(" "), if d.plural { "*" } else { "" })
        }
    }
}

pub fn step(s: &DraftStep) -> String {
    let mut out = s.op.clone();
    for a in &s.args {
        let v = match &a.value {
            ArgValue::Np { np: n, .. } => np(n),
            ArgValue::Keyword { word, .. } => format!(":{word}"),
            ArgValue::Missing => "?".into(),
        };
        out.push_str(&format!(" {}={v}", a.slot));
    }
    out
}

pub struct Run {
    pub ins: Instruction,
    pub steps: Vec<DraftStep>,
    pub diags: Vec<Diagnostic>,
    pub sources: Sources,
}

pub fn run(text: &str) -> Run {
    let mut sources = Sources::new();
    let id = sources.add("<instruction>", text);
    let parser = parser();
    let (ins, mut diags) = parser.parse(text, id);
    let (steps, more) = parser.lower(&ins, vocab(), id);
    diags.extend(more);
    Run {
        ins,
        steps,
        diags,
        sources,
    }
}

impl Run {
    /// The steps, one per line.
    pub fn summary(&self) -> String {
        self.steps.iter().map(step).collect::<Vec<_>>().join("\n")
    }
    pub fn ops(&self) -> Vec<&str> {
        self.steps.iter().map(|s| s.op.as_str()).collect()
    }
    pub fn codes(&self) -> Vec<&str> {
        self.diags.iter().map(|d| d.code.as_str()).collect()
    }
    pub fn errors(&self) -> Vec<&Diagnostic> {
        self.diags.iter().filter(|d| d.is_error()).collect()
    }
    pub fn rendered(&self) -> String {
        render::to_text(&self.diags, &self.sources, Default::default())
    }
}

/// The snapshot text of one instruction: source, steps (readable, then as JSON),
/// diagnostics as the terminal shows them.
pub fn report(text: &str) -> String {
    let r = run(text);
    let mut out = format!("> {text}\n");
    for s in &r.steps {
        out.push_str(&format!("  {}\n", step(s)));
    }
    for s in &r.steps {
        out.push_str(&format!(
            "  json {}\n",
            serde_json::to_string(s).expect("steps serialise")
        ));
    }
    let diags = r.rendered();
    for line in diags.lines() {
        out.push_str(&format!("  | {}\n", line.trim_end()));
    }
    out
}
