//! `trials.csv`: one [`TrialRow`] per trial and estimator.

use super::sweep::TrialPoint;
use super::trial::{locked_in, TrialOutcome};
use crate::exec::format;
use serde::{Deserialize, Serialize};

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
    #[serde(serialize_with = "format::display")]
    pub sigma_in: f64,
    /// Offset magnitude, inches.
    #[serde(serialize_with = "format::display")]
    pub offset_in: f64,
    /// Offset direction, degrees from +x toward +y.
    #[serde(serialize_with = "format::display")]
    pub direction_deg: f64,
    /// Offset x component, inches.
    #[serde(serialize_with = "format::display")]
    pub offset_dx_in: f64,
    /// Offset y component, inches.
    #[serde(serialize_with = "format::display")]
    pub offset_dy_in: f64,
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
    #[serde(serialize_with = "format::display")]
    pub true_x_in: f64,
    /// True y, inches.
    #[serde(serialize_with = "format::display")]
    pub true_y_in: f64,
    /// INS x, inches.
    #[serde(serialize_with = "format::display")]
    pub ins_x_in: f64,
    /// INS y, inches.
    #[serde(serialize_with = "format::display")]
    pub ins_y_in: f64,
    /// Estimated x, inches.
    #[serde(serialize_with = "format::display")]
    pub est_x_in: f64,
    /// Estimated y, inches.
    #[serde(serialize_with = "format::display")]
    pub est_y_in: f64,
    /// Error x, inches.
    #[serde(serialize_with = "format::display")]
    pub error_dx_in: f64,
    /// Error y, inches.
    #[serde(serialize_with = "format::display")]
    pub error_dy_in: f64,
    /// Error norm, inches.
    #[serde(serialize_with = "format::display")]
    pub error_norm_in: f64,
    /// Within the tolerance on each axis after the last scan.
    pub locked_in: bool,
    /// Criterion evaluations over all scans.
    pub evaluations: u64,
    /// Iterations over all scans.
    pub iterations: u64,
    /// Status of the last search (`error` when the estimator failed).
    pub status: String,
    /// Error norm after the first scan, inches.
    #[serde(serialize_with = "format::display_opt")]
    pub error_first_scan_in: Option<f64>,
    /// Locked in after the first scan.
    pub locked_in_first_scan: Option<bool>,
    /// One character per scan: `1` locked in after it, `0` not.
    pub locked_per_scan: String,
    /// Error norms after each scan, `;`-separated, 4 decimals.
    pub error_per_scan_in: String,
    /// Wall time of the searches, milliseconds.
    #[serde(serialize_with = "format::fixed3")]
    pub wall_ms: f64,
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
        let (estimate, evaluations, iterations, status, wall_s, per_scan) = match outcome {
            Some(o) => (
                o.estimate,
                o.evaluations,
                o.iterations,
                o.status.name().to_string(),
                o.wall_s,
                o.error_per_scan_in.iter().copied().zip(o.locked_per_scan.iter().copied()).collect::<Vec<_>>(),
            ),
            None => (ins, 0, 0, "error".to_string(), 0.0, Vec::new()),
        };
        let first = per_scan.first().copied();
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
            locked_in: locked_in(err, ctx.tolerance_in),
            evaluations,
            iterations,
            status,
            error_first_scan_in: first.map(|f| f.0),
            locked_in_first_scan: first.map(|f| f.1),
            locked_per_scan: per_scan.iter().map(|p| if p.1 { '1' } else { '0' }).collect(),
            error_per_scan_in: per_scan.iter().map(|p| format!("{:.4}", p.0)).collect::<Vec<_>>().join(";"),
            wall_ms: wall_s * 1e3,
        }
    }

    /// Whether the estimate was locked in after scan `k` (1-based).
    pub fn locked_after(&self, k: usize) -> bool {
        self.locked_per_scan.as_bytes().get(k.wrapping_sub(1)) == Some(&b'1')
    }

    /// The error norm after scan `k` (1-based), NaN when there is none.
    pub fn error_after(&self, k: usize) -> f64 {
        self.error_per_scan_in.split(';').nth(k.wrapping_sub(1)).and_then(|e| e.parse::<f64>().ok()).unwrap_or(f64::NAN)
    }
}
