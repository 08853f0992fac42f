//! `walks.csv`: one [`WalkRow`] per run and estimator; `frames.csv`: one
//! [`FrameRow`] per run, estimator and frame (long format).

use crate::kinds::lockin::locked_in;
use estimators::uncertainty::nees;
use navigation::FrameOutcome;
use serde::{Deserialize, Serialize};
use terrain_sim::csv_float as fmt;

/// One row of `frames.csv`: one estimator at one frame of one run.
/// `wall_ms` is the only column that differs between runs of one seed.
#[derive(Debug, Clone, Default, PartialEq, Serialize, Deserialize)]
pub struct FrameRow {
    /// Run index.
    pub run: u64,
    /// Estimator index (0: the INS-only baseline `none`).
    pub estimator_index: usize,
    /// Estimator label.
    pub estimator: String,
    /// Frame index, 0-based.
    pub frame: usize,
    /// Time since the start, seconds.
    #[serde(with = "fmt::float")]
    pub time_s: f64,
    /// Distance walked, inches.
    #[serde(with = "fmt::float")]
    pub distance_in: f64,
    /// True x, inches.
    #[serde(with = "fmt::float")]
    pub true_x_in: f64,
    /// True y, inches.
    #[serde(with = "fmt::float")]
    pub true_y_in: f64,
    /// True heading (body azimuth), degrees from +x toward +y.
    #[serde(with = "fmt::float")]
    pub true_heading_deg: f64,
    /// True body elevation, degrees (positive nose up; 0 with a fixed level attitude).
    #[serde(with = "fmt::float")]
    pub true_elevation_deg: f64,
    /// True body roll, degrees (positive left side down).
    #[serde(with = "fmt::float")]
    pub true_roll_deg: f64,
    /// The frame's INS x: last corrected position plus the dead-reckoned displacement, inches.
    #[serde(with = "fmt::float")]
    pub ins_x_in: f64,
    /// The frame's INS y, inches.
    #[serde(with = "fmt::float")]
    pub ins_y_in: f64,
    /// Corrected x after the frame, inches.
    #[serde(with = "fmt::float")]
    pub est_x_in: f64,
    /// Corrected y after the frame, inches.
    #[serde(with = "fmt::float")]
    pub est_y_in: f64,
    /// Norm of the corrected position's error, inches.
    #[serde(with = "fmt::float")]
    pub error_in: f64,
    /// Within the tolerance on each axis.
    pub locked_in: bool,
    /// The estimate's covariance, xx, square inches (empty where the
    /// estimator gives none: INS only, a failed search).
    #[serde(with = "fmt::float::opt")]
    pub cov_xx_in2: Option<f64>,
    /// The covariance, xy, square inches.
    #[serde(with = "fmt::float::opt")]
    pub cov_xy_in2: Option<f64>,
    /// The covariance, yy, square inches.
    #[serde(with = "fmt::float::opt")]
    pub cov_yy_in2: Option<f64>,
    /// The normalised estimation error squared of the true error under the
    /// covariance (empty without one, or where it is not positive definite).
    #[serde(with = "fmt::float::opt")]
    pub nees: Option<f64>,
    /// Built map: cells of the window this frame was matched against
    /// (observed at least `min_observations` times, before the frame is
    /// fused); empty with a stored map, for INS only and at frame 0.
    pub window_map_cells: Option<usize>,
    /// Built map: RMS of that window minus the truth over those cells,
    /// inches (empty as `window_map_cells`, or with no cells).
    #[serde(with = "fmt::float::opt")]
    pub window_map_rms_error_in: Option<f64>,
    /// Built map: mean of that window minus the truth, inches (a vertical drift).
    #[serde(with = "fmt::float::opt")]
    pub window_map_mean_error_in: Option<f64>,
    /// The search failed and the INS position was kept.
    pub failed: bool,
    /// Criterion evaluations of this frame.
    pub evaluations: u64,
    /// Wall time of this frame's update, milliseconds.
    #[serde(with = "fmt::fixed3")]
    pub wall_ms: f64,
}

/// One row of `walks.csv`: one estimator over one run.
#[derive(Debug, Clone, Default, PartialEq, Serialize, Deserialize)]
pub struct WalkRow {
    /// Run index.
    pub run: u64,
    /// The run's seed (INS errors, range noise and searches derive from it).
    pub seed: u64,
    /// Estimator index (0: the INS-only baseline `none`).
    pub estimator_index: usize,
    /// Estimator label.
    pub estimator: String,
    /// Frames.
    pub frames: usize,
    /// Error after the last frame, inches.
    #[serde(with = "fmt::float")]
    pub final_error_in: f64,
    /// Largest error over the frames, inches.
    #[serde(with = "fmt::float")]
    pub max_error_in: f64,
    /// Mean error over the frames, inches.
    #[serde(with = "fmt::float")]
    pub mean_error_in: f64,
    /// Fraction of frames locked in.
    #[serde(with = "fmt::float")]
    pub locked_fraction: f64,
    /// Time of the first locked frame, seconds (empty: never locked).
    #[serde(with = "fmt::float::opt")]
    pub first_lock_s: Option<f64>,
    /// Final error above the divergence threshold.
    pub diverged: bool,
    /// Frames whose search failed.
    pub failed_frames: usize,
    /// Criterion evaluations over the frames.
    pub evaluations: u64,
    /// Built map: observed cells at the end (empty with a stored map).
    pub map_cells: Option<usize>,
    /// Built map: mean of map minus truth over its observed cells at the end, inches.
    #[serde(with = "fmt::float::opt")]
    pub map_mean_error_in: Option<f64>,
    /// Built map: RMS of map minus truth over its observed cells at the end, inches.
    #[serde(with = "fmt::float::opt")]
    pub map_rms_error_in: Option<f64>,
    /// Wall time of the updates, milliseconds.
    #[serde(with = "fmt::fixed3")]
    pub wall_ms: f64,
}

