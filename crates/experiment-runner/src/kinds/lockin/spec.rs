//! A `lock-in` experiment file: its keys as written ([`LockInFile`]) and
//! checked ([`LockInSpec`]), and how `--quick` shrinks it.

pub(crate) use super::choices::estimator_choices;
pub use super::choices::{EstimatorChoice, EstimatorsFile};
use super::posterior::{PosteriorFile, PosteriorSpec};
use crate::exec::limits;
use crate::spec::{positive, Header, Parsed, PosesFile, PosesSpec, StoredMap, WorldSpec};
use anyhow::{bail, Context, Result};
use estimators::{CriterionKind, DropoutPolicy};
use serde::{Deserialize, Serialize};
use terrain_sim::TerrainSpec;

/// Offset directions as written: N evenly spaced, or `"random"`.
#[derive(Debug, Clone, Serialize, Deserialize)]
#[serde(untagged)]
pub enum DirectionsFile {
    /// N evenly spaced directions starting at +x.
    Even(usize),
    /// `"random"`.
    Random(String),
}

/// A rectangular grid of offsets: from `min_in` to `max_in` by `step_in`, on both axes.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct OffsetGrid {
    /// Smallest offset component, inches.
    pub min_in: f64,
    /// Largest offset component, inches.
    pub max_in: f64,
    /// Spacing, inches.
    pub step_in: f64,
}

/// Real-valued starting offsets: `count` points drawn uniformly in the
/// square `[-max_in, max_in]^2`, in order, from the experiment's seed. Unlike
/// a grid they do not line up with the map's cells.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct OffsetUniform {
    /// Half-width of the square, inches.
    pub max_in: f64,
    /// Number of starting offsets.
    pub count: usize,
}

/// What a lock-in report adds on how the starts and the tolerance shape the
/// rate (the `[sensitivity]` table; every key optional, nothing by default).
#[derive(Debug, Clone, PartialEq, Default, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct Sensitivity {
    /// Lock-in tolerances to recompute the rate at, inches (0 is the
    /// thesis's "zero error": within 1e-6 in on each axis): `tolerance.csv`
    /// and `plots/tolerance.png`.
    pub tolerances_in: Vec<f64>,
    /// For `[dx, dy]` offsets: the rate by the start's residue modulo the
    /// map's cell size (`residues.csv`, `plots/residues*.png`), which shows
    /// whether starts on a lattice line up with the cells.
    pub residues: bool,
    /// Width of the bands of the start's distance (norm of the offset) in
    /// which the rate is tabulated for `[dx, dy]` offsets, inches (0: no
    /// table).
    pub distance_band_in: f64,
}

