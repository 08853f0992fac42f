//! Evaluating claims: selecting trials (`trials.csv`) or walker runs
//! (`runs.csv`), computing each claim's metric with a 95% interval, and the
//! verdict.

use crate::results::ClaimResult;
use crate::schema::{ClaimConfig, ClaimRole, Metric, PoseSelect};
use experiment_runner::kinds::lockin::TrialRow;
use experiment_runner::kinds::mapping::RunRow;
use experiment_runner::mix_seed;
use experiment_runner::sinks::stats::{mean_t, quantile, wilson};
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;
use std::collections::BTreeMap;

/// Bootstrap resamples.
const RESAMPLES: usize = 2000;

fn in_range(v: f64, c: &ClaimConfig) -> bool {
    !v.is_nan() && c.expect_min.is_none_or(|m| v >= m) && c.expect_max.is_none_or(|m| v <= m)
}

fn expected_text(c: &ClaimConfig) -> String {
    let f = |v: f64| if c.metric.is_rate() { format!("{:.0}%", 100.0 * v) } else { format!("{v} in") };
    match (c.expect_min, c.expect_max) {
        (Some(a), Some(b)) => format!("{} to {}", f(a), f(b)),
        (Some(a), None) => format!("at least {}", f(a)),
        (None, Some(b)) => format!("at most {}", f(b)),
        (None, None) => String::new(),
    }
}

fn verdict(c: &ClaimConfig, value: f64, n: u64) -> String {
    if n == 0 || value.is_nan() {
        return "no data".into();
    }
    let holds = in_range(value, c);
    match (c.role, holds) {
        (ClaimRole::Thesis, true) => "reproduced".into(),
        (ClaimRole::Thesis, false) if !c.explanation.is_empty() && !c.explained_by.is_empty() => "explained".into(),
        (ClaimRole::Thesis, false) => "not reproduced".into(),
        (ClaimRole::Explanation, true) => "confirmed".into(),
        (ClaimRole::Explanation, false) => "refuted".into(),
    }
}

/// Whether a row whose pose belongs to `pose_set` is selected: `reference`
/// rows are those labelled so (the reference pose of a sweep, or a mapping
/// experiment's own `pose`), `sampled` every other.
fn poses_ok(sel: PoseSelect, pose_set: &str) -> bool {
    match sel {
        PoseSelect::All => true,
        PoseSelect::Sampled => pose_set != "reference",
        PoseSelect::Reference => pose_set == "reference",
    }
}

fn selection_text(c: &ClaimConfig, scans: u32) -> String {
    let mut parts = Vec::new();
    if let Some(e) = &c.estimator {
        parts.push(e.clone());
    }
    if let Some(s) = c.sigma_in {
        parts.push(format!("sigma {s}"));
    }
    if let Some(o) = c.offset_xy_in {
        parts.push(format!("offset ({}, {})", o[0], o[1]));
    }
    match (c.offset_min_in, c.offset_max_in) {
        (Some(a), Some(b)) => parts.push(format!("|offset| {a}-{b} in")),
        (Some(a), None) => parts.push(format!("|offset| >= {a} in")),
        (None, Some(b)) => parts.push(format!("|offset| <= {b} in")),
        _ => {}
    }
    match (c.ratio_min, c.ratio_max) {
        (Some(a), Some(b)) => parts.push(format!("|offset|/sigma {a}-{b}")),
        (Some(a), None) => parts.push(format!("|offset|/sigma >= {a}")),
        (None, Some(b)) => parts.push(format!("|offset|/sigma <= {b}")),
        _ => {}
    }
    if let Some(cell) = &c.cell {
        parts.push(format!("cell {cell}"));
    }
    parts.push(format!("after scan {}", c.scan.unwrap_or(scans)));
    parts.push(match c.poses {
        PoseSelect::All => "all poses".into(),
        PoseSelect::Sampled => "sampled poses".into(),
        PoseSelect::Reference => "reference pose".into(),
    });
    parts.join(", ")
}

fn result(c: &ClaimConfig, experiment: &str, scans: u32, value: f64, (lo, hi): (f64, f64), n: u64) -> ClaimResult {
    ClaimResult {
        id: c.id.clone(),
        experiment: experiment.to_string(),
        text: c.text.clone(),
        thesis: c.thesis.clone(),
        role: match c.role {
            ClaimRole::Thesis => "thesis".into(),
            ClaimRole::Explanation => "explanation".into(),
        },
        metric: c.metric.name().into(),
        selection: selection_text(c, scans),
        expected: expected_text(c),
        value,
        lo,
        hi,
        n,
        rate: c.metric.is_rate(),
        verdict: verdict(c, value, n),
        explanation: c.explanation.clone(),
        explained_by: c.explained_by.clone(),
    }
}

