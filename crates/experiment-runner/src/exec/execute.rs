//! [`execute`]: a plan run into its directory; [`redraw`]: what derives
//! from a finished directory's tables, rewritten; and the one rule for what
//! a writer may do with a directory it finds ([`check_destination`]).

use super::dir::{self, State};
use super::ledger::{LedgerRow, LEDGER_FILE};
use super::lock::DirLock;
use super::manifest::{experiment_hash, Manifest, Status};
use super::progress::Progress;
use super::provenance::{now_rfc3339, Provenance};
use super::tables::{self, Tables};
use super::{limits, table, ExperimentKind, RunHead, RunOptions};
use anyhow::{bail, Context, Result};
use rayon::prelude::*;
use std::collections::BTreeSet;
use std::path::Path;
use std::sync::Mutex;
use std::time::{Duration, Instant};

/// What a run does with its directory.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Mode {
    /// The directory is empty: the run writes into it.
    Fresh,
    /// It holds an earlier run of this experiment and shard: the run keeps
    /// its checked units and runs the rest in place. `vouch`: the manifest
    /// is lost and `--force` vouches for units complete in the table.
    Resume {
        /// Units without a ledger line are kept (`--resume --force`).
        vouch: bool,
    },
    /// It holds a result the run replaces (a rerun, `--force`): the run is
    /// written beside it and swapped in when complete.
    Staged,
}

/// Decides, reading only, what a run of the experiment `hash` (whose table
/// is `table`) may do with `dir`, or refuses with the one-line reason:
/// another experiment's result or files that are not driftlock's need
/// `--force`; an interrupted run needs `--resume` or `--force`; a finished
/// run of the same experiment is replaced by a rerun.
/// A directory another writer holds is refused as busy.
pub fn check_destination(dir: &Path, hash: &str, opts: &RunOptions, table: &str) -> Result<Mode> {
    dir::refuse_file_in_path(dir)?;
    super::lock::refuse_if_busy(dir)?;
    decide(dir, hash, opts, table)
}

/// [`check_destination`] without the busy check: for the writer that holds
/// the lock.
fn decide(dir: &Path, hash: &str, opts: &RunOptions, table: &str) -> Result<Mode> {
    let want = opts.shard.map(|s| s.text());
    let shard_text = |s: &Option<String>| s.clone().unwrap_or_else(|| "none (the whole experiment)".into());
    match State::of(dir) {
        State::Empty => Ok(Mode::Fresh),
        State::Ours(m) if m.experiment_sha256 != hash => {
            if opts.force {
                return Ok(Mode::Staged);
            }
            bail!(
                "{} holds a different experiment (`{}`, sha256 {}…); use --force to replace it (the new run is written beside it and replaces it only when complete) or --out for another place",
                dir.display(),
                m.experiment,
                m.short_hash()
            )
        }
        State::Ours(m) => {
            if opts.resume {
                if m.shard == want {
                    return Ok(Mode::Resume { vouch: false });
                }
                if opts.force {
                    return Ok(Mode::Staged);
                }
                bail!(
                    "{} holds shard {} of this experiment, not {}: resume it with the same --shard (or --force to start afresh)",
                    dir.display(),
                    shard_text(&m.shard),
                    shard_text(&want)
                );
            }
            if m.is_finished() || opts.force {
                return Ok(Mode::Staged);
            }
            bail!(
                "{} holds an interrupted run of this experiment: use --resume to complete it, or --force to start afresh (the new run replaces it only when complete)",
                dir.display()
            )
        }
        State::Foreign(why) => {
            if opts.resume && dir.join(table).is_file() {
                if opts.force {
                    return Ok(Mode::Resume { vouch: true });
                }
                bail!(
                    "{} has no readable manifest.json but holds {table}: `--resume --force` keeps its finished units as this experiment's, `--force` alone starts afresh",
                    dir.display()
                );
            }
            if opts.force {
                return Ok(Mode::Staged);
            }
            bail!(
                "{} exists and is not a driftlock results directory ({why}); use --force or another --out",
                dir.display()
            )
        }
    }
}

/// The appenders of a run and when the lock was last checked.
struct Writers {
    rows: table::Appender,
    details: Option<table::Appender>,
    ledger: table::Appender,
    checked: Instant,
}

/// How often a running writer checks that it still holds its lock.
const LOCK_CHECK_EVERY: Duration = Duration::from_millis(200);