/// The keys of a lock-in file (besides the header), as written.
#[derive(Debug, Clone, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct LockInFile {
    /// Terrains (names as `--terrain` takes them).
    #[serde(default = "thesis_list")]
    pub terrains: Vec<Parsed<TerrainSpec>>,
    /// Stored map: `truth` or `built:N`.
    #[serde(default = "truth")]
    pub map: Parsed<StoredMap>,
    /// True poses.
    #[serde(default)]
    pub poses: PosesFile,
    /// Scanner and noise.
    #[serde(default)]
    pub world: WorldSpec,
    /// Criterion.
    #[serde(default)]
    pub criterion: CriterionKind,
    /// Dropout policy of the range criterion.
    #[serde(default)]
    pub dropouts: DropoutPolicy,
    /// Assumed INS sigmas, inches.
    pub sigmas_in: Vec<f64>,
    /// Offset magnitudes, inches (with `directions`).
    #[serde(default)]
    pub offsets_in: Vec<f64>,
    /// Offset directions (default `"random"`: one uniform draw per trial, so
    /// the starts are real-valued and do not line up with the map's cells;
    /// N evenly spaced directions put the axis ones at whole-inch residues
    /// modulo the cell for whole-inch magnitudes).
    #[serde(default = "random")]
    pub directions: DirectionsFile,
    /// Offsets on a grid.
    #[serde(default)]
    pub offset_grid: Option<OffsetGrid>,
    /// Explicit offsets `[[dx, dy], ...]`, inches.
    #[serde(default)]
    pub offsets_xy_in: Vec<[f64; 2]>,
    /// Real-valued offsets drawn uniformly in a square.
    #[serde(default)]
    pub offset_uniform: Option<OffsetUniform>,
    /// How the starts and the tolerance shape the rate (report extras).
    #[serde(default)]
    pub sensitivity: Sensitivity,
    /// Extra trials per axis point at the reference pose.
    #[serde(default)]
    pub reference_trials: usize,
    /// INS heading errors, degrees (INS heading minus true heading; default
    /// `[0]`): an axis of the sweep, like the offsets.
    #[serde(default = "zero_list")]
    pub heading_errors_deg: Vec<f64>,
    /// The INS heading sigma the estimators that search heading assume,
    /// degrees (default 0: every estimator holds heading at the INS value).
    #[serde(default)]
    pub heading_sigma_deg: f64,
    /// The point-mass posterior after chosen frames at the reference pose
    /// (`posterior.csv`, `plots/posterior.png`; default none).
    #[serde(default)]
    pub posterior: Option<PosteriorFile>,
    /// Estimators.
    pub estimators: EstimatorsFile,
    /// Frames per trial.
    #[serde(default = "one_u32")]
    pub scans: u32,
    /// Trials per axis point.
    pub trials: usize,
    /// Lock-in tolerance on each axis, inches.
    #[serde(default = "three")]
    pub tolerance_in: f64,
}

fn thesis_list() -> Vec<Parsed<TerrainSpec>> {
    vec![Parsed { text: "thesis".into(), value: TerrainSpec::default() }]
}
fn truth() -> Parsed<StoredMap> {
    Parsed { text: "truth".into(), value: StoredMap::Truth }
}
fn zero_list() -> Vec<f64> {
    vec![0.0]
}
fn random() -> DirectionsFile {
    DirectionsFile::Random("random".into())
}
fn one_u32() -> u32 {
    1
}
fn three() -> f64 {
    3.0
}

/// Offset directions.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Directions {
    /// N evenly spaced directions starting at +x; trial r uses direction r mod N.
    Even(usize),
    /// One uniform draw per trial from its seed.
    Random,
}

/// The starting offsets of a sweep.
#[derive(Debug, Clone, PartialEq)]
pub enum Offsets {
    /// Magnitudes, inches, in directions.
    Magnitudes {
        /// The magnitudes.
        values: Vec<f64>,
        /// The directions.
        directions: Directions,
    },
    /// A rectangular grid of `[dx, dy]`.
    Grid(OffsetGrid),
    /// Listed `[dx, dy]` points.
    Points(Vec<[f64; 2]>),
    /// Real-valued `[dx, dy]` points drawn uniformly in a square.
    Uniform(OffsetUniform),
}

/// A checked lock-in experiment.
#[derive(Debug, Clone)]
pub struct LockInSpec {
    /// Name, suite, description, seed.
    pub header: Header,
    /// Terrains, with the text each was named by.
    pub terrains: Vec<Parsed<TerrainSpec>>,
    /// The stored map.
    pub map: StoredMap,
    /// True poses.
    pub poses: PosesSpec,
    /// Scanner and noise.
    pub world: WorldSpec,
    /// Criterion.
    pub criterion: CriterionKind,
    /// Dropout policy of the range criterion.
    pub dropouts: DropoutPolicy,
    /// Assumed INS sigmas, inches.
    pub sigmas_in: Vec<f64>,
    /// Starting offsets.
    pub offsets: Offsets,
    /// Extra trials per axis point at the reference pose, after `trials`.
    pub reference_trials: usize,
    /// INS heading errors, degrees (INS minus truth): an axis of the sweep.
    pub heading_errors_deg: Vec<f64>,
    /// INS heading sigma for the estimators that search heading, degrees
    /// (0: heading held at the INS value).
    pub heading_sigma_deg: f64,
    /// The point-mass posterior to record, if any.
    pub posterior: Option<PosteriorSpec>,
    /// Estimators with their labels.
    pub estimators: Vec<EstimatorChoice>,
    /// Frames per trial; each search starts from the last estimate.
    pub scans: u32,
    /// Trials per axis point.
    pub trials: usize,
    /// Lock-in tolerance on each axis, inches.
    pub tolerance_in: f64,
    /// Report extras on starts and tolerance.
    pub sensitivity: Sensitivity,
}

