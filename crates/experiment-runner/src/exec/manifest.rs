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
    /// `git rev-parse HEAD` of the working directory, if any.
    pub git_revision: Option<String>,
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

/// The current git revision, if the working directory is in a git repository.
pub fn git_revision() -> Option<String> {
    let out = std::process::Command::new("git")
        .args(["rev-parse", "HEAD"])
        .stderr(std::process::Stdio::null())
        .output()
        .ok()?;
    out.status.success().then(|| String::from_utf8_lossy(&out.stdout).trim().to_string())
}

/// The host name.
pub fn host() -> String {
    std::fs::read_to_string("/etc/hostname")
        .ok()
        .map(|s| s.trim().to_string())
        .filter(|s| !s.is_empty())
        .or_else(|| std::env::var("HOSTNAME").ok())
        .unwrap_or_else(|| "unknown".into())
}

/// Now, UTC, as RFC 3339 with seconds.
pub fn now_rfc3339() -> String {
    let secs = std::time::SystemTime::now().duration_since(std::time::UNIX_EPOCH).map(|d| d.as_secs()).unwrap_or(0);
    let (days, rem) = (secs / 86_400, secs % 86_400);
    // Civil date from days since 1970-01-01 (Howard Hinnant's algorithm).
    let z = days as i64 + 719_468;
    let era = z.div_euclid(146_097);
    let doe = z.rem_euclid(146_097);
    let yoe = (doe - doe / 1460 + doe / 36_524 - doe / 146_096) / 365;
    let doy = doe - (365 * yoe + yoe / 4 - yoe / 100);
    let mp = (5 * doy + 2) / 153;
    let d = doy - (153 * mp + 2) / 5 + 1;
    let m = if mp < 10 { mp + 3 } else { mp - 9 };
    let y = yoe + era * 400 + i64::from(m <= 2);
    format!("{y:04}-{m:02}-{d:02}T{:02}:{:02}:{:02}Z", rem / 3600, rem % 3600 / 60, rem % 60)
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
