//! The language suites (`tests/language/*.jsonl`) are well-formed, so the figures scored on
//! them mean what they say: every line parses, ids are unique, levels are 1..=5, every
//! scene loads, and every expected plan (and alternative) names primitives with the right
//! number of arguments, each a keyword of its parameter or an entity or region of the
//! scene with the parameter's affordance type, and runs in the scene through the checker
//! without an inserted step. The LIBERO rewrites expect exactly the plan today's compiler
//! makes from the task's own instruction; the playtable sentences are tasks of their own
//! (`"scene_goal": false`). Coverage: at least two rewrites per level of each of the 40
//! development tasks, at least 150 playtable lines over all five playtable scenes (the four
//! BDDL files and `calvin_holding_red.nsv`, the block held at the start) and all five
//! levels.

use nsvla_compiler::check::{BoundStep, SceneGoal};
use nsvla_compiler::devset::{self, plan_steps, SuiteCase, LEVELS};
use nsvla_compiler::driver::Session;
use nsvla_compiler::ground::types_of;
use nsvla_compiler::scene::Scene;
use std::collections::BTreeMap;
use std::path::{Path, PathBuf};

fn repo() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("..")
}

/// The suite's cases, failing the test on any diagnostic of the parser.
fn read(name: &str) -> Vec<SuiteCase> {
    let path = repo().join("tests/language").join(name);
    let text = std::fs::read_to_string(&path).unwrap_or_else(|e| panic!("{name}: {e}"));
    let mut session = Session::new();
    let id = session.sources.add(name, text.clone());
    let (cases, diags) = devset::parse_suite(&text, id);
    let msgs: Vec<String> = diags.iter().map(|d| d.message.clone()).collect();
    assert!(
        msgs.is_empty(),
        "{name} is not well-formed:\n{}",
        msgs.join("\n")
    );
    cases.into_iter().map(|(c, _)| c).collect()
}

/// What is wrong with one expected plan in its scene (empty when nothing is).
fn plan_problems(
    session: &mut Session,
    scene: &Scene,
    case: &SuiteCase,
    plan: &[String],
) -> Vec<String> {
    let mut problems = Vec::new();
    let mut steps = Vec::new();
    for text in plan {
        let words: Vec<&str> = text.split_whitespace().collect();
        let Some(prim) = words.first().and_then(|op| session.vocab.primitive(op)) else {
            problems.push(format!("`{text}`: not a primitive"));
            continue;
        };
        if words.len() - 1 != prim.params.len() {
            problems.push(format!(
                "`{text}`: {} takes {} arguments",
                prim.name,
                prim.params.len()
            ));
            continue;
        }
        let mut args = Vec::new();
        for (param, value) in prim.params.iter().zip(&words[1..]) {
            match &param.keyword {
                Some(words) if !words.iter().any(|w| w == value) => problems.push(format!(
                    "`{text}`: `{value}` is not one of {}'s {words:?}",
                    param.name
                )),
                Some(_) => {}
                None => {
                    let types = types_of(value, scene, &session.vocab);
                    if types.is_empty() {
                        problems.push(format!("`{text}`: `{value}` is not in the scene"));
                    } else if !param.types.is_empty()
                        && !param.types.iter().any(|t| types.contains(t))
                    {
                        problems.push(format!(
                            "`{text}`: `{value}` ({types:?}) does not fit {}: {:?}",
                            param.name, param.types
                        ));
                    }
                }
            }
            args.push((param.name.clone(), value.to_string()));
        }
        steps.push(BoundStep {
            op: prim.name.clone(),
            args,
            span: None,
            inserted: None,
            alternatives: Vec::new(),
        });
    }
    if !problems.is_empty() {
        return problems;
    }
    let source = session
        .sources
        .add(case.id.clone(), case.instruction.clone());
    let out = session.check_steps(source, &case.instruction, &steps, scene, SceneGoal::Ignore);
    for d in out.diagnostics.iter().filter(|d| d.is_error()) {
        problems.push(format!("{}: {}", d.code.as_str(), d.message));
    }
    if let Some(checked) = &out.plan {
        let ran = plan_steps(checked);
        if ran != plan {
            problems.push(format!("the checker changed the plan to {ran:?}"));
        }
    }
    problems
}

