//! The semantic second route (issue #12): what the grammar and the lexicon cannot resolve,
//! resolved by a sentence encoder, and never silently.
//!
//! The compiler does not depend on any model: a caller supplies an [`Embedder`] (the
//! `nsvlac` CLI supplies all-MiniLM-L6-v2 through `nsvla-semantic`), wrapped in a [`Route`]
//! that caches embeddings by text. Without one the compiler behaves as it does without this
//! module; a session whose route is [`RouteState::Off`] adds one note (`N0203`) to a
//! compilation that had an error the route could have addressed.
//!
//! What the route decides, and how ([`decide`]):
//! - **noun phrases** nothing in the scene fits by its words (`E0202`): the phrase is
//!   ranked against each referent's description ([`describe::description`]: what it is
//!   called, looks like and is for: category, nouns, WordNet synonyms, attributes,
//!   hypernyms, glosses, and the owner for a region) by cosine similarity, plus
//!   [`LEX_WEIGHT`] times lexical evidence ([`describe::lexical`]: a noun or synonym said,
//!   a hypernym said, attributes said, colours said and held or contradicted);
//! - **verbs** that are not in the lexicon (`E0101`): the verb is ranked against each verb
//!   class (its phrases, WordNet synonyms and glosses), and an assumption is kept only if
//!   the instruction then parses.
//!
//! A candidate is accepted when its score is at least [`Thresholds::accept`] and at least
//! [`Thresholds::margin`] above the runner-up's; then the grounding is a warning (`W0202`,
//! `W0203`) that says what was assumed and the scores. Otherwise the error stays and the
//! best candidates are offered as fixes. The thresholds are calibrated on
//! `semantic/calibration/calibration.jsonl`, never on the suites that measure the route
//! (`semantic/README.md` gives the figures and the command).
//!
//! Deterministic: each text is embedded on its own (its vector does not depend on a
//! batch), the cache only avoids recomputation, and ties are broken by name.

pub mod describe;
pub mod verbs;

use std::collections::HashMap;
use std::sync::{Arc, Mutex};

/// A sentence encoder: one vector per text (compared by cosine).
pub trait Embedder: Send + Sync {
    /// The embedding of `text`; an error is reported as the route being unavailable for
    /// this decision, never as a panic.
    fn embed(&self, text: &str) -> Result<Vec<f32>, String>;
    /// The model's name, for diagnostics ("all-MiniLM-L6-v2").
    fn model(&self) -> String;
}

/// Whether a session has the route, for the driver.
#[derive(Clone, Default)]
pub enum RouteState {
    /// Not configured (a library caller that never asked): nothing is said.
    #[default]
    Unset,
    /// Asked for but unavailable (no model): the reason, said once per compilation that
    /// needed the route (`N0203`).
    Off(String),
    On(Arc<Route>),
}

impl std::fmt::Debug for RouteState {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        match self {
            RouteState::Unset => write!(f, "Unset"),
            RouteState::Off(r) => write!(f, "Off({r:?})"),
            RouteState::On(r) => write!(f, "On({})", r.model()),
        }
    }
}

impl RouteState {
    pub fn route(&self) -> Option<&Arc<Route>> {
        match self {
            RouteState::On(r) => Some(r),
            _ => None,
        }
    }
}

/// The one `N0203` for a compilation whose diagnostics have an error the route could have
/// addressed (`E0101`, `E0202`) while the route is off for `reason`.
pub fn off_note(
    reason: &str,
    diags: &[crate::diag::Diagnostic],
) -> Option<crate::diag::Diagnostic> {
    use crate::diag::{Code, Diagnostic};
    let needed = diags
        .iter()
        .any(|d| matches!(d.code, Code::UnknownVerb | Code::GroundNoMatch));
    needed.then(|| {
        Diagnostic::new(
            Code::SemanticOff,
            format!("the semantic route is off: {reason}"),
        )
        .with_note("with it, an unknown verb or a noun phrase nothing fits by its words is ranked by a sentence encoder, and a confident match is assumed with a warning")
        .with_help("set the model up with `scripts/fetch-model.sh` (or point NSVLA_MODEL_DIR at it)")
    })
}

/// Acceptance thresholds of a decision (see the module docs).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Thresholds {
    /// The least score accepted.
    pub accept: f32,
    /// The least lead over the runner-up.
    pub margin: f32,
}

/// Calibrated on `semantic/calibration/calibration.jsonl` (89 sentences of its own, none
/// in the suites under `tests/language/`), `cargo run --release -p nsvla-semantic
/// --example calibrate`: over the 33 lines with a noun decision, 0.45 / 0.04 makes 7 plans,
/// all right (precision 100 %, recall 7/16), and refuses the 17 that must be refused; the
/// nearest wrong candidates sit below both bars ("the green mug" -> the white-yellow mug,
/// 0.435 leading by 0.022; "the teapot" -> the moka pot, 0.408). A lower bar buys plans
/// with wrong ones (0.40: 1 wrong in 7). See `semantic/README.md` for the table.
pub const NOUN_THRESHOLDS: Thresholds = Thresholds {
    accept: 0.45,
    margin: 0.04,
};