/// The files a writer wrote in `work`: everything there now, but the files
/// that were there before it started and that the old manifest did not
/// list (those are not driftlock's).
fn outputs_of(work: &Path, before: &[String], old: Option<&Manifest>) -> Vec<String> {
    let listed: BTreeSet<&String> = old.map(|m| m.outputs.iter().collect()).unwrap_or_default();
    let foreign: BTreeSet<&String> =
        if listed.is_empty() { BTreeSet::new() } else { before.iter().filter(|f| !listed.contains(f)).collect() };
    dir::files_under(work).into_iter().filter(|f| !foreign.contains(f)).collect()
}

/// Runs `kind` into `dir`: every unit of this shard not already complete
/// (with `--resume`), in parallel, appending each unit's rows and then its
/// ledger line as it finishes; then, once every unit of the plan is in
/// every table and matches its line, the sorted tables and
/// [`ExperimentKind::finish`], and only then the manifest marked finished.
/// Returns the number of units run now.
///
/// Every check of the destination is made before anything is written; the
/// directory is locked ([`DirLock`]) from before it is read until
/// everything is written, and the lock is checked again before each step
/// that commits results. A run that replaces a result ([`Mode::Staged`])
/// never touches it before it is complete.
pub fn execute<K: ExperimentKind>(kind: &K, head: &RunHead<'_>, dir: &Path, opts: &RunOptions) -> Result<u64> {
    limits::check_units(u128::from(kind.units()), kind.rows_per_unit() as u128, "")?;
    let threads = opts.thread_count();
    limits::check_threads(threads)?;
    let hash = experiment_hash(head.text, opts.quick);
    let owned: Vec<u64> = (0..kind.units()).filter(|&i| opts.shard.is_none_or(|s| s.owns(i))).collect();
    check_destination(dir, &hash, opts, kind.table())?;
    crate::phase::start();
    std::fs::create_dir_all(dir).with_context(|| format!("cannot create {}", dir.display()))?;
    let lock = DirLock::acquire(dir)?;
    if let Some(stale) = &lock.stale {
        eprintln!("driftlock: {}: taking over the lock of a run that is no longer running ({stale})", dir.display());
    }
    dir::recover(dir)?;
    let mode = decide(dir, &hash, opts, kind.table())?;
    let old = match State::of(dir) {
        State::Ours(m) => Some(*m),
        _ => None,
    };
    let work = match mode {
        Mode::Staged => dir::fresh_staging(dir)?,
        _ => {
            // An unfinished replacement of this directory is discarded.
            let staging = dir.join(dir::STAGING_DIR);
            if staging.exists() {
                std::fs::remove_dir_all(&staging).with_context(|| format!("cannot remove {}", staging.display()))?;
            }
            dir.to_path_buf()
        }
    };
    let before = dir::files_under(&work);
    let mut done = match mode {
        Mode::Resume { vouch } => {
            let c = tables::checked(kind, &work, vouch)?;
            if vouch {
                eprintln!(
                    "driftlock: {}: no readable manifest.json; --resume --force keeps the finished {} of {} as this experiment's",
                    dir.display(),
                    kind.unit_name(),
                    kind.table()
                );
            }
            if !c.damaged.is_empty() {
                eprintln!(
                    "driftlock: {}: {} {} have rows that do not match {LEDGER_FILE} (first: {}); running them again",
                    dir.display(),
                    c.damaged.len(),
                    kind.unit_name(),
                    c.damaged[0]
                );
            }
            c
        }
        _ => tables::Checked { tables: Tables::empty(), ledger: Default::default(), damaged: Vec::new() },
    };
    // Only this shard's units of this plan count as done.
    let mine: BTreeSet<u64> = owned.iter().copied().collect();
    done.tables.retain(|u| mine.contains(&u));
    done.ledger.retain(|u, _| mine.contains(u));
    let todo: Vec<u64> = owned.iter().copied().filter(|i| !done.ledger.contains_key(i)).collect();
    let shard = opts.shard.map(|s| s.text());
    let mut manifest = Manifest::begin(head, hash, opts.quick, shard, owned.len() as u64, kind.units());
    let mut provenance = Provenance::begin(threads);
    manifest.write(&work)?;
    provenance.write(&work)?;
    // Rewrite what is complete (dropping torn, partial or damaged units),
    // then append: a unit's details, its rows, and last its ledger line.
    let table_path = work.join(kind.table());
    let header = kind.header();
    let detail = kind.detail().map(|(file, h)| (work.join(file), h));
    let ledger_path = work.join(LEDGER_FILE);
    let ledger_header = table::struct_header::<LedgerRow>();
    if let Some((path, h)) = &detail {
        table::write_all(path, h, &done.tables.all_details())?;
    }
    table::write_all(&table_path, &header, &done.tables.all_rows())?;
    table::write_all(&ledger_path, &ledger_header, &done.ledger.values().cloned().collect::<Vec<_>>())?;
    let writers = Mutex::new(Writers {
        rows: table::Appender::open(&table_path)?,
        details: detail.as_ref().map(|(p, _)| table::Appender::open(p)).transpose()?,
        ledger: table::Appender::open(&ledger_path)?,
        checked: Instant::now(),
    });
    let progress = Progress::new(head.name, kind.unit_name(), owned.len() as u64, (owned.len() - todo.len()) as u64);
    // No more threads than units left: the rows do not depend on it.
    let pool = rayon::ThreadPoolBuilder::new()
        .num_threads(threads.min(todo.len()).max(1))
        .build()
        .context("cannot start worker threads")?;
    pool.install(|| {
        todo.par_iter().try_for_each(|&i| -> Result<()> {
            let mut unit = kind.run_unit(i)?;
            unit.rows.sort_by_key(|r| kind.row_key(r));
            unit.details.sort_by_key(|d| kind.detail_key(d));
            let line = LedgerRow::of(i, &unit.rows, &unit.details)?;
            let mut w = writers.lock().unwrap_or_else(|e| e.into_inner());
            if w.checked.elapsed() >= LOCK_CHECK_EVERY {
                lock.check_held()?;
                w.checked = Instant::now();
            }
            if let Some(d) = w.details.as_mut() {
                d.append(&unit.details)?;
            }
            w.rows.append(&unit.rows)?;
            w.ledger.append(&[line])?;
            drop(w);
            progress.inc();
            Ok(())
        })
    })?;
    progress.finish();
    drop(writers);
    lock.check_held()?;
    // Finished only when every unit of the plan is in every table.
    let t = tables::read_tables(kind, &work, &owned)
        .context("the run ended without every unit in its tables (another writer?)")?;
    let (rows, details) = (t.all_rows(), t.all_details());
    table::write_all(&table_path, &header, &rows)?;
    if let Some((path, h)) = &detail {
        table::write_all(path, h, &details)?;
    }
    let lines: Vec<LedgerRow> =
        owned.iter().map(|&u| tables::line_of::<K>(&t, u).map(|l| l.expect("checked"))).collect::<Result<_>>()?;
    table::write_all(&ledger_path, &ledger_header, &lines)?;
    kind.finish(&work, &rows, &details)?;
    provenance.finished = now_rfc3339();
    provenance.write(&work)?;
    lock.check_held()?;
    manifest.status = Status::Finished;
    manifest.outputs = outputs_of(&work, &before, old.as_ref().filter(|_| mode != Mode::Staged));
    manifest.write(&work)?;
    if mode == Mode::Staged {
        dir::swap_in(dir, old.as_ref().map_or(&[][..], |m| &m.outputs[..]))?;
    }
    drop(lock);
    Ok(todo.len() as u64)
}

