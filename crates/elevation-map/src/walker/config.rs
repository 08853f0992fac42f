//! The walker run's configuration and the cells it tracks.

use crate::error::WalkerError;
use crate::params::ElevationMapParams;
use serde::{Deserialize, Serialize};
use std::fmt;
use std::str::FromStr;
use terrain_sim::{Pose, RangeNoise, Ranging, ScanPattern, Scanner, DEFAULT_MAX_RANGE_IN};

/// The thesis's three reported beams (1-based): azimuth 0 at theta7 = -26, -41, -61.
pub const THESIS_TRACKED_BEAMS: [usize; 3] = [61, 204, 336];

/// A cell whose filtered altitude is recorded after every scan.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, Serialize, Deserialize)]
#[serde(try_from = "TrackedCellRepr", into = "String")]
pub enum TrackedCell {
    /// The cell that beam `n` (1-based, pattern order) hits noise-free from
    /// the first true pose; written `61`, `beam61` or `beam:61`.
    Beam(usize),
    /// An explicit cell, written `ROW:COL`.
    Cell {
        /// Row.
        row: usize,
        /// Column.
        col: usize,
    },
}

impl TrackedCell {
    /// Parses `N`, `beamN`, `beam:N` (1-based beam number) or `ROW:COL`:
    /// the one syntax of tracked cells, also their serde form
    /// (a bare integer is a beam number there too).
    ///
    /// ```
    /// use elevation_map::TrackedCell;
    /// for text in ["61", "beam61", "beam:61"] {
    ///     assert_eq!(TrackedCell::parse(text), Ok(TrackedCell::Beam(61)));
    /// }
    /// assert_eq!("48:60".parse(), Ok(TrackedCell::Cell { row: 48, col: 60 }));
    /// assert_eq!(TrackedCell::Beam(61).to_string(), "beam61");
    /// ```
    pub fn parse(text: &str) -> Result<Self, String> {
        let t = text.trim();
        let bad = || format!("tracked cell `{text}` must be a 1-based beam number (`61`, `beam61`) or `ROW:COL`");
        let beam = match t.strip_prefix("beam:") {
            Some(n) => n,
            None => {
                if let Some((r, c)) = t.split_once(':') {
                    return Ok(TrackedCell::Cell {
                        row: r.trim().parse().map_err(|_| bad())?,
                        col: c.trim().parse().map_err(|_| bad())?,
                    });
                }
                t.strip_prefix("beam").unwrap_or(t)
            }
        };
        let n: usize = beam.parse().map_err(|_| bad())?;
        if n == 0 {
            return Err(format!("tracked beam `{text}`: beams are numbered from 1"));
        }
        Ok(TrackedCell::Beam(n))
    }

    /// The thesis's default: beams 61, 204 and 336.
    pub fn thesis_defaults() -> Vec<TrackedCell> {
        THESIS_TRACKED_BEAMS.iter().map(|&b| TrackedCell::Beam(b)).collect()
    }
}

impl FromStr for TrackedCell {
    type Err = String;

    /// [`TrackedCell::parse`].
    fn from_str(text: &str) -> Result<Self, String> {
        TrackedCell::parse(text)
    }
}

/// Writes `beamN` or `ROW:COL`, which [`TrackedCell::parse`] reads back.
impl fmt::Display for TrackedCell {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            TrackedCell::Beam(n) => write!(f, "beam{n}"),
            TrackedCell::Cell { row, col } => write!(f, "{row}:{col}"),
        }
    }
}

impl From<TrackedCell> for String {
    fn from(t: TrackedCell) -> String {
        t.to_string()
    }
}

/// Accepts a bare integer (a beam) or a string in configs.
#[derive(Deserialize)]
#[serde(untagged)]
enum TrackedCellRepr {
    Beam(usize),
    Text(String),
}

impl TryFrom<TrackedCellRepr> for TrackedCell {
    type Error = String;
    fn try_from(r: TrackedCellRepr) -> Result<Self, String> {
        match r {
            TrackedCellRepr::Beam(n) => TrackedCell::parse(&n.to_string()),
            TrackedCellRepr::Text(s) => TrackedCell::parse(&s),
        }
    }
}

