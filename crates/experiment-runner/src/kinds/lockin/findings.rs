//! Findings: what a lock-in report opens with, computed from its own
//! trials and written as `findings.csv` beside the report, so every figure
//! of the section can be checked against a table.
//!
//! Per terrain and sigma, over every offset of that sigma: each estimator's
//! lock-in rate with a 95% interval from a bootstrap over poses (trials
//! that share a pose are not independent), its median criterion
//! evaluations, and the smallest offset from which its rate stays below
//! 50%. The best rate is named, and the cheapest estimator (fewest median
//! evaluations) whose interval overlaps the best one's: the estimator to
//! use at that sigma unless its cost is measured in time, which
//! `trials.csv`'s `wall_ms` gives.

use super::row::TrialRow;
use crate::sinks::pct;
use crate::sinks::stats::{cluster_bootstrap, quantile};
use serde::{Deserialize, Serialize};
use std::collections::{BTreeMap, BTreeSet};
use std::fmt::Write as _;

/// Bootstrap resamples of poses for the findings' intervals.
const RESAMPLES: u32 = 2000;

/// One estimator at one terrain and sigma.
#[derive(Debug, Clone, Default, PartialEq, Serialize, Deserialize)]
pub struct FindingRow {
    /// Terrain name.
    pub terrain: String,
    /// INS sigma, inches.
    pub sigma_in: f64,
    /// Estimator label.
    pub estimator: String,
    /// Trials (every offset of this sigma).
    pub trials: u64,
    /// Fraction locked in.
    pub lock_rate: f64,
    /// Lower end of its 95% interval (bootstrap over poses), a fraction.
    pub lock_rate_lo: f64,
    /// Upper end, a fraction.
    pub lock_rate_hi: f64,
    /// Median criterion evaluations per trial.
    pub median_evaluations: f64,
    /// The smallest offset (inches) from which every larger offset's rate
    /// is below 50%; empty when the rate never falls below 50% for good.
    pub below_half_from_offset_in: Option<f64>,
    /// Whether this estimator has the best lock-in rate here.
    pub best: bool,
    /// Whether it is the cheapest whose interval overlaps the best's.
    pub cheapest_within_best: bool,
}

fn key(f: f64) -> u64 {
    f.to_bits()
}

/// The findings of `rows`, by terrain, sigma and estimator (in estimator order).
pub fn compute(rows: &[TrialRow]) -> Vec<FindingRow> {
    let mut groups: BTreeMap<(String, u64, usize), Vec<&TrialRow>> = BTreeMap::new();
    for r in rows {
        groups.entry((r.terrain.clone(), key(r.sigma_in), r.estimator_index)).or_default().push(r);
    }
    let mut out: Vec<FindingRow> = groups
        .into_iter()
        .map(|((terrain, sigma, _), g)| {
            let values: Vec<(u64, f64)> = g.iter().map(|r| (r.pose as u64, f64::from(u8::from(r.locked_in)))).collect();
            let (lo, hi) = cluster_bootstrap(&values, RESAMPLES);
            let locked = g.iter().filter(|r| r.locked_in).count() as f64;
            let evals: Vec<f64> = g.iter().map(|r| r.evaluations as f64).collect();
            let mut by_offset: BTreeMap<u64, (f64, f64)> = BTreeMap::new();
            for r in &g {
                let e = by_offset.entry(key(r.offset_in)).or_insert((0.0, 0.0));
                e.0 += f64::from(u8::from(r.locked_in));
                e.1 += 1.0;
            }
            let mut offsets: Vec<(f64, f64)> =
                by_offset.into_iter().map(|(o, (k, n))| (f64::from_bits(o), k / n)).collect();
            offsets.sort_by(|a, b| a.0.total_cmp(&b.0));
            // From the last offset back: the first of the run of offsets below 50% that reaches the end.
            let mut below = None;
            for &(o, rate) in offsets.iter().rev() {
                if rate < 0.5 {
                    below = Some(o);
                } else {
                    break;
                }
            }
            FindingRow {
                terrain,
                sigma_in: f64::from_bits(sigma),
                estimator: g[0].estimator.clone(),
                trials: g.len() as u64,
                lock_rate: locked / g.len() as f64,
                lock_rate_lo: lo,
                lock_rate_hi: hi,
                median_evaluations: quantile(&evals, 0.5),
                below_half_from_offset_in: below,
                best: false,
                cheapest_within_best: false,
            }
        })
        .collect();
    let cells: BTreeSet<(String, u64)> = out.iter().map(|f| (f.terrain.clone(), key(f.sigma_in))).collect();
    for (terrain, sigma) in cells {
        let idx: Vec<usize> =
            (0..out.len()).filter(|&i| out[i].terrain == terrain && key(out[i].sigma_in) == sigma).collect();
        // Ties go to the earlier estimator (experiment order).
        let best = idx.iter().copied().fold(idx[0], |b, i| if out[i].lock_rate > out[b].lock_rate { i } else { b });
        out[best].best = true;
        let best_lo = out[best].lock_rate_lo;
        let cheapest = idx.iter().copied().filter(|&i| out[i].lock_rate_hi >= best_lo).fold(best, |c, i| {
            if out[i].median_evaluations < out[c].median_evaluations {
                i
            } else {
                c
            }
        });
        out[cheapest].cheapest_within_best = true;
    }
    out
}

