//! The one diagnostic type of nsvla, and the source files it points into.
//!
//! Every phase (instruction parsing, grounding, typing, symbolic execution, BDDL import,
//! the `.nsv` language, external-plan checking) reports problems as [`Diagnostic`]s.
//! Rendering is separate: [`render`] holds one renderer per output format (terminal via
//! ariadne, JSON, and conversion to LSP in the language server).
//!
//! Invariants:
//! - every span is a byte range into the text of the [`SourceId`] it names, and lies on
//!   char boundaries (renderers rely on it; `Sources::clamp` repairs foreign spans);
//! - codes are stable: a code, once published in [`codes`], keeps its meaning.

pub mod codes;
pub mod escape;
pub mod input;
pub mod render;
pub mod suggest;

pub use codes::{Code, Severity};
use serde::Serialize;
use std::ops::Range;

/// A byte range into one source text.
pub type Span = Range<usize>;

/// Index of a source text in a [`Sources`] table.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, PartialOrd, Ord, Serialize, Default)]
pub struct SourceId(pub u32);

/// A labelled span.
#[derive(Clone, Debug, PartialEq, Eq, Serialize)]
pub struct Label {
    pub source: SourceId,
    pub span: Span,
    pub message: String,
}

/// A machine-applicable edit: replace `span` of `source` by `replacement`.
#[derive(Clone, Debug, PartialEq, Eq, Serialize)]
pub struct Fix {
    pub source: SourceId,
    pub span: Span,
    pub replacement: String,
    pub message: String,
}

#[derive(Clone, Debug, PartialEq, Eq, Serialize)]
pub struct Diagnostic {
    pub code: Code,
    pub severity: Severity,
    pub message: String,
    /// Where the problem is. `None` only for problems with no source location
    /// (e.g. a missing file).
    pub primary: Option<Label>,
    pub secondary: Vec<Label>,
    pub notes: Vec<String>,
    pub help: Option<String>,
    pub fixes: Vec<Fix>,
}

impl Diagnostic {
    /// A diagnostic with the code's default severity.
    pub fn new(code: Code, message: impl Into<String>) -> Self {
        Diagnostic {
            code,
            severity: code.default_severity(),
            message: message.into(),
            primary: None,
            secondary: Vec::new(),
            notes: Vec::new(),
            help: None,
            fixes: Vec::new(),
        }
    }
    pub fn at(mut self, source: SourceId, span: Span, label: impl Into<String>) -> Self {
        self.primary = Some(Label {
            source,
            span,
            message: label.into(),
        });
        self
    }
    pub fn with_label(mut self, source: SourceId, span: Span, label: impl Into<String>) -> Self {
        self.secondary.push(Label {
            source,
            span,
            message: label.into(),
        });
        self
    }
    pub fn with_note(mut self, note: impl Into<String>) -> Self {
        self.notes.push(note.into());
        self
    }
    pub fn with_help(mut self, help: impl Into<String>) -> Self {
        self.help = Some(help.into());
        self
    }
    pub fn with_fix(
        mut self,
        source: SourceId,
        span: Span,
        replacement: impl Into<String>,
        message: impl Into<String>,
    ) -> Self {
        self.fixes.push(Fix {
            source,
            span,
            replacement: replacement.into(),
            message: message.into(),
        });
        self
    }
    pub fn with_severity(mut self, severity: Severity) -> Self {
        self.severity = severity;
        self
    }
    pub fn is_error(&self) -> bool {
        self.severity == Severity::Error
    }
}

/// True if any diagnostic is an error.
pub fn has_errors(diags: &[Diagnostic]) -> bool {
    diags.iter().any(Diagnostic::is_error)
}

/// One source text (an instruction, a BDDL file, a `.nsv` file, a JSON plan).
#[derive(Clone, Debug)]
pub struct SourceFile {
    /// Display name: a path, or `<instruction>`, `<stdlib>/primitives.nsv`, ...
    pub name: String,
    pub text: String,
}

/// The table of source texts diagnostics refer to.
#[derive(Clone, Debug, Default)]
pub struct Sources {
    files: Vec<SourceFile>,
}

impl Sources {
    pub fn new() -> Self {
        Self::default()
    }
    pub fn add(&mut self, name: impl Into<String>, text: impl Into<String>) -> SourceId {
        let id = SourceId(self.files.len() as u32);
        self.files.push(SourceFile {
            name: name.into(),
            text: text.into(),
        });
        id
    }
    /// Number of sources; with [`Sources::truncate`], a long-running tool (a benchmark, a
    /// server) forgets the sources of finished requests.
    pub fn len(&self) -> usize {
        self.files.len()
    }
    pub fn is_empty(&self) -> bool {
        self.files.is_empty()
    }
    /// Forget every source added after the first `len`.
    pub fn truncate(&mut self, len: usize) {
        self.files.truncate(len);
    }
    pub fn get(&self, id: SourceId) -> Option<&SourceFile> {
        self.files.get(id.0 as usize)
    }
    pub fn name(&self, id: SourceId) -> &str {
        self.get(id).map(|f| f.name.as_str()).unwrap_or("<unknown>")
    }
    pub fn text(&self, id: SourceId) -> &str {
        self.get(id).map(|f| f.text.as_str()).unwrap_or("")
    }
    pub fn iter(&self) -> impl Iterator<Item = (SourceId, &SourceFile)> {
        self.files
            .iter()
            .enumerate()
            .map(|(i, f)| (SourceId(i as u32), f))
    }
    /// Clamp a span into `id`'s text and onto char boundaries (for spans that came from
    /// outside, e.g. an external plan's `span` field).
    pub fn clamp(&self, id: SourceId, span: &Span) -> Span {
        let text = self.text(id);
        let mut s = span.start.min(text.len());
        let mut e = span.end.min(text.len()).max(s);
        while s > 0 && !text.is_char_boundary(s) {
            s -= 1;
        }
        while e < text.len() && !text.is_char_boundary(e) {
            e += 1;
        }
        s..e
    }
    /// 0-based (line, column in bytes) of a byte offset.
    pub fn line_col(&self, id: SourceId, offset: usize) -> (usize, usize) {
        let text = self.text(id);
        let offset = offset.min(text.len());
        let before = &text[..offset];
        let line = before.matches('\n').count();
        let col = offset - before.rfind('\n').map(|i| i + 1).unwrap_or(0);
        (line, col)
    }
}
