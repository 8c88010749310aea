//! Symbolic execution of grounded plans, like the PDDL plan validator VAL does it.
//!
//! Input: steps whose arguments are scene names ([`PlanStep`]), the scene (initial atoms),
//! the vocabulary (each primitive's preconditions, effects and goal literals) and a typing
//! function (`types_of`, from grounding). Output: a [`CheckedPlan`] with every step's
//! instantiated preconditions and effects, the goal, and diagnostics (`E04xx`).
//!
//! Semantics (documented in ARCHITECTURE.md):
//! - the initial state is the scene's init atoms plus `HandEmpty()` plus the defaults of
//!   [`DEFAULT_FACTS`] (drawers closed, stoves off when the scene says nothing), reported
//!   in one `N0401` note;
//! - steps run in order; a precondition guarded by `when p: T` applies only if the argument
//!   bound to `p` has type `T`; effects apply in order, `!` deletes, `_` matches anything;
//! - an unmet precondition with a declared `repair` (stdlib: `pick` for `Holding(object)`)
//!   makes the checker insert the repair step, flagged in the IR, if the repair's own
//!   preconditions hold at that point; otherwise checking stops at the first failing step
//!   with an `E0401` that names the step, the unmet atom, the step that made it false (or
//!   the initial scene) and the primitive's hint (VAL's report);
//! - the plan's goal is the instantiated `goal` literals of its steps that still hold at the
//!   end (an `open` whose drawer is closed again later contributes nothing);
//! - with a task file's goal: atoms it demands that the plan does not produce are reached by
//!   appending a step whose goal literal yields the atom and whose preconditions hold
//!   (flagged `scene_goal`, warned `W0401`), else reported.

use crate::diag::{Code, Diagnostic, SourceId, Span};
use crate::ir::InsertReason;
use crate::scene::{Atom, Scene};
use crate::vocab::{print, Literal, Primitive, RepairCall, Term, Vocabulary};
use std::borrow::Cow;
use std::collections::{BTreeMap, BTreeSet};

/// The symbolic state: the set of true ground atoms.
pub type State = BTreeSet<Atom>;

/// Facts assumed when the scene states neither them nor their opposites (not for an
/// entity whose own regions have the type: their state is the regions'):
/// `(type, predicate, predicates that, if stated, cancel the default)`.
pub const DEFAULT_FACTS: &[(&str, &str, &[&str])] = &[
    ("Openable", "Close", &["Open", "Close"]),
    ("Switchable", "Turnoff", &["Turnon", "Turnoff"]),
];

/// The always-true fact about the hand at the start of an episode.
pub const HAND_EMPTY: &str = "HandEmpty";

/// A step to check: a primitive and its arguments, bound to scene names or keywords.
#[derive(Clone, Debug, PartialEq)]
pub struct PlanStep {
    pub op: String,
    /// `(parameter, value)` in any order; the checker orders them by the primitive.
    pub args: Vec<(String, String)>,
    /// Where the step comes from, in the checked source (instruction or plan file).
    pub span: Option<Span>,
    pub inserted: Option<InsertReason>,
}

/// A checked step: arguments in parameter order, instantiated preconditions and effects.
#[derive(Clone, Debug, PartialEq)]
pub struct CheckedStep {
    pub op: String,
    pub args: Vec<(String, String)>,
    pub span: Option<Span>,
    pub inserted: Option<InsertReason>,
    /// Preconditions that applied, instantiated (`!` for negative ones).
    pub pre: Vec<String>,
    /// Effects as they changed the state (`!` for deletions; wildcards expanded).
    pub effects: Vec<String>,
}

#[derive(Clone, Debug, Default, PartialEq)]
pub struct CheckedPlan {
    pub steps: Vec<CheckedStep>,
    /// Goal atoms, in the order the steps produce them.
    pub goal: Vec<Atom>,
    /// Goal atoms demanded by the task file and not by the instruction.
    pub goal_from_scene: Vec<Atom>,
    /// The state the plan starts from (shared with the caller's prepared scene).
    pub initial: std::sync::Arc<State>,
    pub final_state: State,
}

/// How the checker treats the task file's own goal.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum SceneGoal {
    /// Ignore it.
    Ignore,
    /// Append steps to reach atoms the instruction omits, and warn (compiling an instruction).
    Complete,
    /// Require the plan to achieve it; `E0404` otherwise (checking an external plan).
    Require,
}

