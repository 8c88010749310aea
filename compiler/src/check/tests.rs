//! Unit tests of the symbolic executor on a small hand-built vocabulary (the stdlib-backed
//! end-to-end cases live in the driver's fixtures).

use super::*;
use crate::diag::{Code, Diagnostic, Severity, SourceId};
use crate::ir::InsertReason;
use crate::scene::{Atom, Entity, EntityKind, Region, Scene};
use crate::vocab::{Condition, Literal, Param, Primitive, RepairCall, Term, Vocabulary};
use std::borrow::Cow;

fn lit(s: &str) -> Literal {
    let (negated, s) = match s.strip_prefix('!') {
        Some(r) => (true, r),
        None => (false, s),
    };
    let atom: Atom = s.parse().unwrap();
    let args = atom
        .args
        .iter()
        .map(|a| match a.as_str() {
            "_" => Term::Wildcard,
            p if p.chars().all(|c| c.is_ascii_lowercase() || c == '_') && !p.contains("_1") => {
                Term::Param(p.into())
            }
            c => Term::Const(c.into()),
        })
        .collect();
    Literal {
        negated,
        pred: atom.pred,
        args,
    }
}

fn prim(
    name: &str,
    params: &[(&str, &str)],
    pre: &[&str],
    eff: &[&str],
    goal: &[&str],
) -> Primitive {
    Primitive {
        name: name.into(),
        params: params
            .iter()
            .map(|(n, t)| Param {
                name: n.to_string(),
                types: vec![t.to_string()],
                aliases: vec![],
                keyword: None,
            })
            .collect(),
        pre: pre
            .iter()
            .map(|p| {
                let (p, repair) = match p.split_once(" repair ") {
                    Some((p, r)) => {
                        let a: Atom = r.parse().unwrap();
                        (
                            p,
                            Some(RepairCall {
                                op: a.pred,
                                args: a.args.into_iter().map(Term::Param).collect(),
                            }),
                        )
                    }
                    None => (*p, None),
                };
                let (p, when) = match p.split_once(" when ") {
                    Some((p, w)) => {
                        let (a, b) = w.split_once(": ").unwrap();
                        (p, Some((a.to_string(), b.to_string())))
                    }
                    None => (p, None),
                };
                Condition {
                    unless: None,
                    literal: lit(p),
                    when,
                    hint: Some("fix it".into()),
                    repair,
                }
            })
            .collect(),
        effects: eff.iter().map(|e| lit(e)).collect(),
        goal: goal.iter().map(|g| lit(g)).collect(),
        doc: None,
        site: Default::default(),
    }
}

fn vocab() -> Vocabulary {
    Vocabulary {
        primitives: vec![
            prim(
                "pick",
                &[("object", "Graspable")],
                &["HandEmpty()"],
                &[
                    "!HandEmpty()",
                    "Holding(object)",
                    "!On(object, _)",
                    "!In(object, _)",
                ],
                &[],
            ),
            prim(
                "place_on",
                &[("object", "Graspable"), ("support", "Surface")],
                &["Holding(object) repair pick(object)"],
                &["!Holding(object)", "HandEmpty()", "On(object, support)"],
                &["On(object, support)"],
            ),
            prim(
                "place_in",
                &[("object", "Graspable"), ("container", "Container")],
                &[
                    "Holding(object) repair pick(object)",
                    "Open(container) when container: Openable",
                ],
                &["!Holding(object)", "HandEmpty()", "In(object, container)"],
                &["In(object, container)"],
            ),
            prim(
                "open",
                &[("object", "Openable")],
                &["HandEmpty()", "!Open(object)"],
                &["Open(object)", "!Close(object)"],
                &["Open(object)"],
            ),
            prim(
                "close",
                &[("object", "Openable")],
                &["HandEmpty()", "!Close(object)"],
                &["Close(object)", "!Open(object)"],
                &["Close(object)"],
            ),
            prim(
                "turn_on",
                &[("object", "Switchable")],
                &["HandEmpty()", "!Turnon(object)"],
                &["Turnon(object)", "!Turnoff(object)"],
                &["Turnon(object)"],
            ),
        ],
        types: [
            "Thing",
            "Graspable",
            "Surface",
            "Container",
            "Openable",
            "Switchable",
        ]
        .iter()
        .map(|t| crate::vocab::TypeDecl {
            name: t.to_string(),
            supertypes: vec![],
            doc: None,
            site: Default::default(),
        })
        .collect(),
        predicates: [
            ("On", &["Thing", "Thing"][..]),
            ("In", &["Thing", "Container"]),
            ("Open", &["Openable"]),
            ("Close", &["Openable"]),
        ]
        .iter()
        .map(|(n, ps)| crate::vocab::PredicateDecl {
            name: n.to_string(),
            params: ps.iter().map(|p| p.to_string()).collect(),
            keywords: vec![None; ps.len()],
            doc: None,
            site: Default::default(),
        })
        .collect(),
        ..Default::default()
    }
}

