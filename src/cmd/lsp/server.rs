//! The server proper: the document store, the request handlers, and the conversion of
//! the analysis library's answers (`nsvla_ide`: byte offsets, spans, its own result types)
//! to LSP types (UTF-16 positions, URIs, Markdown contents). Transport-free:
//! [`Server::handle`] takes one message and returns the messages to send, so tests drive
//! it without a process.

use lsp_server::{ErrorCode, Message, Notification, Request, RequestId, Response};
use lsp_types::notification::Notification as _;
use lsp_types::request::Request as _;
use lsp_types::{
    CompletionItem, CompletionItemKind, CompletionParams, CompletionResponse,
    DiagnosticRelatedInformation, DiagnosticSeverity, DidChangeTextDocumentParams,
    DidCloseTextDocumentParams, DidOpenTextDocumentParams, DocumentFormattingParams, Documentation,
    GotoDefinitionParams, GotoDefinitionResponse, Hover, HoverContents, HoverParams, Location,
    MarkupContent, MarkupKind, NumberOrString, Position, PublishDiagnosticsParams, Range,
    TextDocumentContentChangeEvent, TextEdit, Uri,
};
use nsvla_compiler::diag::{Diagnostic, Severity, SourceId};
use nsvla_compiler::nsv::fmt;
use nsvla_compiler::stdlib;
use nsvla_ide::{Analysis, CompletionKind, Definition, LineCol, LineIndex};
use std::collections::BTreeMap;
use std::path::{Path, PathBuf};
use std::str::FromStr;

/// An open document.
pub struct Document {
    pub version: i32,
    pub analysis: Analysis,
}

impl Document {
    pub fn text(&self) -> &str {
        self.analysis.text()
    }
}

/// The server state: open documents by URI, and where stdlib's files were written so that
/// go-to-definition can open them.
pub struct Server {
    pub docs: BTreeMap<String, Document>,
    /// `stdlib/FILE` -> `file://` URI of a copy in the cache directory (absent when the
    /// copy could not be written: definitions into stdlib are then not offered).
    stdlib_uris: BTreeMap<SourceId, Uri>,
}

impl Server {
    /// `stdlib_dir`: where to materialise stdlib's files for go-to-definition (`None`:
    /// do not).
    pub fn new(stdlib_dir: Option<&Path>) -> Self {
        let mut stdlib_uris = BTreeMap::new();
        if let Some(dir) = stdlib_dir {
            if let Ok(paths) = materialise_stdlib(dir) {
                for (id, path) in paths {
                    if let Some(uri) = path_to_uri(&path) {
                        stdlib_uris.insert(id, uri);
                    }
                }
            }
        }
        Server {
            docs: BTreeMap::new(),
            stdlib_uris,
        }
    }

    /// Handle one message; returns what to send back (responses and notifications).
    pub fn handle(&mut self, msg: Message) -> Vec<Message> {
        match msg {
            Message::Request(req) => vec![Message::Response(self.request(req))],
            Message::Notification(n) => self.notification(n),
            Message::Response(_) => Vec::new(),
        }
    }

    fn notification(&mut self, n: Notification) -> Vec<Message> {
        use lsp_types::notification::{
            DidChangeTextDocument, DidCloseTextDocument, DidOpenTextDocument,
        };
        match n.method.as_str() {
            DidOpenTextDocument::METHOD => {
                let Ok(p) = serde_json::from_value::<DidOpenTextDocumentParams>(n.params) else {
                    return vec![];
                };
                let uri = p.text_document.uri;
                self.open(uri.as_str(), p.text_document.version, &p.text_document.text);
                self.publish(&uri)
            }
            DidChangeTextDocument::METHOD => {
                let Ok(p) = serde_json::from_value::<DidChangeTextDocumentParams>(n.params) else {
                    return vec![];
                };
                let uri = p.text_document.uri;
                if !self.change(uri.as_str(), p.text_document.version, &p.content_changes) {
                    return vec![];
                }
                self.publish(&uri)
            }
            DidCloseTextDocument::METHOD => {
                let Ok(p) = serde_json::from_value::<DidCloseTextDocumentParams>(n.params) else {
                    return vec![];
                };
                self.docs.remove(p.text_document.uri.as_str());
                vec![publish(p.text_document.uri, Vec::new(), None)]
            }
            _ => vec![],
        }
    }

    /// Open (or replace) a document.
    pub fn open(&mut self, uri: &str, version: i32, text: &str) {
        self.docs.insert(
            uri.to_string(),
            Document {
                version,
                analysis: Analysis::with_dir(text, dir_of(uri).as_deref()),
            },
        );
    }

