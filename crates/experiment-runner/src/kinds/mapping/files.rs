//! The files of a mapping directory: `runs.csv` ([`RunRow`]: every run,
//! one row per scan), `cell_errors.csv` ([`CellRow`]: every run, scan and
//! tracked cell), and the first run's walker files (`cells.csv`,
//! `fused_tips.csv`, `scans.csv`, `map.csv`, `summary.json`).

use super::walker::{MappingRun, MappingSetup};
use crate::exec::output::write_atomic;
use anyhow::{anyhow, Context, Result};
use elevation_map::{ErrorStats, WalkerResult};
use serde::{Deserialize, Deserializer, Serialize};
use std::path::Path;
use terrain_sim::csv_float as fmt;

/// A row of `runs.csv`: one walker run after one scan. `true_x_in`,
/// `true_y_in` are the run's starting true position; `raw_sd_in` and
/// `raw_mean_in` are over all scans of the run; `offered` and `rejected`
/// count the measurements through this scan.
#[derive(Debug, Clone, Default, PartialEq, Serialize, Deserialize)]
pub struct RunRow {
    /// Run index (the experiment's order).
    pub run: u64,
    /// The run's noise seed.
    pub run_seed: u64,
    /// `reference` (the experiment's `pose`) or `sampled`.
    pub pose_set: String,
    /// Pose index within its set.
    pub pose_index: usize,
    /// Repeat at the pose.
    pub repeat: usize,
    /// The filter's unmodelled-variance term (`none`, `walls`).
    pub unmodelled: String,
    /// Starting true x, inches.
    #[serde(with = "fmt::float")]
    pub true_x_in: f64,
    /// Starting true y, inches.
    #[serde(with = "fmt::float")]
    pub true_y_in: f64,
    /// Scan number, 1-based.
    pub scan: usize,
    /// Believed minus true x after this scan, inches.
    #[serde(with = "fmt::fixed6")]
    pub believed_dx_in: f64,
    /// Believed minus true y, inches.
    #[serde(with = "fmt::fixed6")]
    pub believed_dy_in: f64,
    /// Norm of the believed position's error, inches.
    #[serde(with = "fmt::fixed6")]
    pub position_error_in: f64,
    /// Observed cells of the map.
    pub map_cells: usize,
    /// Mean error of the map over observed cells, inches.
    #[serde(with = "fmt::fixed6")]
    pub map_bias_in: f64,
    /// Rms error of the map, inches.
    #[serde(with = "fmt::fixed6")]
    pub map_rms_in: f64,
    /// Mean of `z^2` over the observed cells, `z = error / sqrt(P)`: the
    /// map's NEES (1 for a consistent filter).
    #[serde(with = "fmt::fixed6")]
    pub map_nees: f64,
    /// Share of the observed cells with `|z| > 2` (0.0455 for a consistent, Gaussian filter).
    #[serde(with = "fmt::fixed6")]
    pub map_over_two_fraction: f64,
    /// Measurements offered to the map through this scan (tips on the map).
    pub offered: usize,
    /// Of those, the gate rejected.
    pub rejected: usize,
    /// Raw altitude scatter over all scans of the run, inches.
    #[serde(with = "fmt::fixed6")]
    pub raw_sd_in: f64,
    /// Raw altitude mean error over all scans of the run, inches.
    #[serde(with = "fmt::fixed6")]
    pub raw_mean_in: f64,
    /// The tracked cells' filtered errors after this scan, in the order of
    /// the experiment's `cells` (from `cell_errors.csv`; not a column).
    #[serde(skip)]
    pub cells: Vec<Option<f64>>,
}

/// A row of `cell_errors.csv`: a tracked cell's filtered error after one scan of one run.
#[derive(Debug, Clone, Default, PartialEq, Serialize, Deserialize)]
pub struct CellRow {
    /// Run index.
    pub run: u64,
    /// Scan number, 1-based.
    pub scan: usize,
    /// Index of the cell in the experiment's `cells`.
    pub cell_index: usize,
    /// The cell's label (`beam61`, `3:4`).
    pub cell: String,
    /// Filtered minus true altitude, inches; empty while unobserved.
    #[serde(with = "fmt::fixed6::opt")]
    pub error_in: Option<f64>,
    /// The filter's variance P, square inches; empty while unobserved.
    #[serde(with = "fmt::float::opt")]
    pub variance_in2: Option<f64>,
    /// The normalised error `error / sqrt(P)`; empty while unobserved.
    #[serde(with = "fmt::fixed6::opt")]
    pub z: Option<f64>,
}

