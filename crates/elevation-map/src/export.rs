//! CSV export of a map.

use crate::error::ElevationMapError;
use crate::map::ElevationMap;
use std::io::Write;

/// Header of [`ElevationMap::write_csv`].
pub const MAP_CSV_HEADER: [&str; 5] = ["row", "col", "altitude", "variance", "count"];

impl ElevationMap {
    /// Writes the observed cells as CSV, row-major, with the header
    /// `row,col,altitude,variance,count` (altitude inches, variance square
    /// inches, count = measurements applied). Unobserved cells are left out
    /// rather than written with a made-up altitude; a reader that needs the
    /// full grid takes rows and columns from the map. Floats are written in
    /// Rust's shortest round-trip form.
    pub fn write_csv<W: Write>(&self, writer: W) -> Result<(), ElevationMapError> {
        let mut w = csv::Writer::from_writer(writer);
        w.write_record(MAP_CSV_HEADER)?;
        for c in self.cells() {
            w.write_record([
                c.row.to_string(),
                c.col.to_string(),
                c.cell.altitude_in.to_string(),
                c.cell.variance_in2.to_string(),
                c.cell.count.to_string(),
            ])?;
        }
        w.flush().map_err(csv::Error::from)?;
        Ok(())
    }
}