/// A walker run: `scans` frames measured from the true pose (moving by
/// `step_in` per scan; stationary by default), each fused into a map at the
/// pose the map believes.
///
/// The defaults are the thesis's stationary run (thesis pattern, listing
/// march, reference pose (150, -303.125, -120), 8 scans, Gaussian noise with
/// the listing's constants, INS pose = true pose, tracked beams 61, 204,
/// 336) except the filter: `map` defaults to [`ElevationMapParams::default`],
/// the corrected mode, so that a partial `map` table in a config and no
/// table at all mean the same thing. Set `map` to
/// [`ElevationMapParams::listing`] (in TOML: `variance_model = "listing"`,
/// `gate_sigma = "off"`) for the listing's filter.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct WalkerConfig {
    /// Scan pattern name (`thesis`, `erim`, `rect:...`).
    pub pattern: String,
    /// Ranging method.
    pub ranging: Ranging,
    /// Maximum range, inches.
    pub max_range_in: f64,
    /// The true pose of the first scan.
    pub true_pose: Pose,
    /// True horizontal displacement per scan `(dx, dy)`, inches.
    pub step_in: [f64; 2],
    /// Number of scans (frames), at least 1.
    pub scans: usize,
    /// Range noise; frame k (0-based) uses noise frame index k.
    pub noise: RangeNoise,
    /// Noise seed (unused by the listing's generator).
    pub seed: u64,
    /// The map's filter.
    pub map: ElevationMapParams,
    /// INS error `(dx, dy)`: the INS pose is the true pose plus this; the
    /// default belief ([`run_walker`](super::run_walker)) is the INS pose.
    pub ins_offset_in: [f64; 2],
    /// Give the propagated model the truth as its stored slope terrain.
    pub slope_from_truth: bool,
    /// Cells recorded after every scan.
    pub tracked: Vec<TrackedCell>,
}

impl Default for WalkerConfig {
    fn default() -> Self {
        WalkerConfig {
            pattern: "thesis".into(),
            ranging: Ranging::March,
            max_range_in: DEFAULT_MAX_RANGE_IN,
            true_pose: Pose::reference(),
            step_in: [0.0, 0.0],
            scans: 8,
            noise: RangeNoise::default(),
            seed: 1,
            map: ElevationMapParams::default(),
            ins_offset_in: [0.0, 0.0],
            slope_from_truth: false,
            tracked: TrackedCell::thesis_defaults(),
        }
    }
}

impl WalkerConfig {
    /// The scanner the config names.
    pub fn scanner(&self) -> Result<Scanner, WalkerError> {
        let pattern = ScanPattern::parse(&self.pattern).map_err(WalkerError::InvalidConfig)?;
        Ok(Scanner { max_range_in: self.max_range_in, ..Scanner::new(pattern, self.ranging) })
    }

    /// The true pose of scan `k` (0-based).
    pub fn true_pose_at(&self, k: usize) -> Pose {
        let p = self.true_pose;
        p.with_xy(p.x_in + k as f64 * self.step_in[0], p.y_in + k as f64 * self.step_in[1])
    }

    /// The INS pose for a true pose: shifted by `ins_offset_in`.
    pub fn ins_pose(&self, true_pose: &Pose) -> Pose {
        true_pose.with_xy(true_pose.x_in + self.ins_offset_in[0], true_pose.y_in + self.ins_offset_in[1])
    }

