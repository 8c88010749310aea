//! Sets of files in one directory written as one unit (checkpoints, demonstration sets).
//!
//! Contract: a directory written through a [`Writer`] holds, after any interruption
//! (error, panic, `SIGKILL`, power loss) and the next [`recover`], either the set of its
//! last commit or the set of the commit before: never a mix. [`verify`] then checks every
//! file against the manifest.
//!
//! How: the set is described by `MANIFEST` (one line per file: FNV-1a 64 of its bytes, its
//! length, its name). A writer first stages the new files in `.staging/` (each written
//! atomically and synced), then replaces `MANIFEST` atomically: that rename is the commit
//! point. Only then are the staged files renamed into place, and `.staging/` removed.
//! [`recover`] (run by every writer and reader before it looks at the set) finishes an
//! interrupted commit: a staged file whose hash and length are the manifest's is renamed
//! into place (the commit landed), any other staged file is deleted (it did not); the
//! members a replacing commit drops are listed in `.staging/.dropped` before the commit
//! point and deleted by recovery when the manifest no longer names them.
//!
//! A writer either updates the set (files not staged keep their manifest entries: one
//! training period that rewrites four of six files) or replaces it (files of the old set
//! not staged are deleted after the commit: a new demonstration set over an old one).
//!
//! Files of the directory the manifest does not name are neither read nor touched, except
//! the temporary file of a manifest write that was killed (`.MANIFEST.*.tmp`), which
//! [`recover`] removes. One writer at a time per directory.

use crate::fs::{failpoint, sync_dir, write_atomic};
use crate::hash::fnv1a;
use std::collections::BTreeMap;
use std::path::{Path, PathBuf};
use std::sync::Mutex;

/// The manifest's file name.
pub const MANIFEST: &str = "MANIFEST";
/// The staging directory's name.
pub const STAGING: &str = ".staging";
/// In `.staging/`: the members of the previous set that the commit drops, one per line.
const DROPPED: &str = ".dropped";
const HEADER: &str = "nsvla.set/1";

/// What the manifest records of one file.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct Entry {
    pub fnv1a: u64,
    pub len: u64,
}

impl Entry {
    pub fn of(bytes: &[u8]) -> Entry {
        Entry {
            fnv1a: fnv1a(bytes),
            len: bytes.len() as u64,
        }
    }
}

/// A set's manifest: file name -> entry.
pub type Manifest = BTreeMap<String, Entry>;

/// Why a set does not verify.
#[derive(Debug)]
pub enum SetError {
    /// The directory has no manifest (not a set, or one that never committed).
    NoManifest,
    /// The manifest cannot be parsed (line number, 1-based).
    BadManifest(usize),
    /// A file the manifest names is missing.
    Missing(String),
    /// A file's bytes are not those the manifest records.
    Mismatch(String),
    Io(PathBuf, std::io::Error),
}

impl std::fmt::Display for SetError {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        match self {
            SetError::NoManifest => write!(f, "there is no `{MANIFEST}`"),
            SetError::BadManifest(l) => write!(f, "`{MANIFEST}` is malformed at line {l}"),
            SetError::Missing(n) => write!(f, "`{n}` is missing"),
            SetError::Mismatch(n) => write!(f, "`{n}` does not match `{MANIFEST}`"),
            SetError::Io(p, e) => write!(f, "`{}`: {e}", p.display()),
        }
    }
}

fn invalid(msg: String) -> std::io::Error {
    std::io::Error::new(std::io::ErrorKind::InvalidInput, msg)
}

/// A member's name: one plain path component (no separator, not `.`/`..`, not the
/// manifest or the staging directory).
fn check_name(name: &str) -> std::io::Result<()> {
    let plain = !name.is_empty()
        && !name.contains(['/', '\\', '\0', '\n'])
        && name != "."
        && name != ".."
        && name != MANIFEST
        && name != STAGING
        && name != DROPPED;
    if plain {
        Ok(())
    } else {
        Err(invalid(format!("`{name}` is not a plain member name")))
    }
}

fn render(m: &Manifest) -> String {
    let mut s = format!("{HEADER}\n");
    for (name, e) in m {
        s.push_str(&format!("{:016x} {} {name}\n", e.fnv1a, e.len));
    }
    s
}

