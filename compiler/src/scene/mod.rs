//! Scenes: what exists on the table, where it starts, and (for task files) the goal.
//!
//! - [`model`]: the scene model shared by the compiler and the runtime;
//! - [`sexpr`]: a recovering s-expression reader with byte spans;
//! - [`bddl`]: the importer for LIBERO's BDDL task files;
//! - `nsv`: scenes written in the project's own `.nsv` language (stdlib's default scenes).
//!
//! Invariant: a [`Scene`] returned by an importer has unique entity and region names, and
//! every atom in `init`/`goal` names only declared entities or regions (offending atoms are
//! dropped with a diagnostic, as LIBERO's own loader warns and carries on).

pub mod bddl;
pub mod model;
pub mod sexpr;

pub use model::*;
