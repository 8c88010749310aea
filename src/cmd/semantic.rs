//! The semantic route for the CLI: the sentence encoder of `nsvla-semantic`
//! (all-MiniLM-L6-v2) behind the compiler's `Embedder` trait, found at `$NSVLA_MODEL_DIR`,
//! else `models/all-minilm-l6-v2` of the working directory, else of the repository the
//! binary was built from. The model is loaded on first use (a compile the grammar resolves
//! never pays for it). Without a model the route is off and a compilation it could have
//! helped says so once (`N0203`); `NSVLA_SEMANTIC=off` turns it off without a word (the
//! grammar route alone, as the CLI tests and `bench compile` measure it).

use nsvla_compiler::semantic::{Route, RouteState};
use nsvla_semantic::{check_dir, LazyEncoder, DEFAULT_MODEL_DIR, MODEL_DIR_ENV};
use std::path::{Path, PathBuf};
use std::sync::Arc;

/// The environment variable that turns the route off (`off`).
pub const SWITCH_ENV: &str = "NSVLA_SEMANTIC";

/// Where the model is looked for, in order.
fn candidates() -> Vec<PathBuf> {
    match std::env::var_os(MODEL_DIR_ENV) {
        Some(d) if !d.is_empty() => vec![PathBuf::from(d)],
        _ => vec![
            PathBuf::from(DEFAULT_MODEL_DIR),
            Path::new(env!("CARGO_MANIFEST_DIR")).join(DEFAULT_MODEL_DIR),
        ],
    }
}

/// The route the CLI's sessions use: on when a model directory holds the files.
pub fn route_state() -> RouteState {
    if std::env::var(SWITCH_ENV).is_ok_and(|v| v.eq_ignore_ascii_case("off")) {
        return RouteState::Unset;
    }
    let dirs = candidates();
    for dir in &dirs {
        if check_dir(dir).is_ok() {
            let enc = LazyEncoder::new(dir.clone());
            return RouteState::On(Arc::new(Route::new(Arc::new(enc))));
        }
    }
    let tried: Vec<String> = dirs.iter().map(|d| format!("`{}`", d.display())).collect();
    RouteState::Off(format!("no sentence encoder at {}", tried.join(" or ")))
}
