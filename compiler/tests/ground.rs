//! Grounding fixtures. Draft steps are written by hand (tests/support/steps.rs) and
//! grounded in real scenes: the 40 LIBERO task files and stdlib's default scenes.
//!
//! - `libero_tasks_ground_to_their_goals`: for every task, the goals of the grounded steps
//!   (the primitives' `goal` literals over the bound names) cover the task file's own goal
//!   (atoms already true at the start excepted), and grounding reports no error;
//! - `cases`: each `fixtures/ground/cases/*.ground` file (scene, instruction, steps) is
//!   snapshotted with the grounded steps and the rendered diagnostics.

mod support;

use nsvla_compiler::diag::render::{to_text, TextOptions};
use nsvla_compiler::diag::{has_errors, Diagnostic, SourceId, Sources};
use nsvla_compiler::ground::{self, GroundStep};
use nsvla_compiler::instr::ast::DraftStep;
use nsvla_compiler::scene::{bddl, Atom, Scene};
use nsvla_compiler::stdlib;
use nsvla_compiler::vocab::{Term, Vocabulary};
use std::fmt::Write;
use std::path::Path;

/// A scene by reference: `stdlib:NAME` or a path relative to the repository's `tests/`.
fn scene(reference: &str, sources: &mut Sources) -> Scene {
    if let Some(name) = reference.strip_prefix("stdlib:") {
        return stdlib::get()
            .scene(name)
            .unwrap_or_else(|| panic!("no stdlib scene {name}"))
            .clone();
    }
    let path = match reference.strip_prefix("./") {
        Some(rel) => Path::new(env!("CARGO_MANIFEST_DIR"))
            .join("tests/fixtures/ground")
            .join(rel),
        None => Path::new(env!("CARGO_MANIFEST_DIR"))
            .join("../tests")
            .join(reference),
    };
    let text = std::fs::read_to_string(&path).unwrap_or_else(|e| panic!("{}: {e}", path.display()));
    let id = sources.add(
        path.file_name().unwrap().to_string_lossy().into_owned(),
        text.clone(),
    );
    let (s, d) = bddl::import(&text, id, &path.file_stem().unwrap().to_string_lossy());
    assert!(!has_errors(&d), "{reference} does not import");
    s
}

pub fn show_steps(steps: &[GroundStep]) -> String {
    let mut o = String::new();
    for s in steps {
        let args: Vec<String> = s
            .args
            .iter()
            .map(|a| format!("{}={}", a.slot, a.value))
            .collect();
        writeln!(o, "{}({})", s.op, args.join(", ")).unwrap();
        for a in &s.args {
            if a.evidence.is_empty() {
                continue;
            }
            writeln!(
                o,
                "    {} [{:?}]: {}",
                a.slot,
                a.resolution,
                a.evidence.join("; ")
            )
            .unwrap();
        }
    }
    o
}

fn goal_atoms(steps: &[GroundStep], vocab: &Vocabulary) -> Vec<Atom> {
    let mut out = Vec::new();
    for s in steps {
        let p = vocab.primitive(&s.op).unwrap();
        for l in &p.goal {
            let args: Option<Vec<String>> = l
                .args
                .iter()
                .map(|t| match t {
                    Term::Param(n) => s.arg(n).map(str::to_string),
                    Term::Const(c) => Some(c.clone()),
                    Term::Wildcard => None,
                })
                .collect();
            if let (false, Some(args)) = (l.negated, args) {
                out.push(Atom::new(l.pred.clone(), args));
            }
        }
    }
    out
}

struct Run {
    steps: Vec<GroundStep>,
    diags: Vec<Diagnostic>,
    rendered: String,
}

fn run(scene_ref: &str, instruction: &str, step_lines: &[&str]) -> (Scene, Vec<DraftStep>, Run) {
    let std = stdlib::get();
    let mut sources = std.sources.clone();
    let sc = scene(scene_ref, &mut sources);
    let iid: SourceId = sources.add("<instruction>", instruction.to_string());
    let drafts = support::steps::parse_steps(step_lines, instruction);
    let (steps, diags) = ground::ground(&drafts, &sc, &std.vocab, iid);
    let rendered = to_text(&diags, &sources, TextOptions::default());
    (
        sc,
        drafts,
        Run {
            steps,
            diags,
            rendered,
        },
    )
}

#[test]
fn libero_tasks_ground_to_their_goals() {
    let text = std::fs::read_to_string(
        Path::new(env!("CARGO_MANIFEST_DIR")).join("tests/fixtures/ground/libero.steps"),
    )
    .unwrap();
    let vocab = &stdlib::get().vocab;
    let mut n = 0;
    let mut failures = Vec::new();
    let mut summary = String::new();
    for block in text.split("\ntask ").skip(1) {
        let mut lines = block.lines();
        let task = lines.next().unwrap().trim().to_string();
        let steps: Vec<&str> = lines
            .map(str::trim)
            .filter(|l| l.starts_with("step "))
            .collect();
        let path = format!("libero/{task}.bddl");
        let mut tmp = Sources::new();
        let instruction = scene(&path, &mut tmp).language.unwrap();
        let (sc, _, r) = run(&path, &instruction, &steps);
        n += 1;
        let produced = goal_atoms(&r.steps, vocab);
        let missing: Vec<String> = sc
            .goal
            .iter()
            .filter(|g| !produced.contains(g) && !sc.init.contains(g))
            .map(|g| g.to_string())
            .collect();
        if has_errors(&r.diags) || !missing.is_empty() {
            failures.push(format!(
                "{task}: {instruction}\n  missing goal atoms: {missing:?}\n{}\n{}",
                show_steps(&r.steps),
                r.rendered
            ));
        }
        writeln!(
            summary,
            "== {task}\n\"{instruction}\"\n{}{}",
            show_steps(&r.steps),
            r.rendered
        )
        .unwrap();
    }
    assert_eq!(n, 40);
    assert!(
        failures.is_empty(),
        "{} of 40 tasks fail:\n{}",
        failures.len(),
        failures.join("\n")
    );
    insta::assert_snapshot!(summary);
}

#[test]
fn cases() {
    insta::glob!("fixtures/ground/cases", "*.ground", |path| {
        let text = std::fs::read_to_string(path).unwrap();
        let mut scene_ref = None;
        let mut instruction = None;
        let mut steps = Vec::new();
        for l in text.lines().map(str::trim) {
            if let Some(s) = l.strip_prefix("scene:") {
                scene_ref = Some(s.trim().to_string());
            } else if let Some(s) = l.strip_prefix("instruction:") {
                instruction = Some(s.trim().to_string());
            } else if l.starts_with("step ") {
                steps.push(l);
            }
        }
        let (_, _, r) = run(
            &scene_ref.expect("scene:"),
            instruction.as_deref().expect("instruction:"),
            &steps,
        );
        insta::assert_snapshot!(format!(
            "{text}\n--- grounded ---\n{}\n--- diagnostics ---\n{}",
            show_steps(&r.steps),
            r.rendered
        ));
    });
}