/// Every line's scene loads and every plan of it is sound; returns the scenes by path.
fn check_lines(cases: &[SuiteCase]) -> BTreeMap<String, Scene> {
    let mut session = Session::new();
    let mut scenes: BTreeMap<String, Scene> = BTreeMap::new();
    let mut problems = Vec::new();
    for c in cases {
        if !scenes.contains_key(&c.scene) {
            let (scene, diags) = session.load_scene(&repo().join(&c.scene));
            let errors: Vec<String> = diags
                .iter()
                .filter(|d| d.is_error())
                .map(|d| d.message.clone())
                .collect();
            match scene {
                Some(s) if errors.is_empty() => {
                    scenes.insert(c.scene.clone(), s);
                }
                _ => {
                    problems.push(format!(
                        "{}: scene {} does not load: {errors:?}",
                        c.id, c.scene
                    ));
                    continue;
                }
            }
        }
        assert!(LEVELS.contains(&c.level));
        let scene = scenes[&c.scene].clone();
        for plan in std::iter::once(&c.expect).chain(&c.alternatives) {
            for p in plan_problems(&mut session, &scene, c, plan) {
                problems.push(format!("{} ({}): {p}", c.id, c.instruction));
            }
        }
    }
    assert!(
        problems.is_empty(),
        "unsound suite lines:\n{}",
        problems.join("\n")
    );
    scenes
}

#[test]
fn every_libero_rewrite_expects_a_sound_plan_in_its_scene() {
    check_lines(&read("libero_paraphrase.jsonl"));
}

#[test]
fn every_playtable_sentence_expects_a_sound_plan_in_its_scene() {
    check_lines(&read("playtable.jsonl"));
}

#[test]
fn each_development_task_has_two_rewrites_per_level_expecting_its_own_plan() {
    let cases = read("libero_paraphrase.jsonl");
    let tasks = devset::task_files(&repo().join("tests/libero"));
    assert_eq!(tasks.len(), 40);
    let mut session = Session::new();
    let mut problems = Vec::new();
    for path in &tasks {
        let rel = format!(
            "tests/libero/{}",
            path.strip_prefix(repo().join("tests/libero"))
                .unwrap()
                .to_string_lossy()
        );
        let mine: Vec<&SuiteCase> = cases.iter().filter(|c| c.scene == rel).collect();
        for level in LEVELS {
            let n = mine.iter().filter(|c| c.level == level).count();
            if n < 2 {
                problems.push(format!("{rel}: {n} rewrites at level {level}"));
            }
        }
        if mine.len() < 10 {
            problems.push(format!("{rel}: {} rewrites", mine.len()));
        }
        let (scene, _) = session.load_scene(path);
        let scene = scene.expect("a development task loads");
        let own = scene
            .language
            .clone()
            .expect("a development task has a language");
        let out = session.compile(&own, &scene);
        let plan = plan_steps(out.plan.as_ref().expect("a development task compiles"));
        for c in &mine {
            if c.expect != plan {
                problems.push(format!(
                    "{}: expects {:?}, but the task's own instruction compiles to {plan:?}",
                    c.id, c.expect
                ));
            }
            if !c.scene_goal {
                problems.push(format!("{}: a rewrite of the task keeps its goal", c.id));
            }
        }
    }
    for c in &cases {
        if !tasks
            .iter()
            .any(|t| t.ends_with(c.scene.trim_start_matches("tests/libero/")))
        {
            problems.push(format!("{}: {} is not a development task", c.id, c.scene));
        }
    }
    assert!(problems.is_empty(), "{}", problems.join("\n"));
}

