//! A `walk` experiment file: its keys as written ([`WalkFile`]) and checked
//! ([`WalkSpec`]), and how `--quick` shrinks it.

use crate::exec::limits;
use crate::kinds::lockin::{estimator_choices, EstimatorChoice, EstimatorsFile};
use crate::spec::{Header, Parsed, WorldSpec};
use anyhow::{bail, Context, Result};
use estimators::{CriterionKind, DropoutPolicy};
use navigation::{AttitudeMode, BuiltWeighting, InsModel, Trajectory, WalkMode, DEFAULT_SCAN_RATE_HZ};
use serde::Deserialize;
use std::path::Path;
use terrain_sim::TerrainSpec;

/// The label of the INS-only baseline, always estimator 0.
pub const INS_ONLY: &str = "none";

/// The keys of a walk file (besides the header), as written.
#[derive(Debug, Clone, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct WalkFile {
    /// The terrain (as `--terrain` names it); with `map = "stored"` also the stored map.
    pub terrain: Parsed<TerrainSpec>,
    /// `stored` (match against the terrain, the default) or `built` (each
    /// estimator builds its map while walking with the listing's filter).
    #[serde(default)]
    pub map: MapMode,
    /// Half the side of the built map's window matched against, cells (default 80).
    #[serde(default = "eighty")]
    pub map_window_cells: usize,
    /// Built map: cells observed fewer times are left out of the match (default 1: every observed cell).
    pub min_observations: Option<u32>,
    /// Built map: `none` (every matched cell alike, the default) or
    /// `variance` (residuals weighted by the cells' filtered variance; needs
    /// `criterion = "height"`).
    pub built_weighting: Option<BuiltWeighting>,
    /// The path: a table with `kind` = `line`, `circle`, `lawnmower`,
    /// `waypoints` (with `points_in`) or `csv` (with `path`, a CSV of
    /// `x_in,y_in`, relative to the working directory as `dem:` paths are).
    pub trajectory: toml::Value,
    /// Speed along the path, inches per second (default 12).
    #[serde(default = "twelve")]
    pub speed_in_s: f64,
    /// Frames per second (default 2, the ERIM's).
    #[serde(default = "two")]
    pub scan_rate_hz: f64,
    /// Frames per run.
    pub frames: usize,
    /// `continuous` (the default: walking while scanning) or
    /// `stop-and-scan` (the thesis's: the vehicle stands `frame_time_s` at
    /// each frame, its INS drifting meanwhile; see [`navigation::WalkMode`]).
    #[serde(default)]
    pub mode: ModeKey,
    /// With `mode = "stop-and-scan"`: seconds standing at each frame
    /// (default 0.5, one ERIM frame at 2 Hz).
    pub frame_time_s: Option<f64>,
    /// The vehicle's z, inches (default -120: 10 ft above the terrain's zero).
    #[serde(default = "minus_120")]
    pub z_in: f64,
    /// The body attitude: `fixed` (level, the default) or `slope` (pitch
    /// and roll from the bilinear terrain gradient under the vehicle);
    /// the heading follows the path either way.
    #[serde(default)]
    pub attitude: AttitudeMode,
    /// The INS error model.
    #[serde(default)]
    pub ins: InsModel,
    /// Assumed INS sigma, inches (default 12).
    #[serde(default = "twelve")]
    pub sigma_in: f64,
    /// Scanner and noise.
    #[serde(default)]
    pub world: WorldSpec,
    /// Criterion (default [`navigation::DEFAULT_CRITERION`], `height`).
    #[serde(default = "default_criterion")]
    pub criterion: CriterionKind,
    /// Dropout policy of the range criterion.
    #[serde(default)]
    pub dropouts: DropoutPolicy,
    /// Estimators correcting the INS; the INS-only baseline `none` is
    /// always run first (default: the default walking estimator
    /// [`navigation::DEFAULT_ESTIMATOR`], `thesis-grid`).
    #[serde(default = "default_estimators")]
    pub estimators: EstimatorsFile,
    /// Independent runs (INS errors and range noise drawn from the run's seed).
    pub runs: usize,
    /// Locked: error within this on each axis, inches (default 3).
    #[serde(default = "three")]
    pub tolerance_in: f64,
    /// Diverged: final error above this, inches (default 36, three times the default sigma).
    #[serde(default = "thirty_six")]
    pub divergence_in: f64,
}

fn default_criterion() -> CriterionKind {
    navigation::DEFAULT_CRITERION
}

fn default_estimators() -> EstimatorsFile {
    EstimatorsFile::List(vec![toml::Value::String(navigation::DEFAULT_ESTIMATOR.to_string())])
}

/// The most observations `min_observations` may ask a cell for.
pub const MAX_MIN_OBSERVATIONS: u32 = 100_000;

fn eighty() -> usize {
    80
}

/// The `mode` key: how the vehicle moves between frames.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum ModeKey {
    /// Walking while scanning.
    #[default]
    Continuous,
    /// Stopping at each frame.
    StopAndScan,
}

