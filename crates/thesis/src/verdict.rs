//! Verdicts from intervals, and the pose-clustered bootstrap interval of a
//! lock-in rate.
//!
//! A claim's verdict compares its 95% interval with the expected range:
//! [`Verdict::Reproduced`] when the interval lies inside it,
//! [`Verdict::Contradicted`] when it lies wholly outside, and
//! [`Verdict::Inconclusive`] when it straddles an end. A contradicted thesis
//! claim becomes [`Verdict::Explained`] only when every explanation claim it
//! names is itself reproduced (see [`crate::resolve`]).

use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;
use serde::{Deserialize, Serialize};
use std::fmt;

/// A claim's verdict.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum Verdict {
    /// The interval lies inside the expected range.
    Reproduced,
    /// The interval lies outside the expected range.
    Contradicted,
    /// The interval straddles an end of the expected range.
    Inconclusive,
    /// Contradicted, but every explanation claim it names is reproduced.
    Explained,
    /// Nothing was selected.
    NoData,
}

impl Verdict {
    /// The verdict as the report and `claims.json` write it.
    pub fn name(&self) -> &'static str {
        match self {
            Verdict::Reproduced => "reproduced",
            Verdict::Contradicted => "contradicted",
            Verdict::Inconclusive => "inconclusive",
            Verdict::Explained => "explained",
            Verdict::NoData => "no data",
        }
    }

    /// The verdict named `s` (as [`name`](Self::name) writes it).
    pub fn parse(s: &str) -> Option<Verdict> {
        [Verdict::Reproduced, Verdict::Contradicted, Verdict::Inconclusive, Verdict::Explained, Verdict::NoData]
            .into_iter()
            .find(|v| v.name() == s)
    }
}

impl fmt::Display for Verdict {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(self.name())
    }
}

/// The verdict of the interval `[lo, hi]` against the expected range
/// `[min, max]` (an end `None` is unbounded; ends are inclusive). A
/// degenerate interval (`lo == hi`, a point figure) is inside or outside,
/// never straddling. NaN ends give [`Verdict::NoData`].
pub fn interval_verdict(lo: f64, hi: f64, min: Option<f64>, max: Option<f64>) -> Verdict {
    if lo.is_nan() || hi.is_nan() {
        return Verdict::NoData;
    }
    let (lo, hi) = if lo <= hi { (lo, hi) } else { (hi, lo) };
    let inside = min.is_none_or(|m| lo >= m) && max.is_none_or(|m| hi <= m);
    let outside = min.is_some_and(|m| hi < m) || max.is_some_and(|m| lo > m);
    if inside {
        Verdict::Reproduced
    } else if outside {
        Verdict::Contradicted
    } else {
        Verdict::Inconclusive
    }
}

/// Fewest poses for which the pose-clustered interval is computed; with
/// fewer, a resample of poses says nothing and Wilson's interval decides.
pub const MIN_CLUSTERS: usize = 5;

/// Percentile-bootstrap 95% interval of a rate whose trials come in
/// clusters (poses): each resample draws as many clusters as there are,
/// with replacement, and recomputes the pooled rate (hits over trials of
/// the drawn clusters). `clusters` are `(hits, trials)` per pose; `seed`
/// fixes the draws, so the interval is reproducible. Trials at one pose
/// share its terrain, so they are not independent; this interval accounts
/// for that, Wilson's does not. `None` when there are fewer than
/// [`MIN_CLUSTERS`] clusters with trials.
pub fn pose_bootstrap(clusters: &[(u64, u64)], seed: u64, resamples: usize) -> Option<(f64, f64)> {
    let clusters: Vec<(u64, u64)> = clusters.iter().copied().filter(|c| c.1 > 0).collect();
    if clusters.len() < MIN_CLUSTERS || resamples == 0 {
        return None;
    }
    let mut rng = ChaCha8Rng::seed_from_u64(seed);
    let mut rates = Vec::with_capacity(resamples);
    for _ in 0..resamples {
        let (mut hits, mut n) = (0_u64, 0_u64);
        for _ in 0..clusters.len() {
            let c = clusters[rng.random_range(0..clusters.len())];
            hits += c.0;
            n += c.1;
        }
        rates.push(hits as f64 / n as f64);
    }
    let q = |p: f64| experiment_runner::sinks::stats::quantile(&rates, p);
    Some((q(0.025), q(0.975)))
}