    /// Apply content changes in order (a change without a range replaces the text). False
    /// if the document is not open.
    pub fn change(
        &mut self,
        uri: &str,
        version: i32,
        changes: &[TextDocumentContentChangeEvent],
    ) -> bool {
        let Some(doc) = self.docs.get(uri) else {
            return false;
        };
        let mut text = doc.text().to_string();
        for c in changes {
            match c.range {
                None => text = c.text.clone(),
                Some(r) => {
                    let ix = LineIndex::new(&text);
                    let s = ix.offset(&text, from_lsp(r.start));
                    let e = ix.offset(&text, from_lsp(r.end)).max(s);
                    text.replace_range(s..e, &c.text);
                }
            }
        }
        self.docs.insert(
            uri.to_string(),
            Document {
                version,
                analysis: Analysis::with_dir(&text, dir_of(uri).as_deref()),
            },
        );
        true
    }

    fn publish(&self, uri: &Uri) -> Vec<Message> {
        let Some(doc) = self.docs.get(uri.as_str()) else {
            return vec![];
        };
        let diags = doc
            .analysis
            .diagnostics()
            .iter()
            .map(|d| self.to_lsp(uri, &doc.analysis, d))
            .collect();
        vec![publish(uri.clone(), diags, Some(doc.version))]
    }

    /// An nsvla diagnostic as an LSP diagnostic of `uri`.
    pub fn to_lsp(&self, uri: &Uri, a: &Analysis, d: &Diagnostic) -> lsp_types::Diagnostic {
        let range = match &d.primary {
            Some(p) if p.source == a.source() => range_of(a, &p.span),
            _ => Range::default(),
        };
        let mut message = d.message.clone();
        if let Some(p) = d.primary.as_ref().filter(|p| !p.message.is_empty()) {
            message.push_str(&format!(" ({})", p.message));
        }
        for n in &d.notes {
            message.push_str(&format!("\nnote: {n}"));
        }
        if let Some(h) = &d.help {
            message.push_str(&format!("\nhelp: {h}"));
        }
        for f in &d.fixes {
            message.push_str(&format!("\nhelp: {}: `{}`", f.message, f.replacement));
        }
        let related: Vec<DiagnosticRelatedInformation> = d
            .secondary
            .iter()
            .filter_map(|l| {
                let loc = self.location(uri, a, l.source, &l.span)?;
                Some(DiagnosticRelatedInformation {
                    location: loc,
                    message: l.message.clone(),
                })
            })
            .collect();
        lsp_types::Diagnostic {
            range,
            severity: Some(match d.severity {
                Severity::Error => DiagnosticSeverity::ERROR,
                Severity::Warning => DiagnosticSeverity::WARNING,
                Severity::Note => DiagnosticSeverity::INFORMATION,
            }),
            code: Some(NumberOrString::String(d.code.as_str().to_string())),
            source: Some("nsvlac".into()),
            message,
            related_information: if related.is_empty() {
                None
            } else {
                Some(related)
            },
            ..Default::default()
        }
    }

    /// A location in this document or in a materialised stdlib file.
    fn location(
        &self,
        uri: &Uri,
        a: &Analysis,
        source: SourceId,
        span: &std::ops::Range<usize>,
    ) -> Option<Location> {
        if source == a.source() {
            return Some(Location {
                uri: uri.clone(),
                range: range_of(a, span),
            });
        }
        let target = self.stdlib_uris.get(&source)?;
        let text = a.sources().text(source);
        Some(Location {
            uri: target.clone(),
            range: range_in(&LineIndex::new(text), text, span),
        })
    }

    fn request(&mut self, req: Request) -> Response {
        use lsp_types::request::{Completion, Formatting, GotoDefinition, HoverRequest};
        let id = req.id.clone();
        let result = match req.method.as_str() {
            HoverRequest::METHOD => parse::<HoverParams>(&req).map(|p| {
                let tp = p.text_document_position_params;
                to_value(self.hover(&tp.text_document.uri, tp.position))
            }),
            GotoDefinition::METHOD => parse::<GotoDefinitionParams>(&req).map(|p| {
                let tp = p.text_document_position_params;
                to_value(self.definition(&tp.text_document.uri, tp.position))
            }),
            Completion::METHOD => parse::<CompletionParams>(&req).map(|p| {
                let tp = p.text_document_position;
                to_value(self.completion(&tp.text_document.uri, tp.position))
            }),
            Formatting::METHOD => parse::<DocumentFormattingParams>(&req)
                .map(|p| to_value(self.formatting(&p.text_document.uri))),
            _ => Err((
                ErrorCode::MethodNotFound,
                format!("unknown method {}", req.method),
            )),
        };
        match result {
            Ok(v) => Response::new_ok(id, v),
            Err((code, message)) => Response::new_err(id, code as i32, message),
        }
    }

