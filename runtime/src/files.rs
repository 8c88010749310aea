//! Files the runtime writes (checkpoints, demonstrations, images), all through
//! [`nsvla_support::fs`]: atomic, synced, and an I/O failure is an `E0002` diagnostic
//! naming the path, never a panic.

use nsvla_compiler::diag::{Code, Diagnostic};
use std::path::Path;

/// Writes `bytes` to `path` atomically ([`nsvla_support::fs::write_atomic`]).
pub fn write_atomic(path: &Path, bytes: &[u8]) -> Result<(), Diagnostic> {
    nsvla_support::fs::write_atomic(path, bytes).map_err(|e| write_error(path, e))
}

/// The diagnostic for a failed write of `path`.
pub fn write_error(path: &Path, e: impl std::fmt::Display) -> Diagnostic {
    Diagnostic::new(
        Code::IoWrite,
        format!("cannot write `{}`: {e}", path.display()),
    )
}
