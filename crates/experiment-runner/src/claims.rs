//! Claims: the thesis's statements checked against an experiment's results.
//!
//! An experiment file may carry `[[claims]]` tables (see
//! [`ClaimConfig`]). After the run, each claim selects trials
//! (`trials.csv`) or walker runs (`runs.csv`), computes its metric with a
//! 95% interval and gives a verdict:
//!
//! - a thesis claim is **reproduced** when the point estimate lies within
//!   `[expect_min, expect_max]`; otherwise **explained** when it carries an
//!   `explanation` and names the experiments that show it (`explained_by`),
//!   else **not reproduced** (an `explanation` without `explained_by` is
//!   shown as a note: a reading of the data, not a demonstration);
//! - an explanation (`role = "explanation"`), driftlock's own hypothesis for
//!   a difference, is **confirmed** or **refuted** by the same rule.
//!
//! Intervals: Wilson score for rates; a percentile bootstrap (2000
//! resamples, seeded from the claim id, so reruns are identical) for the
//! median error and the 50% lock-in radius; Student's t for mapping
//! claims, over poses: the runs (repeats) at one pose are averaged first,
//! because they share its terrain, and `n` counts poses. The results go to `claims.json` of the experiment, and the
//! suite report opens with a table of them.

use crate::config::{ClaimConfig, ClaimRole, Metric, PoseSelect};
use crate::summary::{quantile, wilson};
use crate::trial::mix_seed;
use crate::trials_csv::Row;
use anyhow::{Context, Result};
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;
use serde::{Deserialize, Serialize};
use std::collections::BTreeMap;
use std::fmt::Write as _;
use std::path::Path;

/// The reference pose's horizontal position (SPEC section 11).
pub const REFERENCE_XY: [f64; 2] = [150.0, -303.125];

/// Bootstrap resamples.
const RESAMPLES: usize = 2000;

/// One evaluated claim (an entry of `claims.json`).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct ClaimResult {
    /// Claim id.
    pub id: String,
    /// The experiment that measured it.
    pub experiment: String,
    /// The claim in words.
    pub text: String,
    /// The thesis's figure.
    pub thesis: String,
    /// `thesis` or `explanation`.
    pub role: String,
    /// Metric name.
    pub metric: String,
    /// What was selected, in words.
    pub selection: String,
    /// The expected range, in words.
    pub expected: String,
    /// driftlock's figure (NaN, `null` in JSON, when nothing was selected).
    #[serde(deserialize_with = "nan_if_null")]
    pub value: f64,
    /// Lower end of the 95% interval (NaN when there is none).
    #[serde(deserialize_with = "nan_if_null")]
    pub lo: f64,
    /// Upper end of the 95% interval.
    #[serde(deserialize_with = "nan_if_null")]
    pub hi: f64,
    /// Trials (lock-in) or poses (mapping).
    pub n: u64,
    /// Whether the value is a fraction.
    pub rate: bool,
    /// `reproduced`, `not reproduced`, `explained`, `confirmed`, `refuted` or `no data`.
    pub verdict: String,
    /// The explanation, if any.
    pub explanation: String,
    /// Experiments that show it.
    pub explained_by: Vec<String>,
}

impl ClaimResult {
    /// The figure as text: `62% [48%, 74%]`, `0.41 in [0.30, 0.52]`.
    pub fn figure(&self) -> String {
        if self.value.is_nan() {
            return "–".into();
        }
        if self.rate {
            return format!("{:.0}% [{:.0}%, {:.0}%]", 100.0 * self.value, 100.0 * self.lo, 100.0 * self.hi);
        }
        if self.lo.is_nan() {
            format!("{:.2} in", self.value)
        } else {
            format!("{:.2} in [{:.2}, {:.2}]", self.value, self.lo, self.hi)
        }
    }
}

fn nan_if_null<'de, D: serde::Deserializer<'de>>(d: D) -> Result<f64, D::Error> {
    Ok(Option::<f64>::deserialize(d)?.unwrap_or(f64::NAN))
}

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

