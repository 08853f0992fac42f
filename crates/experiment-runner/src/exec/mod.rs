//! The executor: one loop for every experiment kind, as argmin's `Executor`
//! owns a solver's loop. A kind says what its units of work are, how one
//! unit becomes typed rows and what it writes at the end
//! ([`ExperimentKind`]); [`execute`] owns the output directory (its lock,
//! what may be replaced and how: `dir`), the manifest and the ledger,
//! resume, shards, the thread pool, progress and the sorted tables;
//! [`merge`] combines shards; [`redraw`] rewrites what derives from the
//! tables.
//!
//! No path loses a result: every writer holds the directory's lock
//! (`lock`); a run is finished only when every unit of its plan is in
//! every table and matches its ledger line (`ledger`); a result that
//! replaces another is built beside it and swapped in when complete
//! (`dir`); every file read has a size limit (`input`); every file written
//! is written atomically and never holds a NaN (`output`).

mod execute;
mod merge;
mod tables;

pub mod dir;
pub mod input;
pub mod ledger;
pub mod limits;
pub mod lock;
pub mod manifest;
pub mod output;
pub mod progress;
pub mod provenance;
pub mod shard;
pub mod table;

pub use execute::{check_destination, execute, redraw};
pub use merge::merge;
pub use shard::Shard;

use anyhow::Result;
use serde::de::DeserializeOwned;
use serde::Serialize;
use std::path::{Path, PathBuf};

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
    /// Replace a directory holding a different experiment or an interrupted run.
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
    /// Its kind (`lock-in`, `mapping`, `walk`).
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

    /// What units are called in progress lines and messages, plural (`trials`, `runs`).
    fn unit_name(&self) -> &'static str;

    /// One unit, as messages name it (`trial`, `run`): the plural without its `s`.
    fn unit_singular(&self) -> &'static str {
        let n = self.unit_name();
        n.strip_suffix('s').unwrap_or(n)
    }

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

    /// The most detail rows one unit may have (what a resume reads at most).
    fn max_details_per_unit(&self) -> u64 {
        1 << 20
    }

    /// Which unit a detail row belongs to and its place within the unit (its sort order).
    fn detail_key(&self, _detail: &Self::Detail) -> (u64, usize) {
        (0, 0)
    }

    /// Runs unit `index` (the same rows whatever thread or order runs it).
    fn run_unit(&self, index: u64) -> Result<UnitRows<Self::Row, Self::Detail>>;

    /// Writes what derives from the complete tables (summaries, plots, report).
    fn finish(&self, dir: &Path, rows: &[Self::Row], details: &[Self::Detail]) -> Result<()>;

    /// Rewrites what derives from the tables for `driftlock plot`: by
    /// default what [`ExperimentKind::finish`] writes; a kind whose finish
    /// also computes something new (a posterior) leaves that out here.
    fn redraw(&self, dir: &Path, rows: &[Self::Row], details: &[Self::Detail]) -> Result<()> {
        self.finish(dir, rows, details)
    }
}
