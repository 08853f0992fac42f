//! `driftlock compare A [B]`: two estimators on the same lock-in trials,
//! paired trial by trial. For each pair of estimators and each selection
//! (all trials, each sigma, each band of offset / sigma) it counts the
//! trials both lock in, only one does, or neither; gives the exact
//! two-sided McNemar p-value of the discordant pairs, the difference of
//! lock-in rates with a 95% interval from a paired bootstrap that resamples
//! poses (trials that share a pose are not independent), the median paired
//! difference of the error, the ratio of median search times, and a
//! verdict in the manner of criterion's change report.
//!
//! Two directories must hold the same trials (the same trial keys, row for
//! row); `--estimators X,Y` picks the pair (X in A, Y in B, or both in A).

use crate::exec::manifest::Manifest;
use crate::exec::table;
use crate::kinds::lockin::TrialRow;
use anyhow::{bail, Context, Result};
use clap::Args;
use serde::Serialize;
use std::collections::{BTreeMap, BTreeSet};
use std::io::Write;
use std::path::{Path, PathBuf};

/// Arguments of `driftlock compare`.
#[derive(Debug, Clone, Args)]
#[command(
    after_help = "Examples:\n  driftlock compare results/default/lockin --estimators thesis-grid,grid\n  driftlock compare before/lockin after/lockin --format json"
)]
pub struct CompareArgs {
    /// A finished lock-in results directory (A).
    pub a: PathBuf,
    /// A second one with the same trials (B); without it, both estimators come from A.
    pub b: Option<PathBuf>,
    /// The pair to compare, `X,Y` (X from A, Y from B or A). Default: every
    /// estimator present in both directories against itself, or with one
    /// directory every pair of its estimators.
    #[arg(long)]
    pub estimators: Option<String>,
    /// Output: a text table or JSON (`{"rows": [...]}`).
    #[arg(long, default_value = "text", value_parser = ["text", "json"])]
    pub format: String,
    /// Bootstrap resamples of poses for the interval of the rate difference.
    #[arg(long, default_value_t = 2000)]
    pub resamples: u32,
}

/// The columns that say which trial a row is; two runs compare only if
/// these agree row for row.
const TRIAL_KEYS: &[&str] = &[
    "trial",
    "seed",
    "terrain",
    "pose",
    "pose_set",
    "sigma_in",
    "offset_in",
    "direction_deg",
    "offset_dx_in",
    "offset_dy_in",
    "ins_heading_error_deg",
    "rep",
    "true_x_in",
    "true_y_in",
];

/// One comparison: a pair of estimators on one selection of trials.
#[derive(Debug, Clone, Serialize, PartialEq)]
pub struct CompareRow {
    /// The estimator of A.
    pub estimator_a: String,
    /// The estimator of B.
    pub estimator_b: String,
    /// Which trials: `all`, `sigma_in=6` or `offset/sigma=[1,2)`.
    pub selection: String,
    /// Paired trials.
    pub n: u64,
    /// Both locked in.
    pub both: u64,
    /// Only A locked in.
    pub only_a: u64,
    /// Only B locked in.
    pub only_b: u64,
    /// Neither locked in.
    pub neither: u64,
    /// Exact two-sided McNemar p-value (binomial test of the discordant pairs).
    pub p_value: f64,
    /// Lock-in rate of A minus that of B (fractions).
    pub rate_diff: f64,
    /// Lower end of its 95% pose-clustered paired bootstrap interval.
    pub rate_diff_lo: f64,
    /// Upper end.
    pub rate_diff_hi: f64,
    /// Median over trials of A's error minus B's, inches (empty when no trial has both).
    pub median_error_diff_in: Option<f64>,
    /// Median search time of A over that of B (empty when B's is 0).
    pub time_ratio: Option<f64>,
    /// `A better`, `B better` or `no difference at 95%`.
    pub verdict: String,
}

/// The trials of a finished lock-in directory.
fn trials(dir: &Path) -> Result<Vec<TrialRow>> {
    let m = Manifest::read(dir)?
        .with_context(|| format!("{}: no manifest.json; not a driftlock results directory", dir.display()))?;
    if m.kind != "lock-in" {
        bail!("{}: holds a `{}` experiment; compare reads lock-in trials", dir.display(), m.kind);
    }
    if !m.is_finished() {
        bail!("{}: the run has not finished; complete it with `driftlock run ... --resume`", dir.display());
    }
    table::read_rows(&dir.join("trials.csv"), &table::struct_header::<TrialRow>(), crate::exec::limits::MAX_ROWS)
}

