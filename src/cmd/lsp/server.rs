//! The server proper: the document store, the request handlers, and the conversion of
//! the analysis library's answers (`nsvla_ide`: byte offsets, spans, its own result types)
//! to LSP types (UTF-16 positions, URIs, Markdown contents). Transport-free:
//! [`Server::handle`] takes one message and returns the messages to send, and
//! [`Server::flush_due`] the diagnostics of documents whose re-check is due, so tests drive
//! it without a process.
//!
//! Re-checks: opening a document checks it at once; an edit only records the new text and
//! schedules a check [`Server::debounce`] later (a later edit pushes it back), so typing
//! does not re-run every plan check and test on each keystroke; a request about a document
//! whose check is pending checks it first. When a file that open documents import is saved
//! in the editor (`didSave`) or changes on disk (`workspace/didChangeWatchedFiles`,
//! registered with the client when it supports dynamic registration), those documents are
//! checked again.

use lsp_server::{ErrorCode, Message, Notification, Request, RequestId, Response};
use lsp_types::notification::Notification as _;
use lsp_types::request::Request as _;
use lsp_types::{
    CodeActionKind, CodeActionOrCommand, CodeActionParams, CompletionItem, CompletionItemKind,
    CompletionParams, CompletionResponse, DiagnosticRelatedInformation, DiagnosticSeverity,
    DidChangeTextDocumentParams, DidChangeWatchedFilesParams, DidCloseTextDocumentParams,
    DidOpenTextDocumentParams, DidSaveTextDocumentParams, DocumentFormattingParams, DocumentSymbol,
    DocumentSymbolParams, DocumentSymbolResponse, Documentation, FoldingRange, FoldingRangeKind,
    FoldingRangeParams, GotoDefinitionParams, GotoDefinitionResponse, Hover, HoverContents,
    HoverParams, Location, MarkupContent, MarkupKind, NumberOrString, Position,
    PrepareRenameResponse, PublishDiagnosticsParams, Range, ReferenceParams, RenameParams,
    SemanticToken, SemanticTokenModifier, SemanticTokenType, SemanticTokens, SemanticTokensParams,
    SemanticTokensResult, SymbolKind, TextDocumentContentChangeEvent, TextDocumentPositionParams,
    TextEdit, Uri, WorkspaceEdit,
};
use nsvla_compiler::diag::{Diagnostic, Severity, SourceId};
use nsvla_compiler::nsv::fmt;
use nsvla_compiler::stdlib;
use nsvla_ide::{
    Analysis, CompletionKind, Definition, FoldKind, HighlightClass, LineCol, LineIndex,
    OutlineItem, OutlineKind,
};
use std::collections::{BTreeMap, BTreeSet};
use std::path::{Path, PathBuf};
use std::str::FromStr;
use std::time::{Duration, Instant};

/// How long after the last edit a document is checked again.
pub const DEBOUNCE: Duration = Duration::from_millis(200);

/// An open document: its current text, and the analysis of the text it had when it was
/// last checked.
pub struct Document {
    pub version: i32,
    text: String,
    pub analysis: Analysis,
    /// `analysis` is of an older text; a check is scheduled.
    stale: bool,
}