pub struct CheckOptions {
    /// The source the steps' spans point into.
    pub source: SourceId,
    pub scene_goal: SceneGoal,
}

/// Typing of scene names (an entity's or region's affordance types, with supertypes),
/// borrowed from a table when the caller has one.
pub type TypesOf<'a> = &'a dyn Fn(&str) -> Cow<'a, [String]>;

/// A scene's initial symbolic state and the note on the atoms assumed in it, computed once
/// per scene.
#[derive(Clone, Debug, Default)]
pub struct Initial {
    pub state: std::sync::Arc<State>,
    /// The `N0401` note that says which atoms were assumed (none when nothing was).
    pub note: Option<Diagnostic>,
}

impl Initial {
    pub fn of(scene: &Scene, types_of: TypesOf) -> Initial {
        let (state, assumed) = initial_state(scene, types_of);
        let note = (!assumed.is_empty()).then(|| {
            let list: Vec<String> = assumed.iter().map(Atom::to_string).collect();
            Diagnostic::new(Code::AssumedInitialState, format!("assuming {} (the scene does not say)", list.join(", ")))
                .with_note("LIBERO's articulated fixtures start closed and switched off unless the task file's init says otherwise")
        });
        Initial {
            state: std::sync::Arc::new(state),
            note,
        }
    }
}

/// The initial symbolic state of a scene, and the atoms that were assumed.
pub fn initial_state(scene: &Scene, types_of: TypesOf) -> (State, Vec<Atom>) {
    let mut state: State = scene.init.iter().cloned().collect();
    state.insert(Atom::new(HAND_EMPTY, Vec::<String>::new()));
    let mut assumed = Vec::new();
    let names = scene
        .entities()
        .map(|e| e.name.clone())
        .chain(scene.regions.iter().map(|r| r.name.clone()));
    for name in names {
        let types = types_of(&name);
        for (ty, pred, cancel) in DEFAULT_FACTS {
            if !types.iter().any(|t| t == ty) {
                continue;
            }
            // An entity whose regions carry the state (a cabinet's drawers) has none itself.
            if scene
                .regions_of(&name)
                .any(|r| types_of(&r.name).iter().any(|t| t == ty))
            {
                continue;
            }
            let stated = scene.init.iter().any(|a| {
                a.args.len() == 1 && a.args[0] == name && cancel.contains(&a.pred.as_str())
            });
            if !stated {
                let atom = Atom::new(*pred, [name.clone()]);
                if state.insert(atom.clone()) {
                    assumed.push(atom);
                }
            }
        }
    }
    (state, assumed)
}

/// Bindings of a primitive's parameters.
type Env = BTreeMap<String, String>;

fn instantiate(lit: &Literal, env: &Env) -> Vec<Option<String>> {
    lit.args
        .iter()
        .map(|t| match t {
            Term::Param(p) => Some(env.get(p).cloned().unwrap_or_else(|| p.clone())),
            Term::Const(c) => Some(c.clone()),
            Term::Wildcard => None,
        })
        .collect()
}

fn matches(atom: &Atom, pred: &str, pattern: &[Option<String>]) -> bool {
    atom.pred == pred
        && atom.args.len() == pattern.len()
        && atom
            .args
            .iter()
            .zip(pattern)
            .all(|(a, p)| p.as_ref().is_none_or(|p| p == a))
}

/// Does the literal hold in `state`? Positive: some atom matches; negative: none does.
fn holds(state: &State, pred: &str, pattern: &[Option<String>], negated: bool) -> bool {
    let any = state.iter().any(|a| matches(a, pred, pattern));
    any != negated
}

/// What happened to an atom over the plan: the step that last made it true or false.
#[derive(Default)]
struct History {
    /// atom text -> (step index, op, was it added)
    last_change: BTreeMap<Atom, (usize, String, bool)>,
}

struct Checker<'a> {
    vocab: &'a Vocabulary,
    scene: &'a Scene,
    types_of: TypesOf<'a>,
    opts: &'a CheckOptions,
    diags: Vec<Diagnostic>,
}

impl<'a> Checker<'a> {
    /// Does `name` have type `ty`, or is it a region enclosed by an owner of that type?
    /// (Owner coercion: the heating region of a microwave is reached through the
    /// microwave's door, so `Open(container)` of that region means `Open(microwave_1)`.)
    fn coerce(&self, name: &str, ty: &str) -> Option<String> {
        if (self.types_of)(name).iter().any(|t| t == ty) {
            return Some(name.to_string());
        }
        let region = self.scene.region(name)?;
        (self.types_of)(&region.target)
            .iter()
            .any(|t| t == ty)
            .then(|| region.target.clone())
    }

