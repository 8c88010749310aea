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
use nsvla_compiler::driver;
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

/// Ground `instruction` in the scene. With `step_lines`, the draft steps are the
/// hand-written ones; without, they come from the instruction parser (`Parser::parse` and
/// `Parser::lower`), whose diagnostics are reported too.
fn run(scene_ref: &str, instruction: &str, step_lines: &[&str]) -> (Scene, Vec<DraftStep>, Run) {
    let std = stdlib::get();
    let mut sources = std.sources.clone();
    let sc = scene(scene_ref, &mut sources);
    let iid: SourceId = sources.add("<instruction>", instruction.to_string());
    let mut diags = Vec::new();
    let drafts = if step_lines.is_empty() {
        let parser = driver::stdlib_parser();
        let (ins, d) = parser.parse(instruction, iid);
        diags.extend(d);
        let (drafts, d) = parser.lower(&ins, &std.vocab, iid);
        diags.extend(d);
        drafts
    } else {
        support::steps::parse_steps(step_lines, instruction)
    };
    let index = ground::SceneIndex::new(&sc, &std.vocab);
    let (steps, d) = ground::ground(&drafts, &sc, &std.vocab, &index, iid);
    diags.extend(d);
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

/// The same 40 tasks end to end: the instruction parser's draft steps, grounded, reach
/// the task's goal; and they ground to the same steps as the hand-written drafts.
#[test]
fn libero_tasks_end_to_end() {
    let text = std::fs::read_to_string(
        Path::new(env!("CARGO_MANIFEST_DIR")).join("tests/fixtures/ground/libero.steps"),
    )
    .unwrap();
    let vocab = &stdlib::get().vocab;
    let mut failures = Vec::new();
    for block in text.split("\ntask ").skip(1) {
        let mut lines = block.lines();
        let task = lines.next().unwrap().trim().to_string();
        let hand: Vec<&str> = lines
            .map(str::trim)
            .filter(|l| l.starts_with("step "))
            .collect();
        let path = format!("libero/{task}.bddl");
        let mut tmp = Sources::new();
        let instruction = scene(&path, &mut tmp).language.unwrap();
        let (sc, _, r) = run(&path, &instruction, &[]);
        let (_, _, h) = run(&path, &instruction, &hand);
        let produced = goal_atoms(&r.steps, vocab);
        let missing: Vec<String> = sc
            .goal
            .iter()
            .filter(|g| !produced.contains(g) && !sc.init.contains(g))
            .map(|g| g.to_string())
            .collect();
        let same = show_bindings(&r.steps) == show_bindings(&h.steps);
        if has_errors(&r.diags) || !missing.is_empty() || !same {
            failures.push(format!(
                "{task}: {instruction}\n  missing goal atoms: {missing:?}\n  parser:\n{}  hand:\n{}{}",
                show_bindings(&r.steps),
                show_bindings(&h.steps),
                r.rendered
            ));
        }
    }
    assert!(
        failures.is_empty(),
        "{} of 40 tasks fail end to end:\n{}",
        failures.len(),
        failures.join("\n")
    );
}

fn show_bindings(steps: &[GroundStep]) -> String {
    steps
        .iter()
        .map(|s| {
            format!(
                "    {}({})\n",
                s.op,
                s.args
                    .iter()
                    .map(|a| format!("{}={}", a.slot, a.value))
                    .collect::<Vec<_>>()
                    .join(", ")
            )
        })
        .collect()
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

/// Every machine-applicable fix of an ambiguity, applied to the instruction, makes the
/// noun phrase ground to the thing the fix says it means (through the real parser).
#[test]
fn ambiguity_fixes_disambiguate() {
    use nsvla_compiler::diag::{Code, Fix};
    let cases = [
        ("stdlib:kitchen_two_plates", "put the mug on the plate"),
        ("stdlib:kitchen", "open the drawer"),
        ("libero/libero_10/LIVING_ROOM_SCENE5_put_the_white_mug_on_the_left_plate_and_put_the_yellow_and_white_mug_on_the_right_plate.bddl", "put the mug on the plate"),
        ("libero/libero_spatial/pick_up_the_black_bowl_on_the_ramekin_and_place_it_on_the_plate.bddl", "pick up the black bowl and place it on the plate"),
        ("libero/libero_spatial/pick_up_the_black_bowl_next_to_the_plate_and_place_it_on_the_plate.bddl", "put the bowl on the plate"),
        ("./scenes/geometry.bddl", "put the mug on the plate"),
    ];
    let mut applied = 0;
    for (scene_ref, text) in cases {
        let (_, _, r) = run(scene_ref, text, &[]);
        let amb: Vec<&Diagnostic> = r
            .diags
            .iter()
            .filter(|d| d.code == Code::GroundAmbiguous)
            .collect();
        assert!(!amb.is_empty(), "{text}: not ambiguous in {scene_ref}");
        let most = amb.iter().map(|d| d.fixes.len()).max().unwrap();
        assert!(most > 0, "{text}: no fixes");
        for k in 0..most {
            // The k-th alternative of every ambiguity, applied together.
            let mut fixes: Vec<&Fix> = amb
                .iter()
                .filter_map(|d| d.fixes.get(k % d.fixes.len()))
                .collect();
            fixes.sort_by_key(|f| std::cmp::Reverse(f.span.start));
            let mut fixed = text.to_string();
            for f in &fixes {
                fixed.replace_range(f.span.clone(), &f.replacement);
            }
            let (_, _, r2) = run(scene_ref, &fixed, &[]);
            assert!(
                !has_errors(&r2.diags),
                "`{fixed}` (fixed from `{text}`) still fails:\n{}",
                r2.rendered
            );
            for f in &fixes {
                let meant = f.message.split('`').nth(1).unwrap();
                assert!(
                    r2.steps
                        .iter()
                        .flat_map(|s| &s.args)
                        .any(|a| a.value == meant || a.value.starts_with(&format!("{meant}_"))),
                    "`{fixed}` does not ground to `{meant}`:\n{}",
                    show_steps(&r2.steps)
                );
                applied += 1;
            }
        }
    }
    assert!(applied >= 12, "{applied}");
}

#[test]
#[allow(clippy::result_large_err)]
fn loose_names_of_external_plans() {
    let std = stdlib::get();
    let mut sources = Sources::new();
    let living5 = scene("libero/libero_10/LIVING_ROOM_SCENE5_put_the_white_mug_on_the_left_plate_and_put_the_yellow_and_white_mug_on_the_right_plate.bddl", &mut sources);
    let living1 = scene("libero/libero_10/LIVING_ROOM_SCENE1_put_both_the_alphabet_soup_and_the_cream_cheese_box_in_the_basket.bddl", &mut sources);
    let t = |v: &[&str]| v.iter().map(|s| s.to_string()).collect::<Vec<_>>();
    let r = |text: &str, types: &[&str], s: &Scene| {
        ground::resolve_name(
            text,
            &t(types),
            s,
            &std.vocab,
            &ground::SceneIndex::new(s, &std.vocab),
        )
    };
    assert_eq!(
        r("white_mug", &["Graspable"], &living5).unwrap(),
        "porcelain_mug_1"
    );
    assert_eq!(
        r("yellow_white_mug", &["Graspable"], &living5).unwrap(),
        "white_yellow_mug_1"
    );
    assert_eq!(r("left_plate", &["Surface"], &living5).unwrap(), "plate_1");
    assert_eq!(r("right plate", &["Surface"], &living5).unwrap(), "plate_2");
    assert_eq!(r("plate_2", &["Surface"], &living5).unwrap(), "plate_2");
    assert_eq!(
        r("basket", &["Container"], &living1).unwrap(),
        "basket_1_contain_region"
    );
    assert_eq!(
        r("cream_cheese_box", &["Graspable"], &living1).unwrap(),
        "cream_cheese_1"
    );
    let e = r("mug", &["Graspable"], &living5).unwrap_err();
    assert_eq!(e.code.as_str(), "E0201");
    assert!(e.primary.is_none(), "loose names have no span of their own");
    assert!(
        !e.fixes.iter().any(|f| f.span != (0..0)),
        "no fixes into a phantom source"
    );
    assert_eq!(
        r("kettle", &[], &living5).unwrap_err().code.as_str(),
        "E0202"
    );
}

#[test]
fn types_of_scene_names() {
    let std = stdlib::get();
    let mut sources = Sources::new();
    let living1 = scene("libero/libero_10/LIVING_ROOM_SCENE1_put_both_the_alphabet_soup_and_the_cream_cheese_box_in_the_basket.bddl", &mut sources);
    let unknown = scene("./scenes/unknown.bddl", &mut sources);
    let t = |n: &str, s: &Scene| ground::types_of(n, s, &std.vocab);
    assert_eq!(
        t("basket_1_contain_region", &living1),
        ["Container", "Thing"]
    );
    assert_eq!(
        t("basket_1", &living1),
        ["Graspable", "Thing", "Pushable", "Rotatable"]
    );
    assert_eq!(
        t("living_room_table_basket_init_region", &living1),
        ["Region", "Surface", "Thing"]
    );
    assert_eq!(
        t("living_room_table", &living1),
        ["Fixture", "Surface", "Thing"]
    );
    assert_eq!(
        t("green_teapot_1", &unknown),
        ["Graspable", "Thing", "Pushable", "Rotatable"]
    );
    assert!(t("no_such_thing", &living1).is_empty());
    let kitchen = std.scene("kitchen").unwrap();
    assert_eq!(
        t("wooden_cabinet_1_top_region", kitchen),
        ["Container", "Openable", "Thing"]
    );
    assert_eq!(
        t("flat_stove_1", kitchen),
        ["Fixture", "Switchable", "Thing"]
    );
}
