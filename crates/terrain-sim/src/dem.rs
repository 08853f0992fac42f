//! Real terrain: an ESRI ASCII grid (`.asc`) read into a [`Terrain`].
//!
//! The header (`ncols`, `nrows`, `xllcorner`/`xllcenter`,
//! `yllcorner`/`yllcenter`, `cellsize`, optional `NODATA_value`, keys in any
//! case and order) is validated, then exactly `nrows` lines of `ncols`
//! values, the first line being the northern edge. NODATA cells become holes.
//! The grid is placed like the thesis map (row 0 at y = 0, column 0 at x = 0)
//! with a cell size in inches of your choosing and altitudes
//! `(value - mean) * vertical_scale` (or without the mean removed), so a DEM in
//! metres can stand in for terrain at the walker's scale. A grid of more than
//! [`MAX_TERRAIN_CELLS`] cells (64 Mi) is rejected from its header, before
//! anything is allocated.

use crate::terrain::{Terrain, TerrainParam, MAX_TERRAIN_CELLS};
use serde::{Deserialize, Serialize};
use std::path::{Path, PathBuf};

/// How a DEM is scaled to the walker's world.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct DemOptions {
    /// Cell size in the simulation, inches (default 6, the thesis's).
    pub cell_in: f64,
    /// Inches of altitude per unit of the file's values (default 0.1 in per
    /// metre: the Jacksboro DEM's 840 m relief becomes 84 in).
    pub vertical_scale: f64,
    /// Subtract the mean elevation first, so altitudes centre on 0 (default true).
    pub subtract_mean: bool,
}

impl Default for DemOptions {
    fn default() -> Self {
        DemOptions { cell_in: 6.0, vertical_scale: 0.1, subtract_mean: true }
    }
}

/// Why a DEM could not be read. Every message names the file.
#[derive(Debug, thiserror::Error)]
pub enum DemError {
    /// The file could not be opened or read.
    #[error("DEM {path}: cannot read: {source}")]
    Io {
        /// The file.
        path: PathBuf,
        /// The IO error.
        source: std::io::Error,
    },
    /// A header line is missing, unknown, repeated or has a bad value.
    #[error("DEM {path} line {line}: {message}")]
    Header {
        /// The file.
        path: PathBuf,
        /// 1-based line number.
        line: usize,
        /// What is wrong.
        message: String,
    },
    /// A data line has a bad value or the wrong number of values.
    #[error("DEM {path} line {line}: {message}")]
    Data {
        /// The file.
        path: PathBuf,
        /// 1-based line number.
        line: usize,
        /// What is wrong.
        message: String,
    },
    /// Fewer data rows than `nrows`.
    #[error("DEM {path}: truncated: header says {expected} rows, file has {found} (ends at line {line})")]
    Truncated {
        /// The file.
        path: PathBuf,
        /// Rows promised.
        expected: usize,
        /// Rows found.
        found: usize,
        /// Last line number.
        line: usize,
    },
    /// Scaling options out of range.
    #[error("DEM {path}: option `{option}` {rule}")]
    BadOption {
        /// The file.
        path: PathBuf,
        /// Option name.
        option: &'static str,
        /// What is allowed.
        rule: &'static str,
    },
}

/// The validated header of an ESRI ASCII grid.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct AscHeader {
    /// Columns.
    pub ncols: usize,
    /// Rows.
    pub nrows: usize,
    /// x of the lower-left corner (or centre), file units.
    pub xll: f64,
    /// y of the lower-left corner (or centre), file units.
    pub yll: f64,
    /// Cell size, file units.
    pub cellsize: f64,
    /// The NODATA marker, if given.
    pub nodata: Option<f64>,
}

/// The most bytes a DEM's header may take (it is read first, on its own).
pub const MAX_HEADER_BYTES: u64 = 64 * 1024;

/// The most bytes a DEM's body may spend on one cell (its value and the
/// white space after it): a body larger than its header's cells allow is
/// refused before it is read.
pub const MAX_BYTES_PER_CELL: u64 = 64;

