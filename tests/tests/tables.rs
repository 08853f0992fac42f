//! Every CSV table driftlock writes reads back, with the csv crate's typed
//! deserialisation, into the struct that wrote it, and writes out again to
//! the same bytes; every float has a decimal point (so pandas and polars
//! infer a float column) and no field is `NaN` or `inf`.

use driftlock_e2e::{ok, write};
use elevation_map::{FusedTip, MapErrorCsvRow, ScanCsvRow, TrackedSample};
use experiment_runner::kinds::lockin::{
    BandRow, FindingRow, PosteriorRow, ResidueRow, ScanRow, SummaryRow, ToleranceRow, TrialRow, UncertaintyRow,
};
use experiment_runner::kinds::mapping::{CellRow, RunRow};
use experiment_runner::BeamCsvRow;
use experiment_runner::LedgerRow;
use serde::de::DeserializeOwned;
use serde::Serialize;
use std::path::{Path, PathBuf};

/// Reads `path` as `R`, writes the rows again and compares the bytes.
fn round_trip<R: DeserializeOwned + Serialize>(path: &Path) -> usize {
    let text = std::fs::read_to_string(path).unwrap();
    let mut r = csv::Reader::from_reader(text.as_bytes());
    let header = r.headers().unwrap().clone();
    let rows: Vec<R> = r.deserialize().map(|x| x.unwrap_or_else(|e| panic!("{}: {e}", path.display()))).collect();
    let mut w = csv::Writer::from_writer(Vec::new());
    if rows.is_empty() {
        w.write_record(&header).unwrap();
    }
    for row in &rows {
        w.serialize(row).unwrap();
    }
    let again = String::from_utf8(w.into_inner().unwrap()).unwrap();
    assert_eq!(again, text, "{} does not write back to the same bytes", path.display());
    for field in text.lines().skip(1).flat_map(|l| l.split(',')) {
        assert!(!matches!(field, "NaN" | "inf" | "-inf"), "{}: a non-finite field", path.display());
    }
    rows.len()
}

fn csvs(dir: &Path, out: &mut Vec<PathBuf>) {
    for e in std::fs::read_dir(dir).unwrap() {
        let p = e.unwrap().path();
        if p.is_dir() {
            csvs(&p, out);
        } else if p.extension().is_some_and(|x| x == "csv") {
            out.push(p);
        }
    }
}

#[test]
fn every_table_reads_back_into_the_struct_that_wrote_it() {
    let tmp = tempfile::tempdir().unwrap();
    let d = tmp.path();
    let lockin = write(
        d,
        "l.toml",
        "kind = \"lock-in\"\nname = \"l\"\nposes = { sample = 2, seed = 1 }\nsigmas_in = [6, 12]\noffsets_in = [0, 6]\ndirections = 2\ntrials = 2\nscans = 2\nestimators = [\"thesis-grid\", \"nelder-mead\"]\n[posterior]\nframes = [1, 2]\noffset_in = [6, 0]\nsigma_in = 6\n",
    );
    let mapping = write(
        d,
        "m.toml",
        "kind = \"mapping\"\nname = \"m\"\nscans = 3\nposes = { sample = 1, seed = 1 }\ncells = [\"beam:61\", \"40:60\"]\n",
    );
    let starts = write(
        d,
        "u.toml",
        "kind = \"lock-in\"\nname = \"u\"\nsigmas_in = [6]\noffset_uniform = { max_in = 24, count = 40 }\ntrials = 1\nestimators = [\"thesis-grid\"]\n[sensitivity]\ntolerances_in = [0, 0.5, 3]\nresidues = true\ndistance_band_in = 6\n",
    );
    ok(d, &["run", &lockin, &mapping, &starts, "--out", "out"]);
    let mut files = Vec::new();
    csvs(&d.join("out"), &mut files);
    files.sort();
    let mut seen = Vec::new();
    for f in &files {
        let kind_dir = f.parent().unwrap().file_name().unwrap().to_string_lossy().into_owned();
        let name = f.file_name().unwrap().to_string_lossy().into_owned();
        let n = match (kind_dir.as_str(), name.as_str()) {
            ("l", "trials.csv") => round_trip::<TrialRow>(f),
            ("l", "scans.csv") => round_trip::<ScanRow>(f),
            ("l", "summary.csv") => round_trip::<SummaryRow>(f),
            ("l", "uncertainty.csv") => round_trip::<UncertaintyRow>(f),
            ("l", "posterior.csv") => round_trip::<PosteriorRow>(f),
            ("u", "trials.csv") => round_trip::<TrialRow>(f),
            ("u", "scans.csv") => round_trip::<ScanRow>(f),
            ("u", "summary.csv") => round_trip::<SummaryRow>(f),
            ("u", "uncertainty.csv") => round_trip::<UncertaintyRow>(f),
            ("u", "tolerance.csv") => round_trip::<ToleranceRow>(f),
            ("u", "residues.csv") => round_trip::<ResidueRow>(f),
            ("u", "distance_bands.csv") => round_trip::<BandRow>(f),
            ("m", "runs.csv") => round_trip::<RunRow>(f),
            ("m", "cell_errors.csv") => round_trip::<CellRow>(f),
            ("m", "cells.csv") => round_trip::<TrackedSample>(f),
            ("m", "scans.csv") => round_trip::<ScanCsvRow>(f),
            ("m", "map.csv") => round_trip::<MapErrorCsvRow>(f),
            ("m", "fused_tips.csv") => round_trip::<FusedTip>(f),
            (_, "ledger.csv") => round_trip::<LedgerRow>(f),
            ("l" | "u", "findings.csv") => round_trip::<FindingRow>(f),
            other => panic!("{}: a table this test does not know ({other:?}): add its struct", f.display()),
        };
        assert!(n > 0, "{} is empty", f.display());
        seen.push(format!("{kind_dir}/{name}"));
    }
    assert_eq!(seen.len(), 23, "tables written: {seen:?}");
    // `driftlock scan --format csv`, from stdout.
    let beams = ok(d, &["scan", "--noise", "gaussian"]);
    let p = d.join("beams.csv");
    std::fs::write(&p, beams).unwrap();
    assert_eq!(round_trip::<BeamCsvRow>(&p), 385);
}

#[test]
fn whole_number_floats_have_a_decimal_point() {
    let tmp = tempfile::tempdir().unwrap();
    let f = write(
        tmp.path(),
        "l.toml",
        "kind = \"lock-in\"\nname = \"l\"\nsigmas_in = [6]\noffsets_in = [0]\ndirections = 1\ntrials = 1\nestimators = [\"thesis-grid\"]\n",
    );
    ok(tmp.path(), &["run", &f, "--out", "out"]);
    let text = std::fs::read_to_string(tmp.path().join("out/l/trials.csv")).unwrap();
    let mut r = csv::Reader::from_reader(text.as_bytes());
    let h = r.headers().unwrap().clone();
    let row = r.records().next().unwrap().unwrap();
    for col in ["sigma_in", "offset_in", "offset_dx_in", "true_x_in", "error_norm_in"] {
        let v = &row[h.iter().position(|c| c == col).unwrap()];
        assert!(v.contains('.'), "{col} = {v} has no decimal point");
    }
}
