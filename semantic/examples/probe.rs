//! Probe for the design of the semantic route: how often does the right scene referent come
//! first when descriptive noun phrases ("the cooker", "the wicker container", "the white one
//! with a handle") are ranked against the referents of a LIBERO scene, by embeddings alone
//! and with simple lexical evidence?
//!
//! `cargo run --release -p nsvla-semantic --example probe [-- --verbose]`
//! (`$NSVLA_MODEL_DIR` or `models/all-minilm-l6-v2`). Phrases and scenes:
//! `semantic/probe/libero_descriptions.json`; referent knowledge: stdlib's categories (nouns,
//! attributes, doc comment) and the `knowledge` statements of `stdlib/wordnet.nsv`
//! (synonyms, hypernyms, gloss).
//!
//! This is a measurement, not the route: the weights below were set before running it and
//! are reported as they are.

use nsvla_compiler::semantic::describe::{self, words, Facts};
use nsvla_compiler::vocab::{Category, KnowledgeOf, Vocabulary};
use nsvla_semantic::{cosine, model_dir, Embedding, Encoder, DEFAULT_MODEL_DIR};
use serde::Deserialize;
use std::collections::{BTreeMap, HashMap};
use std::path::PathBuf;

#[derive(Deserialize)]
struct Probe {
    scenes: BTreeMap<String, Vec<String>>,
    phrases: Vec<ProbePhrase>,
}

#[derive(Deserialize)]
struct ProbePhrase {
    scene: String,
    text: String,
    target: String,
}

#[derive(Default, Clone)]
struct WnEntry {
    synonyms: Vec<String>,
    hypernyms: Vec<String>,
    gloss: Option<String>,
}

/// What the route knows of one category.
struct Knowledge {
    name: String,
    words_of_name: Vec<String>,
    nouns: Vec<String>,
    attrs: Vec<String>,
    colours: Vec<String>,
    wn: WnEntry,
    doc: Option<String>,
}

impl Knowledge {
    fn new(cat: &Category, wn: &WnEntry, colour_words: &[String]) -> Knowledge {
        let words_of_name: Vec<String> = cat
            .name
            .split('_')
            .filter(|w| w.chars().any(|c| c.is_alphabetic()))
            .map(str::to_string)
            .collect();
        let mut attrs = cat.attrs.clone();
        for w in &words_of_name {
            if !attrs.contains(w) {
                attrs.push(w.clone());
            }
        }
        let colours = attrs
            .iter()
            .filter(|a| colour_words.contains(a))
            .cloned()
            .collect();
        // The doc comment without measurements in brackets: "A small white bowl."
        let doc = cat.doc.as_ref().map(|d| {
            let mut out = String::new();
            let mut depth = 0;
            for c in d.chars() {
                match c {
                    '(' => depth += 1,
                    ')' => depth -= 1,
                    _ if depth == 0 => out.push(c),
                    _ => {}
                }
            }
            out.split_whitespace().collect::<Vec<_>>().join(" ")
        });
        Knowledge {
            name: cat.name.clone(),
            words_of_name,
            nouns: cat.nouns.clone(),
            attrs,
            colours,
            wn: wn.clone(),
            doc,
        }
    }

    /// One description string, as the compiler's route writes it.
    fn description(&self) -> String {
        describe::description(&self.facts())
    }

    /// Short strings, each one facet of the description; a phrase is scored by its best.
    fn facets(&self) -> Vec<String> {
        let mut out = vec![self.words_of_name.join(" ")];
        let head = self
            .nouns
            .first()
            .cloned()
            .unwrap_or_else(|| self.name.clone());
        out.push(format!("{} {}", self.attrs.join(" "), head));
        out.extend(self.nouns.iter().cloned());
        out.extend(self.wn.synonyms.iter().cloned());
        out.extend(self.wn.hypernyms.iter().take(3).cloned());
        if let Some(d) = &self.doc {
            out.push(d.clone());
        }
        if let Some(g) = &self.wn.gloss {
            out.push(format!("{head}: {g}"));
        }
        let mut seen = Vec::new();
        out.retain(|f| {
            let keep = !f.trim().is_empty() && !seen.contains(f);
            seen.push(f.clone());
            keep
        });
        out
    }
}

