//! `kcacc lsp`: a Language Server Protocol server over stdio (docs/editors.md), on
//! `lsp-server` + `lsp-types` (synchronous, one thread, as rust-analyzer's main loop).
//!
//! Diagnostics are the checker's and the schedule's (`kcac::plan::check_and_schedule_source`
//! on the buffer, what `kcacc check` runs; imports from disk), published per file after a quiet period (the debounce); hover, definition,
//! references, document symbols, completion, formatting (`kcac::fmt`) and code actions
//! answer from the buffer's syntax trees ([`symbols`]) and, when it checks clean, from the
//! compilation ([`index`], the one adapter to the checker's model). Every request is
//! answered — a handler that panics answers an error and the server goes on.
//!
//! Front doors: [`serve_stdio`] (the CLI) and [`serve`] (any `lsp_server::Connection`).
// stderr is the server's log (stdout carries the protocol): internal errors are reported there.
#![allow(clippy::print_stderr)]
// `lsp_types::Uri` hashes and compares by its text (its `Hash`/`Eq` impls); the parser's
// interior cells clippy sees never change that, so URIs are sound map keys.
#![allow(clippy::mutable_key_type)]

mod actions;
mod complete;
mod hover;
pub mod index;
mod symbols;
pub mod text;

use crate::check;
use crate::check::lexical_path as lexical;
use lsp_server::{Connection, ErrorCode, Message, Notification, Request, Response};
use lsp_types::notification::{self as notif, Notification as _};
use lsp_types::request::{self as req, Request as _};
use lsp_types::{
    CodeActionOrCommand, CodeActionProviderCapability, CompletionOptions,
    DiagnosticRelatedInformation, DiagnosticSeverity, DocumentSymbol, DocumentSymbolResponse,
    GotoDefinitionResponse, Hover, HoverContents, HoverProviderCapability, InitializeParams,
    Location, MarkupContent, MarkupKind, NumberOrString, OneOf, PublishDiagnosticsParams, Range,
    ServerCapabilities, SymbolKind, TextDocumentSyncCapability, TextDocumentSyncKind, TextEdit,
    Uri as Url, WorkspaceEdit,
};
use std::cell::OnceCell;
use std::collections::{HashMap, HashSet};
use std::panic::{catch_unwind, AssertUnwindSafe};
use std::path::{Path, PathBuf};
use std::rc::Rc;
use std::time::{Duration, Instant};
use symbols::{NameKind, Symbols};
use text::LineIndex;

/// The quiet period after an edit before diagnostics are computed, unless the client's
/// `initializationOptions` say `{"debounceMs": N}`.
pub const DEFAULT_DEBOUNCE: Duration = Duration::from_millis(150);

/// Serve on standard input and output until `exit`.
pub fn serve_stdio() -> Result<(), String> {
    let (conn, io) = Connection::stdio();
    let served = serve(&conn);
    drop(conn);
    io.join().map_err(|e| format!("stdio: {e}"))?;
    served
}

fn capabilities() -> ServerCapabilities {
    ServerCapabilities {
        text_document_sync: Some(TextDocumentSyncCapability::Kind(
            TextDocumentSyncKind::INCREMENTAL,
        )),
        hover_provider: Some(HoverProviderCapability::Simple(true)),
        definition_provider: Some(OneOf::Left(true)),
        references_provider: Some(OneOf::Left(true)),
        document_symbol_provider: Some(OneOf::Left(true)),
        completion_provider: Some(CompletionOptions {
            trigger_characters: Some(vec![" ".into(), "(".into(), ",".into()]),
            ..Default::default()
        }),
        document_formatting_provider: Some(OneOf::Left(true)),
        code_action_provider: Some(CodeActionProviderCapability::Simple(true)),
        ..Default::default()
    }
}

