//! Code actions: one quick fix per machine-applicable fix (`Diagnostic::fixes`) of a
//! diagnostic that touches the requested range. A fix is *preferred* (what an editor
//! applies on its "auto fix" key) when it is its diagnostic's only fix in the document.
//! Fixes that edit another source (stdlib, an imported file) are not offered.

use crate::analysis::Analysis;
use crate::references::Edit;
use nsvla_compiler::diag::Span;

/// A quick fix.
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct CodeAction {
    /// What the fix does, e.g. ``did you mean: `Openable` ``.
    pub title: String,
    /// The diagnostic it fixes: an index into [`Analysis::diagnostics`].
    pub diagnostic: usize,
    pub edits: Vec<Edit>,
    pub preferred: bool,
}

fn touches(a: &Span, b: &Span) -> bool {
    a.start <= b.end && b.start <= a.end
}

impl Analysis {
    /// The quick fixes of the diagnostics whose primary span touches `range` (an empty
    /// range is a cursor: a diagnostic that starts or ends there counts), in the order of
    /// the diagnostics and of their fixes.
    pub fn code_actions(&self, range: Span) -> Vec<CodeAction> {
        let mut out = Vec::new();
        for (i, d) in self.diagnostics().iter().enumerate() {
            let Some(p) = d.primary.as_ref().filter(|p| p.source == self.source()) else {
                continue;
            };
            if !touches(&p.span, &range) {
                continue;
            }
            let fixes: Vec<_> = d
                .fixes
                .iter()
                .filter(|f| f.source == self.source())
                .collect();
            for f in &fixes {
                let span = self.sources().clamp(self.source(), &f.span);
                let title = if f.replacement.is_empty() {
                    format!("{}: remove `{}`", f.message, &self.text()[span.clone()])
                } else {
                    format!("{}: `{}`", f.message, f.replacement)
                };
                out.push(CodeAction {
                    title,
                    diagnostic: i,
                    edits: vec![Edit {
                        span,
                        text: f.replacement.clone(),
                    }],
                    preferred: fixes.len() == 1,
                });
            }
        }
        out
    }
}
