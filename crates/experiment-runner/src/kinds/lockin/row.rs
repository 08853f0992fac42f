//! `trials.csv`: one [`TrialRow`] per trial and estimator; `scans.csv`: one
//! [`ScanRow`] per trial, estimator and scan (long format).

use super::sweep::TrialPoint;
use super::trial::{locked_in, ScanOutcome, TrialOutcome, Uncertainty};
use serde::{Deserialize, Serialize};
use terrain_sim::csv_float as fmt;

/// One row of `trials.csv`: a trial's axis values, the estimator, and what
/// it found. The header is the field names, in order. `wall_ms` is the only
/// column that differs between runs of one seed.
#[derive(Debug, Clone, Default, PartialEq, Serialize, Deserialize)]
pub struct TrialRow {
    /// Trial index (the sweep order).
    pub trial: u64,
    /// The trial's seed.
    pub seed: u64,
    /// Terrain, as the experiment names it.
    pub terrain: String,
    /// Pose index within the terrain's poses.
    pub pose: usize,
    /// Which set the pose belongs to: `sampled`, `listed` or `reference`
    /// (the reference pose, by default or from `reference_trials`).
    pub pose_set: String,
    /// Assumed INS sigma, inches.
    #[serde(with = "fmt::float")]
    pub sigma_in: f64,
    /// Offset magnitude, inches.
    #[serde(with = "fmt::float")]
    pub offset_in: f64,
    /// Offset direction, degrees from +x toward +y.
    #[serde(with = "fmt::float")]
    pub direction_deg: f64,
    /// Offset x component, inches.
    #[serde(with = "fmt::float")]
    pub offset_dx_in: f64,
    /// Offset y component, inches.
    #[serde(with = "fmt::float")]
    pub offset_dy_in: f64,
    /// INS heading error (INS heading minus true heading), degrees.
    #[serde(with = "fmt::float")]
    pub ins_heading_error_deg: f64,
    /// Repetition within the axis point.
    pub rep: usize,
    /// Estimator index within the experiment.
    pub estimator_index: usize,
    /// Estimator label.
    pub estimator: String,
    /// Criterion name.
    pub criterion: String,
    /// Ranging method.
    pub ranging: String,
    /// Noise model.
    pub noise: String,
    /// Frames per trial.
    pub scans: u32,
    /// True x, inches.
    #[serde(with = "fmt::float")]
    pub true_x_in: f64,
    /// True y, inches.
    #[serde(with = "fmt::float")]
    pub true_y_in: f64,
    /// INS x, inches.
    #[serde(with = "fmt::float")]
    pub ins_x_in: f64,
    /// INS y, inches.
    #[serde(with = "fmt::float")]
    pub ins_y_in: f64,
    /// Estimated x, inches.
    #[serde(with = "fmt::float")]
    pub est_x_in: f64,
    /// Estimated y, inches.
    #[serde(with = "fmt::float")]
    pub est_y_in: f64,
    /// Error x, inches.
    #[serde(with = "fmt::float")]
    pub error_dx_in: f64,
    /// Error y, inches.
    #[serde(with = "fmt::float")]
    pub error_dy_in: f64,
    /// Error norm, inches.
    #[serde(with = "fmt::float")]
    pub error_norm_in: f64,
    /// The estimate's heading minus the true heading, degrees (empty where
    /// the estimator held heading at the INS value: then the heading error
    /// is `ins_heading_error_deg`).
    #[serde(with = "fmt::float::opt")]
    pub heading_error_deg: Option<f64>,
    /// Within the tolerance on each axis after the last scan.
    pub locked_in: bool,
    /// Criterion evaluations over all scans.
    pub evaluations: u64,
    /// Iterations over all scans.
    pub iterations: u64,
    /// Status of the last search (`error` when the estimator failed).
    pub status: String,
    /// Error norm after the first scan, inches.
    #[serde(with = "fmt::float::opt")]
    pub error_first_scan_in: Option<f64>,
    /// Locked in after the first scan.
    pub locked_in_first_scan: Option<bool>,
    /// The estimate's covariance, xx, square inches (empty where the
    /// estimator gives none).
    #[serde(with = "fmt::float::opt")]
    pub cov_xx_in2: Option<f64>,
    /// The covariance, xy, square inches.
    #[serde(with = "fmt::float::opt")]
    pub cov_xy_in2: Option<f64>,
    /// The covariance, yy, square inches.
    #[serde(with = "fmt::float::opt")]
    pub cov_yy_in2: Option<f64>,
    /// The Cramer-Rao bound on x at the true pose after the frames so far,
    /// inches (empty without range noise or where the information is singular).
    #[serde(with = "fmt::float::opt")]
    pub crlb_x_in: Option<f64>,
    /// The Cramer-Rao bound on y, inches.
    #[serde(with = "fmt::float::opt")]
    pub crlb_y_in: Option<f64>,
    /// The normalised estimation error squared under the covariance.
    #[serde(with = "fmt::float::opt")]
    pub nees: Option<f64>,
    /// The estimator flagged the estimate as a possible false fix.
    pub suspect: bool,
    /// The estimator flagged the frame as degenerate at the estimate
    /// (empty where it cannot tell).
    pub degenerate: Option<bool>,
    /// Wall time of the searches, milliseconds.
    #[serde(with = "fmt::fixed3")]
    pub wall_ms: f64,
    /// The estimate after each scan (from `scans.csv`; not a column).
    #[serde(skip)]
    pub per_scan: Vec<ScanRow>,
}

