//! Registering is enough: an estimator (or terrain generator) added with
//! its file and one registry line appears in `driftlock list`, in an
//! `estimators = "all"` run and (estimators) in the conformance suite
//! (`crates/estimators/tests/conformance.rs` checks that its cases run on
//! exactly the registry) with no other edit. These tests hold for every
//! entry of the registries, so they hold for the next one.

use driftlock_e2e::{ok, write};

#[test]
fn every_registered_estimator_is_listed() {
    let tmp = tempfile::tempdir().unwrap();
    let out = ok(tmp.path(), &["list", "estimators"]);
    let listed: Vec<&str> = out.lines().filter_map(|l| l.split_whitespace().next()).collect();
    assert_eq!(listed, estimators::names(), "`driftlock list estimators` is not the registry");
    for entry in estimators::registry() {
        let line = out.lines().find(|l| l.split_whitespace().next() == Some(entry.name)).unwrap();
        assert!(line.contains(entry.description), "{}: description missing from `{line}`", entry.name);
        assert_eq!(line.contains("(stochastic)"), entry.stochastic, "{line}");
        assert_eq!(line.contains("(not in all)"), !entry.in_all, "{line}");
    }
}

#[test]
fn every_registered_generator_is_listed() {
    let tmp = tempfile::tempdir().unwrap();
    let out = ok(tmp.path(), &["list", "terrains"]);
    for name in terrain_sim::generators::names() {
        assert!(
            out.lines().any(|l| l.starts_with(name)),
            "terrain `{name}` missing from `driftlock list terrains`:\n{out}"
        );
    }
}

#[test]
fn a_run_of_all_estimators_has_a_row_for_every_estimator_in_all() {
    let tmp = tempfile::tempdir().unwrap();
    let file = write(
        tmp.path(),
        "all.toml",
        r#"
kind = "lock-in"
name = "all"
poses = "reference"
sigmas_in = [6]
offsets_in = [4]
directions = 1
trials = 1
estimators = "all"
"#,
    );
    ok(tmp.path(), &["run", &file, "--out", "out"]);
    let mut r = csv::Reader::from_path(tmp.path().join("out/all/trials.csv")).unwrap();
    let col = r.headers().unwrap().iter().position(|h| h == "estimator").unwrap();
    let ran: Vec<String> = r.records().map(|rec| rec.unwrap()[col].to_string()).collect();
    let want: Vec<&str> = estimators::registry().iter().filter(|e| e.in_all).map(|e| e.name).collect();
    assert_eq!(ran, want, "an `estimators = \"all\"` run is not the registry's `in_all` entries, in order");
}
