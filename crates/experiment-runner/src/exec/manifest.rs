//! `manifest.json`: what was run, by which build, where and when.

use super::{RunHead, RunOptions};
use anyhow::{Context, Result};
use serde::{Deserialize, Serialize};
use sha2::{Digest, Sha256};
use std::path::Path;

/// The manifest of one experiment's output directory.
#[derive(Debug, Clone, Serialize, Deserialize, PartialEq)]
pub struct Manifest {
    /// Experiment name.
    pub experiment: String,
    /// `lock-in` or `mapping`.
    pub kind: String,
    /// Where the experiment file was read from (`<embedded>` for the default suite).
    pub experiment_file: String,
    /// The experiment file's text.
    pub experiment_text: String,
    /// SHA-256 of the text and the `--quick` flag: what identifies the experiment.
    pub experiment_sha256: String,
    /// Whether `--quick` shrank the experiment.
    pub quick: bool,
    /// Experiment seed.
    pub seed: u64,
    /// The git revision driftlock was built from (at build time), if known.
    pub git_revision: Option<String>,
    /// Whether that source tree had uncommitted changes when it was built.
    #[serde(default)]
    pub git_dirty: Option<bool>,
    /// driftlock's version.
    pub driftlock_version: String,
    /// Worker threads.
    pub threads: usize,
    /// `K/N` when sharded.
    pub shard: Option<String>,
    /// Shards merged into this directory, if it is a merge.
    #[serde(default)]
    pub merged_from: Vec<String>,
    /// Start time, UTC, RFC 3339.
    pub started: String,
    /// End time, UTC, RFC 3339 (empty while running).
    pub finished: String,
    /// Host name.
    pub host: String,
    /// Trials in this directory (this shard's share when sharded).
    pub trials: u64,
}

/// SHA-256 of an experiment text and its quick flag, hex.
pub fn experiment_hash(text: &str, quick: bool) -> String {
    let mut h = Sha256::new();
    h.update(text.as_bytes());
    h.update(if quick { &b"\nquick=true"[..] } else { &b"\nquick=false"[..] });
    h.finalize().iter().map(|b| format!("{b:02x}")).collect()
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

impl Manifest {
    /// The manifest of a run starting now: the experiment `head`, identified
    /// by `hash`, run with `opts` on `threads` threads, `units` units of work
    /// in this directory.
    pub fn begin(head: &RunHead<'_>, hash: String, opts: &RunOptions, threads: usize, units: u64) -> Manifest {
        Manifest {
            experiment: head.name.to_string(),
            kind: head.kind.to_string(),
            experiment_file: head.source.to_string(),
            experiment_text: head.text.to_string(),
            experiment_sha256: hash,
            quick: opts.quick,
            seed: head.seed,
            git_revision: git_revision(),
            git_dirty: git_dirty(),
            driftlock_version: env!("CARGO_PKG_VERSION").into(),
            threads,
            shard: opts.shard.map(|s| format!("{}/{}", s.k, s.n)),
            merged_from: Vec::new(),
            started: now_rfc3339(),
            finished: String::new(),
            host: host(),
            trials: units,
        }
    }

    /// Reads `dir/manifest.json`, `None` when absent.
    pub fn read(dir: &Path) -> Result<Option<Manifest>> {
        let p = dir.join("manifest.json");
        match std::fs::read_to_string(&p) {
            Ok(t) => Ok(Some(
                serde_json::from_str(&t).with_context(|| format!("{}: not a driftlock manifest", p.display()))?,
            )),
            Err(e) if e.kind() == std::io::ErrorKind::NotFound => Ok(None),
            Err(e) => Err(e).with_context(|| format!("cannot read {}", p.display())),
        }
    }

    /// Writes `dir/manifest.json` atomically.
    pub fn write(&self, dir: &Path) -> Result<()> {
        super::output::write_atomic(&dir.join("manifest.json"), (serde_json::to_string_pretty(self)? + "\n").as_bytes())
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

    #[test]
    fn hash_depends_on_text_and_quick() {
        assert_ne!(experiment_hash("a", false), experiment_hash("a", true));
        assert_ne!(experiment_hash("a", false), experiment_hash("b", false));
        assert_eq!(experiment_hash("a", false).len(), 64);
    }
}