    /// Instantiate a literal under `env`. A name whose type does not fit the predicate's
    /// declared parameter type is replaced by its enclosing owner when that fits.
    fn inst(&self, lit: &Literal, env: &Env) -> Vec<Option<String>> {
        let decl = self.vocab.predicates.iter().find(|p| p.name == lit.pred);
        instantiate(lit, env)
            .into_iter()
            .enumerate()
            .map(|(i, v)| {
                let ty = decl.and_then(|d| d.params.get(i));
                match (v, ty) {
                    (Some(v), Some(ty)) if self.vocab.type_decl(ty).is_some() && ty != "Thing" => {
                        Some(self.coerce(&v, ty).unwrap_or(v))
                    }
                    (v, _) => v,
                }
            })
            .collect()
    }

    fn primitive(&mut self, step: &PlanStep) -> Option<&'a Primitive> {
        if let Some(p) = self.vocab.primitive(&step.op) {
            return Some(p);
        }
        let names: Vec<&str> = self
            .vocab
            .primitives
            .iter()
            .map(|p| p.name.as_str())
            .collect();
        let mut d = Diagnostic::new(
            Code::UnknownPrimitive,
            format!("unknown primitive `{}`", step.op),
        );
        if let Some(span) = &step.span {
            d = d.at(
                self.opts.source,
                span.clone(),
                "not a primitive of the vocabulary",
            );
        }
        if let Some(s) = crate::diag::suggest::did_you_mean(&step.op, names.iter().copied()) {
            d = d.with_help(format!("did you mean `{s}`?"));
        }
        d = d.with_note(format!("the primitives are: {}", names.join(", ")));
        self.diags.push(d);
        None
    }

    /// Bind arguments to parameters (aliases accepted), in parameter order.
    fn bind(&mut self, prim: &Primitive, step: &PlanStep) -> Option<Env> {
        let mut env = Env::new();
        let mut ok = true;
        for (key, value) in &step.args {
            match prim.param(key) {
                Some(p) => {
                    if env.insert(p.name.clone(), value.clone()).is_some() {
                        ok = false;
                        self.bad_args(
                            step,
                            format!("parameter `{}` of `{}` is given twice", p.name, prim.name),
                        );
                    }
                }
                None => {
                    ok = false;
                    let names: Vec<&str> = prim.params.iter().map(|p| p.name.as_str()).collect();
                    let hint = crate::diag::suggest::did_you_mean(key, names.iter().copied())
                        .map(|s| format!(" (did you mean `{s}`?)"))
                        .unwrap_or_default();
                    self.bad_args(
                        step,
                        format!(
                            "`{}` has no parameter `{key}`{hint}; its parameters are {}",
                            prim.name,
                            print::primitive_signature(prim)
                        ),
                    );
                }
            }
        }
        for p in &prim.params {
            if !env.contains_key(&p.name) {
                ok = false;
                self.bad_args(
                    step,
                    format!(
                        "`{}` needs its parameter `{}`: {}",
                        prim.name,
                        p.name,
                        print::primitive_signature(prim)
                    ),
                );
            }
        }
        ok.then_some(env)
    }

    fn bad_args(&mut self, step: &PlanStep, msg: String) {
        let mut d = Diagnostic::new(Code::BadStepArguments, msg);
        if let Some(span) = &step.span {
            d = d.at(self.opts.source, span.clone(), "in this step");
        }
        self.diags.push(d);
    }

    fn guard_applies(&self, when: &Option<(String, String)>, env: &Env) -> bool {
        match when {
            None => true,
            Some((param, ty)) => env.get(param).is_some_and(|v| self.coerce(v, ty).is_some()),
        }
    }

    /// First unmet precondition of `prim` under `env` in `state`, as (index, pattern).
    fn unmet(&self, prim: &Primitive, env: &Env, state: &State) -> Option<usize> {
        prim.pre.iter().position(|c| {
            self.guard_applies(&c.when, env) && {
                let pat = self.inst(&c.literal, env);
                !holds(state, &c.literal.pred, &pat, c.literal.negated)
            }
        })
    }

    fn applied_pre(&self, prim: &Primitive, env: &Env) -> Vec<String> {
        prim.pre
            .iter()
            .filter(|c| self.guard_applies(&c.when, env))
            .map(|c| {
                print::instantiated(
                    &c.literal.pred,
                    &self.inst(&c.literal, env),
                    c.literal.negated,
                )
            })
            .collect()
    }
}