#[test]
fn the_playtable_suite_covers_its_five_scenes_and_five_levels() {
    let cases = read("playtable.jsonl");
    assert!(cases.len() >= 150, "{} playtable lines", cases.len());
    let scenes: Vec<&str> = cases.iter().map(|c| c.scene.as_str()).collect();
    for s in [
        "tests/calvin/calvin_base.bddl",
        "tests/calvin/calvin_drawer_open.bddl",
        "tests/calvin/calvin_lights_on.bddl",
        "tests/calvin/calvin_stacked.bddl",
        "tests/calvin/calvin_holding_red.nsv",
    ] {
        assert!(scenes.contains(&s), "no line uses {s}");
    }
    for level in LEVELS {
        let n = cases.iter().filter(|c| c.level == level).count();
        assert!(n >= 25, "{n} playtable lines at level {level}");
    }
    let with_goal: Vec<&str> = cases
        .iter()
        .filter(|c| c.scene_goal)
        .map(|c| c.id.as_str())
        .collect();
    assert!(
        with_goal.is_empty(),
        "playtable sentences are tasks of their own, not the scene file's: {with_goal:?}"
    );
}

/// Score a suite through the same `devset::run_suite` as `nsvlac devset --suite`, print the
/// table (and, with `NSVLA_SUITE_FAILURES=1`, every line that does not match), and return
/// the exact percentage per level (1..=5) and over all lines.
fn score(name: &str) -> Vec<f64> {
    let cases = read(name);
    let mut session = Session::new();
    let id = session.sources.add(name, String::new());
    let results = devset::run_suite(&cases, &[], id, &repo(), &mut session)
        .unwrap_or_else(|d| panic!("{name} cannot be scored: {d:?}"));
    let rows = devset::level_table(&results);
    println!("{name}:");
    for r in &rows {
        println!(
            "  level {:>3}  {:>3} lines  exact {:5.1} %  refused {:5.1} %  wrong {:5.1} %  {:?}",
            r.level.map_or("all".to_string(), |l| l.to_string()),
            r.total,
            r.percent(r.exact),
            r.percent(r.refused),
            r.percent(r.wrong),
            &r.codes[..r.codes.len().min(4)]
        );
    }
    if std::env::var_os("NSVLA_SUITE_FAILURES").is_some() {
        for r in results
            .iter()
            .filter(|r| r.outcome != devset::Outcome::Exact)
        {
            println!(
                "  {:?} {} [{}] {}\n      expected {:?}\n      got      {:?}\n      {}",
                r.outcome,
                r.case.id,
                r.case.level,
                r.case.instruction,
                r.case.expect,
                r.got,
                r.errors.join("\n      ")
            );
        }
    }
    rows.iter().map(|r| r.percent(r.exact)).collect()
}

/// The suites never score below the figures this branch reached (issue #12 items 1-2): a
/// change that loses a sentence the compiler understood fails here. The floors are the
/// exact percentages measured with the semantic route off (main after lang6, lang7 and
/// lang8, 2026-12-25), rounded down, a point lower where the figure is whole; raise them when
/// the compiler improves.
#[test]
fn the_suites_score_at_least_their_recorded_floors() {
    const PARAPHRASE: [f64; 6] = [99.0, 96.0, 94.0, 94.0, 88.0, 94.0];
    const PLAYTABLE: [f64; 6] = [99.0, 99.0, 92.0, 92.0, 89.0, 94.0];
    for (name, floor) in [
        ("libero_paraphrase.jsonl", PARAPHRASE),
        ("playtable.jsonl", PLAYTABLE),
    ] {
        let got = score(name);
        for (i, (g, f)) in got.iter().zip(floor).enumerate() {
            let row = if i + 1 == got.len() {
                "all".to_string()
            } else {
                format!("{}", i + 1)
            };
            assert!(
                *g >= f,
                "{name} level {row}: {g:.1} % exact, below its floor {f:.1} %"
            );
        }
    }
}
