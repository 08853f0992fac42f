//! `manifest.json`: what a results directory holds: the experiment (its
//! text and hash), its seed and shard, whether the run finished, and the
//! files driftlock wrote there. It holds nothing that differs between two
//! runs of the same experiment (times, host, build and threads are in
//! `provenance.json`), so a regenerated reference result has the same
//! manifest to the byte.

use super::RunHead;
use anyhow::{Context, Result};
use serde::{Deserialize, Serialize};
use sha2::{Digest, Sha256};
use std::path::Path;

/// The manifest's file name.
pub const MANIFEST_FILE: &str = "manifest.json";

/// Where a directory's run stands.
#[derive(Debug, Clone, Copy, Serialize, Deserialize, PartialEq, Eq, Default)]
#[serde(rename_all = "snake_case")]
pub enum Status {
    /// Being written, or interrupted: its tables may lack units.
    #[default]
    Running,
    /// Every unit is in every table, and everything derived from them is written.
    Finished,
}

/// The manifest of one experiment's output directory.
#[derive(Debug, Clone, Serialize, Deserialize, PartialEq)]
pub struct Manifest {
    /// Experiment name.
    pub experiment: String,
    /// Its kind (`lock-in`, `mapping`, `walk`; `map` for `driftlock map`).
    pub kind: String,
    /// Where the experiment file was read from (`<embedded:...>` for the default suite).
    pub experiment_file: String,
    /// The experiment file's text.
    pub experiment_text: String,
    /// SHA-256 of the text and the `--quick` flag: what identifies the experiment.
    pub experiment_sha256: String,
    /// Whether `--quick` shrank the experiment.
    pub quick: bool,
    /// Experiment seed.
    pub seed: u64,
    /// `K/N` when sharded.
    pub shard: Option<String>,
    /// Shards merged into this directory, if it is a merge.
    #[serde(default)]
    pub merged_from: Vec<String>,
    /// Units of work (trials, runs) in this directory: this shard's share when sharded.
    #[serde(alias = "trials")]
    pub units: u64,
    /// Units of work of the whole experiment.
    #[serde(default)]
    pub units_total: u64,
    /// Whether the run finished.
    #[serde(default)]
    pub status: Status,
    /// Every file driftlock wrote in the directory (paths relative to it,
    /// sorted), this manifest aside: the only files a rerun or `--force`
    /// removes.
    #[serde(default)]
    pub outputs: Vec<String>,
    /// An older driftlock's end time (read only, to tell an older finished
    /// run from an interrupted one).
    #[serde(default, skip_serializing)]
    pub finished: Option<String>,
}

/// SHA-256 of an experiment text and its quick flag, hex.
pub fn experiment_hash(text: &str, quick: bool) -> String {
    let mut h = Sha256::new();
    h.update(text.as_bytes());
    h.update(if quick { &b"\nquick=true"[..] } else { &b"\nquick=false"[..] });
    hex(&h.finalize())
}

/// Bytes as lower-case hex.
pub fn hex(bytes: &[u8]) -> String {
    bytes.iter().map(|b| format!("{b:02x}")).collect()
}

impl Manifest {
    /// The manifest of a run of the experiment `head`, identified by
    /// `hash`, `units` of its `units_total` units of work in this
    /// directory, sharded as `shard` (`K/N`).
    pub fn begin(
        head: &RunHead<'_>,
        hash: String,
        quick: bool,
        shard: Option<String>,
        units: u64,
        units_total: u64,
    ) -> Manifest {
        Manifest {
            experiment: head.name.to_string(),
            kind: head.kind.to_string(),
            experiment_file: head.source.to_string(),
            experiment_text: head.text.to_string(),
            experiment_sha256: hash,
            quick,
            seed: head.seed,
            shard,
            merged_from: Vec::new(),
            units,
            units_total,
            status: Status::Running,
            outputs: Vec::new(),
            finished: None,
        }
    }

    /// Whether the run finished (every unit in every table).
    pub fn is_finished(&self) -> bool {
        self.status == Status::Finished || self.finished.as_deref().is_some_and(|f| !f.is_empty())
    }

    /// The first 12 digits of the experiment's hash, for messages.
    pub fn short_hash(&self) -> &str {
        &self.experiment_sha256[..self.experiment_sha256.len().min(12)]
    }

    /// Reads `dir/manifest.json`, `None` when absent.
    pub fn read(dir: &Path) -> Result<Option<Manifest>> {
        let p = dir.join(MANIFEST_FILE);
        match super::input::read_optional(&p, super::input::MAX_MANIFEST_BYTES, "a manifest")? {
            None => Ok(None),
            Some(bytes) => Ok(Some(
                serde_json::from_slice(&bytes).with_context(|| format!("{}: not a driftlock manifest", p.display()))?,
            )),
        }
    }

    /// Writes `dir/manifest.json` atomically.
    pub fn write(&self, dir: &Path) -> Result<()> {
        super::output::write_atomic(&dir.join(MANIFEST_FILE), (serde_json::to_string_pretty(self)? + "\n").as_bytes())
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn hash_depends_on_text_and_quick() {
        assert_ne!(experiment_hash("a", false), experiment_hash("a", true));
        assert_ne!(experiment_hash("a", false), experiment_hash("b", false));
        assert_eq!(experiment_hash("a", false).len(), 64);
    }

    #[test]
    fn an_older_manifest_reads_with_its_end_time_as_the_status() {
        let old = r#"{"experiment":"x","kind":"lock-in","experiment_file":"x.toml","experiment_text":"","experiment_sha256":"ab","quick":false,"seed":1,"shard":null,"trials":4,"started":"t0","finished":"t1","host":"h"}"#;
        let m: Manifest = serde_json::from_str(old).unwrap();
        assert!(m.is_finished());
        assert_eq!(m.units, 4);
        let running: Manifest = serde_json::from_str(&old.replace("\"t1\"", "\"\"")).unwrap();
        assert!(!running.is_finished());
        assert!(!serde_json::to_string(&m).unwrap().contains("finished\":\"t1"), "the old field is not written");
    }
}
