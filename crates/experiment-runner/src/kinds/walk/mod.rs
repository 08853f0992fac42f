//! `kind = "walk"`: correction while walking. A vehicle walks a path over
//! the terrain at a speed, scanning at the frame rate; its INS drifts
//! ([`navigation::InsModel`]); at every frame each estimator corrects its
//! INS position from that frame against the stored map (the terrain) and
//! the correction is fed back ([`navigation::correct`]). The INS-only
//! baseline `none` is estimator 0. A unit is a run: the frames are
//! measured once and every estimator tracks them, so comparisons are
//! paired. Rows: [`WalkRow`] in `walks.csv` (one per run and estimator),
//! [`FrameRow`] in `frames.csv` (one per run, estimator and frame).

mod plots;
mod report;
mod row;
mod spec;

pub use row::{FrameRow, WalkRow};
pub(crate) use spec::WalkFile;
pub use spec::{WalkSpec, INS_ONLY};

use super::checks::CheckSet;
use crate::exec::{table, ExperimentKind, UnitRows};
use crate::seeds::mix_seed;
use anyhow::{bail, Context, Result};
use elevation_map::{ElevationMapParams, VarianceModel};
use estimators::Estimator;
use navigation::{BuiltMap, InsModel, Walk, WalkSetup};
use row::RunFrames;
use spec::MapMode;
use std::path::Path;
use terrain_sim::{Pose, RangeNoise, Scanner, Terrain};

/// A walk experiment with the terrain, the path's poses and the estimators
/// built and checked before any output.
pub(crate) struct WalkPlan<'a> {
    spec: &'a WalkSpec,
    terrain: Terrain,
    walk: Walk,
    poses: Vec<Pose>,
    truth: Vec<[f64; 2]>,
    times_s: Vec<f64>,
    distances_in: Vec<f64>,
    scanner: Scanner,
    noise: RangeNoise,
    estimators: Vec<Box<dyn Estimator>>,
    /// The filter of a built map (the listing's).
    map_params: ElevationMapParams,
}

/// Checks that every pose of the walk is over the terrain; names the first that is not.
fn check_on_terrain(terrain: &Terrain, poses: &[Pose], label: &str) -> Result<()> {
    let (x0, x1, y0, y1) = terrain.extent_in();
    if let Some((k, p)) =
        poses.iter().enumerate().find(|(_, p)| !(p.x_in >= x0 && p.x_in <= x1 && p.y_in >= y0 && p.y_in <= y1))
    {
        bail!(
            "`trajectory` ({label}) leaves the terrain at frame {k}, ({:.1}, {:.1}) in; the terrain spans x {x0}..{x1}, y {y0}..{y1} in (enlarge it with rows/cols or cell_in, or shorten the walk)",
            p.x_in,
            p.y_in
        );
    }
    Ok(())
}

impl<'a> WalkPlan<'a> {
    /// Builds the plan: the terrain, the path's poses (all over the terrain) and the estimators.
    pub(crate) fn new(spec: &'a WalkSpec, _checks: &'a [Box<dyn CheckSet>]) -> Result<Self> {
        let walk = walk_of(spec)?;
        let terrain = spec.terrain.value.build().with_context(|| format!("`terrain` = {:?}", spec.terrain.text))?;
        check_on_terrain(&terrain, &walk.poses(), &spec.trajectory_label)?;
        let poses =
            navigation::attitude::apply(spec.attitude, &walk.poses(), &terrain).map_err(|e| anyhow::anyhow!("{e}"))?;
        let estimators = spec
            .estimators
            .iter()
            .map(|e| e.config.build().with_context(|| format!("estimator `{}`", e.label)))
            .collect::<Result<_>>()?;
        let truth = poses.iter().map(|p| [p.x_in, p.y_in]).collect();
        let times_s = (0..poses.len()).map(|k| walk.time_s(k)).collect();
        let distances_in = (0..poses.len()).map(|k| walk.distance_in(k)).collect();
        Ok(WalkPlan {
            spec,
            terrain,
            walk,
            poses,
            truth,
            times_s,
            distances_in,
            scanner: spec.world.scanner(),
            noise: spec.world.noise(),
            estimators,
            map_params: crate::world::map_params(VarianceModel::Listing, None)?,
        })
    }

