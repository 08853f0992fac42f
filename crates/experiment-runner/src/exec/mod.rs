//! The executor: one loop for every experiment kind, as argmin's `Executor`
//! owns a solver's loop. A kind says what its units of work are, how one
//! unit becomes typed rows and what it writes at the end
//! ([`ExperimentKind`]); [`execute`] owns the output directory, the
//! manifest, resume, shards, the thread pool, progress and the sorted table.

pub mod limits;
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
    /// Parses `K/N` with `1 <= K <= N`, or `slurm`: the shard of this task
    /// of a SLURM array job ([`Shard::from_slurm`]).
    pub fn parse_arg(text: &str) -> Result<Self> {
        if text.trim() == "slurm" {
            return Shard::from_slurm(|k| std::env::var(k).ok());
        }
        Shard::parse(text)
    }

    /// The shard of a SLURM array task: `K = SLURM_ARRAY_TASK_ID -
    /// SLURM_ARRAY_TASK_MIN + 1` of `N = SLURM_ARRAY_TASK_COUNT` (an array
    /// `--array=1-N` gives shard `ID/N`); the array must be contiguous.
    /// `var` reads the environment.
    pub fn from_slurm(var: impl Fn(&str) -> Option<String>) -> Result<Self> {
        let get = |name: &str| -> Result<u64> {
            let v = var(name).with_context(|| {
                format!("--shard slurm: {name} is not set (not a task of a SLURM array job); give --shard K/N instead")
            })?;
            v.trim().parse().map_err(|_| anyhow::anyhow!("--shard slurm: {name} = {v:?} is not a task number"))
        };
        let (id, count) = (get("SLURM_ARRAY_TASK_ID")?, get("SLURM_ARRAY_TASK_COUNT")?);
        let min = if var("SLURM_ARRAY_TASK_MIN").is_some() { get("SLURM_ARRAY_TASK_MIN")? } else { 1 };
        if min > 1 {
            bail!(
                "--shard slurm: the array starts at task {min} (a part of an array, or a task resubmitted alone): it cannot tell its shard; give --shard {id}/N"
            );
        }
        if let Some(max) = var("SLURM_ARRAY_TASK_MAX") {
            let max: u64 = max
                .trim()
                .parse()
                .map_err(|_| anyhow::anyhow!("--shard slurm: SLURM_ARRAY_TASK_MAX = {max:?} is not a task number"))?;
            if max.checked_sub(min).and_then(|d| d.checked_add(1)) != Some(count) {
                bail!("--shard slurm: the array {min}-{max} has {count} tasks, not one per id: use a contiguous --array=1-N");
            }
        }
        if count == 0 || id < min || id - min >= count {
            bail!("--shard slurm: task {id} is not in the array's {count} tasks from {min}");
        }
        Ok(Shard { k: id - min + 1, n: count })
    }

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
    /// The number of worker threads: `threads`, else every core (at most
    /// [`limits::MAX_THREADS`]).
    pub fn thread_count(&self) -> usize {
        self.threads.unwrap_or_else(|| {
            std::thread::available_parallelism().map(|n| n.get()).unwrap_or(1).min(limits::MAX_THREADS)
        })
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
///
/// The directory is locked ([`output::DirLock`]) from before it is read
/// until everything is written: a second run or resume on it is refused at
/// once.
pub fn execute<K: ExperimentKind>(kind: &K, head: &RunHead<'_>, dir: &Path, opts: &RunOptions) -> Result<u64> {
    limits::check_units(u128::from(kind.units()), kind.rows_per_unit() as u128, "")?;
    let threads = opts.thread_count();
    limits::check_threads(threads)?;
    let hash = experiment_hash(head.text, opts.quick);
    let mine: Vec<u64> = (0..kind.units()).filter(|&i| opts.shard.is_none_or(|s| s.owns(i))).collect();
    // A file where a directory must go is bad input, not a failure to write.
    if let Some(file) = dir.ancestors().find(|a| a.exists() && !a.is_dir()) {
        bail!("cannot create {}: {} is a file, not a directory", dir.display(), file.display());
    }
    std::fs::create_dir_all(dir)
        .context(crate::RuntimeFailure)
        .with_context(|| format!("cannot create {}", dir.display()))?;
    let lock = output::DirLock::acquire(dir)?;
    if let Some(stale) = &lock.stale {
        eprintln!("driftlock: {}: taking over the lock of a run that is no longer running ({stale})", dir.display());
    }
    let table_path = dir.join(kind.table());
    let header = kind.header();
    let resumed = prepare_dir(dir, &hash, opts, kind.table())?;
    let mut done =
        if resumed { read_tables(kind, dir)? } else { Tables { rows: BTreeMap::new(), details: Vec::new() } };
    // Only this shard's units of this plan count as done.
    done.rows.retain(|&u, _| u < kind.units() && opts.shard.is_none_or(|s| s.owns(u)));
    done.details = details_of(kind, std::mem::take(&mut done.details), &done.rows);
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
    // No more threads than units left: the rows do not depend on it.
    let pool = rayon::ThreadPoolBuilder::new()
        .num_threads(threads.min(todo.len()).max(1))
        .build()
        .context("cannot start worker threads")
        .context(crate::RuntimeFailure)?;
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
    drop(lock);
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

/// Merges the tables of shard directories `dirs` (each with its manifest)
/// into `out` and writes the kind's outputs from them; returns the number
/// of units. Every shard must hold every unit it owns, complete (a shard
/// missing some is refused, naming it and its table: resume it first),
/// and no unit may be in two directories. Nothing is written unless all
/// of that holds.
pub fn merge<K: ExperimentKind>(kind: &K, dirs: &[PathBuf], out: &Path) -> Result<u64> {
    let mut rows = BTreeMap::new();
    let mut details = Vec::new();
    for d in dirs {
        let shard = match Manifest::read(d)?.and_then(|m| m.shard) {
            Some(text) => {
                Some(Shard::parse(&text).with_context(|| format!("{}/manifest.json: bad `shard`", d.display()))?)
            }
            None => None,
        };
        let t = read_tables(kind, d)?;
        let owned: Vec<u64> = (0..kind.units()).filter(|&u| shard.is_none_or(|s| s.owns(u))).collect();
        let missing: Vec<u64> = owned.iter().copied().filter(|u| !t.rows.contains_key(u)).collect();
        if !missing.is_empty() {
            bail!(
                "{}: {} of the {} {} of {} are missing or incomplete (first: {}); complete it with `driftlock run ... --resume` before merging",
                d.join(kind.table()).display(),
                missing.len(),
                owned.len(),
                kind.unit_name(),
                shard.map_or("the whole experiment".to_string(), |s| format!("shard {}/{}", s.k, s.n)),
                missing[0]
            );
        }
        for (unit, r) in t.rows {
            if unit >= kind.units() || shard.is_some_and(|s| !s.owns(unit)) {
                continue;
            }
            if rows.insert(unit, r).is_some() {
                bail!(
                    "trial {unit} appears in more than one shard ({}); were the same shards given twice?",
                    d.display()
                );
            }
        }
        details.extend(t.details);
    }
    let details = details_of(kind, details, &rows);
    let units = rows.len() as u64;
    let rows: Vec<K::Row> = rows.into_values().flatten().collect();
    std::fs::create_dir_all(out)
        .with_context(|| format!("cannot create {}", out.display()))
        .context(crate::RuntimeFailure)?;
    clear_results(out);
    table::write_all(&out.join(kind.table()), &kind.header(), &rows)?;
    if let Some((file, header)) = kind.detail() {
        table::write_all(&out.join(file), &header, &details)?;
    }
    kind.finish(out, &rows, &details)?;
    Ok(units)
}

/// Removes earlier results (and stale temporary files) from `dir`.
pub fn clear_results(dir: &Path) {
    for name in RESULT_FILES {
        let _ = std::fs::remove_file(dir.join(name));
    }
    let _ = std::fs::remove_dir_all(dir.join("plots"));
    remove_temporaries(dir);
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
    "fused_tips.csv",
    "uncertainty.csv",
    "cell_errors.csv",
];

/// Refuses `dir` when its manifest names a different experiment than
/// `hash` (unless `--force`). `driftlock run` asks this of every
/// experiment's directory before it runs the first, so that a refused
/// directory late in the list leaves the earlier ones untouched.
pub fn refuse_other_experiment(dir: &Path, hash: &str, opts: &RunOptions) -> Result<()> {
    if let Some(m) = Manifest::read(dir).ok().flatten() {
        if m.experiment_sha256 != hash && !opts.force {
            bail!(
                "{} holds a different experiment (`{}`, sha256 {}…); use --force to overwrite it or --out for another place",
                dir.display(),
                m.experiment,
                &m.experiment_sha256[..m.experiment_sha256.len().min(12)]
            );
        }
    }
    Ok(())
}

/// Prepares `dir` (locked by the caller) for a run identified by `hash`
/// whose table is `table`: refuses a directory holding another experiment
/// (or another shard of this one, with `--resume`) unless `--force`; with
/// `--resume` and the same experiment keeps what is there (returns true);
/// otherwise clears earlier results. A directory holding only driftlock's
/// bookkeeping (a lock file, a temporary file of a write that was killed,
/// as when a run dies writing its first manifest) counts as empty. With
/// `manifest.json` lost, `--resume --force` keeps the finished units of
/// `table` (as this experiment's: `--force` vouches for them).
pub fn prepare_dir(dir: &Path, hash: &str, opts: &RunOptions, table: &str) -> Result<bool> {
    let shard_text =
        |s: Option<Shard>| s.map_or("none (the whole experiment)".to_string(), |s| format!("{}/{}", s.k, s.n));
    let results: Vec<String> = std::fs::read_dir(dir)
        .map(|d| {
            d.flatten()
                .map(|e| e.file_name().to_string_lossy().into_owned())
                .filter(|n| !output::is_bookkeeping(n))
                .collect()
        })
        .unwrap_or_default();
    refuse_other_experiment(dir, hash, opts)?;
    if let Some(m) = Manifest::read(dir).ok().flatten() {
        if m.experiment_sha256 == hash && opts.resume {
            let want = opts.shard.map(|s| format!("{}/{}", s.k, s.n));
            if m.shard != want && !opts.force {
                bail!(
                    "{} holds shard {} of this experiment, not {}: resume it with the same --shard (or --force to start afresh)",
                    dir.display(),
                    m.shard.as_deref().unwrap_or("none (the whole experiment)"),
                    shard_text(opts.shard)
                );
            }
            if m.shard == want {
                remove_temporaries(dir);
                return Ok(true);
            }
        }
    } else if !results.is_empty() {
        if opts.resume && dir.join(table).is_file() {
            if opts.force {
                eprintln!(
                    "driftlock: {}: no readable manifest.json; --resume --force keeps the finished units of {table} as this experiment's",
                    dir.display()
                );
                remove_temporaries(dir);
                return Ok(true);
            }
            bail!(
                "{} has no readable manifest.json but holds {table}: `--resume --force` keeps its finished units as this experiment's, `--force` alone starts afresh",
                dir.display()
            );
        }
        if !opts.force {
            bail!("{} exists and is not a driftlock results directory; use --force or another --out", dir.display());
        }
    }
    if dir.exists() {
        clear_results(dir);
    }
    Ok(false)
}

/// Removes temporary files that killed writes left in `dir` (the caller
/// holds its lock, so no live write owns them).
fn remove_temporaries(dir: &Path) {
    for sub in [dir.to_path_buf(), dir.join("plots")] {
        for e in std::fs::read_dir(&sub).into_iter().flatten().flatten() {
            let name = e.file_name().to_string_lossy().into_owned();
            if output::is_bookkeeping(&name) && name != output::LOCK_FILE {
                let _ = std::fs::remove_file(e.path());
            }
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn env<'a>(pairs: &'a [(&'a str, &'a str)]) -> impl Fn(&str) -> Option<String> + 'a {
        move |k| pairs.iter().find(|(n, _)| *n == k).map(|(_, v)| v.to_string())
    }

    #[test]
    fn slurm_array_tasks_are_shards() {
        let full = |id: &str| {
            Shard::from_slurm(env(&[
                ("SLURM_ARRAY_TASK_ID", id),
                ("SLURM_ARRAY_TASK_COUNT", "4"),
                ("SLURM_ARRAY_TASK_MIN", "1"),
                ("SLURM_ARRAY_TASK_MAX", "4"),
            ]))
        };
        assert_eq!(full("3").unwrap(), Shard { k: 3, n: 4 });
        assert!(full("5").is_err());
        let zero_based = Shard::from_slurm(env(&[
            ("SLURM_ARRAY_TASK_ID", "0"),
            ("SLURM_ARRAY_TASK_COUNT", "2"),
            ("SLURM_ARRAY_TASK_MIN", "0"),
            ("SLURM_ARRAY_TASK_MAX", "1"),
        ]));
        assert_eq!(zero_based.unwrap(), Shard { k: 1, n: 2 });
        // A task resubmitted alone (--array=3) cannot tell N.
        let alone = Shard::from_slurm(env(&[
            ("SLURM_ARRAY_TASK_ID", "3"),
            ("SLURM_ARRAY_TASK_COUNT", "1"),
            ("SLURM_ARRAY_TASK_MIN", "3"),
            ("SLURM_ARRAY_TASK_MAX", "3"),
        ]));
        assert!(alone.unwrap_err().to_string().contains("--shard 3/N"));
        let stepped = Shard::from_slurm(env(&[
            ("SLURM_ARRAY_TASK_ID", "3"),
            ("SLURM_ARRAY_TASK_COUNT", "2"),
            ("SLURM_ARRAY_TASK_MIN", "1"),
            ("SLURM_ARRAY_TASK_MAX", "3"),
        ]));
        assert!(stepped.unwrap_err().to_string().contains("contiguous"));
        assert!(Shard::from_slurm(env(&[])).unwrap_err().to_string().contains("SLURM_ARRAY_TASK_ID is not set"));
    }
}
