//! [`check`]: the walk over the steps. Every step's primitive and arguments are resolved
//! first (so every argument error is reported); then the steps run in order from the
//! initial state, with declared repairs inserted before a step that needs them (`N0402`)
//! and a step whose goal already holds skipped (`W0404`), until the first step whose precondition does not hold (`E0401`, VAL's report: the step,
//! the unmet atom, what made it false, the primitive's hint).

use super::checker::{
    apply, checked_step, describe, goal_atoms, holds, matches, Bindings, Checker, History,
};
use super::initial::{Initial, HOLDING};
use super::model::{BoundStep, CheckOptions, CheckedPlan, CheckedStep, SceneGoal, State, TypesOf};
use super::scene_goal::{bind_repair, complete_scene_goal};
use crate::diag::{has_errors, Code, Diagnostic};
use crate::ir::InsertReason;
use crate::scene::{Atom, Scene};
use crate::vocab::{print, Condition, Primitive, Vocabulary};

/// Check `steps` from the scene's initial state. `initial` must be
/// `Initial::of(scene, types_of)` (a caller checking many plans in one scene computes it
/// once).
pub fn check<'a>(
    steps: &[BoundStep],
    scene: &'a Scene,
    vocab: &'a Vocabulary,
    types_of: TypesOf<'a>,
    opts: &'a CheckOptions,
    initial: &Initial,
) -> (CheckedPlan, Vec<Diagnostic>) {
    let mut ck = Checker {
        vocab,
        scene,
        types_of,
        opts,
        diags: Vec::new(),
    };
    ck.diags.extend(initial.note.iter().cloned());
    let mut run = Run {
        state: (*initial.state).clone(),
        hist: History::default(),
        plan: CheckedPlan {
            initial: initial.state.clone(),
            ..Default::default()
        },
        goal: Vec::new(),
    };
    // Resolve primitives and bindings for every step first, so that every argument error
    // is reported, not only the first one.
    let mut bound = Vec::new();
    for step in steps {
        let Some(prim) = ck.primitive(step) else {
            continue;
        };
        if let Some(env) = ck.bind(prim, step) {
            let mut alts = Vec::new();
            for op in &step.alternatives {
                let alt = BoundStep {
                    op: op.clone(),
                    alternatives: Vec::new(),
                    ..step.clone()
                };
                if let Some(ap) = ck.primitive(&alt) {
                    if let Some(aenv) = ck.bind(ap, &alt) {
                        alts.push((ap, aenv));
                    }
                }
            }
            bound.push((step, prim, env, alts));
        }
    }
    if has_errors(&ck.diags) {
        run.plan.final_state = run.state;
        return (run.plan, ck.diags);
    }
    let mut failed = false;
    for (step, prim, env, alts) in bound {
        let Some((prim, env)) = run.choose(&mut ck, step, (prim, env), alts) else {
            failed = true;
            break;
        };
        if run.skip_if_achieved(&mut ck, step, prim, &env) {
            continue;
        }
        run.insert_repairs(&mut ck, step, prim, &env);
        if !run.step(&mut ck, step, prim, &env, steps.len()) {
            failed = true;
            break;
        }
    }
    if !failed && opts.scene_goal != SceneGoal::Ignore && !scene.goal.is_empty() {
        let Run {
            state,
            hist,
            plan,
            goal,
        } = &mut run;
        complete_scene_goal(&mut ck, scene, state, hist, plan, goal);
    }
    let Run {
        state,
        mut plan,
        goal,
        ..
    } = run;
    plan.goal = goal.into_iter().filter(|g| state.contains(g)).collect();
    plan.final_state = state;
    (plan, ck.diags)
}

/// Where a run over the steps stands.
struct Run<'a> {
    state: State,
    hist: History<'a>,
    plan: CheckedPlan,
    /// Goal atoms produced so far, in order (a later step producing one again moves it).
    goal: Vec<Atom>,
}

