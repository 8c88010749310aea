//! Checked plans to IR documents.

use super::{Plan, Step, VERSION};
use crate::check::CheckedPlan;
use crate::scene::Atom;
use serde_json::{Map, Value};

/// Build the IR document. `spans` says whether the checked steps' spans point into
/// `instruction` (true when compiling an instruction; false for external plans).
pub fn to_ir(
    instruction: &str,
    scene_id: &str,
    plan: &CheckedPlan,
    spans: bool,
    diagnostics: Vec<Value>,
) -> Plan {
    let steps = plan
        .steps
        .iter()
        .map(|s| Step {
            op: s.op.clone(),
            args: s
                .args
                .iter()
                .map(|(k, v)| (k.clone(), Value::String(v.clone())))
                .collect::<Map<_, _>>(),
            span: if spans {
                s.span.as_ref().map(|r| [r.start, r.end])
            } else {
                None
            },
            pre: s.pre.clone(),
            effects: s.effects.clone(),
            inserted: s.inserted.clone(),
        })
        .collect();
    Plan {
        version: VERSION.to_string(),
        instruction: instruction.to_string(),
        scene: scene_id.to_string(),
        steps,
        goal: plan.goal.iter().map(Atom::to_string).collect(),
        goal_from_scene: plan.goal_from_scene.iter().map(Atom::to_string).collect(),
        diagnostics,
    }
}
