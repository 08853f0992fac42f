//! `uncertainty.csv`: how sure the estimates say they are, against how
//! good they are and the best any unbiased estimator could be. Per
//! estimator, terrain, sigma and scan (the estimate after 1, 2, ... frames):
//!
//! - **efficiency**: the RMSE of the locked-in estimates over the RMS of
//!   the Cramér-Rao bound at their true poses, `sqrt(mean(dx^2 + dy^2)) /
//!   sqrt(mean(crlb_x^2 + crlb_y^2))`; 1 is the bound;
//! - **NEES** of the locked-in estimates with a covariance: the mean
//!   `e^T P^-1 e` and its 95% band for a consistent 2-D estimator over that
//!   many trials (Bar-Shalom's test: the sum is chi-square with 2n degrees
//!   of freedom);
//! - **false fixes**: estimates not flagged `suspect` that are not locked
//!   in, as a rate over all trials with its Wilson interval (trials that
//!   share a pose are not independent, so read it as a lower bound on the
//!   width);
//! - the rates of `suspect` and `degenerate` flags.
//!
//! Only locked-in estimates enter efficiency and NEES: a false fix is
//! counted as such, not averaged into the accuracy of the fixes.

use super::row::{ScanRow, TrialRow};
use crate::sinks::stats::wilson;
use estimators::uncertainty::nees_mean_band;
use serde::{Deserialize, Serialize};
use std::collections::BTreeMap;
use std::fmt::Write as _;
use terrain_sim::csv_float as fmt;

/// One line of `uncertainty.csv`.
#[derive(Debug, Clone, Default, PartialEq, Serialize, Deserialize)]
pub struct UncertaintyRow {
    /// Estimator index (experiment order).
    pub estimator_index: usize,
    /// Estimator label.
    pub estimator: String,
    /// Terrain.
    pub terrain: String,
    /// Sigma, inches.
    #[serde(with = "fmt::float")]
    pub sigma_in: f64,
    /// Frames so far (1-based scan number).
    pub scan: u32,
    /// Trials.
    pub trials: u64,
    /// Locked-in trials after this scan.
    #[serde(rename = "locked_trials")]
    pub locked_in: u64,
    /// RMSE of the locked-in estimates, inches.
    #[serde(with = "fmt::float::opt")]
    pub rmse_locked_in: Option<f64>,
    /// RMS of the Cramér-Rao bound over the same trials, inches.
    #[serde(with = "fmt::float::opt")]
    pub crlb_rms_in: Option<f64>,
    /// `rmse_locked_in / crlb_rms_in` (1 is the bound).
    #[serde(with = "fmt::float::opt")]
    pub efficiency: Option<f64>,
    /// Locked-in estimates with no error at all (a criterion that is
    /// piecewise constant lets a search land exactly on the truth).
    pub zero_error_trials: u64,
    /// Locked-in trials with a covariance (the NEES sample).
    pub nees_trials: u64,
    /// Mean NEES over them.
    #[serde(with = "fmt::float::opt")]
    pub mean_nees: Option<f64>,
    /// Lower end of the 95% band of a consistent estimator's mean NEES.
    #[serde(with = "fmt::float::opt")]
    pub nees_band_lo: Option<f64>,
    /// Upper end of the band.
    #[serde(with = "fmt::float::opt")]
    pub nees_band_hi: Option<f64>,
    /// Estimates flagged suspect.
    #[serde(rename = "suspect_trials")]
    pub suspect: u64,
    /// Estimates not flagged suspect and not locked in.
    pub false_fixes: u64,
    /// `false_fixes / trials`.
    #[serde(with = "fmt::fixed6")]
    pub false_fix_rate: f64,
    /// Lower end of its Wilson 95% interval.
    #[serde(with = "fmt::fixed6")]
    pub false_fix_lo: f64,
    /// Upper end.
    #[serde(with = "fmt::fixed6")]
    pub false_fix_hi: f64,
    /// Estimates flagged degenerate (of those where the estimator can tell).
    #[serde(rename = "degenerate_trials")]
    pub degenerate: u64,
}

