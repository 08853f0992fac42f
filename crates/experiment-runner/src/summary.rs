//! `summary.csv`: per estimator and axis point, the lock-in rate with its
//! Wilson 95% interval, median and 90th-percentile error, median evaluations.

use crate::trials_csv::Row;
use anyhow::Result;
use std::collections::BTreeMap;

/// The Wilson score interval for `k` successes in `n` trials at z = 1.96.
pub fn wilson(k: u64, n: u64) -> (f64, f64) {
    if n == 0 {
        return (0.0, 1.0);
    }
    let (n, p) = (n as f64, k as f64 / n as f64);
    let z = 1.959_963_984_540_054_f64;
    let z2 = z * z;
    let denom = 1.0 + z2 / n;
    let centre = (p + z2 / (2.0 * n)) / denom;
    let half = z * (p * (1.0 - p) / n + z2 / (4.0 * n * n)).sqrt() / denom;
    ((centre - half).max(0.0), (centre + half).min(1.0))
}

/// The q-quantile (0..=1) by linear interpolation between order statistics
/// (type 7, as numpy's default); NaN for no data.
pub fn quantile(values: &[f64], q: f64) -> f64 {
    let mut v: Vec<f64> = values.iter().copied().filter(|x| !x.is_nan()).collect();
    if v.is_empty() {
        return f64::NAN;
    }
    v.sort_by(|a, b| a.total_cmp(b));
    let h = (v.len() - 1) as f64 * q;
    let (lo, hi) = (h.floor() as usize, h.ceil() as usize);
    v[lo] + (h - lo as f64) * (v[hi] - v[lo])
}

/// One line of the summary.
#[derive(Debug, Clone, PartialEq)]
pub struct SummaryRow {
    /// Estimator index (experiment order).
    pub estimator_index: usize,
    /// Estimator label.
    pub estimator: String,
    /// Terrain.
    pub terrain: String,
    /// Sigma, inches.
    pub sigma_in: f64,
    /// Offset magnitude, inches.
    pub offset_in: f64,
    /// Offset components for a grid point.
    pub offset: Option<[f64; 2]>,
    /// Trials.
    pub trials: u64,
    /// Locked-in trials.
    pub locked: u64,
    /// Wilson 95% interval of the rate.
    pub wilson: (f64, f64),
    /// Median error norm, inches.
    pub median_error_in: f64,
    /// 90th-percentile error norm, inches.
    pub p90_error_in: f64,
    /// Median evaluations.
    pub median_evaluations: f64,
}

impl SummaryRow {
    /// Lock-in rate.
    pub fn rate(&self) -> f64 {
        if self.trials == 0 {
            f64::NAN
        } else {
            self.locked as f64 / self.trials as f64
        }
    }
}

/// Order-preserving key of an axis point; floats compared by bits of their text.
type Key = (usize, String, String, String, String, String);

/// Groups trial rows into summary rows, per estimator and axis point
/// (terrain, sigma, offset magnitude, and offset components on a grid).
pub fn summarise(rows: &[Row], grid: bool) -> Vec<SummaryRow> {
    let mut groups: BTreeMap<Key, Vec<&Row>> = BTreeMap::new();
    let mut order: Vec<Key> = Vec::new();
    for r in rows {
        let key: Key = (
            r.estimator_index(),
            r.get("terrain").to_string(),
            r.get("sigma_in").to_string(),
            if grid { String::new() } else { r.get("offset_in").to_string() },
            if grid { r.get("offset_dx_in").to_string() } else { String::new() },
            if grid { r.get("offset_dy_in").to_string() } else { String::new() },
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
            let errors: Vec<f64> = g.iter().map(|r| r.num("error_norm_in")).collect();
            let evals: Vec<f64> = g.iter().map(|r| r.num("evaluations")).collect();
            let locked = g.iter().filter(|r| r.get("locked_in") == "true").count() as u64;
            let n = g.len() as u64;
            SummaryRow {
                estimator_index: k.0,
                estimator: g[0].get("estimator").to_string(),
                terrain: k.1.clone(),
                sigma_in: g[0].num("sigma_in"),
                offset_in: g[0].num("offset_in"),
                offset: grid.then(|| [g[0].num("offset_dx_in"), g[0].num("offset_dy_in")]),
                trials: n,
                locked,
                wilson: wilson(locked, n),
                median_error_in: quantile(&errors, 0.5),
                p90_error_in: quantile(&errors, 0.9),
                median_evaluations: quantile(&evals, 0.5),
            }
        })
        .collect()
}

/// Writes `summary.csv` text.
pub fn to_csv(rows: &[SummaryRow]) -> Result<Vec<u8>> {
    let mut w = csv::Writer::from_writer(Vec::new());
    w.write_record([
        "estimator_index",
        "estimator",
        "terrain",
        "sigma_in",
        "offset_in",
        "offset_dx_in",
        "offset_dy_in",
        "trials",
        "locked_in",
        "lock_rate",
        "wilson_lo",
        "wilson_hi",
        "median_error_in",
        "p90_error_in",
        "median_evaluations",
    ])?;
    for r in rows {
        let (dx, dy) = r.offset.map_or((String::new(), String::new()), |o| (o[0].to_string(), o[1].to_string()));
        w.write_record([
            r.estimator_index.to_string(),
            r.estimator.clone(),
            r.terrain.clone(),
            r.sigma_in.to_string(),
            r.offset_in.to_string(),
            dx,
            dy,
            r.trials.to_string(),
            r.locked.to_string(),
            format!("{:.6}", r.rate()),
            format!("{:.6}", r.wilson.0),
            format!("{:.6}", r.wilson.1),
            format!("{:.6}", r.median_error_in),
            format!("{:.6}", r.p90_error_in),
            format!("{}", r.median_evaluations),
        ])?;
    }
    w.into_inner().map_err(|e| anyhow::anyhow!("{e}"))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn wilson_matches_known_values() {
        // 8 of 10: Wilson 95% interval (0.4902, 0.9433).
        let (lo, hi) = wilson(8, 10);
        assert!((lo - 0.4902).abs() < 1e-4 && (hi - 0.9433).abs() < 1e-4, "{lo} {hi}");
        let (lo, hi) = wilson(0, 20);
        assert_eq!(lo, 0.0);
        assert!((hi - 0.1611).abs() < 1e-4, "{hi}");
        assert_eq!(wilson(5, 5).1, 1.0);
    }

    #[test]
    fn quantiles_interpolate() {
        let v = [4.0, 1.0, 3.0, 2.0];
        assert_eq!(quantile(&v, 0.5), 2.5);
        assert!((quantile(&v, 0.9) - 3.7).abs() < 1e-12);
        assert!(quantile(&[], 0.5).is_nan());
    }
}