fn seed_of(id: &str) -> u64 {
    id.bytes().fold(0x5eed_u64, |h, b| mix_seed(h, u64::from(b)))
}

/// Percentile bootstrap 95% interval of `stat` over resamples of `groups`
/// (each group resampled with replacement within itself).
fn bootstrap(groups: &[Vec<f64>], id: &str, stat: impl Fn(&[Vec<f64>]) -> f64) -> (f64, f64) {
    let mut rng = ChaCha8Rng::seed_from_u64(seed_of(id));
    let mut stats = Vec::with_capacity(RESAMPLES);
    let mut resample: Vec<Vec<f64>> = groups.iter().map(|g| Vec::with_capacity(g.len())).collect();
    for _ in 0..RESAMPLES {
        for (g, out) in groups.iter().zip(resample.iter_mut()) {
            out.clear();
            for _ in 0..g.len() {
                out.push(g[rng.random_range(0..g.len())]);
            }
        }
        stats.push(stat(&resample));
    }
    (quantile(&stats, 0.025), quantile(&stats, 0.975))
}

/// The offset at which the lock-in rate first falls below 50%, going
/// outward, interpolated linearly between offsets; the smallest offset when
/// it starts below, the largest when it never falls below. `groups` are the
/// 0/1 outcomes per offset, `offsets` ascending.
pub fn radius50(offsets: &[f64], groups: &[Vec<f64>]) -> f64 {
    let rates: Vec<f64> =
        groups.iter().map(|g| if g.is_empty() { f64::NAN } else { g.iter().sum::<f64>() / g.len() as f64 }).collect();
    if rates.is_empty() {
        return f64::NAN;
    }
    if rates[0] < 0.5 {
        return offsets[0];
    }
    for i in 1..rates.len() {
        if rates[i] < 0.5 {
            let (r0, r1) = (rates[i - 1], rates[i]);
            let t = (r0 - 0.5) / (r0 - r1);
            return offsets[i - 1] + t * (offsets[i] - offsets[i - 1]);
        }
    }
    offsets[offsets.len() - 1]
}

/// Evaluates a lock-in experiment's claims over its trials.
pub fn evaluate_lockin(claims: &[ClaimConfig], rows: &[TrialRow], experiment: &str, scans: u32) -> Vec<ClaimResult> {
    claims
        .iter()
        .map(|c| {
            let k = c.scan.unwrap_or(scans) as usize;
            let sel: Vec<&TrialRow> = rows
                .iter()
                .filter(|r| {
                    let (off, sigma) = (r.offset_in, r.sigma_in);
                    let ratio = off / sigma;
                    c.estimator.as_ref().is_none_or(|e| &r.estimator == e)
                        && c.sigma_in.is_none_or(|s| (sigma - s).abs() < 1e-9)
                        && c.offset_min_in.is_none_or(|m| off >= m - 1e-9)
                        && c.offset_max_in.is_none_or(|m| off <= m + 1e-9)
                        && c.ratio_min.is_none_or(|m| ratio >= m - 1e-9)
                        && c.ratio_max.is_none_or(|m| ratio <= m + 1e-9)
                        && c.offset_xy_in.is_none_or(|o| {
                            (r.offset_dx_in - o[0]).abs() < 1e-9 && (r.offset_dy_in - o[1]).abs() < 1e-9
                        })
                        && poses_ok(c.poses, &r.pose_set)
                })
                .collect();
            let locked = |r: &TrialRow| r.locked_after(k);
            let error = |r: &TrialRow| r.error_after(k);
            let n = sel.len() as u64;
            match c.metric {
                Metric::LockRate | Metric::StayRate => {
                    let hits = sel
                        .iter()
                        .filter(|r| match c.metric {
                            Metric::LockRate => locked(r),
                            _ => (r.est_x_in - r.ins_x_in).abs() < 1e-9 && (r.est_y_in - r.ins_y_in).abs() < 1e-9,
                        })
                        .count() as u64;
                    let v = if n == 0 { f64::NAN } else { hits as f64 / n as f64 };
                    result(c, experiment, scans, v, wilson(hits, n), n)
                }
                Metric::MedianError => {
                    let e: Vec<f64> = sel.iter().map(|r| error(r)).collect();
                    let ci = if e.is_empty() {
                        (f64::NAN, f64::NAN)
                    } else {
                        bootstrap(std::slice::from_ref(&e), &c.id, |g| quantile(&g[0], 0.5))
                    };
                    result(c, experiment, scans, quantile(&e, 0.5), ci, n)
                }
                Metric::Radius50 => {
                    let mut by: BTreeMap<String, (f64, Vec<f64>)> = BTreeMap::new();
                    for r in &sel {
                        let o = r.offset_in;
                        by.entry(format!("{o:020.9}")).or_insert_with(|| (o, Vec::new())).1.push(if locked(r) {
                            1.0
                        } else {
                            0.0
                        });
                    }
                    let offsets: Vec<f64> = by.values().map(|v| v.0).collect();
                    let groups: Vec<Vec<f64>> = by.into_values().map(|v| v.1).collect();
                    let v = radius50(&offsets, &groups);
                    let ci = if groups.is_empty() {
                        (f64::NAN, f64::NAN)
                    } else {
                        bootstrap(&groups, &c.id, |g| radius50(&offsets, g))
                    };
                    result(c, experiment, scans, v, ci, n)
                }
                _ => result(c, experiment, scans, f64::NAN, (f64::NAN, f64::NAN), 0),
            }
        })
        .collect()
}