/// The rows of a lock-in run as `uncertainty.csv` lines; empty when no
/// estimate has a covariance and no trial a bound (noise off, say).
pub fn summarise(rows: &[TrialRow]) -> Vec<UncertaintyRow> {
    type Key = (usize, String, u64, u32);
    let mut groups: BTreeMap<Key, (String, f64, Vec<ScanRow>)> = BTreeMap::new();
    for r in rows {
        let scans = if r.per_scan.is_empty() { vec![final_as_scan(r)] } else { r.per_scan.clone() };
        for s in scans {
            let key = (r.estimator_index, r.terrain.clone(), r.sigma_in.to_bits(), s.scan);
            groups.entry(key).or_insert_with(|| (r.estimator.clone(), r.sigma_in, Vec::new())).2.push(s);
        }
    }
    let any = groups.values().flat_map(|g| &g.2).any(|s| s.crlb_x_in.is_some() || s.cov_xx_in2.is_some());
    if !any {
        return Vec::new();
    }
    groups
        .into_iter()
        .map(|((ei, terrain, _, scan), (estimator, sigma_in, g))| {
            let n = g.len() as u64;
            let locked: Vec<&ScanRow> = g.iter().filter(|s| s.locked_in).collect();
            let mse = mean(locked.iter().map(|s| s.error_dx_in.powi(2) + s.error_dy_in.powi(2)));
            let bounds: Option<Vec<f64>> =
                locked.iter().map(|s| Some(s.crlb_x_in?.powi(2) + s.crlb_y_in?.powi(2))).collect();
            let crlb_ms = bounds.and_then(|b| mean(b.into_iter()));
            let nees: Vec<f64> = locked.iter().filter_map(|s| s.nees).collect();
            let band = (!nees.is_empty()).then(|| nees_mean_band(nees.len(), 2, 0.95));
            let suspect = g.iter().filter(|s| s.suspect).count() as u64;
            let false_fixes = g.iter().filter(|s| !s.suspect && !s.locked_in).count() as u64;
            let (ff_lo, ff_hi) = wilson(false_fixes, n);
            UncertaintyRow {
                estimator_index: ei,
                estimator,
                terrain,
                sigma_in,
                scan,
                trials: n,
                locked_in: locked.len() as u64,
                rmse_locked_in: mse.map(f64::sqrt),
                crlb_rms_in: crlb_ms.map(f64::sqrt),
                efficiency: match (mse, crlb_ms) {
                    (Some(m), Some(c)) if c > 0.0 => Some((m / c).sqrt()),
                    _ => None,
                },
                zero_error_trials: locked.iter().filter(|s| s.error_dx_in == 0.0 && s.error_dy_in == 0.0).count()
                    as u64,
                nees_trials: nees.len() as u64,
                mean_nees: mean(nees.iter().copied()),
                nees_band_lo: band.map(|b| b.0),
                nees_band_hi: band.map(|b| b.1),
                suspect,
                false_fixes,
                false_fix_rate: if n == 0 { 0.0 } else { false_fixes as f64 / n as f64 },
                false_fix_lo: ff_lo,
                false_fix_hi: ff_hi,
                degenerate: g.iter().filter(|s| s.degenerate == Some(true)).count() as u64,
            }
        })
        .collect()
}

/// A row without per-scan records (a table from a run with one scan
/// written before `scans.csv` existed) as its last scan.
fn final_as_scan(r: &TrialRow) -> ScanRow {
    ScanRow {
        trial: r.trial,
        estimator_index: r.estimator_index,
        estimator: r.estimator.clone(),
        scan: r.scans,
        est_x_in: r.est_x_in,
        est_y_in: r.est_y_in,
        error_dx_in: r.error_dx_in,
        error_dy_in: r.error_dy_in,
        error_norm_in: r.error_norm_in,
        locked_in: r.locked_in,
        evaluations: r.evaluations,
        cov_xx_in2: r.cov_xx_in2,
        cov_xy_in2: r.cov_xy_in2,
        cov_yy_in2: r.cov_yy_in2,
        crlb_x_in: r.crlb_x_in,
        crlb_y_in: r.crlb_y_in,
        nees: r.nees,
        suspect: r.suspect,
        degenerate: r.degenerate,
    }
}

