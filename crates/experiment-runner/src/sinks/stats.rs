//! Interval estimates the reports and checks share.

use statrs::distribution::{ContinuousCDF, Normal, StudentsT};

/// The two-sided 95% point of the standard normal (statrs).
fn z975() -> f64 {
    Normal::new(0.0, 1.0).map_or(f64::NAN, |n| n.inverse_cdf(0.975))
}

/// The Wilson score interval for `k` successes in `n` trials at 95% (z from statrs).
pub fn wilson(k: u64, n: u64) -> (f64, f64) {
    if n == 0 {
        return (0.0, 1.0);
    }
    let (n, p) = (n as f64, k as f64 / n as f64);
    let z = z975();
    let z2 = z * z;
    let denom = 1.0 + z2 / n;
    let centre = (p + z2 / (2.0 * n)) / denom;
    let half = z * (p * (1.0 - p) / n + z2 / (4.0 * n * n)).sqrt() / denom;
    // The ends are exactly 0 and 1 at k = 0 and k = n (round-off aside).
    let lo = if k == 0 { 0.0 } else { (centre - half).max(0.0) };
    let hi = if k as f64 == n { 1.0 } else { (centre + half).min(1.0) };
    (lo, hi)
}

/// The q-quantile (0..=1) by linear interpolation between order statistics
/// (Hyndman and Fan's type 7, the default of numpy, pandas and polars, so
/// that a reader reproduces a summary row with `quantile(q)`; statrs's
/// quantile is type 8); NaN for no data.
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

/// The 97.5% quantile of Student's t with `df` degrees of freedom (statrs); NaN for `df` 0.
pub fn t975(df: u64) -> f64 {
    StudentsT::new(0.0, 1.0, df as f64).map_or(f64::NAN, |t| t.inverse_cdf(0.975))
}

/// Mean with a Student-t 95% interval (no interval for one value; NaN values ignored).
pub fn mean_t(values: &[f64]) -> (f64, (f64, f64)) {
    let v: Vec<f64> = values.iter().copied().filter(|x| x.is_finite()).collect();
    let n = v.len();
    if n == 0 {
        return (f64::NAN, (f64::NAN, f64::NAN));
    }
    let mean = v.iter().sum::<f64>() / n as f64;
    if n == 1 {
        return (mean, (f64::NAN, f64::NAN));
    }
    let sd = (v.iter().map(|x| (x - mean).powi(2)).sum::<f64>() / (n - 1) as f64).sqrt();
    let half = t975(n as u64 - 1) * sd / (n as f64).sqrt();
    (mean, (mean - half, mean + half))
}

/// A 95% interval for the mean of `values` when they come in clusters that
/// are not independent (trials that share a pose): a bootstrap that
/// resamples whole clusters with replacement, `resamples` times, the mean
/// of each resample being its sum over its count; the 2.5% and 97.5%
/// quantiles. `values` are `(cluster, value)`; the seed is fixed, so the
/// same values give the same interval. With one cluster the interval is
/// the mean itself (nothing to resample); NaN for no values.
pub fn cluster_bootstrap(values: &[(u64, f64)], resamples: u32) -> (f64, f64) {
    use rand::{Rng, SeedableRng};
    let mut by: std::collections::BTreeMap<u64, (f64, f64)> = std::collections::BTreeMap::new();
    for &(c, v) in values {
        let e = by.entry(c).or_insert((0.0, 0.0));
        e.0 += v;
        e.1 += 1.0;
    }
    let sums: Vec<(f64, f64)> = by.into_values().collect();
    match sums.len() {
        0 => return (f64::NAN, f64::NAN),
        1 => return (sums[0].0 / sums[0].1, sums[0].0 / sums[0].1),
        _ => {}
    }
    let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(0x00C0_3DA2);
    let means: Vec<f64> = (0..resamples.max(1))
        .map(|_| {
            let (mut s, mut n) = (0.0, 0.0);
            for _ in 0..sums.len() {
                let (cs, cn) = sums[rng.random_range(0..sums.len())];
                s += cs;
                n += cn;
            }
            s / n
        })
        .collect();
    (quantile(&means, 0.025), quantile(&means, 0.975))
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

    #[test]
    fn t_quantiles_match_tables() {
        for (df, t) in [
            (1, 12.7062),
            (2, 4.3027),
            (3, 3.1824),
            (5, 2.5706),
            (10, 2.2281),
            (11, 2.2010),
            (31, 2.0395),
            (127, 1.9788),
        ] {
            assert!((t975(df) - t).abs() < 1e-4, "df {df}: {} vs {t}", t975(df));
        }
    }

    #[test]
    fn the_normal_and_t_points_come_from_statrs() {
        assert!(t975(0).is_nan());
        assert!((z975() - 1.959_963_984_540_054).abs() < 1e-12);
    }

    #[test]
    fn means_have_t_intervals() {
        let (m, (lo, hi)) = mean_t(&[1.0, 2.0, 3.0]);
        assert_eq!(m, 2.0);
        assert!((hi - 2.0 - 4.3027 / 3f64.sqrt()).abs() < 1e-3 && (2.0 - lo - (hi - 2.0)).abs() < 1e-12);
        assert!(mean_t(&[1.0]).1 .0.is_nan());
    }

    #[test]
    fn the_cluster_bootstrap_is_fixed_and_brackets_the_mean() {
        let v: Vec<(u64, f64)> = (0..40).map(|i| (i % 8, f64::from(u8::from(i % 3 == 0)))).collect();
        let (lo, hi) = cluster_bootstrap(&v, 500);
        let mean = v.iter().map(|x| x.1).sum::<f64>() / v.len() as f64;
        assert!(lo <= mean && mean <= hi, "{lo} {mean} {hi}");
        assert_eq!(cluster_bootstrap(&v, 500), (lo, hi), "the same values give the same interval");
        assert_eq!(cluster_bootstrap(&[(1, 1.0), (1, 0.0)], 10), (0.5, 0.5));
        assert!(cluster_bootstrap(&[], 10).0.is_nan());
    }
}
