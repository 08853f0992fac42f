//! CSV export of a map.

use crate::error::ElevationMapError;
use crate::map::ElevationMap;
use serde::{Deserialize, Serialize};
use std::io::Write;
use terrain_sim::csv_float;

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

impl ElevationMap {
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