    pub fn hover(&self, uri: &Uri, pos: Position) -> Option<Hover> {
        let a = &self.docs.get(uri.as_str())?.analysis;
        let h = a.hover(offset_of(a, pos))?;
        Some(Hover {
            contents: HoverContents::Markup(MarkupContent {
                kind: MarkupKind::Markdown,
                value: h.markdown,
            }),
            range: Some(range_of(a, &h.span)),
        })
    }

    pub fn definition(&self, uri: &Uri, pos: Position) -> Option<GotoDefinitionResponse> {
        let a = &self.docs.get(uri.as_str())?.analysis;
        let location = match a.definition(offset_of(a, pos))? {
            Definition::File(path) => {
                // The imported file itself, relative to the document.
                let base = uri_to_path(uri)?;
                let path = base.parent()?.join(path);
                let target = path_to_uri(&std::fs::canonicalize(path).ok()?)?;
                Location {
                    uri: target,
                    range: Range::default(),
                }
            }
            Definition::Decl { source, span } => self.location(uri, a, source, &span)?,
        };
        Some(GotoDefinitionResponse::Scalar(location))
    }

    pub fn completion(&self, uri: &Uri, pos: Position) -> Option<CompletionResponse> {
        let a = &self.docs.get(uri.as_str())?.analysis;
        let items = a
            .completions(offset_of(a, pos))
            .into_iter()
            .map(|c| CompletionItem {
                label: c.label,
                kind: Some(match c.kind {
                    CompletionKind::Keyword => CompletionItemKind::KEYWORD,
                    CompletionKind::Primitive => CompletionItemKind::FUNCTION,
                    CompletionKind::SceneObject => CompletionItemKind::VARIABLE,
                    CompletionKind::Type => CompletionItemKind::INTERFACE,
                    CompletionKind::Predicate => CompletionItemKind::FUNCTION,
                    CompletionKind::Category => CompletionItemKind::CLASS,
                }),
                detail: c.detail,
                documentation: c.doc.map(|d| {
                    Documentation::MarkupContent(MarkupContent {
                        kind: MarkupKind::Markdown,
                        value: d,
                    })
                }),
                ..Default::default()
            })
            .collect();
        Some(CompletionResponse::Array(items))
    }

    /// One edit replacing the whole text, or none if it is formatted; `None` when the
    /// document has syntax errors (they are already published).
    pub fn formatting(&self, uri: &Uri) -> Option<Vec<TextEdit>> {
        let a = &self.docs.get(uri.as_str())?.analysis;
        let formatted = fmt::format(a.text()).ok()?;
        if formatted == a.text() {
            return Some(Vec::new());
        }
        let range = Range {
            start: Position::default(),
            end: to_lsp(a.line_index().end(a.text())),
        };
        Some(vec![TextEdit {
            range,
            new_text: formatted,
        }])
    }
}

fn parse<P: serde::de::DeserializeOwned>(req: &Request) -> Result<P, (ErrorCode, String)> {
    serde_json::from_value(req.params.clone())
        .map_err(|e| (ErrorCode::InvalidParams, e.to_string()))
}

fn to_value<T: serde::Serialize>(v: T) -> serde_json::Value {
    serde_json::to_value(v).unwrap_or(serde_json::Value::Null)
}

fn publish(uri: Uri, diagnostics: Vec<lsp_types::Diagnostic>, version: Option<i32>) -> Message {
    use lsp_types::notification::PublishDiagnostics;
    let params = PublishDiagnosticsParams {
        uri,
        diagnostics,
        version,
    };
    Message::Notification(Notification::new(
        PublishDiagnostics::METHOD.to_string(),
        params,
    ))
}

fn to_lsp(p: LineCol) -> Position {
    Position::new(p.line, p.col)
}

fn from_lsp(p: Position) -> LineCol {
    LineCol::new(p.line, p.character)
}

/// The byte offset of an LSP position in a document.
fn offset_of(a: &Analysis, pos: Position) -> usize {
    a.line_index().offset(a.text(), from_lsp(pos))
}

