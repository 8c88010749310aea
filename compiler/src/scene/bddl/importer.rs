//! The [`Importer`]: the state of one import (the scene being built, the diagnostics, what
//! is checked once every section is read) and what its steps share: BDDL's section
//! keywords and predicates, and in-place builders for a diagnostic just pushed.

use crate::diag::{Code, Diagnostic, Label, SourceId, Span};
use crate::scene::model::{Atom, Scene};
use std::collections::BTreeMap;

/// BDDL's section keywords (LIBERO's `robosuite` domain).
pub const SECTIONS: [&str; 8] = [
    ":domain",
    ":language",
    ":regions",
    ":fixtures",
    ":objects",
    ":obj_of_interest",
    ":init",
    ":goal",
];

/// The predicates LIBERO evaluates, in BDDL spelling, with their arity.
pub const PREDICATES: [(&str, usize); 7] = [
    ("On", 2),
    ("In", 2),
    ("Open", 1),
    ("Close", 1),
    ("Turnon", 1),
    ("Turnoff", 1),
    ("Up", 1),
];

/// Predicates nsvla reads in `:init` beyond LIBERO's: `(Holding obj)`, an object in the
/// gripper at the start (the checker then starts without `HandEmpty()`).
pub const INIT_PREDICATES: [(&str, usize); 1] = [("Holding", 1)];

/// Region properties LIBERO reads that the scene model does not keep (no diagnostic).
pub(super) const IGNORED_REGION_KEYS: [&str; 1] = [":rgba"];

/// Atoms as read: the atom, its span and its arguments' spans.
pub(super) type Atoms = Vec<(Atom, Span, Vec<Span>)>;

/// A region as declared, before its target is checked.
pub(super) struct RawRegion {
    pub(super) local: String,
    pub(super) target: Option<(String, Span)>,
    pub(super) ranges: Vec<[f64; 4]>,
    pub(super) yaw: Option<[f64; 2]>,
    pub(super) span: Span,
    pub(super) name_span: Span,
}

/// One import.
pub(super) struct Importer<'a> {
    pub(super) source: SourceId,
    pub(super) text: &'a str,
    pub(super) diags: Vec<Diagnostic>,
    pub(super) scene: Scene,
    /// Sections seen, with the span of their head (for duplicate-section warnings).
    pub(super) seen: BTreeMap<String, Span>,
    /// `:obj_of_interest` names with their spans, checked once everything is declared.
    pub(super) interest: Vec<(String, Span)>,
    /// Full names of regions dropped because their target is undeclared.
    pub(super) dropped_regions: Vec<String>,
}

impl<'a> Importer<'a> {
    pub(super) fn new(text: &'a str, source: SourceId, id: &str) -> Self {
        Importer {
            source,
            text,
            diags: Vec::new(),
            scene: Scene {
                id: id.to_string(),
                source: Some(source),
                ..Scene::default()
            },
            seen: BTreeMap::new(),
            interest: Vec::new(),
            dropped_regions: Vec::new(),
        }
    }

    pub(super) fn err(
        &mut self,
        code: Code,
        span: Span,
        msg: impl Into<String>,
        label: impl Into<String>,
    ) -> &mut Diagnostic {
        self.diags
            .push(Diagnostic::new(code, msg).at(self.source, span, label));
        self.diags.last_mut().expect("just pushed")
    }

    pub(super) fn all_names(&self) -> Vec<String> {
        self.scene
            .entities()
            .map(|e| e.name.clone())
            .chain(self.scene.regions.iter().map(|r| r.name.clone()))
            .collect()
    }
}

/// In-place builders for a diagnostic already pushed (the importer's `err` returns
/// `&mut Diagnostic`).
pub(super) trait DiagMut {
    fn set_help(&mut self, h: impl Into<String>) -> &mut Self;
    fn add_note(&mut self, n: impl Into<String>) -> &mut Self;
    /// A secondary label in the same source as the primary one.
    fn add_label(&mut self, span: Span, msg: impl Into<String>) -> &mut Self;
}

impl DiagMut for Diagnostic {
    fn set_help(&mut self, h: impl Into<String>) -> &mut Self {
        self.help = Some(h.into());
        self
    }
    fn add_note(&mut self, n: impl Into<String>) -> &mut Self {
        self.notes.push(n.into());
        self
    }
    fn add_label(&mut self, span: Span, msg: impl Into<String>) -> &mut Self {
        let source = self.primary.as_ref().map(|p| p.source).unwrap_or_default();
        self.secondary.push(Label {
            source,
            span,
            message: msg.into(),
        });
        self
    }
}

pub(super) fn first_char_len(s: &str) -> usize {
    s.chars().next().map(char::len_utf8).unwrap_or(0)
}

pub(super) fn snippet(text: &str, span: Span) -> String {
    let s = &text[span];
    if s.len() > 24 {
        let mut end = 24;
        while !s.is_char_boundary(end) {
            end -= 1;
        }
        format!("{}...", &s[..end])
    } else {
        s.to_string()
    }
}