fn parse(text: &str) -> Result<Manifest, SetError> {
    let mut lines = text.lines();
    if lines.next() != Some(HEADER) {
        return Err(SetError::BadManifest(1));
    }
    let mut m = Manifest::new();
    for (i, line) in lines.enumerate() {
        let bad = || SetError::BadManifest(i + 2);
        let mut parts = line.splitn(3, ' ');
        let (Some(h), Some(l), Some(name)) = (parts.next(), parts.next(), parts.next()) else {
            return Err(bad());
        };
        let fnv1a = u64::from_str_radix(h, 16).map_err(|_| bad())?;
        let len = l.parse().map_err(|_| bad())?;
        check_name(name).map_err(|_| bad())?;
        m.insert(name.to_string(), Entry { fnv1a, len });
    }
    Ok(m)
}

/// The manifest of the set in `dir` (not verified; see [`verify`]).
pub fn manifest(dir: &Path) -> Result<Manifest, SetError> {
    let path = dir.join(MANIFEST);
    match std::fs::read(&path) {
        Ok(bytes) => parse(&String::from_utf8_lossy(&bytes)),
        Err(e) if e.kind() == std::io::ErrorKind::NotFound => Err(SetError::NoManifest),
        Err(e) => Err(SetError::Io(path, e)),
    }
}

/// Whether `dir` holds a committed set.
pub fn exists(dir: &Path) -> bool {
    dir.join(MANIFEST).is_file()
}

/// Finishes or rolls back a commit interrupted in `dir` (see the module contract). A
/// directory without `.staging/` or a temporary manifest is left untouched (so read-only
/// sets can be read).
pub fn recover(dir: &Path) -> std::io::Result<()> {
    // A manifest write killed before its rename leaves its temporary file: the set has one
    // writer at a time, so a temporary manifest is never another process's live file.
    if let Ok(entries) = std::fs::read_dir(dir) {
        for e in entries.flatten() {
            let name = e.file_name().to_string_lossy().into_owned();
            if name.starts_with(&format!(".{MANIFEST}.")) && name.ends_with(".tmp") {
                std::fs::remove_file(e.path())?;
            }
        }
    }
    let staging = dir.join(STAGING);
    let entries = match std::fs::read_dir(&staging) {
        Ok(e) => e,
        Err(e) if e.kind() == std::io::ErrorKind::NotFound => return Ok(()),
        Err(e) => return Err(e),
    };
    let committed = manifest(dir).unwrap_or_default();
    for e in entries {
        let e = e?;
        let name = e.file_name().to_string_lossy().into_owned();
        if name == DROPPED {
            // Listed before the commit point: gone from the manifest only if it landed.
            let list = std::fs::read_to_string(e.path())?;
            for dropped in list.lines().filter(|n| check_name(n).is_ok()) {
                if !committed.contains_key(dropped) {
                    match std::fs::remove_file(dir.join(dropped)) {
                        Err(e) if e.kind() != std::io::ErrorKind::NotFound => return Err(e),
                        _ => {}
                    }
                }
            }
            continue;
        }
        let staged = e.path();
        let landed = committed.get(&name).is_some_and(|want| {
            e.file_type().is_ok_and(|t| t.is_file())
                && std::fs::read(&staged).is_ok_and(|b| Entry::of(&b) == *want)
        });
        if landed {
            std::fs::rename(&staged, dir.join(&name))?;
        }
    }
    std::fs::remove_dir_all(&staging)?;
    sync_dir(dir)
}

/// Checks every file of the set in `dir` against its manifest; returns the manifest.
pub fn verify(dir: &Path) -> Result<Manifest, SetError> {
    let m = manifest(dir)?;
    for (name, want) in &m {
        let path = dir.join(name);
        match std::fs::read(&path) {
            Ok(bytes) if Entry::of(&bytes) == *want => {}
            Ok(_) => return Err(SetError::Mismatch(name.clone())),
            Err(e) if e.kind() == std::io::ErrorKind::NotFound => {
                return Err(SetError::Missing(name.clone()))
            }
            Err(e) => return Err(SetError::Io(path, e)),
        }
    }
    Ok(m)
}

/// Whether a commit keeps the files of the previous set that were not staged.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Mode {
    /// Unstaged files keep their entries.
    Update,
    /// The new set is exactly the staged files; the others are deleted after the commit.
    Replace,
}

