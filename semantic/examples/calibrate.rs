//! Calibration of the semantic route's thresholds on its own data,
//! `semantic/calibration/calibration.jsonl` (never on the suites that measure the route):
//! sentences whose noun phrase or verb only the route can resolve (with the plan they
//! mean) and sentences that must stay refused (a thing the scene does not have, a verb
//! with no op: `"refuse": true`).
//!
//! `cargo run --release -p nsvla-semantic --example calibrate [-- FILE]`
//!
//! Each line is compiled once with a route that accepts every decision and records it
//! (score and lead of the best). A line's outcome under thresholds (accept, margin) is then
//! the recorded compile when all its decisions clear them, and a refusal otherwise (the
//! route only runs where the grammar route failed). The grid search picks, for nouns and
//! verbs jointly, the thresholds with the most right lines, no wrong plan first; ties go to
//! the higher bar.

use nsvla_compiler::devset::plan_steps;
use nsvla_compiler::driver::Session;
use nsvla_compiler::semantic::{Logged, Route, RouteState, Thresholds};
use nsvla_semantic::{check_dir, model_dir, LazyEncoder, DEFAULT_MODEL_DIR};
use serde::Deserialize;
use std::collections::BTreeMap;
use std::path::PathBuf;
use std::sync::Arc;

#[derive(Deserialize)]
struct Line {
    id: String,
    scene: String,
    instruction: String,
    #[serde(default)]
    expect: Vec<String>,
    #[serde(default)]
    refuse: bool,
}

struct Recorded {
    line: Line,
    plan: Option<Vec<String>>,
    decisions: Vec<Logged>,
}

#[derive(Clone, Copy, Default, PartialEq, Eq, PartialOrd, Ord, Debug)]
struct Tally {
    right: usize,
    wrong_plan: usize,
    refused_wrongly: usize,
    accepted_wrongly: usize,
}

fn outcome(r: &Recorded, nouns: Thresholds, verbs: Thresholds, verb_phrases: &[String]) -> Tally {
    let clears = r.decisions.iter().all(|d| {
        let t = if verb_phrases.contains(&d.phrase) {
            verbs
        } else {
            nouns
        };
        d.score >= t.accept && d.margin >= t.margin
    });
    let plan = if clears { r.plan.as_ref() } else { None };
    let mut t = Tally::default();
    match (plan, r.line.refuse) {
        (None, true) => t.right = 1,
        (None, false) => t.refused_wrongly = 1,
        (Some(_), true) => t.accepted_wrongly = 1,
        (Some(p), false) if *p == r.line.expect => t.right = 1,
        (Some(_), false) => t.wrong_plan = 1,
    }
    t
}