/// An LSP range of a span of `text`.
fn range_in(ix: &LineIndex, text: &str, span: &std::ops::Range<usize>) -> Range {
    let (start, end) = ix.range(text, span);
    Range {
        start: to_lsp(start),
        end: to_lsp(end),
    }
}

/// An LSP range of a span of the document.
fn range_of(a: &Analysis, span: &std::ops::Range<usize>) -> Range {
    range_in(a.line_index(), a.text(), span)
}

/// Write stdlib's files under `dir/<hash of their content>/` (once; atomically) and
/// return their paths by source id.
fn materialise_stdlib(dir: &Path) -> std::io::Result<Vec<(SourceId, PathBuf)>> {
    let std = stdlib::get();
    // FNV-1a over the texts: a new stdlib gets a new directory, old copies stay valid.
    let h = nsvla_support::hash::fnv1a_parts(std.sources.iter().map(|(_, f)| f.text.as_bytes()));
    let dir = dir.join(format!("stdlib-{h:016x}"));
    std::fs::create_dir_all(&dir)?;
    let mut out = Vec::new();
    for m in &std.modules {
        let path = dir.join(m.file);
        let text = std.sources.text(m.source);
        if std::fs::read_to_string(&path).ok().as_deref() != Some(text) {
            nsvla_support::fs::write_atomic(&path, text.as_bytes())?;
        }
        out.push((m.source, std::fs::canonicalize(&path)?));
    }
    Ok(out)
}

/// `file://` URI of an absolute path (bytes outside the unreserved set percent-encoded).
pub fn path_to_uri(path: &Path) -> Option<Uri> {
    let s = path.to_str()?;
    if !s.starts_with('/') {
        return None;
    }
    let mut out = String::from("file://");
    for b in s.bytes() {
        if b.is_ascii_alphanumeric() || b"/-._~".contains(&b) {
            out.push(b as char);
        } else {
            out.push_str(&format!("%{b:02X}"));
        }
    }
    Uri::from_str(&out).ok()
}

/// The directory of a `file://` document (what its imports are relative to).
fn dir_of(uri: &str) -> Option<PathBuf> {
    let uri: Uri = uri.parse().ok()?;
    uri_to_path(&uri)?.parent().map(Path::to_path_buf)
}

/// The path of a `file://` URI.
pub fn uri_to_path(uri: &Uri) -> Option<PathBuf> {
    let rest = uri.as_str().strip_prefix("file://")?;
    let path = rest.find('/').map(|i| &rest[i..])?; // skip an authority such as `localhost`
    let bytes = path.as_bytes();
    let mut out = Vec::with_capacity(bytes.len());
    let mut i = 0;
    while i < bytes.len() {
        if bytes[i] == b'%' && i + 2 < bytes.len() {
            let hex = std::str::from_utf8(&bytes[i + 1..i + 3]).ok();
            if let Some(b) = hex.and_then(|h| u8::from_str_radix(h, 16).ok()) {
                out.push(b);
                i += 3;
                continue;
            }
        }
        out.push(bytes[i]);
        i += 1;
    }
    Some(PathBuf::from(String::from_utf8(out).ok()?))
}

/// The server's capabilities (UTF-16 positions, full text sync).
pub fn capabilities() -> lsp_types::ServerCapabilities {
    use lsp_types::*;
    ServerCapabilities {
        position_encoding: Some(PositionEncodingKind::UTF16),
        text_document_sync: Some(TextDocumentSyncCapability::Kind(TextDocumentSyncKind::FULL)),
        hover_provider: Some(HoverProviderCapability::Simple(true)),
        definition_provider: Some(OneOf::Left(true)),
        completion_provider: Some(CompletionOptions {
            trigger_characters: Some(vec![" ".into(), ":".into()]),
            ..Default::default()
        }),
        document_formatting_provider: Some(OneOf::Left(true)),
        ..Default::default()
    }
}

/// A response for a request whose handler panicked (the server keeps running).
pub fn internal_error(id: RequestId, what: &str) -> Response {
    Response::new_err(
        id,
        ErrorCode::InternalError as i32,
        format!("internal error in nsvlac lsp: {what}"),
    )
}

#[cfg(test)]
mod tests {
    use super::*;
    use proptest::prelude::*;

    fn uri(s: &str) -> Uri {
        Uri::from_str(s).unwrap()
    }