impl Knowledge {
    /// The facts the compiler's route reads (`nsvla_compiler::semantic::describe`).
    fn facts(&self) -> Facts {
        Facts {
            name: self.words_of_name.join(" "),
            doc: self.doc.clone(),
            nouns: self.nouns.clone(),
            synonyms: self.wn.synonyms.clone(),
            hypernyms: self.wn.hypernyms.clone(),
            attrs: self.attrs.clone(),
            colours: self.colours.clone(),
            glosses: self.wn.gloss.iter().cloned().collect(),
            ..Facts::default()
        }
    }
}

fn contains_seq(hay: &[String], needle: &[String]) -> bool {
    !needle.is_empty() && hay.windows(needle.len()).any(|w| w == needle)
}

/// Lexical evidence, as the compiler's route computes it.
fn lexical(phrase: &[String], k: &Knowledge, colour_words: &[String]) -> f32 {
    describe::lexical(phrase, &k.facts(), colour_words)
}

const LEX_WEIGHT: f32 = 0.1;

/// Whether stdlib's nouns and colours alone single the target out (the grammar route's
/// grounding, roughly): the referents whose noun the phrase says, less those whose colours
/// a said colour contradicts.
fn nouns_resolve(
    phrase: &[String],
    scene: &[&Knowledge],
    target: &str,
    colour_words: &[String],
) -> bool {
    let said_colours: Vec<&String> = phrase.iter().filter(|w| colour_words.contains(w)).collect();
    let hits: Vec<&str> = scene
        .iter()
        .filter(|k| k.nouns.iter().any(|n| contains_seq(phrase, &words(n))))
        .filter(|k| said_colours.iter().all(|c| k.colours.contains(c)))
        .map(|k| k.name.as_str())
        .collect();
    hits == [target]
}

struct Ranked {
    best: String,
    score: f32,
    margin: f32,
}

fn rank(scores: &[(String, f32)]) -> Ranked {
    let mut s = scores.to_vec();
    s.sort_by(|a, b| b.1.total_cmp(&a.1).then_with(|| a.0.cmp(&b.0)));
    Ranked {
        best: s[0].0.clone(),
        score: s[0].1,
        margin: s[0].1 - s.get(1).map_or(f32::NEG_INFINITY, |x| x.1),
    }
}