impl<'a> Run<'a> {
    /// A step with alternatives ("press the button": `turn_on` or `turn_off` of the lamp it
    /// drives) becomes the one primitive whose preconditions hold in the current state and
    /// whose goal does not hold yet, with an `N0403` that says why. When none does, the
    /// step stays its first primitive (and the run reports what is unmet); when several
    /// do, the state does not decide: `E0405` with the candidates, and `None`.
    fn choose(
        &self,
        ck: &mut Checker<'a>,
        step: &BoundStep,
        first: (&'a Primitive, Bindings),
        alts: Vec<(&'a Primitive, Bindings)>,
    ) -> Option<(&'a Primitive, Bindings)> {
        if alts.is_empty() {
            return Some(first);
        }
        let mut all = vec![first];
        all.extend(alts);
        let achieved = |ck: &Checker, p: &Primitive, e: &Bindings| {
            let goal = goal_atoms(ck, p, e);
            !goal.is_empty() && goal.iter().all(|g| self.state.contains(g))
        };
        let fitting: Vec<usize> = (0..all.len())
            .filter(|&i| ck.unmet(all[i].0, &all[i].1, &self.state).is_none())
            .filter(|&i| !achieved(&*ck, all[i].0, &all[i].1))
            .collect();
        let shown = |i: usize| {
            let (p, e) = &all[i];
            let c = checked_step(p, e, None, None, Vec::new(), Vec::new());
            let args: Vec<&str> = c.args.iter().map(|(_, v)| v.as_str()).collect();
            format!("`{} {}`", p.name, args.join(" "))
        };
        match fitting.as_slice() {
            [] => Some(all.swap_remove(0)),
            [one] => {
                let others: Vec<String> = (0..all.len())
                    .filter(|i| i != one)
                    .map(|i| {
                        let (p, e) = &all[i];
                        let why = match ck.unmet(p, e, &self.state) {
                            Some(k) => {
                                let c = &p.pre[k];
                                let text = print::instantiated(
                                    &c.literal.pred,
                                    &ck.inst(&c.literal, e),
                                    c.literal.negated,
                                );
                                format!("it needs {text}")
                            }
                            None => "its goal already holds".to_string(),
                        };
                        format!("not {}: {why}", shown(i))
                    })
                    .collect();
                let mut d = Diagnostic::new(
                    Code::AlternativeChosen,
                    format!("the step is {} in the state it is reached in", shown(*one)),
                )
                .with_note(others.join("; "));
                if let Some(span) = &step.span {
                    d = d.at(ck.opts.source, span.clone(), "the state decides");
                }
                ck.diags.push(d);
                Some(all.swap_remove(*one))
            }
            many => {
                let names: Vec<String> = many.iter().map(|&i| shown(i)).collect();
                let mut d = Diagnostic::new(
                    Code::AlternativesUndecided,
                    format!(
                        "the state does not decide which step this is: {}",
                        names.join(" or ")
                    ),
                )
                .with_help("say which one, e.g. with `on` or `off`");
                if let Some(span) = &step.span {
                    d = d.at(ck.opts.source, span.clone(), "which one?");
                }
                ck.diags.push(d);
                None
            }
        }
    }

    /// A step whose goal atoms all hold already and whose preconditions do not ("close the
    /// microwave" when it is closed) is a no-op: `W0404`, the step is left out, its goal
    /// atoms stay in the plan's goal. Returns whether the step was skipped.
    fn skip_if_achieved(
        &mut self,
        ck: &mut Checker,
        step: &BoundStep,
        prim: &Primitive,
        env: &Bindings,
    ) -> bool {
        let goal = goal_atoms(ck, prim, env);
        if goal.is_empty()
            || !goal.iter().all(|g| self.state.contains(g))
            || ck.unmet(prim, env, &self.state).is_none()
        {
            return false;
        }
        let shown = checked_step(prim, env, None, None, Vec::new(), Vec::new());
        let args: Vec<&str> = shown.args.iter().map(|(_, v)| v.as_str()).collect();
        let held: Vec<String> = goal.iter().map(Atom::to_string).collect();
        let mut d = Diagnostic::new(
            Code::GoalAlreadyHolds,
            format!(
                "`{} {}` is skipped: {} already holds",
                prim.name,
                args.join(" "),
                held.join(", ")
            ),
        )
        .with_note("the step is left out of the plan; its goal stays in the plan's goal");
        if let Some(span) = &step.span {
            d = d.at(ck.opts.source, span.clone(), "already done");
        }
        ck.diags.push(d);
        for g in goal {
            self.goal.retain(|x| x != &g);
            self.goal.push(g);
        }
        true
    }

    /// Insert the declared repairs of `prim`'s unmet preconditions, once each (`N0402` for
    /// each). The repairs run in the first order in which each one's own preconditions hold
    /// when it runs and all of them together meet the step's repairable preconditions (the
    /// `open` of a closed container goes before the `pick` of what goes into it, while the
    /// hand is still empty); when no order does, they are inserted in declaration order
    /// while they can run, and the step reports what is still unmet.
    fn insert_repairs(
        &mut self,
        ck: &mut Checker<'a>,
        step: &BoundStep,
        prim: &'a Primitive,
        env: &Bindings,
    ) {
        let unmet: Vec<usize> = (0..prim.pre.len())
            .filter(|&i| {
                let c = &prim.pre[i];
                c.repair.is_some()
                    && ck.guard_applies(&c.when, env)
                    && !holds(
                        &self.state,
                        &c.literal.pred,
                        &ck.inst(&c.literal, env),
                        c.literal.negated,
                    )
            })
            .collect();
        if unmet.is_empty() {
            return;
        }
        let order = orders(&unmet)
            .into_iter()
            .find(|order| self.repairs_apply(ck, prim, env, order))
            .unwrap_or(unmet);
        for i in order {
            let cond = &prim.pre[i];
            let Some((rprim, renv)) = cond.repair.as_ref().and_then(|r| bind_repair(ck, r, env))
            else {
                break;
            };
            if ck.unmet(rprim, &renv, &self.state).is_some() {
                break;
            }
            let index = self.plan.steps.len();
            let pre = ck.applied_pre(rprim, &renv, &self.state);
            let (effects, _) = apply(ck, rprim, &renv, &mut self.state, &mut self.hist, index);
            let reason = if cond.literal.pred == HOLDING {
                InsertReason::ImplicitPick
            } else {
                InsertReason::Repair
            };
            let inserted =
                checked_step(rprim, &renv, step.span.clone(), Some(reason), pre, effects);
            let needed = print::instantiated(
                &cond.literal.pred,
                &ck.inst(&cond.literal, env),
                cond.literal.negated,
            );
            let mut d = Diagnostic::new(
                Code::InsertedStep,
                format!(
                    "inserted {} before `{}`",
                    describe(&inserted, index),
                    prim.name
                ),
            )
            .with_note(format!(
                "`{}` needs {needed}, which does not hold here",
                prim.name
            ));
            if let Some(span) = &step.span {
                d = d.at(ck.opts.source, span.clone(), "this step needs it");
            }
            ck.diags.push(d);
            self.plan.steps.push(inserted);
        }
    }

    /// Do the repairs of preconditions `order` run one after the other from the current
    /// state, each with its own preconditions met, and leave those preconditions met?
    fn repairs_apply(
        &self,
        ck: &Checker,
        prim: &Primitive,
        env: &Bindings,
        order: &[usize],
    ) -> bool {
        let mut state = self.state.clone();
        let mut hist = History::default();
        for &i in order {
            let Some((rprim, renv)) = prim.pre[i]
                .repair
                .as_ref()
                .and_then(|r| bind_repair(ck, r, env))
            else {
                return false;
            };
            if ck.unmet(rprim, &renv, &state).is_some() {
                return false;
            }
            apply(ck, rprim, &renv, &mut state, &mut hist, 0);
        }
        order.iter().all(|&i| {
            let c = &prim.pre[i];
            holds(
                &state,
                &c.literal.pred,
                &ck.inst(&c.literal, env),
                c.literal.negated,
            )
        })
    }

    /// Run one step; `false` (after an `E0401`) when a precondition does not hold.
    fn step(
        &mut self,
        ck: &mut Checker<'a>,
        step: &BoundStep,
        prim: &'a Primitive,
        env: &Bindings,
        total: usize,
    ) -> bool {
        let index = self.plan.steps.len();
        let mut checked = checked_step(
            prim,
            env,
            step.span.clone(),
            step.inserted.clone(),
            ck.applied_pre(prim, env, &self.state),
            Vec::new(),
        );
        if let Some(i) = ck.unmet(prim, env, &self.state) {
            let cond = &prim.pre[i];
            let pat = ck.inst(&cond.literal, env);
            let text = print::instantiated(&cond.literal.pred, &pat, cond.literal.negated);
            let d = unmet_diagnostic(
                &checked,
                index,
                &text,
                cond,
                &pat,
                &self.state,
                &self.hist,
                ck.opts,
                total,
            );
            ck.diags.push(d);
            self.plan.steps.push(checked);
            return false;
        }
        let (effects, changed) = apply(ck, prim, env, &mut self.state, &mut self.hist, index);
        checked.effects = effects;
        if !changed {
            let mut d = Diagnostic::new(
                Code::StepWithoutEffect,
                format!("{} changes nothing", describe(&checked, index)),
            );
            if let Some(span) = &checked.span {
                d = d.at(ck.opts.source, span.clone(), "this step");
            }
            ck.diags.push(d.with_note("its effects already hold"));
        }
        for g in goal_atoms(ck, prim, env) {
            self.goal.retain(|x| x != &g);
            self.goal.push(g);
        }
        self.plan.steps.push(checked);
        true
    }
}

#[allow(clippy::too_many_arguments)]
fn unmet_diagnostic(
    step: &CheckedStep,
    index: usize,
    text: &str,
    cond: &Condition,
    pat: &[Option<&str>],
    state: &State,
    hist: &History,
    opts: &CheckOptions,
    total: usize,
) -> Diagnostic {
    let mut d = Diagnostic::new(
        Code::UnmetPrecondition,
        format!(
            "{} cannot run: {} does not hold",
            describe(step, index),
            text
        ),
    );
    if let Some(span) = &step.span {
        d = d.at(opts.source, span.clone(), format!("needs {text}"));
    }
    // Why it does not hold: the atoms that block it (negative literal) or the step that
    // removed it, or the initial scene.
    let blockers: Vec<&Atom> = state
        .iter()
        .filter(|a| matches(a, &cond.literal.pred, pat))
        .collect();
    if cond.literal.negated {
        for a in &blockers {
            match hist.last_change.get(*a) {
                Some((i, op, _)) => {
                    d = d.with_note(format!("{a} holds since step {} ({op})", i + 1))
                }
                None => d = d.with_note(format!("{a} holds in the initial scene")),
            }
        }
    } else {
        let culprit = hist
            .last_change
            .iter()
            .filter(|(a, (_, _, added))| !added && matches(a, &cond.literal.pred, pat))
            .max_by_key(|(_, (i, _, _))| *i);
        match culprit {
            Some((a, (i, op, _))) => {
                d = d.with_note(format!("{a} stopped holding at step {} ({op})", i + 1))
            }
            None => {
                d = d.with_note(format!(
                    "{text} is not true in the initial scene and no earlier step makes it true"
                ))
            }
        }
    }
    // The subject of the hint: the first argument of the literal.
    let subject = pat.first().copied().flatten().unwrap_or_default();
    let hint = cond
        .hint
        .clone()
        .unwrap_or_else(|| format!("make {text} hold before this step"));
    d = d.with_help(if subject.is_empty() {
        hint
    } else {
        format!("{subject}: {hint}")
    });
    if index + 1 < total {
        d = d.with_note(format!(
            "checking stopped here; {} later step(s) were not checked",
            total - index - 1
        ));
    }
    d
}

/// Every order of `items` (a step has few repairable preconditions: at most 4 are
/// permuted, more are tried in the order given).
fn orders(items: &[usize]) -> Vec<Vec<usize>> {
    if items.len() <= 1 || items.len() > 4 {
        return vec![items.to_vec()];
    }
    let mut out = Vec::new();
    for (k, &first) in items.iter().enumerate() {
        let rest: Vec<usize> = items
            .iter()
            .enumerate()
            .filter(|(j, _)| *j != k)
            .map(|(_, &x)| x)
            .collect();
        for mut tail in orders(&rest) {
            tail.insert(0, first);
            out.push(tail);
        }
    }
    out
}
