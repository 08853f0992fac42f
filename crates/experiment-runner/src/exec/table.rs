//! The result table of an experiment (`trials.csv`, `runs.csv`): typed rows
//! written and read with the csv crate's serializer.
//!
//! Rows are appended (one `write` per unit of work, then a flush) as units
//! finish, so after a crash the file holds every finished unit plus at most
//! one torn line. [`read_rows`] drops the torn line and any partial record;
//! [`write_sorted`] rewrites the file sorted, so its bytes do not depend on
//! the order units finished in.

use anyhow::{Context, Result};
use serde::de::DeserializeOwned;
use serde::Serialize;
use std::io::Write;
use std::path::Path;

/// The header of a struct row type: its field names, in order (serialized
/// from `R::default()`, so it always matches what the serializer writes).
pub fn struct_header<R: Serialize + Default>() -> Vec<String> {
    let mut w = csv::WriterBuilder::new().has_headers(true).from_writer(Vec::new());
    w.serialize(R::default()).expect("a row type serializes");
    let bytes = w.into_inner().expect("in memory");
    let mut r = csv::ReaderBuilder::new().has_headers(true).from_reader(&bytes[..]);
    r.headers().expect("a header line").iter().map(String::from).collect()
}

/// Rows as CSV text (no header).
pub fn format_rows<R: Serialize>(rows: &[R]) -> Result<Vec<u8>> {
    let mut w = csv::WriterBuilder::new().has_headers(false).from_writer(Vec::new());
    for r in rows {
        w.serialize(r)?;
    }
    w.into_inner().map_err(|e| anyhow::anyhow!("{e}"))
}

/// The header line.
pub fn header_line(header: &[String]) -> Result<Vec<u8>> {
    let mut w = csv::WriterBuilder::new().has_headers(false).from_writer(Vec::new());
    w.write_record(header)?;
    w.into_inner().map_err(|e| anyhow::anyhow!("{e}"))
}

/// The most bytes a row may take when a table is read back.
pub const MAX_ROW_BYTES: u64 = 16 << 10;

/// Reads the complete rows of a table whose header must be `header`: lines
/// that end in a newline and deserialize as `R`. A missing or empty file
/// gives no rows; a file with other columns (another driftlock version) is
/// an error naming them, not an empty result. The file may have at most
/// `max_rows` rows of [`MAX_ROW_BYTES`] (refused from its size before
/// reading).
pub fn read_rows<R: DeserializeOwned>(path: &Path, header: &[String], max_rows: u64) -> Result<Vec<R>> {
    let limit = (64 << 10) + max_rows.saturating_mul(MAX_ROW_BYTES);
    let Some(bytes) = super::input::read_optional(path, limit, "a table")? else { return Ok(Vec::new()) };
    // A torn last line has no newline: cut it.
    let end = bytes.iter().rposition(|&b| b == b'\n').map_or(0, |i| i + 1);
    if end == 0 {
        return Ok(Vec::new());
    }
    let mut r = csv::ReaderBuilder::new().has_headers(true).flexible(true).from_reader(&bytes[..end]);
    let found = r.headers().with_context(|| format!("{}: unreadable header", path.display()))?.clone();
    if found.iter().ne(header.iter().map(String::as_str)) {
        let missing: Vec<&str> = header.iter().map(String::as_str).filter(|c| !found.iter().any(|h| h == *c)).collect();
        let extra: Vec<&str> = found.iter().filter(|h| !header.iter().any(|c| c == h)).collect();
        anyhow::bail!(
            "{}: its columns are not this driftlock's (missing: [{}], unexpected: [{}]); it was written by another version: rerun the experiment (with --force) instead of resuming or redrawing it",
            path.display(),
            missing.join(", "),
            extra.join(", ")
        );
    }
    let mut rows = Vec::new();
    for rec in r.records() {
        let Ok(rec) = rec else { continue };
        if rec.len() != header.len() {
            continue;
        }
        if let Ok(row) = rec.deserialize::<R>(None) {
            rows.push(row);
        }
    }
    Ok(rows)
}

