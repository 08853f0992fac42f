//! Scan patterns: the beams' (scanner elevation, scanner azimuth) in firing
//! order, grouped in rows (the listing warm-starts its march within a row).

use serde::{Deserialize, Serialize};

/// One beam's scanner angles, degrees: theta7 (elevation, negative = down)
/// and theta8 (azimuth, positive = toward +y).
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct BeamAngles {
    /// Scanner elevation theta7, degrees.
    pub elevation_deg: f64,
    /// Scanner azimuth theta8, degrees.
    pub azimuth_deg: f64,
}

/// A scan pattern: beams in firing order, `row_len` beams per elevation row.
#[derive(Debug, Clone, PartialEq)]
pub struct ScanPattern {
    name: String,
    beams: Vec<BeamAngles>,
    row_len: usize,
}

/// A user-defined rectangular pattern: `rows` elevations from
/// `elevation_start_deg` to `elevation_end_deg` and `cols` azimuths from
/// `azimuth_start_deg` to `azimuth_end_deg`, both inclusive, row by row.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct RectangularPattern {
    /// Number of elevation rows.
    pub rows: usize,
    /// Number of azimuths per row.
    pub cols: usize,
    /// First row's elevation, degrees.
    pub elevation_start_deg: f64,
    /// Last row's elevation, degrees.
    pub elevation_end_deg: f64,
    /// First azimuth of each row, degrees.
    pub azimuth_start_deg: f64,
    /// Last azimuth of each row, degrees.
    pub azimuth_end_deg: f64,
}

/// Names `--pattern` accepts.
pub const PATTERN_NAMES: &[&str] = &["thesis", "erim", "rect:ROWSxCOLS,EL0,EL1,AZ0,AZ1"];

impl ScanPattern {
    /// The thesis's 385 beams (listing lines 1262-1358): 35 rows x 11
    /// azimuths. Row i = 1..35 has theta7 = -20-i (i <= 12), -22-i (13..=24),
    /// -30-i (i >= 25); within a row theta8 = 5, 4, ..., -5.
    pub fn thesis() -> Self {
        let mut beams = Vec::with_capacity(385);
        for i in 1..=35 {
            let base = if i <= 12 {
                -20
            } else if i <= 24 {
                -22
            } else {
                -30
            };
            for j in 1..=11 {
                beams.push(BeamAngles { elevation_deg: f64::from(base - i), azimuth_deg: f64::from(6 - j) });
            }
        }
        ScanPattern { name: "thesis".into(), beams, row_len: 11 }
    }

    /// The ERIM scanner's frame: 128 x 128 beams over azimuth +40..-40 and
    /// elevation -15..-75 degrees (Chapter II C).
    pub fn erim() -> Self {
        let mut p = RectangularPattern {
            rows: 128,
            cols: 128,
            elevation_start_deg: -15.0,
            elevation_end_deg: -75.0,
            azimuth_start_deg: 40.0,
            azimuth_end_deg: -40.0,
        }
        .build()
        .expect("the ERIM pattern is valid");
        p.name = "erim".into();
        p
    }

    /// Parses `thesis`, `erim` or `rect:ROWSxCOLS,EL0,EL1,AZ0,AZ1`.
    pub fn parse(text: &str) -> Result<Self, String> {
        match text {
            "thesis" => Ok(Self::thesis()),
            "erim" => Ok(Self::erim()),
            _ => {
                let Some(rest) = text.strip_prefix("rect:") else {
                    return Err(format!("unknown pattern `{text}`; valid patterns: {}", PATTERN_NAMES.join(", ")));
                };
                let bad = || {
                    format!("pattern `{text}` must be rect:ROWSxCOLS,EL0,EL1,AZ0,AZ1 (e.g. rect:32x64,-20,-60,30,-30)")
                };
                let parts: Vec<&str> = rest.split(',').collect();
                if parts.len() != 5 {
                    return Err(bad());
                }
                let (r, c) = parts[0].split_once('x').ok_or_else(bad)?;
                let num = |s: &str| s.trim().parse::<f64>().map_err(|_| bad());
                RectangularPattern {
                    rows: r.trim().parse().map_err(|_| bad())?,
                    cols: c.trim().parse().map_err(|_| bad())?,
                    elevation_start_deg: num(parts[1])?,
                    elevation_end_deg: num(parts[2])?,
                    azimuth_start_deg: num(parts[3])?,
                    azimuth_end_deg: num(parts[4])?,
                }
                .build()
            }
        }
    }

