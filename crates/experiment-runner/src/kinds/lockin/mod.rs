//! `kind = "lock-in"`: a sweep of seeded trials over terrain, sigma and
//! starting offset; every estimator tracks the same measured frames of a
//! trial, so comparisons are paired. Rows: [`TrialRow`] in `trials.csv`.

mod choices;
mod findings;
mod plots;
mod posterior;
mod report;
mod row;
mod sensitivity;
mod spec;
mod summary;
mod sweep;
mod trial;
mod uncertainty;

pub use findings::FindingRow;
pub use posterior::{PosteriorFile, PosteriorRow, PosteriorSpec};
pub use row::{ScanRow, TrialRow};
pub use sensitivity::{BandRow, ResidueRow, ToleranceRow};
pub(crate) use spec::{estimator_choices, EstimatorsFile, LockInFile};
pub use spec::{Directions, EstimatorChoice, LockInSpec, OffsetGrid, OffsetUniform, Offsets, Sensitivity};
pub use summary::SummaryRow;
pub(crate) use sweep::TrialPoint;
pub use trial::locked_in;
pub(crate) use trial::{track, TrialFrames, TrialOutcome, TrialSetup};
pub use uncertainty::UncertaintyRow;

use super::checks::CheckSet;
use crate::exec::{limits, table, ExperimentKind, UnitRows};
use crate::spec::StoredMap;
use crate::world::built_map;
use anyhow::{Context, Result};
use elevation_map::{ElevationMap, UnobservedCells};
use estimators::Estimator;
use std::path::Path;
use terrain_sim::{Pose, RangeNoise, Scanner, Terrain};

/// A lock-in experiment with everything built and checked before any output:
/// terrains, poses, stored maps, estimators and the trials.
pub(crate) struct LockInPlan<'a> {
    spec: &'a LockInSpec,
    checks: &'a [Box<dyn CheckSet>],
    terrains: Vec<Terrain>,
    /// The stored maps, one per terrain and pose (`maps[t][p]`).
    maps: Vec<Vec<Terrain>>,
    /// With `built:N:fusing`, the filter state of each built map, which every
    /// trial's searches go on fusing into (a copy each).
    fusing: Vec<Vec<Option<ElevationMap>>>,
    poses: Vec<Vec<Pose>>,
    scanner: Scanner,
    noise: RangeNoise,
    estimators: Vec<Box<dyn Estimator>>,
    trials: Vec<TrialPoint>,
}

impl<'a> LockInPlan<'a> {
    /// Builds the plan (terrains, sampled poses, stored maps, estimators, trials).
    pub(crate) fn new(spec: &'a LockInSpec, checks: &'a [Box<dyn CheckSet>]) -> Result<Self> {
        let scanner = spec.world.scanner();
        let noise = spec.world.noise();
        let terrains: Vec<Terrain> = spec.terrains.iter().map(|t| Ok(t.value.build()?)).collect::<Result<_>>()?;
        // What preparing the poses costs, before any is sampled.
        let poses_each = (spec.poses.len() + usize::from(spec.reference_trials > 0)) as u128;
        let map_scans = match spec.map {
            StoredMap::Truth => 0,
            StoredMap::Built(n) | StoredMap::BuiltFusing(n) => u128::from(n),
        };
        let beams = scanner.pattern.len() as u128 * (1 + map_scans);
        let poses = poses_each * terrains.len() as u128;
        let cells: u128 = terrains.iter().map(|t| (t.rows() * t.cols()) as u128).max().unwrap_or(0);
        limits::check_preparation(poses, beams, cells, &format!(" over {} terrains", terrains.len()))
            .context("`poses`")?;
        let poses: Vec<Vec<Pose>> = terrains
            .iter()
            .enumerate()
            .map(|(i, t)| {
                let mut p = spec.poses.on(t, &scanner, i)?;
                if spec.reference_trials > 0 {
                    p.push(Pose::reference());
                }
                Ok(p)
            })
            .collect::<Result<_>>()?;
        let built: Vec<Vec<Option<ElevationMap>>> = terrains
            .iter()
            .zip(&poses)
            .map(|(t, ps)| {
                ps.iter()
                    .map(|p| built_map(spec.map, t, &scanner, &noise, p, spec.header.seed))
                    .collect::<Result<Vec<_>>>()
            })
            .collect::<Result<_>>()?;
        let maps = terrains
            .iter()
            .zip(&built)
            .map(|(t, b)| {
                b.iter()
                    .map(|m| m.as_ref().map_or_else(|| t.clone(), |m| m.to_terrain(UnobservedCells::Zero)))
                    .collect()
            })
            .collect();
        let fusing = if matches!(spec.map, StoredMap::BuiltFusing(_)) {
            built
        } else {
            built.iter().map(|b| vec![None; b.len()]).collect()
        };
        let estimators = spec
            .estimators
            .iter()
            .map(|e| e.config.build().with_context(|| format!("estimator `{}`", e.label)))
            .collect::<Result<_>>()?;
        let trials = sweep::trials(spec, &poses.iter().map(Vec::len).collect::<Vec<_>>());
        Ok(LockInPlan { spec, checks, terrains, maps, fusing, poses, scanner, noise, estimators, trials })
    }