/// For verbs (single words embed less reliably than phrases, and most unknown verbs rank
/// `turn` first at 0.2-0.3 whatever they mean): 0.40 / 0.05 accepts 2 of the 25 verb lines
/// of the calibration set, both right ("elevate", "seize" -> `pick`), and refuses all 13
/// that must be refused, the highest of which scores 0.311 ("sign the book"). 0.35 would
/// add "snatch" (0.381) with 0.04 to spare over that.
pub const VERB_THRESHOLDS: Thresholds = Thresholds {
    accept: 0.4,
    margin: 0.05,
};

/// Weight of one unit of lexical evidence against cosine similarity.
pub const LEX_WEIGHT: f32 = 0.1;

/// An embedder with a cache of the texts it has embedded.
pub struct Route {
    embedder: Arc<dyn Embedder>,
    cache: Mutex<HashMap<String, Arc<Vec<f32>>>>,
    pub nouns: Thresholds,
    pub verbs: Thresholds,
    /// When set, every decision is recorded (for calibration: [`Route::take_log`]).
    log: Option<Mutex<Vec<Logged>>>,
}

/// A recorded decision: what was ranked, under which thresholds, the best's score and
/// its lead.
#[derive(Clone, Debug, PartialEq)]
pub struct Logged {
    pub phrase: String,
    pub thresholds: Thresholds,
    pub best: String,
    pub score: f32,
    pub margin: f32,
}

impl std::fmt::Debug for Route {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("Route")
            .field("model", &self.model())
            .finish_non_exhaustive()
    }
}

/// One option of a decision: a referent or a verb class.
#[derive(Clone, Debug)]
pub struct Option_ {
    /// What is chosen (a scene name, a verb class).
    pub key: String,
    /// Options of one group are one thing for the margin (an entity and its regions): the
    /// lead is taken over the best option of another group.
    pub group: String,
    /// The text it is compared with.
    pub description: String,
    /// Lexical evidence in units.
    pub lexical: f32,
}

/// A scored option.
#[derive(Clone, Debug, PartialEq)]
pub struct Scored {
    pub key: String,
    pub group: String,
    pub cosine: f32,
    pub lexical: f32,
    pub score: f32,
}

/// The options ranked best first, and whether the best was accepted.
#[derive(Clone, Debug)]
pub struct Decision {
    pub ranked: Vec<Scored>,
    pub accepted: bool,
    pub thresholds: Thresholds,
}

impl Decision {
    pub fn best(&self) -> Option<&Scored> {
        self.ranked.first()
    }
    /// The best option of another group than the best's.
    pub fn runner_up(&self) -> Option<&Scored> {
        let b = self.best()?;
        self.ranked.iter().skip(1).find(|s| s.group != b.group)
    }
    /// The lead of the best over the runner-up (infinite with no other group).
    pub fn margin(&self) -> f32 {
        match (self.best(), self.runner_up()) {
            (Some(a), Some(b)) => a.score - b.score,
            (Some(_), None) => f32::INFINITY,
            _ => 0.0,
        }
    }
    /// "score 0.71 (cosine 0.61 + lexical 1.0 x 0.1), 0.12 above `white_bowl_1`".
    pub fn explain(&self) -> String {
        let Some(b) = self.best() else {
            return "no candidate".into();
        };
        let mut s = format!(
            "score {:.2} (cosine {:.2} + {} x lexical {:.1})",
            b.score, b.cosine, LEX_WEIGHT, b.lexical
        );
        if let Some(r) = self.runner_up() {
            s.push_str(&format!(
                ", {:.2} above `{}` ({:.2})",
                b.score - r.score,
                r.key,
                r.score
            ));
        }
        s
    }

    /// The note of an accepted decision: why, the bars it cleared, and the model.
    pub fn accepted_note(&self, model: &str) -> String {
        format!(
            "{}; accepted at a score of at least {:.2} and a lead of at least {:.2} ({model})",
            self.explain(),
            self.thresholds.accept,
            self.thresholds.margin,
        )
    }
}

impl Route {
    pub fn new(embedder: Arc<dyn Embedder>) -> Route {
        Route {
            embedder,
            cache: Mutex::new(HashMap::new()),
            nouns: NOUN_THRESHOLDS,
            verbs: VERB_THRESHOLDS,
            log: None,
        }
    }

    /// A route that records its decisions, with the given thresholds (calibration).
    pub fn recording(embedder: Arc<dyn Embedder>, nouns: Thresholds, verbs: Thresholds) -> Route {
        Route {
            nouns,
            verbs,
            log: Some(Mutex::new(Vec::new())),
            ..Route::new(embedder)
        }
    }