/// Serve one client on `conn`: the initialize handshake, then requests until `exit`.
pub fn serve(conn: &Connection) -> Result<(), String> {
    let (id, params) = conn
        .initialize_start()
        .map_err(|e| format!("initialize: {e}"))?;
    let init: InitializeParams = serde_json::from_value(params).unwrap_or_default();
    let debounce = init
        .initialization_options
        .as_ref()
        .and_then(|o| o.get("debounceMs"))
        .and_then(|v| v.as_u64())
        .map_or(DEFAULT_DEBOUNCE, Duration::from_millis);
    let result = serde_json::json!({
        "capabilities": capabilities(),
        "serverInfo": {"name": "kcacc", "version": env!("CARGO_PKG_VERSION")},
    });
    conn.initialize_finish(id, result)
        .map_err(|e| format!("initialize: {e}"))?;
    let mut server = Server {
        conn,
        debounce,
        docs: HashMap::new(),
        cache: HashMap::new(),
        published: HashMap::new(),
    };
    server.run()
}

struct Doc {
    path: PathBuf,
    text: String,
    version: i32,
    /// When its diagnostics are due (an edit not yet checked).
    due: Option<Instant>,
}

/// One version of a buffer, checked, with the checker's name index. The hover facts are
/// built on first use (diagnostics do not need them).
struct Analysis {
    version: i32,
    diagnostics: Vec<check::Diagnostic>,
    checked: Option<index::Checked>,
    syms: Symbols,
    facts: OnceCell<Option<index::Facts>>,
}

struct Server<'c> {
    conn: &'c Connection,
    debounce: Duration,
    docs: HashMap<Url, Doc>,
    cache: HashMap<Url, Rc<Analysis>>,
    /// For each file, the diagnostics each open root contributed to it.
    published: HashMap<Url, HashMap<Url, Vec<lsp_types::Diagnostic>>>,
}

fn panic_text(p: &(dyn std::any::Any + Send)) -> String {
    p.downcast_ref::<&str>()
        .map(|s| s.to_string())
        .or_else(|| p.downcast_ref::<String>().cloned())
        .unwrap_or_else(|| "a panic".into())
}

