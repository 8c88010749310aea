//! Why an episode failed, from the episode runner's per-primitive record: when the
//! pointer reached each step, when its terminal condition first held, when it completed
//! (held with the pointer at or past it).
//!
//! The failing step is the first one not completed. Its cause is
//! - `pointer_premature`: the pointer left it, or a step before it, before that step's
//!   condition held (the first such step is named);
//! - `pointer_stuck`: the pointer never reached it although the step before was completed
//!   (the classifier did not advance);
//! - `solver`: the pointer was on it and its condition never held while it was;
//! - `goal`: every step completed, the goal still does not hold (a later step undid an
//!   earlier one, or the conditions and the goal disagree);
//! - `sim_error` / `compile_error`: the episode could not run.
//!
//! Independently of the outcome, an advance is *premature* when the step it leaves had not
//! completed, and a step is *stuck* when its condition held for a whole window (`w·H`
//! control steps) with the pointer on it and the pointer did not move.

use crate::run::episode::PrimitiveStatus;
use serde::Serialize;

/// One plan step of an episode, as the diagnosis sees it.
#[derive(Clone, Debug, Serialize, PartialEq, schemars::JsonSchema)]
pub struct StepTrace {
    pub op: String,
    /// First control step with the pointer at or past this step.
    pub reached_at: Option<u32>,
    /// First control step at which its terminal condition held (pointer anywhere).
    pub first_held: Option<u32>,
    /// First control step at which it held with the pointer at or past it.
    pub completed_at: Option<u32>,
}

/// The diagnosis of one episode.
#[derive(Clone, Debug, Serialize, PartialEq, schemars::JsonSchema)]
pub struct Diagnosis {
    /// `success`, `solver`, `pointer_premature`, `pointer_stuck`, `goal`, `sim_error` or
    /// `compile_error`.
    pub cause: String,
    /// The plan step the cause is about (index and primitive).
    pub failed_step: Option<usize>,
    pub failed_op: Option<String>,
    /// Advances that left a step before it completed.
    pub premature_advances: usize,
    /// Steps whose condition held a whole window with the pointer on them, unmoved.
    pub stuck_steps: usize,
}

impl Diagnosis {
    /// The tally key of a failure: `cause@op` (`solver@pick`), or the bare cause.
    pub fn key(&self) -> String {
        match &self.failed_op {
            Some(op) => format!("{}@{op}", self.cause),
            None => self.cause.clone(),
        }
    }

    fn without_step(cause: &str) -> Diagnosis {
        Diagnosis {
            cause: cause.into(),
            failed_step: None,
            failed_op: None,
            premature_advances: 0,
            stuck_steps: 0,
        }
    }

    /// An episode that did not run.
    pub fn not_run(cause: &str) -> Diagnosis {
        Diagnosis::without_step(cause)
    }
}

pub fn trace(prims: &[PrimitiveStatus]) -> Vec<StepTrace> {
    prims
        .iter()
        .map(|p| StepTrace {
            op: p.op.clone(),
            reached_at: p.reached_at,
            first_held: p.first_held,
            completed_at: p.completed_at,
        })
        .collect()
}

/// Whether step `k` was left (the pointer reached `k + 1`) before it completed.
fn left_early(trace: &[StepTrace], k: usize) -> bool {
    match trace.get(k + 1).and_then(|n| n.reached_at) {
        Some(left) => trace[k].completed_at.is_none_or(|c| c > left),
        None => false,
    }
}

/// Diagnoses an episode of `steps` control steps; `window` is `w·H`.
pub fn diagnose(trace: &[StepTrace], success: bool, steps: u32, window: u32) -> Diagnosis {
    let premature = (0..trace.len()).filter(|&k| left_early(trace, k)).count();
    let stuck = (0..trace.len().saturating_sub(1))
        .filter(|&k| {
            trace[k + 1].reached_at.is_none()
                && trace[k].reached_at.is_some()
                && trace[k].completed_at.is_some_and(|c| c + window <= steps)
        })
        .count();
    let mut d = Diagnosis::without_step("success");
    d.premature_advances = premature;
    d.stuck_steps = stuck;
    if success {
        return d;
    }
    let Some(k) = trace.iter().position(|s| s.completed_at.is_none()) else {
        d.cause = "goal".into();
        return d;
    };
    let (cause, at) = if let Some(j) = (0..=k).find(|&j| left_early(trace, j)) {
        ("pointer_premature", j)
    } else if trace[k].reached_at.is_none() {
        ("pointer_stuck", k.saturating_sub(1))
    } else {
        ("solver", k)
    };
    d.cause = cause.into();
    d.failed_step = Some(at);
    d.failed_op = Some(trace[at].op.clone());
    d
}

#[cfg(test)]
mod tests {
    use super::*;

    fn step(op: &str, reached: Option<u32>, held: Option<u32>, done: Option<u32>) -> StepTrace {
        StepTrace {
            op: op.into(),
            reached_at: reached,
            first_held: held,
            completed_at: done,
        }
    }

    #[test]
    fn a_pick_the_solver_never_finishes_is_the_solvers_failure() {
        let t = [
            step("pick", Some(0), None, None),
            step("place_on", None, None, None),
        ];
        let d = diagnose(&t, false, 220, 24);
        assert_eq!(d.key(), "solver@pick");
        assert_eq!((d.premature_advances, d.stuck_steps), (0, 0));
    }

    #[test]
    fn leaving_a_pick_before_holding_is_a_premature_advance() {
        let t = [
            step("pick", Some(0), Some(60), Some(60)),
            step("place_on", Some(40), None, None),
        ];
        let d = diagnose(&t, false, 220, 24);
        assert_eq!(d.key(), "pointer_premature@pick");
        assert_eq!(d.premature_advances, 1);
    }

    #[test]
    fn a_pointer_that_never_leaves_a_finished_pick_is_stuck() {
        let t = [
            step("pick", Some(0), Some(50), Some(50)),
            step("place_on", None, None, None),
        ];
        let d = diagnose(&t, false, 220, 24);
        assert_eq!(d.key(), "pointer_stuck@pick");
        assert_eq!(d.stuck_steps, 1);
        // Too close to the end to count as stuck, but still the pointer's failure.
        let d = diagnose(&t, false, 60, 24);
        assert_eq!((d.key().as_str(), d.stuck_steps), ("pointer_stuck@pick", 0));
    }

    #[test]
    fn a_success_has_no_failed_step_and_every_step_done_without_the_goal_is_goal() {
        let t = [step("turn_on", Some(0), Some(30), Some(30))];
        assert_eq!(diagnose(&t, true, 31, 24).key(), "success");
        assert_eq!(diagnose(&t, false, 300, 24).key(), "goal");
    }
}