/// Where a run's frames are: the true positions, times and distances per frame.
pub struct RunFrames<'a> {
    /// Run index.
    pub run: u64,
    /// Run seed.
    pub seed: u64,
    /// True `[x, y]` per frame.
    pub truth: &'a [[f64; 2]],
    /// True pose per frame (for its attitude).
    pub poses: &'a [terrain_sim::Pose],
    /// Time per frame, seconds.
    pub times_s: &'a [f64],
    /// Distance per frame, inches.
    pub distances_in: &'a [f64],
    /// Lock tolerance, inches.
    pub tolerance_in: f64,
    /// Divergence threshold, inches.
    pub divergence_in: f64,
}

impl RunFrames<'_> {
    /// The frame rows of one estimator.
    pub fn frame_rows(&self, estimator_index: usize, label: &str, outcomes: &[FrameOutcome]) -> Vec<FrameRow> {
        outcomes
            .iter()
            .enumerate()
            .map(|(k, o)| {
                let t = self.truth[k];
                let e = [o.estimate[0] - t[0], o.estimate[1] - t[1]];
                FrameRow {
                    run: self.run,
                    estimator_index,
                    estimator: label.to_string(),
                    frame: k,
                    time_s: self.times_s[k],
                    distance_in: self.distances_in[k],
                    true_x_in: t[0],
                    true_y_in: t[1],
                    true_heading_deg: self.poses[k].azimuth_deg,
                    true_elevation_deg: self.poses[k].elevation_deg,
                    true_roll_deg: self.poses[k].roll_deg,
                    ins_x_in: o.ins[0],
                    ins_y_in: o.ins[1],
                    est_x_in: o.estimate[0],
                    est_y_in: o.estimate[1],
                    error_in: e[0].hypot(e[1]),
                    locked_in: locked_in(e, self.tolerance_in),
                    cov_xx_in2: o.covariance_in2.map(|c| c[0][0]),
                    cov_xy_in2: o.covariance_in2.map(|c| c[0][1]),
                    cov_yy_in2: o.covariance_in2.map(|c| c[1][1]),
                    nees: o.covariance_in2.and_then(|c| nees(e, c)).filter(|v| v.is_finite()),
                    window_map_cells: o.map_error.map(|m| m.cells),
                    window_map_rms_error_in: o.map_error.filter(|m| m.cells > 0).map(|m| m.rms_in),
                    window_map_mean_error_in: o.map_error.filter(|m| m.cells > 0).map(|m| m.mean_in),
                    failed: o.failed,
                    evaluations: o.evaluations,
                    wall_ms: o.wall_s * 1e3,
                }
            })
            .collect()
    }

    /// The run's row for one estimator, from its frame rows and its built map's error.
    pub fn walk_row(&self, frames: &[FrameRow], map: Option<navigation::MapError>) -> WalkRow {
        let mut row = walk_row(self.run, self.seed, frames, self.divergence_in);
        if let Some(m) = map {
            row.map_cells = Some(m.cells);
            row.map_mean_error_in = (m.cells > 0).then_some(m.mean_in);
            row.map_rms_error_in = (m.cells > 0).then_some(m.rms_in);
        }
        row
    }
}