impl RunRow {
    /// Fills [`cells`](Self::cells) of `rows` from `cells` rows, for `n` tracked cells.
    pub fn attach_cells(rows: &mut [RunRow], cells: &[CellRow], n: usize) {
        let mut by: std::collections::HashMap<(u64, usize), Vec<Option<f64>>> = std::collections::HashMap::new();
        for c in cells {
            let v = by.entry((c.run, c.scan)).or_insert_with(|| vec![None; n]);
            if c.cell_index < n {
                v[c.cell_index] = c.error_in;
            }
        }
        for r in rows {
            r.cells = by.remove(&(r.run, r.scan)).unwrap_or_else(|| vec![None; n]);
        }
    }

    /// A run's rows, one per scan, with its cell rows.
    pub fn of_run(index: u64, run: &MappingRun, r: &WalkerResult) -> (Vec<RunRow>, Vec<CellRow>) {
        let mut cell_rows = Vec::new();
        let (mut offered, mut rejected) = (0, 0);
        let rows = r
            .scans
            .iter()
            .map(|s| {
                let (dx, dy) = (s.believed_pose.x_in - s.true_pose.x_in, s.believed_pose.y_in - s.true_pose.y_in);
                offered += s.report.applied() + s.report.rejected;
                rejected += s.report.rejected;
                let states: Vec<(Option<f64>, Option<f64>)> = r
                    .tracked
                    .iter()
                    .map(|t| {
                        r.samples.iter().find(|x| x.scan == s.scan && x.cell == t.cell).map_or((None, None), |x| {
                            (x.filtered_altitude_in.map(|f| f - x.true_altitude_in), x.variance_in2)
                        })
                    })
                    .collect();
                let cells: Vec<Option<f64>> = states.iter().map(|(e, _)| *e).collect();
                for (i, (t, &(e, v))) in r.tracked.iter().zip(&states).enumerate() {
                    cell_rows.push(CellRow {
                        run: index,
                        scan: s.scan,
                        cell_index: i,
                        cell: t.cell.clone(),
                        error_in: e,
                        variance_in2: v,
                        z: e.zip(v).map(|(e, v)| e / v.sqrt()).filter(|z| z.is_finite()),
                    });
                }
                RunRow {
                    run: index,
                    run_seed: run.seed,
                    pose_set: run.pose_set.to_string(),
                    pose_index: run.pose_index,
                    repeat: run.repeat,
                    unmodelled: run.unmodelled.name().to_string(),
                    true_x_in: run.pose.x_in,
                    true_y_in: run.pose.y_in,
                    scan: s.scan,
                    believed_dx_in: dx,
                    believed_dy_in: dy,
                    position_error_in: dx.hypot(dy),
                    map_cells: s.map_error.count,
                    map_bias_in: s.map_error.mean_in,
                    map_rms_in: s.map_error.rms_in,
                    map_nees: s.consistency.nees,
                    map_over_two_fraction: s.consistency.over_two_fraction,
                    offered,
                    rejected,
                    raw_sd_in: r.raw_scatter.std_in,
                    raw_mean_in: r.raw_scatter.mean_in,
                    cells,
                }
            })
            .collect();
        (rows, cell_rows)
    }
}

/// Error statistics as `summary.json` writes them.
#[derive(Debug, Clone, Serialize, Deserialize)]
pub struct StatsDoc {
    /// Number of errors.
    pub count: usize,
    /// Largest absolute error, inches.
    #[serde(deserialize_with = "nan_if_null")]
    pub max_abs_in: f64,
    /// Mean error, inches.
    #[serde(deserialize_with = "nan_if_null")]
    pub mean_in: f64,
    /// Root mean square, inches.
    #[serde(deserialize_with = "nan_if_null")]
    pub rms_in: f64,
    /// Sample standard deviation, inches.
    #[serde(deserialize_with = "nan_if_null")]
    pub std_in: f64,
}