impl LockInFile {
    /// Checks every value; returns the checked experiment.
    pub fn check(self, header: Header) -> Result<LockInSpec> {
        if self.terrains.is_empty() {
            bail!("`terrains` is empty: give at least one terrain");
        }
        if self.sigmas_in.is_empty() {
            bail!("`sigmas_in` is empty: give at least one sigma");
        }
        limits::check_list("terrains", self.terrains.len())?;
        limits::check_list("sigmas_in", self.sigmas_in.len())?;
        limits::check_list("offsets_in", self.offsets_in.len())?;
        limits::check_list("offsets_xy_in", self.offsets_xy_in.len())?;
        for s in &self.sigmas_in {
            crate::spec::sigma("sigmas_in", *s)?;
            limits::check_length("sigmas_in", *s)?;
        }
        let ways = usize::from(self.offset_grid.is_some())
            + usize::from(!self.offsets_in.is_empty())
            + usize::from(!self.offsets_xy_in.is_empty())
            + usize::from(self.offset_uniform.is_some());
        if ways > 1 {
            bail!(
                "give one of `offsets_in` (with `directions`), `offset_grid`, `offsets_xy_in` and `offset_uniform`, not several"
            );
        }
        for o in &self.offsets_xy_in {
            if !o.iter().all(|v| v.is_finite()) {
                bail!("`offsets_xy_in`: {o:?} must be two finite numbers of inches");
            }
            limits::check_length("offsets_xy_in", o[0])?;
            limits::check_length("offsets_xy_in", o[1])?;
        }
        let offsets = match (self.offset_grid, self.offsets_in.is_empty()) {
            (None, true) if self.offset_uniform.is_some() => {
                let u = self.offset_uniform.expect("checked");
                positive("offset_uniform.max_in", u.max_in)?;
                limits::check_length("offset_uniform.max_in", u.max_in)?;
                if u.count == 0 || u.count > 160_801 {
                    bail!("`offset_uniform.count` = {}: must be in 1..=160801 (a 401 x 401 grid's points)", u.count);
                }
                Offsets::Uniform(u)
            }
            (None, true) if self.offsets_xy_in.is_empty() => {
                bail!("`offsets_in` is empty: give offset magnitudes, an `offset_grid`, `offsets_xy_in` or `offset_uniform`")
            }
            (None, true) => Offsets::Points(self.offsets_xy_in.clone()),
            (Some(_), false) => unreachable!("checked above"),
            (Some(g), true) => {
                positive("offset_grid.step_in", g.step_in)?;
                if !(g.min_in.is_finite() && g.max_in.is_finite() && g.min_in <= g.max_in) {
                    bail!("`offset_grid`: need finite min_in <= max_in, got {} and {}", g.min_in, g.max_in);
                }
                limits::check_length("offset_grid.min_in", g.min_in)?;
                limits::check_length("offset_grid.max_in", g.max_in)?;
                if ((g.max_in - g.min_in) / g.step_in) > 400.0 {
                    bail!("`offset_grid`: at most 401 x 401 points");
                }
                Offsets::Grid(g)
            }
            (None, false) => {
                for o in &self.offsets_in {
                    if !(o.is_finite() && *o >= 0.0) {
                        bail!("`offsets_in` = {o}: must be a non-negative finite number of inches");
                    }
                    limits::check_length("offsets_in", *o)?;
                }
                let directions = match &self.directions {
                    DirectionsFile::Even(0) => bail!("`directions` = 0: must be at least 1 (or \"random\")"),
                    DirectionsFile::Even(n) => Directions::Even(*n),
                    DirectionsFile::Random(s) if s == "random" => Directions::Random,
                    DirectionsFile::Random(s) => bail!("`directions` = {s:?}: must be a count or \"random\""),
                };
                Offsets::Magnitudes { values: self.offsets_in.clone(), directions }
            }
        };
        if self.heading_errors_deg.is_empty() {
            bail!("`heading_errors_deg` is empty: give at least one heading error (default [0])");
        }
        limits::check_list("heading_errors_deg", self.heading_errors_deg.len())?;
        for h in &self.heading_errors_deg {
            if !(h.is_finite() && h.abs() <= 180.0) {
                bail!("`heading_errors_deg` = {h}: must be a number of degrees in [-180, 180]");
            }
        }
        if !(self.heading_sigma_deg.is_finite() && (0.0..=90.0).contains(&self.heading_sigma_deg)) {
            bail!("`heading_sigma_deg` = {}: must be a number of degrees in [0, 90]", self.heading_sigma_deg);
        }
        if self.trials == 0 {
            bail!("`trials` = 0: must be at least 1");
        }
        if self.scans == 0 || self.scans > 1000 {
            bail!("`scans` = {}: must be in 1..=1000", self.scans);
        }
        if !(self.tolerance_in.is_finite() && self.tolerance_in >= 0.0) {
            bail!("`tolerance_in` = {}: must be a non-negative number of inches", self.tolerance_in);
        }
        limits::check_length("tolerance_in", self.tolerance_in)?;
        limits::check_list("sensitivity.tolerances_in", self.sensitivity.tolerances_in.len())?;
        for t in &self.sensitivity.tolerances_in {
            if !(t.is_finite() && *t >= 0.0) {
                bail!("`sensitivity.tolerances_in` = {t}: must be a non-negative number of inches");
            }
            limits::check_length("sensitivity.tolerances_in", *t)?;
        }
        let band = self.sensitivity.distance_band_in;
        if !(band.is_finite() && band >= 0.0) {
            bail!("`sensitivity.distance_band_in` = {band}: must be a non-negative number of inches (0: no table)");
        }
        limits::check_length("sensitivity.distance_band_in", band)?;
        if let EstimatorsFile::List(l) = &self.estimators {
            limits::check_list("estimators", l.len())?;
        }
        // The size of the sweep, before any trial is listed.
        let points: u128 = match &offsets {
            Offsets::Magnitudes { values, .. } => values.len() as u128,
            Offsets::Points(p) => p.len() as u128,
            Offsets::Uniform(u) => u.count as u128,
            Offsets::Grid(g) => {
                let n = ((g.max_in - g.min_in) / g.step_in + 1e-9).floor() as u128 + 1;
                n * n
            }
        };
        let reps = self.trials as u128 + self.reference_trials as u128;
        let points = points * self.heading_errors_deg.len() as u128;
        let units = (self.terrains.len() as u128) * (self.sigmas_in.len() as u128) * points * reps;
        limits::check_units(
            units,
            1,
            &format!(
                "{} terrains x {} sigmas x {points} offsets x {reps} trials",
                self.terrains.len(),
                self.sigmas_in.len()
            ),
        )?;
        let estimators = estimator_choices(&self.estimators)?;
        limits::check_units(units, estimators.len() as u128, "one row per trial and estimator")?;
        for e in &estimators {
            for &sigma in &self.sigmas_in {
                limits::check_estimator_at(&format!("`estimators` (`{}`)", e.label), &e.config, sigma)?;
            }
        }
        for e in &estimators {
            e.config.build().with_context(|| format!("`estimators`: `{}`", e.label))?;
        }
        let poses = self.poses.check()?;
        if self.reference_trials > 0 && poses == PosesSpec::Reference {
            bail!(
                "`reference_trials` adds reference-pose trials to sampled or listed `poses`; with poses = \"reference\" use `trials`"
            );
        }
        Ok(LockInSpec {
            header,
            terrains: self.terrains,
            map: self.map.value,
            poses,
            world: self.world,
            criterion: self.criterion,
            dropouts: self.dropouts,
            sigmas_in: self.sigmas_in,
            offsets,
            reference_trials: self.reference_trials,
            heading_errors_deg: self.heading_errors_deg,
            heading_sigma_deg: self.heading_sigma_deg,
            posterior: self.posterior.map(PosteriorFile::check).transpose()?,
            estimators,
            scans: self.scans,
            trials: self.trials,
            tolerance_in: self.tolerance_in,
            sensitivity: self.sensitivity,
        })
    }
}

