//! Go to definition: where the symbol under the cursor is declared. Vocabulary names lead
//! to their declaration (in the document, or in stdlib's `.nsv` files: the source id says
//! which, the server maps stdlib's ids to files it wrote), scene objects and regions to
//! their line in the scene, plans and scenes to their name; an import's name leads to the
//! imported file, given as the path the import wrote (relative to the document's
//! directory; the server resolves it). Keywords have no definition.

use crate::analysis::Analysis;
use crate::symbols::Symbol;
use nsvla_compiler::diag::{SourceId, Span};

/// Where a symbol is declared.
#[derive(Clone, Debug, PartialEq, Eq)]
pub enum Definition {
    /// A span of a source in [`Analysis::sources`]: this document or a stdlib file.
    Decl { source: SourceId, span: Span },
    /// An imported file: its path as written in the import (relative to the document's
    /// directory).
    File(String),
}

impl Analysis {
    /// The definition of the name under `offset`, if it names something declared.
    pub fn definition(&self, offset: usize) -> Option<Definition> {
        self.definition_of(&self.symbol_at(offset)?.symbol)
    }

    /// Where `symbol` is declared.
    pub fn definition_of(&self, symbol: &Symbol) -> Option<Definition> {
        let decl = |source, span| Some(Definition::Decl { source, span });
        let site = |s: &nsvla_compiler::vocab::DeclSite| decl(s.source?, s.span.clone());
        match symbol {
            Symbol::Type(t) => site(&t.site),
            Symbol::Predicate(p) => site(&p.site),
            Symbol::Primitive(p) => site(&p.site),
            Symbol::Param(p, _) => site(&p.site),
            Symbol::Category(c) => site(&c.site),
            Symbol::WordClass(_, w) => site(&w.site),
            Symbol::Keyword(..) => None,
            Symbol::Entity(sc, e) => decl(sc.source?, e.span.clone()?),
            Symbol::Region(sc, r) => decl(sc.source?, r.span.clone()?),
            Symbol::Scene(_, s) => site(s),
            Symbol::Import(i) => Some(Definition::File(i.path.clone())),
            Symbol::Plan(p) => site(&p.site),
        }
    }
}
