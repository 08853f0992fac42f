//! `kind = "mapping"`: a walker fusing scans into the Kalman altitude map,
//! run from the experiment's pose and optionally many more, each repeated
//! with its own noise seed. Rows: [`RunRow`] in `runs.csv` (a run after each
//! scan); the first run also writes its walker files and pictures.

mod files;
mod plots;
mod report;
mod spec;
mod walker;

pub(crate) use files::write_walker_files;
pub use files::{CellRow, RunRow};
pub(crate) use report::mapping_report;
pub(crate) use spec::MappingFile;
pub use spec::{CorrectionSpec, ExpectedSpec, MappingSpec};
pub(crate) use walker::{mapping_runs, MappingRun, MappingSetup};

use super::checks::{CheckSet, Results};
use crate::exec::output::write_atomic;
use crate::exec::{table, ExperimentKind, UnitRows};
use anyhow::Result;
use std::path::Path;

/// A mapping experiment with its walker built and its runs listed.
pub(crate) struct MappingPlan<'a> {
    spec: &'a MappingSpec,
    checks: &'a [Box<dyn CheckSet>],
    setup: MappingSetup,
    runs: Vec<MappingRun>,
}

impl<'a> MappingPlan<'a> {
    /// Builds the walker and the runs, checking everything before any output.
    pub(crate) fn new(spec: &'a MappingSpec, checks: &'a [Box<dyn CheckSet>]) -> Result<Self> {
        let setup = MappingSetup::from_spec(spec)?;
        let runs = mapping_runs(spec, &setup)?;
        check_path_on_map(&setup, &runs)?;
        Ok(MappingPlan { spec, checks, setup, runs })
    }
}

/// Refuses, before any output, a walk whose true position leaves the map
/// at some scan (`pose` + k `step_in`, k < `scans`): its scans would have no
/// beam on the map and a correction would fail mid-run.
fn check_path_on_map(setup: &MappingSetup, runs: &[MappingRun]) -> Result<()> {
    let (x0, x1, y0, y1) = setup.truth.extent_in();
    let w = &setup.walker;
    for run in runs {
        let p = run.pose.position();
        for k in [0, w.scans.saturating_sub(1)] {
            let (x, y) = (p.x + k as f64 * w.step_in[0], p.y + k as f64 * w.step_in[1]);
            if !(x0..=x1).contains(&x) || !(y0..=y1).contains(&y) {
                anyhow::bail!(
                    "`step_in` = [{}, {}]: scan {} of the walk from ({}, {}) is at ({x}, {y}), off the map of terrain {} (x {x0}..{x1}, y {y0}..{y1} in)",
                    w.step_in[0],
                    w.step_in[1],
                    k + 1,
                    p.x,
                    p.y,
                    setup.truth.name()
                );
            }
        }
    }
    Ok(())
}

impl ExperimentKind for MappingPlan<'_> {
    type Row = RunRow;
    type Detail = CellRow;

    fn table(&self) -> &'static str {
        "runs.csv"
    }

    fn header(&self) -> Vec<String> {
        table::struct_header::<RunRow>()
    }

    fn detail(&self) -> Option<(&'static str, Vec<String>)> {
        Some(("cell_errors.csv", table::struct_header::<CellRow>()))
    }

    fn detail_key(&self, c: &CellRow) -> (u64, usize) {
        (c.run, c.scan * (self.spec.cells.len() + 1) + c.cell_index)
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
        (row.run, row.scan.saturating_sub(1))
    }

    fn run_unit(&self, index: u64) -> Result<UnitRows<RunRow, CellRow>> {
        let run = &self.runs[index as usize];
        let (rows, details) = RunRow::of_run(index, run, &self.setup.run_at(run.pose, run.seed, run.unmodelled)?);
        Ok(UnitRows { rows, details })
    }

    fn finish(&self, dir: &Path, rows: &[RunRow], details: &[CellRow]) -> Result<()> {
        let mut rows = rows.to_vec();
        RunRow::attach_cells(&mut rows, details, self.spec.cells.len());
        write_outputs(dir, self.spec, self.checks, &self.setup, &rows)
    }

    /// The report from the tables (the first run's walker files are not rewritten).
    fn redraw(&self, dir: &Path, rows: &[RunRow], details: &[CellRow]) -> Result<()> {
        let mut rows = rows.to_vec();
        RunRow::attach_cells(&mut rows, details, self.spec.cells.len());
        write_report(dir, self.spec, self.checks, &self.setup.truth, &rows)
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
    let several = rows.iter().any(|r| r.run > 0);
    // Checks judge the first unmodelled term's runs (the only ones unless `unmodelled` lists several).
    let primary = spec.unmodelled[0].name();
    let judged: Vec<RunRow> = rows.iter().filter(|r| r.unmodelled == primary).cloned().collect();
    let mut checked = String::new();
    for check in checks {
        checked += &check.evaluate(dir, Results::Mapping { spec, runs: &judged })?;
    }
    let cells: Vec<String> = spec.tracked().iter().map(ToString::to_string).collect();
    let over_runs = (several || !checks.is_empty()).then_some((rows, &cells[..], checked.as_str(), spec.scans));
    let report =
        mapping_report(dir, truth, &spec.header.name, &spec.header.description, spec.expected.as_ref(), over_runs)?;
    write_atomic(&dir.join("report.md"), report.as_bytes())
}
