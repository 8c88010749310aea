//! Declarations (layer 2 of grammar/nsv.md): the meaning of each statement, decided by
//! its head keyword.
//!
//! - [`lower`] turns a statement tree into a [`Module`]: vocabulary declarations (types,
//!   predicates, primitives, categories, lexicon), inline scenes, scene imports, plans and
//!   tests. It checks everything that needs only the module itself (structure, duplicates,
//!   literal terms, `when` parameters, scene-internal names, plan/test shapes, arity of
//!   predicates declared in the module) and records every reference to a vocabulary name
//!   as a [`Use`] with its span.
//! - [`check_against`] checks the [`Use`]s and the plan steps against a base
//!   [`Vocabulary`](crate::vocab::Vocabulary) plus the module (unknown types, predicates,
//!   primitives, categories and word classes; arity; frame items; plan-step arguments).
//!   Call it with `Vocabulary::default()` to check a module on its own.
//! - [`Vocabulary::extend`](crate::vocab::Vocabulary::extend) (in `vocab/extend.rs`) adds a
//!   module's declarations to a vocabulary (duplicates with the base are errors) and
//!   resolves frames into [`Frame`](crate::vocab::Frame)s.
//!
//! A driver runs `parse`, `lower`, `check_against(&module, &base)`, then
//! `base.extend(&module)`. After `lower` and `check_against` report no error, every
//! scene of the module keeps the scene model's invariant (unique names; atoms name only
//! declared entities and regions, or declared keywords).
//!
//! Nothing here reads files: `scene "path.bddl"` becomes a [`SceneImport`] for the driver.
//!
//! Files: `model` (what a module holds), `lowering` (the statement walker and what every
//! statement kind shares), `vocabulary`/`knowledge`/`primitive`/`scene`/`plans` (one statement
//! family each), `cursor` (reading a statement's terms), `check` ([`check_against`]).

mod check;
mod cursor;
mod knowledge;
mod lowering;
mod model;
mod plans;
mod primitive;
mod scene;
mod vocabulary;

pub use check::check_against;
pub use lowering::lower;
pub use model::*;

#[cfg(test)]
mod tests;
