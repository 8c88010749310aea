//! What the checker reads and returns: [`BoundStep`]s in, a [`CheckedPlan`] of
//! [`CheckedStep`]s out, the [`State`] they run over, and how the task file's goal is
//! treated ([`SceneGoal`]).

use crate::diag::{SourceId, Span};
use crate::ir::InsertReason;
use crate::scene::Atom;
use std::borrow::Cow;
use std::collections::BTreeSet;

/// The symbolic state: the set of true ground atoms.
pub type State = BTreeSet<Atom>;

/// A step to check: a primitive and its arguments, bound to scene names or keywords.
#[derive(Clone, Debug, PartialEq)]
pub struct BoundStep {
    pub op: String,
    /// `(parameter, value)` in any order; the checker orders them by the primitive.
    pub args: Vec<(String, String)>,
    /// Where the step comes from, in the checked source (instruction or plan file).
    pub span: Option<Span>,
    pub inserted: Option<InsertReason>,
    /// Other primitives the step may be, with the same arguments: the one whose
    /// preconditions hold when the step is reached is taken (`N0403`); the state must
    /// decide (`E0405` otherwise).
    pub alternatives: Vec<String>,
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
