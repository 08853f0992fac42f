//! Evaluated claims: `claims.json`, the verdict table and the report sections.

use anyhow::{Context, Result};
use experiment_runner::sinks::markdown::cell;
use serde::{Deserialize, Serialize};
use std::fmt::Write as _;
use std::path::Path;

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
    /// The expected range's lower end.
    pub expect_min: Option<f64>,
    /// The expected range's upper end.
    pub expect_max: Option<f64>,
    /// driftlock's figure (NaN, `null` in JSON, when nothing was selected).
    #[serde(deserialize_with = "nan_if_null")]
    pub value: f64,
    /// Lower end of the 95% interval that decides the verdict (NaN when
    /// there is none: the point figure decides).
    #[serde(deserialize_with = "nan_if_null")]
    pub lo: f64,
    /// Upper end of the 95% interval.
    #[serde(deserialize_with = "nan_if_null")]
    pub hi: f64,
    /// Trials (lock-in) or poses (mapping).
    pub n: u64,
    /// Distinct poses selected.
    pub poses: u64,
    /// Rates: the trials that count (locked in, or stayed).
    pub hits: Option<u64>,
    /// Rates: Wilson's 95% interval, lower end (trials taken as independent).
    pub wilson_lo: Option<f64>,
    /// Rates: Wilson's upper end.
    pub wilson_hi: Option<f64>,
    /// Rates: the pose-clustered bootstrap interval, lower end (none with
    /// fewer than [`crate::verdict::MIN_CLUSTERS`] poses).
    pub clustered_lo: Option<f64>,
    /// Rates: the pose-clustered upper end.
    pub clustered_hi: Option<f64>,
    /// Which interval decided the verdict, in words.
    pub decided_by: String,
    /// Lock-in rates: selected trials that started within the lock-in
    /// tolerance (locked in before any search), left out of `n` and the rate.
    #[serde(default)]
    pub within_tolerance: u64,
    /// Whether the value is a fraction.
    pub rate: bool,
    /// The verdict of the claim's own interval: `reproduced`,
    /// `contradicted`, `inconclusive` or `no data`.
    pub own_verdict: String,
    /// The verdict: [`own_verdict`](Self::own_verdict), or `explained`
    /// when that is `contradicted` and every claim of
    /// [`explained_by`](Self::explained_by) is reproduced (set by
    /// [`crate::resolve`] over the suite; `claims.json` of an experiment
    /// holds the own verdict).
    pub verdict: String,
    /// The explanation note, a template: `{ID.FIELD}` stands for a figure
    /// of claim `ID` of the suite (see [`crate::render`]).
    pub explanation: String,
    /// Ids of the explanation claims (`role = "explanation"`) that must be
    /// reproduced for a contradicted claim to count as explained.
    pub explained_by: Vec<String>,
}

impl ClaimResult {
    /// The figure alone: `62%`, `0.41`.
    pub fn value_text(&self, v: f64) -> String {
        if v.is_nan() {
            "–".into()
        } else if self.rate {
            format!("{:.0}%", 100.0 * v)
        } else {
            format!("{v:.2}")
        }
    }

    /// The interval that did not decide, for the table: Wilson's when the
    /// clustered one decided and the other way round.
    pub fn other_interval(&self) -> String {
        let pct = |v: f64| format!("{:.0}%", 100.0 * v);
        let clustered = self.decided_by.starts_with("pose-clustered");
        match (self.wilson_lo.zip(self.wilson_hi), self.clustered_lo.zip(self.clustered_hi)) {
            (Some((a, b)), _) if clustered => format!("; Wilson [{}, {}]", pct(a), pct(b)),
            (_, Some((a, b))) => format!("; pose-clustered [{}, {}]", pct(a), pct(b)),
            _ => String::new(),
        }
    }

    /// The figure as text: `62% [48%, 74%]`, `0.41 in [0.30, 0.52]`.
    pub fn figure(&self) -> String {
        if self.value.is_nan() {
            return "–".into();
        }
        if self.rate {
            return format!("{:.0}% [{:.0}%, {:.0}%]", 100.0 * self.value, 100.0 * self.lo, 100.0 * self.hi);
        }
        let unit = crate::metric::Metric::unit_of(&self.metric);
        if self.lo.is_nan() {
            format!("{:.2}{unit}", self.value)
        } else {
            format!("{:.2}{unit} [{:.2}, {:.2}]", self.value, self.lo, self.hi)
        }
    }
}

fn nan_if_null<'de, D: serde::Deserializer<'de>>(d: D) -> Result<f64, D::Error> {
    Ok(Option::<f64>::deserialize(d)?.unwrap_or(f64::NAN))
}

/// Writes `claims.json`.
pub fn write(dir: &Path, results: &[ClaimResult]) -> Result<()> {
    experiment_runner::write_atomic(
        &dir.join("claims.json"),
        (serde_json::to_string_pretty(results)? + "\n").as_bytes(),
    )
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

/// A markdown table of claims: one row each, with the interval that
/// decided the verdict and (for rates) the other one. `link` gives an
/// experiment's link target (`None`: no link column).
pub fn table(results: &[ClaimResult], link: Option<&dyn Fn(&str) -> String>) -> String {
    let mut s = String::new();
    s += "| # | claim | thesis | driftlock [95% CI] | decided by | n | expected | verdict | explained by |";
    if link.is_some() {
        s += " experiment |";
    }
    s += "\n|---|---|---|---|---|---:|---|---|---|";
    if link.is_some() {
        s += "---|";
    }
    s += "\n";
    // An explanation claim of another experiment is not in an experiment's
    // own table: its verdict is in the suite's.
    let verdict_of =
        |id: &str| results.iter().find(|r| r.id == id).map_or("see the suite's table", |r| r.verdict.as_str());
    for r in results {
        let verdict = match r.verdict.as_str() {
            "reproduced" => format!("**{}**", r.verdict),
            "explained" => format!("**explained** (own interval: {})", r.own_verdict),
            v => format!("*{v}*"),
        };
        let by = r.explained_by.iter().map(|e| format!("{e} ({})", verdict_of(e))).collect::<Vec<_>>().join(", ");
        let _ = write!(
            s,
            "| {} | {} | {} | {} | {}{} | {} | {} | {verdict} | {} |",
            r.id,
            cell(&r.text),
            cell(&r.thesis),
            r.figure(),
            cell(&r.decided_by),
            r.other_interval(),
            if r.within_tolerance > 0 { format!("{} (+{})", r.n, r.within_tolerance) } else { r.n.to_string() },
            cell(&r.expected),
            cell(&by)
        );
        if let Some(link) = link {
            let _ = write!(s, " [{}]({}) |", r.experiment, link(&r.experiment));
        }
        s += "\n";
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
    s += ".\n\nVerdicts here are each claim's own; the suite report resolves explanations (a contradicted claim is *explained* when the explanation claims it names are reproduced) and gives the notes.\n\n";
    s
}