fn main() {
    let root = PathBuf::from(concat!(env!("CARGO_MANIFEST_DIR"), "/.."));
    let file = std::env::args()
        .nth(1)
        .map(PathBuf::from)
        .unwrap_or_else(|| root.join("semantic/calibration/calibration.jsonl"));
    let dir = model_dir(&root.join(DEFAULT_MODEL_DIR));
    if let Err(e) = check_dir(&dir) {
        eprintln!("calibrate: {e}");
        std::process::exit(2);
    }
    let open = Thresholds {
        accept: f32::NEG_INFINITY,
        margin: 0.0,
    };
    let route = Arc::new(Route::recording(
        Arc::new(LazyEncoder::new(dir)),
        open,
        open,
    ));
    let mut session = Session::new();
    session.set_route(RouteState::On(route.clone()));
    let text = std::fs::read_to_string(&file).expect("calibration file");
    let mut scenes = BTreeMap::new();
    let mut recorded = Vec::new();
    for l in text.lines().filter(|l| !l.trim().is_empty()) {
        let line: Line = serde_json::from_str(l).expect("a calibration line");
        let scene = scenes.entry(line.scene.clone()).or_insert_with(|| {
            let (s, _) = session.load_scene(&root.join(&line.scene));
            let mut s = s.expect("the scene loads");
            s.goal.clear();
            s.goal_spans.clear();
            s
        });
        let c = session.compile(&line.instruction, scene);
        let plan = c.plan.as_ref().map(plan_steps);
        recorded.push(Recorded {
            line,
            plan,
            decisions: route.take_log(),
        });
    }
    // A verb decision ranks the word itself; noun phrases start with a determiner.
    let verb_phrases: Vec<String> = recorded
        .iter()
        .flat_map(|r| r.decisions.iter())
        .filter(|d| !d.phrase.contains(' '))
        .map(|d| d.phrase.clone())
        .collect();
    println!(
        "{:<8} {:<48} {:<32} {:>6} {:>6}",
        "id", "instruction", "best", "score", "lead"
    );
    for r in &recorded {
        for d in &r.decisions {
            println!(
                "{:<8} {:<48} {:<32} {:>6.3} {:>6.3}{}",
                r.line.id,
                r.line.instruction,
                d.best,
                d.score,
                d.margin,
                if r.line.refuse {
                    "  (must be refused)"
                } else {
                    ""
                }
            );
        }
    }
    let grid: Vec<f32> = (0..=16).map(|i| 0.2 + 0.05 * i as f32).collect();
    let margins = [0.0f32, 0.02, 0.05, 0.08, 0.1, 0.15];
    let mut best: Option<((usize, usize, usize), Thresholds, Thresholds, Tally)> = None;
    for &na in &grid {
        for &nm in &margins {
            for &va in &grid {
                for &vm in &margins {
                    let n = Thresholds {
                        accept: na,
                        margin: nm,
                    };
                    let v = Thresholds {
                        accept: va,
                        margin: vm,
                    };
                    let mut t = Tally::default();
                    for r in &recorded {
                        let o = outcome(r, n, v, &verb_phrases);
                        t.right += o.right;
                        t.wrong_plan += o.wrong_plan;
                        t.refused_wrongly += o.refused_wrongly;
                        t.accepted_wrongly += o.accepted_wrongly;
                    }
                    // Fewest wrong plans and wrong acceptances, then most right, then the
                    // higher bar (later in the grid wins ties through >=).
                    let key = (usize::MAX - (t.wrong_plan + t.accepted_wrongly), t.right, 0);
                    if best.as_ref().is_none_or(|b| key >= b.0) {
                        best = Some((key, n, v, t));
                    }
                }
            }
        }
    }
    let (_, n, v, t) = best.expect("a grid");
    println!(
        "{} lines ({} must be refused), {} decisions",
        recorded.len(),
        recorded.iter().filter(|r| r.line.refuse).count(),
        recorded.iter().map(|r| r.decisions.len()).sum::<usize>()
    );
    println!(
        "chosen: nouns accept >= {:.2}, lead >= {:.2}; verbs accept >= {:.2}, lead >= {:.2}",
        n.accept, n.margin, v.accept, v.margin
    );
    println!(
        "right {}, wrong plan {}, accepted what must be refused {}, refused what the route should resolve {}",
        t.right, t.wrong_plan, t.accepted_wrongly, t.refused_wrongly
    );
    for (name, nt, vt) in [(
        "shipped",
        nsvla_compiler::semantic::NOUN_THRESHOLDS,
        nsvla_compiler::semantic::VERB_THRESHOLDS,
    )] {
        let mut t = Tally::default();
        for r in &recorded {
            let o = outcome(r, nt, vt, &verb_phrases);
            t.right += o.right;
            t.wrong_plan += o.wrong_plan;
            t.refused_wrongly += o.refused_wrongly;
            t.accepted_wrongly += o.accepted_wrongly;
        }
        println!(
            "{name} thresholds (nouns {:.2}/{:.2}, verbs {:.2}/{:.2}): right {}, wrong plan {}, accepted what must be refused {}, refused what the route should resolve {}",
            nt.accept, nt.margin, vt.accept, vt.margin, t.right, t.wrong_plan, t.accepted_wrongly, t.refused_wrongly
        );
    }
}