fn scene() -> Scene {
    let ent = |n: &str, c: &str, k| Entity {
        name: n.into(),
        category: c.into(),
        kind: k,
        span: None,
    };
    Scene {
        id: "t".into(),
        fixtures: vec![
            ent("table", "table", EntityKind::Fixture),
            ent("microwave_1", "microwave", EntityKind::Fixture),
            ent("stove_1", "flat_stove", EntityKind::Fixture),
        ],
        objects: vec![
            ent("mug_1", "porcelain_mug", EntityKind::Object),
            ent("plate_1", "plate", EntityKind::Object),
        ],
        regions: vec![Region {
            name: "microwave_1_heating_region".into(),
            local: "heating_region".into(),
            target: "microwave_1".into(),
            ranges: vec![],
            yaw: None,
            span: None,
        }],
        init: vec![
            Atom::new("On", ["mug_1", "table"]),
            Atom::new("On", ["plate_1", "table"]),
        ],
        ..Default::default()
    }
}

fn types_of<'a>(name: &str) -> Cow<'a, [String]> {
    let t: &[&str] = match name {
        "mug_1" | "plate_1" => &["Graspable", "Surface"],
        "microwave_1" => &["Openable", "Fixture"],
        "microwave_1_heating_region" => &["Container", "Region"],
        "stove_1" => &["Switchable", "Fixture"],
        _ => &["Surface"],
    };
    t.iter().map(|s| s.to_string()).collect()
}

fn step(op: &str, args: &[(&str, &str)]) -> BoundStep {
    BoundStep {
        op: op.into(),
        args: args
            .iter()
            .map(|(a, b)| (a.to_string(), b.to_string()))
            .collect(),
        span: Some(0..1),
        inserted: None,
        alternatives: Vec::new(),
    }
}

fn run(steps: &[BoundStep], scene: &Scene, sg: SceneGoal) -> (CheckedPlan, Vec<Diagnostic>) {
    let opts = CheckOptions {
        source: SourceId(0),
        scene_goal: sg,
    };
    check(
        steps,
        scene,
        &vocab(),
        &types_of,
        &opts,
        &Initial::of(scene, &types_of),
    )
}

fn codes(d: &[Diagnostic]) -> Vec<&str> {
    d.iter().map(|d| d.code.as_str()).collect()
}

#[test]
fn implicit_pick_is_inserted_and_flagged() {
    let (plan, diags) = run(
        &[step(
            "place_on",
            &[("object", "mug_1"), ("support", "plate_1")],
        )],
        &scene(),
        SceneGoal::Ignore,
    );
    assert_eq!(plan.steps.len(), 2, "{diags:?}");
    assert_eq!(plan.steps[0].op, "pick");
    assert_eq!(plan.steps[0].inserted, Some(InsertReason::ImplicitPick));
    assert_eq!(plan.steps[1].inserted, None);
    assert_eq!(
        plan.steps[0].effects,
        vec!["!HandEmpty()", "Holding(mug_1)", "!On(mug_1, table)"]
    );
    assert_eq!(plan.goal, vec![Atom::new("On", ["mug_1", "plate_1"])]);
    assert!(codes(&diags).contains(&"N0402"));
    assert!(!crate::diag::has_errors(&diags));
}

#[test]
fn closed_microwave_is_reported_at_the_failing_step_with_a_hint() {
    let steps = [
        step("pick", &[("object", "mug_1")]),
        step(
            "place_in",
            &[
                ("object", "mug_1"),
                ("container", "microwave_1_heating_region"),
            ],
        ),
    ];
    // The container is the heating region; the Openable is the microwave that encloses it:
    // the guard and `Open(container)` are coerced to the owner.
    let (_, diags) = run(&steps, &scene(), SceneGoal::Ignore);
    let err = diags
        .iter()
        .find(|d| d.is_error())
        .expect("the closed microwave is reported");
    assert!(err.message.contains("Open(microwave_1)"), "{}", err.message);
    // An entity typed Openable and Container must be open too.
    fn types<'a>(n: &str) -> Cow<'a, [String]> {
        if n == "microwave_1" {
            Cow::Owned(vec!["Openable".into(), "Container".into()])
        } else {
            types_of(n)
        }
    }
    let steps = [
        step("pick", &[("object", "mug_1")]),
        step(
            "place_in",
            &[("object", "mug_1"), ("container", "microwave_1")],
        ),
        step("close", &[("object", "microwave_1")]),
    ];
    let opts = CheckOptions {
        source: SourceId(0),
        scene_goal: SceneGoal::Ignore,
    };
    let scene = scene();
    let (plan, diags) = check(
        &steps,
        &scene,
        &vocab(),
        &types,
        &opts,
        &Initial::of(&scene, &types),
    );
    let err = diags
        .iter()
        .find(|d| d.severity == Severity::Error)
        .expect("an error");
    assert_eq!(err.code, Code::UnmetPrecondition);
    assert!(
        err.message.contains("step 2 (place_in mug_1 microwave_1)"),
        "{}",
        err.message
    );
    assert!(err.message.contains("Open(microwave_1)"), "{}", err.message);
    assert_eq!(err.help.as_deref(), Some("microwave_1: fix it"));
    assert!(
        err.notes.iter().any(|n| n.contains("1 later step")),
        "{:?}",
        err.notes
    );
    assert_eq!(plan.steps.len(), 2);
}

