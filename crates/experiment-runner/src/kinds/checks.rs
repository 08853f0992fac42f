//! Extensions that check an experiment's results against expectations
//! declared in its file under their own key (the thesis crate's `[[claims]]`
//! is one). The runner knows no extension: the `driftlock` binary hands it
//! the list, and an experiment file may use an extension's key only when
//! that extension is registered.

use super::lockin::{LockInSpec, TrialRow};
use super::mapping::{MappingSpec, RunRow};
use super::Experiment;
use anyhow::Result;
use std::path::Path;

/// An extension: reads its key of experiment files and reports on suites.
pub trait Checks: Send + Sync {
    /// The top-level key of an experiment file it reads (e.g. `claims`).
    fn key(&self) -> &'static str;

    /// Reads and validates its value for `experiment` (checked, before any
    /// `--quick` shrinking); errors name the key and what is wrong.
    fn parse(&self, value: &toml::Value, experiment: &Experiment) -> Result<Box<dyn CheckSet>>;

    /// Markdown to open the report of a suite with, from the suite's
    /// experiment directories (empty when there is nothing to say).
    fn suite_section(&self, suite_dir: &Path, experiments: &[String]) -> Result<String>;
}

/// The checks of one experiment.
pub trait CheckSet: Send + Sync {
    /// Whether a `--quick` run must keep the axis values the checks select on.
    fn quick_keeps_axes(&self) -> bool;

    /// Evaluates the checks on the complete results, writes the extension's
    /// files into `dir`, and returns the section for the experiment's report.
    fn evaluate(&self, dir: &Path, results: Results<'_>) -> Result<String>;
}

/// The complete results of one experiment, as a check sees them.
#[derive(Clone, Copy)]
pub enum Results<'a> {
    /// A lock-in sweep's rows.
    LockIn {
        /// The experiment (shrunk when `--quick`).
        spec: &'a LockInSpec,
        /// Every row of `trials.csv`, sorted.
        rows: &'a [TrialRow],
    },
    /// A mapping experiment's rows.
    Mapping {
        /// The experiment (shrunk when `--quick`).
        spec: &'a MappingSpec,
        /// Every row of `runs.csv`, sorted.
        runs: &'a [RunRow],
    },
}