/// The mean, `None` for no values.
fn mean(v: impl Iterator<Item = f64>) -> Option<f64> {
    let (s, n) = v.fold((0.0, 0usize), |(s, n), x| (s + x, n + 1));
    (n > 0).then(|| s / n as f64)
}

/// `uncertainty.csv` text.
pub fn to_csv(rows: &[UncertaintyRow]) -> anyhow::Result<Vec<u8>> {
    let mut w = csv::Writer::from_writer(Vec::new());
    for r in rows {
        w.serialize(r)?;
    }
    w.into_inner().map_err(|e| anyhow::anyhow!("{e}"))
}

/// The report's table for one terrain: per estimator and sigma, after the
/// last scan, the lock-in count, efficiency, mean NEES against its band
/// and the false-fix rate. `ranging` is the world's ranging method: the
/// bound is computed on the bilinear surface, so with another method the
/// report says that it does not bound that criterion.
pub fn section(rows: &[UncertaintyRow], terrain: &str, ranging: &str) -> String {
    let last = rows.iter().filter(|r| r.terrain == terrain).map(|r| r.scan).max().unwrap_or(0);
    let mine: Vec<&UncertaintyRow> = rows.iter().filter(|r| r.terrain == terrain && r.scan == last).collect();
    if mine.is_empty() {
        return String::new();
    }
    let opt = |v: Option<f64>, p: usize| v.map_or("–".to_string(), |v| format!("{v:.p$}"));
    let mut s = format!(
        "\n#### How sure the estimates are (after scan {last})\n\n\
         Efficiency = RMSE of the locked-in estimates / RMS Cramér-Rao bound at their true poses (1 is the bound). \
         NEES over the locked-in estimates with a covariance, against the 95% band of a consistent estimator. \
         A false fix is an estimate that is not locked in and not flagged suspect (Wilson 95% interval). \
         Per-scan values are in `uncertainty.csv`.{}\n\n\
         | estimator | sigma (in) | locked | RMSE (in) | CRLB (in) | efficiency | mean NEES [95% band] | suspect | false fixes | degenerate |\n\
         |---|---|---|---|---|---|---|---|---|---|\n",
        if ranging == "exact-bilinear" {
            String::new()
        } else {
            let zero: u64 = mine.iter().map(|r| r.zero_error_trials).sum();
            let locked: u64 = mine.iter().map(|r| r.locked_in).sum();
            format!(
                " The bound is that of the bilinear surface; these frames are measured and predicted with `{ranging}` ranging, whose criterion is piecewise constant between cell crossings, so an efficiency below 1 says nothing against the bound (here {zero} of the {locked} locked-in estimates have no error at all): run with `exact-bilinear` ranging to compare with it."
            )
        }
    );
    for r in mine {
        let nees = match (r.mean_nees, r.nees_band_lo, r.nees_band_hi) {
            (Some(m), Some(lo), Some(hi)) => {
                let verdict = if m < lo {
                    " (pessimistic)"
                } else if m > hi {
                    " (overconfident)"
                } else {
                    ""
                };
                format!("{m:.2} [{lo:.2}, {hi:.2}]{verdict}, n = {}", r.nees_trials)
            }
            _ => "–".into(),
        };
        let _ = writeln!(
            s,
            "| {} | {} | {}/{} | {} | {} | {} | {} | {} | {:.1}% [{:.1}, {:.1}] | {} |",
            r.estimator,
            r.sigma_in,
            r.locked_in,
            r.trials,
            opt(r.rmse_locked_in, 3),
            opt(r.crlb_rms_in, 3),
            opt(r.efficiency, 2),
            nees,
            r.suspect,
            100.0 * r.false_fix_rate,
            100.0 * r.false_fix_lo,
            100.0 * r.false_fix_hi,
            r.degenerate
        );
    }
    s
}