impl From<&ErrorStats> for StatsDoc {
    fn from(s: &ErrorStats) -> Self {
        StatsDoc { count: s.count, max_abs_in: s.max_abs_in, mean_in: s.mean_in, rms_in: s.rms_in, std_in: s.std_in }
    }
}

/// The map's error over observed cells.
#[derive(Debug, Clone, Serialize, Deserialize)]
pub struct MapErrorDoc {
    /// Mean error (the bias), inches.
    #[serde(deserialize_with = "nan_if_null")]
    pub bias_in: f64,
    /// Largest absolute error, inches.
    #[serde(deserialize_with = "nan_if_null")]
    pub max_abs_in: f64,
    /// Mean error, inches (equals `bias_in`).
    #[serde(deserialize_with = "nan_if_null")]
    pub mean_in: f64,
    /// Observed cells.
    pub observed_cells: usize,
    /// Rms error, inches.
    #[serde(deserialize_with = "nan_if_null")]
    pub rms_in: f64,
}

/// A tracked cell at the end of the first run.
#[derive(Debug, Clone, Serialize, Deserialize)]
pub struct TrackedDoc {
    /// Beam azimuth, degrees (tracked beams).
    pub azimuth_deg: Option<f64>,
    /// Beam number, 1-based (tracked beams).
    pub beam: Option<usize>,
    /// Cell label.
    pub cell: String,
    /// Column.
    pub col: usize,
    /// Measurements fused into the cell.
    pub count: u64,
    /// Beam elevation, degrees (tracked beams).
    pub elevation_deg: Option<f64>,
    /// Filtered altitude, inches.
    pub final_altitude_in: Option<f64>,
    /// Filtered minus true altitude, inches.
    pub final_error_in: Option<f64>,
    /// Filter variance, square inches.
    pub final_variance_in2: Option<f64>,
    /// Raw error statistics.
    pub raw_error: StatsDoc,
    /// Row.
    pub row: usize,
    /// True altitude, inches.
    #[serde(deserialize_with = "nan_if_null")]
    pub true_altitude_in: f64,
}

/// The correction as `summary.json` records it.
#[derive(Debug, Clone, Serialize, Deserialize)]
pub struct CorrectionDoc {
    /// Criterion name.
    pub criterion: String,
    /// Estimator name.
    pub estimator: String,
    /// The estimator's configuration.
    pub params: serde_json::Value,
    /// Assumed INS sigma, inches.
    pub sigma_in: f64,
}

/// `summary.json`: the first run of a walker directory. Fields are in
/// alphabetical order, as the file lists them.
#[derive(Debug, Clone, Serialize, Deserialize)]
pub struct WalkerSummary {
    /// The correction, if any.
    pub correction: Option<CorrectionDoc>,
    /// The believed position after the last scan.
    pub final_believed_position: Option<[f64; 2]>,
    /// The true position after the last scan.
    pub final_true_position: Option<[f64; 2]>,
    /// The gate in sigmas (`null` = off).
    pub gate_sigma: Option<f64>,
    /// INS error, inches.
    pub ins_offset_in: [f64; 2],
    /// The map's error over observed cells.
    pub map_error: MapErrorDoc,
    /// Noise model.
    pub noise: String,
    /// Scan pattern.
    pub pattern: String,
    /// The first true pose: x, y, z, azimuth, elevation, roll.
    pub pose: [f64; 6],
    /// Ranging method.
    pub ranging: String,
    /// Raw altitude error over all beams and scans.
    pub raw_altitude_error: StatsDoc,
    /// Scans.
    pub scans: usize,
    /// Noise seed.
    pub seed: u64,
    /// True displacement per scan, inches.
    pub step_in: [f64; 2],
    /// Terrain name.
    pub terrain: String,
    /// Tracked cells at the end.
    pub tracked: Vec<TrackedDoc>,
    /// The unmodelled-variance term (`none` in summaries written before it existed).
    #[serde(default = "none_name")]
    pub unmodelled: String,
    /// Variance model.
    pub variance: String,
}

fn none_name() -> String {
    "none".to_string()
}

fn nan_if_null<'de, D: Deserializer<'de>>(d: D) -> Result<f64, D::Error> {
    Ok(Option::<f64>::deserialize(d)?.unwrap_or(f64::NAN))
}

