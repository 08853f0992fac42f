//! CSV export of a map.

use crate::error::ElevationMapError;
use crate::map::ElevationMap;
use serde::{Deserialize, Serialize};
use std::io::Write;
use terrain_sim::{csv_float, Terrain};

/// One observed cell: a row of `map.csv` (the header is the field names).
#[derive(Debug, Clone, Default, PartialEq, Serialize, Deserialize)]
pub struct MapCsvRow {
    /// Row.
    pub row: usize,
    /// Column.
    pub col: usize,
    /// Filtered altitude, inches.
    #[serde(with = "csv_float::float")]
    pub altitude_in: f64,
    /// Its variance, square inches.
    #[serde(with = "csv_float::float")]
    pub variance_in2: f64,
    /// Measurements applied.
    pub count: u32,
}

/// One observed cell against the truth: [`MapCsvRow`]'s columns and the
/// truth's altitude, the error and the normalised error `z` (the header is
/// the field names; a reader of [`MapCsvRow`] reads it too).
#[derive(Debug, Clone, Default, PartialEq, Serialize, Deserialize)]
pub struct MapErrorCsvRow {
    /// Row.
    pub row: usize,
    /// Column.
    pub col: usize,
    /// Filtered altitude, inches.
    #[serde(with = "csv_float::float")]
    pub altitude_in: f64,
    /// Its variance P, square inches.
    #[serde(with = "csv_float::float")]
    pub variance_in2: f64,
    /// Measurements applied.
    pub count: u32,
    /// Measurements the gate rejected.
    pub rejected: u32,
    /// The truth's altitude at the cell centre, inches (empty over a truth hole).
    #[serde(with = "csv_float::float::opt")]
    pub true_altitude_in: Option<f64>,
    /// Filtered minus true altitude, inches.
    #[serde(with = "csv_float::float::opt")]
    pub error_in: Option<f64>,
    /// The normalised error `error / sqrt(P)`.
    #[serde(with = "csv_float::float::opt")]
    pub z: Option<f64>,
}

impl ElevationMap {
    /// Writes the observed cells as CSV with their errors against `truth`,
    /// row-major, one [`MapErrorCsvRow`] each (truth looked up at the cell
    /// centre, as [`errors_against`](Self::errors_against) does).
    pub fn write_csv_against<W: Write>(&self, truth: &Terrain, writer: W) -> Result<(), ElevationMapError> {
        crate::walker::write_rows(
            writer,
            self.cells().map(|c| {
                let (x, y) = self.geometry().cell_centre(c.row, c.col);
                let t = truth.altitude_blocky(x, y);
                let error = t.map(|t| c.cell.altitude_in - t);
                MapErrorCsvRow {
                    row: c.row,
                    col: c.col,
                    altitude_in: c.cell.altitude_in,
                    variance_in2: c.cell.variance_in2,
                    count: c.cell.count,
                    rejected: c.cell.rejected,
                    true_altitude_in: t,
                    error_in: error,
                    z: error.map(|e| e / c.cell.variance_in2.sqrt()),
                }
            }),
        )
    }

    /// Writes the observed cells as CSV, row-major, one [`MapCsvRow`] each.
    /// Unobserved cells are left out rather than written with a made-up
    /// altitude; a reader that needs the full grid takes rows and columns
    /// from the map.
    pub fn write_csv<W: Write>(&self, writer: W) -> Result<(), ElevationMapError> {
        crate::walker::write_rows(
            writer,
            self.cells().map(|c| MapCsvRow {
                row: c.row,
                col: c.col,
                altitude_in: c.cell.altitude_in,
                variance_in2: c.cell.variance_in2,
                count: c.cell.count,
            }),
        )
    }
}