fn at_reference(x: f64, y: f64) -> bool {
    (x - REFERENCE_XY[0]).abs() < 1e-9 && (y - REFERENCE_XY[1]).abs() < 1e-9
}

fn poses_ok(sel: PoseSelect, x: f64, y: f64) -> bool {
    match sel {
        PoseSelect::All => true,
        PoseSelect::Sampled => !at_reference(x, y),
        PoseSelect::Reference => at_reference(x, y),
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

/// The two-sided 97.5% quantile of Student's t with `df` degrees of freedom
/// (tabulated for df 1 to 10; Hill's series, accurate to about 1e-4, beyond).
pub fn t975(df: u64) -> f64 {
    const TABLE: [f64; 10] =
        [12.706_205, 4.302_653, 3.182_446, 2.776_445, 2.570_582, 2.446_912, 2.364_624, 2.306_004, 2.262_157, 2.228_139];
    match df {
        0 => f64::NAN,
        1..=10 => TABLE[df as usize - 1],
        _ => {
            let z: f64 = 1.959_963_984_540_054;
            let d = df as f64;
            let g1 = (z.powi(3) + z) / 4.0;
            let g2 = (5.0 * z.powi(5) + 16.0 * z.powi(3) + 3.0 * z) / 96.0;
            let g3 = (3.0 * z.powi(7) + 19.0 * z.powi(5) + 17.0 * z.powi(3) - 15.0 * z) / 384.0;
            let g4 =
                (79.0 * z.powi(9) + 776.0 * z.powi(7) + 1482.0 * z.powi(5) - 1920.0 * z.powi(3) - 945.0 * z) / 92160.0;
            z + g1 / d + g2 / d.powi(2) + g3 / d.powi(3) + g4 / d.powi(4)
        }
    }
}

/// Mean with a Student-t 95% interval (no interval for one value).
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

/// Evaluates a lock-in experiment's claims over its trials.
pub fn evaluate_lockin(claims: &[ClaimConfig], rows: &[Row], experiment: &str, scans: u32) -> Vec<ClaimResult> {
    claims
        .iter()
        .map(|c| {
            let k = c.scan.unwrap_or(scans) as usize;
            let sel: Vec<&Row> = rows
                .iter()
                .filter(|r| {
                    let (off, sigma) = (r.num("offset_in"), r.num("sigma_in"));
                    let ratio = off / sigma;
                    c.estimator.as_ref().is_none_or(|e| r.get("estimator") == e)
                        && c.sigma_in.is_none_or(|s| (sigma - s).abs() < 1e-9)
                        && c.offset_min_in.is_none_or(|m| off >= m - 1e-9)
                        && c.offset_max_in.is_none_or(|m| off <= m + 1e-9)
                        && c.ratio_min.is_none_or(|m| ratio >= m - 1e-9)
                        && c.ratio_max.is_none_or(|m| ratio <= m + 1e-9)
                        && c.offset_xy_in.is_none_or(|o| {
                            (r.num("offset_dx_in") - o[0]).abs() < 1e-9 && (r.num("offset_dy_in") - o[1]).abs() < 1e-9
                        })
                        && poses_ok(c.poses, r.num("true_x_in"), r.num("true_y_in"))
                })
                .collect();
            let locked = |r: &Row| r.get("locked_per_scan").as_bytes().get(k - 1) == Some(&b'1');
            let error = |r: &Row| {
                r.get("error_per_scan_in").split(';').nth(k - 1).and_then(|e| e.parse::<f64>().ok()).unwrap_or(f64::NAN)
            };
            let n = sel.len() as u64;
            match c.metric {
                Metric::LockRate | Metric::StayRate => {
                    let hits = sel
                        .iter()
                        .filter(|r| match c.metric {
                            Metric::LockRate => locked(r),
                            _ => {
                                (r.num("est_x_in") - r.num("ins_x_in")).abs() < 1e-9
                                    && (r.num("est_y_in") - r.num("ins_y_in")).abs() < 1e-9
                            }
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
                        let o = r.num("offset_in");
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

/// One row of `runs.csv` (a walker run after one scan), as named fields.
pub type RunRow = BTreeMap<String, String>;

/// Reads `runs.csv`.
pub fn read_runs(path: &Path) -> Result<Vec<RunRow>> {
    let mut r = csv::Reader::from_path(path).with_context(|| format!("cannot read {}", path.display()))?;
    let header = r.headers()?.clone();
    let mut out = Vec::new();
    for rec in r.records() {
        let rec = rec.with_context(|| format!("{}: bad row", path.display()))?;
        out.push(header.iter().zip(rec.iter()).map(|(h, v)| (h.to_string(), v.to_string())).collect());
    }
    Ok(out)
}

fn num(r: &RunRow, k: &str) -> f64 {
    r.get(k).and_then(|v| v.parse().ok()).unwrap_or(f64::NAN)
}

/// The `runs.csv` column of a tracked cell's error.
pub fn cell_column(label: &str) -> String {
    format!("error_{}_in", label.replace(':', "_"))
}

/// The label a cell spec (`beam:61`, `3:4`) has in the walker's output.
pub fn cell_label(spec: &str) -> String {
    match crate::mapping::parse_cell(spec) {
        Ok(elevation_map::TrackedCell::Beam(n)) => format!("beam{n}"),
        Ok(elevation_map::TrackedCell::Cell { row, col }) => format!("{row}:{col}"),
        _ => spec.to_string(),
    }
}

/// Evaluates a mapping experiment's claims over its runs.
pub fn evaluate_mapping(claims: &[ClaimConfig], runs: &[RunRow], experiment: &str, scans: u32) -> Vec<ClaimResult> {
    claims
        .iter()
        .map(|c| {
            let k = c.scan.unwrap_or(scans);
            let sel: Vec<&RunRow> = runs
                .iter()
                .filter(|r| num(r, "scan") as u32 == k && poses_ok(c.poses, num(r, "true_x_in"), num(r, "true_y_in")))
                .collect();
            let cells: Vec<String> = runs
                .first()
                .map(|r| r.keys().filter(|k| k.starts_with("error_") && k.ends_with("_in")).cloned().collect())
                .unwrap_or_default();
            let values: Vec<(String, f64)> = sel
                .iter()
                .map(|r| {
                    (
                        format!(
                            "{}/{}",
                            r.get("pose_set").map_or("", |s| s.as_str()),
                            r.get("pose_index").map_or("", |s| s.as_str())
                        ),
                        match c.metric {
                            Metric::CellError => num(r, &cell_column(&cell_label(c.cell.as_deref().unwrap_or("")))),
                            Metric::CellAbsError => {
                                num(r, &cell_column(&cell_label(c.cell.as_deref().unwrap_or("")))).abs()
                            }
                            Metric::MeanAbsCellError => {
                                let v: Vec<f64> =
                                    cells.iter().map(|k| num(r, k).abs()).filter(|v| v.is_finite()).collect();
                                if v.is_empty() {
                                    f64::NAN
                                } else {
                                    v.iter().sum::<f64>() / v.len() as f64
                                }
                            }
                            Metric::RawSd => num(r, "raw_sd_in"),
                            Metric::MapBias => num(r, "map_bias_in"),
                            Metric::MapRms => num(r, "map_rms_in"),
                            Metric::PositionError => num(r, "position_error_in"),
                            _ => f64::NAN,
                        },
                    )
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

/// Writes `claims.json`.
pub fn write(dir: &Path, results: &[ClaimResult]) -> Result<()> {
    crate::output::write_atomic(&dir.join("claims.json"), (serde_json::to_string_pretty(results)? + "\n").as_bytes())
}

/// Reads `claims.json` (none when absent).
pub fn read(dir: &Path) -> Result<Vec<ClaimResult>> {
    let p = dir.join("claims.json");
    match std::fs::read_to_string(&p) {
        Ok(t) => serde_json::from_str(&t).with_context(|| format!("{}: not a claims file", p.display())),
        Err(e) if e.kind() == std::io::ErrorKind::NotFound => Ok(Vec::new()),
        Err(e) => Err(e).with_context(|| format!("cannot read {}", p.display())),
    }
}

fn cell(s: &str) -> String {
    s.replace('|', "\\|").replace('\n', " ")
}

/// A markdown table of claims: one row each. `link` gives an experiment's
/// link target (`None`: no link column).
pub fn table(results: &[ClaimResult], link: Option<&dyn Fn(&str) -> String>) -> String {
    let mut s = String::new();
    s += "| # | claim | thesis | driftlock [95% CI] | n | expected | verdict |";
    if link.is_some() {
        s += " experiment |";
    }
    s += "\n|---|---|---|---|---:|---|---|";
    if link.is_some() {
        s += "---|";
    }
    s += "\n";
    for r in results {
        let verdict = match r.verdict.as_str() {
            "reproduced" | "confirmed" => format!("**{}**", r.verdict),
            v => format!("*{v}*"),
        };
        let _ = write!(
            s,
            "| {} | {} | {} | {} | {} | {} | {verdict} |",
            r.id,
            cell(&r.text),
            cell(&r.thesis),
            r.figure(),
            r.n,
            cell(&r.expected)
        );
        if let Some(link) = link {
            let mut links = vec![format!("[{}]({})", r.experiment, link(&r.experiment))];
            for e in &r.explained_by {
                if e != &r.experiment {
                    links.push(format!("[{e}]({})", link(e)));
                }
            }
            let _ = write!(s, " {} |", links.join(", "));
        }
        s += "\n";
    }
    s
}

/// The explanations of the claims that differ, as a list.
pub fn explanations(results: &[ClaimResult]) -> String {
    let mut s = String::new();
    for r in results.iter().filter(|r| !r.explanation.is_empty()) {
        let by = if r.explained_by.is_empty() {
            String::new()
        } else {
            format!(
                " (shown by {})",
                r.explained_by.iter().map(|e| format!("[{e}](#{})", e.to_lowercase())).collect::<Vec<_>>().join(", ")
            )
        };
        let _ = writeln!(s, "- **{}** ({}): {}{by}\n", r.id, r.verdict, r.explanation.trim());
    }
    s
}

/// The claims section of an experiment's report.
pub fn section(results: &[ClaimResult]) -> String {
    if results.is_empty() {
        return String::new();
    }
    let mut s = String::from("## Claims\n\n");
    s += &table(results, None);
    s += "\nSelections: ";
    s += &results.iter().map(|r| format!("{}: {} ({})", r.id, r.selection, r.metric)).collect::<Vec<_>>().join("; ");
    s += ".\n\n";
    s += &explanations(results);
    s
}

#[cfg(test)]
mod tests {
    use super::*;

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
            assert!((t975(df) - t).abs() < 2e-3, "df {df}: {} vs {t}", t975(df));
        }
    }

    #[test]
    fn radius_interpolates_the_first_crossing() {
        let g = |k: usize, n: usize| (0..n).map(|i| if i < k { 1.0 } else { 0.0 }).collect::<Vec<f64>>();
        assert_eq!(radius50(&[5.0, 10.0, 15.0], &[g(4, 4), g(3, 4), g(1, 4)]), 10.0 + 5.0 * (0.25 / 0.5));
        assert_eq!(radius50(&[5.0, 10.0], &[g(0, 4), g(4, 4)]), 5.0);
        assert_eq!(radius50(&[5.0, 10.0], &[g(4, 4), g(4, 4)]), 10.0);
    }

    #[test]
    fn means_have_t_intervals() {
        let (m, (lo, hi)) = mean_t(&[1.0, 2.0, 3.0]);
        assert_eq!(m, 2.0);
        assert!((hi - 2.0 - 4.3027 / 3f64.sqrt()).abs() < 1e-3 && (2.0 - lo - (hi - 2.0)).abs() < 1e-12);
        assert!(mean_t(&[1.0]).1 .0.is_nan());
    }
}