/// The default stop per frame with `mode = "stop-and-scan"`, seconds: one ERIM frame at 2 Hz.
pub const DEFAULT_FRAME_TIME_S: f64 = 1.0 / DEFAULT_SCAN_RATE_HZ;

/// Where the map matched against comes from.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum MapMode {
    /// The terrain itself: the thesis's pre-stored map.
    #[default]
    Stored,
    /// Built while walking, each estimator its own, fused at its corrected positions.
    Built,
}

impl MapMode {
    /// The name in files and reports.
    pub fn name(self) -> &'static str {
        match self {
            MapMode::Stored => "stored",
            MapMode::Built => "built",
        }
    }
}

fn twelve() -> f64 {
    12.0
}
fn two() -> f64 {
    DEFAULT_SCAN_RATE_HZ
}
fn minus_120() -> f64 {
    -120.0
}
fn three() -> f64 {
    3.0
}
fn thirty_six() -> f64 {
    36.0
}

/// A checked walk experiment.
#[derive(Debug, Clone)]
pub struct WalkSpec {
    /// Name, suite, description, seed.
    pub header: Header,
    /// The terrain, with the text it was named by.
    pub terrain: Parsed<TerrainSpec>,
    /// Stored or built map.
    pub map: MapMode,
    /// Half the side of the built map's window, cells.
    pub map_window_cells: usize,
    /// Built map: the fewest observations a matched cell has.
    pub min_observations: u32,
    /// Built map: how matched cells count.
    pub built_weighting: BuiltWeighting,
    /// The path.
    pub trajectory: Trajectory,
    /// What the trajectory key said (`line`, `csv:FILE`, ...), for the report.
    pub trajectory_label: String,
    /// Speed, inches per second.
    pub speed_in_s: f64,
    /// Frames per second.
    pub scan_rate_hz: f64,
    /// Frames per run.
    pub frames: usize,
    /// Continuous or stop-and-scan, with the time per stop.
    pub mode: WalkMode,
    /// The vehicle's z, inches.
    pub z_in: f64,
    /// Fixed or slope attitude.
    pub attitude: AttitudeMode,
    /// The INS error model.
    pub ins: InsModel,
    /// Assumed INS sigma, inches.
    pub sigma_in: f64,
    /// Scanner and noise.
    pub world: WorldSpec,
    /// Criterion.
    pub criterion: CriterionKind,
    /// Dropout policy.
    pub dropouts: DropoutPolicy,
    /// The estimators after the INS-only baseline, with their labels.
    pub estimators: Vec<EstimatorChoice>,
    /// Runs.
    pub runs: usize,
    /// Lock tolerance on each axis, inches.
    pub tolerance_in: f64,
    /// Divergence threshold on the final error, inches.
    pub divergence_in: f64,
}

