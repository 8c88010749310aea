//! The plan IR: a versioned JSON document (`"version": "nsvla.plan/1"`).
//!
//! The schema is `compiler/schema/plan.schema.json` (published, embedded in the binary,
//! and checked against every document the compiler emits in tests). The IR is compatible
//! with the paper's strict `[{"op", "args"}]` contract: `steps[i].op` and `steps[i].args`
//! are exactly that, and `nsvlac check --plan` accepts the bare array as well.
//!
//! Invariants: `span`s are byte ranges into `instruction` on char boundaries; every name
//! in `args`, `pre`, `effects` and `goal` is an entity or region of the scene `scene`
//! (or a keyword declared by the primitive's parameter).

pub mod emit;
pub mod external;
pub mod jsonloc;
pub mod schema;
pub mod text;

use serde::{Deserialize, Serialize};

/// The IR version this compiler reads and writes.
pub const VERSION: &str = "nsvla.plan/1";

/// Why the compiler added a step the instruction did not state.
#[derive(Clone, Debug, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum InsertReason {
    /// A `pick` before a place of an object the hand does not hold.
    ImplicitPick,
    /// Another step a primitive declares as the `repair` of an unmet precondition (the
    /// `open` before a `place_in` into a closed container).
    Repair,
    /// A step reaching a goal atom the task file demands but the instruction omits.
    SceneGoal,
}

#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct Step {
    pub op: String,
    /// Parameter name -> scene name (or keyword), in the primitive's parameter order.
    pub args: serde_json::Map<String, serde_json::Value>,
    /// Byte range of the words this step comes from, `[start, end)`.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub span: Option<[usize; 2]>,
    /// Preconditions, instantiated: `Holding(porcelain_mug_1)`.
    #[serde(default)]
    pub pre: Vec<String>,
    /// Effects, instantiated; deletions are written `!On(plate_1, main_table_plate_region)`.
    #[serde(default)]
    pub effects: Vec<String>,
    /// Present when the compiler inserted the step itself.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub inserted: Option<InsertReason>,
}

impl Step {
    /// The scene name bound to a parameter, if it is a string.
    pub fn arg(&self, name: &str) -> Option<&str> {
        self.args.get(name).and_then(|v| v.as_str())
    }
}

#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct Plan {
    pub version: String,
    pub instruction: String,
    /// The scene id the names refer to.
    pub scene: String,
    pub steps: Vec<Step>,
    /// Atoms that hold at the end of the plan and that the task asks for, in the scene's
    /// predicate vocabulary: `On(porcelain_mug_1, plate_1)`.
    pub goal: Vec<String>,
    /// Goal atoms that come from the task file's `(:goal ...)` but not from the instruction.
    #[serde(default, skip_serializing_if = "Vec::is_empty")]
    pub goal_from_scene: Vec<String>,
    /// Warnings and notes of the compilation (JSON diagnostics, see `diag::render`).
    #[serde(default, skip_serializing_if = "Vec::is_empty")]
    pub diagnostics: Vec<serde_json::Value>,
}