impl WalkerSummary {
    /// The summary of a walker's first run.
    pub fn new(setup: &MappingSetup, result: &WalkerResult) -> Self {
        let w = &setup.walker;
        let p = &w.true_pose;
        WalkerSummary {
            correction: setup.correction.as_ref().map(|c| CorrectionDoc {
                criterion: c.spec.criterion.name().to_string(),
                estimator: c.spec.estimator.name().to_string(),
                params: serde_json::to_value(&c.spec.estimator).unwrap_or(serde_json::Value::Null),
                sigma_in: c.spec.sigma_in,
            }),
            final_believed_position: result.scans.last().map(|s| [s.believed_pose.x_in, s.believed_pose.y_in]),
            final_true_position: result.scans.last().map(|s| [s.true_pose.x_in, s.true_pose.y_in]),
            gate_sigma: setup.gate,
            ins_offset_in: w.ins_offset_in,
            map_error: MapErrorDoc {
                bias_in: result.map_error.mean_in,
                max_abs_in: result.map_error.max_abs_in,
                mean_in: result.map_error.mean_in,
                observed_cells: result.map_error.count,
                rms_in: result.map_error.rms_in,
            },
            noise: w.noise.kind.name().to_string(),
            pattern: w.pattern.clone(),
            pose: [p.x_in, p.y_in, p.z_in, p.azimuth_deg, p.elevation_deg, p.roll_deg],
            ranging: w.ranging.name().to_string(),
            raw_altitude_error: (&result.raw_scatter).into(),
            scans: w.scans,
            seed: w.seed,
            step_in: w.step_in,
            terrain: setup.truth.name().to_string(),
            tracked: result
                .tracked
                .iter()
                .map(|t| TrackedDoc {
                    azimuth_deg: t.azimuth_deg,
                    beam: t.beam,
                    cell: t.cell.clone(),
                    col: t.col,
                    count: t.count as u64,
                    elevation_deg: t.elevation_deg,
                    final_altitude_in: t.final_altitude_in,
                    final_error_in: t.final_error_in,
                    final_variance_in2: t.final_variance_in2,
                    raw_error: (&t.raw).into(),
                    row: t.row,
                    true_altitude_in: t.true_altitude_in,
                })
                .collect(),
            unmodelled: setup.unmodelled.name().to_string(),
            variance: setup.variance.name().to_string(),
        }
    }

    /// Reads `dir/summary.json`.
    pub fn read(dir: &Path) -> Result<Self> {
        let path = dir.join("summary.json");
        let text = std::fs::read_to_string(&path).with_context(|| format!("cannot read {}", path.display()))?;
        serde_json::from_str(&text).with_context(|| format!("{}: not a walker summary", path.display()))
    }
}

/// Writes the first run's walker files into `dir`: `cells.csv`,
/// `scans.csv`, `map.csv` (with each cell's error and normalised error `z`,
/// [`elevation_map::MapErrorCsvRow`]) and `summary.json`, each atomically.
pub fn write_walker_files(dir: &Path, setup: &MappingSetup, result: &WalkerResult) -> Result<()> {
    std::fs::create_dir_all(dir).with_context(|| format!("cannot create {}", dir.display()))?;
    let csv = |f: &dyn Fn(&mut Vec<u8>) -> Result<(), elevation_map::ElevationMapError>| -> Result<Vec<u8>> {
        let mut buf = Vec::new();
        f(&mut buf).map_err(|e| anyhow!("{e}"))?;
        Ok(buf)
    };
    write_atomic(&dir.join("cells.csv"), &csv(&|b| result.write_tracked_csv(b))?)?;
    write_atomic(&dir.join("scans.csv"), &csv(&|b| result.write_scans_csv(b))?)?;
    write_atomic(&dir.join("map.csv"), &csv(&|b| result.map.write_csv_against(&setup.truth, b))?)?;
    write_atomic(&dir.join("fused_tips.csv"), &csv(&|b| result.write_fused_csv(b))?)?;
    let doc = WalkerSummary::new(setup, result);
    write_atomic(&dir.join("summary.json"), (serde_json::to_string_pretty(&doc)? + "\n").as_bytes())
}
