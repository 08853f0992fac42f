//! The executor: one loop for every experiment kind, as argmin's `Executor`
//! owns a solver's loop. A kind says what its units of work are, how one
//! unit becomes typed rows and what it writes at the end
//! ([`ExperimentKind`]); [`execute`] owns the output directory, the
//! manifest, resume, shards, the thread pool, progress and the sorted table.

pub mod format;
pub mod manifest;
pub mod output;
pub mod progress;
pub mod table;

use anyhow::{bail, Context, Result};
use manifest::{experiment_hash, Manifest};
use progress::Progress;
use rayon::prelude::*;
use serde::de::DeserializeOwned;
use serde::Serialize;
use std::collections::BTreeMap;
use std::path::{Path, PathBuf};
use std::sync::Mutex;

/// `K/N`: run units whose index is `K-1` modulo `N`.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct Shard {
    /// 1-based shard number.
    pub k: u64,
    /// Number of shards.
    pub n: u64,
}

impl Shard {
    /// Parses `K/N` with `1 <= K <= N`.
    pub fn parse(text: &str) -> Result<Self> {
        let bad = || anyhow::anyhow!("--shard `{text}`: must be K/N with 1 <= K <= N, e.g. 1/2");
        let (k, n) = text.split_once('/').ok_or_else(bad)?;
        let (k, n): (u64, u64) = (k.trim().parse().map_err(|_| bad())?, n.trim().parse().map_err(|_| bad())?);
        if k == 0 || n == 0 || k > n {
            return Err(bad());
        }
        Ok(Shard { k, n })
    }

    /// Whether unit `index` belongs to this shard.
    pub fn owns(&self, index: u64) -> bool {
        index % self.n == self.k - 1
    }
}

/// How to run.
#[derive(Debug, Clone)]
pub struct RunOptions {
    /// Parent of the results directories.
    pub out: PathBuf,
    /// Worker threads (default: all cores).
    pub threads: Option<usize>,
    /// Run only one shard.
    pub shard: Option<Shard>,
    /// Complete an interrupted run.
    pub resume: bool,
    /// Overwrite a directory holding a different experiment.
    pub force: bool,
    /// Shrink to a smoke run.
    pub quick: bool,
}

impl RunOptions {
    /// The number of worker threads: `threads`, else every core.
    pub fn thread_count(&self) -> usize {
        self.threads.unwrap_or_else(|| std::thread::available_parallelism().map(|n| n.get()).unwrap_or(1))
    }
}

/// What the manifest records of the experiment being run.
#[derive(Debug, Clone, Copy)]
pub struct RunHead<'a> {
    /// Experiment name.
    pub name: &'a str,
    /// Its kind (`lock-in`, `mapping`).
    pub kind: &'a str,
    /// Where it was read from (a path or `<embedded:...>`).
    pub source: &'a str,
    /// The file's text.
    pub text: &'a str,
    /// The experiment seed.
    pub seed: u64,
}

/// An experiment kind as the executor runs it: numbered units of work, each
/// of which becomes rows of one table, and what is written once every unit
/// is done.
pub trait ExperimentKind: Sync {
    /// One row of the table.
    type Row: Serialize + DeserializeOwned + Clone + Send;

    /// The table's file name (`trials.csv`).
    fn table(&self) -> &'static str;

    /// The table's header (the row type's field names, in order).
    fn header(&self) -> Vec<String>;

    /// What a unit is called in progress lines (`trials`, `runs`).
    fn unit_name(&self) -> &'static str;

    /// Number of units; they are numbered `0..units()`.
    fn units(&self) -> u64;

    /// Rows a complete unit has.
    fn rows_per_unit(&self) -> usize;

    /// Which unit a row belongs to and its place within the unit
    /// (`0..rows_per_unit()`): the table's sort order.
    fn row_key(&self, row: &Self::Row) -> (u64, usize);

    /// Runs unit `index` (the same rows whatever thread or order runs it).
    fn run_unit(&self, index: u64) -> Result<Vec<Self::Row>>;

    /// Writes what derives from the complete table (summaries, plots, report).
    fn finish(&self, dir: &Path, rows: &[Self::Row]) -> Result<()>;
}

