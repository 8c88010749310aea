//! [`Reporter`]: where grounding's diagnostics go, with or without spans (an external
//! plan's loose names have none of their own: the caller places the error).

use crate::diag::{Code, Diagnostic, SourceId, Span};

/// Everything the description grounder needs to report: the instruction's source, and
/// the scene's source for secondary labels.
pub struct Reporter {
    pub source: SourceId,
    /// When false (external plans' loose names) diagnostics carry no spans.
    pub spans: bool,
    pub diags: Vec<Diagnostic>,
}

impl Reporter {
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
}
