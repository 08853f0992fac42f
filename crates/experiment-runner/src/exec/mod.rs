//! The executor: one loop for every experiment kind, as argmin's `Executor`
//! owns a solver's loop. A kind says what its units of work are, how one
//! unit becomes typed rows and what it writes at the end
//! ([`ExperimentKind`]); [`execute`] owns the output directory, the
//! manifest, resume, shards, the thread pool, progress and the sorted table.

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

/// What one unit of work produced: rows of the table, and rows of the
/// detail table (for kinds that have one).
#[derive(Debug, Clone)]
pub struct UnitRows<R, D> {
    /// Rows of the main table; a unit is complete when all of them are written.
    pub rows: Vec<R>,
    /// Rows of the detail table (long format: one per scan, say).
    pub details: Vec<D>,
}

/// The detail type of a kind without a detail table.
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq, Serialize, serde::Deserialize)]
#[allow(dead_code)] // every kind so far has a detail table
pub struct NoDetail;

/// An experiment kind as the executor runs it: numbered units of work, each
/// of which becomes rows of one table (and optionally of a second, long
/// detail table), and what is written once every unit is done.
pub trait ExperimentKind: Sync {
    /// One row of the table.
    type Row: Serialize + DeserializeOwned + Clone + Send;

    /// One row of the detail table ([`NoDetail`] for none).
    type Detail: Serialize + DeserializeOwned + Clone + Send;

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

    /// The detail table's file name and header, if the kind has one.
    fn detail(&self) -> Option<(&'static str, Vec<String>)> {
        None
    }

    /// Which unit a detail row belongs to and its place within the unit (its sort order).
    fn detail_key(&self, _detail: &Self::Detail) -> (u64, usize) {
        (0, 0)
    }

    /// Runs unit `index` (the same rows whatever thread or order runs it).
    fn run_unit(&self, index: u64) -> Result<UnitRows<Self::Row, Self::Detail>>;

    /// Writes what derives from the complete tables (summaries, plots, report).
    fn finish(&self, dir: &Path, rows: &[Self::Row], details: &[Self::Detail]) -> Result<()>;
}

/// The rows of both tables of a directory, complete units only, sorted.
pub struct Tables<R, D> {
    /// Main rows by unit.
    pub rows: BTreeMap<u64, Vec<R>>,
    /// Detail rows of the complete units, sorted by their key.
    pub details: Vec<D>,
}

/// Reads both tables of `dir` and keeps the complete units.
pub fn read_tables<K: ExperimentKind>(kind: &K, dir: &Path) -> Result<Tables<K::Row, K::Detail>> {
    let rows = complete_units(kind, table::read_rows(&dir.join(kind.table()), &kind.header())?);
    let details = match kind.detail() {
        None => Vec::new(),
        Some((file, header)) => details_of(kind, table::read_rows(&dir.join(file), &header)?, &rows),
    };
    Ok(Tables { rows, details })
}

/// The detail rows of the units in `complete`, once each, sorted by key.
pub fn details_of<K: ExperimentKind, R>(
    kind: &K,
    details: Vec<K::Detail>,
    complete: &BTreeMap<u64, R>,
) -> Vec<K::Detail> {
    let mut by_key: BTreeMap<(u64, usize), K::Detail> = BTreeMap::new();
    for d in details {
        let key = kind.detail_key(&d);
        if complete.contains_key(&key.0) {
            by_key.insert(key, d);
        }
    }
    by_key.into_values().collect()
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
    let done = if resumed { read_tables(kind, dir)? } else { Tables { rows: BTreeMap::new(), details: Vec::new() } };
    let threads = opts.thread_count();
    let mut manifest = Manifest::begin(head, hash, opts, threads, mine.len() as u64);
    manifest.write(dir)?;
    // Rewrite what is complete (dropping torn or partial units), then append:
    // a unit's details first, its rows last, so that rows mark it complete.
    let detail = kind.detail().map(|(file, h)| (dir.join(file), h));
    if let Some((path, h)) = &detail {
        table::write_all(path, h, &done.details)?;
    }
    table::write_all(&table_path, &header, &done.rows.values().flatten().cloned().collect::<Vec<_>>())?;
    let todo: Vec<u64> = mine.iter().copied().filter(|i| !done.rows.contains_key(i)).collect();
    let appender = Mutex::new(table::Appender::open(&table_path)?);
    let detail_appender = detail.as_ref().map(|(p, _)| table::Appender::open(p)).transpose()?.map(Mutex::new);
    let progress = Progress::new(head.name, kind.unit_name(), mine.len() as u64, (mine.len() - todo.len()) as u64);
    let pool = rayon::ThreadPoolBuilder::new().num_threads(threads).build().context("cannot start worker threads")?;
    pool.install(|| {
        todo.par_iter().try_for_each(|&i| -> Result<()> {
            let unit = kind.run_unit(i)?;
            if let Some(d) = &detail_appender {
                d.lock().unwrap_or_else(|e| e.into_inner()).append(&unit.details)?;
            }
            appender.lock().unwrap_or_else(|e| e.into_inner()).append(&unit.rows)?;
            progress.inc();
            Ok(())
        })
    })?;
    progress.finish();
    drop(appender);
    drop(detail_appender);
    let tables = read_tables(kind, dir)?;
    let rows: Vec<K::Row> = tables.rows.into_values().flatten().collect();
    table::write_all(&table_path, &header, &rows)?;
    if let Some((path, h)) = &detail {
        table::write_all(path, h, &tables.details)?;
    }
    kind.finish(dir, &rows, &tables.details)?;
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
    "cell_errors.csv",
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
