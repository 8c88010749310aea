//! Plan unit tests and plan checks of `.nsv` files (`nsvlac test`, `nsvlac check FILE.nsv`,
//! the language server).
//!
//! ```text
//! .nsv text ─ nsv::parse ─ nsv::lower ─ check_against ─ Session::extend ─ Loaded
//! Loaded ─ check_plans ─ Session::check_steps ─┐   (the driver's one checker)
//! Loaded ─ run_tests ─ Session::compile ───────┴─ expectations ─ TestResult
//! ```
//!
//! A file is loaded once into a [`Session`](crate::driver::Session) ([`load_file`], [`load_text`], or [`prepare`]
//! for a module parsed elsewhere): its vocabulary declarations extend the session's
//! vocabulary and every scene it imports is read (paths relative to the file). Then:
//!
//! - [`check_plans`] checks every `plan` against its scene (the last scene declared above
//!   it, else the driver's default scene): every argument must name an entity or region of
//!   the scene (`E0812`) whose affordance types fit the parameter (`E0301`), then the
//!   driver's VAL-style checker runs (`E0401` with the failing step, the unmet atom and the
//!   primitive's hint; `E0404` when the scene has a goal the plan does not reach). A plan
//!   that a test `check`s while expecting an error is left to that test.
//! - [`run_tests`] runs each `test`: its action (`compile "..."` through
//!   [`Session::compile`](crate::driver::Session::compile), or `check PLAN` as above) against the test's scene, then every
//!   expectation; a failed expectation is a [`Failure`] with the expected and actual
//!   values. Errors of the action that no `expect error` names fail the test too.
//!
//! Invariants: never panics, reads no file but the ones the module imports; every
//! diagnostic returned has its primary label in the `.nsv` file or none (labels of an
//! instruction are moved into its string literal; a diagnostic located in another file,
//! e.g. an imported BDDL task, is re-anchored at the statement that caused it, its own
//! location kept as a secondary label).
//!
//! Files: `load` ([`Loaded`]: a file read into a session), `plans` ([`check_plans`]),
//! `run` ([`run_tests`]), `failure` (what a failed expectation reports).

mod failure;
mod load;
mod plans;
mod run;

pub use failure::{Failure, FailureKind, TestResult};
pub use load::{load_file, load_text, prepare, Loaded};
pub use plans::{check_plan, check_plans, declared_lines, PlanCheck};
pub use run::{run_tests, test_file, FileReport};
