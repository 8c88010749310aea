//! [`TermCursor`]: reading a statement's terms left to right, remembering where the last
//! one ended so that "expected X" points just after it when the terms run out.

use crate::diag::Span;
use crate::nsv::syntax::{Punct, Statement, Term};

/// A cursor over a statement's terms.
pub(super) struct TermCursor<'t> {
    pub(super) ts: &'t [Term],
    pub(super) i: usize,
    /// The span to point at when the terms run out: the head, then the last term read.
    pub(super) last: Span,
    /// Set once a problem was reported, so that leftovers are not reported again.
    pub(super) failed: std::cell::Cell<bool>,
}

impl<'t> TermCursor<'t> {
    pub(super) fn new(s: &'t Statement) -> Self {
        TermCursor {
            ts: &s.terms,
            i: 0,
            last: s.head.span.clone(),
            failed: Default::default(),
        }
    }
    pub(super) fn over(ts: &'t [Term], anchor: Span) -> Self {
        TermCursor {
            ts,
            i: 0,
            last: anchor,
            failed: Default::default(),
        }
    }
    pub(super) fn peek(&self) -> Option<&'t Term> {
        self.ts.get(self.i)
    }
    pub(super) fn next(&mut self) -> Option<&'t Term> {
        let t = self.ts.get(self.i)?;
        self.i += 1;
        self.last = t.span.clone();
        Some(t)
    }
    pub(super) fn at_end(&self) -> bool {
        self.i >= self.ts.len()
    }
    pub(super) fn eat(&mut self, p: Punct) -> bool {
        if self.peek().is_some_and(|t| t.is_punct(p)) {
            self.next();
            true
        } else {
            false
        }
    }
    pub(super) fn eat_word(&mut self, w: &str) -> Option<Span> {
        if self.peek().and_then(Term::ident) == Some(w) {
            self.next().map(|t| t.span.clone())
        } else {
            None
        }
    }
    pub(super) fn rest(&self) -> &'t [Term] {
        &self.ts[self.i.min(self.ts.len())..]
    }
    pub(super) fn skip_all(&mut self) {
        if let Some(t) = self.ts.last() {
            self.last = t.span.clone();
        }
        self.i = self.ts.len();
    }
}