/// Apply effects in order; returns the effect strings as they changed the state.
fn apply(
    ck: &Checker,
    prim: &Primitive,
    env: &Env,
    state: &mut State,
    hist: &mut History,
    index: usize,
) -> Vec<String> {
    let mut out = Vec::new();
    for eff in &prim.effects {
        let pat = ck.inst(eff, env);
        if eff.negated {
            let gone: Vec<Atom> = state
                .iter()
                .filter(|a| matches(a, &eff.pred, &pat))
                .cloned()
                .collect();
            for a in gone {
                state.remove(&a);
                out.push(format!("!{a}"));
                hist.last_change
                    .insert(a, (index, prim.name.clone(), false));
            }
        } else {
            let atom = Atom::new(
                eff.pred.clone(),
                pat.into_iter().map(|p| p.unwrap_or_else(|| "_".into())),
            );
            out.push(atom.to_string());
            state.insert(atom.clone());
            hist.last_change
                .insert(atom, (index, prim.name.clone(), true));
        }
    }
    out
}

fn goal_atoms(ck: &Checker, prim: &Primitive, env: &Env) -> Vec<Atom> {
    prim.goal
        .iter()
        .filter(|g| !g.negated)
        .map(|g| {
            Atom::new(
                g.pred.clone(),
                ck.inst(g, env)
                    .into_iter()
                    .map(|p| p.unwrap_or_else(|| "_".into())),
            )
        })
        .collect()
}

fn describe(step: &CheckedStep, index: usize) -> String {
    let args: Vec<&str> = step.args.iter().map(|(_, v)| v.as_str()).collect();
    format!("step {} ({} {})", index + 1, step.op, args.join(" "))
}

/// Check `steps` from the scene's initial state.
pub fn check<'a>(
    steps: &[PlanStep],
    scene: &'a Scene,
    vocab: &'a Vocabulary,
    types_of: TypesOf<'a>,
    opts: &'a CheckOptions,
) -> (CheckedPlan, Vec<Diagnostic>) {
    let initial = Initial::of(scene, types_of);
    check_from(steps, scene, vocab, types_of, opts, &initial)
}

