//! Reaching the task file's own goal ([`SceneGoal::Complete`]: append a step whose goal
//! literal yields a missing atom, `W0401`; a contradicting placement is `W0402`) or
//! requiring it ([`SceneGoal::Require`]: `E0404`, VAL's "goal not satisfied").

use super::checker::{apply, checked_step, describe, Bindings, Checker, History};
use super::model::{CheckedPlan, SceneGoal, State};
use crate::diag::{Code, Diagnostic};
use crate::ir::InsertReason;
use crate::scene::{Atom, Scene};
use crate::vocab::{Primitive, RepairCall, Term};
use std::collections::BTreeSet;

/// Reach the task file's goal atoms that the plan leaves out.
pub(super) fn complete_scene_goal<'a>(
    ck: &mut Checker<'a>,
    scene: &Scene,
    state: &mut State,
    hist: &mut History<'a>,
    plan: &mut CheckedPlan,
    goal: &mut Vec<Atom>,
) {
    let produced: BTreeSet<Atom> = goal.iter().filter(|g| state.contains(g)).cloned().collect();
    for want in &scene.goal {
        if state.contains(want) {
            if !produced.contains(want) {
                // Holds anyway (e.g. already true initially): part of the goal, from the scene.
                plan.goal_from_scene.push(want.clone());
                goal.push(want.clone());
            }
            continue;
        }
        if ck.opts.scene_goal == SceneGoal::Require {
            ck.diags.push(
                Diagnostic::new(
                    Code::GoalNotSatisfied,
                    format!("the plan ends without {want}, which the task's goal demands"),
                )
                .with_note(format!("the task's goal is {}", list(&scene.goal))),
            );
            continue;
        }
        // A conflicting placement: the plan puts the same object elsewhere.
        if let Some(conflict) = goal
            .iter()
            .find(|g| g.pred == want.pred && g.args.first() == want.args.first() && g != &want)
        {
            ck.diags.push(Diagnostic::new(
                Code::GoalDiffersFromScene,
                format!("the instruction asks for {conflict}, but the task file's goal wants {want}"),
            ).with_note(format!("the task's goal is {}", list(&scene.goal))));
            continue;
        }
        match reaching_step(ck, want, state) {
            Some((prim, env, repair)) => {
                let mut appended = Vec::new();
                for (p, e) in repair.into_iter().chain([(prim, env)]) {
                    let index = plan.steps.len();
                    let pre = ck.applied_pre(p, &e, state);
                    let (effects, _) = apply(ck, p, &e, state, hist, index);
                    let step = checked_step(p, &e, None, Some(InsertReason::SceneGoal), pre, effects);
                    appended.push(describe(&step, index));
                    plan.steps.push(step);
                }
                ck.diags.push(
                    Diagnostic::new(Code::SceneGoalNotInInstruction, format!("the task file's goal also demands {want}, which the instruction does not mention"))
                        .with_note(format!("appended {} to reach it (flagged `inserted: scene_goal` in the IR)", appended.join(" and "))),
                );
                plan.goal_from_scene.push(want.clone());
                goal.push(want.clone());
            }
            None => ck.diags.push(Diagnostic::new(
                Code::SceneGoalNotInInstruction,
                format!("the task file's goal also demands {want}, which the instruction does not mention and no single step can reach from the plan's end"),
            )),
        }
    }
}

fn list(atoms: &[Atom]) -> String {
    atoms
        .iter()
        .map(Atom::to_string)
        .collect::<Vec<_>>()
        .join(", ")
}

/// A primitive whose goal literal yields `want`, with its parameters bound from the atom,
/// whose parameter types accept the bound names and whose preconditions hold in `state`,
/// directly or after the declared repair of one unmet precondition (the repair step is
/// returned first: `place_on` after an inserted `pick` is preferred to a `push_to`, in the
/// vocabulary's order of declaration).
#[allow(clippy::type_complexity)]
fn reaching_step<'a>(
    ck: &Checker<'a>,
    want: &Atom,
    state: &State,
) -> Option<(&'a Primitive, Bindings, Option<(&'a Primitive, Bindings)>)> {
    for prim in &ck.vocab.primitives {
        for g in prim
            .goal
            .iter()
            .filter(|g| !g.negated && g.pred == want.pred && g.args.len() == want.args.len())
        {
            let mut env = Bindings::new();
            let ok = g.args.iter().zip(&want.args).all(|(t, v)| match t {
                Term::Param(p) => env.insert(p.clone(), v.clone()).is_none_or(|old| &old == v),
                Term::Const(c) => c == v,
                Term::Wildcard => true,
            });
            if !ok || env.len() != prim.params.len() {
                continue;
            }
            let typed = prim.params.iter().all(|p| {
                let tys = (ck.types_of)(&env[&p.name]);
                p.keyword.is_some() || p.types.iter().any(|t| tys.contains(t))
            });
            if !typed {
                continue;
            }
            let Some(i) = ck.unmet(prim, &env, state) else {
                return Some((prim, env, None));
            };
            if let Some(repair) = repair_for(ck, prim, &env, i, state) {
                return Some((prim, env, Some(repair)));
            }
        }
    }
    None
}

/// A repair call bound to the enclosing step's arguments; `None` if the repair names an
/// unknown primitive or leaves one of its parameters unbound. A region whose owner has the
/// repair parameter's type stands for its owner (`open(container)` of a microwave's
/// heating region opens `microwave_1`).
pub(super) fn bind_repair<'a>(
    ck: &Checker<'a>,
    repair: &RepairCall,
    env: &Bindings,
) -> Option<(&'a Primitive, Bindings)> {
    let rprim = ck.vocab.primitive(&repair.op)?;
    let renv: Bindings = rprim
        .params
        .iter()
        .zip(&repair.args)
        .filter_map(|(p, t)| match t {
            Term::Param(name) => env.get(name).map(|v| {
                let v = match &p.keyword {
                    Some(_) => v.clone(),
                    None => p
                        .types
                        .iter()
                        .find_map(|ty| ck.coerce(v, ty))
                        .unwrap_or(v)
                        .to_string(),
                };
                (p.name.clone(), v)
            }),
            Term::Const(c) => Some((p.name.clone(), c.clone())),
            Term::Wildcard => None,
        })
        .collect();
    (renv.len() == rprim.params.len()).then_some((rprim, renv))
}

/// The declared repair of precondition `i` of `prim`, bound, if it can run in `state` and
/// leaves every precondition of `prim` met.
fn repair_for<'a>(
    ck: &Checker<'a>,
    prim: &Primitive,
    env: &Bindings,
    i: usize,
    state: &State,
) -> Option<(&'a Primitive, Bindings)> {
    let (rprim, renv) = bind_repair(ck, prim.pre[i].repair.as_ref()?, env)?;
    if ck.unmet(rprim, &renv, state).is_some() {
        return None;
    }
    let mut after = state.clone();
    let mut hist = History::default();
    apply(ck, rprim, &renv, &mut after, &mut hist, 0);
    ck.unmet(prim, env, &after)
        .is_none()
        .then_some((rprim, renv))
}
