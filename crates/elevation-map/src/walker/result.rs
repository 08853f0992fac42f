//! What a walker run returns, and its CSV writers.

use super::config::WalkerConfig;
use crate::error::ElevationMapError;
use crate::map::{ElevationMap, FrameReport};
use crate::stats::{ConsistencyStats, ErrorStats};
use serde::{Deserialize, Serialize};
use std::io::Write;
use terrain_sim::csv_float;
use terrain_sim::Pose;

/// One tracked cell after one scan: a row of `cells.csv` (the header is the
/// field names; floats by `terrain_sim::csv_float`).
#[derive(Debug, Clone, Default, PartialEq, Serialize, Deserialize)]
pub struct TrackedSample {
    /// Scan number, 1-based.
    pub scan: usize,
    /// Cell label: `beamN` or `ROW:COL`.
    pub cell: String,
    /// Row.
    pub row: usize,
    /// Column.
    pub col: usize,
    /// The map's estimate after this scan, `None` while unobserved.
    #[serde(with = "csv_float::float::opt")]
    pub filtered_altitude_in: Option<f64>,
    /// Its variance, `None` while unobserved.
    #[serde(with = "csv_float::float::opt")]
    pub variance_in2: Option<f64>,
    /// The truth's altitude of the cell (`NaN` over a hole, written empty).
    #[serde(with = "csv_float::float")]
    pub true_altitude_in: f64,
    /// This scan's raw measured altitude: the beam's tip altitude for a
    /// tracked beam (wherever it landed), the mean of the measurements that
    /// landed in the cell for `ROW:COL`; `None` when there was none.
    #[serde(with = "csv_float::float::opt")]
    pub raw_altitude_in: Option<f64>,
}

/// A measurement fused into a tracked cell: a row of `fused_tips.csv`
/// (every tip the filter applied to the cell, not only the tracked beam's).
#[derive(Debug, Clone, Default, PartialEq, Serialize, Deserialize)]
pub struct FusedTip {
    /// Scan number, 1-based.
    pub scan: usize,
    /// Cell label: `beamN` or `ROW:COL`.
    pub cell: String,
    /// The beam whose tip it is (1-based).
    pub beam: usize,
    /// Whether that is the tracked beam itself.
    pub tracked_beam: bool,
    /// The tip's altitude, inches.
    #[serde(with = "csv_float::float")]
    pub altitude_in: f64,
    /// What the filter did with it (`initialised`, `updated`, `rejected`, ...).
    pub outcome: String,
}

/// One tracked cell at the end of the run.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct TrackedCellSummary {
    /// Cell label: `beamN` or `ROW:COL`.
    pub cell: String,
    /// Row.
    pub row: usize,
    /// Column.
    pub col: usize,
    /// The beam number (1-based) for a tracked beam.
    pub beam: Option<usize>,
    /// That beam's scanner elevation theta7, degrees.
    pub elevation_deg: Option<f64>,
    /// That beam's scanner azimuth theta8, degrees.
    pub azimuth_deg: Option<f64>,
    /// The truth's altitude of the cell.
    pub true_altitude_in: f64,
    /// The final estimate.
    pub final_altitude_in: Option<f64>,
    /// The final estimate's variance.
    pub final_variance_in2: Option<f64>,
    /// Final estimate minus truth.
    pub final_error_in: Option<f64>,
    /// Measurements applied to the cell.
    pub count: u32,
    /// The raw altitudes' errors (raw minus this cell's truth) over the scans.
    pub raw: ErrorStats,
}

/// One scan of the run.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct ScanRecord {
    /// Scan number, 1-based.
    pub scan: usize,
    /// Where the vehicle was.
    pub true_pose: Pose,
    /// Where the map believed it was (the pose the frame was fused at).
    pub believed_pose: Pose,
    /// What happened to the frame's beams.
    pub report: FrameReport,
    /// This scan's raw errors: each tip altitude minus the truth's cell under the tip.
    pub raw: ErrorStats,
    /// The map's error against the truth after this scan.
    pub map_error: ErrorStats,
    /// The map's normalised errors after this scan (NEES, `|z| > 2` share).
    pub consistency: ConsistencyStats,
}

