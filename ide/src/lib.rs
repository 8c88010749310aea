//! nsvla-ide: what an editor asks about one `.nsv` document, apart from any protocol (as
//! rust-analyzer keeps `ide` apart from its server). The language server in `nsvlac`
//! (`src/cmd/lsp/server.rs`) owns the documents and converts to and from lsp-types.
//!
//! - [`Analysis`] ([`analysis`]): one document parsed, lowered and checked; its
//!   diagnostics are computed in one place ([`diagnostics`]).
//! - [`Analysis::symbol_at`] ([`symbols`]): the name under a cursor and what it denotes.
//! - [`Analysis::hover`] ([`hover`]), [`Analysis::definition`] ([`definition`]),
//!   [`Analysis::completions`] ([`completion`]) answer the editor's requests;
//!   [`signature`] prints declarations for them.
//! - [`Analysis::code_actions`] ([`actions`]): quick fixes from the diagnostics' fixes.
//! - [`Analysis::references`], [`Analysis::prepare_rename`], [`Analysis::rename`]
//!   ([`references`]): the occurrences of a plan, scene or scene-entity name, and the
//!   edits that rename it.
//! - [`Analysis::outline`] ([`outline`]), [`Analysis::highlights`] ([`highlight`]) and
//!   [`Analysis::folding_ranges`] ([`folding`]): document symbols, semantic token
//!   classes and folds.
//! - [`LineIndex`] ([`position`]): byte offsets <-> (line, UTF-16 column).
//!
//! API boundary: the library speaks in byte offsets into the document's text, [`Span`]s of
//! the compiler's [`Sources`] and its own small result types; it knows no URI, file
//! system path beyond the document's directory, or LSP type. Nothing here panics on any
//! text or offset (offsets clamp to the text and floor to a char boundary).
//!
//! [`Span`]: nsvla_compiler::diag::Span
//! [`Sources`]: nsvla_compiler::diag::Sources

pub mod actions;
pub mod analysis;
pub mod completion;
pub mod definition;
pub mod diagnostics;
pub mod folding;
pub mod highlight;
pub mod hover;
pub mod outline;
pub mod position;
pub mod references;
pub mod signature;
pub mod symbols;

pub use actions::CodeAction;

pub use analysis::{analyze, Analysis};
pub use completion::{Completion, CompletionKind};
pub use definition::Definition;
pub use folding::{Fold, FoldKind};
pub use highlight::{Highlight, HighlightClass};
pub use hover::HoverResult;
pub use outline::{OutlineItem, OutlineKind};
pub use position::{LineCol, LineIndex};
pub use references::{Edit, Occurrence, References, RenameError, Target};
pub use symbols::{Hit, Symbol};