    #[test]
    fn uris_and_paths_round_trip() {
        let p = Path::new("/tmp/a b/é%.nsv");
        let u = path_to_uri(p).unwrap();
        assert_eq!(u.as_str(), "file:///tmp/a%20b/%C3%A9%25.nsv");
        assert_eq!(uri_to_path(&u).unwrap(), p);
        assert_eq!(
            uri_to_path(&uri("file://localhost/x/y.nsv")).unwrap(),
            Path::new("/x/y.nsv")
        );
        assert!(uri_to_path(&uri("untitled:Untitled-1")).is_none());
    }

    #[test]
    fn diagnostics_use_utf16_ranges() {
        let mut s = Server::new(None);
        // `😀` and `é` before the error on the same line: 4 + 2 bytes, 2 + 1 UTF-16 units.
        let text = "primitive p(o: Thing) {\n  pre Holding(o) hint \"😀é\" when o: Openabel\n}\n";
        s.open("file:///t.nsv", 1, text);
        let out = s.publish(&uri("file:///t.nsv"));
        let Message::Notification(n) = &out[0] else {
            panic!()
        };
        let p: PublishDiagnosticsParams = serde_json::from_value(n.params.clone()).unwrap();
        assert_eq!(p.diagnostics.len(), 1);
        let d = &p.diagnostics[0];
        assert_eq!(d.code, Some(NumberOrString::String("E0803".into())));
        assert_eq!(
            (
                d.range.start.line,
                d.range.start.character,
                d.range.end.character
            ),
            (1, 36, 44)
        );
        assert!(
            d.message.contains("did you mean: `Openable`"),
            "{}",
            d.message
        );
    }

    #[test]
    fn incremental_changes_apply_in_order() {
        let mut s = Server::new(None);
        s.open("u", 1, "type A\n");
        let r = |l1, c1, l2, c2| {
            Some(Range {
                start: Position::new(l1, c1),
                end: Position::new(l2, c2),
            })
        };
        let changes = [
            TextDocumentContentChangeEvent {
                range: r(0, 6, 0, 6),
                range_length: None,
                text: ": Thing".into(),
            },
            TextDocumentContentChangeEvent {
                range: r(0, 5, 0, 6),
                range_length: None,
                text: "Bé".into(),
            },
            TextDocumentContentChangeEvent {
                range: r(0, 7, 0, 7),
                range_length: None,
                text: "x".into(),
            },
        ];
        assert!(s.change("u", 2, &changes));
        assert_eq!(s.docs["u"].text(), "type Béx: Thing\n");
        assert!(!s.change("not-open", 2, &changes));
    }

    const VALID: &str = include_str!("../../../compiler/tests/nsv/spec_examples.nsv");

    fn position_strategy() -> impl Strategy<Value = Position> {
        (0u32..90, 0u32..140).prop_map(|(l, c)| Position::new(l, c))
    }

    proptest! {
        #![proptest_config(ProptestConfig { cases: 64, ..ProptestConfig::default() })]

        /// Random edits of a valid file, applied through the document store: nothing
        /// panics, every published range lies in the document, and every request answers.
        #[test]
        fn random_edits_never_crash(
            edits in proptest::collection::vec(
                (position_strategy(), position_strategy(),
                 proptest::sample::select(&["", "(", ")", "{", "}", "\"", "é😀", "pick ", "\n", ": ", ",", "scene x {", "//"][..])),
                1..12),
            probes in proptest::collection::vec(position_strategy(), 4),
        ) {
            let u = uri("file:///doc.nsv");
            let mut s = Server::new(None);
            s.open(u.as_str(), 0, VALID);
            for (i, (a, b, t)) in edits.iter().enumerate() {
                let (start, end) = if (a.line, a.character) <= (b.line, b.character) { (*a, *b) } else { (*b, *a) };
                let change = TextDocumentContentChangeEvent { range: Some(Range { start, end }), range_length: None, text: t.to_string() };
                prop_assert!(s.change(u.as_str(), i as i32 + 1, &[change]));
                let text = s.docs[u.as_str()].text().to_string();
                // Through `analyze` directly as well.
                let _ = nsvla_ide::analyze(&text);
                let lines = LineIndex::new(&text).line_count() as u32;
                for m in s.publish(&u) {
                    let Message::Notification(n) = m else { panic!() };
                    let p: PublishDiagnosticsParams = serde_json::from_value(n.params).unwrap();
                    for d in p.diagnostics {
                        prop_assert!(d.range.start <= d.range.end);
                        prop_assert!(d.range.end.line < lines);
                    }
                }
                for pos in &probes {
                    let _ = s.hover(&u, *pos);
                    let _ = s.definition(&u, *pos);
                    let _ = s.completion(&u, *pos);
                }
                let _ = s.formatting(&u);
            }
        }
    }
}
