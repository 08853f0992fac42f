//! `summary.csv`: per estimator and axis point, the lock-in rate with its
//! Wilson 95% interval, median and 90th-percentile error, median evaluations.

use super::row::TrialRow;
use crate::sinks::stats::{quantile, wilson};
use serde::{Deserialize, Serialize};
use std::collections::BTreeMap;
use terrain_sim::csv_float as fmt;

/// One line of the summary.
#[derive(Debug, Clone, Default, PartialEq, Serialize, Deserialize)]
pub struct SummaryRow {
    /// Estimator index (experiment order).
    pub estimator_index: usize,
    /// Estimator label.
    pub estimator: String,
    /// Terrain.
    pub terrain: String,
    /// Sigma, inches.
    #[serde(with = "fmt::float")]
    pub sigma_in: f64,
    /// Offset magnitude, inches.
    #[serde(with = "fmt::float")]
    pub offset_in: f64,
    /// Offset x component for `[dx, dy]` offsets (the column is left out
    /// of a magnitude sweep's summary, where it has no value).
    #[serde(with = "fmt::float::opt", default, skip_serializing_if = "Option::is_none")]
    pub offset_dx_in: Option<f64>,
    /// Offset y component for `[dx, dy]` offsets (likewise).
    #[serde(with = "fmt::float::opt", default, skip_serializing_if = "Option::is_none")]
    pub offset_dy_in: Option<f64>,
    /// Trials.
    pub trials: u64,
    /// Locked-in trials.
    #[serde(rename = "locked_trials")]
    pub locked_in: u64,
    /// Lock-in rate.
    #[serde(with = "fmt::fixed6")]
    pub lock_rate: f64,
    /// Lower end of the Wilson 95% interval of the rate.
    #[serde(with = "fmt::fixed6")]
    pub wilson_lo: f64,
    /// Upper end of the Wilson 95% interval.
    #[serde(with = "fmt::fixed6")]
    pub wilson_hi: f64,
    /// Median error norm, inches.
    #[serde(with = "fmt::fixed6")]
    pub median_error_in: f64,
    /// 90th-percentile error norm, inches.
    #[serde(with = "fmt::fixed6")]
    pub p90_error_in: f64,
    /// Median evaluations.
    #[serde(with = "fmt::float")]
    pub median_evaluations: f64,
}

impl SummaryRow {
    /// The offset components of a `[dx, dy]` point.
    pub fn offset(&self) -> Option<[f64; 2]> {
        Some([self.offset_dx_in?, self.offset_dy_in?])
    }
}

/// Order-preserving key of an axis point (floats by their bits).
type Key = (usize, String, u64, u64, u64, u64);

/// Groups trial rows into summary rows, per estimator and axis point
/// (terrain, sigma, offset magnitude, or offset components for `[dx, dy]`
/// offsets), in order of first appearance within each estimator.
pub fn summarise(rows: &[TrialRow], xy: bool) -> Vec<SummaryRow> {
    let mut groups: BTreeMap<Key, Vec<&TrialRow>> = BTreeMap::new();
    let mut order: Vec<Key> = Vec::new();
    for r in rows {
        let key: Key = (
            r.estimator_index,
            r.terrain.clone(),
            r.sigma_in.to_bits(),
            if xy { 0 } else { r.offset_in.to_bits() },
            if xy { r.offset_dx_in.to_bits() } else { 0 },
            if xy { r.offset_dy_in.to_bits() } else { 0 },
        );
        let g = groups.entry(key.clone()).or_default();
        if g.is_empty() {
            order.push(key);
        }
        g.push(r);
    }
    // Rows arrive sorted by trial; keep first-appearance order within each estimator.
    order.sort_by_key(|k| k.0);
    order
        .iter()
        .map(|k| {
            let g = &groups[k];
            let errors: Vec<f64> = g.iter().map(|r| r.error_norm_in).collect();
            let evals: Vec<f64> = g.iter().map(|r| r.evaluations as f64).collect();
            let locked = g.iter().filter(|r| r.locked_in).count() as u64;
            let n = g.len() as u64;
            let (lo, hi) = wilson(locked, n);
            SummaryRow {
                estimator_index: k.0,
                estimator: g[0].estimator.clone(),
                terrain: k.1.clone(),
                sigma_in: g[0].sigma_in,
                offset_in: g[0].offset_in,
                offset_dx_in: xy.then_some(g[0].offset_dx_in),
                offset_dy_in: xy.then_some(g[0].offset_dy_in),
                trials: n,
                locked_in: locked,
                lock_rate: if n == 0 { f64::NAN } else { locked as f64 / n as f64 },
                wilson_lo: lo,
                wilson_hi: hi,
                median_error_in: quantile(&errors, 0.5),
                p90_error_in: quantile(&errors, 0.9),
                median_evaluations: quantile(&evals, 0.5),
            }
        })
        .collect()
}

/// `summary.csv` text.
pub fn to_csv(rows: &[SummaryRow]) -> anyhow::Result<Vec<u8>> {
    let mut w = csv::Writer::from_writer(Vec::new());
    if rows.is_empty() {
        w.write_record(crate::exec::table::struct_header::<SummaryRow>())?;
    }
    for r in rows {
        w.serialize(r)?;
    }
    w.into_inner().map_err(|e| anyhow::anyhow!("{e}"))
}