    /// The set trial `t`'s pose belongs to.
    fn pose_set(&self, t: &TrialPoint) -> &'static str {
        let extra_reference = self.spec.reference_trials > 0 && t.pose + 1 == self.poses[t.terrain].len();
        if extra_reference {
            return "reference";
        }
        self.spec.poses.label()
    }

    /// The setup of trial `t`.
    fn setup(&self, t: &TrialPoint) -> TrialSetup<'_> {
        TrialSetup {
            truth: &self.terrains[t.terrain],
            map: &self.maps[t.terrain][t.pose],
            fusing: self.fusing[t.terrain][t.pose].as_ref(),
            scanner: &self.scanner,
            noise: self.noise,
            criterion: self.spec.criterion,
            dropouts: self.spec.dropouts,
            true_pose: self.poses[t.terrain][t.pose],
            offset_in: t.offset,
            heading_error_deg: t.heading_error_deg,
            heading_sigma_deg: self.spec.heading_sigma_deg,
            sigma_in: t.sigma_in,
            scans: self.spec.scans,
            seed: t.seed,
            tolerance_in: self.spec.tolerance_in,
        }
    }
}

impl ExperimentKind for LockInPlan<'_> {
    type Row = TrialRow;
    type Detail = ScanRow;

    fn table(&self) -> &'static str {
        "trials.csv"
    }

    fn header(&self) -> Vec<String> {
        table::struct_header::<TrialRow>()
    }

    fn unit_name(&self) -> &'static str {
        "trials"
    }

    fn units(&self) -> u64 {
        self.trials.len() as u64
    }

    fn rows_per_unit(&self) -> usize {
        self.estimators.len()
    }

    fn row_key(&self, row: &TrialRow) -> (u64, usize) {
        (row.trial, row.estimator_index)
    }

    fn detail(&self) -> Option<(&'static str, Vec<String>)> {
        Some(("scans.csv", table::struct_header::<ScanRow>()))
    }

    fn detail_key(&self, d: &ScanRow) -> (u64, usize) {
        (d.trial, d.estimator_index * (self.spec.scans as usize + 1) + d.scan as usize)
    }

    /// One trial: frames measured once, then every estimator; one row each.
    fn run_unit(&self, index: u64) -> Result<UnitRows<TrialRow, ScanRow>> {
        let t = &self.trials[index as usize];
        let setup = self.setup(t);
        let frames = TrialFrames::measure(&setup);
        let ctx = row::RowContext {
            terrain: &self.spec.terrains[t.terrain].text,
            pose_set: self.pose_set(t),
            criterion: self.spec.criterion.name(),
            ranging: self.scanner.ranging.name(),
            noise: self.noise.kind.name(),
            scans: self.spec.scans,
            tolerance_in: self.spec.tolerance_in,
            truth: [setup.true_pose.x_in, setup.true_pose.y_in],
        };
        let rows: Vec<TrialRow> = self
            .estimators
            .iter()
            .enumerate()
            .map(|(i, est)| {
                // A failed search is a row with status `error`, not a failed run.
                let outcome = track(&setup, &frames, est.as_ref()).ok();
                TrialRow::new(t, &ctx, i, &self.spec.estimators[i].label, outcome.as_ref())
            })
            .collect();
        let details = rows.iter().flat_map(|r| r.per_scan.iter().cloned()).collect();
        Ok(UnitRows { rows, details })
    }

    fn finish(&self, dir: &Path, rows: &[TrialRow], details: &[ScanRow]) -> Result<()> {
        let mut rows = rows.to_vec();
        TrialRow::attach_scans(&mut rows, details);
        if let Some(p) = &self.spec.posterior {
            posterior::write(dir, self.spec, p, &self.terrains[0], &self.scanner, self.noise)?;
            posterior::draw(dir, self.spec)?;
        }
        report::write_outputs(dir, self.spec, self.checks, &rows)
    }

    /// The figures and report from the tables; the posterior (a search of
    /// its own) is only redrawn from its `posterior.csv`.
    fn redraw(&self, dir: &Path, rows: &[TrialRow], details: &[ScanRow]) -> Result<()> {
        let mut rows = rows.to_vec();
        TrialRow::attach_scans(&mut rows, details);
        posterior::draw(dir, self.spec)?;
        report::write_outputs(dir, self.spec, self.checks, &rows)
    }
}