impl Server<'_> {
    fn run(&mut self) -> Result<(), String> {
        loop {
            let next_due = self.docs.values().filter_map(|d| d.due).min();
            let msg = match next_due {
                Some(due) => {
                    match self
                        .conn
                        .receiver
                        .recv_timeout(due.saturating_duration_since(Instant::now()))
                    {
                        Ok(m) => Some(m),
                        Err(e) if e.is_timeout() => None,
                        Err(_) => return Ok(()),
                    }
                }
                None => match self.conn.receiver.recv() {
                    Ok(m) => Some(m),
                    Err(_) => return Ok(()),
                },
            };
            match msg {
                None => self.flush_due(),
                Some(Message::Request(r)) => {
                    if self
                        .conn
                        .handle_shutdown(&r)
                        .map_err(|e| format!("shutdown: {e}"))?
                    {
                        return Ok(());
                    }
                    let id = r.id.clone();
                    let resp = match catch_unwind(AssertUnwindSafe(|| self.request(r))) {
                        Ok(resp) => resp,
                        Err(p) => Response::new_err(
                            id,
                            ErrorCode::InternalError as i32,
                            format!("internal error: {}", panic_text(p.as_ref())),
                        ),
                    };
                    self.send(Message::Response(resp));
                }
                Some(Message::Notification(n)) => {
                    if n.method == notif::Exit::METHOD {
                        return Ok(());
                    }
                    if let Err(p) = catch_unwind(AssertUnwindSafe(|| self.notification(n))) {
                        eprintln!("kcacc lsp: internal error: {}", panic_text(p.as_ref()));
                    }
                }
                Some(Message::Response(_)) => {}
            }
        }
    }

    fn send(&self, m: Message) {
        let _ = self.conn.sender.send(m);
    }

    fn notify<N: lsp_types::notification::Notification>(&self, params: N::Params) {
        self.send(Message::Notification(Notification::new(
            N::METHOD.to_string(),
            params,
        )));
    }

    fn notification(&mut self, n: Notification) {
        let now = Instant::now();
        match n.method.as_str() {
            notif::DidOpenTextDocument::METHOD => {
                let Ok(p) =
                    serde_json::from_value::<lsp_types::DidOpenTextDocumentParams>(n.params)
                else {
                    return;
                };
                let d = p.text_document;
                self.stale_all(now);
                self.docs.insert(
                    d.uri.clone(),
                    Doc {
                        path: path_of(&d.uri),
                        text: d.text,
                        version: d.version,
                        due: Some(now),
                    },
                );
            }
            notif::DidChangeTextDocument::METHOD => {
                let Ok(p) =
                    serde_json::from_value::<lsp_types::DidChangeTextDocumentParams>(n.params)
                else {
                    return;
                };
                let uri = p.text_document.uri;
                let Some(doc) = self.docs.get_mut(&uri) else {
                    return;
                };
                for c in &p.content_changes {
                    text::apply_change(&mut doc.text, c);
                }
                doc.version = p.text_document.version;
                doc.due = Some(now + self.debounce);
                // Other buffers may import this one, and the checker reads open buffers.
                self.stale_all(now + self.debounce);
            }
            notif::DidSaveTextDocument::METHOD => {
                // Files importing the saved one see its new text on disk: recheck all.
                self.stale_all(now);
            }
            notif::DidCloseTextDocument::METHOD => {
                let Ok(p) =
                    serde_json::from_value::<lsp_types::DidCloseTextDocumentParams>(n.params)
                else {
                    return;
                };
                let uri = p.text_document.uri;
                self.docs.remove(&uri);
                // Its importers read the disk again.
                self.stale_all(now);
                self.publish(&uri, HashMap::new(), None);
            }
            _ => {}
        }
    }

    /// Every analysis is out of date (a buffer that others may import changed): drop them
    /// and have every buffer checked again by `at` at the latest.
    fn stale_all(&mut self, at: Instant) {
        for d in self.docs.values_mut() {
            d.due = Some(d.due.map_or(at, |t| t.min(at)));
        }
        self.cache.clear();
    }

    /// Check every buffer whose quiet period is over and publish its diagnostics.
    fn flush_due(&mut self) {
        let now = Instant::now();
        let due: Vec<Url> = self
            .docs
            .iter()
            .filter(|(_, d)| d.due.is_some_and(|t| t <= now))
            .map(|(u, _)| u.clone())
            .collect();
        for uri in due {
            if let Some(d) = self.docs.get_mut(&uri) {
                d.due = None;
            }
            let outcome = catch_unwind(AssertUnwindSafe(|| {
                let a = self.analysis(&uri)?;
                let by_file = self.lsp_diagnostics(&uri, &a);
                Some((by_file, a.version))
            }));
            match outcome {
                Ok(Some((by_file, version))) => self.publish(&uri, by_file, Some(version)),
                Ok(None) => {}
                Err(p) => eprintln!("kcacc lsp: internal error: {}", panic_text(p.as_ref())),
            }
        }
    }

    /// The current version's analysis (checked now if the cache is stale).
    fn analysis(&mut self, uri: &Url) -> Option<Rc<Analysis>> {
        let doc = self.docs.get(uri)?;
        if let Some(a) = self.cache.get(uri) {
            if a.version == doc.version {
                return Some(a.clone());
            }
        }
        let buffer = |p: &Path| self.buffer(p);
        let (diagnostics, checked, names) = index::check(&doc.path, &doc.text, &buffer);
        let a = Rc::new(Analysis {
            version: doc.version,
            diagnostics,
            checked,
            syms: Symbols::new(names),
            facts: OnceCell::new(),
        });
        self.cache.insert(uri.clone(), a.clone());
        Some(a)
    }

    fn facts<'a>(&self, a: &'a Analysis) -> Option<&'a index::Facts> {
        a.facts
            .get_or_init(|| a.checked.as_ref().map(|c| c.facts()))
            .as_ref()
    }

    /// An imported file's open buffer, if it is open (the checker reads the disk else).
    fn buffer(&self, p: &Path) -> Option<String> {
        let want = lexical(p);
        (self.docs.values())
            .find(|d| lexical(&d.path) == want)
            .map(|d| d.text.clone())
    }

    fn uri_for(&self, root: &Url, path: &Path) -> Url {
        let want = lexical(path);
        if let Some((u, _)) = self.docs.iter().find(|(_, d)| lexical(&d.path) == want) {
            return u.clone();
        }
        let abs = if want.is_absolute() {
            want
        } else {
            std::env::current_dir()
                .map(|d| lexical(&d.join(&want)))
                .unwrap_or(want)
        };
        text::file_uri(&abs).unwrap_or_else(|| root.clone())
    }

    /// The checker's diagnostics in LSP form, grouped by the file they are in.
    fn lsp_diagnostics(
        &self,
        root: &Url,
        a: &Analysis,
    ) -> HashMap<Url, Vec<lsp_types::Diagnostic>> {
        let mut out: HashMap<Url, Vec<lsp_types::Diagnostic>> = HashMap::new();
        let mut indexes: HashMap<PathBuf, LineIndex> = HashMap::new();
        for d in &a.diagnostics {
            let (uri, range, related) = match &d.file {
                Some(f) => {
                    let ix = indexes
                        .entry(f.path.clone())
                        .or_insert_with(|| LineIndex::new(&f.text));
                    let uri = self.uri_for(root, &f.path);
                    let range = d.primary.as_ref().map_or(Range::default(), |l| {
                        ix.range(&f.text, l.span.start, l.span.end)
                    });
                    let related: Vec<DiagnosticRelatedInformation> = d
                        .primary
                        .iter()
                        .chain(&d.secondary)
                        .filter(|l| !l.text.is_empty())
                        .map(|l| DiagnosticRelatedInformation {
                            location: Location::new(
                                uri.clone(),
                                ix.range(&f.text, l.span.start, l.span.end),
                            ),
                            message: l.text.clone(),
                        })
                        .collect();
                    (uri, range, related)
                }
                None => (root.clone(), Range::default(), Vec::new()),
            };
            let mut message = d.message.clone();
            if let Some(h) = &d.help {
                message.push_str("\nhelp: ");
                message.push_str(h);
            }
            out.entry(uri).or_default().push(lsp_types::Diagnostic {
                range,
                severity: Some(if d.is_error() {
                    DiagnosticSeverity::ERROR
                } else {
                    DiagnosticSeverity::WARNING
                }),
                code: Some(NumberOrString::String(d.code.to_string())),
                source: Some("kcacc".into()),
                message,
                related_information: (!related.is_empty()).then_some(related),
                ..Default::default()
            });
        }
        out
    }

    /// Record what `root` says about each file and publish every file whose union changed.
    fn publish(
        &mut self,
        root: &Url,
        by_file: HashMap<Url, Vec<lsp_types::Diagnostic>>,
        version: Option<i32>,
    ) {
        let mut touched: HashSet<Url> = by_file.keys().cloned().collect();
        for (file, roots) in self.published.iter_mut() {
            if !by_file.contains_key(file) && roots.remove(root).is_some() {
                touched.insert(file.clone());
            }
        }
        touched.insert(root.clone());
        for (file, diags) in by_file {
            self.published
                .entry(file)
                .or_default()
                .insert(root.clone(), diags);
        }
        for file in touched {
            let mut all: Vec<lsp_types::Diagnostic> = Vec::new();
            if let Some(roots) = self.published.get(&file) {
                let mut keys: Vec<&Url> = roots.keys().collect();
                keys.sort();
                for k in keys {
                    for d in &roots[k] {
                        if !all.contains(d) {
                            all.push(d.clone());
                        }
                    }
                }
            }
            if self.published.get(&file).is_some_and(|r| r.is_empty()) {
                self.published.remove(&file);
            }
            let version = if &file == root { version } else { None };
            self.notify::<notif::PublishDiagnostics>(PublishDiagnosticsParams {
                uri: file,
                diagnostics: all,
                version,
            });
        }
    }

    fn request(&mut self, r: Request) -> Response {
        let id = r.id.clone();
        let result = match r.method.as_str() {
            req::HoverRequest::METHOD => parse::<req::HoverRequest>(r).map(|p| {
                let tdp = p.text_document_position_params;
                to_value(self.hover(&tdp.text_document.uri, tdp.position))
            }),
            req::GotoDefinition::METHOD => parse::<req::GotoDefinition>(r).map(|p| {
                let tdp = p.text_document_position_params;
                to_value(self.definition(&tdp.text_document.uri, tdp.position))
            }),
            req::References::METHOD => parse::<req::References>(r).map(|p| {
                let tdp = p.text_document_position;
                to_value(self.references(
                    &tdp.text_document.uri,
                    tdp.position,
                    p.context.include_declaration,
                ))
            }),
            req::DocumentSymbolRequest::METHOD => parse::<req::DocumentSymbolRequest>(r)
                .map(|p| to_value(self.document_symbols(&p.text_document.uri))),
            req::Completion::METHOD => parse::<req::Completion>(r).map(|p| {
                let tdp = p.text_document_position;
                to_value(self.completion(&tdp.text_document.uri, tdp.position))
            }),
            req::Formatting::METHOD => {
                parse::<req::Formatting>(r).map(|p| to_value(self.formatting(&p.text_document.uri)))
            }
            req::CodeActionRequest::METHOD => parse::<req::CodeActionRequest>(r)
                .map(|p| to_value(self.code_actions(&p.text_document.uri, p.range))),
            other => Err((
                ErrorCode::MethodNotFound,
                format!("kcacc lsp does not answer `{other}`"),
            )),
        };
        match result {
            Ok(v) => Response::new_ok(id, v),
            Err((code, message)) => Response::new_err(id, code as i32, message),
        }
    }

    /// The buffer, its analysis, its symbols and a byte offset for a position.
    fn at(&mut self, uri: &Url, pos: lsp_types::Position) -> Option<(Rc<Analysis>, usize)> {
        let a = self.analysis(uri)?;
        let text = &self.docs.get(uri)?.text;
        let offset = LineIndex::new(text).offset(text, pos);
        Some((a, offset))
    }

    fn location(
        &self,
        root: &Url,
        syms: &Symbols,
        file: usize,
        span: crate::syntax::Span,
    ) -> Location {
        let uri = if file == 0 {
            root.clone()
        } else {
            self.uri_for(root, syms.path(file))
        };
        Location::new(uri, syms.range(file, span))
    }

    fn hover(&mut self, uri: &Url, pos: lsp_types::Position) -> Option<Hover> {
        let (a, offset) = self.at(uri, pos)?;
        let syms = &a.syms;
        let facts = self.facts(&a);
        let hit = syms.at(0, offset);
        let mut value = String::new();
        let mut range = None;
        if let Some(st) = syms.stage_at(offset) {
            let on_task = hit.is_some_and(|(k, n, _)| k == NameKind::Task && n == st.task);
            let on_keyword = offset <= st.span.start + "stage".len();
            if on_task || on_keyword {
                value = hover::for_stage(facts, &st.curriculum, st.index, &st.task);
                if let Some(t) = hover::for_symbol(syms, facts, NameKind::Task, &st.task) {
                    value.push_str("\n---\n\n");
                    value.push_str(&t);
                }
                range = Some(syms.range(0, st.span));
            }
        }
        if value.is_empty() {
            if let Some((kind, name, span)) = hit {
                value = hover::for_symbol(syms, facts, kind, name)?;
                range = Some(syms.range(0, span));
            } else {
                let root = syms.text(0);
                let (start, end) = word_at(root, offset)?;
                value = hover::for_word(&root[start..end])?;
                range = Some(syms.range(0, crate::syntax::Span::new(start, end)));
            }
        }
        Some(Hover {
            contents: HoverContents::Markup(MarkupContent {
                kind: MarkupKind::Markdown,
                value,
            }),
            range,
        })
    }

    fn definition(
        &mut self,
        uri: &Url,
        pos: lsp_types::Position,
    ) -> Option<GotoDefinitionResponse> {
        let (a, offset) = self.at(uri, pos)?;
        let syms = &a.syms;
        let (kind, name, _) = syms.at(0, offset)?;
        let def = syms.def(kind, name)?;
        Some(GotoDefinitionResponse::Scalar(self.location(
            uri,
            syms,
            def.file,
            def.name_span,
        )))
    }

    fn references(
        &mut self,
        uri: &Url,
        pos: lsp_types::Position,
        include_declaration: bool,
    ) -> Option<Vec<Location>> {
        let (a, offset) = self.at(uri, pos)?;
        let syms = &a.syms;
        let (kind, name, _) = syms.at(0, offset)?;
        let mut out = Vec::new();
        if include_declaration {
            if let Some(d) = syms.def(kind, name) {
                out.push(self.location(uri, syms, d.file, d.name_span));
            }
        }
        for u in syms.uses_of(kind, name) {
            out.push(self.location(uri, syms, u.file, u.span));
        }
        Some(out)
    }

    fn document_symbols(&mut self, uri: &Url) -> Option<DocumentSymbolResponse> {
        let a = self.analysis(uri)?;
        let syms = &a.syms;
        let range = |s: crate::syntax::Span| syms.range(0, s);
        #[allow(deprecated)] // `deprecated` is a required field of the struct
        let out = syms
            .defs
            .iter()
            .filter(|d| d.file == 0)
            .map(|d| {
                let children: Vec<DocumentSymbol> = syms
                    .stages
                    .iter()
                    .filter(|s| {
                        s.file == 0 && d.kind == NameKind::Curriculum && s.curriculum == d.name
                    })
                    .map(|s| DocumentSymbol {
                        name: format!("stage {}: {}", s.index + 1, s.task),
                        detail: None,
                        kind: SymbolKind::EVENT,
                        tags: None,
                        deprecated: None,
                        range: range(s.span),
                        selection_range: range(s.span),
                        children: None,
                    })
                    .collect();
                DocumentSymbol {
                    name: d.name.clone(),
                    detail: Some(d.kind.word().to_string()),
                    kind: match d.kind {
                        NameKind::Component => SymbolKind::FUNCTION,
                        NameKind::Task => SymbolKind::CLASS,
                        NameKind::Params => SymbolKind::STRUCT,
                        NameKind::Rules => SymbolKind::ENUM,
                        NameKind::Curriculum | NameKind::Generate | NameKind::Sweep => {
                            SymbolKind::MODULE
                        }
                    },
                    tags: None,
                    deprecated: None,
                    range: range(d.item_span),
                    selection_range: range(d.name_span),
                    children: (!children.is_empty()).then_some(children),
                }
            })
            .collect();
        Some(DocumentSymbolResponse::Nested(out))
    }

    fn completion(
        &mut self,
        uri: &Url,
        pos: lsp_types::Position,
    ) -> Option<lsp_types::CompletionResponse> {
        let (a, offset) = self.at(uri, pos)?;
        let syms = &a.syms;
        let text = &self.docs.get(uri)?.text;
        Some(lsp_types::CompletionResponse::Array(complete::complete(
            text, offset, syms,
        )))
    }

    fn formatting(&mut self, uri: &Url) -> Option<Vec<TextEdit>> {
        let doc = self.docs.get(uri)?;
        let out = crate::fmt::format_text(&doc.path, &doc.text).ok()?;
        if out == doc.text {
            return Some(Vec::new());
        }
        let ix = LineIndex::new(&doc.text);
        Some(vec![TextEdit::new(
            ix.range(&doc.text, 0, doc.text.len()),
            out,
        )])
    }

    fn code_actions(&mut self, uri: &Url, range: Range) -> Option<Vec<CodeActionOrCommand>> {
        let a = self.analysis(uri)?;
        let syms = &a.syms;
        let doc = self.docs.get(uri)?;
        let ix = LineIndex::new(&doc.text);
        let (lo, hi) = (
            ix.offset(&doc.text, range.start),
            ix.offset(&doc.text, range.end),
        );
        let by_file = self.lsp_diagnostics(uri, &a);
        let mine = by_file.get(uri).cloned().unwrap_or_default();
        let mut out = Vec::new();
        let root_diags = a.diagnostics.iter().filter(|d| {
            d.file
                .as_ref()
                .is_some_and(|f| lexical(&f.path) == lexical(&doc.path))
        });
        for d in root_diags {
            let Some(p) = &d.primary else { continue };
            if p.span.end < lo || p.span.start > hi {
                continue;
            }
            let lsp_diag = mine
                .iter()
                .find(|x| {
                    x.range == ix.range(&doc.text, p.span.start, p.span.end)
                        && x.message.starts_with(&d.message)
                })
                .cloned();
            for fix in actions::fixes(d, &doc.text, syms) {
                let edits = fix
                    .edits
                    .iter()
                    .map(|(s, t)| TextEdit::new(ix.range(&doc.text, s.start, s.end), t.clone()))
                    .collect();
                out.push(CodeActionOrCommand::CodeAction(lsp_types::CodeAction {
                    title: fix.title,
                    kind: Some(lsp_types::CodeActionKind::QUICKFIX),
                    diagnostics: lsp_diag.clone().map(|d| vec![d]),
                    edit: Some(WorkspaceEdit {
                        changes: Some(HashMap::from([(uri.clone(), edits)])),
                        ..Default::default()
                    }),
                    is_preferred: Some(true),
                    ..Default::default()
                }));
            }
        }
        Some(out)
    }
}