impl WalkFile {
    /// Checks every value; returns the checked experiment.
    pub fn check(self, header: Header) -> Result<WalkSpec> {
        let (trajectory, trajectory_label) = trajectory(&self.trajectory)?;
        if self.map_window_cells == 0 || self.map_window_cells > 4096 {
            bail!("`map_window_cells` = {}: must be in 1..=4096", self.map_window_cells);
        }
        if self.map == MapMode::Stored {
            for (key, given) in [
                ("min_observations", self.min_observations.is_some()),
                ("built_weighting", self.built_weighting.is_some()),
            ] {
                if given {
                    bail!("`{key}`: applies only with `map` = \"built\" (the map is \"stored\")");
                }
            }
        }
        let min_observations = self.min_observations.unwrap_or(1);
        if !(1..=MAX_MIN_OBSERVATIONS).contains(&min_observations) {
            bail!("`min_observations` = {min_observations}: must be in 1..={MAX_MIN_OBSERVATIONS}");
        }
        let built_weighting = self.built_weighting.unwrap_or_default();
        if built_weighting == BuiltWeighting::Variance && self.criterion != CriterionKind::Height {
            bail!(
                "`built_weighting` = \"variance\" weights the height criterion's residuals: needs `criterion` = \"height\", not \"{}\"",
                self.criterion.name()
            );
        }
        crate::spec::sigma("sigma_in", self.sigma_in)?;
        limits::check_length("sigma_in", self.sigma_in)?;
        if !self.z_in.is_finite() {
            bail!("`z_in` = {}: must be a finite number of inches", self.z_in);
        }
        limits::check_length("z_in", self.z_in)?;
        self.ins.check().map_err(|e| anyhow::anyhow!("{e}"))?;
        if self.runs == 0 || self.runs > limits::MAX_LIST {
            bail!("`runs` = {}: must be in 1..={}", self.runs, limits::MAX_LIST);
        }
        if self.frames == 0 || self.frames as u64 > limits::MAX_SCANS {
            bail!("`frames` = {}: must be in 1..={}", self.frames, limits::MAX_SCANS);
        }
        for (what, v) in [("tolerance_in", self.tolerance_in), ("divergence_in", self.divergence_in)] {
            if !(v.is_finite() && v >= 0.0) {
                bail!("`{what}` = {v}: must be a non-negative number of inches");
            }
            limits::check_length(what, v)?;
        }
        let mode = match (self.mode, self.frame_time_s) {
            (ModeKey::Continuous, Some(t)) => {
                bail!("`frame_time_s` = {t}: applies only with `mode` = \"stop-and-scan\" (the mode is \"continuous\")")
            }
            (ModeKey::Continuous, None) => WalkMode::Continuous,
            (ModeKey::StopAndScan, t) => WalkMode::StopAndScan { frame_time_s: t.unwrap_or(DEFAULT_FRAME_TIME_S) },
        };
        // The walk itself (speed, rate, a path long enough, the stop), before anything is built.
        navigation::Walk::new(
            &trajectory,
            self.speed_in_s,
            self.scan_rate_hz,
            self.frames,
            terrain_sim::Pose::level(0.0, 0.0, self.z_in),
        )
        .and_then(|w| w.with_mode(mode))
        .map_err(|e| anyhow::anyhow!("{e}"))?;
        if let EstimatorsFile::List(l) = &self.estimators {
            limits::check_list("estimators", l.len())?;
        }
        // `none` (the baseline) is run anyway: drop it from the list.
        let estimators_file = match self.estimators {
            EstimatorsFile::One(s) if s == INS_ONLY => None,
            EstimatorsFile::List(l) => {
                if l.iter().filter(|v| v.as_str() == Some(INS_ONLY)).count() > 1 {
                    bail!("`estimators`: `{INS_ONLY}` appears twice (the INS-only baseline is run once anyway)");
                }
                let rest: Vec<toml::Value> = l.into_iter().filter(|v| v.as_str() != Some(INS_ONLY)).collect();
                (!rest.is_empty()).then_some(EstimatorsFile::List(rest))
            }
            other => Some(other),
        };
        let estimators = match &estimators_file {
            None => Vec::new(),
            Some(f) => estimator_choices(f)?,
        };
        if estimators.iter().any(|e| e.label == INS_ONLY) {
            bail!("`estimators`: label `{INS_ONLY}` is the INS-only baseline; choose another");
        }
        for e in &estimators {
            limits::check_estimator_at(&format!("`estimators` (`{}`)", e.label), &e.config, self.sigma_in)?;
            e.config.build().with_context(|| format!("`estimators`: `{}`", e.label))?;
        }
        let per_run = (1 + estimators.len() as u128) * self.frames as u128;
        limits::check_units(self.runs as u128, per_run, "frames.csv: one row per run, estimator and frame")?;
        Ok(WalkSpec {
            header,
            terrain: self.terrain,
            map: self.map,
            map_window_cells: self.map_window_cells,
            min_observations,
            built_weighting,
            trajectory,
            trajectory_label,
            speed_in_s: self.speed_in_s,
            scan_rate_hz: self.scan_rate_hz,
            frames: self.frames,
            mode,
            z_in: self.z_in,
            attitude: self.attitude,
            ins: self.ins,
            sigma_in: self.sigma_in,
            world: self.world,
            criterion: self.criterion,
            dropouts: self.dropouts,
            estimators,
            runs: self.runs,
            tolerance_in: self.tolerance_in,
            divergence_in: self.divergence_in,
        })
    }
}

/// The trajectory table: a [`Trajectory`], or `{ kind = "csv", path = "..." }`.
fn trajectory(v: &toml::Value) -> Result<(Trajectory, String)> {
    let Some(table) = v.as_table() else {
        bail!("`trajectory` = {v}: must be a table with `kind` (line, circle, lawnmower, waypoints, csv)");
    };
    let kind = table.get("kind").and_then(|k| k.as_str()).unwrap_or("");
    if kind == "csv" {
        let keys: Vec<&String> = table.keys().filter(|k| *k != "kind" && *k != "path").collect();
        if let Some(k) = keys.first() {
            bail!("`trajectory.{k}`: unknown key for kind \"csv\" (allowed: kind, path)");
        }
        let Some(path) = table.get("path").and_then(|p| p.as_str()) else {
            bail!("`trajectory.path`: kind \"csv\" needs `path`, a CSV file of x_in,y_in");
        };
        let t = navigation::read_waypoints(Path::new(path)).map_err(|e| anyhow::anyhow!("`trajectory.path`: {e}"))?;
        return Ok((t, format!("csv:{path}")));
    }
    let t: Trajectory = v.clone().try_into().map_err(|e: toml::de::Error| {
        anyhow::anyhow!(
            "`trajectory`: {} (kinds: line, circle, lawnmower, waypoints, csv)",
            crate::spec::one_line(e.message())
        )
    })?;
    t.vertices().map_err(|e| anyhow::anyhow!("{e}"))?;
    Ok((t, kind.to_string()))
}

impl WalkSpec {
    /// Every label in row order: the baseline, then the estimators.
    pub fn labels(&self) -> Vec<&str> {
        std::iter::once(INS_ONLY).chain(self.estimators.iter().map(|e| e.label.as_str())).collect()
    }

    /// Shrinks to a smoke run (`--quick`): one run of at most 20 frames.
    pub fn shrink(&mut self, _keep_axes: bool) {
        self.runs = 1;
        self.frames = self.frames.min(20);
    }
}
