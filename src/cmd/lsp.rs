//! `nsvlac lsp`: the language server for `.nsv` files (stdio, lsp-server's synchronous
//! main loop).
//!
//! - diagnostics on open and change (full text sync; range changes are applied too),
//!   positions in UTF-16 code units (`nsvla_ide::position`);
//! - hover on declared names (primitive signatures with pre/eff/goal and docs; categories
//!   with types, nouns, attributes, regions; scene objects with their category and
//!   affordances; plans; word classes);
//! - go to definition for vocabulary names (into stdlib: its files are written to a cache
//!   directory once so that they have `file://` URIs), plans, scenes and scene objects;
//!   an import's name opens the imported file;
//! - completion of keywords (by block), primitive names and the scene's objects;
//! - formatting with the canonical formatter.
//!
//! What a document means (diagnostics, hover, definition, completion) is computed by the
//! `nsvla_ide` library, in byte offsets; [`server`] keeps the documents and converts to
//! LSP. A panic in a handler is caught: the request gets an error response and the server
//! carries on.

pub mod server;

use super::Exit;
use lsp_server::{Connection, Message};
use std::panic::AssertUnwindSafe;

#[derive(clap::Args)]
pub struct Args {}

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
    let started = connection
        .initialize_start()
        .and_then(|(id, _params)| connection.initialize_finish(id, init));
    if let Err(e) = started {
        eprintln!("error[E0003]: nsvlac lsp: the client did not initialise: {e}");
        return Exit::Usage;
    }
    let mut srv = server::Server::new(Some(&cache_dir()));
    for msg in &connection.receiver {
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
        let replies = match std::panic::catch_unwind(AssertUnwindSafe(|| srv.handle(msg))) {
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
