//! One analysed document: the text parsed, lowered and checked once, on open and on every
//! change. Everything an editor asks ([`crate::symbols`], [`crate::hover`],
//! [`crate::definition`], [`crate::completion`]) reads an [`Analysis`]; nothing mutates it
//! (a change builds a new one).
//!
//! Its [`Sources`] start as a clone of stdlib's, so that labels and definitions into
//! stdlib resolve; the document is the last source.

use crate::diagnostics;
use crate::position::LineIndex;
use nsvla_compiler::diag::{Diagnostic, SourceId, Sources};
use nsvla_compiler::nsv::decl::Module;
use nsvla_compiler::nsv::syntax::File;
use nsvla_compiler::stdlib::{self, Stdlib};
use nsvla_compiler::vocab::Vocabulary;
use std::path::Path;

/// The diagnostics of a document that is not a file (imports cannot be resolved).
pub fn analyze(text: &str) -> Vec<Diagnostic> {
    Analysis::new(text).diagnostics
}

/// One analysed document.
pub struct Analysis {
    text: String,
    sources: Sources,
    source: SourceId,
    file: File,
    module: Module,
    diagnostics: Vec<Diagnostic>,
    index: LineIndex,
}

pub(crate) fn std() -> &'static Stdlib {
    stdlib::get()
}

impl Analysis {
    /// A document that is not a file (imports cannot be resolved).
    pub fn new(text: &str) -> Self {
        Self::with_dir(text, None)
    }

    /// A document in directory `dir` (what its scene imports are relative to).
    pub fn with_dir(text: &str, dir: Option<&Path>) -> Self {
        let mut sources = std().sources.clone();
        let source = sources.add("<document>", text);
        let (file, mut diagnostics) = nsvla_compiler::nsv::parse(text, source);
        let (module, d) = nsvla_compiler::nsv::lower(&file, source);
        diagnostics.extend(d);
        let more = diagnostics::checks(&module, &sources, &diagnostics, dir);
        diagnostics.extend(more);
        Analysis {
            text: text.to_string(),
            sources,
            source,
            file,
            module,
            diagnostics,
            index: LineIndex::new(text),
        }
    }

    /// The document's text.
    pub fn text(&self) -> &str {
        &self.text
    }

    /// stdlib's sources followed by this document (so labels into stdlib resolve).
    pub fn sources(&self) -> &Sources {
        &self.sources
    }

    /// This document's id in [`Analysis::sources`].
    pub fn source(&self) -> SourceId {
        self.source
    }

    /// The syntax tree.
    pub fn file(&self) -> &File {
        &self.file
    }

    /// The lowered declarations.
    pub fn module(&self) -> &Module {
        &self.module
    }

    /// Every diagnostic of the document: syntax, lowering, then [`diagnostics::checks`].
    /// A primary label may lie outside this document; secondary labels and fixes of the
    /// checks only lie in sources of [`Analysis::sources`].
    pub fn diagnostics(&self) -> &[Diagnostic] {
        &self.diagnostics
    }

    /// The document's line index (byte offsets <-> UTF-16 positions).
    pub fn line_index(&self) -> &LineIndex {
        &self.index
    }

    /// stdlib's vocabulary (the document's own declarations are in [`Analysis::module`]).
    pub(crate) fn vocab(&self) -> &'static Vocabulary {
        &std().vocab
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_valid_document_has_no_diagnostics() {
        let doc = include_str!(
            "../tests/fixtures/hover/a_primitive_shows_its_signature_conditions_and_doc.nsv"
        )
        .replace("$0", "");
        assert!(analyze(&doc).is_empty(), "{:#?}", analyze(&doc));
    }
}