/// A run's row from its frame rows (one estimator, in frame order).
pub fn walk_row(run: u64, seed: u64, frames: &[FrameRow], divergence_in: f64) -> WalkRow {
    let n = frames.len();
    let errors: Vec<f64> = frames.iter().map(|f| f.error_in).collect();
    let final_error_in = errors.last().copied().unwrap_or(0.0);
    WalkRow {
        run,
        seed,
        estimator_index: frames.first().map_or(0, |f| f.estimator_index),
        estimator: frames.first().map_or_else(String::new, |f| f.estimator.clone()),
        frames: n,
        final_error_in,
        max_error_in: errors.iter().copied().fold(0.0, f64::max),
        mean_error_in: if n > 0 { errors.iter().sum::<f64>() / n as f64 } else { 0.0 },
        locked_fraction: if n > 0 { frames.iter().filter(|f| f.locked_in).count() as f64 / n as f64 } else { 0.0 },
        first_lock_s: frames.iter().find(|f| f.locked_in).map(|f| f.time_s),
        diverged: final_error_in > divergence_in,
        failed_frames: frames.iter().filter(|f| f.failed).count(),
        evaluations: frames.iter().map(|f| f.evaluations).sum(),
        map_cells: None,
        map_mean_error_in: None,
        map_rms_error_in: None,
        wall_ms: frames.iter().map(|f| f.wall_ms).sum(),
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::exec::table;

    #[test]
    fn rows_round_trip_through_their_tables() {
        let f = FrameRow { run: 1, estimator: "grid".into(), time_s: 0.5, wall_ms: 1.25, ..Default::default() };
        let w = WalkRow {
            run: 1,
            estimator: "grid".into(),
            first_lock_s: None,
            map_cells: Some(12),
            map_rms_error_in: Some(0.5),
            ..Default::default()
        };
        let dir = tempfile::tempdir().unwrap();
        let (fp, wp) = (dir.path().join("frames.csv"), dir.path().join("walks.csv"));
        table::write_all(&fp, &table::struct_header::<FrameRow>(), std::slice::from_ref(&f)).unwrap();
        table::write_all(&wp, &table::struct_header::<WalkRow>(), std::slice::from_ref(&w)).unwrap();
        let back: Vec<FrameRow> = table::read_rows(&fp, &table::struct_header::<FrameRow>(), 1000).unwrap();
        let wback: Vec<WalkRow> = table::read_rows(&wp, &table::struct_header::<WalkRow>(), 1000).unwrap();
        assert_eq!((back, wback), (vec![f], vec![w]));
    }

    #[test]
    fn frame_rows_carry_the_covariance_and_the_nees_of_the_true_error() {
        let outcome = |cov| FrameOutcome {
            ins: [0.0, 0.0],
            estimate: [12.0, -18.0],
            evaluations: 3,
            covariance_in2: cov,
            failed: false,
            map_error: None,
            wall_s: 0.0,
        };
        let frames = RunFrames {
            run: 0,
            seed: 1,
            truth: &[[10.0, -20.0], [10.0, -20.0]],
            poses: &[terrain_sim::Pose::level(10.0, -20.0, -120.0); 2],
            times_s: &[0.0, 0.5],
            distances_in: &[0.0, 6.0],
            tolerance_in: 3.0,
            divergence_in: 36.0,
        };
        let rows = frames.frame_rows(1, "grid", &[outcome(Some([[4.0, 0.0], [0.0, 1.0]])), outcome(None)]);
        // Error (2, 2): 2^2 / 4 + 2^2 / 1 = 5.
        assert_eq!((rows[0].cov_xx_in2, rows[0].cov_xy_in2, rows[0].cov_yy_in2), (Some(4.0), Some(0.0), Some(1.0)));
        assert_eq!(rows[0].nees, Some(5.0));
        assert_eq!((rows[1].cov_xx_in2, rows[1].nees), (None, None));
    }

    #[test]
    fn frame_rows_carry_the_error_of_the_window_matched_against() {
        let outcome = |map_error| FrameOutcome {
            ins: [0.0, 0.0],
            estimate: [10.0, -20.0],
            evaluations: 3,
            covariance_in2: None,
            failed: false,
            map_error,
            wall_s: 0.0,
        };
        let frames = RunFrames {
            run: 0,
            seed: 1,
            truth: &[[10.0, -20.0]; 3],
            poses: &[terrain_sim::Pose::level(10.0, -20.0, -120.0); 3],
            times_s: &[0.0, 0.5, 1.0],
            distances_in: &[0.0, 6.0, 12.0],
            tolerance_in: 3.0,
            divergence_in: 36.0,
        };
        let some = |cells| Some(navigation::MapError { cells, mean_in: -0.5, rms_in: 2.0 });
        let rows = frames.frame_rows(1, "grid", &[outcome(None), outcome(some(40)), outcome(some(0))]);
        let cols = |r: &FrameRow| (r.window_map_cells, r.window_map_rms_error_in, r.window_map_mean_error_in);
        assert_eq!(cols(&rows[0]), (None, None, None));
        assert_eq!(cols(&rows[1]), (Some(40), Some(2.0), Some(-0.5)));
        assert_eq!(cols(&rows[2]), (Some(0), None, None), "no cell: no error");
    }

    #[test]
    fn a_walk_row_summarises_its_frames() {
        let frame = |k: usize, e: f64, locked: bool| FrameRow {
            frame: k,
            time_s: k as f64 / 2.0,
            error_in: e,
            locked_in: locked,
            evaluations: 10,
            ..Default::default()
        };
        let frames = [frame(0, 8.0, false), frame(1, 2.0, true), frame(2, 40.0, false)];
        let w = walk_row(0, 9, &frames, 36.0);
        assert_eq!((w.final_error_in, w.max_error_in, w.mean_error_in), (40.0, 40.0, 50.0 / 3.0));
        assert_eq!((w.first_lock_s, w.diverged, w.evaluations), (Some(0.5), true, 30));
        assert!((w.locked_fraction - 1.0 / 3.0).abs() < 1e-12);
    }
}