type Failure = (ErrorCode, String);

fn parse<R: lsp_types::request::Request>(r: Request) -> Result<R::Params, Failure> {
    serde_json::from_value(r.params)
        .map_err(|e| (ErrorCode::InvalidParams, format!("invalid params: {e}")))
}

fn to_value<T: serde::Serialize>(v: T) -> serde_json::Value {
    serde_json::to_value(v).unwrap_or(serde_json::Value::Null)
}

/// The file path of a document URI; a non-file URI (an unsaved buffer) gets a path named
/// after it in the working directory (its imports then resolve from there).
fn path_of(uri: &Url) -> PathBuf {
    text::uri_path(uri).unwrap_or_else(|| {
        let name = uri
            .as_str()
            .rsplit('/')
            .next()
            .filter(|s| !s.is_empty() && !s.contains(':'))
            .unwrap_or("untitled.kcac");
        PathBuf::from(name)
    })
}

/// The identifier-like word around a byte offset.
fn word_at(text: &str, offset: usize) -> Option<(usize, usize)> {
    let is_word = |c: char| c.is_ascii_alphanumeric() || c == '_';
    let offset = offset.min(text.len());
    if !text.is_char_boundary(offset) {
        return None;
    }
    // After the last non-word character, which may be several bytes long.
    let start = text[..offset]
        .char_indices()
        .rev()
        .find(|&(_, c)| !is_word(c))
        .map_or(0, |(i, c)| i + c.len_utf8());
    let end = text[offset..]
        .find(|c: char| !is_word(c))
        .map_or(text.len(), |i| offset + i);
    (end > start).then_some((start, end))
}