/// The server state: open documents by URI, the pending re-checks, and where stdlib's
/// files were written so that go-to-definition can open them.
pub struct Server {
    pub docs: BTreeMap<String, Document>,
    /// `stdlib/FILE` -> `file://` URI of a copy in the cache directory (absent when the
    /// copy could not be written: definitions into stdlib are then not offered).
    stdlib_uris: BTreeMap<SourceId, Uri>,
    /// Documents with an edit not yet checked, and when their check is due.
    pending: BTreeMap<String, Instant>,
    /// The delay between the last edit and the re-check ([`DEBOUNCE`]; zero: at once).
    pub debounce: Duration,
    /// Checks run so far (each is a parse, lowering, plan checks and test runs).
    pub checks: usize,
    /// The client registers file watchers for us (`workspace/didChangeWatchedFiles` with
    /// dynamic registration).
    watch_files: bool,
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
            pending: BTreeMap::new(),
            debounce: DEBOUNCE,
            checks: 0,
            watch_files: false,
        }
    }

    /// What the client said it can do (the `capabilities` of `initialize`).
    pub fn set_client_capabilities(&mut self, caps: &serde_json::Value) {
        self.watch_files = caps["workspace"]["didChangeWatchedFiles"]["dynamicRegistration"]
            == serde_json::Value::Bool(true);
    }

    /// Handle one message; returns what to send back (responses, notifications, and
    /// requests to the client).
    pub fn handle(&mut self, msg: Message) -> Vec<Message> {
        match msg {
            Message::Request(req) => {
                // A request about a document with a pending check sees the current text.
                let uri = req.params["textDocument"]["uri"]
                    .as_str()
                    .map(str::to_string);
                let mut out = match uri {
                    Some(u) if self.pending.contains_key(&u) => self.check_now(&u),
                    _ => Vec::new(),
                };
                out.insert(0, Message::Response(self.request(req)));
                out
            }
            Message::Notification(n) => self.notification(n),
            Message::Response(_) => Vec::new(),
        }
    }

    /// When the next pending check is due, if any.
    pub fn next_deadline(&self) -> Option<Instant> {
        self.pending.values().min().copied()
    }

    /// Run the checks due at `now` and return their diagnostics.
    pub fn flush_due(&mut self, now: Instant) -> Vec<Message> {
        let due: Vec<String> = self
            .pending
            .iter()
            .filter(|(_, t)| **t <= now)
            .map(|(u, _)| u.clone())
            .collect();
        due.iter().flat_map(|u| self.check_now(u)).collect()
    }

    /// Check `uri` now (whatever is pending for it) and publish its diagnostics.
    fn check_now(&mut self, uri: &str) -> Vec<Message> {
        self.pending.remove(uri);
        let Some(doc) = self.docs.get_mut(uri) else {
            return Vec::new();
        };
        doc.analysis = Analysis::with_dir(&doc.text, dir_of(uri).as_deref());
        doc.stale = false;
        self.checks += 1;
        match Uri::from_str(uri) {
            Ok(u) => self.publish(&u),
            Err(_) => Vec::new(),
        }
    }

    fn notification(&mut self, n: Notification) -> Vec<Message> {
        use lsp_types::notification::{
            DidChangeTextDocument, DidChangeWatchedFiles, DidCloseTextDocument,
            DidOpenTextDocument, DidSaveTextDocument, Initialized,
        };
        match n.method.as_str() {
            Initialized::METHOD => self.register_watchers(),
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
                self.flush_due(Instant::now())
            }
            DidSaveTextDocument::METHOD => {
                let Ok(p) = serde_json::from_value::<DidSaveTextDocumentParams>(n.params) else {
                    return vec![];
                };
                let changed: Vec<PathBuf> = uri_to_path(&p.text_document.uri).into_iter().collect();
                self.recheck_dependents(&changed)
            }
            DidChangeWatchedFiles::METHOD => {
                let Ok(p) = serde_json::from_value::<DidChangeWatchedFilesParams>(n.params) else {
                    return vec![];
                };
                let changed: Vec<PathBuf> = p
                    .changes
                    .iter()
                    .filter_map(|c| uri_to_path(&c.uri))
                    .collect();
                self.recheck_dependents(&changed)
            }
            DidCloseTextDocument::METHOD => {
                let Ok(p) = serde_json::from_value::<DidCloseTextDocumentParams>(n.params) else {
                    return vec![];
                };
                self.docs.remove(p.text_document.uri.as_str());
                self.pending.remove(p.text_document.uri.as_str());
                vec![publish(p.text_document.uri, Vec::new(), None)]
            }
            _ => vec![],
        }
    }

    /// Ask the client to watch `.nsv` and `.bddl` files (what documents import), when it
    /// can register watchers for us.
    fn register_watchers(&self) -> Vec<Message> {
        if !self.watch_files {
            return Vec::new();
        }
        use lsp_types::request::RegisterCapability;
        let watchers: Vec<_> = ["**/*.nsv", "**/*.bddl"]
            .iter()
            .map(|g| serde_json::json!({ "globPattern": g }))
            .collect();
        let params = lsp_types::RegistrationParams {
            registrations: vec![lsp_types::Registration {
                id: "nsvlac-imports".into(),
                method: lsp_types::notification::DidChangeWatchedFiles::METHOD.into(),
                register_options: Some(serde_json::json!({ "watchers": watchers })),
            }],
        };
        vec![Message::Request(Request::new(
            RequestId::from("nsvlac/register-watchers".to_string()),
            RegisterCapability::METHOD.into(),
            params,
        ))]
    }

    /// The files (normalised paths) document `uri` imports.
    pub fn imports_of(&self, uri: &str) -> BTreeSet<PathBuf> {
        let (Some(doc), Some(dir)) = (self.docs.get(uri), dir_of(uri)) else {
            return BTreeSet::new();
        };
        doc.analysis
            .module()
            .imports
            .iter()
            .map(|i| normalise(&dir.join(&i.path)))
            .collect()
    }

    /// Check again, now, every open document that imports one of `changed`.
    pub fn recheck_dependents(&mut self, changed: &[PathBuf]) -> Vec<Message> {
        let changed: BTreeSet<PathBuf> = changed.iter().map(|p| normalise(p)).collect();
        let dependents: Vec<String> = self
            .docs
            .keys()
            .filter(|u| !self.imports_of(u).is_disjoint(&changed))
            .cloned()
            .collect();
        dependents.iter().flat_map(|u| self.check_now(u)).collect()
    }

    /// Open (or replace) a document and check it.
    pub fn open(&mut self, uri: &str, version: i32, text: &str) {
        self.pending.remove(uri);
        self.checks += 1;
        self.docs.insert(
            uri.to_string(),
            Document {
                version,
                text: text.to_string(),
                analysis: Analysis::with_dir(text, dir_of(uri).as_deref()),
                stale: false,
            },
        );
    }

    /// Apply content changes in order (a change without a range replaces the text) and
    /// schedule the document's check. False if the document is not open.
    pub fn change(
        &mut self,
        uri: &str,
        version: i32,
        changes: &[TextDocumentContentChangeEvent],
    ) -> bool {
        let Some(doc) = self.docs.get_mut(uri) else {
            return false;
        };
        for c in changes {
            match c.range {
                None => doc.text = c.text.clone(),
                Some(r) => {
                    let ix = LineIndex::new(&doc.text);
                    let s = ix.offset(&doc.text, from_lsp(r.start));
                    let e = ix.offset(&doc.text, from_lsp(r.end)).max(s);
                    doc.text.replace_range(s..e, &c.text);
                }
            }
        }
        doc.version = version;
        doc.stale = true;
        self.pending
            .insert(uri.to_string(), Instant::now() + self.debounce);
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
        use lsp_types::request::{
            CodeActionRequest, Completion, DocumentSymbolRequest, FoldingRangeRequest, Formatting,
            GotoDefinition, HoverRequest, PrepareRenameRequest, References, Rename,
            SemanticTokensFullRequest,
        };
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
            CodeActionRequest::METHOD => {
                parse::<CodeActionParams>(&req).map(|p| to_value(self.code_actions(&p)))
            }
            References::METHOD => parse::<ReferenceParams>(&req).map(|p| {
                let tp = p.text_document_position;
                let decl = p.context.include_declaration;
                to_value(self.references(&tp.text_document.uri, tp.position, decl))
            }),
            PrepareRenameRequest::METHOD => parse::<TextDocumentPositionParams>(&req)
                .and_then(|p| self.prepare_rename(&p.text_document.uri, p.position))
                .map(to_value),
            Rename::METHOD => parse::<RenameParams>(&req)
                .and_then(|p| {
                    let tp = p.text_document_position;
                    self.rename(&tp.text_document.uri, tp.position, &p.new_name)
                })
                .map(to_value),
            DocumentSymbolRequest::METHOD => parse::<DocumentSymbolParams>(&req)
                .map(|p| to_value(self.document_symbols(&p.text_document.uri))),
            SemanticTokensFullRequest::METHOD => parse::<SemanticTokensParams>(&req)
                .map(|p| to_value(self.semantic_tokens(&p.text_document.uri))),
            FoldingRangeRequest::METHOD => parse::<FoldingRangeParams>(&req)
                .map(|p| to_value(self.folding_ranges(&p.text_document.uri))),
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

    /// The analysis of an open document.
    fn analysis(&self, uri: &Uri) -> Option<&Analysis> {
        self.docs.get(uri.as_str()).map(|d| &d.analysis)
    }

    /// One quick fix per machine-applicable fix of a diagnostic in the range.
    pub fn code_actions(&self, p: &CodeActionParams) -> Option<Vec<CodeActionOrCommand>> {
        let uri = &p.text_document.uri;
        let a = self.analysis(uri)?;
        if let Some(only) = &p.context.only {
            if !only
                .iter()
                .any(|k| CodeActionKind::QUICKFIX.as_str().starts_with(k.as_str()))
            {
                return Some(Vec::new());
            }
        }
        let range = offset_of(a, p.range.start)..offset_of(a, p.range.end);
        let actions = a
            .code_actions(range)
            .into_iter()
            .map(|c| {
                let d = self.to_lsp(uri, a, &a.diagnostics()[c.diagnostic]);
                CodeActionOrCommand::CodeAction(lsp_types::CodeAction {
                    title: c.title,
                    kind: Some(CodeActionKind::QUICKFIX),
                    diagnostics: Some(vec![d]),
                    edit: Some(workspace_edit(uri, a, &c.edits)),
                    is_preferred: Some(c.preferred),
                    ..Default::default()
                })
            })
            .collect();
        Some(actions)
    }

    pub fn references(&self, uri: &Uri, pos: Position, declaration: bool) -> Option<Vec<Location>> {
        let a = self.analysis(uri)?;
        let r = a.references(offset_of(a, pos))?;
        Some(
            r.occurrences
                .iter()
                .filter(|o| declaration || !o.declaration)
                .map(|o| Location {
                    uri: uri.clone(),
                    range: range_of(a, &o.span),
                })
                .collect(),
        )
    }

    pub fn prepare_rename(
        &self,
        uri: &Uri,
        pos: Position,
    ) -> Result<Option<PrepareRenameResponse>, (ErrorCode, String)> {
        let Some(a) = self.analysis(uri) else {
            return Ok(None);
        };
        match a.prepare_rename(offset_of(a, pos)) {
            Ok(span) => Ok(Some(PrepareRenameResponse::Range(range_of(a, &span)))),
            Err(e) => Err((ErrorCode::RequestFailed, e.to_string())),
        }
    }

    pub fn rename(
        &self,
        uri: &Uri,
        pos: Position,
        new_name: &str,
    ) -> Result<Option<WorkspaceEdit>, (ErrorCode, String)> {
        let Some(a) = self.analysis(uri) else {
            return Ok(None);
        };
        match a.rename(offset_of(a, pos), new_name) {
            Ok(edits) => Ok(Some(workspace_edit(uri, a, &edits))),
            Err(e) => Err((ErrorCode::RequestFailed, e.to_string())),
        }
    }

    pub fn document_symbols(&self, uri: &Uri) -> Option<DocumentSymbolResponse> {
        let a = self.analysis(uri)?;
        #[allow(deprecated)] // `deprecated` is a required field of the struct
        fn convert(a: &Analysis, i: &OutlineItem) -> DocumentSymbol {
            DocumentSymbol {
                name: i.name.clone(),
                detail: i.detail.clone(),
                kind: match i.kind {
                    OutlineKind::Scene => SymbolKind::NAMESPACE,
                    OutlineKind::Import => SymbolKind::MODULE,
                    OutlineKind::Fixture => SymbolKind::STRUCT,
                    OutlineKind::Object => SymbolKind::OBJECT,
                    OutlineKind::Region => SymbolKind::FIELD,
                    OutlineKind::Plan => SymbolKind::FUNCTION,
                    OutlineKind::Test => SymbolKind::EVENT,
                    OutlineKind::Type => SymbolKind::INTERFACE,
                    OutlineKind::Predicate => SymbolKind::FUNCTION,
                    OutlineKind::Primitive => SymbolKind::METHOD,
                    OutlineKind::Category => SymbolKind::CLASS,
                    OutlineKind::WordClass => SymbolKind::ENUM,
                },
                tags: None,
                deprecated: None,
                range: range_of(a, &i.span),
                selection_range: range_of(a, &i.name_span),
                children: if i.children.is_empty() {
                    None
                } else {
                    Some(i.children.iter().map(|c| convert(a, c)).collect())
                },
            }
        }
        Some(DocumentSymbolResponse::Nested(
            a.outline().iter().map(|i| convert(a, i)).collect(),
        ))
    }

    /// The document's highlights, delta-encoded in UTF-16 units with [`semantic_legend`].
    pub fn semantic_tokens(&self, uri: &Uri) -> Option<SemanticTokensResult> {
        let a = self.analysis(uri)?;
        let mut data = Vec::new();
        let (mut line, mut col) = (0u32, 0u32);
        for h in a.highlights() {
            let start = a.line_index().position(a.text(), h.span.start);
            let length: usize = a.text()[h.span.clone()].chars().map(char::len_utf16).sum();
            let (token_type, mut modifiers) = token_type(h.class);
            if h.declaration {
                modifiers |= MOD_DECLARATION;
            }
            if h.stdlib {
                modifiers |= MOD_DEFAULT_LIBRARY;
            }
            data.push(SemanticToken {
                delta_line: start.line - line,
                delta_start: if start.line == line {
                    start.col - col
                } else {
                    start.col
                },
                length: length as u32,
                token_type,
                token_modifiers_bitset: modifiers,
            });
            (line, col) = (start.line, start.col);
        }
        Some(SemanticTokensResult::Tokens(SemanticTokens {
            result_id: None,
            data,
        }))
    }

    /// Folds by line. A block's fold ends on the line before its `}` (clients that fold
    /// whole lines would hide the brace otherwise, as rust-analyzer does for them).
    pub fn folding_ranges(&self, uri: &Uri) -> Option<Vec<FoldingRange>> {
        let a = self.analysis(uri)?;
        let line = |o: usize| a.line_index().position(a.text(), o).line;
        let folds = a
            .folding_ranges()
            .into_iter()
            .filter_map(|f| {
                let start_line = line(f.span.start);
                let mut end_line = line(f.span.end);
                let kind = match f.kind {
                    FoldKind::Block => {
                        if a.text()[..f.span.end].ends_with('}') {
                            end_line = end_line.saturating_sub(1);
                        }
                        FoldingRangeKind::Region
                    }
                    FoldKind::Comment => FoldingRangeKind::Comment,
                };
                (end_line > start_line).then_some(FoldingRange {
                    start_line,
                    end_line,
                    kind: Some(kind),
                    ..Default::default()
                })
            })
            .collect();
        Some(folds)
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

/// The server's capabilities: exactly what [`Server::handle`] answers. UTF-16 positions;
/// incremental sync (range changes are applied in order); open, close and save
/// notifications (save: to re-check the documents that import the saved file).
pub fn capabilities() -> lsp_types::ServerCapabilities {
    use lsp_types::*;
    ServerCapabilities {
        position_encoding: Some(PositionEncodingKind::UTF16),
        text_document_sync: Some(TextDocumentSyncCapability::Options(
            TextDocumentSyncOptions {
                open_close: Some(true),
                change: Some(TextDocumentSyncKind::INCREMENTAL),
                save: Some(TextDocumentSyncSaveOptions::SaveOptions(SaveOptions {
                    include_text: Some(false),
                })),
                ..Default::default()
            },
        )),
        hover_provider: Some(HoverProviderCapability::Simple(true)),
        definition_provider: Some(OneOf::Left(true)),
        completion_provider: Some(CompletionOptions {
            trigger_characters: Some(vec![" ".into(), ":".into()]),
            ..Default::default()
        }),
        document_formatting_provider: Some(OneOf::Left(true)),
        code_action_provider: Some(CodeActionProviderCapability::Options(CodeActionOptions {
            code_action_kinds: Some(vec![CodeActionKind::QUICKFIX]),
            ..Default::default()
        })),
        references_provider: Some(OneOf::Left(true)),
        rename_provider: Some(OneOf::Right(RenameOptions {
            prepare_provider: Some(true),
            work_done_progress_options: Default::default(),
        })),
        document_symbol_provider: Some(OneOf::Left(true)),
        semantic_tokens_provider: Some(SemanticTokensServerCapabilities::SemanticTokensOptions(
            SemanticTokensOptions {
                legend: semantic_legend(),
                full: Some(SemanticTokensFullOptions::Bool(true)),
                range: None,
                ..Default::default()
            },
        )),
        folding_range_provider: Some(FoldingRangeProviderCapability::Simple(true)),
        ..Default::default()
    }
}

/// The LSP token type of each highlight class, in [`HighlightClass::ALL`] order (several
/// classes share a type), and the modifier a doc comment carries.
const TOKEN_TYPES: [(HighlightClass, SemanticTokenType); 17] = [
    (HighlightClass::Keyword, SemanticTokenType::KEYWORD),
    (HighlightClass::Comment, SemanticTokenType::COMMENT),
    (HighlightClass::DocComment, SemanticTokenType::COMMENT),
    (HighlightClass::String, SemanticTokenType::STRING),
    (HighlightClass::Number, SemanticTokenType::NUMBER),
    (HighlightClass::Type, SemanticTokenType::TYPE),
    (HighlightClass::Predicate, SemanticTokenType::FUNCTION),
    (HighlightClass::Primitive, SemanticTokenType::METHOD),
    (HighlightClass::Parameter, SemanticTokenType::PARAMETER),
    (HighlightClass::Category, SemanticTokenType::CLASS),
    (HighlightClass::WordClass, SemanticTokenType::ENUM),
    (HighlightClass::KeywordValue, SemanticTokenType::ENUM_MEMBER),
    (HighlightClass::Code, SemanticTokenType::ENUM_MEMBER),
    (HighlightClass::Scene, SemanticTokenType::NAMESPACE),
    (HighlightClass::Entity, SemanticTokenType::VARIABLE),
    (HighlightClass::Region, SemanticTokenType::PROPERTY),
    (HighlightClass::Plan, SemanticTokenType::FUNCTION),
];

const MOD_DECLARATION: u32 = 1;
const MOD_DEFAULT_LIBRARY: u32 = 2;
const MOD_DOCUMENTATION: u32 = 4;

/// The token types (each once, in first-use order) and modifiers the server uses.
pub fn semantic_legend() -> lsp_types::SemanticTokensLegend {
    let mut token_types: Vec<SemanticTokenType> = Vec::new();
    for (_, t) in &TOKEN_TYPES {
        if !token_types.contains(t) {
            token_types.push(t.clone());
        }
    }
    lsp_types::SemanticTokensLegend {
        token_types,
        token_modifiers: vec![
            SemanticTokenModifier::DECLARATION,
            SemanticTokenModifier::DEFAULT_LIBRARY,
            SemanticTokenModifier::DOCUMENTATION,
        ],
    }
}

/// The legend index of a class's token type, and the modifiers the class implies.
fn token_type(class: HighlightClass) -> (u32, u32) {
    let legend = semantic_legend().token_types;
    let ty = TOKEN_TYPES
        .iter()
        .find(|(c, _)| *c == class)
        .and_then(|(_, t)| legend.iter().position(|l| l == t))
        .unwrap_or(0);
    let modifiers = if class == HighlightClass::DocComment {
        MOD_DOCUMENTATION
    } else {
        0
    };
    (ty as u32, modifiers)
}

/// Edits of one document as a workspace edit.
fn workspace_edit(uri: &Uri, a: &Analysis, edits: &[nsvla_ide::Edit]) -> WorkspaceEdit {
    let edits = edits
        .iter()
        .map(|e| TextEdit {
            range: range_of(a, &e.span),
            new_text: e.text.clone(),
        })
        .collect();
    WorkspaceEdit {
        changes: Some(std::iter::once((uri.clone(), edits)).collect()),
        ..Default::default()
    }
}

/// A path made absolute and canonical where it exists; otherwise with `.` and `..`
/// resolved by hand (a deleted file is still compared by its path).
fn normalise(p: &Path) -> PathBuf {
    if let Ok(c) = std::fs::canonicalize(p) {
        return c;
    }
    let mut out = PathBuf::new();
    for c in p.components() {
        match c {
            std::path::Component::ParentDir => {
                out.pop();
            }
            std::path::Component::CurDir => {}
            c => out.push(c),
        }
    }
    out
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
        s.debounce = Duration::ZERO;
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
        assert_eq!(s.docs["u"].text, "type Béx: Thing\n");
        assert!(!s.change("not-open", 2, &changes));
    }

    fn did_change(uri: &str, version: i32, text: &str) -> Message {
        Message::Notification(Notification::new(
            "textDocument/didChange".into(),
            serde_json::json!({"textDocument": {"uri": uri, "version": version},
                               "contentChanges": [{"text": text}]}),
        ))
    }

    fn published(out: &[Message]) -> Vec<(String, Option<i32>, usize)> {
        out.iter()
            .filter_map(|m| match m {
                Message::Notification(n) if n.method == "textDocument/publishDiagnostics" => {
                    let p: PublishDiagnosticsParams =
                        serde_json::from_value(n.params.clone()).ok()?;
                    Some((p.uri.as_str().to_string(), p.version, p.diagnostics.len()))
                }
                _ => None,
            })
            .collect()
    }

    #[test]
    fn edits_in_quick_succession_are_checked_once_when_typing_pauses() {
        let mut s = Server::new(None);
        s.debounce = Duration::from_secs(3600);
        s.open("file:///d.nsv", 1, "type A: Thing\n");
        assert_eq!(s.checks, 1);
        for (v, text) in [
            (2, "type A: Thin\n"),
            (3, "type A: Thi\n"),
            (4, "type A: Thingg\n"),
        ] {
            assert!(published(&s.handle(did_change("file:///d.nsv", v, text))).is_empty());
        }
        assert_eq!(s.checks, 1, "no check while the edits come");
        assert!(s.flush_due(Instant::now()).is_empty(), "not due yet");
        let out = s.flush_due(Instant::now() + Duration::from_secs(7200));
        assert_eq!(published(&out), [("file:///d.nsv".to_string(), Some(4), 1)]);
        assert_eq!(s.checks, 2);
        assert!(s.next_deadline().is_none());
    }

    #[test]
    fn a_request_about_an_edited_document_sees_its_current_text() {
        let mut s = Server::new(None);
        s.debounce = Duration::from_secs(3600);
        s.open("file:///d.nsv", 1, "type A: Thing\n");
        s.handle(did_change("file:///d.nsv", 2, "type A: Thign\n"));
        let req = Request::new(
            RequestId::from(7),
            "textDocument/codeAction".into(),
            serde_json::json!({"textDocument": {"uri": "file:///d.nsv"},
                "range": {"start": {"line": 0, "character": 9}, "end": {"line": 0, "character": 9}},
                "context": {"diagnostics": []}}),
        );
        let out = s.handle(Message::Request(req));
        let Message::Response(r) = &out[0] else {
            panic!("{out:?}")
        };
        let actions = r.response_result.as_ref().unwrap().as_array().unwrap();
        assert_eq!(actions.len(), 1, "{actions:?}");
        assert_eq!(actions[0]["title"], "did you mean: `Thing`");
        assert_eq!(actions[0]["isPreferred"], true);
        assert_eq!(actions[0]["kind"], "quickfix");
        assert_eq!(published(&out), [("file:///d.nsv".to_string(), Some(2), 1)]);
        assert!(s.next_deadline().is_none());
    }

    #[test]
    fn documents_importing_a_saved_file_are_checked_again() {
        let dir = std::env::temp_dir().join(format!("nsvlac-srv-deps-{}", std::process::id()));
        std::fs::create_dir_all(&dir).unwrap();
        let bddl = std::path::Path::new(env!("CARGO_MANIFEST_DIR"))
            .join("tests/libero/libero_goal/put_the_bowl_on_the_stove.bddl");
        let task = dir.join("task.bddl");
        std::fs::write(&task, "(define (problem broken)").unwrap();
        let doc = path_to_uri(&dir.join("plans.nsv")).unwrap();
        let other = path_to_uri(&dir.join("other.nsv")).unwrap();
        let mut s = Server::new(None);
        s.open(doc.as_str(), 1, "scene t = \"task.bddl\"\n");
        s.open(other.as_str(), 1, "type A: Thing\n");
        let before = s.docs[doc.as_str()].analysis.diagnostics().len();
        assert!(before > 0, "the broken import is reported");
        std::fs::copy(&bddl, &task).unwrap();
        let saved = Message::Notification(Notification::new(
            "textDocument/didSave".into(),
            serde_json::json!({"textDocument": {"uri": path_to_uri(&task).unwrap().as_str()}}),
        ));
        let out = s.handle(saved);
        // What a fresh check of the importer finds now (the task file's own warnings).
        let fresh = Analysis::with_dir("scene t = \"task.bddl\"\n", Some(&dir));
        assert!(fresh.diagnostics().iter().all(|d| !d.is_error()));
        assert!(fresh.diagnostics().len() < before);
        assert_eq!(
            published(&out),
            [(doc.as_str().to_string(), Some(1), fresh.diagnostics().len())],
            "only the importer"
        );
        // A change on disk reported by the client's file watcher does the same.
        std::fs::write(&task, "(define (problem broken)").unwrap();
        let watched = Message::Notification(Notification::new(
            "workspace/didChangeWatchedFiles".into(),
            serde_json::json!({"changes": [{"uri": path_to_uri(&task).unwrap().as_str(), "type": 2}]}),
        ));
        let out = s.handle(watched);
        assert_eq!(published(&out).len(), 1);
        assert!(published(&out)[0].2 > 0);
        let _ = std::fs::remove_dir_all(&dir);
    }

    #[test]
    fn file_watchers_are_registered_only_with_clients_that_can() {
        let initialized = || {
            Message::Notification(Notification::new(
                "initialized".into(),
                serde_json::json!({}),
            ))
        };
        let mut s = Server::new(None);
        assert!(s.handle(initialized()).is_empty());
        s.set_client_capabilities(&serde_json::json!({"workspace": {"didChangeWatchedFiles": {"dynamicRegistration": true}}}));
        let out = s.handle(initialized());
        let Message::Request(r) = &out[0] else {
            panic!("{out:?}")
        };
        assert_eq!(r.method, "client/registerCapability");
        assert_eq!(
            r.params["registrations"][0]["method"],
            "workspace/didChangeWatchedFiles"
        );
    }

    #[test]
    fn semantic_tokens_are_delta_encoded_in_utf16_units() {
        let mut s = Server::new(None);
        s.open(
            "file:///d.nsv",
            1,
            "category c: Graspable {\n  noun \"😀\", \"x\"\n}\n",
        );
        let Some(SemanticTokensResult::Tokens(t)) = s.semantic_tokens(&uri("file:///d.nsv")) else {
            panic!()
        };
        let legend = semantic_legend().token_types;
        let rows: Vec<(u32, u32, u32, &str)> = t
            .data
            .iter()
            .map(|d| {
                (
                    d.delta_line,
                    d.delta_start,
                    d.length,
                    legend[d.token_type as usize].as_str(),
                )
            })
            .collect();
        assert_eq!(
            rows,
            [
                (0, 0, 8, "keyword"),
                (0, 9, 1, "class"),
                (0, 3, 9, "type"),
                (1, 2, 4, "keyword"),
                (0, 5, 4, "string"),
                (0, 6, 3, "string"),
            ]
        );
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
                let _ = s.flush_due(Instant::now() + Duration::from_secs(3600));
                let text = s.docs[u.as_str()].text.clone();
                prop_assert_eq!(s.docs[u.as_str()].analysis.text(), text.as_str());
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
                    let _ = s.references(&u, *pos, true);
                    let _ = s.prepare_rename(&u, *pos);
                    let _ = s.rename(&u, *pos, "renamed_name");
                    let p = CodeActionParams {
                        text_document: lsp_types::TextDocumentIdentifier { uri: u.clone() },
                        range: Range { start: *pos, end: *pos },
                        context: Default::default(),
                        work_done_progress_params: Default::default(),
                        partial_result_params: Default::default(),
                    };
                    let _ = s.code_actions(&p);
                }
                let _ = s.formatting(&u);
                let _ = s.document_symbols(&u);
                let _ = s.semantic_tokens(&u);
                let _ = s.folding_ranges(&u);
            }
        }
    }
}