/// The trial key of a row, as text (floats by their bits, so equal means equal).
fn key(r: &TrialRow) -> Vec<String> {
    vec![
        r.trial.to_string(),
        r.seed.to_string(),
        r.terrain.clone(),
        r.pose.to_string(),
        r.pose_set.clone(),
        r.sigma_in.to_bits().to_string(),
        r.offset_in.to_bits().to_string(),
        r.direction_deg.to_bits().to_string(),
        r.offset_dx_in.to_bits().to_string(),
        r.offset_dy_in.to_bits().to_string(),
        r.ins_heading_error_deg.to_bits().to_string(),
        r.rep.to_string(),
        r.true_x_in.to_bits().to_string(),
        r.true_y_in.to_bits().to_string(),
    ]
}

/// Rows of `estimator` by trial.
fn by_trial<'a>(rows: &'a [TrialRow], estimator: &str) -> BTreeMap<u64, &'a TrialRow> {
    rows.iter().filter(|r| r.estimator == estimator).map(|r| (r.trial, r)).collect()
}

/// Refuses two sets of rows whose trials differ, naming the keys that do.
fn same_trials(a: &BTreeMap<u64, &TrialRow>, b: &BTreeMap<u64, &TrialRow>, what: &str) -> Result<()> {
    if a.keys().ne(b.keys()) {
        let only_a = a.keys().filter(|t| !b.contains_key(t)).count();
        let only_b = b.keys().filter(|t| !a.contains_key(t)).count();
        bail!("{what}: the runs hold different trials ({only_a} only in A, {only_b} only in B); compare needs the same trials");
    }
    let mut differ = BTreeSet::new();
    for (t, ra) in a {
        let (ka, kb) = (key(ra), key(b[t]));
        for (i, name) in TRIAL_KEYS.iter().enumerate() {
            if ka[i] != kb[i] {
                differ.insert(*name);
            }
        }
    }
    if !differ.is_empty() {
        bail!(
            "{what}: the runs' trials differ in {}; compare needs the same trials (the same experiment and seed)",
            differ.into_iter().collect::<Vec<_>>().join(", ")
        );
    }
    Ok(())
}

/// Exact two-sided McNemar p-value: twice the binomial(b + c, 1/2) tail
/// at the smaller discordant count, at most 1.
pub fn mcnemar_exact(b: u64, c: u64) -> f64 {
    let n = b + c;
    if n == 0 {
        return 1.0;
    }
    let k = b.min(c);
    // Sum of C(n, i) / 2^n for i <= k, in logs (n can be large).
    let ln_half_n = -(n as f64) * std::f64::consts::LN_2;
    let mut ln_c = 0.0; // ln C(n, 0)
    let mut tail = 0.0;
    for i in 0..=k {
        if i > 0 {
            ln_c += ((n - i + 1) as f64).ln() - (i as f64).ln();
        }
        tail += (ln_c + ln_half_n).exp();
    }
    (2.0 * tail).min(1.0)
}

/// One paired trial: whether each locked in, their errors and times, and its pose cluster.
#[derive(Debug, Clone, Copy)]
struct Pair {
    a: bool,
    b: bool,
    error_diff: f64,
    wall_a: f64,
    wall_b: f64,
    cluster: usize,
}

fn median(mut v: Vec<f64>) -> Option<f64> {
    v.retain(|x| x.is_finite());
    if v.is_empty() {
        return None;
    }
    v.sort_by(f64::total_cmp);
    let m = v.len() / 2;
    Some(if v.len() % 2 == 1 { v[m] } else { (v[m - 1] + v[m]) / 2.0 })
}

/// The paired bootstrap interval of the rate difference, resampling whole
/// pose clusters ([`crate::sinks::stats::cluster_bootstrap`]).
fn cluster_interval(pairs: &[Pair], resamples: u32) -> (f64, f64) {
    let values: Vec<(u64, f64)> =
        pairs.iter().map(|p| (p.cluster as u64, f64::from(u8::from(p.a)) - f64::from(u8::from(p.b)))).collect();
    crate::sinks::stats::cluster_bootstrap(&values, resamples)
}

