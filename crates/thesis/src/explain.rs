//! Explanations are claims: resolving "explained" verdicts over a suite,
//! and filling the figures of explanation notes from the results.
//!
//! A note is a template: `{ID.FIELD}` stands for a figure of claim `ID` of
//! the suite, so no figure in a note is typed by hand. Fields: `value`,
//! `lo`, `hi` (the deciding interval), `wilson_lo`, `wilson_hi`,
//! `clustered_lo`, `clustered_hi` (as percentages for rates, else with two
//! decimals, no unit), `figure` (value and interval with unit), `n`,
//! `hits`, `misses`, `poses` (counts) and `verdict`. `{{` and `}}` are
//! literal braces.

use crate::results::ClaimResult;
use crate::verdict::Verdict;
use anyhow::{bail, Result};

/// The fields a template may name.
pub const FIELDS: [&str; 13] = [
    "value",
    "lo",
    "hi",
    "wilson_lo",
    "wilson_hi",
    "clustered_lo",
    "clustered_hi",
    "figure",
    "n",
    "hits",
    "misses",
    "poses",
    "verdict",
];

/// The `(id, field)` references of a template, checking its syntax
/// (balanced braces, `ID.FIELD` with a known field).
pub fn references(template: &str) -> Result<Vec<(String, String)>> {
    let mut out = Vec::new();
    let mut rest = template;
    while let Some(i) = rest.find(['{', '}']) {
        let tail = &rest[i..];
        if tail.starts_with("{{") || tail.starts_with("}}") {
            rest = &tail[2..];
            continue;
        }
        if tail.starts_with('}') {
            bail!("a lone `}}` (write `}}}}` for a brace)");
        }
        let Some(end) = tail.find('}') else {
            bail!("`{{` without a closing `}}`");
        };
        let inner = &tail[1..end];
        let Some((id, field)) = inner.rsplit_once('.') else {
            bail!("`{{{inner}}}`: write `{{ID.FIELD}}`, FIELD one of {}", FIELDS.join(", "));
        };
        if id.is_empty() || !FIELDS.contains(&field) {
            bail!("`{{{inner}}}`: unknown field `{field}`; allowed: {}", FIELDS.join(", "));
        }
        out.push((id.to_string(), field.to_string()));
        rest = &tail[end + 1..];
    }
    Ok(out)
}

fn field(c: &ClaimResult, field: &str) -> Result<String> {
    let opt = |v: Option<f64>| v.map_or("–".to_string(), |v| c.value_text(v));
    let count = |v: Option<u64>, what: &str| match v {
        Some(v) => Ok(v.to_string()),
        None => bail!("claim {} has no `{what}` (not a rate)", c.id),
    };
    Ok(match field {
        "value" => c.value_text(c.value),
        "lo" => c.value_text(c.lo),
        "hi" => c.value_text(c.hi),
        "wilson_lo" => opt(c.wilson_lo),
        "wilson_hi" => opt(c.wilson_hi),
        "clustered_lo" => opt(c.clustered_lo),
        "clustered_hi" => opt(c.clustered_hi),
        "figure" => c.figure(),
        "n" => c.n.to_string(),
        "hits" => count(c.hits, "hits")?,
        "misses" => count(c.hits.map(|h| c.n - h), "misses")?,
        "poses" => c.poses.to_string(),
        "verdict" => c.verdict.clone(),
        _ => bail!("unknown field `{field}`"),
    })
}

/// Fills the template's `{ID.FIELD}` references from `claims`; an unknown
/// id is an error naming it.
pub fn render(template: &str, claims: &[ClaimResult]) -> Result<String> {
    references(template)?;
    let mut out = String::new();
    let mut rest = template;
    while let Some(i) = rest.find(['{', '}']) {
        let (head, tail) = rest.split_at(i);
        out += head;
        if tail.starts_with("{{") || tail.starts_with("}}") {
            out.push(tail.as_bytes()[0] as char);
            rest = &tail[2..];
            continue;
        }
        let end = tail.find('}').expect("checked by references");
        let (id, f) = tail[1..end].rsplit_once('.').expect("checked by references");
        let Some(c) = claims.iter().find(|c| c.id == id) else {
            bail!("`{{{id}.{f}}}`: no claim `{id}` in the suite");
        };
        out += &field(c, f)?;
        rest = &tail[end + 1..];
    }
    out += rest;
    Ok(out)
}

