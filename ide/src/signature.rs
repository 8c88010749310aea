//! Declarations printed back as `.nsv` text, for hover and completion details. Vocabulary
//! items are printed by the compiler's one printer (`nsvla_compiler::vocab::print`); what
//! is added here is what that printer does not cover: a predicate with its keyword and a
//! plan declaration.

use nsvla_compiler::nsv::decl::PlanDecl;
use nsvla_compiler::vocab::{print, PredicateDecl};
use std::fmt::Write as _;

pub use print::{param as param_text, primitive as primitive_text, primitive_signature};

/// `predicate name(T, keyword(w1, w2), ...)`.
pub fn predicate_signature(p: &PredicateDecl) -> String {
    format!("predicate {}", print::predicate_signature(p))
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