fn compare_pairs(a: &str, b: &str, selection: String, pairs: &[Pair], resamples: u32) -> CompareRow {
    let count = |f: &dyn Fn(&Pair) -> bool| pairs.iter().filter(|p| f(p)).count() as u64;
    let (both, only_a, only_b, neither) =
        (count(&|p| p.a && p.b), count(&|p| p.a && !p.b), count(&|p| !p.a && p.b), count(&|p| !p.a && !p.b));
    let n = pairs.len() as u64;
    let rate_diff = (only_a as f64 - only_b as f64) / n.max(1) as f64;
    let (lo, hi) = cluster_interval(pairs, resamples);
    let p_value = mcnemar_exact(only_a, only_b);
    let verdict = if p_value < 0.05 && lo > 0.0 {
        "A better"
    } else if p_value < 0.05 && hi < 0.0 {
        "B better"
    } else {
        "no difference at 95%"
    };
    let time_a = median(pairs.iter().map(|p| p.wall_a).collect());
    let time_b = median(pairs.iter().map(|p| p.wall_b).collect());
    CompareRow {
        estimator_a: a.to_string(),
        estimator_b: b.to_string(),
        selection,
        n,
        both,
        only_a,
        only_b,
        neither,
        p_value,
        rate_diff,
        rate_diff_lo: lo,
        rate_diff_hi: hi,
        median_error_diff_in: median(pairs.iter().map(|p| p.error_diff).collect()),
        time_ratio: match (time_a, time_b) {
            (Some(x), Some(y)) if y > 0.0 => Some(x / y),
            _ => None,
        },
        verdict: verdict.to_string(),
    }
}

/// The band of offset / sigma a trial falls in.
fn band(r: &TrialRow) -> &'static str {
    match r.offset_in / r.sigma_in {
        x if x < 1.0 => "offset/sigma=[0,1)",
        x if x < 2.0 => "offset/sigma=[1,2)",
        x if x < 3.0 => "offset/sigma=[2,3)",
        _ => "offset/sigma>=3",
    }
}

/// Every comparison of estimator `ea` of `a` against `eb` of `b`.
pub fn compare(a: &[TrialRow], ea: &str, b: &[TrialRow], eb: &str, resamples: u32) -> Result<Vec<CompareRow>> {
    let (ra, rb) = (by_trial(a, ea), by_trial(b, eb));
    if ra.is_empty() {
        bail!("A has no rows of estimator `{ea}`");
    }
    if rb.is_empty() {
        bail!("B has no rows of estimator `{eb}`");
    }
    same_trials(&ra, &rb, &format!("`{ea}` against `{eb}`"))?;
    let clusters: BTreeMap<(String, usize), usize> = {
        let keys: BTreeSet<(String, usize)> = ra.values().map(|r| (r.terrain.clone(), r.pose)).collect();
        keys.into_iter().enumerate().map(|(i, k)| (k, i)).collect()
    };
    let paired: Vec<(&TrialRow, Pair)> = ra
        .iter()
        .map(|(t, x)| {
            let y = rb[t];
            let pair = Pair {
                a: x.locked_in,
                b: y.locked_in,
                error_diff: x.error_norm_in - y.error_norm_in,
                wall_a: x.wall_ms,
                wall_b: y.wall_ms,
                cluster: clusters[&(x.terrain.clone(), x.pose)],
            };
            (*x, pair)
        })
        .collect();
    let select =
        |f: &dyn Fn(&TrialRow) -> bool| -> Vec<Pair> { paired.iter().filter(|(r, _)| f(r)).map(|(_, p)| *p).collect() };
    let mut rows = vec![compare_pairs(ea, eb, "all".into(), &select(&|_| true), resamples)];
    let sigmas: BTreeSet<u64> = ra.values().map(|r| r.sigma_in.to_bits()).collect();
    let mut sigmas: Vec<f64> = sigmas.into_iter().map(f64::from_bits).collect();
    sigmas.sort_by(f64::total_cmp);
    for s in sigmas {
        let sel = select(&|r| r.sigma_in == s);
        rows.push(compare_pairs(ea, eb, format!("sigma_in={s}"), &sel, resamples));
    }
    for b in ["offset/sigma=[0,1)", "offset/sigma=[1,2)", "offset/sigma=[2,3)", "offset/sigma>=3"] {
        let sel = select(&|r| band(r) == b);
        if !sel.is_empty() {
            rows.push(compare_pairs(ea, eb, b.to_string(), &sel, resamples));
        }
    }
    Ok(rows)
}

