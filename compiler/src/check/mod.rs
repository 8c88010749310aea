//! Symbolic execution of grounded plans, like the PDDL plan validator VAL does it.
//!
//! Input: steps whose arguments are bound to scene names ([`BoundStep`]), the scene
//! (initial atoms), the vocabulary (each primitive's preconditions, effects and goal
//! literals), a typing function (`types_of`, from grounding) and the scene's [`Initial`]
//! state. Output: a [`CheckedPlan`] with every step's instantiated preconditions and
//! effects, the goal, and diagnostics (`E04xx`). One code path for compiled instructions,
//! external plans and `.nsv` plans: the entry point is [`check`].
//!
//! Semantics (unit tests in `check/tests.rs`, end to end in the compile fixtures):
//! - the initial state is the scene's init atoms plus `HandEmpty()` (left out when the
//!   scene states `Holding(x)`: an object held at the start) plus the defaults of
//!   [`DEFAULT_FACTS`] (drawers closed, stoves off when the scene says nothing), reported
//!   in one `N0401` note;
//! - steps run in order; a precondition guarded by `when p: T` applies only if the argument
//!   bound to `p` has type `T`; effects apply in order, `!` deletes, `_` matches anything;
//! - **when the compiler inserts a step**: only for an unmet precondition that declares
//!   `repair OP(args)` in stdlib (`Holding(object)` of the place family, repaired by
//!   `pick(object)`; `Open(container)` of `place_in`, repaired by `open(container)`), and
//!   only if the repair's own preconditions hold at that point (several repairs run in the
//!   first order in which they all can: open, then pick); the step is flagged
//!   `"inserted": "implicit_pick"` (a pick) or `"repair"` and noted `N0402`;
//! - a step whose goal literals all hold already and whose preconditions do not ("close
//!   the microwave" when it is closed, "turn off the stove" when it is off) is skipped with
//!   a `W0404` warning; its goal atoms stay in the plan's goal. Everything else is
//!   reported, never repaired: checking stops at the first failing step with an `E0401`
//!   that names the step, the unmet atom, the step that made it false (or the initial
//!   scene) and the primitive's hint ("microwave_1: open it first"), as VAL reports it;
//! - the plan's goal is the instantiated `goal` literals of its steps that still hold at the
//!   end (an `open` whose drawer is closed again later contributes nothing);
//! - with a task file's goal ([`SceneGoal::Complete`], compiling an instruction): atoms it
//!   demands that the plan does not produce are reached by appending one step whose goal
//!   literal yields the atom and whose preconditions hold at the end (flagged
//!   `"inserted": "scene_goal"`, warned `W0401`, listed in the IR's `goal_from_scene`); a
//!   placement that contradicts the instruction is a `W0402` warning, not a step.
//!   [`SceneGoal::Require`] (checking an external or `.nsv` plan) reports `E0404` instead.
//!
//! - every object argument has one of its parameter's types (`E0301`, [`argument_type`],
//!   the same check for every plan source), before any step runs;
//!
//! Files: `model` (the checker's input and output), `initial` (the initial state and its
//! assumed defaults), `checker` (bindings, instantiation with owner coercion, effects),
//! `typing` (the typed-argument check),
//! `run` (the walk over the steps, repairs, the `E0401` report), `scene_goal` (reaching a
//! task file's goal).

mod checker;
mod initial;
mod model;
mod run;
mod scene_goal;
mod typing;

pub use initial::{initial_state, Initial, DEFAULT_FACTS, HAND_EMPTY, HOLDING};
pub use model::{BoundStep, CheckOptions, CheckedPlan, CheckedStep, SceneGoal, State, TypesOf};
pub use run::check;
pub use typing::argument_type;

#[cfg(test)]
mod tests;
