//! Plumbing that every nsvla crate shares, written once:
//!
//! - [`fs`]: atomic file writes (a temporary file in the target's directory, flushed to
//!   disk, renamed over the target, the directory synced);
//! - [`unit`]: a set of files in one directory written as one unit (staged, a manifest
//!   renamed into place as the commit point, recovery of an interrupted commit);
//! - [`hash`]: FNV-1a 64, the project's content hash (demo checksums, checkpoint weight
//!   hashes, symbol seeds of the frozen encoder, episode seeds, the stdlib cache key);
//! - [`par`]: an ordered parallel map over a fixed number of worker threads.
//!
//! Nothing here knows about diagnostics, scenes or plans: callers map `std::io::Error`
//! into their own diagnostics.

pub mod fs;
pub mod hash;
pub mod par;
pub mod unit;