/// The estimator labels of a table, in their order.
fn labels(rows: &[TrialRow]) -> Vec<String> {
    let mut seen: BTreeMap<usize, String> = BTreeMap::new();
    for r in rows {
        seen.entry(r.estimator_index).or_insert_with(|| r.estimator.clone());
    }
    seen.into_values().collect()
}

/// The pairs to compare (see [`CompareArgs::estimators`]).
fn pairs(args: &CompareArgs, a: &[TrialRow], b: &[TrialRow], two: bool) -> Result<Vec<(String, String)>> {
    if let Some(e) = &args.estimators {
        let Some((x, y)) = e.split_once(',') else {
            bail!("--estimators {e:?}: give two labels as X,Y");
        };
        return Ok(vec![(x.trim().to_string(), y.trim().to_string())]);
    }
    let (la, lb) = (labels(a), labels(b));
    if two {
        let common: Vec<(String, String)> =
            la.iter().filter(|l| lb.contains(l)).map(|l| (l.clone(), l.clone())).collect();
        if common.is_empty() {
            bail!("the two runs share no estimator; name the pair with --estimators X,Y");
        }
        return Ok(common);
    }
    if la.len() < 2 {
        bail!("{} has one estimator; give a second directory or --estimators X,Y", args.a.display());
    }
    Ok(la.iter().enumerate().flat_map(|(i, x)| la[i + 1..].iter().map(move |y| (x.clone(), y.clone()))).collect())
}

fn text(rows: &[CompareRow]) -> String {
    let mut out = format!(
        "{:<16} {:<16} {:<20} {:>5} {:>5} {:>6} {:>6} {:>7} {:>9} {:>8} {:>18} {:>9} {:>6}  verdict\n",
        "A",
        "B",
        "selection",
        "n",
        "both",
        "only A",
        "only B",
        "neither",
        "p",
        "rate A-B",
        "95% interval",
        "err A-B",
        "time"
    );
    let opt = |v: Option<f64>, p: usize| v.map_or("–".to_string(), |x| format!("{x:.p$}"));
    for r in rows {
        out += &format!(
            "{:<16} {:<16} {:<20} {:>5} {:>5} {:>6} {:>6} {:>7} {:>9.3e} {:>+8.3} {:>18} {:>9} {:>6}  {}\n",
            r.estimator_a,
            r.estimator_b,
            r.selection,
            r.n,
            r.both,
            r.only_a,
            r.only_b,
            r.neither,
            r.p_value,
            r.rate_diff,
            format!("[{:+.3}, {:+.3}]", r.rate_diff_lo, r.rate_diff_hi),
            opt(r.median_error_diff_in, 3),
            opt(r.time_ratio, 2),
            r.verdict
        );
    }
    out
}

/// Runs the command.
pub fn run(args: CompareArgs) -> Result<()> {
    if args.resamples == 0 || args.resamples > 100_000 {
        bail!("--resamples {}: must be in 1..=100000", args.resamples);
    }
    let a = trials(&args.a)?;
    let b = match &args.b {
        Some(dir) => trials(dir)?,
        None => a.clone(),
    };
    let mut rows = Vec::new();
    for (x, y) in pairs(&args, &a, &b, args.b.is_some())? {
        rows.extend(compare(&a, &x, &b, &y, args.resamples)?);
    }
    let out = if args.format == "json" {
        serde_json::to_string_pretty(&serde_json::json!({ "rows": rows }))? + "\n"
    } else {
        text(&rows)
    };
    std::io::stdout().lock().write_all(out.as_bytes())?;
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn mcnemar_matches_the_binomial_tail() {
        // b = 1, c = 9: 2 * (1 + 10) / 1024.
        assert!((mcnemar_exact(1, 9) - 22.0 / 1024.0).abs() < 1e-12);
        assert_eq!(mcnemar_exact(0, 0), 1.0);
        assert_eq!(mcnemar_exact(5, 5), 1.0);
        assert!(mcnemar_exact(0, 2000) < 1e-300 || mcnemar_exact(0, 2000) == 0.0);
    }
}
