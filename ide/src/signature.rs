//! Declarations printed back as `.nsv` text, for hover and completion details:
//! parameters, primitive and predicate signatures, literals, a primitive's declaration
//! (without doc comments) and a plan. Pure functions of the compiler's types.

use nsvla_compiler::nsv::decl::PlanDecl;
use nsvla_compiler::vocab::{Literal, Param, PredicateDecl, Primitive, Term};
use std::fmt::Write as _;

/// `name: T1 | T2`, or `name: keyword(w1, w2)`.
pub fn param_text(q: &Param) -> String {
    match &q.keyword {
        Some(ws) => format!("{}: keyword({})", q.name, ws.join(", ")),
        None => format!("{}: {}", q.name, q.types.join(" | ")),
    }
}

/// `name(param, ...)`.
pub fn primitive_signature(p: &Primitive) -> String {
    let params: Vec<String> = p.params.iter().map(param_text).collect();
    format!("{}({})", p.name, params.join(", "))
}

/// `predicate name(T, keyword(w1, w2), ...)`.
pub fn predicate_signature(p: &PredicateDecl) -> String {
    let params: Vec<String> = p
        .params
        .iter()
        .enumerate()
        .map(|(i, t)| match p.keywords.get(i).cloned().flatten() {
            Some(ws) => format!("keyword({})", ws.join(", ")),
            None => t.clone(),
        })
        .collect();
    format!("predicate {}({})", p.name, params.join(", "))
}

/// `!Pred(a, _, c)`.
pub fn literal_text(l: &Literal) -> String {
    let args: Vec<String> = l
        .args
        .iter()
        .map(|t| match t {
            Term::Param(p) => p.clone(),
            Term::Const(c) => c.clone(),
            Term::Wildcard => "_".into(),
        })
        .collect();
    format!(
        "{}{}({})",
        if l.negated { "!" } else { "" },
        l.pred,
        args.join(", ")
    )
}

/// A primitive as `.nsv` text (its declaration without doc comments).
pub fn primitive_text(p: &Primitive) -> String {
    let mut out = format!("primitive {}", primitive_signature(p));
    let mut body = String::new();
    for q in p.params.iter().filter(|q| !q.aliases.is_empty()) {
        let _ = writeln!(body, "  alias {} = {}", q.name, q.aliases.join(", "));
    }
    for c in &p.pre {
        let _ = write!(body, "  pre {}", literal_text(&c.literal));
        if let Some((param, ty)) = &c.when {
            let _ = write!(body, " when {param}: {ty}");
        }
        if let Some(h) = &c.hint {
            let _ = write!(body, " hint {h:?}");
        }
        body.push('\n');
    }
    for (kw, lits) in [("eff", &p.effects), ("goal", &p.goal)] {
        if !lits.is_empty() {
            let _ = writeln!(
                body,
                "  {kw} {}",
                lits.iter().map(literal_text).collect::<Vec<_>>().join(", ")
            );
        }
    }
    if !body.is_empty() {
        let _ = write!(out, " {{\n{body}}}");
    }
    out
}

/// A plan as `.nsv`-like text: one step a line, arguments separated by commas.
pub fn plan_text(p: &PlanDecl) -> String {
    let mut body = format!("plan {} {{\n", p.name);
    for s in &p.steps {
        let args: Vec<String> = s
            .args
            .iter()
            .map(|a| match &a.param {
                Some((n, _)) => format!("{n}: {}", a.value),
                None => a.value.clone(),
            })
            .collect();
        let _ = writeln!(body, "  {} {}", s.op, args.join(", "));
    }
    body.push('}');
    body
}