#[cfg(test)]
mod tests {
    use super::*;
    use experiment_runner::sinks::stats::wilson;

    #[test]
    fn an_interval_inside_the_range_reproduces() {
        assert_eq!(interval_verdict(0.82, 0.95, Some(0.8), None), Verdict::Reproduced);
        assert_eq!(interval_verdict(0.1, 0.3, Some(0.0), Some(0.3)), Verdict::Reproduced);
        assert_eq!(interval_verdict(2.0, 2.0, None, Some(2.2)), Verdict::Reproduced);
    }

    #[test]
    fn an_interval_outside_the_range_contradicts() {
        assert_eq!(interval_verdict(0.51, 0.58, None, Some(0.2)), Verdict::Contradicted);
        assert_eq!(interval_verdict(0.39, 0.45, Some(0.8), None), Verdict::Contradicted);
        assert_eq!(interval_verdict(-0.3, -0.2, Some(-0.1), Some(0.1)), Verdict::Contradicted);
    }

    #[test]
    fn an_interval_straddling_an_end_is_inconclusive() {
        // 3b: 78% [72%, 82%] against at least 80%.
        assert_eq!(interval_verdict(0.72, 0.82, Some(0.8), None), Verdict::Inconclusive);
        assert_eq!(interval_verdict(0.0, 0.32, None, Some(0.2)), Verdict::Inconclusive);
        assert_eq!(interval_verdict(-0.15, -0.01, Some(-0.1), Some(0.1)), Verdict::Inconclusive);
        assert_eq!(interval_verdict(f64::NAN, 0.5, Some(0.1), None), Verdict::NoData);
    }

    #[test]
    fn verdict_names_round_trip() {
        for v in
            [Verdict::Reproduced, Verdict::Contradicted, Verdict::Inconclusive, Verdict::Explained, Verdict::NoData]
        {
            assert_eq!(Verdict::parse(v.name()), Some(v));
        }
    }

    /// 16 poses of 20 trials: half lock in every time, half never (the
    /// extreme of trials clustered by pose).
    fn clustered() -> Vec<(u64, u64)> {
        (0..16).map(|i| if i % 2 == 0 { (20, 20) } else { (0, 20) }).collect()
    }

    #[test]
    fn the_pose_bootstrap_is_seeded_and_reproducible() {
        let c: Vec<(u64, u64)> = (0..16).map(|i| ((i * 7 % 11) as u64, 12)).collect();
        let a = pose_bootstrap(&c, 42, 2000).unwrap();
        assert_eq!(a, pose_bootstrap(&c, 42, 2000).unwrap());
        assert_ne!(a, pose_bootstrap(&c, 43, 2000).unwrap());
        let rate = c.iter().map(|c| c.0).sum::<u64>() as f64 / c.iter().map(|c| c.1).sum::<u64>() as f64;
        assert!(a.0 < rate && rate < a.1, "{a:?} misses the rate {rate}");
        assert_eq!(pose_bootstrap(&c[..MIN_CLUSTERS - 1], 42, 2000), None);
    }

    #[test]
    fn the_pose_bootstrap_is_wider_than_wilson_on_clustered_data() {
        let c = clustered();
        let (lo, hi) = pose_bootstrap(&c, 7, 2000).unwrap();
        let (wlo, whi) = wilson(160, 320);
        assert!(hi - lo > 2.0 * (whi - wlo), "clustered [{lo}, {hi}] against Wilson [{wlo}, {whi}]");
        // With no variation between poses a resample never moves the rate:
        // the clustered interval degenerates (narrower than Wilson's), which
        // is why the evaluation falls back to Wilson's then.
        let even: Vec<(u64, u64)> = (0..16).map(|_| (10, 20)).collect();
        let (lo, hi) = pose_bootstrap(&even, 7, 2000).unwrap();
        assert!(hi - lo < whi - wlo, "{lo} {hi}");
    }
}
