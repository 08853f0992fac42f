//! `driftlock compare`: its paired counts, exact McNemar p-values and
//! verdicts recomputed here, independently, from `trials.csv`; runs whose
//! trials differ are refused naming the keys that differ.

use driftlock_e2e::{fails, ok, write, SMALL};
use std::collections::BTreeMap;
use std::path::Path;

/// `trial -> locked_in` of `estimator`, and `trial -> sigma_in`, read with the csv crate.
fn locked(dir: &Path, estimator: &str) -> (BTreeMap<u64, bool>, BTreeMap<u64, f64>) {
    let mut r = csv::Reader::from_path(dir.join("trials.csv")).unwrap();
    let h = r.headers().unwrap().clone();
    let col = |name: &str| h.iter().position(|c| c == name).unwrap();
    let (t, e, l, s) = (col("trial"), col("estimator"), col("locked_in"), col("sigma_in"));
    let (mut out, mut sigma) = (BTreeMap::new(), BTreeMap::new());
    for rec in r.records() {
        let rec = rec.unwrap();
        if &rec[e] == estimator {
            let trial: u64 = rec[t].parse().unwrap();
            out.insert(trial, &rec[l] == "true");
            sigma.insert(trial, rec[s].parse().unwrap());
        }
    }
    (out, sigma)
}

/// Exact two-sided McNemar p from integer binomial coefficients.
fn mcnemar(b: u64, c: u64) -> f64 {
    let n = b + c;
    if n == 0 {
        return 1.0;
    }
    let mut coeff: u128 = 1;
    let mut tail: u128 = 0;
    for i in 0..=b.min(c) {
        if i > 0 {
            coeff = coeff * u128::from(n - i + 1) / u128::from(i);
        }
        tail += coeff;
    }
    (2.0 * tail as f64 / 2f64.powi(n as i32)).min(1.0)
}

#[test]
fn paired_counts_p_values_and_verdicts_agree_with_an_independent_count() {
    let tmp = tempfile::tempdir().unwrap();
    let d = tmp.path();
    let text = SMALL.replace("trials = 4", "trials = 8");
    let file = write(d, "small.toml", &text);
    ok(d, &["run", &file, "--out", "o"]);
    let dir = d.join("o/small");
    let json = ok(d, &["compare", "o/small", "--estimators", "thesis-grid,nelder-mead", "--format", "json"]);
    let v: serde_json::Value = serde_json::from_str(&json).unwrap();
    let rows = v["rows"].as_array().unwrap();
    let (a, sigma) = locked(&dir, "thesis-grid");
    let (b, _) = locked(&dir, "nelder-mead");
    let mut checked = 0;
    for row in rows {
        let selection = row["selection"].as_str().unwrap();
        let keep = |t: &u64| match selection.strip_prefix("sigma_in=") {
            Some(s) => sigma[t] == s.parse::<f64>().unwrap(),
            None => true,
        };
        if selection != "all" && !selection.starts_with("sigma_in=") {
            continue;
        }
        let (mut both, mut only_a, mut only_b, mut neither) = (0u64, 0u64, 0u64, 0u64);
        for (t, &x) in a.iter().filter(|(t, _)| keep(t)) {
            match (x, b[t]) {
                (true, true) => both += 1,
                (true, false) => only_a += 1,
                (false, true) => only_b += 1,
                (false, false) => neither += 1,
            }
        }
        let got = |k: &str| row[k].as_u64().unwrap();
        assert_eq!(
            (got("both"), got("only_a"), got("only_b"), got("neither")),
            (both, only_a, only_b, neither),
            "{selection}"
        );
        assert_eq!(got("n"), both + only_a + only_b + neither);
        let p = mcnemar(only_a, only_b);
        assert!((row["p_value"].as_f64().unwrap() - p).abs() <= 1e-12 * p.max(1e-300), "{selection}: p {p}");
        let diff = (only_a as f64 - only_b as f64) / (both + only_a + only_b + neither) as f64;
        assert!((row["rate_diff"].as_f64().unwrap() - diff).abs() < 1e-12);
        let (lo, hi) = (row["rate_diff_lo"].as_f64().unwrap(), row["rate_diff_hi"].as_f64().unwrap());
        assert!(lo <= hi);
        let verdict = if p < 0.05 && lo > 0.0 {
            "A better"
        } else if p < 0.05 && hi < 0.0 {
            "B better"
        } else {
            "no difference at 95%"
        };
        assert_eq!(row["verdict"], verdict, "{selection}");
        checked += 1;
    }
    assert_eq!(checked, 3, "all and the two sigmas");
    // The same experiment run twice: the same trials, no difference.
    ok(d, &["run", &file, "--out", "again"]);
    let json = ok(d, &["compare", "o/small", "again/small", "--format", "json"]);
    let v: serde_json::Value = serde_json::from_str(&json).unwrap();
    for row in v["rows"].as_array().unwrap() {
        assert_eq!((row["only_a"].as_u64(), row["only_b"].as_u64()), (Some(0), Some(0)), "{row}");
        assert_eq!(row["verdict"], "no difference at 95%");
    }
    // Another seed: other trials, refused, naming the key.
    let other =
        write(d, "other.toml", &text.replace("poses = { sample = 2, seed = 3 }", "poses = { sample = 2, seed = 4 }"));
    ok(d, &["run", &other, "--out", "other"]);
    fails(d, &["compare", "o/small", "other/small"], &["differ", "true_x_in"]);
}
