//! The `.nsv` language: scenes, plans, tests and vocabulary declarations.
//! See `grammar/nsv.md` for the syntax.
//!
//! Two layers, data flowing one way:
//! - [`parse`] (lexer + recovering parser): text -> [`syntax::File`] + `E07xx` diagnostics;
//!   never fails, never panics;
//! - [`lower`] ([`decl`]): statement tree -> [`decl::Module`] (vocabulary declarations,
//!   scenes, scene imports, plans, tests) + `E08xx` diagnostics; checks that need other
//!   modules' declarations run in [`decl::check_against`].
//!
//! [`fmt::format`] is the canonical formatter.

pub mod decl;
pub mod fmt;
pub mod lexer;
pub mod parser;
pub mod syntax;

pub use parser::parse;

/// Lower a parsed file to declarations (see [`decl`]).
pub use decl::lower;
