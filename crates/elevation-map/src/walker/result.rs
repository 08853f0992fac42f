//! What a walker run returns, and its CSV writers.

use super::config::WalkerConfig;
use crate::error::ElevationMapError;
use crate::map::{ElevationMap, FrameReport};
use crate::stats::ErrorStats;
use serde::Serialize;
use std::io::Write;
use terrain_sim::Pose;

/// Header of [`WalkerResult::write_tracked_csv`].
pub const TRACKED_CSV_HEADER: [&str; 8] =
    ["scan", "cell", "row", "col", "filtered_altitude", "variance", "true_altitude", "raw_altitude"];
/// Header of [`WalkerResult::write_summary_csv`].
pub const SUMMARY_CSV_HEADER: [&str; 14] = [
    "cell",
    "row",
    "col",
    "beam",
    "elevation_deg",
    "azimuth_deg",
    "true_altitude",
    "final_altitude",
    "final_error",
    "variance",
    "count",
    "raw_mean_error",
    "raw_std",
    "raw_samples",
];
/// Header of [`WalkerResult::write_scans_csv`].
pub const SCANS_CSV_HEADER: [&str; 18] = [
    "scan",
    "true_x",
    "true_y",
    "believed_x",
    "believed_y",
    "dropouts",
    "off_map",
    "initialised",
    "updated",
    "rejected",
    "inflated",
    "raw_mean_error",
    "raw_std",
    "map_cells",
    "map_mean_error",
    "map_rms_error",
    "map_max_abs_error",
    "beams",
];

/// One tracked cell after one scan (a row of `tracked.csv`).
#[derive(Debug, Clone, PartialEq, Serialize)]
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
    pub filtered_altitude_in: Option<f64>,
    /// Its variance, `None` while unobserved.
    pub variance_in2: Option<f64>,
    /// The truth's altitude of the cell (`NaN` over a hole).
    pub true_altitude_in: f64,
    /// This scan's raw measured altitude: the beam's tip altitude for a
    /// tracked beam (wherever it landed), the mean of the measurements that
    /// landed in the cell for `ROW:COL`; `None` when there was none.
    pub raw_altitude_in: Option<f64>,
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

fn opt(v: Option<f64>) -> String {
    v.map_or_else(String::new, num)
}

fn num(v: f64) -> String {
    if v.is_nan() {
        String::new()
    } else {
        v.to_string()
    }
}

impl WalkerResult {
    /// Writes [`samples`](Self::samples) with the header
    /// `scan,cell,row,col,filtered_altitude,variance,true_altitude,raw_altitude`
    /// (inches, square inches; empty where there is no value).
    pub fn write_tracked_csv<W: Write>(&self, writer: W) -> Result<(), ElevationMapError> {
        let mut w = csv::Writer::from_writer(writer);
        w.write_record(TRACKED_CSV_HEADER)?;
        for s in &self.samples {
            w.write_record([
                s.scan.to_string(),
                s.cell.clone(),
                s.row.to_string(),
                s.col.to_string(),
                opt(s.filtered_altitude_in),
                opt(s.variance_in2),
                num(s.true_altitude_in),
                opt(s.raw_altitude_in),
            ])?;
        }
        w.flush().map_err(csv::Error::from)?;
        Ok(())
    }

    /// Writes [`tracked`](Self::tracked), one row per cell, header [`SUMMARY_CSV_HEADER`].
    pub fn write_summary_csv<W: Write>(&self, writer: W) -> Result<(), ElevationMapError> {
        let mut w = csv::Writer::from_writer(writer);
        w.write_record(SUMMARY_CSV_HEADER)?;
        for t in &self.tracked {
            w.write_record([
                t.cell.clone(),
                t.row.to_string(),
                t.col.to_string(),
                t.beam.map_or_else(String::new, |b| b.to_string()),
                opt(t.elevation_deg),
                opt(t.azimuth_deg),
                num(t.true_altitude_in),
                opt(t.final_altitude_in),
                opt(t.final_error_in),
                opt(t.final_variance_in2),
                t.count.to_string(),
                num(t.raw.mean_in),
                num(t.raw.std_in),
                t.raw.count.to_string(),
            ])?;
        }
        w.flush().map_err(csv::Error::from)?;
        Ok(())
    }

    /// Writes [`scans`](Self::scans), one row per scan, header [`SCANS_CSV_HEADER`].
    pub fn write_scans_csv<W: Write>(&self, writer: W) -> Result<(), ElevationMapError> {
        let mut w = csv::Writer::from_writer(writer);
        w.write_record(SCANS_CSV_HEADER)?;
        for s in &self.scans {
            let r = &s.report;
            w.write_record([
                s.scan.to_string(),
                s.true_pose.x_in.to_string(),
                s.true_pose.y_in.to_string(),
                s.believed_pose.x_in.to_string(),
                s.believed_pose.y_in.to_string(),
                r.dropouts.to_string(),
                r.off_map.to_string(),
                r.initialised.to_string(),
                r.updated.to_string(),
                r.rejected.to_string(),
                r.inflated.to_string(),
                num(s.raw.mean_in),
                num(s.raw.std_in),
                s.map_error.count.to_string(),
                num(s.map_error.mean_in),
                num(s.map_error.rms_in),
                num(s.map_error.max_abs_in),
                r.beams.to_string(),
            ])?;
        }
        w.flush().map_err(csv::Error::from)?;
        Ok(())
    }
}
