//! `trials.csv`: one row per trial and estimator.
//!
//! Rows are appended (one `write` per trial, then a flush) as trials finish,
//! so after a crash the file holds every finished trial plus at most one
//! torn line. [`read_rows`] drops torn or partial lines; [`write_sorted`] rewrites
//! the file sorted by trial and estimator, so its bytes do not depend on
//! the order trials finished in (timing column aside).

use anyhow::{Context, Result};
use std::collections::BTreeMap;
use std::io::Write;
use std::path::Path;

/// The header, in column order. `wall_ms` is the only timing column.
/// `locked_per_scan` is one character per scan, `1` locked in and `0` not;
/// `error_per_scan_in` the error norms after each scan, `;`-separated.
pub const COLUMNS: &[&str] = &[
    "trial",
    "seed",
    "terrain",
    "pose",
    "sigma_in",
    "offset_in",
    "direction_deg",
    "offset_dx_in",
    "offset_dy_in",
    "rep",
    "estimator_index",
    "estimator",
    "criterion",
    "ranging",
    "noise",
    "scans",
    "true_x_in",
    "true_y_in",
    "ins_x_in",
    "ins_y_in",
    "est_x_in",
    "est_y_in",
    "error_dx_in",
    "error_dy_in",
    "error_norm_in",
    "locked_in",
    "evaluations",
    "iterations",
    "status",
    "error_first_scan_in",
    "locked_in_first_scan",
    "locked_per_scan",
    "error_per_scan_in",
    "wall_ms",
];

/// Index of a column by name.
pub fn col(name: &str) -> usize {
    COLUMNS.iter().position(|c| *c == name).unwrap_or_else(|| panic!("no column {name}"))
}

/// One parsed row, kept as its fields.
#[derive(Debug, Clone, PartialEq)]
pub struct Row {
    /// The fields, in [`COLUMNS`] order.
    pub fields: Vec<String>,
}

impl Row {
    /// Trial index.
    pub fn trial(&self) -> u64 {
        self.fields[0].parse().unwrap_or(u64::MAX)
    }
    /// Estimator index within the experiment.
    pub fn estimator_index(&self) -> usize {
        self.fields[col("estimator_index")].parse().unwrap_or(usize::MAX)
    }
    /// A field by column name.
    pub fn get(&self, name: &str) -> &str {
        &self.fields[col(name)]
    }
    /// A numeric field (NaN when empty or unparsable).
    pub fn num(&self, name: &str) -> f64 {
        self.get(name).parse().unwrap_or(f64::NAN)
    }
}

/// Formats rows as CSV text (no header).
pub fn format_rows(rows: &[Vec<String>]) -> Result<Vec<u8>> {
    let mut w = csv::WriterBuilder::new().has_headers(false).from_writer(Vec::new());
    for r in rows {
        w.write_record(r)?;
    }
    w.into_inner().map_err(|e| anyhow::anyhow!("{e}"))
}

/// The header line.
pub fn header_line() -> Result<Vec<u8>> {
    format_rows(&[COLUMNS.iter().map(|s| s.to_string()).collect()])
}

/// Reads the complete rows of a trials file: lines with the right number of
/// fields that end in a newline. A missing file gives no rows.
pub fn read_rows(path: &Path) -> Result<Vec<Row>> {
    let bytes = match std::fs::read(path) {
        Ok(b) => b,
        Err(e) if e.kind() == std::io::ErrorKind::NotFound => return Ok(Vec::new()),
        Err(e) => return Err(e).with_context(|| format!("cannot read {}", path.display())),
    };
    // A torn last line has no newline: cut it.
    let end = bytes.iter().rposition(|&b| b == b'\n').map_or(0, |i| i + 1);
    let mut r = csv::ReaderBuilder::new().has_headers(true).flexible(true).from_reader(&bytes[..end]);
    // A file with other columns (another driftlock version) is an error, not
    // an empty result: its rows would all be dropped as torn below.
    if end > 0 {
        let header = r.headers().with_context(|| format!("{}: unreadable header", path.display()))?;
        if header.iter().ne(COLUMNS.iter().copied()) {
            let missing: Vec<&str> = COLUMNS.iter().copied().filter(|c| !header.iter().any(|h| h == *c)).collect();
            let extra: Vec<&str> = header.iter().filter(|h| !COLUMNS.contains(h)).collect();
            anyhow::bail!(
                "{}: its columns are not this driftlock's (missing: [{}], unexpected: [{}]); it was written by another version: rerun the experiment (with --force) instead of resuming or redrawing it",
                path.display(),
                missing.join(", "),
                extra.join(", ")
            );
        }
    }
    let mut rows = Vec::new();
    for rec in r.records() {
        let Ok(rec) = rec else { continue };
        if rec.len() == COLUMNS.len() {
            rows.push(Row { fields: rec.iter().map(String::from).collect() });
        }
    }
    Ok(rows)
}