/// Reads a DEM file into a terrain. The header is read and checked first
/// (from at most [`MAX_HEADER_BYTES`]); the whole file may then be at most
/// its header plus [`MAX_BYTES_PER_CELL`] per declared cell, refused from
/// its size before the body is read (and enforced while reading a pipe or
/// a device), so neither a huge file nor `/dev/zero` is read without end.
pub fn read_dem(path: &Path, options: &DemOptions) -> Result<Terrain, DemError> {
    use std::io::Read;
    let io = |source: std::io::Error| DemError::Io { path: path.to_path_buf(), source };
    let mut head = Vec::new();
    std::fs::File::open(path).map_err(io)?.take(MAX_HEADER_BYTES).read_to_end(&mut head).map_err(io)?;
    // Only the complete lines of the prefix (a header line torn by the cut
    // would be read as a bad value).
    let cut = head.iter().rposition(|&b| b == b'\n').map_or(0, |i| i + 1);
    if let Err(e) = std::str::from_utf8(&head) {
        // A character torn by the prefix's end is not an error; any other is.
        if e.error_len().is_some() {
            let bad = std::io::Error::new(std::io::ErrorKind::InvalidData, format!("not UTF-8 text ({e})"));
            return Err(io(bad));
        }
    }
    let prefix = String::from_utf8_lossy(&head[..cut]);
    let mut lines =
        prefix.lines().enumerate().map(|(i, l)| (i + 1, l)).filter(|(_, l)| !l.trim().is_empty()).peekable();
    let (header, _) = parse_header(&mut lines, path)?;
    let cells = (header.ncols as u64) * (header.nrows as u64);
    let limit = MAX_HEADER_BYTES + cells * MAX_BYTES_PER_CELL + 2 * header.nrows as u64;
    let what = format!("a DEM of {} x {} cells", header.ncols, header.nrows);
    let text = crate::input::read_text_limited(path, limit, &what).map_err(|e| match e {
        crate::input::InputError::Io(source) => DemError::Io { path: path.to_path_buf(), source },
        too_large => DemError::Header { path: path.to_path_buf(), line: 1, message: too_large.to_string() },
    })?;
    parse_dem(&text, path, options)
}

/// Parses DEM text (`path` only names the source in errors).
pub fn parse_dem(text: &str, path: &Path, options: &DemOptions) -> Result<Terrain, DemError> {
    let p = || path.to_path_buf();
    if !(options.cell_in.is_finite() && options.cell_in >= 1e-3 && options.cell_in <= 1e5) {
        return Err(DemError::BadOption {
            path: p(),
            option: "cell_in",
            rule: "must be a positive number of inches, from 0.001 to 100000",
        });
    }
    if !options.vertical_scale.is_finite() {
        return Err(DemError::BadOption { path: p(), option: "vertical_scale", rule: "must be finite" });
    }
    let mut lines = text.lines().enumerate().map(|(i, l)| (i + 1, l)).filter(|(_, l)| !l.trim().is_empty()).peekable();
    let (header, mut last_line) = parse_header(&mut lines, path)?;
    let extent = header.ncols.max(header.nrows) as f64 * options.cell_in;
    if extent > crate::MAX_LENGTH_IN {
        return Err(DemError::BadOption {
            path: p(),
            option: "cell_in",
            rule: "makes the map wider than the limit of 1e7 inches (cell_in x the larger of ncols and nrows)",
        });
    }
    let mut values = Vec::with_capacity(header.ncols * header.nrows);
    let mut rows = 0;
    for (line, l) in lines.by_ref() {
        last_line = line;
        if rows == header.nrows {
            return Err(DemError::Data {
                path: p(),
                line,
                message: format!("more than the {} rows the header declares", header.nrows),
            });
        }
        let before = values.len();
        for tok in l.split_whitespace() {
            let v: f64 = tok.parse().map_err(|_| DemError::Data {
                path: p(),
                line,
                message: format!("`{tok}` is not a number"),
            })?;
            if !v.is_finite() {
                return Err(DemError::Data { path: p(), line, message: format!("`{tok}` is not finite") });
            }
            values.push(if header.nodata == Some(v) { f64::NAN } else { v });
        }
        let n = values.len() - before;
        if n != header.ncols {
            return Err(DemError::Data {
                path: p(),
                line,
                message: format!("has {n} values, header says ncols = {}", header.ncols),
            });
        }
        rows += 1;
    }
    if rows < header.nrows {
        return Err(DemError::Truncated { path: p(), expected: header.nrows, found: rows, line: last_line });
    }
    let data: Vec<f64> = values.iter().copied().filter(|v| !v.is_nan()).collect();
    if data.is_empty() {
        return Err(DemError::Data { path: p(), line: last_line, message: "every cell is NODATA".into() });
    }
    let mean = data.iter().sum::<f64>() / data.len() as f64;
    let offset = if options.subtract_mean { mean } else { 0.0 };
    for v in values.iter_mut() {
        *v = (*v - offset) * options.vertical_scale;
    }
    let params = vec![
        TerrainParam::new("ncols", header.ncols),
        TerrainParam::new("nrows", header.nrows),
        TerrainParam::new("file_cellsize", header.cellsize),
        TerrainParam::new("nodata_cells", header.ncols * header.nrows - data.len()),
        TerrainParam::new("cell_in", options.cell_in),
        TerrainParam::new("vertical_scale", options.vertical_scale),
        TerrainParam::new("mean_removed", format!("{offset}")),
    ];
    Ok(Terrain::from_rows(header.nrows, header.ncols, options.cell_in, 0.0, 0.0, values)
        .with_description(format!("dem:{}", path.display()), params))
}