/// One row of `scans.csv`: a trial's estimate after one scan.
#[derive(Debug, Clone, Default, PartialEq, Serialize, Deserialize)]
pub struct ScanRow {
    /// Trial index.
    pub trial: u64,
    /// Estimator index within the experiment.
    pub estimator_index: usize,
    /// Estimator label.
    pub estimator: String,
    /// Scan number, 1-based.
    pub scan: u32,
    /// Estimated x after this scan, inches.
    #[serde(with = "fmt::float")]
    pub est_x_in: f64,
    /// Estimated y, inches.
    #[serde(with = "fmt::float")]
    pub est_y_in: f64,
    /// Error x, inches.
    #[serde(with = "fmt::float")]
    pub error_dx_in: f64,
    /// Error y, inches.
    #[serde(with = "fmt::float")]
    pub error_dy_in: f64,
    /// Error norm, inches.
    #[serde(with = "fmt::float")]
    pub error_norm_in: f64,
    /// Within the tolerance on each axis after this scan.
    pub locked_in: bool,
    /// Criterion evaluations of this scan's search.
    pub evaluations: u64,
    /// The estimate's covariance, xx, square inches (empty where the
    /// estimator gives none).
    #[serde(with = "fmt::float::opt")]
    pub cov_xx_in2: Option<f64>,
    /// The covariance, xy, square inches.
    #[serde(with = "fmt::float::opt")]
    pub cov_xy_in2: Option<f64>,
    /// The covariance, yy, square inches.
    #[serde(with = "fmt::float::opt")]
    pub cov_yy_in2: Option<f64>,
    /// The Cramer-Rao bound on x at the true pose after the frames so far,
    /// inches (empty without range noise or where the information is singular).
    #[serde(with = "fmt::float::opt")]
    pub crlb_x_in: Option<f64>,
    /// The Cramer-Rao bound on y, inches.
    #[serde(with = "fmt::float::opt")]
    pub crlb_y_in: Option<f64>,
    /// The normalised estimation error squared under the covariance.
    #[serde(with = "fmt::float::opt")]
    pub nees: Option<f64>,
    /// The estimator flagged the estimate as a possible false fix.
    pub suspect: bool,
    /// The estimator flagged the frame as degenerate at the estimate
    /// (empty where it cannot tell).
    pub degenerate: Option<bool>,
}

/// What the row needs to know besides the trial and the outcome.
pub struct RowContext<'a> {
    /// Terrain label.
    pub terrain: &'a str,
    /// The pose's set label.
    pub pose_set: &'a str,
    /// Criterion name.
    pub criterion: &'a str,
    /// Ranging name.
    pub ranging: &'a str,
    /// Noise name.
    pub noise: &'a str,
    /// Frames per trial.
    pub scans: u32,
    /// Lock-in tolerance, inches.
    pub tolerance_in: f64,
    /// The true position.
    pub truth: [f64; 2],
}

