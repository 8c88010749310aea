//! Checking a file's plans: every argument must name a thing of the plan's scene
//! (`E0812`, did-you-mean) whose types fit the parameter (`E0301`); then the driver's
//! VAL-style checker runs ([`Session::check_steps`]; with a scene goal, `E0404` when the
//! plan does not reach it). Steps compare as lines `op value...`, values in parameter order.

use super::load::{anchor, has_error_in, Loaded};
use crate::check::{self, BoundStep, SceneGoal};
use crate::diag::{has_errors, suggest::did_you_mean, Code, Diagnostic, SourceId, Span};
use crate::driver::{Compilation, Session};
use crate::ground;
use crate::nsv::decl::{ExpectKind, Module, PlanArg, StepDecl, TestAction};
use crate::scene::{Atom, Scene};
use crate::vocab::{Param, Vocabulary};

/// The outcome of checking one plan.
#[derive(Clone, Debug, Default)]
pub struct PlanCheck {
    /// The steps as the checker ran them (repairs inserted), one line each:
    /// `op value value ...` in parameter order. Empty if the checker did not run.
    pub steps: Vec<String>,
    /// The plan's goal, and the goal atoms the scene demanded beyond it.
    pub goal: Vec<Atom>,
    pub diagnostics: Vec<Diagnostic>,
    /// The checker ran (no argument errors).
    pub ran: bool,
}

/// Check a declared plan (or `expect plan { ... }` steps) against `scene`.
pub fn check_plan(
    session: &mut Session,
    loaded: &Loaded,
    name: &str,
    steps: &[StepDecl],
    anchor_span: &Span,
    scene: &Scene,
) -> PlanCheck {
    let source = loaded.source;
    let mut diags = Vec::new();
    let mut plan_steps = Vec::new();
    let names: Vec<&str> = scene
        .entities()
        .map(|e| e.name.as_str())
        .chain(scene.regions.iter().map(|r| r.name.as_str()))
        .collect();
    for st in steps {
        let prim = session.vocab.primitive(&st.op).cloned();
        let mut args = Vec::new();
        for (i, a) in st.args.iter().enumerate() {
            let param = match (&a.param, &prim) {
                (Some((k, _)), Some(p)) => p.param(k).cloned(),
                (None, Some(p)) => p.params.get(i).cloned(),
                _ => None,
            };
            let key = match (&a.param, &param) {
                (_, Some(p)) => p.name.clone(),
                (Some((k, _)), None) => k.clone(),
                // Positional argument of an unknown primitive, or one too many: the checker
                // reports the step's arguments.
                (None, None) => format!("#{}", i + 1),
            };
            if let Some(p) = param.as_ref().filter(|p| p.keyword.is_none()) {
                diags.extend(check_arg(
                    scene,
                    &session.vocab,
                    source,
                    &st.op,
                    p,
                    a,
                    &names,
                ));
            }
            args.push((key, a.value.clone()));
        }
        plan_steps.push(BoundStep {
            op: st.op.clone(),
            args,
            span: Some(st.span.clone()),
            inserted: None,
            alternatives: Vec::new(),
        });
    }
    if has_errors(&diags) {
        return PlanCheck {
            diagnostics: diags,
            ..Default::default()
        };
    }
    let goal = if scene.goal.is_empty() {
        SceneGoal::Ignore
    } else {
        SceneGoal::Require
    };
    let out = session.check_steps(source, name, &plan_steps, scene, goal);
    diags.extend(
        out.diagnostics
            .iter()
            .cloned()
            .map(|d| anchor(d, source, anchor_span, "in this plan")),
    );
    let (steps, goal) = actual_of(&out);
    PlanCheck {
        steps,
        goal,
        diagnostics: diags,
        ran: out.checked.is_some(),
    }
}