    /// The pattern's name.
    pub fn name(&self) -> &str {
        &self.name
    }

    /// Beams in firing order.
    pub fn beams(&self) -> &[BeamAngles] {
        &self.beams
    }

    /// Number of beams.
    pub fn len(&self) -> usize {
        self.beams.len()
    }

    /// Whether the pattern has no beams (never true for a built pattern).
    pub fn is_empty(&self) -> bool {
        self.beams.is_empty()
    }

    /// Beams per elevation row.
    pub fn row_len(&self) -> usize {
        self.row_len
    }

    /// Whether beam `index` (0-based) starts an elevation row.
    #[inline]
    pub fn starts_row(&self, index: usize) -> bool {
        index.is_multiple_of(self.row_len)
    }
}

impl RectangularPattern {
    /// Validates and builds the pattern.
    pub fn build(&self) -> Result<ScanPattern, String> {
        if self.rows == 0 || self.cols == 0 || self.rows * self.cols > 1 << 20 {
            return Err(format!(
                "rectangular pattern: rows x cols = {} x {} must be at least 1 x 1 and at most 2^20 beams",
                self.rows, self.cols
            ));
        }
        let angles = [self.elevation_start_deg, self.elevation_end_deg, self.azimuth_start_deg, self.azimuth_end_deg];
        if angles.iter().any(|a| !a.is_finite() || a.abs() > 180.0) {
            return Err("rectangular pattern: angles must be finite degrees within -180..180".into());
        }
        let lerp =
            |a: f64, b: f64, i: usize, n: usize| if n == 1 { a } else { a + (b - a) * i as f64 / (n - 1) as f64 };
        let mut beams = Vec::with_capacity(self.rows * self.cols);
        for i in 0..self.rows {
            let el = lerp(self.elevation_start_deg, self.elevation_end_deg, i, self.rows);
            for j in 0..self.cols {
                beams.push(BeamAngles {
                    elevation_deg: el,
                    azimuth_deg: lerp(self.azimuth_start_deg, self.azimuth_end_deg, j, self.cols),
                });
            }
        }
        Ok(ScanPattern {
            name: format!(
                "rect:{}x{},{},{},{},{}",
                self.rows,
                self.cols,
                self.elevation_start_deg,
                self.elevation_end_deg,
                self.azimuth_start_deg,
                self.azimuth_end_deg
            ),
            beams,
            row_len: self.cols,
        })
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn thesis_pattern_has_385_beams_and_the_three_reported_cells() {
        let p = ScanPattern::thesis();
        assert_eq!(p.len(), 385);
        let b = |n: usize| p.beams()[n - 1];
        assert_eq!((b(61).elevation_deg, b(61).azimuth_deg), (-26.0, 0.0));
        assert_eq!((b(204).elevation_deg, b(204).azimuth_deg), (-41.0, 0.0));
        assert_eq!((b(336).elevation_deg, b(336).azimuth_deg), (-61.0, 0.0));
        assert_eq!((b(1).elevation_deg, b(1).azimuth_deg), (-21.0, 5.0));
        assert_eq!((b(385).elevation_deg, b(385).azimuth_deg), (-65.0, -5.0));
        assert_eq!(b(12 * 11).elevation_deg, -32.0);
        assert_eq!(b(12 * 11 + 1).elevation_deg, -35.0);
        assert_eq!(b(24 * 11 + 1).elevation_deg, -55.0);
    }

    #[test]
    fn erim_pattern_spans_its_field_of_view() {
        let p = ScanPattern::erim();
        assert_eq!(p.len(), 16384);
        assert_eq!(p.beams()[0], BeamAngles { elevation_deg: -15.0, azimuth_deg: 40.0 });
        assert_eq!(p.beams()[16383], BeamAngles { elevation_deg: -75.0, azimuth_deg: -40.0 });
        assert!(p.starts_row(128) && !p.starts_row(129));
    }

    #[test]
    fn rectangular_patterns_parse_and_validate() {
        let p = ScanPattern::parse("rect:3x4,-20,-40,10,-10").unwrap();
        assert_eq!((p.len(), p.row_len()), (12, 4));
        assert_eq!(p.beams()[4].elevation_deg, -30.0);
        assert!(ScanPattern::parse("rect:0x4,-20,-40,10,-10").is_err());
        let e = ScanPattern::parse("spiral").unwrap_err();
        assert!(e.contains("thesis") && e.contains("erim"), "{e}");
    }
}
