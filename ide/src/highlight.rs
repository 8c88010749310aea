//! Semantic highlighting: a class for each token the analysis can say something about,
//! beyond what a TextMate grammar sees. Comments, strings and numbers come from the `.nsv`
//! lexer; a name is classed by what it denotes ([`Analysis::symbol_at`]: a type, a
//! primitive, a scene object, ...), with `declaration` set where the document declares it
//! and `stdlib` where stdlib does; statement heads (`scene`, `pre`, `expect`, ...) and the
//! words that structure a statement (`when`, `hint`, `on`, `ranges`, `yaw`, `at`, the kind
//! after `expect`) are keywords; the code after `expect error` is a constant. A name that
//! denotes nothing known (a typo the diagnostics report) gets no class.

use crate::analysis::Analysis;
use crate::definition::Definition;
use crate::symbols::Symbol;
use nsvla_compiler::diag::Span;
use nsvla_compiler::nsv::decl::EXPECT_KINDS;
use nsvla_compiler::nsv::lexer::{lex, TokenKind};
use nsvla_compiler::nsv::syntax::{Statement, TermKind};
use std::collections::BTreeMap;

#[derive(Clone, Copy, Debug, PartialEq, Eq, PartialOrd, Ord)]
pub enum HighlightClass {
    Keyword,
    Comment,
    DocComment,
    String,
    Number,
    Type,
    Predicate,
    Primitive,
    Parameter,
    Category,
    /// A verb, relation, particle or word class.
    WordClass,
    /// A closed-set word a parameter or predicate accepts (`right_of`, `left`).
    KeywordValue,
    /// A diagnostic code (`expect error E0401`).
    Code,
    Scene,
    /// An object or fixture of a scene.
    Entity,
    Region,
    Plan,
}

impl HighlightClass {
    /// Every class, in a fixed order (what a server announces as its legend).
    pub const ALL: [HighlightClass; 17] = [
        HighlightClass::Keyword,
        HighlightClass::Comment,
        HighlightClass::DocComment,
        HighlightClass::String,
        HighlightClass::Number,
        HighlightClass::Type,
        HighlightClass::Predicate,
        HighlightClass::Primitive,
        HighlightClass::Parameter,
        HighlightClass::Category,
        HighlightClass::WordClass,
        HighlightClass::KeywordValue,
        HighlightClass::Code,
        HighlightClass::Scene,
        HighlightClass::Entity,
        HighlightClass::Region,
        HighlightClass::Plan,
    ];
}

/// One classified token.
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct Highlight {
    pub span: Span,
    pub class: HighlightClass,
    /// The document declares this name here.
    pub declaration: bool,
    /// The name is declared by stdlib.
    pub stdlib: bool,
}

/// Words inside statements that structure them (not names).
const TERM_KEYWORDS: &[&str] = &["hint", "when", "on", "ranges", "yaw", "at"];

/// Keyword and code tokens found in the statement tree: heads, structuring words, the
/// kind after `expect` and the code after `expect error|warning|note`.
fn structural(s: &Statement, out: &mut BTreeMap<usize, (Span, HighlightClass)>) {
    out.insert(
        s.head.span.start,
        (s.head.span.clone(), HighlightClass::Keyword),
    );
    let expect = s.head.name == "expect";
    for (i, t) in s.terms.iter().enumerate() {
        let TermKind::Ident(name) = &t.kind else {
            continue;
        };
        let class = if expect && i == 0 && EXPECT_KINDS.contains(&name.as_str()) {
            HighlightClass::Keyword
        } else if expect && i == 1 && s.terms.first().is_some_and(|k| {
            matches!(&k.kind, TermKind::Ident(k) if ["error", "warning", "note"].contains(&k.as_str()))
        }) {
            HighlightClass::Code
        } else if TERM_KEYWORDS.contains(&name.as_str()) {
            HighlightClass::Keyword
        } else {
            continue;
        };
        out.insert(t.span.start, (t.span.clone(), class));
    }
    for c in s.children() {
        structural(c, out);
    }
}

impl Analysis {
    /// The document's classified tokens, in order, not overlapping.
    pub fn highlights(&self) -> Vec<Highlight> {
        let mut keywords = BTreeMap::new();
        for s in &self.file().statements {
            structural(s, &mut keywords);
        }
        let mut out = Vec::new();
        for t in lex(self.text()) {
            let class = match t.kind {
                TokenKind::Comment => HighlightClass::Comment,
                TokenKind::DocComment => HighlightClass::DocComment,
                TokenKind::String | TokenKind::UnterminatedString => HighlightClass::String,
                TokenKind::Number => HighlightClass::Number,
                TokenKind::Ident => {
                    if let Some(h) = self.name_highlight(&t.span) {
                        out.push(h);
                        continue;
                    }
                    match keywords.get(&t.span.start) {
                        Some((span, class)) if *span == t.span => *class,
                        _ => continue,
                    }
                }
                _ => continue,
            };
            out.push(Highlight {
                span: t.span,
                class,
                declaration: false,
                stdlib: false,
            });
        }
        out
    }

    /// The class of the name at `span`, if it denotes something known.
    fn name_highlight(&self, span: &Span) -> Option<Highlight> {
        // The middle of the name: a neighbouring name's span never covers it.
        let hit = self.symbol_at(span.start + (span.end - span.start) / 2)?;
        if hit.span.start > span.start || hit.span.end < span.end {
            return None;
        }
        let class = match &hit.symbol {
            Symbol::Type(_) => HighlightClass::Type,
            Symbol::Predicate(_) => HighlightClass::Predicate,
            Symbol::Primitive(_) => HighlightClass::Primitive,
            Symbol::Param(..) => HighlightClass::Parameter,
            Symbol::Category(_) => HighlightClass::Category,
            Symbol::WordClass(..) => HighlightClass::WordClass,
            Symbol::Keyword(..) => HighlightClass::KeywordValue,
            Symbol::Entity(..) => HighlightClass::Entity,
            Symbol::Region(..) => HighlightClass::Region,
            Symbol::Scene(..) | Symbol::Import(_) => HighlightClass::Scene,
            Symbol::Plan(_) => HighlightClass::Plan,
        };
        let (declaration, stdlib) = match self.definition_of(&hit.symbol) {
            Some(Definition::Decl { source, span: d }) => {
                let mine = source == self.source();
                (mine && d == *span, !mine)
            }
            _ => (false, false),
        };
        // A parameter is declared where its primitive is; only the primitive's name is
        // that declaration.
        let declaration = declaration && !matches!(hit.symbol, Symbol::Param(..));
        Some(Highlight {
            span: span.clone(),
            class,
            declaration,
            stdlib,
        })
    }
}