impl TrialRow {
    /// The row of estimator `index` (`label`) in trial `t`: its outcome, or,
    /// when it failed, the INS position with status `error`.
    pub fn new(
        t: &TrialPoint,
        ctx: &RowContext<'_>,
        index: usize,
        label: &str,
        outcome: Option<&TrialOutcome>,
    ) -> TrialRow {
        let truth = ctx.truth;
        let ins = [truth[0] + t.offset[0], truth[1] + t.offset[1]];
        let (estimate, evaluations, iterations, status, wall_s, scans): (_, _, _, _, _, &[ScanOutcome]) = match outcome
        {
            Some(o) => (o.estimate, o.evaluations, o.iterations, o.status.name().to_string(), o.wall_s, &o.per_scan),
            None => (ins, 0, 0, "error".to_string(), 0.0, &[]),
        };
        let u = outcome.map(|o| o.uncertainty).unwrap_or_default();
        let per_scan: Vec<ScanRow> = scans
            .iter()
            .enumerate()
            .map(|(k, s)| ScanRow {
                trial: t.index,
                estimator_index: index,
                estimator: label.to_string(),
                scan: k as u32 + 1,
                est_x_in: s.estimate[0],
                est_y_in: s.estimate[1],
                error_dx_in: s.error_in[0],
                error_dy_in: s.error_in[1],
                error_norm_in: s.error_in[0].hypot(s.error_in[1]),
                locked_in: s.locked_in,
                evaluations: s.evaluations,
                cov_xx_in2: cov(&s.uncertainty, 0, 0),
                cov_xy_in2: cov(&s.uncertainty, 0, 1),
                cov_yy_in2: cov(&s.uncertainty, 1, 1),
                crlb_x_in: s.uncertainty.crlb_in.map(|c| c[0]),
                crlb_y_in: s.uncertainty.crlb_in.map(|c| c[1]),
                nees: s.uncertainty.nees,
                suspect: s.uncertainty.suspect,
                degenerate: s.uncertainty.degenerate,
            })
            .collect();
        let first = per_scan.first().map(|s| (s.error_norm_in, s.locked_in));
        let err = [estimate[0] - truth[0], estimate[1] - truth[1]];
        TrialRow {
            trial: t.index,
            seed: t.seed,
            terrain: ctx.terrain.to_string(),
            pose: t.pose,
            pose_set: ctx.pose_set.to_string(),
            sigma_in: t.sigma_in,
            offset_in: t.offset_in,
            direction_deg: t.direction_deg,
            offset_dx_in: t.offset[0],
            offset_dy_in: t.offset[1],
            ins_heading_error_deg: t.heading_error_deg,
            rep: t.rep,
            estimator_index: index,
            estimator: label.to_string(),
            criterion: ctx.criterion.to_string(),
            ranging: ctx.ranging.to_string(),
            noise: ctx.noise.to_string(),
            scans: ctx.scans,
            true_x_in: truth[0],
            true_y_in: truth[1],
            ins_x_in: ins[0],
            ins_y_in: ins[1],
            est_x_in: estimate[0],
            est_y_in: estimate[1],
            error_dx_in: err[0],
            error_dy_in: err[1],
            error_norm_in: err[0].hypot(err[1]),
            heading_error_deg: outcome.and_then(|o| o.heading_error_deg),
            locked_in: locked_in(err, ctx.tolerance_in),
            evaluations,
            iterations,
            status,
            error_first_scan_in: first.map(|f| f.0),
            locked_in_first_scan: first.map(|f| f.1),
            cov_xx_in2: cov(&u, 0, 0),
            cov_xy_in2: cov(&u, 0, 1),
            cov_yy_in2: cov(&u, 1, 1),
            crlb_x_in: u.crlb_in.map(|c| c[0]),
            crlb_y_in: u.crlb_in.map(|c| c[1]),
            nees: u.nees,
            suspect: u.suspect,
            degenerate: u.degenerate,
            wall_ms: wall_s * 1e3,
            per_scan,
        }
    }

    /// Whether the estimate was locked in after scan `k` (1-based).
    pub fn locked_after(&self, k: usize) -> bool {
        self.per_scan.get(k.wrapping_sub(1)).is_some_and(|s| s.locked_in)
    }

    /// The error norm after scan `k` (1-based), NaN when there is none.
    pub fn error_after(&self, k: usize) -> f64 {
        self.per_scan.get(k.wrapping_sub(1)).map_or(f64::NAN, |s| s.error_norm_in)
    }

    /// Fills [`per_scan`](Self::per_scan) of `rows` from `scans` (both sorted, as the tables are).
    pub fn attach_scans(rows: &mut [TrialRow], scans: &[ScanRow]) {
        let mut by: std::collections::HashMap<(u64, usize), Vec<ScanRow>> = std::collections::HashMap::new();
        for s in scans {
            by.entry((s.trial, s.estimator_index)).or_default().push(s.clone());
        }
        for r in rows {
            r.per_scan = by.remove(&(r.trial, r.estimator_index)).unwrap_or_default();
        }
    }
}

/// Element `(i, j)` of the covariance, where there is one.
fn cov(u: &Uncertainty, i: usize, j: usize) -> Option<f64> {
    u.covariance_in2.map(|c| c[i][j])
}
