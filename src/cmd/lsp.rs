//! `nsvlac lsp`: the language server for `.nsv` files (stdio, lsp-server's synchronous
//! main loop).
//!
//! - diagnostics on open and after edits (incremental sync; a re-check runs 200 ms after
//!   the last edit), and again when a file the document imports is saved or changes on
//!   disk; positions in UTF-16 code units (`nsvla_ide::position`);
//! - hover on declared names (primitive signatures with pre/eff/goal and docs; categories
//!   with types, nouns, attributes, regions; scene objects with their category and
//!   affordances; plans; word classes);
//! - go to definition for vocabulary names (into stdlib: its files are written to a cache
//!   directory once so that they have `file://` URIs), plans, scenes and scene objects;
//!   an import's name opens the imported file;
//! - completion of keywords (by block), primitive names and the scene's objects;
//! - formatting with the canonical formatter;
//! - quick fixes (code actions) from every machine-applicable fix of a diagnostic;
//! - references and rename of plans, scenes and the objects, fixtures and regions of the
//!   document's scenes;
//! - document symbols (the outline), semantic tokens and folding ranges.
//!
//! `--stdio` is accepted (clients such as vscode-languageclient pass it); standard input
//! and output are the only transport ([`transport`]: its own framing, so that a malformed
//! frame, a bad `Content-Length`, an empty batch or a body without `method` gets a
//! JSON-RPC error, -32700 or -32600, and the server goes on).
//!
//! Lifecycle: requests before `initialize` get ServerNotInitialized (-32002), a second
//! `initialize` and requests after `shutdown` get InvalidRequest; `exit` ends the server
//! with status 0 after `shutdown`, 1 without (as LSP specifies); the end of input ends it
//! with 0.
//!
//! What a document means (diagnostics, hover, definition, completion, ...) is computed by the
//! `nsvla_ide` library, in byte offsets; [`server`] keeps the documents and converts to
//! LSP. A panic in a handler is caught: the request gets an error response and the server
//! carries on.

pub mod server;
pub mod transport;

use super::Exit;
use lsp_server::{ErrorCode, Message, RequestId, Response};
use std::panic::AssertUnwindSafe;
use std::time::Instant;

#[derive(clap::Args)]
pub struct Args {
    /// Speak LSP over standard input and output (the only transport; accepted because
    /// editor clients pass it)
    #[arg(long)]
    pub stdio: bool,
}

/// Where stdlib's files are materialised: `$XDG_CACHE_HOME/nsvlac`, `$HOME/.cache/nsvlac`,
/// else the temporary directory.
fn cache_dir() -> std::path::PathBuf {
    if let Some(d) = std::env::var_os("XDG_CACHE_HOME").filter(|d| !d.is_empty()) {
        return std::path::PathBuf::from(d).join("nsvlac");
    }
    if let Some(h) = std::env::var_os("HOME").filter(|h| !h.is_empty()) {
        return std::path::PathBuf::from(h).join(".cache").join("nsvlac");
    }
    std::env::temp_dir().join("nsvlac")
}

/// Where the session is in the LSP lifecycle.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
enum Phase {
    /// Before `initialize`: other requests get ServerNotInitialized.
    Starting,
    Running,
    /// After `shutdown`: requests get InvalidRequest; `exit` ends with 0.
    ShuttingDown,
}

/// What the lifecycle does with a message before (or instead of) the server.
enum Step {
    /// Send this and handle nothing.
    Reply(Message),
    /// Hand the message to the server.
    Handle(Message),
    /// Ignore it.
    Drop,
    /// `exit`: end with this code (0 after `shutdown`, else 1, as LSP says).
    Exit(Exit),
}