/// Writes a whole table (header and `rows`, in the order given) atomically.
pub fn write_all<R: Serialize>(path: &Path, header: &[String], rows: &[R]) -> Result<()> {
    let mut bytes = header_line(header)?;
    bytes.extend(format_rows(rows)?);
    super::output::write_atomic(path, &bytes)
}

/// An append-only table.
pub struct Appender {
    file: std::fs::File,
    path: std::path::PathBuf,
}

impl Appender {
    /// Opens `path` for appending (it must already hold the header).
    pub fn open(path: &Path) -> Result<Self> {
        let file = std::fs::OpenOptions::new()
            .append(true)
            .open(path)
            .with_context(|| format!("cannot append to {}", path.display()))?;
        Ok(Appender { file, path: path.to_path_buf() })
    }

    /// Appends one unit's rows in one write and flushes them to the OS.
    pub fn append<R: Serialize>(&mut self, rows: &[R]) -> Result<()> {
        let bytes = format_rows(rows)?;
        // The same rule as every file written: no NaN or infinity.
        let bytes = super::output::finite_only(&self.path, &bytes)?;
        self.file.write_all(&bytes).with_context(|| format!("cannot append to {}", self.path.display()))?;
        self.file.flush().with_context(|| format!("cannot append to {}", self.path.display()))?;
        Ok(())
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use serde::Deserialize;

    #[derive(Debug, Clone, Default, PartialEq, Serialize, Deserialize)]
    struct Row {
        trial: u64,
        name: String,
        value: Option<f64>,
    }

    fn row(trial: u64) -> Row {
        Row { trial, name: format!("r{trial}"), value: Some(trial as f64 / 2.0) }
    }

    #[test]
    fn the_header_comes_from_the_struct() {
        assert_eq!(struct_header::<Row>(), vec!["trial", "name", "value"]);
    }

    #[test]
    fn torn_and_partial_lines_are_dropped() {
        let dir = tempfile::tempdir().unwrap();
        let p = dir.path().join("t.csv");
        let h = struct_header::<Row>();
        write_all(&p, &h, &[row(0), row(1)]).unwrap();
        let mut bytes = std::fs::read(&p).unwrap();
        bytes.extend(b"2,r2\n3,r3,1.5\n4,r4,2");
        std::fs::write(&p, &bytes).unwrap();
        let rows: Vec<Row> = read_rows(&p, &h, 100).unwrap();
        assert_eq!(rows, vec![row(0), row(1), Row { trial: 3, name: "r3".into(), value: Some(1.5) }]);
    }

    #[test]
    fn a_non_finite_value_is_written_as_a_missing_one() {
        let dir = tempfile::tempdir().unwrap();
        let p = dir.path().join("t.csv");
        let h = struct_header::<Row>();
        let nan = Row { trial: 0, name: "nan".into(), value: Some(f64::NAN) };
        write_all(&p, &h, &[nan]).unwrap();
        Appender::open(&p)
            .unwrap()
            .append(&[Row { trial: 1, name: "infinite".into(), value: Some(f64::INFINITY) }])
            .unwrap();
        assert_eq!(std::fs::read_to_string(&p).unwrap(), "trial,name,value\n0,nan,\n1,infinite,\n");
        let inf_name = Row { trial: 2, name: "NaN".into(), value: None };
        write_all(&p, &h, &[inf_name]).unwrap();
        assert_eq!(
            std::fs::read_to_string(&p).unwrap(),
            "trial,name,value\n2,,\n",
            "a name spelled as Rust prints NaN is blanked too; labels may not be one"
        );
    }

    #[test]
    fn a_file_with_other_columns_is_an_error_naming_them() {
        let dir = tempfile::tempdir().unwrap();
        let p = dir.path().join("t.csv");
        std::fs::write(&p, "trial,old_column\n0,1\n").unwrap();
        let e = read_rows::<Row>(&p, &struct_header::<Row>(), 100).unwrap_err().to_string();
        assert!(e.contains("old_column") && e.contains("name") && e.contains("another version"), "{e}");
        std::fs::write(&p, "").unwrap();
        assert!(
            read_rows::<Row>(&p, &struct_header::<Row>(), 100).unwrap().is_empty(),
            "an empty file has no rows yet"
        );
    }
}