fn parse_header<'a, I: Iterator<Item = (usize, &'a str)>>(
    lines: &mut std::iter::Peekable<I>,
    path: &Path,
) -> Result<(AscHeader, usize), DemError> {
    const REQUIRED: [&str; 5] = ["ncols", "nrows", "xllcorner/xllcenter", "yllcorner/yllcenter", "cellsize"];
    let err = |line, message: String| DemError::Header { path: path.to_path_buf(), line, message };
    let mut slots: [Option<f64>; 6] = [None; 6]; // ncols, nrows, xll, yll, cellsize, nodata
    let mut slot_lines = [0usize; 6];
    let mut last = 0;
    // Header lines are those whose first token is not a number.
    while let Some(&(line, l)) = lines.peek() {
        let mut parts = l.split_whitespace();
        let key = parts.next().unwrap_or("").to_ascii_lowercase();
        if key.parse::<f64>().is_ok() {
            break;
        }
        lines.next();
        last = line;
        let slot = match key.as_str() {
            "ncols" => 0,
            "nrows" => 1,
            "xllcorner" | "xllcenter" => 2,
            "yllcorner" | "yllcenter" => 3,
            "cellsize" => 4,
            "nodata_value" => 5,
            _ => {
                return Err(err(
                    line,
                    format!("unknown header key `{key}`; expected ncols, nrows, xllcorner/xllcenter, yllcorner/yllcenter, cellsize, NODATA_value"),
                ))
            }
        };
        let value = parts.next().ok_or_else(|| err(line, format!("`{key}` has no value")))?;
        if parts.next().is_some() {
            return Err(err(line, format!("`{key}` must have exactly one value")));
        }
        let num: f64 = value.parse().map_err(|_| err(line, format!("`{key}` value `{value}` is not a number")))?;
        if !num.is_finite() {
            return Err(err(line, format!("`{key}` value `{value}` is not finite")));
        }
        if slots[slot].is_some() {
            return Err(err(line, format!("`{key}` given twice")));
        }
        if slot <= 1 && !(num >= 1.0 && num.fract() == 0.0 && num <= 1e6) {
            return Err(err(line, format!("`{key}` must be a positive whole number, got `{value}`")));
        }
        if slot == 4 && num <= 0.0 {
            return Err(err(line, format!("`cellsize` must be positive, got `{value}`")));
        }
        slots[slot] = Some(num);
        slot_lines[slot] = line;
    }
    let missing: Vec<&str> = REQUIRED.iter().zip(&slots).filter(|(_, v)| v.is_none()).map(|(n, _)| *n).collect();
    if !missing.is_empty() {
        let what = if lines.peek().is_some() { "data before the header is complete" } else { "header ends early" };
        return Err(err(last + 1, format!("{what}; missing {}", missing.join(", "))));
    }
    let header = AscHeader {
        ncols: slots[0].unwrap() as usize,
        nrows: slots[1].unwrap() as usize,
        xll: slots[2].unwrap(),
        yll: slots[3].unwrap(),
        cellsize: slots[4].unwrap(),
        nodata: slots[5],
    };
    // Checked here, before the caller allocates the grid.
    if header.ncols.checked_mul(header.nrows).is_none_or(|n| n > MAX_TERRAIN_CELLS) {
        return Err(err(
            slot_lines[0].max(slot_lines[1]),
            format!(
                "ncols x nrows = {} x {} cells exceeds the limit of {MAX_TERRAIN_CELLS} cells (64 Mi)",
                header.ncols, header.nrows
            ),
        ));
    }
    Ok((header, last))
}

#[cfg(test)]
mod tests {
    use super::*;

    const GOOD: &str = "ncols 3\nnrows 2\nxllcorner 0\nyllcorner 0\ncellsize 1\nNODATA_value -9999\n1 2 3\n4 -9999 6\n";

    fn parse(t: &str) -> Result<Terrain, DemError> {
        parse_dem(t, Path::new("t.asc"), &DemOptions { subtract_mean: false, vertical_scale: 1.0, cell_in: 6.0 })
    }

    #[test]
    fn reads_a_small_grid_with_a_hole() {
        let t = parse(GOOD).unwrap();
        assert_eq!((t.rows(), t.cols()), (2, 3));
        assert_eq!(t.cell_altitude(0, 2), Some(3.0));
        assert_eq!(t.cell_altitude(1, 1), None);
        assert_eq!(t.stats().holes, 1);
    }

