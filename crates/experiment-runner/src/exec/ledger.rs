//! `ledger.csv`: one line per finished unit of work, appended after the
//! unit's rows: how many rows it has in the table and in the detail table
//! and a SHA-256 of each (of the rows as driftlock writes them, in their
//! sort order). A unit is finished only when its line is there and both
//! digests match what the tables hold, so a resume reruns every unit whose
//! rows are missing, torn, duplicated or edited, in every table, and a run
//! is marked finished only when every unit of its plan passes.

use super::manifest::hex;
use super::table;
use anyhow::Result;
use serde::{Deserialize, Serialize};
use sha2::{Digest, Sha256};
use std::collections::BTreeMap;
use std::path::Path;

/// The ledger's file name.
pub const LEDGER_FILE: &str = "ledger.csv";

/// One finished unit.
#[derive(Debug, Clone, Default, PartialEq, Eq, Serialize, Deserialize)]
pub struct LedgerRow {
    /// The unit's index.
    pub unit: u64,
    /// Its rows in the table.
    pub rows: u64,
    /// SHA-256 of those rows as written (CSV, no header, in their order).
    pub rows_sha256: String,
    /// Its rows in the detail table (0 for a kind without one).
    pub details: u64,
    /// SHA-256 of those rows as written.
    pub details_sha256: String,
}

/// SHA-256 of rows as they are written to a table ([`table::format_rows`],
/// then [`super::output::finite_only`]: the bytes in the file).
fn digest<R: Serialize>(rows: &[R]) -> Result<String> {
    let bytes = table::format_rows(rows)?;
    let written = super::output::finite_only(Path::new("rows.csv"), &bytes)?;
    Ok(hex(&Sha256::digest(&written)))
}

impl LedgerRow {
    /// The ledger line of unit `unit` with `rows` and `details`, each in its sort order.
    pub fn of<R: Serialize, D: Serialize>(unit: u64, rows: &[R], details: &[D]) -> Result<LedgerRow> {
        Ok(LedgerRow {
            unit,
            rows: rows.len() as u64,
            rows_sha256: digest(rows)?,
            details: details.len() as u64,
            details_sha256: digest(details)?,
        })
    }
}

/// The ledger of `dir` by unit (a unit listed twice keeps its last line),
/// or `None` when there is no ledger. At most `units` lines are read.
pub fn read(dir: &Path, units: u64) -> Result<Option<BTreeMap<u64, LedgerRow>>> {
    let path = dir.join(LEDGER_FILE);
    if !path.exists() {
        return Ok(None);
    }
    let rows: Vec<LedgerRow> = table::read_rows(&path, &table::struct_header::<LedgerRow>(), units.saturating_add(1))?;
    Ok(Some(rows.into_iter().map(|r| (r.unit, r)).collect()))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[derive(Serialize)]
    struct Row {
        a: u64,
        b: f64,
    }

    #[test]
    fn a_changed_value_or_a_missing_row_changes_the_line() {
        let rows = [Row { a: 1, b: 0.5 }, Row { a: 2, b: 1.5 }];
        let line = LedgerRow::of::<Row, Row>(3, &rows, &[]).unwrap();
        assert_eq!((line.unit, line.rows, line.details), (3, 2, 0));
        assert_eq!(line, LedgerRow::of::<Row, Row>(3, &rows, &[]).unwrap());
        let edited = [Row { a: 1, b: 0.5 }, Row { a: 2, b: 1.25 }];
        assert_ne!(line.rows_sha256, LedgerRow::of::<Row, Row>(3, &edited, &[]).unwrap().rows_sha256);
        assert_ne!(line, LedgerRow::of::<Row, Row>(3, &rows[..1], &[]).unwrap());
    }
}