/// Keeps only the trials that have a row for every one of `estimators`
/// estimators, one each; returns them sorted.
pub fn complete_trials(rows: Vec<Row>, estimators: usize) -> BTreeMap<u64, Vec<Row>> {
    let mut by_trial: BTreeMap<u64, BTreeMap<usize, Row>> = BTreeMap::new();
    for r in rows {
        by_trial.entry(r.trial()).or_default().insert(r.estimator_index(), r);
    }
    by_trial
        .into_iter()
        .filter(|(_, m)| m.len() == estimators && m.keys().all(|&k| k < estimators))
        .map(|(t, m)| (t, m.into_values().collect()))
        .collect()
}

/// Writes a whole trials file (header and rows sorted by trial and
/// estimator) atomically.
pub fn write_sorted(path: &Path, trials: &BTreeMap<u64, Vec<Row>>) -> Result<()> {
    let mut bytes = header_line()?;
    for rows in trials.values() {
        let mut rows = rows.clone();
        rows.sort_by_key(|r| r.estimator_index());
        bytes.extend(format_rows(&rows.into_iter().map(|r| r.fields).collect::<Vec<_>>())?);
    }
    crate::output::write_atomic(path, &bytes)
}

/// An append-only trials file.
pub struct Appender {
    file: std::fs::File,
}

impl Appender {
    /// Opens `path` for appending (it must already hold the header).
    pub fn open(path: &Path) -> Result<Self> {
        let file = std::fs::OpenOptions::new()
            .append(true)
            .open(path)
            .with_context(|| format!("cannot append to {}", path.display()))?;
        Ok(Appender { file })
    }

    /// Appends one trial's rows in one write and flushes them to the OS.
    pub fn append(&mut self, rows: &[Vec<String>]) -> Result<()> {
        let bytes = format_rows(rows)?;
        self.file.write_all(&bytes)?;
        self.file.flush()?;
        Ok(())
    }
}

/// The rows of a trials CSV text without the timing column, for comparing runs.
pub fn without_timing(text: &str) -> Vec<Vec<String>> {
    let wall = col("wall_ms");
    let mut r = csv::ReaderBuilder::new().has_headers(false).flexible(true).from_reader(text.as_bytes());
    r.records()
        .filter_map(|rec| rec.ok())
        .map(|rec| rec.iter().enumerate().filter(|(i, _)| *i != wall).map(|(_, f)| f.to_string()).collect())
        .collect()
}

#[cfg(test)]
mod tests {
    use super::*;

    fn row(trial: u64, est: usize) -> Vec<String> {
        let mut f: Vec<String> = COLUMNS.iter().map(|_| "0".to_string()).collect();
        f[0] = trial.to_string();
        f[col("estimator_index")] = est.to_string();
        f
    }

    #[test]
    fn torn_and_partial_trials_are_dropped() {
        let dir = std::env::temp_dir().join(format!("driftlock-trials-{}", std::process::id()));
        std::fs::create_dir_all(&dir).unwrap();
        let p = dir.join("trials.csv");
        let mut bytes = header_line().unwrap();
        bytes.extend(format_rows(&[row(0, 0), row(0, 1), row(2, 0), row(2, 1), row(1, 0)]).unwrap());
        bytes.extend(b"1,123,thes");
        std::fs::write(&p, &bytes).unwrap();
        let rows = read_rows(&p).unwrap();
        assert_eq!(rows.len(), 5);
        let done = complete_trials(rows, 2);
        assert_eq!(done.keys().copied().collect::<Vec<_>>(), vec![0, 2]);
        std::fs::remove_dir_all(&dir).unwrap();
    }

    #[test]
    fn a_file_with_other_columns_is_an_error_naming_them() {
        let dir = std::env::temp_dir().join(format!("driftlock-trials-cols-{}", std::process::id()));
        std::fs::create_dir_all(&dir).unwrap();
        let p = dir.join("trials.csv");
        std::fs::write(&p, "trial,seed,old_column\n0,1,2\n").unwrap();
        let e = read_rows(&p).unwrap_err().to_string();
        assert!(e.contains("old_column") && e.contains("estimator_index") && e.contains("another version"), "{e}");
        std::fs::write(&p, "").unwrap();
        assert!(read_rows(&p).unwrap().is_empty(), "an empty file is a run that has not written its header yet");
        std::fs::remove_dir_all(&dir).unwrap();
    }
}
