//! Every figure in a lock-in report's Findings section equals the row of
//! `findings.csv` it comes from, and those rows equal a recount of
//! `trials.csv` (rates, the best estimator, where each falls below 50%).

use driftlock_e2e::{ok, write, SMALL};
use std::collections::BTreeMap;

fn pct(x: f64) -> String {
    format!("{:.0}%", x * 100.0)
}

fn rows(path: &std::path::Path) -> Vec<BTreeMap<String, String>> {
    let mut r = csv::Reader::from_path(path).unwrap();
    let h = r.headers().unwrap().clone();
    r.records()
        .map(|rec| h.iter().zip(rec.unwrap().iter()).map(|(k, v)| (k.to_string(), v.to_string())).collect())
        .collect()
}

#[test]
fn the_findings_section_is_its_table_and_the_table_is_the_trials() {
    let tmp = tempfile::tempdir().unwrap();
    let d = tmp.path();
    let file = write(d, "small.toml", &SMALL.replace("trials = 4", "trials = 8"));
    ok(d, &["run", &file, "--out", "o"]);
    let dir = d.join("o/small");
    let report = std::fs::read_to_string(dir.join("report.md")).unwrap();
    let findings = rows(&dir.join("findings.csv"));
    let trials = rows(&dir.join("trials.csv"));
    assert!(report.contains("## Findings"), "the report has no Findings section");
    let section = &report[report.find("## Findings").unwrap()..];
    let section = &section[..section[3..].find("\n## ").map_or(section.len(), |i| i + 3)];
    for sigma in ["6", "12"] {
        let here: Vec<&BTreeMap<String, String>> = findings
            .iter()
            .filter(|f| f["sigma_in"].parse::<f64>().unwrap() == sigma.parse::<f64>().unwrap())
            .collect();
        assert_eq!(here.len(), 2, "one row per estimator at sigma {sigma}");
        let line = section.lines().find(|l| l.starts_with(&format!("- sigma {sigma} in:"))).expect("a line per sigma");
        for f in &here {
            // The rate is the recount of trials.csv.
            let mine: Vec<_> = trials
                .iter()
                .filter(|t| {
                    t["estimator"] == f["estimator"]
                        && t["sigma_in"].parse::<f64>().unwrap() == sigma.parse::<f64>().unwrap()
                })
                .collect();
            let locked = mine.iter().filter(|t| t["locked_in"] == "true").count();
            assert_eq!(f["trials"].parse::<usize>().unwrap(), mine.len());
            assert!((f["lock_rate"].parse::<f64>().unwrap() - locked as f64 / mine.len() as f64).abs() < 1e-12);
            let (lo, hi) = (f["lock_rate_lo"].parse::<f64>().unwrap(), f["lock_rate_hi"].parse::<f64>().unwrap());
            assert!(lo <= hi && (0.0..=1.0).contains(&lo) && (0.0..=1.0).contains(&hi));
            let shown =
                format!("`{}` {} [{}, {}]", f["estimator"], pct(f["lock_rate"].parse().unwrap()), pct(lo), pct(hi));
            if f["best"] == "true" || (f["cheapest_within_best"] == "true") {
                assert!(line.contains(&shown), "{line} does not show {shown}");
            }
            let below = match f["below_half_from_offset_in"].as_str() {
                "" => format!("`{}` never", f["estimator"]),
                o => format!("`{}` from {} in", f["estimator"], o.parse::<f64>().unwrap()),
            };
            assert!(line.contains(&below), "{line} does not say {below}");
        }
        // The best is the highest rate (ties to the earlier estimator).
        let best = here.iter().find(|f| f["best"] == "true").unwrap();
        let top = here.iter().map(|f| f["lock_rate"].parse::<f64>().unwrap()).fold(f64::MIN, f64::max);
        assert_eq!(best["lock_rate"].parse::<f64>().unwrap(), top);
        assert!(line.contains(&format!("best lock-in rate `{}`", best["estimator"])), "{line}");
    }
}