#[test]
fn defaults_are_assumed_and_noted() {
    let (state, assumed) = initial_state(&scene(), &types_of);
    assert!(state.contains(&Atom::new("Close", ["microwave_1"])));
    assert!(state.contains(&Atom::new("Turnoff", ["stove_1"])));
    assert!(state.contains(&Atom::new("HandEmpty", Vec::<String>::new())));
    assert_eq!(assumed.len(), 2);
    let mut s = scene();
    s.init.push(Atom::new("Open", ["microwave_1"]));
    let (state, assumed) = initial_state(&s, &types_of);
    assert!(!state.contains(&Atom::new("Close", ["microwave_1"])));
    assert_eq!(assumed.len(), 1);
}

#[test]
fn a_step_whose_goal_already_holds_is_skipped_with_a_warning_and_kept_in_the_goal() {
    let steps = [
        step("open", &[("object", "microwave_1")]),
        step("open", &[("object", "microwave_1")]),
    ];
    let (plan, diags) = run(&steps, &scene(), SceneGoal::Ignore);
    assert!(!crate::diag::has_errors(&diags), "{diags:?}");
    assert_eq!(plan.steps.len(), 1, "the second open is left out");
    let w = diags
        .iter()
        .find(|d| d.code == Code::GoalAlreadyHolds)
        .unwrap();
    assert!(
        w.message.contains("Open(microwave_1) already holds"),
        "{}",
        w.message
    );
    assert_eq!(plan.goal, vec![Atom::new("Open", ["microwave_1"])]);
}

#[test]
fn goal_keeps_only_atoms_true_at_the_end() {
    let steps = [
        step("open", &[("object", "microwave_1")]),
        step("close", &[("object", "microwave_1")]),
    ];
    let (plan, _) = run(&steps, &scene(), SceneGoal::Ignore);
    assert_eq!(plan.goal, vec![Atom::new("Close", ["microwave_1"])]);
}

#[test]
fn scene_goal_is_completed_or_required() {
    let mut s = scene();
    s.goal = vec![
        Atom::new("On", ["mug_1", "plate_1"]),
        Atom::new("Turnon", ["stove_1"]),
    ];
    let steps = [step(
        "place_on",
        &[("object", "mug_1"), ("support", "plate_1")],
    )];
    let (plan, diags) = run(&steps, &s, SceneGoal::Complete);
    assert_eq!(plan.steps.last().unwrap().op, "turn_on");
    assert_eq!(
        plan.steps.last().unwrap().inserted,
        Some(InsertReason::SceneGoal)
    );
    assert_eq!(plan.goal_from_scene, vec![Atom::new("Turnon", ["stove_1"])]);
    assert!(plan.goal.contains(&Atom::new("Turnon", ["stove_1"])));
    assert!(codes(&diags).contains(&"W0401"));
    let (_, diags) = run(&steps, &s, SceneGoal::Require);
    assert!(
        diags.iter().any(|d| d.code == Code::GoalNotSatisfied),
        "{diags:?}"
    );
}

#[test]
fn conflicting_scene_goal_is_a_warning_not_a_step() {
    let mut s = scene();
    s.goal = vec![Atom::new("On", ["mug_1", "table"])];
    let steps = [step(
        "place_on",
        &[("object", "mug_1"), ("support", "plate_1")],
    )];
    let (plan, diags) = run(&steps, &s, SceneGoal::Complete);
    assert_eq!(plan.steps.len(), 2);
    assert!(
        diags.iter().any(|d| d.code == Code::GoalDiffersFromScene),
        "{diags:?}"
    );
}

#[test]
fn argument_errors_are_all_reported() {
    let steps = [
        step("plce_on", &[("object", "mug_1")]),
        step("place_on", &[("objekt", "mug_1"), ("support", "plate_1")]),
    ];
    let (_, diags) = run(&steps, &scene(), SceneGoal::Ignore);
    let c = codes(&diags);
    assert!(c.contains(&"E0402"), "{c:?}");
    assert_eq!(c.iter().filter(|c| **c == "E0403").count(), 2, "{diags:?}");
    let unknown = diags
        .iter()
        .find(|d| d.code == Code::UnknownPrimitive)
        .unwrap();
    assert_eq!(unknown.help.as_deref(), Some("did you mean `place_on`?"));
}

#[test]
fn a_step_that_binds_one_thing_to_two_parameters_is_refused() {
    let steps = [
        step("pick", &[("object", "mug_1")]),
        step("place_on", &[("object", "mug_1"), ("support", "mug_1")]),
    ];
    let (_, diags) = run(&steps, &scene(), SceneGoal::Ignore);
    let d = diags
        .iter()
        .find(|d| d.code == Code::BadStepArguments)
        .unwrap_or_else(|| panic!("{diags:?}"));
    assert!(
        d.message.contains("`mug_1` to both `object` and `support`"),
        "{}",
        d.message
    );
}
