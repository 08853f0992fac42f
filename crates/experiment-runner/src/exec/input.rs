//! Bounded reads of everything the runner reads back (experiment files,
//! manifests, result tables, reports): each with a size limit checked from
//! the file's metadata before reading, and enforced while reading a pipe or
//! a device ([`terrain_sim::input::read_limited`]).

use anyhow::{Context, Result};
use std::path::Path;

/// The most bytes an experiment file may have.
pub const MAX_EXPERIMENT_BYTES: u64 = 4 << 20;

/// The most bytes a manifest may have (it holds the experiment's text and
/// the list of files written).
pub const MAX_MANIFEST_BYTES: u64 = 64 << 20;

/// Reads `path` (a file that is `what`), at most `limit` bytes; the error
/// names the file.
pub fn read_limited(path: &Path, limit: u64, what: &str) -> Result<Vec<u8>> {
    terrain_sim::input::read_limited(path, limit, what).with_context(|| path.display().to_string())
}

/// [`read_limited`], as UTF-8 text.
pub fn read_text_limited(path: &Path, limit: u64, what: &str) -> Result<String> {
    terrain_sim::input::read_text_limited(path, limit, what).with_context(|| path.display().to_string())
}

/// [`read_limited`], or `None` when the file does not exist.
pub fn read_optional(path: &Path, limit: u64, what: &str) -> Result<Option<Vec<u8>>> {
    match terrain_sim::input::read_limited(path, limit, what) {
        Ok(b) => Ok(Some(b)),
        Err(terrain_sim::input::InputError::Io(e)) if e.kind() == std::io::ErrorKind::NotFound => Ok(None),
        Err(e) => Err(e).with_context(|| path.display().to_string()),
    }
}
