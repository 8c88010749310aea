//! The [`Checker`] of one run: resolving a step's primitive and binding its arguments
//! (`E0402`, `E0403`, and `E0301` for an argument of the wrong type), instantiating literals (a region whose owner has the predicate's
//! type stands for the owner: `Open(container)` of a microwave's `heating_region` is
//! `Open(microwave_1)`), evaluating preconditions and `when` guards, applying effects.

use super::model::{BoundStep, CheckOptions, CheckedStep, State, TypesOf};
use super::typing::argument_type;
use crate::diag::{suggest::did_you_mean, Code, Diagnostic};
use crate::ir::InsertReason;
use crate::scene::{Atom, Scene};
use crate::vocab::{print, Condition, Literal, Param, Primitive, Term, Vocabulary};
use std::collections::BTreeMap;

/// Bindings of a primitive's parameters.
pub(super) type Bindings = BTreeMap<String, String>;

/// An instantiated literal's arguments: a scene name or constant, `None` for `_`. Borrowed
/// from the bindings, the literal and the scene (instantiating allocates one vector).
pub(super) type Pattern<'e> = Vec<Option<&'e str>>;

pub(super) fn instantiate<'e>(lit: &'e Literal, env: &'e Bindings) -> Pattern<'e> {
    lit.args
        .iter()
        .map(|t| match t {
            Term::Param(p) => Some(env.get(p).map_or(p.as_str(), String::as_str)),
            Term::Const(c) => Some(c.as_str()),
            Term::Wildcard => None,
        })
        .collect()
}

pub(super) fn matches(atom: &Atom, pred: &str, pattern: &[Option<&str>]) -> bool {
    atom.pred == pred
        && atom.args.len() == pattern.len()
        && atom
            .args
            .iter()
            .zip(pattern)
            .all(|(a, p)| p.is_none_or(|p| p == a))
}

/// Does the literal hold in `state`? Positive: some atom matches; negative: none does.
pub(super) fn holds(state: &State, pred: &str, pattern: &[Option<&str>], negated: bool) -> bool {
    let any = state.iter().any(|a| matches(a, pred, pattern));
    any != negated
}

/// The atom a positive effect or goal literal makes true (`_` for a wildcard).
fn ground_atom(pred: &str, pattern: &[Option<&str>]) -> Atom {
    Atom {
        pred: pred.to_string(),
        args: pattern
            .iter()
            .map(|p| p.unwrap_or("_").to_string())
            .collect(),
    }
}

/// What happened to an atom over the plan: the step that last made it true or false.
#[derive(Default)]
pub(super) struct History<'a> {
    /// atom -> (step index, op, was it added)
    pub(super) last_change: BTreeMap<Atom, (usize, &'a str, bool)>,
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
    pub(super) fn coerce<'n>(&self, name: &'n str, ty: &str) -> Option<&'n str>
    where
        'a: 'n,
    {
        if (self.types_of)(name).iter().any(|t| t == ty) {
            return Some(name);
        }
        let region = self.scene.region(name)?;
        (self.types_of)(&region.target)
            .iter()
            .any(|t| t == ty)
            .then_some(region.target.as_str())
    }

    /// Instantiate a literal under `env`. A name whose type does not fit the predicate's
    /// declared parameter type is replaced by its enclosing owner when that fits.
    pub(super) fn inst<'e>(&self, lit: &'e Literal, env: &'e Bindings) -> Pattern<'e>
    where
        'a: 'e,
    {
        let decl = self.vocab.predicates.iter().find(|p| p.name == lit.pred);
        let mut pat = instantiate(lit, env);
        for (i, v) in pat.iter_mut().enumerate() {
            let ty = decl.and_then(|d| d.params.get(i));
            if let (Some(name), Some(ty)) = (*v, ty) {
                if ty != "Thing" && self.vocab.type_decl(ty).is_some() {
                    *v = Some(self.coerce(name, ty).unwrap_or(name));
                }
            }
        }
        pat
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
            // One thing in two roles ("put the block on itself") is no action an arm can
            // do, whatever the preconditions say: refused for every plan source.
            let things: Vec<&Param> = prim.params.iter().filter(|p| p.keyword.is_none()).collect();
            for (i, a) in things.iter().enumerate() {
                for b in &things[i + 1..] {
                    if env[&a.name] == env[&b.name] {
                        ok = false;
                        self.bad_args(
                            step,
                            format!(
                                "`{}` binds `{}` to both `{}` and `{}`: a thing cannot be its own {}",
                                prim.name, env[&a.name], a.name, b.name, b.name
                            ),
                        );
                    }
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

/// Apply effects in order; returns the effect strings as they changed the state, and
/// whether the state is different afterwards (effects that remove an atom and add it back
/// leave it as it was).
pub(super) fn apply<'a>(
    ck: &Checker<'a>,
    prim: &'a Primitive,
    env: &Bindings,
    state: &mut State,
    hist: &mut History<'a>,
    index: usize,
) -> (Vec<String>, bool) {
    let mut out = Vec::with_capacity(prim.effects.len());
    // Every atom an effect touched, with whether it held before the first touch.
    let mut touched: Vec<(Atom, bool)> = Vec::new();
    let mut touch = |a: &Atom, held: bool| {
        if !touched.iter().any(|(t, _)| t == a) {
            touched.push((a.clone(), held));
        }
    };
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
                touch(&a, true);
                out.push(a.text_negated());
                hist.last_change
                    .insert(a, (index, prim.name.as_str(), false));
            }
        } else {
            let atom = ground_atom(&eff.pred, &pat);
            out.push(atom.text());
            let added = state.insert(atom.clone());
            touch(&atom, !added);
            hist.last_change
                .insert(atom, (index, prim.name.as_str(), true));
        }
    }
    let changed = touched.iter().any(|(a, held)| state.contains(a) != *held);
    (out, changed)
}

pub(super) fn goal_atoms(ck: &Checker, prim: &Primitive, env: &Bindings) -> Vec<Atom> {
    prim.goal
        .iter()
        .filter(|g| !g.negated)
        .map(|g| ground_atom(&g.pred, &ck.inst(g, env)))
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