/// Sets the suite's final verdicts: a thesis claim whose own verdict is
/// contradicted becomes explained when it names explanation claims
/// (`explained_by`) and every one of them is reproduced; every other claim
/// keeps its own verdict. Errors when `explained_by` names a claim that is
/// not in the suite or is not an explanation claim.
pub fn resolve(claims: &mut [ClaimResult]) -> Result<()> {
    let own: Vec<(String, String, String)> =
        claims.iter().map(|c| (c.id.clone(), c.role.clone(), c.own_verdict.clone())).collect();
    for c in claims.iter_mut() {
        c.verdict = c.own_verdict.clone();
        let mut all_reproduced = !c.explained_by.is_empty();
        for e in &c.explained_by {
            let Some((_, role, verdict)) = own.iter().find(|(id, _, _)| id == e) else {
                bail!(
                    "claim {} (in {}): `explained_by` names `{e}`, which is no claim of the suite",
                    c.id,
                    c.experiment
                );
            };
            if role != "explanation" {
                bail!(
                    "claim {} (in {}): `explained_by` names `{e}`, a {role} claim; it must have role = \"explanation\"",
                    c.id,
                    c.experiment
                );
            }
            all_reproduced &= verdict == Verdict::Reproduced.name();
        }
        if c.role == "thesis" && c.own_verdict == Verdict::Contradicted.name() && all_reproduced {
            c.verdict = Verdict::Explained.name().into();
        }
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::verdict::interval_verdict;

    /// A rate claim whose interval is `[lo, hi]` against `[min, max]`.
    fn claim(id: &str, role: &str, (lo, hi): (f64, f64), min: Option<f64>, max: Option<f64>) -> ClaimResult {
        ClaimResult {
            id: id.into(),
            experiment: "e".into(),
            text: String::new(),
            thesis: String::new(),
            role: role.into(),
            metric: "lock-rate".into(),
            selection: String::new(),
            expected: String::new(),
            expect_min: min,
            expect_max: max,
            value: (lo + hi) / 2.0,
            lo,
            hi,
            n: 100,
            poses: 16,
            hits: Some(((lo + hi) * 50.0).round() as u64),
            wilson_lo: None,
            wilson_hi: None,
            clustered_lo: Some(lo),
            clustered_hi: Some(hi),
            decided_by: "pose-clustered bootstrap (16 poses)".into(),
            within_tolerance: 0,
            rate: true,
            own_verdict: interval_verdict(lo, hi, min, max).name().into(),
            verdict: String::new(),
            explanation: String::new(),
            explained_by: Vec::new(),
        }
    }

    fn suite(explanation_max: f64) -> Vec<ClaimResult> {
        let mut thesis = claim("3c", "thesis", (0.45, 0.62), None, Some(0.2));
        thesis.explained_by = vec!["3c.x".into()];
        // The explanation: a rate of at least 80% after scan 2.
        let x = claim("3c.x", "explanation", (0.85, 0.95), Some(0.8), Some(explanation_max));
        vec![thesis, x]
    }

    #[test]
    fn a_contradicted_claim_with_a_reproduced_explanation_is_explained() {
        let mut s = suite(1.0);
        resolve(&mut s).unwrap();
        assert_eq!(s[0].own_verdict, "contradicted");
        assert_eq!(s[1].verdict, "reproduced");
        assert_eq!(s[0].verdict, "explained");
    }

    #[test]
    fn a_failing_explanation_turns_its_claim_from_explained_to_contradicted() {
        // The same figures, but the explanation's check now fails (its range
        // excludes its interval).
        let mut s = suite(0.5);
        resolve(&mut s).unwrap();
        assert_eq!(s[1].verdict, "contradicted");
        assert_eq!(s[0].verdict, "contradicted");
        // Straddling is not enough either.
        let mut s = suite(0.9);
        resolve(&mut s).unwrap();
        assert_eq!(s[1].verdict, "inconclusive");
        assert_eq!(s[0].verdict, "contradicted");
    }

    #[test]
    fn an_inconclusive_claim_is_not_explained_and_bad_names_are_errors() {
        let mut s = suite(1.0);
        s[0].lo = 0.1;
        s[0].own_verdict = interval_verdict(0.1, 0.62, None, Some(0.2)).name().into();
        resolve(&mut s).unwrap();
        assert_eq!(s[0].verdict, "inconclusive");
        let mut s = suite(1.0);
        s[0].explained_by = vec!["nope".into()];
        assert!(resolve(&mut s).unwrap_err().to_string().contains("`nope`, which is no claim"));
        let mut s = suite(1.0);
        s[1].role = "thesis".into();
        assert!(resolve(&mut s).unwrap_err().to_string().contains("must have role"));
    }

    #[test]
    fn templates_take_their_figures_from_the_claims() {
        let s = suite(1.0);
        let t = "{3c.x.hits} of {3c.x.n} ({3c.x.value}, {3c.x.lo}-{3c.x.hi}); {{literal}}";
        assert_eq!(render(t, &s).unwrap(), "90 of 100 (90%, 85%-95%); {literal}");
        assert!(render("{zz.value}", &s).unwrap_err().to_string().contains("no claim `zz`"));
        assert!(references("{3c.x.speed}").unwrap_err().to_string().contains("unknown field `speed`"));
        assert!(references("{3c.x.value").is_err());
        assert!(references("a } b").is_err());
        assert_eq!(
            references("{a.b.n} {c.value}").unwrap(),
            vec![("a.b".into(), "n".into()), ("c".into(), "value".into())]
        );
    }
}
