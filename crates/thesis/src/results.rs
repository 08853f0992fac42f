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

/// `1a` < `2` < `10b`: digits compare as numbers.
fn natural_key(id: &str) -> (u64, String) {
    let digits: String = id.chars().take_while(|c| c.is_ascii_digit()).collect();
    (digits.parse().unwrap_or(u64::MAX), id[digits.len()..].to_string())
}

/// The opening of a suite report: the verdict table of every experiment's
/// claims, the count of verdicts and the explanations (empty when no
/// experiment of the suite has claims).
pub fn suite_section(suite_dir: &Path, experiments: &[String]) -> Result<String> {
    let mut claims = Vec::new();
    for name in experiments {
        claims.extend(read(&suite_dir.join(name))?);
    }
    let mut out = String::new();
    if claims.is_empty() {
        return Ok(out);
    }
    claims.sort_by_key(|c| natural_key(&c.id));
    let anchor = |e: &str| format!("#{}", e.to_lowercase());
    out += "## Verdicts\n\n";
    out += &table(&claims, Some(&anchor));
    let count = |v: &str| claims.iter().filter(|c| c.verdict == v).count();
    let _ = writeln!(
        out,
        "\n{} thesis claims: {} reproduced, {} explained, {} not reproduced; {} explanations: {} confirmed, {} refuted. Rates carry Wilson 95% intervals, medians and radii percentile-bootstrap intervals, means Student-t intervals; *n* counts trials (lock-in) or poses (mapping: the runs at a pose are averaged first, as they share its terrain, and the t interval is over poses). A thesis claim is reproduced when driftlock's point figure lies in the expected range; it is explained when it does not but an experiment (named in the last column) shows why; notes on claims not reproduced are readings of the data, not demonstrations.\n",
        claims.iter().filter(|c| c.role == "thesis").count(),
        count("reproduced"),
        count("explained"),
        count("not reproduced"),
        claims.iter().filter(|c| c.role == "explanation").count(),
        count("confirmed"),
        count("refuted"),
    );
    let ex = explanations(&claims);
    if !ex.is_empty() {
        out += "### Why the results differ\n\n";
        out += &ex;
    }
    Ok(out)
}