/// Evaluates a mapping experiment's claims over its runs; `cells` are the
/// tracked cells' labels (`beam61`), in the order of the rows' cell errors.
pub fn evaluate_mapping(
    claims: &[ClaimConfig],
    runs: &[RunRow],
    cells: &[String],
    experiment: &str,
    scans: u32,
) -> Vec<ClaimResult> {
    // The mean over cells sums them in the order of their column names, as
    // `runs.csv`'s columns were once read.
    let mut by_name: Vec<(usize, String)> =
        cells.iter().enumerate().map(|(i, c)| (i, format!("error_{}_in", c.replace(':', "_")))).collect();
    by_name.sort_by(|a, b| a.1.cmp(&b.1));
    let cell_error = |r: &RunRow, i: usize| r.cells.get(i).copied().flatten().unwrap_or(f64::NAN);
    claims
        .iter()
        .map(|c| {
            let k = c.scan.unwrap_or(scans) as usize;
            let sel: Vec<&RunRow> = runs.iter().filter(|r| r.scan == k && poses_ok(c.poses, &r.pose_set)).collect();
            let cell_index = c.cell.as_deref().and_then(|spec| {
                let label = elevation_map::TrackedCell::parse(spec).map(|t| t.to_string()).unwrap_or_default();
                cells.iter().position(|l| *l == label)
            });
            let values: Vec<(String, f64)> = sel
                .iter()
                .map(|r| {
                    let v = match c.metric {
                        Metric::CellError => cell_index.map_or(f64::NAN, |i| cell_error(r, i)),
                        Metric::CellAbsError => cell_index.map_or(f64::NAN, |i| cell_error(r, i).abs()),
                        Metric::MeanAbsCellError => {
                            let v: Vec<f64> = by_name
                                .iter()
                                .map(|(i, _)| cell_error(r, *i).abs())
                                .filter(|v| v.is_finite())
                                .collect();
                            if v.is_empty() {
                                f64::NAN
                            } else {
                                v.iter().sum::<f64>() / v.len() as f64
                            }
                        }
                        Metric::RawSd => r.raw_sd_in,
                        Metric::MapBias => r.map_bias_in,
                        Metric::MapRms => r.map_rms_in,
                        Metric::PositionError => r.position_error_in,
                        _ => f64::NAN,
                    };
                    (format!("{}/{}", r.pose_set, r.pose_index), v)
                })
                .filter(|(_, v)| v.is_finite())
                .collect();
            // Runs at one pose share its terrain: average them, then the
            // interval over poses (the independent units).
            let mut by_pose: BTreeMap<String, Vec<f64>> = BTreeMap::new();
            for (p, v) in values {
                by_pose.entry(p).or_default().push(v);
            }
            let pose_means: Vec<f64> = by_pose.values().map(|v| v.iter().sum::<f64>() / v.len() as f64).collect();
            let (v, ci) = mean_t(&pose_means);
            result(c, experiment, scans, v, ci, pose_means.len() as u64)
        })
        .collect()
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn radius_interpolates_the_first_crossing() {
        let g = |k: usize, n: usize| (0..n).map(|i| if i < k { 1.0 } else { 0.0 }).collect::<Vec<f64>>();
        assert_eq!(radius50(&[5.0, 10.0, 15.0], &[g(4, 4), g(3, 4), g(1, 4)]), 10.0 + 5.0 * (0.25 / 0.5));
        assert_eq!(radius50(&[5.0, 10.0], &[g(0, 4), g(4, 4)]), 5.0);
        assert_eq!(radius50(&[5.0, 10.0], &[g(4, 4), g(4, 4)]), 10.0);
    }
}