fn lifecycle(phase: &mut Phase, srv: &mut server::Server, msg: Message) -> Step {
    let refuse = |id: RequestId, code: ErrorCode, what: &str| {
        Step::Reply(Message::Response(Response::new_err(
            id,
            code as i32,
            what.to_string(),
        )))
    };
    match (msg, *phase) {
        (Message::Notification(n), _) if n.method == "exit" => {
            Step::Exit(if *phase == Phase::ShuttingDown {
                Exit::Ok
            } else {
                Exit::InputErrors
            })
        }
        (Message::Request(r), Phase::Starting) if r.method == "initialize" => {
            srv.set_client_capabilities(&r.params["capabilities"]);
            *phase = Phase::Running;
            let init = serde_json::json!({
                "capabilities": serde_json::to_value(server::capabilities()).unwrap_or_default(),
                "serverInfo": { "name": "nsvlac", "version": env!("CARGO_PKG_VERSION") },
            });
            Step::Reply(Message::Response(Response::new_ok(r.id, init)))
        }
        (Message::Request(r), Phase::Starting) => refuse(
            r.id,
            ErrorCode::ServerNotInitialized,
            "the server is not initialised: send `initialize` first",
        ),
        (Message::Request(r), Phase::Running) if r.method == "initialize" => refuse(
            r.id,
            ErrorCode::InvalidRequest,
            "`initialize` was already received",
        ),
        (Message::Request(r), Phase::Running) if r.method == "shutdown" => {
            *phase = Phase::ShuttingDown;
            Step::Reply(Message::Response(Response::new_ok(
                r.id,
                serde_json::Value::Null,
            )))
        }
        (Message::Request(r), Phase::ShuttingDown) => refuse(
            r.id,
            ErrorCode::InvalidRequest,
            "the server is shutting down",
        ),
        (Message::Notification(_), Phase::Starting | Phase::ShuttingDown) => Step::Drop,
        (msg, _) => Step::Handle(msg),
    }
}

pub fn run(_args: Args) -> Exit {
    let (connection, writer) = transport::stdio();
    let mut srv = server::Server::new(Some(&cache_dir()));
    let mut phase = Phase::Starting;
    let exit = loop {
        // Wait for a message, or until the next debounced re-check is due.
        let msg = match srv.next_deadline() {
            Some(due) => {
                let wait = due.saturating_duration_since(Instant::now());
                match connection.receiver.recv_timeout(wait) {
                    Ok(m) => Some(m),
                    Err(e) if e.is_timeout() => None,
                    Err(_) => break Exit::Ok,
                }
            }
            None => match connection.receiver.recv() {
                Ok(m) => Some(m),
                // The client closed its end.
                Err(_) => break Exit::Ok,
            },
        };
        let mut replies = Vec::new();
        match msg.map(|m| lifecycle(&mut phase, &mut srv, m)) {
            None | Some(Step::Drop) => {}
            Some(Step::Exit(code)) => break code,
            Some(Step::Reply(r)) => replies.push(r),
            Some(Step::Handle(msg)) => {
                let id = match &msg {
                    Message::Request(r) => Some(r.id.clone()),
                    _ => None,
                };
                replies = match std::panic::catch_unwind(AssertUnwindSafe(|| srv.handle(msg))) {
                    Ok(r) => r,
                    Err(_) => id
                        .map(|id| {
                            vec![Message::Response(server::internal_error(
                                id,
                                "a handler panicked",
                            ))]
                        })
                        .unwrap_or_default(),
                };
            }
        }
        // A panicking check loses its diagnostics, not the server.
        if phase == Phase::Running {
            if let Ok(due) =
                std::panic::catch_unwind(AssertUnwindSafe(|| srv.flush_due(Instant::now())))
            {
                replies.extend(due);
            }
        }
        for r in replies {
            if connection.sender.send(r).is_err() {
                return Exit::Usage;
            }
        }
    };
    // The writer ends once it has written what was sent; the reader may be blocked on
    // standard input and ends with the process.
    drop(connection);
    match writer.join() {
        Ok(()) => exit,
        Err(_) => Exit::Internal,
    }
}
