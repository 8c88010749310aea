//! The semantic route's verb decision through the whole driver, with a deterministic
//! embedder of character trigrams in place of the sentence encoder: it shows the route's
//! own logic (accept above the threshold with a lead, `W0203` saying what was assumed and
//! the score; refuse below it with the candidates), independently of what one model scores.
//! The real encoder's behaviour is tested through the CLI in `tests/semantic_route.rs`.

use nsvla_compiler::diag::Code;
use nsvla_compiler::driver::Session;
use nsvla_compiler::semantic::{Embedder, Route, RouteState, Thresholds, NOUN_THRESHOLDS};
use std::sync::Arc;

/// Counts of character trigrams of " word ", hashed into 4096 dimensions, L2-normalised:
/// words spelled alike are near, others far.
struct Trigrams;

impl Embedder for Trigrams {
    fn embed(&self, text: &str) -> Result<Vec<f32>, String> {
        let mut v = vec![0f32; 4096];
        for word in text.to_lowercase().split_whitespace() {
            let padded: Vec<char> = format!(" {word} ").chars().collect();
            for t in padded.windows(3) {
                let h = t
                    .iter()
                    .fold(2166136261u32, |h, c| (h ^ *c as u32).wrapping_mul(16777619));
                v[h as usize % 4096] += 1.0;
            }
        }
        let n = v.iter().map(|x| x * x).sum::<f32>().sqrt().max(1e-6);
        Ok(v.into_iter().map(|x| x / n).collect())
    }
    fn model(&self) -> String {
        "character trigrams (test)".into()
    }
}

/// The route with the trigram embedder. A verb class is embedded from its lexicon entry (its
/// phrases and gloss: many words), so a one-word trigram match scores low; the verb
/// threshold is set for this embedder, not the model's.
fn session() -> Session {
    let verbs = Thresholds {
        accept: 0.15,
        margin: 0.05,
    };
    let route = Route::recording(Arc::new(Trigrams), NOUN_THRESHOLDS, verbs);
    let mut s = Session::new();
    s.set_route(RouteState::On(Arc::new(route)));
    s
}

#[test]
fn a_misspelt_verb_close_to_one_class_is_read_as_it_with_a_warning_and_its_score() {
    let mut s = session();
    let scene = s.default_scene();
    let out = s.compile("plaace the mug on the plate", &scene);
    let plan = out
        .plan
        .as_ref()
        .unwrap_or_else(|| panic!("{:?}", out.diagnostics));
    let ops: Vec<&str> = plan.steps.iter().map(|st| st.op.as_str()).collect();
    assert!(ops.contains(&"place_on"), "{ops:?}");
    let w = out
        .diagnostics
        .iter()
        .find(|d| d.code == Code::SemanticVerb)
        .unwrap_or_else(|| panic!("no W0203 in {:?}", out.diagnostics));
    assert_eq!(w.code.as_str(), "W0203");
    let text = format!("{w:?}");
    assert!(text.contains("plaace") && text.contains("score"), "{text}");
}

#[test]
fn a_verb_like_no_class_stays_an_unknown_verb_with_the_routes_candidates() {
    let mut s = session();
    let scene = s.default_scene();
    let out = s.compile("zqxj the mug on the plate", &scene);
    assert!(out.plan.is_none());
    assert!(
        out.diagnostics.iter().any(|d| d.code == Code::UnknownVerb),
        "{:?}",
        out.diagnostics
    );
    assert!(!out.diagnostics.iter().any(|d| d.code == Code::SemanticVerb));
}