    /// The decisions recorded since the last call (empty unless [`Route::recording`]).
    pub fn take_log(&self) -> Vec<Logged> {
        match &self.log {
            Some(l) => l
                .lock()
                .map(|mut v| std::mem::take(&mut *v))
                .unwrap_or_default(),
            None => Vec::new(),
        }
    }

    pub fn model(&self) -> String {
        self.embedder.model()
    }

    /// The embedding of `text`, computed once.
    pub fn embed(&self, text: &str) -> Result<Arc<Vec<f32>>, String> {
        if let Some(e) = self.cache.lock().map_err(|e| e.to_string())?.get(text) {
            return Ok(e.clone());
        }
        let e = Arc::new(self.embedder.embed(text)?);
        self.cache
            .lock()
            .map_err(|e| e.to_string())?
            .insert(text.to_string(), e.clone());
        Ok(e)
    }

    /// Rank `options` for `phrase` and decide with `thresholds`.
    pub fn decide(
        &self,
        phrase: &str,
        options: &[Option_],
        thresholds: Thresholds,
    ) -> Result<Decision, String> {
        let p = self.embed(phrase)?;
        let mut ranked = Vec::with_capacity(options.len());
        for o in options {
            let e = self.embed(&o.description)?;
            let c = cosine(&p, &e);
            ranked.push(Scored {
                key: o.key.clone(),
                group: o.group.clone(),
                cosine: c,
                lexical: o.lexical,
                score: c + LEX_WEIGHT * o.lexical,
            });
        }
        let d = decide(ranked, thresholds);
        if let (Some(log), Some(b)) = (&self.log, d.best()) {
            if let Ok(mut l) = log.lock() {
                l.push(Logged {
                    phrase: phrase.to_string(),
                    thresholds,
                    best: b.key.clone(),
                    score: b.score,
                    margin: d.margin(),
                });
            }
        }
        Ok(d)
    }
}

/// Sort best first (ties by key) and accept the best if it clears both thresholds.
pub fn decide(mut ranked: Vec<Scored>, thresholds: Thresholds) -> Decision {
    ranked.sort_by(|a, b| b.score.total_cmp(&a.score).then_with(|| a.key.cmp(&b.key)));
    let mut d = Decision {
        ranked,
        accepted: false,
        thresholds,
    };
    d.accepted = d
        .best()
        .is_some_and(|b| b.score >= thresholds.accept && d.margin() >= thresholds.margin);
    d
}

/// Cosine similarity (0 for a zero vector or vectors of different lengths).
pub fn cosine(a: &[f32], b: &[f32]) -> f32 {
    if a.len() != b.len() {
        return 0.0;
    }
    let (mut dot, mut na, mut nb) = (0f64, 0f64, 0f64);
    for (x, y) in a.iter().zip(b) {
        let (x, y) = (f64::from(*x), f64::from(*y));
        dot += x * y;
        na += x * x;
        nb += y * y;
    }
    if na == 0.0 || nb == 0.0 {
        return 0.0;
    }
    (dot / (na.sqrt() * nb.sqrt())) as f32
}

#[cfg(test)]
mod tests {
    use super::*;

    fn s(key: &str, score: f32) -> Scored {
        Scored {
            key: key.into(),
            group: key.into(),
            cosine: score,
            lexical: 0.0,
            score,
        }
    }

    #[test]
    fn the_best_is_accepted_only_above_the_threshold_and_clear_of_the_runner_up() {
        let t = Thresholds {
            accept: 0.5,
            margin: 0.05,
        };
        assert!(decide(vec![s("a", 0.4), s("b", 0.7)], t).accepted);
        assert_eq!(
            decide(vec![s("a", 0.4), s("b", 0.7)], t)
                .best()
                .unwrap()
                .key,
            "b"
        );
        assert!(!decide(vec![s("a", 0.68), s("b", 0.7)], t).accepted);
        assert!(!decide(vec![s("a", 0.3), s("b", 0.45)], t).accepted);
        assert!(decide(vec![s("a", 0.6)], t).accepted);
        assert!(!decide(vec![], t).accepted);
    }

    #[test]
    fn equal_scores_are_ranked_by_name_and_never_accepted() {
        let t = Thresholds {
            accept: 0.1,
            margin: 0.01,
        };
        let d = decide(vec![s("b", 0.6), s("a", 0.6)], t);
        assert_eq!(d.best().unwrap().key, "a");
        assert!(!d.accepted);
    }

    #[test]
    fn the_margin_is_taken_over_another_thing_not_over_a_part_of_the_best() {
        let t = Thresholds {
            accept: 0.5,
            margin: 0.05,
        };
        let mut region = s("cabinet_1_top_region", 0.69);
        region.group = "cabinet_1".into();
        let mut cabinet = s("cabinet_1", 0.7);
        cabinet.group = "cabinet_1".into();
        let d = decide(vec![region, cabinet, s("plate_1", 0.5)], t);
        assert!(d.accepted);
        assert_eq!(d.runner_up().unwrap().key, "plate_1");
    }
}
