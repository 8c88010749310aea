//! The [`Checker`] of one run: resolving a step's primitive and binding its arguments
//! (`E0402`, `E0403`, and `E0301` for an argument of the wrong type), instantiating literals (a region whose owner has the predicate's
//! type stands for the owner: `Open(container)` of a microwave's `heating_region` is
//! `Open(microwave_1)`), evaluating preconditions and `when` guards, applying effects.

use super::model::{BoundStep, CheckOptions, CheckedStep, State, TypesOf};
use super::typing::argument_type;
use crate::diag::{suggest::did_you_mean, Code, Diagnostic};
use crate::ir::InsertReason;
use crate::scene::{Atom, Scene};
use crate::vocab::{print, Condition, Literal, Primitive, Term, Vocabulary};
use std::collections::BTreeMap;

/// Bindings of a primitive's parameters.
pub(super) type Bindings = BTreeMap<String, String>;

pub(super) fn instantiate(lit: &Literal, env: &Bindings) -> Vec<Option<String>> {
    lit.args
        .iter()
        .map(|t| match t {
            Term::Param(p) => Some(env.get(p).cloned().unwrap_or_else(|| p.clone())),
            Term::Const(c) => Some(c.clone()),
            Term::Wildcard => None,
        })
        .collect()
}

pub(super) fn matches(atom: &Atom, pred: &str, pattern: &[Option<String>]) -> bool {
    atom.pred == pred
        && atom.args.len() == pattern.len()
        && atom
            .args
            .iter()
            .zip(pattern)
            .all(|(a, p)| p.as_ref().is_none_or(|p| p == a))
}

/// Does the literal hold in `state`? Positive: some atom matches; negative: none does.
pub(super) fn holds(state: &State, pred: &str, pattern: &[Option<String>], negated: bool) -> bool {
    let any = state.iter().any(|a| matches(a, pred, pattern));
    any != negated
}

/// What happened to an atom over the plan: the step that last made it true or false.
#[derive(Default)]
pub(super) struct History {
    /// atom text -> (step index, op, was it added)
    pub(super) last_change: BTreeMap<Atom, (usize, String, bool)>,
}

/// One checking run: what it reads, and what it has reported.
pub(super) struct Checker<'a> {
    pub(super) vocab: &'a Vocabulary,
    pub(super) scene: &'a Scene,
    pub(super) types_of: TypesOf<'a>,
    pub(super) opts: &'a CheckOptions,
    pub(super) diags: Vec<Diagnostic>,
}

impl<'a> Checker<'a> {
    /// Does `name` have type `ty`, or is it a region enclosed by an owner of that type?
    /// (Owner coercion: the heating region of a microwave is reached through the
    /// microwave's door, so `Open(container)` of that region means `Open(microwave_1)`.)
    pub(super) fn coerce(&self, name: &str, ty: &str) -> Option<String> {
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
    pub(super) fn inst(&self, lit: &Literal, env: &Bindings) -> Vec<Option<String>> {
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

    pub(super) fn primitive(&mut self, step: &BoundStep) -> Option<&'a Primitive> {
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
        if let Some(s) = did_you_mean(&step.op, names.iter().copied()) {
            d = d.with_help(format!("did you mean `{s}`?"));
        }
        d = d.with_note(format!("the primitives are: {}", names.join(", ")));
        self.diags.push(d);
        None
    }

    /// Bind arguments to parameters (aliases accepted), in parameter order.
    pub(super) fn bind(&mut self, prim: &Primitive, step: &BoundStep) -> Option<Bindings> {
        let mut env = Bindings::new();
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
                    let hint = did_you_mean(key, names.iter().copied())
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
        if ok {
            // Every plan source reaches this: an ill-typed argument never runs.
            for p in &prim.params {
                let value = &env[&p.name];
                let have = (self.types_of)(value);
                let at = step.span.clone().map(|s| (self.opts.source, s));
                if let Some(d) = argument_type(self.vocab, &prim.name, p, value, &have, at) {
                    ok = false;
                    self.diags.push(d);
                }
            }
        }
        ok.then_some(env)
    }

    pub(super) fn bad_args(&mut self, step: &BoundStep, msg: String) {
        let mut d = Diagnostic::new(Code::BadStepArguments, msg);
        if let Some(span) = &step.span {
            d = d.at(self.opts.source, span.clone(), "in this step");
        }
        self.diags.push(d);
    }

    pub(super) fn guard_applies(&self, when: &Option<(String, String)>, env: &Bindings) -> bool {
        match when {
            None => true,
            Some((param, ty)) => env.get(param).is_some_and(|v| self.coerce(v, ty).is_some()),
        }
    }

    /// Is condition `c` waived in `state` by its `unless` literal?
    pub(super) fn waived(&self, c: &Condition, env: &Bindings, state: &State) -> bool {
        c.unless
            .as_ref()
            .is_some_and(|u| holds(state, &u.pred, &self.inst(u, env), u.negated))
    }

    /// First unmet precondition of `prim` under `env` in `state`, as (index, pattern).
    pub(super) fn unmet(&self, prim: &Primitive, env: &Bindings, state: &State) -> Option<usize> {
        prim.pre.iter().position(|c| {
            self.guard_applies(&c.when, env) && !self.waived(c, env, state) && {
                let pat = self.inst(&c.literal, env);
                !holds(state, &c.literal.pred, &pat, c.literal.negated)
            }
        })
    }

    /// The preconditions that apply to `prim` under `env` in `state` (type guards and
    /// `unless` waivers read), instantiated.
    pub(super) fn applied_pre(
        &self,
        prim: &Primitive,
        env: &Bindings,
        state: &State,
    ) -> Vec<String> {
        prim.pre
            .iter()
            .filter(|c| self.guard_applies(&c.when, env) && !self.waived(c, env, state))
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
pub(super) fn apply(
    ck: &Checker,
    prim: &Primitive,
    env: &Bindings,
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

pub(super) fn goal_atoms(ck: &Checker, prim: &Primitive, env: &Bindings) -> Vec<Atom> {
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

pub(super) fn describe(step: &CheckedStep, index: usize) -> String {
    let args: Vec<&str> = step.args.iter().map(|(_, v)| v.as_str()).collect();
    format!("step {} ({} {})", index + 1, step.op, args.join(" "))
}

/// The checked form of `prim` run with `env`: its arguments in parameter order.
pub(super) fn checked_step(
    prim: &Primitive,
    env: &Bindings,
    span: Option<crate::diag::Span>,
    inserted: Option<InsertReason>,
    pre: Vec<String>,
    effects: Vec<String>,
) -> CheckedStep {
    CheckedStep {
        op: prim.name.clone(),
        args: prim
            .params
            .iter()
            .map(|p| (p.name.clone(), env[&p.name].clone()))
            .collect(),
        span,
        inserted,
        pre,
        effects,
    }
}