/// One commit in preparation. [`Writer::stage`] may be called from several threads.
pub struct Writer {
    dir: PathBuf,
    mode: Mode,
    base: Manifest,
    staged: Mutex<Manifest>,
}

/// Starts a commit in `dir` (created if needed), after recovering an interrupted one.
pub fn begin(dir: &Path, mode: Mode) -> std::io::Result<Writer> {
    std::fs::create_dir_all(dir)?;
    recover(dir)?;
    let base = match manifest(dir) {
        Ok(m) => m,
        Err(SetError::NoManifest) => Manifest::new(),
        Err(SetError::Io(_, e)) => return Err(e),
        Err(e) => {
            return Err(std::io::Error::new(
                std::io::ErrorKind::InvalidData,
                e.to_string(),
            ))
        }
    };
    std::fs::create_dir(dir.join(STAGING))?;
    Ok(Writer {
        dir: dir.to_path_buf(),
        mode,
        base,
        staged: Mutex::new(Manifest::new()),
    })
}

impl Writer {
    /// The directory of the set.
    pub fn dir(&self) -> &Path {
        &self.dir
    }

    /// Stages `bytes` as member `name` (replacing an earlier staging of the same name).
    pub fn stage(&self, name: &str, bytes: &[u8]) -> std::io::Result<Entry> {
        check_name(name)?;
        write_atomic(&self.dir.join(STAGING).join(name), bytes)?;
        let entry = Entry::of(bytes);
        self.staged
            .lock()
            .unwrap_or_else(|p| p.into_inner())
            .insert(name.to_string(), entry);
        Ok(entry)
    }