impl LockInSpec {
    /// Whether offsets are given as `[dx, dy]` points (a grid or a list).
    pub fn xy_offsets(&self) -> bool {
        !matches!(self.offsets, Offsets::Magnitudes { .. })
    }

    /// Whether offsets are a grid.
    pub fn grid(&self) -> bool {
        matches!(self.offsets, Offsets::Grid(_))
    }

    /// The estimator labels, in experiment order.
    pub fn labels(&self) -> Vec<&str> {
        self.estimators.iter().map(|e| e.label.as_str()).collect()
    }

    /// Shrinks the sweep to a smoke run (`--quick`).
    ///
    /// By default: 1 trial per point, at most 2 sigmas (first and last), 3
    /// offsets (first, middle, last), an offset grid at most 5 x 5 (coarser
    /// step), 2 directions, 2 sampled poses, 2 scans.
    ///
    /// With `keep_axes` (checks select on the axis values) everything they
    /// select on is kept (sigmas, offsets, directions, scans) so that each
    /// is measured on the same quantity with fewer samples: at most 4
    /// sampled poses, one trial per direction and pose pair that remains (at
    /// most `trials`), at most one reference trial per direction; an offset
    /// grid is kept whole with one trial per point.
    pub fn shrink(&mut self, keep_axes: bool) {
        self.header.quick = true;
        if keep_axes {
            self.poses.truncate(4);
            let n_dir = match self.offsets {
                Offsets::Magnitudes { directions: Directions::Even(n), .. } => n,
                _ => 1,
            };
            self.trials = self.trials.min(n_dir * self.poses.len()).max(1);
            self.reference_trials = self.reference_trials.min(n_dir);
            if self.grid() {
                self.trials = 1;
                self.reference_trials = self.reference_trials.min(1);
            }
            return;
        }
        self.trials = 1;
        ends_and_middle(&mut self.sigmas_in, 2);
        match &mut self.offsets {
            Offsets::Magnitudes { values, directions } => {
                ends_and_middle(values, 3);
                if let Directions::Even(n) = directions {
                    *n = (*n).min(2);
                }
            }
            Offsets::Points(p) => p.truncate(3),
            Offsets::Uniform(u) => u.count = u.count.min(3),
            Offsets::Grid(g) => {
                while (g.max_in - g.min_in) / g.step_in > 4.0 + 1e-9 {
                    g.step_in *= 2.0;
                }
            }
        }
        if let PosesSpec::Sample { sample, .. } = &mut self.poses {
            *sample = (*sample).min(2);
        }
        self.reference_trials = self.reference_trials.min(1);
        self.scans = self.scans.min(2);
    }
}

fn ends_and_middle(v: &mut Vec<f64>, keep: usize) {
    if v.len() > keep {
        let picked: Vec<f64> = (0..keep).map(|i| v[i * (v.len() - 1) / (keep - 1).max(1)]).collect();
        *v = picked;
        v.dedup();
    }
}