fn main() {
    let verbose = std::env::args().any(|a| a == "--verbose");
    let root = PathBuf::from(concat!(env!("CARGO_MANIFEST_DIR"), "/.."));
    let probe: Probe = serde_json::from_str(
        &std::fs::read_to_string(root.join("semantic/probe/libero_descriptions.json")).unwrap(),
    )
    .unwrap();
    let dir = model_dir(&root.join(DEFAULT_MODEL_DIR));
    let enc = match Encoder::load(&dir) {
        Ok(e) => e,
        Err(e) => {
            eprintln!("probe: the sentence encoder is not set up: {e}");
            std::process::exit(2);
        }
    };
    let vocab: &Vocabulary = &nsvla_compiler::stdlib::get().vocab;
    let colour_words: Vec<String> = vocab
        .lexicon
        .words
        .iter()
        .find(|c| c.class == "colour")
        .map(|c| c.phrases.clone())
        .unwrap_or_default();

    let mut know: BTreeMap<String, Knowledge> = BTreeMap::new();
    for cats in probe.scenes.values() {
        for c in cats {
            let cat = vocab
                .category(c)
                .unwrap_or_else(|| panic!("no category {c}"));
            let entry = vocab
                .knowledge(KnowledgeOf::Category, c)
                .map(|k| WnEntry {
                    synonyms: k.synonyms.clone(),
                    hypernyms: k.hypernyms.clone(),
                    gloss: k.glosses.first().cloned(),
                })
                .unwrap_or_default();
            know.entry(c.clone())
                .or_insert_with(|| Knowledge::new(cat, &entry, &colour_words));
        }
    }

    // Embed every string once.
    let mut texts: Vec<String> = Vec::new();
    for k in know.values() {
        texts.push(k.words_of_name.join(" "));
        texts.push(k.description());
        texts.extend(k.facets());
    }
    texts.extend(probe.phrases.iter().map(|p| p.text.clone()));
    texts.sort();
    texts.dedup();
    let refs: Vec<&str> = texts.iter().map(String::as_str).collect();
    let t0 = std::time::Instant::now();
    let mut emb: HashMap<&str, Embedding> = HashMap::new();
    for chunk in refs.chunks(32) {
        for (t, e) in chunk.iter().zip(enc.encode(chunk).unwrap()) {
            emb.insert(t, e);
        }
    }
    let elapsed = t0.elapsed();

    let methods = [
        "name",
        "description",
        "facets",
        "lexical",
        "description+lexical",
        "facets+lexical",
    ];
    let mut correct: BTreeMap<&str, (usize, usize)> =
        methods.iter().map(|m| (*m, (0, 0))).collect();
    let mut route_total = 0;
    let mut accepted: Vec<(f32, f32, bool)> = Vec::new(); // facets+lexical: score, margin, right
    if verbose {
        println!(
            "{:<34} {:<28} {:<28} {:>6} {:>6}",
            "phrase", "target", "facets+lexical", "score", "margin"
        );
    }
    for p in &probe.phrases {
        let scene: Vec<&Knowledge> = probe.scenes[&p.scene].iter().map(|c| &know[c]).collect();
        let pw = words(&p.text);
        let pe = &emb[p.text.as_str()];
        let by_route = !nouns_resolve(&pw, &scene, &p.target, &colour_words);
        if by_route {
            route_total += 1;
        }
        let mut per_method: Vec<(&str, Ranked)> = Vec::new();
        for m in methods {
            let scores: Vec<(String, f32)> = scene
                .iter()
                .map(|k| {
                    let name = cosine(pe, &emb[k.words_of_name.join(" ").as_str()]);
                    let desc = cosine(pe, &emb[k.description().as_str()]);
                    let facets = k
                        .facets()
                        .iter()
                        .map(|f| cosine(pe, &emb[f.as_str()]))
                        .fold(f32::MIN, f32::max);
                    let lex = lexical(&pw, k, &colour_words);
                    let s = match m {
                        "name" => name,
                        "description" => desc,
                        "facets" => facets,
                        "lexical" => lex,
                        "description+lexical" => desc + LEX_WEIGHT * lex,
                        _ => facets + LEX_WEIGHT * lex,
                    };
                    (k.name.clone(), s)
                })
                .collect();
            per_method.push((m, rank(&scores)));
        }
        for (m, r) in &per_method {
            let c = correct.get_mut(m).unwrap();
            if r.best == p.target && r.margin > 0.0 {
                c.0 += 1;
                if by_route {
                    c.1 += 1;
                }
            }
        }
        let fl = &per_method.last().unwrap().1;
        accepted.push((fl.score, fl.margin, fl.best == p.target));
        if verbose {
            println!(
                "{:<34} {:<28} {:<28} {:>6.3} {:>6.3}{}",
                p.text,
                p.target,
                fl.best,
                fl.score,
                fl.margin,
                if by_route {
                    ""
                } else {
                    "  (stdlib nouns resolve it)"
                }
            );
        }
    }

    let n = probe.phrases.len();
    println!(
        "{n} phrases, {route_total} of them not resolved by stdlib nouns and colours alone; {} strings embedded in {:.2} s",
        texts.len(),
        elapsed.as_secs_f64()
    );
    println!(
        "{:<22} {:>10} {:>22}",
        "method", "top-1", "top-1 (route subset)"
    );
    for m in methods {
        let (all, route) = correct[m];
        println!(
            "{:<22} {:>4}/{:<3} {:>3.0}% {:>10}/{:<3} {:>3.0}%",
            m,
            all,
            n,
            100.0 * all as f32 / n as f32,
            route,
            route_total,
            100.0 * route as f32 / route_total.max(1) as f32
        );
    }
    println!(
        "facets+lexical, accepting only a top-1 whose margin over the runner-up is at least m:"
    );
    println!(
        "{:>6} {:>9} {:>9} {:>9}",
        "m", "accepted", "right", "precision"
    );
    for m in [0.0f32, 0.02, 0.05, 0.08, 0.1, 0.15] {
        let acc: Vec<_> = accepted.iter().filter(|a| a.1 >= m.max(1e-6)).collect();
        let right = acc.iter().filter(|a| a.2).count();
        println!(
            "{:>6.2} {:>9} {:>9} {:>8.0}%",
            m,
            acc.len(),
            right,
            100.0 * right as f32 / acc.len().max(1) as f32
        );
    }
}
