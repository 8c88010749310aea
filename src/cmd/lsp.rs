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
//! and output are the only transport.
//!
//! What a document means (diagnostics, hover, definition, completion, ...) is computed by the
//! `nsvla_ide` library, in byte offsets; [`server`] keeps the documents and converts to
//! LSP. A panic in a handler is caught: the request gets an error response and the server
//! carries on.

pub mod server;

use super::Exit;
use lsp_server::{Connection, Message};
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

pub fn run(_args: Args) -> Exit {
    let (connection, io_threads) = Connection::stdio();
    let caps = match serde_json::to_value(server::capabilities()) {
        Ok(c) => c,
        Err(_) => return Exit::Internal,
    };
    let init = serde_json::json!({
        "capabilities": caps,
        "serverInfo": { "name": "nsvlac", "version": env!("CARGO_PKG_VERSION") },
    });
    // `initialize_start` + `initialize_finish` (not `initialize`, which would nest the
    // result under a second `capabilities` key).
    let started = connection.initialize_start().and_then(|(id, params)| {
        connection.initialize_finish(id, init)?;
        Ok(params)
    });
    let params = match started {
        Ok(p) => p,
        Err(e) => {
            eprintln!("error[E0003]: nsvlac lsp: the client did not initialise: {e}");
            return Exit::Usage;
        }
    };
    let mut srv = server::Server::new(Some(&cache_dir()));
    srv.set_client_capabilities(&params["capabilities"]);
    loop {
        // Wait for a message, or until the next debounced re-check is due.
        let msg = match srv.next_deadline() {
            Some(due) => {
                let wait = due.saturating_duration_since(Instant::now());
                match connection.receiver.recv_timeout(wait) {
                    Ok(m) => Some(m),
                    Err(e) if e.is_timeout() => None,
                    Err(_) => break,
                }
            }
            None => match connection.receiver.recv() {
                Ok(m) => Some(m),
                Err(_) => break,
            },
        };
        let mut replies = Vec::new();
        if let Some(msg) = msg {
            if let Message::Request(req) = &msg {
                match connection.handle_shutdown(req) {
                    Ok(true) => break,
                    Ok(false) => {}
                    Err(_) => break,
                }
            }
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
        // A panicking check loses its diagnostics, not the server.
        if let Ok(due) =
            std::panic::catch_unwind(AssertUnwindSafe(|| srv.flush_due(Instant::now())))
        {
            replies.extend(due);
        }
        for r in replies {
            if connection.sender.send(r).is_err() {
                return Exit::Usage;
            }
        }
    }
    drop(connection);
    match io_threads.join() {
        Ok(()) => Exit::Ok,
        Err(_) => Exit::Usage,
    }
}
