//! Purpose clauses after grounding ([`merge_purposes`]): the step of a purpose clause ("so
//! the lamp comes on", "to turn the bulb off") against the step of its means, the step
//! before it. Three cases, each with an `N0104`:
//! - the means may be several primitives (a control worked without a state word: `turn_on
//!   | turn_off`) and the purpose is one of them over the same arguments: the purpose
//!   decides, the means keeps that primitive and the purpose's step goes;
//! - the purpose is the means' own step (same primitive, same arguments: "move the switch
//!   up to turn the bulb on"): one step;
//! - otherwise the purpose is the next thing to do ("open the drawer to put the cube in"):
//!   both steps stay, in order.

use super::model::GroundStep;
use crate::diag::{Code, Diagnostic, SourceId};
use crate::instr::ast::Clause;

/// Merge each purpose clause's step into its means (see the module docs).
pub fn merge_purposes(
    steps: &mut Vec<GroundStep>,
    clauses: &[Clause],
    source: SourceId,
) -> Vec<Diagnostic> {
    let mut diags = Vec::new();
    let is_purpose = |s: &GroundStep| clauses.get(s.clause).is_some_and(|c| c.purpose);
    let mut j = 1;
    while j < steps.len() {
        if !is_purpose(&steps[j]) || steps[j - 1].clause == steps[j].clause {
            j += 1;
            continue;
        }
        let same_args = args_of(&steps[j - 1]) == args_of(&steps[j]);
        let (means, purpose) = (&steps[j - 1], &steps[j]);
        let shown = format!("`{} {}`", purpose.op, args_of(purpose).join(" "));
        let decides = same_args && means.alternatives.contains(&purpose.op)
            || same_args && means.op == purpose.op && !means.alternatives.is_empty();
        let message = if decides {
            format!("the purpose decides the step: {shown}")
        } else if same_args && means.op == purpose.op {
            format!("the purpose is what the step before it does: one step {shown}")
        } else {
            format!("the purpose is read as the next step: {shown}")
        };
        diags.push(Diagnostic::new(Code::PurposeRead, message).at(
            source,
            purpose.span.clone(),
            "purpose",
        ));
        if decides || same_args && means.op == purpose.op {
            let op = purpose.op.clone();
            steps[j - 1].op = op;
            steps[j - 1].alternatives.clear();
            steps.remove(j);
        } else {
            j += 1;
        }
    }
    diags
}

fn args_of(s: &GroundStep) -> Vec<&str> {
    s.args.iter().map(|a| a.value.as_str()).collect()
}