/// An argument of a step of `op` for object parameter `p`: `E0812` if it is not a name
/// of the scene, `E0301` if its types do not fit the parameter.
fn check_arg(
    scene: &Scene,
    vocab: &Vocabulary,
    source: SourceId,
    op: &str,
    p: &Param,
    a: &PlanArg,
    names: &[&str],
) -> Option<Diagnostic> {
    if !scene.has_name(&a.value) {
        let mut d = Diagnostic::new(
            Code::NsvUnknownSceneName,
            format!(
                "`{}` is not an entity or region of scene `{}`",
                a.value, scene.id
            ),
        )
        .at(source, a.value_span.clone(), "not in the scene");
        if let Some(s) = did_you_mean(&a.value, names.iter().copied()) {
            d = d.with_fix(source, a.value_span.clone(), s, "did you mean");
        }
        return Some(d);
    }
    let have = ground::types_of(&a.value, scene, vocab);
    check::argument_type(
        vocab,
        op,
        p,
        &a.value,
        &have,
        Some((source, a.value_span.clone())),
    )
}

/// A checked plan's steps as lines, and its goal.
pub(super) fn actual_of(out: &Compilation) -> (Vec<String>, Vec<Atom>) {
    match &out.checked {
        Some(c) => (
            c.steps
                .iter()
                .map(|s| step_line(&s.op, s.args.iter().map(|(_, v)| v.as_str())))
                .collect(),
            c.goal.iter().chain(&c.goal_from_scene).cloned().collect(),
        ),
        None => (Vec::new(), Vec::new()),
    }
}

fn step_line<'a>(op: &str, values: impl Iterator<Item = &'a str>) -> String {
    let mut s = op.to_string();
    for v in values {
        s.push(' ');
        s.push_str(v);
    }
    s
}

/// Declared steps as lines in the checker's form: values in parameter order.
pub fn declared_lines(session: &Session, steps: &[StepDecl]) -> Vec<String> {
    steps
        .iter()
        .map(|st| {
            let Some(prim) = session.vocab.primitive(&st.op) else {
                return step_line(&st.op, st.args.iter().map(|a| a.value.as_str()));
            };
            let mut slots: Vec<Option<&str>> = vec![None; prim.params.len()];
            let mut extra = Vec::new();
            for (i, a) in st.args.iter().enumerate() {
                let idx = match &a.param {
                    Some((k, _)) => prim
                        .param(k)
                        .and_then(|p| prim.params.iter().position(|q| q.name == p.name)),
                    None => (i < slots.len()).then_some(i),
                };
                match idx {
                    Some(j) if slots[j].is_none() => slots[j] = Some(&a.value),
                    _ => extra.push(a.value.as_str()),
                }
            }
            step_line(&st.op, slots.into_iter().flatten().chain(extra))
        })
        .collect()
}

/// The plans of the file that some test checks while expecting an error: their errors
/// are the test's business, not the file's.
fn expected_to_fail(m: &Module) -> Vec<&str> {
    m.tests
        .iter()
        .filter(|t| {
            t.expects
                .iter()
                .any(|e| matches!(e.kind, ExpectKind::Error { .. }))
        })
        .filter_map(|t| match &t.action {
            Some(TestAction::Check { plan, .. }) => Some(plan.as_str()),
            _ => None,
        })
        .collect()
}

/// Check every plan of the file against its scene (see the module docs). Plans with
/// errors of their own, and plans a test expects to fail, are skipped.
pub fn check_plans(session: &mut Session, loaded: &Loaded) -> Vec<(String, PlanCheck)> {
    let skip = expected_to_fail(&loaded.module);
    let mut out = Vec::new();
    for plan in &loaded.module.plans {
        if skip.contains(&plan.name.as_str()) || has_error_in(loaded, &plan.span) {
            continue;
        }
        let check = match loaded.scene(session, plan.scene) {
            Ok(scene) => check_plan(
                session,
                loaded,
                &plan.name,
                &plan.steps,
                &plan.site.span,
                &scene,
            ),
            // The import's own error is in `loaded.diagnostics`.
            Err(_) => continue,
        };
        out.push((plan.name.clone(), check));
    }
    out
}