/// Rewrites what derives from the tables of the finished directory `dir`
/// (`driftlock plot`): its tables must hold every unit it owns, matching
/// the ledger; the manifest then lists any file written for the first time.
pub fn redraw<K: ExperimentKind>(kind: &K, dir: &Path) -> Result<()> {
    let lock = DirLock::acquire(dir)?;
    dir::recover(dir)?;
    let Some(mut m) = Manifest::read(dir)? else {
        bail!("{}: no manifest.json; not a driftlock results directory", dir.display())
    };
    if !m.is_finished() {
        bail!(
            "{}: the run has not finished; complete it with `driftlock run ... --resume` before redrawing it",
            dir.display()
        );
    }
    let shard = m.shard.as_deref().map(super::Shard::parse).transpose().context("manifest.json: bad `shard`")?;
    let owned: Vec<u64> = (0..kind.units()).filter(|&u| shard.is_none_or(|s| s.owns(u))).collect();
    let t = tables::read_tables(kind, dir, &owned)?;
    // What the report is drawn from must all be there (figures and the
    // report itself are redrawn).
    let redrawn = |f: &str| f.starts_with("plots/") || f == "report.md" || f == super::provenance::PROVENANCE_FILE;
    if let Some(gone) = m.outputs.iter().find(|f| !redrawn(f) && !dir.join(f).is_file()) {
        bail!(
            "{}: {gone} is missing (the manifest lists it); rerun the experiment with `driftlock run ... --force`",
            dir.display()
        );
    }
    crate::phase::start();
    let before: BTreeSet<String> = dir::files_under(dir).into_iter().collect();
    kind.redraw(dir, &t.all_rows(), &t.all_details())?;
    let mut outputs: BTreeSet<String> = m.outputs.iter().cloned().collect();
    outputs.extend(dir::files_under(dir).into_iter().filter(|f| !before.contains(f)));
    m.outputs = outputs.into_iter().collect();
    lock.check_held()?;
    m.write(dir)?;
    drop(lock);
    Ok(())
}