/// The outcome of [`run_walker`](super::run_walker).
#[derive(Debug, Clone, Serialize)]
pub struct WalkerResult {
    /// The configuration that ran.
    pub config: WalkerConfig,
    /// Each tracked cell at the end.
    pub tracked: Vec<TrackedCellSummary>,
    /// Each tracked cell after each scan, scan-major.
    pub samples: Vec<TrackedSample>,
    /// Every measurement fused into a tracked cell, in order.
    pub fused: Vec<FusedTip>,
    /// Per-scan records.
    pub scans: Vec<ScanRecord>,
    /// Raw altitude errors over all beams and scans: measured tip altitude
    /// (at the believed pose) minus the truth's altitude of the cell under
    /// the tip. Its `std_in` is the thesis's "raw scatter" (2.95 in).
    pub raw_scatter: ErrorStats,
    /// The final map against the truth over its observed cells (`mean_in` is the bias).
    pub map_error: ErrorStats,
    /// The final map.
    #[serde(skip)]
    pub map: ElevationMap,
}

/// One scan of a walker run: a row of `scans.csv` (the header is the field names).
#[derive(Debug, Clone, Default, PartialEq, Serialize, Deserialize)]
pub struct ScanCsvRow {
    /// Scan number, 1-based.
    pub scan: usize,
    /// True x, inches.
    #[serde(with = "csv_float::float")]
    pub true_x_in: f64,
    /// True y, inches.
    #[serde(with = "csv_float::float")]
    pub true_y_in: f64,
    /// Believed x (the pose the frame was fused at), inches.
    #[serde(with = "csv_float::float")]
    pub believed_x_in: f64,
    /// Believed y, inches.
    #[serde(with = "csv_float::float")]
    pub believed_y_in: f64,
    /// Beams without a range.
    pub dropouts: usize,
    /// Beams whose tip fell off the map.
    pub off_map: usize,
    /// Cells observed for the first time.
    pub initialised: usize,
    /// Kalman updates.
    pub updated: usize,
    /// Measurements rejected by the gate.
    pub rejected: usize,
    /// Measurements whose variance was inflated.
    pub inflated: usize,
    /// Mean raw altitude error of this scan, inches.
    #[serde(with = "csv_float::float")]
    pub raw_mean_error_in: f64,
    /// Raw altitude error standard deviation of this scan, inches.
    #[serde(with = "csv_float::float")]
    pub raw_std_in: f64,
    /// Observed cells of the map after this scan.
    pub map_cells: usize,
    /// Mean error of the map, inches.
    #[serde(with = "csv_float::float")]
    pub map_mean_error_in: f64,
    /// Rms error of the map, inches.
    #[serde(with = "csv_float::float")]
    pub map_rms_error_in: f64,
    /// Largest absolute error of the map, inches.
    #[serde(with = "csv_float::float")]
    pub map_max_abs_error_in: f64,
    /// Beams in the frame.
    pub beams: usize,
}

impl From<&ScanRecord> for ScanCsvRow {
    fn from(s: &ScanRecord) -> Self {
        let r = &s.report;
        ScanCsvRow {
            scan: s.scan,
            true_x_in: s.true_pose.x_in,
            true_y_in: s.true_pose.y_in,
            believed_x_in: s.believed_pose.x_in,
            believed_y_in: s.believed_pose.y_in,
            dropouts: r.dropouts,
            off_map: r.off_map,
            initialised: r.initialised,
            updated: r.updated,
            rejected: r.rejected,
            inflated: r.inflated,
            raw_mean_error_in: s.raw.mean_in,
            raw_std_in: s.raw.std_in,
            map_cells: s.map_error.count,
            map_mean_error_in: s.map_error.mean_in,
            map_rms_error_in: s.map_error.rms_in,
            map_max_abs_error_in: s.map_error.max_abs_in,
            beams: r.beams,
        }
    }
}

/// Writes `rows` as CSV with the header from their field names.
pub(crate) fn write_rows<W: Write, R: Serialize>(
    writer: W,
    rows: impl IntoIterator<Item = R>,
) -> Result<(), ElevationMapError> {
    let mut w = csv::Writer::from_writer(writer);
    for r in rows {
        w.serialize(r)?;
    }
    w.flush().map_err(csv::Error::from)?;
    Ok(())
}

impl WalkerResult {
    /// Writes [`samples`](Self::samples), one [`TrackedSample`] per row
    /// (inches, square inches; empty where there is no value).
    pub fn write_tracked_csv<W: Write>(&self, writer: W) -> Result<(), ElevationMapError> {
        write_rows(writer, &self.samples)
    }

    /// Writes [`fused`](Self::fused), one [`FusedTip`] per row.
    pub fn write_fused_csv<W: Write>(&self, writer: W) -> Result<(), ElevationMapError> {
        write_rows(writer, &self.fused)
    }

    /// Writes [`scans`](Self::scans), one [`ScanCsvRow`] per scan.
    pub fn write_scans_csv<W: Write>(&self, writer: W) -> Result<(), ElevationMapError> {
        write_rows(writer, self.scans.iter().map(ScanCsvRow::from))
    }
}
