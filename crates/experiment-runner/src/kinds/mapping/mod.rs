//! `kind = "mapping"`: a walker fusing scans into the Kalman altitude map,
//! run from the experiment's pose and optionally many more, each repeated
//! with its own noise seed. Rows: [`RunRow`] in `runs.csv` (a run after each
//! scan); the first run also writes its walker files and pictures.

mod files;
mod plots;
mod report;
mod spec;
mod walker;

pub use files::{cell_column, CellError, RunFields, RunRow};
pub(crate) use files::{runs_header, write_walker_files};
pub(crate) use report::mapping_report;
pub(crate) use spec::MappingFile;
pub use spec::{CorrectionSpec, ExpectedSpec, MappingSpec};
pub(crate) use walker::{mapping_runs, MappingRun, MappingSetup};

use super::checks::{CheckSet, Results};
use crate::exec::output::write_atomic;
use crate::exec::{table, ExperimentKind};
use anyhow::Result;
use std::path::Path;

/// A mapping experiment with its walker built and its runs listed.
pub(crate) struct MappingPlan<'a> {
    spec: &'a MappingSpec,
    checks: &'a [Box<dyn CheckSet>],
    setup: MappingSetup,
    runs: Vec<MappingRun>,
    cells: Vec<String>,
}

impl<'a> MappingPlan<'a> {
    /// Builds the walker and the runs, checking everything before any output.
    pub(crate) fn new(spec: &'a MappingSpec, checks: &'a [Box<dyn CheckSet>]) -> Result<Self> {
        let setup = MappingSetup::from_spec(spec)?;
        let runs = mapping_runs(spec, &setup)?;
        let cells = spec.tracked().iter().map(ToString::to_string).collect();
        Ok(MappingPlan { spec, checks, setup, runs, cells })
    }
}

impl ExperimentKind for MappingPlan<'_> {
    type Row = RunRow;

    fn table(&self) -> &'static str {
        "runs.csv"
    }

    fn header(&self) -> Vec<String> {
        runs_header(&self.cells)
    }

    fn unit_name(&self) -> &'static str {
        "runs"
    }

    fn units(&self) -> u64 {
        self.runs.len() as u64
    }

    fn rows_per_unit(&self) -> usize {
        self.spec.scans as usize
    }

    fn row_key(&self, row: &RunRow) -> (u64, usize) {
        let f = &row.0;
        let set_start = if f.pose_set == "reference" { 0 } else { self.spec.repeats };
        ((set_start + f.pose_index * self.spec.repeats + f.repeat) as u64, f.scan.saturating_sub(1))
    }

    fn run_unit(&self, index: u64) -> Result<Vec<RunRow>> {
        let run = &self.runs[index as usize];
        Ok(RunRow::of_run(run, &self.setup.run_at(run.pose, run.seed)?))
    }

    fn finish(&self, dir: &Path, rows: &[RunRow]) -> Result<()> {
        write_outputs(dir, self.spec, self.checks, &self.setup, rows)
    }
}

/// Writes the first run's walker files, the checks' files and `report.md`.
fn write_outputs(
    dir: &Path,
    spec: &MappingSpec,
    checks: &[Box<dyn CheckSet>],
    setup: &MappingSetup,
    rows: &[RunRow],
) -> Result<()> {
    let result = setup.run()?;
    write_walker_files(dir, setup, &result)?;
    write_report(dir, spec, checks, &setup.truth, rows)
}

fn write_report(
    dir: &Path,
    spec: &MappingSpec,
    checks: &[Box<dyn CheckSet>],
    truth: &terrain_sim::Terrain,
    rows: &[RunRow],
) -> Result<()> {
    let several = rows.iter().any(|r| r.0.scan == 1 && !(r.0.pose_set == "reference" && r.0.repeat == 0));
    let mut checked = String::new();
    for check in checks {
        checked += &check.evaluate(dir, Results::Mapping { spec, runs: rows })?;
    }
    let cells: Vec<String> = spec.tracked().iter().map(ToString::to_string).collect();
    let over_runs = (several || !checks.is_empty()).then_some((rows, &cells[..], checked.as_str(), spec.scans));
    let report =
        mapping_report(dir, truth, &spec.header.name, &spec.header.description, spec.expected.as_ref(), over_runs)?;
    write_atomic(&dir.join("report.md"), report.as_bytes())
}

/// Redraws the pictures and report of a mapping directory from its files.
pub(crate) fn redraw(spec: &MappingSpec, checks: &[Box<dyn CheckSet>], dir: &Path) -> Result<()> {
    let truth = spec.terrain.value.build()?;
    let cells: Vec<String> = spec.tracked().iter().map(ToString::to_string).collect();
    let rows: Vec<RunRow> = table::read_rows(&dir.join("runs.csv"), &runs_header(&cells))?;
    write_report(dir, spec, checks, &truth, &rows)
}

/// Writes the merged rows of shards into `dir` and its outputs.
pub(crate) fn write_merged(
    spec: &MappingSpec,
    checks: &[Box<dyn CheckSet>],
    dir: &Path,
    rows: &[RunRow],
) -> Result<()> {
    let plan = MappingPlan::new(spec, checks)?;
    table::write_all(&dir.join("runs.csv"), &plan.header(), rows)?;
    plan.finish(dir, rows)
}
