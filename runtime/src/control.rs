//! The controller interface: what the episode loop asks of a policy.

use crate::obs::{Action, Observation};
use nsvla_compiler::ir::Plan;

/// What a controller does at one control step.
#[derive(Clone, Debug, PartialEq)]
pub struct Decision {
    pub action: Action,
    /// Index into `plan.steps` of the primitive the controller is executing (the plan
    /// pointer `m_t`, 0-based). Never decreases within an episode.
    pub pointer: usize,
}

/// A policy that executes a plan, one control step at a time.
///
/// Implementations: the scripted expert (privileged phase machines), the learned
/// neuro-symbolic policy (pointer classifier + chunked solver), and the ablations.
pub trait Controller {
    /// Start an episode of `plan` from the first observation.
    fn reset(&mut self, plan: &Plan, obs: &Observation);
    /// Choose the action for this control step.
    fn act(&mut self, obs: &Observation) -> Decision;
    /// A short name for reports (`scripted`, `nsvla`, `flat`, ...).
    fn name(&self) -> &str;
    /// Called every control step before [`Controller::act`] with, per plan step, whether
    /// its terminal condition holds now (evaluated by the episode runner in the simulator).
    /// Controllers ignore it, except for diagnostics such as the learned policy's oracle
    /// pointer (`eval --oracle-pointer`), which advances on it instead of the classifier.
    fn conditions(&mut self, _held: &[bool]) {}
}