/// The interval as the report prints it.
fn interval(f: &FindingRow) -> String {
    format!("{} [{}, {}]", pct(f.lock_rate), pct(f.lock_rate_lo), pct(f.lock_rate_hi))
}

/// The Findings section (markdown), from [`compute`]'s rows; `poses` is the
/// number of poses the intervals resample, `banner` a smoke-run line or empty.
pub fn section(findings: &[FindingRow], banner: &str) -> String {
    let mut s = String::from("## Findings\n\n");
    if !banner.is_empty() {
        let _ = writeln!(s, "**{banner}**\n");
    }
    s += "Computed from this run's trials (every offset of a sigma pooled; 95% intervals from a bootstrap over poses; cost as median criterion evaluations; `findings.csv` holds every figure):\n\n";
    let cells: Vec<(String, u64)> = {
        let mut seen = BTreeSet::new();
        findings.iter().map(|f| (f.terrain.clone(), key(f.sigma_in))).filter(|c| seen.insert(c.clone())).collect()
    };
    let terrains: BTreeSet<&String> = findings.iter().map(|f| &f.terrain).collect();
    for (terrain, sigma) in cells {
        let here: Vec<&FindingRow> =
            findings.iter().filter(|f| f.terrain == terrain && key(f.sigma_in) == sigma).collect();
        let at = if terrains.len() > 1 { format!("terrain `{terrain}`, ") } else { String::new() };
        let best = here.iter().find(|f| f.best).expect("a best estimator");
        let cheap = here.iter().find(|f| f.cheapest_within_best).expect("a cheapest estimator");
        let _ = write!(
            s,
            "- {at}sigma {} in: best lock-in rate `{}` {}",
            f64::from_bits(sigma),
            best.estimator,
            interval(best)
        );
        if cheap.estimator == best.estimator {
            let _ = write!(s, ", also the cheapest within its interval ({} evaluations)", cheap.median_evaluations);
        } else {
            let _ = write!(
                s,
                "; cheapest within its interval: `{}` {} at {} evaluations (against {})",
                cheap.estimator,
                interval(cheap),
                cheap.median_evaluations,
                best.median_evaluations
            );
        }
        let falls: Vec<String> = here
            .iter()
            .map(|f| match f.below_half_from_offset_in {
                Some(o) => format!("`{}` from {o} in", f.estimator),
                None => format!("`{}` never", f.estimator),
            })
            .collect();
        let _ = writeln!(s, ". Below 50% for good: {}.", falls.join(", "));
    }
    s + "\n"
}

/// Writes `findings.csv` into `dir`.
pub fn write(dir: &std::path::Path, rows: &[FindingRow]) -> anyhow::Result<()> {
    use crate::exec::table;
    table::write_all(&dir.join("findings.csv"), &table::struct_header::<FindingRow>(), rows)
}