    /// Commits the staged files: writes the manifest (the commit point), then moves them
    /// into place.
    pub fn commit(self) -> std::io::Result<Manifest> {
        let staged = self.staged.into_inner().unwrap_or_else(|p| p.into_inner());
        let mut next = match self.mode {
            Mode::Update => self.base.clone(),
            Mode::Replace => Manifest::new(),
        };
        next.extend(staged.iter().map(|(k, v)| (k.clone(), *v)));
        let dropped: Vec<&String> = self
            .base
            .keys()
            .filter(|n| !next.contains_key(*n))
            .collect();
        if !dropped.is_empty() {
            let list: String = dropped.iter().map(|n| format!("{n}\n")).collect();
            write_atomic(&self.dir.join(STAGING).join(DROPPED), list.as_bytes())?;
        }
        write_atomic(&self.dir.join(MANIFEST), render(&next).as_bytes())?;
        for name in staged.keys() {
            failpoint("set: before moving a committed file into place");
            std::fs::rename(self.dir.join(STAGING).join(name), self.dir.join(name))?;
        }
        for name in dropped {
            failpoint("set: before deleting a file of the previous set");
            match std::fs::remove_file(self.dir.join(name)) {
                Err(e) if e.kind() != std::io::ErrorKind::NotFound => return Err(e),
                _ => {}
            }
        }
        sync_dir(&self.dir)?;
        std::fs::remove_dir_all(self.dir.join(STAGING))?;
        sync_dir(&self.dir)?;
        Ok(next)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn read(dir: &Path, name: &str) -> Vec<u8> {
        std::fs::read(dir.join(name)).unwrap()
    }

    #[test]
    fn a_committed_set_verifies_and_an_update_keeps_the_unstaged_files() {
        let d = tempfile::tempdir().unwrap();
        let w = begin(d.path(), Mode::Update).unwrap();
        w.stage("a", b"1").unwrap();
        w.stage("b", b"2").unwrap();
        w.commit().unwrap();
        let w = begin(d.path(), Mode::Update).unwrap();
        w.stage("b", b"3").unwrap();
        let m = w.commit().unwrap();
        assert_eq!(m.len(), 2);
        assert_eq!(verify(d.path()).unwrap(), m);
        assert_eq!(read(d.path(), "a"), b"1");
        assert_eq!(read(d.path(), "b"), b"3");
        assert!(!d.path().join(STAGING).exists());
    }

    #[test]
    fn a_replacing_commit_deletes_the_files_of_the_old_set_only() {
        let d = tempfile::tempdir().unwrap();
        std::fs::write(d.path().join("mine.txt"), b"user file").unwrap();
        let w = begin(d.path(), Mode::Replace).unwrap();
        w.stage("a", b"1").unwrap();
        w.stage("b", b"2").unwrap();
        w.commit().unwrap();
        let w = begin(d.path(), Mode::Replace).unwrap();
        w.stage("c", b"3").unwrap();
        w.commit().unwrap();
        assert!(!d.path().join("a").exists() && !d.path().join("b").exists());
        assert_eq!(read(d.path(), "c"), b"3");
        assert_eq!(read(d.path(), "mine.txt"), b"user file");
    }

    #[test]
    fn an_uncommitted_staging_is_rolled_back_and_a_committed_one_rolled_forward() {
        let d = tempfile::tempdir().unwrap();
        let w = begin(d.path(), Mode::Update).unwrap();
        w.stage("a", b"old").unwrap();
        w.commit().unwrap();
        // Killed before the commit point: the staged file is dropped.
        let w = begin(d.path(), Mode::Update).unwrap();
        w.stage("a", b"new").unwrap();
        drop(w);
        recover(d.path()).unwrap();
        assert_eq!(read(d.path(), "a"), b"old");
        assert!(!d.path().join(STAGING).exists());
        // Killed after it (manifest written, file not yet moved): moved on recovery.
        let w = begin(d.path(), Mode::Update).unwrap();
        w.stage("a", b"new").unwrap();
        let mut m = manifest(d.path()).unwrap();
        m.insert("a".into(), Entry::of(b"new"));
        write_atomic(&d.path().join(MANIFEST), render(&m).as_bytes()).unwrap();
        drop(w);
        assert!(matches!(verify(d.path()), Err(SetError::Mismatch(_))));
        recover(d.path()).unwrap();
        assert_eq!(read(d.path(), "a"), b"new");
        verify(d.path()).unwrap();
    }

    #[test]
    fn the_members_a_landed_replacing_commit_drops_are_deleted_on_recovery() {
        let d = tempfile::tempdir().unwrap();
        let w = begin(d.path(), Mode::Replace).unwrap();
        w.stage("a", b"1").unwrap();
        w.stage("b", b"2").unwrap();
        w.commit().unwrap();
        // Killed after the commit point of a set {a}: `b` is still there.
        let w = begin(d.path(), Mode::Replace).unwrap();
        w.stage("a", b"3").unwrap();
        write_atomic(&d.path().join(STAGING).join(DROPPED), b"b\n").unwrap();
        let mut m = Manifest::new();
        m.insert("a".into(), Entry::of(b"3"));
        write_atomic(&d.path().join(MANIFEST), render(&m).as_bytes()).unwrap();
        drop(w);
        recover(d.path()).unwrap();
        assert_eq!(read(d.path(), "a"), b"3");
        assert!(!d.path().join("b").exists());
        // Killed before it: nothing is dropped.
        let w = begin(d.path(), Mode::Replace).unwrap();
        w.stage("c", b"4").unwrap();
        write_atomic(&d.path().join(STAGING).join(DROPPED), b"a\n").unwrap();
        drop(w);
        recover(d.path()).unwrap();
        assert_eq!(read(d.path(), "a"), b"3");
        assert!(!d.path().join("c").exists());
    }

    #[test]
    fn a_missing_or_altered_member_fails_verification() {
        let d = tempfile::tempdir().unwrap();
        let w = begin(d.path(), Mode::Update).unwrap();
        w.stage("a", b"1").unwrap();
        w.stage("b", b"2").unwrap();
        w.commit().unwrap();
        std::fs::write(d.path().join("a"), b"x").unwrap();
        assert!(matches!(verify(d.path()), Err(SetError::Mismatch(n)) if n == "a"));
        std::fs::write(d.path().join("a"), b"1").unwrap();
        std::fs::remove_file(d.path().join("b")).unwrap();
        assert!(matches!(verify(d.path()), Err(SetError::Missing(n)) if n == "b"));
        std::fs::write(d.path().join(MANIFEST), "nsvla.set/1\nzz 1 a\n").unwrap();
        assert!(matches!(verify(d.path()), Err(SetError::BadManifest(2))));
    }

    #[test]
    fn member_names_are_plain() {
        let d = tempfile::tempdir().unwrap();
        let w = begin(d.path(), Mode::Update).unwrap();
        for bad in ["", "..", "a/b", MANIFEST, STAGING] {
            assert!(w.stage(bad, b"x").is_err(), "{bad:?}");
        }
    }
}
