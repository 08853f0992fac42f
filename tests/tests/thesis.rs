//! The thesis-reproduction suite (`experiments/thesis/`) and its committed
//! report (`results/thesis/`).
//!
//! `the_committed_claims_agree_with_a_quick_rerun` reruns the whole suite
//! with `--quick` (fewer poses, trials and repeats, but the same claims on
//! the same quantities) and checks every committed claim against it: the
//! committed and quick 95% intervals must overlap (for a claim without an
//! interval, one run, the other's point figure must lie in the interval
//! that exists). Two independent estimates of one quantity have
//! non-overlapping 95% intervals with probability well under 1%, so the
//! check fails when the code changes what a claim measures, not by chance;
//! and since every seed is fixed the outcome is deterministic. It also
//! checks that the committed report opens with the verdict table of the
//! committed claims.

use driftlock_e2e::{ok, write};
use std::path::{Path, PathBuf};

fn root() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).parent().unwrap().to_path_buf()
}

fn claims(dir: &Path) -> Vec<serde_json::Value> {
    let mut out = Vec::new();
    for e in std::fs::read_dir(dir).unwrap() {
        let p = e.unwrap().path().join("claims.json");
        if p.is_file() {
            let v: serde_json::Value = serde_json::from_str(&std::fs::read_to_string(&p).unwrap()).unwrap();
            out.extend(v.as_array().unwrap().iter().cloned());
        }
    }
    out.sort_by_key(|c| c["id"].as_str().unwrap().to_string());
    out
}

fn f(v: &serde_json::Value) -> f64 {
    v.as_f64().unwrap_or(f64::NAN)
}

#[test]
fn the_committed_claims_agree_with_a_quick_rerun() {
    let root = root();
    let committed = claims(&root.join("results/thesis"));
    assert!(committed.len() >= 30, "committed claims missing: {}", committed.len());
    let mut files: Vec<String> = std::fs::read_dir(root.join("experiments/thesis"))
        .unwrap()
        .map(|e| e.unwrap().path())
        .filter(|p| p.extension().is_some_and(|e| e == "toml"))
        .map(|p| p.display().to_string())
        .collect();
    files.sort();
    let tmp = tempfile::tempdir().unwrap();
    let out = tmp.path().join("out");
    let mut args = vec!["run"];
    args.extend(files.iter().map(String::as_str));
    args.extend(["--quick", "--out", out.to_str().unwrap()]);
    ok(tmp.path(), &args);
    let quick = claims(&out.join("thesis"));
    let ids = |v: &[serde_json::Value]| v.iter().map(|c| c["id"].as_str().unwrap().to_string()).collect::<Vec<_>>();
    assert_eq!(ids(&committed), ids(&quick), "the committed claims are not the suite's claims: rerun the suite");
    let mut bad = Vec::new();
    for (c, q) in committed.iter().zip(&quick) {
        let (cv, cl, ch) = (f(&c["value"]), f(&c["lo"]), f(&c["hi"]));
        let (qv, ql, qh) = (f(&q["value"]), f(&q["lo"]), f(&q["hi"]));
        if q["n"].as_u64() == Some(0) {
            bad.push(format!("{}: the quick run selects nothing", c["id"]));
            continue;
        }
        let eps = 1e-9;
        let agree = match (cl.is_nan(), ql.is_nan()) {
            (false, false) => cl <= qh + eps && ql <= ch + eps,
            (true, false) => cv >= ql - eps && cv <= qh + eps,
            (false, true) => qv >= cl - eps && qv <= ch + eps,
            (true, true) => (cv - qv).abs() < 1e-6,
        };
        if !agree {
            bad.push(format!("{}: committed {cv} [{cl}, {ch}], quick {qv} [{ql}, {qh}]", c["id"]));
        }
    }
    assert!(bad.is_empty(), "committed claims disagree with the quick rerun:\n{}", bad.join("\n"));
    // The committed report opens with the verdict table of these claims.
    let report = std::fs::read_to_string(root.join("results/thesis/report.md")).unwrap();
    let table = report.split("## Verdicts").nth(1).expect("verdict table").split("\n\n").nth(1).unwrap();
    for c in &committed {
        let row = format!("| {} |", c["id"].as_str().unwrap());
        assert!(
            table.lines().any(|l| l.starts_with(&row) && l.contains(c["verdict"].as_str().unwrap())),
            "{row} missing or with another verdict in the committed report"
        );
    }
}

