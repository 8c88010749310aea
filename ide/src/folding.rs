//! Folding ranges: every block `{ ... }` that spans more than one line (from the start of
//! its statement to its closing brace), and every run of two or more comment lines
//! (doc comments included) with nothing else between them.

use crate::analysis::Analysis;
use nsvla_compiler::diag::Span;
use nsvla_compiler::nsv::syntax::Statement;

#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum FoldKind {
    /// A block; the span ends just after its `}` (or at the end of the text when the
    /// block is not closed).
    Block,
    Comment,
}

#[derive(Clone, Debug, PartialEq, Eq)]
pub struct Fold {
    pub span: Span,
    pub kind: FoldKind,
}

impl Analysis {
    /// The document's folds, sorted by start.
    pub fn folding_ranges(&self) -> Vec<Fold> {
        let line = |offset: usize| self.line_index().position(self.text(), offset).line;
        let mut out = Vec::new();
        fn blocks(s: &Statement, line: &dyn Fn(usize) -> u32, out: &mut Vec<Fold>) {
            if let Some(b) = &s.block {
                if line(b.span.end) > line(s.span.start) {
                    out.push(Fold {
                        span: s.span.start..b.span.end,
                        kind: FoldKind::Block,
                    });
                }
                for c in &b.statements {
                    blocks(c, line, out);
                }
            }
        }
        for s in &self.file().statements {
            blocks(s, &line, &mut out);
        }
        // Comment runs: comments alone on their lines, each on the line right after the
        // previous one.
        let mut run: Option<Span> = None;
        let mut count = 0;
        let close = |run: &mut Option<Span>, count: usize, out: &mut Vec<Fold>| {
            if let Some(span) = run.take() {
                if count >= 2 {
                    out.push(Fold {
                        span,
                        kind: FoldKind::Comment,
                    });
                }
            }
        };
        for c in &self.file().comments {
            let line_start = self.text()[..c.span.start].rfind('\n').map_or(0, |i| i + 1);
            if !self.text()[line_start..c.span.start].trim().is_empty() {
                // A comment after code on its line starts no run and joins none.
                close(&mut run, count, &mut out);
                count = 0;
                continue;
            }
            let joins = run.as_ref().is_some_and(|r| {
                line(c.span.start) == line(r.end) + 1
                    && self.text()[r.end..c.span.start].trim().is_empty()
            });
            if joins {
                if let Some(r) = run.as_mut() {
                    r.end = c.span.end;
                }
                count += 1;
            } else {
                close(&mut run, count, &mut out);
                run = Some(c.span.clone());
                count = 1;
            }
        }
        close(&mut run, count, &mut out);
        out.sort_by_key(|f| (f.span.start, f.span.end));
        out
    }
}