    #[test]
    fn each_broken_file_names_its_line() {
        let cases = [
            ("nrows 2\nxllcorner 0\nyllcorner 0\ncellsize 1\n1 2 3\n", "line 5", "missing ncols"),
            ("ncols 3\nnrows 2\nxllcorner 0\nyllcorner 0\ncellsize -1\n", "line 5", "cellsize"),
            ("ncols x\nnrows 2\n", "line 1", "not a number"),
            ("ncols 3\nnrows 2\nxllcorner 0\nyllcorner 0\ncellsize 1\nfoo 3\n", "line 6", "unknown header key"),
            ("ncols 3\nnrows 2\nxllcorner 0\nyllcorner 0\ncellsize 1\n1 2 3\n", "truncated", "2 rows"),
            ("ncols 3\nnrows 2\nxllcorner 0\nyllcorner 0\ncellsize 1\n1 2 3\n4 5\n", "line 7", "has 2 values"),
            ("ncols 3\nnrows 2\nxllcorner 0\nyllcorner 0\ncellsize 1\n1 2 3\n4 x 6\n", "line 7", "`x`"),
            ("ncols 3\nnrows 1\nxllcorner 0\nyllcorner 0\ncellsize 1\n1 2 3\n4 5 6\n", "line 7", "more than"),
            ("ncols 2.5\nnrows 1\n", "line 1", "whole number"),
            ("ncols 3\n", "line 2", "header ends early"),
        ];
        for (text, at, what) in cases {
            let e = parse(text).unwrap_err().to_string();
            assert!(e.contains("t.asc") && e.contains(at) && e.contains(what), "{text:?} gave {e}");
        }
    }

    /// 100000 x 100000 cells would be 80 GB: refused from the header, so
    /// the error is the limit (not the missing data rows).
    #[test]
    fn grids_beyond_the_cell_limit_are_rejected_from_the_header() {
        let text = "ncols 100000\nnrows 100000\nxllcorner 0\nyllcorner 0\ncellsize 1\n1 2 3\n";
        let e = parse(text).unwrap_err().to_string();
        assert!(e.contains("t.asc line 2") && e.contains("100000 x 100000") && e.contains("67108864 cells"), "{e}");
    }

    #[test]
    fn scaling_options_apply_and_are_validated() {
        let t = parse_dem(
            GOOD,
            Path::new("t.asc"),
            &DemOptions { cell_in: 12.0, vertical_scale: 2.0, subtract_mean: true },
        )
        .unwrap();
        // mean of 1,2,3,4,6 = 3.2
        assert!((t.cell_altitude(0, 0).unwrap() - (1.0 - 3.2) * 2.0).abs() < 1e-12);
        assert_eq!(t.cell_in(), 12.0);
        let e = parse_dem(GOOD, Path::new("t.asc"), &DemOptions { cell_in: 0.0, ..Default::default() }).unwrap_err();
        assert!(e.to_string().contains("cell_in"));
    }

    /// A valid 3 x 2 header on a 2 GB sparse file is refused from the
    /// file's size, and `/dev/zero` from its first bytes: neither is read.
    #[test]
    fn a_body_larger_than_its_header_allows_is_refused_before_reading() {
        let dir = tempfile::tempdir().unwrap();
        let p = dir.path().join("big.asc");
        std::fs::write(&p, GOOD).unwrap();
        std::fs::OpenOptions::new().write(true).open(&p).unwrap().set_len(2 << 30).unwrap();
        let e = read_dem(&p, &DemOptions::default()).unwrap_err().to_string();
        assert!(e.contains("big.asc") && e.contains("a DEM of 3 x 2 cells") && e.contains("2147483648 bytes"), "{e}");
        let e = read_dem(Path::new("/dev/zero"), &DemOptions::default()).unwrap_err().to_string();
        assert!(e.contains("/dev/zero"), "{e}");
        let small = dir.path().join("small.asc");
        std::fs::write(&small, GOOD).unwrap();
        assert_eq!(read_dem(&small, &DemOptions::default()).unwrap().cols(), 3);
        let e = read_dem(&small, &DemOptions { cell_in: 1e300, ..Default::default() }).unwrap_err().to_string();
        assert!(e.contains("cell_in"), "{e}");
    }

    #[test]
    fn missing_file_names_the_path() {
        let e = read_dem(Path::new("no/such.asc"), &DemOptions::default()).unwrap_err().to_string();
        assert!(e.contains("no/such.asc"), "{e}");
    }
}
