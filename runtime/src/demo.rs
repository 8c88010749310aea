//! Demonstrations recorded by `nsvlac demos` and read by `nsvlac train`.

use crate::obs::{Action, Observation};
use nsvla_compiler::ir::Plan;
use serde::{Deserialize, Serialize};

/// One control step of a demonstration.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct DemoStep {
    pub obs: Observation,
    /// The expert's clean action (the training target).
    pub action: Action,
    /// The action actually executed (with injected noise, DART-style); equals `action`
    /// when no noise was injected.
    pub executed: Action,
    /// Index into `plan.steps` of the active primitive.
    pub primitive: usize,
}

/// One recorded episode.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct Episode {
    /// Suite (directory) and task (scene id) names.
    pub suite: String,
    pub task: String,
    pub instruction: String,
    pub plan: Plan,
    pub seed: u64,
    pub success: bool,
    pub steps: Vec<DemoStep>,
}