    /// Run `run`'s seed.
    fn seed(&self, run: u64) -> u64 {
        mix_seed(self.spec.header.seed, run)
    }
}

/// The walk of a spec (checked in [`WalkFile::check`]).
fn walk_of(spec: &WalkSpec) -> Result<Walk> {
    Walk::new(&spec.trajectory, spec.speed_in_s, spec.scan_rate_hz, spec.frames, Pose::level(0.0, 0.0, spec.z_in))
        .and_then(|w| w.with_mode(spec.mode))
        .map_err(|e| anyhow::anyhow!("{e}"))
}

/// Run `seed`'s INS, noise and search seeds.
fn run_seeds(seed: u64) -> (u64, u64, u64) {
    (mix_seed(seed, 1), mix_seed(seed, 2), mix_seed(seed, 3))
}

impl ExperimentKind for WalkPlan<'_> {
    type Row = WalkRow;
    type Detail = FrameRow;

    fn table(&self) -> &'static str {
        "walks.csv"
    }

    fn header(&self) -> Vec<String> {
        table::struct_header::<WalkRow>()
    }

    fn unit_name(&self) -> &'static str {
        "runs"
    }

    fn units(&self) -> u64 {
        self.spec.runs as u64
    }

    fn rows_per_unit(&self) -> usize {
        1 + self.estimators.len()
    }

    fn row_key(&self, row: &WalkRow) -> (u64, usize) {
        (row.run, row.estimator_index)
    }

    fn detail(&self) -> Option<(&'static str, Vec<String>)> {
        Some(("frames.csv", table::struct_header::<FrameRow>()))
    }

    fn detail_key(&self, d: &FrameRow) -> (u64, usize) {
        (d.run, d.estimator_index * self.spec.frames + d.frame)
    }

    /// One run: the INS drawn from the run's seed, every frame measured once, every estimator corrects.
    fn run_unit(&self, index: u64) -> Result<UnitRows<WalkRow, FrameRow>> {
        let seed = self.seed(index);
        let (ins_seed, noise_seed, search_seed) = run_seeds(seed);
        let ins: &InsModel = &self.spec.ins;
        let dead_reckoning = ins.dead_reckon(&self.truth, &self.times_s, ins_seed);
        let setup = WalkSetup {
            truth: &self.terrain,
            map: &self.terrain,
            scanner: &self.scanner,
            noise: self.noise,
            criterion: self.spec.criterion,
            dropouts: self.spec.dropouts,
            poses: &self.poses,
            dead_reckoning: &dead_reckoning,
            sigma_in: self.spec.sigma_in,
            noise_seed,
            search_seed,
        };
        let correctors: Vec<Option<&dyn Estimator>> =
            std::iter::once(None).chain(self.estimators.iter().map(|e| Some(e.as_ref()))).collect();
        let (outcomes, maps) = match self.spec.map {
            MapMode::Stored => (navigation::correct::run(&setup, &correctors), vec![None; correctors.len()]),
            MapMode::Built => {
                let built = BuiltMap {
                    params: &self.map_params,
                    window_cells: self.spec.map_window_cells,
                    min_observations: self.spec.min_observations,
                    weighting: self.spec.built_weighting,
                };
                navigation::correct::run_building(&setup, &correctors, built).map_err(|e| anyhow::anyhow!("{e}"))?
            }
        };
        let frames = RunFrames {
            run: index,
            seed,
            truth: &self.truth,
            poses: &self.poses,
            times_s: &self.times_s,
            distances_in: &self.distances_in,
            tolerance_in: self.spec.tolerance_in,
            divergence_in: self.spec.divergence_in,
        };
        let labels = self.spec.labels();
        let mut rows = Vec::with_capacity(outcomes.len());
        let mut details = Vec::with_capacity(outcomes.len() * self.spec.frames);
        for (i, o) in outcomes.iter().enumerate() {
            let f = frames.frame_rows(i, labels[i], o);
            rows.push(frames.walk_row(&f, maps[i]));
            details.extend(f);
        }
        Ok(UnitRows { rows, details })
    }

    fn finish(&self, dir: &Path, rows: &[WalkRow], details: &[FrameRow]) -> Result<()> {
        report::write_outputs(dir, self.spec, &self.terrain, &self.walk, rows, details)
    }
}
