//! Files the runtime writes (checkpoints, demonstrations, images), all through
//! [`nsvla_support::fs`] and [`nsvla_support::unit`]: atomic, synced, and an I/O failure is
//! an `E0002` diagnostic naming the path, never a panic. A directory of several files that
//! belong together (a checkpoint, a demonstration set) is written as one unit
//! ([`begin_set`], [`stage`], [`commit`]) and checked against its manifest ([`verify_set`],
//! E0959) before it is resumed from or trained on.

use nsvla_compiler::diag::{Code, Diagnostic};
use nsvla_support::unit::{self, Manifest, Mode, SetError, Writer};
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

/// Starts writing the set of files in `dir` (after finishing an interrupted commit).
pub fn begin_set(dir: &Path, mode: Mode) -> Result<Writer, Diagnostic> {
    unit::begin(dir, mode).map_err(|e| write_error(dir, e))
}

/// Stages `bytes` as the file `name` of the set being written.
pub fn stage(w: &Writer, name: &str, bytes: &[u8]) -> Result<unit::Entry, Diagnostic> {
    w.stage(name, bytes)
        .map_err(|e| write_error(&w.dir().join(name), e))
}

/// Commits the staged files (the set's manifest is the commit point).
pub fn commit(w: Writer) -> Result<Manifest, Diagnostic> {
    let dir = w.dir().to_path_buf();
    w.commit().map_err(|e| write_error(&dir, e))
}

/// Finishes or rolls back a commit interrupted in `dir` (nothing to do in most
/// directories; see [`unit::recover`]).
pub fn recover_set(dir: &Path) -> Result<(), Diagnostic> {
    unit::recover(dir).map_err(|e| {
        write_error(dir, e)
            .with_note("an interrupted write of this directory could not be finished")
    })
}

/// Recovers and verifies the set in `dir` (`what` names it in the message: "checkpoint",
/// "demonstration set"); a missing manifest or member, or a member with other bytes, is
/// E0959.
pub fn verify_set(dir: &Path, what: &str) -> Result<Manifest, Diagnostic> {
    recover_set(dir)?;
    unit::verify(dir).map_err(|e| {
        let d = Diagnostic::new(
            Code::SetIncomplete,
            format!("the {what} in `{}` is incomplete: {e}", dir.display()),
        );
        match e {
            SetError::NoManifest => {
                d.with_note("it was written by an older nsvlac, or its first write never completed")
            }
            _ => d.with_note("a file was changed, removed or damaged after the set was written"),
        }
        .with_help("start again without --resume (--force replaces the directory's run)")
    })
}

/// Refuses (E0960) to start a new run or set in `dir` when it already holds one (a set
/// manifest or any of `markers`), unless `force`; `help` says what to do instead.
pub fn refuse_overwrite(
    dir: &Path,
    markers: &[&str],
    force: bool,
    what: &str,
    help: &str,
) -> Result<(), Diagnostic> {
    let held = unit::exists(dir) || markers.iter().any(|m| dir.join(m).exists());
    if force || !held {
        return Ok(());
    }
    Err(Diagnostic::new(
        Code::OutputExists,
        format!(
            "`{}` already holds a {what}; it is not overwritten",
            dir.display()
        ),
    )
    .with_help(help.to_string()))
}