    /// Validates everything that does not need the terrain.
    pub fn check(&self) -> Result<(), WalkerError> {
        let bad = |m: String| Err(WalkerError::InvalidConfig(m));
        if self.scans == 0 {
            return bad("scans must be at least 1".into());
        }
        self.scanner()?;
        if !(self.max_range_in.is_finite() && self.max_range_in > 0.0) {
            return bad(format!("max_range_in = {} must be finite and > 0", self.max_range_in));
        }
        let p = &self.true_pose;
        if [p.x_in, p.y_in, p.z_in, p.azimuth_deg, p.elevation_deg, p.roll_deg].iter().any(|v| !v.is_finite()) {
            return bad("true_pose must be finite".into());
        }
        if self.step_in.iter().chain(&self.ins_offset_in).any(|v| !v.is_finite()) {
            return bad("step_in and ins_offset_in must be finite".into());
        }
        let v = self.noise.variance;
        if !(v.sigma0_sq.is_finite() && v.sigma0_sq >= 0.0 && v.sigma1_sq.is_finite() && v.sigma1_sq >= 0.0) {
            return bad(format!(
                "noise variance sigma0_sq = {}, sigma1_sq = {} must be finite and >= 0",
                v.sigma0_sq, v.sigma1_sq
            ));
        }
        if let Some(q) = self.noise.quantize_in {
            if !(q.is_finite() && q >= 0.0) {
                return bad(format!("noise quantize_in = {q} must be finite and >= 0"));
            }
        }
        self.map.check_ref().map_err(crate::ElevationMapError::from)?;
        Ok(())
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn tracked_cells_parse_and_round_trip() {
        assert_eq!(TrackedCell::parse("61").unwrap(), TrackedCell::Beam(61));
        assert_eq!(TrackedCell::parse("beam204").unwrap(), TrackedCell::Beam(204));
        assert_eq!(TrackedCell::parse("48:60").unwrap(), TrackedCell::Cell { row: 48, col: 60 });
        assert!(TrackedCell::parse("0").unwrap_err().contains("from 1"));
        assert!(TrackedCell::parse("a:b").unwrap_err().contains("ROW:COL"));
        assert_eq!(TrackedCell::parse("beam:336").unwrap(), TrackedCell::Beam(336));
        assert_eq!(" beam:7 ".parse::<TrackedCell>().unwrap(), TrackedCell::Beam(7));
        assert_eq!(TrackedCell::parse("beam:0").unwrap_err(), "tracked beam `beam:0`: beams are numbered from 1");
        for bad in ["beam:", "beam:x", "beam:3:4", "beam", "beamx", "-1", "1:", ":2"] {
            assert_eq!(
                TrackedCell::parse(bad).unwrap_err(),
                format!("tracked cell `{bad}` must be a 1-based beam number (`61`, `beam61`) or `ROW:COL`"),
            );
        }
        for cell in [TrackedCell::Beam(61), TrackedCell::Cell { row: 3, col: 4 }] {
            assert_eq!(cell.to_string().parse::<TrackedCell>().unwrap(), cell);
        }
        let cfg: WalkerConfig =
            serde_json::from_str(r#"{"tracked":[61,"beam204","48:60","beam:336"],"scans":40}"#).unwrap();
        assert_eq!(
            cfg.tracked,
            vec![
                TrackedCell::Beam(61),
                TrackedCell::Beam(204),
                TrackedCell::Cell { row: 48, col: 60 },
                TrackedCell::Beam(336)
            ]
        );
        assert_eq!(serde_json::to_string(&cfg.tracked).unwrap(), r#"["beam61","beam204","48:60","beam336"]"#);
        let e = serde_json::from_str::<WalkerConfig>(r#"{"tracked":["beam:0"]}"#).unwrap_err().to_string();
        assert!(e.contains("tracked beam `beam:0`: beams are numbered from 1"), "{e}");
    }

    #[test]
    fn config_checks_name_the_bad_value() {
        assert!(WalkerConfig::default().check().is_ok());
        let e = WalkerConfig { scans: 0, ..Default::default() }.check().unwrap_err();
        assert_eq!(e.to_string(), "walker config: scans must be at least 1");
        let e = WalkerConfig { pattern: "spiral".into(), ..Default::default() }.check().unwrap_err();
        assert!(e.to_string().contains("unknown pattern"), "{e}");
        assert!(serde_json::from_str::<WalkerConfig>(r#"{"scan":8}"#).is_err());
    }
}
