//! The suite report's opening: the verdict table of every experiment's
//! claims with the explanations resolved, the count of verdicts and the
//! notes.

use crate::results::{read, table, ClaimResult};
use anyhow::{Context, Result};
use std::fmt::Write as _;
use std::path::Path;

/// The explanation notes of the claims that carry one, as a list, their
/// templates filled in from `results` (see [`crate::render`]).
pub fn explanations(results: &[ClaimResult]) -> Result<String> {
    let mut s = String::new();
    for r in results.iter().filter(|r| !r.explanation.is_empty()) {
        let text = crate::explain::render(r.explanation.trim(), results)
            .with_context(|| format!("claim {}: `explanation`", r.id))?;
        let by = if r.explained_by.is_empty() {
            " A reading of the data, not a tested explanation.".to_string()
        } else {
            format!(" Tested by {}.", r.explained_by.join(", "))
        };
        let _ = writeln!(s, "- **{}** ({}): {text}{by}\n", r.id, r.verdict);
    }
    Ok(s)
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
    crate::explain::resolve(&mut claims)?;
    let anchor = |e: &str| format!("#{}", e.to_lowercase());
    out += "## Verdicts\n\n";
    out += &table(&claims, Some(&anchor));
    let count = |role: &str, v: &str| claims.iter().filter(|c| c.role == role && c.verdict == v).count();
    let total = |role: &str| claims.iter().filter(|c| c.role == role).count();
    let no_data = |role: &str| match count(role, "no data") {
        0 => String::new(),
        k => format!(", {k} without data"),
    };
    let _ = writeln!(
        out,
        "\n{} thesis claims: {} reproduced, {} contradicted, {} inconclusive, {} explained{}; {} explanation claims: {} reproduced, {} contradicted, {} inconclusive{}.\n\nA claim is *reproduced* when its 95% interval lies inside the expected range, *contradicted* when it lies outside, *inconclusive* when it straddles an end; a contradicted thesis claim is *explained* only when every explanation claim it names (each a tested statement with its own row) is reproduced. The interval that decides is named in the table: for lock-in rates the pose-clustered bootstrap (poses resampled with replacement, {} resamples, seeded from the experiment's seed and the claim id), because trials at one pose share its terrain, with Wilson's interval beside it (Wilson decides when there are fewer than {} poses, or when the clustered interval is narrower); percentile bootstrap over trials for medians and radii; Student t over poses for mapping means (the runs at a pose averaged first), and the point figure when there is only one pose. *n* counts trials (lock-in) or poses (mapping); *n (+k)*: k more selected trials started within the lock-in tolerance on both axes (locked in before any search) and are left out of the rate. Offset bands against sigma are per axis (the larger of |dx| and |dy|, as the thesis banded them) where the selection says max(|dx|, |dy|)/sigma.\n",
        total("thesis"),
        count("thesis", "reproduced"),
        count("thesis", "contradicted"),
        count("thesis", "inconclusive"),
        count("thesis", "explained"),
        no_data("thesis"),
        total("explanation"),
        count("explanation", "reproduced"),
        count("explanation", "contradicted"),
        count("explanation", "inconclusive"),
        no_data("explanation"),
        crate::evaluate::RESAMPLES,
        crate::verdict::MIN_CLUSTERS,
    );
    let ex = explanations(&claims)?;
    if !ex.is_empty() {
        out += "### Notes and explanations\n\n";
        out += &ex;
    }
    out += &crate::observability::section()?;
    Ok(out)
}
