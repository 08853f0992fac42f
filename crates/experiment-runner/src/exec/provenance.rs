//! `provenance.json`: when, where and by which build a results directory
//! was written. Kept apart from `manifest.json` (what was run), so that the
//! manifest of a deterministic run is the same bytes on every machine and
//! a committed reference result stays unmodified when it is regenerated;
//! results directories that are committed ignore this file in git.

use anyhow::{Context, Result};
use serde::{Deserialize, Serialize};
use std::path::Path;

/// The provenance file's name.
pub const PROVENANCE_FILE: &str = "provenance.json";

/// When, where and by which build a directory was written.
#[derive(Debug, Clone, Serialize, Deserialize, PartialEq, Default)]
pub struct Provenance {
    /// driftlock's version.
    pub driftlock_version: String,
    /// The git revision driftlock was built from (at build time), if known.
    pub git_revision: Option<String>,
    /// Whether that source tree had uncommitted changes when it was built.
    pub git_dirty: Option<bool>,
    /// Host name.
    pub host: String,
    /// Worker threads.
    pub threads: usize,
    /// The command line.
    pub command: String,
    /// Start time, UTC, RFC 3339.
    pub started: String,
    /// End time, UTC, RFC 3339 (empty while running).
    pub finished: String,
}

/// A value vergen recorded at build time, unless it is a placeholder
/// (a build outside a git checkout).
fn built(value: Option<&'static str>) -> Option<&'static str> {
    value.filter(|v| !v.is_empty() && !v.starts_with("VERGEN_"))
}

/// The git revision driftlock was built from.
pub fn git_revision() -> Option<String> {
    built(option_env!("VERGEN_GIT_SHA")).map(String::from)
}

/// Whether the tree driftlock was built from had uncommitted changes.
pub fn git_dirty() -> Option<bool> {
    built(option_env!("VERGEN_GIT_DIRTY")).and_then(|v| v.parse().ok())
}

/// The host name.
pub fn host() -> String {
    gethostname::gethostname().to_string_lossy().trim().to_string()
}

/// Now, UTC, as RFC 3339 with seconds.
pub fn now_rfc3339() -> String {
    jiff::Timestamp::now().strftime("%Y-%m-%dT%H:%M:%SZ").to_string()
}

/// The process's command line, lossily decoded (an argument that is not
/// UTF-8 is shown with replacement characters, never a panic).
pub fn command_line() -> String {
    std::env::args_os().map(|a| a.to_string_lossy().into_owned()).collect::<Vec<_>>().join(" ")
}

impl Provenance {
    /// The provenance of a write starting now on `threads` threads.
    pub fn begin(threads: usize) -> Provenance {
        Provenance {
            driftlock_version: env!("CARGO_PKG_VERSION").into(),
            git_revision: git_revision(),
            git_dirty: git_dirty(),
            host: host(),
            threads,
            command: command_line(),
            started: now_rfc3339(),
            finished: String::new(),
        }
    }

    /// Reads `dir/provenance.json`, `None` when absent or unreadable (it is
    /// informative: nothing a run decides depends on it but merge's build check).
    pub fn read(dir: &Path) -> Option<Provenance> {
        let bytes = super::input::read_limited(&dir.join(PROVENANCE_FILE), 1 << 20, "a provenance file").ok()?;
        serde_json::from_slice(&bytes).ok()
    }

    /// Writes `dir/provenance.json` atomically.
    pub fn write(&self, dir: &Path) -> Result<()> {
        let text = serde_json::to_string_pretty(self).context("a provenance file")? + "\n";
        super::output::write_atomic(&dir.join(PROVENANCE_FILE), text.as_bytes())
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn rfc3339_has_the_right_shape() {
        let t = now_rfc3339();
        assert_eq!(t.len(), 20, "{t}");
        assert!(t.starts_with("20") && t.ends_with('Z'));
    }
}