#[test]
fn the_listing_grid_search_as_printed_never_leaves_the_ins_position() {
    let tmp = tempfile::tempdir().unwrap();
    for (offset, sigma, pose) in [
        ("5,-4", "6", "150,-303.125,-120"),
        ("18,-17", "12", "150,-303.125,-120"),
        ("-21,19", "12", "300,-400,-120"),
        ("0.5,7", "6", "250,-200,-120"),
    ] {
        let out = ok(
            tmp.path(),
            &[
                "estimate",
                "--estimator",
                "listing-grid",
                "--offset",
                offset,
                "--sigma",
                sigma,
                "--pose",
                pose,
                "--scans",
                "3",
                "--format",
                "json",
            ],
        );
        let v: serde_json::Value = serde_json::from_str(&out).unwrap();
        let want: Vec<f64> = offset.split(',').map(|x| x.parse().unwrap()).collect();
        let err: Vec<f64> = v["error_in"].as_array().unwrap().iter().map(|x| x.as_f64().unwrap()).collect();
        assert!(
            (err[0] - want[0]).abs() < 1e-9 && (err[1] - want[1]).abs() < 1e-9,
            "listing-grid moved from offset {offset}: error {err:?}"
        );
        assert_eq!(v["estimate"], v["ins_position"], "offset {offset}");
    }
}

/// What was claim 4 of the thesis suite: the listing's grid search as
/// printed (Phi0 from the true-position ranges, `computematrix` with z
/// passed as x) never leaves the INS position, over a sweep of offsets,
/// directions and poses. It cannot fail as a claim about the thesis (the
/// printed search makes every neighbour's Phi infinite), so it is a
/// regression check of the `listing-grid` estimator.
#[test]
fn the_listing_grid_search_as_printed_never_moves_over_a_sweep() {
    let tmp = tempfile::tempdir().unwrap();
    let file = write(
        tmp.path(),
        "listing.toml",
        r#"
kind = "lock-in"
name = "listing"
description = "The listing's grid search as printed, offsets 3-30 in, 8 directions, 4 sampled poses and the reference pose."
seed = 4
poses = { sample = 4, seed = 4 }
reference_trials = 4
criterion = "range"
dropouts = "plain-sum"
sigmas_in = [12]
offsets_in = [3, 10, 20, 30]
directions = 8
trials = 32
scans = 2
estimators = ["listing-grid"]

[world]
pattern = "thesis"
ranging = "march"
noise = "gaussian"
"#,
    );
    ok(tmp.path(), &["run", file.as_str(), "--out", "out"]);
    let mut r = csv::Reader::from_path(tmp.path().join("out/listing/trials.csv")).unwrap();
    let h = r.headers().unwrap().clone();
    let col = |name: &str| h.iter().position(|c| c == name).unwrap_or_else(|| panic!("no column {name}"));
    let (ex, ey, ix, iy) = (col("est_x_in"), col("est_y_in"), col("ins_x_in"), col("ins_y_in"));
    let mut n = 0;
    for rec in r.records() {
        let rec = rec.unwrap();
        let v = |i: usize| rec[i].parse::<f64>().unwrap();
        assert!(
            (v(ex) - v(ix)).abs() < 1e-9 && (v(ey) - v(iy)).abs() < 1e-9,
            "listing-grid moved: estimate ({}, {}), INS ({}, {})",
            v(ex),
            v(ey),
            v(ix),
            v(iy)
        );
        n += 1;
    }
    assert!(n >= 32, "only {n} trials");
}

/// The verdict table and summary line of `docs/thesis.md` are the committed
/// report's, with its links pointed into `results/thesis/report.md` (from
/// `docs/`): nobody edits them by hand, and a regenerated report that moves
/// a verdict must carry the page along.
#[test]
fn the_docs_verdict_table_is_the_committed_report_s() {
    let report = std::fs::read_to_string(root().join("results/thesis/report.md")).unwrap();
    let page = std::fs::read_to_string(root().join("docs/thesis.md")).unwrap();
    let table = |text: &str| -> Vec<String> {
        let lines: Vec<&str> = text.lines().collect();
        let start = lines.iter().position(|l| l.starts_with("| # | claim | thesis |")).expect("a verdict table");
        let mut out: Vec<String> = lines[start..]
            .iter()
            .take_while(|l| l.starts_with('|'))
            .map(|l| l.replace("](#", "](../results/thesis/report.md#"))
            .collect();
        out.push(lines[start..].iter().find(|l| l.contains(" thesis claims: ")).expect("a summary line").to_string());
        out
    };
    let (want, got) = (table(&report), table(&page));
    for (w, g) in want.iter().zip(&got) {
        assert_eq!(g, w, "docs/thesis.md's verdict table differs from results/thesis/report.md's");
    }
    assert_eq!(got.len(), want.len(), "docs/thesis.md's verdict table has another number of rows");
}
