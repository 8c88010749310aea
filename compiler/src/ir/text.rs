//! The readable text form of a plan (`nsvlac compile` without `--format json`).

use super::{InsertReason, Plan};

/// One readable line per step, then the goal.
pub fn plan_text(plan: &Plan) -> String {
    let mut s = format!("plan for {:?} in scene {}\n", plan.instruction, plan.scene);
    let width = plan.steps.iter().map(|st| st.op.len()).max().unwrap_or(0);
    for (i, st) in plan.steps.iter().enumerate() {
        let args: Vec<String> = st
            .args
            .iter()
            .map(|(k, v)| format!("{k}={}", v.as_str().unwrap_or_default()))
            .collect();
        let why = match (&st.inserted, st.span) {
            (Some(InsertReason::ImplicitPick), _) => {
                "  (inserted: the object must be held first)".to_string()
            }
            (Some(InsertReason::Repair), _) => "  (inserted: the next step needs it)".to_string(),
            (Some(InsertReason::SceneGoal), _) => {
                "  (inserted: the task file's goal demands it)".to_string()
            }
            (None, Some([a, b])) => {
                format!("  {:?}", plan.instruction.get(a..b).unwrap_or_default())
            }
            (None, None) => String::new(),
        };
        s.push_str(&format!(
            "  {:>2}. {:<width$}  {}{}\n",
            i + 1,
            st.op,
            args.join(" "),
            why
        ));
    }
    s.push_str(&format!("goal: {}\n", plan.goal.join(", ")));
    s
}