/// [`check`] from an initial state computed beforehand: `initial` must be
/// `Initial::of(scene, types_of)` (a caller checking many plans in one scene keeps it).
pub fn check_from<'a>(
    steps: &[PlanStep],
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
    let mut state = (*initial.state).clone();
    let mut hist = History::default();
    let mut plan = CheckedPlan {
        initial: initial.state.clone(),
        ..Default::default()
    };
    let mut goal: Vec<Atom> = Vec::new();
    let mut failed = false;

    // Resolve primitives and bindings for every step first, so that every argument error
    // is reported, not only the first one.
    let mut bound = Vec::new();
    for step in steps {
        let Some(prim) = ck.primitive(step) else {
            continue;
        };
        if let Some(env) = ck.bind(prim, step) {
            bound.push((step, prim, env));
        }
    }
    if crate::diag::has_errors(&ck.diags) {
        plan.final_state = state;
        return (plan, ck.diags);
    }

    for (step, prim, env) in bound {
        // Repairs: insert declared repair steps for unmet preconditions, once each.
        let mut repaired = BTreeSet::new();
        while let Some(i) = ck.unmet(prim, &env, &state) {
            let cond = &prim.pre[i];
            let Some(repair) = cond.repair.as_ref().filter(|_| repaired.insert(i)) else {
                break;
            };
            let Some((rprim, renv)) = bind_repair(&ck, repair, &env) else {
                break;
            };
            if ck.unmet(rprim, &renv, &state).is_some() {
                break;
            }
            let index = plan.steps.len();
            let pre = ck.applied_pre(rprim, &renv);
            let effects = apply(&ck, rprim, &renv, &mut state, &mut hist, index);
            let args: Vec<(String, String)> = rprim
                .params
                .iter()
                .map(|p| (p.name.clone(), renv[&p.name].clone()))
                .collect();
            let inserted = CheckedStep {
                op: rprim.name.clone(),
                args,
                span: step.span.clone(),
                inserted: Some(InsertReason::ImplicitPick),
                pre,
                effects,
            };
            let mut d = Diagnostic::new(
                Code::InsertedStep,
                format!(
                    "inserted {} before `{}`",
                    describe(&inserted, index),
                    prim.name
                ),
            )
            .with_note(format!(
                "`{}` needs {}, which does not hold here",
                prim.name,
                print::instantiated(
                    &cond.literal.pred,
                    &ck.inst(&cond.literal, &env),
                    cond.literal.negated
                )
            ));
            if let Some(span) = &step.span {
                d = d.at(opts.source, span.clone(), "this step needs it");
            }
            ck.diags.push(d);
            plan.steps.push(inserted);
        }
        let index = plan.steps.len();
        let args: Vec<(String, String)> = prim
            .params
            .iter()
            .map(|p| (p.name.clone(), env[&p.name].clone()))
            .collect();
        let mut checked = CheckedStep {
            op: prim.name.clone(),
            args,
            span: step.span.clone(),
            inserted: step.inserted.clone(),
            pre: ck.applied_pre(prim, &env),
            effects: Vec::new(),
        };
        if let Some(i) = ck.unmet(prim, &env, &state) {
            let cond = &prim.pre[i];
            let pat = ck.inst(&cond.literal, &env);
            let text = print::instantiated(&cond.literal.pred, &pat, cond.literal.negated);
            ck.diags.push(unmet_diagnostic(
                &checked,
                index,
                &text,
                cond,
                &pat,
                &state,
                &hist,
                opts,
                steps.len(),
            ));
            failed = true;
            plan.steps.push(checked);
            break;
        }
        let before = state.clone();
        checked.effects = apply(&ck, prim, &env, &mut state, &mut hist, index);
        if before == state {
            let mut d = Diagnostic::new(
                Code::StepWithoutEffect,
                format!("{} changes nothing", describe(&checked, index)),
            );
            if let Some(span) = &checked.span {
                d = d.at(opts.source, span.clone(), "this step");
            }
            ck.diags.push(d.with_note("its effects already hold"));
        }
        for g in goal_atoms(&ck, prim, &env) {
            goal.retain(|x| x != &g);
            goal.push(g);
        }
        plan.steps.push(checked);
    }

    if !failed && opts.scene_goal != SceneGoal::Ignore && !scene.goal.is_empty() {
        complete_scene_goal(&mut ck, scene, &mut state, &mut hist, &mut plan, &mut goal);
    }
    plan.goal = goal.into_iter().filter(|g| state.contains(g)).collect();
    plan.final_state = state;
    (plan, ck.diags)
}

#[allow(clippy::too_many_arguments)]
fn unmet_diagnostic(
    step: &CheckedStep,
    index: usize,
    text: &str,
    cond: &crate::vocab::Condition,
    pat: &[Option<String>],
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
    let subject = pat.first().and_then(|p| p.clone()).unwrap_or_default();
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

/// Reach the task file's goal atoms that the plan leaves out.
fn complete_scene_goal(
    ck: &mut Checker,
    scene: &Scene,
    state: &mut State,
    hist: &mut History,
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
                    let pre = ck.applied_pre(p, &e);
                    let effects = apply(ck, p, &e, state, hist, index);
                    let args: Vec<(String, String)> = p.params.iter().map(|q| (q.name.clone(), e[&q.name].clone())).collect();
                    let step = CheckedStep { op: p.name.clone(), args, span: None, inserted: Some(InsertReason::SceneGoal), pre, effects };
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
) -> Option<(&'a Primitive, Env, Option<(&'a Primitive, Env)>)> {
    for prim in &ck.vocab.primitives {
        for g in prim
            .goal
            .iter()
            .filter(|g| !g.negated && g.pred == want.pred && g.args.len() == want.args.len())
        {
            let mut env = Env::new();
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
/// unknown primitive or leaves one of its parameters unbound.
fn bind_repair<'a>(
    ck: &Checker<'a>,
    repair: &RepairCall,
    env: &Env,
) -> Option<(&'a Primitive, Env)> {
    let rprim = ck.vocab.primitive(&repair.op)?;
    let renv: Env = rprim
        .params
        .iter()
        .zip(&repair.args)
        .filter_map(|(p, t)| match t {
            Term::Param(name) => env.get(name).map(|v| (p.name.clone(), v.clone())),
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
    env: &Env,
    i: usize,
    state: &State,
) -> Option<(&'a Primitive, Env)> {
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

#[cfg(test)]
mod tests;
