//! [`Reporter`]: where grounding's diagnostics go, with or without spans (an external
//! plan's loose names have none of their own: the caller places the error).

use crate::diag::{Code, Diagnostic, SourceId, Span};
use crate::instr::ast::Word;

/// Everything the description grounder needs to report: the instruction's source, and
/// the scene's source for secondary labels.
pub struct Reporter {
    pub source: SourceId,
    /// When false (external plans' loose names) diagnostics carry no spans.
    pub spans: bool,
    pub diags: Vec<Diagnostic>,
}

impl Reporter {
    /// An empty reporter for the same source: for a reading that is tried and kept only
    /// if it succeeds (its diagnostics are then moved into this one, or dropped).
    pub fn scratch(&self) -> Reporter {
        Reporter {
            source: self.source,
            spans: self.spans,
            diags: Vec::new(),
        }
    }
    pub fn diag(
        &self,
        code: Code,
        msg: impl Into<String>,
        span: &Span,
        label: impl Into<String>,
    ) -> Diagnostic {
        let d = Diagnostic::new(code, msg);
        if self.spans {
            d.at(self.source, span.clone(), label)
        } else {
            d
        }
    }
    pub fn push(&mut self, d: Diagnostic) {
        self.diags.push(d);
    }
    /// `code` (`W0204`, `W0205`): `w` was read as its near spelling `as_word`, with `note`
    /// and a fix that spells it.
    pub fn misspelt(&mut self, code: Code, w: &Word, as_word: &str, note: String) {
        let mut dg = self
            .diag(
                code,
                format!("`{}` is read as `{as_word}`", w.text),
                &w.span,
                format!("read as `{as_word}`"),
            )
            .with_note(note);
        if self.spans {
            dg = dg.with_fix(self.source, w.span.clone(), as_word.to_string(), "spell it");
        }
        self.push(dg);
    }
}