/// Runs `kind` into `dir`: every unit of this shard not already complete
/// (with `--resume`), in parallel, appending each unit's rows as it
/// finishes, then the sorted table and [`ExperimentKind::finish`]. Returns
/// the number of units run now.
pub fn execute<K: ExperimentKind>(kind: &K, head: &RunHead<'_>, dir: &Path, opts: &RunOptions) -> Result<u64> {
    let hash = experiment_hash(head.text, opts.quick);
    let mine: Vec<u64> = (0..kind.units()).filter(|&i| opts.shard.is_none_or(|s| s.owns(i))).collect();
    std::fs::create_dir_all(dir).with_context(|| format!("cannot create {}", dir.display()))?;
    let table_path = dir.join(kind.table());
    let header = kind.header();
    let resumed = prepare_dir(dir, &hash, opts)?;
    let done = if resumed { complete_units(kind, table::read_rows(&table_path, &header)?) } else { BTreeMap::new() };
    let threads = opts.thread_count();
    let mut manifest = Manifest::begin(head, hash, opts, threads, mine.len() as u64);
    manifest.write(dir)?;
    // Rewrite what is complete (dropping torn or partial units), then append.
    table::write_all(&table_path, &header, &done.values().flatten().cloned().collect::<Vec<_>>())?;
    let todo: Vec<u64> = mine.iter().copied().filter(|i| !done.contains_key(i)).collect();
    let appender = Mutex::new(table::Appender::open(&table_path)?);
    let progress = Progress::new(head.name, kind.unit_name(), mine.len() as u64, (mine.len() - todo.len()) as u64);
    let pool = rayon::ThreadPoolBuilder::new().num_threads(threads).build().context("cannot start worker threads")?;
    pool.install(|| {
        todo.par_iter().try_for_each(|&i| -> Result<()> {
            let rows = kind.run_unit(i)?;
            appender.lock().unwrap_or_else(|e| e.into_inner()).append(&rows)?;
            progress.inc();
            Ok(())
        })
    })?;
    progress.finish();
    drop(appender);
    let rows = sorted_complete(kind, table::read_rows(&table_path, &header)?);
    table::write_all(&table_path, &header, &rows)?;
    kind.finish(dir, &rows)?;
    manifest.finished = manifest::now_rfc3339();
    manifest.write(dir)?;
    Ok(todo.len() as u64)
}

/// The complete units among `rows` (a row for every place, once each), by unit.
pub fn complete_units<K: ExperimentKind>(kind: &K, rows: Vec<K::Row>) -> BTreeMap<u64, Vec<K::Row>> {
    let per = kind.rows_per_unit();
    let mut by_unit: BTreeMap<u64, BTreeMap<usize, K::Row>> = BTreeMap::new();
    for r in rows {
        let (unit, place) = kind.row_key(&r);
        by_unit.entry(unit).or_default().insert(place, r);
    }
    by_unit
        .into_iter()
        .filter(|(_, m)| m.len() == per && m.keys().all(|&k| k < per))
        .map(|(u, m)| (u, m.into_values().collect()))
        .collect()
}

/// The rows of the complete units, sorted by unit and place.
pub fn sorted_complete<K: ExperimentKind>(kind: &K, rows: Vec<K::Row>) -> Vec<K::Row> {
    complete_units(kind, rows).into_values().flatten().collect()
}

/// The files a run writes directly in its directory (removed before a fresh run).
const RESULT_FILES: &[&str] = &[
    "trials.csv",
    "summary.csv",
    "manifest.json",
    "report.md",
    "cells.csv",
    "summary.json",
    "runs.csv",
    "claims.json",
    "scans.csv",
    "map.csv",
];

/// Prepares `dir` for a run identified by `hash`: refuses a directory
/// holding another experiment unless `--force`; with `--resume` and the
/// same experiment keeps what is there (returns true); otherwise clears
/// earlier results.
pub fn prepare_dir(dir: &Path, hash: &str, opts: &RunOptions) -> Result<bool> {
    if let Some(m) = Manifest::read(dir).ok().flatten() {
        if m.experiment_sha256 != hash && !opts.force {
            bail!(
                "{} holds a different experiment (`{}`, sha256 {}…); use --force to overwrite it or --out for another place",
                dir.display(),
                m.experiment,
                &m.experiment_sha256[..12]
            );
        }
        if m.experiment_sha256 == hash && opts.resume {
            return Ok(true);
        }
    } else if dir.exists() && std::fs::read_dir(dir).map(|mut d| d.next().is_some()).unwrap_or(false) && !opts.force {
        bail!("{} exists and is not a driftlock results directory; use --force or another --out", dir.display());
    }
    if dir.exists() {
        for name in RESULT_FILES {
            let _ = std::fs::remove_file(dir.join(name));
        }
        let _ = std::fs::remove_dir_all(dir.join("plots"));
    }
    Ok(false)
}
