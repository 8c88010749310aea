//! What grounding produces: [`GroundStep`]s whose [`GroundArg`]s say how each argument was
//! resolved and why ([`Resolution`], evidence), and the [`Bound`] referents they are made
//! from while a step is being grounded.

use crate::diag::Span;
use serde::Serialize;

/// How an argument was resolved (shown in notes, hovers and `--explain` output).
#[derive(Clone, Debug, PartialEq, Serialize)]
#[serde(rename_all = "snake_case")]
pub enum Resolution {
    /// The words of the noun phrase picked it out.
    Words,
    /// A pronoun or ellipsis resolved from the discourse ("it" = the last object).
    Discourse,
    /// Filled from what the scene affords (the paper's template route).
    SceneTemplate,
    /// A closed-class keyword (relation, direction).
    Keyword,
}

/// One bound argument of a grounded step.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct GroundArg {
    /// Parameter name of the primitive.
    pub slot: String,
    /// Scene name (entity or full region name) or keyword.
    pub value: String,
    /// The words of the instruction it came from, if any.
    pub span: Option<Span>,
    pub resolution: Resolution,
    /// Facts that singled it out ("category plate", "initialised in plate_left_region").
    pub evidence: Vec<String>,
}

/// A primitive step with every argument bound to a scene name.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct GroundStep {
    pub op: String,
    pub span: Span,
    pub clause: usize,
    pub args: Vec<GroundArg>,
    /// Other primitives the step may be (see [`crate::instr::ast::DraftStep`]).
    #[serde(skip_serializing_if = "Vec::is_empty")]
    pub alternatives: Vec<String>,
}

impl GroundStep {
    pub fn arg(&self, slot: &str) -> Option<&str> {
        self.args
            .iter()
            .find(|a| a.slot == slot)
            .map(|a| a.value.as_str())
    }
}

/// A referent bound to a slot.
#[derive(Clone, Debug)]
pub(super) struct Bound {
    pub(super) name: String,
    pub(super) span: Option<Span>,
    pub(super) resolution: Resolution,
    pub(super) evidence: Vec<String>,
}
