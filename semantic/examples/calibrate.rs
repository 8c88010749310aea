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

/// Which threshold a decision is held to (the recording route logs nouns and verbs under
/// two different accept-everything thresholds, [`OPEN_NOUNS`] and [`OPEN_VERBS`]).
#[derive(Clone, Copy, PartialEq, Eq, Debug)]
enum Kind {
    Noun,
    Verb,
}

/// Accept every noun decision (no score is below it, and a lead is never negative).
const OPEN_NOUNS: Thresholds = Thresholds {
    accept: f32::NEG_INFINITY,
    margin: f32::NEG_INFINITY,
};
/// Accept every verb decision; differs from [`OPEN_NOUNS`] only so that the log says which.
const OPEN_VERBS: Thresholds = Thresholds {
    accept: f32::NEG_INFINITY,
    margin: 0.0,
};

fn kind(d: &Logged) -> Kind {
    if d.thresholds == OPEN_VERBS {
        Kind::Verb
    } else {
        Kind::Noun
    }
}

fn outcome(r: &Recorded, nouns: Thresholds, verbs: Thresholds) -> Tally {
    let clears = r.decisions.iter().all(|d| {
        let t = match kind(d) {
            Kind::Verb => verbs,
            Kind::Noun => nouns,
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

fn tally<'a>(
    lines: impl Iterator<Item = &'a Recorded>,
    nouns: Thresholds,
    verbs: Thresholds,
) -> Tally {
    let mut t = Tally::default();
    for r in lines {
        let o = outcome(r, nouns, verbs);
        t.right += o.right;
        t.wrong_plan += o.wrong_plan;
        t.refused_wrongly += o.refused_wrongly;
        t.accepted_wrongly += o.accepted_wrongly;
    }
    t
}

/// One row of the table around the chosen point, over the lines with a decision of `k`:
/// precision = right plans / plans made, recall = right plans / lines that have a right
/// plan, accept rate = plans made / lines.
fn row(recorded: &[Recorded], k: Kind, nouns: Thresholds, verbs: Thresholds, mark: bool) {
    let lines: Vec<&Recorded> = recorded
        .iter()
        .filter(|r| r.decisions.iter().any(|d| kind(d) == k))
        .collect();
    let (mut plans, mut right, mut wrong) = (0, 0, 0);
    for r in &lines {
        let o = outcome(r, nouns, verbs);
        if o.refused_wrongly == 0 && !(o.right == 1 && r.line.refuse) {
            plans += 1;
            right += o.right;
            wrong += o.wrong_plan + o.accepted_wrongly;
        }
    }
    let resolvable = lines.iter().filter(|r| !r.line.refuse).count();
    let th = if k == Kind::Noun { nouns } else { verbs };
    let pct = |a: usize, b: usize| {
        if b == 0 {
            "-".to_string()
        } else {
            format!("{:.0} %", 100.0 * a as f64 / b as f64)
        }
    };
    println!(
        "| {:.2} | {:.2} | {} | {} | {} | {} | {} | {} | {} |{}",
        th.accept,
        th.margin,
        lines.len(),
        plans,
        right,
        wrong,
        pct(right, plans),
        pct(right, resolvable),
        pct(plans, lines.len()),
        if mark { " <- chosen" } else { "" }
    );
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
    let route = Arc::new(Route::recording(
        Arc::new(LazyEncoder::new(dir)),
        OPEN_NOUNS,
        OPEN_VERBS,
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
    println!(
        "{:<8} {:<4} {:<48} {:<32} {:>6} {:>6}",
        "id", "kind", "instruction", "best", "score", "lead"
    );
    for r in &recorded {
        for d in &r.decisions {
            println!(
                "{:<8} {:<4} {:<48} {:<32} {:>6.3} {:>6.3}{}",
                r.line.id,
                if kind(d) == Kind::Verb {
                    "verb"
                } else {
                    "noun"
                },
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
    let margins = [0.0f32, 0.02, 0.04, 0.05, 0.08, 0.1, 0.15];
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
                    let t = tally(recorded.iter(), n, v);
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
    let undecided: Vec<&str> = recorded
        .iter()
        .filter(|r| r.decisions.is_empty())
        .map(|r| r.line.id.as_str())
        .collect();
    println!(
        "{} lines ({} must be refused), {} decisions; {} lines the route never decides (the grammar resolves or refuses them; thresholds do not change them): {}",
        recorded.len(),
        recorded.iter().filter(|r| r.line.refuse).count(),
        recorded.iter().map(|r| r.decisions.len()).sum::<usize>(),
        undecided.len(),
        undecided.join(" ")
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
        let t = tally(recorded.iter(), nt, vt);
        println!(
            "{name} thresholds (nouns {:.2}/{:.2}, verbs {:.2}/{:.2}): right {}, wrong plan {}, accepted what must be refused {}, refused what the route should resolve {}",
            nt.accept, nt.margin, vt.accept, vt.margin, t.right, t.wrong_plan, t.accepted_wrongly, t.refused_wrongly
        );
    }
    // The tables around the shipped point, one kind varied, the other at its shipped value.
    let (sn, sv) = (
        nsvla_compiler::semantic::NOUN_THRESHOLDS,
        nsvla_compiler::semantic::VERB_THRESHOLDS,
    );
    for (k, name, s) in [(Kind::Noun, "nouns", sn), (Kind::Verb, "verbs", sv)] {
        println!(
            "\n{name} (lines with a {name} decision; the other kind at its shipped thresholds)"
        );
        println!(
            "| accept | lead | lines | plans | right | wrong | precision | recall | accept rate |"
        );
        println!("|---|---|---|---|---|---|---|---|---|");
        let mut points: Vec<Thresholds> = (-3..=3)
            .map(|i| Thresholds {
                accept: s.accept + 0.05 * i as f32,
                margin: s.margin,
            })
            .collect();
        points.extend(
            margins
                .iter()
                .filter(|&&m| m != s.margin)
                .map(|&m| Thresholds {
                    accept: s.accept,
                    margin: m,
                }),
        );
        for p in points {
            let (nt, vt) = if k == Kind::Noun { (p, sv) } else { (sn, p) };
            row(&recorded, k, nt, vt, p == s);
        }
    }
}
